"""The chunked reader (:mod:`inscomp.io.chunked`, :class:`ImuChunks`) against the whole-file
reader, on tables with the quirks of real logs, cut into blocks of any size.

For every table it takes, the chunks read what the whole-file (pandas) reader reads: the
same times and values bit for bit, the same time text, file lines, notes and warnings;
every other table it leaves to the whole-file reader (:class:`WholeFileNeeded`), never
reading it differently.
"""

import gzip

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from inscomp.errors import InputError
from inscomp.io import read_imu, reading
from inscomp.io.chunked import WholeFileNeeded
from inscomp.io.imu import ImuChunks, _read_imu

floats = st.floats(-1e6, 1e6, allow_nan=False, allow_infinity=False)


@st.composite
def tables(draw):
    n = draw(st.integers(2, 40))
    sep = draw(st.sampled_from([",", ";", "\t", "|"]))
    header = draw(st.booleans())
    extra = draw(st.booleans())          # a column not read
    t0 = draw(st.floats(0, 1e5, allow_nan=False))
    steps = draw(st.lists(st.floats(1e-3, 1.0), min_size=n, max_size=n))
    t = t0 + np.cumsum(steps)
    rows = []
    for i in range(n):
        vals = [repr(float(t[i]))] + [repr(draw(floats)) for _ in range(3)]
        if extra:
            vals.append(draw(st.sampled_from(["x", "1", "abc", "-"])))
        rows.append(vals)
    names = ["time", "ax", "ay", "az"] + (["note"] if extra else [])
    q = dict(bom=draw(st.booleans()), comments=draw(st.integers(0, 2)),
             crlf=draw(st.booleans()), final_newline=draw(st.booleans()),
             blank_tail=draw(st.integers(0, 2)), trailing=draw(st.booleans()),
             space=draw(st.booleans()) and sep == ",")
    bad = draw(st.lists(st.tuples(st.integers(0, n), st.sampled_from(["long", "short", "cut"])),
                        max_size=3))
    return names, rows, sep, header, q, bad


def _text(names, rows, sep, header, q, bad):
    d = sep + (" " if q["space"] else "")
    lines = [f"# comment {i}" for i in range(q["comments"])]
    if header:
        lines.append(d.join(names) + (sep if q["trailing"] else ""))
    body = [d.join(r) + (sep if q["trailing"] else "") for r in rows]
    for at, kind in sorted(bad, reverse=True):
        if kind == "long":
            body.insert(at, d.join(rows[0] + ["9"]))
        elif kind == "short":
            body.insert(at, d.join(rows[0][:2]))
        else:
            body.insert(at, d.join(rows[0])[: max(1, len(d.join(rows[0])) // 2)])
    lines += body
    nl = "\r\n" if q["crlf"] else "\n"
    text = nl.join(lines) + (nl if q["final_newline"] else "") + nl * q["blank_tail"] * \
        q["final_newline"]
    return ("\ufeff" if q["bom"] else "") + text


def _whole(path, **kw):
    try:
        with reading(path, "a CSV or Parquet table"):
            return _read_imu(path, source=str(path), prof=None, **kw), None
    except InputError as exc:
        return None, str(exc)


def _chunks(path, block, **kw):
    try:
        return ImuChunks(path, block_bytes=block, **kw).record(), None
    except InputError as exc:
        return None, str(exc)


def _compare(a, b):
    np.testing.assert_array_equal(a.time, b.time)
    np.testing.assert_array_equal(a.f_b, b.f_b)
    assert list(a.time_raw) == list(b.time_raw)
    assert a.row_offset == b.row_offset
    assert (a.lines is None) == (b.lines is None)
    if a.lines is not None:
        np.testing.assert_array_equal(a.lines, b.lines)
    assert a.read_notes == b.read_notes
    assert a.read_warnings == b.read_warnings
    assert a.columns == b.columns and a.axes == b.axes


@settings(max_examples=250, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(table=tables(), block=st.integers(8, 3000), gz=st.booleans(),
       skip=st.booleans())
def test_chunks_read_what_the_whole_file_reader_reads(tmp_path, table, block, gz, skip):
    names, rows, sep, header, q, bad = table
    text = _text(names, rows, sep, header, q, bad)
    path = tmp_path / ("t.csv.gz" if gz else "t.csv")
    data = text.encode()
    path.write_bytes(gzip.compress(data) if gz else data)
    kw = dict(time_col="time" if header else "col1",
              accel_cols=None if header else ["col2", "col3", "col4"],
              gyro_cols=None, time_unit="s", accel_unit="m/s2", gyro_unit="rad/s", names=None,
              header="auto", delimiter=None, on_bad_line="skip" if skip else "error",
              time_offset_s=0.0)
    old, old_err = _whole(path, **kw)
    try:
        new, new_err = _chunks(path, block, **kw)
    except WholeFileNeeded:
        return            # left to the whole-file reader: read_imu reads it so
    assert new_err == old_err
    if old is not None:
        _compare(new, old)
        _compare(read_imu(path, **{k: v for k, v in kw.items()}), old)


def test_plain_logs_are_read_in_chunks_not_whole(tmp_path):
    """The forms of a common log go through the chunks (no WholeFileNeeded): header or
    not, BOM, comments, CRLF, trailing delimiter, ', ' separators, blank lines at the end,
    a last line without line end, lines dropped by on_bad_line='skip', gz."""
    rows = "".join(f"{i / 100!r}, {i * 0.5}, -1.5, 9.8,\r\n" for i in range(500))
    text = "\ufeff# a logger\r\ntime, ax, ay, az,\r\n" + rows + "0.0, 1\r\n" + \
        rows.replace("\r\n", "\n")[:40] + "\r\n\r\n"
    for name, data in (("a.csv", text.encode()), ("a.csv.gz", gzip.compress(text.encode()))):
        p = tmp_path / name
        p.write_bytes(data)
        rec = ImuChunks(p, on_bad_line="skip", block_bytes=300).record()
        assert rec.n == 500 + 1
        assert rec.time_raw[3] == "0.03"
        assert rec.read_notes[0].startswith("skipped 2 line(s)")


@pytest.mark.parametrize("text, reason", [
    ('time,ax\n0,"1"\n0.01,2\n', "quotes"),
    ("time,ax\n0,1\n\n0.01,2\n", "empty time"),
    ("time,ax\n0,1\n0.01,2,3\n", "refuses"),
    ("time,ax\n0,1\n0.01,x\n", "refuses"),
    ("time,ax\n0,1\n,2\n", "empty time"),
    ("time,ax\n0,1\nNA,2\n", "empty time"),
])
def test_what_the_chunks_leave_to_the_whole_file_reader(tmp_path, text, reason):
    p = tmp_path / "a.csv"
    p.write_text(text)
    with pytest.raises(WholeFileNeeded, match=reason):
        ImuChunks(p, accel_cols="ax").record()


def test_whitespace_tables_are_read_whole(tmp_path):
    p = tmp_path / "a.txt"
    p.write_text("time ax\n0 1\n0.01 2\n0.02 3\n")
    with pytest.raises(WholeFileNeeded):
        ImuChunks(p, accel_cols="ax")
    assert read_imu(p, accel_cols="ax").n == 3


@pytest.mark.parametrize("kind", ["float", "int_ns", "naive_ms", "berlin_us", "text", "decimal"])
@pytest.mark.parametrize("rows", [1, 3, 1000])
def test_parquet_batches_read_as_a_whole(tmp_path, kind, rows):
    rng = np.random.default_rng(0)
    n = 2500
    base = 1_700_000_000_000_000 + np.arange(n, dtype=np.int64) * 10_000
    time = {"float": pa.array(base / 1e6),
            "int_ns": pa.array(base * 1000),
            "naive_ms": pa.array(base // 1000, pa.timestamp("ms")),
            "berlin_us": pa.array(base, pa.timestamp("us", "Europe/Berlin")),
            "text": pa.array([repr(float(x)) for x in base / 1e6]),
            "decimal": pa.array(base / 1e6).cast(pa.decimal128(20, 6))}[kind]
    f = rng.normal(size=(n, 3))
    p = tmp_path / "a.parquet"
    pq.write_table(pa.table({"time": time, "ax": f[:, 0],
                             "ay": pa.array(f[:, 1]).dictionary_encode(),
                             "az": pa.array(f[:, 2]).cast(pa.float32())}), p, row_group_size=700)
    unit = "ns" if kind == "int_ns" else "s"
    old = _read_imu(p, source=str(p), prof=None, time_col="time", accel_cols=None,
                    accel_unit="m/s2", time_unit=unit, gyro_cols=None, gyro_unit="rad/s",
                    names=None, header="auto", delimiter=None, on_bad_line="error",
                    time_offset_s=0.0)
    new = ImuChunks(p, time_unit=unit, batch_rows=rows).record()
    _compare(new, old)


@pytest.mark.parametrize("suffix", [".csv", ".csv.gz", ".parquet"])
def test_table_writer_writes_the_bytes_of_one_writer(tmp_path, suffix):
    """TableWriter in its thread: the file reads back as the columns (a Parquet float column
    written without a dictionary), and a CSV holds the bytes of pyarrow's CSVWriter on the
    same chunks (text, NaN, integers, tiny and huge numbers)."""
    import gzip

    import pyarrow as pa
    import pyarrow.csv as pacsv
    import pyarrow.parquet as pq

    from inscomp.io.table import TableWriter

    rng = np.random.default_rng(3)
    n = 70_007
    cols = {"time": pa.array([repr(i / 100) for i in range(n)]),
            "v": rng.normal(size=n) * 1e-7,
            "p": np.where(rng.random(n) < 0.01, np.nan, rng.normal(size=n) * 1e5),
            "segment": np.arange(n) // 1000}
    small = {k: v[:10] for k, v in cols.items()}
    path = tmp_path / f"out{suffix}"
    with TableWriter(path, list(cols), background=True) as w:
        w.write(cols)
        w.write(small)
        w.write(cols)
    tab = pa.table(cols)
    if suffix == ".parquet":
        back = pq.read_table(path)
        want = pa.concat_tables([tab, pa.table(small), tab])
        for name in cols:     # Table.equals calls NaN unequal: compare the bits
            a, b = back.column(name).combine_chunks(), want.column(name).combine_chunks()
            if name in ("v", "p"):
                assert a.to_numpy().tobytes() == b.to_numpy().tobytes()
            else:
                assert a.equals(b)
        meta = pq.ParquetFile(path).metadata.row_group(0)
        assert "RLE_DICTIONARY" not in meta.column(1).encodings
        assert "RLE_DICTIONARY" in meta.column(3).encodings
        return
    sink = pa.BufferOutputStream()
    sink.write(b"time,v,p,segment\n")
    ref = pacsv.CSVWriter(sink, tab.schema,
                          write_options=pacsv.WriteOptions(include_header=False,
                                                           quoting_style="none"))
    for t in (tab, pa.table(small), tab):
        ref.write(t)
    ref.close()
    got = gzip.open(path).read() if suffix.endswith(".gz") else path.read_bytes()
    assert got == sink.getvalue().to_pybytes()
