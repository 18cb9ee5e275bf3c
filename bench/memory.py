"""Resident memory of PigTransit and PipelineFlow over 10^6 steps (issue 5, item 5).

``python bench/memory.py [--steps N]``: runs each FMU in fmpy's low-level
loop (setReal, doStep, getReal) with a slowly varying input, so the
integrator works on every step, and reads the process's resident set size
(``/proc/self/statm``) after a warm-up of 10 % of the steps and at the end.
A do-nothing clone of the FMU is run the same way as the baseline.
Target: under 5 MB of growth after warm-up.
"""

import argparse
import math
import os
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from common import Instance, build_clone, finish, machine

from pig_transit_fmu.build import ensure_built

PAGE = os.sysconf("SC_PAGE_SIZE")


def rss_mb() -> float:
    """Resident set size of this process [MB]."""
    with open("/proc/self/statm") as fh:
        return int(fh.read().split()[1]) * PAGE / 1e6


def run(path: Path, inputs, outputs, values, steps, start=None) -> tuple[float, float]:
    """(RSS after warm-up, RSS at the end) [MB] over ``steps`` steps of 1 s.

    ``values`` are the inputs; the first is varied by +-1 % with a 600 s period.
    """
    inst = Instance(path, inputs, outputs, start)
    inst.in_buf[:] = values
    base = values[0]
    f = inst.fmu
    comp, set_real, do_step, get_real = f.component, f.fmi2SetReal, f.fmi2DoStep, f.fmi2GetReal
    warm = steps // 10
    after_warm = 0.0
    t = 0.0
    for k in range(steps):
        if k == warm:
            after_warm = rss_mb()
        inst.in_buf[0] = base * (1.0 + 0.01 * math.sin(2 * math.pi * k / 600.0))
        set_real(comp, inst.in_vr, inst.n_in, inst.in_buf)
        do_step(comp, t, 1.0, 1)
        get_real(comp, inst.out_vr, inst.n_out, inst.out_buf)
        t += 1.0
    end = rss_mb()
    inst.close()
    return after_warm, end


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--steps", type=int, default=1_000_000)
    args = ap.parse_args(argv)
    fmu_dir = ensure_built()
    cases = {
        "PigTransit": (("fluid_velocity", "bypass_diameter", "inclination"),
                       ("position", "speed", "driving_force", "friction_force", "pressure_drop"),
                       (2.8, 0.3, 0.0), {"pipe_length": 1e7}),
        "PipelineFlow": (("pig_pressure_drop", "pig_position"),
                         ("fluid_velocity_at_pig", "flow_rate", "inlet_pressure"), (4.0e4, 1000.0), None),
    }
    print(f"machine: {machine()}")
    worst = 0.0
    with tempfile.TemporaryDirectory() as tmp:
        for name, (inputs, outputs, values, start) in cases.items():
            a, b = run(fmu_dir / f"{name}.fmu", inputs, outputs, values, args.steps, start)
            clone = build_clone(fmu_dir / f"{name}.fmu", Path(tmp) / name)
            ca, cb = run(clone, inputs, outputs, values, args.steps)
            worst = max(worst, b - a)
            print(f"{name:13s}: RSS {a:.1f} MB after warm-up, {b:.1f} MB after {args.steps} steps: growth "
                  f"{b - a:+.2f} MB (trivial clone {cb - ca:+.2f} MB)")
    print(f"memory: largest growth {worst:+.2f} MB over {args.steps} steps (target < 5 MB: "
          f"{'met' if worst < 5 else 'MISSED'})")
    return 0


if __name__ == "__main__":
    finish(main())
