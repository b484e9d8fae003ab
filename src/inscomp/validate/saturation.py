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

__all__ = ["SATURATION_POLICIES", "SaturationStream"]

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
    st = SaturationStream(groups, on_saturation)
    lines = getattr(record, "lines", None)
    any_sat = st.push(record.time, [g[1] for g in groups], row_offset=record.row_offset,
                      lines=lines)
    err = st.error()
    if err is not None:
        raise err
    return st.counts(), any_sat, st.warnings()


class SaturationStream:
    """The saturation checks of :func:`_check_saturation` over chunks of a record.

    Parameters
    ----------
    groups : list
        :func:`_ranges` of the record (their values are not used: :meth:`push` gives them).
    on_saturation : {"flag", "error"}
    """

    def __init__(self, groups, on_saturation: str):
        self.groups = [(name, tuple(names), np.asarray(lo), np.asarray(hi), np.asarray(lsb),
                        what, unit) for name, _, names, lo, hi, lsb, what, unit in groups]
        self.on_saturation = on_saturation
        self.beyond = [None] * len(self.groups)     # first value beyond full scale, per group
        self.count = [np.zeros(len(g[1]), np.int64) for g in self.groups]
        self.first = [[None] * len(g[1]) for g in self.groups]

    def push(self, time, values, *, row_offset: int = 0, lines=None,
             index_offset: int = 0) -> np.ndarray:
        """Check the next samples: ``values`` one ``(m, c)`` array per group, in order;
        returns which samples have any channel at full scale ``(m,)``."""
        m = len(time)
        any_sat = np.zeros(m, bool)
        for g, ((_, names, lo, hi, lsb, what, unit), vals) in enumerate(
                zip(self.groups, values, strict=True)):
            if self.beyond[g] is None:
                tol = np.where(lsb > 0, 2.0 * lsb, 0.01 * (hi - lo) / 2)
                beyond = (vals > hi + tol) | (vals < lo - tol)
                if beyond.any():
                    rows, cols = np.nonzero(beyond)
                    i = int(rows.min())
                    j = int(cols[rows == i][0])
                    self.beyond[g] = InputError(
                        f"column '{names[j]}': expected values within {lo[j]:.6g} .. "
                        f"{hi[j]:.6g} {unit} (full scale of {what}), got {vals[i, j]:.6g} {unit} "
                        f"at {_place(i, row_offset, lines, index_offset)} (t = {time[i]:.6g} s): "
                        f"the unit or the profile is wrong", column=names[j],
                        row=_row(i, row_offset, lines, index_offset), time=float(time[i]))
            sat = saturation_mask(vals, lo, hi, lsb)
            c = np.count_nonzero(sat, axis=0)
            for j in np.flatnonzero((c > 0) & (self.count[g] == 0)).tolist():
                i = int(np.argmax(sat[:, j]))
                self.first[g][j] = (float(vals[i, j]), _place(i, row_offset, lines, index_offset),
                                    _row(i, row_offset, lines, index_offset), float(time[i]))
            self.count[g] += c
            any_sat |= sat.any(axis=1)
        return any_sat

    def error(self) -> InputError | None:
        """The error :func:`_check_saturation` raises first, if any."""
        for g, (_, names, lo, hi, _lsb, what, unit) in enumerate(self.groups):
            if self.beyond[g] is not None:
                return self.beyond[g]
            if self.on_saturation != "error":
                continue
            for j, name in enumerate(names):
                c = int(self.count[g][j])
                if c:
                    v, where, row, t = self.first[g][j]
                    return InputError(
                        f"column '{names[j]}': expected samples inside the full scale "
                        f"{lo[j]:.6g} .. {hi[j]:.6g} {unit} ({what}), got {c} sample(s) at full "
                        f"scale, the first {v:.6g} {unit} at {where} (t = {t:.6g} s): the "
                        f"sensor saturated (on_saturation='flag' keeps them, flagged)",
                        column=name, row=row, time=t)
        return None

    def counts(self) -> dict:
        """Saturated samples per column."""
        out = {}
        for (_, names, *_rest), c in zip(self.groups, self.count, strict=True):
            for name, v in zip(names, c.tolist(), strict=True):
                out[name] = int(v)
        return out

    def warnings(self) -> list[str]:
        """One warning per column with saturated samples."""
        out = []
        for g, (_, names, lo, hi, _lsb, what, unit) in enumerate(self.groups):
            for j, name in enumerate(names):
                c = int(self.count[g][j])
                if c:
                    where = self.first[g][j][1]
                    out.append(f"column '{name}': {c} sample(s) at full scale ({lo[j]:.6g} .. "
                               f"{hi[j]:.6g} {unit}, {what}), the first at {where}: the sensor "
                               f"saturated there")
        return out
