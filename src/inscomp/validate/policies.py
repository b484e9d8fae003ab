"""Validation policies: :func:`validate_record` checks a record and applies them.

The kernels of inscomp assume uniformly sampled data, so every record passes through
:func:`validate_record` (:func:`load_imu`: read, then validate) before anything is
computed. By default nothing is repaired: the first problem raises
:class:`~inscomp.errors.InputError` naming the column, the row (file line, or array index)
and the time. Explicit policies may repair:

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
    Irregular steps are accepted: the samples are processed as if uniformly spaced, which
    is what the kernels assume, at the *mean* of the steps that are not gaps (so that the
    record keeps its duration; :attr:`Validated.dt`); the time stamps themselves are kept
    and written back unchanged. Gaps are still gaps.
``on_saturation``
    Samples at full scale are flagged (default) or rejected
    (:mod:`inscomp.validate.saturation`).

Every repair is counted in :attr:`Validated.notes`; the sanity checks
(:mod:`inscomp.validate.sanity`) and what the reader saw add :attr:`Validated.warnings`.
The definitions of gaps and irregular steps are :mod:`inscomp.validate.timebase`'s.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from inscomp.errors import InputError, about_file, shown
from inscomp.io import read_imu
from inscomp.records import MAX_FILL_S, ImuFileRecord, ImuRecord
from inscomp.validate.sanity import sanity_warnings
from inscomp.validate.saturation import SATURATION_POLICIES, _check_saturation, _ranges
from inscomp.validate.timebase import JITTER_POLICIES, _row, check_finite, check_time

__all__ = ["GAP_POLICIES", "JITTER_POLICIES", "ORDER_POLICIES", "DUPLICATE_POLICIES",
           "SATURATION_POLICIES", "REPEAT_POLICIES", "Validated", "validate_record",
           "load_imu", "one_segment_error"]

#: What validation does with a gap.
GAP_POLICIES = ("error", "interpolate", "split")
#: What validation does with samples repeating the previous one in every channel.
REPEAT_POLICIES = ("keep", "drop")
#: What validation does with samples out of time order.
ORDER_POLICIES = ("error", "sort")
#: What validation does with repeated time stamps.
DUPLICATE_POLICIES = ("error", "drop")
#: Most samples ``on_gap="interpolate"`` makes up in one record, whatever ``max_gap_s``.
_MAX_FILLED = 50_000_000
_WHAT = "a CSV or Parquet table"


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
            raise one_segment_error(len(self.segments))
        return self.segments[0]


def one_segment_error(n_segments: int) -> InputError:
    """The error of a command that needs one record, given the ``n_segments`` parts that
    ``on_gap="split"`` cut it into (the gap error itself suggests that policy)."""
    return InputError(f"Expected one record without gaps, got {n_segments} segments "
                      f"(on_gap='split' cut it at its gaps, CLI --on-gap split): this needs "
                      f"one; fill the gaps instead (on_gap='interpolate', CLI --on-gap "
                      f"interpolate, up to max_gap_s / --max-fill-s) or cut the file to a part "
                      f"without gaps")


def _lines_of(record: ImuRecord):
    return getattr(record, "lines", None)


def _reindex(record: ImuRecord, index: np.ndarray) -> ImuRecord:
    """The samples ``index`` (integer array) of a record, keeping each one's file line."""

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


def _enough(n: int, time_col: str) -> None:
    """The error of a record left with fewer than 2 samples by a policy that drops some
    (worded as the time check and the chunked validator word it)."""
    if n < 2:
        raise InputError(f"column '{time_col}': expected at least 2 samples, got {n}",
                         column=time_col)


def check_policies(*, on_gap, on_unsorted, on_duplicate, on_jitter, on_saturation, on_repeat,
                   max_gap_s) -> float:
    """The policies of :func:`validate_record` (and of its chunked form) checked; returns
    ``max_gap_s`` as a float [s] (None: :data:`~inscomp.records.MAX_FILL_S`).

    Raises
    ------
    InputError
        An unknown policy, or a ``max_gap_s`` that is not a finite number >= 0.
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
    return max_gap_s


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
        record's own when it came from :func:`inscomp.io.read_imu`).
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
    max_gap_s = check_policies(on_gap=on_gap, on_unsorted=on_unsorted,
                               on_duplicate=on_duplicate, on_jitter=on_jitter,
                               on_saturation=on_saturation, on_repeat=on_repeat,
                               max_gap_s=max_gap_s)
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
            _enough(kept.size, time_col)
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
            _enough(record.n - n_rep, time_col)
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
        for a, b in zip(bounds[:-1], bounds[1:], strict=True):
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


def load_imu(path, *, time_col: str = "time", accel_cols=None, accel_unit: str = "m/s2",
             time_unit: str = "s", gyro_cols: Sequence[str] | None = None,
             gyro_unit: str = "rad/s", names: Sequence[str] | None = None,
             header: str | bool = "auto", delimiter: str | None = None,
             on_bad_line: str = "error", profile=None, time_offset_s: float = 0.0,
             on_gap: str = "error", max_gap_factor: float = 1.5, jitter_rtol: float = 0.25,
             max_gap_s: float | None = MAX_FILL_S, on_unsorted: str = "error",
             on_duplicate: str = "error", on_jitter: str = "error",
             on_saturation: str = "flag", sanity: bool = True, on_repeat: str = "keep"):
    """Read (:func:`inscomp.io.read_imu`) and validate (:func:`validate_record`).

    Parameters are those of the two functions, which see; ``max_gap_s`` [s] is the longest
    gap ``on_gap="interpolate"`` fills (default :data:`inscomp.records.MAX_FILL_S`; CLI
    ``--max-fill-s``).

    Returns
    -------
    Validated
        With the reader's notes (dropped lines, date-times taken as UTC) first in ``notes``.

    Raises
    ------
    InputError
        Anything either step rejects, naming the file.
    """
    rec = read_imu(path, time_col=time_col, accel_cols=accel_cols, accel_unit=accel_unit,
                   time_unit=time_unit, gyro_cols=gyro_cols, gyro_unit=gyro_unit, names=names,
                   header=header, delimiter=delimiter, on_bad_line=on_bad_line, profile=profile,
                   time_offset_s=time_offset_s)
    with about_file(path, _WHAT):
        return validate_record(rec, on_gap=on_gap, max_gap_factor=max_gap_factor,
                               jitter_rtol=jitter_rtol, max_gap_s=max_gap_s,
                               on_unsorted=on_unsorted, on_duplicate=on_duplicate,
                               on_jitter=on_jitter, on_saturation=on_saturation, sanity=sanity,
                               on_repeat=on_repeat)
