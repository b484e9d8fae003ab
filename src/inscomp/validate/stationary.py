"""Stationary detection: where a sensor is at rest, from its own samples.

:func:`find_stationary` finds the windows whose specific force barely moves compared with
its magnitude (at rest an accelerometer reads gravity only), whatever the unit; the sanity
checks (:mod:`inscomp.validate.sanity`) and inspection read the gravity level, the frame
and the rate at rest from them. :func:`rest_warnings` tests a record that is meant to be at
rest (a calibration segment) channel by channel, without needing gravity.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from inscomp.records import AXES

__all__ = ["Stationary", "StationaryStream", "RestStream", "find_stationary",
           "rest_warnings"]

_LEVEL = 0.95            # |f_z| > 0.95 |f|: level
# rest test (see rest_warnings): window length [s], and how many times the spread of the
# window means may exceed what white noise gives, and by how much at least [unit]
_REST_WINDOW_S = 0.2
_REST_RATIO = 5.0
_REST_FLOOR = {"accel": 1e-3, "gyro": 1e-4}


@dataclass(frozen=True)
class Stationary:
    """Stationary stretches of a record (see :func:`find_stationary`).

    Attributes
    ----------
    segments : (m, 2) ndarray of int
        Half-open sample ranges ``[i0, i1)`` at rest, at least ``min_duration_s`` long.
    window : int
        Window length [samples].
    level : (k,) ndarray
        Median over the stationary windows of the window mean of ``f`` (NaN when none), in
        the units of ``f``.
    magnitude : float
        Median over the stationary windows of ``|mean f|`` (NaN when none).
    level_fraction : float
        Share of the stationary windows that are level (``|f_z| > 0.95 |f|``).
    z_sign : float
        Median sign of ``f_z`` over the level windows (0 without a z axis or level window).
    rate_at_rest : float
        Lower quartile over the stationary windows of ``|mean omega|`` (NaN without rates):
        the rate of the quietest stretches, so that a steady turn -- which an accelerometer
        cannot tell from rest -- in a minority of them does not count.
    windows_checked : int
        Windows looked at.
    """

    segments: np.ndarray
    window: int
    level: np.ndarray
    magnitude: float
    level_fraction: float
    z_sign: float
    rate_at_rest: float
    windows_checked: int

    @property
    def found(self) -> bool:
        """Whether any stationary window was found."""
        return bool(np.isfinite(self.magnitude))


def find_stationary(time: np.ndarray, f: np.ndarray, *, axes=AXES, omega: np.ndarray | None = None,
                    window_s: float = 1.0, rel_std: float = 0.02, min_duration_s: float = 2.0,
                    max_windows: int | None = None, strided: bool = False) -> Stationary:
    """Find where a sensor is at rest from its accelerometers alone, whatever their unit.

    A window of ``window_s`` is stationary when the RMS over axes of the standard
    deviation of ``f`` is below ``rel_std`` times ``|mean f|``: the specific force is
    steady compared with its size. At rest that size is gravity; where gravity was removed
    (``|f|`` ~ 0) nothing is stationary by this test, on purpose.

    Parameters
    ----------
    time : (n,) ndarray
        Sample times [s] (only the median step is used).
    f : (n, k) ndarray
        Specific force, any unit.
    axes : sequence of k str
        The axes of ``f`` (z is needed for the level test).
    omega : (n, 3) ndarray, optional
        Angular rates [rad/s], for ``rate_at_rest``.
    window_s : float
        Window length [s].
    rel_std : float
        Threshold on the relative steadiness.
    min_duration_s : float
        Shortest segment reported [s].
    max_windows : int, optional
        Look at this many windows spread over the record (None: all). The level and
        magnitude are then estimated from those; segments are only reported for ``None``.
    strided : bool
        With ``max_windows``: look at every ``s``-th of the consecutive windows, ``s`` the
        smallest power of two that leaves at most ``max_windows`` of them, instead of
        windows spread evenly (which start anywhere). The strided choice is the one a
        stream can make without knowing the record's length
        (:class:`StationaryStream`), which gives the same result.

    Returns
    -------
    Stationary
    """
    if strided:
        st = StationaryStream(np.asarray(f).reshape(len(f), -1).shape[1], axes=axes,
                              omega=omega is not None, window_s=window_s, rel_std=rel_std,
                              max_windows=max_windows)
        st.push(time, f, omega)
        return st.result(min_duration_s=min_duration_s)
    f = np.asarray(f, np.float64)
    if f.ndim == 1:
        f = f[:, None]
    n, k = f.shape
    t = np.asarray(time, np.float64)
    if n < 4:
        return _empty(k)
    dt = _step(t[: min(n, _DT_STEPS + 1)])
    w = _window(dt, window_s)
    n_win = n // w
    if n_win < 1:
        return _empty(k)
    if max_windows is not None and n_win > max_windows:
        starts = np.linspace(0, n - w, max_windows).astype(np.int64)
        idx = starts[:, None] + np.arange(w)
        blocks = f[idx]
        om = omega[idx] if omega is not None else None
    else:
        starts = np.arange(n_win, dtype=np.int64) * w
        blocks = f[: n_win * w].reshape(n_win, w, k)
        om = omega[: n_win * w].reshape(n_win, w, 3) if omega is not None else None
    mean, std, om_mean = _window_stats(blocks, om)
    every = max_windows is None or n_win <= max_windows
    return _stationary(mean, std, om_mean, w=w, n=n, dt=dt, axes=axes, rel_std=rel_std,
                       min_duration_s=min_duration_s, checked=starts.size, segments=every)


#: Steps of the record's start that give the window's step (as much as a stream buffers).
_DT_STEPS = 200_000


def _empty(k: int) -> Stationary:
    return Stationary(np.zeros((0, 2), np.int64), 0, np.full(k, np.nan), float("nan"), 0.0, 0.0,
                      float("nan"), 0)


def _step(t: np.ndarray) -> float:
    """The median of the finite positive steps of ``t`` (0 when none)."""
    d = np.diff(t)
    d = d[np.isfinite(d) & (d > 0)]
    return float(np.median(d)) if d.size else 0.0


def _window(dt: float, window_s: float) -> int:
    return max(8, int(round(window_s / dt))) if dt > 0 else 8


def _window_stats(blocks: np.ndarray, om: np.ndarray | None):
    """Per window ``(m, w, k)``: the mean ``(m, k)``, the RMS over axes of the standard
    deviation ``(m,)`` and the mean rate ``(m, 3)`` (None without rates). Each window's
    numbers depend on that window only, however many are computed together."""
    with np.errstate(invalid="ignore"):
        mean = blocks.mean(axis=1)
        std = np.sqrt(np.sum(blocks.var(axis=1), axis=1))
        om_mean = om.mean(axis=1) if om is not None else None
    return mean, std, om_mean


def _stationary(mean, std, om_mean, *, w, n, dt, axes, rel_std, min_duration_s, checked,
                segments) -> Stationary:
    """:class:`Stationary` from the statistics of the windows looked at (all consecutive
    windows when ``segments``, which are then reported)."""
    k = mean.shape[1]
    mag = np.sqrt(np.sum(mean ** 2, axis=1))
    still = np.isfinite(mag) & (mag > 0) & (std < rel_std * mag)
    m = int(still.sum())
    if m == 0:
        return Stationary(np.zeros((0, 2), np.int64), w, np.full(k, np.nan), float("nan"), 0.0,
                          0.0, float("nan"), checked)
    level = np.median(mean[still], axis=0)
    magnitude = float(np.median(mag[still]))
    z_sign, frac = 0.0, 0.0
    if "z" in axes:
        jz = list(axes).index("z")
        lev = still & (np.abs(mean[:, jz]) > _LEVEL * mag)
        frac = float(lev.sum()) / m
        if lev.any():
            z_sign = float(np.sign(np.median(np.sign(mean[lev, jz]))))
    rate = float("nan")
    if om_mean is not None:
        with np.errstate(invalid="ignore"):
            rate = float(np.quantile(np.sqrt(np.sum(om_mean[still] ** 2, axis=1)), 0.25))
    out = np.zeros((0, 2), np.int64)
    if segments:
        edges = np.diff(np.concatenate(([0], still.astype(np.int8), [0])))
        a = np.flatnonzero(edges == 1)
        b = np.flatnonzero(edges == -1)
        long_ = (b - a) * w * dt >= min_duration_s if dt > 0 else (b - a) >= 2
        out = np.stack([a[long_] * w, np.minimum(b[long_] * w, n)], axis=1).astype(np.int64)
    return Stationary(out, w, level, magnitude, frac, z_sign, rate, checked)


class StationaryStream:
    """:func:`find_stationary` with ``strided=True`` over samples given chunk by chunk.

    Keeps the statistics of the windows looked at (at most ``max_windows``) and buffers the
    first :data:`_DT_STEPS` samples until it knows the window; memory does not grow with
    the record. :meth:`result` equals ``find_stationary`` of all the samples at once.

    Parameters
    ----------
    k : int
        Axes of ``f``.
    axes, window_s, rel_std, max_windows
        As for :func:`find_stationary` (``max_windows`` None: every window, and segments).
    omega : bool
        Whether rates are given.
    """

    def __init__(self, k: int, *, axes=AXES, omega: bool = False, window_s: float = 1.0,
                 rel_std: float = 0.02, max_windows: int | None = None):
        self.k = k
        self.axes = tuple(axes)
        self.has_omega = omega
        self.window_s = window_s
        self.rel_std = rel_std
        self.max_windows = max_windows
        self.n = 0
        self.w = None
        self.dt = 0.0
        self._buf: list = []          # (time, f, omega) until the window is known
        self._buf_n = 0
        self._tail = None             # samples of an unfinished window
        self.stride = 1
        self.n_win = 0
        self._index: list = []        # window indices kept, and their statistics
        self._mean: list = []
        self._std: list = []
        self._om: list = []

    def push(self, time, f, omega=None) -> None:
        """The next samples: times [s] ``(m,)``, ``f`` ``(m, k)``, rates ``(m, 3)``."""
        f = np.asarray(f, np.float64)
        f = f[:, None] if f.ndim == 1 else f
        if not f.shape[0]:
            return
        self.n += f.shape[0]
        if self.w is None:
            self._buf.append((np.asarray(time, np.float64), f, omega))
            self._buf_n += f.shape[0]
            if self._buf_n < _DT_STEPS + 1:
                return
            self._start()
            return
        self._windows(f, omega)

    def _start(self) -> None:
        t = np.concatenate([b[0] for b in self._buf])
        self.dt = _step(t[: _DT_STEPS + 1])
        self.w = _window(self.dt, self.window_s)
        f = np.concatenate([b[1] for b in self._buf])
        om = None if not self.has_omega else np.concatenate([b[2] for b in self._buf])
        self._buf = []
        self._windows(f, om)

    def _windows(self, f, om) -> None:
        w = self.w
        if self._tail is not None:
            f = np.concatenate([self._tail[0], f])
            om = None if om is None else np.concatenate([self._tail[1], om])
        m = f.shape[0] // w
        i0 = self.n_win
        if m:
            idx = np.arange(i0, i0 + m)
            pick = np.flatnonzero(idx % self.stride == 0)
            if pick.size:
                blocks = f[: m * w].reshape(m, w, self.k)[pick]
                ob = None if om is None else om[: m * w].reshape(m, w, 3)[pick]
                mean, std, om_mean = _window_stats(blocks, ob)
                self._index.append(idx[pick])
                self._mean.append(mean)
                self._std.append(std)
                if om_mean is not None:
                    self._om.append(om_mean)
            self.n_win += m
            self._thin()
        rest = f.shape[0] - m * w
        self._tail = (f[m * w:].copy(), None if om is None else om[m * w:].copy()) if rest \
            else None

    def _thin(self) -> None:
        """Double the stride while more than ``max_windows`` windows would be kept."""
        if self.max_windows is None:
            return
        grew = False
        while -(-self.n_win // self.stride) > self.max_windows:
            self.stride *= 2
            grew = True
        if grew and self._index:
            idx = np.concatenate(self._index)
            keep = idx % self.stride == 0
            self._index = [idx[keep]]
            self._mean = [np.concatenate(self._mean)[keep]]
            self._std = [np.concatenate(self._std)[keep]]
            if self._om:
                self._om = [np.concatenate(self._om)[keep]]

    def result(self, *, min_duration_s: float = 2.0) -> Stationary:
        """The :class:`Stationary` of all the samples pushed."""
        if self.w is None:
            if self.n < 4:
                return _empty(self.k)
            self._start()
        if self.n < 4 or self.n_win < 1:
            return _empty(self.k)
        if not self._index:
            mean = np.zeros((0, self.k))
            std = np.zeros(0)
        else:
            mean, std = np.concatenate(self._mean), np.concatenate(self._std)
        om = np.concatenate(self._om) if self._om else (np.zeros((0, 3)) if self.has_omega
                                                        else None)
        every = self.max_windows is None or self.n_win <= self.max_windows
        return _stationary(mean, std, om, w=self.w, n=self.n, dt=self.dt, axes=self.axes,
                           rel_std=self.rel_std, min_duration_s=min_duration_s,
                           checked=mean.shape[0], segments=every)


def rest_warnings(values: np.ndarray, dt: float, columns, kind: str = "accel") -> list[str]:
    """Warnings for the channels of a record that was meant to be at rest but moves.

    A sensor at rest shows noise around a steady (or slowly drifting) level. The test is
    made per channel and needs no gravity (the thesis's records have none): the record is
    cut into windows of 0.2 s (shorter than wave, vehicle and body motions), a straight line
    through the window means is removed (a slowly drifting bias is not motion), and the
    spread of what is left is compared with the spread white noise of the measured
    within-window scatter would give (``std / sqrt(w)``). At rest the ratio is near 1 (1-2
    on the 2.8 h ADIS16405 record, 0.7 on the flume's still water); moving records give
    tens (the thesis's oscillation 48, the flume's waves 47). A channel is reported when
    the ratio exceeds 5 and the spread exceeds 1e-3 m/s^2 (accelerometers) or 1e-4 rad/s
    (gyros).

    Parameters
    ----------
    values : (n, c) ndarray
        Samples [m/s^2 or rad/s].
    dt : float
        Sample interval [s].
    columns : sequence of c str
        Channel names as the user's file spells them, for the message.
    kind : {"accel", "gyro"}

    Returns
    -------
    list of str
        One warning naming the moving channels, or none.
    """
    x = np.asarray(values, dtype=np.float64)
    x = x[:, None] if x.ndim == 1 else x
    st = RestStream(x.shape[1], dt)
    st.push(x)
    return st.warnings(columns, kind)


class RestStream:
    """:func:`rest_warnings` over samples given chunk by chunk.

    Keeps the mean and the standard deviation of every 0.2 s window (two numbers per
    channel and window: 2.4 bytes per sample of 3 channels at 100 Hz) and the samples of an
    unfinished window; :meth:`warnings` equals ``rest_warnings`` of all the samples. With
    ``spill`` the window statistics go to an anonymous temporary file
    (:class:`inscomp._spill.TempRows`) instead of memory, so that memory does not grow with
    the record; the warnings are the same, bit for bit: :meth:`warnings` reads the
    statistics in windows of :data:`_STATS_ROWS` rows either way (sums in the windows' order,
    the median by an exact selection, :func:`_median`).

    Parameters
    ----------
    c : int
        Channels.
    dt : float
        Sample interval [s].
    spill : bool or None
        Keep the window statistics in a temporary file (True), in memory (False), or in
        memory up to :data:`_SPILL_WINDOWS` windows and in a temporary file beyond, where one
        can be made (None: a short record makes no file, a long one does not grow memory).
    folder : str or Path, optional
        Where (default the system's temporary folder, ``TMPDIR``).
    """

    def __init__(self, c: int, dt: float, *, spill: bool | None = False, folder=None):
        self.c = c
        self.w = max(4, int(round(_REST_WINDOW_S / dt)))
        self._stats: list = []                  # (k, 2c): means, then standard deviations
        self._file = None
        self._auto = spill is None
        self._folder = folder
        if spill:
            from inscomp._spill import TempRows

            self._file = TempRows(2 * c, folder)
        self.m = 0
        self._tail = np.zeros((0, c))

    def push(self, x: np.ndarray) -> None:
        """The next samples ``(m, c)``."""
        x = np.asarray(x, dtype=np.float64)
        x = x[:, None] if x.ndim == 1 else x
        if self._tail.shape[0]:
            x = np.concatenate([self._tail, x])
        m = x.shape[0] // self.w
        if m:
            blocks = x[: m * self.w].reshape(m, self.w, self.c)
            stats = np.concatenate([blocks.mean(axis=1), blocks.std(axis=1)], axis=1)
            if self._file is not None:
                self._file.append(stats)
            else:
                self._stats.append(stats)
            self.m += m
            if self._auto and self._file is None and self.m > _SPILL_WINDOWS:
                self._to_file()
        self._tail = x[m * self.w:].copy()

    def _to_file(self) -> None:
        """The statistics so far to a temporary file, and the next ones after them (kept in
        memory where no file can be made: the warnings are the same either way)."""
        from inscomp._spill import TempRows

        self._auto = False
        f = None
        try:
            f = TempRows(2 * self.c, self._folder)
            for stats in self._stats:
                f.append(stats)
        except OSError:
            if f is not None:
                f.close()
            return
        self._file, self._stats = f, []

    def close(self) -> None:
        """Remove the temporary file, if any (idempotent)."""
        if self._file is not None:
            self._file.close()
            self._file = None

    def warnings(self, columns, kind: str = "accel") -> list[str]:
        """The warning of :func:`rest_warnings`, or none (the temporary file, if any, is
        removed)."""
        try:
            spread, ratio = self._spread_ratio()
        finally:
            self.close()
        if spread is None:
            return []
        moving = (ratio > _REST_RATIO) & (spread > _REST_FLOOR[kind])
        if not moving.any():
            return []
        unit = "m/s^2" if kind == "accel" else "rad/s"
        what = ", ".join(f"{columns[j]} ({spread[j]:.2g} {unit}, {ratio[j]:.0f}x noise)"
                         for j in np.flatnonzero(moving))
        return [f"the record does not look at rest: its 0.2 s means wander more than noise in "
                f"{what}; a stationary record is needed here (choose a still part with --segment)"]

    def _spread_ratio(self):
        """Per channel the spread of the window means about their straight line and its ratio
        to white noise's (None, None under 8 windows)."""
        m, c = self.m, self.c
        if m < 8:
            return None, None
        if self._file is not None:
            from inscomp._spill import release_rows

            stats = self._file.map()
        else:
            stats = np.concatenate(self._stats) if len(self._stats) != 1 else self._stats[0]
            self._stats = [stats]

            def release_rows(a, lo, hi):
                return None

        def windows():
            for lo in range(0, m, _STATS_ROWS):
                hi = min(m, lo + _STATS_ROWS)
                yield lo, hi, stats[lo:hi, :c]
                release_rows(stats, lo, hi)

        half = 0.5 * (m - 1)
        total = np.zeros(c)
        for _, _, means in windows():
            total = total + means.sum(axis=0)
        mu = total / m
        # the slope of the window means against the window's index (centred)
        ic, ii = np.zeros(c), 0.0
        for lo, hi, means in windows():
            i = np.arange(lo, hi) - half
            ic = ic + (i[:, None] * (means - mu)).sum(axis=0)
            ii = ii + float(np.sum(i * i))
        slope = ic / ii
        r_sum = np.zeros(c)
        for lo, hi, means in windows():
            i = np.arange(lo, hi) - half
            r_sum = r_sum + ((means - mu) - i[:, None] * slope).sum(axis=0)
        r_mean = r_sum / m
        sq = np.zeros(c)
        for lo, hi, means in windows():
            i = np.arange(lo, hi) - half
            sq = sq + ((((means - mu) - i[:, None] * slope) - r_mean) ** 2).sum(axis=0)
        spread = np.sqrt(sq / m)
        noise = np.array([_median(stats, c + j, m, release_rows) for j in range(c)]) \
            / np.sqrt(self.w)
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = np.where(noise > 0, spread / noise, np.inf)
        return spread, ratio


#: Rows of window statistics read at a time by :meth:`RestStream.warnings`.
_STATS_ROWS = 1 << 16
#: Windows whose statistics ``RestStream(spill=None)`` keeps in memory before it moves them
#: to a temporary file (14.6 h of 0.2 s windows: 12.6 MB for 3 channels).
_SPILL_WINDOWS = 1 << 18


def _median(a, col: int, m: int, release_rows) -> float:
    """``np.median`` of column ``col`` of the first ``m`` rows of ``a`` (not NaN), read in
    windows of :data:`_STATS_ROWS` rows (:func:`inscomp._spill.column_median`)."""
    from inscomp._spill import column_median

    return column_median(a, col, m, rows=_STATS_ROWS, release=release_rows)
