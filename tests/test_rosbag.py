"""ROS 1 and ROS 2 bags (sensor_msgs/Imu, sensor_msgs/NavSatFix), written here with rosbags."""

from pathlib import Path

import numpy as np
import pytest

rosbags = pytest.importorskip("rosbags")

from rosbags.rosbag1 import Writer as Writer1  # noqa: E402
from rosbags.rosbag2 import StoragePlugin  # noqa: E402
from rosbags.rosbag2 import Writer as Writer2  # noqa: E402
from rosbags.typesys import Stores, get_typestore  # noqa: E402

from inscomp.errors import InputError  # noqa: E402
from inscomp.io import bag_topics, read_bag_imu, read_bag_navsatfix  # noqa: E402
from inscomp.validate import validate_record  # noqa: E402

T0 = 1_756_402_240          # s, bag clock
G = 9.80665


def _stamp(T, offset_ns, ros1):
    total = T0 * 1_000_000_000 + offset_ns
    sec, ns = divmod(total, 1_000_000_000)
    hdr = T["std_msgs/msg/Header"](stamp=T["builtin_interfaces/msg/Time"](sec=sec, nanosec=ns),
                                   frame_id="imu", **(dict(seq=0) if ros1 else {}))
    return hdr, total


def _imu(T, k, ros1):
    hdr, ns = _stamp(T, 10_000_000 * k, ros1)          # 100 Hz
    v3, q = T["geometry_msgs/msg/Vector3"], T["geometry_msgs/msg/Quaternion"]
    # FLU, level, at rest: +g on z and a small rate about each axis, plus a little "noise"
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


def _bag(path: Path, kind: str, n=300, extra_imu_topic=False):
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


@pytest.fixture(params=["ros1", "sqlite3", "mcap"])
def bag(request, tmp_path):
    name = "test.bag" if request.param == "ros1" else "bag2"
    return _bag(tmp_path / name, request.param)


def test_imu_topic_in_frd(bag):
    rec = read_bag_imu(bag)
    assert rec.n == 300
    e = 1e-4 * (np.arange(300) % 7)
    np.testing.assert_allclose(rec.f_b[:, 0], 0.1 + e, rtol=0, atol=1e-12)            # m/s^2
    np.testing.assert_allclose(rec.f_b[:, 1:], [[-0.2, -G]] * 300, rtol=0, atol=1e-12)
    np.testing.assert_allclose(rec.omega_ib_b[:, :2], [[0.01, -0.02]] * 300, atol=1e-12)
    np.testing.assert_allclose(rec.omega_ib_b[:, 2], -0.03 - e, atol=1e-12)           # rad/s
    np.testing.assert_allclose(rec.time - T0, np.arange(300) * 0.01, atol=1e-6)       # s
    assert rec.time_raw[1] == T0 * 1_000_000_000 + 10_000_000
    val = validate_record(rec)
    assert val.warnings == []                      # FRD at rest: f_z = -g, no frame warning


def test_frd_frame_reads_as_is_and_bag_time(bag):
    rec = read_bag_imu(bag, frame="frd", time_source="bag", time_offset_s=18.0)
    np.testing.assert_allclose(rec.f_b[0], [0.1, 0.2, G], atol=1e-12)
    assert rec.time[0] == pytest.approx(T0 + 18.0, abs=1e-6)
    assert any("not FRD" in w for w in validate_record(rec).warnings)


def test_navsatfix_topic(bag):
    g = read_bag_navsatfix(bag)
    assert g.m == 11                               # the first message has no fix
    np.testing.assert_allclose(np.rad2deg(g.lat), 40.0 + 1e-6 * np.arange(1, 12), atol=1e-12)
    np.testing.assert_allclose(g.sd_pos, [[0.03, 0.02, 0.04]] * 11, rtol=1e-12)    # N, E, D m
    np.testing.assert_array_equal(g.quality, 5)


def test_topics_listed(bag):
    topics = {t.topic: (t.msgtype, t.count) for t in bag_topics(bag)}
    assert topics == {"/imu/data": ("sensor_msgs/msg/Imu", 300),
                      "/gnss/fix": ("sensor_msgs/msg/NavSatFix", 12)}


def test_several_imu_topics_need_a_choice(tmp_path):
    p = _bag(tmp_path / "two.bag", "ros1", n=20, extra_imu_topic=True)
    with pytest.raises(InputError, match=r"expected one topic of type sensor_msgs/msg/Imu, got "
                                         r"\['/imu/data', '/imu/raw'\]: pass topic="):
        read_bag_imu(p)
    assert read_bag_imu(p, topic="/imu/raw").n == 20
    with pytest.raises(InputError, match=r"expected topic '/imu/nope' of type sensor_msgs/msg/Imu"):
        read_bag_imu(p, topic="/imu/nope")


def test_not_a_bag(tmp_path):
    p = tmp_path / "x.bag"
    p.write_bytes(b"this is not a bag")
    with pytest.raises(InputError, match="not a readable ROS 1 or ROS 2 bag"):
        read_bag_imu(p)
    with pytest.raises(InputError, match="no such file or bag folder"):
        read_bag_imu(tmp_path / "nope.bag")
    with pytest.raises(InputError, match="Expected frame 'flu' or 'frd'"):
        read_bag_imu(p, frame="enu")


def test_navigate_readers_take_a_bag(bag):
    """IMU and GNSS of navigate read straight from a bag (format detected)."""
    from inscomp.io import read_gnss, read_nav_imu

    rec, _, fmt = read_nav_imu(bag)
    assert fmt == "rosbag" and rec.omega_ib_b is not None
    assert read_gnss(bag).time.size == read_bag_navsatfix(bag).time.size > 0
