"""Orientation from gyro and accelerometer (and magnetometer): vqf as the anchor, inscomp's VRU.

Frames at the edge: vqf works in a z-up world (its accelerometer reads ``+g`` on the axis
pointing up at rest, its quaternion maps the sensor's axes to an East-North-Up-like frame
with an arbitrary heading without magnetometer). inscomp's samples are body FRD
(``f_b = [0, 0, -g]`` level at rest) and its attitudes map FRD to NED, so the samples are
turned FRD -> FLU (``(x, -y, -z)``) for vqf and its quaternions back with
``q_nb = q(ENU -> NED) q_vqf q(FRD -> FLU)``; both fixed rotations are half turns.

Methods (``method``, ``mode``):

``vru``, realtime
    inscomp's VRU (:func:`inscomp.motion.vru.run_vru`), causal.
``vru``, delayed
    its two-filter smoother (:func:`inscomp.motion.vru.vru_delayed`).
``vqf``, realtime
    vqf's ``VQF`` (``updateBatch``), causal.
``vqf``, delayed
    vqf's ``offlineVQF`` (the whole record).
``vqf-smoothed``, delayed
    inscomp's two-filter smoother over vqf: ``offlineVQF`` forward and on the time-reversed
    record, fused halfway (its heading aligned first).
"""

from __future__ import annotations

import math

import numpy as np

from inscomp.errors import ConfigError

__all__ = ["ORIENTATION_METHODS", "MODES", "orientation", "vqf_orientation", "vqf_update",
           "frd_to_flu",
           "q_vqf_to_nb", "q_nb_to_enu_flu"]

ORIENTATION_METHODS = ("vru", "vqf", "vqf-smoothed")
MODES = ("realtime", "delayed")

_H = 1.0 / math.sqrt(2.0)
_Q_NE = np.array([0.0, _H, _H, 0.0])     # ENU <-> NED (a half turn, its own inverse)
_Q_X = np.array([0.0, 1.0, 0.0, 0.0])    # FRD <-> FLU


def frd_to_flu(x):
    """FRD vectors ``(n, 3)`` as FLU (and back): ``(x, -y, -z)``."""
    return np.ascontiguousarray(np.asarray(x, dtype=np.float64) * np.array([1.0, -1.0, -1.0]))


def _qmul(a, b):
    from inscomp.motion.vru import _qmul as m

    return m(a, b)


def q_vqf_to_nb(q):
    """A z-up quaternion (FLU sensor to ENU-like world, vqf's) as ``q_nb`` (FRD to NED),
    ``w >= 0``."""
    q = np.asarray(q, dtype=np.float64)
    out = _qmul(_qmul(np.broadcast_to(_Q_NE, q.shape), q), np.broadcast_to(_Q_X, q.shape))
    return out * np.where(out[..., :1] < 0, -1.0, 1.0)


def q_nb_to_enu_flu(q_nb):
    """``q_nb`` (FRD to NED) as a quaternion of the FLU sensor in ENU (BROAD's, vqf's)."""
    return q_vqf_to_nb(q_nb)      # the same two half turns


def vqf_orientation(f_b, omega_b, dt: float, *, offline: bool = False, mag_b=None):
    """vqf's orientation of FRD samples, as ``q_nb``.

    Parameters
    ----------
    f_b, omega_b : (n, 3) array_like
        Specific force [m/s^2] and angular rate [rad/s], body FRD.
    dt : float
        Sample interval [s].
    offline : bool
        ``offlineVQF`` instead of the causal ``VQF``.
    mag_b : (n, 3) array_like, optional
        Magnetometer (any unit), body FRD: 9D (heading from the field).

    Returns
    -------
    (n, 4) ndarray
        ``q_nb`` [w, x, y, z] (6D: the heading origin is arbitrary).
    """
    from vqf import VQF, offlineVQF

    if not offline:
        return vqf_update(VQF(float(dt)), f_b, omega_b, mag_b)
    mag = None if mag_b is None else frd_to_flu(mag_b)
    res = offlineVQF(frd_to_flu(omega_b), frd_to_flu(f_b), mag, float(dt))
    return q_vqf_to_nb(res["quat6D" if mag is None else "quat9D"])


def vqf_update(v, f_b, omega_b, mag_b=None):
    """The next FRD samples through vqf's causal ``VQF`` object ``v`` (its state carried
    from call to call: chunks give the bits of one call on the whole), as ``q_nb``."""
    acc, gyr = frd_to_flu(f_b), frd_to_flu(omega_b)
    if mag_b is None:
        return q_vqf_to_nb(v.updateBatch(gyr, acc)["quat6D"])
    return q_vqf_to_nb(v.updateBatch(gyr, acc, frd_to_flu(mag_b))["quat9D"])


def orientation(f_b, omega_b, dt: float, *, method: str = "vru", mode: str = "realtime",
                settings=None, mag_b=None, delay_s: float = 240.0):
    """Attitude ``q_nb`` of a body from its IMU.

    Parameters
    ----------
    f_b, omega_b : (n, 3) array_like
        Specific force [m/s^2] and angular rate [rad/s], body FRD.
    dt : float
        Sample interval [s].
    method : {"vru", "vqf", "vqf-smoothed"}
    mode : {"realtime", "delayed"}
    settings : VruSettings, optional
        For ``vru`` (default: :func:`inscomp.motion.vru.vru_settings`).
    mag_b : (n, 3) array_like, optional
        Magnetometer, body FRD (vqf methods).
    delay_s : float
        Look-ahead of the delayed VRU [s].

    Returns
    -------
    (n, 4) ndarray

    Raises
    ------
    ConfigError
        An unknown method or mode, or a method that has no such mode.
    """
    if mode not in MODES:
        raise ConfigError(f"Expected a mode in {MODES}, got {mode!r}")
    if method not in ORIENTATION_METHODS:
        raise ConfigError(f"Expected an orientation method in {ORIENTATION_METHODS}, got "
                          f"{method!r}")
    if method == "vru":
        from inscomp.motion.vru import run_vru, vru_delayed, vru_settings

        st = vru_settings() if settings is None else settings
        if mode == "realtime":
            return run_vru(f_b, omega_b, dt, st).q_nb
        return vru_delayed(f_b, omega_b, dt, st, delay_s=delay_s)[0].q_nb
    if method == "vqf":
        return vqf_orientation(f_b, omega_b, dt, offline=mode == "delayed", mag_b=mag_b)
    if mode != "delayed":
        raise ConfigError("method 'vqf-smoothed' is a smoother: expected mode 'delayed'")
    return vqf_smoothed(f_b, omega_b, dt, mag_b=mag_b)


def vqf_smoothed(f_b, omega_b, dt: float, *, mag_b=None):
    """inscomp's two-filter smoother over vqf: ``offlineVQF`` forward and backward in time,
    fused halfway. Returns ``q_nb`` ``(n, 4)``."""
    from inscomp.motion.vru import fuse_attitude

    f_b = np.asarray(f_b, dtype=np.float64)
    omega_b = np.asarray(omega_b, dtype=np.float64)
    q_f = vqf_orientation(f_b, omega_b, dt, offline=True, mag_b=mag_b)
    mag_r = None if mag_b is None else np.asarray(mag_b)[::-1]
    q_b = vqf_orientation(f_b[::-1], -omega_b[::-1], dt, offline=True, mag_b=mag_r)[::-1]
    q_b = np.vstack([q_b[1:], q_b[-1:]])    # after backward sample k: the attitude at t[k-1]
    q, _ = fuse_attitude(q_f, q_b, np.full(q_f.shape[0], 0.5))
    return q
