"""The time base: finite values, strictly increasing time, uniform sampling but for gaps.

:func:`check_time` and :func:`check_finite` raise at the first problem, naming the column,
the row (file line, or array index) and the time; :func:`summarize_time` counts the same
problems without raising (for inspection). The kernels of inscomp assume uniformly sampled
data; what a policy may repair is :func:`inscomp.validate.validate_record`'s.

Definitions (``dt`` is the nominal step, :func:`inscomp.records.nominal_dt`: the median of
the first :data:`~inscomp.records.DT_STEPS` steps, as a stream finds it):

- *non-monotonic*: a time step < 0; *duplicate*: a time step == 0;
- *gap*: a time step > ``max_gap_factor * dt`` (default 1.5, i.e. at least one missing sample);
- *irregular*: any other step that differs from ``dt`` by more than ``jitter_rtol * dt``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from inscomp.errors import InputError, shown
from inscomp.records import nominal_dt

__all__ = ["JITTER_POLICIES", "TimeBase", "TimeSummary", "check_finite", "check_time",
           "summarize_time"]

#: What :func:`check_time` does with irregular steps.
JITTER_POLICIES = ("error", "nominal")
#: Samples checked at a time (bounded memory on long records).
_CHUNK = 1 << 20


def _place(i: int, row_offset: int, lines=None, index_offset: int = 0) -> str:
    """Where sample ``i`` is, for a message: its file line, or its index (``index_offset``
    added: the index of sample 0 of a chunk in its record)."""
    if lines is not None:
        return f"line {int(lines[i])}"
    return f"line {i + row_offset}" if row_offset else f"index {i + index_offset}"


def _row(i: int, row_offset: int, lines=None, index_offset: int = 0) -> int:
    """Where sample ``i`` is, for :attr:`InputError.row`: its file line, or its index."""
    if lines is not None:
        return int(lines[i])
    return i + row_offset if row_offset else i + index_offset



def check_finite(values: np.ndarray, columns, time: np.ndarray | None = None, *,
                 row_offset: int = 0, lines: np.ndarray | None = None,
                 index_offset: int = 0) -> None:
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
    index_offset : int
        Index of sample 0 in its record, for the message of samples reported by index (a
        chunk of a record).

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
                f"{_place(g, row_offset, lines, index_offset)}{when}", column=columns[j],
                row=_row(g, row_offset, lines, index_offset),
                time=None if time is None else float(time[g]))


@dataclass(frozen=True)
class TimeBase:
    """What :func:`check_time` found: nominal step, the gaps and the accepted jitter.

    Attributes
    ----------
    dt : float
        Nominal sample interval [s] (:func:`inscomp.records.nominal_dt`).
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


def check_time(time: np.ndarray, *, column: str = "time", row_offset: int = 0,
               max_gap_factor: float = 1.5, jitter_rtol: float = 0.25,
               on_jitter: str = "error", lines: np.ndarray | None = None,
               dt: float | None = None, index_offset: int = 0) -> TimeBase:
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
    dt : float, optional
        The nominal step [s], where it is known (a piece of a record checked against the
        record's step); default :func:`inscomp.records.nominal_dt` of ``time``.
    index_offset : int
        Index of sample 0 in its record, for the message of samples reported by index (a
        piece of a record).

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
    check_finite(time, [column], None, row_offset=row_offset, lines=lines,
                 index_offset=index_offset)
    # order first: a decreasing or repeated time stamp is reported before anything else
    for start in range(0, n - 1, _CHUNK):
        d = np.diff(time[start: min(n, start + _CHUNK + 1)])
        bad = np.flatnonzero(d <= 0)
        if bad.size:
            g = start + int(bad[0])
            where = _place(g + 1, row_offset, lines, index_offset)
            kw = dict(column=column, row=_row(g + 1, row_offset, lines, index_offset),
                      time=float(time[g + 1]))
            now, before = float(time[g + 1]), float(time[g])
            if now < before:
                raise InputError(f"column '{column}': expected strictly increasing time, got "
                                 f"{shown(now)} at {where} after {shown(before)}", **kw)
            raise InputError(f"column '{column}': expected strictly increasing time, got a "
                             f"duplicate time stamp {shown(now)} at {where}", **kw)
    dt = nominal_dt(time) if dt is None else float(dt)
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
                    f"{_place(g + 1, row_offset, lines, index_offset)}; the sampling is "
                    f"irregular: resample the data first (or on_jitter='nominal')",
                    column=column, row=_row(g + 1, row_offset, lines, index_offset),
                    time=float(time[g + 1]))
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
