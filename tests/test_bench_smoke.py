"""The bench/ scripts run from a clean checkout, as a user runs them (tiny sizes; no timing asserted).

Each script runs in its own interpreter, as from the command line: a bench
loads and unloads several distinct pythonfmu libraries (its trivial
baselines), which we keep out of the test process.
"""

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def bench_cache(tmp_path_factory):
    """One FMU cache for all the bench scripts of this module."""
    return tmp_path_factory.mktemp("bench_cache")


@pytest.mark.parametrize(("script", "args", "summary"), [
    ("step_cost.py", ["--steps", "400", "--rounds", "1"], "step_cost: ratio"),
    ("profile_step.py", ["--steps", "50", "--top", "3", "--survey-points", "101"], "profile_step: sine flow"),
    ("transit.py", ["--scenario", "paper_water", "--rounds", "1", "--survey-points", "101", "--sizes", "10", "1000",
                    "--size-stop", "100"], "transit: wall"),
    ("accuracy.py", ["--scenario", "paper_water", "--steps", "5", "10"], "accuracy: spread"),
    ("startup.py", ["--repeats", "1"], "startup: slowest FMU"),
    ("memory.py", ["--steps", "2000"], "memory: largest growth"),
    ("hosts.py", ["--steps", "12"], "hosts: largest cross-host speed difference"),
    ("fmu_steps.py", ["--steps", "0.5", "5", "--end", "10"], "fmu_steps: worst speed difference"),
    ("compressible.py", ["--cells", "40", "--end", "20", "--sweep-end", "5", "--sweep-cells", "20", "40", "--fmu"],
     "compressible: wall"),
    ("sweep.py", ["--runs", "4", "--rounds", "1", "--memory-runs", "12"], "sweep: overhead"),
    ("coupled_cost.py", ["--survey-points", "101"], "coupled_cost: the same PIG calls"),
    ("loader_exit.py", ["--runs", "1", "--rounds", "2", "--python-runs", "1"], "loader_exit:"),
    ("signals.py", ["--runs", "1"], "signals: runs not stopped as documented"),
    ("face_blips.py", ["--cells", "25"], "face_blips: median"),
    ("gas_checks.py", ["joukowsky", "face_crossings"], "gas_checks: 2 checks printed"),
])
def test_bench_script_runs(script, args, summary, bench_cache):
    env = {**os.environ, "PIG_TRANSIT_CACHE": str(bench_cache)}
    proc = subprocess.run([sys.executable, str(ROOT / "bench" / script), *args], cwd=ROOT, env=env,
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert proc.stdout.strip().splitlines()[-1].startswith(summary)
