"""GNSS outages: the ``--outage-every`` patterns, their windows over a record, the mask of
withheld epochs."""

import numpy as np
import pytest

from inscomp.errors import ConfigError
from inscomp.nav.outages import outage_windows, parse_pattern, withheld_mask


def test_outage_windows_and_patterns():
    assert parse_pattern("15 every 60") == (60.0, 15.0, 60.0, None)
    assert parse_pattern("30:15:40:-30") == (30.0, 15.0, 40.0, -30.0)
    w = outage_windows(["5:8"], ["30:15:40:-30"], duration_s=134.0)
    assert w == [(5.0, 8.0), (40.0, 55.0), (70.0, 85.0)]  # s; none ends after 134 - 30 s
    assert outage_windows(["0:10", "5:20"], duration_s=60.0) == [(0.0, 20.0)]  # merged
    m = withheld_mask(np.array([100.0, 104.9, 105.0, 141.0]), [(5.0, 8.0), (40.0, 55.0)], 100.0)
    assert list(m) == [False, False, True, True]
    with pytest.raises(ConfigError, match="LENGTH <= PERIOD"):
        parse_pattern("10:20")
    with pytest.raises(ConfigError, match="PERIOD:LENGTH"):
        parse_pattern("every minute")
