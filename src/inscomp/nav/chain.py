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
from inscomp.nav.outages import withheld_mask
from inscomp.nav.vehicle import vehicle_model

__all__ = ["NavOptions", "NavResult", "navigate", "nav_columns",
           "OUTAGE_COMPENSATIONS"]

OUTAGE_COMPENSATIONS = ("none", "constant", "periodic")


def _check_imu(rec, *, max_gap_s: float) -> float:
    """Finite values, strictly increasing time, no gap above ``max_gap_s``; the median step."""

    _check_imu_values(rec)
    i0 = 0 if rec.row_offset else getattr(rec, "index0", 0)
    d = np.diff(rec.time)
    if np.any(d <= 0):
        i = int(np.argmax(d <= 0)) + 1
        what = ("a duplicate time stamp" if d[i - 1] == 0
                else f"{rec.time[i]!r} after {rec.time[i - 1]!r}")
        raise InputError(f"{rec.source}: column 'time': expected strictly increasing time, got "
                         f"{what} at {rec.where(i)}", column="time",
                         row=i + (rec.row_offset or i0), time=float(rec.time[i]))
    big = d > max_gap_s
    if big.any():
        i = int(np.argmax(big)) + 1
        raise InputError(f"{rec.source}: column 'time': expected IMU steps of at most "
                         f"{max_gap_s:g} s, got a gap of {d[i - 1]:.6g} s at {rec.where(i)}",
                         column="time", row=i + (rec.row_offset or i0),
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
        reliable course over ground (or dual-antenna heading).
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
    vehicle : str
        Vehicle preset (:mod:`inscomp.nav.vehicle`): ``none`` (default), ``car``, ``agv``,
        ``ship``, ``pedestrian``.
    axle_m : (3,) tuple of float
        Vehicle reference point (middle of the rear axle) relative to the IMU, body frame [m]:
        where NHC and the odometer apply.
    states : {15, 21} or None
        21: with accelerometer and gyro scale factors. None (default): what the vehicle
        preset brings (21 for ``car`` and ``agv``, their ``filter_settings``), else 15;
        ``fusion={"states": ...}`` wins over both.
    time_offset_state : bool
        Estimate the IMU-GNSS time offset as a state.
    heading_sd_deg : float
        1-sigma of a dual-antenna heading [deg] (> 0).
    chunk_samples : int
        IMU samples per run of the kernel (memory; the numbers do not depend on it).
    spill : bool or None
        Smoother store and outputs in temporary files (True), in RAM (False), or by size.
    align_max_s : float
        The alignment looks at most this far into the record [s] (> 0).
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
    vehicle: str = "none"
    axle_m: tuple = (0.0, 0.0, 0.0)
    states: int | None = None
    time_offset_state: bool = False
    heading_sd_deg: float = 0.5
    chunk_samples: int = 200_000
    spill: bool | None = None
    align_max_s: float = 600.0
    fusion: dict = field(default_factory=dict)

    def __post_init__(self):
        from inscomp.nav.vehicle import VEHICLES

        for name in ("imu_rpy_deg", "lever_arm_m", "axle_m"):
            try:
                v = tuple(float(x) for x in getattr(self, name))
            except (TypeError, ValueError):
                v = ()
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
        if self.vehicle not in VEHICLES:
            raise ConfigError(f"Expected --vehicle in {'|'.join(VEHICLES)}, got "
                              f"{self.vehicle!r}")
        if self.states is not None and self.states not in (15, 21):
            raise ConfigError(f"Expected --states 15 or 21, got {self.states!r}")
        if not (np.isfinite(self.heading_sd_deg) and self.heading_sd_deg > 0):
            raise ConfigError(f"Expected --gnss-heading-sd-deg > 0, got {self.heading_sd_deg!r}")
        if not (isinstance(self.chunk_samples, (int, np.integer)) and self.chunk_samples >= 1):
            raise ConfigError(f"Expected chunk_samples >= 1, got {self.chunk_samples!r}")
        if not self.align_max_s > 0:
            raise ConfigError(f"Expected align_max_s > 0, got {self.align_max_s!r}")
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
    odometer : Odometer or None
        The speed record used.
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
    odometer: object = None

    @property
    def solution(self):
        """The smoothed solution if there is one, else the forward one."""
        return self.smoothed if self.smoothed is not None else self.forward


def _check_finite_solution(sol, source: str, rows: int = 1 << 18) -> None:
    """A solution that became NaN or infinite is an error, never an output (checked
    ``rows`` epochs at a time: a spilled solution is read once, its pages dropped after)."""
    for a in range(0, sol.time.size, rows):
        sl = slice(a, a + rows)
        q = sol.q_nb[sl]
        ok = (np.isfinite(sol.lat[sl]) & np.isfinite(sol.lon[sl]) & np.isfinite(sol.height[sl])
              & np.isfinite(sol.v_n[sl]).all(axis=1) & np.isfinite(q).all(axis=1)
              & (np.abs(q).sum(axis=1) > 0))
        sol.release()
        if not ok.all():
            i = a + int(np.argmin(ok))
            break
    else:
        return
    raise InputError(f"{source}: expected a navigation solution that stays finite, got NaN or "
                     f"infinite values from t = {sol.time[i] - sol.time[0]:.6g} s after the "
                     f"start (the inputs near that time are not usable: check them with "
                     f"inscomp inspect)", time=float(sol.time[i]))


def _rotate(x, C):
    """``x @ C.T`` for (n, 3) rows, written out per element (the same bits whatever the
    number of rows: chunks give the numbers of the whole record)."""
    out = np.empty_like(x)
    for i in range(3):
        out[:, i] = C[i, 0] * x[:, 0] + C[i, 1] * x[:, 1] + C[i, 2] * x[:, 2]
    return out


def _imu_chunks(imu, chunk: int, max_gap_s: float):
    """Consecutive ``(source, time, f_s, omega_s)`` pieces of an ImuRecord or of an iterable
    of them, each checked (finite, increasing, no gap), also across the chunk boundaries."""
    if hasattr(imu, "time"):
        imu_iter = (imu,)
    else:
        imu_iter = iter(imu)
    t_prev = None
    for rec in imu_iter:
        if rec.omega_ib_b is None:
            raise InputError(f"{rec.source}: expected gyro columns for navigation, got none")
        if rec.f_b.shape[1] != 3:
            raise InputError(f"{rec.source}: expected 3 accelerometer axes, got "
                             f"{rec.f_b.shape[1]}")
        if rec.n == 0:
            continue
        if rec.n > 1:
            _check_imu(rec, max_gap_s=max_gap_s)
        else:
            _check_imu_values(rec)
        if t_prev is not None:
            d = float(rec.time[0] - t_prev)
            if not d > 0 or d > max_gap_s:
                what = (f"expected strictly increasing time, got {rec.time[0]!r} after {t_prev!r}"
                        if not d > 0 else
                        f"expected IMU steps of at most {max_gap_s:g} s, got a gap of {d:.6g} s")
                raise InputError(f"{rec.source}: column 'time': {what} at {rec.where(0)}",
                                 column="time", time=float(rec.time[0]))
        t_prev = float(rec.time[-1])
        for a in range(0, rec.n, chunk):
            b = min(rec.n, a + chunk)
            yield rec.source, rec.time[a:b], rec.f_b[a:b], rec.omega_ib_b[a:b]


def _check_imu_values(rec) -> None:
    """Finite values; a piece of a record reported by index (``index0``, its first sample's
    index in the whole) names the rows of the whole."""
    from inscomp.validate import check_finite

    kw = dict(row_offset=rec.row_offset, index_offset=getattr(rec, "index0", 0))
    check_finite(rec.f_b, rec.columns, rec.time, **kw)
    check_finite(rec.omega_ib_b, ("gx", "gy", "gz"), rec.time, **kw)
    check_finite(rec.time, ["time"], None, **kw)


def navigate(imu, gnss, options: NavOptions | None = None, *, imu_notes=(), odometer=None,
             gnss_heading=None) -> NavResult:
    """Navigate: align, fuse IMU and GNSS (some epochs withheld), optionally smooth.

    The IMU is processed in chunks (``options.chunk_samples``): the kernels carry their
    state, so the numbers do not depend on the chunking, and with ``options.spill`` (or a
    long record) the smoother's stored covariances and the outputs go to temporary files.

    Parameters
    ----------
    imu : ImuRecord or iterable of ImuRecord
        Sensor-frame samples with gyros (``omega_ib_b``), on the GNSS time base; or
        consecutive chunks of one record.
    gnss : GnssRecord
        Antenna solutions.
    options : NavOptions, optional
    imu_notes : sequence of str
        Notes of the reader, carried into the result.
    odometer : Odometer, optional
        Forward speeds of the vehicle's reference point (:mod:`inscomp.nav.odometer`).
    gnss_heading : (m,) array_like, optional
        Dual-antenna heading of the body's x axis per GNSS epoch [rad] (NaN: none).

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
    notes = list(imu_notes)
    C_bs = euler_to_dcm(np.deg2rad(opts.imu_rpy_deg))
    toff = float(opts.imu_time_offset_s)
    chunks = _imu_chunks(imu, int(opts.chunk_samples), opts.max_imu_gap_s)
    # ---- buffer the start: the alignment window and the first GNSS epoch used
    head_t, head_f, head_w = [], [], []
    source = getattr(imu, "source", "IMU")
    pending = None
    t_first = None
    for src, t, f_s, w_s in chunks:
        source = src
        t = t + toff
        if t_first is None:
            t_first = float(t[0])
        head_t.append(t)
        head_f.append(_rotate(f_s, C_bs))
        head_w.append(_rotate(w_s, C_bs))
        if t[-1] - t_first >= opts.align_max_s:
            break
    else:
        pending = ()
    if t_first is None:
        raise InputError(f"{source}: expected IMU samples, got none")
    t_head = np.concatenate(head_t)
    f_head = np.concatenate(head_f)
    w_head = np.concatenate(head_w)
    if pending is None:   # more chunks follow the buffered start
        pending = chunks
    t0 = t_first
    # the record's end is known only at the end: withheld windows are checked against
    # what the GNSS spans (outage_windows checked them against the record already)
    if hasattr(imu, "time"):
        last_known = float(imu.time[-1]) + toff
    else:
        last_known = float(t_head[-1]) if pending == () else np.inf
    in_span = (gnss.time >= t0) & (gnss.time <= last_known)

    def no_overlap(t_end):
        return InputError(f"{gnss.source}: expected GNSS epochs within the IMU record "
                          f"({t0:.3f} .. {t_end:.3f} s), got {gnss.time[0]:.3f} .. "
                          f"{gnss.time[-1]:.3f} s: the two files are not on one time base")

    if not in_span.any():
        raise no_overlap(last_known if np.isfinite(last_known) else t_head[-1])
    windows = list(opts.outages)
    withheld = withheld_mask(gnss.time, windows, t0)
    used = ~withheld & in_span
    if opts.min_quality is not None and gnss.quality is not None:
        used &= gnss.quality <= opts.min_quality
    if not used.any():
        raise InputError("expected at least one GNSS epoch to use outside the outages, got none")
    # start at the first GNSS epoch used (position known); align on the samples before it
    g0 = int(np.argmax(used))
    if gnss.time[g0] > t_head[-1] and pending != ():
        # extend the buffer up to the first epoch used
        more_t, more_f, more_w = [t_head], [f_head], [w_head]
        for _src, t, f_s, w_s in pending:
            t = t + toff
            more_t.append(t)
            more_f.append(_rotate(f_s, C_bs))
            more_w.append(_rotate(w_s, C_bs))
            if t[-1] >= gnss.time[g0]:
                break
        else:
            pending = ()
        t_head, f_head, w_head = (np.concatenate(more_t), np.concatenate(more_f),
                                  np.concatenate(more_w))
    if t_head.size < 3:
        raise InputError(f"{source}: expected at least 3 IMU samples, got {t_head.size}")
    k0 = int(np.searchsorted(t_head, gnss.time[g0], side="left"))
    k0 = min(max(k0, 1), t_head.size - 2)
    lat0 = float(gnss.lat[g0])
    sel = t_head - t0 <= opts.align_max_s
    al = _align.static_alignment(t_head[sel], f_head[sel], w_head[sel], lat=lat0, profile=profile,
                                 heading=None if opts.heading_deg is None else
                                 np.deg2rad(opts.heading_deg))
    notes.append(f"alignment: {al.method}; roll {np.rad2deg(al.rpy[0]):.2f} deg, pitch "
                 f"{np.rad2deg(al.rpy[1]):.2f} deg"
                 + (f", yaw {np.rad2deg(al.rpy[2]):.2f} deg" if al.yaw_known else
                    ", yaw from the first course over ground")
                 + (f"; static for {al.static_samples} samples" if al.static_samples else
                    "; no static period at the start"))
    sampling = opts.sampling or "mean"
    rate_hz = 1.0 / float(np.median(np.diff(t_head[sel])))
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
    initial = fusion.InitialState(nav=nav0, time=float(t_head[k0 - 1]), bias_gyro=al.gyro_bias,
                                  sd=sd0, yaw_known=al.yaw_known,
                                  cov=_levelling_cov(sd0, C_nb, al, lat0, t_head, w_head))
    fus = dict(opts.fusion)
    fus.setdefault("vehicle", opts.vehicle)
    if opts.states is not None:   # an explicit number wins over the preset's
        fus.setdefault("states", opts.states)
    for key, value in vehicle_model(fus["vehicle"]).filter_settings:
        fus.setdefault(key, value)
    fus.setdefault("axle_b", np.asarray(opts.axle_m, dtype=np.float64))
    fus.setdefault("states", 15)
    fus.setdefault("time_offset", opts.time_offset_state)
    config = fusion.FusionConfig(profile=profile, lever_arm_b=l_b, **fus)
    course = None
    heading = None
    if gnss_heading is not None:
        heading = np.asarray(gnss_heading, dtype=np.float64)
        if heading.shape != (gnss.m,):
            raise InputError(f"Expected a GNSS heading per GNSS epoch ({gnss.m}), got shape "
                             f"{heading.shape}")
        heading = np.where(used, heading, np.nan)
    if not al.yaw_known:
        course, _ = _align.course_over_ground(gnss.v_n, gnss.sd_vel, time=gnss.time, lat=gnss.lat,
                                              lon=gnss.lon, height=gnss.height,
                                              min_speed_m_s=opts.course_min_speed_m_s)
        course = np.where(used, course, np.nan)
    run = fusion.FusionRun(gnss=gnss, initial=initial, config=config, use=used, course=course,
                           heading=heading, heading_sd=np.deg2rad(opts.heading_sd_deg),
                           odometer=odometer, store=opts.smooth, rate_hz=rate_hz,
                           spill=opts.spill)
    # ---- the buffered start, then the rest chunk by chunk
    chunk = int(opts.chunk_samples)
    prev = None
    t_last = float(t_head[-1])

    def feed(t, f, w, prev):
        tt = np.concatenate(([prev[0]], t))
        ff = np.concatenate((prev[1][None, :], f))
        ww = np.concatenate((prev[2][None, :], w))
        _, dth, dv = increments_from_rates(tt, ff, ww, sampling=sampling)
        run.feed(t, dth, dv)
        return t[-1], f[-1], w[-1]

    prev = (t_head[k0 - 1], f_head[k0 - 1], w_head[k0 - 1])
    for a in range(k0, t_head.size, chunk):
        b = min(t_head.size, a + chunk)
        prev = feed(t_head[a:b], f_head[a:b], w_head[a:b], prev)
    del head_t, head_f, head_w, f_head, w_head
    for _src, t, f_s, w_s in pending:
        t = t + toff
        prev = feed(t, _rotate(f_s, C_bs), _rotate(w_s, C_bs), prev)
        t_last = float(t[-1])
    fwd = run.result()
    # GNSS epochs after the last IMU sample were never reached
    used &= gnss.time <= t_last
    if not used.any():
        raise no_overlap(t_last)
    if course is not None and not np.any(fwd.gnss_status == 4):
        notes.append(f"no GNSS course reached {opts.course_min_speed_m_s:g} m/s: the heading "
                     f"was never set (the solution's attitude is unreliable)")
    _check_finite_solution(fwd, source)
    sm = fusion.smooth(fwd) if opts.smooth else None
    if opts.outage_compensation != "none" and windows:
        fwd = _compensate_outages(fwd, gnss, windows, t0, opts.outage_compensation)
        if sm is not None:
            sm = _compensate_outages(sm, gnss, windows, t0, opts.outage_compensation)
    rej = int(np.sum(fwd.gnss_status == 2))
    if rej:
        notes.append(f"{rej} GNSS position/velocity update(s) rejected by the NIS gate")
    v = config.vehicle
    if v.name != "none" or odometer is not None or heading is not None:
        parts = []
        if v.nhc:
            parts.append(f"NHC ({int(np.sum(fwd.flags & _FLAG_NHC > 0))} updates)")
        if v.zupt:
            parts.append(f"stationary {np.mean(fwd.flags & _FLAG_STILL > 0) * 100:.1f} % of the "
                         f"epochs ({int(np.sum(fwd.flags & _FLAG_ZUPT > 0))} ZUPT)")
        if odometer is not None:
            parts.append(f"odometer ({int(np.sum(np.isin(fwd.odo_status, (1, 3, 5))))} of "
                         f"{odometer.k} speeds used)")
        if heading is not None:
            n_head = int(np.sum(np.isin(fwd.gnss_status[:, 2], (1, 3, 5))))
            parts.append(f"dual-antenna heading ({n_head} updates)")
        notes.append(f"vehicle {v.name}: " + ("; ".join(parts) if parts else "no constraint"))
    if fwd.layout.mount >= 0:
        mnt = np.rad2deg(fwd.mount[-1])
        notes.append(f"mounting of the vehicle frame: pitch {mnt[0]:.2f} deg, yaw {mnt[1]:.2f} deg")
    if fwd.layout.odo >= 0:
        notes.append(f"odometer scale factor error {fwd.odometer_scale[-1] * 100:.2f} %")
    if fwd.layout.td >= 0:
        notes.append(f"IMU-GNSS time offset {fwd.time_offset[-1] * 1e3:.1f} ms")
    settings = {
        "profile": profile.name, "imu_rpy_deg": list(opts.imu_rpy_deg),
        "lever_arm_m": list(opts.lever_arm_m), "sampling": sampling,
        "outages_s": [list(w) for w in windows], "smooth": opts.smooth,
        "heading_deg": opts.heading_deg, "min_quality": opts.min_quality,
        "outage_compensation": opts.outage_compensation,
        "fusion": {k: (list(v_) if isinstance(v_, np.ndarray) else
                       (v_.name if hasattr(v_, "nhc") else v_)) for k, v_ in fus.items()},
        "imu_time_offset_s": opts.imu_time_offset_s, "vehicle": opts.vehicle,
        "axle_m": list(opts.axle_m), "states": fwd.layout.ns,
        "time_offset_state": opts.time_offset_state,
        "odometer": None if odometer is None else odometer.source,
        "gnss_heading": heading is not None,
        "alignment": al.method, "imu_source": source, "gnss_source": gnss.source,
    }
    return NavResult(forward=fwd, smoothed=sm, gnss=gnss, used=used, withheld=withheld,
                     windows=windows, t0=t0, alignment=al, lever_arm_b=l_b, notes=notes,
                     settings=settings, odometer=odometer)


_FLAG_NHC, _FLAG_STILL, _FLAG_ZUPT = 512, 1024, 2048


#: Shortest static window whose levelling correlates the tilt with the bias [s].
LEVEL_CORR_MIN_S = 5.0


def _levelling_cov(sd0, C_nb, al, lat, time, omega_b):
    """Initial covariance of the core states with the correlation levelling leaves.

    On a static window the tilt is set so that the measured specific force is vertical, so
    the tilt error is the horizontal accelerometer bias over g, ``phi_N = -(C db)_E / g``,
    ``phi_E = (C db)_N / g``, plus what moved the body during the window: the RMS excursion
    of the attitude integrated from the gyros (their mean removed) is added as an
    independent tilt error (a vehicle at rest: the gyro noise; a hand: degrees). Without a
    static window of at least :data:`LEVEL_CORR_MIN_S` the states start independent: a
    short pause (a person standing for a moment) does not make the levelled tilt the
    bias's (measured on the handheld walk: the correlation then costs accuracy, while on
    the vehicles' 30 s static starts it keeps the filter consistent)."""
    from inscomp.nav import earth

    P = np.diag(np.asarray(sd0, dtype=np.float64) ** 2)
    n = int(al.static_samples)
    if n < 2 or time[n - 1] - time[0] < LEVEL_CORR_MIN_S:
        return P
    g = float(earth.normal_gravity(lat, 0.0))
    w = omega_b[:n] - omega_b[:n].mean(axis=0)
    ang = np.cumsum(w[1:] * np.diff(time[:n])[:, None], axis=0)
    excursion2 = float(np.mean(np.sum(ang[:, :2] ** 2, axis=1))) / 2.0 if ang.size else 0.0
    M = np.zeros((2, 3))
    M[0] = -C_nb[1] / g
    M[1] = C_nb[0] / g
    Pb = P[9:12, 9:12]
    tilt = M @ Pb @ M.T
    noise = np.maximum(np.diag(P)[6:8] - np.diag(tilt), 0.0) + excursion2
    P[6:8, 6:8] = tilt + np.diag(noise) + 1e-12 * np.eye(2)
    P[6:8, 9:12] = M @ Pb
    P[9:12, 6:8] = (M @ Pb).T
    return 0.5 * (P + P.T)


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

def nav_columns(result: NavResult, truth=None, *, rows: slice | None = None) -> dict:
    """Columns of ``NAV.csv``: time, position, velocity, attitude, their 1-sigma, the
    estimated sensor and vehicle quantities, consistency.

    ``time`` [s] on the input's time base; ``lat_deg, lon_deg, height_m`` of the IMU;
    ``vn, ve, vd`` [m/s]; ``roll_deg, pitch_deg, yaw_deg``; 1-sigma ``sd_n, sd_e, sd_d``
    [m], ``sd_vn, sd_ve, sd_vd`` [m/s], ``sd_roll_deg, sd_pitch_deg, sd_yaw_deg``; bias
    estimates ``bax, bay, baz`` [m/s^2] and ``bgx, bgy, bgz`` [rad/s]; with 21 states the
    scale-factor errors ``sax..sgz`` [ppm]; with NHC or an odometer the mounting
    ``mount_pitch_deg, mount_yaw_deg``; with an odometer ``odo_scale_ppm``; with the time
    offset state ``time_offset_ms``; ``gnss_outage`` 1 inside a withheld window;
    ``stationary`` 1 where the detector held; the forward filter's NIS of the updates made
    at the epoch: ``nis_pos``, ``nis_vel`` (3 dof), ``nis_heading``, ``nis_odo`` (1 dof),
    ``nis_nhc`` (2 dof), ``nis_zupt`` (3 dof) (NaN where none); with ``truth`` (columns
    ``time, lat_deg, lon_deg, height_m[, vn, ve, vd]``) the NEES of the solution's position
    and velocity, ``nees_pos``, ``nees_vel`` (3 dof).

    ``rows`` (a slice of the epochs) gives the rows of those epochs only, the same numbers
    as the whole table's rows (the columns present are decided on the whole record), so a
    long solution can be written piece by piece; ``truth``, if given, is then a dict of the
    whole record's ``nees_pos``/``nees_vel`` (:func:`nees_columns`).
    """
    from inscomp._kernels import eskf as _k

    full = result.forward
    sl = slice(0, full.time.size) if rows is None else slice(*rows.indices(full.time.size))
    sol = result.solution.rows(sl)
    fwd = full.rows(sl)
    lay = fwd.layout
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
    if lay.sa >= 0:
        for j, a in enumerate(("sax", "say", "saz", "sgx", "sgy", "sgz")):
            cols[a] = sol.scale_factor[:, j] * 1e6
    if lay.mount >= 0:
        cols["mount_pitch_deg"] = np.rad2deg(sol.mount[:, 0])
        cols["mount_yaw_deg"] = np.rad2deg(sol.mount[:, 1])
    if lay.odo >= 0:
        cols["odo_scale_ppm"] = sol.odometer_scale * 1e6
    if lay.td >= 0:
        cols["time_offset_ms"] = sol.time_offset * 1e3
    cols["gnss_outage"] = out
    cols["stationary"] = ((fwd.flags & _k.FLAG_STILL) > 0).astype(np.int64)
    N = fwd.time.size
    g = result.gnss

    def at_nodes(times, values, status):
        col = np.full(N, np.nan)
        ok = np.isin(status, (1, 2, 3, 5)) & np.isfinite(values)
        if ok.any():
            k = np.searchsorted(full.time, times[ok], side="left") - sl.start
            keep = (k >= 0) & (k < N)
            col[k[keep]] = values[ok][keep]
        return col

    cols["nis_pos"] = at_nodes(g.time, fwd.gnss_nis[:, 0], fwd.gnss_status[:, 0])
    cols["nis_vel"] = at_nodes(g.time, fwd.gnss_nis[:, 1], fwd.gnss_status[:, 1])
    if result.settings.get("gnss_heading"):
        cols["nis_heading"] = at_nodes(g.time, fwd.gnss_nis[:, 2], fwd.gnss_status[:, 2])
    if result.odometer is not None:
        cols["nis_odo"] = at_nodes(result.odometer.time, fwd.odo_nis, fwd.odo_status)
    if fwd.layout.mount >= 0 and _any_finite(full, _k.CNIS_NHC):
        cols["nis_nhc"] = np.array(fwd.constraint_nis[:, _k.CNIS_NHC])
    if _any_finite(full, _k.CNIS_ZUPT):
        cols["nis_zupt"] = np.array(fwd.constraint_nis[:, _k.CNIS_ZUPT])
    if truth is not None:
        ne = nees_columns(result, truth) if rows is None else truth
        for k, v in ne.items():
            cols[k] = v if rows is None else np.asarray(v[sl])
    return cols


def _any_finite(fwd, col: int, rows: int = 1 << 18) -> bool:
    """Whether column ``col`` of the constraint NIS holds a number, read ``rows`` epochs at a
    time (a spilled solution's pages dropped after each)."""
    c = fwd.constraint_nis
    for a in range(0, c.shape[0], rows):
        found = bool(np.isfinite(c[a:a + rows, col]).any())
        fwd.release()
        if found:
            return True
    return False


def nees_columns(result: NavResult, truth) -> dict:
    """``nees_pos`` and, with velocities in ``truth``, ``nees_vel`` of the solution (whole
    record) against ``truth`` (see :func:`nav_columns`)."""
    from inscomp.nav.consistency import nees

    ne = nees(result.solution, truth)
    out = {"nees_pos": ne["pos"]}
    if "vel" in ne:
        out["nees_vel"] = ne["vel"]
    return out
