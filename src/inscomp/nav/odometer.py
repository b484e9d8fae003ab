"""Odometer, wheel-speed and speed-log records (``inscomp navigate --odometer FILE``).

A speed file is a table with the columns ``time`` [s, the IMU's time base] and
``speed_m_s`` (the forward speed of the vehicle's reference point [m/s], negative when
reversing), optionally ``sd_m_s`` (its 1-sigma) and ``source`` (a label such as ``wheel`` or
``log``; one source per file). :func:`read_odometer` reads and checks it;
:class:`Odometer` is the record the filter takes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from inscomp.errors import InputError

__all__ = ["Odometer", "read_odometer"]


@dataclass(frozen=True, eq=False)
class Odometer:
    """Forward-speed measurements.

    Parameters
    ----------
    time : (k,) ndarray
        [s], strictly increasing, on the IMU's time base.
    speed_m_s : (k,) ndarray
        Forward speed [m/s] (NaN: not used).
    sd_m_s : (k,) ndarray, optional
        1-sigma [m/s] (> 0); default: the vehicle model's.
    source : str
        What measured it (``wheel``, ``log``, ...).

    Raises
    ------
    InputError
        Shapes that disagree, time that does not increase, non-positive sd.
    """

    time: np.ndarray
    speed_m_s: np.ndarray
    sd_m_s: np.ndarray | None = None
    source: str = "odometer"

    def __post_init__(self):
        t = np.ascontiguousarray(self.time, dtype=np.float64).reshape(-1)
        s = np.ascontiguousarray(self.speed_m_s, dtype=np.float64).reshape(-1)
        if s.shape != t.shape:
            raise InputError(f"Expected speed_m_s of shape {t.shape}, got {s.shape}")
        if t.size and not np.all(np.isfinite(t)):
            i = int(np.argmin(np.isfinite(t)))
            raise InputError(f"column 'time': expected finite times, got {t[i]!r} at row {i}",
                             column="time", row=i)
        d = np.diff(t)
        if np.any(d <= 0):
            i = int(np.argmax(d <= 0)) + 1
            raise InputError(f"column 'time': expected strictly increasing odometer time, got "
                             f"{t[i]!r} after {t[i - 1]!r} at row {i}", column="time", row=i)
        bad = ~np.isfinite(s) & ~np.isnan(s)
        if bad.any():
            i = int(np.argmax(bad))
            raise InputError(f"column 'speed_m_s': expected finite speeds, got {s[i]!r} at "
                             f"row {i}", column="speed_m_s", row=i)
        object.__setattr__(self, "time", t)
        object.__setattr__(self, "speed_m_s", s)
        if self.sd_m_s is not None:
            sd = np.ascontiguousarray(self.sd_m_s, dtype=np.float64).reshape(-1)
            if sd.shape != t.shape:
                raise InputError(f"Expected sd_m_s of shape {t.shape}, got {sd.shape}")
            if np.any(~(sd > 0)):
                i = int(np.argmax(~(sd > 0)))
                raise InputError(f"column 'sd_m_s': expected a 1-sigma > 0, got {sd[i]!r} at "
                                 f"row {i}", column="sd_m_s", row=i)
            object.__setattr__(self, "sd_m_s", sd)

    @property
    def k(self) -> int:
        """Number of epochs."""
        return int(self.time.size)


def read_odometer(path) -> Odometer:
    """Read a speed file (``time, speed_m_s[, sd_m_s][, source]``, CSV or Parquet).

    Raises
    ------
    InputError
        Missing columns, bad values, or more than one ``source`` (the message names the
        file and, where one is at fault, the column and row).
    """
    from inscomp.errors import about_file
    from inscomp.io import read_table

    with about_file(path):
        df = read_table(path, text_columns=("source",))
        missing = [c for c in ("time", "speed_m_s") if c not in df.columns]
        if missing:
            raise InputError(f"{path}: expected the columns time, speed_m_s[, sd_m_s][, source],"
                             f" got {list(df.columns)} (missing {missing})")
        if len(df) == 0:
            raise InputError(f"{path}: expected odometer epochs, got none")
        source = "odometer"
        if "source" in df.columns:
            names = sorted({str(v) for v in df["source"].dropna().unique()})
            if len(names) > 1:
                raise InputError(f"{path}: column 'source': expected one speed source per file, "
                                 f"got {len(names)} ({', '.join(names[:5])}): split the file")
            if names:
                source = names[0]

        def num(col):
            try:
                return df[col].to_numpy(dtype=np.float64)
            except (TypeError, ValueError):
                raise InputError(f"{path}: column {col!r}: expected numbers") from None

        sd = num("sd_m_s") if "sd_m_s" in df.columns else None
        return Odometer(time=num("time"), speed_m_s=num("speed_m_s"), sd_m_s=sd, source=source)
