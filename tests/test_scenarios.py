"""Bundled scenarios end to end, scenario-file validation, and the run command."""

import json
from pathlib import Path

import numpy as np
import pytest

from pig_model import load_map
from pig_model.steady import steady_speed
from pig_transit.config import BUNDLED_SCENARIOS, ScenarioError, load_scenario
from pig_transit.master import run_scenario
from pig_transit.report import summarise

SHORT = {"crude_trunkline": 1500.0, "speed_control": 1500.0}  # long runs shortened for CI [s]


@pytest.fixture(scope="module")
def runs(fmu_dir):
    out = {}
    for name in BUNDLED_SCENARIOS:
        sc = load_scenario(name)
        res = run_scenario(sc, stop_time=SHORT.get(name), fmu_dir=fmu_dir, progress=False)
        out[name] = (res, summarise(res))
    return out


@pytest.mark.parametrize("name", BUNDLED_SCENARIOS)
def test_every_bundled_scenario_runs(runs, name):
    res, s = runs[name]
    for col, values in res.trace.items():
        assert np.all(np.isfinite(values)), col
    assert s["distance_m"] > 0 and s["wall_time_s"] > 0
    if name not in SHORT:
        assert s["arrived"]


@pytest.mark.parametrize(("name", "medium"), [("paper_water", "water"), ("paper_crude", "crude_oil")])
def test_flat_line_speed_equals_steady_solver(runs, name, medium):
    res, _ = runs[name]
    v = res.trace["speed"][5:-1]  # after launch, before arrival
    expect = steady_speed(load_map(medium), 0.3, 2.8).speed
    assert np.max(np.abs(v - expect)) < 1e-6


@pytest.mark.parametrize("name", ["paper_water", "hilly_stall"])
def test_arrival_time_is_the_integral_of_speed(runs, name):
    res, s = runs[name]
    t, v = res.trace["time"], res.trace["speed"]
    # distance covered by t_k, by the trapezoidal rule on the traced speed
    covered = np.concatenate([[0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) * np.diff(t))])
    k = len(t) - 2  # the last sample before arrival
    t_arrival = t[k] + (res.line_length - covered[k]) / v[k]
    assert t_arrival == pytest.approx(s["arrival_time_s"], rel=2e-3)
    assert s["mean_speed_m_s"] == pytest.approx(res.line_length / s["arrival_time_s"], rel=1e-12)


def test_controller_holds_the_set_point(runs):
    res, _ = runs["speed_control"]
    t, v, d = res.trace["time"], res.trace["speed"], res.trace["bypass_diameter"]
    settled = t > 300.0
    assert np.all(np.abs(v[settled] - 2.0) <= 0.1)
    assert np.all((d >= 0.05) & (d <= 0.5))
    # the valve opened beyond the launch setting: a 3.5 m/s line needs a larger hole for 2 m/s
    assert d[-1] > 0.3


def test_stall_reported_on_the_hill(runs):
    _res, s = runs["hilly_stall"]
    assert len(s["stall_events"]) == 1
    event = s["stall_events"][0]
    assert 5000.0 < event["position_m"] < 8000.0  # the 15 % climb
    assert 2600.0 < event["time_s"] < 3300.0  # during the flow dip
    assert s["arrived"] and s["min_speed_m_s"] == 0.0


def test_default_trunkline_is_sized_for_two_metres_per_second(runs):
    res, s = runs["crude_trunkline"]
    assert abs(res.trace["speed"][-1] - 2.0) < 0.05
    assert 0.1 < s["initial_bypass_diameter_m"] < 0.5


def _write(tmp_path, text):
    p = tmp_path / "bad.toml"
    p.write_text(text)
    return p


BASE = """
[pipeline]
profile = "study_line"
fluid = "water"
[pipeline.flow_schedule]
points = [[0.0, 2.0]]
[pig]
bypass_diameter = 0.3
[run]
stop_time = 100.0
"""


@pytest.mark.parametrize(("edit", "match"), [
    (("[pig]", "[pig]\ncolour = 'red'"), r"bad.toml: unknown key pig.colour; allowed in \[pig\]"),
    (("bypass_diameter = 0.3", "bypass_diameter = 'wide'"), r"pig.bypass_diameter = 'wide': must be a number \[m\]"),
    (("bypass_diameter = 0.3", "bypass_diameter = -0.3"), r"pig.bypass_diameter = -0.3: must be finite and > 0"),
    (("stop_time = 100.0", "stop_time = 100.0\nstep = 0"), r"run.step = 0.0: must be finite and > 0"),
    (("fluid = \"water\"", "fluid = \"honey\""), r"pipeline.fluid = 'honey': must be one of water, crude_oil"),
    (("[run]", "[running]"), r"unknown table \[running\]"),
    (("bypass_diameter = 0.3", "bypass_diameter = 0.3\ntarget_speed = 2.0"), r"needs exactly one of bypass_diameter"),
    (("points = [[0.0, 2.0]]", "points = [[0.0, 2.0], [0.0, 3.0]]"), r"times \[s\] must be strictly ascending"),
    (("[run]", "[run]\nspeed_window = [4, 1]"), r"run.speed_window = \[4, 1\]: must be \[low, high\]"),
    (("[pig]", "[pig]\nmass = true"), r"pig.mass = True: must be a number \[kg\]"),
    (("stop_time = 100.0", "stop_time = 100.0\n["), r"not valid TOML"),
])
def test_bad_scenario_files(tmp_path, edit, match):
    with pytest.raises(ScenarioError, match=match):
        load_scenario(_write(tmp_path, BASE.replace(*edit)))


def test_unknown_scenario_name():
    with pytest.raises(ScenarioError, match=r"scenario 'everest': not a bundled scenario"):
        load_scenario("everest")


def test_relative_paths_resolve_against_the_scenario_file(tmp_path):
    (tmp_path / "line.csv").write_text("distance [m],elevation [m]\n0,0\n500,5\n")
    sc = load_scenario(_write(tmp_path, BASE.replace('"study_line"', '"line.csv"')))
    assert Path(sc.pipeline.profile) == (tmp_path / "line.csv").resolve()


def test_run_command_writes_trace_summary_and_plots(tmp_path, fmu_dir, monkeypatch, capsys):
    from pig_transit.cli import main

    monkeypatch.setenv("PIG_TRANSIT_CACHE", str(tmp_path / "cache"))
    out = tmp_path / "out"
    assert main(["run", "paper_water", "--out", str(out), "--quiet"]) == 0
    printed = capsys.readouterr().out
    assert "arrived after" in printed
    header = (out / "trace.csv").read_text().splitlines()[0].split(",")
    assert header[:3] == ["time [s]", "position [m]", "speed [m/s]"] and "bypass_diameter [m]" in header
    summary = json.loads((out / "summary.json").read_text())
    for key in ("arrival_time_s", "distance_m", "mean_speed_m_s", "min_speed_m_s", "max_speed_m_s",
                "fraction_in_speed_window", "stall_events", "max_pressure_drop_pa", "wall_time_s"):
        assert key in summary
    for png in ("speed_profile.png", "position.png", "hydraulics.png"):
        assert (out / png).stat().st_size > 20_000
    assert main(["run", "no_such_scenario", "--quiet"]) == 2


def test_fmu_refusal_is_reported_with_the_fmu_log(tmp_path, fmu_dir):
    from pig_transit.master import SimulationError

    sc = load_scenario(_write(tmp_path, BASE.replace('"study_line"', '"no_such_line.csv"')))
    with pytest.raises(SimulationError, match=r"PipelineFlow refused the scenario: .*no_such_line.csv"):
        run_scenario(sc, fmu_dir=fmu_dir)


def test_pig_inputs_are_the_line_outputs_one_step_earlier(runs):
    """Jacobi coupling by name: over step k the PIG holds the line's outputs at sample k - 1."""
    from pig_model.profile import load_profile
    from pig_transit.master import TRACE_COLUMNS

    res, _ = runs["hilly_stall"]
    tr = res.trace
    assert [n for n, _ in TRACE_COLUMNS] == list(tr)
    bore = load_profile("hilly_stall").bore(0.0)
    u_line = tr["flow_rate"] / (np.pi * bore**2 / 4.0)
    assert np.allclose(tr["fluid_velocity"][1:], u_line[:-1], rtol=1e-12, atol=0.0)
    prof = load_profile("hilly_stall")
    # the line's output at k - 1 is at the position it held over step k - 1, the PIG's at k - 2
    slope = np.array([prof.inclination(x) for x in tr["position"][:-2]])
    assert np.allclose(tr["inclination"][2:], slope, rtol=0.0, atol=1e-12)
