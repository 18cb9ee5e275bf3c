"""A refused step or stop time is named as it came: an argument by the caller's name for it, a scenario's value
by its file and field, an SSP archive's by its SSD; a step above the stop time says which stop time it is and
where that came from. Every check is made before any FMU (``fmu_dir`` is an empty folder here).

Before: ``step = 700.0 s: must be finite and > 0.0 and <= 600.0`` for ``pig-transit run paper_water --step
700``, naming neither the option nor the scenario's stop time; an archive's own stop time of 0 was refused as
``stop_time = 0.0 s``.
"""

import math
import zipfile

import pytest

from pig_transit.config import ScenarioError, load_scenario
from pig_transit.master import RUN_TIME_NAMES, run_scenario
from pig_transit.ssp import SCENARIO_NAME, SSD_NAME, export_ssp, run_ssp, system_structure

OPTIONS = ("--step", "--stop-time")
"""The names the command line gives (``time_names``)."""
PAPER = load_scenario("paper_water")
"""Stop time 600 s, step 1 s."""
RULE = "must be finite and > 0.0 and <= the stop time"


def test_the_scenario_is_as_the_cases_assume():
    assert (PAPER.run.stop_time, PAPER.run.step) == (600.0, 1.0)
    assert RUN_TIME_NAMES == ("step", "stop_time")


@pytest.mark.parametrize(("times", "message"), [
    # the keywords' names by default; the scenario's own stop time named by its file
    ({"step": 700}, f"step = 700 s: {RULE} 600.0 s ({PAPER.path}: run.stop_time)"),  # as written: 700
    ({"step": 700.0, "time_names": OPTIONS}, f"--step = 700.0 s: {RULE} 600.0 s ({PAPER.path}: run.stop_time)"),
    ({"step": 0.0, "time_names": OPTIONS}, f"--step = 0.0 s: {RULE} 600.0 s ({PAPER.path}: run.stop_time)"),
    ({"step": math.nan}, f"step = nan s: {RULE} 600.0 s ({PAPER.path}: run.stop_time)"),
    ({"step": 100.0, "stop_time": 50.0, "time_names": OPTIONS}, f"--step = 100.0 s: {RULE} 50.0 s (--stop-time)"),
    # the scenario's own step (1 s) above a stop time given: the step named by its file, the stop time as given
    ({"stop_time": 0.5, "time_names": OPTIONS}, f"{PAPER.path}: run.step = 1.0 s: {RULE} 0.5 s (--stop-time)"),
    ({"stop_time": 0.5}, f"{PAPER.path}: run.step = 1.0 s: {RULE} 0.5 s (stop_time)"),
    ({"stop_time": -1, "time_names": OPTIONS}, "--stop-time = -1 s: must be finite and > 0.0"),
    ({"stop_time": math.inf}, "stop_time = inf s: must be finite and > 0.0"),
    ({"step": "1", "time_names": OPTIONS}, "--step = '1': must be a number [s]"),
])
def test_run_scenario_names_a_refused_step_or_stop_time_as_it_came(times, message, tmp_path):
    with pytest.raises(ScenarioError) as info:
        run_scenario(PAPER, fmu_dir=tmp_path, **times)
    assert str(info.value) == message


def test_export_ssp_names_them_so_too(tmp_path):
    with pytest.raises(ScenarioError) as info:
        export_ssp(PAPER, tmp_path / "p.ssp", fmu_dir=tmp_path, step=700.0, time_names=OPTIONS)
    assert str(info.value) == f"--step = 700.0 s: {RULE} 600.0 s ({PAPER.path}: run.stop_time)"
    assert not (tmp_path / "p.ssp").exists()


STEP, STOP = 0.5, 60.0
"""The crafted archive's fixed step and stop time [s]."""


def archive(tmp_path, step: float = STEP, stop: float = STOP):
    """An archive of paper_water's SSD (start values left out: refused before any FMU) and scenario file."""
    path = tmp_path / "crafted.ssp"
    with zipfile.ZipFile(path, "w") as z:
        z.writestr(SSD_NAME, system_structure(PAPER, {"line": {}, "pig": {}}, step, stop))
        z.write(PAPER.path, SCENARIO_NAME)
    return path


def test_run_ssp_names_the_archives_own_step_and_stop_time_by_its_ssd(tmp_path):
    path = archive(tmp_path)
    where = f"{path}: {SSD_NAME}"
    cases = [
        ({"step": 100.0, "time_names": OPTIONS}, f"--step = 100.0 s: {RULE} 60.0 s ({where}: DefaultExperiment "
                                                 "stopTime)"),
        ({"stop_time": 0.25, "time_names": OPTIONS}, f"{where}: FixedStepAlgorithm baseStepSize = 0.5 s: {RULE} "
                                                     "0.25 s (--stop-time)"),
        ({"step": 2.0, "stop_time": 1.0}, f"step = 2.0 s: {RULE} 1.0 s (stop_time)"),
    ]
    for times, message in cases:
        with pytest.raises(ScenarioError) as info:
            run_ssp(path, **times)
        assert str(info.value) == message


@pytest.mark.parametrize(("step", "stop", "shown"), [
    (100.0, STOP, f"FixedStepAlgorithm baseStepSize = 100.0 s: {RULE} 60.0 s ({{where}}: DefaultExperiment "
                  "stopTime)"),
    (STEP, 0.0, "DefaultExperiment stopTime = 0.0 s: must be finite and > 0.0"),
])
def test_an_archives_own_step_or_stop_time_out_of_range_is_refused_naming_its_ssd(tmp_path, step, stop, shown):
    """Before: ``step = 100.0 s: ... <= 60.0`` and ``stop_time = 0.0 s: ...``, naming neither file nor field."""
    path = archive(tmp_path, step, stop)
    where = f"{path}: {SSD_NAME}"
    with pytest.raises(ScenarioError) as info:
        run_ssp(path)
    assert str(info.value) == f"{where}: {shown.format(where=where)}"


def test_a_sweeps_step_above_its_stop_time_is_refused_when_the_sweep_is_read(tmp_path):
    """``sweep.step`` against ``sweep.stop_time``, as ``run.step`` against ``run.stop_time``. Before: every run
    refused one by one, each as ``step = 30.0 s: ... <= 20.0``."""
    from pig_transit.sweep import SweepError, load_sweep

    path = tmp_path / "s.toml"
    path.write_text('[sweep]\nbase = "paper_water"\nstop_time = 20.0\nstep = 30.0\n\n[grid]\n'
                    "pig.bypass_diameter = {values = [0.3]}\n")
    with pytest.raises(SweepError) as info:
        load_sweep(path)
    assert str(info.value) == f"{path}: sweep.step = 30.0 s: {RULE} 20.0 s ({path}: sweep.stop_time)"


@pytest.mark.parametrize(("times", "message"), [
    ("step = 700.0", "{sweep}: sweep.step = 700.0 s: {rule} 600.0 s ({base}: run.stop_time)"),
    ("stop_time = 0.5", "{base}: run.step = 1.0 s: {rule} 0.5 s ({sweep}: sweep.stop_time)"),
])
def test_a_sweeps_time_against_its_base_scenarios_is_refused_when_the_sweep_is_read(times, message, tmp_path):
    """A step or stop time of the sweep's own against the base scenario's, which no factor draws: every run would be
    refused, so the sweep is, naming both files' keys. Before: it started, and each run was refused (as ``step =
    700.0 s: ... <= 600.0`` at first)."""
    from pig_transit.sweep import SweepError, load_sweep

    path = tmp_path / "s.toml"
    path.write_text(f'[sweep]\nbase = "paper_water"\n{times}\n\n[grid]\npig.bypass_diameter = {{values = [0.3]}}\n')
    with pytest.raises(SweepError) as info:
        load_sweep(path)
    assert str(info.value) == message.format(sweep=path, base=PAPER.path, rule=RULE)


def test_a_sweeps_step_against_a_drawn_stop_time_is_left_to_each_run(tmp_path):
    """Where a factor draws ``run.stop_time``, some runs may hold: each is checked as it starts."""
    from pig_transit.sweep import load_sweep

    path = tmp_path / "s.toml"
    path.write_text('[sweep]\nbase = "paper_water"\nstep = 30.0\n\n[grid]\nrun.stop_time = {values = [20.0, 60.0]}\n')
    assert load_sweep(path).step == 30.0


@pytest.mark.parametrize(("sweep_times", "grid", "shown"), [
    # before: named the base file's run.stop_time (600.0 there), not the grid's 2.0
    ("step = 5.0\n", "run.stop_time = {values = [2.0]}",
     "{path}: sweep.step = 5.0 s: " + RULE + " 2.0 s ({path}: this sweep run's run.stop_time)"),
    # before: "<base file>: run.step = 30.0 s" (1.0 there)
    ("stop_time = 20.0\n", "run.step = {values = [30.0]}",
     "{path}: this sweep run's run.step = 30.0 s: " + RULE + " 20.0 s ({path}: sweep.stop_time)"),
])
def test_a_step_or_stop_time_a_sweep_run_drew_is_named_by_the_sweep_file(tmp_path, sweep_times, grid, shown):
    """A ``run.step`` or ``run.stop_time`` of the grid or random factors, refused against the sweep's own stop
    time or step, is the sweep file's value, not the base scenario file's."""
    from pig_transit import sweep_run
    from pig_transit.sweep import design, load_sweep

    path = tmp_path / "s.toml"
    path.write_text(f'[sweep]\nbase = "paper_water"\n{sweep_times}\n[grid]\n{grid}\n')
    sweep = load_sweep(path)
    job = sweep_run._job(sweep, {"stations [m]": None}, False, tmp_path, None)
    record = sweep_run._run_one(job, None, 0, design(sweep)[0])
    assert (record["status"], record["reason"]) == ("refused", shown.format(path=path))


@pytest.mark.parametrize(("run", "source"), [("step = 1.0\n", "run.step"), ("", "the default of run.step")])
def test_a_held_step_above_the_step_names_where_the_step_came_from(tmp_path, run, source):
    """Before: "(run.step)" also for a file without run.step, its default 1 s."""
    path = tmp_path / "held.toml"
    path.write_text(PAPER.path.read_text().replace("step = 1.0\n", run + "held_step = 2.0\n"))
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    assert str(info.value) == f"{path}: run.held_step = 2.0 s: must be finite and > 0.0 and <= the step 1.0 s " \
                              f"({source})"
