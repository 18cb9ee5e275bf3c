"""Adversarial review of PigDynamics' fast paths (issue 11): long runs of held steps, and restores.

* :meth:`PigDynamics.hold` keeps the speed while ``|acceleration| * step`` is below ``STEADY``: each step
  leaves out at most that, but a PIG whose relaxation rate ``J`` is near zero (a heavy PIG whose equilibrium
  slip is small, on a grade that nearly cancels its friction) sits ``|acceleration| / |J|`` off its
  equilibrium, and a long run of short held steps must not freeze it there.
* A state restored into a fresh PIG (every cache empty) continues bit for bit, also where the map's cells
  between two kinks agree only to ``KINK`` (the power law cached for that piece must not depend on the slip
  it was first looked up at).
"""

import json
import math

from pig_model import load_map
from pig_model.dynamics import HOLD_SHARE, PigDynamics, PigParameters
from pig_model.forces import GRAVITY

REFERENCE_RTOL = 1e-10
"""rtol and atol [1], [m/s] of the reference: the adaptive integrator alone, two decades below the defaults."""
OUTPUTS = ("position", "speed", "acceleration", "driving_force", "friction_force", "pressure_drop")


class _Integrated(PigDynamics):
    """The adaptive integrator alone: no held and no relaxed steps."""

    def hold(self, *args):
        return False

    def relax(self, *args, **kwargs):
        return False


def _params(**kw):
    return PigParameters(**{"pipe_length": 1e9, "initial_position": 1e6, **kw})


def test_short_held_steps_do_not_freeze_a_pig_off_its_equilibrium():
    """A 50,000 kg PIG whose equilibrium slip is 1e-5 m/s (``|J|`` between 1e-5 and 1e-3 1/s): once one-second
    steps bring its acceleration below 1e-9 m/s2, steps of 1 ms each change the speed by less than ``STEADY``,
    yet over 200,000 of them the integrator moves it by ``|a| t``, about 2e-7 m/s (5 times the tolerance): a PIG
    held must be within ``HOLD_SHARE`` of the tolerance of its equilibrium."""
    m, u, d, slip = 50000.0, 2.8, 0.3, 1e-5
    water = load_map("water")
    F, f, _, dF, df, _ = water.evaluate_slopes(d, slip)
    alpha = math.asin((F - f) / (m * GRAVITY))  # the grade of the equilibrium at this slip
    assert 1e-5 < abs(df - dF) / m < 1e-3  # |J| [1/s] at the equilibrium: the slow relaxation of this case
    pig = PigDynamics(water, _params(mass=m, initial_speed=u - 2 * slip))
    t = 0.0
    while t == 0.0 or not abs(pig.acceleration) < 1e-9:
        pig.advance(t, 1.0, u, d, alpha)
        t += 1.0
    ref = _Integrated(water, pig.params, rtol=REFERENCE_RTOL, atol=REFERENCE_RTOL)
    ref.set_state(pig.get_state())
    steps, h = 200_000, 1e-3
    for k in range(steps):
        pig.advance(t + k * h, h, u, d, alpha)
    ref.advance(t, steps * h, u, d, alpha)
    tol = pig.atol + pig.rtol * abs(ref.speed)
    assert abs(pig.speed - ref.speed) <= HOLD_SHARE * tol + 10 * REFERENCE_RTOL, (pig.speed, ref.speed)


SEQUENCE = [(100.0, 2.8, 0.3, 0.0)] * 2 + [(100.0, 2.8, 0.3, 0.07)] * 2 + [(10.0, 2.34, 0.3, 0.0)] * 2
"""(step [s], U [m/s], d [m], alpha [rad]) on the water map: on a grade and back, then to a lower flow, so
the last steps' slip lies in another cell of the piece than the one the first steps looked it up in."""


def _run(restore_before=None):
    water = load_map("water")
    pig = PigDynamics(water, _params(mass=1500.0, initial_speed=1.0))
    t = 0.0
    for k, (h, u, d, alpha) in enumerate(SEQUENCE):
        if k == restore_before:
            state = json.loads(json.dumps(pig.get_state()))
            pig = PigDynamics(water, pig.params)
            pig.set_state(state)
            pig.set_medium(*state["_medium"])
        pig.advance(t, h, u, d, alpha)
        t += h
    return [getattr(pig, name) for name in OUTPUTS]


def test_a_restored_state_continues_bit_identically_within_a_kink_free_piece():
    """Restored through JSON into a fresh PIG before each step, the run ends on the bits of the uninterrupted
    one (the bundled water map's cell laws between its kinks differ in the last bits)."""
    whole = _run()
    for k in range(1, len(SEQUENCE)):
        assert _run(k) == whole, k
