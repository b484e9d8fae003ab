"""Validation at the edge: time base, gaps, finite values.

The kernels of inscomp assume uniformly sampled data, so every reader passes its samples
through :func:`validate_record` before anything is computed. By default nothing is repaired:
the first problem raises :class:`~inscomp.errors.InputError` naming the column, the row
(file line, or array index) and the time. Explicit policies may repair gaps:

``on_gap="error"`` (default)
    A gap raises.
``on_gap="interpolate"``
    Missing samples are filled on the uniform grid by linear interpolation; the result says
    which samples are original (``keep``) so that outputs hold only the user's rows.
``on_gap="split"``
    The record is cut at each gap into segments processed independently.

Definitions (``dt`` is the median time step):

- *non-monotonic*: a time step < 0; *duplicate*: a time step == 0;
- *gap*: a time step > ``max_gap_factor * dt`` (default 1.5, i.e. at least one missing sample);
- *irregular*: any other step that differs from ``dt`` by more than ``jitter_rtol * dt``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .errors import InputError
from .record import ImuRecord

__all__ = ["GAP_POLICIES", "Validated", "validate_record", "check_time", "check_finite"]

GAP_POLICIES = ("error", "interpolate", "split")
_CHUNK = 1 << 20


def _place(i: int, row_offset: int) -> str:
    return f"line {i + row_offset}" if row_offset else f"index {i}"


def check_finite(values: np.ndarray, columns, time: np.ndarray | None = None, *,
                 row_offset: int = 0) -> None:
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
                f"{_place(g, row_offset)}{when}", column=columns[j], row=g + row_offset,
                time=None if time is None else float(time[g]))


@dataclass(frozen=True)
class TimeBase:
    """What :func:`check_time` found: nominal step and the gaps.

    Attributes
    ----------
    dt : float
        Nominal (median) sample interval [s].
    gaps : (m,) ndarray of int
        Index ``i`` of each gap: the step from sample ``i`` to ``i + 1`` is a gap.
    """

    dt: float
    gaps: np.ndarray


def check_time(time: np.ndarray, *, column: str = "time", row_offset: int = 0,
               max_gap_factor: float = 1.5, jitter_rtol: float = 0.25) -> TimeBase:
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

    Returns
    -------
    TimeBase
        Nominal step [s] and the indices of the gaps.

    Raises
    ------
    InputError
        At the first non-finite, decreasing, duplicate or irregular time stamp.
    """
    n = time.shape[0]
    if n < 2:
        raise InputError(f"column '{column}': expected at least 2 samples, got {n}", column=column)
    check_finite(time, [column], None, row_offset=row_offset)
    # order first: a decreasing or repeated time stamp is reported before anything else
    for start in range(0, n - 1, _CHUNK):
        d = np.diff(time[start: min(n, start + _CHUNK + 1)])
        bad = np.flatnonzero(d <= 0)
        if bad.size:
            g = start + int(bad[0])
            where = _place(g + 1, row_offset)
            kw = dict(column=column, row=g + 1 + row_offset, time=float(time[g + 1]))
            now, before = float(time[g + 1]), float(time[g])
            if now < before:
                raise InputError(f"column '{column}': expected strictly increasing time, got "
                                 f"{now!r} at {where} after {before!r}", **kw)
            raise InputError(f"column '{column}': expected strictly increasing time, got a "
                             f"duplicate time stamp {now!r} at {where}", **kw)
    dt = float(np.median(np.diff(time[: min(n, 200_001)])))
    gaps = []
    for start in range(0, n - 1, _CHUNK):
        seg = time[start: min(n, start + _CHUNK + 1)]
        d = np.diff(seg)
        bad = np.abs(d - dt) > jitter_rtol * dt
        if not bad.any():
            continue
        for i in np.flatnonzero(bad):
            g = start + int(i)
            step = d[i]
            where = _place(g + 1, row_offset)
            kw = dict(column=column, row=g + 1 + row_offset, time=float(time[g + 1]))
            if step > max_gap_factor * dt:
                gaps.append(g)
                continue
            raise InputError(
                f"column '{column}': expected a time step of {dt:.6g} s (+/- "
                f"{100 * jitter_rtol:.0f} %), got {step:.6g} s at {where}; the sampling is "
                f"irregular: resample the data first", **kw)
    return TimeBase(dt=dt, gaps=np.asarray(gaps, dtype=np.int64))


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
    """

    segments: list
    keep: list
    dt: float
    notes: list = field(default_factory=list)

    @property
    def record(self) -> ImuRecord:
        """The single record (raises if the policy split it)."""
        if len(self.segments) != 1:
            raise InputError(f"Expected one segment, got {len(self.segments)}")
        return self.segments[0]


def validate_record(record: ImuRecord, *, on_gap: str = "error", max_gap_factor: float = 1.5,
                    jitter_rtol: float = 0.25, max_gap_s: float | None = None) -> Validated:
    """Validate a record and apply the gap policy.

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

    Returns
    -------
    Validated

    Raises
    ------
    InputError
        On NaN/Inf, non-monotonic or duplicate time, irregular sampling, or a gap that the
        policy does not allow, naming the column and the first bad row.
    """
    if on_gap not in GAP_POLICIES:
        raise InputError(f"Expected on_gap in {GAP_POLICIES}, got {on_gap!r}")
    check_finite(record.f_b, record.columns, record.time, row_offset=record.row_offset)
    if record.omega_ib_b is not None:
        check_finite(record.omega_ib_b, ("gx", "gy", "gz"), record.time,
                     row_offset=record.row_offset)
    tb = check_time(record.time, row_offset=record.row_offset, max_gap_factor=max_gap_factor,
                    jitter_rtol=jitter_rtol)
    dt = tb.dt
    if tb.gaps.size == 0:
        return Validated([record], [np.ones(record.n, bool)], dt)
    g = int(tb.gaps[0])
    t = record.time
    if on_gap == "error":
        raise InputError(
            f"column 'time': expected a time step of {dt:.6g} s, got a gap of "
            f"{t[g + 1] - t[g]:.6g} s ({round((t[g + 1] - t[g]) / dt) - 1} missing samples) at "
            f"{record.where(g + 1)}; use on_gap='interpolate' or 'split' (CLI: --on-gap)",
            column="time", row=g + 1 + record.row_offset, time=float(t[g + 1]))
    notes = []
    if on_gap == "split":
        bounds = np.concatenate(([0], tb.gaps + 1, [record.n]))
        segs = []
        for a, b in zip(bounds[:-1], bounds[1:]):
            if b - a < 2:
                raise InputError(f"column 'time': a segment between gaps holds {b - a} sample "
                                 f"at {record.where(int(a))}; expected at least 2", column="time",
                                 row=int(a) + record.row_offset, time=float(t[a]))
            segs.append(record.select(slice(int(a), int(b))))
        notes.append(f"split at {tb.gaps.size} gap(s) into {len(segs)} segments")
        return Validated(segs, [np.ones(s.n, bool) for s in segs], dt, notes)
    # interpolate: rebuild a uniform grid through the original samples
    pieces_t, keep = [], []
    prev = 0
    for gi in tb.gaps:
        gi = int(gi)
        span = t[gi + 1] - t[gi]
        if max_gap_s is not None and span > max_gap_s:
            raise InputError(f"column 'time': gap of {span:.6g} s at {record.where(gi + 1)} is "
                             f"longer than max_gap_s = {max_gap_s:g} s", column="time",
                             row=gi + 1 + record.row_offset, time=float(t[gi + 1]))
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
        time_raw = np.empty(t_new.size, dtype=object)
        time_raw[keep_mask] = record.time_raw
        time_raw[~keep_mask] = None
    rec = ImuRecord(time=t_new, f_b=f_new, axes=record.axes, omega_ib_b=omega,
                    columns=record.columns, row_offset=0, time_raw=time_raw, source=record.source)
    return Validated([rec], [keep_mask], dt, notes)
