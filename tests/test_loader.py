"""The FMU loader (fmu_src/loader/pig_fmu_loader.c): no environment, clear refusals, clean exits.

A small C host (tests/data/fmi_host.c, compiled here) loads an FMU's
``binaries/linux64/<model>.so`` under ``env -i PATH=/usr/bin:/bin``: the
loader must start the recorded Python itself, refuse a broken
``resources/python.cfg`` with a message naming the path and the fix (NULL
instance, no crash), and survive 20 load/unload rounds in one process.
"""

import os
import re
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import hosts
import pytest

from pig_transit_fmu import build
from pig_transit_fmu.hostenv import OVERRIDES, python_runtime

HOST_SOURCE = Path(__file__).parent / "data" / "fmi_host.c"
GLIBC_FLOOR = (2, 17)
"""Newest glibc symbol version the loader may need (the manylinux2014 floor; it needs 2.2.5 today)."""
LOADER_MAX_BYTES = 64 * 1024
"""Upper bound on the loader's size [bytes] (about 30 KiB stripped today)."""
ROUNDS = 20
SPEED_VR = "speed"


@pytest.fixture(scope="module")
def fmi_host(tmp_path_factory):
    exe = tmp_path_factory.mktemp("host") / "fmi_host"
    proc = subprocess.run([*build.c_compiler(), "-O1", "-pthread", "-o", str(exe), str(HOST_SOURCE), "-ldl"],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    return exe


def _extract(fmu: Path, folder: Path) -> Path:
    with zipfile.ZipFile(fmu) as z:
        z.extractall(folder)
    return folder


def _vr(folder: Path, name: str) -> int:
    xml = (folder / "modelDescription.xml").read_text()
    return int(re.search(rf'name="{name}" valueReference="(\d+)"', xml).group(1))


def _fmu_args(folder: Path, variable: str) -> list[str]:
    model = next((folder / "binaries" / "linux64").glob("*_py.so")).name.removesuffix("_py.so")
    lib = folder / "binaries" / "linux64" / f"{model}.so"
    return [str(lib), (folder / "resources").as_uri(), str(_vr(folder, variable))]


def _run_host(exe, folder: Path, rounds=1, steps=5, variable=SPEED_VR, env=None, threaded=False, more=()):
    """Run the C host on the FMU extracted in ``folder`` (and the ``(folder, variable)`` pairs of ``more``)."""
    args = [str(exe), str(rounds), str(steps), str(int(threaded)), *_fmu_args(folder, variable)]
    for f, v in more:
        args += _fmu_args(f, v)
    return subprocess.run(args, env={**hosts.CLEAN_ENV, **(env or {})}, capture_output=True, text=True, timeout=300)


def test_two_fmus_instantiated_at_once_from_two_threads_start_python_once(fmi_host, pig_fmu, line_fmu, tmp_path):
    """A host that instantiates from several threads: the loaders of two FMUs race to start Python."""
    pig, line = _extract(pig_fmu, tmp_path / "pig"), _extract(line_fmu, tmp_path / "line")
    proc = _run_host(fmi_host, pig, rounds=3, threaded=True, more=[(line, "fluid_velocity_at_pig")])
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    assert len(re.findall(r"^value ", proc.stdout, re.M)) == 6 and "instance NULL" not in proc.stdout


def _glibc_versions(lib: Path) -> set[tuple[int, ...]]:
    out = subprocess.run(["objdump", "-T", str(lib)], capture_output=True, text=True, check=True).stdout
    return {tuple(int(x) for x in v.split(".")) for v in re.findall(r"GLIBC_([0-9.]+)\)", out)}


def _exports(lib: Path) -> set[str]:
    out = subprocess.run(["objdump", "-T", str(lib)], capture_output=True, text=True, check=True).stdout
    return set(re.findall(r"\.text\s+\S+\s+(?:Base\s+)?(fmi2\w+)", out))


@pytest.mark.skipif(shutil.which("objdump") is None, reason="binutils' objdump missing")
def test_loader_is_small_forwards_everything_and_needs_an_old_glibc(pig_fmu, tmp_path):
    folder = _extract(pig_fmu, tmp_path)
    loader, real = folder / "binaries/linux64/PigTransit.so", folder / "binaries/linux64/PigTransit_py.so"
    assert loader.stat().st_size < LOADER_MAX_BYTES
    assert max(_glibc_versions(loader)) <= GLIBC_FLOOR
    assert _exports(real) and _exports(loader) == _exports(real)


def test_c_host_without_environment_loads_and_unloads_each_fmu_20_times(fmi_host, pig_fmu, line_fmu, tmp_path):
    """Both shimmed FMUs, 20 rounds each in one C process that starts no Python of its own."""
    expected = {"PigTransit": hosts.with_fmu2slave(pig_fmu, "speed", 5, 1.0)[-1],
                "PipelineFlow": hosts.with_fmu2slave(line_fmu, "fluid_velocity_at_pig", 5, 1.0)[-1]}
    for fmu, variable in ((pig_fmu, "speed"), (line_fmu, "fluid_velocity_at_pig")):
        proc = _run_host(fmi_host, _extract(fmu, tmp_path / fmu.stem), rounds=ROUNDS, variable=variable)
        assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
        values = [float(v) for v in re.findall(r"^value (\S+)$", proc.stdout, re.M)]
        assert len(values) == ROUNDS
        assert max(abs(v - expected[fmu.stem]) for v in values) < 1e-9


ECOS_AGREEMENT = 1e-6
"""Bound [m/s or m] on ecos against fmpy: ecos writes 6 decimals."""
OUTPUTS = {"PigTransit": "speed", "PipelineFlow": "fluid_velocity_at_pig", "SpeedController": "bypass_diameter"}


@pytest.mark.parametrize("model", OUTPUTS)
def test_ecos_without_environment_agrees_with_fmpy(fmu_dir, model):
    if hosts.ecos_binary() is None:
        if os.environ.get("CI"):
            pytest.fail("ecos host unavailable in CI (ecospy wheel or Debian's libtbb12 missing)")
        pytest.skip("ecos binary or Debian's libtbb12 missing")
    fmu = fmu_dir / f"{model}.fmu"
    reference = hosts.with_fmu2slave(fmu, OUTPUTS[model], 12, 1.0)
    ecos = hosts.with_ecos(fmu, OUTPUTS[model], 12, 1.0)
    assert len(ecos) == 12
    assert max(abs(a - b) for a, b in zip(ecos, reference, strict=True)) < ECOS_AGREEMENT


def test_python_host_loads_and_unloads_the_fmus_20_times_and_exits_cleanly(pig_fmu, line_fmu, tmp_path):
    """fmpy in a fresh interpreter, with Python's normal teardown at exit (no os._exit)."""
    code = ("import sys\nfrom fmpy import simulate_fmu\n"
            f"for _ in range({ROUNDS}):\n"
            "    for f in sys.argv[1:]:\n        simulate_fmu(f, stop_time=2.0, output_interval=1.0)\n")
    proc = subprocess.run([sys.executable, "-c", code, str(pig_fmu), str(line_fmu)], cwd=tmp_path,
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]


def _break(folder: Path, key: str, value: str) -> None:
    cfg = folder / "resources" / "python.cfg"
    cfg.write_text(re.sub(rf"^{key} = .*$", f"{key} = {value}", cfg.read_text(), flags=re.M))


@pytest.mark.parametrize(("key", "value", "message"), [
    ("libpython", "/nonexistent/libpython3.so", "libpython /nonexistent/libpython3.so (PIG_TRANSIT_LIBPYTHON) "
                                                "does not exist"),
    ("home", "/nonexistent-home", "Python home /nonexistent-home (PIG_TRANSIT_PYTHONHOME) has no standard library"),
    ("path", "/tmp", "no numpy in the Python path /tmp (PIG_TRANSIT_PYTHONPATH)"),
    ("version", "", "lacks libpython, home, path or version"),
])
def test_a_broken_python_cfg_gives_a_null_instance_and_the_reason(fmi_host, pig_fmu, tmp_path, key, value, message):
    folder = _extract(pig_fmu, tmp_path)
    _break(folder, key, value)
    proc = _run_host(fmi_host, folder)
    assert proc.returncode == 0, proc.stderr
    assert "instance NULL" in proc.stdout
    assert re.search(rf"^log 3 .*{re.escape(message)}", proc.stdout, re.M)  # the host's logger, as fmi2Error
    assert message in proc.stderr and "rebuild the FMU on this machine" in proc.stderr


def test_a_missing_python_cfg_is_named(fmi_host, pig_fmu, tmp_path):
    folder = _extract(pig_fmu, tmp_path)
    (folder / "resources" / "python.cfg").unlink()
    proc = _run_host(fmi_host, folder)
    assert proc.returncode == 0 and "instance NULL" in proc.stdout
    assert "cannot read " in proc.stdout and "resources/python.cfg" in proc.stdout


def test_a_python_of_another_version_is_refused(fmi_host, pig_fmu, tmp_path):
    """A machine whose Python differs from the build's: a home and path that look right for 3.99,
    the real libpython of this machine."""
    folder = _extract(pig_fmu, tmp_path / "fmu")
    home, path = tmp_path / "home", tmp_path / "site"
    (home / "lib" / "python3.99" / "encodings").mkdir(parents=True)
    (home / "lib" / "python3.99" / "encodings" / "__init__.py").write_text("")
    (path / "numpy").mkdir(parents=True)
    (path / "numpy" / "__init__.py").write_text("")
    for key, value in (("version", "3.99"), ("home", str(home)), ("path", str(path))):
        _break(folder, key, value)
    proc = _run_host(fmi_host, folder)
    assert proc.returncode == 0 and "instance NULL" in proc.stdout
    assert f"is Python {sys.version_info.major}.{sys.version_info.minor}" in proc.stdout
    assert "the FMU was built for 3.99" in proc.stdout


def test_a_relocated_install_runs_with_the_override_variables(fmi_host, pig_fmu, tmp_path):
    folder = _extract(pig_fmu, tmp_path)
    for key in OVERRIDES:
        _break(folder, key, f"/moved/{key}")
    runtime = python_runtime()
    proc = _run_host(fmi_host, folder, env={var: runtime[key] for key, var in OVERRIDES.items()})
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "instance NULL" not in proc.stdout and "value " in proc.stdout


def test_without_a_system_compiler_the_build_uses_zig(fmi_host, pig_fmu, tmp_path, monkeypatch):
    """The ziglang fallback: chosen when neither $CC nor cc exists; its loader runs the FMU the same."""
    pytest.importorskip("ziglang")
    objdump = shutil.which("objdump")
    monkeypatch.delenv("CC", raising=False)
    monkeypatch.setattr(build.shutil, "which", lambda name: None)
    zig = build.c_compiler()
    assert zig == [sys.executable, "-m", "ziglang", "cc", "-target", build.ZIG_TARGET]
    folder = _extract(pig_fmu, tmp_path / "fmu")
    loader = build.compile_loader(tmp_path / "zig_loader.so", zig)
    shutil.copy(loader, folder / "binaries" / "linux64" / "PigTransit.so")
    proc = _run_host(fmi_host, folder)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    expected = hosts.with_fmu2slave(pig_fmu, "speed", 5, 1.0)[-1]
    assert float(re.search(r"^value (\S+)$", proc.stdout, re.M).group(1)) == pytest.approx(expected, abs=1e-9)
    monkeypatch.undo()
    if objdump:
        assert max(_glibc_versions(loader)) <= GLIBC_FLOOR
