"""Alignment: levelling, gyrocompassing, its predicted accuracy, static detection, course."""

import numpy as np
import pytest

from inscomp.errors import InputError
from inscomp.nav import align, earth
from inscomp.nav import rotations as sd
from inscomp.sensors.profiles import load_profile


def _static(lat, h, rpy, n=1000, fs=100.0, rng=None, profile=None):
    C = sd.euler_to_dcm(rpy)
    f = np.tile(C.T @ (-earth.gravity_n(lat, h)), (n, 1))
    w = np.tile(C.T @ earth.omega_ie_n(lat), (n, 1))
    if rng is not None:
        f = f + rng.normal(size=f.shape) * profile.accel.noise_density * np.sqrt(fs)
        w = w + rng.normal(size=w.shape) * profile.gyro.noise_density * np.sqrt(fs)
    return np.arange(n) / fs, f, w


def test_levelling_recovers_roll_and_pitch():
    rpy = np.deg2rad([12.0, -7.0, 130.0])
    _, f, _ = _static(0.8, 0.0, rpy, n=2)
    roll, pitch = align.level(f[0])
    assert abs(roll - rpy[0]) < 1e-12  # rad
    assert abs(pitch - rpy[1]) < 1e-12  # rad
    with pytest.raises(InputError, match="levelling"):
        align.level([0.0, 0.0, 0.1])


@pytest.mark.parametrize("yaw_deg", [-170.0, -45.0, 0.0, 95.0])
def test_gyrocompass_with_error_free_sensors(yaw_deg):
    rpy = np.deg2rad([3.0, 2.0, yaw_deg])
    _, f, w = _static(np.deg2rad(40.0), 0.0, rpy, n=2)
    got = align.gyrocompass(f[0], w[0])
    assert np.allclose(got, rpy, atol=1e-9)  # rad


def test_gyrocompass_accuracy_prediction_decides_the_method():
    lat = np.deg2rad(50.0)
    tactical, consumer = load_profile("tactical"), load_profile("consumer-mems")
    assert align.gyrocompass_sd(lat, tactical, 60.0) < np.deg2rad(10.0)
    assert align.gyrocompass_sd(lat, consumer, 60.0) > np.deg2rad(90.0)
    assert align.gyrocompass_sd(np.pi / 2, tactical, 60.0) > 1e6  # rad: no north at the pole
    rng = np.random.default_rng(0)
    rpy = np.deg2rad([1.0, -2.0, 70.0])
    t, f, w = _static(lat, 0.0, rpy, n=6000, rng=rng, profile=tactical)
    al = align.static_alignment(t, f, w, lat=lat, profile=tactical)
    assert al.method == "gyrocompass" and al.yaw_known
    assert abs(al.rpy[2] - rpy[2]) < 3 * al.sd_rpy[2]  # rad, within its predicted sigma
    t, f, w = _static(lat, 0.0, rpy, n=3000, rng=rng, profile=consumer)
    bias = np.deg2rad([0.2, -0.1, 0.3])
    al = align.static_alignment(t, f, w + bias, lat=lat, profile=consumer)
    assert al.method == "course+static-bias" and not al.yaw_known
    assert np.all(np.abs(al.gyro_bias - bias) < 3 * al.sd_gyro_bias)  # rad/s
    assert abs(al.rpy[0] - rpy[0]) < 1e-3  # rad
    al = align.static_alignment(t, f, w, lat=lat, profile=consumer, heading=0.5)
    assert al.method == "given+static-bias" and al.rpy[2] == 0.5


def test_static_detection():
    rng = np.random.default_rng(1)
    p = load_profile("consumer-mems")
    t, f, w = _static(0.7, 0.0, [0.0, 0.0, 0.0], n=2000, rng=rng, profile=p)
    f[1200:] += rng.normal(size=(800, 3)) * 0.5  # starts moving at 12 s
    n = align.detect_static(t, f, w, p)
    assert 1000 <= n <= 1200
    f[:] += rng.normal(size=f.shape) * 0.5
    assert align.detect_static(t, f, w, p) == 0


def test_course_over_ground_from_velocity_and_positions():
    v = np.array([[1.0, 1.0, 0.0], [0.1, 0.0, 0.0], [0.0, -3.0, 0.2]])
    c, s = align.course_over_ground(v, np.full((3, 3), 0.05), min_speed_m_s=0.5)
    assert abs(c[0] - np.pi / 4) < 1e-12 and np.isnan(c[1]) and abs(c[2] + np.pi / 2) < 1e-12
    assert abs(s[2] - 0.05 / 3.0) < 1e-12  # rad
    # positions of a walk east at 2 m/s
    t = np.arange(10.0)
    lat0 = 0.5
    R_M, R_N = earth.principal_radii(lat0)
    lon = 0.1 + 2.0 * t / (R_N * np.cos(lat0))
    c, _ = align.course_over_ground(time=t, lat=np.full(10, lat0), lon=lon, min_speed_m_s=1.0)
    assert np.all(np.abs(c[1:-1] - np.pi / 2) < 1e-6) and np.isnan(c[0])
    with pytest.raises(InputError, match="velocities or positions"):
        align.course_over_ground()
