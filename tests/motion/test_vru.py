"""inscomp's VRU: chunking, rest, heading, the sea simulator's vessels and buoys."""

import numpy as np
import pytest

from inscomp.constants import G0
from inscomp.motion import MotionOptions, motion, run_vru, vru_settings
from inscomp.motion.vru import VruState
from inscomp.sim import sea


def _sim(body, hs=2.0, tp=9.0, seconds=300.0, rate=50.0, seed=3, errors=True):
    return sea.simulate_sea(sea.SeaState(hs_m=hs, tp_s=tp, direction_deg=300.0), body,
                            duration_s=seconds, rate_hz=rate, profile="industrial-mems",
                            rng=np.random.default_rng(seed), errors=errors)


def _rms(x):
    return float(np.sqrt(np.mean(np.square(x))))


def test_chunks_give_the_numbers_of_one_call():
    sim = _sim(sea.Buoy(), seconds=60.0)
    st = vru_settings()
    whole = run_vru(sim.f_b, sim.omega_ib_b, 0.02, st)
    state = VruState()
    parts = []
    for a, b in ((0, 1), (1, 777), (777, 2000), (2000, sim.time.size)):
        parts.append(run_vru(sim.f_b[a:b], sim.omega_ib_b[a:b], 0.02, st, state))
    np.testing.assert_array_equal(np.vstack([p.q_nb for p in parts]), whole.q_nb)
    np.testing.assert_array_equal(np.vstack([p.p_n for p in parts]), whole.p_n)
    # the state survives a round trip through its JSON-able form
    again = VruState.from_lists(state.as_lists())
    np.testing.assert_array_equal(again.P, state.P)


def test_level_sensor_at_rest_stays_level_and_still():
    n = 20_000
    f = np.tile([0.0, 0.0, -G0], (n, 1))
    w = np.zeros((n, 3))
    out = run_vru(f, w, 0.01, vru_settings())
    assert np.max(np.abs(out.q_nb[:, 1:])) < 1e-9               # no tilt, no yaw [rad]
    assert np.max(np.abs(out.p_n)) < 1e-9                       # m


def test_tilted_sensor_at_rest_is_levelled_by_the_first_sample():
    roll, pitch = np.deg2rad(7.0), np.deg2rad(-4.0)
    f = -G0 * np.array([-np.sin(pitch), np.sin(roll) * np.cos(pitch),
                        np.cos(roll) * np.cos(pitch)])
    out = run_vru(np.tile(f, (500, 1)), np.zeros((500, 3)), 0.01, vru_settings())
    from inscomp.motion.pipeline import rpy_from_q

    rpy = rpy_from_q(out.q_nb)
    np.testing.assert_allclose(rpy[-1, :2], [roll, pitch], atol=1e-9)   # rad


def test_heading_is_never_corrected_by_the_wave_measurements():
    """Error-free gyros at the equator (no vertical Earth rate) on a tilting buoy of fixed
    heading: the VRU's yaw stays within 0.01 rad of the truth over 200 s (only the horizontal
    Earth rate, absorbed by the tilting body's bias estimates, leaks into it), where a filter
    that let the wave measurements turn the heading drifted by degrees."""
    sim = sea.simulate_sea(sea.SeaState(hs_m=2.0, tp_s=9.0, direction_deg=300.0),
                           sea.Buoy(yaw_wander_deg=0.0), duration_s=200.0, rate_hz=50.0,
                           profile="industrial-mems", rng=np.random.default_rng(3),
                           errors=False, latitude_deg=0.0)
    out = motion(sim.f_b, sim.omega_ib_b, 0.02)
    yaw_true = np.unwrap(np.deg2rad(sim.truth["yaw_deg"]))
    yaw = np.unwrap(out.rpy[:, 2])
    d = (yaw - yaw[0]) - (yaw_true - yaw_true[0])      # the heading origin is the first sample's
    assert np.max(np.abs(d)) < 0.01                    # rad


@pytest.mark.parametrize("body", [sea.Vessel(imu_lever_arm_m=(8.0, 0.0, -4.0)), sea.Buoy()],
                         ids=["vessel", "buoy"])
def test_a_vessel_and_a_buoy_in_a_moderate_sea(body):
    """Hs 2 m, Tp 9 s, industrial MEMS, 300 s; errors after the first 60 s (and before the
    last 60 s for the delayed mode's last block)."""
    sim = _sim(body)
    tr = sim.truth
    keep = (sim.time > 60.0) & (sim.time < sim.time[-1] - 60.0)
    hs = 4.0 * np.std(tr["heave_m"])
    for mode, att_deg, heave_pct in (("realtime", 0.1, 5.0), ("delayed", 0.05, 2.5)):
        c = motion(sim.f_b, sim.omega_ib_b, 0.02, MotionOptions(mode=mode)).columns(sim.time)
        for k in ("roll_deg", "pitch_deg"):
            assert _rms((c[k] - tr[k])[keep]) < att_deg, (mode, k)                  # deg
        assert 100 * _rms((c["heave_m"] - tr["heave_m"])[keep]) / hs < heave_pct, mode  # % Hs


@pytest.mark.parametrize("threads", [2, 3, 7])
def test_the_delayed_blocks_on_threads_give_the_bits_of_one(threads, monkeypatch):
    """The backward runs of the delayed VRU split over threads (:mod:`inscomp._kernels.
    threads`): the same bits as on one thread, for a number of blocks that does not divide
    (41 blocks of 15 s), in place or not."""
    from inscomp._kernels import threads as kt
    from inscomp.motion.vru import vru_delayed

    sim = sea.simulate_sea(sea.SeaState(hs_m=1.0, tp_s=6.0), sea.Buoy(), duration_s=610.0,
                           rate_hz=10.0, profile="industrial-mems",
                           rng=np.random.default_rng(8))
    s = vru_settings()
    monkeypatch.setattr(kt, "_limit", [1])
    one, fwd_one = vru_delayed(sim.f_b, sim.omega_ib_b, 0.1, s, delay_s=30.0)
    monkeypatch.setattr(kt, "_limit", [threads])
    many, fwd_many = vru_delayed(sim.f_b, sim.omega_ib_b, 0.1, s, delay_s=30.0)
    in_place, _ = vru_delayed(sim.f_b, sim.omega_ib_b, 0.1, s, delay_s=30.0,
                              keep_forward=False)
    for name in ("q_nb", "p_n", "v_n", "var_tilt"):
        np.testing.assert_array_equal(getattr(many, name), getattr(one, name), err_msg=name)
        np.testing.assert_array_equal(getattr(in_place, name), getattr(one, name), name)
        np.testing.assert_array_equal(getattr(fwd_many, name), getattr(fwd_one, name), name)


def test_the_thread_setting(monkeypatch):
    from inscomp._kernels import threads as kt

    monkeypatch.setattr(kt, "_limit", [])
    monkeypatch.setenv(kt.ENV_VAR, "3")
    assert kt.kernel_threads() == 3
    monkeypatch.setenv(kt.ENV_VAR, "zero")                  # not a number: the default
    assert 1 <= kt.kernel_threads() <= kt.MAX_THREADS
    kt.limit_threads(1)
    assert kt.kernel_threads() == 1


def test_the_delayed_vru_refuses_no_samples():
    from inscomp.errors import InputError
    from inscomp.motion.vru import vru_delayed

    with pytest.raises(InputError, match=r"n >= 1"):
        vru_delayed(np.zeros((0, 3)), np.zeros((0, 3)), 0.1, vru_settings())
