"""What ``navigate``'s summary and report compute from a solution read in pieces (a spilled
solution is never held whole): ``Unwrap``, ``antenna_positions``, ``nis_summary`` and
``nees_summary`` give the numbers of the whole arrays -- the same bits, a mean to 1e-12 --
whatever the pieces."""

import numpy as np
import pytest

from inscomp.nav import chain as nv
from inscomp.nav import earth
from inscomp.nav.consistency import _row, nees, nees_summary, nis_summary
from inscomp.nav.rotations import quat_to_dcm
from inscomp.nav.score import antenna_positions
from inscomp.records import GnssRecord, ImuRecord
from inscomp.sim import navsim
from inscomp_testing.scenarios import agv_short

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def drive(tmp_path_factory):
    cfg = tmp_path_factory.mktemp("pieces") / "short.toml"
    cfg.write_text(agv_short(((55.0, 66.0),)))
    sim = navsim.simulate("agv-terminal", seed=4, config=cfg)
    tr, g = sim.truth, sim.gnss
    imu = ImuRecord(time=sim.imu.time, f_b=sim.imu.f_b, omega_ib_b=sim.imu.omega_ib_b)
    gnss = GnssRecord(time=g.time, lat=g.lat, lon=g.lon, height=g.height, v_n=g.v_n,
                      sd_pos=g.sd_pos, sd_vel=g.sd_vel)
    truth = {"time": tr.time, "lat_deg": np.rad2deg(tr.lat), "lon_deg": np.rad2deg(tr.lon),
             "height_m": tr.height, "vn": tr.v_n[:, 0], "ve": tr.v_n[:, 1], "vd": tr.v_n[:, 2]}
    out = {}
    for spill in (False, True):
        out[spill] = nv.navigate(imu, gnss, nv.NavOptions(
            lever_arm_m=tuple(sim.lever_arm_b), outages=((35.0, 45.0),), smooth=True,
            vehicle="agv", spill=spill, chunk_samples=3000))
    return out, truth


def _same(a, b):
    np.testing.assert_array_equal(np.asarray(a).view(np.uint64), np.asarray(b).view(np.uint64))


def test_unwrap_in_pieces_is_numpys_unwrap_of_the_whole():
    rng = np.random.default_rng(7)
    for trial in range(100):
        n = int(rng.integers(1, 2000))
        p = np.cumsum(rng.normal(0.0, [0.1, 2.0, 4.0][trial % 3], n))
        p = (p + np.pi) % (2 * np.pi) - np.pi
        p[rng.integers(0, n, 3)] = np.pi                  # the ambiguous boundary too
        cuts = np.sort(rng.integers(0, n + 1, int(rng.integers(0, 8))))
        unwrap = earth.Unwrap()
        _same(np.concatenate([unwrap(x) for x in np.split(p, cuts)]), np.unwrap(p))


def _antenna_whole(sol, lever, times):
    """``antenna_positions`` as it was: the whole solution's arrays at once."""
    arm = quat_to_dcm(sol.q_nb) @ np.asarray(lever, float)
    dlat, dlon, dh = earth.ned_to_dlla(arm, sol.lat, sol.height)
    lo = np.unwrap(sol.lon + dlon)
    return (np.interp(times, sol.time, sol.lat + dlat), np.interp(times, sol.time, lo),
            np.interp(times, sol.time, sol.height + dh))


def test_antenna_positions_in_pieces_are_those_of_the_whole_solution(drive):
    res, _ = drive
    for r in res.values():
        for sol in (r.forward, r.smoothed):
            t = np.asarray(sol.time)
            times = np.concatenate([r.gnss.time, [t[0] - 5.0, t[0], t[-1], t[-1] + 3.0],
                                    t[::97], t[5:9] + 1e-3])
            ref = _antenna_whole(sol, r.lever_arm_b, times)
            for rows in (1, 2, 7, 1000, 1 << 16):
                for a, b in zip(antenna_positions(sol, r.lever_arm_b, times, rows=rows), ref,
                                strict=True):
                    _same(a, b)


def test_nis_summary_in_pieces_is_that_of_the_whole_columns(drive):
    res, _ = drive
    fwd = res[True].forward                                # spilled: read in pieces
    whole = {x.kind: x for x in (_row("NHC", 2, np.asarray(fwd.constraint_nis[:, 0])),
                                 _row("ZUPT", 3, np.asarray(fwd.constraint_nis[:, 1])),
                                 _row("ZARU", 3, np.asarray(fwd.constraint_nis[:, 2])))}
    assert all(x.n > 100 for x in whole.values())
    for rows in (1, 7, 500, 1 << 16):
        got = {x.kind: x for x in nis_summary(fwd, rows=rows)}
        assert {"GNSS position", "GNSS velocity", "NHC", "ZUPT", "ZARU"} <= set(got)
        for kind, x in whole.items():
            y = got[kind]
            assert (y.n, y.median, y.band, y.gated_pct) == (x.n, x.median, x.band, x.gated_pct)
            assert y.mean == pytest.approx(x.mean, rel=1e-12)
            if rows == 1 << 16:                           # one piece: np.mean's bits
                assert y.mean == x.mean
    assert [x.as_dict() for x in nis_summary(res[False].forward)] == \
        [x.as_dict() for x in nis_summary(fwd)]           # spilled or not: the same


def test_nees_summary_in_pieces_is_the_median_and_mean_of_nees(drive):
    res, truth = drive
    for r in res.values():
        sol = r.smoothed
        ne = nees(sol, truth)
        for rows in (1, 3, 1000, 1 << 16):
            got = nees_summary(sol, truth, rows=rows)
            assert set(got) == {"pos", "vel"}
            for k in ("pos", "vel"):
                v = ne[k][np.isfinite(ne[k])]
                assert v.size > 1000
                assert got[k][:2] == (v.size, float(np.median(v)))
                assert got[k][2] == pytest.approx(float(np.mean(v)), rel=1e-12)
    no_vel = {k: truth[k] for k in ("time", "lat_deg", "lon_deg", "height_m")}
    assert set(nees_summary(res[True].smoothed, no_vel)) == {"pos"}
    late = {**no_vel, "time": truth["time"] + 1e6}          # no epoch inside the truth
    n, med, mean = nees_summary(res[True].smoothed, late)["pos"]
    assert n == 0 and np.isnan(med) and np.isnan(mean)
