"""``frames``: the NED-to-ECEF rotation, against the geometry of the WGS84 ellipsoid."""

import numpy as np
import pytest

from inscomp.constants import WGS84_A, WGS84_E2
from inscomp.frames import C_en


def _ecef(lat, lon, h):
    """Geodetic to ECEF [m], written out here from the ellipsoid's two constants."""
    n = WGS84_A / np.sqrt(1.0 - WGS84_E2 * np.sin(lat) ** 2)
    return np.array([(n + h) * np.cos(lat) * np.cos(lon), (n + h) * np.cos(lat) * np.sin(lon),
                     (n * (1.0 - WGS84_E2) + h) * np.sin(lat)])


def test_the_axes_at_the_origin_and_at_the_pole():
    np.testing.assert_array_equal(C_en(0.0, 0.0), [[0, 0, -1], [0, 1, 0], [1, 0, 0]])
    # at the north pole the down axis is -z, whatever the longitude
    np.testing.assert_allclose(C_en(np.pi / 2, 0.7)[:, 2], [0, 0, -1], atol=1e-16)


def test_a_rotation_for_every_point(rng):
    lat = rng.uniform(-np.pi / 2, np.pi / 2, 200)
    lon = rng.uniform(-np.pi, np.pi, 200)
    C = C_en(lat, lon)
    assert C.shape == (200, 3, 3)
    np.testing.assert_allclose(C.transpose(0, 2, 1) @ C, np.broadcast_to(np.eye(3), C.shape),
                               atol=1e-15)
    np.testing.assert_allclose(np.linalg.det(C), 1.0, atol=1e-15)   # right-handed


@pytest.mark.parametrize("lat_deg, lon_deg", [(48.1, 11.6), (-33.9, 151.2), (89.9, -120.0)])
def test_the_axes_follow_the_ellipsoid(lat_deg, lon_deg):
    """Down is the ellipsoid's inward normal, north the direction of growing latitude, east of
    growing longitude (finite differences of the geodetic-to-ECEF map: 1e-9 rad, 1 m down)."""
    lat, lon, h = np.deg2rad(lat_deg), np.deg2rad(lon_deg), 500.0
    C = C_en(lat, lon)
    r = _ecef(lat, lon, h)
    for column, step in ((2, _ecef(lat, lon, h - 1.0) - r), (0, _ecef(lat + 1e-9, lon, h) - r),
                         (1, _ecef(lat, lon + 1e-9, h) - r)):
        np.testing.assert_allclose(step / np.linalg.norm(step), C[:, column], atol=1e-6)
