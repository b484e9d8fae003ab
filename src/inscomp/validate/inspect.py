"""What a file holds: ``inscomp inspect``.

:func:`inspect_file` looks at an IMU table (CSV/TSV/.gz/Parquet, with or without a header),
a GNSS log (NMEA, u-blox UBX, RTKLIB ``.pos``) or a ROS bag and reports, without raising on
what validation would reject (it counts it instead):

- IMU tables: rows, columns, which columns are time, accelerations and angular rates (as
  given, or guessed from their names, or -- for a file without a header -- from the data:
  the increasing column is time, the triple of columns reading gravity at rest is the
  accelerometer), the units (given or guessed from the names, the gravity level at rest and
  the step of the time column), nominal rate, duration, time-base problems (backward steps,
  duplicates, gaps, jitter), NaN/Inf, malformed lines, saturation (with a sensor profile;
  without one, plateaus at a column's extreme are reported as possible clipping), the
  stationary segments found, the gravity level and the frame it suggests, and the
  warnings of :func:`inscomp.validate.sanity_warnings`;
- GNSS logs and GNSS tables (``time, lat_deg, lon_deg, height_m, ...``): epochs, rate,
  duration, start, solution quality counts, gaps;
- bags: topics, types and counts, and the IMU and NavSatFix topics as above.

The format is :func:`inscomp.io.detect_format`'s (a raw RTKLIB IMU log is inspected as the
headerless table it is). The result is an :class:`Inspection`: ``summary`` is a JSON-ready
dict (``inscomp inspect --json``), ``rows()`` the lines of the table.
"""

from __future__ import annotations

import datetime as _dt
import re
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from inscomp.errors import InputError, shown
from inscomp.io import FORMATS as _IO_FORMATS
from inscomp.io import (
    GNSS_COLUMNS,
    IMU_TYPE,
    NAVSATFIX_TYPE,
    bag_topics,
    column_kinds,
    detect_format,
    is_gz,
    is_parquet,
    listed_columns,
    parse_accel_cols,
    parse_gyro_cols,
    parse_time_and_note,
    read_bag_imu,
    read_bag_navsatfix,
    read_gnss_csv,
    read_nmea_log,
    read_rtklib_pos,
    read_table_contents,
    read_ubx_log,
    reading,
    require_profile,
    signed_column,
    sniff_layout,
    table_columns,
)
from inscomp.records import AXES, QUALITY_NAMES, ImuRecord
from inscomp.sensors.adc import counts_to_si, full_scale, saturation_mask
from inscomp.sensors.profiles import load_profile
from inscomp.units import ACCEL_UNITS, GYRO_UNITS, TIME_UNITS
from inscomp.validate.sanity import (
    _GYRO_MAX_RAD_S,
    _GYRO_REST_RAD_S,
    _GYRO_SPIN_RAD_S,
    _GYRO_SPIN_S,
    SanityStream,
    _longest_spin,
    _unit_for,
    sanity_warnings,
)
from inscomp.validate.stationary import find_stationary
from inscomp.validate.timebase import summarize_time

__all__ = ["Inspection", "inspect_file", "FORMATS", "guess_time_unit", "guess_accel_unit",
           "guess_gyro_unit"]

#: Formats :func:`inspect_file` knows: :data:`inscomp.io.FORMATS` (``"auto"`` detects them).
FORMATS = ("auto", *_IO_FORMATS)
_ACCEL_FACTORS = {u: ACCEL_UNITS[u] for u in ("m/s2", "g", "mg")}
_TIME_FACTORS = {u: TIME_UNITS[u] for u in ("s", "ms", "us", "ns")}
_WHAT = "an IMU table, a GNSS log or a ROS bag"
_TIME_NAME = re.compile(r"^(t|time|timestamp|stamp|utc|gps_?time|epoch|date_?time)([\W_].*)?$",
                        re.I)
_ACC_NAME = re.compile(r"acc|^a[_ ]?[xyz]\b|^f[_ ]?[xyz]\b", re.I)
_GYR_NAME = re.compile(r"gyr|omega|^g[_ ]?[xyz]\b|^w[_ ]?[xyz]\b|rate", re.I)
_AXIS_NAME = re.compile(r"(?:^|[_\W])([xyz])(?:$|[_\W])|^[a-z]+([xyz])(?:$|[_\W])", re.I)
_MAX_LISTED = 20
_DELIMITER_NAMES = {",": "comma", ";": "semicolon", "\t": "tab", "|": "pipe",
                    r"\s+": "white space"}
#: the table's columns that make it a GNSS table (:func:`inscomp.io.read_gnss_csv`)
_GNSS_REQUIRED = {c for c, required in GNSS_COLUMNS.items() if required}


@dataclass(frozen=True)
class Inspection:
    """What :func:`inspect_file` found.

    Attributes
    ----------
    path : str
        The file.
    format : str
        ``table``, ``gnss-table`` (the columns of :func:`inscomp.io.read_gnss_csv`),
        ``nmea``, ``ubx``, ``pos`` or ``rosbag``.
    summary : dict
        JSON-ready findings (keys as in ``--json``).
    warnings : tuple of str
        What looks wrong, in words.
    """

    path: str
    format: str
    summary: dict
    warnings: tuple = field(default_factory=tuple)

    def as_dict(self) -> dict:
        """Everything, JSON-ready."""
        return {"file": self.path, "format": self.format, **self.summary,
                "warnings": list(self.warnings)}

    def rows(self) -> list[tuple[str, str]]:
        """(item, value) lines for a table, nested dicts flattened with dots."""
        out = []

        def fmt(v):
            if isinstance(v, float):
                return f"{v:.6g}"
            if isinstance(v, (list, tuple)):
                if v and isinstance(v[0], (list, tuple)):
                    shown = ", ".join("[" + ", ".join(fmt(x) for x in item) + "]"
                                      for item in v[:8])
                    return shown + (f", ... ({len(v)} in all)" if len(v) > 8 else "")
                return ", ".join(fmt(x) for x in v) if v else "none"
            if v is None:
                return "-"
            return str(v)

        def walk(prefix, d):
            for k, v in d.items():
                key = f"{prefix}{k}"
                if isinstance(v, dict) and v and k not in ("quality",):
                    walk(key + ".", v)
                elif isinstance(v, dict):
                    out.append((key, ", ".join(f"{a}: {fmt(b)}" for a, b in v.items()) or "none"))
                else:
                    out.append((key, fmt(v)))

        walk("", {"file": self.path, "format": self.format, **self.summary})
        return out


# ---- guesses ------------------------------------------------------------------------------

def guess_time_unit(name: str | None, step_raw: float, *, iso: bool = False) -> tuple[str, str]:
    """Unit of a time column, and why.

    Parameters
    ----------
    name : str or None
        Column name (``t_ms``, ``Time [s]``...).
    step_raw : float
        Median step in the column's own numbers.
    iso : bool
        The column holds ISO date-times.

    Returns
    -------
    unit, reason : str
    """
    if iso:
        return "iso", "ISO 8601 date-times"
    if name:
        low = name.lower()
        for unit, pats in (("ms", (r"ms\b", r"msec", r"millis")), ("us", (r"us\b", "\u00b5s",
                           r"usec", r"micros")), ("ns", (r"ns\b", r"nsec", r"nanos")),
                           ("s", (r"\[s\]", r"\(s\)", r"_s$", r"\bsec", r"\bs$"))):
            if any(re.search(p, low) for p in pats):
                return unit, f"column name '{name}'"
    if not np.isfinite(step_raw) or step_raw <= 0:
        return "s", "default (no usable step)"
    # seconds unless they give an implausible rate; then the first unit that fits
    for unit, f in _TIME_FACTORS.items():
        rate = 1.0 / (step_raw * f)
        if 0.5 <= rate <= 20_000.0:
            return unit, f"step {step_raw:.6g} gives {rate:.4g} Hz"
    return "s", f"default (step {step_raw:.6g} fits no unit)"


def guess_accel_unit(names, level_file: float | None) -> tuple[str | None, str]:
    """Unit of accelerometer columns from their names, else from the level at rest.

    Parameters
    ----------
    names : sequence of str
        Column names.
    level_file : float or None
        ``|f|`` at rest in the file's numbers (None: no rest found).

    Returns
    -------
    unit or None, reason : str
    """
    for n in names:
        low = n.lower()
        if re.search(r"m/s\^?2|m/s\*\*2|ms-?2|mps2|m_s2|ms\^?2\b|\[m/s", low):
            return "m/s2", f"column name '{n}'"
        if re.search(r"(^|[_\W])mg($|[_\W])", low):
            return "mg", f"column name '{n}'"
        if re.search(r"(^|[_\W])g($|[_\W])|\[g\]|\(g\)", low):
            return "g", f"column name '{n}'"
    if level_file is not None and np.isfinite(level_file):
        unit = _unit_for(level_file)  # the sanity checks' own rule
        if unit is not None:
            return ("m/s2" if unit == "m/s^2" else unit), f"|f| at rest = {level_file:.4g}"
    return None, "no unit in the names and no gravity at rest"


def guess_gyro_unit(names, rest_file: float | None, peak_file: float, *,
                    sustained_s: float = 0.0) -> tuple[str | None, str]:
    """Unit of angular-rate columns from their names, else from their size (by the
    thresholds of :func:`inscomp.validate.sanity_warnings`).

    Parameters
    ----------
    names : sequence of str
        Column names.
    rest_file : float or None
        ``|omega|`` at rest in the file's numbers.
    peak_file : float
        Largest ``|omega|`` component.
    sustained_s : float
        Longest stretch [s] in which ``|omega|`` stays above 5 in the file's numbers.

    Returns
    -------
    unit or None, reason : str
    """
    for n in names:
        low = n.lower()
        if re.search(r"dps|deg/s|deg_s|degps|\[deg|deg\b", low):
            return "deg/s", f"column name '{n}'"
        if re.search(r"rad/s|rad_s|rads|\[rad|rad\b|rps", low):
            return "rad/s", f"column name '{n}'"
    # the sanity checks' thresholds
    if np.isfinite(peak_file) and peak_file > _GYRO_MAX_RAD_S:
        return "deg/s", f"rates reach {peak_file:.4g}: too large for rad/s"
    if sustained_s >= _GYRO_SPIN_S:
        return "deg/s", (f"rates stay above {_GYRO_SPIN_RAD_S:g} for {sustained_s:.3g} s: too "
                         f"large for rad/s")
    if rest_file is not None and np.isfinite(rest_file) and rest_file > _GYRO_REST_RAD_S:
        return "deg/s", f"|omega| at rest = {rest_file:.4g}: too large for rad/s"
    return None, "no unit in the names; rates plausible in rad/s"


# ---- tables: reading ------------------------------------------------------------------------

def _table_kinds(name, path: Path, names):
    """What each column holds (:func:`inscomp.io.column_kinds`), the container's facts for
    the summary, and the columns a Parquet table is read with (None: all of a text table)."""
    info = {}
    columns = None
    if is_parquet(path):
        all_columns = table_columns(name)
        kinds = column_kinds(name)
        info.update(container="parquet",
                    columns_not_read=[n for n in all_columns if n not in kinds])
        columns = [n for n in all_columns if n in kinds]
    else:
        layout = sniff_layout(name, names=names)
        kinds = column_kinds(name, layout=layout)
        info.update(delimiter=_DELIMITER_NAMES[layout.delimiter], header=layout.has_header,
                    fields=layout.n_fields, container="csv.gz" if is_gz(path) else "text")
    return kinds, info, columns


def _maybe_used(cols, kinds, time_col, accel_cols, gyro_cols) -> set:
    """The columns :func:`_table_summary` may read: the time (given, named like time, else
    the first of ISO date-times), the acceleration and rate columns given or named ``ax
    ay az``, ``gx gy gz``, and every number column (from which the others are guessed)."""
    used = {c for c in cols if kinds.get(c) == "number"}
    t = _named_time(cols, time_col)
    if t is None:
        t = next((c for c in cols if kinds.get(c) == "iso"), None)
    used.add(t)
    used.update(f"{k}{a}" for k in "ag" for a in AXES)
    if accel_cols is not None:
        try:
            used.update(signed_column(c, cols)[0] for c in
                        parse_accel_cols(accel_cols, cols, time_col=t).values())
        except InputError:
            pass          # said again when the columns are chosen
    if gyro_cols is not None:
        used.update(signed_column(c, cols)[0] for c in gyro_cols)
    return {c for c in used if c in cols}


def _load_table(name, path: Path, names, time_col, accel_cols=None, gyro_cols=None):
    """The columns of a table, numbers as float and the text ones that may be used
    (:func:`_maybe_used`) as text, malformed lines skipped (Parquet columns of other types
    -- booleans, nested values -- are listed, not read): ``(TableContents, kinds, container
    info, the table's columns)``."""
    kinds, info, columns = _table_kinds(name, path, names)
    order = columns if columns is not None else list(kinds)
    # the columns of text read only where they may be used: an empty field of another one
    # is no reason to refuse the file (nor is one in a time column of numbers: it counts)
    maybe_used = _maybe_used(order, kinds, time_col, accel_cols, gyro_cols)
    text = [c for c in order if kinds[c] != "number" and c in maybe_used]
    tab = read_table_contents(name, columns=[c for c in order if kinds[c] == "number"
                                             or c in text],
                              text_columns=text, names=names,
                              on_bad_line="error" if is_parquet(path) else "skip", what=_WHAT)
    tab.df.attrs.update(first_line=tab.first_line, skipped_lines=tab.skipped, lines=tab.lines,
                        n_fields=tab.n_fields)
    return tab, kinds, info, order


class _Numbers:
    """Columns of a table as float, a column holding text counted (a warning), not refused."""

    def __init__(self, df, kinds, warnings):
        self.df, self.kinds, self.warnings = df, kinds, warnings
        self.cache: dict = {}

    def __call__(self, c) -> np.ndarray:
        if c not in self.cache:
            v = self.df[c]
            if self.kinds.get(c) == "number":
                self.cache[c] = v.to_numpy(np.float64)
            else:
                import pandas as pd

                x = pd.to_numeric(v, errors="coerce").to_numpy(np.float64)
                bad = np.isnan(x) & v.notna().to_numpy()
                if bad.any():
                    i = int(np.argmax(bad))
                    self.warnings.append(f"column {shown(c)}: {int(bad.sum())} value(s) that "
                                         f"are not numbers, the first {shown(str(v.iloc[i]))} "
                                         f"at {_line_of(self.df, i)}")
                self.cache[c] = x
        return self.cache[c]


@contextmanager
def _quiet():
    """numpy's warnings about all-NaN slices, silenced (NaN is counted and reported)."""
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        yield


class _Lines:
    """The file line of each row of a text table read in chunks, from the lines the reader
    skipped (``skipped``, sorted): row ``i`` is line ``first + i`` plus the skipped lines
    before it."""

    def __init__(self, first: int, skipped: np.ndarray):
        self.first = first
        self.rows_before = np.asarray(skipped, np.int64) - first - np.arange(len(skipped))

    def __getitem__(self, i: int) -> int:
        return self.first + i + int(np.searchsorted(self.rows_before, i, side="right"))


class _Where:
    """What :func:`_line_of` and :func:`_malformed_lines` read of a table (``attrs``) for a
    table read in chunks."""

    def __init__(self, reader):
        skipped = np.asarray(reader.skipped, np.int64)
        self.attrs = {"first_line": reader.first_line, "skipped_lines": skipped,
                      "n_fields": reader.n_fields,
                      "lines": _Lines(reader.first_line, skipped) if skipped.size else None}


def _line_of(df, i) -> str:
    if i is None:
        return "-"
    lines = df.attrs.get("lines")
    if lines is not None:
        return f"line {int(lines[i])}"
    first = df.attrs.get("first_line", 0)
    return f"line {first + i}" if first else f"index {i}"


# ---- tables: the steps of _inspect_table ------------------------------------------------------

def _malformed_lines(df, s: dict, warnings: list) -> None:
    """The lines the table reader skipped, counted."""
    skipped = df.attrs.get("skipped_lines")
    if skipped is not None and skipped.size:
        s["malformed_lines"] = {"count": int(skipped.size),
                                "lines": [int(x) for x in skipped[:_MAX_LISTED]]}
        warnings.append(f"{skipped.size} line(s) without {df.attrs['n_fields']} fields (lines "
                        f"{', '.join(map(str, skipped[:5]))}{', ...' if skipped.size > 5 else ''})"
                        f": read with on_bad_line='skip' to drop them")


def _rising_share(df):
    """``share(c)``: the share of the steps between a column's finite values that go up (None
    without a step)."""
    def share(c):
        v = df[c].to_numpy(np.float64)
        d = np.diff(v[np.isfinite(v)])
        return float((d > 0).mean()) if d.size else None

    return share


def _named_time(cols, time_col):
    """The time column given or named like time (None: it must be found from the data)."""
    if time_col is not None:
        return time_col
    named = [c for c in cols if _TIME_NAME.match(c.strip())]
    return named[0] if named else None


def _time_column(cols, kinds, numeric, time_col, guessed: dict, share) -> str:
    """The time column: given, else the one named like time, else ISO date-times, else the
    number column that increases in more than 95 % of its steps (``share(c)``, see
    :func:`_rising_share`)."""
    if time_col is None:
        named = _named_time(cols, None)
        if named is not None:
            time_col, guessed["time_column"] = named, "by name"
        else:
            best, best_share = None, 0.0
            for c in numeric:
                up = share(c)
                if up is not None and up > max(best_share, 0.95):
                    best, best_share = c, up
            iso = [c for c in cols if kinds.get(c) == "iso"]
            time_col = iso[0] if iso else best
            if time_col is not None:
                guessed["time_column"] = "ISO date-times" if iso else \
                    f"increasing in {100 * best_share:.4g} % of the steps"
    if time_col is None or time_col not in cols:
        raise InputError("expected a time column (--time-col), got columns "
                         + listed_columns(cols) if time_col is None else
                         f"expected time column {shown(time_col)}, got columns "
                         f"{listed_columns(cols)}", column=time_col)
    return time_col


def _time_seconds(tab, kinds, time_col, time_unit):
    """The time column in seconds: ``(time, unit, guessed unit, why, zone note)``."""
    df = tab.df
    raw_time = df[time_col].to_numpy()
    is_iso = kinds.get(time_col) == "iso"
    if not is_iso and raw_time.dtype.kind in "OUS":
        import pandas as pd

        numbers = pd.to_numeric(pd.Series(raw_time), errors="coerce").to_numpy(np.float64)
    else:
        numbers = None if is_iso else raw_time.astype(np.float64)
    if numbers is not None:
        fin = numbers[np.isfinite(numbers)]
        dd = np.diff(fin)
        step_raw = float(np.median(dd[dd > 0])) if np.any(dd > 0) else float("nan")
    else:
        step_raw = float("nan")
    tu_guess, tu_reason = guess_time_unit(time_col, step_raw, iso=is_iso)
    tu = time_unit or tu_guess
    zone_note = None
    if is_iso and time_col in tab.seconds:
        time, zone_note = tab.seconds[time_col], tab.notes.get(time_col)
    elif is_iso:
        time, zone_note = parse_time_and_note(raw_time, "iso", column=time_col,
                                              first_line=df.attrs["first_line"],
                                              lines=df.attrs.get("lines"))
    else:
        time = numbers * _TIME_FACTORS.get(tu if tu != "\u00b5s" else "us", 1.0)
    return time, tu, tu_guess, tu_reason, zone_note


def _time_summary(df, ts, start, time_col, tu, tu_guess, tu_reason, zone_note, *, is_iso,
                  time_unit, warnings: list) -> dict:
    """Rate, duration and the time-base problems, counted (``ts``, a :func:`summarize_time`;
    ``start``, the first finite time)."""
    out = {"column": time_col, "unit": tu, "unit_guessed": f"{tu_guess} ({tu_reason})",
           "start": start,
           "rate_hz": ts.rate_hz, "dt_s": ts.dt, "duration_s": ts.duration_s,
           "non_finite": ts.non_finite, "non_monotonic": ts.non_monotonic,
           "duplicates": ts.duplicates, "gaps": ts.gaps,
           "missing_samples": ts.missing_samples, "largest_gap_s": ts.largest_gap_s,
           "irregular_steps": ts.irregular, "max_step_deviation": ts.max_deviation}
    if is_iso and zone_note:
        out["note"] = zone_note
    if time_unit and tu_guess != time_unit and not is_iso and "name" not in tu_reason:
        warnings.append(f"time column '{time_col}' read in {time_unit}, but its step suggests "
                        f"{tu_guess} ({tu_reason})")
    for what, n_bad, first in (("backward step", ts.non_monotonic, ts.first_non_monotonic),
                               ("duplicate time stamp", ts.duplicates, ts.first_duplicate),
                               ("gap", ts.gaps, ts.first_gap)):
        if n_bad:
            warnings.append(f"{n_bad} {what}(s) in '{time_col}', the first at "
                            f"{_line_of(df, first)}")
    if ts.irregular:
        warnings.append(f"{ts.irregular} irregular time step(s) (up to "
                        f"{100 * ts.max_deviation:.3g} % off {ts.dt:.6g} s): validation needs "
                        f"on_jitter='nominal'")
    return out


def _accel_columns(cols, others, time_col, accel_cols, has_header, guessed: dict, level_of):
    """The acceleration columns as given (``-NAME`` kept) and their axes: given, ``ax ay
    az``, named like accelerations, or (without a header) the triple of ``others`` reading
    gravity at rest (``level_of(triple)``: the rest level of :func:`_stationary_level`)."""
    if accel_cols is not None:
        mapping = parse_accel_cols(accel_cols, cols, time_col=time_col)
        return list(mapping.values()), tuple(mapping)
    if any(f"a{a}" in cols for a in AXES):
        mapping = parse_accel_cols(None, cols)
        return list(mapping.values()), tuple(mapping)
    acc = [c for c in others if _ACC_NAME.search(c)][:3]
    if acc:
        guessed["accel_columns"] = "by name"
        return acc, _axes_from_names(acc)
    if not has_header:
        for i in range(len(others) - 2):
            trip = others[i:i + 3]
            lvl = level_of(trip)
            if lvl is not None and guess_accel_unit((), lvl)[0] is not None:
                guessed["accel_columns"] = "the triple reading gravity at rest"
                return trip, ("x", "y", "z")
    return [], None


def _gyro_columns(cols, others, time_col, gyro_cols, acc, acc_bases, has_header,
                  guessed: dict):
    """The angular-rate columns as given: given, ``gx gy gz``, named like rates, or
    (without a header) the triple after the accelerometers; None when there are none."""
    if gyro_cols is not None:
        return parse_gyro_cols(gyro_cols, cols, time_col=time_col, accel_cols=acc_bases)
    if all(f"g{a}" in cols for a in AXES):
        return [f"g{a}" for a in AXES]
    named = [c for c in others if _GYR_NAME.search(c) and c not in acc]
    if len(named) >= 3:
        guessed["gyro_columns"] = "by name"
        return named[:3]
    if acc and not has_header:
        rest = [c for c in others if c not in acc]
        after = [c for c in rest if others.index(c) > others.index(acc[-1])]
        if len(after) >= 3:
            guessed["gyro_columns"] = "the triple after the accelerometers"
            return after[:3]
    return None


def _signed(names, cols, num) -> np.ndarray | None:
    """Columns given as ``NAME`` / ``-NAME``, stacked (n, k) in the file's numbers."""
    if not names:
        return None
    return np.stack([num(base) * sign for base, sign in (signed_column(c, cols) for c in names)],
                    axis=1)


def _rest_rate(w_file, st_file, n) -> float | None:
    """``|omega|`` at rest in the file's numbers: the median over the stationary segments."""
    if w_file is None or st_file is None or not st_file.found or not st_file.segments.size:
        return None
    mask = np.zeros(n, bool)
    for a, b in st_file.segments:
        mask[a:b] = True
    with np.errstate(invalid="ignore"), _quiet():
        return float(np.linalg.norm(np.nanmedian(w_file[mask], axis=0)))


def _stationary_summary(time_at, t0, n, st, a_axes) -> dict:
    """The stationary segments [s from the start ``t0``, the first finite time, or 0], the
    gravity level and the frame; ``time_at(rows)``: the times of rows of the ``n``."""
    ends = np.stack([st.segments[:, 0], np.minimum(st.segments[:, 1], n) - 1], axis=1) \
        if len(st.segments) else np.zeros((0, 2), np.int64)
    at = time_at(ends.ravel()).reshape(-1, 2)
    segs = [[round(float(a - t0), 3), round(float(b - t0), 3)] for a, b in at]
    frame = None
    if st.found and a_axes and "z" in a_axes and st.level_fraction > 0.5:
        frame = "FRD (z down: f_z = -g at rest)" if st.z_sign < 0 else \
            "z up: f_z = +g at rest (not FRD)"
    return {"segments_s": segs, "count": len(segs),
            "gravity_m_s2": st.magnitude if st.found else None,
            "frame": frame or ("unknown (no level rest found)" if a_axes else
                               "unknown (axes not known)")}


def _saturation_counts(prof, f_si, w_si, a_axes) -> tuple:
    """Per accelerometer and gyro column the samples at the profile's full scale, and how
    many accelerometer values lie beyond it: ``(accel counts, gyro counts or None, beyond)``
    (counts of rows add up over chunks)."""
    lo, hi, lsb = full_scale(prof.accel, a_axes or AXES[: f_si.shape[1]])
    acc = saturation_mask(np.nan_to_num(f_si), lo, hi, lsb).sum(axis=0)
    tol = np.where(lsb > 0, 2 * lsb, 0.01 * (hi - lo) / 2)
    beyond = int(((f_si > hi + tol) | (f_si < lo - tol)).sum())
    gyro = None
    if w_si is not None and prof.gyro is not None:
        lo, hi, lsb = full_scale(prof.gyro, AXES)
        gyro = saturation_mask(np.nan_to_num(w_si), lo, hi, lsb).sum(axis=0)
    return acc, gyro, beyond


def _saturation(s: dict, prof, counts, acc, g_cols, warnings: list) -> None:
    """Samples at the profile's full scale per column, and values beyond it (``counts``,
    :func:`_saturation_counts` of the record)."""
    sat_acc, sat_gyro, beyond = counts
    s["saturation"] = {c: int(sat_acc[j]) for j, c in enumerate(acc)}
    if beyond:
        warnings.append(f"{beyond} accelerometer value(s) beyond the full scale "
                        f"of profile {prof.name}: wrong unit or profile")
    if sat_gyro is not None:
        s["saturation"].update({c: int(sat_gyro[j]) for j, c in enumerate(g_cols)})
    for c, k in s["saturation"].items():
        if k:
            warnings.append(f"column '{c}': {k} sample(s) at full scale (profile "
                            f"{prof.name}): the sensor saturated")


def _possible_clipping(s: dict, clip: dict, warnings: list) -> None:
    """Without a profile: plateaus at a column's extremes (``clip``, per column as given,
    :func:`_clipping` of its values), counted as possible clipping."""
    s["saturation"] = "unknown without a profile (--profile)"
    s["possible_clipping"] = {c: k for c, k in clip.items() if k}
    for c, k in clip.items():
        if k:
            warnings.append(f"column '{c}': {k} sample(s) in plateaus at the column's "
                            f"extreme: possible clipping (give --profile to check)")


def _sanity(time, finite_t, f_si, w_si, st, acc, a_axes, au, gu, tu) -> list[str]:
    """:func:`sanity_warnings` on the rows that hold numbers (none without a rest)."""
    ok = finite_t & np.all(np.isfinite(f_si), axis=1)
    if w_si is not None:
        ok &= np.all(np.isfinite(w_si), axis=1)
    if not st.found or ok.sum() < 2:
        return []
    try:
        rec = ImuRecord(time=time[ok], f_b=f_si[ok], axes=a_axes or AXES[: f_si.shape[1]],
                        omega_ib_b=None if w_si is None else w_si[ok], columns=tuple(acc))
    except InputError:
        return []
    sw = sanity_warnings(rec, accel_unit=au if au in ACCEL_UNITS or au == "counts" else None,
                         gyro_unit=gu, time_unit=tu, stationary=st)
    if not a_axes:
        sw = [w for w in sw if "z axis" not in w]
    return sw


def _stationary_level(time, f):
    st = find_stationary(time, f, axes=(), max_windows=4096)
    return st.magnitude if st.found else None


def _axes_from_names(cols) -> tuple | None:
    """x, y, z from names such as accel_x_g, ACC_Y, az (None if not all distinct axes)."""
    axes = []
    for c in cols:
        m = re.search(r"(?:^|[_\W\d])([xyz])(?:$|[_\W])", c, re.I) or \
            re.search(r"^[a-z]{1,5}([xyz])(?:$|[_\W])", c, re.I)
        if not m:
            return None
        axes.append(m.group(1).lower())
    if len(set(axes)) != len(axes):
        return None
    return tuple(axes)


def _clipping(values: np.ndarray) -> int:
    """Samples in plateaus (>= 3 equal in a row) at the column's extremes, for a column with
    many distinct values (quantised static noise is not clipping)."""
    v = values[np.isfinite(values)]
    if v.size < 10:
        return 0
    sample = v[:: max(1, v.size // 100_000)]
    if np.unique(sample).size < 20:
        return 0
    total = 0
    for extreme in (v.max(), v.min()):
        at = np.concatenate(([False], v == extreme, [False]))
        d = np.diff(at.astype(np.int8))
        runs = np.flatnonzero(d == -1) - np.flatnonzero(d == 1)
        total += int(runs[runs >= 3].sum())
    return total


# ---- tables -----------------------------------------------------------------------------------

def _inspect_table(name, path: Path, *, time_col, accel_cols, gyro_cols, accel_unit, gyro_unit,
                   time_unit, names, profile, progress=None):
    """What an IMU table holds: read it (whole, or in chunks when it is large and the chunked
    reader serves it: :func:`_streamed`), find the time, the accelerometer and gyro columns
    and their units, count the time-base problems, the rests, saturation and the sanity
    warnings."""
    opts = dict(time_col=time_col, accel_cols=accel_cols, gyro_cols=gyro_cols,
                accel_unit=accel_unit, gyro_unit=gyro_unit, time_unit=time_unit,
                profile=profile)
    if _streamed(name, path):
        from inscomp.io import WholeFileNeeded

        try:
            data = _ChunkedData(name, path, names, time_col, progress)
        except WholeFileNeeded:
            data = None
        if data is not None:
            try:
                return _table_summary(data, **opts)
            except WholeFileNeeded:
                pass          # a form the chunked reader leaves to the whole-file one
            finally:
                data.close()
    tab, kinds, info, order = _load_table(name, path, names, time_col, accel_cols, gyro_cols)
    return _table_summary(_WholeData(tab, kinds, info, order), **opts)


def _table_summary(data, *, time_col, accel_cols, gyro_cols, accel_unit, gyro_unit, time_unit,
                   profile):
    """:func:`_inspect_table`'s findings from ``data`` (:class:`_WholeData` or
    :class:`_ChunkedData`, which give the same numbers)."""
    cols, kinds = data.cols, data.kinds
    numeric = [c for c in cols if kinds.get(c) == "number"]
    has_header = data.info.get("header", True)
    warnings, guessed = [], {}
    s: dict = {"rows": data.n, "columns": cols, **data.info}
    _malformed_lines(data.where, s, warnings)
    # time
    time_col = _time_column(cols, kinds, numeric, time_col, guessed, data.share)
    is_iso = kinds.get(time_col) == "iso"
    tu, tu_guess, tu_reason, zone_note, ts, start = data.time(time_col, time_unit)
    s["time"] = _time_summary(data.where, ts, start, time_col, tu, tu_guess, tu_reason,
                              zone_note, is_iso=is_iso, time_unit=time_unit, warnings=warnings)
    # columns
    others = [c for c in numeric if c != time_col]
    acc, a_axes = _accel_columns(cols, others, time_col, accel_cols, has_header, guessed,
                                 data.level_of)
    acc_bases = []
    for c in acc:
        base = signed_column(c, cols)[0]
        if base not in cols:
            raise InputError(f"expected acceleration column {shown(c)}, got columns "
                             f"{listed_columns(cols)}", column=c)
        acc_bases.append(base)
    g_cols = _gyro_columns(cols, others, time_col, gyro_cols, acc, acc_bases, has_header,
                           guessed)
    data.read_columns(acc, g_cols, warnings)
    # units: from the names, else from the data (the rest level, the rates)
    named_au = guess_accel_unit(acc, None)
    named_gu = guess_gyro_unit(g_cols or (), None, float("nan"))
    need_au = bool(acc) and "column name" not in named_au[1]
    need_gu = g_cols is not None and "column name" not in named_gu[1]
    st_file, peak, sustained = data.file_units(acc, a_axes, g_cols, accel=need_au,
                                               gyro=need_gu)
    au_guess, au_reason = guess_accel_unit(acc, st_file.magnitude if st_file is not None
                                           and st_file.found else None) if need_au \
        else named_au
    au = accel_unit or au_guess or "m/s2"
    gu_guess, gu_reason = None, ""
    if g_cols is not None:
        if need_gu:
            # the rest rate only where the peak and the longest spin leave the unit open
            rest = None if (np.isfinite(peak) and peak > _GYRO_MAX_RAD_S) or \
                sustained >= _GYRO_SPIN_S else data.rest_rate(st_file)
            gu_guess, gu_reason = guess_gyro_unit(g_cols, rest, peak, sustained_s=sustained)
        else:
            gu_guess, gu_reason = named_gu
    gu = gyro_unit or gu_guess or "rad/s"
    counts = au == "counts" or (g_cols is not None and gu == "counts")
    prof = require_profile(profile) if counts else None
    s["accel"] = {"columns": acc, "axes": list(a_axes) if a_axes else None, "unit": au,
                  "unit_guessed": f"{au_guess} ({au_reason})" if acc else None}
    if "accel_columns" in guessed:
        s["accel"]["columns_guessed"] = guessed["accel_columns"]
    if g_cols is not None:
        s["gyro"] = {"columns": g_cols, "unit": gu, "unit_guessed": f"{gu_guess} ({gu_reason})"}
        if "gyro_columns" in guessed:
            s["gyro"]["columns_guessed"] = guessed["gyro_columns"]
    if "time_column" in guessed:
        s["time"]["column_guessed"] = guessed["time_column"]
    used = [time_col] + acc_bases + ([signed_column(c, cols)[0] for c in g_cols]
                                     if g_cols else [])
    s["nan_or_inf"] = data.non_finite([c for c in used if kinds.get(c) == "number"])
    for c, k in s["nan_or_inf"].items():
        if k:
            warnings.append(f"column '{c}': {k} NaN/Inf value(s)")
    if not acc:
        s["stationary"] = None
        warnings.append("no accelerometer columns found (give --accel-cols)")
        return s, warnings
    # the physics, in SI
    if profile is not None:
        prof = load_profile(profile)
    sanity = dict(au=au, gu=gu, tu=tu)
    st, sat, clip, sanity_w = data.physics(acc, a_axes, g_cols, au, gu, prof,
                                           saturation=profile is not None, sanity=sanity)
    s["stationary"] = _stationary_summary(data.time_at, start if start is not None else 0.0,
                                          data.n, st, a_axes)
    if profile is not None:
        _saturation(s, prof, sat, acc, g_cols, warnings)
    else:
        _possible_clipping(s, clip, warnings)
    warnings.extend(sanity_w)
    return s, warnings


def _sanity_applies(acc, a_axes, k) -> bool:
    """Whether the sanity checks' record can be made of these columns (else none run)."""
    try:
        ImuRecord(time=np.arange(2.0), f_b=np.zeros((2, k)), axes=a_axes or AXES[:k],
                  columns=tuple(acc))
    except InputError:
        return False
    return True


class _WholeData:
    """A table read whole, for :func:`_table_summary`."""

    def __init__(self, tab, kinds, info, cols):
        self.tab, self.df = tab, tab.df
        self.cols = list(cols)
        self.kinds, self.info = kinds, info
        self.where = self.df
        self.n = int(len(self.df))
        self.share = _rising_share(self.df)

    def time(self, time_col, time_unit):
        time, tu, tu_guess, tu_reason, zone_note = _time_seconds(self.tab, self.kinds, time_col,
                                                                 time_unit)
        self.t, self.finite_t = time, np.isfinite(time)
        start = float(time[self.finite_t][0]) if self.finite_t.any() else None
        return tu, tu_guess, tu_reason, zone_note, summarize_time(time), start

    def time_at(self, rows):
        return self.t[rows]

    def level_of(self, trip):
        f = np.stack([self.df[c].to_numpy(np.float64) for c in trip], axis=1)
        return _stationary_level(self.t, f)

    def read_columns(self, acc, g_cols, warnings):
        self.num = _Numbers(self.df, self.kinds, warnings)
        self.f_file = _signed(acc, self.cols, self.num)
        self.w_file = _signed(g_cols, self.cols, self.num)

    def file_units(self, acc, a_axes, g_cols, *, accel, gyro):
        """The rest in the file's numbers (where a unit is guessed from the data) and the
        rates' peak and longest spin (where the gyro's is)."""
        st_file = peak = sustained = None
        if self.f_file is not None and (accel or gyro):    # the rest: both guesses use it
            st_file = find_stationary(np.where(self.finite_t, self.t, 0.0), self.f_file,
                                      axes=a_axes or (), omega=None)
        if self.w_file is not None and gyro:
            finite_w = np.isfinite(self.w_file)
            peak = float(np.max(np.abs(self.w_file[finite_w]))) if finite_w.any() else 0.0
            sustained = _longest_spin(np.where(self.finite_t, self.t, np.nan), self.w_file)[0]
        return st_file, peak, sustained

    def rest_rate(self, st_file):
        return _rest_rate(self.w_file, st_file, self.n)

    def non_finite(self, columns):
        return {c: int(np.count_nonzero(~np.isfinite(self.df[c].to_numpy(np.float64))))
                for c in columns}

    def physics(self, acc, a_axes, g_cols, au, gu, prof, *, saturation, sanity):
        f_si, w_si = _si(self.f_file, self.w_file, au, gu, prof, a_axes)
        st = find_stationary(np.where(self.finite_t, self.t, 0.0), f_si, axes=a_axes or (),
                             omega=w_si)
        sat = _saturation_counts(prof, f_si, w_si, a_axes) if saturation else None
        sw = _sanity(self.t, self.finite_t, f_si, w_si, st, acc, a_axes, sanity["au"],
                     sanity["gu"], sanity["tu"])
        clip = None if saturation else {c: _clipping(self.num(signed_column(c, self.cols)[0]))
                                        for c in acc + (g_cols or [])}
        return st, sat, clip, sw

    def close(self):
        pass


def _si(f_file, w_file, au, gu, prof, a_axes):
    """The accelerometer and gyro values in SI (a profile converts counts)."""
    if au == "counts":
        f_si = counts_to_si(f_file, prof.accel, axes=a_axes or AXES[: f_file.shape[1]])
    else:
        au_factor = ACCEL_UNITS.get(au)
        f_si = f_file * (au_factor if au_factor is not None else 1.0)
    w_si = None
    if w_file is not None:
        w_si = w_file * GYRO_UNITS.get(gu, 1.0) if gu != "counts" else \
            counts_to_si(w_file, prof.require_gyro(), axes=AXES)
    return f_si, w_si


#: A table is read in chunks by ``inspect`` from this size of a text table (a ``.gz`` counts
#: four times its size) or this many rows of a Parquet one; smaller ones are read whole,
#: which is quicker (the chunked path passes over the file two to five times).
STREAM_BYTES = 256 << 20
STREAM_ROWS = 1 << 22
#: Options of :class:`inscomp.io.ChunkedTable` for the chunked path (tests make chunks small).
_CHUNK_OPTIONS: dict = {}


def _streamed(name, path: Path) -> bool:
    """Whether the table is large enough to read in chunks."""
    try:
        if is_parquet(path):
            import pyarrow.parquet as pq

            return pq.ParquetFile(path).metadata.num_rows >= STREAM_ROWS
        return path.stat().st_size * (4 if is_gz(path) else 1) >= STREAM_BYTES
    except Exception:   # noqa: BLE001 -- unreadable: the whole-file reader says why
        return False


class _ChunkedData:
    """A table read in chunks, several passes over it, for :func:`_table_summary`: the same
    numbers as :class:`_WholeData` in memory bounded by a chunk (the time column is kept in a
    temporary file, 8 bytes a row; ISO date-times as their seconds). Raises
    :class:`inscomp.io.WholeFileNeeded` for what only the whole-file path reads: columns of
    text among those used, date-times that do not convert chunk by chunk."""

    def __init__(self, name, path: Path, names, time_col, progress=None):
        from inscomp.io import ChunkedTable, WholeFileNeeded
        from inscomp.validate.survey import ColumnStats, TimeSpill

        kinds, info, parquet_columns = _table_kinds(name, path, names)
        self.kinds, self.info = kinds, info
        if parquet_columns is not None:
            self.cols = parquet_columns
        else:
            self.cols = table_columns(name, names=names)
        self.numeric = [c for c in self.cols if kinds.get(c) == "number"]
        if not self.numeric:
            raise WholeFileNeeded("no number columns")
        self.time_col = _named_time(self.cols, time_col)
        if self.time_col is None:           # the first column of date-times, if any
            self.time_col = next((c for c in self.cols if kinds.get(c) == "iso"), None)
        if self.time_col is not None and kinds.get(self.time_col) not in ("number", "iso"):
            raise WholeFileNeeded("a time column of text")
        self.iso = self.time_col is not None and kinds[self.time_col] == "iso"
        self._raw_ends = [None, None]       # the first and last date-time as written
        self.table = ChunkedTable(name, columns=self.numeric + ([self.time_col] if self.iso
                                                                else []),
                                  text_columns=[self.time_col] if self.iso else [],
                                  names=names, on_bad_line="error" if is_parquet(path)
                                  else "skip", **_CHUNK_OPTIONS)
        self.where = _Where(self.table)
        self.stats = {c: ColumnStats() for c in self.numeric}
        self.spill = TimeSpill()
        spill = self.time_col if self.time_col in self.stats or self.iso else None
        self.progress = progress
        # the passes foreseen (more may come: "windows", "rest"; "units" may not be needed)
        self.passes = ["columns"] + (["time"] if spill is None else []) + ["units", "checks"]
        for chunk in self._pass("columns"):
            for c, st in self.stats.items():
                st.push(chunk.numbers[c])
            if self.iso:
                self.spill.push(self._seconds(chunk))
            elif spill is not None:
                self.spill.push(chunk.numbers[spill])
        self.n = self.stats[self.numeric[0]].n
        if not self.n:        # every line malformed: the whole-file reader words it
            raise WholeFileNeeded("no data rows")
        self._notes = dict(self.table.notes)   # Parquet's note on naive timestamps
        if self.iso:          # the later passes take the seconds from the temporary file
            self.table = ChunkedTable(name, columns=self.numeric, names=names,
                                      on_bad_line="error" if is_parquet(path) else "skip",
                                      **_CHUNK_OPTIONS)
        self._spilled = spill

    def close(self):
        self.spill.close()

    def _pass(self, name, before=None):
        """The chunks of the pass ``name`` (one of :attr:`passes`, or added there before
        ``before``), each reported to ``progress(passes, index, chunk)``."""
        if name not in self.passes:
            self.passes.insert(self.passes.index(before) if before in self.passes else
                               len(self.passes), name)
        for chunk in self.table:
            if self.progress is not None:
                self.progress(self.passes, self.passes.index(name), chunk)
            yield chunk

    def share(self, c):
        return self.stats[c].rising_share()

    def _seconds(self, chunk) -> np.ndarray:
        """A chunk's date-times as UTC seconds, as parse_time converts the whole column
        (:func:`inscomp.io.chunked.chunk_seconds`); keeps the first and last as written."""
        from inscomp.io.chunked import chunk_seconds

        if self.time_col in chunk.seconds:           # a Parquet timestamp
            return chunk.seconds[self.time_col]
        raw = chunk.raw[self.time_col]
        if len(raw):
            if self._raw_ends[0] is None:
                self._raw_ends[0] = raw[0].as_py()
            self._raw_ends[1] = raw[len(raw) - 1].as_py()
        return chunk_seconds(raw, "iso", iso=True)

    def _zone_note(self) -> str | None:
        """:func:`inscomp.io.parse_time_and_note`'s note on date-times without a zone."""
        from inscomp.io.table import _ZONE_RE

        if self.time_col in self._notes:
            return self._notes[self.time_col]
        if self._raw_ends[0] is None:
            return None
        if all(_ZONE_RE.search(str(v)[10:]) for v in self._raw_ends):
            return None
        return (f"column {shown(self.time_col)} holds date-times without a time zone: taken "
                f"as UTC (write them with an offset such as +02:00 or Z to say otherwise)")

    def _chunks(self, name, before=None):
        """The chunks of a pass after the time is known: (row of the first, numbers, its
        time [s]; date-times from the temporary file)."""
        for chunk in self._pass(name, before):
            t = self.spill.rows(chunk.start, chunk.start + chunk.n) if self.iso \
                else chunk.numbers[self.time_col] * self.factor
            yield chunk.start, chunk.numbers, t

    def time(self, time_col, time_unit):
        from inscomp.io import WholeFileNeeded
        from inscomp.validate.survey import TimeSpill

        if time_col != self.time_col and self.kinds.get(time_col) == "iso":
            raise WholeFileNeeded("another column of date-times")
        if self.iso:
            self.factor = 1.0
            tu_guess, tu_reason = guess_time_unit(time_col, float("nan"), iso=True)
            return (time_unit or tu_guess, tu_guess, tu_reason, self._zone_note(),
                    self.spill.summary(1.0), self.spill.first_finite(1.0))
        if self.kinds.get(time_col) != "number" or time_col not in self.stats:
            raise WholeFileNeeded("a time column that is not numbers")
        if self._spilled != time_col:   # found from the data: kept in a second pass
            self.spill.close()
            self.spill = TimeSpill()
            for chunk in self._pass("time"):
                self.spill.push(chunk.numbers[time_col])
        self.time_col = time_col
        by_name = guess_time_unit(time_col, float("nan"))
        if "column name" in by_name[1]:
            tu_guess, tu_reason = by_name
        else:
            tu_guess, tu_reason = guess_time_unit(time_col, self.spill.step(1.0))
        tu = time_unit or tu_guess
        self.factor = _TIME_FACTORS.get(tu if tu != "\u00b5s" else "us", 1.0)
        start = self.spill.first_finite(self.factor)
        return tu, tu_guess, tu_reason, None, self.spill.summary(self.factor), start

    def time_at(self, rows):
        return self.spill.at(rows, self.factor)

    def _head_dt(self) -> float:
        """The step the stationary windows take: of the first steps (see find_stationary)."""
        from inscomp.validate.stationary import _DT_STEPS, _step

        return _step(self.spill.at(np.arange(min(self.n, _DT_STEPS + 1)), self.factor))

    def level_of(self, trip):
        if not hasattr(self, "_levels"):
            self._levels = self._triple_levels()
        return self._levels.get(tuple(trip))

    def _triple_levels(self) -> dict:
        """:func:`_stationary_level` of every triple of number columns after the time (a file
        without a header), from 4096 windows spread over the record, in one pass."""
        from inscomp.validate.stationary import _empty, _stationary, _window
        from inscomp.validate.survey import SpreadWindows

        others = [c for c in self.numeric if c != self.time_col]
        trips = [tuple(others[i:i + 3]) for i in range(len(others) - 2)]
        if not trips:
            return {}
        n, dt = self.n, self._head_dt()
        w = _window(dt, 1.0)
        n_win = n // w
        if n < 4 or n_win < 1:
            return {t: None for t in trips}
        max_windows = 4096
        if n_win > max_windows:
            starts = np.linspace(0, n - w, max_windows).astype(np.int64)
        else:
            starts = np.arange(n_win, dtype=np.int64) * w
        windows = SpreadWindows(starts, w, trips)
        for chunk in self._pass("windows", before="units"):
            windows.push(chunk.start, chunk.numbers, chunk.n)
        out = {}
        for t in trips:
            mean, std = windows.stats(t)
            st = _stationary(mean, std, None, w=w, n=n, dt=dt, axes=(), rel_std=0.02,
                             min_duration_s=2.0, checked=starts.size,
                             segments=n_win <= max_windows) if starts.size else _empty(3)
            out[t] = st.magnitude if st.found else None
        return out

    def read_columns(self, acc, g_cols, warnings):
        from inscomp.io import WholeFileNeeded

        bases = [signed_column(c, self.cols)[0] for c in acc + (g_cols or [])]
        if any(b not in self.stats for b in bases):
            raise WholeFileNeeded("columns that are not numbers")
        self.acc, self.g_cols = acc, g_cols

    def _signed(self, names, numbers):
        return _signed(names, self.cols, numbers.__getitem__)

    def file_units(self, acc, a_axes, g_cols, *, accel, gyro):
        """The rest in the file's numbers and the rates' peak and longest spin: one pass, only
        where a unit is guessed from the data."""
        from inscomp.validate.stationary import StationaryStream

        if not (accel or gyro):
            self.passes.remove("units")
            return None, None, None
        st = StationaryStream(len(acc), axes=a_axes or ()) if acc else None
        spin = SanityStream(axes=("x", "y", "z"), columns=("ax", "ay", "az"), omega=True,
                            stationary=False) if gyro else None
        peak = 0.0
        for _, numbers, t in self._chunks("units"):
            finite_t = np.isfinite(t)
            if st is not None:
                st.push(np.where(finite_t, t, 0.0), self._signed(acc, numbers))
            if spin is not None:
                w = self._signed(g_cols, numbers)
                fw = np.isfinite(w)
                if fw.any():
                    peak = max(peak, float(np.max(np.abs(w[fw]))))
                spin._spin(np.where(finite_t, t, np.nan), w)
        st_file = st.result() if st is not None else None
        sustained = None
        if spin is not None:
            if spin._run_start is not None:
                spin._close()
            sustained = spin.spin
        return st_file, peak if gyro else None, sustained

    def rest_rate(self, st_file):
        """``|omega|`` at rest in the file's numbers (:func:`_rest_rate`): the rows of the
        stationary segments, kept in a temporary file in one more pass, then their medians."""
        from inscomp._spill import TempRows, column_median

        if st_file is None or not st_file.found or not st_file.segments.size:
            return None
        segs = st_file.segments
        kept = TempRows(3)
        try:
            for start, numbers, _ in self._chunks("rest", before="checks"):
                m = next(iter(numbers.values())).size
                mask = np.zeros(m, bool)
                for a, b in segs:
                    lo, hi = max(a - start, 0), min(b - start, m)
                    if hi > lo:
                        mask[lo:hi] = True
                if mask.any():
                    kept.append(self._signed(self.g_cols, numbers)[mask])
            med = [column_median(kept.map(), j, kept.n, rows=1 << 20) if kept.n else
                   float("nan") for j in range(3)]
        finally:
            kept.close()
        with np.errstate(invalid="ignore"):
            return float(np.linalg.norm(np.array(med)))

    def non_finite(self, columns):
        return {c: int(self.stats[c].non_finite) for c in columns}

    def physics(self, acc, a_axes, g_cols, au, gu, prof, *, saturation, sanity):
        """The rest in SI, saturation or possible clipping, and the sanity checks: one pass."""
        from inscomp.validate.stationary import StationaryStream
        from inscomp.validate.survey import ClipStream

        k = len(acc)
        st = StationaryStream(k, axes=a_axes or (), omega=g_cols is not None)
        clips = None
        if not saturation:
            clips = {c: ClipStream(self.stats[b].finite, self.stats[b].lo, self.stats[b].hi)
                     for c in acc + (g_cols or []) for b in [signed_column(c, self.cols)[0]]}
        sat = None
        au_s = sanity["au"] if sanity["au"] in ACCEL_UNITS or sanity["au"] == "counts" else None
        checks = SanityStream(axes=a_axes or AXES[:k], columns=tuple(acc), accel_unit=au_s,
                              gyro_unit=sanity["gu"], time_unit=sanity["tu"],
                              omega=g_cols is not None, stationary=False) \
            if _sanity_applies(acc, a_axes, k) else None
        ok_rows = 0
        for _, numbers, t in self._chunks("checks"):
            finite_t = np.isfinite(t)
            f_si, w_si = _si(self._signed(acc, numbers), self._signed(g_cols, numbers), au, gu,
                             prof, a_axes)
            st.push(np.where(finite_t, t, 0.0), f_si, w_si)
            if saturation:
                got = _saturation_counts(prof, f_si, w_si, a_axes)
                sat = got if sat is None else (sat[0] + got[0], None if got[1] is None else
                                               sat[1] + got[1], sat[2] + got[2])
            else:
                for c, clip in clips.items():
                    clip.push(numbers[signed_column(c, self.cols)[0]])
            if checks is not None:
                ok = finite_t & np.all(np.isfinite(f_si), axis=1)
                if w_si is not None:
                    ok &= np.all(np.isfinite(w_si), axis=1)
                ok_rows += int(ok.sum())
                checks.push(t[ok], f_si[ok], None if w_si is None else w_si[ok])
        st = st.result()
        sw = []
        if checks is not None and st.found and ok_rows >= 2:
            sw = checks.warnings(stationary=st)
            if not a_axes:
                sw = [w for w in sw if "z axis" not in w]
        return st, sat, None if saturation else {c: v.result() for c, v in clips.items()}, sw


# ---- GNSS and bags --------------------------------------------------------------------------

def _gnss_summary(rec, extra: dict) -> tuple[dict, list]:
    t = rec.time
    d = np.diff(t)
    dt = float(np.median(d)) if d.size else float("nan")
    gaps = int(np.count_nonzero(d > 1.5 * dt)) if d.size else 0
    start = _dt.datetime(1970, 1, 1, tzinfo=_dt.UTC) + _dt.timedelta(seconds=float(t[0]))
    q = {}
    if rec.quality is not None:
        vals, counts = np.unique(rec.quality, return_counts=True)
        q = {QUALITY_NAMES.get(int(v), str(int(v))): int(c)
             for v, c in zip(vals, counts, strict=True)}
    sd_median = None
    if rec.sd_pos is not None and np.isfinite(rec.sd_pos).any():
        with _quiet():   # an axis without any standard deviation is NaN (JSON: null)
            sd_median = [float(x) for x in np.nanmedian(rec.sd_pos, axis=0)]
    s = {"epochs": int(rec.m), "start_gpst": start.strftime("%Y-%m-%dT%H:%M:%S.%f")[:-3],
         "rate_hz": 1.0 / dt if dt > 0 else None, "dt_s": dt,
         "duration_s": float(t[-1] - t[0]), "gaps": gaps,
         "largest_gap_s": float(d.max()) if gaps else 0.0, "quality": q,
         "velocity": rec.v_n is not None,
         "sd_pos_median_m": sd_median, **extra}
    warnings = [f"{gaps} gap(s) in the GNSS epochs (largest {s['largest_gap_s']:.4g} s)"] \
        if gaps else []
    return s, warnings


def _is_gnss_table(name, names) -> bool:
    """A table in the layout of :func:`inscomp.io.read_gnss_csv` (lat_deg, lon_deg...)."""
    return _GNSS_REQUIRED <= set(table_columns(name, names=names))


def _inspect_bag(path: Path, topic):
    topics = bag_topics(path)
    s = {"topics": {t.topic: {"type": t.msgtype, "messages": t.count} for t in topics}}
    warnings = []
    for t in topics:
        if topic is not None and t.topic != topic:
            continue
        if t.msgtype == IMU_TYPE and t.count >= 2:
            rec = read_bag_imu(path, topic=t.topic)
            ts = summarize_time(rec.time)
            st = find_stationary(rec.time, rec.f_b, omega=rec.omega_ib_b)
            s["topics"][t.topic].update(
                rate_hz=ts.rate_hz, duration_s=ts.duration_s, non_monotonic=ts.non_monotonic,
                duplicates=ts.duplicates, gaps=ts.gaps, irregular_steps=ts.irregular,
                stationary_segments=int(len(st.segments)),
                gravity_m_s2=st.magnitude if st.found else None)
            if ts.non_monotonic == 0 and ts.duplicates == 0 and np.isfinite(rec.f_b).all():
                warnings += [f"{t.topic}: {w}" for w in
                             sanity_warnings(rec, accel_unit="m/s2", gyro_unit="rad/s",
                                             time_unit="s", stationary=st)]
        elif t.msgtype == NAVSATFIX_TYPE:
            try:
                g = read_bag_navsatfix(path, topic=t.topic)
            except InputError as exc:
                warnings.append(f"{t.topic}: {exc}")
                continue
            gs, gw = _gnss_summary(g, {})
            s["topics"][t.topic].update(gs)
            warnings += [f"{t.topic}: {w}" for w in gw]
    return s, warnings


def inspect_file(path, *, fmt: str = "auto", time_col: str | None = None, accel_cols=None,
                 gyro_cols=None, accel_unit: str | None = None, gyro_unit: str | None = None,
                 time_unit: str | None = None, names=None, profile=None,
                 topic: str | None = None, date=None, progress=None) -> Inspection:
    """Describe a file: what it holds and what looks wrong (see the module docstring).

    Parameters
    ----------
    path : str or Path
        IMU table, GNSS log or ROS bag.
    fmt : {"auto", "table", "rtklib", "pos", "nmea", "ubx", "rosbag"}
        Format (``"auto"``: :func:`inscomp.io.detect_format`; ``"rtklib"``, a raw RTKLIB
        IMU log, is inspected as a table).
    time_col, accel_cols, gyro_cols : optional
        Columns of a table, as for :func:`inscomp.io.read_imu` (guessed when omitted).
    accel_unit, gyro_unit, time_unit : str, optional
        Units of a table (guessed when omitted; the guesses are reported either way).
    names : sequence of str, optional
        Column names of a table without a header.
    profile : str or Path, optional
        Sensor profile: saturation is counted against its full scale.
    topic : str, optional
        Only this topic of a bag.
    date : str, optional
        UTC date of an NMEA log without RMC sentences.
    progress : callable, optional
        ``progress(passes, index, chunk)`` after each chunk of a large table read in chunks
        (``passes``: the names of the passes foreseen, which may grow; ``index``: the one
        running; ``chunk``: a :class:`inscomp.io.TableChunk`, its ``n`` and ``position``).

    Returns
    -------
    Inspection

    Raises
    ------
    InputError
        If the file cannot be read at all (missing, unreadable, not the format given).
    """
    if fmt not in FORMATS:
        raise InputError(f"Expected a format in {FORMATS}, got {shown(fmt)}")
    with reading(path, _WHAT):
        fmt, s, w = _inspect(path, Path(path), fmt=fmt, time_col=time_col,
                             accel_cols=accel_cols, gyro_cols=gyro_cols, accel_unit=accel_unit,
                             gyro_unit=gyro_unit, time_unit=time_unit, names=names,
                             profile=profile, topic=topic, date=date, progress=progress)
    return Inspection(path=str(path), format=fmt, summary=_jsonable(s), warnings=tuple(w))


def _inspect(name, path: Path, *, fmt, time_col, accel_cols, gyro_cols, accel_unit, gyro_unit,
             time_unit, names, profile, topic, date, progress=None):
    """:func:`inspect_file`'s work; ``name`` is the file as the user gave it (the readers
    called here name it so, once)."""
    if not path.exists():
        raise FileNotFoundError(str(path))
    if fmt == "auto":
        fmt = detect_format(name, what=_WHAT)
    if fmt == "rtklib":
        fmt = "table"   # a raw IMU log is a headerless table
    if fmt == "table" and _is_gnss_table(name, names):
        fmt = "gnss-table"
        s, w = _gnss_summary(read_gnss_csv(name), {})
    elif fmt == "table":
        s, w = _inspect_table(name, path, time_col=time_col, accel_cols=accel_cols,
                              gyro_cols=gyro_cols, accel_unit=accel_unit, gyro_unit=gyro_unit,
                              time_unit=time_unit, names=names, profile=profile,
                              progress=progress)
    elif fmt == "nmea":
        log = read_nmea_log(name, date=date, on_error="skip")
        s, w = _gnss_summary(log.record, {"notes": log.notes})
        if log.skipped_lines:
            w.append(f"{len(log.skipped_lines)} malformed line(s), the first line "
                     f"{log.skipped_lines[0]}")
    elif fmt == "ubx":
        log = read_ubx_log(name, on_error="skip")
        s, w = _gnss_summary(log.record, {"messages": log.messages, "notes": log.notes})
        if log.skipped:
            w.append(f"{len(log.skipped)} corrupt or truncated message(s), the first at byte "
                     f"{log.skipped[0]}")
    elif fmt == "pos":
        s, w = _gnss_summary(read_rtklib_pos(name), {})
    else:
        s, w = _inspect_bag(name, topic)
    return fmt, s, w


def _jsonable(v):
    if isinstance(v, dict):
        return {str(k): _jsonable(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_jsonable(x) for x in v]
    if isinstance(v, (np.integer,)):
        return int(v)
    if isinstance(v, (np.floating, float)):
        return float(v) if np.isfinite(v) else None
    if isinstance(v, np.bool_):
        return bool(v)
    return v
