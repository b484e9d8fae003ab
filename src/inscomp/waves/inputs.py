"""What ``inscomp waves`` reads besides an accelerometer log: a ``MOTION.csv``.

``MOTION.csv`` is the output of ``inscomp motion`` (the vessel-and-buoy-motion stage):
``time, roll_deg, pitch_deg, yaw_deg, surge_m, sway_m, heave_m, v_surge, v_sway, v_heave``,
heave positive up, surge forward along the heading, sway to starboard, each relative to the
mean position. :func:`read_motion` needs ``time`` and ``heave_m``; with ``surge_m`` and
``sway_m`` it also gives the horizontals for the directions, turned to north/east with
``yaw_deg`` (degrees true) or left as they are (relative to the vessel).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from inscomp.errors import InputError

__all__ = ["MOTION_COLUMNS", "MotionSeries", "MotionChunks", "Resample", "is_motion_table",
           "read_motion", "GAP_POLICIES"]

#: The columns of ``inscomp motion``'s output, in order.
MOTION_COLUMNS = ("time", "roll_deg", "pitch_deg", "yaw_deg", "surge_m", "sway_m", "heave_m",
                  "v_surge", "v_sway", "v_heave")
#: What :func:`read_motion` does at a gap.
GAP_POLICIES = ("error", "interpolate", "split")


@dataclass(frozen=True)
class MotionSeries:
    """Uniform parts of a motion table.

    Attributes
    ----------
    parts : list of (time, heave, horizontal) tuples
        ``(n,)`` [s], ``(n,)`` [m], ``(n, 2)`` [m] or None.
    direction_reference : str or None
        ``"true"`` (north/east), ``"vessel"`` (surge/sway) or None (no horizontals).
    notes : list of str
        Repairs made (filled gaps), in words.
    start_s : float or None
        Time of the record's first sample [s] (that of the first part, unless a gap left
        the first sample alone: ``split`` drops a part of one sample).
    """

    parts: list
    direction_reference: str | None
    notes: list = field(default_factory=list)
    start_s: float | None = None


def is_motion_table(columns) -> bool:
    """Whether a table's columns are a motion table's (it has ``heave_m``)."""
    return "heave_m" in list(columns)


def _columnar(path, want, on_bad_line):
    """The number columns ``want`` through :class:`~inscomp.io.ChunkedTable` (pyarrow, every
    core), with the first data line and the line of each row where dropped lines interrupt
    them; None where only the whole-file reader reads the file (which then words any error
    as before)."""
    from inscomp.io import ChunkedTable, WholeFileNeeded

    try:
        tab = ChunkedTable(path, columns=want, on_bad_line=on_bad_line)
        parts = {c: [] for c in want}
        lines = []
        for chunk in tab:
            for c in want:
                parts[c].append(chunk.numbers[c])
            lines.append(chunk.line_numbers())
    except WholeFileNeeded:
        return None
    cols = {c: np.concatenate(v) if v else np.zeros(0) for c, v in parts.items()}
    rows = None
    if tab.skipped.size and lines and all(x is not None for x in lines):
        rows = np.concatenate(lines)
    return cols, int(tab.first_line or 0), rows


def read_motion(path, *, time_col: str = "time", time_unit: str = "s",
                direction: str = "auto", on_gap: str = "error", max_fill_s: float = 10.0,
                on_bad_line: str = "error") -> MotionSeries:
    """Read a ``MOTION.csv`` (CSV or Parquet) into uniform parts.

    Parameters
    ----------
    path : str or Path
    time_col : str
        Name of the time column.
    time_unit : str
        Unit of the time column (as :func:`inscomp.io.parse_time`).
    direction : {"auto", "true", "vessel", "none"}
        Horizontals turned to north/east with ``yaw_deg`` (``"true"``), left as surge/sway
        (``"vessel"``), or not used (``"none"``); ``"auto"``: true where ``yaw_deg`` exists.
    on_gap : {"error", "interpolate", "split"}
        A gap (a step over 1.5 nominal steps) raises, is filled linearly (at most
        ``max_fill_s`` [s]) or splits the record.
    max_fill_s : float
        Longest gap filled [s].
    on_bad_line : {"error", "skip"}

    Returns
    -------
    MotionSeries

    Raises
    ------
    InputError
        Missing columns, bad time, non-finite values, a gap (with ``on_gap="error"``), or
        ``direction="true"`` without ``yaw_deg``.
    """
    from inscomp.io import column_kinds, parse_time, read_table
    from inscomp.validate.timebase import check_finite, check_time

    want, ref = _motion_columns(path, time_col, direction, on_gap)
    horizontal = ref is not None
    # numbers are read as numbers, by pyarrow where it can; a time column of text (ISO
    # date-times) as text by the whole-file reader
    numeric = column_kinds(path).get(time_col) == "number"
    cols = _columnar(path, want, on_bad_line) if numeric else None
    if cols is None:
        df = read_table(path, columns=want, text_columns=[] if numeric else [time_col],
                        on_bad_line=on_bad_line)
        first = int(df.attrs.get("first_line", 0) or 0)
        lines = df.attrs.get("lines")
        cols = {c: df[c].to_numpy() for c in want}
    else:
        cols, first, lines = cols
    time = parse_time(cols[time_col], time_unit, column=time_col, first_line=first,
                      lines=lines)
    vals = np.column_stack([np.asarray(cols[c], np.float64) for c in want[1:]])
    check_finite(vals, want[1:], time, row_offset=first, lines=lines)
    tb = check_time(time, column=time_col, row_offset=first, lines=lines)
    heave = vals[:, 0]
    hz = None
    if horizontal:
        surge, sway = vals[:, 1], vals[:, 2]
        if ref == "true":
            yaw = np.deg2rad(vals[:, 3])
            cy, sy = np.cos(yaw), np.sin(yaw)
            hz = np.column_stack([surge * cy - sway * sy, surge * sy + sway * cy])
        else:
            hz = np.column_stack([surge, sway])
    notes = []
    if tb.gaps.size == 0:
        return MotionSeries(parts=[(time, heave, hz)], direction_reference=ref, notes=notes)
    dt = tb.dt
    g = int(tb.gaps[0])
    where = f"line {int(lines[g + 1])}" if lines is not None else f"line {first + g + 1}"
    if on_gap == "error":
        raise InputError(f"column {time_col!r}: expected a time step of {dt:.6g} s, got a gap of "
                         f"{time[g + 1] - time[g]:.6g} s at {where} (t = {time[g + 1]:.6g} s); "
                         f"--on-gap split analyses the parts, --on-gap interpolate fills gaps "
                         f"up to --max-fill-s", column=time_col, row=first + g + 1,
                         time=float(time[g + 1]))
    if on_gap == "split":
        cuts = np.r_[0, tb.gaps + 1, time.size]
        parts = [(time[a:b], heave[a:b], None if hz is None else hz[a:b])
                 for a, b in zip(cuts[:-1], cuts[1:], strict=True) if b - a >= 2]
        notes.append(f"split at {tb.gaps.size} gap(s) into {len(parts)} parts")
        return MotionSeries(parts=parts, direction_reference=ref, notes=notes,
                            start_s=float(time[0]))
    steps = np.diff(time)[tb.gaps]
    if np.any(steps > max_fill_s):
        k = int(np.argmax(steps > max_fill_s))
        gi = int(tb.gaps[k])
        raise InputError(f"column {time_col!r}: a gap of {steps[k]:.6g} s after t = "
                         f"{time[gi]:.6g} s is longer than --max-fill-s {max_fill_s:g} s",
                         column=time_col, time=float(time[gi]))
    n_new = int(round((time[-1] - time[0]) / dt)) + 1
    t_new = time[0] + np.arange(n_new) * dt
    heave_new = np.interp(t_new, time, heave)
    hz_new = None if hz is None else np.column_stack([np.interp(t_new, time, hz[:, j])
                                                      for j in range(2)])
    notes.append(f"filled {tb.gaps.size} gap(s) ({n_new - time.size} samples) by linear "
                 f"interpolation")
    return MotionSeries(parts=[(t_new, heave_new, hz_new)], direction_reference=ref, notes=notes)


class Resample(Exception):  # noqa: N818 -- a signal: read the pieces again, resampled
    """A pass of :class:`MotionChunks` found gaps to fill: its pieces were the user's
    samples, and the record is to be read again onto the nominal grid."""


class MotionChunks:
    """:func:`read_motion` through the file in chunks, in memory bounded by the chunk: the
    same parts (bit for bit), notes and errors.

    Iterate :meth:`pieces` for ``(part, time, heave, horizontal)``. The checks of
    :func:`read_motion` run on each chunk as it comes (the nominal step from the first
    samples); its error is the one ``read_motion`` raises first, in the order of its
    checks (the time column read, the values finite, the time finite, increasing, at the
    nominal step, the gaps), found in the rest of the file after a first one. Pieces are
    given while no problem has been found; the caller drops them when the pass raises.

    With ``on_gap="interpolate"`` and a gap, :func:`read_motion` puts the whole record on
    the nominal grid: the pass that finds a gap raises :class:`Resample` at its end (no
    error found), and the next :meth:`pieces` gives the record read again, interpolated as
    ``np.interp`` interpolates it whole. ``"split"`` gives a part per stretch between gaps
    (those of fewer than two samples dropped).

    Parameters
    ----------
    As :func:`read_motion`.

    A time column of ISO 8601 date-times (text, or a Parquet timestamp) is converted chunk by
    chunk as :func:`inscomp.io.parse_time` converts the whole column
    (:func:`inscomp.io.chunked.chunk_seconds`).

    Raises
    ------
    WholeFileNeeded
        A file the chunks cannot read (:class:`~inscomp.io.ChunkedTable`), or a time that
        does not convert: :func:`read_motion` reads it, and words its error.
    InputError
        As :func:`read_motion`.
    """

    def __init__(self, path, *, time_col: str = "time", time_unit: str = "s",
                 direction: str = "auto", on_gap: str = "error", max_fill_s: float = 10.0,
                 on_bad_line: str = "error"):
        from inscomp.io import ChunkedTable, WholeFileNeeded, column_kinds

        self.want, self.ref = _motion_columns(path, time_col, direction, on_gap)
        kind = column_kinds(path).get(time_col)
        if kind is None:
            raise WholeFileNeeded("a time column of another type")
        self.text_time = kind != "number"     # date-times (or text) kept as the file has them
        self._iso = None                      # whether they are ISO (from the first value)
        self.path, self.time_col, self.time_unit = path, time_col, time_unit
        self.on_gap, self.max_fill_s = on_gap, float(max_fill_s)
        self.table = ChunkedTable(path, columns=self.want, on_bad_line=on_bad_line,
                                  text_columns=[time_col] if self.text_time else [])
        self.notes: list = []
        self._grid = None           # (t0, dt, n_new) once a pass found gaps to fill

    @property
    def direction_reference(self) -> str | None:
        return self.ref

    def _values(self, chunk):
        """Time [s], the value columns, the lines of a chunk (None for Parquet); a parse
        error of the time column, or None."""
        from inscomp.io import parse_time

        lines = chunk.line_numbers()
        vals = np.column_stack([np.asarray(chunk.numbers[c], np.float64)
                                for c in self.want[1:]])
        if self.text_time:
            from inscomp.io.chunked import chunk_seconds, iso_first

            if self.time_col in chunk.seconds:          # a Parquet timestamp
                return chunk.seconds[self.time_col], vals, lines, None
            raw = chunk.raw[self.time_col]
            if self._iso is None and len(raw):
                self._iso = iso_first(raw, self.time_unit)
            return chunk_seconds(raw, self.time_unit, iso=bool(self._iso)), vals, lines, None
        try:
            t = parse_time(chunk.numbers[self.time_col], self.time_unit, column=self.time_col,
                           lines=lines)
            return t, vals, lines, None
        except InputError as exc:
            return None, vals, lines, exc

    def _horizontal(self, vals):
        if self.ref is None:
            return None
        surge, sway = vals[:, 1], vals[:, 2]
        if self.ref == "true":
            yaw = np.deg2rad(vals[:, 3])
            cy, sy = np.cos(yaw), np.sin(yaw)
            return np.column_stack([surge * cy - sway * sy, surge * sy + sway * cy])
        return np.column_stack([surge, sway])

    def pieces(self):
        """``(part, time, heave, horizontal)`` per piece (see the class)."""
        if self._grid is not None:
            yield from self._resampled()
            return
        from inscomp.records import DT_STEPS, nominal_dt
        from inscomp.validate.timebase import check_finite, check_time

        errors: dict = {}           # the first error of each check, by its order
        first = int(self.table.first_line or 0)
        dt = None
        held: list = []             # chunks before the step is known
        prev = None                 # (time, line) of the last sample checked
        part, sizes, n, gaps, fill = 0, [0], 0, 0, False
        t_first = None

        def keep(prio, exc):
            if prio not in errors:
                errors[prio] = exc

        def where(g_line, g):
            return f"line {int(g_line)}" if g_line is not None else f"line {first + g}"

        def checked(t, vals, lines, start):
            """Time checks of one chunk (the step known); the pieces it gives."""
            nonlocal prev, part, gaps, fill
            kw = dict(lines=lines) if lines is not None else dict(index_offset=start)
            try:
                check_finite(t, [self.time_col], None, **kw)
            except InputError as exc:
                keep(2, exc)
                return []
            prepended = prev is not None
            te = t if prev is None else np.r_[prev[0], t]
            le = lines if prev is None or lines is None else np.r_[prev[1], lines]
            off = start if prev is None else start - 1
            kwe = dict(lines=le) if le is not None else dict(index_offset=off)
            prev = (float(t[-1]), None if lines is None else int(lines[-1]))
            if te.size < 2:
                return [(t, vals)]
            back = bool(np.any(np.diff(te) <= 0))
            try:
                tb = check_time(te, column=self.time_col, dt=dt, **kwe)
            except InputError as exc:
                keep(3 if back else 4, exc)
                return []
            if tb.gaps.size == 0:
                return [(t, vals)]
            gaps += tb.gaps.size
            g0 = int(tb.gaps[0])
            if self.on_gap == "error":
                gi = g0 + off + 1                     # the sample after the gap, in the record
                keep(5, InputError(
                    f"column {self.time_col!r}: expected a time step of {dt:.6g} s, got a gap "
                    f"of {te[g0 + 1] - te[g0]:.6g} s at "
                    f"{where(None if le is None else le[g0 + 1], gi)} (t = {te[g0 + 1]:.6g} s); "
                    f"--on-gap split analyses the parts, --on-gap interpolate fills gaps up "
                    f"to --max-fill-s", column=self.time_col, row=first + gi,
                    time=float(te[g0 + 1])))
                return []
            if self.on_gap == "interpolate":
                fill = True
                steps = np.diff(te)[tb.gaps]
                if np.any(steps > self.max_fill_s):
                    k = int(np.argmax(steps > self.max_fill_s))
                    gi = int(tb.gaps[k])
                    keep(5, InputError(
                        f"column {self.time_col!r}: a gap of {steps[k]:.6g} s after t = "
                        f"{te[gi]:.6g} s is longer than --max-fill-s {self.max_fill_s:g} s",
                        column=self.time_col, time=float(te[gi])))
                return [(t, vals)]          # counted, not given: the grid comes next pass
            # split: a new part after each gap (in the chunk's own indices)
            cuts = tb.gaps + (0 if prepended else 1)
            out, a = [], 0
            for c in np.r_[cuts, t.size]:
                c = int(c)
                if c > a:
                    out.append((t[a:c], vals[a:c]))
                if c < t.size:
                    out.append(None)          # a gap: the next part starts
                a = c
            return out

        def emit(items):
            nonlocal part, n
            for item in items:
                if item is None:
                    part += 1
                    sizes.append(0)
                    continue
                t, vals = item
                sizes[-1] += t.size
                n += t.size
                if not errors and not fill:
                    yield part, t, vals[:, 0], self._horizontal(vals)

        for chunk in self.table:
            if chunk.n == 0:
                continue
            t, vals, lines, exc = self._values(chunk)
            if exc is not None:
                keep(0, exc)
                continue
            kw = dict(lines=lines) if lines is not None else dict(index_offset=chunk.start)
            try:
                check_finite(vals, self.want[1:], t, **kw)
            except InputError as e:
                keep(1, e)
            if t_first is None:
                t_first = float(t[0])
            if dt is None:
                held.append((t, vals, lines, chunk.start))
                if sum(h[0].size for h in held) <= DT_STEPS:
                    continue
                dt = nominal_dt(np.concatenate([h[0] for h in held])[:DT_STEPS + 1])
                for h in held:
                    yield from emit(checked(*h))
                held = []
                continue
            yield from emit(checked(t, vals, lines, chunk.start))
        if dt is None and sum(h[0].size for h in held) >= 2:
            dt = nominal_dt(np.concatenate([h[0] for h in held])[:DT_STEPS + 1])
            for h in held:
                yield from emit(checked(*h))
        if errors:
            raise errors[min(errors)]
        rows = n + sum(h[0].size for h in held)     # held: fewer than 2, never checked
        if rows < 2:
            raise InputError(f"column '{self.time_col}': expected at least 2 samples, got "
                             f"{rows}", column=self.time_col)
        if gaps and self.on_gap == "split":
            self.notes.append(f"split at {gaps} gap(s) into "
                              f"{sum(1 for s in sizes if s >= 2)} parts")
        if fill:
            n_new = int(round((prev[0] - t_first) / dt)) + 1
            self.notes.append(f"filled {gaps} gap(s) ({n_new - n} samples) by linear "
                              f"interpolation")
            self._grid = (t_first, dt, n_new)
            raise Resample()

    def _resampled(self):
        """The record on the nominal grid ``t0 + k dt`` (``np.interp`` between the samples
        around each point, the last sample's values beyond it)."""
        t0, dt, n_new = self._grid
        k = 0
        prev = None
        for chunk in self.table:
            if chunk.n == 0:
                continue
            t, vals, _, _ = self._values(chunk)
            v = np.column_stack([vals[:, :1], self._horizontal(vals)]) if self.ref else \
                vals[:, :1]
            if prev is not None:
                t, v = np.r_[prev[0], t], np.vstack([prev[1], v])
            prev = (t[-1:], v[-1:])
            hi = min(n_new, int(np.floor((t[-1] - t0) / dt)) + 2)
            grid = t0 + np.arange(k, hi) * dt
            grid = grid[grid <= t[-1]]
            if grid.size:
                yield from self._interp(grid, t, v)
                k += grid.size
        if k < n_new and prev is not None:
            yield from self._interp(t0 + np.arange(k, n_new) * dt, prev[0], prev[1])

    def _interp(self, grid, t, v):
        cols = [np.interp(grid, t, v[:, j]) for j in range(v.shape[1])]
        yield 0, grid, cols[0], np.column_stack(cols[1:]) if len(cols) > 1 else None


def _motion_columns(path, time_col: str, direction: str, on_gap: str):
    """The checks of a motion table's columns before it is read: the columns to read and
    the horizontals' reference (None without)."""
    from inscomp.io import table_columns

    if on_gap not in GAP_POLICIES:
        raise InputError(f"Expected on_gap in {GAP_POLICIES}, got {on_gap!r}")
    if direction not in ("auto", "true", "vessel", "none"):
        raise InputError(f"Expected --direction auto, true, vessel or none, got {direction!r}")
    names = table_columns(path)
    if time_col not in names:
        raise InputError(f"expected a time column {time_col!r} (--time-col), got columns "
                         f"{names}", column=time_col)
    horizontal = "surge_m" in names and "sway_m" in names and direction != "none"
    if direction in ("true", "vessel") and not ("surge_m" in names and "sway_m" in names):
        raise InputError(f"--direction {direction}: expected columns 'surge_m' and 'sway_m', "
                         f"got {names}")
    if direction == "true" and "yaw_deg" not in names:
        raise InputError("--direction true: expected a 'yaw_deg' column (a true heading) to turn "
                         "surge and sway to north and east, got none; use --direction vessel")
    ref = None
    if horizontal:
        ref = "vessel" if direction == "vessel" or "yaw_deg" not in names else "true"
    want = [time_col, "heave_m"] + (["surge_m", "sway_m"] if horizontal else []) + \
        (["yaw_deg"] if ref == "true" else [])
    return want, ref
