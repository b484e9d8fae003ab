"""``_kernels.eskf``: the propagation's sparse product against the dense matrices it avoids."""

import numpy as np

from inscomp._kernels import eskf as ke


def test_propagation_uses_the_sparse_product_exactly():
    rng = np.random.default_rng(2)
    Fb = rng.normal(size=(9, 3, 3))
    dd = rng.normal(size=6)
    X = rng.normal(size=(15, 15))
    F = np.zeros((15, 15))
    F[0:3, 0:3], F[0:3, 3:6] = Fb[0], np.eye(3)
    F[3:6, 0:3], F[3:6, 3:6], F[3:6, 6:9], F[3:6, 9:12] = Fb[1], Fb[2], Fb[3], Fb[4]
    F[6:9, 0:3], F[6:9, 3:6], F[6:9, 6:9], F[6:9, 12:15] = Fb[5], Fb[6], Fb[7], Fb[8]
    F[9:15, 9:15] = np.diag(dd)
    out = np.empty((15, 15))
    ke.phi_times(Fb, dd, 0.01, X, out)
    assert np.allclose(out, (np.eye(15) + 0.01 * F) @ X, rtol=0, atol=1e-13)
