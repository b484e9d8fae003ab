"""Sensor models: profiles (range, ADC, noise terms; built-in ones in ``sensors/data``), raw
converter counts (:mod:`~inscomp.sensors.adc`) and the Allan deviation of a record at rest
(:mod:`~inscomp.sensors.allan`), which measures the noise terms a profile holds.

The Allan deviation is imported from its module (``from inscomp.sensors.allan import
allan``), not from this package: it loads numba (0.3 s), which the readers and the
validation of every command do not need, so that a command starts reading its file while
the kernels load."""

from inscomp.sensors.adc import (
    AnalogFrontEnd,
    counts_to_si,
    counts_to_volts,
    full_scale,
    saturation_mask,
    spec_with_front_end,
)
from inscomp.sensors.profiles import (
    PROFILES,
    SensorProfile,
    SensorSpec,
    load_profile,
    write_profile,
)

__all__ = ["AnalogFrontEnd", "counts_to_si", "counts_to_volts", "full_scale", "saturation_mask",
           "spec_with_front_end", "PROFILES",
           "SensorProfile", "SensorSpec", "load_profile", "write_profile"]
