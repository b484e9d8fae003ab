"""Fixtures of the command-line tests."""

import pyarrow.csv as pacsv
import pyarrow.parquet as pq
import pytest


@pytest.fixture(scope="package")
def buoy_sim(cli, tmp_path_factory):
    """A simulated buoy (``buoy-jonswap``, 200 s at 20 Hz): the folder, with ``imu.csv`` and
    the same table as ``imu.parquet``."""
    d = tmp_path_factory.mktemp("buoy")
    cfg = d / "short.toml"
    cfg.write_text("duration_s = 200.0\nimu_rate_hz = 20.0\n")
    code, _, err = cli("simulate", "buoy-jonswap", "--config", str(cfg), "--out",
                       str(d / "sim"), "-q")
    assert code == 0, err
    pq.write_table(pacsv.read_csv(d / "sim" / "imu.csv"), d / "sim" / "imu.parquet")
    return d / "sim"
