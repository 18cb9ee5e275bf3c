"""The one parameter set: every default cited, and every consumer reading it."""

import re
from pathlib import Path

import pytest

from pig_model import parameters as par

ROOT = Path(__file__).resolve().parent.parent
REFERENCES = (ROOT / "docs" / "references.md").read_text(encoding="utf-8")
VALUES = [n for n in par.__all__ if n not in ("SOURCES", "STUDY")]


@pytest.mark.parametrize("name", VALUES)
def test_every_default_has_a_unit_and_a_source(name):
    unit, source = par.SOURCES[name]
    assert unit
    cited = re.search(r"doi 10\.\d{4,}/\S+", source) or "[" in source or source.startswith("BYPASS_DIAMETER")
    assert cited or source.startswith("our assumption:"), source


def test_sources_name_only_defaults_and_only_documented_dois():
    assert set(par.SOURCES) == set(VALUES)
    for _, source in par.SOURCES.values():
        for doi in re.findall(r"doi (10\.\d{4,}/[^\s,]+)", source):
            assert doi in REFERENCES
        for tag in re.findall(r"\[(\w+)\]", source):
            assert f"**[{tag}]**" in REFERENCES


def test_dataclasses_fmus_and_scenarios_start_from_the_parameter_set(tmp_path):
    from pig_model.control import PIController
    from pig_model.dynamics import PigParameters
    from pig_model.geometry import REFERENCE_GEOMETRY
    from pig_transit.config import load_scenario

    pig = PigParameters()
    assert (pig.mass, pig.friction_coefficient, pig.static_friction_coefficient, pig.seal_contact_force,
            pig.pipe_length) == (par.PIG_MASS, par.FRICTION_COEFFICIENT, par.STATIC_FRICTION_COEFFICIENT,
                                 par.SEAL_CONTACT_FORCE, par.PIPE_LENGTH)
    assert REFERENCE_GEOMETRY.pipe_diameter == par.PIPE_DIAMETER
    assert PIController(2.0).output == par.VALVE_D_INITIAL
    toml = tmp_path / "s.toml"
    toml.write_text('[pipeline]\nprofile = "study_line"\nfluid = "water"\n'
                    '[pipeline.flow_schedule]\nquantity = "velocity"\npoints = [[0.0, 2.8]]\n'
                    '[pig]\n[pig.controller]\nset_point = 2.0\n[run]\nstop_time = 10.0\n')
    sc = load_scenario(toml)
    assert sc.pig.controller.d_initial == par.VALVE_D_INITIAL  # not the midpoint of the limits
    assert (sc.pig.mass, sc.pipeline.roughness, sc.run.speed_window) == (par.PIG_MASS, par.WALL_ROUGHNESS,
                                                                         par.SPEED_WINDOW)


def test_no_default_literal_outside_the_parameter_set():
    """The bare literals of the defaults appear as code only in parameters.py (comments and docs aside)."""
    literals = re.compile(r"(?<![\w.])(1500\.0|4\.8e4|48000\.0|0\.9868|4\.5e-5|998\.2|850\.0)(?![\w.])")
    bad = []
    for folder in ("pig_model", "fmu_src", "scenarios"):
        for path in sorted((ROOT / folder).glob("*.py")):
            if path.name == "parameters.py":
                continue
            text = path.read_text(encoding="utf-8")
            code = re.sub(r'"""[\s\S]*?"""|#[^\n]*', "", text)
            bad += [f"{path.name}: {m}" for m in literals.findall(code)]
    assert bad == []
