"""Bundled scenarios end to end, scenario-file validation, and the run command."""

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest

from pig_model import load_map
from pig_model.steady import steady_speed
from pig_transit.config import BUNDLED_SCENARIOS, TABLE_KEYS, ScenarioError, load_scenario
from pig_transit.master import run_scenario
from pig_transit.report import summarise

SHORT = {"crude_trunkline": 1500.0, "speed_control": 1500.0, "liquid_surge": 4000.0}  # long runs shortened for CI [s]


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
    assert s["distance [m]"] > 0 and s["wall_time [s]"] > 0
    if name not in SHORT:
        assert s["arrived"]


@pytest.mark.parametrize(("name", "medium"), [("paper_water", "water"), ("paper_crude", "crude_oil")])
def test_flat_line_speed_equals_steady_solver(runs, name, medium):
    res, _ = runs[name]
    v = res.trace["speed"][res.trace["time"] > 5.0][:-1]  # after launch, before arrival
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
    assert t_arrival == pytest.approx(s["arrival_time [s]"], rel=2e-3)
    assert s["mean_speed [m/s]"] == pytest.approx(res.line_length / s["arrival_time [s]"], rel=1e-12)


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
    assert len(s["stalls"]) == 1
    event = s["stalls"][0]
    assert 5000.0 < event["position [m]"] < 8000.0  # the 15 % climb
    assert 2600.0 < event["start_time [s]"] < 3300.0  # during the flow dip
    assert s["arrived"] and s["min_speed [m/s]"] == 0.0


def test_default_trunkline_is_sized_for_two_metres_per_second(runs):
    res, s = runs["crude_trunkline"]
    assert abs(res.trace["speed"][-1] - 2.0) < 0.05
    assert 0.1 < s["initial_bypass_diameter [m]"] < 0.5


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
    (("bypass_diameter = 0.3", "bypass_diameter = 'wide'"), r"pig.bypass_diameter = 'wide': must be a number \[m\]$"),
    (("bypass_diameter = 0.3", "bypass_diameter = -0.3"),
     r"pig.bypass_diameter = -0.3 m: must be finite and >= 0.001 and < the bore 0.9868 m of pig.map 'water'$"),
    (("bypass_diameter = 0.3", "bypass_diameter = 0.9868"),  # the bore itself: no PIG body left
     r"pig.bypass_diameter = 0.9868 m: must be finite and >= 0.001 and < the bore 0.9868 m of pig.map 'water'$"),
    (("stop_time = 100.0", "stop_time = 100.0\nstep = 0"),  # as written: 0, not 0.0
     r"run.step = 0 s: must be finite and > 0.0 and <= the stop time 100.0 s \(run.stop_time\)$"),
    (("fluid = \"water\"", "fluid = \"honey\""), r"pipeline.fluid = 'honey': must be one of water, crude_oil"),
    (("[run]", "[running]"), r"unknown table \[running\]"),
    (("[run]", "[sweep]\n[run]"),
     r"unknown table \[sweep\]; allowed: .*; a sweep file: run it with 'pig-transit sweep'$"),
    (("bypass_diameter = 0.3", "bypass_diameter = 0.3\ntarget_speed = 2.0"), r"needs exactly one of bypass_diameter"),
    (("points = [[0.0, 2.0]]", "points = [[0.0, 2.0], [0.0, 3.0]]"), r"times \[s\] must be strictly ascending"),
    (("[run]", "[run]\nspeed_window = [4, 1]"), r"run.speed_window = \[4, 1\]: must be \[low, high\]"),
    (("[pig]", "[pig]\nmass = true"), r"pig.mass = True: must be a number \[kg\]$"),
    (("[pig]", "[pig]\nmass = nan"), r"pig.mass = nan kg: must be finite and >= 1.0 and <= 100000.0$"),
    (("[pig]", "[pig]\nmass = [1500]"), r"pig.mass = \[1500\]: must be a number \[kg\]$"),
    (("stop_time = 100.0", "stop_time = inf"), r"run.stop_time = inf s: must be finite and > 0.0$"),
    (("stop_time = 100.0", "stop_time = -inf"), r"run.stop_time = -inf s: must be finite and > 0.0$"),
    (("stop_time = 100.0", "stop_time = 100.0\n["), r"not valid TOML"),
])
def test_bad_scenario_files(tmp_path, edit, match):
    with pytest.raises(ScenarioError, match=match):
        load_scenario(_write(tmp_path, BASE.replace(*edit)))


OWN_STOP = f"the stop time 600.0 s ({load_scenario('paper_water').path}: run.stop_time)"
"""How a refusal names paper_water's own stop time (tests/test_run_times.py: every way a time is named)."""


@pytest.mark.parametrize(("times", "message"), [
    ({"step": 0}, f"step = 0 s: must be finite and > 0.0 and <= {OWN_STOP}"),  # as written: 0, not 0.0
    ({"step": 100.0, "stop_time": 50.0}, "step = 100.0 s: must be finite and > 0.0 and <= the stop time 50.0 s "
                                         "(stop_time)"),
    ({"step": float("nan")}, f"step = nan s: must be finite and > 0.0 and <= {OWN_STOP}"),
    ({"stop_time": float("inf")}, "stop_time = inf s: must be finite and > 0.0"),
    ({"stop_time": -1, "step": float("nan")}, "stop_time = -1 s: must be finite and > 0.0"),
    ({"step": "1"}, "step = '1': must be a number [s]"),
])
def test_a_step_or_stop_time_given_for_a_run_is_checked_as_the_scenarios_run_step(times, message, tmp_path):
    """``run_scenario(step=, stop_time=)`` by the bounds of ``run.step`` and ``run.stop_time``
    (``RUN_TIME_BOUNDS``), before any FMU is made. Before: ``step = 0.0 s: must be finite and > 0`` and
    ``step = 100.0 s: must not exceed the stop time 50.0 s``; a string a ``ValueError`` from ``float``."""
    scenario = load_scenario("paper_water")
    assert scenario.run.stop_time == 600.0
    with pytest.raises(ScenarioError) as info:
        run_scenario(scenario, fmu_dir=tmp_path, **times)
    assert str(info.value) == message


@pytest.mark.parametrize(("key", "edit"), [
    ("pipeline.profile", ('profile = "study_line"', 'profile = "no_such_line.csv"')),
    ("pig.map", ("[pig]", '[pig]\nmap = "no_such_map.csv"')),
])
def test_a_missing_data_file_is_named_with_its_key(tmp_path, key, edit):
    """A profile or map that is not bundled and not a file is refused on loading, naming the scenario file and
    the key, before any FMU is started."""
    assert edit[0] in BASE
    name = edit[1].split('"')[-2]
    with pytest.raises(ScenarioError) as err:
        load_scenario(_write(tmp_path, BASE.replace(*edit)))
    text = str(err.value)
    assert text.startswith(f"{tmp_path / 'bad.toml'}: {key} = {name!r}: not one of the bundled "), text
    assert text.endswith(f", and {tmp_path / name}: no such file"), text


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
    printed = capsys.readouterr()
    assert "arrived after" in printed.out
    assert "building the FMUs (PigTransit, PipelineFlow" in printed.err and str(tmp_path / "cache") in printed.err
    header = (out / "trace.csv").read_text().splitlines()[0].split(",")
    assert header[:3] == ["time [s]", "position [m]", "speed [m/s]"]
    for col in ("bypass_diameter [m]", "pressure_upstream [Pa]", "pressure_downstream [Pa]", "receiver_pressure [Pa]",
                "elevation [m]", "out_of_map [1]", "acceleration [m/s2]"):
        assert col in header
    summary = json.loads((out / "summary.json").read_text())
    assert summary["schema"] == "pig-transit transit summary" and summary["schema_version"] == 3
    assert summary["complete"] is True and not (out / "INCOMPLETE").exists()
    for key in ("arrival_time [s]", "distance [m]", "mean_speed [m/s]", "min_speed [m/s]", "max_speed [m/s]",
                "fraction_in_speed_window [1]", "stalls", "max_pressure_drop [Pa]", "wall_time [s]", "launch"):
        assert key in summary
    for png in ("speed_profile.png", "speed_time.png", "position.png", "hydraulics.png"):
        assert (out / png).stat().st_size > 20_000
    assert not list(out.glob(".*.part-*"))  # no temporary file left
    assert main(["run", "no_such_scenario", "--quiet"]) == 2


def test_fmu_refusal_is_reported_with_the_fmu_log(tmp_path, fmu_dir):
    from pig_transit.master import FmuRefusalError, SimulationError

    sc = load_scenario(_write(tmp_path, BASE))
    # a profile the loader would refuse (below), given past it: the line FMU refuses it at its start
    sc = dataclasses.replace(sc, pipeline=dataclasses.replace(sc.pipeline, profile=str(tmp_path / "no_such_line.csv")))
    with pytest.raises(FmuRefusalError, match=r"^PipelineFlow refused the scenario: .*no_such_line.csv") as err:
        run_scenario(sc, fmu_dir=fmu_dir)
    assert isinstance(err.value, SimulationError)  # a refusal is a SimulationError too, as before its own type
    # the FMU's reason alone, without pythonfmu's line for the same refusal
    assert str(err.value).endswith("every step will be discarded"), str(err.value)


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


def test_unknown_key_message_lists_every_allowed_key(tmp_path):
    # before: "allowed in [run]: step, stop_time" (only the keys already read)
    text = BASE.replace("stop_time = 100.0", "stop_time = 100.0\nspeed_windw = [0.5, 4.0]")
    with pytest.raises(ScenarioError, match=r"unknown key run.speed_windw; allowed in \[run\]: "
                                            r"stop_time, step, speed_window, held_step$"):
        load_scenario(_write(tmp_path, text))
    with pytest.raises(ScenarioError) as exc:
        load_scenario(_write(tmp_path, BASE.replace("[pig]", "[pig]\ncolour = 'red'")))
    for key in TABLE_KEYS["pig"]:
        assert key in str(exc.value)


@pytest.mark.parametrize(("text", "match"), [
    ("x = [" + "1," * 140_000 + "]\n", r"bad.toml: larger than 262144 bytes, the limit for a scenario file"),
    ("a" + ".a" * 100_000 + " = 1\n", r"bad.toml: a dotted key of 100001 parts: keys nest at most 16 levels"),
    ("[a" + ".a" * 40 + "]\n", r"bad.toml: a dotted key of 41 parts"),
    ("x = " + "[" * 5000 + "]" * 5000 + "\n", r"bad.toml: arrays or inline tables nested too deeply"),
    ("x = {" * 3000 + "}" * 3000 + "\n", r"bad.toml: (arrays or inline tables nested too deeply|not valid TOML)"),
    ("[run]\nstop_time = 1e3\nstop_time = 2e3\n", r"bad.toml: not valid TOML \(.*line 3"),
])
def test_hostile_scenario_files_are_refused_quickly(tmp_path, text, match):
    """Before: 100,000-level dotted keys hung the parser, deep nesting gave a bare RecursionError."""
    import time

    t0 = time.perf_counter()
    with pytest.raises(ScenarioError, match=match):
        load_scenario(_write(tmp_path, text))
    assert time.perf_counter() - t0 < 2.0  # refused before the parser's quadratic work


def test_every_bundled_scenario_launches_from_rest(runs):
    for name in BUNDLED_SCENARIOS:
        res, s = runs[name]
        assert res.trace["speed"][0] == 0.0 and s["launch"]["initial_speed [m/s]"] == 0.0


def test_launch_is_reported_apart_from_the_run(runs):
    """Before: 'max pressure drop' was the t = 0 launch sample, 791.5 kPa for crude_trunkline."""
    res, s = runs["crude_trunkline"]
    la = s["launch"]
    tr = res.trace
    assert la["peak_pressure_drop [Pa]"] == tr["pressure_drop"][0] > 5e5  # the launch spike
    assert s["max_pressure_drop [Pa]"] < 1e5  # the running drop, about 43 kPa
    t95 = la["time_to_95_percent_of_steady_speed [s]"]
    assert 0.0 < t95 < 1.0
    # the speed crosses 95 % of the steady speed at t95, resolved by the launch sub-steps (h / 1000)
    v95 = 0.95 * la["steady_speed [m/s]"]
    before, after = tr["time"] < t95, tr["time"] > t95
    assert np.all(tr["speed"][before] < v95) and tr["speed"][after][0] >= v95
    assert np.diff(tr["time"][tr["time"] <= t95 + 1e-3]).max() <= 1e-3 + 1e-12


def test_steady_launch_starts_at_the_equilibrium(tmp_path, fmu_dir):
    text = BASE.replace("bypass_diameter = 0.3", "bypass_diameter = 0.3\ninitial_speed = \"steady\"")
    sc = load_scenario(_write(tmp_path, text))
    res = run_scenario(sc, fmu_dir=fmu_dir)
    s = summarise(res)
    expect = steady_speed(load_map("water"), 0.3, res.trace["fluid_velocity"][0]).speed
    assert res.trace["speed"][0] == pytest.approx(expect, rel=1e-9)
    assert s["launch"]["time_to_95_percent_of_steady_speed [s]"] == 0.0
    # no launch spike: the launch drop is the running drop
    assert s["launch"]["peak_pressure_drop [Pa]"] == pytest.approx(s["max_pressure_drop [Pa]"], rel=1e-6)
    with pytest.raises(ScenarioError, match=r"pig.initial_speed = 'fast': must be one of steady"):
        load_scenario(_write(tmp_path, BASE.replace("bypass_diameter = 0.3",
                                                    "bypass_diameter = 0.3\ninitial_speed = 'fast'")))


def test_stall_report_matches_the_trace(runs):
    """hilly_stall: each stall's start, duration, restart time and position, read off the speed column."""
    res, s = runs["hilly_stall"]
    tr = res.trace
    t, v, x = tr["time"], tr["speed"], tr["position"]
    at_rest = v == 0.0
    k0 = int(np.flatnonzero(at_rest[1:] & (x[1:] > 0))[0]) + 1  # first rest after the launch
    k1 = k0 + int(np.flatnonzero(~at_rest[k0:])[0])  # first motion after it
    (e,) = s["stalls"]
    assert e["start_time [s]"] == t[k0] and e["position [m]"] == x[k0]
    assert e["restart_time [s]"] == t[k1] and e["restart_position [m]"] == x[k1 - 1] == x[k0] < x[k1]
    assert e["duration [s]"] == t[k1] - t[k0]
    assert 600.0 < e["duration [s]"] < 630.0  # the 615 s stall through the flow dip
    assert e["pressure_behind_pig_at_restart [Pa]"] == tr["pressure_upstream"][k1]
    assert s["total_stall_time [s]"] == e["duration [s]"]


def test_pressures_either_side_of_the_pig(runs):
    """Rigid column, one bore: p_up - p_down is the drop the line held; at launch p_up is the inlet pressure."""
    from pig_model.forces import GRAVITY
    from pig_model.profile import load_profile

    res, _ = runs["hilly_stall"]
    tr = res.trace
    held = np.concatenate([[0.0], tr["pressure_drop"][:-1]])
    assert np.allclose(tr["pressure_upstream"] - tr["pressure_downstream"], held, rtol=0, atol=1e-6)
    assert tr["pressure_upstream"][0] == pytest.approx(tr["inlet_pressure"][0], rel=1e-12)
    # at the receiver only the elevation of the line's end and nothing of the losses remain
    prof = load_profile("hilly_stall")
    k = len(tr["time"]) - 1
    rho = res.scenario.pipeline.density
    expect = tr["receiver_pressure"][k] + rho * GRAVITY * (prof.elevation[-1] - tr["elevation"][k])
    assert tr["pressure_downstream"][k] == pytest.approx(expect, abs=1.0)
    assert tr["elevation"][0] == prof.elevation[0]


def test_progress_is_a_callback_after_every_step(fmu_dir):
    calls = []
    res = run_scenario(load_scenario("paper_water"), fmu_dir=fmu_dir, progress=lambda t, x: calls.append((t, x)))
    tr = res.trace
    assert len(calls) == len(tr["time"]) - 1  # every step, none for the launch row
    assert calls[-1] == (tr["time"][-1], tr["position"][-1])


@pytest.mark.parametrize(("limits", "value", "shown"), [((0.0, None), -1.0, "[0, inf]"),
                                                         ((None, 1.0), 2.0, "[-inf, 1]")])
def test_schedule_value_beyond_a_single_bound_is_refused_naming_the_range(tmp_path, limits, value, shown):
    """A schedule checked against one bound only: the message shows the open side as infinite (it raised a
    TypeError formatting ``None``)."""
    from pig_transit.config import _schedule_points, _Table

    table = _Table(tmp_path / "s.toml", "pipeline.flow_schedule", {"points": [[0.0, 0.5], [1.0, value]]})
    with pytest.raises(ScenarioError, match=rf"s.toml: pipeline.flow_schedule.points: value {value!r} outside "
                                            + shown.replace("[", r"\[").replace("]", r"\]") + "$"):
        _schedule_points(table, "points", *limits)
