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

__all__ = ["NisRow", "nis_summary", "median_band", "nees", "nees_summary", "KINDS"]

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


#: Epochs read at a time by :func:`nis_summary` and :func:`nees_summary` (a spilled
#: solution's pages given back after each).
ROWS = 1 << 16


def _stats_of_blocks(blocks) -> tuple[int, float, float]:
    """``(n, median, mean)`` of the values ``blocks()`` yields (finite float64 pieces, afresh
    on each call): the median exact (:func:`inscomp._spill.median_of_blocks`), the mean
    their sum over ``n`` (``np.mean``'s bits where one piece holds them all)."""
    from inscomp._spill import median_of_blocks

    n, total = 0, 0.0
    for x in blocks():
        n += x.size
        total += float(np.sum(x))
    if not n:
        return 0, float("nan"), float("nan")
    return n, median_of_blocks(blocks, n), total / n


def _column_row(kind, dof, result, col: int, rows: int) -> NisRow:
    """:func:`_row` of column ``col`` of ``result.constraint_nis`` (no status), read ``rows``
    epochs at a time: the numbers of the whole column."""
    from scipy.stats import chi2

    c = result.constraint_nis

    def blocks():
        for a in range(0, c.shape[0], rows):
            x = np.asarray(c[a:a + rows, col], dtype=np.float64)
            x = x[np.isfinite(x)]
            _release(result)
            yield x

    n, med, mean = _stats_of_blocks(blocks)
    return NisRow(kind=kind, dof=dof, n=n, median=med, mean=mean,
                  expected_median=float(chi2.ppf(0.5, dof)), band=median_band(dof, n),
                  gated_pct=0.0, weighted_pct=0.0)


def _release(result) -> None:
    release = getattr(result, "release", None)
    if release is not None:
        release()


def nis_summary(result, *, rows: int | None = None) -> list[NisRow]:
    """NIS statistics of each kind of update that ran in a forward solution.

    Parameters
    ----------
    result : FusionResult
        The filter's solution (:func:`inscomp.nav.fusion.fuse`); its per-epoch NIS (NHC,
        ZUPT, ZARU) read ``rows`` epochs at a time (default :data:`ROWS`), so a spilled
        solution is not held in memory (the numbers do not depend on ``rows``).

    Returns
    -------
    list of NisRow
        Only the kinds with at least one update.
    """
    step = rows or ROWS
    rows = [_row("GNSS position", 3, result.gnss_nis[:, 0], result.gnss_status[:, 0]),
            _row("GNSS velocity", 3, result.gnss_nis[:, 1], result.gnss_status[:, 1]),
            _row("GNSS heading", 1, result.gnss_nis[:, 2], result.gnss_status[:, 2]),
            _row("odometer", 1, result.odo_nis, result.odo_status),
            _column_row("NHC", 2, result, 0, step),
            _column_row("ZUPT", 3, result, 1, step),
            _column_row("ZARU", 3, result, 2, step)]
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
    return _nees_rows(result, _truth_arrays(truth), np.unwrap(np.asarray(result.lon)))


def nees_summary(result, truth, *, rows: int | None = None) -> dict:
    """The epochs, median and mean of :func:`nees` of a solution, computed ``rows`` epochs at
    a time (a spilled solution's pages given back after each; the finite values kept in a
    temporary file for the median), so memory does not grow with the solution.

    Parameters
    ----------
    result : FusionResult
    truth : dict of (k,) ndarray
        As :func:`nees`.
    rows : int, optional
        Epochs at a time (default :data:`ROWS`; the numbers do not depend on it).

    Returns
    -------
    dict
        ``pos`` and, with velocities in ``truth``, ``vel``: ``(n, median, mean)`` of the
        finite NEES (``n`` = 0 and NaN where none is finite); the median is
        ``np.median``'s, the mean a sum over ``n``.
    """
    from inscomp._spill import TempRows, release_rows
    from inscomp.nav import earth

    rows = rows or ROWS
    tr = _truth_arrays(truth)
    kinds = ("pos", "vel") if tr[4] is not None else ("pos",)
    n = result.time.size
    files = {k: TempRows(1) for k in kinds}
    try:
        unwrap = earth.Unwrap()
        for a in range(0, n, rows):
            sl = slice(a, min(n, a + rows))
            piece = _nees_rows(result.rows(sl), tr, unwrap(np.asarray(result.lon[sl])))
            _release(result)
            for k in kinds:
                v = piece[k]
                v = v[np.isfinite(v)]
                if v.size:
                    files[k].append(v[:, None])
        out = {}
        for k in kinds:
            f = files[k]
            if not f.n:
                out[k] = (0, float("nan"), float("nan"))
                continue
            m = f.map()

            def blocks(m=m):
                for a in range(0, m.shape[0], rows):
                    yield np.array(m[a:a + rows, 0])
                    release_rows(m, a, a + rows)

            out[k] = _stats_of_blocks(blocks)
        return out
    finally:
        for f in files.values():
            f.close()


def _truth_arrays(truth):
    """Time [s], latitude, unwrapped longitude [rad], height [m] and the velocities [m/s]
    (or None) of a truth as :func:`nees` interpolates them."""
    tt = np.asarray(truth["time"], dtype=np.float64)
    lat = np.deg2rad(np.asarray(truth["lat_deg"], dtype=np.float64))
    lon = np.unwrap(np.deg2rad(np.asarray(truth["lon_deg"], dtype=np.float64)))
    h = np.asarray(truth["height_m"], dtype=np.float64)
    vel = None
    if all(c in truth for c in ("vn", "ve", "vd")):
        vel = [np.asarray(truth[c], dtype=np.float64) for c in ("vn", "ve", "vd")]
    return tt, lat, lon, h, vel


def _nees_rows(result, tr, lon):
    """:func:`nees` of the epochs of ``result`` against the truth ``tr``
    (:func:`_truth_arrays`), ``lon`` the solution's longitude unwrapped along the whole
    solution [rad]."""
    from inscomp.nav import earth

    tt, tlat, tlon, th, tvel = tr
    t = np.asarray(result.time)
    inside = (t >= tt[0]) & (t <= tt[-1])
    la = np.interp(t, tt, tlat)
    lo = np.interp(t, tt, tlon)
    hh = np.interp(t, tt, th)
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
    if tvel is not None:
        v = np.stack([np.interp(t, tt, c) for c in tvel], axis=1)
        out["vel"] = quad(np.asarray(result.v_n) - v, result.P_vel)
    return out
