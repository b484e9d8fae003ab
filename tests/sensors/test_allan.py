"""Allan deviation and the noise terms of a record at rest."""

import numpy as np
import pytest

from inscomp.errors import InputError
from inscomp.sensors.allan import allan, profile_values

FS = 100.0  # Hz


def test_white_noise_and_rate_random_walk_are_recovered(rng):
    n = 1_000_000
    N, K = 0.01, 1e-3                                    # unit/sqrt(Hz), unit*sqrt(Hz)
    white = N * np.sqrt(FS) * rng.normal(size=n)
    walk = np.cumsum(K / np.sqrt(FS) * rng.normal(size=n))
    w, wk = allan(np.stack([white, white + walk], axis=1), FS, names=["w", "wk"])
    assert w.noise_density == pytest.approx(N, rel=0.03)
    assert np.isnan(w.rate_random_walk)                  # no +1/2 slope in white noise
    assert wk.noise_density == pytest.approx(N, rel=0.03)
    assert wk.rate_random_walk == pytest.approx(K, rel=0.3)   # few long averaging times
    # the floor of white noise + random walk sits where they cross: N / sqrt(t) = K sqrt(t / 3)
    assert wk.tau_min_s == pytest.approx(3 * N / K, rel=1.0)


def test_flicker_noise_floor_gives_the_bias_instability(rng):
    """Flicker noise of (two-sided) PSD B^2 / (2 pi f), IEEE 952's definition, has the Allan
    floor 0.664 B; its one-sided PSD is B^2 / (pi f)."""
    n, B = 1 << 20, 2e-3
    f = np.fft.rfftfreq(n, 1.0 / FS)
    spec = np.fft.rfft(rng.normal(size=n))               # white, one-sided PSD 2 / FS
    shape = np.zeros_like(f)
    shape[1:] = np.sqrt(B ** 2 / (np.pi * f[1:]) / (2.0 / FS))
    flicker = np.fft.irfft(spec * shape, n)
    (r,) = allan(flicker, FS)
    assert r.bias_instability == pytest.approx(B, rel=0.25)
    assert np.isnan(r.rate_random_walk)


def test_profile_values_use_the_sensor_keys(rng):
    res = allan(rng.normal(size=(20_000, 4)), FS, names=["ax", "ay", "az", "gx"],
                kinds=["accel"] * 3 + ["gyro"])
    v = profile_values(res)
    assert len(v["accel"]["noise_density_m_s2_rt_hz"]) == 3
    assert isinstance(v["gyro"]["noise_density_rad_s_rt_hz"], float)


def test_too_short_is_refused():
    with pytest.raises(InputError, match="at least 100 samples"):
        allan(np.zeros(50), FS)
