"""Sea states of simulated buoys (sim.sea) against their truth, the cut-off against noise,
and the errors of sea_state on bad input.

Targets of the issue, per 20-minute window: Hm0 within 3 % of the window's realised Hm0
(4 std of the true heave), Tm02 within 5 % of the window's realised Tm02 (the true heave's
periodogram over the band), Tp within 8 % of the generating spectrum's, mean direction within
5 deg of the sea's realised mean direction (its components', energy-weighted). Inputs: the
buoy's accelerometer (bias, noise, scale factor, misalignment of the profile) turned to the
level frame with the true attitude.

Tp of a Pierson-Moskowitz sea (gamma = 1) misses the 8 %: its peak is so flat that the peak
of a 20-minute record wanders +-16 % around the generating one, the true heave's as much as
the estimate's (seeds 1-6, docs/waves.md). For gamma = 1 the test holds Tp to the true
heave's (the same analysis of the window's true heave) within 2 %, and to the generating
within 20 %; for gamma >= 2 to the generating within 8 %.
"""

import numpy as np
import pytest

from inscomp.errors import InputError
from inscomp.waves import WaveOptions, concatenate, sea_state
from inscomp_testing.seas import realised_direction_deg, realised_window

GRID = [  # Hs [m], Tp [s], gamma, seed, profile
    (0.3, 4.0, 1.0, 1, "consumer-mems"),
    (0.3, 16.0, 3.3, 2, "industrial-mems"),
    (1.0, 6.0, 7.0, 3, "consumer-mems"),
    (2.0, 10.0, 3.3, 4, "industrial-mems"),
    (3.0, 12.0, 1.0, 5, "consumer-mems"),
    (5.0, 16.0, 7.0, 6, "industrial-mems"),
    (5.0, 9.0, 2.0, 7, "consumer-mems"),
]


@pytest.mark.slow
@pytest.mark.parametrize("hs,tp,gamma,seed,profile", GRID)
def test_simulated_buoy_meets_the_targets(buoy_record, hs, tp, gamma, seed, profile):
    rec = buoy_record(hs=hs, tp=tp, gamma=gamma, seed=seed, profile=profile)
    res = sea_state(rec["time"], rec["a_up"], quantity="acceleration", horizontal=rec["a_ne"])
    assert res.n_windows == 2
    fs, n = rec["fs"], res.heave_m.shape[1]
    band = res.options.band_hz
    d_true = realised_direction_deg(rec["components"], float(res.f_low_hz.min()), band[1])
    true_heave = sea_state(rec["time"], rec["truth"]["heave_m"])
    for k in range(res.n_windows):
        hm0, tm02 = realised_window(rec["truth"]["heave_m"][k * n:(k + 1) * n], fs, band)
        assert res.hm0_m[k] == pytest.approx(hm0, rel=0.03)                      # [m]
        assert res.tm02_s[k] == pytest.approx(tm02, rel=0.05)                    # [s]
        assert res.tp_s[k] == pytest.approx(true_heave.tp_s[k], rel=0.02)        # [s]
        assert res.tp_s[k] == pytest.approx(tp, rel=0.08 if gamma >= 2 else 0.20)
        dd = (np.rad2deg(res.dm_rad[k]) - d_true + 180.0) % 360.0 - 180.0
        assert abs(dd) < 5.0                                                     # [deg]
        # the spectrum is zero below the cut-off and the cut-off below the sea's energy
        assert np.all(res.spectrum[k, res.freq_hz < res.f_low_hz[k]] == 0)
        assert res.f_low_hz[k] <= 0.75 / tp                                      # [Hz]
        # the zero-crossing heights of a Rayleigh sea: H1/3 near Hm0 (within 10 %)
        assert res.h13_m[k] == pytest.approx(res.hm0_m[k], rel=0.10)
        assert res.hmax_m[k] >= res.h13_m[k]


@pytest.mark.slow
def test_noise_floor_does_not_masquerade_as_swell(buoy_record):
    """A 0.1 m wind sea (Tp 4 s) on a consumer-MEMS accelerometer: with the cut-off fixed at
    0.03 Hz the accelerometer noise, lifted by 1/omega^4, puts a spurious 'swell' below the
    sea; the automatic cut-off removes it and keeps Hm0 within 3 % and Tp within 8 %."""
    rec = buoy_record(hs=0.1, tp=4.0, gamma=3.3, seed=11, profile="consumer-mems",
                      duration_s=1200.0)
    t, a = rec["time"], rec["a_up"]
    auto = sea_state(t, a, quantity="acceleration")
    fixed = sea_state(t, a, quantity="acceleration", options=WaveOptions(f_low_hz=0.03))
    hm0, _ = realised_window(rec["truth"]["heave_m"][:auto.heave_m.shape[1]], 10.0,
                             auto.options.band_hz)
    below = fixed.freq_hz < 0.08                          # well under the sea (0.125 Hz up)
    df = auto.freq_hz[1] - auto.freq_hz[0]
    swell_fixed = 4 * np.sqrt(fixed.spectrum[0, below].sum() * df)
    swell_auto = 4 * np.sqrt(auto.spectrum[0, below].sum() * df)
    assert swell_fixed > 0.1 * hm0                        # noise reads as > 10 % of Hs [m]
    assert swell_auto == 0.0
    assert auto.f_low_hz[0] >= 0.08
    assert auto.hm0_m[0] == pytest.approx(hm0, rel=0.03)
    assert auto.tp_s[0] == pytest.approx(4.0, rel=0.08)
    assert auto.noise_hm0_m[0] < 0.2 * auto.hm0_m[0]


def test_displacement_and_acceleration_inputs_agree(rng):
    """The same sea given as heave and as its second derivative: the same parameters (the
    acceleration's 1/omega^4 and the heave's omega^4 are exact inverses; the cut-off of a
    noise-free record is the band's)."""
    fs = 4.0
    t = np.arange(0, 2400, 1 / fs)
    f = np.linspace(0.06, 0.3, 120)
    amp = 0.05 * np.exp(-0.5 * ((f - 0.1) / 0.03) ** 2)
    ph = rng.uniform(0, 2 * np.pi, f.size)
    w = 2 * np.pi * f
    h = np.cos(np.outer(t, w) + ph) @ amp
    a = -np.cos(np.outer(t, w) + ph) @ (amp * w * w)
    o = WaveOptions(f_low_hz=0.04)
    rh = sea_state(t, h, options=o)
    ra = sea_state(t, a, quantity="acceleration", options=o)
    for k in ("hm0_m", "tp_s", "tm01_s", "tm02_s", "h13_m", "tz_s"):
        np.testing.assert_allclose(getattr(ra, k), getattr(rh, k), rtol=0.01, err_msg=k)


def test_parts_join_in_time_order(rng):
    fs = 2.0
    t = np.arange(0, 4800, 1 / fs)
    h = np.sin(2 * np.pi * 0.1 * t) + 0.01 * rng.normal(size=t.size)
    a = sea_state(t[:4800], h[:4800])
    b = sea_state(t[4800:], h[4800:])
    both = concatenate([b, a])
    np.testing.assert_array_equal(both.start_s, np.r_[a.start_s, b.start_s])
    assert both.n_windows == 4 and both.spectrum.shape == (4, a.freq_hz.size)
    np.testing.assert_allclose(both.tp_s, 10.0, rtol=0.01)                     # [s]


def test_bad_input_is_named():
    t = np.arange(0, 1000, 0.5)
    with pytest.raises(InputError, match=r"at least one window long \(1200 s\)"):
        sea_state(t, np.sin(t))
    t2 = np.arange(0, 3000, 0.5)
    tg = np.r_[t2[:2000], t2[2010:]]
    with pytest.raises(InputError, match="gap of 5.5 s after t = 999.5 s"):
        sea_state(tg, np.sin(tg))
    z = np.sin(t2)
    z[77] = np.nan
    with pytest.raises(InputError, match="finite vertical, got nan at index 77"):
        sea_state(t2, z)
    with pytest.raises(InputError, match=r"horizontal of shape \(6000, 2\)"):
        sea_state(t2, np.sin(t2), horizontal=np.zeros((6000, 3)))
    with pytest.raises(InputError, match="below the Nyquist frequency 0.5 Hz"):
        sea_state(np.arange(0, 3000, 1.0), np.zeros(3000))
    with pytest.raises(InputError, match="quantity"):
        sea_state(t2, np.sin(t2), quantity="velocity")
