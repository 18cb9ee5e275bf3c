"""Sweeps after a newcomer's review: a sweep none of whose runs had a transit, charts with nothing to show, units of
the varied inputs, counts as integers, grid values as written.

Short runs in this process (``run_chunk``, as a worker runs them); a resume of a folder whose runs are all done
starts no pool.
"""

import json
import re

import pyarrow.parquet as pq
import pytest
from test_sweep import _write
from test_sweep_newcomer import _in_process

from pig_transit import config
from pig_transit.cli import main
from pig_transit.config import ScenarioError, read_scenario_data, scenario_from_data
from pig_transit.report import SCHEMA_VERSION as SUMMARY_SCHEMA_VERSION
from pig_transit.sweep import flatten_summary, input_units, load_sweep, set_key, value_label
from pig_transit.sweep_cli import NO_TRANSIT_STATUS
from pig_transit.sweep_report import redraw

REFUSED = '[sweep]\nbase = "paper_water"\n\n[grid]\npig.bypass_diameter = {values = [1.5, 2.0]}\n'
"""Two paper_water runs the schema refuses (a bypass wider than the 0.9868 m pipe)."""
SHORT = ('[sweep]\nbase = "paper_water"\nstop_time = 20.0\n\n[grid]\npig.bypass_diameter = {values = [0.2, 0.3]}\n'
         "pig.friction_coefficient = {values = [0.4, 0.5]}\n")
"""Four 20 s paper_water runs: transits that never arrive."""
TRUNK = ('[sweep]\nbase = "crude_trunkline"\nstop_time = 20.0\n\n[grid]\npig.bypass_diameter = {values = [0.3]}\n'
         "pipeline.pump.head = {values = [500, 1000.0]}\n")
"""Two 20 s crude_trunkline runs, the pump head written once as an integer and once as a float."""
NO_ENVELOPE = ("pig-transit sweep: note: speed_envelope.png: no run has a speed along the line (none had a transit), "
               "chart not drawn")
NO_ARRIVAL = "arrival_times.png: no run arrived, chart not drawn"
NO_RANK = ("sensitivity.png: no factor has a rank correlation with peak speed or arrival time (it takes 3 runs with "
           "the figure, the factor and the figure varying among them), chart not drawn")


def _no_transit(folder, counts: str) -> str:
    return (f"pig-transit sweep: error: no run of the {counts.split()[0]} recorded in {folder} had a transit "
            f"({counts}): nothing to chart; each run's reason is in runs.jsonl and the results table")


@pytest.mark.parametrize("command", [["SPEC", "--out", "OUT", "--workers", "1", "--quiet"], ["--report", "OUT"]],
                         ids=["sweep", "report"])
def test_a_sweep_without_a_transit_exits_2_saying_so_and_draws_no_chart(tmp_path, fmu_dir, capsys, command):
    """Before: ``2 runs of 2: 2 refused``, exit status 0, and an empty arrival histogram and sensitivity chart."""
    store = _in_process(tmp_path, REFUSED, fmu_dir)  # every run done: the sweep command starts no pool
    args = [str(tmp_path / "sweep.toml") if a == "SPEC" else str(store.folder) if a == "OUT" else a for a in command]
    assert main(["sweep", *args]) == NO_TRANSIT_STATUS == 2
    out, err = capsys.readouterr()
    assert err.splitlines() == [NO_ENVELOPE, f"pig-transit sweep: note: {NO_ARRIVAL}",
                                f"pig-transit sweep: note: {NO_RANK}", _no_transit(store.folder, "2 refused")]
    assert "2 runs of 2: 2 refused" in out.splitlines()  # the answer is printed and written all the same
    assert out.splitlines()[-1] == f"wrote {store.folder / 'results.parquet'}, {store.folder / 'answer.txt'}"
    assert sorted(p.name for p in store.folder.iterdir() if not p.name.startswith(".")) == [
        "answer.txt", "results.parquet", "runs.jsonl", "sweep.json"]  # complete: no INCOMPLETE marker


def test_a_sweep_with_a_transit_exits_0_leaving_out_the_charts_without_data(tmp_path, fmu_dir, capsys):
    store = _in_process(tmp_path, REFUSED.replace("[1.5, 2.0]", "[0.3, 1.5]"), fmu_dir)  # one transit, one refused
    assert main(["sweep", "--report", str(store.folder)]) == 0
    assert capsys.readouterr().err.splitlines() == [f"pig-transit sweep: note: {NO_RANK}"]  # two runs: no ranks
    assert sorted(p.name for p in store.folder.glob("*.png")) == ["arrival_times.png", "speed_envelope.png"]


def test_a_grid_map_without_a_transit_is_left_out_saying_so(tmp_path, fmu_dir):
    store = _in_process(tmp_path, SHORT.replace("[0.2, 0.3]", "[1.5, 2.0]"), fmu_dir)
    notes = []
    assert [p.name for p in redraw(store.folder, notes=notes)] == ["results.parquet", "answer.txt"]
    assert notes == [NO_ENVELOPE.removeprefix("pig-transit sweep: note: "), NO_ARRIVAL,
                     "grid_map.png: no run had a transit, chart not drawn", NO_RANK]


def test_transits_that_never_arrive_leave_out_the_arrival_times_only(tmp_path, fmu_dir):
    notes = []
    written = [p.name for p in redraw(_in_process(tmp_path, SHORT, fmu_dir).folder, notes=notes)]
    assert written == ["results.parquet", "answer.txt", "speed_envelope.png", "grid_map.png", "sensitivity.png"]
    assert notes == [NO_ARRIVAL]


def _unit_refused(path, data, key) -> str:
    """The unit the scenario loader's refusal of ``key = -1.0`` names (``""``: none), read from its message."""
    with pytest.raises(ScenarioError) as info:
        scenario_from_data(path, set_key(json.loads(json.dumps(data)), key, -1.0))
    shown = re.search(rf"{re.escape(key)} = -1\.0( [^:]+)?: must", str(info.value))
    assert shown, str(info.value)
    return (shown.group(1) or "").strip()


@pytest.mark.parametrize("key", ["pig.bypass_diameter", "pipeline.pump.head", "pig.mass", "run.stop_time",
                                 "pig.friction_coefficient", "pig.seal_contact_force"])
def test_an_inputs_unit_is_the_one_the_scenario_schema_names_in_its_refusals(key):
    path, data = read_scenario_data("crude_trunkline")
    assert input_units(path, data, {key: 0.4}) == {key: _unit_refused(path, data, key)}


def test_input_units_of_text_and_refused_values():
    path, data = read_scenario_data("paper_water")
    inputs = {"pig.bypass_diameter": 1.5, "pig.map": "water", "pig.mass": "heavy", "pig.friction_coefficient": 0.4}
    assert input_units(path, data, inputs) == {"pig.bypass_diameter": "m", "pig.map": "", "pig.mass": "kg",
                                               "pig.friction_coefficient": ""}
    assert config._UNITS_READ.get() is None  # recording ends with the validation, after refusals too
    assert config.units_read(path, data)["pig.mass"] == "kg"  # the reader itself, without the sweep


def test_the_results_table_names_the_inputs_units_and_keeps_counts_integers(tmp_path, fmu_dir):
    """Before: ``pig.bypass_diameter``, ``pipeline.pump.head`` (no unit) and ``steps [1]: 20.0``,
    ``schema_version: 3.0``; the integer head 500 was run and shown as 500.0, the float 1000.0 shown as 1000."""
    store = _in_process(tmp_path, TRUNK, fmu_dir)
    records = [json.loads(line) for line in store.runs_path.read_text().splitlines()]
    assert [r["inputs"]["pipeline.pump.head"] for r in records] == [500, 1000.0]
    assert [type(r["inputs"]["pipeline.pump.head"]) for r in records] == [int, float]
    assert [r["summary"]["schema_version"] for r in records] == [SUMMARY_SCHEMA_VERSION] * 2
    assert all(type(r["summary"][k]) is int for r in records for k in ("steps [1]", "schema_version",
                                                                         "stalls.count [1]"))
    assert len(re.findall(r'"steps \[1\]": \d+, ', store.runs_path.read_text())) == 2  # 178, not 178.0
    redraw(store.folder, plots=False)
    schema = pq.read_table(store.folder / "results.parquet").schema
    assert schema.names[:5] == ["run", "status", "reason", "pig.bypass_diameter [m]", "pipeline.pump.head [m]"]
    assert {n: str(schema.field(n).type) for n in ("steps [1]", "schema_version", "stalls.count [1]",
                                                   "pipeline.pump.head [m]")} == {
        "steps [1]": "int64", "schema_version": "int64", "stalls.count [1]": "int64",
        "pipeline.pump.head [m]": "double"}  # one integer and one float: numbers


def test_the_answer_shows_grid_values_as_written_with_their_unit(tmp_path, fmu_dir):
    text = TRUNK.replace('pig.bypass_diameter = {values = [0.3]}\n', "").replace("pipeline.pump.head", "pig.mass")
    store = _in_process(tmp_path, text.replace("[500, 1000.0]", "[4000, 4100.0]"), fmu_dir)
    redraw(store.folder, plots=False)
    lines = (store.folder / "answer.txt").read_text().splitlines()
    assert [line.split(":")[0] for line in lines[2:4]] == ["  pig.mass = 4000 kg", "  pig.mass = 4100.0 kg"]
    peak = max(r["summary"]["max_speed [m/s]"] for r in store.records().values() if r["inputs"]["pig.mass"] == 4000)
    assert lines[2].endswith(f" of the time in the window; peak speed {peak:.2f} m/s")
    assert lines[4] == "pig.mass keeping every run in the window: 4000 kg, 4100.0 kg"  # 20 s in the window


def test_a_linspace_grid_is_neither_run_nor_shown_with_its_last_bit_error(tmp_path):
    sweep = load_sweep(_write(tmp_path, '[sweep]\nbase = "paper_water"\n[grid]\n'
                                        "pig.bypass_diameter = {start = 0.2, stop = 0.4, num = 5}\n"))
    values = sweep.grid[0][1]
    assert values == (0.2, 0.25, 0.3, 0.35, 0.4)  # np.linspace: 0.30000000000000004, 0.35000000000000003
    assert [value_label(v) for v in values] == ["0.2", "0.25", "0.3", "0.35", "0.4"]


def test_a_flattened_summary_keeps_integers_and_floats_apart():
    flat = flatten_summary({"steps [1]": 7, "speed [m/s]": 2.0, "ok": True, "window [m/s]": [0.5, 4],
                            "stalls": [{"at": 1}], "none [s]": None})
    assert list(flat.items())[:5] == [("steps [1]", 7), ("speed [m/s]", 2.0), ("ok", True),
                                      ("window[0] [m/s]", 0.5), ("window[1] [m/s]", 4)]
    assert [type(v) for v in flat.values()][:6] == [int, float, bool, float, int, int]
    assert flat["stalls.count [1]"] == 1 and flat["none [s]"] != flat["none [s]"]  # NaN


def test_a_sweep_folder_without_a_record_says_no_run_is_recorded(tmp_path):
    """Before: ``no run of the 0 recorded in OUT had a transit (): nothing to chart``."""
    from test_sweep_review import _planned

    from pig_transit.sweep_report import no_transit

    store = _planned(tmp_path)
    assert no_transit(store) == f"no run is recorded in {store.folder}: nothing to chart"
