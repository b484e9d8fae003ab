"""Min/max envelopes of long series, for the figures of a report: what a record of any length
looks like at the width of a page, in memory that does not grow with the record.

:func:`block_minmax` reduces an array in blocks of consecutive samples (the heave of
``waves``' windows, :func:`inscomp.waves.seastate.heave_envelope`); :class:`Envelope` does
the same to a series pushed in pieces (a solution read chunk by chunk, a command's output as
it is written), its blocks doubling whenever a sample would start a bin beyond twice
``bins``, so that it holds between ``bins`` and ``2 bins`` of them and the result depends on
the samples only, not on the pieces they came in. Each bin keeps the times of its first and
last sample and the minimum and maximum of every column, NaN ignored (a bin of NaN only is
NaN: a figure's band breaks there). While a series has at most ``2 bins`` samples each bin
is one sample, drawn as the samples themselves (:attr:`Band.exact`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["BINS", "Band", "Envelope", "block_minmax"]

#: Bins of an :class:`Envelope` (it holds between ``BINS`` and ``2 BINS``; a series of up to
#: ``2 BINS`` samples keeps every sample).
BINS = 1 << 14


def block_minmax(values, block: int, axis: int = 0):
    """Minimum and maximum of each block of ``block`` consecutive samples along ``axis`` (the
    last block may be shorter), NaN ignored (NaN for a block of NaN only).

    Parameters
    ----------
    values : (..., n, ...) array_like
    block : int
        Samples per block (>= 1).
    axis : int
        The time axis.

    Returns
    -------
    low, high : ndarray
        ``values``' shape with ``ceil(n / block)`` along ``axis``.
    """
    if block < 1:
        raise ValueError(f"Expected a block of at least 1 sample, got {block!r}")
    v = np.moveaxis(np.asarray(values, dtype=np.float64), axis, 0)
    n = v.shape[0]
    full, nb = n // block, -(-n // block)
    low = np.empty((nb,) + v.shape[1:])
    high = np.empty_like(low)
    if full:
        r = v[:full * block].reshape((full, block) + v.shape[1:])
        low[:full] = np.fmin.reduce(r, axis=1)
        high[:full] = np.fmax.reduce(r, axis=1)
    if nb > full:
        low[full] = np.fmin.reduce(v[full * block:], axis=0)
        high[full] = np.fmax.reduce(v[full * block:], axis=0)
    return np.moveaxis(low, 0, axis), np.moveaxis(high, 0, axis)


@dataclass(frozen=True, eq=False)
class Band:
    """What an :class:`Envelope` holds of a series.

    Attributes
    ----------
    t_first, t_last : (b,) ndarray
        Times of the first and last sample of each bin [the series' unit].
    low, high : (b, width) ndarray
        Minimum and maximum of each column in the bin (NaN: none finite).
    block : int
        Samples per bin (the last bin may hold fewer).
    n : int
        Samples pushed.
    """

    t_first: np.ndarray
    t_last: np.ndarray
    low: np.ndarray
    high: np.ndarray
    block: int
    n: int

    @property
    def exact(self) -> bool:
        """Every bin is one sample: ``low`` and ``high`` are the samples."""
        return self.block == 1

    def steps(self, column: int = 0):
        """``(x, low, high)`` of column ``column`` with two points a bin, at its first and
        last sample: a band drawn through them covers each bin's span (a bin of one sample
        gives one point)."""
        lo, hi = self.low[:, column], self.high[:, column]
        if self.exact:
            return self.t_first, lo, hi
        return (np.column_stack([self.t_first, self.t_last]).ravel(), np.repeat(lo, 2),
                np.repeat(hi, 2))


class Envelope:
    """The min/max envelope of a series pushed in time order, in bins of ``block`` samples
    that double as it grows (see the module docstring).

    Parameters
    ----------
    width : int
        Columns of the series.
    bins : int
        Bins held at least once the series has more than ``2 bins`` samples.
    """

    def __init__(self, width: int = 1, *, bins: int = BINS):
        if bins < 1 or width < 1:
            raise ValueError(f"Expected bins >= 1 and width >= 1, got {bins!r}, {width!r}")
        self.width, self.bins = int(width), int(bins)
        self.block = 1
        self.n = 0
        cap = 2 * self.bins
        self._t0 = np.empty(cap)
        self._t1 = np.empty(cap)
        self._lo = np.empty((cap, self.width))
        self._hi = np.empty((cap, self.width))
        self._m = 0                      # complete bins held
        self._k = 0                      # samples in the bin being filled
        self._part = None                # its (t_first, t_last, low, high)

    def push(self, t, values) -> None:
        """The next samples: times ``t`` (k,) and ``values`` (k,) or (k, width)."""
        t = np.asarray(t, dtype=np.float64).reshape(-1)
        v = np.asarray(values, dtype=np.float64).reshape(t.size, self.width)
        i, k = 0, t.size
        self.n += k
        while i < k:
            if self._k:                                   # the bin being filled first
                take = min(self.block - self._k, k - i)
                t0, _, lo, hi = self._part
                seg = v[i:i + take]
                self._part = (t0, t[i + take - 1], np.fmin(lo, np.fmin.reduce(seg, axis=0)),
                              np.fmax(hi, np.fmax.reduce(seg, axis=0)))
                self._k += take
                i += take
                if self._k == self.block:
                    self._store(*(np.asarray(x)[None] for x in self._part))
                    self._k, self._part = 0, None
                continue
            if self._m == 2 * self.bins:                  # a new bin: pairs merged first
                self._merge()
            whole = min((k - i) // self.block, 2 * self.bins - self._m)
            if whole:
                b = self.block
                seg = v[i:i + whole * b]
                lo, hi = block_minmax(seg, b)
                self._store(t[i:i + whole * b:b], t[i + b - 1:i + whole * b:b], lo, hi)
                i += whole * b
            elif i < k:                                   # fewer than a block left
                seg = v[i:]
                self._part = (t[i], t[-1], np.fmin.reduce(seg, axis=0),
                              np.fmax.reduce(seg, axis=0))
                self._k = k - i
                i = k

    def _store(self, t0, t1, lo, hi) -> None:
        m, j = self._m, self._m + len(t0)
        self._t0[m:j], self._t1[m:j], self._lo[m:j], self._hi[m:j] = t0, t1, lo, hi
        self._m = j

    def _merge(self) -> None:
        """Pairs of the ``2 bins`` bins held merged: bins of twice the samples."""
        b = self.bins
        self._t0[:b] = self._t0[0:2 * b:2]
        self._t1[:b] = self._t1[1:2 * b:2]
        self._lo[:b] = np.fmin(self._lo[0:2 * b:2], self._lo[1:2 * b:2])
        self._hi[:b] = np.fmax(self._hi[0:2 * b:2], self._hi[1:2 * b:2])
        self._m = b
        self.block *= 2

    def band(self) -> Band:
        """The bins so far (the one being filled last, shorter)."""
        m = self._m
        t0, t1, lo, hi = (a[:m].copy() for a in (self._t0, self._t1, self._lo, self._hi))
        if self._k:
            p0, p1, plo, phi = self._part
            t0, t1 = np.append(t0, p0), np.append(t1, p1)
            lo, hi = np.vstack([lo, plo[None]]), np.vstack([hi, phi[None]])
        return Band(t_first=t0, t_last=t1, low=lo, high=hi, block=self.block, n=self.n)
