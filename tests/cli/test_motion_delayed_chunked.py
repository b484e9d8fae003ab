"""``inscomp motion --mode delayed`` (the VRU's attitude and displacement) through the IMU
file in chunks, its record in temporary files (:mod:`inscomp.motion.spilled`): the same
MOTION.csv, byte for byte, as the whole-record path, whatever the reader's chunks, the
windows of the passes and the threads; nothing is left in the temporary folder (a bad row in
the last chunk: test_motion_chunked.py)."""

import sys
from contextlib import ExitStack
from unittest import mock

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import inscomp.cli.motion as cli_motion
import inscomp.io.chunked as ch
import inscomp.motion.spilled as spilled
from inscomp.motion.spilled import DelayedMotion
from inscomp_testing.chunked import counted_pushes


@pytest.fixture
def buoy(buoy_sim):
    return buoy_sim


def _run(cli, imu, out, *extra, whole=False):
    args = ("motion", "--imu", str(imu), "--out", str(out), "-q", "--mode", "delayed", *extra)
    if whole:
        def refuse(*a, **k):
            raise ch.WholeFileNeeded("test: the whole-record path")
        with mock.patch.object(cli_motion, "_motion_chunked", refuse):
            return cli(*args)
    return cli(*args)


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
@settings(max_examples=10, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(rows=st.integers(101, 1500), write=st.sampled_from([77, 1 << 18]),
       window=st.sampled_from([37, 300, 1000, 1 << 18]),
       threads=st.sampled_from(["1", "3"]), fmt=st.sampled_from(["csv", "parquet"]),
       extra=st.sampled_from([(), ("--delay-s", "30"), ("--delay-s", "17.3"),
                              ("--lever-arm-m", "0.4,-0.2,1.5", "--delay-s", "40"),
                              ("--imu-frame", "flu", "--profile", "consumer-mems")]))
def test_chunks_give_the_bytes_of_the_whole_record(cli, buoy, tmp_path_factory, monkeypatch,
                                                   rows, write, window, threads, fmt, extra):
    d = tmp_path_factory.mktemp("m")
    imu = buoy / f"imu.{fmt}"
    code, _, err = _run(cli, imu, d / "whole.csv", *extra, whole=True)
    assert code == 0, err
    monkeypatch.setenv("INSCOMP_THREADS", threads)
    tmp = tmp_path_factory.mktemp("tmp")
    monkeypatch.setenv("TMPDIR", str(tmp))
    import tempfile
    monkeypatch.setattr(tempfile, "tempdir", None)          # TMPDIR read again
    with ExitStack() as stack:
        pushes = counted_pushes(stack, DelayedMotion)
        for target, name, value in ((ch, "BATCH_ROWS", rows), (cli_motion, "WRITE_ROWS", write),
                                    (ch, "BLOCK_BYTES", 20_000),
                                    (spilled, "WINDOW_ROWS", window)):
            stack.enter_context(mock.patch.object(target, name, value))
        code, _, err = _run(cli, imu, d / "chunked.csv", *extra)
    assert code == 0, err
    assert (d / "chunked.csv").read_bytes() == (d / "whole.csv").read_bytes()
    assert sum(pushes) == 4000 and len(pushes) > 1       # the chunked path ran, in chunks
    assert _open_in(tmp) == []                           # its temporary files are gone


def _open_in(folder) -> list:
    """This process's open files and mappings in ``folder``, removed ones included (an
    anonymous temporary file has no name in the folder: only /proc shows it)."""
    from pathlib import Path

    where = str(folder)
    fds = [str(p.readlink()) for p in Path("/proc/self/fd").iterdir() if p.exists()]
    maps = Path("/proc/self/maps").read_text().splitlines()
    return [x for x in fds + maps if where in x] + [str(p) for p in Path(folder).iterdir()]


def test_the_fault_warning_names_the_time_of_the_whole_record_path(cli, buoy, tmp_path):
    """A knock (a velocity step of the vertical channel): the chunked delayed run warns of it
    with the sample's own time, as the whole-record path does, and writes the same rows."""
    import pyarrow as pa
    import pyarrow.csv as pacsv

    tab = pacsv.read_csv(buoy / "imu.csv")
    az = tab.column("az").to_numpy().copy()
    az[2000:2004] += 20.0                     # 0.2 s of 20 m/s^2 at t = 100 s: a 4 m/s step
    knock = tmp_path / "knock.csv"
    pacsv.write_csv(tab.set_column(tab.schema.get_field_index("az"), "az", pa.array(az)), knock)
    args = ("motion", "--imu", str(knock), "--mode", "delayed", "--out")
    with mock.patch.object(ch, "BLOCK_BYTES", 20_000):
        code, _, err = cli(*args, str(tmp_path / "a.csv"))
    with mock.patch.object(cli_motion, "_motion_chunked",
                           mock.Mock(side_effect=ch.WholeFileNeeded("test"))):
        code2, _, err2 = cli(*args, str(tmp_path / "b.csv"))
    assert code == 0 and code2 == 0, err + err2
    faults = [x for x in err.splitlines() if "VRU saw" in x]
    assert len(faults) == 1 and "t = 100." in faults[0]
    assert faults == [x for x in err2.splitlines() if "VRU saw" in x]
    assert (tmp_path / "a.csv").read_bytes() == (tmp_path / "b.csv").read_bytes()


def test_the_temporary_files_are_seen_while_open_and_gone_after(tmp_path, monkeypatch):
    """The check of the test above can fail: while a DelayedMotion is open its files show in
    /proc, and after close they do not."""
    import tempfile

    from inscomp.motion import MotionOptions

    monkeypatch.setenv("TMPDIR", str(tmp_path))
    monkeypatch.setattr(tempfile, "tempdir", None)
    dm = DelayedMotion(0.1, MotionOptions(mode="delayed"))
    dm.push(np.tile([0.0, 0.0, -9.81], (50, 1)), np.zeros((50, 3)))
    dm.finish()
    if sys.platform.startswith("linux"):
        assert len(_open_in(tmp_path)) >= 3
    dm.close()
    if sys.platform.startswith("linux"):
        assert _open_in(tmp_path) == []


def test_delayed_motion_refuses_what_motion_refuses_and_a_closed_record():
    from inscomp.errors import InputError
    from inscomp.motion import MotionOptions

    with pytest.raises(InputError, match="sample interval"):
        DelayedMotion(0.0, MotionOptions(mode="delayed"))
    with DelayedMotion(0.1, MotionOptions(mode="delayed")) as dm:
        f = np.tile([0.0, 0.0, -9.81], (20, 1))
        f[7, 2] = np.nan
        with pytest.raises(InputError, match="finite f_b, got NaN or inf at sample 7"):
            dm.push(f, np.zeros((20, 3)))
        assert dm.count == 0                                  # nothing of it kept
        dm.push(np.tile([0.0, 0.0, -9.81], (20, 1)), np.zeros((20, 3)))
        dm.finish()
        with pytest.raises(ValueError, match="push after finish"):
            dm.push(np.tile([0.0, 0.0, -9.81], (5, 1)), np.zeros((5, 3)))
        with pytest.raises(ValueError, match="twice"):
            dm.finish()


def test_a_delay_longer_than_the_record_is_one_backward_run(cli, buoy, tmp_path):
    """--delay-s of the record's length or more (1e308 included, which raised an
    OverflowError): one backward run over the record, the same on both paths."""
    for delay in ("400", "1e308"):
        code, _, err = _run(cli, buoy / "imu.csv", tmp_path / "a.csv", "--delay-s", delay)
        code2, _, err2 = _run(cli, buoy / "imu.csv", tmp_path / "b.csv", "--delay-s", delay,
                              whole=True)
        assert code == 0 and code2 == 0, err + err2
        assert (tmp_path / "a.csv").read_bytes() == (tmp_path / "b.csv").read_bytes()


@pytest.mark.parametrize("fmt", ["csv", "parquet"])
def test_a_temporary_folder_without_the_room_is_said_at_once(cli, buoy, tmp_path, monkeypatch,
                                                            fmt):
    """The delayed mode's temporary files need 144 bytes a sample: where TMPDIR has not the
    room for the record (its rows, or its size over the bytes of the first rows), the run
    stops before writing them, says how much and what to do, and leaves no output."""
    import shutil

    from inscomp.motion.spilled import BYTES_PER_SAMPLE

    real = shutil.disk_usage

    def little(path):
        return real(path)._replace(free=3000 * BYTES_PER_SAMPLE)   # room for 3000 of 4000

    monkeypatch.setattr(shutil, "disk_usage", little)
    code, _, err = _run(cli, buoy / f"imu.{fmt}", tmp_path / "out.csv")
    assert code != 0 and "set TMPDIR to a folder with the room" in err, err
    assert "for 4000 samples" in err or fmt == "csv"       # a text's rows are estimated
    assert not (tmp_path / "out.csv").exists()
    code, _, err = _run(cli, buoy / f"imu.{fmt}", tmp_path / "out.csv", "--mode", "realtime")
    assert code == 0, err                                  # (_run's mode is the last given)
