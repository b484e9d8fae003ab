"""``inscomp._envelope``: the min/max envelope of a series pushed in pieces covers every
sample, does not depend on the pieces, keeps every sample of a short series and holds
between ``bins`` and ``2 bins`` bins of a long one; ``block_minmax`` is the heave envelope
``waves`` drew before it moved here."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from inscomp._envelope import Envelope, block_minmax


def _series(rng, n, width):
    v = rng.normal(0.0, 1.0, (n, width)).cumsum(axis=0)
    v[rng.random((n, width)) < 0.05] = np.nan             # NaN here and there
    if n > 40:
        v[10:30, 0] = np.nan                              # and a run of them
    return np.arange(n) * 0.01 + 100.0, v


def _pushed(t, v, cuts, bins):
    env = Envelope(v.shape[1], bins=bins)
    for a, b in zip([0, *cuts], [*cuts, t.size], strict=True):
        env.push(t[a:b], v[a:b])
    return env.band()


@settings(max_examples=60, deadline=None)
@given(n=st.integers(1, 3000), width=st.integers(1, 3), bins=st.integers(1, 64),
       seed=st.integers(0, 2**31), pieces=st.integers(0, 12))
def test_the_envelope_covers_every_sample_whatever_the_pieces(n, width, bins, seed, pieces):
    rng = np.random.default_rng(seed)
    t, v = _series(rng, n, width)
    cuts = sorted(rng.integers(0, n + 1, pieces).tolist())
    band = _pushed(t, v, cuts, bins)
    whole = _pushed(t, v, [], bins)
    for a, b in zip((band.t_first, band.t_last, band.low, band.high),
                    (whole.t_first, whole.t_last, whole.low, whole.high), strict=True):
        np.testing.assert_array_equal(a, b)               # the pieces change nothing
    assert band.n == n and band.block == whole.block
    k = band.block
    nb = -(-n // k)
    assert band.low.shape == (nb, width)
    if n > 2 * bins:
        assert bins <= nb <= 2 * bins
    else:
        assert k == 1 and band.exact
    i = np.arange(n) // k                                 # the bin of each sample
    np.testing.assert_array_equal(band.t_first, t[::k])
    np.testing.assert_array_equal(band.t_last, t[np.minimum(np.arange(nb) * k + k - 1, n - 1)])
    ok = np.isfinite(v)
    assert np.all(band.low[i][ok] <= v[ok]) and np.all(v[ok] <= band.high[i][ok])
    for j in range(width):                                # and the extremes are samples
        for b in range(nb):
            x = v[b * k:(b + 1) * k, j]
            x = x[np.isfinite(x)]
            if x.size:
                assert band.low[b, j] == x.min() and band.high[b, j] == x.max()
            else:
                assert np.isnan(band.low[b, j]) and np.isnan(band.high[b, j])


def test_a_short_series_is_kept_sample_by_sample():
    t = np.arange(10.0)
    v = np.sin(t)
    env = Envelope(bins=5)
    env.push(t[:3], v[:3])
    env.push(t[3:], v[3:])
    band = env.band()
    assert band.exact
    np.testing.assert_array_equal(band.low[:, 0], v)
    x, lo, hi = band.steps()
    np.testing.assert_array_equal(x, t)
    env.push([10.0], [np.sin(10.0)])                      # 11 > 2 bins: pairs
    band = env.band()
    assert band.block == 2 and band.low.shape == (6, 1)
    x, lo, hi = band.steps()
    np.testing.assert_array_equal(x[:4], [0.0, 1.0, 2.0, 3.0])   # each bin's first and last
    np.testing.assert_array_equal(x[-2:], [10.0, 10.0])
    assert lo[0] == lo[1] == min(v[0], v[1])


def test_block_minmax_is_the_heave_envelope_waves_drew_before():
    rng = np.random.default_rng(3)
    for m, n in ((4, 1000), (3, 1001), (1, 7)):
        heave = rng.normal(0.0, 1.0, (m, n))
        block = -(-n // 500)
        nb = -(-n // block)
        r = np.pad(heave, ((0, 0), (0, nb * block - n)), mode="edge").reshape(m, nb, block)
        low, high = block_minmax(heave, block, axis=1)
        np.testing.assert_array_equal(low, r.min(axis=2))
        np.testing.assert_array_equal(high, r.max(axis=2))
    with pytest.raises(ValueError, match="at least 1 sample"):
        block_minmax(heave, 0)
