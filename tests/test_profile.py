"""PipelineProfile.local: bore and inclination at a position, against the closed form of a hand-made line."""

import math
import random

import pytest

from pig_model.profile import PipelineProfile

# stations [m], elevations [m], bores [m]: up 10 m over 100 m, level, down 30 m over 200 m with a wider bore
LINE = PipelineProfile((0.0, 100.0, 300.0, 500.0), (0.0, 10.0, 10.0, -20.0), (1.0, 0.8, 0.8, 1.2), name="hand")
CASES = [  # x [m], bore [m], inclination [rad], all closed form
    (0.0, 1.0, math.atan(0.1)),
    (50.0, 0.9, math.atan(0.1)),
    (200.0, 0.8, 0.0),
    (400.0, 1.0, -math.atan(0.15)),
    (500.0, 1.2, -math.atan(0.15)),
    (-25.0, 1.0, math.atan(0.1)),  # before the launcher: the first station's bore and the first segment's slope
    (750.0, 1.2, -math.atan(0.15)),  # beyond the receiver: held likewise
]


@pytest.mark.parametrize(("x", "bore", "inclination"), CASES)
def test_local_is_the_linear_bore_and_the_segment_slope(x, bore, inclination):
    got = LINE.local(x)
    assert got == pytest.approx((bore, inclination), rel=1e-15, abs=1e-15)
    assert got == (LINE.bore(x), LINE.inclination(x))


def test_local_does_not_depend_on_the_order_of_the_queries():
    """The segment hint is a cache only: any visiting order gives the closed-form answers."""
    for order in (CASES, CASES[::-1], CASES[1::2] + CASES[::2]):
        for x, bore, inclination in order:
            assert LINE.local(x) == pytest.approx((bore, inclination), rel=1e-15, abs=1e-15)


def test_bore_is_continuous_across_a_station():
    below, above = LINE.local(300.0 - 1e-9), LINE.local(300.0 + 1e-9)
    assert below[0] == pytest.approx(above[0], abs=1e-11)
    assert (below[1], above[1]) == (0.0, pytest.approx(-math.atan(0.15)))


def test_local_from_a_segment_cache_is_the_same_float_as_a_fresh_look_up():
    """Walking along the line (hits of the cached segment) or jumping about (misses) changes no bit."""
    xs = [k * 0.37 for k in range(1500)] + [137.0, 12.5, 499.0, 3.0, -1.0, 320.0]
    for x in xs:
        fresh = PipelineProfile(LINE.distance, LINE.elevation, LINE.inner_diameter)
        assert LINE.local(x) == fresh.local(x) == (LINE.bore(x), LINE.inclination(x))


def test_segment_look_up_from_any_hint_finds_the_segment_holding_the_position():
    """Walking from a nearby hint or bisecting from a far one: the segment with ``X[k] <= x <= X[k + 1]``
    (at a station either neighbour), the end segments beyond the ends, on a 2 000-station profile."""
    rng = random.Random(5)
    xs = [0.0]
    for _ in range(1999):
        xs.append(xs[-1] + rng.uniform(0.5, 20.0))
    prof = PipelineProfile(tuple(xs), tuple(0.0 for _ in xs), tuple(1.0 for _ in xs))
    last = len(xs) - 2
    for _ in range(3000):
        k = rng.randrange(last + 1)
        x = rng.choice([rng.uniform(-50.0, xs[-1] + 50.0), xs[max(0, min(k + rng.randrange(-9, 10), last + 1))],
                        xs[k] + rng.uniform(-60.0, 60.0)])
        j = prof._look_up(x, k)
        clamped = min(max(x, 0.0), xs[-1])
        assert 0 <= j <= last and xs[j] <= clamped <= xs[j + 1]
