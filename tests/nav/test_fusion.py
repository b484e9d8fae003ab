"""Error-state Kalman filter: model against the mechanization, Monte Carlo consistency
(NEES, NIS), honest covariance in outages, outlier rejection, lever arm, smoother."""

from dataclasses import replace

import numpy as np
import pytest
from scipy.linalg import expm
from scipy.spatial.transform import Rotation
from scipy.stats import chi2

from inscomp._kernels import eskf as ke
from inscomp._kernels import strapdown as ks
from inscomp.errors import ConfigError, InputError
from inscomp.nav import earth, fusion
from inscomp.nav import rotations as rot
from inscomp.nav import strapdown as sd
from inscomp.records import GnssRecord
from inscomp.sensors.profiles import load_profile
from inscomp.sim import navsim

# ---------------------------------------------------------------------------------------
# the error model F against the nonlinear mechanization
# ---------------------------------------------------------------------------------------

def _propagate(nav0, f_b, w_b, T, n):
    nav = nav0.copy()
    C = np.empty((3, 3))
    work = np.empty(32)
    for _ in range(n):
        ks.step(w_b * T / n, f_b * T / n, T / n, nav, True, True, C, work)
    return nav


def _perturb(nav, dx):
    """The kernel state ``nav`` with the error ``dx`` (15,) added (estimate = truth + error)."""
    lat, lon, h, v_n, q_nb = ks.nav_fields(nav)
    dr_n, dv_n, phi, _ = ke.error_blocks(dx)
    R_M, R_N = earth.principal_radii(lat)
    q = Rotation.from_rotvec(-phi) * Rotation.from_quat(q_nb, scalar_first=True)
    return ks.new_nav_state(lat + dr_n[0] / (R_M + h), lon + dr_n[1] / ((R_N + h) * np.cos(lat)),
                            h - dr_n[2], v_n + dv_n, q.as_quat(scalar_first=True))


def _nav_error(est, ref):
    """Position, velocity and attitude errors (9,) of the kernel state ``est``."""
    lat_e, lon_e, h_e, v_e, q_e = ks.nav_fields(est)
    lat, lon, h, v_n, q_nb = ks.nav_fields(ref)
    R_M, R_N = earth.principal_radii(lat)
    dC = (Rotation.from_quat(q_e, scalar_first=True)
          * Rotation.from_quat(q_nb, scalar_first=True).inv())
    return np.concatenate([[(lat_e - lat) * (R_M + h), (lon_e - lon) * (R_N + h) * np.cos(lat),
                            -(h_e - h)], v_e - v_n, -dC.as_rotvec()])


def test_error_model_matches_the_mechanization():
    """Every column of F (21 states: biases and scale factors) against the nonlinear
    mechanization of a perturbed state."""
    # fast aircraft-like motion at 60 deg latitude exercises every block of F
    lat, h = np.deg2rad(60.0), 500.0
    v_n = np.array([150.0, -200.0, 5.0])
    rpy = np.deg2rad([10.0, -5.0, 40.0])
    nav0 = ks.new_nav_state(lat, 0.3, h, v_n, rot.euler_to_quat(rpy))
    C = rot.euler_to_dcm(rpy)
    f_n = np.array([0.5, -0.3, -earth.normal_gravity(lat, h)])
    f_b = C.T @ f_n
    # a rate of the body besides the navigation frame's, so that the gyro scale factors show
    w_b = C.T @ (earth.omega_ie_n(lat) + earth.omega_en_n(lat, h, v_n)) + [0.0, 0.0, 0.004]
    lay = ke.state_layout(scale_factors=True)
    prm = ke.pack_params(lever_arm_b=0.0, accel_psd=0.0, gyro_psd=0.0, accel_bias_f=-1.0 / 300.0,
                         accel_bias_psd=0.0, gyro_bias_f=-1.0 / 300.0, gyro_bias_psd=0.0,
                         gate_pos=0.0, gate_vel=0.0, cov_interval_s=1.0, coning=True,
                         sculling=True, yaw_sd=0.0, gate_reset_s=0.0, use_velocity=True,
                         layout=lay, sa_f=-1.0 / 3600.0, sg_f=-1.0 / 3600.0)
    Fb, dd = np.empty((11, 3, 3)), np.empty(ke.NS_MAX - 9)
    ke.build_F(nav0, f_n, C, f_b, w_b, prm, False, Fb, dd)
    F = np.zeros((21, 21))
    F[0:3, 0:3], F[0:3, 3:6] = Fb[0], np.eye(3)
    F[3:6, 0:3], F[3:6, 3:6], F[3:6, 6:9], F[3:6, 9:12] = Fb[1], Fb[2], Fb[3], Fb[4]
    F[6:9, 0:3], F[6:9, 3:6], F[6:9, 6:9], F[6:9, 12:15] = Fb[5], Fb[6], Fb[7], Fb[8]
    F[3:6, 15:18], F[6:9, 18:21] = Fb[9], Fb[10]
    F[9:21, 9:21] = np.diag(dd[:12])
    T = 1.0
    Phi = expm(F * T)
    ref = _propagate(nav0, f_b, w_b, T, 1000)
    scale = [10.0] * 3 + [0.1] * 3 + [1e-3] * 3 + [1e-2] * 3 + [1e-4] * 3 + [1e-3] * 3 + [1e-2] * 3
    for j in range(21):
        dx = np.zeros(21)
        dx[j] = scale[j]
        db = dx[9:15]
        ds = dx[15:21]
        # estimated sensors: (meas - b_est) / (1 + s_est) with the truth b = s = 0
        est = _propagate(_perturb(nav0, dx[:15]), (f_b - db[:3]) / (1 + ds[:3]),
                         (w_b - db[3:]) / (1 + ds[3:]), T, 1000)
        got = _nav_error(est, ref)
        pred = Phi[:9] @ dx
        # columns of position and velocity are linear to 1e-6, the others to 1 % (2 % for the
        # gyro scale factors: F is taken at the start of a body turning 0.23 deg in 1 s)
        tol = 1e-6 if j < 6 else (2e-2 if j >= 18 else 1e-2)
        assert np.max(np.abs(got - pred)) < tol * np.max(np.abs(pred)), lay.names()[j]


# ---------------------------------------------------------------------------------------
# Monte Carlo consistency
# ---------------------------------------------------------------------------------------

_SEGS = (navsim.Segment(kind="wait", duration_s=5.0),
         navsim.Segment(kind="speed", to_m_s=10.0, duration_s=10.0),
         navsim.Segment(kind="straight", duration_s=15.0),
         navsim.Segment(kind="turn", angle_deg=90.0, duration_s=10.0),
         navsim.Segment(kind="straight", duration_s=15.0),
         navsim.Segment(kind="turn", angle_deg=-120.0, duration_s=15.0),
         navsim.Segment(kind="straight", duration_s=20.0))
_ROUTE = navsim.Route(lat0=np.deg2rad(48.0), lon0=np.deg2rad(11.0), height0=500.0,
                      heading0=np.deg2rad(20.0), segments=_SEGS)
_LEVER = np.array([0.5, 0.2, -1.0])


@pytest.fixture(scope="module")
def truth():
    return navsim.simulate_truth(_ROUTE, rate_hz=100.0)


def _mc_profile():
    """A sensor whose errors are exactly what the filter models (white noise, GM biases)."""
    p = load_profile("consumer-mems")
    acc = replace(p.accel, turn_on_bias=0.0, scale_factor_error_ppm=0.0, misalignment_mrad=0.0,
                  adc_bits=0, bias_instability=9.80665e-3 * 1.0, bias_corr_time_s=100.0)
    gyr = replace(p.gyro, turn_on_bias=0.0, scale_factor_error_ppm=0.0, misalignment_mrad=0.0,
                  adc_bits=0, bias_instability=np.deg2rad(50.0) / 3600, bias_corr_time_s=100.0)
    return replace(p, accel=acc, gyro=gyr)


def _gnss_record(g, *, outlier=None):
    lat = g.lat.copy()
    if outlier is not None:
        R_M, _ = earth.principal_radii(lat[outlier])
        lat[outlier] += 100.0 / (R_M + g.height[outlier])  # 100 m north
    return GnssRecord(time=g.time, lat=lat, lon=g.lon, height=g.height, v_n=g.v_n,
                      sd_pos=g.sd_pos, sd_vel=g.sd_vel)


def _one_run(truth, profile, seed, *, use=None, outlier=None, store=False, gnss_spec=None,
             config=None):
    config = config or {}
    rng = np.random.default_rng(seed)
    imu = navsim.apply_imu_errors(truth, profile, rng)
    spec = gnss_spec or navsim.GnssSpec(rate_hz=1.0, sd_horizontal_m=0.5, sd_vertical_m=1.0,
                                        sd_velocity_m_s=0.05)
    g = navsim.simulate_gnss(truth, spec, _LEVER, rng)
    gr = _gnss_record(g, outlier=outlier)
    dt = np.diff(truth.time)
    sd0 = np.concatenate([[1.0, 1.0, 2.0], [0.1] * 3, np.deg2rad([0.5, 0.5, 2.0]),
                          profile.accel.bias_instability, profile.gyro.bias_instability])
    dx0 = rng.normal(size=15) * sd0
    nav0 = ks.new_nav_state(truth.lat[0], truth.lon[0], truth.height[0], truth.v_n[0],
                            rot.euler_to_quat(truth.rpy[0]))
    lat, lon, h, v_n, q_nb = ks.nav_fields(_perturb(nav0, dx0))
    db = ke.error_blocks(dx0)[3]
    init = fusion.InitialState(
        nav=sd.NavState(lat=lat, lon=lon, height=h, v_n=v_n, q_nb=q_nb),
        time=float(truth.time[0]), bias_accel=imu.bias_accel[0] + db[:3],
        bias_gyro=imu.bias_gyro[0] + db[3:], sd=sd0)
    cfg = fusion.FusionConfig(profile=profile, lever_arm_b=_LEVER, noise_scale=1.0,
                              sd_pos_floor_m=1e-3, sd_vel_floor_m_s=1e-3,
                              bias_model="gauss-markov", **config)
    res = fusion.fuse(time=imu.time, dtheta_b=imu.omega_ib_b * dt[:, None],
                      dv_b=imu.f_b * dt[:, None], gnss=gr, initial=init, config=cfg, use=use,
                      store=store)
    return res, imu, g


def _errors(res, truth, imu):
    k = np.searchsorted(truth.time, res.time - 1e-9)
    e = np.zeros((res.time.size, 15))
    e[:, 0:3] = earth.dlla_to_ned(res.lat - truth.lat[k], res.lon - truth.lon[k],
                                  res.height - truth.height[k], truth.lat[k], truth.height[k])
    e[:, 3:6] = res.v_n - truth.v_n[k]
    dC = (Rotation.from_quat(res.q_nb, scalar_first=True)
          * Rotation.from_euler("ZYX", truth.rpy[k][:, ::-1]).inv())
    e[:, 6:9] = -dC.as_rotvec()
    e[:, 9:12] = res.bias[:, 0:3] - imu.bias_accel[k - 1]
    e[:, 12:15] = res.bias[:, 3:6] - imu.bias_gyro[k - 1]
    return e


def test_monte_carlo_nees_and_nis_inside_the_chi2_band(truth):
    profile = _mc_profile()
    runs = 12
    nees, nis = [], []
    for seed in range(runs):
        res, imu, g = _one_run(truth, profile, 100 + seed, store=True)
        P = res._store[1]  # posterior covariances on every epoch
        e = _errors(res, truth, imu)
        nees.append(np.einsum("ki,kij,kj->k", e, np.linalg.inv(P), e))
        nis.append(res.gnss_nis[:, 0])
    nees = np.mean(nees, axis=0)
    lo, hi = chi2.ppf([0.025, 0.975], 15 * runs) / runs
    inside = (nees > lo) & (nees < hi)
    assert inside.mean() > 0.80, (nees.mean(), lo, hi)
    assert lo < nees.mean() < hi
    nis = np.mean(nis, axis=0)
    nis = nis[np.isfinite(nis)]
    lo, hi = chi2.ppf([0.025, 0.975], 3 * runs) / runs
    assert ((nis > lo) & (nis < hi)).mean() > 0.85, nis.mean()
    m = len(nis)
    lo_t, hi_t = chi2.ppf([0.025, 0.975], 3 * runs * m) / (runs * m)
    assert lo_t < nis.mean() < hi_t


def test_sigma_grows_through_an_outage_and_brackets_the_error(truth):
    profile = _mc_profile()
    spec = navsim.GnssSpec(rate_hz=1.0, sd_horizontal_m=0.5, sd_vertical_m=1.0,
                           sd_velocity_m_s=0.05)
    rng = np.random.default_rng(0)
    g = navsim.simulate_gnss(truth, spec, _LEVER, rng)
    use = ~((g.time >= 40.0) & (g.time < 70.0))
    res, imu, _ = _one_run(truth, profile, 7, use=use, gnss_spec=spec)
    inside = (res.time > 40.0) & (res.time < 70.0)
    for j in range(6):
        s = res.sd[inside, j]
        assert np.all(np.diff(s) >= -1e-12 * s[1:])  # never decreases without fixes
    h = np.hypot(res.sd[inside, 0], res.sd[inside, 1])
    assert h[-1] > 3 * h[0]
    e = _errors(res, truth, imu)
    assert np.all(np.abs(e[inside, 0:2]) < 4 * res.sd[inside, 0:2])  # m, honest sigma


def test_outlier_of_100_m_is_rejected(truth):
    profile = _mc_profile()
    clean, _, g = _one_run(truth, profile, 11)
    k = int(np.argmin(np.abs(g.time - 60.0)))
    bad, imu, _ = _one_run(truth, profile, 11, outlier=k)
    assert bad.gnss_status[k, 0] == 2  # rejected by the NIS gate
    assert bad.gnss_nis[k, 0] > 1000.0
    assert bad.gnss_status[k, 1] == 1  # its velocity is fine and used
    e_clean = _errors(clean, truth, imu)
    e_bad = _errors(bad, truth, imu)
    assert np.max(np.abs(e_bad[:, 0:3] - e_clean[:, 0:3])) < 0.5  # m: the fix did no harm


def test_smoother_reduces_outage_errors_and_sigma(truth):
    profile = _mc_profile()
    spec = navsim.GnssSpec(rate_hz=1.0, sd_horizontal_m=0.5, sd_vertical_m=1.0,
                           sd_velocity_m_s=0.05)
    g = navsim.simulate_gnss(truth, spec, _LEVER, np.random.default_rng(0))
    use = ~((g.time >= 40.0) & (g.time < 70.0))
    res, imu, _ = _one_run(truth, profile, 21, use=use, gnss_spec=spec, store=True)
    sm = fusion.smooth(res)
    inside = (res.time > 40.0) & (res.time < 70.0)
    ef = np.hypot(*_errors(res, truth, imu)[inside, 0:2].T)
    es = np.hypot(*_errors(sm, truth, imu)[inside, 0:2].T)
    assert np.max(es) < 0.5 * np.max(ef)
    assert np.all(sm.sd[:, :9] <= res.sd[:, :9] * (1 + 1e-9) + 1e-12)
    with pytest.raises(InputError, match="store=True"):
        fusion.smooth(_one_run(truth, profile, 1)[0])


def test_covariance_stays_symmetric_positive_definite(truth):
    res, _, _ = _one_run(truth, _mc_profile(), 3, store=True)
    P = res._store[1]
    assert np.allclose(P, np.swapaxes(P, 1, 2), rtol=0, atol=0)
    assert np.min(np.linalg.eigvalsh(P)) > 0


def test_config_and_initial_state_are_validated():
    p = load_profile("tactical")
    with pytest.raises(ConfigError, match="bias_model"):
        fusion.FusionConfig(profile=p, bias_model="constant")
    with pytest.raises(ConfigError, match="gate_probability"):
        fusion.FusionConfig(profile=p, gate_probability=1.0)
    with pytest.raises(ConfigError, match="lever_arm_b"):
        fusion.FusionConfig(profile=p, lever_arm_b=[1.0, 2.0])
    with pytest.raises(ConfigError, match="accelerometer-only"):
        fusion.FusionConfig(profile="cxl10lp3")
    with pytest.raises(InputError, match="sd > 0"):
        fusion.InitialState(nav=sd.NavState(lat=0.0, lon=0.0, height=0.0), time=0.0,
                            sd=np.zeros(15))


# ---------------------------------------------------------------------------------------
# motion noise of the unestimated scale factors and misalignments
# ---------------------------------------------------------------------------------------

def _motion_setup(**config):
    cfg = fusion.FusionConfig(profile="icm45686", motion_noise=True, **config)
    L = np.random.default_rng(4).normal(size=(15, 15))
    return cfg, cfg.params(), L @ L.T + np.eye(15), rot.euler_to_dcm([0.1, -0.2, 0.7])


def test_motion_noise_is_zero_without_motion_and_on_by_default():
    cfg, prm, P0, C = _motion_setup()
    P = P0.copy()
    ke.motion_noise(P, 0.01, C, np.zeros(3), np.zeros(3), prm, False)
    assert np.array_equal(P, P0)  # no rate, no specific force: the old Q exactly
    P = P0.copy()
    ke.motion_noise(P, 0.01, C, np.array([0.0, 0.0, -9.81]), np.zeros(3), prm, False)
    assert np.array_equal(P[6:9], P0[6:9])  # no rotation: the attitude block untouched
    assert not np.array_equal(P[3:6, 3:6], P0[3:6, 3:6])
    default = fusion.FusionConfig(profile="icm45686")
    assert default.motion_noise and default.noise_scale == 1.0   # the profile's own noise
    assert default.bias_model == "random-walk"   # keeps the turn-on bias's uncertainty
    assert default.params()[ke.PRM_MOTION] == 1.0
    off = fusion.FusionConfig(profile="icm45686", motion_noise=False).params()
    assert np.all(off[ke.PRM_MOTION:ke.PRM_SIZE] == 0.0)
    with pytest.raises(ConfigError, match="motion_noise_corr_s"):
        fusion.FusionConfig(profile="icm45686", motion_noise=True, motion_noise_corr_s=-1.0)


@pytest.mark.parametrize("tau", [0.0, 0.5])
def test_motion_noise_of_a_known_rotation_is_the_stated_variance(tau):
    """A turn about the body z axis at 2 rad/s on a level body (f_b = [0, 0, -g]): the gyro
    scale factor errs z by sigma_s w, the misalignments err x and y by sigma_m w; the
    accelerometer likewise with g. Over T = 0.01 s, variance T tau v (tau = T: per interval
    ``(sigma |dtheta|)^2``), turned into n by C."""
    cfg, prm, P0, C = _motion_setup(motion_noise_corr_s=tau)
    T, w, g = 0.01, 2.0, 9.81
    sa, sg = cfg.profile.accel, cfg.profile.gyro
    c = T * (tau or T)
    va = c * g ** 2 * np.array([1e-3 * sa.misalignment_mrad[0], 1e-3 * sa.misalignment_mrad[1],
                                1e-6 * sa.scale_factor_error_ppm[2]]) ** 2
    vg = c * w ** 2 * np.array([1e-3 * sg.misalignment_mrad[0], 1e-3 * sg.misalignment_mrad[1],
                                1e-6 * sg.scale_factor_error_ppm[2]]) ** 2
    f_b, w_b = np.array([0.0, 0.0, -g]), np.array([0.0, 0.0, w])
    dQ = np.zeros((15, 15))
    ke.motion_noise(dQ, T, C, f_b, w_b, prm, False)
    assert np.allclose(dQ[3:6, 3:6], C @ np.diag(va) @ C.T, rtol=1e-12, atol=1e-12 * va.max())
    assert np.allclose(dQ[6:9, 6:9], C @ np.diag(vg) @ C.T, rtol=1e-12, atol=1e-12 * vg.max())
    assert np.sqrt(vg[2]) == pytest.approx(5000e-6 * w * np.sqrt(c), rel=1e-12)  # rad
    P = P0.copy()
    ke.motion_noise(P, T, C, f_b, w_b, prm, False)
    mask = np.ones((15, 15), bool)
    mask[3:6, 3:6] = mask[6:9, 6:9] = False
    assert np.array_equal(P[mask], P0[mask])
    assert np.array_equal(P, P.T)
    # attitude held (ZUPT): no gyro term
    P = P0.copy()
    ke.motion_noise(P, T, C, f_b, w_b, prm, True)
    assert np.array_equal(P[6:9, 6:9], P0[6:9, 6:9])


def test_motion_noise_with_21_states_counts_the_misalignments_only():
    prm = fusion.FusionConfig(profile="icm45686", motion_noise=True, states=21).params(
        ke.state_layout(scale_factors=True))
    for start in (ke.PRM_MOT_SF_A, ke.PRM_MOT_SF_G):
        assert np.all(prm[start:start + 3] == 0.0)  # estimated: not noise
    for start in (ke.PRM_MOT_MIS_A, ke.PRM_MOT_MIS_G):
        assert np.allclose(prm[start:start + 3], 2e-3 ** 2, rtol=1e-12)


def test_euler_sigma_of_a_level_body_equals_the_attitude_sigma():
    rpy = np.array([[0.0, 0.0, 0.7]])
    s = fusion.euler_sd(rpy, np.array([[0.01, 0.02, 0.03]]))
    # yaw 0.7 rad rotates roll/pitch into north/east: their quadrature sum is kept
    assert abs(np.hypot(s[0, 0], s[0, 1]) - np.hypot(0.01, 0.02)) < 1e-12  # rad
    assert abs(s[0, 2] - 0.03) < 1e-12  # rad


# ---------------------------------------------------------------------------------------
# drift compensation inside outages (thesis laws on the coasting solution)
# ---------------------------------------------------------------------------------------

def _navigate_sim(name, cfg_text, tmp_path, comp, seed=0):
    from inscomp.nav import chain as nv
    from inscomp.records import ImuRecord

    cfg = tmp_path / f"{name}.toml"
    cfg.write_text(cfg_text)
    sim = navsim.simulate(name, seed=seed, config=cfg)
    rec = ImuRecord(time=sim.imu.time, f_b=sim.imu.f_b, omega_ib_b=sim.imu.omega_ib_b)
    g = sim.gnss
    gr = GnssRecord(time=g.time, lat=g.lat, lon=g.lon, height=g.height, v_n=g.v_n,
                    sd_pos=g.sd_pos, sd_vel=g.sd_vel)
    res = nv.navigate(rec, gr, nv.NavOptions(profile=sim.profile, outages=((60.0, 90.0),),
                                             lever_arm_m=tuple(sim.lever_arm_b),
                                             outage_compensation=comp))
    f, tr = res.forward, sim.truth
    k = np.searchsorted(tr.time, f.time - 1e-9)
    e = earth.dlla_to_ned(f.lat - tr.lat[k], f.lon - tr.lon[k], f.height - tr.height[k],
                          tr.lat[k], tr.height[k])
    m = (f.time >= 60.0) & (f.time < 90.0)
    return np.max(np.hypot(e[m, 0], e[m, 1]))


_SHIP = """
[gnss]
outages_s = []
[[route]]
kind = "straight"
duration_s = 100.0
"""


def test_periodic_compensation_bridges_a_ship_outage(tmp_path):
    """A 30 s outage of a ship in waves: the periodic compensation (the waves' period holds
    the mean velocity) lowers the maximum horizontal error in every seed of five, and on
    their mean by half (measured 3.11 m against 6.28 m; with the antenna's course taken as
    the heading, before 2026-12-17, 3.91 against 9.40 m)."""
    none, periodic = (np.array([_navigate_sim("ship-waves", _SHIP, tmp_path, comp, seed=s)
                                for s in range(5)]) for comp in ("none", "periodic"))
    assert np.all(periodic < none), (periodic, none)                             # m
    assert periodic.mean() < 0.6 * none.mean()                                   # m


def test_periodic_compensation_leaves_a_platform_without_waves_alone(tmp_path):
    agv = """
[gnss]
outages_s = []
[[route]]
kind = "wait"
duration_s = 20.0
[[route]]
kind = "speed"
to_m_s = 5.0
duration_s = 5.0
[[route]]
kind = "straight"
duration_s = 75.0
"""
    none = _navigate_sim("agv-terminal", agv, tmp_path, "none")
    periodic = _navigate_sim("agv-terminal", agv, tmp_path, "periodic")
    assert periodic == none


def test_kernel_in_chunks_equals_one_call(truth):
    """The same kernel serves batch and streaming: its state arrays carry everything, so
    any chunking gives the bits of one call (forward, smoother, and with the store and the
    outputs spilled to temporary files)."""
    profile = _mc_profile()
    rng = np.random.default_rng(9)
    imu = navsim.apply_imu_errors(truth, profile, rng)
    g = navsim.simulate_gnss(truth, navsim.GnssSpec(rate_hz=1.0), _LEVER, rng)
    gr = _gnss_record(g)
    cfg = fusion.FusionConfig(profile=profile, lever_arm_b=_LEVER, vehicle="car", states=21,
                              time_offset=True)
    dt = np.diff(truth.time)
    nav0 = sd.NavState(lat=truth.lat[0], lon=truth.lon[0], height=truth.height[0],
                       q_nb=rot.euler_to_quat(truth.rpy[0]))
    init = fusion.InitialState(nav=nav0, time=0.0, sd=np.full(15, 0.1))
    kw = dict(time=imu.time, dtheta_b=imu.omega_ib_b * dt[:, None], dv_b=imu.f_b * dt[:, None],
              gnss=gr, initial=init, config=cfg, store=True, rate_hz=100.0)
    one = fusion.fuse(**kw)
    s_one = fusion.smooth(one)
    for chunk, spill in ((3333, False), (997, True), (1, False)):
        if chunk == 1:   # a few thousand one-sample calls are slow: only the start
            kw2 = dict(kw, time=imu.time[:1500], dtheta_b=kw["dtheta_b"][:1500],
                       dv_b=kw["dv_b"][:1500])
            ref = fusion.fuse(**kw2)
            got = fusion.fuse(**kw2, chunk_samples=chunk, spill=spill)
        else:
            ref = one
            got = fusion.fuse(**kw, chunk_samples=chunk, spill=spill)
        for name in ("time", "lat", "lon", "height", "v_n", "q_nb", "sd", "nom", "flags",
                     "constraint_nis", "cov", "gnss_nis", "gnss_status", "gnss_innovation"):
            assert np.array_equal(np.asarray(getattr(got, name)), np.asarray(getattr(ref, name)),
                                  equal_nan=True), (chunk, name)
        assert got.store.spilled == spill
        if chunk != 1:
            s_got = fusion.smooth(got)
            for name in ("lat", "lon", "height", "v_n", "q_nb", "sd", "nom", "cov"):
                assert np.array_equal(np.asarray(getattr(s_got, name)),
                                      np.asarray(getattr(s_one, name))), (chunk, name)


@pytest.mark.parametrize("slow", [False, True])
def test_the_heading_from_the_course_takes_the_antennas_lever_arm_out(tmp_path, slow):
    """The antenna 12.7 m up a rolling ship's mast moves across the track at up to 0.9 m/s:
    the heading set from the course over ground is the course of the antenna's velocity less
    ``C_nb (w x l)`` (the IMU's; in closed form, waiting for an epoch where the IMU's speed
    is at least twice the lever arm's), and the IMU's velocity is set to that, not to the
    antenna's. The heading's RMS error after the start, mean of seeds 0-2: at 8 m/s 2.26 deg
    5-30 s after it (4.34 when the antenna's course and velocity were taken as the IMU's);
    at 1.5 m/s 1.25 deg 30-60 s after it (2.89 before)."""
    from inscomp.nav import chain as nv
    from inscomp.records import GnssRecord, ImuRecord
    from inscomp.sim import navsim

    cfg = None
    if slow:
        cfg = tmp_path / "slow.toml"
        cfg.write_text('speed0_m_s = 1.5\n[gnss]\noutages_s = []\n[[route]]\nkind = "straight"\n'
                       'duration_s = 120.0\n')
    errs = []
    for seed in range(3):
        sim = navsim.simulate("ship-waves", seed=seed, config=cfg)
        g = sim.gnss
        rec = ImuRecord(time=sim.imu.time, f_b=sim.imu.f_b, omega_ib_b=sim.imu.omega_ib_b)
        gr = GnssRecord(time=g.time, lat=g.lat, lon=g.lon, height=g.height, v_n=g.v_n,
                        sd_pos=g.sd_pos, sd_vel=g.sd_vel)
        cols = nv.nav_columns(nv.navigate(rec, gr, nv.NavOptions(
            profile=sim.profile, lever_arm_m=tuple(sim.lever_arm_b))))
        t = np.asarray(cols["time"])
        true_yaw = np.interp(t, sim.truth.time, np.unwrap(sim.truth.rpy[:, 2]))
        e = (np.asarray(cols["yaw_deg"]) - np.rad2deg(true_yaw) + 180.0) % 360.0 - 180.0
        keep = (t > t[0] + 30.0) & (t < t[0] + 60.0) if slow else \
            (t > t[0] + 5.0) & (t < t[0] + 30.0)
        errs.append(np.sqrt(np.mean(e[keep] ** 2)))
    assert np.mean(errs) < (2.0 if slow else 3.2), errs                          # deg
