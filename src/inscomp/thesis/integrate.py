"""Cumulative numerical integration of uniformly sampled signals (thesis eq. 11 and 13).

Three causal rules, each usable sample by sample (so that streaming gives the batch numbers):

``"rectangular"``
    ``S[k] = S[k-1] + f[k] dt`` (right end point, what ``cumsum(f) * dt`` computes);
    first order: exact for constants only.
``"trapezoidal"``
    ``S[k] = S[k-1] + (f[k-1] + f[k]) dt / 2``; second order, exact for straight lines.
``"simpson"``
    composite Simpson ``S[2m] = S[2m-2] + (f[2m-2] + 4 f[2m-1] + f[2m]) dt / 3`` at even
    nodes and the three-point quadratic rule ``S[2m+1] = S[2m] + (-f[2m-1] + 8 f[2m] +
    5 f[2m+1]) dt / 12`` at odd nodes; fourth order (exact for cubics at even nodes and for
    quadratics everywhere) except on the very first interval, which has no earlier sample
    and uses the trapezoid (a single local error of ``dt^3 f''/12`` at node 1 that does not
    propagate to later nodes).

``S[0] = 0``: the integral starts at the first sample.
"""

from __future__ import annotations

import numpy as np

from inscomp._kernels import accel as _k
from inscomp.errors import ConfigError

__all__ = ["RULES", "rule_code", "new_state", "cumulative"]

RULES = {"rectangular": _k.RECT, "trapezoidal": _k.TRAP, "simpson": _k.SIMPSON}


def rule_code(rule: str) -> int:
    """Kernel code of an integration rule name; raises ConfigError on an unknown name."""
    try:
        return RULES[rule]
    except KeyError:
        raise ConfigError(f"Expected rule in {sorted(RULES)}, got {rule!r}") from None


def new_state(k: int) -> np.ndarray:
    """A fresh integrator state for ``k`` channels (layout: :mod:`inscomp._kernels.accel`)."""
    return _k.new_int_state(k)


def cumulative(f: np.ndarray, dt: float, rule: str = "trapezoidal", *,
               state: np.ndarray | None = None) -> np.ndarray:
    """Running integral of ``f`` sampled every ``dt``.

    Parameters
    ----------
    f : (n,) or (n, k) ndarray
        Integrand samples (e.g. acceleration [m/s^2]).
    dt : float
        Sample interval [s].
    rule : {"rectangular", "trapezoidal", "simpson"}
        Integration rule (see the module docstring).
    state : ndarray, optional
        Integrator state from a previous call or :func:`new_state`, continued in place.

    Returns
    -------
    ndarray, same shape as ``f``
        ``S[k]``, the integral from the first sample (of the first call) to sample ``k``
        (e.g. velocity [m/s]).

    Raises
    ------
    ConfigError
        On an unknown rule or a non-positive ``dt``.
    """
    if not dt > 0:
        raise ConfigError(f"Expected dt > 0, got {dt}")
    code = rule_code(rule)
    f = np.ascontiguousarray(f, dtype=np.float64)
    one = f.ndim == 1
    f2 = f[:, None] if one else f
    st = new_state(f2.shape[1]) if state is None else state
    out = np.empty_like(f2)
    _k.integrate(f2, float(dt), code, st, out)
    return out[:, 0] if one else out
