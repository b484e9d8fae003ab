"""How does the VRU's heave recover from a fault in its input?

Simulated buoys (``sim.sea``: JONSWAP, industrial-MEMS IMU at 20 Hz, 900 s) in four seas. On
each, one fault at a time:

knock A
    ``A`` m/s^2 added to the body-z specific force for 0.1 s at 300 s (a velocity step of
    ``A / 10`` m/s).
seam
    the record's first 600 s joined to itself from 200 s on (a logger restarted, files
    joined): the attitude, the velocity and the wave phase jump at once.
early knock
    30 m/s^2 for 0.1 s at 5 s (before the statistics have settled).
bias step
    0.01 m/s^2 (1 mg) added to the body-z specific force from 300 s on (a bias that shifts,
    with temperature for instance).

Score: the heave RMS error in % of Hs, of the clean record from 60 s, and after the fault
from two minutes after it (the delayed mode without its last 60 s). ``docs/motion.md``
(Limitations) quotes the output; ``tests/motion/test_robustness.py`` holds one sea of it.

    python studies/vru_faults.py
"""

from __future__ import annotations

import numpy as np

from inscomp.motion.vru import run_vru, vru_delayed, vru_settings
from inscomp.sim import sea

RATE_HZ = 20.0
DT = 1.0 / RATE_HZ
SEAS = [(0.5, 5.0, 4), (1.0, 7.0, 6), (2.0, 9.0, 3), (4.0, 14.0, 5)]     # Hs m, Tp s, seed


def rms(x):
    return float(np.sqrt(np.mean(np.square(x))))


def heave_errors(f_b, w_b, truth, start, settings):
    """Heave RMS error [m] from sample ``start`` on: realtime, delayed (its last 60 s left
    out)."""
    rt = run_vru(f_b, w_b, DT, settings)
    dl = vru_delayed(f_b, w_b, DT, settings)[0]
    tail = int(60 * RATE_HZ)
    return (rms(-rt.p_n[start:, 2] - truth[start:]),
            rms(-dl.p_n[start:-tail, 2] - truth[start:-tail]))


def main():
    settings = vru_settings("industrial-mems")
    two_min = int(120 * RATE_HZ)
    cases = ["clean", "knock 2", "knock 10", "knock 30", "seam", "early knock", "bias step"]
    print("heave RMS error [% of Hs], realtime / delayed; after a fault from 2 min after it\n")
    print("| Hs [m] | Tp [s] | " + " | ".join(cases) + " |")
    print("|---|---|" + "---|" * len(cases))
    for hs, tp, seed in SEAS:
        sim = sea.simulate_sea(sea.SeaState(hs_m=hs, tp_s=tp), sea.Buoy(), duration_s=900.0,
                               rate_hz=RATE_HZ, profile="industrial-mems",
                               rng=np.random.default_rng(seed))
        f0, w0 = np.asarray(sim.f_b), np.asarray(sim.omega_ib_b)
        h0 = np.asarray(sim.truth["heave_m"])
        k = int(300 * RATE_HZ)
        cells = []
        for case in cases:
            f, w, h, start = f0.copy(), w0, h0, int(60 * RATE_HZ)
            if case.startswith("knock"):
                f[k:k + 2, 2] += float(case.split()[1])
                start = k + two_min
            elif case == "early knock":
                k5 = int(5 * RATE_HZ)
                f[k5:k5 + 2, 2] += 30.0
                start = k5 + two_min
            elif case == "bias step":
                f[k:, 2] += 0.01
                start = k + two_min
            elif case == "seam":
                a, b = slice(0, int(600 * RATE_HZ)), slice(int(200 * RATE_HZ), None)
                f = np.concatenate([f0[a], f0[b]])
                w = np.concatenate([w0[a], w0[b]])
                h = np.concatenate([h0[a], h0[b]])
                start = int(600 * RATE_HZ) + two_min
            e_rt, e_dl = heave_errors(f, w, h, start, settings)
            cells.append(f"{100 * e_rt / hs:.2f} / {100 * e_dl / hs:.2f}")
        print(f"| {hs:g} | {tp:g} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
