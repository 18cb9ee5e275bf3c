"""What a trace row holds: each FMU's outputs at its time and the inputs it held over the step ending there.
Under Jacobi coupling the line held the PIG's drop of the row before, so the line's columns answer that drop."""

import numpy as np
import pytest

from pig_model.geometry import circle_area
from pig_model.profile import load_profile
from pig_transit.config import load_scenario
from pig_transit.master import run_scenario

ROUNDING = 1e-6
"""Absolute tolerance [Pa] of a pressure difference of the derived columns (pressures of order 1e7 Pa)."""
DECELERATION = 1e-3
"""Relative tolerance [1] of the column's flow change over a launch sub-step against ``-dp dt / I``: the pump
curve and the wall friction move with the flow by 3e-5 of it over the first sub-steps."""


@pytest.fixture(scope="module")
def crude_run(fmu_dir):
    """crude_trunkline (a rigid line of one bore) and its trace over its first 5 s."""
    scenario = load_scenario("crude_trunkline")
    return scenario, run_scenario(scenario, stop_time=5.0, fmu_dir=fmu_dir).trace


@pytest.fixture(scope="module")
def crude(crude_run):
    return crude_run[1]


def test_on_a_rigid_line_a_rows_pressure_difference_is_the_previous_rows_drop(crude):
    """Row 0: the PIG's 791.5 kPa at rest in the full flow, equal pressures either side (the line starts without
    the PIG's drop); every later row: upstream less downstream is the row before's ``pressure_drop``."""
    up, down, drop = crude["pressure_upstream"], crude["pressure_downstream"], crude["pressure_drop"]
    diff = up - down
    assert f"{drop[0] / 1e3:.1f}" == "791.5" and diff[0] == 0.0
    assert np.allclose(diff[1:], drop[:-1], rtol=0.0, atol=ROUNDING)
    assert f"{diff[1] / 1e3:.1f}" == "791.5" and crude["time"][1] == pytest.approx(0.001)


def test_the_lines_own_flow_rate_answers_the_previous_rows_drop(crude_run):
    """Not the derivation's choice: the line FMU's flow rate lags too. At launch the column was balanced without
    the PIG; over each of the first sub-steps it decelerates as ``I dQ/dt = -dp`` (``I = rho L / A``, one bore)
    under the drop it held, row ``k - 1``'s: within 1e-3, where row ``k``'s own drop (7 % smaller) is not."""
    scenario, tr = crude_run
    profile = load_profile(scenario.pipeline.profile)
    inertance = scenario.pipeline.density * profile.length / circle_area(profile.inner_diameter[0])  # [kg/m4]
    q, drop, dt = tr["flow_rate"], tr["pressure_drop"], np.diff(tr["time"])
    for k in (1, 2, 3):
        change = q[k] - q[k - 1]
        assert change == pytest.approx(-drop[k - 1] * dt[k - 1] / inertance, rel=DECELERATION)
        assert change != pytest.approx(-drop[k] * dt[k - 1] / inertance, rel=0.05)


def test_on_a_compressible_line_the_pressures_either_side_take_the_drop_up_through_the_line(fmu_dir):
    """liquid_surge's row 0: 12.0 kPa between the cells either side of the PIG (the line's own start, no PIG
    drop) against the PIG's 569.5 kPa; they are the line's pressures, not any row's drop."""
    tr = run_scenario(load_scenario("liquid_surge"), stop_time=0.25, fmu_dir=fmu_dir).trace
    diff = tr["pressure_upstream"] - tr["pressure_downstream"]
    assert (f"{diff[0] / 1e3:.1f}", f"{tr['pressure_drop'][0] / 1e3:.1f}") == ("12.0", "569.5")
    assert not np.allclose(diff[1:], tr["pressure_drop"][:-1], rtol=0.1)
