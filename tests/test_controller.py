"""The PI bypass controller: closed-form steps, limits and anti-windup."""

import math

import pytest

from pig_model.control import PIController

EXACT = 1e-12
"""Round-off bound [m] on a few additions of diameters of order 0.1 m."""


def _pi(**kw):
    args = {"set_point": 2.0, "kp": 0.02, "ki": 0.1, "d_min": 0.05, "d_max": 0.5, "d_initial": 0.3}
    return PIController(**(args | kw))


def test_unsaturated_steps_follow_the_closed_form():
    c = _pi()
    # e = 2 - 1.9 = 0.1 m/s held for three 1 s steps: I = ki e t, d = d0 - kp e - I
    for k in (1, 2, 3):
        d = c.update(1.9, 1.0)
        assert d == pytest.approx(0.3 - 0.02 * 0.1 - 0.1 * 0.1 * k, abs=EXACT)
        assert c.integral == pytest.approx(0.1 * 0.1 * k, abs=EXACT)


def test_output_is_clamped_to_the_valve_limits():
    c = _pi()
    assert c.update(10.0, 1.0) == 0.5  # far too fast: open fully
    c = _pi()
    assert c.update(-10.0, 1.0) == 0.05  # moving backwards: close as far as the valve goes


def test_integral_does_not_wind_up_while_saturated():
    """Saturate the valve at d_min for 1000 s, then reverse the error: recovery takes one step.

    Without anti-windup the integral would grow by ki e per second, 1000 x 0.1 x 1.0 = 100 m, and the
    valve would stay shut for about 1000 s after the error changes sign.
    """
    c = _pi()
    for _ in range(1000):
        d = c.update(1.0, 1.0)  # e = +1 m/s: wants d < d_min
    assert d == 0.05
    held = c.integral
    assert held <= 0.3 - 0.05 + EXACT  # frozen once the valve reached d_min: at most what reaching it took
    # the error changes sign: e = -1 m/s
    steps = 0
    while c.update(3.0, 1.0) <= 0.05 + EXACT:
        steps += 1
        assert steps < 10, "valve still saturated: the integral wound up"
    # closed form of the first step that leaves the limit: d = d0 - kp e - (I_held + ki e dt)
    assert steps <= math.ceil((held - (0.3 - 0.05 + 0.02)) / 0.1) + 1


def test_initial_diameter_outside_the_limits_is_refused():
    with pytest.raises(ValueError, match=r"d_initial = 0.6 m: must lie in \[d_min, d_max\] = \[0.05, 0.5\] m"):
        _pi(d_initial=0.6)


def test_the_start_opening_is_the_law_with_no_integral():
    """At rest (e = 2 m/s) the law opens d0 - kp e = 0.26 m from the start, not d_initial = 0.3 m until the first
    update; the integral starts at 0, so the first update over 1 s is the closed form of a step from t = 0."""
    c = _pi()
    assert c.output == 0.3  # before start: the bias
    assert c.start(0.0) == pytest.approx(0.3 - 0.02 * 2.0, abs=EXACT) and c.output == c.start(0.0)
    assert c.integral == 0.0
    assert c.update(0.0, 1.0) == pytest.approx(0.3 - 0.02 * 2.0 - 0.1 * 2.0 * 1.0, abs=EXACT)


def test_the_start_opening_is_clamped_to_the_valve_limits_without_winding_up():
    shut = _pi(kp=1.0)
    assert shut.start(0.0) == 0.05 and shut.integral == 0.0  # 0.3 - 1.0 x 2 m: shut
    wide = _pi()
    assert wide.start(20.0) == 0.5 and wide.integral == 0.0  # 0.3 + 0.02 x 18 m = 0.66 m: fully open
