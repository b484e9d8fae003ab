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


#: Epochs of a solution read at a time by :func:`antenna_positions` (a spilled solution's
#: pages given back after each).
ROWS = 1 << 16


def antenna_positions(sol, lever_arm_b, times, *, rows: int | None = None):
    """Antenna latitude, longitude, height of a solution at ``times`` (linear interpolation).

    Parameters
    ----------
    sol : FusionResult
        A solution (in RAM or spilled: read ``rows`` epochs at a time, default
        :data:`ROWS`, its pages given back after each, so memory does not grow with it; the
        values do not depend on ``rows``).
    lever_arm_b : (3,) array_like
        The antenna from the IMU, body frame [m].
    times : (m,) array_like
        [s]; before the solution's first epoch its first position, after its last the last.

    Returns
    -------
    lat, lon, height : (m,) ndarray
        [rad, rad (unwrapped along the solution), m].
    """
    from inscomp.nav import earth
    from inscomp.nav.rotations import quat_to_dcm

    rows = rows or ROWS
    times = np.asarray(times, dtype=np.float64)
    lever = np.asarray(lever_arm_b, float)
    out = np.full((3, times.size), np.nan)
    n = sol.time.size
    unwrap = earth.Unwrap()
    prev = None          # the epoch before the piece: time, lat, lon, height of the antenna
    for a in range(0, n, rows):
        s = sol.rows(slice(a, min(n, a + rows)))
        arm = quat_to_dcm(s.q_nb) @ lever
        dlat, dlon, dh = earth.ned_to_dlla(arm, s.lat, s.height)
        x = np.stack([np.asarray(s.time, np.float64), s.lat + dlat, unwrap(s.lon + dlon),
                      s.height + dh])
        sol.release()
        if prev is not None:
            x = np.concatenate([prev, x], axis=1)
        prev = x[:, -1:]
        # the times this piece brackets: from its first epoch (the one before it) up to its
        # last, the first piece all before it and the last all after it
        sel = np.ones(times.size, bool) if n <= rows else \
            ((times >= x[0, 0]) if a else np.ones(times.size, bool)) & \
            ((times < x[0, -1]) if a + rows < n else True)
        if sel.any():
            for j in range(3):
                out[j, sel] = np.interp(times[sel], x[0], x[j + 1])
    return out[0], out[1], out[2]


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
