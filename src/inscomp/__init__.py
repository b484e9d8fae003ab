"""inscomp -- low-cost inertial navigation: filtered acceleration, drift-compensated velocity
and position, attitude and GNSS/INS from IMU logs.

Conventions (every module refers to this page)
==============================================

Units
    SI inside, radians for angles: seconds, metres, m/s, m/s^2, rad/s. Degrees and g appear
    only at the edges and then in the name (``lat_deg``, ``accel_unit="g"``,
    ``roll_deg``). Standard gravity ``G0`` (:mod:`inscomp.constants`) converts g.
Frames
    ``n`` local-level North-East-Down (NED); ``b`` body Forward-Right-Down (FRD);
    ``e`` Earth-centred Earth-fixed (ECEF, WGS84); ``i`` inertial. Names carry their frame:
    ``f_b`` specific force in b, ``v_n`` velocity in n, ``omega_ib_b`` angular rate of b
    relative to i expressed in b, ``C_nb`` the direction-cosine matrix mapping b to n
    (``v_n = C_nb @ v_b``).
Specific force
    What an accelerometer measures: ``f = a - g``. A level sensor at rest reads
    ``f_b = [0, 0, -g]`` (z points down, the reaction to gravity points up).
Attitude
    Euler angles roll, pitch, yaw applied in the z-y-x order (yaw first), aerospace
    convention; quaternions scalar first ``[w, x, y, z]``.
Time
    ``time`` [s] is float64, strictly increasing; on axis 0 of every array. Arrays are
    ``(n, 3)`` (components last), ``(n, 3, 3)`` for matrices. GNSS times are GPS seconds.
Thesis pipeline
    The thesis pipeline (:mod:`inscomp.pipeline`) treats each accelerometer axis on its own
    and assumes the sensor does not rotate: gravity, where an axis sees it, is a constant
    part of the calibrated bias. Positions from the periodic methods are relative to the
    mean position of the oscillation; from the other methods, relative to the first sample.

Layout: read (:mod:`inscomp.io`, :mod:`inscomp.gnss`, :mod:`inscomp.rtklib`,
:mod:`inscomp.nmea`, :mod:`inscomp.ubx`, :mod:`inscomp.rosbag`, raw counts through
:mod:`inscomp.sensors` and :mod:`inscomp.adc`) -> validate (:mod:`inscomp.validate`,
:mod:`inscomp.inspection`) -> calibrate (:mod:`inscomp.calibration`) -> filter
(:mod:`inscomp.kalman`) -> integrate (:mod:`inscomp.integrate`) -> compensate
(:mod:`inscomp.compensate`, :mod:`inscomp.harmonic`, with :mod:`inscomp.spectrum`) ->
navigate (:mod:`inscomp.earth`, :mod:`inscomp.strapdown`, :mod:`inscomp.align`,
:mod:`inscomp.fusion`) -> report (:mod:`inscomp.report`). :func:`inscomp.pipeline.process`,
:class:`inscomp.online.OnlineProcessor` (chunk by chunk, for ``stream``) and
:func:`inscomp.navigate.navigate` chain them; simulators in :mod:`inscomp.simulate` and
:mod:`inscomp.navsim`. Hot loops live in ``inscomp._kernels``.
"""

from __future__ import annotations

import importlib

__version__ = "0.2.0"

_EXPORTS = {
    "ImuRecord": "records",
    "InscompError": "errors",
    "InputError": "errors",
    "ConfigError": "errors",
    "read_imu": "io",
    "read_table": "io",
    "write_table": "io",
    "validate_record": "validate",
    "KalmanModel": "thesis.kalman",
    "kalman_filter": "thesis.kalman",
    "kalman_smooth": "thesis.kalman",
    "steady_state_gain": "thesis.kalman",
    "cumulative": "thesis.integrate",
    "Calibration": "thesis.calibration",
    "calibrate": "thesis.calibration",
    "dominant_frequency": "thesis.spectrum",
    "ThesisGains": "thesis.compensate",
    "thesis_periodic": "thesis.compensate",
    "HarmonicModel": "thesis.harmonic",
    "harmonic_periodic": "thesis.harmonic",
    "process": "thesis.pipeline",
    "ProcessOptions": "thesis.pipeline",
    "OnlineProcessor": "thesis.online",
    "process_online": "thesis.online",
    "load_imu": "validate",
    "read_gnss": "io",
    "GnssRecord": "records",
    "read_nmea": "io",
    "read_ubx": "io",
    "read_bag_imu": "io",
    "read_bag_navsatfix": "io",
    "inspect_file": "validate",
    "load_profile": "sensors.profiles",
    "SensorProfile": "sensors.profiles",
    "mechanize": "nav.strapdown",
    "static_alignment": "nav.align",
    "fuse": "nav.fusion",
    "smooth": "nav.fusion",
    "NavOptions": "nav.chain",
}

__all__ = sorted(_EXPORTS) + ["__version__"]


def __getattr__(name):
    # imported lazily so that ``import inscomp`` (and ``inscomp --help``) stays fast
    if name in _EXPORTS:
        module = importlib.import_module(f".{_EXPORTS[name]}", __name__)
        value = getattr(module, name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'inscomp' has no attribute {name!r}")


def __dir__():
    return __all__
