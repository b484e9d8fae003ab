"""Accuracy of inscomp motion against vqf, offlineVQF, smsfusion's VRU and a non-causal FFT
double integration, on the same records: the shared BROAD trials (skipped without them) and
simulated vessels and buoys across Hs 0.5-4 m and Tp 5-15 s (industrial MEMS, after 60 s).

    python benchmarks/compare_motion.py [--quick] [--json OUT.json]

Prints the markdown tables of docs/motion.md. smsfusion is a test/benchmark-only extra
(``pip install ".[bench]"``); its columns are left out when it is not installed.
"""

from __future__ import annotations

import argparse
import itertools
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

from inscomp.motion import MotionOptions, motion, vru_settings
from inscomp.motion.orientation import vqf_orientation, vqf_smoothed
from inscomp.motion.pipeline import fft_displacement, rpy_from_q
from inscomp.motion.score import broad_trials, inclination_rmse_deg, load_broad
from inscomp.sim import sea


def smsfusion_vru(f_b, omega_b, dt):
    """smsfusion's VRU over FRD samples (NED frame), sample by sample; q_nb (n, 4) or None."""
    try:
        from smsfusion import VRU
    except ImportError:
        return None
    v = VRU(1.0 / dt)
    q = np.empty((f_b.shape[0], 4))
    for k in range(f_b.shape[0]):
        v.update(f_b[k], omega_b[k])
        q[k] = v.quaternion()
    return q * np.where(q[:, :1] < 0, -1.0, 1.0)


def _rms(x):
    return float(np.sqrt(np.mean(np.square(x))))


def broad_table(folder):
    rows = []
    st = vru_settings("consumer-mems", rest=True)
    for path in broad_trials(folder):
        tr = load_broad(path)
        f, w, dt = tr.f_b, tr.omega_b, tr.dt
        est = {"VQF": vqf_orientation(f, w, dt), "offlineVQF": vqf_orientation(f, w, dt,
                                                                               offline=True),
               "inscomp VRU realtime": motion(f, w, dt, MotionOptions(settings=st)).q_nb,
               "inscomp VRU delayed": motion(f, w, dt, MotionOptions(mode="delayed",
                                                                     settings=st)).q_nb,
               "inscomp vqf-smoothed": vqf_smoothed(f, w, dt)}
        q = smsfusion_vru(f, w, dt)
        if q is not None:
            est["smsfusion VRU"] = q
        rows.append((path.stem, {k: inclination_rmse_deg(v, tr) for k, v in est.items()}))
    return rows


def sim_table(quick: bool):
    hs_list = (0.5, 4.0) if quick else (0.5, 1.0, 2.0, 4.0)
    tp_list = (5.0, 15.0) if quick else (5.0, 8.0, 11.0, 15.0)
    out = []
    for i, (kind, hs, tp) in enumerate(itertools.product(("vessel", "buoy"), hs_list, tp_list)):
        body = sea.Vessel(imu_lever_arm_m=(8.0, 0.0, -4.0)) if kind == "vessel" else sea.Buoy()
        sim = sea.simulate_sea(sea.SeaState(hs_m=hs, tp_s=tp, direction_deg=300.0), body,
                               duration_s=600.0, rate_hz=50.0, profile="industrial-mems",
                               rng=np.random.default_rng(1000 + i))
        dt = 0.02
        t = sim.truth
        keep = (sim.time > 60.0) & (sim.time < sim.time[-1] - 60.0)
        hs_real = 4.0 * np.std(t["heave_m"])
        r = {}

        def att(q, name, r=r, t=t, keep=keep):
            rpy = np.rad2deg(rpy_from_q(q))
            r[name] = max(_rms((rpy[:, 0] - t["roll_deg"])[keep]),
                          _rms((rpy[:, 1] - t["pitch_deg"])[keep]))

        rt = motion(sim.f_b, sim.omega_ib_b, dt)
        dl = motion(sim.f_b, sim.omega_ib_b, dt, MotionOptions(mode="delayed"))
        att(rt.q_nb, "inscomp realtime")
        att(dl.q_nb, "inscomp delayed")
        att(vqf_orientation(sim.f_b, sim.omega_ib_b, dt), "VQF")
        att(vqf_orientation(sim.f_b, sim.omega_ib_b, dt, offline=True), "offlineVQF")
        q = smsfusion_vru(sim.f_b, sim.omega_ib_b, dt)
        if q is not None:
            att(q, "smsfusion VRU")
        h = {"inscomp realtime": rt.heave, "inscomp delayed": dl.heave}
        a_n = np.einsum("kij,kj->ki", _dcm(dl.q_nb), sim.f_b)
        a_n[:, 2] += 9.80665
        h["FFT double integration"] = -fft_displacement(a_n, dt)[0][:, 2]
        # % of the sea's Hs (the measure); the body's own heave height beside it
        heave = {k: 100.0 * _rms((v - t["heave_m"])[keep]) / hs for k, v in h.items()}
        heave_body = {k: 100.0 * _rms((v - t["heave_m"])[keep]) / hs_real for k, v in h.items()}
        out.append({"body": kind, "hs_m": hs, "tp_s": tp, "attitude_deg": r,
                    "heave_pct_hs": heave, "heave_pct_body_heave": heave_body,
                    "heave_rms_error_m": {k: _rms((v - t["heave_m"])[keep])
                                          for k, v in h.items()},
                    "body_heave_hs_m": hs_real})
        print(f"  {kind} Hs {hs} Tp {tp}: " + " ".join(f"{k} {v:.3f}" for k, v in r.items())
              + " | " + " ".join(f"{k} {v:.2f}%" for k, v in heave.items()), file=sys.stderr)
    return out


def _dcm(q):
    from inscomp.motion.pipeline import _dcm as d

    return d(q)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="4 sea states instead of 16")
    ap.add_argument("--json", type=Path, help="write the figures as JSON")
    ap.add_argument("--broad", type=Path,
                    default=Path(os.environ.get("INSCOMP_DATA", Path(__file__).resolve()
                                                .parents[2] / "shared" / "data")) / "broad")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    result = {}
    if args.broad.is_dir():
        rows = broad_table(args.broad)
        names = list(rows[0][1])
        print("\n### BROAD: inclination RMSE over the movement phase [deg]\n")
        print("| trial | " + " | ".join(names) + " |")
        print("|---|" + "---|" * len(names))
        for trial, r in rows:
            print(f"| {trial} | " + " | ".join(f"{r[k]:.3f}" for k in names) + " |")
        means = {k: float(np.mean([r[k] for _, r in rows])) for k in names}
        print("| **mean** | " + " | ".join(f"**{means[k]:.3f}**" for k in names) + " |")
        result["broad"] = {"trials": rows, "mean": means}
    else:
        print(f"(no BROAD trials at {args.broad}: skipped)")
    sims = sim_table(args.quick)
    result["sim"] = sims
    names = list(sims[0]["attitude_deg"])
    print("\n### Simulated vessels and buoys: worst of roll and pitch RMS error [deg]\n")
    print("| body | Hs [m] | Tp [s] | " + " | ".join(names) + " |")
    print("|---|---|---|" + "---|" * len(names))
    for s in sims:
        print(f"| {s['body']} | {s['hs_m']:g} | {s['tp_s']:g} | "
              + " | ".join(f"{s['attitude_deg'][k]:.3f}" for k in names) + " |")
    print("| **max** | | | " + " | ".join(
        f"**{max(s['attitude_deg'][k] for s in sims):.3f}**" for k in names) + " |")
    hn = list(sims[0]["heave_pct_hs"])
    print("\n### Simulated vessels and buoys: heave RMS error [% of the sea's Hs] (and [cm])\n")
    print("| body | Hs [m] | Tp [s] | body's heave 4 sigma [m] | " + " | ".join(hn) + " |")
    print("|---|---|---|---|" + "---|" * len(hn))
    for s in sims:
        print(f"| {s['body']} | {s['hs_m']:g} | {s['tp_s']:g} | {s['body_heave_hs_m']:.2f} | "
              + " | ".join(f"{s['heave_pct_hs'][k]:.2f} ({100 * s['heave_rms_error_m'][k]:.1f})"
                           for k in hn) + " |")
    print("| **max** | | | | " + " | ".join(
        f"**{max(s['heave_pct_hs'][k] for s in sims):.2f}**" for k in hn) + " |")
    print(f"\n({time.perf_counter() - t0:.0f} s)")
    if args.json:
        args.json.write_text(json.dumps(result, indent=1))


if __name__ == "__main__":
    main()
