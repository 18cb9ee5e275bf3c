"""Sweeps after an adversarial pass: text grid values, bad --out and counts, run-count cap, damaged folders,
timed-out runs redone on a resume, FMU refusals, the output folder lock.

Short paper_water runs in this process (``run_chunk``, as a worker runs them) or on a one-worker local pool.
"""

import json
import os

import pytest
from test_sweep import _write

from pig_transit import sweep_run
from pig_transit.cli import main
from pig_transit.master import FmuRefusalError, SimulationError
from pig_transit.outputs import output_folder
from pig_transit.report import SCHEMA_VERSION as SUMMARY_SCHEMA_VERSION
from pig_transit.sweep import MAX_RUNS, SweepError, design, load_sweep, same_value, value_label
from pig_transit.sweep_report import redraw
from pig_transit.sweep_run import SCHEMA_VERSION, RunStore, _job, run_chunk, run_sweep, sweep_meta

STOP = 20.0  # shortened paper_water runs [s]
BASE = f'[sweep]\nbase = "paper_water"\nstop_time = {STOP}\n\n[grid]\n'
"""The sweep table of every sweep here, and the start of its grid."""
TEXT = BASE + 'pig.map = {values = ["water", "crude_oil"]}\npig.bypass_diameter = {values = [0.3, "big", true]}\n'
ONE = BASE + "pig.bypass_diameter = {values = [0.3]}\n"


def _in_process(tmp_path, text, fmu_dir, out="out"):
    """An output folder holding every run of the sweep ``text``, run in this process."""
    sweep = load_sweep(_write(tmp_path, text, f"{out}.toml"))
    plan = design(sweep)
    meta = sweep_meta(sweep, plan)
    store = RunStore(tmp_path / out)
    store.begin(meta)
    store.append(run_chunk(_job(sweep, meta, False, fmu_dir, None), list(enumerate(plan))))
    return store


def _planned(tmp_path, text=ONE, out="out"):
    """An output folder with ``sweep.json`` only (no run), and its plan's size."""
    sweep = load_sweep(_write(tmp_path, text, f"{out}.toml"))
    plan = design(sweep)
    store = RunStore(tmp_path / out)
    store.begin(sweep_meta(sweep, plan))
    return store


def _cpus(monkeypatch, usable, machine=64):
    """This process may run on ``usable`` of the ``machine``'s CPUs (its affinity, as ``taskset`` sets it)."""
    monkeypatch.setattr(os, "sched_getaffinity", lambda pid: set(range(usable)), raising=False)
    monkeypatch.setattr(os, "cpu_count", lambda: machine)


def test_values_are_labelled_as_written_and_kinds_kept_apart():
    assert [value_label(v) for v in (0.3, 2.0, 2, "water", True, False)] == ["0.3", "2.0", "2", '"water"', "true",
                                                                             "false"]
    assert same_value(0.3, 0.3) and same_value("big", "big") and same_value(True, True)
    assert not same_value(1.0, True) and not same_value(1.0, "1") and not same_value(0.0, False)


def test_text_and_mixed_grid_values_run_and_report(tmp_path, fmu_dir, capsys):
    spec = _write(tmp_path, TEXT)
    out = tmp_path / "out"
    assert main(["sweep", str(spec), "--out", str(out), "--workers", "1", "--quiet"]) == 0
    err = capsys.readouterr().err
    assert ("pig-transit sweep: note: sensitivity.png: pig.map, pig.bypass_diameter left out (values not all "
            "numbers: no rank correlation); no factor left, chart not drawn") in err
    lines = (out / "answer.txt").read_text().splitlines()
    assert lines[0] == "6 runs of 6: 2 not_arrived, 4 refused"
    assert lines[2].startswith('  pig.map = "water": 1/3 runs kept in the window, 0 stalled, 2 failed without a '
                               "transit (refused, error, timeout); worst 100.0 % of the time in the window")
    assert lines[3].startswith('  pig.map = "crude_oil": 1/3 runs kept in the window')
    assert lines[4] == "pig.map keeping every run in the window: none"
    assert {p.name for p in out.iterdir()} >= {"results.parquet", "grid_map.png", "speed_envelope.png"}
    assert not (out / "sensitivity.png").exists() and not (out / "INCOMPLETE").exists()
    import pyarrow.parquet as pq

    table = pq.read_table(out / "results.parquet").to_pydict()
    assert table["pig.map"] == ["water"] * 3 + ["crude_oil"] * 3  # text stays text
    assert table["pig.bypass_diameter [m]"] == ["0.3", '"big"', "true"] * 2  # a mixed column: each as written
    assert table["status"] == ["not_arrived", "refused", "refused"] * 2


def test_a_numeric_second_factor_keeps_its_sensitivity(tmp_path, fmu_dir):
    text = TEXT.replace('[0.3, "big", true]', "[0.25, 0.3]")
    notes = []
    written = {p.name for p in redraw(_in_process(tmp_path, text, fmu_dir).folder, notes=notes)}
    assert {"grid_map.png", "sensitivity.png"} <= written
    assert notes == ["arrival_times.png: no run arrived, chart not drawn",  # 20 s runs of a 1 km line
                     "sensitivity.png: pig.map left out (values not all numbers: no rank correlation)"]


@pytest.mark.parametrize("out", ["afile", "afile/sub"])
def test_out_naming_a_file_is_refused(tmp_path, capsys, out):
    (tmp_path / "afile").write_text("keep")
    spec = _write(tmp_path, ONE)
    assert main(["sweep", str(spec), "--out", str(tmp_path / out), "--workers", "1"]) == 2
    why = {"afile": "is a file, not a folder; name a folder for the outputs",
           "afile/sub": "a part of the path is a file, not a folder"}[out]
    assert capsys.readouterr().err == f"pig-transit sweep: error: --out {tmp_path / out}: {why}\n"
    assert (tmp_path / "afile").read_text() == "keep"


@pytest.mark.parametrize(("option", "value"), [("--limit", "-1"), ("--limit", "0"), ("--chunk", "0"),
                                               ("--chunk", "-2"), ("--workers", "-1"), ("--workers", "0"),
                                               ("--workers", "two"), ("--chunk", "2.5"), ("--limit", "nan")])
def test_counts_out_of_range_are_refused_at_parsing(tmp_path, capsys, monkeypatch, option, value):
    _cpus(monkeypatch, 2)
    spec = _write(tmp_path, ONE)
    with pytest.raises(SystemExit) as exit_:
        main(["sweep", str(spec), "--out", str(tmp_path / "out"), option, value])
    shown = int(value) if value.lstrip("-").isdigit() else value  # as written: -1, not '-1'; '2.5' as text
    rule = ">= 1 and <= 8" if option == "--workers" else ">= 1"  # a local pool: at most 4 workers per core
    assert exit_.value.code == 2
    assert capsys.readouterr().err.endswith(f"error: argument {option}: {option} = {shown!r}: must be an integer "
                                            f"{rule}\n")
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize(("cores", "workers"), [(2, "9"), (3, "13"), (2, "100000")])
def test_a_local_pool_of_more_than_4_workers_per_core_is_refused(tmp_path, capsys, monkeypatch, cores, workers):
    """Before: --workers 100000 set out to start 100000 worker processes; and the cap counted the machine's CPUs
    (here 64), not the ``cores`` this process may run on."""
    _cpus(monkeypatch, cores)
    with pytest.raises(SystemExit) as exit_:
        main(["sweep", str(_write(tmp_path, ONE)), "--out", str(tmp_path / "out"), "--workers", workers])
    assert exit_.value.code == 2
    assert capsys.readouterr().err.endswith(f"pig-transit sweep: error: argument --workers: --workers = {workers}: "
                                            f"must be an integer >= 1 and <= {4 * cores}\n")
    with pytest.raises(SweepError, match=rf"^workers = {workers}: must be an integer >= 1 and <= {4 * cores}$"):
        run_sweep(load_sweep(_write(tmp_path, ONE)), tmp_path / "out", workers=int(workers))
    assert not (tmp_path / "out").exists()


def test_workers_with_a_scheduler_are_refused_naming_both(tmp_path, capsys):
    """Before: --workers was ignored without a word, the sweep running on the cluster's own workers."""
    spec = _write(tmp_path, ONE)
    address = "tcp://127.0.0.1:8786"
    assert main(["sweep", str(spec), "--out", str(tmp_path / "out"), "--workers", "2", "--scheduler", address]) == 2
    assert capsys.readouterr().err == (f"pig-transit sweep: error: --workers = 2 with --scheduler = '{address}': "
                                       "--workers sizes a local pool, and the cluster at --scheduler runs the sweep "
                                       "on its own workers; give --workers or --scheduler, not both\n")
    with pytest.raises(SweepError, match=r"^workers = 2 with scheduler = 'tcp://127.0.0.1:8786': workers sizes a "
                                         "local pool, and the cluster at scheduler runs the sweep on its own "
                                         "workers; give workers or scheduler, not both$"):
        run_sweep(load_sweep(spec), tmp_path / "out", workers=2, scheduler=address)
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize(("count", "value", "message"), [
    ("limit", -1, "limit = -1: must be an integer >= 1"),
    ("chunk", True, "chunk = True: must be an integer >= 1"),
    ("workers", 1.5, "workers = 1.5: must be an integer >= 1 and <= 8"),
    ("limit", "3", "limit = '3': must be an integer >= 1"),
])
def test_run_sweep_refuses_counts_under_one(tmp_path, monkeypatch, count, value, message):
    _cpus(monkeypatch, 2)
    with pytest.raises(SweepError) as info:
        run_sweep(load_sweep(_write(tmp_path, ONE)), tmp_path / "out", **{count: value})
    assert str(info.value) == message
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize(("factors", "message"), [
    ("[grid]\npig.mass = {start = 1.0, stop = 2.0, num = 1000000000}",
     rf"grid.pig.mass.num = 1000000000: a sweep plans at most MAX_RUNS = {MAX_RUNS} runs$"),
    ("[grid]\npig.mass = {start = 1.0, stop = 2.0, num = 100000}\n"
     "pig.bypass_diameter = {start = 0.2, stop = 0.3, num = 100000}",
     r"the sweep plans 10000000000 runs \(100000 of grid.pig.mass x 100000 of grid.pig.bypass_diameter\): "
     rf"at most MAX_RUNS = {MAX_RUNS} runs; split the study into several sweeps$"),
    ('samples = 1000000000\n[random]\npig.mass = {dist = "normal", mean = 1500.0, sd = 10.0}',
     r"the sweep plans 1000000000 runs \(1000000000 of sweep.samples\): at most MAX_RUNS"),
    ("samples = 100\n[grid]\npig.mass = {start = 1.0, stop = 2.0, num = 1001}\n"
     'pig.bypass_diameter = {start = 0.2, stop = 0.3, num = 10}\n[random]\npig.friction_coefficient = '
     '{dist = "uniform", low = 0.3, high = 0.5}',
     r"the sweep plans 1001000 runs \(1001 of grid.pig.mass x 10 of grid.pig.bypass_diameter x 100 of "
     r"sweep.samples\)"),
])
def test_a_sweep_over_max_runs_is_refused_before_any_array(tmp_path, factors, message):
    with pytest.raises(SweepError, match=r"^.*sweep.toml: " + message):
        load_sweep(_write(tmp_path, '[sweep]\nbase = "paper_water"\n' + factors))


THIS_SCHEMA = {"schema_version": SCHEMA_VERSION, "summary_schema_version": SUMMARY_SCHEMA_VERSION}
"""The schema keys of a ``sweep.json`` this pig-transit writes: checked before the others."""
DAMAGED = "a damaged sweep.json; give another output folder, or remove this one and run the sweep again"


@pytest.mark.parametrize(("content", "problem"), [
    ("garbage", r"not JSON \(Expecting value: line 1 column 1 \(char 0\)\)"),
    ("[1]", r"holds \[1\], not the JSON object of a sweep"),
    (json.dumps(THIS_SCHEMA), "no 'sweep'"),
    (json.dumps(THIS_SCHEMA | {"sweep": "s", "digest": "d", "base_path": "b", "plan": 5}),
     "plan = 5: must be a JSON array"),
    (json.dumps(THIS_SCHEMA | {"sweep": "s", "digest": "d", "base_path": "b", "plan": [], "grid": [], "random": [],
                               "speed_window [m/s]": [0.5, 4.0], "stations [m]": [], "profile": {"distance": []},
                               "input_units": {}}),
     r"profile: must hold distance \[m\] and elevation \[m\] \(JSON arrays\)"),
])
def test_a_damaged_sweep_json_is_refused_naming_it(tmp_path, capsys, content, problem):
    store = _planned(tmp_path)
    store.meta_path.write_text(content)
    message = rf"^{store.meta_path}: {problem}: {DAMAGED}$"
    with pytest.raises(SweepError, match=message):
        redraw(store.folder)
    with pytest.raises(SweepError, match=message):  # a resume too, before any run
        run_sweep(load_sweep(tmp_path / "out.toml"), store.folder)
    assert main(["sweep", "--report", str(store.folder)]) == 2
    assert capsys.readouterr().err.startswith(f"pig-transit sweep: error: {store.meta_path}: ")
    assert store.meta_path.read_text() == content and not (store.folder / "INCOMPLETE").exists()


def test_damaged_runs_lines_are_skipped_with_a_warning_and_count_as_not_run(tmp_path, capsys):
    store = _planned(tmp_path, ONE.replace("[0.3]", "[0.2, 0.3]"))
    good = {"schema_version": SCHEMA_VERSION, "run": 1, "inputs": {"pig.bypass_diameter": 0.3}, "status": "refused",
            "reason": "x", "summary": {}, "envelope [m/s]": None}
    store.runs_path.write_text("\n".join(['5', json.dumps({"schema_version": SCHEMA_VERSION, "run": 0}), 'garbage',
                                          json.dumps(good | {"run": 7}),
                                          json.dumps(good | {"summary": {"steps": "many"}}), json.dumps(good),
                                          '{"run": 0, "inp']))  # the last line cut by a crash: dropped silently
    assert list(store.records(2)) == [1]
    err = capsys.readouterr().err.splitlines()
    tail = ": skipped; that run counts as not run and a resume does it again"
    assert err == [f"pig-transit sweep: warning: {store.runs_path} line {n}: {why}{tail}" for n, why in [
        (1, "5 is not a run record (a JSON object)"), (2, "no 'inputs'"),
        (3, "not JSON (Expecting value: line 1 column 1 (char 0))"), (4, "run = 7: the plan has runs 0 to 1"),
        (5, "summary figure 'steps' is not a number")]]
    store.records(2)
    assert capsys.readouterr().err == ""  # each warning once
    redraw(store.folder, plots=False)
    assert "partial sweep: 1 of 2 runs not run yet" in (store.folder / "answer.txt").read_text()


def test_damaged_runs_lines_are_warned_once_per_sweep_or_report(tmp_path, capsys):
    """Before: warned once per process, so a second report (or sweep) in the same process said nothing of its
    folder's damaged lines."""
    done = {"schema_version": SCHEMA_VERSION, "run": 0, "inputs": {"pig.bypass_diameter": 0.3}, "status": "ok",
            "reason": "",
            "summary": {"fraction_in_speed_window [1]": None}, "envelope [m/s]": None}
    stores = [_planned(tmp_path, out=out) for out in ("a", "b")]
    for store in stores:
        store.append([done])
        with store.runs_path.open("a") as fh:
            fh.write("garbage\n")
    warning = ("pig-transit sweep: warning: {} line 2: not JSON (Expecting value: line 1 column 1 (char 0)): "
               "skipped; that run counts as not run and a resume does it again")
    a, b = (warning.format(store.runs_path) for store in stores)
    # a sweep with every run done (no worker started) and its report read the folder twice: one warning
    assert main(["sweep", str(tmp_path / "a.toml"), "--out", str(stores[0].folder), "--quiet", "--no-plots"]) == 0
    assert capsys.readouterr().err.splitlines() == [a]
    for store, message in [(stores[0], a), (stores[1], b), (stores[0], a)]:  # each report warns of its folder
        assert main(["sweep", "--report", str(store.folder), "--no-plots"]) == 0
        assert capsys.readouterr().err.splitlines() == [message]
    assert list(stores[1].records()) == [0]
    assert capsys.readouterr().err.splitlines() == [b]
    redraw(stores[1], plots=False)  # a report drawn with a store already read (as a sweep's is): no repeat
    assert capsys.readouterr().err == ""


def test_an_unknown_share_in_the_window_is_not_shown_as_nan(tmp_path):
    store = _planned(tmp_path)
    store.append([{"schema_version": SCHEMA_VERSION, "run": 0, "inputs": {"pig.bypass_diameter": 0.3}, "status": "ok",
                   "reason": "", "summary": {"fraction_in_speed_window [1]": None}, "envelope [m/s]": None}])
    redraw(store.folder, plots=False)
    text = (store.folder / "answer.txt").read_text()
    assert "; worst - (no transit's share known) of the time in the window; peak speed -\n" in text
    assert "nan" not in text


def test_a_resume_redoes_timed_out_runs_with_its_timeout(tmp_path, fmu_dir):
    store = _in_process(tmp_path, ONE.replace("stop_time", "timeout = 1e-6\nstop_time"), fmu_dir)
    assert [r["status"] for r in store.records().values()] == ["timeout"]
    redraw(store.folder, plots=False)
    assert ("1 runs timed out: run the sweep again with the same --out (and a larger sweep.timeout if need be) "
            "to redo them") in (store.folder / "answer.txt").read_text()
    assert store.meta()["timeout [s]"] == 1e-6
    again = load_sweep(_write(tmp_path, ONE, "again.toml"))  # the same sweep with the default timeout
    counts = run_sweep(again, store.folder, workers=1, fmu_dir=fmu_dir, progress=False)
    assert counts == {"total": 1, "before": 0, "redo": 1, "ran": 1, "failed": 0}
    assert [r["status"] for r in store.records().values()] == ["not_arrived"]  # the new record replaces it
    assert store.meta()["timeout [s]"] == 600.0  # sweep.json holds the timeout of the latest run
    assert len(store.runs_path.read_text().splitlines()) == 2  # append-only: both records kept


def test_an_fmu_refusal_is_recorded_as_refused(tmp_path, fmu_dir):
    """A refusal only an FMU makes: crude_trunkline's pump cannot overcome a receiver at 900 bar (PipelineFlow;
    a mass of 1e-15 kg, the refusal here before, is now refused by the scenario loader as ``pig.mass``)."""
    text = (f'[sweep]\nbase = "crude_trunkline"\nstop_time = {STOP}\n\n[grid]\n'
            "pipeline.receiver_pressure = {values = [9.0e7]}\n")
    rec = _in_process(tmp_path, text, fmu_dir).records()
    assert rec[0]["status"] == "refused", rec[0]["reason"]
    assert rec[0]["reason"].startswith("SimulationError: PipelineFlow refused the scenario: "), rec[0]["reason"]


@pytest.mark.parametrize(("raised", "status", "reason"), [
    # before: a step failure whose FMU log quoted " refused the scenario: " was recorded as refused, by its text
    (SimulationError("step at t = 1.0 s: PigTransit failed; FMU log: x refused the scenario: y"), "error",
     "SimulationError: step at t = 1.0 s: PigTransit failed; FMU log: x refused the scenario: y"),
    (FmuRefusalError("PigTransit refused the scenario: pig_mass = -1.0"), "refused",
     "SimulationError: PigTransit refused the scenario: pig_mass = -1.0"),  # the reason as before its own type
])
def test_a_run_is_refused_by_the_type_of_its_error_not_its_text(raised, status, reason, monkeypatch):
    def run_scenario(*args, **kwargs):
        raise raised

    monkeypatch.setattr(sweep_run, "scenario_for", lambda *args: None)
    monkeypatch.setattr(sweep_run, "_run_times", lambda *args: (1.0, STOP))
    monkeypatch.setattr(sweep_run, "run_scenario", run_scenario)
    job = {"base_path": "x.toml", "base_data": {}, "step": None, "stop_time": STOP, "timeout": 600.0}
    record = sweep_run._run_one(job, None, 0, {})
    assert (record["status"], record["reason"]) == (status, reason)


def test_a_second_sweep_into_a_locked_folder_is_refused(tmp_path, capsys):
    spec = _write(tmp_path, ONE)
    with output_folder(tmp_path / "out") as (folder, _):
        assert main(["sweep", str(spec), "--out", str(folder)]) == 2
        assert capsys.readouterr().err.startswith(f"pig-transit sweep: error: --out {folder}: another pig-transit "
                                                  "run (pid ")
        assert not (folder / "sweep.json").exists()


def test_an_interrupted_sweep_command_leaves_its_folder_marked_incomplete(tmp_path, fmu_dir, capsys, monkeypatch):
    spec = _write(tmp_path, ONE.replace("[0.3]", "[0.2, 0.3]"))
    out = tmp_path / "out"
    append = RunStore.append

    def append_then_ctrl_c(self, records):  # Ctrl-C right after the first task's run is saved
        append(self, records)
        raise KeyboardInterrupt

    monkeypatch.setattr(RunStore, "append", append_then_ctrl_c)
    assert main(["sweep", str(spec), "--out", str(out), "--workers", "1", "--chunk", "1", "--quiet"]) == 130
    assert capsys.readouterr().err.startswith(f"pig-transit sweep: interrupted: 1 of 2 runs kept in {out}")
    assert (out / "INCOMPLETE").exists() and (out / "results.parquet").exists()
    assert "partial sweep: 1 of 2 runs not run yet" in (out / "answer.txt").read_text()
    monkeypatch.undo()
    assert main(["sweep", "--report", str(out)]) == 0  # redrawing the report does not complete the sweep
    assert (out / "INCOMPLETE").exists()
    capsys.readouterr()
    assert main(["sweep", str(spec), "--out", str(out), "--workers", "1", "--quiet"]) == 0
    assert not (out / "INCOMPLETE").exists()
    assert capsys.readouterr().out.startswith("1 runs now (0 failed), 1 found done, 2 in the sweep\n")
