"""WGS84 Earth model: radii, normal gravity, rates, conversions (poles, dateline, NaN)."""

import numpy as np
import pytest

from inscomp.nav import earth


def test_radii_at_equator_and_pole():
    R_M, R_N = earth.principal_radii(0.0)
    assert abs(R_N - earth.A) < 1e-6  # m
    assert abs(R_M - earth.A * (1 - earth.E2)) < 1e-6  # m
    R_M, R_N = earth.principal_radii(np.pi / 2)
    assert abs(R_N - earth.A ** 2 / earth.B) < 1e-6  # m: both radii meet at the pole
    assert abs(R_M - earth.A ** 2 / earth.B) < 1e-6  # m


def test_somigliana_reference_values():
    assert abs(earth.normal_gravity(0.0, 0.0) - 9.7803253359) < 1e-10  # m/s^2 (WGS84 gamma_e)
    assert abs(earth.normal_gravity(np.pi / 2, 0.0) - 9.8321849378) < 1e-9  # m/s^2 (gamma_p)
    # Somigliana's original form with gamma_p (independent of the k-constant form used)
    gp, ge = 9.8321849378, 9.7803253359
    for phi in np.deg2rad([15.0, 45.0, 72.0]):
        c2, s2 = np.cos(phi) ** 2, np.sin(phi) ** 2
        ref = ((earth.A * ge * c2 + earth.B * gp * s2)
               / np.sqrt(earth.A ** 2 * c2 + earth.B ** 2 * s2))
        assert abs(earth.normal_gravity(phi, 0.0) - ref) < 1e-9  # m/s^2
    # free-air gradient about -3.086e-6 1/s^2, and consistent with the formula
    grad = earth.normal_gravity_gradient(np.deg2rad(45.0), 100.0)
    num = (earth.normal_gravity(np.deg2rad(45.0), 100.5) - earth.normal_gravity(np.deg2rad(45.0),
                                                                                 99.5))
    assert abs(grad - num) < 1e-12  # 1/s^2
    assert abs(grad + 3.086e-6) < 5e-9  # 1/s^2


def test_gravity_and_rate_vectors():
    lat = np.array([0.1, -0.7])
    g = earth.gravity_n(lat, np.array([0.0, 1000.0]))
    assert g.shape == (2, 3)
    assert np.all(g[:, :2] == 0)
    w = earth.omega_ie_n(lat)
    assert np.allclose(np.linalg.norm(w, axis=1), earth.OMEGA_IE, rtol=0, atol=1e-18)  # rad/s
    assert np.all(w[:, 1] == 0)


def test_transport_rate_is_the_rotation_of_the_ned_frame():
    # along a trajectory, C_ne(t + dt) C_en(t) = I - [omega_en x] dt to first order
    lat, lon, h = 0.6, 2.0, 300.0
    v_n = np.array([80.0, -60.0, 3.0])
    dt = 1e-3
    R_M, R_N = earth.principal_radii(lat)
    lat1 = lat + v_n[0] / (R_M + h) * dt
    lon1 = lon + v_n[1] / ((R_N + h) * np.cos(lat)) * dt
    D = earth.C_en(lat1, lon1).T @ earth.C_en(lat, lon)
    w = np.array([D[2, 1] - D[1, 2], D[0, 2] - D[2, 0], D[1, 0] - D[0, 1]]) / (2 * dt)
    assert np.allclose(-w, earth.omega_en_n(lat, h, v_n), rtol=1e-3, atol=1e-12)  # rad/s


@pytest.mark.parametrize("lat_deg", [90.0, -90.0, 89.999999, 0.0, 45.0])
@pytest.mark.parametrize("lon_deg", [180.0, -180.0, 179.9999999, -179.9999999, 0.0])
def test_geodetic_ecef_round_trip_poles_and_dateline(lat_deg, lon_deg):
    h = np.array([-100.0, 0.0, 8848.0])
    lat = np.full(3, np.deg2rad(lat_deg))
    lon = np.full(3, np.deg2rad(lon_deg))
    r_e = earth.geodetic2ecef(lat, lon, h)
    lat2, lon2, h2 = earth.ecef2geodetic(r_e)
    assert np.allclose(lat2, lat, rtol=0, atol=1e-12)  # rad
    assert np.allclose(h2, h, rtol=0, atol=1e-6)  # m
    if abs(lat_deg) < 90:
        # longitude wraps at the dateline: compare on the circle
        dlon = np.angle(np.exp(1j * (lon2 - lon)))
        assert np.all(np.abs(dlon) < 1e-12)  # rad


def test_ned_round_trip_across_the_dateline_and_at_the_pole():
    lat0, lon0, h0 = np.deg2rad(10.0), np.deg2rad(179.9999), 50.0
    r_n = np.array([[10.0, 30.0, -2.0], [-500.0, -800.0, 20.0], [0.0, 0.0, 0.0]])
    lat, lon, h = earth.ned2geodetic(r_n, lat0, lon0, h0)
    assert lon[0] < 0  # 30 m east crosses the dateline into negative longitude
    back = earth.geodetic2ned(lat, lon, h, lat0, lon0, h0)
    assert np.allclose(back, r_n, rtol=0, atol=1e-6)  # m
    # at the north pole the NED frame follows lon0
    latp, lonp, hp = earth.ned2geodetic(np.array([-1000.0, 0.0, 0.0]), np.pi / 2, 0.3, 0.0)
    back = earth.geodetic2ned(latp, lonp, hp, np.pi / 2, 0.3, 0.0)
    assert np.allclose(back, [-1000.0, 0.0, 0.0], rtol=0, atol=1e-6)  # m


def test_nan_in_nan_out():
    r_e = earth.geodetic2ecef(np.array([0.1, np.nan]), np.array([0.2, 0.3]), np.array([0.0, 0.0]))
    assert np.all(np.isfinite(r_e[0])) and np.all(np.isnan(r_e[1]))
    lat, lon, h = earth.ecef2geodetic(np.array([[np.nan, 1.0, 2.0], r_e[0]]))
    assert np.isnan(lat[0]) and np.isnan(lon[0]) and np.isnan(h[0])
    assert abs(lat[1] - 0.1) < 1e-12  # rad


def test_small_differences_round_trip():
    lat, h = np.deg2rad(-33.0), 120.0
    d = np.array([[12.0, -7.0, 3.0], [0.0, 1e-3, 0.0]])
    dlat, dlon, dh = earth.ned_to_dlla(d, lat, h)
    back = earth.dlla_to_ned(dlat, dlon, dh, lat, h)
    assert np.allclose(back, d, rtol=0, atol=1e-9)  # m
