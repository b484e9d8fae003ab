"""waves.SeaStateStream: a record pushed in pieces gives sea_state's numbers of the whole
record to the last bit (any pieces, several groups of windows, overlap, directions, either
quantity), holds a bounded part of it, and raises sea_state's errors at the sample where the
problem is."""

from dataclasses import fields
from unittest import mock

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import inscomp.waves.seastate as ss
from inscomp.errors import InputError
from inscomp.waves import SeaStateStream, WaveOptions, sea_state

FS = 4.0            # Hz
OPTS = dict(window_s=60.0, segment_s=20.0, margin_s=10.0)


def _record(n, seed=0):
    rng = np.random.default_rng(seed)
    t = 500.0 + np.arange(n) / FS
    f = np.linspace(0.08, 0.4, 24)
    ph = rng.uniform(0, 2 * np.pi, (3, f.size))
    amp = 0.3 * np.exp(-0.5 * ((f - 0.15) / 0.05) ** 2)
    x = np.cos(2 * np.pi * f[None, None, :] * t[None, :, None] + ph[:, None, :]) @ amp
    x += 0.01 * rng.standard_normal(x.shape)
    return t, x[0], np.column_stack([0.8 * x[0] + 0.3 * x[1], x[2]])


def _same(a, b):
    for f in fields(a):
        x, y = getattr(a, f.name), getattr(b, f.name)
        if isinstance(x, np.ndarray):
            assert x.dtype == y.dtype and np.array_equal(x, y, equal_nan=True), f.name
        elif isinstance(x, dict):
            assert x.keys() == y.keys(), f.name
            for k in x:
                assert np.array_equal(x[k], y[k], equal_nan=True), (f.name, k)
        elif f.name == "heave_preview":
            if x is None:
                assert y is None
                continue
            assert x.block == y.block and x.shown_start_s == y.shown_start_s
            for k in ("low", "high", "samples"):
                assert np.array_equal(getattr(x, k), getattr(y, k)), k
        else:
            assert x == y, f.name


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(n=st.integers(300, 2600), cuts=st.lists(st.integers(1, 2600), max_size=6),
       overlap=st.sampled_from([0.0, 0.5, 0.75]), directional=st.booleans(),
       quantity=st.sampled_from(["displacement", "acceleration"]),
       group=st.sampled_from([240, 500, 1 << 20]), seed=st.integers(0, 3))
def test_pieces_give_the_whole_records_numbers_bit_for_bit(n, cuts, overlap, directional,
                                                           quantity, group, seed):
    t, z, hz = _record(n, seed)
    opts = WaveOptions(overlap=overlap, **OPTS)
    with mock.patch.object(ss, "GROUP_SAMPLES", group):
        whole = sea_state(t, z, horizontal=hz if directional else None, quantity=quantity,
                          options=opts)
        s = SeaStateStream(quantity=quantity, horizontal=directional, options=opts,
                           heave_limit=None)
        edges = sorted({0, n, *(c for c in cuts if c < n)})
        for a, b in zip(edges[:-1], edges[1:], strict=True):
            s.push(t[a:b], z[a:b], hz[a:b] if directional else None)
        _same(s.finish(), whole)
    # the windows' groups: at most one group's samples (and a piece) held at a time
    assert whole.n_windows == (n - 240) // max(1, int(round(240 * (1 - overlap)))) + 1


def test_groups_change_no_window_beyond_rounding():
    """Windows analysed in groups of 1, 3 or all give the same parameters to rounding
    (the grouping is fixed so that pieces give the same bits; it is not a model choice)."""
    t, z, hz = _record(3000)
    opts = WaveOptions(**OPTS)
    res = {}
    for g in (240, 720, 1 << 20):
        with mock.patch.object(ss, "GROUP_SAMPLES", g):
            res[g] = sea_state(t, z, horizontal=hz, options=opts)
    for g in (240, 720):
        for k in ("hm0_m", "tp_s", "tm02_s", "hmax_m", "dm_rad"):
            np.testing.assert_allclose(getattr(res[g], k), getattr(res[1 << 20], k),
                                       rtol=1e-12, atol=1e-12)   # m, s, rad


def test_the_stream_holds_a_group_not_the_record():
    """Pushing a long record in pieces, the samples held stay within a group and a piece."""
    t, z, _ = _record(40_000)
    opts = WaveOptions(**OPTS)
    with mock.patch.object(ss, "GROUP_SAMPLES", 960):
        s = SeaStateStream(options=opts)
        most = 0
        for a in range(0, t.size, 700):
            s.push(t[a:a + 700], z[a:a + 700])
            most = max(most, sum(p[0].size for p in s._held))
        res = s.finish()
    assert res.n_windows == 40_000 // 240
    assert most <= 960 + 2 * 40 + 700 + 240      # a group, its margins, a piece, a window
    assert res.heave_m is None                   # heave_limit=0: not kept
    assert res.heave_preview.low.shape == (res.n_windows, 240)


def test_heave_is_kept_up_to_its_limit_and_the_preview_always():
    t, z, _ = _record(2400)
    opts = WaveOptions(**OPTS)
    kept = SeaStateStream(options=opts, heave_limit=2400)
    dropped = SeaStateStream(options=opts, heave_limit=2399)
    for s in (kept, dropped):
        s.push(t, z)
    a, b = kept.finish(), dropped.finish()
    assert a.heave_m.shape == (10, 240) and b.heave_m is None
    assert np.array_equal(a.heave_preview.low, b.heave_preview.low)
    ok = (a.qc_flag <= 2) & np.isfinite(a.hm0_m)  # the largest Hm0 that passed, else of all
    i = int(np.argmax(np.where(ok, a.hm0_m, -np.inf)) if ok.any() else np.nanargmax(a.hm0_m))
    assert a.heave_preview.shown_start_s == a.start_s[i]
    assert np.array_equal(a.heave_preview.samples, a.heave_m[i])
    # 240-sample windows: blocks of one sample, the envelope is the heave itself
    assert a.heave_preview.block == 1
    assert np.array_equal(a.heave_preview.low, a.heave_m)
    assert np.array_equal(a.heave_preview.high, a.heave_m)


def test_errors_name_the_sample_of_the_record():
    t, z, _ = _record(2000)
    bad = z.copy()
    bad[1500] = np.nan
    s = SeaStateStream(options=WaveOptions(**OPTS))
    s.push(t[:1000], bad[:1000])
    with pytest.raises(InputError, match="Expected finite vertical, got nan at index 1500"):
        s.push(t[1000:], bad[1000:])
    gap = t.copy()
    gap[1200:] += 2.0
    with pytest.raises(InputError, match="got a gap of 2.25 s after t = 799.75 s "
                                         r"\(index 1199\)") as whole:
        sea_state(gap, z, options=WaveOptions(**OPTS))
    s = SeaStateStream(options=WaveOptions(**OPTS))
    s.push(gap[:1200], z[:1200])
    with pytest.raises(InputError) as piece:
        s.push(gap[1200:], z[1200:])
    assert str(piece.value) == str(whole.value) and piece.value.row == whole.value.row == 1200
    back = t.copy()
    back[1600] = back[1598]
    s = SeaStateStream(options=WaveOptions(**OPTS))
    s.push(back[:1599], z[:1599])
    with pytest.raises(InputError, match="strictly increasing time.* at index 1600"):
        s.push(back[1599:], z[1599:])
    s = SeaStateStream(options=WaveOptions(**OPTS))
    s.push(t[:200], z[:200])
    with pytest.raises(InputError, match="at least one window long"):
        s.finish()
    with pytest.raises(RuntimeError, match="push after finish"):
        s.push(t[200:300], z[200:300])
