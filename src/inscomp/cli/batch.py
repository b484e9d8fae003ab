"""The ``inscomp batch`` command: any command of the app over many logs, on Dask.

``inscomp batch COMMAND INPUTS... [COMMAND's options] --out DIR [--workers N | --scheduler
ADDR] [--resume] [--format csv|parquet] [--report]``.

The command is generic over the commands registered on the app: a command can be batched
when it reads one log (its one file argument, or its first required file option, such as
``navigate --imu``) and writes one file ``--out``. Its options are taken from its own
signature, so they apply to every log with the same names, types and checks as in the
single command; every other file option of it (``--gnss``, ``--calibration``, ...) may be
given once for all logs or found beside each log by ``--NAME-pattern``. On the workers, the
command's own function runs on each log with its outputs in a work folder; the library
stage :mod:`inscomp.batch` does the rest (keys, cluster, moves, summary). The key figures
of each command for the summary are read back from its outputs here (:data:`_FIGURES`).

Only typer and the standard library are imported at module level, so that ``inscomp
--help`` stays fast.
"""

from __future__ import annotations

import inspect
import os
import re
import shlex
from copy import copy
from dataclasses import dataclass
from pathlib import Path

import typer

__all__ = ["register", "batchable", "CommandRunner"]

# the output extension of commands that do not write a table (the others follow --format)
_FIXED_EXT = {"calibrate": "json"}
_TABLE_FORMATS = ("csv", "parquet")
_BATCH_OPTIONS = ("inputs", "out", "workers", "scheduler", "resume", "format", "report",
                  "quiet")
_APP: list = []


# ---- which commands, and how ----------------------------------------------------------
@dataclass(frozen=True)
class _Spec:
    name: str
    callback: object
    params: dict            # name -> typer ParamMeta
    input: str              # the parameter that takes the log
    files: tuple            # other input files: fixed for all, or --NAME-pattern
    report: bool            # has a --report folder
    unused: tuple = ()      # other outputs (waves --spectra): not written by batch

    @property
    def ext(self) -> str | None:
        return _FIXED_EXT.get(self.name)


def _is_path(annotation) -> bool:
    return annotation is Path or (getattr(annotation, "__args__", None) is not None
                                  and Path in annotation.__args__)


def _declared_outputs(callback) -> tuple[tuple, tuple]:
    """The output files and folders a command declares with :func:`inscomp.outputs.writes`
    (read from its wrapper), or by the convention ``out`` and ``report``."""
    try:
        found = inspect.getclosurevars(callback).nonlocals
    except TypeError:
        found = {}
    files, folders = found.get("files"), found.get("folders")
    if isinstance(files, tuple) and isinstance(folders, tuple):
        return files, folders
    return ("out",), ("report",)


def batchable(app) -> dict:
    """The commands of ``app`` that ``batch`` can run, by name: those that read one log
    (a file argument, or a first required file option) and write one file ``--out``."""
    from typer.models import ArgumentInfo
    from typer.utils import get_params_from_function

    specs = {}
    for info in app.registered_commands:
        name = info.name or info.callback.__name__.replace("_", "-")
        if name == "batch":
            continue
        params = get_params_from_function(info.callback)
        out = params.get("out")
        out_files, out_folders = _declared_outputs(info.callback)
        if out is None or not _is_path(out.annotation) or "out" not in out_files:
            continue
        args = [n for n, p in params.items() if isinstance(p.default, ArgumentInfo)]
        outputs = set(out_files) | set(out_folders)
        paths = [n for n, p in params.items() if _is_path(p.annotation) and n not in outputs]
        if args:
            if len(args) != 1 or args[0] not in paths:
                continue
            inp = args[0]
        else:
            required = [n for n in paths if params[n].default.default is ...]
            if not required:
                continue
            inp = required[0]
        files = tuple(n for n in paths if n != inp)
        report = "report" in params and "report" in out_folders
        unused = tuple(n for n in params if n in outputs and n != "out"
                       and not (report and n == "report"))
        specs[name] = _Spec(name, info.callback, params, inp, files, report, unused)
    return specs


# ---- the command line of one batch ------------------------------------------------------
def _dash(name: str) -> str:
    return name.replace("_", "-")


def _batch_signature(spec: _Spec) -> inspect.Signature:
    """Batch's own options, the command's options (file options made optional), and one
    ``--NAME-pattern`` for each file option."""
    P = inspect.Parameter
    ext = spec.ext
    fmt_help = (f"{spec.name} writes {ext.upper()}; no format to choose." if ext else
                "Format of each log's output table: csv or parquet.")
    own = [
        P("inputs", P.POSITIONAL_OR_KEYWORD, annotation=list[str], default=typer.Argument(
            ..., metavar="INPUTS...", help="Logs: files, globs (quoted: expanded here, ** "
                                           "too) and @LIST files (one path or glob per line; "
                                           "relative to the list's folder).")),
        P("out", P.KEYWORD_ONLY, annotation=Path, default=typer.Option(
            ..., "--out", help="Output folder (new, or one an earlier batch made): "
                               "<name>.<ext> per log, summary.csv, summary.parquet, "
                               "index.html.")),
        P("workers", P.KEYWORD_ONLY, annotation=int | None, default=typer.Option(
            None, "--workers", min=1, help="Worker processes of the local Dask cluster, one "
                                           "thread each (default: the cores).")),
        P("scheduler", P.KEYWORD_ONLY, annotation=str | None, default=typer.Option(
            None, "--scheduler", help="Address of a running Dask scheduler (tcp://HOST:PORT) "
                                      "instead of a local cluster; its workers must see the "
                                      "inputs and --out at the same paths.")),
        P("resume", P.KEYWORD_ONLY, annotation=bool, default=typer.Option(
            False, "--resume", help="Keep the outputs of an earlier batch in --out and skip "
                                    "each log whose outputs are complete and whose content "
                                    "and settings are unchanged.")),
        P("format", P.KEYWORD_ONLY, annotation=str | None, default=typer.Option(
            None, "--format", help=fmt_help)),
    ]
    if spec.report:
        own.append(P("report", P.KEYWORD_ONLY, annotation=bool, default=typer.Option(
            False, "--report", help=f"Write each log's report ({spec.name} --report) into "
                                    f"reports/<name>/, linked from index.html.")))
    own.append(P("quiet", P.KEYWORD_ONLY, annotation=bool, default=typer.Option(
        False, "--quiet", "-q", help="No progress bar, no dashboard line, no summary lines.")))
    taken = {p.name for p in own}
    theirs = []
    for name, meta in spec.params.items():
        if name in (spec.input, "out", "report", "quiet", *spec.unused):
            continue
        if name in taken:  # pragma: no cover - a future command's option named like batch's
            raise RuntimeError(f"{spec.name}'s option {name} clashes with batch's own")
        default, annotation = meta.default, meta.annotation
        if name in spec.files and default.default is ...:
            default = copy(default)
            default.default = None
            annotation = annotation | None
        theirs.append(P(name, P.KEYWORD_ONLY, annotation=annotation, default=default))
    patterns = [P(f"{name}_pattern", P.KEYWORD_ONLY, annotation=str | None,
                  default=typer.Option(
                      None, f"--{_dash(name)}-pattern",
                      help=f"Find --{_dash(name)} beside each log: a file name or glob, "
                           f"relative to the log's folder, with {{stem}}, {{name}}, "
                           f"{{parent}} (e.g. '{{stem}}.pos', 'gnss*.csv')."))
                for name in spec.files]
    return inspect.Signature(own + theirs + patterns)


def _parse(spec: _Spec, args: list[str]) -> dict | None:
    """The batch's parameters from ``args``; None when only help was asked for."""
    def collect(**kw):
        return kw

    collect.__signature__ = _batch_signature(spec)
    collect.__doc__ = (f"Run '{spec.name}' on many logs (see 'inscomp {spec.name} --help'), "
                       f"on Dask.")
    sub = typer.Typer(add_completion=False, rich_markup_mode=None,
                      pretty_exceptions_enable=False)
    sub.command(spec.name)(collect)
    cmd = typer.main.get_command(sub)
    rv = cmd.main(args=list(args), prog_name=f"inscomp batch {spec.name}",
                  standalone_mode=False)
    return rv if isinstance(rv, dict) else None


# ---- what runs on a worker --------------------------------------------------------------
_WROTE = re.compile(r"^wrote .* \((\d+) (?:rows|epochs|samples)")
_SCORE = re.compile(r"^\s*(filter|smoother): horizontal error at \d+ withheld all epochs: RMS "
                    r"([-+0-9.eE]+) m, 95 % [-+0-9.eE]+ m, max ([-+0-9.eE]+) m")


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split()) or type(exc).__name__


@dataclass(frozen=True)
class CommandRunner:
    """Runs one registered command on one log, its outputs in a work folder (picklable:
    Dask sends it to the workers).

    Attributes
    ----------
    command : str
        The command's name.
    callback : callable
        The command's function as registered on the app.
    input : str
        The parameter that takes the log.
    ext : str
        Extension of the log's output.
    report : bool
        Write the command's ``--report`` folder too.
    command_line : tuple of str
        The batch's command line, recorded by each report.
    """

    command: str
    callback: object
    input: str
    ext: str
    report: bool
    command_line: tuple

    def __call__(self, task, work: Path) -> dict:
        import contextlib
        import io
        import warnings

        from inscomp.errors import InscompError
        from inscomp.report.html import set_command_line

        params = dict(task.params)
        out = work / f"{task.name}.{self.ext}"
        params["out"] = out
        report = work / "report" if self.report else None
        if self.report:
            params["report"] = report
        params["quiet"] = False
        set_command_line(self.command_line)
        err = io.StringIO()
        error = None
        # what the command prints on stdout (waves' table) is in its output file already
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(err), \
                warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                self.callback(**params)
            except InscompError as exc:
                error = _one_line(exc)
            except MemoryError:
                error = "out of memory (a record too long for this worker)"
            except OSError as exc:
                error = (f"{exc.filename}: {exc.strerror}" if exc.filename and exc.strerror
                         else _one_line(exc))
            except Exception as exc:  # a bug: the log fails alone, named as one
                error = f"internal error: {type(exc).__name__}: {_one_line(exc)}"
        lines = err.getvalue().splitlines()
        notes = [ln[len("inscomp: "):] for ln in lines if ln.startswith("inscomp: ")]
        notes += [f"warning: {' '.join(str(w.message).split())}" for w in caught]
        if error is not None:
            return {"status": "failed", "error": error, "notes": notes}
        rows = next((int(m.group(1)) for ln in lines if (m := _WROTE.match(ln))), None)
        figures_of = _FIGURES.get(self.command, _table_figures)
        try:
            figs, counted = figures_of(out, report, params, lines)
        except (OSError, ValueError, KeyError, IndexError, TypeError):
            figs, counted = {}, None       # an output the figures cannot be read from
        outputs = [(out.name, f"{task.name}.{self.ext}")]
        if report is not None and report.is_dir():
            outputs.append(("report", f"reports/{task.name}"))
        return {"status": "ok", "outputs": outputs, "output": outputs[0][1],
                "report": outputs[1][1] if len(outputs) > 1 else None,
                "rows": rows if rows is not None else counted, "figures": figs, "notes": notes}


# ---- key figures, read back from the outputs ------------------------------------------
def _table_tail(path: Path) -> tuple[int | None, dict, dict]:
    """(data rows or None, first row, last row) of a written table, values as written;
    reads only the ends of a CSV."""
    if path.suffix == ".parquet":
        import pyarrow.parquet as pq

        pf = pq.ParquetFile(path)
        n = pf.metadata.num_rows
        if n == 0:
            return 0, {}, {}
        first = pf.read_row_group(0).slice(0, 1).to_pylist()[0]
        last_group = pf.read_row_group(pf.metadata.num_row_groups - 1)
        last = last_group.slice(last_group.num_rows - 1, 1).to_pylist()[0]
        return n, first, last
    with open(path, "rb") as f:
        head = f.read(1 << 16).split(b"\n")
        size = f.seek(0, os.SEEK_END)
        f.seek(max(0, size - (1 << 16)))
        tail = [ln for ln in f.read().split(b"\n") if ln.strip()]
    names = head[0].decode().split(",")

    def row(line: bytes) -> dict:
        return dict(zip(names, line.decode().split(","), strict=False))

    if len(head) < 2 or not head[1].strip():
        return 0, {}, {}
    return None, row(head[1]), row(tail[-1])


def _float(value) -> float | None:
    """A number of a written table (text columns keep the input's text), or None."""
    try:
        return float(value)
    except (TypeError, ValueError):
        return None


def _duration(first: dict, last: dict) -> float | None:
    t0, t1 = _float(first.get("time")), _float(last.get("time"))
    return t1 - t0 if t0 is not None and t1 is not None else None


def _count_rows(path: Path) -> int:
    """Data rows of a written CSV: its lines but the header."""
    n, last = 0, b"\n"
    with open(path, "rb") as f:
        while block := f.read(1 << 20):
            n += block.count(b"\n")
            last = block[-1:]
    return max(0, n - 1 + (last != b"\n"))


def _table_figures(out, report, params, lines):
    rows, first, last = _table_tail(out)
    if rows is None and not any(_WROTE.match(ln) for ln in lines):
        rows = _count_rows(out)
    return {"duration_s": _duration(first, last)}, rows


def _waves_figures(out, report, params, lines):
    """The sea state of the window with the highest Hm0, and the highest wave of all, among
    the windows the quality tests did not flag (qc_flag 3 or 4); how many they flagged."""
    import csv

    if out.suffix == ".parquet":
        import pyarrow.parquet as pq

        table = pq.read_table(out).to_pylist()
    else:
        with open(out, newline="", encoding="utf-8") as f:
            table = list(csv.DictReader(f))
    figs = {}
    flagged = [w for w in table if _float(w.get("qc_flag")) in (3.0, 4.0)]
    if table and "qc_flag" in table[0]:
        figs["qc_flagged"] = len(flagged)
    windows = [w for w in table if _float(w.get("hm0_m")) is not None
               and _float(w.get("qc_flag")) not in (3.0, 4.0)]
    if windows:
        top = max(windows, key=lambda w: _float(w["hm0_m"]))
        figs |= {"hm0_m": _float(top["hm0_m"]), "tp_s": _float(top.get("tp_s")),
                 "tm02_s": _float(top.get("tm02_s")),
                 "hmax_m": max((_float(w.get("hmax_m")) for w in windows
                                if _float(w.get("hmax_m")) is not None), default=None)}
    return figs, len(table)


def _process_figures(out, report, params, lines):
    import json

    rows, first, last = _table_tail(out)
    figs = {"duration_s": _duration(first, last), "f0_hz": params.get("f0_hz")}
    if report is not None and (report / "settings.json").is_file():
        settings = json.loads((report / "settings.json").read_text(encoding="utf-8"))
        f0 = (settings.get("segments") or [{}])[0].get("f0_hz")
        figs["f0_hz"] = f0 if isinstance(f0, (int, float)) else figs["f0_hz"]
    for a in "xyz":
        figs[f"p{a}_final_m"] = _float(last.get(f"p{a}"))
    return figs, rows


def _calibrate_figures(out, report, params, lines):
    import json
    import math

    cal = json.loads(Path(out).read_text(encoding="utf-8"))
    figs = {"duration_s": cal.get("duration_s")}
    for j, a in enumerate(cal.get("axes", [])):
        figs[f"bias_{a}_m_s2"] = cal["bias_m_s2"][j]
        figs[f"dv_{a}_m_s_per_step"] = cal["d_v"][j]
        figs[f"noise_{a}_m_s2"] = math.sqrt(cal["noise_var"][j])
    return figs, None


def _navigate_figures(out, report, params, lines):
    import math

    rows, first, last = _table_tail(out)
    figs = {"duration_s": _duration(first, last)}
    sd_n, sd_e = _float(last.get("sd_n")), _float(last.get("sd_e"))
    if sd_n is not None and sd_e is not None:
        figs["sd_h_final_m"] = math.hypot(sd_n, sd_e)
    for ln in lines:
        m = _SCORE.match(ln)
        if m:
            figs[f"{m.group(1)}_rms_m"] = float(m.group(2))
            figs[f"{m.group(1)}_max_m"] = float(m.group(3))
    return figs, rows


def _figure_columns(command: str):
    from inscomp.batch import Figure

    duration = Figure("duration_s", "log duration [s]", 1)
    if command == "process":
        return [duration, Figure("f0_hz", "f0 [Hz]", 5),
                *(Figure(f"p{a}_final_m", f"final p{a} [m]", 3) for a in "xyz")]
    if command == "calibrate":
        return [Figure("duration_s", "log duration [s]", 2),
                *(Figure(f"bias_{a}_m_s2", f"bias {a} [m/s²]", 5) for a in "xyz"),
                *(Figure(f"dv_{a}_m_s_per_step", f"d_v {a} [m/s per step]", 7) for a in "xyz"),
                *(Figure(f"noise_{a}_m_s2", f"noise σ {a} [m/s²]", 4) for a in "xyz")]
    if command == "navigate":
        return [duration, Figure("sd_h_final_m", "final horizontal σ [m]", 3),
                Figure("filter_rms_m", "outage error, filter, RMS [m]", 2),
                Figure("filter_max_m", "outage error, filter, max [m]", 2),
                Figure("smoother_rms_m", "outage error, smoother, RMS [m]", 2),
                Figure("smoother_max_m", "outage error, smoother, max [m]", 2)]
    if command == "waves":
        return [Figure("hm0_m", "Hm0, highest window that passed QC [m]", 2),
                Figure("tp_s", "Tp of that window [s]", 1),
                Figure("tm02_s", "Tm02 of that window [s]", 1),
                Figure("hmax_m", "Hmax, windows that passed QC [m]", 2),
                Figure("qc_flagged", "windows flagged by QC", 0)]
    return [duration]


_FIGURES = {"process": _process_figures, "calibrate": _calibrate_figures,
            "navigate": _navigate_figures, "waves": _waves_figures}


# ---- the command ------------------------------------------------------------------------
def _settings(spec: _Spec, params: dict, fmt: str, report: bool) -> dict:
    """What the key covers besides file contents: the command, its options (a file option
    as ``<file>``: its content enters the key by itself), the format, --report, inscomp (its
    version and the digest of its files)."""
    import inscomp
    from inscomp.batch.keys import code_sha256

    def plain(v):
        if isinstance(v, (list, tuple)):
            return [plain(x) for x in v]
        if isinstance(v, (str, os.PathLike)) and str(v) and os.path.isfile(v):
            return "<file>"
        return str(v) if isinstance(v, os.PathLike) else v

    return {"command": spec.name, "options": {k: plain(v) for k, v in sorted(params.items())},
            "format": fmt, "report": report, "inscomp": inscomp.__version__,
            "code": code_sha256()}


def _run(spec: _Spec, kw: dict, command_line: list[str]) -> int:
    import sys
    import time

    from inscomp.batch import (
        BatchFolder,
        Task,
        expand_inputs,
        find_beside,
        output_names,
        run_batch,
        settings_digest,
    )
    from inscomp.batch.keys import file_values
    from inscomp.errors import ConfigError, InputError

    t0 = time.perf_counter()
    inputs, out, workers, scheduler = kw["inputs"], kw["out"], kw["workers"], kw["scheduler"]
    resume, fmt, report, quiet = kw["resume"], kw["format"], kw.get("report", False), kw["quiet"]
    if workers is not None and scheduler is not None:
        raise ConfigError("Expected --workers N (a local cluster) or --scheduler ADDR (a "
                          "running one), got both")
    if spec.ext is not None:
        if fmt is not None and fmt != spec.ext:
            raise ConfigError(f"Expected no --format for {spec.name}, which writes "
                              f"{spec.ext.upper()}, got {fmt!r}")
        ext = spec.ext
    else:
        ext = fmt or "csv"
        if ext not in _TABLE_FORMATS:
            raise ConfigError(f"Expected --format csv or parquet, got {fmt!r}")
    params = {k: v for k, v in kw.items() if k not in _BATCH_OPTIONS
              and not k.endswith("_pattern")}
    patterns = {n: kw[f"{n}_pattern"] for n in spec.files if kw.get(f"{n}_pattern")}
    for n in spec.files:
        if n in patterns and params.get(n) is not None:
            raise ConfigError(f"Expected --{_dash(n)} FILE (one for all logs) or "
                              f"--{_dash(n)}-pattern PATTERN (one beside each), got both")
        if n not in patterns and params.get(n) is None \
                and spec.params[n].default.default is ...:
            raise ConfigError(f"Expected --{_dash(n)} FILE or --{_dash(n)}-pattern PATTERN: "
                              f"{spec.name} needs a {_dash(n)} file for each log")
    paths = expand_inputs(inputs)
    names = output_names(paths)
    shared = {**params, **{n: None for n in patterns}, **{n: None for n in spec.unused},
              **({"report": None} if spec.report else {})}
    settings = _settings(spec, {**params, **{f"{n}_pattern": p for n, p in patterns.items()}},
                         ext, report)
    digest = settings_digest(settings)
    plans, read = [], list(file_values(params).values())
    for i, (path, name) in enumerate(zip(paths, names, strict=True)):
        p = {**shared, spec.input: Path(path)}
        error = None
        for n, pattern in patterns.items():
            try:
                p[n] = Path(find_beside(path, pattern, f"--{_dash(n)}"))
                read.append(p[n])
            except InputError as exc:
                error = error or _one_line(exc)
        plans.append((i, path, name, p, error))
    line = shlex.join(["inscomp", *command_line])
    folder = BatchFolder.open(out, info={"command": spec.name, "settings": settings},
                              command_line=line, inputs=[*paths, *read], resume=resume)
    try:
        tasks = [Task(i, path, name, p, folder.complete_key(name) if resume else None, error)
                 for i, path, name, p, error in plans]
        runner = CommandRunner(spec.name, spec.callback, spec.input, ext, bool(report),
                               tuple(command_line))
        rows = run_batch(tasks, folder=folder, runner=runner, digest=digest,
                         figures=_figure_columns(spec.name),
                         title=f"inscomp batch {spec.name} — {len(tasks)} logs",
                         command_line=line, workers=workers, scheduler=scheduler, quiet=quiet)
    finally:
        folder.close()
    failed = [r for r in rows if r["status"] == "failed"]
    if not quiet:
        counts = {s: sum(r["status"] == s for r in rows) for s in ("ok", "failed", "skipped")}
        for r in failed[:10]:
            print(f"inscomp: failed: {r['error']}" if r["error"].startswith(r["input"]) else
                  f"inscomp: failed: {r['input']}: {r['error']}", file=sys.stderr)
        if len(failed) > 10:
            print(f"inscomp: ... and {len(failed) - 10} more failed (see the summary)",
                  file=sys.stderr)
        print(f"inscomp: batch {spec.name}: {len(rows)} logs, {counts['ok']} ok, "
              f"{counts['failed']} failed, {counts['skipped']} skipped in "
              f"{time.perf_counter() - t0:.1f} s; {out}/summary.csv, {out}/index.html",
              file=sys.stderr)
    return 1 if failed else 0


_HELP = """Usage: inscomp batch COMMAND INPUTS... [COMMAND's options] --out DIR
                     [--workers N | --scheduler tcp://HOST:PORT] [--resume]
                     [--format csv|parquet] [--report] [--NAME-pattern PATTERN]

  Run COMMAND on many logs, each log one task on a Dask cluster (local worker
  processes by default, or a running scheduler), and write DIR/<name>.<ext> per
  log (byte for byte what 'inscomp COMMAND' writes), DIR/summary.csv and
  .parquet (one row per log) and DIR/index.html (failures first).

  Commands: {commands}.
  'inscomp batch COMMAND --help' lists COMMAND's options with batch's own.

  Exit code: 0 when every log is ok or skipped, 1 when any failed, 2 for bad
  usage. A single long log is one serial task (the filters carry their state
  from sample to sample); only separate records run in parallel.
"""


def register(app: typer.Typer) -> None:
    """Add the ``batch`` command to ``app``; it batches the commands registered there."""
    _APP[:] = [app]

    @app.command("batch", add_help_option=False,
                 context_settings={"allow_extra_args": True, "ignore_unknown_options": True})
    def batch(ctx: typer.Context,
              command: str | None = typer.Argument(None, metavar="COMMAND",
                                                   help="The command to run on each log.")):
        """Run a command over many logs on Dask (a local cluster or a running one)."""
        from inscomp.errors import ConfigError

        specs = batchable(_APP[0])
        if command in (None, "--help", "-h"):
            typer.echo(_HELP.format(commands=", ".join(specs)))
            return 0
        if command not in specs:
            raise ConfigError(f"Expected a command that reads a log and writes --out, one of "
                              f"{', '.join(specs)}; got {command!r}")
        kw = _parse(specs[command], ctx.args)
        if kw is None:
            return 0
        return _run(specs[command], kw, ["batch", command, *ctx.args])
