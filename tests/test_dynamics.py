"""pig_model.dynamics without FMI: closed-form and hand-checked cases."""

import math

import pytest

from pig_model import load_map
from pig_model.dynamics import (
    PigDynamics,
    PigParameters,
    check_inputs,
    motion_accel,
    motion_cubic_bound,
    motion_curvature,
    motion_law,
    motion_rhs,
)
from pig_model.forces import GRAVITY
from pig_model.relaxation import CURVATURE_REACH
from pig_model.steady import steady_speed


def _pig(water, **kw):
    p = PigDynamics(water, PigParameters(**kw))
    return p


def test_launch_acceleration_is_net_force_over_mass(water):
    p = _pig(water)
    p.update_outputs(2.8, 0.3, 0.0)
    F, f, _, _ = water.evaluate(0.3, 2.8)
    assert p.acceleration == pytest.approx((F - f) / 1500.0, rel=1e-12)
    assert not p.stuck


def test_static_threshold_inclination(water):
    """At rest: held iff |F(d, U) - m g sin a| <= mu_s/mu_k f(d, U); solved for the threshold angle."""
    F, f, _, _ = water.evaluate(0.5, 2.8)
    fs = 0.6 / 0.5 * f
    m = 1500.0
    a_star = math.asin((F - fs) / (m * GRAVITY))
    for da, held in ((+1e-4, True), (-1e-4, False)):
        p = _pig(water, mass=m)
        p.advance(0.0, 1.0, 2.8, 0.5, a_star + da)
        assert p.stuck is held
        assert (p.position == 0.0) is held


def test_no_chatter_when_stopping(water):
    p = _pig(water)
    for k in range(20):
        p.advance(k, 1.0, 2.8, 0.3, 0.0)
    speeds = []
    for k in range(20, 80):
        p.advance(k * 0.5, 0.5, 0.3, 0.3, 0.0)  # flow drops: the PIG stops and stays
        speeds.append(p.speed)
    first_zero = speeds.index(0.0)
    assert all(v > 0 for v in speeds[:first_zero])
    assert all(v == 0.0 for v in speeds[first_zero:]) and p.stuck


def test_reverse_flow_runs_backwards_by_symmetry(water):
    p = _pig(water, initial_position=500.0)
    for k in range(60):
        p.advance(k, 1.0, -2.8, 0.3, 0.0)
    assert p.speed == pytest.approx(-steady_speed(water, 0.3, 2.8).speed, abs=1e-6)
    assert p.driving_force < 0 and p.friction_force > 0


def test_arrival_and_harmless_afterwards(water):
    p = _pig(water, pipe_length=100.0)
    for k in range(100):
        p.advance(float(k), 1.0, 2.8, 0.3, 0.0)
    v_ss = steady_speed(water, 0.3, 2.8).speed
    assert p.arrived and p.position == 100.0 and p.speed == 0.0
    # launch lag is ~ tens of ms: arrival within 0.1 s of L / v_ss
    assert p.arrival_time == pytest.approx(100.0 / v_ss, abs=0.1)
    state = p.get_state()
    p.advance(100.0, 1.0, 2.8, 0.3, 0.0)
    assert p.position == state["position"] and p.arrival_time == state["arrival_time"]


def test_uphill_stop_then_restart(water):
    p = _pig(water)
    for k in range(10):
        p.advance(k, 1.0, 2.8, 0.3, 0.0)
    steep = 0.5  # rad: m g sin = 7.05e3 N; at U = 0.6 m/s, F - f < m g sin, and at rest F - m g sin < f_s
    F, f, _, _ = water.evaluate(0.3, 0.6)
    assert abs(F - 1500 * GRAVITY * math.sin(steep)) < 0.6 / 0.5 * f
    for k in range(10, 40):
        p.advance(k, 1.0, 0.6, 0.3, steep)
    assert p.stuck and p.speed == 0.0
    for k in range(40, 70):
        p.advance(k, 1.0, 2.8, 0.3, steep)
    assert not p.stuck
    assert p.speed == pytest.approx(steady_speed(water, 0.3, 2.8, inclination=steep, mass=1500).speed,
                                    abs=1e-6)


@pytest.mark.parametrize(("kw", "match"), [
    ({"mass": 0.0}, r"pig_mass = 0.0 kg: must be finite and > 0"),
    ({"mass": float("nan")}, r"pig_mass = nan kg"),
    ({"static_friction_coefficient": 0.4}, r"static_friction_coefficient = 0.4: must be finite and >= 0.5$"),
    ({"initial_position": 2e5}, r"initial_position = 200000.0 m: must be below pipe_length"),
    ({"seal_contact_force": -1.0}, r"seal_contact_force = -1.0 N"),
])
def test_bad_parameters(kw, match):
    with pytest.raises(ValueError, match=match):
        PigParameters(**kw)


@pytest.mark.parametrize(("args", "match"), [
    ((float("nan"), 0.3, 0.0), r"fluid_velocity = nan m/s"),
    ((2.8, 0.0, 0.0), r"bypass_diameter = 0.0 m: must be finite and > 0"),
    ((2.8, 0.9868, 0.0), r"bypass_diameter = 0.9868 m: must be below the pipe diameter"),
    ((2.8, 0.3, float("inf")), r"inclination = inf rad"),
])
def test_bad_inputs(args, match):
    with pytest.raises(ValueError, match=match):
        check_inputs(*args, 0.9868)


def test_slopes_match_finite_differences():
    m = load_map("water")
    for d, w in ((0.3, 1.8), (0.2, 0.05), (0.5, -2.3)):
        _F, _f, _, dF, df, _ = m.evaluate_slopes(d, w)
        h = 1e-6
        Fp, fp, _, _ = m.evaluate(d, w + h)
        Fm, fm, _, _ = m.evaluate(d, w - h)
        assert dF == pytest.approx((Fp - Fm) / (2 * h), rel=1e-5)
        assert df == pytest.approx((fp - fm) / (2 * h), rel=1e-5)


# -- the named steps of advance -----------------------------------------------------

def _cruising(water, **kw):
    p = _pig(water, **kw)
    for k in range(30):
        p.advance(float(k), 1.0, 2.8, 0.3, 0.0)
    return p


def test_hold_moves_only_the_position(water):
    p = _cruising(water)
    x, v = p.position, p.speed
    assert p.hold(2.0, 2.8, 0.3, 0.0)
    assert p.speed == v and p.position == pytest.approx(x + 2.0 * v, rel=1e-15)
    assert not p.hold(1.0, 2.9, 0.3, 0.0)  # changed inputs: not held
    assert p.position == pytest.approx(x + 2.0 * v, rel=1e-15)


def test_relax_matches_the_adaptive_integration(water):
    """The exact relaxation and the integrator give the same state after a small flow change."""
    a, b = _cruising(water), _cruising(water)
    weight = 0.0
    assert a.relax(10.0, 2.82, 0.3, weight)
    b.integrate(30.0, 10.0, 2.82, 0.3, weight)
    assert a.speed == pytest.approx(b.speed, abs=1e-8)
    assert a.position == pytest.approx(b.position, abs=1e-6)


def test_relax_refuses_to_pass_the_receiver(water):
    p = _cruising(water, pipe_length=80.0)
    x = p.position
    assert not p.relax(20.0, 2.82, 0.3, 0.0)
    assert p.position == x
    p.advance(30.0, 20.0, 2.82, 0.3, 0.0)
    assert p.arrived and p.position == 80.0


def test_integrate_and_events_stop_then_arrive(water):
    """A PIG that stops (flow cut) and one that reaches the receiver, located by the events."""
    p = _cruising(water)
    p.integrate(30.0, 20.0, 0.2, 0.3, 0.0)
    assert p.speed == 0.0 and not p.arrived
    q = _cruising(water, pipe_length=100.0)
    q.integrate(30.0, 50.0, 2.8, 0.3, 0.0)
    assert q.arrived and q.position == 100.0 and q.speed == 0.0
    assert 30.0 < q.arrival_time < 80.0


def test_breakout_direction_is_the_stick_test(water):
    p = _pig(water)
    assert p.breakout_direction(1.19, 1.0) == 0.0  # within mu_s / mu_k = 1.2
    assert p.breakout_direction(1.21, 1.0) == 1.0
    assert p.breakout_direction(-1.21, 1.0) == -1.0


def test_motion_rhs_is_pure(water):
    """Evaluating the right-hand side far outside the map changes nothing on the PIG."""
    p = _pig(water)
    fun = p._rhs(0.3, 2.8, 0.0, 1.0)
    before = p.get_state()
    _, j, clamped, _ = fun(-50.0)  # w = 52.8 m/s, off the map
    assert clamped and p.get_state() == before
    assert j <= 0.0


# -- no hang: every adaptive loop is bounded (issue 9) ----------------------------------

def test_absurd_density_is_refused_not_looped():
    p = PigDynamics(load_map("water", density=1e40), PigParameters())
    p.update_outputs(2.8, 0.3, 0.0)
    with pytest.raises(RuntimeError, match=r"adaptive integration stalled"):
        p.advance(0.0, 1.0, 2.8, 0.3, 0.0)


def test_nan_restored_position_is_refused(water):
    p = _cruising(water)
    state = p.get_state()
    state["position"] = math.nan
    p.set_state(state)
    with pytest.raises(ValueError, match=r"state position = nan: not a finite number"):
        p.advance(30.0, 1.0, 2.8, 0.3, 0.0)


def test_state_round_trip_through_lists(water):
    p = _cruising(water)
    state = {k: list(v) if isinstance(v, tuple) else v for k, v in p.get_state().items()}
    q = _pig(water)
    q.set_state(state)
    p.advance(30.0, 1.0, 2.9, 0.3, 0.0)
    q.advance(30.0, 1.0, 2.9, 0.3, 0.0)
    assert q.get_state() == p.get_state()
    with pytest.raises(KeyError, match=r"state lacks 'position'"):
        q.set_state({})


def test_motion_accel_is_motion_rhs_on_its_piece(crude):
    """The quadrature's form of the equation of motion, across a whole kink-free piece (w from 0.01 to 5 m/s)."""
    for direction, weight in ((1.0, 0.0), (1.0, 2.1e4), (-1.0, -3e3)):
        fun = motion_rhs(crude, 0.3, 2.8, weight, direction, 4000.0)
        accel = motion_accel(crude, 0.3, 2.8, weight, direction, 4000.0, 1.0)
        for v in (2.79, 2.0, 0.5, -2.19):
            assert accel(v) == pytest.approx(fun(v)[0], rel=1e-12, abs=1e-12)


def test_motion_law_is_motion_rhs_on_its_piece(crude):
    """The look-up-free form of the whole right-hand side (Newton's and the outputs'), across a kink-free piece."""
    fmap = crude.copy(density=900.0)
    for direction, weight in ((1.0, 0.0), (1.0, 2.1e4), (-1.0, -3e3)):
        fun = motion_rhs(fmap, 0.3, 2.8, weight, direction, 4000.0)
        law = motion_law(fmap.slip_law(0.3, 1.0), fmap.face_area_at(0.3), 2.8, weight, direction, 4000.0)
        for v in (2.79, 2.0, 0.5, -2.19):
            (a, j, flag, forces), (a_l, j_l, flag_l, forces_l) = fun(v), law(v)
            assert (a_l, j_l, *forces_l) == pytest.approx((a, j, *forces), rel=1e-12, abs=1e-12)
            assert flag_l == flag


def test_motion_curvature_is_the_slope_of_motion_laws_slope_and_its_own(crude):
    """A'' and A''' of the power-law piece against central differences (w from -0.4 to 3 m/s, both directions)."""
    law = crude.slip_law(0.3, 1.0)
    face = crude.face_area_at(0.3)
    h = 1e-5
    for direction, w in ((1.0, 0.2), (1.0, 1.0), (-1.0, 3.0), (1.0, -0.4)):
        fun = motion_law(law, face, 2.8, 0.0, direction, 4000.0)
        v = 2.8 - w
        a2, a3 = motion_curvature(law, w, direction, 4000.0)
        assert a2 == pytest.approx((fun(v + h)[1] - fun(v - h)[1]) / (2.0 * h), rel=1e-6)
        a2_plus, a2_minus = motion_curvature(law, w - h, direction, 4000.0)[0], motion_curvature(law, w + h, direction,
                                                                                                 4000.0)[0]
        assert a3 == pytest.approx((a2_plus - a2_minus) / (2.0 * h), rel=1e-6)  # v + h is slip w - h


@pytest.mark.parametrize("name", ["water", "crude_oil"])
def test_motion_cubic_bound_bounds_the_third_derivative_over_the_reach(name):
    """``motion_cubic_bound`` is at least ``|A'''|`` (``motion_curvature``) at 401 slips across the reach
    (``CURVATURE_REACH`` of ``|w|`` either side), in both directions, also where drive and seal terms cancel."""
    fmap = load_map(name)
    for d in (0.1, 0.3, 0.55, 0.6493):
        for w in (2.5e-3, 0.05, 0.4, 1.5, -0.3):
            law = fmap.slip_law(d, w)
            bound = motion_cubic_bound(law, w, 4000.0)
            for k in range(401):
                x = w * (1.0 - CURVATURE_REACH + 2.0 * CURVATURE_REACH * k / 400)
                for direction in (1.0, -1.0):
                    assert abs(motion_curvature(law, x, direction, 4000.0)[1]) <= bound * (1.0 + 1e-12), (d, w, x)
