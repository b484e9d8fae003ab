"""GNSS outages: the windows in which GNSS epochs are withheld from the filter.

Windows are seconds from the first IMU sample, given one by one (``START:END``) or as a
pattern (``PERIOD:LENGTH[:FIRST[:LAST]]`` or ``LENGTH every PERIOD``); the withheld epochs
stay in the result so that the solution can be scored against them
(:mod:`inscomp.nav.score`).
"""

from __future__ import annotations

import re

import numpy as np

from inscomp.errors import ConfigError

__all__ = ["parse_window", "parse_pattern", "outage_windows", "withheld_mask"]


def parse_window(text: str) -> tuple[float, float]:
    """``"START:END"`` [s] to a window; raises :class:`ConfigError` when malformed."""
    try:
        a, b = (float(v) for v in str(text).split(":"))
    except ValueError:
        raise ConfigError(f"Expected an outage START:END in seconds, got {text!r}") from None
    if not (np.isfinite(a) and np.isfinite(b) and b > a):
        raise ConfigError(f"Expected an outage START:END with END > START, got {text!r}")
    return a, b


def parse_pattern(text: str) -> tuple[float, float, float, float | None]:
    """``"PERIOD:LENGTH[:FIRST[:LAST]]"`` [s]: an outage of LENGTH at the start of every
    PERIOD, the first at FIRST (default PERIOD), none ending after LAST (default: the end;
    negative: seconds before the end). Also accepted: ``"LENGTH every PERIOD"``.

    Raises
    ------
    ConfigError
        If malformed or LENGTH is not in (0, PERIOD].
    """
    s = str(text).strip()
    m = re.fullmatch(r"([0-9.eE+-]+)\s*s?\s+every\s+([0-9.eE+-]+)\s*s?", s)
    if m:
        parts = [m.group(2), m.group(1)]
    else:
        parts = s.split(":")
    try:
        vals = [float(v) for v in parts]
    except ValueError:
        raise ConfigError(f"Expected an outage pattern PERIOD:LENGTH[:FIRST[:LAST]] or "
                          f"'LENGTH every PERIOD', got {text!r}") from None
    if not 2 <= len(vals) <= 4:
        raise ConfigError(f"Expected an outage pattern PERIOD:LENGTH[:FIRST[:LAST]], got {text!r}")
    period, length = vals[0], vals[1]
    first = vals[2] if len(vals) > 2 else period
    last = vals[3] if len(vals) > 3 else None
    if not (period > 0 and 0 < length <= period and first >= 0):
        raise ConfigError(f"Expected 0 < LENGTH <= PERIOD and FIRST >= 0 in the outage pattern, "
                          f"got {text!r}")
    return period, length, first, last


def outage_windows(windows=(), patterns=(), *, duration_s: float) -> list[tuple[float, float]]:
    """All withheld windows [s from the start], sorted and merged.

    Parameters
    ----------
    windows : sequence of (float, float) or str
        ``(start, end)`` or ``"START:END"``.
    patterns : sequence of str
        See :func:`parse_pattern`.
    duration_s : float
        Length of the record [s].

    Returns
    -------
    list of (float, float)
    """
    out = [parse_window(w) if isinstance(w, str) else (float(w[0]), float(w[1])) for w in windows]
    for (a, b), w in zip(out, windows, strict=True):
        if a < 0 or a >= duration_s:
            raise ConfigError(f"Expected --outage START:END with START within the record (0 to "
                              f"{duration_s:.6g} s from the first IMU sample), got "
                              f"{w if isinstance(w, str) else f'{a:g}:{b:g}'}")
    for p in patterns:
        period, length, first, last = parse_pattern(p)
        stop = duration_s if last is None else (duration_s + last if last < 0 else last)
        if (stop - first) / period > 100_000:
            raise ConfigError(f"Expected --outage-every {p} to give at most 100000 outages over "
                              f"the {duration_s:.6g} s of the record, got "
                              f"{(stop - first) / period:.3g}")
        t = first
        found = False
        while t + length <= stop + 1e-9:
            out.append((t, t + length))
            t += period
            found = True
        if not found:
            raise ConfigError(f"Expected --outage-every {p} to withhold at least one window "
                              f"within the record (0 to {duration_s:.6g} s from the first IMU "
                              f"sample), got none")
    out.sort()
    merged: list[tuple[float, float]] = []
    for a, b in out:
        if merged and a <= merged[-1][1]:
            merged[-1] = (merged[-1][0], max(merged[-1][1], b))
        else:
            merged.append((a, b))
    return merged


def withheld_mask(time, windows, t0: float) -> np.ndarray:
    """True for times inside any window (``t0 + start <= t < t0 + end``)."""
    time = np.asarray(time, dtype=np.float64)
    mask = np.zeros(time.shape, bool)
    for a, b in windows:
        mask |= (time >= t0 + a) & (time < t0 + b)
    return mask
