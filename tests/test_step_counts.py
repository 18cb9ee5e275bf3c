"""The steps by kind (``held_steps [1]``, ``launch_substeps [1]``) as the master counts them while choosing
each step, not as the report read them back from the trace's time differences (``np.isclose`` on ``dt``)."""

import collections
import dataclasses

import numpy as np
import pytest

from pig_transit import master
from pig_transit.config import load_scenario
from pig_transit.master import LAUNCH_SUBSTEPS, STEP_SNAP, TransitResult, run_scenario
from pig_transit.report import step_counts, summarise

CUT_STOP = 22.52
"""Stop time [s] of gas_surge (0.5 s steps, 0.02 s held step) whose last step, from 22.5 s, is a grid step cut
to 0.02 s: the PIG's launch transient ended and its held steps with it at 21.52 s (``FINE_HOLD`` after the last
transient, at 16.52 s; 21.54 s while the held steps' times carried their rounding, 1e-13 s short)."""


def _spied_run(scenario, **kw) -> tuple[TransitResult, collections.Counter]:
    """``run_scenario(scenario, **kw)`` and, counted apart from the master's counters, the kind of every step
    it asked :func:`master._next_time` for: ``launch``, ``held`` (a held step given) or ``grid``."""
    kinds = collections.Counter()
    real = master._next_time

    def spy(t, h, t_stop, launching, held=None):
        kinds["launch" if launching else "grid" if held is None else "held"] += 1
        return real(t, h, t_stop, launching, held)

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(master, "_next_time", spy)
        return run_scenario(scenario, **kw), kinds


@pytest.fixture(scope="module")
def cut_run(fmu_dir):
    """gas_surge up to :data:`CUT_STOP`, with the kinds of its steps counted by a spy."""
    return _spied_run(load_scenario("gas_surge"), stop_time=CUT_STOP, fmu_dir=fmu_dir)


def test_a_grid_step_cut_by_the_stop_time_to_the_held_length_is_not_a_held_step(cut_run):
    """The last step, from 22.5 s to the stop time, is 0.02 s long (the held step's length) but the master took it
    on the grid: the held steps are the spy's and one fewer than the trace's steps of that length. Before: it
    was counted as held (and, while a held step ending 1e-14 s short of a grid point was not snapped to it,
    the held steps ended 1e-13 s short of ``FINE_HOLD``, one step later)."""
    result, kinds = cut_run
    t = result.trace["time"]
    assert t[-2] == 22.5 and t[-1] - t[-2] == pytest.approx(0.02, rel=1e-9)
    s = step_counts(result)
    assert s["held_step [s]"] == 0.02 and s["held_steps [1]"] == kinds["held"] > 0
    at_held_length = np.isclose(np.diff(t), 0.02, rtol=1e-6, atol=0.0)
    assert int(np.sum(at_held_length)) == s["held_steps [1]"] + 1  # what the trace's dt says


def test_the_counts_add_up_to_the_steps_and_match_the_steps_the_master_asked_for(cut_run):
    """Every step is counted once: the kinds add up to the trace's steps and to the spy's count of each
    kind; the launch sub-steps lie inside the first step, the held steps are at most the held step long."""
    result, kinds = cut_run
    s, counts = step_counts(result), result.step_counts
    t, h = result.trace["time"], result.step
    dt = np.diff(t)
    assert s["steps [1]"] == len(t) - 1 == sum(kinds.values()) == counts.steps
    assert (s["held_steps [1]"], s["launch_substeps [1]"]) == (kinds["held"], kinds["launch"])
    assert s["steps [1]"] - s["held_steps [1]"] - s["launch_substeps [1]"] == kinds["grid"] > 0
    assert s["held_steps [1]"] > 0 and s["launch_substeps [1]"] == LAUNCH_SUBSTEPS
    launch = dt[:s["launch_substeps [1]"]]  # the first steps: the PIG launches from rest
    assert t[s["launch_substeps [1]"]] == pytest.approx(h) and np.allclose(launch, h / LAUNCH_SUBSTEPS)
    assert summarise(result)["steps [1]"] == s["steps [1]"]


FINE_STEP = 0.64
"""Step [s] of :func:`fine_run`: at most ``LAUNCH_SPAN``, so its launch sub-steps are ``h / LAUNCH_SUBSTEPS`` as
its held step, and 1,000 of that length add up to 1.5e-14 s short of it (those of 0.5 s and 1 s overshoot)."""


@pytest.fixture(scope="module")
def fine_run(fmu_dir):
    """paper_water at 0.64 s steps with a 0.00064 s held step (``h / LAUNCH_SUBSTEPS``), stopped at 0.64 s, with
    the kinds of its steps counted by a spy. (Before the launch sub-steps were bounded by ``LAUNCH_SPAN``:
    gas_surge at 2.5 s steps with a 0.0025 s held step; its launch sub-steps are now 1 ms to 2.2 ms long.)"""
    water = load_scenario("paper_water")
    scenario = dataclasses.replace(water, run=dataclasses.replace(water.run, held_step=FINE_STEP / LAUNCH_SUBSTEPS))
    return _spied_run(scenario, step=FINE_STEP, stop_time=FINE_STEP, fmu_dir=fmu_dir)


def test_held_steps_of_the_launch_sub_step_length_are_not_launch_sub_steps(fine_run):
    """paper_water at 0.64 s steps with a 0.00064 s held step (``h / LAUNCH_SUBSTEPS``): the launch ends at
    about 0.046 s, inside the first step, and the PIG's transient keeps the master at the held step up to
    0.64 s. Before: all 1,000 steps of that length counted as launch sub-steps and none as held."""
    result, kinds = fine_run
    s = step_counts(result)
    assert (s["held_steps [1]"], s["launch_substeps [1]"]) == (kinds["held"], kinds["launch"])
    assert s["held_steps [1]"] > 100 and 0 < s["launch_substeps [1]"] < LAUNCH_SUBSTEPS
    assert s["steps [1]"] == s["held_steps [1]"] + s["launch_substeps [1]"] + kinds["grid"]


def test_a_result_without_the_masters_counts_counts_only_its_steps():
    """A result made elsewhere (``step_counts`` None): its steps from the trace, the kinds unknown (None),
    not guessed from the time differences; the scenario's held step if below the communication step."""
    trace = {"time": np.array([0.0, 0.5, 1.0, 1.02])}
    result = TransitResult(load_scenario("gas_surge"), trace, 1.0, False, float("nan"), 0.1, 0.0, 0.5)
    assert step_counts(result) == {"steps [1]": 3, "held_step [s]": 0.02, "held_steps [1]": None,
                                   "launch_substeps [1]": None}


def test_the_last_sub_step_before_the_stop_time_ends_on_it_not_a_rounding_short(fine_run):
    """The launch sub-steps and held steps of :func:`fine_run` add up to 0.6399999999999847 s. Before: the master
    then stepped the FMUs by the 1.5e-14 s left to the stop time (1,001 steps, the last counted as held). Now
    the held step that would end there ends on the stop time: 1,000 steps of 0.00064 s, none shorter than
    ``STEP_SNAP h``, the counts adding up, and the run ending on the stop time exactly."""
    result, kinds = fine_run
    t, h = result.trace["time"], result.step
    assert t[-1] == FINE_STEP and np.diff(t).min() >= STEP_SNAP * h
    assert np.allclose(np.diff(t), h / LAUNCH_SUBSTEPS, rtol=1e-9, atol=0.0)
    counts = result.step_counts
    assert counts.steps == len(t) - 1 == 1000 == counts.held + counts.launch + kinds["grid"]


def _walk(h: float, t_stop: float, held: float | None, launch_until: float) -> np.ndarray:
    """The communication points :func:`master._next_time` gives from 0 to ``t_stop`` [s]: launch sub-steps
    below ``launch_until`` [s] (inside the first step), then steps of ``held`` [s] (``None``: on the grid)."""
    t = [0.0]
    while t[-1] < t_stop:
        t.append(master._next_time(t[-1], h, t_stop, t[-1] < min(h, launch_until), held))
    return np.array(t)


@pytest.mark.parametrize(("h", "t_stop", "held", "launch_until"), [
    (0.3, 0.9, None, 0.0),  # 3 * 0.3 = 0.8999999999999999: before, a last step of 1.1e-16 s
    (0.3, 1.8, None, 0.0),  # 6 * 0.3: 2.2e-16 s
    (FINE_STEP, FINE_STEP, FINE_STEP / LAUNCH_SUBSTEPS, 0.0455),  # fine_run's steps: 1.5e-14 s
    (2.5, 2.5, 2.5 / LAUNCH_SUBSTEPS, 0.0),  # held steps of 2.5 s / 1000 from 0 s: 4.2e-14 s
    (2.5, 2.5, 2.5 / LAUNCH_SUBSTEPS, 2.06),  # launch sub-steps of 1 ms, growing past 1 s, then held steps
    (200.0, 400.0, None, 150.0),  # launch sub-steps growing up to 150 s, then the grid
    (0.5, 22.52, 0.02, 0.0),  # held steps from 0 s: 3.9e-13 s
    (1.0, 3.0, 0.1, 0.0),
])
def test_no_step_leaves_a_remainder_shorter_than_step_snap(h, t_stop, held, launch_until):
    """Every step at least ``STEP_SNAP h`` long and at most ``STEP_SNAP h`` longer than its kind's length
    (the sub-step, the held step, the grid step), none crossing a grid point, the last ending on ``t_stop``."""
    t = _walk(h, t_stop, held, launch_until)
    dt, snap = np.diff(t), STEP_SNAP * h
    assert t[-1] == t_stop and dt.min() >= snap
    assert dt.max() <= (h if held is None else max(held, h / LAUNCH_SUBSTEPS)) + snap
    assert np.all(np.floor(t[:-1] / h + STEP_SNAP) == np.floor(t[1:] / h - STEP_SNAP))  # within one grid step


def test_a_held_step_not_below_the_step_is_none_and_no_step_counts_as_held(fmu_dir):
    """gas_surge (held_step 0.02 s) at 0.02 s steps: every step is a grid step as short as the held step, so
    there is no held step (before: all 250 steps after the launch counted as held, held_step 0.02 s)."""
    res = run_scenario(load_scenario("gas_surge"), step=0.02, stop_time=5.0, fmu_dir=fmu_dir)
    s = step_counts(res)
    assert s["held_step [s]"] is None and s["held_steps [1]"] == 0
    assert s["launch_substeps [1]"] == LAUNCH_SUBSTEPS and s["steps [1]"] == LAUNCH_SUBSTEPS + round(5.0 / 0.02) - 1
    trace = {"time": res.trace["time"]}  # the same for a result without the master's counts
    bare = TransitResult(res.scenario, trace, 1.0, False, float("nan"), 0.1, 0.0, 0.02)
    assert step_counts(bare)["held_step [s]"] is None
