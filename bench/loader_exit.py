"""Clean exits of a C host that loads the shimmed FMUs without any environment (issue 10 figure).

``python bench/loader_exit.py [--runs 16] [--rounds 20]``: compiles the small
C host of the tests (``tests/data/fmi_host.c``), then runs it ``--runs`` times
under ``env -i PATH=/usr/bin:/bin`` on PigTransit and on PipelineFlow, each
run loading, stepping and unloading the FMU ``--rounds`` times in one process,
and counts the runs that did not exit 0 or had an instance refused (the host
exits 0 after a NULL instance, so those are counted from its output). Before the loader released
pythonfmu's global PyState (PythonFMU #229), about half the PipelineFlow runs
aborted at exit with ``free(): corrupted unsorted chunks``.

Then ``--python-runs`` fresh interpreters (fmpy) each instantiate and step both FMUs
and end without fmi2Terminate or fmi2FreeInstance, as a script that just ends does,
and the runs that did not exit 0 are counted. With ``--valgrind`` (valgrind on PATH)
one more such run goes under valgrind, and the invalid memory accesses made by the
exit handlers (``exit``) are counted: before the loader also released pythonfmu's
PyState in an exit handler of its own, each FMU's ``finalizePythonInterpreter`` read
the PyState block its static destructor had just freed (a child interpreter of the test
suite aborted so, with ``corrupted double-linked list``, twice in one day).
"""

import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile
import zipfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from common import finish
from fmpy import read_model_description

from pig_transit_fmu.build import c_compiler, ensure_built

ROOT = Path(__file__).resolve().parent.parent
OUTPUTS = {"PigTransit": "speed", "PipelineFlow": "fluid_velocity_at_pig"}


def _host_args(fmu: Path, folder: Path, variable: str) -> list[str]:
    """The C host's LIBRARY URI GUID VR for ``fmu``, extracted into ``folder``."""
    with zipfile.ZipFile(fmu) as z:
        z.extractall(folder)
    md = read_model_description(str(folder))
    vr = next(v.valueReference for v in md.modelVariables if v.name == variable)
    return [str(folder / "binaries" / "linux64" / f"{fmu.stem}.so"), (folder / "resources").as_uri(), md.guid, str(vr)]


PYTHON_HOST = """
import sys
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
alive = []
for path in sys.argv[1:]:
    md = read_model_description(path)
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(path), modelIdentifier=md.coSimulation.modelIdentifier,
                    instanceName=f"alive{len(alive)}")
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=1.0)
    alive.append(fmu)
print("stepped", len(alive))
"""  # and ends: no fmi2Terminate, no fmi2FreeInstance


def _python_host(fmus: list[Path], runs: int) -> int:
    """Runs of PYTHON_HOST on ``fmus`` that did not exit 0 or step them all."""
    failed = 0
    for _ in range(runs):
        r = subprocess.run([sys.executable, "-c", PYTHON_HOST, *map(str, fmus)], capture_output=True, text=True,
                           timeout=300)
        failed += r.returncode != 0 or r.stdout.strip() != f"stepped {len(fmus)}"
    return failed


def _valgrind_exit_errors(fmus: list[Path], folder: Path) -> int:
    """Invalid reads, writes and frees valgrind reports in exit handlers of one PYTHON_HOST run."""
    log = folder / "valgrind.txt"
    subprocess.run(["valgrind", f"--log-file={log}", sys.executable, "-c", PYTHON_HOST, *map(str, fmus)],
                   env={**os.environ, "PYTHONMALLOC": "malloc"}, capture_output=True, timeout=600, check=True)
    blocks = re.split(r"\n==\d+== \n", log.read_text())
    return sum(b.lstrip("=0123456789 ").startswith("Invalid") and " exit (exit.c" in b for b in blocks)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=16, help="host processes per FMU")
    ap.add_argument("--rounds", type=int, default=20, help="load/step/unload rounds in each process")
    ap.add_argument("--python-runs", type=int, default=16, help="Python hosts ending with both FMUs alive")
    ap.add_argument("--valgrind", action="store_true", help="one more such Python host under valgrind")
    args = ap.parse_args(argv)
    fmu_dir = ensure_built()
    failed_total = 0
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        host = tmp / "fmi_host"
        subprocess.run([*c_compiler(), "-O1", "-pthread", "-o", str(host), str(ROOT / "tests/data/fmi_host.c"),
                        "-ldl"], check=True, capture_output=True)
        for name, variable in OUTPUTS.items():
            fmu_args = _host_args(fmu_dir / f"{name}.fmu", tmp / name, variable)
            runs = [subprocess.run([str(host), str(args.rounds), "5", "0", *fmu_args],
                                   env={"PATH": "/usr/bin:/bin"}, capture_output=True, timeout=300)
                    for _ in range(args.runs)]
            codes = [r.returncode for r in runs]
            refused = sum(b"instance NULL" in r.stdout for r in runs)  # exit 0, but nothing ran
            failed = sum(c != 0 for c in codes)
            failed_total += failed + refused
            print(f"{name}: {failed} of {args.runs} runs of {args.rounds} rounds did not exit 0 "
                  f"(exit codes {sorted(set(codes))}), {refused} had an instance refused")
        fmus = [fmu_dir / f"{name}.fmu" for name in OUTPUTS]
        python_failed = _python_host(fmus, args.python_runs)
        print(f"Python host ending with {' and '.join(OUTPUTS)} alive: {python_failed} of {args.python_runs} runs "
              "did not exit 0")
        if args.valgrind and shutil.which("valgrind"):
            print(f"valgrind: {_valgrind_exit_errors(fmus, tmp)} invalid accesses in exit handlers of such a run")
    print(f"loader_exit: {failed_total} of {len(OUTPUTS) * args.runs} C host runs did not exit 0 or had an instance "
          f"refused; {python_failed} of {args.python_runs} Python host runs did not exit 0")
    return 0


if __name__ == "__main__":
    finish(main())
