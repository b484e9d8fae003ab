"""GNSS solutions: the :class:`GnssRecord` and its readers (RTKLIB ``.pos``, plain CSV).

A :class:`GnssRecord` holds ``m`` epochs of an antenna's solution:

- ``time`` ``(m,)`` [s], GPS time counted as seconds since 1970-01-01 in the GPST scale
  (no leap seconds): the convention of RTKLIB's ``.tag`` files, so that IMU logs time-tagged
  by RTKLIB and ``.pos`` solutions share one time base;
- ``lat``, ``lon`` ``(m,)`` [rad], ``height`` ``(m,)`` [m] (ellipsoidal);
- optionally ``v_n`` ``(m, 3)`` [m/s] NED, ``sd_pos`` ``(m, 3)`` [m] and ``sd_vel``
  ``(m, 3)`` [m/s] 1-sigma north, east, down, ``quality`` ``(m,)`` (RTKLIB Q: 1 fix,
  2 float, 3 SBAS, 4 DGPS, 5 single, 6 PPP).

Readers convert at the edge (degrees to radians, RTKLIB's *up* velocity to *down*, ECEF
solutions to geodetic and NED) and check what they read: malformed lines, non-numbers,
NaN, latitudes out of range, time that is not strictly increasing and non-positive
standard deviations raise :class:`~inscomp.errors.InputError` naming the column and the
file line.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from inscomp.errors import InputError, shown
from inscomp.units import ANGLE_UNITS

__all__ = ["GnssRecord", "read_gnss", "read_rtklib_pos", "read_gnss_csv", "GNSS_COLUMNS",
           "GPS_UNIX_OFFSET_S", "gps_week_to_time", "QUALITY_NAMES"]

#: Seconds from 1970-01-01 to the GPS epoch 1980-01-06 (both in the GPST scale).
GPS_UNIX_OFFSET_S = 315964800.0
#: RTKLIB solution quality codes.
QUALITY_NAMES = {1: "fix", 2: "float", 3: "sbas", 4: "dgps", 5: "single", 6: "ppp"}
#: Canonical plain-CSV column names and whether each is required.
GNSS_COLUMNS = {"time": True, "lat_deg": True, "lon_deg": True, "height_m": True,
                "vn": False, "ve": False, "vd": False, "sd_n": False, "sd_e": False,
                "sd_d": False, "sd_vn": False, "sd_ve": False, "sd_vd": False, "q": False}
# GPS - UTC [s] from the given UTC date on
_LEAPS = (("2006-01-01", 14), ("2009-01-01", 15), ("2012-07-01", 16), ("2015-07-01", 17),
          ("2017-01-01", 18))


def gps_week_to_time(week, tow):
    """GPS week and time of week to inscomp's GPST seconds since 1970 (no leap seconds).

    Parameters
    ----------
    week : int or (m,) array_like
        GPS week number (continuous, not modulo 1024).
    tow : float or (m,) array_like
        Time of week [s].

    Returns
    -------
    float or (m,) ndarray
        [s].
    """
    return GPS_UNIX_OFFSET_S + 604800.0 * np.asarray(week, float) + np.asarray(tow, float)


def _optional3(x, m, name):
    if x is None:
        return None
    arr = np.ascontiguousarray(x, dtype=np.float64)
    if arr.shape != (m, 3):
        raise InputError(f"Expected {name} of shape ({m}, 3), got shape {arr.shape}")
    return arr


@dataclass(frozen=True, kw_only=True, eq=False)
class GnssRecord:
    """GNSS epochs of one antenna (see the module docstring for units and time base).

    Parameters
    ----------
    time : (m,) array_like
        [s], strictly increasing.
    lat, lon : (m,) array_like
        Geodetic latitude and longitude [rad].
    height : (m,) array_like
        Ellipsoidal height [m].
    v_n : (m, 3) array_like, optional
        NED velocity [m/s]; NaN rows: no velocity at that epoch.
    sd_pos : (m, 3) array_like, optional
        1-sigma of the position, north, east, down [m] (> 0).
    sd_vel : (m, 3) array_like, optional
        1-sigma of the velocity [m/s] (> 0).
    quality : (m,) array_like of int, optional
        Solution quality (RTKLIB Q).
    lines : (m,) array_like of int, optional
        File line of each epoch, for messages (default: 0-based indices are reported).
    source : str
        Where the epochs came from.

    Raises
    ------
    InputError
        Shapes that disagree, non-finite positions, latitude outside [-90, 90] deg, time
        not strictly increasing, or non-positive standard deviations, naming the column and
        the first bad line.
    """

    time: np.ndarray
    lat: np.ndarray
    lon: np.ndarray
    height: np.ndarray
    v_n: np.ndarray | None = None
    sd_pos: np.ndarray | None = None
    sd_vel: np.ndarray | None = None
    quality: np.ndarray | None = None
    lines: np.ndarray | None = field(default=None, repr=False)
    source: str = "<array>"

    def __post_init__(self):
        time = np.ascontiguousarray(self.time, dtype=np.float64)
        if time.ndim != 1 or time.size < 1:
            raise InputError(f"Expected GNSS time of shape (m,) with m >= 1, got shape "
                             f"{time.shape}", column="time")
        m = time.size
        arrs = {}
        for name in ("lat", "lon", "height"):
            a = np.ascontiguousarray(getattr(self, name), dtype=np.float64)
            if a.shape != (m,):
                raise InputError(f"Expected {name} of shape ({m},), got shape {a.shape}")
            arrs[name] = a
        lines = None if self.lines is None else np.asarray(self.lines, dtype=np.int64)
        if lines is not None and lines.shape != (m,):
            raise InputError(f"Expected lines of shape ({m},), got shape {lines.shape}")
        object.__setattr__(self, "lines", lines)
        for name, a in (("time", time), *arrs.items()):
            bad = ~np.isfinite(a)
            if bad.any():
                i = int(np.argmax(bad))
                raise InputError(f"{self.source}: column '{name}': expected a finite number, got "
                                 f"{a[i]} at {self.where(i)}", column=name, row=self._row(i))
        bad = np.abs(arrs["lat"]) > np.pi / 2
        if bad.any():
            i = int(np.argmax(bad))
            raise InputError(f"{self.source}: column 'lat': expected a latitude in [-90, 90] deg, "
                             f"got {np.rad2deg(arrs['lat'][i]):.9g} deg at {self.where(i)}",
                             column="lat", row=self._row(i))
        d = np.diff(time)
        if np.any(d <= 0):
            i = int(np.argmax(d <= 0)) + 1
            what = ("a duplicate time stamp" if d[i - 1] == 0
                    else f"{shown(time[i])} after {shown(time[i - 1])}")
            raise InputError(f"{self.source}: column 'time': expected strictly increasing GNSS "
                             f"time, got {what} at {self.where(i)}", column="time",
                             row=self._row(i), time=float(time[i]))
        v_n = _optional3(self.v_n, m, "v_n")
        sd_pos = _optional3(self.sd_pos, m, "sd_pos")
        sd_vel = _optional3(self.sd_vel, m, "sd_vel")
        for name, a in (("sd_pos", sd_pos), ("sd_vel", sd_vel)):
            if a is None:
                continue
            bad = ~(a > 0) & ~np.isnan(a)
            if bad.any():
                i = int(np.argmax(bad.any(axis=1)))
                raise InputError(f"{self.source}: {name}: expected standard deviations > 0, got "
                                 f"{a[i]} at {self.where(i)}", column=name, row=self._row(i))
        q = None if self.quality is None else np.asarray(self.quality, dtype=np.int64)
        if q is not None and q.shape != (m,):
            raise InputError(f"Expected quality of shape ({m},), got shape {q.shape}")
        object.__setattr__(self, "time", time)
        for name, a in arrs.items():
            object.__setattr__(self, name, a)
        object.__setattr__(self, "v_n", v_n)
        object.__setattr__(self, "sd_pos", sd_pos)
        object.__setattr__(self, "sd_vel", sd_vel)
        object.__setattr__(self, "quality", q)

    def _row(self, i: int) -> int:
        return int(self.lines[i]) if self.lines is not None else i

    def where(self, i: int) -> str:
        """Describe epoch ``i`` for a message: its file line (or index)."""
        return f"line {self.lines[i]}" if self.lines is not None else f"index {i}"

    @property
    def m(self) -> int:
        """Number of epochs."""
        return self.time.size

    def select(self, index) -> GnssRecord:
        """A new record of the epochs ``index`` (boolean mask, indices or slice)."""
        def take(a):
            return None if a is None else a[index]
        return GnssRecord(time=self.time[index], lat=self.lat[index], lon=self.lon[index],
                          height=self.height[index], v_n=take(self.v_n), sd_pos=take(self.sd_pos),
                          sd_vel=take(self.sd_vel), quality=take(self.quality),
                          lines=take(self.lines), source=self.source)


# ---------------------------------------------------------------------------------------
# RTKLIB .pos
# ---------------------------------------------------------------------------------------

def utc_to_gpst(t_utc: np.ndarray, path="<time>") -> np.ndarray:
    """UTC seconds (Unix count) to GPS seconds in the same count: adds the leap seconds
    in force at each time (table since 2006; earlier times raise InputError)."""
    dates = np.array([np.datetime64(d, "s").astype(np.int64) for d, _ in _LEAPS], float)
    if t_utc.min() < dates[0]:
        raise InputError(f"{path}: UTC time stamps before 2006 are not supported; write the "
                         f"solution in GPST")
    leaps = np.array([s for _, s in _LEAPS], float)
    return t_utc + leaps[np.searchsorted(dates, t_utc, side="right") - 1]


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
    from inscomp.io.table import _reading

    with _reading(path, "an RTKLIB .pos solution"):
        return _read_rtklib_pos(Path(path), str(path))


def _read_rtklib_pos(path: Path, name: str) -> GnssRecord:
    text = path.read_text(encoding="utf-8", errors="replace").splitlines()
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
    for r, ln in zip(rows, lines):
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
                             f"'YYYY/MM/DD HH:MM:SS.sss', got {shown(f'{tok[bad, 0]} {tok[bad, 1]}')}",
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
        from inscomp.nav import earth

        lat, lon, height = earth.ecef2geodetic(p3)
        C_ne = np.swapaxes(earth.C_en(lat, lon), -1, -2)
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


# ---------------------------------------------------------------------------------------
# Plain CSV
# ---------------------------------------------------------------------------------------

_ANGLE_UNITS = ANGLE_UNITS


def read_gnss_csv(path, *, columns: Mapping[str, str] | None = None, time_unit: str = "s",
                  angle_unit: str = "deg", time_offset_s: float = 0.0) -> GnssRecord:
    """Read a GNSS table (CSV or Parquet) with a header.

    Parameters
    ----------
    path : str or Path
        The table.
    columns : mapping of str to str, optional
        Canonical name -> the file's column, for any of :data:`GNSS_COLUMNS`: ``time,
        lat_deg, lon_deg, height_m`` (required), ``vn, ve, vd`` [m/s] (all three or none),
        ``sd_n, sd_e, sd_d`` [m], ``sd_vn, sd_ve, sd_vd`` [m/s], ``q`` (quality). Names not
        mapped are looked up under their canonical name.
    time_unit : {"s", "ms", "us", "ns"}
        Unit of the time column.
    angle_unit : {"deg", "rad"}
        Unit of the latitude and longitude columns.
    time_offset_s : float
        Added to the time column [s] (e.g. to move a GPS time of week onto the IMU's base).

    Returns
    -------
    GnssRecord

    Raises
    ------
    InputError
        Unknown canonical names or units, missing required columns, partial velocity or
        standard-deviation triples, or bad values (naming the column and the line).
    """
    from inscomp.units import TIME_UNITS

    mapping = dict(columns or {})
    unknown = [k for k in mapping if k not in GNSS_COLUMNS]
    if unknown:
        raise InputError(f"Expected GNSS column names from {list(GNSS_COLUMNS)}, got {unknown}")
    if time_unit not in TIME_UNITS:
        raise InputError(f"Expected time_unit in {sorted(TIME_UNITS)}, got {shown(time_unit)}")
    if angle_unit not in _ANGLE_UNITS:
        raise InputError(f"Expected angle_unit in {sorted(_ANGLE_UNITS)}, got {shown(angle_unit)}")
    from inscomp.io.table import _reading

    with _reading(path, "a GNSS table"):
        return _read_gnss_csv(Path(path), str(path), mapping, time_unit, angle_unit,
                              time_offset_s)


def _read_gnss_csv(path: Path, name: str, mapping, time_unit, angle_unit, time_offset_s):
    from inscomp.io.table import _read_table
    from inscomp.units import TIME_UNITS

    tab = _read_table(path)
    df = tab.df
    available = list(df.columns)
    names = {k: mapping.get(k, k) for k in GNSS_COLUMNS}
    for k, req in GNSS_COLUMNS.items():
        if req and names[k] not in available:
            raise InputError(f"expected GNSS column '{names[k]}' (for {k}), got columns "
                             f"{available}", column=names[k])
    present = {k for k in GNSS_COLUMNS if names[k] in available}
    for group in (("vn", "ve", "vd"), ("sd_n", "sd_e", "sd_d"), ("sd_vn", "sd_ve", "sd_vd")):
        got = [g for g in group if g in present]
        if got and len(got) != 3:
            missing = [names[g] for g in group if g not in present]
            raise InputError(f"expected all of {[names[g] for g in group]} or none, got "
                             f"{[names[g] for g in got]}", column=missing[0])
    first = tab.first_line
    lines = tab.lines if tab.lines is not None else \
        (first + np.arange(len(df)) if first else None)

    def col(k):
        return df[names[k]].to_numpy(np.float64)

    time = col("time") * TIME_UNITS[time_unit] + float(time_offset_s)
    f = _ANGLE_UNITS[angle_unit]
    v = np.stack([col(k) for k in ("vn", "ve", "vd")], axis=1) if "vn" in present else None
    sd = np.stack([col(k) for k in ("sd_n", "sd_e", "sd_d")], axis=1) if "sd_n" in present else None
    sdv = np.stack([col(k) for k in ("sd_vn", "sd_ve", "sd_vd")], axis=1) \
        if "sd_vn" in present else None
    q = col("q").astype(np.int64) if "q" in present else None
    return GnssRecord(time=time, lat=col("lat_deg") * f, lon=col("lon_deg") * f,
                      height=col("height_m"), v_n=v, sd_pos=sd, sd_vel=sdv, quality=q,
                      lines=lines, source=name)


def read_gnss(path, *, fmt: str = "auto", columns: Mapping[str, str] | None = None,
              time_unit: str = "s", angle_unit: str = "deg") -> GnssRecord:
    """Read a GNSS solution in any supported format.

    Parameters
    ----------
    path : str or Path
        RTKLIB ``.pos``, NMEA 0183 log, u-blox UBX log, ROS bag, or a CSV/Parquet table.
    fmt : {"auto", "rtklib", "nmea", "ubx", "rosbag", "csv"}
        ``"auto"``: RTKLIB for ``.pos`` files (or files starting with ``%``), NMEA for
        ``.nmea``/``.nma`` files (or starting with ``$``), UBX for ``.ubx`` files (or
        starting with the UBX sync bytes), a bag for ``.bag``/``.mcap``/``.db3`` files or a
        folder, else CSV.
    columns, time_unit, angle_unit
        For CSV, see :func:`read_gnss_csv`.

    Returns
    -------
    GnssRecord

    Raises
    ------
    InputError
        Unknown format or any reader error.
    """
    formats = ("auto", "rtklib", "nmea", "ubx", "rosbag", "csv")
    if fmt not in formats:
        raise InputError(f"Expected a GNSS format in {formats}, got {shown(fmt)}")
    if fmt == "auto":
        from inscomp.io.table import _reading

        with _reading(path, "a GNSS solution"):
            fmt = _sniff_gnss(Path(path))
    # each reader names the file as the user gave it
    if fmt == "rtklib":
        return read_rtklib_pos(path)
    if fmt == "nmea":
        from inscomp.io.nmea import read_nmea

        return read_nmea(path)
    if fmt == "ubx":
        from inscomp.io.ubx import read_ubx

        return read_ubx(path)
    if fmt == "rosbag":
        from inscomp.io.rosbag import read_bag_navsatfix

        return read_bag_navsatfix(path)
    return read_gnss_csv(path, columns=columns, time_unit=time_unit, angle_unit=angle_unit)


def _sniff_gnss(path: Path) -> str:
    suffix = path.suffix.lower()
    if path.is_dir() or suffix in (".bag", ".mcap", ".db3"):
        return "rosbag"
    by_suffix = {".pos": "rtklib", ".nmea": "nmea", ".nma": "nmea", ".ubx": "ubx"}
    if suffix in by_suffix:
        return by_suffix[suffix]
    if path.exists() and suffix not in (".parquet", ".pq", ".gz"):
        with open(path, "rb") as fh:
            head = fh.read(2)
        if head[:1] == b"%":
            return "rtklib"
        if head[:1] == b"$":
            return "nmea"
        if head == b"\xb5\x62":
            return "ubx"
    return "csv"
