"""Recordings inscomp has not seen: the shared ones varied the way another recording of the
same kind would differ, made on the fly in a temporary folder (never copied into the
repository), through the command line as the README and docs run it.

- ``flume/``: other cuts, 50 Hz, time in ms or ISO text, columns renamed and reordered, the
  axis negated with its option, a constant bias, a filled gap: the wave period within 1 % of
  the wave maker's (docs/waves.md), the heave within the README's bar against the camera;
  NaN rows and gaps a clear error.
- ``static_adis16405/``: cuts of 30 min and 1 h and the record at 50 Hz: ``allan``'s noise
  density within its stated 1-sigma of the whole record's; ``calibrate`` says when a record
  is too long for constant gains.
- ``gnss_imu/walk_0827``: ``navigate`` on the IMU cut by 20 s at both ends, GNSS at 1 Hz, the
  IMU time shifted by 50 ms and told so, ``--vehicle pedestrian``: errors of the size of
  docs/navigation.md's.
- ``broad/``: half trials and 100 Hz, vqf and the default attitude: BROAD's inclination error.

Each folder is skipped when absent. The figures measured when these tests were written are in
the comments beside each bound.
"""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

pd = pytest.importorskip("pandas")

NOMINAL_T = {"4021_1": 1.269, "4061_1": 1.158}     # s: the wave maker's period (README)
T_COL, SB, PS = "Time [s]", "ACC_Heave_SB [m/s2]", "ACC_HEAVE_PS [m/s2]"
HEAVE = "Heave [m]"


def _folder(shared_data, name):
    path = shared_data / name
    if not path.is_dir():
        pytest.skip(f"{path} absent")
    return path


def _write(df, path, **kw):
    df.to_csv(path, index=False, **kw)
    return path


# ---- flume ----------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def flume(shared_data, tmp_path_factory):
    """The variations of both flume records: {(file, variation): (path, input options)}."""
    folder = _folder(shared_data, "flume")
    d = tmp_path_factory.mktemp("flume")
    out = {}
    for name in NOMINAL_T:
        src = folder / f"{name}.csv"
        if not src.exists():
            pytest.skip(f"{src} absent")
        df = pd.read_csv(src)
        t = df[T_COL].to_numpy()
        std = ["--time-col", T_COL, "--accel-cols", f"z={SB}"]
        out[name, "as recorded"] = (src, std)
        out[name, "10-50 s"] = (_write(df[(t >= 10) & (t < 50)], d / f"{name}_cut.csv"), std)
        out[name, "50 Hz"] = (_write(df.iloc[::4], d / f"{name}_50hz.csv"), std)
        flipped = df.copy()
        flipped[SB] = -flipped[SB]
        out[name, "axis negated"] = (_write(flipped, d / f"{name}_neg.csv"),
                                     ["--time-col", T_COL, "--accel-cols", f"z=-{SB}"])
        biased = df.copy()
        biased[SB] = biased[SB] + 0.05                  # m/s^2
        out[name, "bias 0.05 m/s^2"] = (_write(biased, d / f"{name}_bias.csv"), std)
        ms = pd.DataFrame({"other": df[PS], "acc_up": df[SB], "t_ms": (t * 1000).round(3)})
        out[name, "time in ms, renamed"] = (
            _write(ms, d / f"{name}_ms.csv"),
            ["--time-col", "t_ms", "--time-unit", "ms", "--accel-cols", "z=acc_up"])
        iso = pd.DataFrame({
            "stamp": (pd.Timestamp("2024-05-01T12:00:00Z") + pd.to_timedelta(t, unit="s"))
            .strftime("%Y-%m-%dT%H:%M:%S.%fZ"), "az": df[SB]})
        out[name, "ISO time"] = (_write(iso, d / f"{name}_iso.csv"),
                                 ["--time-col", "stamp", "--time-unit", "iso", "--accel-cols",
                                  "z=az"])
        out[name, "gap of 0.5 s"] = (_write(df.drop(index=range(5000, 5100)),
                                            d / f"{name}_gap.csv"), std)
    return out


FLUME_VARIATIONS = ["as recorded", "10-50 s", "50 Hz", "axis negated", "bias 0.05 m/s^2",
                    "time in ms, renamed", "ISO time"]


@pytest.mark.parametrize("name", sorted(NOMINAL_T))
def test_flume_period_within_one_percent_of_the_wave_makers(flume, cli, name):
    """``spectrum``: the period within 1 % of the wave maker's on every variation (measured
    -0.5 to -0.3 % on 4021_1, +0.1 to +0.4 % on 4061_1), and the same frequency as the record
    as written wherever the samples are the same (within 0.01 %: the ISO text's microseconds
    read as float64 seconds since 1970 move the step by 25 ppm)."""
    f0 = {}
    for var in FLUME_VARIATIONS:
        path, opts = flume[name, var]
        code, out, err = cli("spectrum", path, *opts, "--json")
        assert code == 0, (var, err)
        spec = json.loads(out)
        assert spec["period_s"] == pytest.approx(NOMINAL_T[name], rel=0.01), var      # s
        f0[var] = spec["f0_hz"]
    for var in ("50 Hz", "axis negated", "bias 0.05 m/s^2", "time in ms, renamed", "ISO time"):
        assert f0[var] == pytest.approx(f0["as recorded"], rel=1e-4), var             # Hz


def _heave(cli, tmp_path, path, opts, segment="0:20"):
    """``calibrate`` on the still water, then ``process --method periodic``: (time [s], heave
    [m]) as written."""
    cal = tmp_path / f"{path.stem}.json"
    code, _, err = cli("calibrate", path, *opts, "--segment", segment, "--out", cal, "-q")
    assert code == 0, err
    out = tmp_path / f"{path.stem}_heave.csv"
    code, _, err = cli("process", path, *opts, "--method", "periodic", "--calibration", cal,
                       "--out", out, "-q")
    assert code == 0, err
    df = pd.read_csv(out)
    return df["time"], df["pz"].to_numpy()


@pytest.mark.slow
def test_flume_heave_through_the_variations(flume, cli, tmp_path, shared_data):
    """``calibrate`` on the still water (the first 20 s as recorded) and ``process --method
    periodic``: the README's bar against the camera (correlation > 0.88, RMS error below
    55 % of the heave RMS; measured 0.905 and 5.1 mm on 4021_1 at 200 Hz and at 50 Hz); the
    same heave within 10 um wherever the samples are the same (time in ms, ISO, negated axis,
    a bias the calibration takes)."""
    name = "4021_1"
    ref = pd.read_csv(shared_data / "flume" / f"{name}.csv")
    t_ref, h_ref = ref[T_COL].to_numpy(), ref[HEAVE].to_numpy()
    base = None
    for var in ("as recorded", "50 Hz", "axis negated", "bias 0.05 m/s^2",
                "time in ms, renamed", "ISO time", "10-50 s"):
        path, opts = flume[name, var]
        t, x = _heave(cli, tmp_path, path, opts, segment="0:10" if var == "10-50 s" else "0:20")
        if var == "time in ms, renamed":
            t = t.to_numpy() / 1000.0                                                 # s
        elif var == "ISO time":
            t = (pd.to_datetime(t) - pd.Timestamp("2024-05-01T12:00:00Z")).dt.total_seconds()
        t = np.asarray(t, float)
        waves = t >= 30.0                                                             # s
        h = np.interp(t[waves], t_ref, h_ref)
        corr = np.corrcoef(x[waves], h)[0, 1]
        rms = np.sqrt(np.mean((x[waves] - h) ** 2))                                   # m
        assert corr > 0.88 and rms < 0.55 * np.sqrt(np.mean(h ** 2)), (var, corr, rms)
        if var == "as recorded":
            base = x
        elif var in ("axis negated", "bias 0.05 m/s^2", "time in ms, renamed", "ISO time"):
            np.testing.assert_allclose(x, base, rtol=0, atol=1e-5, err_msg=var)       # m


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(NOMINAL_T))
def test_flume_waves_period_within_one_percent(flume, cli, tmp_path, name):
    """``waves`` as docs/waves.md runs it (t >= 30 s, one 22 s window, 0.3-3 Hz): Tz within
    1 % of the wave maker's period at 50 Hz and with a 0.5 s gap filled (measured -0.17 %
    and +0.86 % at 50 Hz)."""
    for var, extra in (("50 Hz", []), ("gap of 0.5 s", ["--on-gap", "interpolate"])):
        path, opts = flume[name, var]
        out = tmp_path / f"{name}_{var[:3]}.csv"
        code, _, err = cli("waves", path, *opts, *extra, "--segment", "30:", "--window-s",
                           "22", "--band", "0.3:3", "--out", out, "-q")
        assert code == 0, (var, err)
        w = pd.read_csv(out)
        assert w["tz_s"][0] == pytest.approx(NOMINAL_T[name], rel=0.01), var          # s


def test_flume_bad_rows_are_one_clear_error(flume, cli, tmp_path):
    """A few NaN rows, a gap, and epoch seconds written with too few digits (the stamps
    repeat: the chunked validator divided by a step of 0 s, exit 1): exit 2 and one line
    naming the column and the line."""
    path, opts = flume["4021_1", "as recorded"]
    df = pd.read_csv(path)
    nan = df.copy()
    nan.loc[[3000, 3001, 7000], SB] = np.nan
    coarse = df.copy()
    coarse[T_COL] = [f"{1.7e9 + v:.10g}" for v in df[T_COL]]      # 0.1 s resolution at 200 Hz
    cases = {
        "nan": (_write(nan, tmp_path / "nan.csv"),
                f"column '{SB}': expected a finite number, got nan at line 3002"),
        "gap": (flume["4021_1", "gap of 0.5 s"][0],
                "got a gap of 0.505 s (100 missing samples) at line 5002"),
        "coarse": (_write(coarse, tmp_path / "coarse.csv"),
                   f"column '{T_COL}': expected strictly increasing time, got a duplicate time "
                   f"stamp"),
    }
    for case, (src, message) in cases.items():
        for command in (["spectrum"], ["process", "--method", "periodic", "--out",
                                       tmp_path / "o.csv"]):
            code, _, err = cli(*command[:1], src, *opts, *command[1:], "-q")
            assert code == 2, (case, command[0], err)
            (line,) = err.strip().splitlines()
            assert line.startswith("inscomp: error: ") and message in line, (case, line)
    assert not (tmp_path / "o.csv").exists()


# ---- static ADIS16405 -----------------------------------------------------------------------

@pytest.fixture(scope="module")
def adis(shared_data):
    """The 2.8 h record at rest: time [s], accelerometers [m/s^2], gyros [rad/s]."""
    path = _folder(shared_data, "static_adis16405") / "adis16405_static_1.csv.gz"
    if not path.exists():
        pytest.skip(f"{path} absent")
    df = pd.read_csv(path)
    acc = df[["accel_x_g", "accel_y_g", "accel_z_g"]].to_numpy() * 9.80665
    gyr = np.deg2rad(df[["gyro_x_dps", "gyro_y_dps", "gyro_z_dps"]].to_numpy())
    return df["time_s"].to_numpy(), acc, gyr


def _allan(acc, gyr, fs):
    from inscomp.sensors.allan import allan

    names = ["ax", "ay", "az", "gx", "gy", "gz"]
    res = allan(np.concatenate([acc, gyr], axis=1), fs, names=names,
                kinds=["accel"] * 3 + ["gyro"] * 3)
    return {r.name: r for r in res}


@pytest.mark.slow
def test_adis_noise_terms_of_cuts_agree_with_the_whole_record(adis):
    """``allan`` on the first 30 min, the second hour and the record averaged to 50 Hz (an
    integrating sensor's 50 Hz output) against the whole 2.8 h: the noise density within
    the two stated 1-sigma (measured 0.0-0.5 sigma), within 10 % on the accelerometers
    (measured up to 9.0 %; the median the estimator used before jumped by 11 % between 1 h
    and 2.8 h) and 5 % on the gyros (4.0 % at 50 Hz, 1.7 % on the cuts); the gyros' bias
    instability within 2.5 of its stated sigma (1.7). The accelerometers' floor moves more
    than its statistical sigma says (16 % between 30 min cuts against 3-10 %), so only its
    size is held: within 35 %."""
    t, acc, gyr = adis
    fs = 100.0                                                                        # Hz
    whole = _allan(acc, gyr, fs)
    n = acc.shape[0] // 2 * 2
    cuts = {"first 30 min": (slice(0, 180_000), fs), "second hour": (slice(360_000, 720_000), fs),
            "50 Hz": (None, fs / 2)}
    for cut, (sl, rate) in cuts.items():
        if sl is None:
            a = acc[:n].reshape(-1, 2, 3).mean(axis=1)
            g = gyr[:n].reshape(-1, 2, 3).mean(axis=1)
        else:
            a, g = acc[sl], gyr[sl]
        part = _allan(a, g, rate)
        for ch, w in whole.items():
            p = part[ch]
            assert abs(p.noise_density - w.noise_density) < np.hypot(
                p.noise_density_sd, w.noise_density_sd), (cut, ch)
            assert p.noise_density == pytest.approx(
                w.noise_density, rel=0.10 if w.kind == "accel" else 0.05), (cut, ch)
            if w.kind == "gyro":
                assert abs(p.bias_instability - w.bias_instability) < 2.5 * np.hypot(
                    p.bias_instability_sd, w.bias_instability_sd), (cut, ch)
            else:
                assert p.bias_instability == pytest.approx(w.bias_instability, rel=0.35)


@pytest.mark.slow
def test_adis_calibrate_says_when_the_record_is_too_long_for_constant_gains(adis):
    """``calibrate`` (the thesis's constant gains) on the record at rest: the 2.8 h are
    refused naming the column and the fix (the residual velocity reaches 42.6 m/s, 176 times
    what the noise explains: the bias wanders); a 30 min cut is calibrated with a warning on
    the axes whose residual velocity the noise does not explain (14-19 times), a 20 s one
    without."""
    from inscomp.errors import InputError
    from inscomp.records import ImuRecord
    from inscomp.thesis.calibration import calibrate

    t, acc, _ = adis
    cols = ("accel_x_g", "accel_y_g", "accel_z_g")
    rec = ImuRecord(time=t, f_b=acc, columns=cols, source="adis.csv")
    with pytest.raises(InputError, match=r"^adis\.csv: column 'accel_x_g': expected a residual "
                                         r"velocity at rest .*shorter stationary segment"):
        calibrate(rec)
    k = slice(540_000, 720_000)
    half_hour = calibrate(ImuRecord(time=t[k], f_b=acc[k], columns=cols))
    assert [n.split("'")[1] for n in half_hour.notes] == ["accel_x_g", "accel_y_g"]
    k = slice(540_000, 542_000)
    assert calibrate(ImuRecord(time=t[k], f_b=acc[k], columns=cols)).notes == ()


# ---- the handheld walk ----------------------------------------------------------------------

NAV = ["--profile", "icm45686", "--imu-rpy-deg", "180,0,-90", "--lever-arm-m", "0,0.05,0",
       "--smooth"]
SCORE = re.compile(r"(filter|smoother): horizontal error at (\d+) withheld fixed epochs: RMS "
                   r"([\d.]+) m, 95 % ([\d.]+) m, max ([\d.]+) m")


@pytest.fixture(scope="module")
def walk(shared_data, tmp_path_factory, cli):
    """The walk's IMU converted to a table on GPS time (``inscomp convert``), cut by 20 s at
    both ends and shifted by +50 ms; the RTK solution thinned to 1 Hz."""
    folder = _folder(shared_data, "gnss_imu") / "walk_0827"
    for f in ("imu_1730.csv", "imu_1730.csv.tag", "gnss_1730_sf.pos"):
        if not (folder / f).exists():
            pytest.skip(f"{folder / f} absent")
    d = tmp_path_factory.mktemp("walk")
    table = d / "imu.csv"
    code, _, err = cli("convert", folder / "imu_1730.csv", "--out", table, "-q")
    assert code == 0, err
    imu = pd.read_csv(table)
    t = imu["time"].to_numpy()
    _write(imu[(t >= t[0] + 20.0) & (t <= t[-1] - 20.0)], d / "imu_cut.csv", float_format="%.17g")
    shifted = imu.copy()
    shifted["time"] = shifted["time"] + 0.05                                         # s
    _write(shifted, d / "imu_late.csv", float_format="%.17g")
    lines = (folder / "gnss_1730_sf.pos").read_text().splitlines(keepends=True)
    (d / "gnss_1hz.pos").write_text("".join(
        ln for ln in lines if ln.startswith("%") or ln.split()[1].endswith(".999")))
    return {"raw": folder / "imu_1730.csv", "table": table, "cut": d / "imu_cut.csv",
            "late": d / "imu_late.csv", "gnss": folder / "gnss_1730_sf.pos",
            "gnss_1hz": d / "gnss_1hz.pos", "dir": d}


def _navigate(cli, walk, imu, *extra, gnss="gnss", outages=("--outage-every", "30:15:40:-30")):
    code, _, err = cli("navigate", "--imu", walk[imu], "--gnss", walk[gnss], *NAV, *outages,
                       *extra, "--out", walk["dir"] / "nav.csv")
    assert code == 0, err
    assert "Traceback" not in err
    scores = {m.group(1): tuple(float(m.group(k)) for k in (3, 4, 5)) for m in SCORE.finditer(err)}
    assert set(scores) == {"filter", "smoother"}, err
    assert all(np.isfinite(v).all() for v in scores.values())
    return scores                                  # RMS, 95 %, max [m] of filter and smoother


@pytest.mark.slow
def test_walk_navigates_through_the_variations(cli, walk):
    """docs/navigation.md's command (withheld 15 s windows from 40 s, one run; measured filter
    RMS 1.33 m, max 3.71 m; smoother 0.16 m): the converted table (``--sampling point``, the
    raw log's samples) gives the raw log's numbers; ``--vehicle pedestrian`` (1.33 m, 0.16 m)
    holds the bounds of tests/nav/test_walk_data.py (1.5 m, 4.5 m, 0.25 m); the IMU cut by
    20 s at both ends (windows from 20 s; measured filter 1.63 m, max 5.04 m, smoother 0.17
    m) within 1.8 m, 5.5 m and 0.25 m; GNSS at 1 Hz is coarser (1.27 m, smoother 0.13 m:
    within 2 m and 0.4 m); the IMU 50 ms late and told so (``--imu-time-offset-s -0.05``)
    gives the same numbers to the millimetre. One placement of the outages moves these by
    tenths of a metre with any change of the filter: before the motion noise became the
    default the raw run read 1.07 m and the cut one 1.24 m, yet over 15 placements on the
    cut record (windows from 5-40 s) the defaults read 4.46 m forwards and 0.11 m smoothed
    against 4.66 m and 0.17 m before (an outage at the start, before the heading is known,
    dominates both)."""
    raw = _navigate(cli, walk, "raw")
    assert raw["filter"][0] < 1.5 and raw["smoother"][0] < 0.25                      # m
    assert _navigate(cli, walk, "table", "--sampling", "point") == raw
    late = _navigate(cli, walk, "late", "--sampling", "point", "--imu-time-offset-s", "-0.05")
    np.testing.assert_allclose(late["filter"], raw["filter"], atol=1e-3)              # m
    np.testing.assert_allclose(late["smoother"], raw["smoother"], atol=1e-3)          # m
    cut = _navigate(cli, walk, "cut", "--sampling", "point",
                    outages=("--outage-every", "30:15:20:-10"))
    pedestrian = _navigate(cli, walk, "raw", "--vehicle", "pedestrian")
    for case, (rms_max, worst_max) in ((cut, (1.8, 5.5)), (pedestrian, (1.5, 4.5))):
        rms, _, worst = case["filter"]
        assert rms < rms_max and worst < worst_max and case["smoother"][0] < 0.25     # m
    coarse = _navigate(cli, walk, "raw", gnss="gnss_1hz")
    assert coarse["filter"][0] < 2.0 and coarse["smoother"][0] < 0.4                  # m


# ---- BROAD ----------------------------------------------------------------------------------

BROAD_TRIALS = ("05_undisturbed_slow_rotation_with_breaks_B", "16_undisturbed_fast_translation_B")


@pytest.fixture(scope="module")
def broad(shared_data, tmp_path_factory):
    """Two trials as IMU tables (FLU, as recorded): whole, the first half, and resampled from
    285.7 to 100 Hz (polyphase, 7/20), each with its reference (interpolated for 100 Hz)."""
    from scipy.io import loadmat
    from scipy.signal import resample_poly

    folder = _folder(shared_data, "broad")
    d = tmp_path_factory.mktemp("broad")
    out = {}
    for trial in BROAD_TRIALS:
        path = folder / f"{trial}.mat"
        if not path.exists():
            pytest.skip(f"{path} absent")
        m = loadmat(path, squeeze_me=True)
        fs = float(m["sampling_rate"])
        acc, gyr, q, mv = m["imu_acc"], m["imu_gyr"], m["opt_quat"], m["movement"].astype(bool)
        n = acc.shape[0]
        t = np.arange(n) / fs
        half = n // 2
        a100, g100 = resample_poly(acc, 7, 20, axis=0), resample_poly(gyr, 7, 20, axis=0)
        t100 = np.arange(a100.shape[0]) / 100.0
        qc = q.copy()
        flip = np.nansum(qc[1:] * qc[:-1], axis=1) < 0      # one hemisphere, to interpolate
        qc[1:] *= np.where(np.cumsum(flip) % 2 == 1, -1.0, 1.0)[:, None]
        q100 = np.stack([np.interp(t100, t, qc[:, j]) for j in range(4)], axis=1)
        q100 /= np.linalg.norm(q100, axis=1)[:, None]
        mv100 = mv[np.clip(np.rint(t100 * fs).astype(int), 0, n - 1)]
        for var, (tt, a, g, qq, mm) in {"whole": (t, acc, gyr, q, mv),
                                        "first half": (t[:half], acc[:half], gyr[:half],
                                                       q[:half], mv[:half]),
                                        "100 Hz": (t100, a100, g100, q100, mv100)}.items():
            csv = d / f"{trial[:2]}_{var.replace(' ', '_')}.csv"
            cols = {"time": tt, **{f"a{k}": a[:, j] for j, k in enumerate("xyz")},
                    **{f"g{k}": g[:, j] for j, k in enumerate("xyz")}}
            _write(pd.DataFrame(cols), csv, float_format="%.9g")
            out[trial, var] = (csv, qq, mm)
    return out


def _inclination_rmse_deg(motion_csv, q_ref, movement):
    """BROAD's inclination RMSE [deg] over the movement phase, of MOTION.csv's attitude."""
    from inscomp.motion.score import inclination_error_rad
    from inscomp.nav.rotations import euler_to_quat

    m = pd.read_csv(motion_csv)
    q_nb = euler_to_quat(np.deg2rad(m[["roll_deg", "pitch_deg", "yaw_deg"]].to_numpy()))
    err = inclination_error_rad(q_nb, q_ref)
    ok = movement & np.all(np.isfinite(q_ref), axis=1)
    return float(np.rad2deg(np.sqrt(np.mean(err[ok] ** 2))))


@pytest.mark.slow
def test_broad_inclination_of_half_trials_and_100_hz(broad, cli, tmp_path):
    """``motion --imu-frame flu`` with ``--attitude vqf`` and the default (the VRU): the
    paper's inclination RMSE. VQF stays in the paper's range (0.2-1.8 deg) and no more than
    25 % above the whole trial's (measured: trial 05 0.353 / 0.357 / 0.350 deg whole / first
    half / 100 Hz; trial 16 0.539 / 0.602 / 0.345); the VRU, a ship filter, within 2 deg
    (0.41-0.69)."""
    for trial in BROAD_TRIALS:
        got = {}
        for var in ("whole", "first half", "100 Hz"):
            csv, q_ref, movement = broad[trial, var]
            for att in ("vqf", "vru"):
                out = tmp_path / f"{trial[:2]}_{att}.csv"
                code, _, err = cli("motion", "--imu", csv, "--imu-frame", "flu", "--attitude",
                                   att, "--out", out, "-q")
                assert code == 0, (trial, var, err)
                got[var, att] = _inclination_rmse_deg(out, q_ref, movement)
        for var in ("whole", "first half", "100 Hz"):
            assert 0.2 <= got[var, "vqf"] <= 1.8, (trial, var, got)                  # deg
            assert got[var, "vqf"] <= 1.25 * got["whole", "vqf"], (trial, var, got)
            assert got[var, "vru"] < 2.0, (trial, var, got)                           # deg
