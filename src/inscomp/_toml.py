"""TOML files of inscomp: built-in defaults and user overrides, with clear errors.

Scenarios (:mod:`inscomp.sim.thesis`, :mod:`inscomp.sim.navsim`) are a built-in TOML file that a
user file may override key by key; a key the built-in file does not have is an error, so a
typo never falls back silently on a default.
"""

from __future__ import annotations

import copy
import tomllib
from importlib import resources
from pathlib import Path

from inscomp.errors import ConfigError

__all__ = ["builtin", "read", "merge", "with_overrides", "rng"]


def builtin(*parts: str) -> dict:
    """A TOML file shipped in the package, e.g. ``builtin("sim", "scenarios", "x.toml")``."""
    node = resources.files("inscomp")
    for p in parts:
        node = node.joinpath(p)
    return tomllib.loads(node.read_text())


def read(path, what: str = "TOML") -> dict:
    """A user's TOML file.

    Raises
    ------
    ConfigError
        If the file is missing or not valid TOML.
    """
    path = Path(path)
    try:
        return tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise ConfigError(f"{path}: no such {what} file") from None
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise ConfigError(f"{path}: not a valid TOML file: {exc}") from None


def merge(base: dict, over: dict, where: str) -> dict:
    """``base`` with the values of ``over``; nested tables merge key by key.

    Raises
    ------
    ConfigError
        On a key of ``over`` that ``base`` does not have, or a value where a table belongs.
    """
    out = copy.deepcopy(base)
    for key, val in over.items():
        if key not in base:
            raise ConfigError(f"{where}: unknown key '{key}' (expected one of {sorted(base)})")
        if isinstance(base[key], dict):
            if not isinstance(val, dict):
                raise ConfigError(f"{where}: expected a table [{key}], got {type(val).__name__}")
            out[key] = merge(base[key], val, f"{where} [{key}]")
        else:
            out[key] = copy.deepcopy(val)
    return out


def with_overrides(base: dict, config=None, what: str = "scenario") -> dict:
    """``base`` overridden by the TOML file ``config`` (if given)."""
    if config is None:
        return copy.deepcopy(base)
    return merge(base, read(config, what), str(config))


def rng(seed, cfg: dict, where: str = "scenario"):
    """The random generator of a simulation: ``seed`` if given, else the scenario's own.

    Raises
    ------
    ConfigError
        If the seed is not a non-negative integer.
    """
    import numpy as np

    value = cfg.get("seed") if seed is None else seed
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 0:
        source = "--seed" if seed is not None else f"the {where}'s seed"
        raise ConfigError(f"Expected {source} as an integer >= 0, got {value!r}")
    return np.random.default_rng(int(value))
