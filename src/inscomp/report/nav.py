"""The report of ``inscomp navigate``: track, errors and 1-sigma envelopes, outages shaded,
the filter's NIS per kind of update against its chi-square band (and the NEES against a
truth).

Memory does not grow with the solution: it is read :data:`ROWS` epochs at a time (a spilled
solution's pages given back after each) and what the figures draw is kept bounded, the
series over time as min/max envelopes (:class:`inscomp._envelope.Envelope`: every sample
while a series has at most ``2 BINS``, bands over bins of samples beyond), the track as every
k-th epoch (at most :data:`TRACK_POINTS`, with the ends of each outage). The numbers in the
tables come from every epoch (:func:`~inscomp.nav.score.score_withheld`,
:func:`~inscomp.nav.consistency.nis_summary`, :func:`~inscomp.nav.consistency.nees_summary`,
each read in pieces as well).
"""

from __future__ import annotations

import numpy as np

from inscomp._envelope import BINS, Envelope
from inscomp.errors import InputError
from inscomp.nav.consistency import nees_summary, nis_summary
from inscomp.nav.outages import withheld_mask
from inscomp.nav.score import antenna_positions, score_withheld
from inscomp.report.html import draw_band, legend_outside, percent, plain_log_ticks, sig

__all__ = ["navigation_report", "ROWS", "TRACK_POINTS"]

#: Epochs of the solution read at a time.
ROWS = 1 << 16
#: Points of the track drawn at most (every k-th epoch beyond, and the ends of each outage).
TRACK_POINTS = 20_000

#: 95 % quantile of the chi-square distribution with 3 degrees of freedom (NIS of a position).
_CHI2_3DOF_95 = 7.8147


def _gap_index(t) -> np.ndarray:
    """Indices ``i`` of the GNSS epochs after which the input has no epoch for longer than
    five nominal intervals and than 2 s."""
    t = np.asarray(t, float)
    if t.size < 3:
        return np.zeros(0, np.int64)
    d = np.diff(t)
    return np.flatnonzero(d > max(5.0 * float(np.median(d)), 2.0))


def _gnss_gaps(t_rel) -> list:
    """Spans [s] without a GNSS epoch in the input: longer than five nominal intervals and
    than 2 s."""
    t_rel = np.asarray(t_rel, float)
    return [(float(t_rel[i]), float(t_rel[i + 1])) for i in _gap_index(t_rel)]


def _shade(ax, windows, gaps, *, labels: bool) -> None:
    """Withheld windows in orange, spans without GNSS in the input in grey."""
    for k, (w0, w1) in enumerate(windows):
        ax.axvspan(w0, w1, color="tab:orange", alpha=0.15, lw=0,
                   label="GNSS withheld" if labels and k == 0 else None)
    for k, (g0, g1) in enumerate(gaps):
        ax.axvspan(g0, g1, color="0.5", alpha=0.18, lw=0,
                   label="no GNSS in the input" if labels and k == 0 else None)


class _Series:
    """What the figures draw of a solution, gathered in one pass over its epochs, ``ROWS`` at
    a time: the track (every ``stride``-th epoch, the ends of each outage and the last
    epoch), whether those epochs coast, and the envelopes of the errors against a truth, of
    the solution's 1-sigma and of the filter's (and smoother's) horizontal and attitude
    1-sigma."""

    def __init__(self, result, origin, truth, *, bins: int):
        from inscomp.nav import earth

        rows = ROWS
        sol, fwd = result.solution, result.forward
        lat0, lon0, h0 = origin
        n = fwd.time.size
        smoothed = result.smoothed is not None
        self.stride = max(1, -(-n // TRACK_POINTS))
        self.err = Envelope(3, bins=bins) if truth is not None else None
        self.sd = Envelope(3, bins=bins)           # the solution's position 1-sigma [m]
        self.hsd = Envelope(1, bins=bins)          # the filter's horizontal 1-sigma [m]
        self.hsd_smooth = Envelope(1, bins=bins) if smoothed else None
        self.sd_rpy = Envelope(3, bins=bins)       # the solution's attitude 1-sigma [deg]
        track, coast = [], []
        if truth is not None:
            tt = np.asarray(truth["time"], float)
            t_lat = np.deg2rad(truth["lat_deg"])
            t_lon = np.unwrap(np.deg2rad(truth["lon_deg"]))
            t_h = np.asarray(truth["height_m"], float)
        before = None            # whether the epoch before the piece coasted
        last = None              # the previous piece's last point, and whether it is kept
        for a in range(0, n, rows):
            sl = slice(a, min(n, a + rows))
            s = sol.rows(sl)
            f = fwd.rows(sl) if smoothed else s
            t = np.asarray(s.time, dtype=np.float64)
            r = earth.dlla_to_ned(s.lat - lat0, s.lon - lon0, s.height - h0, lat0, h0)
            out = withheld_mask(t, result.windows, result.t0)
            keep = (np.arange(sl.start, sl.stop) % self.stride) == 0
            change = np.flatnonzero(np.diff(np.concatenate([[out[0] if before is None
                                                             else before], out])))
            keep[change] = True                      # the first epoch after a change
            keep[np.maximum(change - 1, 0)] = True   # and the last before it
            if sl.stop == n:
                keep[-1] = True
            if last is not None and change.size and change[0] == 0 and not last[2]:
                track.append(last[0][None, :])       # the change is at the piece's start:
                coast.append(np.array([last[1]]))    # the last epoch before it, kept late
            before = bool(out[-1])
            last = (r[-1, :2].copy(), before, bool(keep[-1]))
            track.append(r[keep, :2])
            coast.append(out[keep])
            if truth is not None:
                la = np.interp(t, tt, t_lat)
                lo = np.interp(t, tt, t_lon)
                hh = np.interp(t, tt, t_h)
                self.err.push(t, earth.dlla_to_ned(s.lat - la, s.lon - lo, s.height - hh, la,
                                                   hh))
            self.sd.push(t, s.sd[:, :3])
            self.hsd.push(t, np.hypot(f.sd[:, 0], f.sd[:, 1]))
            if smoothed:
                self.hsd_smooth.push(t, np.hypot(s.sd[:, 0], s.sd[:, 1]))
            self.sd_rpy.push(t, np.rad2deg(s.sd_rpy))
            for x in (sol, fwd):
                x.release()
        self.track = np.concatenate(track) if track else np.zeros((0, 2))
        self.coast = np.concatenate(coast) if coast else np.zeros(0, bool)


def _gnss_bands(time, values, mask, bins: int) -> list:
    """The envelopes of ``values`` (m,) or (m, k) at GNSS epochs ``time``, NaN where ``mask``
    is False (a band breaks where no epoch of the kind is), one for each part between the
    spans without GNSS (:func:`_gnss_gaps`; a bin never spans one), their bins shared out by
    the parts' epochs."""
    time = np.asarray(time, float)
    v = np.where(mask[:, None] if np.ndim(values) == 2 else mask, values, np.nan)
    width = v.shape[1] if v.ndim == 2 else 1
    m = time.size
    cuts = [0, *(_gap_index(time) + 1), m]
    out = []
    for a, b in zip(cuts[:-1], cuts[1:], strict=True):
        env = Envelope(width, bins=max(1, -(-bins * (b - a) // max(m, 1))))
        env.push(time[a:b], v[a:b])
        out.append(env.band())
    return out


def _draw_parts(ax, bands, column: int = 0, *, label: str, **kw) -> None:
    """:func:`draw_band` of each part, the label on the first ("(min–max)" added where drawn
    as bands)."""
    binned = any(not b.exact for b in bands)
    for k, b in enumerate(bands):
        draw_band(ax, b, column, label=(label + (" (min–max)" if binned else "")) if k == 0
                  else None, **kw)


def _every(k: int, *arrays):
    """Every ``k``-th row of each array (a track drawn as points)."""
    return tuple(np.asarray(x)[::k] for x in arrays)


def navigation_report(result, folder, *, truth=None, title="inscomp navigate",
                      bins: int | None = None):
    """Write an HTML report: track, errors and 1-sigma envelopes vs time, outages shaded.

    Memory does not grow with the solution (see the module docstring).

    Parameters
    ----------
    result : NavResult
    folder : str or Path
        Report folder (replaced atomically).
    truth : dict of (k,) ndarray, optional
        Truth columns (``time, lat_deg, lon_deg, height_m``) to plot errors against;
        without it, differences to all GNSS epochs are shown (withheld ones included).
    title : str
    bins : int, optional
        Bins of the envelopes (:class:`inscomp._envelope.Envelope`, default
        :data:`~inscomp._envelope.BINS`): a series of up to ``2 bins`` epochs is drawn
        sample by sample.

    Returns
    -------
    Path
    """
    from inscomp.nav import earth
    from inscomp.report.html import Report

    bins = bins or BINS
    rep = Report(title)
    fwd = result.forward
    g = result.gnss
    lat0, lon0, h0 = float(g.lat[0]), float(g.lon[0]), float(g.height[0])
    r_g = earth.dlla_to_ned(g.lat - lat0, g.lon - lon0, g.height - h0, lat0, h0)
    rel = lambda t: t - result.t0  # noqa: E731
    lines = [f"{len(result.windows)} withheld window(s); {int(result.used.sum())} of {g.m} GNSS "
             f"epochs used; solution: "
             f"{'smoothed (RTS)' if result.smoothed is not None else 'filter'}"]
    gaps = _gnss_gaps(rel(g.time))
    if gaps:
        lines.append(f"GNSS absent from the input in {len(gaps)} span(s) ("
                     + ", ".join(f"{g0:.1f}–{g1:.1f} s" for g0, g1 in gaps)
                     + " from the start): the INS coasts there too (shaded grey)")
    rep.add_text("Summary", "\n\n".join(lines + list(result.notes)))
    # scores: the RTK-fixed epochs and all withheld ones (one row where they are the same)
    rows = []
    if result.withheld.any():
        for label, smoothed in (("filter", False), ("smoother", True)):
            if smoothed and result.smoothed is None:
                continue
            scored = []
            for q in ((1, None) if g.quality is not None else (None,)):
                try:
                    scored.append((q, score_withheld(result, quality=q, smoothed=smoothed)))
                except InputError:
                    continue
            if len(scored) == 2 and scored[0][1].n == scored[1][1].n:
                scored = [("all-fixed", scored[1][1])]
            names = {1: "RTK fixed (Q=1)", None: "all withheld",
                     "all-fixed": "all withheld (all RTK fixed)"}
            rows.extend([label, names[q], sc.n, sig(sc.rms_m), sig(sc.p50_m), sig(sc.p95_m),
                         sig(sc.max_m)] for q, sc in scored)
        if rows:
            rep.add_table("Horizontal error at withheld GNSS epochs",
                          ["solution", "epochs scored", "epochs", "RMS [m]",
                           "median [m]", "95 % [m]", "max [m]"], rows,
                          note="Solution at the antenna against the GNSS fixes the filter did "
                               "not see.")
    # consistency: NIS per kind of update (and NEES against a truth)
    nis_rows = [[r.kind, r.dof, r.n, sig(r.median), sig(r.expected_median),
                 f"{sig(r.band[0])}–{sig(r.band[1])}", r.in_band, percent(r.gated_pct),
                 percent(r.weighted_pct)] for r in nis_summary(fwd)]
    if nis_rows:
        rep.add_table("Consistency of the forward filter: NIS per kind of update",
                      ["update", "dof", "updates", "median NIS", "χ² median", "95 % band",
                       "in band", "gated [%]", "down-weighted [%]"], nis_rows,
                      note="NIS is dimensionless; the band is the 95 % band of the median of "
                           "that many χ² draws. A median above it: the filter is overconfident "
                           "for that update; below it: its noise is set too high (or, for NHC "
                           "and ZUPT, the constraint holds better than assumed).")
    if truth is not None:
        ne = nees_summary(result.solution, truth)
        ne_rows = [[name, 3, ne[key][0], sig(ne[key][1]), sig(ne[key][2]), "2.37", "3"]
                   for key, name in (("pos", "position"), ("vel", "velocity"))
                   if key in ne and ne[key][0]]
        if ne_rows:
            rep.add_table("NEES of the solution against the truth",
                          ["state", "dof", "epochs", "median NEES", "mean NEES", "χ² median",
                           "χ² mean"], ne_rows,
                          note="Of the " + ("smoothed" if result.smoothed is not None
                                            else "filter's") + " solution; the truth is "
                               "compared at the IMU, so a missing or wrong lever arm "
                               "(--lever-arm-m) shows here as a large NEES.")
    ser = _Series(result, (lat0, lon0, h0), truth, bins=bins)
    n_epochs = fwd.time.size
    # track
    fig, ax = rep.figure(1, 1, width_in=7.5, height_in=6.5, sharex=False, layout="constrained")
    a = ax[0, 0]
    k_g = max(1, -(-g.m // TRACK_POINTS))
    a.plot(*_every(k_g, r_g[result.used, 1], r_g[result.used, 0]), ".", ms=3, color="0.6",
           label="GNSS used")
    if result.withheld.any():
        a.plot(*_every(k_g, r_g[result.withheld, 1], r_g[result.withheld, 0]), ".", ms=3,
               color="tab:orange", label="GNSS withheld")
    a.plot(ser.track[:, 1], ser.track[:, 0], "-", lw=1.0, color="tab:blue", label="INS/GNSS")
    if ser.coast.any():
        r_out = np.where(ser.coast[:, None], ser.track, np.nan)
        a.plot(r_out[:, 1], r_out[:, 0], "-", lw=2.0, color="tab:red", label="coasting (outage)")
    if truth is not None:
        r_t = earth.dlla_to_ned(np.deg2rad(truth["lat_deg"]) - lat0,
                                np.deg2rad(truth["lon_deg"]) - lon0, truth["height_m"] - h0,
                                lat0, h0)
        k_t = max(1, -(-r_t.shape[0] // TRACK_POINTS))
        a.plot(*_every(k_t, r_t[:, 1], r_t[:, 0]), "--", lw=0.8, color="k", label="truth")
    a.plot(0.0, 0.0, "k^", ms=6, label="first GNSS fix")
    a.set_xlabel("east [m]")
    a.set_ylabel("north [m]")
    a.set_aspect("equal", adjustable="datalim")
    a.grid(True, alpha=0.3)
    legend_outside(a)
    every = (f"; the solution drawn every {ser.stride} epochs of {n_epochs}"
             if ser.stride > 1 else "")
    rep.add_figure("track", fig, "Track in the local north-east plane about the first GNSS fix "
                                 f"(north up){every}")
    # errors vs time
    kind = "smoother" if result.smoothed is not None else "filter"
    sd = ser.sd.band()
    binned = _binned(sd)
    fig, ax = rep.figure(3, 1, layout="constrained")
    names = ("north error [m]", "east error [m]", "down error [m]")
    if truth is not None:
        err = ser.err.band()
        for j in range(3):
            draw_band(ax[j, 0], err, j, t0=result.t0, color="C0", lw=0.8,
                      label="solution − truth" + (" (min–max)" if not err.exact else ""))
        caption = (f"Position error (solution minus truth, NED) with ±3σ of the {kind}'s "
                   f"position")
    else:
        la, lo, hh = antenna_positions(result.solution, result.lever_arm_b, g.time)
        err = earth.dlla_to_ned(la - g.lat, lo - g.lon, hh - g.height, g.lat, g.height)
        used = _gnss_bands(g.time, err, result.used, bins)
        out = _gnss_bands(g.time, err, result.withheld, bins) if result.withheld.any() else None
        for j in range(3):
            _draw_parts(ax[j, 0], used, j, t0=result.t0, style="dots", ms=2, color="0.5",
                        label="used epochs")
            if out is not None:
                _draw_parts(ax[j, 0], out, j, t0=result.t0, style="dots", ms=3,
                            color="tab:red", label="withheld epochs")
        caption = (f"Solution (at the antenna) minus GNSS at every epoch, NED, with ±3σ of the "
                   f"{kind}'s position (the GNSS's own error is not in the band)")
    for j in range(3):
        draw_band(ax[j, 0], sd, j, t0=result.t0, scale=3.0, symmetric=True, color="tab:blue",
                  label=f"±3σ ({kind})")
        ax[j, 0].set_ylabel(names[j])
        ax[j, 0].grid(True, alpha=0.3)
        _shade(ax[j, 0], result.windows, gaps, labels=j == 0)
    legend_outside(ax[0, 0])
    ax[2, 0].set_xlabel("time from start [s]")
    rep.add_figure("errors", fig, caption + binned)
    # velocity / attitude sigmas and NIS
    fig, ax = rep.figure(3, 1, layout="constrained")
    for a in ax[:, 0]:
        a.set_yscale("log")
    draw_band(ax[0, 0], ser.hsd.band(), t0=result.t0, color="C0", label="filter")
    if ser.hsd_smooth is not None:
        draw_band(ax[0, 0], ser.hsd_smooth.band(), t0=result.t0, color="C1", label="smoother")
    ax[0, 0].set_ylabel("horizontal 1σ [m]")
    # the heading's sigma before alignment (about 1 rad) would flatten roll and pitch
    rpy = ser.sd_rpy.band()
    for j, name in enumerate(("roll", "pitch", "yaw")):
        draw_band(ax[1, 0], rpy, j, t0=result.t0, color=f"C{j}", label=name)
    ax[1, 0].set_ylabel(f"attitude 1σ ({kind}) [deg]")
    ok = fwd.gnss_status[:, 0] == 1
    _draw_parts(ax[2, 0], _gnss_bands(g.time, fwd.gnss_nis[:, 0], ok, bins), t0=result.t0,
                style="dots", ms=2, color="C0", label="GNSS position")
    rej = fwd.gnss_status[:, 0] == 2
    if rej.any():
        _draw_parts(ax[2, 0], _gnss_bands(g.time, fwd.gnss_nis[:, 0], rej, bins),
                    t0=result.t0, style="dots", marker="x", ms=4, color="tab:red",
                    label="rejected by the gate")
    ax[2, 0].axhline(_CHI2_3DOF_95, color="k", ls=":", lw=0.8, label="χ²(3) 95 %")
    ax[2, 0].set_ylabel("NIS [-]")
    ax[2, 0].set_xlabel("time from start [s]")
    for j, a in enumerate(ax[:, 0]):
        a.grid(True, alpha=0.3)
        _shade(a, result.windows, gaps, labels=j == 0)
        plain_log_ticks(a.yaxis)
        legend_outside(a)
    rep.add_figure("uncertainty", fig, "Uncertainty (1σ) and the normalised innovations of "
                                       "the GNSS position updates (forward filter)" + binned)
    rep.add_settings(result.settings)
    return rep.write(folder)


def _binned(band) -> str:
    """What a caption says of series drawn as bands of bins (nothing when drawn whole)."""
    if band.exact:
        return ""
    step = (band.t_last[-1] - band.t_first[0]) / max(band.n - 1, 1)
    return (f"; {band.n} epochs, drawn as the minimum and maximum of each run of {band.block} "
            f"epochs (about {sig(band.block * step)} s)")
