"""GNSS/INS navigation chain: align -> fuse -> smooth, with GNSS withheld in outages.

A thin layer over :mod:`inscomp.nav.align`, :mod:`inscomp.nav.fusion` and
:mod:`inscomp.nav.outages`; every algorithm lives there. Scoring is in
:mod:`inscomp.nav.score`, the report in :mod:`inscomp.report.nav`.

Time windows (``--outage``) are seconds from the first IMU sample. Withheld GNSS epochs are
kept in the result for scoring: :func:`inscomp.nav.score.score_withheld` compares the
solution, moved to the antenna, with the withheld epochs of a given quality.

The solution is the IMU's (the body origin); positions, velocities and attitude are given
on the filter's covariance epochs.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from inscomp.errors import ConfigError, InputError
from inscomp.nav.outages import outage_windows, withheld_mask

__all__ = ["NavOptions", "NavResult", "navigate", "nav_columns",
           "OUTAGE_COMPENSATIONS"]

OUTAGE_COMPENSATIONS = ("none", "constant", "periodic")


def _check_imu(rec, *, max_gap_s: float) -> float:
    """Finite values, strictly increasing time, no gap above ``max_gap_s``; the median step."""
    from inscomp.validate import check_finite

    check_finite(rec.f_b, rec.columns, rec.time, row_offset=rec.row_offset)
    check_finite(rec.omega_ib_b, ("gx", "gy", "gz"), rec.time, row_offset=rec.row_offset)
    check_finite(rec.time, ["time"], None, row_offset=rec.row_offset)
    d = np.diff(rec.time)
    if np.any(d <= 0):
        i = int(np.argmax(d <= 0)) + 1
        what = ("a duplicate time stamp" if d[i - 1] == 0
                else f"{rec.time[i]!r} after {rec.time[i - 1]!r}")
        raise InputError(f"{rec.source}: column 'time': expected strictly increasing time, got "
                         f"{what} at {rec.where(i)}", column="time",
                         row=i + rec.row_offset if rec.row_offset else i, time=float(rec.time[i]))
    big = d > max_gap_s
    if big.any():
        i = int(np.argmax(big)) + 1
        raise InputError(f"{rec.source}: column 'time': expected IMU steps of at most "
                         f"{max_gap_s:g} s, got a gap of {d[i - 1]:.6g} s at {rec.where(i)}",
                         column="time", row=i + rec.row_offset if rec.row_offset else i,
                         time=float(rec.time[i]))
    return float(np.median(d))


# ---------------------------------------------------------------------------------------
# The chain
# ---------------------------------------------------------------------------------------

@dataclass(frozen=True, kw_only=True)
class NavOptions:
    """Options of :func:`navigate`.

    Parameters
    ----------
    profile : str or SensorProfile
        Sensor profile (built-in name or TOML path).
    imu_rpy_deg : (3,) tuple of float
        Mounting: roll, pitch, yaw of the IMU's axes relative to the body [deg]
        (``f_b = C_bs f_s`` with ``C_bs = R_z(yaw) R_y(pitch) R_x(roll)``).
    lever_arm_m : (3,) tuple of float
        GNSS antenna relative to the IMU, body frame [m].
    sampling : {"mean", "point"}, optional
        How IMU samples are turned into increments (:func:`inscomp.nav.strapdown.
        increments_from_rates`); default ``mean`` (the CLI uses ``point`` for raw logs).
    outages : tuple of (float, float)
        Withheld windows [s from the first IMU sample].
    smooth : bool
        Run the RTS smoother.
    heading_deg : float, optional
        Known initial heading [deg]; default: gyrocompass if the gyros allow, else the first
        reliable course over ground.
    course_min_speed_m_s : float
        Speed from which a course over ground sets the heading [m/s].
    min_quality : int, optional
        Use only GNSS epochs with a quality code <= this (1: RTK fixed only); all if None.
    outage_compensation : {"none", "constant", "periodic"}
        Drift compensation of the coasted solution inside withheld windows (see
        :func:`_compensate_outages`).
    max_imu_gap_s : float
        Longest accepted IMU step [s].
    imu_time_offset_s : float
        Added to the IMU time stamps [s] (a known logging latency; 0 by default).
    fusion : dict
        Further :class:`~inscomp.nav.fusion.FusionConfig` settings (keys checked there).

    Raises
    ------
    ConfigError
        Bad values.
    """

    profile: object = "consumer-mems"
    imu_rpy_deg: tuple = (0.0, 0.0, 0.0)
    lever_arm_m: tuple = (0.0, 0.0, 0.0)
    sampling: str | None = None
    outages: tuple = ()
    smooth: bool = False
    heading_deg: float | None = None
    course_min_speed_m_s: float = 1.0
    min_quality: int | None = None
    outage_compensation: str = "none"
    max_imu_gap_s: float = 0.2
    imu_time_offset_s: float = 0.0
    fusion: dict = field(default_factory=dict)

    def __post_init__(self):
        for name in ("imu_rpy_deg", "lever_arm_m"):
            v = tuple(float(x) for x in getattr(self, name))
            if len(v) != 3 or not all(np.isfinite(v)):
                raise ConfigError(f"Expected {name} as 3 finite numbers, got "
                                  f"{getattr(self, name)!r}")
            object.__setattr__(self, name, v)
        if self.sampling not in (None, "mean", "point"):
            raise ConfigError(f"Expected sampling 'mean' or 'point', got {self.sampling!r}")
        if self.outage_compensation not in OUTAGE_COMPENSATIONS:
            raise ConfigError(f"Expected outage_compensation in {OUTAGE_COMPENSATIONS}, got "
                              f"{self.outage_compensation!r}")
        if not self.course_min_speed_m_s > 0:
            raise ConfigError(f"Expected course_min_speed_m_s > 0, got "
                              f"{self.course_min_speed_m_s!r}")
        if not np.isfinite(self.imu_time_offset_s):
            raise ConfigError(f"Expected a finite imu_time_offset_s, got "
                              f"{self.imu_time_offset_s!r}")
        if not self.max_imu_gap_s > 0:
            raise ConfigError(f"Expected max_imu_gap_s > 0, got {self.max_imu_gap_s!r}")
        object.__setattr__(self, "outages", tuple((float(a), float(b)) for a, b in self.outages))


@dataclass(frozen=True, eq=False)
class NavResult:
    """What :func:`navigate` produced.

    Attributes
    ----------
    forward : FusionResult
        The filter's solution.
    smoothed : FusionResult or None
        The smoother's, with ``smooth=True``.
    gnss : GnssRecord
        All GNSS epochs read.
    used : (m,) ndarray of bool
        Epochs given to the filter (False: withheld or below the quality).
    withheld : (m,) ndarray of bool
        Epochs inside the outage windows.
    windows : list of (float, float)
        Outage windows [s from ``t0``].
    t0 : float
        Time of the first IMU sample [s].
    alignment : Alignment
    lever_arm_b : (3,) ndarray
        [m].
    notes : list of str
        What was done, in words.
    settings : dict
        The run's settings, for the report.
    """

    forward: object
    smoothed: object
    gnss: object
    used: np.ndarray
    withheld: np.ndarray
    windows: list
    t0: float
    alignment: object
    lever_arm_b: np.ndarray
    notes: list
    settings: dict

    @property
    def solution(self):
        """The smoothed solution if there is one, else the forward one."""
        return self.smoothed if self.smoothed is not None else self.forward


def _check_finite_solution(sol, source: str) -> None:
    """A solution that became NaN or infinite is an error, never an output."""
    ok = (np.isfinite(sol.lat) & np.isfinite(sol.lon) & np.isfinite(sol.height)
          & np.isfinite(sol.v_n).all(axis=1) & np.isfinite(sol.q_nb).all(axis=1)
          & (np.abs(sol.q_nb).sum(axis=1) > 0))
    if not ok.all():
        i = int(np.argmin(ok))
        raise InputError(f"{source}: expected a navigation solution that stays finite, got NaN or "
                         f"infinite values from t = {sol.time[i] - sol.time[0]:.6g} s after the "
                         f"start (the inputs near that time are not usable: check them with "
                         f"inscomp inspect)", time=float(sol.time[i]))


def navigate(imu, gnss, options: NavOptions | None = None, *, imu_notes=()) -> NavResult:
    """Navigate: align, fuse IMU and GNSS (some epochs withheld), optionally smooth.

    Parameters
    ----------
    imu : ImuRecord
        Sensor-frame samples with gyros (``omega_ib_b``), on the GNSS time base.
    gnss : GnssRecord
        Antenna solutions.
    options : NavOptions, optional
    imu_notes : sequence of str
        Notes of the reader, carried into the result.

    Returns
    -------
    NavResult

    Raises
    ------
    InputError
        Bad IMU time base, no gyros, or GNSS that does not overlap the IMU record.
    ConfigError
        Bad options.
    """
    from inscomp.nav import align as _align
    from inscomp.nav import earth, fusion
    from inscomp.nav.rotations import euler_to_dcm
    from inscomp.nav.strapdown import NavState, increments_from_rates
    from inscomp.sensors.profiles import load_profile

    opts = options or NavOptions()
    profile = load_profile(opts.profile)
    profile.require_gyro()
    if imu.omega_ib_b is None:
        raise InputError(f"{imu.source}: expected gyro columns for navigation, got none")
    if imu.f_b.shape[1] != 3:
        raise InputError(f"{imu.source}: expected 3 accelerometer axes, got {imu.f_b.shape[1]}")
    _check_imu(imu, max_gap_s=opts.max_imu_gap_s)
    notes = list(imu_notes)
    C_bs = euler_to_dcm(np.deg2rad(opts.imu_rpy_deg))
    f_b = imu.f_b @ C_bs.T
    w_b = imu.omega_ib_b @ C_bs.T
    t_imu = imu.time + float(opts.imu_time_offset_s)
    t0 = float(t_imu[0])
    in_span = (gnss.time >= t_imu[0]) & (gnss.time <= t_imu[-1])
    if not in_span.any():
        raise InputError(f"{gnss.source}: expected GNSS epochs within the IMU record "
                         f"({t_imu[0]:.3f} .. {t_imu[-1]:.3f} s), got {gnss.time[0]:.3f} .. "
                         f"{gnss.time[-1]:.3f} s: the two files are not on one time base")
    windows = outage_windows(opts.outages, duration_s=float(t_imu[-1] - t0))
    withheld = withheld_mask(gnss.time, windows, t0)
    used = ~withheld & in_span
    if opts.min_quality is not None and gnss.quality is not None:
        used &= gnss.quality <= opts.min_quality
    if not used.any():
        raise InputError("expected at least one GNSS epoch to use outside the outages, got none")
    # start at the first GNSS epoch used (position known); align on the samples before it
    g0 = int(np.argmax(used))
    k0 = int(np.searchsorted(t_imu, gnss.time[g0], side="left"))
    k0 = min(max(k0, 1), t_imu.size - 2)
    lat0 = float(gnss.lat[g0])
    al = _align.static_alignment(t_imu, f_b, w_b, lat=lat0, profile=profile,
                                 heading=None if opts.heading_deg is None else
                                 np.deg2rad(opts.heading_deg))
    notes.append(f"alignment: {al.method}; roll {np.rad2deg(al.rpy[0]):.2f} deg, pitch "
                 f"{np.rad2deg(al.rpy[1]):.2f} deg"
                 + (f", yaw {np.rad2deg(al.rpy[2]):.2f} deg" if al.yaw_known else
                    ", yaw from the first course over ground")
                 + (f"; static for {al.static_samples} samples" if al.static_samples else
                    "; no static period at the start"))
    sampling = opts.sampling or "mean"
    dt, dth, dv = increments_from_rates(t_imu[k0 - 1:], f_b[k0 - 1:], w_b[k0 - 1:],
                                        sampling=sampling)
    time = t_imu[k0:]
    # initial state: GNSS position moved from the antenna to the IMU
    l_b = np.asarray(opts.lever_arm_m, dtype=np.float64)
    C_nb = euler_to_dcm(al.rpy)
    arm = C_nb @ l_b if al.yaw_known else np.array([0.0, 0.0, (C_nb @ l_b)[2]])
    dlat, dlon, dh = earth.ned_to_dlla(arm, lat0, gnss.height[g0])
    v0 = np.zeros(3)
    if al.static_samples == 0 and gnss.v_n is not None and np.all(np.isfinite(gnss.v_n[g0])):
        v0 = gnss.v_n[g0]
    nav0 = NavState.from_euler(lat=lat0 - dlat, lon=float(gnss.lon[g0]) - dlon,
                               height=float(gnss.height[g0]) - dh, v_n=v0, rpy=al.rpy)
    sdp = gnss.sd_pos[g0] if gnss.sd_pos is not None and np.all(np.isfinite(gnss.sd_pos[g0])) \
        else np.array([5.0, 5.0, 10.0])
    sd_pos = np.hypot(sdp, 0.0 if al.yaw_known else np.linalg.norm(l_b[:2]))
    sd_vel = np.full(3, 0.1 if al.static_samples else 1.0)
    sd_att = np.array([al.sd_rpy[0], al.sd_rpy[1], al.sd_rpy[2] if al.yaw_known else 1.0])
    sd0 = np.concatenate([np.maximum(sd_pos, 0.01), sd_vel, sd_att, profile.accel.turn_on_bias
                          + 1e-6, al.sd_gyro_bias + 1e-9])
    initial = fusion.InitialState(nav=nav0, time=float(t_imu[k0 - 1]), bias_gyro=al.gyro_bias,
                                  sd=sd0, yaw_known=al.yaw_known)
    config = fusion.FusionConfig(profile=profile, lever_arm_b=l_b, **opts.fusion)
    course = None
    if not al.yaw_known:
        course, _ = _align.course_over_ground(gnss.v_n, gnss.sd_vel, time=gnss.time, lat=gnss.lat,
                                              lon=gnss.lon, height=gnss.height,
                                              min_speed_m_s=opts.course_min_speed_m_s)
        course = np.where(used, course, np.nan)
    fwd = fusion.fuse(time=time, dtheta_b=dth, dv_b=dv, gnss=gnss, initial=initial,
                      config=config, use=used, course=course, store=opts.smooth)
    if course is not None and not np.any(fwd.gnss_status == 4):
        notes.append(f"no GNSS course reached {opts.course_min_speed_m_s:g} m/s: the heading "
                     f"was never set (the solution's attitude is unreliable)")
    _check_finite_solution(fwd, imu.source)
    sm = fusion.smooth(fwd) if opts.smooth else None
    if opts.outage_compensation != "none" and windows:
        fwd = _compensate_outages(fwd, gnss, windows, t0, opts.outage_compensation)
        if sm is not None:
            sm = _compensate_outages(sm, gnss, windows, t0, opts.outage_compensation)
    rej = int(np.sum(fwd.gnss_status == 2))
    if rej:
        notes.append(f"{rej} GNSS position/velocity update(s) rejected by the NIS gate")
    settings = {
        "profile": profile.name, "imu_rpy_deg": list(opts.imu_rpy_deg),
        "lever_arm_m": list(opts.lever_arm_m), "sampling": sampling,
        "outages_s": [list(w) for w in windows], "smooth": opts.smooth,
        "heading_deg": opts.heading_deg, "min_quality": opts.min_quality,
        "outage_compensation": opts.outage_compensation, "fusion": dict(opts.fusion),
        "imu_time_offset_s": opts.imu_time_offset_s,
        "alignment": al.method, "imu_source": imu.source, "gnss_source": gnss.source,
    }
    return NavResult(forward=fwd, smoothed=sm, gnss=gnss, used=used, withheld=withheld,
                     windows=windows, t0=t0, alignment=al, lever_arm_b=l_b, notes=notes,
                     settings=settings)


def _compensate_outages(res, gnss, windows, t0: float, method: str):
    """Drift compensation of the coasted solution inside each withheld window.

    ``constant``
        The thesis's constant compensation (eq. 10-14) with its drift measured against
        GNSS instead of a stationary calibration: over the window's length before the
        outage, the mean velocity innovation divided by the mean time between GNSS updates
        is the drift rate ``d_v`` [m/s^2] that the INS velocity shows between fixes (what
        its bias states did not absorb). An axis is compensated only where that mean is
        significant (more than twice its standard error); inside the window the velocity
        is corrected by ``-d_v (t - t_a)`` and the position by its integral.
    ``periodic``
        The thesis's periodic idea for oscillating platforms (ships): the mean velocity over
        one period of the dominant oscillation stays what it was over the last period before
        the outage, so the drift of the coasted velocity's one-period running mean is
        removed and the position follows from the compensated velocity. The period is the
        dominant one (:func:`inscomp.thesis.spectrum.dominant_frequency`, 0.05-1 Hz) of the
        velocity before the outage; the law acts only if that oscillation carries at least
        half of the velocity's variance there (a platform that does not oscillate is left
        alone).

    Velocities and positions inside the windows change; attitude and covariances do not.
    """
    from dataclasses import replace

    from inscomp.nav import earth
    from inscomp.thesis.spectrum import dominant_frequency

    t = res.time
    lat, lon, h = res.lat.copy(), res.lon.copy(), res.height.copy()
    v = res.v_n.copy()
    for a, b in windows:
        ta, tb = t0 + a, t0 + b
        inside = np.flatnonzero((t >= ta) & (t < tb))
        if inside.size < 2:
            continue
        before = np.flatnonzero((t >= ta - (tb - ta)) & (t < ta))
        if before.size < 10:
            continue
        tt = t[inside] - t[inside[0]]
        if method == "constant":
            gsel = np.flatnonzero((gnss.time >= ta - (tb - ta)) & (gnss.time < ta)
                                  & (res.gnss_status[:, 1] == 1))
            if gsel.size < 3:
                continue
            step = float(np.median(np.diff(gnss.time[gsel])))
            y = res.gnss_innovation[gsel, 3:6]
            mean = np.nanmean(y, axis=0)
            sem = np.nanstd(y, axis=0) / np.sqrt(gsel.size)
            rate = np.where(np.abs(mean) > 2.0 * sem, mean / step, 0.0)
            corr_v = -rate[None, :] * tt[:, None]
        else:
            dtn = float(np.median(np.diff(t[before])))
            hv = v[before] - v[before].mean(axis=0)
            try:
                spec = dominant_frequency(hv, 1.0 / dtn, f_min=0.05, f_max=1.0)
            except ValueError:  # no peak in the band, too short a window
                continue
            share = 0.5 * np.sum(spec.magnitude ** 2) / max(np.sum(hv.var(axis=0)), 1e-300)
            L = int(round(spec.period_s / dtn))
            if share < 0.5 or not 2 <= L <= before.size:
                continue
            ref = v[before][-L:]
            mean_ref = ref.mean(axis=0)
            csum = np.cumsum(np.vstack([np.zeros((1, 3)), ref, v[inside]]), axis=0)
            run = (csum[L + 1:] - csum[1:-L]) / L
            corr_v = -(run - mean_ref)
        dpos = np.zeros((inside.size, 3))
        dpos[1:] = np.cumsum(0.5 * (corr_v[1:] + corr_v[:-1]) * np.diff(tt)[:, None], axis=0)
        dlat, dlon, dh = earth.ned_to_dlla(dpos, lat[inside], h[inside])
        lat[inside] += dlat
        lon[inside] += dlon
        h[inside] += dh
        v[inside] = v[inside] + corr_v
    return replace(res, lat=lat, lon=lon, height=h, v_n=v)


# ---------------------------------------------------------------------------------------
# Output
# ---------------------------------------------------------------------------------------

def nav_columns(result: NavResult) -> dict:
    """Columns of ``NAV.csv``: time, position, velocity, attitude, their 1-sigma, biases.

    ``time`` [s] on the input's time base; ``lat_deg, lon_deg, height_m`` of the IMU;
    ``vn, ve, vd`` [m/s]; ``roll_deg, pitch_deg, yaw_deg``; 1-sigma ``sd_n, sd_e, sd_d``
    [m], ``sd_vn, sd_ve, sd_vd`` [m/s], ``sd_roll_deg, sd_pitch_deg, sd_yaw_deg``; bias
    estimates ``bax, bay, baz`` [m/s^2] and ``bgx, bgy, bgz`` [rad/s]; ``gnss_outage`` 1
    inside a withheld window.
    """
    sol = result.solution
    rpy = np.rad2deg(sol.rpy)
    srpy = np.rad2deg(sol.sd_rpy)
    out = withheld_mask(sol.time, result.windows, result.t0).astype(np.int64)
    cols = {"time": sol.time, "lat_deg": np.rad2deg(sol.lat),
            "lon_deg": np.rad2deg((sol.lon + np.pi) % (2 * np.pi) - np.pi),
            "height_m": sol.height, "vn": sol.v_n[:, 0], "ve": sol.v_n[:, 1], "vd": sol.v_n[:, 2],
            "roll_deg": rpy[:, 0], "pitch_deg": rpy[:, 1], "yaw_deg": rpy[:, 2],
            "sd_n": sol.sd[:, 0], "sd_e": sol.sd[:, 1], "sd_d": sol.sd[:, 2],
            "sd_vn": sol.sd[:, 3], "sd_ve": sol.sd[:, 4], "sd_vd": sol.sd[:, 5],
            "sd_roll_deg": srpy[:, 0], "sd_pitch_deg": srpy[:, 1], "sd_yaw_deg": srpy[:, 2]}
    for j, a in enumerate("xyz"):
        cols[f"ba{a}"] = sol.bias[:, j]
    for j, a in enumerate("xyz"):
        cols[f"bg{a}"] = sol.bias[:, 3 + j]
    cols["gnss_outage"] = out
    return cols
