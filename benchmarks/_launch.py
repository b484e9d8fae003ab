"""One command in a fresh interpreter, measured: the launcher the benchmarks share.

:func:`launch` runs ``cmd`` under a small launcher process that has that one child, and
reports the child's wall time (interpreter start included), its CPU time (user + sys), its
peak resident memory (``getrusage(RUSAGE_CHILDREN).ru_maxrss``), its exit code, the SHA-256
and the last 4 000 characters of its stdout, and the last 2 000 of its stderr.

The benchmarks import it as a sibling module (they run as ``python benchmarks/NAME.py``).
"""

from __future__ import annotations

import json
import subprocess
import sys

__all__ = ["LAUNCH", "launch"]

LAUNCH = r'''
import hashlib, json, resource, subprocess, sys, time
t0 = time.perf_counter()
r = subprocess.run(sys.argv[1:], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
wall = time.perf_counter() - t0
use = resource.getrusage(resource.RUSAGE_CHILDREN)
print(json.dumps({"wall": wall, "cpu": use.ru_utime + use.ru_stime,
                  "rss": use.ru_maxrss * 1024, "rc": r.returncode,
                  "out_sha256": hashlib.sha256(r.stdout).hexdigest(),
                  "out": r.stdout.decode(errors="replace")[-4000:],
                  "err": r.stderr.decode(errors="replace")[-2000:]}))
'''


def launch(cmd: list[str], *, what: str | None = None) -> dict:
    """Run ``cmd`` under the launcher; its figures (see the module docstring). A non-zero exit
    of the command ends the benchmark, with its stderr."""
    out = subprocess.run([sys.executable, "-c", LAUNCH, *map(str, cmd)], capture_output=True,
                         text=True, check=True)
    res = json.loads(out.stdout)
    if res["rc"] != 0:
        raise SystemExit(f"{what or ' '.join(map(str, cmd))} failed ({res['rc']}):\n"
                         f"{res['err']}")
    return res
