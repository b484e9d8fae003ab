"""Frame rotations between ECEF and a local North-East-Down frame, on the base floor.

Both the readers (RTKLIB solutions in ECEF, :mod:`inscomp.io.rtklib`) and navigation
(:mod:`inscomp.nav.earth`) need the rotation; it lives here, below both, once.
"""

from __future__ import annotations

import numpy as np

__all__ = ["C_en"]


def C_en(lat, lon):
    """Direction-cosine matrix from local NED to ECEF (``r_e = C_en @ r_n``).

    Parameters
    ----------
    lat, lon : float or (n,) array_like
        Geodetic latitude and longitude [rad].

    Returns
    -------
    (3, 3) or (n, 3, 3) ndarray
    """
    sl, cl = np.sin(lat), np.cos(lat)
    so, co = np.sin(lon), np.cos(lon)
    out = np.empty(np.broadcast_shapes(np.shape(lat), np.shape(lon)) + (3, 3))
    out[..., 0, 0] = -sl * co
    out[..., 0, 1] = -so
    out[..., 0, 2] = -cl * co
    out[..., 1, 0] = -sl * so
    out[..., 1, 1] = co
    out[..., 1, 2] = -cl * so
    out[..., 2, 0] = cl
    out[..., 2, 1] = 0.0
    out[..., 2, 2] = -sl
    return out
