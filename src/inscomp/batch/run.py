"""Running a batch on Dask: the cluster, the tasks, the results as they come, the summary.

The default cluster is a :class:`distributed.LocalCluster` of worker *processes* with one
thread each (the commands hold the GIL in their Python parts, and numba kernels are
compiled, or loaded from their cache, once per process: a worker that lives for the whole
batch pays that once, not once per log). ``scheduler`` attaches to a running cluster
instead (``dask scheduler``, ``dask worker``); its workers must see the inputs and the
output folder at the same paths as this machine.

One log is one task: a single long record stays serial (the filters carry their state from
sample to sample), and a log is split only where it holds separate records.
"""

from __future__ import annotations

import importlib.util
import logging
import os
import sys
import time
from contextlib import contextmanager

from inscomp.batch.folder import INDEX, SUMMARY_CSV, SUMMARY_PARQUET, BatchFolder
from inscomp.batch.summary import write_csv, write_index, write_parquet
from inscomp.batch.task import Task, execute
from inscomp.errors import ConfigError
from inscomp.outputs import held_signals as _held_signals

__all__ = ["cores", "dask_client", "run_batch"]


def cores() -> int:
    """The cores this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        return os.cpu_count() or 1


def _dask():
    try:
        import distributed
    except ImportError:  # pragma: no cover - a dependency
        raise ConfigError("inscomp batch needs Dask: pip install 'dask[distributed]'") from None
    return distributed


def _reachable(address: str, timeout_s: float) -> None:
    """Fail at once on a TCP scheduler address that refuses connections (Dask itself would
    retry until its time-out)."""
    import socket
    from urllib.parse import urlsplit

    if not address.startswith("tcp://"):
        return
    try:
        parts = urlsplit(address)
        host, port = parts.hostname, parts.port
    except ValueError:
        host = port = None
    if not host or not port:
        raise ConfigError(f"Expected --scheduler tcp://HOST:PORT, got {address!r}")
    try:
        socket.create_connection((host, port), timeout=timeout_s).close()
    except OSError as exc:
        raise ConfigError(f"Expected a running Dask scheduler at {address}, could not connect: "
                          f"{exc.strerror or exc}") from None


@contextmanager
def dask_client(*, workers: int | None = None, scheduler: str | None = None,
                connect_timeout_s: float = 10.0):
    """A Dask client: of a new local cluster, or of the running scheduler at ``scheduler``.

    Parameters
    ----------
    workers : int, optional
        Worker processes of the local cluster (one thread each); default: the cores.
    scheduler : str, optional
        Address of a running scheduler (``tcp://HOST:PORT``).
    connect_timeout_s : float
        How long to wait for that scheduler and for its first worker [s].

    Yields
    ------
    (Client, str or None)
        The client and the dashboard's address when one is up (local clusters serve it
        when bokeh is installed).

    Raises
    ------
    ConfigError
        A scheduler that cannot be reached, or that has no worker in time.
    """
    distributed = _dask()
    cluster = None
    if scheduler:
        _reachable(scheduler, connect_timeout_s)
        try:
            client = distributed.Client(scheduler, timeout=connect_timeout_s,
                                        set_as_default=False)
        except (OSError, TimeoutError, ValueError, TypeError) as exc:
            text = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
            raise ConfigError(f"Expected a running Dask scheduler at {scheduler}, could not "
                              f"connect: {text}") from None
        try:
            client.wait_for_workers(1, timeout=connect_timeout_s)
        except (TimeoutError, OSError):
            client.close()
            raise ConfigError(f"the Dask scheduler at {scheduler} has no worker (waited "
                              f"{connect_timeout_s:g} s); start some with 'dask worker "
                              f"{scheduler}'") from None
        services = client.scheduler_info().get("services", {})
        dashboard = client.dashboard_link if "dashboard" in services else None
    else:
        bokeh = importlib.util.find_spec("bokeh") is not None
        # Ctrl-C is the driver's to handle (it stops the cluster and writes the summary), and
        # reaches every process of the terminal's group: SIGINT is ignored while the cluster
        # starts, which its worker processes inherit for their whole life (a Ctrl-C in that
        # second or two is lost; the next one stops the batch). A worker restarted later
        # ignores SIGINT through the preload (dask_setup).
        # SIGTERM and SIGHUP are held while the cluster starts and delivered once it is up,
        # so that the stop closes a whole cluster (one interrupted half-way left processes
        # that Dask's own exit handler trips on)
        try:
            with _held_signals(ignore_sigint=True):
                cluster = distributed.LocalCluster(n_workers=workers or cores(),
                                                   threads_per_worker=1, processes=True,
                                                   host="127.0.0.1", dashboard_address=":0",
                                                   silence_logs=logging.ERROR,
                                                   preload=["inscomp.batch.task"])
            client = distributed.Client(cluster, set_as_default=False)
        except BaseException:
            if cluster is not None:
                cluster.close()
            raise
        dashboard = client.dashboard_link if bokeh else None
    try:
        yield client, dashboard
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def _probe(work_root: str, cwd: str) -> dict:
    import inscomp

    return {"version": inscomp.__version__, "work": os.path.isdir(work_root),
            "cwd": os.path.isdir(cwd)}


def _preflight(client, work_root: str, cwd: str) -> None:
    import inscomp

    for addr, p in client.run(_probe, work_root, cwd).items():
        if p["version"] != inscomp.__version__:
            raise ConfigError(f"the Dask worker {addr} runs inscomp {p['version']}, this machine "
                              f"{inscomp.__version__}; install the same version on the workers")
        if not p["cwd"] or not p["work"]:
            missing = cwd if not p["cwd"] else work_root
            raise ConfigError(f"the Dask worker {addr} does not see {missing}; the inputs and the "
                              f"output folder must be on a file system the workers share, at the "
                              f"same paths")


class _Progress:
    """A bar over logs on stderr (only on a terminal, and not with --quiet)."""

    def __init__(self, total: int, quiet: bool):
        self.total = total
        self.on = not quiet and sys.stderr.isatty()
        self.counts = {"ok": 0, "failed": 0, "skipped": 0}

    def __enter__(self):
        if self.on:
            from rich.console import Console
            from rich.progress import (
                BarColumn,
                MofNCompleteColumn,
                Progress,
                TextColumn,
                TimeElapsedColumn,
                TimeRemainingColumn,
            )

            self._bar = Progress(TextColumn("logs"), BarColumn(), MofNCompleteColumn(),
                                 TextColumn("{task.description}"), TimeElapsedColumn(),
                                 TimeRemainingColumn(), console=Console(stderr=True),
                                 transient=True)
            self._bar.start()
            self._task = self._bar.add_task(self._text(), total=self.total)
        return self

    def _text(self) -> str:
        c = self.counts
        return f"ok {c['ok']} · failed {c['failed']} · skipped {c['skipped']}"

    def done(self, results) -> None:
        for r in results:
            self.counts[r["status"]] += 1
        if self.on:
            self._bar.update(self._task, advance=len(results), description=self._text())

    def __exit__(self, *exc):
        if self.on:
            self._bar.stop()
        return False


def _died(task: Task, exc: BaseException) -> dict:
    name = type(exc).__name__
    if name == "KilledWorker":
        text = ("its worker died while running it, on every worker that tried (out of memory? "
                "a crash?)")
    else:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else ""
        text = f"the task failed on its worker: {name}" + (f": {first}" if first else "")
    return {"index": task.index, "name": task.name, "input": task.input, "status": "failed",
            "key": None, "error": text, "worker": None, "work": None}


def _row(task: Task, res: dict, folder: BatchFolder) -> dict:
    src = res
    if res["status"] == "skipped":
        src = {**folder.records.get(task.name, {}), "worker": res.get("worker")}
    row = {k: v for k, v in src.items() if k not in ("figures", "files", "sizes", "outputs")}
    row.update(src.get("figures") or {})
    notes = src.get("notes")
    row["notes"] = "; ".join(notes) if isinstance(notes, list) else notes
    row.update(index=task.index, name=task.name, input=task.input, status=res["status"],
               key=res.get("key") or src.get("key"))
    if res["status"] == "failed":
        row.update(output=None, report=None)
    return row


def run_batch(tasks: list[Task], *, folder: BatchFolder, runner, digest: str, figures,
              title: str, command_line: str, workers: int | None = None,
              scheduler: str | None = None, quiet: bool = False) -> list[dict]:
    """Run every task on the cluster, put each log's outputs in place as it finishes, and
    write the summary and the page.

    Parameters
    ----------
    tasks : list of Task
    folder : BatchFolder
        Opened; its earlier records decide the skips (each task's ``expect_key``).
    runner : callable
        Runs one log on a worker (see :func:`inscomp.batch.task.execute`).
    digest : str
        The settings digest.
    figures : sequence of Figure
        The command's key figures, in the order of the summary's columns.
    title, command_line : str
        For the page.
    workers, scheduler
        See :func:`dask_client`.
    quiet : bool
        No progress bar, no dashboard line.

    Returns
    -------
    list of dict
        The summary's rows, in input order.
    """
    t0 = time.perf_counter()
    results: dict[int, dict] = {}
    pre = [_died(t, RuntimeError()) | {"error": t.error} for t in tasks if t.error is not None]
    to_run = [t for t in tasks if t.error is None]
    cwd = os.getcwd()
    try:
        with dask_client(workers=workers, scheduler=scheduler) as (client, dashboard):
            if dashboard and not quiet:
                print(f"inscomp: Dask dashboard: {dashboard}", file=sys.stderr)
            _preflight(client, str(folder.work), cwd)
            with _Progress(len(tasks), quiet) as bar:
                with _held_signals():         # a log put in place is in the summary
                    folder.commit(pre)
                    results.update({r["index"]: r for r in pre})
                bar.done(pre)
                distributed = _dask()
                keys = [f"inscomp-batch-{t.index}-{t.name}" for t in to_run]
                futures = client.map(execute, to_run, runner=runner, digest=digest,
                                     work_root=str(folder.work), cwd=cwd, key=keys, pure=False)
                task_of = {f.key: t for f, t in zip(futures, to_run, strict=True)}
                try:
                    for chunk in distributed.as_completed(futures, loop=client.loop).batches():
                        got = []
                        for fut in chunk:
                            try:
                                got.append(fut.result())
                            except Exception as exc:  # the worker died, or Dask failed
                                got.append(_died(task_of[fut.key], exc))
                            fut.release()
                        with _held_signals():
                            folder.commit(got)
                            results.update({r["index"]: r for r in got})
                        bar.done(got)
                except BaseException:
                    client.cancel(futures)
                    raise
    finally:
        done = [t for t in tasks if t.index in results]
        rows = [_row(t, results[t.index], folder) for t in done]
        if rows:
            folder.write_own(SUMMARY_CSV, lambda p: write_csv(p, rows, figures))
            folder.write_own(SUMMARY_PARQUET, lambda p: write_parquet(p, rows, figures))
            folder.write_own(INDEX, lambda p: write_index(
                p, rows, figures, title=title, command_line=command_line,
                seconds=time.perf_counter() - t0))
    return rows
