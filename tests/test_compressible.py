"""The compressible line (pig_model.compressible) against closed forms, fluids and the rigid-column model."""

import gas_figures
import numpy as np
import pytest
from gas_figures import WATER, flat, gas_line, pressure_inlet, transit

from pig_model.barotropic import IdealGas, Liquid, korteweg_wave_speed
from pig_model.compressible import CompressibleLine, Inlet, Outlet
from pig_model.pipeline import Pump
from pig_model.profile import PipelineProfile, ProfileError
from pig_model.schedule import Schedule

JOUKOWSKY_TOL = 0.02
"""Bound on the relative error of the surge ``rho a dv`` and of the return time ``2L/a`` (the issue's 2 %)."""
GAS_DROP_TOL = 0.01
"""Bound on the relative difference of the steady pressure drop from fluids' isothermal equation."""
RIGID_TOL = 0.01
"""Bound on the relative difference of flow and inlet-pressure rise from the rigid-column model."""
MASS_TOL = 1e-6
"""Bound on (mass change - (inflow - outflow)) / initial mass over a transit."""
ARRIVAL_TOL = 0.01
"""Bound on the relative change of the PIG's arrival time with the grid or the communication step."""
BREAKOUT_TOL = 0.01
"""Bound on the relative error of the break-out time against the closed form."""

def test_joukowsky_surge_and_return_time():
    jk = gas_figures.joukowsky()
    assert jk.plateau == pytest.approx(jk.joukowsky, rel=JOUKOWSKY_TOL)
    assert jk.back == pytest.approx(jk.return_time, rel=JOUKOWSKY_TOL)


def test_steady_gas_pressure_drop_matches_fluids_isothermal_equation():
    gd = gas_figures.steady_gas_drop()
    assert gd.flow_spread < 1e-6  # steady: one mass flow along the line
    assert gd.drop == pytest.approx(gd.fluids_drop, rel=GAS_DROP_TOL)


def test_slow_liquid_transient_matches_rigid_column():
    rows = gas_figures.rigid_column()
    assert len(rows) == 4
    for q_out, q_rigid, rise, rise_rigid in rows:
        assert q_out == pytest.approx(q_rigid, rel=RIGID_TOL)
        assert rise == pytest.approx(rise_rigid, rel=RIGID_TOL)


def test_mass_balance_over_a_transit_with_the_pig():
    residual, m0, p_min = gas_figures.transit_mass_books()
    assert abs(residual) <= MASS_TOL * m0
    assert p_min > 0.0


def test_arrival_time_converges_with_the_grid():
    coarse, _ = transit(gas_line(50), 5e4, 2.0)
    fine, _ = transit(gas_line(100), 5e4, 2.0)
    assert fine == pytest.approx(coarse, rel=ARRIVAL_TOL)


def test_arrival_time_independent_of_step_up_to_the_limit_and_refused_above():
    line = gas_line(50)
    limit = gas_figures.step_limit(line)
    small, _ = transit(gas_line(50), 5e4, 0.25)
    large, _ = transit(gas_line(50), 5e4, limit)
    assert large == pytest.approx(small, rel=ARRIVAL_TOL)
    v = line.at_pig(0.0)["velocity"]
    with pytest.raises(ValueError, match=r"communication step = 30.0 s: above the limit"):
        line.advance(30.0, 0.0, 5e4, v)


def test_gas_pig_stuck_at_launch_breaks_out_at_the_closed_form_time():
    b = gas_figures.breakout_at_launch()
    assert b.time == pytest.approx(b.closed, rel=BREAKOUT_TOL)
    assert b.peak > 5 * b.gas_speed  # surges well above the gas speed that drove it


def test_korteweg_wave_speed_of_water_in_steel():
    # K 2.19 GPa, rho 998 kg/m3, D/e = 100, E 207 GPa, by hand:
    # a = sqrt(2.19e9/998 / (1 + 2.19e9*100/207e9)) = 1032.6 m/s
    assert float(korteweg_wave_speed(998.0, 2.19e9, 0.5, 0.005, 207e9)) == pytest.approx(1032.6, abs=0.1)


@pytest.mark.parametrize(("make", "match"), [
    (lambda: Liquid("w", 998.0, 1e-3, wave_speed=0.0), r"wave_speed = 0.0 m/s: must be finite and > 0"),
    (lambda: IdealGas("g", -1.0), r"gas_constant = -1.0 J/\(kg K\): must be finite and > 0"),
    (lambda: PipelineProfile((0.0, 100.0), (0.0, 0.0), (0.5, 0.0)),
     r"row 2: inner_diameter = 0.0 m: must be finite and > 0$"),
    (lambda: Schedule("inlet_pressure", "Pa", (0.0, 1.0), (1e5, float("nan"))),
     r"inlet_pressure schedule point 2: inlet_pressure = nan Pa: must be finite"),
    (lambda: Schedule("valve_opening", "1", (0.0, 1.0), (1.0, 1.5), 0.0, 1.0),
     r"valve_opening schedule point 2: valve_opening = 1.5 1: must be finite and >= 0.0 and <= 1.0"),
    (lambda: Liquid("w", 998.0, 1e-3, bulk_modulus=2e9, youngs_modulus=2e11).wave_speed_squared(
        np.array([0.5]), np.array([0.0])), r"wall_thickness = 0.0 m: must be finite and > 0"),
    (lambda: CompressibleLine(flat(1000.0, 0.3), WATER, pressure_inlet(2e5), Outlet("pressure", 1e5), cells=3),
     r"^cells = 3: must be an integer >= 4$"),
    (lambda: CompressibleLine(flat(1000.0, 0.3), WATER, pressure_inlet(2e5), Outlet("pressure", 1e5), cells=10.5),
     r"^cells = 10.5: must be an integer >= 4$"),
])
def test_bad_input_refused_naming_the_value(make, match):
    with pytest.raises((ValueError, ProfileError), match=match):
        make()


def test_failed_step_keeps_the_state():
    line = CompressibleLine(flat(1000.0, 0.3), WATER, pressure_inlet(2e5),
                            Outlet("pressure", 1e5), cells=20)
    line.initialise_steady()
    before = line.get_state()
    with pytest.raises(ValueError, match="pig_pressure_drop = nan Pa: must be finite"):
        line.advance(1.0, 500.0, float("nan"), 0.0)
    with pytest.raises(ValueError, match="the line would empty"):
        line.advance(1.0, 500.0, 5e6, 0.0)
    after = line.get_state()
    assert np.array_equal(before["m"], after["m"]) and np.array_equal(before["G"], after["G"])


def test_a_run_repeats_bit_for_bit_after_a_refused_step_and_beside_another_line():
    """The sub-steps update the state in place through work arrays: a refused step (stopped part-way, its
    sub-steps' updates undone) and another line of as many cells stepped in between leave nothing behind."""
    alone, twin = gas_line(40), gas_line(40)
    other = CompressibleLine(flat(1000.0, 0.3), WATER, pressure_inlet(2e5), Outlet("pressure", 1e5), cells=40)
    other.initialise_steady()
    with pytest.raises(ValueError, match="the line would empty"):
        twin.advance(5.0, 2000.0, 5e7, 0.0)
    x = 0.0
    for _ in range(30):
        v = alone.at_pig(x)["velocity"]
        alone.advance(2.0, x, 5e4, v)
        other.advance(0.5, 500.0, 1e4, 0.0)
        twin.advance(2.0, x, 5e4, v)
        x += 2.0 * v
    ours, theirs = alone.get_state(), twin.get_state()
    assert all(np.array_equal(ours[k], theirs[k]) for k in ("m", "G", "fr")) and x > alone.dx
    assert (ours["mass_in"], ours["mass_out"], ours["time"]) == (theirs["mass_in"], theirs["mass_out"], 60.0)


def test_a_steady_start_that_would_empty_the_line_is_refused():
    """Issue 9: a PIG drop within bounds but beyond the line's pressure gave a start with NaN and -inf outputs."""
    line = CompressibleLine(flat(1000.0, 0.3), WATER, pressure_inlet(2e5), Outlet("pressure", 1e5), cells=20)
    with pytest.raises(ValueError, match=r"^initial_state = 'steady': pressure -[0-9.e+]+ Pa at x = 425 m, t = 0 s: "
                                         r"the line would empty"):  # upstream of the PIG's ramp, 450 to 550 m
        line.initialise_steady(500.0, -1e8)


def test_a_fine_grid_bounds_a_step_by_its_work_not_its_sub_steps():
    """On 100 000 cells a sub-step costs about 50 times one of 20 cells: a 10 s step (about 17 000 sub-steps on
    1 m cells, minutes of work) is refused at once, naming the step that fits; a step within it runs."""
    import time

    line = CompressibleLine(flat(100_000.0, 0.3), WATER, pressure_inlet(2e5), Outlet("pressure", 2e5),
                            cells=100_000)
    line.initialise_rest(2e5)
    t0 = time.perf_counter()
    with pytest.raises(ValueError, match=r"more than the 490 one step of 100000 cells may take") as err:
        line.advance(10.0, 500.0, 0.0, 0.0)
    assert time.perf_counter() - t0 < 1.0  # refused before stepping [s]
    fits = float(str(err.value).split("use a step of at most ")[1].split(" s")[0])
    line.advance(fits / 10, 500.0, 0.0, 0.0)
    assert line.time == fits / 10


def test_a_non_finite_state_is_refused_not_published():
    """A gas constant within the FMU's bounds but so small that the cells' mass overflows: the rest start is
    refused naming the non-finite pressure, instead of an instance whose outputs are NaN and inf."""
    gas = IdealGas("tiny", 1e-300, 1.0)
    line = CompressibleLine(flat(100_000.0, 1.0), gas, pressure_inlet(5e6), Outlet("pressure", 5e6), cells=20)
    with pytest.raises(ValueError, match=r"^initial_state = 'rest': pressure (inf|nan) Pa at x = 2500 m, t = 0 s: "
                                         r"not finite \(the parameters or inputs lie beyond what the line model can "
                                         r"hold\)$"):
        line.initialise_rest(5e6)


def test_a_steady_start_behind_a_closed_valve_is_refused_with_the_fix():
    """A valve closed at t = 0 (a schedule from 0): no steady flow passes it, so the steady start is refused
    naming the reason and the start to use, instead of a division by zero."""
    closed = Outlet("valve", 1e5, 0.05, Schedule("valve_opening", "1", (0.0, 10.0), (0.0, 1.0), 0.0, 1.0))
    line = CompressibleLine(flat(1000.0, 0.3), WATER, pressure_inlet(2e5), closed, cells=20)
    with pytest.raises(ValueError, match=r"^initial_state = 'steady': the outlet valve is closed at t = 0, so no flow "
                                         r"passes; start at rest \(initial_state = 'rest'\)$"):
        line.initialise_steady()


@pytest.mark.parametrize("step", [1e7, 1e300])
def test_a_huge_step_is_refused_at_once_not_run(step):
    """A host's absurd communication step must not hang the line in millions of Courant sub-steps."""
    import time

    line = CompressibleLine(flat(1000.0, 0.3), WATER, pressure_inlet(2e5), Outlet("pressure", 1e5), cells=20)
    line.initialise_steady()
    before = line.get_state()
    t0 = time.perf_counter()
    with pytest.raises(ValueError, match=r"sub-steps under the Courant limit, more than the 24752 one step of 20 cells "
                                         r"may take \(MAX_SUBSTEP_WORK\); use a step of at most"):
        line.advance(step, 500.0, 0.0, 0.0)
    assert time.perf_counter() - t0 < 1.0  # refused before stepping [s]
    assert np.array_equal(before["m"], line.get_state()["m"])


COUPLING_TOL = 0.01
"""Bound on the PIG's speed variation and on the mean mismatch of the line's jump against the PIG's pressure drop."""


def test_moving_bypass_pig_coupled_in_gas_runs_steady_and_consistent():
    """PigDynamics with an orifice map in a natural-gas line, Jacobi-coupled at 0.5 s steps."""
    speeds, mismatch = gas_figures.moving_bypass_pig_in_gas()
    assert np.std(speeds) < COUPLING_TOL * np.mean(speeds) and np.mean(speeds) > 1.0
    assert abs(np.mean(mismatch)) < COUPLING_TOL


STEADY_TOL = 1e-9
"""Bound on the relative drift of the mass flow and pressures of the steady start over 20 s of stepping."""


@pytest.mark.parametrize("inlet", ["pump", "pressure", "flow"])
def test_steady_start_is_a_fixed_point_of_the_stepping(inlet):
    """Two sections (0.5 m, 0.4 m bore, walls 8 and 6 mm), a ridge, Korteweg's wave speed, a valve outlet."""
    profile = PipelineProfile((0.0, 2000.0, 2000.001, 5000.0), (0.0, 40.0, 40.0, 5.0), (0.5, 0.5, 0.4, 0.4))
    oil = Liquid("oil", 850.0, 0.01, bulk_modulus=1.5e9, youngs_modulus=2.07e11)
    boundary = {"pump": Inlet("pump", pump=Pump(300.0, 2000.0, 2e5)), "pressure": pressure_inlet(25e5),
                "flow": Inlet("flow", Schedule.constant("inlet_flow", "m3/s", 0.3))}[inlet]
    line = CompressibleLine(profile, oil, boundary, Outlet("valve", 2e5, valve_area=0.05), cells=60,
                            wall_thickness=(0.008, 0.008, 0.006, 0.006))
    line.initialise_steady(1000.0, 1e5)
    g0, p0 = line.G.copy(), line.pressure()
    for _ in range(20):
        line.advance(1.0, 1000.0, 1e5, 0.0)
    assert np.max(np.abs(line.G - g0)) < STEADY_TOL * g0.mean() and g0.mean() > 0.0
    assert np.max(np.abs(line.pressure() - p0)) < STEADY_TOL * p0.max()
    assert line.a2.min() < line.a2.max()  # the thinner wall of the smaller bore: a different wave speed
