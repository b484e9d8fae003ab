"""Real data: the rtklibexplorer handheld walk (ICM-45686 + u-blox RTK), GNSS withheld in
15 s windows, horizontal error scored against the withheld RTK-fixed epochs (``inscomp
navigate`` on the same files: ``tests/cli/test_nav.py``).

Skipped when ``gnss_imu/walk_0827`` of the real recordings (``$INSCOMP_DATA``, default
``../shared/data``) is absent. The figures held here are the
ones measured with the default settings (``docs/navigation.md``), with a margin; the filter
is tuned from the ``icm45686`` profile, not from this recording.
"""

import numpy as np
import pytest

from inscomp import nav as nv
from inscomp.io import read_gnss, read_nav_imu

pytestmark = pytest.mark.slow

PATTERNS = ("30:15:40:-30", "30:15:55:-30")  # 15 s off / 15 s on, shifted by 15 s


@pytest.fixture(scope="module")
def walk(shared_data):
    folder = shared_data / "gnss_imu" / "walk_0827"
    if not (folder / "imu_1730.csv").exists() or not (folder / "gnss_1730_sf.pos").exists():
        pytest.skip(f"{folder} absent")
    rec, notes, fmt = read_nav_imu(folder / "imu_1730.csv")
    g = read_gnss(folder / "gnss_1730_sf.pos")
    return rec, notes, fmt, g


def test_readers_on_the_walk(walk):
    rec, notes, fmt, g = walk
    assert fmt == "rtklib"
    assert rec.n == 20455 - 6958  # complete lines minus repeated samples
    assert any("truncated" in n for n in notes) and any("repeated" in n for n in notes)
    assert g.m == 536 and int(np.sum(g.quality == 1)) == 349
    assert rec.time[0] - g.time[0] == pytest.approx(1.212, abs=1e-3)  # s, one time base


def test_fifteen_second_outages_against_withheld_rtk_fixes(walk):
    rec, notes, _, g = walk
    dur = float(rec.time[-1] - rec.time[0])
    err = {False: [], True: []}
    for pattern in PATTERNS:
        opts = nv.NavOptions(profile="icm45686", imu_rpy_deg=(180.0, 0.0, -90.0),
                             lever_arm_m=(0.0, 0.05, 0.0), sampling="point", smooth=True,
                             outages=tuple(nv.outage_windows((), [pattern], duration_s=dur)))
        res = nv.navigate(rec, g, opts, imu_notes=notes)
        assert all(b - a == 15.0 for a, b in res.windows)
        for smoothed in (False, True):
            err[smoothed].append(nv.score_withheld(res, quality=1, smoothed=smoothed).errors_m)
    filt = np.concatenate(err[False])
    smooth = np.concatenate(err[True])
    assert filt.size == 188  # withheld RTK-fixed epochs (the second half is mostly float)
    # measured: filter RMS 1.20 m, 95 % 2.87 m, max 4.05 m; smoother 0.16 / 0.25 / 0.27 m
    # (with twice the profile's noise and Gauss-Markov biases, the defaults until 2026-12-17:
    # 1.17 / 2.66 / 3.71, 0.15 / 0.25 / 0.27; without the motion noise as well, the defaults
    # before issue 11: 1.06 / 2.24 / 2.96, 0.15 / 0.26 / 0.28; over 15 placements of the
    # outages, though, the present defaults are the more accurate: below)
    assert np.sqrt(np.mean(filt ** 2)) < 1.5  # m
    assert np.percentile(filt, 95) < 3.2  # m
    assert np.max(filt) < 4.5  # m
    assert np.sqrt(np.mean(smooth ** 2)) < 0.25  # m
    assert np.max(smooth) < 0.45  # m


def _runs(walk, patterns, fusion):
    """Forward and smoothed errors [m] at the withheld fixes of one run per pattern, and
    the position and velocity NIS with their status, over the runs' GNSS updates."""
    rec, notes, _, g = walk
    dur = float(rec.time[-1] - rec.time[0])
    err = {False: [], True: []}
    nis, status = [], []
    for pattern in patterns:
        opts = nv.NavOptions(profile="icm45686", imu_rpy_deg=(180.0, 0.0, -90.0),
                             lever_arm_m=(0.0, 0.05, 0.0), sampling="point", smooth=True,
                             outages=tuple(nv.outage_windows((), [pattern], duration_s=dur)),
                             fusion=fusion)
        res = nv.navigate(rec, g, opts, imu_notes=notes)
        for smoothed in (False, True):
            err[smoothed].append(nv.score_withheld(res, quality=1, smoothed=smoothed).errors_m)
        nis.append(res.forward.gnss_nis[:, :2])
        status.append(res.forward.gnss_status[:, :2])
    nis, status = np.concatenate(nis), np.concatenate(status)
    tried = np.isin(status, (1, 2, 3, 5)) & np.isfinite(nis)
    med = [float(np.median(nis[tried[:, c], c])) for c in (0, 1)]
    gated = 100.0 * np.sum(tried & (status == 2), axis=0) / tried.sum(axis=0)
    rms = [float(np.sqrt(np.mean(np.concatenate(err[s]) ** 2))) for s in (False, True)]
    return rms, med, gated, tried.sum(axis=0)


# the defaults before issue 11: no motion noise, a factor 2 on the profile's white noise,
# Gauss-Markov biases
OLD = {"motion_noise": False, "noise_scale": 2.0, "bias_model": "gauss-markov"}


def test_the_defaults_position_nis_is_nearly_consistent_on_the_walk(walk):
    """The defaults' process noise is the profile's own: its white noise, random-walk
    biases, and the noise of the unestimated scale factors and misalignments
    (``motion_noise``): the position NIS median just below the 95 % band of the median of
    its 820 updates (slightly conservative), few gated, where before issue 11 the filter
    was overconfident; the velocity NIS still out of band (RTKLIB's velocities lag in the
    turns of a hand: docs/navigation.md, section 11)."""
    from scipy.stats import chi2

    from inscomp.nav.consistency import median_band

    _, med, gated, n = _runs(walk, PATTERNS, {})
    assert np.all(n == 820)
    lo, hi = median_band(3, 820)  # 2.19-2.55 around chi2(3)'s median 2.37
    assert chi2.ppf(0.5, 3) == pytest.approx(2.366, abs=1e-3)
    # measured: position NIS median 2.12, 3.0 % gated (25 of 820); velocity 1.75, 8.0 %
    assert lo - 0.2 <= med[0] <= hi
    assert gated[0] < 4.0  # %
    assert 1.5 < med[1] < lo and gated[1] > 5.0  # velocity: still not consistent
    _, old_med, old_gated, _ = _runs(walk, PATTERNS, OLD)
    # measured without the motion noise: position NIS median 6.29, 21.6 % gated
    assert old_med[0] > 5.0 and old_gated[0] > 15.0  # %


SWEEP = tuple(f"30:15:{s:g}:-30" for s in np.arange(25.0, 60.01, 2.5))


def test_the_defaults_are_more_accurate_over_fifteen_placements_of_the_outages(walk):
    """The two complementary runs above score 4 outage windows, and any small change of the
    filter moves them by 0.2-0.4 m (the defaults before issue 11 score 1.06 m there, the
    present ones 1.20 m). Over 15 placements (one run from each start 25,
    27.5 ... 60 s: 30 windows) the present defaults beat those before, forwards and
    smoothed, and their position NIS median is near the chi-square median
    (studies/nav_walk_consistency.py --sweep)."""
    new, new_med, new_gated, _ = _runs(walk, SWEEP, {})
    old, old_med, _, _ = _runs(walk, SWEEP, OLD)
    # measured: filter RMS 1.215 m against 1.560 m; smoother 0.108 m against 0.136 m;
    # position NIS median 2.18 against 6.04, 3.6 % gated against 22.6 % (the defaults
    # until 2026-12-17, twice the white noise and Gauss-Markov biases: 1.225 m, 0.101 m,
    # 2.15, 3.6 %)
    assert new[0] < 0.85 * old[0]
    assert new[1] < 0.9 * old[1]
    assert new[0] < 1.4 and new[1] < 0.13  # m
    assert 1.95 <= new_med[0] <= 2.55 and old_med[0] > 5.0
    assert new_gated[0] < 5.0  # %
