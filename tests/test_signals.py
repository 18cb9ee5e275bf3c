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
