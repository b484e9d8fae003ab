"""``_kernels.eskf``: the sparse propagation against the dense matrices it avoids, the
expanded Joseph form against the textbook one, the Jacobians of the antenna and vehicle
velocity models against finite differences (the lever arm in the GNSS velocity update), the
layouts, and the stationary detector's chi-square threshold."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation
from scipy.stats import chi2

from inscomp._kernels import eskf as ke
from inscomp._kernels import strapdown as ks
from inscomp.nav import earth
from inscomp.nav import rotations as rot


def _dense_F(Fb, dd, lay):
    ns = lay.ns
    F = np.zeros((ns, ns))
    F[0:3, 0:3], F[0:3, 3:6] = Fb[0], np.eye(3)
    F[3:6, 0:3], F[3:6, 3:6], F[3:6, 6:9], F[3:6, 9:12] = Fb[1], Fb[2], Fb[3], Fb[4]
    F[6:9, 0:3], F[6:9, 3:6], F[6:9, 6:9], F[6:9, 12:15] = Fb[5], Fb[6], Fb[7], Fb[8]
    if lay.sa >= 0:
        F[3:6, lay.sa:lay.sa + 3] = Fb[9]
        F[6:9, lay.sg:lay.sg + 3] = Fb[10]
    F[9:, 9:] = np.diag(dd[:ns - 9])
    return F


@pytest.mark.parametrize("lay", [ke.state_layout(),
                                 ke.state_layout(scale_factors=True, mount=True, odometer=True,
                                                 time_offset=True, velocity_latency=True)])
def test_propagation_uses_the_sparse_product_exactly(lay):
    rng = np.random.default_rng(2)
    Fb = rng.normal(size=(11, 3, 3))
    dd = rng.normal(size=ke.NS_MAX - 9)
    X = rng.normal(size=(lay.ns, lay.ns))
    out = np.empty_like(X)
    ke.phi_times(Fb, dd, 0.01, X, out, lay.sa, lay.sg)
    F = _dense_F(Fb, dd, lay)
    assert np.allclose(out, (np.eye(lay.ns) + 0.01 * F) @ X, rtol=0, atol=1e-13)
    # P <- Phi P Phi^T (+ Q) keeps P exactly symmetric
    prm = ke.pack_params(lever_arm_b=0.0, accel_psd=1e-6, gyro_psd=1e-8, accel_bias_f=0.0,
                         accel_bias_psd=1e-9, gyro_bias_f=0.0, gyro_bias_psd=1e-12, gate_pos=0.0,
                         gate_vel=0.0, cov_interval_s=0.01, coning=True, sculling=True,
                         yaw_sd=0.1, gate_reset_s=1.0, use_velocity=True, layout=lay)
    P = X @ X.T
    P0 = P.copy()
    C = rot.euler_to_dcm([0.1, -0.2, 0.7])
    ke.propagate_cov(P, Fb, dd, 0.01, C, prm, np.empty_like(P), np.empty_like(P), False, False)
    Phi = np.eye(lay.ns) + 0.01 * F
    assert np.array_equal(P, P.T)
    ref = Phi @ P0 @ Phi.T
    assert np.max(np.abs(P - ref)) < 1e-12 * np.max(np.abs(ref)) + 1e-7  # the Q added


def test_expanded_joseph_form_equals_the_textbook_one_for_any_gain():
    rng = np.random.default_rng(5)
    ns, m = 21, 3
    L = rng.normal(size=(ns, ns))
    P = L @ L.T + ns * np.eye(ns)
    H = rng.normal(size=(m, ns))
    R = np.array([0.5, 1.0, 2.0])
    y = rng.normal(size=m)
    for first_free in (ns, 6):          # optimal gain, and consider states from 6 on
        A = np.zeros((ns, 3))
        S = np.zeros((3, 3))
        Si = np.zeros((3, 3))
        ke._innovation_cov(P, H, m, R, A, S)
        assert ke._inv_small(S, m, Si)
        Pk = P.copy()
        K, KS, dx = np.zeros((ns, 3)), np.zeros((ns, 3)), np.zeros(ns)
        ke._apply_update(Pk, A, S, Si, y, m, K, KS, dx, first_free)
        Kref = P @ H.T @ np.linalg.inv(H @ P @ H.T + np.diag(R))
        Kref[first_free:] = 0.0
        IKH = np.eye(ns) - Kref @ H
        ref = IKH @ P @ IKH.T + Kref @ np.diag(R) @ Kref.T
        assert np.allclose(Pk, ref, rtol=1e-10, atol=1e-10)
        assert np.allclose(dx, Kref @ y, rtol=1e-12, atol=1e-12)
        assert np.array_equal(Pk, Pk.T)


@pytest.mark.parametrize("m", [1, 2, 3])
def test_sparse_update_equals_the_dense_reference(m):
    """The filter's update (``_innovation_cov_cols`` over H's non-zero columns, the regrouped
    Joseph form ``_joseph``) against the dense expanded form it replaced and the textbook
    ``(I - K H) P (I - K H)^T + K R K^T``: ``A``, ``S`` the same bits, ``P`` to 1e-13 of its
    largest entry, exactly symmetric and positive definite; consider states included."""
    rng = np.random.default_rng(7 + m)
    ns = 24
    L = rng.normal(size=(ns, ns))
    P = L @ L.T * 1e-2 + np.diag(rng.uniform(0.1, 2.0, ns))
    P = 0.5 * (P + P.T)
    H = np.zeros((3, ns))
    cols = rng.choice(ns, size=7, replace=False)
    H[:m, cols] = rng.normal(size=(m, cols.size))
    R = np.array([0.3, 0.7, 1.5])
    y = rng.normal(size=3)
    for first_free in (ns, 6):
        A0, S0, A1, S1 = (np.zeros((ns, 3)), np.zeros((3, 3)), np.zeros((ns, 3)), np.zeros((3, 3)))
        ke._innovation_cov(P, H, m, R, A0, S0)
        nz = np.empty(ns, np.int64)
        nnz = ke._columns(H, m, nz)
        assert list(nz[:nnz]) == sorted(cols)
        ke._innovation_cov_cols(P, H, m, R, A1, S1, nz, nnz)
        assert np.array_equal(A0, A1) and np.array_equal(S0, S1)
        Si = np.zeros((3, 3))
        assert ke._inv_small(S0, m, Si)
        P0, P1 = P.copy(), P.copy()
        K0, KS0, dx0 = np.zeros((ns, 3)), np.zeros((ns, 3)), np.zeros(ns)
        K1, KS1, dx1 = np.zeros((ns, 3)), np.zeros((ns, 3)), np.zeros(ns)
        ke._apply_update(P0, A0, S0, Si, y, m, K0, KS0, dx0, first_free)
        ke._joseph(P1, A1, S1, Si, y, m, K1, KS1, dx1, first_free, np.empty((6, ns)))
        assert np.array_equal(dx0, dx1) and np.array_equal(K0, K1)
        assert np.max(np.abs(P1 - P0)) < 1e-13 * np.max(np.abs(P0))
        assert np.array_equal(P1, P1.T)
        IKH = np.eye(ns) - K1[:, :m] @ H[:m]
        ref = IKH @ P @ IKH.T + K1[:, :m] @ np.diag(R[:m]) @ K1[:, :m].T
        assert np.allclose(P1, ref, rtol=0, atol=1e-12 * np.max(np.abs(ref)))
        assert np.linalg.eigvalsh(P1).min() > 0.0


def test_small_inverses():
    rng = np.random.default_rng(1)
    for m in (1, 2, 3):
        L = rng.normal(size=(m, m))
        S = np.zeros((3, 3))
        S[:m, :m] = L @ L.T + np.eye(m)
        Si = np.zeros((3, 3))
        assert ke._inv_small(S, m, Si)
        assert np.allclose(Si[:m, :m] @ S[:m, :m], np.eye(m), atol=1e-12)
    S = np.zeros((3, 3))
    assert not ke._inv_small(S, 2, np.zeros((3, 3)))  # not positive definite


# ---- Jacobians against finite differences ------------------------------------------------

_LAY = ke.state_layout(scale_factors=True, mount=True, odometer=True, time_offset=True,
                       velocity_latency=True)


def _prm(lever=(0.0, 0.0, 0.0), axle=(0.0, 0.0, 0.0)):
    return ke.pack_params(lever_arm_b=lever, accel_psd=0.0, gyro_psd=0.0, accel_bias_f=0.0,
                          accel_bias_psd=0.0, gyro_bias_f=0.0, gyro_bias_psd=0.0, gate_pos=0.0,
                          gate_vel=0.0, cov_interval_s=0.01, coning=True, sculling=True,
                          yaw_sd=0.1, gate_reset_s=1.0, use_velocity=True, layout=_LAY,
                          axle_b=axle)


def _state():
    rpy = np.deg2rad([8.0, -4.0, 130.0])
    nav = ks.new_nav_state(np.deg2rad(52.0), 0.1, 80.0, [6.0, -3.0, 0.2], rot.euler_to_quat(rpy))
    nav[16:19] = [0.8, 1.5, -0.1]   # n-frame acceleration
    w_b = np.array([0.05, -0.3, 0.9])
    return nav, w_b


def _perturbed(nav, w_b, nom, dx):
    """State with the error ``dx`` (error = estimate - truth) added."""
    lat, lon, h = nav[0], nav[1], nav[2]
    R_M, R_N = earth.principal_radii(lat)
    q = Rotation.from_rotvec(-dx[6:9]) * Rotation.from_quat(nav[6:10], scalar_first=True)
    out = nav.copy()
    out[0] = lat + dx[0] / (R_M + h)
    out[1] = lon + dx[1] / ((R_N + h) * np.cos(lat))
    out[2] = h - dx[2]
    out[3:6] = nav[3:6] + dx[3:6]
    out[6:10] = q.as_quat(scalar_first=True)
    w = w_b - dx[12:15] - w_b * dx[_LAY.sg:_LAY.sg + 3]
    n2 = nom.copy()
    n2[ke.NOM_MOUNT:ke.NOM_MOUNT + 2] += dx[_LAY.mount:_LAY.mount + 2]
    return out, w, n2


def _fd_check(fun, H, scale, tol):
    """Compare central differences of ``fun(dx)`` (3,) with ``H`` column by column."""
    for j in range(_LAY.ns):
        d = np.zeros(_LAY.ns)
        d[j] = scale[j]
        num = (fun(d) - fun(-d)) / (2 * scale[j])
        assert np.allclose(num, H[:, j], rtol=tol, atol=tol * (np.abs(H).max() + 1e-12)), \
            (_LAY.names()[j], num, H[:, j])


def _scales():
    s = np.full(_LAY.ns, 1e-6)
    s[0:3] = 1e-3
    s[3:6] = 1e-4
    return s


def test_antenna_velocity_with_its_lever_arm_jacobian():
    nav, w_b = _state()
    lever = np.array([1.5, -0.7, -2.0])
    prm = _prm(lever=lever)
    lag, nom = 0.03, ke.new_nominal()
    C = rot.quat_to_dcm(nav[6:10])
    v, H = np.empty(3), np.empty((3, _LAY.ns))
    ke.antenna_velocity(nav, C, w_b, lag, prm, v, H)
    # the value: IMU velocity + the lever arm's rotation (relative to n) - the lag
    w_in = earth.omega_ie_n(nav[0]) + earth.omega_en_n(nav[0], nav[2], nav[3:6])
    w_nb_b = w_b - C.T @ w_in
    expected = nav[3:6] + C @ np.cross(w_nb_b, lever) - nav[16:19] * lag
    assert np.allclose(v, expected, rtol=0, atol=1e-12)  # m/s

    def fun(d):
        n2, w2, _ = _perturbed(nav, w_b, nom, d)
        out, Hs = np.empty(3), np.empty((3, _LAY.ns))
        ke.antenna_velocity(n2, rot.quat_to_dcm(n2[6:10]), w2,
                            lag + d[_LAY.td] + d[_LAY.tdv], prm, out, Hs)
        return out

    _fd_check(fun, H, _scales(), 1e-5)
    # the lever arm is what makes the attitude and gyro-bias columns
    assert np.abs(H[:, 12:15]).max() > 1.0
    ke.antenna_velocity(nav, C, w_b, lag, _prm(), v, H)
    assert np.abs(H[:, 12:15]).max() == 0.0


def test_vehicle_velocity_jacobian_with_mounting_and_axle():
    nav, w_b = _state()
    axle = np.array([-1.4, 0.2, 0.5])
    prm = _prm(axle=axle)
    nom = ke.new_nominal(mount=np.deg2rad([1.5, -2.5]))
    C = rot.quat_to_dcm(nav[6:10])
    vv, Hv = np.empty(3), np.empty((3, _LAY.ns))
    ke.vehicle_velocity(nav, C, nav[3:6].copy(), w_b, nom, prm, Hv, vv)
    C_bv = rot.euler_to_dcm([0.0, *np.deg2rad([1.5, -2.5])])
    expected = C_bv.T @ (C.T @ nav[3:6] + np.cross(w_b, axle))
    assert np.allclose(vv, expected, rtol=0, atol=1e-12)  # m/s

    def fun(d):
        n2, w2, nm2 = _perturbed(nav, w_b, nom, d)
        out, Hs = np.empty(3), np.empty((3, _LAY.ns))
        ke.vehicle_velocity(n2, rot.quat_to_dcm(n2[6:10]), n2[3:6].copy(), w2, nm2, prm, Hs, out)
        return out

    _fd_check(fun, Hv, _scales(), 1e-5)


def test_layouts_name_every_state():
    assert ke.state_layout().ns == 15
    full = _LAY
    assert full.ns == 26 and len(full.names()) == 26
    assert full.names()[full.td] == "dtime_offset" and full.names()[full.tdv] == "dvel_latency"
    assert ke.state_layout(scale_factors=True).names()[15:21] == (
        "dsa_x", "dsa_y", "dsa_z", "dsg_x", "dsg_y", "dsg_z")
    pairs = dict(ke.error_to_nominal(full))
    assert pairs[full.odo] == ke.NOM_ODO and pairs[full.mount + 1] == ke.NOM_MOUNT + 1


def test_stationary_detector_threshold_is_the_chi2_quantile_at_rest():
    """At rest W times the statistic is chi-square with 6 W dof: the threshold at p = 0.99
    is exceeded by about 1 % of independent windows; a slow turn (2 deg/s) never passes."""
    rng = np.random.default_rng(3)
    W, sa, sg, g = 50, 0.015, 1e-3, 9.81
    gamma = chi2.ppf(0.99, 6 * W) / W
    prm = ke.pack_params(lever_arm_b=0.0, accel_psd=0.0, gyro_psd=0.0, accel_bias_f=0.0,
                         accel_bias_psd=0.0, gyro_bias_f=0.0, gyro_bias_psd=0.0, gate_pos=0.0,
                         gate_vel=0.0, cov_interval_s=0.01, coning=True, sculling=True,
                         yaw_sd=0.1, gate_reset_s=1.0, use_velocity=True, det_sigma_a=sa,
                         det_sigma_g=sg)
    C = rot.euler_to_dcm([0.02, -0.01, 1.0])
    f_b = C.T @ np.array([0.0, 0.0, -g])

    def stat(rate):
        fst = np.zeros(ke.FST_SIZE)
        fst[ke.FST_GRAV] = g
        det = np.zeros((W, 6))
        det[:, :3] = f_b + rng.normal(size=(W, 3)) * sa
        det[:, 3:] = rate + rng.normal(size=(W, 3)) * sg
        for i in range(W):
            ke._det_sums(fst, det, i, 1.0)
        return ke._det_stat(fst, C, W, prm)

    trials = 4000
    alarms = np.mean([stat(0.0) > gamma for _ in range(trials)])
    assert abs(alarms - 0.01) < 4 * np.sqrt(0.01 * 0.99 / trials)  # binomial 4 sigma
    assert min(stat(np.deg2rad([0.0, 0.0, 2.0])) for _ in range(50)) > gamma
