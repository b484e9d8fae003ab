"""The one format detector, and the readers that dispatch on it.

:func:`detect_format` names the format of a file in one vocabulary, :data:`FORMATS`:

``"table"``
    CSV/TSV/any delimited text (plain or ``.gz``) or Parquet: IMU samples
    (:func:`inscomp.io.read_imu`) or GNSS epochs (:func:`inscomp.io.read_gnss_csv`).
``"rtklib"``
    A raw IMU log time-tagged by RTKLIB (:func:`inscomp.io.read_raw_imu`): an RTKLIB
    ``NAME.tag`` file lies beside it, or its first line is the 7 numbers
    ``ax, ay, az, gx, gy, gz, t_ms`` without a header. It is a headerless table too, and is
    read as one where column options are given (``inscomp inspect``, ``inscomp convert``).
``"pos"``
    An RTKLIB solution (:func:`inscomp.io.read_rtklib_pos`): ``.pos``, or text starting
    with ``%``.
``"nmea"``
    An NMEA 0183 log (:func:`inscomp.io.read_nmea`): ``.nmea``/``.nma``, or text starting
    with a sentence (``$GPGGA,...``).
``"ubx"``
    A u-blox log (:func:`inscomp.io.read_ubx`): ``.ubx``, or bytes starting with the UBX
    sync characters.
``"rosbag"``
    A ROS 1 ``.bag`` or a ROS 2 bag (a folder with ``metadata.yaml``, ``.db3``, ``.mcap``)
    (:func:`inscomp.io.read_bag_imu`, :func:`inscomp.io.read_bag_navsatfix`).

The suffix decides first (a final ``.gz`` is looked through), then an RTKLIB time tag
beside the file, then its first bytes (decompressed). :func:`read_gnss` reads GNSS epochs
and :func:`read_nav_imu` IMU samples with gyros from whichever format holds them; the
words ``"csv"`` (for ``"table"``) and, for GNSS, ``"rtklib"`` (for ``"pos"``) are accepted
as the ``inscomp navigate`` options spell them.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

from inscomp.errors import InputError, shown
from inscomp.io._files import PARQUET_SUFFIXES, open_binary, plain_name, reading
from inscomp.io.gnss_table import read_gnss_csv
from inscomp.io.imu import read_imu
from inscomp.io.nmea import read_nmea
from inscomp.io.rosbag import read_bag_imu, read_bag_navsatfix
from inscomp.io.rtklib import RAW_FIELDS, read_raw_imu, read_rtklib_pos
from inscomp.io.ubx import read_ubx
from inscomp.records import GnssRecord

__all__ = ["FORMATS", "FORMAT_NAMES", "GNSS_FORMATS", "IMU_FORMATS", "detect_format",
           "imu_column_mapping", "read_gnss", "read_nav_imu"]

#: The formats :func:`detect_format` recognises.
FORMATS = ("table", "rtklib", "pos", "nmea", "ubx", "rosbag")
#: Each format in words, for messages.
FORMAT_NAMES = {"table": "a CSV or Parquet table", "rtklib": "an RTKLIB raw IMU log",
                "pos": "an RTKLIB .pos solution", "nmea": "an NMEA 0183 log",
                "ubx": "a u-blox UBX log", "rosbag": "a ROS bag"}
#: ``fmt`` values of :func:`read_gnss` ("csv" and "rtklib": the navigate command's words).
GNSS_FORMATS = ("auto", "pos", "nmea", "ubx", "rosbag", "table", "rtklib", "csv")
#: ``fmt`` values of :func:`read_nav_imu` ("csv": the navigate command's word for "table").
IMU_FORMATS = ("auto", "table", "csv", "rtklib", "rosbag")

_WHAT = "an IMU table, a GNSS log or a ROS bag"
_BY_SUFFIX = {".bag": "rosbag", ".mcap": "rosbag", ".db3": "rosbag", ".ubx": "ubx",
              ".nmea": "nmea", ".nma": "nmea", ".pos": "pos",
              **dict.fromkeys(PARQUET_SUFFIXES, "table")}
_HEAD_BYTES = 4096
_GNSS_ALIASES = {"csv": "table", "rtklib": "pos"}
_IMU_DEFAULT = {"time": "time", "ax": "ax", "ay": "ay", "az": "az", "gx": "gx", "gy": "gy",
                "gz": "gz"}


def imu_column_mapping(columns: dict | None = None) -> dict:
    """The source column of each IMU field (``time ax ay az gx gy gz``): the field's own
    name unless ``columns`` maps it (``--imu-cols``).

    Raises
    ------
    InputError
        A key that is not an IMU field.
    """
    mapping = dict(_IMU_DEFAULT)
    for k, v in (columns or {}).items():
        if k not in _IMU_DEFAULT:
            raise InputError(f"Expected IMU column names from {list(_IMU_DEFAULT)}, got {k!r}")
        mapping[k] = v
    return mapping


def detect_format(path, *, what: str = _WHAT) -> str:
    """The format of a file, from its name, an RTKLIB tag beside it and its first bytes.

    Parameters
    ----------
    path : str or Path
        A file or a ROS 2 bag folder.
    what : str
        What the file was expected to be, for the message of an unreadable file.

    Returns
    -------
    str
        One of :data:`FORMATS` (see the module docstring for the rules).

    Raises
    ------
    InputError
        Naming the file: missing, unreadable or damaged, or a folder that is not a ROS 2 bag.
    """
    with reading(path, what):
        return _detect(Path(path))


def _detect(path: Path) -> str:
    if path.is_dir():
        if (path / "metadata.yaml").exists() or any(path.glob("*.db3")) or \
                any(path.glob("*.mcap")):
            return "rosbag"
        raise InputError("is a folder but not a ROS 2 bag (no metadata.yaml)")
    name = plain_name(path)
    for ext, fmt in _BY_SUFFIX.items():
        if name.endswith(ext):
            return fmt
    if path.with_name(path.name + ".tag").exists():
        return "rtklib"
    with open_binary(path) as fh:  # errors of a damaged file: reading()'s
        head = fh.read(_HEAD_BYTES)
    if head.startswith(b"\xb5\x62") or (b"\xb5\x62" in head[:512] and not head[:1].isascii()):
        return "ubx"
    text = head.lstrip()
    if text[:1] == b"$" and text[1:2].isalpha() and text[1:2].isupper():
        return "nmea"
    if text.startswith(b"%"):
        return "pos"
    first = head.split(b"\n", 1)[0].strip().decode("utf-8", errors="replace").split(",")
    if len(first) == len(RAW_FIELDS) and all(_is_number(p) for p in first):
        return "rtklib"
    return "table"


def _is_number(s: str) -> bool:
    try:
        float(s)
        return True
    except ValueError:
        return False


def read_gnss(path, *, fmt: str = "auto", columns: Mapping[str, str] | None = None,
              time_unit: str = "s", angle_unit: str = "deg") -> GnssRecord:
    """Read a GNSS solution in any supported format.

    Parameters
    ----------
    path : str or Path
        RTKLIB ``.pos``, NMEA 0183 log, u-blox UBX log, ROS bag, or a CSV/Parquet table.
    fmt : {"auto", "pos", "nmea", "ubx", "rosbag", "table"}
        ``"auto"``: :func:`detect_format`. ``"rtklib"`` is taken for ``"pos"`` and ``"csv"``
        for ``"table"``.
    columns, time_unit, angle_unit
        For a table, see :func:`inscomp.io.read_gnss_csv`.

    Returns
    -------
    GnssRecord

    Raises
    ------
    InputError
        Unknown format, a file that holds no GNSS epochs (a raw IMU log), or any reader
        error.
    """
    if fmt not in GNSS_FORMATS:
        raise InputError(f"Expected a GNSS format in {GNSS_FORMATS}, got {shown(fmt)}")
    fmt = _GNSS_ALIASES.get(fmt, fmt)
    if fmt == "auto":
        fmt = detect_format(path, what="a GNSS solution")
    # each reader names the file as the user gave it
    if fmt == "pos":
        return read_rtklib_pos(path)
    if fmt == "nmea":
        return read_nmea(path)
    if fmt == "ubx":
        return read_ubx(path)
    if fmt == "rosbag":
        return read_bag_navsatfix(path)
    if fmt == "rtklib":
        raise InputError(f"{path}: expected a GNSS solution, got {FORMAT_NAMES[fmt]} (IMU "
                         f"samples)", path=str(path))
    return read_gnss_csv(path, columns=columns, time_unit=time_unit, angle_unit=angle_unit)


def read_nav_imu(path, *, fmt: str = "auto", tag=None, columns=None, time_unit: str = "s",
                 accel_unit: str | None = None, gyro_unit: str | None = None,
                 keep_time_raw: bool | str = True):
    """Read an IMU log with gyros for navigation, in any format that holds one.

    Parameters
    ----------
    path : str or Path
        Plain CSV/Parquet with a header (columns ``time, ax, ay, az, gx, gy, gz`` unless
        mapped), a raw RTKLIB-tagged log (:func:`inscomp.io.read_raw_imu`) or a ROS bag
        (``sensor_msgs/Imu``, FLU converted to FRD).
    fmt : {"auto", "table", "rtklib", "rosbag"}
        ``"auto"``: :func:`detect_format`, and ``"rtklib"`` when ``tag`` is given (for any
        file but a bag). ``"csv"`` is taken for ``"table"``.
    tag : str or Path, optional
        The ``.tag`` file of a raw log.
    columns : mapping of str to str, optional
        For a table: canonical name (``time, ax, ay, az, gx, gy, gz``) -> the file's column.
    time_unit : {"s", "ms", "us", "ns"}
        For a table.
    accel_unit : {"m/s2", "g", "mg"}, optional
        Default ``m/s2`` for a table, ``g`` for raw logs.
    gyro_unit : {"rad/s", "deg/s"}, optional
        Default ``rad/s`` for a table, ``deg/s`` for raw logs.
    keep_time_raw : bool or "arrow"
        For a table: as for :func:`inscomp.io.read_imu`.

    Returns
    -------
    record : ImuRecord
        Sensor-frame samples with ``omega_ib_b``.
    notes : list of str
        What the reader did (dropped lines).
    fmt : {"table", "rtklib", "rosbag"}
        The format read, in the vocabulary of :func:`detect_format`.

    Raises
    ------
    InputError
        Unknown format or mapping, a file that holds no IMU samples (a GNSS log), or any
        reader error.
    """
    if fmt not in IMU_FORMATS:
        raise InputError(f"Expected an IMU format in {IMU_FORMATS}, got {fmt!r}")
    path = Path(path)
    if not path.exists():
        raise InputError(f"{path}: no such file")
    if fmt == "auto":
        fmt = detect_format(path, what="an IMU log")
        if tag is not None and fmt != "rosbag":
            fmt = "rtklib"
        if fmt not in IMU_FORMATS:
            raise InputError(f"{path}: expected an IMU log (a table, an RTKLIB raw IMU log or "
                             f"a ROS bag), got {FORMAT_NAMES[fmt]}", path=str(path))
    if fmt == "rosbag":
        return read_bag_imu(path), [], "rosbag"
    if fmt == "rtklib":
        raw = read_raw_imu(path, tag, accel_unit=accel_unit or "g",
                           gyro_unit=gyro_unit or "deg/s")
        notes = []
        if raw.dropped_lines:
            notes.append(f"dropped {len(raw.dropped_lines)} truncated line(s) of {path.name} "
                         f"(lines {', '.join(map(str, raw.dropped_lines[:5]))}"
                         f"{', ...' if len(raw.dropped_lines) > 5 else ''})")
        if raw.repeated_lines:
            notes.append(f"dropped {raw.repeated_lines} line(s) of {path.name} that repeated the "
                         f"previous sample (logger polling faster than the IMU's data rate)")
        if raw.tag is None:
            notes.append("no .tag file: time is the IMU counter [s], not GPS time")
        return raw.record, notes, "rtklib"
    mapping = imu_column_mapping(columns)
    rec = read_imu(path, time_col=mapping["time"],
                   accel_cols=[mapping[a] for a in ("ax", "ay", "az")],
                   accel_unit=accel_unit or "m/s2", time_unit=time_unit,
                   gyro_cols=[mapping[g] for g in ("gx", "gy", "gz")],
                   gyro_unit=gyro_unit or "rad/s", keep_time_raw=keep_time_raw)
    if rec.f_b.shape[1] != 3:
        raise InputError(f"{path}: expected 3 accelerometer axes for navigation, got "
                         f"{rec.f_b.shape[1]}")
    return rec, [], "table"
