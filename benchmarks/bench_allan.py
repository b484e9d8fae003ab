"""``inscomp allan`` on long records at rest: peak memory and time, and the Allan deviation's
kernel against ``allantools.oadev``.

Generates 6-channel records at rest at 100 Hz (accelerometers with gravity on z, gyros;
white noise on slow random-walk biases) as Parquet, of ``--hours`` each (default 2 and 8),
then per record, in a fresh interpreter under a small launcher that reports the wall time
of the child (interpreter start included), its CPU time and its peak resident memory
(``getrusage(RUSAGE_CHILDREN).ru_maxrss``: the launcher has that one child):

* ``inscomp allan FILE --gyro-cols gx,gy,gz`` (text output: the rest test runs too) -- the
  file in chunks, the samples in a temporary file;
* the same command on its whole-record path (``_allan_chunked`` refused: ``read_input``,
  the record in memory, the same kernels);
* a bare script: pyarrow reads the six columns, ``allantools.oadev`` per channel at the same
  averaging times (what ``inscomp allan`` ran before it had its own kernel);
* the chunked reader alone (:class:`~inscomp.validate.ValidatedChunks` iterated, nothing
  done with the chunks): the part of the chunked run's peak that is the reader's.

Then, in this process, on one record in memory (``--kernel-hours``, default 8):
:func:`inscomp.sensors.allan.allan`'s deviations (``_deviations``: the three passes over the
record, all octaves) against ``allantools.oadev`` of each channel, best of ``--repeat``
runs: samples per second (one sample is one value of one channel), the ratio, and the
largest relative difference of the deviations.

    python benchmarks/bench_allan.py                        # 2 h and 8 h (about 2 min)
    python benchmarks/bench_allan.py --hours 2 8 24         # + 24 h (about 5 min)
    python benchmarks/bench_allan.py --hours 1 --kernel-hours 1 --repeat 1   # quick
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from _launch import launch

FS = 100.0  # Hz
COLS = ("time", "ax", "ay", "az", "gx", "gy", "gz")

WHOLE = r'''
import sys
from unittest import mock
import inscomp.cli.sensors as S
from inscomp.cli import main
from inscomp.io.chunked import WholeFileNeeded

def refuse(*a, **k):
    raise WholeFileNeeded("bench: the whole-record path")

with mock.patch.object(S, "_allan_chunked", refuse):
    main(sys.argv[1:])
'''

BARE = r'''
import sys
import allantools
import numpy as np
import pyarrow.parquet as pq

tab = pq.read_table(sys.argv[1])
t = tab.column("time").to_numpy()
fs = 1.0 / float(np.median(np.diff(t[:1000])))
n = tab.num_rows
m = 2.0 ** np.arange(0, int(np.log2(n / 16)) + 1)
for name in ("ax", "ay", "az", "gx", "gy", "gz"):
    x = tab.column(name).to_numpy()
    _, ad, _, _ = allantools.oadev(x - x.mean(), rate=fs, data_type="freq", taus=m / fs)
    print(name, ad.min())
'''


READ = r'''
import sys
from inscomp.validate.chunked import ValidatedChunks

n = 0
for chunk in ValidatedChunks(sys.argv[1], read=dict(gyro_cols=["gx", "gy", "gz"])):
    n += chunk.n
print(n)
'''


def rest_samples(n0: int, n: int, rng) -> np.ndarray:
    """Samples n0 .. n0 + n of the record at rest ``(n, 6)``: accelerometers [m/s^2] (FRD,
    gravity -9.81 on z), gyros [rad/s]."""
    x = np.empty((n, 6))
    for j in range(3):
        x[:, j] = (-9.80665 if j == 2 else 0.02 * j) + 1e-3 * rng.standard_normal(n)
        x[:, 3 + j] = 2e-4 + 1e-4 * rng.standard_normal(n)
    return x


def write_record(path: Path, n: int, seed: int = 1) -> None:
    import pyarrow as pa
    import pyarrow.parquet as pq

    rng = np.random.default_rng(seed)
    step = 1 << 20
    bias = np.zeros(6)
    with pq.ParquetWriter(path, pa.schema([(c, pa.float64()) for c in COLS])) as w:
        for n0 in range(0, n, step):
            m = min(step, n - n0)
            x = rest_samples(n0, m, rng)
            walk = np.cumsum(rng.standard_normal((m, 6)) * np.array([1e-6] * 3 + [1e-7] * 3),
                             axis=0) + bias
            bias = walk[-1].copy()
            x += walk
            cols = {"time": (n0 + np.arange(m)) / FS}
            cols.update({c: x[:, j] for j, c in enumerate(COLS[1:])})
            w.write_table(pa.table(cols), row_group_size=1 << 20)


def commands(src: Path) -> dict:
    args = ["allan", str(src), "--gyro-cols", "gx,gy,gz"]
    return {"inscomp allan (chunks)": [sys.executable, "-m", "inscomp.cli", *args],
            "inscomp allan (whole record)": [sys.executable, "-c", WHOLE, *args],
            "bare allantools script": [sys.executable, "-c", BARE, str(src)],
            "the chunked reader alone": [sys.executable, "-c", READ, str(src)]}


def cli_runs(hours: list[float], work: Path, repeat: int) -> None:
    print("| record | command | best wall (CPU) | peak RSS |")
    print("|---|---|---|---|")
    outputs = {}
    for h in hours:
        n = int(round(h * 3600 * FS))
        src = work / f"rest_{h:g}h.parquet"
        write_record(src, n)
        for name, cmd in commands(src).items():
            runs = [launch(cmd) for _ in range(repeat)]
            best = min(runs, key=lambda r: r["wall"])
            rss = max(r["rss"] for r in runs)
            print(f"| {h:g} h, {n / 1e6:.2f} M rows x 6 | {name} | {best['wall']:.2f} s "
                  f"({best['cpu']:.2f} s) | {rss / 1e6:.0f} MB |", flush=True)
            if name.startswith("inscomp"):
                outputs.setdefault(h, set()).add(best["out"])
        src.unlink()
    for h, outs in outputs.items():
        print(f"{h:g} h: the chunked and whole-record outputs are "
              f"{'the same' if len(outs) == 1 else 'DIFFERENT'}")


def kernel_speed(hours: float, repeat: int) -> None:
    import allantools

    from inscomp.sensors.allan import _deviations, octave_factors

    n = int(round(hours * 3600 * FS))
    x = rest_samples(0, n, np.random.default_rng(2))
    x += np.cumsum(np.random.default_rng(3).standard_normal((n, 6)) * 1e-6, axis=0)
    m = octave_factors(n)

    def ours():
        P = np.empty((n + 1, 6))
        P[0] = 0.0
        P[1:] = x
        return _deviations(P)

    def theirs():
        return np.stack([allantools.oadev(x[:, j], rate=FS, data_type="freq",
                                          taus=m / FS)[1] for j in range(6)], axis=1)

    ours()                                          # the kernels loaded (cached)
    t_ours, t_theirs = [], []
    for _ in range(repeat):
        t0 = time.perf_counter()
        a = ours()
        t_ours.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        b = theirs()
        t_theirs.append(time.perf_counter() - t0)
    rel = float(np.max(np.abs(a / b - 1.0)))
    vals = n * 6
    print(f"\nkernel, {hours:g} h at 100 Hz x 6 channels ({vals / 1e6:.1f} M values, "
          f"{m.size} octaves), best of {repeat}:")
    print(f"  inscomp _deviations   {min(t_ours):7.3f} s  {vals / min(t_ours) / 1e6:6.1f} M/s")
    print(f"  allantools.oadev x 6  {min(t_theirs):7.3f} s  "
          f"{vals / min(t_theirs) / 1e6:6.1f} M/s")
    print(f"  ratio {min(t_theirs) / min(t_ours):.1f}x; largest relative difference "
          f"{rel:.1e}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--hours", type=float, nargs="+", default=[2.0, 8.0])
    ap.add_argument("--kernel-hours", type=float, default=8.0)
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--no-cli", action="store_true", help="only the kernel's speed")
    a = ap.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="bench-allan-") as d:
        if not a.no_cli:
            cli_runs(a.hours, Path(d), a.repeat)
    kernel_speed(a.kernel_hours, a.repeat)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
