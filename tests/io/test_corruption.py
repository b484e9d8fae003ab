"""Property tests: valid records survive write/read; corrupted CSVs never pass as wrong numbers.

Corruptions: truncated lines (cut before their last delimiter), garbage bytes inserted,
rows shuffled, a line duplicated or deleted, the file cut at any byte. Each corrupted file
is read twice, with the strict defaults and with every repair policy on; the outcome must
be an :class:`InputError` (a one-line message), or samples that are exactly samples of the
original file (bit for bit, in time order) -- never a traceback, never a wrong number.
And nothing valid is lost: lines damaged so that they lose the file's field count, read with
``on_bad_line="skip"``, leave every other line a sample at its line number with its exact
values.

Not tested, because no reader can tell them from data: bytes that form another valid
number (digits, a sign, a decimal point or an exponent inserted inside a number), and a
cut inside the last number of a file that then lacks its final line end -- which the
reader warns about ("may be truncated"), checked here.
"""

import gzip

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


# ---- a lenient read loses nothing valid ----------------------------------------------------

#: characters of junk: text (binary bytes make the file refused as binary, an error: the test
#: above), never a line end, the delimiter or a quote (a quote opening a field is the known
#: defect below)
JUNK = "".join(chr(c) for c in range(32, 127) if chr(c) not in ',"') + "\t°µé€"


@st.composite
def damaged_lines(draw):
    """A clean CSV (header and 6 to 30 rows) and a copy of it in which up to a third of the
    rows are damaged so that they no longer have the file's 4 fields -- cut before their last
    delimiter, given an extra field, replaced by junk or a blank line, or junk or blank lines
    put between them -- possibly with the file ending inside its cut last line.

    Returns (bytes of the copy, {file line: the clean row it holds}, clean values (n, 4)).
    """
    n = draw(st.integers(6, 30))
    vals = draw(arrays(np.float64, (n, 3), elements=finite))
    times = np.arange(n) * 0.01                          # s, as the file's text 0.00, 0.01, ...
    rows = [f"{t:.2f},{a!r},{b!r},{c!r}".encode() for t, (a, b, c) in
            zip(times, vals.tolist(), strict=True)]
    bad = draw(st.lists(st.integers(0, n - 1), min_size=1, max_size=n // 3, unique=True))
    junk = st.text(JUNK, min_size=1, max_size=12).map(str.encode)
    lines, held = [b"time,ax,ay,az"], {}
    for j, row in enumerate(rows):
        if j in bad:
            kind = draw(st.sampled_from(["cut", "extra field", "junk", "blank", "junk between",
                                         "blank between"]))
            if kind == "cut":                            # a truncated line
                lines.append(row[:draw(st.integers(0, row.rfind(b",")))])
                continue
            if kind == "extra field":                    # a value glued on (x: never empty)
                lines.append(row + b",x" + draw(junk))
                continue
            if kind in ("junk", "blank"):                # the row overwritten
                lines.append(draw(junk) if kind == "junk" else b"")
                continue
            lines.append(draw(junk) if kind == "junk between" else b"")
        lines.append(row)
        held[len(lines)] = j                             # file lines count from 1
    last_cut = len(lines) not in held and draw(st.booleans())
    data = b"\n".join(lines) + (b"" if last_cut else b"\n")
    return data, held, np.column_stack([times, vals])


def _file_lines(rec) -> np.ndarray:
    """The file line of each sample of a record read from a table."""
    if rec.lines is not None:
        return np.asarray(rec.lines)
    return rec.row_offset + np.arange(rec.n)


@SETTINGS
@given(case=damaged_lines(), suffix=st.sampled_from([".csv", ".csv.gz"]))
def test_a_lenient_read_keeps_every_undamaged_line_exactly(tmp_path_factory, case, suffix):
    """Read with ``on_bad_line="skip"``, every line that was not damaged is a sample, at its
    line number, with the clean file's values bit for bit; no damaged line becomes a sample;
    and validation that fills the gaps leaves those samples as they are."""
    data, held, clean = case
    path = tmp_path_factory.mktemp("lenient") / f"in{suffix}"
    path.write_bytes(gzip.compress(data) if suffix.endswith(".gz") else data)
    rec = read_imu(path, on_bad_line="skip")
    lines = _file_lines(rec)
    assert lines.tolist() == sorted(held), rec.read_notes      # nothing dropped, nothing added
    want = clean[[held[ln] for ln in lines.tolist()]]
    np.testing.assert_array_equal(rec.time, want[:, 0])        # bit for bit
    np.testing.assert_array_equal(rec.f_b, want[:, 1:])
    if len(clean) > 3 * (len(clean) - len(held)) + 1:
        # most steps still 0.01 s, so that it stays the nominal step (the median) and the
        # missing rows are gaps to fill
        val = load_imu(path, on_bad_line="skip", on_gap="interpolate")
        (seg,), (keep,) = val.segments, val.keep
        np.testing.assert_array_equal(seg.time[keep], rec.time)
        np.testing.assert_array_equal(seg.f_b[keep], rec.f_b)


def test_a_junk_line_opening_a_quote_loses_no_valid_line(tmp_path):
    rows = ["time,ax,ay,az"] + [f"{i / 100:.2f},{i}.5,-{i}.25,{2 * i}.0" for i in range(12)]
    p = tmp_path / "in.csv"
    p.write_text("\n".join(rows[:4] + ['"junk'] + rows[4:]) + "\n")
    rec = read_imu(p, on_bad_line="skip")
    assert rec.n == 12                                  # all 12 rows; the junk line skipped
    np.testing.assert_array_equal(rec.f_b[:, 0], np.arange(12) + 0.5)
    with pytest.raises(InscompError, match=r"line 5: expected delimited fields, got a quote"):
        read_imu(p)                                     # strict: refused, naming the line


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
