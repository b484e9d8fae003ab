"""Navigation simulator: scenarios, IMU error model, output files (the sensor profiles it
draws from: ``tests/sensors/test_profiles.py``)."""

import numpy as np
import pytest

from inscomp.errors import ConfigError
from inscomp.io import read_table
from inscomp.sensors.profiles import load_profile
from inscomp.sim import navsim

# ---- IMU error model -------------------------------------------------------------------------

def _still_truth(seconds=200.0, fs=100.0):
    route = navsim.Route(lat0=0.7, lon0=0.1, segments=(navsim.Segment(kind="wait",
                                                                       duration_s=seconds),))
    return navsim.simulate_truth(route, rate_hz=fs)


def test_imu_error_model_statistics():
    truth = _still_truth()
    prof = load_profile("adis16405")
    imu = navsim.apply_imu_errors(truth, prof, np.random.default_rng(4))
    ideal = navsim.apply_imu_errors(truth, None, None)
    # white noise: interval means have sd = density / sqrt(dt), after removing the bias
    res = imu.omega_ib_b - ideal.omega_ib_b - imu.bias_gyro
    sd_expected = prof.gyro.noise_density[0] * np.sqrt(100.0)
    assert np.allclose(res.std(axis=0), sd_expected, rtol=0.05)  # quantisation adds a little
    # quantisation: every sample is a multiple of the LSB
    k = imu.omega_ib_b / prof.gyro.lsb
    assert np.allclose(k, np.round(k), atol=1e-6)
    # bias: turn-on part constant, Gauss-Markov part of the right size
    b = imu.bias_accel - imu.bias_accel.mean(axis=0)
    assert np.all(b.std(axis=0) < 3 * prof.accel.bias_instability)
    assert np.all(np.abs(ideal.f_b - navsim.apply_imu_errors(truth, prof, None,
                                                             errors=False).f_b) == 0)


def test_quiet_profile_without_gyros_is_refused():
    with pytest.raises(ConfigError, match="accelerometer-only"):
        navsim.apply_imu_errors(_still_truth(2.0), load_profile("cxl10lp3"),
                                np.random.default_rng(0))


# ---- scenarios -------------------------------------------------------------------------------

def test_agv_scenario_speed_and_outages():
    sim = navsim.simulate("agv-terminal", seed=1)
    speed = np.hypot(sim.truth.v_n[:, 0], sim.truth.v_n[:, 1])
    assert speed.max() <= 7.0  # m/s
    assert speed[:100].max() == 0.0  # starts at rest (alignment)
    gaps = np.diff(sim.gnss.time)
    long_gaps = gaps[gaps > 5.0]
    assert len(long_gaps) == 3
    assert np.all((long_gaps >= 30.0) & (long_gaps <= 61.0))  # s, under the cranes
    # stops under the cranes: the speed is zero in places after the start
    assert np.any(speed[20000:] == 0.0)


def test_ship_scenario_waves_and_speed():
    sim = navsim.simulate("ship-waves", seed=2)
    speed = np.hypot(sim.truth.v_n[:, 0], sim.truth.v_n[:, 1])
    assert 7.0 < np.median(speed) < 9.0  # m/s, cruising
    roll = sim.truth.rpy[:, 0] - sim.truth.rpy[:, 0].mean()
    f = np.fft.rfftfreq(roll.size, 0.01)
    for x in (roll, sim.truth.height - sim.truth.height.mean()):
        peak = f[np.argmax(np.abs(np.fft.rfft(x)))]
        assert 0.1 <= peak <= 0.2  # Hz


def test_scenario_config_override_and_errors(tmp_path):
    cfg = tmp_path / "c.toml"
    cfg.write_text("imu_rate_hz = 50.0\n[gnss]\nrate_hz = 5.0\n")
    sim = navsim.simulate("ship-waves", config=cfg, seed=0)
    assert abs(np.median(np.diff(sim.imu.time)) - 0.02) < 1e-12  # s
    assert abs(np.median(np.diff(sim.gnss.time)) - 0.2) < 1e-9  # s
    bad = tmp_path / "bad.toml"
    bad.write_text("imu_rate_hz = 50.0\n[gnss]\nrate_hzz = 5.0\n")
    with pytest.raises(ConfigError, match="unknown key 'rate_hzz'"):
        navsim.simulate("ship-waves", config=bad)
    with pytest.raises(ConfigError, match="Expected a scenario"):
        navsim.simulate("submarine")
    with pytest.raises(ConfigError, match="duration_s > 0"):
        navsim.Segment(kind="wait", duration_s=0.0)
    with pytest.raises(ConfigError, match="angle_deg only applies"):
        navsim.Segment(kind="straight", duration_s=1.0, angle_deg=5.0)


def test_simulate_to_dir_writes_three_tables(tmp_path):
    out = navsim.simulate_to_dir("ship-waves", tmp_path / "run", seed=5, quiet=True)
    imu = read_table(out / "imu.csv")
    gnss = read_table(out / "gnss.csv")
    truth = read_table(out / "truth.csv")
    assert list(imu.columns) == ["time", "ax", "ay", "az", "gx", "gy", "gz"]
    assert list(gnss.columns)[:7] == ["time", "lat_deg", "lon_deg", "height_m", "vn", "ve", "vd"]
    assert {"sd_n", "sd_e", "sd_d"} <= set(gnss.columns)
    assert list(truth.columns)[:10] == ["time", "lat_deg", "lon_deg", "height_m", "vn", "ve",
                                        "vd", "roll_deg", "pitch_deg", "yaw_deg"]
    assert len(truth) == len(imu) + 1
    # same seed, same numbers
    again = navsim.simulate_to_dir("ship-waves", tmp_path / "run2", seed=5, quiet=True)
    assert read_table(again / "imu.csv").equals(imu)
