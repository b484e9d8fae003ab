"""``inscomp motion`` (realtime, the VRU's attitude and displacement, or vqf's causal
attitude) through the IMU file in chunks: the same MOTION.csv, byte for byte, as the
whole-record path, whatever the chunks; a bad row in the last chunk leaves no output and the
whole-record path's error (realtime and delayed: the delayed mode's own tests are in
test_motion_delayed_chunked.py)."""

from contextlib import ExitStack
from unittest import mock

import numpy as np
import pyarrow as pa
import pyarrow.csv as pacsv
import pyarrow.parquet as pq
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import inscomp.cli.motion as cli_motion
import inscomp.io.chunked as ch
from inscomp.motion.online import MotionProcessor
from inscomp_testing.chunked import counted_pushes


@pytest.fixture
def buoy(buoy_sim):
    return buoy_sim


def _run(cli, imu, out, *extra, whole=False):
    if whole:
        def refuse(*a, **k):
            raise ch.WholeFileNeeded("test: the whole-record path")
        with mock.patch.object(cli_motion, "_motion_chunked", refuse):
            return cli("motion", "--imu", str(imu), "--out", str(out), "-q", *extra)
    return cli("motion", "--imu", str(imu), "--out", str(out), "-q", *extra)


@settings(max_examples=8, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(rows=st.integers(101, 1500), write=st.sampled_from([77, 1 << 18]),
       block=st.sampled_from([3000, 20_000, 1 << 22]),
       fmt=st.sampled_from(["csv", "parquet"]),
       extra=st.sampled_from([(), ("--lever-arm-m", "0.4,-0.2,1.5"),
                              ("--imu-frame", "flu", "--profile", "consumer-mems")]))
def test_chunks_give_the_bytes_of_the_whole_record(cli, buoy, tmp_path_factory, rows, write,
                                                   block, fmt, extra):
    d = tmp_path_factory.mktemp("m")
    imu = buoy / f"imu.{fmt}"
    code, _, err = _run(cli, imu, d / "whole.csv", *extra, whole=True)
    assert code == 0, err
    with ExitStack() as stack:
        pushes = counted_pushes(stack, MotionProcessor)
        stack.enter_context(mock.patch.object(ch, "BATCH_ROWS", rows))
        stack.enter_context(mock.patch.object(cli_motion, "WRITE_ROWS", write))
        stack.enter_context(mock.patch.object(ch, "BLOCK_BYTES", block))
        code, _, err = _run(cli, imu, d / "chunked.csv", *extra)
    assert code == 0, err
    assert (d / "chunked.csv").read_bytes() == (d / "whole.csv").read_bytes()
    assert sum(pushes) == 4000                            # the chunked path ran, every sample
    if fmt == "parquet" or block < 1 << 22:
        assert len(pushes) > 1                            # in several chunks


@pytest.mark.parametrize("mode", ["realtime", "delayed"])
def test_a_bad_row_in_the_last_chunk_leaves_nothing_and_the_usual_error(cli, buoy, tmp_path,
                                                                       mode):
    lines = (buoy / "imu.csv").read_text().splitlines()
    lines[-3] = lines[-3].split(",")[0] + ",nan" + "," + ",".join(lines[-3].split(",")[2:])
    bad = tmp_path / "bad.csv"
    bad.write_text("\n".join(lines) + "\n")
    with mock.patch.object(ch, "BATCH_ROWS", 500), mock.patch.object(ch, "BLOCK_BYTES", 20_000):
        code, _, err = _run(cli, bad, tmp_path / "out.csv", "--mode", mode)
    _, _, whole_err = _run(cli, bad, tmp_path / "out2.csv", "--mode", mode, whole=True)
    assert code != 0 and not (tmp_path / "out.csv").exists()
    assert err == whole_err and "line" in err and str(bad) in err
    assert list(tmp_path.iterdir()) == [bad]


def test_the_chunked_run_holds_the_step_of_the_whole_record(cli, buoy, tmp_path):
    """A step 30 % off the nominal one in a late chunk: the whole-record path's error."""
    tab = pacsv.read_csv(buoy / "imu.csv")
    t = tab.column("time").to_numpy().copy()
    t[3000:] += 0.3 * (t[1] - t[0])
    import pyarrow as pa

    jump = tmp_path / "jump.parquet"
    pq.write_table(tab.set_column(0, "time", pa.array(t)), jump)
    with mock.patch.object(ch, "BATCH_ROWS", 700):
        code, _, err = _run(cli, jump, tmp_path / "out.csv")
    assert code != 0 and "expected a regular step" in err
    assert not (tmp_path / "out.csv").exists()
    assert np.isfinite(t).all()


DEFECTS = ("nan_accel", "inf_gyro", "back", "step")


def _with_defects(src, dst, defects) -> None:
    """The buoy's IMU table with ``defects`` ((kind, row) pairs) written into it."""
    import pyarrow as pa

    tab = pacsv.read_csv(src)
    cols = {c: tab.column(c).to_numpy().copy() for c in tab.column_names}
    for kind, row in defects:
        if kind == "nan_accel":
            cols["ay"][row] = np.nan
        elif kind == "inf_gyro":
            cols["gz"][row] = -np.inf
        elif kind == "back":
            cols["time"][row] = cols["time"][row - 1] - 0.01
        else:
            cols["time"][row:] += 0.3 * (cols["time"][1] - cols["time"][0])
    table = pa.table(cols)
    if str(dst).endswith(".parquet"):
        pq.write_table(table, dst)
    else:
        pacsv.write_csv(table, dst)


@settings(max_examples=12, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(defects=st.lists(st.tuples(st.sampled_from(DEFECTS), st.integers(20, 3990)),
                        min_size=1, max_size=3),
       mode=st.sampled_from(["realtime", "delayed"]), fmt=st.sampled_from(["csv", "parquet"]))
def test_a_bad_sample_is_the_whole_records_error_read_in_chunks(cli, buoy, tmp_path_factory,
                                                              defects, mode, fmt):
    """Defects anywhere, several of them in any order: the chunked run words the error the
    whole-record path words (the first of the highest priority in the file), without falling
    back to reading the whole file, and leaves no output."""
    d = tmp_path_factory.mktemp("bad")
    bad = d / f"bad.{fmt}"
    _with_defects(buoy / "imu.csv", bad, defects)
    _, _, whole_err = _run(cli, bad, d / "whole.csv", "--mode", mode, whole=True)
    with mock.patch.object(cli_motion, "read_motion_imu",
                           mock.Mock(side_effect=AssertionError("read whole"))), \
            mock.patch.object(ch, "BATCH_ROWS", 700), mock.patch.object(ch, "BLOCK_BYTES", 20_000):
        code, _, err = _run(cli, bad, d / "out.csv", "--mode", mode)
    assert code == 2 and err == whole_err and str(bad) in err
    assert sorted(p.name for p in d.iterdir()) == [bad.name]


def _page(folder):
    """The report's page without its command line (which names the run's files)."""
    import re

    html = (folder / "index.html").read_text()
    return re.sub(r"&quot;command_line&quot;: &quot;[^\n]*\n", "", html)


@pytest.mark.parametrize("mode", ["realtime", "delayed"])
@pytest.mark.parametrize("long", [False, True])
def test_the_report_through_the_chunks_is_the_whole_record_paths(cli, buoy, tmp_path, mode,
                                                                 long):
    """``--report`` no longer sends the run down the whole-record path: the chunked run writes
    the same output bytes as without it, and the page the whole-record path writes. ``long``:
    the window drawn sample by sample cut to 3000 samples and the envelopes to 256 bins, so
    that this record of 4000 samples is drawn as a long one (a window from the middle, the
    whole record as bands)."""
    import inscomp.report.motion as report_motion

    with ExitStack() as stack:
        if long:
            stack.enter_context(mock.patch.object(report_motion, "WINDOW_SAMPLES", 3000))
            stack.enter_context(mock.patch.object(report_motion, "BINS", 256))
        stack.enter_context(mock.patch.object(ch, "BATCH_ROWS", 700))
        pushes = counted_pushes(stack, MotionProcessor)
        r = _run(cli, buoy / "imu.parquet", tmp_path / "c.csv", "--mode", mode, "--report",
                 tmp_path / "c")
        assert r.code == 0, r.err
        assert mode == "delayed" or sum(pushes) == 4000   # through the chunks, every sample
        assert _run(cli, buoy / "imu.parquet", tmp_path / "p.csv", "--mode", mode).code == 0
        r = _run(cli, buoy / "imu.parquet", tmp_path / "w.csv", "--mode", mode, "--report",
                 tmp_path / "w", whole=True)
        assert r.code == 0, r.err
    out = (tmp_path / "c.csv").read_bytes()
    assert out == (tmp_path / "p.csv").read_bytes() == (tmp_path / "w.csv").read_bytes()
    assert _page(tmp_path / "c") == _page(tmp_path / "w")
    figures = {"attitude.png", "displacement.png", "spectra.png"} | ({"record.png"} if long
                                                                     else set())
    assert {p.name for p in (tmp_path / "c").glob("*.png")} == figures
    html = _page(tmp_path / "c")
    assert ("100 s from the middle of the record" in html) == long
    if long:
        assert "the minimum and maximum of each run of 8 samples (0.400 s); shaded, the " \
               "window drawn above (50–150 s)" in html


def test_a_clock_off_its_first_step_draws_the_same_page_on_both_paths(cli, buoy, tmp_path):
    """The rate of the report's spectra is the record's nominal step (records.nominal_dt, of
    its first steps) on both paths: a clock 1.2 % slower after its first 100 steps, within
    the reader's tolerance, draws the same page and figures through the chunks as whole."""
    tab = pacsv.read_csv(buoy / "imu.csv")
    t = tab.column("time").to_numpy()
    step = np.where(np.arange(t.size) < 101, t[1] - t[0], 1.012 * (t[1] - t[0]))
    drift = tmp_path / "drift.csv"
    pacsv.write_csv(tab.set_column(0, "time", pa.array(t[0] + np.r_[0.0, np.cumsum(step[1:])])),
                    drift)
    with mock.patch.object(ch, "BATCH_ROWS", 700):
        assert _run(cli, drift, tmp_path / "c.csv", "--report", tmp_path / "c").code == 0
        assert _run(cli, drift, tmp_path / "w.csv", "--report", tmp_path / "w",
                    whole=True).code == 0
    assert (tmp_path / "c.csv").read_bytes() == (tmp_path / "w.csv").read_bytes()
    assert _page(tmp_path / "c") == _page(tmp_path / "w")
    for png in (tmp_path / "c").glob("*.png"):
        assert png.read_bytes() == (tmp_path / "w" / png.name).read_bytes(), png.name


def test_a_bad_row_leaves_neither_output_nor_report(cli, buoy, tmp_path):
    lines = (buoy / "imu.csv").read_text().splitlines()
    lines[-3] = lines[-3].split(",")[0] + ",nan" + "," + ",".join(lines[-3].split(",")[2:])
    bad = tmp_path / "bad.csv"
    bad.write_text("\n".join(lines) + "\n")
    with mock.patch.object(ch, "BATCH_ROWS", 500), mock.patch.object(ch, "BLOCK_BYTES", 20_000):
        code, _, err = _run(cli, bad, tmp_path / "out.csv", "--report", tmp_path / "rep")
    assert code == 2 and "line" in err and str(bad) in err
    assert list(tmp_path.iterdir()) == [bad]


def test_a_form_only_the_whole_file_reader_reads_still_gets_its_report(cli, buoy, tmp_path):
    """A quoted value late in the file: the chunked reader gives up there, after pieces of
    the output and of the report's rows, and the whole-record path writes both."""
    lines = (buoy / "imu.csv").read_text().splitlines()
    row = lines[-5].split(",")
    row[1] = f'"{row[1]}"'
    src = tmp_path / "quoted.csv"
    src.write_text("\n".join(lines[:-5] + [",".join(row)] + lines[-4:]) + "\n")
    with mock.patch.object(ch, "BATCH_ROWS", 500), mock.patch.object(ch, "BLOCK_BYTES", 20_000):
        r = _run(cli, src, tmp_path / "out.csv", "--report", tmp_path / "rep")
    assert r.code == 0, r.err
    w = _run(cli, src, tmp_path / "w.csv", "--report", tmp_path / "w", whole=True)
    assert w.code == 0, w.err
    assert (tmp_path / "out.csv").read_bytes() == (tmp_path / "w.csv").read_bytes()
    assert _page(tmp_path / "rep") == _page(tmp_path / "w")


def _same_pages(a, b) -> None:
    """The same page text and figures, byte for byte."""
    assert _page(a) == _page(b)
    names = sorted(p.name for p in a.glob("*.png"))
    assert names == sorted(p.name for p in b.glob("*.png"))
    for name in names:
        assert (a / name).read_bytes() == (b / name).read_bytes(), name


@pytest.mark.parametrize("mode", ["realtime", "delayed"])
@pytest.mark.parametrize("long", [False, True])
@pytest.mark.parametrize("ref_fmt", ["csv", "parquet"])
def test_a_reference_is_read_and_scored_through_the_chunks(cli, buoy, tmp_path, mode, long,
                                                           ref_fmt):
    """``--reference`` (the simulation's truth) no longer sends the run down the whole-record
    path: the reference is read in chunks of other sizes than the IMU's (about 60 rows of
    text, 500 of Parquet, against 700 rows of IMU and pieces of 300), row by row with the
    output; the same output bytes as without it, and the whole-record path's page, text and
    figures byte for byte: the scores, the errors (as samples, and as an envelope of 256
    bins for ``long``), the reference in the window and its heave spectrum."""
    import inscomp.report.motion as report_motion

    truth = buoy / "truth.csv"
    if ref_fmt == "parquet":
        truth = tmp_path / "truth.parquet"
        pq.write_table(pacsv.read_csv(buoy / "truth.csv"), truth, row_group_size=500)
    with ExitStack() as stack:
        if long:
            stack.enter_context(mock.patch.object(report_motion, "WINDOW_SAMPLES", 3000))
            stack.enter_context(mock.patch.object(report_motion, "BINS", 256))
        stack.enter_context(mock.patch.object(ch, "BATCH_ROWS", 700))
        stack.enter_context(mock.patch.object(ch, "BLOCK_BYTES", 20_000))
        stack.enter_context(mock.patch.object(cli_motion, "WRITE_ROWS", 300))
        pushes = counted_pushes(stack, MotionProcessor)
        whole = mock.patch.object(cli_motion, "_reference",
                                  mock.Mock(side_effect=AssertionError("read whole")))
        with whole:
            r = _run(cli, buoy / "imu.parquet", tmp_path / "c.csv", "--mode", mode,
                     "--report", tmp_path / "c", "--reference", truth)
        assert r.code == 0, r.err
        assert mode == "delayed" or sum(pushes) == 4000   # through the chunks, every sample
        with whole:
            r = _run(cli, buoy / "imu.parquet", tmp_path / "q.csv", "--mode", mode,
                     "--reference", truth)                # checked, without a report
        assert r.code == 0, r.err
        assert _run(cli, buoy / "imu.parquet", tmp_path / "p.csv", "--mode", mode).code == 0
        r = _run(cli, buoy / "imu.parquet", tmp_path / "w.csv", "--mode", mode, "--report",
                 tmp_path / "w", "--reference", truth, whole=True)
        assert r.code == 0, r.err
    out = (tmp_path / "c.csv").read_bytes()
    assert out == (tmp_path / "p.csv").read_bytes() == (tmp_path / "w.csv").read_bytes()
    assert out == (tmp_path / "q.csv").read_bytes()
    _same_pages(tmp_path / "c", tmp_path / "w")
    html = _page(tmp_path / "c")
    assert "Errors against the reference: displacement" in html and "Hs = 4 std" in html
    assert (tmp_path / "c" / "errors.png").exists()
    assert ("the minimum and maximum of each run of 8 samples (0.400 s)." in html) == long


@pytest.mark.parametrize("mode", ["realtime", "delayed"])
@pytest.mark.parametrize("rows", [3999, 4001, 1])
@pytest.mark.parametrize("ref_fmt", ["csv", "parquet"])
def test_a_reference_of_other_rows_is_the_whole_paths_error_and_leaves_nothing(
        cli, buoy, tmp_path, mode, rows, ref_fmt):
    """A reference a row short, a row long (the first row twice) or of one row: the error of
    the whole-record path, word for word, found at the end of the chunked run, which leaves
    neither output nor report."""
    ref = tmp_path / f"ref.{ref_fmt}"
    tab = pacsv.read_csv(buoy / "truth.csv")
    tab = pa.concat_tables([tab.slice(0, 1), tab]) if rows > 4000 else tab.slice(0, rows)
    (pq.write_table if ref_fmt == "parquet" else pacsv.write_csv)(tab, ref)
    (tmp_path / "w").mkdir()
    _, _, whole_err = _run(cli, buoy / "imu.csv", tmp_path / "w" / "out.csv", "--mode", mode,
                           "--reference", ref, "--report", tmp_path / "w" / "rep", whole=True)
    with mock.patch.object(cli_motion, "read_motion_imu",
                           mock.Mock(side_effect=AssertionError("read whole"))), \
            mock.patch.object(ch, "BATCH_ROWS", 700), mock.patch.object(ch, "BLOCK_BYTES", 20_000):
        code, _, err = _run(cli, buoy / "imu.csv", tmp_path / "out.csv", "--mode", mode,
                            "--reference", ref, "--report", tmp_path / "rep")
    assert code == 2 and err == whole_err, err
    assert f"{ref}: expected one reference row per IMU sample (4000), got {rows}\n" in err
    assert sorted(p.name for p in tmp_path.iterdir()) == [ref.name, "w"]
    assert list((tmp_path / "w").iterdir()) == []


def test_the_reference_errors_come_in_the_whole_paths_order(cli, buoy, tmp_path):
    """A reference without an output column, or missing, is the whole-record path's error;
    an IMU sample that is not finite comes first, as on that path (it reads the IMU before
    the reference)."""
    tab = pacsv.read_csv(buoy / "truth.csv")
    none = tmp_path / "none.csv"
    pacsv.write_csv(tab.select(["time", "eta_m"]), none)
    short = tmp_path / "short.csv"
    pacsv.write_csv(tab.slice(0, 3000), short)
    lines = (buoy / "imu.csv").read_text().splitlines()
    lines[-3] = lines[-3].split(",")[0] + ",nan," + ",".join(lines[-3].split(",")[2:])
    bad = tmp_path / "bad.csv"
    bad.write_text("\n".join(lines) + "\n")
    cases = [(buoy / "imu.csv", none, "expected reference columns among"),
             (buoy / "imu.csv", tmp_path / "missing.csv", "missing.csv"),
             (bad, short, "column 'ax': expected a finite number")]
    for imu, ref, expected in cases:
        _, _, whole_err = _run(cli, imu, tmp_path / "w.csv", "--reference", ref, whole=True)
        with mock.patch.object(cli_motion, "read_motion_imu",
                               mock.Mock(side_effect=AssertionError("read whole"))), \
                mock.patch.object(ch, "BATCH_ROWS", 700):
            code, _, err = _run(cli, imu, tmp_path / "c.csv", "--reference", ref,
                                "--report", tmp_path / "rep")
        assert code != 0 and err == whole_err and expected in err, (ref, err)
        assert not (tmp_path / "c.csv").exists() and not (tmp_path / "rep").exists()


def _with_mag(src, dst, *, nan_row=None, dead=False) -> None:
    tab = pacsv.read_csv(src)
    rng = np.random.default_rng(3)
    mag = rng.normal(0.0, 30e-6, (tab.num_rows, 3))          # [T]
    if dead:
        mag[:] = 0.0
    if nan_row is not None:
        mag[nan_row, 1] = np.nan
    for j, c in enumerate(("mx", "my", "mz")):
        tab = tab.append_column(c, pa.array(mag[:, j]))
    (pq.write_table if str(dst).endswith(".parquet") else pacsv.write_csv)(tab, dst)


@pytest.mark.parametrize("fmt", ["csv", "parquet"])
def test_mag_cols_with_the_vru_go_through_the_chunks(cli, buoy, tmp_path, fmt):
    """``--mag-cols`` with the VRU in realtime: the columns are read and checked in chunks
    beside the samples and set the VRU's heading (``mag_heading``, its filter carried from
    chunk to chunk): the bytes of the whole-record path, which differ from the gyro-only
    heading's. Delayed (a forward and a backward run) reads the whole record."""
    imu = tmp_path / f"mag.{fmt}"
    _with_mag(buoy / "imu.csv", imu)
    assert _run(cli, buoy / "imu.csv", tmp_path / "p.csv").code == 0
    with mock.patch.object(cli_motion, "read_motion_imu",
                           mock.Mock(side_effect=AssertionError("read whole"))), \
            mock.patch.object(ch, "BATCH_ROWS", 700), mock.patch.object(ch, "BLOCK_BYTES", 20_000):
        r = _run(cli, imu, tmp_path / "c.csv", "--mag-cols", "mx,my,mz")
    assert r.code == 0, r.err
    r = _run(cli, imu, tmp_path / "w.csv", "--mag-cols", "mx,my,mz", whole=True)
    assert r.code == 0, r.err
    out = (tmp_path / "c.csv").read_bytes()
    assert out == (tmp_path / "w.csv").read_bytes() != (tmp_path / "p.csv").read_bytes()
    whole = mock.Mock(side_effect=cli_motion.read_motion_imu)
    with mock.patch.object(cli_motion, "read_motion_imu", whole):
        r = _run(cli, imu, tmp_path / "d.csv", "--mode", "delayed", "--mag-cols", "mx,my,mz")
    assert r.code == 0 and whole.call_count == 1, r.err


@pytest.mark.parametrize("mode", ["realtime", "delayed"])
def test_a_dead_magnetometer_is_refused_and_the_report_says_magnetic_north(cli, buoy,
                                                                          tmp_path, mode):
    """A magnetometer reading zero throughout gives no heading: one line naming the file,
    exit 2, nothing written (realtime: found at the end of the chunks); a live one is named
    in the report's text as the heading's source."""
    imu = tmp_path / "dead.csv"
    _with_mag(buoy / "imu.csv", imu, dead=True)
    with mock.patch.object(ch, "BATCH_ROWS", 700), mock.patch.object(ch, "BLOCK_BYTES", 20_000):
        code, _, err = _run(cli, imu, tmp_path / "o.csv", "--mode", mode, "--mag-cols",
                            "mx,my,mz")
    assert code == 2 and "horizontal field" in err and str(imu) in err, err
    assert len(err.strip().splitlines()) == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == [imu.name]
    live = tmp_path / "live.csv"
    _with_mag(buoy / "imu.csv", live)
    r = _run(cli, live, tmp_path / "l.csv", "--mode", mode, "--mag-cols", "mx,my,mz",
             "--report", tmp_path / "rep")
    assert r.code == 0, r.err
    page = (tmp_path / "rep" / "index.html").read_text()
    assert "yaw from magnetic north" in page and "gyros'" not in page


@pytest.mark.parametrize("case", ["nan", "form", "twice", "missing", "nan_and_step"])
def test_mag_cols_errors_are_the_whole_paths(cli, buoy, tmp_path, case):
    """A magnetometer value that is not finite in a late chunk, an option of two names, a
    column the file lacks, and a NaN with a step off the nominal one before it: the
    whole-record path's error word for word (the samples' own first), no output left."""
    imu = tmp_path / "mag.csv"
    _with_mag(buoy / "imu.csv", imu, nan_row=3700 if case not in ("form", "twice") else None)
    if case == "nan_and_step":
        tab = pacsv.read_csv(imu)
        t = tab.column("time").to_numpy().copy()
        t[3800:] += 0.3 * (t[1] - t[0])
        pacsv.write_csv(tab.set_column(0, "time", pa.array(t)), imu)
    cols = {"form": "mx,my", "twice": "mx,mx,my", "missing": "mx,my,mq"}.get(case, "mx,my,mz")
    _, _, whole_err = _run(cli, imu, tmp_path / "w.csv", "--mag-cols", cols, whole=True)
    with mock.patch.object(ch, "BATCH_ROWS", 700), mock.patch.object(ch, "BLOCK_BYTES", 20_000):
        code, _, err = _run(cli, imu, tmp_path / "c.csv", "--mag-cols", cols)
    assert code != 0 and err == whole_err, err
    expected = {"nan": "column 'my': expected a finite number", "form": "three column names",
                "twice": "three column names", "missing": "mq",
                "nan_and_step": "expected a regular step"}[case]
    assert expected in err
    assert sorted(p.name for p in tmp_path.iterdir()) == [imu.name]


@pytest.mark.parametrize("fmt", ["csv", "parquet"])
@pytest.mark.parametrize("extra", [(), ("--mag-cols", "mx,my,mz"),
                                   ("--lever-arm-m", "0.4,-0.2,1.5"),
                                   ("--imu-frame", "flu", "--mag-cols", "mx,my,mz")],
                         ids=["6D", "9D", "lever-arm", "flu-9D"])
def test_vqf_realtime_goes_through_the_chunks(cli, buoy, tmp_path, fmt, extra):
    """``--attitude vqf`` in realtime: vqf's causal VQF on each chunk (its state in its own
    object) beside the VRU's displacement, the bytes of the whole-record path (one
    ``updateBatch`` over the record), with and without the magnetometer, which it uses."""
    imu = tmp_path / f"mag.{fmt}"
    _with_mag(buoy / "imu.csv", imu)
    args = ("--attitude", "vqf", *extra)
    r = _run(cli, imu, tmp_path / "w.csv", *args, whole=True)
    assert r.code == 0, r.err
    with ExitStack() as stack:
        pushes = counted_pushes(stack, MotionProcessor)
        stack.enter_context(mock.patch.object(ch, "BATCH_ROWS", 333))
        stack.enter_context(mock.patch.object(ch, "BLOCK_BYTES", 20_000))
        stack.enter_context(mock.patch.object(cli_motion, "WRITE_ROWS", 97))
        stack.enter_context(mock.patch.object(cli_motion, "read_motion_imu", mock.Mock(
            side_effect=AssertionError("read whole"))))
        r = _run(cli, imu, tmp_path / "c.csv", *args)
    assert r.code == 0, r.err
    assert sum(pushes) == 4000 and len(pushes) > 1
    assert (tmp_path / "c.csv").read_bytes() == (tmp_path / "w.csv").read_bytes()
    vru = _run(cli, imu, tmp_path / "v.csv", *extra)
    assert vru.code == 0
    assert (tmp_path / "v.csv").read_bytes() != (tmp_path / "c.csv").read_bytes()
    if "--mag-cols" in extra:                  # the heading from the field: 9D, not 6D
        six = [a for a in args if a not in ("--mag-cols", "mx,my,mz")]
        assert _run(cli, imu, tmp_path / "6.csv", *six).code == 0
        assert (tmp_path / "6.csv").read_bytes() != (tmp_path / "c.csv").read_bytes()
