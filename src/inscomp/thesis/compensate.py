"""Drift compensation of double-integrated acceleration: the thesis's two laws.

Constant drift compensation (eq. 10-14)
---------------------------------------
See :mod:`inscomp.thesis.calibration` for the recursion and for how ``d_v``, ``d_p`` are found.
:func:`constant` applies them sample by sample.

Periodic drift compensation (eq. 15-16, Fig. 7, Table 2) -- our reading
-----------------------------------------------------------------------
The thesis gives::

    d_v(t+1) = beta_v (max(peak) + min(peak)) / 2 + alpha_v (v-bar(t+1) - v-bar(t+1-L) - d_v(t))
    d_p(t+1) = beta_p (max(peak) + min(peak)) / 2 + alpha_p (y-bar(t+1) - y-bar(t+1-L) - d_p(t))

with L the period of the dominant frequency, a "periodic L data table", and Table 2's gains
(x: alpha 0.5/0.5, beta 6/2; y: 0.5/0.1, 5/1; z: 0.5/0.1, 5/4 for velocity/distance). The
text leaves the units, the signs and what the peaks are taken over open. Our choices, each
forced by a measurement (``docs/thesis-law.md`` has the numbers of the alternatives):

1. *Time base.* ``t`` counts samples and eq. 15-16 are evaluated at every sample once a
   full period is in the table (``t + 1 >= L``); before that only the constant gains act.
   ``L = round(fs / f0)`` with ``f0`` from :func:`inscomp.thesis.spectrum.dominant_frequency`.
2. *Tables.* The periodic L data tables hold the last ``L`` values of v-bar and y-bar, the
   velocity and position after each integration step and before that step's periodic
   correction (the closed loop of eq. 11-14, with the constant gains applied if a
   calibration is given).
3. *Peaks.* ``max(peak)`` and ``min(peak)`` are the largest and smallest value of the table
   the law acts on -- velocity table in eq. 15, position table in eq. 16 -- so their
   mid-level is the offset of that quantity over the last period, which is zero for a truly
   periodic motion. (Taking them over the acceleration instead, with beta as a time,
   measured 10-100 times worse with Table 2's gains.)
4. *Units.* ``d_v``, ``d_p`` of eq. 15-16 are corrections per period [m/s, m]: the
   bracket ``v-bar(t+1) - v-bar(t+1-L)`` is a change over one period. They are applied per
   sample as ``d/L``, so over one period the correction adds up to ``d``. alpha and beta
   are dimensionless.
5. *Sign.* Applied as ``v = v-bar - d_v / L`` and ``x = x-bar - d_p / L``. With eq. 12's
   ``+`` sign and Table 2's positive gains the law feeds the drift back in the direction
   that grows it (measured: tens of metres within a minute).
6. *Initial state.* Tables start empty (zeros), ``d_v = d_p = 0``; nothing assumes the
   initial velocity.

The compensated position oscillates about the mid-level of its own last period, i.e. about
the mean position: the law cannot know any other origin.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from inscomp._kernels import accel as _k
from inscomp.errors import ConfigError
from inscomp.thesis.integrate import rule_code

__all__ = ["TABLE2", "ThesisGains", "DriftState", "ThesisLawState", "constant", "thesis_periodic",
           "run_drift", "run_law"]

#: Thesis Table 2: per axis, (alpha_v, alpha_p, beta_v, beta_p).
TABLE2 = {"x": (0.5, 0.5, 6.0, 2.0), "y": (0.5, 0.1, 5.0, 1.0), "z": (0.5, 0.1, 5.0, 4.0)}


@dataclass(frozen=True, kw_only=True)
class ThesisGains:
    """Gains of the thesis's periodic law, per axis (dimensionless, see the module docs).

    Parameters
    ----------
    alpha_v, alpha_p, beta_v, beta_p : tuple of float
        One value per axis.
    """

    alpha_v: tuple
    alpha_p: tuple
    beta_v: tuple
    beta_p: tuple

    def __post_init__(self):
        k = len(self.alpha_v)
        for name in ("alpha_v", "alpha_p", "beta_v", "beta_p"):
            vals = tuple(float(v) for v in getattr(self, name))
            if len(vals) != k or not all(np.isfinite(vals)):
                raise ConfigError(f"Expected {k} finite values in {name}, got {vals}")
            object.__setattr__(self, name, vals)

    @classmethod
    def table2(cls, axes=("x", "y", "z")) -> ThesisGains:
        """The thesis's Table 2 preset for ``axes``."""
        rows = [TABLE2[a] for a in axes]
        return cls(alpha_v=tuple(r[0] for r in rows), alpha_p=tuple(r[1] for r in rows),
                   beta_v=tuple(r[2] for r in rows), beta_p=tuple(r[3] for r in rows))

    def arrays(self):
        return tuple(np.ascontiguousarray(getattr(self, n), dtype=np.float64)
                     for n in ("alpha_v", "beta_v", "alpha_p", "beta_p"))


@dataclass
class DriftState:
    """State of eq. 11-14 for ``k`` axes: the integrators of a and v and the compensated
    velocity and position (layouts: :mod:`inscomp._kernels.accel`)."""

    int_a: np.ndarray
    int_v: np.ndarray
    vx: np.ndarray

    @classmethod
    def new(cls, k: int) -> DriftState:
        return cls(_k.new_int_state(k), _k.new_int_state(k), _k.new_vx_state(k))

    def velocity_position(self) -> tuple[np.ndarray, np.ndarray]:
        """Copies of the last compensated velocity [m/s] and position [m], ``(k,)`` each."""
        return self.vx[:, _k.VX_V].copy(), self.vx[:, _k.VX_X].copy()


@dataclass
class ThesisLawState(DriftState):
    """State of the periodic law: :class:`DriftState` plus the per-period gains and the L data
    tables (layouts: :mod:`inscomp._kernels.accel`; the tables hold the axes in the lanes of
    :data:`inscomp._kernels.lanes.LANES`-wide groups)."""

    law: np.ndarray = field(default=None)
    tab: np.ndarray = field(default=None)

    @classmethod
    def after(cls, drift: DriftState, period: int) -> ThesisLawState:
        """A law that starts now, on an integration that has been running (``drift``):
        its tables start empty and it acts once they hold a period."""
        st = cls.new(drift.vx.shape[0], period)
        st.int_a[:] = drift.int_a
        st.int_v[:] = drift.int_v
        st.vx[:] = drift.vx
        return st

    @classmethod
    def new(cls, k: int, period: int) -> ThesisLawState:
        return cls(_k.new_int_state(k), _k.new_int_state(k), _k.new_vx_state(k),
                   _k.new_law_state(k), _k.new_law_tables(k, period))

    @property
    def period(self) -> int:
        """``L`` [samples], the period the tables hold."""
        return _k.law_tables_period(self.tab)


def _as2d(a):
    a = np.ascontiguousarray(a, dtype=np.float64)
    return (a[:, None], True) if a.ndim == 1 else (a, False)


def constant(a: np.ndarray, dt: float, *, d_v=0.0, d_p=0.0, rule: str = "trapezoidal",
             state: DriftState | None = None):
    """Velocity and position by eq. 11-14 with constant per-step gains.

    Parameters
    ----------
    a : (n, k) or (n,) ndarray
        Acceleration [m/s^2] (filtered), uniformly sampled.
    dt : float
        Sample interval [s].
    d_v : float or (k,) array_like
        Velocity gain [m/s per step] (0: no compensation).
    d_p : float or (k,) array_like
        Position gain [m per step].
    rule : {"rectangular", "trapezoidal", "simpson"}
    state : DriftState, optional
        Continue from a previous call (updated in place).

    Returns
    -------
    v : ndarray like ``a``
        Velocity [m/s], 0 at the first sample.
    x : ndarray like ``a``
        Position [m], 0 at the first sample.
    state : DriftState
    """
    a2, one = _as2d(a)
    k = a2.shape[1]
    dv = np.ascontiguousarray(np.broadcast_to(np.asarray(d_v, float), (k,)))
    dp = np.ascontiguousarray(np.broadcast_to(np.asarray(d_p, float), (k,)))
    st = DriftState.new(k) if state is None else state
    v = np.empty_like(a2)
    x = np.empty_like(a2)
    _k.drift(a2, float(dt), rule_code(rule), dv, dp, st.int_a, st.int_v, st.vx, v, x)
    return (v[:, 0], x[:, 0], st) if one else (v, x, st)


def thesis_periodic(a: np.ndarray, dt: float, period: int, gains: ThesisGains, *,
                    d_v=0.0, d_p=0.0, rule: str = "trapezoidal",
                    state: ThesisLawState | None = None):
    """Velocity and position with the thesis's periodic drift compensation (eq. 15-16).

    Parameters
    ----------
    a : (n, k) or (n,) ndarray
        Filtered acceleration [m/s^2], uniformly sampled.
    dt : float
        Sample interval [s].
    period : int
        ``L``, the dominant period in samples (>= 2).
    gains : ThesisGains
        alpha, beta per axis (e.g. ``ThesisGains.table2(axes)``).
    d_v, d_p : float or (k,) array_like
        Constant calibration gains [m/s, m per step] applied underneath (eq. 12, 14).
    rule : {"rectangular", "trapezoidal", "simpson"}
    state : ThesisLawState, optional
        Continue from a previous call (updated in place).

    Returns
    -------
    v, x : ndarray like ``a``
        Velocity [m/s] and position [m].
    state : ThesisLawState

    Raises
    ------
    ConfigError
        If ``period < 2`` or the gains do not match the axes.
    """
    a2, one = _as2d(a)
    k = a2.shape[1]
    period = int(period)
    if period < 2:
        raise ConfigError(f"Expected a period of at least 2 samples, got {period}")
    if len(gains.alpha_v) != k:
        raise ConfigError(f"Expected gains for {k} axes, got {len(gains.alpha_v)}")
    dv = np.ascontiguousarray(np.broadcast_to(np.asarray(d_v, float), (k,)))
    dp = np.ascontiguousarray(np.broadcast_to(np.asarray(d_p, float), (k,)))
    st = ThesisLawState.new(k, period) if state is None else state
    if st.period != period:
        raise ConfigError(f"Expected a state for period {period}, got {st.period}")
    v = np.empty_like(a2)
    x = np.empty_like(a2)
    run_law(a2, float(dt), None, None, rule, period, gains, dv, dp, st, v, x)
    return (v[:, 0], x[:, 0], st) if one else (v, x, st)


def _filter_args(kalman, kf_state, k: int):
    """The kernels' ``(model, q, r, state)`` of a denoising filter (None: no filter)."""
    from inscomp.thesis.kalman import MODELS

    if kalman is None:
        return _k.NOFILTER, np.zeros(k), np.zeros(k), _k.new_kf_state(k)
    q, r = kalman.arrays(k)
    return MODELS[kalman.model], q, r, kf_state


def run_drift(z, dt, kalman, kf_state, rule, d_v, d_p, st: DriftState, v, x, a_out=None) -> None:
    """Eq. 11-14 on ``z`` ``(n, k)`` in one pass with the denoising filter: measured
    acceleration filtered on the way by ``kalman`` (a
    :class:`~inscomp.thesis.kalman.KalmanModel` with state ``kf_state`` from
    :func:`inscomp.thesis.kalman.new_state`), or already filtered acceleration when
    ``kalman`` is None. Writes ``v``, ``x`` (and the filtered acceleration into ``a_out``
    ``(n, k)`` when given); updates the states."""
    k = z.shape[1]
    model, q, r, kf_state = _filter_args(kalman, kf_state, k)
    _k.filter_drift(z, float(dt), model, q, r, kf_state, rule_code(rule),
                    np.ascontiguousarray(d_v, dtype=np.float64),
                    np.ascontiguousarray(d_p, dtype=np.float64), st.int_a, st.int_v, st.vx,
                    np.empty((0, k)) if a_out is None else a_out, v, x)


def run_law(z, dt, kalman, kf_state, rule, period, gains, d_v, d_p, st, v, x) -> None:
    """The law's kernel on ``z`` ``(n, k)``: measured acceleration filtered on the way by
    ``kalman`` (a :class:`~inscomp.thesis.kalman.KalmanModel` with state ``kf_state``), or already
    filtered acceleration when ``kalman`` is None. Writes ``v``, ``x``; updates the states."""
    model, q, r, kf_state = _filter_args(kalman, kf_state, z.shape[1])
    av, bv, ap, bp = gains.arrays()
    _k.thesis_law(z, dt, model, q, r, kf_state, rule_code(rule), int(period),
                  np.ascontiguousarray(d_v, dtype=np.float64),
                  np.ascontiguousarray(d_p, dtype=np.float64), av, bv, ap, bp, st.int_a, st.int_v,
                  st.vx, st.law, st.tab, v, x)
