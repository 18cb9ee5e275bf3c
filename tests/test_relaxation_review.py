"""Adversarial review of the PIG's exact relaxation (issue 11): PigDynamics with and without it.

Every step that takes :meth:`PigDynamics.relax` is compared with a reference integration of the same
step from the same state (the adaptive integrator alone at :data:`FINE` tolerances); every step that
does not take it must be bit-identical to the adaptive integrator alone (a refused relaxation changes
nothing). Restored states, changed media and the order of starts must not change a single bit.
"""

import json
import math
import random
from pathlib import Path

import pytest

from pig_model import load_map
from pig_model.dynamics import PigDynamics, PigParameters
from pig_model.forces import GRAVITY
from pig_model.relaxation import CURVATURE_SHARE, SPEED_FLOOR

GAS_MAP = Path(__file__).resolve().parents[1] / "scenarios" / "gas_surge_map.csv"

FINE = 1e-12
"""rtol and atol [1], [m/s] of the reference integration: four decades below the PIG's defaults."""
REFERENCE_SPEED = 1e-10
"""Speed error [m/s] allowed for the reference itself (measured: below 1e-11 m/s on these steps)."""
DISTANCE_TOL = 1e-7
"""Distance [m] by which a relaxed step may differ from the reference: the composite quadrature's error
(the relaxation module: about 5e-9 m per jump) and the reference's trapezoidal rule, with margin."""
POSITION_ROUNDING = 1e-13
"""Relative rounding [1] of a position: the reference sums thousands of sub-step distances (3.8e-7 m at 5e6 m
after a 1e6 s step)."""
ACCEL_TOL = 1e-6
"""Acceleration [m/s2] by which a relaxed step's output may differ: ``|J|`` (about 20 1/s) times the
speed tolerance, plus the outputs' linear carry (relative ``(dv / w)^2``)."""
FORCE_RTOL = 1e-7
"""Difference [1] of the driving force and friction of a relaxed step, relative to the larger of the two (the
scale of the force balance; near zero slip ``F_drive`` alone is tiny and its relative error is ``n dv / w``
and the outputs' linear carry ``(dv / w)^2``), and of the pressure drop on the same scale over the face."""

OUTPUTS = ("speed", "position", "acceleration", "driving_force", "friction_force", "pressure_drop")

# (map, PIG mass [kg], base fluid velocity [m/s], bypass diameter [m], density range [kg/m3])
CASES = {
    "water": ("water", 1500.0, 2.8, 0.3, (900.0, 1100.0)),
    "crude_oil": ("crude_oil", 4000.0, 2.8, 0.3, (780.0, 920.0)),
    "gas": (GAS_MAP, 2500.0, 6.5, 0.2, (10.0, 20.0)),
}


def _map(name):
    return load_map(name)


def _pig(fmap, rtol=None, **kw):
    kw = {"pipe_length": 1e9, "initial_position": 1e6, **kw}
    tol = {} if rtol is None else {"rtol": rtol, "atol": rtol}
    return PigDynamics(fmap, PigParameters(**kw), **tol)


def _twin(p, fmap, rtol=None):
    """A PigDynamics in ``p``'s state that never relaxes (the adaptive integrator alone)."""
    q = PigDynamics(fmap, p.params, **({} if rtol is None else {"rtol": rtol, "atol": rtol}))
    q.set_state(p.get_state())
    q.set_medium(*p._medium)
    q.relax = lambda *a: False
    return q


def _advance(p, *args) -> bool:
    """``p.advance(*args)``; True if it took the relaxation."""
    took = []
    relax = p.relax

    def spy(*a):
        took.append(relax(*a))
        return took[-1]

    p.relax = spy
    try:
        p.advance(*args)
    finally:
        del p.relax
    return bool(took and took[0])


def _state(p) -> str:
    """Everything but the cached equilibrium (a refused relaxation may set it), as one comparable string."""
    return json.dumps({k: v for k, v in p.get_state().items() if k != "_equilibrium"})


def _transient(pig, args, tol: float) -> float:
    """The distance [m] a speed error ``tol`` [m/s] makes over the relaxation's time ``1/|J|`` at the end state:
    the closed forms bound their neglected term in speed, and it lasts that long (``|J|`` of 5 to 50 1/s at the
    PIG's usual slips: a few 1e-9 m; near zero slip ``J`` tends to 0 and the bound grows)."""
    _, _, u, d, _ = args
    _, _, _, dF, df, _ = pig.map.evaluate_slopes(d, u - pig.speed)
    return tol * pig.params.mass / max(abs(df - dF) if pig.speed > 0.0 else abs(df + dF), 1e-300)


def _check_step(p, fmap, args, start) -> bool:
    """Advance ``p`` (in state ``start``) by ``args`` and check it against the references; True if relaxed."""
    plain = _twin(start, fmap)
    fine = _twin(start, fmap, FINE)
    relaxed = _advance(p, *args)
    for name in OUTPUTS:
        assert math.isfinite(getattr(p, name)), (name, args)
    if not relaxed:
        plain.advance(*args)
        assert _state(p) == _state(plain), args
        return False
    fine.advance(*args)
    assert not fine.arrived and not fine.stuck
    tol = p.atol + p.rtol * abs(p.speed) + REFERENCE_SPEED
    assert abs(p.speed - fine.speed) <= tol, (args, p.speed, fine.speed)
    slow = _transient(fine, args, p.atol + p.rtol * abs(p.speed))
    slow += CURVATURE_SHARE * (p.atol + p.rtol * abs(p.speed)) * args[1]  # a moved root's error, the whole step
    assert abs(p.position - fine.position) <= DISTANCE_TOL + POSITION_ROUNDING * abs(fine.position) + slow, (
        args, p.position - fine.position)
    assert abs(p.acceleration - fine.acceleration) <= ACCEL_TOL, (args, p.acceleration, fine.acceleration)
    scale = FORCE_RTOL * max(abs(fine.driving_force), fine.friction_force)
    assert abs(p.driving_force - fine.driving_force) <= scale, (args, p.driving_force, fine.driving_force)
    assert abs(p.friction_force - fine.friction_force) <= scale, (args, p.friction_force, fine.friction_force)
    face = fine.map.face_area_at(args[3])
    assert abs(p.pressure_drop - fine.pressure_drop) <= scale / face, (args, p.pressure_drop, fine.pressure_drop)
    assert (p.clamped, p.stuck, p.arrived) == (fine.clamped, fine.stuck, fine.arrived), args
    return True


def _inputs(rng, u, d, alpha, d_range, sign):
    """The next random inputs: a flow jump of up to 2 m/s (or 2e-3, 2e-6, 2e-9), a bypass or an inclination change."""
    r = rng.random()
    if r < 0.45:
        u += rng.uniform(-2.0, 2.0) * rng.choice((1.0, 1e-3, 1e-6, 1e-9))
        u = sign * min(max(sign * u, 0.437), 0.873 * d_range[2])  # clamped off the map's nodes
    elif r < 0.65:
        d = min(max(d * (1.0 + rng.uniform(-0.1, 0.1) * rng.choice((1.0, 1e-6))), d_range[0]), d_range[1])
    elif r < 0.85:
        alpha = rng.uniform(-0.05, 0.05) * rng.choice((1.0, 1e-4))
    return u, d, alpha


def _random_run(case, seed, steps, sign=1.0, media=False):
    """A seeded random input sequence, every step checked; returns the number of relaxed steps."""
    name, mass, u, d, densities = CASES[case]
    fmap = _map(name)
    rng = random.Random(seed)
    p = _pig(fmap, mass=mass, initial_speed=sign * 0.5 * u)
    u, alpha, t = sign * u, 0.0, 0.0
    p.advance(t, 5.0, u, d, alpha)
    lo, hi = fmap.d_range
    d_range = (lo, 0.999 * hi, fmap.w_range[1])
    relaxed = 0
    for _ in range(steps):
        u, d, alpha = _inputs(rng, u, d, alpha, d_range, sign)
        if media and rng.random() < 0.2:
            p.set_medium(rng.uniform(*densities), 0.0)
        h = 10.0 ** rng.uniform(-3.0, 2.0)
        start = _twin(p, fmap)
        relaxed += _check_step(p, fmap, (t, h, u, d, alpha), start)
        t += h
    return relaxed


@pytest.mark.parametrize("case", sorted(CASES))
def test_random_inputs_forwards_match_the_reference(case):
    assert _random_run(case, 11, 40) >= 10  # the relaxation is exercised


@pytest.mark.parametrize("case", ["water", "crude_oil"])
def test_random_inputs_backwards_match_the_reference(case):
    """Reverse flow, reverse travel: negative speeds, direction -1."""
    assert _random_run(case, 12, 30, sign=-1.0) >= 8


def test_random_inputs_with_changing_density_match_the_reference():
    assert _random_run("crude_oil", 13, 40, media=True) >= 8


# -- targeted starts: near zero slip, near the speed floor, at the receiver and the launcher ----------

def _slope_for_slip(p, d, w):
    """The inclination [rad] at which the PIG's equilibrium slip is ``w`` [m/s] (forwards): ``m g sin = F - f``."""
    F, f, _, _ = p.map.evaluate(d, w)
    return math.asin((F - f) / (p._m * GRAVITY))


def _equilibrium_slip(fmap, mass, u, d):
    p = _pig(fmap, mass=mass, initial_speed=0.5 * u)
    for k in range(5):
        p.advance(50.0 * k, 50.0, u, d, 0.0)
    return u - p.speed


@pytest.mark.parametrize("case", ["water", "crude_oil"])
@pytest.mark.parametrize("slip", [1e-4, 1e-3, -1e-3, 0.01, -0.05, 0.2])
def test_equilibrium_near_zero_slip(case, slip):
    """Downhill, gravity balances the seal friction: ``v*`` within ``slip`` of the fluid, the singular point
    (``|w|^n`` not analytic) at ``v*``'s door; starts either side, across it, tiny to large jumps."""
    name, mass, _, d, _ = CASES[case]
    fmap = _map(name)
    mass = 4000.0  # heavy enough that m g sin(alpha) reaches the seal friction
    alpha = _slope_for_slip(_pig(fmap, mass=mass), d, slip)
    u, relaxed = 2.0, 0
    for jump in (1e-9, -1e-9, 1e-6, -1e-6, 1e-3, -1e-3, 0.05, -0.05, 0.5, -0.5, 1.5):
        for h in (0.001, 0.1, 3.0, 60.0):
            p = _pig(fmap, mass=mass, initial_speed=u - slip + jump)
            relaxed += _check_step(p, fmap, (0.0, h, u, d, alpha), _twin(p, fmap))
    assert relaxed >= 10


@pytest.mark.parametrize("offset", [1e-3 * (1.0 + 1e-9), 1e-3 * (1.0 - 1e-9), 1.000001e-3, 1.5e-3, 5e-4, -1e-4])
def test_equilibrium_speed_at_the_floor(crude, offset):
    """``v* = SPEED_FLOOR`` give or take a hair: relaxed exactly when ``v* > SPEED_FLOOR``, else integrated
    (bit-identical to the integrator alone); ``v* < 0``: the PIG stops."""
    mass, d = 4000.0, 0.3
    u = _equilibrium_slip(crude, mass, 2.8, d) + offset
    for v0, h in ((0.3, 20.0), (0.002, 5.0), (1.0005e-3, 1.0), (1e-3 + 1e-9, 0.01), (0.05, 0.3)):
        p = _pig(crude, mass=mass, initial_speed=v0)
        relaxed = _check_step(p, crude, (0.0, h, u, d, 0.0), _twin(p, crude))
        assert relaxed == (offset > SPEED_FLOOR), (v0, h)
        if offset < 0.0 and h >= 5.0:  # many time constants: stopped and held
            assert p.speed == 0.0 and p.stuck


@pytest.mark.parametrize("room", [0.5, 3.0, 10.0, 30.0])
def test_arrival_inside_a_relaxation_step(crude, room):
    """The step would relax past the receiver: integrated instead, bit-identical to the integrator alone,
    arriving when the fine reference does."""
    p = _pig(crude, mass=4000.0, initial_speed=2.0, initial_position=0.0, pipe_length=room + 1.0)
    p.advance(0.0, 0.2, 2.8, 0.3, 0.0)  # moving, 1 m short of the pipe's end plus room
    p.position = p.params.pipe_length - room
    fine, far = _twin(p, crude, FINE), _pig(crude, mass=4000.0)
    far.set_state(p.get_state())
    assert _advance(far, 0.2, 40.0, 2.6, 0.3, 0.0)  # the same step relaxes where the receiver is far
    assert not _check_step(p, crude, (0.2, 40.0, 2.6, 0.3, 0.0), _twin(p, crude))
    fine.advance(0.2, 40.0, 2.6, 0.3, 0.0)
    assert p.arrived and fine.arrived and p.position == p.params.pipe_length
    assert p.arrival_time == pytest.approx(fine.arrival_time, abs=1e-6)


def test_reverse_travel_into_the_launcher(crude):
    """Pushed back at 1.5 m/s a few metres from the launcher: never relaxed through ``x = 0``."""
    for x0 in (0.5, 5.0, 50.0):
        p = _pig(crude, mass=4000.0, initial_speed=-1.0, initial_position=x0)
        _check_step(p, crude, (0.0, 30.0, -1.5, 0.3, 0.0), _twin(p, crude))
        assert p.position >= 0.0
        if x0 < 20.0:
            assert p.position == 0.0 and p.speed == 0.0 and p.at_launcher


@pytest.mark.parametrize("case", ["water", "crude_oil"])
def test_starts_beyond_the_maps_edge(case):
    """Slips beyond the map's 5 m/s (constant forces there, ``clamped``), both directions, steps from 1e-6 to
    1e6 s: the relaxation crosses the map-end kink or refuses; ``clamped`` as the reference's."""
    fmap, relaxed = _map(case), 0
    for u in (5.1, 6.5, -7.0):
        for v0 in (0.05, 1.0, 4.5, 8.0):
            for h in (1e-6, 0.1, 3.0, 100.0, 1e6):
                p = _pig(fmap, mass=4000.0, initial_speed=math.copysign(v0, u))
                relaxed += _check_step(p, fmap, (0.0, h, u, 0.3, 0.0), _twin(p, fmap))
    assert relaxed >= 10


# -- the cache is not state: restored, reordered or re-media'd, the same bits ---------------------------

def _sequence(seed, n, u=2.8, d=0.3):
    """A seeded input sequence ``(h, u, d, alpha, density)`` (density 0: unchanged)."""
    rng, alpha, out = random.Random(seed), 0.0, []
    for _ in range(n):
        u, d, alpha = _inputs(rng, u, d, alpha, (0.05, 0.6, 5.0), 1.0)
        density = rng.uniform(780.0, 920.0) if rng.random() < 0.15 else 0.0
        out.append((10.0 ** rng.uniform(-3.0, 2.0), u, d, alpha, density))
    return out


def _play(p, steps, t=0.0):
    for h, u, d, alpha, density in steps:
        if density:
            p.set_medium(density, 0.0)
        p.advance(t, h, u, d, alpha)
        t += h
        yield json.dumps(p.get_state())


def test_restored_state_continues_bit_identically(crude):
    """Through JSON (an FMU's serialised state: nested tuples become lists) into a fresh PIG, whose
    Relaxation, piece and kink caches start empty, the rest of the sequence gives the same bits."""
    steps = _sequence(21, 60)
    p = _pig(crude, mass=4000.0, initial_speed=1.0)
    list(_play(p, steps[:30]))
    saved = json.loads(json.dumps(p.get_state()))
    q = _pig(crude, mass=4000.0)
    q.set_state(saved)
    q.set_medium(*saved["_medium"])
    relaxed = sum(_advance(_twin_relaxing(p, crude), 0.0, h, u, d, a) for h, u, d, a, _ in steps[30:33])
    assert relaxed  # the continuation does exercise the relaxation
    assert list(_play(q, steps[30:])) == list(_play(p, steps[30:]))


def _twin_relaxing(p, fmap):
    q = PigDynamics(fmap, p.params)
    q.set_state(p.get_state())
    q.set_medium(*p._medium)
    return q


def test_cached_pieces_do_not_depend_on_earlier_starts(crude):
    """Starts on one equilibrium (same d, weight, medium) at other flows first: the Relaxation's cumulated
    pieces then serve the step, which must give the bits a fresh PIG gives."""
    p = _pig(crude, mass=4000.0, initial_speed=1.0)
    p.advance(0.0, 100.0, 2.8, 0.3, 0.0)
    state = p.get_state()
    rng = random.Random(5)
    cases = [(10.0 ** rng.uniform(-3.0, 2.0), 2.8 + rng.uniform(-1.5, 1.5), rng.uniform(0.2, 4.0)) for _ in range(12)]
    warm, relaxed = _pig(crude, mass=4000.0), 0
    for order in (cases, cases[::-1]):
        for h, u, v0 in order:
            warm.set_state({**state, "speed": v0})
            relaxed += _advance(warm, 1.0, h, u, 0.3, 0.0)
    assert relaxed >= 16  # of 24 (a step that ends before the tail piece is integrated)
    for h, u, v0 in cases:
        fresh = _pig(crude, mass=4000.0)
        for q in (warm, fresh):
            q.set_state({**state, "speed": v0})
            q.advance(1.0, h, u, 0.3, 0.0)
        assert json.dumps(warm.get_state()) == json.dumps(fresh.get_state()), (h, u, v0)


@pytest.mark.parametrize("medium", [(900.0, 0.0), (0.0, 0.7), (820.0, 1.2)])
def test_a_new_medium_leaves_no_stale_relaxation(crude, medium):
    """Relaxed in the map's medium, then in another (density, bore) with the same inputs and equilibrium
    key otherwise, then back: each step as a fresh PIG in that medium gives it, and as the reference."""
    p = _pig(crude, mass=4000.0, initial_speed=1.0)
    p.advance(0.0, 100.0, 2.8, 0.3, 0.0)
    relaxed = 0
    for t, m in enumerate((medium, (0.0, 0.0), medium)):
        state = p.get_state()
        p.set_medium(*m)
        fresh = _pig(crude, mass=4000.0)
        fresh.set_state(state)
        fresh.set_medium(*m)
        start = _twin(p, crude)
        relaxed += _check_step(p, crude, (1.0 + t, 7.0, 2.9 - 0.01 * t, 0.3, 0.0), start)
        fresh.advance(1.0 + t, 7.0, 2.9 - 0.01 * t, 0.3, 0.0)
        assert json.dumps(p.get_state()) == json.dumps(fresh.get_state()), m
    assert relaxed >= 2  # (Newton may need more than 8 iterations for a far equilibrium: integrated)


def test_same_inputs_new_density_is_not_held(crude):
    """On the equilibrium, same inputs, new density: the equilibrium moves, so the step must not be held."""
    p = _pig(crude, mass=4000.0, initial_speed=1.0)
    for k in range(4):
        p.advance(50.0 * k, 50.0, 2.8, 0.3, 0.0)
    v = p.speed
    p.set_medium(700.0, 0.0)
    start = _twin(p, crude)
    _check_step(p, crude, (200.0, 50.0, 2.8, 0.3, 0.0), start)
    assert abs(p.speed - v) > 1e-3


# -- found by this review (fixed): the map's scalar path at a node, Newton's skip near zero slip ----------

@pytest.mark.parametrize("case", ["water", "crude_oil"])
def test_evaluation_at_a_node_does_not_depend_on_history(case):
    fmap = _map(case)
    below, above = fmap.copy(), fmap.copy()
    below.evaluate_slopes(0.3, 2.75)
    above.evaluate_slopes(0.3, 2.85)
    assert below.evaluate_slopes(0.3, 2.8) == above.evaluate_slopes(0.3, 2.8)


def test_restored_pig_held_at_a_node_slip_gives_the_same_bits(water):
    p = _pig(water, mass=4000.0)
    p.advance(0.0, 1.0, 0.35, 0.3, 0.0)
    saved = json.loads(json.dumps(p.get_state()))
    q = _pig(water, mass=4000.0)
    q.set_state(saved)
    q.set_medium(*saved["_medium"])
    for pig in (p, q):
        pig.advance(1.0, 1.0, 0.4, 0.3, 0.0)
    assert p.stuck and q.stuck
    assert json.dumps(q.get_state()) == json.dumps(p.get_state())


@pytest.mark.parametrize(("case", "slip", "share", "h"), [
    ("crude_oil", 1e-5, 0.3, 1e3), ("crude_oil", -1e-6, -0.9, 1e4), ("water", -1e-6, -0.9, 1e4)])
def test_equilibrium_a_hair_from_zero_slip(case, slip, share, h):
    """As :func:`test_equilibrium_near_zero_slip`, ``v*`` within 1e-5 m/s of the fluid, long steps: the start
    ``share`` of the slip from ``v*`` (towards the fluid if positive)."""
    fmap = _map(case)
    alpha = _slope_for_slip(_pig(fmap, mass=4000.0), 0.3, slip)
    p = _pig(fmap, mass=4000.0, initial_speed=2.0 - slip + share * slip)
    assert _check_step(p, fmap, (0.0, h, 2.0, 0.3, alpha), _twin(p, fmap))


def test_cached_equilibrium_near_zero_slip_with_three_roots(crude):
    alpha = _slope_for_slip(_pig(crude, mass=4000.0), 0.3, 1e-6)
    p = _pig(crude, mass=4000.0, initial_speed=2.0 + 1e-6)
    _check_step(p, crude, (0.0, 10.0, 2.0, 0.3, alpha), _twin(p, crude))  # relaxed or integrated, either right
    u = p.speed - 6.48e-8  # the fluid's new velocity: slip -6.48e-8 m/s, same d, weight and direction
    assert _check_step(p, crude, (10.0, 1615.0, u, 0.3, alpha), _twin(p, crude))


def _survey_noise(seed, n, t0=100.0):
    """``n`` one-second steps of a survey profile's grade noise (about 1e-3) and a slightly changing flow."""
    rng = random.Random(seed)
    return [(t0 + k, 1.0, 2.8 + rng.gauss(0.0, 1e-4), 0.3, 0.01 + rng.gauss(0.0, 1e-3)) for k in range(n)]


def _noisy_pig(crude):
    p = _pig(crude, mass=4000.0, initial_speed=2.0)
    p.advance(0.0, 100.0, 2.8, 0.3, 0.01)
    return p


def test_survey_noise_grades_move_the_cached_equilibrium_and_match_the_reference(crude, monkeypatch):
    """New weights at every step: the cached equilibrium's derivatives serve them (Relaxation.moved, no Newton),
    and every step is as the reference."""
    from pig_model.relaxation import Relaxation

    taken, moved = [], Relaxation.moved
    monkeypatch.setattr(Relaxation, "moved", lambda *a: taken.append(moved(*a)) or taken[-1])
    p = _noisy_pig(crude)
    for args in _survey_noise(31, 40):
        assert _check_step(p, crude, args, _twin(p, crude)), args
    assert sum(t is not None for t in taken) >= 30  # of 40: most new weights need no new equilibrium


def test_survey_noise_restored_mid_way_continues_bit_identically(crude):
    """The moved steps' output evaluation (``_moved_ev``) is state: a restored PIG, caches empty, gives the same
    bits, with each grade held for two steps (the second step carries the outputs from the first's evaluation)."""
    pairs = [(s, (*s[:2], s[2] + 1e-8, *s[3:])) for s in _survey_noise(32, 30)]
    steps = [(100.0 + k, *s[1:]) for k, s in enumerate(s for pair in pairs for s in pair)]
    p = _noisy_pig(crude)
    for args in steps[:31]:
        p.advance(*args)
    q = _pig(crude, mass=4000.0)
    q.set_state(json.loads(json.dumps(p.get_state())))
    for args in steps[31:]:
        p.advance(*args)
        q.advance(*args)
        assert json.dumps(q.get_state()) == json.dumps(p.get_state()), args


@pytest.mark.parametrize("sign", [1.0, -1.0])
@pytest.mark.parametrize("case", sorted(CASES))
def test_survey_noise_on_every_map_both_ways_matches_the_reference(case, sign, monkeypatch):
    """The moved equilibrium on each bundled map, forwards and in reverse travel (direction -1)."""
    from pig_model.relaxation import Relaxation

    taken, moved = [], Relaxation.moved
    monkeypatch.setattr(Relaxation, "moved", lambda *a: taken.append(moved(*a)) or taken[-1])
    name, mass, u, d, _ = CASES[case]
    fmap = _map(name)
    p = _pig(fmap, mass=mass, initial_speed=sign * 0.5 * u)
    p.advance(0.0, 100.0, sign * u, d, 0.01)
    for args in _survey_noise(33, 30):
        args = (args[0], args[1], sign * (u + (args[2] - 2.8)), d, args[4])
        assert _check_step(p, fmap, args, _twin(p, fmap)), args
    assert sum(t is not None for t in taken) >= 20  # of 30


@pytest.mark.parametrize("slip", [1e-4, 1e-3, -1e-3, 0.01])
def test_survey_noise_near_zero_slip_matches_the_reference(crude, slip):
    """Grade noise about a slope where gravity balances the seal friction: ``v*`` a hair from the fluid's
    speed, where ``A'''`` grows as ``1/w^3`` (the moved root's bound must refuse what it cannot hold)."""
    mass, d, u = 4000.0, 0.3, 2.0
    alpha = _slope_for_slip(_pig(crude, mass=mass), d, slip)
    p = _pig(crude, mass=mass, initial_speed=u - slip)
    p.advance(0.0, 100.0, u, d, alpha)
    rng = random.Random(34)
    for k in range(30):  # most of these steps are the integrator's (the relaxations refuse so near zero slip)
        args = (100.0 + k, 1.0, u, d, alpha + rng.gauss(0.0, 1e-3) * rng.choice((1.0, 1e-3)))
        _check_step(p, crude, args, _twin(p, crude))
