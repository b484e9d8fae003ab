"""Scoring attitudes against a reference: BROAD's trials and inclination metric.

BROAD (Laidig et al., Data 6(7), 2021) gives ``imu_acc`` (reading ``+g`` on the axis pointing
up at rest), ``imu_gyr``, the optical ``opt_quat`` (IMU to ENU, scalar first) and the
``movement`` mask. At the edge the samples are turned FLU -> FRD; an inscomp ``q_nb`` is turned
back (:func:`inscomp.motion.orientation.q_nb_to_enu_flu`) before the paper's metric:
``q_err = q_est q_ref*``, inclination ``2 acos(sqrt(w^2 + z^2))``, RMSE [deg] over the
movement samples where the reference is finite.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from inscomp.errors import InputError

__all__ = ["BroadTrial", "broad_trials", "load_broad", "inclination_error_rad",
           "inclination_rmse_deg"]


@dataclass(frozen=True, eq=False)
class BroadTrial:
    """One BROAD trial in inscomp's frames: ``f_b``, ``omega_b`` ``(n, 3)`` body FRD [m/s^2,
    rad/s], ``dt`` [s], the reference ``q_ref`` ``(n, 4)`` (FLU to ENU, as BROAD gives it) and
    the ``movement`` mask ``(n,)``."""

    name: str
    f_b: np.ndarray
    omega_b: np.ndarray
    dt: float
    q_ref: np.ndarray
    movement: np.ndarray


def broad_trials(folder) -> list[Path]:
    """The ``NN_*.mat`` trials of a BROAD folder, sorted."""
    return sorted(Path(folder).glob("[0-9][0-9]_*.mat"))


def load_broad(path) -> BroadTrial:
    """Read one BROAD trial (MATLAB v5, ``scipy.io.loadmat``).

    Raises
    ------
    InputError
        A file that is not a BROAD trial (a missing field named).
    """
    from scipy.io import loadmat

    path = Path(path)
    d = loadmat(path, squeeze_me=True)
    for key in ("imu_acc", "imu_gyr", "opt_quat", "movement", "sampling_rate"):
        if key not in d:
            raise InputError(f"{path}: expected a BROAD trial with '{key}', got fields "
                             f"{sorted(k for k in d if not k.startswith('__'))}", path=str(path))
    flip = np.array([1.0, -1.0, -1.0])
    return BroadTrial(name=path.stem, f_b=np.ascontiguousarray(d["imu_acc"] * flip, float),
                      omega_b=np.ascontiguousarray(d["imu_gyr"] * flip, float),
                      dt=1.0 / float(d["sampling_rate"]), q_ref=np.asarray(d["opt_quat"], float),
                      movement=np.asarray(d["movement"]).astype(bool))


def inclination_error_rad(q_nb, q_ref_enu) -> np.ndarray:
    """Inclination error [rad] ``(n,)`` of ``q_nb`` (FRD to NED) against a FLU-to-ENU
    reference (heading differences do not count)."""
    from inscomp.motion.orientation import q_nb_to_enu_flu
    from inscomp.motion.vru import _conj, _qmul

    e = _qmul(q_nb_to_enu_flu(q_nb), _conj(q_ref_enu))
    return 2.0 * np.arccos(np.clip(np.sqrt(e[:, 0] ** 2 + e[:, 3] ** 2), 0.0, 1.0))


def inclination_rmse_deg(q_nb, trial: BroadTrial) -> float:
    """BROAD's inclination RMSE [deg] over the movement phase."""
    err = inclination_error_rad(q_nb, trial.q_ref)
    ok = trial.movement & np.all(np.isfinite(trial.q_ref), axis=1)
    return float(np.rad2deg(np.sqrt(np.mean(err[ok] ** 2))))
