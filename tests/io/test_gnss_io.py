"""GNSS and raw-IMU readers: RTKLIB .pos (llh, ECEF, week/tow, UTC), plain CSV with a
mapping, raw IMU CSV + .tag (truncated and repeated lines), and their errors."""

import struct

import numpy as np
import pytest

from inscomp.errors import InputError
from inscomp.io import read_gnss, read_gnss_csv, read_raw_imu, read_rtklib_pos, read_tag
from inscomp.nav import earth
from inscomp.timescales import gps_week_to_time

_HEAD = ("%  GPST                  latitude(deg) longitude(deg)  height(m)   Q  ns   sdn(m)   "
         "sde(m)   sdu(m)  sdne(m)  sdeu(m)  sdun(m) age(s)  ratio    vn(m/s)    ve(m/s)    "
         "vu(m/s)      sdvn     sdve     sdvu    sdvne    sdveu    sdvun\n")
_ROW = ("2025/08/28 17:30:{s} 40.0966916 -105.1471665 1601.4350 {q} 25 0.0099 0.0098 0.0100 "
        "0.0000 0.0000 0.0000 0.00 0.0 0.10 -0.20 0.30 0.0495 0.0495 0.0495 0.0 0.0 0.0\n")


def _pos(tmp_path, rows, head=_HEAD, name="g.pos"):
    p = tmp_path / name
    p.write_text("% program   : RTKLIB\n" + head + "".join(rows))
    return p


def test_rtklib_llh_with_velocities(tmp_path):
    p = _pos(tmp_path, [_ROW.format(s="39.749", q=1), _ROW.format(s="39.999", q=2)])
    g = read_rtklib_pos(p)
    assert g.m == 2 and list(g.quality) == [1, 2]
    t0 = (np.datetime64("2025-08-28T17:30:39.749") - np.datetime64("1970-01-01")) / \
        np.timedelta64(1, "s")
    assert abs(g.time[0] - t0) < 1e-6  # s, GPST counted from 1970 without leap seconds
    assert abs(g.time[1] - g.time[0] - 0.25) < 1e-6  # s
    assert abs(np.rad2deg(g.lat[0]) - 40.0966916) < 1e-12  # deg
    assert np.allclose(g.v_n[0], [0.10, -0.20, -0.30])  # RTKLIB's up turned into down
    assert np.allclose(g.sd_pos[0], [0.0099, 0.0098, 0.0100])  # m
    assert list(g.lines) == [3, 4]
    assert read_gnss(p).m == 2  # format detected from the suffix


def test_rtklib_ecef_week_tow(tmp_path):
    lat, lon, h = np.deg2rad(35.0), np.deg2rad(139.0), 40.0
    r = earth.geodetic2ecef(lat, lon, h)
    v_n = np.array([1.0, 2.0, -0.5])
    v_e = earth.C_en(lat, lon) @ v_n
    head = ("%  GPST          x-ecef(m)      y-ecef(m)      z-ecef(m)   Q  ns   sdx(m)   sdy(m)   "
            "sdz(m)  sdxy(m)  sdyz(m)  sdzx(m) age(s)  ratio  vx(m/s) vy(m/s) vz(m/s) sdvx sdvy "
            "sdvz sdvxy sdvyz sdvzx\n")
    row = (f"2300 345600.000 {r[0]:.4f} {r[1]:.4f} {r[2]:.4f} 1 20 0.5 0.5 0.5 0 0 0 0 0 "
           f"{v_e[0]:.6f} {v_e[1]:.6f} {v_e[2]:.6f} 0.1 0.1 0.1 0 0 0\n")
    g = read_rtklib_pos(_pos(tmp_path, [row], head))
    assert abs(g.time[0] - gps_week_to_time(2300, 345600.0)) < 1e-6  # s
    assert abs(g.lat[0] - lat) < 1e-9 and abs(g.height[0] - h) < 1e-3  # rad, m
    assert np.allclose(g.v_n[0], v_n, atol=1e-5)  # m/s
    assert np.allclose(g.sd_pos[0], 0.5, atol=1e-9)  # an isotropic sd rotates to itself


def test_rtklib_utc_is_moved_to_gpst(tmp_path):
    head = _HEAD.replace("GPST", "UTC ")
    g = read_rtklib_pos(_pos(tmp_path, [_ROW.format(s="39.749", q=1)], head))
    ref = read_rtklib_pos(_pos(tmp_path, [_ROW.format(s="39.749", q=1)], name="h.pos"))
    assert abs(g.time[0] - ref.time[0] - 18.0) < 1e-6  # s: GPS - UTC in 2025


def test_rtklib_errors_name_the_line(tmp_path):
    rows = [_ROW.format(s="39.749", q=1), _ROW.format(s="39.999", q=1)[:-30] + "\n"]
    with pytest.raises(InputError, match="line 4: expected 24 fields, got"):
        read_rtklib_pos(_pos(tmp_path, rows))
    rows = [_ROW.format(s="39.749", q=1), _ROW.format(s="39.999", q=1).replace("1601.4350", "x")]
    with pytest.raises(InputError, match="column 'height': expected a number, got 'x' at line 4"):
        read_rtklib_pos(_pos(tmp_path, rows))
    rows = [_ROW.format(s="39.749", q=1), _ROW.format(s="39.749", q=1)]
    with pytest.raises(InputError, match="duplicate time stamp at line 4"):
        read_rtklib_pos(_pos(tmp_path, rows))
    with pytest.raises(InputError, match="header line naming the columns"):
        read_rtklib_pos(_pos(tmp_path, [_ROW.format(s="39.749", q=1)], head=""))
    enu = "%  GPST  e-baseline(m)  n-baseline(m)  u-baseline(m)  Q  ns\n"
    with pytest.raises(InputError, match="ENU baseline"):
        read_rtklib_pos(_pos(tmp_path, [_ROW.format(s="39.749", q=1)], head=enu))
    with pytest.raises(InputError, match="no such file"):
        read_rtklib_pos(tmp_path / "absent.pos")


def test_gnss_csv_with_mapping_and_units(tmp_path):
    p = tmp_path / "g.csv"
    p.write_text("t_ms,la,lo,alt,sd_n,sd_e,sd_d\n1000,0.5,1.0,10,0.1,0.1,0.2\n"
                 "2000,0.50001,1.0,11,0.1,0.1,0.2\n")
    g = read_gnss_csv(p, columns={"time": "t_ms", "lat_deg": "la", "lon_deg": "lo",
                                  "height_m": "alt"}, time_unit="ms", angle_unit="rad")
    assert np.allclose(g.time, [1.0, 2.0]) and abs(g.lat[0] - 0.5) < 1e-15
    assert g.v_n is None and g.sd_pos.shape == (2, 3)
    assert g.lines[0] == 2  # file line of the first epoch
    with pytest.raises(InputError, match="expected GNSS column 'time' \\(for time\\)"):
        read_gnss_csv(p)
    q = tmp_path / "v.csv"
    q.write_text("time,lat_deg,lon_deg,height_m,vn,ve\n0,1,2,3,0,0\n")
    with pytest.raises(InputError, match="expected all of"):
        read_gnss_csv(q)
    r = tmp_path / "lat.csv"
    r.write_text("time,lat_deg,lon_deg,height_m\n0,1,2,3\n1,95,2,3\n")
    with pytest.raises(InputError, match="latitude in \\[-90, 90\\] deg, got 95 deg at line 3"):
        read_gnss_csv(r)


def _tag_bytes(start_s, frac, ticks):
    head = b"TIMETAG RTKLIB EX".ljust(60, b"\0")
    body = struct.pack("<I", 0) + struct.pack("<I", start_s) + struct.pack("<d", frac)
    recs = b"".join(struct.pack("<II", t, 100 * i) for i, t in enumerate(ticks))
    return head + body + recs


def test_raw_imu_with_tag_truncated_and_repeated_lines(tmp_path):
    lines = ["0.007,1.011,0.038,-0.160,0.160,1000",  # truncated first line (6 fields)
             "0.01,-0.02,1.01,0.1,0.2,0.3,1000",
             "0.01,-0.02,1.01,0.1,0.2,0.3,1006",  # repeat of the previous sample
             "0.02,-0.02,1.00,0.1,0.2,0.3,1012",
             "0.03,-0.01,1.00,0.0,0.2,0.3,1020",
             "0.03,-0.01,1.00,0.0,"]  # truncated last line
    p = tmp_path / "imu.csv"
    p.write_text("\n".join(lines))
    (tmp_path / "imu.csv.tag").write_bytes(_tag_bytes(1756402240, 0.5, [5, 10, 40]))
    raw = read_raw_imu(p)
    assert raw.dropped_lines == (1, 6)
    assert raw.repeated_lines == 1
    rec = raw.record
    assert rec.n == 3
    # counter mapped linearly onto the tag span: 20 ms of counter over 40 ms of tag
    assert np.allclose(rec.time - 1756402240.5, [0.0, 0.024, 0.040], atol=1e-9)  # s
    assert np.allclose(rec.f_b[0], np.array([0.01, -0.02, 1.01]) * 9.80665)  # m/s^2
    assert np.allclose(rec.omega_ib_b[0], np.deg2rad([0.1, 0.2, 0.3]))  # rad/s
    tag = read_tag(tmp_path / "imu.csv.tag")
    assert tag.duration_s == 0.04 and tag.header.startswith("TIMETAG")
    kept = read_raw_imu(p, drop_repeats=False)
    assert kept.record.n == 4 and kept.repeated_lines == 0


def test_raw_imu_errors(tmp_path):
    p = tmp_path / "imu.csv"
    p.write_text("0.01,-0.02,1.01,0.1,0.2,0.3,1000\n0.01,-0.02,x,0.1,0.2,0.3,1006\n")
    with pytest.raises(InputError, match="field 'az': expected a number, got 'x' at line 2"):
        read_raw_imu(p, tag=False)
    p.write_text("0.01,-0.02,1.01,0.1,0.2,0.3,1000\n0.02,-0.02,1.01,0.1,0.2,0.3,990\n")
    with pytest.raises(InputError, match="increasing counter"):
        read_raw_imu(p, tag=False)
    bad = tmp_path / "bad.tag"
    bad.write_bytes(b"NOT A TAG".ljust(84, b"\0"))
    with pytest.raises(InputError, match="RTKLIB time-tag header"):
        read_tag(bad)
