"""PigTransit numerics: independence of the communication step, settling to the steady speed."""

import pytest
from fmu_runner import Slave

from pig_model import load_map
from pig_model.steady import steady_speed


def _run(pig_fmu, dt, t_end=60.0, **start):
    s = Slave(pig_fmu, **start)
    try:
        trace = s.run(t_end, dt)
    finally:
        s.close()
    return {round(t, 6): (x, v) for t, x, v in trace}


def test_result_does_not_depend_on_communication_step(pig_fmu):
    """Issue 3: steady speed within 1e-3 m/s and position within 0.1 % for steps of 0.01 s and 5 s."""
    fine = _run(pig_fmu, 0.01)
    coarse = _run(pig_fmu, 5.0)
    for t, (x, v) in coarse.items():
        xf, vf = fine[t]
        assert v == pytest.approx(vf, abs=1e-3)
        assert x == pytest.approx(xf, rel=1e-3)
    # the launch transient (tens of ms) is resolved inside the first 5 s step
    assert coarse[5.0][1] == pytest.approx(fine[5.0][1], abs=1e-6)


@pytest.mark.parametrize("medium", ["water", "crude_oil"])
@pytest.mark.parametrize("d", [0.15, 0.3, 0.45])
def test_settles_to_steady_speed(pig_fmu, medium, d):
    s = Slave(pig_fmu, force_map=medium, bypass_diameter=d)
    try:
        s.run(30.0, 1.0)
        v = s.get("speed")
    finally:
        s.close()
    assert v == pytest.approx(steady_speed(load_map(medium), d, 2.8).speed, abs=1e-4)


def test_density_parameter_scales_the_map(pig_fmu):
    s = Slave(pig_fmu, force_map="water", fluid_density=850.0, bypass_diameter=0.4)
    try:
        s.run(30.0, 1.0)
        v = s.get("speed")
    finally:
        s.close()
    assert v == pytest.approx(steady_speed(load_map("crude_oil"), 0.4, 2.8).speed, abs=1e-4)
