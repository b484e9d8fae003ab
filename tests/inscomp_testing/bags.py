"""ROS 1 and ROS 2 bags of ``sensor_msgs/Imu`` (100 Hz) and ``sensor_msgs/NavSatFix`` (4 Hz),
written with rosbags (a test that needs them calls ``pytest.importorskip("rosbags")`` first).

The IMU is level and at rest in FLU: +g on z, 0.1 and 0.2 m/s^2 on x and y, rates of 0.01,
0.02 and 0.03 rad/s, plus a little "noise" ``1e-4 * (k % 7)`` on x and on the z rate.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

T0 = 1_756_402_240          # s, bag clock
G = 9.80665                 # m/s^2, the z reading of the IMU


def _stamp(T, offset_ns, ros1):
    total = T0 * 1_000_000_000 + offset_ns
    sec, ns = divmod(total, 1_000_000_000)
    hdr = T["std_msgs/msg/Header"](stamp=T["builtin_interfaces/msg/Time"](sec=sec, nanosec=ns),
                                   frame_id="imu", **(dict(seq=0) if ros1 else {}))
    return hdr, total


def _imu(T, k, ros1):
    hdr, ns = _stamp(T, 10_000_000 * k, ros1)          # 100 Hz
    v3, q = T["geometry_msgs/msg/Vector3"], T["geometry_msgs/msg/Quaternion"]
    e = 1e-4 * (k % 7)
    msg = T["sensor_msgs/msg/Imu"](
        header=hdr, orientation=q(x=0.0, y=0.0, z=0.0, w=1.0), orientation_covariance=np.zeros(9),
        angular_velocity=v3(x=0.01, y=0.02, z=0.03 + e), angular_velocity_covariance=np.zeros(9),
        linear_acceleration=v3(x=0.1 + e, y=0.2, z=G), linear_acceleration_covariance=np.zeros(9))
    return msg, ns


def _fix(T, k, ros1, status=0):
    hdr, ns = _stamp(T, 250_000_000 * k, ros1)         # 4 Hz
    cov = np.array([4e-4, 0, 0, 0, 9e-4, 0, 0, 0, 1.6e-3])     # ENU variances
    msg = T["sensor_msgs/msg/NavSatFix"](
        header=hdr, status=T["sensor_msgs/msg/NavSatStatus"](status=status, service=1),
        latitude=40.0 + 1e-6 * k, longitude=-105.0, altitude=1600.0, position_covariance=cov,
        position_covariance_type=2)
    return msg, ns


def write_bag(path: Path, kind: str, n=300, extra_imu_topic=False) -> Path:
    """A bag of ``n`` IMU messages on ``/imu/data`` and one fix per 25 of them on
    ``/gnss/fix`` (the first without a fix); ``kind`` is ``ros1``, ``sqlite3`` or ``mcap``."""
    from rosbags.rosbag1 import Writer as Writer1
    from rosbags.rosbag2 import StoragePlugin
    from rosbags.rosbag2 import Writer as Writer2
    from rosbags.typesys import Stores, get_typestore

    imu_t, fix_t = "sensor_msgs/msg/Imu", "sensor_msgs/msg/NavSatFix"
    if kind == "ros1":
        ts = get_typestore(Stores.ROS1_NOETIC)
        writer, ser = Writer1(path), ts.serialize_ros1
    else:
        ts = get_typestore(Stores.ROS2_HUMBLE)
        plugin = StoragePlugin.MCAP if kind == "mcap" else StoragePlugin.SQLITE3
        writer, ser = Writer2(path, version=9, storage_plugin=plugin), ts.serialize_cdr
    ros1 = kind == "ros1"
    with writer as w:
        ci = w.add_connection("/imu/data", imu_t, typestore=ts)
        cf = w.add_connection("/gnss/fix", fix_t, typestore=ts)
        co = w.add_connection("/imu/raw", imu_t, typestore=ts) if extra_imu_topic else None
        for k in range(n):
            msg, ns = _imu(ts.types, k, ros1)
            w.write(ci, ns, ser(msg, imu_t))
            if co is not None:
                w.write(co, ns, ser(msg, imu_t))
            if k % 25 == 0:
                msg, ns = _fix(ts.types, k // 25, ros1, status=-1 if k == 0 else 0)
                w.write(cf, ns, ser(msg, fix_t))
    return path
