"""The printed summary says what each figure is: the mean speed is the whole run's (distance over elapsed time,
launch included), the min and max the run's after the launch; the steps line counts each kind of step, none
said to be a length it is not."""

import re
from pathlib import Path

import numpy as np
import pytest

from pig_transit.config import load_scenario
from pig_transit.master import LAUNCH_SUBSTEPS, STEP_SNAP, run_scenario
from pig_transit.report import format_summary, summarise

README = Path(__file__).resolve().parents[1] / "README.md"
STEPS_LINE = re.compile(r"  (\d+) steps: (\d+) on the ([\d.]+) s grid and (\d+) launch sub-steps of ([\d.]+) s, in ")


@pytest.fixture(scope="module")
def paper_water(fmu_dir):
    """paper_water at its 1 s step: its run, summary and printed summary."""
    result = run_scenario(load_scenario("paper_water"), fmu_dir=fmu_dir)
    s = summarise(result)
    return result, s, format_summary(s)


def _line(text: str, start: str) -> str:
    (line,) = [x for x in text.splitlines() if x.startswith(start)]
    return line


def test_the_mean_speed_is_printed_as_the_whole_runs_not_after_the_launch(paper_water):
    """paper_water's mean speed (the launch from rest included) is below the slowest speed after the launch: the
    old line, 'after launch: speed mean 2.211, min 2.211, max ...', put it under 'after launch', which it is not
    (the review's run printed a mean of 19.405 under a min of 19.411 m/s). The mean stands before 'after
    launch:', named the whole run's; min and max after it."""
    _, s, text = paper_water
    mean, lo, hi = s["mean_speed [m/s]"], s["min_speed [m/s]"], s["max_speed [m/s]"]
    assert mean == pytest.approx(s["distance [m]"] / s["arrival_time [s]"], rel=1e-12)
    assert mean < lo <= hi  # so "after launch" is false of the mean
    whole, after = _line(text, "  speed mean ").split("after launch: ")
    assert whole == f"  speed mean {mean:.3f} m/s (whole run: distance over elapsed time); "
    assert after.startswith(f"min {lo:.3f}, max {hi:.3f} m/s; ") and "mean" not in after


def test_the_steps_line_counts_the_grid_steps_and_the_launch_sub_steps_apart(paper_water):
    """Before: '499 steps of 1.0 s, of them 46 launch sub-steps of 0.001 s' (453 were 1 s steps). Each count
    against the trace: the launch sub-steps are the first steps, 1 ms each; every other step ends on the 1 s grid."""
    result, s, text = paper_water
    (found,) = [m for m in map(STEPS_LINE.match, text.splitlines()) if m]
    n, grid, launch = (int(found[k]) for k in (1, 2, 4))
    h, sub = float(found[3]), float(found[5])
    t = result.trace["time"]
    assert h == result.step == 1.0 and sub == h / LAUNCH_SUBSTEPS
    assert n == len(t) - 1 == grid + launch and launch == s["launch_substeps [1]"] > 0
    assert np.allclose(np.diff(t[:launch + 1]), sub, rtol=1e-9, atol=0.0)
    ends = t[launch + 1:] / h
    assert np.all(np.abs(ends - np.round(ends)) <= STEP_SNAP) and len(ends) == grid


def test_without_the_masters_counts_the_steps_line_names_no_kind(paper_water):
    """A summary without the kinds (a result made elsewhere): its steps, at most the step long."""
    _, s, _ = paper_water
    bare = format_summary(s | {"held_steps [1]": None, "launch_substeps [1]": None})
    assert f"  {s['steps [1]']} steps of at most 1.0 s, in " in bare and "grid" not in bare


def test_the_readme_quotes_crude_trunklines_steps_line_as_printed(fmu_dir):
    """README's "Transit outputs" quotes the line; the review found '50307 steps of 1.0 s, of them 93 ...'."""
    s = summarise(run_scenario(load_scenario("crude_trunkline"), fmu_dir=fmu_dir))
    quote = "50307 steps: 50214 on the 1.0 s grid and 93 launch sub-steps of 0.001 s"
    assert f"  {quote}, in " in format_summary(s)
    assert f"`{quote}`" in " ".join(README.read_text(encoding="utf-8").split())
