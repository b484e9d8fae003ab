"""GNSS/INS navigation: the thesis's eq. 1-8 on WGS84.

Stages, each a module: :mod:`~inscomp.nav.earth` (WGS84 radii, gravity, rates, frames),
:mod:`~inscomp.nav.rotations` (quaternions, DCMs, Euler angles),
:mod:`~inscomp.nav.strapdown` (mechanisation with coning and sculling),
:mod:`~inscomp.nav.align` (levelling, gyrocompassing, heading from the course),
:mod:`~inscomp.nav.fusion` (the 15-state error-state Kalman filter and the RTS smoother),
:mod:`~inscomp.nav.outages` (GNSS withheld by window or pattern), :mod:`~inscomp.nav.chain`
(:func:`navigate`: align -> fuse -> smooth) and :mod:`~inscomp.nav.score` (errors at the
withheld epochs).
"""

from inscomp.nav.chain import NavOptions, NavResult, nav_columns, navigate
from inscomp.nav.outages import outage_windows, parse_pattern, parse_window, withheld_mask
from inscomp.nav.score import Score, antenna_positions, score_withheld

__all__ = ["NavOptions", "NavResult", "navigate", "nav_columns", "outage_windows",
           "parse_window", "parse_pattern", "withheld_mask", "Score", "antenna_positions",
           "score_withheld"]
