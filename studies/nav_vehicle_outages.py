"""How far do the vehicle presets carry a consumer-MEMS INS through 60 s GNSS outages?

Simulates a navigation scenario (its own outages removed) for several seeds, withholds GNSS
for 60 s every 120 s from 60 s, runs ``navigate`` with a ``--vehicle`` preset (optionally
the simulated wheel speed and other filter settings) and prints, over all outages, the mean
and the worst of the maximum horizontal error in each (forward filter and RTS smoother)
against the truth, and the NIS medians of the forward filter. ``docs/navigation.md``
(section 11) quotes its output.

    python studies/nav_vehicle_outages.py car-urban --vehicle none car --seeds 5
    python studies/nav_vehicle_outages.py car-urban --vehicle car --odometer \\
        --fusion '{"states": 21}'
"""

from __future__ import annotations

import argparse
import json
import tempfile
from pathlib import Path

import numpy as np

from inscomp.nav import chain as nv
from inscomp.nav import earth
from inscomp.nav.consistency import nis_summary
from inscomp.nav.odometer import Odometer
from inscomp.records import GnssRecord, ImuRecord
from inscomp.sim import navsim

OUTAGE_S, PERIOD_S, FIRST_S = 60.0, 120.0, 60.0


def outage_errors(name: str, vehicle: str, seed: int, *, odometer: bool, fusion: dict,
                  config: Path):
    """Max horizontal error [m] per withheld window (forward, smoothed) and the NIS rows."""
    sim = navsim.simulate(name, seed=seed, config=config)
    tr = sim.truth
    dur = float(tr.time[-1] - tr.time[0])
    wins = [(a, a + OUTAGE_S) for a in np.arange(FIRST_S, dur - OUTAGE_S - 10.0, PERIOD_S)]
    rec = ImuRecord(time=sim.imu.time, f_b=sim.imu.f_b, omega_ib_b=sim.imu.omega_ib_b)
    g = sim.gnss
    gr = GnssRecord(time=g.time, lat=g.lat, lon=g.lon, height=g.height, v_n=g.v_n,
                    sd_pos=g.sd_pos, sd_vel=g.sd_vel)
    odo = None
    if odometer and sim.odometer is not None:
        odo = Odometer(time=sim.odometer.time, speed_m_s=sim.odometer.speed_m_s)
    opts = nv.NavOptions(profile=sim.profile, outages=tuple(wins), smooth=True,
                         lever_arm_m=tuple(sim.lever_arm_b), axle_m=tuple(sim.axle_b),
                         vehicle=vehicle, fusion=dict(fusion))
    res = nv.navigate(rec, gr, opts, odometer=odo)
    out = [max_horizontal_errors(sol, tr, wins, sol.time - res.t0)
           for sol in (res.forward, res.smoothed)]
    return out[0], out[1], nis_summary(res.forward)


def max_horizontal_errors(sol, truth, wins, t=None) -> list[float]:
    """The largest horizontal error [m] of a solution against the truth in each window
    ``(a, b)`` of the times ``t`` (default the solution's own)."""
    k = np.clip(np.searchsorted(truth.time, sol.time - 1e-9), 0, truth.time.size - 1)
    e = earth.dlla_to_ned(sol.lat - truth.lat[k], sol.lon - truth.lon[k],
                          sol.height - truth.height[k], truth.lat[k], truth.height[k])
    t = sol.time if t is None else t
    return [float(np.max(np.hypot(e[(t >= a) & (t < b), 0], e[(t >= a) & (t < b), 1])))
            for a, b in wins]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("scenario", choices=("car-urban", "agv-terminal"))
    ap.add_argument("--vehicle", nargs="+", default=["none", "car"])
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--odometer", action="store_true", help="Use the simulated wheel speed.")
    ap.add_argument("--fusion", default="{}", help="FusionConfig settings as JSON.")
    args = ap.parse_args()
    fusion = json.loads(args.fusion)
    with tempfile.TemporaryDirectory() as tmp:
        cfg = Path(tmp) / "no-outages.toml"
        cfg.write_text("[gnss]\noutages_s = []\n")
        for vehicle in args.vehicle:
            fwd, sm, nis = [], [], {}
            for seed in range(args.seeds):
                f, s, rows = outage_errors(args.scenario, vehicle, seed, odometer=args.odometer,
                                           fusion=fusion, config=cfg)
                fwd += f
                sm += s
                for r in rows:
                    nis.setdefault(r.kind, []).append(r.median)
            med = ", ".join(f"{k} {np.median(v):.2f}" for k, v in nis.items())
            print(f"{args.scenario} --vehicle {vehicle}{' --odometer' if args.odometer else ''} "
                  f"{json.dumps(fusion)}: {len(fwd)} outages; forward mean of max "
                  f"{np.mean(fwd):.2f} m (worst {np.max(fwd):.2f}), smoother {np.mean(sm):.2f} m "
                  f"(worst {np.max(sm):.2f}); NIS medians {med}", flush=True)


if __name__ == "__main__":
    main()
