"""``inscomp stream``: an unbounded stream of samples in, velocity and position out, live.

Input is text lines in the CSV layout of ``inscomp process`` -- a header line first, or the
column names given with ``columns`` -- from standard input, a file, or a serial port (the
thesis's UART link: any line-oriented ``pyserial`` device). Samples are validated as they
come (UTF-8 text, field count, numbers, finite values, strictly increasing time on the
nominal step found in the first :data:`inscomp.records.DT_STEPS` steps, gaps, at most
``max_fill_s`` of them filled) and processed by :class:`inscomp.thesis.online.OnlineProcessor`,
whose numbers equal batch processing of the same samples for any chunking (``inscomp
process --online``). The unit and rate checks of ``inscomp process``
(:func:`inscomp.validate.sanity_warnings`) run once on the first samples. Columns are
mapped as ``inscomp process`` maps them (:func:`inscomp.io.parse_accel_cols`: ``-NAME``
negates, the time column is no acceleration).

Memory is constant: a bounded number of lines is read at a time, outputs are written and
flushed per batch, as whole lines.

Guarantees
==========

The output is always a valid prefix
    While it runs, the output is a prefix, in whole lines, of what an uninterrupted run
    over the input read so far gives: the header, then one row per input sample, with the
    time text as the input gave it. When the stream stops -- at the end of the input, on
    Ctrl-C or SIGTERM, or at a bad line -- it writes every row of the good samples read so
    far, so that its output equals that of an uninterrupted run over the input up to the
    stop (the input before the bad line). Only a SIGKILL or a crash can leave more (rows
    after the last saved state, maybe a partial line): a resume removes them.
Rows after a bad line
    A bad line (bytes that are not UTF-8, a wrong number of fields, text where a number
    belongs, a non-finite value, time not increasing, a step off the nominal one, a gap the
    policy refuses or longer than ``max_fill_s``) stops the stream with an
    :class:`~inscomp.errors.InputError` naming the input, the line and what was expected;
    no row of that line or of any later one is written, and the state is saved exactly
    before it.
The state is a transaction with its output
    With an output file, the state ``OUT.state`` is saved atomically (written under a
    temporary name, synced, renamed) when the output is created, every ``state_every_s``
    seconds of data, and when the stream stops. It records the processor exactly after
    the last *committed* sample, the input read up to it (number of lines, byte count and
    the SHA-256 of those lines), and the output: its committed length, its length when
    the state was saved, and the SHA-256 of its last bytes (from 64 KiB before the
    committed end to the saved end).
Provisional rows
    Two things delay rows: the first samples wait until the nominal step is known, and
    without a calibration the processor holds back its first ``warmup_s`` to estimate the
    noise. A stop within that delay finishes the samples as an uninterrupted run would
    (a shorter noise estimate) and writes them, but the state keeps the processor from
    *before* that early finish; the rows past the committed length are provisional. A
    resume replaces them, so that it continues exactly as if the stream had never
    stopped.
A resume refuses a non-matching output
    ``resume`` checks that the output is at least as long as the state records and that
    its hashed tail is unchanged; otherwise it refuses (exit 2, one line) and changes
    nothing: it never pads, and never truncates a file that is not the one the stream
    wrote. A resume may then cut the output back to the committed length (removing
    provisional rows, and rows a kill left after the last saved state).
A resume never skips input
    A replayable input (a regular file, or a pipe whose first sample is on the same line
    and in the same bytes as the first sample read before) must start with exactly the
    lines read before -- the same bytes -- and the stream goes on at the next line: a bad
    line fails again at the same line, a fixed input (lines changed only after the stop)
    continues, and the output equals an uninterrupted run over the fixed input, bit for
    bit for every method (all are causal on-line). A live source that does not start with
    the same first sample (a serial port after a crash; a header sent again is skipped)
    continues the stream: its first sample must continue the time of the last committed
    one (a step back is an error, a gap is a gap), its lines are counted on, and a source
    without a time column keeps its sample clock. A resume must use the same settings,
    except the policies for what comes next (``on_gap``, ``max_fill_s``,
    ``max_gap_factor``, ``jitter_rtol``, ``state_every_s``). Without a state and without
    an output, a resume starts from the beginning.
"""

from __future__ import annotations

import hashlib
import os
import signal
import sys
import threading
import time as _time
from collections import deque
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from inscomp.errors import ConfigError, InputError, shown
from inscomp.io import parse_accel_cols, signed_column
from inscomp.records import DT_STEPS, MAX_FILL_S, ImuRecord, nominal_dt
from inscomp.thesis.online import OnlineOptions, OnlineProcessor, load_state, save_state
from inscomp.units import ACCEL_UNITS, TIME_UNITS

__all__ = ["StreamConfig", "StreamSummary", "open_source", "run_stream", "state_path"]

#: Bytes of the output before its committed end that the state's hash covers.
TAIL_BYTES = 1 << 16
_KIND = "inscomp-stream"
_VERSION = 1

#: StreamConfig fields and the CLI options that set them (for messages).
_OPTIONS = {"method": "--method", "columns": "--columns", "time_col": "--time-col",
            "accel_cols": "--accel-cols", "accel_unit": "--accel-unit", "time_unit": "--time-unit",
            "delimiter": "--delimiter", "on_gap": "--on-gap", "max_gap_factor": "max_gap_factor",
            "jitter_rtol": "jitter_rtol", "state_every_s": "--state-every-s",
            "rate_hz": "--rate-hz", "profile": "--profile", "max_fill_s": "--max-fill-s",
            "calibration": "--calibration", "options": "--rule/--f0-hz", "online": "--window-s"}
#: Settings a resume may change: the policies for the samples still to come.
_MAY_CHANGE = ("on_gap", "max_fill_s", "max_gap_factor", "jitter_rtol", "state_every_s")


def state_path(out_path) -> Path:
    """The state file saved beside output ``out_path``: ``OUT.state``."""
    out_path = Path(out_path)
    return out_path.with_name(out_path.name + ".state")


def _finite_positive(value, option: str, unit: str) -> None:
    if not (isinstance(value, (int, float)) and np.isfinite(value) and value > 0):
        raise ConfigError(f"Expected {option} > 0 {unit}, got {shown(value)}")


@dataclass(frozen=True, kw_only=True)
class StreamConfig:
    """What ``inscomp stream`` was asked to do (see the CLI help for each field).

    Raises
    ------
    ConfigError
        Naming the option and the value, for a unit, policy or number no stream can use.
    """

    method: str
    columns: tuple | None = None
    time_col: str = "time"
    accel_cols: tuple | None = None
    accel_unit: str = "m/s2"
    time_unit: str = "s"
    delimiter: str = ","
    on_gap: str = "error"
    max_gap_factor: float = 1.5
    jitter_rtol: float = 0.25
    state_every_s: float = 10.0
    rate_hz: float | None = None
    profile: str | None = None
    max_fill_s: float = MAX_FILL_S

    def __post_init__(self):
        if self.accel_unit not in ACCEL_UNITS and self.accel_unit != "counts":
            raise ConfigError(f"Expected --accel-unit in {sorted(ACCEL_UNITS) + ['counts']}, got "
                              f"{shown(self.accel_unit)}")
        if self.accel_unit == "counts" and self.profile is None:
            raise ConfigError("accel_unit 'counts' needs a sensor profile (--profile) to convert "
                              "the raw readings")
        if self.rate_hz is not None:
            _finite_positive(self.rate_hz, "--rate-hz", "Hz")
        if self.time_unit not in TIME_UNITS:
            raise ConfigError(f"Expected --time-unit in {sorted(TIME_UNITS)} for a stream, got "
                              f"{shown(self.time_unit)}")
        if self.on_gap not in ("error", "interpolate"):
            raise ConfigError(f"Expected --on-gap 'error' or 'interpolate' for a stream, got "
                              f"{shown(self.on_gap)}")
        _finite_positive(self.state_every_s, "--state-every-s", "s")
        if not (isinstance(self.max_fill_s, (int, float)) and np.isfinite(self.max_fill_s)
                and self.max_fill_s >= 0):
            raise ConfigError(f"Expected --max-fill-s >= 0 s (finite), got "
                              f"{shown(self.max_fill_s)}")
        _finite_positive(self.max_gap_factor, "max_gap_factor", "")
        _finite_positive(self.jitter_rtol, "jitter_rtol", "")
        if not self.delimiter or "\n" in self.delimiter:
            raise ConfigError(f"Expected a --delimiter of one or more characters on a line, got "
                              f"{shown(self.delimiter)}")


@dataclass
class StreamSummary:
    """What a stream did, for the message at its end."""

    samples: int = 0
    first_time: float = float("nan")
    last_time: float = float("nan")
    filled: int = 0
    lines: int = 0
    wall_s: float = 0.0
    stopped: str = "end of input"
    events: list = field(default_factory=list)
    locked: bool = False
    f0_hz: float = float("nan")
    v_last: list = field(default_factory=list)
    x_last: list = field(default_factory=list)
    axes: tuple = ()
    notes: list = field(default_factory=list)

    def text(self) -> str:
        span = self.last_time - self.first_time if self.samples else 0.0
        out = [f"inscomp stream: {self.stopped}; {self.samples} samples ({span:.3f} s of data) in "
               f"{self.wall_s:.2f} s" + (f", {self.filled} filled in gaps" if self.filled else "")]
        out += [f"  {n}" for n in self.notes]
        for n, what in self.events:
            out.append(f"  frequency {what} (sample {n})")
        if not self.locked:
            out.append("  frequency not locked yet (periodic estimates are NaN until it locks)")
        for a, v, x in zip(self.axes, self.v_last, self.x_last, strict=True):
            out.append(f"  {a}: v = {v:+.6f} m/s, p = {x:+.6f} m")
        return "\n".join(out)


class _Source:
    """Line source over a file descriptor (stdin, a file, a pipe) or a pyserial port.

    Reads whatever bytes are available (at most 64 KiB), so that a live pipe or port is
    processed as its lines arrive.
    """

    def __init__(self, fd: int | None = None, serial=None, close_fd: bool = False,
                 replay: bool = False, name: str = "standard input"):
        self.fd = fd
        self.serial = serial
        self.close_fd = close_fd
        self.replay = replay          # a regular file: read again from the start on resume
        self.name = name              # for messages: the path, or "standard input"
        self._rest = b""

    def lines(self):
        """Complete lines now available (list of bytes without the newline, maybe empty);
        ``None`` at the end (a last line without its newline comes before)."""
        if self.serial is not None:
            try:
                data = self.serial.read(max(1, self.serial.in_waiting))
                eof = False
            except OSError:          # serial.SerialException too: the device went away
                data, eof = b"", True
        else:
            data = os.read(self.fd, 1 << 16)
            eof = data == b""
        if eof and not self._rest:
            return None
        parts = (self._rest + data).split(b"\n")
        self._rest = parts.pop()
        if eof:
            parts.append(self._rest)      # a last line without its newline
            self._rest = b""
        return parts

    def close(self):
        if self.serial is not None:
            self.serial.close()
        elif self.close_fd:
            os.close(self.fd)


def open_source(spec: str, baud: int = 115200) -> _Source:
    """``-`` (stdin), a regular file or pipe, or a character device opened with pyserial."""
    if spec == "-":
        return _Source(fd=sys.stdin.fileno())
    import stat

    try:
        mode = os.stat(spec).st_mode
    except FileNotFoundError:
        raise InputError(f"{spec}: no such file or device", path=spec) from None
    except OSError as exc:
        raise InputError(f"{spec}: cannot read: {exc.strerror}", path=spec) from None
    if stat.S_ISDIR(mode):
        raise InputError(f"{spec}: is a folder; expected a file, a pipe or a serial device",
                         path=spec)
    if stat.S_ISCHR(mode):
        if not (isinstance(baud, int) and baud > 0):
            raise ConfigError(f"Expected --baud > 0, got {shown(baud)}")
        try:
            import serial
        except ImportError:
            raise ConfigError("reading a serial port needs pyserial (pip install pyserial)") \
                from None
        try:
            return _Source(serial=serial.Serial(spec, baudrate=baud, timeout=0.2), name=spec)
        except (serial.SerialException, OSError, ValueError) as exc:
            raise InputError(f"{spec}: cannot open the serial port: {exc}", path=spec) from None
    try:
        return _Source(fd=os.open(spec, os.O_RDONLY), close_fd=True, replay=stat.S_ISREG(mode),
                       name=spec)
    except OSError as exc:
        raise InputError(f"{spec}: cannot read: {exc.strerror}", path=spec) from None


# a sample: (time text, time [s], f [m/s^2] (k,), line number, index on the sample clock)
_T, _LINE, _INDEX = 1, 3, 4


class _Parser:
    """Turns lines into samples, line by line, with checks and line numbers."""

    def __init__(self, cfg: StreamConfig, name: str):
        self.cfg = cfg
        self.name = name
        self.names: list | None = list(cfg.columns) if cfg.columns else None
        self.line_no = 0
        self.count = 0           # samples parsed (the clock of a stream without a time column)
        self.spec = None
        if cfg.accel_unit == "counts":
            from inscomp.sensors.profiles import load_profile

            self.spec = load_profile(cfg.profile).accel
        self.setup()

    def error(self, message: str, **kw) -> InputError:
        return InputError(f"{self.name}: {message}", path=self.name, **kw)

    def setup(self):
        if self.names is None:
            return
        names = self.names
        cfg = self.cfg
        if cfg.rate_hz is None and cfg.time_col not in names:
            raise self.error(f"expected time column '{cfg.time_col}' (or --time-col, or --rate-hz "
                             f"for lines without time), got columns {names}", column=cfg.time_col)
        try:   # io's mapping, as process reads it: -NAME negates, time is no acceleration
            self.mapping = parse_accel_cols(list(cfg.accel_cols) if cfg.accel_cols else None,
                                            names, time_col=cfg.time_col if cfg.rate_hz is None
                                            else None)
        except InputError as exc:
            raise self.error(str(exc), column=exc.column) from None
        signed = [signed_column(c, names) for c in self.mapping.values()]
        self.sign = np.array([sign for _, sign in signed])
        self.acc_names = [c for c, _ in signed]
        #: the columns as the record names them: "-az" for a negated az, as process does
        self.columns = tuple(("-" if sign < 0 else "") + c for c, sign in signed)
        for axis, name in zip(self.mapping, self.acc_names, strict=True):
            if name not in names:
                raise self.error(f"expected acceleration column '{name}' for axis {axis}, got "
                                 f"columns {names}", column=name)
        self.i_time = None if cfg.rate_hz is not None else names.index(cfg.time_col)
        self.i_acc = [names.index(c) for c in self.acc_names]
        self.axes = tuple(self.mapping)
        self.idx = self.i_acc if self.i_time is None else [self.i_time] + self.i_acc
        self.col = self.acc_names if self.i_time is None else [cfg.time_col] + self.acc_names

    def line(self, raw: bytes):
        """Parse the next line: ``(time text, values, line, index)``, or None for a line
        without a sample (blank, comment, header)."""
        cfg = self.cfg
        self.line_no += 1
        try:
            text = raw.decode("utf-8").strip()
        except UnicodeDecodeError:
            raise self.error(f"line {self.line_no}: expected text (UTF-8), got the bytes "
                             f"{shown(raw)}", row=self.line_no, text=shown(raw)) from None
        if self.line_no == 1:
            text = text.lstrip("\ufeff")        # a byte-order mark
        if not text or text.startswith("#"):
            return None
        fields = [s.strip() for s in text.split(cfg.delimiter)]
        if self.names is None:
            names = [f.strip('"') for f in fields]
            named = [n for n in names if n]
            if len(set(named)) != len(named):
                raise self.error(f"line {self.line_no}: expected a header of distinct column "
                                 f"names, got {shown(text)}", row=self.line_no, text=text)
            self.names = names
            self.setup()
            return None
        if fields == self.names:
            return None            # the header again (a resumed file, or --columns and a header)
        if len(fields) != len(self.names):
            raise self.error(f"line {self.line_no}: expected {len(self.names)} fields "
                             f"({cfg.delimiter.join(self.names)}), got {len(fields)}: "
                             f"{shown(text)}", row=self.line_no, text=text)
        vals = []
        for i, name in zip(self.idx, self.col, strict=True):
            try:
                v = float(fields[i])
            except ValueError:
                raise self.error(f"column '{name}': expected a number, got {shown(fields[i])} at "
                                 f"line {self.line_no}", column=name, row=self.line_no,
                                 text=fields[i]) from None
            if not np.isfinite(v):
                raise self.error(f"column '{name}': expected a finite number, got "
                                 f"{shown(fields[i])} at line {self.line_no}", column=name,
                                 row=self.line_no, text=fields[i])
            vals.append(v)
        index = self.count
        if self.i_time is None:        # no time column: the sample clock of --rate-hz
            t = index / cfg.rate_hz
            vals.insert(0, t)
            txt = repr(t)
        else:
            txt = fields[self.i_time]
        self.count += 1
        return txt, vals, self.line_no, index

    def samples(self, parsed) -> list:
        """Parsed lines to samples ``(time text, t [s], f [m/s^2], line, index)``."""
        if not parsed:
            return []
        arr = np.asarray([p[1] for p in parsed], dtype=np.float64)
        if self.spec is not None:
            from inscomp.sensors.adc import counts_to_si

            f = counts_to_si(arr[:, 1:], self.spec, axes=self.axes)
        else:
            f = arr[:, 1:] * ACCEL_UNITS[self.cfg.accel_unit]
        f = f * self.sign
        t = arr[:, 0] if self.cfg.rate_hz is not None else \
            arr[:, 0] * TIME_UNITS[self.cfg.time_unit]
        return [(p[0], float(t[i]), f[i], p[2], p[3]) for i, p in enumerate(parsed)]


def _fmt_rows(t_txt, v, x) -> str:
    out = []
    k = v.shape[1]
    for i in range(len(t_txt)):
        parts = [t_txt[i]]
        for j in range(k):
            parts.append(repr(float(v[i, j])))
            parts.append(repr(float(x[i, j])))
        out.append(",".join(parts))
    return "\n".join(out) + "\n" if out else ""


def _sha(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


class _Output:
    """The output: standard output (a text file), or a file written in whole lines through
    its descriptor, begun lazily (nothing is touched before the first row is due)."""

    def __init__(self, path: Path | None, fh=None):
        self.path = path
        self.fh = fh
        self.fd = None
        self.size = 0
        self.begun = path is None

    def open_existing(self) -> int:
        """Open the existing output for a resume (nothing changed); returns its length."""
        try:
            self.fd = os.open(self.path, os.O_RDWR)
        except FileNotFoundError:
            self.size = 0
            return 0
        except OSError as exc:
            raise InputError(f"{self.path}: cannot open the output: {exc.strerror}",
                             path=self.path) from None
        self.size = os.fstat(self.fd).st_size
        return self.size

    def read(self, start: int, end: int) -> bytes:
        if self.fd is None or end <= start:
            return b""
        return os.pread(self.fd, end - start, start)

    def create(self) -> None:
        """Start the output anew (a fresh run)."""
        if self.fd is not None:
            os.close(self.fd)
        try:
            self.fd = os.open(self.path, os.O_RDWR | os.O_CREAT | os.O_TRUNC, 0o666)
        except OSError as exc:
            raise InputError(f"{self.path}: cannot write the output: {exc.strerror}",
                             path=self.path) from None
        self.size = 0

    def truncate(self, length: int) -> None:
        if self.fd is None:
            self.create()
        os.ftruncate(self.fd, length)
        self.size = length

    def write(self, text: str) -> None:
        if not text:
            return
        if self.path is None:
            self.fh.write(text)
            self.fh.flush()
            return
        data = memoryview(text.encode("utf-8"))
        while data:
            n = os.pwrite(self.fd, data, self.size)
            data = data[n:]
            self.size += n

    def sync(self) -> None:
        if self.fd is not None:
            os.fsync(self.fd)

    def close(self) -> None:
        if self.fd is not None:
            os.close(self.fd)
            self.fd = None


class _Signals:
    """Ctrl-C, SIGTERM and SIGHUP (the terminal closed; left alone where it is ignored, as
    under ``nohup``) stop the stream between batches (never in the middle of one, so that
    the output and the state stay consistent); while the stream waits for input they
    interrupt the wait."""

    def __init__(self):
        self.why = None
        self.reading = False
        self._old = {}

    def _handler(self, signum, frame):
        self.why = ("terminated" if signum == signal.SIGTERM else
                    "hung up" if signum == getattr(signal, "SIGHUP", None) else "interrupted")
        if self.reading:
            raise KeyboardInterrupt

    def __enter__(self):
        if threading.current_thread() is threading.main_thread():
            sigs = [signal.SIGINT, signal.SIGTERM]
            if hasattr(signal, "SIGHUP") and signal.getsignal(signal.SIGHUP) is not signal.SIG_IGN:
                sigs.append(signal.SIGHUP)
            for sig in sigs:
                self._old[sig] = signal.signal(sig, self._handler)
        return self

    def __exit__(self, *exc):
        for sig, old in self._old.items():
            signal.signal(sig, old)
        return False


class _Runner:
    """The state of one ``run_stream`` call (see the module docstring for its guarantees)."""

    def __init__(self, source, cfg, out: _Output, calibration, options, online, warn):
        self.source = source
        self.name = source.name
        self.cfg = cfg
        self.out = out
        self.state = None if out.path is None else state_path(out.path)
        self.calibration, self.options, self.online = calibration, options, online
        self.warn = warn
        self.parser = _Parser(cfg, source.name)
        self.proc: OnlineProcessor | None = None
        self.pending: list = []   # time text per sample given to the processor (None: filled)
        self.last_t = None
        self.last_f = None
        self.head: list = []      # samples before the processor starts
        self.next_save = None
        self.summary = StreamSummary()
        # the input up to the committed sample
        self.in_lines = 0
        self.in_bytes = 0
        self.in_hash = hashlib.sha256()
        self.in_first = None      # [SHA-256, line number] of the first line with a sample
        self.replayable = True
        self.uncommitted: deque = deque()   # (line number, raw) read after the committed point
        self.count = 0            # the sample clock at the committed point
        # a resume: lines to read again and check, and what they must hash to
        self.resumed = None       # the saved state's extra
        self.replay_left = 0
        self.decide_replay = False
        self.deciding: list = []  # lines of a resumed live source before its first sample

    # -- output ------------------------------------------------------------------------------
    def header(self) -> str:
        return ",".join(["time"] + [f"{p}{a}" for a in self.parser.axes for p in ("v", "p")]) + "\n"

    def begin(self) -> None:
        """Make the output ready for the first row: a fresh run saves a state of nothing
        done and creates the output; a resume cuts the output back to its committed length
        (first saving a state that records that length, so that a kill in between leaves a
        consistent pair)."""
        out = self.out
        if out.begun:
            return
        out.begun = True
        if self.resumed is None:
            self.save(None, self._extra(), keep=0, total=0)
            out.create()
            return
        keep = int(self.resumed["out"]["keep"])
        if out.size > keep:
            self.save(self._resumed_snapshot, self._extra(), keep=keep, total=keep)
            out.truncate(keep)
        elif out.fd is None:
            out.create()

    def emit(self, v, x) -> None:
        m = v.shape[0]
        if not m:
            return
        batch, self.pending = self.pending[:m], self.pending[m:]
        keep = [i for i, p in enumerate(batch) if p is not None]
        if keep:
            self.out.write(_fmt_rows([batch[i] for i in keep], v[keep], x[keep]))

    # -- input -------------------------------------------------------------------------------
    def take(self, raws) -> InputError | None:
        """Parse, check and process a batch of lines; returns the error of a bad line (the
        samples before it processed and committed) or None."""
        parsed = []
        error = None
        if self.decide_replay:
            raws = self._decide(raws)
        for raw in raws:
            if self.replay_left:
                self._replay(raw)
                continue
            line_no = self.parser.line_no + 1
            self.uncommitted.append((line_no, raw))
            try:
                p = self.parser.line(raw)
            except InputError as exc:
                error = exc
                break
            if p is not None:
                parsed.append(p)
                if self.in_first is None:
                    self.in_first = [_sha(raw), line_no]
        if self.replay_left or self.decide_replay:
            return None                   # the whole batch was read again and checked
        upto = self.parser.line_no - (1 if error is not None else 0)
        samples = self.parser.samples(parsed)
        if self.proc is None:
            self.head.extend(samples)
            if len(self.head) <= DT_STEPS:
                return error              # still learning the step; a stop handles the head
            n, _, err = self._good_head(self.head)
            if n <= DT_STEPS:
                # a bad step among the first samples: too few good ones to fix the nominal
                # step for good, so their start stays provisional (done by the stop)
                self.head = self.head[:n]
                return err
            samples, self.head = self.head, []
            _, err = self._start(samples, upto, self.parser.count, provisional=False)
            return err if err is not None else error
        err = self.feed(samples, upto, self.parser.count)
        return err if err is not None else error

    def _decide(self, raws) -> list:
        """A resumed live source: read again from its start when its first sample is the
        first sample read before (the same line at the same line number), otherwise
        continuing (a header sent again is skipped). Returns the lines to go on with (none
        while only header, comment and blank lines came)."""
        for i, raw in enumerate(raws):
            self.deciding.append(raw)
            if not self._has_sample(raw):
                continue
            lines, self.deciding = self.deciding, []
            self.decide_replay = False
            if (self.cfg.rate_hz is None and self.replayable and self.in_first is not None
                    and [_sha(raw), len(lines)] == list(self.in_first)):
                self.replay_left = self.in_lines
                self.in_lines, self.in_bytes, self.in_hash = 0, 0, hashlib.sha256()
            else:
                self.replayable = False
                self.begin()
            return lines + list(raws[i + 1:])
        return []

    def _has_sample(self, raw: bytes) -> bool:
        """Whether a line is more than a blank, comment or header line (undecodable: yes)."""
        try:
            text = raw.decode("utf-8").strip().lstrip("\ufeff")
        except UnicodeDecodeError:
            return True
        if not text or text.startswith("#"):
            return False
        return [f.strip() for f in text.split(self.cfg.delimiter)] != self.parser.names

    def _replay(self, raw: bytes) -> None:
        self.in_hash.update(raw + b"\n")
        self.in_bytes += len(raw) + 1
        self.in_lines += 1
        self.replay_left -= 1
        if self.replay_left == 0:
            expect = self.resumed["input"]
            if self.in_hash.hexdigest() != expect["sha256"] or self.in_bytes != expect["bytes"]:
                raise InputError(
                    f"{self.name}: lines 1 to {self.in_lines} differ from the input the stream "
                    f"had read when it stopped; a resume needs those lines unchanged (fix only "
                    f"the lines after line {self.in_lines}), or start again without --resume "
                    f"(nothing was changed)", path=self.name, row=self.in_lines)
            self.begin()

    def end_of_input(self) -> None:
        if self.replay_left:
            n = self.resumed["input"]["lines"]
            raise InputError(f"{self.name}: ends at line {self.in_lines}, before line {n}, where "
                             f"the stream had stopped; a resume needs the same input up to line "
                             f"{n}, or start again without --resume (nothing was changed)",
                             path=self.name, row=self.in_lines)

    # -- checks ------------------------------------------------------------------------------
    def _step(self, prev_t: float, s, dt: float):
        """Check the step from ``prev_t`` to sample ``s``; returns ``(error, missing)``."""
        cfg = self.cfg
        txt, t, _, line, _ = s
        step = t - prev_t
        where = f"line {line} (t = {t:.6g} s)"
        kw = {"column": cfg.time_col, "row": line, "time": t, "path": self.name, "text": txt}
        col = f"{self.name}: column '{cfg.time_col}'"
        if not step > 0:
            return InputError(f"{col}: expected strictly increasing time, got {shown(txt)} at "
                              f"{where} after t = {prev_t:.9g} s", **kw), 0
        if step > cfg.max_gap_factor * dt:
            missing = max(0, round(step / dt) - 1)
            if cfg.on_gap == "error":
                return InputError(f"{col}: expected a time step of {dt:.6g} s, got a gap of "
                                  f"{step:.6g} s ({missing} missing samples) at {where}; use "
                                  f"--on-gap interpolate", **kw), 0
            if missing * dt > cfg.max_fill_s:
                return InputError(f"{col}: expected a gap of at most {cfg.max_fill_s:g} s to fill "
                                  f"(--max-fill-s), got a gap of {step:.6g} s ({missing} missing "
                                  f"samples) at {where}", **kw), 0
            return None, missing
        if abs(step - dt) > cfg.jitter_rtol * dt:
            return InputError(f"{col}: expected a time step of {dt:.6g} s (+/- "
                              f"{100 * cfg.jitter_rtol:.0f} %), got {step:.6g} s at {where}",
                              **kw), 0
        return None, 0

    def _good_head(self, head):
        """The longest start of ``head`` whose steps pass the checks on its own nominal step
        (so that it equals an uninterrupted run over just those samples); returns
        ``(n, dt, error)``."""
        n, error = len(head), None
        while n >= 2:
            t = np.array([s[_T] for s in head[:n]])
            dt = nominal_dt(t)
            bad = None
            for j in range(1, n):
                err, _ = self._step(t[j - 1], head[j], dt)
                if err is not None:
                    bad = j
                    error = err
                    break
            if bad is None:
                return n, dt, error
            n = bad
        return n, None, error

    def _start(self, head, upto: int, count: int, *, provisional: bool):
        """Start the processor on the first samples and process the good ones (committing
        the input through line ``upto``, ``count`` samples, or through the line before a bad
        step); returns ``(n good, error of the bad step or None)``."""
        n, dt, error = self._good_head(head)
        if n < 2:
            if error is None:
                error = InputError(f"{self.name}: column '{self.cfg.time_col}': expected at least "
                                   f"2 samples, got {n}", column=self.cfg.time_col, path=self.name)
            return n, error
        f0 = self.options.f0_hz if self.options is not None else None
        if f0 is not None:
            from inscomp.thesis.pipeline import check_f0

            check_f0(f0, dt)
        self.proc = OnlineProcessor(self.cfg.method, self.parser.axes, dt,
                                    calibration=self.calibration, options=self.options,
                                    online=self.online)
        self._sanity(head[:n])
        self.begin()
        self.out.write(self.header())
        if error is not None:
            upto, count = head[n][_LINE] - 1, head[n][_INDEX]
        self.feed(head[:n], upto, count, provisional=provisional)
        return n, error

    def _sanity(self, head) -> None:
        """The unit and rate checks of ``inscomp process`` on the first samples, once."""
        import warnings

        from inscomp.validate import sanity_warnings

        rec = ImuRecord(time=np.array([s[_T] for s in head]), f_b=np.array([s[2] for s in head]),
                        axes=self.parser.axes, columns=self.parser.columns,
                        source=self.name)
        with warnings.catch_warnings(), np.errstate(all="ignore"):
            warnings.simplefilter("ignore")
            time_unit = "s" if self.cfg.rate_hz is not None else self.cfg.time_unit
            found = sanity_warnings(rec, accel_unit=self.cfg.accel_unit, time_unit=time_unit)
        for w in found:
            self.warn(f"{self.name}: {w}")

    # -- processing --------------------------------------------------------------------------
    def feed(self, samples, upto: int, count: int, *, provisional: bool = False):
        """Check the time steps, fill gaps if asked, process and write the samples; commit
        the input through line ``upto`` (``count`` samples on the clock), or through the line
        before the first bad sample, whose error is returned."""
        dt, summ = self.proc.dt, self.summary
        rows, texts = [], []
        error = None
        for s in samples:
            txt, t, f, line, index = s
            if self.last_t is not None:
                error, missing = self._step(self.last_t, s, dt)
                if error is not None:
                    upto, count = line - 1, index
                    break
                if missing:
                    q = np.arange(1, missing + 1)[:, None]
                    rows.extend(self.last_f + (f - self.last_f) * q / (missing + 1))
                    texts.extend([None] * missing)
                    summ.filled += missing
            self.last_t, self.last_f = t, f
            rows.append(f)
            texts.append(txt)
            if np.isnan(summ.first_time):
                summ.first_time = t
            summ.last_time = t
            summ.samples += 1
        if rows:
            self.pending.extend(texts)
            self.emit(*self.proc.push(np.asarray(rows)))
        if provisional:
            return error
        self._commit(upto, count)
        if self.state is not None and self.last_t is not None:
            if self.next_save is None:
                self.next_save = self.last_t + self.cfg.state_every_s
            if self.last_t >= self.next_save:
                self.save(self.proc.snapshot(), self._extra(), keep=self.out.size)
                self.next_save = self.last_t + self.cfg.state_every_s
        return error

    def _commit(self, upto: int, count: int) -> None:
        while self.uncommitted and self.uncommitted[0][0] <= upto:
            _, raw = self.uncommitted.popleft()
            self.in_hash.update(raw + b"\n")
            self.in_bytes += len(raw) + 1
        self.in_lines = upto
        self.count = count

    def stop(self) -> InputError | None:
        """Write the rows still delayed (see "Provisional rows") and save the state of the
        committed point with them; returns the error of a bad step among the first samples
        (found only now that their nominal step is known) or None."""
        snap = None if self.proc is None else self.proc.snapshot()
        extra = self._extra()
        keep = self.out.size
        error = None
        if self.proc is None and self.head:
            _, error = self._start(self.head, 0, 0, provisional=True)
        if self.proc is not None:
            self.emit(*self.proc.finish())
        if self.state is not None and self.out.begun:
            self.save(snap, extra, keep=keep)
        return error

    # -- state -------------------------------------------------------------------------------
    def _extra(self) -> dict:
        """The committed point, JSON-able (the output's part is added by :meth:`save`)."""
        s = self.summary
        started = self.proc is not None and self.in_lines > 0
        return {
            "kind": _KIND, "version": _VERSION,
            "config": _config(self.cfg),
            "input": {"lines": self.in_lines, "bytes": self.in_bytes,
                      "sha256": self.in_hash.hexdigest(), "first_sample": self.in_first,
                      "replayable": self.replayable},
            "parser": {"names": self.parser.names if started else
                       (list(self.cfg.columns) if self.cfg.columns else None),
                       "count": self.count},
            "pending": list(self.pending),
            "last_t": self.last_t,
            "last_f": None if self.last_f is None else [float(v) for v in self.last_f],
            "next_save": self.next_save,
            "summary": {"samples": s.samples, "filled": s.filled, "first_time": s.first_time,
                        "last_time": s.last_time} if started else None,
        }

    def save(self, snap, extra: dict, *, keep: int, total: int | None = None) -> None:
        """Save the state atomically, after the output is on disk."""
        if self.state is None:
            return
        self.out.sync()
        total = self.out.size if total is None else total
        start = max(0, keep - TAIL_BYTES)
        extra = dict(extra, out={"keep": keep, "bytes": total, "tail_from": start,
                                 "tail_sha256": _sha(self.out.read(start, total))})
        save_state(self.state, snap, extra)

    def restore(self) -> None:
        """Take up the saved state: check it, the settings and the output (nothing is
        changed until the input has been checked too)."""
        out_path, state = self.out.path, self.state
        size = self.out.open_existing()
        if not state.exists():
            if self.out.fd is None:
                self.summary.notes.append(f"nothing to resume ({out_path} and {state} do not "
                                          f"exist): started from the beginning")
                return
            raise ConfigError(f"{out_path}: no saved state {state} to resume from; start again "
                              f"without --resume (nothing was changed)", path=out_path)
        proc, extra = load_state(state)
        if extra.get("kind") != _KIND or extra.get("version") != _VERSION:
            raise ConfigError(f"{state}: not a state of this inscomp stream (an older version?); "
                              f"start again without --resume (nothing was changed)", path=state)
        try:
            self._check_settings(proc, extra)
            self._check_output(size, extra["out"])
            self._take_up(proc, extra)
        except (KeyError, TypeError, ValueError) as exc:
            if isinstance(exc, (ConfigError, InputError)):
                raise
            raise ConfigError(f"{state}: not a stream state inscomp can read (damaged); start "
                              f"again without --resume (nothing was changed)", path=state) from None

    def _check_settings(self, proc, extra) -> None:
        saved = extra["config"]
        now = _config(self.cfg)
        for key in now:
            if key not in _MAY_CHANGE and saved.get(key) != now[key]:
                raise ConfigError(f"{self.state}: the saved stream ran with "
                                  f"{_OPTIONS.get(key, key)} {_show_setting(saved.get(key))}, this "
                                  f"run with {_show_setting(now[key])}; resume with the same "
                                  f"settings, or start again without --resume (nothing was "
                                  f"changed)", path=self.state)
        if proc is None:
            return
        here = OnlineProcessor(self.cfg.method, proc.axes, proc.dt, calibration=self.calibration,
                               options=self.options, online=self.online).settings()
        there = proc.settings()
        from inscomp.thesis.online import _canon

        for key in ("calibration", "options", "online"):
            if _canon(here[key]) != _canon(there[key]):
                raise ConfigError(f"{self.state}: the saved stream ran with other "
                                  f"{_OPTIONS[key]} settings than this run; resume with the same "
                                  f"settings, or start again without --resume (nothing was "
                                  f"changed)", path=self.state)

    def _check_output(self, size: int, rec: dict) -> None:
        out_path = self.out.path
        total, keep, start = int(rec["bytes"]), int(rec["keep"]), int(rec["tail_from"])
        if not 0 <= start <= keep <= total:
            raise ValueError("inconsistent output record")
        if size < total:
            raise InputError(f"{out_path}: is {size} bytes long, shorter than the {total} bytes "
                             f"the stream had written when it saved {self.state.name}: the output "
                             f"was changed since; resume refused (nothing was changed), start "
                             f"again without --resume", path=out_path)
        if _sha(self.out.read(start, total)) != rec["tail_sha256"]:
            raise InputError(f"{out_path}: its last lines are not those the stream had written "
                             f"when it saved {self.state.name}: the output was changed since; "
                             f"resume refused (nothing was changed), start again without "
                             f"--resume", path=out_path)

    def _take_up(self, proc, extra) -> None:
        self.resumed = extra
        self._resumed_snapshot = None if proc is None else proc.snapshot()
        inp = extra["input"]
        self.in_lines, self.in_bytes = int(inp["lines"]), int(inp["bytes"])
        self.in_first, self.replayable = inp["first_sample"], bool(inp["replayable"])
        names = extra["parser"]["names"]
        self.parser.names = None if names is None else list(names)
        self.parser.setup()
        self.parser.line_no = self.in_lines
        self.parser.count = self.count = int(extra["parser"]["count"])
        self.proc = proc
        self.pending = list(extra["pending"])
        self.last_t = None if extra["last_t"] is None else float(extra["last_t"])
        self.last_f = None if extra["last_f"] is None else np.asarray(extra["last_f"], float)
        self.next_save = extra["next_save"]
        if extra["summary"] is not None:
            s, d = self.summary, extra["summary"]
            s.samples, s.filled = int(d["samples"]), int(d["filled"])
            s.first_time, s.last_time = float(d["first_time"]), float(d["last_time"])
        if self.in_lines == 0:
            self.begin()
        elif self.source.replay:
            if not self.replayable:
                raise ConfigError(f"{self.name}: the stream continued from a live source when it "
                                  f"was last resumed; it cannot be checked against this file: "
                                  f"resume from the live source, or start again without --resume",
                                  path=self.name)
            self.replay_left = self.in_lines
            self.in_lines, self.in_bytes, self.in_hash = 0, 0, hashlib.sha256()
        else:
            self.decide_replay = True


def _config(cfg: StreamConfig) -> dict:
    """The settings of ``cfg`` as JSON values."""
    d = asdict(cfg)
    return {k: (list(v) if isinstance(v, tuple) else v) for k, v in d.items()}


def _show_setting(value) -> str:
    if value is None:
        return "(not given)"
    if isinstance(value, list):
        return shown(",".join(map(str, value)))
    return shown(value)


def run_stream(source: _Source, cfg: StreamConfig, *, out_path: Path | None,
               calibration=None, options=None, online: OnlineOptions | None = None,
               resume: bool = False, out_fh=None, warn=None) -> StreamSummary:
    """Process a stream until its end or an interrupt; returns the summary.

    Parameters
    ----------
    source : from :func:`open_source`
    cfg : StreamConfig
    out_path : Path, optional
        Output CSV; ``None`` writes to ``out_fh`` (standard output) without a state file.
    calibration, options, online
        As for :class:`inscomp.thesis.online.OnlineProcessor`.
    resume : bool
        Continue from ``out_path``'s saved state (see the module docstring).
    out_fh : text file, optional
        Where to write when ``out_path`` is None.
    warn : callable, optional
        ``warn(text)`` for each unit or rate warning about the first samples, as soon as they
        are known (default: collected in the summary's notes).

    Raises
    ------
    InputError
        On a bad line (see the module docstring: every good row before it written, the state
        saved exactly before it), or on a resume whose output or input does not match the
        saved state (nothing changed).
    ConfigError
        For settings no stream can use, a damaged state, or a resume with other settings.
    """
    wall0 = _time.perf_counter()
    out = _Output(None if out_path is None else Path(out_path), out_fh)
    summary_notes: list = []
    run = _Runner(source, cfg, out, calibration, options, online,
                  warn if warn is not None else summary_notes.append)
    error = None
    try:
        if resume:
            if out_path is None:
                raise ConfigError("resume needs an output file (the state is saved beside it)")
            run.restore()
        with _Signals() as stop:
            try:
                while stop.why is None:
                    stop.reading = True
                    try:
                        lines = source.lines()
                    finally:
                        stop.reading = False
                    if lines is None:
                        run.end_of_input()
                        break
                    if not lines:
                        continue
                    run.summary.lines += len(lines)
                    error = run.take(lines)
                    if error is not None:
                        break
            except KeyboardInterrupt:
                pass
            if stop.why is not None:
                run.summary.stopped = stop.why
            if not (run.replay_left or run.decide_replay):
                # (else it stopped before the replayed input was checked: nothing changed)
                head_error = run.stop()
                # a bad step among the first samples comes before a bad line read later;
                # "too few samples" only matters without another error
                if head_error is not None and (error is None or head_error.row is not None):
                    error = head_error
    finally:
        out.close()
        source.close()
    if error is not None:
        raise error
    s = run.summary
    s.notes = summary_notes + s.notes
    s.wall_s = _time.perf_counter() - wall0
    if run.proc is not None:
        s.events = list(run.proc.events)
        s.locked = run.proc.locked
        s.f0_hz = run.proc.f0_hz
        v, x = run.proc.velocity_position()
        s.v_last, s.x_last = v.tolist(), x.tolist()
        s.axes = run.proc.axes
    return s
