"""Temporary files for records larger than memory: rows appended to an anonymous file, then
memory-mapped, and the mapped pages given back once a pass is done with them.

The files have no name once made (:func:`tempfile.TemporaryFile`), so nothing is left behind
whatever ends the process. A memory-mapped array holds RAM only for the pages read or written
since they were last released (:func:`release`, :func:`release_rows`): the data stay in the
file (and the OS's page cache, which it may evict), so a pass over a mapped record in pieces
runs in memory bounded by the piece.
"""

from __future__ import annotations

import mmap
import tempfile

import numpy as np

__all__ = ["TempRows", "check_room", "column_median", "median_of_blocks", "release",
           "release_rows"]


class TempRows:
    """Rows of ``width`` float64 values appended to an anonymous temporary file.

    Parameters
    ----------
    width : int
        Values per row.
    folder : str or Path, optional
        Where the file is made (default: the system's temporary folder, ``TMPDIR``).
    """

    def __init__(self, width: int, folder=None):
        self.width = int(width)
        self.n = 0
        self._fh = tempfile.TemporaryFile(dir=folder)  # noqa: SIM115 -- closed by close()
        self._map = None

    def append(self, rows) -> None:
        """Add ``rows`` (k, width) at the end."""
        a = np.ascontiguousarray(rows, dtype=np.float64)
        if a.ndim != 2 or a.shape[1] != self.width:
            raise ValueError(f"Expected rows of {self.width} values, got shape {a.shape}")
        a.tofile(self._fh)
        self.n += a.shape[0]

    def map(self) -> np.ndarray:
        """The rows as an ``(n, width)`` array on the file (read and written in place; at
        least one row)."""
        if self._map is None:
            self._fh.flush()
            self._map = np.memmap(self._fh, dtype=np.float64, mode="r+",
                                  shape=(self.n, self.width))
        return self._map

    def close(self) -> None:
        """Unmap and remove the file (its data are lost)."""
        m, self._map = self._map, None
        if m is not None:
            mm = getattr(m, "_mmap", None)
            del m
            if mm is not None:
                try:
                    mm.close()
                except (BufferError, ValueError):  # pragma: no cover - a view still held
                    pass
        self._fh.close()


def release(*arrays) -> None:
    """Drop this process's resident pages of memory-mapped arrays (the data stay in their
    file): a mapped array then holds RAM only while it is read. Arrays in RAM: nothing."""
    advice = getattr(mmap, "MADV_DONTNEED", None)
    if advice is None:  # pragma: no cover - not on Linux
        return
    for a in arrays:
        m = getattr(a, "_mmap", None)
        if m is not None:
            try:
                m.madvise(advice)
            except (OSError, ValueError):  # pragma: no cover - closed or not supported
                pass


def release_rows(a, start: int, stop: int) -> None:
    """:func:`release` for the pages of rows ``[start, stop)`` of a memory-mapped array
    ``a`` mapped from the start of its file (:meth:`TempRows.map`); the pages it shares with
    the rows beside come back from the file when those are read."""
    m = getattr(a, "_mmap", None)
    advice = getattr(mmap, "MADV_DONTNEED", None)
    if m is None or advice is None or stop <= start:
        return
    row = a.strides[0]
    lo = (start * row // mmap.PAGESIZE) * mmap.PAGESIZE
    hi = min(len(m), stop * row)
    if hi > lo:
        try:
            m.madvise(advice, lo, hi - lo)
        except (OSError, ValueError):  # pragma: no cover - closed or not supported
            pass


def check_room(folder, need: int, rows: int, keeper: str, advice: str = "") -> None:
    """Raise ``OSError(ENOSPC)`` where ``folder`` (default the temporary one, ``TMPDIR``)
    has fewer than ``need`` bytes free: the message says who keeps what there (``keeper``:
    "the Allan deviation keeps its record in a temporary file"), how much for ``rows``
    samples, how much is free and what to do (TMPDIR, and ``advice``)."""
    import errno
    import shutil
    import tempfile

    where = str(folder) if folder is not None else tempfile.gettempdir()
    free = shutil.disk_usage(where).free
    if need > free:
        def size(b: int) -> str:
            return f"{b / 1e9:.1f} GB" if b >= 1e9 else f"{b / 1e6:.{0 if b >= 1e7 else 1}f} MB"

        raise OSError(errno.ENOSPC, f"{keeper} here: about {size(need)} for {rows} samples, and "
                                    f"{size(free)} are free; set TMPDIR to a folder with the "
                                    f"room{advice}", where)


_SIGN = np.uint64(1 << 63)


def _keys(x: np.ndarray) -> np.ndarray:
    """The bits of float64 values as unsigned integers that sort as the values do (-0.0
    just below 0.0): a value >= 0 with its sign bit set, a negative one inverted."""
    bits = np.ascontiguousarray(x, np.float64).view(np.uint64)
    return np.where(bits & _SIGN, ~bits, bits | _SIGN)


def median_of_blocks(blocks, m: int) -> float:
    """``np.median`` of ``m`` values (none NaN) that ``blocks()`` yields, afresh on each call,
    as float64 arrays in pieces of any size: the middle values selected exactly by their
    bits, 16 at a time from the highest, in four passes over the pieces, so memory is that of
    a piece; for even ``m`` the mean of the two middle ones, as numpy takes it. NaN for
    ``m`` = 0.

    Parameters
    ----------
    blocks : callable
        Returns an iterable of (k,) float64 arrays; together they hold the ``m`` values.
    m : int
        How many values there are.
    """
    if m <= 0:
        return float("nan")

    def kth(k: int) -> float:
        prefix = 0
        for shift in (48, 32, 16, 0):
            counts = np.zeros(1 << 16, np.int64)
            for x in blocks():
                keys = _keys(x)
                if shift < 48:
                    keys = keys[(keys >> np.uint64(shift + 16)) ==
                                np.uint64(prefix >> (shift + 16))]
                counts += np.bincount(((keys >> np.uint64(shift)) & np.uint64(0xFFFF))
                                      .astype(np.int64), minlength=1 << 16)
            below = np.cumsum(counts)
            b = int(np.searchsorted(below, k, side="right"))
            k -= int(below[b - 1]) if b else 0
            prefix |= b << shift
        key = np.array([prefix], np.uint64)
        bits = np.where(key & _SIGN, key ^ _SIGN, ~key)
        return float(bits.view(np.float64)[0])

    if m % 2:
        return kth(m // 2)
    lo = kth(m // 2 - 1)
    # the next value up: lo itself if more than m // 2 values are at most lo, else the least
    # value above it (one pass instead of four)
    at_most, above = 0, np.inf
    for x in blocks():
        x = np.asarray(x, np.float64)
        at_most += int(np.count_nonzero(x <= lo))
        up = x[x > lo]
        if up.size:
            above = min(above, float(up.min()))
    hi = lo if at_most > m // 2 else above
    return float(np.mean(np.array([lo, hi])))


def column_median(a, col: int, m: int, *, rows: int = 1 << 16, release=release_rows) -> float:
    """``np.nanmedian`` of column ``col`` of the first ``m`` rows of a 2-D array (in memory, or
    mapped from a file: :meth:`TempRows.map`), read ``rows`` at a time and their pages given
    back (``release``) as they are read (:func:`median_of_blocks`); NaN when it holds no
    number."""
    def blocks():
        for lo in range(0, m, rows):
            hi = min(m, lo + rows)
            x = np.array(a[lo:hi, col])
            release(a, lo, hi)
            yield x[~np.isnan(x)]

    return median_of_blocks(blocks, sum(b.size for b in blocks()))
