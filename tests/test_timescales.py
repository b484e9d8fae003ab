"""``timescales``: GPS weeks and seconds, and UTC to GPST with the leap seconds in force."""

import datetime as dt

import numpy as np
import pytest

from inscomp.errors import InputError
from inscomp.timescales import GPS_UNIX_OFFSET_S, gps_week_to_time, utc_to_gpst


def _unix(*ymd_hms):
    return dt.datetime(*ymd_hms, tzinfo=dt.UTC).timestamp()


def test_the_gps_epoch_and_weeks():
    assert GPS_UNIX_OFFSET_S == _unix(1980, 1, 6)
    # week 2381, 405000.25 s: Thursday 2025-08-28 16:30:00.25 in the GPS count
    assert gps_week_to_time(2381, 405000.25) == _unix(2025, 8, 28, 16, 30) + 0.25
    np.testing.assert_array_equal(gps_week_to_time([0, 1], [0.0, 0.5]),
                                  GPS_UNIX_OFFSET_S + np.array([0.0, 604800.5]))


def test_utc_to_gpst_adds_the_leap_seconds_in_force():
    t = np.array([_unix(2006, 1, 1), _unix(2016, 12, 31, 23, 59, 59), _unix(2017, 1, 1),
                  _unix(2025, 8, 28)])
    np.testing.assert_array_equal(utc_to_gpst(t) - t, [14.0, 17.0, 18.0, 18.0])   # s


def test_before_the_table_is_refused_naming_the_source():
    with pytest.raises(InputError, match=r"log\.pos: UTC time stamps before 2006"):
        utc_to_gpst([_unix(2005, 12, 31)], source="log.pos")
