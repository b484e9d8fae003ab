"""The sea-state command: ``inscomp waves``.

Registered on the main app by :func:`register`. It reads a ``MOTION.csv`` (heave, and
surge/sway for the directions), an accelerometer-only log taken as level (``--accel-cols
z=NAME`` and the other common input options), or a raw 6-DOF IMU log (through
:func:`inscomp.motion.motion` first, with the options of ``inscomp motion``), calls
:func:`inscomp.waves.sea_state` and writes ``WAVES.csv``, ``SPEC.nc`` and a report, all
together or none. Windows that the quality tests flag suspect or fail are named in one
warning on stderr (not with ``--quiet``) and in the ``qc_flag``/``qc_tests`` columns.
"""

from __future__ import annotations

from pathlib import Path

import typer

from inscomp.cli.common import Quiet, input_options, parse_band, read_input, stages, warn_line
from inscomp.errors import ConfigError, InputError, about_file
from inscomp.outputs import writes

__all__ = ["register"]

#: What FILE may be (``--input``).
INPUT_KINDS = ("auto", "motion", "accel", "imu")
_GYRO_NAMES = ("gx", "gy", "gz")


def _span(text: str | None):
    if text is None:
        return None
    try:
        a, b = (v.strip() for v in text.split(":"))
        lo = float(a) if a else 0.0
        hi = float(b) if b else float("inf")
    except ValueError:
        raise ConfigError(f"Expected --segment START:END in seconds from the first sample "
                          f"(either may be empty), got {text!r}") from None
    if not hi > lo >= 0:
        raise ConfigError(f"Expected --segment START:END with 0 <= START < END, got {text!r}")
    return lo, hi


def _cut(t, z, hz, span, t0: float):
    """The samples of one piece within ``--segment`` (seconds from the record's first sample
    ``t0``, whatever part they lie in): ``(t, z, hz)``, maybe empty."""
    if span is None:
        return t, z, hz
    rel = t - t0
    keep = (rel >= span[0]) & (rel < span[1])
    if keep.all():
        return t, z, hz
    return t[keep], z[keep], None if hz is None else hz[keep]


def _motion_available() -> bool:
    import importlib.util

    return importlib.util.find_spec("inscomp.motion") is not None


def _detect(file: Path, kind: str, inp: dict) -> str:
    from inscomp.io import table_columns
    from inscomp.waves.inputs import is_motion_table

    if kind != "auto":
        return kind
    names = [c.strip() for c in inp["columns"].split(",")] if inp["columns"] else None
    with about_file(file, "a CSV or Parquet table"):
        cols = table_columns(file, names=names)
    if is_motion_table(cols):
        return "motion"
    if inp["accel_cols"]:
        return "accel"
    if all(g in cols for g in _GYRO_NAMES):
        return "imu"
    return "accel"


def _no_vertical(file: Path, axes, columns) -> InputError:
    return InputError(f"{file}: expected a vertical axis (z, down in the body frame: "
                      f"--accel-cols z=NAME, or -NAME for an up-positive sensor), got "
                      f"axes {', '.join(axes)} (columns {', '.join(columns)})")


def _pieces_accel(file: Path, inp: dict, quiet: bool, notes: list):
    """Vertical acceleration (up) of a level accelerometer: ``(part, time, up, None)`` per
    piece, read and validated chunk by chunk (:func:`~inscomp.cli.common.open_input`), one
    part per segment of the gap policy; through the whole-file reader where the chunks
    cannot serve. The reader's notes are printed and added to ``notes`` once read."""
    from contextlib import closing

    from inscomp.cli.common import echo_notes, open_input
    from inscomp.io import WholeFileNeeded

    try:
        src = open_input(file, inp)
    except WholeFileNeeded:
        src = None
    if src is None:
        val = read_input(file, inp, quiet)
        notes.extend(val.notes)
        for i, seg in enumerate(val.segments):
            if "z" not in seg.axes:
                raise _no_vertical(file, seg.axes, seg.columns)
            yield i, seg.time, -seg.f_b[:, seg.axes.index("z")], None
        return
    r = src.reader
    if "z" not in r.axes:
        src.close()
        raise _no_vertical(file, r.axes, r.columns)
    j = r.axes.index("z")
    with closing(src), about_file(file, "a CSV or Parquet table"):
        for chunk in src:
            if not src.failed:          # else the pass ends in its error
                yield chunk.segment, chunk.time, -chunk.f_b[:, j], None
    notes.extend(src.summary.notes)
    echo_notes(src.summary.notes, src.summary.warnings, quiet)


class _Redo(Exception):  # noqa: N818 -- a signal: analyse again from the whole file
    """The chunked reader of a 6-DOF log gave up after some pieces (the whole-file path
    reads it instead)."""


def _pieces_imu(file: Path, inp: dict, direction: str, mo: dict, quiet: bool, notes: list,
                whole: bool = False):
    """Heave (and surge/sway or north/east) of a raw 6-DOF log through ``inscomp motion``:
    ``(0, time, heave, horizontal)`` per piece, in chunks (:func:`_imu_chunked`) where
    ``inscomp motion`` reads in chunks, else from the whole record (``whole``: at once);
    north and east from surge, sway and yaw on both paths (the same bits). Raises
    :class:`_Redo` where the chunks gave up after some pieces."""
    import numpy as np

    from inscomp.cli.motion import chunkable, read_motion_imu
    from inscomp.cli.nav import parse_triple
    from inscomp.motion import MotionOptions, motion
    from inscomp.motion.vru import vru_settings

    if direction == "true" and not mo["mag_cols"]:
        raise InputError(f"{file}: --direction true: expected a heading, from a magnetometer "
                         f"(--mag-cols mx,my,mz); without one the heading is the gyros' (its "
                         f"north is where it started): use --direction vessel")
    opts = MotionOptions(mode=mo["mode"], attitude=mo["attitude"],
                         displacement=mo["displacement"],
                         lever_arm_m=parse_triple(mo["lever_arm_m"], "--lever-arm-m"),
                         delay_s=mo["delay_s"],
                         settings=vru_settings(inp["profile"] or "industrial-mems"))
    accel_unit = None if inp["accel_unit"] == "m/s2" else inp["accel_unit"]
    notes.append(f"motion: {opts.mode}, attitude {opts.attitude}, displacement "
                 f"{opts.displacement}"
                 + (f", lever arm {opts.lever_arm_m} m" if any(opts.lever_arm_m) else ""))
    def horizontal(surge, sway, yaw_deg):
        if direction == "none":
            return None
        if direction == "true":       # north, east: from the columns, as the chunks have them
            from inscomp._kernels.motion import vessel_to_level

            ne = np.empty((surge.shape[0], 2))
            vessel_to_level(np.ascontiguousarray(surge), np.ascontiguousarray(sway),
                            np.ascontiguousarray(yaw_deg), ne)
            return ne
        return np.column_stack([surge, sway])

    if not whole and chunkable(opts, mo["mag_cols"]):
        given = False
        try:
            for t, heave, surge, sway, yaw in _imu_chunked(file, opts, mo, inp["time_unit"],
                                                           accel_unit, quiet):
                given = True
                yield 0, t, heave, horizontal(surge, sway, yaw)
            return
        except _WholeFile:
            if given:
                raise _Redo() from None
    with about_file(file, "an IMU log"):
        t, _, f_b, omega_b, mag_b, dt = read_motion_imu(
            file, imu_cols=mo["imu_cols"], time_unit=inp["time_unit"], accel_unit=accel_unit,
            gyro_unit=mo["gyro_unit"], imu_frame=mo["imu_frame"], mag_cols=mo["mag_cols"],
            keep_time_raw=False,    # waves writes window times of its own
            warn=None if quiet else warn_line)
        res = motion(f_b, omega_b, dt, opts, mag_b=mag_b)
    if res.faults and not quiet and opts.displacement == "vru":
        from inscomp.cli.motion import fault_warning

        warn_line(f"{file}: {fault_warning(res.faults, float(t[res.first_fault]))}")
    yield 0, t, res.heave, horizontal(res.surge, res.sway, np.rad2deg(res.rpy[:, 2]))


class _WholeFile(Exception):  # noqa: N818 -- a signal, not an error of the user's
    """:func:`_imu_chunked` cannot read the file in chunks."""


def _imu_chunked(file: Path, opts, mo: dict, time_unit: str, accel_unit, quiet: bool):
    """Time, heave, surge, sway and yaw [deg] of ``inscomp motion`` through a plain IMU
    table in chunks (:func:`inscomp.cli.motion.motion_pieces`, with the magnetometer of
    ``--mag-cols``: the numbers of the whole-record path, bit for bit, in memory bounded by
    the chunk), a piece at a time;
    raises :class:`_WholeFile` for what the whole-record path must read (which then
    reports any problem of the file as it always has)."""
    import contextlib

    from inscomp.cli.motion import ChunkedRun, motion_pieces
    from inscomp.io import WholeFileNeeded

    run = ChunkedRun()
    try:
        with about_file(file, "an IMU log"), contextlib.closing(motion_pieces(
                file, opts, run, imu_cols=mo["imu_cols"], time_unit=time_unit,
                accel_unit=accel_unit, gyro_unit=mo["gyro_unit"], imu_frame=mo["imu_frame"],
                quiet=quiet, seconds=True, mag_cols=mo["mag_cols"])) as pieces:
            for t, _, cols in pieces:
                yield t, cols["heave_m"], cols["surge_m"], cols["sway_m"], cols["yaw_deg"]
    except WholeFileNeeded:
        raise _WholeFile() from None
    for text in run.warnings:
        warn_line(text)
    if run.fault and not quiet:
        warn_line(f"{file}: {run.fault}")


#: Samples of every window's heave kept for the report's line plot (longer records: its
#: envelope, :class:`~inscomp.waves.HeavePreview`).
_HEAVE_DRAWN = 200_000


class _Part:
    """One part of the record (between gaps) as its pieces come: the sea-state stream of
    its samples within ``--segment``. An error of the stream (a check of the analysis) is
    held, not raised: the whole-file path analyses a part only after the reader has read
    and checked the whole file, and skips a part shorter than a window without analysing
    it; :func:`_analyse` raises it when the part turns out to count."""

    def __init__(self, heave_limit: int, analyse: bool = True):
        self.stream = None
        self.error = None           # the stream's InputError, held
        self.analyse = analyse      # False once the run has an error: only counted
        self.heave_limit = heave_limit
        self.raw = 0                # samples of the part
        self.n = 0                  # of them within --segment
        self.t_first = self.t_second = self.t_last = None

    def push(self, t, z, hz, quantity, reference, opts) -> None:
        from inscomp.waves import SeaStateStream

        if t.size == 0:
            return
        if self.n == 0:
            self.t_first = float(t[0])
        if self.n < 2:
            both = t[:2] if self.n == 0 else t[:1]
            if self.n + both.size >= 2:
                self.t_second = float(both[-1])
        self.n += t.size
        self.t_last = float(t[-1])
        if not self.analyse or self.error is not None:
            return
        try:
            if self.stream is None:
                self.stream = SeaStateStream(quantity=quantity, horizontal=hz is not None,
                                             direction_reference=reference, options=opts,
                                             heave_limit=self.heave_limit)
            self.stream.push(t, z, hz)
        except InputError as exc:
            self.error, self.stream = exc, None

    def finish(self):
        """The part's result; raises its held error, or the stream's at its end."""
        if self.error is not None:
            raise self.error
        return self.stream.finish()


def _motion_table(file: Path, inp: dict, direction: str, span, opts):
    """A ``MOTION.csv``'s sea state, read in chunks (:class:`~inscomp.waves.inputs.
    MotionChunks`; read again onto the nominal grid where gaps are filled), or whole
    (:func:`~inscomp.waves.inputs.read_motion`) where the chunks cannot serve: the results,
    the parts skipped, the notes and the horizontals' reference."""
    from inscomp.io import WholeFileNeeded
    from inscomp.waves.inputs import MotionChunks, Resample, read_motion

    kw = dict(time_col=inp["time_col"], time_unit=inp["time_unit"], direction=direction,
              on_gap=inp["on_gap"],
              max_fill_s=10.0 if inp["max_fill_s"] is None else inp["max_fill_s"],
              on_bad_line=inp["on_bad_line"])
    what = "a CSV or Parquet table"
    try:
        with about_file(file, what):
            mc = MotionChunks(file, **kw)
        ref = mc.direction_reference
        try:
            got = _analyse(mc.pieces(), file, "displacement", ref or "true", span, opts, what)
        except Resample:
            got = _analyse(mc.pieces(), file, "displacement", ref or "true", span, opts, what)
        return (*got, list(mc.notes), ref)
    except WholeFileNeeded:
        pass                        # the whole-file reader reads it, and words its errors
    with about_file(file, what):
        ms = read_motion(file, **kw)
    ref = ms.direction_reference
    pieces = ((i, t, z, hz) for i, (t, z, hz) in enumerate(ms.parts))
    return (*_analyse(pieces, file, "displacement", ref or "true", span, opts,
                      t0=ms.start_s), list(ms.notes), ref)


def _analyse(pieces, file: Path, quantity: str, reference: str, span, opts,
             what: str = "a readable file", t0: float | None = None):
    """The sea state of the parts of ``pieces`` (``(part, time, vertical, horizontal)``):
    a stream per part, its windows analysed as the samples come; where there are several
    parts, those shorter than a window are skipped. Returns the results and the number of
    parts skipped. ``--segment`` counts from ``t0``, the record's first sample (default: the
    first piece's).

    The errors are those of the whole-file path, in its order: the reader's (raised by
    ``pieces`` while read, or at its end) before any of the analysis, which are held
    (:class:`_Part`) until the pieces are all read; then the first part's that counts.
    Only the first part keeps its windows' heave (for the report's line plot, up to
    :data:`_HEAVE_DRAWN` samples): a record of several parts is drawn from the envelope."""
    results = []
    skipped = 0
    first_short = None          # a first part shorter than a window: its error, if alone
    failed = None               # the first error of the analysis of a part that counts
    last = None
    n_parts = 0
    part = index = None

    def close(p):
        nonlocal skipped, first_short, n_parts, failed
        if p is None or p.raw < 2:
            return                  # not a part (a reader drops those of one sample)
        n_parts += 1
        if p.n < 2:
            return                  # a part outside the segment
        if (p.t_last - p.t_first) + (p.t_second - p.t_first) < opts.window_s - 1e-9:
            if n_parts == 1:
                first_short = p
            else:
                skipped += 1
            return
        if failed is not None:
            return
        try:
            results.append(p.finish())
        except InputError as exc:
            failed = exc

    with about_file(file, what):
        for i, t, z, hz in pieces:
            if t.size == 0:
                continue
            if t0 is None:
                t0 = float(t[0])    # --segment counts from the record's first sample
            if part is None or i != index:
                close(part)
                part, index = _Part(_HEAVE_DRAWN if part is None else 0,
                                    analyse=failed is None), i
            part.raw += t.size
            last = float(t[-1])
            part.push(*_cut(t, z, hz, span, t0), quantity, reference, opts)
        close(part)
        if first_short is not None:
            if n_parts == 1:
                results.append(first_short.finish())  # raises: shorter than a window
            else:
                skipped += 1
        if failed is not None:
            raise failed
        if not results and not skipped and span is not None and t0 is not None:
            raise InputError(f"--segment {span[0]:g}:{span[1]:g}: expected samples in that "
                             f"span, got none (the record lasts {last - t0:.6g} s)")
    if len(results) > 1:        # say which part a note is of
        from dataclasses import replace

        results = [replace(r, notes=[f"the part from t = {r.start_s[0]:.6g} s: {n}"
                                     for n in r.notes]) for r in results]
    return results, skipped


def _run(file, kind, inp, direction, span, opts, quiet, mo):
    """Parts -> one SeaStateResult (the windows of all parts); also the notes, the quantity
    analysed and how many of the first notes the reader printed already."""
    from inscomp.waves import concatenate

    notes: list = []
    said = 0
    reference = "true"
    if kind == "motion":
        quantity = "displacement"
        results, skipped, notes, reference = _motion_table(file, inp, direction, span, opts)
        if direction != "auto" and direction != "none" and reference is None:
            raise InputError(f"{file}: --direction {direction}: expected surge_m and sway_m")
        reference = reference or "true"
    elif kind == "accel":
        if direction in ("true", "vessel"):
            raise InputError(f"{file}: --direction {direction}: an accelerometer log taken as "
                             f"level has no heading and no horizontal displacement; give a "
                             f"MOTION.csv for directions")
        quantity = "acceleration"
        results, skipped = _analyse(_pieces_accel(file, inp, quiet, notes), file, quantity,
                                    reference, span, opts)
        said = len(notes)            # the reader's: printed
    elif kind == "imu":
        if not _motion_available():
            raise InputError(
                f"{file}: a raw 6-DOF IMU log (gyro columns gx, gy, gz) must go through "
                f"`inscomp motion` first, which this version of inscomp does not have; give "
                f"a MOTION.csv (time, heave_m, surge_m, sway_m, yaw_deg), or take the "
                f"accelerometer as level with --accel-cols z=NAME (--input accel)")
        quantity = "displacement"
        if direction == "auto" and mo["mag_cols"]:
            direction = "true"       # a magnetometer's heading: north and east, as yaw_deg
        reference = "true" if direction == "true" else "vessel"
        try:
            results, skipped = _analyse(_pieces_imu(file, inp, direction, mo, quiet, notes),
                                        file, quantity, reference, span, opts)
        except _Redo:
            notes = []
            results, skipped = _analyse(_pieces_imu(file, inp, direction, mo, quiet, notes,
                                                    whole=True),
                                        file, quantity, reference, span, opts)
    else:
        raise ConfigError(f"Expected --input in {', '.join(INPUT_KINDS)}, got {kind!r}")
    if skipped:
        notes.append(f"{skipped} part(s) between gaps shorter than one window were skipped")
    if not results:
        raise InputError(f"{file}: expected a part without gaps at least one window long "
                         f"({opts.window_s:g} s), got none; give a shorter --window-s")
    res = concatenate(results)
    return res, notes + res.notes, quantity, said


def _history() -> str:
    """The command line of this run, for the netCDF file's history attribute."""
    import shlex

    from inscomp.report import html

    argv = getattr(html, "_COMMAND_LINE", None)
    return shlex.join(argv) if argv else "inscomp waves"


def _print_table(res, out_name) -> None:
    import numpy as np

    head = (f"{'start [s]':>12} {'Hm0 [m]':>8} {'Tp [s]':>7} {'Tm01 [s]':>8} {'Tm02 [s]':>8} "
            f"{'Hmax [m]':>8} {'H1/3 [m]':>8} {'Tz [s]':>7} {'f_low [Hz]':>10}")
    if res.directional:
        head += f" {'Dp [deg]':>8} {'Dm [deg]':>8} {'spread [deg]':>12}"
    head += f" {'qc':>3}"
    typer.echo(head)
    rows = range(res.n_windows)
    shown_rows = list(rows) if res.n_windows <= 12 else list(rows[:5]) + [None] + list(rows[-5:])
    for i in shown_rows:
        if i is None:
            typer.echo(f"{'...':>12}  ({res.n_windows - 10} more in {out_name})")
            continue
        line = (f"{res.start_s[i]:12.1f} {res.hm0_m[i]:8.3f} {res.tp_s[i]:7.2f} "
                f"{res.tm01_s[i]:8.2f} {res.tm02_s[i]:8.2f} {res.hmax_m[i]:8.3f} "
                f"{res.h13_m[i]:8.3f} {res.tz_s[i]:7.2f} {res.f_low_hz[i]:10.3f}")
        if res.directional:
            line += (f" {np.rad2deg(res.dp_rad[i]):8.0f} {np.rad2deg(res.dm_rad[i]):8.0f} "
                     f"{np.rad2deg(res.spread_rad[i]):12.0f}")
        line += f" {int(res.qc_flag[i]):3d}"
        typer.echo(line)


def _qc_warning(res) -> str | None:
    """The one-line warning about the windows flagged suspect (3) or fail (4), or None."""
    import numpy as np

    from inscomp.waves.quality import QC_FAIL, QC_SUSPECT

    bad = np.flatnonzero(np.isin(res.qc_flag, (QC_SUSPECT, QC_FAIL)))
    if bad.size == 0:
        return None
    n_fail = int(np.count_nonzero(res.qc_flag == QC_FAIL))
    i = int(bad[0])
    return (f"quality control flagged {bad.size} of {res.n_windows} window(s) ({n_fail} fail, "
            f"{bad.size - n_fail} suspect); the first starts at t = {res.start_s[i]:.1f} s "
            f"({'fail' if res.qc_flag[i] == QC_FAIL else 'suspect'}: "
            f"{', '.join(res.qc_tests[i])}): their numbers may be wrong, see qc_flag and "
            f"qc_tests (docs/waves.md, Quality control)")


# ---- waves -------------------------------------------------------------------------------
@writes(files=("out", "spectra"), folders=("report",), together=True)
@input_options
def waves(file: Path = typer.Argument(..., help="MOTION.csv, an accelerometer log (taken as "
                                                "level) or a raw 6-DOF IMU log."),
          window_s: float = typer.Option(1200.0, "--window-s",
                                         help="Sea-state window [s] (default 20 min)."),
          overlap: float = typer.Option(0.0, "--overlap",
                                        help="Overlap of consecutive windows, a fraction in "
                                             "[0, 1)."),
          band: str = typer.Option("0.03:0.8", "--band",
                                   help="F_LO:F_HI of the parameters [Hz] (default like "
                                        "Spotter's)."),
          welch_segment_s: float | None = typer.Option(
              None, "--welch-segment-s", help="Welch segment length [s] (default 200, at most "
                                              "the window)."),
          f_low_hz: float | None = typer.Option(
              None, "--f-low-hz", help="Fixed low-frequency cut-off [Hz] instead of the "
                                       "automatic one (where the noise floor meets the waves)."),
          segment: str | None = typer.Option(None, "--segment",
                                                help="START:END of the record analysed, in "
                                                     "seconds from its first sample."),
          input_kind: str = typer.Option("auto", "--input",
                                         help="What FILE is: auto (a heave_m column: a "
                                              "MOTION.csv; gyro columns and no --accel-cols: "
                                              "an IMU log; else accelerometers), motion, accel "
                                              "or imu."),
          direction: str = typer.Option("auto", "--direction",
                                        help="Directions: auto (degrees true with a "
                                             "MOTION.csv's yaw_deg or a 6-DOF log's "
                                             "--mag-cols, else relative to the vessel), true, "
                                             "vessel or none."),
          mode: str = typer.Option("delayed", "--mode",
                                   help="6-DOF logs: motion's mode, delayed (default: sea "
                                        "states are an offline product) or realtime."),
          attitude: str = typer.Option("vru", "--attitude",
                                       help="6-DOF logs: motion's attitude, vru, vqf or "
                                            "vqf-smoothed."),
          displacement: str = typer.Option("vru", "--displacement",
                                           help="6-DOF logs: motion's displacement, vru or fft."),
          lever_arm_m: str | None = typer.Option(None, "--lever-arm-m",
                                                    help="6-DOF logs: X,Y,Z [m] from the IMU to "
                                                         "the point measured, body FRD."),
          delay_s: float = typer.Option(240.0, "--delay-s",
                                        help="6-DOF logs: look-ahead of --mode delayed [s]."),
          imu_frame: str = typer.Option("frd", "--imu-frame",
                                        help="6-DOF logs: frd (z down) or flu (z up)."),
          mag_cols: str | None = typer.Option(None, "--mag-cols",
                                                 help="6-DOF logs: magnetometer columns "
                                                      "mx,my,mz: the heading from magnetic "
                                                      "north (--direction true)."),
          imu_cols: list[str] | None = typer.Option(None, "--imu-cols",
                                                       help="6-DOF logs: column mapping "
                                                            "NAME=COLUMN for time, ax .. gz."),
          gyro_unit: str | None = typer.Option(None, "--gyro-unit",
                                                  help="6-DOF logs: rad/s or deg/s."),
          out: Path | None = typer.Option(None, "--out", help="WAVES.csv: one row per window."),
          spectra: Path | None = typer.Option(None, "--spectra",
                                                 help="SPEC.nc: CF netCDF spectra that "
                                                      "wavespectra reads."),
          report: Path | None = typer.Option(None, "--report", help="Folder for an HTML report."),
          quiet: bool = Quiet, inp: dict = None):
    """Sea-state statistics per window: Hm0, Tp, Tm01, Tm02, Hmax, H1/3, Tz (and directions)."""
    import numpy as np

    from inscomp.waves import WaveOptions

    if input_kind not in INPUT_KINDS:
        raise ConfigError(f"Expected --input in {', '.join(INPUT_KINDS)}, got {input_kind!r}")
    if direction not in ("auto", "true", "vessel", "none"):
        raise ConfigError(f"Expected --direction auto, true, vessel or none, got {direction!r}")
    if spectra is not None and spectra.suffix.lower() != ".nc":
        raise ConfigError(f"Expected --spectra FILE.nc (netCDF), got {str(spectra)!r}")
    mo = {"mode": mode, "attitude": attitude, "displacement": displacement,
          "lever_arm_m": lever_arm_m, "delay_s": delay_s, "imu_frame": imu_frame,
          "mag_cols": mag_cols, "imu_cols": imu_cols, "gyro_unit": gyro_unit}
    opts = WaveOptions(window_s=window_s, overlap=overlap, band_hz=parse_band(band),
                       segment_s=welch_segment_s, f_low_hz=f_low_hz)
    span = _span(segment)
    steps = ["read", "waves"] + (["write"] if out or spectra else []) + \
        (["report"] if report else [])
    with stages(steps, quiet) as st:
        kind = _detect(file, input_kind, inp)
        st.next("waves")
        res, notes, quantity, said = _run(file, kind, inp, direction, span, opts, quiet, mo)
        if not quiet:
            for note in notes[said:]:    # the first ``said`` the reader has printed itself
                typer.echo(f"inscomp: note: {note}", err=True)
        if out or spectra:
            st.next("write")
        if out is not None:
            from inscomp.io import write_table

            write_table(out, res.columns())
        if spectra is not None:
            from inscomp.waves import write_spectra

            write_spectra(spectra, res, attrs={"source_file": str(file),
                                               "history": _history()})
        if report is not None:
            st.next("report")
            from inscomp.report.waves import waves_report

            waves_report(report, res, source=str(file), input_kind=kind, notes=notes)
    _print_table(res, out or "--out WAVES.csv")
    if not quiet:
        warning = _qc_warning(res)
        if warning:
            typer.echo(f"inscomp: warning: {warning}", err=True)
        what = {"motion": "heave of a motion table", "accel": "vertical acceleration / omega^4 "
                "(accelerometer taken as level)",
                "imu": f"heave of inscomp motion ({mode})"}[kind]
        dirs = ""
        if res.directional:
            dirs = ("; directions coming from, degrees true" if res.direction_reference == "true"
                    else "; directions coming from, degrees clockwise from the bow")
        typer.echo(f"{res.n_windows} window(s) of {opts.window_s:g} s from the {what}; Welch "
                   f"{opts.segment_s:g} s Hann segments, 75 % overlap; band "
                   f"{opts.band_hz[0]:g}-{opts.band_hz[1]:g} Hz, cut-off f_low per window "
                   f"(median {np.median(res.f_low_hz):.3f} Hz){dirs}", err=True)
        written = [str(p) for p in (out, spectra) if p is not None] + \
            ([f"{report}/index.html"] if report else [])
        if written:
            typer.echo(f"wrote {', '.join(written)}", err=True)


def register(app: typer.Typer) -> None:
    """Add the sea-state command to ``app``."""
    app.command()(waves)
