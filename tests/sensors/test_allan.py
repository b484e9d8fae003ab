"""Allan deviation and the noise terms of a record at rest."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from inscomp.errors import InputError
from inscomp.sensors.allan import AllanStream, allan, profile_values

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


def test_noise_density_does_not_jump_when_a_time_leaves_the_slope_tolerance():
    """The ax curves of the 2.8 h ADIS16405 record at rest and of its first hour (sigma
    sqrt(tau) [ug sqrt(s)] at 0.01 * 2^k s, as measured): the same curve within 2 %, but the
    slope at 2.56 s is -0.370 on one and -0.349 on the other, either side of the tolerance
    (0.15 of -1/2). The median over the times within it gave 581 and 518 ug/sqrt(Hz) (-11 %);
    the weighted fit 538 and 528 (-1.9 %), each with a 1-sigma (21 %) that says how far the
    curve is from slope -1/2."""
    from inscomp.sensors.allan import _terms

    taus = 0.01 * 2.0 ** np.arange(12)                                     # s
    full = [360, 417, 467, 443, 475, 547, 735, 581, 651, 696, 936, 1399]
    hour = [358, 413, 458, 436, 468, 543, 735, 577, 657, 711, 955, 1425]
    m = np.rint(taus * FS).astype(np.int64)
    got = []
    for curve, n in ((full, 1_000_000), (hour, 360_000)):
        adev = np.array(curve) * 1e-6 / np.sqrt(taus)
        N, B, tau_min, K, N_sd, B_sd = _terms(taus, adev, m, n)
        assert tau_min == pytest.approx(10.24)                             # s: the floor
        assert 0.15 < N_sd / N < 0.3                                       # the curve's scatter
        assert 0.0 < B_sd / B < 0.05                                       # statistical
        got.append(N)
    assert got[1] == pytest.approx(got[0], rel=0.03)                      # was -11 %


def test_stated_sigmas_cover_white_and_flicker_noise(rng):
    """White noise of density N: the estimate within 3 of its stated sigma, which is small
    (a clean -1/2 slope); flicker noise: B within 3 of its statistical sigma."""
    n, N = 200_000, 0.01                                                   # unit/sqrt(Hz)
    (w,) = allan(N * np.sqrt(FS) * rng.normal(size=n), FS)
    assert 0 < w.noise_density_sd < 0.03 * N
    assert abs(w.noise_density - N) < 3 * w.noise_density_sd
    n, B = 1 << 20, 2e-3
    f = np.fft.rfftfreq(n, 1.0 / FS)
    shape = np.zeros_like(f)
    shape[1:] = np.sqrt(B ** 2 / (np.pi * f[1:]) / (2.0 / FS))
    (r,) = allan(np.fft.irfft(np.fft.rfft(rng.normal(size=n)) * shape, n), FS)
    assert 0 < r.bias_instability_sd < 0.2 * r.bias_instability
    assert abs(r.bias_instability - B) < 3 * r.bias_instability_sd
    d = r.as_dict()
    assert d["rate_random_walk"] is None and d["bias_instability_sd"] > 0   # JSON: no NaN


# ---- inscomp's own overlapping Allan deviation (_kernels.allan) ---------------------------
def _module():
    """The module inscomp.sensors.allan."""
    import importlib

    return importlib.import_module("inscomp.sensors.allan")


def _channels_at_rest(n, seed):
    """White noise, gravity plus noise, white noise on a random-walk bias, a quantised
    channel [m/s^2]: an offset of 9.8 m/s^2 leaves the noise in the last 14 of 16 digits."""
    rng = np.random.default_rng(seed)
    white = 1e-3 * rng.standard_normal(n)
    gravity = 9.80665 + 2e-3 * rng.standard_normal(n)
    walk = 1e-4 * rng.standard_normal(n) + np.cumsum(1e-6 * rng.standard_normal(n))
    quantised = 0.0024 * np.round(rng.standard_normal(n) * 2.0)
    return np.stack([white, gravity, walk, quantised], axis=1)


@pytest.mark.parametrize("n", [100, 257, 123_457])
def test_the_kernel_is_allantools_oadev(n):
    """The same averaging times and deviations as ``allantools.oadev(data_type="freq")``,
    within 1e-9 relative (the sums of 1e5 terms are added in another order: the difference
    seen is below 1e-12), for records of lengths that are multiples of nothing."""
    import allantools

    from inscomp.sensors.allan import octave_factors

    x = _channels_at_rest(n, 5)
    res = allan(x, FS)
    m = octave_factors(n)
    for j, r in enumerate(res):
        taus, ad, _, _ = allantools.oadev(x[:, j], rate=FS, data_type="freq", taus=m / FS)
        np.testing.assert_array_equal(r.taus_s, taus)                             # s
        np.testing.assert_allclose(r.adev, ad, rtol=1e-9, atol=0)                 # m/s^2


def test_a_long_quantised_record_keeps_its_precision():
    """A quantised accelerometer (ADIS16405-like, 3.33 mg steps, gravity on the axis) of
    2 M samples: the squared differences repeat, and a sum straight through the record
    drifts with its length (1.2e-12 relative at 3 M samples before the terms were summed in
    blocks); within 3e-13 of allantools.oadev, whose sums are pairwise."""
    import allantools

    from inscomp.sensors.allan import octave_factors

    n = 2_000_000
    rng = np.random.default_rng(2)
    q = 3.33e-3 * 9.80665
    x = np.round((-1.0157 * 9.80665 + 4e-3 * 9.80665 * rng.standard_normal(n)) / q) * q
    r = allan(x, FS)[0]
    m = octave_factors(n)
    ad = allantools.oadev(x - x.mean(), rate=FS, data_type="freq", taus=m / FS)[1]
    np.testing.assert_allclose(r.adev, ad, rtol=3e-13, atol=0)                    # m/s^2


def test_the_windows_of_the_passes_do_not_change_a_bit(monkeypatch):
    """Windows of 1, 7, 4096 + 8 rows (not multiples of the kernels' blocks and lanes) give
    the bits of the default windows."""
    x = _channels_at_rest(20_011, 6)
    want = [r.adev.tobytes() for r in allan(x, FS)]
    for rows in (1, 7, 4104):
        monkeypatch.setattr(_module(), "WINDOW_ROWS", rows)
        assert [r.adev.tobytes() for r in allan(x, FS)] == want, rows


@settings(max_examples=15, deadline=None)
@given(cuts=st.lists(st.integers(0, 40_000), max_size=6),
       window=st.sampled_from([64, 1000, 1 << 15]))
def test_the_stream_gives_the_bits_of_the_whole_record(cuts, window):
    """:class:`AllanStream` of the record pushed in any chunks, its passes in any windows
    of its temporary file, equals :func:`allan` of the record at once, bit for bit."""
    from unittest import mock

    x = _channels_at_rest(40_003, 7)
    names, kinds = ["w", "g", "k", "q"], ["accel", "accel", "gyro", "gyro"]
    want = allan(x, FS, names=names, kinds=kinds)
    with mock.patch.object(_module(), "WINDOW_ROWS", window), AllanStream(4) as st_:
        edges = [0, *sorted(cuts), x.shape[0]]
        for a, b in zip(edges[:-1], edges[1:], strict=True):
            st_.push(x[a:b])
        got = st_.result(FS, names=names, kinds=kinds)
    for g, w in zip(got, want, strict=True):
        assert g.as_dict() == w.as_dict()
        assert g.adev.tobytes() == w.adev.tobytes()


@pytest.mark.parametrize("bad, match", [
    ("short", "at least 100 samples for an Allan deviation, got 99"),
    ("nan", "Expected finite samples"),
    ("flat", r"channel\(s\) b: expected a sensor's noise, got the same value in all 500"),
])
def test_the_stream_refuses_what_the_whole_record_path_refuses(bad, match):
    rng = np.random.default_rng(8)
    x = rng.standard_normal((99 if bad == "short" else 500, 2))
    if bad == "nan":
        x[-1, 0] = np.nan
    if bad == "flat":
        x[:, 1] = 9.81
    with pytest.raises(InputError, match=match):
        allan(x, FS, names=["a", "b"])
    st_ = AllanStream(2)
    st_.push(x[:250])
    st_.push(x[250:])
    with pytest.raises(InputError, match=match):
        st_.result(FS, names=["a", "b"])
