"""``inscomp navigate`` through the IMU file in chunks: the same NAV.csv, byte for byte, as
the whole-record path, whatever the chunks of the reader and of the writer; a bad row in the
last chunk leaves no output."""

from contextlib import ExitStack
from unittest import mock

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import inscomp.cli.nav as cli_nav
import inscomp.io.chunked as ch

_SHORT = """
[gnss]
outages_s = []
[[route]]
kind = "wait"
duration_s = 12.0
[[route]]
kind = "speed"
to_m_s = 4.0
duration_s = 4.0
[[route]]
kind = "turn"
angle_deg = 60.0
duration_s = 6.0
[[route]]
kind = "straight"
duration_s = 8.0
"""


@pytest.fixture(scope="module")
def sim(tmp_path_factory, cli):
    import pyarrow.csv as pacsv
    import pyarrow.parquet as pq

    root = tmp_path_factory.mktemp("navchunk")
    cfg = root / "short.toml"
    cfg.write_text(_SHORT)
    code, _, err = cli("simulate", "agv-terminal", "--seed", "3", "--config", cfg, "--out",
                       root / "sim", "--quiet")
    assert code == 0, err
    sim = root / "sim"
    pq.write_table(pacsv.read_csv(sim / "imu.csv"), sim / "imu.parquet")
    return sim


def _chunks(block_bytes, batch_rows, write_rows):
    stack = ExitStack()
    stack.enter_context(mock.patch.object(ch, "BLOCK_BYTES", block_bytes))
    stack.enter_context(mock.patch.object(ch, "BATCH_ROWS", batch_rows))
    stack.enter_context(mock.patch.object(cli_nav, "WRITE_ROWS", write_rows))
    return stack


def _whole(cli, *args):
    with mock.patch.object(cli_nav, "imu_table_chunks", lambda *a, **k: None):
        return cli(*args)


def _args(sim, imu, out, smooth):
    return ["navigate", "--imu", sim / imu, "--gnss", sim / "gnss.csv", "--lever-arm-m",
            "0.8,0,-2.2", "--outage-every", "8:4:14", "--out", out, "--quiet"] + \
        (["--smooth"] if smooth else [])


@settings(max_examples=10, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(block=st.integers(200, 40_000), rows=st.integers(1, 3000),
       write_rows=st.integers(1, 5000), parquet=st.booleans(), smooth=st.booleans())
def test_chunked_navigate_writes_the_whole_record_bytes(sim, tmp_path, cli, block, rows,
                                                        write_rows, parquet, smooth):
    imu = "imu.parquet" if parquet else "imu.csv"
    out_w, out_c = tmp_path / f"w{block}_{rows}.csv", tmp_path / f"c{block}_{rows}.csv"
    rw = _whole(cli, *_args(sim, imu, out_w, smooth))
    assert rw.code == 0, rw.err
    with _chunks(block, rows, write_rows):
        rc = cli(*_args(sim, imu, out_c, smooth))
    assert rc.code == 0, rc.err
    assert out_c.read_bytes() == out_w.read_bytes()


@pytest.mark.parametrize("bad", ["nan", "back"])
def test_a_bad_imu_row_in_the_last_chunk_leaves_no_output(sim, tmp_path, cli, bad):
    lines = (sim / "imu.csv").read_text().splitlines()
    last = lines[-1].split(",")
    if bad == "nan":
        last[2] = "nan"
    else:
        last[0] = lines[-3].split(",")[0]   # time goes back
    src = tmp_path / "imu.csv"
    src.write_text("\n".join(lines[:-1] + [",".join(last)]) + "\n")
    out_c, out_w = tmp_path / "c.csv", tmp_path / "w.csv"
    with _chunks(2000, 500, 700):
        rc = cli("navigate", "--imu", src, "--gnss", sim / "gnss.csv", "--out", out_c)
    rw = _whole(cli, "navigate", "--imu", src, "--gnss", sim / "gnss.csv", "--out", out_w)
    assert rc.code == 2 and rw.code == 2
    err = [ln for ln in rc.err.splitlines() if ln.strip()]
    assert len(err) == 1 and "Traceback" not in rc.err, rc.err
    assert f"line {len(lines)}" in rc.err, rc.err
    assert rc.err == rw.err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["imu.csv"]


def test_a_nan_in_the_last_parquet_row_is_named_by_its_index(sim, tmp_path, cli):
    import numpy as np
    import pyarrow as pa
    import pyarrow.parquet as pq

    t = pq.read_table(sim / "imu.parquet")
    az = t.column("az").to_numpy().copy()
    az[-1] = np.nan
    src = tmp_path / "imu.parquet"
    pq.write_table(t.set_column(t.schema.get_field_index("az"), "az", pa.array(az)), src,
                   row_group_size=700)
    out_c, out_w = tmp_path / "c.csv", tmp_path / "w.csv"
    with _chunks(2000, 300, 700):
        rc = cli("navigate", "--imu", src, "--gnss", sim / "gnss.csv", "--out", out_c)
    rw = _whole(cli, "navigate", "--imu", src, "--gnss", sim / "gnss.csv", "--out", out_w)
    assert rc.code == 2 and rw.code == 2
    assert f"index {t.num_rows - 1}" in rc.err and rc.err == rw.err, (rc.err, rw.err)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["imu.parquet"]


def test_a_form_left_to_the_whole_file_reader_late_in_the_file_falls_back(sim, tmp_path, cli):
    """A quoted value near the end: the chunked reader gives up there (``WholeFileNeeded``),
    and the command starts again on the whole-record path: its output, nothing else."""
    lines = (sim / "imu.csv").read_text().splitlines()
    row = lines[-5].split(",")
    row[1] = f'"{row[1]}"'
    src = tmp_path / "imu.csv"
    src.write_text("\n".join(lines[:-5] + [",".join(row)] + lines[-4:]) + "\n")
    out_c, out_w = tmp_path / "c.csv", tmp_path / "w.csv"
    with _chunks(2000, 500, 700):
        rc = cli(*_args(sim, "imu.csv", out_c, True)[:2], src, *_args(sim, "x", out_c, True)[3:])
    rw = _whole(cli, *_args(sim, "imu.csv", out_w, True)[:2], src,
                *_args(sim, "x", out_w, True)[3:])
    assert (rc.code, rc.err) == (rw.code, rw.err) and rw.code == 0, rc.err
    assert out_c.read_bytes() == out_w.read_bytes()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["c.csv", "imu.csv", "w.csv"]
