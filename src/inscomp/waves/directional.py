"""Directional wave parameters from heave and two horizontal displacements (a heave-pitch-roll
or a displacement buoy's "first five": ``S, a1, b1, a2, b2`` per frequency).

Convention: an angle ``theta`` is the direction the waves come **from**, clockwise from the
first horizontal axis towards the second -- from north towards east (degrees true) when the
horizontals are north and east, from the bow towards starboard (relative to the vessel) when
they are surge and sway. The coefficients are the circular moments of the directional
distribution ``D(f, theta)``: ``a1 = <cos theta>``, ``b1 = <sin theta>``, ``a2 = <cos 2
theta>``, ``b2 = <sin 2 theta>`` (Longuet-Higgins et al. 1963; the convention of CDIP's
buoy products). From the Welch spectra ``C_zz``, ``C_xx``, ``C_yy`` and cross-spectra
``C_zx = conj(Z) X`` etc. of vertical ``z`` (up) and horizontals ``x``, ``y`` (displacements,
or accelerations: the common ``-omega^2`` cancels)::

    a1 = Im C_zx / sqrt(C_zz (C_xx + C_yy))      b1 = Im C_zy / sqrt(C_zz (C_xx + C_yy))
    a2 = (C_xx - C_yy) / (C_xx + C_yy)           b2 = 2 Re C_xy / (C_xx + C_yy)

(a wave travelling towards ``theta + pi`` moves a surface particle forward a quarter period
after its crest: ``X = -i cos(theta + pi) Z``, hence the imaginary parts and their sign).
The mean direction and spread at each frequency are ``theta1 = atan2(b1, a1)`` and
``sigma1 = sqrt(2 (1 - r1))``, ``r1 = sqrt(a1^2 + b1^2)`` (Kuik et al. 1988). Over the band:
``Dm = atan2(sum b1 S, sum a1 S)`` and the spread from the energy-weighted ``a1, b1`` in the
same way (wavespectra's ``dm`` and ``dspr``); ``Dp`` is ``theta1`` at the peak bin.

The directional spectrum ``E(f, theta) = S(f) D(f, theta)`` for files uses the maximum
entropy method of Lygre & Krogstad (1986), which reproduces ``a1 .. b2`` exactly.
"""

from __future__ import annotations

import numpy as np

__all__ = ["fourier_coefficients", "direction_parameters", "mem_distribution"]


def fourier_coefficients(C_zz, C_xx, C_yy, C_zx, C_zy, C_xy) -> dict:
    """``a1, b1, a2, b2`` from auto- and cross-spectra.

    Parameters
    ----------
    C_zz, C_xx, C_yy : (m, k) ndarray
        Auto-spectra of vertical and horizontals [u^2/Hz].
    C_zx, C_zy, C_xy : (m, k) complex ndarray
        Cross-spectra ``conj(Z) X``, ``conj(Z) Y``, ``conj(X) Y`` [u^2/Hz].

    Returns
    -------
    dict of (m, k) ndarray
        ``a1, b1, a2, b2`` (dimensionless; 0 where a spectrum vanishes).
    """
    hh = C_xx + C_yy
    with np.errstate(invalid="ignore", divide="ignore"):
        norm1 = np.sqrt(C_zz * hh)
        a1 = np.where(norm1 > 0, np.imag(C_zx) / norm1, 0.0)
        b1 = np.where(norm1 > 0, np.imag(C_zy) / norm1, 0.0)
        a2 = np.where(hh > 0, (C_xx - C_yy) / hh, 0.0)
        b2 = np.where(hh > 0, 2.0 * np.real(C_xy) / hh, 0.0)
    return {"a1": a1, "b1": b1, "a2": a2, "b2": b2}


def direction_parameters(f, S, a1, b1) -> dict:
    """Peak and mean direction and spread over the band.

    Parameters
    ----------
    f : (k,) ndarray
        Frequencies [Hz].
    S : (m, k) ndarray
        Frequency spectra [m^2/Hz], zero outside the band.
    a1, b1 : (m, k) ndarray
        First-order coefficients.

    Returns
    -------
    dict of (m,) ndarray
        ``dp_rad``, ``dm_rad`` in ``[0, 2 pi)`` and ``spread_rad`` (NaN for a zero spectrum).
    """
    A = np.sum(a1 * S, axis=-1)
    B = np.sum(b1 * S, axis=-1)
    E = np.sum(S, axis=-1)
    i = np.argmax(S, axis=-1)
    rows = np.arange(S.shape[0])
    with np.errstate(invalid="ignore", divide="ignore"):
        r = np.hypot(A, B) / E
        dm = np.mod(np.arctan2(B, A), 2.0 * np.pi)
        dp = np.mod(np.arctan2(b1[rows, i], a1[rows, i]), 2.0 * np.pi)
        spread = np.sqrt(2.0 * np.clip(1.0 - r, 0.0, None))
    bad = ~(E > 0)
    return {"dp_rad": np.where(bad, np.nan, dp), "dm_rad": np.where(bad, np.nan, dm),
            "spread_rad": np.where(bad, np.nan, spread)}


def mem_distribution(a1, b1, a2, b2, theta) -> np.ndarray:
    """Directional distribution by the maximum entropy method (Lygre & Krogstad 1986).

    Parameters
    ----------
    a1, b1, a2, b2 : (...) ndarray
        Coefficients (the same shape).
    theta : (d,) ndarray
        Directions [rad], the convention of the coefficients.

    Returns
    -------
    (..., d) ndarray
        ``D(theta)`` [1/rad], integrating to 1 over the circle.
    """
    c1 = np.asarray(a1) + 1j * np.asarray(b1)
    c2 = np.asarray(a2) + 1j * np.asarray(b2)
    # keep the estimate inside the realisable set (noise can push |c1| to 1)
    r1 = np.abs(c1)
    c1 = np.where(r1 > 0.995, c1 * 0.995 / np.maximum(r1, 1e-300), c1)
    phi1 = (c1 - c2 * np.conj(c1)) / (1.0 - np.abs(c1) ** 2)
    phi2 = c2 - c1 * phi1
    e1 = np.exp(-1j * np.asarray(theta))
    num = np.real(1.0 - phi1 * np.conj(c1) - phi2 * np.conj(c2))[..., None]
    den = np.abs(1.0 - phi1[..., None] * e1 - phi2[..., None] * e1 ** 2) ** 2
    D = np.abs(num) / (2.0 * np.pi * np.maximum(den, 1e-12))
    return D
