"""Simulators with their truth: the thesis's accelerometer experiments
(:mod:`~inscomp.sim.thesis`: ``thesis-stationary``, ``thesis-oscillating``) and navigation
data sets (:mod:`~inscomp.sim.navsim`: ``agv-terminal``, ``ship-waves``), irregular seas with
a vessel's or a buoy's motion (:mod:`~inscomp.sim.sea`: ``vessel-jonswap``, ``buoy-jonswap``),
each scenario a TOML file in ``sim/scenarios`` that a user file may override key by key."""

from inscomp.sim import navsim, sea, thesis

#: Every scenario name, thesis ones first.
SCENARIOS = tuple(thesis.SCENARIOS) + tuple(navsim.SCENARIOS) + tuple(sea.SCENARIOS)

__all__ = ["thesis", "navsim", "sea", "SCENARIOS"]
