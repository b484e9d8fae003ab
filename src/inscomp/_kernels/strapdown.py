"""Strapdown mechanization kernels in the local NED frame (thesis eq. 1-6).

Conventions of :mod:`inscomp._kernels` apply: ``@njit(cache=True)``, float64 C-contiguous
inputs, time on axis 0, outputs preallocated by the caller, state updated in place so that
consecutive chunks give the numbers of one call.

Inputs are *increments* over the interval ``(t[k-1], t[k]]`` ending at sample ``k``:
``dtheta_b[k]`` [rad] (integral of the angular rate ``omega_ib_b``) and ``dv_b[k]`` [m/s]
(integral of the specific force ``f_b``), both in the body frame, with the interval length
``dt[k]`` [s].

Navigation state ``nav`` (``NAV_SIZE`` = 23 float64)::

    0 lat [rad]   1 lon [rad]   2 h [m]   3..5 v_n [m/s]   6..9 q_nb [w, x, y, z]
    10..12 dtheta_b of the previous step [rad]   13..15 dv_b of the previous step [m/s]
    16..18 a_n, the n-frame acceleration of the previous step [m/s^2] (mid-epoch
           extrapolation)   19 count of steps taken (0: fresh, no previous increments)
    20..22 a latitude and its sine and cosine: the Earth model at the mid-interval
           latitude is evaluated from them by a Taylor series (exact to 1e-17 within
           1e-4 rad, re-evaluated beyond), which saves two transcendental calls per step

One step (two-sample algorithms; Savage's "previous-sample" forms):

attitude
    ``phi = dtheta + dtheta_prev x dtheta / 12`` (coning correction), ``zeta = omega_in_n dt``
    at mid-interval; ``q_nb <- q(-zeta) * q_nb * q(phi)``, normalised.
velocity
    ``dv_rot = dtheta x dv / 2``, ``dv_scul = (dtheta_prev x dv + dv_prev x dtheta) / 12``;
    ``dv_f_n = (I - [zeta x] / 2) C_nb (dv + dv_rot + dv_scul)``;
    ``v_n <- v_n + dv_f_n + (g_n - (2 omega_ie_n + omega_en_n) x v_n) dt`` with gravity,
    Coriolis and transport terms at mid-interval.
position
    trapezoidal: ``h <- h - (vD + vD') dt / 2``, ``lat <- lat + (vN + vN') dt / (2 (R_M + h))``,
    ``lon <- lon + (vE + vE') dt / (2 (R_N + h) cos lat)`` at the mid-interval height and
    latitude.

With both radii, Somigliana gravity, Coriolis and transport rate the velocity equation is
eq. 1-3 of the thesis and the position equations are eq. 4-6.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from inscomp.constants import (
    GAMMA_E,
    K_SOMIGLIANA,
    M_RATIO,
    OMEGA_IE,
    R_MEAN,
    WGS84_A,
    WGS84_E2,
    WGS84_F,
)

NAV_SIZE = 23
#: First entry of each field of ``nav`` (the layout above).
I_LAT, I_LON, I_H, I_V, I_Q, I_DTH, I_DV, I_ACC, I_COUNT, I_TRIG = \
    0, 1, 2, 3, 6, 10, 13, 16, 19, 20
#: Entries of the position, velocity and attitude (``nav[:NAV_PVA_SIZE]``): what the ESKF
#: writes per node.
NAV_PVA_SIZE = 10
#: The previous-step state of :func:`attitude`: ``[dtheta_prev (3), count]``.
ATT_PREV_SIZE = 4


def new_nav_state(lat: float, lon: float, height: float, v_n, q_nb) -> np.ndarray:
    """A fresh ``nav`` (no previous increments) at latitude, longitude [rad], height [m],
    with velocity ``v_n`` (3,) [m/s] and attitude ``q_nb`` (4,) [w, x, y, z]."""
    nav = np.zeros(NAV_SIZE)
    nav[I_LAT], nav[I_LON], nav[I_H] = lat, lon, height
    nav[I_V:I_V + 3] = v_n
    nav[I_Q:I_Q + 4] = q_nb
    return nav


def nav_fields(nav: np.ndarray):
    """``(lat, lon, height, v_n, q_nb)`` of a ``nav`` ``(NAV_SIZE,)`` or of node rows
    ``(N, >= NAV_PVA_SIZE)``: views, with ``v_n`` ``(..., 3)`` and ``q_nb`` ``(..., 4)``."""
    return (nav[..., I_LAT], nav[..., I_LON], nav[..., I_H], nav[..., I_V:I_V + 3],
            nav[..., I_Q:I_Q + 4])


# WGS84 from inscomp.constants: numba reads module globals as compile-time constants
_A, _F, _E2, _OMEGA = WGS84_A, WGS84_F, WGS84_E2, OMEGA_IE
_GE, _KS, _M = GAMMA_E, K_SOMIGLIANA, M_RATIO
_R_MEAN = R_MEAN
_TWELFTH = 1.0 / 12.0


@njit(cache=True, inline="always")
def quat_mul(p, q, out):
    """``out = p * q`` (Hamilton product, scalar first); ``out`` may not alias."""
    out[0] = p[0] * q[0] - p[1] * q[1] - p[2] * q[2] - p[3] * q[3]
    out[1] = p[0] * q[1] + p[1] * q[0] + p[2] * q[3] - p[3] * q[2]
    out[2] = p[0] * q[2] - p[1] * q[3] + p[2] * q[0] + p[3] * q[1]
    out[3] = p[0] * q[3] + p[1] * q[2] - p[2] * q[1] + p[3] * q[0]


@njit(cache=True, inline="always")
def rotvec_quat(x, y, z, out):
    """Quaternion of the rotation vector ``(x, y, z)`` [rad].

    Below 0.05 rad the series of ``cos(a/2)`` and ``sin(a/2)/a`` to ``a^6`` is used: its
    truncation (``a^8 / 10321920``) is below the float64 resolution there.
    """
    a2 = x * x + y * y + z * z
    if a2 < 2.5e-3:
        c = 1.0 - a2 * (0.125 - a2 * (1.0 / 384.0 - a2 * (1.0 / 46080.0)))
        s = 0.5 - a2 * (1.0 / 48.0 - a2 * (1.0 / 3840.0 - a2 * (1.0 / 645120.0)))
    else:
        a = math.sqrt(a2)
        c = math.cos(0.5 * a)
        s = math.sin(0.5 * a) / a
    out[0] = c
    out[1] = s * x
    out[2] = s * y
    out[3] = s * z


@njit(cache=True, inline="always")
def quat_normalize(q):
    r = 1.0 / math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    q[0] *= r
    q[1] *= r
    q[2] *= r
    q[3] *= r


@njit(cache=True, inline="always")
def quat_dcm(q, C):
    """``C`` (3, 3) of the unit quaternion ``q`` (maps b to n for ``q_nb``)."""
    w, x, y, z = q[0], q[1], q[2], q[3]
    C[0, 0] = w * w + x * x - y * y - z * z
    C[0, 1] = 2.0 * (x * y - w * z)
    C[0, 2] = 2.0 * (x * z + w * y)
    C[1, 0] = 2.0 * (x * y + w * z)
    C[1, 1] = w * w - x * x + y * y - z * z
    C[1, 2] = 2.0 * (y * z - w * x)
    C[2, 0] = 2.0 * (x * z - w * y)
    C[2, 1] = 2.0 * (y * z + w * x)
    C[2, 2] = w * w - x * x - y * y + z * z


@njit(cache=True, inline="always")
def step(dth, dvb, dt, nav, coning, sculling, C, work):
    """Advance ``nav`` by one interval. ``C`` (3, 3) and ``work`` (>= 30,) are scratch;
    on return ``C`` holds ``C_nb`` at the start of the interval."""
    lat = nav[0]
    lon = nav[1]
    h = nav[2]
    vn, ve, vd = nav[3], nav[4], nav[5]
    fresh = nav[19] == 0.0
    # previous increments (zero on the first step: no correction)
    if fresh:
        pth0 = pth1 = pth2 = 0.0
        pdv0 = pdv1 = pdv2 = 0.0
        an = ae = ad = 0.0
    else:
        pth0, pth1, pth2 = nav[10], nav[11], nav[12]
        pdv0, pdv1, pdv2 = nav[13], nav[14], nav[15]
        an, ae, ad = nav[16], nav[17], nav[18]
    th0, th1, th2 = dth[0], dth[1], dth[2]
    dv0, dv1, dv2 = dvb[0], dvb[1], dvb[2]

    # ---- mid-interval extrapolation of velocity and position; Earth model there
    vmn = vn + 0.5 * an * dt
    vme = ve + 0.5 * ae * dt
    vmd = vd + 0.5 * ad * dt
    hm = h - 0.5 * vmd * dt
    # a mean radius is enough for the half-step latitude that only places the Earth model
    latm = lat + 0.5 * vmn * dt / (_R_MEAN + hm)
    d = latm - nav[20]
    if fresh or nav[22] == 0.0 or abs(d) > 1e-4:
        nav[20] = latm
        nav[21] = math.sin(latm)
        nav[22] = math.cos(latm)
        sl = nav[21]
        cl = nav[22]
    else:
        d2 = 0.5 * d * d
        d3 = d * (1.0 - d * d / 6.0)
        sl = nav[21] * (1.0 - d2) + nav[22] * d3
        cl = nav[22] * (1.0 - d2) - nav[21] * d3
    s2 = sl * sl
    w = 1.0 - _E2 * s2
    sw = math.sqrt(w)
    isw = 1.0 / sw
    R_N = _A * isw
    R_M = R_N * (1.0 - _E2) * isw * isw
    icl = 1.0 / cl
    tl = sl * icl
    rn = 1.0 / (R_N + hm)
    rm = 1.0 / (R_M + hm)
    wie0 = _OMEGA * cl
    wie2 = -_OMEGA * sl
    z0 = (wie0 + vme * rn) * dt
    z1 = (-vmn * rm) * dt
    z2 = (wie2 - vme * tl * rn) * dt

    # ---- velocity
    b0 = dv0 + 0.5 * (th1 * dv2 - th2 * dv1)
    b1 = dv1 + 0.5 * (th2 * dv0 - th0 * dv2)
    b2 = dv2 + 0.5 * (th0 * dv1 - th1 * dv0)
    if sculling:
        b0 += ((pth1 * dv2 - pth2 * dv1) + (pdv1 * th2 - pdv2 * th1)) * _TWELFTH
        b1 += ((pth2 * dv0 - pth0 * dv2) + (pdv2 * th0 - pdv0 * th2)) * _TWELFTH
        b2 += ((pth0 * dv1 - pth1 * dv0) + (pdv0 * th1 - pdv1 * th0)) * _TWELFTH
    q = nav[6:10]
    quat_dcm(q, C)
    c0 = C[0, 0] * b0 + C[0, 1] * b1 + C[0, 2] * b2
    c1 = C[1, 0] * b0 + C[1, 1] * b1 + C[1, 2] * b2
    c2 = C[2, 0] * b0 + C[2, 1] * b1 + C[2, 2] * b2
    f0 = c0 - 0.5 * (z1 * c2 - z2 * c1)
    f1 = c1 - 0.5 * (z2 * c0 - z0 * c2)
    f2 = c2 - 0.5 * (z0 * c1 - z1 * c0)
    g0 = _GE * (1.0 + _KS * s2) * isw
    g = g0 * (1.0 - 2.0 / _A * (1.0 + _F + _M - 2.0 * _F * s2) * hm + 3.0 * hm * hm / (_A * _A))
    k0 = 2.0 * wie0 + vme * rn
    k1 = -vmn * rm
    k2 = 2.0 * wie2 - vme * tl * rn
    nvn = vn + f0 - (k1 * vmd - k2 * vme) * dt
    nve = ve + f1 - (k2 * vmn - k0 * vmd) * dt
    nvd = vd + f2 + (g - (k0 * vme - k1 * vmn)) * dt

    # ---- position (trapezoidal), radii at the mid-interval
    nh = h - 0.5 * (vd + nvd) * dt
    hm = 0.5 * (h + nh)
    rn = 1.0 / (R_N + hm)
    rm = 1.0 / (R_M + hm)
    un = 0.5 * (vn + nvn)
    ue = 0.5 * (ve + nve)
    nlat = lat + un * dt * rm
    nlon = lon + ue * dt * rn * icl
    if nlon > math.pi:
        nlon -= 2.0 * math.pi
    elif nlon <= -math.pi:
        nlon += 2.0 * math.pi

    # ---- attitude: n-frame rotation at the mid-interval, with the updated velocity
    z0 = (wie0 + ue * rn) * dt
    z1 = (-un * rm) * dt
    z2 = (wie2 - ue * tl * rn) * dt
    p0, p1, p2 = th0, th1, th2
    if coning:
        p0 += (pth1 * th2 - pth2 * th1) * _TWELFTH
        p1 += (pth2 * th0 - pth0 * th2) * _TWELFTH
        p2 += (pth0 * th1 - pth1 * th0) * _TWELFTH
    qb = work[0:4]
    qn = work[4:8]
    tmp = work[8:12]
    rotvec_quat(p0, p1, p2, qb)
    rotvec_quat(-z0, -z1, -z2, qn)
    quat_mul(q, qb, tmp)
    quat_mul(qn, tmp, q)
    quat_normalize(q)

    # ---- store
    inv = 1.0 / dt if dt > 0.0 else 0.0
    nav[16] = (nvn - vn) * inv
    nav[17] = (nve - ve) * inv
    nav[18] = (nvd - vd) * inv
    nav[0] = nlat
    nav[1] = nlon
    nav[2] = nh
    nav[3] = nvn
    nav[4] = nve
    nav[5] = nvd
    nav[10] = th0
    nav[11] = th1
    nav[12] = th2
    nav[13] = dv0
    nav[14] = dv1
    nav[15] = dv2
    nav[19] += 1.0


@njit(cache=True)
def mechanize(dtheta_b, dv_b, dt, nav, coning, sculling, out_lla, out_v_n, out_q_nb):
    """Run :func:`step` over ``n`` increments, writing the state after each step.

    ``dtheta_b``, ``dv_b`` (n, 3), ``dt`` (n,); outputs (n, 3), (n, 3), (n, 4).
    """
    work = np.empty(32)
    C = np.empty((3, 3))
    n = dtheta_b.shape[0]
    for k in range(n):
        step(dtheta_b[k], dv_b[k], dt[k], nav, coning, sculling, C, work)
        out_lla[k, 0] = nav[0]
        out_lla[k, 1] = nav[1]
        out_lla[k, 2] = nav[2]
        out_v_n[k, 0] = nav[3]
        out_v_n[k, 1] = nav[4]
        out_v_n[k, 2] = nav[5]
        out_q_nb[k, 0] = nav[6]
        out_q_nb[k, 1] = nav[7]
        out_q_nb[k, 2] = nav[8]
        out_q_nb[k, 3] = nav[9]


@njit(cache=True)
def attitude(dtheta_b, q, prev, coning, out_q):
    """Body-rate attitude integration only (no Earth or transport rate).

    ``q`` (4,) is updated in place; ``prev`` (4,) holds ``[dtheta_prev (3), count]``.
    """
    qb = np.empty(4)
    tmp = np.empty(4)
    for k in range(dtheta_b.shape[0]):
        th0, th1, th2 = dtheta_b[k, 0], dtheta_b[k, 1], dtheta_b[k, 2]
        p0, p1, p2 = th0, th1, th2
        if coning and prev[3] > 0.0:
            p0 += (prev[1] * th2 - prev[2] * th1) * _TWELFTH
            p1 += (prev[2] * th0 - prev[0] * th2) * _TWELFTH
            p2 += (prev[0] * th1 - prev[1] * th0) * _TWELFTH
        rotvec_quat(p0, p1, p2, qb)
        quat_mul(q, qb, tmp)
        q[:] = tmp
        quat_normalize(q)
        prev[0] = th0
        prev[1] = th1
        prev[2] = th2
        prev[3] += 1.0
        out_q[k, :] = q
