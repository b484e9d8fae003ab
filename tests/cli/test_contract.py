"""The contract of every command on bad input and random options (issue 8).

Whatever a user gives -- a damaged file, an impossible setting, an output path that is an input
or a folder of theirs -- a command ends with

- exit code 0, or 2 with one line ``inscomp: error: ...`` (never 1, the code of a bug);
- no traceback, no raw Python warning, no internals (numpy reprs, temporary ``.part`` names,
  object reprs) on stderr;
- every input file byte-identical, and no file in the working folder but the inputs unless the
  exit code is 0 (nothing half-written, no temporary file left behind).

The corrupt inputs and the options are drawn by hypothesis; each command is run in-process
through the real entry point :func:`inscomp.cli.main` (the ``cli`` fixture).
``INSCOMP_FUZZ_EXAMPLES`` raises the number of examples for a longer hunt (CI runs the bounded
default).
"""

from __future__ import annotations

import contextlib
import gzip
import hashlib
import io
import os
import re
import shutil
import tempfile
from functools import cache
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

EXAMPLES = int(os.environ.get("INSCOMP_FUZZ_EXAMPLES", "25"))
FUZZ = settings(max_examples=EXAMPLES, deadline=None,
                derandomize="INSCOMP_FUZZ_EXAMPLES" not in os.environ,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])

_INTERNALS = re.compile(r"Traceback|\w+Warning:|np\.float|np\.int|\.part\b|object at 0x|"
                        r"\bAborted!|File \"")


def _digest(folder: Path) -> dict:
    """Every file under ``folder`` (hidden ones too) and the hash of its bytes."""
    out = {}
    for root, _, files in os.walk(folder):
        for name in files:
            p = Path(root, name)
            out[p.relative_to(folder).as_posix()] = hashlib.sha256(p.read_bytes()).hexdigest()
    return out


def check_contract(cli, work: Path, args) -> tuple[int, str]:
    """Run ``inscomp ARGS`` (``cli``: the fixture) on files in ``work`` and assert the
    contract; returns (code, stderr)."""
    before = _digest(work)
    code, _, err = cli(*args)
    after = _digest(work)
    assert code in (0, 2), f"exit {code} for {args}:\n{err}"
    assert not _INTERNALS.search(err), f"internals on stderr for {args}:\n{err}"
    if code == 2:
        lines = [ln for ln in err.splitlines() if ln.startswith("inscomp: error:")]
        usage = "Error:" in err and "Usage:" in err          # typer's own usage errors
        assert len(lines) == 1 or usage, f"expected one error line for {args}:\n{err}"
    for name, digest in before.items():
        assert after.get(name) == digest, f"input {name} changed or vanished for {args}"
    new = set(after) - set(before)
    if code != 0:
        assert not new, f"files left behind by a failed run {args}: {sorted(new)}\n{err}"
    assert not [n for n in new if n.endswith(".part")], f"temporary files left: {sorted(new)}"
    return code, err


# ---- the inputs ------------------------------------------------------------------------------

@cache
def _base_rows(n: int = 2000, gyro: bool = False) -> bytes:
    """A clean CSV: 20 s at 100 Hz of a noisy 0.5 Hz oscillation on three axes (and gyros)."""
    rng = np.random.default_rng(8)
    t = np.arange(n) * 0.01
    a = (0.4 * np.sin(2 * np.pi * 0.5 * t)[:, None] + [0.1, -0.2, -9.8]
         + 0.02 * rng.standard_normal((n, 3)))
    cols = ["time", "ax", "ay", "az"] + (["gx", "gy", "gz"] if gyro else [])
    vals = [t, *a.T] + ([*(0.001 * rng.standard_normal((3, n)))] if gyro else [])
    lines = [",".join(cols)] + [",".join(f"{v[i]:.6g}" if j else f"{v[i]:.2f}"
                                         for j, v in enumerate(vals))
                                for i in range(n)]
    return ("\n".join(lines) + "\n").encode()


def _corrupt(data: bytes, kind: str, pos: float, byte: int) -> bytes:
    lines = data.split(b"\n")
    i = 1 + int(pos * (len(lines) - 3))
    if kind == "clean":
        return data
    if kind == "truncate":
        return data[: int(pos * len(data))]
    if kind == "byte":
        k = int(pos * (len(data) - 1))
        return data[:k] + bytes([byte]) + data[k + 1:]
    if kind == "nul":
        k = int(pos * (len(data) - 1))
        return data[:k] + b"\x00" * 8 + data[k:]
    if kind == "duplicate_line":
        return b"\n".join(lines[: i + 1] + [lines[i]] + lines[i + 1:])
    if kind == "swap_lines":
        lines[i], lines[i + 1] = lines[i + 1], lines[i]
        return b"\n".join(lines)
    if kind == "drop_line":
        return b"\n".join(lines[:i] + lines[i + 1:])
    if kind == "bom":
        return b"\xef\xbb\xbf" + data
    if kind == "trailing_comma":
        return b"\n".join(ln + b"," if ln else ln for ln in lines)
    if kind == "comma_space":
        return data.replace(b",", b", ")
    if kind == "empty_field":
        fields = lines[i].split(b",")
        fields[1 + byte % (len(fields) - 1)] = b""
        lines[i] = b",".join(fields)
        return b"\n".join(lines)
    if kind == "text_field":
        fields = lines[i].split(b",")
        fields[byte % len(fields)] = [b"nan", b"inf", b"x", b"1e999", b"--", b'"3"'][byte % 6]
        lines[i] = b",".join(fields)
        return b"\n".join(lines)
    if kind == "duplicate_header":
        lines[0] = lines[0].replace(b"ay", b"ax")
        return b"\n".join(lines)
    if kind == "quoted_header":
        lines[0] = b",".join(b'"' + f + b'"' for f in lines[0].split(b","))
        return b"\n".join(lines)
    if kind == "time_jump":
        fields = lines[i].split(b",")
        fields[0] = [b"1e6", b"-5", b"0", b"1e300"][byte % 4]
        lines[i] = b",".join(fields)
        return b"\n".join(lines)
    if kind == "crlf":
        return data.replace(b"\n", b"\r\n")
    if kind == "header_only":
        return lines[0] + b"\n"
    if kind == "empty":
        return b""
    raise AssertionError(kind)


CORRUPTIONS = ["clean", "truncate", "byte", "nul", "duplicate_line", "swap_lines", "drop_line",
               "bom", "trailing_comma", "comma_space", "empty_field", "text_field",
               "duplicate_header", "quoted_header", "time_jump", "crlf", "header_only", "empty"]


class Input(tuple):
    """A drawn input file, shown by how it was made (not by its bytes) when a test fails."""

    def __new__(cls, name, data, how):
        obj = super().__new__(cls, (name, data))
        obj.how = how
        return obj

    def __repr__(self):
        return f"Input({self[0]!r}, {self.how})"


@st.composite
def csv_input(draw, gyro: bool = False):
    """(file name, bytes) of a possibly corrupt CSV, plain or gzip (maybe truncated)."""
    kind = draw(st.sampled_from(CORRUPTIONS))
    pos, byte = draw(st.floats(0, 1)), draw(st.integers(0, 255))
    data = _corrupt(_base_rows(gyro=gyro), kind, pos, byte)
    packing = draw(st.sampled_from(["csv", "csv", "csv", "gz", "gz-truncated"]))
    how = f"{kind} at {pos:.3f} (byte {byte}), {packing}"
    if packing == "csv":
        return Input("rec.csv", data, how)
    packed = gzip.compress(data)
    if packing == "gz-truncated":
        cut = draw(st.floats(0.1, 0.95))
        packed = packed[: max(1, int(cut * len(packed)))]
        how += f" at {cut:.2f}"
    return Input("rec.csv.gz", packed, how)


@st.composite
def parquet_input(draw):
    """(file name, bytes) of a Parquet file with an odd column type."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    n = 1500
    t = np.arange(n) * 0.01
    rng = np.random.default_rng(draw(st.integers(0, 3)))
    a = 0.3 * np.sin(2 * np.pi * 0.4 * t)[:, None] + 0.02 * rng.standard_normal((n, 3))
    kind = draw(st.sampled_from(["float", "string", "nullable", "tz", "naive", "int_ns",
                                 "dictionary", "float32", "large_string_time"]))
    cols = {"time": pa.array(t), "ax": pa.array(a[:, 0]), "ay": pa.array(a[:, 1]),
            "az": pa.array(a[:, 2])}
    if kind == "string":
        cols["ay"] = pa.array([f"{v:.6g}" for v in a[:, 1]])
    elif kind == "nullable":
        vals = a[:, 2].tolist()
        vals[draw(st.integers(0, n - 1))] = None
        cols["az"] = pa.array(vals, type=pa.float64())
    elif kind in ("tz", "naive", "int_ns"):
        ns = (1_700_000_000 * 10**9 + np.arange(n) * 10_000_000).astype("int64")
        if kind == "int_ns":
            cols["time"] = pa.array(ns)
        else:
            cols["time"] = pa.array(
                ns, type=pa.timestamp("ns", tz="Europe/Berlin" if kind == "tz" else None))
    elif kind == "dictionary":
        cols["ax"] = pa.array(np.round(a[:, 0], 1)).dictionary_encode()
    elif kind == "float32":
        cols["ax"] = pa.array(a[:, 0].astype(np.float32))
    elif kind == "large_string_time":
        cols["time"] = pa.array([f"{v:.2f}" for v in t], type=pa.large_string())
    buf = io.BytesIO()
    pq.write_table(pa.table(cols), buf)
    return Input("rec.parquet", buf.getvalue(), kind)


# ---- options ---------------------------------------------------------------------------------

_NUMBER = st.sampled_from(["-1", "0", "1e-12", "0.2", "0.5", "3", "49.99", "50", "80", "1e9", "nan",
                           "inf", "abc", ""])


@st.composite
def input_options(draw):
    """Random choices of the common input options (valid and invalid)."""
    args = []
    if draw(st.booleans()):
        args += ["--accel-cols", draw(st.sampled_from(["ax,ay,az", "ax", "z=az", "-az", "ax,ax,ax",
                                                       "z=time", "q=ax", "ax,ay,az,ax", ",",
                                                       "missing"]))]
    if draw(st.booleans()):
        args += ["--on-gap", draw(st.sampled_from(["error", "interpolate", "split", "bogus"]))]
        if draw(st.booleans()):
            args += ["--max-fill-s", draw(_NUMBER)]
    for opt, choices in (("--time-unit", ["s", "ms", "ns", "iso", "fortnights"]),
                         ("--accel-unit", ["m/s2", "g", "mg", "counts", "furlong"]),
                         ("--on-unsorted", ["error", "sort"]),
                         ("--on-duplicate", ["error", "drop"]),
                         ("--on-jitter", ["error", "nominal"]),
                         ("--on-bad-line", ["error", "skip"]),
                         ("--on-repeat", ["keep", "drop"])):
        if draw(st.integers(0, 4)) == 0:
            args += [opt, draw(st.sampled_from(choices))]
    if draw(st.integers(0, 5)) == 0:
        args += ["--time-offset-s", draw(_NUMBER)]
    return args


def _workdir() -> Path:
    return Path(tempfile.mkdtemp(prefix="inscomp-contract-"))


@contextlib.contextmanager
def workdir():
    d = _workdir()
    try:
        yield d
    finally:
        shutil.rmtree(d, ignore_errors=True)


def _outputs(draw, work: Path, name: str, suffix: str) -> Path:
    """An output path: usually new, sometimes an input, a user's folder or a missing folder."""
    kind = draw(st.sampled_from(["new", "new", "new", "input", "folder", "missing_parent"]))
    if kind == "input":
        return work / name
    if kind == "folder":
        (work / "mine").mkdir(exist_ok=True)
        (work / "mine" / "notes.txt").write_text("my notes\n")
        return work / "mine"
    if kind == "missing_parent":
        return work / "nowhere" / f"out{suffix}"
    return work / f"out{suffix}"


# ---- the properties --------------------------------------------------------------------------

@FUZZ
@given(data=st.data())
def test_process_contract(cli, data):
    with workdir() as work:
        name, raw = data.draw(st.one_of(csv_input(), parquet_input()))
        (work / name).write_bytes(raw)
        args = ["process", work / name, "--method",
                data.draw(st.sampled_from(["none", "constant", "periodic-thesis", "periodic",
                                           "bogus"]))]
        args += ["--out", _outputs(data.draw, work, name,
                                   data.draw(st.sampled_from([".csv", ".parquet"])))]
        args += data.draw(input_options())
        if data.draw(st.integers(0, 3)) == 0:
            args += ["--f0-hz", data.draw(_NUMBER)]
        if data.draw(st.integers(0, 4)) == 0:
            args += ["--band",
                     data.draw(st.sampled_from(["0.1:2", "2:0.1", "0:0", "x", "0.1:1e9", "-1:1"]))]
        if data.draw(st.integers(0, 4)) == 0:
            args += ["--online"]
        if data.draw(st.integers(0, 5)) == 0:
            kind = data.draw(st.sampled_from(["new", "input_folder", "user_folder", "same_as_out"]))
            rep = {"new": work / "rep", "input_folder": work, "user_folder": work / "mine",
                   "same_as_out": Path(args[args.index("--out") + 1])}[kind]
            if kind == "user_folder":
                rep.mkdir(exist_ok=True)
                (rep / "notes.txt").write_text("mine\n")
            args += ["--report", rep]
        check_contract(cli, work, args)


@FUZZ
@given(data=st.data())
def test_calibrate_and_spectrum_contract(cli, data):
    with workdir() as work:
        name, raw = data.draw(st.one_of(csv_input(), parquet_input()))
        (work / name).write_bytes(raw)
        if data.draw(st.booleans()):
            args = ["calibrate", work / name, "--out", _outputs(data.draw, work, name, ".json")]
            if data.draw(st.booleans()):
                args += ["--segment", data.draw(st.sampled_from(["0:10", "5:", ":", "10:5", "0:1e9",
                                                                 "50:60", "a:b", "0:2", "-1:3"]))]
            if data.draw(st.integers(0, 3)) == 0:
                args += ["--kalman-model",
                         data.draw(st.sampled_from(["random-walk", "constant-jerk", "foo"]))]
            if data.draw(st.integers(0, 3)) == 0:
                args += ["--cutoff-hz", data.draw(_NUMBER)]
            if data.draw(st.integers(0, 4)) == 0:
                args += ["--rule", data.draw(st.sampled_from(["simpson", "rectangular", "euler"]))]
        else:
            args = ["spectrum", work / name]
            if data.draw(st.booleans()):
                args += ["--json"]
            if data.draw(st.booleans()):
                args += ["--band",
                         data.draw(st.sampled_from(["0.1:2", "2:0.1", "0:0", "x", "0.1:1e9"]))]
        args += data.draw(input_options())
        check_contract(cli, work, args)


@FUZZ
@given(data=st.data())
def test_inspect_and_convert_contract(cli, data):
    with workdir() as work:
        name, raw = data.draw(st.one_of(csv_input(gyro=True), parquet_input()))
        (work / name).write_bytes(raw)
        if data.draw(st.booleans()):
            args = ["inspect", work / name] + (["--json"] if data.draw(st.booleans()) else [])
        else:
            args = ["convert", work / name, "--out",
                    _outputs(data.draw, work, name,
                             data.draw(st.sampled_from([".csv", ".csv.gz", ".parquet"])))]
            if data.draw(st.booleans()):
                args += ["--gyro-cols",
                         data.draw(st.sampled_from(["gx,gy,gz", "gx", "gx,gx,gx", "none"]))]
            if data.draw(st.integers(0, 3)) == 0:
                args += ["--format",
                         data.draw(st.sampled_from(["auto", "table", "nmea", "ubx", "pos", "xml"]))]
        check_contract(cli, work, args)


@FUZZ
@given(data=st.data())
def test_allan_contract(cli, data):
    with workdir() as work:
        name, raw = data.draw(csv_input(gyro=True))
        (work / name).write_bytes(raw)
        args = ["allan", work / name]
        if data.draw(st.booleans()):
            args += ["--gyro-cols", data.draw(st.sampled_from(["gx,gy,gz", "gx,gy", "gx,gx,gx"]))]
        if data.draw(st.booleans()):
            args += ["--json"]
        if data.draw(st.integers(0, 3)) == 0:
            args += ["--profile",
                     data.draw(st.sampled_from(["adis16405", "nonesuch", str(work / name)])),
                     "--profile-out", _outputs(data.draw, work, name, ".toml")]
        check_contract(cli, work, args)


@FUZZ
@given(data=st.data())
def test_waves_contract(cli, data):
    with workdir() as work:
        name, raw = data.draw(st.one_of(csv_input(gyro=data.draw(st.booleans())),
                                        parquet_input()))
        (work / name).write_bytes(raw)
        args = ["waves", work / name, "--window-s",
                data.draw(st.sampled_from(["5", "8", "10", "20", "1200", "0", "-1", "abc"]))]
        if data.draw(st.booleans()):
            args += ["--band", data.draw(st.sampled_from(["0.2:2", "0.03:0.8", "2:0.2", "0.1:80",
                                                          "x", "-1:1"]))]
        if data.draw(st.integers(0, 2)) == 0:
            args += ["--overlap", data.draw(st.sampled_from(["0", "0.5", "1", "-0.1", "nan"]))]
        if data.draw(st.integers(0, 3)) == 0:
            args += ["--welch-segment-s", data.draw(_NUMBER)]
        if data.draw(st.integers(0, 3)) == 0:
            args += ["--f-low-hz", data.draw(_NUMBER)]
        if data.draw(st.integers(0, 3)) == 0:
            args += ["--segment", data.draw(st.sampled_from(["2:18", "5:", ":3", "9:1", "x"]))]
        if data.draw(st.integers(0, 3)) == 0:
            args += ["--input", data.draw(st.sampled_from(["auto", "motion", "accel", "imu",
                                                           "bogus"]))]
        if data.draw(st.integers(0, 4)) == 0:
            args += ["--direction", data.draw(st.sampled_from(["true", "vessel", "none", "up"]))]
        args += data.draw(input_options())
        if data.draw(st.booleans()):
            args += ["--out", _outputs(data.draw, work, name, ".csv")]
        if data.draw(st.booleans()):
            args += ["--spectra", _outputs(data.draw, work, name,
                                           data.draw(st.sampled_from([".nc", ".txt"])))]
        if data.draw(st.integers(0, 3)) == 0:
            kind = data.draw(st.sampled_from(["new", "input_folder", "user_folder"]))
            rep = {"new": work / "rep", "input_folder": work, "user_folder": work / "mine"}[kind]
            if kind == "user_folder":
                rep.mkdir(exist_ok=True)
                (rep / "notes.txt").write_text("mine\n")
            args += ["--report", rep]
        check_contract(cli, work, args + ["-q"])


@FUZZ
@given(data=st.data())
def test_motion_contract(cli, data):
    with workdir() as work:
        name, raw = data.draw(st.one_of(csv_input(gyro=True), csv_input(gyro=False)))
        (work / name).write_bytes(raw)
        args = ["motion", "--imu", work / name,
                "--out", _outputs(data.draw, work, name, data.draw(st.sampled_from(
                    [".csv", ".parquet"])))]
        if data.draw(st.booleans()):
            args += ["--mode", data.draw(st.sampled_from(["realtime", "delayed", "later"]))]
        if data.draw(st.integers(0, 2)) == 0:
            args += ["--attitude", data.draw(st.sampled_from(["vru", "vqf", "vqf-smoothed",
                                                              "kalman"]))]
        if data.draw(st.integers(0, 3)) == 0:
            args += ["--displacement", data.draw(st.sampled_from(["vru", "fft", "none"]))]
        if data.draw(st.integers(0, 2)) == 0:
            args += ["--lever-arm-m", data.draw(st.sampled_from(["0,0,0", "8,0,-4", "1,2",
                                                                 "a,b,c", "nan,0,0"]))]
        if data.draw(st.integers(0, 3)) == 0:
            args += ["--imu-frame", data.draw(st.sampled_from(["frd", "flu", "enu"]))]
        if data.draw(st.integers(0, 3)) == 0:
            args += ["--delay-s", data.draw(_NUMBER)]
        if data.draw(st.integers(0, 3)) == 0:
            args += ["--profile", data.draw(st.sampled_from(["industrial-mems", "cxl10lp3",
                                                             "nonesuch"]))]
        if data.draw(st.integers(0, 3)) == 0:
            args += ["--mag-cols", data.draw(st.sampled_from(["ax,ay,az", "mx,my", "q,r,s"]))]
        if data.draw(st.integers(0, 3)) == 0:
            kind = data.draw(st.sampled_from(["new", "input_folder", "user_folder"]))
            rep = {"new": work / "rep", "input_folder": work, "user_folder": work / "mine"}[kind]
            if kind == "user_folder":
                rep.mkdir(exist_ok=True)
                (rep / "notes.txt").write_text("mine\n")
            args += ["--report", rep]
        check_contract(cli, work, args + ["-q"])


@pytest.fixture(scope="module")
def nav_files(cli, tmp_path_factory) -> tuple[bytes, bytes]:
    """The first 60 s of the agv-terminal simulation: imu.csv and gnss.csv."""
    d = tmp_path_factory.mktemp("nav")
    code, _, err = cli("simulate", "agv-terminal", "--seed", "1", "--out", d / "sim", "-q")
    assert code == 0, err
    imu = (d / "sim" / "imu.csv").read_bytes().split(b"\n")
    gnss = (d / "sim" / "gnss.csv").read_bytes().split(b"\n")
    return b"\n".join(imu[:6001]) + b"\n", b"\n".join(gnss[:61]) + b"\n"


@settings(max_examples=max(4, EXAMPLES // 3), deadline=None,
          derandomize="INSCOMP_FUZZ_EXAMPLES" not in os.environ,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(data=st.data())
def test_navigate_contract(cli, nav_files, data):
    imu, gnss = nav_files
    with workdir() as work:
        kind = data.draw(st.sampled_from(CORRUPTIONS))
        which = data.draw(st.sampled_from(["imu", "gnss"]))
        pos, byte = data.draw(st.floats(0, 1)), data.draw(st.integers(0, 255))
        (work / "imu.csv").write_bytes(_corrupt(imu, kind, pos, byte) if which == "imu" else imu)
        (work / "gnss.csv").write_bytes(_corrupt(gnss, kind, pos, byte) if which == "gnss"
                                        else gnss)
        args = ["navigate", "--imu", work / "imu.csv", "--gnss", work / "gnss.csv",
                "--out", _outputs(data.draw, work, "imu.csv", ".csv"), "-q"]
        if data.draw(st.booleans()):
            args += ["--outage",
                     data.draw(st.sampled_from(["20:35", "35:20", "500:600", "-5:3", "x"]))]
        if data.draw(st.integers(0, 3)) == 0:
            args += ["--outage-every",
                     data.draw(st.sampled_from(["20:5", "1e-6:1e-6", "5:10", "15 every 30"]))]
        if data.draw(st.integers(0, 3)) == 0:
            args += ["--lever-arm-m",
                     data.draw(st.sampled_from(["0,0,0", "1,2", "a,b,c", "nan,0,0"]))]
        if data.draw(st.integers(0, 3)) == 0:
            args += ["--profile",
                     data.draw(st.sampled_from(["tactical", "nonesuch", str(work / "gnss.csv")]))]
        check_contract(cli, work, args)


# ---- the defects of issue 8, one by one (each failed before the fix) ------------------------

@pytest.fixture
def work(tmp_path):
    (tmp_path / "rec.csv").write_bytes(_base_rows())
    return tmp_path


@pytest.mark.posix                                          # a symlink and a hard link
@pytest.mark.parametrize("command", [
    ["process", "{rec}", "--method", "none", "--out", "{rec}"],
    ["process", "{rec}", "--method", "none", "--out", "{link}"],
    ["process", "{rec}", "--method", "none", "--out", "{hard}"],
    ["calibrate", "{rec}", "--out", "{rec}"],
    ["convert", "{rec}", "--out", "{link}"],
    ["spectrum", "{rec}"],   # writes nothing: must still leave the input alone
])
def test_an_output_equal_to_an_input_is_refused(work, cli, command):
    (work / "link.csv").symlink_to(work / "rec.csv")
    os.link(work / "rec.csv", work / "hard.csv")
    args = [a.format(rec=work / "rec.csv", link=work / "link.csv", hard=work / "hard.csv")
            for a in command]
    code, err = check_contract(cli, work, args)
    if command[0] != "spectrum":
        assert code == 2 and "is the input" in err and "nothing was written" in err


def test_an_output_equal_to_the_calibration_is_refused(work, cli):
    assert cli("calibrate", work / "rec.csv", "--out", work / "cal.json", "-q").code == 0
    code, err = check_contract(cli, work, ["process", work / "rec.csv", "--method", "constant",
                                           "--calibration", work / "cal.json", "--out",
                                           work / "cal.json"])
    assert code == 2 and "cal.json: is the input" in err


def test_a_report_folder_holding_the_input_is_refused_and_nothing_is_deleted(work, cli):
    """`process data/rec.csv --report data` deleted the input and the user's other files."""
    (work / "my-notes.txt").write_text("mine\n")
    code, err = check_contract(cli, work, ["process", work / "rec.csv", "--method", "none",
                                           "--out", work / "out.csv", "--report", work])
    assert code == 2 and "contains the input" in err


def test_a_report_folder_of_the_user_is_refused(work, cli):
    (work / "results").mkdir()
    (work / "results" / "thesis.pdf").write_bytes(b"%PDF")
    code, err = check_contract(cli, work, ["process", work / "rec.csv", "--method", "none",
                                           "--out", work / "out.csv", "--report",
                                           work / "results"])
    assert code == 2 and "inscomp did not make" in err


def test_a_report_folder_is_rewritten_only_while_it_holds_only_inscomps_files(work, cli):
    args = ["process", work / "rec.csv", "--method", "none", "--out", work / "out.csv", "--report",
            work / "rep", "-q"]
    assert cli(*args).code == 0
    first = (work / "rep" / "index.html").stat().st_ino
    assert cli(*args).code == 0                               # inscomp's own folder: replaced
    assert (work / "rep" / "index.html").stat().st_ino != first
    (work / "rep" / "my-figure.svg").write_text("<svg/>")
    code, err = check_contract(cli, work, args)
    assert code == 2 and "holds files inscomp did not write (my-figure.svg)" in err


def test_demo_does_not_turn_a_file_into_a_folder(work, cli):
    """`inscomp demo --out precious.txt` replaced the file by a folder."""
    (work / "precious.txt").write_text("precious\n")
    code, err = check_contract(cli, work, ["demo", "--out", work / "precious.txt"])
    assert code == 2 and "precious.txt: exists and is not a folder inscomp made" in err


def test_simulate_into_a_users_folder_is_refused(work, cli):
    (work / "data").mkdir()
    (work / "data" / "imu.csv").write_text("mine\n")
    code, err = check_contract(cli, work, ["simulate", "agv-terminal", "--out", work / "data"])
    assert code == 2 and "inscomp did not make" in err


def test_a_failed_report_leaves_no_output_file(work, cli, monkeypatch):
    """All outputs of a run appear together: a report that fails takes the CSV with it."""
    import inscomp.report.thesis as tr

    def broken(*a, **k):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(tr, "process_report", broken)
    code, err = check_contract(cli, work, ["process", work / "rec.csv", "--method", "none",
                                           "--out", work / "out.csv", "--report", work / "rep"])
    assert code == 2 and "No space left on device" in err
    assert not (work / "out.csv").exists()


@pytest.mark.parametrize("args, message", [
    (["calibrate", "{rec}", "--kalman-model", "foo", "--out", "{out}"], "Expected a Kalman model"),
    (["simulate", "thesis-stationary", "--seed", "-1", "--out", "{out}"],
     "greater than or equal to 0"),
    (["process", "{rec}", "--method", "periodic-thesis", "--f0-hz", "80", "--out", "{out}"],
     "below|between 0 and the Nyquist frequency 50 Hz"),
    (["process", "{rec}", "--method", "periodic", "--f0-hz", "80", "--online", "--out", "{out}"],
     "Nyquist frequency 50 Hz"),
    (["calibrate", "{rec}", "--segment", "0:100", "--out", "{out}"], "within the record"),
    (["process", "{rec}", "--method", "none", "--accel-cols", "ax,ax,ax", "--out", "{out}"], "ax"),
    (["process", "{rec}", "--method", "none", "--accel-cols", "z=time", "--out", "{out}"], "time"),
])
def test_impossible_settings_are_refused(work, cli, args, message):
    args = [a.format(rec=work / "rec.csv", out=work / "out.csv") for a in args]
    code, err = check_contract(cli, work, args)
    assert code == 2 and re.search(message, err), err


def test_allan_on_a_flat_record_is_a_clear_error(work, cli):
    lines = ["time,ax,ay,az,gx,gy,gz"] + [f"{i * 0.01:.2f},0,0,-9.80665,0,0,0" for i in range(3000)]
    (work / "flat.csv").write_text("\n".join(lines) + "\n")
    code, err = check_contract(cli, work, ["allan", work / "flat.csv", "--gyro-cols", "gx,gy,gz"])
    assert code == 2 and ("flat.csv: channel(s) ax, ay, az, gx, gy, gz: expected a sensor's noise"
                          in err)


def test_spectrum_of_a_flat_record_is_a_clear_error_not_the_band_edge(work, cli):
    lines = ["time,az"] + [f"{i * 0.01:.2f},-9.81" for i in range(3000)]
    (work / "flat.csv").write_text("\n".join(lines) + "\n")
    code, err = check_contract(cli, work, ["spectrum", work / "flat.csv"])
    assert code == 2 and "flat.csv: Expected a record that varies" in err


def test_calibrate_and_allan_warn_on_a_moving_record(work, cli):
    code, err = check_contract(cli, work, ["calibrate", work / "rec.csv", "--out",
                                           work / "cal.json"])
    assert code == 0 and "inscomp: warning: the record does not look at rest" in err
    (work / "imu.csv").write_bytes(_base_rows(gyro=True))
    code, err = check_contract(cli, work, ["allan", work / "imu.csv", "--gyro-cols", "gx,gy,gz"])
    assert code == 0 and "does not look at rest" in err


def test_navigate_warns_on_gyros_in_deg_s_and_accelerometers_in_g(work, cli, nav_files):
    imu, gnss = nav_files
    lines = imu.decode().splitlines()
    head, rows = lines[0], [ln.split(",") for ln in lines[1:] if ln]
    deg = [",".join(r[:4] + [f"{np.rad2deg(float(v)):.9g}" for v in r[4:]]) for r in rows]
    g = [",".join(r[:1] + [f"{float(v) / 9.80665:.9g}" for v in r[1:4]] + r[4:]) for r in rows]
    (work / "gnss.csv").write_bytes(gnss)
    for name, body, expect in (("deg.csv", deg, "look like deg/s"), ("g.csv", g, "look like g")):
        (work / name).write_text("\n".join([head] + body) + "\n")
        code, err = check_contract(cli, work, ["navigate", "--imu", work / name,
                                               "--gnss", work / "gnss.csv",
                                               "--out", work / f"nav-{name}"])
        assert code == 0 and f"warning: {work / name}: " in err and expect in err, err


def test_an_unexpected_error_is_one_line_asking_for_a_report_and_debug_shows_it(work, cli,
                                                                               monkeypatch):
    import inscomp.thesis.pipeline as pl

    def bug(*a, **k):
        raise ZeroDivisionError("float division by zero")

    monkeypatch.setattr(pl, "process", bug)                # the whole-record path
    monkeypatch.setattr(pl.SegmentProcessor, "push", bug)  # the path through the file in chunks
    code, _, err = cli("process", work / "rec.csv", "--method", "none", "--out", work / "o.csv")
    assert code == 1 and err.count("\n") == 1
    assert ("internal error: ZeroDivisionError: float division by zero" in err
            and "please report" in err)
    with pytest.raises(ZeroDivisionError):
        cli("process", work / "rec.csv", "--method", "none", "--out", work / "o.csv", "--debug")


def test_a_report_of_an_online_run_that_never_locked(work, cli):
    """Found by the property test: --online --report with no locked frequency raised."""
    code, err = check_contract(cli, work, ["process", work / "rec.csv", "--method", "none",
                                           "--online", "--out", work / "out.csv", "--report",
                                           work / "rep"])
    assert code == 0, err
    assert "never locked" in (work / "rep" / "index.html").read_text()


def test_a_bad_value_is_quoted_as_the_file_wrote_it(work, cli):
    """Found by hand: a CSV whose fields read ``np.float64(0.1)`` (numpy 2's repr written by a
    careless script) was refused with "got '0.1'": the message's clean-up of numpy reprs
    rewrote the user's own text into a number, which is what the reader had refused. The
    quoted value is now the file's, spaces included; numpy reprs of inscomp's own numbers are
    still shown as plain numbers."""
    from inscomp.cli.app import _plain

    rows = _base_rows().decode().splitlines()
    t, ax, rest = rows[1].split(",", 2)
    rows[1] = f"np.float64({t}),{ax},{rest}"
    (work / "repr.csv").write_text("\n".join(rows) + "\n")
    code, _, err = cli("process", work / "repr.csv", "--method", "none", "--out", work / "o.csv")
    assert code == 2 and f"got 'np.float64({t})' at line 2" in err, err
    assert not (work / "o.csv").exists()
    assert _plain("got 'a  b' (np.float64(0.25) expected), <a.b.Foo object at 0x7f3a>") == \
        "got 'a  b' (0.25 expected), Foo"
    # one line: a line break in a quoted name is written as \n; numpy's string repr unwrapped,
    # but not inside the user's quoted text
    assert _plain("column 'a\nx':\n  expected") == "column 'a\\nx': expected"
    assert _plain("got [np.str_('a')] and \"np.str_('x')\" ") == \
        "got ['a'] and \"np.str_('x')\""
