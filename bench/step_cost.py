"""Cost of one PigTransit communication step against a do-nothing pythonfmu FMU (issue 5, item 1).

``python bench/step_cost.py [--steps N]``: both FMUs run the same fmpy
low-level loop (one setReal of 3 inputs, doStep of 1 s, one getReal of 6
outputs) with preallocated ctypes arrays, interleaved, median of 5 rounds.
Target: ratio 2x or less; must reach 3x or less.
"""

import argparse
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from common import Instance, build_trivial, finish, machine

from pig_transit_fmu.build import build

INPUTS = ("fluid_velocity", "bypass_diameter", "inclination")
OUTPUTS = ("position", "speed", "driving_force", "friction_force", "pressure_drop", "acceleration")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--steps", type=int, default=20000, help="steps per round (default 20000)")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        pig_path = build("PigTransit", tmp)
        triv_path = build_trivial(tmp, "TrivialStep", len(INPUTS), len(OUTPUTS))
        pig = Instance(pig_path, INPUTS, OUTPUTS, {"pipe_length": 1e7})
        triv = Instance(triv_path, [f"u{k}" for k in range(3)], [f"y{k}" for k in range(6)])
        pig.loop(500, 1.0, (2.8, 0.3, 0.0))  # warm-up: launch transient, caches
        triv.loop(500, 1.0, (2.8, 0.3, 0.0))
        rounds, varied = [], []
        for _ in range(5):
            tp = pig.loop(args.steps, 1.0, (2.8, 0.3, 0.0))
            tt = triv.loop(args.steps, 1.0, (2.8, 0.3, 0.0))
            rounds.append((tp, tt))
        for _ in range(5):
            tp = pig.loop(args.steps // 4, 1.0, (2.8, 0.3, 0.0), wobble=0.01)
            tt = triv.loop(args.steps // 4, 1.0, (2.8, 0.3, 0.0), wobble=0.01)
            varied.append((tp, tt))
        pig.close()
        triv.close()
    tp = sorted(r[0] for r in rounds)[2]
    tt = sorted(r[1] for r in rounds)[2]
    tpv = sorted(r[0] for r in varied)[2]
    ttv = sorted(r[1] for r in varied)[2]
    ratio = tp / tt
    print(f"machine: {machine()}")
    print(f"trivial pythonfmu FMU: {tt * 1e6:8.1f} us per step (setReal + doStep + getReal)")
    print(f"PigTransit          : {tp * 1e6:8.1f} us per step at 1 s communication steps, constant inputs")
    print(f"with the flow changing on every step: PigTransit {tpv * 1e6:.1f} us, "
          f"trivial {ttv * 1e6:.1f} us, ratio {tpv / ttv:.2f}x")
    verdict = "target met" if ratio <= 2 else ("must-reach met, target missed" if ratio <= 3 else "MISSED")
    print(f"step_cost: ratio {ratio:.2f}x against the trivial FMU (target <= 2x, must <= 3x): {verdict}")
    return 0


if __name__ == "__main__":
    finish(main())
