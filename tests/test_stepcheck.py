"""The step-halving check: bundled scenarios at their own step pass it (so the CLI may skip it for them)."""

import math

import pytest

from pig_transit.config import BUNDLED_SCENARIOS, load_scenario
from pig_transit.master import run_scenario
from pig_transit.stepcheck import STEP_TOLERANCE, check_step, difference


@pytest.mark.parametrize("name", BUNDLED_SCENARIOS)
def test_bundled_scenarios_pass_at_their_own_step(name, fmu_dir):
    """The full transit at the scenario's step against the same at half the step: every figure within 1 %."""
    sc = load_scenario(name)
    found = check_step(sc, run_scenario(sc, fmu_dir=fmu_dir), fmu_dir)
    assert found["checked"] and found["largest_difference [1]"] <= STEP_TOLERANCE


def test_difference_names_the_worst_figure():
    base = {"stalls": [], "arrived": True, "arrival_time [s]": 1000.0, "distance [m]": 2000.0,
            "mean_speed [m/s]": 2.0, "min_speed [m/s]": 0.0, "max_speed [m/s]": 2.5,
            "max_pressure_drop [Pa]": 4e4, "max_inlet_pressure [Pa]": 5e6, "total_stall_time [s]": 0.0,
            "elapsed_time [s]": 1000.0, "fraction_in_speed_window [1]": 1.0}
    assert difference(base, dict(base)) == (0.0, "")
    diff, figure = difference(base | {"max_pressure_drop [Pa]": 4.2e4}, base)
    assert diff == pytest.approx(0.05) and figure.startswith("max_pressure_drop [Pa] (42000 against 40000)")
    assert difference(base | {"stalls": [{}]}, base)[0] == math.inf
    assert difference(base | {"min_speed [m/s]": 0.025}, base)[0] == pytest.approx(0.01)  # relative to max speed


def test_a_long_step_on_a_level_line_at_constant_flow_passes(fmu_dir):
    """Not a blanket limit: with nothing changing along the way, the PIG's exact relaxation makes 200 s steps fine."""
    sc = load_scenario("paper_water")
    found = check_step(sc, run_scenario(sc, step=200.0, fmu_dir=fmu_dir), fmu_dir)
    assert found["checked"] and found["largest_difference [1]"] <= STEP_TOLERANCE
