"""Dominant frequency by FFT (thesis Fig. 15)."""

import numpy as np
import pytest

from inscomp.errors import ConfigError, InputError
from inscomp.thesis.spectrum import dominant_frequency

FS = 100.0  # Hz


def test_resolves_the_thesis_frequency_between_bins(rng):
    t = np.arange(6000) / FS  # 60 s: bins every 0.0167 Hz
    x = (0.47 * np.sin(2 * np.pi * 0.199967 * t + 0.4) + 0.13 + 1e-3 * t
         + 0.02 * rng.normal(size=t.size))
    spec = dominant_frequency(x, FS)
    assert spec.f0_hz == pytest.approx(0.199967, abs=3e-5)  # Hz, 0.2 % of a bin
    assert spec.period_samples == 500
    assert spec.magnitude[0] == pytest.approx(0.47, rel=0.01)  # m/s^2: amplitude normalisation


def test_axes_share_the_frequency_of_the_strongest(rng):
    t = np.arange(4000) / FS
    x = np.stack([0.05 * np.sin(2 * np.pi * 1.3 * t), 0.5 * np.sin(2 * np.pi * 0.7 * t)], axis=1)
    spec = dominant_frequency(x + 0.01 * rng.normal(size=x.shape), FS)
    assert spec.f0_hz == pytest.approx(0.7, abs=1e-4)


def test_band_limits_the_search(rng):
    t = np.arange(4000) / FS
    x = np.sin(2 * np.pi * 12.0 * t) + 0.2 * np.sin(2 * np.pi * 0.5 * t)
    assert dominant_frequency(x, FS).f0_hz == pytest.approx(12.0, abs=1e-3)
    assert dominant_frequency(x, FS, f_max=5.0).f0_hz == pytest.approx(0.5, abs=1e-3)


def test_long_records_are_decimated_without_losing_the_peak(rng):
    n = 600_000
    t = np.arange(n) / FS
    x = 0.3 * np.sin(2 * np.pi * 0.1234 * t) + 0.05 * rng.normal(size=n)
    assert dominant_frequency(x, FS, f_max=2.0).f0_hz == pytest.approx(0.1234, abs=1e-5)


def test_a_strong_vibration_above_the_band_does_not_alias_into_it(rng):
    """Decimation of long records low-passes first: 17 Hz at 2 m/s^2 must not fold to 3 Hz."""
    n = 600_000
    t = np.arange(n) / FS
    x = 0.1 * np.sin(2 * np.pi * 0.3 * t) + 2.0 * np.sin(2 * np.pi * 17.0 * t)
    spec = dominant_frequency(x + 0.01 * rng.normal(size=n), FS, f_max=5.0)
    assert spec.f0_hz == pytest.approx(0.3, abs=1e-4)
    assert spec.magnitude[0] == pytest.approx(0.1, rel=0.02)  # m/s^2


def test_empty_band_is_refused():
    with pytest.raises(ConfigError, match="Expected 0 < f_min < f_max"):
        dominant_frequency(np.zeros(1000), FS, f_min=3.0, f_max=2.0)


def test_too_short_is_refused():
    with pytest.raises(InputError, match="at least 16 samples"):
        dominant_frequency(np.zeros(8), FS)


def test_the_newton_polish_finds_the_peak_scipys_brent_search_finds(rng):
    """The polish (safeguarded Newton on the DTFT power's analytic derivatives) against the
    bounded Brent search it replaced, on windowed records of one to three axes, noise from
    far below to far above the tone, and a second tone at times."""
    from scipy.optimize import minimize_scalar

    from inscomp._kernels.accel import detrend_hann
    from inscomp.thesis.spectrum import _dtft_power, _polish

    for _ in range(60):
        fs = FS / int(rng.integers(1, 13))
        m = int(rng.integers(64, 12000))
        t = np.arange(m) / fs
        f_true = rng.uniform(2 * fs / m, 0.4 * fs)
        noise = 10 ** rng.uniform(-2, 1.5)
        rows = []
        for _ in range(int(rng.integers(1, 4))):
            row = np.sin(2 * np.pi * f_true * t + rng.uniform(0, 6)) + noise * rng.normal(size=m)
            if rng.random() < 0.3:   # a second, weaker tone somewhere
                row += 0.5 * np.sin(2 * np.pi * rng.uniform(0.01, 0.4 * fs) * t)
            rows.append(row)
        y = np.array(rows)
        detrend_hann(y)
        df = fs / m
        f_grid = np.fft.rfftfreq(m, 1 / fs)
        power = (np.abs(np.fft.rfft(y, axis=1)) ** 2).sum(axis=0)
        f0 = f_grid[int(np.argmax(power[1:])) + 1] + rng.uniform(-0.3, 0.3) * df
        a, b = f0 - 0.6 * df, f0 + 0.6 * df
        brent = minimize_scalar(lambda f, y=y, fs=fs: -_dtft_power(y, f, fs), bounds=(a, b),
                                method="bounded", options={"xatol": df * 1e-6}).x
        newton = _polish(y, f0, a, b, fs, df * 1e-6)
        assert a <= newton <= b
        assert abs(newton - brent) < 1e-4 * df  # Hz: Brent stops within its tolerance
        assert _dtft_power(y, newton, fs) >= _dtft_power(y, brent, fs) * (1 - 1e-12)
