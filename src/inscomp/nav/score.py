"""Scoring a navigation solution against the GNSS epochs withheld from it.

:func:`score_withheld` moves the solution to the antenna (through the lever arm and the
attitude) and compares it with the withheld epochs of a given quality (RTK fixed, Q = 1,
for the walk data): the horizontal error statistics a user of an outage bridge asks for.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from inscomp.errors import InputError

__all__ = ["Score", "antenna_positions", "score_withheld"]


@dataclass(frozen=True)
class Score:
    """Horizontal error of a solution at withheld GNSS epochs.

    Attributes
    ----------
    n : int
        Epochs scored.
    rms_m, p50_m, p95_m, max_m : float
        RMS, median, 95th percentile and maximum horizontal error [m].
    errors_m : (n,) ndarray
        The errors [m].
    time : (n,) ndarray
        Their epochs [s].
    """

    n: int
    rms_m: float
    p50_m: float
    p95_m: float
    max_m: float
    errors_m: np.ndarray
    time: np.ndarray

    def as_dict(self) -> dict:
        return {"n": self.n, "rms_m": self.rms_m, "p50_m": self.p50_m, "p95_m": self.p95_m,
                "max_m": self.max_m}


def antenna_positions(sol, lever_arm_b, times):
    """Antenna latitude, longitude, height of a solution at ``times`` (linear interpolation)."""
    from inscomp.nav import earth
    from inscomp.nav.rotations import quat_to_dcm

    C = quat_to_dcm(sol.q_nb)
    arm = C @ np.asarray(lever_arm_b, float)
    dlat, dlon, dh = earth.ned_to_dlla(arm, sol.lat, sol.height)
    la, lo, hh = sol.lat + dlat, sol.lon + dlon, sol.height + dh
    lo = np.unwrap(lo)
    return (np.interp(times, sol.time, la), np.interp(times, sol.time, lo),
            np.interp(times, sol.time, hh))


def score_withheld(result, *, quality: int | None = 1, smoothed: bool = False) -> Score:
    """Horizontal error at the withheld GNSS epochs (of the given quality).

    Parameters
    ----------
    result : NavResult
    quality : int, optional
        Score only epochs of this quality code (1: RTK fixed); all withheld epochs if None
        or if the record has no quality.
    smoothed : bool
        Score the smoothed solution.

    Returns
    -------
    Score

    Raises
    ------
    InputError
        If there is no smoothed solution to score or no epoch to score.
    """
    from inscomp.nav import earth

    sol = result.smoothed if smoothed else result.forward
    if sol is None:
        raise InputError("Expected a smoothed solution (run with smooth=True)")
    g = result.gnss
    sel = result.withheld & (g.time >= sol.time[0]) & (g.time <= sol.time[-1])
    if quality is not None and g.quality is not None:
        sel &= g.quality == quality
    idx = np.flatnonzero(sel)
    if idx.size == 0:
        raise InputError("expected withheld GNSS epochs to score, got none")
    la, lo, hh = antenna_positions(sol, result.lever_arm_b, g.time[idx])
    e = earth.dlla_to_ned(la - g.lat[idx], lo - g.lon[idx], hh - g.height[idx], g.lat[idx],
                          g.height[idx])
    err = np.hypot(e[:, 0], e[:, 1])
    return Score(n=int(idx.size), rms_m=float(np.sqrt(np.mean(err ** 2))),
                 p50_m=float(np.median(err)), p95_m=float(np.percentile(err, 95)),
                 max_m=float(err.max()), errors_m=err, time=g.time[idx])
