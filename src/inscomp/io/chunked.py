"""Tables in chunks: the columnar reader under the commands, in memory bounded by the chunk.

:class:`ChunkedTable` reads a delimited text table (plain or ``.gz``) or a Parquet table one
chunk of rows at a time with pyarrow: the text by blocks of bytes cut at a line end, each
parsed by pyarrow's multithreaded CSV parser with the column types given (numbers as
float64, the time column as text); Parquet by ``iter_batches``. Numbers come out as numpy
float64 (a null as NaN), the time column as the Arrow array that was read -- its text, or its
Parquet type -- so that an output can carry it back unchanged. Nothing is converted through
Python objects row by row.

The chunked reader takes the form almost every IMU log has: numbers between single-character
delimiters, one row per line. It reads such a file exactly as the whole-file reader
(:func:`inscomp.io.table.read_table_contents`) does -- the same layout detection, the same
lines dropped by ``on_bad_line="skip"``, the same line numbers, the same values. Anything
else raises :class:`WholeFileNeeded` *before any row that would read differently is
delivered* or at the point where it is found: quotes in the rows, a blank line between rows,
a line with another number of fields (``on_bad_line="error"``), a value that does not
convert, an empty time field, white space as the delimiter, a Parquet column of a type that
is refused. The caller then reads the file with the whole-file reader, which reads it or
words the error exactly as before; nothing the chunked reader delivered is kept.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from inscomp.io._files import is_gz, is_parquet, reading

__all__ = ["WholeFileNeeded", "TableChunk", "ChunkedTable", "ReadAhead", "ArraySpool",
           "BLOCK_BYTES",
           "BATCH_ROWS", "NULL_TEXT", "iso_first", "chunk_seconds"]

#: Bytes of text parsed at a time (a block is cut at its last line end).
BLOCK_BYTES = 1 << 24
#: Rows of a Parquet table read at a time: a quarter of pyarrow's default row group, which
#: it then reads page by page (2^20 rows held a whole row group's pages and the chunk's
#: arrays at once: process of 24 h at 100 Hz peaked at 760-800 MB and ran 4.2-5.2 s, with
#: 2^18 at 456 MB and 3.0-3.2 s, the same numbers).
BATCH_ROWS = 1 << 18
#: Field texts that read as an empty value (NaN in a number column), as pandas' C parser has
#: them: the whole-file reader's, so that both readers agree.
NULL_TEXT = ("", "#N/A", "#N/A N/A", "#NA", "-1.#IND", "-1.#QNAN", "-NaN", "-nan", "1.#IND",
             "1.#QNAN", "<NA>", "N/A", "NA", "NULL", "NaN", "None", "n/a", "nan", "null")
_WHAT = "a CSV or Parquet table"


class WholeFileNeeded(Exception):  # noqa: N818 -- a signal, not an error of the user's
    """The table holds a form the chunked reader leaves to the whole-file reader.

    Raised by :class:`ChunkedTable` when it opens a table or while it reads one; the caller
    reads the file with :func:`inscomp.io.table.read_table_contents` (or what is built on
    it), which reads it or raises the error a user sees. ``reason`` says why, for tests and
    debugging.
    """

    def __init__(self, reason: str):
        super().__init__(reason)
        self.reason = reason


@dataclass
class TableChunk:
    """Rows ``start .. start + n`` of a table, as :class:`ChunkedTable` reads them.

    Attributes
    ----------
    start : int
        Index of the first row in the table.
    numbers : dict of str to (n,) ndarray of float64
        The number columns (an empty field or a null as NaN).
    raw : dict of str to pyarrow.Array
        The ``text_columns`` as the file holds them: the text of a text table; a Parquet
        column decoded from its dictionary, decimals as float64, text as ``string``, dates
        as ``timestamp[s]``, a zone-aware timestamp as ISO 8601 text with its UTC offset
        (see :mod:`inscomp.io.table`).
    seconds : dict of str to (n,) ndarray of float64
        Parquet timestamps of ``raw`` as UTC seconds since 1970 [s].
    line0 : int
        File line of row 0 of the chunk (0 for Parquet: rows are reported as indices).
    lines : (n,) ndarray of int or None
        File line of each row where dropped lines interrupt the rows (else the rows are the
        lines ``line0, line0 + 1, ...``).
    position : int
        Bytes of the file read so far (of the compressed file for ``.gz``), for progress.
    """

    start: int
    numbers: dict
    raw: dict
    seconds: dict = field(default_factory=dict)
    line0: int = 0
    lines: np.ndarray | None = None
    position: int = 0

    @property
    def n(self) -> int:
        """Rows in the chunk."""
        for v in self.numbers.values():
            return len(v)
        for v in self.raw.values():
            return len(v)
        return 0

    def line_numbers(self) -> np.ndarray | None:
        """File line of each row (None for Parquet)."""
        if self.lines is not None:
            return self.lines
        if not self.line0:
            return None
        return self.line0 + np.arange(self.n, dtype=np.int64)


def _line_ends(a: np.ndarray) -> np.ndarray:
    """Positions of the line ends of a byte array: LF, and CR not followed by LF."""
    nl = np.flatnonzero(a == 10)
    cr = np.flatnonzero(a == 13)
    if cr.size:
        nxt = np.minimum(cr + 1, a.size - 1)
        lone = cr[(cr + 1 >= a.size) | (a[nxt] != 10)]
        if lone.size:
            nl = np.union1d(nl, lone)
    return nl


def _count_lines(body: bytes) -> int:
    """Lines of ``body`` ended by LF, CRLF or a CR alone, plus an unended last one."""
    n = body.count(b"\n")
    if b"\r" in body:
        n += body.count(b"\r") - body.count(b"\r\n")
    if body and body[-1:] not in (b"\n", b"\r"):
        n += 1
    return n


def _drop_lines(body: bytes, first: int, drop: np.ndarray) -> bytes:
    """``body`` (whose first line is file line ``first``) without the lines ``drop``."""
    a = np.frombuffer(body, np.uint8)
    ends = _line_ends(a)
    if body and body[-1:] not in (b"\n", b"\r"):
        ends = np.append(ends, a.size - 1)
    starts = np.concatenate(([0], ends[:-1] + 1))
    pieces, at = [], 0
    for j in (drop - first).tolist():
        pieces.append(body[at:int(starts[j])])
        at = int(ends[j]) + 1
    pieces.append(body[at:])
    return b"".join(pieces)


def _data_offset(path: Path, first_line: int) -> int:
    """Byte offset (in the decompressed stream) at which file line ``first_line`` starts:
    after a byte-order mark and the ``first_line - 1`` lines before it (which
    :func:`~inscomp.io.table.sniff_layout` found within the first MiB)."""
    import re

    from inscomp.io._files import open_binary

    with open_binary(path) as fh:
        data = fh.read(1 << 20)
    at = 3 if data.startswith(b"\xef\xbb\xbf") else 0
    need = first_line - 1
    if need <= 0:
        return at
    for m in re.finditer(rb"\r\n|\r|\n", data[at:]):
        need -= 1
        if need == 0:
            return at + m.end()
    raise WholeFileNeeded("the header lies beyond the first MiB")


class ChunkedTable:
    """A table read in chunks (see the module docstring); iterate it for :class:`TableChunk`.

    Each iteration reads the file again from its start, so a command can pass over it twice.

    Parameters
    ----------
    path : str or Path
        CSV (plain or ``.gz``) or Parquet file.
    columns : sequence of str
        Columns to read (they must exist: the caller has checked them).
    text_columns : sequence of str
        Columns kept as the file gives them (the time column).
    names, header, delimiter, on_bad_line
        As for :func:`inscomp.io.table.read_table`.
    block_bytes : int, optional
        Bytes of text parsed at a time (default :data:`BLOCK_BYTES`).
    batch_rows : int, optional
        Rows of a Parquet table read at a time (default :data:`BATCH_ROWS`).

    Attributes
    ----------
    layout : TextLayout or None
        The layout of a text table.
    first_line : int
        File line of the first data row (0 for Parquet).
    n_fields : int
        Fields per line (text) or columns of the file (Parquet).
    skipped : (k,) ndarray of int
        Lines that ``on_bad_line="skip"`` drops.
    n_rows : int or None
        Rows of a Parquet table (None for text until a pass has read them all).
    size : int
        Bytes of the file, for progress.
    ends_with_newline : bool or None
        Whether a text table ends with a line end (known after a pass).
    notes : dict of str to str
        Per column, the note on naive date-times (Parquet).

    Raises
    ------
    WholeFileNeeded
        When opened or while read (see the module docstring).
    InputError
        Naming the file, for what the whole-file reader would word the same way.
    """

    def __init__(self, path, *, columns: Sequence[str], text_columns: Sequence[str] = (),
                 names: Sequence[str] | None = None, header: str | bool = "auto",
                 delimiter: str | None = None, on_bad_line: str = "error",
                 block_bytes: int | None = None, batch_rows: int | None = None):
        self.path = Path(path)
        self.source = str(path)
        self.columns = list(columns)
        self.text_columns = [c for c in text_columns if c in self.columns]
        self.block_bytes = int(block_bytes or BLOCK_BYTES)
        self.batch_rows = int(batch_rows or BATCH_ROWS)
        self.layout = None
        self.first_line = 0
        self.skipped = np.zeros(0, np.int64)
        self.n_rows = None
        self.ends_with_newline = None
        self.notes: dict = {}
        self.size = self.path.stat().st_size if self.path.exists() else 0
        with reading(path, _WHAT):
            if is_parquet(self.path):
                self._open_parquet()
            else:
                self._open_text(names=names, header=header, delimiter=delimiter,
                                on_bad_line=on_bad_line)

    # -- text ------------------------------------------------------------------------------
    def _open_text(self, *, names, header, delimiter, on_bad_line) -> None:
        from inscomp.io.table import _WS, _bad_lines, _sniff_layout

        layout = _sniff_layout(self.path, names=names, header=header, delimiter=delimiter)
        if layout.delimiter == _WS:
            raise WholeFileNeeded("white space as the delimiter")
        missing = [c for c in self.columns if c not in layout.names]
        if missing:
            raise WholeFileNeeded(f"missing columns {missing}")
        self.layout = layout
        self.first_line = layout.first_line
        self.n_fields = layout.n_fields
        if on_bad_line == "skip":
            self.skipped = np.asarray(_bad_lines(self.path, layout)[0], np.int64)
        self.kind = "text"

    def _blocks(self) -> Iterator[tuple[bytes, int, bool]]:
        """(bytes ending with a line end -- or the file's last, unended line --, position in
        the file, whether it is the last block), from the first data row on."""
        import pyarrow as pa

        offset = _data_offset(self.path, self.first_line)
        raw = pa.OSFile(str(self.path), "rb")
        src = pa.CompressedInputStream(raw, "gzip") if is_gz(self.path) else raw
        try:
            if offset:
                got = src.read(offset)
                if len(got) != offset:
                    raise WholeFileNeeded("the file ends before its first data row")
            carry = b""
            last = b""
            while True:
                data = src.read(self.block_bytes)
                if not data:
                    break
                last = data[-1:]
                buf = carry + data if carry else data
                cut = buf.rfind(b"\n") + 1
                if cut == 0:
                    carry = buf
                    continue
                carry = buf[cut:]
                yield buf[:cut], raw.tell(), False
            self.ends_with_newline = last in (b"\n", b"\r") if last else None
            yield carry, raw.tell(), True
        except pa.ArrowException as exc:
            raise WholeFileNeeded(f"the stream: {exc}") from None
        finally:
            raw.close()

    def _text_chunks(self) -> Iterator[TableChunk]:
        import pyarrow as pa
        import pyarrow.csv as pacsv

        layout = self.layout
        fields = layout.fields
        trailing = fields[len(layout.names):]
        text = set(self.text_columns)
        types = {c: (pa.string() if c in text else pa.float64()) for c in self.columns}
        types.update({c: pa.float64() for c in trailing})
        read_opts = pacsv.ReadOptions(column_names=fields, use_threads=True,
                                      block_size=1 << 22)
        parse_opts = pacsv.ParseOptions(delimiter=layout.delimiter, quote_char=False,
                                        double_quote=False, escape_char=False,
                                        newlines_in_values=False, ignore_empty_lines=False)
        conv = pacsv.ConvertOptions(column_types=types, include_columns=self.columns + trailing,
                                    null_values=list(NULL_TEXT), strings_can_be_null=True,
                                    check_utf8=True)
        skipped = self.skipped
        line = self.first_line       # file line of the next line
        row = 0                      # rows delivered
        blank_tail = False           # blank lines seen after the last row so far
        for body, position, _final in self._blocks():
            drop = skipped[:0]
            if skipped.size:
                n_lines = _count_lines(body)
                drop = skipped[(skipped >= line) & (skipped < line + n_lines)]
            kept = body if not drop.size else _drop_lines(body, line, drop)
            end = len(kept)
            while end and kept[end - 1] in (10, 13):
                end -= 1                 # the line ends after the last row (no copy)
            tail_lines = _count_lines(kept[end:])
            if end == 0:             # nothing but dropped lines and blank ones
                blank_tail = blank_tail or tail_lines > 0
                line += tail_lines + len(drop)
                continue
            if blank_tail:
                raise WholeFileNeeded("a blank line between rows")
            blank_tail = tail_lines > 1  # blank lines after the rows of this block
            if b'"' in kept:
                raise WholeFileNeeded("quotes in the rows")
            try:
                # a blank line inside is a row of empty fields: its empty time sends the
                # file to the whole-file reader below
                tab = pacsv.read_csv(pa.py_buffer(memoryview(kept)[:end]),
                                     read_options=read_opts, parse_options=parse_opts,
                                     convert_options=conv)
            except pa.ArrowException as exc:
                raise WholeFileNeeded(f"a line the parser refuses: {exc}") from None
            m = tab.num_rows
            for c in trailing:
                if tab.column(c).null_count != m:
                    raise WholeFileNeeded("a value after the last column")
            raw = {}
            for c in self.text_columns:
                col = tab.column(c).combine_chunks()
                if col.null_count:
                    raise WholeFileNeeded("an empty time field")
                raw[c] = _ltrim_spaces(col)
            numbers = {c: _float_numpy(tab.column(c)) for c in self.columns if c not in text}
            n_body = m + max(tail_lines - 1, 0) + len(drop)
            lines = None
            if skipped.size:
                if n_body != n_lines:
                    raise WholeFileNeeded("rows and lines disagree")
                span = np.arange(line, line + n_body, dtype=np.int64)
                lines = np.setdiff1d(span, drop, assume_unique=True)[:m]
            yield TableChunk(start=row, numbers=numbers, raw=raw, line0=line if lines is None
                             else int(lines[0]), lines=lines, position=position)
            row += m
            line += n_body
        self.n_rows = row

    # -- Parquet ---------------------------------------------------------------------------
    def _open_parquet(self) -> None:
        import pyarrow as pa
        import pyarrow.parquet as pq

        from inscomp.io.table import _check_distinct

        pf = pq.ParquetFile(self.path)
        schema = pf.schema_arrow
        _check_distinct(schema.names, "Parquet schema")
        if any(c not in schema.names for c in self.columns):
            raise WholeFileNeeded("missing columns")
        if pf.metadata.num_rows == 0:
            raise WholeFileNeeded("an empty table")
        for c in self.columns:
            t = schema.field(c).type
            v = t.value_type if pa.types.is_dictionary(t) else t
            if isinstance(v, pa.ExtensionType):
                raise WholeFileNeeded("an extension type")
            numeric = pa.types.is_integer(v) or pa.types.is_floating(v) or pa.types.is_decimal(v)
            if c in self.text_columns:
                ok = numeric or pa.types.is_timestamp(v) or pa.types.is_date(v) or \
                    pa.types.is_string(v) or pa.types.is_large_string(v)
                if pa.types.is_timestamp(v) and v.tz is not None:
                    import pyarrow.compute as pc  # not loaded by "import pyarrow"

                    try:
                        pc.local_timestamp(pa.array([0], pa.timestamp(v.unit, v.tz)))
                    except pa.ArrowException:
                        raise WholeFileNeeded("an unknown time zone") from None
            else:
                ok = numeric
            if not ok:
                raise WholeFileNeeded(f"column {c!r} of type {t}")
        self.n_rows = pf.metadata.num_rows
        self.n_fields = len(schema.names)
        self.kind = "parquet"

    def _parquet_chunks(self) -> Iterator[TableChunk]:
        import pyarrow.parquet as pq

        from inscomp.errors import InputError, shown
        from inscomp.io.table import _arrow_numbers, _arrow_time_array

        pf = pq.ParquetFile(self.path)
        start = 0
        rows = max(1, self.batch_rows)
        done = 0
        for batch in _parquet_batches(pf, rows, self.columns):
            raw, seconds, numbers = {}, {}, {}
            for c in self.columns:
                col = batch.column(c)
                if c in self.text_columns:
                    if col.null_count:
                        i = start + int(np.flatnonzero(
                            col.is_null().to_numpy(zero_copy_only=False))[0])
                        raise InputError(f"column {shown(c)}: expected a value, got an empty "
                                         f"value (null) at index {i}", column=c, row=i)
                    raw[c], sec, note = _arrow_time_array(col, c)
                    if sec is not None:
                        seconds[c] = sec
                    if note:
                        self.notes[c] = note
                else:
                    numbers[c] = _arrow_numbers(col, c)
            n = batch.num_rows
            done += n
            yield TableChunk(start=start, numbers=numbers, raw=raw, seconds=seconds,
                             position=int(self.size * done / max(self.n_rows, 1)))
            start += n

    def __iter__(self) -> Iterator[TableChunk]:
        with reading(self.path, _WHAT):
            if self.kind == "parquet":
                yield from self._parquet_chunks()
            else:
                yield from self._text_chunks()


def _parquet_batches(pf, rows: int, columns):
    """The batches of a Parquet file, about ``rows`` at a time, read a run of row groups at a
    time (row groups together up to ``rows``, or one larger group): ``iter_batches`` over
    the whole file reads ahead without bound (its memory grew with the file, 27 B per row of
    four float columns, and it ran at half the speed)."""
    meta = pf.metadata
    run, size = [], 0
    for i in range(meta.num_row_groups):
        m = meta.row_group(i).num_rows
        if run and size + m > rows:
            yield from pf.iter_batches(batch_size=rows, row_groups=run, columns=columns,
                                       use_threads=True)
            run, size = [], 0
        run.append(i)
        size += m
    if run:
        yield from pf.iter_batches(batch_size=rows, row_groups=run, columns=columns,
                                   use_threads=True)


def _float_numpy(col) -> np.ndarray:
    """A float64 Arrow column as a numpy array, nulls as NaN."""
    from inscomp.io.table import _to_numpy

    return np.asarray(_to_numpy(col), dtype=np.float64)


def _ltrim_spaces(col):
    """A text column without the spaces that follow a delimiter (as ``time, ax`` is read)."""
    import pyarrow.compute as pc

    if pc.any(pc.starts_with(col, " ")).as_py():
        return pc.utf8_ltrim(col, characters=" ")
    return col


def iso_first(raw, unit: str) -> bool:
    """Whether a time column reads as ISO 8601 date-times: ``unit="iso"``, or text whose
    first value is a date-time (as :func:`inscomp.io.table.parse_time` decides)."""
    import pyarrow as pa

    from inscomp.io.table import _ISO_RE, _is_value_number

    if unit == "iso":
        return True
    if not (pa.types.is_string(raw.type) or pa.types.is_large_string(raw.type)) or not len(raw):
        return False
    first = raw[0].as_py()
    return bool(_ISO_RE.match(first)) and not _is_value_number(first)


def chunk_seconds(raw, unit: str, *, iso: bool) -> np.ndarray:
    """A chunk of a time column (Arrow) as seconds [s], as
    :func:`inscomp.io.table.parse_time` converts the whole column.

    Numbers are scaled by their unit; ISO 8601 text is parsed by pyarrow where it reads every
    value (text with or without an offset), else by pandas as the whole-file reader does.

    Raises
    ------
    WholeFileNeeded
        A value that does not convert (the whole-file reader words the error).
    """
    import pyarrow as pa

    from inscomp.io.table import _to_numpy
    from inscomp.units import TIME_UNITS

    text = pa.types.is_string(raw.type) or pa.types.is_large_string(raw.type)
    if iso:
        if not text:
            raise WholeFileNeeded("numbers read as ISO date-times")
        for target in (pa.timestamp("ns", "UTC"), pa.timestamp("ns")):
            try:
                ns = raw.cast(target).cast(pa.int64())
            except pa.ArrowException:
                continue
            return _to_numpy(ns).astype(np.float64) * 1e-9
        import pandas as pd

        series = pd.Series(raw.to_numpy(zero_copy_only=False), dtype=object)
        parsed = pd.to_datetime(series.str.strip().str.strip('"'), format="ISO8601", utc=True,
                                errors="coerce")
        if parsed.isna().to_numpy().any():
            raise WholeFileNeeded("a time that is not an ISO date-time")
        ns = parsed.to_numpy(dtype="datetime64[ns]").astype(np.int64)
        return ns.astype(np.float64) * 1e-9
    if text:
        try:
            t = _to_numpy(raw.cast(pa.float64()))
        except pa.ArrowException:
            raise WholeFileNeeded("a time that is not a number") from None
    elif pa.types.is_timestamp(raw.type):
        raise WholeFileNeeded("timestamps without their seconds")
    else:
        t = _to_numpy(raw).astype(np.float64)
    factor = TIME_UNITS[unit]
    return t * factor if factor != 1.0 else t


class ReadAhead:
    """The items of ``chunks`` (an iterable: a reader's pass) read in a thread of their own,
    at most ``depth`` ahead of the iterating thread; the thread starts at once. Iterating
    yields them in order and raises the pass's error where it ends; :meth:`stop` (or leaving
    it as a context manager) ends the thread (and closes the pass) wherever it is. pyarrow
    parses without the interpreter's lock, so the reading overlaps the caller's computing
    (:meth:`inscomp.validate.ValidatedChunks.ahead`, ``inscomp motion``)."""

    _END = object()

    def __init__(self, chunks, depth: int = 2):
        import queue
        import threading

        self._q: queue.Queue = queue.Queue(maxsize=max(1, int(depth)))
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._produce, args=(chunks,),
                                        name="inscomp-read", daemon=True)
        self._thread.start()

    def _put(self, item) -> bool:
        import queue

        while not self._stop.is_set():
            try:
                self._q.put(item, timeout=0.1)
                return True
            except queue.Full:
                continue
        return False

    def _produce(self, source) -> None:
        chunks = iter(source)
        try:
            for chunk in chunks:
                if not self._put((chunk, None)):
                    return
            item = (self._END, None)
        except BaseException as exc:  # handed to the caller's thread, in order
            item = (self._END, exc)
        finally:
            close = getattr(chunks, "close", None)
            if close is not None:
                close()
        self._put(item)

    def __iter__(self):
        while True:
            chunk, exc = self._q.get()
            if chunk is self._END:
                if exc is not None:
                    raise exc
                return
            yield chunk

    def stop(self) -> None:
        self._stop.set()
        self._thread.join()

    def __enter__(self) -> ReadAhead:
        return self

    def __exit__(self, *exc) -> None:
        self.stop()


class ArraySpool:
    """Arrow arrays (a column read in chunks: the time as the file wrote it) kept in order
    in an anonymous temporary file as an Arrow IPC stream, and read back one by one: a
    column of any length carried to a later pass in memory bounded by the chunk, its type
    and values unchanged.

    Parameters
    ----------
    folder : str or Path, optional
        Where the file is made (default the system's temporary folder).
    """

    def __init__(self, folder=None):
        import tempfile

        self._fh = tempfile.TemporaryFile(dir=folder)  # noqa: SIM115 -- closed by close()
        self._writer = None
        self.count = 0

    def append(self, array) -> None:
        import pyarrow as pa

        if isinstance(array, pa.ChunkedArray):
            array = array.combine_chunks()
        if not isinstance(array, pa.Array):
            array = pa.array(np.asarray(array))
        if self._writer is None:
            self._writer = pa.ipc.new_stream(self._fh, pa.schema([("v", array.type)]))
        self._writer.write_batch(pa.record_batch([array], names=["v"]))
        self.count += 1

    def __iter__(self):
        """The arrays in the order appended (after the last :meth:`append`)."""
        import pyarrow as pa

        if self._writer is not None:
            self._writer.close()
            self._writer = None
        if not self.count:
            return
        self._fh.flush()
        self._fh.seek(0)
        for batch in pa.ipc.open_stream(self._fh):
            yield batch.column(0)

    def close(self) -> None:
        self._fh.close()

    def __enter__(self) -> ArraySpool:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
