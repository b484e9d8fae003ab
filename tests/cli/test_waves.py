"""inscomp waves end to end: the three inputs, the files it writes (together or none), the
directions' reference, the quality flags (columns, warning, page, netCDF), and its clear
errors."""

import numpy as np
import pytest

from inscomp.constants import G0

FROM_DEG, YAW_DEG = 250.0, 30.0


def _sea(seed=0, duration=2500.0, fs=2.0):
    rng = np.random.default_rng(seed)
    t = np.arange(0, duration, 1 / fs)
    f = np.linspace(0.06, 0.3, 300)
    amp = 0.1 * np.exp(-0.5 * ((f - 0.1) / 0.02) ** 2)
    ph = rng.uniform(0, 2 * np.pi, f.size)
    travel = np.deg2rad(FROM_DEG) + np.pi + rng.normal(0, 0.3, f.size)
    chi = np.outer(t, 2 * np.pi * f) + ph
    w2 = (2 * np.pi * f) ** 2
    return {"t": t, "heave": np.cos(chi) @ amp, "north": np.sin(chi) @ (amp * np.cos(travel)),
            "east": np.sin(chi) @ (amp * np.sin(travel)), "a_up": -np.cos(chi) @ (amp * w2)}


def _waves_csv(path):
    """WAVES.csv as a table: numbers as written, qc_tests as text ('' where passed)."""
    import pandas as pd

    return pd.read_csv(path, dtype={"qc_tests": str}, keep_default_na=False)


def _write(path, cols):
    names = list(cols)
    data = np.column_stack([cols[k] for k in names])
    np.savetxt(path, data, delimiter=",", header=",".join(names), comments="", fmt="%.9g")
    return path


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("waves")
    s = _sea()
    y = np.deg2rad(YAW_DEG)
    surge = s["north"] * np.cos(y) + s["east"] * np.sin(y)
    sway = -s["north"] * np.sin(y) + s["east"] * np.cos(y)
    n = s["t"].size
    zero = np.zeros(n)
    motion = _write(d / "motion.csv", {
        "time": s["t"], "roll_deg": zero, "pitch_deg": zero, "yaw_deg": np.full(n, YAW_DEG),
        "surge_m": surge, "sway_m": sway, "heave_m": s["heave"], "v_surge": zero,
        "v_sway": zero, "v_heave": zero})
    rng = np.random.default_rng(1)
    acc = {"time": s["t"], "ax": 0.01 * rng.normal(size=n), "ay": 0.01 * rng.normal(size=n),
           "az": -G0 - s["a_up"] + 0.001 * rng.normal(size=n)}
    accel = _write(d / "accel.csv", acc)
    imu = _write(d / "imu.csv", {**acc, "gx": zero, "gy": zero, "gz": zero})
    short = _write(d / "short.csv", {k: v[:1000] for k, v in acc.items()})
    keep = np.ones(n, bool)
    keep[3000:3010] = False
    gappy = _write(d / "gappy.csv", {"time": s["t"][keep], "heave_m": s["heave"][keep]})
    spiked = s["heave"].copy()
    spiked[int(1500.0 * 2.0)] += 2.0             # one 2 m spike at t = 1500 s: window 1
    spike = _write(d / "spike.csv", {"time": s["t"], "heave_m": spiked})
    return {"motion": motion, "accel": accel, "imu": imu, "short": short, "gappy": gappy,
            "spike": spike}


def test_motion_csv_gives_every_output(cli, files, tmp_path):

    out, spec, rep = tmp_path / "waves.csv", tmp_path / "spec.nc", tmp_path / "rep"
    code, stdout, err = cli("waves", files["motion"], "--out", out, "--spectra", spec,
                            "--report", rep)
    assert code == 0, err
    w = _waves_csv(out)
    assert list(w.columns) == ["start_time", "end_time", "hm0_m", "tp_s", "tm01_s", "tm02_s",
                               "hmax_m", "h13_m", "tz_s", "f_low_hz", "dp_deg", "dm_deg",
                               "spread_deg", "qc_flag", "qc_tests"]
    assert len(w) == 2
    assert list(w["qc_flag"]) == [1, 1] and list(w["qc_tests"]) == ["", ""]
    assert "warning" not in err
    np.testing.assert_allclose(w["end_time"] - w["start_time"], 1200.0)      # [s]
    np.testing.assert_allclose(w["tp_s"], 10.0, rtol=0.05)                    # [s]
    d = (w["dm_deg"].to_numpy() - FROM_DEG + 180) % 360 - 180
    assert np.all(np.abs(d) < 3.0)                                           # degrees true
    assert spec.stat().st_size > 0
    for name in ("index.html", "spectra.png", "parameters.png", "heave.png", "directions.png"):
        assert (rep / name).exists(), name
    assert "Hm0 [m]" in stdout and "Dm [deg]" in stdout
    assert "degrees true" in err


def test_directions_relative_to_the_vessel(cli, files, tmp_path):

    out = tmp_path / "rel.csv"
    code, _, err = cli("waves", files["motion"], "--direction", "vessel", "--out", out, "-q")
    assert code == 0, err
    d = (_waves_csv(out)["dm_deg"].to_numpy() - (FROM_DEG - YAW_DEG) + 180) % 360 - 180
    assert np.all(np.abs(d) < 3.0)                                           # from the bow


def test_level_accelerometer_agrees_with_the_heave(cli, files, tmp_path):

    a, m = tmp_path / "a.csv", tmp_path / "m.csv"
    assert cli("waves", files["accel"], "--accel-cols", "z=az", "--out", a, "-q").code == 0
    assert cli("waves", files["motion"], "--direction", "none", "--out", m, "-q").code == 0
    wa, wm = _waves_csv(a), _waves_csv(m)
    assert "dm_deg" not in wa.columns and "dm_deg" not in wm.columns
    for k in ("hm0_m", "tp_s", "tm02_s", "h13_m", "tz_s"):
        np.testing.assert_allclose(wa[k], wm[k], rtol=0.02, err_msg=k)


@pytest.mark.slow
def test_a_six_dof_log_goes_through_motion(cli, tmp_path):
    """A simulated buoy's raw IMU (industrial MEMS, 10 Hz): inscomp motion (delayed) then
    waves: Hm0 within 5 % of the window's true 4 std(heave), Tp within 8 % of the sea's."""
    from inscomp.io import read_table

    cfg = tmp_path / "c.toml"
    cfg.write_text("duration_s = 1300.0\nimu_rate_hz = 10.0\n")
    sim = tmp_path / "sim"
    assert cli("simulate", "buoy-jonswap", "--config", cfg, "--seed", "2", "--out", sim,
               "-q").code == 0
    out = tmp_path / "w.csv"
    code, _, err = cli("waves", sim / "imu.csv", "--out", out, "-q")
    assert code == 0, err
    w = _waves_csv(out)
    truth = read_table(sim / "truth.csv")["heave_m"].to_numpy()[:12000]
    assert w["hm0_m"][0] == pytest.approx(4 * truth.std(), rel=0.05)                # [m]
    assert w["tp_s"][0] == pytest.approx(10.0, rel=0.08)                            # [s]
    assert "spread_deg" in w.columns                     # relative to the buoy's x axis
    assert w["qc_flag"][0] == 1                          # a clean record passes QC
    code, _, err = cli("waves", sim / "imu.csv", "--direction", "true", "--out", out)
    assert code == 2 and "--mag-cols" in err


@pytest.mark.slow
@pytest.mark.parametrize("extra", [("--mode", "realtime"), ("--mode", "delayed"),
                                   ("--mode", "delayed", "--attitude", "vqf")])
def test_a_six_dof_log_with_a_magnetometer_gives_directions_true(cli, tmp_path, extra):
    """A buoy heading 60 deg with a magnetometer: ``--direction true --mag-cols`` (the VRU's
    heading from the field, both modes; offlineVQF's) reads the truth table's mean direction
    (waves on truth.csv, north/east from its yaw) within 2 deg in each window. Before, the
    VRU did not use the magnetometer, and with ``--attitude vqf`` its own frame was read as
    north (233 and 308 deg against 256 and 257 on a record of this kind). (vqf's causal
    heading errs by 25 deg for the first 1500 s of this buoy: docs/motion.md.)"""
    cfg = tmp_path / "c.toml"
    cfg.write_text("duration_s = 2500.0\nimu_rate_hz = 10.0\nmagnetometer = true\n"
                   "[buoy]\nheading_deg = 60.0\n")
    sim = tmp_path / "sim"
    assert cli("simulate", "buoy-jonswap", "--config", cfg, "--seed", "2", "--out", sim,
               "-q").code == 0
    out, ref = tmp_path / "w.csv", tmp_path / "t.csv"
    code, _, err = cli("waves", sim / "imu.csv", "--direction", "true", "--mag-cols",
                       "mx,my,mz", *extra, "--out", out, "-q")
    assert code == 0, err
    assert cli("waves", sim / "truth.csv", "--out", ref, "-q").code == 0
    w, t = _waves_csv(out), _waves_csv(ref)
    assert len(w) == len(t) == 2
    off = (w["dm_deg"] - t["dm_deg"] + 180.0) % 360.0 - 180.0
    assert np.all(np.abs(off) < 2.0), list(off)                                     # deg
    auto = tmp_path / "auto.csv"                 # --direction auto: true with a magnetometer
    assert cli("waves", sim / "imu.csv", "--mag-cols", "mx,my,mz", *extra, "--out", auto,
               "-q").code == 0
    assert auto.read_bytes() == out.read_bytes()


def _chunks_give_the_whole_records_outputs(cli, tmp_path, args, *processors):
    """``waves ARGS`` through motion's chunks (counted: 4000 samples in several pushes of
    ``processors``) and through the whole-record path (forced): the same WAVES.csv and
    spectra, byte for byte, and the same messages."""
    from contextlib import ExitStack
    from unittest import mock

    import xarray as xr

    import inscomp.cli.motion as cli_motion
    import inscomp.io.chunked as ch
    from inscomp_testing.chunked import counted_pushes

    with ExitStack() as stack:
        pushes = counted_pushes(stack, *processors)
        stack.enter_context(mock.patch.object(ch, "BLOCK_BYTES", 20_000))
        code, _, err = cli(*args, "--out", tmp_path / "a.csv", "--spectra", tmp_path / "a.nc")
    with mock.patch.object(cli_motion, "motion_pieces",
                           mock.Mock(side_effect=ch.WholeFileNeeded("test"))):
        code2, _, err2 = cli(*args, "--out", tmp_path / "b.csv", "--spectra", tmp_path / "b.nc")
    assert code == 0 and code2 == 0, err + err2
    assert sum(pushes) == 4000 and len(pushes) > 1
    assert (tmp_path / "a.csv").read_bytes() == (tmp_path / "b.csv").read_bytes()
    with xr.open_dataset(tmp_path / "a.nc") as a, xr.open_dataset(tmp_path / "b.nc") as b:
        a.attrs.pop("history"), b.attrs.pop("history")     # (the command lines differ)
        xr.testing.assert_identical(a, b)
    assert err.replace("a.csv", "b.csv").replace("a.nc", "b.nc") == err2


@pytest.mark.parametrize("extra", [(), ("--mode", "realtime"),
                                   ("--lever-arm-m", "0.3,0,-1", "--delay-s", "60")])
def test_a_six_dof_log_through_the_file_in_chunks_gives_the_whole_records_outputs(
        cli, buoy_sim, tmp_path, extra):
    """The raw IMU's motion through the file in chunks (cli.motion.motion_pieces) and through
    the whole-record path (forced) give the same WAVES.csv and spectra, byte for byte, and the
    same warnings; the chunked path ran, in several chunks."""


    from inscomp.motion.online import MotionProcessor
    from inscomp.motion.spilled import DelayedMotion

    imu = buoy_sim / "imu.csv"
    args = ("waves", imu, "--window-s", "100", "--welch-segment-s", "25", *extra)
    _chunks_give_the_whole_records_outputs(cli, tmp_path, args, DelayedMotion, MotionProcessor)


@pytest.mark.parametrize("extra", [("--direction", "true"),
                                   ("--direction", "true", "--attitude", "vqf"),
                                   ("--direction", "vessel", "--lever-arm-m", "0.3,0,-1")])
def test_a_six_dof_log_with_a_magnetometer_in_chunks_gives_the_whole_records_outputs(
        cli, tmp_path, extra):
    """Realtime with ``--mag-cols`` (the VRU's magnetic heading, or vqf's): the chunks of
    cli.motion.motion_pieces give the whole-record path's WAVES.csv and spectra byte for
    byte (north and east from surge, sway and yaw on both), in several chunks."""


    from inscomp.motion.online import MotionProcessor

    cfg = tmp_path / "c.toml"
    cfg.write_text("duration_s = 400.0\nimu_rate_hz = 10.0\nmagnetometer = true\n"
                   "[buoy]\nheading_deg = 60.0\n")
    assert cli("simulate", "buoy-jonswap", "--config", cfg, "--out", tmp_path / "sim",
               "-q").code == 0
    args = ("waves", tmp_path / "sim" / "imu.csv", "--window-s", "150", "--welch-segment-s",
            "30", "--mode", "realtime", "--mag-cols", "mx,my,mz", *extra)
    _chunks_give_the_whole_records_outputs(cli, tmp_path, args, MotionProcessor)


@pytest.mark.parametrize("defect", [None, "gap", "nan"])
def test_an_accelerometer_log_in_chunks_gives_the_whole_files_outputs(cli, files, tmp_path,
                                                                       defect):
    """A level accelerometer read and validated chunk by chunk (cli.common.open_input), its
    windows analysed in groups as the chunks come (waves.SeaStateStream), gives the
    whole-file path's WAVES.csv and SPEC.nc byte for byte, the same messages, or the same
    error and no file; with a gap split into parts, and several groups of windows."""
    from contextlib import ExitStack
    from unittest import mock

    import pandas as pd
    import xarray as xr

    import inscomp.cli.common as common
    import inscomp.waves.seastate as ss
    from inscomp.waves import SeaStateStream
    from inscomp_testing.chunked import counted_pushes, small_chunks, whole_path

    src = files["accel"]
    if defect is not None:
        df = pd.read_csv(src)
        if defect == "gap":
            df = df.drop(index=range(2600, 2610))      # 5.5 s missing at t = 1300 s
        else:
            df.loc[4700, "az"] = np.nan                # in the last chunk
        src = _write(tmp_path / f"{defect}.csv", {c: df[c].to_numpy() for c in df.columns})
    args = ("waves", src, "--accel-cols", "z=az", "--window-s", "300", "--on-gap", "split")
    outs = {k: (tmp_path / f"{k}.csv", tmp_path / f"{k}.nc") for k in ("a", "b")}
    with ExitStack() as stack:
        stack.enter_context(small_chunks(4096, 300))
        stack.enter_context(mock.patch.object(ss, "GROUP_SAMPLES", 1200))   # 2 windows
        pushes = counted_pushes(stack, SeaStateStream)
        a = cli(*args, "--out", outs["a"][0], "--spectra", outs["a"][1])
        with mock.patch.object(ss, "GROUP_SAMPLES", 1200):
            b = whole_path(cli, common, "open_input", *args, "--out", outs["b"][0],
                           "--spectra", outs["b"][1])
    assert (a.code, a.err.replace("a.csv", "b.csv").replace("a.nc", "b.nc")) == (b.code, b.err)
    if defect == "nan":
        assert a.code == 2 and "expected a finite number" in a.err
        assert not any(p.exists() for pair in outs.values() for p in pair)
        return
    assert a.code == 0, a.err
    assert len(pushes) > 10                      # the chunked path ran, in pieces
    assert outs["a"][0].read_bytes() == outs["b"][0].read_bytes()
    with xr.open_dataset(outs["a"][1]) as x, xr.open_dataset(outs["b"][1]) as y:
        x.attrs.pop("history"), y.attrs.pop("history")     # (the command lines differ)
        xr.testing.assert_identical(x, y)
    if defect == "gap":
        assert "split at 1 gap(s) into 2 segments" in a.err
        assert len(_waves_csv(outs["a"][0])) == 7    # 1300 s before the gap, 1195 s after


@pytest.mark.parametrize("fmt", ["csv", "parquet"])
@pytest.mark.parametrize("defect,policy", [
    (None, "error"), ("gap", "error"), ("gap", "split"), ("gap", "interpolate"),
    ("long_gap", "interpolate"), ("two_gaps", "split"), ("nan", "split"), ("back", "error"),
    ("jitter", "error"), ("nan_and_back", "error"), ("gap_and_nan", "error")])
def test_a_motion_table_in_chunks_gives_the_whole_files_outputs(cli, files, tmp_path, fmt,
                                                                defect, policy):
    """A MOTION.csv read in chunks (waves.inputs.MotionChunks; read again onto the grid where
    gaps are filled) gives the whole-file reader's WAVES.csv and SPEC.nc byte for byte, the
    same notes, or the same error (the one read_motion meets first, wherever in the file)
    and no file."""
    _motion_chunked_and_whole(cli, files, tmp_path, fmt, defect, policy)


@pytest.mark.parametrize("fmt", ["csv", "parquet"])
@pytest.mark.parametrize("defect,policy", [
    (None, "error"), ("gap", "split"), ("gap", "interpolate"), ("nan", "split"),
    ("back", "error")])
def test_a_motion_table_with_date_times_in_chunks_gives_the_whole_files_outputs(
        cli, files, tmp_path, fmt, defect, policy):
    """The same with the time as ISO 8601 date-times: text in a CSV, a timestamp column in
    Parquet."""
    _motion_chunked_and_whole(cli, files, tmp_path, fmt, defect, policy, iso=True)


def _motion_chunked_and_whole(cli, files, tmp_path, fmt, defect, policy, iso=False):
    from contextlib import ExitStack
    from unittest import mock

    import pandas as pd
    import xarray as xr

    import inscomp.waves.inputs as wi
    import inscomp.waves.seastate as ss
    from inscomp.io.chunked import WholeFileNeeded
    from inscomp_testing.chunked import small_chunks

    df = pd.read_csv(files["motion"])
    t = df["time"].to_numpy().copy()
    if defect in ("gap", "two_gaps", "gap_and_nan"):
        t[2600:] += 3.0                                # 3 s missing at t = 1300 s
    if defect == "two_gaps":
        t[4000:] += 2.0
    if defect == "long_gap":
        t[2600:] += 30.0                               # longer than --max-fill-s 10 s
    if defect in ("back", "nan_and_back"):
        t[4500] = t[4498]
    if defect == "jitter":
        t[4200] += 0.2
    df["time"] = t
    if defect in ("nan", "nan_and_back", "gap_and_nan"):
        df.loc[4900 if defect != "nan_and_back" else 4990, "heave_m"] = np.nan
    src = tmp_path / f"m.{fmt}"
    if iso:        # 2026-03-01T06:00:00Z + t, to the microsecond
        stamps = pd.Timestamp("2026-03-01T06:00:00Z") + pd.to_timedelta(np.round(t * 1e6),
                                                                         unit="us")
        df["time"] = stamps if fmt == "parquet" else \
            stamps.strftime("%Y-%m-%dT%H:%M:%S.%fZ")
    if fmt == "csv" and iso:
        df.to_csv(src, index=False)
    elif fmt == "csv":
        _write(src, {c: df[c].to_numpy() for c in df.columns})
    else:
        df.to_parquet(src, index=False)
    args = ("waves", src, "--window-s", "300", "--on-gap", policy)
    outs = {k: (tmp_path / f"{k}.csv", tmp_path / f"{k}.nc") for k in ("a", "b")}
    runs = {}
    for k in ("a", "b"):
        with ExitStack() as stack:
            stack.enter_context(small_chunks(4096, 300))
            stack.enter_context(mock.patch.object(ss, "GROUP_SAMPLES", 1200))  # 2 windows
            if k == "b":
                stack.enter_context(mock.patch.object(
                    wi.MotionChunks, "__init__",
                    mock.Mock(side_effect=WholeFileNeeded("test: the whole file"))))
            else:
                seen = []
                values = wi.MotionChunks._values

                def counted(self, chunk, _values=values, seen=seen):
                    seen.append(chunk.n)
                    return _values(self, chunk)
                stack.enter_context(mock.patch.object(wi.MotionChunks, "_values", counted))
            runs[k] = cli(*args, "--out", outs[k][0], "--spectra", outs[k][1])
    assert len(seen) > 10                       # the chunked path ran, in chunks
    a, b = runs["a"], runs["b"]
    assert (a.code, a.err.replace("a.csv", "b.csv").replace("a.nc", "b.nc")) == (b.code, b.err)
    if b.code:
        assert not any(p.exists() for pair in outs.values() for p in pair)
        assert defect in ("gap", "long_gap", "nan", "back", "jitter", "nan_and_back",
                          "gap_and_nan"), b.err
        return
    assert outs["a"][0].read_bytes() == outs["b"][0].read_bytes()
    with xr.open_dataset(outs["a"][1]) as x, xr.open_dataset(outs["b"][1]) as y:
        x.attrs.pop("history"), y.attrs.pop("history")     # (the command lines differ)
        xr.testing.assert_identical(x, y)


def _whole_and_chunked(cli, src, tmp_path, *args):
    """``inscomp waves SRC ARGS`` in chunks (small) and through the whole-file readers: both
    runs (code, out, err) and their WAVES.csv paths."""
    from contextlib import ExitStack
    from unittest import mock

    import inscomp.cli.common as common
    import inscomp.waves.inputs as wi
    from inscomp.io.chunked import WholeFileNeeded
    from inscomp_testing.chunked import small_chunks

    runs = []
    for k in ("a", "b"):
        out = tmp_path / f"{k}.csv"
        with ExitStack() as stack:
            stack.enter_context(small_chunks(2048, 100))
            if k == "b":
                refuse = mock.Mock(side_effect=WholeFileNeeded("test: the whole file"))
                stack.enter_context(mock.patch.object(wi.MotionChunks, "__init__", refuse))
                stack.enter_context(mock.patch.object(common, "open_input", refuse))
            r = cli("waves", src, *args, "--out", out)
        runs.append((r, out))
    return runs


@pytest.mark.parametrize("kind", ["motion", "accel"])
def test_the_readers_error_comes_before_the_analysis_errors(cli, tmp_path, kind):
    """A 1 Hz record (its Nyquist frequency below the band) with a NaN near its end: the
    whole-file path reads and checks the file before analysing it, so the NaN is the error,
    on the chunked path too (the analysis's error is held until the file is read)."""
    n = 3000
    t = np.arange(n) * 1.0
    z = 0.1 * np.sin(2 * np.pi * 0.1 * t)
    if kind == "motion":
        z[2900] = np.nan
        src = _write(tmp_path / "mot.csv", {"time": t, "heave_m": z})
        args = ()
    else:
        az = -G0 + 0.01 * z
        az[2900] = np.nan
        src = _write(tmp_path / "acc.csv", {"time": t, "ax": 0 * t, "ay": 0 * t, "az": az})
        args = ("--accel-cols", "z=az")
    (a, out_a), (b, out_b) = _whole_and_chunked(cli, src, tmp_path, *args)
    assert a.code == b.code == 2
    assert a.err == b.err and "expected a finite number" in a.err, a.err + b.err
    assert not out_a.exists() and not out_b.exists()


def test_a_short_part_is_skipped_unanalysed(cli, tmp_path):
    """A middle part between gaps, shorter than a window, whose own steps are irregular
    against its first ones (0.6 s, then 0.4 s: within the reader's 25 % of the record's
    0.5 s): skipped as the whole-file path skips it, not analysed (and refused)."""
    t = [0.0]
    for step, k in ((0.5, 4999), (20.0, 1), (0.6, 101), (0.4, 200), (20.0, 1), (0.5, 4999)):
        for _ in range(k):
            t.append(t[-1] + step)
    t = np.array(t)
    src = _write(tmp_path / "p.csv", {"time": t, "heave_m": 0.3 * np.sin(2 * np.pi * 0.1 * t)})
    (a, out_a), (b, out_b) = _whole_and_chunked(cli, src, tmp_path, "--on-gap", "split")
    assert a.code == b.code == 0, a.err + b.err
    assert "1 part(s) between gaps shorter than one window were skipped" in a.err
    assert a.err.replace("a.csv", "b.csv") == b.err
    assert out_a.read_bytes() == out_b.read_bytes()


def test_segment_counts_from_a_first_sample_a_gap_leaves_alone(cli, tmp_path):
    """A first sample, then a gap: the split drops its part of one sample, and --segment
    still counts from it (the record's first sample), on the chunked path and the
    whole-file path alike."""
    t = np.r_[0.0, 100.0 + np.arange(5000) * 0.5]
    src = _write(tmp_path / "lone.csv", {"time": t,
                                         "heave_m": 0.3 * np.sin(2 * np.pi * 0.1 * t)})
    (a, out_a), (b, out_b) = _whole_and_chunked(cli, src, tmp_path, "--on-gap", "split",
                                                "--window-s", "300", "--segment", "400:1700")
    assert a.code == b.code == 0, a.err + b.err
    assert out_a.read_bytes() == out_b.read_bytes()
    w = _waves_csv(out_a)
    assert w["start_time"].iloc[0] == 400.0 and len(w) == 4   # s: from t = 0, not 100


def test_a_one_sample_motion_table_gets_one_error_line(cli, tmp_path):
    src = tmp_path / "one.csv"
    src.write_text("time,heave_m\n0,0.27\n")
    (a, _), (b, _) = _whole_and_chunked(cli, src, tmp_path)
    assert a.code == b.code == 2 and a.err == b.err
    assert a.err.strip().splitlines() == [
        f"inscomp: error: {src}: column 'time': expected at least 2 samples, got 1"]


def test_only_the_first_part_keeps_its_heave():
    """The heave of every window is kept for the report's line plot in the first part
    only (up to its limit): a record split into many parts holds the envelope, not each
    part's heave."""
    from inscomp.cli.waves import _analyse
    from inscomp.waves import WaveOptions, concatenate

    opts = WaveOptions(window_s=60.0, segment_s=20.0)
    pieces = []
    for i in range(4):
        t = 1000.0 * i + np.arange(600) / 4.0
        pieces.append((i, t, 0.2 * np.sin(2 * np.pi * 0.12 * t), None))
    results, skipped = _analyse(iter(pieces), "x.csv", "displacement", "true", None, opts)
    assert skipped == 0 and len(results) == 4
    assert results[0].heave_m is not None
    assert all(r.heave_m is None for r in results[1:])
    res = concatenate(results)
    assert res.heave_m is None and res.heave_preview.low.shape[0] == res.n_windows


@pytest.mark.parametrize("args,match", [
    (("short", "--accel-cols", "z=az"), "at least one window long"),
    (("accel", "--accel-cols", "x=ax"), "expected a vertical axis"),
    (("gappy",), "got a gap of 5.5 s"),
    (("accel", "--band", "0.03:5"), "below the Nyquist frequency 1 Hz"),
    (("accel", "--overlap", "1"), r"overlap: expected a fraction in \[0, 1\)"),
    (("motion", "--segment", "5:1"), "START < END"),
    (("accel", "--direction", "true"), "no heading"),
])
def test_bad_input_gets_one_clear_error(cli, files, tmp_path, args, match):
    out = tmp_path / "w.csv"
    code, _, err = cli("waves", files[args[0]], *args[1:], "--out", out)
    assert code == 2, err
    lines = [ln for ln in err.splitlines() if ln.startswith("inscomp: error:")]
    assert len(lines) == 1 and __import__("re").search(match, lines[0]), err
    assert not out.exists()


def test_gaps_split_into_parts(cli, files, tmp_path):

    out = tmp_path / "w.csv"
    code, _, err = cli("waves", files["gappy"], "--on-gap", "split", "--out", out)
    assert code == 0, err
    w = _waves_csv(out)
    assert len(w) == 1 and w["start_time"][0] == 0.0     # the part after the gap is too short
    assert "split at 1 gap" in err


def test_outputs_appear_together_or_not_at_all(cli, files, tmp_path):
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("keep")
    out, spec = tmp_path / "w.csv", tmp_path / "s.nc"
    code, _, err = cli("waves", files["motion"], "--out", out, "--spectra", spec,
                       "--report", mine)
    assert code == 2 and "inscomp did not make" in err
    assert not out.exists() and not spec.exists()
    assert [p.name for p in mine.iterdir()] == ["notes.txt"]


@pytest.mark.slow
def test_flume_record_through_the_command_line(cli, shared_data, tmp_path):

    path = shared_data / "flume" / "4021_1.csv"
    if not path.exists():
        pytest.skip(f"{path} absent")
    out = tmp_path / "w.csv"
    code, _, err = cli("waves", path, "--time-col", "Time [s]", "--accel-cols",
                       "z=ACC_Heave_SB [m/s2]", "--segment", "30:", "--window-s", "22",
                       "--band", "0.3:3", "--out", out, "-q")
    assert code == 0, err
    w = _waves_csv(out)
    assert w["tz_s"][0] == pytest.approx(1.269, rel=0.01)                          # [s]
    assert w["qc_flag"][0] == 1


def test_segment_counts_from_the_records_start_across_a_split(cli, shared_data, tmp_path):
    """With --on-gap split, --segment counts from the record's first sample, not from each
    part's: the flume record with 0.5 s cut out at 25 s, --segment 30: gives the window of
    the record without the gap (it said the record lasted 25 s), --segment 10: gives no
    window starting after the gap (it analysed a span shifted to 35.5 s)."""
    import pandas as pd

    path = shared_data / "flume" / "4021_1.csv"
    if not path.exists():
        pytest.skip(f"{path} absent")
    d = pd.read_csv(path)
    t = d["Time [s]"]
    gapped = tmp_path / "gap.csv"
    d[(t < 25.0) | (t >= 25.5)].to_csv(gapped, index=False)
    common = ["--time-col", "Time [s]", "--accel-cols", "z=ACC_Heave_SB [m/s2]",
              "--window-s", "22", "--band", "0.3:3", "-q"]
    whole, split = tmp_path / "whole.csv", tmp_path / "split.csv"
    assert cli("waves", path, "--segment", "30:", "--out", whole, *common)[0] == 0
    code, _, err = cli("waves", gapped, "--on-gap", "split", "--segment", "30:", "--out",
                       split, *common)
    assert code == 0, err
    a, b = _waves_csv(whole), _waves_csv(split)
    assert b["start_time"][0] == pytest.approx(a["start_time"][0], abs=0.02)      # [s]
    assert b["tz_s"][0] == pytest.approx(a["tz_s"][0], rel=1e-9)                  # [s]
    early = tmp_path / "early.csv"
    code, _, err = cli("waves", gapped, "--on-gap", "split", "--segment", "0:24.5",
                       "--out", early, *common)
    assert code == 0, err
    assert _waves_csv(early)["end_time"][0] <= t.iloc[0] + 24.5 + 1e-9              # [s]


def test_a_flagged_window_is_named_in_the_outputs_and_a_warning(cli, files, tmp_path):
    """A 2 m spike in the second window: WAVES.csv says so in its last two columns (the
    others as they would be), one warning on stderr names the count and the first window's
    start (none with --quiet), the page and SPEC.nc carry the flag."""
    import xarray as xr


    out, spec, rep = tmp_path / "w.csv", tmp_path / "s.nc", tmp_path / "rep"
    code, stdout, err = cli("waves", files["spike"], "--out", out, "--spectra", spec,
                            "--report", rep)
    assert code == 0, err
    w = _waves_csv(out)
    assert list(w.columns)[-2:] == ["qc_flag", "qc_tests"]
    assert list(w["qc_flag"]) == [1, 4]
    assert w["qc_tests"][0] == ""
    assert "spike" in w["qc_tests"][1].split(";")
    warnings = [ln for ln in err.splitlines() if ln.startswith("inscomp: warning:")]
    assert len(warnings) == 1
    assert "flagged 1 of 2 window(s)" in warnings[0] and "t = 1200.0 s" in warnings[0]
    assert stdout.splitlines()[0].split()[-1] == "qc"
    page = (rep / "index.html").read_text(encoding="utf-8")
    assert "Quality control" in page and "FAIL: spike" in page
    with xr.open_dataset(spec) as ds:
        assert list(ds["qc_flag"].values) == [1, 4]
        assert list(ds["qc_flag"].attrs["flag_values"]) == [1, 2, 3, 4]
        assert ds["qc_flag"].attrs["flag_meanings"] == "pass not_evaluated suspect fail"
        assert ds["qc_spike"].values[1] == 4
        assert ds["hm0"].attrs["ancillary_variables"] == "qc_flag"
    code, _, err = cli("waves", files["spike"], "-q")
    assert code == 0 and "warning" not in err


def test_batch_key_figures_leave_flagged_windows_out(tmp_path):
    """inscomp batch's waves figures (the highest Hm0, its Tp, Hmax) come from the windows
    that passed, with the count flagged beside them; a WAVES.csv without flags as before."""
    from inscomp.cli.batch import _waves_figures

    head = "start_time,end_time,hm0_m,tp_s,tm01_s,tm02_s,hmax_m,h13_m,tz_s,f_low_hz"
    rows = ["0,1200,2.0,10.0,8.5,8.0,3.5,1.9,7.9,0.035",
            "1200,2400,16.2,33.3,10.6,6.9,75.1,7.2,11.7,0.03",
            "2400,3600,2.1,9.8,8.4,7.9,3.4,2.0,8.0,0.035"]
    flags = [",1,", ",4,spike;low_frequency", ",3,noise"]
    out = tmp_path / "w.csv"
    out.write_text("\n".join([head + ",qc_flag,qc_tests"]
                             + [r + f for r, f in zip(rows, flags, strict=True)]) + "\n")
    figs, n = _waves_figures(out, None, {}, [])
    assert n == 3 and figs["qc_flagged"] == 2
    assert (figs["hm0_m"], figs["tp_s"], figs["hmax_m"]) == (2.0, 10.0, 3.5)
    old = tmp_path / "old.csv"
    old.write_text("\n".join([head] + rows) + "\n")
    figs, n = _waves_figures(old, None, {}, [])
    assert "qc_flagged" not in figs and (figs["hm0_m"], figs["hmax_m"]) == (16.2, 75.1)
