"""Which reading of the thesis's periodic law (eq. 15-16) works? A measurement.

The thesis leaves open the time base of eq. 15-16, what the peaks are taken over, the units
of the gains and the sign with which the gains are applied. This study runs the readings
below on the ``thesis-oscillating`` scenario (calibrated on ``thesis-stationary``) with
Table 2's gains and prints the maximum position error after the first two periods.
``docs/thesis-law.md`` quotes its output; inscomp implements reading A.

    python studies/thesis_law_readings.py [--seeds 0 1 2]

Readings (all with the closed loop of eq. 11-14 and the constant gains underneath):

A  per sample; peaks over the v-bar / x-bar tables; d is per period, applied as -d/L
B  as A, applied with eq. 12's + sign (+d/L)
C  as A, peaks over the filtered acceleration minus the calibrated bias (beta in s)
D  as A, evaluated once per period (at t+1 = L, 2L, ...), applied as -d/L until the next
E  as A, without the division by L (d applied whole at every sample)
"""

from __future__ import annotations

import argparse

import numpy as np

from inscomp.records import ImuRecord
from inscomp.sim.thesis import simulate
from inscomp.thesis.calibration import calibrate
from inscomp.thesis.compensate import TABLE2
from inscomp.thesis.kalman import kalman_filter

READINGS = "ABCDE"


def _record(sim):
    c = sim.columns
    return ImuRecord(time=c["time"], f_b=np.stack([c["ax"], c["ay"], c["az"]], axis=1))


def law(a, dt, L, gains, d_v0, d_p0, bias, reading):
    """Position of one axis under a reading of eq. 15-16 (trapezoidal rule)."""
    av, ap, bv, bp = gains
    n = a.size
    vbar_t = np.zeros(n)
    xbar_t = np.zeros(n)
    v = x = 0.0
    Dv = Dp = 0.0
    sign = 1.0 if reading == "B" else -1.0
    div = 1.0 if reading == "E" else float(L)
    out = np.empty(n)
    for c in range(n):
        vbar = v if c == 0 else v + 0.5 * (a[c - 1] + a[c]) * dt + d_v0
        vbar_t[c] = vbar
        active = c >= L and (reading != "D" or c % L == 0)
        if active:
            lo = c - L + 1
            if reading == "C":
                m = 0.5 * (a[lo:c + 1].max() + a[lo:c + 1].min()) - bias
            else:
                m = 0.5 * (vbar_t[lo:c + 1].max() + vbar_t[lo:c + 1].min())
            Dv = bv * m + av * (vbar - vbar_t[c - L] - Dv)
        v_new = vbar + sign * Dv / div if c >= L else vbar
        xbar = x if c == 0 else x + 0.5 * (v + v_new) * dt + d_p0
        v = v_new
        xbar_t[c] = xbar
        if active:
            lo = c - L + 1
            m = (0.5 * (a[lo:c + 1].max() + a[lo:c + 1].min()) - bias if reading == "C"
                 else 0.5 * (xbar_t[lo:c + 1].max() + xbar_t[lo:c + 1].min()))
            Dp = bp * m + ap * (xbar - xbar_t[c - L] - Dp)
        x = xbar + sign * Dp / div if c >= L else xbar
        if not np.isfinite(x) or abs(x) > 1e6:
            out[c:] = np.inf
            break
        out[c] = x
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    ap.add_argument("--sweep", action="store_true",
                    help="also search gains (same on every axis) for reading A on the first seed")
    args = ap.parse_args(argv)
    print("max |position error| [m] after the first two periods, Table 2 gains, per axis x/y/z")
    print(f"{'seed':>4} " + " ".join(f"{r:>22}" for r in READINGS))
    for seed in args.seeds:
        st = simulate("thesis-stationary", seed=seed)
        osc = simulate("thesis-oscillating", seed=seed + 1)
        cal = calibrate(_record(st))
        rec = _record(osc)
        dt = rec.dt
        a, _ = kalman_filter(rec.f_b, dt, cal.kalman())
        L = int(round(1.0 / (osc.config["motion"]["frequency_hz"] * dt)))
        t = rec.time - rec.time[0]
        late = t >= 10.0
        cells = []
        for reading in READINGS:
            errs = []
            for j, axis in enumerate("xyz"):
                x = law(a[:, j], dt, L, TABLE2[axis], cal.d_v[j], cal.d_p[j], cal.bias[j], reading)
                errs.append(np.abs(x - osc.columns[f"p{axis}_true"])[late].max())
            cells.append("/".join("diverges" if not np.isfinite(e) or e > 1e3 else f"{e:.3f}"
                                  for e in errs))
        print(f"{seed:>4} " + " ".join(f"{c:>22}" for c in cells))
        if args.sweep and seed == args.seeds[0]:
            best = []
            for alpha in (0.2, 0.5, 0.8, 1.0):
                for beta_v in (1.0, 2.0, 4.0, 6.0):
                    for beta_p in (0.5, 1.0, 2.0, 4.0):
                        g = (alpha, alpha, beta_v, beta_p)
                        e = max(np.abs(law(a[:, j], dt, L, g, cal.d_v[j], cal.d_p[j],
                                           cal.bias[j], "A")
                                       - osc.columns[f"p{ax}_true"])[late].max()
                                for j, ax in enumerate("xyz"))
                        best.append((e, g))
            best.sort()
            print("  gain search, reading A, seed", seed,
                  "(alpha_v = alpha_p, beta_v, beta_p): best five")
            for e, g in best[:5]:
                print(f"    alpha {g[0]:.1f}  beta_v {g[2]:.1f}  beta_p {g[3]:.1f}:  "
                      f"max error {e:.3f} m")


if __name__ == "__main__":
    main()
