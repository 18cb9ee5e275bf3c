"""The orifice-law force map (pig_model.orifice) and ``pig-transit map orifice``."""

import math

import pytest

from pig_model.mapio import read_map
from pig_model.orifice import orifice_map
from pig_transit.cli import main

ON_NODE_TOL = 1e-9
"""Relative error bound of the map file at a diameter node: the slip interpolation is exact for the quadratic law."""
BETWEEN_NODES_TOL = 2e-3
"""Relative error bound between diameter nodes (ln F against ln d is not exactly linear through the annulus)."""


def law(w, d, k, rho, bore):
    """``K (rho/2) (A w / A_h)^2`` [Pa], by hand."""
    return k * rho / 2 * (bore**2 / d**2 * w) ** 2


def test_map_file_reproduces_the_orifice_law_over_a_gas_surge(tmp_path):
    path = tmp_path / "gas_pig.csv"
    assert main(["map", "orifice", "--holes", "8", "--hole-diameter", "0.05", "--loss-coefficient", "1.5",
                 "--pipe-diameter", "0.6", "--density", "40", "--out", str(path)]) == 0
    fmap = read_map(path, density=20.0)  # the PIG's local gas density
    assert fmap.w_range == (-60.0, 60.0)
    node = float(fmap.d[2])
    for w in (0.3, 7.0, 33.0):
        assert fmap.evaluate(node, w)[2] == pytest.approx(law(w, node, 1.5, 20.0, 0.6), rel=ON_NODE_TOL)
    d_eq = 0.05 * math.sqrt(8)
    assert fmap.evaluate(d_eq, 25.0)[2] == pytest.approx(law(25.0, d_eq, 1.5, 20.0, 0.6), rel=BETWEEN_NODES_TOL)


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"holes": 0}, "holes = 0: must be an integer >= 1$"),
    ({"holes": 2.5}, "holes = 2.5: must be an integer >= 1$"),
    ({"holes": True}, "holes = True: must be an integer >= 1$"),
    ({"loss_coefficient": -1.0}, r"loss_coefficient = -1.0 1: must be finite and > 0"),
    ({"holes": 200}, r"holes = 200, hole_diameter = 0.05 m: the holes' area .* must be below the bore's"),
])
def test_bad_orifice_input_refused(kwargs, match):
    args = {"holes": 8, "hole_diameter": 0.05, "loss_coefficient": 1.5, "pipe_diameter": 0.6, "density": 40.0}
    with pytest.raises(ValueError, match=match):
        orifice_map(**{**args, **kwargs})


ORIFICE_ARGS = {"--holes": "8", "--hole-diameter": "0.05", "--loss-coefficient": "1.5", "--pipe-diameter": "0.6",
                "--density": "40"}
"""A valid ``pig-transit map orifice`` command line, by option."""


@pytest.mark.parametrize(("option", "text", "message"), [
    # before: argparse's "invalid int value: '2.0'", and range errors naming the field (holes), not the option;
    # then a number shown as parsed (--hole-diameter 0 as 0.0): now as written
    ("--holes", "2.0", "--holes = '2.0': must be an integer >= 1"),
    ("--holes", "0", "--holes = 0: must be an integer >= 1"),
    ("--holes", "many", "--holes = 'many': must be an integer >= 1"),
    ("--hole-diameter", "0", "--hole-diameter = 0 m: must be finite and > 0.0"),
    ("--hole-diameter", "wide", "--hole-diameter = 'wide': must be a number [m]"),
    ("--loss-coefficient", "0", "--loss-coefficient = 0 1: must be finite and > 0.0"),
    ("--pipe-diameter", "nan", "--pipe-diameter = nan m: must be finite and > 0.0"),
    ("--density", "-40", "--density = -40 kg/m3: must be finite and > 0.0"),
    ("--max-slip", "1", "--max-slip = 1 m/s: must be finite and > 1.0"),
])
def test_cli_refuses_bad_input_naming_the_option(option, text, message, tmp_path, capsys):
    out = tmp_path / "m.csv"
    argv = [x for k, v in ({**ORIFICE_ARGS, option: text}).items() for x in (k, v)]
    with pytest.raises(SystemExit) as exc:
        main(["map", "orifice", *argv, "--out", str(out)])
    assert exc.value.code == 2
    assert capsys.readouterr().err.endswith(f"pig-transit map orifice: error: argument {option}: {message}\n")
    assert not out.exists()
