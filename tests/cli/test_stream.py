"""``inscomp stream``: equal to batch on-line processing from standard input, a serial port (a
pseudo terminal) and files; kill and resume, Ctrl-C, bad lines, raw counts, column mapping.

In-process through the ``cli`` fixture where a file is the input; in a separate process
(``cli_process``) where the test needs a real standard input, a pty, a FIFO or a signal.
"""

import os
import signal
import subprocess
import threading
import time

import numpy as np
import pandas as pd
import pytest


@pytest.fixture(scope="module")
def files(tmp_path_factory, cli):
    d = tmp_path_factory.mktemp("stream")
    assert cli("simulate", "thesis-stationary", "--seed", 3, "--out", d / "st.csv").code == 0
    assert cli("simulate", "thesis-oscillating", "--seed", 4, "--out", d / "osc.csv").code == 0
    assert cli("calibrate", d / "st.csv", "--out", d / "cal.json").code == 0
    lines = (d / "osc.csv").read_text().splitlines()
    (d / "in.csv").write_text("\n".join(",".join(ln.split(",")[:4]) for ln in lines) + "\n")
    return d


def _batch(cli, files, method, out):
    r = cli("process", files / "osc.csv", "--method", method, "--calibration", files / "cal.json",
            "--online", "--out", out)
    assert r.code == 0, r.err
    return pd.read_csv(out)


def test_stdin_stream_equals_batch_online(files, tmp_path, cli, cli_process):
    out = tmp_path / "s.csv"
    with open(files / "in.csv") as fh:
        r = cli_process.run("stream", "--method", "periodic", "--calibration", files / "cal.json",
                            "--out", out, stdin=fh, timeout=300)
    assert r.code == 0, r.err
    assert "lock at 0.20" in r.err
    a, b = pd.read_csv(out), _batch(cli, files, "periodic", tmp_path / "b.csv")
    assert list(a.columns) == ["time", "vx", "px", "vy", "py", "vz", "pz"]
    assert a.shape == b.shape
    np.testing.assert_allclose(a.to_numpy(), b.to_numpy(), rtol=0, atol=1e-12)


@pytest.mark.slow
@pytest.mark.posix
def test_serial_port_through_a_pseudo_terminal(files, tmp_path, cli, cli_process):
    import tty

    master, slave = os.openpty()
    tty.setraw(slave)
    out = tmp_path / "pty.csv"
    p = cli_process.start("stream", "--input", os.ttyname(slave), "--baud", "115200",
                          "--method", "constant", "--calibration", files / "cal.json",
                          "--out", out, stderr=subprocess.PIPE, text=True)
    lines = (files / "in.csv").read_text().splitlines(keepends=True)
    time.sleep(1.5)

    def writer():
        os.set_blocking(master, False)
        deadline = time.monotonic() + 120
        for i in range(0, len(lines), 250):   # the sensor sends in bursts, like a UART
            data = "".join(lines[i:i + 250]).encode()
            while data and time.monotonic() < deadline and p.poll() is None:
                try:
                    data = data[os.write(master, data):]
                except BlockingIOError:
                    time.sleep(0.01)
            time.sleep(0.01)
        time.sleep(1.0)
        os.close(master)                      # the device goes away: end of the stream

    th = threading.Thread(target=writer)
    th.start()
    th.join()
    _, err = p.communicate(timeout=120)
    os.close(slave)
    assert p.returncode == 0, err
    a, b = pd.read_csv(out), _batch(cli, files, "constant", tmp_path / "b.csv")
    np.testing.assert_allclose(a.to_numpy(), b.to_numpy(), rtol=0, atol=1e-12)


def _resume_equals_the_batch(cli, files, out, tmp_path):
    """``--resume`` on the whole input ends with what the uninterrupted batch writes."""
    r = cli("stream", "--input", files / "in.csv", "--method", "periodic", "--calibration",
            files / "cal.json", "--out", out, "--resume")
    assert r.code == 0, r.err
    a, b = pd.read_csv(out), _batch(cli, files, "periodic", tmp_path / "b.csv")
    assert a.shape == b.shape
    np.testing.assert_allclose(a.to_numpy(), b.to_numpy(), rtol=0, atol=1e-12)


def _fed_fifo(p, fifo, data: bytes, deadline: float) -> int:
    """The write end of ``fifo`` once the stream ``p`` has opened its own, with ``data``
    written to it (the end is left open: the stream waits for more)."""
    fd = None
    while fd is None and time.monotonic() < deadline and p.poll() is None:
        try:                                      # waits for the stream to open its end
            fd = os.open(fifo, os.O_WRONLY | os.O_NONBLOCK)
        except OSError:
            time.sleep(0.05)
    assert fd is not None, \
        p.stderr.read() if p.poll() is not None else "stream never opened the fifo"
    while data and time.monotonic() < deadline and p.poll() is None:
        try:
            data = data[os.write(fd, data):]
        except BlockingIOError:
            time.sleep(0.01)
    return fd


@pytest.mark.slow
@pytest.mark.posix
def test_kill_then_resume_gives_the_uninterrupted_output(files, tmp_path, cli, cli_process):
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    out = tmp_path / "k.csv"
    lines = (files / "in.csv").read_text().splitlines(keepends=True)
    p = cli_process.start("stream", "--input", fifo, "--method", "periodic", "--calibration",
                          files / "cal.json", "--out", out, "--state-every-s", "5",
                          stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    fd = _fed_fifo(p, fifo, "".join(lines[:3700]).encode(), deadline)   # 37 s of data
    state = tmp_path / "k.csv.state"
    while time.monotonic() < deadline and p.poll() is None and not (
            state.exists() and out.exists() and out.stat().st_size > 100_000):
        time.sleep(0.05)                          # (a cold numba cache compiles first)
    time.sleep(0.3)
    p.send_signal(signal.SIGKILL)                 # no chance to save anything more
    p.wait(timeout=30)
    os.close(fd)
    text = out.read_text()                        # a valid prefix: whole rows only
    rows = text.splitlines()
    assert text.endswith("\n") and all(r.count(",") == 6 for r in rows)
    assert 1 < len(rows) <= 3700
    _resume_equals_the_batch(cli, files, out, tmp_path)


@pytest.mark.slow
@pytest.mark.posix
@pytest.mark.parametrize("signum,why", [(signal.SIGTERM, "terminated"),
                                        (getattr(signal, "SIGHUP", None), "hung up")],
                         ids=["SIGTERM", "SIGHUP"])
def test_sigterm_and_sighup_stop_between_batches_and_resume(files, tmp_path, cli, cli_process,
                                                           signum, why):
    """SIGTERM and SIGHUP stop the stream as Ctrl-C does: between batches, exit 0, the rows
    so far whole and the state saved, so ``--resume`` ends with the uninterrupted output
    (SIGHUP reached the command line's own handler, which stopped a batch half-way)."""
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    out = tmp_path / "s.csv"
    lines = (files / "in.csv").read_text().splitlines(keepends=True)
    p = cli_process.start("stream", "--input", fifo, "--method", "periodic", "--calibration",
                          files / "cal.json", "--out", out, stderr=subprocess.PIPE, text=True,
                          preexec_fn=lambda: signal.signal(signum, signal.SIG_DFL))
    deadline = time.monotonic() + 120
    fd = _fed_fifo(p, fifo, "".join(lines[:3000]).encode(), deadline)
    while time.monotonic() < deadline and p.poll() is None and not (
            out.exists() and out.stat().st_size > 50_000):
        time.sleep(0.02)
    p.send_signal(signum)                          # the writer's end still open: mid-stream
    _, err = p.communicate(timeout=60)
    os.close(fd)
    assert p.returncode == 0, err
    assert f"inscomp stream: {why};" in err, err
    rows = out.read_text().splitlines()
    assert all(r.count(",") == 6 for r in rows) and 1 < len(rows) <= 3001
    _resume_equals_the_batch(cli, files, out, tmp_path)


def test_bad_line_stops_with_exit_2_and_a_valid_prefix(files, tmp_path, cli):
    lines = (files / "in.csv").read_text().splitlines(keepends=True)
    lines[400] = "3.99,0.1,oops,0.2\n"
    src = tmp_path / "bad.csv"
    src.write_text("".join(lines))
    out = tmp_path / "o.csv"
    r = cli("stream", "--input", src, "--method", "constant", "--calibration", files / "cal.json",
            "--out", out)
    assert r.code == 2
    assert "column 'ay': expected a number, got 'oops' at line 401" in r.err
    assert "Traceback" not in r.err
    prefix = pd.read_csv(out)
    assert len(prefix) == 399 and not prefix.isna().any(axis=None)   # every good line before it


def test_time_going_backwards_in_a_stream(files, tmp_path, cli):
    lines = (files / "in.csv").read_text().splitlines(keepends=True)
    lines[301] = "2.5," + lines[301].split(",", 1)[1]      # line 302 goes back in time
    src = tmp_path / "swap.csv"
    src.write_text("".join(lines))
    r = cli("stream", "--input", src, "--method", "none", "--out", tmp_path / "o.csv")
    assert r.code == 2
    assert "expected strictly increasing time" in r.err and "line 302" in r.err


@pytest.mark.posix
def test_ctrl_c_prints_a_summary_and_keeps_the_output(files, tmp_path, cli_process):
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    out = tmp_path / "c.csv"
    p = cli_process.start("stream", "--input", fifo, "--method", "constant", "--calibration",
                          files / "cal.json", "--out", out, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    fd = None
    while fd is None and time.monotonic() < deadline and p.poll() is None:
        try:
            fd = os.open(fifo, os.O_WRONLY | os.O_NONBLOCK)
        except OSError:
            time.sleep(0.05)
    assert fd is not None
    lines = (files / "in.csv").read_text().splitlines(keepends=True)
    os.set_blocking(fd, True)
    os.write(fd, "".join(lines[:1001]).encode())    # the header and 10 s of data
    while time.monotonic() < deadline and \
            not (out.exists() and out.read_text().count("\n") >= 1001):
        time.sleep(0.05)
    p.send_signal(signal.SIGINT)                     # Ctrl-C, the stream still open
    _, err = p.communicate(timeout=60)
    os.close(fd)
    assert p.returncode == 0, err
    assert "inscomp stream: interrupted; 1000 samples" in err
    assert "x: v =" in err
    assert len(pd.read_csv(out)) == 1000


def test_raw_counts_without_time_like_the_thesis_uart(tmp_path, cli):
    """ADC counts of a CXL10LP3 on a 10-bit ADC, no time column, 100 Hz: same numbers as
    batch processing of the same counts with their times."""
    from inscomp.sensors.profiles import load_profile

    lsb = load_profile("cxl10lp3").accel.lsb[0]
    rng = np.random.default_rng(5)
    n = 1500
    t = np.arange(n) / 100.0
    a = np.stack([0.47 * np.sin(2 * np.pi * 0.2 * t), 0.1 + 0 * t, 0.2 + 0 * t], axis=1)
    counts = np.round((a + 0.05 * rng.normal(size=(n, 3))) / lsb + 512).astype(int)
    uart = tmp_path / "uart.txt"
    uart.write_text("".join(f"{c[0]},{c[1]},{c[2]}\n" for c in counts))   # no header either
    timed = tmp_path / "timed.csv"
    timed.write_text("time,ax,ay,az\n" + "".join(f"{float(ti)!r},{c[0]},{c[1]},{c[2]}\n"
                                                 for ti, c in zip(t, counts, strict=True)))
    out = tmp_path / "s.csv"
    r = cli("stream", "--input", uart, "--columns", "ax,ay,az", "--rate-hz", 100,
            "--accel-unit", "counts", "--profile", "cxl10lp3", "--method", "none", "--out", out)
    assert r.code == 0, r.err
    r = cli("process", timed, "--accel-unit", "counts", "--profile", "cxl10lp3", "--method",
            "none", "--online", "--out", tmp_path / "b.csv")
    assert r.code == 0, r.err
    s, b = pd.read_csv(out), pd.read_csv(tmp_path / "b.csv")
    np.testing.assert_allclose(s.to_numpy(), b.to_numpy(), rtol=0, atol=1e-12)


def test_counts_without_a_profile_is_bad_usage(tmp_path, cli):
    src = tmp_path / "u.txt"
    src.write_text("ax\n512\n513\n")
    r = cli("stream", "--input", src, "--rate-hz", 100, "--accel-unit", "counts",
            "--method", "none")
    assert r.code == 2 and "needs a sensor profile" in r.err


def test_columns_are_mapped_as_process_maps_them(tmp_path, cli):
    """io's column mapping: ``-NAME`` negates, the time column is no acceleration."""
    src = tmp_path / "in.csv"
    src.write_text("time,az\n" + "".join(f"{0.01 * i:.2f},{0.5 + 0.001 * (i % 7)!r}\n"
                                         for i in range(300)))
    out, ref = tmp_path / "s.csv", tmp_path / "p.csv"
    r = cli("stream", "--input", src, "--accel-cols", "z=-az", "--method", "none", "--out", out)
    assert r.code == 0, r.err
    r = cli("process", src, "--accel-cols", "z=-az", "--method", "none", "--online",
            "--out", ref)
    assert r.code == 0, r.err
    s, p = pd.read_csv(out), pd.read_csv(ref)
    assert list(s.columns) == list(p.columns)
    np.testing.assert_array_equal(s.to_numpy(), p.to_numpy())
    assert s["vz"].iloc[-1] < 0                        # m/s: az negated
    for cmd in ("stream", "process"):
        args = ("--input", src) if cmd == "stream" else (src,)
        r = cli(cmd, *args, "--accel-cols", "z=time", "--method", "none",
                "--out", tmp_path / f"{cmd}-t.csv")
        assert r.code == 2 and "column 'time' is the time column" in r.err, r.err
