"""The layers run one way: physics <- FMU wiring <- co-simulation and scenarios <- CLI and reports.

Each package may import only the layers beneath it (and third-party code its
layer is allowed); the FMUs carry only the physics and the FMU helpers.
"""

import ast
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent

FORBIDDEN = {
    # folder: top-level import names it must never use
    "pig_model": {"fmpy", "pythonfmu", "matplotlib", "dask", "pig_transit", "pig_transit_fmu", "scenarios", "fmu_src"},
    "fmu_src": {"pig_transit", "matplotlib", "dask", "scenarios", "fmu_src"},
    "scenarios": {"scenarios", "fmu_src"},
}


def imported_names(path: Path) -> list[tuple[int, str]]:
    """``(line, top-level module)`` for every absolute import in ``path``."""
    out = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            out += [(node.lineno, a.name.split(".")[0]) for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            out.append((node.lineno, node.module.split(".")[0]))
    return out


@pytest.mark.parametrize("folder", sorted(FORBIDDEN))
def test_no_import_runs_the_wrong_way(folder):
    bad = [f"{p.relative_to(ROOT)}:{line} imports {name}"
           for p in sorted((ROOT / folder).rglob("*.py"))
           for line, name in imported_names(p) if name in FORBIDDEN[folder]]
    assert bad == []


def test_the_layer_check_sees_a_wrong_import(tmp_path):
    bad = tmp_path / "bad.py"
    bad.write_text("import os\nfrom pig_transit.master import run_scenario\n")
    assert (2, "pig_transit") in imported_names(bad)


@pytest.mark.parametrize("fmu", ["pig_fmu", "line_fmu"])
def test_only_physics_and_fmu_helpers_travel_in_an_fmu(fmu, request):
    path = request.getfixturevalue(fmu)
    with zipfile.ZipFile(path) as z:
        resources = {n.split("/")[1] for n in z.namelist() if n.startswith("resources/") and n.count("/") > 1}
        modules = {n for n in z.namelist() if n.startswith("resources/pig_model/") and n.endswith(".py")}
        helpers = {n for n in z.namelist() if n.startswith("resources/pig_transit_fmu/")}
    assert resources == {"pig_model", "pig_transit_fmu", "pythonfmu"}
    assert not {"resources/pig_model/calibrate.py", "resources/pig_model/steady.py"} & modules
    assert helpers == {"resources/pig_transit_fmu/__init__.py", "resources/pig_transit_fmu/fmu_support.py"}
