"""``report.motion``: the page of ``inscomp motion`` against a reference -- one table per
kind of quantity with the unit in its header (no separate "unit" column), rounded cells, the
yaw's drift explained, an error figure, and the figures over time showing a readable window."""

import numpy as np
import pytest

from inscomp.motion import MotionOptions, motion
from inscomp.report.motion import motion_report, score_motion
from inscomp.sim import sea


def _vessel(duration_s, seed):
    """The built-in vessel at 10 Hz and inscomp's realtime motion of it: (sim, result)."""
    cfg = sea.load_scenario("vessel-jonswap")
    state = sea.SeaState(**cfg["sea"])
    vessel = sea.Vessel(**{k: tuple(v) if k == "imu_lever_arm_m" else v
                           for k, v in cfg["vessel"].items()})
    sim = sea.simulate_sea(state, vessel, duration_s=duration_s, rate_hz=10.0,
                           profile=cfg["profile"], rng=np.random.default_rng(seed),
                           latitude_deg=cfg["latitude_deg"])
    return sim, motion(sim.f_b, sim.omega_ib_b, 0.1,
                       MotionOptions(mode="realtime", profile=cfg["profile"]))


@pytest.fixture(scope="module")
def page(tmp_path_factory):
    sim, res = _vessel(400.0, 2)
    ref = {k: v for k, v in sim.truth.items() if k != "time"}
    folder = tmp_path_factory.mktemp("motion") / "rep"
    motion_report(folder, sim.time, res, source="vessel.csv", reference=ref)
    return folder, res.columns(sim.time), ref, sim.time


def test_each_table_has_its_unit_in_the_header_and_rounded_cells(page, page_tables):
    folder, cols, ref, time = page
    tables = page_tables(folder / "index.html")
    att = tables["Errors against the reference: attitude (after the first 60 s)"]
    dis = tables["Errors against the reference: displacement (after the first 60 s)"]
    vel = tables["Errors against the reference: velocity (after the first 60 s)"]
    assert att[0] == ["column", "RMS error [deg]", "correlation [-]"]
    assert dis[0] == ["column", "RMS error [cm]", "RMS error [% of Hs]", "correlation [-]"]
    assert vel[0] == ["column", "RMS error [cm/s]", "correlation [-]"]
    assert [r[0] for r in att[1]] == ["roll_deg", "pitch_deg", "yaw_deg"]
    assert [r[0] for r in dis[1]] == ["heave_m", "surge_m", "sway_m"]
    # the same numbers as score_motion, only rounded: deg to 0.001, cm to 0.1, % to 0.01
    scored = {r[0]: r for r in score_motion(cols, ref, time=time)}
    for name, rms, *_ in att[1]:
        assert rms == f"{scored[name][1]:.3f}"
    for name, rms, pct, corr in dis[1]:
        assert rms == f"{100 * scored[name][1]:.1f}" and pct == f"{scored[name][3]:.2f}"
        assert corr == f"{scored[name][2]:.4f}"


def test_the_yaw_drift_is_explained_and_the_errors_are_drawn(page):
    folder, *_ = page
    html = (folder / "index.html").read_text()
    assert "its error grows with the vertical gyro bias" in html           # yaw, scored
    assert "from the middle of the record" in html          # 400 s drawn whole is ink only
    for fig in ("attitude", "displacement", "errors", "spectra"):
        assert (folder / f"{fig}.png").stat().st_size > 10_000


@pytest.mark.parametrize("n", [300, 5000, 23_456])
def test_the_spectra_of_rows_in_pieces_are_welchs_of_the_whole(n):
    """The Welch spectra summed segment by segment as the pieces come are scipy's of the
    whole columns (to 1e-12), a record shorter than a segment getting one of its own length;
    the window is the rows of its span, from the temporary files as from memory."""
    from scipy.signal import welch

    from inscomp.report.motion import MotionSeries

    rng = np.random.default_rng(n)
    fs = 10.0
    t = 50.0 + np.arange(n) / fs
    cols = {c: rng.normal(0.0, 1.0, n).cumsum() * 0.01 + np.sin(0.7 * t + k)
            for k, c in enumerate(MotionSeries.COLUMNS)}
    nper = int(min(n, 1024))                  # 2^10 <= 200 s at 10 Hz, as the report takes it
    kept = MotionSeries(fs, rows=(t, cols))
    spilled = MotionSeries(fs, expected_rows=n)
    cuts = np.sort(rng.integers(0, n, 9))
    for series in (kept, spilled):
        for a, b in zip(np.r_[0, cuts], np.r_[cuts, n], strict=True):
            series.push(t[a:b], {c: v[a:b] for c, v in cols.items()})
        f, P, used = series.spectra()
        assert used == nper
        for j, c in enumerate(("heave_m", "surge_m", "sway_m")):
            fr, Pr = welch(cols[c], fs=fs, nperseg=nper)
            np.testing.assert_array_equal(f, fr)
            np.testing.assert_allclose(P[:, j], Pr, rtol=1e-12, atol=1e-15 * Pr.max())
        rel, win, ref, (a, b) = series.window(10.0, 20.0)
        assert ref == {}
        inside = np.flatnonzero(((t - t[0]) >= 10.0) & ((t - t[0]) <= 20.0))
        assert (a, b) == (inside[0], inside[-1] + 1)
        np.testing.assert_array_equal(rel, (t - t[0])[a:b])
        for c in series.COLUMNS:
            np.testing.assert_array_equal(win[c], cols[c][a:b])
        band = series.envelope.band()
        assert band.n == n and band.low.shape[1] == 6
    spilled.close()


@pytest.mark.parametrize("n", [1500, 70_001])
def test_the_streamed_scores_are_score_motions(n, monkeypatch):
    """The scores the page takes from rows pushed in pieces (sums over blocks of 4096 rows
    here, merged pairwise) are :func:`score_motion`'s of the whole arrays to a relative
    1e-12 (RMS errors, correlations, % of Hs and Hs), with a yaw that wraps at +/-180 deg and
    columns far from zero mean; and the same bits whatever the pieces."""
    import inscomp.report.motion as report_motion
    from inscomp.motion import OUTPUT_COLUMNS
    from inscomp.report.motion import MotionSeries

    monkeypatch.setattr(report_motion, "_SCORE_ROWS", 4096)
    rng = np.random.default_rng(n)
    fs = 10.0
    t = 1.0e5 + np.arange(n) / fs
    ref = {c: np.sin(0.6 * t + k) * (k + 1) + (1.0e3 if c == "surge_m" else 0.0)
           for k, c in enumerate(OUTPUT_COLUMNS[1:])}
    ref["yaw_deg"] = (179.0 + 3.0 * np.sin(0.05 * t) + 180.0) % 360.0 - 180.0
    cols = {c: v + rng.normal(0.0, 0.05, n) for c, v in ref.items()}
    cols["yaw_deg"] = (cols["yaw_deg"] + 180.0) % 360.0 - 180.0
    ref.pop("v_sway")                               # a column the reference lacks
    whole = {r[0]: r for r in score_motion(cols, ref, time=t)}
    got = []
    for cuts in (np.sort(rng.integers(0, n, 7)), np.sort(rng.integers(0, n, 30))):
        series = MotionSeries(fs, rows=(t, cols, ref), reference=list(ref))
        for a, b in zip(np.r_[0, cuts], np.r_[cuts, n], strict=True):
            series.push(t[a:b], {c: v[a:b] for c, v in cols.items()},
                        {c: v[a:b] for c, v in ref.items()})
        rows = series.scores.rows()
        got.append(rows)
        assert [r[0] for r in rows] == list(whole)
        for c, rms, corr, pct, unit in rows:
            assert unit == whole[c][4]
            np.testing.assert_allclose(rms, whole[c][1], rtol=1e-12)
            np.testing.assert_allclose(corr, whole[c][2], rtol=1e-12)
            if pct == "":
                assert whole[c][3] == ""
            else:
                np.testing.assert_allclose(pct, whole[c][3], rtol=1e-12)
        keep = t >= t[0] + 60.0
        np.testing.assert_allclose(series.scores.hs_m(), 4.0 * np.std(ref["heave_m"][keep]),
                                   rtol=1e-12)
    assert got[0] == got[1]                          # the same bits, whatever the pieces


@pytest.mark.parametrize("columns,panels", [
    (("yaw_deg",), None),                              # yaw is scored in the table only
    (("heave_m",), ["displacement error [cm]"]),
    (("roll_deg", "yaw_deg"), ["attitude error [deg]"]),
    (("pitch_deg", "sway_m"), ["attitude error [deg]", "displacement error [cm]"]),
])
def test_the_errors_figure_has_a_panel_per_kind_the_reference_has(tmp_path, monkeypatch,
                                                                   columns, panels):
    """A reference of yaw alone drew an empty errors figure; one kind alone drew an empty
    panel for the other."""
    import inscomp.report.html as html

    sim, res = _vessel(200.0, 3)
    seen = {}
    add = html.Report.add_figure

    def spy(self, name, fig, caption, *a, **k):
        seen[name] = [ax.get_ylabel() for ax in fig.axes if ax.get_ylabel()]
        return add(self, name, fig, caption, *a, **k)

    monkeypatch.setattr(html.Report, "add_figure", spy)
    folder = tmp_path / "rep"
    motion_report(folder, sim.time, res, source="vessel.csv",
                  reference={c: sim.truth[c] for c in columns})
    html_text = (folder / "index.html").read_text()
    if panels is None:
        assert "errors" not in seen and not (folder / "errors.png").exists()
        assert "yaw_deg" in html_text                                # scored in the table
    else:
        assert seen["errors"] == panels
        assert (folder / "errors.png").stat().st_size > 10_000
