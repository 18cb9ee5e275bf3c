"""Sweeps: the sweep file, the design, runs on Dask (local pool and a scheduler), failures, resume, report.

Short paper_water runs (a few hundred steps each) on a two-worker LocalCluster started once here.
"""

import dataclasses
import json
import math
import os
import sys

import numpy as np
import pytest

from pig_transit.config import load_scenario
from pig_transit.master import FmuInstances, SimulationError, run_scenario
from pig_transit.report import summarise
from pig_transit.sweep import SweepError, design, flatten_summary, load_sweep, scenario_for
from pig_transit.sweep_report import redraw
from pig_transit.sweep_run import RunStore, run_sweep

STOP = 120.0  # shortened paper_water runs [s]
GRID = f"""
[sweep]
base = "paper_water"
stop_time = {STOP}

[grid]
pig.bypass_diameter = {{values = [0.2, 0.3]}}
pig.friction_coefficient = {{start = 0.4, stop = 0.5, num = 2}}
"""
MONTE_CARLO = f"""
[sweep]
base = "paper_water"
stop_time = {STOP}
samples = 4
seed = 7
sampling = "SAMPLING"

[random]
pig.friction_coefficient = {{dist = "uniform", low = 0.35, high = 0.65}}
pig.mass = {{dist = "lognormal", median = 1500.0, sigma = 0.2}}
"""


def _write(tmp_path, text, name="sweep.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def _steady(summary):
    """A summary without its wall time, NaN as None (as stored)."""
    return {k: (None if isinstance(v, float) and math.isnan(v) else v) for k, v in summary.items()
            if not k.startswith("wall_time")}


def _results(folder):
    return {i: (r["status"], r["inputs"], _steady(r["summary"])) for i, r in RunStore(folder).records().items()}


@pytest.fixture(scope="module")
def scheduler():
    from dask.distributed import LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address="127.0.0.1:0") as cluster:  # as local_cluster: no port 8787
        yield cluster.scheduler_address


def test_grid_gives_the_summaries_of_single_runs(tmp_path, fmu_dir, scheduler):
    sweep = load_sweep(_write(tmp_path, GRID))
    # one task of 4 runs: one worker runs them on the same instances, reset between runs
    counts = run_sweep(sweep, tmp_path / "out", scheduler=scheduler, fmu_dir=fmu_dir, progress=False, chunk=4)
    assert counts == {"total": 4, "before": 0, "redo": 0, "ran": 4, "failed": 0}
    assert len({r["worker"] for r in RunStore(tmp_path / "out").records().values()}) == 1
    got = _results(tmp_path / "out")
    for i, (d, mu) in enumerate([(0.2, 0.4), (0.2, 0.5), (0.3, 0.4), (0.3, 0.5)]):
        sc = load_scenario("paper_water")
        sc = dataclasses.replace(sc, pig=dataclasses.replace(sc.pig, bypass_diameter=d, friction_coefficient=mu))
        alone = _steady(flatten_summary(summarise(run_scenario(sc, stop_time=STOP, fmu_dir=fmu_dir,
                                                               progress=False))))
        assert got[i] == ("not_arrived", {"pig.bypass_diameter": d, "pig.friction_coefficient": mu}, alone)


def _pig(scenario, **changes):
    """``scenario`` with ``[pig]`` values changed past the schema's checks."""
    return dataclasses.replace(scenario, pig=dataclasses.replace(scenario.pig, **changes))


def test_reset_instances_give_the_traces_of_fresh_ones(fmu_dir):
    """Runs on instances reset between runs (after other parameters, the controller FMU, a refused run) equal
    the same runs on fresh instances bit for bit."""
    water = load_scenario("paper_water")
    heavy = _pig(water, mass=1900.0, friction_coefficient=0.6, bypass_diameter=0.25)
    control = load_scenario("speed_control")
    with FmuInstances(fmu_dir) as pool:
        runs = [(sc, run_scenario(sc, stop_time=STOP, instances=pool)) for sc in (heavy, control, water, heavy)]
        with pytest.raises(SimulationError, match=r"PigTransit refused the scenario: .*pig_mass = -1\.0"):
            run_scenario(_pig(water, mass=-1.0), stop_time=STOP, instances=pool)
        runs += [(sc, run_scenario(sc, stop_time=STOP, instances=pool)) for sc in (water, control)]
    for sc, reused in runs:
        fresh = run_scenario(sc, stop_time=STOP, fmu_dir=fmu_dir)
        assert reused.trace.keys() == fresh.trace.keys()
        for column, values in fresh.trace.items():
            np.testing.assert_array_equal(reused.trace[column], values, err_msg=column)
        assert _steady(flatten_summary(summarise(reused))) == _steady(flatten_summary(summarise(fresh)))


def test_reset_instance_holds_every_start_value(fmu_dir):
    """After a run that set parameters off their start values, a reset instance holds every start value."""
    sc = _pig(load_scenario("speed_control"), mass=1900.0, friction_coefficient=0.6)
    with FmuInstances(fmu_dir) as pool:
        run_scenario(sc, stop_time=STOP, instances=pool)
        for model, name in (("PipelineFlow", "line"), ("PigTransit", "pig"), ("SpeedController", "ctrl")):
            slave = pool.take(model, name, [])
            starts = {v.name: v for v in slave.md.modelVariables if v.start is not None}
            if model == "PigTransit":  # the run set them otherwise
                assert (float(starts["pig_mass"].start), float(starts["friction_coefficient"].start)) != (1900.0, 0.6)
            slave.fmu.setupExperiment(startTime=0.0)
            slave.fmu.enterInitializationMode()
            reals = [v for v in starts.values() if v.type == "Real"]
            strings = [v for v in starts.values() if v.type == "String"]
            assert slave.fmu.getReal([v.valueReference for v in reals]) == [float(v.start) for v in reals]
            assert slave.fmu.getString([v.valueReference for v in strings]) == [v.start.encode() for v in strings]
            pool.give_back({name: slave}, reuse=False)


@pytest.mark.parametrize("sampling", ["latin_hypercube", "monte_carlo"])
def test_seeded_design_is_reproducible_and_latin_hypercube_stratified(tmp_path, sampling):
    sweep = load_sweep(_write(tmp_path, MONTE_CARLO.replace("SAMPLING", sampling)))
    first, again = design(sweep), design(load_sweep(sweep.path))
    assert first == again
    other = design(load_sweep(_write(tmp_path, MONTE_CARLO.replace("SAMPLING", sampling).replace("7", "8"), "o.toml")))
    assert first != other
    strata = sorted(int((r["pig.friction_coefficient"] - 0.35) / 0.3 * 4) for r in first)
    if sampling == "latin_hypercube":  # one sample in each quarter of the range
        assert strata == [0, 1, 2, 3]


def test_seeded_monte_carlo_sweep_reproducible_bit_for_bit(tmp_path, fmu_dir, scheduler):
    path = _write(tmp_path, MONTE_CARLO.replace("SAMPLING", "monte_carlo"))
    for out in ("a", "b"):
        run_sweep(load_sweep(path), tmp_path / out, scheduler=scheduler, fmu_dir=fmu_dir, progress=False)
    a, b = _results(tmp_path / "a"), _results(tmp_path / "b")
    assert len(a) == 4 and a == b
    assert len({json.dumps(v[2], sort_keys=True) for v in a.values()}) == 4  # the samples differ


def test_failed_runs_are_recorded_and_the_others_complete(tmp_path, fmu_dir, scheduler):
    text = GRID.replace("pig.friction_coefficient = {start = 0.4, stop = 0.5, num = 2}",
                        "pig.seal_contact_force = {values = [4.8e4, -1.0, 5.0e6]}")
    text = text.replace("{values = [0.2, 0.3]}", "{values = [0.3]}")
    counts = run_sweep(load_sweep(_write(tmp_path, text)), tmp_path / "out", scheduler=scheduler,
                       fmu_dir=fmu_dir, progress=False)
    assert counts["ran"] == 3 and counts["failed"] == 2
    rec = RunStore(tmp_path / "out").records()
    assert [rec[i]["status"] for i in range(3)] == ["not_arrived", "refused", "stalled"]
    assert rec[1]["reason"].endswith("paper_water.toml: pig.seal_contact_force = -1.0 N: must be finite and >= 0.0 "
                                     "and <= 10000000.0 (the value of pig.seal_contact_force this sweep run "
                                     "drew)"), rec[1]["reason"]
    assert rec[2]["reason"].startswith("stuck at x = 0 m from t = 0 s to the stop time 120 s")
    timeout = _write(tmp_path, text.replace(f"stop_time = {STOP}", "timeout = 1e-6\nstop_time = 600.0"), "t.toml")
    run_sweep(load_sweep(timeout), tmp_path / "t", scheduler=scheduler, fmu_dir=fmu_dir, progress=False)
    rec = RunStore(tmp_path / "t").records()
    assert rec[0]["status"] == "timeout" and "wall time" in rec[0]["reason"]


def test_resume_does_only_missing_runs(tmp_path, fmu_dir, scheduler):
    sweep = load_sweep(_write(tmp_path, GRID))
    out = tmp_path / "out"
    first = run_sweep(sweep, out, scheduler=scheduler, fmu_dir=fmu_dir, progress=False, limit=2, chunk=1)
    assert first["ran"] == 2
    redraw(out, plots=False)
    partial = (out / "answer.txt").read_text()
    assert "partial sweep: 2 of 4 runs not run yet; run the sweep again with the same --out" in partial
    assert "not run yet; worst" in partial  # a grid value with runs missing says so, not "none kept"
    assert "0 failed without a transit (refused, error, timeout), " in partial  # stalled runs have a transit
    with (out / "runs.jsonl").open("a") as fh:  # a crash while writing the next record
        fh.write('{"run": 3, "inputs": {"pig.bypass')
    second = run_sweep(sweep, out, scheduler=scheduler, fmu_dir=fmu_dir, progress=False)
    assert (second["before"], second["ran"]) == (2, 2)
    runs = [json.loads(line)["run"] for line in (out / "runs.jsonl").read_text().splitlines()]
    assert sorted(runs) == [0, 1, 2, 3]
    redraw(out, plots=False)
    assert "not run yet" not in (out / "answer.txt").read_text()
    assert run_sweep(sweep, out, scheduler=scheduler, fmu_dir=fmu_dir, progress=False)["ran"] == 0
    changed = load_sweep(_write(tmp_path, GRID.replace("0.3]", "0.35]"), "changed.toml"))
    with pytest.raises(SweepError, match="holds the results of another sweep"):
        run_sweep(changed, out, scheduler=scheduler, fmu_dir=fmu_dir, progress=False)


def test_local_pool_gives_the_results_of_a_scheduler(tmp_path, fmu_dir, scheduler):
    sweep = load_sweep(_write(tmp_path, GRID))
    run_sweep(sweep, tmp_path / "pool", workers=2, fmu_dir=fmu_dir, progress=False)
    run_sweep(sweep, tmp_path / "cluster", scheduler=scheduler, fmu_dir=fmu_dir, progress=False)
    assert _results(tmp_path / "pool") == _results(tmp_path / "cluster")
    notes = []
    written = {p.name for p in redraw(tmp_path / "pool", notes=notes)}
    assert written == {"results.parquet", "answer.txt", "speed_envelope.png", "grid_map.png", "sensitivity.png"}
    assert notes == ["arrival_times.png: no run arrived, chart not drawn"]  # 120 s of a 1 km line at 2.8 m/s


def test_results_table_falls_back_to_csv_without_pyarrow(tmp_path, fmu_dir, scheduler, monkeypatch):
    sweep = load_sweep(_write(tmp_path, GRID))
    run_sweep(sweep, tmp_path / "out", scheduler=scheduler, fmu_dir=fmu_dir, progress=False, limit=1)
    monkeypatch.setitem(sys.modules, "pyarrow", None)
    paths = redraw(tmp_path / "out", plots=False)
    header = paths[0].read_text().splitlines()[0].split(",")
    assert paths[0].name == "results.csv"
    assert header[:5] == ["run", "status", "reason", "pig.bypass_diameter [m]", "pig.friction_coefficient"]
    assert any(h.startswith("fraction_in_speed_window") for h in header)


def test_setting_a_bypass_diameter_replaces_the_target_speed(tmp_path):
    sweep = load_sweep(_write(tmp_path, '[sweep]\nbase = "crude_trunkline"\n[grid]\npig.bypass_diameter = '
                                        '{values = [0.25]}\npipeline.pump.head = {values = [900]}'))
    sc = scenario_for(sweep.base_path, sweep.base_data, design(sweep)[0])
    assert (sc.pig.bypass_diameter, sc.pig.target_speed, sc.pipeline.pump["head"]) == (0.25, None, 900.0)
    assert sweep.base_data["pig"]["target_speed"] == 2.0  # the base tables are left as read


@pytest.mark.parametrize(("text", "message"), [
    ('[sweep]\nbase = "paper_water"\n[grid]\npig.colour = {values = [1.0]}',
     r"sweep.toml: grid.pig.colour: not a scenario key; allowed in \[pig\]: map, mass, friction_coefficient"),
    ('[sweep]\nbase = "paper_water"\n[random]\nweather.wind = {dist = "normal", mean = 1.0, sd = 0.1}',
     r"sweep.toml: random.weather.wind: not a scenario key; scenario tables: \[scenario\], \[pipeline\]"),
    ('[sweep]\nbase = "paper_water"\n[grid]\npig.bypass_diameter.x = {values = [1.0]}',
     r"grid.pig.bypass_diameter.x: not a scenario key; scenario tables: "),
    ('[sweep]\nbase = "paper_water"\n[grid]\npig.controller = {values = [1.0]}',
     r"sweep.toml: grid.pig.controller is a table: vary the keys inside it \(set_point, kp"),
    ('[sweep]\nbase = "paper_water"\nsample = 3\n[grid]\npig.mass = {values = [1.0]}',
     r"sweep.toml: unknown key sweep.sample; allowed in \[sweep\]: base, samples, seed"),
    ('[sweep]\nbase = "paper_water"\n[random]\npig.mass = {dist = "gamma", mean = 1.0}',
     r"sweep.toml: random.pig.mass.dist = 'gamma': must be one of normal, uniform, lognormal"),
    ('[sweep]\nbase = "paper_water"\n[random]\npig.mass = {dist = "normal", mean = 1.0}',
     r"sweep.toml: random.pig.mass has keys \['dist', 'mean'\]: a normal factor takes dist, mean, sd"),
    ('[sweep]\nbase = "paper_water"\n[grid]\npig.mass = {start = 1.0, stop = 2.0}',
     r"sweep.toml: grid.pig.mass has keys \['start', 'stop'\]: allowed \{values\} or \{start, stop, num\}"),
    ('[sweep]\nbase = "paper_water"\nsamples = 2\n[grid]\npig.mass = {values = [1.0]}',
     r"sweep.toml: sweep.samples = 2: without \[random\] factors every sample is the same run"),
    ('[sweep]\nbase = "everest"\n[grid]\npig.mass = {values = [1.0]}',
     r"sweep.toml: sweep.base: scenario '.*everest': not a bundled scenario"),
    ('[sweep]\nbase = "paper_water"\n[extra]\n', r"sweep.toml: unknown table \[extra\]; allowed: \[sweep\]"),
    ('[sweep]\nbase = "paper_water"\n[grid]\npig.mass = {start = 1.0, stop = 2.0, num = 0}',
     r"sweep.toml: grid.pig.mass.num = 0: must be an integer >= 1$"),
    ('[sweep]\nbase = "paper_water"\n[grid]\npig.mass = {start = 1.0, stop = 2.0, num = 1.5}',
     r"sweep.toml: grid.pig.mass.num = 1.5: must be an integer >= 1$"),
    ('[sweep]\nbase = "paper_water"\n[grid]\npig.mass = {start = nan, stop = 2.0, num = 2}',
     r"sweep.toml: grid.pig.mass.start = nan: must be finite$"),
    ('[sweep]\nbase = "paper_water"\n[random]\npig.mass = {dist = "normal", mean = 1.0, sd = -1.0}',
     r"sweep.toml: random.pig.mass.sd = -1.0: must be finite and > 0$"),
    ('[sweep]\nbase = "paper_water"\nstep = true\n[grid]\npig.mass = {values = [1.0]}',
     r"sweep.toml: sweep.step = True: must be a number \[s\]$"),
    # numbers echoed as written (samples = 0, not 0.0), and a non-finite grid value refused
    ('[sweep]\nbase = "paper_water"\nsamples = 0\n[random]\npig.mass = {dist = "normal", mean = 1.0, sd = 0.1}',
     r"sweep.toml: sweep.samples = 0: must be an integer >= 1$"),
    ('[sweep]\nbase = "paper_water"\n[grid]\npig.mass = {values = [1500.0, nan]}',
     r"sweep.toml: grid.pig.mass.values\[1\] = nan: must be finite$"),
    # every number by pig_model.checks.check_number: infinities, strings, bools, counts and their bounds
    ('[sweep]\nbase = "paper_water"\n[grid]\npig.mass = {values = [1500.0, -inf]}',
     r"sweep.toml: grid.pig.mass.values\[1\] = -inf: must be finite$"),
    ('[sweep]\nbase = "paper_water"\n[grid]\npig.mass = {start = 1.0, stop = inf, num = 2}',
     r"sweep.toml: grid.pig.mass.stop = inf: must be finite$"),
    ('[sweep]\nbase = "paper_water"\n[grid]\npig.mass = {start = "one", stop = 2.0, num = 2}',
     r"sweep.toml: grid.pig.mass.start = 'one': must be a number$"),
    ('[sweep]\nbase = "paper_water"\n[grid]\npig.mass = {start = 1.0, stop = 2.0, num = true}',
     r"sweep.toml: grid.pig.mass.num = True: must be an integer >= 1$"),
    ('[sweep]\nbase = "paper_water"\nseed = -1\n[random]\npig.mass = {dist = "normal", mean = 1.0, sd = 0.1}',
     r"sweep.toml: sweep.seed = -1: must be an integer >= 0$"),
    ('[sweep]\nbase = "paper_water"\nsamples = 2.5\n[random]\npig.mass = {dist = "normal", mean = 1.0, sd = 0.1}',
     r"sweep.toml: sweep.samples = 2.5: must be an integer >= 1$"),
    ('[sweep]\nbase = "paper_water"\n[random]\npig.mass = {dist = "lognormal", median = 0, sigma = 0.1}',
     r"sweep.toml: random.pig.mass.median = 0: must be finite and > 0$"),
    ('[sweep]\nbase = "paper_water"\ntimeout = inf\n[grid]\npig.mass = {values = [1.0]}',
     r"sweep.toml: sweep.timeout = inf s: must be finite and > 0.0$"),
])
def test_bad_sweep_files_are_refused_with_file_key_and_what_is_allowed(tmp_path, text, message):
    with pytest.raises(SweepError, match=message):
        load_sweep(_write(tmp_path, text))


def test_counts_written_as_whole_floats_are_counts(tmp_path):
    """A count is a whole number, as a scenario's cells are (a sweep writes every value as a float)."""
    text = ('[sweep]\nbase = "paper_water"\nsamples = 2.0\n[grid]\npig.mass = {start = 1.0, stop = 2.0, num = 3.0}\n'
            '[random]\npig.friction_coefficient = {dist = "uniform", low = 0.4, high = 0.5}')
    sweep = load_sweep(_write(tmp_path, text))
    assert sweep.samples == 2 and isinstance(sweep.samples, int)
    assert dict(sweep.grid)["pig.mass"] == (1.0, 1.5, 2.0)


def test_bundled_example_is_packaged_and_valid():
    from importlib.resources import files

    sweep = load_sweep(files("pig_transit") / "sweeps" / "bypass_window.toml")
    runs = design(sweep)
    assert [k for k, _ in sweep.grid] == ["pig.bypass_diameter", "pipeline.pump.head"]
    assert len(runs) == np.prod([len(v) for _, v in sweep.grid]) * sweep.samples


def test_progress_bar_shows_done_failed_and_time_left():
    import io

    from pig_transit.sweep_run import _Bar

    stream = io.StringIO()
    bar = _Bar(total=10, before=2, enabled=True, stream=stream)
    bar.t0 -= 4.0  # 4 s ago
    bar.update(6, 1)  # 4 runs in 4 s: 4 left take 4 s
    line = stream.getvalue().splitlines()[-1]
    assert line.startswith("[" + "#" * 18 + " " * 12 + "] 6/10 runs, 1 failed, 60.0 runs/min, ETA 00:00:04")


def test_report_finds_summary_figures_whatever_their_unit_suffix():
    from pig_transit.sweep_report import find_column

    assert find_column(["run", "arrival_time_s"], "arrival_time") == "arrival_time_s"
    assert find_column(["launch.max_speed [m/s]", "max_speed [m/s]"], "max_speed") == "max_speed [m/s]"
    assert find_column(["launch.max_speed [m/s]"], "max_speed") == "launch.max_speed [m/s]"
    assert find_column(["stalls.count"], "stall_events", "stalls") == "stalls.count"
    assert find_column(["launch.max_acceleration [m/s2]"], "max_speed") is None


def test_summary_flattened_whatever_its_keys():
    flat = flatten_summary({"scenario": "x", "arrived": False, "arrival_time [s]": None, "steps": 3,
                            "speed_window [m/s]": [0.5, 4.0], "stalls": [], "stall_durations [s]": [1.0],
                            "launch": {"peak [m/s2]": 1.5}})
    # the unit stays last (a count is [1], not the unit of what it counts)
    assert flat.keys() == {"arrived", "arrival_time [s]", "steps", "speed_window[0] [m/s]", "speed_window[1] [m/s]",
                           "stalls.count [1]", "stall_durations[0] [s]", "launch.peak [m/s2]"}
    assert math.isnan(flat["arrival_time [s]"]) and flat["stalls.count [1]"] == 0.0 and flat["steps"] == 3.0


def test_interrupted_sweep_keeps_its_runs(tmp_path, fmu_dir, scheduler, monkeypatch):
    from pig_transit.sweep_run import SweepInterruptedError

    sweep = load_sweep(_write(tmp_path, GRID))
    append = RunStore.append

    def append_then_ctrl_c(self, records):  # Ctrl-C right after the first task's runs are saved
        append(self, records)
        raise KeyboardInterrupt

    monkeypatch.setattr(RunStore, "append", append_then_ctrl_c)
    with pytest.raises(SweepInterruptedError, match=r"interrupted: 1 of 4 runs kept in .*out; run the same command"):
        run_sweep(sweep, tmp_path / "out", scheduler=scheduler, fmu_dir=fmu_dir, progress=False, chunk=1)
    monkeypatch.undo()
    assert len(RunStore(tmp_path / "out").records()) == 1
    again = run_sweep(sweep, tmp_path / "out", scheduler=scheduler, fmu_dir=fmu_dir, progress=False)
    assert (again["before"], again["ran"]) == (1, 3)


def test_local_pool_workers_run_without_the_dask_profiler():
    import dask
    from dask.distributed import Client

    from pig_transit.sweep_run import local_cluster

    with local_cluster(1) as cluster, Client(cluster) as client:
        got = client.run(lambda: (dask.config.get("distributed.worker.profile.enabled"), os.getpid()))
    assert [enabled for enabled, _ in got.values()] == [False]
    assert [pid for _, pid in got.values()] != [os.getpid()]  # a worker process of its own
    assert dask.config.get("distributed.worker.profile.enabled") is True  # this process's setting is left alone


def test_local_pool_listens_on_a_free_loopback_port_only(recwarn):
    """The local pool's scheduler serves its HTTP endpoints on a free port of the loopback interface.

    Before (``dashboard_address=None``, which Dask reads as its default ``:8787``), every local sweep bound
    Dask's dashboard port on every network interface, or, with the port taken (a user's own Dask, a second
    sweep), warned "Port 8787 is already in use" and took another.
    """
    from pig_transit.sweep_run import local_cluster

    with local_cluster(1) as cluster:
        bound = [sock.getsockname()[:2] for sock in cluster.scheduler.http_server._sockets.values()]
    assert bound and all(host == "127.0.0.1" and port != 8787 for host, port in bound), bound
    assert not [w for w in recwarn if "already in use" in str(w.message)]


def test_default_tasks_last_about_task_seconds_and_shrink_towards_the_end():
    from pig_transit.sweep_run import GUIDED, TASK_SECONDS, _Chunks

    chunks = _Chunks(list(range(1000)), workers=2, fixed=None)
    sizes = [len(chunks.take()) for _ in range(4)]  # no run time known yet: one run each
    chunks.measured([{"run_wall_time [s]": t} for t in (0.1, 0.1, 50.0)] + [{"status": "error"}])
    while chunks.left:
        sizes.append(len(chunks.take()))
    assert sizes[:4] == [1, 1, 1, 1] and sum(sizes) == 1000
    assert max(sizes) * 0.1 <= TASK_SECONDS  # a task of 0.1 s runs (the median) lasts at most TASK_SECONDS
    tail = sizes[sizes.index(max(sizes)):]
    assert tail == sorted(tail, reverse=True) and tail[-1] == 1  # shrinking to single runs at the end
    assert all(k <= math.ceil((1000 - sum(sizes[:i])) / (GUIDED * 2)) for i, k in enumerate(sizes))
    assert len(sizes) < 1000 / (0.5 * TASK_SECONDS / 0.1)  # far fewer tasks than runs
    slow = _Chunks(list(range(10)), workers=2, fixed=None)
    slow.measured([{"run_wall_time [s]": 3.0}])
    assert len(slow.take()) == 1  # runs longer than TASK_SECONDS: one per task
    fixed = _Chunks(list(range(10)), workers=2, fixed=4)
    assert [fixed.take() for _ in range(4)] == [[0, 1, 2, 3], [4, 5, 6, 7], [8, 9], []]
