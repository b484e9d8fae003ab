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
    11..13 sum of f_n   14 time at rest [s]   15 running mean of the vertical acceleration
    [m/s^2]   16 its leaky integral [m/s]   17 running mean square of p_d [m^2]   18 the
    leaky integral of 16 [m]   19 its running mean square [m^2] (15, 16, 18, 19: the open-
    loop guard of 17)   20 running mean square of v_d [m^2/s^2]   21..23 running mean
    square of the n-frame acceleration [m^2/s^4]   24 its fast horizontal mean square
    25 seconds left of the hold of the statistics after a knock   26 running mean of the
    vertical displacement's normalised innovation (the fault test)   27 in a fault at
    the last update (0, 1)   28 faults seen   29 the sample count at the first   30 at
    the latest   31 the knock test's reference in the start-up [m^2/s^4]

Output per sample ``out`` ``(n, OUT_SIZE)``::

    0..3 q_nb   4..6 p_n [m]   7..9 v_n - [v_bar, 0] [m/s]   10..11 variance of the tilt
    errors phi_N, phi_E [rad^2] (of the last update)

(12 columns, 96 bytes a sample: on a long record the output's pages cost as much as the
filter, so nothing else is kept.)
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

FST_SIZE = 32
#: Entries of ``fst`` (the layout above).
FST_COUNT, FST_STEPS, FST_SUM_C, FST_SUM_F, FST_REST, FST_MSP, FST_MSV, FST_MSA, FST_MSAF = \
    0, 1, 2, 11, 14, 15, 18, 21, 24
#: The open-loop guard of the vertical statistics (in the slots of MSP and MSV that the
#: horizontal axes leave unused): the running mean of the vertical acceleration, its leaky
#: velocity and displacement, and that displacement's running mean square.
FST_AZM, FST_VHP, FST_PHP, FST_MSPO = 15, 16, 18, 19
#: The filter's vertical mean square of displacement is held within this factor of the
#: open-loop one (a factor of 2 in sigma_p).
KAPPA_MSP = 4.0
#: A vertical acceleration (interval mean, its running mean removed) beyond this many times
#: the running RMS of the vertical acceleration is a knock: the statistics are held.
KNOCK_SIGMAS = 6.0
#: Seconds left of the hold of the statistics after a knock.
FST_HOLD = 25
#: The running mean of the normalised innovation (``nu / sqrt(S)``, signed) of the vertical
#: displacement.
FST_NIS = 26
#: Its forgetting time [s], and the size beyond which the vertical channel is in a fault: a
#: velocity step the knock test missed (a small knock, a seam of two records) makes the INS
#: displacement ramp away from the wave model's, and the innovations keep one sign, where a
#: sea's change their sign with every wave, however high the wave. On clean simulated seas
#: the size stays below 0.65 (the 24 h buoy of bench_waves, and 10-min records of Hs 0.5-4
#: m); after a 0.2 m/s step or a seam it passes 2.2 (studies/vru_faults.py). The squared
#: innovations told the two apart less well: with a 5-s mean of the NIS beyond 1 as the
#: test, the 24 h buoy's highest waves were taken for six faults, which cost its heave
#: 0.79 m at worst instead of 0.06 m. (10 s and 1.0, or a faster growth of the variance,
#: recovered more slowly.)
NIS_TAU_S = 5.0
NIS_MAX = 1.2
#: While in a fault the vertical velocity's variance grows at this rate [(m/s)^2/s] (its
#: drift then removed within some seconds), and at its start the statistics are held as
#: after a knock. The test runs once the statistics have settled (``stats_tau`` after the
#: start): a filter's own start-up, which a backward run of the delayed mode makes in the
#: middle of a sea, is no fault.
VZ_FAULT_PSD = 0.01
#: A fault lasts until the size falls below ``FAULT_EXIT`` (hysteresis: without it a bias
#: step crossed 1.2 again and again, nine faults for one step). While in a fault the
#: vertical accelerometer bias's variance grows too, at ``FAULT_BA_PSD`` [(m/s^2)^2/s] along
#: the vertical: a bias step also makes the innovations keep one sign, and with the velocity
#: alone to explain it the test made a step of 0.01 m/s^2 cost the delayed heave 2.4 m RMS
#: (0.015 m before the test); with the bias free to move, 0.008 m (realtime 0.03 m, against
#: 2.5 m before the test and 13 m with it). Smaller values did as well; larger ones
#: recovered more slowly from a seam (studies/vru_faults.py).
FAULT_EXIT = 0.6
FAULT_BA_PSD = 1e-6

#: Whether the test above found a fault at the last update (1.0) or not; the faults seen (a
#: knock, or the start of a fault of the test, where no hold was running); the sample count
#: at the first and at the latest (what ``motion`` tells its user).
FST_IN_FAULT, FST_FAULTS, FST_FAULT_AT, FST_FAULT_LAST = 27, 28, 29, 30
#: The knock test's reference in the first ``stats_tau``: the mean of the squared deviations
#: over the updates so far (the running mean square is still its initial guess then, which
#: a sea of short steep waves exceeds: false knocks in every start-up, forward and backward;
#: gating the test off until the statistics settled left real knocks of the first 30 s
#: unguarded, metres of heave error for minutes). The test waits for ``KNOCK_MIN_UPDATES``.
FST_KREF = 31
KNOCK_MIN_UPDATES = 4


@njit(cache=True, inline="always")
def _in_fault(fst, settled):
    """The fault test on ``fst``'s running mean, with its hysteresis."""
    size = abs(fst[FST_NIS])
    return settled and (size > NIS_MAX or (fst[FST_IN_FAULT] == 1.0 and size > FAULT_EXIT))


#: The initial tilt's 1-sigma [rad] when the first sample is not at rest (a start in
#: motion: the sample's specific force is not gravity). With the 5 degrees of a start at rest
#: the filter trusted a levelling that was off by tens of degrees: BROAD trial 30 started at
#: its middle (turning at 1.35 rad/s, |f| 7.2 m/s^2) scored 23.6 deg RMS (VQF 3.9); with 30
#: degrees 11.7 deg, the mean of the ten trials so started 5.3 -> 3.0 deg (45 and 60 degrees:
#: 2.8 and 2.7, beyond where a small-angle error state means much); a simulated vessel's
#: roll over its first 60 s 0.95 -> 0.84 deg RMS, unchanged after.
P0_TILT_MOVING = math.radians(30.0)

OUT_SIZE = 12
#: Columns of ``out``.
OUT_Q, OUT_P, OUT_V, OUT_VAR_ATT = 0, 4, 7, 10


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
def _init(f, w, nom, P, fst, prm):
    """Level the body from one specific-force sample; set the covariance (the tilt's 1-sigma
    ``PRM_P0_TILT`` when the sample looks at rest, ``P0_TILT_MOVING`` when not)."""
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
    still = (math.sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]) < prm[PRM_REST_GYR]
             and abs(math.sqrt(fx * fx + fy * fy + fz * fz) - G0) < prm[PRM_REST_ACC])
    p0_tilt = prm[PRM_P0_TILT] if still else max(prm[PRM_P0_TILT], P0_TILT_MOVING)
    for i in range(2):
        P[ERR_ATT + i, ERR_ATT + i] = p0_tilt ** 2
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
    fst[FST_MSP + 2] = s0 * s0
    fst[FST_MSV + 2] = (s0 * w0) ** 2
    fst[FST_MSPO] = s0 * s0
    for i in range(3):
        fst[FST_MSA + i] = (s0 * w0 * w0) ** 2


@njit(cache=True, inline="always")
def _gain_update(P, dx, Ph, s, inn, c3):
    """The update with one scalar measurement, given ``Ph = P h^T`` and ``s = h P h^T + R``,
    on the upper triangle of ``P`` (the measurement updates read and write only that;
    :func:`_mirror` restores the lower one after them).

    The gain never turns the heading: ``K = Ph / s - delta``, where ``delta`` takes out its
    entries of ``phi_z`` and of the gyro bias along the vertical (``c3``, the n-frame down
    axis in the body), since a displacement or a rest tells nothing about yaw (the wave
    accelerations would otherwise make it look observable). With that gain the Joseph form
    ``P - K Ph^T - Ph K^T + s K K^T`` is exactly ``P - Ph Ph^T / s + s delta delta^T``
    (``delta`` has four non-zeros): a rank-one downdate and a 4 x 4 block.
    """
    inv = 1.0 / s
    dz = Ph[ERR_ATT + 2] * inv
    kb = (Ph[ERR_BG] * c3[0] + Ph[ERR_BG + 1] * c3[1] + Ph[ERR_BG + 2] * c3[2]) * inv
    for i in range(NS):
        dx[i] += Ph[i] * inv * inn
    dx[ERR_ATT + 2] -= dz * inn
    for j in range(3):
        dx[ERR_BG + j] -= kb * c3[j] * inn
    for i in range(NS):
        pi = Ph[i] * inv
        for m in range(i, NS):
            P[i, m] -= pi * Ph[m]
    idx = (ERR_ATT + 2, ERR_BG, ERR_BG + 1, ERR_BG + 2)         # increasing: upper entries
    dl = (dz, kb * c3[0], kb * c3[1], kb * c3[2])
    for i in range(4):
        for m in range(i, 4):
            P[idx[i], idx[m]] += s * dl[i] * dl[m]


@njit(cache=True, inline="always")
def _col(P, a, sign, Ph):
    """``Ph += sign P[:, a]`` read from the upper triangle."""
    for i in range(a):
        Ph[i] += sign * P[i, a]
    for i in range(a, NS):
        Ph[i] += sign * P[a, i]


@njit(cache=True)
def _mirror(P):
    """The lower triangle from the upper one, both free of subnormal numbers (the decoupled
    heading leaves cross-covariances that decay towards 1e-308, where arithmetic is ~100x
    slower)."""
    for i in range(NS):
        for j in range(i + 1, NS):
            v = P[i, j]
            if abs(v) < 1e-150:
                v = 0.0
                P[i, j] = 0.0
            P[j, i] = v


@njit(cache=True)
def _update2(P, dx, a, b, resid, R, Ph, c3):
    """Sequential update with the measurement ``x[a] - x[b] = resid`` (``b < 0``: ``x[a]``),
    the heading kept out of the gain (:func:`_gain_update`; upper triangle)."""
    Ph[:] = 0.0
    _col(P, a, 1.0, Ph)
    if b >= 0:
        _col(P, b, -1.0, Ph)
        s = Ph[a] - Ph[b] + R
        inn = resid - (dx[a] - dx[b])
    else:
        s = Ph[a] + R
        inn = resid - dx[a]
    if s <= 0.0:
        return
    _gain_update(P, dx, Ph, s, inn, c3)


@njit(cache=True)
def _update_row(P, dx, h, resid, R, Ph, c3):
    """Sequential update with the measurement ``h . x = resid`` (a dense row ``h``), the
    heading kept out of the gain (:func:`_gain_update`; upper triangle)."""
    Ph[:] = 0.0
    for j in range(NS):
        if h[j] != 0.0:
            _col(P, j, h[j], Ph)
    s = R
    inn = resid
    for i in range(NS):
        s += h[i] * Ph[i]
        inn -= h[i] * dx[i]
    if s <= 0.0:
        return
    _gain_update(P, dx, Ph, s, inn, c3)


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
def _phi_left(X, Cm, fm, T, ew):
    """``X <- Phi X`` in place, ``Phi`` the transition over ``T`` in closed form.

    With ``A = F T`` (``F`` of the module docstring, ``Fx`` the tilt block of ``[f_n x]``,
    ``C2`` the first two rows of ``C``), ``A^4 = 0`` (the chain ``b_g -> phi -> dv -> dp``),
    so ``Phi = I + A + A^2 / 2 + A^3 / 6`` exactly::

        phi_{N,E} <- b_g: T C2
        dv <- phi: T Fx,  <- b_a: -T C,  <- b_g: T^2/2 Fx C2
        dp <- dv: T,  <- v_bar: -T,  <- phi: T^2/2 Fx,  <- b_a: -T^2/2 C,  <- b_g: T^3/6 Fx C2

    and the wave model of axis ``i`` is ``ew[i] = (e00, e01, e10, e11)``. Column by column:
    ``Z = C2 X_bg`` and ``Y = C X_ba`` once, then the rows that move (the others are
    unchanged), the later blocks first so that each reads the old rows.
    """
    h = 0.5 * T
    t2 = 0.5 * T * T
    t3 = T / 3.0
    f0, f1, f2 = fm[0], fm[1], fm[2]
    for m in range(NS):
        g0, g1, g2 = X[ERR_BG, m], X[ERR_BG + 1, m], X[ERR_BG + 2, m]
        b0, b1, b2 = X[ERR_BA, m], X[ERR_BA + 1, m], X[ERR_BA + 2, m]
        z0 = Cm[0, 0] * g0 + Cm[0, 1] * g1 + Cm[0, 2] * g2
        z1 = Cm[1, 0] * g0 + Cm[1, 1] * g1 + Cm[1, 2] * g2
        y0 = Cm[0, 0] * b0 + Cm[0, 1] * b1 + Cm[0, 2] * b2
        y1 = Cm[1, 0] * b0 + Cm[1, 1] * b1 + Cm[1, 2] * b2
        y2 = Cm[2, 0] * b0 + Cm[2, 1] * b1 + Cm[2, 2] * b2
        a0, a1 = X[ERR_ATT, m], X[ERR_ATT + 1, m]
        v0, v1, v2 = X[ERR_VEL, m], X[ERR_VEL + 1, m], X[ERR_VEL + 2, m]
        # Fx rows over (phi_N, phi_E): (0, -f2), (f2, 0), (-f1, f0)
        u0, u1 = a0 + t3 * z0, a1 + t3 * z1
        X[ERR_POS, m] += T * (v0 - X[ERR_VBAR, m]) + t2 * (-f2 * u1 - y0)
        X[ERR_POS + 1, m] += T * (v1 - X[ERR_VBAR + 1, m]) + t2 * (f2 * u0 - y1)
        X[ERR_POS + 2, m] += T * v2 + t2 * (-f1 * u0 + f0 * u1 - y2)
        s0, s1 = a0 + h * z0, a1 + h * z1
        X[ERR_VEL, m] = v0 + T * (-f2 * s1 - y0)
        X[ERR_VEL + 1, m] = v1 + T * (f2 * s0 - y1)
        X[ERR_VEL + 2, m] = v2 + T * (-f1 * s0 + f0 * s1 - y2)
        X[ERR_ATT, m] = a0 + T * z0
        X[ERR_ATT + 1, m] = a1 + T * z1
        for i in range(3):
            w1, w2 = X[ERR_WI + i, m], X[ERR_WD + i, m]
            X[ERR_WI + i, m] = ew[i, 0] * w1 + ew[i, 1] * w2
            X[ERR_WD + i, m] = ew[i, 2] * w1 + ew[i, 3] * w2


@njit(cache=True)
def _phi_right(X, Cm, fm, T, ew):
    """``X <- X Phi^T`` in place: :func:`_phi_left` on the rows (``(Phi X^T)^T``), each row
    read contiguously."""
    h = 0.5 * T
    t2 = 0.5 * T * T
    t3 = T / 3.0
    f0, f1, f2 = fm[0], fm[1], fm[2]
    for m in range(NS):
        g0, g1, g2 = X[m, ERR_BG], X[m, ERR_BG + 1], X[m, ERR_BG + 2]
        b0, b1, b2 = X[m, ERR_BA], X[m, ERR_BA + 1], X[m, ERR_BA + 2]
        z0 = Cm[0, 0] * g0 + Cm[0, 1] * g1 + Cm[0, 2] * g2
        z1 = Cm[1, 0] * g0 + Cm[1, 1] * g1 + Cm[1, 2] * g2
        y0 = Cm[0, 0] * b0 + Cm[0, 1] * b1 + Cm[0, 2] * b2
        y1 = Cm[1, 0] * b0 + Cm[1, 1] * b1 + Cm[1, 2] * b2
        y2 = Cm[2, 0] * b0 + Cm[2, 1] * b1 + Cm[2, 2] * b2
        a0, a1 = X[m, ERR_ATT], X[m, ERR_ATT + 1]
        v0, v1, v2 = X[m, ERR_VEL], X[m, ERR_VEL + 1], X[m, ERR_VEL + 2]
        u0, u1 = a0 + t3 * z0, a1 + t3 * z1
        X[m, ERR_POS] += T * (v0 - X[m, ERR_VBAR]) + t2 * (-f2 * u1 - y0)
        X[m, ERR_POS + 1] += T * (v1 - X[m, ERR_VBAR + 1]) + t2 * (f2 * u0 - y1)
        X[m, ERR_POS + 2] += T * v2 + t2 * (-f1 * u0 + f0 * u1 - y2)
        s0, s1 = a0 + h * z0, a1 + h * z1
        X[m, ERR_VEL] = v0 + T * (-f2 * s1 - y0)
        X[m, ERR_VEL + 1] = v1 + T * (f2 * s0 - y1)
        X[m, ERR_VEL + 2] = v2 + T * (-f1 * s0 + f0 * s1 - y2)
        X[m, ERR_ATT] = a0 + T * z0
        X[m, ERR_ATT + 1] = a1 + T * z1
        for i in range(3):
            w1, w2 = X[m, ERR_WI + i], X[m, ERR_WD + i]
            X[m, ERR_WI + i] = ew[i, 0] * w1 + ew[i, 1] * w2
            X[m, ERR_WD + i] = ew[i, 2] * w1 + ew[i, 3] * w2


@njit(cache=True)
def _propagate(P, Cm, fm, T, prm, wave, ew):
    """``P <- Phi P Phi^T + Q_d`` over an interval ``T`` with mean ``C`` and ``f_n``; the
    wave model of each axis (``wave[i] = (omega_0, zeta, q)``) exactly; ``ew`` receives its
    transition (``(e00, e01, e10, e11)`` per axis).

    ``Phi P Phi^T``: :func:`_phi_left` then :func:`_phi_right` (some 2 x 1 100
    multiply-adds instead of a dense 23-state product).
    """
    for i in range(3):
        w0, z = wave[i, 0], wave[i, 1]
        if i > 0 and w0 == wave[i - 1, 0] and z == wave[i - 1, 1]:
            for j in range(4):
                ew[i, j] = ew[i - 1, j]
        else:
            ew[i, 0], ew[i, 1], ew[i, 2], ew[i, 3] = _expm2(0.0, T, -w0 * w0 * T,
                                                            -2.0 * z * w0 * T)
    # the two products round differently: the upper triangle is taken as the result (the
    # updates use only that; _mirror makes P symmetric after them)
    _phi_left(P, Cm, fm, T, ew)
    _phi_right(P, Cm, fm, T, ew)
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
    _run(f_b, w_b, 0, f_b.shape[0], 1, 1.0, dt, prm, nom, P, fst, out)


@njit(cache=True)
def _run(f_b, w_b, first, n, step, w_sign, dt, prm, nom, P, fst, out):
    """The VRU over the samples ``first, first + step, ...`` (``n`` of them), the angular
    rate times ``w_sign`` (a backward run: ``step = w_sign = -1``); row ``j`` of ``out`` after
    the ``j``-th. Work arrays are allocated once per call, none per sample."""
    C = np.empty((3, 3))
    Co = np.empty((3, 3))
    Cm = np.empty((3, 3))
    fm = np.empty(3)
    dx = np.empty(NS)
    Ph = np.empty(NS)
    c3 = np.empty(3)
    wave = np.empty((3, 3))
    ew = np.empty((3, 4))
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
    for jj in range(n):
        k = first + jj * step
        if fst[FST_COUNT] == 0.0:
            _init(f_b[k], w_b[k], nom, P, fst, prm)
            have_c = False
        q0, q1, q2, q3 = nom[0], nom[1], nom[2], nom[3]
        if not have_c:
            _dcm(q0, q1, q2, q3, C)
        for i in range(3):
            for j in range(3):
                Co[i, j] = C[i, j]
        wx = w_sign * w_b[k, 0] - nom[NOM_BG]
        wy = w_sign * w_b[k, 1] - nom[NOM_BG + 1]
        wz = w_sign * w_b[k, 2] - nom[NOM_BG + 2]
        fx = f_b[k, 0] - nom[NOM_BA]
        fy = f_b[k, 1] - nom[NOM_BA + 1]
        fz = f_b[k, 2] - nom[NOM_BA + 2]
        # q <- q (x) exp(omega dt / 2)
        ax, ay, az = wx * dt, wy * dt, wz * dt
        ang2 = ax * ax + ay * ay + az * az
        if ang2 > 1e-4:
            ang = math.sqrt(ang2)
            s = math.sin(0.5 * ang) / ang
            c = math.cos(0.5 * ang)
        else:
            # series to the 4th order (the next terms < 3e-17 below 0.01 rad per sample)
            s = 0.5 - ang2 * (1.0 / 48.0 - ang2 / 3840.0)
            c = 1.0 - ang2 * (0.125 - ang2 / 384.0)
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
            az = fm[2] + G0
            settled = fst[FST_COUNT] * dt >= prm[PRM_STATS_TAU]
            dev = az - fst[FST_AZM]
            new_fault = False
            n_upd = fst[FST_COUNT] / m_steps
            ref = fst[FST_MSA + 2] if settled else max(fst[FST_MSA + 2], fst[FST_KREF])
            knock = ((settled or n_upd >= KNOCK_MIN_UPDATES)
                     and dev * dev > KNOCK_SIGMAS ** 2 * ref)
            if not knock:
                fst[FST_KREF] += (dev * dev - fst[FST_KREF]) / n_upd      # n_upd >= 1
            if knock:
                # a knock (a slam, a shock, a seam): no sea makes it; the statistics are held
                # while its drift is removed, and the vertical velocity is given its size
                new_fault = fst[FST_HOLD] <= 0.0
                fst[FST_HOLD] = prm[PRM_STATS_TAU]
                P[ERR_VEL + 2, ERR_VEL + 2] += (dev * T) ** 2
            # the fault test (below), once the statistics have settled: at its start the
            # statistics are held as after a knock, for a while only (the model they make
            # must go on following the sea, or a fault of the model itself would last)
            in_fault = _in_fault(fst, settled)
            if in_fault and fst[FST_IN_FAULT] == 0.0:
                new_fault = new_fault or fst[FST_HOLD] <= 0.0
                fst[FST_HOLD] = max(fst[FST_HOLD], prm[PRM_STATS_TAU])
            fst[FST_IN_FAULT] = 1.0 if in_fault else 0.0
            if new_fault:
                if fst[FST_FAULTS] == 0.0:
                    fst[FST_FAULT_AT] = fst[FST_COUNT]
                fst[FST_FAULT_LAST] = fst[FST_COUNT]
                fst[FST_FAULTS] += 1.0
            hold = fst[FST_HOLD] > 0.0
            if hold:
                fst[FST_HOLD] -= T
            else:
                fst[FST_MSP + 2] += alpha * (pz * pz - fst[FST_MSP + 2])
                fst[FST_MSV + 2] += alpha * (vz * vz - fst[FST_MSV + 2])
            # a guard in open loop: the displacement of the measured vertical acceleration
            # (its running mean removed, integrated twice with a leak), which the filter's own
            # errors never reach; the filter's mean square is held within KAPPA_MSP times its
            # mean square, so that a fault that makes the INS drift cannot stretch the wave
            # model that is to remove the drift
            if not hold:
                fst[FST_AZM] += alpha * (az - fst[FST_AZM])
                leak = math.exp(-T / prm[PRM_STATS_TAU])
                fst[FST_VHP] = leak * fst[FST_VHP] + (az - fst[FST_AZM]) * T
                fst[FST_PHP] = leak * fst[FST_PHP] + fst[FST_VHP] * T
                fst[FST_MSPO] += alpha * (fst[FST_PHP] * fst[FST_PHP] - fst[FST_MSPO])
            msp = min(fst[FST_MSP + 2], KAPPA_MSP * fst[FST_MSPO])
            for i in range(3 if not hold else 0):
                ai = fm[i] + (G0 if i == 2 else 0.0)
                fst[FST_MSA + i] += alpha * (ai * ai - fst[FST_MSA + i])
            tc = math.sqrt(msp / max(fst[FST_MSV + 2], 1e-18))
            tc = min(max(tc, prm[PRM_TC_MIN]), prm[PRM_TC_MAX])
            w0 = 1.0 / tc
            for i in range(3):
                rs = prm[PRM_RSCALE_H] if i < 2 else prm[PRM_RSCALE_V]
                if i < 2:
                    sp = math.sqrt(0.5 * (fst[FST_MSA] + fst[FST_MSA + 1])) * tc * tc
                else:
                    sp = math.sqrt(msp)
                sp = min(max(sp, prm[PRM_SIGP_MIN]), prm[PRM_SIGP_MAX])
                wave[i, 0] = w0
                wave[i, 1] = zeta
                wave[i, 2] = 4.0 * zeta * w0 * sp * sp
                rmeas[i] = rs * sp * sp
            _propagate(P, Cm, fm, T, prm, wave, ew)
            for i in range(3):
                x1, x2 = nom[NOM_WI + i], nom[NOM_WD + i]
                nom[NOM_WI + i] = ew[i, 0] * x1 + ew[i, 1] * x2
                nom[NOM_WD + i] = ew[i, 2] * x1 + ew[i, 3] * x2
            dx[:] = 0.0
            for i in range(3):
                c3[i] = C[2, i]
            # the INS displacement is the wave model's (a band-pass process: no mean)
            for i in range(3):
                if i == 2:
                    # the fault test: the vertical innovation against its predicted variance
                    a, b = ERR_POS + 2, ERR_WD + 2
                    s_v = P[a, a] + P[b, b] - 2.0 * P[a, b] + rmeas[2]
                    nu = nom[NOM_P + 2] - nom[NOM_WD + 2] - (dx[a] - dx[b])
                    fst[FST_NIS] += min(1.0, T / NIS_TAU_S) * (nu / math.sqrt(s_v)
                                                               - fst[FST_NIS])
                    if _in_fault(fst, settled):
                        P[ERR_VEL + 2, ERR_VEL + 2] += VZ_FAULT_PSD * T
                        for ia in range(3):         # along the vertical, body frame
                            for ib in range(3):
                                P[ERR_BA + ia, ERR_BA + ib] += (FAULT_BA_PSD * T * c3[ia]
                                                                * c3[ib])
                _update2(P, dx, ERR_POS + i, ERR_WD + i, nom[NOM_P + i] - nom[NOM_WD + i],
                         rmeas[i], Ph, c3)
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
                    _update_row(P, dx, hrow, fm[i], racc, Ph, c3)
            if rest_on and fst[FST_REST] >= prm[PRM_REST_TIME]:
                for i in range(3):
                    # at rest the velocity and the mean velocity are both zero
                    _update2(P, dx, ERR_VEL + i, -1, nom[NOM_V + i], zupt_r, Ph, c3)
                for i in range(2):
                    _update2(P, dx, ERR_VBAR + i, -1, nom[NOM_VBAR + i], zupt_r, Ph, c3)
            _mirror(P)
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
            fst[FST_STEPS] = 0.0
            for i in range(12):
                fst[FST_SUM_C + i] = 0.0
        out[jj, OUT_Q] = nom[0]
        out[jj, OUT_Q + 1] = nom[1]
        out[jj, OUT_Q + 2] = nom[2]
        out[jj, OUT_Q + 3] = nom[3]
        for i in range(3):
            out[jj, OUT_P + i] = nom[NOM_P + i]
            out[jj, OUT_V + i] = nom[NOM_V + i] - (nom[NOM_VBAR + i] if i < 2 else 0.0)
        out[jj, OUT_VAR_ATT] = P[ERR_ATT, ERR_ATT]
        out[jj, OUT_VAR_ATT + 1] = P[ERR_ATT + 1, ERR_ATT + 1]


@njit(cache=True, inline="always")
def _qmul(a0, a1, a2, a3, b0, b1, b2, b3):
    """Hamilton product ``a (x) b`` of [w, x, y, z] quaternions."""
    return (a0 * b0 - a1 * b1 - a2 * b2 - a3 * b3, a0 * b1 + a1 * b0 + a2 * b3 - a3 * b2,
            a0 * b2 - a1 * b3 + a2 * b0 + a3 * b1, a0 * b3 + a1 * b2 - a2 * b1 + a3 * b0)


#: The displacement of a VRU run is averaged in with a weight that grows with the run's age:
#: ``SETTLE_FLOOR`` until ``SETTLE_S``, 1 from ``SETTLE_S + SETTLE_RAMP_S`` on (linear
#: between). A fresh run's displacement is off for its first minute (0.5-0.8 m RMS over the
#: first 30 s of an Hs 2 m sea, realtime), and the plain average of the two runs made the
#: delayed heave's last 30 s 3-7 times worse than the realtime one's (0.15-0.21 m against
#: 0.03-0.05 m on simulated vessels and buoys of Hs 2 m).
SETTLE_S = 30.0
SETTLE_RAMP_S = 60.0
SETTLE_FLOOR = 1e-3


@njit(cache=True, inline="always")
def _settled_weight(age_s):
    if age_s >= SETTLE_S + SETTLE_RAMP_S:
        return 1.0
    return max(SETTLE_FLOOR, (age_s - SETTLE_S) / SETTLE_RAMP_S)


@njit(cache=True, nogil=True)
def vru_delayed_run(f_b, w_b, dt, prm, half, fwd, out, first, stop):
    """The delayed VRU: backward runs over blocks, each fused with the forward run; the
    blocks that start at ``first, first + half, ...`` below ``stop`` (the blocks are
    independent: threads may run disjoint ranges of them at once, the GIL released).

    Block ``[a, a + half)`` is smoothed by a fresh VRU run backwards in time from
    ``a + 2 half`` (the record's end at most) down to ``a``: its output after backward
    sample ``j`` is the state at the sample before, so the backward estimate at ``a + i`` is
    its row ``L - 2 - i`` (``L`` samples in the run; the last row for the run's first sample).
    Then, per block:

    - attitude: the backward heading origin turned onto the forward one (the mean direction
      of the heading differences over the block), then the forward attitude turned towards
      it by the fraction ``1 - w_f`` of their difference, ``w_f = var_b / (var_f + var_b)``
      of the tilt variances (the two-filter weight);
    - displacement and velocity: the average of both runs, each weighted by its age at the
      sample (:func:`_settled_weight`; the backward ones turned by the
      same heading; a backward velocity changes sign);
    - variances: ``var_f var_b / (var_f + var_b)``.

    Parameters
    ----------
    f_b, w_b : (n, 3) ndarray
        As for :func:`vru_run`.
    dt : float
    prm : (PRM_SIZE,) ndarray
    half : int
        Samples per block (>= 1); the look-ahead is ``2 half`` samples.
    fwd : (n, OUT_SIZE) ndarray
        The forward run (:func:`vru_run` from a fresh state).
    out : (n, OUT_SIZE) ndarray
        Written: the fused rows of the blocks run. It may be ``fwd`` itself (each row is
        read before it is written, a block's backward run reads no row of ``fwd``, and a
        block reads and writes only its own rows).
    first, stop : int
        The blocks run: those starting at multiples of ``half`` in ``[first, stop)``.
    """
    n = f_b.shape[0]
    ob = np.empty((min(n, 2 * half), OUT_SIZE))
    nom = np.empty(NOM_SIZE)
    P = np.empty((NS, NS))
    fst = np.empty(FST_SIZE)
    for a in range(first, min(stop, n), half):
        b = min(n, a + half)
        end = min(n, b + half)
        L = end - a
        nom[:] = 0.0
        P[:, :] = 0.0
        fst[:] = 0.0
        _run(f_b, w_b, end - 1, L, -1, -1.0, dt, prm, nom, P, fst, ob)
        sc = 0.0
        ss = 0.0
        for i in range(b - a):
            j = L - 2 - i if i < L - 1 else 0
            e0, _, _, e3 = _qmul(ob[j, 0], ob[j, 1], ob[j, 2], ob[j, 3], fwd[a + i, 0],
                                 -fwd[a + i, 1], -fwd[a + i, 2], -fwd[a + i, 3])
            yaw = 2.0 * math.atan2(e3, e0)
            sc += math.cos(yaw)
            ss += math.sin(yaw)
        d = math.atan2(ss, sc)
        z0, z3 = math.cos(-0.5 * d), math.sin(-0.5 * d)
        cy, sy = math.cos(-d), math.sin(-d)
        for i in range(b - a):
            j = L - 2 - i if i < L - 1 else 0
            k = a + i
            f0, f1, f2, f3 = fwd[k, 0], fwd[k, 1], fwd[k, 2], fwd[k, 3]
            vb0, vb1 = ob[j, OUT_VAR_ATT], ob[j, OUT_VAR_ATT + 1]
            vf0, vf1 = fwd[k, OUT_VAR_ATT], fwd[k, OUT_VAR_ATT + 1]
            w_f = 0.5 * (vb0 + vb1) / max(0.5 * (vb0 + vb1 + vf0 + vf1), 1e-300)
            g0, g1, g2, g3 = _qmul(z0, 0.0, 0.0, z3, ob[j, 0], ob[j, 1], ob[j, 2], ob[j, 3])
            e0, e1, e2, e3 = _qmul(g0, g1, g2, g3, f0, -f1, -f2, -f3)
            if e0 < 0.0:
                e0, e1, e2, e3 = -e0, -e1, -e2, -e3
            s = math.sqrt(e1 * e1 + e2 * e2 + e3 * e3)
            ang = 2.0 * math.asin(min(s, 1.0))
            inv = 1.0 / max(s, 1e-300)
            hh = 0.5 * (1.0 - w_f) * ang
            ch, sh = math.cos(hh), math.sin(hh) * inv
            out[k, 0], out[k, 1], out[k, 2], out[k, 3] = _qmul(ch, sh * e1, sh * e2, sh * e3,
                                                               f0, f1, f2, f3)
            # each run's weight by its age at this sample: a run in its start-up (the forward
            # one at the record's start, the last blocks' backward ones at its end) is not
            # averaged in at full weight
            rf = _settled_weight(k * dt)
            rb = _settled_weight((end - 1 - k) * dt)
            for c0, sign in ((OUT_P, 1.0), (OUT_V, -1.0)):
                x, y = sign * ob[j, c0], sign * ob[j, c0 + 1]
                bx, by, bz = cy * x - sy * y, sy * x + cy * y, sign * ob[j, c0 + 2]
                if rf == rb:                # (the sums in the order they had)
                    out[k, c0] = 0.5 * (fwd[k, c0] + cy * x - sy * y)
                    out[k, c0 + 1] = 0.5 * (fwd[k, c0 + 1] + sy * x + cy * y)
                    out[k, c0 + 2] = 0.5 * (fwd[k, c0 + 2] + bz)
                else:
                    wf = rf / (rf + rb)
                    out[k, c0] = wf * fwd[k, c0] + (1.0 - wf) * bx
                    out[k, c0 + 1] = wf * fwd[k, c0 + 1] + (1.0 - wf) * by
                    out[k, c0 + 2] = wf * fwd[k, c0 + 2] + (1.0 - wf) * bz
            for c in range(OUT_VAR_ATT, OUT_SIZE):
                vf, vb = fwd[k, c], ob[j, c]
                out[k, c] = vf * vb / max(vf + vb, 1e-300)


@njit(cache=True)
def lever_arm_terms(q, omega_b, l_b, arm, dv):
    """``arm = C_nb l_b`` and ``dv = C_nb (omega_b x l_b)`` of each sample.

    Parameters
    ----------
    q : (n, 4) ndarray
        ``q_nb`` [w, x, y, z].
    omega_b : (n, 3) ndarray
        Angular rate [rad/s], body FRD.
    l_b : (3,) ndarray
        The lever arm [m], body FRD.
    arm, dv : (n, 3) ndarray
        Written [m], [m/s].
    """
    C = np.empty((3, 3))
    lx, ly, lz = l_b[0], l_b[1], l_b[2]
    for k in range(q.shape[0]):
        _dcm(q[k, 0], q[k, 1], q[k, 2], q[k, 3], C)
        wx, wy, wz = omega_b[k, 0], omega_b[k, 1], omega_b[k, 2]
        cx, cy, cz = wy * lz - wz * ly, wz * lx - wx * lz, wx * ly - wy * lx
        for i in range(3):
            arm[k, i] = C[i, 0] * lx + C[i, 1] * ly + C[i, 2] * lz
            dv[k, i] = C[i, 0] * cx + C[i, 1] * cy + C[i, 2] * cz


@njit(cache=True)
def vessel_to_level(surge, sway, yaw_deg, out):
    """North and east ``out`` (n, 2) of horizontal vectors given as surge (forward along the
    yaw) and sway (to starboard), the yaw in degrees (``MOTION.csv``'s columns): the inverse
    of :func:`vessel_columns`' turn. Elementwise: a record in pieces gives the numbers of one
    call, bit for bit."""
    for k in range(surge.shape[0]):
        yaw = math.radians(yaw_deg[k])
        c, s = math.cos(yaw), math.sin(yaw)
        out[k, 0] = surge[k] * c - sway[k] * s
        out[k, 1] = surge[k] * s + sway[k] * c


@njit(cache=True, inline="always")
def _field_row(q, mag_b, k, C, h, j):
    """Row ``j`` of ``h`` from sample ``k``: :func:`level_field`'s ``(N, -E)``, or ``(0, 0)``
    where the horizontal field is below ``1e-3`` of the whole (``C`` scratch)."""
    _dcm(q[k, 0], q[k, 1], q[k, 2], q[k, 3], C)
    mx, my, mz = mag_b[k, 0], mag_b[k, 1], mag_b[k, 2]
    n = C[0, 0] * mx + C[0, 1] * my + C[0, 2] * mz
    e = C[1, 0] * mx + C[1, 1] * my + C[1, 2] * mz
    if n * n + e * e <= 1e-6 * (mx * mx + my * my + mz * mz) or n * n + e * e == 0.0:
        h[j, 0] = h[j, 1] = 0.0
    else:
        h[j, 0], h[j, 1] = n, -e


@njit(cache=True)
def level_field(q, mag_b, h):
    """The magnetometer's horizontal field in the level frame of ``q`` (``q_nb`` [w, x, y,
    z]), turned so that its angle is the heading of magnetic north's frame in that one:
    ``h[k] = (N, -E)`` of ``C_nb mag_b[k]``. Its angle ``atan2(h[k, 1], h[k, 0])`` is what
    turns ``q``'s heading into the magnetic heading (0 where ``q``'s north is magnetic
    north). A sample whose horizontal field is below ``1e-3`` of the whole (zero, or
    vertical) gives ``(0, 0)``: no heading (:func:`track_heading` skips it)."""
    C = np.empty((3, 3))
    for k in range(q.shape[0]):
        _field_row(q, mag_b, k, C, h, k)


@njit(cache=True)
def track_heading(h, alpha, beta, n_full, st, out):
    """A heading offset and its drift tracked through the angles of ``h`` (n, 2) (the
    level field of :func:`level_field`): an alpha-beta filter, the least-squares line of
    all samples so far until its gains fall to ``alpha``, ``beta``, a fading-memory one after
    that; each sample's innovation wrapped to +/- pi. ``out`` (n, 2): the offset's unit
    vector times ``min(count, n_full) / n_full`` (the weight of two such runs averaged, the
    record's ends where one has seen few samples). A row ``(0, 0)`` (no heading) is skipped:
    the offset goes on with its drift, the count stays. ``st`` (4,): the offset [rad], its
    drift [rad per sample], the count of samples seen, of those used; carried from call to
    call (zeros to start): consecutive calls give the bits of one."""
    two_pi = 2.0 * math.pi
    for k in range(h.shape[0]):
        st[2] += 1.0
        if h[k, 0] == 0.0 and h[k, 1] == 0.0:
            if st[3] > 0.0:
                st[0] += st[1]
                st[0] -= two_pi * math.floor((st[0] + math.pi) / two_pi)
            w = min(st[3], n_full) / n_full
            out[k, 0] = w * math.cos(st[0])
            out[k, 1] = w * math.sin(st[0])
            continue
        z = math.atan2(h[k, 1], h[k, 0])
        st[3] += 1.0
        n = st[3]
        if n == 1.0:
            st[0], st[1] = z, 0.0
        else:
            x = st[0] + st[1]
            e = z - x
            e -= two_pi * math.floor((e + math.pi) / two_pi)
            st[0] = x + max(2.0 * (2.0 * n - 1.0) / (n * (n + 1.0)), alpha) * e
            st[1] += max(6.0 / (n * (n + 1.0)), beta) * e
            st[0] -= two_pi * math.floor((st[0] + math.pi) / two_pi)
        w = min(n, n_full) / n_full
        out[k, 0] = w * math.cos(st[0])
        out[k, 1] = w * math.sin(st[0])


@njit(cache=True, inline="always")
def _turn_row(q, k, d, q_out):
    """``q_out[k] = R_z(d) q[k]`` (``d`` [rad], a left product with ``(cos d/2, 0, 0,
    sin d/2)``)."""
    c, s = math.cos(0.5 * d), math.sin(0.5 * d)
    w, x, y, z = q[k, 0], q[k, 1], q[k, 2], q[k, 3]
    q_out[k, 0] = c * w - s * z
    q_out[k, 1] = c * x - s * y
    q_out[k, 2] = c * y + s * x
    q_out[k, 3] = c * z + s * w


@njit(cache=True)
def mag_heading_causal(q, mag_b, alpha, beta, n_full, st, q_out):
    """:func:`level_field`, :func:`track_heading` and :func:`turn_quaternion` in one pass
    (realtime: no arrays between them): ``q_out[k]`` is ``q[k]`` with its heading turned
    by the tracked offset (none before the first sample with a horizontal field). ``st``
    (4,) as :func:`track_heading`'s, carried from call to call."""
    C = np.empty((3, 3))
    h = np.empty((1, 2))
    o = np.empty((1, 2))
    for k in range(q.shape[0]):
        _field_row(q, mag_b, k, C, h, 0)
        track_heading(h, alpha, beta, n_full, st, o)
        _turn_row(q, k, st[0] if st[3] > 0.0 else 0.0, q_out)


@njit(cache=True)
def turn_quaternion(q, h, q_out):
    """``q_out[k] = R_z(d) q[k]`` with ``d = atan2(h[k, 1], h[k, 0])``: the attitude's heading
    turned by ``d`` about the down axis (its roll and pitch unchanged)."""
    for k in range(q.shape[0]):
        _turn_row(q, k, math.atan2(h[k, 1], h[k, 0]), q_out)


@njit(cache=True)
def turn_heading(q_from, q_to, r_n, v_n):
    """Turn the level-frame vectors ``r_n``, ``v_n`` (n, 3) in place about the down axis by
    each sample's yaw of ``q_to`` less that of ``q_from`` (z-y-x, both ``q_nb`` [w, x, y,
    z]): from the level frame of one attitude (its north the heading origin it keeps) into
    that of the other. A vector held in the body keeps its forward and starboard components
    (surge, sway); down is unchanged. Elementwise: a record in pieces gives the numbers of
    one call, bit for bit."""
    for k in range(q_from.shape[0]):
        w, x, y, z = q_from[k, 0], q_from[k, 1], q_from[k, 2], q_from[k, 3]
        yaw_from = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
        w, x, y, z = q_to[k, 0], q_to[k, 1], q_to[k, 2], q_to[k, 3]
        d = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z)) - yaw_from
        c, s = math.cos(d), math.sin(d)
        n, e = r_n[k, 0], r_n[k, 1]
        r_n[k, 0], r_n[k, 1] = c * n - s * e, s * n + c * e
        n, e = v_n[k, 0], v_n[k, 1]
        v_n[k, 0], v_n[k, 1] = c * n - s * e, s * n + c * e


@njit(cache=True)
def column_sums(x, sums):
    """Add the rows of ``x`` (n, m) to ``sums`` (m,), one after the other: consecutive
    pieces of a record give the sums of the whole, bit for bit."""
    for k in range(x.shape[0]):
        for c in range(x.shape[1]):
            sums[c] += x[k, c]


COL_SIZE = 9
#: Columns of :func:`vessel_columns`' ``out``: roll, pitch, yaw [rad]; surge, sway, heave
#: [m]; their rates [m/s].
COL_RPY, COL_SURGE, COL_SWAY, COL_HEAVE, COL_V_SURGE, COL_V_SWAY, COL_V_HEAVE = \
    0, 3, 4, 5, 6, 7, 8


@njit(cache=True)
def vessel_columns(q, r_n, v_n, out):
    """Roll, pitch, yaw (z-y-x) of ``q_nb`` and the level-frame displacement and velocity as
    surge (forward along the yaw), sway (to starboard) and heave (up), one pass.

    Parameters
    ----------
    q : (n, 4) ndarray
        ``q_nb`` [w, x, y, z].
    r_n, v_n : (n, 3) ndarray
        [m], [m/s], north, east, down of the level frame.
    out : (n, COL_SIZE) ndarray
        Written (the layout above).
    """
    for k in range(q.shape[0]):
        w, x, y, z = q[k, 0], q[k, 1], q[k, 2], q[k, 3]
        out[k, COL_RPY] = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
        out[k, COL_RPY + 1] = math.asin(min(1.0, max(-1.0, 2.0 * (w * y - x * z))))
        out[k, COL_RPY + 2] = yaw = math.atan2(2.0 * (w * z + x * y),
                                               1.0 - 2.0 * (y * y + z * z))
        c, s = math.cos(yaw), math.sin(yaw)
        out[k, COL_SURGE] = r_n[k, 0] * c + r_n[k, 1] * s
        out[k, COL_SWAY] = -r_n[k, 0] * s + r_n[k, 1] * c
        out[k, COL_HEAVE] = -r_n[k, 2]
        out[k, COL_V_SURGE] = v_n[k, 0] * c + v_n[k, 1] * s
        out[k, COL_V_SWAY] = -v_n[k, 0] * s + v_n[k, 1] * c
        out[k, COL_V_HEAVE] = -v_n[k, 2]


@njit(cache=True, inline="always")
def _biquads(sos, z, v):
    """One row ``v`` (m,) through the sections ``sos`` in place (transposed direct form II,
    as scipy's ``sosfilt``), their states ``z`` (sections, 2, m)."""
    for c in range(v.shape[0]):
        u = v[c]
        for s in range(sos.shape[0]):
            w = sos[s, 0] * u + z[s, 0, c]
            z[s, 0, c] = sos[s, 1] * u - sos[s, 4] * w + z[s, 1, c]
            z[s, 1, c] = sos[s, 2] * u - sos[s, 5] * w
            u = w
        v[c] = u


@njit(cache=True)
def sos_rows(x, sos, z, out, backward):
    """The rows of ``x`` (n, m) through the sections ``sos`` into ``out`` (which may be
    ``x``), in order or, with ``backward``, from the last row to the first, from and into the
    states ``z`` (sections, 2, m): a record's rows in consecutive calls give the numbers of
    one call, bit for bit (:class:`FiltFilt`)."""
    m = x.shape[1]
    v = np.empty(m)
    n = x.shape[0]
    for i in range(n):
        k = n - 1 - i if backward else i
        for c in range(m):
            v[c] = x[k, c]
        _biquads(sos, z, v)
        for c in range(m):
            out[k, c] = v[c]


class FiltFilt:
    """Zero-phase filtering of the columns of a record given in consecutive pieces: scipy's
    ``sosfiltfilt(sos, x, axis=0)`` with its defaults (odd extension by ``edge`` samples,
    ``1 <= edge < n``; steady-state initial conditions ``zi`` of ``sosfilt_zi``), the same
    numbers bit for bit, in memory bounded by the piece.

    Give the record's first and last ``edge + 1`` rows (for the odd extensions), then every
    row to :meth:`forward` in order, call :meth:`turn`, then every row to :meth:`backward`
    from the end (the pieces in reverse order; each piece may be written over: ``out`` may be
    ``x``). The forward pass's output is what the backward pass reads.

    Parameters
    ----------
    first, last : (edge + 1, m) ndarray
        The record's first and last rows, as they are before filtering.
    sos : (sections, 6) ndarray
    zi : (sections, 2) ndarray
    """

    def __init__(self, first, last, sos, zi):
        edge = first.shape[0] - 1
        m = first.shape[1]
        # the odd extensions: 2 x[0] - x[edge - k] before the record, 2 x[n-1] - x[n-2-k]
        # after it (k = 0 .. edge - 1)
        self.head = 2.0 * first[0] - first[edge:0:-1]
        self.tail = 2.0 * last[edge] - last[edge - 1::-1]
        self.sos = np.ascontiguousarray(sos, dtype=np.float64)
        self.zi = np.ascontiguousarray(zi, dtype=np.float64)
        self.z = np.empty((self.sos.shape[0], 2, m))
        self.z[:, 0, :] = self.zi[:, 0:1] * self.head[0]
        self.z[:, 1, :] = self.zi[:, 1:2] * self.head[0]
        sos_rows(self.head, self.sos, self.z, self.head, False)

    def forward(self, x, out) -> None:
        sos_rows(x, self.sos, self.z, out, False)

    def turn(self) -> None:
        """After the last row forwards: through the extension after the record, and the
        backward pass's start from its last output (the head's backward outputs are not
        needed)."""
        tail = self.tail
        sos_rows(tail, self.sos, self.z, tail, False)
        self.z[:, 0, :] = self.zi[:, 0:1] * tail[-1]
        self.z[:, 1, :] = self.zi[:, 1:2] * tail[-1]
        sos_rows(tail, self.sos, self.z, tail, True)

    def backward(self, x, out) -> None:
        sos_rows(x, self.sos, self.z, out, True)


def sos_filtfilt(x, sos, zi, edge, out):
    """Zero-phase filtering of each column of ``x`` (n, m) into ``out`` (n, m), the whole
    record at once (:class:`FiltFilt`; ``out`` may be ``x``: no array of the record's size
    is allocated)."""
    n = x.shape[0]
    ff = FiltFilt(np.array(x[:edge + 1]), np.array(x[n - edge - 1:]), sos, zi)
    ff.forward(x, out)
    ff.turn()
    ff.backward(out, out)
