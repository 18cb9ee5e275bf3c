"""What a trace row holds: each FMU's outputs at its time and the inputs it held over the step ending there.
Under Jacobi coupling the line held the PIG's drop of the row before, so the line's columns answer that drop."""

import numpy as np
import pytest

from pig_model.geometry import circle_area
from pig_model.mapio import load_map
from pig_model.profile import load_profile
from pig_transit.config import load_scenario
from pig_transit.master import run_scenario

ROUNDING = 1e-6
"""Absolute tolerance [Pa] of a pressure difference of the derived columns (pressures of order 1e7 Pa)."""
AT_REST = 1e-12
"""Relative tolerance [1] of the PIG's drop at rest against its map's at the slip ``w = U`` (the same evaluation)."""
DECELERATION = 1e-3
"""Relative tolerance [1] of the column's flow change over a launch sub-step against ``-dp dt / I``: the pump
curve and the wall friction move with the flow by 3e-5 of it over the first sub-steps."""


@pytest.fixture(scope="module")
def crude_run(fmu_dir):
    """crude_trunkline (a rigid line of one bore) and its trace over its first 5 s."""
    scenario = load_scenario("crude_trunkline")
    return scenario, run_scenario(scenario, stop_time=5.0, fmu_dir=fmu_dir).trace


def _drop_at_rest(scenario, trace) -> float:
    """The map's pressure drop [Pa] across a PIG at rest (slip ``w = U``) at row 0's bypass and flow velocity, in
    the scenario's fluid (the density at the PIG at row 0; the bore the map's)."""
    fmap = load_map(scenario.pig.map, density=scenario.pipeline.density)
    return fmap.evaluate(float(trace["bypass_diameter"][0]), float(trace["fluid_velocity"][0]))[2]


@pytest.fixture(scope="module")
def crude(crude_run):
    return crude_run[1]


def test_on_a_rigid_line_a_rows_pressure_difference_is_the_previous_rows_drop(crude_run):
    """Row 0: the PIG's drop at rest in the full flow (its map's at ``w = U``), equal pressures either side (the
    line starts without the PIG's drop); every later row: upstream less downstream is the row before's
    ``pressure_drop`` (the columns' documented meaning; row 1, a launch sub-step later, has row 0's drop)."""
    scenario, crude = crude_run
    up, down, drop = crude["pressure_upstream"], crude["pressure_downstream"], crude["pressure_drop"]
    diff = up - down
    assert drop[0] == pytest.approx(_drop_at_rest(scenario, crude), rel=AT_REST) and diff[0] == 0.0
    assert np.allclose(diff[1:], drop[:-1], rtol=0.0, atol=ROUNDING)
    assert diff[1] == pytest.approx(drop[0], abs=ROUNDING) and crude["time"][1] == pytest.approx(0.001)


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


START_SHARE = 0.05
"""Largest share [1] of the PIG's drop at rest that the cells either side of it differ by at a compressible line's
start (the line's own friction over the cells, without the PIG's drop)."""


def test_on_a_compressible_line_the_pressures_either_side_take_the_drop_up_through_the_line(fmu_dir):
    """liquid_surge's row 0: the cells either side of the PIG differ by the line's own start (no PIG drop), under
    5 % of the PIG's drop at rest (its map's at ``w = U``); later rows are the line's pressures, not any row's
    drop."""
    scenario = load_scenario("liquid_surge")
    tr = run_scenario(scenario, stop_time=0.25, fmu_dir=fmu_dir).trace
    diff = tr["pressure_upstream"] - tr["pressure_downstream"]
    drop = tr["pressure_drop"]
    assert drop[0] == pytest.approx(_drop_at_rest(scenario, tr), rel=AT_REST)
    assert 0.0 < diff[0] < START_SHARE * drop[0]
    assert not np.allclose(diff[1:], drop[:-1], rtol=0.1)
