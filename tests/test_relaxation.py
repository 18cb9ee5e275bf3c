"""pig_model.relaxation: the closed form, the composite quadrature, and each refusal (then the integrator runs)."""

import math
import random

import pytest

from pig_model.relaxation import (
    CURVATURE_REACH,
    CURVATURE_SHARE,
    GRADE,
    NEWTON_SKIP,
    QUADRATURE_PIECE,
    SINGULAR_END,
    SPEED_FLOOR,
    Relaxation,
    bernoulli,
    equilibrium,
    next_node,
    relax,
)
from pig_model.solver import integrate, ros23_step

TOL = 1e-9
ROUNDING = 1e-12
"""Largest difference [m/s] or [m] put down to rounding (shifted speeds differ in their last bits)."""


def _fine(fun, v, t, n=20000):
    """Reference: ``n`` fixed ros23 steps and the trapezoidal distance."""
    h = t / n
    a, j, _, _ = fun(v)
    x = 0.0
    for _ in range(n):
        v_new, a, j, _, _ = ros23_step(fun, v, a, j, h)
        x += 0.5 * h * (v + v_new)
        v = v_new
    return v, x


def _linear(k, root):
    return lambda v: (-k * (v - root), -k, False, None)


def _quadratic(k, root, c):
    """``A = -k d (1 + c d)``, ``d = v - root``."""
    return lambda v: (-k * (v - root) * (1.0 + c * (v - root)), -k * (1.0 + 2.0 * c * (v - root)), False, None)


def _power(root, n=1.8, k=5.3e4, w=0.8):
    """A PIG-like ``A = k (w + root - v)^n / m - k w^n / m``: slip to the power n, root at ``v = root``."""
    def fun(v):
        slip = w + root - v
        return k * (slip**n - w**n) / 4000.0, -k * n * slip ** (n - 1) / 4000.0, False, None
    return fun


def _relax(fun, step, v0, **kw):
    return relax(fun, step, v0, fun(v0), 1.0, TOL, **kw)


def test_bernoulli_closed_form():
    """delta' = J delta + k delta^2 against its solution by fine integration; k = 0 is the exponential."""
    d, x = bernoulli(0.1, -20.0, -20.0, 0.05)
    assert d == pytest.approx(0.1 * math.exp(-1.0), rel=1e-15)
    assert x == pytest.approx(0.1 * math.expm1(-1.0) / -20.0, rel=1e-15)
    J, k, d0 = -20.0, -50.0, 0.1  # s0 = J + k d0 = -25
    fun = lambda v: (J * v + k * v * v, J + 2.0 * k * v, False, None)  # noqa: E731
    d_ref, x_ref = _fine(fun, d0, 0.07)
    d, x = bernoulli(d0, J + k * d0, J, 0.07)
    assert d == pytest.approx(d_ref, rel=1e-9)
    assert x == pytest.approx(x_ref, rel=1e-8)


@pytest.mark.parametrize(("step", "v0"), [(0.01, 2.001), (0.2, 1.999), (5.0, 2.0004)])
def test_small_jump_closed_form_matches_fine_integration(step, v0):
    fun = _power(2.0)
    v_end, dist, _, _ = _relax(fun, step, v0, singular=2.8)
    v_ref, x_ref = _fine(fun, v0, step)
    assert v_end == pytest.approx(v_ref, abs=TOL)
    assert dist == pytest.approx(x_ref, abs=1e-9)


def _kinked(root, w=0.85, n=1.8, k=5.3e4, cell=0.1):
    """Like :func:`_power` but ``slip^n`` linear between nodes every ``cell`` m/s: kinks as a map's cells."""
    def g(slip):
        i = math.floor(slip / cell)
        a, b = i * cell, (i + 1) * cell
        return a**n + (slip - a) * (b**n - a**n) / cell, (b**n - a**n) / cell

    def fun(v):
        val, slope = g(w + root - v)
        return k * (val - g(w)[0]) / 4000.0, -k * slope / 4000.0, False, None

    def breaks(lo, hi):
        return [w + root - cell * i for i in range(100) if lo < w + root - cell * i < hi]

    return fun, breaks


@pytest.mark.parametrize("v0", [1.5, 1.0, 2.9])
def test_large_jump_composite_quadrature_matches_fine_integration(v0):
    """Jumps of 0.5 to 1 m/s across kinks every 0.1 m/s over a 1 s step (h |J| ~ 20)."""
    fun, breaks = _kinked(2.5)
    v_end, dist, _, _ = relax(fun, 1.0, v0, fun(v0), 1.0, TOL, breaks=breaks)
    v_ref, x_ref = _fine(fun, v0, 1.0, n=200000)
    assert v_end == pytest.approx(v_ref, abs=TOL)
    assert dist == pytest.approx(x_ref, abs=1e-7)


@pytest.mark.parametrize(("v0", "step"), [(2.12, 1.0), (1.86, 1.0), (2.12, 0.3)])
def test_medium_jump_tail_piece_matches_fine_integration(v0, step):
    """Jumps of 0.12 to 0.14 m/s (too large for the closed form): the tail piece alone, ending inside it at 0.3 s."""
    fun = _power(2.0)
    v_end, dist, _, _ = _relax(fun, step, v0, singular=2.8)
    v_ref, x_ref = _fine(fun, v0, step, n=100000)
    assert v_end == pytest.approx(v_ref, abs=TOL)
    assert dist == pytest.approx(x_ref, abs=1e-9)


def _signed(root, n=1.75, k=5.3e4, w=0.65):
    """Like :func:`_power` with ``sign(slip) |slip|^n``: not analytic at zero slip, ``v = w + root``."""
    def fun(v):
        slip = w + root - v
        return (k * (math.copysign(abs(slip) ** n, slip) - w**n) / 4000.0,
                -k * n * abs(slip) ** (n - 1) / 4000.0, False, None)
    return fun


@pytest.mark.parametrize("v0", [3.2, 3.0, 2.7, 1.2])
def test_jump_across_zero_slip_graded_to_the_singular_point(v0):
    """A PIG faster than the fluid (slip down to -0.55 m/s) and one far slower, with the singular point given."""
    fun = _signed(2.0)
    v_end, dist, _, _ = relax(fun, 1.0, v0, fun(v0), 1.0, TOL, breaks=lambda lo, hi: [2.65] if lo < 2.65 < hi else [],
                              singular=2.65)
    v_ref, x_ref = _fine(fun, v0, 1.0, n=400000)
    assert v_end == pytest.approx(v_ref, abs=TOL)
    assert dist == pytest.approx(x_ref, abs=1e-8)


def _signed_table(root, shift=0.0):
    """A :class:`Relaxation` of :func:`_signed` in a frame moving at ``shift`` [m/s]."""
    fun = _signed(root - shift)
    vs, v_eval, ev = equilibrium(fun, root - shift, fun(root - shift))
    return Relaxation(fun, (vs, v_eval, ev), 1.0, [root + 0.65 - shift], root + 0.65 - shift)


def test_cached_pieces_give_every_start_what_a_fresh_build_gives():
    """Order independence of the cache: a start after others on the same equilibrium, bit for bit as on its own."""
    starts = [3.2, 1.2, 2.7, 3.05, 1.6, 2.9, 1.0]
    shared = _signed_table(2.0)
    for v0 in starts:
        assert shared.step(1.0, v0, TOL) == _signed_table(2.0).step(1.0, v0, TOL), v0


@pytest.mark.parametrize("v0", [3.2, 2.7, 1.2])
def test_one_instance_serves_every_fluid_velocity(v0):
    """Built in the fluid's frame (the motion at 0.5 m/s less), stepped at a shift of 0.5 m/s: the motion itself."""
    fun = _signed(2.0)
    direct = relax(fun, 1.0, v0, fun(v0), 1.0, TOL, breaks=lambda lo, hi: [2.65] if lo < 2.65 < hi else [],
                   singular=2.65)
    shifted = _signed_table(2.0, shift=0.5).step(1.0, v0, TOL, shift=0.5)
    for a, b, what in zip(direct[:2], shifted[:2], ("end speed", "distance"), strict=True):
        assert a == pytest.approx(b, abs=ROUNDING), what


@pytest.mark.parametrize(("v0", "evaluated"), [(2.0 + 3e-6, False), (2.0 - 2e-5, False), (2.0 - 1e-3, False),
                                               (2.0 + 2.5e-3, True)])
def test_a_jump_within_the_derivatives_bound_takes_the_closed_form_without_evaluating(v0, evaluated):
    """With A'' and A''' at v* given, a start within the bound of the cubic term costs no evaluation, and is right
    (the bound is max |A'''| |delta0|^3 / 12 <= CURVATURE_SHARE |J| tol: about 1.3e-3 m/s here)."""
    power = _power(2.0)
    calls = []
    fun = lambda v: calls.append(v) or power(v)  # noqa: E731
    n, k, w = 1.8, 5.3e4, 0.8
    a2 = k * n * (n - 1.0) * w ** (n - 2.0) / 4000.0  # A'' at v* = 2 (slip w)
    a3 = -k * n * (n - 1.0) * (n - 2.0) * w ** (n - 3.0) / 4000.0  # A''' (d/dv = -d/dw)
    a3 *= (1.0 - CURVATURE_REACH) ** (n - 3.0)  # its largest magnitude over the reach: at the smallest slip
    root = equilibrium(power, 2.0, power(2.0))
    v_end, dist, _, _ = Relaxation(fun, root, 1.0, [], 2.8, curvature=(a2, a3)).step(0.3, v0, TOL)
    assert bool(calls) == evaluated
    v_ref, x_ref = _fine(power, v0, 0.3)
    assert v_end == pytest.approx(v_ref, abs=CURVATURE_SHARE * TOL)
    assert dist == pytest.approx(x_ref, abs=1e-10)  # the reference's trapezoidal distance is good to ~1e-11 m


def _chain(a, end, z):
    """The pieces :func:`next_node` lays from ``a`` to ``end``."""
    pieces = []
    while a < end:
        b = next_node(a, end, z)
        assert b > a
        pieces.append((a, b))
        a = b
    return pieces


@pytest.mark.parametrize(("a", "end", "z"), [(-6.0, 0.3, 0.3), (-6.0, 0.3, 0.5), (-1.0, 1.0, -1.0),
                                             (-0.2, 3.0, -0.2), (-2.0, 2.0, None)])
def test_pieces_cover_the_segment_graded_towards_the_singular_point(a, end, z):
    pieces = _chain(a, end, z)
    assert pieces[0][0] == a and pieces[-1][1] == end
    for lo, hi in pieces:
        assert hi - lo <= QUADRATURE_PIECE + 1e-12
        if z is None or lo < z < hi:
            continue
        if z in (lo, hi) or min(abs(z - lo), abs(z - hi)) < SINGULAR_END:  # the one piece at the singular point
            assert hi - lo < SINGULAR_END / (1.0 - GRADE)
        else:
            assert hi - lo <= GRADE * max(abs(z - lo), abs(z - hi)) + 1e-12


def test_equilibrium_newton_from_a_guess():
    fun = _quadratic(3.0, 1.5, 0.2)
    vs, v_eval, ev = equilibrium(fun, 1.0, fun(1.0))
    assert vs == pytest.approx(1.5, abs=1e-12) and abs(vs - v_eval) <= NEWTON_SKIP
    assert ev == fun(v_eval)


def _with_bump(k, root, height, centre, width):
    """``-k (v - root)`` plus a narrow Gaussian bump: a second root the sampling can miss."""
    def fun(v):
        g = height * math.exp(-(((v - centre) / width) ** 2))
        return -k * (v - root) + g, -k - 2.0 * (v - centre) / width**2 * g, False, None
    return fun


CUBIC = lambda v: (-((v - 2.0) ** 3), -3.0 * (v - 2.0) ** 2, False, None)  # noqa: E731


@pytest.mark.parametrize(("name", "fun", "v0", "step"), [
    ("unstable: dA/dv > 0", lambda v: (0.1 * (v - 2.0), 0.1, False, None), 1.95, 10.0),
    ("Newton meets dA/dv >= 0", lambda v: (-math.sin(v), -math.cos(v), False, None), 1.4, 400.0),
    ("Newton does not converge (triple root)", CUBIC, 2.5, 200.0),
    ("equilibrium at rest (below SPEED_FLOOR)", _linear(50.0, 0.5 * SPEED_FLOOR), 2 * SPEED_FLOOR, 10.0),
    ("A(v0) points away from the Newton root", _with_bump(50.0, 2.0, 3.0, 2.05, 0.003), 2.05, 10.0),
    ("another root inside a large jump", _with_bump(20.0, 2.0, -20.0, 1.4, 0.15), 1.0, 10.0),
    ("the step ends inside a large jump's nonlinear part", _power(2.0), 1.0, 0.02),
])
def test_refusals_then_the_integrator_is_right(name, fun, v0, step):
    assert _relax(fun, step, v0) is None, name
    seg = integrate(fun, v0, step, 1e-3, 1e-10, 1e-10)
    v_ref, x_ref = _fine(fun, v0, step, n=200000)
    assert seg.y == pytest.approx(v_ref, rel=1e-7, abs=1e-6), name
    assert seg.quadrature == pytest.approx(x_ref, rel=1e-6, abs=1e-6), name


def _moved_table(calls, kinks=(1.0, 2.8)):
    """The :func:`_power` equilibrium at ``v* = 2`` with ``A''`` and ``A'''`` given, its evaluations recorded."""
    power = _power(2.0)
    n, k, w = 1.8, 5.3e4, 0.8
    a2 = k * n * (n - 1.0) * w ** (n - 2.0) / 4000.0
    a3 = -k * n * (n - 1.0) * (n - 2.0) * w ** (n - 3.0) / 4000.0
    a3 *= (1.0 - CURVATURE_REACH) ** (n - 3.0)  # its largest magnitude over the reach: at the smallest slip
    fun = lambda v: calls.append(v) or power(v)  # noqa: E731
    return Relaxation(fun, equilibrium(power, 2.0, power(2.0)), 1.0, list(kinks), 2.8, curvature=(a2, a3)), power


@pytest.mark.parametrize(("eps", "d0", "h"), [(1e-4, 0.0, 1.0), (-3e-3, 2e-5, 0.3), (2e-2, -4e-4, 0.05),
                                              (-2e-2, 1e-4, 3.0), (5e-3, 5e-4, 1e-3)])
def test_a_changed_weight_moves_the_equilibrium_without_evaluating(eps, d0, h):
    """``A - eps`` (a new weight) from the cached equilibrium's derivatives: the Riccati closed form about the
    moved root, no evaluation, within CURVATURE_SHARE of the tolerance of a fine integration of ``A - eps``."""
    calls = []
    table, power = _moved_table(calls)
    moved = lambda v: (power(v)[0] - eps, *power(v)[1:])  # noqa: E731
    for shift in (0.0, 0.7):
        v_end, dist, _, _ = table.moved(h, 2.0 + d0 + shift, TOL, shift, eps)
        v_ref, x_ref = _fine(moved, 2.0 + d0, h)
        assert v_end - shift == pytest.approx(v_ref, abs=CURVATURE_SHARE * TOL + ROUNDING)
        # the moved root carries the dropped term's speed error for the whole step; 1e-10 m: the trapezoid
        assert dist - shift * h == pytest.approx(x_ref, abs=CURVATURE_SHARE * TOL * h + 1e-10 + ROUNDING)
    assert not calls


@pytest.mark.parametrize(("eps", "d0", "kinks", "why"), [
    (0.5, 0.0, (1.0, 2.8), "the moved root's cubic term exceeds the bound"),
    (0.0, 3e-3, (1.0, 2.8), "the start's cubic term exceeds the bound"),
    (-4e-4, 0.0, (1.0, 2.0 + 1e-5), "the moved root (2e-5 m/s above) lies beyond the kink"),
    (1e-6, -2e-5, (2.0 - 1e-5, 2.8), "the start lies beyond the kink"),
    (-60.0, 0.0, (1.0, 2.8), "no root nearby: J^2 + 4 k eps < 0")])
def test_a_weight_change_beyond_the_derivatives_bound_is_refused(eps, d0, kinks, why):
    table, _ = _moved_table([], kinks)
    assert table.moved(1.0, 2.0 + d0, TOL, 0.0, eps) is None, why
    assert table.moved(1.0, 2.0, TOL, 0.0, 1e-6) is not None  # the same table takes a tiny change


SYNTHETIC_LAWS = [(2.0, 2.0), (2.0, 1.0), (1.0, 1.0), (1.749, 1.62), (3.0, 2.0), (4.0, 1.5), (5.0, 2.0), (2.5, 3.5)]
"""Drive and seal exponents ``(n_F, n_N)`` of synthetic power laws: quadratic drag, exponents where ``A'''`` is
small or zero (the cubic test then does not limit the reach), the bundled maps' (1.749, 1.62), and above 3."""


def _synthetic_table(rng, n_f, n_n):
    """A Relaxation as :meth:`pig_model.dynamics.PigDynamics._table_of` builds it (``None`` if Newton finds no
    stable root) for a random power law of these exponents (root at slip ``w0``, Newton started off it), the law
    and its weight [N]."""
    from pig_model.dynamics import motion_cubic_bound, motion_curvature, motion_law

    w0 = rng.uniform(0.05, 1.0)
    c_f = 10.0 ** rng.uniform(2.0, 5.0)
    c_n = c_f * rng.uniform(0.0, 0.9) * w0 ** (n_f - n_n)  # A' < 0 at the root
    law, weight = (c_f, n_f, c_n, n_n, 0.0), c_f * w0**n_f - c_n * w0**n_n
    fun = motion_law(law, 0.05, 0.0, weight, 1.0, 4000.0)
    v = -w0 * (1.0 - rng.choice((0.0, 1e-3, 1e-2)))
    root = equilibrium(fun, v, fun(v), 0.0)
    if root is None:  # A' not negative on Newton's way (a seal law steeper than the drive's): no table
        return None, law, weight
    vs, v_eval, ev = root
    curvature = (motion_curvature(law, -v_eval, 1.0, 4000.0)[0], motion_cubic_bound(law, -v_eval, 4000.0))
    table = Relaxation(fun, (vs, v_eval, ev), 1.0, [], 0.0, curvature=curvature, clear=(math.inf, -math.inf))
    return table, law, weight


@pytest.mark.parametrize(("n_f", "n_n"), SYNTHETIC_LAWS)
def test_moved_on_synthetic_power_laws_within_its_bound(n_f, n_n):
    """``Relaxation.moved`` on random power laws, weight changes, starts and steps, against a DOP853 integration
    (rtol 1e-13) of ``A - eps``: every accepted step within CURVATURE_SHARE of the tolerance in speed, and that
    for the whole step in distance. The first version expanded about ``v*`` with ``v_eval``'s derivatives and
    was 13 tolerances off on the (2, 1) law."""
    from scipy.integrate import solve_ivp

    from pig_model.dynamics import motion_law

    rng, accepted = random.Random(int(100 * n_f + 10 * n_n)), 0
    for _ in range(60):
        table, law, weight = _synthetic_table(rng, n_f, n_n)
        if table is None:
            continue
        eps = rng.choice((1.0, -1.0)) * 10.0 ** rng.uniform(-6.0, 0.0) * abs(table.jac) * abs(table.vs)
        tol, h, u = 1e-8 * (1.0 + abs(table.vs)), 10.0 ** rng.uniform(-2.0, 2.0), 3.0
        v0 = table.vs + rng.choice((0.0, rng.uniform(-1.0, 1.0) * 10.0 ** rng.uniform(-6.0, -1.0))) * table.vs + u
        done = table.moved(h, v0, tol, u, eps)
        if done is None:
            continue
        accepted += 1
        moved = motion_law(law, 0.05, 0.0, weight + 4000.0 * eps, 1.0, 4000.0)
        ref = solve_ivp(lambda t, y, f=moved: [f(y[0])[0], y[0]], (0.0, h), [v0 - u, 0.0], method="DOP853",
                        rtol=1e-13, atol=1e-15).y[:, -1]
        assert abs(done[0] - u - ref[0]) <= CURVATURE_SHARE * tol + ROUNDING, (n_f, n_n, eps, h)
        assert abs(done[1] - u * h - ref[1]) <= CURVATURE_SHARE * tol * h + 1e-9 * h, (n_f, n_n, eps, h)
    assert accepted >= 10  # of 60
