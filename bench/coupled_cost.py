"""Why the coupled transit costs more than its FMUs' own work (issue 11): the same calls, coupled and alone.

``python bench/coupled_cost.py [--survey-points P] [--counts]``: ``crude_trunkline`` on the ``P``-point
survey profile of ``bench/transit.py`` (default 10,001).

* **The same calls, coupled and alone.** One coupled run times every
  :meth:`pig_model.dynamics.PigDynamics.advance` call the PigTransit FMU makes
  and records its arguments; the same calls are then replayed on a new
  ``PigDynamics`` in a tight loop in this process (``REPLAYS`` times, the
  fastest kept), with the end position checked against the coupled run's.
  Between two steps of the coupled run the master, fmpy, pythonfmu's C++
  layer and the other FMU run: the ratio says how much slower the same
  Python code runs among them.
* **With ``--counts``, per step under valgrind's cachegrind** (cache and branch
  simulation; deterministic, about 5 minutes): instructions, first-level cache
  misses and mispredicted branches of the whole coupled run and of the floor
  (the same master with the do-nothing FMUs of ``bench/transit.py``), each the
  difference of a ``COUNT_STOPS[1]`` s and a ``COUNT_STOPS[0]`` s run, so start-up
  does not count.
"""

import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from common import build_clone, finish, machine
from transit import _with_profile, floor_scenario, survey_profile

import pig_model.dynamics as dynamics
from pig_model.mapio import load_map
from pig_model.profile import load_profile
from pig_transit.config import load_scenario
from pig_transit.master import run_scenario
from pig_transit_fmu.build import ensure_built

REPLAYS = 3
"""Tight-loop replays of the recorded calls; the fastest is reported."""
COUNT_STOPS = (2000.0, 12000.0)
"""Simulated times [s] of the two runs whose counts are subtracted under ``--counts``."""
COUNTED = {"I refs": "instructions", "I1 misses": "instruction-cache misses", "D1 misses": "data-cache misses",
           "Mispredicts": "mispredicted branches"}
"""cachegrind's summary lines, and what each count is."""


def _recorded_run(sc):
    """``(calls, seconds, pig)``: the arguments of every ``PigDynamics.advance`` call of one coupled run, their
    total time [s] inside the run, and the FMU's ``PigDynamics``."""
    calls, spent, pigs = [], [0], []
    advance = dynamics.PigDynamics.advance
    clock = time.perf_counter_ns

    def timed(self, *args):
        if not pigs:
            pigs.append(self)
        calls.append(args)
        t0 = clock()
        advance(self, *args)
        spent[0] += clock() - t0

    dynamics.PigDynamics.advance = timed
    try:
        run_scenario(sc, step=1.0, fmu_dir=ensure_built(), progress=None)
    finally:
        dynamics.PigDynamics.advance = advance
    return calls, spent[0] * 1e-9, pigs[0]


def _replay(sc, calls, coupled) -> float:
    """The fastest of :data:`REPLAYS` tight-loop replays of ``calls`` [s]; checks the end position."""
    best = float("inf")
    for _ in range(REPLAYS):
        pig = dynamics.PigDynamics(load_map(sc.pig.map, density=sc.pipeline.density), coupled.params,
                                   contact=coupled.contact)
        pig.set_medium(*coupled._medium)
        t0 = time.perf_counter()
        for args in calls:
            pig.advance(*args)
        best = min(best, time.perf_counter() - t0)
        if pig.position != coupled.position:
            raise SystemExit(f"replay ended at {pig.position!r} m, the coupled run at {coupled.position!r} m")
    return best


def _counts(profile: Path, floor: bool) -> dict[str, float]:
    """Per step, :data:`COUNTED` of the coupled run (or its floor) between the :data:`COUNT_STOPS`."""
    totals = []
    for stop in COUNT_STOPS:
        cmd = ["valgrind", "--tool=cachegrind", "--cache-sim=yes", "--branch-sim=yes",
               "--cachegrind-out-file=/dev/null", sys.executable, __file__, "--child", str(profile), repr(stop)]
        cmd += ["--floor"] if floor else []
        env = dict(os.environ, PYTHONHASHSEED="0")
        text = subprocess.run(cmd, capture_output=True, text=True, check=True, env=env).stderr
        lines = re.findall(r"== ([A-Za-z0-9 ]+?):\s+([\d,]+)", text)
        totals.append({re.sub(r"\s+", " ", name): int(count.replace(",", "")) for name, count in lines})
    steps = COUNT_STOPS[1] - COUNT_STOPS[0]
    return {what: (totals[1][key] - totals[0][key]) / steps for key, what in COUNTED.items()}


def _child(profile: str, stop: float, floor: bool) -> None:
    """One run for :func:`_counts` (the FMUs built and the clones made beforehand)."""
    sc = _with_profile(load_scenario("crude_trunkline"), Path(profile))
    folder = Path(profile).parent
    if floor:
        sc = floor_scenario(sc, 0.3)  # any bypass: the floor ignores it
    run_scenario(sc, step=1.0, stop_time=stop, fmu_dir=folder if floor else ensure_built(), progress=None)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--survey-points", type=int, default=10001, help="stations of the survey profile")
    ap.add_argument("--counts", action="store_true", help="also count per step under cachegrind (about 5 min)")
    ap.add_argument("--child", nargs=2, help=argparse.SUPPRESS)
    ap.add_argument("--floor", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.child:
        _child(args.child[0], float(args.child[1]), args.floor)
        return 0
    print(f"machine: {machine()}")
    sc = load_scenario("crude_trunkline")
    with tempfile.TemporaryDirectory() as tmp:
        path = survey_profile(load_profile(sc.pipeline.profile), args.survey_points, Path(tmp) / "survey.csv")
        dense = _with_profile(sc, path)
        calls, coupled, pig = _recorded_run(dense)
        alone = _replay(dense, calls, pig)
        n = len(calls)
        print(f"PigDynamics.advance on a {args.survey_points}-point survey profile, {n} calls: "
              f"{coupled / n * 1e6:.2f} us a call in the coupled run, {alone / n * 1e6:.2f} us replayed alone")
        summary = f"coupled_cost: the same PIG calls {coupled / alone:.2f}x slower coupled than alone"
        if args.counts:
            if shutil.which("valgrind") is None:
                raise SystemExit("--counts needs valgrind")
            fmu_dir = ensure_built()
            for name in ("PigTransit", "PipelineFlow"):
                build_clone(fmu_dir / f"{name}.fmu", Path(tmp))
            ours, floor = _counts(path, False), _counts(path, True)
            for what in COUNTED.values():
                print(f"per step, {what}: coupled {ours[what]:,.0f}, floor {floor[what]:,.0f} "
                      f"({ours[what] / floor[what]:.2f}x)")
            summary += "; against the floor, " + ", ".join(
                f"{what} {ours[what] / floor[what]:.2f}x" for what in COUNTED.values())
    print(summary)
    return 0


if __name__ == "__main__":
    finish(main())
