"""ROS 1 and ROS 2 bags: ``sensor_msgs/Imu`` and ``sensor_msgs/NavSatFix`` topics.

Read through `rosbags <https://gitlab.com/ternaris/rosbags>`_ (an optional extra:
``pip install inscomp[ros]``), which opens ROS 1 ``.bag`` files and ROS 2 bag folders
(sqlite3 or MCAP) without a ROS installation. One message at a time is deserialised.

Frames and signs
    ROS bodies are FLU (x forward, y left, z up, REP 103) and ``linear_acceleration`` is
    the specific force, so a level IMU at rest reads +9.81 m/s^2 on z. inscomp is FRD:
    with ``frame="flu"`` (the default) y and z of both the specific force and the angular
    rate are negated, which turns that reading into ``f_b = [0, 0, -g]``. ``frame="frd"``
    reads a driver that already publishes FRD as it is.
Time
    ``header.stamp`` (``time_source="header"``, the default) or the bag's receive time
    (``"bag"``), in seconds on the bag's clock (usually UTC seconds since 1970: add
    ``time_offset_s=18`` to move it onto GPS time); IMU and GNSS topics of one bag share
    that clock. Times out of order are left as they are: validation reports them.
NavSatFix
    ``latitude``, ``longitude`` [deg -> rad], ``altitude`` above the WGS 84 ellipsoid;
    ``position_covariance`` is ENU, so north, east, down standard deviations are the square
    roots of its (1, 1), (0, 0) and (2, 2) entries (none when the covariance type is
    unknown). ``status.status``: messages without a fix (-1) are dropped; fix -> Q 5, SBAS ->
    Q 3, GBAS -> Q 4.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from inscomp.errors import InputError, shown
from inscomp.io._files import parser_message, reading
from inscomp.records import GnssRecord, ImuRecord

__all__ = ["BagTopic", "bag_topics", "read_bag_imu", "read_bag_navsatfix", "IMU_TYPE",
           "NAVSATFIX_TYPE"]

IMU_TYPE = "sensor_msgs/msg/Imu"
NAVSATFIX_TYPE = "sensor_msgs/msg/NavSatFix"
_FLU_TO_FRD = np.array([1.0, -1.0, -1.0])
_STATUS_TO_Q = {0: 5, 1: 3, 2: 4}
_WHAT = "a ROS 1 bag or ROS 2 bag folder"


@dataclass(frozen=True)
class BagTopic:
    """A topic of a bag.

    Attributes
    ----------
    topic : str
        Topic name.
    msgtype : str
        Message type (``sensor_msgs/msg/Imu``).
    count : int
        Messages.
    """

    topic: str
    msgtype: str
    count: int


def _rosbags():
    try:
        from rosbags.highlevel import AnyReader
        from rosbags.typesys import Stores, get_typestore
    except ImportError:  # pragma: no cover - depends on the environment
        raise InputError("reading ROS bags needs the optional package rosbags: "
                         "pip install 'inscomp[ros]'") from None
    return AnyReader, get_typestore(Stores.ROS2_HUMBLE)


class _Bag:
    """Open a bag, turning rosbags' errors into InputError."""

    def __init__(self, path):
        self.path = Path(path)
        if not self.path.exists():
            raise InputError("no such file or bag folder")

    def __enter__(self):
        AnyReader, store = _rosbags()
        try:
            self.reader = AnyReader([self.path], default_typestore=store)
            self.reader.open()
        except Exception as exc:  # rosbags raises several types for a bad bag
            raise InputError(f"not a readable ROS 1 or ROS 2 bag ({parser_message(exc)})") from None
        return self.reader

    def __exit__(self, *exc):
        try:
            self.reader.close()
        except Exception:
            pass
        return False


def bag_topics(path) -> list[BagTopic]:
    """The topics of a bag, with their types and message counts.

    Parameters
    ----------
    path : str or Path
        ROS 1 ``.bag`` file or ROS 2 bag folder.

    Returns
    -------
    list of BagTopic

    Raises
    ------
    InputError
        If the bag cannot be opened.
    """
    with reading(path, _WHAT), _Bag(path) as reader:
        return [BagTopic(c.topic, c.msgtype, int(c.msgcount)) for c in reader.connections]


def _connections(reader, path, msgtype, topic):
    conns = [c for c in reader.connections if c.msgtype == msgtype]
    if topic is not None:
        conns = [c for c in conns if c.topic == topic]
        if not conns:
            have = sorted({c.topic for c in reader.connections if c.msgtype == msgtype})
            raise InputError(f"expected topic '{topic}' of type {msgtype}, got "
                             f"{have or 'no topic of that type'}", column=topic)
    else:
        topics = sorted({c.topic for c in conns})
        if not topics:
            raise InputError(f"expected a topic of type {msgtype}, got none (topics: "
                             f"{sorted({c.topic for c in reader.connections})})")
        if len(topics) > 1:
            raise InputError(f"expected one topic of type {msgtype}, got {topics}: "
                             f"pass topic=")
    return conns


def _messages(reader, conns, path):
    try:
        for conn, stamp, raw in reader.messages(connections=conns):
            yield conn, stamp, reader.deserialize(raw, conn.msgtype)
    except InputError:
        raise
    except Exception as exc:
        raise InputError(f"cannot read a message of {conns[0].topic} "
                         f"({parser_message(exc)})") from None


def _time_of(msg, stamp_ns, time_source):
    if time_source == "bag":
        return stamp_ns * 1e-9
    s = msg.header.stamp
    return s.sec + s.nanosec * 1e-9


def _check_options(frame, time_source, time_offset_s):
    if frame not in ("flu", "frd"):
        raise InputError(f"Expected frame 'flu' or 'frd', got {shown(frame)}")
    if time_source not in ("header", "bag"):
        raise InputError(f"Expected time_source 'header' or 'bag', got {shown(time_source)}")
    if not np.isfinite(time_offset_s):
        raise InputError(f"Expected a finite time_offset_s, got {shown(time_offset_s)}")


def read_bag_imu(path, *, topic: str | None = None, frame: str = "flu",
                 time_source: str = "header", time_offset_s: float = 0.0) -> ImuRecord:
    """Read a ``sensor_msgs/Imu`` topic into an :class:`ImuRecord`.

    Parameters
    ----------
    path : str or Path
        ROS 1 ``.bag`` file or ROS 2 bag folder.
    topic : str, optional
        Topic name; needed when the bag has several IMU topics.
    frame : {"flu", "frd"}
        Body frame of the messages (see the module docstring).
    time_source : {"header", "bag"}
        ``header.stamp`` or the bag's receive time.
    time_offset_s : float
        Added to the time [s].

    Returns
    -------
    ImuRecord
        ``f_b`` (n, 3) [m/s^2] and ``omega_ib_b`` (n, 3) [rad/s] in FRD; ``time_raw`` the
        stamps in integer nanoseconds; errors name the 0-based message index.

    Raises
    ------
    InputError
        Missing or unreadable bag, no (or an ambiguous) IMU topic, fewer than 2 messages.
    """
    _check_options(frame, time_source, time_offset_s)
    with reading(path, _WHAT):
        return _read_bag_imu(Path(path), str(path), topic, frame, time_source, time_offset_s)


def _read_bag_imu(path, source, topic, frame, time_source, time_offset_s):
    with _Bag(path) as reader:
        conns = _connections(reader, path, IMU_TYPE, topic)
        t, f, w, ns = [], [], [], []
        for _, stamp, msg in _messages(reader, conns, path):
            tt = _time_of(msg, stamp, time_source)
            t.append(tt)
            ns.append(stamp if time_source == "bag" else
                      msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec)
            a, g = msg.linear_acceleration, msg.angular_velocity
            f.append((a.x, a.y, a.z))
            w.append((g.x, g.y, g.z))
    name = conns[0].topic
    if len(t) < 2:
        raise InputError(f"topic {name}: expected at least 2 IMU messages, got {len(t)}",
                         column=name)
    sign = _FLU_TO_FRD if frame == "flu" else np.ones(3)
    f_b = np.asarray(f, np.float64) * sign
    omega = np.asarray(w, np.float64) * sign
    cols = tuple(f"{name}.linear_acceleration.{a}" for a in "xyz")
    return ImuRecord(time=np.asarray(t, np.float64) + float(time_offset_s), f_b=f_b,
                     axes=("x", "y", "z"), omega_ib_b=omega, columns=cols,
                     time_raw=np.asarray(ns, dtype=np.int64), source=f"{source}:{name}")


def read_bag_navsatfix(path, *, topic: str | None = None, time_source: str = "header",
                       time_offset_s: float = 0.0):
    """Read a ``sensor_msgs/NavSatFix`` topic into a :class:`~inscomp.records.GnssRecord`.

    Parameters
    ----------
    path : str or Path
        ROS 1 ``.bag`` file or ROS 2 bag folder.
    topic : str, optional
        Topic name; needed when the bag has several NavSatFix topics.
    time_source : {"header", "bag"}
        ``header.stamp`` or the bag's receive time.
    time_offset_s : float
        Added to the time [s] (18 moves UTC stamps onto GPS time in 2017-2025).

    Returns
    -------
    GnssRecord
        Fixes only; ``sd_pos`` from the covariance where its type is known.

    Raises
    ------
    InputError
        Missing or unreadable bag, no (or an ambiguous) topic, no fix, or invalid values
        (naming the 0-based message index).
    """
    _check_options("flu", time_source, time_offset_s)
    with reading(path, _WHAT):
        return _read_bag_navsatfix(Path(path), str(path), topic, time_source, time_offset_s)


def _read_bag_navsatfix(path, source, topic, time_source, time_offset_s):
    with _Bag(path) as reader:
        conns = _connections(reader, path, NAVSATFIX_TYPE, topic)
        rows, dropped = [], 0
        for _, stamp, msg in _messages(reader, conns, path):
            status = int(msg.status.status)
            if status < 0:
                dropped += 1
                continue
            cov = np.asarray(msg.position_covariance, np.float64)
            if int(msg.position_covariance_type) > 0 and cov.size == 9:
                sd = np.sqrt(np.clip([cov[4], cov[0], cov[8]], 0.0, None))
            else:
                sd = np.full(3, np.nan)
            rows.append((_time_of(msg, stamp, time_source), msg.latitude, msg.longitude,
                         msg.altitude, *sd, _STATUS_TO_Q.get(status, 5)))
    name = conns[0].topic
    if not rows:
        raise InputError(f"topic {name}: expected NavSatFix messages with a fix, got "
                         f"none ({dropped} without a fix)", column=name)
    a = np.asarray(rows, np.float64)
    sd = np.where(a[:, 4:7] > 0, a[:, 4:7], np.nan)
    return GnssRecord(time=a[:, 0] + float(time_offset_s), lat=np.deg2rad(a[:, 1]),
                      lon=np.deg2rad(a[:, 2]), height=a[:, 3],
                      sd_pos=None if np.all(np.isnan(sd)) else sd,
                      quality=a[:, 7].astype(np.int64), source=f"{source}:{name}")
