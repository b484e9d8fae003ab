"""IMU tables: accelerometer (and gyro) columns of a CSV or Parquet table to an ImuRecord.

:func:`read_imu` takes a column mapping and the units of the file, converts to SI at the
edge, keeps the time column as the file gave it (so that outputs can carry it back, see
:mod:`inscomp.io.table`) and checks what it reads: missing columns, text where numbers
belong, ragged lines and empty files raise :class:`~inscomp.errors.InputError` naming the
file, the column and the line. Policies on the time base (gaps, jitter, order, duplicates),
saturation and the unit and frame sanity checks are applied afterwards by
:func:`inscomp.validate.validate_record`; :func:`inscomp.validate.load_imu` does both steps.

Columns
    ``accel_cols`` maps body axes to columns (:func:`parse_accel_cols`), ``gyro_cols`` names
    the three rate columns (:func:`parse_gyro_cols`); a name written ``-NAME`` reads column
    NAME negated (:func:`signed_column`), e.g. ``z=-az`` for a z-up sensor.
Units at the edge
    time in ``s``, ``ms``, ``us`` (``µs``), ``ns`` or ``iso`` (ISO 8601 date-times such as
    ``2025-08-28T10:00:00.123Z``; a time column of ISO text is recognised whatever
    ``time_unit`` says); accelerations in ``m/s2``, ``g``, ``mg`` or raw ``counts`` (with a
    sensor profile, see :mod:`inscomp.sensors.adc`); angular rates in ``rad/s``, ``deg/s``,
    ``mdeg/s`` or ``counts``. The unit tables are :mod:`inscomp.units`.
"""

from __future__ import annotations

import csv
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from inscomp.errors import ConfigError, InputError, shown
from inscomp.io._files import reading
from inscomp.io.chunked import ChunkedTable, WholeFileNeeded, chunk_seconds, iso_first
from inscomp.io.table import (
    _WHAT,
    BAD_LINE_POLICIES,
    listed_columns,
    parse_time_and_note,
    read_table_contents,
    table_columns,
)
from inscomp.records import AXES, ImuFileRecord, ImuRecord
from inscomp.units import ACCEL_UNITS, GYRO_UNITS, RAW_UNIT, TIME_FORMATS, TIME_UNITS

__all__ = ["read_imu", "imu_columns", "parse_accel_cols", "parse_gyro_cols", "signed_column",
           "require_profile", "ImuChunk", "ImuChunks"]


def signed_column(name: str, available: Sequence[str]) -> tuple[str, float]:
    """The column a name stands for, and its sign: ``"-az"`` is column ``az`` negated.

    Parameters
    ----------
    name : str
        A column name as the user wrote it, ``NAME`` or ``-NAME``.
    available : sequence of str
        The file's columns.

    Returns
    -------
    column : str
        ``NAME`` for ``-NAME`` when the file has a column NAME and none literally called
        ``-NAME``; else ``name`` unchanged (which may not be a column at all).
    sign : float
        -1.0 for a negated column, else 1.0.
    """
    if name in available or not name.startswith("-") or name[1:] not in available:
        return name, 1.0
    return name[1:], -1.0


def require_profile(profile):
    """The sensor profile that raw counts are converted through.

    Parameters
    ----------
    profile : str or Path or SensorProfile or None
        A built-in name, a TOML file or a profile (:func:`inscomp.sensors.profiles.load_profile`).

    Returns
    -------
    SensorProfile

    Raises
    ------
    ConfigError
        ``profile`` is None, or cannot be loaded.
    """
    from inscomp.sensors.profiles import load_profile

    if profile is None:
        raise ConfigError("expected a sensor profile (profile=, CLI --profile) to convert raw "
                          "counts: a built-in name such as cxl10lp3 or a TOML file")
    return load_profile(profile)


def read_imu(path, *, time_col: str = "time", accel_cols=None, accel_unit: str = "m/s2",
             time_unit: str = "s", gyro_cols: Sequence[str] | None = None,
             gyro_unit: str = "rad/s", names: Sequence[str] | None = None,
             header: str | bool = "auto", delimiter: str | None = None,
             on_bad_line: str = "error", profile=None,
             time_offset_s: float = 0.0, keep_time_raw: bool | str = True) -> ImuRecord:
    """Read an accelerometer (optionally gyro) table into an :class:`ImuRecord`.

    Parameters
    ----------
    path : str or Path
        CSV (``.csv``, ``.txt``, ``.tsv``, any delimiter, optionally ``.gz``) or Parquet file.
    time_col : str
        Name of the time column (``colN`` for field N of a file without a header).
    accel_cols : sequence of str or str, optional
        See :func:`parse_accel_cols`. A name written ``-NAME`` reads column NAME negated
        (e.g. ``z=-az`` for a z-up sensor), unless a column is literally called ``-NAME``.
    accel_unit : {"m/s2", "g", "mg", "counts"}
        Unit of the acceleration columns (converted to m/s^2 with standard gravity G0; raw
        ``counts`` through ``profile``).
    time_unit : {"s", "ms", "us", "µs", "ns", "iso"}
        Unit of the time column (converted to s); ISO date-times and Parquet timestamps are
        recognised anyway.
    gyro_cols : sequence of 3 str, optional
        Angular-rate columns in x, y, z order (``-NAME`` negates).
    gyro_unit : {"rad/s", "deg/s", "mdeg/s", "counts"}
        Unit of the angular-rate columns.
    names : sequence of str, optional
        Column names of a file without a header (default ``col1 .. colN``).
    header : {"auto", True, False}
        Whether the first row is a header.
    delimiter : str, optional
        Force the delimiter.
    on_bad_line : {"error", "skip"}
        Lines with a wrong number of fields (see :func:`read_table`).
    profile : str or Path or SensorProfile, optional
        Sensor profile (:func:`inscomp.sensors.profiles.load_profile`): needed for ``counts``;
        kept on the record so that validation checks saturation against its full scale.
    time_offset_s : float
        Added to the time [s] (e.g. 18.0 to move UTC date-times onto GPS time).
    keep_time_raw : bool or "arrow"
        Keep the time column as the file wrote it (``time_raw``). A caller that writes no
        time of its own passes False: a text column is then never turned into Python
        strings (the columnar reader's record has ``time_raw=None``). ``"arrow"``: where the
        columnar reader reads the file, ``time_raw`` is the Arrow array it read (text stays
        Arrow text, no Python strings), for a caller that writes it back unchanged with
        :func:`~inscomp.io.write_table`; else as with True.

    Returns
    -------
    ImuFileRecord
        An :class:`ImuRecord` with ``time_raw`` holding the time column for outputs (see
        the module docstring), and the units, notes and profile of the reading.

    Raises
    ------
    InputError
        On a bad file, unknown unit, missing column or non-numeric value, naming the file.
        Time-base and finiteness checks are :func:`inscomp.validate.validate_record`'s.
    ConfigError
        ``counts`` without a usable profile.
    """
    prof, time_offset_s = _check_read_args(accel_unit=accel_unit, time_unit=time_unit,
                                           gyro_cols=gyro_cols, gyro_unit=gyro_unit,
                                           on_bad_line=on_bad_line, profile=profile,
                                           time_offset_s=time_offset_s)
    kw = dict(time_col=time_col, accel_cols=accel_cols, accel_unit=accel_unit,
              time_unit=time_unit, gyro_cols=gyro_cols, gyro_unit=gyro_unit, names=names,
              header=header, delimiter=delimiter, on_bad_line=on_bad_line,
              time_offset_s=time_offset_s)
    with reading(path, _WHAT):
        try:
            return ImuChunks(path, profile=prof, **kw).record(time_raw=keep_time_raw)
        except WholeFileNeeded:
            return _read_imu(Path(path), source=str(path), prof=prof, **kw)


def _columns_wanted(source, *, time_col, accel_cols, gyro_cols, names, header, delimiter):
    """The column mapping of an IMU table, checked: (accel mapping axis -> column, signs
    axis -> +/-1, gyro [(column, sign)] or None, gyro_cols as given, the columns to read)."""
    available = table_columns(source, names=names, header=header, delimiter=delimiter)
    if time_col not in available:
        # the option that names it: --time-col, or navigate's and motion's --imu-cols
        raise InputError(f"expected time column {shown(time_col)} (--time-col NAME; navigate, "
                         f"motion: --imu-cols time=NAME), got columns "
                         f"{listed_columns(available)}", column=time_col)
    mapping = parse_accel_cols(accel_cols, available, time_col=time_col)
    signs = {}
    for axis, name in list(mapping.items()):
        col, sign = signed_column(name, available)
        if col not in available:
            raise InputError(f"expected acceleration column {shown(name)} for axis {axis}, got "
                             f"columns {listed_columns(available)}", column=name)
        mapping[axis], signs[axis] = col, sign
    wanted = [time_col, *mapping.values()]
    gyro = None
    if gyro_cols is not None:
        gyro_cols = parse_gyro_cols(gyro_cols, available, time_col=time_col,
                                    accel_cols=list(mapping.values()))
        gyro = [signed_column(c, available) for c in gyro_cols]
        wanted += [c for c, _ in gyro]
    seen = []
    wanted = [c for c in wanted if not (c in seen or seen.append(c))]
    return mapping, signs, gyro, gyro_cols, wanted


def _read_imu(path: Path, *, source, time_col, accel_cols, accel_unit, time_unit, gyro_cols,
              gyro_unit, names, header, delimiter, on_bad_line, prof, time_offset_s):
    """The whole-file reader (pandas), for what :class:`ImuChunks` leaves to it."""
    mapping, signs, gyro, gyro_cols, wanted = _columns_wanted(
        source, time_col=time_col, accel_cols=accel_cols, gyro_cols=gyro_cols, names=names,
        header=header, delimiter=delimiter)
    tab = read_table_contents(source, columns=wanted, text_columns=[time_col], names=names,
                              header=header, delimiter=delimiter, on_bad_line=on_bad_line)
    df = tab.df
    first, lines = tab.first_line, tab.lines
    if len(df) < 2:
        raise InputError(f"expected at least 2 data rows, got {len(df)}", column=time_col)
    time_raw = df[time_col].to_numpy()
    if time_col in tab.seconds:
        time, note = tab.seconds[time_col], tab.notes.get(time_col)
    else:
        time, note = parse_time_and_note(time_raw, time_unit, column=time_col,
                                         first_line=first, lines=lines)
    if time_offset_s:
        time = time + float(time_offset_s)
    axes = tuple(mapping)
    f_b = np.empty((len(df), len(mapping)))
    for j, name in enumerate(mapping.values()):
        f_b[:, j] = df[name].to_numpy(np.float64)
    if accel_unit == RAW_UNIT:
        from inscomp.sensors.adc import counts_to_si

        f_b = counts_to_si(f_b, prof.accel, axes=axes)
    elif ACCEL_UNITS[accel_unit] != 1.0:
        f_b *= ACCEL_UNITS[accel_unit]
    for j, axis in enumerate(axes):
        if signs[axis] < 0:
            f_b[:, j] = -f_b[:, j]
    omega = None
    if gyro is not None:
        omega = np.stack([df[c].to_numpy(np.float64) for c, _ in gyro], axis=1)
        if gyro_unit == RAW_UNIT:
            from inscomp.sensors.adc import counts_to_si

            omega = counts_to_si(omega, prof.require_gyro(), axes=AXES)
        else:
            omega *= GYRO_UNITS[gyro_unit]
        omega *= np.array([s for _, s in gyro])
    notes = [note] if note else []
    skipped = tab.skipped
    if skipped is not None and skipped.size:
        listed = ", ".join(map(str, skipped[:5])) + (", ..." if skipped.size > 5 else "")
        notes.append(f"skipped {skipped.size} line(s) of {path.name} without "
                     f"{tab.n_fields} fields (lines {listed})")
    warns = []
    last = (int(lines[-1]) if lines is not None else first + len(df) - 1) if first else None
    last_skipped = skipped is not None and skipped.size and last is not None and \
        int(skipped.max()) > last
    if tab.ends_with_newline is False and not last_skipped:
        warns.append(f"{path.name} does not end with a line end: its last line"
                     f"{f' (line {last})' if last else ''} may be truncated")
    return ImuFileRecord(time=time, f_b=f_b, axes=axes, omega_ib_b=omega,
                         columns=tuple(("-" if signs[a] < 0 else "") + c
                                       for a, c in mapping.items()),
                         row_offset=0 if lines is not None else first, time_raw=time_raw,
                         source=source, accel_unit=accel_unit,
                         gyro_unit=gyro_unit if gyro is not None else None,
                         time_unit=time_unit, time_col=time_col,
                         gyro_columns=tuple(gyro_cols) if gyro is not None else (),
                         read_notes=tuple(notes), read_warnings=tuple(warns), lines=lines,
                         profile=prof)


@dataclass
class ImuChunk:
    """Samples ``start .. start + n`` of an IMU table, as :class:`ImuChunks` reads them.

    Attributes
    ----------
    start : int
        Index of the first sample in the table.
    time : (n,) ndarray of float64
        [s] (``time_offset_s`` added).
    f_b : (n, k) ndarray of float64
        Specific force [m/s^2].
    omega_ib_b : (n, 3) ndarray of float64 or None
        Angular rate [rad/s].
    time_raw : pyarrow.Array
        The time column as the file holds it (see :class:`inscomp.io.chunked.TableChunk`).
    line0 : int
        File line of sample 0 (0: Parquet, samples are reported by index).
    lines : (n,) ndarray of int or None
        File line of each sample where dropped lines interrupt the rows.
    position : int
        Bytes of the file read so far, for progress.
    """

    start: int
    time: np.ndarray
    f_b: np.ndarray
    omega_ib_b: np.ndarray | None
    time_raw: object
    line0: int = 0
    lines: np.ndarray | None = None
    position: int = 0

    @property
    def n(self) -> int:
        """Samples in the chunk."""
        return self.time.shape[0]

    def line_numbers(self) -> np.ndarray | None:
        """File line of each sample (None for Parquet)."""
        if self.lines is not None:
            return self.lines
        if not self.line0:
            return None
        return self.line0 + np.arange(self.n, dtype=np.int64)

    def where(self, j: int) -> str:
        """Describe sample ``j`` of the chunk for a message, as
        :meth:`inscomp.records.ImuFileRecord.where` describes it in the whole record: its
        file line (or its index in the table) and its time."""
        if self.lines is not None:
            place = f"line {int(self.lines[j])}"
        else:
            place = f"line {self.line0 + j}" if self.line0 else f"index {self.start + j}"
        return f"{place} (t = {self.time[j]:.6g} s)"


class ImuChunks:
    """An IMU table read chunk by chunk: :func:`read_imu` in memory bounded by the chunk.

    Takes the arguments of :func:`read_imu` and checks them, and the column mapping, as it
    does; iterating gives :class:`ImuChunk` objects, in SI, whose concatenation is the
    record :func:`read_imu` returns (:meth:`record` builds it). Each iteration reads the file
    again. The attributes that :class:`~inscomp.records.ImuFileRecord` carries (units,
    columns, profile) are set on opening; ``n``, ``read_notes`` and ``read_warnings`` once
    a pass has read the whole file.

    Parameters
    ----------
    path, time_col, accel_cols, accel_unit, time_unit, gyro_cols, gyro_unit, names, header,
    delimiter, on_bad_line, profile, time_offset_s
        As for :func:`read_imu`.
    block_bytes, batch_rows : int, optional
        Chunk sizes (see :class:`inscomp.io.chunked.ChunkedTable`).

    Raises
    ------
    WholeFileNeeded
        For a file the chunked reader leaves to the whole-file reader
        (:mod:`inscomp.io.chunked`): opening or iterating.
    InputError, ConfigError
        As :func:`read_imu`.
    """

    def __init__(self, path, *, time_col: str = "time", accel_cols=None,
                 accel_unit: str = "m/s2", time_unit: str = "s",
                 gyro_cols: Sequence[str] | None = None, gyro_unit: str = "rad/s",
                 names: Sequence[str] | None = None, header: str | bool = "auto",
                 delimiter: str | None = None, on_bad_line: str = "error", profile=None,
                 time_offset_s: float = 0.0, block_bytes: int | None = None,
                 batch_rows: int | None = None):
        prof, time_offset_s = _check_read_args(accel_unit=accel_unit, time_unit=time_unit,
                                               gyro_cols=gyro_cols, gyro_unit=gyro_unit,
                                               on_bad_line=on_bad_line, profile=profile,
                                               time_offset_s=time_offset_s)
        self.path = Path(path)
        self.source = str(path)
        self.time_col = time_col
        self.time_unit = time_unit
        self.accel_unit = accel_unit
        self.profile = prof
        self.time_offset_s = time_offset_s
        with reading(path, _WHAT):
            mapping, signs, gyro, gyro_cols, wanted = _columns_wanted(
                self.source, time_col=time_col, accel_cols=accel_cols, gyro_cols=gyro_cols,
                names=names, header=header, delimiter=delimiter)
            self.table = ChunkedTable(path, columns=wanted, text_columns=[time_col],
                                      names=names, header=header, delimiter=delimiter,
                                      on_bad_line=on_bad_line, block_bytes=block_bytes,
                                      batch_rows=batch_rows)
        self._mapping, self._signs, self._gyro = mapping, signs, gyro
        self.axes = tuple(mapping)
        self.columns = tuple(("-" if signs[a] < 0 else "") + c for a, c in mapping.items())
        self.gyro_unit = gyro_unit if gyro is not None else None
        self.gyro_columns = tuple(gyro_cols) if gyro is not None else ()
        self.first_line = self.table.first_line
        self.size = self.table.size
        self.n_rows = self.table.n_rows
        self.n = None
        self.read_notes: tuple = ()
        self.read_warnings: tuple = ()

    def _convert(self, tc, iso) -> ImuChunk:
        raw = tc.raw[self.time_col]
        if self.time_col in tc.seconds:
            time = tc.seconds[self.time_col]
        else:
            time = chunk_seconds(raw, self.time_unit, iso=iso)
        if self.time_offset_s:
            time = time + self.time_offset_s
        m = len(raw)
        f_b = np.empty((m, len(self._mapping)))
        for j, name in enumerate(self._mapping.values()):
            f_b[:, j] = tc.numbers[name]
        if self.accel_unit == RAW_UNIT:
            from inscomp.sensors.adc import counts_to_si

            f_b = counts_to_si(f_b, self.profile.accel, axes=self.axes)
        elif ACCEL_UNITS[self.accel_unit] != 1.0:
            f_b *= ACCEL_UNITS[self.accel_unit]
        for j, axis in enumerate(self.axes):
            if self._signs[axis] < 0:
                f_b[:, j] = -f_b[:, j]
        omega = None
        if self._gyro is not None:
            omega = np.stack([tc.numbers[c] for c, _ in self._gyro], axis=1)
            if self.gyro_unit == RAW_UNIT:
                from inscomp.sensors.adc import counts_to_si

                omega = counts_to_si(omega, self.profile.require_gyro(), axes=AXES)
            else:
                omega *= GYRO_UNITS[self.gyro_unit]
            omega *= np.array([s for _, s in self._gyro])
        return ImuChunk(start=tc.start, time=time, f_b=f_b, omega_ib_b=omega, time_raw=raw,
                        line0=tc.line0, lines=tc.lines, position=tc.position)

    def __iter__(self):
        with reading(self.source, _WHAT):
            yield from self._chunks()

    def _chunks(self):
        iso = None
        n = 0
        first_raw = last_raw = None
        last_line = None
        for tc in self.table:
            raw = tc.raw[self.time_col]
            if iso is None:
                iso = self.time_col not in tc.seconds and iso_first(raw, self.time_unit)
                first_raw = raw[0].as_py() if len(raw) else None
            chunk = self._convert(tc, iso)
            if chunk.n:
                last_raw = raw[len(raw) - 1].as_py()
                ln = chunk.line_numbers()
                last_line = int(ln[-1]) if ln is not None else None
            n += chunk.n
            yield chunk
        self.n = n
        if n == 0:
            raise InputError("expected data rows after the header, got none")
        if n < 2:
            raise InputError(f"expected at least 2 data rows, got {n}", column=self.time_col)
        self._finish(iso, first_raw, last_raw, last_line)

    def _finish(self, iso, first_raw, last_raw, last_line) -> None:
        """The reader's notes and warnings, as :func:`read_imu` words them."""
        from inscomp.io.table import _ZONE_RE

        notes = []
        name = shown(self.time_col)
        if self.time_col in self.table.notes:
            notes.append(self.table.notes[self.time_col])
        elif iso:
            zoned = all(_ZONE_RE.search(str(v)[10:]) for v in (first_raw, last_raw))
            if not zoned:
                notes.append(f"column {name} holds date-times without a time zone: taken as "
                             f"UTC (write them with an offset such as +02:00 or Z to say "
                             f"otherwise)")
        skipped = self.table.skipped
        if skipped.size:
            listed = ", ".join(map(str, skipped[:5])) + (", ..." if skipped.size > 5 else "")
            notes.append(f"skipped {skipped.size} line(s) of {self.path.name} without "
                         f"{self.table.n_fields} fields (lines {listed})")
        warns = []
        last_skipped = bool(skipped.size) and last_line is not None and \
            int(skipped.max()) > last_line
        if self.table.ends_with_newline is False and not last_skipped:
            warns.append(f"{self.path.name} does not end with a line end: its last line"
                         f"{f' (line {last_line})' if last_line else ''} may be truncated")
        self.read_notes = tuple(notes)
        self.read_warnings = tuple(warns)

    def meta(self) -> dict:
        """The reader's side of an :class:`~inscomp.records.ImuFileRecord` (after a pass)."""
        return dict(axes=self.axes, columns=self.columns, source=self.source,
                    accel_unit=self.accel_unit, gyro_unit=self.gyro_unit,
                    time_unit=self.time_unit, time_col=self.time_col,
                    gyro_columns=self.gyro_columns, read_notes=self.read_notes,
                    read_warnings=self.read_warnings, profile=self.profile)

    def record(self, *, time_raw: bool | str = True) -> ImuFileRecord:
        """All the samples as the :class:`~inscomp.records.ImuFileRecord` that
        :func:`read_imu` returns (``time_raw=False``: without the time as written;
        ``"arrow"``: the time as written as the Arrow array read, not converted)."""
        import pyarrow as pa

        chunks = list(self)
        time = np.concatenate([c.time for c in chunks])
        f_b = np.concatenate([c.f_b for c in chunks])
        omega = None if self._gyro is None else np.concatenate([c.omega_ib_b for c in chunks])
        raw = pa.chunked_array([c.time_raw for c in chunks]) if time_raw else None
        first = self.first_line
        lines = None
        if self.table.skipped.size and first:
            lines = np.concatenate([c.line_numbers() for c in chunks])
            first = int(lines[0])
            if lines[-1] - lines[0] == lines.size - 1:
                lines = None
        return ImuFileRecord(time=time, f_b=f_b, omega_ib_b=omega,
                             row_offset=0 if lines is not None else first,
                             time_raw=None if raw is None else
                             raw.combine_chunks() if time_raw == "arrow" else _raw_numpy(raw),
                             lines=lines,
                             **self.meta())


def _raw_numpy(raw) -> np.ndarray:
    """A time column read by :class:`ImuChunks` in the types of :func:`read_imu`'s
    ``time_raw``: text as ``str`` objects, naive timestamps as ``datetime64`` of their unit,
    numbers as numbers."""
    import pyarrow as pa

    t = raw.type
    if pa.types.is_timestamp(t):
        return np.asarray(raw.cast(pa.int64()).to_numpy()).view(f"datetime64[{t.unit}]")
    if pa.types.is_string(t) or pa.types.is_large_string(t):
        return np.asarray(raw.to_numpy(), dtype=object)
    return np.asarray(raw.to_numpy())


def _check_read_args(*, accel_unit, time_unit, gyro_cols, gyro_unit, on_bad_line, profile,
                     time_offset_s):
    """The checks of :func:`read_imu` on its arguments: (profile or None, time_offset_s)."""
    if accel_unit not in ACCEL_UNITS and accel_unit != RAW_UNIT:
        raise InputError(f"expected accel_unit in {sorted(ACCEL_UNITS) + [RAW_UNIT]}, got "
                         f"{shown(accel_unit)}")
    if time_unit not in TIME_UNITS and time_unit not in TIME_FORMATS:
        raise InputError(f"expected time_unit in {sorted(TIME_UNITS) + list(TIME_FORMATS)}, "
                         f"got {shown(time_unit)}")
    if gyro_unit not in GYRO_UNITS and gyro_unit != RAW_UNIT:
        raise InputError(f"expected gyro_unit in {sorted(GYRO_UNITS) + [RAW_UNIT]}, got "
                         f"{shown(gyro_unit)}")
    if on_bad_line not in BAD_LINE_POLICIES:
        raise InputError(f"Expected on_bad_line in {BAD_LINE_POLICIES}, got {shown(on_bad_line)}")
    try:
        time_offset_s = float(time_offset_s)
    except (TypeError, ValueError):
        raise InputError(f"expected a finite time_offset_s [s], got {shown(time_offset_s)}") \
            from None
    if not np.isfinite(time_offset_s):
        raise InputError(f"expected a finite time_offset_s [s], got {shown(time_offset_s)}")
    prof = None
    if profile is not None or accel_unit == RAW_UNIT or \
            (gyro_cols is not None and gyro_unit == RAW_UNIT):
        prof = require_profile(profile)
    return prof, time_offset_s


def imu_columns(record: ImuRecord, *, raw_time: bool = True) -> dict:
    """The columns of a record in inscomp's canonical layout, for :func:`write_table`.

    Parameters
    ----------
    record : ImuRecord
        The samples.
    raw_time : bool
        Write the file's own time column (``time_raw``) when the record has it, else the
        time in seconds.

    Returns
    -------
    dict
        ``time`` [s or the source's representation], ``ax ay az`` [m/s^2] for the record's
        axes, and ``gx gy gz`` [rad/s] when it has angular rates.
    """
    cols = {"time": record.time_raw if (raw_time and record.time_raw is not None)
            else record.time}
    for j, a in enumerate(record.axes):
        cols[f"a{a}"] = record.f_b[:, j]
    if record.omega_ib_b is not None:
        for j, a in enumerate(AXES):
            cols[f"g{a}"] = record.omega_ib_b[:, j]
    return cols


def _base(name: str, available: Sequence[str]) -> str:
    return signed_column(name, available)[0]


def _known(item: str, available: Sequence[str]) -> bool:
    """An item that names a column: ``NAME``, ``-NAME`` or ``AXIS=NAME`` / ``AXIS=-NAME``."""
    if _base(item, available) in available:
        return True
    if "=" in item:
        return _base(item.split("=", 1)[1].strip(), available) in available
    return False


def _spec_items(spec, available: Sequence[str]) -> list[str]:
    """The items of a column option: comma separated, quotes understood (``"ACC, x"``), and
    a name holding commas recognised when the file has such a column."""
    parts = [spec] if isinstance(spec, str) else [str(s) for s in spec]
    items: list[str] = []
    for part in parts:
        if part.strip() and _known(part.strip(), available):
            items.append(part.strip())
            continue
        if '"' in part:
            try:
                items.extend(f.strip() for f in next(csv.reader([part], skipinitialspace=True)))
                continue
            except (csv.Error, StopIteration):
                pass
        pieces = part.split(",")
        i = 0
        while i < len(pieces):
            j, item = i + 1, pieces[i].strip()
            for k in range(len(pieces), i + 1, -1):  # the longest run naming a column
                cand = ",".join(pieces[i:k]).strip()
                if _known(cand, available):
                    j, item = k, cand
                    break
            items.append(item)
            i = j
    return items


def _spec_text(spec) -> str:
    return spec if isinstance(spec, str) else ",".join(str(s) for s in spec)


def parse_accel_cols(spec: Sequence[str] | str | None, available: Sequence[str], *,
                     time_col: str | None = None) -> dict[str, str]:
    """Map body axes to column names.

    Parameters
    ----------
    spec : sequence of str or str, optional
        1 to 3 column names mapped to x, y, z in order, or items ``AXIS=NAME`` (``z=acc_up``).
        A single string may hold them comma separated (a name that holds a comma is
        recognised, or can be quoted: ``'"ACC, heave",ay'``). ``None``: whichever of
        ``ax, ay, az`` are present. :func:`read_imu` reads a name written ``-NAME`` as
        column NAME negated.
    available : sequence of str
        The file's columns.
    time_col : str, optional
        The time column, which cannot be an acceleration column.

    Returns
    -------
    dict
        ``{axis: column}`` in x, y, z order.

    Raises
    ------
    InputError
        Quoting the option's text: more than 3 or no names, an empty name, an axis given
        twice, one column for two axes, the time column as an acceleration.
    """
    available = list(available)
    if spec is None:
        found = {a: f"a{a}" for a in AXES if f"a{a}" in available and f"a{a}" != time_col}
        if not found:
            raise InputError(f"expected acceleration columns ax, ay and/or az (or --accel-cols), "
                             f"got columns {listed_columns(available)}", column="ax")
        return found
    what = f"--accel-cols {shown(_spec_text(spec))}"
    items = _spec_items(spec, available)
    if not 1 <= len(items) <= 3:
        raise InputError(f"{what}: expected 1 to 3 acceleration columns (for x, y, z), comma "
                         f"separated, got {len(items)}")
    keyed = ["=" in s and s not in available for s in items]
    if any(keyed) and not all(keyed):
        raise InputError(f"{what}: expected all items as AXIS=NAME (x=ax,z=-az) or none")
    mapping: dict[str, str] = {}
    for pos, (item, key) in enumerate(zip(items, keyed, strict=True)):
        if key:
            axis, name = (s.strip() for s in item.split("=", 1))
            if axis not in AXES:
                raise InputError(f"{what}: expected an axis x, y or z before '=', got "
                                 f"{shown(item)}")
        else:
            axis, name = AXES[pos], item
        if not name:
            raise InputError(f"{what}: item {pos + 1} is empty; expected a column name for "
                             f"axis {axis}")
        if axis in mapping:
            raise InputError(f"{what}: axis {axis} mapped twice; expected each of x, y, z at "
                             f"most once")
        mapping[axis] = name
    owner: dict[str, str] = {}
    for axis, name in mapping.items():
        base = _base(name, available)
        if time_col is not None and base == time_col:
            raise InputError(f"{what}: column {shown(base)} is the time column; expected an "
                             f"acceleration column for axis {axis}", column=base)
        if base in owner:
            raise InputError(f"{what}: column {shown(base)} is given for axes {owner[base]} and "
                             f"{axis}; expected a different column for each axis", column=base)
        owner[base] = axis
    return {a: mapping[a] for a in AXES if a in mapping}


def parse_gyro_cols(spec: Sequence[str] | str, available: Sequence[str], *,
                    time_col: str | None = None, accel_cols: Sequence[str] = ()) -> list[str]:
    """The three angular-rate columns, checked like the acceleration columns.

    Parameters
    ----------
    spec : sequence of str or str
        3 column names in x, y, z order (comma separated in one string, quotes understood
        as in :func:`parse_accel_cols`); ``-NAME`` negates (see :func:`signed_column`).
    available : sequence of str
        The file's columns.
    time_col : str, optional
        The time column, which cannot be a gyro column.
    accel_cols : sequence of str
        The acceleration columns (without sign), which cannot be gyro columns.

    Returns
    -------
    list of 3 str
        The names as given (``-NAME`` kept), in x, y, z order.

    Raises
    ------
    InputError
        Quoting the option's text: not 3 names, an empty name, a column that is missing,
        the time column, an acceleration column, or one column for two axes.
    """
    accel = list(accel_cols)
    what = f"--gyro-cols {shown(_spec_text(spec))}"
    items = _spec_items(spec, available)
    if len(items) != 3:
        raise InputError(f"{what}: expected 3 gyro columns (for x, y, z), comma separated, got "
                         f"{len(items)}")
    owner = {}
    for axis, name in zip(AXES, items, strict=True):
        if not name:
            raise InputError(f"{what}: the name for axis {axis} is empty; expected a column name")
        col, _ = signed_column(name, available)
        if col not in available:
            raise InputError(f"{what}: expected gyro column {shown(name)} for axis {axis}, got "
                             f"columns {listed_columns(available)}", column=name)
        if col == time_col:
            raise InputError(f"{what}: column {shown(col)} is the time column; expected a gyro "
                             f"column for axis {axis}", column=col)
        if col in accel:
            raise InputError(f"{what}: column {shown(col)} is an acceleration column; expected "
                             f"a gyro column for axis {axis}", column=col)
        if col in owner:
            raise InputError(f"{what}: column {shown(col)} is given for axes {owner[col]} and "
                             f"{axis}; expected a different column for each axis", column=col)
        owner[col] = axis
    return items
