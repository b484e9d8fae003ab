"""Scenario files: truth consistency, overrides, errors."""

import numpy as np
import pytest

from inscomp.errors import ConfigError
from inscomp.sim.thesis import load_scenario, simulate
from inscomp.thesis.integrate import cumulative


def test_truth_columns_are_consistent():
    s = simulate("thesis-oscillating").columns
    dt = s["time"][1] - s["time"][0]
    v = cumulative(s["ax_true"], dt, "simpson")
    x = cumulative(s["vx_true"], dt, "simpson")
    # starts at rest; 5e-6 m/s allows Simpson's one trapezoid interval at the start
    np.testing.assert_allclose(v, s["vx_true"], atol=5e-6)  # m/s
    np.testing.assert_allclose(x, s["px_true"], atol=5e-6)  # m
    assert np.abs(s["px_true"]).max() == pytest.approx(0.3, abs=1e-3)


def test_seed_changes_noise_only():
    a, b = (simulate("thesis-stationary", seed=1).columns,
            simulate("thesis-stationary", seed=2).columns)
    assert not np.array_equal(a["ax"], b["ax"])
    np.testing.assert_array_equal(a["bx_true"], b["bx_true"])


def test_adc_quantisation(tmp_path):
    cfg = tmp_path / "c.toml"
    cfg.write_text("[sensor]\nadc_bits = 10\n")
    s = simulate("thesis-stationary", config=cfg).columns
    lsb = 20 * 9.80665 / 1024  # m/s^2
    np.testing.assert_allclose(s["ax"] / lsb, np.round(s["ax"] / lsb), atol=1e-9)


def test_gravity_on_z(tmp_path):
    cfg = tmp_path / "c.toml"
    cfg.write_text("[sensor]\ngravity = true\n")
    s = simulate("thesis-stationary", config=cfg).columns
    assert np.mean(s["az"]) == pytest.approx(-9.80665 + 0.21636, abs=0.01)


def test_unknown_key_is_an_error(tmp_path):
    cfg = tmp_path / "c.toml"
    cfg.write_text("[sensor]\nnoise_sd = 1\n")
    with pytest.raises(ConfigError, match="unknown key 'noise_sd'"):
        load_scenario("thesis-stationary", cfg)


def test_wrong_shape_is_an_error(tmp_path):
    cfg = tmp_path / "c.toml"
    cfg.write_text("[motion]\namplitude_m = [0.3, 0.3]\n")
    with pytest.raises(ConfigError, match="expected 3 numbers"):
        load_scenario("thesis-oscillating", cfg)


def test_unknown_scenario():
    with pytest.raises(ConfigError, match="Expected a scenario in"):
        simulate("thesis-flying")
