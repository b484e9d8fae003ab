"""The report of ``inscomp motion``: attitude, displacement and spectra, reference scored."""

from __future__ import annotations

import numpy as np

__all__ = ["motion_report", "score_motion"]

_ANGLES = ("roll_deg", "pitch_deg", "yaw_deg")
_DISPL = ("heave_m", "surge_m", "sway_m")


def score_motion(columns: dict, reference: dict, *, skip_s: float = 60.0, time=None,
                 hs_m: float | None = None) -> list:
    """Errors of the output columns against reference columns of the same names.

    Parameters
    ----------
    columns, reference : dict of (n,) ndarray
        Output and reference (``roll_deg``, ``heave_m``, ...).
    skip_s : float
        Samples before ``time[0] + skip_s`` are left out (the filter's convergence) [s].
    time : (n,) ndarray, optional
        [s]; without it no sample is skipped.
    hs_m : float, optional
        The significant height ``4 sqrt(var(heave))`` of the reference by default [m].

    Returns
    -------
    list of [column, RMS error, correlation, % of Hs (blank but for displacements), unit]
    """
    n = len(next(iter(columns.values())))
    keep = np.ones(n, bool) if time is None else np.asarray(time) >= np.asarray(time)[0] + skip_s
    if "heave_m" in reference and hs_m is None:
        hs_m = 4.0 * float(np.std(reference["heave_m"][keep]))
    rows = []
    for c in _ANGLES + _DISPL + ("v_surge", "v_sway", "v_heave"):
        if c not in reference or c not in columns:
            continue
        e = np.asarray(columns[c], float)[keep] - np.asarray(reference[c], float)[keep]
        if c == "yaw_deg":
            e = (e + 180.0) % 360.0 - 180.0
        rms = float(np.sqrt(np.mean(e ** 2)))
        a, b = np.asarray(columns[c], float)[keep], np.asarray(reference[c], float)[keep]
        corr = float(np.corrcoef(a, b)[0, 1]) if np.std(a) > 0 and np.std(b) > 0 else float("nan")
        pct = 100.0 * rms / hs_m if (c in _DISPL and hs_m) else ""
        rows.append([c, rms, corr, pct, "deg" if c.endswith("_deg") else
                     ("m" if c.endswith("_m") else "m/s")])
    return rows


def motion_report(folder, time, result, *, source: str = "", reference: dict | None = None):
    """Write the HTML report of a motion run.

    Parameters
    ----------
    folder : str or Path
        Report folder (replaced atomically).
    time : (n,) ndarray
        [s].
    result : MotionResult
    source : str
        The input, for the summary.
    reference : dict of (n,) ndarray, optional
        Reference columns (a simulation's truth) to plot and score.

    Returns
    -------
    Path
    """
    from scipy.signal import welch

    from inscomp.report.html import Report, fixed, legend_outside, plain_log_ticks, sig

    t = np.asarray(time, dtype=np.float64)
    rel = t - t[0]
    cols = result.columns(t)
    o = result.options
    rep = Report("inscomp motion")
    f0 = result.omega0 / (2 * np.pi)
    rep.add_text("Summary", f"{source}: {t.size} samples, {rel[-1]:.1f} s; mode {o.mode}, "
                            f"attitude {o.attitude}, displacement {o.displacement}, lever arm "
                            f"{[float(f'{v:g}') for v in o.lever_arm_m]} m (body FRD). Mean "
                            f"period of the sea found by the VRU: "
                            f"{1.0 / f0 if f0 > 0 else float('nan'):.2f} s. Heave up, surge "
                            f"forward, sway to starboard, about the mean position; roll "
                            f"positive starboard down, pitch bow up, yaw from the heading at "
                            f"the first sample (gyro-only without a magnetometer: it drifts "
                            f"with the vertical gyro bias).")
    first = result.first_fault if result.faults and o.displacement == "vru" else -1
    if first >= 0:
        from inscomp.motion.pipeline import fault_text

        text = fault_text(result.faults, float(rel[first]), which="first")
        rep.add_text("Faults in the input", f"{text[0].upper()}{text[1:]}. Times are from "
                     f"the first sample, as in the figures.")
    if reference:
        rows = score_motion(cols, reference, time=t)
        hs = (4.0 * float(np.std(np.asarray(reference["heave_m"], float)[rel >= 60.0]))
              if "heave_m" in reference else None)
        by = {r[0]: r for r in rows}
        att = [[c, fixed(by[c][1], 3), fixed(by[c][2], 4)] for c in _ANGLES if c in by]
        if att:
            rep.add_table("Errors against the reference: attitude (after the first 60 s)",
                          ["column", "RMS error [deg]", "correlation [-]"], att,
                          note="yaw_deg is scored as it comes: without a magnetometer the "
                               "heading is the gyros' from the first sample, and its error "
                               "grows with the vertical gyro bias" if "yaw_deg" in by else "")
        dis = [[c, fixed(100.0 * by[c][1], 1), fixed(by[c][3], 2) if by[c][3] != "" else "—",
                fixed(by[c][2], 4)] for c in _DISPL if c in by]
        if dis:
            rep.add_table("Errors against the reference: displacement (after the first 60 s)",
                          ["column", "RMS error [cm]", "RMS error [% of Hs]",
                           "correlation [-]"], dis,
                          note=(f"Hs = 4 std of the reference heave after the first 60 s = "
                                f"{sig(hs)} m." if hs else ""))
        vel = [[c, fixed(100.0 * by[c][1], 1), fixed(by[c][2], 4)]
               for c in ("v_surge", "v_sway", "v_heave") if c in by]
        if vel:
            rep.add_table("Errors against the reference: velocity (after the first 60 s)",
                          ["column", "RMS error [cm/s]", "correlation [-]"], vel)
    # a long record drawn whole is a solid band of ink: the figures over time show a window
    # of about twenty wave periods from the middle, or around the first fault (the whole
    # record when shorter)
    span = max(120.0, 20.0 / f0) if f0 > 0 else 300.0
    mid = 0.5 * (rel[0] + rel[-1])
    if first >= 0:
        mid = min(max(rel[first] + span / 4, rel[0] + span / 2), rel[-1] - span / 2)
    if rel[-1] - rel[0] > 1.5 * span:
        win = (rel >= mid - span / 2) & (rel <= mid + span / 2)
        when = (f" ({span:.0f} s around the first fault)" if first >= 0 else
                f" ({span:.0f} s from the middle of the record)")
    else:
        win = np.ones(rel.size, bool)
        when = ""
    labels = {"roll_deg": "roll [deg]", "pitch_deg": "pitch [deg]", "yaw_deg": "yaw [deg]",
              "heave_m": "heave [m]", "surge_m": "surge [m]", "sway_m": "sway [m]"}
    for name, group, caption in (
            ("attitude", _ANGLES, "Roll, pitch and yaw"),
            ("displacement", _DISPL, "Heave (up), surge (forward), sway (starboard)")):
        fig, ax = rep.figure(3, 1, width_in=9.0, height_in=7.5, layout="constrained")
        for a, c in zip(ax[:, 0], group, strict=True):
            a.plot(rel[win], cols[c][win], lw=0.9, label="inscomp")
            if reference and c in reference:
                a.plot(rel[win], np.asarray(reference[c], float)[win], "--", lw=0.9,
                       color="k", label="reference")
            a.set_ylabel(labels[c])
            a.grid(True, alpha=0.3)
        legend_outside(ax[0, 0])
        ax[-1, 0].set_xlabel("time from the first sample [s]")
        rep.add_figure(name, fig, caption + when + ".")
    if reference:
        shown = [c for c in _ANGLES + _DISPL if c in reference]
        if shown:
            keep = rel >= 60.0
            fig, ax = rep.figure(2, 1, width_in=9.0, height_in=5.6, layout="constrained")
            for c in shown:
                e = np.asarray(cols[c], float) - np.asarray(reference[c], float)
                if c == "yaw_deg":
                    continue                          # a drift, not a wave error: in the table
                a = ax[0, 0] if c.endswith("_deg") else ax[1, 0]
                scale = 1.0 if c.endswith("_deg") else 100.0
                a.plot(rel[keep], scale * e[keep], lw=0.6, label=c)
            ax[0, 0].set_ylabel("attitude error [deg]")
            ax[1, 0].set_ylabel("displacement error [cm]")
            ax[1, 0].set_xlabel("time from the first sample [s]")
            for a in ax[:, 0]:
                a.axhline(0.0, color="k", lw=0.5)
                a.grid(True, alpha=0.3)
                legend_outside(a)
            rep.add_figure("errors", fig, "Errors against the reference (inscomp minus "
                                          "reference) after the first 60 s, over the whole "
                                          "record.")
    fs = 1.0 / float(np.median(np.diff(t)))
    nper = int(min(t.size, max(256, 2 ** int(np.log2(max(256, 200 * fs))))))
    fig, ax = rep.figure(1, 1, width_in=9.0, height_in=4.0, layout="constrained")
    a = ax[0, 0]
    peak = 0.0
    for c in _DISPL:
        f, P = welch(cols[c], fs=fs, nperseg=nper)
        peak = max(peak, float(P.max()))
        a.semilogy(f, np.maximum(P, 1e-12), lw=0.8, label=c)
    if reference and "heave_m" in reference:
        f, P = welch(reference["heave_m"], fs=fs, nperseg=nper)
        a.semilogy(f, np.maximum(P, 1e-12), "--", color="k", lw=0.8, label="reference heave")
    a.set_xlim(0.0, min(1.0, fs / 2))
    if peak > 0:
        a.set_ylim(max(1e-12, peak * 1e-10), peak * 3.0)   # the noise floor shows
    a.set_xlabel("frequency [Hz]")
    a.set_ylabel("PSD [m²/Hz]")
    a.grid(True, alpha=0.3)
    plain_log_ticks(a.yaxis)
    legend_outside(a)
    rep.add_figure("spectra", fig, f"Spectra of the displacements (Welch, {nper / fs:.0f} s "
                                   f"segments).")
    rep.add_settings({"mode": o.mode, "attitude": o.attitude, "displacement": o.displacement,
                      "lever_arm_m": list(o.lever_arm_m), "delay_s": o.delay_s})
    return rep.write(folder)
