"""Vessel and buoy motion from a 6-DOF IMU: attitude, heave, surge and sway of any point.

Stages (``docs/motion.md``): :mod:`~inscomp.motion.vru` (inscomp's vertical reference unit,
an error-state Kalman filter with a wave model, and its two-filter smoother),
:mod:`~inscomp.motion.orientation` (vqf's filters as the anchor, at the FRD/NED edge),
:mod:`~inscomp.motion.pipeline` (``motion``: attitude, lever arm, heave/surge/sway),
:mod:`~inscomp.motion.online` (the causal processor of ``inscomp stream --method motion`` and
the TSS1 sentence), :mod:`~inscomp.motion.score` (errors against a reference, BROAD's
inclination metric).
"""

from inscomp.motion.orientation import MODES, ORIENTATION_METHODS, orientation
from inscomp.motion.pipeline import (
    DISPLACEMENT_METHODS,
    OUTPUT_COLUMNS,
    MotionOptions,
    MotionResult,
    motion,
)
from inscomp.motion.vru import VruSettings, run_vru, vru_delayed, vru_settings

__all__ = ["MODES", "ORIENTATION_METHODS", "DISPLACEMENT_METHODS", "OUTPUT_COLUMNS",
           "MotionOptions", "MotionResult", "motion", "orientation", "VruSettings", "run_vru",
           "vru_delayed", "vru_settings"]
