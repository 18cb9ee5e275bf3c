"""Wall time of coupled transits against the same master driving do-nothing FMUs (issues 5 and 11).

``python bench/transit.py [--scenario NAME] [--step S]``: runs the scenario
(default ``crude_trunkline``, 1 s steps) through ``pig_transit.master``, then
the same master (``run_scenario``) with two do-nothing pythonfmu FMUs that
have exactly the variables of PigTransit and PipelineFlow, for the same
number of steps (the floor), interleaved, medians of ``--rounds``. Cases:

* the scenario as bundled (the easy case: a 25-point profile);
* issue 11: the same on a synthetic survey-dense profile of ``--survey-points``
  (default 10,001) stations, the scenario's profile resampled with survey
  noise on the elevation (seeded; grade jitter of SURVEY_GRADE_NOISE, 1 cm at
  10 m spacing), so the inclination changes every few steps; target 1.5x the
  floor or less (must 3x);
* issue 11, profile size: the marginal cost per step (a run of ``--size-stop``
  s less a 10-step run, so loading the profile and instantiating do not count)
  on such profiles of ``--sizes`` (default 10 and 100,000) points; target:
  under 20 % apart. Measured twice: on survey-noise profiles of each size
  (the grade then changes at every station, so the denser profile also
  changes the inclination input every step), and on one geometry given as
  the coarse survey (grades multiples of GRADE_QUANTUM) and as the same
  polyline resampled at whole-metre stations, where the inputs are the same
  float every step and only the profile's size differs;
* the whole ``pig-transit run SCENARIO --no-plots`` process from its start, medians of ``--rounds`` alternated
  with ``python -c "import numpy"``, with bytecode cached (see ``_whole_command``); issue 11's target for
  ``paper_water``: 0.6 s or less.
"""

import argparse
import dataclasses
import itertools
import os
import random
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from common import build_clone, finish, machine

from pig_model.profile import PipelineProfile, load_profile
from pig_transit.config import load_scenario
from pig_transit.master import run_scenario
from pig_transit_fmu.build import ensure_built

SURVEY_GRADE_NOISE = 1e-3
"""Standard deviation [1] of the synthetic survey's elevation noise over the station spacing."""


def survey_profile(base, points: int, path: Path, seed: int = 1) -> Path:
    """Write ``base`` resampled at ``points`` equally spaced stations, elevation + survey noise, to ``path``."""
    rng = random.Random(seed)
    length = base.length
    rows = ["distance [m],elevation [m]"]
    sigma = SURVEY_GRADE_NOISE * length / (points - 1)
    for k in range(points):
        x = length * k / (points - 1)
        rows.append(f"{x!r},{base.elevation_at(x) + rng.gauss(0.0, sigma)!r}")
    path.write_text("\n".join(rows) + "\n")
    return path


TRANSIT_TARGETS_SCENARIO = "crude_trunkline"
"""The scenario (at 1 s steps) that issue 5's transit targets, wall under 2 s and 2x the floor, are for."""
COMMAND_TARGETS = {"paper_water": 0.6}
"""Issue 11's targets [s] for the whole ``pig-transit run SCENARIO --no-plots`` process (at the scenario's own
step), by scenario."""

GRADE_QUANTUM = 2.0 ** -10
"""Grades [1] of the same-geometry size case are multiples of this, and stations whole metres, so every
``dz/dx`` of the coarse and of the resampled profile is the same float: the inputs are identical."""


def same_geometry_profiles(base, sizes, tmp: Path) -> list[Path]:
    """The ``sizes[0]``-station survey of ``base`` with exactly representable grades, and its collinear
    resampling at whole-metre stations (about ``sizes[1]`` of them): one geometry, two profile sizes."""
    n, fine = sizes
    length = round(base.length)
    xs = [round(length * k / (n - 1)) for k in range(n)]
    zs = [round(base.elevation_at(0.0) / GRADE_QUANTUM) * GRADE_QUANTUM]
    for a, b in itertools.pairwise(xs):
        grade = round((base.elevation_at(b) - base.elevation_at(a)) / (b - a) / GRADE_QUANTUM) * GRADE_QUANTUM
        zs.append(zs[-1] + grade * (b - a))
    spacing = max(1, round(length / (fine - 1)))
    stations = sorted(set(range(0, length + 1, spacing)) | set(xs))
    coarse = PipelineProfile(tuple(xs), tuple(zs), (1.0,) * n)  # exact grades: its interpolation is exact
    paths = []
    for name, pts in (("coarse", xs), ("fine", stations)):
        rows = ["distance [m],elevation [m]"] + [f"{x!r},{coarse.elevation_at(x)!r}" for x in pts]
        paths.append(tmp / f"same_{name}.csv")
        paths[-1].write_text("\n".join(rows) + "\n")
    return paths


def floor_scenario(sc, bypass_diameter: float):
    """``sc`` with a fixed bypass of ``bypass_diameter`` [m] and no speed control, as the floor runs it (the
    do-nothing FMUs have no controller; the master sizes no bypass for them)."""
    return dataclasses.replace(sc, pig=dataclasses.replace(sc.pig, bypass_diameter=bypass_diameter,
                                                           target_speed=None, controller=None))


def measure(sc, step, fmu_dir, clones, rounds, stop_time=None):
    """``(walls, floors, result, steps)``: the coupled run and its do-nothing floor, interleaved."""
    walls, bases = [], []
    for _ in range(rounds):
        res = run_scenario(sc, step=step, stop_time=stop_time, fmu_dir=fmu_dir, progress=None)
        steps = len(res.trace["time"]) - 1
        floor = run_scenario(floor_scenario(sc, res.initial_bypass_diameter), step=step, stop_time=steps * step,
                             fmu_dir=clones, progress=None)
        walls.append(res.wall_time)
        bases.append(floor.wall_time)
    return walls, bases, res, steps


def _with_profile(sc, path: Path):
    return dataclasses.replace(sc, pipeline=dataclasses.replace(sc.pipeline, profile=str(path)))


def _profile_run(sc, step, fmu_dir, n):
    import cProfile
    import io
    import pstats

    prof = cProfile.Profile()
    prof.runcall(run_scenario, sc, step=step, fmu_dir=fmu_dir, progress=None)
    text = io.StringIO()
    pstats.Stats(prof, stream=text).sort_stats("tottime").print_stats(n)
    print("profile of one run (own time; time inside the FMI C calls counts to the caller):")
    print("\n".join(ln for ln in text.getvalue().splitlines() if ln.strip())[-4000:])


def _report(label, walls, bases, res, steps, target=None):
    wall, base = statistics.median(walls), statistics.median(bases)
    goal = "" if target is None else f" (target <= {target[0]:g}x, must <= {target[1]:g}x: " + (
        "met" if wall / base <= target[0] else ("must-reach met" if wall / base <= target[1] else "MISSED")) + ")"
    print(f"{label}: {steps} steps, {float(res.trace['time'][-1]):.0f} s simulated, arrived = {res.arrived}; "
          f"{wall:.3f} s wall ({', '.join(f'{w:.2f}' for w in walls)}), floor {base:.3f} s "
          f"({', '.join(f'{b:.2f}' for b in bases)}), ratio {wall / base:.2f}x{goal}")
    return wall, base


def _marginal_cost(sc, args, fmu_dir) -> float:
    """Median over the rounds of ``(wall(size_stop) - wall(10 steps)) / (steps difference)`` [s]."""
    costs = []
    for _ in range(args.rounds):
        short = run_scenario(sc, step=args.step, stop_time=10 * args.step, fmu_dir=fmu_dir, progress=None)
        full = run_scenario(sc, step=args.step, stop_time=args.size_stop, fmu_dir=fmu_dir, progress=None)
        steps = len(full.trace["time"]) - len(short.trace["time"])
        costs.append((full.wall_time - short.wall_time) / steps)
    return statistics.median(costs)


def _size_case(sc, args, fmu_dir, tmp):
    """Marginal cost per step on profiles of each of ``args.sizes`` points."""
    base = load_profile(sc.pipeline.profile)
    costs = [_marginal_cost(_with_profile(sc, survey_profile(base, n, tmp / f"size_{n}.csv")), args, fmu_dir)
             for n in args.sizes]
    _size_line(f"survey-noise profiles of {args.sizes[0]} -> {args.sizes[-1]} points (the grade changes "
               "every station)", costs)
    same = same_geometry_profiles(base, args.sizes, tmp)
    costs = [_marginal_cost(_with_profile(sc, path), args, fmu_dir) for path in same]
    lines = [len(path.read_text().splitlines()) - 1 for path in same]
    _size_line(f"one geometry, {lines[0]} -> {lines[1]} collinear points (the same inputs every step)", costs)


def _size_line(label: str, costs: list[float]) -> None:
    change = costs[-1] / costs[0] - 1.0
    print(f"profile size, {label}: cost per step {costs[0] * 1e6:.1f} -> {costs[-1] * 1e6:.1f} us, change "
          f"{100 * change:+.1f} % (target under 20 %: {'met' if abs(change) < 0.2 else 'MISSED'})")


def _whole_command(scenario: str, step: float, rounds: int) -> tuple[list[float], list[float]]:
    """Wall times [s] of ``rounds`` whole ``pig-transit run`` processes and, alternated, of processes that only
    import numpy.

    Timed with bytecode cached, as a default Python has it from the second run on and a regular ``pip
    install`` from the first: one untimed run first, and the processes run without ``PYTHONDONTWRITEBYTECODE``.
    Where an environment sets it and no run has written our bytecode yet, an editable install compiles every
    module of ours at each start, while numpy's come compiled by pip (the figures this bench printed before it
    cached bytecode were such starts, and are not comparable). Each run writes into a fresh temporary folder:
    a fixed one is locked by ``pig-transit run`` while in use, so two benches at once (or the suite's smoke
    test beside one) refused each other.
    """
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    walls = {"run": [], "numpy": []}
    with tempfile.TemporaryDirectory(prefix="pig-transit-bench-") as out:
        run = [sys.executable, "-m", "pig_transit.cli", "run", scenario, "--step", repr(step), "--no-plots",
               "--quiet", "--out"]
        subprocess.run([*run, str(Path(out) / "warm-up")], check=True, capture_output=True, env=env)
        numpy_only = [sys.executable, "-c", "import numpy"]
        for k in range(rounds):
            for what, cmd in (("run", [*run, str(Path(out) / str(k))]), ("numpy", numpy_only)):
                t0 = time.perf_counter()
                subprocess.run(cmd, check=True, capture_output=True, env=env)
                walls[what].append(time.perf_counter() - t0)
    return walls["run"], walls["numpy"]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--scenario", default="crude_trunkline")
    ap.add_argument("--step", type=float, default=1.0, help="communication step [s]")
    ap.add_argument("--rounds", type=int, default=3, help="interleaved rounds; medians are reported")
    ap.add_argument("--survey-points", type=int, default=10001, help="stations of the dense profile (0: skip)")
    ap.add_argument("--sizes", type=int, nargs=2, default=[10, 100000], help="profile sizes compared")
    ap.add_argument("--size-stop", type=float, default=20000.0, help="simulated time of the size case [s]")
    ap.add_argument("--profile", type=int, default=0, metavar="N",
                    help="also profile one run (cProfile) and print its N costliest functions by own time")
    args = ap.parse_args(argv)
    fmu_dir = ensure_built()
    sc = load_scenario(args.scenario)
    print(f"machine: {machine()} (shared: wall times are distorted by other load; ratios are same-run)")
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        for name in ("PigTransit", "PipelineFlow"):
            build_clone(fmu_dir / f"{name}.fmu", tmp)
        easy = _report(args.scenario, *measure(sc, args.step, fmu_dir, tmp, args.rounds))
        dense = None
        if args.survey_points:
            path = survey_profile(load_profile(sc.pipeline.profile), args.survey_points, tmp / "survey.csv")
            dense = _with_profile(sc, path)
            _report(f"{args.scenario} on a {args.survey_points}-point survey profile",
                    *measure(dense, args.step, fmu_dir, tmp, args.rounds), target=(1.5, 3.0))
            _size_case(sc, args, fmu_dir, tmp)
        if args.profile:
            _profile_run(dense or sc, args.step, fmu_dir, args.profile)
    commands, imports = _whole_command(args.scenario, args.step, args.rounds)
    command, numpy_only = statistics.median(commands), statistics.median(imports)
    goal = COMMAND_TARGETS.get(args.scenario) if args.step == sc.run.step else None  # the targets: own step
    goal = "" if goal is None else f"; target {goal:g} s: {'met' if command <= goal else 'MISSED'}"
    print(f"whole command 'pig-transit run {args.scenario} --no-plots', from process start, bytecode cached: "
          f"{command:.2f} s ({', '.join(f'{w:.2f}' for w in commands)}); 'python -c \"import numpy\"' alternated "
          f"with it: {numpy_only:.2f} s ({', '.join(f'{w:.2f}' for w in imports)}; {command / numpy_only:.1f}x{goal})")
    wall, base = easy
    if args.scenario == TRANSIT_TARGETS_SCENARIO and args.step == 1.0:
        print(f"transit: wall {wall:.2f} s (target < 2 s: {'met' if wall < 2.0 else 'MISSED'}), ratio "
              f"{wall / base:.2f}x (target <= 2x: {'met' if wall / base <= 2.0 else 'MISSED'}); issue-11 cases above")
    else:
        print(f"transit: wall {wall:.2f} s, ratio {wall / base:.2f}x (issue 5's targets are for "
              f"{TRANSIT_TARGETS_SCENARIO} at 1 s steps); issue-11 cases above")
    return 0


if __name__ == "__main__":
    finish(main())
