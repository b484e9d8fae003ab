"""Raw IMU logs time-tagged by RTKLIB: the headerless IMU CSV and its ``.tag`` file.

The logger writes one line per sample, without a header::

    ax, ay, az [g], gx, gy, gz [deg/s], t_ms

where ``t_ms`` is an integer millisecond counter of the IMU since power-up (not an absolute
time). RTKLIB's stream server writes beside it a binary ``.tag`` file (little endian):

=========  =======================================================================
bytes      content
=========  =======================================================================
0-59       ASCII header, ``"TIMETAG RTKLIB demo5"`` or ``"TIMETAG RTKLIB EX"``
60-63      uint32 tick at the start (not used)
64-67      uint32 start time, whole seconds   } GPST counted like a Unix epoch
68-75      float64 start time, fraction [s]   } (no leap seconds)
76-...     records of (uint32 ms since the start, uint32 byte offset in the log)
=========  =======================================================================

The time base follows the data set's author: the IMU counter is mapped linearly onto the
tag's span, ``t = t_start + (t_ms - t_ms[0]) / 1000 * D / ((t_ms[-1] - t_ms[0]) / 1000)``
with ``D`` the last record's milliseconds / 1000, which removes the drift of the IMU's
clock against GPS time over the log.

Truncated lines -- a logger cut in the middle of a line, typically the first and the last
-- are dropped and counted (:attr:`RawImu.dropped_lines`); any other malformed line raises.

Repeated samples: a logger that polls the IMU faster than its output data rate writes the
same sample again (all six values bit-identical to the previous line; the walk data set
polls every 6-9 ms an IMU that updates every 10 ms, and a third of its lines are such
repeats). With ``drop_repeats=True`` (default) a repeat is dropped and the sample keeps the
time of its first appearance, the closest to when it was made; they are counted in
:attr:`RawImu.repeated_lines`. Six independent noisy channels never repeat exactly while
the sensor lives, so nothing real is lost.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from inscomp.errors import InputError, shown
from inscomp.records import ImuRecord

__all__ = ["TimeTag", "RawImu", "read_tag", "read_raw_imu", "RAW_FIELDS"]

#: Fields of one raw line.
RAW_FIELDS = ("ax", "ay", "az", "gx", "gy", "gz", "t_ms")


@dataclass(frozen=True, eq=False)
class TimeTag:
    """Contents of an RTKLIB ``.tag`` file.

    Attributes
    ----------
    header : str
        The ASCII header.
    start_time : float
        Start of the log [s] (GPST seconds since 1970, no leap seconds).
    ticks_ms : (k,) ndarray of int
        Milliseconds since the start of each record.
    offsets : (k,) ndarray of int
        Byte offset in the log of each record.
    """

    header: str
    start_time: float
    ticks_ms: np.ndarray
    offsets: np.ndarray

    @property
    def duration_s(self) -> float:
        """Span of the log [s] (last record)."""
        return float(self.ticks_ms[-1]) / 1000.0 if self.ticks_ms.size else 0.0


def read_tag(path) -> TimeTag:
    """Read an RTKLIB time-tag file.

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    TimeTag

    Raises
    ------
    InputError
        Missing file, a file shorter than its 76-byte header, a header that is not
        RTKLIB's, or no records.
    """
    from inscomp.io.table import _reading

    with _reading(path, "an RTKLIB time-tag file"):
        return _read_tag(Path(path))


def _read_tag(path: Path) -> TimeTag:
    data = path.read_bytes()
    if len(data) < 76:
        raise InputError(f"expected an RTKLIB time-tag file of at least 76 bytes, got "
                         f"{len(data)}")
    header = data[:60].split(b"\0", 1)[0].decode("ascii", errors="replace")
    if not header.startswith("TIMETAG"):
        raise InputError(f"expected an RTKLIB time-tag header 'TIMETAG ...', got "
                         f"{shown(header[:20])}")
    sec = struct.unpack("<I", data[64:68])[0]
    frac = struct.unpack("<d", data[68:76])[0]
    nrec = (len(data) - 76) // 8
    if nrec < 1:
        raise InputError("expected time-tag records after the header, got none")
    rec = np.frombuffer(data[76:76 + 8 * nrec], dtype="<u4").reshape(-1, 2)
    return TimeTag(header=header, start_time=float(sec) + float(frac),
                   ticks_ms=rec[:, 0].astype(np.int64), offsets=rec[:, 1].astype(np.int64))


@dataclass(frozen=True, eq=False)
class RawImu:
    """A raw IMU log as read.

    Attributes
    ----------
    record : ImuRecord
        ``f_b`` [m/s^2] and ``omega_ib_b`` [rad/s] in the *sensor* frame (apply the
        mounting rotation before navigating), ``time`` [s] on the tag's GPST base (or the
        counter in seconds without a tag), ``time_raw`` the counter as written.
    dropped_lines : tuple of int
        File lines dropped because they were truncated.
    repeated_lines : int
        Lines dropped because they repeated the previous sample exactly.
    tag : TimeTag or None
        The time tag used.
    """

    record: ImuRecord
    dropped_lines: tuple = field(default=())
    repeated_lines: int = 0
    tag: TimeTag | None = None


def read_raw_imu(path, tag=None, *, accel_unit: str = "g", gyro_unit: str = "deg/s",
                 drop_repeats: bool = True) -> RawImu:
    """Read a headerless raw IMU CSV (``ax, ay, az, gx, gy, gz, t_ms``) and its time tag.

    Parameters
    ----------
    path : str or Path
        The IMU log.
    tag : str or Path or None or False, optional
        The ``.tag`` file; default ``path + ".tag"`` if it exists. ``False``: do not use a
        tag (time is the counter in seconds).
    accel_unit : {"g", "m/s2"}
        Unit of the acceleration fields.
    gyro_unit : {"deg/s", "rad/s"}
        Unit of the rate fields.
    drop_repeats : bool
        Drop lines whose six values repeat the previous line's (see the module docstring).

    Returns
    -------
    RawImu

    Raises
    ------
    InputError
        Missing file, a non-numeric field in a complete line, a counter that does not
        increase, or fewer than 2 complete lines.
    """
    from inscomp.units import GYRO_UNITS

    if accel_unit not in ("g", "m/s2"):
        raise InputError(f"Expected accel_unit 'g' or 'm/s2', got {shown(accel_unit)}")
    if gyro_unit not in GYRO_UNITS:
        raise InputError(f"Expected gyro_unit in {sorted(GYRO_UNITS)}, got {shown(gyro_unit)}")
    from inscomp.io.table import _reading

    with _reading(path, "a raw IMU log"):
        return _read_raw_imu(Path(path), str(path), tag, accel_unit, gyro_unit, drop_repeats)


def _read_raw_imu(path: Path, source, tag, accel_unit, gyro_unit, drop_repeats) -> RawImu:
    from inscomp.units import ACCEL_UNITS, GYRO_UNITS

    rows, lines, dropped = [], [], []
    with open(path, encoding="utf-8", errors="replace") as fh:
        for lineno, line in enumerate(fh, start=1):
            s = line.strip()
            if not s:
                continue
            parts = s.split(",")
            if len(parts) != len(RAW_FIELDS) or any(p.strip() == "" for p in parts):
                dropped.append(lineno)
                continue
            rows.append(parts)
            lines.append(lineno)
    if len(rows) < 2:
        raise InputError(f"expected at least 2 complete lines of {len(RAW_FIELDS)} "
                         f"fields ({', '.join(RAW_FIELDS)}), got {len(rows)}")
    arr = np.array(rows, dtype=object)
    vals = np.empty(arr.shape)
    for j, name in enumerate(RAW_FIELDS):
        try:
            vals[:, j] = arr[:, j].astype(np.float64)
        except ValueError:
            for i, v in enumerate(arr[:, j]):
                try:
                    float(v)
                except ValueError:
                    raise InputError(f"field '{name}': expected a number, got "
                                     f"{shown(v.strip())} "
                                     f"at line {lines[i]}", column=name, row=lines[i]) from None
    lines = np.asarray(lines)
    t_ms = vals[:, 6]
    step = np.diff(t_ms)
    if np.any(step <= 0):
        i = int(np.argmax(step <= 0)) + 1
        raise InputError(f"field 't_ms': expected an increasing counter, got "
                         f"{t_ms[i]:.0f} after {t_ms[i - 1]:.0f} at line {lines[i]}",
                         column="t_ms", row=int(lines[i]))
    if tag is None:
        cand = path.with_name(path.name + ".tag")
        tag = cand if cand.exists() else False
    tt = read_tag(tag) if tag is not False else None
    s = (t_ms - t_ms[0]) / 1000.0
    if tt is not None:
        time = tt.start_time + s * (tt.duration_s / s[-1])
    else:
        time = t_ms / 1000.0
    repeats = 0
    if drop_repeats:
        keep = np.concatenate(([True], np.any(np.diff(vals[:, 0:6], axis=0) != 0, axis=1)))
        repeats = int((~keep).sum())
        vals, time, t_ms, lines = vals[keep], time[keep], t_ms[keep], lines[keep]
        if vals.shape[0] < 2:
            raise InputError(f"expected at least 2 distinct samples, got {vals.shape[0]}")
    f_b = vals[:, 0:3] * ACCEL_UNITS[accel_unit]
    omega = vals[:, 3:6] * GYRO_UNITS[gyro_unit]
    rec = ImuRecord(time=time, f_b=f_b, omega_ib_b=omega, columns=("ax", "ay", "az"),
                    row_offset=int(lines[0]) if np.all(np.diff(lines) == 1) else 0,
                    time_raw=t_ms.astype(np.int64).astype(str).astype(object), source=source)
    return RawImu(record=rec, dropped_lines=tuple(int(x) for x in dropped), repeated_lines=repeats,
                  tag=tt)
