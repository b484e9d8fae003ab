"""The TOML loader of the scenarios: built-in files, user overrides, clear errors, seeds."""

from __future__ import annotations

import numpy as np
import pytest

from inscomp import _toml
from inscomp.errors import ConfigError


def test_builtin_scenarios_load():
    cfg = _toml.builtin("sim", "scenarios", "thesis-oscillating.toml")
    assert isinstance(cfg, dict) and "seed" in cfg


def test_an_override_changes_only_its_keys(tmp_path):
    base = {"a": 1, "t": {"x": 1.0, "y": 2.0}}
    path = tmp_path / "o.toml"
    path.write_text("[t]\ny = 5.0\n")
    out = _toml.with_overrides(base, path)
    assert out == {"a": 1, "t": {"x": 1.0, "y": 5.0}}
    assert base == {"a": 1, "t": {"x": 1.0, "y": 2.0}}          # the base is not changed


@pytest.mark.parametrize("text, message", [
    ("b = 1\n", r"unknown key 'b' \(expected one of \['a', 't'\]\)"),
    ("t = 3\n", r"expected a table \[t\], got int"),
    ("[t]\nz = 1\n", r"\[t\]: unknown key 'z'"),
    ("a = = 1\n", "not a valid TOML file"),
])
def test_a_bad_override_is_refused_naming_the_file_and_the_key(tmp_path, text, message):
    path = tmp_path / "o.toml"
    path.write_text(text)
    with pytest.raises(ConfigError, match=message):
        _toml.with_overrides({"a": 1, "t": {"x": 1.0}}, path)


def test_a_missing_file_is_named(tmp_path):
    with pytest.raises(ConfigError, match=r"nope.toml: no such scenario file"):
        _toml.with_overrides({}, tmp_path / "nope.toml")


def test_the_seed_is_the_given_one_or_the_scenarios():
    a = _toml.rng(None, {"seed": 7}).standard_normal(3)
    np.testing.assert_array_equal(a, np.random.default_rng(7).standard_normal(3))
    b = _toml.rng(8, {"seed": 7}).standard_normal(3)
    np.testing.assert_array_equal(b, np.random.default_rng(8).standard_normal(3))


@pytest.mark.parametrize("seed, cfg, message", [
    (-1, {"seed": 7}, r"--seed as an integer >= 0, got -1"),
    (None, {"seed": -3}, r"the scenario's seed as an integer >= 0, got -3"),
    (None, {"seed": 1.5}, r"got 1.5"),
    (True, {}, r"got True"),
])
def test_a_bad_seed_is_refused(seed, cfg, message):
    with pytest.raises(ConfigError, match=message):
        _toml.rng(seed, cfg)
