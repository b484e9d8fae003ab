"""Strapdown inertial navigation in the local NED frame: attitude, velocity, position.

The mechanization integrates thesis eq. 1-6 in full -- both Earth radii, Somigliana gravity
with height, Coriolis and transport-rate terms -- with a quaternion attitude, a two-sample
coning correction, rotation and sculling corrections of the velocity increment, and
latitude, longitude and height as position (see :mod:`inscomp._kernels.strapdown` for the
step and ``docs/navigation.md`` for the equations).

Inputs are rates or increments in the body frame (FRD):

increments
    ``dtheta_b[k]`` [rad] and ``dv_b[k]`` [m/s] integrate ``omega_ib_b`` and ``f_b`` over
    ``(t[k-1], t[k]]``; what integrating IMUs output, and what the kernels consume.
rates
    ``omega_ib_b[k]`` [rad/s] and ``f_b[k]`` [m/s^2] are turned into increments by
    :func:`increments_from_rates`: ``sampling="mean"`` reads each sample as the mean over
    the interval ending at it (an IMU that averages or decimates internally, and
    :mod:`inscomp.sim.navsim`), ``sampling="point"`` as instantaneous values (trapezoidal rule).

Rotations (``C_nb``, quaternions ``q_nb``, Euler angles) follow the conventions of
:mod:`inscomp.nav.rotations`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from inscomp._kernels import strapdown as _k
from inscomp.errors import InputError
from inscomp.nav.rotations import euler_to_quat, quat_to_dcm, quat_to_euler
from inscomp.nav.rotations import vec3 as _vec3

__all__ = [
    "NavState", "Trajectory", "StrapdownState", "increments_from_rates", "mechanize",
    "integrate_attitude", "SAMPLINGS",
]

SAMPLINGS = ("mean", "point")


def increments_from_rates(time, f_b, omega_ib_b, *, sampling: str = "mean"):
    """Velocity and angle increments from specific force and angular rate samples.

    Parameters
    ----------
    time : (n,) array_like of float
        Sample times [s], strictly increasing (the steps may vary).
    f_b : (n, 3) array_like
        Specific force [m/s^2], body frame.
    omega_ib_b : (n, 3) array_like
        Angular rate [rad/s], body frame.
    sampling : {"mean", "point"}
        ``"mean"``: sample ``k`` is the mean over ``(t[k-1], t[k]]`` (increment = sample x
        step). ``"point"``: samples are instantaneous (trapezoidal rule).

    Returns
    -------
    dt : (n - 1,) ndarray
        Interval lengths [s], ``t[k] - t[k-1]`` for ``k = 1..n-1``.
    dtheta_b : (n - 1, 3) ndarray
        Angle increments [rad].
    dv_b : (n - 1, 3) ndarray
        Velocity increments [m/s].

    Raises
    ------
    InputError
        Unknown ``sampling``, shapes that disagree, or time not strictly increasing.
    """
    if sampling not in SAMPLINGS:
        raise InputError(f"Expected sampling in {SAMPLINGS}, got {sampling!r}")
    time = np.asarray(time, dtype=np.float64)
    f_b = _vec3(f_b, "f_b")
    omega_ib_b = _vec3(omega_ib_b, "omega_ib_b")
    n = time.shape[0]
    if f_b.shape != (n, 3) or omega_ib_b.shape != (n, 3):
        raise InputError(f"Expected f_b and omega_ib_b of shape ({n}, 3), got {f_b.shape} and "
                         f"{omega_ib_b.shape}")
    dt = np.diff(time)
    if n < 2 or not np.all(dt > 0):
        i = int(np.argmax(dt <= 0)) + 1 if n >= 2 else 0
        raise InputError(f"column 'time': expected strictly increasing time, got "
                         f"{time[i] if n else None!r} at index {i}", column="time", row=i)
    if sampling == "mean":
        return dt, omega_ib_b[1:] * dt[:, None], f_b[1:] * dt[:, None]
    return (dt, 0.5 * (omega_ib_b[1:] + omega_ib_b[:-1]) * dt[:, None],
            0.5 * (f_b[1:] + f_b[:-1]) * dt[:, None])


@dataclass(frozen=True, kw_only=True)
class NavState:
    """A navigation state: position, velocity and attitude at one time.

    Parameters
    ----------
    lat, lon : float
        Geodetic latitude and longitude [rad].
    height : float
        Ellipsoidal height [m].
    v_n : (3,) array_like
        Velocity relative to the Earth, NED [m/s].
    q_nb : (4,) array_like
        Attitude quaternion [w, x, y, z] (normalised here).

    Raises
    ------
    InputError
        Non-finite values, latitude outside [-pi/2, pi/2], wrong shapes or a zero quaternion.
    """

    lat: float
    lon: float
    height: float
    v_n: np.ndarray = field(default_factory=lambda: np.zeros(3))
    q_nb: np.ndarray = field(default_factory=lambda: np.array([1.0, 0.0, 0.0, 0.0]))

    def __post_init__(self):
        v = np.array(self.v_n, dtype=np.float64).reshape(-1)
        q = np.array(self.q_nb, dtype=np.float64).reshape(-1)
        if v.shape != (3,) or q.shape != (4,):
            raise InputError(f"Expected v_n of shape (3,) and q_nb of shape (4,), got {v.shape} "
                             f"and {q.shape}")
        vals = np.concatenate(([self.lat, self.lon, self.height], v, q))
        if not np.all(np.isfinite(vals)):
            raise InputError(f"Expected finite navigation state, got {vals}")
        if abs(self.lat) > np.pi / 2:
            raise InputError(f"Expected lat in [-pi/2, pi/2] rad, got {self.lat}")
        nq = np.linalg.norm(q)
        if not nq > 0:
            raise InputError("Expected a non-zero quaternion q_nb")
        object.__setattr__(self, "lat", float(self.lat))
        object.__setattr__(self, "lon", float(self.lon))
        object.__setattr__(self, "height", float(self.height))
        object.__setattr__(self, "v_n", v)
        object.__setattr__(self, "q_nb", q / nq)

    @classmethod
    def from_euler(cls, *, lat: float, lon: float, height: float, v_n=(0.0, 0.0, 0.0),
                   rpy=(0.0, 0.0, 0.0)) -> NavState:
        """State from roll, pitch, yaw [rad] instead of a quaternion."""
        return cls(lat=lat, lon=lon, height=height, v_n=v_n, q_nb=euler_to_quat(rpy))

    @property
    def rpy(self) -> np.ndarray:
        """Roll, pitch, yaw [rad]."""
        return quat_to_euler(self.q_nb)

    @property
    def C_nb(self) -> np.ndarray:
        """Direction-cosine matrix (3, 3) mapping body to NED."""
        return quat_to_dcm(self.q_nb)


@dataclass
class StrapdownState:
    """State of the mechanization kernel (mutable; see :mod:`inscomp._kernels.strapdown`).

    Pass the same object to consecutive :func:`mechanize` calls to continue a run.
    """

    nav: np.ndarray

    @classmethod
    def new(cls, initial: NavState) -> StrapdownState:
        """A fresh state at ``initial`` (no previous increments)."""
        return cls(_k.new_nav_state(initial.lat, initial.lon, initial.height, initial.v_n,
                                    initial.q_nb))

    def current(self) -> NavState:
        """The navigation state after the last step."""
        lat, lon, height, v_n, q_nb = _k.nav_fields(self.nav)
        return NavState(lat=lat, lon=lon, height=height, v_n=v_n.copy(), q_nb=q_nb.copy())


@dataclass(frozen=True, eq=False)
class Trajectory:
    """A navigation solution on ``n`` epochs.

    Attributes
    ----------
    time : (n,) ndarray
        [s].
    lat, lon : (n,) ndarray
        [rad].
    height : (n,) ndarray
        [m].
    v_n : (n, 3) ndarray
        [m/s].
    q_nb : (n, 4) ndarray
        [w, x, y, z].
    """

    time: np.ndarray
    lat: np.ndarray
    lon: np.ndarray
    height: np.ndarray
    v_n: np.ndarray
    q_nb: np.ndarray

    @property
    def rpy(self) -> np.ndarray:
        """(n, 3) roll, pitch, yaw [rad]."""
        return quat_to_euler(self.q_nb)

    @property
    def C_nb(self) -> np.ndarray:
        """(n, 3, 3) direction-cosine matrices."""
        return quat_to_dcm(self.q_nb)


def mechanize(initial: NavState | StrapdownState, *, dt, dtheta_b, dv_b, time0: float = 0.0,
              coning: bool = True, sculling: bool = True) -> Trajectory:
    """Integrate the strapdown equations over increments.

    Parameters
    ----------
    initial : NavState or StrapdownState
        State at ``time0``; a :class:`StrapdownState` continues a previous call and is
        updated in place (chunked calls give the numbers of one call).
    dt : (n,) array_like or float
        Interval lengths [s] (> 0).
    dtheta_b : (n, 3) array_like
        Angle increments [rad], body frame.
    dv_b : (n, 3) array_like
        Velocity increments [m/s], body frame.
    time0 : float
        Time of ``initial`` [s]; the output epochs are ``time0 + cumsum(dt)``.
    coning, sculling : bool
        Apply the two-sample coning and sculling corrections.

    Returns
    -------
    Trajectory
        The state after each of the ``n`` intervals.

    Raises
    ------
    InputError
        Shapes that disagree, a non-positive or non-finite ``dt``, or non-finite increments.
    """
    dtheta_b = np.ascontiguousarray(_vec3(dtheta_b, "dtheta_b"))
    dv_b = np.ascontiguousarray(_vec3(dv_b, "dv_b"))
    n = dtheta_b.shape[0]
    dt = np.ascontiguousarray(np.broadcast_to(np.asarray(dt, dtype=np.float64), (n,)))
    if dtheta_b.shape != (n, 3) or dv_b.shape != (n, 3):
        raise InputError(f"Expected dtheta_b and dv_b of shape (n, 3), got {dtheta_b.shape} and "
                         f"{dv_b.shape}")
    if not np.all(dt > 0) or not np.all(np.isfinite(dt)):
        i = int(np.argmax(~(dt > 0) | ~np.isfinite(dt)))
        raise InputError(f"Expected time steps dt > 0, got {dt[i]!r} at index {i}", row=i)
    for name, x in (("dtheta_b", dtheta_b), ("dv_b", dv_b)):
        if not np.all(np.isfinite(x)):
            i = int(np.argmax(~np.all(np.isfinite(x), axis=1)))
            raise InputError(f"Expected finite {name}, got {x[i]} at index {i}", row=i)
    state = StrapdownState.new(initial) if isinstance(initial, NavState) else initial
    lla = np.empty((n, 3))
    v = np.empty((n, 3))
    q = np.empty((n, 4))
    _k.mechanize(dtheta_b, dv_b, dt, state.nav, bool(coning), bool(sculling), lla, v, q)
    time = time0 + np.cumsum(dt)
    return Trajectory(time=time, lat=lla[:, 0], lon=lla[:, 1], height=lla[:, 2], v_n=v, q_nb=q)


def integrate_attitude(q0, dtheta_b, *, coning: bool = True):
    """Attitude from angle increments alone (no Earth rate, no transport rate).

    Parameters
    ----------
    q0 : (4,) array_like
        Initial attitude quaternion [w, x, y, z] of the body relative to the reference frame.
    dtheta_b : (n, 3) array_like
        Angle increments [rad] of the body relative to that frame.
    coning : bool
        Apply the two-sample coning correction.

    Returns
    -------
    (n, 4) ndarray
        The attitude after each increment (normalised).
    """
    dtheta_b = np.ascontiguousarray(_vec3(dtheta_b, "dtheta_b"))
    q = np.array(q0, dtype=np.float64)
    q /= np.linalg.norm(q)
    out = np.empty((dtheta_b.shape[0], 4))
    _k.attitude(dtheta_b, q, np.zeros(_k.ATT_PREV_SIZE), bool(coning), out)
    return out
