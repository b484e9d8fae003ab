"""Validation of a record (:func:`validate_record`, :func:`load_imu`): the time base (order,
duplicates, gaps, jitter), finite values, saturation, and the policies that repair them.

Every refusal names the column and the file line (or the array index) and what was expected.
"""

import numpy as np
import pytest

from inscomp.constants import G0
from inscomp.errors import InputError
from inscomp.io import imu_columns, read_imu, write_table
from inscomp.records import MAX_FILL_S, ImuRecord
from inscomp.validate import load_imu, summarize_time, validate_record


def _csv(tmp_path, text, name="in.csv"):
    p = tmp_path / name
    p.write_text(text)
    return p


def _good(n=50, dt=0.01):
    t = np.arange(n) * dt
    return "time,ax,ay,az\n" + "".join(f"{ti:.2f},{0.1 * i},0.2,-9.8\n" for i, ti in enumerate(t))


# ---- the time base and finite values ---------------------------------------------------------

def _rec(t, f=None, **kw):
    """A record read from lines 2, 3, ... with the times ``t`` [s] (and values 0, 1, 2, ...)."""
    t = np.asarray(t, float)
    return ImuRecord(time=t, f_b=np.arange(t.size, dtype=float) if f is None else f,
                     row_offset=2, **kw)


def test_non_monotonic_time():
    with pytest.raises(InputError,
                       match=r"strictly increasing time, got 0.02 at line 5 after 0.03"):
        validate_record(_rec([0, 0.01, 0.03, 0.02, 0.04]))


def test_duplicate_time():
    with pytest.raises(InputError, match=r"duplicate time stamp 0.02 at line 5"):
        validate_record(_rec([0, 0.01, 0.02, 0.02, 0.03, 0.04]))


def test_gap_is_an_error_by_default():
    t = np.r_[np.arange(10), np.arange(15, 20)] * 0.01
    with pytest.raises(InputError, match=r"gap of 0.06 s \(5 missing samples\) at line 12"):
        validate_record(_rec(t))


def test_gap_interpolate_fills_and_marks():
    t = np.r_[np.arange(10), np.arange(15, 20)] * 0.01
    f = t[:, None] * 2.0
    val = validate_record(_rec(t, f), on_gap="interpolate")
    rec = val.record
    assert rec.n == 20 and val.keep[0].sum() == 15
    np.testing.assert_allclose(rec.f_b[:, 0], rec.time * 2.0, atol=1e-12)
    np.testing.assert_array_equal(rec.time[val.keep[0]], t)  # the user's rows untouched


def test_gap_split_gives_segments():
    t = np.r_[np.arange(10), np.arange(15, 20)] * 0.01
    val = validate_record(_rec(t), on_gap="split")
    assert [s.n for s in val.segments] == [10, 5]


def test_irregular_sampling():
    t = np.array([0, 0.01, 0.02, 0.0345, 0.045, 0.055])
    with pytest.raises(InputError, match="irregular"):
        validate_record(_rec(t))


def test_nan_names_column_and_line():
    f = np.zeros((5, 2))
    f[3, 1] = np.nan
    rec = ImuRecord(time=np.arange(5) * 0.01, f_b=f, columns=("acc_x", "acc_y"), row_offset=2)
    with pytest.raises(InputError,
                       match=r"column 'acc_y': expected a finite number, got nan at line 5"):
        validate_record(rec)


def test_inf():
    f = np.zeros(5)
    f[1] = np.inf
    with pytest.raises(InputError, match="expected a finite number, got inf at index 1"):
        validate_record(ImuRecord(time=np.arange(5) * 0.01, f_b=f))


def test_truncated_last_line_reads_as_missing_value(tmp_path):
    text = _good(5) + "0.05,0.5"
    rec = read_imu(_csv(tmp_path, text))
    with pytest.raises(InputError,
                       match=r"column 'ay': expected a finite number, got nan at line 7"):
        validate_record(rec)


# ---- policies: sort, drop, jitter, saturation ------------------------------------------------

def test_sort_policy_orders_and_keeps_lines():
    rec = _rec([0, 0.01, 0.03, 0.02, 0.04])
    val = validate_record(rec, on_unsorted="sort")
    np.testing.assert_array_equal(val.record.time, [0, 0.01, 0.02, 0.03, 0.04])
    np.testing.assert_array_equal(val.record.f_b[:, 0], [0, 1, 3, 2, 4])
    assert val.notes == ["sorted 2 sample(s) that were out of time order"]
    np.testing.assert_array_equal(val.record.lines, [2, 3, 5, 4, 6])


def test_drop_policy_keeps_the_first_of_a_repeated_stamp():
    val = validate_record(_rec([0, 0.01, 0.01, 0.02, 0.03]), on_duplicate="drop")
    np.testing.assert_array_equal(val.record.f_b[:, 0], [0, 1, 3, 4])
    assert val.notes == ["dropped 1 sample(s) repeating a time stamp (1 with other values than "
                         "the kept one)"]


def test_jitter_error_names_the_policy_and_nominal_uses_the_mean_step():
    t = np.cumsum(np.r_[0.0, np.tile([0.006, 0.006, 0.009], 30)])
    with pytest.raises(InputError, match=r"got 0.009 s at line 5; the sampling is irregular.*"
                                         r"on_jitter='nominal'"):
        validate_record(_rec(t))
    val = validate_record(_rec(t), on_jitter="nominal")
    assert val.dt == pytest.approx(0.007, abs=1e-12)        # the mean, not the median 0.006
    assert "treated 30 irregular time step(s)" in val.notes[0]


def test_nominal_jitter_still_finds_gaps():
    t = np.r_[np.arange(10) * 0.01 + np.tile([0, 0.004], 5), 0.5 + np.arange(10) * 0.01]
    with pytest.raises(InputError, match="got a gap of"):
        validate_record(_rec(t), on_jitter="nominal")


def test_saturation_policies_and_values_beyond_full_scale():
    f = np.zeros((6, 3))
    f[:, 2] = -G0
    f[2, 0] = 10 * G0                                   # at the +10 g full scale
    rec = ImuRecord(time=np.arange(6) * 0.01, f_b=f, columns=("ax", "ay", "az"), row_offset=2)
    val = validate_record(rec, accel_range=10 * G0)
    assert val.saturation == {"ax": 1, "ay": 0, "az": 0}
    with pytest.raises(InputError, match=r"column 'ax': expected samples inside the full scale .* "
                                         r"at line 4"):
        validate_record(rec, accel_range=10 * G0, on_saturation="error")
    f[3, 1] = 30 * G0                                   # cannot come from a 10 g sensor
    with pytest.raises(InputError, match=r"column 'ay': expected values within .* got 294.2 m/s\^2 "
                                         r"at line 5 .*: the unit or the profile is wrong"):
        validate_record(ImuRecord(time=np.arange(6) * 0.01, f_b=f, columns=("ax", "ay", "az"),
                                  row_offset=2), profile="cxl10lp3")


def test_summarize_time_counts_without_raising():
    t = np.r_[0, 0.01, 0.02, 0.02, 0.01, 0.03, 0.08, np.nan, 0.09]
    s = summarize_time(t)
    assert (s.non_monotonic, s.duplicates, s.gaps, s.non_finite) == (1, 1, 2, 1)
    assert s.missing_samples == 5 and s.largest_gap_s == pytest.approx(0.05)


def test_unknown_policy():
    with pytest.raises(InputError, match=r"Expected on_jitter in \('error', 'nominal'\), got 'x'"):
        validate_record(_rec([0, 0.01]), on_jitter="x")


# ---- interpolation across an absurd gap ------------------------------------------------------

def _jump(jump_s, n=200):
    t = np.arange(n) * 0.01                              # s, 100 Hz
    t[n // 2:] += jump_s
    return ImuRecord(time=t, f_b=np.zeros(n), row_offset=2)


def test_interpolating_across_a_clock_jump_is_refused_with_the_way_to_allow_more():
    for kw in ({}, {"max_gap_s": None}):   # None is the default bound, never "unbounded"
        with pytest.raises(InputError) as e:
            validate_record(_jump(1e6), on_gap="interpolate", **kw)
        message = str(e.value)
        assert "column 'time': expected gaps of at most 10 s to fill" in message
        assert "got a gap of 1e+06 s" in message and "at line 102 (t = 1e+06 s)" in message
        assert "--max-fill-s" in message and "max_gap_s" in message
        assert e.value.row == 102 and e.value.time == pytest.approx(1e6 + 1.0)


def test_max_gap_s_allows_longer_gaps_explicitly_and_load_imu_passes_it(tmp_path):
    assert MAX_FILL_S == 10.0
    val = validate_record(_jump(20.0), on_gap="interpolate", max_gap_s=30.0)
    assert val.record.n == 200 + 2000                     # 20 s at 100 Hz made up
    rec = _jump(20.0)
    write_table(tmp_path / "j.csv", imu_columns(rec))
    with pytest.raises(InputError, match=r"gaps of at most 10 s"):
        load_imu(tmp_path / "j.csv", on_gap="interpolate")
    assert load_imu(tmp_path / "j.csv", on_gap="interpolate", max_gap_s=30.0).keep[0].sum() == 200
    with pytest.raises(InputError, match=r"finite number of seconds >= 0, got inf"):
        validate_record(_jump(20.0), on_gap="interpolate", max_gap_s=float("inf"))
