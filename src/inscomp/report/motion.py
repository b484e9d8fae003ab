"""The report of ``inscomp motion``: attitude, displacement and spectra, reference scored.

Memory does not grow with the record: :class:`MotionSeries` gathers what the page draws as
the rows come (the chunked path pushes each piece as it is written), the envelope of every
column over the record (:class:`inscomp._envelope.Envelope`), the Welch spectra of the
displacements summed segment by segment, and the rows themselves in temporary files, from
which the window drawn sample by sample (at most :data:`WINDOW_SAMPLES`) is read back at the
end. With a reference (a simulation's truth, pushed with the rows) it also gathers the
scores (:class:`_Scores`: sums over blocks of :data:`_SCORE_ROWS` rows, merged), the envelope
of the errors, the Welch spectrum of the reference heave and the reference's rows of the
window. The whole-record path draws its page through the same class, so that both paths
write the same page.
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
#: Rows of the blocks of :class:`_Scores`: its sums are taken over blocks of this many rows
#: (after the skipped start), whatever the pieces the rows came in.
_SCORE_ROWS = 1 << 16

_ANGLES = ("roll_deg", "pitch_deg", "yaw_deg")
_DISPL = ("heave_m", "surge_m", "sway_m")
_SCORED = _ANGLES + _DISPL + ("v_surge", "v_sway", "v_heave")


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
    for c in _SCORED:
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


class _Scores:
    """:func:`score_motion` (with ``time``) of rows pushed in pieces, in memory bounded by
    :data:`_SCORE_ROWS` rows.

    The rows after ``time[0] + skip_s`` are held until a block of :data:`_SCORE_ROWS` is
    whole; each block gives its count, means, sums of squared deviations, co-moments and sum
    of squared errors, merged into the totals with the pairwise update of Chan, Golub and
    LeVeque (1979). The result depends on the rows only, not on the pieces, and is the
    whole-array :func:`score_motion` to rounding (a relative 1e-12 in the tests).

    Parameters
    ----------
    names : iterable of str
        The reference's columns; those of :func:`score_motion`'s columns are scored.
    skip_s : float
        The start left out [s].
    """

    def __init__(self, names, *, skip_s: float = 60.0):
        names = set(names)
        self.names = [c for c in _SCORED if c in names]
        self.skip_s = float(skip_s)
        self._yaw = self.names.index("yaw_deg") if "yaw_deg" in self.names else None
        k = len(self.names)
        self.n = 0
        self._mean = np.zeros((2, k))            # output, reference
        self._m2 = np.zeros((2, k))              # sums of squared deviations
        self._co = np.zeros(k)                   # co-moments
        self._sse = np.zeros(k)                  # sums of squared errors
        self._held: list = []
        self._held_n = 0
        self._t0 = None

    def kept(self, t) -> np.ndarray:
        """The mask of the rows of times ``t`` [s] that are scored (``t0`` from the first)."""
        t = np.asarray(t, dtype=np.float64)
        if self._t0 is None and t.size:
            self._t0 = float(t[0])
        return t >= self._t0 + self.skip_s

    def push(self, keep, columns, reference) -> None:
        """The next rows (``keep``: :meth:`kept` of their times): ``columns`` and
        ``reference`` holding :attr:`names` (k,) each."""
        if not self.names or not keep.any():
            return
        ab = np.empty((2, len(self.names), int(np.count_nonzero(keep))))
        for j, c in enumerate(self.names):
            ab[0, j] = np.asarray(columns[c], dtype=np.float64)[keep]
            ab[1, j] = np.asarray(reference[c], dtype=np.float64)[keep]
        self._held.append(ab)
        self._held_n += ab.shape[2]
        if self._held_n >= _SCORE_ROWS:
            ab = np.concatenate(self._held, axis=2) if len(self._held) > 1 else self._held[0]
            whole = ab.shape[2] // _SCORE_ROWS * _SCORE_ROWS
            for a in range(0, whole, _SCORE_ROWS):
                self._block(ab[:, :, a:a + _SCORE_ROWS])
            self._held = [ab[:, :, whole:]] if whole < ab.shape[2] else []
            self._held_n = ab.shape[2] - whole

    def _block(self, ab) -> None:
        m = ab.shape[2]
        mean = ab.mean(axis=2)
        d = ab - mean[:, :, None]
        m2 = np.einsum("ijk,ijk->ij", d, d)
        co = np.einsum("jk,jk->j", d[0], d[1])
        e = ab[0] - ab[1]
        if self._yaw is not None:
            e[self._yaw] = (e[self._yaw] + 180.0) % 360.0 - 180.0
        sse = np.einsum("jk,jk->j", e, e)
        n0 = self.n
        if n0 == 0:
            self._mean, self._m2, self._co, self._sse = mean, m2, co, sse
        else:
            n = n0 + m
            delta = mean - self._mean
            w = n0 * m / n
            self._mean = self._mean + delta * (m / n)
            self._m2 = self._m2 + m2 + delta ** 2 * w
            self._co = self._co + co + delta[0] * delta[1] * w
            self._sse = self._sse + sse
        self.n += m

    def _finish(self) -> None:
        if self._held_n:
            ab = np.concatenate(self._held, axis=2) if len(self._held) > 1 else self._held[0]
            self._block(ab)
            self._held, self._held_n = [], 0

    def hs_m(self) -> float | None:
        """``4 std`` of the scored reference heave [m] (None without one; NaN: no row)."""
        self._finish()
        if "heave_m" not in self.names:
            return None
        if self.n == 0:
            return float("nan")
        return 4.0 * float(np.sqrt(self._m2[1, self.names.index("heave_m")] / self.n))

    def rows(self) -> list:
        """:func:`score_motion`'s rows: [column, RMS error, correlation, % of Hs (blank but
        for displacements), unit]."""
        self._finish()
        hs = self.hs_m()
        out = []
        for j, c in enumerate(self.names):
            if self.n == 0:
                rms = corr = float("nan")
            else:
                rms = float(np.sqrt(self._sse[j] / self.n))
                ma, mb = self._m2[0, j], self._m2[1, j]
                corr = (float(np.clip(self._co[j] / np.sqrt(ma) / np.sqrt(mb), -1.0, 1.0))
                        if ma > 0 and mb > 0 else float("nan"))
            pct = 100.0 * rms / hs if (c in _DISPL and hs) else ""
            out.append([c, rms, corr, pct, "deg" if c.endswith("_deg") else
                        ("m" if c.endswith("_m") else "m/s")])
        return out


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
    rows : tuple (time, columns[, reference]), optional
        The whole record in memory (the whole-record path): the window is taken from it
        (``reference``: the reference's columns, with ``reference``). By default the rows
        pushed are kept in anonymous temporary files (56 bytes a row, 8 more for each
        reference column drawn).
    reference : iterable of str, optional
        The columns of a reference pushed with the rows (:meth:`push`), to score and draw:
        those of :data:`inscomp.motion.OUTPUT_COLUMNS`.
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

    def __init__(self, fs_hz: float, *, rows=None, reference=None,
                 expected_rows: int | None = None, bins: int | None = None):
        self.fs = float(fs_hz)
        self.n = 0
        self.t0 = self.t_last = None
        bins = bins or BINS
        self.envelope = Envelope(len(self.COLUMNS), bins=bins)
        nper = int(max(256, 2 ** int(np.log2(max(256, 200 * self.fs)))))
        self._welch = _Welch(self.fs, nper, 3)
        self.reference = None if reference is None else tuple(reference)
        ref = set(self.reference or ())
        #: the reference's columns drawn in the window, and those whose errors are drawn
        self.ref_drawn = tuple(c for c in self.COLUMNS if c in ref)
        self.errors_drawn = tuple(c for c in _ANGLES + _DISPL if c in ref and c != "yaw_deg")
        self.scores = _Scores(ref) if reference is not None else None
        self.errors = (Envelope(len(self.errors_drawn), bins=bins) if self.errors_drawn
                       else None)
        self._ref_welch = _Welch(self.fs, nper, 1) if "heave_m" in ref else None
        self._rows = rows
        self._files = None
        if rows is None:
            from inscomp._spill import TempRows, check_room

            width = 8 * (7 + len(self.ref_drawn))
            if expected_rows:
                check_room(None, width * int(expected_rows), int(expected_rows),
                           "the report of inscomp motion keeps its rows in temporary files",
                           " (or leave out --report)")
            self._files = (TempRows(1), TempRows(len(self.COLUMNS))) + (
                (TempRows(len(self.ref_drawn)),) if self.ref_drawn else ())

    def push(self, t, columns, reference=None) -> None:
        """The next rows: ``t`` (k,) [s], ``columns`` holding :attr:`COLUMNS` (k,) each (and
        the scored columns of the reference, :data:`inscomp.motion.OUTPUT_COLUMNS`) and,
        with a reference, ``reference`` holding its columns' rows (k,) each."""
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
        r = None
        if self.scores is not None:
            keep = self.scores.kept(t)
            self.scores.push(keep, columns, reference)
            if self.errors is not None and keep.any():
                e = np.column_stack([np.asarray(columns[c], dtype=np.float64)[keep]
                                     - np.asarray(reference[c], dtype=np.float64)[keep]
                                     for c in self.errors_drawn])
                self.errors.push(t[keep], e)
            if self._ref_welch is not None:
                self._ref_welch.push(np.asarray(reference["heave_m"], dtype=np.float64)[:, None])
            if self.ref_drawn:
                r = np.column_stack([np.asarray(reference[c], dtype=np.float64)
                                     for c in self.ref_drawn])
        if self._files is not None:
            self._files[0].append(t[:, None])
            self._files[1].append(v)
            if r is not None:
                self._files[2].append(r)

    def spectra(self):
        """``(f, P, nper)`` of heave, surge and sway (:class:`_Welch`)."""
        return self._welch.result()

    def reference_spectrum(self):
        """``(f, P, nper)`` of the reference heave (:class:`_Welch`; ``P`` (nf,)), or None."""
        if self._ref_welch is None:
            return None
        f, P, nper = self._ref_welch.result()
        return f, P[:, 0], nper

    def window(self, lo_s: float, hi_s: float):
        """The rows whose time from the first lies in ``[lo_s, hi_s]`` [s]: ``(rel, dict of
        columns, dict of the reference's columns drawn, (a, b))``, ``rel`` [s] from the first
        row, ``a:b`` their indices."""
        ref = {}
        if self._files is not None:
            t, v = (f.map() for f in self._files[:2])
            t = t[:, 0]
        else:
            t, cols = self._rows[:2]
            v = None
        t0 = self.t0
        a = bisect.bisect_left(range(self.n), True, key=lambda i: float(t[i]) - t0 >= lo_s)
        b = bisect.bisect_left(range(self.n), True, key=lambda i: float(t[i]) - t0 > hi_s)
        rel = np.asarray(t[a:b], dtype=np.float64) - t0
        if v is not None:
            from inscomp._spill import release

            cols = {c: np.array(v[a:b, j]) for j, c in enumerate(self.COLUMNS)}
            if self.ref_drawn:
                r = self._files[2].map()
                ref = {c: np.array(r[a:b, j]) for j, c in enumerate(self.ref_drawn)}
            release(*(f.map() for f in self._files))
            return rel, cols, ref, (a, b)
        if self.ref_drawn:
            ref = {c: np.asarray(self._rows[2][c][a:b], float) for c in self.ref_drawn}
        return rel, {c: np.asarray(cols[c][a:b], float) for c in self.COLUMNS}, ref, (a, b)

    def close(self) -> None:
        """Remove the temporary files."""
        if self._files is not None:
            for f in self._files:
                f.close()
            self._files = None


def motion_report(folder, time, result, *, source: str = "", reference: dict | None = None,
                  magnetometer: bool = False):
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
    magnetometer : bool
        Whether the heading came from a magnetometer (for the text).

    Returns
    -------
    Path
    """
    t = np.asarray(time, dtype=np.float64)
    cols = result.columns(t)
    # the step every stage takes (records.nominal_dt), as the chunked path's MotionSeries has
    fs = 1.0 / nominal_dt(t)
    ref = None if not reference else dict(reference)
    series = MotionSeries(fs, rows=(t, cols, ref), reference=None if ref is None else list(ref))
    step = 1 << 18
    for a in range(0, t.size, step):
        series.push(t[a:a + step], {c: cols[c][a:a + step] for c in cols if c != "time"},
                    None if ref is None else {c: v[a:a + step] for c, v in ref.items()})
    first = (float(t[result.first_fault] - t[0])
             if result.faults and result.options.displacement == "vru" else None)
    return motion_report_of(folder, series, options=result.options, omega0=result.omega0,
                            faults=result.faults, first_fault_s=first, source=source,
                            magnetometer=magnetometer)


def motion_report_of(folder, series, *, options, omega0: float, faults: int = 0,
                     first_fault_s: float | None = None, source: str = "",
                     magnetometer: bool = False):
    """Write the HTML report of a motion run from what :class:`MotionSeries` gathered of its
    rows (the chunked path; :func:`motion_report` for a run in memory), its reference (if
    the series was given one) scored and drawn.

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
    magnetometer : bool
        Whether the heading came from a magnetometer (for the text).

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
                            f"positive starboard down, pitch bow up, "
                            + ("yaw from magnetic north (the magnetometer's heading)."
                               if magnetometer else
                               "yaw from the heading at the first sample (the gyros', without "
                               "a magnetometer: it drifts with the vertical gyro bias)."))
    if first_fault_s is not None:
        from inscomp.motion.pipeline import fault_text

        text = fault_text(faults, first_fault_s, which="first")
        rep.add_text("Faults in the input", f"{text[0].upper()}{text[1:]}. Times are from "
                     f"the first sample, as in the figures.")
    if series.scores is not None:
        rows = series.scores.rows()
        hs = series.scores.hs_m()
        by = {r[0]: r for r in rows}
        att = [[c, fixed(by[c][1], 3), fixed(by[c][2], 4)] for c in _ANGLES if c in by]
        if att:
            rep.add_table("Errors against the reference: attitude (after the first 60 s)",
                          ["column", "RMS error [deg]", "correlation [-]"], att,
                          note=("" if "yaw_deg" not in by else
                                "yaw_deg is scored as it comes, from magnetic north (the "
                                "magnetometer's heading)" if magnetometer else
                                "yaw_deg is scored as it comes: without a magnetometer the "
                                "heading is the gyros' from the first sample, and its error "
                                "grows with the vertical gyro bias"))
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
    rel, win, ref_win, _ = series.window(lo, hi)
    labels = {"roll_deg": "roll [deg]", "pitch_deg": "pitch [deg]", "yaw_deg": "yaw [deg]",
              "heave_m": "heave [m]", "surge_m": "surge [m]", "sway_m": "sway [m]"}
    for name, group, caption in (
            ("attitude", _ANGLES, "Roll, pitch and yaw"),
            ("displacement", _DISPL, "Heave (up), surge (forward), sway (starboard)")):
        fig, ax = rep.figure(3, 1, width_in=9.0, height_in=7.5, layout="constrained")
        for ax_, c in zip(ax[:, 0], group, strict=True):
            ax_.plot(rel, win[c], lw=0.9, label="inscomp")
            if c in ref_win:
                ax_.plot(rel, ref_win[c], "--", lw=0.9, color="k", label="reference")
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
    if series.scores is not None and series.errors_drawn:    # yaw alone: in the table only
        _errors_figure(rep, series, duration)
    fs = series.fs
    f, P, nper = series.spectra()
    fig, ax = rep.figure(1, 1, width_in=9.0, height_in=4.0, layout="constrained")
    ax_ = ax[0, 0]
    peak = 0.0
    for j, c in enumerate(("heave_m", "surge_m", "sway_m")):
        peak = max(peak, float(P[:, j].max()))
        ax_.semilogy(f, np.maximum(P[:, j], 1e-12), lw=0.8, label=c)
    ref_spectrum = series.reference_spectrum()
    if ref_spectrum is not None:
        fr, Pr, _ = ref_spectrum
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


def _errors_figure(rep, series, duration: float) -> None:
    """The figure of the errors against the reference after the first 60 s over the whole
    record: their samples, or the minimum and maximum of each bin of their envelope
    (:attr:`MotionSeries.errors`); yaw's drift is in the table only."""
    from inscomp.report.html import draw_band, legend_outside, sig

    # one axes per kind of error the reference has: attitude [deg], displacement [cm]
    kinds = sorted({0 if c.endswith("_deg") else 1 for c in series.errors_drawn})
    row = {k: i for i, k in enumerate(kinds)}
    fig, ax = rep.figure(len(kinds), 1, width_in=9.0, height_in=2.8 * len(kinds),
                         layout="constrained")
    band = series.errors.band() if series.errors is not None else None
    unit, name = (3600.0, "h") if duration > 3 * 3600.0 else (1.0, "s")
    drawn = {0: 0, 1: 0}                          # lines on each axes, for their colours
    for j, c in enumerate(series.errors_drawn):
        k = 0 if c.endswith("_deg") else 1
        draw_band(ax[row[k], 0], band, j, t0=series.t0, scale=100.0 if k else 1.0, lw=0.6,
                  t_unit_s=unit, label=c, color=f"C{drawn[k]}",
                  alpha=None if band.exact else 0.5)
        drawn[k] += 1
    for k, label in ((0, "attitude error [deg]"), (1, "displacement error [cm]")):
        if k in row:
            ax[row[k], 0].set_ylabel(label)
    ax[-1, 0].set_xlabel(f"time from the first sample [{name}]")
    for ax_ in ax[:, 0]:
        ax_.axhline(0.0, color="k", lw=0.5)
        ax_.grid(True, alpha=0.3)
        legend_outside(ax_)
    binned = (f": the minimum and maximum of each run of {band.block} samples "
              f"({sig(band.block / series.fs)} s)" if band is not None and not band.exact
              else "")
    rep.add_figure("errors", fig, "Errors against the reference (inscomp minus reference) "
                                  f"after the first 60 s, over the whole record{binned}.")
