"""Figures and the HTML report of ``inscomp waves``: spectra, parameters over time, heave.

The figures only draw what :func:`inscomp.waves.sea_state` computed; tables show the numbers
rounded to what they mean (heights to the centimetre, periods to 0.1 s, directions to the
degree, frequencies to 0.001 Hz). Windows the quality tests flagged (:mod:`inscomp.waves.quality`)
are shaded on the figures over time (orange: suspect, red: fail), drawn grey in the spectra
(the mean is over the windows that passed) and named in the tables.
"""

from __future__ import annotations

import numpy as np

from inscomp.report.html import Report, figure

__all__ = ["fig_spectra", "fig_parameters", "fig_heave", "fig_directions", "parameter_rows",
           "quality_rows", "qc_text", "PARAMETER_HEADER", "waves_report"]

#: Header of the per-window table (units in every header).
PARAMETER_HEADER = ["start [s]", "Hm0 [m]", "Tp [s]", "Tm01 [s]", "Tm02 [s]", "Hmax [m]",
                    "H1/3 [m]", "Tz [s]", "f_low [Hz]"]


#: Shading of a flagged window on the figures over time: (colour, opacity, label).
_QC_SHADE = {3: ("tab:orange", 0.18, "QC suspect"), 4: ("tab:red", 0.18, "QC fail")}


def _hours(res):
    t0 = res.start_s[0] if res.n_windows else 0.0
    return (res.start_s - t0) / 3600.0, t0


def _qc(res) -> np.ndarray:
    """Each window's quality flag (1 where the result has none)."""
    return np.ones(res.n_windows, int) if res.qc_flag is None else np.asarray(res.qc_flag)


def _passed(res) -> np.ndarray:
    """Windows neither suspect nor failed."""
    return _qc(res) <= 2


def qc_text(res, i: int) -> str:
    """Window ``i``'s quality in words: ``pass``, ``suspect: spike, ...``, ``FAIL: ...``."""
    flag = int(_qc(res)[i])
    if flag <= 2:
        return "pass" if flag == 1 else "not evaluated"
    return ("FAIL: " if flag == 4 else "suspect: ") + ", ".join(res.qc_tests[i])


def _shade_flagged(ax, res, t0_s: float, unit_s: float) -> None:
    """Shade the span of every flagged window on the axes (time in ``unit_s`` from t0)."""
    flag = _qc(res)
    seen = set()
    for i in np.flatnonzero(flag >= 3):
        colour, alpha, label = _QC_SHADE[int(flag[i])]
        for a in ax:
            a.axvspan((res.start_s[i] - t0_s) / unit_s, (res.end_s[i] - t0_s) / unit_s,
                      color=colour, alpha=alpha, lw=0,
                      label=label if (a is ax[0] and flag[i] not in seen) else None)
        seen.add(int(flag[i]))


def _clip_to_passed(a, values, ok) -> bool:
    """Limit the y axis to what the passed windows span when a flagged value would squash
    them (beyond 1.5 x their largest), and mark the clipped points at the top; True if
    clipped."""
    good = np.concatenate([np.ravel(v[ok]) for v in values]) if ok.any() else np.zeros(0)
    good = good[np.isfinite(good)]
    every = np.concatenate([np.ravel(v) for v in values])
    every = every[np.isfinite(every)]
    if good.size == 0 or every.size == 0 or every.max() <= 1.5 * max(good.max(), 1e-12):
        return False
    top = 1.25 * good.max()
    a.set_ylim(min(0.0, good.min()), top)
    return True


def fig_spectra(res, *, truth=None, title="Frequency spectra per window"):
    """All windows' spectra (thin), their mean (bold), the band and the cut-offs.

    Parameters
    ----------
    res : SeaStateResult
    truth : tuple (f_hz, S_m2_hz, label), optional
        A reference spectrum drawn in black.
    """
    fig, ax = figure(1, 1, height_in=3.6)
    a = ax[0, 0]
    f = res.freq_hz
    cmap = __import__("matplotlib").colormaps["viridis"]
    m = res.n_windows
    ok = _passed(res)
    labelled = False
    for i in range(m):
        if ok[i]:
            a.plot(f, res.spectrum[i], lw=0.6, color=cmap(i / max(1, m - 1)), alpha=0.5)
        else:
            a.plot(f, res.spectrum[i], lw=0.6, color="0.55", ls="--", alpha=0.6,
                   label=None if labelled else "flagged by QC (grey, dashed)")
            labelled = True
    use = ok if ok.any() else np.ones(m, bool)
    mean = res.spectrum[use].mean(axis=0)
    a.plot(f, mean, lw=1.8, color="C3", label=f"mean of {int(use.sum())} "
           + ("window(s)" if use.all() or not ok.any() else "window(s) that passed QC"))
    if truth is not None:
        a.plot(truth[0], truth[1], lw=1.2, color="k", ls="--", label=truth[2])
    a.axvline(float(np.median(res.f_low_hz)), color="0.4", ls=":", lw=1,
              label=f"cut-off f_low (median {np.median(res.f_low_hz):.3f} Hz)")
    a.set_xlabel("frequency [Hz]")
    a.set_ylabel("S(f) [m²/Hz]")
    a.set_xlim(f[0], f[-1])
    a.set_ylim(bottom=0)
    if ok.any() and not ok.all():
        top = float(res.spectrum[ok].max())
        if truth is not None:
            top = max(top, float(np.max(truth[1])))
        if res.spectrum.max() > 1.5 * top > 0:
            a.set_ylim(0, 1.25 * top)
            a.set_title(title + " (flagged windows off scale)", fontsize=10)
            a.legend(fontsize=8, loc="upper right")
            return fig
    a.legend(fontsize=8, loc="upper right")
    a.set_title(title, fontsize=10)
    return fig


def _series(a, x, y, ok, fmt, color, label, **kw):
    """A parameter over time: lines through the windows that passed QC, the flagged ones as
    hollow markers (not joined), those beyond the y axis as a triangle at its top."""
    if ok.all():
        a.plot(x, y, fmt, color=color, label=label, **kw)
        return
    a.plot(x, np.where(ok, y, np.nan), fmt, color=color, label=label, **kw)
    marker = fmt.rstrip("-") or "o"
    a.plot(x[~ok], y[~ok], marker, color=color, mfc="none", ms=kw.get("ms", 3) + 2, lw=0)


def _mark_off_scale(a, x, values, ok) -> None:
    top = a.get_ylim()[1]
    for y, c in values:
        off = ~ok & np.isfinite(y) & (y > top)
        if off.any():
            a.plot(x[off], np.full(off.sum(), top), "^", color=c, mfc="none", ms=7,
                   clip_on=False, lw=0)


def fig_parameters(res, *, truth: dict | None = None):
    """Heights, periods (and directions) per window over time; windows flagged by the
    quality tests shaded (orange suspect, red fail), their values as hollow markers (a
    triangle at the top where off the scale the passed windows set).

    Parameters
    ----------
    res : SeaStateResult
    truth : dict, optional
        Reference values per window (keys ``hm0_m``, ``tp_s``, ``tm02_s``, ``dm_deg``), drawn
        as black markers.
    """
    rows = 3 if res.directional else 2
    fig, ax = figure(rows, 1, height_in=2.2 * rows + 0.6)
    h, t0 = _hours(res)
    x = h + 0.5 * res.options.window_s / 3600.0
    ok = _passed(res)
    clipped = []
    a = ax[0, 0]
    heights = (("hm0_m", "Hm0", "C0"), ("h13_m", "H1/3", "C1"), ("hmax_m", "Hmax", "C2"))
    for key, lab, c in heights:
        _series(a, x, getattr(res, key), ok, "o-", c, lab, ms=3, lw=1)
    if truth and "hm0_m" in truth:
        a.plot(x, truth["hm0_m"], "kx", ms=6, label="Hm0 truth")
    a.set_ylabel("height [m]")
    if _clip_to_passed(a, [getattr(res, k) for k, _, _ in heights], ok):
        clipped.append(True)
        _mark_off_scale(a, x, [(getattr(res, k), c) for k, _, c in heights], ok)
    a = ax[1, 0]
    periods = (("tp_s", "Tp", "C0"), ("tm01_s", "Tm01", "C1"), ("tm02_s", "Tm02", "C2"),
               ("tz_s", "Tz", "C4"))
    for key, lab, c in periods:
        _series(a, x, getattr(res, key), ok, "o-", c, lab, ms=3, lw=1)
    if truth and "tp_s" in truth:
        a.plot(x, truth["tp_s"], "kx", ms=6, label="Tp truth")
    if truth and "tm02_s" in truth:
        a.plot(x, truth["tm02_s"], "k+", ms=6, label="Tm02 truth")
    a.set_ylabel("period [s]")
    if _clip_to_passed(a, [getattr(res, k) for k, _, _ in periods], ok):
        clipped.append(True)
        _mark_off_scale(a, x, [(getattr(res, k), c) for k, _, c in periods], ok)
    a.legend(fontsize=8, ncol=6, loc="upper left")
    if res.directional:
        a = ax[2, 0]
        _series(a, x, np.rad2deg(res.dm_rad), ok, "o-", "C0", "Dm", ms=3, lw=1)
        _series(a, x, np.rad2deg(res.dp_rad), ok, "s", "C1", "Dp", ms=3)
        if truth and "dm_deg" in truth:
            a.plot(x, truth["dm_deg"], "kx", ms=6, label="Dm truth")
        ref = "true" if res.direction_reference == "true" else "from the bow"
        a.set_ylabel(f"from [deg {ref}]")
        a.set_ylim(0, 360)
        a.set_yticks([0, 90, 180, 270, 360])
        a.legend(fontsize=8, ncol=3, loc="upper left")
    _shade_flagged(list(ax[:, 0]), res, t0, 3600.0)
    ax[0, 0].legend(fontsize=8, ncol=6, loc="upper left")
    for a in ax[:, 0]:        # the windows' span (one window: its own length, not a point)
        a.set_xlim(h[0], h[-1] + res.options.window_s / 3600.0)
    ax[-1, 0].set_xlabel(f"time from the first window [h] (window centres; t0 = {t0:.1f} s)")
    n_bad = int(np.count_nonzero(~ok))
    fig.suptitle("Sea-state parameters per window"
                 + (f" — {n_bad} window(s) flagged by QC (shaded; their values hollow)"
                    if n_bad else "")
                 + ("; ▲ off scale" if clipped else ""), fontsize=10)
    return fig


def _broken(res, t, *values):
    """Per-window rows ``t`` and ``values`` ``(m, k)`` flattened, with a NaN after each
    window that a gap separates from the next (parts split at gaps): the line or band stops
    there instead of joining the parts."""
    gap = np.zeros(res.n_windows, bool)
    gap[:-1] = res.start_s[1:] > res.end_s[:-1] + 1.5 / res.fs_hz
    if not gap.any():
        return (t.ravel(), *(v.ravel() for v in values))
    keep = np.ones((t.shape[0], t.shape[1] + 1), bool)
    keep[:, -1] = gap
    nan = np.full((t.shape[0], 1), np.nan)
    end = (res.end_s - res.start_s[0])[:, None]
    return (np.concatenate([t, end], axis=1)[keep],
            *(np.concatenate([v, nan], axis=1)[keep] for v in values))


def fig_heave(res, *, truth=None, max_points: int = 200_000):
    """The band-limited heave of the windows (a min/max envelope when long, or when the
    result kept only its :attr:`~inscomp.waves.SeaStateResult.heave_preview`), and the first
    minutes of the window with the largest Hm0.

    Parameters
    ----------
    res : SeaStateResult
    truth : tuple (time_s, heave_m), optional
        A reference heave, drawn in black for the window shown sample by sample.
    max_points : int
        Samples drawn as a line; above that, the minimum and maximum of each group.
    """
    fig, ax = figure(2, 1, height_in=4.8, sharex=False)
    fs = res.fs_hz
    pv = res.heave_preview
    t0 = res.start_s[0]
    a = ax[0, 0]
    if res.heave_m is not None and res.heave_m.size <= max_points:
        n = res.heave_m.shape[1]
        t, y = _broken(res, res.start_s[:, None] - t0 + np.arange(n)[None, :] / fs,
                       res.heave_m)
        a.plot(t / 3600.0, y, lw=0.4, color="C0")
    else:
        if pv is not None:
            low, high, block = pv.low, pv.high, pv.block
        else:       # a result made without a preview: its heave, in blocks
            from inscomp.waves.seastate import heave_envelope

            block, low, high = heave_envelope(res.heave_m)
        nb = low.shape[1]
        t, lo, hi = _broken(res, res.start_s[:, None] - t0
                            + (np.arange(nb) * block)[None, :] / fs, low, high)
        k = max(1, int(np.ceil(lo.size / (max_points // 2))))
        cut = (lo.size // k) * k if lo.size >= k else lo.size
        a.fill_between(t[:cut].reshape(-1, k)[:, 0] / 3600.0, lo[:cut].reshape(-1, k).min(axis=1),
                       hi[:cut].reshape(-1, k).max(axis=1), color="C0", lw=0.4, edgecolor="C0")
    _shade_flagged([a], res, t0, 3600.0)
    if (_qc(res) >= 3).any():
        a.legend(fontsize=8, loc="upper right")
    a.set_xlabel("time from the first window [h]")
    a.set_ylabel("heave [m]")
    a.set_title("Band-limited heave of every window", fontsize=10)
    a = ax[1, 0]
    ok = _passed(res) & np.isfinite(res.hm0_m)
    if pv is not None:
        i = int(np.flatnonzero(res.start_s == pv.shown_start_s)[0])
        shown = pv.samples
    else:
        hm0 = np.where(ok, res.hm0_m, -np.inf) if ok.any() else res.hm0_m
        i = int(np.nanargmax(hm0)) if np.isfinite(res.hm0_m).any() else 0
        n = res.heave_m.shape[1]
        shown = res.heave_m[i, :min(n, int(round(min(300.0, res.options.window_s) * fs)))]
    span = shown.size
    t = np.arange(span) / fs
    a.plot(t, shown, lw=0.9, color="C0", label="inscomp (band-limited)")
    if truth is not None:
        tt, hh = truth
        sel = (tt >= res.start_s[i]) & (tt < res.start_s[i] + span / fs)
        a.plot(tt[sel] - res.start_s[i], hh[sel] - np.mean(hh[sel]), lw=0.8, color="k",
               ls="--", label="truth")
        a.legend(fontsize=8, loc="upper right")
    a.set_xlabel(f"time from the start of window {i + 1} [s]")
    a.set_ylabel("heave [m]")
    a.set_title(f"The first {span / fs:.0f} s of the window with the largest Hm0"
                + (" that passed QC" if ok.any() and not ok.all() else ""), fontsize=10)
    fig.tight_layout()
    return fig


def fig_directions(res):
    """Mean direction and spread per frequency, energy-weighted over the windows."""
    fig, ax = figure(2, 1, height_in=4.4)
    f = res.freq_hz
    S = res.spectrum
    w = S.sum(axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        a1 = (res.a1 * S).sum(axis=0) / w
        b1 = (res.b1 * S).sum(axis=0) / w
    th = np.mod(np.rad2deg(np.arctan2(b1, a1)), 360.0)
    spread = np.rad2deg(np.sqrt(2.0 * np.clip(1.0 - np.hypot(a1, b1), 0, None)))
    ok = w > 0.01 * np.nanmax(w)
    ax[0, 0].plot(f[ok], th[ok], "o", ms=2.5, color="C0")
    ref = "true" if res.direction_reference == "true" else "from the bow"
    ax[0, 0].set_ylabel(f"θ1 from [deg {ref}]")
    ax[0, 0].set_ylim(0, 360)
    ax[0, 0].set_yticks([0, 90, 180, 270, 360])
    ax[1, 0].plot(f[ok], spread[ok], "o", ms=2.5, color="C1")
    ax[1, 0].set_ylabel("spread σ1 [deg]")
    ax[1, 0].set_xlabel("frequency [Hz]")
    fig.suptitle("Direction per frequency (bins with at least 1 % of the peak energy)",
                 fontsize=10)
    return fig


def parameter_rows(res, limit: int = 72) -> list:
    """The per-window table as text rounded to what the numbers mean."""
    rows = []
    idx = list(range(res.n_windows))
    if len(idx) > limit:
        idx = idx[: limit // 2] + [None] + idx[-limit // 2:]
    for i in idx:
        if i is None:
            rows.append(["..."] + [""] * (len(PARAMETER_HEADER) - 1
                                          + (3 if res.directional else 0) + 1))
            continue
        r = [f"{res.start_s[i]:.1f}", f"{res.hm0_m[i]:.2f}", f"{res.tp_s[i]:.1f}",
             f"{res.tm01_s[i]:.1f}", f"{res.tm02_s[i]:.1f}", f"{res.hmax_m[i]:.2f}",
             f"{res.h13_m[i]:.2f}", f"{res.tz_s[i]:.1f}", f"{res.f_low_hz[i]:.3f}"]
        if res.directional:
            r += [f"{np.rad2deg(res.dp_rad[i]):.0f}", f"{np.rad2deg(res.dm_rad[i]):.0f}",
                  f"{np.rad2deg(res.spread_rad[i]):.0f}"]
        rows.append(r + [qc_text(res, i)])
    return rows


def quality_rows(res, limit: int = 72) -> tuple[list, list]:
    """Header and rows of the flagged windows: each test's statistic, marked where it was
    suspect (``?``) or failed (``!``); at most ``limit`` rows."""
    from inscomp.waves.quality import QC_FAIL, QC_SUSPECT

    tests = list(res.qc_flags or {})
    header = ["start [s]", "flag"] + tests
    rows = []
    for i in np.flatnonzero(_qc(res) >= 3)[:limit]:
        r = [f"{res.start_s[i]:.1f}", "FAIL" if res.qc_flag[i] == QC_FAIL else "suspect"]
        for k in tests:
            v = res.qc_values[k][i]
            cell = "–" if not np.isfinite(v) else f"{v:.3g}"
            flag = res.qc_flags[k][i]
            cell += " !" if flag == QC_FAIL else " ?" if flag == QC_SUSPECT else ""
            r.append(cell)
        rows.append(r)
    return header, rows


def _quality_section(rep, res) -> None:
    """The quality control's summary, and the flagged windows' statistics."""
    from inscomp.waves.quality import QC_LIMITS

    flag = _qc(res)
    n_fail = int(np.count_nonzero(flag == 4))
    n_sus = int(np.count_nonzero(flag == 3))
    limits = "; ".join(("peak_at_edge: suspect when the peak is the first kept bin or the "
                        "band's last") if k == "peak_at_edge" else
                       f"{k}: suspect ≥ {QC_LIMITS[k][0]:.3g}, fail ≥ {QC_LIMITS[k][1]:.3g}"
                       for k in res.qc_flags)
    if n_fail + n_sus == 0:
        head = (f"All {res.n_windows} window(s) passed the {len(res.qc_flags)} quality tests.")
    else:
        first = int(np.flatnonzero(flag >= 3)[0])
        head = (f"{n_fail + n_sus} of {res.n_windows} window(s) flagged: {n_fail} fail, "
                f"{n_sus} suspect; the first starts at t = {res.start_s[first]:.1f} s "
                f"({qc_text(res, first)}). Their numbers are in the tables as computed, but "
                f"may be wrong: a failed window's should not be used; a suspect one's only "
                f"after a look at its heave and spectrum.")
    rep.add_text("Quality control", head + " Flags as QARTOD's (1 pass, 2 not evaluated, "
                 "3 suspect, 4 fail), the window's the worst of its tests: " + limits
                 + " (the statistics and their reasons: docs/waves.md, Quality control).")
    if n_fail + n_sus:
        header, rows = quality_rows(res)
        rep.add_table("Flagged windows: the statistic of each test", header, rows,
                      note="! failed, ? suspect, – not evaluated. flat_line [s]; spike and "
                           "mean_shift in robust standard deviations; stationarity |z|; "
                           "low_frequency, noise and steepness ratios; peak_at_edge in bins "
                           "from the nearest kept edge.")


def waves_report(folder, res, *, source: str = "", input_kind: str = "", notes=()) -> None:
    """Write the report of ``inscomp waves`` into ``folder`` (see :class:`Report`)."""
    o = res.options
    rep = Report("inscomp waves — sea state per window")
    what = {"motion": "the heave (and surge/sway) of a motion table",
            "accel": "the vertical acceleration of an accelerometer taken as level, divided "
                     "by ω⁴"}.get(input_kind, res.quantity)
    dirs = ""
    if res.directional:
        dirs = (" Directions are where the waves come from, in degrees "
                + ("true (clockwise from north)." if res.direction_reference == "true"
                   else "clockwise from the vessel's bow."))
    rep.add_text("What this is",
                 f"{res.n_windows} window(s) of {o.window_s:g} s of {source or 'the input'}, "
                 f"from {what}. Spectra by Welch: Hann taper, {o.segment_s:g} s segments "
                 f"overlapping by {100 * o.segment_overlap:.0f} %, linear trend removed per "
                 f"segment, then a running mean over {o.smooth_bins} bins; band "
                 f"{o.band_hz[0]:g}–{o.band_hz[1]:g} Hz. The low-frequency cut-off of each "
                 f"window is where the acceleration spectrum falls to {o.snr:g} × its noise "
                 f"floor (the floor lifted by 1/ω⁴ would read as swell); below it the spectrum "
                 f"is zero. Each spectrum is scaled to the variance of the window's "
                 f"band-limited heave (the factor is in the table below); Hmax, H1/3 and Tz "
                 f"are counted on that heave by zero up-crossings." + dirs
                 + ("\n\n" + " ".join(f"Note: {n}." for n in notes) if notes else ""))
    header = PARAMETER_HEADER + (["Dp [deg]", "Dm [deg]", "spread [deg]"]
                                 if res.directional else []) + ["QC"]
    if res.qc_flag is not None:
        _quality_section(rep, res)
    rep.add_table("Parameters per window", header, parameter_rows(res),
                  note="Hm0 = 4√m0; Tp from the parabola through the spectral peak; "
                       "Tm01 = m0/m1; Tm02 = √(m0/m2); Hmax, H1/3, Tz by zero up-crossing. "
                       "QC: the quality tests the window did not pass (see above).")
    rep.add_figure("spectra", fig_spectra(res), "Frequency spectra of every window (colour: "
                   "time), their mean and the median cut-off")
    rep.add_figure("parameters", fig_parameters(res), "Heights, periods"
                   + (" and directions" if res.directional else "") + " per window")
    rep.add_figure("heave", fig_heave(res), "The band-limited heave the zero-crossing "
                   "statistics are counted on")
    if res.directional:
        rep.add_figure("directions", fig_directions(res), "Mean direction θ1 and spread σ1 "
                       "per frequency")
    diag = [[f"{res.start_s[i]:.1f}", f"{res.f_low_hz[i]:.3f}",
             "–" if not np.isfinite(res.noise_floor[i]) else f"{res.noise_floor[i]:.2e}",
             "–" if not np.isfinite(res.noise_hm0_m[i]) else f"{res.noise_hm0_m[i]:.3f}",
             f"{res.welch_scale[i]:.3f}", f"{int(res.n_waves[i])}"]
            for i in range(min(res.n_windows, 72))]
    rep.add_table("Noise and cut-off per window",
                  ["start [s]", "f_low [Hz]", "acceleration noise floor [(m/s²)²/Hz]",
                   "noise Hm0 over the kept band [m]", "Welch → heave variance factor",
                   "waves counted"], diag,
                  note="The noise Hm0 is what the floor alone, lifted by 1/ω⁴ and integrated "
                       "from f_low to the band's top, would read: where it nears Hm0 the "
                       "estimate means little.")
    rep.add_settings({"source": source, "input": input_kind, "quantity": res.quantity,
                      "options": o.as_dict(), "direction_reference": res.direction_reference,
                      "sample_rate_hz": res.fs_hz, "notes": list(notes)})
    rep.write(folder)
