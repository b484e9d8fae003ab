"""Property tests: valid records survive write/read; corrupted CSVs never pass as wrong numbers.

Corruptions: truncated lines (cut before their last delimiter), garbage bytes inserted,
rows shuffled, a line duplicated or deleted, the file cut at any byte. Each corrupted file
is read twice, with the strict defaults and with every repair policy on; the outcome must
be an :class:`InputError` (a one-line message), or samples that are exactly samples of the
original file (bit for bit, in time order) -- never a traceback, never a wrong number.

Not tested, because no reader can tell them from data: bytes that form another valid
number (digits, a sign, a decimal point or an exponent inserted inside a number), and a
cut inside the last number of a file that then lacks its final line end -- which the
reader warns about ("may be truncated"), checked here.
"""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from inscomp.errors import InscompError
from inscomp.io import imu_columns, read_imu, write_table
from inscomp.records import ImuRecord
from inscomp.validate import load_imu

SETTINGS = settings(max_examples=60, deadline=None,
                    suppress_health_check=[HealthCheck.function_scoped_fixture,
                                           HealthCheck.too_slow])

finite = st.floats(allow_nan=False, allow_infinity=False, width=64)


@st.composite
def records(draw):
    n = draw(st.integers(2, 30))
    k = draw(st.integers(1, 3))
    t0 = draw(st.floats(-1e9, 1e9, allow_nan=False))
    steps = draw(arrays(np.float64, n - 1, elements=st.floats(1e-3, 1e3)))
    time = t0 + np.concatenate(([0.0], np.cumsum(steps)))
    f = draw(arrays(np.float64, (n, k), elements=finite))
    gyro = draw(st.booleans())
    omega = draw(arrays(np.float64, (n, 3), elements=finite)) if gyro else None
    return ImuRecord(time=time, f_b=f, axes=("x", "y", "z")[:k], omega_ib_b=omega)


@SETTINGS
@given(rec=records(), suffix=st.sampled_from([".csv", ".csv.gz", ".parquet"]))
def test_any_valid_record_survives_write_and_read(tmp_path_factory, rec, suffix):
    if np.any(np.diff(rec.time) <= 0):
        return                                       # t0 + steps rounded onto one value
    path = tmp_path_factory.mktemp("rt") / f"r{suffix}"
    write_table(path, imu_columns(rec))
    back = read_imu(path, gyro_cols=["gx", "gy", "gz"] if rec.omega_ib_b is not None else None)
    np.testing.assert_array_equal(back.time, rec.time)
    np.testing.assert_array_equal(back.f_b, rec.f_b)
    if rec.omega_ib_b is not None:
        np.testing.assert_array_equal(back.omega_ib_b, rec.omega_ib_b)


# ---- corruption ------------------------------------------------------------------------------

#: bytes that cannot make or extend a number: no digits, sign, point or exponent letter
GARBAGE = [b for b in range(256) if chr(b) not in "0123456789.-+eE"]


@st.composite
def valid_csv(draw):
    n = draw(st.integers(6, 25))
    vals = draw(arrays(np.float64, (n, 3), elements=st.floats(-1e3, 1e3, allow_nan=False)))
    times = np.arange(n) * 0.01
    lines = ["time,ax,ay,az"] + [f"{t:.2f},{a!r},{b!r},{c!r}" for t, (a, b, c) in
                                 zip(times, vals.tolist(), strict=True)]
    return lines, times, vals


@st.composite
def corrupted(draw):
    lines, times, vals = draw(valid_csv())
    data = list(lines)
    n = len(data) - 1
    ops = draw(st.lists(st.sampled_from(["truncate", "garbage", "shuffle", "duplicate",
                                         "delete", "cut"]), min_size=1, max_size=3))
    end = "\n"
    for op in ops:
        if len(data) < 3:
            break
        i = draw(st.integers(1, len(data) - 1))
        if op == "truncate":                     # cut before the line's last delimiter
            last = data[i].rfind(",")
            if last > 0:
                data[i] = data[i][:draw(st.integers(0, last))]
        elif op == "garbage":
            line = data[i].encode()
            pos = draw(st.integers(0, len(line)))
            junk = bytes(draw(st.lists(st.sampled_from(GARBAGE), min_size=1, max_size=4)))
            data[i] = (line[:pos] + junk + line[pos:]).decode("latin-1")
        elif op == "shuffle":
            body = data[1:]
            perm = draw(st.permutations(range(len(body))))
            data = [data[0]] + [body[j] for j in perm]
        elif op == "duplicate":
            data.insert(i, data[i])
        elif op == "delete":
            del data[i]
        elif op == "cut":                        # the file ends mid-line, no final line end
            keep = draw(st.integers(0, len(data[i])))
            data = data[:i] + [data[i][:keep]]
            end = ""
    text = "\n".join(data) + end
    return text.encode("latin-1"), times, vals, n


def _originals(times, vals):
    return {(float(t), *map(float, v)) for t, v in zip(times, vals, strict=True)}


@SETTINGS
@given(case=corrupted(), lenient=st.booleans())
def test_corrupted_csv_gives_an_error_or_exact_samples(tmp_path_factory, case, lenient):
    raw, times, vals, n = case
    path = tmp_path_factory.mktemp("c") / "in.csv"
    path.write_bytes(raw)
    policies = dict(on_bad_line="skip", on_unsorted="sort", on_duplicate="drop",
                    on_gap="split") if lenient else {}
    try:
        val = load_imu(path, **policies)
    except InscompError as exc:
        message = str(exc)
        assert message and "\n" not in message   # one clear line
        return
    known = _originals(times, vals)
    truncated_warning = any("may be truncated" in w for w in val.warnings)
    for k, seg in enumerate(val.segments):
        assert np.all(np.diff(seg.time) > 0)
        for j in range(seg.n):
            sample = (float(seg.time[j]), *map(float, seg.f_b[j]))
            last = k == len(val.segments) - 1 and j == seg.n - 1
            assert sample in known or (last and truncated_warning), \
                f"sample {sample} is not in the file written, notes {val.notes}"


def test_a_cut_inside_the_last_number_is_warned_about(tmp_path):
    p = tmp_path / "in.csv"
    p.write_text("time,ax\n0.00,1.25\n0.01,1.25\n0.02,1.2")        # was 1.25
    val = load_imu(p)
    assert val.record.f_b[-1, 0] == 1.2
    assert val.warnings == ["in.csv does not end with a line end: its last line (line 4) may "
                            "be truncated"]


@pytest.mark.parametrize("junk,message", [
    (b"\x00", r"column 'ay': expected a number, got '.*\\x00.*' at line 4"),
    (b"\xff", "column 'ay': expected a number, got '0.\ufffd25' at line 4"),
    (b"\r", r"column '(ay|az)': expected a finite number, got nan at line (4|5)"),
])
def test_examples_of_garbage(tmp_path, junk, message):
    lines = [b"time,ax,ay,az"] + [f"{i / 100:.2f},0.5,0.25,-1.5".encode() for i in range(6)]
    lines[3] = lines[3].replace(b",0.25", b",0." + junk + b"25")
    p = tmp_path / "in.csv"
    p.write_bytes(b"\n".join(lines) + b"\n")
    with pytest.raises(InscompError, match=message):
        load_imu(p)
