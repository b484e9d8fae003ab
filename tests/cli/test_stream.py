"""On-line processing and ``inscomp stream``: chunking, batch equality, serial, resume, errors."""

import os
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from inscomp.records import ImuRecord
from inscomp.sim.thesis import simulate
from inscomp.thesis.calibration import calibrate
from inscomp.thesis.online import OnlineProcessor, process_online
from inscomp.thesis.pipeline import ProcessOptions, process


def _rec(sim):
    c = sim.columns
    return ImuRecord(time=c["time"], f_b=np.stack([c["ax"], c["ay"], c["az"]], axis=1))


@pytest.fixture(scope="module")
def data():
    cal = calibrate(_rec(simulate("thesis-stationary", seed=11)))
    osc = simulate("thesis-oscillating", seed=12)
    return cal, _rec(osc), osc


def _chunked(proc, f, cuts):
    vs, xs, i = [], [], 0
    for m in cuts:
        v, x = proc.push(f[i:i + m])
        vs.append(v)
        xs.append(x)
        i += m
    v, x = proc.finish()
    return np.vstack(vs + [v]), np.vstack(xs + [x])


CASES = [("none", None, True), ("none", None, False), ("constant", None, True),
         ("periodic-thesis", None, True), ("periodic-thesis", 0.2, True),
         ("periodic", None, True), ("periodic", None, False), ("periodic", 0.2, True)]


@settings(max_examples=6, deadline=None)
@given(cuts=st.lists(st.integers(min_value=1, max_value=1500), min_size=1, max_size=12),
       case=st.sampled_from(CASES))
def test_any_chunking_gives_the_same_numbers(data, cuts, case):
    cal, rec, _ = data
    method, f0, with_cal = case
    n = rec.n
    sizes, total = [], 0
    for c in cuts:
        if total >= n:
            break
        sizes.append(min(c, n - total))
        total += sizes[-1]
    if total < n:
        sizes.append(n - total)
    opts = ProcessOptions(f0_hz=f0)
    c = cal if with_cal else None
    v1, x1 = _chunked(OnlineProcessor(method, rec.axes, rec.dt, calibration=c, options=opts),
                      rec.f_b, [n])
    v2, x2 = _chunked(OnlineProcessor(method, rec.axes, rec.dt, calibration=c, options=opts),
                      rec.f_b, sizes)
    np.testing.assert_array_equal(x2, x1)
    np.testing.assert_array_equal(v2, v1)


@pytest.mark.parametrize("method,f0", [("none", None), ("constant", None), ("periodic-thesis", 0.2),
                                       ("periodic", 0.2)])
def test_causal_methods_equal_batch_processing(data, method, f0):
    cal, rec, _ = data
    opts = ProcessOptions(f0_hz=f0)
    batch = process(rec, method=method, calibration=cal, options=opts)
    online = process_online(rec, method=method, calibration=cal, options=opts)
    np.testing.assert_allclose(online.x, batch.x, rtol=0,
                               atol=1e-12 * max(1.0, np.abs(batch.x).max()))
    np.testing.assert_allclose(online.v, batch.v, rtol=0,
                               atol=1e-12 * max(1.0, np.abs(batch.v).max()))


def test_frequency_locks_and_the_harmonic_filter_then_tracks(data):
    cal, rec, osc = data
    res = process_online(rec, method="periodic", calibration=cal)
    (n_lock, what), = res.settings["events"][:1]
    assert "lock at 0.20" in what
    assert n_lock == 2500                 # estimates at 20 s and 25 s agree: locked at 25 s
    assert np.isnan(res.x[:n_lock]).all()  # no estimate before the lock
    truth = osc.columns["px_true"]
    assert np.abs(res.x[n_lock:, 0] - truth[n_lock:]).max() < 0.01  # m


def test_state_round_trip_continues_exactly(tmp_path, data):
    cal, rec, _ = data
    whole = OnlineProcessor("periodic", rec.axes, rec.dt, calibration=cal)
    v1, x1 = whole.push(rec.f_b)
    a = OnlineProcessor("periodic", rec.axes, rec.dt, calibration=cal)
    va, xa = a.push(rec.f_b[:3217])
    a.save(tmp_path / "s.state")
    b, _ = OnlineProcessor.load(tmp_path / "s.state", expect=a.settings())
    vb, xb = b.push(rec.f_b[3217:])
    np.testing.assert_array_equal(np.vstack([xa, xb]), x1)
    np.testing.assert_array_equal(np.vstack([va, vb]), v1)


def test_resume_with_other_settings_is_refused(tmp_path, data):
    cal, rec, _ = data
    a = OnlineProcessor("constant", rec.axes, rec.dt, calibration=cal)
    a.push(rec.f_b[:500])
    a.save(tmp_path / "s.state")
    other = OnlineProcessor("none", rec.axes, rec.dt, calibration=cal).settings()
    with pytest.raises(ValueError, match="the saved stream used method"):
        OnlineProcessor.load(tmp_path / "s.state", expect=other)


# ---- the command -------------------------------------------------------------------------

def _cli(*args, **kw):
    return subprocess.run([sys.executable, "-m", "inscomp.cli", *map(str, args)],
                          capture_output=True, text=True, timeout=300, **kw)


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("stream")
    assert _cli("simulate", "thesis-stationary", "--seed", 3, "--out", d / "st.csv").returncode == 0
    r = _cli("simulate", "thesis-oscillating", "--seed", 4, "--out", d / "osc.csv")
    assert r.returncode == 0
    assert _cli("calibrate", d / "st.csv", "--out", d / "cal.json").returncode == 0
    lines = (d / "osc.csv").read_text().splitlines()
    (d / "in.csv").write_text("\n".join(",".join(ln.split(",")[:4]) for ln in lines) + "\n")
    return d


def _batch(files, method, out):
    r = _cli("process", files / "osc.csv", "--method", method, "--calibration", files / "cal.json",
             "--online", "--out", out)
    assert r.returncode == 0, r.stderr
    return pd.read_csv(out)


def test_stdin_stream_equals_batch_online(files, tmp_path):
    out = tmp_path / "s.csv"
    with open(files / "in.csv") as fh:
        r = _cli("stream", "--method", "periodic", "--calibration", files / "cal.json",
                 "--out", out, stdin=fh)
    assert r.returncode == 0, r.stderr
    assert "lock at 0.20" in r.stderr
    a, b = pd.read_csv(out), _batch(files, "periodic", tmp_path / "b.csv")
    assert list(a.columns) == ["time", "vx", "px", "vy", "py", "vz", "pz"]
    assert a.shape == b.shape
    np.testing.assert_allclose(a.to_numpy(), b.to_numpy(), rtol=0, atol=1e-12)


def test_serial_port_through_a_pseudo_terminal(files, tmp_path):
    import tty

    master, slave = os.openpty()
    tty.setraw(slave)
    out = tmp_path / "pty.csv"
    p = subprocess.Popen([sys.executable, "-m", "inscomp.cli", "stream",
                          "--input", os.ttyname(slave), "--baud", "115200", "--method",
                          "constant", "--calibration", files / "cal.json", "--out", out],
                         stderr=subprocess.PIPE, text=True)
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
    a, b = pd.read_csv(out), _batch(files, "constant", tmp_path / "b.csv")
    np.testing.assert_allclose(a.to_numpy(), b.to_numpy(), rtol=0, atol=1e-12)


def test_kill_then_resume_gives_the_uninterrupted_output(files, tmp_path):
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    out = tmp_path / "k.csv"
    lines = (files / "in.csv").read_text().splitlines(keepends=True)
    p = subprocess.Popen([sys.executable, "-m", "inscomp.cli", "stream", "--input", fifo,
                          "--method", "periodic", "--calibration", files / "cal.json", "--out", out,
                          "--state-every-s", "5"], stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    fd = None
    while fd is None and time.monotonic() < deadline and p.poll() is None:
        try:                                      # waits for the stream to open its end
            fd = os.open(fifo, os.O_WRONLY | os.O_NONBLOCK)
        except OSError:
            time.sleep(0.05)
    assert fd is not None, \
        p.stderr.read() if p.poll() is not None else "stream never opened the fifo"
    data = "".join(lines[:3700]).encode()         # 37 s of data
    while data and time.monotonic() < deadline and p.poll() is None:
        try:
            data = data[os.write(fd, data):]
        except BlockingIOError:
            time.sleep(0.01)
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
    r = _cli("stream", "--input", files / "in.csv", "--method", "periodic", "--calibration",
             files / "cal.json", "--out", out, "--resume")
    assert r.returncode == 0, r.stderr
    a, b = pd.read_csv(out), _batch(files, "periodic", tmp_path / "b.csv")
    assert a.shape == b.shape
    np.testing.assert_allclose(a.to_numpy(), b.to_numpy(), rtol=0, atol=1e-12)


def test_bad_line_stops_with_exit_2_and_a_valid_prefix(files, tmp_path):
    lines = (files / "in.csv").read_text().splitlines(keepends=True)
    lines[400] = "3.99,0.1,oops,0.2\n"
    src = tmp_path / "bad.csv"
    src.write_text("".join(lines))
    out = tmp_path / "o.csv"
    r = _cli("stream", "--input", src, "--method", "constant", "--calibration", files / "cal.json",
             "--out", out)
    assert r.returncode == 2
    assert "column 'ay': expected a number, got 'oops' at line 401" in r.stderr
    assert "Traceback" not in r.stderr
    prefix = pd.read_csv(out)
    assert len(prefix) == 399 and not prefix.isna().any(axis=None)   # every good line before it


def test_time_going_backwards_in_a_stream(files, tmp_path):
    lines = (files / "in.csv").read_text().splitlines(keepends=True)
    lines[301] = "2.5," + lines[301].split(",", 1)[1]      # line 302 goes back in time
    src = tmp_path / "swap.csv"
    src.write_text("".join(lines))
    r = _cli("stream", "--input", src, "--method", "none", "--out", tmp_path / "o.csv")
    assert r.returncode == 2
    assert "expected strictly increasing time" in r.stderr and "line 302" in r.stderr


def test_ctrl_c_prints_a_summary_and_keeps_the_output(files, tmp_path):
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    out = tmp_path / "c.csv"
    p = subprocess.Popen([sys.executable, "-m", "inscomp.cli", "stream", "--input", fifo,
                          "--method", "constant", "--calibration", files / "cal.json",
                          "--out", out], stderr=subprocess.PIPE, text=True)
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


def test_raw_counts_without_time_like_the_thesis_uart(tmp_path):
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
    r = _cli("stream", "--input", uart, "--columns", "ax,ay,az", "--rate-hz", 100,
             "--accel-unit", "counts", "--profile", "cxl10lp3", "--method", "none", "--out", out)
    assert r.returncode == 0, r.stderr
    r = _cli("process", timed, "--accel-unit", "counts", "--profile", "cxl10lp3", "--method",
             "none", "--online", "--out", tmp_path / "b.csv")
    assert r.returncode == 0, r.stderr
    s, b = pd.read_csv(out), pd.read_csv(tmp_path / "b.csv")
    np.testing.assert_allclose(s.to_numpy(), b.to_numpy(), rtol=0, atol=1e-12)


def test_counts_without_a_profile_is_bad_usage(tmp_path):
    src = tmp_path / "u.txt"
    src.write_text("ax\n512\n513\n")
    r = _cli("stream", "--input", src, "--rate-hz", 100, "--accel-unit", "counts",
             "--method", "none")
    assert r.returncode == 2 and "needs a sensor profile" in r.stderr


def test_columns_are_mapped_as_process_maps_them(tmp_path):
    """io's column mapping: ``-NAME`` negates, the time column is no acceleration."""
    src = tmp_path / "in.csv"
    src.write_text("time,az\n" + "".join(f"{0.01 * i:.2f},{0.5 + 0.001 * (i % 7)!r}\n"
                                         for i in range(300)))
    out, ref = tmp_path / "s.csv", tmp_path / "p.csv"
    r = _cli("stream", "--input", src, "--accel-cols", "z=-az", "--method", "none", "--out", out)
    assert r.returncode == 0, r.stderr
    r = _cli("process", src, "--accel-cols", "z=-az", "--method", "none", "--online",
             "--out", ref)
    assert r.returncode == 0, r.stderr
    s, p = pd.read_csv(out), pd.read_csv(ref)
    assert list(s.columns) == list(p.columns)
    np.testing.assert_array_equal(s.to_numpy(), p.to_numpy())
    assert s["vz"].iloc[-1] < 0                        # m/s: az negated
    for cmd in ("stream", "process"):
        args = ("--input", src) if cmd == "stream" else (src,)
        r = _cli(cmd, *args, "--accel-cols", "z=time", "--method", "none",
                 "--out", tmp_path / f"{cmd}-t.csv")
        assert r.returncode == 2 and "column 'time' is the time column" in r.stderr, r.stderr
