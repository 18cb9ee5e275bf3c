"""The launch figures against the launch sub-step: do they converge as it shrinks, and to what?

``python bench/launch_convergence.py [--scenarios speed_control crude_trunkline paper_water]
[--substeps 4 2 1 0.5 0.25 0.125 0.0625]``: each scenario at its 1 s step to ``--stop-time``
(3 s), its launch taken in sub-steps of each length [ms] (the master's ``LAUNCH_SUBSTEPS`` set to
``1 s / length`` for the run: 1 ms is the master's own). Prints, per sub-step, the peak launch
pressure drop and its time, the sub-steps the PIG is held at rest before it breaks out, the time
to 95 % of the launch's steady speed, the peak speed over the run and the launch sub-steps taken;
last, per scenario, the change of each figure at 1 ms (the master's) and the largest, against
the finest sub-step's.
Not a timing: correctness only (no baseline).
"""

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import numpy as np
from common import finish, machine

from pig_transit import master
from pig_transit.config import load_scenario
from pig_transit.master import run_scenario
from pig_transit.report import launch_end
from pig_transit_fmu.build import ensure_built

FIGURES = ("peak drop [kPa]", "t peak [s]", "held [1]", "t95 [s]", "peak speed [m/s]")
"""The figures of a row; all but the sub-steps held (a count) compared against the finest sub-step's."""

MASTER_SUBSTEP = 1000.0 * master.LAUNCH_SPAN / master.LAUNCH_SUBSTEPS
"""The master's launch sub-step [ms] at a 1 s step."""


def figures(result) -> tuple:
    """``FIGURES`` of a run: the launch's peak drop [kPa] and its time [s] (over the launch, as the summary
    takes it), the samples at rest before the break-out [1] (0: it moves in the first sub-step), the time to
    95 % of the steady speed [s] (NaN: not reached) and the peak speed [m/s]."""
    tr = result.trace
    k_end, t95 = launch_end(result)
    k = int(np.argmax(tr["pressure_drop"][:k_end + 1]))
    moving = np.flatnonzero(tr["speed"][1:] > 0.0)
    held = int(moving[0]) if len(moving) else len(tr["time"]) - 1
    return (float(tr["pressure_drop"][k]) / 1e3, float(tr["time"][k]), held,
            float("nan") if t95 is None else t95, float(np.max(tr["speed"])))


def table(name: str, substeps: list, stop_time: float, fmu_dir) -> list:
    """Print and return ``(sub-step [ms], figures, launch sub-steps)`` of ``name`` at each sub-step [ms]."""
    sc = load_scenario(name)
    print(f"\n{name} (step 1 s, to {stop_time:g} s)")
    print(f"{'sub-step [ms]':>13} " + " ".join(f"{f:>16}" for f in FIGURES) + f" {'sub-steps':>9}")
    rows, own = [], master.LAUNCH_SUBSTEPS
    try:
        for ms in substeps:
            master.LAUNCH_SUBSTEPS = round(1000.0 * master.LAUNCH_SPAN / ms)
            result = run_scenario(sc, step=1.0, stop_time=stop_time, fmu_dir=fmu_dir, progress=False)
            rows.append((ms, figures(result), result.step_counts.launch))
            print(f"{ms:13g} " + " ".join(f"{x:16.6g}" for x in rows[-1][1]) + f" {rows[-1][2]:9d}", flush=True)
    finally:
        master.LAUNCH_SUBSTEPS = own
    return rows


def changes(rows: list) -> str:
    """Each figure's change at the master's sub-step (the row nearest it) and the largest, against the finest
    sub-step's row: relative [%], absolute [s] for a time whose finest value is 0, the range of the count."""
    finest = min(rows, key=lambda r: r[0])[1]
    own = min(rows, key=lambda r: abs(r[0] - MASTER_SUBSTEP))
    out = []
    for j, name in enumerate(FIGURES):
        if name == "held [1]":
            out.append(f"held {min(r[1][j] for r in rows)} to {max(r[1][j] for r in rows)} sub-steps")
            continue
        unit, scale = ("s", 1.0) if finest[j] == 0.0 else ("%", 100.0 / finest[j])
        dev = [abs(r[1][j] - finest[j]) * scale for r in rows]
        at_own = abs(own[1][j] - finest[j]) * scale
        out.append(f"{name} {at_own:.3g} {unit} at {own[0]:g} ms (largest {max(dev):.3g} {unit})")
    return ", ".join(out)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--scenarios", nargs="+", default=["speed_control", "crude_trunkline", "paper_water"])
    ap.add_argument("--substeps", type=float, nargs="+", default=[4, 2, 1, 0.5, 0.25, 0.125, 0.0625],
                    help="launch sub-steps [ms]")
    ap.add_argument("--stop-time", type=float, default=3.0, help="[s]")
    args = ap.parse_args(argv)
    fmu_dir = ensure_built()
    print(f"machine: {machine()}")
    spread = {name: changes(table(name, args.substeps, args.stop_time, fmu_dir)) for name in args.scenarios}
    print()
    for name, text in spread.items():
        print(f"{name}, against the finest sub-step: {text}")
    print(f"launch_convergence: {len(args.scenarios)} scenarios at sub-steps "
          f"{', '.join(f'{ms:g}' for ms in args.substeps)} ms")
    return 0


if __name__ == "__main__":
    finish(main())
