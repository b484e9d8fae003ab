"""Does the filter know its own error? NIS per kind of update, NEES against a truth.

For a consistent filter the normalised innovation squared ``NIS = y^T S^-1 y`` of an
update of ``d`` dof is chi-square distributed with ``d`` dof (median 2.37 for 3 dof), and
the normalised estimation error squared ``NEES = e^T P^-1 e`` against a truth likewise.
:func:`nis_summary` gives, per kind of update (GNSS position, velocity, heading, odometer,
NHC, ZUPT, ZARU), the number of updates, the median and mean NIS with what chi-square
expects, the band of the median of that many independent draws, and the shares gated and
down-weighted. :func:`nees` gives the position and velocity NEES at the solution's epochs
against a truth trajectory. The report of ``inscomp navigate`` shows both.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["NisRow", "nis_summary", "median_band", "nees", "KINDS"]

#: Kinds of update: name, degrees of freedom.
KINDS = (("GNSS position", 3), ("GNSS velocity", 3), ("GNSS heading", 1), ("odometer", 1),
         ("NHC", 2), ("ZUPT", 3), ("ZARU", 3))


def median_band(dof: int, n: int, probability: float = 0.95) -> tuple[float, float]:
    """Two-sided band of the median of ``n`` independent chi-square(``dof``) draws (the
    quantiles at ``0.5 -/+ z sqrt(0.25 / n)``)."""
    from scipy.stats import chi2, norm

    z = float(norm.ppf(0.5 + probability / 2))
    h = z * np.sqrt(0.25 / max(n, 1))
    lo, hi = max(0.5 - h, 1e-9), min(0.5 + h, 1 - 1e-9)
    return float(chi2.ppf(lo, dof)), float(chi2.ppf(hi, dof))


@dataclass(frozen=True)
class NisRow:
    """NIS statistics of one kind of update.

    Attributes
    ----------
    kind : str
    dof : int
    n : int
        Updates tried (accepted, down-weighted, re-acquired or rejected).
    median, mean : float
        Of their NIS (NaN without updates).
    expected_median : float
        Median of chi-square(dof).
    band : (float, float)
        95 % band of the median of ``n`` independent draws.
    gated_pct, weighted_pct : float
        Shares rejected by the gate and accepted with an inflated R [%].
    """

    kind: str
    dof: int
    n: int
    median: float
    mean: float
    expected_median: float
    band: tuple
    gated_pct: float
    weighted_pct: float

    @property
    def in_band(self) -> bool:
        return bool(self.band[0] <= self.median <= self.band[1])

    def as_dict(self) -> dict:
        return {"kind": self.kind, "dof": self.dof, "n": self.n, "median": self.median,
                "mean": self.mean, "expected_median": self.expected_median,
                "band": list(self.band), "gated_pct": self.gated_pct,
                "weighted_pct": self.weighted_pct}


def _row(kind, dof, nis, status=None) -> NisRow:
    from scipy.stats import chi2

    nis = np.asarray(nis, dtype=np.float64)
    if status is None:
        tried = np.isfinite(nis)
        gated = weighted = np.zeros_like(tried)
    else:
        status = np.asarray(status)
        tried = np.isin(status, (1, 2, 3, 5)) & np.isfinite(nis)
        gated, weighted = status == 2, status == 5
    n = int(tried.sum())
    x = nis[tried]
    med = float(np.median(x)) if n else float("nan")
    mean = float(np.mean(x)) if n else float("nan")
    return NisRow(kind=kind, dof=dof, n=n, median=med, mean=mean,
                  expected_median=float(chi2.ppf(0.5, dof)), band=median_band(dof, n),
                  gated_pct=100.0 * float(np.sum(gated & tried)) / max(n, 1),
                  weighted_pct=100.0 * float(np.sum(weighted & tried)) / max(n, 1))


def nis_summary(result) -> list[NisRow]:
    """NIS statistics of each kind of update that ran in a forward solution.

    Parameters
    ----------
    result : FusionResult
        The filter's solution (:func:`inscomp.nav.fusion.fuse`).

    Returns
    -------
    list of NisRow
        Only the kinds with at least one update.
    """
    rows = [_row("GNSS position", 3, result.gnss_nis[:, 0], result.gnss_status[:, 0]),
            _row("GNSS velocity", 3, result.gnss_nis[:, 1], result.gnss_status[:, 1]),
            _row("GNSS heading", 1, result.gnss_nis[:, 2], result.gnss_status[:, 2]),
            _row("odometer", 1, result.odo_nis, result.odo_status),
            _row("NHC", 2, result.constraint_nis[:, 0]),
            _row("ZUPT", 3, result.constraint_nis[:, 1]),
            _row("ZARU", 3, result.constraint_nis[:, 2])]
    return [r for r in rows if r.n]


def nees(result, truth) -> dict:
    """Position and velocity NEES of a solution against a truth trajectory.

    Parameters
    ----------
    result : FusionResult
    truth : dict of (k,) ndarray
        ``time`` [s], ``lat_deg``, ``lon_deg``, ``height_m`` and optionally ``vn, ve, vd``
        [m/s] of the IMU, interpolated linearly to the solution's epochs.

    Returns
    -------
    dict
        ``time`` (N,), ``pos`` (N,) and, with velocities, ``vel`` (N,): the NEES (3 dof
        each; NaN outside the truth's span).
    """
    from inscomp.nav import earth

    tt = np.asarray(truth["time"], dtype=np.float64)
    t = np.asarray(result.time)
    inside = (t >= tt[0]) & (t <= tt[-1])
    la = np.interp(t, tt, np.deg2rad(np.asarray(truth["lat_deg"], dtype=np.float64)))
    lo = np.interp(t, tt, np.unwrap(np.deg2rad(np.asarray(truth["lon_deg"], dtype=np.float64))))
    hh = np.interp(t, tt, np.asarray(truth["height_m"], dtype=np.float64))
    lon = np.unwrap(np.asarray(result.lon))
    lon = lon - 2 * np.pi * np.round((lon - lo) / (2 * np.pi))
    e = earth.dlla_to_ned(np.asarray(result.lat) - la, lon - lo, np.asarray(result.height) - hh,
                          la, hh)
    out = {"time": t}

    def quad(err, P):
        with np.errstate(invalid="ignore"):
            x = np.linalg.solve(P, err[..., None])[..., 0]
        v = np.einsum("ki,ki->k", err, x)
        return np.where(inside, v, np.nan)

    out["pos"] = quad(e, result.P_pos)
    if all(c in truth for c in ("vn", "ve", "vd")):
        v = np.stack([np.interp(t, tt, np.asarray(truth[c], dtype=np.float64))
                      for c in ("vn", "ve", "vd")], axis=1)
        out["vel"] = quad(np.asarray(result.v_n) - v, result.P_vel)
    return out
