"""``inscomp motion``: attitude, heave, surge and sway of any point of a vessel or a buoy.

Registered on the main app by :func:`register`; the work is in :mod:`inscomp.motion`, the
page in :mod:`inscomp.report.motion`. Heavy modules are imported inside the command.
"""

from __future__ import annotations

from pathlib import Path

import typer

from inscomp.cli.common import warn_line
from inscomp.outputs import writes

__all__ = ["register", "read_motion_imu", "motion_pieces", "ChunkedRun"]

#: The largest relative departure of a time step from the nominal one that motion takes.
STEP_TOLERANCE = 0.25
#: Rows of a piece of ``motion``'s output through the file in chunks (computed and written
#: at a time: the writer's backlog of pieces in memory is bounded by it).
WRITE_ROWS = 1 << 18
#: ``--reference`` is read in chunks of this share of the IMU's (:data:`inscomp.io.chunked.
#: BATCH_ROWS` rows, ``BLOCK_BYTES`` of text), one read ahead: at 2 M rows of Parquet the run
#: peaked 100 MB lower than with the IMU's chunks two ahead, in the same time.
REFERENCE_SHARE = 4


def read_motion_imu(imu: Path, *, imu_cols=None, time_unit: str = "s",
                    accel_unit: str | None = None, gyro_unit: str | None = None,
                    imu_frame: str = "frd", mag_cols: str | None = None,
                    keep_time_raw: bool | str = "arrow", warn=None):
    """The IMU samples of ``inscomp motion``, validated, in body FRD and SI.

    ``warn``, if given, is called with each unit, frame and rate warning of
    :func:`inscomp.validate.sanity_warnings` on the samples in FRD (:func:`sanity_checks`).

    Returns
    -------
    time : (n,) ndarray
        [s].
    time_out : (n,) array
        The time column as the file wrote it, for the output (an Arrow array where the
        columnar reader read it, ``keep_time_raw="arrow"``; the seconds with
        ``keep_time_raw=False``).
    f_b, omega_b : (n, 3) ndarray
        [m/s^2, rad/s], FRD.
    mag_b : (n, 3) ndarray or None
    dt : float
        The nominal sample interval [s].

    Raises
    ------
    InputError
        Missing columns, non-finite values, time not increasing, a gap or a step off the
        nominal one by more than 25 %, naming the column, the line and the time.
    ConfigError
        A bad option.
    """
    import numpy as np

    from inscomp.cli.nav import parse_mapping
    from inscomp.errors import ConfigError, InputError
    from inscomp.io import read_nav_imu, read_table
    from inscomp.records import nominal_dt
    from inscomp.validate import check_finite

    if imu_frame not in ("frd", "flu"):
        raise ConfigError(f"Expected --imu-frame frd or flu, got {imu_frame!r}")
    rec, _, fmt = read_nav_imu(imu, columns=parse_mapping(imu_cols, "--imu-cols"),
                               time_unit=time_unit, accel_unit=accel_unit, gyro_unit=gyro_unit,
                               keep_time_raw=keep_time_raw)
    check_finite(rec.f_b, rec.columns, rec.time, row_offset=rec.row_offset)
    check_finite(rec.omega_ib_b, ("gx", "gy", "gz"), rec.time, row_offset=rec.row_offset)
    t = np.asarray(rec.time, dtype=np.float64)
    if t.size < 2:
        raise InputError(f"{imu}: expected at least 2 IMU samples, got {t.size}", path=str(imu))
    exc = time_going_back(imu, t, rec.where)
    if exc is not None:
        raise exc
    dt = nominal_dt(t)
    exc = time_off_step(imu, t, dt, rec.where)
    if exc is not None:
        raise exc
    sign = np.array([1.0, -1.0, -1.0]) if imu_frame == "flu" else np.ones(3)
    f_b = np.asarray(rec.f_b, dtype=np.float64) * sign
    omega_b = np.asarray(rec.omega_ib_b, dtype=np.float64) * sign
    mag_b = None
    if mag_cols:
        names = mag_names(mag_cols)
        tab = read_table(imu, columns=names)
        mag_b = np.column_stack([tab[c].to_numpy(np.float64) for c in names])
        if mag_b.shape[0] != t.size:
            raise InputError(f"{imu}: expected the magnetometer columns {names} on every IMU "
                             f"row, got {mag_b.shape[0]} rows for {t.size} samples")
        check_finite(mag_b, tuple(names), t, row_offset=rec.row_offset)
        mag_b = mag_b * sign
    if warn is not None:
        from inscomp.records import ImuRecord
        from inscomp.validate import sanity_warnings

        frd = ImuRecord(time=t, f_b=f_b, omega_ib_b=omega_b, columns=rec.columns)
        for text in sanity_warnings(frd, **sanity_checks(fmt, imu_frame, time_unit, accel_unit,
                                                         gyro_unit)):
            warn(f"{imu}: {text}")
    time_out = rec.time_raw if rec.time_raw is not None else t
    return t, time_out, f_b, omega_b, mag_b, dt


def time_going_back(imu: Path, t, where, *, before: float | None = None):
    """The error of :func:`read_motion_imu` for the first sample of ``t`` [s] that is not
    after the one before it (``before``: the time of the sample before ``t[0]``, for a chunk
    of a record), or None. ``where(i)`` describes sample ``i`` of ``t`` for the message."""
    import numpy as np

    from inscomp.errors import InputError

    tt = t if before is None else np.concatenate([[before], t])
    k = 0 if before is None else 1                    # where t[0] is in tt
    back = np.diff(tt) <= 0
    if not back.any():
        return None
    i = int(np.argmax(back)) + 1
    return InputError(f"{imu}: column 'time': expected strictly increasing time, got "
                      f"{tt[i]!r} after {tt[i - 1]!r} at {where(i - k)}", column="time",
                      time=float(tt[i]))


def time_off_step(imu: Path, t, dt: float, where, *, before: float | None = None):
    """The error of :func:`read_motion_imu` for the first step of ``t`` off the nominal
    ``dt`` by more than :data:`STEP_TOLERANCE`, or None (``before``, ``where``: as for
    :func:`time_going_back`)."""
    import numpy as np

    from inscomp.errors import InputError

    tt = t if before is None else np.concatenate([[before], t])
    k = 0 if before is None else 1
    d = np.diff(tt)
    off = np.abs(d - dt) > STEP_TOLERANCE * dt
    if not off.any():
        return None
    i = int(np.argmax(off)) + 1
    return InputError(f"{imu}: column 'time': expected a regular step of {dt:.6g} s (+/- "
                      f"{100 * STEP_TOLERANCE:g} %), got {d[i - 1]:.6g} s at "
                      f"{where(i - k)}; motion needs gap-free samples (fill short gaps "
                      f"with inscomp convert)", column="time", time=float(tt[i]))


def sanity_checks(fmt: str, imu_frame: str, time_unit: str, accel_unit: str | None,
                  gyro_unit: str | None) -> dict:
    """The options of :func:`inscomp.validate.sanity_warnings` for samples ``motion`` read
    (in the units as read, the frame as turned into FRD): what fixes a z axis that points up
    is ``--imu-frame``."""
    raw = fmt == "rtklib"
    fix = ("use --imu-frame flu" if imu_frame == "frd" else
           "here as turned by --imu-frame flu: leave --imu-frame flu out (the file's axes "
           "are FRD already)")
    return dict(accel_unit=accel_unit or ("g" if raw else "m/s2"),
                gyro_unit=gyro_unit or ("deg/s" if raw else "rad/s"),
                time_unit=time_unit if fmt == "table" else "s", frame_fix=fix)


def _reference(path: Path | None, n: int):
    if path is None:
        return None
    import numpy as np

    from inscomp.errors import InputError
    from inscomp.io import read_table
    from inscomp.motion import OUTPUT_COLUMNS

    tab = read_table(path)
    cols = {c: tab[c].to_numpy(np.float64) for c in OUTPUT_COLUMNS[1:] if c in tab.columns}
    if not cols:
        raise InputError(f"{path}: expected reference columns among {list(OUTPUT_COLUMNS[1:])}, "
                         f"got {list(tab.columns)}", path=str(path))
    if len(tab) != n:
        raise InputError(f"{path}: expected one reference row per IMU sample ({n}), got "
                         f"{len(tab)}", path=str(path))
    return cols


@writes(files=("out",), folders=("report",), together=True)
def motion(imu: Path = typer.Option(..., "--imu", help="IMU log: CSV/Parquet (time, ax, ay, az, "
                                                       "gx, gy, gz in s, m/s^2, rad/s, body "
                                                       "FRD), an RTKLIB raw log or a ROS bag."),
           out: Path = typer.Option(..., "--out", help="Output MOTION.csv: time, roll_deg, "
                                                       "pitch_deg, yaw_deg, surge_m, sway_m, "
                                                       "heave_m, v_surge, v_sway, v_heave."),
           mode: str = typer.Option("realtime", "--mode",
                                    help="realtime (causal) or delayed (two-filter smoother, "
                                         "--delay-s of look-ahead)."),
           attitude: str = typer.Option("vru", "--attitude",
                                        help="vru (inscomp's VRU), vqf (VQF realtime, "
                                             "offlineVQF delayed) or vqf-smoothed (delayed)."),
           displacement: str = typer.Option("vru", "--displacement",
                                            help="vru (the VRU's wave model) or fft (delayed: "
                                                 "non-causal FFT double integration)."),
           lever_arm_m: str | None = typer.Option(None, "--lever-arm-m",
                                                     help="X,Y,Z [m] from the IMU to the point "
                                                          "whose motion is wanted, body FRD."),
           profile: str = typer.Option("industrial-mems", "--profile",
                                       help="Sensor profile of the IMU (noise model of the "
                                            "VRU): industrial-mems, consumer-mems, ... or a "
                                            "TOML file."),
           delay_s: float = typer.Option(240.0, "--delay-s",
                                         help="Look-ahead of --mode delayed [s]."),
           imu_frame: str = typer.Option("frd", "--imu-frame",
                                         help="frd (z down) or flu (z up, converted at the "
                                              "edge)."),
           mag_cols: str | None = typer.Option(None, "--mag-cols",
                                                  help="Magnetometer columns mx,my,mz: the "
                                                       "heading from magnetic north (the "
                                                       "VRU's or vqf's)."),
           imu_cols: list[str] | None = typer.Option(None, "--imu-cols",
                                                        help="Column mapping NAME=COLUMN for "
                                                             "time, ax, ay, az, gx, gy, gz."),
           time_unit: str = typer.Option("s", "--time-unit", help="s, ms, us or ns."),
           accel_unit: str | None = typer.Option(None, "--accel-unit", help="m/s2, g or mg."),
           gyro_unit: str | None = typer.Option(None, "--gyro-unit", help="rad/s or deg/s."),
           report: Path | None = typer.Option(None, "--report", help="Folder for an HTML report."),
           reference: Path | None = typer.Option(None, "--reference",
                                                    help="Reference CSV with some of the output "
                                                         "columns (e.g. a simulation's "
                                                         "truth.csv), scored in the report."),
           quiet: bool = typer.Option(False, "--quiet", "-q", help="No summary on stderr.")):
    """Vessel or buoy motion: roll, pitch, yaw, heave, surge and sway of any point."""
    import math

    from inscomp.cli.nav import parse_triple
    from inscomp.errors import ConfigError, about_file
    from inscomp.io import write_table
    from inscomp.motion import MotionOptions
    from inscomp.motion import motion as _motion
    from inscomp.motion.vru import vru_settings

    if not (math.isfinite(delay_s) and delay_s > 0):
        raise ConfigError(f"Expected --delay-s > 0 s, got {delay_s!r}")
    opts = MotionOptions(mode=mode, attitude=attitude, displacement=displacement,
                         lever_arm_m=parse_triple(lever_arm_m, "--lever-arm-m"),
                         delay_s=delay_s, settings=vru_settings(profile))
    if chunkable(opts, mag_cols):                  # through the file in chunks
        from inscomp.io import WholeFileNeeded

        try:
            rows, omega0, fault = _motion_chunked(imu, out, opts, imu_cols=imu_cols,
                                                  time_unit=time_unit, accel_unit=accel_unit,
                                                  gyro_unit=gyro_unit, imu_frame=imu_frame,
                                                  quiet=quiet, report=report,
                                                  reference=reference, mag_cols=mag_cols)
        except WholeFileNeeded:
            pass    # read whole, below (which also says what is wrong with the file)
        else:
            if not quiet:
                _summary(out, rows, opts.mode, omega0)
                if fault:
                    warn_line(f"{imu}: {fault}")
            return
    with about_file(imu, "an IMU log"):
        t, time_out, f_b, omega_b, mag_b, dt = read_motion_imu(
            imu, imu_cols=imu_cols, time_unit=time_unit, accel_unit=accel_unit,
            gyro_unit=gyro_unit, imu_frame=imu_frame, mag_cols=mag_cols,
            warn=None if quiet else warn_line)
    ref = _reference(reference, t.size)
    with about_file(imu, "an IMU log"):
        res = _motion(f_b, omega_b, dt, opts, mag_b=mag_b)
    cols = res.columns(time_out)
    write_table(out, cols)
    if report is not None:
        from inscomp.report.motion import motion_report

        motion_report(report, t, res, source=str(imu), reference=ref,
                      magnetometer=mag_b is not None)
    if not quiet:
        _summary(out, t.size, opts.mode, res.omega0)
        if res.faults and opts.displacement == "vru":
            warn_line(f"{imu}: {fault_warning(res.faults, float(t[res.first_fault]))}")


def fault_warning(faults: int, first_t: float) -> str:
    """What ``motion`` (and ``waves``) say when the VRU saw faults in the vertical channel
    (:attr:`inscomp.motion.MotionResult.faults`; ``first_t`` the time of the first [s]; said
    only when the displacement is the VRU's): :func:`inscomp.motion.pipeline.fault_text`."""
    from inscomp.motion.pipeline import fault_text

    return fault_text(faults, first_t, which="first")


def _summary(out: Path, rows: int, mode: str, omega0: float) -> None:
    import math

    f0 = omega0 / (2 * math.pi)
    typer.echo(f"wrote {out} ({rows} rows, {mode}; sea mean period "
               f"{1 / f0 if f0 > 0 else float('nan'):.1f} s)", err=True)


def _motion_chunked(imu: Path, out: Path, opts, *, imu_cols, time_unit, accel_unit, gyro_unit,
                    imu_frame, quiet, report: Path | None = None, reference: Path | None = None,
                    mag_cols: str | None = None) -> tuple[int, float, str]:
    """``motion`` (VRU attitude and displacement) through a plain IMU table in chunks
    (:func:`motion_pieces`), the pieces written as they come, and with ``report`` its page
    from what :class:`~inscomp.report.motion.MotionSeries` keeps of them; a ``reference``
    read in chunks beside them, row by row (:class:`_ReferenceRows`: what :func:`_reference`
    checks, in its order, after the IMU's own errors). Returns (rows, omega0, the
    :func:`fault_warning` or "").

    Raises
    ------
    WholeFileNeeded
        As :func:`motion_pieces`, or for a reference the chunked reader leaves to the
        whole-file one: nothing is left of the output.
    InputError
        As :func:`motion_pieces`, then the reference's errors (:func:`_reference`'s words);
        the outputs are discarded (``writes(together=True)``).
    """
    import contextlib

    from inscomp.io import TableWriter
    from inscomp.motion import OUTPUT_COLUMNS

    run = ChunkedRun()
    series = None
    rows = 0
    try:
        with contextlib.ExitStack() as stack:
            ref = (stack.enter_context(_ReferenceRows(reference)) if reference is not None
                   else None)
            writer = stack.enter_context(TableWriter(out, list(OUTPUT_COLUMNS),
                                                     background=True))
            pieces = stack.enter_context(contextlib.closing(motion_pieces(
                imu, opts, run, imu_cols=imu_cols, time_unit=time_unit,
                accel_unit=accel_unit, gyro_unit=gyro_unit, imu_frame=imu_frame,
                quiet=quiet, seconds=report is not None, mag_cols=mag_cols)))
            for t, raw, cols in pieces:
                writer.write({"time": raw, **cols})
                rows += len(raw)
                r = None if ref is None else ref.take(len(raw), keep=report is not None)
                if report is not None and (ref is None or r is not None):
                    if series is None:
                        from inscomp.report.motion import MotionSeries

                        series = MotionSeries(1.0 / run.dt, expected_rows=run.rows,
                                              reference=None if ref is None else ref.columns)
                    series.push(t, cols, r)
            if ref is not None:
                ref.finish(rows)             # its errors: the output goes (all or nothing)
        if report is not None:
            from inscomp.report.motion import motion_report_of

            motion_report_of(report, series, options=opts, omega0=run.omega0,
                             faults=run.faults, first_fault_s=(
                                 run.first_t - series.t0 if run.faults else None),
                             source=str(imu), magnetometer=bool(mag_cols))
    finally:
        if series is not None:
            series.close()
    for text in run.warnings:               # once the output is in place
        warn_line(text)
    return writer.rows, run.omega0, run.fault


def _read_errors():
    """What reading a reference may raise that the whole-record path raises after the IMU's
    errors (:func:`_reference` reads it after the IMU): kept for then."""
    from inscomp.errors import InputError

    return (InputError, FileNotFoundError, IsADirectoryError, PermissionError)


class _TableRows:
    """The rows of a table read in chunks (:class:`~inscomp.io.ChunkedTable`'s
    :class:`~inscomp.io.TableChunk` objects, or a :class:`~inscomp.io.chunked.ReadAhead` of
    them), handed out ``k`` at a time whatever the chunks: another file row by row with the
    IMU's pieces (a reference), or other columns of the IMU file (the magnetometer). Holds
    at most a chunk and a piece."""

    def __init__(self, chunks, columns):
        self._chunks = iter(chunks)
        self.columns = tuple(columns)
        self._held: list = []          # (rows, dict of columns) in order
        self._held_n = 0
        self.taken = 0
        self.ended = False

    def _pull(self) -> bool:
        for tc in self._chunks:
            if tc.n:
                self._held.append((tc.n, {c: tc.numbers[c] for c in self.columns}))
                self._held_n += tc.n
                return True
        self.ended = True
        return False

    def take(self, k: int, *, keep: bool = True):
        """The next ``k`` rows, fewer where the table ends first: ``(m, dict of (m,)
        ndarray)`` (with ``keep=False`` the rows are counted, the dict left empty)."""
        import numpy as np

        while self._held_n < k and not self.ended:
            self._pull()
        parts, m = [], 0
        while self._held and m < k:
            n, cols = self._held[0]
            use = min(n, k - m)
            parts.append({c: v[:use] for c, v in cols.items()} if keep else {})
            if use < n:
                self._held[0] = (n - use, {c: v[use:] for c, v in cols.items()})
            else:
                self._held.pop(0)
            m += use
        self._held_n -= m
        self.taken += m
        if not keep:
            return m, {}
        if len(parts) == 1:
            return m, parts[0]
        return m, {c: np.concatenate([p[c] for p in parts]) if parts else np.zeros(0)
                   for c in self.columns}

    def count(self) -> int:
        """The table's rows: those taken, held and left (read on to its end)."""
        n = self._held_n
        self._held, self._held_n = [], 0
        if not self.ended:
            for tc in self._chunks:
                n += tc.n
            self.ended = True
        return self.taken + n


class _ReferenceRows:
    """``--reference`` read in chunks beside the output's pieces, in memory bounded by the
    chunk: its columns among :data:`~inscomp.motion.OUTPUT_COLUMNS`, row by row.

    It checks what :func:`_reference` checks and in its order, words each error as it does
    and raises it, in :meth:`finish`, after the IMU's own errors (the whole-record path reads
    the reference after the IMU): a file that cannot be read (every column is read as
    numbers, as :func:`~inscomp.io.read_table` reads them), then no column of the output,
    then a number of rows other than the IMU's. A form the chunked reader leaves to the
    whole-file one (:class:`~inscomp.io.WholeFileNeeded`) is raised where it is found: the
    run then goes the whole-record path. A context manager (the reading thread stops on
    leaving it).
    """

    def __init__(self, path: Path):
        from inscomp.io import ChunkedTable, chunked, table_columns
        from inscomp.io.chunked import ReadAhead

        self.path = path
        self.error = None
        self.short = False
        self.names: list = []
        self.columns: list = []
        self._rows = self._ahead = None
        try:
            names = table_columns(path)
            table = ChunkedTable(path, columns=names,
                                 batch_rows=max(1, chunked.BATCH_ROWS // REFERENCE_SHARE),
                                 block_bytes=max(1, chunked.BLOCK_BYTES // REFERENCE_SHARE))
        except _read_errors() as exc:
            self.error = exc
            return
        from inscomp.motion import OUTPUT_COLUMNS

        self.names = list(names)
        self.columns = [c for c in OUTPUT_COLUMNS[1:] if c in names]
        self._ahead = ReadAhead(table, depth=1)         # parsed meanwhile
        self._rows = _TableRows(self._ahead, self.columns)

    def take(self, k: int, *, keep: bool = True):
        """The next ``k`` rows (a dict of (k,) arrays of :attr:`columns`), or None once the
        reference has failed or ended before them (:meth:`finish` then raises)."""
        if self.error is not None or self.short:
            return None
        try:
            m, cols = self._rows.take(k, keep=keep)
        except _read_errors() as exc:
            self.error = exc
            return None
        if m < k:
            self.short = True
            return None
        return cols

    def finish(self, n: int) -> None:
        """Raise what :func:`_reference` raises of this reference for ``n`` IMU samples."""
        from inscomp.errors import InputError
        from inscomp.io import WholeFileNeeded
        from inscomp.motion import OUTPUT_COLUMNS

        if self.error is not None:
            raise self.error
        rows = self._rows.count()
        if rows == 0:
            raise WholeFileNeeded("a reference without rows")     # its reader's words
        if not self.columns:
            raise InputError(f"{self.path}: expected reference columns among "
                             f"{list(OUTPUT_COLUMNS[1:])}, got {self.names}",
                             path=str(self.path))
        if rows != n:
            raise InputError(f"{self.path}: expected one reference row per IMU sample ({n}), "
                             f"got {rows}", path=str(self.path))

    def __enter__(self) -> _ReferenceRows:
        return self

    def __exit__(self, *exc) -> None:
        if self._ahead is not None:
            self._ahead.stop()


class ChunkedRun:
    """What a run of :func:`motion_pieces` found, once it has ended.

    Attributes
    ----------
    omega0 : float
        The sea's mean angular frequency the VRU found [rad/s].
    fault : str
        The :func:`fault_warning` of the faults the VRU saw, or "".
    faults : int
        How many (:attr:`inscomp.motion.MotionResult.faults`).
    first_t : float
        The time of the sample at which the first was detected [s] (NaN: none).
    warnings : list of str
        The unit, frame and rate warnings of the samples (none with ``quiet``), each naming
        the file, for the caller to print.
    dt : float
        The nominal sample interval [s] (known from the first piece on).
    rows : int
        The record's rows as far as they are known (a Parquet file's, or a text's size over
        the bytes of its first rows; known from the first piece on).
    """

    def __init__(self):
        self.omega0 = float("nan")
        self.fault = ""
        self.faults = 0
        self.first_t = float("nan")
        self.warnings: list = []
        self.dt = float("nan")
        self.rows = 0


def mag_names(text: str) -> list[str]:
    """The three magnetometer columns of ``--mag-cols mx,my,mz``; raises
    :class:`~inscomp.errors.ConfigError` for another form."""
    from inscomp.errors import ConfigError

    names = [c.strip() for c in text.split(",")]
    if len(names) != 3 or not all(names) or len(set(names)) != 3:
        raise ConfigError(f"Expected --mag-cols as three column names mx,my,mz, got {text!r}")
    return names


def chunkable(opts, mag_cols) -> bool:
    """Whether :func:`motion_pieces` computes ``opts`` through the file in chunks: the
    VRU's attitude and displacement (delayed: without a magnetometer), and in realtime vqf's
    causal attitude beside the VRU's displacement (offlineVQF and the delayed magnetic
    heading take the whole record)."""
    return opts.displacement == "vru" and (
        (opts.attitude == "vru" and not (mag_cols and opts.mode == "delayed"))
        or (opts.attitude == "vqf" and opts.mode == "realtime"))


def motion_pieces(imu: Path, opts, run: ChunkedRun, *, imu_cols, time_unit, accel_unit,
                  gyro_unit, imu_frame, quiet, seconds: bool = False,
                  mag_cols: str | None = None):
    """``motion``'s output (the VRU's displacement and its attitude, or in realtime vqf's
    causal attitude) through a plain IMU table in chunks, in memory bounded by the chunk,
    the numbers of the whole-record path bit for bit:

    - realtime: :class:`~inscomp.motion.online.MotionProcessor` (the bits of
      :func:`~inscomp.motion.motion`, for any chunking) on each piece as it is read;
    - delayed: :class:`~inscomp.motion.spilled.DelayedMotion` (the forward run on each chunk,
      the samples and its rows to temporary files, the time column as read to another), then
      its passes over the record, then the pieces in order.

    A generator (close it, e.g. with :func:`contextlib.closing`, for its temporary files to
    go at once): yields ``(t, time_raw, columns)`` per piece of at most :data:`WRITE_ROWS`
    rows, ``t`` the seconds (with ``seconds``, else None), ``time_raw`` the time column as the
    file wrote it (an Arrow array), ``columns`` :data:`~inscomp.motion.OUTPUT_COLUMNS` but
    ``time``. ``run`` holds what the run found (the sanity warnings among it, unless
    ``quiet``), once the generator has ended. ``mag_cols`` (the heading's: vqf's or the
    VRU's through :func:`~inscomp.motion.pipeline.mag_heading`; realtime only) are read
    beside the samples and checked as :func:`read_motion_imu`
    checks them, after the samples' own checks: the option's form, the columns (a file the
    chunked reader cannot read them from goes to the whole-file path), the values finite.

    Raises
    ------
    WholeFileNeeded
        For what the whole-file path must read (it then reads or reports it as it always
        has). Realtime pieces may have been given before.
    InputError
        A problem of the samples (a value not finite, time not increasing, a step off the
        nominal one): the whole-file path's error, worded as it words it, found in memory
        bounded by the chunk. Realtime pieces may have been given before.
    """
    import contextlib
    import itertools

    import numpy as np

    from inscomp.cli.common import RunProgress, imu_table_chunks
    from inscomp.cli.nav import parse_mapping
    from inscomp.errors import ConfigError, InputError, about_file
    from inscomp.io import ChunkedTable, WholeFileNeeded
    from inscomp.io.chunked import ArraySpool, ReadAhead
    from inscomp.motion import OUTPUT_COLUMNS
    from inscomp.records import DT_STEPS, nominal_dt
    from inscomp.validate import check_finite
    from inscomp.validate.sanity import SanityStream

    if imu_frame not in ("frd", "flu"):
        raise ConfigError(f"Expected --imu-frame frd or flu, got {imu_frame!r}")
    if opts.mode == "delayed" and mag_cols:
        # the VRU's magnetic heading, delayed: a forward and a backward run over the record
        raise WholeFileNeeded("the delayed magnetic heading")
    reader = imu_table_chunks(imu, "auto", None, parse_mapping(imu_cols, "--imu-cols"),
                              time_unit, accel_unit, gyro_unit)
    if reader is None:
        raise WholeFileNeeded("not a plain IMU table")
    delayed = opts.mode == "delayed"
    sign = np.array([1.0, -1.0, -1.0]) if imu_frame == "flu" else np.ones(3)
    sanity = None if quiet else SanityStream(
        axes=reader.axes, columns=reader.columns, omega=True,
        **sanity_checks("table", imu_frame, time_unit, accel_unit, gyro_unit))
    proc = None
    last_t = None
    first_t = None       # the time of the sample at which the first fault was detected
    passes = ["motion (forward)", "motion (smooth)", "motion (write)"] if delayed else \
        ["motion"]
    with contextlib.ExitStack() as stack:
        prog = stack.enter_context(RunProgress(reader.size, passes, quiet))
        # realtime: the pieces as they come; delayed: after the whole file is read
        times = stack.enter_context(ArraySpool()) if delayed else None
        secs = stack.enter_context(ArraySpool()) if delayed and seconds else None
        ahead = stack.enter_context(ReadAhead(reader, depth=2))   # parsed meanwhile
        # the step is that of the first DT_STEPS steps: the first chunk holds them
        # a problem of the samples is the whole-record path's error: the first of the
        # highest priority (read_motion_imu's order of checks) in the whole file, so after
        # the first the file is read on (nothing computed) for any of a higher priority;
        # those of the magnetometer come after them: 4 the option's form, 5 a value that is
        # not finite (a column missing or that does not read as numbers: the whole path's)
        found: dict = {}
        mag = names = None
        if mag_cols:
            try:
                names = mag_names(mag_cols)
            except ConfigError as exc:
                found[4] = exc
            else:
                mag = _TableRows(stack.enter_context(ReadAhead(
                    ChunkedTable(imu, columns=names), depth=2)), names)
        dt = None
        n_read = 0
        for chunk in _first_at_least(ahead, DT_STEPS + 1):
            prog(0, chunk)
            t, f_b, omega_b = chunk.time, chunk.f_b, chunk.omega_ib_b
            n_read += chunk.n
            if not np.isfinite(t).all():
                raise WholeFileNeeded("a time that is not finite")
            _sample_errors(imu, chunk, reader.columns, last_t, found)
            if 0 in found:
                break                      # nothing comes before the first of these
            if dt is None and 2 not in found:
                dt = nominal_dt(t)         # (of the first DT_STEPS steps: this chunk's)
            if dt is not None and not found.keys() & {2, 3}:
                exc = time_off_step(imu, t, dt, chunk.where, before=last_t)
                if exc is not None:
                    found[3] = exc
            last_t = float(t[-1])
            mag_b = None
            if mag is not None:
                m, cols = mag.take(chunk.n, keep=5 not in found)
                if m != chunk.n:
                    raise WholeFileNeeded("magnetometer rows other than the IMU's")
                if 5 not in found:
                    m_file = np.column_stack([np.asarray(cols[c], np.float64)
                                              for c in names])
                    try:
                        check_finite(m_file, tuple(names), t, lines=chunk.line_numbers(),
                                     index_offset=chunk.start)
                    except InputError as exc:
                        found[5] = exc
                    mag_b = m_file * sign                  # the heading uses it
            if found:
                continue
            if proc is None:
                # the record's rows: a Parquet file's, or a text's size over the bytes of
                # the rows of this first chunk (for the room of the delayed mode's files)
                rows = reader.n_rows or (reader.size * chunk.n // max(chunk.position, 1))
                run.dt, run.rows = dt, rows
                proc = _processor(dt, opts, rows)
                stack.callback(getattr(proc, "close", lambda: None))
            f_b, omega_b = f_b * sign, omega_b * sign
            if sanity is not None:
                sanity.push(t, f_b, omega_b)
            rows_before = proc.count
            if delayed:
                proc.push(f_b, omega_b)
                times.append(chunk.time_raw)
                if secs is not None:
                    secs.append(t)
            else:
                for a in range(0, f_b.shape[0], WRITE_ROWS):  # the writer's backlog bounded
                    b = a + WRITE_ROWS
                    cols = proc.push(f_b[a:b], omega_b[a:b], a_n=False,
                                     mag_b=None if mag_b is None else mag_b[a:b])
                    yield (t[a:b] if seconds else None, chunk.time_raw.slice(a, WRITE_ROWS),
                           {c: cols[c] for c in OUTPUT_COLUMNS[1:]})
            if first_t is None and proc.state.faults:
                first_t = float(t[proc.state.first_fault - rows_before])
        if mag is not None and 0 not in found and mag.count() != n_read:
            raise WholeFileNeeded("magnetometer rows other than the IMU's")
        if found:
            with about_file(imu, "an IMU log"):
                raise found[min(found)]
        if proc is None:
            raise WholeFileNeeded("no samples")
        if not delayed:
            with about_file(imu, "an IMU log"):
                proc.check_mag()
        ahead.stop()
        if delayed:
            if proc.count < 2:
                raise WholeFileNeeded("fewer than 2 samples")
            smoothed = [0]                 # rows' worth of the passes done, for the rate

            def smoothing(share: float) -> None:
                rows_done = int(share * proc.count)
                prog(1, _Done(rows_done - smoothed[0], int(reader.size * share)))
                smoothed[0] = rows_done

            proc.finish(smoothing)
            i = 0
            for raw, sec in zip(times, secs if secs is not None else itertools.repeat(None),
                                strict=False):
                for a in range(0, len(raw), WRITE_ROWS):     # the writer's backlog bounded
                    part = raw.slice(a, WRITE_ROWS)
                    t_part = None if sec is None else sec.slice(a, WRITE_ROWS).to_numpy()
                    cols = proc.columns(i, i + len(part))
                    i += len(part)
                    yield t_part, part, cols
                    prog(2, _Done(len(part), reader.size * i // proc.count))
            run.omega0 = proc.omega0
        else:
            run.omega0 = proc.state.omega0
    run.warnings = [f"{imu}: {text}" for text in
                    (sanity.warnings() if sanity is not None else ())]
    st = proc.state
    run.fault = fault_warning(st.faults, first_t) if st.faults else ""
    run.faults = st.faults
    run.first_t = first_t if st.faults else float("nan")


def _sample_errors(imu: Path, chunk, columns, before, found: dict) -> None:
    """Add to ``found`` (priority -> error, the first of each) the errors of the first
    checks of :func:`read_motion_imu` on a chunk's samples, in its order: 0 an acceleration
    that is not finite, 1 a rate that is not, 2 time not increasing (``before``: the time of
    the sample before the chunk); 3, a step off the nominal one, is the caller's (the step
    is known after the first chunk)."""
    from inscomp.errors import InputError
    from inscomp.validate import check_finite

    lines = chunk.line_numbers()
    for prio, values, names in ((0, chunk.f_b, columns),
                                (1, chunk.omega_ib_b, ("gx", "gy", "gz"))):
        if prio not in found:
            try:
                check_finite(values, names, chunk.time, lines=lines, index_offset=chunk.start)
            except InputError as exc:
                found[prio] = exc
    if 2 not in found:
        exc = time_going_back(imu, chunk.time, chunk.where, before=before)
        if exc is not None:
            found[2] = exc


def _processor(dt: float, opts, rows: int):
    """The chunk processor of :func:`motion_pieces` for ``opts.mode`` (``rows``: the
    record's length as far as it is known)."""
    if opts.mode == "delayed":
        from inscomp.motion.spilled import DelayedMotion

        return DelayedMotion(dt, opts, expected_rows=rows)
    from inscomp.motion.online import MotionProcessor

    return MotionProcessor(dt, settings=opts.vru_settings(), lever_arm_m=opts.lever_arm_m,
                           attitude=opts.attitude)


class _Done:
    """What :class:`~inscomp.cli.common.RunProgress` reads of a chunk: rows and position."""

    def __init__(self, n: int, position: int):
        self.n, self.position = n, position


def register(app: typer.Typer) -> None:
    """Add the ``motion`` command to ``app``."""
    app.command()(motion)


def _first_at_least(chunks, n: int):
    """The chunks, the first ones merged until they hold at least ``n`` samples (or all)."""
    held = []
    for chunk in chunks:
        if held is None:
            yield chunk
            continue
        held.append(chunk)
        if sum(c.n for c in held) >= n:
            yield _merged(held)
            held = None
    if held:
        yield _merged(held)


def _merged(held):
    """One :class:`~inscomp.io.ImuChunk` of consecutive ones."""
    if len(held) == 1:
        return held[0]
    from dataclasses import replace

    import numpy as np
    import pyarrow as pa

    return replace(held[0], time=np.concatenate([c.time for c in held]),
                   f_b=np.concatenate([c.f_b for c in held]),
                   omega_ib_b=np.concatenate([c.omega_ib_b for c in held]),
                   time_raw=pa.concat_arrays([c.time_raw for c in held]), lines=None,
                   position=held[-1].position)
