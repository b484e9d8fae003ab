"""The building blocks of inscomp.waves against closed forms: windows, Welch's variance, the
smoothing, the cut-off, the band-limited heave, the moments, the parabolic peak and the
zero-up-crossing waves."""

import numpy as np
import pytest

from inscomp.errors import ConfigError
from inscomp.waves import (
    WaveOptions,
    band_series,
    noise_cutoff,
    peak_frequency,
    spectral_parameters,
    zero_crossing,
)
from inscomp.waves import spectra as sp


@pytest.mark.parametrize("kw,match", [
    (dict(window_s=0), "window_s: expected a number > 0"),
    (dict(overlap=1.0), r"overlap: expected a fraction in \[0, 1\)"),
    (dict(band_hz=(0.8, 0.03)), "band_hz: expected 0 < lo < hi"),
    (dict(band_hz="x"), "band_hz: expected two frequencies"),
    (dict(window_s=100, segment_s=200), "no longer than the window"),
    (dict(smooth_bins=2), "smooth_bins: expected an odd integer"),
    (dict(snr=1.0), "snr: expected a ratio > 1"),
    (dict(f_low_hz=0.9), "f_low_hz: expected a cut-off inside the band"),
])
def test_bad_options_name_the_setting(kw, match):
    with pytest.raises(ConfigError, match=match):
        WaveOptions(**kw)


def test_windows_cover_the_record_from_its_first_sample():
    o = WaveOptions(window_s=100.0, overlap=0.5)
    starts, n = sp.window_starts(10_000, 20.0, o)        # 500 s at 20 Hz
    assert n == 2000
    np.testing.assert_array_equal(starts, np.arange(0, 8001, 1000))
    assert sp.window_starts(1999, 20.0, o)[0].size == 0
    assert WaveOptions(window_s=50.0).segment_s == 50.0     # default min(200 s, window)


def test_welch_holds_the_variance_of_a_sine():
    """A sine of amplitude A between bins: sum S df = A^2 / 2 within 0.5 %."""
    fs, A, f0 = 10.0, 0.7, 0.1234
    t = np.arange(0, 1200, 1 / fs)
    x = A * np.sin(2 * np.pi * f0 * t)
    f, S = sp.welch_spectra(x[None, :], fs, WaveOptions())
    assert f[1] - f[0] == pytest.approx(0.005)                # 200 s segments [Hz]
    assert np.sum(S) * (f[1] - f[0]) == pytest.approx(A * A / 2, rel=5e-3)    # [m^2]
    Sm = sp.smooth(S, 3)
    assert np.sum(Sm) == pytest.approx(np.sum(S), rel=1e-5)   # the mean keeps the sum
    assert np.allclose(sp.smooth(S, 1), S)


def test_cutoff_sits_where_the_waves_meet_the_noise_floor(rng):
    """White acceleration noise of density N plus a narrow-band sea at 0.1 Hz: the floor is N
    (within 40 %, a median of a few bins) and the cut-off lies below the sea's lowest
    frequency and above the band's lower limit."""
    fs, n = 10.0, 12000
    t = np.arange(n) / fs
    noise = rng.normal(size=n) * 0.01                        # m/s^2 at 10 Hz
    N = 2 * 0.01 ** 2 / fs                                   # one-sided density
    comps = np.linspace(0.08, 0.14, 40)
    sea = sum(0.05 * (2 * np.pi * fc) ** 2 * np.cos(2 * np.pi * fc * t + rng.uniform(0, 6.3))
              for fc in comps)
    f, S = sp.welch_spectra((noise + sea)[None, :], fs, WaveOptions())
    f_low, floor = noise_cutoff(f, S, (0.03, 0.8), 2.0)
    assert floor[0] == pytest.approx(N, rel=0.4)
    assert 0.045 <= f_low[0] <= 0.08                         # Hz


def test_band_series_integrates_an_acceleration_twice():
    """a = -A w^2 sin(w t + phase) gives A sin(w t + phase) back, in a window whose margins
    come from the record: within 0.6 % of A from an acceleration, 0.15 % from a displacement,
    whatever the phase."""
    fs, A, f0 = 10.0, 1.3, 0.1
    t = np.arange(0, 3600, 1 / fs)
    w = 2 * np.pi * f0
    starts, n = np.array([12000]), 12000                      # the middle 20 min
    for phase in (0.0, 0.3, 1.0, 2.0):
        x = A * np.sin(w * t + phase)
        z = band_series(-w * w * x, starts, n, fs, np.array([0.05]), 0.8,
                        quantity="acceleration", margin=600)
        assert np.max(np.abs(z[0] - x[12000:24000])) < 6e-3 * A          # [m]
        h = band_series(x, starts, n, fs, np.array([0.05]), 0.8, quantity="displacement",
                        margin=600)
        assert np.max(np.abs(h[0] - x[12000:24000])) < 1.5e-3 * A


def test_moments_of_a_gaussian_spectrum():
    """S = c exp(-(f - f0)^2 / (2 s^2)): m0 = c s sqrt(2 pi), Tm01 = 1/f0,
    Tm02 = 1 / sqrt(f0^2 + s^2) (to 1e-9 on a fine grid)."""
    f = np.arange(0, 2, 1e-4)
    f0, s, c = 0.2, 0.02, 3.0
    S = c * np.exp(-0.5 * ((f - f0) / s) ** 2)[None, :]
    p = spectral_parameters(f, S)
    assert p["hm0_m"][0] == pytest.approx(4 * np.sqrt(c * s * np.sqrt(2 * np.pi)), rel=1e-9)
    assert p["tm01_s"][0] == pytest.approx(1 / f0, rel=1e-9)
    assert p["tm02_s"][0] == pytest.approx(1 / np.sqrt(f0 ** 2 + s ** 2), rel=1e-9)


def test_parabolic_peak_is_exact_for_a_parabola():
    f = np.arange(0, 1, 0.01)
    S = np.maximum(1.0 - ((f - 0.3137) / 0.05) ** 2, 0)[None, :]
    assert peak_frequency(f, S)[0] == pytest.approx(0.3137, abs=1e-12)       # Hz
    assert np.isnan(peak_frequency(f, np.zeros((1, f.size)))[0])


def test_zero_crossing_of_a_regular_wave():
    fs, A, T = 20.0, 0.8, 7.3
    t = np.arange(0, 1200, 1 / fs)
    h = A * np.sin(2 * np.pi * t / T + 0.4)
    z = zero_crossing(h[None, :], fs)
    assert z["hmax_m"][0] == pytest.approx(2 * A, rel=1e-3)          # sampled crests [m]
    assert z["h13_m"][0] == pytest.approx(2 * A, rel=1e-3)
    assert z["tz_s"][0] == pytest.approx(T, rel=1e-6)                # [s]
    assert z["n_waves"][0] == int(1200 // T) - 1 or z["n_waves"][0] == int(1200 // T)
    flat = zero_crossing(np.ones((1, 100)), fs)
    assert np.isnan(flat["hmax_m"][0]) and flat["n_waves"][0] == 0


def test_zero_crossing_heights_of_two_waves():
    """Two waves of heights 2 and 1 m: Hmax 2, H1/3 (the highest third of two: the highest)
    2, Tz the mean period."""
    fs = 100.0
    t1 = np.arange(0, 10, 1 / fs)
    t2 = np.arange(0, 6, 1 / fs)
    h = np.concatenate([np.sin(2 * np.pi * t1 / 10), 0.5 * np.sin(2 * np.pi * t2 / 6),
                        [-0.01, 0.01]])
    h = np.concatenate([[-0.01], h[1:]])
    z = zero_crossing(h[None, :], fs)
    assert z["n_waves"][0] == 2
    assert z["hmax_m"][0] == pytest.approx(2.0, rel=1e-3)
    assert z["h13_m"][0] == pytest.approx(2.0, rel=1e-3)
    assert z["tz_s"][0] == pytest.approx(8.0, rel=1e-2)


@pytest.mark.parametrize("n, fs", [(6000, 4.0), (4801, 2.56)])   # even and odd segments
def test_segment_ffts_give_scipys_welch_and_csd(rng, n, fs):
    """The one-pass transforms (trend removed by one projection) against scipy's
    welch/csd with its per-segment linear detrend, on windows with a trend and an offset."""
    opts = WaveOptions(segment_s=256.0 / fs if n % 2 == 0 else 255.0 / fs)
    t = np.arange(n) / fs
    x = np.stack([np.sin(2 * np.pi * 0.1 * t) + 0.02 * t + 3.0 + 0.1 * rng.standard_normal(n)
                  for _ in range(2)])
    y = np.roll(x, 7, axis=-1) + 0.2 * rng.standard_normal(x.shape)
    f, X = sp.segment_ffts(x, fs, opts)
    Y = sp.segment_ffts(y, fs, opts)[1]
    nper = int(round(opts.segment_s * fs))
    f_ref, S_ref = sp.welch_spectra(x, fs, opts)
    np.testing.assert_allclose(f, f_ref, rtol=0, atol=1e-12)  # Hz
    S = np.real(sp.welch_from_ffts(X, X, nper))
    np.testing.assert_allclose(S, S_ref, rtol=1e-9, atol=1e-12 * S_ref.max())  # u^2/Hz
    C = sp.welch_from_ffts(X, Y, nper)
    C_ref = sp.cross_spectra(x, y, fs, opts)
    np.testing.assert_allclose(C, C_ref, rtol=1e-9, atol=1e-12 * np.abs(C_ref).max())  # u^2/Hz
