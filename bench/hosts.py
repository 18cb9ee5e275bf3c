"""PigTransit's speed trace in four FMI hosts and their largest differences (issue 3 figure).

``python bench/hosts.py [--steps 20] [--dt 1]``: fmpy FMU2Slave (the
reference), fmpy simulate_fmu, OSP libcosim and the ecos C++ command line.
"""

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))  # the test hosts

import hosts
from common import finish

from pig_transit_fmu.build import ensure_built


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--steps", type=int, default=20)
    ap.add_argument("--dt", type=float, default=1.0, help="communication step [s]")
    args = ap.parse_args(argv)
    fmu = ensure_built() / "PigTransit.fmu"
    ref = hosts.with_fmu2slave(fmu, "speed", args.steps, args.dt)
    worst = 0.0
    for name in ("with_simulate_fmu", "with_libcosim", "with_ecos"):
        try:
            trace = getattr(hosts, name)(fmu, "speed", args.steps, args.dt)
        except (FileNotFoundError, RuntimeError) as exc:
            print(f"{name[5:]:14s}: not run ({exc})")
            continue
        diff = max(abs(a - b) for a, b in zip(trace, ref, strict=True))
        worst = max(worst, diff)
        print(f"{name[5:]:14s}: max |speed - FMU2Slave speed| = {diff:.3e} m/s over {args.steps} steps")
    print(f"hosts: largest cross-host speed difference {worst:.3e} m/s (target 1e-6 m/s)")
    return 0


if __name__ == "__main__":
    finish(main())
