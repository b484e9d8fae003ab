"""Initial alignment: levelling, gyrocompassing, heading from a course over ground.

Levelling
    At rest the accelerometers read ``f_b = C_bn [0, 0, -g]``; with the specific force
    averaged over a static window, ``roll = atan2(-f_y, -f_z)`` and
    ``pitch = atan2(f_x, sqrt(f_y^2 + f_z^2))``. An accelerometer bias ``b`` tilts the
    result by about ``b / g`` [rad].
Gyrocompassing
    At rest the gyros read the Earth rate, ``omega_ib_b = C_bn omega_ie_n``. Rotated by the
    levelling into the local-level frame, ``omega_l = [Omega cos(lat) cos(yaw),
    -Omega cos(lat) sin(yaw), -Omega sin(lat)]``, hence ``yaw = atan2(-omega_l_y,
    omega_l_x)``. A gyro bias ``b_g`` gives a heading error of about
    ``b_g / (Omega cos(lat))``: 1 deg/h costs about 5 degrees at mid latitudes, so only
    tactical-grade gyros can find north; :func:`gyrocompass_sd` predicts it from a profile.
Heading from a course
    A vehicle that moves forward has its heading equal to its course over ground
    ``atan2(v_E, v_N)`` (no sideslip); :func:`course_over_ground` gives it, with its
    1-sigma, from GNSS velocities or from differenced positions.

:func:`static_alignment` chains these on the first static window of a record: levelling,
gyrocompass if the profile allows it, otherwise the gyro biases from the window (the
Earth rate removed as far as it is known) and the heading left to a given value or to the
course once moving.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from inscomp.errors import InputError
from inscomp.nav import earth
from inscomp.records import nominal_dt
from inscomp.sensors.profiles import SensorProfile

__all__ = ["level", "gyrocompass", "gyrocompass_sd", "detect_static", "course_over_ground",
           "Alignment", "static_alignment"]


def level(f_b_mean):
    """Roll and pitch from the mean specific force of a static sensor.

    Parameters
    ----------
    f_b_mean : (3,) array_like
        Mean specific force [m/s^2], body FRD (about ``[0, 0, -g]`` when level).

    Returns
    -------
    roll, pitch : float
        [rad].

    Raises
    ------
    InputError
        If the specific force is not finite or too small to define the vertical.
    """
    f = np.asarray(f_b_mean, dtype=np.float64)
    if f.shape != (3,) or not np.all(np.isfinite(f)) or np.linalg.norm(f) < 1.0:
        raise InputError(f"Expected a finite mean specific force of about g [m/s^2] for "
                         f"levelling, got {f}")
    roll = float(np.arctan2(-f[1], -f[2]))
    pitch = float(np.arctan2(f[0], np.hypot(f[1], f[2])))
    return roll, pitch


def gyrocompass(f_b_mean, omega_ib_b_mean):
    """Roll, pitch and yaw of a static sensor from accelerometers and gyros.

    Parameters
    ----------
    f_b_mean : (3,) array_like
        Mean specific force [m/s^2].
    omega_ib_b_mean : (3,) array_like
        Mean angular rate [rad/s] (the Earth rate plus the gyro biases).

    Returns
    -------
    (3,) ndarray
        Roll, pitch, yaw [rad].
    """
    from inscomp.nav.rotations import euler_to_dcm

    roll, pitch = level(f_b_mean)
    C_lb = euler_to_dcm([roll, pitch, 0.0])
    w_l = C_lb @ np.asarray(omega_ib_b_mean, dtype=np.float64)
    return np.array([roll, pitch, float(np.arctan2(-w_l[1], w_l[0]))])


def gyrocompass_sd(lat: float, profile: SensorProfile, duration_s: float) -> float:
    """Predicted 1-sigma heading error of gyrocompassing [rad].

    Parameters
    ----------
    lat : float
        Latitude [rad].
    profile : SensorProfile
        Gyro turn-on bias, bias instability and noise density.
    duration_s : float
        Length of the static window [s].

    Returns
    -------
    float
        ``sqrt(b_on^2 + b_in^2 + N^2 / T) / (Omega cos(lat))`` [rad] (infinite at the
        poles or without gyros).
    """
    gyro = profile.gyro
    if gyro is None or not duration_s > 0:
        return float("inf")
    horizontal = earth.OMEGA_IE * abs(np.cos(lat))
    if horizontal <= 0:
        return float("inf")
    b = np.sqrt(np.max(gyro.turn_on_bias) ** 2 + np.max(gyro.bias_instability) ** 2
                + np.max(gyro.noise_density) ** 2 / duration_s)
    return float(b / horizontal)


def detect_static(time, f_b, omega_ib_b, profile: SensorProfile, *, window_s: float = 1.0,
                  factor: float = 4.0, min_s: float = 0.5) -> int:
    """Number of samples of the static period at the start of a record.

    A window is static when the standard deviation of every accelerometer and gyro axis is
    below ``factor`` times what the profile's white noise gives at that rate (with floors
    of 0.02 m/s^2 and 0.2 deg/s for sensors that are quieter than their vibration).

    Parameters
    ----------
    time : (n,) ndarray
        [s].
    f_b, omega_ib_b : (n, 3) ndarray
        [m/s^2], [rad/s].
    profile : SensorProfile
        Noise densities.
    window_s : float
        Window length [s].
    factor : float
        Threshold in noise standard deviations.
    min_s : float
        Shortest static period reported [s]; shorter ones count as none.

    Returns
    -------
    int
        Samples from the start that are static (0 if the record starts moving).
    """
    n = time.shape[0]
    if n < 3:
        return 0
    dt = nominal_dt(time)
    fs = 1.0 / dt
    sa = max(factor * float(np.max(profile.accel.noise_density)) * np.sqrt(fs), 0.02)
    sg = max(factor * float(np.max(profile.require_gyro().noise_density)) * np.sqrt(fs),
             np.deg2rad(0.2))
    w = max(3, int(round(window_s * fs)))
    end = 0
    for a in range(0, n - w + 1, max(1, w // 2)):
        fa = f_b[a:a + w]
        ga = omega_ib_b[a:a + w]
        if np.all(fa.std(axis=0) < sa) and np.all(ga.std(axis=0) < sg):
            end = a + w
        else:
            break
    return end if end * dt >= min_s else 0


def course_over_ground(v_n=None, sd_vel=None, *, time=None, lat=None, lon=None, height=None,
                       min_speed_m_s: float = 1.0):
    """Course over ground [rad] and its 1-sigma, where the motion defines one.

    From velocities when given, else from central differences of positions.

    Parameters
    ----------
    v_n : (m, 3) ndarray, optional
        NED velocity [m/s] (NaN rows: none).
    sd_vel : (m, 3) ndarray, optional
        Its 1-sigma [m/s] (default 0.1 m/s).
    time, lat, lon, height : (m,) ndarray, optional
        Epochs [s], [rad], [rad], [m] for the position differences.
    min_speed_m_s : float
        Horizontal speed below which no course is given [m/s].

    Returns
    -------
    course : (m,) ndarray
        [rad], NaN where the speed is below ``min_speed_m_s`` or the speed is not at least
        five times its uncertainty.
    sd : (m,) ndarray
        1-sigma [rad].

    Raises
    ------
    InputError
        If neither velocities nor positions are given.
    """
    if v_n is None:
        if time is None or lat is None or lon is None:
            raise InputError("Expected GNSS velocities or positions to compute a course")
        m = time.size
        v_n = np.full((m, 3), np.nan)
        if m >= 3:
            r = earth.dlla_to_ned(lat - lat[0], lon - lon[0], np.zeros(m), lat[0],
                                  0.0 if height is None else height[0])
            dt = time[2:] - time[:-2]
            v_n[1:-1, :2] = (r[2:, :2] - r[:-2, :2]) / dt[:, None]
            ok = dt < 3.0 * np.median(np.diff(time))
            v_n[1:-1][~ok] = np.nan
        sd_vel = np.full((m, 3), 0.1)
    vh = np.hypot(v_n[:, 0], v_n[:, 1])
    sdv = np.full(v_n.shape, 0.1) if sd_vel is None else np.where(np.isfinite(sd_vel), sd_vel, 0.1)
    sdh = np.hypot(sdv[:, 0], sdv[:, 1]) / np.sqrt(2.0)
    with np.errstate(invalid="ignore", divide="ignore"):
        course = np.arctan2(v_n[:, 1], v_n[:, 0])
        sd = sdh / vh
        ok = (vh >= min_speed_m_s) & (vh > 5.0 * sdh) & np.isfinite(vh)
    return np.where(ok, course, np.nan), np.where(ok, sd, np.nan)


@dataclass(frozen=True, kw_only=True)
class Alignment:
    """Result of :func:`static_alignment`.

    Attributes
    ----------
    rpy : (3,) ndarray
        Roll, pitch, yaw [rad] (yaw 0 when ``yaw_known`` is False).
    sd_rpy : (3,) ndarray
        1-sigma of roll, pitch, yaw [rad].
    yaw_known : bool
        False: the heading waits for a course over ground.
    gyro_bias : (3,) ndarray
        Initial gyro bias estimate [rad/s] (zeros when none was made).
    sd_gyro_bias : (3,) ndarray
        Its 1-sigma [rad/s].
    static_samples : int
        Length of the static window used (0: none).
    method : str
        ``"gyrocompass"``, ``"given"`` or ``"course"`` (heading), with ``"+static-bias"``
        when the gyro biases came from the static window.
    """

    rpy: np.ndarray
    sd_rpy: np.ndarray
    yaw_known: bool
    gyro_bias: np.ndarray
    sd_gyro_bias: np.ndarray
    static_samples: int
    method: str


def static_alignment(time, f_b, omega_ib_b, *, lat: float, profile: SensorProfile,
                     heading: float | None = None, max_heading_sd: float = np.deg2rad(10.0),
                     level_window_s: float = 1.0) -> Alignment:
    """Align on the start of a record.

    Parameters
    ----------
    time : (n,) ndarray
        [s].
    f_b, omega_ib_b : (n, 3) ndarray
        Body-frame specific force [m/s^2] and rate [rad/s] (mounting already applied).
    lat : float
        Latitude [rad].
    profile : SensorProfile
        Sensor figures (turn-on bias, noise).
    heading : float, optional
        Known initial heading [rad]; overrides gyrocompassing.
    max_heading_sd : float
        Gyrocompass only if its predicted 1-sigma is below this [rad].
    level_window_s : float
        Without a static period, the window at the start that is averaged for levelling [s].

    Returns
    -------
    Alignment

    Raises
    ------
    InputError
        If the record is too short or the specific force does not define the vertical.
    """
    gyro = profile.require_gyro()
    n = time.shape[0]
    n_static = detect_static(time, f_b, omega_ib_b, profile)
    dt = nominal_dt(time)
    if n_static:
        sel = slice(0, n_static)
        T = n_static * dt
    else:
        k = max(2, min(n, int(round(level_window_s / dt))))
        sel = slice(0, k)
        T = k * dt
    f_mean = f_b[sel].mean(axis=0)
    w_mean = omega_ib_b[sel].mean(axis=0)
    roll, pitch = level(f_mean)
    g = float(earth.normal_gravity(lat, 0.0))
    # levelling error: accelerometer turn-on bias over g (plus noise), or, when moving,
    # a generous 5 degrees for the unknown accelerations
    sd_level = float(np.hypot(np.max(profile.accel.turn_on_bias) / g,
                              np.max(profile.accel.noise_density) / np.sqrt(T) / g))
    if not n_static:
        sd_level = max(sd_level, np.deg2rad(5.0))
    sd_bg = np.full(3, float(np.hypot(np.max(gyro.turn_on_bias), np.max(gyro.bias_instability))))
    bias = np.zeros(3)
    method = "course"
    yaw, sd_yaw, known = 0.0, np.pi, False
    gc_sd = gyrocompass_sd(lat, profile, T) if n_static else np.inf
    if heading is not None:
        yaw, sd_yaw, known, method = float(heading), np.deg2rad(2.0), True, "given"
    elif gc_sd <= max_heading_sd:
        yaw = float(gyrocompass(f_mean, w_mean)[2])
        sd_yaw, known, method = gc_sd, True, "gyrocompass"
    if n_static and method != "gyrocompass":
        # gyro biases from the static window: the Earth rate is removed where it is known
        # (all of it with a heading; otherwise its vertical part, the horizontal part then
        # adds Omega cos(lat) to the uncertainty)
        from inscomp.nav.rotations import euler_to_dcm

        C_nb = euler_to_dcm([roll, pitch, yaw])
        w_ie = earth.omega_ie_n(lat)
        if not known:
            w_ie = np.array([0.0, 0.0, w_ie[2]])
        bias = w_mean - C_nb.T @ w_ie
        extra = 0.0 if known else earth.OMEGA_IE * abs(np.cos(lat))
        sd_bg = np.full(3, float(np.sqrt(np.max(gyro.noise_density) ** 2 / T
                                         + np.max(gyro.bias_instability) ** 2 + extra ** 2)))
        method += "+static-bias"
    return Alignment(rpy=np.array([roll, pitch, yaw]),
                     sd_rpy=np.array([sd_level, sd_level, sd_yaw]),
                     yaw_known=known, gyro_bias=bias, sd_gyro_bias=sd_bg,
                     static_samples=int(n_static), method=method)
