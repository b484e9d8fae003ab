"""Integration rules: exactness, order of accuracy, chunking."""

import numpy as np
import pytest

from inscomp.errors import ConfigError
from inscomp.thesis.integrate import RULES, cumulative


@pytest.mark.parametrize("rule", ["trapezoidal", "simpson"])
def test_constant_acceleration_gives_the_exact_parabola(rule):
    dt, a0 = 0.01, 0.37  # s, m/s^2
    t = np.arange(1001) * dt
    v = cumulative(np.full(t.size, a0), dt, rule)
    x = cumulative(v, dt, rule)
    np.testing.assert_allclose(v, a0 * t, atol=1e-12)  # m/s
    np.testing.assert_allclose(x, 0.5 * a0 * t ** 2, atol=1e-11)  # m


def test_rectangular_is_exact_for_constants_only():
    dt = 0.1
    t = np.arange(11) * dt
    np.testing.assert_allclose(cumulative(np.ones(11), dt, "rectangular"), t, atol=1e-14)
    # for f = t the right-end-point rule overshoots by dt/2 per unit time
    s = cumulative(t, dt, "rectangular")
    assert abs(s[-1] - 0.5) == pytest.approx(0.5 * dt * 1.0, rel=1e-9)


def test_trapezoid_exact_for_lines_and_simpson_for_quadratics():
    dt = 0.05
    t = np.arange(41) * dt
    np.testing.assert_allclose(cumulative(3 * t + 1, dt, "trapezoidal"), 1.5 * t ** 2 + t,
                               atol=1e-12)
    s = cumulative(t ** 2, dt, "simpson")
    exact = t ** 3 / 3
    # every node but node 1 (first interval by the trapezoid) is exact for a quadratic
    np.testing.assert_allclose(np.delete(s, 1), np.delete(exact, 1), atol=1e-13)
    # the trapezoid's error on the first interval, f'' dt^3 / 12
    assert abs(s[1] - exact[1]) == pytest.approx(dt ** 3 / 6, rel=1e-9)


@pytest.mark.parametrize("rule,order", [("rectangular", 1), ("trapezoidal", 2), ("simpson", 4)])
@pytest.mark.parametrize("f,F", [(np.cos, np.sin), (lambda x: x * x, lambda x: x ** 3 / 3)])
def test_order_of_accuracy(rule, order, f, F):
    errs, steps = [], [0.1, 0.05, 0.025]
    for h in steps:
        x = np.arange(0, 1.6 + h / 2, h)
        errs.append(abs(cumulative(f(x), h, rule)[-1] - (F(x[-1]) - F(0.0))))
    if max(errs) < 1e-12:   # exact (Simpson on x^2)
        assert rule == "simpson"
        return
    observed = np.polyfit(np.log(steps), np.log(errs), 1)[0]
    assert observed == pytest.approx(order, abs=0.15)


@pytest.mark.parametrize("rule", list(RULES))
def test_chunked_calls_equal_one_call(rule, rng):
    f = rng.normal(size=(1001, 3))
    whole = cumulative(f, 0.01, rule)
    from inscomp.thesis.integrate import new_state

    st = new_state(3)
    parts = [cumulative(f[a:b], 0.01, rule, state=st)
             for a, b in [(0, 1), (1, 2), (2, 333), (333, 1001)]]
    np.testing.assert_array_equal(np.vstack(parts), whole)


def test_unknown_rule_is_refused():
    with pytest.raises(ConfigError, match="Expected rule in"):
        cumulative(np.ones(3), 0.1, "midpoint")
