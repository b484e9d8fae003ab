"""What every test folder shares: the real recordings, the command line, the markers.

- ``shared_data``: the folder of real recordings, ``$INSCOMP_DATA`` or by default
  ``../shared/data`` beside the checkout (never copied into the repository); a test that asks
  for it is skipped when the folder is absent.
- ``cli``: ``inscomp ARGS`` run in this process through the real entry point
  :func:`inscomp.cli.main`; returns ``(code, out, err)``. Output is captured by redirecting
  ``sys.stdout``/``sys.stderr``, so it also works inside hypothesis tests (no ``capsys``).
- ``cli_process``: ``python -m inscomp.cli ARGS`` in a fresh interpreter, for what one
  process cannot do to itself: a pseudo terminal, a FIFO, a kill, SIGINT, a real standard
  input, an environment or an import state read at start-up.
- markers (registered in ``pyproject.toml``): ``slow`` (more than about 5 s) and ``posix``
  (pty, FIFO, signals, symlinks, hard links); a ``posix`` test is skipped where the platform
  lacks any of them.
"""

from __future__ import annotations

import contextlib
import importlib.util
import io
import os
import signal
import subprocess
import sys
from pathlib import Path
from typing import NamedTuple

import numpy as np
import pytest

#: ../shared/data beside the checkout, unless INSCOMP_DATA names another folder.
DEFAULT_DATA = Path(__file__).resolve().parents[1].parent / "shared" / "data"
SHARED_DATA = (Path(os.environ["INSCOMP_DATA"]).expanduser() if os.environ.get("INSCOMP_DATA")
               else DEFAULT_DATA)


@pytest.fixture(scope="session")
def shared_data() -> Path:
    if not SHARED_DATA.is_dir():
        pytest.skip(f"real recordings not available ({SHARED_DATA} absent; set INSCOMP_DATA)")
    return SHARED_DATA


@pytest.fixture
def rng():
    return np.random.default_rng(20060801)


# ---- the command line ---------------------------------------------------------------------

class CliResult(NamedTuple):
    """What a run of ``inscomp`` gave: the exit code and the text on stdout and stderr."""

    code: int
    out: str
    err: str


def _exit_code(code) -> int:
    """The process exit status of ``SystemExit(code)``: None is 0, text is 1 (as Python)."""
    if code is None:
        return 0
    return code if isinstance(code, int) else 1


def run_cli(*args) -> CliResult:
    """``inscomp ARGS`` in this process; any exception but ``SystemExit`` propagates."""
    from inscomp.cli import main

    out, err = io.StringIO(), io.StringIO()
    code = 0
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            main([str(a) for a in args])
        except SystemExit as exc:
            code = _exit_code(exc.code)
            if not isinstance(exc.code, int | None):
                print(exc.code, file=sys.stderr)
    return CliResult(code, out.getvalue(), err.getvalue())


class CliProcess:
    """``python -m inscomp.cli`` (or ``python -c``) in a fresh interpreter."""

    command = (sys.executable, "-m", "inscomp.cli")

    def run(self, *args, input=None, stdin=None, text=True, timeout=120, cwd=None,
            env=None) -> CliResult:
        """Run to the end (killed after ``timeout`` s); ``input`` or ``stdin`` feed its
        standard input."""
        r = subprocess.run([*self.command, *map(str, args)], input=input, stdin=stdin,
                           capture_output=True, text=text, timeout=timeout, cwd=cwd, env=env)
        return CliResult(r.returncode, r.stdout, r.stderr)

    def start(self, *args, **popen) -> subprocess.Popen:
        """Start it and return at once (to write to it, signal or kill it)."""
        return subprocess.Popen([*self.command, *map(str, args)], **popen)

    def python(self, code: str, *, flags=(), env=None, timeout=120) -> CliResult:
        """``python FLAGS -c CODE``: what a fresh interpreter imports or reads at start-up."""
        r = subprocess.run([sys.executable, *flags, "-c", code], capture_output=True, text=True,
                           env=env, timeout=timeout)
        return CliResult(r.returncode, r.stdout, r.stderr)


@pytest.fixture(scope="session")
def cli():
    """``cli(*ARGS) -> (code, out, err)``: ``inscomp ARGS`` in this process."""
    return run_cli


@pytest.fixture(scope="session")
def cli_process() -> CliProcess:
    """``cli_process.run(*ARGS)``, ``.start(*ARGS)``, ``.python(CODE)``: a fresh interpreter."""
    return CliProcess()


# ---- markers ------------------------------------------------------------------------------

def _posix_missing() -> list[str]:
    """The POSIX facilities the ``posix`` tests use that this platform lacks."""
    checks = {
        "os.mkfifo": hasattr(os, "mkfifo"),
        "os.openpty": hasattr(os, "openpty"),
        "termios (pty, tty)": importlib.util.find_spec("termios") is not None,
        "os.link": hasattr(os, "link"),
        "signal.SIGKILL": hasattr(signal, "SIGKILL"),
        "POSIX signals and symlinks": os.name == "posix",
    }
    return [name for name, present in checks.items() if not present]


def pytest_collection_modifyitems(config, items):
    missing = _posix_missing()
    if not missing:
        return
    skip = pytest.mark.skipif(True, reason=f"needs {', '.join(missing)}")
    for item in items:
        if item.get_closest_marker("posix") is not None:
            item.add_marker(skip)
