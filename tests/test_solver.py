"""pig_model.solver: order, L-stability, events and the bounds on every adaptive loop."""

import math

import pytest

from pig_model import solver
from pig_model.solver import IntegrationError, integrate, ros23_step


def _fixed_steps(fun, y0, t_end, n):
    """``n`` fixed ros23 steps from ``y0`` to ``t_end``."""
    h = t_end / n
    y = y0
    a, j, _, _ = fun(y)
    for _ in range(n):
        y, a, j, _, _ = ros23_step(fun, y, a, j, h)
    return y


@pytest.mark.parametrize(("fun", "exact"), [
    (lambda y: (-2.0 * y, -2.0, False, None), math.exp(-2.0)),                 # y' = -2y: e^{-2t}
    (lambda y: (-y * y, -2.0 * y, False, None), 1.0 / 2.0),                   # y' = -y^2: 1/(1+t)
])
def test_second_order_convergence(fun, exact):
    """Global error falls by 4 (order 2) when the step is halved, for linear and nonlinear closed forms."""
    e1 = abs(_fixed_steps(fun, 1.0, 1.0, 20) - exact)
    e2 = abs(_fixed_steps(fun, 1.0, 1.0, 40) - exact)
    e3 = abs(_fixed_steps(fun, 1.0, 1.0, 80) - exact)
    for ratio in (e1 / e2, e2 / e3):
        assert 3.6 < ratio < 4.4


def test_local_error_estimate_is_third_order():
    """The embedded estimate of one step of y' = -y^2 scales as h^3."""
    fun = lambda y: (-y * y, -2.0 * y, False, None)  # noqa: E731
    errs = [abs(ros23_step(fun, 1.0, -1.0, -2.0, h)[3]) for h in (0.02, 0.01)]
    assert errs[0] / errs[1] == pytest.approx(8.0, rel=0.1)


def test_l_stability():
    """|R(z)| of one step of y' = lambda y goes to 0 as z = h lambda -> -inf (L-stable)."""
    def amplification(z):
        fun = lambda y: (z * y, z, False, None)  # noqa: E731
        return abs(ros23_step(fun, 1.0, z, z, 1.0)[0])

    r = [amplification(z) for z in (-1e2, -1e4, -1e6)]
    assert r[0] > r[1] > r[2]
    assert r[2] < 1e-5  # one huge step of y' = -1e6 y lands on the equilibrium


def test_adaptive_run_meets_tolerance():
    seg = integrate(lambda y: (-y * y, -2.0 * y, False, None), 1.0, 9.0, 1e-3, 1e-9, 1e-9)
    assert seg.event is None and seg.elapsed == 9.0
    assert seg.y == pytest.approx(0.1, abs=1e-7)  # 1 / (1 + 9)
    assert seg.quadrature == pytest.approx(math.log(10.0), rel=1e-5)  # trapezoidal int of 1/(1+t)


def test_stop_event_at_zero():
    """Constant deceleration from 1: stops at t = 1 having covered 0.5."""
    seg = integrate(lambda y: (-1.0, 0.0, False, None), 1.0, 5.0, 0.3, 1e-9, 1e-9, direction=1.0, zero_tol=1e-9)
    assert seg.event == "stop" and seg.y == 0.0
    assert seg.elapsed == pytest.approx(1.0, abs=1e-8)
    assert seg.quadrature == pytest.approx(0.5, abs=1e-8)


def test_limit_event_interpolates():
    seg = integrate(lambda y: (0.0, 0.0, False, None), 2.0, 5.0, 0.7, 1e-9, 1e-9, direction=1.0, limits=(-1.0, 3.0))
    assert seg.event == "high" and seg.quadrature == 3.0
    assert seg.elapsed == pytest.approx(1.5, rel=1e-12)


def test_stall_when_a_breakout_cannot_leave_zero():
    seg = integrate(lambda y: (-1.0, 0.0, False, None), 0.0, 1.0, 0.1, 1e-9, 1e-9, direction=1.0)
    assert seg.event == "stall" and seg.y == 0.0 and seg.elapsed == 0.0


def test_flags_are_collected():
    seg = integrate(lambda y: (-y, -1.0, y < 0.5, None), 1.0, 2.0, 0.1, 1e-9, 1e-9)
    assert seg.flag


@pytest.mark.parametrize("fun", [
    lambda y: (math.nan, 0.0, False, None),
    lambda y: (math.inf, -1.0, False, None),
    lambda y: (1e300 * y * y, 1e300, False, None),
])
def test_no_progress_raises_instead_of_looping(fun):
    with pytest.raises(IntegrationError, match=r"below the minimum 1e-12 s"):
        integrate(fun, 1.0, 1.0, 1e-3, 1e-9, 1e-9)


def test_attempt_cap(monkeypatch):
    monkeypatch.setattr(solver, "MAX_ATTEMPTS", 5)
    with pytest.raises(IntegrationError, match=r"more than 5 sub-steps"):
        integrate(lambda y: (-y, -1.0, False, None), 1.0, 1e3, 1e-6, 1e-12, 1e-12)


def test_nan_first_step_is_refused():
    with pytest.raises(IntegrationError, match=r"step nan s below the minimum"):
        integrate(lambda y: (-y, -1.0, False, None), 1.0, 1.0, math.nan, 1e-9, 1e-9)


def test_exponential_euler_is_exact_for_a_linear_equation_and_estimates_curvature():
    from pig_model.solver import exponential_euler_step

    lin = lambda y: (-3.0 * (y - 2.0), -3.0, False, None)  # noqa: E731
    y1, _, _, err = exponential_euler_step(lin, 1.0, 3.0, -3.0, 0.5)
    assert y1 == pytest.approx(2.0 - math.exp(-1.5), rel=1e-15) and err == 0.0
    quad = lambda y: (-y * y, -2.0 * y, False, None)  # noqa: E731  y = 1 / (1 + t)
    y1, _, _, err = exponential_euler_step(quad, 1.0, -1.0, -2.0, 0.01)
    assert abs(y1 - 1.0 / 1.01) == pytest.approx(err, rel=0.2)  # the estimate is the actual error
