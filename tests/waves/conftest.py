"""Fixtures of the inscomp.waves tests: cached simulated buoys (see inscomp_testing.seas)."""

from __future__ import annotations

import pytest

from inscomp_testing.seas import make_buoy_record


@pytest.fixture(scope="session")
def buoy_record():
    """A cached simulated buoy record (keyword arguments of :func:`make_buoy_record`)."""
    cache = {}

    def get(**kw):
        key = tuple(sorted(kw.items()))
        if key not in cache:
            cache[key] = make_buoy_record(**kw)
        return cache[key]

    return get
