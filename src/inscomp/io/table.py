"""Delimited text and Parquet tables: layout detection, reading, time columns, writing.

:func:`read_table` reads a table into a pandas DataFrame (:func:`read_table_contents` also
returns what the reader found besides the columns), :func:`sniff_layout` finds how a text
table is laid out, :func:`parse_time` converts a time column to seconds and
:func:`write_table` writes columns to CSV or Parquet. The IMU reader on top of these is
:func:`inscomp.io.read_imu`. Readers check what they read: missing or duplicate columns,
text where numbers belong, ragged lines and empty files raise
:class:`~inscomp.errors.InputError` naming the file, the column and the line. Every error
of a public reader names the file once; a damaged file (a truncated or corrupt ``.gz``,
binary data, an unreadable Parquet file) is one :class:`InputError`, never a traceback.

Text tables
    CSV, TSV or any delimited text, plain or ``.gz``, UTF-8 with or without a byte-order
    mark. The delimiter (``,`` ``;`` tab ``|`` or white space) is the one that splits the
    first lines into the same number of fields; spaces after a delimiter are ignored
    (``time, ax, ay``). Lines starting with ``#`` before the first row are comments. A header
    may quote its names (``"Time [s]","ACC, heave [m/s2]"``); two columns of one name are
    refused. A delimiter at the end of every line (an empty last field) is not a column. A
    first row made only of numbers (or ISO date-times) means the file has no header: its
    columns are then called ``col1 .. colN`` (1-based field numbers, as ``cut -f`` counts)
    unless ``names=`` names them. A line with more fields than the header raises; a line
    with fewer reads its missing fields as NaN, which validation rejects (naming the column
    and the line), unless the short line leaves only unread columns empty, which raises at
    once. ``on_bad_line="skip"`` drops every line whose number of fields differs (a truncated
    first or last line of a logger) and says so in the notes. A file whose first MiB is
    binary data (NUL and other control bytes, bytes that are not UTF-8) is refused.
Parquet
    ``.parquet`` / ``.pq``. Number columns (integers, floats, decimals, dictionary-encoded
    numbers; a null reads as NaN, which validation rejects naming the column and the row);
    a time column of numbers, text or timestamps. Text, booleans, dates or nested values
    where numbers belong are refused naming the column and its Parquet type: numbers stored
    as text are not guessed at.
Time
    Made UTC at the edge: seconds since 1970-01-01 UTC for date-times. ISO 8601 text with an
    offset (``+02:00``, ``Z``) and Parquet timestamps with a time zone (any zone, any unit
    s/ms/us/ns) give their true instant. Date-times without a zone (naive) are taken as UTC,
    and a note says so. A time column kept for outputs (``text_columns``) holds: a text
    column as its text; a naive Parquet timestamp as numpy ``datetime64`` of its unit
    (written back as the same Parquet type); a zone-aware Parquet timestamp as ISO 8601 text
    in the zone's wall clock with its UTC offset (``2025-06-01T12:00:00.010+02:00``), so that
    whatever :func:`write_table` writes denotes the same instants.

Writers never leave a half-written file: they write to a temporary name in the same folder
and rename it into place when complete.
"""

from __future__ import annotations

import csv
import os
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from inscomp.errors import InputError, about_file, shown
from inscomp.io._files import is_gz, is_parquet, open_binary, open_text, parser_message, reading
from inscomp.outputs import atomic_path
from inscomp.units import TIME_FORMATS, TIME_UNITS

__all__ = ["BAD_LINE_POLICIES", "TextLayout", "TableContents", "sniff_layout", "read_table",
           "read_table_contents", "table_columns", "column_kinds", "write_table", "TableWriter",
           "parse_time", "parse_time_and_note", "listed_columns"]

#: What a reader does with a line whose number of fields differs from the header's.
BAD_LINE_POLICIES = ("error", "skip")

_DELIMITERS = (",", ";", "\t", "|")
_WS = r"\s+"
_SNIFF_LINES = 64
_SNIFF_BYTES = 1 << 20
_ISO_RE = re.compile(r"^\s*\"?\d{4}-\d{2}-\d{2}[T ]\d{2}:\d{2}")
_ZONE_RE = re.compile(r"(Z|[+-]\d{2}(:?\d{2})?)\"?\s*$", re.I)
_LINE_END = re.compile(r"\r\n|\r|\n")
_CHUNK_BYTES = 1 << 26
#: name of the empty fields after the last column of a line that ends with a delimiter
_TRAILING = "\x00trailing-field-"
_WHAT = "a CSV or Parquet table"
_UNIT_DIVISOR = {"s": 1, "ms": 1_000, "us": 1_000_000, "ns": 1_000_000_000}


def _split(text: str, sep: str) -> list[str]:
    """The fields of one line: quotes understood (a quoted name may hold the delimiter),
    spaces around fields dropped."""
    if sep == _WS:
        return [f.strip('"') for f in text.split()]
    try:
        fields = next(csv.reader([text], delimiter=sep, quotechar='"', skipinitialspace=True))
    except (csv.Error, StopIteration):
        fields = text.split(sep)
    return [f.strip().strip('"').strip() for f in fields] if fields else [""]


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
        Fields per row, counting the empty ``trailing`` ones.
    trailing : int
        Empty fields after the last column on every row (lines that end with a delimiter);
        they are no column.
    """

    delimiter: str
    has_header: bool
    names: tuple
    header_line: int
    first_line: int
    n_fields: int
    trailing: int = 0

    @property
    def fields(self) -> list:
        """Names of all ``n_fields`` fields: the columns, then the trailing empty ones."""
        return list(self.names) + [f"{_TRAILING}{i}" for i in range(self.trailing)]


def _head(path: Path) -> tuple[list[str], bool]:
    """The lines of the first MiB of a text file, and whether that is the whole file.

    Reading a small ``.gz`` to its end checks its integrity (a truncated one raises).

    Raises
    ------
    InputError
        Binary data: more than 5 % of the characters are NUL or other control bytes, or
        bytes that are not UTF-8.
    """
    with open_binary(path) as fh:
        data = fh.read(_SNIFF_BYTES)
        whole = len(data) < _SNIFF_BYTES
    if data.startswith(b"\xef\xbb\xbf"):
        data = data[3:]
    text = data.decode("utf-8", errors="replace")
    if text:
        # a few odd bytes are a damaged field, reported by column and line when read;
        # many are binary data
        sample = text[:65536]
        codes = np.frombuffer(sample.encode("utf-8", errors="replace"), np.uint8)
        control = (codes < 32) & (codes != 9) & (codes != 10) & (codes != 12) & (codes != 13)
        odd = int(np.count_nonzero(control)) + sample.count("\ufffd")
        if odd > max(8, 0.05 * len(sample)):
            nul = data.find(b"\x00")
            line = data.count(b"\n", 0, nul) + 1
            where = f"; NUL bytes from byte {nul}, line {line}" if nul >= 0 else ""
            raise InputError(f"expected {_WHAT}, got binary data or a damaged file "
                             f"({100 * odd / len(sample):.0f} % of its first {len(sample)} "
                             f"characters are not text{where})")
    lines = _LINE_END.split(text)
    if not whole and len(lines) > 1:
        lines = lines[:-1]  # cut inside a line
    elif lines and lines[-1] == "":
        lines = lines[:-1]  # the final line end
    return lines, whole


def sniff_layout(path, *, names: Sequence[str] | None = None, header: str | bool = "auto",
                 delimiter: str | None = None) -> TextLayout:
    """Find the delimiter, the header and the column names of a text table.

    Only the first MiB of the file is read (a small ``.gz`` to its end, which checks it).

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
        Naming the file: it cannot be read, is empty, binary, damaged, holds a header only,
        names one column twice, or ``names`` does not match the fields.
    """
    with about_file(path, _WHAT):
        return _sniff_layout(Path(path), names=names, header=header, delimiter=delimiter)


def _sniff_layout(path: Path, *, names=None, header="auto", delimiter=None) -> TextLayout:
    if header not in ("auto", True, False):
        raise InputError(f"Expected header 'auto', True or False, got {shown(header)}")
    if delimiter in ("whitespace", "space", " "):
        delimiter = _WS
    if delimiter is not None and delimiter != _WS and (len(delimiter) != 1 or delimiter in '"\r\n'):
        raise InputError(f"Expected a delimiter of one character (or 'whitespace'), got "
                         f"{shown(delimiter)}")
    head, whole = _head(path)
    lines, start = [], 0
    for lineno, line in enumerate(head, start=1):
        text = line.strip()
        if not start:
            if not text or text.startswith("#"):
                continue
            start = lineno
        lines.append(line)
        if len(lines) >= _SNIFF_LINES:
            break
    if not lines:
        what = "an empty file" if not any(ln.strip() for ln in head) else \
            "only comment lines"
        raise InputError(f"expected a header line and data rows, got {what}")
    sep = delimiter if delimiter is not None else _sniff_delimiter(lines)
    first = _split(lines[0].strip(), sep)
    if header == "auto":
        has_header = not all(_is_value(f) for f in first if f) or not any(first)
    else:
        has_header = bool(header)
    data = [_split(ln.strip(), sep) for ln in lines[1 if has_header else 0:] if ln.strip()]
    if has_header and not data and whole:
        raise InputError("expected data rows after the header, got none")
    trailing = 0
    if has_header:
        k = len(first)
        # empty names at the end, where the rows are empty too (a value there then raises):
        # lines ending with a delimiter. Where most rows hold values, it is an unnamed column.
        def empty_there(j):
            return sum(len(r) <= j or r[j] == "" for r in data) >= 0.9 * len(data)

        while trailing < k - 1 and first[k - 1 - trailing] == "" and \
                empty_there(k - 1 - trailing):
            trailing += 1
        found = [f if f else f"col{i}" for i, f in enumerate(first[:k - trailing], start=1)]
        n_named = len(found)
        if trailing and data and all(len(r) == n_named for r in data):
            trailing = 0  # only the header ends with a delimiter
        if trailing == 0 and data and all(len(r) == n_named + 1 and r[-1] == "" for r in data):
            trailing = 1  # the rows end with a delimiter, the header does not
    else:
        counts = [len(r) for r in data]
        values, freq = np.unique(counts, return_counts=True)
        n_all = int(values[np.argmax(freq)])
        full = [r for r in data if len(r) == n_all]
        while n_all - trailing > 1 and all(r[n_all - trailing - 1] == "" for r in full):
            trailing += 1
        n_named = n_all - trailing
        found = [f"col{i}" for i in range(1, n_named + 1)]
    if names is not None:
        names = [str(n) for n in names]
        if len(names) != n_named:
            raise InputError(f"expected {n_named} column names for the {n_named} fields of each "
                             f"row, got {len(names)} ({', '.join(map(shown, names))})")
        found = names
    _check_distinct(found, "given names" if names is not None else "header")
    return TextLayout(delimiter=sep, has_header=has_header, names=tuple(found),
                      header_line=start if has_header else 0,
                      first_line=start + 1 if has_header else start,
                      n_fields=n_named + trailing, trailing=trailing)


def _check_distinct(names: Sequence[str], where: str) -> None:
    """Refuse a column name that appears twice, naming both fields (1-based)."""
    seen: dict = {}
    for i, name in enumerate(names, start=1):
        if name in seen:
            raise InputError(f"column {shown(name)} appears twice (fields {seen[name]} and {i}) "
                             f"in the {where}; expected distinct column names: rename one, or "
                             f"give names for all columns (names=, CLI --columns)", column=name)
        seen[name] = i


def _field_counts(path: Path,
                  layout: TextLayout) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """1-based line numbers and number of fields of every line from the first data row on,
    and which lines are damaged: cut out of a longer line by a CR alone, or opening a quote
    they never close (see :func:`_field_count_blocks`)."""
    lines_out, counts_out, cut_out = [], [], []
    for ln, n, cut in _field_count_blocks(path, layout):
        lines_out.append(ln)
        counts_out.append(n)
        cut_out.append(cut)
    if not lines_out:
        return np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros(0, bool)
    return np.concatenate(lines_out), np.concatenate(counts_out), np.concatenate(cut_out)


def _field_count_blocks(path: Path, layout: TextLayout):
    """:func:`_field_counts` block by block: ``(lines, fields, damaged)`` arrays per block of
    the raw bytes, in file order.

    Vectorised over chunks of the raw bytes (no Python loop per line). Quoted delimiters
    are not understood (logs of numbers do not quote). A CR alone ends a line, as pandas
    and Python read it; in a file whose lines end with LF it is damage inside a line (a
    byte dropped into a number), so both pieces of that line are marked as cut. A line with
    an odd number of ``"`` would make the parser read the following lines into one field,
    so it is marked too.
    """
    base = 0  # lines before the current chunk
    skip = layout.first_line - 1

    def count(buf: bytes, lf: bool):
        nonlocal base
        a = np.frombuffer(buf, dtype=np.uint8)
        nl = np.flatnonzero(a == 10)
        lone_cr = np.flatnonzero(a[:-1] == 13)
        lone_cr = lone_cr[a[lone_cr + 1] != 10]
        cut = np.zeros(nl.size + lone_cr.size, bool)
        if lone_cr.size:  # a CR alone ends a line too (as pandas and Python read it)
            nl = np.union1d(nl, lone_cr)
            if lf:        # ... but in a file of LF lines it cuts a line in two
                at = np.flatnonzero(np.isin(nl, lone_cr))
                cut[at] = True
                cut[np.minimum(at + 1, nl.size - 1)] = True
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
        # a line with an odd number of quotes opens a quoted field it never closes: the
        # parser would read the lines after it into that field, so it is damaged
        q = np.flatnonzero(a == 34)
        if q.size:
            odd = np.diff(np.concatenate(([0], np.searchsorted(q, nl)))) % 2 == 1
            cut |= odd
        ln = base + 1 + np.arange(nl.size)
        keep = ln > skip
        base += nl.size
        return ln[keep], n[keep], cut[keep]

    with open_binary(path) as fh:
        carry = b""
        lf = False  # whether the file's lines end with LF
        while True:
            chunk = fh.read(_CHUNK_BYTES)
            if not chunk:
                break
            end = chunk.rfind(b"\n")
            if end < 0:
                carry += chunk
                continue
            lf = True
            head = chunk.find(b"\n")
            if carry:  # the line that spans the chunk boundary, counted on its own
                yield count(carry + chunk[:head + 1], lf)
                view = memoryview(chunk)[head + 1:end + 1]
            else:
                view = memoryview(chunk)[:end + 1]
            if len(view):
                yield count(view, lf)
            carry = chunk[end + 1:]
        if carry.strip(b"\r\n"):
            yield count(carry + b"\n", lf)


def _bad_lines(path: Path, layout: TextLayout) -> tuple[np.ndarray, np.ndarray]:
    """Lines (1-based) whose number of fields differs from the layout's, or that a CR
    alone cut out of a longer line (see :func:`_field_counts`), and their field counts.

    Only the bad lines are kept while the file is counted, so the memory is theirs."""
    bad_ln, bad_n = [], []
    last_real = 0   # the last line holding anything
    for ln, n, cut in _field_count_blocks(path, layout):
        real = np.flatnonzero(n != 0)
        if real.size:
            last_real = int(ln[real[-1]])
        bad = (n != layout.n_fields) | cut
        if bad.any():
            bad_ln.append(ln[bad])
            bad_n.append(n[bad])
    if not bad_ln:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    ln, n = np.concatenate(bad_ln), np.concatenate(bad_n)
    # a last line holding nothing (a final newline, trailing blank lines) is not a row
    keep = ln <= last_real
    return ln[keep], n[keep]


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


class _DropLines:
    """A text handle that leaves out the given (1-based) lines, before any parser sees them.

    Lines the policy skips are dropped here rather than by the parser's ``skiprows``: the
    parser still tokenises a skipped row, so a quote it opens would swallow the lines after
    it. Used only when there are lines to skip (a Python loop over lines, not the fast path).
    """

    def __init__(self, fh, drop):
        self.fh = fh
        self.drop = set(int(x) for x in drop)
        self.line = 0
        self.buf = ""

    def read(self, n=-1):
        while n < 0 or len(self.buf) < n:
            text = self.fh.readline()
            if not text:
                break
            self.line += 1
            if self.line not in self.drop:
                self.buf += text
        if n < 0:
            out, self.buf = self.buf, ""
        else:
            out, self.buf = self.buf[:n], self.buf[n:]
        return out

    def readline(self):
        while True:
            if "\n" in self.buf:
                i = self.buf.index("\n") + 1
                out, self.buf = self.buf[:i], self.buf[i:]
                return out
            text = self.fh.readline()
            if not text:
                out, self.buf = self.buf, ""
                return out
            self.line += 1
            if self.line not in self.drop:
                self.buf += text

    def __iter__(self):
        return iter(self.readline, "")

    def close(self):
        pass


@dataclass
class TableContents:
    """A table as :func:`read_table_contents` read it: the columns, and what the reader
    found besides them (:func:`read_table` puts the small items in ``df.attrs``).

    Attributes
    ----------
    df : pandas.DataFrame
        The columns read (numbers as float64, ``text_columns`` as the file gave them).
    first_line : int
        File line of the first data row (0 for Parquet).
    lines : (n,) ndarray of int or None
        File line of each row when skipped lines interrupt the rows (else None).
    skipped : (k,) ndarray of int
        Lines dropped by ``on_bad_line="skip"``.
    n_fields : int
        Fields per row (text), or columns of the file (Parquet).
    layout : TextLayout or None
        The layout of a text table (None for Parquet).
    ends_with_newline : bool or None
        Whether a text table ends with a line end (None for Parquet).
    seconds : dict of str to (n,) ndarray
        Time columns already converted to UTC seconds [s] (Parquet timestamps).
    notes : dict of str to str
        A note per column (date-times without a zone taken as UTC).
    """

    df: object
    first_line: int = 0
    lines: np.ndarray | None = None
    skipped: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    n_fields: int = 0
    layout: TextLayout | None = None
    ends_with_newline: bool | None = None
    seconds: dict = field(default_factory=dict)
    notes: dict = field(default_factory=dict)


def _first_null(col) -> int:
    mask = col.is_null()
    return int(np.flatnonzero(mask.to_numpy(zero_copy_only=False))[0])


def _arrow_kind(t) -> str:
    """What an Arrow type holds, in words."""
    import pyarrow as pa

    if pa.types.is_string(t) or pa.types.is_large_string(t) or \
            getattr(pa.types, "is_string_view", lambda _: False)(t):
        return "text"
    if pa.types.is_boolean(t):
        return "booleans"
    if pa.types.is_timestamp(t) or pa.types.is_date(t):
        return "date-times"
    if pa.types.is_duration(t) or pa.types.is_time(t):
        return "durations or times of day"
    if pa.types.is_binary(t) or pa.types.is_large_binary(t) or pa.types.is_fixed_size_binary(t):
        return "binary values"
    if pa.types.is_nested(t):
        return "nested values"
    if pa.types.is_null(t):
        return "only nulls"
    return "values of another type"


def _decoded(col):
    """A dictionary-encoded column as its values; an extension type refused."""
    import pyarrow as pa

    t = col.type
    if pa.types.is_dictionary(t):
        col = col.cast(t.value_type)
    return col


def _arrow_numbers(col, name: str) -> np.ndarray:
    """A Parquet column of numbers as float64 (nulls as NaN)."""
    import pyarrow as pa

    t = col.type
    col = _decoded(col)
    v = col.type
    if isinstance(v, pa.ExtensionType):
        raise InputError(f"column {shown(name)}: expected numbers, got an extension type "
                         f"(Parquet type {t})", column=name)
    if not (pa.types.is_integer(v) or pa.types.is_floating(v) or pa.types.is_decimal(v)):
        raise InputError(f"column {shown(name)}: expected numbers, got {_arrow_kind(v)} (Parquet "
                         f"type {t})", column=name)
    return _to_numpy(col.cast(pa.float64(), safe=False)).astype(np.float64, copy=False)


def _to_numpy(col) -> np.ndarray:
    """An Arrow array or chunked array as numpy (nulls of floats as NaN).

    Numbers without nulls are viewed where they lie (read-only), floats with nulls filled
    with NaN first: pyarrow's general conversion would import pandas (a third of a second)
    for the same values."""
    import pyarrow as pa

    if isinstance(col, pa.ChunkedArray):
        col = col.chunk(0) if col.num_chunks == 1 else col.combine_chunks()
    t = col.type
    if col.null_count and pa.types.is_floating(t):
        col = col.fill_null(float("nan"))
    if not col.null_count and (pa.types.is_floating(t) or pa.types.is_integer(t)):
        kind = "f" if pa.types.is_floating(t) else \
            ("i" if pa.types.is_signed_integer(t) else "u")
        dtype = np.dtype(f"{kind}{t.bit_width // 8}")
        return np.frombuffer(col.buffers()[1], dtype, count=len(col),
                             offset=col.offset * dtype.itemsize)
    return np.asarray(col.to_numpy(zero_copy_only=False))


def _numbers_arrow(values: np.ndarray):
    """A numpy array of numbers (bool, int, float: NaN as a value) as an Arrow array of its
    type, sharing its memory where it is contiguous (``pa.array`` would import pandas)."""
    import pyarrow as pa

    values = np.ascontiguousarray(values)
    typ = pa.from_numpy_dtype(values.dtype)
    return pa.Array.from_buffers(typ, values.shape[0], [None, pa.py_buffer(values)])


def _arrow_time_array(col, name: str):
    """A Parquet time column as Arrow: (the values for outputs, UTC seconds [s] or None, note
    or None).

    The values for outputs: numbers and naive timestamps as they are (decimals as float64),
    dates as ``timestamp[s]``, text as ``string``, zone-aware timestamps as ISO 8601 text in
    the zone's wall clock with the UTC offset (:func:`_iso_with_offset`).
    """
    import pyarrow as pa

    t = col.type
    col = _decoded(col)
    v = col.type
    if col.null_count:
        i = _first_null(col)
        raise InputError(f"column {shown(name)}: expected a value, got an empty value (null) at "
                         f"index {i}", column=name, row=i)
    if pa.types.is_date(v):
        col = col.cast(pa.timestamp("s"))
        v = col.type
    if pa.types.is_timestamp(v):
        counts = _to_numpy(col.cast(pa.int64())).astype(np.int64, copy=False)
        seconds = counts / _UNIT_DIVISOR[v.unit]
        if v.tz is None:
            note = (f"column {shown(name)} holds date-times without a time zone (Parquet type "
                    f"{t}): taken as UTC")
            return col, seconds, note
        return _iso_with_offset(col, name), seconds, None
    if isinstance(v, pa.ExtensionType):
        raise InputError(f"column {shown(name)}: expected numbers, text or timestamps, got an "
                         f"extension type (Parquet type {t})", column=name)
    if pa.types.is_integer(v) or pa.types.is_floating(v):
        return col, None, None
    if pa.types.is_decimal(v):
        return col.cast(pa.float64(), safe=False), None, None
    if _arrow_kind(v) == "text":
        return col.cast(pa.string()), None, None
    raise InputError(f"column {shown(name)}: expected numbers, text or timestamps, got "
                     f"{_arrow_kind(v)} (Parquet type {t})", column=name)


def _arrow_time(col, name: str):
    """A Parquet time column as numpy: (raw values for outputs, UTC seconds or None, note or
    None): :func:`_arrow_time_array` with naive timestamps as ``datetime64`` of their unit
    and text as ``str`` objects."""
    import pyarrow as pa

    raw, seconds, note = _arrow_time_array(col, name)
    v = raw.type
    if pa.types.is_timestamp(v):
        counts = _to_numpy(raw.cast(pa.int64())).astype(np.int64, copy=False)
        return counts.view(f"datetime64[{v.unit}]"), seconds, note
    if pa.types.is_string(v):
        return np.asarray(_to_numpy(raw), dtype=object), seconds, note
    return _to_numpy(raw), seconds, note


def _iso_with_offset(col, name: str):
    """Zone-aware timestamps as ISO 8601 text (an Arrow ``string`` array) in the zone's wall
    clock with the UTC offset (``Z`` for UTC), at the precision of their unit: the same
    instants, readable anywhere."""
    import pyarrow as pa
    import pyarrow.compute as pc

    v = col.type
    try:
        wall = pc.local_timestamp(col)
    except pa.ArrowException:
        raise InputError(f"column {shown(name)}: unknown time zone {shown(v.tz)} (Parquet type "
                         f"{v})", column=name) from None
    utc = col.cast(pa.timestamp(v.unit)).cast(pa.int64())
    offset_s = _to_numpy(pc.subtract(wall.cast(pa.int64()), utc)).astype(np.int64) \
        // _UNIT_DIVISOR[v.unit]
    uniq, inverse = np.unique(offset_s, return_inverse=True)
    utc_zone = v.tz.upper() in ("UTC", "Z", "ETC/UTC", "GMT", "+00:00")

    def text(s: int) -> str:
        if s == 0 and utc_zone:
            return "Z"
        sign = "-" if s < 0 else "+"
        hh, mm = divmod(abs(int(s)) // 60, 60)
        return f"{sign}{hh:02d}:{mm:02d}"

    suffix = pa.DictionaryArray.from_arrays(pa.array(inverse.astype(np.int32)),
                                            pa.array([text(s) for s in uniq]))
    stamp = pc.replace_substring(wall.cast(pa.string()), " ", "T", max_replacements=1)
    joined = pc.binary_join_element_wise(stamp, suffix.cast(pa.string()), "")
    if isinstance(joined, pa.ChunkedArray):
        joined = joined.combine_chunks()
    return joined


def _parquet_table(path: Path, columns, text_columns) -> TableContents:
    import pandas as pd
    import pyarrow.parquet as pq

    schema = pq.read_schema(path)
    names = list(schema.names)
    _check_distinct(names, "Parquet schema")
    want = list(columns) if columns is not None else names
    missing = [c for c in want if c not in names]
    if missing:
        raise InputError(f"expected column(s) {', '.join(map(shown, missing))}, got columns "
                         f"{', '.join(map(shown, names))}", column=missing[0])
    table = pq.read_table(path, columns=want)
    if table.num_rows == 0:
        raise InputError("expected data rows, got an empty table")
    out, seconds, notes = {}, {}, {}
    for c in want:
        col = table.column(c)
        if c in text_columns:
            out[c], sec, note = _arrow_time(col, c)
            if sec is not None:
                seconds[c] = sec
            if note:
                notes[c] = note
        else:
            out[c] = _arrow_numbers(col, c)
    df = pd.DataFrame({c: pd.Series(v, copy=False) for c, v in out.items()}, copy=False)
    return TableContents(df=df, first_line=0, lines=None, n_fields=len(names), seconds=seconds,
                         notes=notes)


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
        Columns to keep as the file gave them, unconverted (a time column to be written
        back): text as str; in Parquet, numbers as numbers, naive timestamps as
        ``datetime64`` and zone-aware ones as ISO 8601 text with their UTC offset.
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
        Numeric columns as float64, ``text_columns`` as described. ``df.attrs["first_line"]``
        is the file line of the first data row (0 for Parquet); ``df.attrs["lines"]`` the
        line of each row when skipped lines interrupt the rows (else None);
        ``df.attrs["skipped_lines"]`` the dropped lines.

    Raises
    ------
    InputError
        Naming the file: missing, empty, binary or damaged file, missing or duplicate
        columns, ragged lines, or text in a numeric column (naming the column, line and
        value).
    """
    tab = read_table_contents(path, columns=columns, text_columns=text_columns, names=names,
                              header=header, delimiter=delimiter, on_bad_line=on_bad_line)
    df = tab.df
    df.attrs["first_line"] = tab.first_line
    df.attrs["skipped_lines"] = tab.skipped
    df.attrs["lines"] = tab.lines
    df.attrs["n_fields"] = tab.n_fields
    if tab.layout is not None:
        df.attrs["layout"] = tab.layout
        df.attrs["ends_with_newline"] = tab.ends_with_newline
    return df


def read_table_contents(path, *, columns: Sequence[str] | None = None,
                        text_columns: Sequence[str] = (), names: Sequence[str] | None = None,
                        header: str | bool = "auto", delimiter: str | None = None,
                        on_bad_line: str = "error", what: str = _WHAT) -> TableContents:
    """Read a table as :func:`read_table` does, with everything the reader found.

    Parameters
    ----------
    path, columns, text_columns, names, header, delimiter, on_bad_line
        As for :func:`read_table`.
    what : str
        What the file was expected to be, for the message of a damaged file.

    Returns
    -------
    TableContents
        The columns, the file lines of the rows, the skipped lines, the layout, Parquet
        timestamps as UTC seconds and the notes on date-times taken as UTC.

    Raises
    ------
    InputError
        As :func:`read_table`.
    """
    with reading(path, what):
        return _read_table(Path(path), columns=columns, text_columns=text_columns, names=names,
                           header=header, delimiter=delimiter, on_bad_line=on_bad_line)


def _read_table(path: Path, *, columns=None, text_columns=(), names=None, header="auto",
                delimiter=None, on_bad_line="error") -> TableContents:
    if on_bad_line not in BAD_LINE_POLICIES:
        raise InputError(f"Expected on_bad_line in {BAD_LINE_POLICIES}, got {shown(on_bad_line)}")
    if not path.exists():
        raise FileNotFoundError(str(path))
    if path.is_dir():
        raise IsADirectoryError(str(path))
    if is_parquet(path):
        return _parquet_table(path, columns, text_columns)
    return _text_table(path, columns=columns, text_columns=text_columns, names=names,
                       header=header, delimiter=delimiter, on_bad_line=on_bad_line)


def _text_table(path: Path, *, columns, text_columns, names, header, delimiter,
                on_bad_line) -> TableContents:
    import warnings

    import pandas as pd

    layout = _sniff_layout(path, names=names, header=header, delimiter=delimiter)
    all_names = list(layout.names)
    want = list(columns) if columns is not None else all_names
    missing = [c for c in want if c not in all_names]
    if missing:
        raise InputError(f"expected column(s) {', '.join(map(shown, missing))}, got columns "
                         f"{', '.join(map(shown, all_names))}", column=missing[0])
    skipped = np.zeros(0, np.int64)
    if on_bad_line == "skip":
        skipped, _ = _bad_lines(path, layout)
    first = layout.first_line
    # all columns are parsed (not usecols) so that a line with extra fields is an error
    dtype = {c: (str if c in text_columns else np.float64) for c in want}
    # the header row is parsed (and its names replaced by the layout's): faster than skipping it
    skip_before = (layout.header_line or layout.first_line) - 1
    kw = dict(sep=layout.delimiter, header=0 if layout.has_header else None,
              names=layout.fields, skiprows=skip_before, index_col=False, comment=None,
              skip_blank_lines=False, engine="c")
    if layout.delimiter != _WS:
        kw["skipinitialspace"] = True

    tail = {"last": ""}

    def _read(dt):
        with open_text(path) as fh, warnings.catch_warnings():
            # pandas drops the extra fields of a file whose every line is too long: refuse
            warnings.simplefilter("error", pd.errors.ParserWarning)
            tracked = _TailTracker(_DropLines(fh, skipped) if skipped.size else fh)
            out = pd.read_csv(tracked, dtype=dt, **kw)
            tail["last"] = tracked.last
            return out

    def _line(i: int) -> int:
        if skipped.size:
            return int(_kept_lines(layout.first_line, skipped, i + 1)[i])
        return layout.first_line + i

    def _ragged(reason: str):
        bad, got = _bad_lines(path, layout)
        long_ = got > layout.n_fields
        if long_.any():
            i = int(np.argmax(long_))
            return InputError(f"line {bad[i]}: expected {layout.n_fields} fields, got {got[i]}",
                              row=int(bad[i]))
        if "EOF inside string" in reason:
            ln_all, _, damaged = _field_counts(path, layout)
            where = f"line {int(ln_all[damaged][0])}: " if damaged.any() else ""
            return InputError(f"{where}expected delimited fields, got a quote '\"' that is never "
                              f"closed (a damaged line? on_bad_line='skip' drops such lines)",
                              row=int(ln_all[damaged][0]) if damaged.any() else None)
        return InputError(f"expected {layout.n_fields} delimited fields per line, got lines the "
                          f"CSV parser cannot split ({reason})")

    try:
        full = _read(dtype)
    except (pd.errors.ParserError, pd.errors.ParserWarning) as exc:
        raise _ragged(parser_message(exc)) from None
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
                value = full[c].iloc[i]
                raise InputError(f"column {shown(c)}: expected a number, got {shown(value)} at "
                                 f"line {ln}", column=c, row=ln, text=str(value)) from None
        raise InputError(f"expected numbers in the columns {', '.join(map(shown, want))}, got "
                         f"values that do not convert") from None
    except pd.errors.EmptyDataError:
        raise InputError("expected data rows after the header, got none") from None
    if len(full) and full.iloc[-1].isna().all():
        # blank lines after the last row are not rows
        ln, got, _ = _field_counts(path, layout)
        real = ln[got > 0]
        last_row_line = int(real[-1]) if real.size else 0
        keep_rows = len(full) - int(np.count_nonzero((ln > last_row_line) & ~np.isin(ln, skipped)))
        full = full.iloc[:max(keep_rows, 0)]
    if len(full) == 0:
        raise InputError("expected data rows after the header, got none")
    for c in layout.fields[len(all_names):]:
        filled = full[c].notna().to_numpy()
        if filled.any():
            i = int(np.argmax(filled))
            ln = _line(i)
            raise InputError(f"line {ln}: expected an empty field after the last column (the "
                             f"lines end with a delimiter), got {shown(str(full[c].iloc[i]))}",
                             row=ln)
    last = all_names[-1]
    if on_bad_line == "error" and last not in want and len(all_names) > 1 \
            and full[last].isna().to_numpy().any():
        # a short line that leaves only unread columns empty would pass unseen: refuse it
        bad, got = _bad_lines(path, layout)
        short = got < layout.n_fields
        if short.any():
            i = int(np.argmax(short))
            raise InputError(f"line {bad[i]}: expected {layout.n_fields} fields, got "
                             f"{got[i]} (a truncated line? on_bad_line='skip' drops such lines)",
                             row=int(bad[i]))
    df = full[want]
    for c in text_columns:
        if c in df:
            empty = df[c].isna().to_numpy()
            if empty.any():
                i = int(np.argmax(empty))
                ln = _line(i)
                raise InputError(f"column {shown(c)}: expected a value, got an empty field "
                                 f"at line {ln}", column=c, row=ln)
    lines = None
    if skipped.size:
        lines = _kept_lines(layout.first_line, skipped, len(df))
        first = int(lines[0])
        if lines[-1] - lines[0] == len(df) - 1:
            lines = None  # skipped lines only before or after the rows: still contiguous
    return TableContents(df=df, first_line=first, lines=lines, skipped=skipped,
                         n_fields=layout.n_fields, layout=layout,
                         ends_with_newline=tail["last"] in ("\n", "\r"))


def parse_time(raw, unit: str = "s", *, column: str = "time", first_line: int = 0,
               lines: np.ndarray | None = None, source: str = "") -> np.ndarray:
    """Convert a time column to seconds.

    Parameters
    ----------
    raw : (n,) array_like
        The column as read: numbers, text (numbers or ISO 8601 date-times) or numpy
        ``datetime64`` (taken as UTC).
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
        [s]; date-times as UTC seconds since 1970-01-01 (with an offset or zone: its
        instant; naive ones taken as UTC).

    Raises
    ------
    InputError
        Unknown unit, or the first value that is not a number (not a date-time), naming the
        column and the line.
    """
    return parse_time_and_note(raw, unit, column=column, first_line=first_line, lines=lines,
                               source=source)[0]


def parse_time_and_note(raw, unit: str = "s", *, column: str = "time", first_line: int = 0,
                        lines: np.ndarray | None = None,
                        source: str = "") -> tuple[np.ndarray, str | None]:
    """:func:`parse_time`, and the note to report when date-times without a time zone were
    taken as UTC.

    Parameters
    ----------
    raw, unit, column, first_line, lines, source
        As for :func:`parse_time`.

    Returns
    -------
    time : (n,) ndarray of float64
        [s], as :func:`parse_time` gives it.
    note : str or None
        ``"column 'time' holds date-times without a time zone: taken as UTC ..."`` for
        naive date-times (``datetime64``, ISO text without an offset), else None.

    Raises
    ------
    InputError
        As :func:`parse_time`.
    """
    import pandas as pd

    if unit not in TIME_UNITS and unit not in TIME_FORMATS:
        raise InputError(f"expected time_unit in {sorted(TIME_UNITS) + list(TIME_FORMATS)}, "
                         f"got {shown(unit)}")
    raw = np.asarray(raw)
    prefix = f"{source}: " if source else ""
    naive = (f"column {shown(column)} holds date-times without a time zone: taken as UTC (write "
             f"them with an offset such as +02:00 or Z to say otherwise)")

    def place(i):
        ln = int(lines[i]) if lines is not None else (first_line + i if first_line else None)
        return (f"line {ln}" if ln is not None else f"index {i}"), (ln if ln is not None else i)

    if raw.dtype.kind == "M":
        ns = raw.astype("datetime64[ns]").view(np.int64)
        bad = np.isnat(raw)
        if bad.any():
            i = int(np.argmax(bad))
            where, row = place(i)
            raise InputError(f"{prefix}column {shown(column)}: expected a date-time, got an empty "
                             f"value at {where}", column=column, row=row)
        return ns / 1e9, naive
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
            raise InputError(f"{prefix}column {shown(column)}: expected an ISO 8601 date-time "
                             f"such as 2025-08-28T10:00:00.123Z, got {shown(raw[i])} at {where}",
                             column=column, row=row, text=str(raw[i]))
        ns = parsed.to_numpy(dtype="datetime64[ns]").astype(np.int64)
        zoned = all(_ZONE_RE.search(str(raw[i])[10:]) for i in {0, raw.size - 1})
        return ns.astype(np.float64) * 1e-9, None if zoned else naive
    try:
        t = raw.astype(np.float64)
    except (ValueError, TypeError):
        num = pd.to_numeric(pd.Series(raw), errors="coerce").to_numpy()
        i = int(np.argmax(np.isnan(num)))
        where, row = place(i)
        raise InputError(f"{prefix}column {shown(column)}: expected a number, got "
                         f"{shown(raw[i])} at {where}", column=column, row=row,
                         text=str(raw[i])) from None
    factor = TIME_UNITS[unit]
    return (t * factor if factor != 1.0 else t), None


def _is_value_number(text: str) -> bool:
    try:
        float(text)
        return True
    except ValueError:
        return False


def table_columns(path, *, names: Sequence[str] | None = None, header: str | bool = "auto",
                  delimiter: str | None = None) -> list[str]:
    """The column names of a table, without reading its rows.

    Parameters
    ----------
    path : str or Path
        CSV (plain or ``.gz``) or Parquet file.
    names, header, delimiter
        For a text table, as for :func:`sniff_layout`.

    Returns
    -------
    list of str
        In file order (``col1 .. colN`` for a text file without a header).

    Raises
    ------
    InputError
        Naming the file: missing, empty, binary or damaged, or a name given twice.
    """
    with reading(path, _WHAT):
        return _columns_of(Path(path), names=names, header=header, delimiter=delimiter)


def _columns_of(path: Path, *, names=None, header="auto", delimiter=None) -> list[str]:
    if not path.exists():
        raise FileNotFoundError(str(path))
    if path.is_dir():
        raise IsADirectoryError(str(path))
    if is_parquet(path):
        import pyarrow.parquet as pq

        found = list(pq.read_schema(path).names)
        _check_distinct(found, "Parquet schema")
        return found
    return list(_sniff_layout(path, names=names, header=header, delimiter=delimiter).names)


def column_kinds(path, *, layout: TextLayout | None = None,
                 names: Sequence[str] | None = None) -> dict[str, str]:
    """What each column of a table holds, from its type (Parquet) or its first 200 rows.

    Parameters
    ----------
    path : str or Path
        CSV (plain or ``.gz``) or Parquet file.
    layout : TextLayout, optional
        The layout of a text table (default: :func:`sniff_layout` with ``names``).
    names : sequence of str, optional
        Column names of a text file without a header.

    Returns
    -------
    dict of str to str
        Column -> ``"number"``, ``"iso"`` (date-times) or ``"text"``; Parquet columns of
        other types (booleans, nested values...) are left out.

    Raises
    ------
    InputError
        Naming the file: unreadable, damaged, duplicate names, or first rows that the CSV
        parser cannot split.
    """
    with reading(path, _WHAT):
        path = Path(path)
        if is_parquet(path):
            return _parquet_kinds(path)
        return _text_kinds(path, layout or _sniff_layout(path, names=names))


def _parquet_kinds(path: Path) -> dict[str, str]:
    import pyarrow as pa
    import pyarrow.parquet as pq

    schema = pq.read_schema(path)
    _check_distinct(schema.names, "Parquet schema")
    kinds = {}
    for f in schema:
        t = f.type.value_type if pa.types.is_dictionary(f.type) else f.type
        if pa.types.is_timestamp(t) or pa.types.is_date(t):
            kinds[f.name] = "iso"
        elif pa.types.is_integer(t) or pa.types.is_floating(t) or pa.types.is_decimal(t):
            kinds[f.name] = "number"
        elif pa.types.is_string(t) or pa.types.is_large_string(t):
            kinds[f.name] = "text"
    # text whose first value is an ISO date-time is date-times, by the rule parse_time reads
    # it with (its first value); a CSV column is date-times when its first 200 values are
    text = [n for n, k in kinds.items() if k == "text"]
    if text:
        with pq.ParquetFile(path) as pf:
            first = next(pf.iter_batches(batch_size=1, columns=text), None)
        for n in text if first is not None and first.num_rows else ():
            value = first.column(n)[0].as_py()
            if isinstance(value, str) and _ISO_RE.match(value) and not _is_value_number(value):
                kinds[n] = "iso"
    return kinds


def _text_kinds(path: Path, layout: TextLayout) -> dict[str, str]:
    import warnings

    import pandas as pd

    kw = dict(sep=layout.delimiter, header=None, names=layout.fields,
              skiprows=layout.first_line - 1, nrows=200, dtype=str, index_col=False,
              engine="c", on_bad_lines="skip")
    if layout.delimiter != _WS:
        kw["skipinitialspace"] = True
    with open_text(path) as fh, warnings.catch_warnings():
        warnings.simplefilter("ignore", pd.errors.ParserWarning)
        try:
            df = pd.read_csv(fh, **kw)
        except (pd.errors.ParserError, ValueError) as exc:
            raise InputError(f"cannot parse the first rows: {parser_message(exc)}") from None
    kinds = {}
    for c in layout.names:
        if c not in df:
            kinds[c] = "number"
            continue
        s = df[c].dropna().astype(str).str.strip().str.strip('"')
        num = pd.to_numeric(s, errors="coerce")
        if num.notna().all():
            kinds[c] = "number"
        elif s.str.match(r"^\d{4}-\d{2}-\d{2}[T ]\d{2}:\d{2}").all() and len(s):
            kinds[c] = "iso"
        else:
            kinds[c] = "text"
    return kinds


def listed_columns(names: Sequence[str], limit: int = 30) -> str:
    """Column names for a message: ``['time', 'ax']``, each as :func:`~inscomp.errors.shown`
    gives it, at most ``limit`` of them."""
    names = list(names)
    body = ", ".join(shown(n) for n in names[:limit])
    return f"[{body}{', ...' if len(names) > limit else ''}]"


def _arrow_column(values):
    """A column for :func:`write_table` as an Arrow array, keeping its type: a pandas
    column or an Arrow array as it is (time zone included), text as text (None as null)."""
    import pyarrow as pa

    if isinstance(values, (pa.Array, pa.ChunkedArray)):
        return values
    if (type(values).__module__ or "").startswith("pandas"):
        return pa.array(values, from_pandas=True)
    values = np.asarray(values)
    if values.dtype == object:
        try:
            return pa.array(values, from_pandas=True)
        except (pa.ArrowInvalid, pa.ArrowTypeError, TypeError, ValueError):
            return pa.array([None if v is None else str(v) for v in values])
    if values.ndim == 1 and values.dtype.kind in "iuf" and values.dtype.byteorder in "=|":
        return _numbers_arrow(values)
    return pa.array(values)


def write_table(path, columns: Mapping[str, np.ndarray]) -> Path:
    """Write columns to CSV (``.csv``/``.csv.gz``) or Parquet, atomically.

    Parameters
    ----------
    path : str or Path
        Output file; the format follows the suffix.
    columns : mapping of str to (n,) array
        Column name to values, in order. Floats are written with full (round-trip)
        precision; text columns (such as a ``time_raw``) are written verbatim; timestamps
        (numpy ``datetime64``, pandas or Arrow columns, with their time zone) as Parquet
        timestamps of the same type, in CSV as ISO 8601 text.

    Returns
    -------
    Path
        The written file.
    """
    with TableWriter(path, list(columns)) as w:
        w.write(columns)
    return Path(path)


#: Rows of a CSV piece formatted at a time (:meth:`TableWriter._put`): pyarrow's in-memory
#: sink grows slowly for large pieces (a 262 144-row piece formatted at half the speed of
#: 8 192-row ones).
_CSV_PIECE_ROWS = 8192
#: Threads that format a CSV's pieces: the cores, at most 4 (measured on 2 cores: 2 M rows
#: of seven columns in 0.83-0.93 s against 1.24 s with pyarrow's CSVWriter on one thread).
_CSV_THREADS = max(1, min(4, os.cpu_count() or 1))


def _csv_text(table, options):
    """The CSV text of ``table`` (no header) as a pyarrow buffer."""
    import pyarrow as pa
    import pyarrow.csv as pacsv

    sink = pa.BufferOutputStream()
    with pacsv.CSVWriter(sink, table.schema, write_options=options) as w:
        w.write(table)
    return sink.getvalue()


class TableWriter:
    """Write a table chunk by chunk, as :func:`write_table` writes it whole.

    A context manager: the rows go to a temporary file beside ``path`` as they are written
    (:func:`inscomp.outputs.atomic_path`), which becomes ``path`` only when the block ends
    without an exception (inside :func:`inscomp.outputs.all_or_nothing`, when that block
    ends); on an exception it is removed and ``path`` is left as it was. Every chunk holds
    the same columns; a CSV gets its header before the first.

    Parameters
    ----------
    path : str or Path
        Output file, CSV (``.csv``, ``.csv.gz``) or Parquet by its suffix.
    names : sequence of str
        The column names, in order.
    background : bool
        Convert and write the chunks in a thread of their own (pyarrow formats and
        compresses without the interpreter's lock), so that the next chunk is computed
        meanwhile; at most two chunks wait. An error of the writer is raised by the next
        :meth:`write` or at the end of the block.

    Attributes
    ----------
    rows : int
        Rows written so far (handed to the writer, with ``background``).
    """

    def __init__(self, path, names: Sequence[str], *, background: bool = False):
        self.path = Path(path)
        self.names = [str(n) for n in names]
        self.rows = 0
        self.background = background
        self._atomic = None
        self._writer = None
        self._sink = None
        self._schema = None
        self._queue = None
        self._thread = None
        self._error = None
        self._pool = None
        self._csv_options = None
        if not is_parquet(self.path):
            bad = [n for n in self.names if any(ch in n for ch in ',"\n')]
            if bad:
                raise InputError(f"expected column names without ',', '\"' or newlines, got "
                                 f"{listed_columns(bad)}")

    def __enter__(self) -> TableWriter:
        self._atomic = atomic_path(self.path)
        self.tmp = self._atomic.__enter__()
        try:
            if self.background:
                import queue
                import threading

                self._queue = queue.Queue(maxsize=2)
                self._thread = threading.Thread(target=self._work, name="inscomp-writer",
                                                daemon=True)
                self._thread.start()
        except BaseException as exc:   # (an interrupt): no __exit__ follows, the draft goes
            self._stop()
            self._atomic.__exit__(type(exc), exc, exc.__traceback__)
            raise
        return self

    def _open(self, schema) -> None:
        import pyarrow as pa

        self._schema = schema
        if is_parquet(self.path):
            import pyarrow.parquet as pq

            # measured values do not repeat: a dictionary for a float column is built and
            # thrown away in every row group (a third of the writing time); other columns keep
            # Parquet's default dictionary encoding
            coded = [f.name for f in schema if not pa.types.is_floating(f.type)]
            self._writer = pq.ParquetWriter(str(self.tmp), schema, use_dictionary=coded)
            return
        import pyarrow.csv as pacsv

        self._sink = (pa.CompressedOutputStream(str(self.tmp), "gzip") if is_gz(self.path)
                      else pa.OSFile(str(self.tmp), "wb"))
        self._sink.write((",".join(self.names) + "\n").encode())
        self._csv_options = pacsv.WriteOptions(include_header=False, quoting_style="none")

    def _put(self, columns) -> None:
        import pyarrow as pa

        arrays = [_arrow_column(v) for v in columns.values()]
        table = pa.Table.from_arrays(arrays, names=self.names)
        if self._schema is None:
            self._open(table.schema)
        elif table.schema != self._schema:
            table = table.cast(self._schema)
        if is_parquet(self.path):
            self._writer.write_table(table)
            return
        # CSV: the text of pieces of the chunk formatted in parallel (pyarrow's number
        # formatting, without the interpreter's lock, is most of a CSV's writing time) and
        # written in order: the bytes of pyarrow's CSVWriter on the whole chunk, as every
        # row's text depends on that row alone
        pieces = [table.slice(i, _CSV_PIECE_ROWS)
                  for i in range(0, table.num_rows, _CSV_PIECE_ROWS)]
        if len(pieces) > 1 and _CSV_THREADS > 1:
            if self._pool is None:
                from concurrent.futures import ThreadPoolExecutor

                self._pool = ThreadPoolExecutor(_CSV_THREADS, thread_name_prefix="inscomp-csv")
            texts = self._pool.map(_csv_text, pieces, [self._csv_options] * len(pieces))
        else:
            texts = (_csv_text(p, self._csv_options) for p in pieces)
        for text in texts:
            self._sink.write(text)

    def _work(self) -> None:
        while True:
            item = self._queue.get()
            if item is None:
                return
            if self._error is not None:
                continue
            try:
                self._put(item)
            except BaseException as exc:  # handed to the caller's thread
                self._error = exc

    def write(self, columns: Mapping[str, np.ndarray]) -> None:
        """Append rows: one array per column, in the order of ``names``, of equal length
        (not changed afterwards, with ``background``)."""
        names = [str(k) for k in columns]
        if names != self.names:
            raise ValueError(f"Expected the columns {self.names}, got {names}")
        n = len(next(iter(columns.values()))) if columns else 0
        if self._thread is None:
            self._put(columns)
        else:
            if self._error is not None:
                raise self._error
            self._queue.put(dict(columns))
        self.rows += n

    def _stop(self) -> None:
        if self._thread is not None:
            if self._thread.ident is not None:       # started
                self._queue.put(None)
                self._thread.join()
            self._thread = None

    def __exit__(self, exc_type, exc, tb):
        try:
            self._stop()
            if self._error is not None and exc_type is None:
                raise self._error
            if self._schema is None and exc_type is None:
                import pyarrow as pa

                self._open(pa.schema([(n, pa.float64()) for n in self.names]))
            if self._pool is not None:
                self._pool.shutdown()
                self._pool = None
            if self._writer is not None:
                self._writer.close()
            if self._sink is not None:
                self._sink.close()
        except BaseException as err:
            if exc_type is None:
                return self._atomic.__exit__(type(err), err, err.__traceback__) or \
                    _reraise(err)
        return self._atomic.__exit__(exc_type, exc, tb)


def _reraise(err: BaseException):
    raise err
