"""The bench/ scripts run from a clean checkout (tiny sizes; no timing is asserted)."""

import runpy
import sys
from pathlib import Path

import pytest

BENCH = Path(__file__).resolve().parent.parent / "bench"


@pytest.fixture(scope="module")
def bench_cache(tmp_path_factory):
    """One FMU cache for all the bench scripts of this module."""
    return tmp_path_factory.mktemp("bench_cache")


@pytest.mark.parametrize(("script", "args", "summary"), [
    ("step_cost.py", ["--steps", "400"], "step_cost: ratio"),
    ("transit.py", ["--scenario", "paper_water"], "transit: wall"),
    ("accuracy.py", ["--scenario", "paper_water", "--steps", "5", "10"], "accuracy: spread"),
    ("startup.py", ["--repeats", "1"], "startup: slowest FMU"),
    ("memory.py", ["--steps", "2000"], "memory: largest growth"),
])
def test_bench_script_runs(script, args, summary, monkeypatch, capsys, bench_cache):
    monkeypatch.setenv("PIG_TRANSIT_CACHE", str(bench_cache))
    monkeypatch.setattr(sys, "argv", [script, *args])
    with pytest.raises(SystemExit) as done:
        runpy.run_path(str(BENCH / script), run_name="__main__")
    assert done.value.code == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert lines[-1].startswith(summary)
