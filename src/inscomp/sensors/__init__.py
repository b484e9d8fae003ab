"""Sensor models: profiles (range, ADC, noise terms; built-in ones in ``sensors/data``), raw
converter counts (:mod:`~inscomp.sensors.adc`) and the Allan deviation of a record at rest
(:mod:`~inscomp.sensors.allan`), which measures the noise terms a profile holds.

The Allan deviation is imported from its module (``from inscomp.sensors.allan import
allan``): ``inscomp.sensors.allan`` is that module. It loads numba (0.3 s), which the
readers and the validation of every command do not need, so that a command starts reading
its file while the kernels load; ``AllanResult``, ``AllanStream`` and ``profile_values`` are
still names of this package, imported at their first use."""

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

#: Names of :mod:`~inscomp.sensors.allan` given by this package at their first use.
_ALLAN_NAMES = ("AllanResult", "AllanStream", "profile_values")


def __getattr__(name):
    if name in _ALLAN_NAMES:
        import importlib

        return getattr(importlib.import_module("inscomp.sensors.allan"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = ["AnalogFrontEnd", "counts_to_si", "counts_to_volts", "full_scale", "saturation_mask",
           "spec_with_front_end", "PROFILES", *_ALLAN_NAMES,
           "SensorProfile", "SensorSpec", "load_profile", "write_profile"]
