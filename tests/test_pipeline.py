"""pig_model.pipeline and .profile: closed-form hydraulics, schedules, profile files."""

import math

import pytest
from fluids.friction import friction_factor

from pig_model.forces import GRAVITY
from pig_model.pipeline import FlowSchedule, PipelineFlow, Pump, ScheduleError, load_schedule
from pig_model.profile import PipelineProfile, ProfileError, load_profile

RHO, MU, EPS = 850.0, 0.02, 4.5e-5


def _line(**kw):
    prof = load_profile("crude_trunkline")
    return PipelineFlow(prof, RHO, MU, EPS, 1.0e6, **kw)


def test_steady_pump_point_balances_darcy_weisbach():
    line = _line(pump=Pump(1000.0, 74.0, 3.0e5))
    q = line.steady_flow()
    D, L = 0.9868, 1.0e5
    A = math.pi * D * D / 4
    u = q / A
    f = friction_factor(RHO * u * D / MU, EPS / D)  # Darcy, Clamond
    dp_f = f * L / D * RHO * u * u / 2  # Darcy-Weisbach, independent of pig_model's grouping
    p_pump = 3.0e5 + RHO * GRAVITY * (1000.0 - 74.0 * q * q)
    assert p_pump == pytest.approx(1.0e6 + RHO * GRAVITY * (131 - 45) + dp_f, rel=1e-10)


def test_pump_transient_relaxes_to_the_steady_point_with_a_pig():
    line = _line(pump=Pump(1000.0, 74.0, 3.0e5))
    line.initialise()
    q0 = line.flow_rate
    for k in range(600):
        line.advance(float(k), 1.0, 5.0e5)  # a PIG adds 0.5 MPa of loss
    assert line.flow_rate < q0
    assert line.flow_rate == pytest.approx(line.steady_flow(5.0e5), rel=1e-7)


def test_step_independence_of_the_pump_transient():
    a = _line(pump=Pump(1000.0, 74.0, 3.0e5))
    b = _line(pump=Pump(1000.0, 74.0, 3.0e5))
    a.initialise()
    b.initialise()
    for k in range(200):
        a.advance(k * 0.5, 0.5, 5.0e5)
    for k in range(10):
        b.advance(k * 10.0, 10.0, 5.0e5)
    assert a.flow_rate == pytest.approx(b.flow_rate, rel=1e-8)


def test_schedule_inlet_pressure_includes_inertia():
    sched = FlowSchedule((0.0, 100.0), (1.0, 2.0))
    line = _line(schedule=sched)
    line.advance(0.0, 50.0, 0.0)
    q, dq = 1.5, 0.01
    expect = 1.0e6 + RHO * GRAVITY * (131 - 45) + line.friction_loss(q) + line.inertance * dq
    assert line.flow_rate == pytest.approx(q)
    assert line.inlet_pressure == pytest.approx(expect, rel=1e-12)
    assert line.inertance == pytest.approx(RHO * 1.0e5 / (math.pi * 0.9868**2 / 4), rel=1e-12)


def test_friction_loss_is_odd_and_laminar_at_low_flow():
    line = _line(pump=Pump(1000.0, 74.0))
    assert line.friction_loss(-1.0) == pytest.approx(-line.friction_loss(1.0))
    q = 1e-4  # Re ~ 6: Hagen-Poiseuille dp = 128 mu L Q / (pi D^4)
    assert line.friction_loss(q) == pytest.approx(128 * MU * 1.0e5 * q / (math.pi * 0.9868**4), rel=1e-9)
    assert line.friction_loss(0.0) == 0.0


def test_pump_too_weak():
    line = _line(pump=Pump(50.0, 74.0))
    with pytest.raises(ValueError, match=r"pump_head = 50.0 m cannot overcome"):
        line.steady_flow()


def test_profile_geometry():
    p = load_profile("hilly_stall")
    assert p.length == 20000.0
    assert p.inclination(6000.0) == pytest.approx(math.atan(0.15))
    assert p.inclination(1000.0) == 0.0
    assert p.bore(3000.0) == 0.9868
    assert p.elevation_at(6500.0) == pytest.approx(100 + 0.15 * 1500)


@pytest.mark.parametrize(("text", "match"), [
    ("distance [km],elevation [m]\n0,0\n1,0\n", r"column 'distance \[km\]' must be 'distance \[m\]'"),
    ("distance [m],height [m]\n0,0\n1,0\n", r"unknown column 'height \[m\]'"),
    ("distance [m]\n0\n1\n", r"missing column 'elevation \[m\]'"),
    ("distance [m],elevation [m]\n0,0\n0,1\n", r"row 2: distance \[m\] = 0.0 does not exceed"),
    ("distance [m],elevation [m]\n5,0\n10,1\n", r"distance \[m\] must start at 0"),
    ("distance [m],elevation [m]\n0,0\n10,abc\n", r"elevation \[m\] = 'abc' is not a number"),
    ("distance [m],elevation [m],inner_diameter [m]\n0,0,1\n10,0,-1\n", r"inner_diameter \[m\] = -1.0"),
])
def test_bad_profile_files(tmp_path, text, match):
    p = tmp_path / "p.csv"
    p.write_text(text)
    with pytest.raises(ProfileError, match=match):
        load_profile(p)


def test_unknown_profile():
    with pytest.raises(ProfileError, match=r"profile 'alps': not a bundled profile"):
        load_profile("alps")
    with pytest.raises(ProfileError, match=r"needs at least 2 rows"):
        PipelineProfile((0.0,), (0.0,), (1.0,))


def test_schedule_file_and_errors(tmp_path):
    p = tmp_path / "s.csv"
    p.write_text("time [s],flow_rate [m3/s]\n0,1\n10,3\n")
    s = load_schedule(p)
    assert s.at(5.0) == (2.0, 0.2) and s.at(20.0) == (3.0, 0.0)
    p.write_text("t,q\n0,1\n")
    with pytest.raises(ScheduleError, match=r"header must be 'time \[s\],flow_rate \[m3/s\]'"):
        load_schedule(p)
    with pytest.raises(ScheduleError, match=r"point 2: time \[s\] = 0.0 does not exceed"):
        FlowSchedule((0.0, 0.0), (1.0, 1.0))


def test_absurd_pig_load_is_refused_not_looped():
    line = _line(pump=Pump(1000.0, 74.0, 3.0e5))
    line.initialise()
    with pytest.raises(RuntimeError, match=r"adaptive integration stalled"):
        line.advance(0.0, 1.0, 1e200)


def test_nan_restored_flow_is_refused():
    line = _line(pump=Pump(1000.0, 74.0, 3.0e5))
    line.initialise()
    state = line.get_state()
    state["flow_rate"] = math.nan
    line.set_state(state)
    with pytest.raises(ValueError, match=r"state flow_rate = nan: not a finite number"):
        line.advance(0.0, 1.0, 5.0e5)


@pytest.mark.parametrize("q", [1e-4, 0.05, 1.9, -1.9, 4.0])
def test_friction_slope_is_the_derivative_of_the_loss(q):
    """The implicit Colebrook slope against a central difference of the loss (laminar and turbulent)."""
    line = _line(pump=Pump(1000.0, 74.0))
    loss, slope = line.friction_loss_and_slope(q)
    h = 1e-6 * max(abs(q), 1e-3)
    assert loss == line.friction_loss(q)
    assert slope == pytest.approx((line.friction_loss(q + h) - line.friction_loss(q - h)) / (2 * h), rel=1e-6)
