"""Time from fmi2Instantiate to the end of the first fmi2DoStep, per FMU (issue 5, item 4).

``python bench/startup.py [--repeats N]``: each measurement runs in a fresh
Python process (fmpy already imported, as in any Python host), so the FMU's
own imports (numpy, pig_model) and its map or profile load are counted.
A do-nothing clone of each FMU, with the same variables, is timed the same
way as the baseline. Target: 0.3 s or less per FMU.

Also, in this process: the parse of a bundled map (``read_map``), and ``load_map`` of a copy of it with the
same bytes elsewhere after the package's was loaded, as the PigTransit FMU loads its own copy after the
master (the maps are parsed once per content, ``pig_model.tables.ParsedFiles``), medians of ``--repeats``.
"""

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from common import build_clone, finish, machine

from pig_model.mapio import bundled_map_path, load_map, read_map
from pig_transit_fmu.build import ensure_built

PROBE = r"""
import json, os, sys, tempfile, time
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
path = sys.argv[1]
md = read_model_description(path)
d = extract(path, unzipdir=tempfile.mkdtemp())
f = FMU2Slave(guid=md.guid, unzipDirectory=d, modelIdentifier=md.coSimulation.modelIdentifier, instanceName="s")
t0 = time.perf_counter()
f.instantiate()
f.setupExperiment(startTime=0.0)
f.enterInitializationMode()
f.exitInitializationMode()
t1 = time.perf_counter()
f.doStep(currentCommunicationPoint=0.0, communicationStepSize=1.0)
t2 = time.perf_counter()
f.terminate()
f.freeInstance()
print(json.dumps({"init": t1 - t0, "total": t2 - t0}), flush=True)
os._exit(0)  # skip the interpreter teardown: see common.finish (PythonFMU issue #228)
"""


def measure(path: Path, repeats: int) -> float:
    """Median seconds from instantiate to the end of the first doStep, fresh process each time."""
    times = []
    for _ in range(repeats):
        out = subprocess.run([sys.executable, "-c", PROBE, str(path)], capture_output=True, text=True)
        if out.returncode != 0:
            raise RuntimeError(f"probe of {path.name} exited with {out.returncode}: {out.stderr[-2000:]}")
        times.append(json.loads(out.stdout.strip().splitlines()[-1])["total"])
    return statistics.median(times)


def map_loads(folder: Path, repeats: int, name: str = "water") -> tuple[float, float]:
    """Medians [s] of parsing the bundled map ``name`` and of loading a copy of it in ``folder`` after it."""
    (folder / f"{name}.csv").write_bytes(bundled_map_path(name).read_bytes())
    load_map(name)
    parses, copies = [], []
    for _ in range(repeats):
        t0 = time.perf_counter()
        read_map(bundled_map_path(name))
        t1 = time.perf_counter()
        load_map(name, data_dir=folder)
        copies.append(time.perf_counter() - t1)
        parses.append(t1 - t0)
    return statistics.median(parses), statistics.median(copies)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args(argv)
    fmu_dir = ensure_built()
    print(f"machine: {machine()}")
    worst = 0.0
    with tempfile.TemporaryDirectory() as tmp:
        for name in ("PigTransit", "PipelineFlow"):
            real = measure(fmu_dir / f"{name}.fmu", args.repeats)
            clone = measure(build_clone(fmu_dir / f"{name}.fmu", Path(tmp) / name), args.repeats)
            worst = max(worst, real)
            print(f"{name:13s}: {real:.3f} s instantiate to first doStep; trivial clone {clone:.3f} s; "
                  f"ratio {real / clone:.1f}x")
        parse, copy = map_loads(Path(tmp), args.repeats)
        print(f"map water.csv: parsed in {parse * 1e3:.1f} ms; a copy with the same bytes elsewhere, loaded after "
              f"the package's, {copy * 1e3:.2f} ms (no second parse)")
    print(f"startup: slowest FMU {worst:.3f} s (target <= 0.3 s: {'met' if worst <= 0.3 else 'MISSED'})")
    return 0


if __name__ == "__main__":
    finish(main())
