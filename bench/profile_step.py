"""Where a PIG step's time goes with changing inputs, without the FMU (issue 11's profile of the cases above target).

``python bench/profile_step.py [--steps N] [--top K] [--survey-points P]``: the issue-11 PIG of
``bench/step_cost.py`` (4,000 kg on the crude oil map, warmed up by a 300 s launch) stepped in this process
through :meth:`pig_model.dynamics.PigDynamics.advance` at 1 s steps, for the sine and the random flow of
``bench/step_cost.py``; then the inputs the PIG of ``crude_trunkline`` gets in the coupled transit on the
``P``-point survey profile of ``bench/transit.py`` (default 10,001; 0 skips it), recorded from one run and
replayed from the launch (the flow changes a little every step, the inclination every few).
Per case: microseconds per step without the profiler; per step, the full map look-ups
(``ForceMap.evaluate_slopes`` and ``evaluate``), the power-law look-ups (``ForceMap.slip_law``), the
power-law evaluations (the ``accel`` closures of :func:`pig_model.dynamics.motion_accel`), the power-law
right-hand sides (:func:`pig_model.dynamics.motion_law`) and the steps that fell back to the adaptive
integrator; then the ``--top`` functions by own time under cProfile.
"""

import argparse
import cProfile
import io
import pstats
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from step_cost import HEAVY, _flows

from pig_model.dynamics import PigDynamics, PigParameters
from pig_model.mapio import load_map

BYPASS = 0.3
"""Bypass diameter [m] of the profiled PIG (a mid-map value of the crude oil map)."""
COUNTED = {("forcemap.py", "evaluate_slopes"): "map look-ups with slopes", ("forcemap.py", "evaluate"): "map look-ups",
           ("forcemap.py", "slip_law"): "power-law look-ups", ("dynamics.py", "accel"): "power-law evaluations",
           ("dynamics.py", "law"): "power-law right-hand sides",
           ("dynamics.py", "integrate"): "adaptive integrations"}
"""Functions (module file, name) counted per step under the profiler, and what each count is."""


def _pig() -> PigDynamics:
    params = PigParameters(mass=HEAVY["pig_mass"], pipe_length=HEAVY["pipe_length"])
    dyn = PigDynamics(load_map(HEAVY["force_map"]), params)
    for k in range(300):
        dyn.advance(float(k), 1.0, 2.8, BYPASS, 0.0)
    return dyn


def _run(dyn, inputs):
    for k, (u, d, alpha) in enumerate(inputs):
        dyn.advance(300.0 + k, 1.0, u, d, alpha)


def _survey_inputs(points: int):
    """``(make_pig, inputs)``: the PIG of ``crude_trunkline`` and its inputs on a ``points``-point survey profile."""
    from transit import _with_profile, survey_profile

    from pig_model.profile import load_profile
    from pig_transit.config import load_scenario
    from pig_transit.master import run_scenario
    from pig_transit_fmu.build import ensure_built

    sc = load_scenario("crude_trunkline")
    with tempfile.TemporaryDirectory() as tmp:
        path = survey_profile(load_profile(sc.pipeline.profile), points, Path(tmp) / "survey.csv")
        length = load_profile(path).length
        sc = _with_profile(sc, path)
        trace = run_scenario(sc, step=1.0, fmu_dir=ensure_built(), progress=None).trace
    inputs = [tuple(map(float, row)) for row in zip(trace["fluid_velocity"], trace["bypass_diameter"],
                                                     trace["inclination"], strict=True)]
    pg = sc.pig
    params = PigParameters(mass=pg.mass, friction_coefficient=pg.friction_coefficient,
                           static_friction_coefficient=pg.static_friction_coefficient,
                           seal_contact_force=pg.seal_contact_force, pipe_length=length)
    return (lambda: PigDynamics(load_map(pg.map, density=sc.pipeline.density), params)), inputs[1:]


def profile_case(name: str, make_pig, inputs: list, top: int) -> str:
    steps = len(inputs)
    dyn = make_pig()
    t0 = time.perf_counter()
    _run(dyn, inputs)
    wall = (time.perf_counter() - t0) / steps
    prof = cProfile.Profile()
    prof.runcall(_run, make_pig(), inputs)
    stats = pstats.Stats(prof)
    calls = dict.fromkeys(COUNTED.values(), 0)
    for (path, _, func), (_, ncalls, *_rest) in stats.stats.items():
        what = COUNTED.get((Path(path).name, func))
        if what and "pig_model" in path:
            calls[what] += ncalls
    per_step = ", ".join(f"{n / steps:.2f} {what}" for what, n in calls.items())
    head = f"{name}, 1 s steps: {wall * 1e6:.1f} us per step in-process; per step {per_step}"
    print(head)
    text = io.StringIO()
    pstats.Stats(prof, stream=text).sort_stats("tottime").print_stats(top)
    print("\n".join(ln for ln in text.getvalue().splitlines() if ln.strip())[-3000:])
    return head


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--steps", type=int, default=20000, help="steps per case (default 20000)")
    ap.add_argument("--top", type=int, default=10, help="functions listed per case by own time (default 10)")
    ap.add_argument("--survey-points", type=int, default=10001, help="stations of the survey profile (0: skip)")
    args = ap.parse_args(argv)
    heads = [profile_case(f"{name} flow", _pig, [(u, BYPASS, 0.0) for u in _flows(name, args.steps, 1.0)], args.top)
             for name in ("sine", "random")]
    if args.survey_points:
        heads.append(profile_case(f"crude_trunkline on a {args.survey_points}-point survey profile (replayed)",
                                  *_survey_inputs(args.survey_points), args.top))
    print("profile_step: " + "; ".join(heads))
    return 0


if __name__ == "__main__":
    sys.exit(main())
