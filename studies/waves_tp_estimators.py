"""Would an energy-weighted peak period meet the issue's Tp target (8 %) on flat-peaked seas?

The peak of a Pierson-Moskowitz spectrum (gamma = 1) is so flat that the peak of a 20-minute
window's spectrum wanders around the generating one (docs/waves.md, Accuracy). The usual
remedy in the field is a peak frequency weighted by a power of the spectrum, which uses the
bins around the peak instead of the largest alone: Young's ``Fp = sum f S^4 / sum S^4``
(Young 1995) and Read's ``Tp5`` (``S^5``, used by the UK's WaveNet). This script measures them
beside ``inscomp waves``'s Tp (the parabola's vertex through the largest bin) on simulated
buoys (``sim.sea``: 2400 s at 10 Hz, two 20-minute windows each, the accelerometer of the
profile turned to the level frame with the true attitude, as tests/waves/test_seastate.py),
each window against the generating spectrum's Tp:

    python studies/waves_tp_estimators.py

Result (2026-12-17; 4 seeds per sea, 8 windows each; docs/waves.md quotes it):

========================  ============  ===========  ===========  ===========
seas                      peak (Tp)     S^4 (Young)  S^5 (Tp5)    S^8
========================  ============  ===========  ===========  ===========
gamma = 1, worst |error|  16.2 %        9.8 %        9.8 %        10.6 %
gamma = 1, mean error     -0.3 %        -5.3 %       -4.4 %       -3.0 %
gamma >= 2, worst |error| 3.4 %         3.8 %        3.6 %        3.4 %
gamma >= 2, mean error    -0.4 %        -0.8 %       -0.6 %       -0.5 %
========================  ============  ===========  ===========  ===========

On the flat peaks the weighted estimators cut the worst error by 40 % (16.2 to 9.8 %) but sit
3-5 % below the generating Tp on the mean (the spectrum has more energy above its peak than
below), and their worst window still misses 8 %. None of them meets the target on one
20-minute window of these seas, so ``inscomp waves`` keeps the standard Tp (the one Datawell
and NDBC report). (The accuracy table of docs/waves.md, 11.8 % worst for gamma = 1, is over
the 14 windows of tests/waves/test_seastate.py; these are 16 windows of three other seas.)
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from inscomp.waves import sea_state  # noqa: E402
from inscomp_testing.seas import make_buoy_record  # noqa: E402

SEAS = [  # Hs [m], Tp [s], gamma, profile
    (0.3, 4.0, 1.0, "consumer-mems"), (3.0, 12.0, 1.0, "consumer-mems"),
    (2.0, 8.0, 1.0, "industrial-mems"), (0.3, 16.0, 3.3, "industrial-mems"),
    (1.0, 6.0, 7.0, "consumer-mems"), (2.0, 10.0, 3.3, "industrial-mems"),
    (5.0, 16.0, 7.0, "industrial-mems"), (5.0, 9.0, 2.0, "consumer-mems")]
SEEDS = (1, 2, 3, 4)
POWERS = (4, 5, 8)


def weighted_tp(f: np.ndarray, S: np.ndarray, p: int) -> np.ndarray:
    """``1 / (sum f S^p / sum S^p)`` per window [s]."""
    w = S ** p
    return 1.0 / (np.sum(f * w, axis=1) / np.sum(w, axis=1))


def main() -> None:
    errors = {False: [], True: []}          # by gamma >= 2
    for hs, tp, gamma, profile in SEAS:
        for seed in SEEDS:
            rec = make_buoy_record(hs=hs, tp=tp, gamma=gamma, seed=seed, profile=profile)
            res = sea_state(rec["time"], rec["a_up"], quantity="acceleration")
            est = [res.tp_s] + [weighted_tp(res.freq_hz, res.spectrum, p) for p in POWERS]
            for k in range(res.n_windows):
                errors[gamma >= 2].append([100.0 * (e[k] / tp - 1.0) for e in est])
    names = ["peak (Tp)"] + [f"S^{p}" for p in POWERS]
    print("| seas | " + " | ".join(names) + " |")
    print("|---" * (len(names) + 1) + "|")
    for steep, label in ((False, "gamma = 1"), (True, "gamma >= 2")):
        e = np.array(errors[steep])
        print(f"| {label}, worst abs error | "
              + " | ".join(f"{v:.1f} %" for v in np.abs(e).max(axis=0)) + " |")
        print(f"| {label}, mean error | " + " | ".join(f"{v:+.1f} %" for v in e.mean(axis=0))
              + " |")


if __name__ == "__main__":
    main()
