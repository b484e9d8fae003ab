"""NMEA 0183 logs (GGA, RMC, VTG, GST) to a :class:`~inscomp.records.GnssRecord`.

Sentences are parsed by `pynmeagps <https://github.com/semuconsulting/pynmeagps>`_, one line
at a time (NMEA logs are small), and grouped into epochs by their time of day:

GGA
    position (latitude, longitude, height above mean sea level plus the geoid separation =
    ellipsoidal height), fix quality, satellites, HDOP. An epoch needs a GGA with a fix.
RMC
    the date (the only sentence that carries it), speed over ground and course.
VTG
    speed over ground and course (when there is no RMC for the epoch).
GST
    1-sigma of latitude, longitude and altitude [m]: the position standard deviations.
    Without GST the record has no ``sd_pos`` (HDOP alone does not give metres).

Conventions at the edge: NMEA times are UTC; they become inscomp's GPS time (seconds
since 1970 in the GPST scale, see :mod:`inscomp.timescales`) by adding the leap seconds. A log
without RMC needs ``date=``. Midnight is crossed when the time of day steps back by more
than 12 h. The GGA fix quality becomes RTKLIB's Q: 4 (RTK fixed) -> 1, 5 (float) -> 2,
2 (differential) -> 4, 1 and 3 (autonomous) -> 5; epochs without a fix (0) or not from
GNSS (6 dead reckoning, 7 manual, 8 simulator) are dropped and counted. NMEA gives no
vertical velocity, so the record has no ``v_n``; speed and course are in :class:`NmeaLog`.

Errors: a line that is not a sentence, a bad checksum or a malformed field raises
:class:`~inscomp.errors.InputError` naming the line (``on_error="skip"`` drops it and
counts it instead). Sentences of other types (GSV, GSA, TXT, proprietary ``$P...``) are
ignored.
"""

from __future__ import annotations

import datetime as _dt
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from inscomp.errors import InputError, shown
from inscomp.io._files import parser_message, read_bytes, reading
from inscomp.records import GnssRecord
from inscomp.timescales import utc_to_gpst

__all__ = ["NmeaLog", "read_nmea", "read_nmea_log", "GGA_QUALITY_TO_Q", "ERROR_POLICIES"]

#: GGA fix quality -> RTKLIB Q (1 fix, 2 float, 4 DGPS, 5 single); others are dropped.
GGA_QUALITY_TO_Q = {1: 5, 2: 4, 3: 5, 4: 1, 5: 2}
#: What a reader does with a malformed sentence or message.
ERROR_POLICIES = ("error", "skip")
_USED = ("GGA", "RMC", "VTG", "GST")
_KNOT = 1852.0 / 3600.0


@dataclass(frozen=True, eq=False)
class NmeaLog:
    """What :func:`read_nmea_log` found.

    Attributes
    ----------
    record : GnssRecord
        The epochs with a fix.
    speed_m_s : (m,) ndarray
        Speed over ground [m/s] (NaN where no RMC/VTG gave it).
    course_rad : (m,) ndarray
        Course over ground from true north [rad] (NaN where unknown).
    hdop : (m,) ndarray
        Horizontal dilution of precision.
    num_sv : (m,) ndarray of int
        Satellites used.
    gga_quality : (m,) ndarray of int
        The GGA fix quality as the receiver wrote it.
    skipped_lines : list of int
        Lines dropped by ``on_error="skip"``.
    notes : list of str
        Epochs dropped and lines skipped, in words.
    """

    record: object
    speed_m_s: np.ndarray
    course_rad: np.ndarray
    hdop: np.ndarray
    num_sv: np.ndarray
    gga_quality: np.ndarray
    skipped_lines: list = field(default_factory=list)
    notes: list = field(default_factory=list)


def _tod(t) -> float | None:
    if not isinstance(t, _dt.time):
        return None
    return t.hour * 3600.0 + t.minute * 60.0 + t.second + t.microsecond * 1e-6


def _num(v) -> float:
    return float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else float("nan")


def read_nmea_log(path, *, date=None, on_error: str = "error") -> NmeaLog:
    """Read an NMEA 0183 log into GNSS epochs, with speed, course and DOP.

    Parameters
    ----------
    path : str or Path
        Text log (plain or ``.gz``), one sentence per line.
    date : str or datetime.date, optional
        UTC date (``YYYY-MM-DD``) of the first epoch, for logs without RMC sentences;
        RMC dates win when present.
    on_error : {"error", "skip"}
        A malformed line: raise, or drop it and count it.

    Returns
    -------
    NmeaLog

    Raises
    ------
    InputError
        Missing or empty file, a malformed line (``on_error="error"``), no date, no epoch
        with a fix, or epochs whose times go backwards, naming the line.
    """
    try:
        import pynmeagps  # noqa: F401
    except ImportError:  # pragma: no cover - depends on the environment
        raise InputError("reading NMEA needs the package pynmeagps: pip install pynmeagps") \
            from None

    if on_error not in ERROR_POLICIES:
        raise InputError(f"Expected on_error in {ERROR_POLICIES}, got {shown(on_error)}")
    if date is not None and not isinstance(date, _dt.date):
        try:
            date = _dt.date.fromisoformat(str(date))
        except ValueError:
            raise InputError(f"Expected date as YYYY-MM-DD, got {shown(date)}") from None
    with reading(path, "an NMEA 0183 log"):
        return _read_nmea_log(Path(path), str(path), date=date, on_error=on_error)


def _read_nmea_log(path: Path, name: str, *, date, on_error) -> NmeaLog:
    from pynmeagps import NMEAReader
    from pynmeagps.exceptions import NMEAMessageError, NMEAParseError, NMEATypeError

    if not path.exists():
        raise FileNotFoundError(name)
    raw_lines = read_bytes(path).splitlines()  # a damaged file: reading() says so
    epochs: dict = {}     # (day, tod) -> dict of fields
    order: list = []
    skipped: list[int] = []
    day, last_tod = 0, None
    dropped_nofix = 0
    seen_any = False

    def bad(lineno: int, why: str):
        if on_error == "skip":
            skipped.append(lineno)
            return
        raise InputError(f"line {lineno}: {why} (on_error='skip' drops such lines)",
                         row=lineno)

    for lineno, raw in enumerate(raw_lines, start=1):
        line = raw.strip()
        if not line:
            continue
        if not line.startswith(b"$"):
            bad(lineno, f"expected an NMEA sentence starting with '$', got {shown(line[:40])}")
            continue
        seen_any = True
        kind = line[3:6].decode("ascii", "replace") if len(line) > 6 else ""
        if line[1:2] == b"P" or kind not in _USED:
            continue
        if b"*" not in line:
            bad(lineno, f"expected a {kind} sentence ending in '*' and a checksum, got none")
            continue
        try:
            msg = NMEAReader.parse(line, validate=1)
        except (NMEAParseError, NMEAMessageError, NMEATypeError, ValueError, TypeError,
                IndexError, AttributeError) as exc:
            bad(lineno, f"expected a valid {kind} sentence, got {shown(parser_message(exc))}")
            continue
        if msg is None:
            bad(lineno, f"expected a valid {kind} sentence, got an unparsable one")
            continue
        tod = _tod(getattr(msg, "time", None))
        if tod is None:
            if kind == "VTG":   # VTG has no time: it belongs to the current epoch
                tod = last_tod
            elif kind == "GGA" and getattr(msg, "quality", 0) == 0:
                dropped_nofix += 1
                continue
            else:
                bad(lineno, f"expected a time of day in the {kind} sentence, got none")
                continue
            if tod is None:
                continue
        if last_tod is not None and tod < last_tod - 43200.0:
            day += 1
        last_tod = tod if kind != "VTG" else last_tod
        key = (day, round(tod, 3))
        ep = epochs.get(key)
        if ep is None:
            ep = epochs[key] = {"tod": tod, "day": day}
            order.append(key)
        if kind == "GGA":
            q = getattr(msg, "quality", 0)
            q = int(q) if isinstance(q, int) else 0
            lat, lon = getattr(msg, "lat", ""), getattr(msg, "lon", "")
            alt, sep = getattr(msg, "alt", ""), getattr(msg, "sep", "")
            if q not in GGA_QUALITY_TO_Q:
                dropped_nofix += 1
                continue
            if not all(isinstance(v, (int, float)) for v in (lat, lon, alt)):
                bad(lineno, "expected latitude, longitude and altitude in a GGA sentence with "
                            f"fix quality {q}, got empty or malformed fields")
                continue
            ep.update(lat=float(lat), lon=float(lon),
                      h=float(alt) + (float(sep) if isinstance(sep, (int, float)) else 0.0),
                      q=q, nsv=getattr(msg, "numSV", 0), hdop=_num(getattr(msg, "HDOP", "")),
                      line=lineno)
        elif kind == "RMC":
            d = getattr(msg, "date", None)
            if isinstance(d, _dt.date):
                ep["date"] = d
            if getattr(msg, "status", "") == "A":
                ep.setdefault("spd", _num(getattr(msg, "spd", "")) * _KNOT)
                ep.setdefault("cog", _num(getattr(msg, "cog", "")))
        elif kind == "VTG":
            ep.setdefault("spd", _num(getattr(msg, "sogk", "")) / 3.6)
            ep.setdefault("cog", _num(getattr(msg, "cogt", "")))
        elif kind == "GST":
            ep["sd"] = (_num(getattr(msg, "stdLat", "")), _num(getattr(msg, "stdLong", "")),
                        _num(getattr(msg, "stdAlt", "")))
    if not seen_any and not skipped:
        raise InputError("expected NMEA sentences ('$GPGGA,...'), got none")
    fixes = [epochs[k] for k in order if "lat" in epochs[k]]
    if not fixes:
        raise InputError("expected GGA sentences with a fix, got none"
                         + (f" ({dropped_nofix} without a fix)" if dropped_nofix else ""))
    # date of day 0: from any RMC, else the argument
    base = None
    for k in order:
        ep = epochs[k]
        if "date" in ep:
            base = ep["date"] - _dt.timedelta(days=ep["day"])
            break
    if base is None:
        base = date
    if base is None:
        raise InputError("expected an RMC sentence (the only one with a date) or "
                         "date='YYYY-MM-DD' (CLI --date), got neither", column="date")
    epoch0 = _dt.datetime(base.year, base.month, base.day, tzinfo=_dt.UTC).timestamp()
    t_utc = np.array([epoch0 + 86400.0 * e["day"] + e["tod"] for e in fixes])
    time = utc_to_gpst(t_utc, name)
    lat = np.deg2rad([e["lat"] for e in fixes])
    lon = np.deg2rad([e["lon"] for e in fixes])
    height = np.array([e["h"] for e in fixes])
    sd = None
    if any("sd" in e for e in fixes):
        sd = np.array([e.get("sd", (np.nan,) * 3) for e in fixes], np.float64)
        sd = np.where(sd > 0, sd, np.nan)
    gq = np.array([e["q"] for e in fixes], np.int64)
    quality = np.array([GGA_QUALITY_TO_Q[q] for q in gq], np.int64)
    lines = np.array([e["line"] for e in fixes], np.int64)
    rec = GnssRecord(time=time, lat=lat, lon=lon, height=height, sd_pos=sd, quality=quality,
                     lines=lines, source=name)
    notes = []
    if dropped_nofix:
        notes.append(f"dropped {dropped_nofix} GGA sentence(s) without a GNSS fix")
    if skipped:
        listed = ", ".join(map(str, skipped[:5])) + (", ..." if len(skipped) > 5 else "")
        notes.append(f"skipped {len(skipped)} malformed line(s) (lines {listed})")
    return NmeaLog(record=rec,
                   speed_m_s=np.array([e.get("spd", np.nan) for e in fixes], np.float64),
                   course_rad=np.deg2rad(np.array([e.get("cog", np.nan) for e in fixes],
                                                  np.float64)),
                   hdop=np.array([e["hdop"] for e in fixes], np.float64),
                   num_sv=np.array([e["nsv"] if isinstance(e["nsv"], int) else -1
                                    for e in fixes], np.int64),
                   gga_quality=gq, skipped_lines=skipped, notes=notes)


def read_nmea(path, *, date=None, on_error: str = "error"):
    """Read an NMEA 0183 log into a :class:`~inscomp.records.GnssRecord`.

    Parameters
    ----------
    path : str or Path
        Text log (plain or ``.gz``).
    date : str or datetime.date, optional
        UTC date of the first epoch, for logs without RMC.
    on_error : {"error", "skip"}
        Malformed lines: raise, or drop them.

    Returns
    -------
    GnssRecord
        Positions, ``quality`` (RTKLIB Q), ``sd_pos`` when the log has GST sentences.

    Raises
    ------
    InputError
        See :func:`read_nmea_log`.
    """
    return read_nmea_log(path, date=date, on_error=on_error).record
