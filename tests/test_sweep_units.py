"""Sweeps after a demanding user's pass: folders of an older schema refused, units in the run records' keys,
options a report does not use refused, the local pool sized by the CPUs this process may run on.

Short paper_water runs in this process (``run_chunk``, as a worker runs them), or none.
"""

import json
import os
import re
import socket
import time

import pytest
from test_sweep import _write
from test_sweep_review import ONE, _in_process, _planned

from pig_transit import sweep_run
from pig_transit.cli import main
from pig_transit.report import SCHEMA_VERSION as SUMMARY_SCHEMA_VERSION
from pig_transit.sweep import SweepError, design, load_sweep, scenario_for
from pig_transit.sweep_report import results_table
from pig_transit.sweep_run import SCHEMA_VERSION, STATIONS, local_cluster, most_local_workers, run_sweep, usable_cpus

OLD_RECORD = {"run": 0, "inputs": {"pig.bypass_diameter": 0.3}, "status": "not_arrived", "reason": "moving",
              "summary": {"schema_version": 2.0, "steps": 20.0, "elapsed_time [s]": 20.0}, "envelope": None,
              "worker": "host:1", "worker_rss_bytes": 9e7, "run_wall_s": 0.1, "finished_unix_s": 1.7e9}
"""A run record as a sweep wrote it under summary schema 2 (``steps``, later ``steps [1]``), before sweep.json
named its schema."""
NOW = (f"this pig-transit reads and writes schema_version = {SCHEMA_VERSION} and summary_schema_version = "
       f"{SUMMARY_SCHEMA_VERSION}, and would misread its runs: give the sweep another --out, or delete {{}} and "
       "run it again")


def _older(tmp_path, **schema):
    """An output folder holding :data:`OLD_RECORD`, its ``sweep.json`` with ``schema`` for its schema keys
    (``None``: the key left out); returns its store and the files' contents."""
    store = _planned(tmp_path)
    meta = json.loads(store.meta_path.read_text())
    meta |= schema
    store.meta_path.write_text(json.dumps({k: v for k, v in meta.items() if v is not None}))
    store.runs_path.write_text(json.dumps(OLD_RECORD) + "\n")
    return store, (store.meta_path.read_bytes(), store.runs_path.read_bytes())


@pytest.mark.parametrize(("schema", "have"), [
    ({"schema_version": None, "summary_schema_version": None},
     "no schema_version (schema 1, before sweep.json named its schema)"),
    ({"summary_schema_version": 2}, f"schema_version = {SCHEMA_VERSION} and summary_schema_version = 2"),
    ({"schema_version": 1}, f"schema_version = 1 and summary_schema_version = {SUMMARY_SCHEMA_VERSION}"),
    # schema 3: units in the records' keys, not in sweep.json's (stations, speed_window, ...)
    ({"schema_version": 3}, f"schema_version = 3 and summary_schema_version = {SUMMARY_SCHEMA_VERSION}"),
    # before: "summary_schema_version = null", a key the file does not hold
    ({"summary_schema_version": None}, f"schema_version = {SCHEMA_VERSION} and no summary_schema_version"),
    # before: "schema_version = 10000000000000000000", cut unmarked: another number
    ({"schema_version": 10 ** 30}, f"schema_version = {'1' + 19 * '0'}... and summary_schema_version = "
                                   f"{SUMMARY_SCHEMA_VERSION}"),
    ({"schema_version": str(SCHEMA_VERSION)},
     f'schema_version = "{SCHEMA_VERSION}" and summary_schema_version = {SUMMARY_SCHEMA_VERSION}'),
], ids=["before-schema", "older-summaries", "older-records", "schema-3", "no-summary-schema", "a-long-value",
         "a-string"])
def test_a_folder_of_another_schema_is_refused_by_a_resume_and_a_report(tmp_path, capsys, schema, have):
    """Before: a resume appended schema-3 runs beside the folder's schema-2 ones, the results table splitting
    ``steps`` and ``steps [1]`` into two half-empty columns (the digest holds no schema)."""
    store, files = _older(tmp_path, **schema)
    message = f"{store.folder}: sweep.json has {have}; {NOW.format(store.folder)}"
    spec = tmp_path / "out.toml"
    assert main(["sweep", str(spec), "--out", str(store.folder), "--workers", "1", "--quiet"]) == 2
    assert capsys.readouterr().err == f"pig-transit sweep: error: {message}\n"
    assert main(["sweep", "--report", str(store.folder)]) == 2
    assert capsys.readouterr().err == f"pig-transit sweep: error: {message}\n"
    with pytest.raises(SweepError) as info:
        run_sweep(load_sweep(spec), store.folder, workers=1)
    assert str(info.value) == message
    assert (store.meta_path.read_bytes(), store.runs_path.read_bytes()) == files  # left as found
    assert sorted(p.name for p in store.folder.iterdir()) == ["runs.jsonl", "sweep.json"]


UNITLESS = {"stop_time [s]": "stop_time", "step [s]": "step", "timeout [s]": "timeout", "samples [1]": "samples",
            "speed_window [m/s]": "speed_window", "stations [m]": "stations"}
"""The keys of ``sweep.json`` that schema 3 wrote without their units: this schema's -> schema 3's."""


def test_a_schema_3_folder_is_refused_for_its_schema_not_called_damaged(tmp_path, capsys):
    """A ``sweep.json`` as schema 3 wrote it, its keys without units. Read with the keys checked before the
    schema, it was refused as damaged ("no 'speed_window [m/s]'"): a damaged file, not an older pig-transit's."""
    store = _planned(tmp_path)
    meta = json.loads(store.meta_path.read_text())
    old = {UNITLESS.get(k, k): v for k, v in meta.items()} | {"schema_version": 3}
    old["profile"] = {k.removesuffix(" [m]"): v for k, v in meta["profile"].items()}
    assert "stations" in old and "distance" in old["profile"] and "stations [m]" not in old
    store.meta_path.write_text(json.dumps(old))
    message = (f"{store.folder}: sweep.json has schema_version = 3 and summary_schema_version = "
               f"{SUMMARY_SCHEMA_VERSION}; {NOW.format(store.folder)}")
    assert main(["sweep", "--report", str(store.folder)]) == 2
    assert capsys.readouterr().err == f"pig-transit sweep: error: {message}\n"
    with pytest.raises(SweepError) as info:
        run_sweep(load_sweep(tmp_path / "out.toml"), store.folder, workers=1)
    assert str(info.value) == message


UNIT = r".+ \[[^\[\]]+\]"
"""A key naming its unit last, ``name [unit]``."""


def _quantity(value) -> bool:
    """Whether a ``sweep.json`` value is a number or a list of numbers (a quantity, with a unit)."""
    numbers = value if isinstance(value, list) and value else [value]
    return all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in numbers)


def test_every_quantity_of_sweep_json_carries_its_unit(tmp_path):
    """Before: ``stop_time``, ``step``, ``timeout``, ``samples``, ``speed_window``, ``stations`` and the profile's
    ``distance`` and ``elevation``."""
    text = ONE.replace("stop_time", "step = 0.5\nstop_time")
    meta = json.loads(_planned(tmp_path, text).meta_path.read_text())
    assert list(meta) == ["schema_version", "summary_schema_version", "sweep", "digest", "base_path", "base_data",
                          "plan", "stop_time [s]", "step [s]", "grid", "random", "samples [1]", "seed", "sampling",
                          "timeout [s]", "input_units", "speed_window [m/s]", "stations [m]", "profile"]
    assert list(meta["profile"]) == ["distance [m]", "elevation [m]"]
    unitless = [k for k, v in (meta | meta["profile"]).items() if _quantity(v) and not re.fullmatch(UNIT, k)]
    assert unitless == ["schema_version", "summary_schema_version", "seed"]  # two versions and an identifier
    assert (meta["stop_time [s]"], meta["step [s]"], meta["timeout [s]"]) == (20.0, 0.5, 600.0)
    # the stations: midpoints of equal parts of the line from the PIG's start to the line's end
    sweep = load_sweep(tmp_path / "out.toml")
    x0 = scenario_for(sweep.base_path, sweep.base_data, {}).pig.initial_position
    part = (meta["profile"]["distance [m]"][-1] - x0) / STATIONS
    assert meta["stations [m]"] == pytest.approx([x0 + (i + 0.5) * part for i in range(STATIONS)])


def test_a_new_folder_names_its_schema_first(tmp_path):
    meta = json.loads(_planned(tmp_path).meta_path.read_text())
    assert list(meta)[:2] == ["schema_version", "summary_schema_version"]
    assert (meta["schema_version"], meta["summary_schema_version"]) == (SCHEMA_VERSION, SUMMARY_SCHEMA_VERSION)


def test_a_folder_of_this_schema_resumes(tmp_path):
    """The refusal above is of the schema: a folder of this one is resumed (every run done: no pool started)."""
    store = _planned(tmp_path)
    store.append([{k: OLD_RECORD[k] for k in ("run", "inputs", "status", "reason")}
                  | {"schema_version": SCHEMA_VERSION, "summary": {"schema_version": float(SUMMARY_SCHEMA_VERSION)}}])
    counts = run_sweep(load_sweep(_write(tmp_path, ONE, "again.toml")), store.folder, progress=False)
    assert counts == {"total": 1, "before": 1, "redo": 0, "ran": 0, "failed": 0}


RECORD = {"schema_version", "run", "inputs", "status", "reason", "summary", "envelope [m/s]", "worker",
          "worker_rss [B]", "run_wall_time [s]", "finished_unix_time [s]"}
"""The keys of a run record a worker writes."""


def test_a_fresh_runs_records_carry_units_in_their_keys(tmp_path, fmu_dir):
    """Before: ``envelope``, ``run_wall_s``, ``worker_rss_bytes`` and ``finished_unix_s``."""
    t0 = time.time()
    store = _in_process(tmp_path, ONE.replace("[0.3]", "[0.3, -1.0]"), fmu_dir)  # a transit and a refused run
    t1 = time.time()
    ran, refused = (json.loads(line) for line in store.runs_path.read_text().splitlines())
    assert (ran["status"], refused["status"]) == ("not_arrived", "refused")
    for rec in (ran, refused):
        assert set(rec) == RECORD and (next(iter(rec)), rec["schema_version"]) == ("schema_version", SCHEMA_VERSION)
        figures = [k for k, v in rec.items()
                   if k not in ("schema_version", "run") and isinstance(v, (int, float, list))]
        assert figures and all(re.fullmatch(r".+ \[[^\[\]]+\]", k) for k in figures), figures
        assert rec["worker"] == f"{socket.gethostname()}:{os.getpid()}" and rec["worker_rss [B]"] > 0
        assert t0 < rec["finished_unix_time [s]"] < t1 and 0 < rec["run_wall_time [s]"] < t1 - t0
    assert ran["finished_unix_time [s]"] < refused["finished_unix_time [s]"]
    assert len(ran["envelope [m/s]"]) == STATIONS and refused["envelope [m/s]"] is None
    table = results_table(store.meta(), [ran, refused])  # the report reads the renamed key
    assert table["run_wall_time [s]"] == [ran["run_wall_time [s]"], refused["run_wall_time [s]"]]


@pytest.mark.parametrize(("options", "given"), [
    (["--workers", "2"], "--workers = 2"),
    (["--scheduler", "tcp://127.0.0.1:8786"], "--scheduler = 'tcp://127.0.0.1:8786'"),
    (["--limit", "3"], "--limit = 3"), (["--chunk", "1"], "--chunk = 1"), (["--traces"], "--traces"),
    (["--out", "elsewhere"], "--out = 'elsewhere'"),
    (["--workers", "2", "--scheduler", "tcp://127.0.0.1:8786"], "--workers = 2"),  # the first run option named
])
def test_options_of_runs_are_refused_with_a_report_naming_both(tmp_path, capsys, options, given):
    """Before: ``--report DIR --workers 2`` (or ``--limit``, ``--out``, ...) redrew the report, the option ignored
    without a word: a report runs nothing."""
    store = _planned(tmp_path)
    store.append([{"schema_version": SCHEMA_VERSION, "run": 0, "inputs": {"pig.bypass_diameter": 0.3},
                   "status": "not_arrived", "reason": "x", "summary": {}}])  # a report of it: drawn without the option
    option = given.split(" = ")[0]
    assert main(["sweep", "--report", str(store.folder), *options]) == 2
    assert capsys.readouterr().err == (f"pig-transit sweep: error: {given} with --report = '{store.folder}': "
                                       f"--report redraws the report of the runs in {store.folder} and runs none, "
                                       f"so {option} would be ignored; give {option} with a sweep file to run, not "
                                       "with --report\n")
    assert sorted(p.name for p in store.folder.iterdir()) == ["runs.jsonl", "sweep.json"]
    assert main(["sweep", "--report", str(store.folder), "--no-plots"]) == 0  # the report itself


@pytest.mark.parametrize(("affinity", "machine", "cpus"), [({0, 3}, 64, 2), ({5}, 8, 1), (set(range(6)), 6, 6)])
def test_the_local_pool_is_sized_by_the_cpus_this_process_may_run_on(monkeypatch, affinity, machine, cpus):
    """Before: by ``os.cpu_count()``, every CPU of the machine, also those ``taskset`` or a cpuset leave out."""
    monkeypatch.setattr(os, "sched_getaffinity", lambda pid: affinity, raising=False)
    monkeypatch.setattr(os, "cpu_count", lambda: machine)
    made = {}
    monkeypatch.setattr("dask.distributed.LocalCluster", lambda **kw: made.update(kw))
    local_cluster()  # the default size
    assert (usable_cpus(), most_local_workers(), made["n_workers"]) == (cpus, 4 * cpus, cpus)
    local_cluster(3)
    assert made["n_workers"] == 3


@pytest.mark.parametrize(("machine", "cpus"), [(6, 6), (None, 1)])
def test_without_an_affinity_the_machines_cpus_count(monkeypatch, machine, cpus):
    """A platform without ``os.sched_getaffinity`` (macOS, Windows): every CPU of the machine, or 1 unknown."""
    monkeypatch.delattr(os, "sched_getaffinity", raising=False)
    monkeypatch.setattr(os, "cpu_count", lambda: machine)
    assert (usable_cpus(), most_local_workers()) == (cpus, 4 * cpus)



THREE = ONE.replace("[0.3]", "[0.2, 0.3, 0.4]")
"""A sweep of three runs."""
TAIL = ": skipped; that run counts as not run and a resume does it again"


def _this(run: int, **fields) -> dict:
    """A refused run's record of this schema."""
    return {"schema_version": SCHEMA_VERSION, "run": run, "inputs": {"pig.bypass_diameter": 0.3},
            "status": "refused", "reason": "x", "summary": {}} | fields


def _mixed(tmp_path):
    """A folder of :data:`THREE` whose ``runs.jsonl`` holds run 0 of this schema and runs 1 and 2 written by
    workers of other pig-transit versions; returns its store and the warnings a read of it prints."""
    store = _planned(tmp_path, THREE)
    lines = [_this(0), OLD_RECORD | {"run": 1},  # a worker before records named their schema
             _this(2, schema_version=SCHEMA_VERSION + 1, worker="new:2"),  # a newer one
             _this(2, status="ok", summary={"schema_version": 2.0, "steps [1]": 20.0})]  # older summaries
    store.runs_path.write_text("".join(json.dumps(rec) + "\n" for rec in lines))
    runs = store.runs_path
    warnings = [
        f"pig-transit sweep: warning: {runs} line 2: run 1 was written by another pig-transit version (worker "
        f"host:1): no schema_version, this one writes schema_version = {SCHEMA_VERSION}{TAIL}",
        f"pig-transit sweep: warning: {runs} line 3: run 2 was written by another pig-transit version (worker "
        f"new:2): schema_version = {SCHEMA_VERSION + 1}, this one writes schema_version = {SCHEMA_VERSION}{TAIL}",
        f"pig-transit sweep: warning: {runs} line 4: run 2 was written by another pig-transit version: summary "
        f"schema_version = 2.0, this one writes summary schema_version = {SUMMARY_SCHEMA_VERSION}{TAIL}"]
    return store, warnings


def test_records_of_another_schema_are_skipped_with_a_warning_by_a_report(tmp_path, capsys):
    """Before: records were read whatever schema their worker wrote (a cluster's workers running another
    pig-transit version): a report mixed their keys with this schema's, unsaid."""
    store, warnings = _mixed(tmp_path)
    assert list(store.records(3)) == [0]
    assert capsys.readouterr().err.splitlines() == warnings
    assert main(["sweep", "--report", str(store.folder), "--no-plots"]) == 2  # its one run recorded was refused
    assert capsys.readouterr().err.splitlines() == [*warnings, (
        f"pig-transit sweep: error: no run of the 1 recorded in {store.folder} had a transit (1 refused): nothing to "
        "chart; each run's reason is in runs.jsonl and the results table")]
    answer = (store.folder / "answer.txt").read_text()
    assert answer.startswith("1 runs of 3: 1 refused\n")
    assert "partial sweep: 2 of 3 runs not run yet; run the sweep again with the same --out" in answer


def test_a_resume_does_again_the_runs_of_another_schema(tmp_path, capsys):
    store, warnings = _mixed(tmp_path)
    todo, counts = sweep_run._resume(store, 3, None)
    assert (todo, counts) == ([1, 2], {"total": 3, "before": 1, "redo": 0, "ran": 0, "failed": 0})
    store.append([_this(1)])  # run 1 done again: its record of this schema replaces the foreign one
    capsys.readouterr()
    assert list(sweep_run.RunStore(store.folder).records(3)) == [0, 1]
    assert capsys.readouterr().err.splitlines() == warnings[1:]  # run 1's record replaced: not warned about


def test_a_resume_runs_again_a_run_of_another_schema(tmp_path, fmu_dir, capsys):
    store = _planned(tmp_path)
    store.runs_path.write_text(json.dumps(OLD_RECORD) + "\n")  # run 0, by a worker of an older pig-transit
    counts = run_sweep(load_sweep(tmp_path / "out.toml"), store.folder, workers=1, fmu_dir=fmu_dir, progress=False)
    assert counts == {"total": 1, "before": 0, "redo": 0, "ran": 1, "failed": 0}
    assert capsys.readouterr().err.startswith(f"pig-transit sweep: warning: {store.runs_path} line 1: run 0 was "
                                              "written by another pig-transit version (worker host:1)")
    rec = sweep_run.RunStore(store.folder).records(1)
    assert (rec[0]["schema_version"], rec[0]["status"]) == (SCHEMA_VERSION, "not_arrived")
    assert capsys.readouterr().err == ""  # replaced by the run done again


def test_the_records_of_a_lost_task_are_of_this_schema(tmp_path):
    """The driver writes them (a worker died): a resume reads them, and does their runs again."""
    store = _planned(tmp_path, THREE)
    store.append(sweep_run._lost([0, 2], design(load_sweep(tmp_path / "out.toml")), RuntimeError("worker died")))
    found = store.records(3)
    assert list(found) == [0, 2] and all(sweep_run.redone(r) for r in found.values())
