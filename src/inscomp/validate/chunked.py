"""Validation in chunks: :func:`~inscomp.validate.validate_record` on a record read chunk by
chunk, in memory bounded by the chunk.

:class:`ChunkValidator` takes the chunks of :class:`inscomp.io.ImuChunks` in order and
applies the checks and policies of :func:`~inscomp.validate.policies.validate_record` to
them: finite values, time order, duplicates (``on_duplicate="drop"``), repeated samples
(``on_repeat``), the time base (gaps, irregular steps), full scale, the sanity checks, and
the gap policies (``"error"``, ``"interpolate"``: the missing samples filled between their
neighbours exactly as ``np.interp`` fills them over the whole record; ``"split"``: a new
segment after each gap). It yields :class:`ValidChunk` objects whose concatenation, per
segment, is what ``validate_record`` returns for the whole record, bit for bit.

Errors are those of ``validate_record``, word for word, and the same one is raised: every
check keeps the first problem it finds, and when the record ends the problem that
``validate_record`` meets first -- in the order of its checks, not of the file -- is raised
(a NaN at the end of the file before a time going back at its start, as in memory). Until
then the chunks keep coming (:attr:`ChunkValidator.failed` says a problem was found), so
that a problem which the reader finds later still takes precedence.

What needs the whole record before anything can be computed is not done here but by the
caller, with a first pass (:class:`ValidatedChunks` can be iterated again): the mean step of
``on_jitter="nominal"`` (the step the kernels use), whether the record splits
(``on_gap="split"``). ``on_unsorted="sort"`` is honoured while the time does not go back; a
record whose time does raises :class:`~inscomp.io.chunked.WholeFileNeeded` (sorting needs
the whole record in memory: :func:`~inscomp.validate.load_imu`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from inscomp.errors import InputError, about_file, shown
from inscomp.io.chunked import ReadAhead, WholeFileNeeded
from inscomp.io.imu import ImuChunk, ImuChunks
from inscomp.records import DT_STEPS, MAX_FILL_S, nominal_dt
from inscomp.validate.policies import (
    _MAX_FILLED,
    check_policies,
)
from inscomp.validate.sanity import SanityStream
from inscomp.validate.saturation import SaturationStream, _ranges
from inscomp.validate.timebase import _CHUNK, _place, _row, check_finite

__all__ = ["ValidChunk", "StreamSummary", "ChunkValidator", "ValidatedChunks", "RecordChunks",
           "validate_chunks"]

# the order in which validate_record meets its problems (lowest first)
_FINITE_F, _FINITE_W, _FINITE_T0, _FEW, _FINITE_T, _ORDER, _JITTER = range(7)
_SAT = 10          # + 2 per group: beyond full scale, then saturated (on_saturation="error")
_GAP, _FILL = 30, 31


@dataclass
class ValidChunk:
    """Validated samples: the next ``n`` of segment ``segment``.

    Attributes
    ----------
    segment : int
        Segment index (0 unless ``on_gap="split"`` cut the record).
    start : int
        Index of the first sample in its segment.
    time : (n,) ndarray
        [s].
    f_b : (n, k) ndarray
        [m/s^2].
    omega_ib_b : (n, 3) ndarray or None
        [rad/s].
    keep : (n,) bool ndarray or None
        False for samples filled in (``on_gap="interpolate"``); None: all are the user's.
    time_raw : pyarrow.Array
        The time column as the file holds it, of the user's samples (``keep``) only.
    position : int
        Bytes of the file read so far, for progress.
    """

    segment: int
    start: int
    time: np.ndarray
    f_b: np.ndarray
    omega_ib_b: np.ndarray | None
    keep: np.ndarray | None
    time_raw: object
    position: int = 0

    @property
    def n(self) -> int:
        return self.time.shape[0]


@dataclass(frozen=True)
class StreamSummary:
    """What a complete pass of :class:`ChunkValidator` found (as
    :class:`~inscomp.validate.Validated` has it, without the samples).

    Attributes
    ----------
    dt : float
        The step the kernels use [s] (the mean step where ``on_jitter="nominal"`` accepted
        irregular steps).
    notes, warnings : list of str
    saturation : dict of str to int
    segments : list of int
        Samples per segment (filled ones included).
    kept : list of int
        The user's samples per segment.
    """

    dt: float
    notes: list = field(default_factory=list)
    warnings: list = field(default_factory=list)
    saturation: dict = field(default_factory=dict)
    segments: list = field(default_factory=list)
    kept: list = field(default_factory=list)

    @property
    def n(self) -> int:
        """Samples of all segments (filled ones included)."""
        return sum(self.segments)


class _Blocks:
    """The mean step of :func:`~inscomp.validate.timebase.check_time`, summed over the same
    blocks of ``_CHUNK`` steps from the record's start, so that it has the same bits."""

    def __init__(self, factor: float, rtol: float):
        self.factor, self.rtol = factor, rtol
        self.buf: list = []
        self.size = 0
        self.total = 0.0
        self.steps = 0

    def push(self, t: np.ndarray, dt: float) -> None:
        self.buf.append(t)
        self.size += t.shape[0]
        while self.size >= _CHUNK + 1:
            allt = np.concatenate(self.buf)
            self._block(allt[: _CHUNK + 1], dt)
            rest = allt[_CHUNK:]
            self.buf, self.size = [rest], rest.shape[0]

    def _block(self, t: np.ndarray, dt: float) -> None:
        d = np.diff(t)
        if not d.size:
            return
        dev = np.abs(d - dt)
        bad = dev > self.rtol * dt
        if not bad.any():
            self.total += float(t[-1] - t[0])
            self.steps += d.size
            return
        is_gap = d > self.factor * dt
        self.total += float(d[~is_gap].sum())
        self.steps += int(np.count_nonzero(~is_gap))

    def finish(self, dt: float) -> float:
        if self.size > 1:
            self._block(np.concatenate(self.buf), dt)
        self.buf, self.size = [], 0
        return self.total / self.steps if self.steps else float("nan")


class ChunkValidator:
    """:func:`~inscomp.validate.validate_record` over the chunks of an
    :class:`~inscomp.io.ImuChunks` (see the module docstring).

    Parameters
    ----------
    reader : ImuChunks
        The reader whose chunks will be pushed (its units, columns and profile).
    on_gap, max_gap_factor, jitter_rtol, max_gap_s, on_unsorted, on_duplicate, on_jitter,
    profile, accel_range, gyro_range, on_saturation, sanity, accel_unit, on_repeat
        As for :func:`~inscomp.validate.validate_record`.
    dt : float, optional
        The kernels' step from a previous pass (for ``on_jitter="nominal"``); else the
        nominal step of the record's start.
    """

    def __init__(self, reader: ImuChunks, *, on_gap: str = "error",
                 max_gap_factor: float = 1.5, jitter_rtol: float = 0.25,
                 max_gap_s: float | None = MAX_FILL_S, on_unsorted: str = "error",
                 on_duplicate: str = "error", on_jitter: str = "error", profile=None,
                 accel_range=None, gyro_range=None, on_saturation: str = "flag",
                 sanity: bool = True, accel_unit: str | None = None, on_repeat: str = "keep",
                 dt: float | None = None):
        max_gap_s = check_policies(on_gap=on_gap, on_unsorted=on_unsorted,
                                   on_duplicate=on_duplicate, on_jitter=on_jitter,
                                   on_saturation=on_saturation, on_repeat=on_repeat,
                                   max_gap_s=max_gap_s)
        self.reader = reader
        self.on_gap, self.on_unsorted, self.on_duplicate = on_gap, on_unsorted, on_duplicate
        self.on_jitter, self.on_repeat = on_jitter, on_repeat
        self.factor, self.rtol, self.max_gap_s = max_gap_factor, jitter_rtol, max_gap_s
        self.time_col = reader.time_col
        self.columns = reader.columns
        self.gyro_names = tuple(reader.gyro_columns or ("gx", "gy", "gz"))
        self.has_gyro = reader.gyro_unit is not None
        self.dt_given = dt
        self.errors: dict = {}
        self._later: dict = {}          # errors worded when the record ends (they need dt)
        # carried from chunk to chunk
        self._raw_t = None              # last time and row as read (duplicates)
        self._raw_f = None
        self._chans = None              # last sample's channels after the duplicates
        self.n_raw = 0
        self.n_dup = self.n_differ = self.n_rep = 0
        self.n_post = 0                 # samples after the drops
        self._head: list = []           # samples held until the nominal step is known
        self._head_n = 0
        self.dt_nominal = None
        self.dt = None
        self._last = None               # (time, f, omega) of the last sample after drops
        self._blocks = _Blocks(max_gap_factor, jitter_rtol)
        self.irregular = 0
        self.worst = 0.0
        self.n_gaps = 0
        self.n_filled = 0
        self.segment = 0
        self.seg_start = 0              # index (after drops) of the segment's first sample
        self.seg_n: list = [0]          # samples per segment (filled included)
        self.seg_kept: list = [0]
        self.short_segment = None
        groups = _ranges(_Like(reader), profile, accel_range, gyro_range)
        self._sat_names = [g[0] for g in groups]
        self.sat = SaturationStream(groups, on_saturation) if groups else None
        self.sanity = SanityStream(axes=reader.axes, columns=reader.columns,
                                   accel_unit=accel_unit or reader.accel_unit,
                                   gyro_unit=reader.gyro_unit, time_unit=reader.time_unit,
                                   omega=self.has_gyro) if sanity else None

    # -- bookkeeping -------------------------------------------------------------------------
    @property
    def failed(self) -> bool:
        """Whether a problem was found (the record will not validate)."""
        return bool(self.errors) or bool(self._later)

    def _keep_first(self, prio: int, exc: InputError) -> None:
        if prio not in self.errors:
            self.errors[prio] = exc

    def _check(self, prio: int, fn, *args, **kw) -> None:
        if prio in self.errors:
            return
        try:
            fn(*args, **kw)
        except InputError as exc:
            self.errors[prio] = exc

    # -- chunks in -----------------------------------------------------------------------------
    def push(self, chunk: ImuChunk) -> list[ValidChunk]:
        """Validate the next chunk read; returns the validated samples ready so far."""
        if not chunk.n:
            return []
        lines = chunk.line_numbers()
        where = dict(lines=lines, index_offset=chunk.start)
        self._check(_FINITE_F, check_finite, chunk.f_b, self.columns, chunk.time, **where)
        if chunk.omega_ib_b is not None:
            self._check(_FINITE_W, check_finite, chunk.omega_ib_b, self.gyro_names, chunk.time,
                        **where)
        if self.on_unsorted == "sort" or self.on_duplicate == "drop":
            self._check(_FINITE_T0, check_finite, chunk.time, [self.time_col], None, **where)
        t, f, w = chunk.time, chunk.f_b, chunk.omega_ib_b
        prev_t = self._raw_t
        if self.on_unsorted == "sort":
            d = np.diff(t if prev_t is None else np.concatenate(([prev_t], t)))
            if np.any(d < 0):
                raise WholeFileNeeded("time going back, to be sorted")
        sel = None
        if self.on_duplicate == "drop":
            d = np.diff(np.concatenate(([np.nan if prev_t is None else prev_t], t)))
            dup = d == 0
            if dup.any():
                before = np.concatenate(([np.full(f.shape[1], np.nan) if self._raw_f is None
                                          else self._raw_f], f[:-1]))
                self.n_differ += int(np.count_nonzero(np.any(f[dup] != before[dup], axis=1)))
                self.n_dup += int(dup.sum())
                sel = np.flatnonzero(~dup)
        self._raw_t, self._raw_f = t[-1], f[-1].copy()
        self.n_raw += chunk.n
        chans = f if w is None else np.concatenate([f, w], axis=1)
        if sel is not None:
            chans = chans[sel]
        if chans.shape[0]:
            prev = chans[:-1] if self._chans is None else \
                np.concatenate(([self._chans], chans[:-1]))
            rep = np.all(chans[1 if self._chans is None else 0:] == prev, axis=1)
            if self._chans is None:
                rep = np.concatenate(([False], rep))
            self.n_rep += int(np.count_nonzero(rep))
            self._chans = chans[-1].copy()
            if self.on_repeat == "drop" and rep.any():
                base = np.arange(chunk.n) if sel is None else sel
                sel = base[~rep]
        raw = chunk.time_raw
        if sel is not None:
            import pyarrow as pa

            t, f = t[sel], f[sel]
            w = None if w is None else w[sel]
            raw = raw.take(pa.array(sel))
            lines = None if lines is None else lines[sel]
        if not t.shape[0]:
            return []
        piece = (t, f, w, raw, lines, self.n_post, chunk.position)
        self.n_post += t.shape[0]
        if self.dt is None:
            self._head.append(piece)
            self._head_n += t.shape[0]
            if self._head_n < DT_STEPS + 1:
                return []
            return self._release()
        return self._post(*piece)

    def _release(self) -> list[ValidChunk]:
        """The nominal step from the held samples; then validate them."""
        t0 = np.concatenate([p[0] for p in self._head])
        if t0.shape[0] >= 2:
            self.dt_nominal = nominal_dt(t0)
        else:
            self.dt_nominal = float("nan")
        self.dt = self.dt_given if self.dt_given is not None else self.dt_nominal
        head, self._head = self._head, []
        out = []
        for piece in head:
            out += self._post(*piece)
        return out

    def _post(self, t, f, w, raw, lines, i0, position) -> list[ValidChunk]:
        """Time base, saturation, sanity and the gap policy of samples after the drops."""
        m = t.shape[0]
        where = dict(lines=lines, index_offset=i0)
        self._check(_FINITE_T, check_finite, t, [self.time_col], None, **where)
        dtn = self.dt_nominal
        if self._last is not None:
            tt = np.concatenate(([self._last[0]], t))
        else:
            tt = t
        d = np.diff(tt)
        off = 0 if self._last is not None else 1   # step j ends at sample j + off - 1 + 1
        col = self.time_col
        if _ORDER not in self.errors:
            bad = np.flatnonzero(d <= 0)
            if bad.size:
                g = int(bad[0])          # the step from tt[g] to tt[g + 1]
                s = g + off              # sample index (within t) after the step
                now, before = float(tt[g + 1]), float(tt[g])
                place = _place(s, 0, lines, i0)
                kw = dict(column=self.time_col, row=_row(s, 0, lines, i0), time=now)
                if now < before:
                    self.errors[_ORDER] = InputError(
                        f"column '{col}': expected strictly increasing time, got "
                        f"{shown(now)} at {place} after {shown(before)}", **kw)
                else:
                    self.errors[_ORDER] = InputError(
                        f"column '{col}': expected strictly increasing time, got a duplicate "
                        f"time stamp {shown(now)} at {place}", **kw)
        self._blocks.push(t, dtn)
        is_gap = np.zeros(d.shape[0], bool)
        # dtn <= 0: most of the first steps repeat a time stamp, an order error (raised by
        # summary) that leaves no time base to measure gaps and jitter against
        if d.size and dtn > 0:
            dev = np.abs(d - dtn)
            bad = dev > self.rtol * dtn
            is_gap = d > self.factor * dtn
            jitter = bad & ~is_gap
            if jitter.any():
                if self.on_jitter == "error":
                    if _JITTER not in self.errors:
                        g = int(np.argmax(jitter))
                        s = g + off
                        self.errors[_JITTER] = InputError(
                            f"column '{col}': expected a time step of {dtn:.6g} s (+/- "
                            f"{100 * self.rtol:.0f} %), got {d[g]:.6g} s at "
                            f"{_place(s, 0, lines, i0)}; the sampling is irregular: resample "
                            f"the data first (or on_jitter='nominal')", column=self.time_col,
                            row=_row(s, 0, lines, i0), time=float(tt[g + 1]))
                self.irregular += int(np.count_nonzero(jitter))
            ok = ~is_gap
            if ok.any():
                self.worst = max(self.worst, float(dev[ok].max()) / dtn)
        if self.sat is not None:
            vals = [f if name == "accel" else w for name in self._sat_names]
            self.sat.push(t, vals, lines=lines, index_offset=i0)
            for g in range(len(self.sat.groups)):
                prio = _SAT + 2 * g
                if self.sat.beyond[g] is not None:
                    self._keep_first(prio, self.sat.beyond[g])
        if self.sanity is not None:
            self.sanity.push(t, f, w)
        gaps = np.flatnonzero(is_gap)   # step index g: from tt[g] to tt[g + 1]
        self.n_gaps += gaps.size
        out = self._gaps(t, f, w, raw, lines, i0, tt, gaps, off, position)
        self._last = (float(t[-1]), f[-1].copy(), None if w is None else w[-1].copy(),
                      _place(m - 1, 0, lines, i0), _row(m - 1, 0, lines, i0))
        return out

    def _where(self, s, t, lines, i0) -> str:
        return f"{_place(s, 0, lines, i0)} (t = {t[s]:.6g} s)"

    def _gaps(self, t, f, w, raw, lines, i0, tt, gaps, off, position) -> list[ValidChunk]:
        m = t.shape[0]
        if self.on_gap == "split" and self._segment_start is None and m:
            # the first segment starts at the record's first sample, whichever chunk holds
            # its first gap
            self._segment_start = (self._where(0, t, lines, i0), _row(0, 0, lines, i0),
                                   float(t[0]))
        if not gaps.size or self.on_gap == "error":
            if gaps.size and _GAP not in self._later:
                g = int(gaps[0])
                s = g + off
                self._later[_GAP] = ("gap", float(tt[g]), float(tt[g + 1]),
                                     self._where(s, t, lines, i0), _row(s, 0, lines, i0))
            return [self._emit(t, f, w, None, raw, position)]
        if self.on_gap == "split":
            out, a = [], 0
            for g in gaps.tolist():
                s = g + off      # first sample of the new segment, within t
                if s > a:
                    out.append(self._emit(t[a:s], f[a:s], None if w is None else w[a:s], None,
                                          raw.slice(a, s - a), position))
                self._new_segment(s, t, lines, i0)
                a = s
            out.append(self._emit(t[a:], f[a:], None if w is None else w[a:], None,
                                  raw.slice(a), position))
            return out
        # interpolate: the missing samples between each gap's neighbours
        dt = self.dt
        spans = tt[gaps + 1] - tt[gaps]
        too_long = spans > self.max_gap_s
        if too_long.any() and _GAP not in self._later:
            k = int(np.argmax(too_long))
            s = int(gaps[k]) + off
            self._later[_GAP] = ("long", float(spans[k]), self._where(s, t, lines, i0),
                                 _row(s, 0, lines, i0), float(t[s]))
        self.n_filled += int(np.sum(np.rint(spans / dt))) - spans.size
        if self.n_filled > _MAX_FILLED:
            self._later.setdefault(_FILL, None)
        if self.failed:
            return [self._emit(t, f, w, None, raw, position)]
        pieces_t, pieces_f, pieces_w, keep = [], [], [], []
        prev = 0
        for g, span in zip(gaps.tolist(), spans.tolist(), strict=True):
            s = g + off          # sample after the gap, within t
            n_fill = int(round(span / dt)) - 1
            if s > prev:
                pieces_t.append(t[prev:s])
                pieces_f.append(f[prev:s])
                if w is not None:
                    pieces_w.append(w[prev:s])
                keep.append(np.ones(s - prev, bool))
            ta = tt[g]
            fa = f[s - 1] if s >= 1 else self._last[1]
            wa = None if w is None else (w[s - 1] if s >= 1 else self._last[2])
            tf = ta + span * np.arange(1, n_fill + 1) / (n_fill + 1)
            xp = np.array([ta, tt[g + 1]])
            pieces_t.append(tf)
            pieces_f.append(np.stack([np.interp(tf, xp, [fa[j], f[s, j]])
                                      for j in range(f.shape[1])], axis=1)
                            if n_fill else np.empty((0, f.shape[1])))
            if w is not None:
                pieces_w.append(np.stack([np.interp(tf, xp, [wa[j], w[s, j]]) for j in range(3)],
                                         axis=1) if n_fill else np.empty((0, 3)))
            keep.append(np.zeros(n_fill, bool))
            prev = s
        pieces_t.append(t[prev:])
        pieces_f.append(f[prev:])
        if w is not None:
            pieces_w.append(w[prev:])
        keep.append(np.ones(m - prev, bool))
        return [self._emit(np.concatenate(pieces_t), np.concatenate(pieces_f),
                           np.concatenate(pieces_w) if w is not None else None,
                           np.concatenate(keep), raw, position)]

    def _new_segment(self, s, t, lines, i0) -> None:
        """A gap before sample ``s`` (of this piece): the segment before it ends."""
        if self.seg_n[-1] < 2 and self.short_segment is None:
            self.short_segment = self._segment_start
        self.segment += 1
        self.seg_n.append(0)
        self.seg_kept.append(0)
        self._segment_start = (self._where(s, t, lines, i0), _row(s, 0, lines, i0),
                               float(t[s]))

    _segment_start = None

    def _emit(self, t, f, w, keep, raw, position) -> ValidChunk:
        seg = self.segment
        chunk = ValidChunk(segment=seg, start=self.seg_n[seg], time=t, f_b=f, omega_ib_b=w,
                           keep=keep, time_raw=raw, position=position)
        self.seg_n[seg] += t.shape[0]
        self.seg_kept[seg] += t.shape[0] if keep is None else int(np.count_nonzero(keep))
        return chunk

    # -- the end -------------------------------------------------------------------------------
    def finish(self) -> list[ValidChunk]:
        """The samples still held (a record shorter than the nominal step's samples)."""
        if self.dt is None:
            if self.n_post < 2:
                self.errors.setdefault(_FEW, InputError(
                    f"column '{self.time_col}': expected at least 2 samples, got "
                    f"{self.n_post}", column=self.time_col))
                self._head = []
                self.dt = self.dt_nominal = float("nan")
                return []
            return self._release()
        return []

    def summary(self) -> StreamSummary:
        """After :meth:`finish`: what the pass found; raises the error ``validate_record``
        would raise."""
        mean_dt = self._blocks.finish(self.dt_nominal)
        dt = self.dt_given if self.dt_given is not None else (
            mean_dt if self.irregular else self.dt_nominal)
        if self.seg_n[-1] < 2 and self.on_gap == "split" and self.segment and \
                self.short_segment is None:
            self.short_segment = self._segment_start
        col = self.time_col
        errors = dict(self.errors)
        if self.sat is not None:
            for g in range(len(self.sat.groups)):
                if self.sat.beyond[g] is None and self.sat.on_saturation == "error":
                    err = self.sat.error()
                    if err is not None:
                        errors.setdefault(_SAT + 2 * g + 1, err)
                        break
        if errors:          # every one of them comes before the gaps' errors
            raise errors[min(errors)]
        later = self._later.get(_GAP)
        if later is not None and later[0] == "gap":
            _, ta, tb, where, row = later
            errors[_GAP] = InputError(
                f"column '{col}': expected a time step of {dt:.6g} s, got a gap of "
                f"{tb - ta:.6g} s ({round((tb - ta) / dt) - 1} missing samples) at {where}; use "
                f"on_gap='interpolate' or 'split' (CLI: --on-gap)", column=self.time_col,
                row=row, time=tb)
        elif later is not None:
            _, span, where, row, t_after = later
            errors[_GAP] = InputError(
                f"column '{col}': expected gaps of at most {self.max_gap_s:g} s to fill "
                f"(max_gap_s, CLI --max-fill-s), got a gap of {span:.6g} s ({span / dt:.4g} "
                f"samples at {dt:.6g} s) at {where}: filling it would make up the motion; give "
                f"a larger max_gap_s (--max-fill-s SECONDS) to fill it anyway, or "
                f"on_gap='split' to process the parts apart", column=self.time_col, row=row,
                time=t_after)
        if self.on_gap == "split" and self.short_segment is not None:
            where, row, t0 = self.short_segment
            errors.setdefault(_GAP, InputError(
                f"column '{col}': a segment between gaps holds 1 sample at {where}; expected "
                f"at least 2", column=self.time_col, row=row, time=t0))
        if self.on_gap == "interpolate" and self.n_filled > _MAX_FILLED:
            errors.setdefault(_FILL, InputError(
                f"column '{col}': filling the {self.n_gaps} gap(s) would make up "
                f"{self.n_filled} samples, more than the {_MAX_FILLED} inscomp fills in one "
                f"record; use on_gap='split' (CLI --on-gap split)", column=self.time_col))
        if errors:
            raise errors[min(errors)]
        notes = list(self.reader.read_notes)
        if self.n_dup:
            extra = f" ({self.n_differ} with other values than the kept one)" if \
                self.n_differ else ""
            notes.append(f"dropped {self.n_dup} sample(s) repeating a time stamp{extra}")
        n_chans = len(self.columns) + (3 if self.has_gyro else 0)
        repeat_warning = None
        if self.n_rep and self.on_repeat == "drop":
            notes.append(f"dropped {self.n_rep} sample(s) repeating the previous sample in every "
                         f"channel")
        elif self.n_rep > 0.01 * (self.n_raw - self.n_dup) and n_chans >= 4:
            n = self.n_raw - self.n_dup
            repeat_warning = (f"{self.n_rep} sample(s) ({100 * self.n_rep / n:.3g} %) repeat the "
                              f"previous sample exactly in all {n_chans} channels: a logger "
                              f"polling faster than the sensor updates? (on_repeat='drop' keeps "
                              f"the first of each run)")
        if self.irregular:
            notes.append(f"treated {self.irregular} irregular time step(s) (up to "
                         f"{100 * self.worst:.3g} % off the median step "
                         f"{self.dt_nominal:.6g} s) as uniform at the mean step dt = {dt:.6g} s "
                         f"(on_jitter='nominal')")
        warnings = list(self.reader.read_warnings)
        if repeat_warning:
            warnings.append(repeat_warning)
        saturation = {}
        if self.sat is not None:
            saturation = self.sat.counts()
            warnings.extend(self.sat.warnings())
        if self.sanity is not None:
            warnings.extend(self.sanity.warnings())
        if self.n_gaps and self.on_gap == "split":
            notes.append(f"split at {self.n_gaps} gap(s) into {self.segment + 1} segments")
        elif self.n_gaps and self.on_gap == "interpolate":
            notes.append(f"interpolated {self.n_filled} missing sample(s) in {self.n_gaps} "
                         f"gap(s)")
        return StreamSummary(dt=dt, notes=notes, warnings=warnings, saturation=saturation,
                             segments=list(self.seg_n), kept=list(self.seg_kept))


class _Like:
    """The attributes of a record that :func:`~inscomp.validate.saturation._ranges` reads,
    from a reader (its values are not used)."""

    def __init__(self, reader: ImuChunks):
        k = len(reader.axes)
        self.axes = reader.axes
        self.columns = reader.columns
        self.f_b = np.zeros((0, k))
        self.omega_ib_b = np.zeros((0, 3)) if reader.gyro_unit is not None else None
        self.gyro_columns = reader.gyro_columns
        self.profile = reader.profile


class ValidatedChunks:
    """An IMU file read and validated chunk by chunk: :func:`~inscomp.validate.load_imu`
    in memory bounded by the chunk.

    Iterating reads the file (again, each time) and yields :class:`ValidChunk` objects; at
    the end of a pass the error of ``load_imu`` is raised, if any, else :attr:`summary`
    holds what the pass found. The notes, warnings and the kernels' step are those of
    ``load_imu`` (``Validated.notes``...).

    Parameters
    ----------
    path
        The file.
    read : dict
        Arguments of :class:`~inscomp.io.ImuChunks` (those of :func:`~inscomp.io.read_imu`,
        and the chunk sizes).
    **policies
        Arguments of :func:`~inscomp.validate.validate_record` (``on_gap``, ...).

    Raises
    ------
    WholeFileNeeded
        For a file or a policy the chunks cannot serve (opening or iterating).
    InputError
        What ``load_imu`` raises, naming the file.
    """

    def __init__(self, path, *, read: dict | None = None, **policies):
        self.path = path
        self.reader = ImuChunks(path, **(read or {}))
        self.policies = policies
        ChunkValidator(self.reader, **policies)   # the policies are checked now
        self.summary: StreamSummary | None = None
        self.validator: ChunkValidator | None = None
        self._spill: _Spill | None = None
        self._spilling = False
        self._prefetched: ReadAhead | None = None

    def keep_next_pass(self) -> None:
        """Keep the validated chunks of the next pass in a temporary file
        (:class:`_Spill`), so that the passes after it read them back instead of reading
        and validating the file again: the same chunks, bit for bit, at the cost of a
        copy. Where the temporary folder lacks the room (or a write fails), nothing is
        kept and the passes read the file as before."""
        if self._spill is None:
            self._spilling = True

    def prefetch(self, depth: int = 2) -> None:
        """Start the next pass now: its reading and validation in their thread, at most
        ``depth`` chunks ahead, for the next :meth:`ahead` to yield. For a caller with its
        own slow start (imports, the kernels' first load): pyarrow parses meanwhile. Call
        :meth:`keep_next_pass` first where the pass is to be kept; :meth:`close` stops a
        pass started and never iterated."""
        if self._prefetched is None:
            self._prefetched = ReadAhead(self, depth)

    @property
    def prefetching(self) -> bool:
        """Whether :meth:`prefetch` started the next pass (its keeping decided)."""
        return self._prefetched is not None

    def ahead(self, depth: int = 2):
        """Iterate (a pass, as ``iter(self)``) with the reading and validation in a thread
        of their own, at most ``depth`` chunks ahead of the caller: pyarrow parses and
        numpy validates while the caller computes (the kernels, the first kernel's loading).
        The chunks, their order and the errors (raised where the pass raises them) are
        those of ``iter(self)``; :attr:`failed` may turn true a few chunks early, as the
        pass will end in an error anyway. A pass started by :meth:`prefetch` is that pass
        (with its depth)."""
        reader, self._prefetched = self._prefetched, None
        if reader is None:
            reader = ReadAhead(self, depth)
        with reader:
            yield from reader

    def close(self) -> None:
        """Stop a pass started by :meth:`prefetch` and not iterated; remove the kept pass,
        if any."""
        reader, self._prefetched = self._prefetched, None
        if reader is not None:
            reader.stop()
        self._spilling = False
        if self._spill is not None:
            self._spill.discard()
            self._spill = None

    @property
    def dt(self) -> float | None:
        """The kernels' step [s]: known after a pass, or after the first samples of one."""
        if self.summary is not None:
            return self.summary.dt
        return None if self.validator is None else self.validator.dt

    @property
    def failed(self) -> bool:
        """Whether the pass under way has found a problem."""
        return self.validator is not None and self.validator.failed

    def __iter__(self):
        if self._spill is not None and self._spill.complete:
            yield from self._spill
            return
        dt = self.summary.dt if self.summary is not None else None
        v = ChunkValidator(self.reader, dt=dt, **self.policies)
        self.validator = v
        spill = None
        if self._spilling:
            self._spilling = False
            spill = self._spill = _Spill.open(self.reader)
        try:
            with about_file(self.path, "a CSV or Parquet table"):
                for chunk in self.reader:
                    for c in v.push(chunk):
                        if spill is not None and not v.failed:
                            spill = spill.add(c)
                        yield c
                for c in v.finish():
                    if spill is not None and not v.failed:
                        spill = spill.add(c)
                    yield c
                self.summary = v.summary()
            # the later passes validate at the summary's step: the kept chunks are theirs
            # only where this pass filled its gaps at the same step (on_jitter="nominal")
            if spill is not None and self.summary.dt == v.dt:
                spill.finish()
            elif spill is not None:
                self.close()
                self._spilling = True       # the next pass, at the summary's step
        finally:
            if self._spill is not None and not self._spill.complete:
                self.close()



class _Spill:
    """Validated chunks in a temporary file, read back in order (see
    :meth:`ValidatedChunks.keep_next_pass`).

    The samples go as raw bytes (``time``, ``f_b``, ``omega_ib_b``, ``keep``) to one file,
    the raw time column as an Arrow IPC stream to another (its type as the reader gave it:
    text, numbers or timestamps, unchanged); the other fields of each chunk stay in memory
    (a few numbers per chunk). Both files are removed by :meth:`discard` or when the process
    ends (the folder is a :class:`tempfile.TemporaryDirectory`). Nothing is kept where the
    file would take more than half the free room of the temporary folder.
    """

    #: Bytes per row of a Parquet table assumed for the room check (time, three axes, keep
    #: mask, time as read; the gyro's three more).
    ROW_BYTES = 80

    def __init__(self, folder):
        self.folder = folder
        base = Path(folder.name)
        self.data = open(base / "samples.bin", "wb")  # noqa: SIM115 -- closed by finish
        self.raw_path = base / "time.arrows"
        self.raw_sink = None
        self.raw_writer = None
        self.index: list = []
        self.complete = False

    @classmethod
    def open(cls, reader) -> _Spill | None:
        """A new spill, or None where the temporary folder has not the room for the record
        (rows known for Parquet; else estimated from the file's size)."""
        import shutil
        import tempfile

        try:
            folder = tempfile.TemporaryDirectory(prefix="inscomp-pass-")
            # Parquet: its rows; text: twice its size (a line of numbers holds at least half
            # as many bytes as its samples and time text take here)
            need = reader.n_rows * cls.ROW_BYTES if reader.n_rows else 2 * reader.size
            free = shutil.disk_usage(folder.name).free
        except OSError:
            return None
        if need > free // 2:
            folder.cleanup()
            return None
        return cls(folder)

    def add(self, c: ValidChunk) -> _Spill | None:
        """Write one chunk; None (and nothing kept) where a write fails."""
        import pyarrow as pa

        try:
            if self.raw_writer is None:
                self.raw_sink = pa.OSFile(str(self.raw_path), "wb")
                self.raw_writer = pa.ipc.new_stream(
                    self.raw_sink, pa.schema([("time", c.time_raw.type)]))
            self.data.write(np.ascontiguousarray(c.time, np.float64).data)
            self.data.write(np.ascontiguousarray(c.f_b, np.float64).data)
            if c.omega_ib_b is not None:
                self.data.write(np.ascontiguousarray(c.omega_ib_b, np.float64).data)
            if c.keep is not None:
                self.data.write(np.ascontiguousarray(c.keep, np.bool_).data)
            raw = c.time_raw
            if isinstance(raw, pa.ChunkedArray):
                raw = raw.combine_chunks()
            self.raw_writer.write_batch(pa.record_batch([raw], names=["time"]))
        except (OSError, pa.ArrowException):
            self.discard()
            return None
        self.index.append((c.segment, c.start, c.n, c.f_b.shape[1], c.omega_ib_b is not None,
                           c.keep is not None, c.position))
        return self

    def finish(self) -> None:
        try:
            self.data.close()
            if self.raw_writer is not None:
                self.raw_writer.close()
                self.raw_sink.close()
        except OSError:
            self.discard()
            return
        self.complete = True

    def discard(self) -> None:
        self.complete = False
        for fh in (self.data, self.raw_writer, self.raw_sink):
            try:
                if fh is not None:
                    fh.close()
            except Exception:  # noqa: BLE001, S110 -- removing a temporary file
                pass
        self.folder.cleanup()

    def __iter__(self):
        import pyarrow as pa

        if not self.index:
            return
        with open(Path(self.folder.name) / "samples.bin", "rb") as data, \
                pa.OSFile(str(self.raw_path), "rb") as raw_src:
            raws = pa.ipc.open_stream(raw_src)
            for seg, start, n, k, has_w, has_keep, position in self.index:
                t = np.fromfile(data, np.float64, n)
                f = np.fromfile(data, np.float64, n * k).reshape(n, k)
                w = np.fromfile(data, np.float64, n * 3).reshape(n, 3) if has_w else None
                keep = np.fromfile(data, np.bool_, n) if has_keep else None
                raw = raws.read_next_batch().column(0)
                yield ValidChunk(segment=seg, start=start, time=t, f_b=f, omega_ib_b=w,
                                 keep=keep, time_raw=raw, position=position)


class RecordChunks:
    """An in-memory record given out in chunks, as :class:`~inscomp.io.ImuChunks` gives a
    file's: the same attributes, so that :class:`ChunkValidator` takes either.

    Parameters
    ----------
    record : ImuRecord
        The samples as read (an :class:`~inscomp.records.ImuFileRecord` brings its units,
        notes and file lines).
    sizes : sequence of int, optional
        Samples per chunk, in turn (repeated); default all at once.
    """

    def __init__(self, record, sizes=None):
        import pyarrow as pa

        self.record = record
        self.sizes = list(sizes) if sizes else [record.n]
        self.axes = record.axes
        self.columns = record.columns
        self.time_col = getattr(record, "time_col", "time")
        self.time_unit = getattr(record, "time_unit", "s")
        self.accel_unit = getattr(record, "accel_unit", "m/s2")
        self.gyro_unit = getattr(record, "gyro_unit", None) if record.omega_ib_b is not None \
            else None
        if record.omega_ib_b is not None and self.gyro_unit is None:
            self.gyro_unit = "rad/s"
        self.gyro_columns = tuple(getattr(record, "gyro_columns", ()) or ())
        self.profile = getattr(record, "profile", None)
        self.read_notes = tuple(getattr(record, "read_notes", ()))
        self.read_warnings = tuple(getattr(record, "read_warnings", ()))
        raw = record.time_raw if record.time_raw is not None else record.time
        self._raw = pa.array(raw if not isinstance(raw, np.ndarray) or raw.dtype != object
                             else raw.tolist())

    def __iter__(self):
        rec = self.record
        lines = getattr(rec, "lines", None)
        i, k = 0, 0
        while i < rec.n:
            m = max(1, int(self.sizes[k % len(self.sizes)]))
            k += 1
            j = min(rec.n, i + m)
            if lines is not None:
                line0, ln = int(lines[i]), lines[i:j]
            else:
                line0, ln = (rec.row_offset + i if rec.row_offset else 0), None
            yield ImuChunk(start=i, time=rec.time[i:j], f_b=rec.f_b[i:j],
                           omega_ib_b=None if rec.omega_ib_b is None else rec.omega_ib_b[i:j],
                           time_raw=self._raw.slice(i, j - i), line0=line0, lines=ln)
            i = j


def validate_chunks(chunks, **policies):
    """:func:`~inscomp.validate.validate_record` through :class:`ChunkValidator`: the
    validated chunks (a list) and the :class:`StreamSummary`; raises its error.

    Parameters
    ----------
    chunks : ImuChunks or RecordChunks
        Read once, or twice where ``on_jitter="nominal"`` moves the step.
    **policies
        As for :class:`ChunkValidator`.
    """
    def one_pass(**kw):
        v = ChunkValidator(chunks, **policies, **kw)
        out = []
        for c in chunks:
            out += v.push(c)
        out += v.finish()
        return v, out, v.summary()

    v, out, summary = one_pass()
    # as ValidatedChunks does: where on_jitter="nominal" puts the kernels' step elsewhere
    # than the record's start (the mean step), the gaps are filled again at that step
    if "dt" not in policies and math.isfinite(summary.dt) and math.isfinite(v.dt) and \
            summary.dt != v.dt:
        v, out, summary = one_pass(dt=summary.dt)
    return out, summary
