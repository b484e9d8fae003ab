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
    The thesis pipeline (:mod:`inscomp.thesis`) treats each accelerometer axis on its own
    and assumes the sensor does not rotate: gravity, where an axis sees it, is a constant
    part of the calibrated bias. Positions from the periodic methods are relative to the
    mean position of the oscillation; from the other methods, relative to the first sample.

Layout (``docs/architecture.md``): the base floor -- :mod:`inscomp.constants` (g, WGS84),
:mod:`inscomp.units`, :mod:`inscomp.timescales`, :mod:`inscomp.records` (the record types),
:mod:`inscomp.errors`, :mod:`inscomp.outputs` (how anything is written) -- then read
(:mod:`inscomp.io`, with sensor models from :mod:`inscomp.sensors`) -> validate
(:mod:`inscomp.validate`) -> the thesis pipeline (:mod:`inscomp.thesis`) or navigation
(:mod:`inscomp.nav`) -> simulators (:mod:`inscomp.sim`) -> reports (:mod:`inscomp.report`)
-> the command line (:mod:`inscomp.cli`). Each stage imports only from the stages below it;
hot loops live in ``inscomp._kernels``. The names below are importable from ``inscomp``
itself; each stage package re-exports its own.
"""

from __future__ import annotations

import importlib

__version__ = "0.2.0"

_EXPORTS = {
    "ImuRecord": "records",
    "GnssRecord": "records",
    "InscompError": "errors",
    "InputError": "errors",
    "ConfigError": "errors",
    "read_imu": "io",
    "read_table": "io",
    "write_table": "io",
    "read_gnss": "io",
    "read_nmea": "io",
    "read_ubx": "io",
    "read_bag_imu": "io",
    "read_bag_navsatfix": "io",
    "load_profile": "sensors",
    "SensorProfile": "sensors",
    "validate_record": "validate",
    "Validated": "validate",
    "load_imu": "validate",
    "inspect_file": "validate",
    "KalmanModel": "thesis",
    "kalman_filter": "thesis",
    "kalman_smooth": "thesis",
    "steady_state_gain": "thesis",
    "cumulative": "thesis",
    "Calibration": "thesis",
    "calibrate": "thesis",
    "dominant_frequency": "thesis",
    "ThesisGains": "thesis",
    "thesis_periodic": "thesis",
    "HarmonicModel": "thesis",
    "harmonic_periodic": "thesis",
    "process": "thesis",
    "ProcessOptions": "thesis",
    "OnlineProcessor": "thesis",
    "process_online": "thesis",
    "mechanize": "nav.strapdown",
    "static_alignment": "nav.align",
    "fuse": "nav.fusion",
    "smooth": "nav.fusion",
    "navigate": "nav",
    "NavOptions": "nav",
    "NavResult": "nav",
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
