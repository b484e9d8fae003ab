"""Validation in chunks (:mod:`inscomp.validate.chunked`) against the whole record.

For any record -- with NaN, time going back, repeated stamps, repeated samples, gaps long and
short, irregular steps, samples at and beyond full scale -- any policies and any cut into
chunks, :class:`ChunkValidator` gives what :func:`validate_record` gives: the same samples
of every segment bit for bit (filled ones too), the same keep masks, step, notes, warnings
and saturation counts, or the same error, word for word.
"""

from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from inscomp.errors import InputError
from inscomp.records import ImuFileRecord
from inscomp.validate import validate_record
from inscomp.validate.chunked import RecordChunks, validate_chunks
from inscomp.validate.stationary import StationaryStream, find_stationary

DEFECTS = ("nan_f", "nan_w", "nan_t", "back", "dup", "dup_same", "repeat", "gap", "long_gap",
           "jitter", "saturate", "beyond")


def _record(n, defects, seed, *, lines, gyro, g_level, noise=0.02):
    rng = np.random.default_rng(seed)
    dt = 0.01
    t = np.arange(n) * dt + 1000.0
    f = rng.normal(0.0, noise, (n, 3)) + np.array([0.0, 0.0, -g_level])
    w = rng.normal(0.0, 0.001, (n, 3)) if gyro else None
    for name, at in defects:
        i = int(at * (n - 1))
        if name == "nan_f":
            f[i, 1] = np.nan
        elif name == "nan_w" and gyro:
            w[i, 2] = np.inf
        elif name == "nan_t":
            t[i] = np.nan
        elif name == "back" and i > 1:
            t[i] = t[i - 2]
        elif name in ("dup", "dup_same") and i > 0:
            t[i] = t[i - 1]
            if name == "dup_same":
                f[i] = f[i - 1]
        elif name == "repeat" and i > 0:
            f[i] = f[i - 1]
            if gyro:
                w[i] = w[i - 1]
        elif name == "gap":
            t[i:] += dt * (1 + i % 4)
        elif name == "long_gap":
            t[i:] += 30.0
        elif name == "jitter" and 0 < i < n - 1:
            t[i] += 0.4 * dt
        elif name == "saturate":
            f[i, 0] = 2.0
        elif name == "beyond":
            f[i, 0] = 3.0
    kw = {}
    if lines:
        ln = 2 + np.arange(n) + np.cumsum(rng.integers(0, 2, n))
        kw = dict(lines=ln)
    return ImuFileRecord(time=t, f_b=f, omega_ib_b=w, row_offset=0, source="rec.csv",
                         time_raw=np.array([repr(x) for x in t], dtype=object), **kw)


def _whole(rec, policies):
    try:
        return validate_record(rec, **policies), None
    except InputError as exc:
        return None, str(exc)


def _chunked(rec, policies, sizes):
    try:
        return validate_chunks(RecordChunks(rec, sizes), **policies), None
    except InputError as exc:
        return None, str(exc)


def _same(rec, policies, sizes):
    val, err = _whole(rec, policies)
    got, err2 = _chunked(rec, policies, sizes)
    assert err2 == err
    if val is None:
        return
    chunks, summary = got
    assert summary.dt == val.dt
    assert summary.notes == val.notes
    assert summary.warnings == val.warnings
    assert summary.saturation == val.saturation
    assert summary.segments == [s.n for s in val.segments]
    for i, seg in enumerate(val.segments):
        mine = [c for c in chunks if c.segment == i]
        t = np.concatenate([c.time for c in mine])
        f = np.concatenate([c.f_b for c in mine])
        np.testing.assert_array_equal(t, seg.time)
        np.testing.assert_array_equal(f, seg.f_b)
        if seg.omega_ib_b is not None:
            np.testing.assert_array_equal(np.concatenate([c.omega_ib_b for c in mine]),
                                          seg.omega_ib_b)
        keep = np.concatenate([np.ones(c.n, bool) if c.keep is None else c.keep for c in mine])
        np.testing.assert_array_equal(keep, val.keep[i])
        raw = [x for c in mine for x in c.time_raw.to_pylist()]
        assert raw == list(np.asarray(seg.time_raw)[val.keep[i]])


policies_st = st.fixed_dictionaries({
    "on_gap": st.sampled_from(["error", "interpolate", "split"]),
    "on_duplicate": st.sampled_from(["error", "drop"]),
    "on_jitter": st.sampled_from(["error", "nominal"]),
    "on_repeat": st.sampled_from(["keep", "drop"]),
    "on_saturation": st.sampled_from(["flag", "error"]),
    "max_gap_s": st.sampled_from([10.0, 10.0, 0.035]),
    "accel_range": st.sampled_from([None, 2.0]),
})


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(n=st.integers(2, 420),
       defects=st.lists(st.tuples(st.sampled_from(DEFECTS), st.floats(0, 1)), max_size=4),
       seed=st.integers(0, 2**16), lines=st.booleans(), gyro=st.booleans(),
       g_level=st.sampled_from([0.0, 1.0, 9.80665]), policies=policies_st,
       sizes=st.lists(st.integers(1, 150), min_size=1, max_size=5))
def test_chunks_validate_as_the_whole_record(n, defects, seed, lines, gyro, g_level, policies,
                                             sizes):
    rec = _record(n, defects, seed, lines=lines, gyro=gyro, g_level=g_level)
    _same(rec, policies, sizes)


@pytest.mark.parametrize("sizes", [[1], [2], [100]])
def test_gaps_filled_at_the_mean_step_in_chunks_as_whole(sizes):
    """Three samples left (0, 0.01, 0.05 s after a dropped duplicate) and on_jitter
    'nominal': the kernels' step is the mean in-tolerance step (0.01 s), not the start's
    median (0.025 s); the chunks fill the gap at it, as the whole record does (3 samples,
    not 1), reading the chunks a second time as ValidatedChunks does (found by hypothesis
    in CI, present before)."""
    rec = _record(4, [("dup", 1.0), ("gap", 0.75)], 0, lines=False, gyro=False, g_level=0.0)
    policies = {"on_gap": "interpolate", "on_duplicate": "drop", "on_jitter": "nominal"}
    _same(rec, policies, sizes)
    val, _ = _whole(rec, policies)
    assert "interpolated 3 missing sample(s) in 1 gap(s)" in val.notes


@pytest.mark.parametrize("defect,policy", [("dup", "on_duplicate"), ("repeat", "on_repeat")])
@pytest.mark.parametrize("sizes", [[1], [2]])
def test_a_record_a_drop_leaves_one_sample_gets_the_same_error(defect, policy, sizes):
    """Two samples, the second dropped (a duplicate time stamp, or a repeat of the first):
    the whole-record path and the chunks give the one error, worded as the time check words
    it (the whole path's record constructor said 'Expected at least 2 samples')."""
    rec = _record(2, [(defect, 1.0)], 0, lines=False, gyro=False, g_level=0.0)
    policies = {"on_gap": "error", "on_duplicate": "drop" if policy == "on_duplicate" else
                "error", "on_jitter": "error", "on_repeat": "drop", "on_saturation": "flag"}
    _same(rec, policies, sizes)
    assert _whole(rec, policies)[1] == "column 'time': expected at least 2 samples, got 1"


@pytest.mark.parametrize("sizes", [[1], [7], [100], [101], [102], [5000]])
def test_sanity_warnings_and_notes_on_a_long_record(sizes):
    """Minutes of a sensor read in g (a unit warning), with gaps interpolated and repeats:
    the same notes and warnings whatever the chunks."""
    rec = _record(30_000, [("gap", 0.3), ("repeat", 0.5), ("gap", 0.7)], 3, lines=False,
                  gyro=True, g_level=1.0, noise=0.002)
    _same(rec, {"on_gap": "interpolate"}, sizes if sizes != [1] else [997, 1, 2])
    val = validate_record(rec, on_gap="interpolate")
    assert any("look like g" in w for w in val.warnings)


@pytest.mark.parametrize("sizes", [[333], [4096, 1], [200_001], [10**6]])
def test_stationary_stream_strided_as_whole(sizes):
    """Beyond the buffered start (200 000 steps) and with the stride doubling, the strided
    windows of a stream are those of the whole record."""
    rng = np.random.default_rng(5)
    n = 250_000
    t = np.arange(n) * 0.01
    f = rng.normal(0, 0.02, (n, 3)) + [0, 0, -9.81]
    f[100_000:130_000] += np.sin(t[100_000:130_000])[:, None] * 3
    om = rng.normal(0, 0.01, (n, 3))
    whole = find_stationary(t, f, omega=om, max_windows=300, strided=True)
    s = StationaryStream(3, omega=True, max_windows=300)
    i = k = 0
    while i < n:
        j = min(n, i + sizes[k % len(sizes)])
        s.push(t[i:j], f[i:j], om[i:j])
        i, k = j, k + 1
    got = s.result()
    assert got.windows_checked == whole.windows_checked <= 300
    np.testing.assert_array_equal(got.level, whole.level)
    assert (got.magnitude, got.level_fraction, got.z_sign, got.rate_at_rest) == \
        (whole.magnitude, whole.level_fraction, whole.z_sign, whole.rate_at_rest)


def _chunk_fields(c):
    return (c.segment, c.start, c.time.tobytes(), c.f_b.tobytes(),
            None if c.omega_ib_b is None else c.omega_ib_b.tobytes(),
            None if c.keep is None else c.keep.tobytes(), c.time_raw.to_pylist(), c.position)


@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
def test_a_kept_pass_reads_back_the_same_chunks(tmp_path, suffix):
    """keep_next_pass: the second pass reads the first's chunks from the temporary file, the
    same bits (a gap filled: keep masks and raw times of the user's samples only)."""
    import pandas as pd

    from inscomp.validate.chunked import ValidatedChunks

    rng = np.random.default_rng(7)
    t = np.delete(np.arange(3000) * 0.01, [1200, 1201])
    df = pd.DataFrame({"time": t, "ax": rng.normal(size=t.size), "ay": rng.normal(size=t.size),
                       "az": 9.8 + rng.normal(size=t.size)})
    path = tmp_path / f"rec{suffix}"
    df.to_parquet(path) if suffix == ".parquet" else df.to_csv(path, index=False)
    src = ValidatedChunks(path, read={"block_bytes": 20_000, "batch_rows": 700},
                          on_gap="interpolate")
    src.keep_next_pass()
    first = [_chunk_fields(c) for c in src]
    folder = src._spill.folder.name
    assert src._spill.complete and len(first) > 3
    again = [_chunk_fields(c) for c in src]
    assert again == first
    src.close()
    assert not Path(folder).exists()
    plain = ValidatedChunks(path, read={"block_bytes": 20_000, "batch_rows": 700},
                            on_gap="interpolate")
    assert [_chunk_fields(c) for c in plain] == first


def test_a_failed_pass_keeps_nothing(tmp_path):
    from inscomp.validate.chunked import ValidatedChunks

    t = np.arange(2000) * 0.01
    t[1500] = t[1499]
    path = tmp_path / "rec.csv"
    path.write_text("time,ax,ay,az\n" + "".join(f"{x!r},0.1,0.2,9.8\n" for x in t.tolist()))
    src = ValidatedChunks(path, read={"block_bytes": 10_000})
    src.keep_next_pass()
    with pytest.raises(InputError, match="expected strictly increasing time"):
        list(src)
    assert src._spill is None


def test_reading_ahead_gives_the_chunks_and_the_error_of_a_pass(tmp_path):
    """ahead(): the chunks of iter() in order, the pass's error after them, and a pass left
    early stops its thread."""
    import threading

    from inscomp.validate.chunked import ValidatedChunks

    t = np.arange(3000) * 0.01
    path = tmp_path / "rec.csv"
    path.write_text("time,ax,ay,az\n" + "".join(f"{x!r},0.1,0.2,9.8\n" for x in t.tolist()))
    src = ValidatedChunks(path, read={"block_bytes": 10_000})
    assert [_chunk_fields(c) for c in src.ahead()] == [_chunk_fields(c) for c in src]
    for _c in src.ahead():
        break
    assert not any(th.name == "inscomp-read" for th in threading.enumerate())
    t[2500] = t[2499]
    path.write_text("time,ax,ay,az\n" + "".join(f"{x!r},0.1,0.2,9.8\n" for x in t.tolist()))
    seen = []
    with pytest.raises(InputError, match="expected strictly increasing time"):
        for c in ValidatedChunks(path, read={"block_bytes": 10_000}).ahead():
            seen.append(c.n)
    assert sum(seen) > 2000


def test_a_prefetched_pass_is_the_next_pass_and_close_stops_it(tmp_path):
    """prefetch(): the pass starts at once (kept, when told before), the next ahead() yields
    the chunks of iter() and the later passes read the kept ones; close() stops a prefetched
    pass nobody iterates and leaves no thread and no kept file."""
    import threading

    from inscomp.validate.chunked import ValidatedChunks

    t = np.arange(3000) * 0.01
    path = tmp_path / "rec.csv"
    path.write_text("time,ax,ay,az\n" + "".join(f"{x!r},0.1,0.2,{9.8 + x}\n"
                                                for x in t.tolist()))
    want = [_chunk_fields(c) for c in ValidatedChunks(path, read={"block_bytes": 10_000})]
    src = ValidatedChunks(path, read={"block_bytes": 10_000})
    src.keep_next_pass()
    src.prefetch(depth=8)
    assert src.prefetching
    assert [_chunk_fields(c) for c in src.ahead()] == want
    assert not src.prefetching and src._spill is not None and src._spill.complete
    assert [_chunk_fields(c) for c in src.ahead()] == want        # from the kept file
    src.close()
    idle = ValidatedChunks(path, read={"block_bytes": 10_000})
    idle.keep_next_pass()
    idle.prefetch(depth=1)
    idle.close()
    assert not idle.prefetching and idle._spill is None
    assert not any(th.name == "inscomp-read" for th in threading.enumerate())


@pytest.mark.parametrize("repeat", [2, 5, 1000])
@pytest.mark.parametrize("policies", [{}, {"on_gap": "interpolate"}, {"on_gap": "split"},
                                      {"on_jitter": "nominal"}])
def test_time_written_with_too_few_digits_is_the_order_error(repeat, policies):
    """Epoch seconds written with 9 significant digits (a 100 Hz log's stamps repeat for 10 s):
    most of the first steps are 0, so the nominal step is 0 s. The chunked path divided by it
    (ZeroDivisionError from process, calibrate, spectrum); now both paths raise the order
    error at the first repeated stamp."""
    n = 3000
    t = np.repeat(1.7e9 + 0.01 * repeat * np.arange(n // repeat + 1), repeat)[:n]
    f = np.random.default_rng(4).normal(0.0, 0.01, (n, 3)) + [0.0, 0.0, -9.81]
    rec = ImuFileRecord(time=t, f_b=f, row_offset=2, source="rec.csv",
                        time_raw=np.array([repr(x) for x in t], dtype=object))
    for sizes in ([n], [7], [100, 1, 50]):
        _same(rec, policies, sizes)
    _, err = _chunked(rec, policies, [n])
    assert "duplicate time stamp" in err and "line 3" in err


@pytest.mark.parametrize("sizes", [[1], [2], [3, 1], [17]])
def test_a_one_sample_first_segment_is_named_where_it_starts(sizes):
    """A gap after the first sample, --on-gap split: the one-sample segment is named at index
    0 whatever the chunks (chunks of one row named index 1, where the gap was first seen;
    found by hypothesis)."""
    rec = _record(17, [("gap", 0.0625)], 0, lines=False, gyro=False, g_level=0.0)
    pol = {"on_gap": "split", "on_repeat": "keep", "on_saturation": "flag"}
    _same(rec, pol, sizes)
    assert "at index 0 (t = 1000 s)" in _whole(rec, pol)[1]
