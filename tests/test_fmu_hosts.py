"""The same PigTransit run in four hosts: fmpy simulate_fmu, fmpy FMU2Slave, OSP libcosim, ecos (C++).

Default parameters (water, d = 0.3 m, U = 2.8 m/s), 1 s steps for 20 s; the
speed traces must agree within 1e-6 m/s (ecos writes 6 decimals).
"""

import ctypes.util
import os
import sys
from pathlib import Path

import hosts
import numpy as np
import pytest

STEPS, DT = 20, 1.0


@pytest.fixture(scope="module")
def reference(pig_fmu):
    return np.array(hosts.with_fmu2slave(pig_fmu, "speed", STEPS, DT))


def test_reference_is_the_steady_speed(reference):
    from pig_model import load_map
    from pig_model.steady import steady_speed

    assert reference[-1] == pytest.approx(steady_speed(load_map("water"), 0.3, 2.8).speed, abs=1e-9)


@pytest.mark.parametrize("host", ["with_simulate_fmu", "with_libcosim", "with_ecos"])
def test_hosts_agree(pig_fmu, reference, host):
    if host == "with_ecos" and hosts.ecos_binary() is None:
        if os.environ.get("CI"):
            pytest.fail("ecos host unavailable in CI (ecospy wheel or Debian's libtbb12 missing)")
        pytest.skip("ecos binary or Debian's libtbb12 missing")
    speeds = np.array(getattr(hosts, host)(pig_fmu, "speed", STEPS, DT))
    assert len(speeds) == STEPS
    assert np.max(np.abs(speeds - reference)) < 1e-6


def test_ecos_binary_is_none_without_libtbb_where_the_wheel_cannot_load(tmp_path, monkeypatch):
    """Without Debian's libtbb12 the ecos tests skip. ``import ecospy`` there raises ``OSError`` (its
    ``__init__`` loads ``libecosc``), which the old ``except ImportError`` let through: the tests failed.
    Here a stand-in wheel raises so on import, and no libtbb is found."""
    fake = tmp_path / "ecospy"
    (fake / "binaries").mkdir(parents=True)
    (fake / "binaries" / "ecos").write_bytes(b"")
    (fake / "__init__.py").write_text('raise OSError("libtbb.so.12: cannot open shared object file")\n')
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.delitem(sys.modules, "ecospy", raising=False)
    monkeypatch.setattr(ctypes.util, "find_library", lambda name: None)
    assert hosts.ecos_binary() is None
    assert "ecospy" not in sys.modules  # found, not imported


def test_fmu_env_command_prints_the_loader_overrides(capsys):
    from pig_transit.cli import main

    assert main(["fmu-env"]) == 0
    out = capsys.readouterr().out
    env = dict(line.removeprefix("export ").split("=", 1) for line in out.splitlines())
    assert set(env) == {"PIG_TRANSIT_LIBPYTHON", "PIG_TRANSIT_PYTHONHOME", "PIG_TRANSIT_PYTHONPATH"}
    assert Path(env["PIG_TRANSIT_LIBPYTHON"]).is_file() and "libpython" in env["PIG_TRANSIT_LIBPYTHON"]
    assert Path(env["PIG_TRANSIT_PYTHONHOME"]).is_dir()
    import numpy

    assert Path(numpy.__file__).parent.parent.as_posix() in env["PIG_TRANSIT_PYTHONPATH"].split(os.pathsep)


def test_fmus_survive_a_host_that_deletes_each_extraction(pig_fmu, line_fmu, tmp_path):
    """fmpy's simulate_fmu extracts to a temporary folder and deletes it afterwards; the next
    FMU in the same process must not depend on the deleted copy of pig_model (a fresh
    interpreter, so pig_model is first imported from inside an FMU)."""
    import subprocess
    import sys

    # os._exit skips the interpreter's teardown, where pythonfmu's native layer may corrupt the heap
    # after several FMU libraries were loaded and unloaded (PythonFMU issue #228, open upstream)
    code = (
        "import os, sys\n"
        "from fmpy import simulate_fmu\n"
        "for f in sys.argv[1:]:\n"
        "    r = simulate_fmu(f, stop_time=3.0, output_interval=1.0)\n"
        "    print(float(r[r.dtype.names[2]][-1]))\n"
        "sys.stdout.flush()\n"
        "os._exit(0)\n"
    )
    args = [str(pig_fmu), str(line_fmu), str(pig_fmu), str(line_fmu)]
    proc = subprocess.run([sys.executable, "-c", code, *args], cwd=tmp_path, capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode == 0, proc.stderr
    values = [float(v) for v in proc.stdout.split()]
    assert values[0] == values[2] and values[1] == values[3]
    assert values[0] == pytest.approx(2.21097, abs=1e-5) and values[1] == pytest.approx(0.0034, abs=1e-4)
