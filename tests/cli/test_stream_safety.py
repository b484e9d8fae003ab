"""``inscomp stream`` never destroys or falsifies data (issue 8): outputs never replace inputs,
a bad line keeps every good row before it, the state is a transaction with its output,
``--resume`` never skips input or shifts time, damaged states and impossible settings are
refused in one line, huge gaps are bounded, wrong units are warned about.

Exit codes are those of the real entry point ``inscomp.cli.main``, run in-process (the ``cli``
fixture) where possible, in a fresh interpreter (``cli_process``) where a kill, a real standard
input or a time limit on a possible hang is needed.
"""

import hashlib
import signal
import subprocess
import time

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from inscomp.records import MAX_FILL_S, ImuRecord
from inscomp.sim.thesis import simulate
from inscomp.thesis.calibration import calibrate
from inscomp.thesis.online import load_state

FORBIDDEN = ("Traceback", ".part", "np.float64", " object at 0x", "Warning")


def _one_line(err: str, *names) -> str:
    """The stderr of a refused run: one clear line naming ``names``, no internals."""
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    line = lines[0]
    assert line.startswith("inscomp: error: "), err
    assert line.isprintable(), err
    for bad in FORBIDDEN:
        assert bad not in line, err
    for name in names:
        assert str(name) in line, err
    return line


def _lines(sim_columns, n=None) -> list:
    c = sim_columns
    n = len(c["time"]) if n is None else n
    return ["time,ax,ay,az\n"] + [f"{float(c['time'][i])!r},{float(c['ax'][i])!r},"
                                  f"{float(c['ay'][i])!r},{float(c['az'][i])!r}\n"
                                  for i in range(n)]


@pytest.fixture(scope="module")
def data(tmp_path_factory):
    """``in.csv``: 60 s of the thesis's oscillation at 100 Hz; ``cal.json`` for it."""
    d = tmp_path_factory.mktemp("safety")
    stat = simulate("thesis-stationary", seed=3).columns
    cal = calibrate(ImuRecord(time=stat["time"],
                              f_b=np.stack([stat["ax"], stat["ay"], stat["az"]], 1)))
    cal.save(d / "cal.json")
    lines = _lines(simulate("thesis-oscillating", seed=4).columns)
    (d / "in.csv").write_text("".join(lines))
    return d, lines


def _write(path, lines):
    path.write_text("".join(lines))
    return path


def _sha(path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


# ---- 1. an output never replaces an input -------------------------------------------------

@pytest.mark.parametrize("case", ["same", pytest.param("symlink", marks=pytest.mark.posix),
                                  "calibration", "state"])
def test_an_output_that_is_an_input_is_refused(data, tmp_path, cli, case):
    d, lines = data
    src = _write(tmp_path / "x.csv", lines[:500])
    cal = tmp_path / "cal.json"
    cal.write_bytes((d / "cal.json").read_bytes())
    args = ["stream", "--method", "constant", "--calibration", cal]
    if case == "same":
        args += ["--input", src, "--out", src]
    elif case == "symlink":
        (tmp_path / "link.csv").symlink_to(src)
        args += ["--input", src, "--out", tmp_path / "link.csv"]
    elif case == "calibration":
        args += ["--input", src, "--out", cal]
    else:                                           # the state beside --out is the input
        src = _write(tmp_path / "y.csv.state", lines[:500])
        args += ["--input", src, "--out", tmp_path / "y.csv"]
    before = {p: _sha(p) for p in (src, cal)}
    code, _, err = cli(*args)
    assert code == 2
    _one_line(err, "an output never replaces an input")
    assert {p: _sha(p) for p in (src, cal)} == before      # byte-identical
    assert not (tmp_path / "y.csv").exists()


# ---- 2. a bad line: every good row before it, the state exactly there -----------------------

def _bad(kind: str, prev_time: str, good_next: str) -> str:
    t = float(prev_time)
    rest = good_next.split(",", 1)[1]
    return {"back": f"{t - 0.5!r},{rest}",
            "duplicate": f"{prev_time},{rest}",
            "text": f"{t + 0.01!r},0.1,oops,0.2\n",
            "fields": f"{t + 0.01!r},0.1,0.2\n",
            "gap": f"{t + 0.05!r},{rest}",              # 4 samples missing, --on-gap error
            "huge-gap": f"{t + 1e6!r},{rest}",
            "garbage": "\udcff\udcfe,\x00\x01garbage\n"}[kind]


def _write_bad(path, lines, p, kind):
    """``lines`` (the header, then data) with a bad line after the first ``p`` data lines:
    it is file line ``p + 2``."""
    bad = _bad(kind, lines[p].split(",", 1)[0], lines[p + 1])
    path.write_bytes("".join(lines[:p + 1]).encode() + bad.encode("utf-8", "surrogateescape")
                     + "".join(lines[p + 1:]).encode())
    return path


@pytest.mark.parametrize("kind", ["back", "duplicate", "text", "fields", "gap", "garbage"])
def test_a_bad_line_keeps_every_good_row_and_saves_the_state_there(data, tmp_path, cli, kind):
    d, lines = data
    src = _write_bad(tmp_path / "bad.csv", lines, 3000, kind)    # bad line: file line 3002
    before = _sha(src)
    out = tmp_path / "o.csv"
    code, _, err = cli("stream", "--input", src, "--out", out, "--method", "constant",
                       "--calibration", d / "cal.json")
    assert code == 2
    _one_line(err, src, "line 3002")
    assert _sha(src) == before
    ref = tmp_path / "ref.csv"                      # an uninterrupted run over the good part
    assert cli("stream", "--input", _write(tmp_path / "good.csv", lines[:3001]), "--out",
               ref, "--method", "constant", "--calibration", d / "cal.json").code == 0
    assert out.read_bytes() == ref.read_bytes()
    assert out.read_text().count("\n") == 3001     # the header and all 3000 good rows
    _, extra = load_state(tmp_path / "o.csv.state")
    assert extra["input"]["lines"] == 3001         # the state: exactly before line 3002
    size = out.stat().st_size
    assert extra["out"]["bytes"] == extra["out"]["keep"] == size
    tail = out.read_bytes()[extra["out"]["tail_from"]:]
    assert extra["out"]["tail_from"] == size - 65536
    assert hashlib.sha256(tail).hexdigest() == extra["out"]["tail_sha256"]


# ---- 3. --resume never skips input and never shifts time -----------------------------------

@pytest.mark.parametrize("method", ["none", "constant", "periodic-thesis", "periodic"])
def test_resume_fails_again_on_the_same_bad_line_and_continues_exactly_once_fixed(
        data, tmp_path, cli, method):
    d, lines = data
    src = _write_bad(tmp_path / "in.csv", lines, 3000, "back")
    out = tmp_path / "o.csv"
    args = ["--out", out, "--method", method, "--calibration", d / "cal.json", "-q"]
    code, _, err = cli("stream", "--input", src, *args)
    assert code == 2 and "line 3002" in err
    first = out.read_bytes()
    for _ in range(2):                              # the same bad input: the same line again
        code, _, err2 = cli("stream", "--input", src, *args, "--resume")
        assert code == 2
        assert err2 == err                          # same line, same message
        assert out.read_bytes() == first            # nothing skipped, nothing added
    _write(src, lines)                              # the user fixes the line
    code, _, err = cli("stream", "--input", src, *args, "--resume")
    assert code == 0, err
    ref = tmp_path / "ref.csv"
    assert cli("stream", "--input", d / "in.csv", *args[2:], "--out", ref).code == 0
    assert out.read_bytes() == ref.read_bytes()     # bit for bit: causal on-line methods


def test_a_bad_line_in_the_warm_up_writes_provisional_rows_a_resume_replaces(tmp_path, cli):
    """1 kHz without calibration: the processor holds back its first 1000 samples to
    estimate the noise; a stop at sample 500 finishes them early (what an uninterrupted run
    over the 500 gives), and a resume over the fixed input equals an uninterrupted run."""
    rng = np.random.default_rng(8)
    t = np.arange(3000) / 1000.0
    f = np.stack([0.3 * np.sin(2 * np.pi * 0.5 * t), 0.1 + 0 * t, -0.2 + 0 * t], 1)
    f += 0.02 * rng.normal(size=f.shape)
    lines = _lines({"time": t, "ax": f[:, 0], "ay": f[:, 1], "az": f[:, 2]})
    src = _write_bad(tmp_path / "in.csv", lines, 500, "text")
    out, ref = tmp_path / "o.csv", tmp_path / "ref.csv"
    code, _, err = cli("stream", "--input", src, "--out", out, "--method", "none")
    assert code == 2 and "line 502" in err
    assert cli("stream", "--input", _write(tmp_path / "g.csv", lines[:501]), "--out", ref,
               "--method", "none").code == 0
    assert out.read_bytes() == ref.read_bytes()     # all 500 good rows
    _write(src, lines)
    code = cli("stream", "--input", src, "--out", out, "--method", "none", "--resume").code
    assert code == 0
    assert cli("stream", "--input", src, "--out", ref, "--method", "none").code == 0
    assert out.read_bytes() == ref.read_bytes()


def test_resume_refuses_an_input_changed_before_the_stop(data, tmp_path, cli):
    _, lines = data
    src = _write_bad(tmp_path / "in.csv", lines, 3000, "text")
    out = tmp_path / "o.csv"
    args = ["--out", out, "--method", "none"]
    assert cli("stream", "--input", src, *args).code == 2
    first = out.read_bytes()
    changed = list(lines)
    changed[10] = changed[10].replace(",", ",1", 1)     # a line the output already reflects
    code, _, err = cli("stream", "--input", _write(src, changed), *args, "--resume")
    assert code == 2
    _one_line(err, src, "lines 1 to 3001")
    assert out.read_bytes() == first
    code, _, err = cli("stream", "--input", _write(src, lines[:1000]), *args, "--resume")
    assert code == 2                                # shorter than what was read: refused too
    _one_line(err, src, "ends at line 1000, before line 3001")
    assert out.read_bytes() == first


# ---- 4. the state is a transaction with its output -----------------------------------------

@pytest.mark.parametrize("change", ["truncated", "emptied", "tail edited", "replaced, longer"])
def test_resume_refuses_an_output_that_no_longer_matches(data, tmp_path, cli, change):
    _, lines = data
    src = _write(tmp_path / "in.csv", lines[:3000])
    out = tmp_path / "o.csv"
    args = ["--input", src, "--out", out, "--method", "none"]
    assert cli("stream", *args).code == 0
    text = out.read_bytes()
    if change == "truncated":                       # e.g. a failed run that cut it
        mine = text[:100_000]
    elif change == "emptied":
        mine = b""
    elif change == "tail edited":                   # same length, one digit changed
        i = text.rindex(b"1", 0, len(text) - 10)
        mine = text[:i] + b"2" + text[i + 1:]
    else:                                           # the user's own, longer file
        mine = b"my own notes\n" * (len(text) // 13 + 100)
    out.write_bytes(mine)
    _write(src, lines)                              # more data to resume with
    code, _, err = cli("stream", *args, "--resume")
    assert code == 2
    _one_line(err, out, "resume refused")
    assert out.read_bytes() == mine                 # neither padded nor cut
    assert b"\0" not in out.read_bytes()


# ---- 5. a damaged state ------------------------------------------------------------------------

@pytest.mark.parametrize("damage", ["empty", "truncated", "garbage", "pickle", "json"])
def test_a_damaged_state_is_one_clear_line(data, tmp_path, cli, damage):
    _, lines = data
    src = _write(tmp_path / "in.csv", lines[:2000])
    out = tmp_path / "o.csv"
    args = ["--input", src, "--out", out, "--method", "none"]
    assert cli("stream", *args).code == 0
    state = tmp_path / "o.csv.state"
    good = state.read_bytes()
    if damage == "empty":
        state.write_bytes(b"")
    elif damage == "truncated":
        state.write_bytes(good[: len(good) // 2])
    elif damage == "garbage":
        state.write_bytes(bytes(np.random.default_rng(1).integers(0, 256, 4000, dtype=np.uint8)))
    elif damage == "pickle":
        with open(state, "wb") as fh:
            np.save(fh, np.array([{"a": 1}], dtype=object), allow_pickle=True)
    else:
        with open(state, "wb") as fh:
            np.savez(fh, meta=np.frombuffer(b'{"format": "inscomp-online-state", "version": 3, '
                                            b'"processor": {"n": "x"}, "extra": {}}', np.uint8))
    before = out.read_bytes()
    code, _, err = cli("stream", *args, "--resume")
    assert code == 2
    _one_line(err, state)
    assert out.read_bytes() == before


# ---- 6. impossible settings ------------------------------------------------------------------

@pytest.mark.parametrize("option,value,shown", [
    ("--state-every-s", "0", "0"), ("--state-every-s", "-1", "-1"),
    ("--state-every-s", "nan", "nan"),
    ("--state-every-s", "inf", "inf"), ("--window-s", "0", "0"), ("--window-s", "-5", "-5"),
    ("--rate-hz", "0", "0"), ("--rate-hz", "-100", "-100"), ("--f0-hz", "0", "0"),
    ("--f0-hz", "-1", "-1"), ("--f0-hz", "50", "50"), ("--f0-hz", "80", "80"),
    ("--baud", "0", "0"), ("--baud", "-9600", "-9600"), ("--max-fill-s", "-1", "-1"),
])
def test_impossible_settings_are_refused_naming_option_and_value(data, tmp_path, cli, option,
                                                                  value, shown):
    _, lines = data
    src = _write(tmp_path / "in.csv", lines[:1000])
    out = tmp_path / "o.csv"
    code, _, err = cli("stream", "--input", src, "--out", out, "--method", "periodic",
                       option, value)
    assert code == 2
    line = _one_line(err, option, shown)
    if option == "--f0-hz" and float(value) > 0:
        assert "Nyquist frequency 50 Hz" in line    # half the 100 Hz of the data
    assert not out.exists() and not (tmp_path / "o.csv.state").exists()


def test_max_fill_default_is_the_record_bound(cli):
    code, out, _ = cli("stream", "--help")
    assert code == 0
    assert f"(default {MAX_FILL_S:g} s" in " ".join(out.split())


# ---- 7. a huge gap with --on-gap interpolate --------------------------------------------------

def test_interpolating_a_huge_gap_is_bounded(data, tmp_path, cli_process):
    """In a fresh process so that a hang (it was: filling 1e8 samples) fails after 60 s."""
    _, lines = data
    src = _write_bad(tmp_path / "in.csv", lines, 2000, "huge-gap")   # a clock jump of 1e6 s
    out = tmp_path / "o.csv"
    t0 = time.monotonic()
    r = cli_process.run("stream", "--input", src, "--out", out, "--method", "none",
                        "--on-gap", "interpolate", timeout=60)
    assert r.code == 2
    line = _one_line(r.err, src, "line 2002", "--max-fill-s", f"{MAX_FILL_S:g} s", "1e+06 s")
    assert "gap" in line
    assert time.monotonic() - t0 < 60              # s: no hang (was: filling 1e8 samples)
    assert out.read_text().count("\n") == 2001     # header and the 2000 rows before the jump


def test_gaps_up_to_max_fill_are_filled_longer_ones_refused(data, tmp_path, cli):
    _, lines = data
    gap = lines[:1001] + [f"{float(x.split(',', 1)[0]) + 5.0!r},{x.split(',', 1)[1]}"
                          for x in lines[1001:2001]]      # 5 s missing after line 1001
    src = _write(tmp_path / "in.csv", gap)
    out = tmp_path / "o.csv"
    code, _, err = cli("stream", "--input", src, "--out", out, "--method", "none",
                       "--on-gap", "interpolate")
    assert code == 0, err
    assert "500 filled in gaps" in err             # 5.01 s at 100 Hz, less the step itself
    assert out.read_text().count("\n") == 2001     # output keeps only the input's rows
    code, _, err = cli("stream", "--input", src, "--out", out, "--method", "none",
                       "--on-gap", "interpolate", "--max-fill-s", "2")
    assert code == 2
    _one_line(err, src, "line 1002", "--max-fill-s", "2 s", "5.01 s")


# ---- 8. wrong units ------------------------------------------------------------------------------

@pytest.mark.parametrize("case,hint", [("ms", "--time-unit ms"), ("ns", "--time-unit ns"),
                                       ("g", "--accel-unit g"), ("si", None)])
def test_wrong_units_are_warned_about_once(tmp_path, cli, case, hint):
    rng = np.random.default_rng(3)
    n = 1500
    t = np.arange(n) / 100.0                               # s
    f = np.stack([0.01 * rng.normal(size=n), 0.01 * rng.normal(size=n),
                  -9.80665 + 0.01 * rng.normal(size=n)], 1)   # level, at rest [m/s^2]
    if case == "ms":
        t = np.round(t * 1e3)
    elif case == "ns":
        t = np.round(t * 1e9)
    elif case == "g":
        f = f / 9.80665
    src = _write(tmp_path / "in.csv",
                 _lines({"time": t, "ax": f[:, 0], "ay": f[:, 1], "az": f[:, 2]}))
    out = tmp_path / "o.csv"
    code, _, err = cli("stream", "--input", src, "--out", out, "--method", "none", "-q")
    assert code == 0, err
    warnings = [w for w in err.splitlines() if w.startswith("inscomp: warning: ")]
    if hint is None:
        assert warnings == []
    else:
        assert len(warnings) == 1 and hint in warnings[0] and str(src) in warnings[0]
    text = out.read_text()
    assert "warning" not in text and text.startswith("time,vx,px,vy,py,vz,pz\n")
    assert text.count("\n") == n + 1


# ---- 9. messages name the input, never internals ------------------------------------------------

def test_standard_input_is_named_in_errors(data, tmp_path, cli_process):
    _, lines = data
    src = _write_bad(tmp_path / "in.csv", lines, 300, "garbage")
    with open(src, "rb") as fh:
        r = cli_process.run("stream", "--method", "none", "-q", stdin=fh, text=False)
    assert r.code == 2
    _one_line(r.err.decode(), "standard input", "line 302", "expected text (UTF-8)")
    rows = r.out.decode().splitlines()
    assert len(rows) == 301 and rows[0] == "time,vx,px,vy,py,vz,pz"


def _stdin_stream(cli_process, lines, out, *extra):
    """``inscomp stream`` with ``lines`` on its standard input: (exit code, stderr)."""
    r = cli_process.run("stream", "--out", out, "--method", "none", "-q", *extra,
                        input="".join(lines))
    return r.code, r.err


@pytest.mark.slow
def test_a_live_source_is_read_again_or_continued_never_skipped(data, tmp_path, cli,
                                                                 cli_process):
    """Standard input on --resume: the whole input again (its first sample on the same line)
    is checked and goes on after the stop; a continuation (another first sample, a header
    sent again is skipped) must continue the time; one overlapping the processed part is a
    time going back, refused, never skipped."""
    _, lines = data
    ref = tmp_path / "ref.csv"
    assert cli("stream", "--input", _write(tmp_path / "in.csv", lines), "--out", ref,
               "--method", "none").code == 0
    out = tmp_path / "o.csv"

    def live(part, *extra):
        return _stdin_stream(cli_process, part, out, *extra)

    assert live(lines[:3001])[0] == 0
    assert live(lines, "--resume") == (0, "")                           # read again
    assert out.read_bytes() == ref.read_bytes()
    out.unlink()
    assert live(lines[:3001])[0] == 0
    code, err = live(lines[:1] + lines[2991:], "--resume")              # overlaps 10 samples
    assert code == 2
    # lines of a live source are counted on: 3001 read before, the header again, the sample
    _one_line(err, "standard input", "expected strictly increasing time", "line 3003")
    assert live(lines[:1] + lines[3001:], "--resume") == (0, "")        # continues
    assert out.read_bytes() == ref.read_bytes()


# ---- 10. property: corrupt inputs ---------------------------------------------------------

_RATE_HZ = 200.0            # warm-up of 200 samples: head, held and live regions all occur
_N = 600


@pytest.fixture(scope="module")
def prop_lines():
    rng = np.random.default_rng(21)
    t = np.arange(_N) / _RATE_HZ
    f = np.stack([0.4 * np.sin(2 * np.pi * 0.3 * t), 0.05 + 0 * t, 0.1 + 0 * t], 1)
    f += 0.03 * rng.normal(size=f.shape)
    return _lines({"time": t, "ax": f[:, 0], "ay": f[:, 1], "az": f[:, 2]})


@pytest.mark.slow
@settings(max_examples=24, deadline=None)
@given(p=st.integers(min_value=1, max_value=_N - 1),
       kind=st.sampled_from(["back", "duplicate", "text", "fields", "huge-gap", "garbage"]),
       method=st.sampled_from(["none", "constant"]))
def test_property_corrupt_stream_gives_a_valid_prefix_and_resumes_exactly(
        data, prop_lines, tmp_path_factory, cli, p, kind, method):
    d, _ = data
    lines = prop_lines
    tmp = tmp_path_factory.mktemp("prop")
    src = _write_bad(tmp / "in.csv", lines, p, kind)   # p good samples, then the bad line
    before = _sha(src)
    out, good_out, fixed_out = tmp / "o.csv", tmp / "g.csv", tmp / "f.csv"
    common = ["--method", method, "-q"] + (["--calibration", d / "cal.json"] if method == "constant"
                                           else [])
    code, _, err = cli("stream", "--input", src, "--out", out, *common)
    assert code == 2
    _one_line(err, src, f"line {p + 2}")
    assert _sha(src) == before
    # the output equals an uninterrupted run over the good part (lines before the bad one)
    gcode = cli("stream", "--input", _write(tmp / "good.csv", lines[:p + 1]),
                "--out", good_out, *common).code
    if gcode == 0:
        assert out.read_bytes() == good_out.read_bytes()
        text = out.read_text()
        assert text.startswith("time,vx,px,vy,py,vz,pz\n") and text.endswith("\n")
    else:                                           # fewer than 2 good samples: nothing
        assert p == 1 and not out.exists()
    # a resume over the same input fails at the same line and changes nothing
    prefix = out.read_bytes() if out.exists() else None
    code, _, err2 = cli("stream", "--input", src, "--out", out, *common, "--resume")
    assert code == 2 and err2 == err
    assert (out.read_bytes() if out.exists() else None) == prefix
    # fixed (the bad line removed), a resume gives exactly the uninterrupted run
    _write(src, lines)
    code, _, err3 = cli("stream", "--input", src, "--out", out, *common, "--resume")
    assert code == 0, err3
    assert "Traceback" not in err3 and "arning" not in err3
    assert cli("stream", "--input", src, "--out", fixed_out, *common).code == 0
    assert out.read_bytes() == fixed_out.read_bytes()


# ---- 11. kills at random moments ----------------------------------------------------------

@pytest.mark.slow
@pytest.mark.posix
def test_kills_at_random_moments_then_resume_give_the_uninterrupted_output(data, tmp_path, cli,
                                                                            cli_process):
    """SIGKILL at random moments -- during start-up, or once the output has grown to a random
    size (whatever the machine's speed) -- six times in a row, each run after the first a
    --resume: the output is always a byte prefix of an uninterrupted run's, and the last
    resume completes it exactly."""
    d, lines = data
    long = list(lines)
    for k in range(1, 8):                          # 480 s at 100 Hz
        long += [f"{float(x.split(',', 1)[0]) + 60.0 * k!r},{x.split(',', 1)[1]}"
                 for x in lines[1:]]
    src = _write(tmp_path / "in.csv", long)
    out, ref = tmp_path / "o.csv", tmp_path / "ref.csv"
    cmd = ["stream", "--input", src, "--method", "constant", "--calibration", d / "cal.json",
           "--state-every-s", "1", "-q"]
    r = cli(*cmd, "--out", ref)
    assert r.code == 0, r.err
    reference = ref.read_bytes()
    rng = np.random.default_rng(2024)
    killed = partial = 0
    for i in range(6):
        done = out.stat().st_size / len(reference) if out.exists() else 0.0
        proc = cli_process.start(*cmd, "--out", out, *(["--resume"] if i else []),
                                 stderr=subprocess.PIPE)
        if i in (0, 3):
            time.sleep(rng.uniform(0.0, 0.5))      # s: start-up, reading the state, replaying
        else:                                      # somewhere in the rest of the output
            target = rng.uniform(done, (1.0 + done) / 2) * len(reference)
            deadline = time.monotonic() + 60
            while proc.poll() is None and time.monotonic() < deadline and not (
                    out.exists() and out.stat().st_size >= target):
                time.sleep(0.002)
        if proc.poll() is None:
            proc.send_signal(signal.SIGKILL)
            killed += 1
        proc.wait(timeout=60)
        err = proc.stderr.read().decode()
        proc.stderr.close()
        assert proc.returncode in (0, -signal.SIGKILL), err
        if out.exists():                           # always a byte prefix of the reference
            now = out.read_bytes()
            assert reference.startswith(now)
            partial += proc.returncode != 0 and 0 < len(now) < len(reference)
    assert killed >= 4 and partial >= 3            # kills hit the stream mid-output
    r = cli(*cmd, "--out", out, "--resume")
    assert r.code == 0, r.err
    assert out.read_bytes() == reference
