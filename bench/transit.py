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
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from common import build_clone, finish, machine

from pig_transit.config import load_scenario
from pig_transit.master import run_scenario
from pig_transit_fmu.build import ensure_built


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--scenario", default="crude_trunkline")
    ap.add_argument("--step", type=float, default=1.0, help="communication step [s]")
    ap.add_argument("--rounds", type=int, default=3, help="interleaved rounds; medians are reported")
    ap.add_argument("--profile", type=int, default=0, metavar="N",
                    help="also profile one run (cProfile) and print its N costliest functions by own time")
    args = ap.parse_args(argv)
    fmu_dir = ensure_built()
    sc = load_scenario(args.scenario)
    walls, bases = [], []
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        for name in ("PigTransit", "PipelineFlow"):
            build_clone(fmu_dir / f"{name}.fmu", tmp)
        for _ in range(args.rounds):
            res = run_scenario(sc, step=args.step, fmu_dir=fmu_dir, progress=False)
            steps = len(res.trace["time"]) - 1
            fixed = dataclasses.replace(sc, pig=dataclasses.replace(
                sc.pig, bypass_diameter=res.initial_bypass_diameter, target_speed=None, controller=None))
            floor = run_scenario(fixed, step=args.step, stop_time=steps * args.step, fmu_dir=tmp, progress=False)
            walls.append(res.wall_time)
            bases.append(floor.wall_time)
    wall, base = statistics.median(walls), statistics.median(bases)
    sim_time = float(res.trace["time"][-1])
    ratio = wall / base
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "pig_transit.cli", "run", args.scenario, "--step", repr(args.step),
                    "--out", str(Path(tempfile.gettempdir()) / "pig-transit-bench"), "--no-plots", "--quiet"],
                   check=True, capture_output=True)
    command = time.perf_counter() - t0
    print(f"machine: {machine()}")
    if args.profile:
        import cProfile
        import io
        import pstats

        prof = cProfile.Profile()
        prof.runcall(run_scenario, sc, step=args.step, fmu_dir=fmu_dir, progress=False)
        text = io.StringIO()
        pstats.Stats(prof, stream=text).sort_stats("tottime").print_stats(args.profile)
        print("profile of one run (own time; time inside the FMI C calls counts to the caller):")
        print("\n".join(ln for ln in text.getvalue().splitlines() if ln.strip())[-4000:])
    print(f"{args.scenario}: {steps} steps of {args.step} s, {sim_time:.0f} s simulated, "
          f"{res.line_length / 1000:.1f} km, arrived = {res.arrived}")
    print(f"run_scenario with PigTransit + PipelineFlow: {wall:.3f} s wall, median of {args.rounds} "
          f"({', '.join(f'{w:.2f}' for w in walls)}); FMU instantiation included, the master's own imports "
          f"not; real-time factor {sim_time / wall:.0f}")
    print(f"same master, two do-nothing FMUs with the same interfaces: {base:.3f} s wall, median of "
          f"{args.rounds} ({', '.join(f'{b:.2f}' for b in bases)})")
    print(f"whole command 'pig-transit run {args.scenario} --no-plots', from process start: {command:.2f} s")
    wall_ok = "met" if wall < 2.0 else "MISSED"
    ratio_ok = "met" if ratio <= 2.0 else "MISSED"
    print(f"transit: wall {wall:.2f} s (target < 2 s: {wall_ok}), ratio {ratio:.2f}x (target <= 2x: {ratio_ok})")
    return 0


if __name__ == "__main__":
    finish(main())
