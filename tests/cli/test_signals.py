"""SIGTERM and SIGHUP end a command as Ctrl-C does: every temporary file and partial output
removed, one line on stderr, the exit code a shell gives (128 + the signal's number).

By default these signals end a Python process at once, which left the output's ``.part``
draft and the temporary files behind. A signal the caller set to be ignored (``nohup``) stays
ignored. The stream command stops between batches instead, its output kept (exit 0):
``test_stream.py``.
"""

import os
import signal
import time

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

pytestmark = [pytest.mark.posix, pytest.mark.slow]

SIGNALS = [pytest.param(signal.SIGTERM, "SIGTERM", id="SIGTERM"),
           pytest.param(getattr(signal, "SIGHUP", None), "SIGHUP", id="SIGHUP")]


def _record(path, n):
    t = np.arange(n) * 0.01
    f = np.sin(2 * np.pi * 0.2 * t)
    pq.write_table(pa.table({"time": t, "ax": f, "ay": 0.5 * f, "az": -f}), path)


def _start(cli_process, tmp_path, *args, disposition=signal.SIG_DFL, signum=signal.SIGTERM):
    """The command in a fresh interpreter with its own temporary folder, and that folder;
    ``signum``'s disposition in the child set to ``disposition`` whatever it inherits."""
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    env = {**os.environ, "TMPDIR": str(tmp)}
    p = cli_process.start(*args, env=env, stderr=-1,
                          preexec_fn=lambda: signal.signal(signum, disposition))
    return p, tmp


def _wait_for(p, found, what):
    deadline = time.monotonic() + 60
    while not found():
        assert p.poll() is None, f"the run ended before {what}"
        assert time.monotonic() < deadline, f"no {what} within 60 s"
        time.sleep(0.005)


def _drafts(folder):
    return [f for f in folder.iterdir() if f.name.endswith(".part")]


def _signal_when(p, found, what, *signals, pause=0.0, timeout=60) -> str:
    """Once ``found()`` holds (and ``pause`` s later), send ``signals`` to ``p`` (a repeat
    1 ms after the one before, if ``p`` still runs); its stderr once it has ended (killed if
    it did not)."""
    try:
        _wait_for(p, found, what)
        time.sleep(pause)
        for k, signum in enumerate(signals):
            if k:
                time.sleep(0.001)
                if p.poll() is not None:
                    break
            p.send_signal(signum)
        _, err = p.communicate(timeout=timeout)
    finally:
        if p.poll() is None:
            p.kill()
    return err.decode() if isinstance(err, bytes) else err


def _smoothing(tmp):
    return lambda: any(d.name.startswith("inscomp-smooth-") for d in tmp.iterdir())


@pytest.mark.parametrize("signum,name", SIGNALS)
def test_a_signal_while_the_output_is_written_leaves_no_draft(tmp_path, cli_process,
                                                              signum, name):
    src, out = tmp_path / "in.parquet", tmp_path / "out.csv"
    _record(src, 3_000_000)
    p, tmp = _start(cli_process, tmp_path, "process", src, "--method", "periodic",
                    "--f0-hz", "0.2", "--out", out, signum=signum)
    text = _signal_when(p, lambda: _drafts(tmp_path), "draft of the output", signum)
    assert p.returncode == 128 + signum, text
    assert text.strip().splitlines()[-1] == f"inscomp: terminated ({name})", text
    assert "Traceback" not in text
    assert not out.exists()
    assert _drafts(tmp_path) == []
    assert list(tmp.iterdir()) == []
    assert sorted(f.name for f in tmp_path.iterdir()) == ["in.parquet", "tmp"]


def test_sigterm_in_the_smoother_removes_its_temporary_files(tmp_path, cli_process):
    """``--delayed`` spills the record to a temporary folder first: SIGTERM there."""
    src, out = tmp_path / "in.parquet", tmp_path / "out.csv"
    _record(src, 3_000_000)
    p, tmp = _start(cli_process, tmp_path, "process", src, "--method", "periodic",
                    "--delayed", "--f0-hz", "0.2", "--out", out)
    text = _signal_when(p, _smoothing(tmp), "smoother's folder", signal.SIGTERM)
    assert p.returncode == 143, text
    assert text.strip().splitlines()[-1] == "inscomp: terminated (SIGTERM)", text
    assert not out.exists()
    assert list(tmp.iterdir()) == []
    assert _drafts(tmp_path) == []


def test_sighup_ignored_by_the_caller_stays_ignored(tmp_path, cli_process):
    """Under ``nohup`` (SIGHUP ignored) a hang-up does not stop the run: it finishes."""
    src, out = tmp_path / "in.parquet", tmp_path / "out.csv"
    _record(src, 1_000_000)
    p, _ = _start(cli_process, tmp_path, "process", src, "--method", "periodic",
                  "--f0-hz", "0.2", "--out", out, "-q",
                  disposition=signal.SIG_IGN, signum=signal.SIGHUP)
    err = _signal_when(p, lambda: _drafts(tmp_path), "draft of the output", signal.SIGHUP,
                       timeout=120)
    assert p.returncode == 0, err
    assert out.exists() and len(out.read_text().splitlines()) == 1_000_001   # header + rows


def test_a_second_signal_while_cleaning_up_is_only_noted(tmp_path, cli_process):
    """Two SIGTERMs a moment apart (a supervisor that repeats): the second came during the
    clean-up of the first and printed a traceback from it; now it is noted, and the clean-up
    runs to its end."""
    src, out = tmp_path / "in.parquet", tmp_path / "out.csv"
    _record(src, 3_000_000)
    p, tmp = _start(cli_process, tmp_path, "process", src, "--method", "periodic",
                    "--delayed", "--f0-hz", "0.2", "--out", out)
    text = _signal_when(p, _smoothing(tmp), "smoother's folder", signal.SIGTERM,
                        signal.SIGTERM, pause=0.3)
    assert p.returncode == 143, text
    assert "Traceback" not in text and "Exception ignored" not in text, text
    assert text.strip().splitlines()[-1] == "inscomp: terminated (SIGTERM)", text
    assert not out.exists() and list(tmp.iterdir()) == [] and _drafts(tmp_path) == []


def test_a_terminal_hang_up_exits_129_and_leaves_nothing(tmp_path):
    """The command in the foreground of a pseudo terminal that closes while the output is
    written: SIGHUP, and stderr gone with the terminal (its writes fail with EIO, which
    made the last line an error of its own: exit 1)."""
    import pty
    import sys

    src, out = tmp_path / "in.parquet", tmp_path / "out.csv"
    _record(src, 3_000_000)
    pid, master = pty.fork()
    if pid == 0:                                              # the child: inscomp
        os.execv(sys.executable, [sys.executable, "-m", "inscomp.cli", "process", str(src),
                                  "--method", "periodic", "--f0-hz", "0.2", "--out", str(out)])
    try:
        deadline = time.monotonic() + 60
        while not _drafts(tmp_path):
            assert time.monotonic() < deadline, "no draft of the output within 60 s"
            time.sleep(0.005)
    finally:
        os.close(master)                   # the terminal goes: SIGHUP to its foreground
    _, status = os.waitpid(pid, 0)
    assert os.waitstatus_to_exitcode(status) == 129
    assert sorted(f.name for f in tmp_path.iterdir()) == ["in.parquet"]


def _frame_in(path):
    """A frame whose code reads as if it lived in ``path``."""
    import sys

    ns = {"sys": sys}
    exec(compile("def f():\n    return sys._getframe()\n", str(path), "exec"), ns)
    return ns["f"]()


def test_a_signal_in_llvmlites_callbacks_is_sent_again_not_raised_there():
    """numba loading a kernel runs Python as ctypes callbacks of LLVM: a KeyboardInterrupt
    raised there was swallowed (the stop lost, the run went on to write its output) or
    corrupted LLVM's state (abort: "double free detected"). The handler sends the signal
    again 20 ms later instead, and raises it then, outside."""
    import importlib
    import sys

    import llvmlite

    app = importlib.import_module("inscomp.cli.app")       # the module, not the Typer app

    import numba

    inside = _frame_in(os.path.join(os.path.dirname(llvmlite.__file__), "binding", "x.py"))
    assert app._in_llvm_callback(inside)
    assert not app._in_llvm_callback(sys._getframe())
    # numba's own Python code (a cold compile spends seconds there) is no such place, but
    # source it runs with exec is
    in_numba = os.path.join(os.path.dirname(numba.__file__), "core", "x.py")
    ns = {"sys": sys}
    exec(compile("def f():\n    return sys._getframe()\n"
                 "def g():\n    exec(compile('h = sys._getframe()', '<string>', 'exec'),"
                 " globals())\n    return h\n", in_numba, "exec"), ns)
    assert not app._in_llvm_callback(ns["f"]())
    assert app._in_llvm_callback(ns["g"]())
    assert not app._in_llvm_callback(_frame_in("<frozen importlib._bootstrap>"))
    if signal.getsignal(signal.SIGTERM) is not signal.SIG_DFL:
        pytest.skip("SIGTERM has a handler here already")
    with app._noting_interrupts() as seen:
        handler = signal.getsignal(signal.SIGTERM)
        assert handler is not signal.SIG_DFL
        handler(signal.SIGTERM, inside)                     # not raised inside LLVM
        assert seen == []
        with pytest.raises(KeyboardInterrupt):
            time.sleep(5.0)                                 # raised when sent again
        assert seen == [signal.SIGTERM]
    assert signal.getsignal(signal.SIGTERM) is signal.SIG_DFL


def test_a_repeat_is_noted_and_a_later_one_raises_again(monkeypatch):
    """A repeat during the clean-up is noted only; one after ``REPEAT_S`` raises again, in
    case the first was swallowed (a library that catches everything)."""
    import importlib
    import sys

    app = importlib.import_module("inscomp.cli.app")
    with app._noting_interrupts() as seen:
        handler = signal.getsignal(signal.SIGINT)
        here = sys._getframe()
        with pytest.raises(KeyboardInterrupt):
            handler(signal.SIGINT, here)
        handler(signal.SIGINT, here)                        # within 1 s: noted
        monkeypatch.setattr(app, "REPEAT_S", 0.0)
        time.sleep(0.01)
        with pytest.raises(KeyboardInterrupt):
            handler(signal.SIGINT, here)
        assert seen == [signal.SIGINT] * 3


def test_a_deferred_signal_is_raised_after_max_deferrals():
    """Sent again at most ``MAX_DEFERRALS`` times: a stop is never held for long."""
    import importlib

    import llvmlite

    app = importlib.import_module("inscomp.cli.app")
    inside = _frame_in(os.path.join(os.path.dirname(llvmlite.__file__), "binding", "x.py"))
    with app._noting_interrupts() as seen:
        handler = signal.getsignal(signal.SIGINT)
        timers = []
        import threading

        class NoTimer:                       # count the re-sends without sending them
            def __init__(self, *a, **k):
                timers.append(self)
                self.daemon = True

            def start(self):
                pass

            def cancel(self):
                pass

            def join(self, *a):
                pass

        saved = threading.Timer
        threading.Timer = NoTimer
        try:
            for _ in range(app.MAX_DEFERRALS):
                handler(signal.SIGINT, inside)
            assert seen == [] and len(timers) == app.MAX_DEFERRALS
            with pytest.raises(KeyboardInterrupt):
                handler(signal.SIGINT, inside)
        finally:
            threading.Timer = saved
        assert seen == [signal.SIGINT]
