"""``inscomp stream``: an unbounded stream of samples in, velocity and position out, live.

Input is text lines in the CSV layout of ``inscomp process`` -- a header line first, or the
column names given with ``columns`` -- from standard input, a file, or a serial port (the
thesis's UART link: any line-oriented ``pyserial`` device). Samples are validated as they
come (field count, numbers, finite values, strictly increasing time on the nominal step
found in the first :data:`inscomp.record.DT_STEPS` steps, gaps) and processed by
:class:`inscomp.online.OnlineProcessor`, whose numbers equal batch processing of the same
samples for any chunking (``inscomp process --online``).

Memory is constant: a bounded number of lines is read at a time, outputs are written and
flushed per batch, as whole lines. Every ``state_every_s`` of data (and on exit) the state is
saved atomically beside the output (``OUT.state``) with the output's length at that moment;
``resume`` truncates the output to that length, restores the state and skips input samples
not newer than the last one processed, so a crash or kill loses nothing but the work since
the last save and never leaves a malformed output.
"""

from __future__ import annotations

import os
import signal
import sys
import time as _time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .errors import ConfigError, InputError
from .io import ACCEL_UNITS, TIME_UNITS, parse_accel_cols
from .online import OnlineOptions, OnlineProcessor
from .record import DT_STEPS, nominal_dt

__all__ = ["StreamConfig", "StreamSummary", "run_stream", "open_source"]


@dataclass(frozen=True, kw_only=True)
class StreamConfig:
    """What ``inscomp stream`` was asked to do (see the CLI help for each field)."""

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

    def __post_init__(self):
        if self.accel_unit not in ACCEL_UNITS and self.accel_unit != "counts":
            raise ConfigError(f"Expected accel_unit in {sorted(ACCEL_UNITS) + ['counts']}, got "
                              f"{self.accel_unit!r}")
        if self.accel_unit == "counts" and self.profile is None:
            raise ConfigError("accel_unit 'counts' needs a sensor profile (--profile) to convert "
                              "the raw readings")
        if self.rate_hz is not None and not self.rate_hz > 0:
            raise ConfigError(f"Expected rate_hz > 0, got {self.rate_hz}")
        if self.time_unit not in TIME_UNITS:
            raise ConfigError(f"Expected time_unit in {sorted(TIME_UNITS)}, got {self.time_unit!r}")
        if self.on_gap not in ("error", "interpolate"):
            raise ConfigError(f"Expected on_gap 'error' or 'interpolate' for a stream, got {self.on_gap!r}")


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

    def text(self) -> str:
        span = self.last_time - self.first_time if self.samples else 0.0
        out = [f"inscomp stream: {self.stopped}; {self.samples} samples ({span:.3f} s of data) in "
               f"{self.wall_s:.2f} s" + (f", {self.filled} filled in gaps" if self.filled else "")]
        for n, what in self.events:
            out.append(f"  frequency {what} (sample {n})")
        if not self.locked:
            out.append("  frequency not locked yet (periodic estimates are NaN until it locks)")
        for a, v, x in zip(self.axes, self.v_last, self.x_last):
            out.append(f"  {a}: v = {v:+.6f} m/s, p = {x:+.6f} m")
        return "\n".join(out)


class _Source:
    """Line source over a file descriptor (stdin, a file, a pipe) or a pyserial port.

    Reads whatever bytes are available (at most 64 KiB), so that a live pipe or port is
    processed as its lines arrive.
    """

    def __init__(self, fd: int | None = None, serial=None, close_fd: bool = False,
                 replay: bool = False):
        self.fd = fd
        self.serial = serial
        self.close_fd = close_fd
        self.replay = replay          # a regular file: read again from the start on resume
        self._rest = b""

    def lines(self):
        """Complete lines now available (list of str, maybe empty); ``None`` at the end."""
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
        return [p.decode("utf-8", errors="replace").rstrip("\r") for p in parts]

    def close(self):
        if self.serial is not None:
            self.serial.close()
        elif self.close_fd:
            os.close(self.fd)


def open_source(spec: str, baud: int = 115200) -> _Source:
    """``-`` (stdin), a regular file or pipe, or a character device opened with pyserial."""
    if spec == "-":
        return _Source(fd=sys.stdin.fileno())
    path = Path(spec)
    if not path.exists():
        raise InputError(f"{spec}: no such file or device")
    import stat

    if stat.S_ISCHR(os.stat(spec).st_mode):
        try:
            import serial
        except ImportError:
            raise ConfigError("reading a serial port needs pyserial (pip install pyserial)") from None
        try:
            return _Source(serial=serial.Serial(spec, baudrate=baud, timeout=0.2))
        except (serial.SerialException, OSError) as exc:
            raise InputError(f"{spec}: cannot open the serial port: {exc}") from None
    try:
        return _Source(fd=os.open(spec, os.O_RDONLY), close_fd=True,
                       replay=stat.S_ISREG(os.stat(spec).st_mode))
    except OSError as exc:
        raise InputError(f"{spec}: cannot read: {exc}") from None


class _Parser:
    """Turns lines into (time text, time [s], f [m/s^2]) with checks and line numbers."""

    def __init__(self, cfg: StreamConfig):
        self.cfg = cfg
        self.names: list | None = list(cfg.columns) if cfg.columns else None
        self.line_no = 0
        self.count = 0           # samples parsed (the clock of a stream without a time column)
        self.spec = None
        if cfg.accel_unit == "counts":
            from .sensors import load_profile

            self.spec = load_profile(cfg.profile).accel
        self._setup()

    def _setup(self):
        if self.names is None:
            return
        names = self.names
        cfg = self.cfg
        if cfg.rate_hz is None and cfg.time_col not in names:
            raise InputError(f"expected time column '{cfg.time_col}' (or --time-col, or --rate-hz "
                             f"for lines without time), got columns {names}", column=cfg.time_col)
        self.mapping = parse_accel_cols(list(cfg.accel_cols) if cfg.accel_cols else None, names)
        for axis, name in self.mapping.items():
            if name not in names:
                raise InputError(f"expected acceleration column '{name}' for axis {axis}, got "
                                 f"columns {names}", column=name)
        self.i_time = None if cfg.rate_hz is not None else names.index(cfg.time_col)
        self.i_acc = [names.index(c) for c in self.mapping.values()]
        self.axes = tuple(self.mapping)
        self.acc_names = list(self.mapping.values())

    def parse(self, lines):
        """Parse ``lines``; returns ``(times, t, f, error)``: the samples before the first bad
        line, and that line's :class:`InputError` (or None)."""
        t_txt, rows = [], []
        try:
            self._parse(lines, t_txt, rows)
            error = None
        except InputError as exc:
            error = exc
        if not rows:
            return [], np.zeros(0), np.zeros((0, 1)), error
        arr = np.asarray(rows)
        if self.spec is not None:
            from .adc import counts_to_si

            f = counts_to_si(arr[:, 1:], self.spec, axes=self.axes)
        else:
            f = arr[:, 1:] * ACCEL_UNITS[self.cfg.accel_unit]
        t = arr[:, 0] if self.cfg.rate_hz is not None else arr[:, 0] * TIME_UNITS[self.cfg.time_unit]
        return t_txt, t, f, error

    def _parse(self, lines, t_txt, rows):
        cfg = self.cfg
        for raw in lines:
            self.line_no += 1
            text = raw.strip()
            if not text or text.startswith("#"):
                continue
            fields = [s.strip() for s in text.split(cfg.delimiter)]
            if self.names is None:
                self.names = [f.strip('"') for f in fields]
                self._setup()
                continue
            if fields == self.names:
                continue            # the header again (a resumed file, or --columns and a header)
            if len(fields) != len(self.names):
                raise InputError(f"line {self.line_no}: expected {len(self.names)} fields "
                                 f"({cfg.delimiter.join(self.names)}), got {len(fields)}",
                                 row=self.line_no)
            vals = []
            if self.i_time is None:        # no time column: the sample clock of --rate-hz
                t = self.count / cfg.rate_hz
                vals.append(t)
                t_txt.append((repr(t), self.line_no))
            idx = self.i_acc if self.i_time is None else [self.i_time] + self.i_acc
            col = self.acc_names if self.i_time is None else [cfg.time_col] + self.acc_names
            for i, name in zip(idx, col):
                try:
                    v = float(fields[i])
                except ValueError:
                    raise InputError(f"column '{name}': expected a number, got {fields[i]!r} at "
                                     f"line {self.line_no}", column=name, row=self.line_no) from None
                if not np.isfinite(v):
                    raise InputError(f"column '{name}': expected a finite number, got {fields[i]} "
                                     f"at line {self.line_no}", column=name, row=self.line_no)
                vals.append(v)
            if self.i_time is not None:
                t_txt.append((fields[self.i_time], self.line_no))
            self.count += 1
            rows.append(vals)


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


class _Runner:
    """The state of one ``run_stream`` call."""

    def __init__(self, cfg, out, out_path, calibration, options, online, replay=True):
        self.cfg = cfg
        self.replay = replay          # the source starts again from its beginning on resume
        self.out = out
        self.out_path = out_path
        self.state_path = None if out_path is None else out_path.with_name(out_path.name + ".state")
        self.calibration, self.options, self.online = calibration, options, online
        self.parser = _Parser(cfg)
        self.proc: OnlineProcessor | None = None
        self.pending: list = []   # time text per sample given to the processor (None: filled)
        self.last_t = None
        self.last_f = None
        self.next_save = None
        self.summary = StreamSummary()

    def header(self) -> str:
        return ",".join(["time"] + [f"{p}{a}" for a in self.parser.axes for p in ("v", "p")]) + "\n"

    def start(self, samples, write_header: bool) -> None:
        dt = nominal_dt(np.array([s[1] for s in samples]))
        if not dt > 0:
            raise InputError(f"column '{self.cfg.time_col}': expected strictly increasing time in "
                             f"the first samples", column=self.cfg.time_col)
        self.proc = OnlineProcessor(self.cfg.method, self.parser.axes, dt,
                                    calibration=self.calibration, options=self.options,
                                    online=self.online)
        if write_header:
            self.out.write(self.header())

    def feed(self, samples) -> None:
        """Check the time steps, fill gaps if asked, process, write."""
        cfg, dt, summ = self.cfg, self.proc.dt, self.summary
        rows = []
        for txt, t, f, line in samples:
            if self.last_t is not None:
                step = t - self.last_t
                where = f"line {line} (t = {t:.6g} s)"
                kw = dict(column=cfg.time_col, row=line, time=t)
                if step <= 0:
                    raise InputError(f"column '{cfg.time_col}': expected strictly increasing time, "
                                     f"got {txt} at {where} after {self.last_t!r}", **kw)
                if step > cfg.max_gap_factor * dt:
                    if cfg.on_gap == "error":
                        raise InputError(f"column '{cfg.time_col}': expected a time step of "
                                         f"{dt:.6g} s, got a gap of {step:.6g} s at {where}; use "
                                         f"--on-gap interpolate", **kw)
                    missing = int(round(step / dt)) - 1
                    for q in range(1, missing + 1):
                        rows.append(self.last_f + (f - self.last_f) * q / (missing + 1))
                        self.pending.append(None)
                    summ.filled += missing
                elif abs(step - dt) > cfg.jitter_rtol * dt:
                    raise InputError(f"column '{cfg.time_col}': expected a time step of {dt:.6g} s "
                                     f"(+/- {100 * cfg.jitter_rtol:.0f} %), got {step:.6g} s at "
                                     f"{where}", **kw)
            self.last_t, self.last_f = t, f
            rows.append(f)
            self.pending.append(txt)
            if np.isnan(summ.first_time):
                summ.first_time = t
            summ.last_time = t
            summ.samples += 1
        if rows:
            self.emit(*self.proc.push(np.asarray(rows)))
        if self.state_path is not None and self.last_t is not None:
            if self.next_save is None:
                self.next_save = self.last_t + cfg.state_every_s
            if self.last_t >= self.next_save:
                self.save()
                self.next_save = self.last_t + cfg.state_every_s

    def emit(self, v, x) -> None:
        m = v.shape[0]
        if not m:
            return
        batch, self.pending = self.pending[:m], self.pending[m:]
        keep = [i for i, p in enumerate(batch) if p is not None]
        if keep:
            self.out.write(_fmt_rows([batch[i] for i in keep], v[keep], x[keep]))
            self.out.flush()

    def save(self) -> None:
        if self.state_path is None or self.proc is None:
            return
        self.out.flush()
        os.fsync(self.out.fileno())
        s = self.summary
        self.proc.save(self.state_path, extra={
            "out_bytes": os.path.getsize(self.out_path), "pending": self.pending,
            "last_t": self.last_t, "last_f": None if self.last_f is None else list(map(float, self.last_f)),
            "first_t": s.first_time, "samples": s.samples, "filled": s.filled,
            "names": self.parser.names, "count": self.parser.count})

    def restore(self) -> float:
        """Continue from the saved state; returns the last time processed [s]."""
        if not self.state_path.exists():
            raise ConfigError(f"{self.out_path}: no saved state {self.state_path} to resume from")
        self.proc, extra = OnlineProcessor.load(self.state_path)
        if self.proc.method != self.cfg.method:
            raise ConfigError(f"{self.state_path}: the saved stream used method "
                              f"{self.proc.method!r}, this run {self.cfg.method!r}; resume with the "
                              f"same settings")
        with open(self.out_path, "r+b") as fh:
            fh.truncate(int(extra["out_bytes"]))
        self.pending = list(extra["pending"])
        self.last_t = float(extra["last_t"])
        self.last_f = np.asarray(extra["last_f"], float)
        s = self.summary
        s.samples, s.filled, s.first_time, s.last_time = (int(extra["samples"]), int(extra["filled"]),
                                                          float(extra["first_t"]), self.last_t)
        self.parser.names = extra["names"]
        self.parser._setup()
        if not self.replay:
            # a live source goes on from where it was: its sample clock too
            self.parser.count = int(extra["count"])
        return self.last_t


def run_stream(source: _Source, cfg: StreamConfig, *, out_path: Path | None,
               calibration=None, options=None, online: OnlineOptions | None = None,
               resume: bool = False, out_fh=None) -> StreamSummary:
    """Process a stream until its end or an interrupt; returns the summary.

    Parameters
    ----------
    source : from :func:`open_source`
    cfg : StreamConfig
    out_path : Path, optional
        Output CSV; ``None`` writes to ``out_fh`` (standard output) without a state file.
    calibration, options, online
        As for :class:`inscomp.online.OnlineProcessor`.
    resume : bool
        Continue from ``out_path``'s saved state.
    out_fh : text file, optional
        Where to write when ``out_path`` is None.

    Raises
    ------
    InputError
        On a malformed line, a time going backwards, or a gap the policy refuses; the
        output written so far stays valid and the state is saved.
    """
    wall0 = _time.perf_counter()
    if out_path is not None:
        mode = "a" if resume else "w"
        if resume and not out_path.exists():
            raise ConfigError(f"{out_path}: nothing to resume (no such output)")
        out = open(out_path, mode, encoding="utf-8", newline="")
    else:
        out = out_fh
    run = _Runner(cfg, out, out_path, calibration, options, online, replay=source.replay)
    skip_until = run.restore() if resume else None
    head: list = []
    why = {"stop": None}

    def on_term(signum, frame):
        why["stop"] = "terminated"
        raise KeyboardInterrupt

    old_term = signal.signal(signal.SIGTERM, on_term) if out_path is not None else None
    try:
        while True:
            lines = source.lines()
            if lines is None:
                break
            if not lines:
                continue
            run.summary.lines += len(lines)
            t_txt, t, f, error = run.parser.parse(lines)
            samples = [(t_txt[i][0], float(t[i]), f[i], t_txt[i][1]) for i in range(len(t_txt))]
            if skip_until is not None:
                samples = [s for s in samples if s[1] > skip_until]
            if run.proc is None:
                head.extend(samples)
                if len(head) >= DT_STEPS + 1 or (error is not None and len(head) >= 2):
                    run.start(head, write_header=True)
                    samples, head = head, []
                else:
                    samples = []
            if samples:
                run.feed(samples)       # the good samples before a bad line are kept
            if error is not None:
                if run.proc is not None:
                    run.emit(*run.proc.finish())
                raise error
        if run.proc is None and head:
            if len(head) < 2:
                raise InputError(f"column '{cfg.time_col}': expected at least 2 samples, got "
                                 f"{len(head)}", column=cfg.time_col)
            run.start(head, write_header=True)
            run.feed(head)
        if run.proc is not None:
            run.emit(*run.proc.finish())
    except KeyboardInterrupt:
        run.summary.stopped = why["stop"] or "interrupted"
    finally:
        if old_term is not None:
            signal.signal(signal.SIGTERM, old_term)
        try:
            if out_path is not None:
                run.save()
        finally:
            if out_path is not None:
                out.close()
            source.close()
    s = run.summary
    s.wall_s = _time.perf_counter() - wall0
    if run.proc is not None:
        s.events = list(run.proc.events)
        s.locked = run.proc.locked
        s.f0_hz = run.proc.f0_hz
        v, x = run.proc.velocity_position()
        s.v_last, s.x_last = v.tolist(), x.tolist()
        s.axes = run.proc.axes
    return s
