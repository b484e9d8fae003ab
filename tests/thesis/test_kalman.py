"""Kalman denoising: steady state against the Riccati equation, smoother, tuning, chunking."""

import numpy as np
import pytest
from scipy.linalg import solve_discrete_are

from inscomp.errors import ConfigError
from inscomp.thesis import kalman as K

DT = 0.01  # s


@pytest.mark.parametrize("model", ["random-walk", "constant-jerk"])
def test_time_varying_filter_converges_to_the_riccati_gain(model, rng):
    r = 4e-4  # m^2/s^4
    q = K.q_for_cutoff(5.0, DT, r, model)
    z = rng.normal(scale=0.02, size=(3000, 1))
    _, st = K.kalman_filter(z, DT, K.KalmanModel(model=model, q=q, r=r))
    assert st[0, 6] == 1.0  # reached the fixed point
    if model == "random-walk":
        F, Q, H = np.eye(1), np.array([[q * DT]]), np.eye(1)
    else:
        F = np.array([[1, DT], [0, 1]])
        Q = q * np.array([[DT ** 3 / 3, DT ** 2 / 2], [DT ** 2 / 2, DT]])
        H = np.array([[1.0, 0.0]])
    P = solve_discrete_are(F.T, H.T, Q, np.array([[r]]))
    gain = (P @ H.T / (H @ P @ H.T + r)).ravel()
    np.testing.assert_allclose(st[0, 7:7 + gain.size], gain, rtol=1e-9)
    np.testing.assert_allclose(K.steady_state_gain(DT, q, r, model)[0], gain, rtol=1e-12)


@pytest.mark.parametrize("model", ["random-walk", "constant-jerk"])
def test_cutoff_is_the_minus_3_db_point(model):
    r = 1e-3
    q = K.q_for_cutoff(2.0, DT, r, model)
    gain = K._response(DT, q, r, model, 2.0)
    assert gain == pytest.approx(1 / np.sqrt(2), rel=1e-6)


def test_smoother_beats_filter_and_filter_beats_raw(rng):
    t = np.arange(6000) * DT
    a = 0.5 * np.sin(2 * np.pi * 0.3 * t)
    z = a + rng.normal(scale=0.05, size=t.size)
    p = K.KalmanModel(model="constant-jerk", q=K.q_for_cutoff(2.0, DT, 0.0025, "constant-jerk"),
                      r=0.0025)
    filt, _ = K.kalman_filter(z, DT, p)
    smooth = K.kalman_smooth(z, DT, p)
    rms = lambda e: np.sqrt(np.mean(e[200:] ** 2))  # noqa: E731
    assert rms(smooth - a) < 0.8 * rms(filt - a) < 0.8 * rms(z - a)


def test_maximum_likelihood_recovers_the_process_noise(rng):
    q_true, r = 0.5, 1e-3  # m^2/s^5, m^2/s^4
    n = 200_000
    a = np.cumsum(rng.normal(scale=np.sqrt(q_true * DT), size=n))
    z = a + rng.normal(scale=np.sqrt(r), size=n)
    q_hat = K.tune_q(z, DT, r)
    assert q_hat == pytest.approx(q_true, rel=0.1)


def test_chunked_filter_equals_one_call(rng):
    z = rng.normal(size=(2000, 3))
    p = K.KalmanModel(model="constant-jerk", q=3.0, r=0.5)
    whole, _ = K.kalman_filter(z, DT, p)
    st = K.new_state(3, p, DT)
    parts = [K.kalman_filter(z[a:b], DT, p, state=st)[0]
             for a, b in [(0, 1), (1, 57), (57, 1500), (1500, 2000)]]
    np.testing.assert_array_equal(np.vstack(parts), whole)


def test_noise_variance_ignores_a_drifting_bias(rng):
    n = 10_000
    f = 0.1 + 1e-4 * np.arange(n)[:, None] + rng.normal(scale=0.02, size=(n, 2))
    np.testing.assert_allclose(K.noise_variance(f), 4e-4, rtol=0.05)
    # the MAD of the differences is a robust but less efficient estimator (sd ~ 3 % here)
    np.testing.assert_allclose(K.noise_variance_moving(f), 4e-4, rtol=0.1)


def test_bad_model_is_refused():
    with pytest.raises(ConfigError, match="Expected a Kalman model random-walk or constant-jerk"):
        K.KalmanModel(model="ewma")


@pytest.mark.parametrize("call", [lambda: K.q_for_cutoff(5.0, 0.01, 1e-4, model="foo"),
                                  lambda: K.steady_state_gain(0.01, 1.0, 1e-4, model="foo"),
                                  lambda: K.tune_q(np.zeros(100), 0.01, 1e-4, model="foo")])
def test_bad_model_is_refused_by_every_function(call):
    """Issue 8: calibrate --kalman-model foo ended in a KeyError traceback."""
    with pytest.raises(ConfigError, match="got 'foo'"):
        call()


def test_negative_noise_is_refused():
    with pytest.raises(ConfigError, match="Expected r finite and > 0"):
        K.KalmanModel(r=-1.0)
