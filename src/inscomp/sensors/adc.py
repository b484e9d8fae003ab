"""Raw converter readings: counts -> volts -> physical units, full scale and saturation.

The thesis's rig read an analog accelerometer (Crossbow CXL10LP3, +/-10 g) with the 10-bit
ADC of an ATmega128L and sent the counts over a UART. Two descriptions of such a chain meet
here:

sensor profile (:class:`inscomp.sensors.profiles.SensorSpec`)
    per-axis ``scale`` [SI per count] and ``zero_offset`` [counts], ``range`` [SI] and
    ``adc_bits``: ``value = (counts - zero_offset) * scale``. This is what the readers use
    (``accel_unit="counts"`` in :func:`inscomp.io.imu.read_imu`).
analog front end (:class:`AnalogFrontEnd`)
    the electrical view: reference voltage, converter bits, the sensor's output at zero
    input [V] and its sensitivity [V per unit]. :func:`spec_with_front_end` turns it into the
    ``scale`` and ``zero_offset`` of a profile, so that a datasheet and a schematic are
    enough to build one.

Full scale and saturation
    A reading is *saturated* when it sits at the end of what the chain can output: the
    sensor's range or the converter's first/last code, whichever comes first, within half a
    count (:func:`full_scale`, :func:`saturation_mask`). A value *beyond* full scale by more
    than two counts (1 % of the range for a sensor without a converter) cannot come from
    that sensor: :func:`inscomp.validate.validate_record` rejects it (wrong unit or
    profile).

Converter codes: a zero offset of 0 means two's-complement codes
``-2**(bits-1) .. 2**(bits-1) - 1``; any other offset, offset-binary codes ``0 .. 2**bits - 1``.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from inscomp.errors import ConfigError, shown
from inscomp.records import AXES
from inscomp.units import ACCEL_UNITS, GYRO_UNITS

__all__ = ["AnalogFrontEnd", "counts_to_volts", "counts_to_si", "full_scale", "saturation_mask",
           "spec_with_front_end", "code_limits"]

# the units a front end's sensitivity may be given in
_UNITS = {u: f for u, f in {**ACCEL_UNITS, **GYRO_UNITS}.items()
          if u in ("g", "m/s2", "deg/s", "rad/s")}


def _axis_index(axes) -> list[int]:
    axes = tuple(axes)
    if any(a not in AXES for a in axes):
        raise ConfigError(f"Expected axes from {AXES}, got {axes}")
    return [AXES.index(a) for a in axes]


def counts_to_volts(counts, *, vref_v: float, adc_bits: int) -> np.ndarray:
    """Converter counts to volts: ``counts * vref / 2**bits``.

    Parameters
    ----------
    counts : array_like
        Raw readings (unsigned codes).
    vref_v : float
        Reference voltage [V] (> 0).
    adc_bits : int
        Converter resolution (2..32).

    Returns
    -------
    ndarray
        [V], same shape as ``counts``.

    Raises
    ------
    ConfigError
        If ``vref_v`` or ``adc_bits`` is out of its domain.
    """
    if not (np.isfinite(vref_v) and vref_v > 0):
        raise ConfigError(f"Expected vref_v > 0 V, got {shown(vref_v)}")
    if isinstance(adc_bits, bool) or not isinstance(adc_bits, (int, np.integer)) or \
            not 2 <= adc_bits <= 32:
        raise ConfigError(f"Expected adc_bits in 2..32, got {shown(adc_bits)}")
    return np.asarray(counts, dtype=np.float64) * (vref_v / 2.0 ** adc_bits)


@dataclass(frozen=True, kw_only=True)
class AnalogFrontEnd:
    """An analog sensor read by an ADC, described electrically.

    Parameters
    ----------
    vref_v : float
        ADC reference voltage [V] (> 0); one count is ``vref_v / 2**adc_bits``.
    adc_bits : int
        Converter resolution (2..32).
    zero_v : float or (3,) array_like
        Sensor output at zero input [V] (e.g. 2.5 V, mid-supply).
    sensitivity_v_per_unit : float or (3,) array_like
        Sensor sensitivity [V per ``unit``] (> 0), e.g. 0.2 V/g.
    unit : {"g", "m/s2", "deg/s", "rad/s"}
        Unit of the sensitivity.

    Raises
    ------
    ConfigError
        If a value is out of its domain.
    """

    vref_v: float
    adc_bits: int
    zero_v: float | np.ndarray
    sensitivity_v_per_unit: float | np.ndarray
    unit: str = "g"

    def __post_init__(self):
        counts_to_volts(0, vref_v=self.vref_v, adc_bits=self.adc_bits)  # validates both
        if self.unit not in _UNITS:
            raise ConfigError(f"Expected unit in {sorted(_UNITS)}, got {shown(self.unit)}")
        for name in ("zero_v", "sensitivity_v_per_unit"):
            try:
                arr = np.broadcast_to(np.asarray(getattr(self, name), np.float64), (3,)).copy()
            except (TypeError, ValueError):
                raise ConfigError(f"Expected {name} as a number or 3 numbers, got "
                                  f"{shown(getattr(self, name))}") from None
            if not np.all(np.isfinite(arr)):
                raise ConfigError(f"Expected finite {name}, got {arr}")
            if name == "sensitivity_v_per_unit" and np.any(arr <= 0):
                raise ConfigError(f"Expected {name} > 0, got {arr}")
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)

    @property
    def volts_per_count(self) -> float:
        """One count [V]."""
        return self.vref_v / 2.0 ** self.adc_bits

    @property
    def scale_si_per_count(self) -> np.ndarray:
        """(3,) SI units per count [m/s^2 or rad/s]."""
        return self.volts_per_count / self.sensitivity_v_per_unit * _UNITS[self.unit]

    @property
    def zero_offset_counts(self) -> np.ndarray:
        """(3,) counts at zero input."""
        return self.zero_v / self.volts_per_count

    def volts_to_si(self, volts) -> np.ndarray:
        """Sensor voltage (n, 3) [V] to SI (n, 3) [m/s^2 or rad/s]."""
        return (np.asarray(volts, np.float64) - self.zero_v) / self.sensitivity_v_per_unit \
            * _UNITS[self.unit]

    def counts_to_si(self, counts) -> np.ndarray:
        """Counts (n, 3) to SI (n, 3), through volts."""
        return self.volts_to_si(counts_to_volts(counts, vref_v=self.vref_v,
                                                adc_bits=self.adc_bits))


def spec_with_front_end(spec, front_end: AnalogFrontEnd):
    """A copy of a :class:`~inscomp.sensors.profiles.SensorSpec` with the front end's conversion.

    Parameters
    ----------
    spec : SensorSpec
        The sensor (its noise, bias and range are kept).
    front_end : AnalogFrontEnd
        Reference, bits, zero voltage and sensitivity.

    Returns
    -------
    SensorSpec
        With ``adc_bits``, ``scale`` and ``zero_offset`` from the front end.
    """
    return replace(spec, adc_bits=front_end.adc_bits, scale=front_end.scale_si_per_count,
                   zero_offset=front_end.zero_offset_counts)


def code_limits(spec) -> tuple[np.ndarray, np.ndarray] | None:
    """(3,) lowest and highest converter codes, or None for a sensor without a converter."""
    if not spec.adc_bits:
        return None
    bits = spec.adc_bits
    z = np.asarray(spec.zero_offset, np.float64)
    lo = np.where(z == 0, -2.0 ** (bits - 1), 0.0)
    hi = np.where(z == 0, 2.0 ** (bits - 1) - 1, 2.0 ** bits - 1)
    return lo, hi


def full_scale(spec, axes=AXES) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Lowest and highest value the chain can output, and one count, in SI.

    Parameters
    ----------
    spec : SensorSpec
        The sensor.
    axes : sequence of str
        Axes wanted, from ``("x", "y", "z")``.

    Returns
    -------
    lo, hi : (k,) ndarray
        [m/s^2 or rad/s]: the sensor's range, narrowed to the converter's codes.
    lsb : (k,) ndarray
        One count [SI] (0 for a sensor without a converter).
    """
    idx = _axis_index(axes)
    rng = np.asarray(spec.range, np.float64)
    lo, hi = -rng.copy(), rng.copy()
    lsb = spec.lsb
    if lsb is None:
        lsb = np.zeros(3)
    codes = code_limits(spec)
    if codes is not None and spec.lsb is not None:
        z = np.asarray(spec.zero_offset, np.float64)
        lo = np.maximum(lo, (codes[0] - z) * lsb)
        hi = np.minimum(hi, (codes[1] - z) * lsb)
    return lo[idx], hi[idx], np.asarray(lsb, np.float64)[idx]


def counts_to_si(counts, spec, *, axes=AXES) -> np.ndarray:
    """Raw counts to SI through a profile: ``(counts - zero_offset) * scale``.

    Parameters
    ----------
    counts : (n, k) array_like
        Raw readings of the ``k`` axes ``axes``.
    spec : SensorSpec
        The sensor (needs ``scale`` or ``adc_bits``).
    axes : sequence of k str
        Which axes the columns are.

    Returns
    -------
    (n, k) ndarray of float64
        [m/s^2 or rad/s].

    Raises
    ------
    ConfigError
        If the profile cannot convert counts, or ``counts`` has the wrong shape.
    """
    idx = _axis_index(axes)
    c = np.asarray(counts, dtype=np.float64)
    if c.ndim != 2 or c.shape[1] != len(idx):
        raise ConfigError(f"Expected counts of shape (n, {len(idx)}), got shape {c.shape}")
    lsb = spec.lsb
    if lsb is None:
        raise ConfigError(f"[{spec.kind}] expected scale or adc_bits in the profile to convert "
                          f"counts, got neither")
    z = np.asarray(spec.zero_offset, np.float64)[idx]
    return (c - z) * np.asarray(lsb, np.float64)[idx]


def saturation_mask(values, lo, hi, lsb) -> np.ndarray:
    """Samples at full scale: within half a count of ``lo`` or ``hi``.

    Parameters
    ----------
    values : (n, k) ndarray
        SI values.
    lo, hi, lsb : (k,) array_like
        From :func:`full_scale`; where ``lsb`` is 0 the margin is 1e-3 of the range.

    Returns
    -------
    (n, k) ndarray of bool
    """
    lo, hi, lsb = (np.asarray(v, np.float64) for v in (lo, hi, lsb))
    margin = np.where(lsb > 0, 0.5 * lsb, 1e-3 * (hi - lo) / 2)
    return (values >= hi - margin) | (values <= lo + margin)
