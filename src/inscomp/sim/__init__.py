"""Simulators with their truth: the thesis's accelerometer experiments
(:mod:`~inscomp.sim.thesis`: ``thesis-stationary``, ``thesis-oscillating``) and navigation
data sets (:mod:`~inscomp.sim.navsim`: ``agv-terminal``, ``ship-waves``), each scenario a
TOML file in ``sim/scenarios`` that a user file may override key by key."""

from inscomp.sim import navsim, thesis

#: Every scenario name, thesis ones first.
SCENARIOS = tuple(thesis.SCENARIOS) + tuple(navsim.SCENARIOS)

__all__ = ["thesis", "navsim", "SCENARIOS"]
