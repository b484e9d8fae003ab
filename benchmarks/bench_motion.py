"""Throughput of inscomp motion against vqf's batch mode, in the same process, one core.

    python benchmarks/bench_motion.py [--quick]

1. Orientation: inscomp's VRU kernel (:func:`inscomp.motion.run_vru`, 23-state error-state
   filter, updates at 4 Hz) against vqf's ``VQF.updateBatch`` (6D) and ``offlineVQF`` on the
   same samples: a simulated vessel at 50 Hz, tiled to ``N`` samples.
2. The whole ``motion()`` (arrays in, every output column out), realtime and delayed.
3. ``inscomp motion`` end to end (read the log, validate, motion, write MOTION), in a fresh
   interpreter, against reading and writing the same tables alone: a 1 M-row CSV, and a day
   of a 50 Hz log (4.32 M rows) as Parquet. About 0.9 s of each run is the interpreter's,
   numba's and the CLI's fixed start-up, so the short CSV's figure is bound by it.

Each figure is the best of ``--repeat`` runs after a warm-up (the JIT compiled once). The
ratios to vqf are the robust figures on a shared machine. No timing is asserted in the tests.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

#: CPU seconds of the best run of each in-process figure, by name (beside the wall clock:
#: on a shared machine the wall clock counts the other processes' time too)
CPU: dict = {}


def best(fn, repeat: int, name: str | None = None) -> float:
    ts, cs = [], []
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        fn()
        ts.append(time.perf_counter() - t0)
        cs.append(time.process_time() - c0)
    if name:
        CPU[name] = min(cs)
    return min(ts)


#: rows of a day of a 50 Hz log, the Parquet end-to-end figure
DAY_ROWS = 86_400 * 50


def end_to_end(d: Path, fmt: str, m: int, f, w, dt: float, repeat: int) -> list:
    """``inscomp motion`` on an ``m``-row table of ``fmt`` (the vessel record tiled), and the
    bare read and write of the same tables, each in a fresh interpreter: two figure rows."""
    from inscomp.io import write_table

    reps = -(-m // f.shape[0])
    fm, wm = np.tile(f, (reps, 1))[:m], np.tile(w, (reps, 1))[:m]
    imu, out = d / f"imu.{fmt}", d / f"m.{fmt}"
    write_table(imu, {"time": np.arange(m) * dt, "ax": fm[:, 0], "ay": fm[:, 1],
                      "az": fm[:, 2], "gx": wm[:, 0], "gy": wm[:, 1], "gz": wm[:, 2]})
    del fm, wm
    cmd = [sys.executable, "-m", "inscomp.cli", "motion", "--imu", str(imu), "--out", str(out),
           "-q"]
    subprocess.run(cmd, check=True)                                       # warm caches
    t_cli = best(lambda: subprocess.run(cmd, check=True), max(1, repeat - 1))
    io_code = "\n".join([
        "from inscomp.io import read_table, write_table",
        f"t = read_table({str(imu)!r})",
        "cols = {c: t[c].to_numpy() for c in t.columns}",
        "cols.update({c + '2': cols[c] for c in ('ax', 'ay', 'az')})   # 10 columns out",
        f"write_table({str(d / ('copy.' + fmt))!r}, cols)"])
    t_io = best(lambda: subprocess.run([sys.executable, "-c", io_code], check=True),
                max(1, repeat - 1))
    for p in (imu, out, d / f"copy.{fmt}"):
        p.unlink(missing_ok=True)
    kind = "CSV" if fmt == "csv" else "Parquet"
    return [(f"inscomp motion end to end ({kind} in and out, {m / 1e6:.2f} M rows)", m / t_cli),
            ("  of which reading and writing the tables alone", m / t_io)]


def main(argv=None):
    # the children start as from a user's install, whose bytecode is cached (pip compiles
    # it); this VM sets PYTHONDONTWRITEBYTECODE, which made every start compile
    # inscomp's modules from source (0.05-0.1 s of a small file's run)
    os.environ.pop("PYTHONDONTWRITEBYTECODE", None)
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="0.5 M samples instead of 2 M")
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args(argv)
    from vqf import VQF, offlineVQF

    from inscomp.motion import MotionOptions, motion, run_vru, vru_settings
    from inscomp.motion.orientation import frd_to_flu
    from inscomp.sim import sea

    n = 500_000 if args.quick else 2_000_000
    load0 = f"{os.getloadavg()[0]:.2f}"
    sim = sea.simulate_sea(sea.SeaState(hs_m=2.5, tp_s=9.0), sea.Vessel(), duration_s=400.0,
                           rate_hz=50.0, profile="industrial-mems", rng=np.random.default_rng(0))
    reps = -(-n // sim.time.size)
    f = np.ascontiguousarray(np.tile(sim.f_b, (reps, 1))[:n])
    w = np.ascontiguousarray(np.tile(sim.omega_ib_b, (reps, 1))[:n])
    dt = 0.02
    st = vru_settings()
    run_vru(f[:1000], w[:1000], dt, st)                                   # compile
    acc, gyr = frd_to_flu(f), frd_to_flu(w)
    rows = []

    t_vru = best(lambda: run_vru(f, w, dt, st), args.repeat, "orientation: inscomp VRU kernel")
    t_vqf = best(lambda: VQF(dt).updateBatch(gyr, acc), args.repeat,
                 "orientation: vqf VQF.updateBatch (6D)")
    t_off = best(lambda: offlineVQF(gyr, acc, None, dt), max(1, args.repeat - 1),
                 "orientation: vqf offlineVQF (6D)")
    rows.append(("orientation: inscomp VRU kernel", n / t_vru))
    rows.append(("orientation: vqf VQF.updateBatch (6D)", n / t_vqf))
    rows.append(("orientation: vqf offlineVQF (6D)", n / t_off))
    t_rt = best(lambda: motion(f, w, dt), args.repeat, "motion(), realtime")
    t_dl = best(lambda: motion(f, w, dt, MotionOptions(mode="delayed")), max(1, args.repeat - 1),
                "motion(), delayed")
    rows.append(("motion(), realtime", n / t_rt))
    rows.append(("motion(), delayed", n / t_dl))
    # end to end through the command line, in a fresh interpreter: a 1 M-row CSV, and a day
    # of a 50 Hz log (4.32 M rows) as Parquet, each against reading and writing the same
    # tables alone (10 columns out)
    with tempfile.TemporaryDirectory() as d:
        for fmt, m in (("csv", min(n, 1_000_000)), ("parquet", DAY_ROWS)):
            rows.extend(end_to_end(Path(d), fmt, m, f, w, dt, args.repeat))
    print(f"{n} samples ({reps} x a {sim.time.size}-sample vessel record at 50 Hz), best of "
          f"{args.repeat}\n")
    print(f"load average before / after: {load0} / {os.getloadavg()[0]:.2f} on "
          f"{os.cpu_count()} cores\n")
    print("| what | samples/s (wall clock) | samples/s (CPU time) |")
    print("|---|---|---|")
    for name, r in rows:
        cpu = f"{n / CPU[name] / 1e6:.2f} M/s" if name in CPU else ""
        print(f"| {name} | {r / 1e6:.2f} M/s | {cpu} |")
    print(f"\nVRU / VQF batch: {t_vqf / t_vru:.2f}x; motion() realtime / VQF batch: "
          f"{t_vqf / t_rt:.2f}x")


if __name__ == "__main__":
    main()
