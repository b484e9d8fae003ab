"""The report package directly: the HTML page and its folder, the thesis report, the demo."""

from __future__ import annotations

import json

import numpy as np
import pytest

from inscomp.errors import InputError
from inscomp.outputs import MANIFEST
from inscomp.records import ImuRecord
from inscomp.report.html import Report, figure, set_command_line
from inscomp.report.thesis import _reference_stats, process_report
from inscomp.thesis.pipeline import ProcessOptions, process
from inscomp.validate import validate_record


def _page(tmp_path, **kw):
    rep = Report("a <title> & more")
    rep.add_text("Summary", "first paragraph\n\nsecond <b>")
    rep.add_table("Numbers", ["axis", "value [m]"], [["x", 0.1234567891], ["y", 2]], note="a note")
    fig, ax = figure(1, 1)
    ax[0, 0].plot([0, 1], [0, 1])
    rep.add_figure("line", fig, "a line")
    rep.add_file("data/extra.txt", lambda p: p.write_text("extra\n"))
    rep.add_settings({"seed": 3})
    return rep.write(tmp_path / "rep", **kw)


def test_a_report_folder_holds_page_figures_files_settings_and_manifest(tmp_path):
    set_command_line(["process", "x.csv"])
    try:
        folder = _page(tmp_path)
    finally:
        set_command_line([])
    html = (folder / "index.html").read_text()
    assert "<title>a &lt;title&gt; &amp; more</title>" in html          # escaped
    assert "<p>second &lt;b&gt;</p>" in html
    assert "<td>0.123457</td>" in html                                   # 6 significant digits
    assert "<img src='line.png'" in html and (folder / "line.png").stat().st_size > 1000
    assert (folder / "data" / "extra.txt").read_text() == "extra\n"
    settings = json.loads((folder / "settings.json").read_text())
    assert settings == {"command_line": "inscomp process x.csv", "seed": 3}
    manifest = json.loads((folder / MANIFEST).read_text())
    assert manifest["made_by"] == "inscomp"
    assert sorted(manifest["files"]) == ["data/extra.txt", "index.html", "line.png",
                                         "settings.json"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["rep"]         # no temporary folder left


def test_a_failing_part_leaves_no_report_and_the_old_one_intact(tmp_path):
    folder = _page(tmp_path)
    before = (folder / "index.html").read_text()
    rep = Report("broken")
    rep.add_file("x.txt", lambda p: (_ for _ in ()).throw(OSError(28, "No space left on device")))
    with pytest.raises(OSError, match="No space left"):
        rep.write(folder)
    assert (folder / "index.html").read_text() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["rep"]


@pytest.mark.parametrize("bad", ["../up", "/abs", "a/../../b"])
def test_report_files_stay_inside_the_folder(bad):
    with pytest.raises(InputError, match="inside the report folder"):
        Report("t").add_file(bad, lambda p: None)


def test_figure_names_are_checked():
    rep = Report("t")
    fig, _ = figure()
    with pytest.raises(InputError, match="figure name"):
        rep.add_figure("a b", fig)
    rep.add_figure("ok", fig)
    with pytest.raises(InputError, match="added twice"):
        rep.add_figure("ok", fig)


def test_reference_statistics_are_correlation_and_rms_over_the_common_samples():
    t = np.linspace(0, 10, 1001)
    ref = np.sin(t)
    est = 1.1 * np.sin(t)
    ref_nan = ref.copy()
    ref_nan[:100] = np.nan
    corr, rms, ref_rms = _reference_stats(est, ref_nan)
    ok = ~np.isnan(ref_nan)
    assert corr == pytest.approx(1.0, abs=1e-12)
    assert rms == pytest.approx(np.sqrt(np.mean((0.1 * ref[ok]) ** 2)), rel=1e-12)   # m
    assert ref_rms == pytest.approx(np.sqrt(np.mean(ref[ok] ** 2)), rel=1e-12)       # m


def test_the_thesis_report_shows_the_method_the_frequency_and_the_reference(tmp_path):
    t = np.arange(3000) * 0.01
    w = 2 * np.pi * 0.5
    x = 0.1 * np.sin(w * t)
    rec = ImuRecord(time=t, f_b=(-w * w * x)[:, None], axes=("z",), columns=("acc",))
    val = validate_record(rec)
    res = process(rec, method="periodic", options=ProcessOptions(keep_filtered=True))
    process_report(tmp_path / "rep", val, [res], source="synthetic", reference={"z": x})
    html = (tmp_path / "rep" / "index.html").read_text()
    assert "Dominant frequency" in html and "Against the reference" in html
    for fig in ("acceleration0", "position0", "velocity0", "spectrum0", "reference0"):
        assert (tmp_path / "rep" / f"{fig}.png").exists()
    f0 = json.loads((tmp_path / "rep" / "settings.json").read_text())["segments"][0]["f0_hz"]
    assert f0 == pytest.approx(0.5, abs=1e-3)   # Hz
