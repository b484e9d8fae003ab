"""Strapdown mechanization: stationary hour, constant velocity, sine motion, coning, sculling,
normalisation over long runs, chunked = batch, rotation helpers, input checks."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from inscomp.errors import InputError
from inscomp.nav import earth
from inscomp.nav import rotations as rot
from inscomp.nav import strapdown as sd
from inscomp.sim import navsim


def _stationary_inputs(lat, h, rpy, fs, seconds):
    C = rot.euler_to_dcm(rpy)
    w_b = C.T @ earth.omega_ie_n(lat)
    f_b = C.T @ (-earth.gravity_n(lat, h))
    n = int(round(seconds * fs))
    return (np.full(n, 1.0 / fs), np.tile(w_b / fs, (n, 1)), np.tile(f_b / fs, (n, 1)))


def test_stationary_hour_error_free():
    lat, lon, h = np.deg2rad(45.0), np.deg2rad(10.0), 100.0
    rpy = np.deg2rad([3.0, -2.0, 60.0])
    dt, dth, dv = _stationary_inputs(lat, h, rpy, 100.0, 3600.0)
    init = sd.NavState.from_euler(lat=lat, lon=lon, height=h, rpy=rpy)
    tr = sd.mechanize(init, dt=dt, dtheta_b=dth, dv_b=dv)
    r = earth.dlla_to_ned(tr.lat - lat, tr.lon - lon, tr.height - h, lat, h)
    assert np.max(np.hypot(r[:, 0], r[:, 1])) < 1e-3  # m
    assert np.max(np.abs(tr.v_n)) < 1e-6  # m/s
    assert np.max(np.abs(np.angle(np.exp(1j * (tr.rpy[-1] - rpy))))) < 1e-7  # rad
    assert np.max(np.abs(np.linalg.norm(tr.q_nb, axis=1) - 1.0)) < 1e-12


def test_normalisation_over_a_long_tumbling_run():
    rng = np.random.default_rng(0)
    n = 1_000_000
    dth = rng.normal(0.0, 0.02, (n, 3))  # up to ~200 deg/s at 100 Hz
    dv = rng.normal(0.0, 0.05, (n, 3))
    q = sd.integrate_attitude([1.0, 0.0, 0.0, 0.0], dth)
    assert np.max(np.abs(np.linalg.norm(q, axis=1) - 1.0)) < 1e-12
    C = rot.quat_to_dcm(q[::1000])
    err = np.einsum("kji,kjl->kil", C, C) - np.eye(3)
    assert np.max(np.abs(err)) < 1e-12
    init = sd.NavState(lat=0.5, lon=0.1, height=0.0)
    tr = sd.mechanize(init, dt=np.full(n, 0.01), dtheta_b=dth, dv_b=dv)
    assert np.max(np.abs(np.linalg.norm(tr.q_nb, axis=1) - 1.0)) < 1e-12


def _straight_route(speed, heading_deg, seconds, waves=None):
    return navsim.Route(lat0=np.deg2rad(52.0), lon0=np.deg2rad(4.0), height0=10.0,
                        heading0=np.deg2rad(heading_deg), speed0=speed,
                        segments=(navsim.Segment(kind="straight", duration_s=seconds),),
                        waves=waves)


def _run_truth(route, fs, **kw):
    tr = navsim.simulate_truth(route, rate_hz=fs)
    init = sd.NavState.from_euler(lat=tr.lat[0], lon=tr.lon[0], height=tr.height[0],
                                  v_n=tr.v_n[0], rpy=tr.rpy[0])
    out = sd.mechanize(init, dt=np.diff(tr.time), dtheta_b=tr.dtheta_b, dv_b=tr.dv_b, **kw)
    r = earth.dlla_to_ned(out.lat - tr.lat[1:], out.lon - tr.lon[1:], out.height - tr.height[1:],
                          tr.lat[1:], tr.height[1:])
    att = (Rotation.from_quat(out.q_nb, scalar_first=True)
           * Rotation.from_euler("ZYX", tr.rpy[1:, ::-1]).inv()).magnitude()
    return r, out.v_n - tr.v_n[1:], att


def test_constant_velocity_error_free():
    # 20 m/s north-east for 10 minutes: Coriolis and transport rate act all the time
    r, dv, att = _run_truth(_straight_route(20.0, 45.0, 600.0), 100.0)
    assert np.max(np.hypot(r[:, 0], r[:, 1])) < 1e-3  # m
    assert np.max(np.abs(r[:, 2])) < 1e-3  # m
    assert np.max(np.abs(dv)) < 1e-5  # m/s
    assert np.max(att) < 1e-8  # rad


def test_sine_motion_converges_at_second_order():
    waves = navsim.Waves(roll_amp_deg=8.0, roll_hz=0.2, pitch_amp_deg=3.0, pitch_hz=0.15,
                         heave_amp_m=1.0, heave_hz=0.125, yaw_amp_deg=2.0, yaw_hz=0.2)
    route = _straight_route(5.0, 30.0, 120.0, waves)
    errs = []
    for fs in (50.0, 100.0, 200.0):
        r, dv, att = _run_truth(route, fs)
        errs.append(np.max(np.linalg.norm(r, axis=1)))
    assert errs[-1] < 0.01  # m after 2 minutes at 200 Hz
    orders = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all(orders > 1.7)  # second-order algorithm
    # the coning correction matters for the attitude in this motion
    _, _, att_off = _run_truth(route, 100.0, coning=False)
    _, _, att_on = _run_truth(route, 100.0)
    assert np.max(att_off) > 100 * np.max(att_on)


def test_sculling_correction_removes_the_rectified_velocity_error():
    # roll oscillation with a sway acceleration in phase with the roll rate: the classical
    # sculling motion, whose uncorrected error is a velocity drift across the body x axis
    waves = navsim.Waves(roll_amp_deg=10.0, roll_hz=0.5, sway_amp_m=0.5, sway_hz=0.5,
                         phase_deg=(0.0, 0.0, 0.0, 0.0, -90.0))
    route = _straight_route(0.0, 0.0, 60.0, waves)
    _, dv_off, _ = _run_truth(route, 100.0, sculling=False)
    _, dv_on, _ = _run_truth(route, 100.0)
    assert np.max(np.abs(dv_off[:, 1])) > 5e-5  # m/s: the drift is there without correction
    assert np.max(np.abs(dv_off[:, 1])) > 10 * np.max(np.abs(dv_on[:, 1]))


def _coning_increments(alpha, omega, T, fs):
    n = int(round(T * fs))
    t = np.arange(n + 1) / fs
    s2 = np.sin(alpha / 2) ** 2
    dth = np.stack([np.full(n, -2 * omega * s2 / fs), np.sin(alpha) * np.diff(np.cos(omega * t)),
                    np.sin(alpha) * np.diff(np.sin(omega * t))], axis=1)
    c, s = np.cos(alpha / 2), np.sin(alpha / 2)
    q_end = np.array([c, 0.0, s * np.cos(omega * T), s * np.sin(omega * T)])
    return dth, np.array([c, 0.0, s, 0.0]), q_end


def test_coning_correction_reduces_error_at_the_expected_order():
    # classical coning: a 2 deg half-cone at 2 Hz, exact angle increments
    alpha, omega, T = np.deg2rad(2.0), 2 * np.pi * 2.0, 10.0
    err = {True: [], False: []}
    for fs in (100.0, 200.0, 400.0):
        dth, q0, q_end = _coning_increments(alpha, omega, T, fs)
        for coning in (False, True):
            q = sd.integrate_attitude(q0, dth, coning=coning)[-1]
            e = (Rotation.from_quat(q, scalar_first=True)
                 * Rotation.from_quat(q_end, scalar_first=True).inv()).magnitude()
            err[coning].append(e)
    e_off, e_on = np.array(err[False]), np.array(err[True])
    assert np.all(e_off > 100 * e_on)
    order_off = np.log2(e_off[:-1] / e_off[1:])
    order_on = np.log2(e_on[:-1] / e_on[1:])
    assert np.allclose(order_off, 2.0, atol=0.1)  # uncorrected drift ~ dt^2
    assert np.all(order_on > 3.0)  # two-sample algorithm: dt^4 in the limit


def test_chunked_calls_equal_one_call():
    rng = np.random.default_rng(3)
    n = 5000
    dth = rng.normal(0, 1e-3, (n, 3))
    dv = rng.normal(0, 1e-2, (n, 3)) + [0.0, 0.0, -0.098]
    dt = np.full(n, 0.01)
    init = sd.NavState.from_euler(lat=0.3, lon=-1.0, height=5.0, v_n=[3.0, 1.0, 0.0],
                                  rpy=[0.1, 0.0, 1.0])
    one = sd.mechanize(init, dt=dt, dtheta_b=dth, dv_b=dv)
    st = sd.StrapdownState.new(init)
    a = sd.mechanize(st, dt=dt[:1234], dtheta_b=dth[:1234], dv_b=dv[:1234])
    b = sd.mechanize(st, dt=dt[1234:], dtheta_b=dth[1234:], dv_b=dv[1234:], time0=a.time[-1])
    assert np.array_equal(np.concatenate([a.lat, b.lat]), one.lat)
    assert np.array_equal(np.vstack([a.q_nb, b.q_nb]), one.q_nb)
    assert np.array_equal(np.vstack([a.v_n, b.v_n]), one.v_n)


def test_increments_from_rates():
    t = np.array([0.0, 0.01, 0.03])
    f = np.array([[1.0, 0, 0], [2.0, 0, 0], [4.0, 0, 0]])
    w = np.zeros((3, 3))
    dt, dth, dv = sd.increments_from_rates(t, f, w, sampling="mean")
    assert np.allclose(dt, [0.01, 0.02], atol=1e-15)  # s
    assert np.allclose(dv[:, 0], [0.02, 0.08], atol=1e-15)  # m/s
    dt, dth, dv = sd.increments_from_rates(t, f, w, sampling="point")
    assert np.allclose(dv[:, 0], [0.015, 0.06], atol=1e-15)  # m/s
    with pytest.raises(InputError, match="sampling"):
        sd.increments_from_rates(t, f, w, sampling="linear")
    with pytest.raises(InputError, match="strictly increasing"):
        sd.increments_from_rates(np.array([0.0, 0.01, 0.01]), f, w)


def test_rotation_helpers_round_trip():
    rng = np.random.default_rng(5)
    rpy = np.column_stack([rng.uniform(-3, 3, 50), rng.uniform(-1.5, 1.5, 50),
                           rng.uniform(-3, 3, 50)])
    C = rot.euler_to_dcm(rpy)
    assert np.allclose(rot.dcm_to_euler(C), rpy, atol=1e-12)  # rad
    q = rot.euler_to_quat(rpy)
    assert np.allclose(rot.quat_to_dcm(q), C, atol=1e-12)
    assert np.allclose(rot.quat_to_euler(q), rpy, atol=1e-12)  # rad
    assert np.allclose(np.abs(rot.dcm_to_quat(C)), np.abs(q), atol=1e-12)
    # C_nb maps body to NED: a level body with yaw 90 deg has its x axis pointing east
    assert np.allclose(rot.euler_to_dcm([0.0, 0.0, np.pi / 2]) @ [1.0, 0, 0], [0, 1.0, 0],
                       atol=1e-15)
    # the same conventions as the kernel's quaternion product
    assert np.allclose(rot.quat_to_dcm(q[0]), C[0], atol=1e-12)


def test_mechanize_rejects_bad_input():
    init = sd.NavState(lat=0.1, lon=0.2, height=0.0)
    with pytest.raises(InputError, match="dt > 0"):
        sd.mechanize(init, dt=[0.01, 0.0], dtheta_b=np.zeros((2, 3)), dv_b=np.zeros((2, 3)))
    with pytest.raises(InputError, match="finite dv_b"):
        sd.mechanize(init, dt=0.01, dtheta_b=np.zeros((2, 3)),
                     dv_b=np.array([[0, 0, 0], [np.nan, 0, 0]]))
    with pytest.raises(InputError, match="shape"):
        sd.mechanize(init, dt=0.01, dtheta_b=np.zeros((2, 3)), dv_b=np.zeros((3, 3)))
    with pytest.raises(InputError, match="lat in"):
        sd.NavState(lat=2.0, lon=0.0, height=0.0)
