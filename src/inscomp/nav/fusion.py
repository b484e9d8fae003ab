"""Loosely coupled GNSS/INS fusion: an error-state Kalman filter (15 to 25 states) and its
smoother.

The thesis's discrete error model (eq. 7-8, ``x(t+1) = A x(t) + B w(t)``,
``y(t) = C x(t) + v(t)``) in the form used by navigation filters:

state
    The nominal state is the strapdown solution (position, velocity, attitude), the sensor
    biases and, as asked, the sensor scale factors (``states=21``), the IMU-to-vehicle
    mounting pitch and yaw (with NHC or an odometer), the odometer's scale factor and the
    IMU-GNSS time offset; the filter estimates their errors (every error = estimate - truth;
    ``C_nb_est = (I - [phi x]) C_nb_true``). See :mod:`inscomp._kernels.eskf` and
    ``docs/navigation.md`` for every block of the model.
prediction
    ``A = Phi = I + F T`` and ``Q_d = G Q G^T T`` on covariance epochs every
    ``cov_interval_s`` (and at every GNSS and odometer epoch), with the white-noise
    densities, bias and scale-factor models (first-order Gauss-Markov with the profile's
    figures, or random walks) of a :class:`~inscomp.sensors.profiles.SensorProfile`, the
    white noise times ``noise_scale`` (1 by default: the profile's own), and
    (``motion_noise``, on by default)
    the noise of the unestimated scale factors and misalignments, which grows with the
    body's rate and specific force.
updates
    GNSS antenna position and velocity (``y = C x + v`` with the lever arm in ``C``), a
    dual-antenna heading, an odometer's forward speed, and the constraints of a
    :class:`~inscomp.nav.vehicle.VehicleModel` (NHC, ZUPT, ZARU). Each is gated by its
    normalised innovation squared (NIS) at the chi-square quantile of ``gate_probability``
    (re-acquisition after ``gate_reset_s`` of rejections) and, below the gate, robustly
    weighted: above the quantile of ``huber_probability`` its ``R`` is inflated by
    ``NIS / k^2`` (Huber). With ``adaptive_r_tau_s`` the ``R`` of each GNSS stream is
    scaled by an on-line estimate from its innovations (never below 1). The covariance
    update is Joseph's form, valid for any gain.
feedback
    Closed loop: each estimated error is removed from the nominal state at once and the
    error state restarts at zero.
outages
    Epochs flagged in ``use`` (the withheld windows) are not used: the filter coasts on the
    INS (and the constraints) with its estimates, and the covariance grows by the model.
smoother
    :func:`smooth` runs the Rauch-Tung-Striebel backward pass over the stored epochs and
    corrects the forward solution.

Long records run in chunks (:class:`FusionRun`: the kernel carries its state, so chunks
give the numbers of one call, bit for bit); the smoother's stored covariances, and the
node outputs, can be spilled to temporary memory-mapped files (anonymous: removed when
released) instead of RAM.
"""

from __future__ import annotations

import tempfile
from dataclasses import dataclass, field

import numpy as np

from inscomp._kernels import eskf as _k
from inscomp._kernels import strapdown as _ks
from inscomp._spill import release as _release
from inscomp.errors import ConfigError, InputError
from inscomp.nav.strapdown import NavState
from inscomp.nav.vehicle import VehicleModel, vehicle_model
from inscomp.sensors.profiles import SensorProfile, load_profile

__all__ = ["FusionConfig", "InitialState", "FusionResult", "FusionRun", "fuse", "smooth",
           "STATE_NAMES", "chi2_gate", "euler_sd", "SPILL_ABOVE_BYTES"]

#: Names of the 15 core error states, in order (:attr:`FusionResult.state_names` gives all).
STATE_NAMES = _k.state_layout().names()
BIAS_MODELS = ("gauss-markov", "random-walk")
STATES = (15, 21)
#: Stored covariances beyond this size go to a temporary file (``spill=None``) [bytes].
SPILL_ABOVE_BYTES = 512 * 2 ** 20
#: Default 1-sigma of a dual-antenna heading [rad] (0.5 deg).
HEADING_SD_RAD = 0.5 * np.pi / 180.0


def chi2_gate(probability: float, dof: int = 3) -> float:
    """Chi-square quantile used as NIS gate (0 for ``probability`` 0: no gating)."""
    if probability == 0:
        return 0.0
    from scipy.stats import chi2

    return float(chi2.ppf(probability, dof))


def _pos(name, v):
    if not (isinstance(v, (int, float)) and np.isfinite(v) and v > 0):
        raise ConfigError(f"Expected {name} > 0, got {v!r}")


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
        Covariance propagation interval [s] (> 0); also at every GNSS and odometer epoch.
    bias_model : {"gauss-markov", "random-walk"}
        First-order Gauss-Markov biases (and scale factors) with ``F = -1/tau`` and the PSD
        ``2 sigma^2 / tau`` of the profile's in-run instability, or random walks with the
        same PSD (default). The Gauss-Markov state's variance decays to the in-run
        ``sigma^2``: it forgets the turn-on part of its initial uncertainty (a constant),
        so a filter started from the turn-on 1-sigma becomes overconfident within ``tau``
        (on the simulated ship, with the profile's own noise, a 60 s outage erred by 2.1
        times its sigma on the mean of 12 seeds); the random walk keeps it (1.6, the rest
        being the heading's start from the course over ground: docs/navigation.md,
        section 11).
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
    sd_float_floor_m, sd_code_floor_m : float
        Smallest position standard deviations of RTK float epochs (Q = 2) and of code
        solutions (Q > 2) [m] (>= 0; default 0: none beyond ``sd_pos_floor_m``): a float
        solution is good to decimetres, not to the centimetres RTKLIB may report, a code
        solution to about a metre.
    reacquire_consistent : bool
        After a rejected fix, accept the next one at once when it agrees with the rejected
        one (their innovations differ by no more than their noise): the fixes are
        self-consistent, so the filter is off (the end of an outage), not the fixes
        (default off).
    reacquire_reset : bool
        Re-acquire a fix far outside the gate by resetting the position (velocity) onto it,
        uncorrelated with the rest (a cut: the smoother does not run through it); default: a
        forced linear update, as before, which the smoother runs through.
    turn_tilt : bool
        Turn the tilt covariance with the heading when a course sets it (default off).
    course_yaw_sd_deg : float
        1-sigma of the heading set from a course over ground [deg].
    noise_scale : float
        Factor on the white-noise densities of the profile (>= 1; default 1: the profile's
        own). The factor 2 of the defaults until 2026-12-17 stood in for the Gauss-Markov
        biases' forgotten turn-on uncertainty and the heading's start from the course over
        ground; with random-walk biases and the profile's own noise every simulated outage
        is as accurate or more (the ship's 60 s: 47.5 m against 60.6 m) and the walk's the
        same (``docs/navigation.md``, section 11).
    coning, sculling : bool
        Corrections of the mechanization.
    states : {15, 21}
        21 adds the accelerometer and gyro scale-factor errors (initial 1-sigma and
        Gauss-Markov 1-sigma the profile's ``scale_factor_error_ppm``).
    scale_factor_corr_time_s : float
        Correlation time of the scale-factor errors [s] (> 0).
    vehicle : VehicleModel or str
        Constraints and aiding (:mod:`inscomp.nav.vehicle`).
    axle_b : (3,) array_like
        Vehicle reference point (middle of the rear axle) relative to the IMU, body frame
        [m]: where NHC and the odometer apply.
    time_offset : bool
        Estimate the IMU-GNSS time offset (added to the IMU time stamps) as a state.
    time_offset_sd_s : float
        Its initial 1-sigma [s] (> 0).
    time_offset_rw_s : float
        Its random walk [s/sqrt(s)] (> 0).
    velocity_latency : bool
        Estimate a further latency of the GNSS velocities (a receiver's filtered velocity
        lags its positions) as a state.
    velocity_latency_sd_s : float
        Its initial 1-sigma [s] (> 0); its random walk is ``time_offset_rw_s``.
    course_max_rate_deg_s : float
        A course over ground sets the heading only while the body turns slower than this
        [deg/s] (> 0; default inf: no limit): in a turn a lagging GNSS velocity and a lever
        arm make the course differ from the heading.
    mount_rw_rad : float
        Random walk of the mounting angles [rad/sqrt(s)] (> 0).
    odometer_scale_rw : float
        Random walk of the odometer's scale factor [1/sqrt(s)] (> 0).
    huber_probability : float
        Robust weighting above the chi-square quantile of this probability, in [0, 1) (0:
        off); below ``gate_probability``.
    adaptive_r_tau_s : float
        Forgetting time of the innovation-scaled R of the GNSS and odometer streams [s]
        (>= 0; 0: off, the default): each stream's R is scaled to keep its NIS median at
        the chi-square median.
    adaptive_r_max, adaptive_r_min : float
        Largest (>= 1) and smallest (in (0, 1]) scale of an innovation-scaled R.
    motion_noise : bool
        Add the process noise of the sensor errors the filter does not estimate, from the
        profile's ``scale_factor_error_ppm`` and ``misalignment_mrad`` and the motion: an
        axis reading ``x`` errs by ``s_i x_i + sum_j m_ij x_j``, of variance ``sigma_s^2
        x_i^2 + sigma_m^2 (|x|^2 - x_i^2)`` per axis, for the mean specific force (gravity
        included) and the mean rate of each covariance interval; with ``states=21`` the
        scale factors are states, and only the misalignments count
        (:func:`inscomp._kernels.eskf.motion_noise`). Default on; see
        ``docs/navigation.md`` (section 11) for what it does on the walk and in the
        simulated drives.
    motion_noise_corr_s : float
        Correlation time of that error as a white noise [s] (>= 0; 0, the default: the
        covariance interval, each interval an independent draw: ``(sigma |dtheta|)^2`` per
        interval, so the noise depends on ``cov_interval_s``).

    Raises
    ------
    ConfigError
        If a value is out of its domain.
    """

    profile: SensorProfile
    lever_arm_b: np.ndarray = field(default_factory=lambda: np.zeros(3))
    cov_interval_s: float = 0.01
    bias_model: str = "random-walk"
    gate_probability: float = 0.9999
    gate_reset_s: float = 2.0
    use_velocity: bool = True
    sd_pos_floor_m: float = 0.02
    sd_vel_floor_m_s: float = 0.05
    gnss_sd_scale: float = 1.0
    float_sd_scale: float = 3.0
    sd_float_floor_m: float = 0.0
    sd_code_floor_m: float = 0.0
    reacquire_consistent: bool = False
    turn_tilt: bool = False
    reacquire_reset: bool = False
    course_yaw_sd_deg: float = 10.0
    noise_scale: float = 1.0
    coning: bool = True
    sculling: bool = True
    states: int = 15
    scale_factor_corr_time_s: float = 3600.0
    vehicle: VehicleModel = field(default_factory=VehicleModel)
    axle_b: np.ndarray = field(default_factory=lambda: np.zeros(3))
    time_offset: bool = False
    time_offset_sd_s: float = 0.1
    time_offset_rw_s: float = 1e-4
    velocity_latency: bool = False
    velocity_latency_sd_s: float = 0.1
    course_max_rate_deg_s: float = np.inf
    mount_rw_rad: float = 1e-5
    odometer_scale_rw: float = 1e-5
    huber_probability: float = 0.0
    adaptive_r_tau_s: float = 0.0
    adaptive_r_max: float = 100.0
    adaptive_r_min: float = 0.1
    motion_noise: bool = True
    motion_noise_corr_s: float = 0.0

    def __post_init__(self):
        object.__setattr__(self, "profile", load_profile(self.profile))
        self.profile.require_gyro()
        object.__setattr__(self, "vehicle", vehicle_model(self.vehicle))
        for name in ("lever_arm_b", "axle_b"):
            arm = np.array(getattr(self, name), dtype=np.float64).reshape(-1)
            if arm.shape != (3,) or not np.all(np.isfinite(arm)):
                raise ConfigError(f"Expected {name} of 3 finite numbers [m], got "
                                  f"{getattr(self, name)!r}")
            object.__setattr__(self, name, arm)
        _pos("cov_interval_s", self.cov_interval_s)
        if self.bias_model not in BIAS_MODELS:
            raise ConfigError(f"Expected bias_model in {BIAS_MODELS}, got {self.bias_model!r}")
        if not 0 <= self.gate_probability < 1:
            raise ConfigError(f"Expected gate_probability in [0, 1), got {self.gate_probability!r}")
        if not 0 <= self.huber_probability < 1:
            raise ConfigError(f"Expected huber_probability in [0, 1), got "
                              f"{self.huber_probability!r}")
        for name in ("gate_reset_s", "gnss_sd_scale", "sd_pos_floor_m", "sd_vel_floor_m_s",
                     "course_yaw_sd_deg", "scale_factor_corr_time_s", "time_offset_sd_s",
                     "velocity_latency_sd_s",
                     "time_offset_rw_s", "mount_rw_rad", "odometer_scale_rw"):
            _pos(name, getattr(self, name))
        for name in ("sd_float_floor_m", "sd_code_floor_m"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and np.isfinite(v) and v >= 0):
                raise ConfigError(f"Expected {name} >= 0 [m], got {v!r}")
        if not (isinstance(self.course_max_rate_deg_s, (int, float))
                and self.course_max_rate_deg_s > 0):
            raise ConfigError(f"Expected course_max_rate_deg_s > 0 (inf: no limit), got "
                              f"{self.course_max_rate_deg_s!r}")
        for name in ("float_sd_scale", "noise_scale", "adaptive_r_max"):
            if not getattr(self, name) >= 1:
                raise ConfigError(f"Expected {name} >= 1, got {getattr(self, name)!r}")
        if not 0 < self.adaptive_r_min <= 1:
            raise ConfigError(f"Expected adaptive_r_min in (0, 1], got {self.adaptive_r_min!r}")
        if not (self.adaptive_r_tau_s >= 0 and np.isfinite(self.adaptive_r_tau_s)):
            raise ConfigError(f"Expected adaptive_r_tau_s >= 0, got {self.adaptive_r_tau_s!r}")
        if not (isinstance(self.motion_noise_corr_s, (int, float))
                and np.isfinite(self.motion_noise_corr_s) and self.motion_noise_corr_s >= 0):
            raise ConfigError(f"Expected motion_noise_corr_s >= 0 [s] (0: the covariance "
                              f"interval), got {self.motion_noise_corr_s!r}")
        if self.states not in STATES:
            raise ConfigError(f"Expected --states 15 or 21, got {self.states!r}")

    def layout(self, *, odometer: bool = False) -> _k.StateLayout:
        """The error-state layout: scale factors with ``states=21``, mounting angles with
        NHC or an odometer, the odometer's scale factor, the time offset."""
        v = self.vehicle
        return _k.state_layout(scale_factors=self.states == 21, mount=v.nhc or odometer,
                               odometer=odometer, time_offset=self.time_offset,
                               velocity_latency=self.velocity_latency)

    def detector(self, rate_hz: float):
        """Window [samples], threshold and per-sample noise ``(sigma_a [m/s^2], sigma_g
        [rad/s])`` of the stationary detector at ``rate_hz``: the profile's white noise at
        that rate (at least the vehicle's floors), the threshold the chi-square quantile of
        ``detector_probability`` with ``6 W`` dof over ``W``."""
        from scipy.stats import chi2

        v = self.vehicle
        gyr = self.profile.require_gyro()
        w = max(2, int(round(v.detector_window_s * rate_hz)))
        sa = max(float(np.max(self.profile.accel.noise_density)) * np.sqrt(rate_hz),
                 v.detector_floor_accel_m_s2)
        sg = max(float(np.max(gyr.noise_density)) * np.sqrt(rate_hz),
                 np.deg2rad(v.detector_floor_gyro_deg_s))
        gamma = float(chi2.ppf(v.detector_probability, 6 * w)) / w
        return w, gamma, sa, sg

    def params(self, layout: _k.StateLayout | None = None, rate_hz: float = 100.0) -> np.ndarray:
        """The kernel's parameter vector (see :mod:`inscomp._kernels.eskf`) for ``layout``
        (default: 15 states) and an IMU at ``rate_hz`` (for the detector)."""
        lay = layout or _k.state_layout()
        acc, gyr = self.profile.accel, self.profile.require_gyro()
        gm = self.bias_model == "gauss-markov"

        def bias_f(spec):   # -1/tau of a Gauss-Markov bias, 0 for a random walk
            tau = spec.bias_corr_time_s
            return -1.0 / tau if gm and np.isfinite(tau) else 0.0

        tau_sf = self.scale_factor_corr_time_s

        def sf(spec):
            s = np.maximum(spec.scale_factor_error_ppm * 1e-6, 1e-6)
            return (-1.0 / tau_sf if gm else 0.0), 2.0 * s ** 2 / tau_sf

        sa_f, sa_psd = sf(acc)
        sg_f, sg_psd = sf(gyr)
        v = self.vehicle
        gate = chi2_gate(self.gate_probability)
        hub = tuple(chi2_gate(self.huber_probability, d) for d in (1, 2, 3))
        w, gamma, s_a, s_g = self.detector(rate_hz)
        return _k.pack_params(
            lever_arm_b=self.lever_arm_b, accel_psd=(self.noise_scale * acc.noise_density) ** 2,
            gyro_psd=(self.noise_scale * gyr.noise_density) ** 2, accel_bias_f=bias_f(acc),
            accel_bias_psd=np.maximum(acc.bias_psd, 1e-30), gyro_bias_f=bias_f(gyr),
            gyro_bias_psd=np.maximum(gyr.bias_psd, 1e-30), gate_pos=gate, gate_vel=gate,
            cov_interval_s=self.cov_interval_s, coning=self.coning, sculling=self.sculling,
            yaw_sd=np.deg2rad(self.course_yaw_sd_deg), gate_reset_s=self.gate_reset_s,
            use_velocity=self.use_velocity, layout=lay, sa_f=sa_f, sa_psd=sa_psd, sg_f=sg_f,
            sg_psd=sg_psd, mount_psd=self.mount_rw_rad ** 2, odo_psd=self.odometer_scale_rw ** 2,
            td_psd=self.time_offset_rw_s ** 2, nhc=v.nhc,
            nhc_var=(v.nhc_sd_m_s[0] ** 2, v.nhc_sd_m_s[1] ** 2), nhc_interval_s=v.nhc_interval_s,
            axle_b=self.axle_b, zupt=v.zupt, det_window=w, det_gamma=gamma, det_sigma_a=s_a,
            det_sigma_g=s_g, zupt_vmax=v.zupt_max_speed_m_s, zupt_var=v.zupt_sd_m_s ** 2,
            zaru_psd=max(float(np.max(gyr.noise_density)) ** 2, 1e-20),
            zupt_interval_s=v.zupt_interval_s, gate_head=chi2_gate(self.gate_probability, 1),
            gate_odo=chi2_gate(self.gate_probability, 1),
            gate_nhc=chi2_gate(self.gate_probability, 2), gate_zupt=gate, huber=hub,
            adapt_tau_s=self.adaptive_r_tau_s, adapt_max=self.adaptive_r_max,
            hold_attitude=v.hold_attitude, tdv_psd=self.time_offset_rw_s ** 2,
            course_max_rate=np.deg2rad(self.course_max_rate_deg_s),
            adapt_clip=chi2_gate(0.99, 1), reacquire_consistent=self.reacquire_consistent,
            adapt_min=self.adaptive_r_min, turn_tilt=self.turn_tilt,
            reacquire_reset=self.reacquire_reset, **self._motion(acc, gyr))

    def _motion(self, acc, gyr) -> dict:
        """The 1-sigma scale-factor and misalignment errors [-] of the motion noise (no
        scale factors with ``states=21``: they are estimated)."""
        if not self.motion_noise:
            return {}
        sf = 0.0 if self.states == 21 else 1e-6
        return {"motion_sf_a": sf * acc.scale_factor_error_ppm,
                "motion_mis_a": acc.misalignment_mrad * 1e-3,
                "motion_sf_g": sf * gyr.scale_factor_error_ppm,
                "motion_mis_g": gyr.misalignment_mrad * 1e-3,
                "motion_tau_s": self.motion_noise_corr_s}

    def initial_extra_sd(self, layout: _k.StateLayout) -> np.ndarray:
        """1-sigma of the optional error states of ``layout``, in order."""
        out = []
        if layout.sa >= 0:
            for spec in (self.profile.accel, self.profile.require_gyro()):
                out += list(np.maximum(spec.scale_factor_error_ppm * 1e-6, 1e-6))
        if layout.mount >= 0:
            out += [np.deg2rad(self.vehicle.mount_sd_deg)] * 2
        if layout.odo >= 0:
            out.append(self.vehicle.odometer_scale_sd)
        if layout.td >= 0:
            out.append(self.time_offset_sd_s)
        if layout.tdv >= 0:
            out.append(self.velocity_latency_sd_s)
        return np.array(out, dtype=np.float64)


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
        1-sigma of the 15 core error states (units of :data:`STATE_NAMES`); the optional
        states take theirs from :meth:`FusionConfig.initial_extra_sd`.
    yaw_known : bool
        False: the heading is set from the first reliable course over ground (until then it
        is not updated).
    cov : (15, 15) array_like, optional
        Full covariance of the core error states (its diagonal replaces ``sd``): the
        correlations an alignment leaves (a levelled tilt error is the accelerometer bias
        over g).

    Raises
    ------
    InputError
        Wrong shapes, non-positive standard deviations, or a covariance that is not
        symmetric positive definite.
    """

    nav: NavState
    time: float
    bias_accel: np.ndarray = field(default_factory=lambda: np.zeros(3))
    bias_gyro: np.ndarray = field(default_factory=lambda: np.zeros(3))
    sd: np.ndarray = field(default_factory=lambda: np.ones(_k.NS))
    yaw_known: bool = True
    cov: np.ndarray | None = None

    def __post_init__(self):
        for name, size in (("bias_accel", 3), ("bias_gyro", 3), ("sd", _k.NS)):
            a = np.array(getattr(self, name), dtype=np.float64).reshape(-1)
            if a.shape != (size,) or not np.all(np.isfinite(a)):
                raise InputError(f"Expected {name} of {size} finite numbers, got {a}")
            object.__setattr__(self, name, a)
        if self.cov is not None:
            c = np.array(self.cov, dtype=np.float64)
            if c.shape != (_k.NS, _k.NS) or not np.all(np.isfinite(c)) \
                    or not np.allclose(c, c.T, rtol=0, atol=0):
                raise InputError(f"Expected cov as a symmetric ({_k.NS}, {_k.NS}) matrix, got "
                                 f"shape {c.shape}")
            try:
                np.linalg.cholesky(c)
            except np.linalg.LinAlgError:
                raise InputError("Expected cov positive definite") from None
            object.__setattr__(self, "cov", c)
            object.__setattr__(self, "sd", np.sqrt(np.diag(c)))
        if np.any(self.sd <= 0):
            raise InputError(f"Expected sd > 0, got {self.sd}")


class _Alloc:
    """Arrays in RAM, or in anonymous temporary files (memory-mapped; the file has no name
    once made, so nothing is left behind, and its pages are the OS's to evict)."""

    def __init__(self, spill: bool, folder=None):
        self.spill = bool(spill)
        self.folder = folder

    def __call__(self, shape, dtype=np.float64):
        if not self.spill or int(np.prod(shape)) == 0:
            return np.empty(shape, dtype=dtype)
        fh = tempfile.TemporaryFile(dir=self.folder)
        try:
            return np.memmap(fh, dtype=dtype, mode="w+", shape=tuple(shape))
        finally:
            fh.close()   # the mapping keeps the (unnamed) file alive


class _Grow:
    """Row-wise growing columns (node outputs), in RAM or spilled: once the allocator spills,
    each column is appended to a temporary file of its own (nothing of it stays in RAM) and
    memory-mapped at the end."""

    def __init__(self, alloc):
        self.alloc = alloc
        self.parts: list = []
        self.files: list | None = None
        self.n = 0

    def _to_files(self, arrays) -> None:
        if self.files is None:
            self.files = [tempfile.TemporaryFile(dir=self.alloc.folder) for _ in arrays]
        for fh, a in zip(self.files, arrays, strict=True):
            np.ascontiguousarray(a).tofile(fh)

    def append(self, arrays):
        if self.alloc.spill:
            for p in self.parts:   # spilling began after these
                self._to_files(p)
            self.parts = []
            self._to_files(arrays)
        else:
            self.parts.append([np.array(a) for a in arrays])
        self.n += len(arrays[0])

    def finish(self, templates):
        if self.files is not None:
            out = []
            for fh, tpl in zip(self.files, templates, strict=True):
                fh.flush()
                shape = (self.n,) + tpl.shape[1:]
                out.append(np.memmap(fh, dtype=tpl.dtype, mode="r+", shape=shape) if self.n
                           else np.empty(shape, tpl.dtype))
                fh.close()   # the mapping keeps the (unnamed) file alive
            self.files = None
            return out
        if self.parts and len(self.parts) == 1 and not self.alloc.spill:
            return self.parts[0]
        out = []
        for j, tpl in enumerate(templates):
            arr = self.alloc((self.n,) + tpl.shape[1:], tpl.dtype)
            i = 0
            for p in self.parts:
                a = p[j]
                arr[i:i + len(a)] = a
                i += len(a)
            out.append(arr)
        self.parts = []
        return out


@dataclass(frozen=True, eq=False)
class SmootherStore:
    """What :func:`smooth` needs: per chunk of nodes the prior and posterior covariances,
    the transition matrices ``(N_c, ns, ns)`` and the corrections ``(N_c, ns)`` (RAM or
    memory-mapped temporary files)."""

    chunks: tuple
    spilled: bool

    def posterior(self) -> np.ndarray:
        """All posterior covariances ``(N, ns, ns)`` in one array (RAM)."""
        return np.concatenate([c[1] for c in self.chunks])

    def prior(self) -> np.ndarray:
        return np.concatenate([c[0] for c in self.chunks])


@dataclass(frozen=True, eq=False)
class FusionResult:
    """The filter's (or smoother's) solution on its epochs and its diagnostics.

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
    sd : (N, ns) ndarray
        1-sigma of the error states (:attr:`state_names`).
    nom : (N, 16) ndarray
        The other estimated quantities (:attr:`bias`, :attr:`scale_factor`, :attr:`mount`,
        :attr:`odometer_scale`, :attr:`time_offset`).
    flags : (N,) ndarray of int
        Bits: 1 position update, 2 velocity update, 4 position rejected, 8 velocity
        rejected, 16 heading set from the course, 32 smoother restart, 64 heading not yet
        known (the smoother keeps the filter's solution there), 128 heading update, 256
        odometer update, 512 NHC update, 1024 stationary, 2048 ZUPT.
    constraint_nis : (N, 3) ndarray
        NIS of the NHC (2 dof), ZUPT (3 dof) and ZARU (3 dof) updates at the epoch (NaN:
        none).
    cov : (N, 12) ndarray
        Upper triangles of the position [m^2] and velocity [m^2/s^2] covariance blocks
        (:attr:`P_pos`, :attr:`P_vel`).
    gnss_innovation : (m, 7) ndarray
        Position [m] and velocity [m/s] innovations (NED) and the heading's [rad] per GNSS
        epoch (NaN if unused).
    gnss_nis : (m, 3) ndarray
        NIS of the position, velocity and heading updates.
    gnss_status : (m, 3) ndarray of int
        0 unused (withheld or absent), 1 accepted, 2 rejected, 3 re-acquired, 4 heading,
        5 accepted with its R inflated by the robust weight.
    gnss_robust : (m, 3) ndarray
        The robust factor on R (1: full weight).
    gnss_s_diag : (m, 7) ndarray
        Diagonal of the innovation covariance.
    odo_innovation, odo_nis : (k,) ndarray
        Per odometer epoch [m/s], NaN if unused.
    odo_status : (k,) ndarray of int
        As ``gnss_status``.
    layout : StateLayout
        The error state's layout.
    smoothed : bool
        True for the output of :func:`smooth`.
    store : SmootherStore or None
        With ``store=True``, what :func:`smooth` needs.
    """

    time: np.ndarray
    lat: np.ndarray
    lon: np.ndarray
    height: np.ndarray
    v_n: np.ndarray
    q_nb: np.ndarray
    sd: np.ndarray
    nom: np.ndarray
    flags: np.ndarray
    constraint_nis: np.ndarray
    cov: np.ndarray
    gnss_innovation: np.ndarray
    gnss_nis: np.ndarray
    gnss_status: np.ndarray
    gnss_robust: np.ndarray
    gnss_s_diag: np.ndarray
    odo_innovation: np.ndarray
    odo_nis: np.ndarray
    odo_status: np.ndarray
    layout: _k.StateLayout
    smoothed: bool = False
    store: SmootherStore | None = field(default=None, repr=False)

    @property
    def state_names(self) -> tuple:
        return self.layout.names()

    #: The per-epoch attributes (axis 0 of length N).
    PER_EPOCH = ("time", "lat", "lon", "height", "v_n", "q_nb", "sd", "nom", "flags",
                 "constraint_nis", "cov")

    def rows(self, index: slice) -> FusionResult:
        """The epochs ``index`` (a slice) of the solution; the per-GNSS and per-odometer
        arrays whole, no smoother store. Views where the arrays allow (memory-mapped
        arrays stay on disk until read)."""
        from dataclasses import replace

        return replace(self, store=None, **{k: getattr(self, k)[index] for k in self.PER_EPOCH})

    def release(self) -> None:
        """Drop the resident pages of the spilled (memory-mapped) per-epoch arrays: read
        again, they come back from their files (nothing changes for arrays in RAM)."""
        _release(*(getattr(self, k) for k in self.PER_EPOCH))


    @property
    def P_pos(self) -> np.ndarray:
        """(N, 3, 3) covariance of the position error (NED) [m^2]."""
        return _k.cov_block(self.cov, _k.COV_POS)

    @property
    def P_vel(self) -> np.ndarray:
        """(N, 3, 3) covariance of the velocity error [m^2/s^2]."""
        return _k.cov_block(self.cov, _k.COV_VEL)

    @property
    def bias(self) -> np.ndarray:
        """(N, 6) accelerometer [m/s^2] and gyro [rad/s] bias estimates."""
        return self.nom[:, _k.NOM_BA:_k.NOM_BA + 6]

    @property
    def scale_factor(self) -> np.ndarray:
        """(N, 6) accelerometer and gyro scale-factor errors [-] (0 with 15 states)."""
        return self.nom[:, _k.NOM_SA:_k.NOM_SA + 6]

    @property
    def mount(self) -> np.ndarray:
        """(N, 2) mounting pitch and yaw of the vehicle frame in the body frame [rad]."""
        return self.nom[:, _k.NOM_MOUNT:_k.NOM_MOUNT + 2]

    @property
    def odometer_scale(self) -> np.ndarray:
        """(N,) odometer scale-factor error [-]."""
        return self.nom[:, _k.NOM_ODO]

    @property
    def time_offset(self) -> np.ndarray:
        """(N,) IMU-GNSS time offset [s] (added to the IMU time)."""
        return self.nom[:, _k.NOM_TD]

    @property
    def velocity_latency(self) -> np.ndarray:
        """(N,) further latency of the GNSS velocities [s]."""
        return self.nom[:, _k.NOM_TDV]

    @property
    def rpy(self) -> np.ndarray:
        """(N, 3) roll, pitch, yaw [rad]."""
        from inscomp.nav.rotations import quat_to_euler

        return quat_to_euler(self.q_nb)

    @property
    def sd_rpy(self) -> np.ndarray:
        """(N, 3) 1-sigma of roll, pitch, yaw [rad] (from the n-frame attitude errors)."""
        return euler_sd(self.rpy, _k.error_blocks(self.sd)[2])

    @property
    def _store(self):
        """(prior, posterior, transition, corrections) in one array each (RAM), or None."""
        if self.store is None:
            return None
        return tuple(np.concatenate([c[i] for c in self.store.chunks]) for i in range(4))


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
    floor = np.full(m, config.sd_pos_floor_m)
    if gnss.quality is not None:
        floor = np.where(gnss.quality == 2, max(config.sd_float_floor_m, config.sd_pos_floor_m),
                         floor)
        floor = np.where(gnss.quality > 2, max(config.sd_code_floor_m, config.sd_pos_floor_m),
                         floor)
    sdp = np.maximum(sdp * scale[:, None], floor[:, None])
    sdv = np.maximum(sdv * scale[:, None], config.sd_vel_floor_m_s)
    u = np.ones(m) if use is None else np.asarray(use, dtype=np.float64)
    if u.shape != (m,):
        raise InputError(f"Expected use of shape ({m},), got shape {u.shape}")
    return (np.ascontiguousarray(lla), vel, np.ascontiguousarray(sdp ** 2),
            np.ascontiguousarray(sdv ** 2), np.ascontiguousarray(u))


def _vector(x, m, name, default=np.nan):
    if x is None:
        return np.full(m, default)
    a = np.ascontiguousarray(np.broadcast_to(np.asarray(x, dtype=np.float64), (m,)))
    if a.shape != (m,):
        raise InputError(f"Expected {name} of shape ({m},), got shape {np.shape(x)}")
    return a.copy()


class FusionRun:
    """The filter run over a record given in consecutive chunks of IMU increments.

    ``FusionRun(...)`` sets up the state; :meth:`feed` runs one chunk (the kernel carries
    its state, so any chunking gives the numbers of one call, bit for bit); :meth:`result`
    returns the :class:`FusionResult`. :func:`fuse` is one call over a whole record.

    Parameters
    ----------
    gnss : GnssRecord
        Antenna solutions on the IMU's time base.
    initial : InitialState
    config : FusionConfig
    use, course : (m,) array_like, optional
        See :func:`fuse`.
    heading : (m,) array_like, optional
        Dual-antenna heading of the body's x axis [rad] per GNSS epoch (NaN: none).
    heading_sd : float or (m,) array_like
        Its 1-sigma [rad] (> 0).
    odometer : Odometer, optional
        Forward-speed measurements (turns on the odometer states).
    store : bool
        Keep what :func:`smooth` needs.
    rate_hz : float
        The IMU's nominal rate [Hz] (the stationary detector's noise per sample).
    spill : bool or None
        Keep stored covariances and node outputs in temporary files (True), in RAM (False),
        or decide by size (None: once the store passes :data:`SPILL_ABOVE_BYTES`).
    spill_above_bytes : int
        Threshold of ``spill=None`` [bytes].

    Raises
    ------
    InputError
        Shapes that disagree.
    """

    def __init__(self, *, gnss, initial: InitialState, config: FusionConfig, use=None,
                 course=None, heading=None, heading_sd=HEADING_SD_RAD, odometer=None,
                 store: bool = False, rate_hz: float = 100.0, spill: bool | None = None,
                 spill_above_bytes: int = SPILL_ABOVE_BYTES):
        self.config = config
        self.store = bool(store)
        m = gnss.m
        self.g_time = np.ascontiguousarray(gnss.time, dtype=np.float64)
        self.lla, self.vel, self.rp, self.rv, self.u = _gnss_arrays(gnss, config, use)
        self.crs = _vector(course, m, "course")
        self.head = _vector(heading, m, "heading")
        hsd = _vector(heading_sd, m, "heading_sd", 1.0)
        if np.any(~(hsd > 0)):
            raise InputError(f"Expected heading_sd > 0 [rad], got {heading_sd!r}")
        self.rhead = hsd ** 2
        if odometer is not None:
            self.d_time = odometer.time
            self.d_speed = odometer.speed_m_s.copy()
            sdo = (odometer.sd_m_s if odometer.sd_m_s is not None
                   else np.full(odometer.k, config.vehicle.odometer_sd_m_s))
            self.d_var = np.ascontiguousarray(sdo ** 2)
        else:
            self.d_time, self.d_speed, self.d_var = np.zeros(0), np.zeros(0), np.zeros(0)
        self.layout = config.layout(odometer=odometer is not None)
        self.prm = config.params(self.layout, rate_hz)
        s0 = initial.nav
        self.nav = _ks.new_nav_state(s0.lat, s0.lon, s0.height, s0.v_n, s0.q_nb)
        self.nom = _k.new_nominal(initial.bias_accel, initial.bias_gyro)
        sd0 = np.concatenate([initial.sd, config.initial_extra_sd(self.layout)])
        self.P = np.diag(sd0 ** 2)
        if initial.cov is not None:
            self.P[:_k.NS, :_k.NS] = initial.cov
        self.fst = _k.new_filter_state(initial.time, initial.yaw_known, nav=self.nav, P=self.P,
                                       prm=self.prm)
        self.det = _k.new_detector(int(self.prm[_k.PRM_DET_W]))
        self.t_last = float(initial.time)
        ns = self.layout.ns
        self.node_bytes = 3 * ns * ns * 8 + ns * 8 if self.store else 0
        self.spill_above = int(spill_above_bytes)
        self.spill = spill
        self.alloc = _Alloc(bool(spill))
        self.nodes = _Grow(self.alloc)
        self.stored: list = []
        self.stored_bytes = 0
        o = _k.RunOutputs.new(0, m, False, ns, self.d_time.size)
        self.gnss_out = o.gnss_arrays()
        self.odo_out = o.odo_arrays()

    def _switch_spill(self, more_nodes: int):
        if self.spill is None and not self.alloc.spill and self.store \
                and self.stored_bytes + more_nodes * self.node_bytes > self.spill_above:
            self.alloc.spill = True

    def feed(self, time, dtheta_b, dv_b) -> int:
        """Run one chunk of IMU increments (``time`` (n,) after the previous chunk's, the
        increments (n, 3) as in :func:`fuse`); returns the nodes it wrote."""
        time = np.ascontiguousarray(time, dtype=np.float64)
        dtheta_b = np.ascontiguousarray(dtheta_b, dtype=np.float64)
        dv_b = np.ascontiguousarray(dv_b, dtype=np.float64)
        n = time.size
        if dtheta_b.shape != (n, 3) or dv_b.shape != (n, 3):
            raise InputError(f"Expected increments of shape ({n}, 3), got {dtheta_b.shape} and "
                             f"{dv_b.shape}")
        if n == 0:
            return 0
        dt = np.diff(np.concatenate(([self.t_last], time)))
        if not np.all(dt > 0):
            i = int(np.argmax(dt <= 0))
            raise InputError(f"column 'time': expected IMU time increasing from "
                             f"{self.t_last!r}, got {time[i]!r} at index {i}", column="time",
                             row=i)
        T_cov = self.config.cov_interval_s
        t_cov = self.fst[_k.FST_T_COV]
        span = time[-1] - t_cov
        g_in = int(np.sum((self.g_time > t_cov) & (self.g_time <= time[-1])))
        d_in = int(np.sum((self.d_time > t_cov) & (self.d_time <= time[-1])))
        cap = int(min(n, np.floor(span / (T_cov * (1 - 1e-9))) + g_in + d_in + 2))
        self._switch_spill(cap)
        o = _k.RunOutputs.new(cap, 0, self.store, self.layout.ns, 0, alloc=self.alloc)
        k = _k.run(time, dt, dtheta_b, dv_b, self.g_time, self.lla, self.vel, self.rp, self.rv,
                   self.u, self.crs, self.head, self.rhead, self.d_time, self.d_speed,
                   self.d_var, self.nav, self.nom, self.P, self.fst, self.det, self.prm,
                   *o.node_arrays(), *self.gnss_out, *self.odo_out, self.store,
                   *o.store_arrays())
        if k < 0:  # pragma: no cover - the capacity is an upper bound
            raise InputError("internal error: the filter's output arrays were too short")
        self.t_last = float(time[-1])
        self.nodes.append([a[:k] for a in o.node_arrays()])
        if self.store:
            self.stored.append(tuple(a[:k] for a in o.store_arrays()))
            self.stored_bytes += k * self.node_bytes
            _release(*o.store_arrays())
        return k

    def result(self) -> FusionResult:
        """The solution so far (call once, after the last chunk)."""
        ns = self.layout.ns
        tpl = _k.RunOutputs.new(1, 0, False, ns, 0).node_arrays()
        t, nav, sd, nom, flag, cnis, cov = self.nodes.finish(tpl)
        lat, lon, height, v_n, q_nb = _ks.nav_fields(nav)
        innov, nis, status, rfac, sdiag = self.gnss_out
        oi, on, os_ = self.odo_out
        st = SmootherStore(tuple(self.stored), self.alloc.spill) if self.store else None
        return FusionResult(time=t, lat=lat, lon=lon, height=height, v_n=v_n, q_nb=q_nb, sd=sd,
                            nom=nom, flags=flag, constraint_nis=cnis, cov=cov,
                            gnss_innovation=innov,
                            gnss_nis=nis, gnss_status=status, gnss_robust=rfac,
                            gnss_s_diag=sdiag, odo_innovation=oi, odo_nis=on, odo_status=os_,
                            layout=self.layout, store=st)


def fuse(*, time, dtheta_b, dv_b, gnss, initial: InitialState, config: FusionConfig,
         use=None, course=None, heading=None, heading_sd=HEADING_SD_RAD, odometer=None,
         store: bool = False, rate_hz: float | None = None, spill: bool | None = None,
         chunk_samples: int | None = None) -> FusionResult:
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
    heading, heading_sd : optional
        Dual-antenna heading [rad] per GNSS epoch and its 1-sigma [rad] (see
        :class:`FusionRun`).
    odometer : Odometer, optional
        Forward-speed measurements.
    store : bool
        Keep what :func:`smooth` needs.
    rate_hz : float, optional
        Nominal IMU rate [Hz] (default: from the median step).
    spill : bool or None
        See :class:`FusionRun`.
    chunk_samples : int, optional
        Run the kernel over chunks of this many samples (the same numbers).

    Returns
    -------
    FusionResult

    Raises
    ------
    InputError
        Shapes that disagree or time that does not increase.
    """
    time = np.ascontiguousarray(time, dtype=np.float64)
    if time.ndim != 1 or time.size == 0:
        raise InputError(f"Expected a non-empty (n,) time, got shape {time.shape}")
    if rate_hz is None:
        d = np.diff(np.concatenate(([initial.time], time)))
        rate_hz = 1.0 / float(np.median(d)) if np.median(d) > 0 else 100.0
    run = FusionRun(gnss=gnss, initial=initial, config=config, use=use, course=course,
                    heading=heading, heading_sd=heading_sd, odometer=odometer, store=store,
                    rate_hz=rate_hz, spill=spill)
    dtheta_b = np.asarray(dtheta_b, dtype=np.float64)
    dv_b = np.asarray(dv_b, dtype=np.float64)
    if dtheta_b.shape != (time.size, 3) or dv_b.shape != (time.size, 3):
        raise InputError(f"Expected increments of shape ({time.size}, 3), got "
                         f"{dtheta_b.shape} and {dv_b.shape}")
    step = time.size if not chunk_samples else max(1, int(chunk_samples))
    for a in range(0, time.size, step):
        run.feed(time[a:a + step], dtheta_b[a:a + step], dv_b[a:a + step])
    return run.result()


def smooth(result: FusionResult) -> FusionResult:
    """Rauch-Tung-Striebel smoothing of a forward run made with ``store=True``.

    The backward pass runs chunk by chunk over the stored nodes (the smoothed arrays are
    spilled like the store).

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

    if result.store is None:
        raise InputError("Expected a forward run made with store=True to smooth")
    ns = result.layout.ns
    N = result.time.size
    alloc = _Alloc(result.store.spilled)
    lat, lon, height = alloc((N,)), alloc((N,)), alloc((N,))
    v_n, q_nb, sd, nom = alloc((N, 3)), alloc((N, 4)), alloc((N, ns)), alloc(result.nom.shape)
    cov = alloc((N, _k.COV_SIZE))
    carry = np.zeros(2, dtype=np.int64)
    c_Ps, c_e = np.zeros((ns, ns)), np.zeros(ns)
    c_Pp, c_Phi, c_dx = np.zeros((ns, ns)), np.zeros((ns, ns)), np.zeros(ns)
    pairs = _k.error_to_nominal(result.layout)
    ie = np.array([p[0] for p in pairs])
    inom = np.array([p[1] for p in pairs])
    b = N
    for prior, post, phi, dx in reversed(result.store.chunks):
        a = b - post.shape[0]
        sl = slice(a, b)
        e = np.zeros((b - a, ns))
        s = np.zeros((b - a, ns))
        cv = np.zeros((b - a, _k.COV_SIZE))
        _k.rts(prior, post, phi, dx, np.ascontiguousarray(result.flags[sl]), e, s, cv, carry,
               c_Ps, c_e, c_Pp, c_Phi, c_dx)
        cov[sl] = cv
        dr_n, dv, phi_n, _ = _k.error_blocks(e)
        dlat, dlon, dh = earth.ned_to_dlla(dr_n, result.lat[sl], result.height[sl])
        lat[sl] = result.lat[sl] - dlat
        lon[sl] = result.lon[sl] - dlon
        height[sl] = result.height[sl] - dh
        v_n[sl] = result.v_n[sl] - dv
        rot = Rotation.from_rotvec(phi_n) * Rotation.from_quat(result.q_nb[sl], scalar_first=True)
        q_nb[sl] = rot.as_quat(canonical=True, scalar_first=True)
        sd[sl] = s
        nm = np.array(result.nom[sl])
        nm[:, inom] -= e[:, ie]
        nom[sl] = nm
        _release(prior, post, phi, dx, lat, lon, height, v_n, q_nb, sd, nom, cov)
        result.release()
        b = a
    return FusionResult(time=result.time, lat=lat, lon=lon, height=height, v_n=v_n, q_nb=q_nb,
                        sd=sd, nom=nom, flags=result.flags, constraint_nis=result.constraint_nis,
                        cov=cov,
                        gnss_innovation=result.gnss_innovation, gnss_nis=result.gnss_nis,
                        gnss_status=result.gnss_status, gnss_robust=result.gnss_robust,
                        gnss_s_diag=result.gnss_s_diag, odo_innovation=result.odo_innovation,
                        odo_nis=result.odo_nis, odo_status=result.odo_status,
                        layout=result.layout, smoothed=True)
