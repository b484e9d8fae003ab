"""Quality control per window (inscomp.waves.quality): clean simulated seas pass every test;
a step, a spike, a flat line, a tiled seam (of a heave, of a raw 6-DOF log through motion), a
sea that changes within its window and a sea under the noise floor are flagged in exactly the
windows they fall in; the flume's regular waves pass.

The records are sim.sea's buoy (256 components to keep the file fast; the accuracy tests use
1024), 10 Hz, windows of 20 min: a fault placed at t = 1800 s is in window 1 of 0, 1, 2.
"""

import numpy as np
import pytest

from inscomp.waves import WaveOptions, concatenate, sea_state
from inscomp.waves.quality import (
    QC_FAIL,
    QC_NOT_EVALUATED,
    QC_PASS,
    QC_SUSPECT,
    QC_TESTS,
    aggregate,
)

FS = 10.0                                   # [Hz]

CLEAN = [  # Hs [m], Tp [s], gamma, seed, profile: the corners of Hs 0.3-5 m, Tp 4-16 s, gamma 1-7
    (0.3, 4.0, 1.0, 1, "consumer-mems"),
    (0.3, 16.0, 3.3, 2, "industrial-mems"),
    (1.0, 6.0, 7.0, 3, "consumer-mems"),
    (5.0, 16.0, 7.0, 6, "industrial-mems"),
    (5.0, 9.0, 2.0, 7, "consumer-mems"),     # a steep sea: 2 pi Hm0 / (g Tm02^2) = 0.07
]


def _record(buoy_record, **kw):
    args = dict(hs=2.0, tp=10.0, gamma=3.3, seed=4, profile="industrial-mems",
                duration_s=3600.0, n_components=256)
    args.update(kw)
    return buoy_record(**args)


def _flagged(r):
    """Window indices flagged suspect or fail."""
    return list(np.flatnonzero(r.qc_flag >= QC_SUSPECT))


@pytest.mark.parametrize("hs,tp,gamma,seed,profile", CLEAN)
def test_clean_seas_pass_every_test(buoy_record, hs, tp, gamma, seed, profile):
    rec = buoy_record(hs=hs, tp=tp, gamma=gamma, seed=seed, profile=profile, n_components=256)
    acc = sea_state(rec["time"], rec["a_up"], quantity="acceleration", horizontal=rec["a_ne"])
    heave = sea_state(rec["time"], rec["truth"]["heave_m"])
    for r in (acc, heave):
        assert r.n_windows == 2
        assert list(r.qc_flag) == [QC_PASS, QC_PASS]
        for k in QC_TESTS:
            assert list(r.qc_flags[k]) == [QC_PASS, QC_PASS], (k, r.qc_values[k])
        assert r.qc_tests == [[], []]
        assert list(r.columns()["qc_tests"]) == ["", ""]


def test_a_step_in_the_heave_fails_its_window_only(buoy_record):
    rec = _record(buoy_record)
    t, h = rec["time"], rec["truth"]["heave_m"].copy()
    h[int(1800 * FS):] += 0.5                                 # [m], a quarter of Hs
    r = sea_state(t, h)
    assert list(r.qc_flag) == [QC_PASS, QC_FAIL, QC_PASS]
    assert r.qc_tests[1][:2] == ["spike", "mean_shift"]


def test_a_slow_shift_fails_by_the_block_means(buoy_record):
    """A 1 m shift over 60 s (no jump a spike test would see): mean_shift."""
    rec = _record(buoy_record)
    t, h = rec["time"], rec["truth"]["heave_m"]
    r = sea_state(t, h + np.interp(t, [1800.0, 1860.0], [0.0, 1.0]))
    assert _flagged(r) == [1, 2] or _flagged(r) == [1]
    assert r.qc_flags["mean_shift"][1] == QC_FAIL
    assert r.qc_flags["spike"][1] == QC_PASS
    assert r.qc_flag[0] == QC_PASS


@pytest.mark.parametrize("window,size,quantity", [(2, 1.0, "displacement"),
                                                  (0, 20.0, "acceleration")])
def test_a_spike_fails_its_window_only(buoy_record, window, size, quantity):
    """One sample off by 1 m (heave, Hs 2 m) or 20 m/s^2 (a knock on the accelerometer)."""
    rec = _record(buoy_record)
    x = (rec["truth"]["heave_m"] if quantity == "displacement" else rec["a_up"]).copy()
    x[int((window * 1200.0 + 500.0) * FS)] += size
    r = sea_state(rec["time"], x, quantity=quantity)
    assert _flagged(r) == [window]
    assert r.qc_flag[window] == QC_FAIL and r.qc_tests[window] == ["spike"]


def test_a_flat_line_is_flagged(buoy_record):
    """The sensor stuck for 30 s in window 1, dead (zeros) for all of window 2."""
    rec = _record(buoy_record)
    h = rec["truth"]["heave_m"].copy()
    i = int(1800 * FS)
    h[i:i + int(30 * FS)] = h[i]
    h[int(2400 * FS):] = 0.0
    r = sea_state(rec["time"], h)
    assert list(r.qc_flag) == [QC_PASS, QC_FAIL, QC_FAIL]
    assert r.qc_flags["flat_line"][1] == QC_FAIL and r.qc_flags["flat_line"][2] == QC_FAIL
    assert r.qc_values["flat_line"][1] == pytest.approx(29.9, abs=0.2)           # [s]
    # a dead window: the tests that need a sea are not evaluated, the flag is still fail
    assert r.qc_flags["steepness"][2] == QC_NOT_EVALUATED
    assert r.qc_flags["peak_at_edge"][2] == QC_NOT_EVALUATED


def test_a_short_hold_is_suspect(buoy_record):
    """Held 3 s at a crest: the flat line alone is suspect (the jump where the hold lets go
    fails the spike test)."""
    rec = _record(buoy_record)
    h = rec["truth"]["heave_m"].copy()
    a, b = int(1700 * FS), int(1900 * FS)
    i = a + int(np.argmax(h[a:b]))
    h[i:i + int(3 * FS)] = h[i]
    r = sea_state(rec["time"], h)
    assert _flagged(r) == [1]
    assert r.qc_flags["flat_line"][1] == QC_SUSPECT
    assert r.qc_values["flat_line"][1] == pytest.approx(2.9, abs=0.05)           # [s]


def test_tiled_seams_fail_the_windows_they_fall_in(buoy_record):
    """A record tiled like the old bench_waves: the first 1500 s repeated, seams at 1500 s
    (window 1) and 3000 s (window 2), where the heave jumps by what the record's end and
    start differ (here 0.2-0.3 m: suspect or fail); repeated whole windows (seams between
    windows) leave every window's own samples a clean record, and pass."""
    rec = _record(buoy_record)
    t, h = rec["time"], rec["truth"]["heave_m"]
    n = int(1500 * FS)
    r = sea_state(t, np.tile(h[:n], 3)[:t.size])
    assert _flagged(r) == [1, 2] and r.qc_flag[0] == QC_PASS
    assert all("spike" in r.qc_tests[k] for k in (1, 2))
    n = int(1200 * FS)
    whole = sea_state(t, np.tile(h[:n], 3)[:t.size])
    assert list(whole.qc_flag) == [QC_PASS] * 3


def test_a_six_dof_seam_through_motion():
    """The raw IMU of a buoy tiled (1500 s, three times: seams at 1500 s and 3000 s), through
    inscomp motion. The VRU sees both seams (its fault guards, within 10 s) and recovers: the
    delayed heave has Hm0 within 8 % of the truth's in every window (+6.4 % at worst here;
    the seams used to kick it, Hm0 +20 % and +120 %), and QC flags the windows with a seam
    (spike: the seam's own jump); the realtime heave is off for a minute or two after each
    seam (Hm0 +61 % here), and QC fails those windows."""
    from inscomp.motion import MotionOptions, motion
    from inscomp.sim import sea

    st = sea.SeaState(hs_m=2.0, tp_s=10.0, gamma=3.3, direction_deg=250.0, n_components=256)
    sim = sea.simulate_sea(st, sea.Buoy(), duration_s=1500.0, rate_hz=FS,
                           profile="industrial-mems", rng=np.random.default_rng(2))
    f_b, w_b = np.tile(sim.f_b, (3, 1)), np.tile(sim.omega_ib_b, (3, 1))
    t = (np.arange(f_b.shape[0]) + 1) / FS
    truth = sea_state(t, np.tile(sim.truth["heave_m"], 3)).hm0_m
    mo = motion(f_b, w_b, 1.0 / FS, MotionOptions(mode="delayed"))
    assert mo.faults == 2 and 1500.0 <= mo.first_fault / FS <= 1510.0      # s
    r = sea_state(t, mo.heave, horizontal=np.column_stack([mo.surge, mo.sway]),
                  direction_reference="vessel")
    assert r.qc_flag[0] == QC_PASS and _flagged(r) == [1, 2]
    np.testing.assert_allclose(r.hm0_m, truth, rtol=0.08)                 # m: 1.5-6.4 %
    rt = sea_state(t, motion(f_b, w_b, 1.0 / FS).heave)
    assert rt.qc_flag[0] == QC_PASS and _flagged(rt) == [1, 2]


def test_a_sea_that_changes_within_its_window_is_suspect(buoy_record):
    """Heights falling smoothly to 40 % over 10 minutes inside window 1: stationarity."""
    rec = _record(buoy_record)
    t = rec["time"]
    g = np.interp(t, [1200.0, 1500.0, 2100.0, 2400.0], [1.0, 1.0, 0.4, 0.4])
    r = sea_state(t, rec["truth"]["heave_m"] * g)
    assert _flagged(r) == [1]
    assert r.qc_tests[1] == ["stationarity"] and r.qc_flag[1] == QC_SUSPECT


def test_a_sea_under_the_noise_floor_is_suspect(buoy_record):
    """A 1 cm swell of 16 s on a consumer-MEMS accelerometer: the noise Hm0 is most of Hm0
    and the peak sits on the cut-off (docs/waves.md: no meaning below about 2 cm at 16 s)."""
    rec = buoy_record(hs=0.01, tp=16.0, gamma=3.3, seed=102, profile="consumer-mems",
                      n_components=256)
    r = sea_state(rec["time"], rec["a_up"], quantity="acceleration")
    assert _flagged(r) == [0, 1]
    assert all("noise" in tests for tests in r.qc_tests)
    assert np.all(r.qc_values["noise"] >= 0.25)


def test_steepness_beyond_any_sea_state_fails(buoy_record):
    """Hs 5 m at Tp 4 s (2 pi Hm0 / (g Tm02^2) = 0.3, twice Miche's limit for one wave)."""
    rec = buoy_record(hs=5.0, tp=4.0, gamma=3.3, seed=9, profile="industrial-mems",
                      n_components=256, duration_s=1200.0)
    r = sea_state(rec["time"], rec["truth"]["heave_m"])
    assert r.qc_flags["steepness"][0] == QC_FAIL
    assert r.qc_values["steepness"][0] == pytest.approx(0.3, rel=0.1)


def test_the_worst_flag_wins_and_not_evaluated_only_when_nothing_was():
    flags = {"a": np.array([1, 2, 3, 2, 1]), "b": np.array([2, 2, 4, 3, 1])}
    assert list(aggregate(flags)) == [1, 2, 4, 3, 1]


def test_parts_keep_their_flags_in_time_order(buoy_record):
    rec = _record(buoy_record)
    t, h = rec["time"], rec["truth"]["heave_m"].copy()
    h[int(500 * FS)] += 1.0                                   # a spike in the first part
    n = int(1800 * FS)
    a, b = sea_state(t[:n], h[:n]), sea_state(t[n:], h[n:])
    both = concatenate([b, a])
    assert list(both.qc_flag) == [QC_FAIL, QC_PASS]
    assert both.qc_tests == [["spike"], []]
    np.testing.assert_array_equal(both.qc_values["spike"],
                                  np.r_[a.qc_values["spike"], b.qc_values["spike"]])


@pytest.mark.parametrize("name", ["4021_1", "4061_1"])
def test_flume_records_pass(shared_data, name):
    """The NTNU flume's regular waves (as tests/waves/test_flume.py reads them) pass QC."""
    from inscomp.io import read_table

    path = shared_data / "flume" / f"{name}.csv"
    if not path.exists():
        pytest.skip(f"{path} absent")
    cols = ["Time [s]", "ACC_Heave_SB [m/s2]", "ACC_HEAVE_PS [m/s2]"]
    df = read_table(path, columns=cols)
    t = df[cols[0]].to_numpy()
    a = 0.5 * (df[cols[1]].to_numpy() + df[cols[2]].to_numpy())
    keep = t >= 30.0
    r = sea_state(t[keep], a[keep], quantity="acceleration",
                  options=WaveOptions(window_s=22.0, band_hz=(0.3, 3.0)))
    assert list(r.qc_flag) == [QC_PASS], r.qc_tests
