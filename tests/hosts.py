"""Run an FMU's default experiment in several independent FMI hosts and return a trace.

Used by the test suite and ``bench/hosts.py`` to check that PigTransit gives
the same answer everywhere: fmpy's ``simulate_fmu`` and its low-level
``FMU2Slave``, OSP libcosim through ``libcosimpy`` (FMI Library, C++), and
the ``ecos`` command line of the ``ecospy`` wheel (C++, no Python of its own;
run as ``env -i PATH=/usr/bin:/bin``: the FMUs' loader needs no environment).
Each function returns the values of ``variable`` after each of ``steps``
communication steps of ``dt`` seconds, with default parameters and inputs.
"""

from __future__ import annotations

import csv
import ctypes.util
import importlib.util
import shutil
import subprocess
import tempfile
from pathlib import Path

# imported before any FMU is loaded: an FMU's own copy of pig_transit_fmu may live in a folder a host deletes
import pig_transit_fmu  # noqa: F401

__all__ = ["with_simulate_fmu", "with_fmu2slave", "with_libcosim", "with_ecos", "ecos_binary", "run_ecos",
           "read_ecos_csv", "CLEAN_ENV"]


def with_simulate_fmu(fmu: Path, variable: str, steps: int, dt: float) -> list[float]:
    """fmpy ``simulate_fmu``."""
    from fmpy import simulate_fmu

    r = simulate_fmu(str(fmu), stop_time=steps * dt, step_size=dt, output_interval=dt, output=[variable])
    return [float(v) for v in r[variable][1:]]


def with_fmu2slave(fmu: Path, variable: str, steps: int, dt: float) -> list[float]:
    """fmpy ``FMU2Slave``, the low-level loop."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    md = read_model_description(str(fmu))
    vr = next(v.valueReference for v in md.modelVariables if v.name == variable)
    with tempfile.TemporaryDirectory() as tmp:
        f = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(fmu), unzipdir=tmp),
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName="fmu2slave")
        f.instantiate()
        f.setupExperiment(startTime=0.0)
        f.enterInitializationMode()
        f.exitInitializationMode()
        out = []
        for k in range(steps):
            f.doStep(currentCommunicationPoint=k * dt, communicationStepSize=dt)
            out.append(f.getReal([vr])[0])
        f.terminate()
        f.freeInstance()
    return out


def with_libcosim(fmu: Path, variable: str, steps: int, dt: float) -> list[float]:
    """OSP libcosim via ``libcosimpy``."""
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    log_output_level(CosimLogLevel.ERROR)
    ex = CosimExecution.from_step_size(step_size=round(dt * 1e9))
    index = ex.add_local_slave(local_slave=CosimLocalSlave(fmu_path=str(fmu), instance_name="libcosim"))
    ref = next(v.reference for v in ex.slave_variables(index) if v.name.decode() == variable)
    observer = CosimObserver.create_last_value()
    ex.add_observer(observer=observer)
    out = []
    for _ in range(steps):
        if not ex.step(1):
            raise RuntimeError(f"libcosim: step failed ({ex.status()})")
        out.append(observer.last_real_values(index, [ref])[0])
    return out


def ecos_binary() -> Path | None:
    """The ``ecos`` executable of the ``ecospy`` wheel, or None (also without Debian's libtbb12).

    The wheel is found, not imported: its ``__init__`` loads ``libecosc`` (an ``OSError`` without libtbb12,
    where the ecos tests are to be skipped) and prepends its folder to ``PATH``.
    """
    spec = importlib.util.find_spec("ecospy")
    if spec is None or spec.origin is None:
        return None
    exe = Path(spec.origin).parent / "binaries" / "ecos"
    if not exe.is_file() or ctypes.util.find_library("tbb") is None:
        return None
    return exe


CLEAN_ENV = {"PATH": "/usr/bin:/bin"}
"""The whole environment of an ecos run (``env -i PATH=/usr/bin:/bin``): the FMUs need nothing else."""


def run_ecos(args: list[str], cwd: Path) -> subprocess.CompletedProcess:
    """Run the ecos command line with ``args`` in ``cwd`` under :data:`CLEAN_ENV`; raise if it fails."""
    exe = ecos_binary()
    if exe is None:
        raise FileNotFoundError("ecos binary (pip install ecospy) or Debian's libtbb12 missing")
    exe = Path(shutil.copytree(exe.parent, cwd / "ecos-bin")) / exe.name  # the wheel ships it not executable
    exe.chmod(exe.stat().st_mode | 0o111)
    proc = subprocess.run([str(exe), *args], cwd=cwd, env=CLEAN_ENV, capture_output=True, text=True, timeout=600)
    if proc.returncode != 0:
        raise RuntimeError(f"ecos exited with {proc.returncode}: {proc.stdout[-1000:]}{proc.stderr[-1000:]}")
    return proc


def read_ecos_csv(path: Path, instance: str, variable: str) -> list[float]:
    """Column ``instance::variable`` of an ecos result CSV after t = 0 (6 decimals)."""
    rows = list(csv.reader(path.open(newline="")))
    header = [h.strip() for h in rows[0]]
    k = header.index(f"{instance}::{variable}[REAL]")
    return [float(r[k]) for r in rows[2:]]  # rows[1] is t = 0


def with_ecos(fmu: Path, variable: str, steps: int, dt: float) -> list[float]:
    """The ``ecos`` C++ command line (CSV output, 6 decimals). Needs at least 10 steps (an ecos quirk)."""
    if steps < 10:
        raise ValueError(f"steps = {steps}: ecos divides by zero below 10 steps")
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        local = tmp / Path(fmu).name
        shutil.copy(fmu, local)
        run_ecos(["simulate", "--path", str(local), "--stopTime", repr(steps * dt), "--stepSize", repr(dt),
                  "--logLevel", "warn"], tmp)
        return read_ecos_csv(tmp / f"{local.stem}.csv", "instance", variable)
