"""``inscomp process --method periodic --delayed``: the RTS smoother through the file in chunks.

The chunked run (forward filter with the input spilled, backward smoother block by block,
then a pass that writes the rows with the time column as the file holds it) writes what the
whole-record path (``process(..., options=ProcessOptions(delayed=True))``) writes, bit for
bit, for any reader chunks and any smoother block; a bad row anywhere leaves no output; the
temporary files go on success, error and Ctrl-C; bad usage exits 2.
"""

import os
import signal
import tempfile
import time
from pathlib import Path
from unittest import mock

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from inscomp_testing.chunked import same_run, signal_table, small_chunks, whole_path


def _small(block_bytes, batch_rows, smoother_block=None):
    """The readers' chunks made small, and the smoother's block."""
    import inscomp.thesis.smooth as sm

    stack = small_chunks(block_bytes, batch_rows)
    if smoother_block is not None:
        stack.enter_context(mock.patch.object(sm, "BLOCK", smoother_block))
    return stack


@pytest.fixture
def private_tmp(tmp_path, monkeypatch):
    """The temporary folder of this test alone, to see what is left in it."""
    d = tmp_path / "tmp"
    d.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(d))
    return d


@pytest.fixture(scope="module")
def stationary_cal(tmp_path_factory, cli):
    """A calibration of the simulated stationary record."""
    d = tmp_path_factory.mktemp("cal")
    for args in (("simulate", "thesis-stationary", "--seed", "5", "--out", d / "st.csv"),
                 ("calibrate", d / "st.csv", "--out", d / "cal.json", "-q")):
        assert cli(*args).code == 0
    return d / "cal.json"


POLICIES = [(), ("--on-gap", "interpolate"), ("--on-gap", "split"),
            ("--on-duplicate", "drop"), ("--on-jitter", "nominal")]


@settings(max_examples=10, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(with_cal=st.booleans(), f0=st.sampled_from([None, "0.2"]),
       suffix=st.sampled_from([".csv", ".csv.gz", ".parquet"]),
       defects=st.lists(st.tuples(st.sampled_from(["gap", "dup", "jitter"]),
                                  st.floats(0.05, 0.95)), max_size=2),
       policy=st.integers(0, len(POLICIES) - 1), n=st.integers(3000, 9000),
       block=st.integers(100, 60_000), rows=st.integers(1, 4000),
       smoother_block=st.integers(1, 5000), seed=st.integers(0, 99))
def test_delayed_in_chunks_writes_what_the_whole_record_path_writes(
        tmp_path, cli, stationary_cal, private_tmp, with_cal, f0, suffix, defects, policy, n,
        block, rows, smoother_block, seed):
    """Any reader chunks, any smoother block, any repairing policy: the same file, bit for
    bit, or the same error; nothing left in the temporary folder."""
    import inscomp.cli.thesis as T

    tmp_path = Path(tempfile.mkdtemp(dir=tmp_path))      # one folder per example
    src = tmp_path / f"in{suffix}"
    signal_table(src, n, seed, defects=defects)
    args = ["--method", "periodic", "--delayed", *POLICIES[policy], "-q"]
    if with_cal:
        args += ["--calibration", str(stationary_cal)]
    if f0:
        args += ["--f0-hz", f0]
    out_c, out_w = tmp_path / f"c{suffix}", tmp_path / f"w{suffix}"
    with _small(block, rows, smoother_block):
        rc = cli("process", src, "--out", out_c, *args)
    rw = whole_path(cli, T, "_process_chunked", "process", src, "--out", out_w, *args)
    same_run(rc, rw, out_c, out_w)
    assert list(private_tmp.iterdir()) == []


def test_the_rows_are_the_librarys_smoothed_estimate(tmp_path, cli):
    """The written columns are process(..., delayed=True)'s v and x of the record, with the
    time column as the file writes it; the summary line says the output is delayed."""
    from inscomp.io import read_table
    from inscomp.records import ImuRecord
    from inscomp.thesis.pipeline import ProcessOptions, process

    src, out = tmp_path / "in.csv", tmp_path / "out.csv"
    signal_table(src, 5000, 4)
    r = cli("process", src, "--method", "periodic", "--delayed", "--out", out)
    assert r.code == 0, r.err
    assert r.err.strip().endswith("(5000 rows; delayed: zero-phase RTS-smoothed, not causal)")
    df = read_table(src)
    rec = ImuRecord(time=df["time"].to_numpy(),
                    f_b=df[["ax", "ay", "az"]].to_numpy(np.float64))
    res = process(rec, method="periodic", options=ProcessOptions(delayed=True))
    got = read_table(out)
    assert list(got.columns) == ["time", "vx", "px", "vy", "py", "vz", "pz"]
    assert src.read_text().splitlines()[1].split(",")[0] == \
        out.read_text().splitlines()[1].split(",")[0]
    for j, a in enumerate("xyz"):
        np.testing.assert_array_equal(got[f"p{a}"].to_numpy(), res.x[:, j])
        np.testing.assert_array_equal(got[f"v{a}"].to_numpy(), res.v[:, j])


@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
@pytest.mark.parametrize("where", ["first", "last"])
def test_a_bad_row_anywhere_leaves_no_output(tmp_path, cli, private_tmp, suffix, where):
    n = 6000
    src = tmp_path / f"in{suffix}"
    signal_table(src, n, 1)
    i = 0 if where == "first" else n - 1
    if suffix == ".csv":
        lines = src.read_text().splitlines()
        row = lines[i + 1].split(",")
        row[2] = "nan"
        lines[i + 1] = ",".join(row)
        src.write_text("\n".join(lines) + "\n")
        at = f"line {i + 2}"
    else:
        t = pq.read_table(src).to_pydict()
        t["ay"][i] = float("nan")
        pq.write_table(pa.table(t), src)
        at = f"index {i}"
    out = tmp_path / f"out{suffix}"
    with _small(4096, 500, 700):
        r = cli("process", src, "--method", "periodic", "--delayed", "--f0-hz", "0.2",
                "--out", out)
    assert r.code == 2
    assert at in r.err and r.err.count("\n") == 1, r.err
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([src.name, private_tmp.name])
    assert list(private_tmp.iterdir()) == []


@pytest.mark.parametrize("method", ["none", "constant", "periodic-thesis"])
def test_delayed_needs_the_periodic_method(tmp_path, cli, method):
    src = tmp_path / "in.csv"
    signal_table(src, 3000, 2)
    r = cli("process", src, "--method", method, "--delayed", "--out", tmp_path / "o.csv")
    assert r.code == 2
    assert r.err == (f"inscomp: error: --delayed needs --method periodic (the RTS smoother of "
                     f"the harmonic filter), got --method {method}\n")
    assert not (tmp_path / "o.csv").exists()


def test_delayed_and_online_exclude_each_other(tmp_path, cli):
    src = tmp_path / "in.csv"
    signal_table(src, 3000, 2)
    r = cli("process", src, "--method", "periodic", "--delayed", "--online", "--out",
            tmp_path / "o.csv")
    assert r.code == 2 and "--delayed and --online exclude each other" in r.err
    assert not (tmp_path / "o.csv").exists()


def test_the_report_names_the_delayed_form(tmp_path, cli):
    src = tmp_path / "in.csv"
    signal_table(src, 3000, 2)
    r = cli("process", src, "--method", "periodic", "--delayed", "--out", tmp_path / "o.csv",
            "--report", tmp_path / "rep", "-q")
    assert r.code == 0, r.err
    page = (tmp_path / "rep" / "index.html").read_text()
    assert "Method &#x27;periodic, delayed (RTS)&#x27;" in page or \
        "Method 'periodic, delayed (RTS)'" in page
    assert "delayed: zero-phase RTS smoother of the harmonic filter" in page    # the settings


def test_an_interrupt_in_the_backward_pass_leaves_nothing(tmp_path, cli, private_tmp):
    """Ctrl-C while the smoother runs backwards: exit 130, no output, no temporary file.
    (Raised here without a signal: typer turns it into exit 130 itself; the boundary's line
    needs the real SIGINT of the next test.)"""
    import inscomp._kernels.accel as K

    src, out = tmp_path / "in.parquet", tmp_path / "out.csv"
    signal_table(src, 6000, 3)

    def interrupted(*args):
        raise KeyboardInterrupt

    with _small(4096, 500, 1000), mock.patch.object(K, "harmonic_rts", interrupted):
        r = cli("process", src, "--method", "periodic", "--delayed", "--out", out)
    assert r.code == 130
    assert not out.exists()
    assert list(private_tmp.iterdir()) == []


@pytest.mark.posix
@pytest.mark.slow
def test_sigint_during_the_run_removes_the_temporary_files(tmp_path, cli_process):
    """A real SIGINT to ``python -m inscomp.cli`` once the smoother's folder exists."""
    src, out = tmp_path / "in.parquet", tmp_path / "out.csv"
    n = 3_000_000
    t = np.arange(n) * 0.01
    f = np.sin(2 * np.pi * 0.2 * t)
    pq.write_table(pa.table({"time": t, "ax": f, "ay": f, "az": f}), src)
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    env = {**os.environ, "TMPDIR": str(tmp)}
    # Ctrl-C's own disposition in the child, whatever it inherits (a job started in the
    # background of a shell without job control inherits SIGINT ignored, and honours that)
    p = cli_process.start("process", src, "--method", "periodic", "--delayed", "--f0-hz",
                          "0.2", "--out", out, env=env, stderr=-1,
                          preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        deadline = time.monotonic() + 60
        while not any(d.name.startswith("inscomp-smooth-") for d in tmp.iterdir()):
            assert p.poll() is None and time.monotonic() < deadline
            time.sleep(0.01)
        p.send_signal(signal.SIGINT)
        _, err = p.communicate(timeout=60)
    finally:
        if p.poll() is None:
            p.kill()
    assert p.returncode == 130, err
    text = err.decode() if isinstance(err, bytes) else err
    assert text.strip().splitlines()[-1] == "inscomp: interrupted", text
    assert not out.exists()
    assert list(tmp.iterdir()) == []
