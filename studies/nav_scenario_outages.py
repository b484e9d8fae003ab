"""The simulated scenarios' own GNSS outages with the default ``navigate`` (or given settings).

For ``agv-terminal`` and ``ship-waves``, five seeds each: every outage of the scenario (a gap
of more than 5 s between GNSS epochs, from the last fix before to the first after), the mean
and worst over the seeds of the maximum horizontal error of the forward filter, the largest
horizontal 1-sigma the filter gives there, the largest ratio of the two, and the smoother's
maximum error. ``docs/navigation.md`` (sections 6 and 11) quotes it.

    python studies/nav_scenario_outages.py
    python studies/nav_scenario_outages.py '{"motion_noise": false}'
    python studies/nav_scenario_outages.py '{"noise_scale": 1}'
"""

from __future__ import annotations

import json
import sys

import numpy as np
from nav_vehicle_outages import max_horizontal_errors

from inscomp.nav import chain as nv
from inscomp.records import GnssRecord, ImuRecord
from inscomp.sim import navsim


def outage_rows(name: str, fusion: dict, seeds=range(5)) -> list[str]:
    """One line per outage of the scenario."""
    errs, sig, sm = [], [], []
    wins = []
    for seed in seeds:
        sim = navsim.simulate(name, seed=seed)
        tr, g = sim.truth, sim.gnss
        rec = ImuRecord(time=sim.imu.time, f_b=sim.imu.f_b, omega_ib_b=sim.imu.omega_ib_b)
        gr = GnssRecord(time=g.time, lat=g.lat, lon=g.lon, height=g.height, v_n=g.v_n,
                        sd_pos=g.sd_pos, sd_vel=g.sd_vel)
        opts = nv.NavOptions(profile=sim.profile, smooth=True,
                             lever_arm_m=tuple(sim.lever_arm_b), fusion=dict(fusion))
        res = nv.navigate(rec, gr, opts)
        gaps = np.where(np.diff(g.time) > 5.0)[0]
        wins = [(g.time[j], g.time[j + 1]) for j in gaps]
        sdh = np.hypot(res.forward.sd[:, 0], res.forward.sd[:, 1])
        sig.append([float(np.max(sdh[(res.forward.time >= a) & (res.forward.time < b)]))
                    for a, b in wins])
        errs.append(max_horizontal_errors(res.forward, tr, wins))
        sm.append(max_horizontal_errors(res.smoothed, tr, wins))
    E, S, G = np.array(errs), np.array(sm), np.array(sig)
    return [f"{name} outage of {b - a:.0f} s: filter {E[:, j].mean():.1f} / {E[:, j].max():.1f} "
            f"m, 1-sigma up to {G[:, j].max():.1f} m, error up to {np.max(E[:, j] / G[:, j]):.2f}"
            f" sigma; smoother {S[:, j].mean():.2f} / {S[:, j].max():.2f} m"
            for j, (a, b) in enumerate(wins)]


def main() -> None:
    fusion = json.loads(sys.argv[1]) if len(sys.argv) > 1 else {}
    for name in ("agv-terminal", "ship-waves"):
        for line in outage_rows(name, fusion):
            print(line, flush=True)


if __name__ == "__main__":
    main()
