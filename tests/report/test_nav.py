"""``report.nav``: the page of ``inscomp navigate`` as its reader sees it -- numbers rounded to
three significant digits, a unit or a plain count in every header, the spans without GNSS in
the input said and shaded, and no duplicate "fixed" row when the GNSS has no quality; built
from the solution read in pieces, its tables those of the whole solution, the outputs the
same bytes with it or without, on the chunked path and on the whole-file one."""

import re
from unittest import mock

import numpy as np
import pytest

import inscomp.cli.nav as cli_nav
import inscomp.nav.consistency as consistency
import inscomp.nav.score as score
import inscomp.report.nav as report_nav
from inscomp.report.nav import _gnss_gaps
from inscomp_testing.scenarios import agv_short

pytestmark = pytest.mark.slow

#: a short agv-terminal (83 s): GNSS absent from 55 to 66 s in the input
_SHORT = agv_short(((55.0, 66.0),))


@pytest.fixture(scope="module")
def sim(tmp_path_factory, cli):
    root = tmp_path_factory.mktemp("navpage")
    cfg = root / "short.toml"
    cfg.write_text(_SHORT)
    code, _, err = cli("simulate", "agv-terminal", "--seed", "4", "--config", cfg, "--out",
                       root / "sim", "--quiet")
    assert code == 0, err
    return root / "sim"


def _navigate(cli, sim, out, *extra):
    return cli("navigate", "--imu", sim / "imu.csv", "--gnss", sim / "gnss.csv",
               "--lever-arm-m", "0.8,0,-2.2", "--outage", "35:45", "--smooth", "--out", out,
               "--truth", sim / "truth.csv", "--quiet", *extra)


@pytest.fixture(scope="module")
def page(sim, cli):
    code, _, err = _navigate(cli, sim, sim.parent / "nav.csv", "--report", sim.parent / "rep")
    assert code == 0, err
    return sim.parent / "rep"


def test_every_number_is_rounded_and_every_header_has_its_unit(page, page_tables,
                                                               significant_digits):
    tables = page_tables(page / "index.html")
    header, rows = tables["Horizontal error at withheld GNSS epochs"]
    assert header == ["solution", "epochs scored", "epochs", "RMS [m]", "median [m]", "95 % [m]",
                      "max [m]"]
    header, rows = tables["Consistency of the forward filter: NIS per kind of update"]
    assert "χ² median" in header and "95 % band" in header and "gated [%]" in header
    assert [r[0] for r in rows][:2] == ["GNSS position", "GNSS velocity"]
    for name, (_, rows) in tables.items():
        for r in rows:
            for cell in r:
                for part in cell.split("–"):                     # the band "2.13–2.62"
                    n = significant_digits(part)
                    assert n is None or "." not in part or n <= 3, (name, cell)
    for r in tables["Consistency of the forward filter: NIS per kind of update"][1]:
        assert r[6] in ("yes", "no")                             # not True / False
        assert r[7] == "0" or r[7] == "<0.1" or len(r[7].split(".")[1]) == 1   # [%] to 0.1


def test_a_record_without_gnss_quality_has_one_row_per_solution(page, page_tables):
    _, rows = page_tables(page / "index.html")["Horizontal error at withheld GNSS epochs"]
    assert [r[:2] for r in rows] == [["filter", "all withheld"], ["smoother", "all withheld"]]


def test_spans_without_gnss_in_the_input_are_said(page):
    html = (page / "index.html").read_text()
    assert "GNSS absent from the input in 1 span(s) (54.5–66.0 s" in html   # epochs at 2 Hz
    assert "±3σ of the smoother" in html                        # not "the filter's" sigma
    for fig in ("track", "errors", "uncertainty"):
        assert (page / f"{fig}.png").stat().st_size > 10_000


def test_gnss_gaps_are_the_spans_longer_than_five_intervals_and_2_s():
    t = np.concatenate([np.arange(0.0, 10.0, 0.5), np.arange(12.5, 20.0, 0.5),   # 3 s gap
                        np.arange(40.0, 50.0, 0.5), [52.0]])       # 20.5 s, then 2.5 s: not
    assert _gnss_gaps(t) == [(9.5, 12.5), (19.5, 40.0)]
    assert _gnss_gaps(np.arange(0.0, 10.0, 0.5)) == []


def _page_text(folder):
    """The page without its command line (which names the run's files)."""
    html = (folder / "index.html").read_text()
    return re.sub(r"&quot;command_line&quot;: &quot;[^\n]*\n", "", html)


def test_the_report_reads_the_solution_in_pieces_and_changes_no_output(sim, page, tmp_path,
                                                                        cli):
    """The tables of the solution read a few epochs at a time are those of one piece, on the
    chunked path and on the whole-file one (``imu_table_chunks`` refused), and the outputs
    are the same bytes with the report or without."""
    plain = tmp_path / "plain.csv"
    assert _navigate(cli, sim, plain).code == 0
    assert plain.read_bytes() == (sim.parent / "nav.csv").read_bytes()
    with mock.patch.object(report_nav, "ROWS", 97), mock.patch.object(consistency, "ROWS", 89), \
            mock.patch.object(score, "ROWS", 101):
        r = _navigate(cli, sim, tmp_path / "pieces.csv", "--report", tmp_path / "pieces")
    assert r.code == 0, r.err
    with mock.patch.object(cli_nav, "imu_table_chunks", lambda *a, **k: None):
        r = _navigate(cli, sim, tmp_path / "whole.csv", "--report", tmp_path / "whole")
    assert r.code == 0, r.err
    for name in ("pieces", "whole"):
        assert (tmp_path / f"{name}.csv").read_bytes() == plain.read_bytes()
        assert _page_text(tmp_path / name) == _page_text(page)
        for fig in ("track", "errors", "uncertainty"):
            assert (tmp_path / name / f"{fig}.png").stat().st_size > 10_000


def test_a_long_solution_is_drawn_as_bands_and_its_tables_stay_exact(sim, page, page_tables,
                                                                     tmp_path, cli):
    """With the envelopes' bins cut to 64 (so that this record counts as a long one) the
    captions say that the series are drawn as bands of so many epochs, and the tables are
    unchanged: they come from every epoch, not from the envelopes."""
    with mock.patch.object(report_nav, "BINS", 64), mock.patch.object(report_nav,
                                                                      "TRACK_POINTS", 500):
        r = _navigate(cli, sim, tmp_path / "nav.csv", "--report", tmp_path / "rep")
    assert r.code == 0, r.err
    html = (tmp_path / "rep" / "index.html").read_text()
    assert "8251 epochs, drawn as the minimum and maximum of each run of 128 epochs " \
           "(about 1.28 s)" in html                    # 65 bins of 128 (64 to 128 bins)
    assert "the solution drawn every 17 epochs of 8251" in html
    assert page_tables(tmp_path / "rep" / "index.html") == page_tables(page / "index.html")


def test_the_track_keeps_the_outage_ends_at_a_piece_boundary(tmp_path):
    """The track, drawn every k-th epoch, keeps the epochs either side of an outage's start
    and end, also where the solution's pieces are cut right there (the epoch before the
    change is then the previous piece's last)."""
    from inscomp.nav import NavOptions, earth, navigate
    from inscomp.nav.outages import withheld_mask
    from inscomp.records import GnssRecord, ImuRecord
    from inscomp.sim import navsim

    cfg = tmp_path / "short.toml"
    cfg.write_text(_SHORT)
    sim = navsim.simulate("agv-terminal", seed=4, config=cfg)
    g = sim.gnss
    res = navigate(ImuRecord(time=sim.imu.time, f_b=sim.imu.f_b, omega_ib_b=sim.imu.omega_ib_b),
                   GnssRecord(time=g.time, lat=g.lat, lon=g.lon, height=g.height, v_n=g.v_n,
                              sd_pos=g.sd_pos, sd_vel=g.sd_vel),
                   NavOptions(lever_arm_m=tuple(sim.lever_arm_b), outages=((35.0, 45.0),)))
    out = withheld_mask(np.asarray(res.forward.time), res.windows, res.t0)
    change = np.flatnonzero(np.diff(out.astype(int))) + 1       # first epoch after a change
    ends = {int(c) for c in change} | {int(c) - 1 for c in change}
    origin = (float(res.gnss.lat[0]), float(res.gnss.lon[0]), float(res.gnss.height[0]))
    sol = res.solution
    r_ne = earth.dlla_to_ned(sol.lat - origin[0], sol.lon - origin[1], sol.height - origin[2],
                             origin[0], origin[2])[:, :2]
    for rows in (1 << 16, int(change[0]), int(change[1])):
        with mock.patch.object(report_nav, "ROWS", rows), \
                mock.patch.object(report_nav, "TRACK_POINTS", 50):
            series = report_nav._Series(res, origin, None, bins=1 << 14)
        kept = {int(np.flatnonzero(np.all(r_ne == p, axis=1))[0]) for p in series.track}
        assert ends <= kept, (rows, sorted(ends - kept))


def test_a_bad_imu_row_leaves_neither_output_nor_report(sim, tmp_path, cli):
    lines = (sim / "imu.csv").read_text().splitlines()
    last = lines[-1].split(",")
    last[2] = "nan"
    bad = tmp_path / "imu.csv"
    bad.write_text("\n".join(lines[:-1] + [",".join(last)]) + "\n")
    r = cli("navigate", "--imu", bad, "--gnss", sim / "gnss.csv", "--out", tmp_path / "nav.csv",
            "--report", tmp_path / "rep")
    assert r.code == 2 and len(r.err.strip().splitlines()) == 1, r.err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["imu.csv"]
