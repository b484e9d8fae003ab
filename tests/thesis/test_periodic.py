"""Periodic compensation: the thesis law (eq. 15-16) and the harmonic resonator filter."""

import numpy as np
import pytest

from inscomp.errors import ConfigError
from inscomp.thesis.compensate import TABLE2, ThesisGains, ThesisLawState, thesis_periodic
from inscomp.thesis.harmonic import HarmonicState, harmonic_periodic, model_for
from inscomp.thesis.kalman import KalmanModel, kalman_filter

DT = 0.01  # s
F0 = 0.2   # Hz


def _sine(n, amp, phase, bias, noise, rng):
    t = np.arange(n) * DT
    w = 2 * np.pi * F0
    x = amp * np.sin(w * t + phase)          # about the mean position
    v = amp * w * np.cos(w * t + phase)      # v(0) != 0 and unknown to the methods
    a = -amp * w * w * np.sin(w * t + phase)
    z = a + bias + noise * rng.normal(size=n)
    return t, z, v, x


def test_harmonic_filter_recovers_a_known_period_sinusoid_plus_bias(rng):
    t, z, v, x = _sine(6000, 0.3, 1.1, 0.15, 0.02, rng)
    model = model_for(F0, 4e-4, DT)           # no bias or initial velocity given
    v_hat, x_hat, b_hat, _ = harmonic_periodic(z, DT, model)
    late = t >= 10.0
    assert np.abs(x_hat - x)[late].max() < 0.005    # m
    assert np.abs(v_hat - v)[late].max() < 0.005    # m/s
    assert np.abs(b_hat - 0.15)[late].max() < 0.005  # m/s^2


def test_harmonic_filter_keeps_the_higher_harmonics(rng):
    t = np.arange(6000) * DT
    w = 2 * np.pi * F0
    x = 0.2 * np.sin(w * t) + 0.05 * np.cos(2 * w * t + 0.3)
    a = -0.2 * w ** 2 * np.sin(w * t) - 0.05 * (2 * w) ** 2 * np.cos(2 * w * t + 0.3)
    x = x - 0.0  # mean of x is zero
    _, x_hat, _, _ = harmonic_periodic(a + 0.02 * rng.normal(size=t.size), DT,
                                       model_for(F0, 4e-4, DT))
    assert np.abs(x_hat - x)[t >= 10].max() < 0.005  # m


def test_harmonic_chunks_equal_one_call(rng):
    _, z, _, _ = _sine(3000, 0.3, 0.4, 0.1, 0.02, rng)
    z = np.stack([z, -z], axis=1)
    model = model_for(F0, [4e-4, 4e-4], DT)
    v1, x1, b1, _ = harmonic_periodic(z, DT, model)
    st = HarmonicState.new(model, DT)
    parts = [harmonic_periodic(z[a:b], DT, model, state=st)
             for a, b in [(0, 1), (1, 999), (999, 3000)]]
    np.testing.assert_array_equal(np.vstack([p[1] for p in parts]), x1)
    np.testing.assert_array_equal(np.vstack([p[0] for p in parts]), v1)


def _filtered(z):
    a, _ = kalman_filter(z, DT, KalmanModel(q=0.04, r=4e-4))
    return a


def test_thesis_law_bounds_the_drift_that_constant_compensation_lets_grow(rng):
    t, z, v, x = _sine(6000, 0.3, 0.0, 0.002, 0.02, rng)   # 2 mg of bias left after calibration
    a = _filtered(z)
    _, x_law, _ = thesis_periodic(a, DT, 500, ThesisGains.table2(("x",)))
    late = t >= 30.0
    err = np.abs(x_law - x)[late].max()
    assert err < 0.15  # m; a constant compensation would be off by 0.5*0.002*60^2 = 3.6 m


def test_thesis_law_with_the_literal_plus_sign_diverges(rng):
    """The documented sign choice: eq. 15 with '+' feeds the drift back (it grows)."""
    t, z, v, x = _sine(6000, 0.3, 0.0, 0.002, 0.02, rng)
    a = _filtered(z)
    g = ThesisGains.table2(("x",))
    flipped = ThesisGains(alpha_v=[-g.alpha_v[0]], alpha_p=[-g.alpha_p[0]], beta_v=[-g.beta_v[0]],
                          beta_p=[-g.beta_p[0]])
    _, x_plus, _ = thesis_periodic(a, DT, 500, flipped)
    assert np.abs(x_plus - x)[t >= 30].max() > 10.0  # m


def test_thesis_law_chunks_equal_one_call(rng):
    _, z, _, _ = _sine(2500, 0.3, 0.3, 0.01, 0.02, rng)
    a = _filtered(np.stack([z, 0.5 * z, -z], axis=1))
    g = ThesisGains.table2()
    v1, x1, _ = thesis_periodic(a, DT, 500, g, d_v=[-1e-4, 0, 1e-4])
    st = ThesisLawState.new(3, 500)
    parts = [thesis_periodic(a[p:q], DT, 500, g, d_v=[-1e-4, 0, 1e-4], state=st)
             for p, q in [(0, 1), (1, 499), (499, 501), (501, 2500)]]
    np.testing.assert_array_equal(np.vstack([p[1] for p in parts]), x1)
    np.testing.assert_array_equal(np.vstack([p[0] for p in parts]), v1)


def test_sliding_peaks_match_a_brute_force_window(rng):
    """The law's max/min over the last L table entries, against a direct computation."""
    n, L = 1200, 37
    a = rng.normal(size=(n, 1))
    g = ThesisGains(alpha_v=[0.0], alpha_p=[0.0], beta_v=[1.0], beta_p=[0.0])
    v, _, _ = thesis_periodic(a, DT, L, g, rule="rectangular")
    # with alpha = 0 and beta_v = 1: v = vbar - mid(vbar over the last L)/L, vbar = v_prev + a dt
    vbar = np.empty(n)
    vv = 0.0
    ring = []
    for i in range(n):
        vb = vv + (a[i, 0] * DT if i else 0.0)
        ring.append(vb)
        win = ring[-L:]
        vv = vb - 0.5 * (max(win) + min(win)) / L if i >= L else vb
        vbar[i] = vv
    np.testing.assert_allclose(v[:, 0], vbar, atol=1e-14)


def _law_reference(a, L, g, d_v, d_p):
    """Eq. 11-16 for one axis as the thesis writes them, sample by sample in plain Python:
    trapezoidal increments, the law from the first sample with a full table on, the peaks
    over the last L table values, D applied as D / L."""
    av, bv, ap, bp = g
    v = np.zeros(len(a))
    x = np.zeros(len(a))
    vbar, xbar = [], []
    D_v = D_p = 0.0
    for i in range(len(a)):
        vb = 0.0 if i == 0 else v[i - 1] + (0.5 * (a[i - 1] + a[i]) * DT + d_v)
        vbar.append(vb)
        if i >= L:
            win = vbar[-L:]
            D_v = bv * 0.5 * (max(win) + min(win)) + av * (vb - vbar[-L - 1] - D_v)
            vb = vb - D_v / L
        v[i] = vb
        xb = 0.0 if i == 0 else x[i - 1] + (0.5 * (v[i - 1] + v[i]) * DT + d_p)
        xbar.append(xb)
        if i >= L:
            win = xbar[-L:]
            D_p = bp * 0.5 * (max(win) + min(win)) + ap * (xb - xbar[-L - 1] - D_p)
            xb = xb - D_p / L
        x[i] = xb
    return v, x


def test_thesis_law_matches_a_literal_per_sample_reference(rng):
    """The kernel (generic path, then the steady tiles, several blocks and tiles) against
    the equations written out: equal to rounding."""
    n, L = 5000, 37
    a = np.cumsum(rng.normal(scale=0.05, size=(n, 2)), axis=0)
    g = ThesisGains(alpha_v=[0.5, 0.3], alpha_p=[0.5, 0.2], beta_v=[6.0, 1.0], beta_p=[2.0, 0.5])
    d_v, d_p = [-1e-4, 2e-4], [1e-6, 0.0]
    v, x, _ = thesis_periodic(a, DT, L, g, d_v=d_v, d_p=d_p)
    for j in range(2):
        v_ref, x_ref = _law_reference(a[:, j], L, (g.alpha_v[j], g.beta_v[j], g.alpha_p[j],
                                                   g.beta_p[j]), d_v[j], d_p[j])
        np.testing.assert_allclose(v[:, j], v_ref, rtol=0, atol=1e-12 * np.abs(v_ref).max())  # m/s
        np.testing.assert_allclose(x[:, j], x_ref, rtol=0, atol=1e-12 * np.abs(x_ref).max())  # m


def test_table2_preset_is_the_thesis_table():
    g = ThesisGains.table2()
    assert (g.alpha_v, g.alpha_p, g.beta_v, g.beta_p) == ((0.5, 0.5, 0.5), (0.5, 0.1, 0.1),
                                                          (6.0, 5.0, 5.0), (2.0, 1.0, 4.0))
    assert TABLE2["z"] == (0.5, 0.1, 5.0, 4.0)


def test_period_too_short_is_refused():
    with pytest.raises(ConfigError, match="at least 2 samples"):
        thesis_periodic(np.zeros(10), DT, 1, ThesisGains.table2(("x",)))
