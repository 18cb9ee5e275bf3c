"""Ctrl-C and SIGTERM stop a command the same way: a sweep on its local pool, and the handlers left as found.

A sweep is run as the command line runs it, in a process group of its own (a terminal sends Ctrl-C to the
whole group, its worker processes too; ``timeout`` and job schedulers send SIGTERM to the group, ``kill``
to the process). ``pig-transit run`` under a signal: ``tests/test_cli.py``.
"""

import contextlib
import json
import os
import signal
import subprocess
import sys
import time

import pytest
from test_sweep import _write

from pig_transit.cli import main
from pig_transit.config import load_scenario
from pig_transit.interrupts import Interrupted, terminable
from pig_transit.master import run_scenario

RUNS = 40
"""Runs of the sweep below: a few tenths of a second each, many more than are done before the signal."""
SWEEP = ('[sweep]\nbase = "crude_trunkline"\nstop_time = 3000.0\n\n[grid]\n'
         f"pig.bypass_diameter = {{values = {[round(0.2 + 0.002 * k, 3) for k in range(RUNS)]}}}\n")


def _signalled_sweep(tmp_path, cache, signum: int, group: bool):
    """Start ``pig-transit sweep`` on a one-worker pool, send ``signum`` (to its process group if ``group``)
    once a run is saved; ``(exit status, stderr, output folder)``."""
    out = tmp_path / "out"
    env = dict(os.environ, PIG_TRANSIT_CACHE=str(cache))
    proc = subprocess.Popen([sys.executable, "-m", "pig_transit.cli", "sweep", str(_write(tmp_path, SWEEP)),
                             "--out", str(out), "--workers", "1", "--chunk", "1", "--quiet"],
                            env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)
    try:
        runs = out / "runs.jsonl"
        deadline = time.monotonic() + 60
        while not (runs.is_file() and runs.stat().st_size) and time.monotonic() < deadline and proc.poll() is None:
            time.sleep(0.05)
        (os.killpg if group else os.kill)(proc.pid, signum)
        _, err = proc.communicate(timeout=60)
    finally:
        with contextlib.suppress(ProcessLookupError):  # whatever is left of the group
            os.killpg(proc.pid, signal.SIGKILL)
    return proc.returncode, err, out


@pytest.mark.parametrize(("signum", "group", "status", "how"), [
    # before: every worker process printed its own KeyboardInterrupt traceback above the message
    (signal.SIGINT, True, 130, "interrupted"),
    # before: Python died silently (exit -15): no message, no results table, only a semaphore leak warning
    (signal.SIGTERM, True, 143, "terminated (SIGTERM)"),
    (signal.SIGTERM, False, 143, "terminated (SIGTERM)"),
], ids=["ctrl-c at a terminal", "SIGTERM to the group", "SIGTERM to the process"])
def test_a_signal_stops_a_sweep_keeping_its_runs_with_one_message(tmp_path, cache, signum, group, status, how):
    code, err, out = _signalled_sweep(tmp_path, cache, signum, group)
    kept = len((out / "runs.jsonl").read_text().splitlines())
    assert (code, err) == (status, f"pig-transit sweep: {how}: {kept} of {RUNS} runs kept in {out}; run the same "
                                   "command again to do the rest\n")
    assert 1 <= kept < RUNS and (out / "INCOMPLETE").exists()
    assert len(json.loads((out / "sweep.json").read_text())["plan"]) == RUNS
    assert f"partial sweep: {RUNS - kept} of {RUNS} runs not run yet" in (out / "answer.txt").read_text()
    assert (out / "results.parquet").exists() or (out / "results.csv").exists()


def test_the_command_line_leaves_the_signal_handlers_as_it_found_them(capsys):
    def mine(signum, frame):
        pass

    previous = signal.signal(signal.SIGTERM, mine)
    try:
        assert main(["steady", "--no-plots"]) == 0
        assert signal.getsignal(signal.SIGTERM) is mine
        assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
    finally:
        signal.signal(signal.SIGTERM, previous)


def test_sigterm_in_the_stepping_loop_stops_the_run_between_steps(fmu_dir):
    """The master holds SIGTERM back as it holds Ctrl-C, then raises it as a KeyboardInterrupt of its own."""
    calls = []

    def progress(t, x):
        calls.append(t)
        if len(calls) == 3:
            os.kill(os.getpid(), signal.SIGTERM)

    with terminable():
        outer = signal.getsignal(signal.SIGTERM)
        with pytest.raises(Interrupted) as info:
            run_scenario(load_scenario("paper_water"), stop_time=60.0, fmu_dir=fmu_dir, progress=progress)
        assert signal.getsignal(signal.SIGTERM) is outer  # the loop's own handler is gone again
    assert info.value.signum == signal.SIGTERM and len(calls) == 3


def _signal_from_the_fmus(monkeypatch, name: str, signum: int, when=lambda slave, *args: True) -> list:
    """Make the FMUs' own Python code send ``signum`` to this process from ``fmu_support.<name>`` (the first
    call ``when(slave, *args)`` holds); returns the list the signal is recorded in once sent."""
    from pig_transit_fmu import fmu_support

    original, sent = getattr(fmu_support, name), []

    def sending(slave, *args, **kwargs):
        if not sent and when(slave, *args):
            sent.append(type(slave).__name__)
            os.kill(os.getpid(), signum)
        return original(slave, *args, **kwargs)

    monkeypatch.setattr(fmu_support, name, sending)
    return sent


STAGES = {  # where in the FMUs' lifetime the signal comes, from inside their Python code
    # before: "Exception: Failed to instantiate model" (master.py, _Slave.__init__), a traceback, exit 1
    "instantiated": ("ready", lambda slave, *args: type(slave).__name__ == "PigTransit"),
    # before: "PigTransit refused the scenario: Fatal py exception ... [exitInitializationMode]", exit 2
    "started": ("check_bounds", lambda slave, *args: type(slave).__name__ == "PigTransit"),
    # before: the signal was lost in fmi2Terminate as the FMUs were freed, the run "done", exit 0
    "freed": ("_settable", lambda slave, *args: slave._phase == "terminated"),
}
RUN_STOPPED = {signal.SIGINT: (130, "\npig-transit run: interrupted; {out} is marked INCOMPLETE\n"),
               signal.SIGTERM: (143, "pig-transit run: terminated (SIGTERM); {out} is marked INCOMPLETE\n")}


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
@pytest.mark.parametrize("stage", STAGES)
def test_a_signal_while_the_fmus_are_made_started_or_freed_stops_the_run_as_ctrl_c_does(cache, tmp_path, monkeypatch,
                                                                                       capsys, stage, signum):
    """The signal is held back from the FMUs' code for their whole lifetime, then raised once they are freed."""
    name, when = STAGES[stage]
    sent = _signal_from_the_fmus(monkeypatch, name, signum, when)
    out = tmp_path / "o"
    assert main(["run", "paper_water", "--out", str(out), "--no-plots", "--quiet"]) == RUN_STOPPED[signum][0]
    assert sent and capsys.readouterr().err == RUN_STOPPED[signum][1].format(out=out)
    assert sorted(p.name for p in out.iterdir()) == [".pig-transit.lock", "INCOMPLETE"]
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


def test_one_deferral_holds_the_signals_over_the_fmus_lifetime_not_one_per_stage(fmu_dir, monkeypatch):
    """The stepping loop takes the flag of the run's deferral rather than holding the signals itself again."""
    from pig_transit import master

    entered = []
    deferred = master.deferred

    def counted():
        entered.append(1)
        return deferred()

    monkeypatch.setattr(master, "deferred", counted)
    run_scenario(load_scenario("paper_water"), stop_time=60.0, fmu_dir=fmu_dir)
    assert entered == [1]


def _signal_while_parsing(signum: int) -> subprocess.CompletedProcess:
    """``pig-transit run --list`` sending itself ``signum`` while its parser is built (options imported)."""
    code = ("import os, signal, sys\nimport pig_transit.cli as cli\nadd = cli._add_map\n"
            f"cli._add_map = lambda sub: (os.kill(os.getpid(), {int(signum)}), add(sub))\n"
            "sys.exit(cli.main(['run', '--list']))\n")
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)


@pytest.mark.parametrize(("signum", "status", "message"), ids=["SIGINT", "SIGTERM"], argvalues=[
    # before: a KeyboardInterrupt traceback, exit 1 (Python's own -2 for a signal at the right moment)
    (signal.SIGINT, 130, "\npig-transit run: interrupted\n"),
    # before: the default SIGTERM action, exit -15, nothing printed
    (signal.SIGTERM, 143, "pig-transit run: terminated (SIGTERM)\n"),
])
def test_a_signal_while_the_arguments_are_parsed_stops_the_command_as_ctrl_c_does(signum, status, message):
    proc = _signal_while_parsing(signum)
    assert (proc.returncode, proc.stderr, proc.stdout) == (status, message, "")


def test_the_command_line_imports_nothing_heavy_before_its_handler_is_installed():
    code = ("import sys, pig_transit.cli\n"
            "print(sorted({m.split('.')[0] for m in sys.modules} & {'numpy', 'pig_model', 'dask', 'fmpy'}))")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert (proc.returncode, proc.stdout, proc.stderr) == (0, "[]\n", "")


SMALL = '[sweep]\nbase = "paper_water"\nstop_time = 60.0\n\n[grid]\npig.bypass_diameter = {values = [0.2, 0.3]}\n'
"""A sweep of two short runs, for a signal at a chosen moment of the sweep's life."""


def _sweep(tmp_path, capsys) -> tuple:
    """``pig-transit sweep`` of :data:`SMALL` on one worker: ``(exit status, stderr, output folder)``."""
    out = tmp_path / "out"
    code = main(["sweep", str(_write(tmp_path, SMALL)), "--out", str(out), "--workers", "1", "--chunk", "1",
                 "--quiet", "--no-plots"])
    return code, capsys.readouterr().err, out


def _kill_then(signum: int, function):
    """``function`` that sends ``signum`` to this process first."""
    def sending(*args, **kwargs):
        os.kill(os.getpid(), signum)
        return function(*args, **kwargs)

    return sending


def test_sigterm_while_the_local_pool_starts_names_the_folder_it_leaves_incomplete(tmp_path, fmu_dir, cache, capsys,
                                                                                  monkeypatch):
    """Before: ``pig-transit sweep: terminated (SIGTERM)``, naming no folder, no count."""
    from pig_transit import sweep_run

    monkeypatch.setattr(sweep_run, "local_cluster", _kill_then(signal.SIGTERM, sweep_run.local_cluster))
    code, err, out = _sweep(tmp_path, capsys)
    assert (code, err) == (143, f"pig-transit sweep: terminated (SIGTERM): 0 of 2 runs kept in {out}; run the same "
                                "command again to do the rest\n")
    assert (out / "INCOMPLETE").exists() and (out / "sweep.json").exists()


def test_sigterm_while_the_local_pool_closes_keeps_the_table_of_every_run(tmp_path, fmu_dir, cache, capsys,
                                                                          monkeypatch):
    """Before: the folder was left with runs.jsonl but no results table nor answer.txt."""
    from pig_transit import sweep_run

    def closing_under_sigterm(workers=None):
        cluster = made(workers)
        cluster.close = _kill_then(signal.SIGTERM, cluster.close)
        return cluster

    made = sweep_run.local_cluster
    monkeypatch.setattr(sweep_run, "local_cluster", closing_under_sigterm)
    code, err, out = _sweep(tmp_path, capsys)
    assert (code, err) == (143, f"pig-transit sweep: terminated (SIGTERM): 2 of 2 runs kept in {out}; run the same "
                                "command again to draw the report\n")
    assert (out / "INCOMPLETE").exists() and (out / "results.parquet").exists() and (out / "answer.txt").exists()


def test_a_second_ctrl_c_while_the_table_is_written_does_not_cut_it_short(tmp_path, fmu_dir, cache, capsys,
                                                                          monkeypatch):
    """Before: a second Ctrl-C a moment after the first left no results table."""
    from pig_transit import sweep_report
    from pig_transit.sweep_run import RunStore

    append = RunStore.append

    def append_then_ctrl_c(self, records):  # the first Ctrl-C once the first run is saved
        append(self, records)
        os.kill(os.getpid(), signal.SIGINT)

    monkeypatch.setattr(RunStore, "append", append_then_ctrl_c)
    monkeypatch.setattr(sweep_report, "redraw", _kill_then(signal.SIGINT, sweep_report.redraw))  # the second
    code, err, out = _sweep(tmp_path, capsys)
    assert (code, err) == (130, f"pig-transit sweep: interrupted: 1 of 2 runs kept in {out}; run the same command "
                                "again to do the rest\n")
    assert (out / "results.parquet").exists() and (out / "INCOMPLETE").exists()
    assert "partial sweep: 1 of 2 runs not run yet" in (out / "answer.txt").read_text()
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # ignored while the table was written only


def test_a_signal_once_the_run_completed_its_folder_does_not_call_it_incomplete(cache, tmp_path, monkeypatch, capsys):
    """Before: ``...; OUT is marked INCOMPLETE`` for a folder whose marker was gone, every output written."""
    from pig_transit import report

    monkeypatch.setattr(report, "format_summary", _kill_then(signal.SIGTERM, report.format_summary))
    out = tmp_path / "o"
    assert main(["run", "paper_water", "--out", str(out), "--no-plots", "--quiet"]) == 143
    assert capsys.readouterr().err == "pig-transit run: terminated (SIGTERM)\n"
    assert json.loads((out / "summary.json").read_text())["complete"] and not (out / "INCOMPLETE").exists()


def test_a_signal_whose_exception_is_swallowed_still_stops_the_run(cache, tmp_path, monkeypatch, capsys):
    """Seen in about 1 run in 25 of ``tests/test_cli.py``'s SIGTERM case: the handler's exception, raised inside
    the import system's module-lock weakref callback, was "ignored" by Python, and the run went on to exit 0
    with every output written. The signal is recorded as it is received (``interrupts.RECEIVED``): the next
    hold of the FMUs starts stopped, and the run ends as any other stopped run does."""
    from pig_transit import cli

    real = cli._fmus

    def swallowing():
        with contextlib.suppress(KeyboardInterrupt):  # as a weakref callback's exception is ignored
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(1.0)  # the handler runs here
        return real()

    monkeypatch.setattr(cli, "_fmus", swallowing)
    out = tmp_path / "o"
    assert main(["run", "paper_water", "--out", str(out), "--quiet", "--no-plots"]) == 143
    assert capsys.readouterr().err == f"pig-transit run: terminated (SIGTERM); {out} is marked INCOMPLETE\n"
    assert (out / "INCOMPLETE").exists() and not (out / "trace.csv").exists()
    monkeypatch.setattr(cli, "_fmus", real)
    assert main(["run", "paper_water", "--out", str(out), "--quiet", "--no-plots"]) == 0  # a new command: no signal
