"""The thesis's commands (``simulate``, ``calibrate``, ``spectrum``, ``process``, ``demo``):
the demo, the end-to-end chain, and bad input (exit 2, one line)."""

import json

import numpy as np
import pandas as pd
import pytest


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


def test_help_lists_the_commands(cli):
    r = cli("--help")
    assert r.code == 0
    for cmd in ("simulate", "calibrate", "spectrum", "process", "demo"):
        assert cmd in r.out

