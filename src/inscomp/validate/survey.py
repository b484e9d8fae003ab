"""What ``inscomp inspect`` counts in a table, gathered over its chunks in bounded memory.

:mod:`inscomp.validate.inspect` reads a small table whole; a large one it reads in chunks,
several times over (:func:`inscomp.validate.inspect._inspect_table_chunked`), with these
pieces carrying what each pass needs to the next:

- :class:`ColumnStats`: per number column, the counts, the extremes and the share of
  increasing steps (which column is time);
- :class:`TimeSpill`: the time column in a temporary file (8 bytes a row), from which the
  exact median step, the time-base counts of :func:`inscomp.validate.summarize_time` and
  the times at given rows come without reading the table again;
- :class:`ClipStream`: the plateaus at a column's extremes (possible clipping);
- :class:`SpreadWindows`: the statistics of windows spread over the record, which find the
  accelerometer of a file without a header.

Each gives what the whole-table computation gives, to the bit; the tests compare them.
"""

from __future__ import annotations

import numpy as np

from inscomp._spill import TempRows, median_of_blocks, release_rows
from inscomp.validate.timebase import TimeSummary

__all__ = ["ColumnStats", "TimeSpill", "ClipStream", "SpreadWindows"]

#: Rows of a temporary file read at a time.
_ROWS = 1 << 20
#: At most this many values are taken into memory for a median (else it is selected by bits).
_IN_MEMORY = 1 << 22


class ColumnStats:
    """Counts of one number column over its chunks: rows, finite values, their extremes,
    and the steps between consecutive finite values that increase."""

    def __init__(self):
        self.n = 0
        self.finite = 0
        self.lo = np.inf
        self.hi = -np.inf
        self.steps = 0
        self.rising = 0
        self._last = None

    def push(self, v: np.ndarray) -> None:
        self.n += v.size
        f = v[np.isfinite(v)]
        if not f.size:
            return
        self.finite += f.size
        self.lo = min(self.lo, float(f.min()))
        self.hi = max(self.hi, float(f.max()))
        d = np.diff(f) if self._last is None else np.diff(f, prepend=self._last)
        self.steps += d.size
        self.rising += int(np.count_nonzero(d > 0))
        self._last = f[-1]

    @property
    def non_finite(self) -> int:
        return self.n - self.finite

    def rising_share(self) -> float | None:
        """``(np.diff(finite values) > 0).mean()`` (None without a step)."""
        return self.rising / self.steps if self.steps else None


class TimeSpill:
    """The time column in the file's numbers, kept in a temporary file.

    :meth:`summary` equals ``summarize_time(values * factor)`` and :meth:`step` the median
    of the positive steps of the finite ``values * factor``, without holding the column.
    """

    def __init__(self, folder=None):
        self._rows = TempRows(1, folder=folder)
        self._steps: dict = {}

    @property
    def n(self) -> int:
        return self._rows.n

    def push(self, raw: np.ndarray) -> None:
        if raw.size:
            self._rows.append(np.asarray(raw, np.float64)[:, None])
            self._steps.clear()

    def close(self) -> None:
        self._rows.close()

    def _blocks(self, factor: float):
        """(row of the block's first value, the block's values times ``factor``)."""
        n = self._rows.n
        if not n:
            return
        a = self._rows.map()
        for lo in range(0, n, _ROWS):
            hi = min(n, lo + _ROWS)
            x = a[lo:hi, 0] * factor
            release_rows(a, lo, hi)
            yield lo, x

    def _finite_steps(self, factor: float):
        """(steps of the finite values, the row of each step's later sample), block by block."""
        last = None
        for lo, x in self._blocks(factor):
            rows = np.flatnonzero(np.isfinite(x))
            if not rows.size:
                continue
            v = x[rows]
            d = np.diff(v) if last is None else np.diff(v, prepend=last)
            yield d, (rows[1:] if last is None else rows) + lo
            last = v[-1]

    def at(self, rows, factor: float) -> np.ndarray:
        """``values[rows] * factor``."""
        rows = np.asarray(rows, np.int64)
        if not rows.size:
            return np.zeros(0)
        return np.asarray(self._rows.map()[rows, 0]) * factor

    def rows(self, lo: int, hi: int) -> np.ndarray:
        """``values[lo:hi]``, a copy (the file's pages given back)."""
        a = self._rows.map()
        x = np.array(a[lo:hi, 0])
        release_rows(a, lo, hi)
        return x

    def first_finite(self, factor: float) -> float | None:
        for _, x in self._blocks(factor):
            f = x[np.isfinite(x)]
            if f.size:
                return float(f[0])
        return None

    def step(self, factor: float) -> float:
        """The median of the positive steps between consecutive finite values (NaN for none)."""
        if factor not in self._steps:
            self._steps[factor] = self._step(factor)
        return self._steps[factor]

    def _step(self, factor: float) -> float:
        def positive():
            for d, _ in self._finite_steps(factor):
                yield d[d > 0]

        m = sum(p.size for p in positive())
        if m <= _IN_MEMORY:
            got = [p for p in positive() if p.size]
            return float(np.median(np.concatenate(got))) if got else float("nan")
        return median_of_blocks(positive, m)

    def summary(self, factor: float, *, max_gap_factor: float = 1.5,
                jitter_rtol: float = 0.25) -> TimeSummary:
        """``summarize_time(values * factor)``, counted block by block."""
        nan = float("nan")
        n = self._rows.n
        finite = 0
        lo_t, hi_t = np.inf, -np.inf
        for _, x in self._blocks(factor):
            f = x[np.isfinite(x)]
            finite += f.size
            if f.size:
                lo_t, hi_t = min(lo_t, float(f.min())), max(hi_t, float(f.max()))
        if finite < 2:
            return TimeSummary(n=n, dt=nan, duration_s=0.0, non_finite=n - finite,
                               non_monotonic=0, duplicates=0, gaps=0, irregular=0,
                               missing_samples=0, largest_gap_s=0.0, max_deviation=0.0)
        dt = self.step(factor)
        has_dt = np.isfinite(dt)
        back = dup = gap = irregular = 0
        missing = 0.0
        largest, worst = -np.inf, -np.inf
        first = {"back": None, "dup": None, "gap": None}
        for d, later in self._finite_steps(factor):
            masks = {"back": d < 0, "dup": d == 0}
            masks["gap"] = d > max_gap_factor * dt if has_dt else np.zeros(d.size, bool)
            for key, mask in masks.items():
                if first[key] is None and mask.any():
                    first[key] = int(later[np.argmax(mask)])
            back += int(masks["back"].sum())
            dup += int(masks["dup"].sum())
            g = masks["gap"]
            if g.any():
                gap += int(g.sum())
                missing += float(np.sum(np.rint(d[g] / dt) - 1))
                largest = max(largest, float(d[g].max()))
            if has_dt:
                dev = np.abs(d[(d > 0) & ~g] - dt) / dt
                irregular += int(np.count_nonzero(dev > jitter_rtol))
                if dev.size:
                    worst = max(worst, float(dev.max()))
        return TimeSummary(n=n, dt=dt, duration_s=float(hi_t - lo_t), non_finite=n - finite,
                           non_monotonic=back, duplicates=dup, gaps=gap, irregular=irregular,
                           missing_samples=int(missing) if gap else 0,
                           largest_gap_s=largest if gap else 0.0,
                           max_deviation=worst if worst > -np.inf else 0.0,
                           first_non_monotonic=first["back"], first_duplicate=first["dup"],
                           first_gap=first["gap"])


class ClipStream:
    """:func:`inscomp.validate.inspect._clipping` of one column over its chunks.

    Parameters
    ----------
    finite : int
        Finite values of the column (from :class:`ColumnStats`).
    lo, hi : float
        Their extremes.
    """

    def __init__(self, finite: int, lo: float, hi: float):
        self.finite = finite
        self.extremes = (hi, lo)
        self.stride = max(1, finite // 100_000)
        self.seen = 0                 # finite values so far
        self.sample: list = []
        self.run = [0, 0]             # the run at each extreme reaching the last value
        self.total = 0

    def push(self, values: np.ndarray) -> None:
        v = values[np.isfinite(values)]
        if not v.size:
            return
        first = (-self.seen) % self.stride
        self.sample.append(v[first::self.stride].copy())   # not a view: it holds v
        self.seen += v.size
        for j, extreme in enumerate(self.extremes):
            at = v == extreme
            if not at.any():
                self._end(j)
                continue
            edges = np.diff(np.concatenate(([0], at.astype(np.int8), [0])))
            a, b = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
            runs = b - a
            if a[0] == 0:             # it continues the run of the chunks before
                runs[0] += self.run[j]
            elif self.run[j]:
                self._end(j)
            self.run[j] = 0
            if b[-1] == v.size:       # it goes on into the next chunk
                self.run[j] = int(runs[-1])
                runs = runs[:-1]
            self.total += int(runs[runs >= 3].sum())

    def _end(self, j: int) -> None:
        if self.run[j] >= 3:
            self.total += self.run[j]
        self.run[j] = 0

    def result(self) -> int:
        """Samples in plateaus (>= 3 equal in a row) at the column's extremes; 0 for a column
        of fewer than 10 finite values or fewer than 20 distinct ones in its sample."""
        for j in (0, 1):
            self._end(j)
        if self.finite < 10:
            return 0
        sample = np.concatenate(self.sample) if self.sample else np.zeros(0)
        if np.unique(sample).size < 20:
            return 0
        return self.total


class SpreadWindows:
    """The statistics (:func:`inscomp.validate.stationary._window_stats`) of given windows of
    rows of groups of columns, computed as the chunks pass: the windows lying in a chunk at
    once, the one it cuts carried into the next, so memory is that of a chunk. Each window's
    numbers depend on its own rows only, so they equal those of the windows gathered whole.

    Parameters
    ----------
    starts : (m,) ndarray of int
        First row of each window, increasing, windows not overlapping.
    w : int
        Rows per window.
    groups : list of tuple of str
        The columns of each group (a triple of accelerometer candidates).
    """

    def __init__(self, starts, w: int, groups):
        self.starts = np.asarray(starts, np.int64)
        self.w = int(w)
        self.groups = [tuple(g) for g in groups]
        self.columns = sorted({c for g in self.groups for c in g})
        self.next = 0                   # the first window not yet computed
        self.carry = None               # (row of its first, columns) of a cut window
        self.mean = {g: [] for g in self.groups}
        self.std = {g: [] for g in self.groups}

    def push(self, start: int, numbers: dict, n: int) -> None:
        from inscomp.validate.stationary import _window_stats

        if self.next >= self.starts.size or not n:
            return
        if self.carry is not None:
            b0, held = self.carry
            cols = {c: np.concatenate([held[c], numbers[c]]) for c in self.columns}
        else:
            b0, cols = start, {c: numbers[c] for c in self.columns}
        end = start + n
        rest = self.starts[self.next:]
        done = rest[rest + self.w <= end]
        if done.size:
            idx = (done - b0)[:, None] + np.arange(self.w)
            for g in self.groups:
                blocks = np.stack([cols[c] for c in g], axis=1)[idx]
                mean, std, _ = _window_stats(blocks, None)
                self.mean[g].append(mean)
                self.std[g].append(std)
            self.next += done.size
        self.carry = None
        if self.next < self.starts.size and self.starts[self.next] < end:
            k = int(self.starts[self.next] - b0)
            self.carry = (int(self.starts[self.next]),
                          {c: cols[c][k:].copy() for c in self.columns})

    def stats(self, group):
        """(mean (m, 3), std (m,)) of the windows of ``group``."""
        mean, std = self.mean[tuple(group)], self.std[tuple(group)]
        return (np.concatenate(mean) if mean else np.zeros((0, 3)),
                np.concatenate(std) if std else np.zeros(0))
