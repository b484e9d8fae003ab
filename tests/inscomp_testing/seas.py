"""Simulated seas for the tests of inscomp.waves (sim.sea: a buoy with a profile's IMU).

``make_buoy_record`` simulates a surface-following buoy and returns its IMU's specific
force turned to the local level frame with the simulation's *true* attitude: the vertical
and horizontal accelerations that ``inscomp motion`` would hand to ``waves`` with a perfect
attitude, with every error of the accelerometer (bias, noise, scale factor, misalignment)
kept. The sea's realised direction is the energy-weighted circular mean of its components'.
"""

from __future__ import annotations

import numpy as np

from inscomp.constants import G0


def _dcm(rpy):
    r, p, y = rpy[:, 0], rpy[:, 1], rpy[:, 2]
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    C = np.empty((r.size, 3, 3))
    C[:, 0, 0], C[:, 0, 1], C[:, 0, 2] = cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr
    C[:, 1, 0], C[:, 1, 1], C[:, 1, 2] = sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr
    C[:, 2, 0], C[:, 2, 1], C[:, 2, 2] = -sp, cp * sr, cp * cr
    return C


def make_buoy_record(*, hs, tp, gamma, seed, profile="industrial-mems", duration_s=2400.0,
                     rate_hz=10.0, n_components=1024, direction_deg=250.0, spreading_s=10.0):
    from inscomp.sim import sea

    st = sea.SeaState(hs_m=hs, tp_s=tp, gamma=gamma, direction_deg=direction_deg,
                      spreading_s=spreading_s, n_components=n_components)
    sim = sea.simulate_sea(st, sea.Buoy(), duration_s=duration_s, rate_hz=rate_hz,
                           profile=profile, rng=np.random.default_rng(seed))
    tr = sim.truth
    rpy = np.deg2rad(np.stack([tr["roll_deg"], tr["pitch_deg"], tr["yaw_deg"]], axis=1))
    a_n = np.einsum("kij,kj->ki", _dcm(rpy), sim.f_b) + np.array([0.0, 0.0, G0])
    c = sim.components
    return {"time": sim.time, "a_up": -a_n[:, 2], "a_ne": a_n[:, :2], "fz_b": sim.f_b[:, 2],
            "truth": tr, "components": c, "sea": st, "fs": rate_hz}


def realised_direction_deg(components, f_lo, f_hi) -> float:
    """Energy-weighted mean direction the components come from [deg], in a band."""
    b = (components.f_hz >= f_lo) & (components.f_hz <= f_hi)
    w = components.amplitude_m[b] ** 2
    z = np.sum(w * np.exp(1j * (components.travel[b] + np.pi)))
    return float(np.mod(np.rad2deg(np.angle(z)), 360.0))


def realised_window(heave, fs, band):
    """Hm0 = 4 std and the band's Tm02 (periodogram) of a window of true heave."""
    h = heave - heave.mean()
    P = np.abs(np.fft.rfft(h)) ** 2
    f = np.fft.rfftfreq(h.size, 1.0 / fs)
    b = (f >= band[0]) & (f <= band[1])
    return 4.0 * h.std(), float(np.sqrt(P[b].sum() / (P * f * f)[b].sum()))
