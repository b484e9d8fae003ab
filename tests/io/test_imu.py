"""The IMU table reader and the writer at the edge: every bad input gets a clear error naming
the column and the line (what validation then checks: ``tests/validate/test_policies.py``)."""

import gzip

import numpy as np
import pandas as pd
import pytest

from inscomp.errors import InputError
from inscomp.io import parse_accel_cols, read_imu, write_table


def _csv(tmp_path, text, name="in.csv"):
    p = tmp_path / name
    p.write_text(text)
    return p


def _good(n=50, dt=0.01):
    t = np.arange(n) * dt
    return "time,ax,ay,az\n" + "".join(f"{ti:.2f},{0.1 * i},0.2,-9.8\n" for i, ti in enumerate(t))


def test_reads_plain_gz_and_parquet_identically(tmp_path):
    p = _csv(tmp_path, _good())
    gz = tmp_path / "in.csv.gz"
    gz.write_bytes(gzip.compress(p.read_bytes()))
    df = pd.read_csv(p)
    df.to_parquet(tmp_path / "in.parquet")
    recs = [read_imu(x) for x in (p, gz, tmp_path / "in.parquet")]
    for r in recs[1:]:
        np.testing.assert_array_equal(r.f_b, recs[0].f_b)
        np.testing.assert_array_equal(r.time, recs[0].time)
    assert recs[0].axes == ("x", "y", "z")
    assert recs[0].time_raw[3] == "0.03"  # the file's own text


def test_units_and_mapping(tmp_path):
    p = _csv(tmp_path, "t_ms;acc_up\n0;1.0\n10;1.0\n20;1.0\n")
    r = read_imu(p, time_col="t_ms", accel_cols=["z=acc_up"], accel_unit="g", time_unit="ms")
    assert r.axes == ("z",)
    np.testing.assert_allclose(r.time, [0, 0.01, 0.02])
    np.testing.assert_allclose(r.f_b[:, 0], 9.80665)


def test_write_read_round_trip_keeps_every_bit(tmp_path, rng):
    x = rng.normal(size=100)
    write_table(tmp_path / "o.csv", {"time": np.arange(100) * 0.01, "ax": x})
    back = pd.read_csv(tmp_path / "o.csv")
    np.testing.assert_array_equal(back["ax"].to_numpy(), x)


def test_failed_write_leaves_no_file(tmp_path):
    with pytest.raises(InputError, match="column names"):
        write_table(tmp_path / "o.csv", {"a,b": np.zeros(3)})
    assert list(tmp_path.iterdir()) == []


def test_missing_file(tmp_path):
    with pytest.raises(InputError, match="no such file"):
        read_imu(tmp_path / "nope.csv")


def test_empty_file(tmp_path):
    with pytest.raises(InputError, match="empty file"):
        read_imu(_csv(tmp_path, ""))


def test_header_only(tmp_path):
    with pytest.raises(InputError, match="expected data rows after the header"):
        read_imu(_csv(tmp_path, "time,ax\n"))


def test_missing_time_column(tmp_path):
    with pytest.raises(InputError, match="expected time column 'time'"):
        read_imu(_csv(tmp_path, "t,ax\n0,1\n"))


def test_missing_accel_column(tmp_path):
    with pytest.raises(InputError, match="expected acceleration column 'acc' for axis x"):
        read_imu(_csv(tmp_path, "time,ax\n0,1\n"), accel_cols=["acc"])


def test_no_accel_columns(tmp_path):
    with pytest.raises(InputError, match="expected acceleration columns ax, ay and/or az"):
        read_imu(_csv(tmp_path, "time,foo\n0,1\n"))


def test_text_in_a_number_column_names_column_and_line(tmp_path):
    text = _good().replace("0.05,0.5,", "0.05,oops,")
    with pytest.raises(InputError, match=r"column 'ax': expected a number, got 'oops' at line 7"):
        read_imu(_csv(tmp_path, text))


def test_text_in_the_time_column(tmp_path):
    text = _good().replace("0.05,0.5,", "noon,0.5,")
    with pytest.raises(InputError, match=r"column 'time': expected a number, got 'noon' at line 7"):
        read_imu(_csv(tmp_path, text))


def test_ragged_line(tmp_path):
    text = _good().replace("0.05,0.5,0.2,-9.8", "0.05,0.5,0.2,-9.8,7")
    with pytest.raises(InputError, match="line 7: expected 4 fields, got 5"):
        read_imu(_csv(tmp_path, text))


def test_unknown_unit(tmp_path):
    with pytest.raises(InputError, match="expected accel_unit in"):
        read_imu(_csv(tmp_path, _good()), accel_unit="ft/s2")


def test_accel_cols_parsing():
    assert parse_accel_cols(["a1", "a2"], ["a1", "a2"]) == {"x": "a1", "y": "a2"}
    assert parse_accel_cols("z=up,x=fwd", ["up", "fwd"]) == {"x": "fwd", "z": "up"}
    with pytest.raises(InputError, match="mapped twice"):
        parse_accel_cols(["x=a", "x=b"], ["a", "b"])



def test_without_the_time_text_the_samples_are_the_same(tmp_path):
    """read_imu(keep_time_raw=False): the same samples, no time text kept."""
    p = tmp_path / "imu.csv"
    t = 0.01 * np.arange(1, 2001)
    rows = [f"{a!r},{0.1 * a!r},{-9.8 + a * 1e-3!r},{a * 1e-4!r}" for a in t.tolist()]
    p.write_text("time,ax,ay,az\n" + "\n".join(rows) + "\n")
    kept = read_imu(p)
    bare = read_imu(p, keep_time_raw=False)
    assert kept.time_raw is not None and len(kept.time_raw) == 2000
    assert bare.time_raw is None
    assert bare.time.tobytes() == kept.time.tobytes()
    assert bare.f_b.tobytes() == kept.f_b.tobytes()
    assert (bare.row_offset, bare.lines) == (kept.row_offset, kept.lines)


def test_the_time_text_kept_as_arrow_is_the_same_text(tmp_path):
    """read_imu(keep_time_raw="arrow"): the time text as the Arrow array read (no Python
    strings), the same samples; a slice or a mask selects it as the numpy form; written back
    it gives the file's own text, byte for byte as the numpy form does."""
    import pyarrow as pa

    from inscomp.io import write_table

    p = tmp_path / "imu.csv"
    t = 0.01 * np.arange(1, 2001)
    rows = [f"{a!r},{0.1 * a!r},{-9.8 + a * 1e-3!r},{a * 1e-4!r}" for a in t.tolist()]
    p.write_text("time,ax,ay,az\n" + "\n".join(rows) + "\n")
    kept = read_imu(p)
    arrow = read_imu(p, keep_time_raw="arrow")
    assert isinstance(arrow.time_raw, pa.Array)
    assert arrow.time_raw.to_pylist() == list(kept.time_raw)
    assert arrow.time.tobytes() == kept.time.tobytes()
    assert arrow.f_b.tobytes() == kept.f_b.tobytes()
    mask = np.arange(2000) % 3 == 0
    for index in (slice(10, 500), mask):
        assert arrow.select(index).time_raw.to_pylist() == list(kept.select(index).time_raw)
    for rec, name in ((kept, "a.csv"), (arrow, "b.csv")):
        write_table(tmp_path / name, {"time": rec.time_raw, "ax": rec.f_b[:, 0]})
    assert (tmp_path / "a.csv").read_bytes() == (tmp_path / "b.csv").read_bytes()
    assert (tmp_path / "b.csv").read_text().splitlines()[1].split(",")[0] == repr(float(t[0]))
