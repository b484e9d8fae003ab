"""``report.html``: the HTML page and its folder (figures, files, settings, manifest), written
whole or not at all."""

from __future__ import annotations

import json

import pytest

from inscomp.errors import InputError
from inscomp.outputs import MANIFEST
from inscomp.report.html import Report, figure, set_command_line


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
