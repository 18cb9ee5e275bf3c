"""The same PigTransit run in four hosts: fmpy simulate_fmu, fmpy FMU2Slave, OSP libcosim, ecos (C++).

Default parameters (water, d = 0.3 m, U = 2.8 m/s), 1 s steps for 20 s; the
speed traces must agree within 1e-6 m/s (ecos writes 6 decimals).
"""

import csv
import ctypes.util
import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmu_runner import Slave

from pig_model.hostenv import fmu_host_environment

T_END, DT = 20, 1.0


@pytest.fixture(scope="module")
def reference(pig_fmu):
    s = Slave(pig_fmu)
    try:
        trace = s.run(T_END, DT, record=("speed", "position"))
    finally:
        s.close()
    return np.array([v for _, v, _ in trace]), np.array([x for _, _, x in trace])


def test_simulate_fmu_agrees(pig_fmu, reference):
    r = simulate_fmu(str(pig_fmu), stop_time=T_END, step_size=DT, output_interval=DT,
                     output=["speed", "position"])
    speed = np.asarray(r["speed"][1:])
    assert np.max(np.abs(speed - reference[0])) < 1e-6
    assert np.max(np.abs(np.asarray(r["position"][1:]) - reference[1])) < 1e-6


def test_libcosim_agrees(pig_fmu, reference):
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    log_output_level(CosimLogLevel.ERROR)
    ex = CosimExecution.from_step_size(step_size=int(DT * 1e9))
    index = ex.add_local_slave(local_slave=CosimLocalSlave(fmu_path=str(pig_fmu), instance_name="pig"))
    refs = {v.name.decode(): v.reference for v in ex.slave_variables(index)}
    observer = CosimObserver.create_last_value()
    ex.add_observer(observer=observer)
    speeds = []
    for _ in range(T_END):
        assert ex.step(1)
        speeds.append(observer.last_real_values(index, [refs["speed"]])[0])
    assert np.max(np.abs(np.array(speeds) - reference[0])) < 1e-6


def _ecos_binary():
    try:
        import ecospy
    except ImportError:
        return None
    exe = Path(ecospy.__file__).parent / "binaries" / "ecos"
    return exe if exe.is_file() else None


def test_ecos_cli_agrees(pig_fmu, reference, tmp_path):
    """The ecos C++ host, run with exactly the environment ``pig-transit fmu-env`` prints."""
    exe = _ecos_binary()
    have_tbb = ctypes.util.find_library("tbb") is not None
    if exe is None or not have_tbb:
        if os.environ.get("CI"):
            pytest.fail(f"ecos host unavailable in CI (binary {exe}, libtbb12 {have_tbb})")
        pytest.skip("ecos binary or Debian's libtbb12 missing")
    if not os.access(exe, os.X_OK):
        exe.chmod(exe.stat().st_mode | 0o111)
    env = {"PATH": "/usr/bin:/bin", "TMPDIR": str(tmp_path), **fmu_host_environment()}
    fmu = tmp_path / "PigTransit.fmu"
    shutil.copy(pig_fmu, fmu)
    proc = subprocess.run([str(exe), "simulate", "--path", str(fmu), "--stopTime", str(T_END),
                           "--stepSize", str(DT), "--logLevel", "warn"],
                          cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    with open(tmp_path / "PigTransit.csv", newline="") as fh:
        rows = list(csv.reader(fh))
    header = [h.strip() for h in rows[0]]
    k = header.index("instance::speed[REAL]")
    speeds = np.array([float(r[k]) for r in rows[2:]])  # rows[1] is t = 0
    assert len(speeds) == T_END
    assert np.max(np.abs(speeds - reference[0])) < 1e-6


def test_fmu_env_command_prints_a_usable_environment(capsys):
    from pig_model.cli import main

    assert main(["fmu-env"]) == 0
    out = capsys.readouterr().out
    env = dict(line.removeprefix("export ").split("=", 1) for line in out.splitlines())
    assert Path(env["LD_PRELOAD"]).is_file() and "libpython" in env["LD_PRELOAD"]
    assert Path(env["PYTHONHOME"]).is_dir()
    import numpy

    assert any(Path(p, "numpy").is_dir() for p in env["PYTHONPATH"].split(os.pathsep))
    assert Path(numpy.__file__).parent.parent.as_posix() in env["PYTHONPATH"]
