"""The IMU record: the one data type the thesis pipeline passes from stage to stage.

An :class:`ImuRecord` holds, for ``n`` samples,

- ``time`` ``(n,)`` float64 [s], strictly increasing;
- ``f_b`` ``(n, k)`` float64 [m/s^2], specific force on ``k`` = 1..3 named body axes;
- optionally ``omega_ib_b`` ``(n, 3)`` float64 [rad/s], angular rate.

It checks shapes and dtypes when it is made; the data checks that need a policy (gaps,
duplicates, NaN) live in :mod:`inscomp.validate.checks`, which the readers call at the edge.
Algorithms are plain functions that take arrays or a record; the record has no behaviour.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from inscomp.errors import InputError

__all__ = ["ImuRecord", "AXES", "nominal_dt", "DT_STEPS", "MAX_FILL_S"]

#: Body-axis names in order (FRD): x forward, y right, z down.
AXES = ("x", "y", "z")


#: The longest gap [s] that ``on_gap="interpolate"`` fills unless told otherwise: a longer
#: gap would be filled with made-up samples (a straight line through seconds of motion),
#: and an absurd one (a clock jump of days) with more samples than memory holds.
MAX_FILL_S = 10.0

#: Time steps that define the nominal sample interval (see :func:`nominal_dt`).
DT_STEPS = 100


def nominal_dt(time: np.ndarray) -> float:
    """Median of the first (up to) ``DT_STEPS`` steps of ``time`` [s]."""
    return float(np.median(np.diff(np.asarray(time[: DT_STEPS + 1], dtype=np.float64))))


@dataclass(frozen=True, eq=False)
class ImuRecord:
    """Samples of one IMU, time on axis 0.

    Parameters
    ----------
    time : (n,) array_like of float
        Sample times [s], strictly increasing.
    f_b : (n, k) or (n,) array_like of float
        Specific force [m/s^2] on ``k`` body axes (a 1-D array is one axis).
    axes : tuple of str, optional
        Names of the ``k`` axes, a subsequence of ``("x", "y", "z")``. Default: the first ``k``.
    omega_ib_b : (n, 3) array_like of float, optional
        Angular rate of the body relative to inertial space, in body axes [rad/s].
    columns : tuple of str, optional
        The source column names of the ``k`` axes (used in error messages and reports).
    row_offset : int
        Line number in the source file of sample 0 (``0``: the data did not come from a file
        and rows are reported as 0-based indices).
    time_raw : (n,) array, optional
        The time column exactly as the source gave it (text or integers), written back
        unchanged by :func:`inscomp.io.table.write_table`.
    source : str
        Where the samples came from, for messages and reports.

    Raises
    ------
    InputError
        If shapes disagree, ``axes`` are not valid, or ``time`` has fewer than 2 samples.
    """

    time: np.ndarray
    f_b: np.ndarray
    axes: tuple[str, ...] = ()
    omega_ib_b: np.ndarray | None = None
    columns: tuple[str, ...] = ()
    row_offset: int = 0
    time_raw: np.ndarray | None = field(default=None, repr=False)
    source: str = "<array>"

    def __post_init__(self):
        time = np.ascontiguousarray(self.time, dtype=np.float64)
        if time.ndim != 1:
            raise InputError(f"Expected time of shape (n,), got shape {time.shape}", column="time")
        f_b = np.asarray(self.f_b, dtype=np.float64)
        if f_b.ndim == 1:
            f_b = f_b[:, None]
        f_b = np.ascontiguousarray(f_b)
        if f_b.ndim != 2 or f_b.shape[0] != time.shape[0] or not 1 <= f_b.shape[1] <= 3:
            raise InputError(f"Expected f_b of shape ({time.shape[0]}, k) with k in 1..3, "
                             f"got shape {f_b.shape}")
        k = f_b.shape[1]
        axes = tuple(self.axes) if self.axes else AXES[:k]
        if len(axes) != k or len(set(axes)) != k or any(a not in AXES for a in axes):
            raise InputError(f"Expected {k} distinct axis names from {AXES}, got {axes}")
        if list(axes) != sorted(axes, key=AXES.index):
            raise InputError(f"Expected axes in x, y, z order, got {axes}")
        columns = tuple(self.columns) if self.columns else tuple(f"a{a}" for a in axes)
        if len(columns) != k:
            raise InputError(f"Expected {k} column names, got {columns}")
        if time.shape[0] < 2:
            raise InputError(f"Expected at least 2 samples, got {time.shape[0]}", column="time")
        omega = self.omega_ib_b
        if omega is not None:
            omega = np.ascontiguousarray(omega, dtype=np.float64)
            if omega.shape != (time.shape[0], 3):
                raise InputError(f"Expected omega_ib_b of shape ({time.shape[0]}, 3), "
                                 f"got shape {omega.shape}")
        if self.time_raw is not None and len(self.time_raw) != time.shape[0]:
            raise InputError(f"Expected time_raw of length {time.shape[0]}, got {len(self.time_raw)}")
        object.__setattr__(self, "time", time)
        object.__setattr__(self, "f_b", f_b)
        object.__setattr__(self, "axes", axes)
        object.__setattr__(self, "columns", columns)
        object.__setattr__(self, "omega_ib_b", omega)

    @property
    def n(self) -> int:
        """Number of samples."""
        return self.time.shape[0]

    @property
    def dt(self) -> float:
        """Nominal sample interval [s]: the median of the first (up to) 100 time steps.

        Only the start of the record is used so that a stream, which knows nothing else
        when it begins, finds the same step as batch processing of the same samples.
        """
        return nominal_dt(self.time)

    @property
    def fs(self) -> float:
        """Nominal sample rate [Hz]."""
        return 1.0 / self.dt

    def where(self, i: int) -> str:
        """Describe sample ``i`` for a message: its file line (or index) and its time."""
        place = f"line {i + self.row_offset}" if self.row_offset else f"index {i}"
        return f"{place} (t = {self.time[i]:.6g} s)"

    def select(self, index) -> ImuRecord:
        """A new record holding the samples ``index`` (a slice or boolean mask)."""
        if isinstance(index, slice):
            start = range(self.n)[index][0] if self.n else 0
            offset = self.row_offset + start if self.row_offset else 0
        else:
            offset = 0
        return ImuRecord(
            time=self.time[index], f_b=self.f_b[index], axes=self.axes,
            omega_ib_b=None if self.omega_ib_b is None else self.omega_ib_b[index],
            columns=self.columns, row_offset=offset,
            time_raw=None if self.time_raw is None else self.time_raw[index],
            source=self.source)
