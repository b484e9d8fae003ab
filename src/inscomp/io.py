"""Reading IMU tables and writing results.

Readers take a column mapping and the units of the file, convert to SI at the edge, keep the
time column exactly as the file gave it (so outputs can carry it back unchanged) and check
what they read: missing columns, text where numbers belong, ragged lines and empty files raise
:class:`~inscomp.errors.InputError` naming the column and the line. Policies on the time base
(gaps, jitter) are applied afterwards by :func:`inscomp.validate.validate_record`.

Writers never leave a half-written file: they write to a temporary name in the same folder
and rename it into place when complete.
"""

from __future__ import annotations

import gzip
import io as _io
import os
import re
from collections.abc import Mapping, Sequence
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from .errors import InputError
from .record import AXES, ImuRecord

__all__ = [
    "G0", "ACCEL_UNITS", "TIME_UNITS", "GYRO_UNITS", "read_table", "read_imu", "write_table",
    "atomic_path", "parse_accel_cols",
]

#: Standard gravity [m/s^2] (CGPM 1901), used to convert accelerations given in g.
G0 = 9.80665
#: Accepted acceleration units and their factor to m/s^2.
ACCEL_UNITS = {"m/s2": 1.0, "m/s^2": 1.0, "g": G0, "mg": G0 * 1e-3}
#: Accepted time units and their factor to s.
TIME_UNITS = {"s": 1.0, "ms": 1e-3, "us": 1e-6, "ns": 1e-9}
#: Accepted angular-rate units and their factor to rad/s.
GYRO_UNITS = {"rad/s": 1.0, "deg/s": np.pi / 180.0}

_PARQUET = (".parquet", ".pq")


def _suffixes(path: Path) -> str:
    name = path.name.lower()
    return name[:-3] if name.endswith(".gz") else name


def _open_text(path: Path):
    if path.name.lower().endswith(".gz"):
        return gzip.open(path, "rt", encoding="utf-8", errors="replace", newline="")
    return open(path, "r", encoding="utf-8", errors="replace", newline="")


def _sniff_delimiter(header: str) -> str:
    for d in (",", ";", "\t", "|"):
        if d in header:
            return d
    return r"\s+"


def _read_header(path: Path) -> tuple[list[str], str, int]:
    """Column names, delimiter and line number of the header of a text table.

    Lines starting with ``#`` before the header are comments.
    """
    try:
        with _open_text(path) as fh:
            lineno = 0
            for line in fh:
                lineno += 1
                text = line.strip()
                if text and not text.startswith("#"):
                    sep = _sniff_delimiter(text)
                    names = [c.strip().strip('"') for c in re.split(sep, text)]
                    return names, sep, lineno
    except (OSError, EOFError, gzip.BadGzipFile) as exc:
        raise InputError(f"{path}: cannot read the file: {exc}") from None
    raise InputError(f"{path}: expected a header line and data rows, got an empty file")


def read_table(path, *, columns: Sequence[str] | None = None, text_columns: Sequence[str] = ()):
    """Read a CSV (plain or .gz, delimiter detected) or Parquet table.

    Parameters
    ----------
    path : str or Path
        The file.
    columns : sequence of str, optional
        Columns to read (all when omitted). Missing ones raise.
    text_columns : sequence of str
        Columns to keep as the file's text, unconverted (e.g. a time column to be written
        back unchanged).

    Returns
    -------
    pandas.DataFrame
        Numeric columns as float64, ``text_columns`` as str. ``df.attrs["first_line"]`` is
        the file line of the first data row (0 for Parquet).

    Raises
    ------
    InputError
        Missing file, empty file, missing columns, ragged lines, or text in a numeric column
        (naming the column, line and value).
    """
    import pandas as pd

    path = Path(path)
    if not path.exists():
        raise InputError(f"{path}: no such file")
    if path.suffix.lower() in _PARQUET:
        import pyarrow.parquet as pq

        try:
            schema = pq.read_schema(path)
        except Exception as exc:  # pyarrow raises many types for a bad file
            raise InputError(f"{path}: not a readable Parquet file: {exc}") from None
        names = list(schema.names)
        want = list(columns) if columns is not None else names
        missing = [c for c in want if c not in names]
        if missing:
            raise InputError(f"{path}: expected column(s) {missing}, got columns {names}",
                             column=missing[0])
        df = pq.read_table(path, columns=want).to_pandas()
        if len(df) == 0:
            raise InputError(f"{path}: expected data rows, got an empty table")
        for c in want:
            if c in text_columns:
                df[c] = df[c].astype(str)
            elif not np.issubdtype(df[c].dtype, np.number):
                raise InputError(f"{path}: column '{c}': expected numbers, got {df[c].dtype}",
                                 column=c)
            else:
                df[c] = df[c].astype(np.float64)
        df.attrs["first_line"] = 0
        return df

    names, sep, header_line = _read_header(path)
    want = list(columns) if columns is not None else names
    missing = [c for c in want if c not in names]
    if missing:
        raise InputError(f"{path}: expected column(s) {missing}, got columns {names}",
                         column=missing[0])
    # all columns are parsed (not usecols) so that a line with extra fields is an error
    dtype = {c: (str if c in text_columns else np.float64) for c in want}
    kw = dict(sep=sep, header=0, skiprows=header_line - 1, index_col=False, comment=None,
              skip_blank_lines=False, engine="c" if sep != r"\s+" else "python")

    def _read(dt):
        with _open_text(path) as fh:
            return pd.read_csv(fh, dtype=dt, **kw)[want]

    try:
        df = _read(dtype)
    except pd.errors.ParserError as exc:
        m = re.search(r"Expected (\d+) fields in line (\d+), saw (\d+)", str(exc))
        if m:
            raise InputError(f"{path}: line {int(m.group(2)) + header_line - 1}: expected "
                             f"{m.group(1)} fields, got {m.group(3)}",
                             row=int(m.group(2)) + header_line - 1) from None
        raise InputError(f"{path}: cannot parse the file: {exc}") from None
    except (ValueError, TypeError):
        df = _read({c: str for c in want})
        for c in want:
            if c in text_columns:
                continue
            num = pd.to_numeric(df[c], errors="coerce")
            bad = num.isna() & df[c].notna()
            if bad.any():
                i = int(np.argmax(bad.to_numpy()))
                raise InputError(
                    f"{path}: column '{c}': expected a number, got {df[c].iloc[i]!r} at line "
                    f"{header_line + 1 + i}", column=c, row=header_line + 1 + i) from None
        raise InputError(f"{path}: cannot convert the columns {want} to numbers") from None
    except (OSError, EOFError, gzip.BadGzipFile, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: cannot read the file: {exc}") from None
    if len(df) == 0:
        raise InputError(f"{path}: expected data rows after the header, got none")
    for c in text_columns:
        if c in df:
            empty = df[c].isna().to_numpy()
            if empty.any():
                i = int(np.argmax(empty))
                raise InputError(f"{path}: column '{c}': expected a value, got an empty field "
                                 f"at line {header_line + 1 + i}", column=c,
                                 row=header_line + 1 + i)
    df.attrs["first_line"] = header_line + 1
    return df


def parse_accel_cols(spec: Sequence[str] | str | None, available: Sequence[str]) -> dict[str, str]:
    """Map body axes to column names.

    Parameters
    ----------
    spec : sequence of str or str, optional
        1 to 3 column names mapped to x, y, z in order, or items ``AXIS=NAME`` (``z=acc_up``).
        A single string may hold them comma separated. ``None``: whichever of ``ax, ay, az``
        are present.
    available : sequence of str
        The file's columns.

    Returns
    -------
    dict
        ``{axis: column}`` in x, y, z order.

    Raises
    ------
    InputError
        If the mapping is malformed or names no column.
    """
    if spec is None:
        found = {a: f"a{a}" for a in AXES if f"a{a}" in available}
        if not found:
            raise InputError(f"expected acceleration columns ax, ay and/or az (or --accel-cols), "
                             f"got columns {list(available)}", column="ax")
        return found
    items = [s.strip() for s in (spec.split(",") if isinstance(spec, str) else spec)]
    items = [s for part in items for s in part.split(",") if s.strip()]
    if not 1 <= len(items) <= 3:
        raise InputError(f"expected 1 to 3 acceleration columns, got {items}")
    mapping: dict[str, str] = {}
    for pos, item in enumerate(items):
        if "=" in item:
            axis, name = (s.strip() for s in item.split("=", 1))
            if axis not in AXES:
                raise InputError(f"expected an axis x, y or z before '=', got {item!r}")
        else:
            if any("=" in s for s in items):
                raise InputError(f"expected all items as AXIS=NAME or none, got {items}")
            axis, name = AXES[pos], item
        if axis in mapping:
            raise InputError(f"axis {axis} mapped twice in {items}")
        mapping[axis] = name
    return {a: mapping[a] for a in AXES if a in mapping}


def read_imu(path, *, time_col: str = "time", accel_cols=None, accel_unit: str = "m/s2",
             time_unit: str = "s", gyro_cols: Sequence[str] | None = None,
             gyro_unit: str = "rad/s") -> ImuRecord:
    """Read an accelerometer (optionally gyro) table into an :class:`ImuRecord`.

    Parameters
    ----------
    path : str or Path
        CSV (``.csv``, ``.txt``, ``.tsv``, optionally ``.gz``) or Parquet file with a header.
    time_col : str
        Name of the time column.
    accel_cols : sequence of str or str, optional
        See :func:`parse_accel_cols`.
    accel_unit : {"m/s2", "g", "mg"}
        Unit of the acceleration columns (converted to m/s^2 with g = 9.80665 m/s^2).
    time_unit : {"s", "ms", "us", "ns"}
        Unit of the time column (converted to s).
    gyro_cols : sequence of 3 str, optional
        Angular-rate columns in x, y, z order.
    gyro_unit : {"rad/s", "deg/s"}
        Unit of the angular-rate columns.

    Returns
    -------
    ImuRecord
        With ``time_raw`` holding the time column as the file wrote it.

    Raises
    ------
    InputError
        On a bad file, unknown unit, missing column or non-numeric value. Time-base and
        finiteness checks are :func:`inscomp.validate.validate_record`'s.
    """
    if accel_unit not in ACCEL_UNITS:
        raise InputError(f"expected accel_unit in {sorted(ACCEL_UNITS)}, got {accel_unit!r}")
    if time_unit not in TIME_UNITS:
        raise InputError(f"expected time_unit in {sorted(TIME_UNITS)}, got {time_unit!r}")
    if gyro_unit not in GYRO_UNITS:
        raise InputError(f"expected gyro_unit in {sorted(GYRO_UNITS)}, got {gyro_unit!r}")
    path = Path(path)
    available = _columns_of(path)
    if time_col not in available:
        raise InputError(f"{path}: expected time column '{time_col}' (or --time-col), got "
                         f"columns {available}", column=time_col)
    mapping = parse_accel_cols(accel_cols, available)
    for axis, name in mapping.items():
        if name not in available:
            raise InputError(f"{path}: expected acceleration column '{name}' for axis {axis}, "
                             f"got columns {available}", column=name)
    wanted = [time_col, *mapping.values()]
    if gyro_cols is not None:
        if len(gyro_cols) != 3:
            raise InputError(f"expected 3 gyro columns, got {list(gyro_cols)}")
        wanted += list(gyro_cols)
    df = read_table(path, columns=wanted, text_columns=[time_col])
    time_raw = df[time_col].to_numpy()
    try:
        time = time_raw.astype(np.float64) * TIME_UNITS[time_unit]
    except ValueError:
        import pandas as pd

        num = pd.to_numeric(df[time_col], errors="coerce").to_numpy()
        i = int(np.argmax(np.isnan(num)))
        first = df.attrs["first_line"]
        raise InputError(f"{path}: column '{time_col}': expected a number, got "
                         f"{time_raw[i]!r} at line {first + i}" if first else
                         f"{path}: column '{time_col}': expected a number, got {time_raw[i]!r} "
                         f"at index {i}", column=time_col, row=first + i) from None
    f_b = np.empty((len(df), len(mapping)))
    for j, name in enumerate(mapping.values()):
        f_b[:, j] = df[name].to_numpy(np.float64)
    if ACCEL_UNITS[accel_unit] != 1.0:
        f_b *= ACCEL_UNITS[accel_unit]
    omega = None
    if gyro_cols is not None:
        omega = np.stack([df[c].to_numpy(np.float64) for c in gyro_cols], axis=1)
        omega *= GYRO_UNITS[gyro_unit]
    return ImuRecord(time=time, f_b=f_b, axes=tuple(mapping), omega_ib_b=omega,
                     columns=tuple(mapping.values()), row_offset=df.attrs["first_line"],
                     time_raw=time_raw, source=str(path))


def _columns_of(path: Path) -> list[str]:
    if not path.exists():
        raise InputError(f"{path}: no such file")
    if path.suffix.lower() in _PARQUET:
        import pyarrow.parquet as pq

        try:
            return list(pq.read_schema(path).names)
        except Exception as exc:
            raise InputError(f"{path}: not a readable Parquet file: {exc}") from None
    return _read_header(path)[0]


@contextmanager
def atomic_path(path):
    """Yield a temporary path beside ``path``; rename it to ``path`` only on success.

    On an exception the temporary file is removed and ``path`` is left as it was.
    """
    path = Path(path)
    if path.parent and not path.parent.exists():
        raise InputError(f"{path}: the folder {path.parent} does not exist")
    tmp = path.with_name(f".{path.name}.part-{os.getpid()}")
    try:
        yield tmp
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()


def write_table(path, columns: Mapping[str, np.ndarray]) -> Path:
    """Write columns to CSV (``.csv``/``.csv.gz``) or Parquet, atomically.

    Parameters
    ----------
    path : str or Path
        Output file; the format follows the suffix.
    columns : mapping of str to (n,) ndarray
        Column name to values, in order. Floats are written with full (round-trip)
        precision; text columns (such as a ``time_raw``) are written verbatim.

    Returns
    -------
    Path
        The written file.
    """
    import pyarrow as pa

    path = Path(path)
    arrays, names = [], []
    for name, values in columns.items():
        values = np.asarray(values)
        if values.dtype == object:
            arrays.append(pa.array(values.astype(str)))
        else:
            arrays.append(pa.array(values))
        names.append(name)
    table = pa.Table.from_arrays(arrays, names=names)
    with atomic_path(path) as tmp:
        if path.suffix.lower() in _PARQUET:
            import pyarrow.parquet as pq

            pq.write_table(table, tmp)
        else:
            import pyarrow.csv as pacsv

            bad = [n for n in names if any(ch in n for ch in ',"\n')]
            if bad:
                raise InputError(f"expected column names without ',', '\"' or newlines, got {bad}")
            opts = pacsv.WriteOptions(include_header=False, quoting_style="none")
            header = (",".join(names) + "\n").encode()
            if path.name.lower().endswith(".gz"):
                with pa.CompressedOutputStream(str(tmp), "gzip") as out:
                    out.write(header)
                    pacsv.write_csv(table, out, write_options=opts)
            else:
                with pa.OSFile(str(tmp), "wb") as out:
                    out.write(header)
                    pacsv.write_csv(table, out, write_options=opts)
    return path
