"""Throughput of the navigation kernels against pure numpy/Python references, one core.

    python benchmarks/bench_nav.py [--quick] [--only strapdown|eskf|constraints]

1. Strapdown mechanization with coning and sculling corrections
   (:func:`inscomp._kernels.strapdown.mechanize`) against the same equations written with
   numpy arrays in a Python loop.
2. The 15-state error-state Kalman filter (:func:`inscomp.nav.fusion.fuse`) with the covariance
   propagated at 100 Hz and GNSS position/velocity updates at 1 Hz, at IMU rates of 100,
   400 and 1000 Hz, against a numpy reference (dense 15 x 15 products, Joseph update).

3. The filter with vehicle constraints (``--vehicle car`` as ``navigate`` runs it: NHC at
   10 Hz, the stationary detector on every sample, ZUPT/ZARU while parked, the
   mounting-angle states, P at 20 Hz and at every measurement) and a wheel speed at 20 Hz
   on the simulated ``car-urban`` drive (IMU 100 Hz, GNSS 2 Hz), 15 and 21 states, against
   the plain 15-state filter (P at 100 Hz) on the same drive in the same process (the
   baseline of the ratio).

Each reference runs in the same process on a shorter record; the script checks that it
gives the kernel's numbers before it prints samples per second and the ratio. No timing is
asserted anywhere in the tests.

4. ``--memory``: peak RSS and time of ``inscomp navigate`` (through the IMU file in chunks)
   on a vehicle parked for 24 h and 48 h (``--hours``): IMU at 100 Hz as Parquet (time, ax..gz;
   the P and the nodes at every sample), GNSS at 1 Hz as CSV, ``--heading-deg 0``, a
   minute's outage every 10 minutes, NAV as Parquet; with ``--report`` and without, each in
   a fresh interpreter (peak RSS from ``getrusage(RUSAGE_CHILDREN)`` in a launcher), after a
   warm-up run on a short log. Without ``--smooth``: its store takes 5.4 kB a node of the
   temporary folder (47 GB a day at 100 Hz). Set ``PYTHONPATH`` to another checkout's
   ``src`` to measure that one.

    python benchmarks/bench_nav.py --memory [--hours 24 48]
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from _launch import launch

from inscomp._kernels import eskf as ke
from inscomp._kernels import strapdown as ks
from inscomp.nav import earth, fusion
from inscomp.nav import rotations as rot
from inscomp.nav import strapdown as sd
from inscomp.records import GnssRecord
from inscomp.sensors.profiles import load_profile

# ---------------------------------------------------------------------------------------
# numpy references
# ---------------------------------------------------------------------------------------

def _rotvec_quat(v):
    a = np.linalg.norm(v)
    if a < 1e-12:
        return np.array([1.0, 0.5 * v[0], 0.5 * v[1], 0.5 * v[2]])
    return np.concatenate(([np.cos(a / 2)], np.sin(a / 2) / a * v))


def _qmul(p, q):
    return np.array([p[0] * q[0] - p[1:] @ q[1:],
                     *(p[0] * q[1:] + q[0] * p[1:] + np.cross(p[1:], q[1:]))])


def _qdcm(q):
    w, x, y, z = q
    return np.array([[w * w + x * x - y * y - z * z, 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), w * w - x * x + y * y - z * z, 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), w * w - x * x - y * y + z * z]])


def ref_step(st, dth, dv, dt):
    """One step of the same mechanization as the kernel, numpy arrays in Python."""
    lat, lon, h, v, q, pth, pdv, acc, count = st
    if count == 0:
        pth, pdv, acc = np.zeros(3), np.zeros(3), np.zeros(3)
    vm = v + 0.5 * acc * dt
    hm = h - 0.5 * vm[2] * dt
    latm = lat + 0.5 * vm[0] * dt / (6371000.0 + hm)
    R_M, R_N = earth.principal_radii(latm)
    w_ie = earth.omega_ie_n(latm)
    w_en = np.array([vm[1] / (R_N + hm), -vm[0] / (R_M + hm),
                     -vm[1] * np.tan(latm) / (R_N + hm)])
    zeta = (w_ie + w_en) * dt
    b = dv + 0.5 * np.cross(dth, dv) + (np.cross(pth, dv) + np.cross(pdv, dth)) / 12.0
    c = _qdcm(q) @ b
    g = earth.normal_gravity(latm, hm)
    v_new = v + c - 0.5 * np.cross(zeta, c) + (np.array([0, 0, g])
                                                - np.cross(2 * w_ie + w_en, vm)) * dt
    h_new = h - 0.5 * (v[2] + v_new[2]) * dt
    hm = 0.5 * (h + h_new)
    lat_new = lat + 0.5 * (v[0] + v_new[0]) * dt / (R_M + hm)
    lon_new = lon + 0.5 * (v[1] + v_new[1]) * dt / ((R_N + hm) * np.cos(latm))
    u = 0.5 * (v + v_new)
    w_en = np.array([u[1] / (R_N + hm), -u[0] / (R_M + hm), -u[1] * np.tan(latm) / (R_N + hm)])
    zeta = (w_ie + w_en) * dt
    phi = dth + np.cross(pth, dth) / 12.0
    q = _qmul(_rotvec_quat(-zeta), _qmul(q, _rotvec_quat(phi)))
    q = q / np.linalg.norm(q)
    return [lat_new, lon_new, h_new, v_new, q, dth, dv, (v_new - v) / dt, count + 1]


def ref_F(lat, h, v, f_n, C, prm):
    """Dense 15 x 15 F, the same blocks as the kernel's build_F, in numpy."""
    R_M, R_N = earth.principal_radii(lat)
    rm, rn = 1 / (R_M + h), 1 / (R_N + h)
    W, sl, cl, tl = earth.OMEGA_IE, np.sin(lat), np.cos(lat), np.tan(lat)
    vn, ve, vd = v
    sec2 = 1 / cl ** 2
    F = np.zeros((15, 15))
    F[0:3, 0:3] = [[-vd * rm, 0, vn * rm], [ve * tl * rm, -(vd * rn + vn * tl * rm), ve * rn],
                   [0, 0, 0]]
    F[0:3, 3:6] = np.eye(3)
    F[3:6, 0:3] = [[(-2 * W * cl * ve - ve ** 2 * sec2 * rn) * rm, 0,
                    vn * vd * rm ** 2 - ve ** 2 * tl * rn ** 2],
                   [(2 * W * (cl * vn - sl * vd) + vn * ve * sec2 * rn) * rm, 0,
                    ve * vd * rn ** 2 + vn * ve * tl * rn ** 2],
                   [2 * W * sl * ve * rm, 0,
                    -ve ** 2 * rn ** 2 - vn ** 2 * rm ** 2 - earth.normal_gravity_gradient(lat, h)]]
    F[3:6, 3:6] = [[vd * rm, -2 * W * sl - 2 * ve * tl * rn, vn * rm],
                   [2 * W * sl + ve * tl * rn, (vd + vn * tl) * rn, 2 * W * cl + ve * rn],
                   [-2 * vn * rm, -2 * W * cl - 2 * ve * rn, 0]]
    F[3:6, 6:9] = [[0, -f_n[2], f_n[1]], [f_n[2], 0, -f_n[0]], [-f_n[1], f_n[0], 0]]
    F[3:6, 9:12] = -C
    F[6:9, 0:3] = [[-W * sl * rm, 0, ve * rn ** 2], [0, 0, -vn * rm ** 2],
                   [(-W * cl - ve * sec2 * rn) * rm, 0, -ve * tl * rn ** 2]]
    F[6:9, 3:6] = [[0, rn, 0], [-rm, 0, 0], [0, -tl * rn, 0]]
    w = np.array([W * cl + ve * rn, -vn * rm, -W * sl - ve * tl * rn])
    F[6:9, 6:9] = [[0, w[2], -w[1]], [-w[2], 0, w[0]], [w[1], -w[0], 0]]
    F[6:9, 12:15] = C
    F[9:12, 9:12] = np.diag(prm[ke.PRM_ACC_BIAS_F:ke.PRM_ACC_BIAS_F + 3])
    F[12:15, 12:15] = np.diag(prm[ke.PRM_GYR_BIAS_F:ke.PRM_GYR_BIAS_F + 3])
    return F


def ref_eskf(time_, dth_b, dv_b, gnss, initial, prm, cov_dt):
    """Numpy ESKF over the same inputs as :func:`inscomp.nav.fusion.fuse` (no gating, no lever
    arm, heading known): returns the final nominal state and covariance."""
    s0 = initial.nav
    st = [s0.lat, s0.lon, s0.height, s0.v_n.copy(), s0.q_nb.copy(), None, None, None, 0]
    bias = np.concatenate([initial.bias_accel, initial.bias_gyro])
    P = np.diag(initial.sd ** 2)
    t_cov, acc_f, g = initial.time, np.zeros(3), 0
    t_prev = initial.time
    for k in range(time_.size):
        dt = time_[k] - t_prev
        t_prev = time_[k]
        dth = dth_b[k] - bias[3:6] * dt
        dv = dv_b[k] - bias[0:3] * dt
        C0 = _qdcm(st[4])
        st = ref_step(st, dth, dv, dt)
        acc_f += C0 @ dv
        due = g < gnss.m and gnss.time[g] <= time_[k]
        if not (due or time_[k] - t_cov >= cov_dt * (1 - 1e-9)):
            continue
        T = time_[k] - t_cov
        C = _qdcm(st[4])
        F = ref_F(st[0], st[2], st[3], acc_f / T, C, prm)
        Phi = np.eye(15) + F * T
        P = Phi @ P @ Phi.T
        Q = np.zeros((15, 15))
        Q[3:6, 3:6] = C @ np.diag(prm[ke.PRM_ACC_PSD:ke.PRM_ACC_PSD + 3]) @ C.T * T
        Q[6:9, 6:9] = C @ np.diag(prm[ke.PRM_GYR_PSD:ke.PRM_GYR_PSD + 3]) @ C.T * T
        Q[9:12, 9:12] = np.diag(prm[ke.PRM_ACC_BIAS_PSD:ke.PRM_ACC_BIAS_PSD + 3]) * T
        Q[12:15, 12:15] = np.diag(prm[ke.PRM_GYR_BIAS_PSD:ke.PRM_GYR_BIAS_PSD + 3]) * T
        P = P + Q
        t_cov, acc_f = time_[k], np.zeros(3)
        while g < gnss.m and gnss.time[g] <= time_[k]:
            lag = time_[k] - gnss.time[g]
            R_M, R_N = earth.principal_radii(st[0])
            for kind in ("pos", "vel"):
                H = np.zeros((3, 15))
                if kind == "pos":
                    y = np.array([(st[0] - gnss.lat[g]) * (R_M + st[2]),
                                  (st[1] - gnss.lon[g]) * (R_N + st[2]) * np.cos(st[0]),
                                  -(st[2] - gnss.height[g])]) - st[3] * lag
                    H[:, 0:3] = np.eye(3)
                    R = np.diag(gnss.sd_pos[g] ** 2)
                else:
                    y = st[3] - st[7] * lag - gnss.v_n[g]
                    H[:, 3:6] = np.eye(3)
                    R = np.diag(gnss.sd_vel[g] ** 2)
                S = H @ P @ H.T + R
                K = P @ H.T @ np.linalg.inv(S)
                dx = K @ y
                IKH = np.eye(15) - K @ H
                P = IKH @ P @ IKH.T + K @ R @ K.T
                R_M, R_N = earth.principal_radii(st[0])
                lat = st[0]
                st[0] = lat - dx[0] / (R_M + st[2])
                st[1] = st[1] - dx[1] / ((R_N + st[2]) * np.cos(lat))
                st[2] = st[2] + dx[2]
                st[3] = st[3] - dx[3:6]
                st[4] = _qmul(_rotvec_quat(dx[6:9]), st[4])
                st[4] = st[4] / np.linalg.norm(st[4])
                bias = bias - dx[9:15]
            g += 1
    return st, P


# ---------------------------------------------------------------------------------------
# runs
# ---------------------------------------------------------------------------------------

def _motion(n, fs, rng):
    dth = rng.normal(0.0, np.deg2rad(30.0) / fs, (n, 3))  # about 30 deg/s of tumbling
    dv = (rng.normal(0.0, 2.0, (n, 3)) + [0.0, 0.0, -9.81]) / fs
    return dth, dv


def _best(fn, repeat):
    ts = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return min(ts)


def _tumbling(n, fs, rng):
    """A body tumbling in place at about 30 deg/s: smooth random rates, and the specific
    force that such a body feels (gravity rotated into it) plus noise -- the state stays
    bounded over any length."""
    from scipy.signal import lfilter

    w = lfilter([0.01], [1.0, -0.99], rng.normal(0.0, np.deg2rad(30.0) * 14.0, (n, 3)), axis=0)
    dth = w / fs
    q = sd.integrate_attitude([1.0, 0.0, 0.0, 0.0], dth)
    C = rot.quat_to_dcm(q)
    g = earth.gravity_n(0.7, 100.0)
    f = -np.einsum("kji,j->ki", C, g) + rng.normal(0.0, 0.05, (n, 3))
    return dth, f / fs


def bench_strapdown(n: int, n_ref: int, repeat: int) -> None:
    rng = np.random.default_rng(0)
    fs = 100.0
    chunk = min(n, 500_000)
    dth, dv = _tumbling(chunk, fs, rng)
    dt = np.full(chunk, 1.0 / fs)
    init = sd.NavState(lat=0.7, lon=0.2, height=100.0)
    out = (np.empty((chunk, 3)), np.empty((chunk, 3)), np.empty((chunk, 4)))
    reps = max(1, n // chunk)

    def kernel():
        for _ in range(reps):  # a fresh state per chunk: the same work per sample
            nav = sd.StrapdownState.new(init).nav
            ks.mechanize(dth, dv, dt, nav, True, True, *out)

    kernel()
    t_k = _best(kernel, repeat)
    st = [init.lat, init.lon, init.height, init.v_n.copy(), init.q_nb.copy(), None, None, None, 0]
    t0 = time.perf_counter()
    for k in range(n_ref):
        st = ref_step(st, dth[k], dv[k], dt[k])
    t_r = time.perf_counter() - t0
    check = sd.mechanize(init, dt=dt[:n_ref], dtheta_b=dth[:n_ref], dv_b=dv[:n_ref])
    r = earth.dlla_to_ned(check.lat[-1] - st[0], check.lon[-1] - st[1], check.height[-1] - st[2],
                          st[0], st[2])
    assert np.linalg.norm(r) < 1e-6, r  # m: the reference computes the same thing
    k_rate, r_rate = reps * chunk / t_k, n_ref / t_r
    print(f"strapdown (coning + sculling)  kernel {k_rate / 1e6:8.2f} M samples/s   numpy "
          f"reference {r_rate / 1e3:8.1f} k samples/s   ratio {k_rate / r_rate:7.0f}x   "
          f"(same result to {np.linalg.norm(r):.1e} m)")


def bench_eskf(seconds: float, ref_seconds: float, repeat: int) -> None:
    prof = load_profile("consumer-mems")
    cfg = fusion.FusionConfig(profile=prof, gate_probability=0.0, cov_interval_s=0.01)
    prm = cfg.params()
    for fs in (100.0, 400.0, 1000.0):
        rng = np.random.default_rng(1)
        n = int(seconds * fs)
        t = np.arange(1, n + 1) / fs
        dth, dv = _motion(n, fs, rng)
        dth *= 0.05  # gentler motion: the filter stays linear over the run
        dv = (dv - [0.0, 0.0, -9.81 / fs]) * 0.05 + [0.0, 0.0, -9.81 / fs]
        tg = np.arange(1.0, seconds)
        m = tg.size
        g = GnssRecord(time=tg, lat=np.full(m, 0.7) + rng.normal(0, 1e-7, m),
                       lon=np.full(m, 0.2) + rng.normal(0, 1e-7, m),
                       height=100.0 + rng.normal(0, 1.0, m), v_n=rng.normal(0, 0.1, (m, 3)),
                       sd_pos=np.ones((m, 3)), sd_vel=np.full((m, 3), 0.1))
        init = fusion.InitialState(nav=sd.NavState(lat=0.7, lon=0.2, height=100.0), time=0.0,
                                   sd=np.concatenate([[1.0] * 3, [0.1] * 3, [0.01] * 3,
                                                      prof.accel.turn_on_bias,
                                                      prof.gyro.turn_on_bias]))

        def kernel(t=t, dth=dth, dv=dv, g=g, init=init):
            return fusion.fuse(time=t, dtheta_b=dth, dv_b=dv, gnss=g, initial=init, config=cfg)

        kernel()
        t_k = _best(kernel, repeat)
        nr = int(ref_seconds * fs)
        gr = g.select(g.time <= t[nr - 1])
        t0 = time.perf_counter()
        st, P = ref_eskf(t[:nr], dth[:nr], dv[:nr], gr, init, prm, 0.01)
        t_r = time.perf_counter() - t0
        chk = fusion.fuse(time=t[:nr], dtheta_b=dth[:nr], dv_b=dv[:nr], gnss=gr, initial=init,
                          config=cfg)
        dpos = earth.dlla_to_ned(chk.lat[-1] - st[0], chk.lon[-1] - st[1],
                                 chk.height[-1] - st[2], st[0], st[2])
        dsd = np.max(np.abs(chk.sd[-1] - np.sqrt(np.diag(P))) / np.sqrt(np.diag(P)))
        assert np.linalg.norm(dpos) < 1e-6 and dsd < 1e-6, (dpos, dsd)
        k_rate, r_rate = n / t_k, nr / t_r
        print(f"ESKF, IMU {fs:6.0f} Hz, P at 100 Hz  kernel {k_rate / 1e6:8.2f} M samples/s   "
              f"numpy reference {r_rate / 1e3:8.1f} k samples/s   ratio {k_rate / r_rate:7.0f}x"
              f"   (same result: {np.linalg.norm(dpos):.1e} m, sigma {dsd:.1e})")


def bench_constraints(repeat: int, laps: int) -> None:
    from inscomp.nav.odometer import Odometer
    from inscomp.nav.vehicle import PRESETS
    from inscomp.sim import navsim

    sim = navsim.simulate("car-urban", seed=0)
    tr, imu, g = sim.truth, sim.imu, sim.gnss
    gr = GnssRecord(time=g.time, lat=g.lat, lon=g.lon, height=g.height, v_n=g.v_n,
                    sd_pos=g.sd_pos, sd_vel=g.sd_vel)
    odo = Odometer(time=sim.odometer.time, speed_m_s=sim.odometer.speed_m_s)
    t_imu = imu.time
    dt = np.diff(np.concatenate(([tr.time[0]], t_imu)))
    dth, dv = imu.omega_ib_b * dt[:, None], imu.f_b * dt[:, None]
    prof = sim.profile
    init = fusion.InitialState(
        nav=sd.NavState(lat=tr.lat[0], lon=tr.lon[0], height=tr.height[0],
                        q_nb=rot.euler_to_quat(tr.rpy[0])), time=float(tr.time[0]),
        sd=np.concatenate([[0.5] * 3, [0.05] * 3, [0.01] * 3, prof.accel.turn_on_bias,
                           prof.gyro.turn_on_bias]))
    n = dt.size

    def run(cfg, odometer):
        def kernel():
            for _ in range(laps):   # the same drive again: a fresh filter per lap
                fusion.fuse(time=t_imu, dtheta_b=dth, dv_b=dv, gnss=gr, initial=init,
                            config=cfg, odometer=odometer, rate_hz=100.0)
        kernel()
        return laps * n / _best(kernel, repeat)

    base = run(fusion.FusionConfig(profile=prof, lever_arm_b=sim.lever_arm_b), None)
    print(f"ESKF baseline (15 states, GNSS only), car-urban  {base / 1e6:8.2f} M samples/s")
    for states in (15, 21):
        # the settings navigate() uses with --vehicle car (P at 20 Hz and at each measurement)
        cfg = fusion.FusionConfig(profile=prof, lever_arm_b=sim.lever_arm_b, vehicle="car",
                                  axle_b=sim.axle_b,
                                  **{**dict(PRESETS["car"].filter_settings), "states": states})
        rate = run(cfg, odo)
        print(f"ESKF --vehicle car + odometer, {states} states     {rate / 1e6:8.2f} M samples/s"
              f"   ratio to the baseline {rate / base:5.2f}")


# ---------------------------------------------------------------------------------------
# peak memory of inscomp navigate on long records
# ---------------------------------------------------------------------------------------

#: IMU rate of the parked-vehicle logs [Hz]
PARKED_HZ = 100.0


def write_parked(folder: Path, hours: float, *, seed: int = 0) -> tuple[Path, Path]:
    """A vehicle parked for ``hours``: ``imu.parquet`` (level, heading north, gravity and the
    Earth's rate with white noise, row groups of 2^20 rows) and ``gnss.csv`` (1 Hz, 2 cm
    noise, with its sigmas)."""
    import pyarrow as pa
    import pyarrow.csv as pacsv
    import pyarrow.parquet as pq

    rng = np.random.default_rng(seed)
    n = int(round(hours * 3600 * PARKED_HZ))
    lat = np.deg2rad(59.9)
    g = earth.normal_gravity(lat, 50.0)
    w_n = earth.omega_ie_n(lat)
    names = ("time", "ax", "ay", "az", "gx", "gy", "gz")
    imu = folder / "imu.parquet"
    with pq.ParquetWriter(imu, pa.schema([(c, pa.float64()) for c in names])) as wr:
        for a in range(0, n, 1 << 20):
            k = min(n, a + (1 << 20)) - a
            f = rng.normal(0.0, 0.02, (k, 3)) + [0.0, 0.0, -g]
            w = rng.normal(0.0, 0.002, (k, 3)) + w_n
            wr.write_table(pa.table(dict(zip(names, [(a + np.arange(k)) / PARKED_HZ, *f.T,
                                                     *w.T], strict=True))),
                           row_group_size=1 << 20)
    m = int(hours * 3600)
    R_M, R_N = earth.principal_radii(lat)
    gnss = folder / "gnss.csv"
    pacsv.write_csv(pa.table({
        "time": np.arange(m, dtype=np.float64),
        "lat_deg": np.rad2deg(lat + rng.normal(0.0, 0.02, m) / R_M),
        "lon_deg": 10.7 + np.rad2deg(rng.normal(0.0, 0.02, m) / (R_N * np.cos(lat))),
        "height_m": 50.0 + rng.normal(0.0, 0.03, m),
        "sd_n": np.full(m, 0.02), "sd_e": np.full(m, 0.02), "sd_d": np.full(m, 0.03)}), gnss)
    return imu, gnss


def navigate_rss(imu: Path, gnss: Path, out: Path, report: Path | None) -> dict:
    """``inscomp navigate`` in a fresh interpreter: wall and CPU time [s], peak RSS [B]."""
    import shutil

    cmd = [sys.executable, "-m", "inscomp.cli", "navigate", "--imu", str(imu), "--gnss",
           str(gnss), "--out", str(out), "--heading-deg", "0", "--outage-every", "600:60",
           "-q"] + (["--report", str(report)] if report is not None else [])
    r = launch(cmd, what="inscomp navigate")
    out.unlink(missing_ok=True)
    if report is not None:
        shutil.rmtree(report, ignore_errors=True)
    return r


def memory(hours_list) -> None:
    """The ``--memory`` table (see the module docstring)."""
    os.environ.pop("PYTHONDONTWRITEBYTECODE", None)
    load0 = f"{os.getloadavg()[0]:.2f}"
    rows = []
    with tempfile.TemporaryDirectory() as d:
        d = Path(d)
        imu, gnss = write_parked(d, 0.25)
        navigate_rss(imu, gnss, d / "nav.parquet", d / "rep")        # warm-up: numba's caches
        for hours in hours_list:
            imu, gnss = write_parked(d, hours)
            n = int(round(hours * 3600 * PARKED_HZ))
            for report in (True, False):
                r = navigate_rss(imu, gnss, d / "nav.parquet", d / "rep" if report else None)
                rows.append((hours, n, report, r))
                print(f"{hours:g} h, --report {report}: {r['wall']:.1f} s, "
                      f"{r['rss'] / 2**20:.0f} MB", file=sys.stderr, flush=True)
    src = os.environ.get("PYTHONPATH") or "this checkout"
    print(f"\ninscomp navigate, a parked vehicle, IMU {PARKED_HZ:g} Hz Parquet, GNSS 1 Hz CSV "
          f"({src}); load average before / after: {load0} / {os.getloadavg()[0]:.2f} on "
          f"{os.cpu_count()} cores\n")
    print("| record | --report | wall clock | CPU time | peak RSS |")
    print("|---|---|---|---|---|")
    for hours, n, report, r in rows:
        print(f"| {hours:g} h ({n / 1e6:.2f} M rows) | {'yes' if report else 'no'} | "
              f"{r['wall']:.1f} s | {r['cpu']:.1f} s | {r['rss'] / 2**20:.0f} MB |")
    peak = {(h, rep): r["rss"] for h, _, rep, r in rows}
    hs = sorted({h for h, _, _, _ in rows})
    if len(hs) >= 2:
        for rep in (True, False):
            print(f"\n{hs[-1]:g} h / {hs[0]:g} h peak, --report {'yes' if rep else 'no'}: "
                  f"{peak[(hs[-1], rep)] / peak[(hs[0], rep)]:.2f}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="Shorter runs.")
    ap.add_argument("--only", choices=("strapdown", "eskf", "constraints"),
                    help="Run one part only.")
    ap.add_argument("--memory", action="store_true",
                    help="Only the peak RSS of inscomp navigate (with and without --report).")
    ap.add_argument("--hours", type=float, nargs="+", default=[24.0, 48.0],
                    help="With --memory: the records' lengths [h].")
    args = ap.parse_args()
    if args.memory:
        memory(args.hours)
        return
    q = args.quick
    if args.only in (None, "strapdown"):
        bench_strapdown(n=1_000_000 if q else 5_000_000, n_ref=10_000 if q else 50_000,
                        repeat=3 if q else 5)
    if args.only in (None, "eskf"):
        bench_eskf(seconds=120.0 if q else 600.0, ref_seconds=10.0 if q else 30.0,
                   repeat=3 if q else 5)
    if args.only in (None, "constraints"):
        bench_constraints(repeat=3 if q else 5, laps=1 if q else 4)

if __name__ == "__main__":
    main()
