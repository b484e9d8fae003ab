"""Time scales: GPS time and UTC, and the one leap-second table of inscomp.

inscomp's GNSS times are *GPS seconds*: seconds since 1970-01-01 counted in the GPST scale
(no leap seconds), the convention of RTKLIB's ``.tag`` files, so that IMU logs time-tagged
by RTKLIB and GNSS solutions share one time base (see :class:`inscomp.records.GnssRecord`).
Readers of logs in UTC (NMEA, the UTC date of u-blox messages, RTKLIB ``.pos`` files
written in UTC) add the leap seconds with :func:`utc_to_gpst`; GPS week and time of week
become GPS seconds with :func:`gps_week_to_time`.
"""

from __future__ import annotations

import numpy as np

from inscomp.errors import InputError

__all__ = ["GPS_UNIX_OFFSET_S", "LEAP_SECONDS", "gps_week_to_time", "utc_to_gpst"]

#: Seconds from 1970-01-01 to the GPS epoch 1980-01-06 (both in the GPST scale).
GPS_UNIX_OFFSET_S = 315964800.0
#: GPS - UTC [s] from the given UTC date on (the table starts in 2006).
LEAP_SECONDS = (("2006-01-01", 14), ("2009-01-01", 15), ("2012-07-01", 16),
                ("2015-07-01", 17), ("2017-01-01", 18))


def gps_week_to_time(week, tow):
    """GPS week and time of week to inscomp's GPS seconds since 1970 (no leap seconds).

    Parameters
    ----------
    week : int or (m,) array_like
        GPS week number (continuous, not modulo 1024).
    tow : float or (m,) array_like
        Time of week [s].

    Returns
    -------
    float or (m,) ndarray
        [s].
    """
    return GPS_UNIX_OFFSET_S + 604800.0 * np.asarray(week, float) + np.asarray(tow, float)


def utc_to_gpst(t_utc_s, source: str = "<time>") -> np.ndarray:
    """UTC seconds since 1970 (Unix count) to inscomp's GPS seconds in the same count.

    Adds the leap seconds in force at each time (:data:`LEAP_SECONDS`).

    Parameters
    ----------
    t_utc_s : (m,) array_like
        [s] UTC, from 2006 on.
    source : str
        Where the times come from, for messages.

    Returns
    -------
    (m,) ndarray
        [s].

    Raises
    ------
    InputError
        Before 2006 (the leap-second table starts there).
    """
    t_utc = np.asarray(t_utc_s, np.float64)
    dates = np.array([np.datetime64(d, "s").astype(np.int64) for d, _ in LEAP_SECONDS], float)
    if t_utc.min() < dates[0]:
        raise InputError(f"{source}: UTC time stamps before 2006 are not supported; write the "
                         f"solution in GPST")
    leaps = np.array([s for _, s in LEAP_SECONDS], float)
    return t_utc + leaps[np.searchsorted(dates, t_utc, side="right") - 1]
