"""``inscomp stream``: live processing of a line stream (stdin, file, serial port).

Registered on the main app by :func:`register`; everything heavy is imported inside the
command so that ``inscomp --help`` stays fast.
"""

from __future__ import annotations

from pathlib import Path

import typer

from inscomp.outputs import writes


def _state_of(params) -> list:
    """The state file beside ``--out`` (a side output of the command)."""
    out = params.get("out")
    return [] if out is None else [Path(out).with_name(Path(out).name + ".state")]


def _motion_stream(*, input, baud, out, resume, columns, delimiter, emit, lever_arm_m, imu_frame,
                   gyro_unit, imu_cols, accel_unit, time_unit, profile, quiet,
                   mag_cols=None) -> None:
    """``stream --method motion``: :func:`inscomp.motion.online.run_motion_stream`."""
    import sys

    from inscomp.cli.common import warn_line
    from inscomp.cli.motion import mag_names
    from inscomp.cli.nav import parse_mapping, parse_triple
    from inscomp.errors import ConfigError
    from inscomp.motion.online import run_motion_stream
    from inscomp.motion.vru import vru_settings
    from inscomp.thesis.stream import open_source

    if resume:
        raise ConfigError("--resume is not available for --method motion (it keeps no state "
                          "file); start again without --resume")
    settings = vru_settings(profile)
    arm = parse_triple(lever_arm_m, "--lever-arm-m")
    mag = tuple(mag_names(mag_cols)) if mag_cols else None
    source = open_source(input, baud)
    fh = sys.stdout if out is None else open(out, "w", newline="")  # noqa: SIM115
    try:
        summary = run_motion_stream(
            source, out_fh=fh, emit=emit,
            columns=tuple(c.strip() for c in columns.split(",")) if columns else None,
            imu_cols=parse_mapping(imu_cols, "--imu-cols"), time_unit=time_unit,
            accel_unit=accel_unit, gyro_unit=gyro_unit, imu_frame=imu_frame,
            delimiter=delimiter, settings=settings, lever_arm_m=arm, mag_cols=mag,
            warn=None if quiet else warn_line)
    finally:
        if out is not None:
            fh.close()
    if not quiet:
        faults = summary.get("faults", 0)
        typer.echo(f"inscomp stream: end of input; {summary['samples']} samples in "
                   f"{summary['wall_s']:.2f} s (motion, realtime, {emit}"
                   + (f"; {faults} fault(s) seen" if faults else "") + ")", err=True)


def register(app: typer.Typer) -> None:
    """Add the ``stream`` command to ``app``."""

    @app.command()
    @writes(files=("out",), side=_state_of)
    def stream(
        input: str = typer.Option("-", "--input", help="- (standard input), a file, or a serial "
                                                       "device such as /dev/ttyUSB0."),
        baud: int = typer.Option(115200, "--baud", help="Baud rate of a serial device."),
        method: str = typer.Option("constant", "--method",
                                   help="none, constant, periodic-thesis, periodic, or motion "
                                        "(6-DOF input: attitude, heave, surge, sway in "
                                        "realtime)."),
        emit: str = typer.Option("csv", "--emit",
                                 help="motion: csv (the columns of inscomp motion) or tss1 "
                                      "(the TSS1 heave/roll/pitch sentence)."),
        lever_arm_m: str | None = typer.Option(None, "--lever-arm-m",
                                                  help="motion: X,Y,Z [m] from the IMU to the "
                                                       "point, body FRD."),
        imu_frame: str = typer.Option("frd", "--imu-frame", help="motion: frd or flu."),
        gyro_unit: str = typer.Option("rad/s", "--gyro-unit", help="motion: rad/s or deg/s."),
        imu_cols: list[str] | None = typer.Option(None, "--imu-cols",
                                                     help="motion: NAME=COLUMN for time, ax, "
                                                          "ay, az, gx, gy, gz."),
        mag_cols: str | None = typer.Option(None, "--mag-cols",
                                               help="motion: magnetometer columns mx,my,mz "
                                                    "(any unit): the VRU's heading from "
                                                    "magnetic north."),
        calibration: Path | None = typer.Option(None, "--calibration",
                                                   help="Calibration JSON from inscomp calibrate."),
        out: Path | None = typer.Option(None, "--out",
                                           help="Output CSV (default: standard output, no "
                                                "resume)."),
        resume: bool = typer.Option(False, "--resume",
                                    help="Continue from the state saved beside --out."),
        columns: str | None = typer.Option(None, "--columns",
                                              help="Column names when the stream has no header "
                                                   "line, comma separated (e.g. time,ax,ay,az)."),
        delimiter: str = typer.Option(",", "--delimiter", help="Field separator of the lines."),
        f0_hz: float | None = typer.Option(None, "--f0-hz",
                                              help="Dominant frequency [Hz] instead of learning "
                                                   "it."),
        rule: str = typer.Option("trapezoidal", "--rule",
                                 help="rectangular, trapezoidal or simpson."),
        window_s: float = typer.Option(60.0, "--window-s", help="Sliding FFT window [s]."),
        state_every_s: float = typer.Option(10.0, "--state-every-s",
                                            help="Save the state every so many seconds of data."),
        time_col: str = typer.Option("time", "--time-col", help="Name of the time column."),
        accel_cols: list[str] | None = typer.Option(None, "--accel-cols",
                                                       help="Acceleration columns as for process."),
        accel_unit: str = typer.Option("m/s2", "--accel-unit", help="m/s2, g, mg or counts "
                                                                    "(with --profile)."),
        time_unit: str = typer.Option("s", "--time-unit", help="s, ms, us or ns."),
        on_gap: str = typer.Option("error", "--on-gap", help="error or interpolate."),
        max_fill_s: float | None = typer.Option(
            None, "--max-fill-s", help="Longest gap [s] --on-gap interpolate fills; a longer one "
                                       "stops the stream (default 10 s, as for process)."),
        rate_hz: float | None = typer.Option(None, "--rate-hz",
                                                help="Sample rate of lines without a time column "
                                                     "(times are then i / rate, from 0 s)."),
        profile: str | None = typer.Option(None, "--profile",
                                              help="Sensor profile for --accel-unit counts "
                                                   "(raw ADC readings, e.g. cxl10lp3 for the "
                                                   "thesis's rig)."),
        quiet: bool = typer.Option(False, "--quiet", "-q", help="No summary."),
    ):
        """Process an unbounded stream of samples on-line; same numbers as batch --online.

        Output columns as for process (time, vx, px, ...), written and flushed as the samples
        come. Ctrl-C stops it with a summary; --resume continues after a crash or a kill.
        The output is always a valid prefix of an uninterrupted run: a bad line stops the
        stream with exit 2 after every good row before it; --resume checks the output and the
        input against the saved state (OUT.state) and refuses, changing nothing, when they
        do not match.
        """
        import math
        import sys

        from inscomp.errors import ConfigError, shown
        from inscomp.records import MAX_FILL_S
        from inscomp.thesis.calibration import Calibration
        from inscomp.thesis.online import OnlineOptions
        from inscomp.thesis.pipeline import METHODS, ProcessOptions
        from inscomp.thesis.stream import StreamConfig, open_source, run_stream

        if method == "motion":
            _motion_stream(input=input, baud=baud, out=out, resume=resume, columns=columns,
                           delimiter=delimiter, emit=emit, lever_arm_m=lever_arm_m,
                           imu_frame=imu_frame, gyro_unit=gyro_unit, imu_cols=imu_cols,
                           accel_unit=accel_unit, time_unit=time_unit, profile=profile,
                           quiet=quiet, mag_cols=mag_cols)
            return
        if emit != "csv":
            raise ConfigError("--emit tss1 needs --method motion (heave, roll and pitch)")
        if method not in METHODS:
            raise ConfigError(f"Expected --method in {', '.join(METHODS + ('motion',))}, got "
                              f"{shown(method)}")
        if resume and out is None:
            raise ConfigError("--resume needs --out (the state is saved beside it)")
        if not baud > 0:
            raise ConfigError(f"Expected --baud > 0, got {baud}")
        if not (math.isfinite(window_s) and window_s > 0):
            raise ConfigError(f"Expected --window-s > 0 s, got {window_s:g}")
        if f0_hz is not None and not (math.isfinite(f0_hz) and f0_hz > 0):
            raise ConfigError(f"Expected --f0-hz > 0 Hz (below the Nyquist frequency, half the "
                              f"sample rate), got {f0_hz:g}")
        cal = Calibration.load(calibration) if calibration is not None else None
        cfg = StreamConfig(method=method,
                           columns=(tuple(c.strip() for c in columns.split(","))
                                    if columns else None),
                           time_col=time_col, accel_cols=tuple(accel_cols) if accel_cols else None,
                           accel_unit=accel_unit, time_unit=time_unit, delimiter=delimiter,
                           on_gap=on_gap, state_every_s=state_every_s, rate_hz=rate_hz,
                           profile=profile,
                           max_fill_s=MAX_FILL_S if max_fill_s is None else max_fill_s)
        opts = ProcessOptions(rule=rule, f0_hz=f0_hz)
        online = OnlineOptions(window_s=window_s, min_window_s=min(20.0, window_s))
        source = open_source(input, baud)

        def warn(text):
            typer.echo(f"inscomp: warning: {text}", err=True)

        summary = run_stream(source, cfg, out_path=out, calibration=cal, options=opts,
                             online=online, resume=resume, out_fh=sys.stdout, warn=warn)
        if not quiet:
            typer.echo(summary.text(), err=True)
