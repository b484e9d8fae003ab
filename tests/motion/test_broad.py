"""Attitude on the shared BROAD trials (``../shared/data/broad``; skipped without them): the
paper's inclination RMSE over the movement phase, inscomp beside vqf in the same run.

The issue's target (inscomp's mean at least 5 % below VQF's in realtime and below
offlineVQF's delayed) is not met: ``test_the_issue_target`` says so as a strict xfail, with the
figures of docs/motion.md; the other tests hold what is measured.
"""

import numpy as np
import pytest

from inscomp.motion import MotionOptions, motion, vru_settings
from inscomp.motion.orientation import vqf_orientation, vqf_smoothed
from inscomp.motion.score import broad_trials, inclination_rmse_deg, load_broad

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def scores(shared_data):
    folder = shared_data / "broad"
    paths = broad_trials(folder)
    if not paths:
        pytest.skip(f"no BROAD trials in {folder}")
    st = vru_settings("consumer-mems", rest=True)
    rows = {}
    for path in paths:
        tr = load_broad(path)
        f, w, dt = tr.f_b, tr.omega_b, tr.dt
        est = {"VQF": vqf_orientation(f, w, dt),
               "offlineVQF": vqf_orientation(f, w, dt, offline=True),
               "vqf-smoothed": vqf_smoothed(f, w, dt),
               "vru realtime": motion(f, w, dt, MotionOptions(settings=st)).q_nb,
               "vru delayed": motion(f, w, dt, MotionOptions(mode="delayed", settings=st)).q_nb}
        rows[path.stem] = {k: inclination_rmse_deg(q, tr) for k, q in est.items()}
    return rows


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
    mean, but well above vqf (measured means 1.44 and 0.95 deg)."""
    for name, r in scores.items():
        assert r["vru realtime"] < 3.5 and r["vru delayed"] < 2.0, name   # deg
    assert _mean(scores, "vru delayed") < _mean(scores, "vru realtime")


@pytest.mark.xfail(strict=True, reason="issue 12's BROAD target is not met (docs/motion.md)")
def test_the_issue_target(scores):
    best_rt = min(_mean(scores, "vru realtime"), _mean(scores, "VQF"))
    best_dl = min(_mean(scores, k) for k in ("vru delayed", "vqf-smoothed"))
    assert best_rt <= 0.95 * _mean(scores, "VQF")
    assert best_dl <= 0.95 * _mean(scores, "offlineVQF")
