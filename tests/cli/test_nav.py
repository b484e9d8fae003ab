"""``inscomp simulate`` (navigation scenarios) and ``inscomp navigate`` end to end."""

import numpy as np
import pytest

from inscomp.io import read_table
from inscomp.nav import earth
from inscomp_testing.scenarios import agv_short

_SHORT = agv_short(())


@pytest.fixture(scope="module")
def sim_dir(tmp_path_factory, cli):
    root = tmp_path_factory.mktemp("nav")
    cfg = root / "short.toml"
    cfg.write_text(_SHORT)
    code, _, err = cli("simulate", "agv-terminal", "--seed", "4", "--config", cfg, "--out",
                       root / "sim", "--quiet")
    assert code == 0, err
    return root / "sim"


def test_simulate_names_the_lever_arm_navigate_needs(tmp_path, cli):
    """The data set does not carry the antenna's lever arm; the summary says which
    --lever-arm-m to give navigate (forgetting it left a 2.2 m error, unexplained)."""
    cfg = tmp_path / "short.toml"
    cfg.write_text(_SHORT)
    r = cli("simulate", "agv-terminal", "--seed", "4", "--config", cfg, "--out", tmp_path / "s")
    assert r.code == 0, r.err
    assert "give inscomp navigate --lever-arm-m 0.8,0,-2.2" in r.err


def test_navigate_end_to_end(sim_dir, tmp_path, cli):
    out = tmp_path / "nav.csv"
    code, _, err = cli("navigate", "--imu", sim_dir / "imu.csv", "--gnss", sim_dir / "gnss.csv",
                       "--lever-arm-m", "0.8,0,-2.2", "--outage", "50:65", "--smooth", "--out", out,
                       "--report", tmp_path / "rep", "--truth", sim_dir / "truth.csv")
    assert code == 0, err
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
    page = (tmp_path / "rep" / "index.html").read_text()
    assert "NIS per kind of update" in page and "GNSS position" in page
    assert "NEES of the solution against the truth" in page


def test_navigate_errors_are_one_line_and_leave_no_file(sim_dir, tmp_path, cli):
    out = tmp_path / "nav.csv"
    base = ["navigate", "--imu", sim_dir / "imu.csv", "--out", out]
    code, _, err = cli(*base, "--gnss", sim_dir / "gnss.csv", "--outage", "10-20")
    lines = err.strip().splitlines()
    assert code == 2 and len(lines) == 1 and "START:END" in lines[0], err
    assert "Traceback" not in lines[0]
    code, _, err = cli(*base, "--gnss", tmp_path / "absent.pos")
    assert code == 2 and "no such file" in err
    shifted = tmp_path / "late.csv"
    g = read_table(sim_dir / "gnss.csv")
    g["time"] = g["time"] + 1e6
    g.to_csv(shifted, index=False)
    code, _, err = cli(*base, "--gnss", shifted)
    assert code == 2 and "time base" in err
    code, _, err = cli(*base, "--gnss", sim_dir / "gnss.csv", "--profile", "cxl10lp3")
    assert code == 2 and "gyro" in err
    assert cli(*base, "--gnss", sim_dir / "gnss.csv", "--lever-arm-m", "1,2").code == 2
    assert not out.exists()


def test_cli_nav_imports_are_light(cli_process):
    code = ("import sys, inscomp.cli.nav; heavy = [m for m in ('numpy', 'scipy', 'numba', "
            "'pandas', 'matplotlib') if m in sys.modules]; print(','.join(heavy))")
    r = cli_process.python(code)
    assert r.code == 0, r.err
    assert r.out.strip() == ""


def test_option_parsers():
    from inscomp.cli.nav import parse_mapping, parse_triple
    from inscomp.errors import ConfigError

    assert parse_triple("180, 0,-90", "--imu-rpy-deg") == (180.0, 0.0, -90.0)
    with pytest.raises(ConfigError, match="--lever-arm-m as three numbers"):
        parse_triple("1,x,3", "--lever-arm-m")
    assert parse_mapping(["time=t,ax=acc_x", "gz=w_z"], "--imu-cols") == {
        "time": "t", "ax": "acc_x", "gz": "w_z"}
    with pytest.raises(ConfigError, match="NAME=COLUMN"):
        parse_mapping(["time"], "--imu-cols")


def test_column_mapping_and_units_give_the_same_solution(sim_dir, tmp_path, cli):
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
    r = cli("navigate", "--imu", sim_dir / "imu.csv", "--gnss", sim_dir / "gnss.csv", "--out", a,
            *common)
    assert r.code == 0, r.err
    r = cli("navigate", "--imu", renamed, "--imu-cols",
            "time=t,ax=acc_x,ay=acc_y,az=acc_z,gx=w_x,gy=w_y,gz=w_z", "--accel-unit", "g",
            "--gyro-unit", "deg/s", "--gnss", g_path, "--gnss-cols", "lat_deg=la,lon_deg=lo",
            "--out", b, *common)
    assert r.code == 0, r.err
    ra, rb = read_table(a), read_table(b)
    assert np.max(np.abs(ra["lat_deg"] - rb["lat_deg"])) < 1e-9  # deg (about 0.1 mm)
    assert np.max(np.abs(ra["yaw_deg"] - rb["yaw_deg"])) < 1e-6  # deg


def test_the_frame_check_looks_at_the_axes_as_mounted(sim_dir, tmp_path, cli):
    """The z-up check runs on the samples turned by --imu-rpy-deg, as navigation turns them:
    a z-up sensor read as it is gets the warning naming --imu-rpy-deg 180,0,0; with that
    mounting given, none (the walk's own command warned, with advice that broke the run);
    with a mounting that leaves z up, the warning says to check the angles."""
    imu = read_table(sim_dir / "imu.csv")
    for c in ("ay", "az", "gy", "gz"):
        imu[c] = -imu[c]
    flu = tmp_path / "imu_flu.csv"
    imu.to_csv(flu, index=False, float_format="%.17g")
    runs = {"none": [], "right": ["--imu-rpy-deg", "180,0,0"],
            "wrong": ["--imu-rpy-deg", "0,0,90"]}
    found = {}
    for name, extra in runs.items():
        r = cli("navigate", "--imu", flu, "--gnss", sim_dir / "gnss.csv", "--lever-arm-m",
                "0.8,0,-2.2", "--out", tmp_path / f"{name}.csv", *extra)
        assert r.code == 0, r.err
        found[name] = [line for line in r.err.splitlines() if "reads +g" in line]
    assert len(found["none"]) == 1 and "--imu-rpy-deg 180,0,0" in found["none"][0]
    assert found["right"] == []
    assert len(found["wrong"]) == 1 and "after --imu-rpy-deg 0,0,90" in found["wrong"][0]


def test_withheld_epochs_before_the_solution_are_said_not_scored(sim_dir, tmp_path, cli):
    """An outage at the very start delays the alignment: its withheld epochs lie before the
    solution and cannot be scored, and the summary says so (it said nothing); an outage
    inside the solution gets no such line."""
    common = ["--gnss", sim_dir / "gnss.csv", "--lever-arm-m", "0.8,0,-2.2"]
    r = cli("navigate", "--imu", sim_dir / "imu.csv", *common, "--outage", "0:10",
            "--out", tmp_path / "start.csv")
    assert r.code == 0, r.err
    lines = [line for line in r.err.splitlines() if "lie before the solution starts" in line]
    assert len(lines) == 1 and "not scored" in lines[0], r.err
    r = cli("navigate", "--imu", sim_dir / "imu.csv", *common, "--outage", "50:65",
            "--out", tmp_path / "mid.csv")
    assert r.code == 0, r.err
    assert "lie before the solution starts" not in r.err


def test_navigate_with_a_vehicle_and_a_wheel_speed(sim_dir, tmp_path, cli):
    out = tmp_path / "nav.csv"
    assert (sim_dir / "odometer.csv").exists()
    code, _, err = cli("navigate", "--imu", sim_dir / "imu.csv", "--gnss", sim_dir / "gnss.csv",
                       "--lever-arm-m", "0.8,0,-2.2", "--outage", "50:65", "--vehicle", "agv",
                       "--odometer", sim_dir / "odometer.csv", "--out", out)
    assert code == 0, err
    assert "vehicle agv: NHC" in err and "NIS GNSS position" in err and "NIS NHC" in err
    nav = read_table(out)
    for col in ("mount_pitch_deg", "mount_yaw_deg", "odo_scale_ppm", "stationary", "nis_pos",
                "nis_vel", "nis_odo", "nis_nhc", "nis_zupt"):
        assert col in nav.columns, col
    t = nav["time"].to_numpy() - nav["time"].iloc[0]
    parked = (t > 1.0) & (t < 18.0)  # s: the route waits 20 s
    assert nav["stationary"].to_numpy()[parked].mean() > 0.9
    assert nav["stationary"].to_numpy()[(t > 30.0) & (t < 45.0)].max() == 0  # driving
    assert abs(nav["odo_scale_ppm"].iloc[-1] - 5000.0) < 3000.0  # ppm: the wheels read 0.5 % high


def test_navigate_states_default_to_the_vehicle_preset(sim_dir, tmp_path, cli):
    base = ["navigate", "--imu", sim_dir / "imu.csv", "--gnss", sim_dir / "gnss.csv",
            "--lever-arm-m", "0.8,0,-2.2", "--quiet"]
    scale = ["sax", "say", "saz", "sgx", "sgy", "sgz"]
    for extra, with_scale in ((["--vehicle", "car"], True),   # the preset's 21 states
                              (["--vehicle", "car", "--states", "15"], False),
                              ([], False),                     # --vehicle none: 15
                              (["--states", "21"], True)):
        out = tmp_path / "nav.csv"
        code, _, err = cli(*base, *extra, "--out", out)
        assert code == 0, err
        cols = read_table(out).columns
        assert all((c in cols) == with_scale for c in scale), (extra, list(cols))


def test_navigate_with_a_dual_antenna_heading_column(sim_dir, tmp_path, cli):
    g = read_table(sim_dir / "gnss.csv")
    truth = read_table(sim_dir / "truth.csv")
    yaw = np.unwrap(np.deg2rad(truth["yaw_deg"].to_numpy()))
    g["heading_deg"] = np.rad2deg(np.interp(g["time"], truth["time"], yaw))
    g_path = tmp_path / "gnss_heading.csv"
    g.to_csv(g_path, index=False, float_format="%.17g")
    out = tmp_path / "nav.csv"
    base = ["navigate", "--imu", sim_dir / "imu.csv", "--gnss", g_path, "--lever-arm-m",
            "0.8,0,-2.2", "--out", out]
    code, _, err = cli(*base, "--gnss-heading-col", "heading_deg")
    assert code == 0, err
    assert "dual-antenna heading (" in err and "NIS GNSS heading" in err
    nav = read_table(out)
    t = nav["time"].to_numpy()
    dyaw = np.rad2deg(np.angle(np.exp(1j * (np.deg2rad(nav["yaw_deg"].to_numpy())
                                            - np.interp(t, truth["time"], yaw)))))
    assert np.max(np.abs(dyaw[t > t[0] + 5.0])) < 1.0  # deg, known before the AGV moves
    bad = tmp_path / "bad.csv"
    code, _, err = cli(*base[:-1], bad, "--gnss-heading-col", "hdg")
    assert code == 2 and "Expected --gnss-heading-col to name a column" in err, err
    assert not bad.exists()


def test_vehicle_options_are_checked_before_reading(sim_dir, tmp_path, cli):
    out = tmp_path / "nav.csv"
    base = ["navigate", "--imu", sim_dir / "imu.csv", "--gnss", sim_dir / "gnss.csv", "--out",
            out]
    for extra, text in ((["--vehicle", "bicycle"], "Expected --vehicle in"),
                        (["--states", "18"], "Expected --states 15 or 21"),
                        (["--robust", "maybe"], "Expected --robust in"),
                        (["--odometer", tmp_path / "absent.csv"], "absent.csv")):
        code, _, err = cli(*base, *extra)
        lines = err.strip().splitlines()
        assert code == 2 and len(lines) == 1 and text in lines[0], err
    # the mounting and the lever arm too: said before the (absent) IMU file is opened
    absent = ["navigate", "--imu", tmp_path / "absent_imu.csv", "--gnss", sim_dir / "gnss.csv",
              "--out", out]
    for extra in (["--imu-rpy-deg", "180,0"], ["--lever-arm-m", "0.1,y,0"]):
        code, _, err = cli(*absent, *extra)
        assert code == 2 and f"Expected {extra[0]} as three numbers" in err, err
    assert not out.exists()


@pytest.mark.slow
def test_navigate_on_the_raw_formats_of_the_real_walk(shared_data, tmp_path, cli):
    """The rtklibexplorer walk (``tests/nav/test_walk_data.py``) as its logger and RTKLIB
    wrote it: 15 s outages every 40 s withhold 120 RTK-fixed epochs."""
    walk = shared_data / "gnss_imu" / "walk_0827"
    if not (walk / "imu_1730.csv").exists() or not (walk / "gnss_1730_sf.pos").exists():
        pytest.skip(f"{walk} absent")
    out = tmp_path / "nav.csv"
    code, _, err = cli("navigate", "--imu", walk / "imu_1730.csv", "--gnss",
                       walk / "gnss_1730_sf.pos", "--profile", "icm45686", "--imu-rpy-deg",
                       "180,0,-90", "--lever-arm-m", "0,0.05,0", "--outage-every", "30:15:40:-30",
                       "--out", out)
    assert code == 0, err
    assert "120 withheld fixed epochs" in err
    assert out.exists()
