"""``inscomp motion`` end to end: a simulated vessel in, MOTION.csv and a report out; the FLU
edge; bad input named with exit 2."""

import re

import numpy as np
import pandas as pd
import pytest


@pytest.fixture(scope="module")
def vessel(cli, tmp_path_factory):
    d = tmp_path_factory.mktemp("vessel")
    cfg = d / "short.toml"
    cfg.write_text("duration_s = 240.0\nimu_rate_hz = 25.0\n")
    code, _, err = cli("simulate", "vessel-jonswap", "--config", str(cfg), "--seed", "2",
                       "--out", str(d / "sim"), "-q")
    assert code == 0, err
    return d / "sim"


def test_motion_writes_the_columns_and_follows_the_truth(cli, vessel, tmp_path):
    out = tmp_path / "motion.csv"
    code, _, err = cli("motion", "--imu", str(vessel / "imu.csv"), "--out", str(out),
                       "--report", str(tmp_path / "rep"), "--reference",
                       str(vessel / "truth.csv"))
    assert code == 0, err
    m = pd.read_csv(out)
    tr = pd.read_csv(vessel / "truth.csv")
    assert list(m.columns) == ["time", "roll_deg", "pitch_deg", "yaw_deg", "surge_m", "sway_m",
                               "heave_m", "v_surge", "v_sway", "v_heave"]
    np.testing.assert_array_equal(m["time"], tr["time"])
    keep = m["time"] > 60
    for c, tol in (("roll_deg", 0.1), ("pitch_deg", 0.1)):
        assert np.sqrt(np.mean((m[c] - tr[c])[keep] ** 2)) < tol, c            # deg
    hs = 4 * tr["heave_m"].std()
    assert np.sqrt(np.mean((m["heave_m"] - tr["heave_m"])[keep] ** 2)) < 0.05 * hs  # m
    html = (tmp_path / "rep" / "index.html").read_text()
    assert "Errors against the reference" in html and "heave_m" in html
    assert {p.name for p in (tmp_path / "rep").iterdir()} >= {"attitude.png",
                                                              "displacement.png", "spectra.png"}


def test_a_z_up_sensor_is_turned_at_the_edge(cli, vessel, tmp_path):
    imu = pd.read_csv(vessel / "imu.csv")
    flu = imu.copy()
    for c in ("ay", "az", "gy", "gz"):
        flu[c] = -flu[c]
    flu.to_csv(tmp_path / "flu.csv", index=False)
    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    assert cli("motion", "--imu", str(vessel / "imu.csv"), "--out", str(a), "-q")[0] == 0
    assert cli("motion", "--imu", str(tmp_path / "flu.csv"), "--imu-frame", "flu", "--out",
               str(b), "-q")[0] == 0
    pd.testing.assert_frame_equal(pd.read_csv(a), pd.read_csv(b), atol=1e-12, rtol=0)


@pytest.mark.parametrize("mode", ["realtime", "delayed"])   # the chunked and whole paths
def test_wrong_frame_and_units_are_warned_about(cli, vessel, tmp_path, mode):
    """A z-up sensor read as FRD, an FRD one turned by --imu-frame flu, and rates in deg/s
    read as rad/s each get the warning that names the option to fix them, on the chunked
    (realtime) and the whole-file (delayed) path alike; the right reading gets none, and
    ``-q`` none at all. The outputs are the same with and without the check."""
    imu = pd.read_csv(vessel / "imu.csv")
    flu, deg = imu.copy(), imu.copy()
    for c in ("ay", "az", "gy", "gz"):
        flu[c] = -flu[c]
    for c in ("gx", "gy", "gz"):
        deg[c] = np.rad2deg(deg[c])
    flu.to_csv(tmp_path / "flu.csv", index=False)
    deg.to_csv(tmp_path / "deg.csv", index=False)
    cases = [("imu", vessel / "imu.csv", [], None),
             ("flu", tmp_path / "flu.csv", [], "(an FLU/ENU sensor, or mounted upside down): "
                                              "use --imu-frame flu"),
             ("flu-right", tmp_path / "flu.csv", ["--imu-frame", "flu"], None),
             ("frd-turned", vessel / "imu.csv", ["--imu-frame", "flu"],
              "leave --imu-frame flu out"),
             ("deg", tmp_path / "deg.csv", [], "use --gyro-unit deg/s")]
    for name, path, extra, expected in cases:
        out = tmp_path / f"out-{name}.csv"
        code, _, err = cli("motion", "--imu", str(path), "--mode", mode, "--out", str(out),
                           *extra)
        assert code == 0, err
        warnings = [line for line in err.splitlines() if "warning" in line]
        if expected is None:
            assert warnings == [], (name, warnings)
        else:
            # (the VRU's own fault warning may come too: such a reading is no sea)
            warnings = [w for w in warnings if "the VRU saw" not in w]
            assert len(warnings) == 1 and expected in warnings[0], (name, err)
            assert warnings[0].startswith(f"inscomp: warning: {path}: "), warnings[0]
        quiet = tmp_path / f"out-{name}-q.csv"
        code, _, err = cli("motion", "--imu", str(path), "--mode", mode, "--out", str(quiet),
                           "-q", *extra)
        assert code == 0 and err == "", err
        assert out.read_bytes() == quiet.read_bytes()


@pytest.mark.parametrize("mode", ["realtime", "delayed"])   # the chunked and whole paths
@pytest.mark.parametrize("amp", [2.0, 20.0])                # m/s^2: the fault test, a knock
def test_a_knock_in_the_log_is_warned_about(cli, vessel, tmp_path, mode, amp):
    """A knock of ``amp`` for 0.12 s at 150 s: one warning that names the time it was
    detected (the small one within 5-15 s of it), the output still written."""
    imu = pd.read_csv(vessel / "imu.csv")
    k = int(np.searchsorted(imu["time"], imu["time"][0] + 150.0))
    imu.loc[k:k + 2, "az"] += amp
    imu.to_csv(tmp_path / "knocked.csv", index=False)
    out = tmp_path / "o.csv"
    code, _, err = cli("motion", "--imu", str(tmp_path / "knocked.csv"), "--mode", mode,
                       "--out", str(out))
    assert code == 0 and out.exists(), err
    warnings = [line for line in err.splitlines() if "warning" in line]
    assert len(warnings) == 1 and "the VRU saw a fault in the vertical acceleration" in \
        warnings[0], err
    t = float(re.search(r"detected at t = ([0-9.]+) s", warnings[0]).group(1))
    assert 150.0 <= t - imu["time"][0] <= 170.0, t                       # s
    if mode == "delayed":                     # the report (whole path) says so too
        code, _, err = cli("motion", "--imu", str(tmp_path / "knocked.csv"), "--mode", mode,
                           "--out", str(tmp_path / "r.csv"), "--report", str(tmp_path / "rep"),
                           "-q")
        assert code == 0, err
        html = (tmp_path / "rep" / "index.html").read_text()
        assert "Faults in the input" in html       # (240 s: the figures show it all)


def test_the_fault_time_is_the_samples_own_on_both_paths(cli, vessel, tmp_path):
    """Time stamps off the nominal step (0.0402 s written to the millisecond, at 25 Hz): the
    chunked path names the time of the sample at which the fault was detected, as the whole
    path does (it named the first time plus index times the nominal step: 1.5 s early at
    sample 8000 of such a log)."""
    imu = pd.read_csv(vessel / "imu.csv")
    imu["time"] = np.round(1000.0 + np.arange(len(imu)) * 0.0402, 3)
    k = int(np.searchsorted(imu["time"], 1150.0))
    imu.loc[k:k + 2, "az"] += 20.0
    imu.to_csv(tmp_path / "drift.csv", index=False)
    import contextlib
    from unittest import mock

    import inscomp.cli.motion as cli_motion
    from inscomp.io import WholeFileNeeded

    def refuse(*a, **k):
        raise WholeFileNeeded("test: the whole-record path")

    said, faults = [], []
    for whole in (False, True):                                       # chunked, whole
        with mock.patch.object(cli_motion, "_motion_chunked", refuse) if whole else \
                contextlib.nullcontext():
            code, _, err = cli("motion", "--imu", str(tmp_path / "drift.csv"), "--out",
                               str(tmp_path / "o.csv"), "--report", str(tmp_path / "rep"))
        assert code == 0, err
        said.append(float(re.search(r"detected at t = ([0-9.]+) s", err).group(1)))
        html = (tmp_path / "rep" / "index.html").read_text()    # the report's, from the start
        faults.append(float(re.search(r"detected at t = ([0-9.]+) s", html).group(1)))
    assert said[0] == said[1] and 1150.0 <= said[0] <= 1151.0, said   # s
    assert faults[0] == faults[1] == round(said[0] - 1000.0, 1), faults


def test_delayed_mode_and_the_vqf_attitudes_run(cli, vessel, tmp_path):
    for args in (["--mode", "delayed"], ["--attitude", "vqf"],
                 ["--mode", "delayed", "--attitude", "vqf-smoothed", "--displacement", "fft"]):
        out = tmp_path / "o.csv"
        code, _, err = cli("motion", "--imu", str(vessel / "imu.csv"), "--out", str(out),
                           *args, "-q")
        assert code == 0, (args, err)
        assert len(pd.read_csv(out)) == len(pd.read_csv(vessel / "imu.csv"))


@pytest.mark.parametrize("edit,args,message", [
    ("drop_gz", [], r"gz"),
    ("jump", [], r"column 'time': expected a regular step of 0\.04 s"),
    ("nan", [], r"NaN|finite"),
    (None, ["--lever-arm-m", "1,2"], r"--lever-arm-m as three numbers"),
    (None, ["--mode", "later"], r"--mode"),
    (None, ["--displacement", "fft"], r"not causal"),
    (None, ["--imu-frame", "enu"], r"--imu-frame frd or flu"),
    (None, ["--profile", "cxl10lp3"], r"gyro"),
    (None, ["--delay-s", "0"], r"--delay-s > 0"),
])
def test_bad_input_is_one_line_and_exit_2(cli, vessel, tmp_path, edit, args, message):
    imu = pd.read_csv(vessel / "imu.csv").iloc[:2000]
    if edit == "drop_gz":
        imu = imu.drop(columns=["gz"])
    elif edit == "jump":
        imu.loc[1500:, "time"] += 3.0
    elif edit == "nan":
        imu.loc[700, "ay"] = np.nan
    imu.to_csv(tmp_path / "imu.csv", index=False)
    out = tmp_path / "m.csv"
    code, _, err = cli("motion", "--imu", str(tmp_path / "imu.csv"), "--out", str(out), *args)
    assert code == 2, err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("inscomp: error:"), err
    assert re.search(message, lines[0]), lines[0]
    assert not out.exists()
