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
4. ``--memory``: peak RSS and time of ``inscomp motion --mode delayed`` on a 50 Hz Parquet
   log of 24 h and 48 h (``--long``: and 7 days), through the file in chunks with its record
   in temporary files, against the whole-record path (forced) at 24 h and 48 h; one fresh
   interpreter per run, its peak RSS from ``getrusage(RUSAGE_CHILDREN)`` in a launcher.
   ``--report``: each run with ``--report DIR`` too (``--mode`` picks realtime or delayed).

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
from _launch import launch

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


#: ``inscomp motion`` with the chunked path refused: the whole-record path, for the memory
#: figures' reference
WHOLE = r'''
import sys
import inscomp.cli.motion as m
from inscomp.io import WholeFileNeeded
def refuse(*a, **k):
    raise WholeFileNeeded("benchmark: the whole-record path")
m._motion_chunked = refuse
from inscomp.cli.app import main
main(sys.argv[1:])
'''


def write_vessel_parquet(path: Path, m: int, f, w, dt: float) -> None:
    """``m`` rows of the vessel record (``f``, ``w``) tiled, as a Parquet IMU table written
    in pieces (row groups of 2^20 rows)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    names = ("time", "ax", "ay", "az", "gx", "gy", "gz")
    k = f.shape[0]
    with pq.ParquetWriter(path, pa.schema([(c, pa.float64()) for c in names])) as wr:
        for r in range(0, m, 1 << 22):
            idx = np.arange(r, min(m, r + (1 << 22)))
            cols = [idx * dt, *(f[idx % k, j] for j in range(3)),
                    *(w[idx % k, j] for j in range(3))]
            wr.write_table(pa.table(dict(zip(names, cols, strict=True))),
                           row_group_size=1 << 20)


def memory(d: Path, f, w, dt: float, long: bool, *, mode: str = "delayed",
           report: bool = False) -> list:
    """Peak RSS and time of ``inscomp motion --mode MODE`` (with ``--report``), chunked and
    whole-record."""
    import shutil

    rows = []
    days = (1, 2, 7) if long else (1, 2)
    for days_ in days:
        m = days_ * DAY_ROWS
        imu, out = d / f"imu{days_}.parquet", d / "out.parquet"
        write_vessel_parquet(imu, m, f, w, dt)
        for path in ("chunked", "whole") if days_ <= 2 else ("chunked",):
            out.unlink(missing_ok=True)
            shutil.rmtree(d / "rep", ignore_errors=True)
            cli = ["motion", "--imu", str(imu), "--out", str(out), "--mode", mode, "-q"] + \
                (["--report", str(d / "rep")] if report else [])
            cmd = ([sys.executable, "-m", "inscomp.cli", *cli] if path == "chunked"
                   else [sys.executable, "-c", WHOLE, *cli])
            r = launch(cmd, what="inscomp motion")
            rows.append((f"{days_ * 24} h ({m / 1e6:.2f} M rows)", path, r["wall"], r["cpu"],
                         r["rss"]))
        imu.unlink()
        out.unlink(missing_ok=True)
    return rows


def main(argv=None):
    # the children start as from a user's install, whose bytecode is cached (pip compiles
    # it); this VM sets PYTHONDONTWRITEBYTECODE, which made every start compile
    # inscomp's modules from source (0.05-0.1 s of a small file's run)
    os.environ.pop("PYTHONDONTWRITEBYTECODE", None)
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="0.5 M samples instead of 2 M")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--memory", action="store_true",
                    help="only the peak RSS of motion --mode delayed at 24 h and 48 h")
    ap.add_argument("--long", action="store_true", help="with --memory: and 7 days")
    ap.add_argument("--report", action="store_true", help="with --memory: with --report DIR")
    ap.add_argument("--mode", choices=("realtime", "delayed"), default="delayed",
                    help="with --memory: the mode (default delayed)")
    args = ap.parse_args(argv)
    from vqf import VQF, offlineVQF

    from inscomp.motion import MotionOptions, motion, run_vru, vru_settings
    from inscomp.motion.orientation import frd_to_flu
    from inscomp.sim import sea

    n = 500_000 if args.quick else 2_000_000
    load0 = f"{os.getloadavg()[0]:.2f}"
    sim = sea.simulate_sea(sea.SeaState(hs_m=2.5, tp_s=9.0), sea.Vessel(), duration_s=400.0,
                           rate_hz=50.0, profile="industrial-mems", rng=np.random.default_rng(0),
                           magnetometer=True)
    reps = -(-n // sim.time.size)
    f = np.ascontiguousarray(np.tile(sim.f_b, (reps, 1))[:n])
    w = np.ascontiguousarray(np.tile(sim.omega_ib_b, (reps, 1))[:n])
    mag = np.ascontiguousarray(np.tile(sim.mag_b, (reps, 1))[:n])
    dt = 0.02
    st = vru_settings()
    run_vru(f[:1000], w[:1000], dt, st)                                   # compile
    if args.memory:
        with tempfile.TemporaryDirectory() as d:
            mem = memory(Path(d), sim.f_b, sim.omega_ib_b, dt, args.long, mode=args.mode,
                         report=args.report)
        print(f"inscomp motion --mode {args.mode}{' --report' if args.report else ''}, 50 Hz "
              f"Parquet (6 columns + time); load average before / after: {load0} / "
              f"{os.getloadavg()[0]:.2f} on {os.cpu_count()} cores\n")
        print("| record | path | wall clock | CPU time | peak RSS |")
        print("|---|---|---|---|---|")
        for rec, path, wall, cpu, rss in mem:
            print(f"| {rec} | {path} | {wall:.1f} s | {cpu:.1f} s | {rss / 2**20:.0f} MB |")
        return
    acc, gyr, mg = frd_to_flu(f), frd_to_flu(w), frd_to_flu(mag)
    rows = []

    t_vru = best(lambda: run_vru(f, w, dt, st), args.repeat, "orientation: inscomp VRU kernel")
    t_vqf = best(lambda: VQF(dt).updateBatch(gyr, acc), args.repeat,
                 "orientation: vqf VQF.updateBatch (6D)")
    t_off = best(lambda: offlineVQF(gyr, acc, None, dt), max(1, args.repeat - 1),
                 "orientation: vqf offlineVQF (6D)")
    rows.append(("orientation: inscomp VRU kernel", n / t_vru))
    rows.append(("orientation: vqf VQF.updateBatch (6D)", n / t_vqf))
    rows.append(("orientation: vqf offlineVQF (6D)", n / t_off))
    # with a magnetometer: the VRU's heading from the field (mag_heading) after the VRU,
    # against vqf's 9D filter
    from inscomp.motion.pipeline import mag_heading

    mag_heading(np.tile([1.0, 0.0, 0.0, 0.0], (100, 1)), mag[:100], dt, st.mag_tau_s)  # compile
    t_mag = best(lambda: mag_heading(run_vru(f, w, dt, st).q_nb, mag, dt, st.mag_tau_s),
                 args.repeat, "orientation: inscomp VRU + magnetometer heading")
    t_vqf9 = best(lambda: VQF(dt).updateBatch(gyr, acc, mg), args.repeat,
                  "orientation: vqf VQF.updateBatch (9D)")
    rows.append(("orientation: inscomp VRU + magnetometer heading", n / t_mag))
    rows.append(("orientation: vqf VQF.updateBatch (9D)", n / t_vqf9))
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
