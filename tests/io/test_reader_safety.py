"""Data safety of the readers (issue 8): what happens to a file between disk and a record.

One test per defect found by the adversarial review (each failed before the fix), then
property tests: random corruptions of a small valid CSV and a small Parquet file through
:func:`load_imu` and :func:`inspect_file` give either a valid result or an
:class:`InscompError` whose one-line message names the file and shows no internals --
never another exception. Tolerances are written in the units they bound.
"""

import gzip
import warnings
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from inscomp.errors import InputError, InscompError, shown
from inscomp.io import (
    imu_columns,
    parse_accel_cols,
    parse_time,
    read_gnss,
    read_gnss_csv,
    read_imu,
    read_nmea,
    read_rtklib_pos,
    read_table,
    read_ubx,
    sniff_layout,
    write_table,
)
from inscomp.validate import inspect_file, load_imu
from inscomp_testing.tables import instants

N = 300          # rows of the test files
DT = 0.01        # [s]
#: text that must never reach a user
INTERNALS = ("Traceback", "np.float64", "np.str_", "<object", "object at 0x", "dtype(",
             "C error", "Error tokenizing", "pyarrow.lib")


def _samples(n=N, seed=0):
    rng = np.random.default_rng(seed)
    t = np.round(np.arange(n) * DT, 2)
    f = rng.normal(0.0, 0.02, (n, 3))
    f[:, 2] += -9.81
    return t, np.round(f, 6)


def _csv_text(t, f, *, sep=",", header=("time", "ax", "ay", "az"), end="", bom=False,
              quote=False):
    names = [f'"{h}"' for h in header] if quote else list(header)
    lines = [sep.join(names) + end]
    lines += [sep.join([repr(float(a)) for a in (ti, *fi)]) + end
              for ti, fi in zip(t, f, strict=True)]
    return ("\ufeff" if bom else "") + "\n".join(lines) + "\n"


def _write(path: Path, text: str) -> Path:
    if path.name.endswith(".gz"):
        with gzip.open(path, "wt", encoding="utf-8", newline="") as fh:
            fh.write(text)
    else:
        path.write_text(text, encoding="utf-8", newline="")
    return path


def _clear(exc: BaseException, path) -> str:
    """The message of an error about ``path``: one line, the file named once, no internals."""
    message = str(exc)
    assert isinstance(exc, InscompError), f"{type(exc).__name__}: {message}"
    assert message and "\n" not in message, message
    assert message.startswith(f"{path}: "), message
    assert message.count(Path(str(path)).name) == 1, message   # named once
    for bad in INTERNALS:
        assert bad not in message, message
    return message


# ---- 1. CSV quirks: the same numbers as the clean file -------------------------------------

QUIRKS = {
    "trailing comma": dict(end=","),
    "comma space": dict(sep=", "),
    "utf-8 bom": dict(bom=True),
    "quoted header holding the delimiter": dict(header=("Time [s]", "ACC, surge [m/s2]",
                                                        "ACC, sway [m/s2]", "ACC, heave [m/s2]"),
                                                quote=True),
}


@pytest.mark.parametrize("suffix", [".csv", ".csv.gz"])
@pytest.mark.parametrize("quirk", sorted(QUIRKS))
def test_csv_quirks_read_the_numbers_of_the_clean_file(tmp_path, quirk, suffix):
    t, f = _samples()
    clean = read_imu(_write(tmp_path / f"clean{suffix}", _csv_text(t, f)))
    opts = QUIRKS[quirk]
    p = _write(tmp_path / f"quirk{suffix}", _csv_text(t, f, **opts))
    kw = {}
    if "header" in opts:
        kw = dict(time_col="Time [s]", accel_cols="ACC, surge [m/s2],ACC, sway [m/s2],"
                                                  "ACC, heave [m/s2]")
    rec = read_imu(p, **kw)
    np.testing.assert_array_equal(rec.time, clean.time)     # bit for bit
    np.testing.assert_array_equal(rec.f_b, clean.f_b)
    np.testing.assert_array_equal(load_imu(p, **kw).record.f_b, clean.f_b)
    s = inspect_file(p).summary
    assert s["rows"] == N and len(s["columns"]) == 4, s["columns"]
    assert s["time"]["rate_hz"] == pytest.approx(1 / DT, rel=1e-9)


@pytest.mark.parametrize("policy", ["error", "skip"])
def test_a_delimiter_ending_the_header_or_the_rows_alone_is_no_column(tmp_path, policy):
    t, f = _samples(20)
    text = _csv_text(t, f)
    head, _, body = text.partition("\n")
    for variant in (head + ",\n" + body, head + "\n" + body.replace("\n", ",\n")):
        rec = read_imu(_write(tmp_path / "v.csv", variant), on_bad_line=policy)
        np.testing.assert_array_equal(rec.f_b, f)            # all 20 rows, bit for bit
    lines = text.replace("\n", ",\n").splitlines(keepends=True)
    lines[6] = lines[6].replace(",\n", ",7\n")                     # line 7
    p = _write(tmp_path / "junk.csv", "".join(lines))
    with pytest.raises(InputError) as e:   # a value in the unnamed field is not dropped
        read_imu(p)
    assert "line 7: expected an empty field after the last column" in _clear(e.value, p)


def test_a_quoted_name_holding_a_comma_can_be_given_quoted_or_as_it_is(tmp_path):
    t, f = _samples(20)
    p = _write(tmp_path / "q.csv", _csv_text(t, f, header=("t", "ACC, heave", "ay", "az"),
                                              quote=True))
    a = read_imu(p, time_col="t", accel_cols="z=ACC, heave")
    b = read_imu(p, time_col="t", accel_cols='"ACC, heave"')
    np.testing.assert_array_equal(a.f_b[:, 0], f[:, 0])
    assert a.axes == ("z",) and b.axes == ("x",)
    np.testing.assert_array_equal(b.f_b[:, 0], f[:, 0])


@pytest.mark.parametrize("suffix", [".csv", ".csv.gz"])
def test_duplicate_column_names_are_refused_naming_both_fields(tmp_path, suffix):
    t, f = _samples(20)
    p = _write(tmp_path / f"dup{suffix}", _csv_text(t, f, header=("time", "ax", "ay", "ax")))
    for read in (read_imu, inspect_file, read_table, sniff_layout):
        with pytest.raises(InputError) as e:
            read(p)
        assert r"column 'ax' appears twice (fields 2 and 4)" in _clear(e.value, p)


def test_duplicate_column_names_in_parquet_are_refused(tmp_path):
    p = tmp_path / "dup.parquet"
    t, f = _samples(20)
    pq.write_table(pa.Table.from_arrays([pa.array(t), pa.array(f[:, 0]), pa.array(f[:, 1])],
                                        names=["time", "ax", "ax"]), p)
    for read in (read_imu, inspect_file):
        with pytest.raises(InputError) as e:
            read(p)
        assert "column 'ax' appears twice (fields 2 and 3)" in _clear(e.value, p)


# ---- 2. Parquet with text, nullable, dictionary and other types ----------------------------

def _parquet(path, **columns):
    pq.write_table(pa.table(columns), path)
    return path


def test_parquet_numbers_stored_as_text_are_refused_naming_column_and_type(tmp_path):
    t, f = _samples(20)
    p = _parquet(tmp_path / "s.parquet", time=t, ax=pa.array([repr(x) for x in f[:, 0]]))
    for read in (read_imu, load_imu):
        with pytest.raises(InputError) as e:
            read(p)
        assert "column 'ax': expected numbers, got text (Parquet type string)" in \
            _clear(e.value, p)


def test_parquet_nullable_numbers_read_and_a_null_is_refused_naming_column_and_row(tmp_path):
    t, f = _samples(20)
    ax = pd.array(f[:, 0], dtype="Float64")
    ax[7] = pd.NA
    p = tmp_path / "n.parquet"
    pd.DataFrame({"time": t, "ax": ax, "ay": pd.array(np.arange(20), dtype="Int64")}) \
        .to_parquet(p)
    rec = read_imu(p)
    assert np.isnan(rec.f_b[7, 0]) and np.all(np.isfinite(np.delete(rec.f_b, 7, axis=0)))
    np.testing.assert_array_equal(rec.f_b[:, 1], np.arange(20.0))
    with pytest.raises(InputError) as e:
        load_imu(p)
    assert "column 'ax': expected a finite number, got nan at index 7" in _clear(e.value, p)
    assert inspect_file(p).summary["nan_or_inf"]["ax"] == 1


def test_parquet_null_in_the_time_column_names_column_and_row(tmp_path):
    t, _ = _samples(20)
    p = tmp_path / "n.parquet"
    pq.write_table(pa.table({"time": pa.array([None if i == 3 else x for i, x in enumerate(t)],
                                              pa.float64()), "ax": np.zeros(20)}), p)
    with pytest.raises(InputError) as e:
        read_imu(p)
    assert "column 'time': expected a value, got an empty value (null) at index 3" in \
        _clear(e.value, p)


def test_parquet_dictionary_numbers_read_and_booleans_are_refused(tmp_path):
    t, f = _samples(20)
    p = _parquet(tmp_path / "d.parquet", time=t, ax=pa.array(f[:, 0]).dictionary_encode())
    np.testing.assert_array_equal(read_imu(p).f_b[:, 0], f[:, 0])
    p = _parquet(tmp_path / "b.parquet", time=t, ax=pa.array(f[:, 0] > 0))
    with pytest.raises(InputError) as e:
        read_imu(p)
    assert "column 'ax': expected numbers, got booleans (Parquet type bool)" in \
        _clear(e.value, p)


# ---- 3. Time zones: the true instant, and written back as the same instants ----------------

ZONES = ["Europe/Berlin", "America/New_York", "+05:30", "UTC", "Asia/Tokyo"]


@pytest.mark.parametrize("unit", ["s", "ms", "us", "ns"])
@pytest.mark.parametrize("zone", ZONES)
def test_zone_aware_parquet_time_gives_utc_seconds(tmp_path, zone, unit):
    step = {"s": 1, "ms": 10, "us": 10_000, "ns": 10_000_000}[unit]   # 1 s or 10 ms
    start = 1_711_846_000 * {"s": 1, "ms": 10**3, "us": 10**6, "ns": 10**9}[unit]
    counts = start + step * np.arange(50, dtype=np.int64)   # across the 2024-03-31 DST switch
    p = tmp_path / "tz.parquet"
    pq.write_table(pa.table({"time": pa.array(counts, pa.timestamp(unit, tz=zone)),
                             "ax": np.zeros(50)}), p)
    rec = read_imu(p)
    divisor = {"s": 1, "ms": 1e3, "us": 1e6, "ns": 1e9}[unit]
    np.testing.assert_allclose(rec.time, counts / divisor, rtol=0, atol=1e-6)   # [s]
    assert not rec.read_notes                   # a zone is not "taken as UTC"


@pytest.mark.parametrize("out", ["o.parquet", "o.csv", "o.csv.gz"])
def test_berlin_time_written_back_denotes_the_same_instants(tmp_path, out):
    stamps = pd.date_range("2024-03-31T00:30", periods=400, freq="30s",
                           tz="Europe/Berlin").as_unit("ns")
    p = tmp_path / "berlin.parquet"
    pq.write_table(pa.table({"time": pa.array(stamps), "ax": np.zeros(400)}), p)
    assert pq.read_schema(p).field("time").type == pa.timestamp("ns", tz="Europe/Berlin")
    rec = read_imu(p)
    np.testing.assert_allclose(rec.time, stamps.asi8 / 1e9, rtol=0, atol=1e-6)   # [s]
    write_table(tmp_path / out, imu_columns(rec))
    if out.endswith(".parquet"):
        col = pq.read_table(tmp_path / out).column("time")
    else:
        col = pa.array(pd.read_csv(tmp_path / out, dtype={"time": str})["time"])
        assert col[0].as_py() == "2024-03-31T00:30:00.000000000+01:00"      # winter, then
        assert col[399].as_py().endswith("+02:00")                          # summer time
    np.testing.assert_array_equal(instants(col), stamps.asi8)             # [ns], exact
    np.testing.assert_allclose(read_imu(tmp_path / out).time, rec.time, rtol=0, atol=1e-6)


def test_naive_timestamps_are_taken_as_utc_with_a_note_and_keep_their_type(tmp_path):
    stamps = pd.date_range("2025-01-01T10:00", periods=20, freq="10ms").as_unit("ms")
    p = tmp_path / "naive.parquet"
    pq.write_table(pa.table({"time": pa.array(stamps), "ax": np.zeros(20)}), p)
    val = load_imu(p)
    np.testing.assert_allclose(val.record.time, stamps.asi8 / 1e3, rtol=0, atol=1e-6)  # [s]
    assert "column 'time' holds date-times without a time zone" in val.notes[0]
    assert "taken as UTC" in val.notes[0]
    write_table(tmp_path / "o.parquet", imu_columns(val.record))
    assert pq.read_schema(tmp_path / "o.parquet").field("time").type == pa.timestamp("ms")


def test_naive_iso_text_is_taken_as_utc_with_a_note_and_offsets_are_honoured(tmp_path):
    naive = "time,ax\n" + "".join(f"2025-08-28T10:00:00.{i:02d},1\n" for i in range(10))
    val = load_imu(_write(tmp_path / "n.csv", naive))
    assert any("without a time zone: taken as UTC" in n for n in val.notes)
    zoned = naive.replace(",1\n", "+02:00,1\n")
    rec = read_imu(_write(tmp_path / "z.csv", zoned))
    np.testing.assert_allclose(rec.time - val.record.time, -7200.0, rtol=0, atol=1e-6)  # [s]
    assert not rec.read_notes


# ---- 4. Damaged files: one clear error naming the file, in every reader ---------------------

def _damaged(tmp_path, kind):
    t, f = _samples(2000)
    text = _csv_text(t, f)
    if kind == "truncated gz":
        raw = gzip.compress(text.encode())
        p = tmp_path / "in.csv.gz"
        p.write_bytes(raw[: len(raw) // 2])
    elif kind == "corrupt gz":
        raw = bytearray(gzip.compress(text.encode()))
        raw[len(raw) // 2: len(raw) // 2 + 64] = bytes(64)
        p = tmp_path / "in.csv.gz"
        p.write_bytes(bytes(raw))
    elif kind == "binary garbage":
        p = tmp_path / "in.csv"
        p.write_bytes(np.random.default_rng(1).integers(0, 256, 4000, dtype=np.uint8).tobytes())
    elif kind == "empty":
        p = tmp_path / "in.csv"
        p.write_bytes(b"")
    elif kind == "empty gz":
        p = tmp_path / "in.csv.gz"
        p.write_bytes(gzip.compress(b""))
    else:   # header only
        p = tmp_path / "in.csv"
        p.write_text("time,ax,ay,az\n")
    return p


DAMAGE = ["truncated gz", "corrupt gz", "binary garbage", "empty", "empty gz", "header only"]
READERS = {"read_table": read_table, "read_imu": read_imu, "load_imu": load_imu,
           "inspect_file": inspect_file, "sniff_layout": sniff_layout, "read_gnss": read_gnss,
           "read_gnss_csv": read_gnss_csv}


@pytest.mark.parametrize("reader", sorted(READERS))
@pytest.mark.parametrize("kind", DAMAGE)
def test_a_damaged_file_is_one_clear_error_naming_it(tmp_path, kind, reader):
    p = _damaged(tmp_path, kind)
    with pytest.raises(InputError) as e:
        READERS[reader](p)
    message = _clear(e.value, p)
    expected = {"truncated gz": "compressed stream that ends early (truncated file)",
                "corrupt gz": "damaged compressed stream", "binary garbage": "binary data",
                "empty": "empty file", "empty gz": "empty file",
                "header only": "expected data rows after the header, got none"}[kind]
    assert expected in message, message


@pytest.mark.parametrize("kind", ["binary garbage", "empty", "truncated gz"])
def test_gnss_logs_that_are_damaged_name_the_file(tmp_path, kind):
    p = _damaged(tmp_path, kind)
    for suffix, read in ((".pos", read_rtklib_pos), (".nmea", read_nmea), (".ubx", read_ubx)):
        q = p.with_name(p.name.replace(".csv", suffix))
        p.rename(q)
        with pytest.raises(InputError) as e:
            read(q)
        _clear(e.value, q)
        q.rename(p)


def test_the_file_is_named_once_as_the_user_spelled_it(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    Path("in.csv").write_text("time,ax\n0,1\n0.01,x\n")
    for path in ("./in.csv", Path("in.csv")):
        with pytest.raises(InputError) as e:
            read_imu(path)
        assert _clear(e.value, path).endswith("column 'ax': expected a number, got 'x' at line 3")


# ---- 5. --accel-cols that cannot be meant ---------------------------------------------------

@pytest.mark.parametrize("spec,expected", [
    ("ax,ax,ax", "column 'ax' is given for axes x and y; expected a different column for each"),
    ("x=ax,z=-ax", "column 'ax' is given for axes x and z"),
    ("z=time", "column 'time' is the time column; expected an acceleration column for axis z"),
    ("ax,,az", "item 2 is empty; expected a column name for axis y"),
    ("x=", "item 1 is empty"),
    ("ax,ay,az,ax", "expected 1 to 3 acceleration columns (for x, y, z), comma separated, got 4"),
])
def test_accel_cols_that_cannot_be_meant_are_refused_quoting_the_option(tmp_path, spec, expected):
    p = _write(tmp_path / "in.csv", _csv_text(*_samples(20)))
    with pytest.raises(InputError) as e:
        read_imu(p, accel_cols=spec)
    message = _clear(e.value, p)
    assert f"--accel-cols '{spec}': " in message and expected in message, message
    with pytest.raises(InputError):
        parse_accel_cols(spec, ["time", "ax", "ay", "az"], time_col="time")


def test_gyro_cols_that_cannot_be_meant_are_refused(tmp_path):
    p = _write(tmp_path / "in.csv", _csv_text(*_samples(20), header=("time", "ax", "gy", "gz")))
    for spec, expected in (("gy,gy,gz", "column 'gy' is given for axes x and y"),
                           ("ax,gy,gz", "column 'ax' is an acceleration column"),
                           ("time,gy,gz", "column 'time' is the time column")):
        with pytest.raises(InputError) as e:
            read_imu(p, accel_cols="ax", gyro_cols=spec)
        assert f"--gyro-cols '{spec}': " in _clear(e.value, p) and expected in str(e.value)


# ---- 6. no internals in messages ------------------------------------------------------------

def test_messages_show_values_as_a_user_reads_them(tmp_path):
    with pytest.raises(InputError) as e:   # numpy text array: no np.str_(...)
        parse_time(np.array(["0.0", "zero"]), "s")
    assert str(e.value) == "column 'time': expected a number, got 'zero' at index 1"
    long_field = "9" * 30 + "x" * 300
    p = _write(tmp_path / "long.csv", f"time,ax\n0,1\n0.01,{long_field}\n")
    with pytest.raises(InputError) as e:
        read_imu(p)
    assert len(_clear(e.value, p)) < 200 and "..." in str(e.value)          # cut
    p = tmp_path / "bin.csv"
    p.write_bytes(b"time,ax\n0,1\n0.01,1\x01\x02\n0.02,1\n")
    with pytest.raises(InputError) as e:
        read_imu(p)
    assert f"got {shown(chr(49) + chr(1) + chr(2))} at line 3" in _clear(e.value, p)  # escaped
    p = _write(tmp_path / "g.csv", "time,lat_deg,lon_deg,height_m\n1,50,8,100\n0.5,50,8,100\n")
    with pytest.raises(InputError) as e:
        read_gnss_csv(p)
    assert "got 0.5 after 1.0 at line 3" in _clear(e.value, p)


# ---- 7. property tests: corrupted CSV and Parquet -------------------------------------------

SETTINGS = settings(max_examples=100, deadline=None,
                    suppress_health_check=[HealthCheck.function_scoped_fixture,
                                           HealthCheck.too_slow])
LENIENT = dict(on_bad_line="skip", on_gap="interpolate", on_unsorted="sort",
               on_duplicate="drop", on_jitter="nominal")


def _outcome(read, path):
    """``read(path)``: a result, or an InscompError with a clear message (else the test fails);
    a raw numpy warning is a failure too."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error", RuntimeWarning)
            return read(path)
    except InscompError as exc:
        _clear(exc, path)
        return None


@st.composite
def corrupted_csv(draw):
    t, f = _samples(12, seed=draw(st.integers(0, 3)))
    raw = bytearray(_csv_text(t, f).encode())
    ops = draw(st.lists(st.sampled_from(["cut", "byte", "duplicate", "swap", "bom", "trailing",
                                         "spaces", "empty field", "nul", "gz cut"]),
                        min_size=1, max_size=3))
    gz_cut = None
    for op in ops:
        lines = bytes(raw).split(b"\n")
        i = draw(st.integers(0, max(len(lines) - 2, 0)))
        if op == "cut":
            raw = raw[:draw(st.integers(0, len(raw)))]
        elif op == "byte" and raw:
            raw[draw(st.integers(0, len(raw) - 1))] = draw(st.integers(0, 255))
        elif op == "duplicate":
            lines.insert(i, lines[i])
            raw = bytearray(b"\n".join(lines))
        elif op == "swap":
            j = draw(st.integers(0, max(len(lines) - 2, 0)))
            lines[i], lines[j] = lines[j], lines[i]
            raw = bytearray(b"\n".join(lines))
        elif op == "bom":
            raw = bytearray(b"\xef\xbb\xbf") + raw
        elif op == "trailing":
            raw = bytearray(b"\n".join(ln + b"," if ln else ln for ln in lines))
        elif op == "spaces":
            raw = raw.replace(b",", b", ")
        elif op == "empty field":
            fields = lines[i].split(b",")
            fields[draw(st.integers(0, len(fields) - 1))] = b""
            lines[i] = b",".join(fields)
            raw = bytearray(b"\n".join(lines))
        elif op == "nul":
            pos = draw(st.integers(0, len(raw)))
            raw[pos:pos] = b"\x00" * draw(st.integers(1, 3))
        else:
            gz_cut = draw(st.floats(0.0, 1.0))
    return bytes(raw), gz_cut


@SETTINGS
@given(case=corrupted_csv(), lenient=st.booleans())
def test_corrupted_csv_gives_a_result_or_a_clear_error(tmp_path_factory, case, lenient):
    raw, gz_cut = case
    folder = tmp_path_factory.mktemp("csv")
    if gz_cut is None:
        path = folder / "in.csv"
        path.write_bytes(raw)
    else:
        packed = gzip.compress(raw)
        path = folder / "in.csv.gz"
        path.write_bytes(packed[: int(gz_cut * len(packed))])
    val = _outcome(lambda p: load_imu(p, **(LENIENT if lenient else {})), path)
    if val is not None:
        for seg in val.segments:
            assert np.all(np.diff(seg.time) > 0) and np.all(np.isfinite(seg.f_b))
    _outcome(inspect_file, path)


@st.composite
def corrupted_parquet(draw):
    t, f = _samples(12, seed=draw(st.integers(0, 3)))
    cols = {"time": pa.array(t), "ax": pa.array(f[:, 0]), "ay": pa.array(f[:, 1]),
            "az": pa.array(f[:, 2])}
    zone = None
    for op in draw(st.lists(st.sampled_from(["text", "nullable", "dictionary", "tz time",
                                             "naive time", "int time", "all null", "bool"]),
                            min_size=1, max_size=3)):
        c = draw(st.sampled_from(["ax", "ay", "az", "time"]))
        if op == "text":
            cols[c] = pa.array([str(v) for v in cols[c].to_pylist()])
        elif op == "nullable":
            coded = pa.types.is_dictionary(cols[c].type)   # pyarrow builds no dictionary of
            plain = cols[c].dictionary_decode() if coded else cols[c]   # timestamps from lists
            values = plain.to_pylist()
            for k in draw(st.lists(st.integers(0, 11), max_size=3)):
                values[k] = None
            cols[c] = pa.array(values, plain.type)
            if coded:
                cols[c] = cols[c].dictionary_encode()
        elif op == "dictionary":
            cols[c] = cols[c].dictionary_encode()
        elif op == "tz time":
            unit = draw(st.sampled_from(["s", "ms", "us", "ns"]))
            zone = draw(st.sampled_from(ZONES))
            per = {"s": 1, "ms": 10**3, "us": 10**6, "ns": 10**9}[unit]
            step = max(1, per // 100)
            cols["time"] = pa.array(1_711_846_000 * per + step * np.arange(12, dtype=np.int64),
                                    pa.timestamp(unit, tz=zone))
        elif op == "naive time":
            cols["time"] = pa.array(np.arange(12, dtype=np.int64) * 10, pa.timestamp("ms"))
        elif op == "int time":
            cols["time"] = pa.array(np.arange(12, dtype=np.int64) * 10)
        elif op == "all null":
            cols[c] = pa.nulls(12, pa.float64())
        else:
            cols[c] = pa.array(np.arange(12) % 2 == 0)
    return pa.table(cols), zone


@SETTINGS
@given(case=corrupted_parquet(), lenient=st.booleans())
def test_corrupted_parquet_gives_a_result_or_a_clear_error(tmp_path_factory, case, lenient):
    table, zone = case
    path = tmp_path_factory.mktemp("pq") / "in.parquet"
    pq.write_table(table, path)
    val = _outcome(lambda p: load_imu(p, time_unit="ms" if pa.types.is_integer(
        table.schema.field("time").type) else "s", **(LENIENT if lenient else {})), path)
    t = table.column("time")
    if val is not None and pa.types.is_timestamp(t.type) and t.null_count == 0:
        per = {"s": 1, "ms": 1e3, "us": 1e6, "ns": 1e9}[t.type.unit]   # the true instants
        want = np.asarray(t.cast(pa.int64()).to_numpy()) / per
        kept = val.segments[0].time[val.keep[0]]
        assert np.all(np.isin(np.round(kept, 6), np.round(want, 6))), (zone, kept[:3], want[:3])
    _outcome(inspect_file, path)
