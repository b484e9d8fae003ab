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

__all__ = ["Stationary", "find_stationary", "rest_warnings"]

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
                    max_windows: int | None = None) -> Stationary:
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

    Returns
    -------
    Stationary
    """
    f = np.asarray(f, np.float64)
    if f.ndim == 1:
        f = f[:, None]
    n, k = f.shape
    empty = Stationary(np.zeros((0, 2), np.int64), 0, np.full(k, np.nan), float("nan"), 0.0, 0.0,
                       float("nan"), 0)
    t = np.asarray(time, np.float64)
    if n < 4:
        return empty
    d = np.diff(t[: min(n, 200_001)])
    d = d[np.isfinite(d) & (d > 0)]
    dt = float(np.median(d)) if d.size else 0.0
    w = max(8, int(round(window_s / dt))) if dt > 0 else 8
    n_win = n // w
    if n_win < 1:
        return empty
    if max_windows is not None and n_win > max_windows:
        starts = np.linspace(0, n - w, max_windows).astype(np.int64)
        idx = starts[:, None] + np.arange(w)
        blocks = f[idx]
        om = omega[idx] if omega is not None else None
    else:
        starts = np.arange(n_win, dtype=np.int64) * w
        blocks = f[: n_win * w].reshape(n_win, w, k)
        om = omega[: n_win * w].reshape(n_win, w, 3) if omega is not None else None
    with np.errstate(invalid="ignore"):
        mean = blocks.mean(axis=1)
        std = np.sqrt(np.sum(blocks.var(axis=1), axis=1))
    mag = np.sqrt(np.sum(mean ** 2, axis=1))
    still = np.isfinite(mag) & (mag > 0) & (std < rel_std * mag)
    m = int(still.sum())
    if m == 0:
        return Stationary(np.zeros((0, 2), np.int64), w, np.full(k, np.nan), float("nan"), 0.0,
                          0.0, float("nan"), starts.size)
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
    if om is not None:
        with np.errstate(invalid="ignore"):
            rate = float(np.quantile(np.sqrt(np.sum(om[still].mean(axis=1) ** 2, axis=1)),
                                     0.25))
    segments = np.zeros((0, 2), np.int64)
    if max_windows is None or n_win <= max_windows:
        edges = np.diff(np.concatenate(([0], still.astype(np.int8), [0])))
        a = np.flatnonzero(edges == 1)
        b = np.flatnonzero(edges == -1)
        long_ = (b - a) * w * dt >= min_duration_s if dt > 0 else (b - a) >= 2
        segments = np.stack([a[long_] * w, np.minimum(b[long_] * w, n)], axis=1).astype(np.int64)
    return Stationary(segments, w, level, magnitude, frac, z_sign, rate, starts.size)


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
    n, c = x.shape
    w = max(4, int(round(_REST_WINDOW_S / dt)))
    m = n // w
    if m < 8:
        return []
    blocks = x[: m * w].reshape(m, w, c)
    means = blocks.mean(axis=1)
    i = np.arange(m) - 0.5 * (m - 1)
    centred = means - means.mean(axis=0)
    resid = centred - np.outer(i, (i @ centred) / (i @ i))
    spread = resid.std(axis=0)
    noise = np.median(blocks.std(axis=1), axis=0) / np.sqrt(w)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(noise > 0, spread / noise, np.inf)
    moving = (ratio > _REST_RATIO) & (spread > _REST_FLOOR[kind])
    if not moving.any():
        return []
    unit = "m/s^2" if kind == "accel" else "rad/s"
    what = ", ".join(f"{columns[j]} ({spread[j]:.2g} {unit}, {ratio[j]:.0f}x noise)"
                     for j in np.flatnonzero(moving))
    return [f"the record does not look at rest: its 0.2 s means wander more than noise in "
            f"{what}; a stationary record is needed here (choose a still part with --segment)"]
