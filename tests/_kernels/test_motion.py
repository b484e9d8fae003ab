"""The VRU kernel's fast paths against their dense references (``_kernels.motion``).

The covariance propagation uses the transition in closed form (``_phi_left`` / ``_phi_right``)
instead of a dense 23-state product, the measurement update a rank-one form of the Joseph
update on the upper triangle, the delayed smoother its block loop in numba, the zero-phase
high-pass its own biquads: each is checked here against the plain matrix algebra, scipy, or
the numpy composition it replaced.
"""

import math

import numpy as np
import pytest
from scipy.linalg import expm
from scipy.signal import butter, sosfilt_zi, sosfiltfilt

from inscomp._kernels import motion as k
from inscomp.motion import run_vru, vru_delayed, vru_settings
from inscomp.motion.pipeline import to_vessel_axes, vessel_columns
from inscomp.motion.vru import fuse_attitude
from inscomp.sim import sea


def _random_dcm(rng):
    q = rng.standard_normal(4)
    q /= np.linalg.norm(q)
    w, x, y, z = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def _dense_phi(Cm, fm, T, wave):
    """``expm(F T)`` of the module docstring's error model, built densely."""
    F = np.zeros((k.NS, k.NS))
    F[k.ERR_ATT:k.ERR_ATT + 2, k.ERR_BG:k.ERR_BG + 3] = Cm[:2]
    F[k.ERR_VEL:k.ERR_VEL + 3, k.ERR_BA:k.ERR_BA + 3] = -Cm
    F[k.ERR_VEL + 0, k.ERR_ATT + 1] = -fm[2]
    F[k.ERR_VEL + 1, k.ERR_ATT + 0] = fm[2]
    F[k.ERR_VEL + 2, k.ERR_ATT + 0] = -fm[1]
    F[k.ERR_VEL + 2, k.ERR_ATT + 1] = fm[0]
    F[k.ERR_POS:k.ERR_POS + 3, k.ERR_VEL:k.ERR_VEL + 3] = np.eye(3)
    F[k.ERR_POS, k.ERR_VBAR] = F[k.ERR_POS + 1, k.ERR_VBAR + 1] = -1.0
    for i in range(3):
        w0, z = wave[i, 0], wave[i, 1]
        F[k.ERR_WI + i, k.ERR_WD + i] = 1.0
        F[k.ERR_WD + i, k.ERR_WI + i] = -w0 * w0
        F[k.ERR_WD + i, k.ERR_WD + i] = -2.0 * z * w0
    return expm(F * T)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_closed_form_transition_is_the_matrix_exponential(seed):
    rng = np.random.default_rng(seed)
    Cm = _random_dcm(rng)
    fm = np.array([0.3, -0.2, -9.8]) + 0.1 * rng.standard_normal(3)      # m/s^2
    T = 0.25                                                               # s
    wave = np.column_stack([rng.uniform(0.4, 1.5, 3), np.full(3, 0.25), np.ones(3)])
    Phi = _dense_phi(Cm, fm, T, wave)
    ew = np.empty((3, 4))
    for i in range(3):
        w0, z = wave[i, :2]
        ew[i] = k._expm2(0.0, T, -w0 * w0 * T, -2.0 * z * w0 * T)
    X = rng.standard_normal((k.NS, k.NS))
    left = X.copy()
    k._phi_left(left, Cm, fm, T, ew)
    np.testing.assert_allclose(left, Phi @ X, rtol=0, atol=1e-12)
    right = X.copy()
    k._phi_right(right, Cm, fm, T, ew)
    np.testing.assert_allclose(right, X @ Phi.T, rtol=0, atol=1e-12)


@pytest.mark.parametrize("b", [k.ERR_WD + 1, -1])
def test_the_update_is_the_joseph_form_with_the_heading_kept_out(b):
    """``x[a] - x[b] = r`` (and ``x[a] = r``) against ``(I - K H) P (I - K H)^T + K R K^T``
    with the gain whose entries of ``phi_z`` and of the vertical gyro bias are removed."""
    rng = np.random.default_rng(5)
    A = rng.standard_normal((k.NS, k.NS))
    P = A @ A.T / k.NS
    a, R, resid = k.ERR_POS + 1, 0.05, 0.3
    c3 = np.array([0.1, -0.2, 0.97])
    c3 /= np.linalg.norm(c3)
    H = np.zeros(k.NS)
    H[a] = 1.0
    if b >= 0:
        H[b] = -1.0
    dx0 = 0.01 * rng.standard_normal(k.NS)
    s = H @ P @ H + R
    K = P @ H / s
    K[k.ERR_ATT + 2] = 0.0
    K[k.ERR_BG:k.ERR_BG + 3] -= (K[k.ERR_BG:k.ERR_BG + 3] @ c3) * c3
    IKH = np.eye(k.NS) - np.outer(K, H)
    P_ref = IKH @ P @ IKH.T + R * np.outer(K, K)
    dx_ref = dx0 + K * (resid - H @ dx0)
    Pk, dx = P.copy(), dx0.copy()
    k._update2(Pk, dx, a, b, resid, R, np.empty(k.NS), c3)
    k._mirror(Pk)
    np.testing.assert_allclose(Pk, P_ref, rtol=0, atol=1e-12)
    np.testing.assert_allclose(dx, dx_ref, rtol=0, atol=1e-14)
    np.testing.assert_array_equal(Pk, Pk.T)                        # exactly symmetric


def _back(x, k_, sign=1.0):
    x = sign * x[::-1]
    return np.vstack([x[1:], x[-1:]])[:k_]


def _rotate_z(x, ang):
    c, s = math.cos(ang), math.sin(ang)
    out = x.copy()
    out[:, 0] = c * x[:, 0] - s * x[:, 1]
    out[:, 1] = s * x[:, 0] + c * x[:, 1]
    return out


def test_the_delayed_kernel_is_the_numpy_two_filter_smoother():
    """The block loop in numba against its numpy composition (backward runs on reversed
    copies, :func:`fuse_attitude`, displacements averaged with each run's age weight: 0.001
    before ``SETTLE_S``, 1 from ``SETTLE_S + SETTLE_RAMP_S``, linear between), 1e-12 apart."""
    sim = sea.simulate_sea(sea.SeaState(hs_m=2.0, tp_s=8.0), sea.Vessel(), duration_s=100.0,
                           rate_hz=20.0, profile="industrial-mems",
                           rng=np.random.default_rng(2))
    f, w, dt, st = sim.f_b, sim.omega_ib_b, 0.05, vru_settings()
    delay = 30.0
    fused, fw = vru_delayed(f, w, dt, st, delay_s=delay)
    n, half = f.shape[0], int(round(delay / 2 / dt))
    q, p, v = np.empty((n, 4)), np.empty((n, 3)), np.empty((n, 3))
    for a in range(0, n, half):
        b = min(n, a + half)
        seg = slice(a, min(n, b + half))
        ob = run_vru(np.ascontiguousarray(f[seg][::-1]), np.ascontiguousarray(-w[seg][::-1]),
                     dt, st)
        var_b = _back(ob.var_tilt, b - a)
        w_f = var_b.mean(1) / (var_b + fw.var_tilt[a:b]).mean(1)
        q[a:b], yaw = fuse_attitude(fw.q_nb[a:b], _back(ob.q_nb, b - a), w_f)
        kk = np.arange(a, b)
        r_f = np.clip((kk * dt - k.SETTLE_S) / k.SETTLE_RAMP_S, k.SETTLE_FLOOR, 1.0)
        r_b = np.clip(((seg.stop - 1 - kk) * dt - k.SETTLE_S) / k.SETTLE_RAMP_S,
                      k.SETTLE_FLOOR, 1.0)
        w_p = (r_f / (r_f + r_b))[:, None]
        p[a:b] = w_p * fw.p_n[a:b] + (1 - w_p) * _rotate_z(_back(ob.p_n, b - a), yaw)
        v[a:b] = w_p * fw.v_n[a:b] + (1 - w_p) * _rotate_z(_back(ob.v_n, b - a, -1.0), yaw)
    np.testing.assert_allclose(fused.q_nb, q, rtol=0, atol=1e-12)
    np.testing.assert_allclose(fused.p_n, p, rtol=0, atol=1e-12)                # m
    np.testing.assert_allclose(fused.v_n, v, rtol=0, atol=1e-12)                # m/s
    # the forward run is the realtime one, bit for bit
    np.testing.assert_array_equal(fw.q_nb, run_vru(f, w, dt, st).q_nb)


@pytest.mark.parametrize("n", [10, 31, 4000])
def test_the_zero_phase_biquads_are_scipys_sosfiltfilt_bit_for_bit(n):
    rng = np.random.default_rng(n)
    x = rng.standard_normal((n, 3)).cumsum(axis=0)
    sos = butter(2, 0.04, "highpass", fs=20.0, output="sos")
    out = np.empty_like(x)
    k.sos_filtfilt(x, sos, sosfilt_zi(sos), 9, out)
    want = sosfiltfilt(sos, x, axis=0)
    np.testing.assert_array_equal(out, want)
    k.sos_filtfilt(x, sos, sosfilt_zi(sos), 9, x)                     # in place
    np.testing.assert_array_equal(x, want)


def test_the_vessel_columns_are_the_euler_angles_and_the_turned_displacement():
    rng = np.random.default_rng(9)
    q = rng.standard_normal((500, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    r, v = rng.standard_normal((500, 3)), rng.standard_normal((500, 3))
    rpy, surge, sway, heave, v_surge, v_sway, v_heave = vessel_columns(q, r, v)
    w, x, y, z = q.T
    np.testing.assert_allclose(rpy[:, 0], np.arctan2(2 * (w * x + y * z),
                                                     1 - 2 * (x * x + y * y)), atol=1e-15)
    np.testing.assert_allclose(rpy[:, 1], np.arcsin(2 * (w * y - x * z)), atol=1e-15)
    np.testing.assert_allclose(rpy[:, 2], np.arctan2(2 * (w * z + x * y),
                                                     1 - 2 * (y * y + z * z)), atol=1e-15)
    for got, want in zip((surge, sway, v_surge, v_sway),
                         (*to_vessel_axes(r, rpy[:, 2]), *to_vessel_axes(v, rpy[:, 2])),
                         strict=True):
        np.testing.assert_allclose(got, want, atol=1e-14)                   # m, m/s
    np.testing.assert_array_equal(heave, -r[:, 2])
    np.testing.assert_array_equal(v_heave, -v[:, 2])


@pytest.mark.parametrize("f_c, fs", [(0.01, 20.0), (0.05, 10.0), (0.2, 100.0), (4.0, 10.0)])
def test_closed_form_butterworth_is_scipys(f_c, fs):
    """motion's 2nd-order high-pass section and its step state against scipy's butter and
    sosfilt_zi (to rounding), and the filter they make against sosfiltfilt."""
    from inscomp.motion.pipeline import butter2_highpass

    sos, zi = butter2_highpass(f_c, 1.0 / fs)
    want = butter(2, f_c, "highpass", fs=fs, output="sos")
    np.testing.assert_allclose(sos, want, rtol=1e-12, atol=1e-15)
    # scipy solves for the state numerically (its b sums to ~1e-11, not 0, at low f_c);
    # the closed form is the exact high-pass's
    np.testing.assert_allclose(zi, sosfilt_zi(want), rtol=1e-9, atol=1e-15)
    x = np.random.default_rng(2).standard_normal((500, 2)) + 3.0
    out = np.empty_like(x)
    k.sos_filtfilt(x, sos, zi, 9, out)
    np.testing.assert_allclose(out, sosfiltfilt(want, x, axis=0), rtol=0, atol=1e-10)  # [u]
