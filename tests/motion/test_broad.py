"""Attitude on the shared BROAD trials (``../shared/data/broad``; skipped without them): the
paper's inclination RMSE over the movement phase, inscomp beside vqf in the same run.

The issue's target (inscomp's mean at least 5 % below VQF's in realtime and below
offlineVQF's delayed) is not met: ``test_the_issue_target`` says so as a strict xfail, with the
figures of docs/motion.md; the other tests hold what is measured, including why the delayed
gain of ``vqf-smoothed`` is no estimation gain (the IMU's attitudes lag the reference by 0.7
samples, and the smoother's gain is the half sample by which it pairs the accelerometer
earlier).
"""

import numpy as np
import pytest
from vqf import offlineVQF

from inscomp.motion import MotionOptions, motion, vru_settings
from inscomp.motion.orientation import frd_to_flu, vqf_orientation, vqf_smoothed
from inscomp.motion.score import broad_trials, inclination_rmse_deg, load_broad

pytestmark = pytest.mark.slow

LAG = 0.7       # samples: the lag of the IMU's attitudes behind BROAD's reference, measured here


def read_ahead(q, s):
    """The attitudes ``q`` ``(n, 4)`` read ``s`` samples later (``0 <= s <= 1``): each turned
    the fraction ``s`` of the way to the next one (normalised linear interpolation: a step
    is a few degrees at most)."""
    q2 = np.vstack([q[1:], q[-1:]])
    q2 = q2 * np.sign(np.sum(q2 * q, axis=1))[:, None]
    r = (1.0 - s) * q + s * q2
    return r / np.linalg.norm(r, axis=1)[:, None]


@pytest.fixture(scope="module")
def trials(shared_data):
    folder = shared_data / "broad"
    paths = broad_trials(folder)
    if not paths:
        pytest.skip(f"no BROAD trials in {folder}")
    return [load_broad(p) for p in paths]


@pytest.fixture(scope="module")
def estimates(trials):
    st = vru_settings("consumer-mems", rest=True)
    out = {}
    for tr in trials:
        f, w, dt = tr.f_b, tr.omega_b, tr.dt
        out[tr.name] = {
            "VQF": vqf_orientation(f, w, dt),
            "offlineVQF": vqf_orientation(f, w, dt, offline=True),
            "vqf-smoothed": vqf_smoothed(f, w, dt),
            "vru realtime": motion(f, w, dt, MotionOptions(settings=st)).q_nb,
            "vru delayed": motion(f, w, dt, MotionOptions(mode="delayed", settings=st)).q_nb}
    return out


@pytest.fixture(scope="module")
def scores(trials, estimates):
    return {tr.name: {k: inclination_rmse_deg(q, tr) for k, q in estimates[tr.name].items()}
            for tr in trials}


def _mean(scores, key):
    return float(np.mean([r[key] for r in scores.values()]))


def test_vqf_reproduces_the_papers_range(scores):
    """The anchor as the issue measured it: VQF 0.3-1.8 deg, offlineVQF 0.2-1.0 deg."""
    for name, r in scores.items():
        assert 0.2 <= r["VQF"] <= 1.8, name                               # deg
        assert 0.15 <= r["offlineVQF"] <= 1.0, name                       # deg
        assert r["offlineVQF"] <= r["VQF"], name


def test_the_two_filter_smoother_over_vqf_improves_offlinevqf(scores):
    """vqf-smoothed (offlineVQF forward and backward, fused): its mean below offlineVQF's
    (measured 0.478 against 0.499 deg, 4.2 %), and on every trial within 0.02 deg of it or
    better."""
    assert _mean(scores, "vqf-smoothed") < 0.97 * _mean(scores, "offlineVQF")
    for name, r in scores.items():
        assert r["vqf-smoothed"] <= r["offlineVQF"] + 0.02, name          # deg


def test_inscomps_vru_is_a_ship_filter_not_a_handheld_one(scores):
    """The VRU's wave model assumes a zero-mean displacement: on handheld rotations and
    translations it stays within 3.5 deg RMS, its delayed mode below its realtime one on the
    mean, but well above vqf (measured means 1.33 and 1.00 deg)."""
    for name, r in scores.items():
        assert r["vru realtime"] < 3.5 and r["vru delayed"] < 2.0, name   # deg
    assert _mean(scores, "vru delayed") < _mean(scores, "vru realtime")


def test_forward_and_reversed_offlinevqf_share_one_gyro_bias(trials):
    """offlineVQF already fuses a forward and a backward VQF's gyro biases by their
    covariances; on the time-reversed record it fuses the same two runs, so the bias (and its
    sigma) of the two runs vqf-smoothed fuses are the same numbers: weighting the two by their
    bias uncertainty has nothing to weigh."""
    for tr in trials:
        gyr, acc = frd_to_flu(tr.omega_b), frd_to_flu(tr.f_b)
        fwd = offlineVQF(gyr, acc, None, tr.dt)
        rev = offlineVQF(np.ascontiguousarray(-gyr[::-1]), np.ascontiguousarray(acc[::-1]),
                         None, tr.dt)
        np.testing.assert_allclose(-rev["bias"][::-1], fwd["bias"], rtol=0, atol=1e-15,
                                   err_msg=tr.name)                       # rad/s
        np.testing.assert_allclose(rev["biasSigma"][::-1], fwd["biasSigma"], rtol=0,
                                   atol=1e-15, err_msg=tr.name)           # rad/s


def extrapolate(q_nb, omega_b, s_dt):
    """The attitudes ``q_nb`` turned on by each sample's own body rate ``omega_b`` for ``s_dt``
    [s]: a causal look-ahead, ``q_nb`` times the rotation by ``omega_b s_dt``."""
    from inscomp.motion.vru import _qmul

    th = np.asarray(omega_b) * s_dt
    a = np.linalg.norm(th, axis=1)
    axis = th / np.maximum(a, 1e-300)[:, None]
    return _qmul(q_nb, np.concatenate([np.cos(a / 2)[:, None],
                                       np.sin(a / 2)[:, None] * axis], axis=1))


def test_the_imus_attitudes_lag_the_reference_by_0_7_samples(trials, estimates):
    """Read 0.7 samples (2.4 ms) later, offlineVQF's mean falls from 0.499 to 0.285 deg and
    VQF's from 0.641 to 0.480: the optimum of 0-1.2 samples lies at 0.6-0.8 on nine trials
    of ten (trial 01 at 0.1, flat) and a leave-one-out choice is 0.7 for each. A time
    offset between the IMU's samples and the reference, not an estimation error; inscomp does
    not use it (docs/motion.md, BROAD)."""
    shifts = np.round(np.arange(0.0, 1.21, 0.1), 1)
    per_trial = np.array([[inclination_rmse_deg(read_ahead(estimates[tr.name]["offlineVQF"], s),
                                                tr) for s in shifts] for tr in trials])
    best = shifts[np.argmin(per_trial, axis=1)]
    assert np.sum((best >= 0.6) & (best <= 0.8)) >= 9, best
    mean = per_trial.mean(axis=0)
    assert mean[shifts == LAG][0] < 0.6 * mean[0]                        # 0.285 against 0.499
    for i in range(len(trials)):
        assert shifts[np.argmin(np.delete(per_trial, i, axis=0).mean(axis=0))] == LAG, i
    rt = np.mean([inclination_rmse_deg(extrapolate(estimates[tr.name]["VQF"], tr.omega_b,
                                                   LAG * tr.dt), tr) for tr in trials])
    vqf = np.mean([inclination_rmse_deg(estimates[tr.name]["VQF"], tr) for tr in trials])
    assert rt < 0.8 * vqf                                                 # 0.480 against 0.641


def test_vqf_smoothed_gains_nothing_once_the_lag_is_removed(trials, estimates):
    """With the estimates read 0.7 samples later, vqf-smoothed is no better than offlineVQF
    (measured 0.299 against 0.285 deg): its raw 4.2 % is the half sample by which the average
    of its two runs pairs each accelerometer sample with an earlier attitude (the reversed run
    rotates sample k with the attitude before gyro sample k), which partly offsets the lag."""
    lagged = {k: np.mean([inclination_rmse_deg(read_ahead(estimates[tr.name][k], LAG), tr)
                          for tr in trials]) for k in ("offlineVQF", "vqf-smoothed")}
    assert lagged["vqf-smoothed"] >= lagged["offlineVQF"], lagged


@pytest.mark.xfail(strict=True, reason="issue 12's BROAD target is not met (docs/motion.md)")
def test_the_issue_target(scores):
    best_rt = min(_mean(scores, "vru realtime"), _mean(scores, "VQF"))
    best_dl = min(_mean(scores, k) for k in ("vru delayed", "vqf-smoothed"))
    assert best_rt <= 0.95 * _mean(scores, "VQF")
    assert best_dl <= 0.95 * _mean(scores, "offlineVQF")


def test_a_start_in_motion(trials):
    """Each trial started at its middle, mid-motion (trial 30 turning at 1.35 rad/s, |f| 7.2
    m/s^2): the one-sample levelling is off by tens of degrees, and the VRU is given 30
    degrees of initial tilt uncertainty instead of the 5 of a start at rest
    (``_kernels.motion.P0_TILT_MOVING``): worst trial 11.7 deg RMS, mean 3.0 (23.6 and 5.3
    with 5 degrees; VQF 4.1 and 1.6)."""
    from dataclasses import replace

    st = vru_settings("consumer-mems", rest=True)
    errs = []
    for tr in trials:
        k = tr.f_b.shape[0] // 2
        sub = replace(tr, f_b=tr.f_b[k:], omega_b=tr.omega_b[k:], q_ref=tr.q_ref[k:],
                      movement=tr.movement[k:])
        q = motion(sub.f_b, sub.omega_b, sub.dt, MotionOptions(settings=st)).q_nb
        errs.append(inclination_rmse_deg(q, sub))
    assert max(errs) < 15.0 and np.mean(errs) < 4.0, errs                 # deg
