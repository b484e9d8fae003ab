"""GNSS tables: a CSV or Parquet table of epochs (``time, lat_deg, lon_deg, height_m, ...``)
to a :class:`~inscomp.records.GnssRecord`.

The columns are those of :data:`GNSS_COLUMNS` (what ``inscomp convert`` writes for a GNSS
log), or the file's own names mapped onto them. Readers convert at the edge (degrees to
radians, the time unit to seconds) and check what they read: missing columns, partial
velocity or standard-deviation triples, non-numbers, NaN, latitudes out of range, time that
is not strictly increasing and non-positive standard deviations raise
:class:`~inscomp.errors.InputError` naming the column and the file line.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np

from inscomp.errors import InputError, shown
from inscomp.io._files import reading
from inscomp.io.table import read_table_contents
from inscomp.records import GnssRecord
from inscomp.units import ANGLE_UNITS, TIME_UNITS

__all__ = ["read_gnss_csv", "GNSS_COLUMNS"]

#: Canonical plain-CSV column names and whether each is required.
GNSS_COLUMNS = {"time": True, "lat_deg": True, "lon_deg": True, "height_m": True,
                "vn": False, "ve": False, "vd": False, "sd_n": False, "sd_e": False,
                "sd_d": False, "sd_vn": False, "sd_ve": False, "sd_vd": False, "q": False}
_WHAT = "a GNSS table"


def read_gnss_csv(path, *, columns: Mapping[str, str] | None = None, time_unit: str = "s",
                  angle_unit: str = "deg", time_offset_s: float = 0.0) -> GnssRecord:
    """Read a GNSS table (CSV or Parquet) with a header.

    Parameters
    ----------
    path : str or Path
        The table.
    columns : mapping of str to str, optional
        Canonical name -> the file's column, for any of :data:`GNSS_COLUMNS`: ``time,
        lat_deg, lon_deg, height_m`` (required), ``vn, ve, vd`` [m/s] (all three or none),
        ``sd_n, sd_e, sd_d`` [m], ``sd_vn, sd_ve, sd_vd`` [m/s], ``q`` (quality). Names not
        mapped are looked up under their canonical name.
    time_unit : {"s", "ms", "us", "ns"}
        Unit of the time column.
    angle_unit : {"deg", "rad"}
        Unit of the latitude and longitude columns.
    time_offset_s : float
        Added to the time column [s] (e.g. to move a GPS time of week onto the IMU's base).

    Returns
    -------
    GnssRecord

    Raises
    ------
    InputError
        Unknown canonical names or units, missing required columns, partial velocity or
        standard-deviation triples, or bad values (naming the column and the line).
    """
    mapping = dict(columns or {})
    unknown = [k for k in mapping if k not in GNSS_COLUMNS]
    if unknown:
        raise InputError(f"Expected GNSS column names from {list(GNSS_COLUMNS)}, got {unknown}")
    if time_unit not in TIME_UNITS:
        raise InputError(f"Expected time_unit in {sorted(TIME_UNITS)}, got {shown(time_unit)}")
    if angle_unit not in ANGLE_UNITS:
        raise InputError(f"Expected angle_unit in {sorted(ANGLE_UNITS)}, got {shown(angle_unit)}")
    with reading(path, _WHAT):
        return _read_gnss_csv(Path(path), str(path), mapping, time_unit, angle_unit,
                              time_offset_s)


def _read_gnss_csv(path: Path, name: str, mapping, time_unit, angle_unit, time_offset_s):
    tab = read_table_contents(name, what=_WHAT)
    df = tab.df
    available = list(df.columns)
    names = {k: mapping.get(k, k) for k in GNSS_COLUMNS}
    for k, req in GNSS_COLUMNS.items():
        if req and names[k] not in available:
            raise InputError(f"expected GNSS column '{names[k]}' (for {k}), got columns "
                             f"{available}", column=names[k])
    present = {k for k in GNSS_COLUMNS if names[k] in available}
    for group in (("vn", "ve", "vd"), ("sd_n", "sd_e", "sd_d"), ("sd_vn", "sd_ve", "sd_vd")):
        got = [g for g in group if g in present]
        if got and len(got) != 3:
            missing = [names[g] for g in group if g not in present]
            raise InputError(f"expected all of {[names[g] for g in group]} or none, got "
                             f"{[names[g] for g in got]}", column=missing[0])
    first = tab.first_line
    lines = tab.lines if tab.lines is not None else \
        (first + np.arange(len(df)) if first else None)

    def col(k):
        return df[names[k]].to_numpy(np.float64)

    time = col("time") * TIME_UNITS[time_unit] + float(time_offset_s)
    f = ANGLE_UNITS[angle_unit]
    v = np.stack([col(k) for k in ("vn", "ve", "vd")], axis=1) if "vn" in present else None
    sd = np.stack([col(k) for k in ("sd_n", "sd_e", "sd_d")], axis=1) if "sd_n" in present else None
    sdv = np.stack([col(k) for k in ("sd_vn", "sd_ve", "sd_vd")], axis=1) \
        if "sd_vn" in present else None
    q = col("q").astype(np.int64) if "q" in present else None
    return GnssRecord(time=time, lat=col("lat_deg") * f, lon=col("lon_deg") * f,
                      height=col("height_m"), v_n=v, sd_pos=sd, sd_vel=sdv, quality=q,
                      lines=lines, source=name)
