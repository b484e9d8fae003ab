"""The ``inscomp navigate`` command: GNSS/INS fusion from IMU and GNSS logs.

Registered on the main app by :func:`register` (see :mod:`inscomp.cli`). Only typer and the
standard library are imported here; the navigation modules are imported inside the command
so that ``inscomp --help`` stays fast. Errors about the input raise
:class:`~inscomp.errors.InscompError` subclasses, which the CLI turns into one line and exit
code 2; outputs are written only once everything is computed, each atomically.
"""

from __future__ import annotations

import functools
from pathlib import Path

import typer

from inscomp.cli.common import imu_table_chunks

__all__ = ["register", "parse_triple", "parse_mapping", "read_heading"]

ROBUST = ("scaled", "huber", "both", "none")


def parse_triple(text: str | None, name: str, default=(0.0, 0.0, 0.0)) -> tuple:
    """``"X,Y,Z"`` to three floats; raises ConfigError naming the option."""
    from inscomp.errors import ConfigError

    if text is None:
        return tuple(default)
    try:
        vals = tuple(float(v) for v in text.replace(" ", "").split(","))
    except ValueError:
        raise ConfigError(f"Expected {name} as three numbers X,Y,Z, got {text!r}") from None
    if len(vals) != 3:
        raise ConfigError(f"Expected {name} as three numbers X,Y,Z, got {text!r}")
    return vals


def parse_mapping(items, name: str) -> dict:
    """``["a=b,c=d", "e=f"]`` to ``{"a": "b", "c": "d", "e": "f"}``."""
    from inscomp.errors import ConfigError

    out: dict = {}
    for item in items or ():
        for part in str(item).split(","):
            part = part.strip()
            if not part:
                continue
            if "=" not in part:
                raise ConfigError(f"Expected {name} items NAME=COLUMN, got {part!r}")
            k, v = (s.strip() for s in part.split("=", 1))
            if not k or not v:
                raise ConfigError(f"Expected {name} items NAME=COLUMN, got {part!r}")
            out[k] = v
    return out


def navigate_command(
        imu: Path = typer.Option(..., "--imu", help="IMU log: CSV (time, ax, ay, az, gx, gy, gz "
                                                    "in s, m/s^2, rad/s, body FRD), a raw "
                                                    "RTKLIB-tagged log (with its .tag) or a ROS "
                                                    "bag (sensor_msgs/Imu)."),
        gnss: Path = typer.Option(..., "--gnss", help="GNSS solution: RTKLIB .pos, NMEA 0183, "
                                                      "u-blox UBX, ROS bag (NavSatFix) or CSV "
                                                      "(time, lat_deg, lon_deg, height_m, "
                                                      "optionally vn, ve, vd and sd_n, sd_e, "
                                                      "sd_d)."),
        out: Path = typer.Option(..., "--out", help="Output NAV.csv (or .parquet)."),
        outage: list[str] | None = typer.Option(None, "--outage",
                                                   help="Withhold GNSS in START:END (seconds from "
                                                        "the first IMU sample); repeatable."),
        outage_every: list[str] | None = typer.Option(
            None, "--outage-every", help="Withhold GNSS periodically: PERIOD:LENGTH[:FIRST"
                                         "[:LAST]] in seconds (LAST < 0: before the end), or "
                                         "'15 every 60'; repeatable."),
        smooth: bool = typer.Option(False, "--smooth", help="Run the RTS smoother (offline)."),
        profile: str = typer.Option("consumer-mems", "--profile",
                                    help="Sensor profile: consumer-mems, tactical, icm45686, "
                                         "adis16405, or a TOML file."),
        report: Path | None = typer.Option(None, "--report", help="Folder for an HTML report."),
        imu_rpy_deg: str | None = typer.Option(None, "--imu-rpy-deg",
                                                  help="Mounting R,P,Y (deg) of the IMU axes "
                                                       "relative to the body."),
        lever_arm_m: str | None = typer.Option(None, "--lever-arm-m",
                                                  help="GNSS antenna X,Y,Z (m) from the IMU, body "
                                                       "frame."),
        heading_deg: float | None = typer.Option(None, "--heading-deg",
                                                    help="Known initial heading (deg)."),
        min_quality: int | None = typer.Option(None, "--min-quality",
                                                  help="Use GNSS epochs of quality <= this "
                                                       "(RTKLIB Q: 1 fix, 2 float, 5 single)."),
        outage_compensation: str = typer.Option("none", "--outage-compensation",
                                                help="none, constant or periodic drift "
                                                     "compensation inside outages."),
        imu_format: str = typer.Option("auto", "--imu-format",
                                       help="auto, csv, rtklib (raw log + .tag) or rosbag "
                                            "(sensor_msgs/Imu)."),
        imu_tag: Path | None = typer.Option(None, "--imu-tag", help="RTKLIB .tag of a raw log."),
        imu_cols: list[str] | None = typer.Option(None, "--imu-cols",
                                                     help="Column mapping NAME=COLUMN for time, "
                                                          "ax, ay, az, gx, gy, gz."),
        imu_time_unit: str = typer.Option("s", "--imu-time-unit", help="s, ms, us or ns (CSV)."),
        accel_unit: str | None = typer.Option(None, "--accel-unit",
                                                 help="m/s2, g or mg (default m/s2; g for raw)."),
        gyro_unit: str | None = typer.Option(None, "--gyro-unit",
                                                help="rad/s or deg/s (default rad/s; deg/s raw)."),
        sampling: str | None = typer.Option(None, "--sampling",
                                               help="IMU samples are interval means (mean, CSV "
                                                    "default) or instantaneous (point, raw "
                                                    "default)."),
        imu_time_offset_s: float = typer.Option(0.0, "--imu-time-offset-s",
                                                help="Added to the IMU time stamps (s): a known "
                                                     "logging latency."),
        gnss_format: str = typer.Option("auto", "--gnss-format",
                                        help="auto, rtklib (.pos), nmea, ubx, rosbag (NavSatFix) "
                                             "or csv."),
        gnss_cols: list[str] | None = typer.Option(None, "--gnss-cols",
                                                      help="Column mapping NAME=COLUMN for time, "
                                                           "lat_deg, lon_deg, height_m, vn, ve, "
                                                           "vd, sd_n, sd_e, sd_d, q."),
        gnss_time_unit: str = typer.Option("s", "--gnss-time-unit", help="s, ms, us or ns (CSV)."),
        gnss_angle_unit: str = typer.Option("deg", "--gnss-angle-unit", help="deg or rad (CSV)."),
        truth: Path | None = typer.Option(None, "--truth",
                                             help="Truth CSV (time, lat_deg, lon_deg, height_m[, "
                                                  "vn, ve, vd]) to plot errors against in the "
                                                  "report; NEES columns in the output."),
        vehicle: str = typer.Option("none", "--vehicle",
                                    help="Vehicle constraints: car, agv (NHC with estimated "
                                         "mounting angles, ZUPT/ZARU), ship (log speed), "
                                         "pedestrian (ZUPT when standing), none."),
        axle_m: str | None = typer.Option(None, "--axle-m",
                                             help="Rear axle (the point NHC and the odometer "
                                                  "apply to) X,Y,Z (m) from the IMU, body "
                                                  "frame."),
        odometer: Path | None = typer.Option(None, "--odometer",
                                                help="Wheel speed / speed log: CSV or Parquet "
                                                     "(time, speed_m_s[, sd_m_s][, source]), "
                                                     "forward speed (m/s), IMU time base."),
        gnss_heading_col: str | None = typer.Option(None, "--gnss-heading-col",
                                                       help="Column of a GNSS table holding a "
                                                            "dual-antenna heading (deg, of the "
                                                            "body x axis)."),
        gnss_heading_sd_deg: float = typer.Option(0.5, "--gnss-heading-sd-deg",
                                                  help="1-sigma of the dual-antenna heading "
                                                       "(deg)."),
        states: int | None = typer.Option(None, "--states",
                                          help="15, or 21 with accelerometer and gyro scale "
                                               "factors (default: 21 with --vehicle car or "
                                               "agv, else 15)."),
        time_offset_state: bool = typer.Option(False, "--time-offset-state",
                                               help="Estimate the IMU-GNSS time offset."),
        velocity_latency_state: bool = typer.Option(False, "--velocity-latency-state",
                                                    help="Estimate a further latency of the "
                                                         "GNSS velocities."),
        robust: str = typer.Option("none", "--robust",
                                   help="GNSS measurement model: none (default), scaled "
                                        "(innovation-scaled R), huber (Huber weights) or both; "
                                        "the NIS gate stays."),
        quiet: bool = typer.Option(False, "--quiet", "-q", help="No summary on stderr.")):
    """Loosely coupled GNSS/INS: align, fuse (ESKF, 15-26 states), smooth, score, report."""
    from inscomp.errors import ConfigError, InputError
    from inscomp.io import read_gnss, read_nav_imu, read_table, write_table
    from inscomp.nav import NavOptions, nav_columns, navigate, outage_windows, score_withheld
    from inscomp.nav.vehicle import VEHICLES
    from inscomp.report.nav import navigation_report

    # options first: a bad value is reported before any file is read
    if vehicle not in VEHICLES:
        raise ConfigError(f"Expected --vehicle in {'|'.join(VEHICLES)}, got {vehicle!r}")
    if states is not None and states not in (15, 21):
        raise ConfigError(f"Expected --states 15 or 21, got {states!r}")
    if robust not in ROBUST:
        raise ConfigError(f"Expected --robust in {'|'.join(ROBUST)}, got {robust!r}")
    if not (gnss_heading_sd_deg > 0 and gnss_heading_sd_deg < 180):
        raise ConfigError(f"Expected --gnss-heading-sd-deg in (0, 180), got "
                          f"{gnss_heading_sd_deg!r}")
    axle = parse_triple(axle_m, "--axle-m")
    if not all(abs(v) < 1e3 for v in axle) or not all(v == v for v in axle):
        raise ConfigError(f"Expected --axle-m as three finite numbers (m), got {axle_m!r}")

    rpy = parse_triple(imu_rpy_deg, "--imu-rpy-deg")
    arm = parse_triple(lever_arm_m, "--lever-arm-m")
    imu_map = parse_mapping(imu_cols, "--imu-cols")
    from inscomp.io import WholeFileNeeded

    def read_whole():
        return read_nav_imu(imu, fmt=imu_format, tag=imu_tag, columns=imu_map,
                            time_unit=imu_time_unit, accel_unit=accel_unit, gyro_unit=gyro_unit)

    chunked = imu_table_chunks(imu, imu_format, imu_tag, imu_map, imu_time_unit, accel_unit,
                                gyro_unit)
    if chunked is not None:
        # through the file in chunks: the first chunk stands for the record in the
        # warnings, the record's span is read first where outage windows need it
        try:
            rec, fmt, notes = _ChunkedImu(chunked, need_span=bool(outage or outage_every)), \
                "table", []
            rec.first()
        except WholeFileNeeded:   # a form only the whole-file reader reads
            chunked = None
    if chunked is None:
        rec, notes, fmt = read_whole()
    if not quiet:
        from inscomp.validate import sanity_warnings

        units = dict(accel_unit=accel_unit or ("g" if fmt == "rtklib" else "m/s2"),
                     gyro_unit=gyro_unit or ("deg/s" if fmt == "rtklib" else "rad/s"),
                     time_unit=imu_time_unit if fmt == "table" else "s")
        checked, frame_fix = _body_frame(rec.first() if chunked is not None else rec,
                                         imu_rpy_deg, rpy)
        for warning in sanity_warnings(checked, frame_fix=frame_fix, **units):
            typer.echo(f"inscomp: warning: {imu}: {warning}", err=True)
    g = read_gnss(gnss, fmt=gnss_format, columns=parse_mapping(gnss_cols, "--gnss-cols"),
                  time_unit=gnss_time_unit, angle_unit=gnss_angle_unit)
    heading = None
    if gnss_heading_col is not None:
        heading = read_heading(gnss, gnss_heading_col, g.m, gnss_format)
    odo = None
    if odometer is not None:
        from inscomp.nav.odometer import read_odometer

        odo = read_odometer(odometer)
    windows = outage_windows(outage or (), outage_every or (),
                             duration_s=rec.duration_s() if chunked is not None else
                             float(rec.time[-1] - rec.time[0]))
    fus = {"huber_probability": 0.99 if robust in ("huber", "both") else 0.0}
    if robust in ("scaled", "both"):
        fus["adaptive_r_tau_s"] = 30.0
    opts = NavOptions(profile=profile, imu_rpy_deg=rpy, lever_arm_m=arm,
                      sampling=sampling or ("point" if fmt == "rtklib" else "mean"),
                      outages=tuple(windows), smooth=smooth, heading_deg=heading_deg,
                      min_quality=min_quality, outage_compensation=outage_compensation,
                      imu_time_offset_s=imu_time_offset_s, vehicle=vehicle, axle_m=axle,
                      states=states, time_offset_state=time_offset_state,
                      heading_sd_deg=gnss_heading_sd_deg,
                      fusion={**fus, "velocity_latency": velocity_latency_state},
                      spill=True if chunked is not None else None,
                      **({"chunk_samples": FILTER_ROWS} if chunked is not None else {}))
    truth_cols = None
    if truth is not None:
        df = read_table(truth)
        missing = [c for c in ("time", "lat_deg", "lon_deg", "height_m") if c not in df.columns]
        if missing:
            raise InputError(f"{truth}: expected the columns time, lat_deg, lon_deg, height_m, "
                             f"got {list(df.columns)}")
        keep = [c for c in ("time", "lat_deg", "lon_deg", "height_m", "vn", "ve", "vd")
                if c in df.columns]
        try:
            truth_cols = {c: df[c].to_numpy(dtype=float) for c in keep}
        except (TypeError, ValueError):
            raise InputError(f"{truth}: expected numbers in {keep}") from None
    try:
        res = navigate(rec, g, opts, imu_notes=notes, odometer=odo, gnss_heading=heading)
    except WholeFileNeeded:   # found further on in the file (nothing is written yet)
        from dataclasses import replace

        chunked = None
        rec, notes, _ = read_whole()
        opts = replace(opts, spill=None, chunk_samples=NavOptions().chunk_samples)
        res = navigate(rec, g, opts, imu_notes=notes, odometer=odo, gnss_heading=heading)
    if chunked is None:
        write_table(out, nav_columns(res, truth=truth_cols))
    else:
        _write_chunked(out, res, truth_cols, rec.chunk_rows)
    if report is not None:
        navigation_report(res, report, truth=truth_cols)
    if not quiet:
        sol = res.solution
        typer.echo(f"wrote {out} ({sol.time.size} epochs" +
                   (", smoothed" if res.smoothed is not None else "") + ")", err=True)
        for note in res.notes:
            typer.echo(f"  {note}", err=True)
        if res.withheld.any():
            _say_unscored(res)
            for label, sm in (("filter", False), ("smoother", True)):
                if sm and res.smoothed is None:
                    continue
                for q, qn in ((1, "fixed"), (None, "all")):
                    try:
                        s = score_withheld(res, quality=q, smoothed=sm)
                    except InputError:
                        continue
                    typer.echo(f"  {label}: horizontal error at {s.n} withheld {qn} epochs: RMS "
                               f"{s.rms_m:.3f} m, 95 % {s.p95_m:.3f} m, max {s.max_m:.3f} m",
                               err=True)
        from inscomp.nav.consistency import nis_summary

        for r in nis_summary(res.forward):
            typer.echo(f"  NIS {r.kind} ({r.dof} dof, {r.n} updates): median {r.median:.2f} "
                       f"(chi2: {r.expected_median:.2f}, band {r.band[0]:.2f}-{r.band[1]:.2f}),"
                       f" {r.gated_pct:.1f} % gated", err=True)
        if report is not None:
            typer.echo(f"wrote {report}/index.html", err=True)


#: Rows of NAV.csv computed and written at a time by the chunked path.
WRITE_ROWS = 100_000
#: IMU samples per filter run of the chunked path (its spilled outputs, and the smoother's
#: store of 5.5 kB per epoch, are resident while one run writes them).
FILTER_ROWS = 50_000


class _ChunkedImu:
    """The samples of an :class:`~inscomp.io.ImuChunks` reader as consecutive
    :class:`~inscomp.records.ImuRecord` pieces of at least 2 samples (what
    :func:`inscomp.nav.navigate` takes instead of one record), each naming its rows as the
    whole record would."""

    def __init__(self, reader, *, need_span: bool):
        self.reader = reader
        self.source = reader.source
        self.chunk_rows = WRITE_ROWS
        self._span = None
        self._first = None
        if need_span:
            t0 = t1 = None
            for c in reader:
                if c.n:
                    t0 = float(c.time[0]) if t0 is None else t0
                    t1 = float(c.time[-1])
            self._span = (t0, t1)

    def duration_s(self) -> float:
        """The record's duration [s] (infinite where the span was not read: no window to
        check against it)."""
        if self._span is None or self._span[0] is None:
            return float("inf")
        return self._span[1] - self._span[0]

    def first(self):
        """The first piece, for the sanity warnings."""
        if self._first is None:
            self._first = next(iter(self))
        return self._first

    def _record(self, parts):
        from inscomp.records import ImuRecord

        r = self.reader
        start = parts[0].start
        if len(parts) == 1:
            c = parts[0]
            t, f, w = c.time, c.f_b, c.omega_ib_b
        else:
            import numpy as np

            t = np.concatenate([c.time for c in parts])
            f = np.concatenate([c.f_b for c in parts])
            w = np.concatenate([c.omega_ib_b for c in parts])
        line0 = parts[0].line0
        if not line0:
            return _piece_class()(time=t, f_b=f, axes=r.axes, omega_ib_b=w,
                                  columns=r.columns, source=r.source, index0=start)
        return ImuRecord(time=t, f_b=f, axes=r.axes, omega_ib_b=w, columns=r.columns,
                         row_offset=line0, source=r.source)

    def __iter__(self):
        held = []   # the last piece, held back until the next has 2 samples or more
        for c in self.reader:
            if c.n == 0:
                continue
            if held and (c.n >= 2 and sum(p.n for p in held) >= 2):
                yield self._record(held)
                held = []
            held.append(c)
        if held:   # the reader has raised already if the record has fewer than 2 samples
            yield self._record(held)


@functools.cache
def _piece_class():
    """:class:`~inscomp.records.ImuRecord` of a piece of a Parquet record, its rows named
    by their index in the whole (built on first use: ``records`` is imported late)."""
    from dataclasses import dataclass

    from inscomp.records import ImuRecord

    @dataclass(frozen=True, eq=False)
    class Piece(ImuRecord):
        index0: int = 0

        def where(self, i: int) -> str:
            return f"index {i + self.index0} (t = {self.time[i]:.6g} s)"

    return Piece


def _write_chunked(out, res, truth, rows: int) -> None:
    """``NAV.csv`` written ``rows`` epochs at a time under its temporary name (the same
    bytes as :func:`~inscomp.io.write_table` of the whole table)."""
    from inscomp.io import TableWriter
    from inscomp.nav.chain import nav_columns, nees_columns

    ne = None if truth is None else nees_columns(res, truth)
    n = res.forward.time.size
    first = nav_columns(res, ne, rows=slice(0, min(n, rows)))
    spilled = [r for r in (res.forward, res.smoothed) if r is not None]
    with TableWriter(out, list(first)) as writer:
        writer.write(first)
        for a in range(rows, n, rows):
            writer.write(nav_columns(res, ne, rows=slice(a, min(n, a + rows))))
            for r in spilled:   # what was read of a spilled solution leaves RAM
                r.release()


def read_heading(path, column: str, m: int, fmt: str = "auto"):
    """The dual-antenna heading column ``column`` [deg] of a GNSS table, in radians, one per
    epoch of the GNSS record read from it (``m`` epochs; NaN: none).

    Raises
    ------
    ConfigError
        If the GNSS file is not a table, or has no such column.
    InputError
        If the column holds other than numbers or its length is not the record's.
    """
    import numpy as np

    from inscomp.errors import ConfigError, InputError
    from inscomp.io import read_table
    from inscomp.io.formats import detect_format

    kind = fmt if fmt != "auto" else detect_format(path, what="a GNSS solution")
    if kind not in ("table", "csv"):
        raise ConfigError(f"Expected --gnss-heading-col with a GNSS table (CSV or Parquet), got "
                          f"a {kind} file: {path}")
    df = read_table(path)
    if column not in df.columns:
        raise ConfigError(f"Expected --gnss-heading-col to name a column of {path}, got "
                          f"{column!r} (columns: {', '.join(map(str, df.columns))})")
    try:
        h = df[column].to_numpy(dtype=np.float64)
    except (TypeError, ValueError):
        raise InputError(f"{path}: column {column!r}: expected a heading in degrees") from None
    if h.shape != (m,):
        raise InputError(f"{path}: column {column!r}: expected {m} values, got {h.shape[0]}")
    bad = ~np.isfinite(h) & ~np.isnan(h)
    if bad.any():
        i = int(np.argmax(bad))
        raise InputError(f"{path}: column {column!r}: expected finite headings, got {h[i]!r} "
                         f"at row {i}")
    return np.deg2rad(h)


def _say_unscored(res) -> None:
    """Say which withheld GNSS epochs fall outside the solution (before its start: the
    heading is not known yet; after its end), and so are not scored."""
    import numpy as np

    g_t = np.asarray(res.gnss.time, dtype=np.float64)
    sol_t = res.forward.time
    before = int(np.count_nonzero(res.withheld & (g_t < sol_t[0])))
    after = int(np.count_nonzero(res.withheld & (g_t > sol_t[-1])))
    if before:
        typer.echo(f"  {before} withheld GNSS epoch(s) lie before the solution starts, "
                   f"{sol_t[0] - res.t0:.3f} s from the first IMU sample (it starts once "
                   f"GNSS has aligned it, so an outage at the start delays it): not scored",
                   err=True)
    if after:
        typer.echo(f"  {after} withheld GNSS epoch(s) lie after the solution ends, "
                   f"{sol_t[-1] - res.t0:.3f} s from the first IMU sample: not scored",
                   err=True)


def _body_frame(rec, imu_rpy_deg: str | None, rpy):
    """The samples of ``rec`` (sensor frame) turned into the body frame by ``--imu-rpy-deg``
    (its text, and ``rpy`` the angles parsed from it [deg]), as navigation turns them, for
    the frame check, and what fixes a z axis that points up."""
    if imu_rpy_deg is None:
        return rec, "turn the axes with --imu-rpy-deg 180,0,0 (y and z negated)"
    import numpy as np

    from inscomp.nav.rotations import euler_to_dcm
    from inscomp.records import ImuRecord

    C_bs = euler_to_dcm(np.deg2rad(rpy))
    turned = ImuRecord(time=rec.time, f_b=np.asarray(rec.f_b) @ C_bs.T, columns=rec.columns,
                       omega_ib_b=None if rec.omega_ib_b is None else
                       np.asarray(rec.omega_ib_b) @ C_bs.T)
    return turned, (f"the body z axis points up after --imu-rpy-deg {imu_rpy_deg}: check "
                    f"the mounting angles (a roll of 180 deg more negates y and z)")


def register(app) -> None:
    """Add the ``navigate`` command to a typer app."""
    from inscomp.outputs import writes

    app.command("navigate")(writes(files=("out",), folders=("report",), together=True)(
        navigate_command))
