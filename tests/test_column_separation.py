"""README's liquid_surge note: with 30 s ramps in place of the flow dip's 100 s ones the line's pressure at the
hill top goes below zero during the first ramp and the run is refused (column separation is not modelled)."""

import dataclasses

import pytest

from pig_transit.config import load_scenario
from pig_transit.master import SimulationError, run_scenario

RAMP = 30.0
"""The shortened ramps [s]."""


def test_liquid_surge_with_30_s_ramps_is_refused_when_the_hill_top_pressure_goes_below_zero(fmu_dir):
    """The scenario's ramps (2600 to 2700 s down, 3300 to 3400 s up) end 30 s after they start: the CompressibleLine
    discards the step at t = 2626.5 s, 26.5 s into the first ramp, the pressure at x = 8050 m below zero."""
    sc = load_scenario("liquid_surge")
    points = sc.pipeline.schedule
    assert [t for t, _ in points] == [0.0, 2600.0, 2700.0, 3300.0, 3400.0]
    short = tuple((t, v) if k in (0, 1, 3) else (points[k - 1][0] + RAMP, v) for k, (t, v) in enumerate(points))
    assert short == ((0.0, 2.8), (2600.0, 2.8), (2630.0, 0.7), (3300.0, 0.7), (3330.0, 2.8))
    ramped = dataclasses.replace(sc, pipeline=dataclasses.replace(sc.pipeline, schedule=short))
    expected = ("step at t = 2626.5 s discarded: pressure -930.979 Pa at x = 8050 m, t = 2626.5 s: the line "
                "would empty")
    with pytest.raises(SimulationError, match=expected.replace(".", r"\.")):
        run_scenario(ramped, stop_time=2700.0, fmu_dir=fmu_dir)
