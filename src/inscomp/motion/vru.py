"""inscomp's vertical reference unit (VRU): attitude, heave, surge and sway from a 6-DOF IMU.

The filter is an error-state Kalman filter on the machinery and error conventions of
:mod:`inscomp.nav` (``C_nb_est = (I - [phi x]) C_nb_true``, biases subtracted from the
samples, closed-loop feedback), with the physics of a body in waves in place of GNSS: the
displacement is that of a zero-mean wave model whose frequency and size follow the sea, so the
horizontal wave accelerations do not pull the tilt; the gyro and accelerometer biases are
estimated. The kernel and its equations: :mod:`inscomp._kernels.motion`.

``realtime`` is the filter itself (causal). ``delayed`` is a two-filter smoother: the same
filter run backwards in time over blocks (each block of ``delay_s / 2`` seconds smoothed with
the samples of the next ``delay_s / 2`` seconds), fused with the forward run by the inverse
of their covariances (tilt) and averaged (displacement, a zero-phase combination), then a
zero-phase high-pass at 0.35 times the sea's mean frequency removes what the double
integration left below the sea's band. The block loop and the fusion run in numba
(:func:`inscomp._kernels.motion.vru_delayed_run`): no Python per block.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from inscomp._kernels import motion as _k
from inscomp.errors import ConfigError, InputError

__all__ = ["VruSettings", "VruOutput", "VruState", "vru_settings", "run_vru", "vru_delayed",
           "backward_blocks", "block_samples", "HP_FACTOR"]

#: The zero-phase high-pass of the delayed displacement, as a fraction of the mean frequency.
HP_FACTOR = 0.35


@dataclass(frozen=True, kw_only=True)
class VruSettings:
    """Noise model and tuning of the VRU (SI units).

    Parameters
    ----------
    gyro_psd, accel_psd : float
        White-noise PSD of one gyro [(rad/s)^2/Hz] and one accelerometer [(m/s^2)^2/Hz].
    gyro_bias_psd, accel_bias_psd : float
        Random-walk PSD of the biases [(rad/s)^2/s], [(m/s^2)^2/s].
    gyro_bias_sd, accel_bias_sd : float
        Initial 1-sigma of the biases [rad/s], [m/s^2] (the profile's turn-on bias).
    update_s : float
        Interval of the covariance and measurement updates [s] (> 0).
    stats_tau_s : float
        Forgetting time of the sea-state statistics [s].
    zeta : float
        Damping ratio of the wave model (the width of its band).
    r_scale : float
        Variance of ``p - d`` as a fraction of the displacement variance.
    vbar_psd : float
        Random-walk PSD of the mean horizontal velocity [(m/s)^2/s] (a vessel under way).
    rest : bool
        Zero-velocity updates when at rest (handheld sensors; off for bodies in waves).
    mag_tau_s : float
        Averaging time of the heading offset from a magnetometer, where one is given [s]
        (:func:`inscomp.motion.pipeline.mag_heading`).

    Raises
    ------
    ConfigError
        A value outside its domain, naming it.
    """

    gyro_psd: float
    accel_psd: float
    gyro_bias_psd: float
    accel_bias_psd: float
    gyro_bias_sd: float
    accel_bias_sd: float
    update_s: float = 0.25
    stats_tau_s: float = 30.0
    zeta: float = 0.15
    r_scale: float = 0.1
    vbar_psd: float = 1e-6
    rest: bool = False
    mag_tau_s: float = 30.0

    def __post_init__(self):
        for name in ("gyro_psd", "accel_psd", "gyro_bias_psd", "accel_bias_psd", "gyro_bias_sd",
                     "accel_bias_sd", "vbar_psd"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise ConfigError(f"VRU {name}: expected a number >= 0, got {v!r}")
        for name in ("update_s", "stats_tau_s", "zeta", "r_scale", "mag_tau_s"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ConfigError(f"VRU {name}: expected a number > 0, got {v!r}")

    def params(self, dt: float) -> np.ndarray:
        """The kernel's ``prm`` for sample interval ``dt`` [s]."""
        big = 1e9
        return _k.pack_vru_params(
            gyr_psd=self.gyro_psd, acc_psd=self.accel_psd, gyr_bias_psd=self.gyro_bias_psd,
            acc_bias_psd=self.accel_bias_psd, vbar_psd=self.vbar_psd,
            update_steps=max(1, int(round(self.update_s / dt))), stats_tau=self.stats_tau_s,
            rscale_h=self.r_scale, rscale_v=self.r_scale, sigp_min=0.02, sigp_max=20.0,
            tc_min=0.1, tc_max=10.0, rest_gyr=np.deg2rad(2.0), rest_acc=0.5,
            rest_time=1.5 if self.rest else big, zupt_sd=0.01, p0_tilt=np.deg2rad(5.0),
            p0_yaw=0.01, p0_vel=2.0, p0_pos=2.0, p0_vbar=0.5,
            p0_bg=max(self.gyro_bias_sd, 1e-6), p0_ba=max(self.accel_bias_sd, 1e-5), sigp0=1.0,
            tc0=1.5, zeta=self.zeta, racc=0.0, acc_floor=0.05, acc_tau=1.0)


def vru_settings(profile=None, **overrides) -> VruSettings:
    """VRU settings from a sensor profile (its noise densities, bias stabilities and turn-on
    biases; the largest axis of each triad).

    Parameters
    ----------
    profile : SensorProfile or str, optional
        Default ``industrial-mems``, the MRU-class part the tuning was measured with.
    **overrides
        Any field of :class:`VruSettings`.

    Raises
    ------
    ConfigError
        A profile without gyros, or a bad override.
    """
    from inscomp.sensors.profiles import load_profile

    prof = load_profile("industrial-mems" if profile is None else profile)
    gyro = prof.require_gyro()
    acc = prof.accel
    base = dict(gyro_psd=float(np.max(gyro.noise_density) ** 2),
                accel_psd=float(np.max(acc.noise_density) ** 2),
                gyro_bias_psd=float(np.max(gyro.bias_psd)),
                accel_bias_psd=float(np.max(acc.bias_psd)),
                gyro_bias_sd=float(np.hypot(np.max(gyro.turn_on_bias),
                                            np.max(gyro.bias_instability))),
                accel_bias_sd=float(np.hypot(np.max(acc.turn_on_bias),
                                             np.max(acc.bias_instability))))
    unknown = set(overrides) - set(VruSettings.__dataclass_fields__)
    if unknown:
        raise ConfigError(f"Expected VRU settings among {sorted(VruSettings.__dataclass_fields__)}"
                          f", got {sorted(unknown)}")
    base.update(overrides)
    return VruSettings(**base)


@dataclass(frozen=True, eq=False)
class VruOutput:
    """Per-sample output of the VRU.

    Attributes
    ----------
    q_nb : (n, 4) ndarray
        Attitude [w, x, y, z], body FRD to the filter's level frame (NED up to the heading
        origin).
    p_n : (n, 3) ndarray
        Wave displacement of the IMU [m] (north, east, down of that frame).
    v_n : (n, 3) ndarray
        Its velocity [m/s] (the mean horizontal velocity removed).
    var_tilt : (n, 2) ndarray
        Variance of the tilt errors about north and east [rad^2].
    omega0 : float
        The sea's mean angular frequency the filter settled on [rad/s].
    faults : int
        Faults the vertical channel saw (a knock, a jump, a seam of two records: each time
        the guards of ``_kernels/motion.py`` started to hold the sea's statistics), counted
        from the state's first sample.
    first_fault : int
        The sample at which the first was detected (a knock at once, a velocity step within
        some 5-15 s; counted from the state's first sample; -1 if none).
    """

    q_nb: np.ndarray
    p_n: np.ndarray
    v_n: np.ndarray
    var_tilt: np.ndarray
    omega0: float
    faults: int = 0
    first_fault: int = -1


class VruState:
    """The kernel state between chunks (``nom``, ``P``, ``fst``), fresh when constructed."""

    def __init__(self):
        self.nom, self.P, self.fst = _k.new_vru_state()

    def copy(self) -> VruState:
        s = VruState()
        s.nom, s.P, s.fst = self.nom.copy(), self.P.copy(), self.fst.copy()
        return s

    def as_lists(self) -> dict:
        """JSON-able form (floats written with repr round-trip exactly)."""
        return {"nom": self.nom.tolist(), "P": self.P.ravel().tolist(),
                "fst": self.fst.tolist()}

    @classmethod
    def from_lists(cls, d: dict) -> VruState:
        s = cls()
        s.nom = np.asarray(d["nom"], dtype=np.float64)
        P = np.asarray(d["P"], dtype=np.float64)
        s.fst = np.asarray(d["fst"], dtype=np.float64)
        if (s.nom.shape != (_k.NOM_SIZE,) or P.shape != (_k.NS * _k.NS,)
                or s.fst.shape != (_k.FST_SIZE,)):
            raise ValueError(f"Expected a VRU state of this version's layout (nom "
                             f"{_k.NOM_SIZE}, P {_k.NS * _k.NS}, fst {_k.FST_SIZE} values), got "
                             f"{s.nom.size}, {P.size}, {s.fst.size} (a state of another "
                             f"version: start from a fresh VruState)")
        s.P = P.reshape(_k.NS, _k.NS)
        return s

    @property
    def faults(self) -> int:
        """Faults seen since the first sample (:class:`VruOutput`)."""
        return int(self.fst[_k.FST_FAULTS])

    @property
    def first_fault(self) -> int:
        """The sample at which the first fault was detected (-1 if none)."""
        return int(self.fst[_k.FST_FAULT_AT]) - 1 if self.faults else -1

    @property
    def last_fault(self) -> int:
        """The sample at which the latest fault was detected (-1 if none)."""
        return int(self.fst[_k.FST_FAULT_LAST]) - 1 if self.faults else -1

    @property
    def omega0(self) -> float:
        f = self.fst
        ms_p, ms_v = f[_k.FST_MSP + 2], f[_k.FST_MSV + 2]
        return float(math.sqrt(ms_v / ms_p)) if ms_p > 0 else float("nan")


def run_vru(f_b, omega_b, dt: float, settings: VruSettings, state: VruState | None = None
            ) -> VruOutput:
    """Run the VRU over consecutive samples (causal; chunks give the numbers of one call).

    Parameters
    ----------
    f_b : (n, 3) array_like
        Specific force [m/s^2], body FRD (a level sensor at rest reads ``[0, 0, -g]``).
    omega_b : (n, 3) array_like
        Angular rate [rad/s], body FRD.
    dt : float
        Sample interval [s].
    settings : VruSettings
    state : VruState, optional
        Carried between chunks (updated in place); fresh by default.

    Returns
    -------
    VruOutput
    """
    f_b = np.ascontiguousarray(f_b, dtype=np.float64)
    omega_b = np.ascontiguousarray(omega_b, dtype=np.float64)
    st = VruState() if state is None else state
    out = np.empty((f_b.shape[0], _k.OUT_SIZE))
    _k.vru_run(f_b, omega_b, float(dt), settings.params(dt), st.nom, st.P, st.fst, out)
    return _output(out, st.omega0, st.faults, st.first_fault)


def _output(out, omega0: float, faults: int, first_fault: int) -> VruOutput:
    """The kernel's ``out`` rows as a :class:`VruOutput` (views)."""
    return VruOutput(q_nb=out[:, _k.OUT_Q:_k.OUT_Q + 4], p_n=out[:, _k.OUT_P:_k.OUT_P + 3],
                     v_n=out[:, _k.OUT_V:_k.OUT_V + 3],
                     var_tilt=out[:, _k.OUT_VAR_ATT:_k.OUT_VAR_ATT + 2], omega0=omega0,
                     faults=faults, first_fault=first_fault)


def _qmul(a, b):
    w1, x1, y1, z1 = a[..., 0], a[..., 1], a[..., 2], a[..., 3]
    w2, x2, y2, z2 = b[..., 0], b[..., 1], b[..., 2], b[..., 3]
    return np.stack([w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                     w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2],
                    axis=-1)


def _conj(q):
    c = np.array(q, dtype=np.float64, copy=True)
    c[..., 1:] *= -1.0
    return c


def fuse_attitude(q_f, q_b, w_f):
    """Two-filter fusion of attitudes: ``q_b``'s heading origin aligned to ``q_f``'s (their
    mean yaw offset), then ``q_f`` turned towards it by the fraction ``1 - w_f`` of their
    difference.

    Parameters
    ----------
    q_f, q_b : (n, 4) ndarray
        Forward and backward attitudes [w, x, y, z].
    w_f : (n,) ndarray
        Weight of the forward estimate, in [0, 1].

    Returns
    -------
    q : (n, 4) ndarray
    yaw_offset : float
        The heading of ``q_b``'s frame in ``q_f``'s [rad].
    """
    e = _qmul(q_b, _conj(q_f))
    yaw = 2.0 * np.arctan2(e[:, 3], e[:, 0])
    d = float(np.angle(np.mean(np.exp(1j * yaw))))
    qz = np.array([math.cos(-d / 2.0), 0.0, 0.0, math.sin(-d / 2.0)])
    qb2 = _qmul(np.broadcast_to(qz, q_b.shape), q_b)
    e = _qmul(qb2, _conj(q_f))
    e *= np.where(e[:, :1] < 0, -1.0, 1.0)
    s = np.linalg.norm(e[:, 1:], axis=1)
    ang = 2.0 * np.arcsin(np.clip(s, 0.0, 1.0))
    ax = e[:, 1:] / np.maximum(s, 1e-300)[:, None]
    h = (1.0 - w_f) * ang / 2.0
    rot = np.concatenate([np.cos(h)[:, None], np.sin(h)[:, None] * ax], axis=1)
    return _qmul(rot, q_f), -d


def vru_delayed(f_b, omega_b, dt: float, settings: VruSettings, *, delay_s: float = 240.0,
                forward: VruOutput | None = None, keep_forward: bool = True
                ) -> tuple[VruOutput, VruOutput | None]:
    """The delayed VRU: forward run, backward runs over blocks, two-filter fusion.

    Parameters
    ----------
    f_b, omega_b : (n, 3) array_like
        As for :func:`run_vru`.
    dt : float
        Sample interval [s].
    settings : VruSettings
    delay_s : float
        Look-ahead [s] (> 0): each block of ``delay_s / 2`` is smoothed with a backward run
        that starts ``delay_s / 2`` after its end (``inf``: one backward run over the record).
    forward : VruOutput, optional
        The forward run, if already made.
    keep_forward : bool
        Return the forward run too (else ``None``: the fusion is written over it, one
        ``(n, OUT_SIZE)`` array the less).

    Returns
    -------
    fused : VruOutput
        Fused attitude; displacement and velocity the average of both runs, each weighted by
        its age (``_kernels.motion.SETTLE_S``; before the
        zero-phase high-pass, which :mod:`inscomp.motion.pipeline` applies with the rest of
        the displacement).
    forward : VruOutput or None
    """
    f_b = np.ascontiguousarray(f_b, dtype=np.float64)
    omega_b = np.ascontiguousarray(omega_b, dtype=np.float64)
    n = f_b.shape[0]
    if not delay_s > 0:
        raise ConfigError(f"Expected a delay > 0 s, got {delay_s!r}")
    if n < 1 or f_b.shape != omega_b.shape or f_b.shape[1:] != (3,):
        raise InputError(f"Expected f_b and omega_b of the same shape (n >= 1, 3), got "
                         f"{f_b.shape} and {omega_b.shape}")
    st = VruState()
    if forward is None:
        fwd = np.empty((n, _k.OUT_SIZE))
        _k.vru_run(f_b, omega_b, float(dt), settings.params(dt), st.nom, st.P, st.fst, fwd)
        omega0, faults = st.omega0, (st.faults, st.first_fault)
    else:
        fwd = np.empty((n, _k.OUT_SIZE))
        fwd[:, _k.OUT_Q:_k.OUT_Q + 4] = forward.q_nb
        fwd[:, _k.OUT_P:_k.OUT_P + 3] = forward.p_n
        fwd[:, _k.OUT_V:_k.OUT_V + 3] = forward.v_n
        fwd[:, _k.OUT_VAR_ATT:_k.OUT_VAR_ATT + 2] = forward.var_tilt
        omega0, faults = forward.omega0, (forward.faults, forward.first_fault)
    out = np.empty((n, _k.OUT_SIZE)) if keep_forward else fwd
    backward_blocks(f_b, omega_b, float(dt), settings.params(dt), block_samples(delay_s, dt, n),
                    fwd, out)
    # the faults are the forward run's (a backward run starts in the middle of the sea)
    return (_output(out, omega0, *faults),
            _output(fwd, omega0, *faults) if keep_forward else None)


def block_samples(delay_s: float, dt: float, n: int) -> int:
    """Samples of a block of the delayed VRU: ``delay_s / 2`` of them, at least 1 and at most
    the record's ``n`` (a delay of the record's length or more, ``inf`` included: one
    backward run over the record)."""
    half = delay_s / 2.0 / dt
    return n if not half < n else max(1, int(round(half)))


def backward_blocks(f_b, omega_b, dt, prm, half, fwd, out, first: int = 0,
                    stop: int | None = None) -> None:
    """:func:`~inscomp._kernels.motion.vru_delayed_run` over the blocks that start in
    ``[first, stop)`` (``first`` a multiple of ``half``; default every block), split into
    contiguous groups on :func:`~inscomp._kernels.threads.kernel_threads` threads (the
    kernel releases the GIL; the blocks are independent, so the numbers are those of one
    thread, bit for bit, and of any ranges that cover the blocks)."""
    from inscomp._kernels.threads import kernel_threads

    n = f_b.shape[0]
    stop = n if stop is None else min(stop, n)
    blocks = -(-(stop - first) // half)
    if blocks <= 0:
        return
    threads = min(kernel_threads(), blocks)
    # group g: the blocks [g blocks / threads, (g + 1) blocks / threads), as sample starts
    cuts = [first + (g * blocks // threads) * half for g in range(threads + 1)]
    cuts[-1] = stop
    if threads == 1:
        _k.vru_delayed_run(f_b, omega_b, dt, prm, half, fwd, out, first, stop)
        return
    from concurrent.futures import ThreadPoolExecutor

    with ThreadPoolExecutor(threads - 1, thread_name_prefix="inscomp-vru") as pool:
        jobs = [pool.submit(_k.vru_delayed_run, f_b, omega_b, dt, prm, half, fwd, out,
                            cuts[g], cuts[g + 1]) for g in range(1, threads)]
        _k.vru_delayed_run(f_b, omega_b, dt, prm, half, fwd, out, cuts[0], cuts[1])
        for job in jobs:
            job.result()
