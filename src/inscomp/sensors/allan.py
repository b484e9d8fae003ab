"""Allan deviation of a stationary record, and the noise terms a sensor profile needs.

For each accelerometer and gyro channel the overlapping Allan deviation of the rates ``y``
(NIST SP 1065 eq. 11; the definition of ``allantools.oadev`` with ``data_type="freq"``) is
computed at the averaging factors ``m = 1, 2, 4, ...`` samples up to a sixteenth of the
record (``tau = m / fs``), from the phase ``x[0] = 0``, ``x[k] = x[k-1] + y[k] - mean(y)``::

    sigma(m)^2 = sum_{i=0}^{n-2m} (x[i+2m] - 2 x[i+m] + x[i])^2 / (2 m^2 (n + 1 - 2m))

(the sample interval cancels: ``x`` is left in samples times the unit of ``y``). The kernels
of :mod:`inscomp._kernels.allan` compute it in three passes over the record, each in windows
of rows: the channel sums (for the mean), the phase (in place) and, for all the averaging
factors at once, the sums of the squared second differences. The order of every sum is fixed
by the rows, not by the windows, so :func:`allan` (a record in memory) and
:class:`AllanStream` (a record pushed in chunks to a temporary file, in memory bounded by
the window) give the same bits. Against ``allantools.oadev`` on the same samples: within
4.3e-13 relative on 8 h of 6 channels at 100 Hz, and 1.7e-13 on 3e7 samples of a quantised
channel, whose repeated terms made a sum straight through the record drift by 6e-12 before
the terms were summed in blocks (tests/sensors/test_allan.py holds the kernel to 1e-9, and a
quantised 2 M-sample record to 3e-13); allantools builds the record's phase and several
full-size temporaries per averaging time, one channel at a time, and is the slower: inscomp
61-65 M values/s, allantools 5.8-9.1 M (7-10x; benchmarks/bench_allan.py, figures in
benchmarks/README.md). allantools stays for the equivalent degrees of freedom
(``edf_greenhall``) and as the tests' and benchmark's reference.

The three classic terms are read off the log-log curve (IEEE Std 952 / 1293):

white noise density ``N`` [unit/sqrt(Hz)]
    on the slope -1/2 part, ``sigma(tau) = N / sqrt(tau)``: the line of slope -1/2 fitted
    in log-log to the averaging times before the floor, each weighted by how close its
    local slope is to -1/2 (weight ``1 - |slope + 1/2| / 0.15``, none beyond 0.15, so that
    quantisation noise, slope -1 at the shortest times, does not count), i.e. the weighted
    geometric mean of ``sigma(tau) sqrt(tau)``. The weights go to zero at the edge of the
    tolerance, so that an averaging time whose slope crosses it (a record cut a little
    shorter) moves ``N`` a little, not by a step (a median over the times within the
    tolerance moved by 10 % between 1 h and 2.8 h of the same ADIS16405 record). For an
    accelerometer ``N`` is the velocity random walk, for a gyro the angle random walk.
    ``noise_density_sd``: its 1-sigma, the weighted scatter of ``sigma(tau) sqrt(tau)``
    about the fitted line (how well the curve follows slope -1/2) combined with the
    statistical error of the Allan deviation at those times.
bias instability ``B`` [unit]
    the flat floor: ``min sigma / 0.664`` (``sqrt(2 ln 2 / pi)``), at ``tau_min``; the
    flicker noise of two-sided PSD ``B^2 / (2 pi f)`` in IEEE 952's definition.
    ``bias_instability_sd``: its statistical 1-sigma, ``B / sqrt(2 edf)`` with the
    equivalent degrees of freedom of the overlapping Allan variance at ``tau_min`` for
    flicker noise (Greenhall's algorithm, ``allantools.edf_greenhall``). It says how well
    the record pins its own floor, not how much the floor moves with time: on the 2.8 h
    ADIS16405 record, 30 min cuts scatter by about as much as it says for the gyros (14 %)
    but by 16 % against its 3-10 % for the accelerometers, whose floor moves.
rate random walk ``K`` [unit*sqrt(Hz)]
    on the slope +1/2 part after the floor, ``sigma(tau) = K sqrt(tau / 3)``; NaN when the
    record is too short to show it.

Units are SI (m/s^2 or rad/s); :func:`profile_values` writes them with the keys of
:mod:`inscomp.sensors.profiles`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from inscomp._kernels import allan as _k
from inscomp._spill import TempRows, release_rows
from inscomp.errors import InputError

__all__ = ["AllanResult", "AllanStream", "allan", "octave_factors", "profile_values",
           "WINDOW_ROWS"]

#: Rows of a window of the passes over a record (its pages given back after each, where the
#: record is memory-mapped): about 1.5 MB of 6 channels a stream, and the last pass reads
#: one stream a lag (2 + the averaging times).
WINDOW_ROWS = 1 << 15

_SLOPE_TOL = 0.15
_B_FACTOR = float(np.sqrt(2.0 * np.log(2.0) / np.pi))   # 0.664


@dataclass(frozen=True)
class AllanResult:
    """Allan deviation of one channel and its noise terms.

    Attributes
    ----------
    name : str
        Channel (e.g. ``"ax"``, ``"gz"``).
    kind : {"accel", "gyro"}
    taus_s : (m,) ndarray
        Averaging times [s].
    adev : (m,) ndarray
        Overlapping Allan deviation [m/s^2 or rad/s].
    noise_density : float
        White noise density ``N`` [unit/sqrt(Hz)] (NaN if no slope -1/2 part is seen).
    bias_instability : float
        ``B`` [unit].
    tau_min_s : float
        Averaging time of the floor [s].
    rate_random_walk : float
        ``K`` [unit*sqrt(Hz)] (NaN if no slope +1/2 part is seen).
    noise_density_sd : float
        1-sigma of ``N`` [unit/sqrt(Hz)] (see the module docstring; NaN with ``N``).
    bias_instability_sd : float
        Statistical 1-sigma of ``B`` [unit].
    """

    name: str
    kind: str
    taus_s: np.ndarray
    adev: np.ndarray
    noise_density: float
    bias_instability: float
    tau_min_s: float
    rate_random_walk: float
    noise_density_sd: float = float("nan")
    bias_instability_sd: float = float("nan")

    def as_dict(self) -> dict:
        """The terms and the curve, JSON-ready: a term the record cannot show is ``None``
        (JSON has no NaN)."""
        def num(v):
            return float(v) if np.isfinite(v) else None

        return {"name": self.name, "kind": self.kind,
                "noise_density": num(self.noise_density),
                "noise_density_sd": num(self.noise_density_sd),
                "bias_instability": num(self.bias_instability),
                "bias_instability_sd": num(self.bias_instability_sd),
                "tau_min_s": num(self.tau_min_s),
                "rate_random_walk": num(self.rate_random_walk),
                "taus_s": self.taus_s.tolist(), "adev": self.adev.tolist()}


def _relative_sd(m: int, n: int, alpha: int) -> float:
    """Statistical relative 1-sigma of an overlapping Allan deviation at ``m`` samples of a
    record of ``n``, for the power-law noise ``alpha`` (0 white, -1 flicker frequency
    noise): ``1 / sqrt(2 edf)``, Greenhall's equivalent degrees of freedom."""
    import allantools

    edf = allantools.edf_greenhall(alpha=alpha, d=2, m=int(m), N=int(n), overlapping=True,
                                   modified=False)
    return float(1.0 / np.sqrt(2.0 * edf)) if edf > 0 else float("inf")


def _terms(taus: np.ndarray, adev: np.ndarray, m: np.ndarray, n: int):
    lt, la = np.log(taus), np.log(adev)
    slope = np.gradient(la, lt)
    i_min = int(np.argmin(adev))
    before = np.arange(taus.size) < max(i_min, 1)
    w = np.where(before, np.clip(1.0 - np.abs(slope + 0.5) / _SLOPE_TOL, 0.0, None), 0.0)
    if w.sum() > 0:
        y = la + 0.5 * lt                               # log(sigma sqrt(tau)) = log N
        log_n = float(np.sum(w * y) / w.sum())
        N = float(np.exp(log_n))
        scatter = float(np.sqrt(np.sum(w * (y - log_n) ** 2) / w.sum()))
        used = np.flatnonzero(w > 0)
        stat = float(np.sqrt(sum((w[i] * _relative_sd(m[i], n, 0)) ** 2 for i in used))
                     / w.sum())
        N_sd = N * float(np.hypot(scatter, stat))
    else:
        N = N_sd = float("nan")
    B = float(adev[i_min] / _B_FACTOR)
    B_sd = B * _relative_sd(m[i_min], n, -1)
    walk = (np.abs(slope - 0.5) <= _SLOPE_TOL) & (np.arange(taus.size) > i_min)
    K = float(np.median(adev[walk] * np.sqrt(3.0 / taus[walk]))) if walk.any() else float("nan")
    return N, B, float(taus[i_min]), K, N_sd, B_sd


def allan(values: np.ndarray, fs: float, *, names=None, kinds=None) -> list[AllanResult]:
    """Allan deviation and noise terms of each column of a stationary record.

    The record is copied once (into the array the phase is computed in, see the module
    docstring); :class:`AllanStream` gives the same numbers, bit for bit, for a record given
    in chunks and kept in a temporary file.

    Parameters
    ----------
    values : (n,) or (n, c) ndarray
        Rates of a sensor at rest [m/s^2 or rad/s], uniformly sampled.
    fs : float
        Sample rate [Hz].
    names : sequence of str, optional
        Channel names (default ``ch0 ..``).
    kinds : sequence of {"accel", "gyro"}, optional
        What each channel is (default ``accel``).

    Returns
    -------
    list of AllanResult

    Raises
    ------
    InputError
        If the record is shorter than 100 samples, holds non-finite values or a channel
        that never changes, or shows fewer than 3 averaging times.
    """
    x = np.asarray(values, dtype=np.float64)
    x = x[:, None] if x.ndim == 1 else x
    n, c = x.shape
    names = list(names) if names is not None else [f"ch{j}" for j in range(c)]
    finite = n >= 100 and bool(np.all(np.isfinite(x)))
    flat = [names[j] for j in range(c) if np.ptp(x[:, j]) == 0] if finite else []
    _check(n, finite, flat)
    P = np.empty((n + 1, c))
    P[0] = 0.0
    P[1:] = x
    return _results(_deviations(P), n, fs, names, kinds)


class AllanStream:
    """:func:`allan` of a record given in chunks, in memory bounded by the chunk.

    :meth:`push` appends the samples to an anonymous temporary file
    (:class:`inscomp._spill.TempRows`, 8 bytes a value); :meth:`result` maps it and runs
    the passes of the module docstring over it in windows of :data:`WINDOW_ROWS` rows, each
    window's pages given back once done. The numbers are those of :func:`allan` of all the
    samples at once, bit for bit (the same kernels over the same rows, whatever the chunks).
    The file is removed by :meth:`result` or :meth:`close` (it has no name: nothing is left
    behind whatever ends the process).

    Parameters
    ----------
    c : int
        Channels.
    folder : str or Path, optional
        Where the temporary file is made (default the system's, ``TMPDIR``).
    expected_rows : int, optional
        The record's length as far as it is known (a file's rows, or its size over the bytes
        of its first rows): the folder must have room for ``8 c`` bytes a row.

    Raises
    ------
    OSError
        ``ENOSPC``, before anything is written, where the folder has not the room for
        ``expected_rows`` (the message says how much and what to do).
    """

    def __init__(self, c: int, *, folder=None, expected_rows: int | None = None):
        self.c = int(c)
        if expected_rows:
            _check_room(folder, int(expected_rows), self.c)
        self.n = 0
        self._rows = TempRows(self.c, folder)
        self._rows.append(np.zeros((1, self.c)))        # row 0: the phase's start
        self._lo = np.full(self.c, np.inf)
        self._hi = np.full(self.c, -np.inf)
        self._finite = True

    def push(self, values: np.ndarray) -> None:
        """The next samples ``(k, c)`` [m/s^2 or rad/s]."""
        x = np.asarray(values, dtype=np.float64)
        x = x[:, None] if x.ndim == 1 else x
        if x.ndim != 2 or x.shape[1] != self.c:
            raise ValueError(f"Expected samples of {self.c} channels, got shape {x.shape}")
        if not x.shape[0]:
            return
        self._rows.append(x)
        self.n += x.shape[0]
        if self._finite and not np.all(np.isfinite(x)):
            self._finite = False
        if self._finite:
            np.minimum(self._lo, x.min(axis=0), out=self._lo)
            np.maximum(self._hi, x.max(axis=0), out=self._hi)

    def samples(self, window: int = WINDOW_ROWS):
        """The samples pushed, ``(k, c)`` views of the file of at most ``window`` rows in
        order, each window's pages given back once the next is asked for (for statistics
        of the record before :meth:`result`; do not keep the views)."""
        P = self._rows.map()
        for lo in range(1, self.n + 1, window):
            hi = min(self.n + 1, lo + window)
            yield P[lo:hi]
            release_rows(P, lo, hi)

    def result(self, fs: float, *, names=None, kinds=None) -> list[AllanResult]:
        """The :class:`AllanResult` of each channel, as :func:`allan` gives them (its
        arguments, ``fs`` the sample rate [Hz], and its errors); the temporary file is
        removed."""
        try:
            names = list(names) if names is not None else [f"ch{j}" for j in range(self.c)]
            finite = self.n >= 100 and self._finite
            flat = [names[j] for j in range(self.c) if self._hi[j] == self._lo[j]] \
                if finite else []
            _check(self.n, finite, flat)
            return _results(_deviations(self._rows.map()), self.n, fs, names, kinds)
        finally:
            self.close()

    def close(self) -> None:
        """Remove the temporary file (idempotent)."""
        if self._rows is not None:
            self._rows.close()
            self._rows = None

    def __enter__(self) -> AllanStream:
        return self

    def __exit__(self, *exc) -> bool:
        self.close()
        return False


def _check_room(folder, rows: int, c: int) -> None:
    """Raise ``OSError(ENOSPC)`` where ``folder`` (default the temporary one) has not the room
    for ``rows`` samples of ``c`` channels: the record (8 B a value) and the rest test's
    window statistics (2 values a channel and window of at least 4 samples: at most 4 B a
    value)."""
    from inscomp._spill import check_room

    check_room(folder, 8 * c * (rows + 1) + 4 * c * rows, rows,
               "the Allan deviation keeps its record in a temporary file")


def _check(n: int, finite: bool, flat: list) -> None:
    """The errors of a record that has no Allan deviation (``finite``: at least 100
    samples, all finite; ``flat``: the channels with one value)."""
    if n < 100:
        raise InputError(f"Expected at least 100 samples for an Allan deviation, got {n}")
    if not finite:
        raise InputError("Expected finite samples for an Allan deviation")
    if flat:
        raise InputError(f"channel(s) {', '.join(flat)}: expected a sensor's noise, got the same "
                         f"value in all {n} samples (a disconnected, saturated or simulated "
                         f"noise-free channel has no Allan deviation)", column=flat[0])


def octave_factors(n: int) -> np.ndarray:
    """Averaging factors [samples] of a record of ``n`` samples: ``1, 2, 4, ...`` up to a
    sixteenth of the record (longer ones average too few periods: their scatter would pull
    the floor down)."""
    return 2 ** np.arange(0, int(np.log2(n / 16)) + 1, dtype=np.int64)


def _windows(lo: int, hi: int, step: int):
    for a in range(lo, hi, step):
        yield a, min(hi, a + step)


def _release_union(P, ranges) -> None:
    """:func:`release_rows` of the union of the row ``ranges`` (merged, in order)."""
    if getattr(P, "_mmap", None) is None:
        return
    ranges = sorted(ranges)
    a, b = ranges[0]
    for lo, hi in ranges[1:]:
        if lo > b:
            release_rows(P, a, b)
            a, b = lo, hi
        else:
            b = max(b, hi)
    release_rows(P, a, b)


def _deviations(P) -> np.ndarray:
    """Overlapping Allan deviations ``(K, c)`` [unit of the samples] at the averaging
    factors :func:`octave_factors` of the samples in rows ``1..n`` of ``P`` ``(n + 1, c)``
    (row 0 zero; the samples are overwritten by their phase). A memory-mapped ``P`` is read
    in windows of :data:`WINDOW_ROWS` rows, each window's pages given back once done."""
    N, c = P.shape
    n = N - 1
    a = np.asarray(P)                  # the kernels' view of the same rows (no copy)
    total, part = np.zeros(c), np.zeros(c)
    for lo, hi in _windows(1, N, WINDOW_ROWS):
        _k.channel_sums(a, lo, hi, total, part)
        release_rows(P, lo, hi)
    _k.finish_sums(total, part)
    mean = total / n
    for lo, hi in _windows(1, N, WINDOW_ROWS):
        _k.cumulate(a, lo, hi, mean)
        release_rows(P, lo - 1, hi)
    m = octave_factors(n)
    stops = N - 2 * m
    acc = _k.new_accumulators(m.size, c)
    flat = a.reshape(-1)
    lags = sorted({0, *m.tolist(), *(2 * m).tolist()})
    for lo, hi in _windows(0, int(stops[0]), WINDOW_ROWS):
        _k.second_differences(flat, c, lo, hi, m, stops, acc)
        _release_union(P, [(lo + lag, min(N, hi + lag)) for lag in lags])
    s = _k.lane_total(acc, c)
    return np.sqrt(s / (2.0 * stops[:, None])) / m[:, None]


def _results(adev: np.ndarray, n: int, fs: float, names, kinds) -> list[AllanResult]:
    """The :class:`AllanResult` of each channel from its deviations ``adev`` ``(K, c)``."""
    c = adev.shape[1]
    kinds = list(kinds) if kinds is not None else ["accel"] * c
    m = octave_factors(n)
    taus = m / fs
    out = []
    for j in range(c):
        ok = adev[:, j] > 0
        t, ad = taus[ok], adev[ok, j]
        if t.size < 3:
            raise InputError(f"channel {names[j]}: expected an Allan deviation at 3 or more "
                             f"averaging times, got {t.size} (the record of {n} samples is too "
                             f"short or too coarsely quantised)", column=names[j])
        N, B, tmin, K, N_sd, B_sd = _terms(t, ad, m[ok], n)
        out.append(AllanResult(names[j], kinds[j], t, ad, N, B, tmin, K,
                               noise_density_sd=N_sd, bias_instability_sd=B_sd))
    return out


def profile_values(results: list[AllanResult]) -> dict:
    """The measured terms as profile keys, per kind: ``{"accel": {...}, "gyro": {...}}``.

    Per-axis values are written as 3 numbers when there are three channels of a kind, else
    the largest (the worst axis). Terms the record could not show are left out.
    """
    keys = {"accel": ("noise_density_m_s2_rt_hz", "bias_instability_m_s2",
                      "bias_random_walk_m_s3_rt_hz"),
            "gyro": ("noise_density_rad_s_rt_hz", "bias_instability_rad_s",
                     "bias_random_walk_rad_s2_rt_hz")}
    out: dict = {}
    for kind, (kn, kb, kk) in keys.items():
        rs = [r for r in results if r.kind == kind]
        if not rs:
            continue
        table = {}
        for key, attr in ((kn, "noise_density"), (kb, "bias_instability"),
                          (kk, "rate_random_walk")):
            vals = [getattr(r, attr) for r in rs]
            if not all(np.isfinite(vals)):
                continue
            table[key] = [float(v) for v in vals] if len(vals) == 3 else float(max(vals))
        out[kind] = table
    return out
