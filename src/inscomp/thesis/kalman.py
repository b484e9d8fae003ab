"""Kalman-filter denoising of accelerometer axes (thesis section 2.1, 2.4 and Fig. 8-9).

Each axis is filtered on its own with one of two documented state-space models, sampled at
the constant interval ``dt`` [s]:

``"random-walk"`` (state ``a`` [m/s^2])
    ``a[k+1] = a[k] + w[k]``, ``Var w = q dt``; ``z[k] = a[k] + v[k]``, ``Var v = r``.
    ``q`` [m^2/s^5] is the power spectral density of the jerk driving the acceleration.
``"constant-jerk"`` (state ``[a, j]``, ``j`` [m/s^3])
    ``a[k+1] = a[k] + dt j[k] + ...``, ``j`` a random walk driven by white snap of PSD
    ``q`` [m^2/s^7]; the discrete process noise is
    ``q [[dt^3/3, dt^2/2], [dt^2/2, dt]]``. Follows ramps without lag.

``r`` [m^2/s^4] is the variance of one sample's white measurement noise: estimate it from a
stationary record with :func:`noise_variance`. ``q`` is given, derived from a bandwidth with
:func:`q_for_cutoff`, or tuned by maximum likelihood with :func:`tune_q`.

Three forms are offered: the time-varying filter (:func:`kalman_filter`, which switches to
the fixed gain exactly when the covariance reaches its floating-point fixed point), its
steady-state gain from the discrete algebraic Riccati equation (:func:`steady_state_gain`),
and the offline Rauch-Tung-Striebel smoother (:func:`kalman_smooth`, no phase lag).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from inscomp._kernels import accel as _k
from inscomp.errors import ConfigError

__all__ = [
    "MODELS", "model_code", "KalmanModel", "noise_variance", "noise_variance_moving",
    "steady_state_gain", "q_for_cutoff", "tune_q", "new_state", "kalman_filter", "kalman_smooth",
]

MODELS = {"random-walk": _k.RW, "constant-jerk": _k.CJ}


def model_code(model: str) -> int:
    """The kernel code of a model name; raises ConfigError naming the accepted ones."""
    try:
        return MODELS[model]
    except (KeyError, TypeError):
        raise ConfigError(f"Expected a Kalman model {' or '.join(MODELS)} (--kalman-model), "
                          f"got {model!r}") from None


def _per_axis(value, k: int, name: str) -> np.ndarray:
    arr = np.atleast_1d(np.asarray(value, dtype=np.float64))
    if arr.size == 1:
        arr = np.full(k, arr[0])
    if arr.shape != (k,):
        raise ConfigError(f"Expected {name} as a scalar or {k} values, got {arr.shape[0]}")
    if not np.all(np.isfinite(arr)) or np.any(arr < 0):
        raise ConfigError(f"Expected {name} finite and >= 0, got {arr.tolist()}")
    return np.ascontiguousarray(arr)


@dataclass(frozen=True, kw_only=True)
class KalmanModel:
    """Parameters of the per-axis denoising filter.

    Parameters
    ----------
    model : {"random-walk", "constant-jerk"}
        State-space model (see the module docstring).
    q : float or sequence of float
        Process-noise PSD per axis [m^2/s^5] (random walk) or [m^2/s^7] (constant jerk).
    r : float or sequence of float
        Measurement-noise variance per axis [m^2/s^4].
    """

    model: str = "random-walk"
    q: float | tuple = 1.0
    r: float | tuple = 1e-4

    def __post_init__(self):
        model_code(self.model)
        for name in ("q", "r"):
            val = getattr(self, name)
            arr = np.atleast_1d(np.asarray(val, dtype=np.float64))
            if (not np.all(np.isfinite(arr)) or np.any(arr < 0)
                    or (name == "r" and np.any(arr == 0))):
                raise ConfigError(f"Expected {name} finite and {'> 0' if name == 'r' else '>= 0'}, "
                                  f"got {val}")
            object.__setattr__(self, name, float(arr[0]) if arr.size == 1 else tuple(arr.tolist()))

    def arrays(self, k: int) -> tuple[np.ndarray, np.ndarray]:
        """``q`` and ``r`` as ``(k,)`` arrays."""
        return _per_axis(self.q, k, "q"), _per_axis(self.r, k, "r")


def noise_variance(f_b: np.ndarray) -> np.ndarray:
    """White-noise variance per axis of a stationary record [m^2/s^4].

    A straight line is removed first, so that a slowly drifting bias does not count as noise.

    Parameters
    ----------
    f_b : (n, k) ndarray
        Stationary specific force [m/s^2].

    Returns
    -------
    (k,) ndarray
    """
    f = np.asarray(f_b, dtype=np.float64)
    f = f[:, None] if f.ndim == 1 else f
    n = f.shape[0]
    t = np.linspace(-1.0, 1.0, n)
    coef = np.polynomial.polynomial.polyfit(t, f, 1)
    resid = f - (coef[0] + np.outer(t, coef[1]))
    return resid.var(axis=0, ddof=2)


def noise_variance_moving(f_b: np.ndarray) -> np.ndarray:
    """White-noise variance per axis of a record that may be moving [m^2/s^4].

    From the first differences, which cancel a motion that is slow compared with the sample
    rate: ``Var(z[k+1] - z[k]) = 2 r`` for white noise, taken robustly as
    ``(1.4826 MAD)^2 / 2``. Prefer :func:`noise_variance` on a stationary record.

    Parameters
    ----------
    f_b : (n, k) ndarray
        Specific force [m/s^2].

    Returns
    -------
    (k,) ndarray
    """
    f = np.asarray(f_b, dtype=np.float64)
    f = f[:, None] if f.ndim == 1 else f
    d = np.diff(f[: 1 << 20], axis=0)
    mad = np.median(np.abs(d - np.median(d, axis=0)), axis=0)
    r = (1.4826 * mad) ** 2 / 2.0
    # quantised data can have MAD 0: fall back on the plain variance of the differences
    fallback = d.var(axis=0) / 2.0
    return np.where(r > 0, r, np.maximum(fallback, 1e-30))


def _matrices(model: int, dt: float, q: float):
    if model == _k.RW:
        return np.array([[1.0]]), np.array([[q * dt]]), np.array([[1.0]])
    F = np.array([[1.0, dt], [0.0, 1.0]])
    Q = q * np.array([[dt ** 3 / 3.0, dt ** 2 / 2.0], [dt ** 2 / 2.0, dt]])
    return F, Q, np.array([[1.0, 0.0]])


def steady_state_gain(dt: float, q: float, r: float, model: str = "random-walk"):
    """Steady-state Kalman gain and predicted covariance of one axis (discrete Riccati).

    Parameters
    ----------
    dt : float
        Sample interval [s].
    q : float
        Process-noise PSD (see :class:`KalmanModel`).
    r : float
        Measurement variance [m^2/s^4].
    model : {"random-walk", "constant-jerk"}

    Returns
    -------
    K : (s,) ndarray
        Gain on the state (``s`` = 1 or 2).
    P_pred : (s, s) ndarray
        Predicted (a priori) covariance at the fixed point.
    """
    from scipy.linalg import solve_discrete_are

    F, Q, H = _matrices(model_code(model), dt, q)
    P = solve_discrete_are(F.T, H.T, Q, np.array([[r]]))
    S = float((H @ P @ H.T)[0, 0]) + r
    K = (P @ H.T).ravel() / S
    return K, P


def _response(dt, q, r, model, f_hz):
    F, Q, H = _matrices(model_code(model), dt, q)
    K, _ = steady_state_gain(dt, q, r, model)
    A = (np.eye(F.shape[0]) - np.outer(K, H)) @ F
    zz = np.exp(1j * 2 * np.pi * f_hz * dt)
    x = np.linalg.solve(zz * np.eye(F.shape[0]) - A, K * zz)
    return abs(x[0])


def q_for_cutoff(cutoff_hz: float, dt: float, r: float, model: str = "random-walk") -> float:
    """Process-noise PSD that puts the steady-state filter's -3 dB point at ``cutoff_hz``.

    Parameters
    ----------
    cutoff_hz : float
        Wanted bandwidth [Hz], below the Nyquist frequency ``0.5 / dt``.
    dt : float
        Sample interval [s].
    r : float
        Measurement variance [m^2/s^4].
    model : {"random-walk", "constant-jerk"}

    Returns
    -------
    float
        ``q`` for :class:`KalmanModel`.

    Raises
    ------
    ConfigError
        If the cutoff is not inside (0, Nyquist).
    """
    model_code(model)
    if not 0 < cutoff_hz < 0.5 / dt:
        raise ConfigError(f"Expected 0 < --cutoff-hz < {0.5 / dt:g} Hz (the Nyquist frequency), "
                          f"got {float(cutoff_hz):g}")
    lo, hi = -40.0, 40.0
    base = np.log10(r)
    target = 1.0 / np.sqrt(2.0)
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        if _response(dt, 10 ** (base + mid), r, model, cutoff_hz) < target:
            lo = mid
        else:
            hi = mid
        if hi - lo < 1e-10:
            break
    return float(10 ** (base + 0.5 * (lo + hi)))


def _innovations_nll(z: np.ndarray, dt: float, q: float, r: float, model: str) -> float:
    from scipy.signal import lfilter, ss2tf

    F, _, H = _matrices(model_code(model), dt, q)
    K, P = steady_state_gain(dt, q, r, model)
    S = float((H @ P @ H.T)[0, 0]) + r
    s = F.shape[0]
    # one-step prediction of z from past z: x- = F x, x = x- + K (z - H x-)
    A = F @ (np.eye(s) - np.outer(K, H))
    num, den = ss2tf(A, (F @ K).reshape(-1, 1), H, np.zeros((1, 1)))
    pred = lfilter(num[0], den, z - z[0]) + z[0]   # pred[k]: prediction of z[k] from z[:k]
    y = z - pred
    y = y[50:] if y.size > 200 else y
    return 0.5 * float(np.sum(np.log(S) + y * y / S))


def tune_q(z: np.ndarray, dt: float, r: float, model: str = "random-walk") -> float:
    """Maximum-likelihood process noise for one axis of a (moving) record.

    Maximises the Gaussian likelihood of the steady-state filter's innovations over
    ``log10 q`` with ``r`` held (estimate it from a stationary record first).

    Parameters
    ----------
    z : (n,) ndarray
        Measured acceleration of one axis [m/s^2] (at most the first 2**20 samples are used).
    dt : float
        Sample interval [s].
    r : float
        Measurement variance [m^2/s^4].
    model : {"random-walk", "constant-jerk"}

    Returns
    -------
    float
        The likelihood-maximising ``q``.
    """
    from scipy.optimize import minimize_scalar

    model_code(model)
    z = np.asarray(z, dtype=np.float64)[: 1 << 20]
    base = np.log10(r) + (np.log10(1.0 / dt) if model == "random-walk" else 3 * np.log10(1.0 / dt))
    res = minimize_scalar(lambda lq: _innovations_nll(z, dt, 10 ** lq, r, model),
                          bounds=(base - 12, base + 4), method="bounded",
                          options={"xatol": 1e-3})
    return float(10 ** res.x)


def new_state(k: int, params: KalmanModel | None = None, dt: float | None = None) -> np.ndarray:
    """A fresh filter state for ``k`` axes (initialised by the first sample).

    With ``params`` and ``dt`` it holds the steady-state (Riccati) gain, which the filter
    switches to as soon as its own gain is within a relative 1e-9 of it; without, it turns
    steady only if its covariance stops changing bit for bit.
    """
    if params is None:
        return _k.new_kf_state(k)
    q, r = params.arrays(k)
    k_inf = np.zeros((k, 1 if params.model == "random-walk" else 2))
    for j in range(k):
        try:
            k_inf[j], _ = steady_state_gain(float(dt), float(q[j]), float(r[j]), params.model)
        except (np.linalg.LinAlgError, ValueError):
            continue   # unknown: the filter turns steady at its covariance's fixed point
    return _k.new_kf_state(k, k_inf)


def kalman_filter(f_b: np.ndarray, dt: float, params: KalmanModel, *,
                  state: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Causal Kalman filter of each axis.

    Parameters
    ----------
    f_b : (n, k) or (n,) ndarray
        Measured specific force [m/s^2].
    dt : float
        Sample interval [s].
    params : KalmanModel
    state : ndarray, optional
        State from a previous call or :func:`new_state` (continued in place); a fresh one
        when omitted.

    Returns
    -------
    a : ndarray, same shape as ``f_b``
        Filtered acceleration [m/s^2].
    state : ndarray
        The state after the last sample (pass it to the next call to continue; its layout
        belongs to :mod:`inscomp._kernels.accel`).
    """
    z = np.ascontiguousarray(f_b, dtype=np.float64)
    one = z.ndim == 1
    z2 = z[:, None] if one else z
    k = z2.shape[1]
    q, r = params.arrays(k)
    st = new_state(k, params, dt) if state is None else state
    out = np.empty_like(z2)
    _k.kf_filter(z2, float(dt), MODELS[params.model], q, r, st, out)
    return (out[:, 0] if one else out), st


def kalman_smooth(f_b: np.ndarray, dt: float, params: KalmanModel) -> np.ndarray:
    """Offline Rauch-Tung-Striebel smoother of each axis (uses the whole record).

    Parameters
    ----------
    f_b : (n, k) or (n,) ndarray
        Measured specific force [m/s^2].
    dt : float
        Sample interval [s].
    params : KalmanModel

    Returns
    -------
    ndarray, same shape as ``f_b``
        Smoothed acceleration [m/s^2].
    """
    z = np.ascontiguousarray(f_b, dtype=np.float64)
    one = z.ndim == 1
    z2 = z[:, None] if one else z
    q, r = params.arrays(z2.shape[1])
    out = np.empty_like(z2)
    _k.kf_smooth(z2, float(dt), MODELS[params.model], q, r, new_state(z2.shape[1], params, dt), out)
    return out[:, 0] if one else out
