"""The loader refuses, naming file, key, row and value, what an FMU refused only mid-run before.

* A bypass (a fixed one, or the valve's open limit ``d_max``, which bounds every opening) not below the force
  map's own bore (PigTransit compares it with at its start, and on a rigid line throughout) or, on a compressible
  line, not below a bore of the profile: there PigTransit takes the line's ``inner_diameter_at_pig`` as its bore
  and refused the step the PIG reached it (``check_inputs``: ``bypass_diameter = 0.72 m: must be below the pipe
  diameter 0.7 m``). The PIG may reach every row (reverse flow pushes it back to the launcher).
* A row of ``pipeline.flow_schedule.file`` outside the line FMU's bounds, read by the FMU's own reader.
* On a compressible line, a profile bore above ``limits.BORE_LIMIT`` (PigTransit's ``pipe_inner_diameter`` bound)
  or outside the bores its force map scales to (``ForceMap.check_bore``: ``pipe_inner_diameter = 0.6 m: must
  exceed the map's largest bypass diameter 0.65 m``).
"""

import dataclasses
import math
from importlib import resources
from pathlib import Path

import pytest
from scenario_edits import edited

from pig_model import limits
from pig_transit.config import (
    BUNDLED_SCENARIOS,
    Scenario,
    ScenarioError,
    load_scenario,
    read_scenario_data,
    scenario_from_data,
)
from pig_transit.master import SimulationError, run_scenario

SPOOL = "distance [m],elevation [m],inner_diameter [m]\n0,0,0.9868\n0.5,0,0.9868\n1.0,0,0.7\n30,0,0.7\n" \
        "31,0,0.9868\n300,0,0.9868\n"
"""A 300 m line with a 0.7 m spool from 1 to 30 m (line 4 of the file is its first row)."""


def _scenario(tmp_path: Path, name: str, edits: dict, files: dict | None = None) -> tuple[Path, dict]:
    """``(path, data)`` of the bundled scenario ``name`` as a file in ``tmp_path`` with ``edits`` (dotted key:
    value; ``None``: removed) and the data ``files`` (name: text) beside it."""
    for file, text in (files or {}).items():
        (tmp_path / file).write_text(text, encoding="utf-8")
    return tmp_path / f"{name}.toml", edited(name, edits)[1]


def _refusal(tmp_path: Path, name: str, edits: dict, files: dict | None = None) -> str:
    with pytest.raises(ScenarioError) as info:
        scenario_from_data(*_scenario(tmp_path, name, edits, files))
    return str(info.value)


def _spool(edits: dict) -> dict:
    """Edits of liquid_surge (a compressible line) onto :data:`SPOOL` (``spool.csv``) and ``edits``."""
    return {"pipeline.profile": "spool.csv", "pipeline.compressible.cells": 30, **edits}


@pytest.mark.parametrize("name", BUNDLED_SCENARIOS)
def test_every_bundled_scenario_loads(name):
    assert isinstance(load_scenario(name), Scenario)


def _gas_surge(edits: dict):
    """gas_surge with ``edits`` (dotted ``pig`` keys), validated at its own file (its profile is beside it)."""
    return scenario_from_data(*edited("gas_surge", edits))


def test_a_bypass_not_below_the_narrowest_bore_of_the_line_is_refused():
    """gas_surge's spool narrows its 0.9868 m bore to 0.9552 m at 4000.01 m (line 6 of its profile); a PIG launched
    beyond it is refused too: reverse flow can push it back to the launcher, through the spool."""
    path = read_scenario_data("gas_surge")[0]
    profile = str(path.parent / "gas_surge_profile.csv")
    message = (f"{path}: pig.bypass_diameter = 0.9552 m: must be finite and >= 0.001 and < the narrowest bore "
               f"0.9552 m of the line, at 4000.01 m (pipeline.profile {profile!r}, line 6)")
    for launch in ({}, {"pig.initial_position": 5000.0}):
        with pytest.raises(ScenarioError) as info:
            _gas_surge({"pig.bypass_diameter": 0.9552, **launch})
        assert str(info.value) == message
    below = math.nextafter(0.9552, 0.0)
    assert _gas_surge({"pig.bypass_diameter": below}).pig.bypass_diameter == below


def test_a_rigid_line_bounds_the_bypass_by_its_narrowest_bore_too(tmp_path):
    """PipelineFlow gives the PIG no bore (PigTransit compares the bypass with the map's 0.9868 m), but the PIG
    must still pass the 0.7 m spool: a wider hole is refused, naming the row."""
    files = {"spool.csv": SPOOL}
    spool = str(tmp_path / "spool.csv")
    path = tmp_path / "paper_water.toml"
    assert _refusal(tmp_path, "paper_water", {"pipeline.profile": "spool.csv", "pig.bypass_diameter": 0.72},
                    files) == (f"{path}: pig.bypass_diameter = 0.72 m: must be finite and >= 0.001 and < the "
                               f"narrowest bore 0.7 m of the line, at 1.0 m (pipeline.profile {spool!r}, line 4)")
    assert _refusal(tmp_path, "paper_water", {"pig.bypass_diameter": 0.9868}) == (
        f"{path}: pig.bypass_diameter = 0.9868 m: must be finite and >= 0.001 and < the bore 0.9868 m of pig.map "
        "'water'")
    below = math.nextafter(0.7, 0.0)
    edits = {"pipeline.profile": "spool.csv", "pig.bypass_diameter": below}
    assert scenario_from_data(*_scenario(tmp_path, "paper_water", edits, files)).pig.bypass_diameter == below


NARROW = "distance [m],elevation [m],inner_diameter [m]\n0,0,0.9868\n500,0,0.5\n1000,0,0.5\n"
"""A 1 km rigid line narrowing to 0.5 m (line 3 of the file): 200 m/s there is 39.27 m3/s."""


def test_a_rigid_lines_flow_schedule_stays_within_the_pigs_speed_bound_in_the_narrowest_bore(tmp_path):
    """PipelineFlow gives the PIG the flow over the area of the bore where it is, and PigTransit refuses a
    ``fluid_velocity`` above 200 m/s: 100 m3/s (within the line's own 100 m3/s) is 509 m/s in the 0.5 m bore."""
    top = 200.0 * math.pi / 4 * 0.5**2
    files = {"narrow.csv": NARROW, "q.csv": "time [s],flow_rate [m3/s]\n0,0.5\n5,100\n"}
    path, q = tmp_path / "paper_water.toml", tmp_path / "q.csv"
    within = f"+-{top:.6g} m3/s, 200 m/s (PigTransit's fluid_velocity) in the narrowest bore 0.5 m (pipeline.profile)"
    points = {"pipeline.profile": "narrow.csv", f"{SCHEDULE}.quantity": "flow_rate",
              f"{SCHEDULE}.points": [[0.0, 0.5], [5.0, 100.0]]}
    assert _refusal(tmp_path, "paper_water", points, files) == (
        f"{path}: {SCHEDULE}.points: value 100.0 outside [{-top:g}, {top:g}] m3/s: within {within}")
    edits = {"pipeline.profile": "narrow.csv", **_schedule_file("q.csv")}
    assert _refusal(tmp_path, "paper_water", edits) == (
        f"{path}: {SCHEDULE}.file: flow_schedule file {q}, line 3: flow_rate = 100.0 m3/s: must be within {within}")
    points[f"{SCHEDULE}.points"] = [[0.0, 0.5], [5.0, 39.0]]
    assert scenario_from_data(*_scenario(tmp_path, "paper_water", points)).pipeline.schedule[-1] == (5.0, 39.0)


def test_the_valves_open_limit_is_refused_where_an_opening_would_be(tmp_path):
    """Every opening the controller gives (the launch's too: the law's at the launch speed, above ``d_initial``
    for a PIG launched faster than its set-point) lies in [d_min, d_max]: d_max not below a bore is refused."""
    files = {"spool.csv": SPOOL}
    spool = str(tmp_path / "spool.csv")
    ctrl = {"pig.bypass_diameter": None, "pig.controller": {"set_point": 2.0, "d_min": 0.05, "d_max": 0.7}}
    path = tmp_path / "liquid_surge.toml"
    assert _refusal(tmp_path, "liquid_surge", _spool(ctrl), files) == (
        f"{path}: pig.controller.d_max = 0.7 m: must be finite and > 0.05 and < the narrowest bore 0.7 m of the "
        f"line, at 1.0 m (pipeline.profile {spool!r}, line 4)")
    ctrl["pig.controller"]["d_max"] = math.nextafter(0.7, 0.0)
    sc = scenario_from_data(*_scenario(tmp_path, "liquid_surge", _spool(ctrl), files))
    assert (sc.pig.controller.d_max, sc.pig.controller.d_initial) == (math.nextafter(0.7, 0.0), 0.3)
    path = tmp_path / "speed_control.toml"
    assert _refusal(tmp_path, "speed_control", {"pig.controller.d_max": 1.5}) == (
        f"{path}: pig.controller.d_max = 1.5 m: must be finite and > 0.05 and < the bore 0.9868 m of pig.map "
        "'crude_oil'")


def _small_map(tmp_path: Path) -> str:
    """The bundled water map's nodes up to d = 0.25 m, for a 0.45 m bore: it scales to bores in (0.25, 0.9] m."""
    rows = (Path(str(resources.files("pig_model") / "data")) / "water.csv").read_text(encoding="utf-8").splitlines()
    kept = ["# pipe_diameter [m]: 0.45" if r.startswith("# pipe_diameter") else r for r in rows
            if not (r[:1].isdigit() and float(r.split(",")[0]) > 0.25)]
    (tmp_path / "small.csv").write_text("\n".join(kept) + "\n", encoding="utf-8")
    return "small.csv"


def test_a_custom_maps_own_bore_bounds_the_bypass(tmp_path):
    """PigTransit compares the bypass with its map's bore (0.45 m for this map), not the bundled maps' 0.9868 m."""
    edits = {"pig.map": _small_map(tmp_path), "pig.bypass_diameter": 0.45}
    assert _refusal(tmp_path, "paper_water", edits) == (
        f"{tmp_path / 'paper_water.toml'}: pig.bypass_diameter = 0.45 m: must be finite and >= 0.001 and < the bore "
        f"0.45 m of pig.map {str(tmp_path / 'small.csv')!r}")
    edits["pig.bypass_diameter"] = 0.2
    assert scenario_from_data(*_scenario(tmp_path, "paper_water", edits)).pig.bypass_diameter == 0.2


@pytest.mark.parametrize(("bore", "line"), [(0.65, 4), (1.9736000000000002, 4)])
def test_a_bore_the_map_does_not_scale_to_is_refused(tmp_path, bore, line):
    """PigTransit scales the map to the local bore (``ForceMap.configure``): within 0.5 to 2 times its 0.9868 m
    and above its largest bypass diameter, 0.65 m."""
    files = {"spool.csv": SPOOL.replace("0.7", repr(bore))}
    spool = str(tmp_path / "spool.csv")
    rule = "exceed the map's largest bypass diameter 0.65 m" if bore < 1.0 else "be finite and >= 0.4934 and <= 1.9736"
    assert _refusal(tmp_path, "liquid_surge", _spool({}), files) == (
        f"{tmp_path / 'liquid_surge.toml'}: pipeline.profile {spool!r}, line {line}: inner_diameter = {bore!r} m: "
        f"must {rule} (the bores pig.map 'crude_oil' scales to: 0.5 to 2 times its bore 0.9868 m, "
        "pig_model.forcemap.BORE_RANGE)")
    for ok in (math.nextafter(0.65, 1.0), 1.9736):
        files = {"spool.csv": SPOOL.replace("0.7", repr(ok))}
        assert scenario_from_data(*_scenario(tmp_path, "liquid_surge", _spool({}), files))


def test_the_pig_fmu_refuses_mid_run_a_bore_its_map_does_not_scale_to(tmp_path, fmu_dir):
    """Without the loader's check, PigTransit refused the 0.6 m spool 1 m down the line: the bundled map's
    largest bypass diameter is 0.65 m."""
    files = {"spool.csv": SPOOL}
    sc = scenario_from_data(*_scenario(tmp_path, "liquid_surge", _spool({"pig.initial_speed": 3.0}),
                                       files))
    narrow = tmp_path / "narrow.csv"
    narrow.write_text(SPOOL.replace("0.7", "0.6"), encoding="utf-8")
    sc = dataclasses.replace(sc, pipeline=dataclasses.replace(sc.pipeline, profile=str(narrow)))
    with pytest.raises(SimulationError, match=r"PigTransit: step at t = [0-9.]+ s discarded: pipe_inner_diameter = "
                                              r"0\.6 m: must exceed the map's largest bypass diameter 0\.65 m$"):
        run_scenario(sc, stop_time=20.0, fmu_dir=fmu_dir, progress=False)


def test_the_loader_refuses_the_bypass_the_pig_fmu_refuses_mid_run(tmp_path, fmu_dir):
    """Without the loader's check, PigTransit refused a 0.72 m bypass at the 0.7 m spool 1 m down the line; a
    bypass just below the spool's bore passes it."""
    files = {"spool.csv": SPOOL}
    launch = {"pig.bypass_diameter": 0.2, "pig.initial_speed": 3.0}
    sc = scenario_from_data(*_scenario(tmp_path, "liquid_surge", _spool(launch), files))
    wide = dataclasses.replace(sc, pig=dataclasses.replace(sc.pig, bypass_diameter=0.72))
    with pytest.raises(SimulationError, match=r"PigTransit: step at t = [0-9.]+ s discarded: bypass_diameter = "
                                              r"0\.72 m: must be below the pipe diameter 0\.7 m$"):
        run_scenario(wide, stop_time=20.0, fmu_dir=fmu_dir, progress=False)
    assert "< the narrowest bore 0.7 m of the line, at 1.0 m" in _refusal(
        tmp_path, "liquid_surge", _spool({**launch, "pig.bypass_diameter": 0.72}), files)
    below = dataclasses.replace(sc, pig=dataclasses.replace(sc.pig, bypass_diameter=math.nextafter(0.7, 0.0)))
    assert max(run_scenario(below, stop_time=20.0, fmu_dir=fmu_dir, progress=False).trace["position"]) > 1.0


def test_a_profile_bore_above_the_bore_limit_is_refused(tmp_path):
    """PigTransit's ``pipe_inner_diameter`` is at most ``limits.BORE_LIMIT`` (10 m), wherever the PIG meets it: a row
    behind the launch too (reverse flow pushes it back); on a rigid line the PIG gets no bore."""
    wide = "distance [m],elevation [m],inner_diameter [m]\n0,0,0.9868\n100,0,12.5\n2000,0,0.9868\n"
    profile = str(tmp_path / "wide.csv")
    edits = {"pipeline.profile": "wide.csv"}
    path = tmp_path / "liquid_surge.toml"
    assert limits.BORE_LIMIT == 10.0
    message = (f"{path}: pipeline.profile {profile!r}, line 3: inner_diameter = 12.5 m: must be finite and >= 0.0 "
               "and <= 10.0")
    assert _refusal(tmp_path, "liquid_surge", edits, {"wide.csv": wide}) == message
    assert _refusal(tmp_path, "liquid_surge", {**edits, "pig.initial_position": 200.0}) == message
    assert load_scenario(_write_rigid(tmp_path, "wide.csv")).pipeline.profile == profile


def _write_rigid(tmp_path: Path, profile: str) -> Path:
    """hilly_stall (a rigid line) on ``profile``, written to ``tmp_path``."""
    src = read_scenario_data("hilly_stall")[0]
    path = tmp_path / "rigid.toml"
    path.write_text(src.read_text(encoding="utf-8").replace('"hilly_stall"', f'"{profile}"', 1), encoding="utf-8")
    return path


SCHEDULE = "pipeline.flow_schedule"


def _schedule_file(name: str) -> dict:
    return {f"{SCHEDULE}.points": None, f"{SCHEDULE}.quantity": "flow_rate", f"{SCHEDULE}.file": name}


@pytest.mark.parametrize(("rows", "shown"), [
    ("0,1.0\n10,150\n", "line 3: flow_rate = 150.0 m3/s: must be finite and >= -100.0 and <= 100.0"),
    ("0,1.0\n10,-1e2\n20,-100.5e0\n", "line 4: flow_rate = -100.5 m3/s: must be finite and >= -100.0 and <= 100.0"),
    ("0,1.0\n10,1e400\n", "line 3: flow_rate = 1e400 m3/s: must be finite"),
    ("0,1.0\n10,fast\n", "line 3: flow_rate [m3/s] = 'fast' is not a number"),
])
def test_a_rigid_lines_schedule_file_row_outside_the_bounds_is_refused(tmp_path, rows, shown):
    """PipelineFlow's reader (``pig_model.pipeline.load_schedule``): a value out of bounds shown as read, one that
    is no finite number as written."""
    q = tmp_path / "q.csv"
    files = {"q.csv": "time [s],flow_rate [m3/s]\n" + rows}
    message = _refusal(tmp_path, "paper_water", _schedule_file("q.csv"), files)
    assert message == f"{tmp_path / 'paper_water.toml'}: {SCHEDULE}.file: flow_schedule file {q}, {shown}"


def test_a_compressible_lines_schedule_file_is_read_as_the_compressible_line_reads_it(tmp_path):
    """CompressibleLine reads its ``inlet_flow [m3/s]`` column within ``inlet_set_flow``'s bounds."""
    path, q = tmp_path / "liquid_surge.toml", tmp_path / "q.csv"
    files = {"q.csv": "time [s],inlet_flow [m3/s]\n0,1.0\n10,-150\n"}
    assert _refusal(tmp_path, "liquid_surge", _schedule_file("q.csv"), files) == (
        f"{path}: {SCHEDULE}.file: inlet_flow schedule file {q}, line 3: inlet_flow = -150.0 m3/s: must be finite "
        "and >= -100.0 and <= 100.0")
    files = {"q.csv": "time [s],flow_rate [m3/s]\n0,1.0\n"}
    assert _refusal(tmp_path, "liquid_surge", _schedule_file("q.csv"), files) == (
        f"{path}: {SCHEDULE}.file: inlet_flow schedule file {q}, line 1: unknown column 'flow_rate [m3/s]' "
        "(field 2); known: time [s], inlet_flow [m3/s]")
    (tmp_path / "q.csv").write_text("time [s],inlet_flow [m3/s]\n0,1.0\n10,100\n", encoding="utf-8")
    sc = scenario_from_data(*_scenario(tmp_path, "liquid_surge", _schedule_file("q.csv")))
    assert sc.pipeline.schedule_file == str(q)
