"""``inscomp waves`` over 24 h of a 20 Hz buoy log (72 windows of 20 min), end to end.

Generates the records once: ``sim.sea``'s buoy-jonswap at 20 Hz simulated for the whole 24 h
in one continuous record (1 728 000 rows, about 2.5 min; an hour repeated 24 times would put
a seam every hour, where the jump of the 6-DOF log threw ``inscomp motion`` off before its
fault test, and the windows read Hm0 16 m, Tp 33 s on a 2 m sea): the raw 6-DOF IMU log
(``imu.csv``, ``time, ax, ay, az, gx, gy, gz``), its truth as a ``MOTION.csv`` and the
same IMU log read as a level accelerometer (``--records DIR`` keeps them there for the next
run). Then runs, ``--repeat`` times, each in a fresh interpreter (start-up, reading,
motion, waves and writing ``WAVES.csv`` + ``SPEC.nc`` included):

* ``inscomp waves imu.csv``                    (6-DOF: ``inscomp motion`` delayed, then waves)
* ``inscomp waves motion.csv``                 (heave, surge, sway, yaw of a motion table)
* ``inscomp waves imu.csv --accel-cols z=az``  (accelerometer taken as level)
* the baseline: a bare script that reads ``imu.csv`` with pyarrow and runs one
  ``scipy.signal.welch`` per window on ``az`` (no cut-off, no parameters, no files).

and counts the windows each case's quality control flagged (``qc_flag`` 3 or 4 in its
``WAVES.csv``: 0 on a clean record).

``--accuracy`` instead measures the error of Hm0 and Tp against Hs on a consumer-MEMS and an
industrial-MEMS buoy (docs/waves.md): Hs 0.05-2 m at Tp 8 s, gamma 3.3, two windows each,
with each window's quality flag.

    python benchmarks/bench_waves.py               # the 24 h timings (about 5 min)
    python benchmarks/bench_waves.py --records /tmp/bw   # keep the records for next time
    python benchmarks/bench_waves.py --accuracy    # error against Hs (about 2 min)
    python benchmarks/bench_waves.py --memory --records /tmp/bw  # peak RSS, 1 and 4 days

``--memory`` measures the peak resident memory of each case (``getrusage`` of a launcher
whose one child is the command) on the 24 h records and on the same records repeated to
96 h (Parquet, time running on; the seams of the repeats only make ``motion`` report
faults), to show which cases grow with the record.

Target (issue 13): <= 5 s end to end for the 24 h log, including motion.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from _launch import launch

HERE = Path(__file__).resolve().parent

BASELINE = r"""
import sys, numpy as np, pyarrow.csv as pc
from scipy.signal import welch
t = pc.read_csv(sys.argv[1], convert_options=pc.ConvertOptions(include_columns=["time", "az"]))
az = t.column("az").to_numpy()
fs = 20.0; n = int(1200 * fs)
w = az[: (az.size // n) * n].reshape(-1, n)
f, S = welch(w, fs=fs, nperseg=4000, noverlap=3000, axis=-1)
print(S.shape)
"""


def _records(folder: Path, hours: int) -> dict:
    """The records of ``hours`` of one continuous simulation (no seams), written into
    ``folder`` unless a previous run left them there for the same length."""
    from inscomp.io import write_table
    from inscomp.sim import sea

    stamp = folder / "records.txt"
    want = f"buoy-jonswap seed 1, {hours} h at 20 Hz, continuous\n"
    if stamp.is_file() and stamp.read_text() == want and all(
            (folder / n).is_file() for n in ("imu.csv", "motion.csv")):
        (folder / "baseline.py").write_text(BASELINE)
        return {"rows": int(hours * 3600 * 20), "reused": True}
    cfg = folder / "day.toml"
    cfg.write_text(f"duration_s = {hours * 3600.0}\nimu_rate_hz = 20.0\n")
    sim = sea.simulate("buoy-jonswap", seed=1, config=cfg)
    imu = {"time": sim.time}
    for j, a in enumerate("xyz"):
        imu[f"a{a}"] = sim.f_b[:, j]
    for j, a in enumerate("xyz"):
        imu[f"g{a}"] = sim.omega_ib_b[:, j]
    write_table(folder / "imu.csv", imu)
    mot = {"time": sim.time}
    for k in ("roll_deg", "pitch_deg", "yaw_deg", "surge_m", "sway_m", "heave_m", "v_surge",
              "v_sway", "v_heave"):
        mot[k] = sim.truth[k]
    write_table(folder / "motion.csv", mot)
    (folder / "baseline.py").write_text(BASELINE)
    stamp.write_text(want)
    return {"rows": sim.time.size, "reused": False}


def _flagged(path: Path) -> tuple[int, int]:
    """Windows of a WAVES.csv flagged suspect or fail, and all its windows."""
    import csv

    with open(path, newline="", encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    return sum(r["qc_flag"] in ("3", "4") for r in rows), len(rows)


def _run(args) -> float:
    t0 = time.perf_counter()
    subprocess.run(args, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - t0


def timings(hours: int, repeat: int, records: Path | None) -> None:
    with tempfile.TemporaryDirectory(prefix="bench-waves-") as tmp:
        d = Path(tmp)
        rec = d if records is None else records
        rec.mkdir(parents=True, exist_ok=True)
        t0 = time.perf_counter()
        info = _records(rec, hours)
        print(f"records: {info['rows']} rows ({hours} h at 20 Hz, {hours * 3} windows, one "
              f"continuous simulation), "
              + ("reused" if info["reused"] else f"made in {time.perf_counter() - t0:.0f} s"))
        for name in ("imu.csv", "motion.csv", "baseline.py"):
            if rec != d:
                (d / name).unlink(missing_ok=True)
                (d / name).symlink_to(rec / name)
        exe = [sys.executable, "-m", "inscomp.cli"]
        cases = {
            "6-DOF log: motion (delayed) + waves": exe + ["waves", str(d / "imu.csv"), "--out",
                                                         str(d / "w1.csv"), "--spectra",
                                                         str(d / "s1.nc"), "-q"],
            "MOTION.csv (directional)": exe + ["waves", str(d / "motion.csv"), "--out",
                                               str(d / "w2.csv"), "--spectra",
                                               str(d / "s2.nc"), "-q"],
            "level accelerometer (az)": exe + ["waves", str(d / "imu.csv"), "--accel-cols",
                                               "z=az", "--out", str(d / "w3.csv"), "--spectra",
                                               str(d / "s3.nc"), "-q"],
            "baseline: pyarrow read + scipy welch": [sys.executable, str(d / "baseline.py"),
                                                     str(d / "imu.csv")],
        }
        _run(exe + ["waves", str(d / "motion.csv"), "-q"])          # warm numba caches
        _run(exe + ["waves", str(d / "imu.csv"), "-q"])
        times = {k: [] for k in cases}
        for _ in range(repeat):
            for k, cmd in cases.items():
                times[k].append(_run(cmd))
        base = min(times["baseline: pyarrow read + scipy welch"])
        print(f"{'case':<40} {'best [s]':>9} {'median [s]':>11} {'x baseline':>11}")
        for k, v in times.items():
            print(f"{k:<40} {min(v):9.2f} {statistics.median(v):11.2f} {min(v) / base:11.2f}")
        flagged = {k: _flagged(d / f"w{i}.csv") for i, k in enumerate(list(cases)[:3], 1)}
        print("windows flagged by quality control (qc_flag 3 or 4): " + "; ".join(
            f"{k} {b} of {n}" for k, (b, n) in flagged.items()))
        # where the time goes, in process (the 6-DOF case)
        from inscomp.cli.motion import read_motion_imu
        from inscomp.motion import MotionOptions, motion
        from inscomp.waves import WaveOptions, sea_state, write_spectra

        t0 = time.perf_counter()
        t, _, f_b, w_b, _, dt = read_motion_imu(d / "imu.csv")
        t1 = time.perf_counter()
        res = motion(f_b, w_b, dt, MotionOptions(mode="delayed"))
        t2 = time.perf_counter()
        hz = np.column_stack([res.surge, res.sway])
        r = sea_state(t, res.heave, horizontal=hz, direction_reference="vessel",
                      options=WaveOptions())
        t3 = time.perf_counter()
        write_spectra(d / "s4.nc", r)
        t4 = time.perf_counter()
        print(f"in process: read {t1 - t0:.2f} s, motion {t2 - t1:.2f} s, sea_state "
              f"{t3 - t2:.2f} s ({r.n_windows} windows, {int((r.qc_flag >= 3).sum())} "
              f"flagged), SPEC.nc {t4 - t3:.2f} s")


def _peak_mb(cmd) -> float:
    """Peak RSS of ``cmd`` [MB] (:func:`_launch.launch`)."""
    return launch(cmd)["rss"] / 1e6


def _repeated(src: Path, dst: Path, times: int) -> int:
    """``src`` (CSV) repeated ``times`` times as Parquet, the time running on; its rows."""
    import pyarrow as pa
    import pyarrow.csv as pc
    import pyarrow.parquet as pq

    tab = pc.read_csv(src)
    t = tab.column("time").to_numpy()
    span = float(t[-1] - t[0]) + float(t[1] - t[0])
    with pq.ParquetWriter(dst, tab.schema) as w:
        for k in range(times):
            cols = {c: tab.column(c).to_numpy() for c in tab.column_names}
            cols["time"] = t + k * span
            w.write_table(pa.table(cols, schema=tab.schema))
    return tab.num_rows * times


def memory(records: Path | None) -> None:
    with tempfile.TemporaryDirectory(prefix="bench-waves-mem-") as tmp:
        d = Path(tmp)
        rec = d if records is None else records
        rec.mkdir(parents=True, exist_ok=True)
        info = _records(rec, 24)
        exe = [sys.executable, "-m", "inscomp.cli"]
        rows = {}
        for days in (1, 4):
            for name in ("imu", "motion"):
                rows[days] = _repeated(rec / f"{name}.csv", d / f"{name}_{days}d.parquet",
                                       days)
        _peak_mb(exe + ["waves", str(d / "motion_1d.parquet"), "-q"])   # warm numba caches
        print(f"records: the 24 h simulation ({info['rows']} rows at 20 Hz) as Parquet, and "
              f"repeated 4 times ({rows[4]} rows)")
        print(f"{'case':<40} {'24 h [MB]':>10} {'96 h [MB]':>10} {'96 h / 24 h':>12}")
        for label, name, extra in (
                ("6-DOF log: motion (delayed) + waves", "imu", []),
                ("MOTION.csv (directional)", "motion", []),
                ("level accelerometer (az)", "imu", ["--accel-cols", "z=az"])):
            peaks = []
            for days in (1, 4):
                out = d / f"w_{name}_{days}.csv"
                out.unlink(missing_ok=True)
                peaks.append(_peak_mb(exe + ["waves", str(d / f"{name}_{days}d.parquet"),
                                             *extra, "--out", str(out), "-q"]))
            print(f"{label:<40} {peaks[0]:10.0f} {peaks[1]:10.0f} {peaks[1] / peaks[0]:12.2f}")


def accuracy() -> None:
    sys.path.insert(0, str(HERE.parent / "tests"))
    from inscomp.waves import sea_state
    from inscomp_testing.seas import make_buoy_record, realised_window

    print(f"{'profile':<16} {'Hs [m]':>7} {'Hm0 err [%]':>12} {'Tp err [%]':>11} "
          f"{'f_low [Hz]':>10} {'noise Hm0 [m]':>13}  QC")
    for profile in ("consumer-mems", "industrial-mems"):
        for i, hs in enumerate((0.05, 0.1, 0.2, 0.3, 0.5, 1.0, 2.0)):
            rec = make_buoy_record(hs=hs, tp=8.0, gamma=3.3, seed=100 + i, profile=profile,
                                   n_components=512)
            r = sea_state(rec["time"], rec["a_up"], quantity="acceleration")
            n = r.heave_m.shape[1]
            for k in range(r.n_windows):
                hm0, _ = realised_window(rec["truth"]["heave_m"][k * n:(k + 1) * n], 10.0,
                                         r.options.band_hz)
                print(f"{profile:<16} {hs:7.2f} {100 * (r.hm0_m[k] / hm0 - 1):12.1f} "
                      f"{100 * (r.tp_s[k] / 8.0 - 1):11.1f} {r.f_low_hz[k]:10.3f} "
                      f"{r.noise_hm0_m[k]:13.4f}  {r.qc_flag[k]} "
                      f"{','.join(r.qc_tests[k])}")


def main() -> None:
    # the children start as from a user's install, whose bytecode is cached (pip compiles
    # it); this VM sets PYTHONDONTWRITEBYTECODE, which made every start compile
    # inscomp's modules from source (0.05-0.1 s of a small file's run)
    os.environ.pop("PYTHONDONTWRITEBYTECODE", None)
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--hours", type=int, default=24)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--accuracy", action="store_true")
    ap.add_argument("--memory", action="store_true", help="peak RSS at 24 h and 96 h")
    ap.add_argument("--records", type=Path, default=None,
                    help="folder to keep the simulated records in (reused when there)")
    a = ap.parse_args()
    if a.accuracy:
        accuracy()
    elif a.memory:
        memory(a.records)
    else:
        timings(a.hours, a.repeat, a.records)


if __name__ == "__main__":
    main()
