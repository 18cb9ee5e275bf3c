"""A gas surge past 30 m/s, the FMUs' old speed bound: the bundled ``gas_surge_severe`` runs, and is resolved.

``fmu_support.SPEED_LIMIT`` was 30 m/s, a liquid line's bound: PigTransit refused the step once the gas at the
PIG passed it, so the surges a gas line fears most could not be simulated. It is 200 m/s now.
"""

import dataclasses

import numpy as np
import pytest
from gas_figures import MEETS_SPOOL, SPOOL_END

from pig_transit.config import load_scenario
from pig_transit.master import run_scenario

OLD_SPEED_LIMIT = 30.0
"""The FMUs' speed bound [m/s] before: ``gas_surge_severe``'s PIG and the gas at it pass it."""
PEAK_TOL = 0.01
"""Bound on the relative change of the peak PIG speed when ``run.held_step`` is halved (the surge resolved)."""
BREAKOUT_TOL = 0.5
"""Bound [s] on the change of the break-out time when ``run.held_step`` is halved: one communication step."""


def _held_step(sc, held_step):
    return dataclasses.replace(sc, run=dataclasses.replace(sc.run, held_step=held_step))


@pytest.fixture(scope="module")
def severe(fmu_dir):
    """``gas_surge_severe`` as bundled and at half its held step."""
    sc = load_scenario("gas_surge_severe")
    return [run_scenario(_held_step(sc, h), fmu_dir=fmu_dir, progress=False)
            for h in (sc.run.held_step, 0.5 * sc.run.held_step)]


def _breakout(trace) -> float:
    """The time [s] of the first moving sample after the last held one at the heavy wall (1000 to 1012 m)."""
    held = np.flatnonzero((trace["stuck"] != 0) & (trace["position"] > 999.0) & (trace["position"] < 1013.0))
    return float(trace["time"][held[-1] + 1])


def test_the_pig_is_held_at_the_spool_then_surges_past_the_old_bound_and_arrives(severe):
    res = severe[0]
    tr = res.trace
    assert res.arrived
    for col, values in tr.items():
        assert np.all(np.isfinite(values)), col
    assert not np.any(tr["out_of_map"])  # the forces are the map's, not clamped at its edge
    t_out = _breakout(tr)
    after = tr["time"] >= t_out
    assert tr["speed"][after].max() > OLD_SPEED_LIMIT and tr["fluid_velocity"][after].max() > OLD_SPEED_LIMIT
    assert tr["speed"][~after].max() < OLD_SPEED_LIMIT  # the surge is the break-out's, not the launch's


def test_halving_the_held_step_keeps_the_break_out_and_the_peak(severe):
    coarse, fine = (r.trace for r in severe)
    assert abs(_breakout(coarse) - _breakout(fine)) <= BREAKOUT_TOL
    assert coarse["speed"].max() == pytest.approx(fine["speed"].max(), rel=PEAK_TOL)


RESOLVED_GAS_SPEED = 10.0
"""Bound [m/s] on the gas velocity at the PIG while a resolved run's PIG meets the spool (6.5 m/s of gas)."""


def test_without_the_held_step_the_exchange_at_the_spool_diverges(fmu_dir):
    """At 0.5 s the Jacobi exchange with a PIG meeting a much higher friction diverges (README, ``held_step``):
    the gas velocity at the PIG swings past the resolved run's bound and reverses in a line fed forward, and
    the PIG slips through the spool that holds the resolved one. (With the PIG's jump on the two faces either
    side of it the swing passed 30 m/s, the FMUs' old speed bound, which then refused the step; spread over
    its ramp, at most 3/4 of it on any face there, the swing is -7.0 to 27.3 m/s.)"""
    sc = load_scenario("gas_surge")
    resolved, diverged = (run_scenario(_held_step(sc, h), stop_time=MEETS_SPOOL, fmu_dir=fmu_dir,
                                       progress=False).trace for h in (sc.run.held_step, None))
    u, u_diverged = resolved["fluid_velocity"], diverged["fluid_velocity"]
    assert 0.0 < u.min() and u.max() < RESOLVED_GAS_SPEED < u_diverged.max() and u_diverged.min() < 0.0
    assert resolved["position"][-1] < SPOOL_END < diverged["position"][-1]
