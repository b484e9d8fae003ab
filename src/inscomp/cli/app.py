"""The ``inscomp`` command line: a thin layer over the library.

Every command reads, validates, calls library functions and writes; errors about the input
or the usage print one line ``inscomp: error: ...`` on stderr and exit with code 2, with no
traceback and no output file left behind. Heavy modules are imported inside the commands so
that ``inscomp --help`` answers at once.
"""

from __future__ import annotations

import json
import sys
from contextlib import contextmanager
from pathlib import Path
from typing import Optional

import typer

from inscomp.errors import about_file
from inscomp.outputs import writes

app = typer.Typer(add_completion=False, no_args_is_help=True, pretty_exceptions_enable=False,
                  rich_markup_mode=None,
                  help="Low-cost inertial navigation: drift-compensated velocity and position, "
                       "GNSS/INS fusion, reports. Units SI; frames NED (n) and FRD body (b).")

EXIT_BAD_INPUT = 2


class _Stages:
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
def _stages(names, quiet):
    with _Stages(names, quiet) as s:
        yield s


def _fail(message: str) -> None:
    typer.echo(f"inscomp: error: {message}", err=True)
    raise SystemExit(EXIT_BAD_INPUT)


# ---- common input options ----------------------------------------------------------------
# One definition, added to every command that reads an IMU table (see ``_input_options``).
_INPUT = [
    ("time_col", str, typer.Option("time", "--time-col",
                                   help="Name of the time column (colN without a header).")),
    ("accel_cols", Optional[list[str]], typer.Option(
        None, "--accel-cols", help="1 to 3 acceleration columns mapped to x, y, z in order (comma "
                                   "separated or repeated), or AXIS=NAME items such as z=acc_up; "
                                   "-NAME negates. Default: whichever of ax, ay, az are present.")),
    ("accel_unit", str, typer.Option("m/s2", "--accel-unit",
                                     help="Unit of the accelerations: m/s2, g, mg or counts "
                                          "(with --profile).")),
    ("time_unit", str, typer.Option("s", "--time-unit", help="Unit of the time column: s, ms, "
                                                             "us, ns or iso.")),
    ("columns", Optional[str], typer.Option(None, "--columns",
                                            help="Column names of a file without a header, comma "
                                                 "separated.")),
    ("profile", Optional[str], typer.Option(None, "--profile",
                                            help="Sensor profile (built-in name or TOML file) for "
                                                 "raw counts and saturation.")),
    ("on_gap", str, typer.Option("error", "--on-gap",
                                 help="Gaps: error (default), interpolate (fill missing samples; the "
                                      "output keeps only the input's rows) or split.")),
    ("max_fill_s", Optional[float], typer.Option(
        None, "--max-fill-s", help="With --on-gap interpolate: the longest gap filled [s] "
                                   "(default 10; longer gaps raise).")),
    ("on_jitter", str, typer.Option("error", "--on-jitter",
                                    help="Irregular steps: error (default) or nominal (treated as "
                                         "uniform at the mean step).")),
    ("on_unsorted", str, typer.Option("error", "--on-unsorted", help="Time going back: error or sort.")),
    ("on_duplicate", str, typer.Option("error", "--on-duplicate",
                                       help="Repeated time stamps: error or drop.")),
    ("on_repeat", str, typer.Option("keep", "--on-repeat",
                                    help="Samples repeating the previous one bit for bit: keep or "
                                         "drop.")),
    ("on_bad_line", str, typer.Option("error", "--on-bad-line",
                                      help="Lines with the wrong number of fields: error or skip.")),
    ("on_saturation", str, typer.Option("flag", "--on-saturation",
                                        help="Samples at full scale (with --profile): flag or error.")),
    ("time_offset_s", float, typer.Option(0.0, "--time-offset-s",
                                          help="Added to the time column [s] (e.g. 18 for ISO UTC "
                                               "times on GPS time).")),
]
_INPUT_NAMES = [name for name, _, _ in _INPUT]
Quiet = typer.Option(False, "--quiet", "-q", help="No progress bar, no notes.")


def _input_options(fn):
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


def _read(path: Path, inp: dict, quiet: bool, **gyro):
    """Read and validate an IMU table with the common input options (and ``gyro_cols``,
    ``gyro_unit`` where a command has them); notes go to stderr."""
    from inscomp.io.table import load_imu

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


# ---- simulate ----------------------------------------------------------------------------
@app.command()
@writes(together=True)
def simulate(scenario: str = typer.Argument(..., help="thesis-stationary, thesis-oscillating, "
                                                      "agv-terminal or ship-waves."),
             out: Path = typer.Option(..., "--out", help="Output CSV (thesis scenarios) or "
                                                         "folder (navigation scenarios)."),
             seed: int | None = typer.Option(None, "--seed", min=0, help="Noise seed."),
             config: Path | None = typer.Option(None, "--config",
                                                   help="TOML file overriding the scenario's values."),
             quiet: bool = Quiet):
    """Simulate a scenario with its truth columns."""
    from inscomp.outputs import check_outputs
    from inscomp.sim import thesis as sim

    inputs = [config] if config is not None else []
    if scenario in sim.SCENARIOS:
        from inscomp.io.table import write_table

        check_outputs(inputs=inputs, files=[out])
        s = sim.simulate(scenario, seed=seed, config=config)
        write_table(out, s.columns)
        if not quiet:
            typer.echo(f"wrote {out} ({s.time.size} samples)", err=True)
        return
    try:
        from inscomp.sim import navsim
    except ImportError:
        navsim = None
    if navsim is not None and scenario in navsim.SCENARIOS:
        check_outputs(inputs=inputs, folders=[out])
        navsim.simulate_to_dir(scenario, out, seed=seed, config=config, quiet=quiet)
        return
    names = list(sim.SCENARIOS) + (list(navsim.SCENARIOS) if navsim is not None else [])
    _fail(f"unknown scenario {scenario!r}; expected one of {', '.join(names)}")


# ---- calibrate ---------------------------------------------------------------------------
@app.command()
@writes(files=("out",), together=True)
@_input_options
def calibrate(stationary: Path = typer.Argument(..., help="CSV/Parquet of the sensor at rest."),
              out: Path = typer.Option(..., "--out", help="Calibration JSON to write."),
              segment: str | None = typer.Option(None, "--segment",
                                                    help="START:END in seconds from the first sample."),
              kalman_model: str = typer.Option("random-walk", "--kalman-model",
                                               help="random-walk or constant-jerk."),
              cutoff_hz: float | None = typer.Option(None, "--cutoff-hz",
                                                        help="Denoising bandwidth [Hz] (default 5 % of the rate)."),
              rule: str = typer.Option("trapezoidal", "--rule", help="rectangular, trapezoidal or simpson."),
              quiet: bool = Quiet, inp: dict = None):
    """Constant drift gains d_v, d_p and the noise of a stationary record (thesis Table 1)."""
    from inscomp.thesis.calibration import calibrate as _calibrate
    from inscomp.thesis.calibration import parse_segment

    seg = parse_segment(segment)
    with _stages(["read", "calibrate", "write"], quiet) as st:
        val = _read(stationary, inp, quiet)
        st.next("calibrate")
        with about_file(stationary):
            cal = _calibrate(val.record, segment=seg, model=kalman_model, cutoff_hz=cutoff_hz,
                             rule=rule)
        st.next("write")
        cal.save(out)
    if not quiet:
        for warning in cal.notes:
            typer.echo(f"inscomp: warning: {warning}", err=True)
        for a, dv, dp, b in zip(cal.axes, cal.d_v, cal.d_p, cal.bias):
            typer.echo(f"{a}: d_v = {dv:+.7f} m/s per step, d_p = {dp:+.7f} m per step "
                       f"(bias {b:+.5f} m/s^2)", err=True)


# ---- spectrum ----------------------------------------------------------------------------
@app.command()
@_input_options
def spectrum(file: Path = typer.Argument(..., help="CSV/Parquet of accelerations."),
             as_json: bool = typer.Option(False, "--json", help="Print JSON for scripts."),
             band: str | None = typer.Option(None, "--band",
                                                help="F_MIN:F_MAX searched [Hz] (default: two cycles "
                                                     "of the record up to 2 Hz, the wave band)."),
             quiet: bool = Quiet, inp: dict = None):
    """Dominant frequency and period by FFT (the thesis's figure 15)."""
    from inscomp.thesis.spectrum import dominant_frequency

    val = _read(file, inp, quiet or as_json)
    rec = val.record
    from inscomp.thesis.spectrum import DEFAULT_F_MAX_HZ

    # the band process --method periodic* searches, unless told
    lo, hi = _parse_band(band) if band else (None, min(DEFAULT_F_MAX_HZ, 0.5 / val.dt))
    with about_file(file):
        spec = dominant_frequency(rec.f_b, 1.0 / val.dt, f_min=lo, f_max=hi)
    d = spec.as_dict()
    d["axes"] = list(rec.axes)
    if as_json:
        typer.echo(json.dumps(d))
    else:
        typer.echo(f"dominant frequency {spec.f0_hz:.6f} Hz, period {spec.period_s:.4f} s "
                   f"= {spec.period_samples} samples at {spec.fs_hz:g} Hz")
        for a, m in zip(rec.axes, spec.magnitude):
            typer.echo(f"  {a}: amplitude {m:.6g} m/s^2 at f0")


def _parse_band(text: str):
    from inscomp.errors import ConfigError

    try:
        lo, hi = (float(v) for v in text.split(":"))
    except ValueError:
        raise ConfigError(f"Expected --band F_MIN:F_MAX in Hz, got {text!r}") from None
    return lo, hi


# ---- process -----------------------------------------------------------------------------
@app.command()
@writes(files=("out",), folders=("report",), together=True)
@_input_options
def process(file: Path = typer.Argument(..., help="CSV/Parquet of accelerations."),
            method: str = typer.Option(..., "--method",
                                       help="none, constant, periodic-thesis or periodic."),
            out: Path = typer.Option(..., "--out", help="Output CSV/Parquet: time, vx, px, ..."),
            calibration: Path | None = typer.Option(None, "--calibration",
                                                       help="Calibration JSON from inscomp calibrate."),
            report: Path | None = typer.Option(None, "--report", help="Folder for an HTML report."),
            rule: str = typer.Option("trapezoidal", "--rule", help="rectangular, trapezoidal or simpson."),
            f0_hz: float | None = typer.Option(None, "--f0-hz",
                                                  help="Dominant frequency [Hz] instead of the FFT's."),
            band: str | None = typer.Option(None, "--band",
                                               help="F_MIN:F_MAX searched for the dominant frequency [Hz]."),
            reference_cols: list[str] | None = typer.Option(
                None, "--reference-cols",
                help="Reference position columns of the input for the report, AXIS=NAME (e.g. "
                     "'z=Heave [m]'): plotted beside the estimate, with correlation and RMS error."),
            tune_q: bool = typer.Option(False, "--tune-q",
                                        help="Tune the denoising filter's process noise on this "
                                             "record by maximum likelihood (offline)."),
            online: bool = typer.Option(False, "--online",
                                        help="Causal on-line form, as inscomp stream computes it "
                                             "(frequency learned on a sliding window) instead of "
                                             "the offline form (FFT of the whole record)."),
            quiet: bool = Quiet, inp: dict = None):
    """Velocity and position with no, constant or periodic drift compensation."""
    from inscomp.io.table import write_table
    from inscomp.thesis.calibration import Calibration
    from inscomp.thesis.pipeline import METHODS, ProcessOptions
    from inscomp.thesis.pipeline import process as _process

    if method not in METHODS:
        _fail(f"unknown method {method!r}; expected one of {', '.join(METHODS)}")
    cal = Calibration.load(calibration) if calibration is not None else None
    opts = ProcessOptions(rule=rule, f0_hz=f0_hz, band_hz=_parse_band(band) if band else None,
                          keep_filtered=report is not None, tune_q=tune_q)
    refs = _parse_refs(reference_cols)
    with _stages(["read", "process", "write"] + (["report"] if report else []), quiet) as st:
        val = _read(file, inp, quiet)
        st.next("process")
        if online:
            from inscomp.thesis.online import process_online as _run
        else:
            _run = _process
        with about_file(file):
            results = [_run(seg, method=method, dt=val.dt, calibration=cal, options=opts)
                       for seg in val.segments]
        st.next("write")
        cols = _output_columns(val, results)
        write_table(out, cols)
        if report is not None:
            st.next("report")
            from inscomp.report.thesis import process_report

            reference = None
            if refs:
                from inscomp.io.table import read_table

                ref_df = read_table(file, columns=list(refs.values()))
                reference = {a: ref_df[c].to_numpy(float) for a, c in refs.items()}
            process_report(report, val, results, source=str(file), reference=reference)
    if not quiet:
        typer.echo(f"wrote {out} ({len(next(iter(cols.values())))} rows)", err=True)


def _parse_refs(items) -> dict:
    from inscomp.errors import ConfigError

    refs = {}
    for item in items or []:
        if "=" not in item or item.split("=", 1)[0].strip() not in ("x", "y", "z"):
            raise ConfigError(f"Expected --reference-cols AXIS=NAME with AXIS x, y or z, got {item!r}")
        axis, name = (v.strip() for v in item.split("=", 1))
        refs[axis] = name
    return refs


def _output_columns(val, results) -> dict:
    import numpy as np

    time_parts, v_parts, x_parts, seg_parts = [], [], [], []
    for i, (seg, keep, res) in enumerate(zip(val.segments, val.keep, results)):
        t = seg.time_raw if seg.time_raw is not None else seg.time
        time_parts.append(np.asarray(t)[keep])
        v_parts.append(res.v[keep])
        x_parts.append(res.x[keep])
        seg_parts.append(np.full(int(keep.sum()), i, dtype=np.int64))
    cols = {"time": np.concatenate(time_parts)}
    v = np.concatenate(v_parts)
    x = np.concatenate(x_parts)
    for j, a in enumerate(results[0].axes):
        cols[f"v{a}"] = v[:, j]
        cols[f"p{a}"] = x[:, j]
    if len(val.segments) > 1:
        cols["segment"] = np.concatenate(seg_parts)
    return cols


# ---- demo --------------------------------------------------------------------------------
@app.command()
@writes(folders=("out",), together=True)
def demo(out: Path = typer.Option(Path("inscomp-demo"), "--out", help="Folder for the demo report."),
         seed: int = typer.Option(0, "--seed", min=0, help="Seed of the simulated records."),
         quiet: bool = Quiet):
    """The thesis experiments on built-in simulated data: metrics.json, figures, index.html."""
    from inscomp.report.demo import run_demo

    metrics = run_demo(out, seed=seed, quiet=quiet)
    typer.echo(f"wrote {out}/index.html and {out}/metrics.json")
    for method, m in metrics["methods"].items():
        worst = max(a["max_abs_m"] for a in m["position_error"].values())
        typer.echo(f"  {method:<16} max position error {worst:.4f} m")


# ---- allan -------------------------------------------------------------------------------
@app.command()
@writes(files=("profile_out",), folders=("report",), together=True)
@_input_options
def allan(file: Path = typer.Argument(..., help="CSV/Parquet of the sensor at rest (an hour or more)."),
          gyro_cols: str | None = typer.Option(None, "--gyro-cols",
                                                  help="Three angular-rate columns X,Y,Z."),
          gyro_unit: str = typer.Option("rad/s", "--gyro-unit", help="rad/s, deg/s or mdeg/s."),
          as_json: bool = typer.Option(False, "--json", help="Print JSON for scripts."),
          profile_out: Path | None = typer.Option(
              None, "--profile-out", help="Write a sensor profile TOML: the measured noise terms "
                                          "over the --profile given as template (range, ADC and "
                                          "the terms a rest record cannot show come from it)."),
          report: Path | None = typer.Option(None, "--report", help="Folder for an HTML report."),
          quiet: bool = Quiet, inp: dict = None):
    """Allan deviation of a record at rest: noise density, bias instability, rate random walk."""
    import numpy as np

    from inscomp.constants import G0
    from inscomp.sensors.allan import allan as _allan
    from inscomp.sensors.allan import profile_values

    if profile_out is not None:
        if inp["profile"] is None:
            from inscomp.errors import ConfigError

            raise ConfigError("--profile-out needs --profile NAME|FILE as the template (range, ADC "
                              "bits, scale factor and the terms a record at rest cannot show)")
    gcols = [c.strip() for c in gyro_cols.split(",")] if gyro_cols else None
    if gcols is not None and len(gcols) != 3:
        from inscomp.errors import ConfigError

        raise ConfigError(f"Expected --gyro-cols with 3 names X,Y,Z, got {gyro_cols!r}")
    val = _read(file, inp, quiet or as_json, gyro_cols=gcols, gyro_unit=gyro_unit)
    rec = val.record
    chans = [rec.f_b] + ([rec.omega_ib_b] if rec.omega_ib_b is not None else [])
    names = [f"a{a}" for a in rec.axes] + (["gx", "gy", "gz"] if rec.omega_ib_b is not None else [])
    kinds = ["accel"] * len(rec.axes) + (["gyro"] * 3 if rec.omega_ib_b is not None else [])
    if not (quiet or as_json):
        from inscomp.thesis.calibration import rest_warnings

        warnings = rest_warnings(rec.f_b, val.dt, rec.columns or names[:len(rec.axes)])
        if rec.omega_ib_b is not None:
            warnings += rest_warnings(rec.omega_ib_b, val.dt, gcols or names[len(rec.axes):],
                                      kind="gyro")
        for warning in warnings:
            typer.echo(f"inscomp: warning: {warning} (an Allan deviation is defined at rest)",
                       err=True)
    with about_file(file):
        results = _allan(np.concatenate(chans, axis=1), 1.0 / val.dt, names=names, kinds=kinds)
    if as_json:
        typer.echo(json.dumps({"fs_hz": 1.0 / val.dt, "duration_s": float(rec.time[-1] - rec.time[0]),
                               "channels": [r.as_dict() for r in results]}))
    else:
        for r in results:
            if r.kind == "accel":
                typer.echo(f"{r.name}: N = {r.noise_density / (G0 * 1e-6):8.1f} ug/sqrt(Hz) "
                           f"({r.noise_density * 60:.4f} m/s/sqrt(h)), B = "
                           f"{r.bias_instability / (G0 * 1e-3):.4f} mg at {r.tau_min_s:g} s, "
                           f"K = {r.rate_random_walk:.3g} m/s^3/sqrt(Hz)")
            else:
                typer.echo(f"{r.name}: N = {np.rad2deg(r.noise_density) * 60:8.3f} deg/sqrt(h), "
                           f"B = {np.rad2deg(r.bias_instability) * 3600:.2f} deg/h at "
                           f"{r.tau_min_s:g} s, K = {r.rate_random_walk:.3g} rad/s^2/sqrt(Hz)")
    if profile_out is not None:
        _write_profile(profile_out, inp["profile"], profile_values(results), str(file))
    if report is not None:
        from inscomp.report.html import Report, figure

        rep = Report(f"inscomp allan — {file}")
        fig, ax = figure(1, 2, width_in=11, height_in=4.2, sharex=False)
        for r in results:
            axis = ax[0, 0] if r.kind == "accel" else ax[0, 1]
            axis.loglog(r.taus_s, r.adev, marker=".", label=r.name)
        ax[0, 0].set_ylabel("Allan deviation [m/s²]")
        ax[0, 1].set_ylabel("Allan deviation [rad/s]")
        for a in ax[0]:
            a.set_xlabel("averaging time τ [s]")
            a.grid(True, which="both", alpha=0.3)
            a.legend(fontsize=8)
        rep.add_figure("allan", fig, "Overlapping Allan deviation per channel")
        rep.add_table("Noise terms (SI)", ["channel", "N [unit/√Hz]", "B [unit]", "τ at B [s]",
                                           "K [unit·√Hz]"],
                      [[r.name, r.noise_density, r.bias_instability, r.tau_min_s, r.rate_random_walk]
                       for r in results])
        rep.add_settings({"source": str(file), "fs_hz": 1.0 / val.dt, "n": rec.n})
        rep.write(report)


def _write_profile(path: Path, template: str, measured: dict, source: str) -> None:
    """The template profile's TOML with the measured noise terms in place of its own."""
    import tomllib
    from importlib import resources

    from inscomp.io.table import atomic_path
    from inscomp.sensors.profiles import PROFILES, load_profile

    load_profile(template)   # validates the name or file
    text = (resources.files("inscomp").joinpath("sensors", "data", f"{template}.toml")
            .read_text() if template in PROFILES else Path(template).read_text())
    base = tomllib.loads(text)
    # the names a profile may give each measured quantity (the gyro's white noise is also
    # written as an angle random walk)
    quantities = {"accel": (("noise_density",), ("bias_instability",), ("bias_random_walk",)),
                  "gyro": (("noise_density", "arw"), ("bias_instability",), ("bias_random_walk",))}
    lines = [f"# Sensor profile: the noise terms measured by inscomp allan on {source},",
             f"# everything else from the template profile '{template}'.",
             f"name = {json.dumps(str(base.get('name', template)) + '-measured')}",
             f"description = {json.dumps('measured from ' + Path(source).name + ' over ' + template)}"]
    for kind in ("accel", "gyro"):
        if kind not in base:
            continue
        lines.append(f"\n[{kind}]")
        mine = measured.get(kind, {})
        for key, val in base[kind].items():
            # a template term gives way to the measured term of the same quantity only
            if any(key.startswith(names) and any(m.startswith(names) for m in mine)
                   for names in quantities[kind]):
                continue
            lines.append(f"{key} = {json.dumps(val)}")
        for key, val in measured.get(kind, {}).items():
            lines.append(f"{key} = {json.dumps(val)}")
    with atomic_path(path) as tmp:
        tmp.write_text("\n".join(lines) + "\n")
        load_profile(tmp)    # what is written loads


def _register_groups():
    """The commands of the other groups (navigation, streaming, inspection and conversion)."""
    from inscomp.cli import io, nav, stream

    for group in (stream, nav, io):
        group.register(app)


_register_groups()


EXIT_INTERNAL = 1
EXIT_INTERRUPTED = 130


def _warning_line(message, category, filename, lineno, file=None, line=None) -> None:
    """A Python warning as one line of inscomp's, without the source file and line."""
    typer.echo(f"inscomp: warning: {_plain(message)}", err=True)


def _plain(text: str) -> str:
    """A message without Python internals: numpy scalar reprs as plain numbers, object reprs
    as their type's name, one line."""
    import re

    text = re.sub(r"np\.(?:float|int|uint|bool|str)_?\d*\(([^()]*)\)", r"\1", str(text))
    text = re.sub(r"<(?:[\w.]+\.)?(\w+) object at 0x[0-9a-fA-F]+>", r"\1", text)
    return " ".join(text.split())


def _os_error_text(exc: OSError) -> str:
    where = exc.filename if exc.filename is not None else None
    what = exc.strerror or _plain(exc)
    return f"{where}: {what}" if where is not None else what


def _click_exceptions():
    """The exception types of the click that typer runs on (vendored in recent typer)."""
    try:
        from typer._click import exceptions as ce
    except ImportError:  # typer releases that use click itself
        from click import exceptions as ce
    return ce.ClickException, ce.UsageError, typer.Abort


def main(argv=None) -> None:
    """Entry point: run the app and exit (``SystemExit``) with its code; every error becomes
    one line on stderr.

    Exit codes: 0 success; 2 bad usage or bad input (``inscomp: error: ...``, naming the
    file, the column, the line or time, and what was expected); 130 interrupted; 1 an
    internal error (a bug: one line asking to report it; ``--debug`` anywhere on the command
    line, or ``INSCOMP_DEBUG=1``, shows the traceback instead). Python warnings that reach
    the boundary are printed as ``inscomp: warning: ...`` lines.
    """
    import os
    import warnings

    from inscomp.errors import InscompError
    from inscomp.report.html import set_command_line

    args = list(sys.argv[1:] if argv is None else argv)
    debug = os.environ.get("INSCOMP_DEBUG", "") not in ("", "0")
    if "--debug" in args[: args.index("--") if "--" in args else len(args)]:
        debug = True
        args.remove("--debug")
    set_command_line(args)
    ClickException, UsageError, Abort = _click_exceptions()

    code = 0
    with warnings.catch_warnings():
        if not debug:
            warnings.showwarning = _warning_line
        try:
            rv = app(args=args, standalone_mode=False, prog_name="inscomp")
            code = rv if isinstance(rv, int) else 0
        except InscompError as exc:
            typer.echo(f"inscomp: error: {_plain(exc)}", err=True)
            code = EXIT_BAD_INPUT
        except UsageError as exc:
            exc.show()
            code = EXIT_BAD_INPUT
        except ClickException as exc:
            exc.show()
            code = exc.exit_code
        except Abort as exc:
            cause = exc.__cause__ or exc.__context__
            if isinstance(cause, EOFError) and not debug:
                typer.echo(f"inscomp: error: an input ended early (truncated file?): {cause}",
                           err=True)
                code = EXIT_BAD_INPUT
            elif debug and cause is not None and not isinstance(cause, KeyboardInterrupt):
                raise
            else:
                typer.echo("inscomp: interrupted", err=True)
                code = EXIT_INTERRUPTED
        except KeyboardInterrupt:
            typer.echo("inscomp: interrupted", err=True)
            code = EXIT_INTERRUPTED
        except BrokenPipeError:
            # the reader of our standard output went away (``inscomp ... | head``)
            sys.stderr.close()
            code = EXIT_INTERNAL
        except (OSError, MemoryError) as exc:
            if debug:
                raise
            if isinstance(exc, MemoryError):
                typer.echo("inscomp: error: out of memory (a record too long for this machine, "
                           "or a setting that asks for too many samples)", err=True)
                code = EXIT_INTERNAL
            else:
                typer.echo(f"inscomp: error: {_os_error_text(exc)}", err=True)
                code = EXIT_BAD_INPUT
        except Exception as exc:  # a bug: say so in one line, keep the traceback for --debug
            if debug:
                raise
            text = _plain(str(exc).splitlines()[0]) if str(exc).strip() else ""
            typer.echo(f"inscomp: internal error: {type(exc).__name__}"
                       + (f": {text}" if text else "")
                       + ". This is a bug in inscomp; please report it with the command line "
                         "(run again with --debug for the traceback)", err=True)
            code = EXIT_INTERNAL
    raise SystemExit(code)
