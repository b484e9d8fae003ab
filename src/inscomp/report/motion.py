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

    from inscomp.report.html import Report

    t = np.asarray(time, dtype=np.float64)
    rel = t - t[0]
    cols = result.columns(t)
    o = result.options
    rep = Report("inscomp motion")
    f0 = result.omega0 / (2 * np.pi)
    rep.add_text("Summary", f"{source}: {t.size} samples, {rel[-1]:.1f} s; mode {o.mode}, "
                            f"attitude {o.attitude}, displacement {o.displacement}, lever arm "
                            f"{list(o.lever_arm_m)} m (body FRD). Mean period of the sea found "
                            f"by the VRU: {1.0 / f0 if f0 > 0 else float('nan'):.2f} s. "
                            f"Heave up, surge forward, sway to starboard, about the mean "
                            f"position.")
    if reference:
        rows = score_motion(cols, reference, time=t)
        rep.add_table("Errors against the reference (after the first 60 s)",
                      ["column", "RMS error", "correlation", "% of Hs", "unit"], rows)
    fig, ax = rep.figure(3, 1, width_in=9.0, height_in=7.5)
    for a, c in zip(ax[:, 0], _ANGLES, strict=True):
        a.plot(rel, cols[c], lw=0.7, label="inscomp")
        if reference and c in reference:
            a.plot(rel, reference[c], "--", lw=0.7, color="k", label="reference")
        a.set_ylabel(c)
    ax[0, 0].legend(loc="upper right")
    ax[-1, 0].set_xlabel("time [s]")
    rep.add_figure("attitude", fig, "Roll, pitch and yaw [deg].")
    fig, ax = rep.figure(3, 1, width_in=9.0, height_in=7.5)
    for a, c in zip(ax[:, 0], _DISPL, strict=True):
        a.plot(rel, cols[c], lw=0.7, label="inscomp")
        if reference and c in reference:
            a.plot(rel, reference[c], "--", lw=0.7, color="k", label="reference")
        a.set_ylabel(c)
    ax[0, 0].legend(loc="upper right")
    ax[-1, 0].set_xlabel("time [s]")
    rep.add_figure("displacement", fig, "Heave (up), surge (forward), sway (starboard) "
                                            "[m].")
    fs = 1.0 / float(np.median(np.diff(t)))
    nper = int(min(t.size, max(256, 2 ** int(np.log2(max(256, 200 * fs))))))
    fig, ax = rep.figure(1, 1, width_in=9.0, height_in=4.0)
    a = ax[0, 0]
    for c in _DISPL:
        f, P = welch(cols[c], fs=fs, nperseg=nper)
        a.semilogy(f, np.maximum(P, 1e-12), lw=0.8, label=c)
    if reference and "heave_m" in reference:
        f, P = welch(reference["heave_m"], fs=fs, nperseg=nper)
        a.semilogy(f, np.maximum(P, 1e-12), "--", color="k", lw=0.8, label="reference heave")
    a.set_xlim(0.0, min(1.0, fs / 2))
    a.set_xlabel("frequency [Hz]")
    a.set_ylabel("PSD [m^2/Hz]")
    a.legend(loc="upper right")
    rep.add_figure("spectra", fig, "Spectra of the displacements (Welch).")
    rep.add_settings({"mode": o.mode, "attitude": o.attitude, "displacement": o.displacement,
                      "lever_arm_m": list(o.lever_arm_m), "delay_s": o.delay_s})
    return rep.write(folder)
