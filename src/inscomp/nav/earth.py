"""WGS84 Earth model for navigation: radii, Earth rate, normal gravity, frame conversions.

Frames and units follow the package conventions page (:mod:`inscomp`): latitude ``lat``
and longitude ``lon`` in radians, ellipsoidal height ``height`` in metres, ``n`` the local
North-East-Down frame at the point, ``e`` ECEF.

Radii (the thesis writes a single ``R``; the navigation equations need both)::

    R_N = a / sqrt(1 - e^2 sin^2 lat)                  prime vertical (east-west)
    R_M = a (1 - e^2) / (1 - e^2 sin^2 lat)^(3/2)      meridian (north-south)

so that ``d lat/dt = v_N / (R_M + h)`` and ``d lon/dt = v_E / ((R_N + h) cos lat)``.

Normal gravity on the ellipsoid (Somigliana, closed form) and above it (the second-order
expansion of NIMA TR8350.2 eq. 4-3)::

    gamma_0 = gamma_e (1 + k sin^2 lat) / sqrt(1 - e^2 sin^2 lat)
    gamma   = gamma_0 [1 - 2/a (1 + f + m - 2 f sin^2 lat) h + 3 h^2 / a^2]

It is the magnitude of gravity (gravitation plus the centrifugal term of the Earth's
rotation), directed along the ellipsoid normal: ``g_n = [0, 0, gamma]``. The deflection of
the vertical and the north component of normal gravity above the ellipsoid (below
``1e-8 h`` m/s^2) are neglected.

Conversions between geodetic, ECEF and local NED coordinates are done by :mod:`pymap3d`
(on WGS84, radians); they are vectorised and NaN in gives NaN out.
"""

from __future__ import annotations

import numpy as np

from inscomp.constants import (
    GAMMA_E,
    GM,
    K_SOMIGLIANA,
    M_RATIO,
    OMEGA_IE,
    WGS84_A,
    WGS84_B,
    WGS84_E2,
    WGS84_F,
)
from inscomp.frames import C_en

__all__ = [
    "A", "F", "B", "E2", "OMEGA_IE", "GM", "GAMMA_E", "K_SOMIGLIANA", "M_RATIO",
    "principal_radii", "normal_gravity", "normal_gravity_gradient", "gravity_n", "omega_ie_n",
    "omega_en_n", "geodetic2ecef", "ecef2geodetic", "geodetic2ned", "ned2geodetic", "C_en",
    "ned_to_dlla", "dlla_to_ned", "Unwrap",
]

# WGS84 under the names of this module (the numbers live in inscomp.constants)
A, F, B, E2 = WGS84_A, WGS84_F, WGS84_B, WGS84_E2


def _ellipsoid():
    import pymap3d

    return pymap3d.Ellipsoid.from_name("wgs84")


def principal_radii(lat):
    """Meridian and prime-vertical radii of curvature.

    Parameters
    ----------
    lat : float or (n,) array_like
        Geodetic latitude [rad].

    Returns
    -------
    R_M, R_N : float or (n,) ndarray
        Meridian radius (north-south curvature) and prime-vertical radius (east-west) [m].
    """
    s2 = np.sin(lat) ** 2
    w = 1.0 - E2 * s2
    R_N = A / np.sqrt(w)
    R_M = A * (1.0 - E2) / (w * np.sqrt(w))
    return R_M, R_N


def _somigliana(lat):
    """Surface normal gravity (Somigliana) and the first-order height coefficient [1/m]."""
    s2 = np.sin(lat) ** 2
    g0 = GAMMA_E * (1.0 + K_SOMIGLIANA * s2) / np.sqrt(1.0 - E2 * s2)
    return g0, 2.0 / A * (1.0 + F + M_RATIO - 2.0 * F * s2)


def normal_gravity(lat, height):
    """Magnitude of WGS84 normal gravity at a latitude and ellipsoidal height.

    Parameters
    ----------
    lat : float or (n,) array_like
        Geodetic latitude [rad].
    height : float or (n,) array_like
        Ellipsoidal height [m]; the expansion holds to a few tens of kilometres.

    Returns
    -------
    float or (n,) ndarray
        Normal gravity ``gamma`` [m/s^2] (gravitation plus centrifugal acceleration).
    """
    g0, c1 = _somigliana(lat)
    h = np.asarray(height, dtype=np.float64)
    return g0 * (1.0 - c1 * h + 3.0 * h * h / A ** 2)


def normal_gravity_gradient(lat, height):
    """Vertical gradient ``d gamma / d h`` of normal gravity [1/s^2] (about -3.09e-6).

    Parameters
    ----------
    lat : float or (n,) array_like
        Geodetic latitude [rad].
    height : float or (n,) array_like
        Ellipsoidal height [m].

    Returns
    -------
    float or (n,) ndarray
        Derivative of :func:`normal_gravity` with respect to height [m/s^2 per m].
    """
    g0, c1 = _somigliana(lat)
    return g0 * (-c1 + 6.0 * np.asarray(height) / A ** 2)


def gravity_n(lat, height):
    """Normal gravity vector in the local NED frame.

    Parameters
    ----------
    lat : float or (n,) array_like
        Geodetic latitude [rad].
    height : float or (n,) array_like
        Ellipsoidal height [m].

    Returns
    -------
    (3,) or (n, 3) ndarray
        ``[0, 0, gamma]`` [m/s^2] (gravity points down).
    """
    g = np.asarray(normal_gravity(lat, height), dtype=np.float64)
    out = np.zeros(g.shape + (3,))
    out[..., 2] = g
    return out


def omega_ie_n(lat):
    """Earth rotation rate expressed in the local NED frame.

    Parameters
    ----------
    lat : float or (n,) array_like
        Geodetic latitude [rad].

    Returns
    -------
    (3,) or (n, 3) ndarray
        ``[Omega cos lat, 0, -Omega sin lat]`` [rad/s].
    """
    lat = np.asarray(lat, dtype=np.float64)
    out = np.zeros(lat.shape + (3,))
    out[..., 0] = OMEGA_IE * np.cos(lat)
    out[..., 2] = -OMEGA_IE * np.sin(lat)
    return out


def omega_en_n(lat, height, v_n):
    """Transport rate: angular rate of the NED frame relative to the Earth, in NED.

    Parameters
    ----------
    lat : float or (n,) array_like
        Geodetic latitude [rad].
    height : float or (n,) array_like
        Ellipsoidal height [m].
    v_n : (3,) or (n, 3) array_like
        Velocity relative to the Earth in NED [m/s].

    Returns
    -------
    (3,) or (n, 3) ndarray
        ``[v_E/(R_N+h), -v_N/(R_M+h), -v_E tan(lat)/(R_N+h)]`` [rad/s].
    """
    v_n = np.asarray(v_n, dtype=np.float64)
    R_M, R_N = principal_radii(lat)
    out = np.empty(np.broadcast_shapes(np.shape(lat), v_n.shape[:-1]) + (3,))
    out[..., 0] = v_n[..., 1] / (R_N + height)
    out[..., 1] = -v_n[..., 0] / (R_M + height)
    out[..., 2] = -v_n[..., 1] * np.tan(lat) / (R_N + height)
    return out


def geodetic2ecef(lat, lon, height):
    """Geodetic coordinates to ECEF position (pymap3d, WGS84).

    Parameters
    ----------
    lat, lon : float or (n,) array_like
        Geodetic latitude and longitude [rad].
    height : float or (n,) array_like
        Ellipsoidal height [m].

    Returns
    -------
    (3,) or (n, 3) ndarray
        ``r_e`` [m]. NaN in any input gives NaN in that row.
    """
    import pymap3d

    x, y, z = pymap3d.geodetic2ecef(np.asarray(lat, float), np.asarray(lon, float),
                                    np.asarray(height, float), _ellipsoid(), deg=False)
    return np.stack(np.broadcast_arrays(x, y, z), axis=-1)


def ecef2geodetic(r_e):
    """ECEF position to geodetic coordinates (pymap3d, WGS84, non-iterative).

    Parameters
    ----------
    r_e : (3,) or (n, 3) array_like
        ECEF position [m].

    Returns
    -------
    lat, lon : float or (n,) ndarray
        Geodetic latitude [rad] in [-pi/2, pi/2] and longitude [rad] in (-pi, pi].
    height : float or (n,) ndarray
        Ellipsoidal height [m]. NaN in gives NaN out.
    """
    import pymap3d

    r_e = np.asarray(r_e, dtype=np.float64)
    with np.errstate(invalid="ignore"):
        lat, lon, h = pymap3d.ecef2geodetic(r_e[..., 0], r_e[..., 1], r_e[..., 2], _ellipsoid(),
                                            deg=False)
    bad = ~np.all(np.isfinite(r_e), axis=-1)
    lat, lon, h = (np.where(bad, np.nan, np.asarray(v, float)) for v in (lat, lon, h))
    if r_e.ndim == 1:
        return float(lat), float(lon), float(h)
    return lat, lon, h


def geodetic2ned(lat, lon, height, lat0, lon0, height0):
    """Geodetic coordinates to local NED coordinates about an origin (pymap3d).

    Parameters
    ----------
    lat, lon : float or (n,) array_like
        Geodetic latitude and longitude of the points [rad].
    height : float or (n,) array_like
        Ellipsoidal height of the points [m].
    lat0, lon0 : float
        Origin latitude and longitude [rad].
    height0 : float
        Origin ellipsoidal height [m].

    Returns
    -------
    (3,) or (n, 3) ndarray
        ``r_n`` [m]: north, east, down of each point in the origin's tangent frame (a
        Cartesian frame, not a curvilinear one).
    """
    import pymap3d

    n, e, d = pymap3d.geodetic2ned(np.asarray(lat, float), np.asarray(lon, float),
                                   np.asarray(height, float), lat0, lon0, height0, _ellipsoid(),
                                   deg=False)
    return np.stack(np.broadcast_arrays(n, e, d), axis=-1)


def ned2geodetic(r_n, lat0, lon0, height0):
    """Local NED coordinates about an origin to geodetic coordinates (pymap3d).

    Parameters
    ----------
    r_n : (3,) or (n, 3) array_like
        North, east, down [m] in the origin's tangent frame.
    lat0, lon0 : float
        Origin latitude and longitude [rad].
    height0 : float
        Origin ellipsoidal height [m].

    Returns
    -------
    lat, lon, height : float or (n,) ndarray
        Geodetic latitude, longitude [rad] (longitude in (-pi, pi]) and height [m].
    """
    r_n = np.asarray(r_n, dtype=np.float64)
    r_e = geodetic2ecef(lat0, lon0, height0) + r_n @ C_en(lat0, lon0).T
    return ecef2geodetic(r_e)


def dlla_to_ned(dlat, dlon, dheight, lat, height):
    """Small geodetic differences to north, east, down metres (curvilinear, first order).

    Parameters
    ----------
    dlat, dlon : float or (n,) array_like
        Differences of latitude and longitude [rad].
    dheight : float or (n,) array_like
        Difference of height [m].
    lat : float or (n,) array_like
        Latitude where the difference is taken [rad].
    height : float or (n,) array_like
        Height where the difference is taken [m].

    Returns
    -------
    (3,) or (n, 3) ndarray
        ``[(R_M+h) dlat, (R_N+h) cos(lat) dlon, -dh]`` [m].
    """
    R_M, R_N = principal_radii(lat)
    dlon = np.asarray(dlon, dtype=np.float64)
    # wrap across the dateline without touching small values (wrapping costs precision)
    dlon = np.where(np.abs(dlon) > np.pi, (dlon + np.pi) % (2 * np.pi) - np.pi, dlon)
    return np.stack(np.broadcast_arrays((R_M + height) * dlat,
                                        (R_N + height) * np.cos(lat) * dlon,
                                        -np.asarray(dheight, float)), axis=-1)


def ned_to_dlla(dr_n, lat, height):
    """Inverse of :func:`dlla_to_ned`: north, east, down metres to geodetic differences.

    Parameters
    ----------
    dr_n : (3,) or (n, 3) array_like
        Small displacement in NED [m].
    lat : float or (n,) array_like
        Latitude [rad].
    height : float or (n,) array_like
        Height [m].

    Returns
    -------
    dlat, dlon : float or (n,) ndarray
        [rad].
    dheight : float or (n,) ndarray
        [m].
    """
    dr_n = np.asarray(dr_n, dtype=np.float64)
    R_M, R_N = principal_radii(lat)
    return (dr_n[..., 0] / (R_M + height), dr_n[..., 1] / ((R_N + height) * np.cos(lat)),
            -dr_n[..., 2])


class Unwrap:
    """:func:`numpy.unwrap` (period 2 pi) of a series of angles given in consecutive pieces:
    each call returns its piece of the whole series' unwrapped values, the same bits (the
    correction is summed on from the piece before, in the order ``np.unwrap`` sums it).

    ``unwrap = Unwrap(); np.concatenate([unwrap(p) for p in pieces])`` equals
    ``np.unwrap(np.concatenate(pieces))``.
    """

    def __init__(self):
        self._last = None        # the last angle of the piece before [rad]
        self._sum = 0.0          # the correction summed so far [rad]

    def __call__(self, p) -> np.ndarray:
        """The unwrapped values of the next piece ``p`` (k,) [rad]."""
        p = np.asarray(p, dtype=np.float64)
        if p.size == 0:
            return p.copy()
        head = p[:1] if self._last is None else np.array([self._last])
        dd = np.diff(np.concatenate([head, p]))
        ddmod = np.mod(dd + np.pi, 2 * np.pi) - np.pi
        np.copyto(ddmod, np.pi, where=(ddmod == -np.pi) & (dd > 0))
        correct = ddmod - dd
        np.copyto(correct, 0, where=np.abs(dd) < np.pi)
        total = np.cumsum(np.concatenate([[self._sum], correct]))[1:]
        up = p + total
        if self._last is None:
            up[0] = p[0]
        self._last, self._sum = float(p[-1]), float(total[-1])
        return up
