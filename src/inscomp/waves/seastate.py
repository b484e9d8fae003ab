"""Sea state per window: the pipeline of :mod:`inscomp.waves` from samples to parameters.

:func:`sea_state` takes a vertical series (heave [m] or vertical acceleration [m/s^2],
positive up) and optionally two horizontal ones (north/east or surge/sway, the same
quantity), cuts them into windows, and returns a :class:`SeaStateResult`: per window the
frequency spectrum, the cut-off, the spectral and zero-crossing parameters and, with the
horizontals, the directional coefficients and directions.

The frequency spectrum of a window is the Welch estimate (:mod:`.spectra`), divided by
``omega^4`` for an acceleration, zero outside ``[f_low, band_hz[1]]``, then scaled by one
factor so that its integral equals the variance of the window's band-limited heave series
(:func:`.spectra.band_series`): Welch weighs the samples of a window's first and last
segment less than the others, and on a narrow-band, grouped sea that alone moves ``m0`` by
several per cent; the heave series weighs every sample of the window the same. The shape,
and so ``Tp``, ``Tm01`` and ``Tm02``, are Welch's; ``Hm0 = 4 sqrt(m0)`` is the window's. The
factor is kept (:attr:`SeaStateResult.welch_scale`).

Every window is then graded by the tests of :mod:`.quality` (QARTOD's flags: 1 pass,
2 not evaluated, 3 suspect, 4 fail): :attr:`SeaStateResult.qc_flag` and, per test,
:attr:`SeaStateResult.qc_flags` with the statistics in :attr:`SeaStateResult.qc_values`. The
parameters of a flagged window are computed as of any other.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from inscomp._envelope import block_minmax
from inscomp.errors import InputError
from inscomp.records import DT_STEPS, nominal_dt
from inscomp.waves import directional as _dir
from inscomp.waves import parameters as _par
from inscomp.waves import quality as _qc
from inscomp.waves import spectra as _spec
from inscomp.waves.spectra import QUANTITIES, WaveOptions

__all__ = ["SeaStateResult", "SeaStateStream", "HeavePreview", "sea_state", "DIRECTION_REFERENCES",
           "concatenate"]

#: What the directions are relative to: north (degrees true), or the vessel's bow.
DIRECTION_REFERENCES = ("true", "vessel")


@dataclass(frozen=True, eq=False)
class SeaStateResult:
    """Sea-state statistics of ``m`` windows.

    Attributes
    ----------
    start_s, end_s : (m,) ndarray
        Window start (its first sample) and end (start + ``window_s``) [s], in the time base
        of the input.
    freq_hz : (k,) ndarray
        Frequencies of the spectra [Hz]: the Welch bins in the band.
    spectrum : (m, k) ndarray
        Frequency spectrum ``S(f)`` [m^2/Hz], zero below ``f_low_hz``.
    f_low_hz : (m,) ndarray
        Low-frequency cut-off [Hz].
    noise_floor : (m,) ndarray
        Floor of the acceleration spectrum [(m/s^2)^2/Hz] (NaN where not estimated).
    noise_hm0_m : (m,) ndarray
        ``4 sqrt`` of the floor lifted by ``1 / omega^4`` and integrated over the kept band
        [m]: the Hm0 that the noise alone would read (NaN where not estimated).
    hm0_m, tp_s, tm01_s, tm02_s : (m,) ndarray
        Spectral parameters [m, s].
    hmax_m, h13_m, tz_s : (m,) ndarray
        Zero-up-crossing parameters [m, s].
    n_waves : (m,) ndarray of int
        Waves counted per window.
    welch_scale : (m,) ndarray
        Ratio of the heave series' band variance to the Welch estimate's ``m0``.
    heave_m : (m, n) ndarray or None
        The band-limited heave of each window [m] (None where it was not kept: see
        ``heave_limit`` of :func:`sea_state` and :class:`SeaStateStream`).
    fs_hz : float
        Sample rate [Hz].
    a1, b1, a2, b2 : (m, k) ndarray or None
        Directional coefficients (see :mod:`.directional`); None without horizontals.
    dp_rad, dm_rad, spread_rad : (m,) ndarray or None
        Peak and mean direction the waves come from, in ``[0, 2 pi)``, and the spread [rad].
    direction_reference : str or None
        ``"true"`` (clockwise from north) or ``"vessel"`` (clockwise from the bow).
    quantity : str
        What the input was: ``"displacement"`` or ``"acceleration"``.
    options : WaveOptions
    qc_flag : (m,) ndarray of int8
        The worst flag of each window's quality tests (:mod:`.quality`): 1 pass, 2 not
        evaluated, 3 suspect, 4 fail.
    qc_flags : dict of (m,) ndarray of int8
        The flag of each test (:data:`.quality.QC_TESTS`).
    qc_values : dict of (m,) ndarray
        The statistic each test graded (NaN where not evaluated).
    notes : list of str
        What was dropped (a tail shorter than a window), in words.
    heave_preview : HeavePreview or None
        What a report draws of the heave, kept whatever the record's length.
    """

    start_s: np.ndarray
    end_s: np.ndarray
    freq_hz: np.ndarray
    spectrum: np.ndarray
    f_low_hz: np.ndarray
    noise_floor: np.ndarray
    noise_hm0_m: np.ndarray
    hm0_m: np.ndarray
    tp_s: np.ndarray
    tm01_s: np.ndarray
    tm02_s: np.ndarray
    hmax_m: np.ndarray
    h13_m: np.ndarray
    tz_s: np.ndarray
    n_waves: np.ndarray
    welch_scale: np.ndarray
    heave_m: np.ndarray | None
    fs_hz: float
    quantity: str
    options: WaveOptions
    a1: np.ndarray | None = None
    b1: np.ndarray | None = None
    a2: np.ndarray | None = None
    b2: np.ndarray | None = None
    dp_rad: np.ndarray | None = None
    dm_rad: np.ndarray | None = None
    spread_rad: np.ndarray | None = None
    direction_reference: str | None = None
    qc_flag: np.ndarray | None = None
    qc_flags: dict | None = None
    qc_values: dict | None = None
    notes: list = field(default_factory=list)
    heave_preview: HeavePreview | None = None

    @property
    def n_windows(self) -> int:
        """Number of windows."""
        return int(self.start_s.size)

    @property
    def directional(self) -> bool:
        """Whether directions were estimated."""
        return self.a1 is not None

    @property
    def qc_tests(self) -> list:
        """Per window, the names of the quality tests it did not pass (suspect or fail),
        ``[]`` where it passed them all."""
        if self.qc_flags is None:
            return [[] for _ in range(self.n_windows)]
        return [_qc.failed_tests(self.qc_flags, i) for i in range(self.n_windows)]

    def columns(self) -> dict:
        """The per-window table of ``WAVES.csv`` (degrees only here, at the edge), the
        quality flag and the names of the tests not passed (``;``-joined) last."""
        cols = {"start_time": self.start_s, "end_time": self.end_s, "hm0_m": self.hm0_m,
                "tp_s": self.tp_s, "tm01_s": self.tm01_s, "tm02_s": self.tm02_s,
                "hmax_m": self.hmax_m, "h13_m": self.h13_m, "tz_s": self.tz_s,
                "f_low_hz": self.f_low_hz}
        if self.directional:
            cols["dp_deg"] = np.rad2deg(self.dp_rad)
            cols["dm_deg"] = np.rad2deg(self.dm_rad)
            cols["spread_deg"] = np.rad2deg(self.spread_rad)
        if self.qc_flag is not None:
            cols["qc_flag"] = self.qc_flag.astype(np.int64)
            cols["qc_tests"] = np.array([";".join(t) for t in self.qc_tests], dtype=object)
        return cols

    def directional_spectrum(self, n_directions: int | None = None):
        """``E(f, theta)`` by the maximum entropy method.

        Parameters
        ----------
        n_directions : int, optional
            Bins over the circle (default ``options.n_directions``); each bin holds the mean
            of the distribution over it (evaluated on a 0.5 degree grid).

        Returns
        -------
        dir_rad : (d,) ndarray
            Bin centres, the direction the waves come from [rad], from 0.
        efth : (m, k, d) ndarray
            [m^2/Hz/rad].
        """
        if not self.directional:
            raise InputError("Expected a directional result (horizontal displacements and a "
                             "heading), got a vertical one only")
        d = self.options.n_directions if n_directions is None else int(n_directions)
        fine = 720 // d if 720 % d == 0 else max(1, int(np.ceil(720 / d)))
        width = 2.0 * np.pi / d
        th = (np.arange(d * fine) + 0.5) * (width / fine) - 0.5 * width
        D = _dir.mem_distribution(self.a1, self.b1, self.a2, self.b2, th)
        D = D.reshape(D.shape[:-1] + (d, fine)).mean(axis=-1)
        D /= np.maximum(D.sum(axis=-1, keepdims=True) * width, 1e-300)
        return np.arange(d) * width, self.spectrum[..., None] * D


def _check_series(name: str, x, n: int, offset: int = 0) -> np.ndarray:
    x = np.asarray(x, dtype=np.float64)
    if x.shape != (n,):
        raise InputError(f"Expected {name} of shape ({n},), got shape {x.shape}")
    bad = np.flatnonzero(~np.isfinite(x))
    if bad.size:
        i = int(bad[0]) + offset
        raise InputError(f"Expected finite {name}, got {x[bad[0]]} at index {i}", row=i)
    return x


def _gap_error(time: np.ndarray, g: int, offset: int = 0) -> InputError:
    """The error of a gap after sample ``g`` of ``time`` (``offset``: the index of its
    sample 0 in the record)."""
    i = g + offset
    return InputError(f"Expected a uniformly sampled record, got a gap of "
                      f"{time[g + 1] - time[g]:.6g} s after t = {time[g]:.6g} s (index {i}); "
                      f"split the record at its gaps", row=i + 1, time=float(time[g + 1]))


def _check_quantity(quantity: str, direction_reference: str) -> None:
    if quantity not in QUANTITIES:
        raise InputError(f"Expected quantity in {QUANTITIES}, got {quantity!r}")
    if direction_reference not in DIRECTION_REFERENCES:
        raise InputError(f"Expected direction_reference in {DIRECTION_REFERENCES}, got "
                         f"{direction_reference!r}")


def sea_state(time, vertical, *, quantity: str = "displacement", horizontal=None,
              direction_reference: str = "true", options: WaveOptions | None = None,
              heave_limit: int | None = None) -> SeaStateResult:
    """Per-window spectra and sea-state parameters of one uniformly sampled record.

    The record is checked whole, then analysed as :class:`SeaStateStream` analyses it
    (in groups of windows): a record pushed to a stream in pieces gives the same numbers.

    Parameters
    ----------
    time : (n,) array_like
        Sample times [s], uniform (no gaps: split the record at gaps and call once per part,
        then :func:`concatenate`).
    vertical : (n,) array_like
        Heave [m] or vertical acceleration [m/s^2], positive up (a constant or slow offset,
        such as gravity or a bias, is removed).
    quantity : {"displacement", "acceleration"}
        What ``vertical`` and ``horizontal`` hold.
    horizontal : (n, 2) array_like, optional
        North, east (or surge, sway) in the same quantity: gives the directions.
    direction_reference : {"true", "vessel"}
        What the horizontals are: north/east (directions in degrees true) or surge/sway
        (relative to the bow).
    options : WaveOptions, optional
    heave_limit : int, optional
        Keep every window's band-limited heave (:attr:`SeaStateResult.heave_m`) while the
        windows hold at most this many samples (None: always).

    Returns
    -------
    SeaStateResult

    Raises
    ------
    InputError
        Shapes that disagree, non-finite values, a time base that is not uniform, or a record
        shorter than one window.
    """
    from inscomp.validate.timebase import check_time

    _check_quantity(quantity, direction_reference)
    time = np.asarray(time, dtype=np.float64)
    if time.ndim != 1 or time.size < 2:
        raise InputError(f"Expected time of shape (n,) with n >= 2, got shape {time.shape}")
    n = time.size
    z = _check_series("vertical", vertical, n)
    hz = None
    if horizontal is not None:
        hz = np.asarray(horizontal, dtype=np.float64)
        if hz.shape != (n, 2):
            raise InputError(f"Expected horizontal of shape ({n}, 2), got shape {hz.shape}")
        _check_series("horizontal[:, 0]", hz[:, 0], n)
        _check_series("horizontal[:, 1]", hz[:, 1], n)
    tb = check_time(time)
    if tb.gaps.size:
        raise _gap_error(time, int(tb.gaps[0]))
    stream = SeaStateStream(quantity=quantity, horizontal=hz is not None,
                            direction_reference=direction_reference, options=options,
                            heave_limit=heave_limit, check=False)
    stream.push(time, z, hz)
    return stream.finish()


#: Samples of the windows analysed at once: a record's windows are analysed in groups of
#: ``max(1, GROUP_SAMPLES // n_window)`` (the first group from the record's first window),
#: whatever pieces it comes in, so that the analysis holds one group in memory and a record
#: pushed in pieces gives the numbers of one given whole, to the last bit.
GROUP_SAMPLES = 1 << 18
#: Blocks per window of the heave envelope a report draws (:class:`HeavePreview`).
PREVIEW_BLOCKS = 500
#: Seconds of one window's heave a report draws sample by sample.
PREVIEW_S = 300.0


@dataclass(frozen=True, eq=False)
class HeavePreview:
    """What a report draws of the band-limited heave, in memory that does not grow with the
    record: the envelope of every window and the first minutes of one.

    Attributes
    ----------
    block : int
        Samples per envelope block (the last block of a window may be shorter).
    low, high : (m, b) ndarray
        Minimum and maximum of each block of each window [m].
    shown_start_s : float
        Start of the window drawn sample by sample: the largest Hm0 among the windows that
        passed quality control (flag 1 or 2), else among all, the first of equals (the first
        window where no Hm0 is finite).
    samples : (k,) ndarray
        Its first samples [m] (``PREVIEW_S`` at most).
    candidates : tuple
        ``(passed, any, first)``, each ``(hm0_m, start_s, samples)`` or None: what
        :func:`concatenate` merges.
    """

    block: int
    low: np.ndarray
    high: np.ndarray
    shown_start_s: float
    samples: np.ndarray
    candidates: tuple


def heave_envelope(heave: np.ndarray):
    """The envelope of each window's heave ``(m, n)``: ``(block, low, high)``, the minimum
    and maximum of each block of ``block`` samples (:data:`PREVIEW_BLOCKS` blocks a window;
    the last one may be shorter), ``(m, b)`` each [m] (:func:`inscomp._envelope.block_minmax`,
    which the other reports' envelopes use too)."""
    block = -(-heave.shape[1] // PREVIEW_BLOCKS)
    low, high = block_minmax(heave, block, axis=1)
    return block, low, high


class _Preview:
    """Builds a :class:`HeavePreview` from the groups of windows, in time order."""

    def __init__(self):
        self.low: list = []
        self.high: list = []
        self.block = 1
        self.best = None        # (hm0, start, samples): largest Hm0 that passed QC
        self.top = None         # largest finite Hm0
        self.first = None       # the first window

    def add(self, res: SeaStateResult) -> None:
        h = res.heave_m
        g, n = h.shape
        self.block, low, high = heave_envelope(h)
        self.low.append(low)
        self.high.append(high)
        span = min(n, int(round(min(PREVIEW_S, res.options.window_s) * res.fs_hz)))
        passed = np.ones(g, bool) if res.qc_flag is None else res.qc_flag <= 2
        for j in range(g):
            v = float(res.hm0_m[j])

            def cand(j=j, v=v):
                return (v, float(res.start_s[j]), h[j, :span].copy())

            if self.first is None:
                self.first = cand()
            if not np.isfinite(v):
                continue
            if self.top is None or v > self.top[0]:
                self.top = cand()
            if passed[j] and (self.best is None or v > self.best[0]):
                self.best = cand()

    def result(self) -> HeavePreview:
        return _preview(self.block, np.concatenate(self.low), np.concatenate(self.high),
                        (self.best, self.top, self.first))


def _preview(block: int, low, high, candidates) -> HeavePreview:
    shown = next(c for c in candidates if c is not None)
    return HeavePreview(block=block, low=low, high=high, shown_start_s=shown[1],
                        samples=shown[2], candidates=candidates)


def _merge_previews(previews) -> HeavePreview | None:
    """The preview of parts' results taken together (each in time order; the same window
    length, as :func:`concatenate` requires)."""
    if any(p is None for p in previews):
        return None
    previews = sorted(previews, key=lambda p: p.candidates[2][1])
    merged = []
    for k in range(3):
        best = None
        for p in previews:
            c = p.candidates[k]
            if c is not None and (best is None or (k < 2 and c[0] > best[0])):
                best = c
        merged.append(best)
    return _preview(previews[0].block, np.concatenate([p.low for p in previews]),
                    np.concatenate([p.high for p in previews]), tuple(merged))


class SeaStateStream:
    """:func:`sea_state` of one uniformly sampled record pushed in pieces (a file read in
    chunks), in memory bounded by a group of windows (:data:`GROUP_SAMPLES`).

    The windows are analysed in the groups :func:`sea_state` analyses them in, as soon as a
    group's samples (with the margins of its heave series) have come, so the result equals
    :func:`sea_state`'s of the whole record to the last bit. The nominal step is the first
    samples' (:func:`inscomp.records.nominal_dt`), as for the whole record. Each piece is
    checked as it comes (``check``): finite values, time increasing at the nominal step,
    no gap, with the index of the sample in the record; the first such problem in the
    order of the record is raised. A band beyond the Nyquist frequency, a record shorter
    than a window and Welch segments too short are raised by :meth:`finish`, in that order
    (as :func:`sea_state` raises them, after the time base).

    Parameters
    ----------
    quantity : {"displacement", "acceleration"}
    horizontal : bool
        Whether horizontals are pushed (the directions).
    direction_reference : {"true", "vessel"}
    options : WaveOptions, optional
    heave_limit : int, optional
        Keep every window's band-limited heave while the windows hold at most this many
        samples (None: always; 0: never). A report draws :attr:`SeaStateResult.heave_preview`
        without it.
    check : bool
        Check the pieces (False where the caller has checked the record).
    """

    def __init__(self, *, quantity: str = "displacement", horizontal: bool = False,
                 direction_reference: str = "true", options: WaveOptions | None = None,
                 heave_limit: int | None = 0, check: bool = True):
        _check_quantity(quantity, direction_reference)
        self.quantity = quantity
        self.horizontal = bool(horizontal)
        self.direction_reference = direction_reference
        self.opts = WaveOptions() if options is None else options
        self.heave_limit = heave_limit
        self.check = check
        self.n = 0                  # samples pushed
        self._base = 0              # record index of the first sample held
        self._held: list = []       # (time, vertical, horizontal) pieces from _base
        self._checked = 0           # samples whose time was checked
        self._dt: float | None = None
        self._next = 0              # the next window to analyse
        self._groups: list = []
        self._kept = 0              # heave samples kept
        self._preview = _Preview()
        self._done = False
        self._band_error = self._segment_error = None   # found, raised by finish
        self._refused = False       # one of them: no window is analysed

    # ---- samples in -----------------------------------------------------------------------
    def push(self, time, vertical, horizontal=None) -> None:
        """Add the next samples (the windows they complete are analysed now).

        Parameters
        ----------
        time : (k,) array_like
            [s].
        vertical : (k,) array_like
            [m] or [m/s^2].
        horizontal : (k, 2) array_like, optional
            Required when the stream was made with ``horizontal=True``.
        """
        if self._done:
            raise RuntimeError("SeaStateStream: push after finish")
        t = np.asarray(time, dtype=np.float64)
        if t.ndim != 1:
            raise InputError(f"Expected time of shape (k,), got shape {t.shape}")
        k = t.size
        if k == 0:
            return
        z = _check_series("vertical", vertical, k, self.n) if self.check else \
            np.asarray(vertical, dtype=np.float64)
        hz = None
        if self.horizontal:
            if horizontal is None:
                raise InputError("Expected horizontal samples (the stream was made with "
                                 "horizontal=True), got none")
            hz = np.asarray(horizontal, dtype=np.float64)
            if hz.shape != (k, 2):
                raise InputError(f"Expected horizontal of shape ({k}, 2), got shape "
                                 f"{hz.shape}")
            if self.check:
                _check_series("horizontal[:, 0]", hz[:, 0], k, self.n)
                _check_series("horizontal[:, 1]", hz[:, 1], k, self.n)
        self._held.append((t, z, hz))
        self.n += k
        if self._dt is None and self.n > DT_STEPS:
            self._start()
        if self._dt is not None:
            self._check_time()
            if not self._refused:
                self._analyse(final=False)

    def finish(self) -> SeaStateResult:
        """Analyse the last windows; the result of all of them.

        Raises
        ------
        InputError
            A record shorter than one window (or than two samples).
        """
        if self._done:
            raise RuntimeError("SeaStateStream: finish called twice")
        self._done = True
        if self.n < 2:
            raise InputError(f"Expected time of shape (n,) with n >= 2, got shape ({self.n},)")
        if self._dt is None:
            self._start()
        self._check_time()
        n, n_win, dt = self.n, self._n_win, self._dt
        # in sea_state's order: the time base, the band, the length, the Welch segments
        if self._band_error is not None:
            raise self._band_error
        if n < n_win:
            raise InputError(f"Expected a record at least one window long "
                             f"({self.opts.window_s:g} s), got {n * dt:.6g} s ({n} samples at "
                             f"{1.0 / dt:g} Hz); give a shorter window (--window-s)")
        if self._segment_error is not None:
            raise self._segment_error
        self._analyse(final=True)
        m = (n - n_win) // self._step + 1
        notes = []
        covered = (m - 1) * self._step + n_win
        if covered < n:
            notes.append(f"the last {(n - covered) * dt:.6g} s after the last whole window "
                         f"were not analysed")
        res = concatenate(self._groups)
        self._groups = []
        heave = res.heave_m if self.heave_limit is None or self._kept <= self.heave_limit \
            else None
        return replace(res, notes=notes, heave_m=heave, heave_preview=self._preview.result())

    # ---- inside ---------------------------------------------------------------------------
    def _start(self) -> None:
        """The nominal step from the first samples, and what follows from it."""
        head = np.concatenate([p[0] for p in self._held])[:DT_STEPS + 1]
        self._dt = dt = nominal_dt(head)
        fs = 1.0 / dt
        hi = self.opts.band_hz[1]
        # held until the end (finish), after the checks of the time base of every sample
        if hi > 0.5 * fs:
            self._band_error = InputError(
                f"Expected the band's upper limit {hi:g} Hz below the Nyquist frequency "
                f"{0.5 * fs:g} Hz of this record ({fs:g} Hz)")
        nper = int(round(self.opts.segment_s * fs))
        if nper < 8:
            self._segment_error = InputError(
                f"Expected Welch segments of at least 8 samples, got {nper} "
                f"({self.opts.segment_s:g} s at {fs:g} Hz)")
        self._refused = self._band_error is not None or self._segment_error is not None
        self._n_win = n_win = int(round(self.opts.window_s * fs))
        self._step = max(1, int(round(n_win * (1.0 - self.opts.overlap))))
        self._per_group = max(1, GROUP_SAMPLES // n_win)
        # the heave series' margin (:func:`.spectra.band_series`, whose record has at least
        # one window)
        self._pad = max(0, min(int(round(self.opts.margin_s * fs)), n_win // 2))

    def _check_time(self) -> None:
        """Check the times not checked yet, against the nominal step."""
        from inscomp.validate.timebase import check_time

        if not self.check or self._checked >= self.n:
            return
        lo = max(self._checked - 1, 0)      # the last sample checked, for the step into them
        t = self._take(lo, self.n)[0]
        if t.size >= 2:
            tb = check_time(t, dt=self._dt, index_offset=lo)
            if tb.gaps.size:
                raise _gap_error(t, int(tb.gaps[0]), lo)
        self._checked = self.n

    def _take(self, a: int, b: int):
        """Samples ``a`` to ``b`` of the record (held), as one array each; the pieces held
        are joined into one."""
        if len(self._held) > 1:
            t = np.concatenate([p[0] for p in self._held])
            z = np.concatenate([p[1] for p in self._held])
            hz = None if not self.horizontal else np.concatenate([p[2] for p in self._held])
            self._held = [(t, z, hz)]
        t, z, hz = self._held[0]
        i, j = a - self._base, b - self._base
        return t[i:j], z[i:j], None if hz is None else hz[i:j]

    def _drop(self, a: int) -> None:
        """Forget the samples before ``a``."""
        if a <= self._base:
            return
        t, z, hz = self._take(self._base, self.n)
        i = a - self._base
        self._held = [(t[i:].copy(), z[i:].copy(), None if hz is None else hz[i:].copy())]
        self._base = a

    def _analyse(self, final: bool) -> None:
        """Analyse the groups of windows whose samples have all come (``final``: the rest)."""
        n, n_win, step, g, pad = self.n, self._n_win, self._step, self._per_group, self._pad
        m = (n - n_win) // step + 1 if n >= n_win else 0      # windows with their samples
        while self._next < m:
            k0 = self._next
            k1 = min(k0 + g, m) if final else k0 + g
            if k1 > m or (not final and (k1 - 1) * step + n_win + pad > n):
                return          # the group's last window (or its margin) has not come
            starts = np.arange(k0, k1, dtype=np.int64) * step
            a = max(0, int(starts[0]) - pad)
            b = min(n, int(starts[-1]) + n_win + pad)
            t, z, hz = self._take(a, b)
            res = _windows(t[starts - a], z, hz, starts - a, n_win, 1.0 / self._dt,
                           self._dt, self.quantity, self.direction_reference, self.opts)
            self._preview.add(res)
            self._kept += res.heave_m.size
            if self.heave_limit is not None and self._kept > self.heave_limit:
                res = replace(res, heave_m=None)
                for i, r in enumerate(self._groups):
                    self._groups[i] = replace(r, heave_m=None)
            self._groups.append(res)
            self._next = k1
            # the last sample stays: the step into the next piece is checked from it
            self._drop(min(max(0, k1 * step - pad), self.n - 1))


def _windows(t0, z, hz, starts, n_win: int, fs: float, dt: float, quantity: str,
             direction_reference: str, opts: WaveOptions) -> SeaStateResult:
    """The analysis of the windows at ``starts`` of the samples ``z`` (and ``hz``): one
    group, with the margins of its heave series (mirrored only where ``z`` is the record's
    start or end). ``t0``: the windows' start times [s]."""
    nper = int(round(opts.segment_s * fs))      # >= 8 (SeaStateStream checks it)
    lo, hi = opts.band_hz
    idx = starts[:, None] + np.arange(n_win)[None, :]
    Z = z[idx]
    f, FZ = _spec.segment_ffts(Z, fs, opts)
    Czz = np.real(_spec.welch_from_ffts(FZ, FZ, nper))
    w4 = (2.0 * np.pi * f) ** 4
    if quantity == "acceleration":
        S_a = Czz
        with np.errstate(divide="ignore", invalid="ignore"):
            S = np.where(f > 0, Czz / w4, 0.0)
    else:
        S = Czz
        S_a = Czz * w4
    if opts.f_low_hz is None:
        f_low, floor = _spec.noise_cutoff(f, S_a, opts.band_hz, opts.snr)
    else:
        df = f[1] - f[0]
        j = int(np.searchsorted(f, opts.f_low_hz - 1e-9 * df))
        f_low = np.full(starts.size, f[min(j, f.size - 1)])
        floor = np.full(starts.size, np.nan)
    inband = (f >= lo) & (f <= hi)
    freq = f[inband]
    keep = (freq[None, :] >= f_low[:, None])
    S_s = np.where(keep, _spec.smooth(S, opts.smooth_bins)[:, inband], 0.0)
    m0_w = _par.spectral_moments(freq, S_s, (0,))[0]
    df = f[1] - f[0]
    margin = int(round(opts.margin_s * fs))
    heave = _spec.band_series(z, starts, n_win, fs, f_low - 0.5 * df, hi + 0.5 * df,
                              quantity=quantity, margin=margin)
    m0_t = np.var(heave, axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        scale = np.where(m0_w > 0, m0_t / m0_w, np.nan)
    spectrum = S_s * np.where(np.isfinite(scale), scale, 0.0)[:, None]
    par = _par.spectral_parameters(freq, spectrum)
    zc = _par.zero_crossing(heave, fs)
    with np.errstate(divide="ignore", invalid="ignore"):
        wb = (2.0 * np.pi * freq) ** 4
        noise_hm0 = 4.0 * np.sqrt(np.sum(np.where(keep, floor[:, None] / wb, 0.0), axis=1) * df)
    kw = {}
    if hz is not None:
        FX = _spec.segment_ffts(hz[:, 0][idx], fs, opts)[1]
        FY = _spec.segment_ffts(hz[:, 1][idx], fs, opts)[1]
        sm = opts.smooth_bins

        def _c(a, b):
            return _spec.smooth(_spec.welch_from_ffts(a, b, nper), sm)[:, inband]

        C_zz = _spec.smooth(Czz, sm)[:, inband]
        C_xx = np.real(_c(FX, FX))
        C_yy = np.real(_c(FY, FY))
        co = _dir.fourier_coefficients(C_zz, C_xx, C_yy, _c(FZ, FX), _c(FZ, FY), _c(FX, FY))
        co = {k: np.where(keep, v, 0.0) for k, v in co.items()}
        dpar = _dir.direction_parameters(freq, spectrum, co["a1"], co["b1"])
        kw = dict(co, **dpar, direction_reference=direction_reference)
    qc_flags, qc_values = _qc.window_quality(
        Z, fs, f=f, C=Czz, quantity=quantity, f_low=f_low, band_hz=opts.band_hz, freq=freq,
        spectrum=spectrum, heave=heave, hm0_m=par["hm0_m"], tm02_s=par["tm02_s"],
        noise_hm0_m=noise_hm0, block_s=opts.segment_s)
    return SeaStateResult(
        start_s=t0, end_s=t0 + n_win * dt, freq_hz=freq, spectrum=spectrum, f_low_hz=f_low,
        noise_floor=floor, noise_hm0_m=noise_hm0, hm0_m=par["hm0_m"], tp_s=par["tp_s"],
        tm01_s=par["tm01_s"], tm02_s=par["tm02_s"], hmax_m=zc["hmax_m"], h13_m=zc["h13_m"],
        tz_s=zc["tz_s"], n_waves=zc["n_waves"], welch_scale=scale, heave_m=heave, fs_hz=fs,
        quantity=quantity, options=opts, qc_flag=_qc.aggregate(qc_flags),
        qc_flags=qc_flags, qc_values=qc_values, **kw)


def concatenate(results) -> SeaStateResult:
    """The windows of several results of the same settings and rate, in time order.

    Parameters
    ----------
    results : sequence of SeaStateResult
        From the parts of one record (e.g. split at its gaps), with equal ``options``,
        ``fs_hz``, ``quantity`` and directional or not.

    Returns
    -------
    SeaStateResult

    Raises
    ------
    InputError
        No result, or results that cannot be joined.
    """
    results = list(results)
    if not results:
        raise InputError("Expected at least one result, got none")
    first = results[0]
    if len(results) == 1:
        return first
    for r in results[1:]:
        if (r.options != first.options or r.quantity != first.quantity
                or r.directional != first.directional or not np.isclose(r.fs_hz, first.fs_hz)
                or r.freq_hz.shape != first.freq_hz.shape):
            raise InputError("Expected parts analysed with the same settings and sample rate")
    order = np.argsort(np.concatenate([r.start_s for r in results]), kind="stable")
    kw = {}
    for name in ("start_s", "end_s", "spectrum", "f_low_hz", "noise_floor", "noise_hm0_m",
                 "hm0_m", "tp_s", "tm01_s", "tm02_s", "hmax_m", "h13_m", "tz_s", "n_waves",
                 "welch_scale", "heave_m", "a1", "b1", "a2", "b2", "dp_rad", "dm_rad",
                 "spread_rad"):
        vals = [getattr(r, name) for r in results]
        kw[name] = None if any(v is None for v in vals) else \
            np.concatenate(vals, axis=0)[order]
    kw["heave_preview"] = _merge_previews([r.heave_preview for r in results])
    kw["qc_flag"] = None
    for name in ("qc_flags", "qc_values"):
        vals = [getattr(r, name) for r in results]
        kw[name] = None if any(v is None for v in vals) else {
            k: np.concatenate([v[k] for v in vals])[order] for k in vals[0]}
    if kw["qc_flags"] is not None:
        kw["qc_flag"] = _qc.aggregate(kw["qc_flags"])
    notes = [n for r in results for n in r.notes]
    return SeaStateResult(freq_hz=first.freq_hz, fs_hz=first.fs_hz, quantity=first.quantity,
                          options=first.options, direction_reference=first.direction_reference,
                          notes=notes, **kw)
