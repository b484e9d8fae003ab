"""Per-window spectra: windows, Welch, the noise-floor cut-off, the band-limited heave series.

Every function here works on a stack of windows at once, ``(m, n)``: ``m`` windows of ``n``
samples, time on the last axis (the windows are views of one record, see
:func:`window_starts`). The steps, and their settings in :class:`WaveOptions`:

1. **Welch** (:func:`scipy.signal.welch` / :func:`scipy.signal.csd`) on each window: Hann
   taper, ``segment_s`` long segments (default 200 s: 0.005 Hz bins, as a Datawell
   Waverider's), ``segment_overlap`` 0.75 (the squared Hann tapers then add up to a constant,
   so that every sample but those of the window's first and last 0.75 segment weighs the
   same), a linear trend removed per segment, one-sided density. Then a running mean over
   ``smooth_bins`` bins (3 by default), which triples the degrees of freedom of the estimate
   at the price of resolution.
2. **Cut-off** (:func:`noise_cutoff`): the accelerometer's noise floor ``N`` is the median of
   the *acceleration* spectrum ``S_a = omega^4 S`` below the band (from two bins above zero
   up to ``band_hz[0]``, at least two bins), where the waves' acceleration vanishes. Lifted
   by ``1 / omega^4`` it rises towards low frequencies and would read as swell; the cut-off
   ``f_low`` is the lowest frequency reached going down from the acceleration peak while
   ``S_a >= snr * N`` (default ``snr = 2``: the waves' acceleration equals the noise
   there). Bins below ``f_low`` are set to zero.
3. **Heave series** (:func:`band_series`): each window, extended on both sides by
   ``margin_s`` of the neighbouring samples (mirrored at the ends of the record), is
   detrended, tapered over the extensions only, transformed, kept in ``[f_low, f_high]``
   and, for an acceleration, divided by ``-omega^2``. The window's part of the inverse
   transform is the band-limited heave used for the zero-crossing statistics, and its
   variance (Parseval) is the ``m0`` the spectrum is scaled to (see :mod:`.seastate`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from inscomp.errors import ConfigError

__all__ = ["WaveOptions", "QUANTITIES", "window_starts", "welch_spectra", "cross_spectra",
           "segment_ffts", "welch_from_ffts", "smooth", "noise_cutoff", "band_series"]

#: What the vertical (and horizontal) input holds: displacement [m] or acceleration [m/s^2].
QUANTITIES = ("displacement", "acceleration")


def _positive(name, v, *, allow_none=False):
    if v is None and allow_none:
        return None
    if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)) or \
            not np.isfinite(v) or v <= 0:
        raise ConfigError(f"{name}: expected a number > 0, got {v!r}")
    return float(v)


@dataclass(frozen=True, kw_only=True)
class WaveOptions:
    """Settings of the sea-state analysis (see the module docstring for each step).

    Parameters
    ----------
    window_s : float
        Length of one sea-state window [s] (default 1200 s, 20 min).
    overlap : float
        Overlap of consecutive windows, a fraction in ``[0, 1)`` (0: end to end).
    band_hz : (float, float)
        Frequency band ``(lo, hi)`` of the parameters [Hz] (default 0.03-0.8 Hz, Spotter's).
    segment_s : float, optional
        Welch segment length [s]; default ``min(200 s, window_s)``.
    segment_overlap : float
        Overlap of the Welch segments, a fraction in ``[0, 1)`` (default 0.75).
    smooth_bins : int
        Width of the running mean over frequency bins (odd, >= 1; 1: none).
    snr : float
        Ratio of the acceleration spectrum to its noise floor at the cut-off (> 1).
    f_low_hz : float, optional
        A fixed low-frequency cut-off [Hz] instead of the automatic one.
    margin_s : float
        Samples each side of a window used (tapered) for the heave series [s] (>= 0).
    n_directions : int
        Direction bins of the directional spectrum (``360 / n`` degrees each).

    Raises
    ------
    ConfigError
        A value outside its domain, naming it.
    """

    window_s: float = 1200.0
    overlap: float = 0.0
    band_hz: tuple = (0.03, 0.8)
    segment_s: float | None = None
    segment_overlap: float = 0.75
    smooth_bins: int = 3
    snr: float = 2.0
    f_low_hz: float | None = None
    margin_s: float = 60.0
    n_directions: int = 36

    def __post_init__(self):
        w = _positive("window_s", self.window_s)
        for name in ("overlap", "segment_overlap"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not 0.0 <= v < 1.0:
                raise ConfigError(f"{name}: expected a fraction in [0, 1), got {v!r}")
            object.__setattr__(self, name, float(v))
        try:
            lo, hi = (float(x) for x in self.band_hz)
        except (TypeError, ValueError):
            raise ConfigError(f"band_hz: expected two frequencies (lo, hi) [Hz], got "
                              f"{self.band_hz!r}") from None
        if not (np.isfinite(lo) and np.isfinite(hi) and 0.0 < lo < hi):
            raise ConfigError(f"band_hz: expected 0 < lo < hi [Hz], got {self.band_hz!r}")
        seg = min(200.0, w) if self.segment_s is None else _positive("segment_s",
                                                                      self.segment_s)
        if seg > w:
            raise ConfigError(f"segment_s: expected a Welch segment no longer than the window "
                              f"({w:g} s), got {seg:g} s")
        k = self.smooth_bins
        if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or k < 1 or k % 2 == 0:
            raise ConfigError(f"smooth_bins: expected an odd integer >= 1, got {k!r}")
        snr = _positive("snr", self.snr)
        if snr <= 1.0:
            raise ConfigError(f"snr: expected a ratio > 1, got {snr!r}")
        f_low = _positive("f_low_hz", self.f_low_hz, allow_none=True)
        if f_low is not None and not lo <= f_low < hi:
            raise ConfigError(f"f_low_hz: expected a cut-off inside the band {lo:g}-{hi:g} Hz, "
                              f"got {f_low:g} Hz")
        m = self.margin_s
        if isinstance(m, bool) or not isinstance(m, (int, float)) or not np.isfinite(m) or m < 0:
            raise ConfigError(f"margin_s: expected a number >= 0, got {m!r}")
        nd = self.n_directions
        if isinstance(nd, bool) or not isinstance(nd, (int, np.integer)) or nd < 4:
            raise ConfigError(f"n_directions: expected an integer >= 4, got {nd!r}")
        object.__setattr__(self, "window_s", w)
        object.__setattr__(self, "band_hz", (lo, hi))
        object.__setattr__(self, "segment_s", seg)
        object.__setattr__(self, "smooth_bins", int(k))
        object.__setattr__(self, "snr", snr)
        object.__setattr__(self, "f_low_hz", f_low)
        object.__setattr__(self, "margin_s", float(m))
        object.__setattr__(self, "n_directions", int(nd))

    def as_dict(self) -> dict:
        """The settings as plain values (for reports and file attributes)."""
        return {"window_s": self.window_s, "overlap": self.overlap,
                "band_hz": list(self.band_hz), "segment_s": self.segment_s,
                "segment_overlap": self.segment_overlap, "taper": "hann",
                "detrend": "linear per segment", "smooth_bins": self.smooth_bins,
                "snr": self.snr, "f_low_hz": self.f_low_hz, "margin_s": self.margin_s,
                "n_directions": self.n_directions}


def window_starts(n: int, fs: float, options: WaveOptions) -> tuple[np.ndarray, int]:
    """First sample of each window and the samples per window.

    Parameters
    ----------
    n : int
        Samples in the record.
    fs : float
        Sample rate [Hz].
    options : WaveOptions

    Returns
    -------
    starts : (m,) ndarray of int
        Windows start at the first sample and follow every ``window_s * (1 - overlap)``;
        only whole windows are kept (``m`` may be 0).
    n_window : int
        Samples per window.
    """
    n_win = int(round(options.window_s * fs))
    step = max(1, int(round(n_win * (1.0 - options.overlap))))
    if n < n_win:
        return np.zeros(0, dtype=np.int64), n_win
    return np.arange(0, n - n_win + 1, step, dtype=np.int64), n_win


def _segment(fs: float, options: WaveOptions) -> tuple[int, int]:
    nper = int(round(options.segment_s * fs))
    return nper, int(round(nper * options.segment_overlap))


def welch_spectra(x: np.ndarray, fs: float, options: WaveOptions):
    """One-sided Welch power spectral density of each window.

    Parameters
    ----------
    x : (m, n) ndarray
        Windows [u] (time on the last axis).
    fs : float
        Sample rate [Hz].
    options : WaveOptions

    Returns
    -------
    f : (k,) ndarray
        Frequencies [Hz], uniform from 0.
    S : (m, k) ndarray
        Density [u^2/Hz].
    """
    from scipy.signal import welch

    nper, nover = _segment(fs, options)
    return welch(x, fs=fs, window="hann", nperseg=nper, noverlap=nover, detrend="linear",
                 scaling="density", axis=-1)


def cross_spectra(x: np.ndarray, y: np.ndarray, fs: float, options: WaveOptions) -> np.ndarray:
    """One-sided Welch cross-spectral density ``conj(X) Y`` of each pair of windows.

    Parameters
    ----------
    x, y : (m, n) ndarray
        Windows [u], [v].
    fs : float
        Sample rate [Hz].
    options : WaveOptions

    Returns
    -------
    (m, k) complex ndarray
        [u v / Hz], on the frequencies of :func:`welch_spectra`.
    """
    from scipy.signal import csd

    nper, nover = _segment(fs, options)
    return csd(x, y, fs=fs, window="hann", nperseg=nper, noverlap=nover, detrend="linear",
               scaling="density", axis=-1)[1]


def segment_ffts(x: np.ndarray, fs: float, options: WaveOptions):
    """The Welch segments' transforms of each window, once, for all its (cross-)spectra.

    The same segments, linear detrend, Hann taper and scaling as :func:`welch_spectra`
    (``scipy.signal.welch``), whose linear detrend (a least-squares fit per segment) costs
    twenty times the transforms: here the trend is removed by one projection of all
    segments on the centred time. :func:`welch_from_ffts` of two of these equals
    :func:`cross_spectra` (and of one, :func:`welch_spectra`) to rounding
    (``tests/waves/test_spectra_parameters.py``).

    Parameters
    ----------
    x : (m, n) ndarray
        Windows [u].
    fs : float
        Sample rate [Hz].
    options : WaveOptions

    Returns
    -------
    f : (k,) ndarray
        Frequencies [Hz].
    X : (m, s, k) complex ndarray
        Transforms of the ``s`` segments, scaled so that ``welch_from_ffts(X, X)`` is the
        one-sided density [u^2/Hz].
    """
    from numpy.lib.stride_tricks import sliding_window_view

    nper, nover = _segment(fs, options)
    step = nper - nover
    seg = sliding_window_view(x, nper, axis=-1)[..., ::step, :]
    tt = np.arange(nper, dtype=np.float64) - 0.5 * (nper - 1)
    y = seg - seg.mean(axis=-1, keepdims=True)          # the one copy of the segments
    y -= ((y @ tt) / (tt @ tt))[..., None] * tt
    # scipy's get_window("hann", nper): the periodic Hann window (scipy.signal itself costs
    # a second of imports)
    w = 0.5 - 0.5 * np.cos(2.0 * np.pi * np.arange(nper) / nper)
    y *= w
    X = np.fft.rfft(y, axis=-1)
    X *= np.sqrt(1.0 / (fs * np.sum(w * w)))
    return np.fft.rfftfreq(nper, 1.0 / fs), X


def welch_from_ffts(X: np.ndarray, Y: np.ndarray, nper: int | None = None) -> np.ndarray:
    """One-sided Welch (cross-)density ``conj(X) Y``, averaged over segments.

    Parameters
    ----------
    X, Y : (m, s, k) complex ndarray
        From :func:`segment_ffts` (the same windows and settings).
    nper : int, optional
        Segment length in samples (to know whether the last bin is the Nyquist one; default:
        even, ``2 (k - 1)``).

    Returns
    -------
    (m, k) complex ndarray
    """
    P = np.mean(np.conj(X) * Y, axis=-2)
    k = P.shape[-1]
    n = 2 * (k - 1) if nper is None else nper
    hi = k - 1 if n % 2 == 0 else k
    P[..., 1:hi] *= 2.0
    return P


def smooth(S: np.ndarray, bins: int) -> np.ndarray:
    """Running mean over ``bins`` frequency bins (last axis), shorter at the ends.

    Parameters
    ----------
    S : (..., k) ndarray
        Spectra (real or complex).
    bins : int
        Odd width (1: a copy).

    Returns
    -------
    (..., k) ndarray
    """
    if bins == 1:
        return S.copy()
    h = bins // 2
    k = S.shape[-1]
    c = np.cumsum(np.concatenate([np.zeros(S.shape[:-1] + (1,), S.dtype), S], axis=-1),
                  axis=-1)
    lo = np.clip(np.arange(k) - h, 0, k)
    hi = np.clip(np.arange(k) + h + 1, 0, k)
    return (c[..., hi] - c[..., lo]) / (hi - lo)


def noise_cutoff(f: np.ndarray, S_a: np.ndarray, band_hz, snr: float):
    """Low-frequency cut-off where the acceleration spectrum meets its noise floor.

    Parameters
    ----------
    f : (k,) ndarray
        Frequencies [Hz], uniform from 0.
    S_a : (m, k) ndarray
        Acceleration spectra [(m/s^2)^2/Hz] (``omega^4`` times a displacement spectrum).
    band_hz : (float, float)
        Band [Hz].
    snr : float
        Ratio of ``S_a`` to the floor that marks the cut-off.

    Returns
    -------
    f_low : (m,) ndarray
        Cut-off [Hz], at least ``band_hz[0]`` and two bins (the band's lower limit where no
        floor could be estimated). The floor is taken from the bins from ``2 df`` up to the
        band, or up to ``4 df`` where the band starts lower.
    floor : (m,) ndarray
        Noise floor [(m/s^2)^2/Hz] (NaN where not estimated).
    """
    m = S_a.shape[0]
    df = f[1] - f[0]
    lo, hi = band_hz
    eps = 1e-9 * df
    # the lowest two bins are shaped by the per-segment detrend: never below 2 df
    below = (f >= 2.0 * df - eps) & (f < max(lo, 4.0 * df) - eps)
    inb = np.flatnonzero((f >= max(lo, 2.0 * df) - eps) & (f <= hi + eps))
    if inb.size == 0:
        return np.full(m, lo), np.full(m, np.nan)
    if np.count_nonzero(below) < 2:
        return np.full(m, f[inb[0]]), np.full(m, np.nan)
    floor = np.median(S_a[:, below], axis=1)
    sub = S_a[:, inb]
    peak = np.argmax(sub, axis=1)
    low = sub < snr * floor[:, None]
    # going down from the peak: the last bin at or below the peak that is under the floor
    idx = np.arange(inb.size)[None, :]
    under = low & (idx < peak[:, None])
    last_under = np.where(under.any(axis=1), inb.size - 1 - np.argmax(under[:, ::-1], axis=1),
                          -1)
    return f[inb[last_under + 1]], floor


def band_series(x: np.ndarray, starts: np.ndarray, n_window: int, fs: float,
                f_low: np.ndarray, f_high: float, *, quantity: str, margin: int) -> np.ndarray:
    """Band-limited displacement of each window, from a displacement or an acceleration.

    Parameters
    ----------
    x : (n,) ndarray
        The whole record [m] or [m/s^2].
    starts : (m,) ndarray of int
        First sample of each window.
    n_window : int
        Samples per window.
    fs : float
        Sample rate [Hz].
    f_low : (m,) ndarray
        Lower edge per window [Hz].
    f_high : float
        Upper edge [Hz].
    quantity : {"displacement", "acceleration"}
    margin : int
        Samples each side (taken from the record, mirrored beyond its ends; at most half a
        window).

    Returns
    -------
    (m, n_window) ndarray
        Displacement in ``[f_low, f_high]`` [m], zero mean.
    """
    if quantity not in QUANTITIES:
        raise ConfigError(f"Expected quantity in {QUANTITIES}, got {quantity!r}")
    pad = max(0, min(int(margin), n_window // 2, x.size - 1))
    n_total = n_window + 2 * pad
    if pad:
        xp = np.pad(x, pad, mode="reflect")
    else:
        xp = x
    idx = starts[:, None] + np.arange(n_total)[None, :]
    y = xp[idx]
    # linear trend out (least squares, all windows at once)
    tt = np.arange(n_total, dtype=np.float64) - 0.5 * (n_total - 1)
    y = y - y.mean(axis=1, keepdims=True)
    y = y - np.outer((y @ tt) / (tt @ tt), tt)
    if pad:
        ramp = 0.5 - 0.5 * np.cos(np.pi * np.arange(pad) / pad)
        w = np.ones(n_total)
        w[:pad] = ramp
        w[n_total - pad:] = ramp[::-1]
        y = y * w
    Y = np.fft.rfft(y, axis=1)
    f = np.fft.rfftfreq(n_total, 1.0 / fs)
    keep = (f[None, :] >= f_low[:, None]) & (f[None, :] <= f_high)
    if quantity == "acceleration":
        gain = np.zeros_like(f)
        gain[1:] = -1.0 / (2.0 * np.pi * f[1:]) ** 2
        Y = Y * gain[None, :]
    Y = np.where(keep, Y, 0.0)
    z = np.fft.irfft(Y, n=n_total, axis=1)[:, pad:pad + n_window]
    return z - z.mean(axis=1, keepdims=True)
