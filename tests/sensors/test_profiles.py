"""Sensor profiles: the built-in TOML files with their units, user files and their errors."""

import numpy as np
import pytest

from inscomp.errors import ConfigError
from inscomp.sensors.profiles import PROFILES, SensorSpec, load_profile


def test_builtin_profiles_load_with_their_units():
    for name in PROFILES:
        p = load_profile(name)
        assert p.name == name
        assert np.all(p.accel.range > 0)
    icm = load_profile("icm45686")
    assert np.allclose(icm.gyro.noise_density, np.deg2rad(0.0038), rtol=1e-12)  # rad/s/sqrt(Hz)
    assert np.allclose(icm.accel.noise_density, 70e-6 * 9.80665, rtol=1e-12)  # m/s^2/sqrt(Hz)
    adis = load_profile("adis16405")
    assert np.allclose(adis.gyro.lsb, np.deg2rad(0.05), rtol=1e-12)  # rad/s per count
    assert np.allclose(adis.gyro.noise_density, np.deg2rad(2.0) / 60.0, rtol=1e-12)
    cxl = load_profile("cxl10lp3")
    assert cxl.gyro is None
    assert np.allclose(cxl.accel.counts_to_si([[512, 1024, 0]]),
                       [[0.0, 512 * 20 * 9.80665 / 1024, -512 * 20 * 9.80665 / 1024]],
                       rtol=1e-12)  # m/s^2
    with pytest.raises(ConfigError, match="accelerometer-only"):
        cxl.require_gyro()


def test_user_profile_errors(tmp_path):
    good = tmp_path / "p.toml"
    good.write_text("[accel]\nrange_g = 8\nnoise_density_ug_rt_hz = 100\n"
                    "bias_instability_mg = 0.1\n")
    p = load_profile(good)
    assert p.name == "p" and p.gyro is None
    typo = tmp_path / "typo.toml"
    typo.write_text("[accel]\nrange_g = 8\nnoise_density_ug_rt_hz = 100\n"
                    "bias_instabilty_mg = 0.1\n")
    with pytest.raises(ConfigError, match="unknown key 'bias_instabilty_mg'"):
        load_profile(typo)
    twice = tmp_path / "twice.toml"
    twice.write_text("[accel]\nrange_g = 8\nrange_m_s2 = 80\nnoise_density_ug_rt_hz = 1\n"
                     "bias_instability_mg = 0.1\n")
    with pytest.raises(ConfigError, match="range given twice"):
        load_profile(twice)
    missing = tmp_path / "missing.toml"
    missing.write_text("[accel]\nrange_g = 8\n")
    with pytest.raises(ConfigError, match="expected noise_density, bias_instability"):
        load_profile(missing)
    with pytest.raises(ConfigError, match="no such profile file"):
        load_profile(tmp_path / "absent.toml")
    with pytest.raises(ConfigError, match="Expected a profile in"):
        load_profile("no-such-sensor")
    with pytest.raises(ConfigError, match="adc_bits"):
        SensorSpec(kind="gyro", range=1.0, noise_density=0.0, bias_instability=0.0, adc_bits=1)
