"""u-blox UBX logs (``NAV-PVT``) to a :class:`~inscomp.records.GnssRecord`.

Messages are parsed by `pyubx2 <https://github.com/semuconsulting/pyubx2>`_, one at a time;
other protocols interleaved in the log (NMEA, RTCM) and UBX messages other than
``NAV-PVT`` are passed over. Each ``NAV-PVT`` with a valid GNSS fix is one epoch:

time
    ``iTOW`` (GPS time of week, ms) in the GPS week of the message's UTC date, i.e.
    inscomp's GPS seconds since 1970 (see :mod:`inscomp.timescales`); messages without a valid
    UTC date and time need ``gps_week=``.
position
    ``lat``, ``lon`` [deg -> rad], ``height`` above the ellipsoid [mm -> m].
velocity
    ``velN``, ``velE``, ``velD`` [mm/s -> m/s], NED.
standard deviations
    ``hAcc`` is taken as the horizontal RMS error, so north and east get ``hAcc / sqrt 2``;
    down gets ``vAcc``; each velocity axis gets ``sAcc`` [mm -> m, mm/s -> m/s].
quality (RTKLIB Q)
    ``carrSoln`` 2 (fixed) -> 1, 1 (float) -> 2; ``diffSoln`` -> 4; else 5. Messages
    without ``gnssFixOK``, with ``invalidLlh``, or with a fix type other than 2D, 3D and
    GNSS + dead reckoning are dropped and counted.

Errors: a message with a bad checksum, or one cut short by the end of the log, raises
:class:`~inscomp.errors.InputError` naming the message number and its byte offset
(``on_error="skip"`` drops it and counts it).
"""

from __future__ import annotations

import datetime as _dt
import io
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from inscomp.errors import InputError, shown
from inscomp.io._files import parser_message, read_bytes, reading
from inscomp.records import GnssRecord
from inscomp.timescales import gps_week_to_time, utc_to_gpst

__all__ = ["UbxLog", "read_ubx", "read_ubx_log", "ERROR_POLICIES"]

ERROR_POLICIES = ("error", "skip")
_FIX_TYPES = (2, 3, 4)


@dataclass(frozen=True, eq=False)
class UbxLog:
    """What :func:`read_ubx_log` found.

    Attributes
    ----------
    record : GnssRecord
        The epochs with a fix.
    num_sv : (m,) ndarray of int
        Satellites used.
    pdop : (m,) ndarray
        Position dilution of precision.
    fix_type : (m,) ndarray of int
        u-blox fix type (2: 2D, 3: 3D, 4: GNSS + dead reckoning).
    messages : int
        UBX messages read (of any type).
    skipped : list of int
        Byte offsets of the messages dropped by ``on_error="skip"``.
    notes : list of str
        Epochs dropped and messages skipped, in words.
    """

    record: object
    num_sv: np.ndarray
    pdop: np.ndarray
    fix_type: np.ndarray
    messages: int
    skipped: list = field(default_factory=list)
    notes: list = field(default_factory=list)


def read_ubx_log(path, *, gps_week: int | None = None, on_error: str = "error") -> UbxLog:
    """Read the ``NAV-PVT`` solutions of a u-blox log.

    Parameters
    ----------
    path : str or Path
        Binary log (``.ubx``, optionally ``.gz``).
    gps_week : int, optional
        GPS week of messages without a valid UTC date (continuous week number).
    on_error : {"error", "skip"}
        A corrupt or truncated message: raise, or drop it and count it.

    Returns
    -------
    UbxLog

    Raises
    ------
    InputError
        Missing or empty file, a corrupt or truncated message (``on_error="error"``), no
        ``NAV-PVT`` with a fix, or time going backwards, naming the message.
    """
    try:
        import pyubx2  # noqa: F401
    except ImportError:  # pragma: no cover - depends on the environment
        raise InputError("reading UBX needs the package pyubx2: pip install pyubx2") from None

    if on_error not in ERROR_POLICIES:
        raise InputError(f"Expected on_error in {ERROR_POLICIES}, got {shown(on_error)}")
    with reading(path, "a u-blox UBX log"):
        return _read_ubx_log(Path(path), str(path), gps_week=gps_week, on_error=on_error)


def _read_ubx_log(path: Path, name: str, *, gps_week, on_error) -> UbxLog:
    from pyubx2 import ERR_RAISE, UBX_PROTOCOL, VALCKSUM, UBXReader
    from pyubx2.exceptions import UBXMessageError, UBXParseError, UBXStreamError, UBXTypeError

    if not path.exists():
        raise FileNotFoundError(name)
    data = read_bytes(path)  # a damaged file: reading() says so
    if not data:
        raise InputError("expected UBX messages, got an empty file")
    stream = io.BytesIO(data)
    reader = UBXReader(stream, protfilter=UBX_PROTOCOL, quitonerror=ERR_RAISE, validate=VALCKSUM)
    rows, skipped = [], []
    count, dropped, undated = 0, 0, 0
    while True:
        start = stream.tell()
        try:
            raw, msg = reader.read()
        except (UBXParseError, UBXStreamError, UBXMessageError, UBXTypeError, ValueError,
                TypeError, IndexError, KeyError) as exc:
            where = f"message {count + 1} (at or after byte {start})"
            if on_error == "skip":
                skipped.append(start)
                if isinstance(exc, UBXStreamError):
                    break
                continue
            raise InputError(f"{where}: expected a valid UBX message, got {parser_message(exc)} "
                             f"(on_error='skip' drops it)", row=count + 1) from None
        if raw is None:
            break
        count += 1
        if getattr(msg, "identity", "") != "NAV-PVT":
            continue
        ok = getattr(msg, "gnssFixOk", 0) == 1 and msg.fixType in _FIX_TYPES and \
            not getattr(msg, "invalidLlh", 0)
        if not ok:
            dropped += 1
            continue
        if msg.validDate and msg.validTime:
            utc = _dt.datetime(msg.year, msg.month, msg.day, msg.hour, msg.min,
                               min(msg.second, 59), tzinfo=_dt.UTC).timestamp()
            approx = float(utc_to_gpst([utc + msg.nano * 1e-9], name)[0])
            week = int((approx - gps_week_to_time(0, 0.0)) // 604800.0)
            t = float(gps_week_to_time(week, msg.iTOW * 1e-3))
            # the UTC date and iTOW may sit either side of a week boundary
            if t - approx > 302400.0:
                t -= 604800.0
            elif approx - t > 302400.0:
                t += 604800.0
        elif gps_week is not None:
            t = float(gps_week_to_time(int(gps_week), msg.iTOW * 1e-3))
        else:
            undated += 1
            continue
        q = 1 if msg.carrSoln == 2 else 2 if msg.carrSoln == 1 else 4 if msg.diffSoln else 5
        rows.append((t, msg.lat, msg.lon, msg.height * 1e-3, msg.velN * 1e-3, msg.velE * 1e-3,
                     msg.velD * 1e-3, msg.hAcc * 1e-3, msg.vAcc * 1e-3, msg.sAcc * 1e-3, q,
                     msg.numSV, msg.pDOP, msg.fixType, count))
    if count == 0 and not skipped:
        raise InputError("expected UBX messages, got none")
    if not rows:
        why = []
        if dropped:
            why.append(f"{dropped} without a fix")
        if undated:
            why.append(f"{undated} without a valid date (give gps_week=)")
        raise InputError("expected NAV-PVT messages with a fix, got none"
                         + (f" ({', '.join(why)})" if why else ""))
    a = np.array(rows, dtype=np.float64)
    sd_h = a[:, 7] / np.sqrt(2.0)
    sd_pos = np.stack([sd_h, sd_h, a[:, 8]], axis=1)
    sd_vel = np.repeat(a[:, 9:10], 3, axis=1)
    rec = GnssRecord(time=a[:, 0], lat=np.deg2rad(a[:, 1]), lon=np.deg2rad(a[:, 2]),
                     height=a[:, 3], v_n=a[:, 4:7], sd_pos=np.where(sd_pos > 0, sd_pos, np.nan),
                     sd_vel=np.where(sd_vel > 0, sd_vel, np.nan),
                     quality=a[:, 10].astype(np.int64),
                     source=name)
    notes = []
    if dropped:
        notes.append(f"dropped {dropped} NAV-PVT message(s) without a valid GNSS fix")
    if undated:
        notes.append(f"dropped {undated} NAV-PVT message(s) without a valid UTC date")
    if skipped:
        notes.append(f"skipped {len(skipped)} corrupt or truncated message(s)")
    return UbxLog(record=rec, num_sv=a[:, 11].astype(np.int64), pdop=a[:, 12],
                  fix_type=a[:, 13].astype(np.int64), messages=count, skipped=skipped,
                  notes=notes)


def read_ubx(path, *, gps_week: int | None = None, on_error: str = "error"):
    """Read a u-blox log into a :class:`~inscomp.records.GnssRecord`.

    Parameters
    ----------
    path : str or Path
        Binary log.
    gps_week : int, optional
        GPS week for messages without a valid UTC date.
    on_error : {"error", "skip"}
        Corrupt or truncated messages: raise, or drop them.

    Returns
    -------
    GnssRecord
        Positions, NED velocities, standard deviations and ``quality`` (RTKLIB Q);
        Errors about epochs name their 0-based index.

    Raises
    ------
    InputError
        See :func:`read_ubx_log`.
    """
    return read_ubx_log(path, gps_week=gps_week, on_error=on_error).record
