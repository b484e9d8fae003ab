"""Sea-state parameters: spectral moments and periods, the peak, zero-up-crossing waves.

Spectral (a one-sided variance density ``S(f)`` [m^2/Hz] on uniform bins of width ``df``,
zero outside the band; the moments are sums over the bins, ``m_n = sum f^n S df``, the rule
wavespectra uses on a uniform grid):

- ``Hm0 = 4 sqrt(m0)``, ``Tm01 = m0 / m1``, ``Tm02 = sqrt(m0 / m2)``;
- ``Tp = 1 / fp``: ``fp`` is the vertex of the parabola through the largest bin and its two
  neighbours (the "smooth" peak period of SWAN, WAVEWATCH III and wavespectra).

Zero-up-crossing (a heave series ``h(t)`` [m]): a wave runs from one up-crossing to the next,
the crossing times interpolated linearly between samples; its height is the range of ``h``
over it. ``Hmax`` is the largest, ``H1/3`` the mean of the highest third, ``Tz`` the mean
period (first to last crossing over the number of waves).
"""

from __future__ import annotations

import numpy as np

__all__ = ["spectral_moments", "peak_frequency", "spectral_parameters", "zero_crossing"]


def spectral_moments(f: np.ndarray, S: np.ndarray, orders=(0, 1, 2)) -> tuple:
    """Moments ``m_n = sum f^n S df`` of spectra on uniform bins.

    Parameters
    ----------
    f : (k,) ndarray
        Frequencies [Hz], uniform.
    S : (..., k) ndarray
        Densities [m^2/Hz].
    orders : iterable of int

    Returns
    -------
    tuple of (...) ndarray
        ``m_n`` [m^2 Hz^n].
    """
    df = f[1] - f[0]
    return tuple(np.sum(S * f ** n, axis=-1) * df for n in orders)


def peak_frequency(f: np.ndarray, S: np.ndarray) -> np.ndarray:
    """Peak frequency, refined by the parabola through the largest bin and its neighbours.

    Parameters
    ----------
    f : (k,) ndarray
        Frequencies [Hz], uniform.
    S : (m, k) ndarray
        Densities.

    Returns
    -------
    (m,) ndarray
        ``fp`` [Hz]; the bin's own frequency when the largest bin is the first or the last;
        NaN for an all-zero spectrum.
    """
    S = np.atleast_2d(S)
    i = np.argmax(S, axis=1)
    rows = np.arange(S.shape[0])
    inner = (i > 0) & (i < S.shape[1] - 1)
    ic = np.clip(i, 1, S.shape[1] - 2)
    e1, e2, e3 = S[rows, ic - 1], S[rows, ic], S[rows, ic + 1]
    den = e1 - 2.0 * e2 + e3
    with np.errstate(invalid="ignore", divide="ignore"):
        p = np.where(den < 0, 0.5 * (e1 - e3) / den, 0.0)
    df = f[1] - f[0]
    fp = np.where(inner, f[ic] + p * df, f[i])
    return np.where(S[rows, i] > 0, fp, np.nan)


def spectral_parameters(f: np.ndarray, S: np.ndarray) -> dict:
    """``Hm0``, ``Tp``, ``Tm01``, ``Tm02`` of spectra.

    Parameters
    ----------
    f : (k,) ndarray
        Frequencies [Hz], uniform.
    S : (m, k) ndarray
        Densities [m^2/Hz], zero outside the band.

    Returns
    -------
    dict of (m,) ndarray
        ``hm0_m`` [m], ``tp_s``, ``tm01_s``, ``tm02_s`` [s] (NaN for a zero spectrum).
    """
    m0, m1, m2 = spectral_moments(f, S)
    with np.errstate(invalid="ignore", divide="ignore"):
        return {"hm0_m": 4.0 * np.sqrt(m0), "tp_s": 1.0 / peak_frequency(f, S),
                "tm01_s": np.where(m1 > 0, m0 / m1, np.nan),
                "tm02_s": np.where(m2 > 0, np.sqrt(m0 / m2), np.nan)}


def zero_crossing(h: np.ndarray, fs: float) -> dict:
    """Zero-up-crossing statistics of heave series.

    Parameters
    ----------
    h : (m, n) ndarray
        Heave [m], zero mean, one window per row.
    fs : float
        Sample rate [Hz].

    Returns
    -------
    dict of (m,) ndarray
        ``hmax_m``, ``h13_m`` [m], ``tz_s`` [s], ``n_waves`` (NaN, 0 for fewer than two
        up-crossings).
    """
    h = np.atleast_2d(h)
    m = h.shape[0]
    out = {"hmax_m": np.full(m, np.nan), "h13_m": np.full(m, np.nan),
           "tz_s": np.full(m, np.nan), "n_waves": np.zeros(m, dtype=np.int64)}
    for j in range(m):
        x = h[j]
        up = np.flatnonzero((x[:-1] < 0.0) & (x[1:] >= 0.0))
        if up.size < 2:
            continue
        t_cross = (up - x[up] / (x[up + 1] - x[up])) / fs
        hi = np.maximum.reduceat(x, up)[:-1]
        lo = np.minimum.reduceat(x, up)[:-1]
        heights = np.sort(hi - lo)[::-1]
        n = heights.size
        out["hmax_m"][j] = heights[0]
        out["h13_m"][j] = heights[: max(1, n // 3)].mean()
        out["tz_s"][j] = (t_cross[-1] - t_cross[0]) / n
        out["n_waves"][j] = n
    return out
