"""Kernels of the loosely coupled error-state Kalman filter (15 to 25 states) and its smoother.

Conventions of :mod:`inscomp._kernels` apply. The nominal state is the strapdown state of
:mod:`inscomp._kernels.strapdown` (``nav``) plus the vector ``nom`` (``NOM_SIZE``) of the
other estimated quantities::

    NOM_BA  b_a (3) accelerometer bias [m/s^2]    NOM_BG  b_g (3) gyro bias [rad/s]
    NOM_SA  s_a (3) accelerometer scale factor errors [-]    NOM_SG  s_g (3) gyro [-]
    NOM_MOUNT  (2) pitch and yaw of the vehicle frame in the body frame [rad]
    NOM_ODO  odometer scale factor error [-]    NOM_TD  IMU-GNSS time offset [s]
    NOM_TDV  further latency of the GNSS velocity [s]

The increments are corrected before the mechanization as ``(dv - b_a dt) / (1 + s_a)`` and
``(dtheta - b_g dt) / (1 + s_g)`` per axis. The error state (every error = estimate - truth)
is laid out by :func:`state_layout`: always

    dx[0:15] = [dr_n (3), dv_n (3), phi (3), db_a (3), db_g (3)]

with ``dr_n = [(R_M+h) dlat, (R_N+h) cos(lat) dlon, -dh]`` [m], ``dv_n`` [m/s], ``phi``
[rad] the attitude error in n (``C_nb_est = (I - [phi x]) C_nb_true``), and optionally the
scale factors ``ds_a``, ``ds_g`` (3 each, ``--states 21``), the mounting angles ``dmount``
(2), the odometer scale factor ``dk`` (1), the time offset ``dtd`` (1) and the velocity
latency ``dtdv`` (1), in that order,
each at the index the layout gives (``-1``: absent). Dynamics ``d(dx)/dt = F dx + G w``
(``docs/navigation.md`` derives each block) is discretised on the covariance epochs as
``Phi = I + F T`` and ``Q_d = G Q G^T T``; ``P <- Phi P Phi^T + Q_d`` is evaluated block by
block using the sparsity of ``F``. With ``PRM_MOTION`` the noise of the unestimated scale
factors and misalignments is added to ``Q_d`` (:func:`motion_noise`). ``P`` is ``(ns, ns)``;
its size is the layout's.

Measurement updates (all ``y = h(x_est) - z``, Joseph's form in its expanded ``O(ns^2 m)``
version ``P - K A^T - A K^T + K S K^T`` with ``A = P H^T``, valid for any gain):

* GNSS position and velocity of the antenna (3 each), dual-antenna heading (1), each gated
  by its NIS and robustly weighted (Huber: ``R`` times ``NIS / k^2`` above ``k^2``), their
  ``R`` scaled by an on-line estimate of its size (innovation-scaled ``R``, within
  ``PRM_ADAPT_MIN`` and ``PRM_ADAPT_MAX``); a fix accepted after a run of rejections is a
  forced linear update (``PRM_REACQ_RESET`` 1.0: a reset onto the fix instead, which cuts
  the smoother);
* odometer forward speed (1) with its scale factor, at its own epochs;
* non-holonomic constraints (2: lateral and vertical velocity of the vehicle's reference
  point in the vehicle frame are zero) every ``nhc_interval`` while moving;
* while the stationary detector holds (a SHOE statistic on the corrected increments below
  its threshold and the estimated speed below a limit): zero velocity (3) and zero angular
  rate (3) updates every ``zupt_interval``, and the attitude held (the gyro increments
  replaced by the Earth's rate, and no gyro noise or gyro error terms in ``F`` and ``Q``).

Parameters ``prm`` (``PRM_SIZE`` float64): see the ``PRM_*`` names and :func:`pack_params`.
Filter scalars ``fst`` (``FST_SIZE``): see the ``FST_*`` names and :func:`new_filter_state`.
Detector window ``det`` ``(W, 6)``: the last ``W`` corrected samples ``[f_b, omega - omega_ie_b]``.

The mechanization step of :mod:`inscomp._kernels.strapdown` is inlined into :func:`run`;
numba's cache does not follow that dependency, so after editing ``strapdown.py`` remove the
cached ``eskf.*`` files under ``__pycache__`` (a fresh checkout compiles both).

GNSS and odometer status codes: 0 not used (withheld, before the IMU, or no data), 1
accepted, 2 rejected by the NIS gate, 3 accepted after a run of rejections longer than the
reset time (re-acquisition), 4 used to set the heading, 5 accepted with its ``R`` inflated by
the robust weight.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from inscomp._kernels.strapdown import NAV_PVA_SIZE, quat_dcm, quat_mul, quat_normalize, rotvec_quat
from inscomp._kernels.strapdown import step as _mech_step
from inscomp.constants import (
    GAMMA_E,
    K_SOMIGLIANA,
    M_RATIO,
    OMEGA_IE,
    WGS84_A,
    WGS84_E2,
    WGS84_F,
)

# ---------------------------------------------------------------------------------------
# Layouts
# ---------------------------------------------------------------------------------------

#: Size of the core error state, the largest layout, and the first index of each core block.
NS = 15
NS_MAX = 26
ERR_POS, ERR_VEL, ERR_ATT, ERR_BA, ERR_BG = 0, 3, 6, 9, 12
#: Nominal extra states ``nom`` (the layout above).
NOM_BA, NOM_BG, NOM_SA, NOM_SG, NOM_MOUNT, NOM_ODO, NOM_TD, NOM_TDV = 0, 3, 6, 9, 12, 14, 15, 16
NOM_SIZE = 17
#: Sensor biases within ``nom``: ``b_a`` from ``BIAS_A``, ``b_g`` from ``BIAS_G``.
BIAS_A, BIAS_G, BIAS_SIZE = 0, 3, 6

PRM_SIZE = 104
#: First entry of each field of ``prm`` (three entries where a triad is meant).
PRM_LEVER, PRM_ACC_PSD, PRM_GYR_PSD, PRM_ACC_BIAS_F, PRM_ACC_BIAS_PSD = 0, 3, 6, 9, 12
PRM_GYR_BIAS_F, PRM_GYR_BIAS_PSD, PRM_GATE_POS, PRM_GATE_VEL, PRM_COV_INTERVAL = 15, 18, 21, 22, 23
PRM_CONING, PRM_SCULLING, PRM_YAW_SD, PRM_GATE_RESET, PRM_USE_VEL = 24, 25, 27, 28, 29
#: Layout indices (-1: absent) and the size of the error state.
PRM_NS, PRM_IX_SA, PRM_IX_SG, PRM_IX_MOUNT, PRM_IX_ODO, PRM_IX_TD = 30, 31, 32, 33, 34, 35
#: Scale factors: F diagonals (-1/tau) and PSDs (3 each); PSDs of mount, odometer, offset.
PRM_SA_F, PRM_SA_PSD, PRM_SG_F, PRM_SG_PSD = 36, 39, 42, 45
PRM_MOUNT_PSD, PRM_ODO_PSD, PRM_TD_PSD = 48, 49, 50
#: Non-holonomic constraints: on, variances of the lateral and vertical velocity
#: [m^2/s^2], interval [s], lever arm from the IMU to the vehicle's reference point (3) [m].
PRM_NHC, PRM_NHC_VAR_Y, PRM_NHC_VAR_Z, PRM_NHC_INTERVAL, PRM_AXLE = 51, 52, 53, 54, 55
#: Zero-velocity detector and updates: on, window [samples], threshold, sigma_a^2
#: [m^2/s^4], sigma_g^2 [rad^2/s^2] (one sample's noise), largest speed [m/s], ZUPT variance
#: [m^2/s^2], ZARU noise PSD [rad^2/s], interval [s].
PRM_ZUPT, PRM_DET_W, PRM_DET_GAMMA, PRM_DET_SA2, PRM_DET_SG2, PRM_ZUPT_VMAX = 58, 59, 60, 61, 62, 63
PRM_ZUPT_VAR, PRM_ZARU_PSD, PRM_ZUPT_INTERVAL = 64, 65, 66
#: Gates (chi-square values, 0: none) of heading, odometer, NHC, ZUPT.
PRM_GATE_HEAD, PRM_GATE_ODO, PRM_GATE_NHC, PRM_GATE_ZUPT = 67, 68, 69, 70
#: Robust weighting: Huber thresholds k^2 for 1, 2 and 3 dof (0: off); innovation-scaled R:
#: forgetting time [s] (0: off), largest scale.
PRM_HUBER_1, PRM_HUBER_2, PRM_HUBER_3, PRM_ADAPT_TAU, PRM_ADAPT_MAX = 71, 72, 73, 74, 75
#: Hold the attitude while stationary (1.0).
PRM_HOLD = 76
#: Velocity latency state index, its PSD [s^2/s]; largest body rate at which a course may
#: set the heading [rad/s]; clip of one normalised squared innovation in the R estimate;
#: re-acquire at once a rejected fix that follows the previous rejected one (1.0).
PRM_IX_TDV, PRM_TDV_PSD, PRM_COURSE_MAX_RATE, PRM_ADAPT_CLIP, PRM_REACQ = 77, 78, 79, 80, 81
#: Smallest scale of an innovation-scaled R; chi-square medians for 1, 2, 3 dof.
PRM_ADAPT_MIN, PRM_CHI2_MED = 82, 83
#: Turn the tilt covariance with a heading reset (1.0).
PRM_TURN_TILT = 86
#: Re-acquire a fix far outside the gate by a reset of position or velocity onto it, a cut
#: of the smoother (1.0); 0.0: by a forced linear update (the smoother runs through it).
PRM_REACQ_RESET = 87
#: Motion-dependent process noise of the errors the filter does not estimate (1.0: on):
#: variances per axis of the accelerometer's scale factor, its misalignment, the gyro's
#: scale factor and its misalignment [-] (3 each; :func:`pack_params` takes their 1-sigma),
#: and the correlation time [s] of the white-noise equivalent (0: the covariance interval
#: itself). See :func:`motion_noise`.
PRM_MOTION, PRM_MOT_SF_A, PRM_MOT_MIS_A, PRM_MOT_SF_G, PRM_MOT_MIS_G, PRM_MOT_TAU = \
    88, 89, 92, 95, 98, 101

FST_SIZE = 72
#: Entries of ``fst``.
FST_T_COV, FST_YAW_PENDING, FST_REJ_POS, FST_REJ_VEL, FST_STEPS, FST_NEXT_GNSS = 0, 1, 2, 3, 4, 5
FST_SUM_F, FST_RATE, FST_T_IMU, FST_NODES = 6, 9, 12, 13
#: Sums over the covariance interval of the corrected increments (body frame, 3 each).
FST_SUM_DV, FST_SUM_DTH = 14, 17
FST_NEXT_ODO, FST_REJ_HEAD, FST_REJ_ODO, FST_T_NHC, FST_T_ZUPT = 20, 21, 22, 23, 24
#: Detector: stationary now, samples in the window, next slot, window sums [sum f (3),
#: sum |f|^2, sum w (3), sum |w|^2] (``w`` the corrected rate minus the Earth's rate).
FST_STILL, FST_DET_N, FST_DET_POS, FST_DET_S = 25, 26, 27, 28
#: Sum of the corrected gyro increments while stationary since the last ZARU, and its time.
FST_ZW, FST_ZT = 36, 39
#: Innovation-scaled R: scales of position, velocity, heading, odometer.
FST_LAM_POS, FST_LAM_VEL, FST_LAM_HEAD, FST_LAM_ODO = 40, 41, 42, 43
#: Local gravity [m/s^2] (detector), updated on covariance epochs.
FST_GRAV = 44
#: Time of the last update of each scaled R (position, velocity, heading, odometer).
FST_T_LAM = 45
#: Variances of the detector's mean terms from the filter's covariance: specific force
#: [m^2/s^4] (accelerometer bias and scale, tilt times g) and rate [rad^2/s^2] (gyro bias).
FST_DET_VA, FST_DET_VG = 49, 50
#: Observations taken so far by each scaled R (position, velocity, heading, odometer).
FST_N_LAM = 51
#: The last rejected position and velocity innovations and their S diagonals (3 each).
FST_YREJ_POS, FST_SREJ_POS, FST_YREJ_VEL, FST_SREJ_VEL = 55, 58, 61, 64

#: Per GNSS epoch: innovations and S diagonals of position (3), velocity (3) and heading (1)
#: ``(m, GNSS_SIZE)``; NIS, status and robust R factor of position, velocity, heading
#: ``(m, GNSS_KINDS)``.
GNSS_SIZE, GNSS_KINDS = 7, 3
#: Per node: NIS of the constraint updates ``(cap, CNIS_SIZE)``: NHC, ZUPT, ZARU.
CNIS_NHC, CNIS_ZUPT, CNIS_ZARU, CNIS_SIZE = 0, 1, 2, 3
#: Per node: the upper triangles (00, 01, 02, 11, 12, 22) of the position and velocity
#: covariance blocks ``(cap, COV_SIZE)`` [m^2, m^2/s^2].
COV_POS, COV_VEL, COV_SIZE = 0, 6, 12
FLAG_POS, FLAG_VEL, FLAG_POS_REJ, FLAG_VEL_REJ, FLAG_YAW, FLAG_CUT, FLAG_PENDING = \
    1, 2, 4, 8, 16, 32, 64
FLAG_HEAD, FLAG_ODO, FLAG_NHC, FLAG_STILL, FLAG_ZUPT = 128, 256, 512, 1024, 2048
#: Status codes of GNSS and odometer epochs.
ST_UNUSED, ST_OK, ST_REJ, ST_FORCED, ST_YAW, ST_WEIGHTED = 0, 1, 2, 3, 4, 5


class StateLayout(NamedTuple):
    """Where each block of the error state starts (``-1``: absent) and its size ``ns``."""

    ns: int
    sa: int
    sg: int
    mount: int
    odo: int
    td: int
    tdv: int = -1

    def names(self) -> tuple:
        """Names of the error states, in order."""
        out = ["dr_n", "dr_e", "dr_d", "dv_n", "dv_e", "dv_d", "phi_n", "phi_e", "phi_d",
               "dba_x", "dba_y", "dba_z", "dbg_x", "dbg_y", "dbg_z"]
        if self.sa >= 0:
            out += ["dsa_x", "dsa_y", "dsa_z", "dsg_x", "dsg_y", "dsg_z"]
        if self.mount >= 0:
            out += ["dmount_pitch", "dmount_yaw"]
        if self.odo >= 0:
            out += ["dodo_scale"]
        if self.td >= 0:
            out += ["dtime_offset"]
        if self.tdv >= 0:
            out += ["dvel_latency"]
        return tuple(out)


def state_layout(*, scale_factors: bool = False, mount: bool = False, odometer: bool = False,
                 time_offset: bool = False, velocity_latency: bool = False) -> StateLayout:
    """The error-state layout with the optional blocks asked for (15 to 26 states)."""
    n = NS
    sa = sg = mt = od = td = tdv = -1
    if scale_factors:
        sa, sg, n = n, n + 3, n + 6
    if mount:
        mt, n = n, n + 2
    if odometer:
        od, n = n, n + 1
    if time_offset:
        td, n = n, n + 1
    if velocity_latency:
        tdv, n = n, n + 1
    return StateLayout(n, sa, sg, mt, od, td, tdv)


def pack_params(*, lever_arm_b, accel_psd, gyro_psd, accel_bias_f, accel_bias_psd, gyro_bias_f,
                gyro_bias_psd, gate_pos: float, gate_vel: float, cov_interval_s: float,
                coning: bool, sculling: bool, yaw_sd: float, gate_reset_s: float,
                use_velocity: bool, layout: StateLayout | None = None, sa_f=0.0, sa_psd=0.0,
                sg_f=0.0, sg_psd=0.0, mount_psd: float = 0.0, odo_psd: float = 0.0,
                td_psd: float = 0.0, nhc: bool = False, nhc_var=(0.01, 0.01),
                nhc_interval_s: float = 0.1, axle_b=(0.0, 0.0, 0.0), zupt: bool = False,
                det_window: int = 1, det_gamma: float = 0.0, det_sigma_a: float = 1.0,
                det_sigma_g: float = 1.0, zupt_vmax: float = 0.0, zupt_var: float = 1e-4,
                zaru_psd: float = 1e-8, zupt_interval_s: float = 0.1, gate_head: float = 0.0,
                gate_odo: float = 0.0, gate_nhc: float = 0.0, gate_zupt: float = 0.0,
                huber=(0.0, 0.0, 0.0), adapt_tau_s: float = 0.0, adapt_max: float = 1.0,
                hold_attitude: bool = True, tdv_psd: float = 0.0,
                course_max_rate: float = 1e9, adapt_clip: float = 6.63,
                reacquire_consistent: bool = False, adapt_min: float = 1.0,
                turn_tilt: bool = True, reacquire_reset: bool = False,
                motion_sf_a=0.0, motion_mis_a=0.0, motion_sf_g=0.0, motion_mis_g=0.0,
                motion_tau_s: float = 0.0) -> np.ndarray:
    """``prm`` from its fields (units in the ``PRM_*`` comments; a triad takes a scalar or
    three values)."""
    lay = layout or state_layout()
    prm = np.zeros(PRM_SIZE)
    for start, value in ((PRM_LEVER, lever_arm_b), (PRM_ACC_PSD, accel_psd),
                         (PRM_GYR_PSD, gyro_psd), (PRM_ACC_BIAS_F, accel_bias_f),
                         (PRM_ACC_BIAS_PSD, accel_bias_psd), (PRM_GYR_BIAS_F, gyro_bias_f),
                         (PRM_GYR_BIAS_PSD, gyro_bias_psd), (PRM_SA_F, sa_f),
                         (PRM_SA_PSD, sa_psd), (PRM_SG_F, sg_f), (PRM_SG_PSD, sg_psd),
                         (PRM_AXLE, axle_b)):
        prm[start:start + 3] = value
    prm[PRM_GATE_POS], prm[PRM_GATE_VEL] = gate_pos, gate_vel
    prm[PRM_COV_INTERVAL] = cov_interval_s
    prm[PRM_CONING], prm[PRM_SCULLING] = float(coning), float(sculling)
    prm[PRM_YAW_SD], prm[PRM_GATE_RESET] = yaw_sd, gate_reset_s
    prm[PRM_USE_VEL] = float(use_velocity)
    prm[PRM_NS], prm[PRM_IX_SA], prm[PRM_IX_SG] = lay.ns, lay.sa, lay.sg
    prm[PRM_IX_MOUNT], prm[PRM_IX_ODO], prm[PRM_IX_TD] = lay.mount, lay.odo, lay.td
    prm[PRM_MOUNT_PSD], prm[PRM_ODO_PSD], prm[PRM_TD_PSD] = mount_psd, odo_psd, td_psd
    prm[PRM_NHC] = float(nhc)
    prm[PRM_NHC_VAR_Y], prm[PRM_NHC_VAR_Z] = nhc_var
    prm[PRM_NHC_INTERVAL] = nhc_interval_s
    prm[PRM_ZUPT], prm[PRM_DET_W], prm[PRM_DET_GAMMA] = float(zupt), det_window, det_gamma
    prm[PRM_DET_SA2], prm[PRM_DET_SG2] = det_sigma_a ** 2, det_sigma_g ** 2
    prm[PRM_ZUPT_VMAX], prm[PRM_ZUPT_VAR], prm[PRM_ZARU_PSD] = zupt_vmax, zupt_var, zaru_psd
    prm[PRM_ZUPT_INTERVAL] = zupt_interval_s
    prm[PRM_GATE_HEAD], prm[PRM_GATE_ODO] = gate_head, gate_odo
    prm[PRM_GATE_NHC], prm[PRM_GATE_ZUPT] = gate_nhc, gate_zupt
    prm[PRM_HUBER_1], prm[PRM_HUBER_2], prm[PRM_HUBER_3] = huber
    prm[PRM_ADAPT_TAU], prm[PRM_ADAPT_MAX] = adapt_tau_s, adapt_max
    prm[PRM_HOLD] = float(hold_attitude)
    prm[PRM_IX_TDV], prm[PRM_TDV_PSD] = lay.tdv, tdv_psd
    prm[PRM_COURSE_MAX_RATE], prm[PRM_ADAPT_CLIP] = course_max_rate, adapt_clip
    prm[PRM_REACQ] = float(reacquire_consistent)
    prm[PRM_ADAPT_MIN] = adapt_min
    prm[PRM_TURN_TILT] = float(turn_tilt)
    prm[PRM_REACQ_RESET] = float(reacquire_reset)
    mot = False
    for start, value in ((PRM_MOT_SF_A, motion_sf_a), (PRM_MOT_MIS_A, motion_mis_a),
                         (PRM_MOT_SF_G, motion_sf_g), (PRM_MOT_MIS_G, motion_mis_g)):
        prm[start:start + 3] = np.square(value)
        mot = mot or bool(np.any(prm[start:start + 3] > 0.0))
    prm[PRM_MOTION] = float(mot)
    prm[PRM_MOT_TAU] = motion_tau_s
    # chi-square medians of 1, 2 and 3 dof
    prm[PRM_CHI2_MED], prm[PRM_CHI2_MED + 1], prm[PRM_CHI2_MED + 2] = \
        0.454936423119572, 1.386294361119891, 2.365973884375338
    return prm


def new_filter_state(time0: float, yaw_known: bool, *, nav=None, P=None,
                     prm=None) -> np.ndarray:
    """A fresh ``fst`` at ``time0`` [s]; without ``yaw_known`` the heading waits for a course.
    With the initial ``nav``, ``P`` and ``prm`` the stationary detector's gravity and
    nuisance variances are set for the first samples (else from the first node on)."""
    fst = np.zeros(FST_SIZE)
    fst[FST_T_COV] = fst[FST_T_IMU] = time0
    fst[FST_YAW_PENDING] = 0.0 if yaw_known else 1.0
    fst[FST_REJ_POS] = fst[FST_REJ_VEL] = fst[FST_REJ_HEAD] = fst[FST_REJ_ODO] = -1.0
    fst[FST_T_NHC] = fst[FST_T_ZUPT] = time0
    fst[FST_LAM_POS] = fst[FST_LAM_VEL] = fst[FST_LAM_HEAD] = fst[FST_LAM_ODO] = 1.0
    if nav is not None:
        fst[FST_GRAV] = _gravity(float(nav[0]), float(nav[2]))
        if P is not None and prm is not None:
            _det_variances(fst, np.ascontiguousarray(P, dtype=np.float64), prm)
    return fst


def new_nominal(bias_accel=(0.0, 0.0, 0.0), bias_gyro=(0.0, 0.0, 0.0), *,
                scale_accel=(0.0, 0.0, 0.0), scale_gyro=(0.0, 0.0, 0.0), mount=(0.0, 0.0),
                odo_scale: float = 0.0, time_offset: float = 0.0,
                velocity_latency: float = 0.0) -> np.ndarray:
    """A ``nom`` from its fields (units in the layout above)."""
    nom = np.zeros(NOM_SIZE)
    nom[NOM_BA:NOM_BA + 3] = bias_accel
    nom[NOM_BG:NOM_BG + 3] = bias_gyro
    nom[NOM_SA:NOM_SA + 3] = scale_accel
    nom[NOM_SG:NOM_SG + 3] = scale_gyro
    nom[NOM_MOUNT:NOM_MOUNT + 2] = mount
    nom[NOM_ODO] = odo_scale
    nom[NOM_TD] = time_offset
    nom[NOM_TDV] = velocity_latency
    return nom


def new_detector(window: int) -> np.ndarray:
    """The detector's window ``det`` for ``window`` samples."""
    return np.zeros((max(1, int(window)), 6))


class RunOutputs(NamedTuple):
    """The output arrays of :func:`run` for ``cap`` nodes, ``m`` GNSS epochs, ``k``
    odometer epochs and ``ns`` error states (made by :meth:`new`): per node the time [s],
    position, velocity and attitude ``(cap, NAV_PVA_SIZE)`` in the layout of ``nav``, the
    1-sigma of the error state ``(cap, ns)``, the nominal extra states ``(cap, NOM_SIZE)``,
    the flags, the NIS of the constraints ``(cap, CNIS_SIZE)`` and the position and
    velocity covariance blocks ``(cap, COV_SIZE)``; per GNSS epoch the
    innovations ``(m, GNSS_SIZE)``, the NIS, status and robust factor ``(m, GNSS_KINDS)``
    and the innovation variances ``(m, GNSS_SIZE)``; per odometer epoch the innovation, NIS
    and status ``(k,)``; for the smoother (one dummy node unless stored) the prior and
    posterior covariances, the transition matrices ``(cap, ns, ns)`` and the corrections
    ``(cap, ns)``."""

    time: np.ndarray
    nav: np.ndarray
    sd: np.ndarray
    nom: np.ndarray
    flag: np.ndarray
    cnis: np.ndarray
    cov: np.ndarray
    innov: np.ndarray
    nis: np.ndarray
    status: np.ndarray
    rfac: np.ndarray
    sdiag: np.ndarray
    o_innov: np.ndarray
    o_nis: np.ndarray
    o_status: np.ndarray
    P_prior: np.ndarray
    P_post: np.ndarray
    Phi: np.ndarray
    dx: np.ndarray

    @classmethod
    def new(cls, cap: int, m: int, store: bool, ns: int = NS, k: int = 0,
            alloc=np.empty) -> RunOutputs:
        """Fresh outputs; ``alloc(shape)`` makes the smoother's arrays (``np.empty``, or a
        function giving memory-mapped arrays)."""
        s = cap if store else 1
        return cls(np.empty(cap), np.empty((cap, NAV_PVA_SIZE)), np.empty((cap, ns)),
                   np.empty((cap, NOM_SIZE)), np.zeros(cap, dtype=np.int64),
                   np.full((cap, CNIS_SIZE), np.nan), np.empty((cap, COV_SIZE)),
                   np.full((m, GNSS_SIZE), np.nan), np.full((m, GNSS_KINDS), np.nan),
                   np.zeros((m, GNSS_KINDS), dtype=np.int64), np.full((m, GNSS_KINDS), np.nan),
                   np.full((m, GNSS_SIZE), np.nan), np.full(k, np.nan), np.full(k, np.nan),
                   np.zeros(k, dtype=np.int64),
                   alloc((s, ns, ns)), alloc((s, ns, ns)), alloc((s, ns, ns)), alloc((s, ns)))

    def node_arrays(self):
        """The per-node arrays, in order (what a chunk of a run adds)."""
        return (self.time, self.nav, self.sd, self.nom, self.flag, self.cnis, self.cov)

    def gnss_arrays(self):
        return (self.innov, self.nis, self.status, self.rfac, self.sdiag)

    def odo_arrays(self):
        return (self.o_innov, self.o_nis, self.o_status)

    def store_arrays(self):
        return (self.P_prior, self.P_post, self.Phi, self.dx)


def error_blocks(e: np.ndarray):
    """``(dr_n, dv_n, phi, db)`` views of error states ``(..., ns)``: position [m],
    velocity [m/s], attitude [rad] ``(..., 3)`` and the biases ``(..., BIAS_SIZE)`` in the
    order of ``bias``."""
    return (e[..., ERR_POS:ERR_POS + 3], e[..., ERR_VEL:ERR_VEL + 3], e[..., ERR_ATT:ERR_ATT + 3],
            e[..., ERR_BA:ERR_BA + BIAS_SIZE])


def error_to_nominal(layout: StateLayout):
    """Pairs ``(error index, nom index)`` of the estimated extra states beyond attitude:
    the error of ``nom[j]`` is ``dx[i]`` (biases, and the optional blocks present)."""
    pairs = [(ERR_BA + i, NOM_BA + i) for i in range(6)]
    if layout.sa >= 0:
        pairs += [(layout.sa + i, NOM_SA + i) for i in range(3)]
        pairs += [(layout.sg + i, NOM_SG + i) for i in range(3)]
    if layout.mount >= 0:
        pairs += [(layout.mount + i, NOM_MOUNT + i) for i in range(2)]
    if layout.odo >= 0:
        pairs.append((layout.odo, NOM_ODO))
    if layout.td >= 0:
        pairs.append((layout.td, NOM_TD))
    if layout.tdv >= 0:
        pairs.append((layout.tdv, NOM_TDV))
    return tuple(pairs)


# WGS84 from inscomp.constants: numba reads module globals as compile-time constants
_A, _F, _E2, _OMEGA = WGS84_A, WGS84_F, WGS84_E2, OMEGA_IE
_GE, _KS, _M = GAMMA_E, K_SOMIGLIANA, M_RATIO


@njit(cache=True, inline="always")
def _radii(lat):
    s = math.sin(lat)
    w = 1.0 - _E2 * s * s
    sw = math.sqrt(w)
    return _A * (1.0 - _E2) / (w * sw), _A / sw


@njit(cache=True, inline="always")
def _dgdh(lat, h):
    s2 = math.sin(lat) ** 2
    g0 = _GE * (1.0 + _KS * s2) / math.sqrt(1.0 - _E2 * s2)
    return g0 * (-2.0 / _A * (1.0 + _F + _M - 2.0 * _F * s2) + 6.0 * h / (_A * _A))


@njit(cache=True, inline="always")
def _gravity(lat, h):
    s2 = math.sin(lat) ** 2
    g0 = _GE * (1.0 + _KS * s2) / math.sqrt(1.0 - _E2 * s2)
    return g0 * (1.0 - 2.0 / _A * (1.0 + _F + _M - 2.0 * _F * s2) * h + 3.0 * h * h / (_A * _A))


@njit(cache=True, inline="always")
def _skew(v0, v1, v2, M):
    M[0, 0] = 0.0
    M[0, 1] = -v2
    M[0, 2] = v1
    M[1, 0] = v2
    M[1, 1] = 0.0
    M[1, 2] = -v0
    M[2, 0] = -v1
    M[2, 1] = v0
    M[2, 2] = 0.0


# ---------------------------------------------------------------------------------------
# Propagation
# ---------------------------------------------------------------------------------------

@njit(cache=True)
def build_F(nav, f_n, C, f_b, w_b, prm, hold, Fb, dd):
    """Blocks of ``F``: ``Fb`` (11, 3, 3) = [rr, vr, vv, vphi, v_ba, phir, phiv, phiphi,
    phi_bg, v_sa, phi_sg], ``dd`` (>= ns - 9,) the diagonal of the rows from 9 on (biases,
    scale factors, the rest). ``f_n`` (3,) specific force in n [m/s^2], ``f_b``, ``w_b``
    (3,) mean corrected specific force and rate in b; ``hold``: attitude held (no gyro
    terms)."""
    lat, h = nav[0], nav[2]
    vn, ve, vd = nav[3], nav[4], nav[5]
    R_M, R_N = _radii(lat)
    rm = 1.0 / (R_M + h)
    rn = 1.0 / (R_N + h)
    sl, cl = math.sin(lat), math.cos(lat)
    tl = sl / cl
    sec2 = 1.0 / (cl * cl)
    W = _OMEGA
    for i in range(11):
        for j in range(3):
            for k in range(3):
                Fb[i, j, k] = 0.0
    # rr
    Fb[0, 0, 0] = -vd * rm
    Fb[0, 0, 2] = vn * rm
    Fb[0, 1, 0] = ve * tl * rm
    Fb[0, 1, 1] = -(vd * rn + vn * tl * rm)
    Fb[0, 1, 2] = ve * rn
    # vr
    Fb[1, 0, 0] = (-2.0 * W * cl * ve - ve * ve * sec2 * rn) * rm
    Fb[1, 1, 0] = (2.0 * W * (cl * vn - sl * vd) + vn * ve * sec2 * rn) * rm
    Fb[1, 2, 0] = (2.0 * W * sl * ve) * rm
    Fb[1, 0, 2] = vn * vd * rm * rm - ve * ve * tl * rn * rn
    Fb[1, 1, 2] = ve * vd * rn * rn + vn * ve * tl * rn * rn
    Fb[1, 2, 2] = -ve * ve * rn * rn - vn * vn * rm * rm - _dgdh(lat, h)
    # vv
    Fb[2, 0, 0] = vd * rm
    Fb[2, 0, 1] = -2.0 * W * sl - 2.0 * ve * tl * rn
    Fb[2, 0, 2] = vn * rm
    Fb[2, 1, 0] = 2.0 * W * sl + ve * tl * rn
    Fb[2, 1, 1] = (vd + vn * tl) * rn
    Fb[2, 1, 2] = 2.0 * W * cl + ve * rn
    Fb[2, 2, 0] = -2.0 * vn * rm
    Fb[2, 2, 1] = -2.0 * W * cl - 2.0 * ve * rn
    # v phi = [f_n x]
    _skew(f_n[0], f_n[1], f_n[2], Fb[3])
    # v ba = -C ; phi bg = +C ; v sa = -C diag(f_b) ; phi sg = +C diag(w_b)
    for j in range(3):
        for k in range(3):
            Fb[4, j, k] = -C[j, k]
            Fb[9, j, k] = -C[j, k] * f_b[k]
            if not hold:
                Fb[8, j, k] = C[j, k]
                Fb[10, j, k] = C[j, k] * w_b[k]
    # phi r
    Fb[5, 0, 0] = -W * sl * rm
    Fb[5, 2, 0] = (-W * cl - ve * sec2 * rn) * rm
    Fb[5, 0, 2] = ve * rn * rn
    Fb[5, 1, 2] = -vn * rm * rm
    Fb[5, 2, 2] = -ve * tl * rn * rn
    # phi v
    Fb[6, 0, 1] = rn
    Fb[6, 1, 0] = -rm
    Fb[6, 2, 1] = -tl * rn
    # phi phi = -[omega_in x]
    w0 = W * cl + ve * rn
    w1 = -vn * rm
    w2 = -W * sl - ve * tl * rn
    _skew(-w0, -w1, -w2, Fb[7])
    for j in range(dd.shape[0]):
        dd[j] = 0.0
    for j in range(3):
        dd[j] = prm[PRM_ACC_BIAS_F + j]
        dd[3 + j] = prm[PRM_GYR_BIAS_F + j]
    isa = int(prm[PRM_IX_SA])
    if isa >= 0:
        isg = int(prm[PRM_IX_SG])
        for j in range(3):
            dd[isa - 9 + j] = prm[PRM_SA_F + j]
            dd[isg - 9 + j] = prm[PRM_SG_F + j]


@njit(cache=True, inline="always")
def _rows_add(out, r0, Fblk, X, c0, T, ncol):
    """out[r0:r0+3, :ncol] += T * Fblk @ X[c0:c0+3, :ncol]"""
    a00, a01, a02 = T * Fblk[0, 0], T * Fblk[0, 1], T * Fblk[0, 2]
    a10, a11, a12 = T * Fblk[1, 0], T * Fblk[1, 1], T * Fblk[1, 2]
    a20, a21, a22 = T * Fblk[2, 0], T * Fblk[2, 1], T * Fblk[2, 2]
    for j in range(ncol):
        x0 = X[c0, j]
        x1 = X[c0 + 1, j]
        x2 = X[c0 + 2, j]
        out[r0, j] += a00 * x0 + a01 * x1 + a02 * x2
        out[r0 + 1, j] += a10 * x0 + a11 * x1 + a12 * x2
        out[r0 + 2, j] += a20 * x0 + a21 * x1 + a22 * x2


@njit(cache=True)
def phi_times(Fb, dd, T, X, out, isa=-1, isg=-1):
    """``out = (I + F T) X`` for X (ns, ncol), using the block sparsity of F (``isa``,
    ``isg``: first rows of the scale factors, -1 without)."""
    ns = X.shape[0]
    n = X.shape[1]
    for i in range(ns):
        for j in range(n):
            out[i, j] = X[i, j]
    # r rows: F_rr dr + dv
    _rows_add(out, 0, Fb[0], X, 0, T, n)
    for i in range(3):
        for j in range(n):
            out[i, j] += T * X[3 + i, j]
    # v rows
    _rows_add(out, 3, Fb[1], X, 0, T, n)
    _rows_add(out, 3, Fb[2], X, 3, T, n)
    _rows_add(out, 3, Fb[3], X, 6, T, n)
    _rows_add(out, 3, Fb[4], X, 9, T, n)
    # phi rows
    _rows_add(out, 6, Fb[5], X, 0, T, n)
    _rows_add(out, 6, Fb[6], X, 3, T, n)
    _rows_add(out, 6, Fb[7], X, 6, T, n)
    _rows_add(out, 6, Fb[8], X, 12, T, n)
    if isa >= 0:
        _rows_add(out, 3, Fb[9], X, isa, T, n)
        _rows_add(out, 6, Fb[10], X, isg, T, n)
    # rows from 9: diagonal
    for i in range(9, ns):
        a = T * dd[i - 9]
        if a != 0.0:
            for j in range(n):
                out[i, j] += a * X[i, j]


@njit(cache=True, inline="always")
def _dot3(B, j, W, i, c0):
    return B[j, 0] * W[i, c0] + B[j, 1] * W[i, c0 + 1] + B[j, 2] * W[i, c0 + 2]


@njit(cache=True)
def _times_phi_t_sym(Fb, dd, T, W, P, isa, isg):
    """``P = W (I + F T)^T``, upper triangle computed and mirrored (the result of
    ``Phi P Phi^T`` is symmetric)."""
    ns = P.shape[0]
    sf = isa >= 0
    for i in range(ns):
        for j in range(i, ns):
            if j < 3:
                s = _dot3(Fb[0], j, W, i, 0) + W[i, 3 + j]
            elif j < 6:
                r = j - 3
                s = (_dot3(Fb[1], r, W, i, 0) + _dot3(Fb[2], r, W, i, 3)
                     + _dot3(Fb[3], r, W, i, 6) + _dot3(Fb[4], r, W, i, 9))
                if sf:
                    s += _dot3(Fb[9], r, W, i, isa)
            elif j < 9:
                r = j - 6
                s = (_dot3(Fb[5], r, W, i, 0) + _dot3(Fb[6], r, W, i, 3)
                     + _dot3(Fb[7], r, W, i, 6) + _dot3(Fb[8], r, W, i, 12))
                if sf:
                    s += _dot3(Fb[10], r, W, i, isg)
            else:
                s = dd[j - 9] * W[i, j]
            v = W[i, j] + T * s
            P[i, j] = v
            P[j, i] = v


@njit(cache=True)
def propagate_cov(P, Fb, dd, T, C, prm, W1, Phi, store_phi, hold):
    """``P <- Phi P Phi^T + Q_d`` over ``T`` seconds; ``W1`` (ns, ns) scratch. ``hold``:
    no gyro noise (attitude held while stationary).

    If ``store_phi``, ``Phi`` (ns, ns) receives ``I + F T`` (for the smoother)."""
    ns = P.shape[0]
    isa = int(prm[PRM_IX_SA])
    isg = int(prm[PRM_IX_SG])
    phi_times(Fb, dd, T, P, W1, isa, isg)          # W1 = Phi P
    _times_phi_t_sym(Fb, dd, T, W1, P, isa, isg)   # P = W1 Phi^T, symmetric
    # Q_d = G Q G^T T: velocity and attitude noise rotated to n, the rest diagonal
    for blk in range(1 if hold else 2):
        o = 3 + 3 * blk
        q0 = prm[PRM_ACC_PSD + 3 * blk]
        q1 = prm[PRM_ACC_PSD + 1 + 3 * blk]
        q2 = prm[PRM_ACC_PSD + 2 + 3 * blk]
        for i in range(3):
            for j in range(i, 3):
                q = T * (C[i, 0] * q0 * C[j, 0] + C[i, 1] * q1 * C[j, 1] + C[i, 2] * q2 * C[j, 2])
                P[o + i, o + j] += q
                if j != i:
                    P[o + j, o + i] += q
    for i in range(3):
        P[9 + i, 9 + i] += T * prm[PRM_ACC_BIAS_PSD + i]
        P[12 + i, 12 + i] += T * prm[PRM_GYR_BIAS_PSD + i]
    if isa >= 0:
        for i in range(3):
            P[isa + i, isa + i] += T * prm[PRM_SA_PSD + i]
            P[isg + i, isg + i] += T * prm[PRM_SG_PSD + i]
    im = int(prm[PRM_IX_MOUNT])
    if im >= 0:
        P[im, im] += T * prm[PRM_MOUNT_PSD]
        P[im + 1, im + 1] += T * prm[PRM_MOUNT_PSD]
    io = int(prm[PRM_IX_ODO])
    if io >= 0:
        P[io, io] += T * prm[PRM_ODO_PSD]
    it = int(prm[PRM_IX_TD])
    if it >= 0:
        P[it, it] += T * prm[PRM_TD_PSD]
    iv = int(prm[PRM_IX_TDV])
    if iv >= 0:
        P[iv, iv] += T * prm[PRM_TDV_PSD]
    if store_phi:
        for i in range(ns):
            for j in range(ns):
                Phi[i, j] = 1.0 if i == j else 0.0
        phi_times(Fb, dd, T, Phi.copy(), Phi, isa, isg)


@njit(cache=True)
def motion_noise(P, T, C, f_b, w_b, prm, hold):
    """``P += Q_m``: the process noise of the scale-factor and misalignment errors the
    filter does not estimate, over ``T`` seconds of mean corrected specific force ``f_b``
    [m/s^2] and rate ``w_b`` [rad/s] (body frame, (3,) each). ``hold``: attitude held (no
    gyro term).

    An unestimated scale factor ``s_i`` and misalignments ``m_ij`` (independent, 1-sigma
    ``sigma_s``, ``sigma_m`` of the profile) err axis ``i`` of a sensor reading ``x`` by
    ``s_i x_i + sum_{j != i} m_ij x_j``, of variance ``v_i = sigma_s,i^2 x_i^2 +
    sigma_m,i^2 (|x|^2 - x_i^2)``, uncorrelated between axes. As a white noise of the same
    variance over the correlation time ``tau`` (``PRM_MOT_TAU``; 0: ``tau = T``, each
    covariance interval an independent draw, i.e. ``(sigma |dtheta|)^2`` per interval) its
    density is ``v_i tau``, added like the sensor's white noise: ``Q_m = T tau C diag(v)
    C^T`` to the velocity (accelerometer) and attitude (gyro) blocks."""
    tc = prm[PRM_MOT_TAU]
    if tc <= 0.0:
        tc = T
    for blk in range(1 if hold else 2):
        o = 3 + 3 * blk
        sf = PRM_MOT_SF_A + 6 * blk
        mi = PRM_MOT_MIS_A + 6 * blk
        x0 = f_b[0] if blk == 0 else w_b[0]
        x1 = f_b[1] if blk == 0 else w_b[1]
        x2 = f_b[2] if blk == 0 else w_b[2]
        a0, a1, a2 = x0 * x0, x1 * x1, x2 * x2
        n2 = a0 + a1 + a2
        c = T * tc
        q0 = c * (prm[sf] * a0 + prm[mi] * (n2 - a0))
        q1 = c * (prm[sf + 1] * a1 + prm[mi + 1] * (n2 - a1))
        q2 = c * (prm[sf + 2] * a2 + prm[mi + 2] * (n2 - a2))
        for i in range(3):
            for j in range(i, 3):
                q = C[i, 0] * q0 * C[j, 0] + C[i, 1] * q1 * C[j, 1] + C[i, 2] * q2 * C[j, 2]
                P[o + i, o + j] += q
                if j != i:
                    P[o + j, o + i] += q


# ---------------------------------------------------------------------------------------
# Updates
# ---------------------------------------------------------------------------------------

class _Work(NamedTuple):
    """Scratch of the updates, allocated once per :func:`run` (none per update): ``Rl``
    (3,) the scaled ``R``, ``nz`` (ns,) int the non-zero columns of ``H``, ``KAt`` (6, ns)
    ``K^T`` and ``A^T``, ``q4`` (2, 4) quaternions of the feedback, ``vw`` (5, 3, 3) the
    vehicle velocity's matrices."""

    Rl: np.ndarray
    nz: np.ndarray
    KAt: np.ndarray
    q4: np.ndarray
    vw: np.ndarray


@njit(cache=True)
def _inv_small(S, m, Si):
    """Inverse of the symmetric positive-definite ``S[:m, :m]`` (m <= 3) into ``Si``;
    False if it is not positive definite."""
    if m == 1:
        if not S[0, 0] > 0.0:
            return False
        Si[0, 0] = 1.0 / S[0, 0]
        return True
    if m == 2:
        det = S[0, 0] * S[1, 1] - S[0, 1] * S[1, 0]
        if not (det > 0.0 and S[0, 0] > 0.0):
            return False
        inv = 1.0 / det
        Si[0, 0] = S[1, 1] * inv
        Si[0, 1] = -S[0, 1] * inv
        Si[1, 0] = -S[1, 0] * inv
        Si[1, 1] = S[0, 0] * inv
        return True
    a, b, c = S[0, 0], S[0, 1], S[0, 2]
    d, e, f = S[1, 0], S[1, 1], S[1, 2]
    g, h, k = S[2, 0], S[2, 1], S[2, 2]
    A_ = e * k - f * h
    B_ = -(d * k - f * g)
    C_ = d * h - e * g
    det = a * A_ + b * B_ + c * C_
    if not (det > 0.0 and a > 0.0 and a * e - b * d > 0.0):
        return False
    inv = 1.0 / det
    Si[0, 0] = A_ * inv
    Si[0, 1] = -(b * k - c * h) * inv
    Si[0, 2] = (b * f - c * e) * inv
    Si[1, 0] = B_ * inv
    Si[1, 1] = (a * k - c * g) * inv
    Si[1, 2] = -(a * f - c * d) * inv
    Si[2, 0] = C_ * inv
    Si[2, 1] = -(a * h - b * g) * inv
    Si[2, 2] = (a * e - b * d) * inv
    return True


@njit(cache=True, inline="always")
def _symmetric_plus_r(S, R, m):
    """``S <- (S + S^T) / 2 + diag(R)`` on its leading ``m x m`` block."""
    for r in range(m):
        for c in range(r + 1, m):
            v = 0.5 * (S[r, c] + S[c, r])
            S[r, c] = v
            S[c, r] = v
        S[r, r] += R[r]


@njit(cache=True)
def _innovation_cov(P, H, m, R, A, S):
    """``A = P H^T`` (ns, m) and ``S = H A + R`` (m, m); ``R`` diagonal (m,)."""
    ns = P.shape[0]
    for i in range(ns):
        for r in range(m):
            s = 0.0
            for k in range(ns):
                hk = H[r, k]
                if hk != 0.0:
                    s += P[i, k] * hk
            A[i, r] = s
    for r in range(m):
        for c in range(m):
            s = 0.0
            for k in range(ns):
                hk = H[r, k]
                if hk != 0.0:
                    s += hk * A[k, c]
            S[r, c] = s
    _symmetric_plus_r(S, R, m)


@njit(cache=True)
def _nis(y, Si, m):
    nis = 0.0
    for i in range(m):
        for j in range(m):
            nis += y[i] * Si[i, j] * y[j]
    return nis


@njit(cache=True, inline="always")
def _gain(A, S, Si, y, m, K, KS, dx, first_free):
    """Gain ``K = A S^-1`` (rows from ``first_free`` on zeroed: consider states), correction
    ``dx = K y`` and ``KS = K S`` (``K`` is ``(ns, 3)``), for :func:`_apply_update` and
    :func:`_joseph`."""
    ns = K.shape[0]
    for i in range(ns):
        for r in range(m):
            s = 0.0
            if i < first_free:
                for c in range(m):
                    s += A[i, c] * Si[c, r]
            K[i, r] = s
    for i in range(ns):
        s = 0.0
        for r in range(m):
            s += K[i, r] * y[r]
        dx[i] = s
        for r in range(m):
            s2 = 0.0
            for c in range(m):
                s2 += K[i, c] * S[c, r]
            KS[i, r] = s2


@njit(cache=True)
def _apply_update(P, A, S, Si, y, m, K, KS, dx, first_free):
    """Gain ``K = A S^-1``, correction ``dx = K y`` and Joseph's form in expanded form
    ``P <- P - K A^T - A K^T + K S K^T``; the rows of ``K`` from ``first_free`` on are
    zeroed first (consider states; ``first_free`` >= ns: none)."""
    ns = P.shape[0]
    _gain(A, S, Si, y, m, K, KS, dx, first_free)
    for i in range(ns):
        for j in range(i, ns):
            s = 0.0
            for r in range(m):
                s += KS[i, r] * K[j, r] - K[i, r] * A[j, r] - A[i, r] * K[j, r]
            v = P[i, j] + s
            P[i, j] = v
            P[j, i] = v


@njit(cache=True, inline="always")
def _columns(H, m, nz):
    """The columns of ``H[:m]`` holding a non-zero entry, ascending, into ``nz``; returns
    their number."""
    c = 0
    for k in range(H.shape[1]):
        for r in range(m):
            if H[r, k] != 0.0:
                nz[c] = k
                c += 1
                break
    return c


@njit(cache=True)
def _innovation_cov_cols(P, H, m, R, A, S, nz, nnz):
    """:func:`_innovation_cov` over the non-zero columns ``nz[:nnz]`` of ``H`` only
    (``O(ns nnz m)`` instead of ``O(ns^2 m)``); the same sums in the same order, so the
    same bits."""
    ns = P.shape[0]
    for i in range(ns):
        for r in range(m):
            s = 0.0
            for q in range(nnz):
                k = nz[q]
                hk = H[r, k]
                if hk != 0.0:
                    s += P[i, k] * hk
            A[i, r] = s
    for r in range(m):
        for c in range(m):
            s = 0.0
            for q in range(nnz):
                k = nz[q]
                hk = H[r, k]
                if hk != 0.0:
                    s += hk * A[k, c]
            S[r, c] = s
    _symmetric_plus_r(S, R, m)


@njit(cache=True)
def _joseph(P, A, S, Si, y, m, K, KS, dx, first_free, KAt):
    """Gain ``K = A S^-1`` (rows from ``first_free`` on zeroed), correction ``dx = K y`` and
    Joseph's form as ``P <- P + D K^T + K D^T`` with ``D = K S / 2 - A`` (the expanded form
    of :func:`_apply_update` regrouped: ``m`` products fewer per entry, valid for any gain).
    Each entry ``sum_r (D_ir K_jr + K_ir D_jr)`` is the same sum for ``(i, j)`` and ``(j,
    i)`` (addition commutes), so ``P`` stays exactly symmetric with whole rows computed
    over the contiguous copies ``KAt`` (6, ns): ``K^T`` and ``D^T``."""
    ns = P.shape[0]
    _gain(A, S, Si, y, m, K, KS, dx, first_free)
    for i in range(ns):
        for r in range(m):
            KAt[r, i] = K[i, r]
            KAt[3 + r, i] = 0.5 * KS[i, r] - A[i, r]
    k0, d0 = KAt[0], KAt[3]
    if m == 1:
        for i in range(ns):
            Pi = P[i]
            a, b = d0[i], k0[i]
            for j in range(ns):
                Pi[j] = Pi[j] + (a * k0[j] + b * d0[j])
        return
    k1, d1 = KAt[1], KAt[4]
    if m == 2:
        for i in range(ns):
            Pi = P[i]
            a0, b0, a1, b1 = d0[i], k0[i], d1[i], k1[i]
            for j in range(ns):
                Pi[j] = Pi[j] + ((a0 * k0[j] + b0 * d0[j]) + (a1 * k1[j] + b1 * d1[j]))
        return
    k2, d2 = KAt[2], KAt[5]
    for i in range(ns):
        Pi = P[i]
        a0, b0, a1, b1, a2, b2 = d0[i], k0[i], d1[i], k1[i], d2[i], k2[i]
        for j in range(ns):
            Pi[j] = Pi[j] + (((a0 * k0[j] + b0 * d0[j]) + (a1 * k1[j] + b1 * d1[j]))
                             + (a2 * k2[j] + b2 * d2[j]))


@njit(cache=True, inline="always")
def _robust(nis, m, prm):
    """Huber factor on R for a NIS of ``m`` dof: 1 below ``k^2``, ``nis / k^2`` above."""
    k2 = prm[PRM_HUBER_1 + m - 1]
    if k2 > 0.0 and nis > k2:
        return nis / k2
    return 1.0


@njit(cache=True)
def _measure(P, H, m, y, R, lam, gate, forced, prm, first_free, A, S, Si, K, KS, dx, out, wk):
    """One gated, robustly weighted update of ``m`` dof with ``R`` (m,) times the scale
    ``lam``. ``out`` receives [nis, accepted (1/0), robust factor, S diagonal (3)]; returns
    whether ``dx`` holds a correction to feed back. ``wk``: the scratch of :class:`_Work`
    (nothing is allocated here); ``A = P H^T`` is summed over the non-zero columns of ``H``
    only."""
    Rl, nz = wk.Rl, wk.nz
    for r in range(m):
        Rl[r] = R[r] * lam
    _innovation_cov_cols(P, H, m, Rl, A, S, nz, _columns(H, m, nz))
    for r in range(m):
        out[3 + r] = S[r, r]
    if not _inv_small(S, m, Si):
        out[0] = np.inf
        out[1] = 0.0
        out[2] = np.nan
        return False
    nis = _nis(y, Si, m)
    out[0] = nis
    if gate > 0.0 and not forced and nis > gate:
        out[1] = 0.0
        out[2] = np.nan
        return False
    w = 1.0 if forced else _robust(nis, m, prm)
    if w != 1.0:
        for r in range(m):
            S[r, r] += (w - 1.0) * Rl[r]
        if not _inv_small(S, m, Si):
            out[1] = 0.0
            return False
    out[1] = 1.0
    out[2] = w
    _joseph(P, A, S, Si, y, m, K, KS, dx, first_free, wk.KAt)
    return True


@njit(cache=True, inline="always")
def _adapt(fst, kind, t, nis, m, prm):
    """Innovation-scaled R of stream ``kind`` (0 position, 1 velocity, 2 heading, 3
    odometer) after an update at time ``t`` with the NIS ``nis`` of ``m`` dof: the scale
    ``lam`` of R tracks the median of the NIS (a robust scale estimate: outliers and the
    heavy tail of a real receiver's errors do not drag it), ``log lam += 4 a (1[nis >
    q50(m)] - 1/2)`` with ``a = max(1 / count, dt / PRM_ADAPT_TAU)``, within
    [``PRM_ADAPT_MIN``, ``PRM_ADAPT_MAX``]. At its fixed point half the NIS lie above the
    chi-square median where ``R`` dominates ``S``."""
    tau = prm[PRM_ADAPT_TAU]
    t_last = fst[FST_T_LAM + kind]
    fst[FST_T_LAM + kind] = t
    if tau <= 0.0 or t_last <= 0.0 or not math.isfinite(nis):
        return
    nobs = fst[FST_N_LAM + kind] + 1.0
    fst[FST_N_LAM + kind] = nobs
    a = max(1.0 / nobs, min(1.0, max(t - t_last, 0.0) / tau))
    q50 = prm[PRM_CHI2_MED + m - 1]
    step = 4.0 * a * ((1.0 if nis > q50 else 0.0) - 0.5)
    lam = fst[FST_LAM_POS + kind] * math.exp(min(max(step, -1.0), 1.0))
    fst[FST_LAM_POS + kind] = min(max(lam, prm[PRM_ADAPT_MIN]), prm[PRM_ADAPT_MAX])


@njit(cache=True)
def _reacquire(P, H, y, R, lam, gate, block, nav, A, S, Si, dx, res, wk):
    """Re-acquisition of a fix far outside the gate (the filter, not the fix, is off: after
    an outage): instead of a linear update with a covariance that does not cover the error
    (its gain would spread the innovation into the attitude and the biases through
    correlations that no longer hold), the position (``block`` 0) or velocity (3) is reset
    to the fix, its covariance to the fix's, uncorrelated with the rest; the smoother
    restarts there (``nav`` is not touched here). Returns False (nothing done) if the fix
    is within the gate."""
    ns = P.shape[0]
    Rl, nz = wk.Rl, wk.nz
    for r in range(3):
        Rl[r] = R[r] * lam
    _innovation_cov_cols(P, H, 3, Rl, A, S, nz, _columns(H, 3, nz))
    for r in range(3):
        res[3 + r] = S[r, r]
    if not _inv_small(S, 3, Si):
        return False
    nis = _nis(y, Si, 3)
    if not nis > gate:
        return False
    res[0] = nis
    res[1] = 1.0
    res[2] = 1.0
    for i in range(ns):
        dx[i] = 0.0
    for r in range(3):
        dx[block + r] = y[r]   # the caller feeds it back: the state moves onto the fix
    for r in range(3):
        a = block + r
        for i in range(ns):
            P[a, i] = 0.0
            P[i, a] = 0.0
        P[a, a] = Rl[r]
    return True


@njit(cache=True, inline="always")
def _consistent(fst, iy, i_s, y, prm):
    """Re-acquisition by consistency: the innovation ``y`` (3,) moved from the last rejected
    one by no more than their noise allows (``sum (y - y_rej)^2 / (2 S_rej)`` within the
    gate): the fixes agree with each other, so it is the filter that is off, not them (an
    outlier jumps and comes back)."""
    if prm[PRM_REACQ] == 0.0:
        return False
    d2 = 0.0
    for i in range(3):
        s_ii = fst[i_s + i]
        if not s_ii > 0.0:
            return False
        d = y[i] - fst[iy + i]
        d2 += d * d / (2.0 * s_ii)
    return d2 <= prm[PRM_GATE_POS]


@njit(cache=True)
def _feedback(nav, nom, dx, prm, wk):
    """Closed-loop feedback of the correction ``dx`` into ``nav`` and ``nom``."""
    lat, h = nav[0], nav[2]
    R_M, R_N = _radii(lat)
    nav[0] = lat - dx[0] / (R_M + h)
    nav[1] = nav[1] - dx[1] / ((R_N + h) * math.cos(lat))
    nav[2] = h + dx[2]
    nav[3] -= dx[3]
    nav[4] -= dx[4]
    nav[5] -= dx[5]
    qc = wk.q4[0]
    tmp = wk.q4[1]
    rotvec_quat(dx[6], dx[7], dx[8], qc)
    quat_mul(qc, nav[6:10], tmp)
    nav[6:10] = tmp
    quat_normalize(nav[6:10])
    for i in range(6):
        nom[NOM_BA + i] -= dx[9 + i]
    isa = int(prm[PRM_IX_SA])
    if isa >= 0:
        isg = int(prm[PRM_IX_SG])
        for i in range(3):
            nom[NOM_SA + i] -= dx[isa + i]
            nom[NOM_SG + i] -= dx[isg + i]
    im = int(prm[PRM_IX_MOUNT])
    if im >= 0:
        nom[NOM_MOUNT] -= dx[im]
        nom[NOM_MOUNT + 1] -= dx[im + 1]
    io = int(prm[PRM_IX_ODO])
    if io >= 0:
        nom[NOM_ODO] -= dx[io]
    it = int(prm[PRM_IX_TD])
    if it >= 0:
        nom[NOM_TD] -= dx[it]
    iv = int(prm[PRM_IX_TDV])
    if iv >= 0:
        nom[NOM_TDV] -= dx[iv]


@njit(cache=True)
def _turn_tilt(P, dpsi):
    """``P <- T P T^T`` with ``T`` turning the north and east attitude errors (states 6, 7)
    by ``dpsi`` about the vertical: what a heading reset does to the n-frame components of a
    tilt error fixed in the body."""
    ns = P.shape[0]
    c, s = math.cos(dpsi), math.sin(dpsi)
    for j in range(ns):        # rows
        a, b = P[6, j], P[7, j]
        P[6, j] = c * a - s * b
        P[7, j] = s * a + c * b
    for i in range(ns):        # columns
        a, b = P[i, 6], P[i, 7]
        P[i, 6] = c * a - s * b
        P[i, 7] = s * a + c * b
    for i in range(ns):        # exactly symmetric
        for j in range(i + 1, ns):
            v = 0.5 * (P[i, j] + P[j, i])
            P[i, j] = v
            P[j, i] = v


@njit(cache=True)
def _set_yaw(nav, yaw):
    q = nav[6:10]
    w, x, y, z = q[0], q[1], q[2], q[3]
    roll = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    sp = 2.0 * (w * y - z * x)
    sp = min(1.0, max(-1.0, sp))
    pitch = math.asin(sp)
    cr, sr = math.cos(0.5 * roll), math.sin(0.5 * roll)
    cp, spp = math.cos(0.5 * pitch), math.sin(0.5 * pitch)
    cy, sy = math.cos(0.5 * yaw), math.sin(0.5 * yaw)
    q[0] = cy * cp * cr + sy * spp * sr
    q[1] = cy * cp * sr - sy * spp * cr
    q[2] = cy * spp * cr + sy * cp * sr
    q[3] = sy * cp * cr - cy * spp * sr


@njit(cache=True)
def vehicle_velocity(nav, C, v_n, w_b, nom, prm, Hv, vv):
    """Velocity of the vehicle's reference point in the vehicle frame ``vv`` (3,) and its
    Jacobian ``Hv`` (3, ns) with respect to the error state, from the n-frame velocity
    ``v_n`` of the IMU and the corrected body rate ``w_b``.

    ``v_b = C^T v_n + w_b x l`` (``l`` the lever arm IMU -> reference point), ``v_v = C_vb
    v_b`` with ``C_bv = R_z(yaw_m) R_y(pitch_m)`` the mounting (``nom[NOM_MOUNT]``)."""
    _vehicle_velocity(nav, C, v_n, w_b, nom, prm, Hv, vv, np.empty((5, 3, 3)))


@njit(cache=True)
def _vehicle_velocity(nav, C, v_n, w_b, nom, prm, Hv, vv, vw):
    """:func:`vehicle_velocity` with its scratch ``vw`` (5, 3, 3) given (no allocation)."""
    ns = Hv.shape[1]
    l0, l1, l2 = prm[PRM_AXLE], prm[PRM_AXLE + 1], prm[PRM_AXLE + 2]
    vb = vw[4, 0]
    for i in range(3):
        vb[i] = C[0, i] * v_n[0] + C[1, i] * v_n[1] + C[2, i] * v_n[2]
    vb[0] += w_b[1] * l2 - w_b[2] * l1
    vb[1] += w_b[2] * l0 - w_b[0] * l2
    vb[2] += w_b[0] * l1 - w_b[1] * l0
    a = nom[NOM_MOUNT]
    b = nom[NOM_MOUNT + 1]
    ca, sa, cb, sb = math.cos(a), math.sin(a), math.cos(b), math.sin(b)
    # u = R_z^T v_b ; v_v = R_y^T u
    u0 = cb * vb[0] + sb * vb[1]
    u1 = -sb * vb[0] + cb * vb[1]
    u2 = vb[2]
    vv[0] = ca * u0 - sa * u2
    vv[1] = u1
    vv[2] = sa * u0 + ca * u2
    # M = C_vb = R_y^T R_z^T
    M = vw[0]
    M[0, 0] = ca * cb
    M[0, 1] = ca * sb
    M[0, 2] = -sa
    M[1, 0] = -sb
    M[1, 1] = cb
    M[1, 2] = 0.0
    M[2, 0] = sa * cb
    M[2, 1] = sa * sb
    M[2, 2] = ca
    for r in range(3):
        for j in range(ns):
            Hv[r, j] = 0.0
    # dv_b = C^T dv - C^T [v_n x] phi + [l x] (db_g + diag(w) ds_g)
    MC = vw[1]   # M C^T
    for r in range(3):
        for c in range(3):
            MC[r, c] = M[r, 0] * C[c, 0] + M[r, 1] * C[c, 1] + M[r, 2] * C[c, 2]
    vx = vw[2]
    _skew(v_n[0], v_n[1], v_n[2], vx)
    lx = vw[3]
    _skew(l0, l1, l2, lx)
    isg = int(prm[PRM_IX_SG])
    for r in range(3):
        for c in range(3):
            Hv[r, 3 + c] = MC[r, c]
            Hv[r, 6 + c] = -(MC[r, 0] * vx[0, c] + MC[r, 1] * vx[1, c] + MC[r, 2] * vx[2, c])
            ml = M[r, 0] * lx[0, c] + M[r, 1] * lx[1, c] + M[r, 2] * lx[2, c]
            Hv[r, 12 + c] = ml
            if isg >= 0:
                Hv[r, isg + c] = ml * w_b[c]
    im = int(prm[PRM_IX_MOUNT])
    if im >= 0:
        # d/d pitch: (dR_y^T) u ; d/d yaw: R_y^T (dR_z^T) v_b
        Hv[0, im] = -sa * u0 - ca * u2
        Hv[1, im] = 0.0
        Hv[2, im] = ca * u0 - sa * u2
        d0 = -sb * vb[0] + cb * vb[1]
        d1 = -cb * vb[0] - sb * vb[1]
        Hv[0, im + 1] = ca * d0
        Hv[1, im + 1] = d1
        Hv[2, im + 1] = sa * d0


@njit(cache=True)
def _det_variances(fst, P, prm):
    """The detector's nuisance variances from ``P``: accelerometer bias (and scale factor
    times g) plus tilt times g; gyro bias (the largest axis of each)."""
    g2 = fst[FST_GRAV] ** 2
    va = max(P[9, 9], max(P[10, 10], P[11, 11])) + g2 * max(P[6, 6], P[7, 7])
    isa = int(prm[PRM_IX_SA])
    if isa >= 0:
        va += g2 * max(P[isa, isa], max(P[isa + 1, isa + 1], P[isa + 2, isa + 2]))
    fst[FST_DET_VA] = va
    fst[FST_DET_VG] = max(P[12, 12], max(P[13, 13], P[14, 14]))


@njit(cache=True, inline="always")
def _det_sums(fst, det, i, sign):
    """Add (``sign`` 1) or remove (-1) window slot ``i`` to the detector's sums."""
    f0, f1, f2, w0, w1, w2 = det[i, 0], det[i, 1], det[i, 2], det[i, 3], det[i, 4], det[i, 5]
    fst[FST_DET_S] += sign * f0
    fst[FST_DET_S + 1] += sign * f1
    fst[FST_DET_S + 2] += sign * f2
    fst[FST_DET_S + 3] += sign * (f0 * f0 + f1 * f1 + f2 * f2)
    fst[FST_DET_S + 4] += sign * w0
    fst[FST_DET_S + 5] += sign * w1
    fst[FST_DET_S + 6] += sign * w2
    fst[FST_DET_S + 7] += sign * (w0 * w0 + w1 * w1 + w2 * w2)


@njit(cache=True, inline="always")
def _det_stat(fst, C, W, prm):
    """The stationary detector's statistic over a full window of ``W`` samples (a GLRT in
    the spirit of SHOE, with the nuisance of the sensor errors the filter has not removed):

        [sum |f_k - f_mean|^2 / s_a^2 + sum |w_k - w_mean|^2 / s_g^2] / W
        + (|(C f_mean)_horizontal|^2 + (|f_mean| - g)^2) / (s_a^2 + W v_a)
        + |w_mean|^2 / (s_g^2 + W v_g)

    with ``s_a``, ``s_g`` one sample's noise, ``v_a``, ``v_g`` the filter's variances of
    what offsets the means. At rest ``W`` times it is chi-square with ``6 W`` dof."""
    iw = 1.0 / W
    sf0, sf1, sf2 = fst[FST_DET_S], fst[FST_DET_S + 1], fst[FST_DET_S + 2]
    sw0, sw1, sw2 = fst[FST_DET_S + 4], fst[FST_DET_S + 5], fst[FST_DET_S + 6]
    scat_f = fst[FST_DET_S + 3] - (sf0 * sf0 + sf1 * sf1 + sf2 * sf2) * iw
    scat_w = fst[FST_DET_S + 7] - (sw0 * sw0 + sw1 * sw1 + sw2 * sw2) * iw
    m0, m1, m2 = sf0 * iw, sf1 * iw, sf2 * iw
    fn0 = C[0, 0] * m0 + C[0, 1] * m1 + C[0, 2] * m2
    fn1 = C[1, 0] * m0 + C[1, 1] * m1 + C[1, 2] * m2
    rad = math.sqrt(m0 * m0 + m1 * m1 + m2 * m2) - fst[FST_GRAV]
    sa2 = prm[PRM_DET_SA2]
    sg2 = prm[PRM_DET_SG2]
    wm2 = (sw0 * sw0 + sw1 * sw1 + sw2 * sw2) * iw * iw
    return ((max(scat_f, 0.0) / sa2 + max(scat_w, 0.0) / sg2) * iw
            + (fn0 * fn0 + fn1 * fn1 + rad * rad) / (sa2 + W * fst[FST_DET_VA])
            + wm2 / (sg2 + W * fst[FST_DET_VG]))


@njit(cache=True)
def antenna_velocity(nav, C, w_b, lag, prm, v_ant, H):
    """Predicted GNSS antenna velocity ``v_ant`` (3,) [m/s] of the state ``nav`` (``C`` its
    ``C_nb``, ``w_b`` the corrected body rate [rad/s]) ``lag`` seconds earlier, and its
    Jacobian ``H`` (3, ns) with respect to the error state:

        v_ant = v + C (w_b x l) - omega_in x (C l) - a_n lag
        H_v = I,  H_phi = [(C (w x l)) x] - [omega_in x][(C l) x],  H_bg = C [l x],
        H_sg = C [l x] diag(w),  H_td = H_tdv = -a_n

    (``l`` the lever arm ``prm[PRM_LEVER]``, ``a_n`` the last acceleration ``nav[16:19]``)."""
    ns = H.shape[1]
    l0, l1, l2 = prm[PRM_LEVER], prm[PRM_LEVER + 1], prm[PRM_LEVER + 2]
    isg = int(prm[PRM_IX_SG])
    itd = int(prm[PRM_IX_TD])
    itv = int(prm[PRM_IX_TDV])
    lat, hh = nav[0], nav[2]
    R_M, R_N = _radii(lat)
    rm = 1.0 / (R_M + hh)
    rn = 1.0 / (R_N + hh)
    w_in0 = _OMEGA * math.cos(lat) + nav[4] * rn
    w_in1 = -nav[3] * rm
    w_in2 = -_OMEGA * math.sin(lat) - nav[4] * math.tan(lat) * rn
    wb0, wb1, wb2 = w_b[0], w_b[1], w_b[2]
    # omega_ib x l in b, then to n
    x0 = wb1 * l2 - wb2 * l1
    x1 = wb2 * l0 - wb0 * l2
    x2 = wb0 * l1 - wb1 * l0
    c0 = C[0, 0] * x0 + C[0, 1] * x1 + C[0, 2] * x2
    c1 = C[1, 0] * x0 + C[1, 1] * x1 + C[1, 2] * x2
    c2 = C[2, 0] * x0 + C[2, 1] * x1 + C[2, 2] * x2
    cl0 = C[0, 0] * l0 + C[0, 1] * l1 + C[0, 2] * l2
    cl1 = C[1, 0] * l0 + C[1, 1] * l1 + C[1, 2] * l2
    cl2 = C[2, 0] * l0 + C[2, 1] * l1 + C[2, 2] * l2
    v_ant[0] = nav[3] + c0 - (w_in1 * cl2 - w_in2 * cl1) - nav[16] * lag
    v_ant[1] = nav[4] + c1 - (w_in2 * cl0 - w_in0 * cl2) - nav[17] * lag
    v_ant[2] = nav[5] + c2 - (w_in0 * cl1 - w_in1 * cl0) - nav[18] * lag
    for i in range(3):
        for j in range(ns):
            H[i, j] = 0.0
        H[i, 3 + i] = 1.0
    Mx = np.empty((3, 3))
    Mw = np.empty((3, 3))
    Ml = np.empty((3, 3))
    _skew(c0, c1, c2, Mx)
    _skew(w_in0, w_in1, w_in2, Mw)
    _skew(cl0, cl1, cl2, Ml)
    for i in range(3):
        for j in range(3):
            H[i, 6 + j] = Mx[i, j] - (Mw[i, 0] * Ml[0, j] + Mw[i, 1] * Ml[1, j]
                                      + Mw[i, 2] * Ml[2, j])
    _skew(l0, l1, l2, Ml)
    for i in range(3):
        for j in range(3):
            cml = C[i, 0] * Ml[0, j] + C[i, 1] * Ml[1, j] + C[i, 2] * Ml[2, j]
            H[i, 12 + j] = cml
            if isg >= 0:
                H[i, isg + j] = cml * w_b[j]
        if itd >= 0:
            H[i, itd] = -nav[16 + i]
        if itv >= 0:
            H[i, itv] = -nav[16 + i]


# ---------------------------------------------------------------------------------------
# The filter
# ---------------------------------------------------------------------------------------

@njit(cache=True)
def run(time, dt, dtheta_b, dv_b, g_time, g_lla, g_vel, g_rpos, g_rvel, g_use, g_course,
        g_head, g_rhead, d_time, d_speed, d_var,
        nav, nom, P, fst, det, prm,
        o_time, o_nav, o_sd, o_nom, o_flag, o_cnis, o_cov,
        g_innov, g_nis, g_status, g_rfac, g_sdiag, d_innov, d_nis, d_status,
        store, s_Pprior, s_Ppost, s_Phi, s_dx):
    """Run the filter over IMU increments, GNSS and odometer epochs; returns the nodes
    written.

    IMU: ``time`` (n,) end of each interval [s], ``dt`` (n,) [s], ``dtheta_b``, ``dv_b``
    (n, 3) raw increments (biases and scale factors are removed here). GNSS (m epochs):
    ``g_time`` (m,), ``g_lla`` (m, 3) [rad, rad, m], ``g_vel`` (m, 3) NED [m/s] (NaN:
    none), ``g_rpos``, ``g_rvel`` (m, 3) variances [m^2, m^2/s^2], ``g_use`` (m,) 1 to use,
    ``g_course`` (m,) course over ground [rad] or NaN where it is not reliable, ``g_head``
    (m,) dual-antenna heading [rad] (NaN: none) and its variance ``g_rhead`` [rad^2].
    Odometer (k epochs): ``d_time`` (k,) [s], ``d_speed`` (k,) forward speed [m/s] (NaN:
    not used), ``d_var`` (k,) its variance [m^2/s^2]. State (updated in place): ``nav``,
    ``nom``, ``P`` (ns, ns), ``fst``, ``det``; parameters ``prm``. Outputs per node (rows
    ``o_*``; sized by the caller for at most ``n // cov_steps + m + 1`` nodes), per GNSS
    epoch (``g_*``) and per odometer epoch (``d_*``). With ``store``, the smoother's ``s_*``
    arrays (per node) are filled. Returns -1 (state left mid-run) if the output arrays are
    too short.
    """
    n = time.shape[0]
    m = g_time.shape[0]
    k_odo = d_time.shape[0]
    ns = P.shape[0]
    coning = prm[PRM_CONING] != 0.0
    sculling = prm[PRM_SCULLING] != 0.0
    T_cov = prm[PRM_COV_INTERVAL]
    use_vel = prm[PRM_USE_VEL] != 0.0
    use_nhc = prm[PRM_NHC] != 0.0
    use_zupt = prm[PRM_ZUPT] != 0.0
    hold_att = prm[PRM_HOLD] != 0.0
    use_motion = prm[PRM_MOTION] != 0.0
    isg = int(prm[PRM_IX_SG])
    iod = int(prm[PRM_IX_ODO])
    itd = int(prm[PRM_IX_TD])
    itv = int(prm[PRM_IX_TDV])
    W_det = int(prm[PRM_DET_W])
    l0, l1, l2 = prm[PRM_LEVER], prm[PRM_LEVER + 1], prm[PRM_LEVER + 2]
    C = np.empty((3, 3))
    work = np.empty(32)
    Fb = np.empty((11, 3, 3))
    dd = np.zeros(max(ns - 9, 6))
    W1 = np.empty((ns, ns))
    Phi = np.empty((ns, ns))
    H = np.zeros((3, ns))
    Hv = np.zeros((3, ns))
    A = np.empty((ns, 3))
    K = np.empty((ns, 3))
    KS = np.empty((ns, 3))
    S = np.empty((3, 3))
    Si = np.empty((3, 3))
    R = np.zeros(3)
    y = np.empty(3)
    dx = np.empty(ns)
    dx_tot = np.empty(ns)
    f_n = np.empty(3)
    f_b = np.empty(3)
    w_b = np.empty(3)
    vv = np.empty(3)
    vlag = np.empty(3)
    res = np.empty(6)
    Ml = np.empty((3, 3))
    dth = np.empty(3)
    dvc = np.empty(3)
    isf = np.empty(6)
    wk = _Work(np.empty(3), np.empty(ns, np.int64), np.empty((6, ns)), np.empty((2, 4)),
               np.empty((5, 3, 3)))
    for j in range(6):
        isf[j] = 1.0 / (1.0 + nom[NOM_SA + j])
    g = int(fst[FST_NEXT_GNSS])
    od = int(fst[FST_NEXT_ODO])
    nodes = 0
    for k in range(n):
        h_k = dt[k]
        for j in range(3):
            dth[j] = (dtheta_b[k, j] - nom[NOM_BG + j] * h_k) * isf[3 + j]
            dvc[j] = (dv_b[k, j] - nom[NOM_BA + j] * h_k) * isf[j]
        # ---- stationary detector (SHOE statistic on the corrected samples)
        still = False
        if use_zupt:
            quat_dcm(nav[6:10], C)
            if nav[22] != 0.0:   # sine and cosine of the latitude cached by the mechanization
                we0, we2 = _OMEGA * nav[22], -_OMEGA * nav[21]
            else:
                we0, we2 = _OMEGA * math.cos(nav[0]), -_OMEGA * math.sin(nav[0])
            p = int(fst[FST_DET_POS])
            cnt = int(fst[FST_DET_N])
            if cnt >= W_det:   # remove the oldest sample (in slot p)
                _det_sums(fst, det, p, -1.0)
            for j in range(3):
                det[p, j] = dvc[j] / h_k
                det[p, 3 + j] = dth[j] / h_k - (C[0, j] * we0 + C[2, j] * we2)
            _det_sums(fst, det, p, 1.0)
            p += 1
            if p >= W_det:
                p = 0
                # refresh the sums from the window (no drift of the running sums)
                for j in range(8):
                    fst[FST_DET_S + j] = 0.0
                for i in range(W_det):
                    _det_sums(fst, det, i, 1.0)
            fst[FST_DET_POS] = p
            cnt = min(cnt + 1, W_det)
            fst[FST_DET_N] = cnt
            if cnt >= W_det and math.hypot(nav[3], nav[4]) < prm[PRM_ZUPT_VMAX]:
                still = _det_stat(fst, C, W_det, prm) < prm[PRM_DET_GAMMA]
            if still and fst[FST_STILL] == 0.0:
                fst[FST_ZW] = fst[FST_ZW + 1] = fst[FST_ZW + 2] = 0.0
                fst[FST_ZT] = 0.0
                fst[FST_T_ZUPT] = time[k] - h_k
            fst[FST_STILL] = 1.0 if still else 0.0
            if still:
                for j in range(3):
                    fst[FST_ZW + j] += dth[j]
                fst[FST_ZT] += h_k
                if hold_att:   # attitude held: the body turns with the Earth only
                    for j in range(3):
                        dth[j] = (C[0, j] * we0 + C[2, j] * we2) * h_k
        for j in range(3):
            fst[FST_SUM_DV + j] += dvc[j]
            fst[FST_SUM_DTH + j] += dth[j]
        _mech_step(dth, dvc, h_k, nav, coning, sculling, C, work)
        # C holds C_nb at the start of the interval: accumulate the specific force in n
        for j in range(3):
            fst[FST_SUM_F + j] += C[j, 0] * dvc[0] + C[j, 1] * dvc[1] + C[j, 2] * dvc[2]
            fst[FST_RATE + j] = dth[j] / h_k
        fst[FST_STEPS] += 1.0
        fst[FST_T_IMU] = time[k]
        t_k = time[k]
        # skip GNSS and odometer epochs before the first IMU interval
        while g < m and g_time[g] < fst[FST_T_COV]:
            for c in range(GNSS_KINDS):
                g_status[g, c] = ST_UNUSED
            g += 1
        while od < k_odo and d_time[od] < fst[FST_T_COV]:
            d_status[od] = ST_UNUSED
            od += 1
        due = (g < m and g_time[g] <= t_k) or (od < k_odo and d_time[od] <= t_k)
        if not (due or t_k - fst[FST_T_COV] >= T_cov * (1.0 - 1e-9)):
            continue
        # ---- covariance epoch (node)
        if nodes >= o_time.shape[0]:
            fst[FST_NEXT_GNSS] = g
            fst[FST_NEXT_ODO] = od
            return -1
        T = t_k - fst[FST_T_COV]
        hold = still and hold_att
        quat_dcm(nav[6:10], C)
        for j in range(3):
            f_n[j] = fst[FST_SUM_F + j] / T if T > 0.0 else 0.0
            f_b[j] = fst[FST_SUM_DV + j] / T if T > 0.0 else 0.0
            w_b[j] = fst[FST_SUM_DTH + j] / T if T > 0.0 else 0.0
        build_F(nav, f_n, C, f_b, w_b, prm, hold, Fb, dd)
        propagate_cov(P, Fb, dd, T, C, prm, W1, Phi, store, hold)
        if use_motion:
            motion_noise(P, T, C, f_b, w_b, prm, hold)
        if store:
            for i in range(ns):
                for j in range(ns):
                    s_Phi[nodes, i, j] = Phi[i, j]
                    s_Pprior[nodes, i, j] = P[i, j]
        fst[FST_T_COV] = t_k
        fst[FST_STEPS] = 0.0
        for j in range(3):
            fst[FST_SUM_F + j] = 0.0
            fst[FST_SUM_DV + j] = 0.0
            fst[FST_SUM_DTH + j] = 0.0
        fst[FST_GRAV] = _gravity(nav[0], nav[2])
        if use_zupt:
            _det_variances(fst, P, prm)
        flag = FLAG_STILL if still else 0
        for i in range(ns):
            dx_tot[i] = 0.0
        for c in range(CNIS_SIZE):
            o_cnis[nodes, c] = np.nan
        no_yaw = fst[FST_YAW_PENDING] != 0.0
        first_free = 6 if no_yaw else ns
        # ---- GNSS epochs up to t_k
        while g < m and g_time[g] <= t_k:
            if g_use[g] == 0.0:
                for c in range(GNSS_KINDS):
                    g_status[g, c] = ST_UNUSED
                g += 1
                continue
            lag = t_k - g_time[g] + (nom[NOM_TD] if itd >= 0 else 0.0)
            lat, lon, hh = nav[0], nav[1], nav[2]
            R_M, R_N = _radii(lat)
            quat_dcm(nav[6:10], C)
            cl0 = C[0, 0] * l0 + C[0, 1] * l1 + C[0, 2] * l2
            cl1 = C[1, 0] * l0 + C[1, 1] * l1 + C[1, 2] * l2
            cl2 = C[2, 0] * l0 + C[2, 1] * l1 + C[2, 2] * l2
            _skew(cl0, cl1, cl2, Ml)
            no_yaw = fst[FST_YAW_PENDING] != 0.0
            first_free = 6 if no_yaw else ns
            # heading from the course over ground (or a dual-antenna heading), once
            crs = g_course[g] if math.isnan(g_head[g]) else g_head[g]
            rate = math.sqrt(fst[FST_RATE] ** 2 + fst[FST_RATE + 1] ** 2 + fst[FST_RATE + 2] ** 2)
            if no_yaw and not math.isnan(crs) and (rate <= prm[PRM_COURSE_MAX_RATE]
                                                     or not math.isnan(g_head[g])):
                # the tilt errors are the body's: turn their n-frame components with the yaw
                q = nav[6:10]
                yaw_old = math.atan2(2.0 * (q[0] * q[3] + q[1] * q[2]),
                                     1.0 - 2.0 * (q[2] * q[2] + q[3] * q[3]))
                # the antenna moves by w x l about the IMU (a mast rolling with a ship: up to
                # 0.9 m/s across the track): the IMU's velocity is the antenna's less C (w x l),
                # and its course the heading. In the heading's axes (forward, starboard) the
                # lever arm's part u does not turn with the yaw, so the heading psi solves
                # |V| sin(crs - psi) = u_starboard in closed form; the IMU's forward speed
                # |V| cos(crs - psi) - u_forward must be at least twice |u|, else a later
                # epoch sets the heading (the course says too little of it here)
                wb0, wb1, wb2 = fst[FST_RATE], fst[FST_RATE + 1], fst[FST_RATE + 2]
                x0, x1, x2 = wb1 * l2 - wb2 * l1, wb2 * l0 - wb0 * l2, wb0 * l1 - wb1 * l0
                yaw_new = crs
                if math.isnan(g_head[g]) and not math.isnan(g_vel[g, 0]):
                    u0 = C[0, 0] * x0 + C[0, 1] * x1 + C[0, 2] * x2
                    u1 = C[1, 0] * x0 + C[1, 1] * x1 + C[1, 2] * x2
                    cy, sy = math.cos(yaw_old), math.sin(yaw_old)
                    u_fwd, u_stb = cy * u0 + sy * u1, -sy * u0 + cy * u1
                    speed = math.hypot(g_vel[g, 0], g_vel[g, 1])
                    ratio = u_stb / speed if speed > 0.0 else 2.0
                    if abs(ratio) >= 1.0 or (speed * math.sqrt(1.0 - ratio * ratio) - u_fwd
                                             < 2.0 * math.hypot(u_fwd, u_stb)):
                        yaw_new = math.nan           # no heading yet: the updates below
                    else:
                        yaw_new = crs - math.asin(ratio)
            else:
                yaw_new = math.nan
            if not math.isnan(yaw_new):
                if prm[PRM_TURN_TILT] != 0.0:
                    _turn_tilt(P, yaw_new - yaw_old)
                _set_yaw(nav, yaw_new)
                quat_dcm(nav[6:10], C)
                if not math.isnan(g_vel[g, 0]):
                    for j in range(3):
                        nav[3 + j] = g_vel[g, j] - (C[j, 0] * x0 + C[j, 1] * x1 + C[j, 2] * x2)
                for i in range(ns):
                    P[8, i] = 0.0
                    P[i, 8] = 0.0
                P[8, 8] = prm[PRM_YAW_SD] * prm[PRM_YAW_SD]
                # position and velocity restart from GNSS, uncorrelated with the rest
                for a in range(6):
                    for i in range(ns):
                        if i != a:
                            P[a, i] = 0.0
                            P[i, a] = 0.0
                for a in range(3):
                    P[a, a] = max(P[a, a], g_rpos[g, a])
                    P[3 + a, 3 + a] = max(g_rvel[g, a], 1e-4) if not math.isnan(g_vel[g, 0]) \
                        else 1.0
                fst[FST_YAW_PENDING] = 0.0
                no_yaw = False
                first_free = ns
                flag |= FLAG_YAW | FLAG_CUT
                for c in range(GNSS_KINDS):
                    g_status[g, c] = ST_YAW
                quat_dcm(nav[6:10], C)
                g += 1
                continue
            # position: antenna, back to the GNSS epoch
            if not math.isnan(g_lla[g, 0]):
                y[0] = (lat - g_lla[g, 0]) * (R_M + hh) + cl0 - nav[3] * lag
                dlon = lon - g_lla[g, 1]
                if dlon > math.pi:
                    dlon -= 2.0 * math.pi
                elif dlon < -math.pi:
                    dlon += 2.0 * math.pi
                y[1] = dlon * (R_N + hh) * math.cos(lat) + cl1 - nav[4] * lag
                y[2] = -(hh - g_lla[g, 2]) + cl2 - nav[5] * lag
                for i in range(3):
                    for j in range(ns):
                        H[i, j] = 0.0
                    H[i, i] = 1.0
                    for j in range(3):
                        H[i, 6 + j] = Ml[i, j]
                    if itd >= 0:
                        H[i, itd] = -nav[3 + i]
                    R[i] = g_rpos[g, i]
                forced = fst[FST_REJ_POS] >= 0.0 and (
                    g_time[g] - fst[FST_REJ_POS] >= prm[PRM_GATE_RESET]
                    or _consistent(fst, FST_YREJ_POS, FST_SREJ_POS, y, prm))
                gate = 0.0 if no_yaw else prm[PRM_GATE_POS]
                if forced and not no_yaw and prm[PRM_REACQ_RESET] != 0.0 and _reacquire(
                        P, H, y, R, fst[FST_LAM_POS], prm[PRM_GATE_POS], 0, nav, A, S,
                        Si, dx, res, wk):
                    ok = True
                    flag |= FLAG_CUT
                else:
                    ok = _measure(P, H, 3, y, R, fst[FST_LAM_POS], gate, forced or no_yaw, prm,
                                  first_free, A, S, Si, K, KS, dx, res, wk)
                for j in range(3):
                    g_innov[g, j] = y[j]
                    g_sdiag[g, j] = res[3 + j]
                g_nis[g, 0] = res[0]
                g_rfac[g, 0] = res[2]
                if not ok:
                    for j in range(3):
                        fst[FST_YREJ_POS + j] = y[j]
                        fst[FST_SREJ_POS + j] = res[3 + j]
                if not no_yaw and not forced:
                    _adapt(fst, 0, g_time[g], res[0], 3, prm)
                flag = _after_update(ok, forced, res[2], g, 0, g_time[g], fst, FST_REJ_POS,
                                     nav, nom, dx, dx_tot, g_status, flag, FLAG_POS,
                                     FLAG_POS_REJ, prm, wk)
            else:
                g_status[g, 0] = ST_UNUSED
            # velocity: antenna velocity
            if use_vel and not math.isnan(g_vel[g, 0]):
                quat_dcm(nav[6:10], C)
                lv = lag + (nom[NOM_TDV] if itv >= 0 else 0.0)
                antenna_velocity(nav, C, fst[FST_RATE:FST_RATE + 3], lv, prm, vv, H)
                for i in range(3):
                    y[i] = vv[i] - g_vel[g, i]
                    R[i] = g_rvel[g, i]
                forced = fst[FST_REJ_VEL] >= 0.0 and (
                    g_time[g] - fst[FST_REJ_VEL] >= prm[PRM_GATE_RESET]
                    or _consistent(fst, FST_YREJ_VEL, FST_SREJ_VEL, y, prm))
                gate = 0.0 if no_yaw else prm[PRM_GATE_VEL]
                if forced and not no_yaw and prm[PRM_REACQ_RESET] != 0.0 and _reacquire(
                        P, H, y, R, fst[FST_LAM_VEL], prm[PRM_GATE_VEL], 3, nav, A, S,
                        Si, dx, res, wk):
                    ok = True
                    flag |= FLAG_CUT
                else:
                    ok = _measure(P, H, 3, y, R, fst[FST_LAM_VEL], gate, forced or no_yaw, prm,
                                  first_free, A, S, Si, K, KS, dx, res, wk)
                for j in range(3):
                    g_innov[g, 3 + j] = y[j]
                    g_sdiag[g, 3 + j] = res[3 + j]
                g_nis[g, 1] = res[0]
                g_rfac[g, 1] = res[2]
                if not ok:
                    for j in range(3):
                        fst[FST_YREJ_VEL + j] = y[j]
                        fst[FST_SREJ_VEL + j] = res[3 + j]
                if not no_yaw and not forced:
                    _adapt(fst, 1, g_time[g], res[0], 3, prm)
                flag = _after_update(ok, forced, res[2], g, 1, g_time[g], fst, FST_REJ_VEL,
                                     nav, nom, dx, dx_tot, g_status, flag, FLAG_VEL,
                                     FLAG_VEL_REJ, prm, wk)
            else:
                g_status[g, 1] = ST_UNUSED
            # dual-antenna heading of the body's x axis
            if not math.isnan(g_head[g]) and not no_yaw:
                quat_dcm(nav[6:10], C)
                D = C[0, 0] * C[0, 0] + C[1, 0] * C[1, 0]
                if D > 1e-6:
                    psi = math.atan2(C[1, 0], C[0, 0])
                    d = psi - g_head[g]
                    d = (d + math.pi) % (2.0 * math.pi) - math.pi
                    y[0] = d
                    for j in range(ns):
                        H[0, j] = 0.0
                    H[0, 6] = C[0, 0] * C[2, 0] / D
                    H[0, 7] = C[1, 0] * C[2, 0] / D
                    H[0, 8] = -1.0
                    R[0] = g_rhead[g]
                    forced = (fst[FST_REJ_HEAD] >= 0.0
                              and g_time[g] - fst[FST_REJ_HEAD] >= prm[PRM_GATE_RESET])
                    ok = _measure(P, H, 1, y, R, fst[FST_LAM_HEAD], prm[PRM_GATE_HEAD], forced,
                                  prm, first_free, A, S, Si, K, KS, dx, res, wk)
                    g_innov[g, 6] = y[0]
                    g_sdiag[g, 6] = res[3]
                    g_nis[g, 2] = res[0]
                    g_rfac[g, 2] = res[2]
                    if not forced:
                        _adapt(fst, 2, g_time[g], res[0], 1, prm)
                    flag = _after_update(ok, forced, res[2], g, 2, g_time[g], fst, FST_REJ_HEAD,
                                         nav, nom, dx, dx_tot, g_status, flag, FLAG_HEAD, 0,
                                         prm, wk)
                else:
                    g_status[g, 2] = ST_UNUSED
            else:
                g_status[g, 2] = ST_UNUSED
            g += 1
        # ---- odometer epochs up to t_k (forward speed of the reference point)
        while od < k_odo and d_time[od] <= t_k:
            if math.isnan(d_speed[od]) or no_yaw or iod < 0:
                d_status[od] = ST_UNUSED
                od += 1
                continue
            lag = t_k - d_time[od]
            quat_dcm(nav[6:10], C)
            for j in range(3):
                vlag[j] = nav[3 + j] - nav[16 + j] * lag
            _vehicle_velocity(nav, C, vlag, fst[FST_RATE:FST_RATE + 3], nom, prm, Hv, vv,
                              wk.vw)
            kk = 1.0 + nom[NOM_ODO]
            y[0] = kk * vv[0] - d_speed[od]
            for j in range(ns):
                H[0, j] = kk * Hv[0, j]
            H[0, iod] = vv[0]
            R[0] = d_var[od]
            forced = (fst[FST_REJ_ODO] >= 0.0
                      and d_time[od] - fst[FST_REJ_ODO] >= prm[PRM_GATE_RESET])
            ok = _measure(P, H, 1, y, R, fst[FST_LAM_ODO], prm[PRM_GATE_ODO], forced, prm,
                          first_free, A, S, Si, K, KS, dx, res, wk)
            d_innov[od] = y[0]
            d_nis[od] = res[0]
            if not forced:
                _adapt(fst, 3, d_time[od], res[0], 1, prm)
            if ok:
                _feedback(nav, nom, dx, prm, wk)
                for i in range(ns):
                    dx_tot[i] += dx[i]
                d_status[od] = ST_FORCED if forced else (ST_OK if res[2] == 1.0 else ST_WEIGHTED)
                fst[FST_REJ_ODO] = -1.0
                flag |= FLAG_ODO
            else:
                d_status[od] = ST_REJ
                if fst[FST_REJ_ODO] < 0.0:
                    fst[FST_REJ_ODO] = d_time[od]
            od += 1
        # ---- zero velocity and angular rate while stationary
        if still and fst[FST_ZT] > 0.0 \
                and t_k - fst[FST_T_ZUPT] >= prm[PRM_ZUPT_INTERVAL] * (1.0 - 1e-9):
            for i in range(3):
                for j in range(ns):
                    H[i, j] = 0.0
                H[i, 3 + i] = 1.0
                y[i] = nav[3 + i]
                R[i] = prm[PRM_ZUPT_VAR]
            ok = _measure(P, H, 3, y, R, 1.0, prm[PRM_GATE_ZUPT], False, prm, first_free, A, S,
                          Si, K, KS, dx, res, wk)
            o_cnis[nodes, CNIS_ZUPT] = res[0]
            if ok:
                _feedback(nav, nom, dx, prm, wk)
                for i in range(ns):
                    dx_tot[i] += dx[i]
                flag |= FLAG_ZUPT
            # ZARU: the mean corrected rate equals the Earth's rate in b
            quat_dcm(nav[6:10], C)
            sl_, cl_ = math.sin(nav[0]), math.cos(nav[0])
            we0, we2 = _OMEGA * cl_, -_OMEGA * sl_
            tz = fst[FST_ZT]
            for i in range(3):
                for j in range(ns):
                    H[i, j] = 0.0
                H[i, 12 + i] = -1.0
                wm = fst[FST_ZW + i] / tz
                if isg >= 0:
                    H[i, isg + i] = -wm
                y[i] = wm - (C[0, i] * we0 + C[2, i] * we2)
                R[i] = prm[PRM_ZARU_PSD] / tz
            ok = _measure(P, H, 3, y, R, 1.0, prm[PRM_GATE_ZUPT], False, prm, first_free, A, S,
                          Si, K, KS, dx, res, wk)
            o_cnis[nodes, CNIS_ZARU] = res[0]
            if ok:
                _feedback(nav, nom, dx, prm, wk)
                for i in range(ns):
                    dx_tot[i] += dx[i]
            fst[FST_ZW] = fst[FST_ZW + 1] = fst[FST_ZW + 2] = 0.0
            fst[FST_ZT] = 0.0
            fst[FST_T_ZUPT] = t_k
        # ---- non-holonomic constraints while moving
        elif use_nhc and not still and not no_yaw \
                and t_k - fst[FST_T_NHC] >= prm[PRM_NHC_INTERVAL] * (1.0 - 1e-9):
            quat_dcm(nav[6:10], C)
            _vehicle_velocity(nav, C, nav[3:6], w_b, nom, prm, Hv, vv, wk.vw)
            for i in range(2):
                for j in range(ns):
                    H[i, j] = Hv[1 + i, j]
                y[i] = vv[1 + i]
            R[0] = prm[PRM_NHC_VAR_Y]
            R[1] = prm[PRM_NHC_VAR_Z]
            ok = _measure(P, H, 2, y, R, 1.0, prm[PRM_GATE_NHC], False, prm, first_free, A, S,
                          Si, K, KS, dx, res, wk)
            o_cnis[nodes, CNIS_NHC] = res[0]
            if ok:
                _feedback(nav, nom, dx, prm, wk)
                for i in range(ns):
                    dx_tot[i] += dx[i]
                flag |= FLAG_NHC
            fst[FST_T_NHC] = t_k
        if still:
            fst[FST_T_NHC] = t_k
        # ---- node output
        for j in range(6):
            isf[j] = 1.0 / (1.0 + nom[NOM_SA + j])
        if fst[FST_YAW_PENDING] != 0.0:
            flag |= FLAG_PENDING
        o_time[nodes] = t_k
        for j in range(NAV_PVA_SIZE):
            o_nav[nodes, j] = nav[j]
        for j in range(ns):
            o_sd[nodes, j] = math.sqrt(max(P[j, j], 0.0))
        for j in range(NOM_SIZE):
            o_nom[nodes, j] = nom[j]
        _cov_blocks(P, o_cov, nodes)
        o_flag[nodes] = flag
        if store:
            for i in range(ns):
                s_dx[nodes, i] = dx_tot[i]
                for j in range(ns):
                    s_Ppost[nodes, i, j] = P[i, j]
        nodes += 1
    fst[FST_NEXT_GNSS] = g
    fst[FST_NEXT_ODO] = od
    fst[FST_NODES] += nodes
    return nodes


@njit(cache=True, inline="always")
def _cov_blocks(P, out, row):
    """Upper triangles of the position and velocity blocks of ``P`` into ``out[row]``."""
    c = 0
    for o in (0, 3):
        for i in range(3):
            for j in range(i, 3):
                out[row, c] = P[o + i, o + j]
                c += 1


def cov_block(cov, first: int) -> np.ndarray:
    """The symmetric 3x3 blocks ``(N, 3, 3)`` from the upper triangles of ``cov`` ``(N,
    COV_SIZE)`` starting at ``first`` (``COV_POS`` or ``COV_VEL``)."""
    c = np.asarray(cov)[:, first:first + 6]
    iu = ((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2))
    out = np.empty((c.shape[0], 3, 3))
    for k, (i, j) in enumerate(iu):
        out[:, i, j] = c[:, k]
        out[:, j, i] = c[:, k]
    return out


@njit(cache=True)
def _after_update(ok, forced, w, g, col, t, fst, fi, nav, nom, dx, dx_tot, g_status, flag,
                  f_ok, f_rej, prm, wk):
    """Bookkeeping of one GNSS update (column ``col``: 0 position, 1 velocity, 2 heading):
    feed an accepted correction back, or start the rejection clock ``fst[fi]``; returns
    ``flag``."""
    ns = dx.shape[0]
    if ok:
        _feedback(nav, nom, dx, prm, wk)
        for i in range(ns):
            dx_tot[i] += dx[i]
        g_status[g, col] = ST_FORCED if forced else (ST_OK if w == 1.0 else ST_WEIGHTED)
        fst[fi] = -1.0
        return flag | f_ok
    g_status[g, col] = ST_REJ
    if fst[fi] < 0.0:
        fst[fi] = t
    return flag | f_rej


# ---------------------------------------------------------------------------------------
# The smoother
# ---------------------------------------------------------------------------------------

@njit(cache=True)
def rts(s_Pprior, s_Ppost, s_Phi, s_dx, flags, e_out, sd_out, cov_out, carry, c_Ps, c_e,
        c_Pp, c_Phi, c_dx):
    """Rauch-Tung-Striebel backward pass over stored nodes (closed-loop form), one chunk.

    For node ``j`` the smoothed error of the filter's (corrected) state is
    ``e_j = A_j (e_{j+1} + dx_{j+1})`` with ``A_j = P+_j Phi_{j+1}^T (P-_{j+1})^-1`` and
    ``P^s_j = P+_j + A_j (P^s_{j+1} - P-_{j+1}) A_j^T``; the chain restarts at nodes flagged
    ``FLAG_CUT`` (the heading reset from a course, which is not a linear update), and nodes
    flagged ``FLAG_PENDING`` (heading not yet known: the filter ran with consider states, a
    suboptimal gain the RTS equations do not hold for) keep the filter's solution. Writes
    ``e_out`` (N, ns), the smoothed 1-sigma ``sd_out`` (N, ns) and position and velocity
    covariance blocks ``cov_out`` (N, COV_SIZE).

    Chunks run from the last to the first: ``carry`` (int64 (2,): [has node after, its
    flags]) and ``c_Ps``, ``c_e`` (the smoothed covariance and error of the node after the
    chunk), ``c_Pp``, ``c_Phi``, ``c_dx`` (its prior, transition and correction) carry the
    recursion over; on return they hold the chunk's first node.
    """
    N = s_Ppost.shape[0]
    ns = s_Ppost.shape[1]
    if N == 0:
        return
    if carry[0] == 0:
        Ps = s_Ppost[N - 1].copy()
        e = np.zeros(ns)
        for i in range(ns):
            e_out[N - 1, i] = 0.0
            sd_out[N - 1, i] = math.sqrt(max(Ps[i, i], 0.0))
        _cov_blocks(Ps, cov_out, N - 1)
        last = N - 2
    else:
        Ps = c_Ps.copy()
        e = c_e.copy()
        last = N - 1
    nflag = carry[1]
    for j in range(last, -1, -1):
        if j + 1 < N:
            f_next = flags[j + 1]
            Pp = s_Pprior[j + 1].copy()
            Phn = s_Phi[j + 1].copy()
            dxn = s_dx[j + 1].copy()
        else:
            f_next = nflag
            Pp = c_Pp.copy()
            Phn = c_Phi.copy()
            dxn = c_dx.copy()
        if f_next & FLAG_CUT or flags[j] & FLAG_PENDING:
            Ps = s_Ppost[j].copy()
            e[:] = 0.0
        else:
            # A^T = (P-)^-1 Phi P+   (P symmetric)
            B = Phn @ s_Ppost[j]
            At = np.linalg.solve(Pp, B)
            A = At.T.copy()
            v = e + dxn
            e = A @ v
            Ps = s_Ppost[j] + A @ (Ps - Pp) @ At
            Ps = 0.5 * (Ps + Ps.T)
        for i in range(ns):
            e_out[j, i] = e[i]
            sd_out[j, i] = math.sqrt(max(Ps[i, i], 0.0))
        _cov_blocks(Ps, cov_out, j)
    carry[0] = 1
    carry[1] = flags[0]
    c_Ps[:, :] = Ps
    c_e[:] = e
    c_Pp[:, :] = s_Pprior[0]
    c_Phi[:, :] = s_Phi[0]
    c_dx[:] = s_dx[0]
