"""The Python runtime the pythonfmu-based FMUs embed, for the FMU loader and for relocation.

A pythonfmu FMU embeds CPython through pythonfmu's library, which is not
linked against libpython. Each FMU therefore carries the loader of
``fmu_src/loader/pig_fmu_loader.c`` in front of that library and a
``resources/python.cfg`` (:func:`python_config`) naming

* ``libpython``: the realpath of this interpreter's shared libpython;
* ``home``: its base prefix, holding the standard library;
* ``path``: the site-packages holding numpy, pythonfmu and fluids of this
  install (``os.pathsep``-separated);
* ``version``: ``major.minor``.

A host needs no environment. For an install moved elsewhere, the loader
reads ``PIG_TRANSIT_LIBPYTHON``, ``PIG_TRANSIT_PYTHONHOME`` and
``PIG_TRANSIT_PYTHONPATH`` instead of the recorded values;
``pig-transit fmu-env`` prints them for the current install.
"""

from __future__ import annotations

import os
import site
import sys
import sysconfig
from pathlib import Path

__all__ = ["python_runtime", "python_config", "fmu_host_environment", "format_environment", "OVERRIDES"]

OVERRIDES = {"libpython": "PIG_TRANSIT_LIBPYTHON", "home": "PIG_TRANSIT_PYTHONHOME",
             "path": "PIG_TRANSIT_PYTHONPATH"}
"""python.cfg key: the environment variable the FMU loader reads in its place."""


def _libpython() -> Path:
    libdir = sysconfig.get_config_var("LIBDIR") or ""
    names = [sysconfig.get_config_var("LDLIBRARY") or "",
             sysconfig.get_config_var("INSTSONAME") or "",
             f"libpython{sysconfig.get_python_version()}.so"]
    for name in names:
        if name.endswith(".a") or not name:
            continue
        for folder in (libdir, os.path.join(sys.base_prefix, "lib"), "/usr/lib/x86_64-linux-gnu"):
            p = Path(folder) / name
            if p.is_file():
                return p.resolve()
    raise FileNotFoundError(
        f"no shared libpython found for {sys.executable} (looked for {', '.join(n for n in names if n)} "
        f"in {libdir}); use a Python built with --enable-shared"
    )


def python_runtime() -> dict[str, str]:
    """``libpython``, ``home``, ``path`` and ``version`` of this interpreter (see the module docstring).

    Raises
    ------
    FileNotFoundError
        If this Python has no shared libpython (a static build cannot host
        the FMUs in a C/C++ program).
    """
    import fluids
    import numpy
    import pythonfmu

    paths = []
    for p in [Path(m.__file__).resolve().parent.parent for m in (numpy, pythonfmu, fluids)] + \
            [Path(p) for p in site.getsitepackages()]:
        if p.is_dir() and str(p) not in paths:
            paths.append(str(p))
    return {"libpython": str(_libpython()), "home": sys.base_prefix, "path": os.pathsep.join(paths),
            "version": sysconfig.get_python_version()}


def python_config() -> str:
    """The text of an FMU's ``resources/python.cfg``: ``key = value`` lines of :func:`python_runtime`."""
    lines = ["# Python runtime of this FMU, read by its loader (binaries/linux64); environment overrides: "
             + ", ".join(f"{k} <- {v}" for k, v in OVERRIDES.items())]
    lines += [f"{k} = {v}" for k, v in python_runtime().items()]
    return "\n".join(lines) + "\n"


def fmu_host_environment() -> dict[str, str]:
    """The loader's override variables for the current install, for a relocated FMU."""
    rt = python_runtime()
    return {var: rt[key] for key, var in OVERRIDES.items()}


def format_environment(env: dict[str, str]) -> str:
    """Shell ``export`` lines for ``env``."""
    return "".join(f"export {k}={v}\n" for k, v in env.items())
