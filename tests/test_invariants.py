"""Physical invariants of the bundled maps and the steady analysis."""

import numpy as np
import pytest

from pig_model.calibrate import fit_laws
from pig_model.forces import FRICTION_COEFFICIENT, SEAL_CONTACT_FORCE
from pig_model.media import CRUDE_OIL, WATER
from pig_model.steady import steady_speed

D = np.linspace(0.05, 0.65, 121)
W = np.linspace(-5.0, 5.0, 201)
DD, WW = np.meshgrid(D, W, indexing="ij")


@pytest.fixture(params=["water", "crude"])
def fmap(request, water, crude):
    return water if request.param == "water" else crude


PUBLISHED_FRICTION_FLOOR = 2.4e4
"""``mu N2`` [N]: "f never falls below mu * N2 = 2.4e4 N, reached when the PIG moves with the fluid"
(doi 10.1177/0020294020947123, "Friction"), as printed, not from the code's constants."""
LAW_ROUND_OFF = 1e-9
"""Relative difference [1] allowed between the map near ``w = 0`` and the closed-form power law."""
SMALL_SLIPS = np.array([1e-6, 1e-4, 1e-2, 0.05, 0.1])
"""Slip velocities [m/s] inside the bundled map's cell next to ``w = 0`` (0 to 0.1 m/s)."""


@pytest.mark.parametrize("d", [0.05, 0.3, 0.47, 0.65])
def test_drive_vanishes_at_zero_slip_as_the_calibrated_power_law(fmap, d):
    """No flow through the bypass, no drive (doi 10.1177/0020294020947123, "Driving force"): towards
    ``w = 0`` the drive and pressure drop follow ``|w|^n`` of the calibrated law continuously to zero, from
    both sides, on the scalar and the vector path."""
    n = fit_laws().exponent
    ref = fmap.evaluate(d, 0.1)
    for sign in (1.0, -1.0):
        F, _, dp, _ = fmap.forces(d, sign * SMALL_SLIPS)
        expect = sign * (SMALL_SLIPS / 0.1) ** n
        np.testing.assert_allclose(F / ref[0], expect, rtol=LAW_ROUND_OFF)
        np.testing.assert_allclose(dp / ref[2], expect, rtol=LAW_ROUND_OFF)
        scalar = [fmap.evaluate(d, sign * w)[0] / ref[0] for w in SMALL_SLIPS]
        np.testing.assert_allclose(scalar, expect, rtol=LAW_ROUND_OFF)
    assert fmap.evaluate(d, 0.0)[0] == 0.0 and fmap.evaluate(d, 1e-300)[0] < 1e-200


def test_antisymmetric_drive_symmetric_friction(fmap):
    F, f, _, _ = fmap.forces(DD, WW)
    Fn, fn, _, _ = fmap.forces(DD, -WW)
    np.testing.assert_allclose(Fn, -F, rtol=1e-12)
    np.testing.assert_allclose(fn, f, rtol=1e-12)


def test_drive_rises_with_slip_and_falls_with_diameter(fmap):
    F, _, _, _ = fmap.forces(DD, WW)
    assert np.all(np.diff(F, axis=1) > 0)
    pos = W > 0
    assert np.all(np.diff(F[:, pos], axis=0) < 0)


def test_friction_falls_to_the_published_floor_as_the_slip_vanishes(fmap):
    """``f`` never falls below the published 2.4e4 N and reaches it at ``w = 0``; above it, ``f - mu N2 =
    mu N1`` with ``N1 ~ |dp|^p ~ |w|^(n p)`` (the calibrated laws) all the way down to ``w = 0``."""
    _, f, _, _ = fmap.forces(DD, WW)
    assert f.min() == pytest.approx(PUBLISHED_FRICTION_FLOOR, rel=1e-12)
    assert np.all(f[WW != 0] > PUBLISHED_FRICTION_FLOOR)
    laws = fit_laws()
    for d in (0.05, 0.3, 0.65):
        w = SMALL_SLIPS[1:]  # at 1e-6 m/s, mu N1 is 1e-8 of the floor: the subtraction loses it to round-off
        excess = fmap.forces(d, w)[1] - PUBLISHED_FRICTION_FLOOR
        np.testing.assert_allclose(excess / excess[-1], (w / 0.1) ** (laws.exponent * laws.pressure_exponent),
                                   rtol=1e-6)
        assert fmap.evaluate(d, 0.0)[1] == PUBLISHED_FRICTION_FLOOR


def test_friction_changes_less_than_drive(water):
    """Digest: "When the pressure difference changes, F_drive changes more than f"."""
    F, f, _, _ = water.forces(0.3, np.array([0.8, 1.8]))
    assert F[1] / F[0] > f[1] / f[0] > 1


@pytest.mark.parametrize("medium", [WATER, CRUDE_OIL])
def test_map_within_one_percent_of_law_between_nodes(water, crude, medium):
    fmap = water if medium is WATER else crude
    laws = fit_laws()
    drive, fric = laws.drive(medium.density), laws.friction()
    dm = (fmap.d[:-1] + fmap.d[1:]) / 2
    wm = (fmap.w[:-1] + fmap.w[1:]) / 2
    for dq, wq in [np.meshgrid(dm, wm, indexing="ij"), np.meshgrid(dm, fmap.w[fmap.w != 0],
                                                                    indexing="ij")]:
        F, f, dp, _ = fmap.forces(dq, wq)
        np.testing.assert_allclose(F, drive.driving_force(dq, wq), rtol=0.01)
        np.testing.assert_allclose(dp, drive.pressure_drop(dq, wq), rtol=0.01)
        np.testing.assert_allclose(f, fric.friction_force(drive.pressure_drop(dq, wq)), rtol=0.01)


def test_scalar_path_equals_vector_path(water):
    rng = np.random.default_rng(1)
    d = rng.uniform(0.05, 0.65, 300)
    w = rng.uniform(-5, 5, 300)
    F, f, dp, _ = water.forces(d, w)
    for k in range(300):
        s = water.evaluate(d[k], w[k])
        assert s[:3] == pytest.approx((F[k], f[k], dp[k]), rel=1e-12)


def test_density_scaling_reproduces_crude_map(water, crude):
    scaled = water.copy(density=CRUDE_OIL.density)
    F1, f1, dp1, _ = scaled.forces(DD, WW)
    F2, f2, dp2, _ = crude.forces(DD, WW)
    np.testing.assert_allclose(F1, F2, rtol=1e-8)
    np.testing.assert_allclose(f1, f2, rtol=1e-8)
    np.testing.assert_allclose(dp1, dp2, rtol=1e-8)


def test_seal_contact_force_rebuilds_friction(water):
    heavy = water.copy(seal_contact_force=2 * SEAL_CONTACT_FORCE)
    _, f0, _, _ = water.forces(DD, WW)
    _, f1, _, _ = heavy.forces(DD, WW)
    np.testing.assert_allclose(f1 - f0, FRICTION_COEFFICIENT * SEAL_CONTACT_FORCE, rtol=1e-9)
    # a larger disk contact force means more friction and a lower speed (doi 10.1177/0020294020947123, "Friction")
    assert steady_speed(heavy, 0.3, 2.8).speed < steady_speed(water, 0.3, 2.8).speed


def test_steady_speed_falls_with_diameter_and_tends_to_flow(fmap):
    d = np.linspace(0.05, 0.5, 46)
    v = np.array([steady_speed(fmap, x, 2.8).speed for x in d])
    assert np.all(np.diff(v) < 0)
    slip = 2.8 - v
    assert np.all(np.diff(slip[:6]) > 0) and slip[0] < 0.005 * 2.8


def test_water_faster_than_crude(water, crude):
    diffs = []
    for d in np.arange(0.1, 0.5001, 0.05):
        vw = steady_speed(water, d, 2.8).speed
        vc = steady_speed(crude, d, 2.8).speed
        assert vw > vc
        diffs.append(vw - vc)
    assert np.all(np.diff(diffs) > 0)  # doi 10.1177/0020294020947123: "the difference grows with d"


def test_stall_just_above_half_a_metre(water):
    """Digest: "Above some hole diameter (a little over 0.5 m) the steady speed reaches zero"."""
    assert steady_speed(water, 0.5, 2.8).speed > 0
    r = steady_speed(water, 0.6, 2.8)
    assert r.stalled and r.speed == 0.0
