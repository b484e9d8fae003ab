"""NMEA 0183 and u-blox UBX logs written with pynmeagps / pyubx2 (import them lazily: a test
that needs them calls ``pytest.importorskip`` first).

The epochs are on 2025-08-28 near 40.1 N, 105.1 W (NMEA) and in GPS week 2381 (UBX).
"""

from __future__ import annotations

import datetime as dt

LEAP = 18.0          # GPS - UTC in 2025 [s]


def utc(y, mo, d, h, mi, s):
    """UTC seconds since 1970 of a date and time of day (``s`` may have a fraction)."""
    return dt.datetime(y, mo, d, h, mi, 0, tzinfo=dt.UTC).timestamp() + s


def nmea_epoch(tod_s, lat, lon, *, q=4, alt=1620.0, sep=-18.5, date="2025-08-28", rmc=True,
               gst=True, vtg=False, talker="GN"):
    """The sentences of one epoch (GGA, then RMC, VTG, GST as asked), as bytes."""
    from pynmeagps import NMEAMessage

    h, rem = divmod(tod_s, 3600)
    m, s = divmod(rem, 60)
    t = f"{int(h):02d}:{int(m):02d}:{s:05.2f}"
    out = [NMEAMessage(talker, "GGA", 0, time=t, lat=lat, NS="N", lon=lon, EW="W", quality=q,
                       numSV=12, HDOP=0.8, alt=alt, altUnit="M", sep=sep, sepUnit="M").serialize()]
    if rmc:
        out.append(NMEAMessage(talker, "RMC", 0, time=t, status="A", lat=lat, NS="N", lon=lon,
                               EW="W", spd=1.0, cog=90.0, date=date, posMode="R").serialize())
    if vtg:
        out.append(NMEAMessage(talker, "VTG", 0, cogt=45.0, cogtUnit="T", cogm=40.0, cogmUnit="M",
                               sogn=2.0, sognUnit="N", sogk=3.6, sogkUnit="K",
                               posMode="A").serialize())
    if gst:
        out.append(NMEAMessage(talker, "GST", 0, time=t, rangeRms=0.01, stdMajor=0.02,
                               stdMinor=0.01, orient=10, stdLat=0.015, stdLong=0.012,
                               stdAlt=0.03).serialize())
    return out


def nmea_log(tmp_path, n=10, name="log.nmea", **kw):
    """A log of ``n`` 1 Hz epochs from 17:30:39.25 UTC (a GSV line first, which readers skip)."""
    lines = [b"$GPGSV,1,1,01,01,40,083,46*4D\r\n"]        # a type the reader ignores
    for k in range(n):
        lines += nmea_epoch(17 * 3600 + 30 * 60 + 39.25 + k, 40.0966916 + 1e-6 * k,
                            -105.1471665, **kw)
    p = tmp_path / name
    p.write_bytes(b"".join(lines))
    return p


def pvt(k, *, carr=2, diff=0, fix=3, ok=1, valid=1, itow0=405_000_250):
    """NAV-PVT message ``k`` of a 4 Hz series (100 bytes), as bytes."""
    from pyubx2 import GET, UBXMessage

    # iTOW 405000.25 s of GPS week 2381 is 2025-08-28 16:30:00.25 GPST = 16:29:42.25 UTC
    sec = 42 + k // 4
    nano = 250_000_000 * (1 + k % 4) % 1_000_000_000
    return UBXMessage("NAV", "NAV-PVT", GET, iTOW=itow0 + 250 * k, year=2025, month=8, day=28,
                      hour=16, min=29, second=sec, validDate=valid, validTime=valid, nano=nano,
                      fixType=fix, gnssFixOk=ok, diffSoln=diff, carrSoln=carr, numSV=25,
                      lon=-105.1471665, lat=40.0966916 + 1e-7 * k, height=1601435, hMSL=1620000,
                      hAcc=14, vAcc=12, velN=500, velE=-200, velD=-27, gSpeed=538, headMot=12.5,
                      sAcc=49, pDOP=1.2).serialize()


def ubx_file(tmp_path, msgs, name="log.ubx"):
    """A file of the messages (bytes) one after the other."""
    p = tmp_path / name
    p.write_bytes(b"".join(msgs))
    return p
