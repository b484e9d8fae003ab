"""Does the filter know its own error on the handheld walk? Accuracy and NIS per setting.

Runs ``navigate`` on the rtklibexplorer walk (``gnss_imu/walk_0827`` of the shared data,
ICM-45686 + u-blox RTK) as ``tests/nav/test_walk_data.py`` does: two complementary runs of
15 s outages (15 s off, 15 s on, from 40 s and from 55 s), scored against the 188 withheld
RTK-fixed epochs. For each setting (a JSON object of ``FusionConfig`` fields, or of
``NavOptions`` fields under ``"options"``) it prints the forward and smoothed RMS [m], and
over the GNSS updates of both runs the position and velocity NIS medians with the share
gated. ``docs/navigation.md`` (section 11, "Real data: consistency on the walk") quotes it.

    python studies/nav_walk_consistency.py '{}' '{"noise_scale": 1, "motion_noise": true}'
    python studies/nav_walk_consistency.py '{"states": 21}' --data ../shared/data
    python studies/nav_walk_consistency.py '{}' '{"noise_scale": 2, "motion_noise": false}' --sweep
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path

import numpy as np

from inscomp import nav as nv
from inscomp.io import read_gnss, read_nav_imu
from inscomp.nav.consistency import median_band

PATTERNS = ("30:15:40:-30", "30:15:55:-30")  # 15 s off / 15 s on, shifted by 15 s
# ``--sweep``: the same 15 s off / 15 s on, one run from each start 25, 27.5, ... 60 s: 15
# placements of the outages (30 windows) instead of the 2 complementary runs (4 windows),
# whose figures move by 0.2-0.4 m with any small change of the filter (the outage happens
# to start at a better or a worse moment of the walk)
SWEEP = tuple(f"30:15:{s:g}:-30" for s in np.arange(25.0, 60.01, 2.5))


def load_walk(data: Path):
    """The walk's IMU record, its reading notes and the GNSS record."""
    folder = data / "gnss_imu" / "walk_0827"
    rec, notes, _ = read_nav_imu(folder / "imu_1730.csv")
    return rec, notes, read_gnss(folder / "gnss_1730_sf.pos")


def walk_figures(rec, notes, g, fusion: dict, options: dict | None = None,
                 patterns=PATTERNS) -> dict:
    """Forward and smoothed RMS [m] at the withheld fixes of all runs (one run per outage
    pattern), the range of the runs' forward RMS, and over the GNSS updates of all runs the
    NIS medians and % gated."""
    dur = float(rec.time[-1] - rec.time[0])
    err = {False: [], True: []}
    nis = {0: [], 1: []}
    status = {0: [], 1: []}
    for pattern in patterns:
        settings = dict(profile="icm45686", imu_rpy_deg=(180.0, 0.0, -90.0),
                        lever_arm_m=(0.0, 0.05, 0.0), sampling="point", smooth=True,
                        outages=tuple(nv.outage_windows((), [pattern], duration_s=dur)),
                        fusion=dict(fusion)) | dict(options or {})
        opts = nv.NavOptions(**settings)
        res = nv.navigate(rec, g, opts, imu_notes=notes)
        for smoothed in (False, True):
            err[smoothed].append(nv.score_withheld(res, quality=1, smoothed=smoothed).errors_m)
        for c in (0, 1):
            nis[c].append(np.asarray(res.forward.gnss_nis[:, c]))
            status[c].append(np.asarray(res.forward.gnss_status[:, c]))
    runs = [float(np.sqrt(np.mean(e ** 2))) for e in err[False]]
    out = {"filter_rms_m": float(np.sqrt(np.mean(np.concatenate(err[False]) ** 2))),
           "smoother_rms_m": float(np.sqrt(np.mean(np.concatenate(err[True]) ** 2))),
           "filter_run_rms_m": (min(runs), max(runs))}
    for c, name in ((0, "pos"), (1, "vel")):
        x, st = np.concatenate(nis[c]), np.concatenate(status[c])
        tried = np.isin(st, (1, 2, 3, 5)) & np.isfinite(x)
        out[f"{name}_n"] = int(tried.sum())
        out[f"{name}_nis_median"] = float(np.median(x[tried]))
        out[f"{name}_gated_pct"] = 100.0 * float(np.sum(tried & (st == 2))) / max(tried.sum(), 1)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("settings", nargs="*", default=["{}"],
                    help='FusionConfig fields as JSON ("options": NavOptions fields).')
    ap.add_argument("--data", type=Path,
                    default=Path(os.environ.get("INSCOMP_DATA", "../shared/data")))
    ap.add_argument("--sweep", action="store_true",
                    help="15 placements of the outages (one run from each start 25-60 s in "
                         "2.5 s steps) instead of the 2 complementary runs.")
    args = ap.parse_args()
    rec, notes, g = load_walk(args.data)
    for text in args.settings:
        fusion = json.loads(text)
        options = fusion.pop("options", None)
        r = walk_figures(rec, notes, g, fusion, options, SWEEP if args.sweep else PATTERNS)
        lo, hi = median_band(3, r["pos_n"])
        a, b = r["filter_run_rms_m"]
        print(f"{text}: filter RMS {r['filter_rms_m']:.3f} m (runs {a:.2f}-{b:.2f}), "
              f"smoother {r['smoother_rms_m']:.3f} m;"
              f" position NIS median {r['pos_nis_median']:.2f}, {r['pos_gated_pct']:.1f} % gated"
              f" (n {r['pos_n']}, band {lo:.2f}-{hi:.2f}); velocity {r['vel_nis_median']:.2f}, "
              f"{r['vel_gated_pct']:.1f} % gated (n {r['vel_n']})", flush=True)


if __name__ == "__main__":
    main()
