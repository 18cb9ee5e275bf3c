"""The launch sub-steps are bounded in absolute terms (``master.launch_substep``): a step of 1 s or more takes
the same 1 ms sub-steps over the first second, so a launch that ends within it does not depend on the step."""

import json
import math

import numpy as np
import pytest

from pig_transit import master
from pig_transit.cli import main
from pig_transit.config import load_scenario
from pig_transit.master import LAUNCH_SPAN, LAUNCH_SUBSTEPS, launch_substep, run_scenario
from pig_transit.report import summarise

SAME_SUBSTEPS = 1e-12
"""Relative tolerance [1] of a launch figure between two runs that take the same launch sub-steps: rounding."""


def _launch(tmp_path, capsys, step: str) -> tuple[dict, str]:
    """``pig-transit run paper_water --step STEP``: the summary's launch figures and the printed launch line."""
    out = tmp_path / f"step-{step}"
    assert main(["run", "paper_water", "--step", step, "--out", str(out), "--no-plots"]) == 0
    (line,) = [x for x in capsys.readouterr().out.splitlines() if x.startswith("  launch from ")]
    return json.loads((out / "summary.json").read_text())["launch"], line


def test_the_launch_figures_are_the_same_at_step_1_and_step_200(cache, tmp_path, capsys):
    """Before: at ``--step 200`` one launch sub-step of 0.2 s, 95 % of the steady speed 'after 0.19 s' against
    0.0455 s at 1 s. Now both take 1 ms sub-steps up to the launch's end: the same figures to rounding."""
    one, line_one = _launch(tmp_path, capsys, "1")
    coarse, line_coarse = _launch(tmp_path, capsys, "200")
    t95 = "time_to_95_percent_of_steady_speed [s]"
    assert 0.04 < one[t95] < 0.05 and "after 0.0455 s" in line_one
    for key in (t95, "peak_acceleration [m/s2]", "peak_pressure_drop [Pa]"):
        assert coarse[key] == pytest.approx(one[key], rel=SAME_SUBSTEPS), key
    assert line_coarse == line_one


def _walk(h: float) -> np.ndarray:
    """The communication points of a launch that lasts the whole first step ``h`` [s] (:func:`master._next_time`)."""
    t = [0.0]
    while t[-1] < h:
        t.append(master._next_time(t[-1], h, h, True))
    return np.array(t)


@pytest.mark.parametrize("h", [0.02, 0.64, 1.0])
def test_a_step_up_to_the_span_is_split_into_a_thousand_equal_sub_steps(h):
    t = _walk(h)
    assert len(t) - 1 == LAUNCH_SUBSTEPS and t[-1] == h
    assert np.allclose(np.diff(t), h / LAUNCH_SUBSTEPS, rtol=1e-9, atol=0.0)


@pytest.mark.parametrize("h", [2.5, 200.0, 1e5])
def test_a_longer_step_takes_1_ms_over_the_first_second_then_a_thousandth_of_the_time(h):
    """1 ms sub-steps up to ``LAUNCH_SPAN``; then each the time since launch over ``LAUNCH_SUBSTEPS`` (0.1 %
    longer than the one before), at most ``h / LAUNCH_SUBSTEPS``: a count logarithmic in ``h``, not 1000 h / 1 s
    (200,000 at 200 s)."""
    t = _walk(h)
    dt = np.diff(t)
    first = LAUNCH_SUBSTEPS
    assert np.allclose(dt[:first], LAUNCH_SPAN / LAUNCH_SUBSTEPS, rtol=1e-9, atol=0.0)
    assert t[first] == pytest.approx(LAUNCH_SPAN, rel=1e-9)
    assert np.allclose(dt[first:-1], t[first:-2] / LAUNCH_SUBSTEPS, rtol=1e-9, atol=0.0)
    assert dt.max() <= h / LAUNCH_SUBSTEPS and t[-1] == h
    growth = math.log(h / LAUNCH_SPAN) / math.log1p(1.0 / LAUNCH_SUBSTEPS)  # sub-steps from 1 s to h
    assert first + growth <= len(dt) <= first + growth + 2
    assert launch_substep(0.0, h) == launch_substep(LAUNCH_SPAN, h) == LAUNCH_SPAN / LAUNCH_SUBSTEPS


def test_below_the_span_the_launch_figures_move_with_the_step(fmu_dir):
    """What README says the fix leaves: speed_control's 0.17 s launch outlasts a 0.1 s first step and goes on in
    0.1 s steps; its time to 95 % of the steady speed is 0.167 s at its 1 s step and 0.176 s at 0.1 s. Its peak
    launch drop, the launch instant's (``tests/test_launch_convergence.py``), is 1491.2 kPa at both."""
    sc = load_scenario("speed_control")
    runs = {h: summarise(run_scenario(sc, step=h, stop_time=5.0, fmu_dir=fmu_dir))["launch"] for h in (1.0, 0.1)}
    assert runs[0.1]["time_to_95_percent_of_steady_speed [s]"] > 0.1
    t95 = {h: f"{la['time_to_95_percent_of_steady_speed [s]']:.3f}" for h, la in runs.items()}
    assert t95 == {1.0: "0.167", 0.1: "0.176"}
    drops = {h: f"{la['peak_pressure_drop [Pa]'] / 1e3:.1f}" for h, la in runs.items()}
    assert drops == {1.0: "1491.2", 0.1: "1491.2"}
