"""``motion``: attitude, heave, surge and sway of any point of a body, realtime or delayed.

Conventions of the output (``docs/motion.md``):

- attitude: roll, pitch, yaw of body FRD in a local level NED frame, z-y-x; without a
  magnetometer the heading origin is the body's heading at the first sample (vqf's: its own);
- ``heave`` positive **up**, ``surge`` forward along the instantaneous heading, ``sway`` to
  starboard, each the displacement of the chosen point about its mean position (in realtime
  the mean so far: the wave model has no mean, the lever-arm term's mean is a running mean
  over the VRU's ``stats_tau_s``; delayed: about the record's mean); velocities in the same
  axes [m/s].

The point is the IMU moved by the lever arm ``l_b`` (body FRD, from the IMU to the point):
``r_P = r_IMU + C_nb l_b`` and ``v_P = v_IMU + C_nb (omega_nb_b x l_b)``.

Displacement methods: ``vru`` (the VRU's wave-model displacement; delayed: the two-filter
average, then a zero-phase high-pass at 0.35 times the sea's mean frequency) and ``fft``
(delayed only: the Earth-frame acceleration ``C_nb f_b + g`` double-integrated in the
frequency domain over the band from half the peak frequency of the vertical acceleration
to 2 Hz -- the usual non-causal baseline).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from inscomp.constants import G0
from inscomp.errors import ConfigError, InputError

__all__ = ["MotionOptions", "MotionResult", "DISPLACEMENT_METHODS", "OUTPUT_COLUMNS", "motion",
           "fft_displacement", "lever_arm_motion", "to_vessel_axes", "rpy_from_q",
           "vessel_columns"]

DISPLACEMENT_METHODS = ("vru", "fft")
#: The columns of ``inscomp motion``'s output, in order.
OUTPUT_COLUMNS = ("time", "roll_deg", "pitch_deg", "yaw_deg", "surge_m", "sway_m", "heave_m",
                  "v_surge", "v_sway", "v_heave")


@dataclass(frozen=True, kw_only=True)
class MotionOptions:
    """What ``motion`` computes.

    Parameters
    ----------
    mode : {"realtime", "delayed"}
    attitude : {"vru", "vqf", "vqf-smoothed"}
        Orientation method (default ``vru``, chosen by measurement: ``docs/motion.md``).
    displacement : {"vru", "fft"}
        Displacement method (default ``vru``; ``fft`` is delayed only).
    lever_arm_m : (3,) tuple
        From the IMU to the point whose motion is wanted, body FRD [m].
    delay_s : float
        Look-ahead of the delayed VRU [s].
    settings : VruSettings, optional
        The VRU's noise model (default: from ``profile``).
    profile : str or SensorProfile, optional
        Sensor profile for the VRU's noise model (default ``industrial-mems``).

    Raises
    ------
    ConfigError
        Naming the option and what was expected.
    """

    mode: str = "realtime"
    attitude: str = "vru"
    displacement: str = "vru"
    lever_arm_m: tuple = (0.0, 0.0, 0.0)
    delay_s: float = 240.0
    settings: object = None
    profile: object = None

    def __post_init__(self):
        from inscomp.motion.orientation import MODES, ORIENTATION_METHODS

        if self.mode not in MODES:
            raise ConfigError(f"Expected --mode in {', '.join(MODES)}, got {self.mode!r}")
        if self.attitude not in ORIENTATION_METHODS:
            raise ConfigError(f"Expected --attitude in {', '.join(ORIENTATION_METHODS)}, got "
                              f"{self.attitude!r}")
        if self.attitude == "vqf-smoothed" and self.mode != "delayed":
            raise ConfigError("--attitude vqf-smoothed is a smoother: expected --mode delayed")
        if self.displacement not in DISPLACEMENT_METHODS:
            raise ConfigError(f"Expected --displacement in {', '.join(DISPLACEMENT_METHODS)}, "
                              f"got {self.displacement!r}")
        if self.displacement == "fft" and self.mode != "delayed":
            raise ConfigError("--displacement fft is not causal: expected --mode delayed")
        arm = np.asarray(self.lever_arm_m, dtype=np.float64)
        if arm.shape != (3,) or not np.all(np.isfinite(arm)):
            raise ConfigError(f"Expected --lever-arm-m as 3 finite numbers x,y,z [m], got "
                              f"{self.lever_arm_m!r}")
        object.__setattr__(self, "lever_arm_m", tuple(float(a) for a in arm))
        if not (isinstance(self.delay_s, (int, float)) and self.delay_s > 0):
            raise ConfigError(f"Expected a delay > 0 s, got {self.delay_s!r}")

    def vru_settings(self):
        from inscomp.motion.vru import vru_settings

        return self.settings if self.settings is not None else vru_settings(self.profile)


@dataclass(frozen=True, eq=False)
class MotionResult:
    """Motion of a point of the body.

    Attributes
    ----------
    q_nb : (n, 4) ndarray
        Attitude [w, x, y, z].
    rpy : (n, 3) ndarray
        Roll, pitch, yaw [rad].
    r_n, v_n : (n, 3) ndarray
        Displacement of the point about its mean [m] and its velocity [m/s], level frame
        (north, east, down up to the heading origin).
    surge, sway, heave, v_surge, v_sway, v_heave : (n,) ndarray
        [m, m/s]: forward along the heading, to starboard, up.
    omega0 : float
        The sea's mean angular frequency the VRU found [rad/s] (NaN when it did not run).
    options : MotionOptions
    faults, first_fault : int
        Faults in the vertical channel the VRU saw, and the sample at which the first was
        detected (-1 if none): :class:`~inscomp.motion.vru.VruOutput`.
    """

    q_nb: np.ndarray
    rpy: np.ndarray
    r_n: np.ndarray
    v_n: np.ndarray
    surge: np.ndarray
    sway: np.ndarray
    heave: np.ndarray
    v_surge: np.ndarray
    v_sway: np.ndarray
    v_heave: np.ndarray
    omega0: float
    options: MotionOptions = field(default_factory=MotionOptions)
    faults: int = 0
    first_fault: int = -1

    def columns(self, time) -> dict:
        """The output table: :data:`OUTPUT_COLUMNS` (``time`` as given)."""
        return {"time": time, "roll_deg": np.rad2deg(self.rpy[:, 0]),
                "pitch_deg": np.rad2deg(self.rpy[:, 1]), "yaw_deg": np.rad2deg(self.rpy[:, 2]),
                "surge_m": self.surge, "sway_m": self.sway, "heave_m": self.heave,
                "v_surge": self.v_surge, "v_sway": self.v_sway, "v_heave": self.v_heave}


def rpy_from_q(q):
    """Roll, pitch, yaw [rad] ``(n, 3)`` of ``q_nb`` ``(n, 4)`` (z-y-x)."""
    q = np.asarray(q, dtype=np.float64)
    return vessel_columns(q, np.zeros((q.shape[0], 3)), np.zeros((q.shape[0], 3)))[0]


def vessel_columns(q_nb, r_n, v_n):
    """Attitude and the vessel-axes displacement of a point, one pass (numba).

    Parameters
    ----------
    q_nb : (n, 4) ndarray
    r_n, v_n : (n, 3) ndarray
        Displacement [m] and velocity [m/s] in the level frame (north, east, down).

    Returns
    -------
    rpy : (n, 3) ndarray
        Roll, pitch, yaw [rad] (z-y-x).
    surge, sway, heave, v_surge, v_sway, v_heave : (n,) ndarray
        [m, m/s]: forward along the yaw, to starboard, up.
    """
    from inscomp._kernels import motion as _k

    out = np.empty((q_nb.shape[0], _k.COL_SIZE))
    _k.vessel_columns(q_nb, r_n, v_n, out)
    return (out[:, _k.COL_RPY:_k.COL_RPY + 3], out[:, _k.COL_SURGE], out[:, _k.COL_SWAY],
            out[:, _k.COL_HEAVE], out[:, _k.COL_V_SURGE], out[:, _k.COL_V_SWAY],
            out[:, _k.COL_V_HEAVE])


def _dcm(q):
    w, x, y, z = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    C = np.empty((q.shape[0], 3, 3))
    C[:, 0, 0] = 1 - 2 * (y * y + z * z)
    C[:, 0, 1] = 2 * (x * y - w * z)
    C[:, 0, 2] = 2 * (x * z + w * y)
    C[:, 1, 0] = 2 * (x * y + w * z)
    C[:, 1, 1] = 1 - 2 * (x * x + z * z)
    C[:, 1, 2] = 2 * (y * z - w * x)
    C[:, 2, 0] = 2 * (x * z - w * y)
    C[:, 2, 1] = 2 * (y * z + w * x)
    C[:, 2, 2] = 1 - 2 * (x * x + y * y)
    return C


#: Length of :func:`mag_heading`'s ``state``.
MAG_STATE = 4


def check_finite_rows(name: str, a, offset: int = 0) -> None:
    """Raise :class:`~inscomp.errors.InputError` naming the first row of ``a`` (n, m) that
    holds a NaN or an infinity (its sample number: ``offset`` plus its row)."""
    bad = ~np.isfinite(a).all(axis=1)
    if bad.any():
        raise InputError(f"Expected finite {name}, got NaN or inf at sample "
                         f"{offset + int(np.argmax(bad))}")


def checked_mag(mag_b, n: int) -> np.ndarray:
    """``mag_b`` as a contiguous float array of shape ``(n, 3)``, finite; raises
    :class:`~inscomp.errors.InputError` naming the sample otherwise."""
    mag_b = np.ascontiguousarray(mag_b, dtype=np.float64)
    if mag_b.ndim != 2 or mag_b.shape != (n, 3):
        raise InputError(f"Expected mag_b of shape ({n}, 3) (one row per sample), got "
                         f"{mag_b.shape}")
    check_finite_rows("mag_b", mag_b)
    return mag_b


def check_mag_used(state) -> None:
    """Raise :class:`~inscomp.errors.InputError` where :func:`mag_heading`'s ``state`` has
    used no sample: the magnetometer read zero, or a vertical field, throughout (a dead or
    unplugged sensor), so that no heading came from it."""
    if state[3] == 0:
        raise InputError("Expected a magnetometer reading a horizontal field, got none: every "
                         "sample is zero or vertical (a dead or unplugged sensor?); without "
                         "--mag-cols the heading is the gyros'")


def mag_heading(q_nb, mag_b, dt: float, tau_s: float, *, delayed: bool = False,
                state=None) -> np.ndarray:
    """The attitude ``q_nb`` (n, 4) (the VRU's: its heading the gyros' alone, from the start)
    with its heading set from the magnetometer: magnetic north.

    Each sample's magnetometer ``mag_b`` (n, 3) (body FRD, any unit; finite:
    :func:`checked_mag`) is turned into the level frame of ``q_nb``; its horizontal part
    points to magnetic north there, so its angle is the heading offset of that frame
    (:func:`inscomp._kernels.motion.level_field`; a sample whose horizontal field is below
    1e-3 of the whole, zero or vertical, is skipped). The offset and its drift (the gyro
    heading's, from the vertical gyro's bias) are tracked by an alpha-beta filter
    (:func:`~inscomp._kernels.motion.track_heading`) whose memory is ``tau_s`` [s]: the
    least-squares line of all samples so far while its gains exceed those of the
    fading-memory filter of that memory (for about the first 2 ``tau_s``), that filter after.
    The magnetometer's noise and the tilt's errors (times the tangent of the field's
    inclination) average out, and the drift leaves no lag. Causal (realtime; ``state``
    (:data:`MAG_STATE`,), zeros to start, carries the filter from chunk to chunk: the bits
    of one call; its last element counts the samples used: :func:`check_mag_used`), or
    ``delayed``: the mean of a forward and a backward run (whole record), each weighted by
    the samples it has seen, up to ``tau_s``. Roll and pitch are unchanged (only the
    heading turns). A magnetometer near steel or motors reads a disturbed field: calibrate
    it first.
    """
    from inscomp._kernels import motion as _k

    q = np.ascontiguousarray(q_nb, dtype=np.float64)
    mag_b = np.ascontiguousarray(mag_b, dtype=np.float64)
    n_full = max(1.0, float(tau_s) / float(dt))
    theta = 1.0 - 1.0 / n_full                     # the fading memory's factor per sample
    alpha, beta = 1.0 - theta * theta, (1.0 - theta) ** 2
    st = np.zeros(MAG_STATE) if state is None else state
    out = np.empty_like(q)
    if not delayed:                                # one pass, no arrays between the steps
        _k.mag_heading_causal(q, mag_b, alpha, beta, n_full, st, out)
        return out
    h = np.empty((q.shape[0], 2))
    _k.level_field(q, mag_b, h)
    fwd = np.empty_like(h)
    _k.track_heading(h, alpha, beta, n_full, st, fwd)
    bwd = np.empty_like(h)
    _k.track_heading(h[::-1].copy(), alpha, beta, n_full, np.zeros(MAG_STATE), bwd)
    fwd += bwd[::-1]
    _k.turn_quaternion(q, fwd, out)
    return out


def to_attitude_frame(r_n, v_n, q_vru, q_nb) -> None:
    """The VRU's displacement and velocity (in place) from its own level frame into that of
    the attitude ``q_nb`` of the output (vqf's). The VRU's north is its own heading origin
    (its heading is the gyros' alone, from the start); vqf's with a magnetometer is magnetic
    north. Each sample is turned about the down axis by the two attitudes' yaw difference
    (:func:`inscomp._kernels.motion.turn_heading`), so that north and east are the output
    attitude's, and surge and sway (along that attitude's heading) are the VRU's own."""
    from inscomp._kernels.motion import turn_heading

    turn_heading(np.ascontiguousarray(q_vru, dtype=np.float64),
                 np.ascontiguousarray(q_nb, dtype=np.float64), r_n, v_n)


def lever_arm_motion(q_nb, omega_b, lever_b, *, mean=None, tau_samples: float | None = None):
    """The lever-arm terms of a point: ``C_nb l_b`` about its mean and ``C_nb (omega x l_b)``.

    Parameters
    ----------
    q_nb : (n, 4) ndarray
    omega_b : (n, 3) ndarray
        Angular rate [rad/s] (the body's rate relative to the level frame; the gyros' rate
        differs from it by the Earth's rate and the biases, ~1e-4 rad/s).
    lever_b : (3,) array_like
        [m], body FRD.
    mean : {"record", "running"}
        About the record's mean (:func:`record_mean`), or about a causal running mean (an
        exponential mean over ``tau_samples`` samples, started at the first value).

    Returns
    -------
    dr_n, dv_n : (n, 3) ndarray
        [m, m/s].
    """
    arm, dv = lever_arm_terms(q_nb, omega_b, lever_b)
    if mean == "record":
        arm -= record_mean(arm)
    else:
        from scipy.signal import lfilter

        a = 1.0 / max(1.0, float(tau_samples))
        zi = (1.0 - a) * arm[0]
        run = np.column_stack([lfilter([a], [1.0, -(1.0 - a)], arm[:, j],
                                       zi=np.array([zi[j]]))[0] for j in range(3)])
        arm = arm - run
    return arm, dv


def lever_arm_terms(q_nb, omega_b, lever_b):
    """``C_nb l_b`` [m] and ``C_nb (omega_b x l_b)`` [m/s] of each sample, ``(n, 3)`` each
    (one numba pass: :func:`inscomp._kernels.motion.lever_arm_terms`)."""
    from inscomp._kernels.motion import lever_arm_terms as _terms

    q = np.ascontiguousarray(q_nb, dtype=np.float64)
    arm, dv = np.empty((q.shape[0], 3)), np.empty((q.shape[0], 3))
    _terms(q, np.ascontiguousarray(omega_b, dtype=np.float64),
           np.ascontiguousarray(lever_b, dtype=np.float64), arm, dv)
    return arm, dv


def record_mean(x) -> np.ndarray:
    """The mean of the rows of ``x`` (n, m), the rows summed one after the other (so that a
    record read in pieces, :mod:`inscomp.motion.spilled`, has the same mean bit for bit)."""
    from inscomp._kernels.motion import column_sums

    sums = np.zeros(x.shape[1])
    column_sums(x, sums)
    return sums / x.shape[0]


def to_vessel_axes(x_n, yaw):
    """Level-frame horizontal vectors as forward (surge) and starboard (sway) along ``yaw``."""
    c, s = np.cos(yaw), np.sin(yaw)
    return x_n[:, 0] * c + x_n[:, 1] * s, -x_n[:, 0] * s + x_n[:, 1] * c


def fft_displacement(a_n, dt: float, *, f_lo_hz: float | None = None, f_hi_hz: float = 2.0):
    """Non-causal double integration in the frequency domain (the usual baseline).

    Parameters
    ----------
    a_n : (n, 3) ndarray
        Earth-frame acceleration [m/s^2] (gravity removed).
    dt : float
        Sample interval [s].
    f_lo_hz : float, optional
        Lower edge of the band [Hz]; default half the peak frequency of the vertical
        acceleration's spectrum between 0.03 and 1 Hz.
    f_hi_hz : float
        Upper edge [Hz].

    Returns
    -------
    r_n, v_n : (n, 3) ndarray
        Displacement [m] and velocity [m/s], zero outside the band.
    """
    n = a_n.shape[0]
    m = 1 << int(math.ceil(math.log2(max(2, n))))
    x = a_n - a_n.mean(axis=0)
    A = np.fft.rfft(x, n=m, axis=0)
    f = np.fft.rfftfreq(m, dt)
    if f_lo_hz is None:
        P = np.abs(A[:, 2]) ** 2
        band = (f > 0.03) & (f < 1.0)
        fp = f[band][np.argmax(P[band])] if band.any() else 0.1
        f_lo_hz = 0.5 * fp
    keep = (f >= f_lo_hz) & (f <= f_hi_hz)
    w = 2.0 * np.pi * np.where(keep, f, 1.0)
    V = np.where(keep[:, None], A / (1j * w[:, None]), 0.0)
    X = np.where(keep[:, None], -A / (w[:, None] ** 2), 0.0)
    return np.fft.irfft(X, n=m, axis=0)[:n], np.fft.irfft(V, n=m, axis=0)[:n]


def fault_text(faults: int, t: float, *, which: str) -> str:
    """The words for ``faults`` (>= 1) the VRU saw in the vertical acceleration, ``which``
    (``"first"`` or ``"last"``) of them detected at ``t`` [s] (``motion``, ``waves`` and
    ``stream`` warn with them)."""
    what = "a fault" if faults == 1 else f"{faults} faults"
    when = "detected" if faults == 1 and which == "last" else f"the {which} detected"
    return (f"the VRU saw {what} in the vertical acceleration (a knock, a jump or a seam of "
            f"two records), {when} at t = {t:.1f} s: the heave is off for up to a few "
            f"minutes after each (docs/motion.md, Limitations)")


#: The odd extension of the zero-phase high-pass at each end [samples]: scipy's pad,
#: 3 x (2 sections + 1).
HP_EDGE = 9


def _zero_phase_highpass(x, dt: float, f_c: float, *, in_place: bool = False):
    """A 2nd-order Butterworth high-pass at ``f_c`` [Hz], forward and backward (scipy's
    ``sosfiltfilt`` with its defaults, in one numba pass over the columns; ``in_place``:
    written over ``x``), its edges blended into the input less its local mean.

    Near either end of the record the filter's output is pulled towards zero (its padding
    takes the end sample for the baseline): over the last 15 s of a delayed heave the error
    was 0.08-0.22 m RMS against 0.015 m inside the record (simulated vessels and buoys of Hs
    2 m), 3-7 times the realtime heave's. Over ``1 / f_c`` from each end the output is
    therefore turned (a raised-cosine weight, 0 at the end sample) into the input less its
    mean over ``2 / f_c`` there: 0.025-0.09 m over the last 15 s. Inside the record the
    numbers are those of the plain filter. (scipy's longer or even padding gained little;
    Gustafsson's initial conditions, ``filtfilt(method="gust")``, did as well as the blend
    but need scipy.signal, half a second of imports.)

    :mod:`inscomp.motion.spilled` runs the same steps over a record in pieces
    (:func:`highpass_plan`, :class:`~inscomp._kernels.motion.FiltFilt`, :func:`blend_edges`).
    """
    from inscomp._kernels.motion import sos_filtfilt

    n = x.shape[0]
    plan = highpass_plan(n, dt, f_c)
    if plan is None:
        return x - record_mean(x)
    sos, zi, m = plan
    head, tail = x[:2 * m].copy(), x[n - 2 * m:].copy()
    out = x if in_place else np.empty(x.shape)
    sos_filtfilt(x, sos, zi, HP_EDGE, out)
    blend_edges(out, head, tail, m)
    return out


def highpass_plan(n: int, dt: float, f_c: float):
    """``(sos, zi, m)`` of :func:`_zero_phase_highpass` for ``n`` samples (``m`` the
    samples of each blended edge), or None where the record is too short or ``f_c`` outside
    ``(0, Nyquist)``: then the record less its mean stands for the filter's output."""
    if not (np.isfinite(f_c) and 0 < f_c < 0.5 / dt) or n < 30:
        return None
    sos, zi = butter2_highpass(f_c, dt)
    return sos, zi, min(n // 4, int(round(1.0 / (f_c * dt))))


def blend_edges(out, head, tail, m: int) -> None:
    """Turn the first and last ``m`` rows of the filtered ``out`` into the input less its
    mean there (``head``, ``tail``: the input's first and last ``2 m`` rows before
    filtering), in place: :func:`_zero_phase_highpass`."""
    if m <= 1:
        return
    n = out.shape[0]
    w = (0.5 - 0.5 * np.cos(np.pi * np.arange(m) / m))[:, None]
    out[:m] = w * out[:m] + (1.0 - w) * (head[:m] - head.mean(axis=0))
    out[n - m:] = w[::-1] * out[n - m:] + (1.0 - w[::-1]) * (tail[m:] - tail.mean(axis=0))


def butter2_highpass(f_c: float, dt: float):
    """The 2nd-order Butterworth high-pass as one second-order section, with the section's
    state for a step input (``scipy.signal.butter(2, f_c, "highpass", fs=1/dt,
    output="sos")`` and ``sosfilt_zi`` of it, in closed form: the bilinear transform with
    pre-warping; scipy.signal costs half a second of imports).

    Parameters
    ----------
    f_c : float
        Cut-off [Hz], ``0 < f_c < 1 / (2 dt)``.
    dt : float
        Sample interval [s].

    Returns
    -------
    sos : (1, 6) ndarray
        ``[b0, b1, b2, 1, a1, a2]``.
    zi : (1, 2) ndarray
        The transposed direct form II state at rest under a constant input of 1 (a
        high-pass has zero gain at DC: ``[b1 + b2, b2]``).
    """
    k = math.tan(math.pi * f_c * dt)
    r2 = math.sqrt(2.0)
    g = 1.0 / (1.0 + r2 * k + k * k)
    sos = np.array([[g, -2.0 * g, g, 1.0, 2.0 * (k * k - 1.0) * g, (1.0 - r2 * k + k * k) * g]])
    zi = np.array([[sos[0, 1] + sos[0, 2], sos[0, 2]]])
    return sos, zi


def motion(f_b, omega_b, dt: float, options: MotionOptions | None = None, *, mag_b=None
           ) -> MotionResult:
    """Attitude and displacement of a point of a body from its IMU.

    Parameters
    ----------
    f_b : (n, 3) array_like
        Specific force [m/s^2], body FRD (a level sensor at rest reads ``[0, 0, -g]``).
    omega_b : (n, 3) array_like
        Angular rate [rad/s], body FRD.
    dt : float
        Sample interval [s] (> 0).
    options : MotionOptions, optional
    mag_b : (n, 3) array_like, optional
        Magnetometer, body FRD, any unit: the heading then is magnetic north's (the VRU's
        through :func:`mag_heading`, over ``settings.mag_tau_s``; the vqf attitudes' their
        own).

    Returns
    -------
    MotionResult

    Raises
    ------
    InputError
        Arrays of the wrong shape, non-finite values, or fewer than 2 samples.
    ConfigError
        Bad options.
    """
    from inscomp.motion.orientation import orientation
    from inscomp.motion.vru import HP_FACTOR, run_vru, vru_delayed

    opts = MotionOptions() if options is None else options
    f_b = np.ascontiguousarray(f_b, dtype=np.float64)
    omega_b = np.ascontiguousarray(omega_b, dtype=np.float64)
    for name, a in (("f_b", f_b), ("omega_b", omega_b)):
        if a.ndim != 2 or a.shape[1] != 3:
            raise InputError(f"Expected {name} of shape (n, 3), got {a.shape}")
        check_finite_rows(name, a)
    if f_b.shape != omega_b.shape or f_b.shape[0] < 2:
        raise InputError(f"Expected f_b and omega_b of the same shape (n >= 2, 3), got "
                         f"{f_b.shape} and {omega_b.shape}")
    if not (math.isfinite(dt) and dt > 0):
        raise InputError(f"Expected a sample interval > 0 s, got {dt!r}")
    if mag_b is not None:
        mag_b = checked_mag(mag_b, f_b.shape[0])
    st = opts.vru_settings()
    delayed = opts.mode == "delayed"
    if delayed and (opts.attitude == "vru" or opts.displacement == "vru"):
        vru_out = vru_delayed(f_b, omega_b, dt, st, delay_s=opts.delay_s, keep_forward=False)[0]
    else:
        vru_out = run_vru(f_b, omega_b, dt, st)
    if opts.attitude == "vru":
        q = vru_out.q_nb
        if mag_b is not None:                  # the heading from the magnetometer
            state = np.zeros(MAG_STATE)
            q = mag_heading(q, mag_b, dt, st.mag_tau_s, delayed=delayed, state=state)
            check_mag_used(state)
    else:
        q = orientation(f_b, omega_b, dt, method=opts.attitude, mode=opts.mode, mag_b=mag_b)
    omega0 = vru_out.omega0
    if opts.displacement == "vru":
        r_n, v_n = vru_out.p_n, vru_out.v_n            # views of the kernel's own output
        if q is not vru_out.q_nb:
            to_attitude_frame(r_n, v_n, vru_out.q_nb, q)
    else:
        C = _dcm(q)
        a_n = np.einsum("kij,kj->ki", C, f_b)
        a_n[:, 2] += G0
        r_n, v_n = fft_displacement(a_n, dt)
    tau = st.stats_tau_s / dt
    if any(opts.lever_arm_m):
        dr, dv = lever_arm_motion(q, omega_b, opts.lever_arm_m,
                                  mean="record" if delayed else "running", tau_samples=tau)
        r_n = r_n + dr
        v_n = v_n + dv
    if delayed and opts.displacement == "vru":
        f_c = HP_FACTOR * omega0 / (2.0 * np.pi)
        # over the kernel's own output (or the sums with the lever arm): nothing else
        # holds them
        r_n = _zero_phase_highpass(r_n, dt, f_c, in_place=True)
        v_n = _zero_phase_highpass(v_n, dt, f_c, in_place=True)
    rpy, surge, sway, heave, v_surge, v_sway, v_heave = vessel_columns(q, r_n, v_n)
    return MotionResult(q_nb=q, rpy=rpy, r_n=r_n, v_n=v_n, surge=surge, sway=sway,
                        heave=heave, v_surge=v_surge, v_sway=v_sway, v_heave=v_heave,
                        omega0=omega0, options=opts, faults=vru_out.faults,
                        first_fault=vru_out.first_fault)
