"""Reading IMU tables and writing results.

Readers take a column mapping and the units of the file, convert to SI at the edge, keep the
time column exactly as the file gave it (so outputs can carry it back unchanged) and check
what they read: missing columns, text where numbers belong, ragged lines and empty files raise
:class:`~inscomp.errors.InputError` naming the column and the line. Policies on the time base
(gaps, jitter, order, duplicates), saturation and the unit and frame sanity checks are applied
afterwards by :func:`inscomp.validate.validate_record`; :func:`load_imu` does both steps.

Text tables
    CSV, TSV or any delimited text, plain or ``.gz``. The delimiter (``,`` ``;`` tab ``|``
    or white space) is the one that splits the first lines into the same number of fields.
    Lines starting with ``#`` before the first row are comments. A first row made only of
    numbers (or ISO date-times) means the file has no header: its columns are then called
    ``col1 .. colN`` (1-based field numbers, as ``cut -f`` counts) unless ``names=`` names
    them. A line with more fields than the header raises; a line with fewer reads its
    missing fields as NaN, which validation rejects (naming the column and the line),
    unless the short line leaves only unread columns empty, which raises at once.
    ``on_bad_line="skip"`` drops every line whose number of fields differs (a truncated first
    or last line of a logger) and says so in the notes.
Parquet
    ``.parquet`` / ``.pq``; numeric columns, and a time column of numbers, text or
    timestamps.
Units at the edge
    time in ``s``, ``ms``, ``us`` (``µs``), ``ns`` or ``iso`` (ISO 8601 date-times such as
    ``2025-08-28T10:00:00.123Z``, converted to UTC seconds since 1970; naive times are taken
    as UTC; a time column of ISO text is recognised whatever ``time_unit`` says);
    accelerations in ``m/s2``, ``g``, ``mg`` or raw ``counts`` (with a sensor profile, see
    :mod:`inscomp.adc`); angular rates in ``rad/s``, ``deg/s``, ``mdeg/s`` or ``counts``.

Writers never leave a half-written file: they write to a temporary name in the same folder
and rename it into place when complete.
"""

from __future__ import annotations

import gzip
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .errors import InputError
from .outputs import atomic_path, check_output_path
from .record import AXES, ImuRecord

__all__ = [
    "G0", "ACCEL_UNITS", "TIME_UNITS", "GYRO_UNITS", "TIME_FORMATS", "RAW_UNIT",
    "BAD_LINE_POLICIES", "TextLayout", "ImuFileRecord", "sniff_layout", "read_table",
    "read_imu", "load_imu", "imu_columns", "write_table", "atomic_path", "check_output_path",
    "parse_accel_cols",
    "parse_time",
]

#: Standard gravity [m/s^2] (CGPM 1901), used to convert accelerations given in g.
G0 = 9.80665
#: Accepted acceleration units and their factor to m/s^2 (``"counts"`` is handled apart).
ACCEL_UNITS = {"m/s2": 1.0, "m/s^2": 1.0, "g": G0, "mg": G0 * 1e-3}
#: Accepted time units and their factor to s (``"iso"`` date-times are handled apart).
TIME_UNITS = {"s": 1.0, "ms": 1e-3, "us": 1e-6, "\u00b5s": 1e-6, "ns": 1e-9}
#: Accepted angular-rate units and their factor to rad/s (``"counts"`` is handled apart).
GYRO_UNITS = {"rad/s": 1.0, "deg/s": np.pi / 180.0, "mdeg/s": np.pi / 180.0e3}
#: Time "units" that are formats: ISO 8601 date-times.
TIME_FORMATS = ("iso",)
#: The unit of raw converter readings, converted through a sensor profile.
RAW_UNIT = "counts"
#: What a reader does with a line whose number of fields differs from the header's.
BAD_LINE_POLICIES = ("error", "skip")

_PARQUET = (".parquet", ".pq")
_DELIMITERS = (",", ";", "\t", "|")
_WS = r"\s+"
_SNIFF_LINES = 64
_ISO_RE = re.compile(r"^\s*\"?\d{4}-\d{2}-\d{2}[T ]\d{2}:\d{2}")
_CHUNK_BYTES = 1 << 26


def _suffixes(path: Path) -> str:
    name = path.name.lower()
    return name[:-3] if name.endswith(".gz") else name


def _is_gz(path: Path) -> bool:
    return path.name.lower().endswith(".gz")


def _open_text(path: Path):
    if _is_gz(path):
        return gzip.open(path, "rt", encoding="utf-8", errors="replace", newline="")
    return open(path, "r", encoding="utf-8", errors="replace", newline="")


def _open_binary(path: Path):
    return gzip.open(path, "rb") if _is_gz(path) else open(path, "rb")


def _split(text: str, sep: str) -> list[str]:
    fields = text.split() if sep == _WS else text.split(sep)
    return [f.strip().strip('"') for f in fields]


def _is_value(field_: str) -> bool:
    """A field that reads as data (a number or an ISO date-time), not as a column name."""
    try:
        float(field_)
        return True
    except ValueError:
        return bool(_ISO_RE.match(field_))


def _sniff_delimiter(lines: Sequence[str]) -> str:
    """The delimiter that splits the lines into the same number (> 1) of fields.

    Candidates are tried in the order ``, ; tab |``; the one whose commonest field count
    covers most lines wins; white space when none splits the first line.
    """
    best, best_share = None, 0.0
    for d in _DELIMITERS:
        counts = [ln.count(d) for ln in lines]
        if counts[0] == 0:
            continue
        values, freq = np.unique(counts, return_counts=True)
        share = freq.max() / len(counts)
        if values[np.argmax(freq)] > 0 and share > best_share + 1e-9:
            best, best_share = d, share
    if best is not None:
        return best
    return _WS if len(lines[0].split()) > 1 else ","


@dataclass(frozen=True)
class TextLayout:
    """How a delimited text file is laid out (see :func:`sniff_layout`).

    Attributes
    ----------
    delimiter : str
        ``","``, ``";"``, ``"\\t"``, ``"|"`` or ``r"\\s+"`` (white space).
    has_header : bool
        Whether the first row names the columns.
    names : tuple of str
        Column names: the header's, the ones given, or ``col1 .. colN``.
    header_line : int
        1-based line of the header (0: none).
    first_line : int
        1-based line of the first data row.
    n_fields : int
        Fields per row.
    """

    delimiter: str
    has_header: bool
    names: tuple
    header_line: int
    first_line: int
    n_fields: int


def sniff_layout(path, *, names: Sequence[str] | None = None, header: str | bool = "auto",
                 delimiter: str | None = None) -> TextLayout:
    """Find the delimiter, the header and the column names of a text table.

    Parameters
    ----------
    path : str or Path
        Text file, plain or ``.gz``.
    names : sequence of str, optional
        Column names for a file without a header (or to replace the header's names); as
        many as the file has fields.
    header : {"auto", True, False}
        ``"auto"``: the first row is a header unless all its fields are numbers or ISO
        date-times.
    delimiter : str, optional
        Force the delimiter (``"whitespace"`` or ``r"\\s+"`` for white space).

    Returns
    -------
    TextLayout

    Raises
    ------
    InputError
        If the file cannot be read, is empty, or ``names`` does not match the fields.
    """
    path = Path(path)
    if header not in ("auto", True, False):
        raise InputError(f"Expected header 'auto', True or False, got {header!r}")
    if delimiter in ("whitespace", "space", " "):
        delimiter = _WS
    lines, start = [], 0
    try:
        with _open_text(path) as fh:
            lineno = 0
            for line in fh:
                lineno += 1
                text = line.strip()
                if not start:
                    if not text or text.startswith("#"):
                        continue
                    start = lineno
                lines.append(line.rstrip("\r\n"))
                if len(lines) >= _SNIFF_LINES:
                    break
    except (OSError, EOFError, gzip.BadGzipFile) as exc:
        raise InputError(f"{path}: cannot read the file: {exc}") from None
    if not lines:
        raise InputError(f"{path}: expected a header line and data rows, got an empty file")
    sep = delimiter if delimiter is not None else _sniff_delimiter(lines)
    first = _split(lines[0].strip(), sep)
    if header == "auto":
        has_header = not all(_is_value(f) for f in first if f) or not any(first)
    else:
        has_header = bool(header)
    if has_header:
        n_fields = len(first)
        found = tuple(first)
    else:
        counts = [len(_split(ln.strip(), sep)) for ln in lines if ln.strip()]
        values, freq = np.unique(counts, return_counts=True)
        n_fields = int(values[np.argmax(freq)])
        found = tuple(f"col{i}" for i in range(1, n_fields + 1))
    if names is not None:
        names = tuple(str(n) for n in names)
        if len(names) != n_fields:
            raise InputError(f"{path}: expected {n_fields} column names for the {n_fields} fields "
                             f"of each row, got {len(names)} ({list(names)})")
        if len(set(names)) != len(names):
            raise InputError(f"{path}: expected distinct column names, got {list(names)}")
        found = names
    return TextLayout(delimiter=sep, has_header=has_header, names=found,
                      header_line=start if has_header else 0,
                      first_line=start + 1 if has_header else start, n_fields=n_fields)


def _field_counts(path: Path, layout: TextLayout) -> tuple[np.ndarray, np.ndarray]:
    """1-based line numbers and number of fields of every line from the first data row on.

    Vectorised over chunks of the raw bytes (no Python loop per line). Quoted delimiters
    are not understood (logs of numbers do not quote).
    """
    lines_out, counts_out = [], []
    base = 0  # lines before the current chunk
    skip = layout.first_line - 1

    def count(buf: bytes):
        nonlocal base
        a = np.frombuffer(buf, dtype=np.uint8)
        nl = np.flatnonzero(a == 10)
        lone_cr = np.flatnonzero(a[:-1] == 13)
        lone_cr = lone_cr[a[lone_cr + 1] != 10]
        if lone_cr.size:  # a CR alone ends a line too (as pandas and Python read it)
            nl = np.union1d(nl, lone_cr)
        starts = np.empty_like(nl)
        starts[0] = 0
        starts[1:] = nl[:-1] + 1
        ends = nl.copy()
        cr = (ends > starts) & (a[np.maximum(ends - 1, 0)] == 13)
        ends[cr] -= 1
        if layout.delimiter == _WS:
            sp = (a == 32) | (a == 9) | (a == 13) | (a == 10)
            tok = np.flatnonzero(~sp[1:] & sp[:-1]) + 1
            if a.size and not sp[0]:
                tok = np.concatenate(([0], tok))
            n = np.searchsorted(tok, ends, side="left") - np.searchsorted(tok, starts, side="left")
        else:
            d = np.flatnonzero(a == ord(layout.delimiter))
            # no delimiter sits on a newline or CR: count the delimiters up to each newline
            n = np.diff(np.concatenate(([0], np.searchsorted(d, nl)))) + 1
            n[ends == starts] = 0
        ln = base + 1 + np.arange(nl.size)
        keep = ln > skip
        lines_out.append(ln[keep])
        counts_out.append(n[keep])
        base += nl.size

    try:
        with _open_binary(path) as fh:
            carry = b""
            while True:
                chunk = fh.read(_CHUNK_BYTES)
                if not chunk:
                    break
                cut = chunk.rfind(b"\n")
                if cut < 0:
                    carry += chunk
                    continue
                head = chunk.find(b"\n")
                if carry:  # the line that spans the chunk boundary, counted on its own
                    count(carry + chunk[:head + 1])
                    view = memoryview(chunk)[head + 1:cut + 1]
                else:
                    view = memoryview(chunk)[:cut + 1]
                if len(view):
                    count(view)
                carry = chunk[cut + 1:]
            if carry.strip(b"\r\n"):
                count(carry + b"\n")
    except (OSError, EOFError, gzip.BadGzipFile) as exc:
        raise InputError(f"{path}: cannot read the file: {exc}") from None
    if not lines_out:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    return np.concatenate(lines_out), np.concatenate(counts_out)


def _bad_lines(path: Path, layout: TextLayout) -> tuple[np.ndarray, np.ndarray]:
    """Lines (1-based) whose number of fields differs from the layout's, and their counts."""
    ln, n = _field_counts(path, layout)
    bad = n != layout.n_fields
    # a last line holding nothing (a final newline, trailing blank lines) is not a row
    if bad.any():
        tail = n == 0
        last_real = np.flatnonzero(~tail)
        end = last_real[-1] + 1 if last_real.size else 0
        bad[end:] = False
    return ln[bad], n[bad]


def _kept_lines(first_line: int, skipped: np.ndarray, n_rows: int) -> np.ndarray:
    """File line of each of the ``n_rows`` rows read from ``first_line`` on, past ``skipped``."""
    total = n_rows + skipped.size
    keep = np.ones(total, bool)
    inside = skipped[(skipped >= first_line) & (skipped < first_line + total)]
    keep[inside - first_line] = False
    return (first_line + np.flatnonzero(keep))[:n_rows]


class _TailTracker:
    """A text handle that remembers the last character read (did the file end a line?)."""

    def __init__(self, fh):
        self.fh = fh
        self.last = ""

    def read(self, n=-1):
        data = self.fh.read(n)
        if data:
            self.last = data[-1:]
        return data

    def __iter__(self):
        return iter(self.fh)

    def readline(self):
        return self.fh.readline()

    def close(self):
        pass


def _parquet_table(path: Path, columns, text_columns):
    import pandas as pd
    import pyarrow.parquet as pq

    try:
        schema = pq.read_schema(path)
    except Exception as exc:  # pyarrow raises many types for a bad file
        raise InputError(f"{path}: not a readable Parquet file: {exc}") from None
    names = list(schema.names)
    want = list(columns) if columns is not None else names
    missing = [c for c in want if c not in names]
    if missing:
        raise InputError(f"{path}: expected column(s) {missing}, got columns {names}",
                         column=missing[0])
    try:
        df = pq.read_table(path, columns=want).to_pandas()
    except Exception as exc:
        raise InputError(f"{path}: not a readable Parquet file: {exc}") from None
    if len(df) == 0:
        raise InputError(f"{path}: expected data rows, got an empty table")
    for c in want:
        if c in text_columns:
            if pd.api.types.is_datetime64_any_dtype(df[c].dtype):
                ts = df[c]
                if getattr(ts.dt, "tz", None) is None:
                    ts = ts.dt.tz_localize("UTC")
                df[c] = ts.dt.strftime("%Y-%m-%dT%H:%M:%S.%fZ")
            else:
                df[c] = df[c].astype(str)
        elif not np.issubdtype(df[c].dtype, np.number):
            raise InputError(f"{path}: column '{c}': expected numbers, got {df[c].dtype}",
                             column=c)
        else:
            df[c] = df[c].astype(np.float64)
    df.attrs["first_line"] = 0
    df.attrs["skipped_lines"] = np.zeros(0, np.int64)
    df.attrs["lines"] = None
    df.attrs["n_fields"] = len(names)
    return df


def read_table(path, *, columns: Sequence[str] | None = None, text_columns: Sequence[str] = (),
               names: Sequence[str] | None = None, header: str | bool = "auto",
               delimiter: str | None = None, on_bad_line: str = "error"):
    """Read a CSV (plain or .gz, delimiter and header detected) or Parquet table.

    Parameters
    ----------
    path : str or Path
        The file.
    columns : sequence of str, optional
        Columns to read (all when omitted). Missing ones raise.
    text_columns : sequence of str
        Columns to keep as the file's text, unconverted (e.g. a time column to be written
        back unchanged).
    names : sequence of str, optional
        Column names of a file without a header (default ``col1 .. colN``); see
        :func:`sniff_layout`.
    header : {"auto", True, False}
        Whether the first row is a header (``"auto"``: unless it holds only numbers).
    delimiter : str, optional
        Force the delimiter (default: detected).
    on_bad_line : {"error", "skip"}
        A line whose number of fields differs from the header's: ``"error"`` (see the
        module docstring), or ``"skip"``: drop it; ``df.attrs["skipped_lines"]`` lists them.

    Returns
    -------
    pandas.DataFrame
        Numeric columns as float64, ``text_columns`` as str. ``df.attrs["first_line"]`` is
        the file line of the first data row (0 for Parquet); ``df.attrs["lines"]`` the line
        of each row when skipped lines interrupt the rows (else None);
        ``df.attrs["skipped_lines"]`` the dropped lines.

    Raises
    ------
    InputError
        Missing file, empty file, missing columns, ragged lines, or text in a numeric column
        (naming the column, line and value).
    """
    import pandas as pd

    if on_bad_line not in BAD_LINE_POLICIES:
        raise InputError(f"Expected on_bad_line in {BAD_LINE_POLICIES}, got {on_bad_line!r}")
    path = Path(path)
    if not path.exists():
        raise InputError(f"{path}: no such file")
    if path.is_dir():
        raise InputError(f"{path}: is a folder; expected a file")
    if path.suffix.lower() in _PARQUET:
        return _parquet_table(path, columns, text_columns)

    layout = sniff_layout(path, names=names, header=header, delimiter=delimiter)
    all_names = list(layout.names)
    want = list(columns) if columns is not None else all_names
    missing = [c for c in want if c not in all_names]
    if missing:
        raise InputError(f"{path}: expected column(s) {missing}, got columns {all_names}",
                         column=missing[0])
    skipped = np.zeros(0, np.int64)
    if on_bad_line == "skip":
        skipped, _ = _bad_lines(path, layout)
    first = layout.first_line
    # all columns are parsed (not usecols) so that a line with extra fields is an error
    dtype = {c: (str if c in text_columns else np.float64) for c in want}
    skip_before = (layout.header_line or layout.first_line) - 1
    if skipped.size:
        skiprows = set(range(skip_before)) | set((skipped - 1).tolist())
    else:
        skiprows = skip_before
    kw = dict(sep=layout.delimiter, header=0 if layout.has_header else None,
              names=all_names if (names is not None or not layout.has_header) else None,
              skiprows=skiprows, index_col=False, comment=None, skip_blank_lines=False,
              engine="c")
    if kw["names"] is None:
        del kw["names"]

    tail = {"last": ""}

    def _read(dt):
        with _open_text(path) as fh:
            tracked = _TailTracker(fh)
            out = pd.read_csv(tracked, dtype=dt, **kw)
            tail["last"] = tracked.last
            return out

    def _line(i: int) -> int:
        if skipped.size:
            return int(_kept_lines(layout.first_line, skipped, i + 1)[i])
        return layout.first_line + i

    try:
        full = _read(dtype)
    except pd.errors.ParserError as exc:
        bad, got = _bad_lines(path, layout)
        long_ = got > layout.n_fields
        if long_.any():
            i = int(np.argmax(long_))
            raise InputError(f"{path}: line {bad[i]}: expected {layout.n_fields} fields, got "
                             f"{got[i]}", row=int(bad[i])) from None
        raise InputError(f"{path}: cannot parse the file: {exc}") from None
    except (ValueError, TypeError):
        full = _read({c: str for c in want})
        for c in want:
            if c in text_columns:
                continue
            num = pd.to_numeric(full[c], errors="coerce")
            bad = num.isna() & full[c].notna()
            if bad.any():
                i = int(np.argmax(bad.to_numpy()))
                ln = _line(i)
                raise InputError(
                    f"{path}: column '{c}': expected a number, got {full[c].iloc[i]!r} at line "
                    f"{ln}", column=c, row=ln) from None
        raise InputError(f"{path}: cannot convert the columns {want} to numbers") from None
    except (OSError, EOFError, gzip.BadGzipFile, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: cannot read the file: {exc}") from None
    if len(full) and full.iloc[-1].isna().all():
        # blank lines after the last row are not rows
        ln, got = _field_counts(path, layout)
        real = ln[got > 0]
        last_row_line = int(real[-1]) if real.size else 0
        keep_rows = len(full) - int(np.count_nonzero((ln > last_row_line) & ~np.isin(ln, skipped)))
        full = full.iloc[:max(keep_rows, 0)]
    if len(full) == 0:
        raise InputError(f"{path}: expected data rows after the header, got none")
    last = all_names[-1]
    if on_bad_line == "error" and last not in want and len(all_names) > 1 \
            and full[last].isna().to_numpy().any():
        # a short line that leaves only unread columns empty would pass unseen: refuse it
        bad, got = _bad_lines(path, layout)
        short = got < layout.n_fields
        if short.any():
            i = int(np.argmax(short))
            raise InputError(f"{path}: line {bad[i]}: expected {layout.n_fields} fields, got "
                             f"{got[i]} (a truncated line? on_bad_line='skip' drops such lines)",
                             row=int(bad[i]))
    df = full[want]
    for c in text_columns:
        if c in df:
            empty = df[c].isna().to_numpy()
            if empty.any():
                i = int(np.argmax(empty))
                ln = _line(i)
                raise InputError(f"{path}: column '{c}': expected a value, got an empty field "
                                 f"at line {ln}", column=c, row=ln)
    lines = None
    if skipped.size:
        lines = _kept_lines(layout.first_line, skipped, len(df))
        first = int(lines[0])
        if lines[-1] - lines[0] == len(df) - 1:
            lines = None  # skipped lines only before or after the rows: still contiguous
    df.attrs["ends_with_newline"] = tail["last"] in ("\n", "\r")
    df.attrs["first_line"] = first
    df.attrs["skipped_lines"] = skipped
    df.attrs["lines"] = lines
    df.attrs["n_fields"] = layout.n_fields
    df.attrs["layout"] = layout
    return df


def parse_time(raw, unit: str = "s", *, column: str = "time", first_line: int = 0,
               lines: np.ndarray | None = None, source: str = "") -> np.ndarray:
    """Convert a time column to seconds.

    Parameters
    ----------
    raw : (n,) array_like
        The column as read: numbers, or text (numbers or ISO 8601 date-times).
    unit : {"s", "ms", "us", "µs", "ns", "iso"}
        Unit of numbers; ``"iso"`` for date-times. A column whose first value is an ISO
        date-time is read as date-times whatever ``unit`` says.
    column : str
        Column name, for messages.
    first_line : int
        File line of element 0 (0: report indices); ``lines`` overrides it.
    lines : (n,) ndarray of int, optional
        File line of each element.
    source : str
        File name, for messages.

    Returns
    -------
    (n,) ndarray of float64
        [s]; date-times as UTC seconds since 1970-01-01 (naive ones taken as UTC).

    Raises
    ------
    InputError
        Unknown unit, or the first value that is not a number (not a date-time), naming the
        column and the line.
    """
    import pandas as pd

    if unit not in TIME_UNITS and unit not in TIME_FORMATS:
        raise InputError(f"expected time_unit in {sorted(TIME_UNITS) + list(TIME_FORMATS)}, "
                         f"got {unit!r}")
    raw = np.asarray(raw)
    prefix = f"{source}: " if source else ""

    def place(i):
        ln = int(lines[i]) if lines is not None else (first_line + i if first_line else None)
        return (f"line {ln}" if ln is not None else f"index {i}"), (ln if ln is not None else i)

    text = raw.dtype.kind in "OUS"
    iso = unit == "iso"
    if text and not iso and raw.size:
        first_value = str(raw[0])
        iso = bool(_ISO_RE.match(first_value)) and not _is_value_number(first_value)
    if iso:
        series = pd.Series(raw.astype(str) if not text else raw, dtype=object)
        parsed = pd.to_datetime(series.str.strip().str.strip('"'), format="ISO8601", utc=True,
                                errors="coerce")
        bad = parsed.isna().to_numpy()
        if bad.any():
            i = int(np.argmax(bad))
            where, row = place(i)
            raise InputError(f"{prefix}column '{column}': expected an ISO 8601 date-time such as "
                             f"2025-08-28T10:00:00.123Z, got {raw[i]!r} at {where}",
                             column=column, row=row)
        ns = parsed.to_numpy(dtype="datetime64[ns]").astype(np.int64)
        return ns.astype(np.float64) * 1e-9
    try:
        t = raw.astype(np.float64)
    except (ValueError, TypeError):
        num = pd.to_numeric(pd.Series(raw), errors="coerce").to_numpy()
        i = int(np.argmax(np.isnan(num)))
        where, row = place(i)
        raise InputError(f"{prefix}column '{column}': expected a number, got {raw[i]!r} at "
                         f"{where}", column=column, row=row) from None
    factor = TIME_UNITS[unit]
    return t * factor if factor != 1.0 else t


def _is_value_number(text: str) -> bool:
    try:
        float(text)
        return True
    except ValueError:
        return False


@dataclass(frozen=True, eq=False)
class ImuFileRecord(ImuRecord):
    """An :class:`~inscomp.record.ImuRecord` read from a file, with what the reader knew.

    :func:`inscomp.validate.validate_record` uses these to word its notes and sanity
    warnings (the units the user declared, the time column's name, lines dropped) and, with
    a sensor profile, to check saturation.

    Parameters
    ----------
    accel_unit, gyro_unit, time_unit : str
        The units the file was read with (``gyro_unit`` None without gyro columns).
    time_col : str
        The time column's name in the file.
    gyro_columns : tuple of str
        The gyro columns' names in the file.
    read_notes : tuple of str
        What the reader repaired (e.g. dropped lines), in words.
    read_warnings : tuple of str
        What the reader saw but did not change (e.g. a last line without a line end,
        which may be truncated), in words.
    lines : (n,) ndarray of int, optional
        File line of each sample when dropped lines interrupt the rows (else the rows are
        contiguous from ``row_offset``).
    profile : SensorProfile, optional
        The sensor profile given to the reader.
    """

    accel_unit: str = "m/s2"
    gyro_unit: str | None = None
    time_unit: str = "s"
    time_col: str = "time"
    gyro_columns: tuple = ()
    read_notes: tuple = ()
    read_warnings: tuple = ()
    lines: np.ndarray | None = field(default=None, repr=False)
    profile: object = field(default=None, repr=False)

    def __post_init__(self):
        super().__post_init__()
        if self.lines is not None:
            lines = np.asarray(self.lines, dtype=np.int64)
            if lines.shape != (self.n,):
                raise InputError(f"Expected lines of shape ({self.n},), got shape {lines.shape}")
            object.__setattr__(self, "lines", lines)

    def where(self, i: int) -> str:
        """Describe sample ``i`` for a message: its file line (or index) and its time."""
        if self.lines is not None:
            return f"line {int(self.lines[i])} (t = {self.time[i]:.6g} s)"
        return super().where(i)


def _signed_column(name: str, available: Sequence[str]) -> tuple[str, float]:
    """``"-az"`` names column ``az`` negated (unless a column is literally called ``-az``)."""
    if name in available or not name.startswith("-") or name[1:] not in available:
        return name, 1.0
    return name[1:], -1.0


def _load_profile(profile):
    from .errors import ConfigError
    from .sensors import load_profile

    if profile is None:
        raise ConfigError("expected a sensor profile (profile=, CLI --profile) to convert raw "
                          "counts: a built-in name such as cxl10lp3 or a TOML file")
    return load_profile(profile)


def read_imu(path, *, time_col: str = "time", accel_cols=None, accel_unit: str = "m/s2",
             time_unit: str = "s", gyro_cols: Sequence[str] | None = None,
             gyro_unit: str = "rad/s", names: Sequence[str] | None = None,
             header: str | bool = "auto", delimiter: str | None = None,
             on_bad_line: str = "error", profile=None,
             time_offset_s: float = 0.0) -> ImuRecord:
    """Read an accelerometer (optionally gyro) table into an :class:`ImuRecord`.

    Parameters
    ----------
    path : str or Path
        CSV (``.csv``, ``.txt``, ``.tsv``, any delimiter, optionally ``.gz``) or Parquet file.
    time_col : str
        Name of the time column (``colN`` for field N of a file without a header).
    accel_cols : sequence of str or str, optional
        See :func:`parse_accel_cols`. A name written ``-NAME`` reads column NAME negated
        (e.g. ``z=-az`` for a z-up sensor), unless a column is literally called ``-NAME``.
    accel_unit : {"m/s2", "g", "mg", "counts"}
        Unit of the acceleration columns (converted to m/s^2 with g = 9.80665 m/s^2; raw
        ``counts`` through ``profile``).
    time_unit : {"s", "ms", "us", "µs", "ns", "iso"}
        Unit of the time column (converted to s); ISO date-times are recognised anyway.
    gyro_cols : sequence of 3 str, optional
        Angular-rate columns in x, y, z order (``-NAME`` negates).
    gyro_unit : {"rad/s", "deg/s", "mdeg/s", "counts"}
        Unit of the angular-rate columns.
    names : sequence of str, optional
        Column names of a file without a header (default ``col1 .. colN``).
    header : {"auto", True, False}
        Whether the first row is a header.
    delimiter : str, optional
        Force the delimiter.
    on_bad_line : {"error", "skip"}
        Lines with a wrong number of fields (see :func:`read_table`).
    profile : str or Path or SensorProfile, optional
        Sensor profile (:func:`inscomp.sensors.load_profile`): needed for ``counts``; kept
        on the record so that validation checks saturation against its full scale.
    time_offset_s : float
        Added to the time [s] (e.g. 18.0 to move UTC date-times onto GPS time).

    Returns
    -------
    ImuFileRecord
        An :class:`ImuRecord` with ``time_raw`` holding the time column as the file wrote
        it, and the units, notes and profile of the reading.

    Raises
    ------
    InputError
        On a bad file, unknown unit, missing column or non-numeric value. Time-base and
        finiteness checks are :func:`inscomp.validate.validate_record`'s.
    ConfigError
        ``counts`` without a usable profile.
    """
    if accel_unit not in ACCEL_UNITS and accel_unit != RAW_UNIT:
        raise InputError(f"expected accel_unit in {sorted(ACCEL_UNITS) + [RAW_UNIT]}, got "
                         f"{accel_unit!r}")
    if time_unit not in TIME_UNITS and time_unit not in TIME_FORMATS:
        raise InputError(f"expected time_unit in {sorted(TIME_UNITS) + list(TIME_FORMATS)}, "
                         f"got {time_unit!r}")
    if gyro_unit not in GYRO_UNITS and gyro_unit != RAW_UNIT:
        raise InputError(f"expected gyro_unit in {sorted(GYRO_UNITS) + [RAW_UNIT]}, got "
                         f"{gyro_unit!r}")
    if not np.isfinite(time_offset_s):
        raise InputError(f"expected a finite time_offset_s, got {time_offset_s!r}")
    prof = None
    if profile is not None or accel_unit == RAW_UNIT or \
            (gyro_cols is not None and gyro_unit == RAW_UNIT):
        prof = _load_profile(profile)
    path = Path(path)
    available = _columns_of(path, names=names, header=header, delimiter=delimiter)
    if time_col not in available:
        raise InputError(f"{path}: expected time column '{time_col}' (or --time-col), got "
                         f"columns {available}", column=time_col)
    mapping = parse_accel_cols(accel_cols, available)
    signs = {}
    for axis, name in list(mapping.items()):
        col, sign = _signed_column(name, available)
        if col not in available:
            raise InputError(f"{path}: expected acceleration column '{name}' for axis {axis}, "
                             f"got columns {available}", column=name)
        mapping[axis], signs[axis] = col, sign
    wanted = [time_col, *mapping.values()]
    gyro = None
    if gyro_cols is not None:
        gyro_cols = list(gyro_cols)
        if len(gyro_cols) == 1 and "," in gyro_cols[0]:
            gyro_cols = [g.strip() for g in gyro_cols[0].split(",")]
        if len(gyro_cols) != 3:
            raise InputError(f"expected 3 gyro columns, got {list(gyro_cols)}")
        gyro = [_signed_column(g, available) for g in gyro_cols]
        for (col, _), name in zip(gyro, gyro_cols):
            if col not in available:
                raise InputError(f"{path}: expected gyro column '{name}', got columns "
                                 f"{available}", column=name)
        wanted += [c for c, _ in gyro]
    seen = []
    wanted = [c for c in wanted if not (c in seen or seen.append(c))]
    df = read_table(path, columns=wanted, text_columns=[time_col], names=names, header=header,
                    delimiter=delimiter, on_bad_line=on_bad_line)
    first = df.attrs["first_line"]
    lines = df.attrs.get("lines")
    if len(df) < 2:
        raise InputError(f"{path}: expected at least 2 data rows, got {len(df)}", column=time_col)
    time_raw = df[time_col].to_numpy()
    time = parse_time(time_raw, time_unit, column=time_col, first_line=first, lines=lines,
                      source=str(path))
    if time_offset_s:
        time = time + float(time_offset_s)
    axes = tuple(mapping)
    f_b = np.empty((len(df), len(mapping)))
    for j, name in enumerate(mapping.values()):
        f_b[:, j] = df[name].to_numpy(np.float64)
    if accel_unit == RAW_UNIT:
        from .adc import counts_to_si

        f_b = counts_to_si(f_b, prof.accel, axes=axes)
    elif ACCEL_UNITS[accel_unit] != 1.0:
        f_b *= ACCEL_UNITS[accel_unit]
    for j, axis in enumerate(axes):
        if signs[axis] < 0:
            f_b[:, j] = -f_b[:, j]
    omega = None
    if gyro is not None:
        omega = np.stack([df[c].to_numpy(np.float64) for c, _ in gyro], axis=1)
        if gyro_unit == RAW_UNIT:
            from .adc import counts_to_si

            omega = counts_to_si(omega, prof.require_gyro(), axes=AXES)
        else:
            omega *= GYRO_UNITS[gyro_unit]
        omega *= np.array([s for _, s in gyro])
    notes = []
    skipped = df.attrs.get("skipped_lines")
    if skipped is not None and skipped.size:
        shown = ", ".join(map(str, skipped[:5])) + (", ..." if skipped.size > 5 else "")
        notes.append(f"skipped {skipped.size} line(s) of {path.name} without "
                     f"{df.attrs['n_fields']} fields (lines {shown})")
    warns = []
    last = (int(lines[-1]) if lines is not None else first + len(df) - 1) if first else None
    last_skipped = skipped is not None and skipped.size and last is not None and \
        int(skipped.max()) > last
    if df.attrs.get("ends_with_newline") is False and not last_skipped:
        warns.append(f"{path.name} does not end with a line end: its last line"
                     f"{f' (line {last})' if last else ''} may be truncated")
    return ImuFileRecord(time=time, f_b=f_b, axes=axes, omega_ib_b=omega,
                         columns=tuple(("-" if signs[a] < 0 else "") + c
                                       for a, c in mapping.items()),
                         row_offset=0 if lines is not None else first, time_raw=time_raw,
                         source=str(path), accel_unit=accel_unit,
                         gyro_unit=gyro_unit if gyro is not None else None,
                         time_unit=time_unit, time_col=time_col,
                         gyro_columns=tuple(gyro_cols) if gyro is not None else (),
                         read_notes=tuple(notes), read_warnings=tuple(warns), lines=lines,
                         profile=prof)


def load_imu(path, *, time_col: str = "time", accel_cols=None, accel_unit: str = "m/s2",
             time_unit: str = "s", gyro_cols: Sequence[str] | None = None,
             gyro_unit: str = "rad/s", names: Sequence[str] | None = None,
             header: str | bool = "auto", delimiter: str | None = None,
             on_bad_line: str = "error", profile=None, time_offset_s: float = 0.0,
             on_gap: str = "error", max_gap_factor: float = 1.5, jitter_rtol: float = 0.25,
             max_gap_s: float | None = None, on_unsorted: str = "error",
             on_duplicate: str = "error", on_jitter: str = "error",
             on_saturation: str = "flag", sanity: bool = True, on_repeat: str = "keep"):
    """Read (:func:`read_imu`) and validate (:func:`inscomp.validate.validate_record`).

    Parameters are those of the two functions, which see.

    Returns
    -------
    Validated
        With the reader's notes (dropped lines) first in ``notes``.

    Raises
    ------
    InputError
        Anything either step rejects.
    """
    from .validate import validate_record

    rec = read_imu(path, time_col=time_col, accel_cols=accel_cols, accel_unit=accel_unit,
                   time_unit=time_unit, gyro_cols=gyro_cols, gyro_unit=gyro_unit, names=names,
                   header=header, delimiter=delimiter, on_bad_line=on_bad_line, profile=profile,
                   time_offset_s=time_offset_s)
    return validate_record(rec, on_gap=on_gap, max_gap_factor=max_gap_factor,
                           jitter_rtol=jitter_rtol, max_gap_s=max_gap_s, on_unsorted=on_unsorted,
                           on_duplicate=on_duplicate, on_jitter=on_jitter,
                           on_saturation=on_saturation, sanity=sanity, on_repeat=on_repeat)


def imu_columns(record: ImuRecord, *, raw_time: bool = True) -> dict:
    """The columns of a record in inscomp's canonical layout, for :func:`write_table`.

    Parameters
    ----------
    record : ImuRecord
        The samples.
    raw_time : bool
        Write the file's own time text (``time_raw``) when the record has it, else the time
        in seconds.

    Returns
    -------
    dict
        ``time`` [s or the source's text], ``ax ay az`` [m/s^2] for the record's axes, and
        ``gx gy gz`` [rad/s] when it has angular rates.
    """
    cols = {"time": record.time_raw if (raw_time and record.time_raw is not None)
            else record.time}
    for j, a in enumerate(record.axes):
        cols[f"a{a}"] = record.f_b[:, j]
    if record.omega_ib_b is not None:
        for j, a in enumerate(AXES):
            cols[f"g{a}"] = record.omega_ib_b[:, j]
    return cols


def _columns_of(path: Path, *, names=None, header="auto", delimiter=None) -> list[str]:
    if not path.exists():
        raise InputError(f"{path}: no such file")
    if path.is_dir():
        raise InputError(f"{path}: is a folder; expected a file")
    if path.suffix.lower() in _PARQUET:
        import pyarrow.parquet as pq

        try:
            return list(pq.read_schema(path).names)
        except Exception as exc:
            raise InputError(f"{path}: not a readable Parquet file: {exc}") from None
    return list(sniff_layout(path, names=names, header=header, delimiter=delimiter).names)


def parse_accel_cols(spec: Sequence[str] | str | None, available: Sequence[str]) -> dict[str, str]:
    """Map body axes to column names.

    Parameters
    ----------
    spec : sequence of str or str, optional
        1 to 3 column names mapped to x, y, z in order, or items ``AXIS=NAME`` (``z=acc_up``).
        A single string may hold them comma separated. ``None``: whichever of ``ax, ay, az``
        are present. :func:`read_imu` reads a name written ``-NAME`` as column NAME
        negated.
    available : sequence of str
        The file's columns.

    Returns
    -------
    dict
        ``{axis: column}`` in x, y, z order.

    Raises
    ------
    InputError
        If the mapping is malformed or names no column.
    """
    if spec is None:
        found = {a: f"a{a}" for a in AXES if f"a{a}" in available}
        if not found:
            raise InputError(f"expected acceleration columns ax, ay and/or az (or --accel-cols), "
                             f"got columns {list(available)}", column="ax")
        return found
    items = [s.strip() for s in (spec.split(",") if isinstance(spec, str) else spec)]
    items = [s for part in items for s in part.split(",") if s.strip()]
    if not 1 <= len(items) <= 3:
        raise InputError(f"expected 1 to 3 acceleration columns, got {items}")
    mapping: dict[str, str] = {}
    for pos, item in enumerate(items):
        if "=" in item:
            axis, name = (s.strip() for s in item.split("=", 1))
            if axis not in AXES:
                raise InputError(f"expected an axis x, y or z before '=', got {item!r}")
        else:
            if any("=" in s for s in items):
                raise InputError(f"expected all items as AXIS=NAME or none, got {items}")
            axis, name = AXES[pos], item
        if axis in mapping:
            raise InputError(f"axis {axis} mapped twice in {items}")
        mapping[axis] = name
    return {a: mapping[a] for a in AXES if a in mapping}


def write_table(path, columns: Mapping[str, np.ndarray]) -> Path:
    """Write columns to CSV (``.csv``/``.csv.gz``) or Parquet, atomically.

    Parameters
    ----------
    path : str or Path
        Output file; the format follows the suffix.
    columns : mapping of str to (n,) ndarray
        Column name to values, in order. Floats are written with full (round-trip)
        precision; text columns (such as a ``time_raw``) are written verbatim.

    Returns
    -------
    Path
        The written file.
    """
    import pyarrow as pa

    path = Path(path)
    arrays, names = [], []
    for name, values in columns.items():
        values = np.asarray(values)
        if values.dtype == object:
            arrays.append(pa.array(values.astype(str)))
        else:
            arrays.append(pa.array(values))
        names.append(name)
    table = pa.Table.from_arrays(arrays, names=names)
    with atomic_path(path) as tmp:
        if path.suffix.lower() in _PARQUET:
            import pyarrow.parquet as pq

            pq.write_table(table, tmp)
        else:
            import pyarrow.csv as pacsv

            bad = [n for n in names if any(ch in n for ch in ',"\n')]
            if bad:
                raise InputError(f"expected column names without ',', '\"' or newlines, got {bad}")
            opts = pacsv.WriteOptions(include_header=False, quoting_style="none")
            header = (",".join(names) + "\n").encode()
            if path.name.lower().endswith(".gz"):
                with pa.CompressedOutputStream(str(tmp), "gzip") as out:
                    out.write(header)
                    pacsv.write_csv(table, out, write_options=opts)
            else:
                with pa.OSFile(str(tmp), "wb") as out:
                    out.write(header)
                    pacsv.write_csv(table, out, write_options=opts)
    return path
