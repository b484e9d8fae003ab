"""The report of ``inscomp motion``: attitude, displacement and spectra, reference scored.

Memory does not grow with the record: :class:`MotionSeries` gathers what the page draws as
the rows come (the chunked path pushes each piece as it is written), the envelope of every
column over the record (:class:`inscomp._envelope.Envelope`), the Welch spectra of the
displacements summed segment by segment, and the rows themselves in temporary files, from
which the window drawn sample by sample (at most :data:`WINDOW_SAMPLES`) is read back at the
end. The whole-record path (with a reference to score, which needs every row) draws its
figures through the same class.
"""

from __future__ import annotations

import bisect

import numpy as np

from inscomp._envelope import BINS, Envelope
from inscomp.records import nominal_dt

__all__ = ["motion_report", "motion_report_of", "score_motion", "MotionSeries",
           "WINDOW_SAMPLES"]

#: Samples of the window drawn sample by sample at most: its span (about twenty wave
#: periods) is cut to fit.
WINDOW_SAMPLES = 1 << 18
#: Welch segments of :class:`MotionSeries` transformed at a time.
_SEGMENTS = 32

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


class _Welch:
    """``scipy.signal.welch`` (Hann, half overlap, constant detrend, density) of the columns
    of a series pushed in pieces: the periodograms of the segments of ``nper`` samples
    summed as they become whole, ``_SEGMENTS`` at a time, and their mean at the end (the
    numbers of one call on the whole series to rounding). A series shorter than ``nper``
    (its first samples are kept) gets one segment of its own length, as ``welch`` would."""

    def __init__(self, fs: float, nper: int, width: int):
        self.fs, self.nper, self.step = float(fs), int(nper), int(nper) - int(nper) // 2
        self._buf = np.zeros((0, width))
        self._head = np.zeros((0, width))
        self._sum = None
        self._k = 0
        self.f = None

    def push(self, x) -> None:
        x = np.asarray(x, dtype=np.float64)
        if self._head.shape[0] < self.nper:
            self._head = np.concatenate([self._head, x[:self.nper - self._head.shape[0]]])
        self._buf = np.concatenate([self._buf, x])
        if self._ready() >= _SEGMENTS:
            self._take(self._ready())

    def _ready(self) -> int:
        n = self._buf.shape[0]
        return (n - self.nper) // self.step + 1 if n >= self.nper else 0

    def _take(self, k: int) -> None:
        from scipy.signal import welch

        m = self.nper + (k - 1) * self.step
        self.f, P = welch(self._buf[:m], fs=self.fs, nperseg=self.nper, axis=0)
        self._sum = P * k if self._sum is None else self._sum + P * k
        self._k += k
        self._buf = self._buf[k * self.step:]

    def result(self):
        """``(f, P, nper)``: frequencies [Hz], the mean periodogram ``(nf, width)`` and the
        segment length used."""
        from scipy.signal import welch

        if self._k == 0 and self._ready() == 0:      # shorter than a segment
            n = self._head.shape[0]
            f, P = welch(self._head, fs=self.fs, nperseg=n, axis=0)
            return f, P, n
        if self._ready():
            self._take(self._ready())
        return self.f, self._sum / self._k, self.nper


class MotionSeries:
    """What the report of ``inscomp motion`` draws of the rows of a record, gathered as they
    come, in memory that does not grow with the record.

    Parameters
    ----------
    fs_hz : float
        The sample rate [Hz] (the spectra's).
    rows : tuple (time, columns), optional
        The whole record in memory (the whole-record path): the window is taken from it. By
        default the rows pushed are kept in anonymous temporary files (56 bytes a row).
    expected_rows : int, optional
        The record's length as far as it is known: the temporary folder must have room for
        it (checked before the first row is kept).
    bins : int, optional
        Bins of the envelopes (default :data:`~inscomp._envelope.BINS`).

    Raises
    ------
    OSError
        ``ENOSPC`` where the temporary folder lacks the room for ``expected_rows``.
    """

    COLUMNS = ("roll_deg", "pitch_deg", "yaw_deg", "heave_m", "surge_m", "sway_m")

    def __init__(self, fs_hz: float, *, rows=None, expected_rows: int | None = None,
                 bins: int | None = None):
        self.fs = float(fs_hz)
        self.n = 0
        self.t0 = self.t_last = None
        self.envelope = Envelope(len(self.COLUMNS), bins=bins or BINS)
        nper = int(max(256, 2 ** int(np.log2(max(256, 200 * self.fs)))))
        self._welch = _Welch(self.fs, nper, 3)
        self._rows = rows
        self._files = None
        if rows is None:
            from inscomp._spill import TempRows, check_room

            if expected_rows:
                check_room(None, 56 * int(expected_rows), int(expected_rows),
                           "the report of inscomp motion keeps its rows in temporary files",
                           " (or leave out --report)")
            self._files = (TempRows(1), TempRows(len(self.COLUMNS)))

    def push(self, t, columns) -> None:
        """The next rows: ``t`` (k,) [s] and ``columns`` holding :attr:`COLUMNS` (k,) each."""
        t = np.asarray(t, dtype=np.float64)
        if not t.size:
            return
        v = np.column_stack([np.asarray(columns[c], dtype=np.float64) for c in self.COLUMNS])
        if self.t0 is None:
            self.t0 = float(t[0])
        self.t_last = float(t[-1])
        self.n += t.size
        self.envelope.push(t, v)
        self._welch.push(v[:, 3:])
        if self._files is not None:
            self._files[0].append(t[:, None])
            self._files[1].append(v)

    def spectra(self):
        """``(f, P, nper)`` of heave, surge and sway (:class:`_Welch`)."""
        return self._welch.result()

    def window(self, lo_s: float, hi_s: float):
        """The rows whose time from the first lies in ``[lo_s, hi_s]`` [s]: ``(rel, dict of
        columns)``, ``rel`` [s] from the first row."""
        if self._files is not None:
            t, v = (f.map() for f in self._files)
            t = t[:, 0]
        else:
            t, cols = self._rows
            v = None
        t0 = self.t0
        a = bisect.bisect_left(range(self.n), True, key=lambda i: float(t[i]) - t0 >= lo_s)
        b = bisect.bisect_left(range(self.n), True, key=lambda i: float(t[i]) - t0 > hi_s)
        rel = np.asarray(t[a:b], dtype=np.float64) - t0
        if v is not None:
            cols = {c: np.array(v[a:b, j]) for j, c in enumerate(self.COLUMNS)}
            from inscomp._spill import release

            release(*(f.map() for f in self._files))
            return rel, cols, (a, b)
        return rel, {c: np.asarray(cols[c][a:b], float) for c in self.COLUMNS}, (a, b)

    def close(self) -> None:
        """Remove the temporary files."""
        if self._files is not None:
            for f in self._files:
                f.close()
            self._files = None


def motion_report(folder, time, result, *, source: str = "", reference: dict | None = None):
    """Write the HTML report of a motion run held in memory (the whole-record path).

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
    t = np.asarray(time, dtype=np.float64)
    cols = result.columns(t)
    # the step every stage takes (records.nominal_dt), as the chunked path's MotionSeries has
    fs = 1.0 / nominal_dt(t)
    series = MotionSeries(fs, rows=(t, cols))
    for a in range(0, t.size, 1 << 18):
        series.push(t[a:a + (1 << 18)], {c: cols[c][a:a + (1 << 18)] for c in series.COLUMNS})
    first = (float(t[result.first_fault] - t[0])
             if result.faults and result.options.displacement == "vru" else None)
    return motion_report_of(folder, series, options=result.options, omega0=result.omega0,
                            faults=result.faults, first_fault_s=first, source=source,
                            reference=reference, columns=cols, time=t)


def motion_report_of(folder, series, *, options, omega0: float, faults: int = 0,
                     first_fault_s: float | None = None, source: str = "",
                     reference: dict | None = None, columns=None, time=None):
    """Write the HTML report of a motion run from what :class:`MotionSeries` gathered of its
    rows (the chunked path; :func:`motion_report` for a run in memory).

    Parameters
    ----------
    folder : str or Path
        Report folder (replaced atomically).
    series : MotionSeries
    options : MotionOptions
    omega0 : float
        The sea's mean angular frequency the VRU found [rad/s].
    faults : int
        Faults the VRU saw in the vertical channel.
    first_fault_s : float, optional
        Time of the first from the first sample [s] (None: none, or not the VRU's
        displacement).
    source : str
        The input, for the summary.
    reference, columns, time : optional
        A reference to score and draw, with the whole record's output columns and time [s]
        (the whole-record path only).

    Returns
    -------
    Path
    """
    from inscomp.report.html import (
        Report,
        draw_band,
        fixed,
        legend_outside,
        plain_log_ticks,
        sig,
    )

    o = options
    n = series.n
    duration = series.t_last - series.t0
    rep = Report("inscomp motion")
    f0 = omega0 / (2 * np.pi)
    rep.add_text("Summary", f"{source}: {n} samples, {duration:.1f} s; mode {o.mode}, "
                            f"attitude {o.attitude}, displacement {o.displacement}, lever arm "
                            f"{[float(f'{v:g}') for v in o.lever_arm_m]} m (body FRD). Mean "
                            f"period of the sea found by the VRU: "
                            f"{1.0 / f0 if f0 > 0 else float('nan'):.2f} s. Heave up, surge "
                            f"forward, sway to starboard, about the mean position; roll "
                            f"positive starboard down, pitch bow up, yaw from the heading at "
                            f"the first sample (gyro-only without a magnetometer: it drifts "
                            f"with the vertical gyro bias).")
    if first_fault_s is not None:
        from inscomp.motion.pipeline import fault_text

        text = fault_text(faults, first_fault_s, which="first")
        rep.add_text("Faults in the input", f"{text[0].upper()}{text[1:]}. Times are from "
                     f"the first sample, as in the figures.")
    rel_all = None
    if reference:
        t = np.asarray(time, dtype=np.float64)
        rel_all = t - t[0]
        rows = score_motion(columns, reference, time=t)
        hs = (4.0 * float(np.std(np.asarray(reference["heave_m"], float)[rel_all >= 60.0]))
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
    # record when shorter), at most WINDOW_SAMPLES; the whole record as its envelope
    span = max(120.0, 20.0 / f0) if f0 > 0 else 300.0
    span = min(span, WINDOW_SAMPLES / series.fs / 1.5)
    mid = 0.5 * duration
    if first_fault_s is not None:
        mid = min(max(first_fault_s + span / 4, span / 2), duration - span / 2)
    if duration > 1.5 * span:
        lo, hi = mid - span / 2, mid + span / 2
        when = (f" ({span:.0f} s around the first fault)" if first_fault_s is not None else
                f" ({span:.0f} s from the middle of the record)")
    else:
        lo, hi = -np.inf, np.inf
        when = ""
    rel, win, (a, b) = series.window(lo, hi)
    labels = {"roll_deg": "roll [deg]", "pitch_deg": "pitch [deg]", "yaw_deg": "yaw [deg]",
              "heave_m": "heave [m]", "surge_m": "surge [m]", "sway_m": "sway [m]"}
    for name, group, caption in (
            ("attitude", _ANGLES, "Roll, pitch and yaw"),
            ("displacement", _DISPL, "Heave (up), surge (forward), sway (starboard)")):
        fig, ax = rep.figure(3, 1, width_in=9.0, height_in=7.5, layout="constrained")
        for ax_, c in zip(ax[:, 0], group, strict=True):
            ax_.plot(rel, win[c], lw=0.9, label="inscomp")
            if reference and c in reference:
                ax_.plot(rel, np.asarray(reference[c], float)[a:b], "--", lw=0.9,
                         color="k", label="reference")
            ax_.set_ylabel(labels[c])
            ax_.grid(True, alpha=0.3)
        legend_outside(ax[0, 0])
        ax[-1, 0].set_xlabel("time from the first sample [s]")
        rep.add_figure(name, fig, caption + when + ".")
    if when:
        band = series.envelope.band()
        unit, name = (3600.0, "h") if duration > 3 * 3600.0 else (1.0, "s")
        fig, ax = rep.figure(6, 1, width_in=9.0, height_in=10.0, layout="constrained")
        for j, c in enumerate(series.COLUMNS):
            ax_ = ax[j, 0]
            draw_band(ax_, band, j, t0=series.t0, color="C0", lw=0.6, t_unit_s=unit,
                      label="inscomp" + (" (min–max)" if not band.exact else ""))
            # at least 0.5 % of the axis wide, to be seen beside a day of band
            ax_.axvspan(rel[0] / unit, max(rel[-1], rel[0] + 0.005 * duration) / unit,
                        color="tab:orange", alpha=0.5, lw=0,
                        label="drawn sample by sample" if j == 0 else None)
            ax_.set_ylabel(labels[c])
            ax_.grid(True, alpha=0.3)
        legend_outside(ax[0, 0])
        ax[-1, 0].set_xlabel(f"time from the first sample [{name}]")
        rep.add_figure("record", fig, "The whole record" + (
            f": the minimum and maximum of each run of {band.block} samples "
            f"({sig(band.block / series.fs)} s)" if not band.exact else "")
            + f"; shaded, the window drawn above ({rel[0]:.0f}–{rel[-1]:.0f} s).")
    if reference:
        shown = [c for c in _ANGLES + _DISPL if c in reference]
        if shown:
            keep = rel_all >= 60.0
            fig, ax = rep.figure(2, 1, width_in=9.0, height_in=5.6, layout="constrained")
            for c in shown:
                e = np.asarray(columns[c], float) - np.asarray(reference[c], float)
                if c == "yaw_deg":
                    continue                          # a drift, not a wave error: in the table
                ax_ = ax[0, 0] if c.endswith("_deg") else ax[1, 0]
                scale = 1.0 if c.endswith("_deg") else 100.0
                ax_.plot(rel_all[keep], scale * e[keep], lw=0.6, label=c)
            ax[0, 0].set_ylabel("attitude error [deg]")
            ax[1, 0].set_ylabel("displacement error [cm]")
            ax[1, 0].set_xlabel("time from the first sample [s]")
            for ax_ in ax[:, 0]:
                ax_.axhline(0.0, color="k", lw=0.5)
                ax_.grid(True, alpha=0.3)
                legend_outside(ax_)
            rep.add_figure("errors", fig, "Errors against the reference (inscomp minus "
                                          "reference) after the first 60 s, over the whole "
                                          "record.")
    fs = series.fs
    f, P, nper = series.spectra()
    fig, ax = rep.figure(1, 1, width_in=9.0, height_in=4.0, layout="constrained")
    ax_ = ax[0, 0]
    peak = 0.0
    for j, c in enumerate(("heave_m", "surge_m", "sway_m")):
        peak = max(peak, float(P[:, j].max()))
        ax_.semilogy(f, np.maximum(P[:, j], 1e-12), lw=0.8, label=c)
    if reference and "heave_m" in reference:
        from scipy.signal import welch

        fr, Pr = welch(reference["heave_m"], fs=fs, nperseg=nper)
        ax_.semilogy(fr, np.maximum(Pr, 1e-12), "--", color="k", lw=0.8,
                     label="reference heave")
    ax_.set_xlim(0.0, min(1.0, fs / 2))
    if peak > 0:
        ax_.set_ylim(max(1e-12, peak * 1e-10), peak * 3.0)   # the noise floor shows
    ax_.set_xlabel("frequency [Hz]")
    ax_.set_ylabel("PSD [m²/Hz]")
    ax_.grid(True, alpha=0.3)
    plain_log_ticks(ax_.yaxis)
    legend_outside(ax_)
    rep.add_figure("spectra", fig, f"Spectra of the displacements (Welch, {nper / fs:.0f} s "
                                   f"segments).")
    rep.add_settings({"mode": o.mode, "attitude": o.attitude, "displacement": o.displacement,
                      "lever_arm_m": list(o.lever_arm_m), "delay_s": o.delay_s})
    return rep.write(folder)
