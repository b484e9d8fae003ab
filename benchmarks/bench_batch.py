"""inscomp batch on Dask: 1 and 2 local workers, the per-log overhead, kernels per worker.

Eight 30-min logs at 100 Hz (time, ax, ay, az; thesis-oscillating, seeds 0-7) through
``inscomp batch process --method periodic``; every figure is measured in this run:

- **command's own time**: ``inscomp process`` on each log, in this process, warm (after a
  warm-up run on the first log): the cost of the work itself;
- **cold**: ``inscomp batch ... --workers N`` from start to exit (cluster start, each
  worker's imports and kernel loads, the logs, the summary);
- **warm**: the same batch through ``--scheduler`` on a LocalCluster of N workers that has
  already run the batch once (so kernels are loaded): the steady state of a long batch;
  ``overhead per log = (warm 1-worker time - command's own time) / 8``;
- **one process per log**: ``inscomp process`` as 8 fresh processes, 2 at a time (what a
  shell loop with ``xargs -P 2`` does): every log pays the imports and kernel loads;
- **kernels per worker**: each log's ledger line records how many numba signatures its
  worker compiled or loaded from the cache while running it: non-zero only for the first
  log of each worker.

``python benchmarks/bench_batch.py [--repeat 3] [--logs 8] [--minutes 30]``
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import logging
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path


def _cli(*args) -> int:
    from inscomp.cli import main

    err = io.StringIO()
    code = 0
    with contextlib.redirect_stderr(err):
        try:
            main([str(a) for a in args])
        except SystemExit as exc:
            code = exc.code or 0
    if code != 0:
        raise RuntimeError(f"inscomp {' '.join(map(str, args))} exited {code}: {err.getvalue()}")
    return code


def _make_logs(folder: Path, n: int, minutes: float) -> list[Path]:
    from inscomp.io import write_table
    from inscomp.sim.thesis import simulate

    cfg = folder / "long.toml"
    cfg.write_text(f"duration_s = {minutes * 60.0}\n")
    logs = []
    for i in range(n):
        s = simulate("thesis-oscillating", seed=i, config=cfg)
        path = folder / f"log{i}.csv"
        write_table(path, {"time": s.time, **{k: s.columns[k] for k in ("ax", "ay", "az")}})
        logs.append(path)
    return logs


def _timed(fn) -> float:
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


def _batch(logs, out: Path, *extra) -> float:
    if out.exists():
        shutil.rmtree(out)
    t = _timed(lambda: _cli("batch", "process", *logs, "--method", "periodic", "--out", out,
                            "-q", *extra))
    return t


def _ledger(out: Path) -> list[dict]:
    return [json.loads(ln) for ln in (out / ".inscomp-batch" / "ledger.jsonl").read_text()
            .splitlines()]


def _span(values) -> str:
    lo, hi = min(values), max(values)
    return f"{lo:.2f}" if abs(hi - lo) < 0.005 else f"{lo:.2f}–{hi:.2f}"


def main() -> None:
    # the children start as from a user's install, whose bytecode is cached (pip compiles
    # it); this VM sets PYTHONDONTWRITEBYTECODE, which made every start compile
    # inscomp's modules from source (0.05-0.1 s of a small file's run)
    os.environ.pop("PYTHONDONTWRITEBYTECODE", None)
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--logs", type=int, default=8)
    ap.add_argument("--minutes", type=float, default=30.0)
    ap.add_argument("--short", type=int, default=32, help="short logs for the overhead")
    ap.add_argument("--short-seconds", type=float, default=20.0)
    a = ap.parse_args()

    from distributed import Client, LocalCluster

    tmp = Path(tempfile.mkdtemp(prefix="bench-batch-"))
    try:
        t = time.perf_counter()
        logs = _make_logs(tmp, a.logs, a.minutes)
        size_mb = sum(p.stat().st_size for p in logs) / 1e6
        print(f"{a.logs} logs of {a.minutes:g} min at 100 Hz ({size_mb:.0f} MB of CSV) made in "
              f"{time.perf_counter() - t:.1f} s; {os.cpu_count()} cores, load average "
              f"{os.getloadavg()[0]:.1f} (other users' work shares the cores)\n")

        own, cold1, cold2, warm1, warm2, naive2, resume = [], [], [], [], [], [], []
        first_cold = None
        for rep in range(a.repeat):
            # the command's own time, warm, in this process
            _cli("process", logs[0], "--method", "periodic", "--out", tmp / "w.csv", "-q")
            own.append(sum(_timed(lambda p=p: _cli("process", p, "--method", "periodic",
                                                   "--out", tmp / "w.csv", "-q"))
                           for p in logs))
            # one fresh process per log, two at a time
            def one(p):
                subprocess.run([sys.executable, "-m", "inscomp.cli", "process", str(p),
                                "--method", "periodic", "--out", str(tmp / f"n-{p.stem}.csv"),
                                "-q"], check=True)
            with ThreadPoolExecutor(2) as pool:
                naive2.append(_timed(lambda: list(pool.map(one, logs))))
            # cold: the command starts its own LocalCluster
            cold1.append(_batch(logs, tmp / "c1", "--workers", "1"))
            cold2.append(_batch(logs, tmp / "c2", "--workers", "2"))
            if first_cold is None:
                first_cold = {1: _ledger(tmp / "c1"), 2: _ledger(tmp / "c2")}
            resume.append(_timed(lambda: _cli("batch", "process", *logs, "--method", "periodic",
                                              "--out", tmp / "c2", "--workers", "2", "-q",
                                              "--resume")))
            # warm: a running cluster that has done the batch once
            for n, into in ((1, warm1), (2, warm2)):
                with LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                  host="127.0.0.1", dashboard_address=":0",
                                  silence_logs=logging.ERROR) as cluster:
                    with Client(cluster) as client:
                        _batch(logs, tmp / f"w{n}", "--scheduler", cluster.scheduler_address)
                        into.append(_batch(logs, tmp / f"w{n}", "--scheduler",
                                           cluster.scheduler_address))
                        client.close()
            print(f"  run {rep + 1}: own {own[-1]:.2f} s, cold 1/2 workers {cold1[-1]:.2f}/"
                  f"{cold2[-1]:.2f} s, warm 1/2 {warm1[-1]:.2f}/{warm2[-1]:.2f} s, one process "
                  f"per log (2 at a time) {naive2[-1]:.2f} s, resume {resume[-1]:.2f} s",
                  flush=True)

        # the overhead again on many short logs, where the command's own time is small
        (tmp / "short").mkdir()
        short = _make_logs(tmp / "short", a.short, a.short_seconds / 60.0)
        s_own, s_warm = [], []
        for _ in range(a.repeat):        # own time first, with no cluster in this process
            s_own.append(sum(_timed(lambda p=p: _cli("process", p, "--method", "periodic",
                                                     "--out", tmp / "w.csv", "-q"))
                             for p in short))
        with LocalCluster(n_workers=1, threads_per_worker=1, processes=True, host="127.0.0.1",
                          dashboard_address=":0", silence_logs=logging.ERROR) as cluster:
            with Client(cluster):
                _batch(short, tmp / "s1", "--scheduler", cluster.scheduler_address)
                for _ in range(a.repeat):
                    s_warm.append(_batch(short, tmp / "s1", "--scheduler",
                                         cluster.scheduler_address))
        s_over = [(w - o) / len(short) * 1e3 for w, o in zip(s_warm, s_own, strict=True)]
        print(f"  {len(short)} logs of {a.short_seconds:g} s: own {_span(s_own)} s, warm batch, "
              f"1 worker {_span(s_warm)} s")

        n = a.logs
        over = [(w - o) / n * 1e3 for w, o in zip(warm1, own, strict=True)]
        warm_ratio = [w1 / w2 for w1, w2 in zip(warm1, warm2, strict=True)]
        cold_ratio = [c1 / c2 for c1, c2 in zip(cold1, cold2, strict=True)]
        print(f"\n| {n} logs × {a.minutes:g} min, process --method periodic | seconds |")
        print("|---|---|")
        print(f"| command's own time, warm, one process (sum over the logs) | {_span(own)} |")
        print(f"| one fresh process per log, 2 at a time | {_span(naive2)} |")
        print(f"| batch, 1 worker, cold (cluster start included) | {_span(cold1)} |")
        print(f"| batch, 2 workers, cold | {_span(cold2)} |")
        print(f"| batch, 1 worker, warm cluster | {_span(warm1)} |")
        print(f"| batch, 2 workers, warm cluster | {_span(warm2)} |")
        print(f"| --resume with every log done (8 content hashes) | {_span(resume)} |")
        print(f"\nspeed-up of 2 workers over 1: warm {_span(warm_ratio)}×, cold "
              f"{_span(cold_ratio)}× (target ≥ 1.6×: "
              f"{'met' if statistics.median(warm_ratio) >= 1.6 else 'NOT met'} warm, "
              f"{'met' if statistics.median(cold_ratio) >= 1.6 else 'not met'} cold)")
        print(f"overhead per log beyond the command's own time (warm, 1 worker): "
              f"{_span(over)} ms on the {a.minutes:g}-min logs, {_span(s_over)} ms on "
              f"{len(short)} logs of {a.short_seconds:g} s (target ≤ 50 ms: "
              f"{'met' if statistics.median(s_over) <= 50 else 'NOT met'} on the short logs, "
              f"{'met' if statistics.median(over) <= 50 else 'not met'} on the long ones)")
        print(f"load average at the end {os.getloadavg()[0]:.1f}")
        print("\nkernels per worker (first cold runs): log, worker, seconds, numba signatures "
              "compiled or loaded during the log")
        for k, recs in first_cold.items():
            print(f"  {k} worker(s):")
            for r in sorted(recs, key=lambda r: r["time"]):
                print(f"    {r['name']:<6} {r['worker']:<22} {r['seconds']:6.2f} s  "
                      f"{r.get('kernels', 0):3d}")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
