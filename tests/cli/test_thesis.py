"""The thesis's commands (``simulate``, ``calibrate``, ``spectrum``, ``process``, ``demo``):
the demo, the end-to-end chain, and bad input (exit 2, one line)."""

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from inscomp_testing.chunked import same_output, same_run, signal_table, small_chunks, whole_path


@pytest.mark.slow
def test_demo_writes_metrics_figures_and_page(tmp_path, cli):
    """The command on seed 1 (``report.demo`` itself, seed 0 against the README:
    ``tests/report/test_demo.py``); it prints each method's worst error."""
    out = tmp_path / "demo"
    code, printed, err = cli("demo", "--out", out, "--seed", 1)
    assert code == 0, err
    m = json.loads((out / "metrics.json").read_text())
    assert m["scenario"]["seed"] == 1
    assert f"wrote {out}/index.html and {out}/metrics.json" in printed
    for method, entry in m["methods"].items():
        worst = max(a["max_abs_m"] for a in entry["position_error"].values())
        assert f"  {method:<16} max position error {worst:.4f} m" in printed.splitlines()
    for fig in ("fig08_measured", "fig10_no_compensation", "fig11_constant", "fig12_constant_x",
                "fig15_fft", "fig16_periodic_x", "fig18_periodic_z"):
        assert (out / f"{fig}.png").stat().st_size > 10_000
    html = (out / "index.html").read_text()
    assert "Table 1" in html and "Table 2" in html and "fig16_periodic_x.png" in html
    assert set(m["methods"]) == {"none", "constant", "periodic-thesis", "periodic"}
    for mode in ("realtime", "delayed"):                                  # the vessel section
        v = m["vessel_motion"][mode]
        assert v["met"], mode
        assert f"heave {v['heave_pct_hs']:.2f} % of Hs" in printed
    assert (out / "vessel_motion.png").stat().st_size > 10_000
    assert m["targets"]["constant_leaves_metre_level"]["met"]
    assert m["targets"]["best_method"]["met"]
    worst = lambda k: max(a["max_abs_m"] for a in m["methods"][k]["position_error"].values())  # noqa: E731
    assert worst("periodic") < worst("periodic-thesis") < worst("constant") < worst("none")
    assert (m["integration_rules"]["closed_form_cos"]["simpson"]["observed_order"]
            == pytest.approx(4, abs=0.2))


def test_end_to_end_simulate_calibrate_spectrum_process(tmp_path, cli):
    st, osc, cal, out = (tmp_path / n for n in ("st.csv", "osc.csv", "cal.json", "out.csv"))
    assert cli("simulate", "thesis-stationary", "--seed", 5, "--out", st).code == 0
    assert cli("simulate", "thesis-oscillating", "--seed", 6, "--out", osc).code == 0
    r = cli("calibrate", st, "--out", cal)
    assert r.code == 0, r.err
    # 4 sigma of the slope estimate (see thesis/test_calibration.py)
    assert json.loads(cal.read_text())["d_v"][0] == pytest.approx(-0.0012955, abs=1.2e-5)
    r = cli("spectrum", osc, "--json")
    assert r.code == 0, r.err
    assert json.loads(r.out)["f0_hz"] == pytest.approx(0.2, abs=2e-4)      # Hz
    r = cli("process", osc, "--method", "periodic", "--calibration", cal, "--out", out, "--report",
            tmp_path / "rep")
    assert r.code == 0, r.err
    df = pd.read_csv(out)
    assert list(df.columns) == ["time", "vx", "px", "vy", "py", "vz", "pz"]
    src = pd.read_csv(osc, dtype={"time": str})
    assert (pd.read_csv(out, dtype={"time": str})["time"] == src["time"]).all()  # unchanged
    late = df["time"] >= 10
    assert np.abs(df["px"] - src["px_true"])[late].max() < 0.01  # m
    assert (tmp_path / "rep" / "index.html").exists()


def test_accel_column_subset_and_mapping(tmp_path, cli):
    osc = tmp_path / "osc.csv"
    assert cli("simulate", "thesis-oscillating", "--out", osc).code == 0
    out = tmp_path / "o.csv"
    r = cli("process", osc, "--method", "none", "--accel-cols", "z=az", "--out", out)
    assert r.code == 0, r.err
    assert list(pd.read_csv(out).columns) == ["time", "vz", "pz"]


BAD = {
    "non-monotonic": ("time,ax\n0,1\n0.01,1\n0.03,1\n0.02,1\n0.04,1\n",
                      "column 'time': expected strictly increasing time, got 0.02 at line 5"),
    "duplicate": ("time,ax\n0,1\n0.01,1\n0.01,1\n0.02,1\n", "duplicate time stamp 0.01 at line 4"),
    "gap": ("time,ax\n" + "".join(f"{i / 100},1\n" for i in list(range(10)) + list(range(20, 30))),
            "gap of 0.11 s (10 missing samples) at line 12"),
    "nan": ("time,ax\n0,1\n0.01,nan\n0.02,1\n",
            "column 'ax': expected a finite number, got nan at line 3"),
    "text": ("time,ax\n0,1\n0.01,one\n0.02,1\n",
             "column 'ax': expected a number, got 'one' at line 3"),
    "missing-column": ("time,acc\n0,1\n0.01,1\n", "expected acceleration columns ax, ay and/or az"),
    "empty": ("", "empty file"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_input_exits_2_with_one_line_and_no_output(tmp_path, cli, case):
    text, message = BAD[case]
    src = tmp_path / "in.csv"
    src.write_text(text)
    out = tmp_path / "out.csv"
    r = cli("process", src, "--method", "none", "--out", out)
    assert r.code == 2
    assert "Traceback" not in r.err
    lines = [ln for ln in r.err.splitlines() if ln.strip()]
    assert len(lines) == 1 and message in lines[0], r.err
    assert not out.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["in.csv"]


def test_constant_without_calibration_is_bad_usage(tmp_path, cli):
    src = tmp_path / "in.csv"
    src.write_text("time,ax\n" + "".join(f"{i / 100},1\n" for i in range(100)))
    r = cli("process", src, "--method", "constant", "--out", tmp_path / "o.csv")
    assert r.code == 2 and "needs a calibration" in r.err


def test_unknown_method_is_bad_usage(tmp_path, cli):
    r = cli("process", tmp_path / "x.csv", "--method", "magic", "--out", tmp_path / "o.csv")
    assert r.code == 2 and "unknown method 'magic'" in r.err


@pytest.mark.parametrize("given, expected", [
    (["z=pz_true,x=px_true"], {"z": "pz_true", "x": "px_true"}),     # comma separated
    (["z=pz_true", "x=px_true"], {"z": "pz_true", "x": "px_true"}),  # repeated
    (["z=Heave, m", "y = b"], {"z": "Heave, m", "y": "b"}),          # a name with a comma
])
def test_reference_columns_comma_separated_or_repeated(given, expected):
    """--reference-cols reads like --accel-cols: comma separated or repeated (the comma form
    was read as one name, 'pz_true,x=px_true')."""
    from inscomp.cli.thesis import _parse_refs

    assert _parse_refs(given) == expected


def test_help_lists_the_commands(cli):
    r = cli("--help")
    assert r.code == 0
    for cmd in ("simulate", "calibrate", "spectrum", "process", "demo"):
        assert cmd in r.out



# ---- through the file in chunks: the same outputs as the whole-record path ------------------
# ``process``, ``calibrate``, ``spectrum`` and ``convert`` read a table in chunks
# (``inscomp.io.chunked``); the whole-record path (``load_imu`` then the library) still serves
# what the chunks leave to it. Forcing it here gives the reference of every comparison.

@pytest.fixture(scope="module")
def cal_file(tmp_path_factory):
    d = tmp_path_factory.mktemp("cal")
    from inscomp.cli import main

    st = d / "st.csv"
    for args in (("simulate", "thesis-stationary", "--seed", "5", "--out", str(st)),
                 ("calibrate", str(st), "--out", str(d / "cal.json"), "-q")):
        with pytest.raises(SystemExit) as e:
            main(list(args))
        assert e.value.code == 0
    return d / "cal.json"


from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

POLICIES = [(), ("--on-gap", "interpolate"), ("--on-gap", "split"),
            ("--on-duplicate", "drop"), ("--on-jitter", "nominal")]


@settings(max_examples=12, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(method=st.sampled_from(["none", "constant", "periodic", "periodic-thesis"]),
       with_cal=st.booleans(), f0=st.sampled_from([None, "0.2"]), online=st.booleans(),
       suffix=st.sampled_from([".csv", ".csv.gz", ".parquet"]),
       defects=st.lists(st.tuples(st.sampled_from(["gap", "dup", "jitter"]),
                                  st.floats(0.05, 0.95)), max_size=2),
       policy=st.integers(0, len(POLICIES) - 1), n=st.integers(3000, 9000),
       block=st.integers(100, 60_000), rows=st.integers(1, 4000), seed=st.integers(0, 99))
def test_process_in_chunks_writes_what_the_whole_record_path_writes(
        tmp_path, cli, cal_file, method, with_cal, f0, online, suffix, defects, policy, n,
        block, rows, seed):
    """Any chunks, any method, any repairing policy: the same file, bit for bit (CSV:
    the same bytes; Parquet: the same table and types), or the same error."""
    import tempfile

    import inscomp.cli.thesis as T

    if method == "constant":
        with_cal = True
    tmp_path = Path(tempfile.mkdtemp(dir=tmp_path))      # one folder per example
    src = tmp_path / f"in{suffix}"
    signal_table(src, n, seed, defects=defects)
    args = ["--method", method, *POLICIES[policy], "-q"]
    if with_cal:
        args += ["--calibration", str(cal_file)]
    if f0:
        args += ["--f0-hz", f0]
    if online:
        args += ["--online"]
    out_c, out_w = tmp_path / f"c{suffix}", tmp_path / f"w{suffix}"
    with small_chunks(block, rows):
        rc = cli("process", src, "--out", out_c, *args)
    rw = whole_path(cli, T, "_process_chunked", "process", src, "--out", out_w, *args)
    same_run(rc, rw, out_c, out_w)


@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
@pytest.mark.parametrize("method", ["none", "periodic"])
@pytest.mark.parametrize("bad", ["nan", "back"])
def test_a_bad_row_in_the_last_chunk_leaves_no_output(tmp_path, cli, method, suffix, bad):
    """The output is written under its temporary name as the chunks come; the last row
    is bad: exit 2, the error of the whole-record path, no output, no temporary file."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    n = 6000
    src = tmp_path / f"in{suffix}"
    signal_table(src, n, 1)
    if suffix == ".csv":
        lines = src.read_text().splitlines()
        last = lines[-1].split(",")
        if bad == "nan":
            last[2] = "nan"
        else:
            last[0] = lines[-3].split(",")[0]
        src.write_text("\n".join(lines[:-1] + [",".join(last)]) + "\n")
        where = f"line {n + 1}"
    else:
        t = pq.read_table(src).to_pydict()
        if bad == "nan":
            t["ay"][-1] = float("nan")
        else:
            t["time"][-1] = t["time"][-3]
        pq.write_table(pa.table(t), src)
        where = f"index {n - 1}"
    out = tmp_path / f"out{suffix}"
    with small_chunks(4096, 500):
        r = cli("process", src, "--method", method, "--out", out)
    assert r.code == 2
    assert where in r.err and r.err.count("\n") == 1, r.err
    assert sorted(p.name for p in tmp_path.iterdir()) == [src.name]


@settings(max_examples=6, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(suffix=st.sampled_from([".csv", ".parquet"]), block=st.integers(100, 50_000),
       rows=st.integers(1, 3000), policy=st.integers(0, len(POLICIES) - 1),
       segment=st.sampled_from([None, "5:50", "10:"]))
def test_calibrate_spectrum_convert_in_chunks_as_whole(tmp_path, cli, suffix, block, rows,
                                                       policy, segment):
    import tempfile

    import inscomp.cli.io as IO
    import inscomp.cli.thesis as T

    tmp_path = Path(tempfile.mkdtemp(dir=tmp_path))      # one folder per example
    src = tmp_path / f"in{suffix}"
    signal_table(src, 8000, 3, defects=[("gap", 0.5)] if policy in (1, 2) else [])
    pol = list(POLICIES[policy])
    seg = ["--segment", segment] if segment else []
    with small_chunks(block, rows):
        rc = cli("calibrate", src, "--out", tmp_path / "c.json", *pol, *seg)
        sc = cli("spectrum", src, "--json", *pol)
        vc = cli("convert", src, "--out", tmp_path / f"c{suffix}")
    rw = whole_path(cli, T, "_calibrate_chunked", "calibrate", src, "--out",
                     tmp_path / "w.json", *pol, *seg)
    sw = whole_path(cli, T, "_spectrum_chunked", "spectrum", src, "--json", *pol)
    vw = whole_path(cli, IO, "_convert_chunked", "convert", src, "--out", tmp_path / f"w{suffix}")
    assert (rc.code, rc.err) == (rw.code, rw.err)
    if rw.code == 0:
        assert (tmp_path / "c.json").read_text() == (tmp_path / "w.json").read_text()
    assert (sc.code, sc.out, sc.err) == (sw.code, sw.out, sw.err)
    assert (vc.code, vc.err.replace(f"c{suffix}", "OUT")) == \
        (vw.code, vw.err.replace(f"w{suffix}", "OUT"))   # each names its own output
    if vw.code == 0:
        same_output(tmp_path / f"c{suffix}", tmp_path / f"w{suffix}")


@pytest.mark.posix
def test_progress_bar_on_a_terminal_only(tmp_path, cli_process):
    """On a terminal a run that lasts (here: at once) shows its progress, rows/s and the
    time left; with --quiet, or when stderr is not a terminal, nothing."""
    import os
    import subprocess

    src = tmp_path / "in.csv"
    signal_table(src, 20_000, 1)
    env = dict(os.environ, INSCOMP_PROGRESS_AFTER_S="0", COLUMNS="120")
    args = ["process", src, "--method", "none", "--out", tmp_path / "o.csv"]

    def on_pty(*extra):
        master, slave = os.openpty()
        p = cli_process.start(*args, *extra, stderr=slave, stdout=subprocess.DEVNULL, env=env)
        os.close(slave)
        chunks = []
        while True:
            try:
                data = os.read(master, 65536)
            except OSError:
                break
            if not data:
                break
            chunks.append(data)
        p.wait(timeout=120)
        os.close(master)
        return p.returncode, b"".join(chunks).decode(errors="replace")

    code, shown = on_pty()
    assert code == 0 and "rows/s" in shown and "wrote" in shown
    code, shown = on_pty("--quiet")
    assert code == 0 and shown == ""
    r = cli_process.run(*args, env=env)
    assert r.code == 0 and "rows/s" not in r.err and r.err.startswith("wrote")
