"""Rotations with the package conventions: direction-cosine matrices, quaternions, Euler angles.

``C_nb`` maps body (FRD) to NED; Euler angles roll, pitch, yaw [rad] are applied z-y-x
(``C_nb = R_z(yaw) R_y(pitch) R_x(roll)``); quaternions are scalar first ``[w, x, y, z]``
(returned with ``w >= 0``). Every function takes one value or a stack on axis 0 (``(3,)`` or
``(n, 3)``, ``(3, 3)`` or ``(n, 3, 3)``, ``(4,)`` or ``(n, 4)``) and returns the same rank.
scipy's :class:`~scipy.spatial.transform.Rotation` works underneath.
"""

from __future__ import annotations

import numpy as np

from inscomp.errors import InputError

__all__ = ["euler_to_dcm", "dcm_to_euler", "euler_to_quat", "quat_to_euler", "quat_to_dcm",
           "dcm_to_quat"]


def _rotation():
    from scipy.spatial.transform import Rotation

    return Rotation


def vec3(x, name: str) -> np.ndarray:
    """``x`` as float64 with 3 components on its last axis (for the nav modules' inputs).

    Raises
    ------
    InputError
        Naming ``name`` and the shape, for another number of components.
    """
    x = np.asarray(x, dtype=np.float64)
    if x.shape[-1:] != (3,):
        raise InputError(f"Expected {name} with 3 components on the last axis, got shape "
                         f"{x.shape}")
    return x


def euler_to_dcm(rpy):
    """Direction-cosine matrix ``C_nb`` from roll, pitch, yaw.

    Parameters
    ----------
    rpy : (3,) or (n, 3) array_like
        Roll, pitch, yaw [rad] (z-y-x order).

    Returns
    -------
    (3, 3) or (n, 3, 3) ndarray
        ``C_nb = R_z(yaw) R_y(pitch) R_x(roll)``.
    """
    rpy = vec3(rpy, "rpy")
    return _rotation().from_euler("ZYX", rpy[..., ::-1]).as_matrix()


def dcm_to_euler(C_nb):
    """Roll, pitch, yaw [rad] of ``C_nb`` (inverse of :func:`euler_to_dcm`).

    Parameters
    ----------
    C_nb : (3, 3) or (n, 3, 3) array_like

    Returns
    -------
    (3,) or (n, 3) ndarray
        Roll in (-pi, pi], pitch in [-pi/2, pi/2], yaw in (-pi, pi] [rad].
    """
    C_nb = np.asarray(C_nb, dtype=np.float64)
    roll = np.arctan2(C_nb[..., 2, 1], C_nb[..., 2, 2])
    pitch = -np.arcsin(np.clip(C_nb[..., 2, 0], -1.0, 1.0))
    yaw = np.arctan2(C_nb[..., 1, 0], C_nb[..., 0, 0])
    return np.stack([roll, pitch, yaw], axis=-1)


def euler_to_quat(rpy):
    """Quaternion ``q_nb`` [w, x, y, z] from roll, pitch, yaw [rad]; ``w >= 0``.

    Parameters
    ----------
    rpy : (3,) or (n, 3) array_like

    Returns
    -------
    (4,) or (n, 4) ndarray
    """
    rpy = vec3(rpy, "rpy")
    q = _rotation().from_euler("ZYX", rpy[..., ::-1]).as_quat(canonical=True, scalar_first=True)
    return q


def quat_to_dcm(q_nb):
    """``C_nb`` of quaternions [w, x, y, z] (normalised first).

    Parameters
    ----------
    q_nb : (4,) or (n, 4) array_like

    Returns
    -------
    (3, 3) or (n, 3, 3) ndarray
    """
    q_nb = np.asarray(q_nb, dtype=np.float64)
    if q_nb.shape[-1:] != (4,):
        raise InputError(f"Expected quaternions of shape (..., 4), got shape {q_nb.shape}")
    return _rotation().from_quat(q_nb, scalar_first=True).as_matrix()


def dcm_to_quat(C_nb):
    """Quaternion [w, x, y, z] (``w >= 0``) of ``C_nb``.

    Parameters
    ----------
    C_nb : (3, 3) or (n, 3, 3) array_like

    Returns
    -------
    (4,) or (n, 4) ndarray
    """
    return _rotation().from_matrix(np.asarray(C_nb, float)).as_quat(canonical=True,
                                                                     scalar_first=True)


def quat_to_euler(q_nb):
    """Roll, pitch, yaw [rad] of quaternions [w, x, y, z].

    Parameters
    ----------
    q_nb : (4,) or (n, 4) array_like

    Returns
    -------
    (3,) or (n, 3) ndarray
    """
    return dcm_to_euler(quat_to_dcm(q_nb))
