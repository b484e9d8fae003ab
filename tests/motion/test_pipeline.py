"""motion(): frames at the vqf edge, the lever arm, the FFT baseline, options and bad input."""

import numpy as np
import pytest

from inscomp.constants import G0
from inscomp.errors import ConfigError, InputError
from inscomp.motion import MotionOptions, motion
from inscomp.motion.orientation import q_vqf_to_nb, vqf_orientation
from inscomp.motion.pipeline import fft_displacement, rpy_from_q
from inscomp.motion.vru import vru_settings
from inscomp.sim import sea


def _tilted(roll_deg, pitch_deg, n=3000):
    r, p = np.deg2rad(roll_deg), np.deg2rad(pitch_deg)
    f = -G0 * np.array([-np.sin(p), np.sin(r) * np.cos(p), np.cos(r) * np.cos(p)])
    return np.tile(f, (n, 1)), np.zeros((n, 3))


@pytest.mark.parametrize("offline", [False, True])
def test_vqf_at_the_frd_ned_edge_reads_a_tilted_sensor(offline):
    f, w = _tilted(12.0, -5.0)
    rpy = rpy_from_q(vqf_orientation(f, w, 0.01, offline=offline))
    np.testing.assert_allclose(np.rad2deg(rpy[-1, :2]), [12.0, -5.0], atol=0.01)   # deg


def test_the_edge_rotations_are_half_turns():
    q = np.array([[np.cos(0.3), np.sin(0.3), 0.0, 0.0]])
    np.testing.assert_allclose(q_vqf_to_nb(q_vqf_to_nb(q)), q, atol=1e-15)


def test_fft_double_integration_of_a_sinusoid():
    dt, n = 0.05, 8192
    t = np.arange(n) * dt
    w = 2 * np.pi * 0.1
    # an exact number of periods in the record: the FFT's own assumption
    w = 2 * np.pi * round(0.1 * n * dt) / (n * dt)
    x = 0.7 * np.sin(w * t)
    a = np.zeros((n, 3))
    a[:, 2] = -0.7 * w * w * np.sin(w * t)
    r, v = fft_displacement(a, dt, f_lo_hz=0.02)
    np.testing.assert_allclose(r[:, 2], x, atol=1e-9)                      # m
    np.testing.assert_allclose(v[:, 2], 0.7 * w * np.cos(w * t), atol=1e-9)  # m/s


def test_lever_arm_gives_the_motion_of_another_point():
    """The IMU 8 m forward, 3 m to starboard and 4 m above the centre of gravity: with the
    lever arm back to it, motion gives the centre's heave, surge and sway (its truth is the
    run of the same sea with the IMU there)."""
    kw = dict(duration_s=300.0, rate_hz=50.0, profile="industrial-mems")
    st = sea.SeaState(hs_m=2.5, tp_s=9.0, direction_deg=240.0)
    arm = (8.0, 3.0, -4.0)
    at_imu = sea.simulate_sea(st, sea.Vessel(imu_lever_arm_m=arm), rng=np.random.default_rng(5),
                              **kw)
    at_cog = sea.simulate_sea(st, sea.Vessel(), rng=np.random.default_rng(5), errors=False, **kw)
    keep = (at_imu.time > 60) & (at_imu.time < at_imu.time[-1] - 60)
    hs = 4.0 * np.std(at_cog.truth["heave_m"])
    for mode in ("realtime", "delayed"):
        c = motion(at_imu.f_b, at_imu.omega_ib_b, 0.02,
                   MotionOptions(mode=mode, lever_arm_m=tuple(-a for a in arm))
                   ).columns(at_imu.time)
        e_cog = np.sqrt(np.mean((c["heave_m"] - at_cog.truth["heave_m"])[keep] ** 2))
        e_imu = np.sqrt(np.mean((c["heave_m"] - at_imu.truth["heave_m"])[keep] ** 2))
        assert e_cog < 0.05 * hs, mode                   # the centre's heave, within 5 % Hs
        assert e_imu > 2 * e_cog, mode                   # and not the IMU's
        if mode == "delayed":      # (realtime surge and sway are far rougher: docs/motion.md)
            e_sway = np.sqrt(np.mean((c["sway_m"] - at_cog.truth["sway_m"])[keep] ** 2))
            assert e_sway < 0.05 * hs


@pytest.mark.parametrize("kw,match", [
    (dict(mode="later"), "--mode"),
    (dict(attitude="madgwick"), "--attitude"),
    (dict(attitude="vqf-smoothed"), "expected --mode delayed"),
    (dict(displacement="fft"), "not causal"),
    (dict(lever_arm_m=(1.0, 2.0)), "--lever-arm-m"),
])
def test_bad_options_name_themselves(kw, match):
    with pytest.raises(ConfigError, match=match):
        MotionOptions(**kw)


def test_bad_samples_are_refused_with_the_sample_index():
    f, w = _tilted(0.0, 0.0, 100)
    f[37, 1] = np.nan
    with pytest.raises(InputError, match="sample 37"):
        motion(f, w, 0.01)
    with pytest.raises(InputError, match=r"shape \(n, 3\)"):
        motion(f[:, :2], w, 0.01)


@pytest.mark.parametrize("mode,att,disp", [("realtime", "vqf", "vru"),
                                           ("delayed", "vqf", "fft"),
                                           ("delayed", "vqf-smoothed", "vru")])
def test_every_method_runs_and_keeps_the_columns(mode, att, disp):
    sim = sea.simulate_sea(sea.SeaState(hs_m=1.0, tp_s=7.0), sea.Buoy(), duration_s=120.0,
                           rate_hz=20.0, profile="industrial-mems", rng=np.random.default_rng(1))
    res = motion(sim.f_b, sim.omega_ib_b, 0.05,
                 MotionOptions(mode=mode, attitude=att, displacement=disp))
    cols = res.columns(sim.time)
    assert list(cols) == ["time", "roll_deg", "pitch_deg", "yaw_deg", "surge_m", "sway_m",
                          "heave_m", "v_surge", "v_sway", "v_heave"]
    keep = sim.time > 60
    assert np.sqrt(np.mean((cols["roll_deg"] - sim.truth["roll_deg"])[keep] ** 2)) < 1.0  # deg


@pytest.mark.parametrize("seed", [1, 2])
def test_the_delayed_heave_holds_to_the_ends_of_the_record(seed):
    """The zero-phase high-pass's edges are blended into the input (``_zero_phase_highpass``):
    the delayed heave over the first 30 s and the last 15 s of an Hs 2 m buoy is within
    0.08 m RMS (0.08-0.21 m at the end before, 0.015 m inside the record), and no worse than
    twice the realtime heave there."""
    sim = sea.simulate_sea(sea.SeaState(hs_m=2.0, tp_s=9.0, direction_deg=300.0), sea.Buoy(),
                           duration_s=600.0, rate_hz=50.0, profile="industrial-mems",
                           rng=np.random.default_rng(seed))
    h = np.asarray(sim.truth["heave_m"])
    rt = motion(sim.f_b, sim.omega_ib_b, 0.02).heave - h
    dl = motion(sim.f_b, sim.omega_ib_b, 0.02, MotionOptions(mode="delayed")).heave - h

    def rms(e):
        return float(np.sqrt(np.mean(e ** 2)))

    for part in (slice(0, 1500), slice(-750, None)):                    # 30 s, 15 s
        assert rms(dl[part]) < 0.08                                      # m
    assert rms(dl[-750:]) < 2.0 * rms(rt[-750:]) + 0.01                  # m
    assert rms(dl[3000:-3000]) < 0.02                                    # m: inside


@pytest.mark.parametrize("mode", ["realtime", "delayed"])
def test_vqf_attitude_turns_the_vrus_displacement_into_its_own_north(mode):
    """With ``attitude="vqf"`` and a magnetometer the displacement is still the VRU's, but in
    vqf's level frame (magnetic north): surge and sway are the VRU's own (to rounding), and
    north/east are the truth's. Before, the VRU-frame displacement was taken as vqf-frame:
    on this buoy, heading 60 deg, surge and sway erred by about 0.3 m RMS."""
    sim = sea.simulate_sea(sea.SeaState(hs_m=2.0, tp_s=9.0, direction_deg=250.0),
                           sea.Buoy(heading_deg=60.0), duration_s=400.0, rate_hz=10.0,
                           profile="industrial-mems", rng=np.random.default_rng(3),
                           magnetometer=True)
    vru = motion(sim.f_b, sim.omega_ib_b, 0.1, MotionOptions(mode=mode))
    vqf = motion(sim.f_b, sim.omega_ib_b, 0.1, MotionOptions(mode=mode, attitude="vqf"),
                 mag_b=sim.mag_b)
    # delayed, the zero-phase high-pass runs after the turn, whose angle drifts slowly
    tol = 1e-9 if mode == "realtime" else 1e-3                             # m
    np.testing.assert_allclose(vqf.surge, vru.surge, atol=tol)
    np.testing.assert_allclose(vqf.sway, vru.sway, atol=tol)
    np.testing.assert_array_equal(vqf.heave, vru.heave)                    # m
    keep = (sim.time > 120) & (sim.time < sim.time[-1] - 60)
    yaw = np.deg2rad(np.asarray(sim.truth["yaw_deg"]))
    s, w = np.asarray(sim.truth["surge_m"]), np.asarray(sim.truth["sway_m"])
    north, east = s * np.cos(yaw) - w * np.sin(yaw), s * np.sin(yaw) + w * np.cos(yaw)
    spread = np.sqrt(np.mean(north[keep] ** 2 + east[keep] ** 2))
    err = np.sqrt(np.mean((vqf.r_n[keep, 0] - north[keep]) ** 2
                          + (vqf.r_n[keep, 1] - east[keep]) ** 2))
    assert err < 0.35 * spread                  # [m] (the VRU's surge/sway error; ~1.2 before)


@pytest.mark.parametrize("profile,limit", [("industrial-mems", 0.3), ("consumer-mems", 0.6)])
def test_the_vrus_heading_from_a_magnetometer(profile, limit):
    """With a magnetometer the VRU's heading is magnetic north's (``mag_heading``: its
    gyro heading's offset and drift tracked through the level field): a buoy heading 60 deg,
    after 200 s, within ``limit`` deg RMS in both modes (measured 0.11 / 0.08 deg industrial,
    0.20 / 0.18 consumer, mean of 4 seeds; vqf's 2.5 / 0.9 and 3.6 / 3.3 on the same
    records, docs/motion.md); roll and pitch are the VRU's own."""
    sim = sea.simulate_sea(sea.SeaState(hs_m=2.0, tp_s=9.0, direction_deg=250.0),
                           sea.Buoy(heading_deg=60.0), duration_s=800.0, rate_hz=10.0,
                           profile=profile, rng=np.random.default_rng(1), magnetometer=True)
    keep = sim.time > 200
    for mode in ("realtime", "delayed"):
        opts = MotionOptions(mode=mode, settings=vru_settings(profile))
        gyro = motion(sim.f_b, sim.omega_ib_b, 0.1, opts)
        mag = motion(sim.f_b, sim.omega_ib_b, 0.1, opts, mag_b=sim.mag_b)
        err = (np.rad2deg(mag.rpy[:, 2]) - sim.truth["yaw_deg"] + 180.0) % 360.0 - 180.0
        assert np.sqrt(np.mean(err[keep] ** 2)) < limit, mode                  # deg
        np.testing.assert_allclose(mag.rpy[:, :2], gyro.rpy[:, :2], atol=1e-12)  # rad
        np.testing.assert_array_equal(mag.heave, gyro.heave)                     # m


def test_a_bad_or_dead_magnetometer_is_refused():
    """``mag_b`` of the wrong shape or not finite is refused naming the sample (the kernel
    would read past its end, a NaN would stick in the heading filter); a field that is zero
    (or vertical) throughout gives no heading and is refused; zero samples among good ones
    are skipped (the heading goes on with its drift)."""
    from inscomp.motion.online import MotionProcessor

    sim = sea.simulate_sea(sea.SeaState(hs_m=1.0, tp_s=7.0), sea.Buoy(heading_deg=60.0),
                           duration_s=300.0, rate_hz=10.0, profile="industrial-mems",
                           rng=np.random.default_rng(2), magnetometer=True)
    f, w, m = sim.f_b, sim.omega_ib_b, sim.mag_b
    for mode in ("realtime", "delayed"):
        opts = MotionOptions(mode=mode)
        with pytest.raises(InputError, match=r"shape \(3000, 3\)"):
            motion(f, w, 0.1, opts, mag_b=m[:10])
        with pytest.raises(InputError, match=r"shape \(3000, 3\)"):
            motion(f, w, 0.1, opts, mag_b=m[:, :2])
        bad = m.copy()
        bad[100, 1] = np.nan
        with pytest.raises(InputError, match="sample 100"):
            motion(f, w, 0.1, opts, mag_b=bad)
        with pytest.raises(InputError, match="horizontal field"):
            motion(f, w, 0.1, opts, mag_b=np.zeros_like(m))
        vertical = np.zeros_like(m)
        vertical[:, 2] = 40.0                          # the body level, the field straight down
        with pytest.raises(InputError, match="horizontal field"):
            motion(np.tile([0.0, 0.0, -G0], (3000, 1)), np.zeros_like(w), 0.1, opts,
                   mag_b=vertical)
        gaps = m.copy()
        gaps[1000:1100] = 0.0                                       # 10 s of a dead sensor
        yaw = motion(f, w, 0.1, opts, mag_b=gaps).rpy[:, 2]
        err = (np.rad2deg(yaw) - sim.truth["yaw_deg"] + 180.0) % 360.0 - 180.0
        assert np.all(np.isfinite(yaw))
        assert np.sqrt(np.mean(err[1000:1100] ** 2)) < 1.0, mode                   # deg
    proc = MotionProcessor(0.1)
    with pytest.raises(InputError, match="sample 7"):
        bad = m[:50].copy()
        bad[7, 0] = np.inf
        proc.push(f[:50], w[:50], mag_b=bad)
    proc = MotionProcessor(0.1)
    for a in range(0, 3000, 700):
        proc.push(f[a:a + 700], w[a:a + 700], mag_b=np.zeros((len(f[a:a + 700]), 3)))
    with pytest.raises(InputError, match="horizontal field"):
        proc.check_mag()
