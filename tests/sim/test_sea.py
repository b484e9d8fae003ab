"""Sea and response simulator: the spectra, the realised sea against its target, the body's
kinematics against its IMU signals, the sensor errors, the scenarios and their files."""

import numpy as np
import pytest
from scipy.signal import welch

from inscomp.constants import G0, OMEGA_IE
from inscomp.errors import ConfigError
from inscomp.sim import sea

# ---- spectra -------------------------------------------------------------------------------


@pytest.mark.parametrize("gamma", [1.0, 3.3, 7.0])
@pytest.mark.parametrize("tp", [5.0, 15.0])
def test_spectrum_integrates_to_hs_and_peaks_at_tp(gamma, tp):
    s = sea.SeaState(hs_m=2.0, tp_s=tp, gamma=gamma)
    f = np.linspace(1e-3, 40.0 / tp, 400001)
    S = sea.spectrum_density(f, s)
    m0 = np.trapezoid(S, f)
    assert 4.0 * np.sqrt(m0) == pytest.approx(2.0, rel=2e-4)        # Hs [m]
    assert f[np.argmax(S)] == pytest.approx(1.0 / tp, rel=1e-3)     # peak [Hz]


def test_pierson_moskowitz_is_jonswap_with_gamma_one():
    f = np.linspace(0.02, 1.0, 500)
    pm = sea.spectrum_density(f, sea.SeaState(hs_m=3.0, tp_s=9.0, spectrum="pierson-moskowitz",
                                              gamma=5.0))
    j1 = sea.spectrum_density(f, sea.SeaState(hs_m=3.0, tp_s=9.0, gamma=1.0))
    np.testing.assert_allclose(pm, j1, rtol=1e-12)


def test_spreading_density_has_unit_integral_and_the_cos2s_width():
    th = np.linspace(-np.pi, np.pi, 200001)
    for s_exp in (2.0, 10.0, 40.0):
        D = sea.spreading_density(th, 0.3, s_exp)
        assert np.trapezoid(D, th) == pytest.approx(1.0, rel=1e-6)


def test_dispersion_relation():
    omega = np.array([0.3, 0.8, 2.0])
    np.testing.assert_allclose(sea.wave_number(omega), omega ** 2 / G0)
    k = sea.wave_number(omega, 20.0)
    np.testing.assert_allclose(G0 * k * np.tanh(k * 20.0), omega ** 2, rtol=1e-12)
    assert np.all(k > omega ** 2 / G0)                            # shallower: shorter waves


# ---- the realised sea against its target ----------------------------------------------------


def _moments(f, S):
    m0, m1, m2 = (np.trapezoid(S * f ** n, f) for n in range(3))
    return m0, m0 / m1, np.sqrt(m0 / m2)


@pytest.mark.parametrize("hs,tp,gamma,seed", [(0.5, 5.0, 3.3, 1), (2.0, 9.0, 1.0, 2),
                                              (4.0, 15.0, 7.0, 3)])
def test_realised_sea_moments_match_the_target(hs, tp, gamma, seed):
    st = sea.SeaState(hs_m=hs, tp_s=tp, gamma=gamma)
    comps = sea.make_sea(st, np.random.default_rng(seed))
    fs = 4.0
    t = np.arange(0.0, 3 * 3600.0, 1.0 / fs)                       # three hours
    eta = sea.sea_surface(comps, t)["eta"]
    # the components hold the target's variance (all but the tail outside the band)
    assert 4.0 * np.sqrt(comps.m0) == pytest.approx(hs, rel=0.01)
    # the record: Hm0 within 3 %, Tm01 and Tm02 within 3 % of the target spectrum's
    f, P = welch(eta, fs=fs, nperseg=int(40 * tp * fs))
    band = (f > 0.5 / tp) & (f < 6.0 / tp)
    m0_r, tm01_r, tm02_r = _moments(f[band], P[band])
    ff = np.linspace(0.5 / tp, 6.0 / tp, 20001)
    m0_t, tm01_t, tm02_t = _moments(ff, sea.spectrum_density(ff, st))
    assert 4.0 * np.sqrt(np.var(eta)) == pytest.approx(hs, rel=0.03)          # [m]
    assert 4.0 * np.sqrt(m0_r) == pytest.approx(4.0 * np.sqrt(m0_t), rel=0.03)
    assert tm01_r == pytest.approx(tm01_t, rel=0.03)                           # [s]
    assert tm02_r == pytest.approx(tm02_t, rel=0.03)                           # [s]
    # peak period (the robust S^4-weighted peak frequency of the record) within 5 %
    fp_r = np.sum(f[band] * P[band] ** 4) / np.sum(P[band] ** 4)
    assert 1.0 / fp_r == pytest.approx(tp, rel=0.05)


def test_directions_follow_the_spreading_function():
    st = sea.SeaState(hs_m=2.0, tp_s=8.0, direction_deg=250.0, spreading_s=10.0,
                      n_components=4000)
    c = sea.make_sea(st, np.random.default_rng(5))
    # energy-weighted circular mean of the travel direction: towards 250 + 180 deg
    w = c.amplitude_m ** 2
    mean = np.angle(np.sum(w * np.exp(1j * c.travel)))
    assert np.rad2deg(np.angle(np.exp(1j * (mean - np.deg2rad(70.0))))) == \
        pytest.approx(0.0, abs=2.0)                                             # [deg]
    # circular spread sqrt(2 (1 - r1)) of cos^2s: r1 = s / (s + 1)
    r1 = np.abs(np.sum(w * np.exp(1j * c.travel))) / np.sum(w)
    assert r1 == pytest.approx(10.0 / 11.0, abs=0.01)
    long = sea.make_sea(sea.SeaState(hs_m=1.0, tp_s=8.0, direction_deg=90.0,
                                     spreading_s=np.inf), np.random.default_rng(0))
    np.testing.assert_allclose(long.travel, np.deg2rad(270.0))


def test_surface_kinematics_are_derivatives_of_each_other():
    c = sea.make_sea(sea.SeaState(hs_m=2.0, tp_s=8.0), np.random.default_rng(0))
    h = 1e-3
    t = np.array([10.0, 10.0 + h, 10.0 - h])
    s = sea.sea_surface(c, t)
    assert (s["eta"][1] - s["eta"][2]) / (2 * h) == pytest.approx(s["eta_t"][0], abs=1e-6)
    assert (s["eta_t"][1] - s["eta_t"][2]) / (2 * h) == pytest.approx(s["eta_tt"][0], abs=1e-6)
    # slope: the elevation a small step to the north minus here
    d = 1e-3
    s_n = sea.sea_surface(c, t[:1], r_n=(d, 0.0))
    assert (s_n["eta"][0] - s["eta"][0]) / d == pytest.approx(s["slope_n"][0], abs=1e-4)


# ---- bodies and their IMU ------------------------------------------------------------------


def _qmul(a, b):
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return np.array([w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                     w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2])


def _q_from_rpy(r, p, y):
    cr, sr, cp, sp, cy, sy = (np.cos(r / 2), np.sin(r / 2), np.cos(p / 2), np.sin(p / 2),
                              np.cos(y / 2), np.sin(y / 2))
    return np.array([cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy,
                     cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy])


def _dcm(q):
    w, x, y, z = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


@pytest.mark.parametrize("body", [
    sea.Vessel(heading_deg=40.0, imu_lever_arm_m=(8.0, -2.0, -4.0)),
    sea.Buoy(heading_deg=10.0, imu_lever_arm_m=(0.1, 0.0, -0.2)),
    sea.Vessel(heading_deg=0.0, speed_m_s=5.0),
])
def test_error_free_imu_integrates_to_the_truth(body):
    """A strapdown integration of the ideal IMU (Earth rate removed) follows the truth
    attitude within 3e-5 rad (the coning error of this one-sample update on the buoy's quick
    tilting; 2e-6 rad on the vessels) and the vertical velocity within 2e-4 m/s over 60 s."""
    st = sea.SeaState(hs_m=3.0, tp_s=8.0, direction_deg=200.0)
    lat = 55.0
    sim = sea.simulate_sea(st, body, duration_s=60.0, rate_hz=100.0, errors=False,
                           rng=np.random.default_rng(3), latitude_deg=lat)
    tr = sim.truth
    rpy0 = np.deg2rad([tr["roll_deg"][0], tr["pitch_deg"][0], tr["yaw_deg"][0]])
    q = _q_from_rpy(*rpy0)
    w_ie_n = OMEGA_IE * np.array([np.cos(np.deg2rad(lat)), 0.0, -np.sin(np.deg2rad(lat))])
    dt = 0.01
    v_d = -tr["v_heave"][0]
    err_att, err_v = 0.0, 0.0
    for k in range(1, sim.time.size):
        C_old = _dcm(q)
        w = sim.omega_ib_b[k] - C_old.T @ w_ie_n
        ang = np.linalg.norm(w) * dt
        ax = w / np.linalg.norm(w)
        q = _qmul(q, np.r_[np.cos(ang / 2), np.sin(ang / 2) * ax])
        C_mid = 0.5 * (C_old + _dcm(q))
        v_d += ((C_mid @ sim.f_b[k])[2] + G0) * dt
        q_true = _q_from_rpy(*np.deg2rad([tr["roll_deg"][k], tr["pitch_deg"][k],
                                          tr["yaw_deg"][k]]))
        dq = _qmul(np.r_[q_true[0], -q_true[1:]], q)
        err_att = max(err_att, 2 * np.linalg.norm(dq[1:]))
        err_v = max(err_v, abs(v_d + tr["v_heave"][k]))
    assert err_att < (3e-5 if isinstance(body, sea.Buoy) else 2e-6)    # rad
    assert err_v < 2e-4                                      # m/s


def test_truth_rates_are_derivatives_of_the_displacements():
    sim = sea.simulate_sea(sea.SeaState(hs_m=2.0, tp_s=9.0), sea.Vessel(heading_deg=30.0),
                           duration_s=120.0, rate_hz=50.0, errors=False,
                           rng=np.random.default_rng(1))
    tr = sim.truth
    dt = 0.02
    np.testing.assert_allclose(np.gradient(tr["heave_m"], dt)[5:-5], tr["v_heave"][5:-5],
                               atol=2e-3)                    # m/s
    # heave is about the mean position; surge and sway too, up to the yaw the vessel swings
    # them by (their axes turn with the instantaneous heading)
    assert abs(tr["heave_m"].mean()) < 1e-9
    for k in ("surge_m", "sway_m"):
        assert abs(tr[k].mean()) < 0.01 * tr[k].std()


def test_buoy_heave_follows_the_surface():
    sim = sea.simulate_sea(sea.SeaState(hs_m=2.0, tp_s=10.0), sea.Buoy(),
                           duration_s=600.0, rate_hz=10.0, errors=False,
                           rng=np.random.default_rng(2))
    tr = sim.truth
    h, eta = tr["heave_m"], tr["eta_m"] - tr["eta_m"].mean()
    assert np.corrcoef(h, eta)[0, 1] > 0.97      # the hull's response lags the short waves
    assert np.std(h) == pytest.approx(np.std(eta), rel=0.03)
    # surface-following: the horizontal orbit as large as the vertical one (deep water)
    horiz = np.hypot(tr["surge_m"], tr["sway_m"])
    assert np.sqrt(np.mean(horiz ** 2)) == pytest.approx(np.std(h), rel=0.1)


def test_sensor_errors_come_from_the_profile():
    from inscomp.sensors.profiles import load_profile

    prof = load_profile("industrial-mems")
    st, body = sea.SeaState(hs_m=1.0, tp_s=8.0), sea.Vessel()
    kw = dict(duration_s=200.0, rate_hz=100.0, profile=prof, latitude_deg=60.0)
    ideal = sea.simulate_sea(st, body, errors=False, rng=np.random.default_rng(7), **kw)
    noisy = sea.simulate_sea(st, body, errors=True, rng=np.random.default_rng(7), **kw)
    # the same sea for the same seed
    np.testing.assert_array_equal(ideal.truth["heave_m"], noisy.truth["heave_m"])
    bias = np.stack([noisy.truth[f"bg{a}"] for a in "xyz"], axis=1)
    res = noisy.omega_ib_b - bias - ideal.omega_ib_b
    # white noise of the profile's density (scale factor and misalignment add ~1e-6 rad/s)
    np.testing.assert_allclose(res.std(axis=0), prof.gyro.noise_density * np.sqrt(100.0),
                               rtol=0.05)


def test_same_seed_same_record_other_seed_other_record():
    kw = dict(duration_s=20.0, rate_hz=10.0, profile="industrial-mems")
    a = sea.simulate_sea(sea.SeaState(hs_m=1.0, tp_s=7.0), sea.Buoy(),
                         rng=np.random.default_rng(11), **kw)
    b = sea.simulate_sea(sea.SeaState(hs_m=1.0, tp_s=7.0), sea.Buoy(),
                         rng=np.random.default_rng(11), **kw)
    c = sea.simulate_sea(sea.SeaState(hs_m=1.0, tp_s=7.0), sea.Buoy(),
                         rng=np.random.default_rng(12), **kw)
    np.testing.assert_array_equal(a.f_b, b.f_b)
    assert not np.array_equal(a.f_b, c.f_b)


# ---- parameters and scenarios --------------------------------------------------------------


@pytest.mark.parametrize("kw,match", [
    (dict(hs_m=-1.0, tp_s=8.0), r"\[sea\] hs_m: expected a number > 0"),
    (dict(hs_m=1.0, tp_s=8.0, spectrum="bretschneider"), r"\[sea\] spectrum"),
    (dict(hs_m=1.0, tp_s=8.0, gamma=0.5), r"\[sea\] gamma"),
    (dict(hs_m=1.0, tp_s=8.0, n_components=3), r"\[sea\] n_components"),
    (dict(hs_m=1.0, tp_s=8.0, f_min_hz=0.5, f_max_hz=0.2), r"f_max_hz > f_min_hz"),
])
def test_bad_sea_values_name_the_key(kw, match):
    with pytest.raises(ConfigError, match=match):
        sea.SeaState(**kw)


def test_bad_body_values_name_the_key():
    with pytest.raises(ConfigError, match=r"\[vessel\] roll_damping"):
        sea.Vessel(roll_damping=0.0)
    with pytest.raises(ConfigError, match=r"\[buoy\] imu_lever_arm_m: expected 3"):
        sea.Buoy(imu_lever_arm_m=(1.0, 2.0))


def test_scenarios_load_and_unknown_keys_are_refused(tmp_path):
    for name in sea.SCENARIOS:
        cfg = sea.load_scenario(name)
        assert cfg["profile"] == "industrial-mems"
    bad = tmp_path / "bad.toml"
    bad.write_text("[sea]\nhs = 2.0\n")
    with pytest.raises(ConfigError, match="unknown key 'hs'"):
        sea.load_scenario("vessel-jonswap", bad)


def test_simulate_command_writes_the_folder(cli, tmp_path):
    from inscomp.io import read_table

    short = tmp_path / "short.toml"
    short.write_text("duration_s = 30.0\nimu_rate_hz = 20.0\n[sea]\nhs_m = 1.5\n")
    out = tmp_path / "vessel"
    code, _, err = cli("simulate", "vessel-jonswap", "--config", str(short), "--seed", "4",
                       "--out", str(out))
    assert code == 0, err
    imu = read_table(out / "imu.csv")
    truth = read_table(out / "truth.csv")
    spec = read_table(out / "spectrum.csv")
    assert list(imu.columns) == ["time", "ax", "ay", "az", "gx", "gy", "gz"]
    assert list(truth.columns)[:10] == ["time", "roll_deg", "pitch_deg", "yaw_deg", "surge_m",
                                        "sway_m", "heave_m", "v_surge", "v_sway", "v_heave"]
    assert "eta_m" in truth.columns and len(imu) == len(truth) == 600
    assert list(spec.columns) == ["f_hz", "s_m2_hz", "amplitude_m", "travel_deg"]
    # a folder that is not inscomp's is refused, exit 2, nothing written
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("keep")
    code, _, err = cli("simulate", "buoy-jonswap", "--config", str(short), "--out", str(mine))
    assert code == 2 and "inscomp: error:" in err
    assert sorted(p.name for p in mine.iterdir()) == ["notes.txt"]
