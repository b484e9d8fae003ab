"""The report of ``inscomp navigate``: track, errors and 1-sigma envelopes, outages shaded,
the filter's NIS per kind of update against its chi-square band (and the NEES against a
truth)."""

from __future__ import annotations

import numpy as np

from inscomp.errors import InputError
from inscomp.nav.consistency import nees, nis_summary
from inscomp.nav.outages import withheld_mask
from inscomp.nav.score import antenna_positions, score_withheld

__all__ = ["navigation_report"]


def navigation_report(result, folder, *, truth=None, title="inscomp navigate"):
    """Write an HTML report: track, errors and 1-sigma envelopes vs time, outages shaded.

    Parameters
    ----------
    result : NavResult
    folder : str or Path
        Report folder (replaced atomically).
    truth : dict of (k,) ndarray, optional
        Truth columns (``time, lat_deg, lon_deg, height_m``) to plot errors against;
        without it, differences to all GNSS epochs are shown (withheld ones included).
    title : str

    Returns
    -------
    Path
    """
    from inscomp.nav import earth
    from inscomp.report.html import Report

    rep = Report(title)
    sol = result.solution
    fwd = result.forward
    g = result.gnss
    lat0, lon0, h0 = float(g.lat[0]), float(g.lon[0]), float(g.height[0])
    r_sol = earth.dlla_to_ned(sol.lat - lat0, sol.lon - lon0, sol.height - h0, lat0, h0)
    r_g = earth.dlla_to_ned(g.lat - lat0, g.lon - lon0, g.height - h0, lat0, h0)
    rel = lambda t: t - result.t0  # noqa: E731
    lines = [f"{len(result.windows)} withheld window(s); {int(result.used.sum())} of {g.m} GNSS "
             f"epochs used; solution: "
             f"{'smoothed (RTS)' if result.smoothed is not None else 'filter'}"]
    rep.add_text("Summary", "\n\n".join(lines + list(result.notes)))
    # scores
    rows = []
    if result.withheld.any():
        for label, smoothed in (("filter", False), ("smoother", True)):
            if smoothed and result.smoothed is None:
                continue
            for q, qname in ((1, "fixed (Q=1)"), (None, "all")):
                try:
                    s = score_withheld(result, quality=q, smoothed=smoothed)
                except InputError:
                    continue
                rows.append([label, qname, s.n, s.rms_m, s.p50_m, s.p95_m, s.max_m])
        if rows:
            rep.add_table("Horizontal error at withheld GNSS epochs",
                          ["solution", "epochs", "n", "RMS [m]", "median [m]", "95 % [m]",
                           "max [m]"], rows)
    # consistency: NIS per kind of update (and NEES against a truth)
    nis_rows = [[r.kind, r.dof, r.n, r.median, r.expected_median,
                 f"{r.band[0]:.2f}-{r.band[1]:.2f}", "yes" if r.in_band else "no",
                 r.gated_pct, r.weighted_pct] for r in nis_summary(fwd)]
    if nis_rows:
        rep.add_table("Consistency of the forward filter: NIS per kind of update",
                      ["update", "dof", "n", "median NIS", "chi2 median", "95 % band",
                       "in band", "gated [%]", "down-weighted [%]"], nis_rows)
    if truth is not None:
        ne = nees(sol, truth)
        ne_rows = []
        for key, name in (("pos", "position"), ("vel", "velocity")):
            v = ne.get(key)
            if v is not None and np.isfinite(v).any():
                v = v[np.isfinite(v)]
                ne_rows.append([name, 3, v.size, float(np.median(v)), float(np.mean(v)), 2.366,
                                3.0])
        if ne_rows:
            rep.add_table("NEES of the solution against the truth",
                          ["state", "dof", "epochs", "median", "mean", "chi2 median",
                           "chi2 mean"], ne_rows)
    # track
    fig, ax = rep.figure(1, 1, width_in=7.0, height_in=6.5, sharex=False)
    a = ax[0, 0]
    a.plot(r_g[result.used, 1], r_g[result.used, 0], ".", ms=3, color="0.6", label="GNSS used")
    if result.withheld.any():
        a.plot(r_g[result.withheld, 1], r_g[result.withheld, 0], ".", ms=3, color="tab:orange",
               label="GNSS withheld")
    a.plot(r_sol[:, 1], r_sol[:, 0], "-", lw=1.0, color="tab:blue", label="INS/GNSS")
    out = withheld_mask(sol.time, result.windows, result.t0)
    if out.any():
        r_out = np.where(out[:, None], r_sol, np.nan)
        a.plot(r_out[:, 1], r_out[:, 0], "-", lw=2.0, color="tab:red", label="coasting (outage)")
    if truth is not None:
        r_t = earth.dlla_to_ned(np.deg2rad(truth["lat_deg"]) - lat0,
                                np.deg2rad(truth["lon_deg"]) - lon0, truth["height_m"] - h0,
                                lat0, h0)
        a.plot(r_t[:, 1], r_t[:, 0], "--", lw=0.8, color="k", label="truth")
    a.set_xlabel("east [m]")
    a.set_ylabel("north [m]")
    a.set_aspect("equal", adjustable="datalim")
    a.grid(True, alpha=0.3)
    a.legend(fontsize=8)
    rep.add_figure("track", fig, "Track in a local north-east frame about the first GNSS fix")
    # errors vs time
    fig, ax = rep.figure(3, 1)
    names = ("north [m]", "east [m]", "down [m]")
    if truth is not None:
        tt = np.asarray(truth["time"], float)
        la = np.interp(sol.time, tt, np.deg2rad(truth["lat_deg"]))
        lo = np.interp(sol.time, tt, np.unwrap(np.deg2rad(truth["lon_deg"])))
        hh = np.interp(sol.time, tt, truth["height_m"])
        err = earth.dlla_to_ned(sol.lat - la, sol.lon - lo, sol.height - hh, la, hh)
        for j in range(3):
            ax[j, 0].plot(rel(sol.time), err[:, j], lw=0.8, label="error vs truth")
        err_t = rel(sol.time)
        caption = "Position error against the truth with the filter's +/-3 sigma"
    else:
        la, lo, hh = antenna_positions(sol, result.lever_arm_b, g.time)
        err = earth.dlla_to_ned(la - g.lat, lo - g.lon, hh - g.height, g.lat, g.height)
        err_t = rel(g.time)
        for j in range(3):
            ax[j, 0].plot(err_t[result.used], err[result.used, j], ".", ms=2, color="0.5",
                          label="used epochs")
            if result.withheld.any():
                ax[j, 0].plot(err_t[result.withheld], err[result.withheld, j], ".", ms=3,
                              color="tab:red", label="withheld epochs")
        caption = ("Solution (at the antenna) minus GNSS at every epoch, with the filter's "
                   "+/-3 sigma")
    for j in range(3):
        s = 3 * sol.sd[:, j]
        ax[j, 0].fill_between(rel(sol.time), -s, s, color="tab:blue", alpha=0.15,
                              label="+/-3 sigma")
        ax[j, 0].set_ylabel(names[j])
        ax[j, 0].grid(True, alpha=0.3)
        for w0, w1 in result.windows:
            ax[j, 0].axvspan(w0, w1, color="tab:orange", alpha=0.12)
    ax[0, 0].legend(fontsize=7, loc="upper left")
    ax[2, 0].set_xlabel("time from start [s] (outages shaded)")
    rep.add_figure("errors", fig, caption)
    # velocity / attitude sigmas and NIS
    fig, ax = rep.figure(3, 1)
    hsd = np.hypot(fwd.sd[:, 0], fwd.sd[:, 1])
    ax[0, 0].semilogy(rel(fwd.time), hsd, lw=0.8, label="filter")
    if result.smoothed is not None:
        ax[0, 0].semilogy(rel(sol.time), np.hypot(sol.sd[:, 0], sol.sd[:, 1]), lw=0.8,
                          label="smoother")
    ax[0, 0].set_ylabel("horiz. 1-sigma [m]")
    ax[0, 0].legend(fontsize=7)
    ax[1, 0].plot(rel(sol.time), np.rad2deg(sol.sd_rpy), lw=0.8)
    ax[1, 0].set_ylabel("att. 1-sigma [deg]")
    ax[1, 0].legend(["roll", "pitch", "yaw"], fontsize=7)
    ok = fwd.gnss_status[:, 0] == 1
    ax[2, 0].semilogy(rel(g.time[ok]), fwd.gnss_nis[ok, 0], ".", ms=2, label="NIS position")
    rej = fwd.gnss_status[:, 0] == 2
    if rej.any():
        ax[2, 0].semilogy(rel(g.time[rej]), fwd.gnss_nis[rej, 0], "x", color="tab:red",
                          label="rejected")
    ax[2, 0].set_ylabel("NIS")
    ax[2, 0].legend(fontsize=7)
    ax[2, 0].set_xlabel("time from start [s]")
    for a in ax[:, 0]:
        a.grid(True, alpha=0.3)
        for w0, w1 in result.windows:
            a.axvspan(w0, w1, color="tab:orange", alpha=0.12)
    rep.add_figure("uncertainty", fig, "Filter uncertainty and normalised innovations")
    rep.add_settings(result.settings)
    return rep.write(folder)
