"""NMEA 0183 and u-blox UBX readers, on logs written with pynmeagps / pyubx2
(``inscomp_testing.gnss_logs``).

NMEA writes latitude and longitude in minutes with 5 decimals (pynmeagps), i.e. to
1e-5 / 60 deg = 2.9e-9 rad (2 cm): that is the tolerance on positions.
"""

import gzip

import numpy as np
import pytest

from inscomp.errors import InputError
from inscomp.io import read_nmea, read_nmea_log, read_ubx, read_ubx_log
from inscomp.timescales import GPS_UNIX_OFFSET_S
from inscomp_testing.gnss_logs import LEAP, nmea_epoch, nmea_log, pvt, ubx_file, utc

pynmeagps = pytest.importorskip("pynmeagps")
pyubx2 = pytest.importorskip("pyubx2")

RAD_TOL = 3e-9       # rad, the 5-decimal minutes of NMEA


def test_nmea_epochs_positions_quality_and_sigmas(tmp_path):
    log = read_nmea_log(nmea_log(tmp_path))
    rec = log.record
    assert rec.m == 10
    t0 = utc(2025, 8, 28, 17, 30, 39.25) + LEAP
    np.testing.assert_allclose(rec.time - t0, np.arange(10), atol=1e-6)      # s, GPST
    np.testing.assert_allclose(rec.lat, np.deg2rad(40.0966916 + 1e-6 * np.arange(10)), atol=RAD_TOL)
    np.testing.assert_allclose(rec.lon, np.deg2rad(-105.1471665), atol=RAD_TOL)
    np.testing.assert_allclose(rec.height, 1620.0 - 18.5, atol=1e-9)          # ellipsoidal, m
    np.testing.assert_array_equal(rec.quality, 1)                             # RTK fixed
    np.testing.assert_allclose(rec.sd_pos, [[0.015, 0.012, 0.03]] * 10, rtol=1e-12)
    np.testing.assert_allclose(log.speed_m_s, 1852.0 / 3600.0, rtol=1e-12)   # 1 knot
    np.testing.assert_allclose(log.course_rad, np.pi / 2, rtol=1e-12)
    assert rec.v_n is None and log.notes == []
    np.testing.assert_array_equal(rec.lines, 2 + 3 * np.arange(10))           # the GGA lines


def test_nmea_gz_and_vtg_without_rmc_needs_a_date(tmp_path):
    p = nmea_log(tmp_path, n=3, rmc=False, vtg=True, name="a.nmea")
    with pytest.raises(InputError, match=r"expected an RMC sentence .* or date='YYYY-MM-DD'"):
        read_nmea(p)
    gz = tmp_path / "a.nmea.gz"
    gz.write_bytes(gzip.compress(p.read_bytes()))
    log = read_nmea_log(gz, date="2025-08-28")
    assert log.record.time[0] == pytest.approx(utc(2025, 8, 28, 17, 30, 39.25) + LEAP, abs=1e-6)
    np.testing.assert_allclose(log.speed_m_s, 1.0, rtol=1e-12)               # 3.6 km/h
    np.testing.assert_allclose(log.course_rad, np.pi / 4, rtol=1e-12)


def test_nmea_crosses_midnight(tmp_path):
    lines = []
    for k, tod in enumerate([86398.0, 86399.0, 0.0, 1.0]):
        lines += nmea_epoch(tod, 40.0, -105.0, rmc=k == 0, gst=False)
    p = tmp_path / "m.nmea"
    p.write_bytes(b"".join(lines))
    rec = read_nmea(p)
    np.testing.assert_allclose(np.diff(rec.time), 1.0, atol=1e-9)


@pytest.mark.parametrize("q,expected", [(1, 5), (2, 4), (4, 1), (5, 2)])
def test_gga_quality_to_rtklib_q(tmp_path, q, expected):
    rec = read_nmea(nmea_log(tmp_path, n=2, q=q))
    np.testing.assert_array_equal(rec.quality, expected)


def test_epochs_without_a_fix_are_dropped_and_counted(tmp_path):
    lines = nmea_epoch(3600.0, 40.0, -105.0, q=0) + nmea_epoch(3601.0, 40.0, -105.0) + \
        nmea_epoch(3602.0, 40.0, -105.0, q=6)                                   # dead reckoning
    p = tmp_path / "f.nmea"
    p.write_bytes(b"".join(lines))
    log = read_nmea_log(p)
    assert log.record.m == 1 and log.notes == ["dropped 2 GGA sentence(s) without a GNSS fix"]
    p.write_bytes(b"".join(nmea_epoch(3600.0, 40.0, -105.0, q=0)))
    with pytest.raises(InputError, match=r"expected GGA sentences with a fix, got none "
                                         r"\(1 without"):
        read_nmea(p)


def test_bad_checksum_names_the_line_or_is_skipped(tmp_path):
    p = nmea_log(tmp_path, n=4)
    lines = p.read_bytes().splitlines(keepends=True)
    lines[4] = lines[4].replace(b"*", b"0*", 1)                 # line 5: a GGA, now corrupt
    p.write_bytes(b"".join(lines))
    with pytest.raises(InputError, match=r"line 5: expected a valid GGA sentence, got .*checksum"):
        read_nmea(p)
    log = read_nmea_log(p, on_error="skip")
    assert log.record.m == 3 and log.skipped_lines == [5]
    assert log.notes == ["skipped 1 malformed line(s) (lines 5)"]


def test_non_nmea_line_and_missing_checksum(tmp_path):
    p = nmea_log(tmp_path, n=2)
    p.write_bytes(p.read_bytes() + b"garbage here\r\n")
    with pytest.raises(InputError, match=r"line 8: expected an NMEA sentence starting with '\$', "
                                         r"got 'garbage here'"):
        read_nmea(p)
    p.write_bytes(b"$GPGGA,173039.25,4005.80150,N,10508.83000,W,4,12,0.8,1620.0,M,-18.5,M,,\r\n")
    with pytest.raises(InputError, match=r"line 1: expected a GGA sentence ending in '\*'"):
        read_nmea(p)


def test_nmea_time_going_backwards_is_an_error(tmp_path):
    lines = nmea_epoch(3601.0, 40.0, -105.0) + nmea_epoch(3600.0, 40.0, -105.0)
    p = tmp_path / "b.nmea"
    p.write_bytes(b"".join(lines))
    with pytest.raises(InputError, match=r"column 'time': expected strictly increasing GNSS time.* "
                                         r"at line 4"):
        read_nmea(p)


def test_empty_and_missing_nmea(tmp_path):
    (tmp_path / "e.nmea").write_bytes(b"")
    with pytest.raises(InputError, match="expected NMEA sentences"):
        read_nmea(tmp_path / "e.nmea")
    with pytest.raises(InputError, match="no such file"):
        read_nmea(tmp_path / "nope.nmea")


# ---- UBX -------------------------------------------------------------------------------------

def test_ubx_nav_pvt_epochs(tmp_path):
    nmea = b"$GNGGA,162942.25,4005.80150,N,10508.83000,W,4,12,0.8,1620.0,M,-18.5,M,,*6B\r\n"
    p = ubx_file(tmp_path, [pvt(0), nmea, b"\x00\x01junk", pvt(1), pvt(2)])
    log = read_ubx_log(p)
    rec = log.record
    t0 = GPS_UNIX_OFFSET_S + 2381 * 604800.0 + 405000.25
    np.testing.assert_allclose(rec.time - t0, [0.0, 0.25, 0.5], atol=1e-9)       # s
    assert rec.time[0] == pytest.approx(utc(2025, 8, 28, 16, 29, 42.25) + LEAP, abs=1e-6)
    np.testing.assert_allclose(rec.lat, np.deg2rad(40.0966916 + 1e-7 * np.arange(3)), atol=1e-12)
    np.testing.assert_allclose(rec.height, 1601.435, atol=1e-9)                   # m
    np.testing.assert_allclose(rec.v_n, [[0.5, -0.2, -0.027]] * 3, atol=1e-12)    # m/s NED
    np.testing.assert_allclose(rec.sd_pos, [[0.014 / np.sqrt(2), 0.014 / np.sqrt(2), 0.012]] * 3,
                               rtol=1e-12)
    np.testing.assert_allclose(rec.sd_vel, 0.049, rtol=1e-12)
    np.testing.assert_array_equal(rec.quality, 1)
    assert log.messages == 3 and log.notes == []


@pytest.mark.parametrize("kw,q", [(dict(carr=1), 2), (dict(carr=0, diff=1), 4), (dict(carr=0), 5)])
def test_ubx_quality(tmp_path, kw, q):
    np.testing.assert_array_equal(read_ubx(ubx_file(tmp_path, [pvt(0, **kw)])).quality, q)


def test_ubx_messages_without_a_fix_or_a_date(tmp_path):
    p = ubx_file(tmp_path, [pvt(0, ok=0), pvt(1), pvt(2, fix=1), pvt(3, valid=0)])
    log = read_ubx_log(p)
    assert log.record.m == 1
    assert log.notes == ["dropped 2 NAV-PVT message(s) without a valid GNSS fix",
                         "dropped 1 NAV-PVT message(s) without a valid UTC date"]
    t = read_ubx(ubx_file(tmp_path, [pvt(0, valid=0)], "w.ubx"), gps_week=2381).time[0]
    assert t == pytest.approx(GPS_UNIX_OFFSET_S + 2381 * 604800.0 + 405000.25, abs=1e-9)


def test_ubx_week_rollover_between_utc_date_and_itow(tmp_path):
    # 0.5 s after the week starts (GPST) it is still the previous UTC day
    from pyubx2 import GET, UBXMessage

    msg = UBXMessage("NAV", "NAV-PVT", GET, iTOW=500, year=2025, month=8, day=30, hour=23,
                     min=59, second=42, nano=500_000_000, validDate=1, validTime=1, fixType=3,
                     gnssFixOk=1, lon=10.0, lat=50.0, height=100000, hAcc=10, vAcc=10,
                     sAcc=10).serialize()
    t = read_ubx(ubx_file(tmp_path, [msg])).time[0]
    assert t == pytest.approx(GPS_UNIX_OFFSET_S + 2382 * 604800.0 + 0.5, abs=1e-9)


def test_corrupt_and_truncated_ubx(tmp_path):
    bad = bytearray(pvt(1))
    bad[30] ^= 0xFF
    p = ubx_file(tmp_path, [pvt(0), bytes(bad), pvt(2)])
    with pytest.raises(InputError, match=r"message 2 \(at or after byte 100\): expected a valid "
                                         r"UBX message, got .*checksum"):
        read_ubx(p)
    log = read_ubx_log(p, on_error="skip")
    assert log.record.m == 2 and log.skipped == [100]
    cut = ubx_file(tmp_path, [pvt(0), pvt(1)[:50]], "cut.ubx")
    with pytest.raises(InputError, match=r"message 2 .*expected a valid UBX message"):
        read_ubx(cut)
    assert read_ubx_log(cut, on_error="skip").record.m == 1


def test_ubx_without_messages(tmp_path):
    with pytest.raises(InputError, match="expected UBX messages, got an empty file"):
        read_ubx(ubx_file(tmp_path, [b""]))
    with pytest.raises(InputError, match="expected UBX messages, got none"):
        read_ubx(ubx_file(tmp_path, [b"$GPGGA,no ubx here\r\n"], "n.ubx"))


def test_read_gnss_recognises_nmea_and_ubx(tmp_path):
    """navigate's GNSS reader dispatches on the content, whatever the file is called."""
    from inscomp.io import read_gnss

    nmea = nmea_log(tmp_path, n=6, name="receiver.log")
    assert read_gnss(nmea).time.size == read_nmea(nmea).time.size == 6
    ubx = ubx_file(tmp_path, [pvt(k) for k in range(5)], name="receiver.bin")
    assert read_gnss(ubx).time.size == 5
    with pytest.raises(InputError, match="Expected a GNSS format in"):
        read_gnss(ubx, fmt="sbf")
