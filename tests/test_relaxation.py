"""pig_model.relaxation: the exact relaxation and each of its refusals (then the integrator runs)."""

import math

import pytest

from pig_model.relaxation import equilibrium, relax
from pig_model.solver import integrate, ros23_step


def _linear(k, root):
    return lambda v: (-k * (v - root), -k, False)


def _fine(fun, v, t, n=20000):
    """Reference: ``n`` fixed ros23 steps, and the trapezoidal distance."""
    h = t / n
    a, j, _ = fun(v)
    x = 0.0
    for _ in range(n):
        v_new, a, j, _, _ = ros23_step(fun, v, a, j, h)
        x += 0.5 * h * (v + v_new)
        v = v_new
    return v, x


def test_linear_relaxation_is_exact():
    """v' = -k (v - v*): distance v* h + (v0 - v*) / k once the transient is over."""
    fun = _linear(50.0, 2.0)
    v0 = 1.95
    vs, dist, _ = relax(fun, 10.0, v0, *fun(v0)[:2], 1.0)
    assert vs == pytest.approx(2.0, abs=1e-14)
    assert dist == pytest.approx(2.0 * 10.0 + (v0 - 2.0) / 50.0, rel=1e-14)


def test_nonlinear_relaxation_matches_fine_integration():
    fun = lambda v: (-30.0 * (v - 2.0) * (1.0 + 0.5 * (v - 2.0)), -30.0 * (1.0 + (v - 2.0)), False)  # noqa: E731
    v0 = 1.92
    vs, dist, _ = relax(fun, 5.0, v0, *fun(v0)[:2], 1.0)
    v_ref, x_ref = _fine(fun, v0, 5.0)
    assert vs == pytest.approx(v_ref, abs=1e-9)
    assert dist == pytest.approx(x_ref, abs=1e-6)


def _with_bump(k, root, height, centre, width):
    """``-k (v - root)`` plus a narrow Gaussian bump: a second root the sampling can miss."""
    def fun(v):
        g = height * math.exp(-(((v - centre) / width) ** 2))
        return -k * (v - root) + g, -k - 2.0 * (v - centre) / width**2 * g, False
    return fun


CUBIC = lambda v: (-((v - 2.0) ** 3), -3.0 * (v - 2.0) ** 2, False)  # noqa: E731


@pytest.mark.parametrize(("name", "fun", "v0", "step"), [
    ("step too short for the transient to decay", _linear(5.0, 2.0), 1.95, 1.0),
    ("unstable: dA/dv > 0", lambda v: (0.1 * (v - 2.0), 0.1, False), 1.95, 10.0),
    ("Newton meets dA/dv >= 0", lambda v: (-math.sin(v), -math.cos(v), False), 1.4, 400.0),
    ("Newton does not converge (triple root)", CUBIC, 2.5, 200.0),
    ("jump above MAX_JUMP", _linear(50.0, 2.0), 1.5, 10.0),
    ("equilibrium at rest (below SPEED_FLOOR)", _linear(50.0, 0.0005), 0.0006, 10.0),
    ("A(v0) points away from the Newton root", _with_bump(50.0, 2.0, 3.0, 2.05, 0.003), 2.05, 10.0),
    ("another root between v0 and v*", _with_bump(50.0, 2.0, -5.0, 1.975, 0.002), 1.95, 10.0),
])
def test_refusals_then_the_integrator_is_right(name, fun, v0, step):
    a0, j0, _ = fun(v0)
    assert relax(fun, step, v0, a0, j0, 1.0) is None, name
    seg = integrate(fun, v0, step, 1e-3, 1e-9, 1e-9)
    v_ref, x_ref = _fine(fun, v0, step, n=200000)
    assert seg.y == pytest.approx(v_ref, rel=1e-7, abs=1e-6), name
    assert seg.quadrature == pytest.approx(x_ref, rel=1e-6, abs=1e-6), name


def test_equilibrium_newton():
    fun = _linear(3.0, 1.5)
    vs, a, j, _ = equilibrium(fun, 1.0, *fun(1.0)[:2])
    assert vs == 1.5 and a == 0.0 and j == -3.0
