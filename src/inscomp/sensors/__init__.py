"""Sensor models: profiles (range, ADC, noise terms; built-in ones in ``sensors/data``), raw
converter counts (:mod:`~inscomp.sensors.adc`) and the Allan deviation of a record at rest
(:mod:`~inscomp.sensors.allan`), which measures the noise terms a profile holds."""

from inscomp.sensors.adc import (
    AnalogFrontEnd,
    counts_to_si,
    counts_to_volts,
    full_scale,
    saturation_mask,
    spec_with_front_end,
)
from inscomp.sensors.allan import AllanResult, AllanStream, allan, profile_values
from inscomp.sensors.profiles import (
    PROFILES,
    SensorProfile,
    SensorSpec,
    load_profile,
    write_profile,
)

__all__ = ["AnalogFrontEnd", "counts_to_si", "counts_to_volts", "full_scale", "saturation_mask",
           "spec_with_front_end", "AllanResult", "AllanStream", "allan", "profile_values",
           "PROFILES",
           "SensorProfile", "SensorSpec", "load_profile", "write_profile"]
