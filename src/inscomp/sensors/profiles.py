"""Sensor profiles: what an IMU's datasheet (or its Allan deviation) says, in SI.

A profile holds, for the accelerometer triad and (optionally) the gyro triad, the numbers
that three parts of inscomp need:

raw conversion
    ``range``, ``adc_bits``, per-axis ``scale`` (SI per count) and ``zero_offset``
    [counts]: ``value = (counts - zero_offset) * scale``, clipped to ``+/- range``.
error model
    white noise density, bias instability (the 1-sigma of a first-order Gauss-Markov bias
    with correlation time ``bias_corr_time_s``; infinite time: random constant), bias
    random walk, turn-on bias, scale-factor error and misalignment.
filter tuning
    :mod:`inscomp.nav.fusion` takes its process noise and initial bias uncertainty from the
    same numbers, so that a filter is tuned from the sensor's physics and not from a
    recording.

Built-in profiles live in ``inscomp/sensors/data/*.toml`` (``consumer-mems``, ``tactical``,
``icm45686``, ``adis16405``, ``cxl10lp3``, ``industrial-mems``), each value commented with its
source; a user profile is a TOML file with the same keys. Every quantity has one SI key and may have
unit-named aliases (``arw_deg_rt_h`` for ``noise_density_rad_s_rt_hz``); giving one
quantity twice, or any key not in the schema, is an error.

Schema of a ``[accel]`` / ``[gyro]`` table (SI key; aliases)::

    range_m_s2 | range_g                          range_rad_s | range_deg_s
    adc_bits                                      adc_bits
    scale_m_s2_per_count | scale_mg_per_count     scale_rad_s_per_count | scale_deg_s_per_count
    zero_offset_counts                            zero_offset_counts
    noise_density_m_s2_rt_hz | _ug_rt_hz          noise_density_rad_s_rt_hz | _deg_s_rt_hz
      | vrw_m_s_rt_h                                | arw_deg_rt_h
    bias_instability_m_s2 | _mg                   bias_instability_rad_s | _deg_h | _deg_s
    bias_corr_time_s                              bias_corr_time_s
    bias_random_walk_m_s3_rt_hz                   bias_random_walk_rad_s2_rt_hz | _deg_s2_rt_hz
    turn_on_bias_m_s2 | _mg                       turn_on_bias_rad_s | _deg_s | _deg_h
    scale_factor_error_ppm                        scale_factor_error_ppm
    misalignment_mrad                             misalignment_mrad

Per-axis quantities (``range``, ``scale``, ``zero_offset``) take a number or 3 numbers;
the others take a number (the same on each axis) or 3 numbers. Top-level keys: ``name``,
``description``.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np

from inscomp.constants import G0  # standard gravity, for the g, mg and ug aliases
from inscomp.errors import ConfigError, shown

__all__ = ["SensorSpec", "SensorProfile", "load_profile", "write_profile", "PROFILES"]

_DEG = np.pi / 180.0

#: Built-in profile names.
PROFILES = ("consumer-mems", "tactical", "icm45686", "adis16405", "cxl10lp3",
            "industrial-mems")

# quantity -> {key: factor to SI}; the first key is the SI one
_ACCEL_KEYS = {
    "range": {"range_m_s2": 1.0, "range_g": G0},
    "adc_bits": {"adc_bits": None},
    "scale": {"scale_m_s2_per_count": 1.0, "scale_mg_per_count": G0 * 1e-3},
    "zero_offset": {"zero_offset_counts": 1.0},
    "noise_density": {"noise_density_m_s2_rt_hz": 1.0, "noise_density_ug_rt_hz": G0 * 1e-6,
                      "vrw_m_s_rt_h": 1.0 / 60.0},
    "bias_instability": {"bias_instability_m_s2": 1.0, "bias_instability_mg": G0 * 1e-3},
    "bias_corr_time_s": {"bias_corr_time_s": 1.0},
    "bias_random_walk": {"bias_random_walk_m_s3_rt_hz": 1.0},
    "turn_on_bias": {"turn_on_bias_m_s2": 1.0, "turn_on_bias_mg": G0 * 1e-3},
    "scale_factor_error_ppm": {"scale_factor_error_ppm": 1.0},
    "misalignment_mrad": {"misalignment_mrad": 1.0},
}
_GYRO_KEYS = {
    "range": {"range_rad_s": 1.0, "range_deg_s": _DEG},
    "adc_bits": {"adc_bits": None},
    "scale": {"scale_rad_s_per_count": 1.0, "scale_deg_s_per_count": _DEG},
    "zero_offset": {"zero_offset_counts": 1.0},
    "noise_density": {"noise_density_rad_s_rt_hz": 1.0, "noise_density_deg_s_rt_hz": _DEG,
                      "arw_deg_rt_h": _DEG / 60.0},
    "bias_instability": {"bias_instability_rad_s": 1.0, "bias_instability_deg_h": _DEG / 3600.0,
                         "bias_instability_deg_s": _DEG},
    "bias_corr_time_s": {"bias_corr_time_s": 1.0},
    "bias_random_walk": {"bias_random_walk_rad_s2_rt_hz": 1.0,
                         "bias_random_walk_deg_s2_rt_hz": _DEG},
    "turn_on_bias": {"turn_on_bias_rad_s": 1.0, "turn_on_bias_deg_s": _DEG,
                     "turn_on_bias_deg_h": _DEG / 3600.0},
    "scale_factor_error_ppm": {"scale_factor_error_ppm": 1.0},
    "misalignment_mrad": {"misalignment_mrad": 1.0},
}
_REQUIRED = ("range", "noise_density", "bias_instability")


def _axes3(value, name: str) -> np.ndarray:
    arr = np.broadcast_to(np.asarray(value, dtype=np.float64), (3,)).copy()
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, kw_only=True, eq=False)
class SensorSpec:
    """One sensor triad (accelerometers or gyros), SI units, 3 axes.

    Parameters
    ----------
    kind : {"accel", "gyro"}
        Accelerometers (units m/s^2) or gyros (units rad/s).
    range : float or (3,) array_like
        Full scale, +/- [m/s^2 or rad/s] (> 0).
    noise_density : float or (3,) array_like
        White-noise density [m/s^2/sqrt(Hz) or rad/s/sqrt(Hz)] (>= 0): velocity or angle
        random walk.
    bias_instability : float or (3,) array_like
        1-sigma of the in-run Gauss-Markov bias [m/s^2 or rad/s] (>= 0).
    bias_corr_time_s : float
        Correlation time of that bias [s] (> 0; ``inf``: a random constant).
    bias_random_walk : float or (3,) array_like
        Bias random-walk density [m/s^3/sqrt(Hz) or rad/s^2/sqrt(Hz)] (>= 0).
    turn_on_bias : float or (3,) array_like
        1-sigma of the bias at switch-on [m/s^2 or rad/s] (>= 0).
    scale_factor_error_ppm : float or (3,) array_like
        1-sigma scale-factor error [ppm] (>= 0).
    misalignment_mrad : float or (3,) array_like
        1-sigma axis misalignment [mrad] (>= 0).
    adc_bits : int
        Resolution of the converter (0: not quantised, else 2..32).
    scale : float or (3,) array_like, optional
        SI units per count (> 0). Default: ``2 range / 2**adc_bits`` when ``adc_bits``.
    zero_offset : float or (3,) array_like
        Counts at zero input (e.g. 512 for a mid-supply analog sensor on a 10-bit ADC).

    Raises
    ------
    ConfigError
        If a value is out of its domain or has the wrong shape.
    """

    kind: str
    range: np.ndarray
    noise_density: np.ndarray
    bias_instability: np.ndarray
    bias_corr_time_s: float = float("inf")
    bias_random_walk: np.ndarray = 0.0
    turn_on_bias: np.ndarray = 0.0
    scale_factor_error_ppm: np.ndarray = 0.0
    misalignment_mrad: np.ndarray = 0.0
    adc_bits: int = 0
    scale: np.ndarray | None = None
    zero_offset: np.ndarray = 0.0

    def __post_init__(self):
        if self.kind not in ("accel", "gyro"):
            raise ConfigError(f"Expected kind 'accel' or 'gyro', got {shown(self.kind)}")
        for name in ("range", "noise_density", "bias_instability", "bias_random_walk",
                     "turn_on_bias", "scale_factor_error_ppm", "misalignment_mrad",
                     "zero_offset"):
            try:
                arr = _axes3(getattr(self, name), name)
            except (ValueError, TypeError):
                raise ConfigError(f"[{self.kind}] {name}: expected a number or 3 numbers, got "
                                  f"{shown(getattr(self, name))}") from None
            if not np.all(np.isfinite(arr)):
                raise ConfigError(f"[{self.kind}] {name}: expected finite numbers, got {arr}")
            if name != "zero_offset" and np.any(arr < 0):
                raise ConfigError(f"[{self.kind}] {name}: expected values >= 0, got {arr}")
            object.__setattr__(self, name, arr)
        if np.any(self.range <= 0):
            raise ConfigError(f"[{self.kind}] range: expected values > 0, got {self.range}")
        tau = float(self.bias_corr_time_s)
        if not tau > 0:
            raise ConfigError(f"[{self.kind}] bias_corr_time_s: expected a time > 0 s (inf: "
                              f"constant), got {shown(self.bias_corr_time_s)}")
        object.__setattr__(self, "bias_corr_time_s", tau)
        bits = self.adc_bits
        if isinstance(bits, bool) or not isinstance(bits, (int, np.integer)) or \
                not (bits == 0 or 2 <= bits <= 32):
            raise ConfigError(f"[{self.kind}] adc_bits: expected 0 (not quantised) or 2..32, "
                              f"got {shown(bits)}")
        object.__setattr__(self, "adc_bits", int(bits))
        if self.scale is not None:
            try:
                sc = _axes3(self.scale, "scale")
            except (ValueError, TypeError):
                raise ConfigError(f"[{self.kind}] scale: expected a number or 3 numbers, got "
                                  f"{shown(self.scale)}") from None
            if not np.all(np.isfinite(sc)) or np.any(sc <= 0):
                raise ConfigError(f"[{self.kind}] scale: expected values > 0, got {sc}")
            object.__setattr__(self, "scale", sc)

    @property
    def unit(self) -> str:
        """SI unit of the measured quantity."""
        return "m/s^2" if self.kind == "accel" else "rad/s"

    @property
    def lsb(self) -> np.ndarray | None:
        """(3,) quantisation step [SI], or None when the sensor is not quantised."""
        if self.scale is not None:
            return self.scale
        if self.adc_bits:
            return 2.0 * self.range / 2.0 ** self.adc_bits
        return None

    def counts_to_si(self, counts) -> np.ndarray:
        """Raw converter counts to SI: ``(counts - zero_offset) * lsb``.

        Parameters
        ----------
        counts : (n, 3) array_like
            Raw readings.

        Returns
        -------
        (n, 3) ndarray
            [m/s^2 or rad/s].

        Raises
        ------
        ConfigError
            If the profile has neither ``scale`` nor ``adc_bits``.
        """
        lsb = self.lsb
        if lsb is None:
            raise ConfigError(f"[{self.kind}] expected scale or adc_bits to convert counts")
        return (np.asarray(counts, dtype=np.float64) - self.zero_offset) * lsb

    @property
    def bias_psd(self) -> np.ndarray:
        """(3,) PSD driving the bias state [SI^2/s]: ``2 sigma^2 / tau`` plus the random walk."""
        q = self.bias_random_walk ** 2
        if np.isfinite(self.bias_corr_time_s):
            q = q + 2.0 * self.bias_instability ** 2 / self.bias_corr_time_s
        return q


@dataclass(frozen=True, kw_only=True, eq=False)
class SensorProfile:
    """An IMU: accelerometer triad and optional gyro triad.

    Parameters
    ----------
    name : str
        Short name.
    description : str
        Where the numbers come from.
    accel : SensorSpec
        Accelerometers.
    gyro : SensorSpec, optional
        Gyros (None for an accelerometer-only sensor such as the CXL10LP3).

    Raises
    ------
    ConfigError
        If the specs are of the wrong kind.
    """

    name: str
    description: str = ""
    accel: SensorSpec
    gyro: SensorSpec | None = None

    def __post_init__(self):
        if not isinstance(self.accel, SensorSpec) or self.accel.kind != "accel":
            raise ConfigError("Expected accel to be a SensorSpec of kind 'accel'")
        if self.gyro is not None and (not isinstance(self.gyro, SensorSpec)
                                      or self.gyro.kind != "gyro"):
            raise ConfigError("Expected gyro to be a SensorSpec of kind 'gyro' or None")

    def require_gyro(self) -> SensorSpec:
        """The gyro spec; raises :class:`ConfigError` for an accelerometer-only profile."""
        if self.gyro is None:
            raise ConfigError(f"profile {shown(self.name)}: expected a [gyro] table (navigation "
                              f"needs gyros), got an accelerometer-only sensor")
        return self.gyro


def _spec_from_table(kind: str, table: dict, where: str) -> SensorSpec:
    keys = _ACCEL_KEYS if kind == "accel" else _GYRO_KEYS
    alias = {k: (q, f) for q, d in keys.items() for k, f in d.items()}
    if not isinstance(table, dict):
        raise ConfigError(f"{where}: expected a table [{kind}], got {type(table).__name__}")
    values: dict = {}
    for key, val in table.items():
        if key not in alias:
            raise ConfigError(f"{where}: [{kind}] unknown key '{key}' (expected one of "
                              f"{sorted(alias)})")
        quantity, factor = alias[key]
        if quantity in values:
            raise ConfigError(f"{where}: [{kind}] {quantity} given twice ('{values[quantity][0]}' "
                              f"and '{key}')")
        if factor is None:
            values[quantity] = (key, val)
            continue
        try:
            arr = np.asarray(val, dtype=np.float64)
        except (TypeError, ValueError):
            raise ConfigError(f"{where}: [{kind}] {key}: expected a number or 3 numbers, got "
                              f"{shown(val)}") from None
        if arr.shape not in ((), (3,)):
            raise ConfigError(f"{where}: [{kind}] {key}: expected a number or 3 numbers, got "
                              f"{shown(val)}")
        values[quantity] = (key, arr * factor)
    missing = [q for q in _REQUIRED if q not in values]
    if missing:
        raise ConfigError(f"{where}: [{kind}] expected {', '.join(missing)} (e.g. "
                          f"{', '.join(next(iter(keys[q])) for q in missing)})")
    kw = {q: v for q, (_, v) in values.items()}
    if "bias_corr_time_s" in kw:
        kw["bias_corr_time_s"] = float(kw["bias_corr_time_s"])
    try:
        return SensorSpec(kind=kind, **kw)
    except ConfigError as exc:
        raise ConfigError(f"{where}: {exc}") from None


def _profile_from_dict(data: dict, where: str) -> SensorProfile:
    allowed = {"name", "description", "accel", "gyro"}
    for key in data:
        if key not in allowed:
            raise ConfigError(f"{where}: unknown key '{key}' (expected one of {sorted(allowed)})")
    if "accel" not in data:
        raise ConfigError(f"{where}: expected an [accel] table")
    name = data.get("name", Path(where).stem)
    if not isinstance(name, str):
        raise ConfigError(f"{where}: name: expected text, got {shown(name)}")
    accel = _spec_from_table("accel", data["accel"], where)
    gyro = _spec_from_table("gyro", data["gyro"], where) if "gyro" in data else None
    return SensorProfile(name=name, description=str(data.get("description", "")), accel=accel,
                         gyro=gyro)


def load_profile(name_or_path) -> SensorProfile:
    """A built-in profile by name, or a user profile from a TOML file.

    Parameters
    ----------
    name_or_path : str or Path or SensorProfile
        One of :data:`PROFILES`, or the path of a TOML file with the schema of the module
        docstring. A :class:`SensorProfile` is returned unchanged.

    Returns
    -------
    SensorProfile

    Raises
    ------
    ConfigError
        Unknown name, unreadable file, unknown key, a quantity given twice, a missing
        required quantity or a value out of its domain.
    """
    if isinstance(name_or_path, SensorProfile):
        return name_or_path
    text_name = str(name_or_path)
    if text_name in PROFILES:
        text = resources.files("inscomp").joinpath("sensors", "data",
                                                   f"{text_name}.toml").read_text()
        where = f"profile {text_name}"
    else:
        path = Path(name_or_path)
        if path.suffix.lower() != ".toml" and not path.exists():
            raise ConfigError(f"Expected a profile in {', '.join(PROFILES)} or a .toml file, got "
                              f"{shown(text_name)}")
        try:
            text = path.read_text()
        except FileNotFoundError:
            raise ConfigError(f"{path}: no such profile file") from None
        except (OSError, UnicodeDecodeError) as exc:
            raise ConfigError(f"{path}: cannot read the profile: {exc}") from None
        where = str(path)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{where}: not a valid TOML file: {exc}") from None
    return _profile_from_dict(data, where)


def write_profile(path, template: str, measured: dict, source: str) -> Path:
    """Write a sensor profile: the template's TOML with the measured noise terms in its place.

    Parameters
    ----------
    path : str or Path
        The TOML file to write (atomically; what is written is loaded back as a check).
    template : str
        A built-in profile name or a TOML file: range, ADC bits, scale factor and the terms
        a record at rest cannot show come from it.
    measured : dict
        ``{"accel": {key: value}, "gyro": {...}}`` with the keys of this module (as
        :func:`inscomp.sensors.allan.profile_values` gives them).
    source : str
        The record the terms were measured on, for the comment at the top.

    Returns
    -------
    Path

    Raises
    ------
    ConfigError
        An unknown template, or a result that does not load as a profile.
    """
    import json

    from inscomp.outputs import atomic_path

    path = Path(path)

    load_profile(template)   # validates the name or file
    text = (resources.files("inscomp").joinpath("sensors", "data", f"{template}.toml")
            .read_text() if template in PROFILES else Path(template).read_text())
    base = tomllib.loads(text)
    # the names a profile may give each measured quantity (the gyro's white noise is also
    # written as an angle random walk)
    quantities = {"accel": (("noise_density",), ("bias_instability",), ("bias_random_walk",)),
                  "gyro": (("noise_density", "arw"), ("bias_instability",), ("bias_random_walk",))}
    lines = [f"# Sensor profile: the noise terms measured by inscomp allan on {source},",
             f"# everything else from the template profile '{template}'.",
             f"name = {json.dumps(str(base.get('name', template)) + '-measured')}",
             f"description = "
             f"{json.dumps('measured from ' + Path(source).name + ' over ' + template)}"]
    for kind in ("accel", "gyro"):
        if kind not in base:
            continue
        lines.append(f"\n[{kind}]")
        mine = measured.get(kind, {})
        for key, val in base[kind].items():
            # a template term gives way to the measured term of the same quantity only
            if any(key.startswith(names) and any(m.startswith(names) for m in mine)
                   for names in quantities[kind]):
                continue
            lines.append(f"{key} = {json.dumps(val)}")
        for key, val in measured.get(kind, {}).items():
            lines.append(f"{key} = {json.dumps(val)}")
    with atomic_path(path) as tmp:
        tmp.write_text("\n".join(lines) + "\n")
        load_profile(tmp)    # what is written loads
    return path
