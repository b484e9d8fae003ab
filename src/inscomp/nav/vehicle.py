"""Vehicle models: what the motion of a vehicle adds to GNSS/INS (``--vehicle``).

A :class:`VehicleModel` switches on the constraints and aiding of :mod:`inscomp.nav.fusion`
that follow from the physics of a vehicle, and holds their noise figures:

non-holonomic constraints (NHC)
    A wheeled vehicle that does not skid or jump has zero lateral and vertical velocity at
    its reference point (the middle of the rear axle), in the vehicle frame. The vehicle
    frame is the body frame turned by two mounting angles (pitch and yaw) that the filter
    estimates on-line: the IMU is never assumed aligned with the vehicle. The lever arm
    from the IMU to the reference point is ``FusionConfig.axle_b``.
zero velocity and zero angular rate (ZUPT, ZARU)
    While the stationary detector holds (a GLRT/SHOE statistic of the corrected
    accelerometer and gyro samples over ``detector_window_s``, below the chi-square
    quantile of ``detector_probability``, the noise of one sample from the sensor profile
    and at least the floors given here; and an estimated speed below
    ``zupt_max_speed_m_s``), the velocity is zero and the gyros read the Earth's rate; with
    ``hold_attitude`` the attitude (and so the heading) is held, not integrated.
odometer
    A forward-speed measurement (wheel speed, speed log) with its scale factor as a state
    (``--odometer``); its noise ``odometer_sd_m_s`` and the scale factor's initial
    uncertainty ``odometer_scale_sd``.

:data:`PRESETS` holds the models of ``--vehicle car|agv|ship|pedestrian|none``; each says
what it assumes and when it must not be used (``assumes``, ``not_for``; also in
``docs/navigation.md``).
"""

from __future__ import annotations

from dataclasses import dataclass, fields, replace

import numpy as np

from inscomp.errors import ConfigError

__all__ = ["VehicleModel", "PRESETS", "VEHICLES", "vehicle_model"]


@dataclass(frozen=True, kw_only=True)
class VehicleModel:
    """The constraints and aiding of one kind of vehicle.

    Parameters
    ----------
    name : str
        Preset name.
    nhc : bool
        Non-holonomic constraints on.
    nhc_sd_m_s : (2,) tuple of float
        1-sigma of the lateral and vertical velocity of the reference point [m/s] (> 0):
        what skid, suspension and an uneven road allow.
    nhc_interval_s : float
        Time between NHC updates [s] (> 0).
    mount_sd_deg : float
        Initial 1-sigma of the mounting pitch and yaw [deg] (> 0).
    zupt : bool
        Stationary detector with zero-velocity and zero-angular-rate updates.
    detector_window_s : float
        Window of the detector [s] (> 0).
    detector_probability : float
        The detector's threshold is the chi-square quantile of this probability, in (0, 1).
    detector_floor_accel_m_s2, detector_floor_gyro_deg_s : float
        Smallest per-sample noise the detector assumes [m/s^2, deg/s] (>= 0): the
        vibration of a vehicle at rest (an idling engine, a hand) above the sensor's noise.
    zupt_max_speed_m_s : float
        The detector holds only below this estimated horizontal speed [m/s] (> 0).
    zupt_sd_m_s : float
        1-sigma of the zero velocity [m/s] (> 0).
    zupt_interval_s : float
        Time between ZUPT/ZARU updates [s] (> 0).
    hold_attitude : bool
        Hold the attitude while stationary.
    odometer_sd_m_s : float
        1-sigma of one odometer speed [m/s] (> 0).
    odometer_scale_sd : float
        Initial 1-sigma of the odometer's scale factor error [-] (> 0).
    filter_settings : tuple of (str, value) pairs
        :class:`~inscomp.nav.fusion.FusionConfig` settings the preset brings, applied by
        :func:`~inscomp.nav.chain.navigate` (an explicit setting wins; a ``FusionConfig``
        made by hand takes them as keywords): the constrained presets use the profile's
        own process noise (``noise_scale`` 1, random-walk biases), since the constraints,
        not an inflated model, carry the filter through an outage, and run 21 states
        (the scale factors) unless ``--states`` / ``NavOptions.states`` says otherwise.
    description, assumes, not_for : str
        What the preset is, what it assumes, when it must not be used.

    Raises
    ------
    ConfigError
        If a value is out of its domain.
    """

    name: str = "none"
    nhc: bool = False
    nhc_sd_m_s: tuple = (0.1, 0.1)
    nhc_interval_s: float = 0.1
    mount_sd_deg: float = 3.0
    zupt: bool = False
    detector_window_s: float = 0.5
    detector_probability: float = 0.99
    detector_floor_accel_m_s2: float = 0.0
    detector_floor_gyro_deg_s: float = 0.0
    zupt_max_speed_m_s: float = 0.5
    zupt_sd_m_s: float = 0.02
    zupt_interval_s: float = 0.1
    hold_attitude: bool = True
    odometer_sd_m_s: float = 0.05
    odometer_scale_sd: float = 0.02
    filter_settings: tuple = ()
    description: str = ""
    assumes: str = ""
    not_for: str = ""

    def __post_init__(self):
        sd = tuple(float(x) for x in np.atleast_1d(self.nhc_sd_m_s))
        if len(sd) != 2 or not all(np.isfinite(sd)) or min(sd) <= 0:
            raise ConfigError(f"Expected nhc_sd_m_s as two numbers > 0 [m/s], got "
                              f"{self.nhc_sd_m_s!r}")
        object.__setattr__(self, "nhc_sd_m_s", sd)
        for name in ("nhc_interval_s", "mount_sd_deg", "detector_window_s", "zupt_max_speed_m_s",
                     "zupt_sd_m_s", "zupt_interval_s", "odometer_sd_m_s", "odometer_scale_sd"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and np.isfinite(v) and v > 0):
                raise ConfigError(f"Expected vehicle {name} > 0, got {v!r}")
        for name in ("detector_floor_accel_m_s2", "detector_floor_gyro_deg_s"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and np.isfinite(v) and v >= 0):
                raise ConfigError(f"Expected vehicle {name} >= 0, got {v!r}")
        try:
            pairs = tuple((str(k), v) for k, v in self.filter_settings)
        except (TypeError, ValueError):
            raise ConfigError(f"Expected vehicle filter_settings as (name, value) pairs, got "
                              f"{self.filter_settings!r}") from None
        object.__setattr__(self, "filter_settings", pairs)
        if not 0 < self.detector_probability < 1:
            raise ConfigError(f"Expected vehicle detector_probability in (0, 1), got "
                              f"{self.detector_probability!r}")


#: Filter settings of the constrained presets (measured on ``agv-terminal`` and ``car-urban``,
#: ``docs/navigation.md``): the profile's own white noise and random-walk biases (the
#: defaults of every preset since 2026-12-17, kept here explicitly), the tilt
#: covariance turned with a heading reset, a course sets the heading only below 10 deg/s
#: of turn, re-acquisition by consistency, decimetre/metre floors of float/code fixes, the
#: covariance propagated at 20 Hz (and at every measurement; a land vehicle's dynamics are
#: slow against it: the same outage errors as at 100 Hz, 0.95 against 0.94 m on car-urban),
#: and 21 states (accelerometer and gyro scale factors, as KF-GINS): they lower the mean
#: error of the rows with the wheel speed and the smoother's of every row (60 s outages, mean
#: of the maximum horizontal error: car-urban with the odometer 1.50 -> 0.94 m, NHC + ZUPT
#: alone 7.35 -> 7.49 m; agv-terminal with the odometer 0.74 -> 0.60 m, NHC + ZUPT 10.9 ->
#: 10.9 m; docs/navigation.md section 11): a land vehicle's turns show the gyro scale factor
#: before an outage. An explicit ``--states`` / ``NavOptions(states=...)`` /
#: ``fusion={"states": ...}`` wins. ``ship`` and ``pedestrian`` take none of these settings,
#: so they stay at 15 states: nothing was measured for them (on the handheld walk of
#: docs/navigation.md section 8, without a preset, 21 states cost the forward filter 0.47 m).
VEHICLE_FILTER = (("noise_scale", 1.0), ("bias_model", "random-walk"), ("turn_tilt", True),
                  ("course_max_rate_deg_s", 10.0), ("reacquire_consistent", True),
                  ("sd_float_floor_m", 0.2), ("sd_code_floor_m", 1.0),
                  ("cov_interval_s", 0.05), ("states", 21))

PRESETS = {
    "none": VehicleModel(
        name="none", description="GNSS/INS only (no vehicle constraints)",
        assumes="nothing about the motion", not_for="-"),
    "car": VehicleModel(
        name="car", nhc=True, nhc_sd_m_s=(0.1, 0.1), zupt=True,
        detector_floor_accel_m_s2=0.03, detector_floor_gyro_deg_s=0.1,
        zupt_max_speed_m_s=0.5, zupt_sd_m_s=0.02, odometer_sd_m_s=0.05, odometer_scale_sd=0.02,
        filter_settings=VEHICLE_FILTER, description="road vehicle on wheels",
        assumes=("no lateral or vertical velocity at the rear axle beyond 0.1 m/s (no skid, "
                 "no drift, wheels on the road); still when its IMU is still; a wheel speed is "
                 "the forward speed of the rear axle"),
        not_for=("a car on a ferry, a car train or a trailer (still to its IMU while it "
                 "moves); drifting, skidding or off-road driving; a car that is pushed or "
                 "towed sideways")),
    "agv": VehicleModel(
        name="agv", nhc=True, nhc_sd_m_s=(0.05, 0.05), zupt=True,
        detector_floor_accel_m_s2=0.02, detector_floor_gyro_deg_s=0.1,
        zupt_max_speed_m_s=0.3, zupt_sd_m_s=0.01, odometer_sd_m_s=0.02, odometer_scale_sd=0.01,
        filter_settings=VEHICLE_FILTER, description="automated guided vehicle on flat ground",
        assumes=("wheels that roll without slip on flat, hard ground (lateral and vertical "
                 "velocity below 0.05 m/s at the reference point); still when its IMU is still"),
        not_for=("vehicles with omnidirectional (mecanum) or steered-crab wheels, which move "
                 "sideways; an AGV carried on another machine (a lift, a ship)")),
    "ship": VehicleModel(
        name="ship", odometer_sd_m_s=0.3, odometer_scale_sd=0.05,
        description="ship or boat: no constraints, the speed log as odometer",
        assumes=("a speed log measures the speed through the water along the keel; currents "
                 "of up to about 0.3 m/s are its noise"),
        not_for=("strong tidal streams or rivers (the current is a bias of the log, not "
                 "noise); a ship never stops in a seaway, so ZUPT and NHC are off (leeway, "
                 "sway and heave break them)")),
    "pedestrian": VehicleModel(
        name="pedestrian", zupt=True, detector_window_s=0.5,
        detector_floor_accel_m_s2=0.1, detector_floor_gyro_deg_s=1.0,
        zupt_max_speed_m_s=0.3, zupt_sd_m_s=0.05, hold_attitude=False,
        description="a person carrying the IMU (handheld or body-worn)",
        assumes=("standing still means zero velocity (to 0.05 m/s); no constraint while "
                 "walking (a person side-steps and a hand turns the device)"),
        not_for=("a person in a vehicle, on an escalator or a moving walkway; a foot-mounted "
                 "IMU wants a shorter window and tighter noise (every stance phase)")),
}
VEHICLES = tuple(PRESETS)


def vehicle_model(name: str | VehicleModel = "none", **overrides) -> VehicleModel:
    """A preset by name (``car``, ``agv``, ``ship``, ``pedestrian``, ``none``), with fields
    replaced by ``overrides``.

    Raises
    ------
    ConfigError
        Unknown name or field, or a value out of its domain.
    """
    if isinstance(name, VehicleModel):
        base = name
    elif name in PRESETS:
        base = PRESETS[name]
    else:
        raise ConfigError(f"Expected --vehicle in {'|'.join(VEHICLES)}, got {name!r}")
    known = {f.name for f in fields(VehicleModel)}
    bad = sorted(set(overrides) - known)
    if bad:
        raise ConfigError(f"Expected vehicle settings among {sorted(known)}, got {bad}")
    return replace(base, **overrides) if overrides else base
