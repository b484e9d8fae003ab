"""Saturation: samples at a sensor's full scale, from a profile or given ranges.

A sample within half a count of the chain's full scale
(:func:`inscomp.sensors.adc.full_scale`) is *saturated*: counted per column in
:attr:`inscomp.validate.Validated.saturation`, flagged in ``Validated.saturated`` and warned
about (``on_saturation="flag"``, the default: the data are not changed), or rejected
(``on_saturation="error"``). A value *beyond* full scale cannot come from that sensor and
always raises: the unit or the profile is wrong.
"""

from __future__ import annotations

import numpy as np

from inscomp.errors import InputError, shown
from inscomp.records import AXES
from inscomp.sensors.adc import full_scale, saturation_mask
from inscomp.sensors.profiles import load_profile
from inscomp.validate.timebase import _place, _row

__all__ = ["SATURATION_POLICIES"]

#: What validation does with samples at full scale.
SATURATION_POLICIES = ("flag", "error")


def _ranges(record, profile, accel_range, gyro_range):
    """(name, values, columns, lo, hi, lsb, what, unit) for each channel group of a record
    with a known full scale: from ``accel_range`` / ``gyro_range`` [m/s^2, rad/s], else
    from the profile (given, or the one the reader was given)."""

    out = []
    prof = profile if profile is not None else getattr(record, "profile", None)
    if prof is not None:
        prof = load_profile(prof)
    k = record.f_b.shape[1]
    if accel_range is not None:
        r = np.broadcast_to(np.asarray(accel_range, np.float64), (3,))
        r = r[[AXES.index(a) for a in record.axes]] if np.ndim(accel_range) else r[:k]
        if not np.all(np.isfinite(r)) or np.any(r <= 0):
            raise InputError(f"Expected accel_range > 0 m/s^2, got {shown(accel_range)}")
        out.append(("accel", record.f_b, record.columns, -r, r, np.zeros(k),
                    "accel_range", "m/s^2"))
    elif prof is not None:
        lo, hi, lsb = full_scale(prof.accel, record.axes)
        out.append(("accel", record.f_b, record.columns, lo, hi, lsb,
                    f"profile {prof.name}", "m/s^2"))
    if record.omega_ib_b is not None:
        names = tuple(getattr(record, "gyro_columns", ()) or ("gx", "gy", "gz"))
        if gyro_range is not None:
            r = np.broadcast_to(np.asarray(gyro_range, np.float64), (3,)).copy()
            if not np.all(np.isfinite(r)) or np.any(r <= 0):
                raise InputError(f"Expected gyro_range > 0 rad/s, got {shown(gyro_range)}")
            out.append(("gyro", record.omega_ib_b, names, -r, r, np.zeros(3), "gyro_range",
                        "rad/s"))
        elif prof is not None and prof.gyro is not None:
            lo, hi, lsb = full_scale(prof.gyro, AXES)
            out.append(("gyro", record.omega_ib_b, names, lo, hi, lsb, f"profile {prof.name}",
                        "rad/s"))
    return out


def _check_saturation(record, groups, on_saturation):
    """Count the saturated samples of each group of :func:`_ranges`, and raise on a value
    beyond full scale (or, ``on_saturation="error"``, on any saturated sample).

    Returns
    -------
    counts : dict of str to int
        Saturated samples per column.
    any_sat : (n,) bool ndarray
        Samples with any channel at full scale.
    warnings : list of str
    """

    lines = getattr(record, "lines", None)
    counts, any_sat, warnings = {}, np.zeros(record.n, bool), []
    for _, values, names, lo, hi, lsb, what, unit in groups:
        tol = np.where(lsb > 0, 2.0 * lsb, 0.01 * (hi - lo) / 2)
        beyond = (values > hi + tol) | (values < lo - tol)
        if beyond.any():
            rows, cols = np.nonzero(beyond)
            i = int(rows.min())
            j = int(cols[rows == i][0])
            raise InputError(
                f"column '{names[j]}': expected values within {lo[j]:.6g} .. {hi[j]:.6g} {unit} "
                f"(full scale of {what}), got {values[i, j]:.6g} {unit} at "
                f"{_place(i, record.row_offset, lines)} (t = {record.time[i]:.6g} s): the unit "
                f"or the profile is wrong", column=names[j],
                row=_row(i, record.row_offset, lines), time=float(record.time[i]))
        sat = saturation_mask(values, lo, hi, lsb)
        for j, name in enumerate(names):
            c = int(np.count_nonzero(sat[:, j]))
            counts[name] = c
            if not c:
                continue
            i = int(np.argmax(sat[:, j]))
            if on_saturation == "error":
                raise InputError(
                    f"column '{names[j]}': expected samples inside the full scale {lo[j]:.6g} .. "
                    f"{hi[j]:.6g} {unit} ({what}), got {c} sample(s) at full scale, the first "
                    f"{values[i, j]:.6g} {unit} at {_place(i, record.row_offset, lines)} "
                    f"(t = {record.time[i]:.6g} s): the sensor saturated "
                    f"(on_saturation='flag' keeps them, flagged)", column=name,
                    row=_row(i, record.row_offset, lines), time=float(record.time[i]))
            warnings.append(f"column '{name}': {c} sample(s) at full scale ({lo[j]:.6g} .. "
                            f"{hi[j]:.6g} {unit}, {what}), the first at "
                            f"{_place(i, record.row_offset, lines)}: the sensor saturated there")
        any_sat |= sat.any(axis=1)
    return counts, any_sat, warnings
