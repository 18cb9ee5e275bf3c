"""pig_model.dynamics without FMI: closed-form and hand-checked cases."""

import math

import pytest

from pig_model import load_map
from pig_model.dynamics import PigDynamics, PigParameters, check_inputs
from pig_model.forces import GRAVITY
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
    ({"static_friction_coefficient": 0.4}, r"static_friction_coefficient = 0.4 : must be finite and >= 0.5"),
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
