"""A pipe, a FIFO or a device given where a file is read: one clear error, at once.

Every reader reads its file more than once (the layout or format, then the rows). A pipe
(``inscomp process <(cat log.csv)``) gave a misleading error on the second read ("an empty
file", columns ``col1 ...``, "expected an RTKLIB header line"), and a FIFO without a writer
hung the command (``--reference FIFO``). Each case runs in a fresh interpreter, so a hang
fails the test by its timeout instead of stopping the suite.
"""

import os

import numpy as np
import pytest

pytestmark = pytest.mark.posix

PIPE_ERROR = "expected a file, got a pipe or FIFO"


def _imu(path, n=3000):
    t = np.arange(n) * 0.01
    rng = np.random.default_rng(2)
    cols = [t, 0.1 * np.sin(t), 0.1 * np.cos(t), -9.81 + 0.1 * np.sin(0.5 * t),
            *(0.01 * rng.standard_normal((3, n)))]
    lines = ["time,ax,ay,az,gx,gy,gz"] + [",".join(f"{v:.6f}" for v in row)
                                           for row in np.column_stack(cols)]
    path.write_text("\n".join(lines) + "\n")
    return path


@pytest.fixture
def fifo(tmp_path):
    path = tmp_path / "fifo.csv"
    os.mkfifo(path)
    return path


@pytest.mark.parametrize("command", [
    ["inspect", "{fifo}"],
    ["process", "{fifo}", "--method", "periodic", "--f0-hz", "0.5", "--out", "{out}"],
    ["calibrate", "{fifo}", "--out", "{tmp}/cal.json"],
    ["motion", "--imu", "{fifo}", "--out", "{out}"],
    ["motion", "--imu", "{imu}", "--reference", "{fifo}", "--out", "{out}"],
    ["waves", "{fifo}", "--out", "{out}"],
    ["navigate", "--imu", "{imu}", "--gnss", "{fifo}", "--out", "{out}"],
], ids=["inspect", "process", "calibrate", "motion", "motion-reference", "waves", "navigate"])
def test_a_fifo_without_a_writer_is_refused_at_once(tmp_path, cli_process, fifo, command):
    imu = _imu(tmp_path / "imu.csv")
    out = tmp_path / "out.csv"
    args = [a.format(fifo=fifo, out=out, tmp=tmp_path, imu=imu) for a in command]
    r = cli_process.run(*args, timeout=60)            # it hung here before
    assert r.code == 2, r.err
    assert PIPE_ERROR in r.err and str(fifo) in r.err, r.err
    assert "Traceback" not in r.err
    assert not out.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fifo.csv", "imu.csv"]


def test_a_pipe_with_data_is_refused_with_the_reason(tmp_path, cli_process):
    """``<(cat log.csv)``: a pipe the shell fills. The error says what it is, not that the
    file is empty (what the second read saw)."""
    imu = _imu(tmp_path / "imu.csv")
    r = cli_process.python(
        "import subprocess, sys\n"
        f"src = open({str(imu)!r}, 'rb')\n"
        "cat = subprocess.Popen(['cat'], stdin=src, stdout=subprocess.PIPE)\n"
        "fd = cat.stdout.fileno()\n"
        "r = subprocess.run([sys.executable, '-m', 'inscomp.cli', 'inspect', f'/dev/fd/{fd}'],"
        " pass_fds=[fd], capture_output=True, text=True, timeout=60)\n"
        "cat.kill()\n"
        "print(r.returncode)\n"
        "print(r.stderr)\n")
    code, err = r.out.split("\n", 1)
    assert code == "2", r.out + r.err
    assert PIPE_ERROR in err and "empty" not in err, err


def test_a_device_is_refused(cli_process):
    r = cli_process.run("inspect", os.devnull, timeout=60)
    assert r.code == 2
    assert "expected a file, got a character device" in r.err, r.err
