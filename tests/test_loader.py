"""The FMU loader (fmu_src/loader/pig_fmu_loader.c): no environment, clear refusals, clean exits.

A small C host (tests/data/fmi_host.c, compiled here) loads an FMU's
``binaries/linux64/<model>.so`` under ``env -i PATH=/usr/bin:/bin``: the
loader must start the recorded Python itself, refuse a broken
``resources/python.cfg`` with a message naming the path and the fix (NULL
instance, no crash), and survive 20 load/unload rounds in one process.
"""

import json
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


def _guid(folder: Path) -> str:
    from fmpy import read_model_description

    return read_model_description(str(folder)).guid


def _fmu_args(folder: Path, variable: str, guid: str | None = None) -> list[str]:
    """The C host's LIBRARY URI GUID VR for the FMU extracted in ``folder`` (its own GUID unless ``guid``)."""
    from fmpy import read_model_description

    md = read_model_description(str(folder))
    lib = folder / "binaries" / "linux64" / f"{md.coSimulation.modelIdentifier}.so"
    vr = next(v.valueReference for v in md.modelVariables if v.name == variable)
    return [str(lib), (folder / "resources").as_uri(), md.guid if guid is None else guid, str(vr)]


def _run_host(exe, folder: Path, rounds=1, steps=5, variable=SPEED_VR, env=None, threaded=False, more=(),
              guid=None):
    """Run the C host on the FMU extracted in ``folder`` (and the ``(folder, variable)`` pairs of ``more``)."""
    args = [str(exe), str(rounds), str(steps), str(int(threaded)), *_fmu_args(folder, variable, guid)]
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


@pytest.mark.skipif(shutil.which("valgrind") is None, reason="valgrind missing")
def test_python_host_ending_with_instances_alive_reads_no_freed_memory_at_exit(pig_fmu, line_fmu, tmp_path):
    """A script that ends with both FMUs instantiated and stepped, never freed (bench/loader_exit.py's host).

    Before the loader's exit handler, each FMU's finalizePythonInterpreter read the PyState
    that pythonfmu's static destructor had freed (PythonFMU #229): 2 invalid reads here.
    """
    code = ("import sys\nfrom pathlib import Path\nimport loader_exit\n"
            "print(loader_exit._valgrind_exit_errors([Path(f) for f in sys.argv[2:]], Path(sys.argv[1])))\n")
    proc = subprocess.run([sys.executable, "-c", code, str(tmp_path), str(pig_fmu), str(line_fmu)],
                          cwd=Path(__file__).resolve().parent.parent / "bench", capture_output=True, text=True,
                          timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert proc.stdout.strip() == "0", (tmp_path / "valgrind.txt").read_text()[-4000:]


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


# -- the GUID check (issue 9: a wrong GUID used to be accepted) --------------------------------------
OTHER_GUID = "00000000-0000-0000-0000-000000000000"
NOT_CHECKED = "is not checked"


@pytest.mark.parametrize("guid", [OTHER_GUID, ""])
def test_a_wrong_or_empty_guid_is_refused_naming_both(fmi_host, pig_fmu, tmp_path, guid):
    folder = _extract(pig_fmu, tmp_path / "fmu with space")  # the URI is percent-encoded
    proc = _run_host(fmi_host, folder, guid=guid)
    assert proc.returncode == 0 and "instance NULL" in proc.stdout, proc.stdout + proc.stderr
    shown = guid or "(empty)"
    assert re.search(rf"^log 3 fmuGUID {re.escape(shown)} is not this FMU's GUID {_guid(folder)} "
                     rf"\({re.escape(str(folder))}/resources/\.\./modelDescription\.xml\)", proc.stdout, re.M)


def test_a_wrong_guid_is_refused_through_fmpy(pig_fmu, tmp_path):
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE

    md = read_model_description(str(pig_fmu))
    messages = []
    cb = fmi2CallbackFunctions()
    cb.logger = fmi2CallbackLoggerTYPE(lambda env, inst, status, cat, msg: messages.append((status, msg.decode())))
    f = FMU2Slave(guid=OTHER_GUID, unzipDirectory=extract(str(pig_fmu), unzipdir=tmp_path),
                  modelIdentifier="PigTransit", instanceName="wrong")
    with pytest.raises(Exception, match="Failed to instantiate model"):
        f.instantiate(callbacks=cb)
    f.freeLibrary()
    assert messages == [(3, f"fmuGUID {OTHER_GUID} is not this FMU's GUID {md.guid} "
                            f"({tmp_path}/resources/../modelDescription.xml): the host passed the GUID of another "
                            "FMU or of another build of it; pass the guid of this FMU's modelDescription.xml")]


@pytest.mark.parametrize(("make", "why"), [
    (lambda md: md.unlink(), None),  # not extracted (fmpy's simulate_fmu): quiet unless logging is on
    (lambda md: (md.unlink(), md.symlink_to(md)), "cannot be opened"),  # a symlink loop
    (lambda md: (md.unlink(), md.mkdir()), "has no guid attribute in its first 8192 bytes"),
    (lambda md: (md.unlink(), os.mkfifo(md)), "has no guid attribute in its first 8192 bytes"),  # no hang
    (lambda md: (md.unlink(), md.symlink_to("/dev/zero")), "has no guid attribute in its first 8192 bytes"),
    (lambda md: md.write_text("<fmiModelDescription fmiVersion='2.0' guid='" + "x" * 9000), "has no guid"),
])
def test_without_a_readable_model_description_the_guid_is_not_checked(fmi_host, pig_fmu, tmp_path, make, why):
    """The decision (documented in the loader and README): the FMU runs; a warning names the file's problem."""
    folder = _extract(pig_fmu, tmp_path)
    args = [str(fmi_host), "1", "5", "0", *_fmu_args(folder, SPEED_VR, OTHER_GUID)]
    make(folder / "modelDescription.xml")
    proc = subprocess.run(args, env=hosts.CLEAN_ENV, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0 and "value " in proc.stdout, proc.stdout + proc.stderr
    if why is None:
        assert "GUID" not in proc.stdout + proc.stderr
    else:
        assert re.search(rf"^log 1 the GUID {OTHER_GUID} {NOT_CHECKED}: the model description beside the "
                         rf"resources \S+ {why}", proc.stdout, re.M)


NULL_CASES = """
import ctypes, json, sys
from ctypes import byref, c_char_p, c_int, c_void_p
from fmpy.fmi2 import fmi2CallbackFunctions, fmi2CallbackLoggerTYPE
lib = ctypes.CDLL(sys.argv[1])
lib.fmi2Instantiate.restype = c_void_p
lib.fmi2Instantiate.argtypes = [c_char_p, c_int, c_char_p, c_char_p, c_void_p, c_int, c_int]
lib.fmi2GetReal.argtypes = [c_void_p, c_void_p, ctypes.c_size_t, c_void_p]
logged = []
cb = fmi2CallbackFunctions()
cb.logger = fmi2CallbackLoggerTYPE(lambda env, inst, status, cat, msg: logged.append(msg.decode()))
uri, guid = sys.argv[2].encode(), sys.argv[3].encode()
cases = {"NULL GUID": (b"x", 1, None, uri, byref(cb)), "NULL resources": (b"x", 1, guid, None, byref(cb)),
         "NULL name": (None, 1, guid, uri, byref(cb)), "NULL callbacks": (b"x", 1, guid, uri, None),
         "NULL logger": (b"x", 1, guid, uri, byref(fmi2CallbackFunctions())),
         "model exchange": (b"x", 0, guid, uri, byref(cb))}
out = {name: [lib.fmi2Instantiate(*args, 0, 0), logged.pop() if logged else None] for name, args in cases.items()}
out["getReal on NULL"] = [lib.fmi2GetReal(None, None, 0, None), None]
print(json.dumps(out))
"""


def test_null_arguments_and_model_exchange_are_refused_without_a_crash(pig_fmu, tmp_path):
    """pythonfmu would build C++ strings from NULL and call a NULL logger: the loader refuses first."""
    folder = _extract(pig_fmu, tmp_path)
    lib, uri, guid, _ = _fmu_args(folder, SPEED_VR)
    proc = subprocess.run([sys.executable, "-c", NULL_CASES, lib, uri, guid], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    nulls = "the instance name, the resource location, the callback functions and their logger must not be NULL"
    assert out == {"NULL GUID": [None, f"fmuGUID NULL is not this FMU's GUID {guid} ({folder}/resources/../"
                                       "modelDescription.xml): the host passed the GUID of another FMU or of "
                                       "another build of it; pass the guid of this FMU's modelDescription.xml"],
                   "NULL resources": [None, f"fmi2Instantiate refused: {nulls}"],
                   "NULL name": [None, f"fmi2Instantiate refused: {nulls}"],
                   "NULL callbacks": [None, None], "NULL logger": [None, None],
                   "model exchange": [None, "fmi2Instantiate refused: fmuType 0; this FMU is co-simulation only (1)"],
                   "getReal on NULL": [3, None]}
    assert proc.stderr.count(nulls) == 4


def test_fmpy_simulate_fmu_extracts_no_model_description_and_with_logging_on_is_told(pig_fmu):
    from fmpy import simulate_fmu

    messages = []
    simulate_fmu(str(pig_fmu), stop_time=1.0, output_interval=1.0, debug_logging=True,
                 logger=lambda env, inst, status, cat, msg: messages.append((status, msg.decode())))
    assert any(status == 0 and re.fullmatch(
        rf"the GUID \S+ {NOT_CHECKED}: the model description beside the resources \S+ does not exist \(a host may "
        r"extract only the binaries and resources, as fmpy's simulate_fmu does\)", msg) for status, msg in messages)


@pytest.mark.parametrize("host", ["fmpy", "libcosim", "ecos"])
def test_every_host_passes_the_guid_the_loader_checks(pig_fmu, tmp_path, capfd, host):
    """A run that works and no 'not checked' message: the loader found the model description and the GUIDs agree."""
    if host == "ecos":
        if hosts.ecos_binary() is None:
            pytest.skip("ecos binary or Debian's libtbb12 missing")
        shutil.copy(pig_fmu, tmp_path / pig_fmu.name)
        proc = hosts.run_ecos(["simulate", "--path", str(tmp_path / pig_fmu.name), "--stopTime", "10",
                               "--stepSize", "1"], tmp_path)
        output = proc.stdout + proc.stderr
        assert len(hosts.read_ecos_csv(tmp_path / "PigTransit.csv", "instance", SPEED_VR)) == 10
    else:
        run = hosts.with_fmu2slave if host == "fmpy" else hosts.with_libcosim
        assert len(run(pig_fmu, SPEED_VR, 3, 1.0)) == 3
        output = capfd.readouterr().err
    assert NOT_CHECKED not in output and "GUID" not in output, output[-2000:]
