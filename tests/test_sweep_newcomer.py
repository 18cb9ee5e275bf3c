"""Sweeps after a newcomer's run of the README: traces of rigid and compressible lines, a scheduler that does not
answer, charts an earlier report drew, units in the results table's columns.

Short runs in this process (``run_chunk``, as a worker runs them) or on a one-worker local pool.
"""

import csv
import re
import socket

import dask
import pytest
from test_sweep import _write

from pig_transit import sweep_run
from pig_transit.cli import main
from pig_transit.sweep import design, load_sweep
from pig_transit.sweep_report import redraw, results_table
from pig_transit.sweep_run import RunStore, _job, run_chunk, run_sweep, sweep_meta

RIGID = ('[sweep]\nbase = "paper_water"\nstop_time = 300.0\nstep = 0.5\n\n'
         "[grid]\npig.bypass_diameter = {values = [0.3]}\n")
"""One paper_water run of 693 samples: thinned to 500 in its trace."""
COMPRESSIBLE = '[sweep]\nbase = "gas_surge"\nstop_time = 30.0\n\n[grid]\npig.mass = {values = [300.0]}\n'
"""One gas_surge run (a compressible line) of 1644 samples."""
TWO = RIGID.replace("stop_time = 300.0\nstep = 0.5", "stop_time = 20.0").replace("[0.3]", "[0.2, 0.3]")
"""Two short paper_water runs."""
ARRIVING = ('[sweep]\nbase = "paper_water"\n\n[grid]\npig.bypass_diameter = {values = [0.2, 0.25, 0.3]}\n')
"""Three whole paper_water transits: every chart but the grid map has something to show."""
RIGID_HEADER = ("time [s],position [m],speed [m/s],acceleration [m/s2],driving_force [N],friction_force [N],"
                "pressure_drop [Pa],flow_rate [m3/s],inlet_pressure [Pa],pressure_upstream [Pa],"
                "pressure_downstream [Pa],receiver_pressure [Pa],elevation [m],bypass_diameter [m],"
                "fluid_velocity [m/s],inclination [rad],stuck [1],out_of_map [1]")


def _in_process(tmp_path, text, fmu_dir, traces=False):
    """An output folder holding every run of the sweep ``text``, run in this process."""
    sweep = load_sweep(_write(tmp_path, text))
    plan = design(sweep)
    meta = sweep_meta(sweep, plan)
    store = RunStore(tmp_path / "out")
    store.begin(meta)
    store.append(run_chunk(_job(sweep, meta, traces, fmu_dir, None), list(enumerate(plan))))
    return store


def _trace(folder):
    with (folder / "traces" / "run-000000.csv").open(newline="") as fh:
        return list(csv.reader(fh))


def test_a_sweep_with_traces_keeps_each_runs_thinned_trace(tmp_path, fmu_dir):
    """Before: every run with ``traces`` crashed the sweep writing its trace, before its record was saved."""
    counts = run_sweep(load_sweep(_write(tmp_path, RIGID)), tmp_path / "out", workers=1, traces=True,
                       fmu_dir=fmu_dir, progress=False)
    assert (counts["ran"], counts["failed"]) == (1, 0)
    rows = _trace(tmp_path / "out")
    assert ",".join(rows[0]) == RIGID_HEADER
    assert len(rows) == 1 + 500  # the README's 500 samples per run (501 before: every n-th and the last)
    assert (float(rows[1][0]), float(rows[-1][0])) == (0.0, RunStore(tmp_path / "out").records()[0]["summary"][
        "elapsed_time [s]"])  # the first sample and the last


def test_a_compressible_lines_trace_has_its_own_columns(tmp_path, fmu_dir):
    """Before: the rigid line's columns only, whatever the line (and the crash of the test above)."""
    rows = _trace(_in_process(tmp_path, COMPRESSIBLE, fmu_dir, traces=True).folder)
    header = ",".join(rows[0])
    assert header.startswith(RIGID_HEADER + ",outlet_pressure [Pa],fluid_density [kg/m3],inlet_mass_flow [kg/s],"
                             "outlet_mass_flow [kg/s],line_mass [kg],pressure_profile_00 [Pa],")
    assert len(rows) == 1 + 500 and all(len(row) == len(rows[0]) for row in rows)


def test_a_trace_that_cannot_be_written_keeps_its_runs_record(tmp_path, fmu_dir, capsys, monkeypatch):
    def full_disk(table, fh):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(sweep_run, "write_table", full_disk)
    store = _in_process(tmp_path, RIGID, fmu_dir, traces=True)
    assert [r["status"] for r in store.records().values()] == ["not_arrived"]
    assert capsys.readouterr().err == (f"pig-transit sweep: warning: {store.folder}/traces/run-000000.csv: not "
                                       "written (No space left on device); run 0 is recorded in runs.jsonl, "
                                       "without its trace\n")


def test_a_scheduler_that_does_not_answer_is_refused_naming_it(tmp_path, capsys):
    """Before: Dask's OSError traceback after 30 s, and the folder left INCOMPLETE with a sweep.json."""
    with socket.socket() as closed:  # a port of this machine nothing listens on
        closed.bind(("127.0.0.1", 0))
        address = f"tcp://127.0.0.1:{closed.getsockname()[1]}"
        with dask.config.set({"distributed.comm.timeouts.connect": "0.2s"}):
            status = main(["sweep", str(_write(tmp_path, TWO)), "--out", str(tmp_path / "out"),
                           "--scheduler", address, "--quiet"])
    assert status == 2
    assert capsys.readouterr().err == (f"pig-transit sweep: error: no dask.distributed scheduler answered at {address} "
                                       f"(Timed out trying to connect to {address} after 0.2 s): start it, or check "
                                       "the address; the wait is Dask's distributed.comm.timeouts.connect\n")
    assert not (tmp_path / "out").exists()  # refused before any file was written: the folder made is removed


@pytest.mark.parametrize("command", [["SPEC", "--out", "OUT", "--workers", "1", "--quiet"], ["--report", "OUT"]],
                         ids=["resumed", "report"])
def test_a_sweep_without_plots_removes_an_earlier_reports_charts(tmp_path, fmu_dir, capsys, command):
    """Before: the PNGs of an earlier report (of fewer runs) stayed beside the new table and answer."""
    store = _in_process(tmp_path, ARRIVING, fmu_dir)  # every run done: the resume starts no pool
    redraw(store.folder)
    assert sorted(p.name for p in store.folder.glob("*.png")) == ["arrival_times.png", "sensitivity.png",
                                                                   "speed_envelope.png"]
    args = [str(tmp_path / "sweep.toml") if a == "SPEC" else str(store.folder) if a == "OUT" else a for a in command]
    assert main(["sweep", *args, "--no-plots"]) == 0
    assert capsys.readouterr().err == ("pig-transit sweep: removed speed_envelope.png, arrival_times.png, "
                                       f"sensitivity.png from {store.folder}: an earlier report's charts, not drawn "
                                       "by this report (--no-plots)\n")
    assert not list(store.folder.glob("*.png"))


def test_every_number_of_the_results_table_carries_its_unit(tmp_path, fmu_dir):
    """Before: ``run_wall_s``, ``steps``, ``stalls.count``, ``stall_durations [s].count`` (a count in s) and
    ``speed_window [m/s][0]``."""
    store = _in_process(tmp_path, TWO, fmu_dir)
    table = results_table(store.meta(), list(store.records().values()))
    numbers = [c for c, v in table.items() if all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in v)]
    assert "run_wall_time [s]" in numbers and "steps [1]" in numbers and "stalls.count [1]" in numbers
    unitless = [c for c in numbers if not re.fullmatch(r".+ \[[^\[\]]+\]", c)]
    assert unitless == ["run", "schema_version"]  # the run's index, the summary's version
