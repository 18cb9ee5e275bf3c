"""Version skew (issue 9): an FMU runs the code it carries, or refuses naming both versions.

Python keeps one module per name per process: a second FMU of the same name is served
by the first one's slave class, and every FMU by the first ``pig_model`` imported. A
slave module, ``pig_model`` or ``fmu_support`` other than the one the process already
runs is refused at instantiation (``fmu_support.check_own_class`` and
``check_same_code``). Each case runs in a fresh interpreter.
"""

import shutil
import subprocess
import sys

import pytest

from pig_transit_fmu import build

RUN = """
import sys
sys.path.insert(0, {tests!r})
if {host_first!r}:
    import pig_model  # the host's own copy, imported before any FMU
from fmu_runner import Slave
for path in sys.argv[1:]:
    try:
        s = Slave(path, inclination=0.05)
    except Exception as exc:
        print("refused", type(exc).__name__)
        continue
    s.run(5.0, 1.0)
    print("speed", repr(s.get("speed")))
"""


@pytest.fixture(scope="module")
def patched_fmu(tmp_path_factory):
    """PigTransit built from a pig_model whose gravity is doubled (other code, same names)."""
    tmp = tmp_path_factory.mktemp("patched")
    physics = tmp / "pig_model"
    shutil.copytree(build.PHYSICS, physics, ignore=shutil.ignore_patterns("__pycache__"))
    params = physics / "parameters.py"
    text = params.read_text()
    assert "GRAVITY = 9.80665" in text
    params.write_text(text.replace("GRAVITY = 9.80665", "GRAVITY = 2 * 9.80665"))
    out = tmp / "out"
    code = ("import sys; sys.path.insert(0, sys.argv[1])\nfrom pathlib import Path\nfrom pig_transit_fmu import build\n"
            "assert build.PHYSICS == Path(sys.argv[1]).resolve() / 'pig_model'\n"
            "build.build('PigTransit', Path(sys.argv[2]))\n")  # its own process: its pig_model is the patched one
    proc = subprocess.run([sys.executable, "-c", code, str(tmp), str(out)], capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode == 0, proc.stderr
    return out / "PigTransit.fmu"


def _run(*fmus, host_first=False):
    code = RUN.format(tests=str(build.FMU_SRC.parent / "tests"), host_first=host_first)
    proc = subprocess.run([sys.executable, "-c", code, *map(str, fmus)], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 0, proc.stderr
    return proc.stdout.split("\n")[:-1], proc.stderr


@pytest.fixture(scope="module")
def normal(pig_fmu):
    """What the normal build prints alone."""
    (line,), _ = _run(pig_fmu)
    return line


def test_each_build_alone_runs_its_own_code(normal, patched_fmu):
    (patched,), _ = _run(patched_fmu)
    assert normal.startswith("speed") and patched.startswith("speed")
    assert normal != patched  # uphill with double gravity: another speed


def test_second_build_of_other_code_refused_in_one_process(pig_fmu, patched_fmu, normal):
    out, err = _run(pig_fmu, patched_fmu, pig_fmu)
    assert out == [normal, "refused Exception", normal]
    assert "this FMU carries pig_model (code " in err and "but the process already runs pig_model" in err
    assert "in separate processes" in err


def test_host_pig_model_first(pig_fmu, patched_fmu, normal):
    out, err = _run(pig_fmu, patched_fmu, host_first=True)  # same code as the host's: runs; other: refused
    assert out == [normal, "refused Exception"]
    assert str(build.PHYSICS) in err
