"""PigTransit through fmpy: stick-slip, reversal, arrival, state save/restore, two instances."""

import math

import pytest
from fmu_runner import Slave

from pig_model import load_map
from pig_model.forces import GRAVITY
from pig_model.steady import steady_speed


@pytest.fixture
def slave(pig_fmu):
    made = []

    def make(**start):
        s = Slave(pig_fmu, **start)
        made.append(s)
        return s

    yield make
    for s in made:
        s.close()


def test_held_at_rest_within_static_friction(slave):
    """d = 0.6 m stalls at 2.8 m/s (steady analysis); the PIG stays put and is stuck."""
    s = slave(bypass_diameter=0.6)
    assert s.get("stuck") is True
    trace = s.run(20.0, 1.0, record=("position", "speed", "stuck", "friction_force", "driving_force"))
    for _, x, v, stuck, f, F in trace:
        assert x == 0.0 and v == 0.0 and stuck
        assert f == pytest.approx(abs(F))  # static reaction balances the drive


def test_breaks_out_when_static_friction_exceeded(slave):
    water = load_map("water")
    F, f, _, _ = water.evaluate(0.5, 2.8)
    a_star = math.asin((F - 0.6 / 0.5 * f) / (1500.0 * GRAVITY))  # hand-checked threshold angle
    held = slave(bypass_diameter=0.5, inclination=a_star + 1e-4)
    free = slave(bypass_diameter=0.5, inclination=a_star - 1e-4)
    held.run(5.0, 1.0)
    free.run(5.0, 1.0)
    assert held.get("stuck") and held.get("position") == 0.0
    assert not free.get("stuck") and free.get("position") > 0.0


def test_stops_uphill_without_chatter_and_restarts(slave):
    s = slave()
    s.run(10.0, 1.0)
    trace = s.run(40.0, 0.1, record=("speed", "stuck"), fluid_velocity=0.6, inclination=0.5)
    speeds = [v for _, v, _ in trace]
    k = speeds.index(0.0)
    assert all(v > 0 for v in speeds[:k]) and all(v == 0.0 for v in speeds[k:])
    assert all(st for _, v, st in trace[k:])
    s.run(70.0, 1.0, fluid_velocity=2.8)
    expect = steady_speed(load_map("water"), 0.3, 2.8, inclination=0.5, mass=1500.0).speed
    assert s.get("speed") == pytest.approx(expect, abs=1e-6)


def test_runs_backwards_when_flow_reverses(slave):
    s = slave(initial_position=1000.0)
    s.run(10.0, 1.0)
    s.run(60.0, 1.0, fluid_velocity=-2.8)
    v, F, f, a = s.get("speed", "driving_force", "friction_force", "acceleration")
    assert v == pytest.approx(-steady_speed(load_map("water"), 0.3, 2.8).speed, abs=1e-6)
    assert F < 0 < f  # drive backwards, friction magnitude opposing the (backward) motion
    assert a == pytest.approx((F + f) / 1500.0, abs=1e-6)


def test_arrival_stops_the_pig_and_later_steps_are_harmless(slave):
    s = slave(pipe_length=200.0)
    s.run(120.0, 1.0, record=("position",))
    x, v, arrived, t_arr = s.get("position", "speed", "arrived", "arrival_time")
    assert arrived and x == 200.0 and v == 0.0
    assert t_arr == pytest.approx(200.0 / steady_speed(load_map("water"), 0.3, 2.8).speed, abs=0.1)
    s.run(130.0, 1.0, fluid_velocity=4.0)
    assert s.get("position", "arrival_time") == [200.0, t_arr]
    assert s.all_reals_finite()


def test_state_restore_gives_identical_traces(slave):
    s = slave()
    s.run(5.0, 0.5)
    state = s.fmu.getFMUstate()
    a = s.run(15.0, 0.5, record=("position", "speed", "acceleration", "friction_force"), fluid_velocity=1.5)
    s.fmu.setFMUstate(state)
    s.time = 5.0
    b = s.run(15.0, 0.5, record=("position", "speed", "acceleration", "friction_force"), fluid_velocity=1.5)
    assert a == b
    blob = s.fmu.serializeFMUstate(state)
    s.fmu.setFMUstate(s.fmu.deSerializeFMUstate(blob))
    s.time = 5.0
    assert s.run(15.0, 0.5, record=("position", "speed", "acceleration", "friction_force"),
                 fluid_velocity=1.5) == a
    s.fmu.freeFMUstate(state)


def test_state_restore_across_stick_and_arrival(slave):
    s = slave(pipe_length=30.0)
    s.run(20.0, 1.0)
    assert s.get("arrived")
    state = s.fmu.getFMUstate()
    fresh = slave(pipe_length=30.0)
    fresh.run(3.0, 1.0)
    fresh.fmu.setFMUstate(state)
    assert fresh.get("arrived", "position") == [True, 30.0]


def test_two_instances_stay_independent(slave):
    a = slave(bypass_diameter=0.2, pig_mass=1000.0)
    b = slave(force_map="crude_oil", bypass_diameter=0.4, pig_mass=3000.0)
    ta, tb = [], []
    for _ in range(30):
        a.step(1.0)
        b.step(1.0)
        ta.append(a.get("position"))
        tb.append(b.get("position"))
    alone = slave(bypass_diameter=0.2, pig_mass=1000.0).run(30.0, 1.0, record=("position",))
    assert ta == [x for _, x in alone]
    assert a.get("speed") == pytest.approx(steady_speed(load_map("water"), 0.2, 2.8).speed, abs=1e-6)
    assert b.get("speed") == pytest.approx(steady_speed(load_map("crude_oil"), 0.4, 2.8).speed, abs=1e-6)


@pytest.mark.parametrize("d", [0.55, 0.6, 0.65])
@pytest.mark.parametrize("dt", [1.0, 10.0])
def test_stall_inside_the_map_is_not_out_of_map(pig_fmu, d, dt):
    """Issue 9: a PIG slowed to a stall by a wide bypass (inside the map) used to report out_of_map and keep it.

    The flag came from the integrator's rejected trial steps; only accepted states count now.
    """
    s = Slave(pig_fmu)
    try:
        s.run(20.0, 1.0)
        trace = s.run(20.0 + 10 * dt, dt, record=("speed", "stuck", "out_of_map"), bypass_diameter=d)
        assert trace[-1][1:] == (0.0, True, False)
        assert not any(row[3] for row in trace)
        assert not [m for st, m in s.messages if "left the force map" in m]
    finally:
        s.close()


def test_reverse_flow_holds_the_pig_at_the_launcher(pig_fmu):
    """Issue 9: reverse flow drove the PIG to -221 m behind the launcher; the launcher now holds it at 0 m."""
    s = Slave(pig_fmu)
    try:
        s.run(10.0, 1.0)
        assert s.get("position") > 20.0
        trace = s.run(130.0, 1.0, record=("position", "speed", "stuck"), fluid_velocity=-2.8)
        assert min(row[1] for row in trace) == 0.0
        assert trace[-1][1:] == (0.0, 0.0, True) and s.get("acceleration") == 0.0
        warnings = [m for st, m in s.messages if st == 1 and "launcher" in m]
        assert len(warnings) == 1 and "held there at position 0 m" in warnings[0]
        s.run(200.0, 1.0, fluid_velocity=2.8)  # forward flow again: it leaves the launcher
        assert s.get("position") > 100.0
    finally:
        s.close()
