"""What the commands share: the common input options, reading with them, progress stages.

Only typer and the standard library are imported here; the library modules are imported
inside the functions, so that ``inscomp --help`` answers at once.
"""

from __future__ import annotations

import sys
from contextlib import contextmanager
from pathlib import Path

import typer

from inscomp.errors import about_file

__all__ = ["Stages", "stages", "Quiet", "input_options", "read_input", "parse_band",
           "RunProgress", "open_input", "echo_notes", "PROGRESS_AFTER_S"]


class Stages:
    """Progress over named stages on stderr (silent with --quiet or when not a terminal)."""

    def __init__(self, names, quiet: bool):
        self.names = list(names)
        self.quiet = quiet or not sys.stderr.isatty()
        self._progress = None

    def __enter__(self):
        if not self.quiet:
            from rich.console import Console
            from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

            self._progress = Progress(TextColumn("{task.description:<12}"), BarColumn(),
                                      TextColumn("{task.completed}/{task.total}"),
                                      TimeElapsedColumn(), console=Console(stderr=True),
                                      transient=True)
            self._progress.start()
            self._task = self._progress.add_task(self.names[0], total=len(self.names))
        return self

    def next(self, name: str):
        if self._progress is not None:
            self._progress.update(self._task, advance=1, description=name)

    def __exit__(self, *exc):
        if self._progress is not None:
            self._progress.stop()
        return False


@contextmanager
def stages(names, quiet):
    with Stages(names, quiet) as s:
        yield s


#: Seconds a run goes on before its progress bar appears (``INSCOMP_PROGRESS_AFTER_S``).
PROGRESS_AFTER_S = 2.0


class RunProgress:
    """A progress bar on stderr for a run over a file in chunks: the pass, the share of the
    file read, rows per second and the time left.

    Shown only on a terminal, not with ``--quiet``, and only once the run has lasted
    :data:`PROGRESS_AFTER_S` (a short run prints nothing); rich is imported only then.

    Parameters
    ----------
    size : int
        Bytes of the file (the chunks report how far they have read).
    passes : list of str
        The passes of the run, in order.
    quiet : bool
    """

    def __init__(self, size: int, passes, quiet: bool):
        import os
        import time

        self.size = max(int(size), 1)
        self.passes = list(passes)
        self.enabled = not quiet and sys.stderr.isatty()
        self.after = float(os.environ.get("INSCOMP_PROGRESS_AFTER_S", PROGRESS_AFTER_S))
        self._clock = time.monotonic
        self.t0 = self._clock()
        self._pass = -1
        self._rows = 0
        self._pass_t0 = self.t0
        self._last = self.t0
        self._progress = None
        self._task = None

    def __call__(self, index: int, chunk) -> None:
        now = self._clock()
        if index != self._pass:
            # the pass began when the previous one last reported (its first chunk has been
            # read since), or when the run did: its first chunk's rows are not counted as
            # read in no time
            self._pass, self._rows, self._pass_t0 = index, 0, self._last
        self._last = now
        self._rows += chunk.n
        if not self.enabled:
            return
        if self._progress is None:
            if now - self.t0 < self.after:
                return
            self._start()
        rate = f"{self._rows / max(now - self._pass_t0, 1e-9) / 1e6:.2f} M rows/s"
        name = self.passes[index] if index < len(self.passes) else ""
        label = f"{name} ({index + 1}/{len(self.passes)})" if len(self.passes) > 1 else name
        done = index * self.size + min(chunk.position, self.size)
        self._progress.update(self._task, completed=done, description=label,
                              rate=rate, total=self.size * len(self.passes))

    def _start(self) -> None:
        from rich.console import Console
        from rich.progress import (
            BarColumn,
            Progress,
            TaskProgressColumn,
            TextColumn,
            TimeRemainingColumn,
        )

        self._progress = Progress(TextColumn("{task.description:<18}"), BarColumn(),
                                  TaskProgressColumn(), TextColumn("{task.fields[rate]}"),
                                  TimeRemainingColumn(), console=Console(stderr=True),
                                  transient=True)
        self._progress.start()
        self._task = self._progress.add_task("", total=self.size * len(self.passes),
                                             rate="")

    def __enter__(self) -> RunProgress:
        return self

    def __exit__(self, *exc) -> bool:
        if self._progress is not None:
            self._progress.stop()
        return False


# ---- common input options ----------------------------------------------------------------
# One definition, added to every command that reads an IMU table (see ``_input_options``).
_INPUT = [
    ("time_col", str, typer.Option("time", "--time-col",
                                   help="Name of the time column (colN without a header).")),
    ("accel_cols", list[str] | None, typer.Option(
        None, "--accel-cols", help="1 to 3 acceleration columns mapped to x, y, z in order (comma "
                                   "separated or repeated), or AXIS=NAME items such as z=acc_up; "
                                   "-NAME negates. Default: whichever of ax, ay, az are present.")),
    ("accel_unit", str, typer.Option("m/s2", "--accel-unit",
                                     help="Unit of the accelerations: m/s2, g, mg or counts "
                                          "(with --profile).")),
    ("time_unit", str, typer.Option("s", "--time-unit", help="Unit of the time column: s, ms, "
                                                             "us, ns or iso.")),
    ("columns", str | None, typer.Option(None, "--columns",
                                            help="Column names of a file without a header, comma "
                                                 "separated.")),
    ("profile", str | None, typer.Option(None, "--profile",
                                            help="Sensor profile (built-in name or TOML file) for "
                                                 "raw counts and saturation.")),
    ("on_gap", str, typer.Option("error", "--on-gap",
                                 help="Gaps: error (default), interpolate (fill missing samples; "
                                      "the output keeps only the input's rows) or split.")),
    ("max_fill_s", float | None, typer.Option(
        None, "--max-fill-s", help="With --on-gap interpolate: the longest gap filled [s] "
                                   "(default 10; longer gaps raise).")),
    ("on_jitter", str, typer.Option("error", "--on-jitter",
                                    help="Irregular steps: error (default) or nominal (treated as "
                                         "uniform at the mean step).")),
    ("on_unsorted", str, typer.Option("error", "--on-unsorted",
                                      help="Time going back: error or sort.")),
    ("on_duplicate", str, typer.Option("error", "--on-duplicate",
                                       help="Repeated time stamps: error or drop.")),
    ("on_repeat", str, typer.Option("keep", "--on-repeat",
                                    help="Samples repeating the previous one bit for bit: keep or "
                                         "drop.")),
    ("on_bad_line", str, typer.Option("error", "--on-bad-line",
                                      help="Lines with the wrong number of fields: error or "
                                           "skip.")),
    ("on_saturation", str, typer.Option("flag", "--on-saturation",
                                        help="Samples at full scale (with --profile): flag or "
                                             "error.")),
    ("time_offset_s", float, typer.Option(0.0, "--time-offset-s",
                                          help="Added to the time column [s] (e.g. 18 for ISO UTC "
                                               "times on GPS time).")),
]
_INPUT_NAMES = [name for name, _, _ in _INPUT]
Quiet = typer.Option(False, "--quiet", "-q", help="No progress bar, no notes.")


def input_options(fn):
    """Give command ``fn`` the common input options; it receives them as ``inp`` (a dict)."""
    import functools
    import inspect

    sig = inspect.signature(fn)
    extra = [inspect.Parameter(name, inspect.Parameter.KEYWORD_ONLY, default=opt, annotation=ann)
             for name, ann, opt in _INPUT]
    params = [p for p in sig.parameters.values() if p.name != "inp"]
    params = [p.replace(kind=inspect.Parameter.KEYWORD_ONLY) if p.kind == p.POSITIONAL_OR_KEYWORD
              and p.default is not inspect.Parameter.empty else p for p in params]

    @functools.wraps(fn)
    def wrapper(*args, **kw):
        inp = {name: kw.pop(name) for name in _INPUT_NAMES}
        return fn(*args, inp=inp, **kw)

    wrapper.__signature__ = sig.replace(parameters=params + extra)
    return wrapper


def _read_options(inp: dict, gyro: dict) -> tuple[dict, dict]:
    """The reader's and the policies' arguments of the common input options."""
    names = [c.strip() for c in inp["columns"].split(",")] if inp["columns"] else None
    read = dict(**gyro, time_col=inp["time_col"], accel_cols=inp["accel_cols"],
                accel_unit=inp["accel_unit"], time_unit=inp["time_unit"], names=names,
                profile=inp["profile"], on_bad_line=inp["on_bad_line"],
                time_offset_s=inp["time_offset_s"])
    policies = dict(on_gap=inp["on_gap"], on_jitter=inp["on_jitter"],
                    on_unsorted=inp["on_unsorted"], on_duplicate=inp["on_duplicate"],
                    on_repeat=inp["on_repeat"], on_saturation=inp["on_saturation"],
                    **({} if inp["max_fill_s"] is None else {"max_gap_s": inp["max_fill_s"]}))
    return read, policies


def open_input(path: Path, inp: dict, **gyro):
    """An IMU table to be read and validated chunk by chunk with the common input options
    (:class:`inscomp.validate.ValidatedChunks`); raises
    :class:`~inscomp.io.WholeFileNeeded` for what only :func:`read_input` reads."""
    from inscomp.validate.chunked import ValidatedChunks

    read, policies = _read_options(inp, gyro)
    with about_file(path, "a CSV or Parquet table"):
        return ValidatedChunks(path, read=read, **policies)


def echo_notes(notes, warnings, quiet: bool) -> None:
    """A run's notes and warnings on stderr (not with --quiet)."""
    if quiet:
        return
    for note in notes:
        typer.echo(f"inscomp: note: {note}", err=True)
    for warning in warnings:
        warn_line(warning)


def warn_line(text: str) -> None:
    """One ``inscomp: warning: ...`` line on stderr."""
    typer.echo(f"inscomp: warning: {text}", err=True)


def read_input(path: Path, inp: dict, quiet: bool, **gyro):
    """Read and validate an IMU table with the common input options (and ``gyro_cols``,
    ``gyro_unit`` where a command has them); notes go to stderr."""
    from inscomp.validate import load_imu

    names = [c.strip() for c in inp["columns"].split(",")] if inp["columns"] else None
    with about_file(path, "a CSV or Parquet table"):
        val = load_imu(path, **gyro, time_col=inp["time_col"], accel_cols=inp["accel_cols"],
                       accel_unit=inp["accel_unit"], time_unit=inp["time_unit"], names=names,
                       profile=inp["profile"], on_gap=inp["on_gap"], on_jitter=inp["on_jitter"],
                       on_unsorted=inp["on_unsorted"], on_duplicate=inp["on_duplicate"],
                       on_repeat=inp["on_repeat"], on_bad_line=inp["on_bad_line"],
                       on_saturation=inp["on_saturation"], time_offset_s=inp["time_offset_s"],
                       **({} if inp["max_fill_s"] is None else {"max_gap_s": inp["max_fill_s"]}))
    if not quiet:
        for note in val.notes:
            typer.echo(f"inscomp: note: {note}", err=True)
        for warning in val.warnings:
            typer.echo(f"inscomp: warning: {warning}", err=True)
    return val




def parse_band(text: str):
    from inscomp.errors import ConfigError

    try:
        lo, hi = (float(v) for v in text.split(":"))
    except ValueError:
        raise ConfigError(f"Expected --band F_MIN:F_MAX in Hz, got {text!r}") from None
    return lo, hi


def imu_table_chunks(path, fmt, tag, mapping, time_unit, accel_unit, gyro_unit):
    """An :class:`~inscomp.io.ImuChunks` reader of a plain 6-DOF IMU table (``navigate``,
    ``motion``), or None where the whole-file reader must read it (a raw RTKLIB log, a ROS
    bag, a form the chunked reader leaves to the whole-file one). ``mapping``: the
    ``--imu-cols`` fields (:func:`~inscomp.io.formats.imu_column_mapping`)."""
    from inscomp.errors import InputError
    from inscomp.io import ImuChunks, WholeFileNeeded
    from inscomp.io.formats import detect_format, imu_column_mapping

    path = Path(path)
    if tag is not None or fmt not in ("auto", "table", "csv") or not path.exists():
        return None
    if fmt == "auto" and detect_format(path, what="an IMU log") != "table":
        return None
    cols = imu_column_mapping(mapping)
    try:
        reader = ImuChunks(path, time_col=cols["time"],
                           accel_cols=[cols[a] for a in ("ax", "ay", "az")],
                           accel_unit=accel_unit or "m/s2", time_unit=time_unit,
                           gyro_cols=[cols[c] for c in ("gx", "gy", "gz")],
                           gyro_unit=gyro_unit or "rad/s")
    except WholeFileNeeded:
        return None
    if len(reader.axes) != 3:
        raise InputError(f"{path}: expected 3 accelerometer axes for navigation, got "
                         f"{len(reader.axes)}")
    return reader
