"""Loosely coupled GNSS/INS fusion: a 15-state error-state Kalman filter and its smoother.

The thesis's discrete error model (eq. 7-8, ``x(t+1) = A x(t) + B w(t)``,
``y(t) = C x(t) + v(t)``) in the form used by navigation filters:

state
    The nominal state is the strapdown solution (position, velocity, attitude) and the
    sensor biases; the filter estimates its error
    ``dx = [dr_n, dv_n, phi, db_a, db_g]`` (15 states, every error = estimate - truth;
    ``C_nb_est = (I - [phi x]) C_nb_true``). See :mod:`inscomp._kernels.eskf` and
    ``docs/navigation.md`` for every block of the model.
prediction
    ``A = Phi = I + F T`` and ``Q_d = G Q G^T T`` on covariance epochs every
    ``cov_interval_s`` (and at every GNSS epoch), with the white-noise densities and the
    bias model (first-order Gauss-Markov with the profile's correlation time, or random
    walk) of a :class:`~inscomp.sensors.profiles.SensorProfile`.
updates
    GNSS antenna position and velocity (``y = C x + v`` with the lever arm in ``C``), each a
    3-dimensional update gated by its normalised innovation squared: a fix whose NIS exceeds
    the chi-square quantile of ``gate_probability`` is rejected (an outlier), unless fixes
    have been rejected for ``gate_reset_s`` (then the next one is accepted: re-acquisition).
    The covariance update is Joseph's form, valid for any gain.
feedback
    Closed loop: each estimated error is removed from the nominal state at once and the
    error state restarts at zero.
outages
    Epochs flagged in ``use`` (the withheld windows) are not used: the filter coasts on the
    INS with its estimated biases, and the covariance grows by the model alone.
smoother
    :func:`smooth` runs the Rauch-Tung-Striebel backward pass over the stored epochs and
    corrects the forward solution.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from inscomp._kernels import eskf as _k
from inscomp._kernels import strapdown as _ks
from inscomp.errors import ConfigError, InputError
from inscomp.nav.strapdown import NavState
from inscomp.sensors.profiles import SensorProfile, load_profile

__all__ = ["FusionConfig", "InitialState", "FusionResult", "fuse", "smooth", "STATE_NAMES",
           "chi2_gate", "euler_sd"]

#: Names of the 15 error states, in order.
STATE_NAMES = ("dr_n", "dr_e", "dr_d", "dv_n", "dv_e", "dv_d", "phi_n", "phi_e", "phi_d",
               "dba_x", "dba_y", "dba_z", "dbg_x", "dbg_y", "dbg_z")
BIAS_MODELS = ("gauss-markov", "random-walk")


def chi2_gate(probability: float, dof: int = 3) -> float:
    """Chi-square quantile used as NIS gate (0 for ``probability`` 0: no gating)."""
    if probability == 0:
        return 0.0
    from scipy.stats import chi2

    return float(chi2.ppf(probability, dof))


@dataclass(frozen=True, kw_only=True)
class FusionConfig:
    """Settings of the filter.

    Parameters
    ----------
    profile : SensorProfile or str
        Sensor figures (a built-in name or a TOML path is loaded).
    lever_arm_b : (3,) array_like
        GNSS antenna relative to the IMU, body frame [m].
    cov_interval_s : float
        Covariance propagation interval [s] (> 0); also at every GNSS epoch.
    bias_model : {"gauss-markov", "random-walk"}
        First-order Gauss-Markov biases with the profile's correlation time (F = -1/tau,
        PSD ``2 sigma^2 / tau``), or random walks with the same PSD (no decay).
    gate_probability : float
        NIS gate as a chi-square probability in [0, 1) (0: no gating).
    gate_reset_s : float
        After fixes have been rejected for this long, accept the next one [s] (> 0).
    use_velocity : bool
        Use GNSS velocities when the record has them.
    sd_pos_floor_m, sd_vel_floor_m_s : float
        Smallest GNSS standard deviations used [m, m/s]: formal standard deviations of RTK
        solutions (1 cm) are optimistic; 2 cm and 5 cm/s are the accuracy of a good RTK
        fix. Ten times these are used when the record gives none.
    gnss_sd_scale : float
        Factor on the GNSS standard deviations (> 0).
    float_sd_scale : float
        Extra factor on the standard deviations of RTK float epochs (Q = 2), and its square
        for worse qualities (>= 1).
    course_yaw_sd_deg : float
        1-sigma of the heading set from a course over ground [deg] (the course uncertainty
        is added).
    noise_scale : float
        Factor on the white-noise densities of the profile (>= 1 covers unmodelled errors:
        vibration, scale factors, misalignment, a time-varying attitude).
    coning, sculling : bool
        Corrections of the mechanization.

    Raises
    ------
    ConfigError
        If a value is out of its domain.
    """

    profile: SensorProfile
    lever_arm_b: np.ndarray = field(default_factory=lambda: np.zeros(3))
    cov_interval_s: float = 0.01
    bias_model: str = "gauss-markov"
    gate_probability: float = 0.9999
    gate_reset_s: float = 2.0
    use_velocity: bool = True
    sd_pos_floor_m: float = 0.02
    sd_vel_floor_m_s: float = 0.05
    gnss_sd_scale: float = 1.0
    float_sd_scale: float = 3.0
    course_yaw_sd_deg: float = 10.0
    noise_scale: float = 2.0
    coning: bool = True
    sculling: bool = True

    def __post_init__(self):
        object.__setattr__(self, "profile", load_profile(self.profile))
        self.profile.require_gyro()
        arm = np.array(self.lever_arm_b, dtype=np.float64).reshape(-1)
        if arm.shape != (3,) or not np.all(np.isfinite(arm)):
            raise ConfigError(f"Expected lever_arm_b of 3 finite numbers [m], got "
                              f"{self.lever_arm_b!r}")
        object.__setattr__(self, "lever_arm_b", arm)
        if not self.cov_interval_s > 0:
            raise ConfigError(f"Expected cov_interval_s > 0, got {self.cov_interval_s!r}")
        if self.bias_model not in BIAS_MODELS:
            raise ConfigError(f"Expected bias_model in {BIAS_MODELS}, got {self.bias_model!r}")
        if not 0 <= self.gate_probability < 1:
            raise ConfigError(f"Expected gate_probability in [0, 1), got {self.gate_probability!r}")
        for name in ("gate_reset_s", "gnss_sd_scale", "sd_pos_floor_m", "sd_vel_floor_m_s",
                     "course_yaw_sd_deg"):
            if not getattr(self, name) > 0:
                raise ConfigError(f"Expected {name} > 0, got {getattr(self, name)!r}")
        for name in ("float_sd_scale", "noise_scale"):
            if not getattr(self, name) >= 1:
                raise ConfigError(f"Expected {name} >= 1, got {getattr(self, name)!r}")

    def params(self) -> np.ndarray:
        """The kernel's parameter vector (see :mod:`inscomp._kernels.eskf`)."""
        acc, gyr = self.profile.accel, self.profile.require_gyro()

        def bias_f(spec):   # -1/tau of a Gauss-Markov bias, 0 for a random walk
            tau = spec.bias_corr_time_s
            return -1.0 / tau if self.bias_model == "gauss-markov" and np.isfinite(tau) else 0.0

        gate = chi2_gate(self.gate_probability)
        return _k.pack_params(
            lever_arm_b=self.lever_arm_b, accel_psd=(self.noise_scale * acc.noise_density) ** 2,
            gyro_psd=(self.noise_scale * gyr.noise_density) ** 2, accel_bias_f=bias_f(acc),
            accel_bias_psd=np.maximum(acc.bias_psd, 1e-30), gyro_bias_f=bias_f(gyr),
            gyro_bias_psd=np.maximum(gyr.bias_psd, 1e-30), gate_pos=gate, gate_vel=gate,
            cov_interval_s=self.cov_interval_s, coning=self.coning, sculling=self.sculling,
            yaw_sd=np.deg2rad(self.course_yaw_sd_deg), gate_reset_s=self.gate_reset_s,
            use_velocity=self.use_velocity)


@dataclass(frozen=True, kw_only=True)
class InitialState:
    """Initial nominal state and its uncertainty.

    Parameters
    ----------
    nav : NavState
        Position, velocity and attitude at ``time``.
    time : float
        [s].
    bias_accel, bias_gyro : (3,) array_like
        Initial bias estimates [m/s^2, rad/s].
    sd : (15,) array_like
        1-sigma of the 15 error states (units of :data:`STATE_NAMES`).
    yaw_known : bool
        False: the heading is set from the first reliable course over ground (until then it
        is not updated).

    Raises
    ------
    InputError
        Wrong shapes or non-positive standard deviations.
    """

    nav: NavState
    time: float
    bias_accel: np.ndarray = field(default_factory=lambda: np.zeros(3))
    bias_gyro: np.ndarray = field(default_factory=lambda: np.zeros(3))
    sd: np.ndarray = field(default_factory=lambda: np.ones(_k.NS))
    yaw_known: bool = True

    def __post_init__(self):
        for name, size in (("bias_accel", 3), ("bias_gyro", 3), ("sd", _k.NS)):
            a = np.array(getattr(self, name), dtype=np.float64).reshape(-1)
            if a.shape != (size,) or not np.all(np.isfinite(a)):
                raise InputError(f"Expected {name} of {size} finite numbers, got {a}")
            object.__setattr__(self, name, a)
        if np.any(self.sd <= 0):
            raise InputError(f"Expected sd > 0, got {self.sd}")


@dataclass(frozen=True, eq=False)
class FusionResult:
    """The filter's (or smoother's) solution on its epochs and its GNSS diagnostics.

    Attributes
    ----------
    time : (N,) ndarray
        Epochs [s] (the covariance epochs).
    lat, lon, height : (N,) ndarray
        IMU position [rad, rad, m].
    v_n : (N, 3) ndarray
        [m/s].
    q_nb : (N, 4) ndarray
        Attitude [w, x, y, z].
    sd : (N, 15) ndarray
        1-sigma of the error states (:data:`STATE_NAMES`).
    bias : (N, 6) ndarray
        Accelerometer [m/s^2] and gyro [rad/s] bias estimates.
    flags : (N,) ndarray of int
        Bits: 1 position update, 2 velocity update, 4 position rejected, 8 velocity
        rejected, 16 heading set from the course, 32 smoother restart, 64 heading not yet
        known (the smoother keeps the filter's solution there).
    gnss_innovation : (m, 6) ndarray
        Position [m] and velocity [m/s] innovations (NED) per GNSS epoch (NaN if unused).
    gnss_nis : (m, 2) ndarray
        NIS of the position and velocity updates.
    gnss_status : (m, 2) ndarray of int
        0 unused (withheld or absent), 1 accepted, 2 rejected, 3 re-acquired, 4 heading.
    gnss_s_diag : (m, 6) ndarray
        Diagonal of the innovation covariance.
    smoothed : bool
        True for the output of :func:`smooth`.
    """

    time: np.ndarray
    lat: np.ndarray
    lon: np.ndarray
    height: np.ndarray
    v_n: np.ndarray
    q_nb: np.ndarray
    sd: np.ndarray
    bias: np.ndarray
    flags: np.ndarray
    gnss_innovation: np.ndarray
    gnss_nis: np.ndarray
    gnss_status: np.ndarray
    gnss_s_diag: np.ndarray
    smoothed: bool = False
    _store: tuple | None = field(default=None, repr=False)

    @property
    def rpy(self) -> np.ndarray:
        """(N, 3) roll, pitch, yaw [rad]."""
        from inscomp.nav.rotations import quat_to_euler

        return quat_to_euler(self.q_nb)

    @property
    def sd_rpy(self) -> np.ndarray:
        """(N, 3) 1-sigma of roll, pitch, yaw [rad] (from the n-frame attitude errors)."""
        return euler_sd(self.rpy, _k.error_blocks(self.sd)[2])


def euler_sd(rpy, sd_phi):
    """1-sigma of Euler angles from the 1-sigma of the n-frame attitude error.

    A small rotation ``phi`` of the n frame changes the Euler angles by ``M^-1 phi`` with
    ``M = [C_z C_y e_x, C_z e_y, e_z]`` (the Euler-rate matrix); correlations between the
    ``phi`` components are neglected.

    Parameters
    ----------
    rpy : (N, 3) ndarray
        [rad].
    sd_phi : (N, 3) ndarray
        [rad].

    Returns
    -------
    (N, 3) ndarray
        [rad] (large near pitch +/-90 deg).
    """
    p, y = rpy[:, 1], rpy[:, 2]          # roll does not enter the mapping
    cp, sp, cy, sy = np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    M = np.zeros((rpy.shape[0], 3, 3))
    M[:, :, 0] = np.stack([cy * cp, sy * cp, -sp], axis=1)
    M[:, :, 1] = np.stack([-sy, cy, np.zeros_like(y)], axis=1)
    M[:, 2, 2] = 1.0
    with np.errstate(divide="ignore", invalid="ignore"):
        Mi = np.linalg.inv(M)
    var = np.einsum("kij,kj->ki", Mi ** 2, sd_phi ** 2)
    return np.sqrt(var)


def _gnss_arrays(gnss, config: FusionConfig, use):
    m = gnss.m
    lla = np.stack([gnss.lat, gnss.lon, gnss.height], axis=1)
    vel = gnss.v_n if (gnss.v_n is not None and config.use_velocity) else np.full((m, 3), np.nan)
    # an epoch's velocity is used whole or not at all (the kernel tests its first component)
    vel = np.where(np.isfinite(vel).all(axis=1, keepdims=True), vel, np.nan)
    vel = np.ascontiguousarray(vel)
    sdp = gnss.sd_pos if gnss.sd_pos is not None else np.full((m, 3), 10 * config.sd_pos_floor_m)
    sdp = np.where(np.isfinite(sdp), sdp, 10 * config.sd_pos_floor_m)
    sdv = gnss.sd_vel if gnss.sd_vel is not None else np.full((m, 3), 10 * config.sd_vel_floor_m_s)
    sdv = np.where(np.isfinite(sdv), sdv, 10 * config.sd_vel_floor_m_s)
    scale = np.full(m, config.gnss_sd_scale)
    if gnss.quality is not None:
        q = gnss.quality
        scale = np.where(q == 2, scale * config.float_sd_scale, scale)
        scale = np.where(q > 2, scale * config.float_sd_scale ** 2, scale)
    sdp = np.maximum(sdp * scale[:, None], config.sd_pos_floor_m)
    sdv = np.maximum(sdv * scale[:, None], config.sd_vel_floor_m_s)
    u = np.ones(m) if use is None else np.asarray(use, dtype=np.float64)
    if u.shape != (m,):
        raise InputError(f"Expected use of shape ({m},), got shape {u.shape}")
    return (np.ascontiguousarray(lla), vel, np.ascontiguousarray(sdp ** 2),
            np.ascontiguousarray(sdv ** 2), np.ascontiguousarray(u))


def fuse(*, time, dtheta_b, dv_b, gnss, initial: InitialState, config: FusionConfig,
         use=None, course=None, store: bool = False) -> FusionResult:
    """Run the error-state Kalman filter forward over a record.

    Parameters
    ----------
    time : (n,) array_like
        End of each IMU interval [s], strictly increasing, after ``initial.time``.
    dtheta_b, dv_b : (n, 3) array_like
        Angle [rad] and velocity [m/s] increments over the intervals, body frame (mounting
        applied, biases not removed).
    gnss : GnssRecord
        Antenna solutions on the same time base.
    initial : InitialState
        State at ``initial.time`` and its uncertainty.
    config : FusionConfig
    use : (m,) array_like of bool, optional
        False for GNSS epochs to withhold (outages); default all used.
    course : (m,) array_like, optional
        Course over ground [rad] per GNSS epoch, NaN where not reliable; used once to set
        the heading when ``initial.yaw_known`` is False.
    store : bool
        Keep what :func:`smooth` needs.

    Returns
    -------
    FusionResult

    Raises
    ------
    InputError
        Shapes that disagree or time that does not increase.
    """
    time = np.ascontiguousarray(time, dtype=np.float64)
    dtheta_b = np.ascontiguousarray(dtheta_b, dtype=np.float64)
    dv_b = np.ascontiguousarray(dv_b, dtype=np.float64)
    n = time.size
    if dtheta_b.shape != (n, 3) or dv_b.shape != (n, 3):
        raise InputError(f"Expected increments of shape ({n}, 3), got {dtheta_b.shape} and "
                         f"{dv_b.shape}")
    dt = np.diff(np.concatenate(([initial.time], time)))
    if not np.all(dt > 0):
        i = int(np.argmax(dt <= 0))
        raise InputError(f"column 'time': expected IMU time increasing from the initial time "
                         f"{initial.time!r}, got {time[i]!r} at index {i}", column="time", row=i)
    lla, vel, rp, rv, u = _gnss_arrays(gnss, config, use)
    m = gnss.m
    crs = np.full(m, np.nan) if course is None else np.ascontiguousarray(course, dtype=np.float64)
    if crs.shape != (m,):
        raise InputError(f"Expected course of shape ({m},), got shape {crs.shape}")
    prm = config.params()
    s0 = initial.nav
    nav = _ks.new_nav_state(s0.lat, s0.lon, s0.height, s0.v_n, s0.q_nb)
    bias = np.concatenate([initial.bias_accel, initial.bias_gyro])
    P = np.diag(initial.sd ** 2)
    fst = _k.new_filter_state(initial.time, initial.yaw_known)
    cap = int(min(n, np.floor((time[-1] - initial.time) / (config.cov_interval_s * (1 - 1e-9))) + m
                  + 2))
    o = _k.RunOutputs.new(cap, m, bool(store))
    nodes = _k.run(time, dt, dtheta_b, dv_b, np.ascontiguousarray(gnss.time), lla, vel, rp, rv, u,
                   crs, nav, bias, P, fst, prm, o.time, o.nav, o.sd, o.bias, o.flag, o.innov,
                   o.nis, o.status, o.sdiag, bool(store), o.P_prior, o.P_post, o.Phi, o.dx)
    if nodes < 0:  # pragma: no cover - the capacity is an upper bound
        raise InputError("internal error: the filter's output arrays were too short")
    sl = slice(0, nodes)
    st = (o.P_prior[sl], o.P_post[sl], o.Phi[sl], o.dx[sl]) if store else None
    lat, lon, height, v_n, q_nb = _ks.nav_fields(o.nav[sl])
    return FusionResult(time=o.time[sl].copy(), lat=lat.copy(), lon=lon.copy(),
                        height=height.copy(), v_n=v_n.copy(), q_nb=q_nb.copy(),
                        sd=o.sd[sl].copy(), bias=o.bias[sl].copy(), flags=o.flag[sl].copy(),
                        gnss_innovation=o.innov, gnss_nis=o.nis, gnss_status=o.status,
                        gnss_s_diag=o.sdiag, _store=st)


def smooth(result: FusionResult) -> FusionResult:
    """Rauch-Tung-Striebel smoothing of a forward run made with ``store=True``.

    Parameters
    ----------
    result : FusionResult
        From :func:`fuse` with ``store=True``.

    Returns
    -------
    FusionResult
        The smoothed solution and 1-sigma (``smoothed=True``); GNSS diagnostics are the
        forward run's.

    Raises
    ------
    InputError
        If the run did not store its covariances.
    """
    from scipy.spatial.transform import Rotation

    from inscomp.nav import earth

    if result._store is None:
        raise InputError("Expected a forward run made with store=True to smooth")
    prior, post, phi, dx = result._store
    N = result.time.size
    e = np.zeros((N, _k.NS))
    sd = np.zeros((N, _k.NS))
    _k.rts(prior, post, phi, dx, result.flags, e, sd)
    dr_n, dv_n, phi_n, db = _k.error_blocks(e)
    dlat, dlon, dh = earth.ned_to_dlla(dr_n, result.lat, result.height)
    rot = Rotation.from_rotvec(phi_n) * Rotation.from_quat(result.q_nb, scalar_first=True)
    return FusionResult(time=result.time, lat=result.lat - dlat, lon=result.lon - dlon,
                        height=result.height - dh, v_n=result.v_n - dv_n,
                        q_nb=rot.as_quat(canonical=True, scalar_first=True), sd=sd,
                        bias=result.bias - db, flags=result.flags,
                        gnss_innovation=result.gnss_innovation, gnss_nis=result.gnss_nis,
                        gnss_status=result.gnss_status, gnss_s_diag=result.gnss_s_diag,
                        smoothed=True)
