"""SpeedController.fmu: the PI law of pig_model.control behind FMI, with its description and refusals."""

import math

import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.validation import validate_fmu

from pig_model import parameters
from pig_model.control import PIController

ERROR, NAN = 3, float("nan")
EXACT = 1e-12
"""Round-off bound [m] on a few additions of diameters of order 0.1 m."""


def _run(fmu, steps=5, **start):
    r = simulate_fmu(str(fmu), start_values=start, stop_time=float(steps), output_interval=1.0,
                     output=["bypass_diameter"])
    return [float(v) for v in r["bypass_diameter"]]


def test_description_is_valid_with_units_and_limits(controller_fmu):
    assert validate_fmu(str(controller_fmu)) == []
    md = read_model_description(str(controller_fmu))
    v = {x.name: x for x in md.modelVariables}
    assert {n: (v[n].causality, v[n].unit) for n in ("speed", "target_speed", "bypass_diameter", "kp", "ki")} == {
        "speed": ("input", "m/s"), "target_speed": ("input", "m/s"), "bypass_diameter": ("output", "m"),
        "kp": ("parameter", "s"), "ki": ("parameter", "1")}
    assert float(v["d_min"].start) == parameters.VALVE_D_MIN and float(v["kp"].start) == parameters.CONTROLLER_KP


def test_steps_follow_the_closed_form_of_the_law(controller_fmu):
    """e = 2 - 1.9 m/s held: d_k = d0 - kp e - ki e k dt, the same as pig_model.control step by step, from
    k = 0: at initialisation the output is already the law's for the start speed (before: d0 until the first
    step, which a co-simulated PIG then held one step late)."""
    trace = _run(controller_fmu, speed=1.9, target_speed=2.0)
    law = PIController(2.0)
    expected = [law.start(1.9)] + [law.update(1.9, 1.0) for _ in range(5)]
    kp, ki, d0 = parameters.CONTROLLER_KP, parameters.CONTROLLER_KI, parameters.VALVE_D_INITIAL
    assert trace == pytest.approx(expected, abs=EXACT)
    assert trace[0] == pytest.approx(d0 - kp * 0.1, abs=EXACT)
    assert trace[3] == pytest.approx(d0 - kp * 0.1 - ki * 0.1 * 3, abs=EXACT)


def test_saturation_stops_at_the_valve_limits(controller_fmu):
    """8 m/s too fast: fully open from the first step; stalled (e = 2 m/s): one unsaturated step,
    d0 - kp e - ki e dt, then the integral is clamped where the valve reaches d_min."""
    kp, ki, d0 = parameters.CONTROLLER_KP, parameters.CONTROLLER_KI, parameters.VALVE_D_INITIAL
    assert _run(controller_fmu, speed=10.0)[1:] == [parameters.VALVE_D_MAX] * 5
    stalled = _run(controller_fmu, speed=0.0)[1:]
    assert stalled[0] == pytest.approx(d0 - kp * 2.0 - ki * 2.0, abs=EXACT)
    assert stalled[1:] == pytest.approx([parameters.VALVE_D_MIN] * 4, abs=EXACT)


@pytest.mark.parametrize(("start", "match"), [
    ({"d_min": 0.6}, "d_max = 0.5 m: must be finite and > 0.6"),
    ({"kp": -1.0}, "kp = -1.0 s: must be finite and >= 0"),
    ({"d_initial": 0.7}, "d_initial = 0.7 m: must lie in [d_min, d_max] = [0.05, 0.5] m"),
    ({"target_speed": NAN}, "target_speed = nan m/s: must be finite"),
])
def test_a_bad_parameter_is_refused_with_its_name(controller_fmu, start, match):
    """Logged as an error at initialisation; the host then sees no usable step (discard or error status)."""
    messages = []
    try:
        r = simulate_fmu(str(controller_fmu), start_values=start, stop_time=2.0, output_interval=1.0,
                         debug_logging=True, output=["bypass_diameter"],
                         logger=lambda c, inst, status, cat, msg: messages.append((status, msg.decode())))
        assert all(math.isfinite(v) for v in r["bypass_diameter"])
    except Exception:  # a host that stops at the refused initialisation
        pass
    assert any(st >= ERROR and match in m for st, m in messages), messages
