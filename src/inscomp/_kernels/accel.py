"""Per-sample kernels of the thesis pipeline: Kalman denoising, integration, drift compensation.

All arrays are float64, C-contiguous, ``(n, k)`` with time on axis 0 and ``k`` axes on
axis 1. States are updated in place (see the package docstring).

State layouts
-------------
Kalman filter ``st_kf`` ``(k, 11)``:
    ``[a, j, P00, P01, P11, count, steady, K0, K1, Kinf0, Kinf1]`` -- state (acceleration,
    jerk), its covariance, samples seen, 1.0 once steady (then the stored gains ``K0, K1``
    are used), and the steady-state gain of the discrete Riccati equation. The filter turns
    steady when its gain comes within ``KF_STEADY_RTOL`` of ``Kinf`` (it then uses ``Kinf``)
    or when its covariance stops changing bit for bit (``Kinf`` unknown: zeros). Random-walk
    model ``model=0`` (``j`` unused), constant-jerk model ``model=1``.
Integrator ``st_int`` ``(k, 5)``:
    ``[S, S_even, f1, f2, count]`` -- running integral, its value at the last even node,
    the previous two samples of the integrand, samples seen.
Velocity/position ``st_vx`` ``(k, 3)``:
    ``[v, x, count]``.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from inscomp._kernels.lanes import (
    LANES,
    gather,
    gather1,
    gather_col,
    load_flat,
    scatter,
    scatter_col,
    splat,
    store_flat,
)

RECT, TRAP, SIMPSON = 0, 1, 2
RW, CJ = 0, 1
#: Relative distance to the Riccati gain at which the Kalman filter becomes steady.
KF_STEADY_RTOL = 1e-9
NOFILTER = -1  # filter_drift on acceleration that is already filtered


# --------------------------------------------------------------------------------------------
# Kalman filter (one axis per call of the step functions)
# --------------------------------------------------------------------------------------------

@njit(cache=True)
def _kf_init(z, dt, model, r, st, j):
    st[j, 0] = z
    st[j, 1] = 0.0
    st[j, 2] = r
    st[j, 3] = 0.0
    st[j, 4] = 2.0 * r / (dt * dt) if model == CJ else 0.0
    st[j, 5] = 1.0
    st[j, 6] = 0.0


@njit(cache=True, inline="always")
def _kf_gain_step(z, dt, model, a, jerk, g0, g1):
    """One step of the filter at the fixed gains ``g0, g1`` on floats or :mod:`.lanes`
    vectors: returns the new ``(a, jerk)`` (``NOFILTER``: ``z`` is already filtered)."""
    if model == NOFILTER:
        return z, jerk
    if model == RW:
        return (1.0 - g0) * a + g0 * z, jerk
    a_pred = a + dt * jerk
    y = z - a_pred
    return a_pred + g0 * y, jerk + g1 * y


@njit(cache=True, inline="always")
def _kf_fixed(z, dt, model, kf, j):
    """The filter at its fixed gain (steady state), on a local copy ``kf`` of its state:
    the arithmetic of :func:`_kf_step`'s steady branch, without its bookkeeping."""
    if model == NOFILTER:
        return z
    if model == RW:
        # written out: through _kf_gain_step (which reads the unused jerk entries too) the
        # fused loops of filter_drift measured three times slower
        a = (1.0 - kf[j, 7]) * kf[j, 0] + kf[j, 7] * z
        kf[j, 0] = a
        return a
    a, kf[j, 1] = _kf_gain_step(z, dt, model, kf[j, 0], kf[j, 1], kf[j, 7], kf[j, 8])
    kf[j, 0] = a
    return a


@njit(cache=True)
def _kf_step(z, dt, model, q, r, st, j):
    """One predict/update of axis ``j``; returns the filtered acceleration."""
    if st[j, 5] == 0.0:
        _kf_init(z, dt, model, r, st, j)
        return z
    st[j, 5] += 1.0
    if st[j, 6] != 0.0:  # steady state: fixed gains
        return _kf_fixed(z, dt, model, st, j)
    if model == RW:
        p = st[j, 2] + q * dt
        k0 = p / (p + r)
        a = st[j, 0] + k0 * (z - st[j, 0])
        p_new = (1.0 - k0) * p
        if p_new == st[j, 2] or abs(k0 - st[j, 9]) <= KF_STEADY_RTOL * st[j, 9]:
            st[j, 6] = 1.0
            st[j, 7] = k0 if st[j, 9] == 0.0 else st[j, 9]
        st[j, 0] = a
        st[j, 2] = p_new
        return a
    p00 = st[j, 2] + 2.0 * dt * st[j, 3] + dt * dt * st[j, 4] + q * dt * dt * dt / 3.0
    p01 = st[j, 3] + dt * st[j, 4] + q * dt * dt / 2.0
    p11 = st[j, 4] + q * dt
    s = p00 + r
    k0 = p00 / s
    k1 = p01 / s
    a_pred = st[j, 0] + dt * st[j, 1]
    y = z - a_pred
    n00 = (1.0 - k0) * p00
    n01 = (1.0 - k0) * p01
    n11 = p11 - k1 * p01
    near = (abs(k0 - st[j, 9]) <= KF_STEADY_RTOL * abs(st[j, 9])
            and abs(k1 - st[j, 10]) <= KF_STEADY_RTOL * abs(st[j, 10]) and st[j, 9] != 0.0)
    if near or (n00 == st[j, 2] and n01 == st[j, 3] and n11 == st[j, 4]):
        st[j, 6] = 1.0
        st[j, 7] = st[j, 9] if near else k0
        st[j, 8] = st[j, 10] if near else k1
    st[j, 0] = a_pred + k0 * y
    st[j, 1] = st[j, 1] + k1 * y
    st[j, 2] = n00
    st[j, 3] = n01
    st[j, 4] = n11
    return st[j, 0]


@njit(cache=True)
def kf_filter(z, dt, model, q, r, st, out):
    """Filter ``z`` ``(n, k)`` into ``out``; ``q`` ``(k,)`` continuous process-noise PSD,
    ``r`` ``(k,)`` measurement variance per sample."""
    n, k = z.shape
    i = 0
    while i < n and not _kf_steady_all(st, k):
        for j in range(k):
            out[i, j] = _kf_step(z[i, j], dt, model, q[j], r[j], st, j)
        i += 1
    if i == n:
        return
    a = st[:, 0].copy()
    jr = st[:, 1].copy()
    g0 = st[:, 7].copy()
    g1 = st[:, 8].copy()
    c0 = 1.0 - g0
    if model == RW:
        for ii in range(i, n):
            for j in range(k):
                a[j] = c0[j] * a[j] + g0[j] * z[ii, j]
                out[ii, j] = a[j]
    else:
        for ii in range(i, n):
            for j in range(k):
                ap = a[j] + dt * jr[j]
                y = z[ii, j] - ap
                a[j] = ap + g0[j] * y
                jr[j] = jr[j] + g1[j] * y
                out[ii, j] = a[j]
    for j in range(k):
        st[j, 0] = a[j]
        st[j, 1] = jr[j]
        st[j, 5] += n - i


@njit(cache=True)
def _kf_steady_all(st, k):
    for j in range(k):
        if st[j, 6] == 0.0:
            return False
    return True


@njit(cache=True)
def kf_smooth(z, dt, model, q, r, st, out):
    """Offline Rauch-Tung-Striebel smoother of the same models (whole record at once);
    ``st`` a fresh filter state (with its ``Kinf``)."""
    n, k = z.shape
    xf = np.empty((n, 2))
    pf = np.empty((n, 3))
    for j in range(k):
        for i in range(n):
            _kf_step(z[i, j], dt, model, q[j], r[j], st, j)
            xf[i, 0] = st[j, 0]
            xf[i, 1] = st[j, 1]
            pf[i, 0] = st[j, 2]
            pf[i, 1] = st[j, 3]
            pf[i, 2] = st[j, 4]
            if st[j, 6] != 0.0:
                # keep the fixed-point covariance for the steady part
                pf[i, 0] = st[j, 2]
        s0 = xf[n - 1, 0]
        s1 = xf[n - 1, 1]
        out[n - 1, j] = s0
        for i in range(n - 2, -1, -1):
            p00, p01, p11 = pf[i, 0], pf[i, 1], pf[i, 2]
            if model == RW:
                pp = p00 + q[j] * dt
                c = p00 / pp
                s0 = xf[i, 0] + c * (s0 - xf[i, 0])
            else:
                # predicted covariance M = F P F' + Q, gain C = P F' M^-1
                m00 = p00 + 2.0 * dt * p01 + dt * dt * p11 + q[j] * dt * dt * dt / 3.0
                m01 = p01 + dt * p11 + q[j] * dt * dt / 2.0
                m11 = p11 + q[j] * dt
                det = m00 * m11 - m01 * m01
                # P F' = [[p00 + dt p01, p01], [p01 + dt p11, p11]]
                a00 = p00 + dt * p01
                a01 = p01
                a10 = p01 + dt * p11
                a11 = p11
                c00 = (a00 * m11 - a01 * m01) / det
                c01 = (-a00 * m01 + a01 * m00) / det
                c10 = (a10 * m11 - a11 * m01) / det
                c11 = (-a10 * m01 + a11 * m00) / det
                e0 = s0 - (xf[i, 0] + dt * xf[i, 1])
                e1 = s1 - xf[i, 1]
                s0 = xf[i, 0] + c00 * e0 + c01 * e1
                s1 = xf[i, 1] + c10 * e0 + c11 * e1
            out[i, j] = s0


# --------------------------------------------------------------------------------------------
# Integration rules
# --------------------------------------------------------------------------------------------

@njit(cache=True, inline="always")
def _int_scalar(f, dt, rule, even, S, Se, f1, f2):
    """:func:`_int_step` past the first interval, on scalars: returns
    ``(increment, S, S_even, f1, f2)`` updated (``even``: this sample's index is even)."""
    if rule == RECT:
        inc = f * dt
        S += inc
    elif rule == TRAP:
        inc = (f1 + f) * (0.5 * dt)   # = 0.5 (f1 + f) dt exactly (halving is exact)
        S += inc
    elif even:
        s_new = Se + dt / 3.0 * (f2 + 4.0 * f1 + f)
        inc = s_new - S
        Se = s_new
        S = s_new
    else:
        inc = dt / 12.0 * (-f2 + 8.0 * f1 + 5.0 * f)
        S += inc
    return inc, S, Se, f, f1


@njit(cache=True)
def _int_step(f, dt, rule, st, j):
    """Feed sample ``f`` of axis ``j``; return the integral over the interval it closes.

    Rules: 0 rectangular (right end point, ``S += f dt``), 1 trapezoidal, 2 Simpson
    (composite Simpson at even nodes, the 3-point quadratic rule at odd nodes, the trapezoid
    on the first interval only).
    """
    c = st[j, 4]
    if c == 0.0:
        st[j, 2] = f
        st[j, 4] = 1.0
        return 0.0
    use = TRAP if (rule == SIMPSON and c == 1.0) else rule
    inc, st[j, 0], st[j, 1], st[j, 2], st[j, 3] = _int_scalar(
        f, dt, use, int(c) % 2 == 0, st[j, 0], st[j, 1], st[j, 2], st[j, 3])
    st[j, 4] = c + 1.0
    return inc


@njit(cache=True)
def integrate(f, dt, rule, st, out):
    """Cumulative integral of ``f`` ``(n, k)`` into ``out`` (starting from the state)."""
    n, k = f.shape
    for i in range(n):
        for j in range(k):
            _int_step(f[i, j], dt, rule, st, j)
            out[i, j] = st[j, 0]


# --------------------------------------------------------------------------------------------
# Constant drift compensation, thesis eq. 10-14
# --------------------------------------------------------------------------------------------

@njit(cache=True)
def _drift_step(a, dt, rule, d_v, d_p, st_ia, st_iv, st_vx, j):
    """Eq. 11-14 for one sample of axis ``j``: returns nothing, leaves v, x in ``st_vx``."""
    inc_a = _int_step(a, dt, rule, st_ia, j)
    if st_vx[j, 2] == 0.0:
        st_vx[j, 2] = 1.0
        _int_step(st_vx[j, 0], dt, rule, st_iv, j)
        return
    st_vx[j, 2] += 1.0
    v = st_vx[j, 0] + inc_a + d_v          # eq. 11 and 12
    st_vx[j, 0] = v
    inc_v = _int_step(v, dt, rule, st_iv, j)
    st_vx[j, 1] = st_vx[j, 1] + inc_v + d_p  # eq. 13 and 14


@njit(cache=True)
def drift(a, dt, rule, d_v, d_p, st_ia, st_iv, st_vx, v_out, x_out):
    """Velocity and position of ``a`` ``(n, k)`` with per-step gains ``d_v``, ``d_p`` ``(k,)``
    (:func:`filter_drift` without the filter)."""
    k = a.shape[1]
    dummy = np.zeros((k, 11))
    filter_drift(a, dt, NOFILTER, dummy[:, 0], dummy[:, 0], dummy, rule, d_v, d_p, st_ia, st_iv,
                 st_vx, np.empty((0, k)), v_out, x_out)


@njit(cache=True)
def filter_drift(z, dt, model, q, r, st_kf, rule, d_v, d_p, st_ia, st_iv, st_vx,
                 a_out, v_out, x_out):
    """Fused Kalman filter + eq. 11-14 in one pass (no intermediate arrays).

    ``a_out`` may have 0 rows, then the filtered acceleration is not stored.
    """
    n, k = z.shape
    keep_a = a_out.shape[0] == n
    i = 0
    # generic per-sample path until every filter is at its fixed point and every integrator
    # is past its first interval; then the steady loop below (same formulas, state in locals)
    while i < n and not _steady_all(model, st_kf, st_ia, st_iv, k):
        for j in range(k):
            a = z[i, j] if model == NOFILTER else _kf_step(z[i, j], dt, model, q[j], r[j], st_kf, j)
            if keep_a:
                a_out[i, j] = a
            _drift_step(a, dt, rule, d_v[j], d_p[j], st_ia, st_iv, st_vx, j)
            v_out[i, j] = st_vx[j, 0]
            x_out[i, j] = st_vx[j, 1]
        i += 1
    if i < n:
        _filter_drift_steady(z, i, dt, model, st_kf, rule, d_v, d_p, st_ia, st_iv, st_vx,
                             a_out, keep_a, v_out, x_out)


@njit(cache=True)
def _steady_all(model, st_kf, st_ia, st_iv, k):
    for j in range(k):
        if (model != NOFILTER and st_kf[j, 6] == 0.0) or st_ia[j, 4] < 2.0 or st_iv[j, 4] < 2.0:
            return False
    return True


@njit(cache=True, inline="always")
def _int_fixed(f, dt, rule, even, it, j):
    """:func:`_int_scalar` on a local copy ``it`` of an integrator state (past its start)."""
    inc, it[j, 0], it[j, 1], it[j, 2], it[j, 3] = _int_scalar(
        f, dt, rule, even, it[j, 0], it[j, 1], it[j, 2], it[j, 3])
    return inc


@njit(cache=True)
def _store_steady(st_kf, st_ia, st_iv, st_vx, kf, ia, iv, vx, done):
    """Write the local copies back into the states after ``done`` steady samples."""
    for j in range(st_kf.shape[0]):
        for d in range(4):
            st_ia[j, d] = ia[j, d]
            st_iv[j, d] = iv[j, d]
        st_ia[j, 4] += done
        st_iv[j, 4] += done
        st_kf[j, 0] = kf[j, 0]
        st_kf[j, 1] = kf[j, 1]
        st_kf[j, 5] += done
        st_vx[j, 0] = vx[j, 0]
        st_vx[j, 1] = vx[j, 1]
        st_vx[j, 2] += done


@njit(cache=True)
def _filter_drift_steady(z, i0, dt, model, st_kf, rule, d_v, d_p, st_ia, st_iv, st_vx,
                         a_out, keep_a, v_out, x_out):
    """Steady-state form of :func:`filter_drift` (fixed gains, integrators running), on
    local copies of the states."""
    n, k = z.shape
    kf, ia, iv, vx = st_kf.copy(), st_ia.copy(), st_iv.copy(), st_vx.copy()
    cnt = int(st_ia[0, 4])
    for i in range(i0, n):
        even = cnt % 2 == 0
        for j in range(k):
            aj = _kf_fixed(z[i, j], dt, model, kf, j)
            if keep_a:
                a_out[i, j] = aj
            vj = vx[j, 0] + _int_fixed(aj, dt, rule, even, ia, j) + d_v[j]
            vx[j, 0] = vj
            xj = vx[j, 1] + _int_fixed(vj, dt, rule, even, iv, j) + d_p[j]
            vx[j, 1] = xj
            v_out[i, j] = vj
            x_out[i, j] = xj
        cnt += 1
    _store_steady(st_kf, st_ia, st_iv, st_vx, kf, ia, iv, vx, float(n - i0))


# --------------------------------------------------------------------------------------------
# Periodic drift compensation, thesis eq. 15-16 (interpretation: see inscomp.periodic)
# --------------------------------------------------------------------------------------------

@njit(cache=True, inline="always")
def _closed_loop_step(f, prev, c, gain, dt, rule, st, j):
    """Eq. 11 (13): integrate ``f`` over the step from the compensated ``prev``, add the
    constant gain of eq. 12 (14); the first two samples initialise the integrator ``st``."""
    if st[j, 4] < 2.0:
        inc = _int_step(f, dt, rule, st, j)
        return prev if c == 0 else prev + (inc + gain)
    inc, st[j, 0], st[j, 1], st[j, 2], st[j, 3] = _int_scalar(
        f, dt, rule, c % 2 == 0, st[j, 0], st[j, 1], st[j, 2], st[j, 3])
    st[j, 4] += 1.0
    return prev + (inc + gain)


#: Columns of the law's tables: the values of the current block (v-bar, x-bar) and the
#: suffix maxima and minima of the last complete block (those of column ``c`` in
#: ``2 + 2c`` and ``3 + 2c``).
T_V, T_X, T_VMAX, T_VMIN, T_XMAX, T_XMIN = 0, 1, 2, 3, 4, 5


@njit(cache=True, inline="always")
def _row(tab, s, col):
    """Row ``s``, column ``col`` of a group's table ``(L + 1, 6, 4)``, all lanes."""
    return load_flat(tab, (6 * s + col) * LANES, LANES)


@njit(cache=True, inline="always")
def _put(tab, s, col, v):
    store_flat(tab, (6 * s + col) * LANES, LANES, v)


@njit(cache=True)
def _block_suffixes(tab):
    """Suffix maxima and minima of a complete block of a group's table ``(L + 1, 6, 4)``
    (rows ``0..L-1``; row ``L`` holds the neutral -inf/+inf and is left as it is), every
    lane at once."""
    L = tab.shape[0] - 1
    vh = vl = _row(tab, L - 1, T_V)
    xh = xl = _row(tab, L - 1, T_X)
    for s in range(L - 1, -1, -1):
        tv = _row(tab, s, T_V)
        tx = _row(tab, s, T_X)
        vh = max(vh, tv)
        vl = min(vl, tv)
        xh = max(xh, tx)
        xl = min(xl, tx)
        _put(tab, s, T_VMAX, vh)
        _put(tab, s, T_VMIN, vl)
        _put(tab, s, T_XMAX, xh)
        _put(tab, s, T_XMIN, xl)


@njit(cache=True, inline="always")
def _law_step(bar, old, hi, lo, suf_hi, suf_lo, w, D, alpha, beta):
    """Eq. 15 (16) once the tables hold a period (floats, or :mod:`.lanes` vectors).

    ``bar``: this sample's value before the law; ``old``: the value one period ago; ``hi,
    lo``: the running extremes of the current block before ``bar``; ``suf_hi, suf_lo``: those
    of the previous block from this slot on (neutral at the last slot): the peaks of the last
    ``L`` values are ``max(hi, suf_hi, bar)`` and ``min(lo, suf_lo, bar)``; ``w = 1 / L``.
    Returns ``(D, bar - D / L)``.

    The law is serial (each compensated value feeds the next sample), so its speed is the
    chain from one sample's ``bar`` to the next: the peaks take ``bar`` last, and
    ``bar - D / L`` is evaluated as ``bar (1 - alpha/L) + (alpha/L)(old + D_prev) -
    (beta/2L)(top + low)`` -- the same quantity with two operations after the peaks instead
    of five (it differs from the literal order by rounding only).
    """
    s = max(max(hi, suf_hi), bar) + min(min(lo, suf_lo), bar)
    D_new = beta * 0.5 * s + alpha * (bar - old - D)
    return D_new, (bar * (1.0 - alpha * w) + alpha * w * (old + D)) - beta * 0.5 * w * s


#: Samples per tile of the steady law: each group of axes runs a tile at a time, so that
#: the tile's input and output stay in cache for the next group (more than four axes).
LAW_TILE = 4096


@njit(cache=True)
def thesis_law(z, dt, model, q, r, st_kf, rule, period, d_v0, d_p0, alpha_v, beta_v, alpha_p,
               beta_p, st_ia, st_iv, st_vx, st_law, tab, v_out, x_out):
    """Kalman filter and eq. 11-16 per sample with the periodic L data tables.

    ``model`` as for :func:`kf_filter` (``NOFILTER``: ``z`` is already filtered); ``period``
    L [samples]; ``st_law`` ``(k, 7)`` = ``[D_v, D_p, m, max v, min v, max x, min x]``: the
    per-period gains, the number of samples the tables have seen (the law starts when
    ``m >= L``; a law started later than the integration, e.g. once a frequency has locked,
    has ``m = 0``) and the running extremes of the current block; ``tab``
    ``(ceil(k / 4), L + 1, 6, 4)``: the tables of groups of four axes, axis ``j`` in lane
    ``j % 4`` of group ``j // 4``: per slot the values of the current block and the suffix
    extremes of the last complete block (columns ``T_*``), row ``L`` the neutral
    ``-inf, +inf``.

    The peaks over the last ``L`` values are van Herk's sliding maximum made causal: when a
    block is complete its suffix extremes are taken once; the running extremes of the current
    block complete the window ``[m - L + 1, m]`` -- O(1) per sample, exactly the extremes of
    the last ``L`` values. A generic per-sample path runs until the filter is steady and the
    integrators are past their first interval, then :func:`_law_lanes` on the same formulas,
    four axes per vector.
    """
    n, k = z.shape
    L = period
    w = 1.0 / L
    c = int(st_vx[0, 2])
    m = int(st_law[0, 2])
    slot = m % L
    i = 0
    # generic path
    while i < n and not _steady_all(model, st_kf, st_ia, st_iv, k):
        if slot == 0 and m > 0:
            for g in range(tab.shape[0]):
                _block_suffixes(tab[g])
        for j in range(k):
            tj = tab[j // LANES]
            ln = j % LANES
            lw = st_law[j]
            if slot == 0:
                lw[3], lw[4], lw[5], lw[6] = -np.inf, np.inf, -np.inf, np.inf
            a = z[i, j] if model == NOFILTER else _kf_step(z[i, j], dt, model, q[j], r[j], st_kf, j)
            v = _closed_loop_step(a, st_vx[j, 0], c, d_v0[j], dt, rule, st_ia, j)
            old = tj[slot, T_V, ln]
            tj[slot, T_V, ln] = v
            if m >= L:
                lw[0], v = _law_step(v, old, lw[3], lw[4], tj[slot + 1, T_VMAX, ln],
                                     tj[slot + 1, T_VMIN, ln], w, lw[0], alpha_v[j], beta_v[j])
            lw[3] = max(lw[3], tj[slot, T_V, ln])
            lw[4] = min(lw[4], tj[slot, T_V, ln])
            st_vx[j, 0] = v
            x = _closed_loop_step(v, st_vx[j, 1], c, d_p0[j], dt, rule, st_iv, j)
            old = tj[slot, T_X, ln]
            tj[slot, T_X, ln] = x
            if m >= L:
                lw[1], x = _law_step(x, old, lw[5], lw[6], tj[slot + 1, T_XMAX, ln],
                                     tj[slot + 1, T_XMIN, ln], w, lw[1], alpha_p[j], beta_p[j])
            lw[5] = max(lw[5], tj[slot, T_X, ln])
            lw[6] = min(lw[6], tj[slot, T_X, ln])
            st_vx[j, 1] = x
            v_out[i, j] = v
            x_out[i, j] = x
        c += 1
        m += 1
        slot = slot + 1 if slot + 1 < L else 0
        i += 1
    if i < n:
        i0 = i
        while i < n:
            i1 = min(n, i + LAW_TILE)
            for g in range(tab.shape[0]):
                _law_lanes(z, g, i, i1, dt, model, st_kf, rule, L, d_v0, d_p0, alpha_v, beta_v,
                           alpha_p, beta_p, st_ia, st_iv, st_vx, st_law, tab[g], v_out, x_out,
                           c, m, slot)
            c += i1 - i
            m += i1 - i
            slot = (slot + i1 - i) % L
            i = i1
        done = float(n - i0)
        for j in range(k):
            st_kf[j, 5] += done
            st_ia[j, 4] += done
            st_iv[j, 4] += done
    for j in range(k):
        st_vx[j, 2] = float(c)
        st_law[j, 2] = float(m)


@njit(cache=True)
def _law_lanes(z, g, i0, i1, dt, model, kf, rule, L, d_v0, d_p0, alpha_v, beta_v, alpha_p,
               beta_p, ia, iv, vx, law, tab, v_out, x_out, c, m, slot):
    """Steady :func:`thesis_law` over samples ``[i0, i1)`` for the axes of group ``g``, one
    axis per lane of :mod:`.lanes` vectors (fixed filter gains, integrators running): the
    states in registers, block by block of the table ``tab`` ``(L + 1, 6, 4)`` (the suffix
    peaks are taken at a block's start; the inner loop does not look at the block
    position). The counters (samples seen) are left to the caller."""
    j0 = LANES * g
    nl = min(LANES, z.shape[1] - j0)
    a, jerk = gather_col(kf, 0, j0, nl), gather_col(kf, 1, j0, nl)
    g0, g1 = gather_col(kf, 7, j0, nl), gather_col(kf, 8, j0, nl)
    sa, sae, a1, a2 = (gather_col(ia, 0, j0, nl), gather_col(ia, 1, j0, nl),
                       gather_col(ia, 2, j0, nl), gather_col(ia, 3, j0, nl))
    sv, sve, v1, v2 = (gather_col(iv, 0, j0, nl), gather_col(iv, 1, j0, nl),
                       gather_col(iv, 2, j0, nl), gather_col(iv, 3, j0, nl))
    v, x = gather_col(vx, 0, j0, nl), gather_col(vx, 1, j0, nl)
    D_v, D_p = gather_col(law, 0, j0, nl), gather_col(law, 1, j0, nl)
    hv, lv = gather_col(law, 3, j0, nl), gather_col(law, 4, j0, nl)
    hx, lx = gather_col(law, 5, j0, nl), gather_col(law, 6, j0, nl)
    d_v, d_p = gather1(d_v0, j0, nl), gather1(d_p0, j0, nl)
    av, bv = gather1(alpha_v, j0, nl), gather1(beta_v, j0, nl)
    ap, bp = gather1(alpha_p, j0, nl), gather1(beta_p, j0, nl)
    w = 1.0 / L
    even = c % 2 == 0
    i = i0
    while i < i1:
        if slot == 0:
            if m > 0:
                _block_suffixes(tab)
            hv = hx = splat(-np.inf)
            lv = lx = splat(np.inf)
        seg = min(L - slot, i1 - i)
        active = m >= L
        for s in range(slot, slot + seg):
            # eq. 11 and 15 on the velocity, then eq. 13 and 16 on the position, written out:
            # through a shared inline helper this loop measured four times slower
            a, jerk = _kf_gain_step(gather(z, i, j0, nl), dt, model, a, jerk, g0, g1)
            inc, sa, sae, a1, a2 = _int_scalar(a, dt, rule, even, sa, sae, a1, a2)
            vb = v + (inc + d_v)
            old = _row(tab, s, T_V)
            _put(tab, s, T_V, vb)
            if active:
                D_v, v = _law_step(vb, old, hv, lv, _row(tab, s + 1, T_VMAX),
                                   _row(tab, s + 1, T_VMIN), w, D_v, av, bv)
            else:
                v = vb
            hv = max(hv, vb)
            lv = min(lv, vb)
            inc, sv, sve, v1, v2 = _int_scalar(v, dt, rule, even, sv, sve, v1, v2)
            xb = x + (inc + d_p)
            old = _row(tab, s, T_X)
            _put(tab, s, T_X, xb)
            if active:
                D_p, x = _law_step(xb, old, hx, lx, _row(tab, s + 1, T_XMAX),
                                   _row(tab, s + 1, T_XMIN), w, D_p, ap, bp)
            else:
                x = xb
            hx = max(hx, xb)
            lx = min(lx, xb)
            scatter(v_out, i, j0, nl, v)
            scatter(x_out, i, j0, nl, x)
            even = not even
            i += 1
        m += seg
        slot = slot + seg if slot + seg < L else 0
    for col, val in ((0, a), (1, jerk)):
        scatter_col(kf, col, j0, nl, val)
    for col, val in ((0, sa), (1, sae), (2, a1), (3, a2)):
        scatter_col(ia, col, j0, nl, val)
    for col, val in ((0, sv), (1, sve), (2, v1), (3, v2)):
        scatter_col(iv, col, j0, nl, val)
    for col, val in ((0, v), (1, x)):
        scatter_col(vx, col, j0, nl, val)
    for col, val in ((0, D_v), (1, D_p), (3, hv), (4, lv), (5, hx), (6, lx)):
        scatter_col(law, col, j0, nl, val)


# --------------------------------------------------------------------------------------------
# Harmonic resonator Kalman filter (inscomp's periodic method)
# --------------------------------------------------------------------------------------------

@njit(cache=True)
def _harmonic_tv_step(zi, cs, qd_j, r_j, x, p, g, g_inf, flags, j, tol, pht):
    """One time-varying predict/update of axis ``j`` (state ``x``, covariance ``p``)."""
    H = cs.shape[0]
    m = 1 + 2 * H
    for h in range(H):
        c = cs[h, 0]
        s = cs[h, 1]
        i0 = 1 + 2 * h
        x0 = x[i0]
        x1 = x[i0 + 1]
        x[i0] = c * x0 - s * x1
        x[i0 + 1] = s * x0 + c * x1
    if flags[j, 0] > 0.0:
        # P <- F P F' + Q, F block rotation: rows then columns
        for h in range(H):
            c = cs[h, 0]
            s = cs[h, 1]
            i0 = 1 + 2 * h
            for col in range(m):
                p0 = p[i0, col]
                p1 = p[i0 + 1, col]
                p[i0, col] = c * p0 - s * p1
                p[i0 + 1, col] = s * p0 + c * p1
        for h in range(H):
            c = cs[h, 0]
            s = cs[h, 1]
            i0 = 1 + 2 * h
            for row in range(m):
                p0 = p[row, i0]
                p1 = p[row, i0 + 1]
                p[row, i0] = c * p0 - s * p1
                p[row, i0 + 1] = s * p0 + c * p1
        for d in range(m):
            p[d, d] += qd_j[d]
    # gain: H = [1, 1, 0, 1, 0, ...]
    for row in range(m):
        acc = p[row, 0]
        for h in range(H):
            acc += p[row, 1 + 2 * h]
        pht[row] = acc
    sv = pht[0]
    for h in range(H):
        sv += pht[1 + 2 * h]
    sv += r_j
    dist = 0.0
    scale = 0.0
    for row in range(m):
        kn = pht[row] / sv
        dist = max(dist, abs(kn - g_inf[row]))
        scale = max(scale, abs(g_inf[row]))
        g[row] = kn
    for row in range(m):
        for col in range(m):
            p[row, col] -= pht[row] * pht[col] / sv
    if dist <= tol * scale:
        # within tol of the Riccati fixed point: use the fixed-point gain from now on
        flags[j, 1] = 1.0
        for row in range(m):
            g[row] = g_inf[row]
    y = zi - x[0]
    for h in range(H):
        y -= x[1 + 2 * h]
    for row in range(m):
        x[row] += g[row] * y


@njit(cache=True)
def harmonic_kf(z, cs, qd, r, X, P, K, K_inf, flags, v_out, x_out, b_out, tol):
    """Kalman filter on bias + H rotating harmonic oscillators, one axis at a time.

    State per axis ``X`` ``(k, m)``, ``m = 1 + 2H``: ``[b, a_1, a1q, ..., a_H, a_Hq]``:
    accelerometer bias and, per harmonic h, the acceleration component and its quadrature.
    ``cs`` ``(H, 4)`` rows ``[cos(h w dt), sin(h w dt), 1/(h w), 1/(h w)^2]``; ``qd`` ``(k, m)``
    process-noise variances per step; ``r`` ``(k,)`` measurement variance. ``P`` ``(k, m, m)``,
    ``K`` ``(k, m)``, ``flags`` ``(k, 2)`` = ``[count, steady]``. Once the gain is within
    ``tol`` (relative) of ``K_inf`` ``(k, m)``, the steady-state gain of the discrete Riccati
    equation, ``K_inf`` is used from then on (steady state). A ``K_inf`` of zeros never
    matches: the filter then stays time-varying.
    Outputs: velocity, position (both from the harmonics only) and the bias estimate
    (``b_out`` may have 0 rows: not stored).
    """
    n, k = z.shape
    H = cs.shape[0]
    pht = np.empty(1 + 2 * H)
    keep_b = b_out.shape[0] == n
    # time-varying start, axis by axis, until each axis reaches the fixed-point gain
    first = np.empty(k, dtype=np.int64)
    for j in range(k):
        x = X[j]
        i = 0
        while i < n and flags[j, 1] == 0.0:
            _harmonic_tv_step(z[i, j], cs, qd[j], r[j], x, P[j], K[j], K_inf[j], flags, j, tol,
                              pht)
            vel = 0.0
            pos = 0.0
            for h in range(H):
                vel += x[2 + 2 * h] * cs[h, 2]
                pos -= x[1 + 2 * h] * cs[h, 3]
            v_out[i, j] = vel
            x_out[i, j] = pos
            if keep_b:
                b_out[i, j] = x[0]
            flags[j, 0] += 1.0
            i += 1
        first[j] = i
    # steady state: axes catch up one by one to the last one that became steady, then all
    # axes run interleaved (the same formulas either way)
    last = first.max()
    for j in range(k):
        if first[j] < last:
            _harmonic_steady(z[:, j:j + 1], cs, X[j:j + 1], K[j:j + 1], v_out[:, j:j + 1],
                             x_out[:, j:j + 1], b_out[:, j:j + 1] if keep_b else b_out, keep_b,
                             first[j], last)
    if last < n:
        if H == 3:
            _harmonic_steady_h3(z, cs, X, K, v_out, x_out, b_out, keep_b, last, n)
        else:
            _harmonic_steady(z, cs, X, K, v_out, x_out, b_out, keep_b, last, n)
    for j in range(k):
        flags[j, 0] += n - first[j]


@njit(cache=True, inline="always")
def _h3_step(zz, b, a1, q1, a2, q2, a3, q3, g, c1, s1, c2, s2, c3, s3):
    """One fixed-gain step of a 3-harmonic axis (the arithmetic of :func:`_harmonic_steady`,
    unrolled), on floats or on :mod:`.lanes` vectors."""
    r = c1 * a1 - s1 * q1
    q1 = s1 * a1 + c1 * q1
    a1 = r
    r = c2 * a2 - s2 * q2
    q2 = s2 * a2 + c2 * q2
    a2 = r
    r = c3 * a3 - s3 * q3
    q3 = s3 * a3 + c3 * q3
    a3 = r
    y = (zz - b - a2) - (a1 + a3)
    return (b + g[0] * y, a1 + g[1] * y, q1 + g[2] * y, a2 + g[3] * y, q2 + g[4] * y,
            a3 + g[5] * y, q3 + g[6] * y)


@njit(cache=True)
def _harmonic_steady_h3(z, cs, X, K, v_out, x_out, b_out, keep_b, i_from, i_to):
    """:func:`_harmonic_steady` for 3 harmonics (the default), four axes per :mod:`.lanes`
    vector: the same arithmetic (:func:`_h3_step`) in every lane, the states in registers."""
    k = z.shape[1]
    c1, c2, c3 = cs[0, 0], cs[1, 0], cs[2, 0]
    s1, s2, s3 = cs[0, 1], cs[1, 1], cs[2, 1]
    w1, w2, w3 = cs[0, 2], cs[1, 2], cs[2, 2]
    u1, u2, u3 = cs[0, 3], cs[1, 3], cs[2, 3]
    for j0 in range(0, k, LANES):
        nl = min(LANES, k - j0)
        g = (gather_col(K, 0, j0, nl), gather_col(K, 1, j0, nl), gather_col(K, 2, j0, nl),
             gather_col(K, 3, j0, nl), gather_col(K, 4, j0, nl), gather_col(K, 5, j0, nl),
             gather_col(K, 6, j0, nl))
        b, a1, q1 = gather_col(X, 0, j0, nl), gather_col(X, 1, j0, nl), gather_col(X, 2, j0, nl)
        a2, q2 = gather_col(X, 3, j0, nl), gather_col(X, 4, j0, nl)
        a3, q3 = gather_col(X, 5, j0, nl), gather_col(X, 6, j0, nl)
        for i in range(i_from, i_to):
            b, a1, q1, a2, q2, a3, q3 = _h3_step(gather(z, i, j0, nl), b, a1, q1, a2, q2, a3, q3,
                                                 g, c1, s1, c2, s2, c3, s3)
            scatter(v_out, i, j0, nl, q1 * w1 + q2 * w2 + q3 * w3)
            scatter(x_out, i, j0, nl, -(a1 * u1) - a2 * u2 - a3 * u3)
            if keep_b:
                scatter(b_out, i, j0, nl, b)
        for col, val in ((0, b), (1, a1), (2, q1), (3, a2), (4, q2), (5, a3), (6, q3)):
            scatter_col(X, col, j0, nl, val)


@njit(cache=True)
def _harmonic_steady(z, cs, X, K, v_out, x_out, b_out, keep_b, i_from, i_to):
    """Fixed-gain harmonic filter over samples ``i_from:i_to``, axes interleaved."""
    k = z.shape[1]
    H = cs.shape[0]
    m = 1 + 2 * H
    xl = X.copy()
    g = K.copy()
    c = cs[:, 0].copy()
    s = cs[:, 1].copy()
    iw = cs[:, 2].copy()
    iw2 = cs[:, 3].copy()
    for ii in range(i_from, i_to):
        for j in range(k):
            # innovation against the rotated (predicted) phasors; two partial sums halve
            # the dependency chain
            y0 = z[ii, j] - xl[j, 0]
            y1 = 0.0
            for h in range(H):
                i0 = 1 + 2 * h
                x0 = xl[j, i0]
                x1 = xl[j, i0 + 1]
                r0 = c[h] * x0 - s[h] * x1
                xl[j, i0] = r0
                xl[j, i0 + 1] = s[h] * x0 + c[h] * x1
                if h % 2 == 0:
                    y1 += r0
                else:
                    y0 -= r0
            y = y0 - y1
            xl[j, 0] += g[j, 0] * y
            vel = 0.0
            pos = 0.0
            for h in range(H):
                i0 = 1 + 2 * h
                xl[j, i0] += g[j, i0] * y
                xl[j, i0 + 1] += g[j, i0 + 1] * y
                vel += xl[j, i0 + 1] * iw[h]
                pos -= xl[j, i0] * iw2[h]
            v_out[ii, j] = vel
            x_out[ii, j] = pos
            if keep_b:
                b_out[ii, j] = xl[j, 0]
    for j in range(k):
        for d in range(m):
            X[j, d] = xl[j, d]


# --------------------------------------------------------------------------------------------
# Helpers for the spectrum
# --------------------------------------------------------------------------------------------

@njit(cache=True)
def decimate_cic3(x, dec, w, out):
    """Low-pass and decimate each axis of ``x`` ``(n, k)`` by ``dec`` into ``out`` ``(k, m)``.

    Output ``i`` is the weighted sum of the ``len(w) = 3 dec - 2`` input samples centred on
    input ``i dec``: ``w`` are the weights of three cascaded ``dec``-sample means (a
    third-order CIC filter, gain ``sinc^3``), which attenuates what would alias into the
    decimated band far better than a single block mean. The ends use the available samples
    with the weights renormalised. The output is axis-major for the FFT.
    """
    n, k = x.shape
    m = out.shape[1]
    L = w.shape[0]
    half = (L - 1) // 2
    for i in range(m):
        c = i * dec
        lo = c - half
        hi = lo + L
        if lo >= 0 and hi <= n:
            # four axes per vector, two partial sums (two chains of additions, not one)
            for j0 in range(0, k, LANES):
                nl = min(LANES, k - j0)
                acc0 = splat(0.0)
                acc1 = splat(0.0)
                q = 0
                while q + 1 < L:
                    acc0 += w[q] * gather(x, lo + q, j0, nl)
                    acc1 += w[q + 1] * gather(x, lo + q + 1, j0, nl)
                    q += 2
                if q < L:
                    acc0 += w[q] * gather(x, lo + q, j0, nl)
                scatter_col(out, i, j0, nl, acc0 + acc1)
        else:
            for j in range(k):
                acc = 0.0
                ws = 0.0
                for q in range(L):
                    t = lo + q
                    if 0 <= t < n:
                        acc += w[q] * x[t, j]
                        ws += w[q]
                out[j, i] = acc / ws


@njit(cache=True)
def detrend_hann(y):
    """In place: remove the least-squares line of each row of ``y`` ``(k, m)``, then apply
    the Hann window ``0.5 - 0.5 cos(2 pi i / (m - 1))`` (``numpy.hanning``), computed here
    with one cosine per symmetric pair of samples."""
    k, m = y.shape
    tc = 0.5 * (m - 1)
    stt = 0.0
    for i in range(m):
        stt += (i - tc) * (i - tc)
    mean = np.empty(k)
    slope = np.empty(k)
    for j in range(k):
        sy = 0.0
        sty = 0.0
        for i in range(m):
            sy += y[j, i]
            sty += (i - tc) * y[j, i]
        mean[j] = sy / m
        slope[j] = sty / stt if stt > 0.0 else 0.0
    step = 2.0 * np.pi / (m - 1) if m > 1 else 0.0
    for i in range((m + 1) // 2):
        w = 0.5 - 0.5 * np.cos(step * i) if m > 1 else 1.0
        i2 = m - 1 - i
        for j in range(k):
            y[j, i] = (y[j, i] - mean[j] - slope[j] * (i - tc)) * w
            if i2 != i:
                y[j, i2] = (y[j, i2] - mean[j] - slope[j] * (i2 - tc)) * w
