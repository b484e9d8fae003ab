"""ROS 1 and ROS 2 bags (sensor_msgs/Imu, sensor_msgs/NavSatFix), written with rosbags
(``inscomp_testing.bags``)."""

import numpy as np
import pytest

from inscomp.errors import InputError
from inscomp.io import bag_topics, read_bag_imu, read_bag_navsatfix
from inscomp.validate import validate_record
from inscomp_testing.bags import T0, G, write_bag

rosbags = pytest.importorskip("rosbags")


@pytest.fixture(params=["ros1", "sqlite3", "mcap"])
def bag(request, tmp_path):
    name = "test.bag" if request.param == "ros1" else "bag2"
    return write_bag(tmp_path / name, request.param)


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
    p = write_bag(tmp_path / "two.bag", "ros1", n=20, extra_imu_topic=True)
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
