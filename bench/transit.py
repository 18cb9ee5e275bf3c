"""Wall time of the default 100 km transit against the same master driving two trivial FMUs (issue 5, item 2).

``python bench/transit.py [--scenario NAME] [--step S]``: runs the scenario
(default ``crude_trunkline``, 1 s steps) through ``scenarios.master``, then
the same master (``run_scenario``) with two do-nothing pythonfmu FMUs that
have exactly the variables of PigTransit and PipelineFlow, for the same
number of steps. Reports wall time, real-time
factor and the ratio. Target: under 2 s wall time and a ratio of 2x or less.
"""

import argparse
import dataclasses
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from common import build_clone, finish, machine

from fmu_src.build import ensure_built
from scenarios.config import load_scenario
from scenarios.master import run_scenario


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--scenario", default="crude_trunkline")
    ap.add_argument("--step", type=float, default=1.0, help="communication step [s]")
    args = ap.parse_args(argv)
    fmu_dir = ensure_built()
    sc = load_scenario(args.scenario)
    res = run_scenario(sc, step=args.step, fmu_dir=fmu_dir, progress=False)
    steps = len(res.trace["time"]) - 1
    sim_time = float(res.trace["time"][-1])
    fixed = dataclasses.replace(sc, pig=dataclasses.replace(sc.pig, bypass_diameter=res.initial_bypass_diameter,
                                                            target_speed=None, controller=None))
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        for name in ("PigTransit", "PipelineFlow"):
            build_clone(fmu_dir / f"{name}.fmu", tmp)
        floor = run_scenario(fixed, step=args.step, stop_time=steps * args.step, fmu_dir=tmp, progress=False)
    base = floor.wall_time
    ratio = res.wall_time / base
    print(f"machine: {machine()}")
    print(f"{args.scenario}: {steps} steps of {args.step} s, {sim_time:.0f} s simulated, "
          f"{res.line_length / 1000:.1f} km, arrived = {res.arrived}")
    print(f"pig-transit master + PigTransit + PipelineFlow: {res.wall_time:.3f} s wall "
          f"(includes instantiation), real-time factor {sim_time / res.wall_time:.0f}")
    print(f"same master, two trivial FMUs, same interfaces:  {base:.3f} s wall ({len(floor.trace['time']) - 1} steps)")
    wall_ok = "met" if res.wall_time < 2.0 else "MISSED"
    ratio_ok = "met" if ratio <= 2.0 else "MISSED"
    print(f"transit: wall {res.wall_time:.2f} s (target < 2 s: {wall_ok}), ratio {ratio:.2f}x "
          f"(target <= 2x: {ratio_ok})")
    return 0


if __name__ == "__main__":
    finish(main())
