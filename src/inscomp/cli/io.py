"""The ``inscomp inspect`` and ``inscomp convert`` commands: what a file holds, and any
supported input turned into inscomp's canonical SI table.

Registered on the main app by :func:`register` (see :mod:`inscomp.cli`). Only typer and the
standard library are imported here; readers are imported inside the commands. Errors about
the input raise :class:`~inscomp.errors.InscompError` subclasses, which the CLI turns into
one line and exit code 2; ``convert`` writes its output only once everything is read, and
atomically.

``convert`` is how the readers that the other commands do not expose reach them: a raw-count
log through a sensor profile, a headerless logger CSV, ISO date-times, a ROS bag, an NMEA or
UBX log become a CSV/Parquet of ``time [s], ax ay az [m/s^2], gx gy gz [rad/s]`` (IMU) or
``time, lat_deg, lon_deg, height_m, vn ve vd, sd_n sd_e sd_d, sd_vn sd_ve sd_vd, q`` (GNSS,
the columns :func:`inscomp.io.gnss_table.read_gnss_csv` reads). An RTKLIB raw IMU log is read
as ``navigate`` reads it (:func:`inscomp.io.read_raw_imu`: GPS time from the ``.tag`` beside it,
g and deg/s, truncated and repeated lines dropped) unless table options (``--time-col``,
``--accel-cols``, ``--gyro-cols``, ``--columns``) ask for it as a headerless table.
"""

from __future__ import annotations

import json
from pathlib import Path

import typer

__all__ = ["register", "inspect_command", "convert_command"]

_FORMAT_HELP = ("auto (from the suffix and first bytes), table, rtklib (a raw IMU log with its "
                ".tag), nmea, ubx, pos or rosbag.")


def _split(text: str | None):
    if text is None:
        return None
    return [t.strip() for t in text.split(",") if t.strip()]


def inspect_command(
        file: Path = typer.Argument(..., help="IMU table (CSV/TSV/.gz/Parquet), NMEA, UBX, RTKLIB "
                                              ".pos or ROS bag."),
        as_json: bool = typer.Option(False, "--json", help="Print JSON for scripts."),
        fmt: str = typer.Option("auto", "--format", help=_FORMAT_HELP),
        time_col: str | None = typer.Option(None, "--time-col",
                                               help="Time column (default: guessed)."),
        accel_cols: list[str] | None = typer.Option(
            None, "--accel-cols", help="Acceleration columns (as for process; default: guessed)."),
        gyro_cols: str | None = typer.Option(None, "--gyro-cols",
                                                help="Three angular-rate columns X,Y,Z."),
        accel_unit: str | None = typer.Option(None, "--accel-unit",
                                                 help="m/s2, g, mg or counts (default: guessed)."),
        gyro_unit: str | None = typer.Option(None, "--gyro-unit",
                                                help="rad/s, deg/s, mdeg/s or counts (default: "
                                                     "guessed)."),
        time_unit: str | None = typer.Option(None, "--time-unit",
                                                help="s, ms, us, ns or iso (default: guessed)."),
        columns: str | None = typer.Option(None, "--columns",
                                              help="Names for the fields of a file without a "
                                                   "header, comma separated."),
        profile: str | None = typer.Option(None, "--profile",
                                              help="Sensor profile (built-in name or TOML): "
                                                   "saturation is counted against its full scale."),
        topic: str | None = typer.Option(None, "--topic", help="Only this topic of a bag."),
        date: str | None = typer.Option(None, "--date",
                                           help="UTC date YYYY-MM-DD of an NMEA log without RMC."),
        quiet: bool = typer.Option(False, "--quiet", "-q",
                                   help="No progress bar for a large table.")):
    """What a file holds: rate, duration, gaps, saturation, stationary segments, units.

    A large table (from 256 MB of text or 4 M rows of Parquet) is read in chunks, two to
    five times over, in memory that does not grow with it; a smaller one is read whole, and
    so are a white-space delimiter, quoted fields and text in the columns used. Either way
    the findings are the same."""
    from contextlib import ExitStack

    from inscomp.validate import inspect_file

    with ExitStack() as stack:
        result = inspect_file(file, fmt=fmt, time_col=time_col, accel_cols=accel_cols,
                              gyro_cols=_split(gyro_cols), accel_unit=accel_unit,
                              gyro_unit=gyro_unit, time_unit=time_unit, names=_split(columns),
                              profile=profile, topic=topic, date=date,
                              progress=_Passes(file, quiet, stack))
    if as_json:
        typer.echo(json.dumps(result.as_dict(), indent=1))
        return
    from rich.console import Console
    from rich.table import Table

    table = Table(show_header=True, header_style="bold", box=None, pad_edge=False)
    table.add_column("item")
    table.add_column("value", overflow="fold")
    for k, v in result.rows():
        table.add_row(k, v)
    console = Console(soft_wrap=False)
    console.print(table)
    for w in result.warnings:
        typer.echo(f"warning: {w}")


class _Passes:
    """``inspect``'s progress over the passes of a large table: a
    :class:`~inscomp.cli.common.RunProgress`, made at the first chunk, whose list of passes
    follows the one the inspection grows."""

    def __init__(self, file: Path, quiet: bool, stack):
        self.file, self.quiet, self.stack = file, quiet, stack
        self.bar = None

    def __call__(self, passes, index, chunk) -> None:
        if self.bar is None:
            from inscomp.cli.common import RunProgress

            self.bar = self.stack.enter_context(RunProgress(self.file.stat().st_size, passes,
                                                            self.quiet))
        self.bar.passes = passes
        self.bar(index, chunk)


def convert_command(
        file: Path = typer.Argument(..., help="Input: IMU table, raw-count log, NMEA, UBX, RTKLIB "
                                              ".pos or ROS bag."),
        out: Path = typer.Option(..., "--out", help="Output CSV (.csv, .csv.gz) or Parquet."),
        fmt: str = typer.Option("auto", "--format", help=_FORMAT_HELP),
        kind: str | None = typer.Option(None, "--kind",
                                           help="imu or gnss (a bag holds both; default: imu "
                                                "for tables and bags, gnss for GNSS logs)."),
        time_col: str = typer.Option("time", "--time-col", help="Time column of a table."),
        accel_cols: list[str] | None = typer.Option(
            None, "--accel-cols", help="Acceleration columns (as for process; -NAME negates)."),
        gyro_cols: str | None = typer.Option(None, "--gyro-cols",
                                                help="Three angular-rate columns X,Y,Z."),
        accel_unit: str | None = typer.Option(
            None, "--accel-unit", help="m/s2, g, mg or counts (default m/s2; g for an RTKLIB "
                                       "raw IMU log)."),
        gyro_unit: str | None = typer.Option(
            None, "--gyro-unit", help="rad/s, deg/s, mdeg/s or counts (default rad/s; deg/s for "
                                      "an RTKLIB raw IMU log)."),
        time_unit: str = typer.Option("s", "--time-unit", help="s, ms, us, ns or iso."),
        columns: str | None = typer.Option(None, "--columns",
                                              help="Names for the fields of a file without a "
                                                   "header, comma separated."),
        on_bad_line: str = typer.Option("error", "--on-bad-line",
                                        help="Lines with a wrong number of fields: error or skip."),
        profile: str | None = typer.Option(None, "--profile",
                                              help="Sensor profile for raw counts (built-in name "
                                                   "or TOML)."),
        time_offset_s: float = typer.Option(0.0, "--time-offset-s", help="Added to the time [s]."),
        topic: str | None = typer.Option(None, "--topic", help="Bag topic."),
        frame: str = typer.Option("flu", "--frame",
                                  help="Body frame of bag IMU messages: flu or frd."),
        date: str | None = typer.Option(None, "--date",
                                           help="UTC date YYYY-MM-DD of an NMEA log without RMC."),
        on_error: str = typer.Option("error", "--on-error",
                                     help="Malformed NMEA/UBX data: error or skip."),
        quiet: bool = typer.Option(False, "--quiet", "-q", help="No summary on stderr.")):
    """Any supported input to a canonical SI table that the other commands read."""
    from inscomp.errors import InputError
    from inscomp.io import detect_format, imu_columns, write_table
    from inscomp.validate.inspect import FORMATS

    if fmt not in FORMATS:
        raise InputError(f"Expected --format in {FORMATS}, got {fmt!r}")
    if kind not in (None, "imu", "gnss"):
        raise InputError(f"Expected --kind imu or gnss, got {kind!r}")
    if not file.exists():
        raise InputError(f"{file}: no such file")
    explicit_rtklib = fmt == "rtklib"
    if fmt == "auto":
        fmt = detect_format(file)
    kind = kind or ("gnss" if fmt in ("nmea", "ubx", "pos") else "imu")
    notes: list = []
    if kind == "imu" and fmt == "rtklib":
        table_opts = [name for name, given in (("--time-col", time_col != "time"),
                                               ("--accel-cols", bool(accel_cols)),
                                               ("--gyro-cols", gyro_cols is not None),
                                               ("--columns", columns is not None)) if given]
        if not table_opts:
            n, cols, notes = _convert_raw_imu(file, accel_unit=accel_unit, gyro_unit=gyro_unit,
                                              time_offset_s=time_offset_s)
            write_table(out, cols)
            if not quiet:
                typer.echo(f"wrote {out} ({n} rows, {', '.join(cols)})", err=True)
                for note in notes:
                    typer.echo(f"note: {note}", err=True)
            return
        if explicit_rtklib:
            raise InputError(f"{file}: --format rtklib reads a raw IMU log's fixed fields (ax, "
                             f"ay, az, gx, gy, gz, t_ms) on the time of its .tag; got "
                             f"{', '.join(table_opts)}: leave them out, or read it as a "
                             f"headerless table with --format table")
    accel_unit = accel_unit or "m/s2"
    gyro_unit = gyro_unit or "rad/s"
    if kind == "imu" and fmt in ("table", "rtklib"):
        from inscomp.io.chunked import WholeFileNeeded

        try:
            n, cols, notes = _convert_chunked(
                file, out, quiet, time_col=time_col, accel_cols=accel_cols,
                accel_unit=accel_unit, time_unit=time_unit, gyro_cols=_split(gyro_cols),
                gyro_unit=gyro_unit, names=_split(columns), on_bad_line=on_bad_line,
                profile=profile, time_offset_s=time_offset_s)
        except WholeFileNeeded:
            pass            # a form only the whole-file reader reads: read it whole, below
        else:
            if not quiet:
                typer.echo(f"wrote {out} ({n} rows, {', '.join(cols)})", err=True)
                for note in notes:
                    typer.echo(f"note: {note}", err=True)
            return
    if kind == "imu":
        if fmt in ("table", "rtklib"):  # a raw RTKLIB log is a headerless table
            from inscomp.io import read_imu
            from inscomp.validate import validate_record

            rec = read_imu(file, time_col=time_col, accel_cols=accel_cols, accel_unit=accel_unit,
                           time_unit=time_unit, gyro_cols=_split(gyro_cols), gyro_unit=gyro_unit,
                           names=_split(columns), on_bad_line=on_bad_line, profile=profile,
                           time_offset_s=time_offset_s)
            # the checks that do not need a policy: finite values, full scale, sanity
            from inscomp.errors import about_file

            with about_file(file, "a CSV or Parquet table"):
                val = validate_record(rec, on_jitter="nominal", on_gap="split",
                                      on_unsorted="sort", on_duplicate="drop")
            notes = list(rec.read_notes) + val.warnings
        elif fmt == "rosbag":
            from inscomp.io import read_bag_imu

            rec = read_bag_imu(file, topic=topic, frame=frame, time_offset_s=time_offset_s)
        else:
            raise InputError(f"{file}: a {fmt} log holds GNSS epochs, not IMU samples "
                             f"(--kind gnss)")
        cols = imu_columns(rec, raw_time=False)
        n = rec.n
    else:
        if fmt == "nmea":
            from inscomp.io import read_nmea_log

            log = read_nmea_log(file, date=date, on_error=on_error)
            g, notes = log.record, log.notes
        elif fmt == "ubx":
            from inscomp.io import read_ubx_log

            log = read_ubx_log(file, on_error=on_error)
            g, notes = log.record, log.notes
        elif fmt == "pos":
            from inscomp.io import read_rtklib_pos

            g = read_rtklib_pos(file)
        elif fmt == "rosbag":
            from inscomp.io import read_bag_navsatfix

            g = read_bag_navsatfix(file, topic=topic, time_offset_s=time_offset_s)
        else:
            raise InputError(f"{file}: GNSS from a table is read by inscomp navigate directly "
                             f"(--kind imu converts an IMU table)")
        cols = gnss_columns(g)
        n = g.m
    write_table(out, cols)
    if not quiet:
        typer.echo(f"wrote {out} ({n} rows, {', '.join(cols)})", err=True)
        for note in notes:
            typer.echo(f"note: {note}", err=True)


def _convert_raw_imu(file: Path, *, accel_unit, gyro_unit, time_offset_s: float):
    """An RTKLIB raw IMU log as ``navigate`` reads it (the ``.tag``'s GPS time, truncated and
    repeated lines dropped), checked as a table is; (rows, columns, notes)."""
    import dataclasses

    from inscomp.errors import about_file
    from inscomp.io import imu_columns, read_nav_imu
    from inscomp.validate import validate_record

    rec, notes, _ = read_nav_imu(file, fmt="rtklib", accel_unit=accel_unit,
                                 gyro_unit=gyro_unit)
    if time_offset_s:
        rec = dataclasses.replace(rec, time=rec.time + float(time_offset_s))
    with about_file(file, "an RTKLIB raw IMU log"):
        val = validate_record(rec, on_jitter="nominal", on_gap="split", on_unsorted="sort",
                              on_duplicate="drop")
    notes = list(notes) + val.warnings + [
        "the raw log's samples are point samples: navigate reads a table as interval means "
        "unless told --sampling point (the numbers of navigate on the raw log)"]
    cols = imu_columns(rec, raw_time=False)
    return rec.n, cols, notes


def _convert_chunked(file: Path, out: Path, quiet: bool, **read) -> tuple[int, list, list]:
    """``convert`` of an IMU table through the file in chunks: each chunk written as it is
    read, checked meanwhile as in memory (finite values, full scale, sanity: the policies
    are those of the whole-record path, which a time going back sends to it); (rows,
    columns, notes)."""
    from inscomp.cli.common import RunProgress
    from inscomp.io import ImuChunks, TableWriter
    from inscomp.records import AXES
    from inscomp.validate.chunked import ChunkValidator

    reader = ImuChunks(file, **read)
    check = ChunkValidator(reader, on_jitter="nominal", on_gap="split", on_unsorted="sort",
                           on_duplicate="drop")
    names = ["time"] + [f"a{a}" for a in reader.axes]
    gyro = reader.gyro_unit is not None
    if gyro:
        names += [f"g{a}" for a in AXES]
    with RunProgress(reader.size, ["convert"], quiet) as prog, TableWriter(
            out, names, background=True) as w:
        for chunk in reader:
            prog(0, chunk)
            check.push(chunk)
            if check.failed:
                continue
            cols = {"time": chunk.time}
            for j, a in enumerate(reader.axes):
                cols[f"a{a}"] = chunk.f_b[:, j]
            if gyro:
                for j, a in enumerate(AXES):
                    cols[f"g{a}"] = chunk.omega_ib_b[:, j]
            w.write(cols)
        check.finish()
        from inscomp.errors import about_file

        with about_file(file, "a CSV or Parquet table"):
            summary = check.summary()
        n = w.rows
    return n, names, list(reader.read_notes) + summary.warnings


def gnss_columns(g) -> dict:
    """Columns of a GnssRecord in the layout :func:`inscomp.io.gnss_table.read_gnss_csv` reads."""
    import numpy as np

    cols = {"time": g.time, "lat_deg": np.rad2deg(g.lat), "lon_deg": np.rad2deg(g.lon),
            "height_m": g.height}
    if g.v_n is not None:
        cols.update(vn=g.v_n[:, 0], ve=g.v_n[:, 1], vd=g.v_n[:, 2])
    if g.sd_pos is not None:
        cols.update(sd_n=g.sd_pos[:, 0], sd_e=g.sd_pos[:, 1], sd_d=g.sd_pos[:, 2])
    if g.sd_vel is not None:
        cols.update(sd_vn=g.sd_vel[:, 0], sd_ve=g.sd_vel[:, 1], sd_vd=g.sd_vel[:, 2])
    if g.quality is not None:
        cols["q"] = g.quality
    return cols


def register(app) -> None:
    """Add the ``inspect`` and ``convert`` commands to a typer app."""
    from inscomp.outputs import writes

    app.command("inspect")(inspect_command)
    app.command("convert")(writes(files=("out",), together=True)(convert_command))
