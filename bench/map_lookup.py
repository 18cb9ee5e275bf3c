"""Cost of one scalar force-map lookup against a do-nothing call and, optionally, an older revision (issue 11).

``python bench/map_lookup.py [--calls N] [--against REV]`` times
``ForceMap.evaluate_slopes`` and ``ForceMap.evaluate`` on the bundled water
map. Workloads: the slip velocity as the PIG's integrator moves it (a slow
random walk, ``smooth w``) or jumping across cells every call (``jumping
w``), at a fixed bypass diameter or one that a valve moves every 20 calls.
Baselines in the same run, same loop: a trivial function with the same
signature and a tuple result, and with ``--against REV`` the
``pig_model/forcemap.py`` of that git revision on the same tables. Each
figure is the median of 5 interleaved rounds.
"""

import argparse
import random
import statistics
import subprocess
import sys
import time
import types
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from pig_model.mapio import load_map

ROOT = Path(__file__).resolve().parent.parent


def _trivial(d, w):
    return d, w, d, w, d, False


def _loop(fun, ds, ws) -> float:
    """Wall time [s] of ``fun(d, w)`` over the query points."""
    t0 = time.perf_counter()
    for d, w in zip(ds, ws, strict=True):
        fun(d, w)
    return time.perf_counter() - t0


def _old_map(rev: str, fmap):
    """The same map built by the ``ForceMap`` class of ``pig_model/forcemap.py`` at git revision ``rev``."""
    src = subprocess.run(["git", "-C", str(ROOT), "show", f"{rev}:pig_model/forcemap.py"], check=True,
                         capture_output=True, text=True).stdout
    mod = types.ModuleType("pig_model._bench_old_forcemap")
    mod.__package__ = "pig_model"
    sys.modules[mod.__name__] = mod  # dataclasses look their module up
    exec(compile(src, f"{rev}:pig_model/forcemap.py", "exec"), mod.__dict__)  # our own history
    return mod.ForceMap(fmap.d, fmap.w, fmap.driving_force_table, fmap.seal_force_table, fmap.metadata)


def _workloads(n: int) -> dict:
    rnd = random.Random(5)
    smooth, w = [], 1.2
    for _ in range(n):
        w = min(max(w + rnd.gauss(0.0, 2e-3), 0.8), 1.6)
        smooth.append(w)
    jumping = [rnd.uniform(0.8, 1.6) for _ in range(n)]
    moving = [0.3 + 1e-3 * ((k // 20) % 50) for k in range(n)]
    return {"smooth w, fixed d": ([0.3] * n, smooth), "smooth w, moving d": (moving, smooth),
            "jumping w, fixed d": ([0.3] * n, jumping)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--calls", type=int, default=100000, help="calls per round (default 100000)")
    ap.add_argument("--against", metavar="REV", help="also time the ForceMap of this git revision")
    args = ap.parse_args(argv)
    fmap = load_map("water")
    funs = {"evaluate_slopes": fmap.evaluate_slopes, "evaluate": fmap.evaluate, "trivial": _trivial}
    if args.against:
        old = _old_map(args.against, fmap)
        funs |= {"old evaluate_slopes": old.evaluate_slopes, "old evaluate": old.evaluate}
    worst = 0.0
    for case, (ds, ws) in _workloads(args.calls).items():
        times = {name: [] for name in funs}
        for _ in range(5):
            for name, fun in funs.items():
                times[name].append(_loop(fun, ds, ws))
        t = {name: statistics.median(v) for name, v in times.items()}
        for name in ("evaluate_slopes", "evaluate"):
            worst = max(worst, t[name] / t["trivial"])
            vs_old = f", {t[name] / t['old ' + name]:.2f}x {args.against}" if args.against else ""
            print(f"{case:>20} {name:>16}: {1e9 * t[name] / args.calls:6.0f} ns/call, "
                  f"{t[name] / t['trivial']:5.2f}x the trivial call{vs_old}")
    print("(timings on a shared machine; the ratios are the figures to compare)")
    print(f"map_lookup: ratio to a trivial call, worst case {worst:.2f}x")
    return 0


if __name__ == "__main__":
    sys.exit(main())
