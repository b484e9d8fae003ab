"""How many threads a kernel that splits its work may use, one setting per process.

Some kernels split a record into independent parts (the backward runs of the delayed VRU);
their wrappers run the parts on this many threads (the kernels release the GIL), and the
numbers do not depend on it. Default: the cores this process may run on, at most
``MAX_THREADS``; ``INSCOMP_THREADS=N`` sets it, and :func:`limit_threads` (a batch worker is
one core: more cores are more workers).
"""

from __future__ import annotations

import os

#: The most threads by default (the parts are few: a delayed VRU's blocks of 120 s).
MAX_THREADS = 4
ENV_VAR = "INSCOMP_THREADS"
_limit: list[int] = []


def limit_threads(n: int) -> None:
    """At most ``n`` (>= 1) threads from now on, in this process."""
    _limit[:] = [max(1, int(n))]


def kernel_threads() -> int:
    """The threads a splitting kernel may use (>= 1)."""
    if _limit:
        return _limit[0]
    text = os.environ.get(ENV_VAR, "").strip()
    if text:
        try:
            return max(1, int(text))
        except ValueError:
            pass                            # not a number: the default
    try:
        cores = len(os.sched_getaffinity(0))
    except AttributeError:                  # pragma: no cover - not Linux
        cores = os.cpu_count() or 1
    return max(1, min(MAX_THREADS, cores))
