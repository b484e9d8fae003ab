"""The rest test of a record meant to be at rest (validate.stationary.rest_warnings and its
stream): window statistics in memory or in a temporary file give the same bits, the median
of the noise is numpy's, and a moving channel is named."""

import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from inscomp.validate.stationary import RestStream, _median, rest_warnings

DT = 0.01  # s


def _record(n, c, seed, moving=False):
    """Noise of 1 mm/s^2 on gravity [m/s^2]; ``moving``: a 0.5 Hz swing of 0.05 m/s^2 on
    the first channel."""
    rng = np.random.default_rng(seed)
    x = 9.80665 + 1e-3 * rng.standard_normal((n, c))
    if moving:
        x[:, 0] += 0.05 * np.sin(2 * np.pi * 0.5 * DT * np.arange(n))
    return x


@settings(max_examples=40, deadline=None)
@given(m=st.integers(8, 3000), ties=st.integers(0, 3000), zeros=st.booleans(),
       seed=st.integers(0, 2**16), rows=st.sampled_from([5, 64, 1 << 16]))
def test_the_median_is_numpys(m, ties, zeros, seed, rows):
    """The exact selection by bits (read in windows of ``rows``) gives ``np.median`` bit for
    bit: odd and even counts, repeated values, zeros, values over 10 decades."""
    from unittest import mock

    import inscomp.validate.stationary as S

    with mock.patch.object(S, "_STATS_ROWS", rows):
        _median_is_numpys(m, ties, zeros, seed)


def _median_is_numpys(m, ties, zeros, seed):
    rng = np.random.default_rng(seed)
    a = np.abs(rng.standard_normal((m, 2))) * 10.0 ** rng.integers(-6, 4, (m, 2))
    a[: min(ties, m), 1] = a[0, 1]
    if zeros:
        a[: m // 2, 0] = 0.0
    for col in range(2):
        assert _median(a, col, m, lambda *x: None) == np.median(a[:, col])


@pytest.mark.parametrize("c, moving", [(1, False), (3, True), (3, False)])
def test_statistics_in_a_temporary_file_give_the_bits_of_memory(monkeypatch, c, moving):
    """The same spread and ratio, bit for bit, whatever the chunks pushed, with the
    statistics read in several windows (rows patched small); the moving channel named."""
    import inscomp.validate.stationary as S

    monkeypatch.setattr(S, "_STATS_ROWS", 1000)
    x = _record(200_003, c, 4, moving)                 # 10 000 windows of 0.2 s
    mem = RestStream(c, DT)
    mem.push(x)
    spilled = RestStream(c, DT, spill=True)
    for lo in range(0, x.shape[0], 33_333):
        spilled.push(x[lo:lo + 33_333])
    (sm, rm), (ss, rs) = mem._spread_ratio(), spilled._spread_ratio()
    assert sm.tobytes() == ss.tobytes() and rm.tobytes() == rs.tobytes()
    names = ["ax", "ay", "az"][:c]
    assert spilled.warnings(names) == mem.warnings(names) == rest_warnings(x, DT, names)
    assert bool(mem.warnings(names)) == moving
    if moving:
        assert "in ax (0.035 m/s^2" in rest_warnings(x, DT, names)[0]   # 0.05 / sqrt(2)


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_the_temporary_file_is_removed(tmp_path):
    st_ = RestStream(3, DT, spill=True, folder=tmp_path)
    st_.push(_record(10_000, 3, 5))
    assert st_.warnings(["a", "b", "c"]) == []
    fds = [str(p.readlink()) for p in Path("/proc/self/fd").iterdir() if p.exists()]
    assert not [f for f in fds if str(tmp_path) in f]
    assert list(tmp_path.iterdir()) == []


def test_a_long_record_moves_its_statistics_to_a_file_with_the_same_warnings(monkeypatch):
    """``spill=None`` keeps the window statistics in memory for a short record (no file)
    and moves them to a temporary file past ``_SPILL_WINDOWS`` windows: the spread and
    ratio are the same bits as in memory, and the file is gone after the warnings."""
    import inscomp.validate.stationary as st

    monkeypatch.setattr(st, "_SPILL_WINDOWS", 50)
    rng = np.random.default_rng(4)
    x = 1e-3 * rng.standard_normal((4000, 3)) + np.linspace(0, 1e-3, 4000)[:, None]
    x[:, 1] += 0.2 * np.sin(2 * np.pi * 0.5 * np.arange(4000) / 100.0)   # moving: warns
    short = st.RestStream(3, 0.01, spill=None)
    short.push(x[:400])                              # 20 windows: stays in memory
    assert short._file is None
    streams = [st.RestStream(3, 0.01, spill=False), st.RestStream(3, 0.01, spill=None)]
    for s in streams:
        for a in range(0, 4000, 333):
            s.push(x[a:a + 333])
    assert streams[0]._file is None and streams[1]._file is not None
    mem, auto = (s._spread_ratio() for s in streams)
    for u, v in zip(mem, auto, strict=True):
        assert u.tobytes() == v.tobytes()
    words = [s.warnings(["ax", "ay", "az"]) for s in streams]
    assert words[0] == words[1] and "ay" in words[0][0]
    assert streams[1]._file is None                  # removed
