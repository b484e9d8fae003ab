"""``_kernels.accel``: the specialised loops against the generic ones they stand for."""

import numpy as np

from inscomp._kernels import accel as K

DT = 0.01   # s
F0 = 0.2    # Hz


def test_harmonic_vector_kernel_equals_the_generic_loop(rng):
    """The 3-harmonic fixed-gain loop with four axes per vector (five axes: a full group and
    a partial one) against the generic per-axis loop, bit for bit."""
    n, k, H = 3000, 5, 3
    z = rng.normal(size=(n, k))
    w = 2 * np.pi * F0 * np.arange(1, H + 1)
    cs = np.stack([np.cos(w * DT), np.sin(w * DT), 1 / w, 1 / w ** 2], axis=1)
    X = rng.normal(size=(k, 1 + 2 * H))
    gain = rng.uniform(0.0, 0.05, size=(k, 1 + 2 * H))
    out = {}
    for name in ("generic", "lanes"):
        Xs, v, x, b = X.copy(), np.zeros((n, k)), np.zeros((n, k)), np.zeros((n, k))
        if name == "generic":
            K._harmonic_steady(z, cs, Xs, gain, v, x, b, True, 10, n)
        else:
            K._harmonic_steady_h3(z, cs, Xs, gain, v, x, b, True, 10, n)
        out[name] = (Xs, v, x, b)
    for a, b in zip(out["generic"], out["lanes"], strict=True):
        np.testing.assert_array_equal(a, b)
