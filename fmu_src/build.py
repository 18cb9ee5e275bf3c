"""Build the pig-transit FMUs and finish their model descriptions.

``python build_fmu.py [--out DIR]`` (or ``python -m pig_transit_fmu.build``) writes ``DIR/PigTransit.fmu`` and
``DIR/PipelineFlow.fmu`` (default ``build/``). Only the physics travels in
each FMU's ``resources/``: ``pig_model`` without its offline analysis tools
(``FMU_PHYSICS_EXCLUDE``), with its bundled maps and profiles, and the FMU
helpers as ``pig_transit_fmu/fmu_support.py``.

pythonfmu writes no units, min/max or InitialUnknowns, so the model
description is post-processed here:

* a ``unit`` on every Real, read from the trailing ``[unit]`` of its
  description, and the matching ``UnitDefinitions`` (SI base-unit exponents);
* ``min``/``max`` from the slave class's ``BOUNDS``;
* ``ModelStructure``: ``Outputs`` and ``InitialUnknowns`` (every output is
  ``initial="calculated"`` and depends on the parameters and inputs);
* model description, version and license come from the slave class.

Each FMU is made self-sufficient on Linux (:func:`install_loader`): pythonfmu's
``binaries/linux64/<model>.so`` becomes ``<model>_py.so``, the C loader of
``loader/pig_fmu_loader.c`` (compiled by :func:`compile_loader`) takes its
name, and ``resources/python.cfg`` records the Python runtime it starts
(:mod:`pig_transit_fmu.hostenv`).
"""

from __future__ import annotations

import argparse
import importlib
import re
import shutil
import subprocess
import sys
import tempfile
import threading
import zipfile
from pathlib import Path
from xml.dom import minidom
from xml.etree import ElementTree as ET

import pig_model

FMU_SRC = Path(__file__).resolve().parent
"""The slave scripts and ``fmu_support.py`` (the ``fmu_src/`` folder, installed as ``pig_transit_fmu``)."""
PHYSICS = Path(pig_model.__file__).resolve().parent
"""The ``pig_model`` package that travels inside each FMU."""
FMU_PHYSICS_EXCLUDE = ("calibrate.py", "steady.py", "orifice.py")
"""Offline analysis modules of ``pig_model`` that no FMU imports (``steady`` needs scipy)."""
FMUS = ("PigTransit", "PipelineFlow", "SpeedController", "CompressibleLine")
LOADER_SOURCE = FMU_SRC / "loader" / "pig_fmu_loader.c"
"""The C forwarding library put in front of pythonfmu's library (no Python headers)."""
LOADER_FLAGS = ("-shared", "-fPIC", "-O2", "-fvisibility=hidden", "-U_FORTIFY_SOURCE", "-D_FORTIFY_SOURCE=0",
                "-fno-stack-protector", "-s")
"""Compiler flags: no fortified or stack-protector libc entry points, so the glibc floor stays 2.2.5."""
ZIG_TARGET = "x86_64-linux-gnu.2.17"
"""Target of the ``ziglang`` fallback compiler: the oldest glibc zig links against."""

# unit: exponents of (kg, m, s, K, rad)
UNITS = {
    "1": {},
    "m": {"m": 1},
    "m/s": {"m": 1, "s": -1},
    "m/s2": {"m": 1, "s": -2},
    "m3/s": {"m": 3, "s": -1},
    "rad": {"rad": 1},
    "kg": {"kg": 1},
    "kg/m3": {"kg": 1, "m": -3},
    "N": {"kg": 1, "m": 1, "s": -2},
    "Pa": {"kg": 1, "m": -1, "s": -2},
    "s": {"s": 1},
    "Pa.s": {"kg": 1, "m": -1, "s": -1},
    "s2/m5": {"s": 2, "m": -5},
    "kg/s": {"kg": 1, "s": -1},
    "m2": {"m": 2},
    "K": {"K": 1},
    "J/(kg.K)": {"m": 2, "s": -2, "K": -1},
}
_UNIT_RE = re.compile(r"\[([^\]]+)\]\s*$")


def _load_slave_class(name: str):
    return getattr(importlib.import_module(f"pig_transit_fmu.{name}"), name)


def _stage_project_files(tmp: Path) -> list[Path]:
    """Copy what travels inside an FMU into ``tmp``: the physics package and the FMU helpers."""
    physics = tmp / "pig_model"
    shutil.copytree(PHYSICS, physics, ignore=shutil.ignore_patterns("__pycache__", *FMU_PHYSICS_EXCLUDE))
    helpers = tmp / "pig_transit_fmu"
    helpers.mkdir()
    (helpers / "__init__.py").write_text('"""FMU helpers bundled into an FMU\'s resources."""\n')
    shutil.copy(FMU_SRC / "fmu_support.py", helpers / "fmu_support.py")
    return [physics, helpers]


def _strip_whitespace(root: ET.Element) -> None:
    """Drop pythonfmu's pretty-print whitespace, so that the document can be printed again."""
    for elem in root.iter():
        if elem.text is not None and not elem.text.strip():
            elem.text = None
        if elem.tail is not None and not elem.tail.strip():
            elem.tail = None


def _annotate_real(sv: ET.Element, real: ET.Element, bounds: dict[str, tuple]) -> str:
    """Set the ``unit`` (from the description's trailing ``[unit]``) and ``min``/``max`` of one Real."""
    name = sv.get("name")
    m = _UNIT_RE.search(sv.get("description", ""))
    if not m or m.group(1) not in UNITS:
        raise ValueError(f"variable {name!r}: description must end with a known [unit] "
                         f"({', '.join(UNITS)}), got {sv.get('description')!r}")
    real.set("unit", m.group(1))
    lo, hi = bounds.get(name, (None, None))
    if lo is not None:
        real.set("min", repr(float(lo)))
    if hi is not None:
        real.set("max", repr(float(hi)))
    return m.group(1)


def _insert_unit_definitions(root: ET.Element, used: list[str]) -> None:
    unit_defs = ET.Element("UnitDefinitions")
    for unit in used:
        u = ET.SubElement(unit_defs, "Unit", name=unit)
        ET.SubElement(u, "BaseUnit", {k: str(v) for k, v in UNITS[unit].items()})
    pos = next(i for i, c in enumerate(root) if c.tag in ("LogCategories", "DefaultExperiment", "ModelVariables"))
    root.insert(pos, unit_defs)


def _write_structure(root: ET.Element, outputs: list[int]) -> None:
    """``Outputs`` and ``InitialUnknowns``: every output, each ``initial="calculated"``."""
    structure = root.find("ModelStructure")
    for child in list(structure):
        structure.remove(child)
    if outputs:
        for tag in ("Outputs", "InitialUnknowns"):
            group = ET.SubElement(structure, tag)
            for i in outputs:
                ET.SubElement(group, "Unknown", index=str(i))


def finish_model_description(xml: bytes, bounds: dict[str, tuple]) -> bytes:
    """Return ``xml`` with units, bounds and a complete ModelStructure.

    Raises
    ------
    ValueError
        If a Real has no ``[unit]`` at the end of its description or the
        unit is not in ``UNITS``.
    """
    root = ET.fromstring(xml)
    _strip_whitespace(root)
    used, outputs = [], []
    for index, sv in enumerate(root.find("ModelVariables").findall("ScalarVariable"), start=1):
        if sv.get("causality") == "output":
            outputs.append(index)
        real = sv.find("Real")
        if real is not None:
            unit = _annotate_real(sv, real, bounds)
            used += [unit] if unit not in used else []
    _insert_unit_definitions(root, used)
    _write_structure(root, outputs)
    text = ET.tostring(root, encoding="unicode")
    return minidom.parseString(text).toprettyxml(indent="  ", encoding="UTF-8")


def build(name: str, out: Path) -> Path:
    """Build ``fmu_src/<name>.py`` into ``out/<name>.fmu`` and finish its model description."""
    from pythonfmu.builder import FmuBuilder

    out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="pig_fmu_") as tmp:
        staged = Path(tmp) / "staged"
        staged.mkdir()
        path_before = list(sys.path)
        try:
            raw = FmuBuilder.build_FMU(FMU_SRC / f"{name}.py", dest=Path(tmp),
                                       project_files=_stage_project_files(staged),
                                       canGetAndSetFMUstate=True, canSerializeFMUstate=True)
        finally:
            sys.path[:] = path_before  # the builder leaves fmu_src/ on sys.path
        slave = _load_slave_class(name)
        target = out / f"{name}.fmu"
        with zipfile.ZipFile(raw) as src, zipfile.ZipFile(target, "w", zipfile.ZIP_DEFLATED) as dst:
            for item in src.infolist():
                if "__pycache__" in item.filename:
                    continue
                data = src.read(item.filename)
                if item.filename == "modelDescription.xml":
                    data = finish_model_description(data, getattr(slave, "BOUNDS", {}))
                dst.writestr(item, data)
        install_loader(target, compile_loader(Path(tmp) / "loader.so"))
    return target


def c_compiler() -> list[str]:
    """The C compiler command: ``$CC``, else ``cc`` on the PATH, else the ``ziglang`` package's ``zig cc``.

    Raises
    ------
    FileNotFoundError
        If there is none of them.
    """
    import os

    if os.environ.get("CC"):
        return os.environ["CC"].split()
    if shutil.which("cc"):
        return ["cc"]
    try:
        import ziglang  # noqa: F401
    except ImportError:
        raise FileNotFoundError("no C compiler for the FMU loader: set CC, install one (apt-get install gcc) "
                                "or pip install ziglang") from None
    return [sys.executable, "-m", "ziglang", "cc", "-target", ZIG_TARGET]


def compile_loader(dest: Path, compiler: list[str] | None = None) -> Path:
    """Compile ``LOADER_SOURCE`` into the shared library ``dest`` and return it.

    Raises
    ------
    RuntimeError
        If the compiler fails; the message holds its command and output.
    """
    cmd = [*(compiler or c_compiler()), *LOADER_FLAGS, "-o", str(dest), str(LOADER_SOURCE)]
    if "ziglang" not in cmd:
        cmd += ["-Wl,--no-as-needed", "-l:libdl.so.2"]  # where glibc < 2.34 keeps the dl* functions
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    if proc.returncode != 0 or not dest.is_file():
        raise RuntimeError(f"compiling the FMU loader failed: {' '.join(cmd)}\n{proc.stdout}{proc.stderr}")
    return dest


def install_loader(fmu: Path, loader: Path) -> None:
    """Put ``loader`` in front of pythonfmu's Linux library in ``fmu`` and add ``resources/python.cfg``.

    ``binaries/linux64/<model>.so`` is renamed ``<model>_py.so`` and ``loader``
    takes its name. The archive is rewritten in place.
    """
    from pig_transit_fmu.hostenv import python_config

    model = ET.fromstring(zipfile.ZipFile(fmu).read("modelDescription.xml")).find("CoSimulation").get(
        "modelIdentifier")
    lib = f"binaries/linux64/{model}.so"
    tmp = fmu.with_suffix(".shimmed")
    with zipfile.ZipFile(fmu) as src, zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as dst:
        for item in src.infolist():
            if item.filename == lib:
                renamed = zipfile.ZipInfo(f"binaries/linux64/{model}_py.so", item.date_time)
                renamed.external_attr, renamed.compress_type = item.external_attr, zipfile.ZIP_DEFLATED
                dst.writestr(renamed, src.read(item))
                dst.write(loader, lib)
            elif item.filename != "resources/python.cfg":
                dst.writestr(item, src.read(item))
        dst.writestr("resources/python.cfg", python_config())
    tmp.replace(fmu)


def source_digest() -> str:
    """A hash of everything that goes into the FMUs (sources, maps, profiles, pythonfmu version)."""
    import hashlib

    import pythonfmu

    from pig_transit_fmu.hostenv import python_config

    h = hashlib.sha256(pythonfmu.__version__.encode())
    h.update(python_config().encode())  # the runtime each FMU's loader starts
    for folder in (PHYSICS, FMU_SRC):
        for p in sorted(folder.rglob("*")):
            if p.is_file() and p.suffix in (".py", ".csv", ".c") and "__pycache__" not in p.parts:
                h.update(f"{folder.name}/{p.relative_to(folder).as_posix()}".encode())
                h.update(p.read_bytes())
    return h.hexdigest()[:16]


STALE_BUILD_AGE = 3600.0
"""Age [s] after which a ``building-*`` folder counts as abandoned even if its process id is alive
again (reused): a build of every FMU takes seconds."""


def _process_alive(pid: int) -> bool:
    import os

    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # exists, another user's
        return True
    return True


def clean_stale_builds(root: Path) -> list[Path]:
    """Remove the ``building-<pid>-*`` folders of interrupted builds under ``root``; return them.

    A folder counts as abandoned when its process is gone or it is older than
    ``STALE_BUILD_AGE``; a build still running in another process is left alone.
    """
    import time

    removed = []
    for folder in root.glob("building-*"):
        pid = folder.name.split("-")[1]
        try:
            age = time.time() - folder.stat().st_mtime
        except OSError:
            continue
        if not pid.isdigit() or not _process_alive(int(pid)) or age > STALE_BUILD_AGE:
            shutil.rmtree(folder, ignore_errors=True)
            removed.append(folder)
    return removed


CACHE_ENV = "PIG_TRANSIT_CACHE"
"""Environment variable naming the FMU cache folder (default ``~/.cache/pig-transit``)."""
CACHE_KEEP = 5
"""Most ``fmus-<digest>`` folders [1] a build leaves in the cache, the one just built counted
(:func:`prune_cache`): the others used last are kept, older ones removed, except any folder a running process
uses. Overridden by ``$PIG_TRANSIT_CACHE_KEEP`` (:data:`CACHE_KEEP_ENV`)."""
CACHE_KEEP_ENV = "PIG_TRANSIT_CACHE_KEEP"
"""Environment variable overriding :data:`CACHE_KEEP`: an integer >= 1."""
USE_STAMP = "last-use"
"""File in each ``fmus-<digest>`` folder: its mtime is the folder's last use (:func:`use_folder`), and every
process using the folder holds a shared ``fcntl.flock`` on it while it lives, which a prune needs exclusively."""

_HELD: dict[Path, int] = {}
"""The folders this process uses: the open file descriptor of each one's :data:`USE_STAMP`, its shared lock held
until the process ends (released by the kernel then, however the process ends)."""
_HELD_LOCK = threading.RLock()
"""Guards :data:`_HELD` (a check and a change of it are one step): threads of one process may use folders at once."""


def cache_root(cache: Path | None = None) -> Path:
    """The FMU cache folder: ``cache``, else ``$PIG_TRANSIT_CACHE``, else ``~/.cache/pig-transit``."""
    import os

    return Path(cache or os.environ.get(CACHE_ENV) or Path.home() / ".cache" / "pig-transit")


def cache_keep(keep: int | None = None) -> int:
    """How many FMU builds a prune keeps: ``keep``, else ``$PIG_TRANSIT_CACHE_KEEP``, else :data:`CACHE_KEEP`.

    Raises
    ------
    ValueError
        ``"PIG_TRANSIT_CACHE_KEEP = 0: must be an integer >= 1"`` (or ``keep = ...``) for anything else.
    """
    import os

    from pig_model.checks import check_number, parse_number

    if keep is not None:
        return check_number("keep", keep, low=1, integer=True)
    text = os.environ.get(CACHE_KEEP_ENV)
    if not text:  # unset or empty, as $PIG_TRANSIT_CACHE
        return CACHE_KEEP
    value, written = parse_number(text.strip(), integer=True)
    return check_number(CACHE_KEEP_ENV, value, low=1, integer=True, written=written)


def _same_file(fd: int, path: Path) -> bool:
    """Whether the open ``fd`` is still the file at ``path`` (not removed or replaced since it was opened)."""
    import os

    try:
        here, there = os.stat(path), os.fstat(fd)
    except OSError:
        return False
    return (here.st_dev, here.st_ino) == (there.st_dev, there.st_ino)


def _open_stamp(folder: Path, dated: float | None = None) -> int | None:
    """An open file descriptor of ``folder``'s :data:`USE_STAMP` (created if missing, dated ``dated`` [s since the
    epoch] if given: a prune's stamp must not make a folder look used now); ``None`` if the folder is gone. A
    cache this process may not write is opened for reading (a lock needs no more)."""
    import os

    stamp = folder / USE_STAMP
    try:
        if dated is not None:
            try:  # made here: dated as the folder's last use, not now
                fd = os.open(stamp, os.O_RDWR | os.O_CREAT | os.O_EXCL, 0o644)
            except FileExistsError:
                pass
            else:
                try:
                    os.utime(fd, (dated, dated))
                except OSError:  # undated: it may then look used now, and survive one more prune
                    pass
                return fd
        return os.open(stamp, os.O_RDWR | os.O_CREAT, 0o644)
    except PermissionError:
        try:
            return os.open(stamp, os.O_RDONLY)
        except OSError:
            return None
    except OSError:
        return None


def use_folder(folder: Path) -> bool:
    """Mark ``folder`` used by this process until it ends: a shared lock on its :data:`USE_STAMP`, whose mtime
    is set to now. Waits while a prune removes it; ``False`` if it is gone (then it must be built again).

    A cache this process cannot write (no stamp, and none can be made) is used unmarked: ``True``.
    """
    import fcntl
    import os

    with _HELD_LOCK:
        fd = _HELD.get(folder)
        if fd is None or not _same_file(fd, folder / USE_STAMP):
            _release(folder)  # (removed by hand since)
            fd = _open_stamp(folder)
            if fd is None:
                return folder.is_dir() and not os.access(folder, os.W_OK)
            try:
                fcntl.flock(fd, fcntl.LOCK_SH)  # blocks while a prune holds it exclusively
            except OSError:  # a file system without working locks (ENOLCK, EOPNOTSUPP): used unlocked
                os.close(fd)
                return folder.is_dir()
            except BaseException:  # interrupted while waiting: no descriptor left open
                os.close(fd)
                raise
            if not _same_file(fd, folder / USE_STAMP):  # that prune removed the folder
                os.close(fd)
                return False
            _HELD[folder] = fd
        try:
            os.utime(fd)
        except OSError:  # another user's stamp in a shared cache: used, not dated
            pass
        return True


def _remove_unused(folder: Path) -> bool:
    """Remove ``folder`` unless a process uses it (holds its :data:`USE_STAMP`); whether it was removed.

    Under the exclusive lock it is renamed ``removing-<pid>-<name>`` (so that a process waiting to use it
    finds it gone), then deleted.
    """
    import fcntl
    import os

    fd = _open_stamp(folder, dated=_last_use(folder))
    if fd is None:
        return False
    gone = folder.with_name(f"removing-{os.getpid()}-{folder.name}")
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        if not _same_file(fd, folder / USE_STAMP):  # removed by another prune meanwhile
            return False
        folder.rename(gone)
    except OSError:  # BlockingIOError: in use
        return False
    finally:
        os.close(fd)
    shutil.rmtree(gone, ignore_errors=True)
    return True


def _last_use(folder: Path) -> float | None:
    """When ``folder`` was last used [s since the epoch]: its :data:`USE_STAMP`'s mtime, or (a folder of a
    pig-transit that wrote none) its own; ``None`` if it is gone."""
    for path in (folder / USE_STAMP, folder):
        try:
            return path.stat().st_mtime
        except FileNotFoundError:
            continue
    return None


def prune_cache(root: Path, current: Path, keep: int) -> list[Path]:
    """Remove the ``fmus-<digest>`` folders under ``root`` beyond the ``keep`` used last; return them.

    ``current`` is always kept and counts as one of the ``keep``; a folder some process uses (a shared lock on
    its :data:`USE_STAMP`, :func:`use_folder`) is kept whatever its age, and ``building-*`` folders are not
    touched. The leftovers of an interrupted prune (``removing-*``) are deleted.
    """
    dated = [(when, folder) for folder in root.glob("fmus-*")
             if folder != current and (when := _last_use(folder)) is not None]
    dated.sort(reverse=True)
    removed = [folder for _, folder in dated[max(keep - 1, 0):] if _remove_unused(folder)]
    for leftover in root.glob("removing-*"):
        shutil.rmtree(leftover, ignore_errors=True)
    return removed


def _complete(folder: Path) -> bool:
    return all((folder / f"{name}.fmu").is_file() for name in FMUS)


def cached_folder(root: Path | None = None) -> Path:
    """The cache's folder of FMUs built from these sources: ``<root>/fmus-<digest>``, ``root`` by default
    :func:`cache_root`'s."""
    return (root or cache_root()) / f"fmus-{source_digest()}"


def _build_into(root: Path, folder: Path) -> None:
    """Build every FMU into ``building-<pid>-*`` under ``root``, used (:func:`use_folder`) before it is renamed
    ``folder``, so that no prune finds it unused; or use the ``folder`` another process finished first."""
    import os

    root.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f"building-{os.getpid()}-", dir=root))  # same file system: atomic
    try:
        for name in FMUS:
            build(name, tmp)
        used = use_folder(tmp)
        tmp.rename(folder)
        with _HELD_LOCK:
            _release(folder)  # a stamp of the folder this replaces (removed by hand), if this process held one
            if used and tmp in _HELD:
                _HELD[folder] = _HELD.pop(tmp)  # the lock moved with the stamp's folder
    except OSError:  # another process finished the same build first
        _release(tmp)
        shutil.rmtree(tmp, ignore_errors=True)
        if not (_complete(folder) and use_folder(folder)):
            raise
    except BaseException:  # interrupted or failed: leave nothing behind
        _release(tmp)
        shutil.rmtree(tmp, ignore_errors=True)
        raise


def _release(folder: Path) -> None:
    """Stop using ``folder`` (close its stamp, dropping the lock), if this process used it."""
    import os

    with _HELD_LOCK:
        fd = _HELD.pop(folder, None)
    if fd is not None:
        os.close(fd)


def ensure_built(cache: Path | None = None, keep: int | None = None, announce=None) -> Path:
    """Directory holding up-to-date FMUs, building them if the sources changed.

    Cache: :func:`cache_root` (``cache``, ``$PIG_TRANSIT_CACHE`` or ``~/.cache/pig-transit``), one folder
    ``fmus-<digest>`` per source digest. A build goes to ``building-<pid>-*`` and is renamed into place when
    complete; interrupted ones are removed by the next call (:func:`clean_stale_builds`). The folder returned
    is marked used by this process until it ends (:func:`use_folder`). After a build the cache is pruned to
    the ``keep`` folders used last (default :func:`cache_keep`), those in use by a running process besides
    (:func:`prune_cache`). ``announce(folder)``, if given, is called before a build (a command says that it
    builds, and where).

    Raises
    ------
    ValueError
        If ``keep`` or ``$PIG_TRANSIT_CACHE_KEEP`` is not an integer >= 1 (checked before any build).
    """
    keep = cache_keep(keep)
    root = cache_root(cache)
    folder = cached_folder(root)
    if root.is_dir():
        clean_stale_builds(root)
    if not (_complete(folder) and use_folder(folder)):
        if announce is not None:
            announce(folder)
        _build_into(root, folder)
        prune_cache(root, folder, keep)
    return folder


def main(argv: list[str] | None = None) -> int:
    """Command line: ``python build_fmu.py [--out DIR]``."""
    ap = argparse.ArgumentParser(description="Build the pig-transit FMUs")
    ap.add_argument("--out", type=Path, default=Path("build"), help="output directory (default build/)")
    args = ap.parse_args(argv)
    for name in FMUS:
        print(f"wrote {build(name, args.out)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
