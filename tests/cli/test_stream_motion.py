"""``inscomp stream --method motion``: the batch numbers chunk by chunk, TSS1, bad lines."""

import re

import numpy as np
import pandas as pd
import pytest

from inscomp.motion.online import MotionProcessor, tss1_sentence
from inscomp.motion.vru import vru_settings


@pytest.fixture
def buoy(buoy_sim):
    return buoy_sim / "imu.csv"


def test_stream_equals_the_batch_realtime_run(cli, buoy, tmp_path):
    batch, live = tmp_path / "batch.csv", tmp_path / "live.csv"
    assert cli("motion", "--imu", str(buoy), "--out", str(batch), "--lever-arm-m", "0.2,0,-0.5",
               "-q")[0] == 0
    code, _, err = cli("stream", "--method", "motion", "--input", str(buoy), "--out", str(live),
                       "--lever-arm-m", "0.2,0,-0.5", "-q")
    assert code == 0, err
    pd.testing.assert_frame_equal(pd.read_csv(live), pd.read_csv(batch), atol=0, rtol=0)


def test_a_stream_with_a_magnetometer_equals_the_batch_realtime_run(cli, tmp_path):
    """``--mag-cols``: the VRU's heading from the field, live, the batch numbers bit for bit;
    a magnetometer that reads zero throughout is refused at the end (the rows stay), a
    column the stream lacks at its header."""
    cfg = tmp_path / "c.toml"
    cfg.write_text("duration_s = 120.0\nimu_rate_hz = 10.0\nmagnetometer = true\n"
                   "[buoy]\nheading_deg = 60.0\n")
    assert cli("simulate", "buoy-jonswap", "--config", cfg, "--out", tmp_path / "sim",
               "-q").code == 0
    imu = tmp_path / "sim" / "imu.csv"
    batch, live = tmp_path / "batch.csv", tmp_path / "live.csv"
    assert cli("motion", "--imu", imu, "--out", batch, "--mag-cols", "mx,my,mz", "-q").code == 0
    code, _, err = cli("stream", "--method", "motion", "--input", imu, "--out", live,
                       "--mag-cols", "mx,my,mz", "-q")
    assert code == 0, err
    pd.testing.assert_frame_equal(pd.read_csv(live), pd.read_csv(batch), atol=0, rtol=0)
    gyro = tmp_path / "gyro.csv"
    assert cli("stream", "--method", "motion", "--input", imu, "--out", gyro, "-q").code == 0
    assert not np.allclose(pd.read_csv(gyro)["yaw_deg"], pd.read_csv(live)["yaw_deg"])
    dead = pd.read_csv(imu)
    dead[["mx", "my", "mz"]] = 0.0
    dead.to_csv(tmp_path / "dead.csv", index=False)
    code, _, err = cli("stream", "--method", "motion", "--input", tmp_path / "dead.csv",
                       "--out", tmp_path / "d.csv", "--mag-cols", "mx,my,mz")
    assert code == 2 and "horizontal field" in err, err
    assert len(pd.read_csv(tmp_path / "d.csv")) == len(dead)
    code, _, err = cli("stream", "--method", "motion", "--input", imu, "--out",
                       tmp_path / "x.csv", "--mag-cols", "mx,my,mq")
    assert code == 2 and "mq" in err, err


def test_any_chunking_gives_the_same_bits(buoy):
    imu = pd.read_csv(buoy)
    f = imu[["ax", "ay", "az"]].to_numpy()
    w = imu[["gx", "gy", "gz"]].to_numpy()
    st = vru_settings()
    one = MotionProcessor(0.05, settings=st, lever_arm_m=(0.1, 0.2, -0.3)).push(f, w)
    p = MotionProcessor(0.05, settings=st, lever_arm_m=(0.1, 0.2, -0.3))
    rng = np.random.default_rng(4)
    cuts = np.sort(rng.choice(np.arange(1, len(f)), 9, replace=False))
    parts = [p.push(f[a:b], w[a:b]) for a, b in zip(np.r_[0, cuts], np.r_[cuts, len(f)],
                                                   strict=True)]
    for k in ("roll_deg", "heave_m", "sway_m", "v_heave"):
        np.testing.assert_array_equal(np.concatenate([q[k] for q in parts]), one[k])


_TSS1 = re.compile(r"^:[0-9A-F]{2}[0-9A-F]{4} [ -]\d{4}[uU][ -]\d{4} [ -]\d{4}\r\n$")


def test_tss1_fields_signs_and_resolution():
    s = tss1_sentence(heave_m=-0.034, roll_deg=2.5, pitch_deg=-1.27, a_h=0.5, a_up=-0.41,
                      settled=True)
    assert _TSS1.match(s), repr(s)
    assert s == ":0DFD70 -0003U 0250 -0127\r\n"      # 0.5 / 0.03835 = 13; -0.41 / 0.000625 = -656
    assert tss1_sentence(heave_m=150.0, roll_deg=-120.0, pitch_deg=0.0, a_h=99.0, a_up=99.0,
                         settled=False) == ":FF7FFF  9999u-8999  0000\r\n"   # clamped


def test_stream_emits_tss1_per_sample(cli, buoy, tmp_path):
    out = tmp_path / "tss1.txt"
    code, _, err = cli("stream", "--method", "motion", "--emit", "tss1", "--input", str(buoy),
                       "--out", str(out), "-q")
    assert code == 0, err
    text = out.read_bytes().decode()
    lines = text.split("\r\n")[:-1]
    assert len(lines) == len(pd.read_csv(buoy))
    assert all(_TSS1.match(ln + "\r\n") for ln in lines)
    assert lines[0][13] == "u" and lines[-1][13] == "U"      # settling for the first 60 s


def test_a_bad_line_stops_after_the_good_rows(cli, buoy, tmp_path):
    rows = buoy.read_text().splitlines()
    rows[500] = rows[500].replace(",", ",x", 1)
    bad = tmp_path / "bad.csv"
    bad.write_text("\n".join(rows) + "\n")
    out = tmp_path / "o.csv"
    code, _, err = cli("stream", "--method", "motion", "--input", str(bad), "--out", str(out))
    assert code == 2 and "line 501" in err, err
    assert len(pd.read_csv(out)) == 499           # every sample before the bad line


def test_resume_and_tss1_without_motion_are_refused(cli, buoy, tmp_path):
    code, _, err = cli("stream", "--method", "motion", "--input", str(buoy), "--out",
                       str(tmp_path / "o.csv"), "--resume")
    assert code == 2 and "--resume is not available" in err
    code, _, err = cli("stream", "--method", "constant", "--emit", "tss1", "--input", str(buoy))
    assert code == 2 and "needs --method motion" in err


def test_a_knock_in_the_stream_is_warned_about_live(cli, buoy, tmp_path):
    """A knock of 20 m/s^2 for 0.1 s in the stream: one warning, with the time it was
    detected; the rows are still those of the batch run of the same samples."""
    imu = pd.read_csv(buoy)
    k = int(np.searchsorted(imu["time"], imu["time"][0] + 150.0))
    imu.loc[k:k + 1, "az"] += 20.0
    imu.to_csv(tmp_path / "knocked.csv", index=False)
    live, batch = tmp_path / "live.csv", tmp_path / "batch.csv"
    code, _, err = cli("stream", "--method", "motion", "--input", str(tmp_path / "knocked.csv"),
                       "--out", str(live))
    assert code == 0, err
    warnings = [line for line in err.splitlines() if "warning" in line]
    assert len(warnings) == 1 and "the VRU saw a fault" in warnings[0], err
    t = float(re.search(r"detected at t = ([0-9.]+) s", warnings[0]).group(1)) - imu["time"][0]
    assert 150.0 <= t <= 160.0, t                                       # s
    assert cli("motion", "--imu", str(tmp_path / "knocked.csv"), "--out", str(batch),
               "-q")[0] == 0
    pd.testing.assert_frame_equal(pd.read_csv(live), pd.read_csv(batch), atol=0, rtol=0)


def test_tss1_says_settling_after_a_fault(cli, buoy, tmp_path):
    """A knock at 100 s: TSS1's status turns "settling" (u) for 60 s from the fault's
    detection, and "settled" (U) after; the other fields are those without the status."""
    imu = pd.read_csv(buoy)
    t = imu["time"] - imu["time"][0]
    k = int(np.searchsorted(t, 100.0))
    imu.loc[k:k + 1, "az"] += 20.0
    imu.to_csv(tmp_path / "knocked.csv", index=False)
    out = tmp_path / "tss1.txt"
    code, _, err = cli("stream", "--method", "motion", "--emit", "tss1", "--input",
                       str(tmp_path / "knocked.csv"), "--out", str(out))
    assert code == 0, err
    at = float(re.search(r"detected at t = ([0-9.]+) s", err).group(1)) - imu["time"][0]
    status = np.array([ln[13] for ln in out.read_bytes().decode().split("\r\n")[:-1]])
    assert (status[(t > 60.0) & (t < at - 0.01)] == "U").all()
    assert (status[(t >= at + 0.01) & (t < at + 59.9)] == "u").all()
    assert (status[t >= at + 60.1] == "U").all() and (t >= at + 60.1).any()
