"""``inscomp simulate`` (navigation scenarios) and ``inscomp navigate`` end to end."""

import subprocess
import sys

import numpy as np
import pytest

from inscomp.cli import main
from inscomp.io import read_table
from inscomp.nav import earth

_SHORT = """
[gnss]
outages_s = []
[[route]]
kind = "wait"
duration_s = 20.0
[[route]]
kind = "speed"
to_m_s = 5.0
duration_s = 5.0
[[route]]
kind = "straight"
duration_s = 20.0
[[route]]
kind = "turn"
angle_deg = 90.0
duration_s = 8.0
[[route]]
kind = "straight"
duration_s = 25.0
[[route]]
kind = "stop"
duration_s = 5.0
"""


@pytest.fixture(scope="module")
def sim_dir(tmp_path_factory):
    root = tmp_path_factory.mktemp("nav")
    cfg = root / "short.toml"
    cfg.write_text(_SHORT)
    with pytest.raises(SystemExit) as exc:
        main(["simulate", "agv-terminal", "--seed", "4", "--config", str(cfg), "--out",
              str(root / "sim"), "--quiet"])
    assert exc.value.code in (0, None)
    return root / "sim"


def _run(argv):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    return exc.value.code


def test_navigate_end_to_end(sim_dir, tmp_path, capsys):
    out = tmp_path / "nav.csv"
    code = _run(["navigate", "--imu", str(sim_dir / "imu.csv"), "--gnss", str(sim_dir / "gnss.csv"),
                 "--lever-arm-m", "0.8,0,-2.2", "--outage", "50:65", "--smooth", "--out", str(out),
                 "--report", str(tmp_path / "rep"), "--truth", str(sim_dir / "truth.csv")])
    assert code in (0, None)
    err = capsys.readouterr().err
    assert "withheld" in err and "smoother" in err
    nav = read_table(out)
    for col in ("time", "lat_deg", "lon_deg", "height_m", "vn", "ve", "vd", "roll_deg",
                "pitch_deg", "yaw_deg", "sd_n", "sd_e", "sd_d", "sd_yaw_deg", "gnss_outage"):
        assert col in nav.columns
    assert nav["gnss_outage"].sum() > 0
    truth = read_table(sim_dir / "truth.csv")
    t = nav["time"].to_numpy()
    la = np.interp(t, truth["time"], np.deg2rad(truth["lat_deg"]))
    lo = np.interp(t, truth["time"], np.deg2rad(truth["lon_deg"]))
    e = earth.dlla_to_ned(np.deg2rad(nav["lat_deg"]) - la, np.deg2rad(nav["lon_deg"]) - lo,
                          np.zeros(len(t)), la, 0.0)
    assert np.max(np.hypot(e[t > 30, 0], e[t > 30, 1])) < 1.0  # m, smoothed through the outage
    assert (tmp_path / "rep" / "index.html").exists()
    assert (tmp_path / "rep" / "track.png").exists()


def test_navigate_errors_are_one_line_and_leave_no_file(sim_dir, tmp_path, capsys):
    out = tmp_path / "nav.csv"
    base = ["navigate", "--imu", str(sim_dir / "imu.csv"), "--out", str(out)]
    assert _run(base + ["--gnss", str(sim_dir / "gnss.csv"), "--outage", "10-20"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "START:END" in err[0] and "Traceback" not in err[0]
    assert _run(base + ["--gnss", str(tmp_path / "absent.pos")]) == 2
    assert "no such file" in capsys.readouterr().err
    shifted = tmp_path / "late.csv"
    g = read_table(sim_dir / "gnss.csv")
    g["time"] = g["time"] + 1e6
    g.to_csv(shifted, index=False)
    assert _run(base + ["--gnss", str(shifted)]) == 2
    assert "time base" in capsys.readouterr().err
    assert _run(base + ["--gnss", str(sim_dir / "gnss.csv"), "--profile", "cxl10lp3"]) == 2
    assert "gyro" in capsys.readouterr().err
    assert _run(base + ["--gnss", str(sim_dir / "gnss.csv"), "--lever-arm-m", "1,2"]) == 2
    assert not out.exists()


def test_cli_nav_imports_are_light():
    code = ("import sys, inscomp.cli.nav; heavy = [m for m in ('numpy', 'scipy', 'numba', "
            "'pandas', 'matplotlib') if m in sys.modules]; print(','.join(heavy))")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert res.stdout.strip() == ""


def test_outage_windows_and_option_parsers():
    from inscomp.cli.nav import parse_mapping, parse_triple
    from inscomp.errors import ConfigError
    from inscomp.nav.outages import outage_windows, parse_pattern, withheld_mask

    assert parse_pattern("15 every 60") == (60.0, 15.0, 60.0, None)
    assert parse_pattern("30:15:40:-30") == (30.0, 15.0, 40.0, -30.0)
    w = outage_windows(["5:8"], ["30:15:40:-30"], duration_s=134.0)
    assert w == [(5.0, 8.0), (40.0, 55.0), (70.0, 85.0)]  # none ends after 134 - 30 s
    assert outage_windows(["0:10", "5:20"], duration_s=60.0) == [(0.0, 20.0)]  # merged
    m = withheld_mask(np.array([100.0, 104.9, 105.0, 141.0]), [(5.0, 8.0), (40.0, 55.0)], 100.0)
    assert list(m) == [False, False, True, True]
    with pytest.raises(ConfigError, match="LENGTH <= PERIOD"):
        parse_pattern("10:20")
    with pytest.raises(ConfigError, match="PERIOD:LENGTH"):
        parse_pattern("every minute")
    assert parse_triple("180, 0,-90", "--imu-rpy-deg") == (180.0, 0.0, -90.0)
    with pytest.raises(ConfigError, match="--lever-arm-m as three numbers"):
        parse_triple("1,x,3", "--lever-arm-m")
    assert parse_mapping(["time=t,ax=acc_x", "gz=w_z"], "--imu-cols") == {
        "time": "t", "ax": "acc_x", "gz": "w_z"}
    with pytest.raises(ConfigError, match="NAME=COLUMN"):
        parse_mapping(["time"], "--imu-cols")


def test_column_mapping_and_units_give_the_same_solution(sim_dir, tmp_path):
    imu = read_table(sim_dir / "imu.csv")
    renamed = tmp_path / "imu_g.csv"
    imu2 = imu.rename(columns={"time": "t", "ax": "acc_x", "ay": "acc_y", "az": "acc_z",
                               "gx": "w_x", "gy": "w_y", "gz": "w_z"})
    for c in ("acc_x", "acc_y", "acc_z"):
        imu2[c] = imu2[c] / 9.80665
    for c in ("w_x", "w_y", "w_z"):
        imu2[c] = np.rad2deg(imu2[c])
    imu2.to_csv(renamed, index=False, float_format="%.17g")
    g = read_table(sim_dir / "gnss.csv").rename(columns={"lat_deg": "la", "lon_deg": "lo"})
    g_path = tmp_path / "g.csv"
    g.to_csv(g_path, index=False, float_format="%.17g")
    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    common = ["--lever-arm-m", "0.8,0,-2.2", "--quiet"]
    assert _run(["navigate", "--imu", str(sim_dir / "imu.csv"), "--gnss",
                 str(sim_dir / "gnss.csv"), "--out", str(a)] + common) in (0, None)
    assert _run(["navigate", "--imu", str(renamed), "--imu-cols",
                 "time=t,ax=acc_x,ay=acc_y,az=acc_z,gx=w_x,gy=w_y,gz=w_z", "--accel-unit", "g",
                 "--gyro-unit", "deg/s", "--gnss", str(g_path), "--gnss-cols",
                 "lat_deg=la,lon_deg=lo", "--out", str(b)] + common) in (0, None)
    ra, rb = read_table(a), read_table(b)
    assert np.max(np.abs(ra["lat_deg"] - rb["lat_deg"])) < 1e-9  # deg (about 0.1 mm)
    assert np.max(np.abs(ra["yaw_deg"] - rb["yaw_deg"])) < 1e-6  # deg
