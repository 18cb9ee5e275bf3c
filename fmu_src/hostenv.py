"""Environment a non-Python FMI host needs to run the pythonfmu-based FMUs.

A pythonfmu FMU embeds CPython through ``libpythonfmu-export.so``, which is
not linked against libpython. A host written in C/C++ (OSP ``ecos``,
OpenModelica's OMSimulator, Dymola on Linux, ...) therefore needs

* ``LD_PRELOAD`` naming the shared libpython of the interpreter that has
  the FMU's dependencies (numpy);
* ``PYTHONHOME`` set to that interpreter's base prefix, so the embedded
  interpreter finds its standard library (without it, a pyenv or other
  non-system Python segfaults in the host);
* ``PYTHONPATH`` reaching the site-packages that hold numpy.

``pig-transit fmu-env`` prints these lines for the current install.
"""

from __future__ import annotations

import os
import site
import sys
import sysconfig
from pathlib import Path

__all__ = ["fmu_host_environment", "format_environment"]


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
                return p
    raise FileNotFoundError(
        f"no shared libpython found for {sys.executable} (looked for {', '.join(n for n in names if n)} "
        f"in {libdir}); use a Python built with --enable-shared"
    )


def fmu_host_environment() -> dict[str, str]:
    """``LD_PRELOAD``, ``PYTHONHOME`` and ``PYTHONPATH`` for a non-Python host.

    Raises
    ------
    FileNotFoundError
        If this Python has no shared libpython (a static build cannot host
        the FMUs in a C/C++ program).
    """
    import numpy

    paths = [str(Path(numpy.__file__).resolve().parent.parent)]
    for p in site.getsitepackages():
        if p not in paths and Path(p).is_dir():
            paths.append(p)
    return {
        "LD_PRELOAD": str(_libpython()),
        "PYTHONHOME": sys.base_prefix,
        "PYTHONPATH": os.pathsep.join(paths),
    }


def format_environment(env: dict[str, str]) -> str:
    """Shell ``export`` lines for ``env``."""
    return "".join(f"export {k}={v}\n" for k, v in env.items())
