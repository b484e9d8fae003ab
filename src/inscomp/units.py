"""Units at the edge: the one table of each quantity's accepted units and their SI factors.

Readers convert with these tables as soon as the data are read; everything inside inscomp is
SI (see the conventions page, :mod:`inscomp`). ``"counts"`` (raw converter readings) is
converted through a sensor profile (:mod:`inscomp.sensors.adc`), ``"iso"`` time is parsed as
ISO 8601 date-times; neither has a factor.
"""

from __future__ import annotations

import math

from inscomp.constants import G0

__all__ = ["ACCEL_UNITS", "TIME_UNITS", "GYRO_UNITS", "ANGLE_UNITS", "TIME_FORMATS", "RAW_UNIT"]

#: Accepted acceleration units and their factor to m/s^2.
ACCEL_UNITS = {"m/s2": 1.0, "m/s^2": 1.0, "g": G0, "mg": G0 * 1e-3}
#: Accepted time units and their factor to s.
TIME_UNITS = {"s": 1.0, "ms": 1e-3, "us": 1e-6, "\u00b5s": 1e-6, "ns": 1e-9}
#: Accepted angular-rate units and their factor to rad/s.
GYRO_UNITS = {"rad/s": 1.0, "deg/s": math.pi / 180.0, "mdeg/s": math.pi / 180.0e3}
#: Accepted angle units (latitude, longitude) and their factor to rad.
ANGLE_UNITS = {"deg": math.pi / 180.0, "rad": 1.0}
#: Time "units" that are formats: ISO 8601 date-times.
TIME_FORMATS = ("iso",)
#: The unit of raw converter readings, converted through a sensor profile.
RAW_UNIT = "counts"
