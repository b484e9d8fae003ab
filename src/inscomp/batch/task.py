"""One log's work, as a worker runs it: its key, the skip, the command, the clean-up.

:class:`Task` travels from the driver to a worker (it pickles small: names and option
values, no data); :func:`execute` runs there and returns a plain dict. The command itself is
a *runner*: a picklable callable supplied by the command line (``runner(task, work) ->
dict``), so that this stage knows nothing of any one command and never imports the
command line.
"""

from __future__ import annotations

import os
import shutil
import socket
import sys
import threading
import time
import uuid
from dataclasses import dataclass, field
from pathlib import Path

from inscomp.batch.keys import file_values, task_key

__all__ = ["Task", "execute", "loaded_kernels", "dask_setup"]

# The commands use process-wide state (the working folder, stderr, the warnings filters):
# a worker started with several threads runs one log at a time.
_ONE_AT_A_TIME = threading.Lock()


@dataclass(frozen=True)
class Task:
    """One log of a batch.

    Attributes
    ----------
    index : int
        Its place among the inputs (the summary keeps that order).
    input : str
        The log, as the user gave it.
    name : str
        Its output name (``DIR/<name>.<ext>``).
    params : dict
        The command's parameters for this log, input and files found beside it included,
        outputs excluded.
    expect_key : str or None
        The key of complete outputs from an earlier run: when the log's key equals it, the
        log is skipped.
    error : str or None
        A reason found before running (no GNSS file beside it, say): the log fails at once.
    """

    index: int
    input: str
    name: str
    params: dict = field(default_factory=dict)
    expect_key: str | None = None
    error: str | None = None


def loaded_kernels() -> int:
    """How many compiled numba signatures the inscomp modules of this process hold."""
    n = 0
    for modname, mod in list(sys.modules.items()):
        if not modname.startswith("inscomp.") or mod is None:
            continue
        for value in list(vars(mod).values()):
            overloads = getattr(value, "overloads", None)
            if isinstance(overloads, dict) and hasattr(value, "py_func"):
                n += len(overloads)
    return n


_THREADS_LIMITED = []


def _one_thread() -> None:
    """Arrow's thread pools and inscomp's splitting kernels (:mod:`inscomp._kernels.threads`)
    at one thread, once per process: a worker is one core (more
    cores are more workers), and two workers that each spread over every core only slow
    each other down. Results do not depend on it."""
    if _THREADS_LIMITED:
        return
    _THREADS_LIMITED.append(True)
    from inscomp._kernels.threads import limit_threads

    limit_threads(1)
    try:
        import pyarrow as pa
    except ImportError:  # pragma: no cover - a dependency
        return
    pa.set_cpu_count(1)
    pa.set_io_thread_count(1)


def _worker_name() -> str:
    try:
        from distributed import get_worker

        return get_worker().address
    except (ImportError, ValueError):
        return f"{socket.gethostname()}:{os.getpid()}"


def execute(task: Task, runner, digest: str, work_root: str, cwd: str) -> dict:
    """Run one log on this worker; never raises.

    Parameters
    ----------
    task : Task
    runner : callable
        ``runner(task, work) -> dict`` runs the command with its outputs in the new folder
        ``work`` and returns ``status`` (ok or failed), ``outputs`` (pairs of a path inside
        ``work`` and one inside the batch folder), ``rows``, ``figures``, ``notes`` and
        ``error``.
    digest : str
        The settings digest (:func:`inscomp.batch.keys.settings_digest`).
    work_root : str
        The batch folder's work area, as the driver sees it: it must be the same path here.
    cwd : str
        The driver's working folder: relative inputs are read from there, as the single
        command run there would.

    Returns
    -------
    dict
        ``index, name, input, status`` (ok, failed or skipped), ``key, seconds, worker,
        kernels`` (numba signatures compiled or loaded during this log) and the runner's
        fields; ``work``, the folder to move the outputs from.
    """
    with _ONE_AT_A_TIME:
        _one_thread()
        t0 = time.perf_counter()
        res = {"index": task.index, "name": task.name, "input": task.input, "status": "failed",
               "key": None, "error": None, "worker": _worker_name(), "work": None}
        try:
            if os.getcwd() != cwd:
                os.chdir(cwd)
        except OSError:
            res["error"] = (f"the working folder {cwd} of the batch does not exist on this "
                            f"worker; run workers where the inputs have the same paths")
            return res
        if not os.path.isdir(work_root):
            res["error"] = (f"the output folder's work area {work_root} is not visible on this "
                            f"worker; the inputs and the output folder must be on a file system "
                            f"the workers share, at the same paths")
            return res
        if task.error is not None:
            res["error"] = task.error
            return res
        try:
            res["key"] = task_key(digest, file_values(task.params))
        except OSError as exc:
            res["error"] = f"{exc.filename}: cannot be read: {exc.strerror}"
            return res
        if task.expect_key is not None and res["key"] == task.expect_key:
            res["status"] = "skipped"
            res["seconds"] = time.perf_counter() - t0
            return res
        work_name = f"{task.name}.{uuid.uuid4().hex[:12]}"
        work = Path(work_root) / work_name
        before = loaded_kernels()
        try:
            work.mkdir()
            res["work"] = work_name
            res.update(runner(task, work))
        except Exception as exc:  # a bug of a runner: the log fails, the batch goes on
            text = str(exc).strip().splitlines()[0] if str(exc).strip() else ""
            res.update(status="failed", error=f"internal error: {type(exc).__name__}"
                       + (f": {text}" if text else ""))
        res["kernels"] = loaded_kernels() - before
        res["seconds"] = time.perf_counter() - t0
        if res["status"] != "ok":
            shutil.rmtree(work, ignore_errors=True)
            res["work"] = None
        return res


def dask_setup(worker) -> None:
    """Dask preload of the local cluster's workers (``preload=["inscomp.batch.task"]``):
    Ctrl-C reaches every process of the terminal's group, but it is the driver's to handle
    (it stops the cluster and writes the summary), so the workers ignore SIGINT instead of
    printing a traceback each."""
    import signal

    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, signal.SIG_IGN)
