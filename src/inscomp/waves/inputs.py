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

__all__ = ["MOTION_COLUMNS", "MotionSeries", "is_motion_table", "read_motion",
           "GAP_POLICIES"]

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
    """

    parts: list
    direction_reference: str | None
    notes: list = field(default_factory=list)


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
    from inscomp.io import column_kinds, parse_time, read_table, table_columns
    from inscomp.validate.timebase import check_finite, check_time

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
        return MotionSeries(parts=parts, direction_reference=ref, notes=notes)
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
