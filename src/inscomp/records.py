"""The records every reader returns: IMU samples and GNSS epochs, and the nominal step.

An :class:`ImuRecord` holds, for ``n`` samples,

- ``time`` ``(n,)`` float64 [s], strictly increasing;
- ``f_b`` ``(n, k)`` float64 [m/s^2], specific force on ``k`` = 1..3 named body axes;
- optionally ``omega_ib_b`` ``(n, 3)`` float64 [rad/s], angular rate.

An :class:`ImuFileRecord` is an :class:`ImuRecord` read from a file, with what the reader
knew (units, column names, notes, file lines); a :class:`GnssRecord` holds ``m`` epochs of
an antenna's solution (see its docstring for units and time base).

Records check shapes and dtypes when they are made; the data checks that need a policy
(gaps, duplicates, NaN) live in :mod:`inscomp.validate`, which is applied after reading.
Algorithms are plain functions that take arrays or a record; the records have no behaviour.
:func:`nominal_dt` is the one definition of a record's nominal sample interval.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from inscomp.errors import InputError, shown

__all__ = ["ImuRecord", "ImuFileRecord", "GnssRecord", "AXES", "nominal_dt", "DT_STEPS",
           "MAX_FILL_S", "QUALITY_NAMES"]

#: Body-axis names in order (FRD): x forward, y right, z down.
AXES = ("x", "y", "z")


#: The longest gap [s] that ``on_gap="interpolate"`` fills unless told otherwise: a longer
#: gap would be filled with made-up samples (a straight line through seconds of motion),
#: and an absurd one (a clock jump of days) with more samples than memory holds.
MAX_FILL_S = 10.0

#: RTKLIB solution quality codes (Q), the quality scale of :class:`GnssRecord`.
QUALITY_NAMES = {1: "fix", 2: "float", 3: "sbas", 4: "dgps", 5: "single", 6: "ppp"}

#: Time steps that define the nominal sample interval (see :func:`nominal_dt`).
DT_STEPS = 100


def nominal_dt(time: np.ndarray) -> float:
    """The nominal sample interval: the median of the first (up to) ``DT_STEPS`` steps [s].

    Only the start of a record is used, so that a stream, which knows nothing else when it
    begins, finds the same step as batch processing of the same samples. Every stage that
    needs "the" step of a record (validation, the kernels, alignment, calibration, the
    stream) calls this function.

    Parameters
    ----------
    time : (n,) array_like of float
        Sample times [s], n >= 2.

    Returns
    -------
    float
        [s].
    """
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
        The time column exactly as the source gave it (text or integers; a numpy array, or
        the Arrow array read with ``keep_time_raw="arrow"``), written back unchanged by
        :func:`inscomp.io.write_table`.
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
            raise InputError(f"Expected time_raw of length {time.shape[0]}, got "
                             f"{len(self.time_raw)}")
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
        """Nominal sample interval [s] (:func:`nominal_dt`: the median of the first
        ``DT_STEPS`` time steps)."""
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
            time_raw=None if self.time_raw is None else _select_raw(self.time_raw, index),
            source=self.source)


@dataclass(frozen=True, eq=False)
class ImuFileRecord(ImuRecord):
    """An :class:`~inscomp.records.ImuRecord` read from a file, with what the reader knew.

    :func:`inscomp.validate.validate_record` uses these to word its notes and sanity
    warnings (the units the user declared, the time column's name, lines dropped) and, with
    a sensor profile, to check saturation.

    Parameters
    ----------
    accel_unit, gyro_unit, time_unit : str
        The units the file was read with (``gyro_unit`` None without gyro columns).
    time_col : str
        The time column's name in the file.
    gyro_columns : tuple of str
        The gyro columns' names in the file.
    read_notes : tuple of str
        What the reader repaired (e.g. dropped lines), in words.
    read_warnings : tuple of str
        What the reader saw but did not change (e.g. a last line without a line end,
        which may be truncated), in words.
    lines : (n,) ndarray of int, optional
        File line of each sample when dropped lines interrupt the rows (else the rows are
        contiguous from ``row_offset``).
    profile : SensorProfile, optional
        The sensor profile given to the reader.
    """

    accel_unit: str = "m/s2"
    gyro_unit: str | None = None
    time_unit: str = "s"
    time_col: str = "time"
    gyro_columns: tuple = ()
    read_notes: tuple = ()
    read_warnings: tuple = ()
    lines: np.ndarray | None = field(default=None, repr=False)
    profile: object = field(default=None, repr=False)

    def __post_init__(self):
        super().__post_init__()
        if self.lines is not None:
            lines = np.asarray(self.lines, dtype=np.int64)
            if lines.shape != (self.n,):
                raise InputError(f"Expected lines of shape ({self.n},), got shape {lines.shape}")
            object.__setattr__(self, "lines", lines)

    def where(self, i: int) -> str:
        """Describe sample ``i`` for a message: its file line (or index) and its time."""
        if self.lines is not None:
            return f"line {int(self.lines[i])} (t = {self.time[i]:.6g} s)"
        return super().where(i)


def _optional3(x, m, name):
    if x is None:
        return None
    arr = np.ascontiguousarray(x, dtype=np.float64)
    if arr.shape != (m, 3):
        raise InputError(f"Expected {name} of shape ({m}, 3), got shape {arr.shape}")
    return arr


@dataclass(frozen=True, kw_only=True, eq=False)
class GnssRecord:
    """GNSS epochs of one antenna, as every GNSS reader returns them.

    - ``time`` ``(m,)`` [s], GPS time counted as seconds since 1970-01-01 in the GPST scale
      (no leap seconds, see :mod:`inscomp.timescales`): the convention of RTKLIB's ``.tag``
      files, so that IMU logs time-tagged by RTKLIB and GNSS solutions share one time base;
    - ``lat``, ``lon`` ``(m,)`` [rad], ``height`` ``(m,)`` [m] (ellipsoidal);
    - optionally ``v_n`` ``(m, 3)`` [m/s] NED, ``sd_pos`` ``(m, 3)`` [m] and ``sd_vel``
      ``(m, 3)`` [m/s] 1-sigma north, east, down, ``quality`` ``(m,)`` (RTKLIB Q, see
      :data:`QUALITY_NAMES`).

    Parameters
    ----------
    time : (m,) array_like
        [s], strictly increasing.
    lat, lon : (m,) array_like
        Geodetic latitude and longitude [rad].
    height : (m,) array_like
        Ellipsoidal height [m].
    v_n : (m, 3) array_like, optional
        NED velocity [m/s]; NaN rows: no velocity at that epoch.
    sd_pos : (m, 3) array_like, optional
        1-sigma of the position, north, east, down [m] (> 0).
    sd_vel : (m, 3) array_like, optional
        1-sigma of the velocity [m/s] (> 0).
    quality : (m,) array_like of int, optional
        Solution quality (RTKLIB Q).
    lines : (m,) array_like of int, optional
        File line of each epoch, for messages (default: 0-based indices are reported).
    source : str
        Where the epochs came from.

    Raises
    ------
    InputError
        Shapes that disagree, non-finite positions, latitude outside [-90, 90] deg, time
        not strictly increasing, or non-positive standard deviations, naming the column and
        the first bad line.
    """

    time: np.ndarray
    lat: np.ndarray
    lon: np.ndarray
    height: np.ndarray
    v_n: np.ndarray | None = None
    sd_pos: np.ndarray | None = None
    sd_vel: np.ndarray | None = None
    quality: np.ndarray | None = None
    lines: np.ndarray | None = field(default=None, repr=False)
    source: str = "<array>"

    def __post_init__(self):
        time = np.ascontiguousarray(self.time, dtype=np.float64)
        if time.ndim != 1 or time.size < 1:
            raise InputError(f"Expected GNSS time of shape (m,) with m >= 1, got shape "
                             f"{time.shape}", column="time")
        m = time.size
        arrs = {}
        for name in ("lat", "lon", "height"):
            a = np.ascontiguousarray(getattr(self, name), dtype=np.float64)
            if a.shape != (m,):
                raise InputError(f"Expected {name} of shape ({m},), got shape {a.shape}")
            arrs[name] = a
        lines = None if self.lines is None else np.asarray(self.lines, dtype=np.int64)
        if lines is not None and lines.shape != (m,):
            raise InputError(f"Expected lines of shape ({m},), got shape {lines.shape}")
        object.__setattr__(self, "lines", lines)
        for name, a in (("time", time), *arrs.items()):
            bad = ~np.isfinite(a)
            if bad.any():
                i = int(np.argmax(bad))
                raise InputError(f"{self.source}: column '{name}': expected a finite number, got "
                                 f"{a[i]} at {self.where(i)}", column=name, row=self._row(i))
        bad = np.abs(arrs["lat"]) > np.pi / 2
        if bad.any():
            i = int(np.argmax(bad))
            raise InputError(f"{self.source}: column 'lat': expected a latitude in [-90, 90] deg, "
                             f"got {np.rad2deg(arrs['lat'][i]):.9g} deg at {self.where(i)}",
                             column="lat", row=self._row(i))
        d = np.diff(time)
        if np.any(d <= 0):
            i = int(np.argmax(d <= 0)) + 1
            what = ("a duplicate time stamp" if d[i - 1] == 0
                    else f"{shown(time[i])} after {shown(time[i - 1])}")
            raise InputError(f"{self.source}: column 'time': expected strictly increasing GNSS "
                             f"time, got {what} at {self.where(i)}", column="time",
                             row=self._row(i), time=float(time[i]))
        v_n = _optional3(self.v_n, m, "v_n")
        sd_pos = _optional3(self.sd_pos, m, "sd_pos")
        sd_vel = _optional3(self.sd_vel, m, "sd_vel")
        for name, a in (("sd_pos", sd_pos), ("sd_vel", sd_vel)):
            if a is None:
                continue
            bad = ~(a > 0) & ~np.isnan(a)
            if bad.any():
                i = int(np.argmax(bad.any(axis=1)))
                raise InputError(f"{self.source}: {name}: expected standard deviations > 0, got "
                                 f"{a[i]} at {self.where(i)}", column=name, row=self._row(i))
        q = None if self.quality is None else np.asarray(self.quality, dtype=np.int64)
        if q is not None and q.shape != (m,):
            raise InputError(f"Expected quality of shape ({m},), got shape {q.shape}")
        object.__setattr__(self, "time", time)
        for name, a in arrs.items():
            object.__setattr__(self, name, a)
        object.__setattr__(self, "v_n", v_n)
        object.__setattr__(self, "sd_pos", sd_pos)
        object.__setattr__(self, "sd_vel", sd_vel)
        object.__setattr__(self, "quality", q)

    def _row(self, i: int) -> int:
        return int(self.lines[i]) if self.lines is not None else i

    def where(self, i: int) -> str:
        """Describe epoch ``i`` for a message: its file line (or index)."""
        return f"line {self.lines[i]}" if self.lines is not None else f"index {i}"

    @property
    def m(self) -> int:
        """Number of epochs."""
        return self.time.size

    def select(self, index) -> GnssRecord:
        """A new record of the epochs ``index`` (boolean mask, indices or slice)."""
        def take(a):
            return None if a is None else a[index]
        return GnssRecord(time=self.time[index], lat=self.lat[index], lon=self.lon[index],
                          height=self.height[index], v_n=take(self.v_n), sd_pos=take(self.sd_pos),
                          sd_vel=take(self.sd_vel), quality=take(self.quality),
                          lines=take(self.lines), source=self.source)


def _select_raw(raw, index):
    """``raw[index]`` for a numpy or an Arrow time column (a slice, or a boolean mask)."""
    if isinstance(raw, np.ndarray) or isinstance(index, slice):
        return raw[index]
    import pyarrow as pa

    return raw.filter(pa.array(np.asarray(index, dtype=bool)))
