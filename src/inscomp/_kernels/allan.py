"""Kernels of the overlapping Allan deviation: a record's channel sums, its phase, and the
sums of squared second differences of the phase at octave-spaced averaging times.

Conventions of :mod:`inscomp._kernels` apply. The record lives in one ``(N, c)`` array
``P`` (``N = n + 1`` rows: row 0 is zero, rows ``1..n`` hold the samples ``y``; a
memory-mapped temporary file or an array in memory): :func:`channel_sums` sums the samples,
:func:`cumulate` turns them in place into the phase ``x[k] = x[k-1] + (y[k] - mean)``
(``x[0] = 0``, in samples times the unit of ``y``: the sample interval is left out, it
cancels in the deviation), and :func:`second_differences` adds up, for each averaging factor
``m``, the squares of ``x[i + 2m] - 2 x[i + m] + x[i]`` over ``i = 0 .. N - 2m - 1``. Each
kernel takes a range of rows and can be called window after window (from the first row to
the last): the numbers do not depend on the windows, only on the rows.

Summation orders (fixed by the rows, so that any windowing gives the same bits):

- :func:`channel_sums`: per channel the samples of each block of :data:`SUM_BLOCK` rows
  (rows ``1 + SUM_BLOCK j ..``) summed in order, and the block sums added in order to
  ``total``;
- :func:`cumulate`: row after row;
- :func:`second_differences`: per averaging factor, term ``i`` into accumulator
  ``(i % LANES) * c + j`` of channel ``j`` (each in the order of ``i``); the accumulators
  hold the sum of the current block of :data:`TERM_BLOCK` terms, which is added to the
  lane's total when the next block starts (two levels, as :func:`channel_sums`: the
  rounding grows with the block and the number of blocks, not with the record; a lane
  summed straight through a quantised record of 3e7 samples drifted by 6e-12 relative);
  the ``LANES`` totals of a channel added in order at the end (:func:`lane_total`).
  The lanes let the compiler add a block of ``LANES`` rows (contiguous in ``P``) as one
  vector, with no reordering of any one sum.
"""

from __future__ import annotations

import numpy as np
from numba import njit

#: Rows whose samples are summed together before their sum is added to the total
#: (:func:`channel_sums`).
SUM_BLOCK = 4096
#: Accumulators per channel of :func:`second_differences` (rows of one block).
LANES = 8
#: Terms ``i`` summed together (per lane) before their sum is added to the lane's total
#: (:func:`second_differences`; a multiple of ``LANES``).
TERM_BLOCK = 4096
#: Rows of ``i`` taken for all averaging factors before the next (cache blocking inside one
#: call of :func:`second_differences`; the numbers do not depend on it).
_TILE = 16384


def new_accumulators(n_factors: int, c: int) -> np.ndarray:
    """Zeroed accumulators of :func:`second_differences`: ``(n_factors, 2 LANES c)``, the
    current block's sums then the totals of the blocks before it."""
    return np.zeros((n_factors, 2 * LANES * c))


def lane_total(acc: np.ndarray, c: int) -> np.ndarray:
    """The sums of :func:`second_differences` per factor and channel, ``(n_factors, c)``:
    each lane's total and its last block's sum, then the ``LANES`` lanes of a channel added
    in lane order."""
    Lc = LANES * c
    a = (acc[:, Lc:] + acc[:, :Lc]).reshape(acc.shape[0], LANES, c)
    out = a[:, 0, :].copy()
    for lane in range(1, LANES):
        out += a[:, lane, :]
    return out


@njit(cache=True)
def channel_sums(P, lo, hi, total, part):
    """Add the samples of rows ``[lo, hi)`` of ``P`` (``lo >= 1``) to the sums.

    ``part`` ``(c,)`` holds the sum of the samples of the current block of
    :data:`SUM_BLOCK` rows so far, ``total`` ``(c,)`` the sum of the blocks before it; a block
    is added to ``total`` when its last row is summed. After the last row, ``total + part``
    (:func:`finish_sums`) is the sum of all.
    """
    c = P.shape[1]
    for k in range(lo, hi):
        for j in range(c):
            part[j] += P[k, j]
        if k % SUM_BLOCK == 0:
            for j in range(c):
                total[j] += part[j]
                part[j] = 0.0


@njit(cache=True)
def finish_sums(total, part):
    """``total`` with the last, unfinished block of :func:`channel_sums` added."""
    for j in range(total.shape[0]):
        total[j] += part[j]
        part[j] = 0.0


@njit(cache=True)
def cumulate(P, lo, hi, mean):
    """Rows ``[lo, hi)`` (``lo >= 1``) of ``P`` from samples to phase, in place:
    ``P[k] = P[k-1] + (P[k] - mean)`` (row ``lo - 1`` already phase)."""
    c = P.shape[1]
    for k in range(lo, hi):
        for j in range(c):
            P[k, j] = P[k - 1, j] + (P[k, j] - mean[j])


@njit(cache=True, boundscheck=False)
def second_differences(F, c, lo, hi, factors, stops, acc):
    """Add the squared second differences of terms ``i`` in ``[lo, hi)`` to ``acc``.

    Parameters
    ----------
    F : (N * c,) ndarray
        The phase ``P`` (row-major) as one flat array.
    c : int
        Channels.
    lo, hi : int
        Range of terms ``i`` (any: term ``i`` goes to the lane ``i % LANES`` whatever the
        range's start).
    factors : (K,) int64 ndarray
        Averaging factors ``m``.
    stops : (K,) int64 ndarray
        Terms of each factor, ``N - 2m`` (``i`` beyond is not summed).
    acc : (K, 2 LANES c) ndarray
        Accumulators (:func:`new_accumulators`), updated.
    """
    K = acc.shape[0]
    Lc = acc.shape[1] // 2
    s = np.empty(Lc)
    tot = np.empty(Lc)
    t0 = lo
    while t0 < hi:
        t1 = min(hi, t0 + _TILE)
        for k in range(K):
            m = factors[k]
            end = min(t1, stops[k])
            if end <= t0:
                continue
            for t in range(Lc):
                s[t] = acc[k, t]
                tot[t] = acc[k, Lc + t]
            i = t0
            # whole blocks of LANES rows from a multiple of LANES: the block's values in
            # order are accumulators 0 .. Lc - 1
            while i % LANES != 0 and i < end:      # (no block starts here)
                ln = (i % LANES) * c
                for j in range(c):
                    v = F[(i + 2 * m) * c + j] - 2.0 * F[(i + m) * c + j] + F[i * c + j]
                    s[ln + j] += v * v
                i += 1
            while i + LANES <= end:
                if i % TERM_BLOCK == 0:
                    for t in range(Lc):
                        tot[t] += s[t]
                        s[t] = 0.0
                x0 = F[i * c:(i + LANES) * c]
                x1 = F[(i + m) * c:(i + m + LANES) * c]
                x2 = F[(i + 2 * m) * c:(i + 2 * m + LANES) * c]
                for t in range(Lc):
                    v = x2[t] - 2.0 * x1[t] + x0[t]
                    s[t] += v * v
                i += LANES
            while i < end:
                if i % TERM_BLOCK == 0:
                    for t in range(Lc):
                        tot[t] += s[t]
                        s[t] = 0.0
                ln = (i % LANES) * c
                for j in range(c):
                    v = F[(i + 2 * m) * c + j] - 2.0 * F[(i + m) * c + j] + F[i * c + j]
                    s[ln + j] += v * v
                i += 1
            for t in range(Lc):
                acc[k, t] = s[t]
                acc[k, Lc + t] = tot[t]
        t0 = t1
