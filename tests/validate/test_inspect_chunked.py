"""inscomp inspect of a large table, read in chunks, says what the whole-table path says."""

import gzip

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import inscomp.validate.inspect as insp
import inscomp.validate.survey as survey
from inscomp._spill import median_of_blocks
from inscomp.errors import InputError
from inscomp.validate import inspect_file
from inscomp.validate.survey import ClipStream, TimeSpill
from inscomp.validate.timebase import summarize_time

DEG = np.pi / 180.0


def _record(rng, n, *, g_unit, deg_s, z, clip, rest):
    """f (n, 3) and w (n, 3): at rest for the first ``rest`` samples, then moving."""
    f = rng.normal(0, 0.002, (n, 3)) * (9.80665 if not g_unit else 1.0)
    f[:, 2] += z * (1.0 if g_unit else 9.80665)
    w = rng.normal(0, 0.001, (n, 3)) + [0.004, -0.004, 0.003]
    move = np.arange(n) >= rest
    f[move, 0] += 0.5 * np.sin(np.arange(move.sum()) / 7.0)
    w[move, 2] += 1.0 * np.sin(np.arange(move.sum()) / 11.0)
    if deg_s:
        w = w / DEG
    if clip:
        lim = 0.3 if g_unit else 3.0
        f[:, 0] = np.clip(f[:, 0], -lim, lim)
    return f, w


@st.composite
def _tables(draw):
    n = draw(st.integers(30, 2500))
    seed = draw(st.integers(0, 2**16))
    rng = np.random.default_rng(seed)
    ms = draw(st.booleans())
    t = np.arange(n) * 0.01 + draw(st.sampled_from([0.0, 1000.0, 1.7e9]))
    if draw(st.booleans()):
        t = t + rng.normal(0, draw(st.sampled_from([1e-5, 4e-3])), n)    # jitter
    for _ in range(draw(st.integers(0, 3))):                             # gaps, repeats, backs
        i = int(rng.integers(1, n))
        kind = draw(st.sampled_from(["gap", "dup", "back"]))
        if kind == "gap":
            t[i:] += 0.01 * int(rng.integers(1, 40))
        elif kind == "dup":
            t[i] = t[i - 1]
        else:
            t[i] = t[i - 1] - 0.005
    if ms:
        t = t * 1000.0
    f, w = _record(rng, n, g_unit=draw(st.booleans()), deg_s=draw(st.booleans()),
                   z=draw(st.sampled_from([-1.0, 1.0])), clip=draw(st.booleans()),
                   rest=draw(st.integers(0, n)))
    values = np.column_stack([t, f, w])
    for _ in range(draw(st.integers(0, 4))):                             # NaN anywhere
        values[int(rng.integers(0, n)), int(rng.integers(0, 7))] = np.nan
    layout = draw(st.sampled_from(["named", "plain", "headerless", "parquet", "gz", "iso",
                                   "iso_naive", "iso_parquet", "iso_text_parquet"]))
    if layout.startswith("iso"):
        values[~np.isfinite(values[:, 0]), 0] = 0.0     # an empty date-time: refused alike
    decimals = draw(st.sampled_from([4, 6, 9]))
    return values, layout, ms, decimals, draw(st.booleans())


def _write(path, values, layout, ms, decimals, bad_line):
    import pandas as pd

    names = ["t_ms" if ms else "time", "acc_x", "acc_y", "acc_z", "gyr_x", "gyr_y", "gyr_z"]
    if layout == "plain":
        names = ["time", "ax", "ay", "az", "gx", "gy", "gz"]
    stamps = None
    if layout.startswith("iso"):
        names[0] = "stamp"
        stamps = pd.to_datetime(np.round(values[:, 0] * (1e3 if not ms else 1.0) * 1e3),
                                unit="us", utc=layout != "iso_naive")
    if layout in ("parquet", "iso_parquet", "iso_text_parquet"):
        path = path.with_suffix(".parquet")
        cols = {c: values[:, j] for j, c in enumerate(names)}
        if layout == "iso_text_parquet":      # ISO text in a string column, with a zone
            cols["stamp"] = pa.array(stamps.strftime("%Y-%m-%dT%H:%M:%S.%f") + "Z")
        elif stamps is not None:
            cols["stamp"] = pa.array(stamps)
        pq.write_table(pa.table(cols), path, row_group_size=97)
        return path
    lines = [",".join("" if np.isnan(v) else f"{v:.{decimals}f}" for v in row) for row in values]
    if stamps is not None:
        text = stamps.strftime("%Y-%m-%dT%H:%M:%S.%f") + ("" if layout == "iso_naive" else "Z")
        lines = [",".join([stamp, *row.split(",")[1:]]) for stamp, row in zip(text, lines,
                                                                             strict=True)]
    if layout == "headerless":
        lines = [",".join(row.split(",")[1:] + row.split(",")[:1]) for row in lines]
    if bad_line and len(lines) > 10:
        lines[len(lines) // 2] = lines[len(lines) // 2].rsplit(",", 1)[0]
    text = ("" if layout == "headerless" else ",".join(names) + "\n") + "\n".join(lines) + "\n"
    if layout == "gz":
        path = path.with_suffix(".csv.gz")
        path.write_bytes(gzip.compress(text.encode()))
    else:
        path.write_text(text)
    return path


def _run(path, **kw):
    try:
        return inspect_file(path, **kw).as_dict()
    except InputError as exc:
        return f"error: {exc}"


def _both(monkeypatch, path, chunk, **kw):
    """(whole-table result, chunked result: the dict, or the error); fails where the chunked
    path fell back."""
    monkeypatch.setattr(insp, "STREAM_BYTES", 1 << 62)
    monkeypatch.setattr(insp, "STREAM_ROWS", 1 << 62)
    whole = _run(path, **kw)
    monkeypatch.setattr(insp, "STREAM_BYTES", 0)
    monkeypatch.setattr(insp, "STREAM_ROWS", 0)
    monkeypatch.setattr(insp, "_CHUNK_OPTIONS", {"block_bytes": chunk, "batch_rows": chunk})
    monkeypatch.setattr(survey, "_IN_MEMORY", 0)          # medians selected by their bits

    def no_whole(*a, **k):
        raise AssertionError("the chunked path fell back to the whole table")

    with monkeypatch.context() as m:
        m.setattr(insp, "_load_table", no_whole)
        chunked = _run(path, **kw)
    return whole, chunked


@settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                  HealthCheck.function_scoped_fixture])
@given(table=_tables(), chunk=st.sampled_from([7, 64, 300, 1024, 5000]))
def test_chunked_inspection_equals_the_whole_table(tmp_path, monkeypatch, table, chunk):
    values, layout, ms, decimals, bad_line = table
    path = _write(tmp_path / "imu.csv", values, layout, ms, decimals, bad_line)
    whole, chunked = _both(monkeypatch, path, chunk * (60 if layout != "parquet" else 1))
    assert chunked == whole


@pytest.mark.parametrize("opts", [
    dict(time_col="time", accel_cols=["ax,ay,-az"], accel_unit="g"),
    dict(gyro_cols=["gx", "gy", "gz"], gyro_unit="deg/s", time_unit="ms"),
    dict(profile="adis16405"),
])
def test_given_columns_units_and_profile(tmp_path, monkeypatch, opts):
    rng = np.random.default_rng(3)
    f, w = _record(rng, 3000, g_unit=False, deg_s=False, z=-1.0, clip=True, rest=1200)
    values = np.column_stack([np.arange(3000) * 0.01, f, w])
    path = _write(tmp_path / "imu.csv", values, "plain", False, 6, False)
    whole, chunked = _both(monkeypatch, path, 2000, **opts)
    assert chunked == whole


def test_text_in_a_used_column_is_read_whole(tmp_path, monkeypatch):
    """A column holding text among the used ones goes to the whole-table path, whose
    warning names it."""
    lines = [f"{i * 0.01:.2f},0.0,0.0,{'oops' if i == 40 else '-9.81'}" for i in range(400)]
    (tmp_path / "a.csv").write_text("time,ax,ay,az\n" + "\n".join(lines) + "\n")
    monkeypatch.setattr(insp, "STREAM_BYTES", 0)
    got = inspect_file(tmp_path / "a.csv")
    assert any("not numbers" in w and "'az'" in w for w in got.warnings)


def test_time_spill_summary_equals_summarize_time(tmp_path):
    rng = np.random.default_rng(0)
    for trial in range(40):
        n = int(rng.integers(0, 3000))
        t = np.cumsum(rng.choice([0.01, 0.01, 0.01, 0.0, -0.02, 0.05, 0.0101], n))
        t[rng.random(n) < 0.02] = np.nan
        factor = [1.0, 1e-3][trial % 2]
        spill = TimeSpill(folder=tmp_path)
        for part in np.array_split(t, int(rng.integers(1, 9))):
            spill.push(part)
        assert spill.summary(factor) == summarize_time(t * factor)
        spill.close()


def test_median_of_blocks_is_numpys_median():
    rng = np.random.default_rng(1)
    for trial in range(200):
        n = int(rng.integers(1, 2000))
        x = [rng.normal(size=n), np.round(rng.normal(size=n), 2),
             rng.choice([-0.0, 0.0, 1e-300, -1e-300, 5.0, -7.5], size=n)][trial % 3]
        parts = np.array_split(x, int(rng.integers(1, 6)))
        assert median_of_blocks(lambda parts=parts: iter(parts), n) == np.median(x)


def test_clip_stream_counts_plateaus_across_chunks():
    from inscomp.validate.inspect import _clipping

    rng = np.random.default_rng(2)
    for _ in range(100):
        v = np.clip(rng.normal(0, 1, int(rng.integers(5, 400))), -1.2, 1.2)
        v[rng.random(v.size) < 0.05] = np.nan
        finite = v[np.isfinite(v)]
        clip = ClipStream(finite.size, float(finite.min()), float(finite.max()))
        for part in np.array_split(v, int(rng.integers(1, 12))):
            clip.push(part)
        assert clip.result() == _clipping(v)


@pytest.mark.parametrize("fmt", ["csv", "parquet"])
def test_empty_time_and_empty_unused_text_are_counted_alike(tmp_path, monkeypatch, fmt):
    """An empty time (the column given or not) is counted, and an empty field of a text
    column that is not used is no reason to refuse the file, on both paths."""
    n = 400
    t = np.arange(n) * 0.01
    f = np.tile([0.0, 0.0, -9.81], (n, 1)) + np.random.default_rng(0).normal(0, 1e-3, (n, 3))
    status = np.array(["ok"] * n, dtype=object)
    status[30] = None
    tt = t.copy()
    tt[20] = np.nan
    path = tmp_path / f"a.{fmt}"
    if fmt == "parquet":
        pq.write_table(pa.table({"time": tt, "ax": f[:, 0], "ay": f[:, 1], "az": f[:, 2],
                                 "status": pa.array(list(status), pa.string())}), path)
    else:
        rows = [f"{'' if np.isnan(a) else f'{a:.2f}'},{x:.5f},{y:.5f},{z:.5f},{s or ''}"
                for a, (x, y, z), s in zip(tt, f, status, strict=True)]
        path.write_text("time,ax,ay,az,status\n" + "\n".join(rows) + "\n")
    for kw in ({}, {"time_col": "time"}):
        whole, chunked = _both(monkeypatch, path, 1000, **kw)
        assert chunked == whole
        assert whole["time"]["non_finite"] == 1
        assert whole["columns"] == ["time", "ax", "ay", "az", "status"]


def test_spread_windows_equal_the_windows_gathered_whole():
    from inscomp.validate.stationary import _window_stats
    from inscomp.validate.survey import SpreadWindows

    rng = np.random.default_rng(5)
    for _ in range(30):
        n, w = int(rng.integers(50, 3000)), int(rng.integers(8, 40))
        x = {c: rng.normal(size=n) for c in "abcd"}
        m = min(n // w, int(rng.integers(1, 60)))
        starts = np.linspace(0, n - w, m).astype(np.int64) if m > 1 else np.zeros(1, np.int64)
        starts = np.unique(starts)
        starts = starts[np.r_[True, np.diff(starts) >= w]]      # not overlapping
        groups = [("a", "b", "c"), ("b", "c", "d")]
        win = SpreadWindows(starts, w, groups)
        cuts = np.sort(rng.integers(0, n, int(rng.integers(0, 8))))
        for lo, hi in zip(np.r_[0, cuts], np.r_[cuts, n], strict=True):
            win.push(int(lo), {c: v[lo:hi] for c, v in x.items()}, int(hi - lo))
        for g in groups:
            blocks = np.stack([x[c] for c in g], axis=1)[starts[:, None] + np.arange(w)]
            mean, std, _ = _window_stats(blocks, None)
            got_mean, got_std = win.stats(g)
            assert np.array_equal(got_mean, mean) and np.array_equal(got_std, std)


def test_a_zone_aware_timestamp_read_in_chunks_in_a_fresh_interpreter(tmp_path):
    """A Parquet time column with a zone goes through the chunked reader's zone check, which
    needs pyarrow.compute: a fresh interpreter (where nothing else has loaded it) inspects
    the file in chunks as it does whole."""
    import subprocess
    import sys

    import pandas as pd

    n = 3000
    stamps = pd.date_range("2026-03-29T00:00:00", periods=n, freq="10ms", tz="Europe/Oslo")
    rng = np.random.default_rng(1)
    pq.write_table(pa.table({"stamp": pa.array(stamps), "ax": rng.normal(0, 1e-3, n),
                             "ay": rng.normal(0, 1e-3, n), "az": -9.81 + rng.normal(0, 1e-3, n)}),
                   tmp_path / "z.parquet")
    script = ("import json, sys\n"
              "import inscomp.validate.inspect as I\n"
              "from inscomp.validate import inspect_file\n"
              "I.STREAM_BYTES = I.STREAM_ROWS = 0 if sys.argv[2] == 'chunked' else 1 << 62\n"
              "def whole(*a, **k):\n"
              "    raise SystemExit('fell back to the whole table')\n"
              "if sys.argv[2] == 'chunked':\n"
              "    I._load_table = whole\n"
              "print(json.dumps(inspect_file(sys.argv[1]).as_dict()))\n")
    got = {}
    for path in ("chunked", "whole"):
        r = subprocess.run([sys.executable, "-c", script, str(tmp_path / "z.parquet"), path],
                           capture_output=True, text=True)
        assert r.returncode == 0, r.stderr[-2000:]
        got[path] = r.stdout
    assert got["chunked"] == got["whole"]


def test_a_table_whose_every_row_is_malformed_is_refused_alike(tmp_path, monkeypatch):
    (tmp_path / "a.csv").write_text("time,ax,ay,az\n0.0,1\n0.01,2\n")
    monkeypatch.setattr(insp, "STREAM_BYTES", 1 << 62)
    whole = _run(tmp_path / "a.csv")
    monkeypatch.setattr(insp, "STREAM_BYTES", 0)
    assert _run(tmp_path / "a.csv") == whole
    assert whole.startswith("error:") and "expected data rows" in whole


@pytest.mark.parametrize("zone", ["Z", "+02:00", ""])
def test_iso_text_in_a_parquet_string_column_is_read_as_date_times(tmp_path, monkeypatch,
                                                                   zone):
    """ISO date-times stored as text in Parquet are read as the same text in a CSV file is
    (and as ``process`` reads them: by the first value), on both paths; they were counted
    as 3000 non-finite times."""
    import pandas as pd

    rng = np.random.default_rng(5)
    f, w = _record(rng, 3000, g_unit=False, deg_s=False, z=-1.0, clip=False, rest=1000)
    stamps = pd.to_datetime(1_767_225_600_000_000 + np.arange(3000) * 10_000, unit="us")
    text = list(stamps.strftime("%Y-%m-%dT%H:%M:%S.%f") + zone)
    cols = {"stamp": pa.array(text)} | {c: f[:, j] for j, c in enumerate(["ax", "ay", "az"])}
    pq.write_table(pa.table(cols), tmp_path / "s.parquet", row_group_size=500)
    csv = tmp_path / "s.csv"
    csv.write_text("stamp,ax,ay,az\n" + "\n".join(
        f"{s},{a:.17g},{b:.17g},{c:.17g}" for s, (a, b, c) in zip(text, f, strict=True)) + "\n")
    whole, chunked = _both(monkeypatch, tmp_path / "s.parquet", 700)
    assert chunked == whole
    assert whole["time"]["non_finite"] == 0
    assert whole["time"]["unit"] == "iso"
    # seconds since 1970 as float64 step by 2.4e-7 s: a 10 ms step reads to 1e-5 of itself
    assert abs(whole["time"]["rate_hz"] - 100.0) < 1e-3           # Hz
    from_csv, _ = _both(monkeypatch, csv, 50_000)
    assert whole["time"] == from_csv["time"]
