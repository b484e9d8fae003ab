"""Kernels of inscomp's vertical reference unit (VRU): attitude, wave displacement and
sensor biases of a body oscillating about a mean position (a ship, a buoy, a hand).

Conventions of :mod:`inscomp._kernels` apply. Frames: ``n`` a local-level NED frame whose
heading origin is the body's heading at the first sample (or the magnetometer's), ``b`` body
FRD. Samples are interval means over ``(t[k-1], t[k]]`` (an integrating IMU).

Nominal state ``nom`` (``NOM_SIZE`` float64)::

    0..3 q_nb [w, x, y, z]   4..6 v_n [m/s]   7..9 p_n: displacement about the mean track [m]
    10..11 mean horizontal velocity v_bar (north, east) [m/s]   12..14 gyro bias b_g [rad/s]
    15..17 accelerometer bias b_a [m/s^2]   18..20 wave-model states x1 [m s]   21..23 wave
    displacement d = x2 [m] (north, east, down)

Mechanisation per sample (flat, non-rotating n: a wave period is short)::

    q <- q (x) q(omega dt),  omega = omega_meas - b_g
    a_n = C_nb (f_meas - b_a) + [0, 0, g]   (C_nb at mid-interval)
    p <- p + (v - v_bar) dt + a_n dt^2 / 2,  v <- v + a_n dt

Error state (``NS`` = 23, every error = estimate - truth, ``C_nb_est = (I - [phi x])
C_nb_true`` as in :mod:`inscomp._kernels.eskf`)::

    dx = [phi (3), dv (3), dp (3), dv_bar (2), db_g (3), db_a (3), x1 (3), x2 (3)]
    phi' = C db_g,  dv' = [f_n x] phi - C db_a   (heading-free: phi_z is not coupled),
    dp' = dv - [dv_bar, 0],  dv_bar' = w,  db' = w (random walks), the wave model below

The covariance is propagated every ``PRM_UPDATE_STEPS`` samples with the interval means of
``C`` and ``f_n`` (``Phi = I + F T + (F T)^2 / 2 + (F T)^3 / 6``). Then the VRU's
measurements, which carry the physics of a body in waves:

a wave model
    the INS displacement ``p_n`` equals the displacement of a wave model, one per axis: a
    second-order band-pass process ``x1' = x2, x2' = -w0^2 x1 - 2 zeta w0 x2 + w`` whose
    output ``d = x2`` has no mean and no power at zero frequency (measurement ``p - d = 0``
    with a variance ``r_scale sigma_p^2``). Its frequency ``w0 = sigma_v / sigma_p`` comes from
    the running statistics of the vertical channel (which a tilt error does not reach), its
    size ``sigma_p`` per axis from the running mean square of the measured acceleration
    (``sigma_a / w0^2``; the vertical from its own displacement), both forgotten over
    ``PRM_STATS_TAU``, with ``q = 4 zeta w0 sigma_p^2``. A tilt error ``phi`` makes a
    horizontal acceleration ``g phi`` whose displacement ``g phi t^2 / 2`` the wave model
    cannot hold: the tilt is observed through two integrations, while the horizontal wave
    accelerations (zero-mean, narrow-band) are explained by the wave states instead of pulling
    the tilt as they pull a filter that reads the accelerometer as gravity. The same states
    give the heave (the vertical ``p``).
heading-free
    A heading error turns the whole horizontal solution, which the zero-mean displacement
    does not see: ``phi_z`` is not coupled in ``F``, and the gains of ``phi_z`` and of the gyro
    bias along the vertical are zeroed (the update is then in Joseph form).
mean acceleration (optional, ``PRM_RACC > 0``)
    the horizontal specific force averaged over the interval is zero with a variance
    ``r_acc sigma_a^2 T_c / T`` (``sigma_a`` the running RMS over ``PRM_ACC_TAU``).
rest (optional)
    when the rate stays below ``PRM_REST_GYR`` and the specific force within
    ``PRM_REST_ACC`` of g for ``PRM_REST_TIME``, a zero-velocity update (``PRM_ZUPT_SD``).

Filter state ``fst`` (``FST_SIZE`` float64)::

    0 count of samples   1 samples since the last update   2..10 sum of C_nb (row-major)
    11..13 sum of f_n   14 time at rest [s]   15..17 running mean square of p (only d is
    used) [m^2]
    18..20 running mean square of v - v_bar (only d is used) [m^2/s^2]   21..23 running mean
    square of the n-frame acceleration [m^2/s^4]   24 its fast horizontal mean square

Output per sample ``out`` ``(n, OUT_SIZE)``::

    0..3 q_nb   4..6 p_n [m]   7..9 v_n - [v_bar, 0] [m/s]   10..12 variance of phi [rad^2]
    13..15 variance of dp [m^2] (both of the last update)
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from inscomp.constants import G0

NOM_SIZE = 24
#: Entries of ``nom`` (the layout above).
NOM_Q, NOM_V, NOM_P, NOM_VBAR, NOM_BG, NOM_BA, NOM_WI, NOM_WD = 0, 4, 7, 10, 12, 15, 18, 21
#: Size of the error state and the first index of each block.
NS = 23
ERR_ATT, ERR_VEL, ERR_POS, ERR_VBAR, ERR_BG, ERR_BA, ERR_WI, ERR_WD = 0, 3, 6, 9, 11, 14, 17, 20
#: Size of the part of the error state whose dynamics depend on the attitude.
NS_CORE = 17

PRM_SIZE = 32
#: Entries of ``prm`` (:func:`pack_vru_params` names them): white-noise PSDs of the gyros
#: [(rad/s)^2/Hz] and accelerometers [(m/s^2)^2/Hz]; random-walk PSDs of the gyro
#: [(rad/s)^2/s] and accelerometer [(m/s^2)^2/s] biases and of v_bar [(m/s)^2/s]; samples per
#: update; forgetting time of the statistics [s]; r_scale horizontal and vertical; clamps of
#: sigma_p [m] and of the time scale 1 / w0 [s]; rest thresholds [rad/s, m/s^2, s] and the
#: ZUPT's 1-sigma [m/s]; the initial 1-sigma of tilt, yaw [rad], velocity [m/s], displacement
#: [m], v_bar [m/s], gyro bias [rad/s], accelerometer bias [m/s^2]; the initial sigma_p [m]
#: and time scale [s]; the wave model's damping ratio; r_acc (0: off), its floor [m/s^2] and
#: averaging time [s].
(PRM_GYR_PSD, PRM_ACC_PSD, PRM_GYR_BIAS_PSD, PRM_ACC_BIAS_PSD, PRM_VBAR_PSD, PRM_UPDATE_STEPS,
 PRM_STATS_TAU, PRM_RSCALE_H, PRM_RSCALE_V, PRM_SIGP_MIN, PRM_SIGP_MAX, PRM_TC_MIN, PRM_TC_MAX,
 PRM_REST_GYR, PRM_REST_ACC, PRM_REST_TIME, PRM_ZUPT_SD, PRM_P0_TILT, PRM_P0_YAW, PRM_P0_VEL,
 PRM_P0_POS, PRM_P0_VBAR, PRM_P0_BG, PRM_P0_BA, PRM_SIGP0, PRM_TC0, PRM_ZETA, PRM_RACC,
 PRM_ACC_FLOOR, PRM_ACC_TAU) = range(30)

FST_SIZE = 26
#: Entries of ``fst`` (the layout above).
FST_COUNT, FST_STEPS, FST_SUM_C, FST_SUM_F, FST_REST, FST_MSP, FST_MSV, FST_MSA, FST_MSAF = \
    0, 1, 2, 11, 14, 15, 18, 21, 24

OUT_SIZE = 16
#: Columns of ``out``.
OUT_Q, OUT_P, OUT_V, OUT_VAR_ATT, OUT_VAR_POS = 0, 4, 7, 10, 13


_PRM_NAMES = ("gyr_psd", "acc_psd", "gyr_bias_psd", "acc_bias_psd", "vbar_psd", "update_steps",
              "stats_tau", "rscale_h", "rscale_v", "sigp_min", "sigp_max", "tc_min", "tc_max",
              "rest_gyr", "rest_acc", "rest_time", "zupt_sd", "p0_tilt", "p0_yaw", "p0_vel",
              "p0_pos", "p0_vbar", "p0_bg", "p0_ba", "sigp0", "tc0", "zeta", "racc",
              "acc_floor", "acc_tau")


def pack_vru_params(**values) -> np.ndarray:
    """``prm`` from its fields by name (the names of ``_PRM_NAMES``, units in the layout
    above); every field must be given."""
    missing = [k for k in _PRM_NAMES if k not in values]
    unknown = [k for k in values if k not in _PRM_NAMES]
    if missing or unknown:
        raise ValueError(f"Expected the VRU parameters {_PRM_NAMES}, missing {missing}, "
                         f"unknown {unknown}")
    prm = np.zeros(PRM_SIZE)
    for i, k in enumerate(_PRM_NAMES):
        prm[i] = float(values[k])
    return prm


def new_vru_state():
    """Fresh ``(nom, P, fst)``: the first sample initialises them."""
    return np.zeros(NOM_SIZE), np.zeros((NS, NS)), np.zeros(FST_SIZE)


@njit(cache=True, inline="always")
def _dcm(q0, q1, q2, q3, C):
    C[0, 0] = 1.0 - 2.0 * (q2 * q2 + q3 * q3)
    C[0, 1] = 2.0 * (q1 * q2 - q0 * q3)
    C[0, 2] = 2.0 * (q1 * q3 + q0 * q2)
    C[1, 0] = 2.0 * (q1 * q2 + q0 * q3)
    C[1, 1] = 1.0 - 2.0 * (q1 * q1 + q3 * q3)
    C[1, 2] = 2.0 * (q2 * q3 - q0 * q1)
    C[2, 0] = 2.0 * (q1 * q3 - q0 * q2)
    C[2, 1] = 2.0 * (q2 * q3 + q0 * q1)
    C[2, 2] = 1.0 - 2.0 * (q1 * q1 + q2 * q2)


@njit(cache=True)
def _init(f, nom, P, fst, prm):
    """Level the body from one specific-force sample; set the covariance."""
    fx, fy, fz = f[0], f[1], f[2]
    roll = math.atan2(-fy, -fz)
    pitch = math.atan2(fx, math.sqrt(fy * fy + fz * fz))
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    nom[:] = 0.0
    nom[NOM_Q + 0] = cr * cp
    nom[NOM_Q + 1] = sr * cp
    nom[NOM_Q + 2] = cr * sp
    nom[NOM_Q + 3] = -sr * sp
    P[:, :] = 0.0
    for i in range(2):
        P[ERR_ATT + i, ERR_ATT + i] = prm[PRM_P0_TILT] ** 2
    P[ERR_ATT + 2, ERR_ATT + 2] = prm[PRM_P0_YAW] ** 2
    s0 = prm[PRM_SIGP0]
    w0 = 1.0 / prm[PRM_TC0]
    for i in range(3):
        P[ERR_VEL + i, ERR_VEL + i] = prm[PRM_P0_VEL] ** 2
        P[ERR_POS + i, ERR_POS + i] = prm[PRM_P0_POS] ** 2
        P[ERR_BG + i, ERR_BG + i] = prm[PRM_P0_BG] ** 2
        P[ERR_BA + i, ERR_BA + i] = prm[PRM_P0_BA] ** 2
        P[ERR_WD + i, ERR_WD + i] = s0 * s0
        P[ERR_WI + i, ERR_WI + i] = (s0 / w0) ** 2
        # the INS starts where the wave model does: the displacement and its model agree
        P[ERR_POS + i, ERR_WD + i] = P[ERR_WD + i, ERR_POS + i] = 0.9 * min(
            P[ERR_POS + i, ERR_POS + i], s0 * s0)
    for i in range(2):
        P[ERR_VBAR + i, ERR_VBAR + i] = prm[PRM_P0_VBAR] ** 2
    fst[:] = 0.0
    for i in range(3):
        fst[FST_MSP + i] = s0 * s0
        fst[FST_MSV + i] = (s0 * w0) ** 2
        fst[FST_MSA + i] = (s0 * w0 * w0) ** 2


@njit(cache=True)
def _update2(P, dx, a, b, resid, R, Ph, K, c3):
    """Sequential update with the measurement ``x[a] - x[b] = resid`` (``b < 0``: ``x[a]``).

    The gain never turns the heading: its rows of ``phi_z`` and of the gyro bias along the
    vertical (``c3``, the n-frame down axis in the body) are zeroed, since a displacement or
    a rest tells nothing about yaw (the wave accelerations would otherwise make it look
    observable). With that gain the covariance is updated in Joseph form.
    """
    if b >= 0:
        s = P[a, a] - 2.0 * P[a, b] + P[b, b] + R
        inn = resid - (dx[a] - dx[b])
        for i in range(NS):
            Ph[i] = P[i, a] - P[i, b]
    else:
        s = P[a, a] + R
        inn = resid - dx[a]
        for i in range(NS):
            Ph[i] = P[i, a]
    if s <= 0.0:
        return
    for i in range(NS):
        K[i] = Ph[i] / s
    K[ERR_ATT + 2] = 0.0
    kb = K[ERR_BG] * c3[0] + K[ERR_BG + 1] * c3[1] + K[ERR_BG + 2] * c3[2]
    for i in range(3):
        K[ERR_BG + i] -= kb * c3[i]
    for i in range(NS):
        dx[i] += K[i] * inn
    # Joseph: P - K Ph^T - Ph K^T + K K^T s
    for i in range(NS):
        for m in range(NS):
            P[i, m] += -K[i] * Ph[m] - Ph[i] * K[m] + K[i] * K[m] * s


@njit(cache=True)
def _update_row(P, dx, h, resid, R, Ph, K, c3):
    """Sequential update with the measurement ``h . x = resid`` (a dense row ``h``), the
    heading projection of :func:`_update2`, Joseph form."""
    s = R
    inn = resid
    for i in range(NS):
        acc = 0.0
        for j in range(NS):
            acc += P[i, j] * h[j]
        Ph[i] = acc
        s += h[i] * acc
        inn -= h[i] * dx[i]
    if s <= 0.0:
        return
    for i in range(NS):
        K[i] = Ph[i] / s
    K[ERR_ATT + 2] = 0.0
    kb = K[ERR_BG] * c3[0] + K[ERR_BG + 1] * c3[1] + K[ERR_BG + 2] * c3[2]
    for i in range(3):
        K[ERR_BG + i] -= kb * c3[i]
    for i in range(NS):
        dx[i] += K[i] * inn
    for i in range(NS):
        for m in range(NS):
            P[i, m] += -K[i] * Ph[m] - Ph[i] * K[m] + K[i] * K[m] * s


@njit(cache=True, inline="always")
def _expm2(a, b, c, d):
    """exp of the 2x2 matrix [[a, b], [c, d]] (Cayley-Hamilton)."""
    s = 0.5 * (a + d)
    det = a * d - b * c
    disc = s * s - det
    if disc >= 0.0:
        q = math.sqrt(disc)
        ch = math.cosh(q)
        sh = math.sinh(q) / q if q > 1e-12 else 1.0
    else:
        q = math.sqrt(-disc)
        ch = math.cos(q)
        sh = math.sin(q) / q
    e = math.exp(s)
    return (e * (ch + sh * (a - s)), e * sh * b, e * sh * c, e * (ch + sh * (d - s)))


@njit(cache=True)
def _nonzeros(B, c, cols, vals, cnt):
    """The non-zeros of the leading ``c x c`` block of ``B`` by row (``cnt[i]`` in row i)."""
    nz = 0
    for i in range(c):
        cnt[i] = 0
        for j in range(c):
            v = B[i, j]
            if v != 0.0:
                cols[nz] = j
                vals[nz] = v
                nz += 1
                cnt[i] += 1


@njit(cache=True)
def _sparse_times(A, B, out, c, cols, vals, cnt):
    """``out = A @ B`` on the leading ``c x c`` blocks, ``B`` sparse (its non-zeros by row)."""
    _nonzeros(B, c, cols, vals, cnt)
    for i in range(c):
        for m in range(c):
            out[i, m] = 0.0
    start = 0
    for k in range(c):
        for q in range(start, start + cnt[k]):
            j, v = cols[q], vals[q]
            for i in range(c):
                a = A[i, k]
                if a != 0.0:
                    out[i, j] += a * v
        start += cnt[k]


@njit(cache=True)
def _sparse_square(A, out, c, cols, vals, cnt):
    """``out = A @ A`` on the leading ``c x c`` blocks (``A`` sparse)."""
    _sparse_times(A, A, out, c, cols, vals, cnt)


@njit(cache=True)
def _propagate(P, Cm, fm, T, prm, wave, F, Phi, work, work2, cols, vals, cnt):
    """``P <- Phi P Phi^T + Q_d`` over an interval ``T`` with mean ``C`` and ``f_n``; the
    wave model of each axis (``wave[i] = (omega_0, zeta, q)``) exactly."""
    F[:, :] = 0.0
    # heading-free: a heading error turns the whole horizontal solution, which the wave
    # measurements (a zero-mean displacement) do not see, so phi_z is decoupled
    for i in range(3):
        for j in range(3):
            if i < 2:
                F[ERR_ATT + i, ERR_BG + j] = Cm[i, j]
            F[ERR_VEL + i, ERR_BA + j] = -Cm[i, j]
    # [f_n x] on the tilt
    F[ERR_VEL + 0, ERR_ATT + 1] = -fm[2]
    F[ERR_VEL + 1, ERR_ATT + 0] = fm[2]
    F[ERR_VEL + 2, ERR_ATT + 0] = -fm[1]
    F[ERR_VEL + 2, ERR_ATT + 1] = fm[0]
    for i in range(3):
        F[ERR_POS + i, ERR_VEL + i] = 1.0
    F[ERR_POS + 0, ERR_VBAR + 0] = -1.0
    F[ERR_POS + 1, ERR_VBAR + 1] = -1.0
    # core: Phi = I + A + A^2/2 + A^3/6, A = F T
    for i in range(NS_CORE):
        for j in range(NS_CORE):
            F[i, j] *= T
    c = NS_CORE
    _sparse_square(F, work, c, cols, vals, cnt)
    _sparse_times(work, F, work2, c, cols, vals, cnt)
    Phi[:, :] = 0.0
    for i in range(c):
        for j in range(c):
            Phi[i, j] = F[i, j] + 0.5 * work[i, j] + work2[i, j] / 6.0
        Phi[i, i] += 1.0
    # wave model per axis: x1' = x2, x2' = -w0^2 x1 - 2 zeta w0 x2 + w
    for i in range(3):
        w0, z = wave[i, 0], wave[i, 1]
        e00, e01, e10, e11 = _expm2(0.0, T, -w0 * w0 * T, -2.0 * z * w0 * T)
        a, b = ERR_WI + i, ERR_WD + i
        Phi[a, a], Phi[a, b], Phi[b, a], Phi[b, b] = e00, e01, e10, e11
    # P <- Phi P Phi^T over the non-zeros of Phi (a few per row)
    nz = 0
    for i in range(NS):
        cnt[i] = 0
        for j in range(NS):
            v = Phi[i, j]
            if v != 0.0:
                cols[nz] = j
                vals[nz] = v
                nz += 1
                cnt[i] += 1
    start = 0
    for i in range(NS):
        for m in range(NS):
            acc = 0.0
            for q in range(start, start + cnt[i]):
                acc += vals[q] * P[cols[q], m]
            work[i, m] = acc
        start += cnt[i]
    start = 0
    for i in range(NS):
        for m in range(NS):
            acc = 0.0
            for q in range(start, start + cnt[i]):
                acc += work[m, cols[q]] * vals[q]
            P[m, i] = acc
        start += cnt[i]
    qg = prm[PRM_GYR_PSD] * T
    qa = prm[PRM_ACC_PSD] * T
    for i in range(3):
        if i < 2:
            P[ERR_ATT + i, ERR_ATT + i] += qg
        P[ERR_VEL + i, ERR_VEL + i] += qa
        P[ERR_POS + i, ERR_POS + i] += qa * T * T / 3.0
        P[ERR_POS + i, ERR_VEL + i] += qa * T / 2.0
        P[ERR_VEL + i, ERR_POS + i] += qa * T / 2.0
        P[ERR_BG + i, ERR_BG + i] += prm[PRM_GYR_BIAS_PSD] * T
        P[ERR_BA + i, ERR_BA + i] += prm[PRM_ACC_BIAS_PSD] * T
        qw = wave[i, 2]
        a, b = ERR_WI + i, ERR_WD + i
        P[a, a] += qw * T * T * T / 3.0
        P[a, b] += qw * T * T / 2.0
        P[b, a] += qw * T * T / 2.0
        P[b, b] += qw * T
    for i in range(2):
        P[ERR_VBAR + i, ERR_VBAR + i] += prm[PRM_VBAR_PSD] * T
    return Phi


@njit(cache=True)
def vru_run(f_b, w_b, dt, prm, nom, P, fst, out):
    """Run the VRU over ``n`` samples; state in and out (see the module docstring).

    Parameters
    ----------
    f_b : (n, 3) ndarray
        Specific force [m/s^2], body FRD.
    w_b : (n, 3) ndarray
        Angular rate [rad/s], body FRD.
    dt : float
        Sample interval [s].
    prm : (PRM_SIZE,) ndarray
    nom, P, fst : ndarray
        State (updated in place).
    out : (n, OUT_SIZE) ndarray
        Written.
    """
    n = f_b.shape[0]
    C = np.empty((3, 3))
    Co = np.empty((3, 3))
    Cm = np.empty((3, 3))
    fm = np.empty(3)
    F = np.empty((NS, NS))
    Phi = np.empty((NS, NS))
    work = np.empty((NS, NS))
    work2 = np.empty((NS, NS))
    cols = np.empty(NS * NS, dtype=np.int64)
    vals = np.empty(NS * NS)
    cnt = np.empty(NS, dtype=np.int64)
    dx = np.empty(NS)
    Ph = np.empty(NS)
    Kg = np.empty(NS)
    c3 = np.empty(3)
    wave = np.empty((3, 3))
    hrow = np.empty(NS)
    rmeas = np.empty(3)
    zeta = prm[PRM_ZETA]
    have_c = False
    m_steps = int(prm[PRM_UPDATE_STEPS])
    T = m_steps * dt
    alpha = min(1.0, T / prm[PRM_STATS_TAU])
    zupt_r = prm[PRM_ZUPT_SD] ** 2
    rest_on = prm[PRM_REST_TIME] < 1e8
    rest_gyr, rest_acc = prm[PRM_REST_GYR], prm[PRM_REST_ACC]
    for k in range(n):
        if fst[FST_COUNT] == 0.0:
            _init(f_b[k], nom, P, fst, prm)
            have_c = False
        q0, q1, q2, q3 = nom[0], nom[1], nom[2], nom[3]
        if not have_c:
            _dcm(q0, q1, q2, q3, C)
        for i in range(3):
            for j in range(3):
                Co[i, j] = C[i, j]
        wx = w_b[k, 0] - nom[NOM_BG]
        wy = w_b[k, 1] - nom[NOM_BG + 1]
        wz = w_b[k, 2] - nom[NOM_BG + 2]
        fx = f_b[k, 0] - nom[NOM_BA]
        fy = f_b[k, 1] - nom[NOM_BA + 1]
        fz = f_b[k, 2] - nom[NOM_BA + 2]
        # q <- q (x) exp(omega dt / 2)
        ax, ay, az = wx * dt, wy * dt, wz * dt
        ang2 = ax * ax + ay * ay + az * az
        if ang2 > 1e-12:
            ang = math.sqrt(ang2)
            s = math.sin(0.5 * ang) / ang
            c = math.cos(0.5 * ang)
        else:
            s = 0.5 - ang2 / 48.0
            c = 1.0 - ang2 / 8.0
        r0, r1, r2, r3 = c, ax * s, ay * s, az * s
        n0 = q0 * r0 - q1 * r1 - q2 * r2 - q3 * r3
        n1 = q0 * r1 + q1 * r0 + q2 * r3 - q3 * r2
        n2 = q0 * r2 - q1 * r3 + q2 * r0 + q3 * r1
        n3 = q0 * r3 + q1 * r2 - q2 * r1 + q3 * r0
        nn = 1.0 / math.sqrt(n0 * n0 + n1 * n1 + n2 * n2 + n3 * n3)
        n0 *= nn
        n1 *= nn
        n2 *= nn
        n3 *= nn
        nom[0], nom[1], nom[2], nom[3] = n0, n1, n2, n3
        _dcm(n0, n1, n2, n3, C)
        have_c = True
        for i in range(3):
            for j in range(3):
                Cm[i, j] = 0.5 * (C[i, j] + Co[i, j])
        fn0 = Cm[0, 0] * fx + Cm[0, 1] * fy + Cm[0, 2] * fz
        fn1 = Cm[1, 0] * fx + Cm[1, 1] * fy + Cm[1, 2] * fz
        fn2 = Cm[2, 0] * fx + Cm[2, 1] * fy + Cm[2, 2] * fz
        a0, a1, a2 = fn0, fn1, fn2 + G0
        v0, v1, v2 = nom[NOM_V], nom[NOM_V + 1], nom[NOM_V + 2]
        nom[NOM_P] += (v0 - nom[NOM_VBAR]) * dt + 0.5 * a0 * dt * dt
        nom[NOM_P + 1] += (v1 - nom[NOM_VBAR + 1]) * dt + 0.5 * a1 * dt * dt
        nom[NOM_P + 2] += v2 * dt + 0.5 * a2 * dt * dt
        nom[NOM_V] = v0 + a0 * dt
        nom[NOM_V + 1] = v1 + a1 * dt
        nom[NOM_V + 2] = v2 + a2 * dt
        for i in range(3):
            for j in range(3):
                fst[FST_SUM_C + 3 * i + j] += Cm[i, j]
        fst[FST_SUM_F] += fn0
        fst[FST_SUM_F + 1] += fn1
        fst[FST_SUM_F + 2] += fn2
        fst[FST_COUNT] += 1.0
        fst[FST_STEPS] += 1.0
        if rest_on:
            wn = math.sqrt(wx * wx + wy * wy + wz * wz)
            fnorm = math.sqrt(fx * fx + fy * fy + fz * fz)
            if wn < rest_gyr and abs(fnorm - G0) < rest_acc:
                fst[FST_REST] += dt
            else:
                fst[FST_REST] = 0.0
        if fst[FST_STEPS] >= m_steps:
            inv = 1.0 / fst[FST_STEPS]
            for i in range(3):
                for j in range(3):
                    Cm[i, j] = fst[FST_SUM_C + 3 * i + j] * inv
                fm[i] = fst[FST_SUM_F + i] * inv
            # the wave model follows the sea: its frequency from the vertical channel (which
            # a tilt error does not reach), each axis's size from its measured acceleration
            pz = nom[NOM_P + 2]
            vz = nom[NOM_V + 2]
            fst[FST_MSP + 2] += alpha * (pz * pz - fst[FST_MSP + 2])
            fst[FST_MSV + 2] += alpha * (vz * vz - fst[FST_MSV + 2])
            for i in range(3):
                ai = fm[i] + (G0 if i == 2 else 0.0)
                fst[FST_MSA + i] += alpha * (ai * ai - fst[FST_MSA + i])
            tc = math.sqrt(fst[FST_MSP + 2] / max(fst[FST_MSV + 2], 1e-18))
            tc = min(max(tc, prm[PRM_TC_MIN]), prm[PRM_TC_MAX])
            w0 = 1.0 / tc
            for i in range(3):
                rs = prm[PRM_RSCALE_H] if i < 2 else prm[PRM_RSCALE_V]
                if i < 2:
                    sp = math.sqrt(0.5 * (fst[FST_MSA] + fst[FST_MSA + 1])) * tc * tc
                else:
                    sp = math.sqrt(fst[FST_MSP + 2])
                sp = min(max(sp, prm[PRM_SIGP_MIN]), prm[PRM_SIGP_MAX])
                wave[i, 0] = w0
                wave[i, 1] = zeta
                wave[i, 2] = 4.0 * zeta * w0 * sp * sp
                rmeas[i] = rs * sp * sp
            _propagate(P, Cm, fm, T, prm, wave, F, Phi, work, work2, cols, vals, cnt)
            for i in range(3):
                a, b = ERR_WI + i, ERR_WD + i
                x1, x2 = nom[NOM_WI + i], nom[NOM_WD + i]
                nom[NOM_WI + i] = Phi[a, a] * x1 + Phi[a, b] * x2
                nom[NOM_WD + i] = Phi[b, a] * x1 + Phi[b, b] * x2
            dx[:] = 0.0
            for i in range(3):
                c3[i] = C[2, i]
            # the INS displacement is the wave model's (a band-pass process: no mean)
            for i in range(3):
                _update2(P, dx, ERR_POS + i, ERR_WD + i, nom[NOM_P + i] - nom[NOM_WD + i],
                         rmeas[i], Ph, Kg, c3)
            # the mean horizontal acceleration over the interval is small (zero-mean motion):
            # VQF's inertial-frame low-pass, weighted by the running acceleration variance
            beta = min(1.0, T / prm[PRM_ACC_TAU])
            fst[FST_MSAF] += beta * (0.5 * (fm[0] * fm[0] + fm[1] * fm[1]) - fst[FST_MSAF])
            if prm[PRM_RACC] > 0.0:
                msa_h = max(fst[FST_MSAF], 0.5 * (fm[0] * fm[0] + fm[1] * fm[1]))
                racc = prm[PRM_RACC] * max(msa_h, prm[PRM_ACC_FLOOR] ** 2) * tc / T
                for i in range(2):
                    hrow[:] = 0.0
                    # d(f_n)_i = ([f_n x] phi)_i - (C db_a)_i
                    if i == 0:
                        hrow[ERR_ATT + 1] = -fm[2]
                    else:
                        hrow[ERR_ATT + 0] = fm[2]
                    for j in range(3):
                        hrow[ERR_BA + j] = -Cm[i, j]
                    _update_row(P, dx, hrow, fm[i], racc, Ph, Kg, c3)
            if rest_on and fst[FST_REST] >= prm[PRM_REST_TIME]:
                for i in range(3):
                    # at rest the velocity and the mean velocity are both zero
                    _update2(P, dx, ERR_VEL + i, -1, nom[NOM_V + i], zupt_r, Ph, Kg, c3)
                for i in range(2):
                    _update2(P, dx, ERR_VBAR + i, -1, nom[NOM_VBAR + i], zupt_r, Ph, Kg, c3)
            # feedback: q <- q(phi) (x) q  (C_true = (I + [phi x]) C_est)
            p0, p1, p2 = 0.5 * dx[ERR_ATT], 0.5 * dx[ERR_ATT + 1], 0.5 * dx[ERR_ATT + 2]
            q0, q1, q2, q3 = nom[0], nom[1], nom[2], nom[3]
            m0 = q0 - p0 * q1 - p1 * q2 - p2 * q3
            m1 = q1 + p0 * q0 + p1 * q3 - p2 * q2
            m2 = q2 - p0 * q3 + p1 * q0 + p2 * q1
            m3 = q3 + p0 * q2 - p1 * q1 + p2 * q0
            nn = 1.0 / math.sqrt(m0 * m0 + m1 * m1 + m2 * m2 + m3 * m3)
            nom[0], nom[1], nom[2], nom[3] = m0 * nn, m1 * nn, m2 * nn, m3 * nn
            have_c = False
            for i in range(3):
                nom[NOM_V + i] -= dx[ERR_VEL + i]
                nom[NOM_P + i] -= dx[ERR_POS + i]
                nom[NOM_BG + i] -= dx[ERR_BG + i]
                nom[NOM_BA + i] -= dx[ERR_BA + i]
            for i in range(2):
                nom[NOM_VBAR + i] -= dx[ERR_VBAR + i]
            for i in range(3):
                nom[NOM_WI + i] -= dx[ERR_WI + i]
                nom[NOM_WD + i] -= dx[ERR_WD + i]
            # keep P symmetric, and free of subnormal numbers (the decoupled heading leaves
            # cross-covariances that decay towards 1e-308, where arithmetic is ~100x slower)
            for i in range(NS):
                for j in range(i + 1, NS):
                    s = 0.5 * (P[i, j] + P[j, i])
                    if abs(s) < 1e-150:
                        s = 0.0
                    P[i, j] = s
                    P[j, i] = s
            fst[FST_STEPS] = 0.0
            for i in range(12):
                fst[FST_SUM_C + i] = 0.0
        out[k, OUT_Q] = nom[0]
        out[k, OUT_Q + 1] = nom[1]
        out[k, OUT_Q + 2] = nom[2]
        out[k, OUT_Q + 3] = nom[3]
        for i in range(3):
            out[k, OUT_P + i] = nom[NOM_P + i]
            out[k, OUT_V + i] = nom[NOM_V + i] - (nom[NOM_VBAR + i] if i < 2 else 0.0)
            out[k, OUT_VAR_ATT + i] = P[ERR_ATT + i, ERR_ATT + i]
            out[k, OUT_VAR_POS + i] = P[ERR_POS + i, ERR_POS + i]
