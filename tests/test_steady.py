"""Steady-state analysis: closed-form case, stall, inverse design, errors."""

import math

import numpy as np
import pytest

from pig_model.forcemap import ForceMap, MapMetadata, MapRangeError
from pig_model.steady import GRAVITY, bypass_for_speed, stall_diameter, steady_speed


@pytest.fixture
def quadratic():
    """A map with F = c w|w| and N1 = e w^2 exactly: steady slip is closed form."""
    d = np.array([0.1, 0.2, 0.4])
    w = np.linspace(-4, 4, 17)
    c = 1e3 / d[:, None] ** 4
    F = c * w * np.abs(w)
    N1 = 500.0 * w**2 * np.ones_like(c)
    meta = MapMetadata("test", 1000.0, 1.0, seal_force_exponent=1.0, friction_coefficient=0.5,
                       seal_contact_force=2e4)
    return ForceMap(d, w, F, N1, meta), c[:, 0]


def test_closed_form_quadratic(quadratic):
    fmap, c = quadratic
    for k, d in enumerate(fmap.d):
        # c w^2 = mu (e w^2 + N2)  =>  w = sqrt(mu N2 / (c - mu e))
        w_star = math.sqrt(0.5 * 2e4 / (c[k] - 0.5 * 500.0))
        if w_star >= 3.0:
            continue
        r = steady_speed(fmap, d, 3.0)
        assert r.speed == pytest.approx(3.0 - w_star, abs=1e-9)
        assert not r.stalled


def test_gravity_slows_uphill(water):
    flat = steady_speed(water, 0.3, 2.8).speed
    up = steady_speed(water, 0.3, 2.8, inclination=0.05, mass=1500.0).speed
    down = steady_speed(water, 0.3, 2.8, inclination=-0.05, mass=1500.0)
    assert up < flat < down.speed
    # at the steady point drive = friction + weight component
    F, f, _, _ = water.evaluate(0.3, 2.8 - up)
    assert F - f == pytest.approx(1500.0 * GRAVITY * math.sin(0.05), rel=1e-6)


def test_stall_flagged(water):
    d_stall = stall_diameter(water, 2.8)
    assert 0.5 < d_stall < 0.6
    r = steady_speed(water, d_stall + 0.01, 2.8)
    assert r.stalled and r.speed == 0.0 and r.driving_force < r.friction_force
    assert steady_speed(water, d_stall - 0.01, 2.8).speed > 0.0


@pytest.mark.parametrize("target", [0.5, 1.0, 2.0, 2.7])
def test_bypass_for_speed_inverts_steady_speed(water, target):
    d = bypass_for_speed(water, target, 2.8)
    assert steady_speed(water, d, 2.8).speed == pytest.approx(target, abs=1e-6)


def test_bypass_for_speed_unreachable(water):
    with pytest.raises(ValueError, match=r"target_speed = 3.0 m/s: reachable steady speeds at U = 2.8"):
        bypass_for_speed(water, 3.0, 2.8)


def test_bad_flow_velocity(water):
    with pytest.raises(ValueError, match=r"flow_velocity = -1.0 m/s: must be > 0"):
        steady_speed(water, 0.3, -1.0)
    with pytest.raises(MapRangeError, match=r"^flow_velocity = 9.0 m/s: must be > 0 and within the map's "
                                            r"slip-velocity range \(max 5.0 m/s\)$"):  # beyond the map
        steady_speed(water, 0.3, 9.0)


def test_diameter_outside_map(water):
    with pytest.raises(MapRangeError, match=r"bypass_diameter=0.9 m"):
        steady_speed(water, 0.9, 2.8)
