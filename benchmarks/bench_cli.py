"""The command line end to end against a bare pyarrow + numpy pass, in the same run.

Generates the records (a 24 h, 100 Hz, 3-axis Parquet file; a 2 M-row CSV and its .csv.gz;
a stationary record for the calibration), then runs, alternately and ``--repeat`` times,

* ``inscomp process FILE --method periodic --calibration cal.json --out OUT`` (same
  format as the input), and
* the baseline: a bare Python script that reads the file with pyarrow, integrates
  a -> v -> p by the trapezoid rule with numpy, and writes the same columns (``time, vx, px,
  vy, py, vz, pz``) in the same format with pyarrow.

Each command runs in a fresh interpreter under a small launcher that reports the wall time
of the child (interpreter start included) and its peak resident memory
(``getrusage(RUSAGE_CHILDREN).ru_maxrss``: the launcher has that one child). Printed: best
and median wall times, their ratio, peak RSS and the RSS per sample above the baseline's.
``--memory`` adds the 48 h Parquet (peak RSS against 24 h, and one comparison with the
baseline) and ``--days7`` (``--long``) a 7-day Parquet file (60 M rows). The CPU time
(user + sys of the child) is printed beside the wall time: on a shared machine it is the
steadier figure. Also printed: ``inscomp --help`` and a small file's ``process`` (kernels
cached).

    python benchmarks/bench_cli.py                  # 24 h Parquet, 2 M CSV, .csv.gz
    python benchmarks/bench_cli.py --memory --days7 # + 48 h and 7 days (RSS)
    python benchmarks/bench_cli.py --hours 2 --csv-rows 200000 --repeat 1   # quick

``--inspect`` runs ``inscomp inspect FILE --json`` on the Parquet and CSV records (and the
48 h one with ``--memory``): the chunked path large tables take against the whole-table path
small ones take (each forced, whatever the size), wall time and peak RSS, and whether the
two print the same findings.

Targets (issue 10): ratio <= 1.25 on Parquet and CSV; peak RSS <= 100 B/sample above the
baseline's at 24 h; 48 h peak <= 1.25 x the 24 h peak.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
from _launch import launch

FS = 100.0

BASELINE = r'''
import sys
import numpy as np
import pyarrow as pa
src, dst = sys.argv[1], sys.argv[2]
parquet = src.endswith(".parquet")
if parquet:
    import pyarrow.parquet as pq
    t = pq.read_table(src)
else:
    import pyarrow.csv as pacsv
    t = pacsv.read_csv(src)
time = t.column("time")
ts = time.to_numpy()
dt = float(np.median(np.diff(ts[:101])))
cols = {"time": time}
for c in ("x", "y", "z"):
    a = t.column("a" + c).to_numpy()
    v = np.empty_like(a)
    v[0] = 0.0
    np.cumsum((a[1:] + a[:-1]) * (0.5 * dt), out=v[1:])
    p = np.empty_like(v)
    p[0] = 0.0
    np.cumsum((v[1:] + v[:-1]) * (0.5 * dt), out=p[1:])
    cols["v" + c] = v
    cols["p" + c] = p
del t
out = pa.table(cols)
if parquet:
    # inscomp's writer settings (no dictionary for float columns), so that the ratio
    # measures inscomp's overhead and not a writer option
    pq.write_table(out, dst, use_dictionary=False)
else:
    import pyarrow.csv as pacsv
    opts = pacsv.WriteOptions(include_header=False, quoting_style="none")
    head = (",".join(cols) + "\n").encode()
    sink = pa.CompressedOutputStream(dst, "gzip") if dst.endswith(".gz") else pa.OSFile(dst, "wb")
    with sink:
        sink.write(head)
        pacsv.write_csv(out, sink, write_options=opts)
'''


def _signal(n0: int, n: int, rng) -> np.ndarray:
    """Samples n0 .. n0 + n of a wave-like motion: 0.2 Hz and its harmonic, a bias, noise."""
    t = (n0 + np.arange(n)) / FS
    f = np.empty((n, 3))
    for j in range(3):
        f[:, j] = (0.47 * np.sin(2 * np.pi * 0.2 * t + j) + 0.05 * np.sin(2 * np.pi * 0.4 * t)
                   + 0.13 + 0.02 * rng.standard_normal(n))
    return f


def write_parquet(path: Path, n: int, *, seed: int = 1, still: bool = False) -> None:
    import pyarrow as pa
    import pyarrow.parquet as pq

    rng = np.random.default_rng(seed)
    step = 1 << 22
    with pq.ParquetWriter(path, pa.schema([(c, pa.float64()) for c in
                                           ("time", "ax", "ay", "az")])) as w:
        for n0 in range(0, n, step):
            m = min(step, n - n0)
            f = (0.13 + 0.02 * rng.standard_normal((m, 3))) if still else _signal(n0, m, rng)
            t = (n0 + np.arange(m)) / FS
            w.write_table(pa.table({"time": t, "ax": f[:, 0], "ay": f[:, 1], "az": f[:, 2]}),
                          row_group_size=1 << 20)


def write_csv(path: Path, n: int, *, seed: int = 2) -> None:
    import pyarrow as pa
    import pyarrow.csv as pacsv

    rng = np.random.default_rng(seed)
    opts = pacsv.WriteOptions(include_header=False, quoting_style="none")
    sink = pa.CompressedOutputStream(str(path), "gzip") if path.name.endswith(".gz") \
        else pa.OSFile(str(path), "wb")
    with sink:
        sink.write(b"time,ax,ay,az\n")
        step = 1 << 20
        for n0 in range(0, n, step):
            m = min(step, n - n0)
            f = _signal(n0, m, rng)
            t = (n0 + np.arange(m)) / FS
            pacsv.write_csv(pa.table({"time": t, "ax": f[:, 0], "ay": f[:, 1], "az": f[:, 2]}),
                            sink, write_options=opts)


def inscomp_cmd(src: Path, dst: Path, cal: Path) -> list[str]:
    return [sys.executable, "-m", "inscomp.cli", "process", str(src), "--method", "periodic",
            "--calibration", str(cal), "--out", str(dst), "-q"]


def compare(name: str, src: Path, n: int, cal: Path, work: Path, repeat: int) -> dict:
    suffix = "".join(src.suffixes)
    dst_b, dst_i = work / f"base_out{suffix}", work / f"inscomp_out{suffix}"
    base, ins = [], []
    for _ in range(repeat):
        base.append(launch([sys.executable, "-c", BASELINE, str(src), str(dst_b)]))
        ins.append(launch(inscomp_cmd(src, dst_i, cal)))
    wb = [r["wall"] for r in base]
    wi = [r["wall"] for r in ins]
    cb = [r["cpu"] for r in base]
    ci = [r["cpu"] for r in ins]
    rb = max(r["rss"] for r in base)
    ri = max(r["rss"] for r in ins)
    res = {"name": name, "n": n, "base_best": min(wb), "base_median": statistics.median(wb),
           "inscomp_best": min(wi), "inscomp_median": statistics.median(wi),
           "ratio_best": min(wi) / min(wb),
           "ratio_median": statistics.median(i / b for i, b in zip(wi, wb, strict=True)),
           "cpu_base_best": min(cb), "cpu_inscomp_best": min(ci),
           "cpu_ratio_best": min(ci) / min(cb),
           "load": os.getloadavg()[0],
           "rss_base": rb, "rss_inscomp": ri, "rss_per_sample_above": (ri - rb) / n}
    print(f"  {name:<28} inscomp {res['inscomp_best']:6.2f} s (median "
          f"{res['inscomp_median']:6.2f})  baseline {res['base_best']:6.2f} s (median "
          f"{res['base_median']:6.2f})  ratio {res['ratio_best']:.3f} (pairs: median "
          f"{res['ratio_median']:.3f})", flush=True)
    print(f"  {'':<28} CPU (user + sys) inscomp {min(ci):6.2f} s, baseline {min(cb):6.2f} s: "
          f"ratio {min(ci) / min(cb):.3f}; load average {res['load']:.1f} on "
          f"{os.cpu_count()} CPUs", flush=True)
    print(f"  {'':<28} peak RSS inscomp {ri / 1e6:7.1f} MB, baseline {rb / 1e6:7.1f} MB: "
          f"{res['rss_per_sample_above']:+.1f} B/sample above the baseline", flush=True)
    return res


INSPECT = r'''
import sys
import inscomp.validate.inspect as I
from inscomp.cli import main

# every table read in chunks (as large ones are), or every one whole (as small ones are)
I.STREAM_BYTES = I.STREAM_ROWS = 0 if sys.argv.pop(1) == "chunked" else 1 << 62
main(sys.argv[1:])
'''


def inspect_runs(files: list[tuple[str, Path, int]]) -> list[dict]:
    """``inscomp inspect --json`` in chunks and whole: time, peak RSS, same findings."""
    out = []
    print("inscomp inspect --json, chunked (as large tables are read) against whole (as small "
          "ones are), each forced:", flush=True)
    for name, src, n in files:
        args = ["inspect", str(src), "--json", "-q"]
        chunked = launch([sys.executable, "-c", INSPECT, "chunked", *args])
        whole = launch([sys.executable, "-c", INSPECT, "whole", *args])
        same = chunked["out_sha256"] == whole["out_sha256"]
        print(f"  {name:<28} chunked {chunked['wall']:6.2f} s, {chunked['rss'] / 1e6:7.1f} MB; "
              f"whole {whole['wall']:6.2f} s, {whole['rss'] / 1e6:7.1f} MB; same findings: "
              f"{'yes' if same else 'NO'}", flush=True)
        out.append({"name": name, "n": n, "chunked_s": chunked["wall"],
                    "chunked_rss": chunked["rss"], "whole_s": whole["wall"],
                    "whole_rss": whole["rss"], "same": same})
    return out


def rss_only(name: str, src: Path, n: int, cal: Path, work: Path) -> dict:
    dst = work / f"inscomp_out{''.join(src.suffixes)}"
    r = launch(inscomp_cmd(src, dst, cal))
    print(f"  {name:<28} inscomp {r['wall']:6.2f} s, peak RSS {r['rss'] / 1e6:7.1f} MB "
          f"({r['rss'] / n:.1f} B/sample)", flush=True)
    dst.unlink()
    return {"name": name, "n": n, "wall": r["wall"], "rss": r["rss"]}


def main(argv=None) -> int:
    # the children start as from a user's install, whose bytecode is cached (pip compiles
    # it); this VM sets PYTHONDONTWRITEBYTECODE, which made every start compile
    # inscomp's modules from source (0.05-0.1 s of a small file's run)
    os.environ.pop("PYTHONDONTWRITEBYTECODE", None)
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--hours", type=float, default=24.0, help="Parquet record [h] (24)")
    ap.add_argument("--csv-rows", type=int, default=2_000_000, help="CSV rows (2 M)")
    ap.add_argument("--repeat", type=int, default=3, help="runs of each command (3)")
    ap.add_argument("--memory", action="store_true", help="also the 48 h Parquet (RSS)")
    ap.add_argument("--days7", "--long", action="store_true",
                    help="also a 7-day Parquet (RSS; slow)")
    ap.add_argument("--no-gz", action="store_true", help="skip the .csv.gz comparison")
    ap.add_argument("--inspect", action="store_true",
                    help="also inscomp inspect, chunked against whole")
    ap.add_argument("--only-inspect", action="store_true",
                    help="only inscomp inspect (with --memory: also at 48 h)")
    ap.add_argument("--workdir", type=Path, default=None, help="keep the files here")
    ap.add_argument("--json", type=Path, default=None, help="write the figures as JSON")
    args = ap.parse_args(argv)

    work = args.workdir or Path(tempfile.mkdtemp(prefix="inscomp-bench-cli-"))
    work.mkdir(parents=True, exist_ok=True)
    figures: dict = {"results": []}
    try:
        n24 = int(args.hours * 3600 * FS)
        files = {"still": (work / "still.parquet", 60_000),
                 "pq": (work / f"rec_{args.hours:g}h.parquet", n24),
                 "csv": (work / "rec.csv", args.csv_rows),
                 "gz": (work / "rec.csv.gz", args.csv_rows),
                 "small": (work / "small.csv", 6_000)}
        if args.memory:
            files["pq48"] = (work / f"rec_{2 * args.hours:g}h.parquet", 2 * n24)
        if args.days7:
            files["pq7d"] = (work / "rec_7d.parquet", int(7 * 86400 * FS))
        print(f"generating in {work} ...", flush=True)
        for key, (path, n) in files.items():
            if path.exists():
                continue
            if key == "still":
                write_parquet(path, n, seed=3, still=True)
            elif key in ("csv", "gz", "small"):
                if key == "gz" and args.no_gz:
                    continue
                write_csv(path, n)
            else:
                write_parquet(path, n)
        if args.only_inspect or args.inspect:
            runs = [(f"Parquet {args.hours:g} h", files["pq"][0], n24),
                    (f"CSV ({args.csv_rows / 1e6:g} M rows)", files["csv"][0], args.csv_rows)]
            if args.memory:
                runs.append((f"Parquet {2 * args.hours:g} h", files["pq48"][0], 2 * n24))
            figures["inspect"] = inspect_runs(runs)
            if args.only_inspect:
                if args.json:
                    args.json.write_text(json.dumps(figures, indent=1) + "\n")
                return 0
        cal = work / "cal.json"
        subprocess.run([sys.executable, "-m", "inscomp.cli", "calibrate",
                        str(files["still"][0]), "--out", str(cal), "-q"], check=True)
        # kernels compiled and cached before anything is timed
        small_out = work / "small_out.csv"
        launch(inscomp_cmd(files["small"][0], small_out, cal))
        help_t = min(launch([sys.executable, "-m", "inscomp.cli", "--help"])["wall"]
                     for _ in range(3))
        small_t = min(launch(inscomp_cmd(files["small"][0], small_out, cal))["wall"]
                      for _ in range(3))
        print(f"inscomp --help {help_t:.2f} s; process of a {files['small'][1]}-row CSV "
              f"{small_t:.2f} s (kernels cached)", flush=True)
        figures.update(help_s=help_t, small_process_s=small_t, cpus=os.cpu_count())
        print(f"process --method periodic with a calibration, {args.repeat} run(s) each, best "
              f"(median):", flush=True)
        figures["results"].append(compare(f"Parquet {args.hours:g} h ({n24 / 1e6:.2f} M rows)",
                                          files["pq"][0], n24, cal, work, args.repeat))
        figures["results"].append(compare(f"CSV ({args.csv_rows / 1e6:g} M rows)",
                                          files["csv"][0], args.csv_rows, cal, work,
                                          args.repeat))
        if not args.no_gz:
            figures["results"].append(compare(f"CSV.gz ({args.csv_rows / 1e6:g} M rows)",
                                              files["gz"][0], args.csv_rows, cal, work,
                                              args.repeat))
        if args.memory or args.days7:
            print("peak memory against the record's length:", flush=True)
            r24 = rss_only(f"Parquet {args.hours:g} h", files["pq"][0], n24, cal, work)
            figures["memory"] = [r24]
            if args.memory:
                figures["results"].append(compare(
                    f"Parquet {2 * args.hours:g} h ({2 * n24 / 1e6:.2f} M rows)",
                    files["pq48"][0], 2 * n24, cal, work, 1))
                r48 = rss_only(f"Parquet {2 * args.hours:g} h", files["pq48"][0], 2 * n24,
                               cal, work)
                figures["memory"].append(r48)
                print(f"  48 h / 24 h peak RSS: {r48['rss'] / r24['rss']:.3f}", flush=True)
            if args.days7:
                figures["memory"].append(rss_only("Parquet 7 days", files["pq7d"][0],
                                                  files["pq7d"][1], cal, work))
        if args.json:
            args.json.write_text(json.dumps(figures, indent=1) + "\n")
    finally:
        if args.workdir is None:
            shutil.rmtree(work, ignore_errors=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
