"""Vehicle constraints and aiding (``--vehicle``, ``--odometer``) on simulated drives with
truth: each of NHC, ZUPT and the odometer cuts the error of a GNSS outage, seeded Monte
Carlo, the constraints' NIS near their chi-square median."""

import numpy as np
import pytest

from inscomp.errors import ConfigError
from inscomp.nav import chain as nv
from inscomp.nav import earth
from inscomp.nav.consistency import nis_summary
from inscomp.nav.odometer import Odometer
from inscomp.nav.vehicle import PRESETS, VehicleModel, vehicle_model
from inscomp.records import GnssRecord, ImuRecord
from inscomp.sim import navsim

# a short drive of car-urban: parked, a straight, a right turn, a straight, a stop
_DRIVE = """
[gnss]
outages_s = []
[[route]]
kind = "wait"
duration_s = 25.0
[[route]]
kind = "speed"
duration_s = 6.0
to_m_s = 10.0
[[route]]
kind = "straight"
duration_s = 25.0
[[route]]
kind = "turn"
duration_s = 8.0
angle_deg = 90.0
[[route]]
kind = "straight"
duration_s = 30.0
[[route]]
kind = "stop"
duration_s = 6.0
[[route]]
kind = "wait"
duration_s = 30.0
[[route]]
kind = "speed"
duration_s = 6.0
to_m_s = 8.0
[[route]]
kind = "straight"
duration_s = 10.0
"""
MOVING = (60.0, 94.0)     # s: an outage while driving (after the turn)
STOPPED = (100.0, 130.0)  # s: an outage while parked (engine on)


@pytest.fixture(scope="module")
def drives(tmp_path_factory):
    cfg = tmp_path_factory.mktemp("veh") / "drive.toml"
    cfg.write_text(_DRIVE)
    return [navsim.simulate("car-urban", seed=s, config=cfg) for s in (0, 1, 2)]


def _max_error(sim, window, *, vehicle="none", odometer=False, **fusion):
    rec = ImuRecord(time=sim.imu.time, f_b=sim.imu.f_b, omega_ib_b=sim.imu.omega_ib_b)
    g = sim.gnss
    gr = GnssRecord(time=g.time, lat=g.lat, lon=g.lon, height=g.height, v_n=g.v_n,
                    sd_pos=g.sd_pos, sd_vel=g.sd_vel)
    odo = (Odometer(time=sim.odometer.time, speed_m_s=sim.odometer.speed_m_s)
           if odometer else None)
    if isinstance(vehicle, VehicleModel):
        fusion["vehicle"] = vehicle
        vehicle = vehicle.name
    res = nv.navigate(rec, gr, nv.NavOptions(profile=sim.profile, outages=(window,),
                                             lever_arm_m=tuple(sim.lever_arm_b),
                                             axle_m=tuple(sim.axle_b), vehicle=vehicle,
                                             fusion=fusion), odometer=odo)
    f, tr = res.forward, sim.truth
    k = np.clip(np.searchsorted(tr.time, f.time - 1e-9), 0, tr.time.size - 1)
    e = earth.dlla_to_ned(f.lat - tr.lat[k], f.lon - tr.lon[k], f.height - tr.height[k],
                          tr.lat[k], tr.height[k])
    m = (f.time - res.t0 >= window[0]) & (f.time - res.t0 < window[1])
    return float(np.max(np.hypot(e[m, 0], e[m, 1]))), res


def test_nhc_cuts_the_error_of_an_outage_while_driving(drives):
    none = [_max_error(s, MOVING)[0] for s in drives]
    car = []
    for s in drives:
        err, res = _max_error(s, MOVING, vehicle=vehicle_model("car", zupt=False))
        car.append(err)
        rows = {r.kind: r for r in nis_summary(res.forward)}
        assert rows["NHC"].n > 500
        # the simulated car never skids: its NHC NIS lies below the chi2(2) median 1.39 (the
        # 0.1 m/s of the preset is for real roads), never above
        assert rows["NHC"].median < 1.39
    # measured: none 314 / 108 / 127 m (the heading is barely observable before the turn),
    # NHC with the preset's 21 states 7.7 / 12.7 / 2.0 m (15 states: 3.3 / 17.3 / 9.5 m);
    # NHC NIS median 0.01-0.02
    assert np.mean(car) < 0.2 * np.mean(none)  # m


def test_odometer_cuts_the_error_further(drives):
    car = [_max_error(s, MOVING, vehicle="car")[0] for s in drives]
    odo = [_max_error(s, MOVING, vehicle="car", odometer=True)[0] for s in drives]
    # measured (the preset's 21 states): car 17.1 / 12.7 / 1.25 m, with the wheel speed
    # 0.69 / 1.26 / 0.67 m (15 states: 13.4 / 17.5 / 10.2 m and 0.05 / 0.61 / 1.44 m; one
    # turn 25 s before the outage shows little of the scale factors on this short drive)
    assert np.mean(odo) < 0.2 * np.mean(car)  # m
    assert np.max(odo) < 2.5  # m


def test_zupt_holds_a_parked_car(drives):
    without = [_max_error(s, STOPPED, vehicle=vehicle_model("car", zupt=False))[0]
               for s in drives]
    zupt = [_max_error(s, STOPPED, vehicle="car")[0] for s in drives]
    # measured (21 states): NHC alone 1.72 / 2.47 / 1.83 m, with ZUPT 0.09 / 0.07 / 0.12 m,
    # 30 s parked (15 states: 1.08 / 1.82 / 1.83 m and 0.09 / 0.09 / 0.14 m)
    assert np.max(zupt) < 0.3  # m
    assert np.mean(zupt) < 0.3 * np.mean(without)  # m


def test_presets_say_what_they_assume_and_when_not_to_use_them():
    for name, model in PRESETS.items():
        assert model.name == name
        assert model.assumes and model.not_for
    assert "ferry" in PRESETS["car"].not_for
    assert PRESETS["ship"].zupt is False and PRESETS["ship"].nhc is False
    with pytest.raises(ConfigError, match="Expected --vehicle in"):
        vehicle_model("bicycle")
    with pytest.raises(ConfigError, match="Expected vehicle settings among"):
        vehicle_model("car", nhc_sdd=0.1)
    with pytest.raises(ConfigError, match="Expected vehicle zupt_sd_m_s > 0"):
        vehicle_model("car", zupt_sd_m_s=0.0)


def test_constrained_presets_bring_21_states_unless_told_otherwise(drives):
    sim = drives[0]
    rec, gr = _records(sim)

    def run(**kw):
        return nv.navigate(rec, gr, nv.NavOptions(profile=sim.profile,
                                                  lever_arm_m=tuple(sim.lever_arm_b),
                                                  axle_m=tuple(sim.axle_b), **kw))

    car = run(vehicle="car")   # the preset's default: scale factors (+2 mounting states)
    assert car.forward.layout.sa >= 0 and car.forward.layout.ns == 23
    assert car.settings["fusion"]["states"] == 21 and car.settings["states"] == 23
    for kw in ({"states": 15}, {"fusion": {"states": 15}},
               {"states": 21, "fusion": {"states": 15}}):
        told = run(vehicle="car", **kw)   # an explicit number wins (fusion= over states=)
        assert told.forward.layout.sa < 0 and told.forward.layout.ns == 17, kw
        assert told.settings["fusion"]["states"] == 15
    none = run()
    assert none.forward.layout.sa < 0 and none.forward.layout.ns == 15
    assert none.settings["fusion"]["states"] == 15 and none.settings["states"] == 15
    fifteen = run(states=15)   # --vehicle none: the default is 15 states, bit for bit
    np.testing.assert_array_equal(none.forward.lat, fifteen.forward.lat)
    np.testing.assert_array_equal(none.forward.rpy, fifteen.forward.rpy)
    assert dict(PRESETS["agv"].filter_settings)["states"] == 21
    for name in ("none", "ship", "pedestrian"):
        assert "states" not in dict(PRESETS[name].filter_settings), name
    with pytest.raises(ConfigError, match="Expected --states 15 or 21"):
        nv.NavOptions(states=18)


def _records(sim, time_shift_s=0.0):
    rec = ImuRecord(time=sim.imu.time + time_shift_s, f_b=sim.imu.f_b,
                    omega_ib_b=sim.imu.omega_ib_b)
    g = sim.gnss
    gr = GnssRecord(time=g.time, lat=g.lat, lon=g.lon, height=g.height, v_n=g.v_n,
                    sd_pos=g.sd_pos, sd_vel=g.sd_vel)
    return rec, gr


def test_time_offset_state_finds_a_late_imu(drives):
    sim = drives[0]
    rec, gr = _records(sim, time_shift_s=0.08)  # s: IMU stamps 80 ms late
    opts = nv.NavOptions(profile=sim.profile, lever_arm_m=tuple(sim.lever_arm_b),
                         time_offset_state=True)
    res = nv.navigate(rec, gr, opts)
    est = res.forward.time_offset[-1]
    # measured: -0.081 s (the offset is added to the IMU stamps)
    assert abs(est - -0.08) < 0.02  # s
    assert any("time offset" in n for n in res.notes)


def test_dual_antenna_heading_sets_and_holds_the_heading(drives):
    sim = drives[1]
    rec, gr = _records(sim)
    rng = np.random.default_rng(5)
    yaw = np.interp(gr.time, sim.truth.time, np.unwrap(sim.truth.rpy[:, 2]))
    heading = yaw + rng.normal(0.0, np.deg2rad(0.5), yaw.size)  # rad, 0.5 deg noise
    res = nv.navigate(rec, gr, nv.NavOptions(profile=sim.profile,
                                             lever_arm_m=tuple(sim.lever_arm_b)),
                      gnss_heading=heading)
    f = res.forward
    rows = {r.kind: r for r in nis_summary(f)}
    assert rows["GNSS heading"].n > 0.9 * gr.m
    # measured: median 0.45 (chi2(1): 0.45, band of 291 draws 0.34-0.59)
    assert rows["GNSS heading"].in_band
    k = np.clip(np.searchsorted(sim.truth.time, f.time - 1e-9), 0, sim.truth.time.size - 1)
    dyaw = np.angle(np.exp(1j * (f.rpy[:, 2] - sim.truth.rpy[k, 2])))
    # the heading is known from the first epoch, before the car moves (no course needed);
    # measured: 0.20 deg at most after 5 s; without the heading 72 deg before the car moves
    assert np.max(np.abs(np.rad2deg(dyaw[f.time - res.t0 > 5.0]))) < 0.5  # deg
