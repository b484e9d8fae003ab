"""The VRU after a fault in its input: what its three guards bound.

A single knock of 2 m/s^2 for 0.1 s (a 0.2 m/s velocity step: far less than a wave slam)
made the realtime heave of an Hs 2 m buoy diverge for the rest of the record (RMS error
10.9 m from two minutes after, against 0.03 m before); larger knocks and a seam of two
records did the same. Cause: the displacement the step starts ramps, and the running
statistics of the INS's own vertical channel stretched the wave model's period to its cap
(63 s waves) and its size to tens of metres, so that the model held the drift instead of
removing it. Guards in ``_kernels/motion.py``, which do not act on a clean record (the outputs are
the same bits on the simulated records of ``compare_motion --quick`` but one delayed
buoy's, 0.82 -> 0.81 % of Hs):

- ``KNOCK_SIGMAS``: a vertical acceleration (over one update interval) beyond 6 times the
  running RMS is a knock: the statistics are held for ``stats_tau_s`` and the vertical
  velocity's variance is given the knock's size. Knocks of 10 and 30 m/s^2 then leave no
  trace two minutes later (0.03 m).
- ``KAPPA_MSP``: the vertical mean square of displacement is held within 4 times the one of
  the measured vertical acceleration integrated twice in open loop. A knock too small to be
  told from the waves (the 2 m/s^2 one: 3 sigma over the interval) then cost 0.94 m of RMS
  error instead of 10.9 m, and the delayed mode recovered (0.05 m).
- ``NIS_MAX``, the fault test that mends the rest: the running mean (5 s) of the vertical
  displacement's normalised innovation beyond 1.2 in size (one sign held: clean seas stay
  below 0.65; out below 0.6) grows the vertical velocity's and accelerometer bias's
  variances and holds the statistics. The small
  knock then costs nothing two minutes later (0.03 m), and a seam of two records neither
  (0.03 m realtime; it cost 12.7 m).
"""

import numpy as np
import pytest

from inscomp.motion import MotionOptions, motion
from inscomp.sim import sea


@pytest.fixture(scope="module")
def buoy():
    return sea.simulate_sea(sea.SeaState(hs_m=2.0, tp_s=9.0), sea.Buoy(), duration_s=600.0,
                            rate_hz=20.0, profile="industrial-mems", rng=np.random.default_rng(3))


def knocked(sim, amp):
    """The buoy with a 0.1 s knock of ``amp`` m/s^2 at 200 s: the heave RMS error [m] of each
    mode, before the knock (from 60 s) and from two minutes after it."""
    f_b = np.array(sim.f_b, copy=True)
    k = f_b.shape[0] // 3
    f_b[k:k + 2, 2] += amp
    out = {}
    for mode in ("realtime", "delayed"):
        res = motion(f_b, sim.omega_ib_b, 0.05, MotionOptions(mode=mode))
        err = res.columns(sim.time)["heave_m"] - sim.truth["heave_m"]
        out[mode] = (np.sqrt(np.mean(err[1200:k] ** 2)), np.sqrt(np.mean(err[k + 2400:] ** 2)))
    return out


@pytest.mark.parametrize("amp", [10.0, 30.0])                # m/s^2 for 0.1 s
def test_a_knock_leaves_no_trace_two_minutes_later(buoy, amp):
    err = knocked(buoy, amp)
    for mode in ("realtime", "delayed"):
        clean, after = err[mode]
        assert clean < 0.05, mode                            # m
        assert after < 0.06, mode                            # m: 0.032 / 0.045 measured


def test_a_small_knock_is_bounded(buoy):
    err = knocked(buoy, 2.0)
    assert err["realtime"][0] < 0.05                         # m: the clean part, as before
    assert err["realtime"][1] < 2.0                          # m: 0.94 measured (10.9 unguarded)
    assert err["delayed"][1] < 0.1                           # m: 0.047 measured (0.36 unguarded)


def test_the_realtime_heave_recovers_from_a_small_knock(buoy):
    """The fault test (``NIS_MAX``) catches the velocity step the knock test misses."""
    err = knocked(buoy, 2.0)["realtime"]
    assert err[0] < 0.05                                     # m: the clean part, as before
    assert err[1] < 0.05                                     # m: 0.032 measured (0.94 before)


def test_a_seam_of_two_records_leaves_no_trace_two_minutes_later(buoy):
    """The buoy's record joined at 400 s to itself from 100 s on (a logger restarted, files
    joined): the attitude, the velocity and the wave phase jump at once."""
    f_b, w_b = np.asarray(buoy.f_b), np.asarray(buoy.omega_ib_b)
    heave = np.asarray(buoy.truth["heave_m"])
    a, b = slice(0, 8000), slice(2000, 12000)                # 20 Hz: the seam at 400 s
    f_s, w_s = np.concatenate([f_b[a], f_b[b]]), np.concatenate([w_b[a], w_b[b]])
    truth = np.concatenate([heave[a], heave[b]])
    time = np.arange(truth.size) * 0.05
    for mode in ("realtime", "delayed"):
        res = motion(f_s, w_s, 0.05, MotionOptions(mode=mode))
        err = res.columns(time)["heave_m"] - truth
        after = err[8000 + 2400:-1200]                       # from 2 min after, the end left out
        assert np.sqrt(np.mean(after ** 2)) < 0.06, mode     # m


@pytest.mark.parametrize("hs, tp, seed", [(0.5, 5.0, 11), (2.0, 9.0, 12), (4.0, 14.0, 13)])
def test_clean_seas_report_no_fault(hs, tp, seed):
    """No guard takes a clean sea's waves for a fault (30 min each, the highest waves
    included): the VRU counts none, forward (what ``motion`` warns about)."""
    sim = sea.simulate_sea(sea.SeaState(hs_m=hs, tp_s=tp), sea.Buoy(), duration_s=1800.0,
                           rate_hz=10.0, profile="industrial-mems",
                           rng=np.random.default_rng(seed))
    res = motion(sim.f_b, sim.omega_ib_b, 0.1)
    assert res.faults == 0 and res.first_fault == -1


def test_a_knock_in_the_first_seconds_is_guarded(buoy):
    """A knock of 30 m/s^2 at 5 s, before the running statistics have settled: the knock
    test's start-up reference (``FST_KREF``) catches it (with the test gated off until 30 s
    the heave was metres off for minutes)."""
    f_b = np.array(buoy.f_b, copy=True)
    f_b[100:102, 2] += 30.0                                  # 20 Hz: at 5 s
    for mode in ("realtime", "delayed"):
        res = motion(f_b, buoy.omega_ib_b, 0.05, MotionOptions(mode=mode))
        err = res.columns(buoy.time)["heave_m"] - buoy.truth["heave_m"]
        assert np.sqrt(np.mean(err[3600:-1200] ** 2)) < 0.05, mode      # m, from 3 min
        assert res.faults == 1 and 100 <= res.first_fault <= 105, mode   # its update


def test_a_bias_step_is_one_fault_and_is_absorbed(buoy):
    """The vertical accelerometer's bias steps by 0.01 m/s^2 (1 mg) at 200 s and stays: one
    fault, during which the bias's variance grows with the velocity's; two minutes later the
    heave is as good as before (with the velocity alone to absorb it the delayed heave was
    2.4 m off, with nine faults counted)."""
    f_b = np.array(buoy.f_b, copy=True)
    k = f_b.shape[0] // 3
    f_b[k:, 2] += 0.01
    for mode in ("realtime", "delayed"):
        res = motion(f_b, buoy.omega_ib_b, 0.05, MotionOptions(mode=mode))
        err = res.columns(buoy.time)["heave_m"] - buoy.truth["heave_m"]
        assert np.sqrt(np.mean(err[k + 2400:-1200] ** 2)) < 0.05, mode  # m
        assert res.faults <= 1, mode
