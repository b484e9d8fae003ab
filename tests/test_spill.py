"""inscomp._spill (rows in anonymous temporary files, memory-mapped, their pages given back)
and io.chunked.ArraySpool (Arrow arrays kept in order in a temporary file)."""

import sys
from pathlib import Path

import numpy as np
import pyarrow as pa
import pytest

from inscomp._spill import TempRows, release, release_rows
from inscomp.io.chunked import ArraySpool


def _resident_kb(path_part: str) -> int:
    """Resident kB of this process's mappings whose name holds ``path_part``."""
    total, inside = 0, False
    for line in Path("/proc/self/smaps").read_text().splitlines():
        if "-" in line.split(" ")[0] and len(line.split()) >= 5:
            inside = path_part in line
        elif inside and line.startswith("Rss:"):
            total += int(line.split()[1])
    return total


def test_rows_come_back_as_appended_and_survive_giving_back_their_pages(tmp_path):
    rng = np.random.default_rng(0)
    parts = [rng.standard_normal((k, 5)) for k in (1, 7, 1000, 33_000)]
    rows = TempRows(5, tmp_path)
    for p in parts:
        rows.append(p)
    with pytest.raises(ValueError, match="rows of 5 values"):
        rows.append(np.zeros((3, 4)))
    m = rows.map()
    want = np.concatenate(parts)
    np.testing.assert_array_equal(m, want)
    m[10:20] *= 2.0                                    # written in place, on the file
    want[10:20] *= 2.0
    release_rows(m, 0, 20_000)                         # pages given back: the data stay
    release(m)
    np.testing.assert_array_equal(m, want)
    assert list(tmp_path.iterdir()) == []              # anonymous: never in the folder
    rows.close()


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_giving_back_the_pages_of_rows_frees_their_memory(tmp_path):
    rows = TempRows(8, tmp_path)
    rows.append(np.ones((200_000, 8)))                 # 12.8 MB
    m = rows.map()
    assert float(m.sum()) == 1.6e6                     # every page read
    before = _resident_kb(str(tmp_path))
    release_rows(m, 0, 100_000)
    half = _resident_kb(str(tmp_path))
    release(m)
    after = _resident_kb(str(tmp_path))
    # the first half's 6.4 MB go (the kernel may take the pages around the cut with them:
    # its page cache holds large folios), and all of it at the end                   [kB]
    assert before > 12_000 and half < before - 4_000 and after < 100
    np.testing.assert_array_equal(m[99_990:100_010], 1.0)
    rows.close()


@pytest.mark.parametrize("arrays", [
    [pa.array(["0.0", "0.01", "1e-2"]), pa.array(["x"]), pa.array([], pa.string())],
    [pa.array(np.arange(5) * 0.1), pa.array([np.nan, 1e300])],
    [pa.array(np.array([0, 10**18], dtype="datetime64[ns]")).cast(pa.timestamp("ns", "UTC"))],
])
def test_the_spool_gives_the_arrays_back_in_order_unchanged(tmp_path, arrays):
    with ArraySpool(tmp_path) as spool:
        for a in arrays:
            spool.append(a)
        got = list(spool)
    assert len(got) == len(arrays)
    for g, a in zip(got, arrays, strict=True):
        assert g.type == a.type                        # NaN included, the same values:
        np.testing.assert_array_equal(g.to_numpy(zero_copy_only=False),
                                      a.to_numpy(zero_copy_only=False))
