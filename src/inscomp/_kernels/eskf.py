"""Kernels of the loosely coupled error-state Kalman filter (15 states) and its smoother.

Conventions of :mod:`inscomp._kernels` apply. The nominal state is the strapdown state of
:mod:`inscomp._kernels.strapdown` (``nav``) plus the sensor biases ``bias = [b_a (3),
b_g (3)]`` subtracted from the increments before the mechanization. The error state is

    dx = [dr_n (3), dv_n (3), phi (3), db_a (3), db_g (3)],   every error = estimate - truth

with ``dr_n = [(R_M+h) dlat, (R_N+h) cos(lat) dlon, -dh]`` [m], ``dv_n`` [m/s], ``phi``
[rad] the attitude error in n (``C_nb_est = (I - [phi x]) C_nb_true``), ``db_a`` [m/s^2],
``db_g`` [rad/s]. Its dynamics ``d(dx)/dt = F dx + G w`` (``docs/navigation.md`` derives
each block) is discretised on the covariance epochs as ``Phi = I + F T`` and
``Q_d = G Q G^T T``; ``P <- Phi P Phi^T + Q_d`` is evaluated block by block using the
sparsity of ``F``.

Parameters ``prm`` (``PRM_SIZE`` float64)::

    0..2 lever arm l_b [m]   3..5 accel white PSD [(m/s^2)^2/Hz]   6..8 gyro white PSD
    [(rad/s)^2/Hz]   9..11 accel bias F diagonal (-1/tau) [1/s]   12..14 accel bias PSD
    15..17 gyro bias F diagonal   18..20 gyro bias PSD   21 NIS gate of position (0: none)
    22 NIS gate of velocity   23 covariance interval [s]   24 coning   25 sculling
    26 (unused)   27 1-sigma of the yaw set from a course [rad]   28 gate reset time [s]
    29 use GNSS velocity (1.0)

Filter state ``fst`` (``FST_SIZE`` float64)::

    0 time of the last covariance epoch   1 yaw pending   2 start of the current run of
    rejected position fixes (-1: none)   3 the same for velocity   4 IMU steps since the last
    covariance epoch   5 index of the next GNSS epoch   6..8 sum of C_nb dv_b since the
    last covariance epoch   9..11 last bias-corrected angular rate [rad/s]
    12 time of the last IMU sample   13 nodes written in total

The mechanization step of :mod:`inscomp._kernels.strapdown` is inlined into :func:`run`;
numba's cache does not follow that dependency, so after editing ``strapdown.py`` remove the
cached ``eskf.*`` files under ``__pycache__`` (a fresh checkout compiles both).

GNSS epoch status codes: 0 not used (withheld, before the IMU, or no data), 1 accepted,
2 rejected by the NIS gate, 3 accepted after a run of rejections longer than the reset
time (re-acquisition), 4 used to set the heading.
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

PRM_SIZE = 32
#: First entry of each field of ``prm`` (the layout above; three entries from the lever arm
#: to the gyro bias PSD, one each after).
PRM_LEVER, PRM_ACC_PSD, PRM_GYR_PSD, PRM_ACC_BIAS_F, PRM_ACC_BIAS_PSD = 0, 3, 6, 9, 12
PRM_GYR_BIAS_F, PRM_GYR_BIAS_PSD, PRM_GATE_POS, PRM_GATE_VEL, PRM_COV_INTERVAL = 15, 18, 21, 22, 23
PRM_CONING, PRM_SCULLING, PRM_YAW_SD, PRM_GATE_RESET, PRM_USE_VEL = 24, 25, 27, 28, 29
FST_SIZE = 16
#: Entries of ``fst`` (the layout above; ``FST_SUM_F`` and ``FST_RATE`` three each).
FST_T_COV, FST_YAW_PENDING, FST_REJ_POS, FST_REJ_VEL, FST_STEPS, FST_NEXT_GNSS = 0, 1, 2, 3, 4, 5
FST_SUM_F, FST_RATE, FST_T_IMU, FST_NODES = 6, 9, 12, 13
#: Size of the error state, and the first index of each of its blocks of three.
NS = 15
ERR_POS, ERR_VEL, ERR_ATT, ERR_BA, ERR_BG = 0, 3, 6, 9, 12
#: Sensor biases ``bias`` ``(BIAS_SIZE,)``: ``b_a`` [m/s^2] from ``BIAS_A``, ``b_g`` [rad/s]
#: from ``BIAS_G``.
BIAS_A, BIAS_G, BIAS_SIZE = 0, 3, 6
#: Per GNSS epoch: innovations and S diagonals of position then velocity ``(m, GNSS_SIZE)``;
#: NIS and status of position and velocity ``(m, 2)``.
GNSS_SIZE = 6
FLAG_POS, FLAG_VEL, FLAG_POS_REJ, FLAG_VEL_REJ, FLAG_YAW, FLAG_CUT, FLAG_PENDING = \
    1, 2, 4, 8, 16, 32, 64

def pack_params(*, lever_arm_b, accel_psd, gyro_psd, accel_bias_f, accel_bias_psd, gyro_bias_f,
                gyro_bias_psd, gate_pos: float, gate_vel: float, cov_interval_s: float,
                coning: bool, sculling: bool, yaw_sd: float, gate_reset_s: float,
                use_velocity: bool) -> np.ndarray:
    """``prm`` from its fields (units in the layout above; the three-entry fields take a
    scalar or three values)."""
    prm = np.zeros(PRM_SIZE)
    for start, value in ((PRM_LEVER, lever_arm_b), (PRM_ACC_PSD, accel_psd),
                         (PRM_GYR_PSD, gyro_psd), (PRM_ACC_BIAS_F, accel_bias_f),
                         (PRM_ACC_BIAS_PSD, accel_bias_psd), (PRM_GYR_BIAS_F, gyro_bias_f),
                         (PRM_GYR_BIAS_PSD, gyro_bias_psd)):
        prm[start:start + 3] = value
    prm[PRM_GATE_POS], prm[PRM_GATE_VEL] = gate_pos, gate_vel
    prm[PRM_COV_INTERVAL] = cov_interval_s
    prm[PRM_CONING], prm[PRM_SCULLING] = float(coning), float(sculling)
    prm[PRM_YAW_SD], prm[PRM_GATE_RESET] = yaw_sd, gate_reset_s
    prm[PRM_USE_VEL] = float(use_velocity)
    return prm


def new_filter_state(time0: float, yaw_known: bool) -> np.ndarray:
    """A fresh ``fst`` at ``time0`` [s]; without ``yaw_known`` the heading waits for a course."""
    fst = np.zeros(FST_SIZE)
    fst[FST_T_COV] = fst[FST_T_IMU] = time0
    fst[FST_YAW_PENDING] = 0.0 if yaw_known else 1.0
    fst[FST_REJ_POS] = fst[FST_REJ_VEL] = -1.0
    return fst


class RunOutputs(NamedTuple):
    """The output arrays of :func:`run` for ``cap`` nodes and ``m`` GNSS epochs (made by
    :meth:`new`): per node the time [s], position, velocity and attitude
    ``(cap, NAV_PVA_SIZE)`` in the layout of ``nav``, the 1-sigma of the error state
    ``(cap, NS)``, the biases ``(cap, BIAS_SIZE)`` and the flags; per GNSS epoch the
    innovations ``(m, GNSS_SIZE)``, the NIS and the status ``(m, 2)`` of position and
    velocity and the innovation variances ``(m, GNSS_SIZE)``; for the smoother (one dummy
    node unless stored) the prior and posterior covariances, the transition matrices
    ``(cap, NS, NS)`` and the corrections ``(cap, NS)``."""

    time: np.ndarray
    nav: np.ndarray
    sd: np.ndarray
    bias: np.ndarray
    flag: np.ndarray
    innov: np.ndarray
    nis: np.ndarray
    status: np.ndarray
    sdiag: np.ndarray
    P_prior: np.ndarray
    P_post: np.ndarray
    Phi: np.ndarray
    dx: np.ndarray

    @classmethod
    def new(cls, cap: int, m: int, store: bool) -> RunOutputs:
        s = cap if store else 1
        return cls(np.empty(cap), np.empty((cap, NAV_PVA_SIZE)), np.empty((cap, NS)),
                   np.empty((cap, BIAS_SIZE)), np.zeros(cap, dtype=np.int64),
                   np.full((m, GNSS_SIZE), np.nan), np.full((m, 2), np.nan),
                   np.zeros((m, 2), dtype=np.int64), np.full((m, GNSS_SIZE), np.nan),
                   np.empty((s, NS, NS)), np.empty((s, NS, NS)), np.empty((s, NS, NS)),
                   np.empty((s, NS)))


def error_blocks(e: np.ndarray):
    """``(dr_n, dv_n, phi, db)`` views of error states ``(..., NS)``: position [m],
    velocity [m/s], attitude [rad] ``(..., 3)`` and the biases ``(..., BIAS_SIZE)`` in the
    order of ``bias``."""
    return (e[..., ERR_POS:ERR_POS + 3], e[..., ERR_VEL:ERR_VEL + 3], e[..., ERR_ATT:ERR_ATT + 3],
            e[..., ERR_BA:ERR_BA + BIAS_SIZE])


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


@njit(cache=True)
def build_F(nav, f_n, C, prm, Fb, dd):
    """Blocks of ``F``: ``Fb`` (9, 3, 3) = [rr, vr, vv, vphi, v_ba, phir, phiv, phiphi, phi_bg],
    ``dd`` (6,) the bias diagonals. ``f_n`` (3,) specific force in n [m/s^2]."""
    lat, h = nav[0], nav[2]
    vn, ve, vd = nav[3], nav[4], nav[5]
    R_M, R_N = _radii(lat)
    rm = 1.0 / (R_M + h)
    rn = 1.0 / (R_N + h)
    sl, cl = math.sin(lat), math.cos(lat)
    tl = sl / cl
    sec2 = 1.0 / (cl * cl)
    W = _OMEGA
    for i in range(9):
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
    # v ba = -C ; phi bg = +C
    for j in range(3):
        for k in range(3):
            Fb[4, j, k] = -C[j, k]
            Fb[8, j, k] = C[j, k]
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
    for j in range(3):
        dd[j] = prm[PRM_ACC_BIAS_F + j]
        dd[3 + j] = prm[PRM_GYR_BIAS_F + j]


@njit(cache=True, inline="always")
def _rows_add(out, r0, Fblk, X, c0, T):
    """out[r0:r0+3, :] += T * Fblk @ X[c0:c0+3, :]"""
    a00, a01, a02 = T * Fblk[0, 0], T * Fblk[0, 1], T * Fblk[0, 2]
    a10, a11, a12 = T * Fblk[1, 0], T * Fblk[1, 1], T * Fblk[1, 2]
    a20, a21, a22 = T * Fblk[2, 0], T * Fblk[2, 1], T * Fblk[2, 2]
    for j in range(X.shape[1]):
        x0 = X[c0, j]
        x1 = X[c0 + 1, j]
        x2 = X[c0 + 2, j]
        out[r0, j] += a00 * x0 + a01 * x1 + a02 * x2
        out[r0 + 1, j] += a10 * x0 + a11 * x1 + a12 * x2
        out[r0 + 2, j] += a20 * x0 + a21 * x1 + a22 * x2


@njit(cache=True)
def phi_times(Fb, dd, T, X, out):
    """``out = (I + F T) X`` for X (15, 15), using the block sparsity of F."""
    n = X.shape[1]
    for i in range(NS):
        for j in range(n):
            out[i, j] = X[i, j]
    # r rows: F_rr dr + dv
    _rows_add(out, 0, Fb[0], X, 0, T)
    for i in range(3):
        for j in range(n):
            out[i, j] += T * X[3 + i, j]
    # v rows
    _rows_add(out, 3, Fb[1], X, 0, T)
    _rows_add(out, 3, Fb[2], X, 3, T)
    _rows_add(out, 3, Fb[3], X, 6, T)
    _rows_add(out, 3, Fb[4], X, 9, T)
    # phi rows
    _rows_add(out, 6, Fb[5], X, 0, T)
    _rows_add(out, 6, Fb[6], X, 3, T)
    _rows_add(out, 6, Fb[7], X, 6, T)
    _rows_add(out, 6, Fb[8], X, 12, T)
    # bias rows
    for i in range(6):
        a = T * dd[i]
        for j in range(n):
            out[9 + i, j] += a * X[9 + i, j]


@njit(cache=True, inline="always")
def _dot3(B, j, W, i, c0):
    return B[j, 0] * W[i, c0] + B[j, 1] * W[i, c0 + 1] + B[j, 2] * W[i, c0 + 2]


@njit(cache=True)
def _times_phi_t_sym(Fb, dd, T, W, P):
    """``P = W (I + F T)^T``, upper triangle computed and mirrored (the result of
    ``Phi P Phi^T`` is symmetric)."""
    for i in range(NS):
        for j in range(i, NS):
            if j < 3:
                s = _dot3(Fb[0], j, W, i, 0) + W[i, 3 + j]
            elif j < 6:
                r = j - 3
                s = (_dot3(Fb[1], r, W, i, 0) + _dot3(Fb[2], r, W, i, 3)
                     + _dot3(Fb[3], r, W, i, 6) + _dot3(Fb[4], r, W, i, 9))
            elif j < 9:
                r = j - 6
                s = (_dot3(Fb[5], r, W, i, 0) + _dot3(Fb[6], r, W, i, 3)
                     + _dot3(Fb[7], r, W, i, 6) + _dot3(Fb[8], r, W, i, 12))
            else:
                s = dd[j - 9] * W[i, j]
            v = W[i, j] + T * s
            P[i, j] = v
            P[j, i] = v


@njit(cache=True)
def propagate_cov(P, Fb, dd, T, C, prm, W1, W2, Phi, store_phi):
    """``P <- Phi P Phi^T + Q_d`` over ``T`` seconds; ``W1`` (15, 15) scratch (``W2`` unused).

    If ``store_phi``, ``Phi`` (15, 15) receives ``I + F T`` (for the smoother)."""
    phi_times(Fb, dd, T, P, W1)          # W1 = Phi P
    _times_phi_t_sym(Fb, dd, T, W1, P)   # P = W1 Phi^T, symmetric
    # Q_d = G Q G^T T: velocity and attitude noise rotated to n, biases diagonal
    for blk in range(2):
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
    if store_phi:
        for i in range(NS):
            for j in range(NS):
                Phi[i, j] = 1.0 if i == j else 0.0
        phi_times(Fb, dd, T, Phi.copy(), Phi)


@njit(cache=True)
def _inv3(S, Si):
    a, b, c = S[0, 0], S[0, 1], S[0, 2]
    d, e, f = S[1, 0], S[1, 1], S[1, 2]
    g, h, k = S[2, 0], S[2, 1], S[2, 2]
    A_ = e * k - f * h
    B_ = -(d * k - f * g)
    C_ = d * h - e * g
    det = a * A_ + b * B_ + c * C_
    if not det > 0.0:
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


@njit(cache=True)
def _update(P, H, y, R, gate, dx, K, S, Si, PHt, W1, W2, no_yaw):
    """One 3-dimensional update. Returns (nis, accepted). ``dx`` gets ``K y`` if accepted
    (or if ``gate`` < 0: forced)."""
    # PHt = P H^T (15, 3); S = H P H^T + R
    for i in range(NS):
        for j in range(3):
            s = 0.0
            for k in range(NS):
                s += P[i, k] * H[j, k]
            PHt[i, j] = s
    for i in range(3):
        for j in range(3):
            s = 0.0
            for k in range(NS):
                s += H[i, k] * PHt[k, j]
            S[i, j] = s + R[i, j]
    if not _inv3(S, Si):
        return np.inf, False
    nis = 0.0
    for i in range(3):
        for j in range(3):
            nis += y[i] * Si[i, j] * y[j]
    if gate > 0.0 and nis > gate:
        return nis, False
    for i in range(NS):
        for j in range(3):
            K[i, j] = PHt[i, 0] * Si[0, j] + PHt[i, 1] * Si[1, j] + PHt[i, 2] * Si[2, j]
    if no_yaw:
        # heading unknown: only position and velocity follow GNSS; attitude and biases
        # are consider states (their covariance stays consistent through Joseph's form)
        for i in range(6, NS):
            for j in range(3):
                K[i, j] = 0.0
    for i in range(NS):
        dx[i] = K[i, 0] * y[0] + K[i, 1] * y[1] + K[i, 2] * y[2]
    # Joseph form: P = (I - K H) P (I - K H)^T + K R K^T
    for i in range(NS):
        for j in range(NS):
            W1[i, j] = (1.0 if i == j else 0.0) - (K[i, 0] * H[0, j] + K[i, 1] * H[1, j]
                                                   + K[i, 2] * H[2, j])
    for i in range(NS):
        for j in range(NS):
            s = 0.0
            for k in range(NS):
                s += W1[i, k] * P[k, j]
            W2[i, j] = s
    for i in range(NS):
        for j in range(i, NS):
            s = 0.0
            for k in range(NS):
                s += W2[i, k] * W1[j, k]
            kr = 0.0
            for a in range(3):
                for b in range(3):
                    kr += K[i, a] * R[a, b] * K[j, b]
            P[i, j] = s + kr
            P[j, i] = s + kr
    return nis, True


@njit(cache=True)
def _feedback(nav, bias, dx):
    lat, h = nav[0], nav[2]
    R_M, R_N = _radii(lat)
    nav[0] = lat - dx[0] / (R_M + h)
    nav[1] = nav[1] - dx[1] / ((R_N + h) * math.cos(lat))
    nav[2] = h + dx[2]
    nav[3] -= dx[3]
    nav[4] -= dx[4]
    nav[5] -= dx[5]
    qc = np.empty(4)
    tmp = np.empty(4)
    rotvec_quat(dx[6], dx[7], dx[8], qc)
    quat_mul(qc, nav[6:10], tmp)
    nav[6:10] = tmp
    quat_normalize(nav[6:10])
    for i in range(6):
        bias[i] -= dx[9 + i]


@njit(cache=True)
def _after_update(ok, forced, g, col, t, fst, fi, nav, bias, dx, dx_tot, g_status, flag,
                  f_ok, f_rej):
    """Bookkeeping of one GNSS update (column ``col``: 0 position, 1 velocity): feed an
    accepted correction back, or start the rejection clock ``fst[fi]``; returns ``flag``."""
    if ok:
        _feedback(nav, bias, dx)
        for i in range(NS):
            dx_tot[i] += dx[i]
        g_status[g, col] = 3 if forced else 1
        fst[fi] = -1.0
        return flag | f_ok
    g_status[g, col] = 2
    if fst[fi] < 0.0:
        fst[fi] = t
    return flag | f_rej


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
def run(time, dt, dtheta_b, dv_b, g_time, g_lla, g_vel, g_rpos, g_rvel, g_use, g_course,
        nav, bias, P, fst, prm,
        o_time, o_nav, o_sd, o_bias, o_flag, g_innov, g_nis, g_status, g_sdiag,
        store, s_Pprior, s_Ppost, s_Phi, s_dx):
    """Run the filter over IMU increments and GNSS epochs; returns the nodes written.

    IMU: ``time`` (n,) end of each interval [s], ``dt`` (n,) [s], ``dtheta_b``, ``dv_b``
    (n, 3) raw increments (biases are removed here). GNSS (m epochs): ``g_time`` (m,),
    ``g_lla`` (m, 3) [rad, rad, m], ``g_vel`` (m, 3) NED [m/s] (NaN: none), ``g_rpos``,
    ``g_rvel`` (m, 3) variances [m^2, m^2/s^2], ``g_use`` (m,) 1 to use, ``g_course`` (m,)
    course over ground [rad] or NaN where it is not reliable. Outputs per node (rows
    ``o_*``; sized by the caller for at most ``n // cov_steps + m + 1`` nodes) and per GNSS
    epoch (``g_*``). With ``store``, the smoother's ``s_*`` arrays (per node) are filled.
    Returns -1 (state left mid-run) if the output arrays are too short.
    """
    n = time.shape[0]
    m = g_time.shape[0]
    coning = prm[PRM_CONING] != 0.0
    sculling = prm[PRM_SCULLING] != 0.0
    T_cov = prm[PRM_COV_INTERVAL]
    use_vel = prm[PRM_USE_VEL] != 0.0
    l0, l1, l2 = prm[PRM_LEVER], prm[PRM_LEVER + 1], prm[PRM_LEVER + 2]
    C = np.empty((3, 3))
    work = np.empty(32)
    Fb = np.empty((9, 3, 3))
    dd = np.empty(6)
    W1 = np.empty((NS, NS))
    W2 = np.empty((NS, NS))
    Phi = np.empty((NS, NS))
    H = np.zeros((3, NS))
    K = np.empty((NS, 3))
    S = np.empty((3, 3))
    Si = np.empty((3, 3))
    PHt = np.empty((NS, 3))
    R = np.zeros((3, 3))
    y = np.empty(3)
    dx = np.empty(NS)
    dx_tot = np.empty(NS)
    f_n = np.empty(3)
    Ml = np.empty((3, 3))
    Mw = np.empty((3, 3))
    Mx = np.empty((3, 3))
    dth = np.empty(3)
    dvc = np.empty(3)
    g = int(fst[FST_NEXT_GNSS])
    nodes = 0
    for k in range(n):
        h_k = dt[k]
        for j in range(3):
            dth[j] = dtheta_b[k, j] - bias[3 + j] * h_k
            dvc[j] = dv_b[k, j] - bias[j] * h_k
        _mech_step(dth, dvc, h_k, nav, coning, sculling, C, work)
        # C holds C_nb at the start of the interval: accumulate the specific force in n
        for j in range(3):
            fst[FST_SUM_F + j] += C[j, 0] * dvc[0] + C[j, 1] * dvc[1] + C[j, 2] * dvc[2]
            fst[FST_RATE + j] = dth[j] / h_k
        fst[FST_STEPS] += 1.0
        fst[FST_T_IMU] = time[k]
        t_k = time[k]
        # skip GNSS epochs before the first IMU interval
        while g < m and g_time[g] < fst[FST_T_COV]:
            g_status[g, 0] = 0
            g_status[g, 1] = 0
            g += 1
        due = g < m and g_time[g] <= t_k
        if not (due or t_k - fst[FST_T_COV] >= T_cov * (1.0 - 1e-9)):
            continue
        # ---- covariance epoch (node)
        if nodes >= o_time.shape[0]:
            fst[FST_NEXT_GNSS] = g
            return -1
        T = t_k - fst[FST_T_COV]
        quat_dcm(nav[6:10], C)
        for j in range(3):
            f_n[j] = fst[FST_SUM_F + j] / T if T > 0.0 else 0.0
        build_F(nav, f_n, C, prm, Fb, dd)
        propagate_cov(P, Fb, dd, T, C, prm, W1, W2, Phi, store)
        if store:
            for i in range(NS):
                for j in range(NS):
                    s_Phi[nodes, i, j] = Phi[i, j]
                    s_Pprior[nodes, i, j] = P[i, j]
        fst[FST_T_COV] = t_k
        fst[FST_STEPS] = 0.0
        fst[FST_SUM_F] = fst[FST_SUM_F + 1] = fst[FST_SUM_F + 2] = 0.0
        flag = 0
        for i in range(NS):
            dx_tot[i] = 0.0
        # ---- GNSS epochs up to t_k
        while g < m and g_time[g] <= t_k:
            if g_use[g] == 0.0:
                g_status[g, 0] = 0
                g_status[g, 1] = 0
                g += 1
                continue
            lag = t_k - g_time[g]
            lat, lon, hh = nav[0], nav[1], nav[2]
            R_M, R_N = _radii(lat)
            quat_dcm(nav[6:10], C)
            cl0 = C[0, 0] * l0 + C[0, 1] * l1 + C[0, 2] * l2
            cl1 = C[1, 0] * l0 + C[1, 1] * l1 + C[1, 2] * l2
            cl2 = C[2, 0] * l0 + C[2, 1] * l1 + C[2, 2] * l2
            _skew(cl0, cl1, cl2, Ml)
            no_yaw = fst[FST_YAW_PENDING] != 0.0
            # heading from the course over ground, once
            if no_yaw and not math.isnan(g_course[g]):
                _set_yaw(nav, g_course[g])
                if not math.isnan(g_vel[g, 0]):
                    for j in range(3):
                        nav[3 + j] = g_vel[g, j]
                for i in range(NS):
                    P[8, i] = 0.0
                    P[i, 8] = 0.0
                P[8, 8] = prm[PRM_YAW_SD] * prm[PRM_YAW_SD]
                # position and velocity restart from GNSS, uncorrelated with the rest
                for a in range(6):
                    for i in range(NS):
                        if i != a:
                            P[a, i] = 0.0
                            P[i, a] = 0.0
                for a in range(3):
                    P[a, a] = max(P[a, a], g_rpos[g, a])
                    P[3 + a, 3 + a] = max(g_rvel[g, a], 1e-4) if not math.isnan(g_vel[g, 0]) \
                        else 1.0
                fst[FST_YAW_PENDING] = 0.0
                no_yaw = False
                flag |= FLAG_YAW | FLAG_CUT
                g_status[g, 0] = 4
                g_status[g, 1] = 4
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
                    for j in range(NS):
                        H[i, j] = 0.0
                    H[i, i] = 1.0
                    for j in range(3):
                        H[i, 6 + j] = Ml[i, j]
                R[0, 0] = g_rpos[g, 0]
                R[1, 1] = g_rpos[g, 1]
                R[2, 2] = g_rpos[g, 2]
                forced = (fst[FST_REJ_POS] >= 0.0
                          and g_time[g] - fst[FST_REJ_POS] >= prm[PRM_GATE_RESET])
                gate = -1.0 if (forced or no_yaw) else prm[PRM_GATE_POS]
                nis, ok = _update(P, H, y, R, gate, dx, K, S, Si, PHt, W1, W2, no_yaw)
                g_innov[g, 0] = y[0]
                g_innov[g, 1] = y[1]
                g_innov[g, 2] = y[2]
                g_nis[g, 0] = nis
                for j in range(3):
                    g_sdiag[g, j] = S[j, j]
                flag = _after_update(ok, forced, g, 0, g_time[g], fst, FST_REJ_POS, nav, bias, dx,
                                     dx_tot, g_status, flag, FLAG_POS, FLAG_POS_REJ)
            else:
                g_status[g, 0] = 0
            # velocity: antenna velocity
            if use_vel and not math.isnan(g_vel[g, 0]):
                quat_dcm(nav[6:10], C)
                lat, hh = nav[0], nav[2]
                R_M, R_N = _radii(lat)
                rm = 1.0 / (R_M + hh)
                rn = 1.0 / (R_N + hh)
                w_in0 = _OMEGA * math.cos(lat) + nav[4] * rn
                w_in1 = -nav[3] * rm
                w_in2 = -_OMEGA * math.sin(lat) - nav[4] * math.tan(lat) * rn
                wb0, wb1, wb2 = fst[FST_RATE], fst[FST_RATE + 1], fst[FST_RATE + 2]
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
                # v_ant = v + C (w x l) - w_in x (C l)
                y[0] = nav[3] + c0 - (w_in1 * cl2 - w_in2 * cl1) - nav[16] * lag - g_vel[g, 0]
                y[1] = nav[4] + c1 - (w_in2 * cl0 - w_in0 * cl2) - nav[17] * lag - g_vel[g, 1]
                y[2] = nav[5] + c2 - (w_in0 * cl1 - w_in1 * cl0) - nav[18] * lag - g_vel[g, 2]
                for i in range(3):
                    for j in range(NS):
                        H[i, j] = 0.0
                    H[i, 3 + i] = 1.0
                _skew(c0, c1, c2, Mx)
                _skew(w_in0, w_in1, w_in2, Mw)
                _skew(cl0, cl1, cl2, Ml)
                for i in range(3):
                    for j in range(3):
                        H[i, 6 + j] = Mx[i, j] - (Mw[i, 0] * Ml[0, j] + Mw[i, 1] * Ml[1, j]
                                                  + Mw[i, 2] * Ml[2, j])
                # C [l x]
                _skew(l0, l1, l2, Ml)
                for i in range(3):
                    for j in range(3):
                        H[i, 12 + j] = C[i, 0] * Ml[0, j] + C[i, 1] * Ml[1, j] + C[i, 2] * Ml[2, j]
                R[0, 0] = g_rvel[g, 0]
                R[1, 1] = g_rvel[g, 1]
                R[2, 2] = g_rvel[g, 2]
                forced = (fst[FST_REJ_VEL] >= 0.0
                          and g_time[g] - fst[FST_REJ_VEL] >= prm[PRM_GATE_RESET])
                gate = -1.0 if (forced or no_yaw) else prm[PRM_GATE_VEL]
                nis, ok = _update(P, H, y, R, gate, dx, K, S, Si, PHt, W1, W2, no_yaw)
                g_innov[g, 3] = y[0]
                g_innov[g, 4] = y[1]
                g_innov[g, 5] = y[2]
                g_nis[g, 1] = nis
                for j in range(3):
                    g_sdiag[g, 3 + j] = S[j, j]
                flag = _after_update(ok, forced, g, 1, g_time[g], fst, FST_REJ_VEL, nav, bias, dx,
                                     dx_tot, g_status, flag, FLAG_VEL, FLAG_VEL_REJ)
            else:
                g_status[g, 1] = 0
            g += 1
        # ---- node output
        if fst[FST_YAW_PENDING] != 0.0:
            flag |= FLAG_PENDING
        o_time[nodes] = t_k
        for j in range(10):
            o_nav[nodes, j] = nav[j]
        for j in range(NS):
            o_sd[nodes, j] = math.sqrt(max(P[j, j], 0.0))
        for j in range(6):
            o_bias[nodes, j] = bias[j]
        o_flag[nodes] = flag
        if store:
            for i in range(NS):
                s_dx[nodes, i] = dx_tot[i]
                for j in range(NS):
                    s_Ppost[nodes, i, j] = P[i, j]
        nodes += 1
    fst[FST_NEXT_GNSS] = g
    fst[FST_NODES] += nodes
    return nodes


@njit(cache=True)
def rts(s_Pprior, s_Ppost, s_Phi, s_dx, flags, e_out, sd_out):
    """Rauch-Tung-Striebel backward pass over the stored nodes (closed-loop form).

    For node ``j`` the smoothed error of the filter's (corrected) state is
    ``e_j = A_j (e_{j+1} + dx_{j+1})`` with ``A_j = P+_j Phi_{j+1}^T (P-_{j+1})^-1`` and
    ``P^s_j = P+_j + A_j (P^s_{j+1} - P-_{j+1}) A_j^T``; the chain restarts at nodes flagged
    ``FLAG_CUT`` (the heading reset from a course, which is not a linear update), and nodes
    flagged ``FLAG_PENDING`` (heading not yet known: the filter ran with consider states, a
    suboptimal gain the RTS equations do not hold for) keep the filter's solution. Writes
    ``e_out`` (N, 15) and the smoothed 1-sigma ``sd_out`` (N, 15).
    """
    N = s_Ppost.shape[0]
    Ps = s_Ppost[N - 1].copy()
    e = np.zeros(NS)
    e_out[N - 1, :] = 0.0
    for i in range(NS):
        sd_out[N - 1, i] = math.sqrt(max(Ps[i, i], 0.0))
    for j in range(N - 2, -1, -1):
        if flags[j + 1] & FLAG_CUT or flags[j] & FLAG_PENDING:
            Ps = s_Ppost[j].copy()
            e[:] = 0.0
        else:
            # A^T = (P-)^-1 Phi P+   (P symmetric)
            B = s_Phi[j + 1] @ s_Ppost[j]
            Pp = s_Pprior[j + 1]
            At = np.linalg.solve(Pp, B)
            A = At.T.copy()
            v = e + s_dx[j + 1]
            e = A @ v
            Ps = s_Ppost[j] + A @ (Ps - Pp) @ At
            Ps = 0.5 * (Ps + Ps.T)
        for i in range(NS):
            e_out[j, i] = e[i]
            sd_out[j, i] = math.sqrt(max(Ps[i, i], 0.0))
