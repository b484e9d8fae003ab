"""The record types: what a record refuses whatever reader made it."""

import numpy as np
import pytest

from inscomp.errors import InputError
from inscomp.records import GnssRecord


def test_gnss_record_checks():
    with pytest.raises(InputError, match="standard deviations > 0"):
        GnssRecord(time=[0.0, 1.0], lat=[0.0, 0.0], lon=[0.0, 0.0], height=[0.0, 0.0],
                   sd_pos=[[1, 1, 1], [1, 0, 1]])
    with pytest.raises(InputError, match="column 'height': expected a finite number"):
        GnssRecord(time=[0.0, 1.0], lat=[0.0, 0.0], lon=[0.0, 0.0], height=[0.0, np.nan])
