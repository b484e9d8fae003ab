"""inscomp inspect: what a file holds, on generated files and on the real recordings."""

import json

import numpy as np
import pytest

from inscomp.constants import G0
from inscomp.errors import InputError
from inscomp.validate import (
    guess_accel_unit,
    guess_gyro_unit,
    guess_time_unit,
    inspect_file,
)
from inscomp_testing.bags import write_bag
from inscomp_testing.gnss_logs import nmea_log, pvt, ubx_file

DEG = np.pi / 180.0


def _logger_csv(path, n=1500, *, z=+1.0, clip=False, seed=5):
    """Headerless logger lines: ax, ay, az [g], gx, gy, gz [deg/s], t_ms; 5 s at rest, moving."""
    rng = np.random.default_rng(seed)
    t_ms = 1000 + 10 * np.arange(n)
    f = rng.normal(0, 0.002, (n, 3))
    f[:, 2] += z
    w = rng.normal(0, 0.05, (n, 3)) + [0.4, -0.4, 0.3]
    move = np.arange(n) >= 500
    f[move, 0] += 0.5 * np.sin(np.arange(move.sum()) / 7.0)
    w[move, 2] += 60.0 * np.sin(np.arange(move.sum()) / 11.0)
    if clip:
        f[:, 0] = np.clip(f[:, 0], -0.3, 0.3)
    rows = [",".join(f"{v:.4f}" for v in (*f[i], *w[i])) + f",{t_ms[i]}" for i in range(n)]
    rows[0] = rows[0].split(",", 1)[1]                             # truncated first line
    path.write_text("\n".join(rows) + "\n")
    return path


def test_headerless_logger_file_is_understood(tmp_path):
    r = inspect_file(_logger_csv(tmp_path / "imu.csv"))
    s = r.summary
    assert r.format == "table" and s["header"] is False and s["fields"] == 7
    assert s["malformed_lines"] == {"count": 1, "lines": [1]}
    assert s["time"]["column"] == "col7" and s["time"]["unit"] == "ms"
    assert s["time"]["rate_hz"] == pytest.approx(100.0, rel=1e-9)
    assert s["time"]["duration_s"] == pytest.approx(14.98, abs=1e-9)
    assert s["accel"]["columns"] == ["col1", "col2", "col3"] and s["accel"]["unit"] == "g"
    assert s["gyro"]["columns"] == ["col4", "col5", "col6"] and s["gyro"]["unit"] == "deg/s"
    seg = s["stationary"]["segments_s"]
    assert len(seg) == 1 and seg[0][0] == 0.0 and 4.0 <= seg[0][1] <= 5.0        # s
    assert s["stationary"]["gravity_m_s2"] == pytest.approx(G0, rel=2e-3)
    assert s["stationary"]["frame"].startswith("z up")
    assert any("not FRD" in w for w in r.warnings)
    assert any("1 line(s) without 7 fields" in w for w in r.warnings)
    json.dumps(r.as_dict())                                        # JSON-ready


def test_given_units_that_disagree_are_warned_about(tmp_path):
    p = _logger_csv(tmp_path / "imu.csv", z=-1.0)
    r = inspect_file(p, time_col="col7", accel_cols="col1,col2,col3", accel_unit="m/s2",
                     gyro_cols=["col4", "col5", "col6"], gyro_unit="rad/s", time_unit="ms")
    assert r.summary["accel"]["unit_guessed"].startswith("g ")
    joined = " | ".join(r.warnings)
    assert "look like g" in joined and "look like deg/s" in joined
    assert r.summary["stationary"]["frame"].startswith("FRD")


def test_saturation_with_a_profile_and_clipping_without(tmp_path):
    p = _logger_csv(tmp_path / "imu.csv", clip=True)
    r = inspect_file(p)
    assert r.summary["saturation"].startswith("unknown")
    plateaus = r.summary["possible_clipping"]["col1"]          # samples in runs of >= 3
    assert plateaus > 100 and "col2" not in r.summary["possible_clipping"]
    toml = tmp_path / "p.toml"                                 # a +/-0.3 g sensor
    toml.write_text('name = "p"\n[accel]\nrange_g = 0.3\nnoise_density_ug_rt_hz = 100.0\n'
                    "bias_instability_mg = 1.0\n")
    r = inspect_file(p, profile=toml)
    clipped = int(np.sum(np.abs(np.loadtxt(p, delimiter=",", skiprows=1)[:, 0]) >= 0.3))
    assert r.summary["saturation"]["col1"] == clipped >= plateaus
    assert r.summary["saturation"]["col2"] == 0
    assert any("col1" in w and "full scale" in w for w in r.warnings)


def test_named_columns_iso_time_and_time_problems(tmp_path):
    t = np.datetime64("2025-08-28T10:00:00.000") + np.arange(300) * np.timedelta64(10, "ms")
    t = np.delete(t, np.s_[100:110])                                  # a 0.11 s gap
    rows = [f"{str(x)}Z,0.01,-0.02,-9.81" for x in t]
    rows[50], rows[51] = rows[51], rows[50]                           # out of order
    (tmp_path / "a.csv").write_text("stamp,acc_x,acc_y,acc_z\n" + "\n".join(rows) + "\n")
    s = inspect_file(tmp_path / "a.csv").summary
    assert s["time"]["column"] == "stamp" and s["time"]["unit"] == "iso"
    # the swap makes one backward step and two double steps beside the 0.11 s gap
    tm = s["time"]
    assert (tm["non_monotonic"], tm["gaps"], tm["missing_samples"]) == (1, 3, 12)
    assert s["accel"]["columns"] == ["acc_x", "acc_y", "acc_z"]
    assert s["accel"]["axes"] == ["x", "y", "z"]


def test_gnss_logs(tmp_path):
    pytest.importorskip("pynmeagps")
    pytest.importorskip("pyubx2")
    r = inspect_file(nmea_log(tmp_path, n=5))
    assert r.format == "nmea" and r.summary["epochs"] == 5
    assert r.summary["rate_hz"] == pytest.approx(1.0) and r.summary["quality"] == {"fix": 5}
    r = inspect_file(ubx_file(tmp_path, [pvt(k) for k in range(8)]))
    assert r.format == "ubx" and r.summary["epochs"] == 8
    assert r.summary["rate_hz"] == pytest.approx(4.0)
    assert r.summary["start_gpst"] == "2025-08-28T16:30:00.250"


def test_bag(tmp_path):
    pytest.importorskip("rosbags")
    r = inspect_file(write_bag(tmp_path / "b.bag", "ros1", n=400))
    imu = r.summary["topics"]["/imu/data"]
    assert r.format == "rosbag" and imu["messages"] == 400
    assert imu["rate_hz"] == pytest.approx(100.0, rel=1e-6)
    assert imu["gravity_m_s2"] == pytest.approx(np.hypot(np.hypot(0.1, 0.2), G0), rel=1e-4)
    assert r.summary["topics"]["/gnss/fix"]["epochs"] == 15


def test_guesses():
    assert guess_time_unit("t_ms", 6.0)[0] == "ms"
    assert guess_time_unit(None, 6.0)[0] == "ms"
    assert guess_time_unit(None, 6000.0)[0] == "us"
    assert guess_time_unit(None, 0.01)[0] == "s"
    assert guess_time_unit("time", 1.0)[0] == "s"                 # 1 Hz is plausible: seconds
    assert guess_accel_unit(["accel_x_g"], None)[0] == "g"
    assert guess_accel_unit(["ACC [m/s2]"], None)[0] == "m/s2"
    assert guess_accel_unit(["a"], 1003.0)[0] == "mg"
    assert guess_accel_unit(["a"], 0.01)[0] is None
    assert guess_gyro_unit(["gyro_x_dps"], None, 1.0)[0] == "deg/s"
    assert guess_gyro_unit(["w"], 0.5, 1.0)[0] == "deg/s"
    assert guess_gyro_unit(["w"], 0.005, 3.0)[0] is None


def test_unreadable_inputs(tmp_path):
    with pytest.raises(InputError, match="no such file"):
        inspect_file(tmp_path / "nope.csv")
    (tmp_path / "x.csv").write_text("")
    with pytest.raises(InputError, match="empty file"):
        inspect_file(tmp_path / "x.csv")
    with pytest.raises(InputError, match=r"Expected a format in"):
        inspect_file(tmp_path / "x.csv", fmt="xls")


# ---- the real recordings ---------------------------------------------------------------------

@pytest.mark.slow
def test_real_walk(shared_data):
    s = inspect_file(shared_data / "gnss_imu" / "walk_0827" / "imu_1730.csv").summary
    assert s["rows"] == 20455 and s["malformed_lines"]["lines"] == [1, 20457]
    assert (s["time"]["column"], s["time"]["unit"]) == ("col7", "ms")
    assert s["time"]["duration_s"] == pytest.approx(134.252, abs=1e-9)
    assert (s["accel"]["unit"], s["gyro"]["unit"]) == ("g", "deg/s")
    assert s["stationary"]["count"] == 2 and s["stationary"]["frame"].startswith("z up")


@pytest.mark.slow
def test_real_adis_flume_and_pos(shared_data):
    s = inspect_file(shared_data / "static_adis16405" / "adis16405_static_1.csv.gz",
                     profile="adis16405").summary
    assert s["rows"] == 1_000_000 and s["time"]["rate_hz"] == pytest.approx(100.0, rel=1e-9)
    assert s["stationary"]["segments_s"] == [[0.0, 9999.99]]
    assert s["stationary"]["frame"].startswith("FRD") and sum(s["saturation"].values()) == 0
    r = inspect_file(shared_data / "flume" / "4021_1.csv")
    assert r.summary["time"]["rate_hz"] == pytest.approx(200.0, rel=1e-6)
    assert r.summary["stationary"]["count"] == 0 and r.warnings == ()    # gravity removed
    s = inspect_file(shared_data / "gnss_imu" / "walk_0827" / "gnss_1730_sf.pos").summary
    assert s["epochs"] == 536 and s["quality"] == {"fix": 349, "float": 187}
