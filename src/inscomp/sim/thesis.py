"""Simulated accelerometer records with truth, from editable TOML scenarios.

Built-in scenarios (``inscomp/sim/scenarios/*.toml``, each value commented there):

``thesis-stationary``
    60 s at 100 Hz at rest; biases equal to minus Table 1's ``d_v`` per 0.01 s step; white
    noise; optional 10-bit ADC quantisation of a +/-10 g analog sensor (CXL10LP3).
``thesis-oscillating``
    0.3 m sinusoidal displacement at 0.2 Hz on x, y and z with different phases, ramping up
    from rest over one period; the bias shifted from the calibration, a slow environmental
    drift (sinusoid + random walk) and noise.

The model of axis ``j``::

    f[k] = a_true[k] + bias_j + drift_j(t_k) + noise[k]   (+ -g on z if gravity)
    then optionally quantised to the ADC's LSB and clipped to the range.

A user file given with ``config`` overrides any value of the scenario; an unknown key is an
error (a typo never silently falls back on a default).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from inscomp import _toml
from inscomp.constants import G0
from inscomp.errors import ConfigError

__all__ = ["SCENARIOS", "load_scenario", "simulate", "Simulated"]

SCENARIOS = ("thesis-stationary", "thesis-oscillating")
_AXES = ("x", "y", "z")


def load_scenario(name: str, config: str | Path | None = None) -> dict:
    """The scenario's settings, with a user TOML file's values over the built-in ones.

    Raises
    ------
    ConfigError
        Unknown scenario, unreadable file, unknown key or a value of the wrong shape.
    """
    if name not in SCENARIOS:
        raise ConfigError(f"Expected a scenario in {SCENARIOS}, got {name!r}")
    cfg = _toml.with_overrides(_toml.builtin("sim", "scenarios", f"{name}.toml"), config)
    _check(cfg, name if config is None else str(config))
    return cfg


def _vec(cfg, section, key, where):
    val = cfg[section][key]
    arr = np.asarray(val, dtype=np.float64) if not isinstance(val, str) else None
    if arr is None or arr.shape != (3,) or not np.all(np.isfinite(arr)):
        raise ConfigError(f"{where}: [{section}] {key}: expected 3 numbers (x, y, z), got {val!r}")
    return arr


def _check(cfg: dict, where: str) -> None:
    for key in ("duration_s", "rate_hz"):
        v = cfg[key]
        if not isinstance(v, (int, float)) or not v > 0:
            raise ConfigError(f"{where}: {key}: expected a number > 0, got {v!r}")
    if cfg["duration_s"] * cfg["rate_hz"] < 2:
        raise ConfigError(f"{where}: expected at least 2 samples")
    for key in ("bias_m_s2", "noise_std_m_s2", "drift_amp_m_s2"):
        _vec(cfg, "sensor", key, where)
    for key in ("amplitude_m", "phase_deg"):
        _vec(cfg, "motion", key, where)
    if np.any(_vec(cfg, "sensor", "noise_std_m_s2", where) < 0):
        raise ConfigError(f"{where}: [sensor] noise_std_m_s2: expected values >= 0")
    bits = cfg["sensor"]["adc_bits"]
    if not isinstance(bits, int) or not (bits == 0 or 2 <= bits <= 32):
        raise ConfigError(f"{where}: [sensor] adc_bits: expected 0 (off) or 2..32, got {bits!r}")
    for sec, key in (("sensor", "range_g"), ("sensor", "drift_period_s"),
                     ("motion", "frequency_hz")):
        v = cfg[sec][key]
        if not isinstance(v, (int, float)) or not v > 0:
            raise ConfigError(f"{where}: [{sec}] {key}: expected a number > 0, got {v!r}")
    for sec, key in (("sensor", "bias_walk_m_s2_rt_s"), ("motion", "ramp_s")):
        v = cfg[sec][key]
        if not isinstance(v, (int, float)) or v < 0:
            raise ConfigError(f"{where}: [{sec}] {key}: expected a number >= 0, got {v!r}")
    if not isinstance(cfg["sensor"]["gravity"], bool):
        raise ConfigError(f"{where}: [sensor] gravity: expected true or false")


@dataclass(frozen=True)
class Simulated:
    """A simulated record: ``columns`` maps CSV column names to ``(n,)`` arrays."""

    columns: dict
    config: dict

    @property
    def time(self) -> np.ndarray:
        return self.columns["time"]


def _motion(t, amp, f, phase, ramp):
    """Displacement, velocity, acceleration of ``amp env(t) sin(w t + phase)``."""
    w = 2 * np.pi * f
    s = amp * np.sin(w * t + phase)
    s1 = amp * w * np.cos(w * t + phase)
    s2 = -amp * w * w * np.sin(w * t + phase)
    if ramp > 0:
        u = np.clip(t / ramp, 0.0, 1.0)
        on = t < ramp
        c = np.pi / ramp
        e = np.where(on, 0.5 - 0.5 * np.cos(np.pi * u), 1.0)
        e1 = np.where(on, 0.5 * c * np.sin(np.pi * u), 0.0)
        e2 = np.where(on, 0.5 * c * c * np.cos(np.pi * u), 0.0)
    else:
        e, e1, e2 = 1.0, 0.0, 0.0
    return e * s, e1 * s + e * s1, e2 * s + 2 * e1 * s1 + e * s2


def simulate(name: str, *, seed: int | None = None, config: str | Path | None = None) -> Simulated:
    """Simulate a scenario.

    Parameters
    ----------
    name : {"thesis-stationary", "thesis-oscillating"}
    seed : int, optional
        Seed of the noise (default: the scenario's ``seed``).
    config : path, optional
        TOML file overriding the scenario's values.

    Returns
    -------
    Simulated
        Columns ``time, ax, ay, az`` [s, m/s^2] and the truth ``px_true, vx_true, ax_true,
        bx_true`` (position [m], velocity [m/s], acceleration [m/s^2], sensor bias incl.
        drift [m/s^2]) per axis.
    """
    cfg = load_scenario(name, config)
    rng = _toml.rng(seed, cfg)
    cfg["seed"] = int(cfg["seed"] if seed is None else seed)   # the seed this run used
    fs = float(cfg["rate_hz"])
    n = int(round(cfg["duration_s"] * fs))
    t = np.arange(n) / fs
    sen, mot = cfg["sensor"], cfg["motion"]
    bias = np.asarray(sen["bias_m_s2"], float)
    noise = np.asarray(sen["noise_std_m_s2"], float)
    drift_amp = np.asarray(sen["drift_amp_m_s2"], float)
    amp = np.asarray(mot["amplitude_m"], float)
    phase = np.deg2rad(np.asarray(mot["phase_deg"], float))
    cols: dict = {"time": t}
    truth: dict = {}
    lsb = 2 * sen["range_g"] * G0 / 2 ** sen["adc_bits"] if sen["adc_bits"] else 0.0
    full = sen["range_g"] * G0
    walk_sd = sen["bias_walk_m_s2_rt_s"] * np.sqrt(1.0 / fs)
    for j, axis in enumerate(_AXES):
        x, v, a = _motion(t, amp[j], mot["frequency_hz"], phase[j], mot["ramp_s"])
        b = bias[j] + drift_amp[j] * np.sin(2 * np.pi * t / sen["drift_period_s"])
        if walk_sd > 0:
            b = b + np.concatenate(([0.0], np.cumsum(rng.normal(0.0, walk_sd, n - 1))))
        f = a + b + noise[j] * rng.normal(size=n)
        if sen["gravity"] and axis == "z":
            f = f - G0
        if lsb:
            f = np.clip(np.round(f / lsb) * lsb, -full, full - lsb)
        cols[f"a{axis}"] = f
        truth[f"p{axis}_true"] = x
        truth[f"v{axis}_true"] = v
        truth[f"a{axis}_true"] = a
        truth[f"b{axis}_true"] = b
    cols.update(truth)
    return Simulated(columns=cols, config=cfg)
