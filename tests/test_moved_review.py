"""Adversarial review of the moved equilibrium (issue 11): a changed weight alone takes
:meth:`pig_model.relaxation.Relaxation.moved` on the cached equilibrium's derivatives (no Newton).

Every step is checked by :func:`test_relaxation_review._check_step` (a relaxed step against a fine integration
of the same step, a refused one bit-identical to the integrator alone), over long noisy sequences: grade noise
with grade jumps, flow noise and jumps, bypass and density changes, reversals, 1e-3 to 100 s steps. Then the
moved step's own limits: the speed floor, a kink beside ``v*``, the receiver and the launcher, JSON restores, and
the position drift over 10,000 noisy steps.
"""

import json
import math
import random

import pytest
from test_relaxation_review import (
    CASES,
    DISTANCE_TOL,
    FINE,
    REFERENCE_SPEED,
    _advance,
    _check_step,
    _equilibrium_slip,
    _map,
    _pig,
    _slope_for_slip,
    _twin,
)

from pig_model import read_map, write_map
from pig_model.dynamics import motion_curvature
from pig_model.forces import GRAVITY
from pig_model.relaxation import CURVATURE_SHARE, SPEED_FLOOR, Relaxation


@pytest.fixture
def moved(monkeypatch):
    """The results of every :meth:`Relaxation.moved` call (``None``: refused), in order."""
    taken, original = [], Relaxation.moved
    monkeypatch.setattr(Relaxation, "moved", lambda *a: taken.append(original(*a)) or taken[-1])
    return taken


def _accepted(taken) -> int:
    return sum(t is not None for t in taken)


def _twin_relaxing(p, fmap):
    """:func:`test_relaxation_review._twin` that relaxes (a copy of ``p``'s state to probe a step on)."""
    q = _twin(p, fmap)
    del q.relax
    return q


def _settled(fmap, base, u=2.8, d=0.3):
    """A 4,000 kg PIG settled on the equilibrium at grade ``base`` [rad]: the second step repeats the inputs, so
    the cached equilibrium is Newton's at that grade."""
    p = _pig(fmap, mass=4000.0, initial_speed=2.0)
    for t in (0.0, 100.0):
        p.advance(t, 100.0, u, d, base)
    assert p._equilibrium[2] == p._m * GRAVITY * math.sin(base)
    return p


# -- long noisy sequences, every step against the reference ------------------------------------------------

def _noisy(rng, state, sign, d_range, u_range):
    """The next inputs of a survey with noise: grade noise (1e-3 rad) about a base grade that jumps now and
    then (0.05 rad), flow noise (1e-4 m/s) with jumps (0.5 m/s), bypass changes (5 %); a step of 1e-3 to 100 s."""
    u, d, base = state
    r = rng.random()
    if r < 0.05:
        base = min(max(base + rng.uniform(-0.05, 0.05), -0.1), 0.1)
    elif r < 0.1:
        u += sign * rng.uniform(-0.5, 0.5)
    elif r < 0.15:
        d *= 1.0 + rng.uniform(-0.05, 0.05)
    if rng.random() < 0.3:
        u += rng.gauss(0.0, 1e-4)
    u = sign * min(max(sign * u, u_range[0]), u_range[1])
    d = min(max(d, d_range[0]), d_range[1])
    h = 10.0 ** rng.uniform(-3.0, 2.0) if rng.random() < 0.5 else 1.0
    return (u, d, base), h, base + rng.gauss(0.0, 1e-3)


def _noisy_run(case, seed, steps, sign=1.0, densities=False):
    """A seeded noisy survey on ``case``'s map, every step checked; returns the PIG."""
    name, mass, u, d, rho = CASES[case]
    fmap = _map(name)
    rng = random.Random(seed)
    p = _pig(fmap, mass=mass, initial_speed=sign * 0.5 * u)
    p.advance(0.0, 100.0, sign * u, d, 0.0)
    state, t = (sign * u, d, 0.0), 100.0
    lo, hi = fmap.d_range
    for _ in range(steps):
        state, h, alpha = _noisy(rng, state, sign, (lo, 0.9 * hi), (0.6 * u, 1.4 * u))
        if densities and rng.random() < 0.1:
            p.set_medium(rng.uniform(*rho), 0.0)
        _check_step(p, fmap, (t, h, state[0], state[1], alpha), _twin(p, fmap))
        t += h
    return p


@pytest.mark.parametrize(("case", "sign", "densities"), [
    ("crude_oil", 1.0, False), ("water", 1.0, True), ("gas", 1.0, False), ("crude_oil", -1.0, True)])
def test_noisy_survey_matches_the_reference(moved, case, sign, densities):
    _noisy_run(case, 41, 70, sign, densities)
    assert _accepted(moved) >= 25  # of 70 steps: the moved equilibrium is exercised
    assert len(moved) > _accepted(moved)  # and refused at times (grade jumps, flow jumps)


def test_flow_reversal_inside_noise_matches_the_reference(crude, moved):
    """Grade noise forwards, the flow reverses (stop, break-out backwards: the integrator), grade noise in
    reverse travel: the cached equilibrium of the other direction must not serve."""
    rng = random.Random(42)
    p = _pig(crude, mass=4000.0, initial_speed=2.0)
    p.advance(0.0, 100.0, 2.8, 0.3, 0.0)
    t = 100.0
    for u in (2.8, -2.5, 2.6):
        for _ in range(12):
            _check_step(p, crude, (t, 1.0, u + rng.gauss(0.0, 1e-4), 0.3, rng.gauss(0.0, 1e-3)), _twin(p, crude))
            t += 1.0
        assert math.copysign(1.0, p.speed) == math.copysign(1.0, u)
    assert _accepted(moved) >= 20


def test_far_start_then_noise_matches_the_reference(crude, moved):
    """Launched at 0.2 m/s into a 2.8 m/s flow, short steps while still far from ``v*``: the moved root's
    reach includes the start, so it refuses until the PIG is close; then it serves."""
    rng = random.Random(43)
    p = _pig(crude, mass=4000.0, initial_speed=0.2)
    t, far = 0.0, []
    for k in range(40):
        h = 0.01 if k < 10 else 1.0
        before = len(moved)
        _check_step(p, crude, (t, h, 2.8, 0.3, 0.01 + rng.gauss(0.0, 1e-3)), _twin(p, crude))
        if k < 10:
            far += moved[before:]
        t += h
    assert far and not _accepted(far)
    assert _accepted(moved) >= 20


# -- the moved step's limits ------------------------------------------------------------------------------

def _eq_pig(fmap, slip, mass=4000.0, u=2.0, d=0.3, **kw):
    """A PIG on its equilibrium at slip ``slip`` [m/s] (forwards; the grade balancing the forces there)."""
    alpha = _slope_for_slip(_pig(fmap, mass=mass, **kw), d, slip)
    p = _pig(fmap, mass=mass, initial_speed=u - slip, **kw)
    p.advance(0.0, 100.0, u, d, alpha)
    assert p._equilibrium is not None
    return p, alpha


def test_equilibrium_at_the_speed_floor_matches_the_reference(crude, moved):
    """``v*`` 0.2 mm/s above :data:`SPEED_FLOOR` (the flow that far above the equilibrium slip), grade noise that
    moves it either side of the floor and (2e-3 rad: 1 mm/s) below zero, where the PIG stops: relaxed only above
    the floor, the rest integrated (stops and break-outs included)."""
    mass, d = 4000.0, 0.3
    u = _equilibrium_slip(crude, mass, 2.8, d) + SPEED_FLOOR + 2e-4
    p = _pig(crude, mass=mass, initial_speed=u)
    p.advance(0.0, 100.0, u, d, 0.0)
    rng = random.Random(44)
    stops = 0
    for k in range(30):
        alpha = rng.gauss(0.0, 1e-5) * rng.choice((1.0, 10.0, 200.0))
        _check_step(p, crude, (100.0 + k, 1.0, u, d, alpha), _twin(p, crude))
        stops += p.speed == 0.0
    assert _accepted(moved) >= 5 and stops >= 1


def _kinked_map(tmp_path, node=0.5, factor=1.02):
    """The crude-oil map with its driving force raised by ``factor`` at slip ``node`` [m/s]: kinks at the node and
    its neighbours (the bundled maps have none inside, ``test_forcemap``)."""
    src = _map("crude_oil")
    path = write_map(src, tmp_path / "kinked.csv")
    lines = path.read_text().splitlines()
    for i, line in enumerate(lines):
        cols = line.split(",")
        if len(cols) == 5 and not line.startswith(("#", "bypass")) and float(cols[1]) == node:
            cols[2] = repr(float(cols[2]) * factor)
            lines[i] = ",".join(cols)
    path.write_text("\n".join(lines) + "\n")
    fmap = read_map(path)
    assert -node in [-w for w in fmap.slip_kinks(0.3)]
    return fmap


@pytest.mark.parametrize("gap", [1e-4, 1e-6, -1e-4])
def test_kink_beside_the_equilibrium_matches_the_reference(tmp_path, moved, gap):
    """``v*``'s slip ``gap`` [m/s] from a map node where the law changes (2 % in F): grade noise moves the root
    across it, where the piece's law and derivatives no longer hold. Refused there (the clear check), so every
    step is as the reference; accepted on the near side."""
    fmap = _kinked_map(tmp_path)
    p, alpha = _eq_pig(fmap, 0.5 + gap)
    rng = random.Random(45)
    for k in range(40):
        _check_step(p, fmap, (100.0 + k, 1.0, 2.0, 0.3, alpha + rng.gauss(0.0, 1e-3)), _twin(p, fmap))
    assert _accepted(moved) >= 3 and len(moved) - _accepted(moved) >= 3


def _edge(p, fmap, u, d, base, sign, taken) -> float:
    """The largest grade change [rad] from ``base`` (towards ``sign``) that the moved step accepts from ``p``
    (``taken``: the :func:`moved` fixture's list, cleared)."""
    lo, hi = 0.0, 0.05
    for _ in range(30):
        mid = 0.5 * (lo + hi)
        q = _twin_relaxing(p, fmap)
        taken.clear()
        q.advance(0.0, 1.0, u, d, base + sign * mid)
        lo, hi = (mid, hi) if taken[0] is not None else (lo, mid)
    taken.clear()
    return lo


def test_moved_root_at_the_edge_of_its_bound(moved):
    """A grade change just inside what the cubic bound accepts, steps of 1 and 100 s on each map: the moved root's
    speed error is what the bound admits (``|c| r^3 / mu`` <= CURVATURE_SHARE of the tolerance, ``|c|`` bounding
    ``|A'''| / 6`` over the reach, ``mu`` the slowest contraction there) and it lasts the whole step, so the
    distance error grows with ``h``: CURVATURE_SHARE tol h plus the reference's DISTANCE_TOL (as ``_check_step``
    allows)."""
    for case in ("crude_oil", "water", "gas"):
        name, mass, u, d, _ = CASES[case]
        fmap = _map(name)
        p = _pig(fmap, mass=mass, initial_speed=0.5 * u)
        for k in range(2):  # the second step repeats the inputs: Newton's equilibrium
            p.advance(100.0 * k, 100.0, u, d, 0.0)
        for sign in (1.0, -1.0):
            lo = _edge(p, fmap, u, d, 0.0, sign, moved)
            for h in (1.0, 100.0):
                q, fine = _twin_relaxing(p, fmap), _twin(p, fmap, FINE)
                assert _advance(q, 200.0, h, u, d, sign * lo)
                fine.advance(200.0, h, u, d, sign * lo)
                tol = q.atol + q.rtol * abs(q.speed)
                assert abs(q.speed - fine.speed) <= CURVATURE_SHARE * tol + REFERENCE_SPEED, (case, sign, h)
                assert abs(q.position - fine.position) <= CURVATURE_SHARE * tol * h + DISTANCE_TOL, (case, h)


@pytest.mark.parametrize("room", [0.3, 1.0, 30.0])
def test_receiver_reached_during_a_moved_step(crude, moved, room):
    """On the equilibrium, a new grade, the receiver ``room`` [m] ahead of the step's distance (2.8 m/s x 20 s):
    the moved step is computed and refused at the receiver, and the step is integrated, bit-identical to the
    integrator alone, arriving when the fine reference does."""
    p = _pig(crude, mass=4000.0, initial_speed=2.0, initial_position=0.0, pipe_length=1e6)
    p.advance(0.0, 100.0, 2.8, 0.3, 0.01)
    p.position = p.params.pipe_length - 20.0 * p.speed + room
    fine = _twin(p, crude, FINE)
    moved.clear()
    assert not _check_step(p, crude, (100.0, 20.0 + 2.0 * room, 2.8, 0.3, 0.0105), _twin(p, crude))
    assert moved and moved[0] is not None  # the moved step itself was fine, the receiver refused it
    fine.advance(100.0, 20.0 + 2.0 * room, 2.8, 0.3, 0.0105)
    assert p.arrived and fine.arrived and p.position == p.params.pipe_length
    assert p.arrival_time == pytest.approx(fine.arrival_time, abs=1e-6)


def test_launcher_reached_during_a_moved_step(crude, moved):
    """Reverse travel towards the launcher on noisy grades: a moved step through ``x = 0`` is refused."""
    p = _pig(crude, mass=4000.0, initial_speed=-1.0, initial_position=500.0)
    p.advance(0.0, 100.0, -1.5, 0.3, 0.0)
    p.position = 15.0
    moved.clear()
    _check_step(p, crude, (100.0, 30.0, -1.5, 0.3, 1e-3), _twin(p, crude))
    assert moved and moved[0] is not None
    assert p.position == 0.0 and p.speed == 0.0 and p.at_launcher


# -- state: JSON restores mid-sequence ------------------------------------------------------------------

def _script(seed, n):
    """A seeded sequence ``(h, u, d, alpha, density)``: grade noise, each grade held for two steps with a flow
    change of 1e-9 m/s (the second step carries the first's output evaluation, ``_moved_ev``), now and then a
    grade jump, a bypass change or a new density (0: unchanged)."""
    rng, out, base, d = random.Random(seed), [], 0.01, 0.3
    for _ in range(n):
        r = rng.random()
        base += rng.uniform(-0.03, 0.03) if r < 0.05 else 0.0
        d = d * (1.0 + rng.uniform(-0.03, 0.03)) if 0.05 <= r < 0.1 else d
        density = rng.uniform(780.0, 920.0) if 0.1 <= r < 0.15 else 0.0
        alpha, h, u = base + rng.gauss(0.0, 1e-3), 10.0 ** rng.uniform(-3.0, 2.0), 2.8 + rng.gauss(0.0, 1e-4)
        out += [(h, u, d, alpha, density), (h, u + 1e-9, d, alpha, 0.0)]
    return out


def _play(p, steps):
    states = []
    for h, u, d, alpha, density in steps:
        if density:
            p.set_medium(density, 0.0)
        p.advance(0.0, h, u, d, alpha)
        states.append(json.dumps(p.get_state()))
    return states


def test_json_restores_mid_sequence_continue_bit_identically(crude):
    """Restored through JSON into a fresh PIG (every cache empty) at many points of a noisy sequence, some right
    after a moved step whose evaluation the next step carries: the continuation's states are the bits of the
    uninterrupted run."""
    steps = _script(46, 60)
    p = _pig(crude, mass=4000.0, initial_speed=2.0)
    p.advance(0.0, 100.0, 2.8, 0.3, 0.01)
    start = json.dumps(p.get_state())
    run = _play(p, steps)
    carried = 0
    for k in range(1, len(steps) - 1, 7):
        saved = json.loads(run[k - 1])
        carried += saved["_moved_ev"] is not None
        q = _pig(crude, mass=4000.0)
        q.set_state(saved)
        q.set_medium(*saved["_medium"])
        assert _play(q, steps[k:]) == run[k:], k
    assert carried >= 5
    fresh = _pig(crude, mass=4000.0)
    fresh.set_state(json.loads(start))
    assert _play(fresh, steps) == run


# -- accumulated drift: 10,000 noisy steps against the integrator alone -----------------------------------

def test_drift_over_ten_thousand_noisy_steps(crude, moved):
    """10,000 one-second steps, each a new grade between half and all of the largest change the moved step
    accepts, all one way from the cached equilibrium's grade (so its dropped cubic term has one sign and the
    errors add up instead of cancelling), with flow noise. Against the adaptive integrator alone the position
    may drift by the moved root's speed error, CURVATURE_SHARE of the tolerance at the edge, over the whole
    time (not more: the cached equilibrium stays the reference, so the errors do not compound; the motion
    contracts towards each root)."""
    base, u, d = 0.01, 2.8, 0.3
    p = _settled(crude, base, u, d)
    edge = _edge(p, crude, u, d, base, 1.0, moved)
    q = _twin(p, crude)
    rng = random.Random(47)
    steps = [(200.0 + k, 1.0, u + rng.gauss(0.0, 1e-5), d, base + edge * rng.uniform(0.5, 0.95)) for k in range(10000)]
    for args in steps:
        p.advance(*args)
    for args in steps:
        q.advance(*args)
    assert _accepted(moved) == len(moved) == 10000  # every step moved, from the one cached equilibrium
    tol = p.atol + p.rtol * max(p.speed, q.speed)
    assert abs(p.position - q.position) <= CURVATURE_SHARE * tol * len(steps)
    assert abs(p.speed - q.speed) <= CURVATURE_SHARE * tol


# -- found by this review: the derivatives' cubic bound where A''' vanishes --------------------------------

def _flat_third_derivative(mass=4000.0, d=0.6493):
    """A PIG on its equilibrium at the slip where ``A'''`` vanishes (``F''' = N'''``: the two power laws'
    third derivatives cancel; 2.5 mm/s at d = 0.6493 m on the crude-oil map), gently downhill (seal contact
    force 4.8 kN: 3.5 deg)."""
    fmap = _map("crude_oil")
    probe = _pig(fmap, mass=mass, seal_contact_force=4800.0)
    third = lambda w: motion_curvature(probe.map.slip_law(d, w), w, 1.0, mass)[1]  # noqa: E731
    lo, hi = 1e-4, 0.04
    assert third(lo) < 0.0 < third(hi)
    for _ in range(100):
        mid = math.sqrt(lo * hi)
        lo, hi = (mid, hi) if third(mid) < 0.0 else (lo, mid)
    p, alpha = _eq_pig(fmap, lo, mass=mass, d=d, seal_contact_force=4800.0)
    return p, fmap, alpha


def test_moved_where_the_third_derivative_vanishes():
    """A survey's grade noise (1e-4 rad) about an equilibrium where drive and seal terms of ``A'''`` cancel:
    the bound on ``|A'''|`` is taken over the reach and by magnitude (:func:`pig_model.dynamics.motion_cubic_bound`),
    so the moved step is refused or within the tolerance. With ``A'''(v*)`` alone (the first version) this step
    was accepted 6.5e4 tolerances (1.9e-3 m/s) off, 0.08 m after 100 s."""
    p, fmap, alpha = _flat_third_derivative()
    args = (100.0, 100.0, 2.0, 0.6493, alpha + 1e-4)
    _check_step(p, fmap, args, _twin(p, fmap))  # refused (integrated) or within the tolerance


def test_flow_step_where_the_third_derivative_vanishes():
    """The same for a flow drop of 2.4 mm/s through :meth:`Relaxation.step`'s closed form on the derivatives
    (accepted 314 tolerances, 9.4e-6 m/s, off with ``A'''(v*)`` alone)."""
    p, fmap, alpha = _flat_third_derivative()
    args = (100.0, 300.0, 2.0 - 2.4e-3, 0.6493, alpha)
    _check_step(p, fmap, args, _twin(p, fmap))  # refused (integrated) or within the tolerance


def test_tiny_grade_changes_carry_the_outputs_at_their_own_weight(crude, moved):
    """Grades changing by 1e-6 rad a step (the moved root by 6e-7 m/s, within OUTPUT_LINEAR_SPEED of the last
    evaluation): the outputs are carried linearly from the last moved step's evaluation, which is only valid at
    its own weight (``A`` moves by ``-eps``: 1e-5 m/s2 a step, ten times ACCEL_TOL) and near its speed (a flow
    jump of 0.5 mm/s and a 1 ms step end 0.5 mm/s away: carried, the acceleration would be off by
    ``A'' dv^2 / 2``, 8e-6 m/s2); every step as the reference."""
    p = _settled(crude, 0.01)
    rng = random.Random(48)
    alpha, u = 0.01, 2.8
    for k in range(48):
        h = 1.0
        if k % 8 == 0:
            alpha = 0.01 + rng.gauss(0.0, 1e-3)
        elif k % 8 == 4:
            u, h = u + 5e-4, 1e-3
        else:
            alpha += 1e-6
        assert _check_step(p, crude, (200.0 + k, h, u, 0.3, alpha), _twin(p, crude))
    assert _accepted(moved) >= 40


def test_repeated_inputs_after_a_moved_step_take_newton_then_hold(crude, moved):
    """A grade change at the edge of the moved bound leaves the speed off the true root by up to CURVATURE_SHARE
    of the tolerance; the same inputs again take Newton's root (within 1e-12 m/s, the error of its skip,
    :data:`pig_model.relaxation.NEWTON_SKIP`), and from then on the step is held:
    only the position moves."""
    p = _settled(crude, 0.01)
    alpha = 0.01 + 0.95 * _edge(p, crude, 2.8, 0.3, 0.01, 1.0, moved)
    fine = _twin(p, crude, FINE)
    assert _advance(p, 200.0, 10.0, 2.8, 0.3, alpha) and _accepted(moved) == 1
    fine.advance(200.0, 10.0, 2.8, 0.3, alpha)
    off = abs(p.speed - fine.speed)
    assert off > 1e-11  # the moved root's error is visible (above what Newton leaves)
    assert _advance(p, 210.0, 10.0, 2.8, 0.3, alpha) and len(moved) == 1  # the standard path, not moved
    assert abs(p.speed - fine.speed) <= 1e-12 < off
    state = p.get_state()
    assert not _advance(p, 220.0, 10.0, 2.8, 0.3, alpha)  # held: neither relaxed nor integrated
    assert p.position == state["position"] + 10.0 * state["speed"]
    assert {**p.get_state(), "position": 0.0} == {**state, "position": 0.0}
