"""RTKLIB files: solutions (``.pos``), and raw IMU logs with their ``.tag`` time tag.

Solutions
    :func:`read_rtklib_pos` reads an RTKLIB ``.pos`` file into a
    :class:`~inscomp.records.GnssRecord`, converting at the edge (degrees to radians,
    RTKLIB's *up* velocity to *down*, ECEF solutions to geodetic and NED) and checking what
    it reads: malformed lines, non-numbers, NaN, latitudes out of range, time that is not
    strictly increasing and non-positive standard deviations raise
    :class:`~inscomp.errors.InputError` naming the column and the file line. Times in UTC
    are moved onto GPS time (:func:`inscomp.timescales.utc_to_gpst`).

Raw IMU logs
    :func:`read_raw_imu` reads the headerless IMU CSV of RTKLIB's data sets and its time tag.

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
from inscomp.frames import C_en
from inscomp.io._files import open_text, read_bytes, reading
from inscomp.records import GnssRecord, ImuRecord
from inscomp.timescales import gps_week_to_time, utc_to_gpst
from inscomp.units import ACCEL_UNITS, GYRO_UNITS

__all__ = ["TimeTag", "RawImu", "read_tag", "read_raw_imu", "read_rtklib_pos", "RAW_FIELDS"]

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
    with reading(path, "an RTKLIB time-tag file"):
        return _read_tag(Path(path))


def _read_tag(path: Path) -> TimeTag:
    data = read_bytes(path)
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
    if accel_unit not in ("g", "m/s2"):
        raise InputError(f"Expected accel_unit 'g' or 'm/s2', got {shown(accel_unit)}")
    if gyro_unit not in GYRO_UNITS:
        raise InputError(f"Expected gyro_unit in {sorted(GYRO_UNITS)}, got {shown(gyro_unit)}")
    with reading(path, "a raw IMU log"):
        return _read_raw_imu(Path(path), str(path), tag, accel_unit, gyro_unit, drop_repeats)


def _read_raw_imu(path: Path, source, tag, accel_unit, gyro_unit, drop_repeats) -> RawImu:
    rows, lines, dropped = [], [], []
    with open_text(path) as fh:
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


def read_rtklib_pos(path) -> GnssRecord:
    """Read an RTKLIB solution file (``.pos``).

    Supported: time as ``YYYY/MM/DD HH:MM:SS.sss`` or GPS ``week tow``, in GPST or UTC (as
    the header says); positions as latitude/longitude/height in decimal degrees or in
    d m s, or as ECEF x/y/z (standard deviations and velocities are then rotated to NED).
    Lines starting with ``%`` are comments; the last comment line naming the columns
    decides the layout. Velocities (``vn ve vu``, RTKLIB's up) are turned into NED.

    Parameters
    ----------
    path : str or Path
        The ``.pos`` file.

    Returns
    -------
    GnssRecord
        With ``quality`` (Q), ``sd_pos`` from ``sdn sde sdu``, and ``v_n`` and ``sd_vel``
        when the file holds velocities.

    Raises
    ------
    InputError
        Missing or empty file, an unsupported layout (ENU baselines), a malformed line
        (wrong number of fields, text where numbers belong), or invalid values, naming the
        file, the column and the line.
    """
    with reading(path, "an RTKLIB .pos solution"):
        return _read_rtklib_pos(Path(path), str(path))


def _read_rtklib_pos(path: Path, name: str) -> GnssRecord:
    with open_text(path) as fh:
        text = fh.read().splitlines()
    header = None
    rows, lines = [], []
    for lineno, line in enumerate(text, start=1):
        s = line.strip()
        if not s:
            continue
        if s.startswith("%"):
            low = s.lower()
            if "latitude" in low or "x-ecef" in low or "e-baseline" in low:
                header = low
            continue
        rows.append(s.split())
        lines.append(lineno)
    if header is None:
        raise InputError("expected an RTKLIB header line naming the columns "
                         "('%  GPST  latitude(deg) ...'), got none")
    if not rows:
        raise InputError("expected solution lines after the header, got none")
    if "e-baseline" in header:
        raise InputError("expected a geodetic or ECEF solution, got an ENU baseline "
                         "(set RTKLIB's output to lat/lon/height)")
    utc = " utc " in f" {header} " or header.split()[1:2] == ["utc"]
    ecef = "x-ecef" in header
    dms = "latitude(d'\")" in header or "latitude(d" in header and "(deg)" not in header
    ntime = 2
    npos = 9 if dms else 3
    tail = len(rows[0]) - ntime - npos
    if tail not in (10, 19):
        raise InputError(f"line {lines[0]}: expected {ntime + npos + 10} or "
                         f"{ntime + npos + 19} fields, got {len(rows[0])}", row=lines[0])
    nf = len(rows[0])
    for r, ln in zip(rows, lines, strict=True):
        if len(r) != nf:
            raise InputError(f"line {ln}: expected {nf} fields, got {len(r)}", row=ln)
    lines = np.asarray(lines)
    tok = np.array(rows, dtype=object)
    # time
    if "/" in tok[0, 0]:
        iso = np.char.add(np.char.add(np.char.replace(tok[:, 0].astype(str), "/", "-"), "T"),
                          tok[:, 1].astype(str))
        try:
            t64 = iso.astype("datetime64[ns]")
        except ValueError:
            bad = next(i for i, v in enumerate(iso) if not _is_datetime(v))
            raise InputError(f"line {lines[bad]}: expected a date and time "
                             f"'YYYY/MM/DD HH:MM:SS.sss', got "
                             f"{shown(f'{tok[bad, 0]} {tok[bad, 1]}')}",
                             column="time", row=int(lines[bad])) from None
        time = t64.astype(np.int64) * 1e-9
    else:
        wk = _numbers(tok[:, 0], path, lines, "week")
        tow = _numbers(tok[:, 1], path, lines, "tow")
        time = gps_week_to_time(wk, tow)
        utc = False  # week/tow is GPS time by definition
    if utc:
        time = utc_to_gpst(time, name)
    j = ntime
    if dms:
        def sexa(a, b, c, name):
            d = _numbers(tok[:, a], path, lines, name)
            mm = _numbers(tok[:, b], path, lines, name)
            ss = _numbers(tok[:, c], path, lines, name)
            sign = np.where(np.char.startswith(tok[:, a].astype(str), "-"), -1.0, 1.0)
            return sign * (np.abs(d) + mm / 60.0 + ss / 3600.0)
        lat = np.deg2rad(sexa(2, 3, 4, "latitude"))
        lon = np.deg2rad(sexa(5, 6, 7, "longitude"))
        height = _numbers(tok[:, 8], path, lines, "height")
        j = ntime + 9
        p3 = None
    else:
        p3 = np.stack([_numbers(tok[:, j + i], path, lines, n)
                       for i, n in enumerate(("x-ecef", "y-ecef", "z-ecef") if ecef else
                                             ("latitude", "longitude", "height"))], axis=1)
        j = ntime + 3
    names = ["Q", "ns", "sd1", "sd2", "sd3", "sd12", "sd23", "sd31", "age", "ratio",
             "v1", "v2", "v3", "sdv1", "sdv2", "sdv3", "sdv12", "sdv23", "sdv31"][:tail]
    num = np.stack([_numbers(tok[:, j + i], path, lines, n) for i, n in enumerate(names)],
                   axis=1)
    quality = num[:, 0].astype(np.int64)
    sd = num[:, 2:5]
    vel = num[:, 10:13] if tail == 19 else None
    sdv = num[:, 13:16] if tail == 19 else None
    if ecef:
        lat, lon, height = _ecef_to_geodetic(p3)
        C_ne = np.swapaxes(C_en(lat, lon), -1, -2)
        cov = _cov_from_rtklib(num[:, 2:8])
        cov_n = C_ne @ cov @ np.swapaxes(C_ne, -1, -2)
        sd = np.sqrt(np.maximum(np.einsum("kii->ki", cov_n), 0.0))
        if vel is not None:
            vel = np.einsum("kij,kj->ki", C_ne, vel)
            covv = C_ne @ _cov_from_rtklib(num[:, 13:19]) @ np.swapaxes(C_ne, -1, -2)
            sdv = np.sqrt(np.maximum(np.einsum("kii->ki", covv), 0.0))
    elif not dms:
        lat, lon, height = np.deg2rad(p3[:, 0]), np.deg2rad(p3[:, 1]), p3[:, 2]
    if vel is not None and not ecef:
        vel = vel * np.array([1.0, 1.0, -1.0])  # RTKLIB: north, east, UP
    # RTKLIB writes 0 for unknown standard deviations: treat as missing
    sd = np.where(sd > 0, sd, np.nan)
    if sdv is not None:
        sdv = np.where(sdv > 0, sdv, np.nan)
    return GnssRecord(time=time, lat=lat, lon=lon, height=height, v_n=vel, sd_pos=sd,
                      sd_vel=sdv, quality=quality, lines=lines, source=name)


def _is_datetime(v) -> bool:
    try:
        np.datetime64(v)
        return True
    except ValueError:
        return False


def _cov_from_rtklib(s6: np.ndarray) -> np.ndarray:
    """RTKLIB's ``sdx sdy sdz sdxy sdyz sdzx`` (signed square roots) to (m, 3, 3)."""
    def sq(v):
        return np.sign(v) * v * v
    c = np.empty((s6.shape[0], 3, 3))
    c[:, 0, 0], c[:, 1, 1], c[:, 2, 2] = s6[:, 0] ** 2, s6[:, 1] ** 2, s6[:, 2] ** 2
    c[:, 0, 1] = c[:, 1, 0] = sq(s6[:, 3])
    c[:, 1, 2] = c[:, 2, 1] = sq(s6[:, 4])
    c[:, 2, 0] = c[:, 0, 2] = sq(s6[:, 5])
    return c


def _numbers(tokens, path, lines, column) -> np.ndarray:
    try:
        return tokens.astype(np.float64)
    except ValueError:
        for i, v in enumerate(tokens):
            try:
                float(v)
            except ValueError:
                raise InputError(f"column '{column}': expected a number, got {shown(v)} at "
                                 f"line {lines[i]}", column=column, row=int(lines[i])) from None
        raise




def _ecef_to_geodetic(r_e: np.ndarray):
    """(m, 3) ECEF positions [m] to latitude, longitude [rad] and ellipsoidal height [m]
    on WGS84 (pymap3d; NaN in, NaN out)."""
    import pymap3d

    with np.errstate(invalid="ignore"):
        lat, lon, h = pymap3d.ecef2geodetic(r_e[..., 0], r_e[..., 1], r_e[..., 2],
                                            pymap3d.Ellipsoid.from_name("wgs84"), deg=False)
    bad = ~np.all(np.isfinite(r_e), axis=-1)
    return tuple(np.where(bad, np.nan, np.asarray(v, float)) for v in (lat, lon, h))


