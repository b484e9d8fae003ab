"""The sensor command: ``allan`` (noise terms of a record at rest, a sensor profile from them).

Registered on the main app by :func:`register`.
"""

from __future__ import annotations

import json
from pathlib import Path

import typer

from inscomp.cli.common import Quiet, input_options, read_input
from inscomp.errors import about_file
from inscomp.outputs import writes

__all__ = ["register"]


# ---- allan -------------------------------------------------------------------------------
@writes(files=("profile_out",), folders=("report",), together=True)
@input_options
def allan(file: Path = typer.Argument(..., help="CSV/Parquet of the sensor at rest (an hour or "
                                                "more)."),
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
    from inscomp.io.chunked import WholeFileNeeded

    try:
        results, fs, duration_s, n = _allan_chunked(file, inp, quiet or as_json, gcols, gyro_unit)
    except WholeFileNeeded:
        # a form only the whole-file reader reads: read it whole
        results, fs, duration_s, n = _allan_whole(file, inp, quiet or as_json, gcols, gyro_unit)
    if as_json:
        # strict JSON: a term the record cannot show is null (json.dumps writes NaN, which
        # JSON does not have and strict parsers refuse)
        typer.echo(json.dumps({"fs_hz": fs, "duration_s": duration_s,
                               "channels": [r.as_dict() for r in results]}, allow_nan=False))
    else:
        for r in results:
            # N and B with their 1-sigma (sensors.allan: N's from the fit, B's statistical)
            if r.kind == "accel":
                ug, mg = G0 * 1e-6, G0 * 1e-3
                typer.echo(f"{r.name}: N = {r.noise_density / ug:8.1f} +/- "
                           f"{r.noise_density_sd / ug:.1f} ug/sqrt(Hz) "
                           f"({r.noise_density * 60:.4f} m/s/sqrt(h)), B = "
                           f"{r.bias_instability / mg:.4f} +/- {r.bias_instability_sd / mg:.4f} "
                           f"mg at {r.tau_min_s:g} s, K = {r.rate_random_walk:.3g} m/s^3/sqrt(Hz)")
            else:
                arw, dph = np.rad2deg(1.0) * 60, np.rad2deg(1.0) * 3600
                typer.echo(f"{r.name}: N = {r.noise_density * arw:8.3f} +/- "
                           f"{r.noise_density_sd * arw:.3f} deg/sqrt(h), "
                           f"B = {r.bias_instability * dph:.2f} +/- "
                           f"{r.bias_instability_sd * dph:.2f} deg/h at "
                           f"{r.tau_min_s:g} s, K = {r.rate_random_walk:.3g} rad/s^2/sqrt(Hz)")
    if profile_out is not None:
        from inscomp.sensors.profiles import write_profile

        write_profile(profile_out, inp["profile"], profile_values(results), str(file))
    if report is not None:
        from inscomp.report.allan import allan_report

        allan_report(results, report, source=str(file), fs_hz=fs, n=n)


def _channels(axes, gyro: bool):
    """Names and kinds of the channels: the accelerometer's axes, then the gyro's."""
    names = [f"a{a}" for a in axes] + (["gx", "gy", "gz"] if gyro else [])
    kinds = ["accel"] * len(axes) + (["gyro"] * 3 if gyro else [])
    return names, kinds


def _rest_warnings(streams, columns, quiet: bool) -> None:
    """The warnings of :func:`inscomp.validate.rest_warnings` of the accelerometers' and the
    gyros' streams (:class:`~inscomp.validate.stationary.RestStream`), on stderr."""
    if quiet:
        return
    warnings = []
    for stream, cols, kind in zip(streams, columns, ("accel", "gyro")[:len(streams)],
                                  strict=True):
        warnings += stream.warnings(cols, kind=kind)
    for warning in warnings:
        typer.echo(f"inscomp: warning: {warning} (an Allan deviation is defined at rest)",
                   err=True)


def _allan_chunked(file: Path, inp: dict, quiet: bool, gcols, gyro_unit: str):
    """``allan`` through the file in chunks: the validated samples appended to a temporary
    file (:class:`~inscomp.sensors.allan.AllanStream`), the rest test and the Allan deviation
    computed from it in windows; (results, fs [Hz], duration [s], samples)."""
    from contextlib import ExitStack

    import numpy as np

    from inscomp.cli.common import RunProgress, echo_notes, open_input
    from inscomp.cli.thesis import _check_pass, _one_segment
    from inscomp.sensors.allan import AllanStream
    from inscomp.validate.stationary import RestStream

    src = open_input(file, inp, gyro_cols=gcols, gyro_unit=gyro_unit)
    r = src.reader
    gyro = r.gyro_unit is not None
    k = len(r.axes)
    names, kinds = _channels(r.axes, gyro)
    first = ["check"] if inp["on_jitter"] == "nominal" else []
    t_first = t_last = 0.0              # the first and the last sample's time [s]
    acc = None
    with RunProgress(r.size, first + ["read"], quiet) as prog, ExitStack() as stack:
        if first:
            _check_pass(src, prog, 0)
        for chunk in src:
            prog(len(first), chunk)
            if src.failed or chunk.segment:
                continue
            if acc is None:
                # the room of the temporary folder checked for the record's rows (Parquet's,
                # or a text's size over the bytes of its first rows); where it lacks it, the
                # record is read into memory, as before the chunks (the whole-file path
                # reports the file's own errors first, as always)
                rows = r.n_rows or (r.size * chunk.n // max(chunk.position, 1))
                try:
                    acc = stack.enter_context(AllanStream(len(names), expected_rows=rows))
                except OSError as exc:
                    import errno

                    from inscomp.io.chunked import WholeFileNeeded

                    if exc.errno != errno.ENOSPC:
                        raise
                    if not quiet:
                        typer.echo(f"inscomp: note: {exc.filename}: {exc.strerror} to keep "
                                   f"memory bounded: the record is read into memory instead",
                                   err=True)
                    raise WholeFileNeeded("no room for the temporary file") from None
                t_first = float(chunk.time[0])
            t_last = float(chunk.time[-1])
            acc.push(chunk.f_b if not gyro else np.concatenate([chunk.f_b, chunk.omega_ib_b],
                                                               axis=1))
        echo_notes(src.summary.notes, src.summary.warnings, quiet)
        with about_file(file):
            _one_segment(src.summary)
        dt = src.summary.dt
        if acc is None:                 # no samples: the errors of an empty record
            acc = stack.enter_context(AllanStream(len(names)))
        if not quiet and acc.n:
            # the window statistics in temporary files too: memory does not grow with the
            # record (the warnings are those of the statistics in memory, bit for bit)
            streams = [RestStream(k, dt, spill=True)] + \
                ([RestStream(3, dt, spill=True)] if gyro else [])
            for stream in streams:
                stack.callback(stream.close)
            for x in acc.samples():
                streams[0].push(x[:, :k])
                if gyro:
                    streams[1].push(x[:, k:])
            _rest_warnings(streams, [r.columns or names[:k], gcols or names[k:]][:len(streams)],
                           quiet)
        with about_file(file):
            results = acc.result(1.0 / dt, names=names, kinds=kinds)
    return results, 1.0 / dt, t_last - t_first, acc.n


def _allan_whole(file: Path, inp: dict, quiet: bool, gcols, gyro_unit: str):
    """``allan`` of the record read whole (:func:`~inscomp.cli.common.read_input`); as
    :func:`_allan_chunked`."""
    import numpy as np

    from inscomp.sensors.allan import allan as _allan
    from inscomp.validate.stationary import RestStream

    val = read_input(file, inp, quiet, gyro_cols=gcols, gyro_unit=gyro_unit)
    with about_file(file):
        rec = val.record
    gyro = rec.omega_ib_b is not None
    names, kinds = _channels(rec.axes, gyro)
    k = len(rec.axes)
    if not quiet:
        streams = [RestStream(k, val.dt)] + ([RestStream(3, val.dt)] if gyro else [])
        streams[0].push(rec.f_b)
        if gyro:
            streams[1].push(rec.omega_ib_b)
        _rest_warnings(streams, [rec.columns or names[:k], gcols or names[k:]][:len(streams)],
                       quiet)
    chans = [rec.f_b] + ([rec.omega_ib_b] if gyro else [])
    with about_file(file):
        results = _allan(np.concatenate(chans, axis=1), 1.0 / val.dt, names=names, kinds=kinds)
    return results, 1.0 / val.dt, float(rec.time[-1] - rec.time[0]), rec.n


def register(app: typer.Typer) -> None:
    """Add the sensor commands to ``app``."""
    app.command()(allan)

