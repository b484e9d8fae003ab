"""Validation at the edge: time base, gaps, finite values, saturation, unit and frame sanity.

The kernels of inscomp assume uniformly sampled data, so every reader passes its samples
through :func:`validate_record` before anything is computed. By default nothing is repaired:
the first problem raises :class:`~inscomp.errors.InputError` naming the column, the row
(file line, or array index) and the time. Explicit policies may repair:

``on_gap="error"`` (default)
    A gap raises.
``on_gap="interpolate"``
    Missing samples are filled on the uniform grid by linear interpolation; the result says
    which samples are original (``keep``) so that outputs hold only the user's rows. A gap
    longer than ``max_gap_s`` (default :data:`inscomp.records.MAX_FILL_S`, 10 s; CLI
    ``--max-fill-s``) raises: a longer one would be filled with made-up motion, and a clock
    jump of days with more samples than memory holds. ``max_gap_s=<seconds>`` allows more.
``on_gap="split"``
    The record is cut at each gap into segments processed independently.
``on_unsorted="sort"``
    Samples out of time order are put in order (a stable sort; file lines are kept for
    messages).
``on_duplicate="drop"``
    Of samples sharing a time stamp the first is kept, the others dropped.
``on_repeat="drop"``
    A sample whose every channel repeats the previous sample bit for bit (a logger polling
    faster than the sensor updates) is dropped; the first of each run keeps its time. By
    default repeats are kept and, for records with at least 4 channels (where independent
    noisy channels cannot repeat by chance) and more than 1 % of them, warned about.
``on_jitter="nominal"``
    Irregular steps (see below) are accepted: the samples are processed as if uniformly
    spaced, which is what the kernels assume, at the *mean* of the steps that are not gaps
    (so that the record keeps its duration; :attr:`Validated.dt`); the time stamps
    themselves are kept and written back unchanged. Gaps are still gaps.

Every repair is counted in :attr:`Validated.notes`.

Definitions (``dt`` is the median time step):

- *non-monotonic*: a time step < 0; *duplicate*: a time step == 0;
- *gap*: a time step > ``max_gap_factor * dt`` (default 1.5, i.e. at least one missing sample);
- *irregular*: any other step that differs from ``dt`` by more than ``jitter_rtol * dt``.

Saturation (with a sensor profile, or ``accel_range`` / ``gyro_range``)
    A sample within half a count of the chain's full scale (:func:`inscomp.sensors.adc.full_scale`)
    is *saturated*: counted per column in :attr:`Validated.saturation`, flagged in
    :attr:`Validated.saturated` and warned about (``on_saturation="flag"``, the default:
    the data are not changed), or rejected (``on_saturation="error"``). A value *beyond*
    full scale cannot come from that sensor and always raises: the unit or the profile is
    wrong.

Sanity checks (``sanity=True``, the default): warnings, never errors, in
:attr:`Validated.warnings`. They look at the stationary stretches of the record
(:func:`find_stationary`: windows whose specific force barely moves compared with its
magnitude), where an accelerometer reads gravity only:

- *units*: at rest ``|f|`` should be about 9.81 m/s^2. About 1 (or 1000) in the file's
  units while the file was read as m/s^2 means the data are in g (or mg): the warning
  names the unit to use. A level that matches no unit is not reported: data from which
  gravity was removed (the flume accelerometers, the simulated thesis records) read ~0 at
  rest and are left alone. Angular rates above 35 rad/s, rates above 5 rad/s held for 2 s
  (a turn of more than 1.5 revolutions: a vehicle or a person turning at tens of deg/s,
  read as rad/s), or a rate at rest above 0.2 rad/s, look like deg/s read as rad/s. A
  nominal rate below 2 Hz or above 10 kHz suggests the time unit.

  :func:`sanity_warnings` is the one implementation of these checks: validation, inspection,
  navigation and the stream call it on any :class:`~inscomp.records.ImuRecord`.
- *frame*: a level sensor at rest reads ``f_z = -g`` in FRD (z down). Reading ``+g`` on z
  means the z axis points up (FLU/ENU sensor, or mounted upside down): not FRD.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from inscomp.constants import G0
from inscomp.errors import InputError, shown
from inscomp.records import AXES, MAX_FILL_S, ImuRecord
from inscomp.units import ACCEL_UNITS, TIME_UNITS

__all__ = ["GAP_POLICIES", "JITTER_POLICIES", "ORDER_POLICIES", "DUPLICATE_POLICIES",
           "SATURATION_POLICIES", "REPEAT_POLICIES", "Validated", "TimeBase", "TimeSummary",
           "Stationary",
           "validate_record", "check_time", "check_finite", "summarize_time", "find_stationary",
           "sanity_warnings", "G0"]

GAP_POLICIES = ("error", "interpolate", "split")
JITTER_POLICIES = ("error", "nominal")
REPEAT_POLICIES = ("keep", "drop")
ORDER_POLICIES = ("error", "sort")
DUPLICATE_POLICIES = ("error", "drop")
SATURATION_POLICIES = ("flag", "error")
_CHUNK = 1 << 20
_G_TOL = 0.08            # |f| at rest within 8 % of g counts as gravity
_LEVEL = 0.95            # |f_z| > 0.95 |f|: level
_GYRO_MAX_RAD_S = 35.0   # about 2000 deg/s, the largest MEMS range
_GYRO_REST_RAD_S = 0.2   # about 11 deg/s at rest: no working gyro has such a bias
_GYRO_SPIN_RAD_S = 5.0   # about 290 deg/s ...
_GYRO_SPIN_S = 2.0       # ... held this long: 1.6 revolutions, a spinning sensor or deg/s
_RATE_HZ = (2.0, 10_000.0)
_ACCEL_FACTORS = ACCEL_UNITS
_TIME_FACTORS = TIME_UNITS
#: Most samples ``on_gap="interpolate"`` makes up in one record, whatever ``max_gap_s``.
_MAX_FILLED = 50_000_000


def _place(i: int, row_offset: int, lines=None) -> str:
    if lines is not None:
        return f"line {int(lines[i])}"
    return f"line {i + row_offset}" if row_offset else f"index {i}"


def _row(i: int, row_offset: int, lines=None) -> int:
    if lines is not None:
        return int(lines[i])
    return i + row_offset


def check_finite(values: np.ndarray, columns, time: np.ndarray | None = None, *,
                 row_offset: int = 0, lines: np.ndarray | None = None) -> None:
    """Raise if any value is NaN or infinite.

    Parameters
    ----------
    values : (n,) or (n, k) ndarray of float
        The samples.
    columns : sequence of str
        Names of the ``k`` columns, for the message.
    time : (n,) ndarray of float, optional
        Sample times [s], for the message.
    row_offset : int
        File line of sample 0 (0: report array indices).
    lines : (n,) ndarray of int, optional
        File line of each sample (overrides ``row_offset``).

    Raises
    ------
    InputError
        Naming the column and the first row holding a NaN or Inf.
    """
    v = values.reshape(values.shape[0], -1)
    for start in range(0, v.shape[0], _CHUNK):
        block = v[start:start + _CHUNK]
        bad = ~np.isfinite(block)
        if bad.any():
            rows, cols = np.nonzero(bad)
            i = int(rows.min())
            j = int(cols[rows == i][0])
            g = start + i
            when = f" (t = {time[g]:.6g} s)" if time is not None and np.isfinite(time[g]) else ""
            raise InputError(
                f"column '{columns[j]}': expected a finite number, got {block[i, j]} at "
                f"{_place(g, row_offset, lines)}{when}", column=columns[j],
                row=_row(g, row_offset, lines),
                time=None if time is None else float(time[g]))


@dataclass(frozen=True)
class TimeBase:
    """What :func:`check_time` found: nominal step, the gaps and the accepted jitter.

    Attributes
    ----------
    dt : float
        Nominal (median) sample interval [s].
    gaps : (m,) ndarray of int
        Index ``i`` of each gap: the step from sample ``i`` to ``i + 1`` is a gap.
    irregular : int
        Irregular steps accepted (``on_jitter="nominal"``).
    max_deviation : float
        Largest relative deviation of a non-gap step from ``dt`` (0 when none).
    mean_dt : float
        Mean of the steps that are not gaps [s] (NaN when all are gaps).
    """

    dt: float
    gaps: np.ndarray
    irregular: int = 0
    max_deviation: float = 0.0
    mean_dt: float = float("nan")


def _nominal_dt(time: np.ndarray) -> float:
    return float(np.median(np.diff(time[: min(time.shape[0], 200_001)])))


def check_time(time: np.ndarray, *, column: str = "time", row_offset: int = 0,
               max_gap_factor: float = 1.5, jitter_rtol: float = 0.25,
               on_jitter: str = "error", lines: np.ndarray | None = None) -> TimeBase:
    """Check a time column: finite, strictly increasing, uniformly sampled but for gaps.

    Parameters
    ----------
    time : (n,) ndarray of float
        Sample times [s].
    column : str
        Name of the time column, for messages.
    row_offset : int
        File line of sample 0 (0: report array indices).
    max_gap_factor : float
        A step longer than this many nominal steps is a gap.
    jitter_rtol : float
        Largest accepted relative deviation of a step from the nominal one.
    on_jitter : {"error", "nominal"}
        Irregular steps raise, or are counted and accepted (see the module docstring).
    lines : (n,) ndarray of int, optional
        File line of each sample (overrides ``row_offset``).

    Returns
    -------
    TimeBase
        Nominal step [s], the indices of the gaps, the irregular steps accepted.

    Raises
    ------
    InputError
        At the first non-finite, decreasing, duplicate or (``on_jitter="error"``)
        irregular time stamp.
    """
    if on_jitter not in JITTER_POLICIES:
        raise InputError(f"Expected on_jitter in {JITTER_POLICIES}, got {shown(on_jitter)}")
    n = time.shape[0]
    if n < 2:
        raise InputError(f"column '{column}': expected at least 2 samples, got {n}", column=column)
    check_finite(time, [column], None, row_offset=row_offset, lines=lines)
    # order first: a decreasing or repeated time stamp is reported before anything else
    for start in range(0, n - 1, _CHUNK):
        d = np.diff(time[start: min(n, start + _CHUNK + 1)])
        bad = np.flatnonzero(d <= 0)
        if bad.size:
            g = start + int(bad[0])
            where = _place(g + 1, row_offset, lines)
            kw = dict(column=column, row=_row(g + 1, row_offset, lines), time=float(time[g + 1]))
            now, before = float(time[g + 1]), float(time[g])
            if now < before:
                raise InputError(f"column '{column}': expected strictly increasing time, got "
                                 f"{shown(now)} at {where} after {shown(before)}", **kw)
            raise InputError(f"column '{column}': expected strictly increasing time, got a "
                             f"duplicate time stamp {shown(now)} at {where}", **kw)
    dt = _nominal_dt(time)
    gaps, irregular, worst = [], 0, 0.0
    total, steps = 0.0, 0
    for start in range(0, n - 1, _CHUNK):
        d = np.diff(time[start: min(n, start + _CHUNK + 1)])
        dev = np.abs(d - dt)
        bad = dev > jitter_rtol * dt
        if not bad.any():
            if d.size:
                worst = max(worst, float(dev.max()) / dt)
                total += float(time[min(n, start + _CHUNK + 1) - 1] - time[start])
                steps += d.size
            continue
        is_gap = d > max_gap_factor * dt
        total += float(d[~is_gap].sum())
        steps += int(np.count_nonzero(~is_gap))
        jitter = bad & ~is_gap
        if jitter.any():
            i = int(np.argmax(jitter))
            if on_jitter == "error":
                g = start + i
                raise InputError(
                    f"column '{column}': expected a time step of {dt:.6g} s (+/- "
                    f"{100 * jitter_rtol:.0f} %), got {d[i]:.6g} s at "
                    f"{_place(g + 1, row_offset, lines)}; the sampling is irregular: resample "
                    f"the data first (or on_jitter='nominal')", column=column,
                    row=_row(g + 1, row_offset, lines), time=float(time[g + 1]))
            irregular += int(np.count_nonzero(jitter))
        ok = ~is_gap
        if ok.any():
            worst = max(worst, float(dev[ok].max()) / dt)
        gaps.extend((start + np.flatnonzero(is_gap)).tolist())
    return TimeBase(dt=dt, gaps=np.asarray(gaps, dtype=np.int64), irregular=irregular,
                    max_deviation=worst, mean_dt=total / steps if steps else float("nan"))


@dataclass(frozen=True)
class TimeSummary:
    """What a time column holds, counted rather than rejected (for inspection).

    Attributes
    ----------
    n : int
        Samples.
    dt : float
        Median step [s] (NaN for fewer than 2 finite samples).
    duration_s : float
        Last minus first finite time [s].
    non_finite, non_monotonic, duplicates, gaps, irregular : int
        Counts of NaN/Inf stamps, backward steps, zero steps, gaps and irregular steps.
    missing_samples : int
        Samples the gaps lack on the nominal grid.
    largest_gap_s : float
        Longest gap [s] (0 when none).
    max_deviation : float
        Largest relative deviation of a non-gap forward step from ``dt``.
    first_non_monotonic, first_duplicate, first_gap : int or None
        Index of the sample after the first such step.
    """

    n: int
    dt: float
    duration_s: float
    non_finite: int
    non_monotonic: int
    duplicates: int
    gaps: int
    irregular: int
    missing_samples: int
    largest_gap_s: float
    max_deviation: float
    first_non_monotonic: int | None = None
    first_duplicate: int | None = None
    first_gap: int | None = None

    @property
    def rate_hz(self) -> float:
        """Nominal rate [Hz]."""
        return 1.0 / self.dt if self.dt > 0 else float("nan")


def summarize_time(time: np.ndarray, *, max_gap_factor: float = 1.5,
                   jitter_rtol: float = 0.25) -> TimeSummary:
    """Count what :func:`check_time` would reject, without raising.

    Parameters
    ----------
    time : (n,) ndarray of float
        Sample times [s].
    max_gap_factor, jitter_rtol : float
        As in :func:`check_time`.

    Returns
    -------
    TimeSummary
    """
    t = np.asarray(time, np.float64)
    fin = np.isfinite(t)
    tf = t[fin]
    nan = float("nan")
    if tf.size < 2:
        return TimeSummary(n=t.size, dt=nan, duration_s=0.0, non_finite=int((~fin).sum()),
                           non_monotonic=0, duplicates=0, gaps=0, irregular=0,
                           missing_samples=0, largest_gap_s=0.0, max_deviation=0.0)
    d = np.diff(tf)
    pos = d[d > 0]
    dt = float(np.median(pos)) if pos.size else nan

    def first(mask):
        return int(np.flatnonzero(fin)[np.argmax(mask) + 1]) if mask.any() else None

    back, dup = d < 0, d == 0
    gap = d > max_gap_factor * dt if pos.size else np.zeros_like(back)
    fwd = (d > 0) & ~gap
    dev = np.abs(d[fwd] - dt) / dt if pos.size else np.zeros(0)
    missing = int(np.sum(np.rint(d[gap] / dt) - 1)) if gap.any() else 0
    return TimeSummary(n=t.size, dt=dt, duration_s=float(tf.max() - tf.min()),
                       non_finite=int((~fin).sum()), non_monotonic=int(back.sum()),
                       duplicates=int(dup.sum()), gaps=int(gap.sum()),
                       irregular=int(np.count_nonzero(dev > jitter_rtol)),
                       missing_samples=missing,
                       largest_gap_s=float(d[gap].max()) if gap.any() else 0.0,
                       max_deviation=float(dev.max()) if dev.size else 0.0,
                       first_non_monotonic=first(back), first_duplicate=first(dup),
                       first_gap=first(gap))


@dataclass(frozen=True)
class Stationary:
    """Stationary stretches of a record (see :func:`find_stationary`).

    Attributes
    ----------
    segments : (m, 2) ndarray of int
        Half-open sample ranges ``[i0, i1)`` at rest, at least ``min_duration_s`` long.
    window : int
        Window length [samples].
    level : (k,) ndarray
        Median over the stationary windows of the window mean of ``f`` (NaN when none), in
        the units of ``f``.
    magnitude : float
        Median over the stationary windows of ``|mean f|`` (NaN when none).
    level_fraction : float
        Share of the stationary windows that are level (``|f_z| > 0.95 |f|``).
    z_sign : float
        Median sign of ``f_z`` over the level windows (0 without a z axis or level window).
    rate_at_rest : float
        Lower quartile over the stationary windows of ``|mean omega|`` (NaN without rates):
        the rate of the quietest stretches, so that a steady turn -- which an accelerometer
        cannot tell from rest -- in a minority of them does not count.
    windows_checked : int
        Windows looked at.
    """

    segments: np.ndarray
    window: int
    level: np.ndarray
    magnitude: float
    level_fraction: float
    z_sign: float
    rate_at_rest: float
    windows_checked: int

    @property
    def found(self) -> bool:
        """Whether any stationary window was found."""
        return bool(np.isfinite(self.magnitude))


def find_stationary(time: np.ndarray, f: np.ndarray, *, axes=AXES, omega: np.ndarray | None = None,
                    window_s: float = 1.0, rel_std: float = 0.02, min_duration_s: float = 2.0,
                    max_windows: int | None = None) -> Stationary:
    """Find where a sensor is at rest from its accelerometers alone, whatever their unit.

    A window of ``window_s`` is stationary when the RMS over axes of the standard
    deviation of ``f`` is below ``rel_std`` times ``|mean f|``: the specific force is
    steady compared with its size. At rest that size is gravity; where gravity was removed
    (``|f|`` ~ 0) nothing is stationary by this test, on purpose.

    Parameters
    ----------
    time : (n,) ndarray
        Sample times [s] (only the median step is used).
    f : (n, k) ndarray
        Specific force, any unit.
    axes : sequence of k str
        The axes of ``f`` (z is needed for the level test).
    omega : (n, 3) ndarray, optional
        Angular rates [rad/s], for ``rate_at_rest``.
    window_s : float
        Window length [s].
    rel_std : float
        Threshold on the relative steadiness.
    min_duration_s : float
        Shortest segment reported [s].
    max_windows : int, optional
        Look at this many windows spread over the record (None: all). The level and
        magnitude are then estimated from those; segments are only reported for ``None``.

    Returns
    -------
    Stationary
    """
    f = np.asarray(f, np.float64)
    if f.ndim == 1:
        f = f[:, None]
    n, k = f.shape
    empty = Stationary(np.zeros((0, 2), np.int64), 0, np.full(k, np.nan), float("nan"), 0.0, 0.0,
                       float("nan"), 0)
    t = np.asarray(time, np.float64)
    if n < 4:
        return empty
    d = np.diff(t[: min(n, 200_001)])
    d = d[np.isfinite(d) & (d > 0)]
    dt = float(np.median(d)) if d.size else 0.0
    w = max(8, int(round(window_s / dt))) if dt > 0 else 8
    n_win = n // w
    if n_win < 1:
        return empty
    if max_windows is not None and n_win > max_windows:
        starts = np.linspace(0, n - w, max_windows).astype(np.int64)
        idx = starts[:, None] + np.arange(w)
        blocks = f[idx]
        om = omega[idx] if omega is not None else None
    else:
        starts = np.arange(n_win, dtype=np.int64) * w
        blocks = f[: n_win * w].reshape(n_win, w, k)
        om = omega[: n_win * w].reshape(n_win, w, 3) if omega is not None else None
    with np.errstate(invalid="ignore"):
        mean = blocks.mean(axis=1)
        std = np.sqrt(np.sum(blocks.var(axis=1), axis=1))
    mag = np.sqrt(np.sum(mean ** 2, axis=1))
    still = np.isfinite(mag) & (mag > 0) & (std < rel_std * mag)
    m = int(still.sum())
    if m == 0:
        return Stationary(np.zeros((0, 2), np.int64), w, np.full(k, np.nan), float("nan"), 0.0,
                          0.0, float("nan"), starts.size)
    level = np.median(mean[still], axis=0)
    magnitude = float(np.median(mag[still]))
    z_sign, frac = 0.0, 0.0
    if "z" in axes:
        jz = list(axes).index("z")
        lev = still & (np.abs(mean[:, jz]) > _LEVEL * mag)
        frac = float(lev.sum()) / m
        if lev.any():
            z_sign = float(np.sign(np.median(np.sign(mean[lev, jz]))))
    rate = float("nan")
    if om is not None:
        with np.errstate(invalid="ignore"):
            rate = float(np.quantile(np.sqrt(np.sum(om[still].mean(axis=1) ** 2, axis=1)),
                                     0.25))
    segments = np.zeros((0, 2), np.int64)
    if max_windows is None or n_win <= max_windows:
        edges = np.diff(np.concatenate(([0], still.astype(np.int8), [0])))
        a = np.flatnonzero(edges == 1)
        b = np.flatnonzero(edges == -1)
        long_ = (b - a) * w * dt >= min_duration_s if dt > 0 else (b - a) >= 2
        segments = np.stack([a[long_] * w, np.minimum(b[long_] * w, n)], axis=1).astype(np.int64)
    return Stationary(segments, w, level, magnitude, frac, z_sign, rate, starts.size)


def _unit_for(level_file: float) -> str | None:
    """The accelerometer unit under which a rest level (in file units) is 1 g, if any."""
    for unit, factor in _ACCEL_FACTORS.items():
        if abs(level_file * factor / G0 - 1.0) < _G_TOL:
            return unit
    return None


def sanity_warnings(record: ImuRecord, *, accel_unit: str | None = None,
                    gyro_unit: str | None = None, time_unit: str | None = None,
                    stationary: Stationary | None = None) -> list[str]:
    """Unit, frame and rate warnings for a record (see the module docstring).

    Parameters
    ----------
    record : ImuRecord
        The samples (SI).
    accel_unit, gyro_unit, time_unit : str, optional
        The units the file was read with (default: the record's, if it is an
        :class:`~inscomp.io.table.ImuFileRecord`, else SI).
    stationary : Stationary, optional
        A precomputed :func:`find_stationary` of the record (else computed on up to 2048
        windows spread over the record).

    Returns
    -------
    list of str
        Warnings, in words, naming the option that would fix each.
    """
    accel_unit = accel_unit or getattr(record, "accel_unit", None) or "m/s2"
    gyro_unit = gyro_unit or getattr(record, "gyro_unit", None) or "rad/s"
    time_unit = time_unit or getattr(record, "time_unit", None) or "s"
    out = []
    st = stationary
    if st is None:
        st = find_stationary(record.time, record.f_b, axes=record.axes, omega=record.omega_ib_b,
                             max_windows=2048)
    if st.found:
        factor = _ACCEL_FACTORS.get(accel_unit)
        level_si = st.magnitude
        if factor is not None:
            level_file = level_si / factor
            unit = _unit_for(level_file)
            if unit is not None and unit != accel_unit and \
                    _ACCEL_FACTORS[unit] != _ACCEL_FACTORS[accel_unit]:
                out.append(f"at rest |f| = {level_file:.4g} {accel_unit} where gravity is "
                           f"1 g = {G0 / factor:.6g} {accel_unit}: the data look like {unit}: use "
                           f"--accel-unit {unit} (accel_unit='{unit}')")
        elif accel_unit == "counts" and abs(level_si / G0 - 1.0) >= _G_TOL and \
                _unit_for(level_si) is not None:
            out.append(f"at rest |f| = {level_si:.4g} m/s^2 after the profile's conversion, "
                       f"expected about {G0:.4g}: check the profile's scale and zero offset")
        gravity = _unit_for(level_si / (factor or 1.0)) is not None
        if gravity and st.z_sign > 0 and st.level_fraction > 0.5:
            col = dict(zip(record.axes, record.columns))

            def neg(c):
                return c[1:] if c.startswith("-") else f"-{c}"

            fix = ",".join(f"{a}={col[a] if a == 'x' else neg(col[a])}" for a in record.axes)
            out.append(f"at rest and level the z axis (column '{col['z']}') reads +g "
                       f"(+{level_si:.4g} m/s^2 as read): not FRD, where a level sensor at rest "
                       f"reads f_z = -g (z down); the z axis points up (an FLU/ENU sensor, or "
                       f"mounted upside down): negate y and z (--accel-cols {fix})")
    if record.omega_ib_b is not None and gyro_unit not in ("deg/s", "mdeg/s"):
        omega = record.omega_ib_b
        finite = np.isfinite(omega)
        peak = float(np.max(np.abs(np.where(finite, omega, 0.0)))) if omega.size else 0.0
        spin, spin_t0 = _longest_spin(record.time, omega)
        fix = "use --gyro-unit deg/s (gyro_unit='deg/s')"
        if peak > _GYRO_MAX_RAD_S:
            out.append(f"angular rates reach {peak:.4g} rad/s, beyond any MEMS gyro's range: the "
                       f"data look like deg/s: {fix}")
        elif spin >= _GYRO_SPIN_S:
            turns = spin * _GYRO_SPIN_RAD_S / (2 * np.pi)
            out.append(f"angular rates stay above {_GYRO_SPIN_RAD_S:g} rad/s "
                       f"({np.rad2deg(_GYRO_SPIN_RAD_S):.0f} deg/s) for {spin:.3g} s from "
                       f"t = {spin_t0:.6g} s, more than {turns:.2g} turns: unless the sensor "
                       f"spins, the data look like deg/s: {fix}")
        elif np.isfinite(st.rate_at_rest) and st.rate_at_rest > _GYRO_REST_RAD_S:
            out.append(f"at rest the gyros read {st.rate_at_rest:.4g} rad/s "
                       f"({np.rad2deg(st.rate_at_rest):.3g} deg/s), more than any gyro bias: "
                       f"the data look like deg/s: {fix}")
    if time_unit in _TIME_FACTORS and record.n > 2:
        dt = record.dt
        rate = 1.0 / dt if dt > 0 else float("inf")
        if not _RATE_HZ[0] <= rate <= _RATE_HZ[1]:
            raw_dt = dt / _TIME_FACTORS[time_unit]
            fits = [u for u, fct in _TIME_FACTORS.items()
                    if _RATE_HZ[0] <= 1.0 / (raw_dt * fct) <= _RATE_HZ[1]]
            hint = f": the time looks like {fits[0]}: use --time-unit {fits[0]}" if fits else ""
            out.append(f"nominal rate {rate:.4g} Hz (step {raw_dt:.4g} {time_unit}) is outside "
                       f"the {_RATE_HZ[0]:g} Hz .. {_RATE_HZ[1] / 1e3:g} kHz of an IMU{hint}")
    return out


def _longest_spin(time: np.ndarray, omega: np.ndarray) -> tuple[float, float]:
    """Longest stretch [s] in which ``|omega|`` stays above ``_GYRO_SPIN_RAD_S``, and its
    start [s] (0 and NaN when there is none)."""
    n = omega.shape[0]
    fast = np.zeros(n, bool)
    for start in range(0, n, _CHUNK):
        block = omega[start:start + _CHUNK]
        with np.errstate(invalid="ignore"):
            fast[start:start + _CHUNK] = np.einsum("ij,ij->i", block, block) > _GYRO_SPIN_RAD_S ** 2
    if not fast.any():
        return 0.0, float("nan")
    edges = np.diff(np.concatenate(([0], fast.astype(np.int8), [0])))
    a = np.flatnonzero(edges == 1)
    b = np.flatnonzero(edges == -1) - 1
    with np.errstate(invalid="ignore"):
        span = np.nan_to_num(time[b] - time[a], nan=0.0)
    i = int(np.argmax(span))
    return float(span[i]), float(time[a[i]])


@dataclass(frozen=True)
class Validated:
    """A record that passed validation, with the repairs a policy made.

    Attributes
    ----------
    segments : list of ImuRecord
        One record, or one per segment with ``on_gap="split"``.
    keep : list of (n_i,) bool ndarray
        Per segment, True for samples the user gave, False for samples filled in.
    dt : float
        Nominal sample interval [s].
    notes : list of str
        What was repaired, in words, for the report.
    warnings : list of str
        What looks wrong but was not changed (saturation, units, frame), in words.
    saturation : dict of str to int
        Saturated samples per column (empty when no full scale was known).
    saturated : list of (n_i,) bool ndarray
        Per segment, True for samples with any channel at full scale (empty list when no
        full scale was known).
    """

    segments: list
    keep: list
    dt: float
    notes: list = field(default_factory=list)
    warnings: list = field(default_factory=list)
    saturation: dict = field(default_factory=dict)
    saturated: list = field(default_factory=list)

    @property
    def record(self) -> ImuRecord:
        """The single record (raises if the policy split it)."""
        if len(self.segments) != 1:
            raise InputError(f"Expected one segment, got {len(self.segments)}")
        return self.segments[0]


def _lines_of(record: ImuRecord):
    return getattr(record, "lines", None)


def _reindex(record: ImuRecord, index: np.ndarray) -> ImuRecord:
    """The samples ``index`` (integer array) of a record, keeping each one's file line."""
    from inscomp.io.table import ImuFileRecord

    lines = _lines_of(record)
    if lines is None and record.row_offset:
        lines = record.row_offset + np.arange(record.n)
    meta = {}
    if isinstance(record, ImuFileRecord):
        meta = dict(accel_unit=record.accel_unit, gyro_unit=record.gyro_unit,
                    time_unit=record.time_unit, time_col=record.time_col,
                    gyro_columns=record.gyro_columns, read_notes=record.read_notes,
                    read_warnings=record.read_warnings, profile=record.profile)
    return ImuFileRecord(
        time=record.time[index], f_b=record.f_b[index], axes=record.axes,
        omega_ib_b=None if record.omega_ib_b is None else record.omega_ib_b[index],
        columns=record.columns, row_offset=0,
        time_raw=None if record.time_raw is None else np.asarray(record.time_raw)[index],
        source=record.source, lines=None if lines is None else lines[index], **meta)


def _ranges(record, profile, accel_range, gyro_range):
    """(name, values, lo, hi, lsb, what) for each channel group with a known full scale."""
    from inscomp.sensors.adc import full_scale
    from inscomp.sensors.profiles import load_profile

    out = []
    prof = profile if profile is not None else getattr(record, "profile", None)
    if prof is not None:
        prof = load_profile(prof)
    k = record.f_b.shape[1]
    if accel_range is not None:
        r = np.broadcast_to(np.asarray(accel_range, np.float64), (3,))
        r = r[[AXES.index(a) for a in record.axes]] if np.ndim(accel_range) else r[:k]
        if not np.all(np.isfinite(r)) or np.any(r <= 0):
            raise InputError(f"Expected accel_range > 0 m/s^2, got {shown(accel_range)}")
        out.append(("accel", record.f_b, record.columns, -r, r, np.zeros(k),
                    "accel_range", "m/s^2"))
    elif prof is not None:
        lo, hi, lsb = full_scale(prof.accel, record.axes)
        out.append(("accel", record.f_b, record.columns, lo, hi, lsb,
                    f"profile {prof.name}", "m/s^2"))
    if record.omega_ib_b is not None:
        names = tuple(getattr(record, "gyro_columns", ()) or ("gx", "gy", "gz"))
        if gyro_range is not None:
            r = np.broadcast_to(np.asarray(gyro_range, np.float64), (3,)).copy()
            if not np.all(np.isfinite(r)) or np.any(r <= 0):
                raise InputError(f"Expected gyro_range > 0 rad/s, got {shown(gyro_range)}")
            out.append(("gyro", record.omega_ib_b, names, -r, r, np.zeros(3), "gyro_range",
                        "rad/s"))
        elif prof is not None and prof.gyro is not None:
            lo, hi, lsb = full_scale(prof.gyro, AXES)
            out.append(("gyro", record.omega_ib_b, names, lo, hi, lsb, f"profile {prof.name}",
                        "rad/s"))
    return out


def _check_saturation(record, groups, on_saturation):
    from inscomp.sensors.adc import saturation_mask

    lines = _lines_of(record)
    counts, any_sat, warnings = {}, np.zeros(record.n, bool), []
    for _, values, names, lo, hi, lsb, what, unit in groups:
        tol = np.where(lsb > 0, 2.0 * lsb, 0.01 * (hi - lo) / 2)
        beyond = (values > hi + tol) | (values < lo - tol)
        if beyond.any():
            rows, cols = np.nonzero(beyond)
            i = int(rows.min())
            j = int(cols[rows == i][0])
            raise InputError(
                f"column '{names[j]}': expected values within {lo[j]:.6g} .. {hi[j]:.6g} {unit} "
                f"(full scale of {what}), got {values[i, j]:.6g} {unit} at "
                f"{_place(i, record.row_offset, lines)} (t = {record.time[i]:.6g} s): the unit "
                f"or the profile is wrong", column=names[j],
                row=_row(i, record.row_offset, lines), time=float(record.time[i]))
        sat = saturation_mask(values, lo, hi, lsb)
        for j, name in enumerate(names):
            c = int(np.count_nonzero(sat[:, j]))
            counts[name] = c
            if not c:
                continue
            i = int(np.argmax(sat[:, j]))
            if on_saturation == "error":
                raise InputError(
                    f"column '{names[j]}': expected samples inside the full scale {lo[j]:.6g} .. "
                    f"{hi[j]:.6g} {unit} ({what}), got {c} sample(s) at full scale, the first "
                    f"{values[i, j]:.6g} {unit} at {_place(i, record.row_offset, lines)} "
                    f"(t = {record.time[i]:.6g} s): the sensor saturated "
                    f"(on_saturation='flag' keeps them, flagged)", column=name,
                    row=_row(i, record.row_offset, lines), time=float(record.time[i]))
            warnings.append(f"column '{name}': {c} sample(s) at full scale ({lo[j]:.6g} .. "
                            f"{hi[j]:.6g} {unit}, {what}), the first at "
                            f"{_place(i, record.row_offset, lines)}: the sensor saturated there")
        any_sat |= sat.any(axis=1)
    return counts, any_sat, warnings


def validate_record(record: ImuRecord, *, on_gap: str = "error", max_gap_factor: float = 1.5,
                    jitter_rtol: float = 0.25, max_gap_s: float | None = MAX_FILL_S,
                    on_unsorted: str = "error", on_duplicate: str = "error",
                    on_jitter: str = "error", profile=None, accel_range=None, gyro_range=None,
                    on_saturation: str = "flag", sanity: bool = True,
                    accel_unit: str | None = None, on_repeat: str = "keep") -> Validated:
    """Validate a record and apply the policies.

    Parameters
    ----------
    record : ImuRecord
        The samples as read.
    on_gap : {"error", "interpolate", "split"}
        What to do with gaps (see the module docstring).
    max_gap_factor : float
        A time step longer than this many nominal steps is a gap.
    jitter_rtol : float
        Largest accepted relative deviation of a time step from the nominal one.
    max_gap_s : float, optional
        With ``"interpolate"``: the longest gap [s] that may be filled; longer ones raise.
        Default (and None) :data:`inscomp.records.MAX_FILL_S` = 10 s; give a larger number of
        seconds to fill longer gaps (CLI ``--max-fill-s``).
    on_unsorted : {"error", "sort"}
        Samples out of time order.
    on_duplicate : {"error", "drop"}
        Repeated time stamps.
    on_jitter : {"error", "nominal"}
        Irregular steps.
    profile : str or Path or SensorProfile, optional
        Sensor profile whose full scale is checked (default: the one the reader was given).
    accel_range : float or (3,) array_like, optional
        Full scale +/- [m/s^2] (overrides the profile's).
    gyro_range : float or (3,) array_like, optional
        Full scale +/- [rad/s] (overrides the profile's).
    on_saturation : {"flag", "error"}
        Samples at full scale: flagged and counted, or rejected.
    sanity : bool
        Add the unit, frame and rate warnings.
    accel_unit : str, optional
        The unit the file was read with, for the wording of the unit warning (default: the
        record's own when it came from :func:`inscomp.io.table.read_imu`).
    on_repeat : {"keep", "drop"}
        Samples repeating the previous one in every channel.

    Returns
    -------
    Validated

    Raises
    ------
    InputError
        On NaN/Inf, non-monotonic or duplicate time, irregular sampling, a gap, or a
        saturated sample that the policy does not allow, or a value beyond full scale,
        naming the column and the first bad row.
    """
    for name, value, allowed in (("on_gap", on_gap, GAP_POLICIES),
                                 ("on_unsorted", on_unsorted, ORDER_POLICIES),
                                 ("on_duplicate", on_duplicate, DUPLICATE_POLICIES),
                                 ("on_jitter", on_jitter, JITTER_POLICIES),
                                 ("on_saturation", on_saturation, SATURATION_POLICIES),
                                 ("on_repeat", on_repeat, REPEAT_POLICIES)):
        if value not in allowed:
            raise InputError(f"Expected {name} in {allowed}, got {shown(value)}")
    if max_gap_s is None:
        max_gap_s = MAX_FILL_S
    try:
        max_gap_s = float(max_gap_s)
    except (TypeError, ValueError):
        raise InputError(f"Expected max_gap_s (--max-fill-s) as a number of seconds >= 0, got "
                         f"{shown(max_gap_s)}") from None
    if not (np.isfinite(max_gap_s) and max_gap_s >= 0):
        raise InputError(f"Expected max_gap_s (--max-fill-s) as a finite number of seconds >= 0, "
                         f"got {shown(max_gap_s)}")
    notes = list(getattr(record, "read_notes", ()))
    time_col = getattr(record, "time_col", "time")
    lines = _lines_of(record)
    check_finite(record.f_b, record.columns, record.time, row_offset=record.row_offset,
                 lines=lines)
    if record.omega_ib_b is not None:
        check_finite(record.omega_ib_b,
                     tuple(getattr(record, "gyro_columns", ()) or ("gx", "gy", "gz")),
                     record.time, row_offset=record.row_offset, lines=lines)
    if on_unsorted == "sort" or on_duplicate == "drop":
        check_finite(record.time, [time_col], None, row_offset=record.row_offset, lines=lines)
    if on_unsorted == "sort":
        d = np.diff(record.time)
        if np.any(d < 0):
            order = np.argsort(record.time, kind="stable")
            moved = int(np.count_nonzero(order != np.arange(record.n)))
            record = _reindex(record, order)
            notes.append(f"sorted {moved} sample(s) that were out of time order")
    if on_duplicate == "drop":
        d = np.diff(record.time)
        dup = np.concatenate(([False], d == 0))
        if dup.any():
            kept = np.flatnonzero(~dup)
            differ = int(np.count_nonzero(np.any(record.f_b[1:][d == 0] !=
                                                 record.f_b[:-1][d == 0], axis=1)))
            record = _reindex(record, kept)
            extra = f" ({differ} with other values than the kept one)" if differ else ""
            notes.append(f"dropped {int(dup.sum())} sample(s) repeating a time stamp{extra}")
    repeat_warning = None
    if record.n > 1:
        chans = record.f_b if record.omega_ib_b is None else \
            np.concatenate([record.f_b, record.omega_ib_b], axis=1)
        rep = np.concatenate(([False], np.all(chans[1:] == chans[:-1], axis=1)))
        n_rep = int(np.count_nonzero(rep))
        if n_rep and on_repeat == "drop":
            record = _reindex(record, np.flatnonzero(~rep))
            notes.append(f"dropped {n_rep} sample(s) repeating the previous sample in every "
                         f"channel")
        elif n_rep > 0.01 * record.n and chans.shape[1] >= 4:
            repeat_warning = (f"{n_rep} sample(s) ({100 * n_rep / record.n:.3g} %) repeat the "
                              f"previous sample exactly in all {chans.shape[1]} channels: a "
                              f"logger polling faster than the sensor updates? (on_repeat="
                              f"'drop' keeps the first of each run)")
    lines = _lines_of(record)
    tb = check_time(record.time, column=time_col, row_offset=record.row_offset,
                    max_gap_factor=max_gap_factor, jitter_rtol=jitter_rtol, on_jitter=on_jitter,
                    lines=lines)
    # the step the kernels use: the record's nominal step (the start of the record, as a
    # stream sees it), or the mean step when irregular steps are accepted as uniform
    dt = record.dt
    if tb.irregular:
        dt = tb.mean_dt
        notes.append(f"treated {tb.irregular} irregular time step(s) (up to "
                     f"{100 * tb.max_deviation:.3g} % off the median step {tb.dt:.6g} s) as "
                     f"uniform at the mean step dt = {dt:.6g} s (on_jitter='nominal')")
    warnings: list[str] = list(getattr(record, "read_warnings", ()))
    if repeat_warning:
        warnings.append(repeat_warning)
    saturation: dict = {}
    sat_mask = None
    groups = _ranges(record, profile, accel_range, gyro_range)
    if groups:
        saturation, sat_mask, w = _check_saturation(record, groups, on_saturation)
        warnings.extend(w)
    if sanity:
        warnings.extend(sanity_warnings(record, accel_unit=accel_unit))
    extra = dict(warnings=warnings, saturation=saturation)
    if tb.gaps.size == 0:
        return Validated([record], [np.ones(record.n, bool)], dt, notes,
                         saturated=[sat_mask] if sat_mask is not None else [], **extra)
    g = int(tb.gaps[0])
    t = record.time
    if on_gap == "error":
        raise InputError(
            f"column '{time_col}': expected a time step of {dt:.6g} s, got a gap of "
            f"{t[g + 1] - t[g]:.6g} s ({round((t[g + 1] - t[g]) / dt) - 1} missing samples) at "
            f"{record.where(g + 1)}; use on_gap='interpolate' or 'split' (CLI: --on-gap)",
            column=time_col, row=_row(g + 1, record.row_offset, lines), time=float(t[g + 1]))
    if on_gap == "split":
        bounds = np.concatenate(([0], tb.gaps + 1, [record.n]))
        segs, masks = [], []
        for a, b in zip(bounds[:-1], bounds[1:]):
            if b - a < 2:
                raise InputError(f"column '{time_col}': a segment between gaps holds {b - a} "
                                 f"sample at {record.where(int(a))}; expected at least 2",
                                 column=time_col, row=_row(int(a), record.row_offset, lines),
                                 time=float(t[a]))
            if lines is not None:
                segs.append(_reindex(record, np.arange(int(a), int(b))))
            else:
                segs.append(record.select(slice(int(a), int(b))))
            if sat_mask is not None:
                masks.append(sat_mask[a:b])
        notes.append(f"split at {tb.gaps.size} gap(s) into {len(segs)} segments")
        return Validated(segs, [np.ones(s.n, bool) for s in segs], dt, notes, saturated=masks,
                         **extra)
    # interpolate: rebuild a uniform grid through the original samples
    spans = t[tb.gaps + 1] - t[tb.gaps]
    too_long = spans > max_gap_s
    if too_long.any():
        k = int(np.argmax(too_long))
        gi = int(tb.gaps[k])
        span = float(spans[k])
        raise InputError(
            f"column '{time_col}': expected gaps of at most {max_gap_s:g} s to fill (max_gap_s, "
            f"CLI --max-fill-s), got a gap of {span:.6g} s ({span / dt:.4g} samples at "
            f"{dt:.6g} s) at {record.where(gi + 1)}: filling it would make up the motion; give a "
            f"larger max_gap_s (--max-fill-s SECONDS) to fill it anyway, or on_gap='split' to "
            f"process the parts apart", column=time_col,
            row=_row(gi + 1, record.row_offset, lines), time=float(t[gi + 1]))
    filling = int(np.sum(np.rint(spans / dt))) - spans.size
    if filling > _MAX_FILLED:
        raise InputError(f"column '{time_col}': filling the {spans.size} gap(s) would make up "
                         f"{filling} samples, more than the {_MAX_FILLED} inscomp fills in one "
                         f"record; use on_gap='split' (CLI --on-gap split)", column=time_col)
    pieces_t, keep = [], []
    prev = 0
    for gi in tb.gaps:
        gi = int(gi)
        span = t[gi + 1] - t[gi]
        m = int(round(span / dt)) - 1
        pieces_t.append(t[prev:gi + 1])
        keep.append(np.ones(gi + 1 - prev, bool))
        pieces_t.append(t[gi] + span * np.arange(1, m + 1) / (m + 1))
        keep.append(np.zeros(m, bool))
        prev = gi + 1
    pieces_t.append(t[prev:])
    keep.append(np.ones(record.n - prev, bool))
    t_new = np.concatenate(pieces_t)
    keep_mask = np.concatenate(keep)
    f_new = np.empty((t_new.size, record.f_b.shape[1]))
    for j in range(record.f_b.shape[1]):
        f_new[:, j] = np.interp(t_new, t, record.f_b[:, j])
    omega = None
    if record.omega_ib_b is not None:
        omega = np.stack([np.interp(t_new, t, record.omega_ib_b[:, j]) for j in range(3)], axis=1)
    filled = int((~keep_mask).sum())
    notes.append(f"interpolated {filled} missing sample(s) in {tb.gaps.size} gap(s)")
    time_raw = None
    if record.time_raw is not None:
        raw = np.asarray(record.time_raw)
        if raw.dtype.kind in "Mm":   # date-times keep their type; made-up samples are NaT
            time_raw = np.full(t_new.size, np.array("NaT", dtype=raw.dtype))
        elif raw.dtype.kind == "f":
            time_raw = np.full(t_new.size, np.nan, dtype=raw.dtype)
        else:
            time_raw = np.empty(t_new.size, dtype=object)
            time_raw[~keep_mask] = None
        time_raw[keep_mask] = raw
    rec = ImuRecord(time=t_new, f_b=f_new, axes=record.axes, omega_ib_b=omega,
                    columns=record.columns, row_offset=0, time_raw=time_raw, source=record.source)
    saturated = []
    if sat_mask is not None:
        full = np.zeros(t_new.size, bool)
        full[keep_mask] = sat_mask
        saturated = [full]
    return Validated([rec], [keep_mask], dt, notes, saturated=saturated, **extra)
