"""The scenario loader refuses every value an FMU would refuse, naming the file and the TOML key.

Before, ``[pig] mass = 0.5`` loaded and PigTransit refused it at ``fmi2ExitInitializationMode`` (``pig_mass = 0.5
kg: must be finite and >= 1.0 and <= 100000.0; every step will be discarded``), naming neither the file nor the
key; so did a seal contact force of 1e9 N, a negative receiver pressure and a launch beyond the line's end. Now
the loader reads the FMUs' bounds (``pig_model.limits``, each FMU's ``BOUNDS``) and refuses such a value first.

The walk below goes through every variable of every FMU's ``BOUNDS``: each is either fed by a scenario key (and a
value just outside each of its bounds is refused through that key, with the exact message, the FMU's bound in
it) or named as fed by no key, with the reason; a new bound fails the walk until it is one or the other.
"""

import math
import shutil

import pytest
from scenario_edits import edited

from pig_transit.cli import main
from pig_transit.config import ScenarioError, read_scenario_data, scenario_from_data
from pig_transit_fmu.CompressibleLine import CompressibleLine
from pig_transit_fmu.PigTransit import PigTransit
from pig_transit_fmu.PipelineFlow import PipelineFlow
from pig_transit_fmu.SpeedController import SpeedController

FMUS = {"PigTransit": PigTransit, "PipelineFlow": PipelineFlow, "CompressibleLine": CompressibleLine,
        "SpeedController": SpeedController}

PUMP = {"pipeline.flow_schedule": None, "pipeline.pump": {"head": 1000.0, "coefficient": 74.0}}
"""Edits of liquid_surge that drive its compressible line by a pump."""
POSITIVE = {"low": "> 0.0"}
"""The loader's own low bound where the FMU's 0 means "not given" or the physics needs more than 0."""

FED = {
    # (FMU, variable): (bundled scenario, key, unit, edits of the scenario, the loader's own tighter bounds)
    ("PigTransit", "bypass_diameter"): ("paper_water", "pig.bypass_diameter", "m", {},
                                        {"high": "< the bore 0.9868 m of pig.map 'water'"}),
    ("PigTransit", "fluid_density"): ("liquid_surge", "pipeline.density", "kg/m3", {}, POSITIVE),
    ("PigTransit", "pig_mass"): ("paper_water", "pig.mass", "kg", {}, {}),
    ("PigTransit", "friction_coefficient"): ("paper_water", "pig.friction_coefficient", "", {}, {}),
    ("PigTransit", "static_friction_coefficient"): ("paper_water", "pig.static_friction_coefficient", "",
                                                    {"pig.friction_coefficient": 1.0e-3}, {}),
    ("PigTransit", "seal_contact_force"): ("paper_water", "pig.seal_contact_force", "N", {}, {}),
    ("PigTransit", "initial_position"): ("paper_water", "pig.initial_position", "m", {},
                                         {"high": "< the line's length 1000.0 m (pipeline.profile)"}),
    ("PigTransit", "initial_speed"): ("paper_water", "pig.initial_speed", "m/s", {}, {"low": ">= 0.0"}),
    ("PipelineFlow", "pig_position"): ("paper_water", "pig.initial_position", "m", {},
                                       {"high": "< the line's length 1000.0 m (pipeline.profile)"}),
    ("PipelineFlow", "fluid_density"): ("paper_water", "pipeline.density", "kg/m3", {}, {}),
    ("PipelineFlow", "fluid_viscosity"): ("paper_water", "pipeline.viscosity", "Pa s", {}, {}),
    ("PipelineFlow", "wall_roughness"): ("paper_water", "pipeline.roughness", "m", {}, {}),
    ("PipelineFlow", "receiver_pressure"): ("paper_water", "pipeline.receiver_pressure", "Pa", {}, {}),
    ("PipelineFlow", "pump_head"): ("crude_trunkline", "pipeline.pump.head", "m", {}, {}),
    ("PipelineFlow", "pump_coefficient"): ("crude_trunkline", "pipeline.pump.coefficient", "s2/m5", {}, {}),
    ("PipelineFlow", "suction_pressure"): ("crude_trunkline", "pipeline.pump.suction_pressure", "Pa", {}, {}),
    ("CompressibleLine", "pig_position"): ("liquid_surge", "pig.initial_position", "m", {},
                                           {"high": "< the line's length 20000.0 m (pipeline.profile)"}),
    ("CompressibleLine", "cells"): ("liquid_surge", "pipeline.compressible.cells", "", {}, {}),
    ("CompressibleLine", "wall_roughness"): ("liquid_surge", "pipeline.roughness", "m", {}, {}),
    ("CompressibleLine", "gas_temperature"): ("gas_surge", "pipeline.compressible.gas_temperature", "K", {}, {}),
    ("CompressibleLine", "fluid_viscosity"): ("liquid_surge", "pipeline.viscosity", "Pa s", {}, POSITIVE),
    ("CompressibleLine", "liquid_density"): ("liquid_surge", "pipeline.density", "kg/m3", {}, POSITIVE),
    ("CompressibleLine", "wave_speed"): ("liquid_surge", "pipeline.compressible.wave_speed", "m/s", {}, POSITIVE),
    ("CompressibleLine", "bulk_modulus"): ("liquid_surge", "pipeline.compressible.bulk_modulus", "Pa", {},
                                           POSITIVE),
    ("CompressibleLine", "youngs_modulus"): ("liquid_surge", "pipeline.compressible.youngs_modulus", "Pa", {},
                                             POSITIVE),
    ("CompressibleLine", "wall_thickness"): ("liquid_surge", "pipeline.compressible.wall_thickness", "m", {},
                                             POSITIVE),
    ("CompressibleLine", "outlet_set_pressure"): ("liquid_surge", "pipeline.receiver_pressure", "Pa", {}, {}),
    ("CompressibleLine", "initial_pressure"): ("liquid_surge", "pipeline.compressible.initial_pressure", "Pa", {},
                                               POSITIVE),
    ("CompressibleLine", "valve_area"): ("liquid_surge", "pipeline.compressible.valve_area", "m2", {}, {}),
    ("CompressibleLine", "pump_head"): ("liquid_surge", "pipeline.pump.head", "m", PUMP, POSITIVE),
    ("CompressibleLine", "pump_coefficient"): ("liquid_surge", "pipeline.pump.coefficient", "s2/m5", PUMP, {}),
    ("CompressibleLine", "suction_pressure"): ("liquid_surge", "pipeline.pump.suction_pressure", "Pa", PUMP, {}),
    ("SpeedController", "target_speed"): ("speed_control", "pig.controller.set_point", "m/s", {}, POSITIVE),
    ("SpeedController", "kp"): ("speed_control", "pig.controller.kp", "m per m/s", {}, {}),
    ("SpeedController", "ki"): ("speed_control", "pig.controller.ki", "m per m", {}, {}),
    ("SpeedController", "d_min"): ("speed_control", "pig.controller.d_min", "m", {}, {}),
    ("SpeedController", "d_max"): ("speed_control", "pig.controller.d_max", "m", {},
                                   {"low": "> 0.05", "high": "< the bore 0.9868 m of pig.map 'crude_oil'"}),
    ("SpeedController", "d_initial"): ("speed_control", "pig.controller.d_initial", "m", {},
                                       {"low": ">= 0.05", "high": "<= 0.5"}),
}
SCHEDULED = {
    # (FMU, variable): (bundled scenario, [pipeline.flow_schedule] quantity) whose points the variable bounds
    ("CompressibleLine", "inlet_set_flow"): ("liquid_surge", "flow_rate"),
    ("CompressibleLine", "inlet_set_mass_flow"): ("gas_surge", "mass_flow"),
    ("CompressibleLine", "inlet_set_pressure"): ("gas_surge", "pressure"),
}
NOT_FED = {
    # (FMU, variable): why no scenario key sets it
    ("PigTransit", "fluid_velocity"): "the line's output at the PIG",
    ("PigTransit", "inclination"): "the line's output at the PIG",
    ("PigTransit", "pipe_inner_diameter"): "the line's output at the PIG (on a compressible line the profile's "
                                           "bores: tests/test_config_profile_bounds.py)",
    ("PigTransit", "pipe_length"): "the profile's length (test_a_profile_shorter_than_a_pig_is_refused)",
    ("PigTransit", "friction_force"): "an output", ("PigTransit", "arrival_time"): "an output",
    ("PipelineFlow", "pig_pressure_drop"): "the PIG's output",
    ("PipelineFlow", "inclination_at_pig"): "an output", ("PipelineFlow", "line_length"): "an output",
    ("CompressibleLine", "pig_pressure_drop"): "the PIG's output",
    ("CompressibleLine", "pig_speed"): "the PIG's output",
    ("CompressibleLine", "gas_constant"): "the gas presets' (fluid 'ideal_gas' only, which no scenario names)",
    **{("CompressibleLine", name): "an output" for name in ("inclination_at_pig", "line_length",
                                                              "inner_diameter_at_pig", "fluid_density_at_pig",
                                                              "line_mass")},
    ("SpeedController", "speed"): "the PIG's output",
    ("SpeedController", "bypass_diameter"): "an output",
}


def _refusal(name: str, edits: dict) -> str:
    path, data = edited(name, edits)
    with pytest.raises(ScenarioError) as info:
        scenario_from_data(path, data)
    return str(info.value)


def test_every_bound_of_every_fmu_is_fed_by_a_key_or_named_as_fed_by_none():
    every = {(fmu, name) for fmu, cls in FMUS.items() for name in cls.BOUNDS}
    listed = set(FED) | set(SCHEDULED) | set(NOT_FED)
    assert sorted(every - listed) == [] and sorted(listed - every) == []
    assert not (set(FED) & set(NOT_FED)) and not (set(SCHEDULED) & set(NOT_FED))


def _just_outside(bound, side: str, integer: bool):
    if integer:
        return int(bound) - 1 if side == "low" else int(bound) + 1
    return math.nextafter(bound, -math.inf if side == "low" else math.inf)


def _walk():
    for (fmu, name), entry in FED.items():
        for k, side in enumerate(("low", "high")):
            if FMUS[fmu].BOUNDS[name][k] is not None:
                yield pytest.param(fmu, name, side, *entry, id=f"{fmu}.{name}-{side}")


@pytest.mark.parametrize(("fmu", "name", "side", "scenario", "key", "unit", "edits", "own"), list(_walk()))
def test_a_value_just_outside_an_fmu_bound_is_refused_by_its_key(fmu, name, side, scenario, key, unit, edits, own):
    """The message names the file and the key, the value and the range: the FMU's bound, or the loader's own
    where it is tighter (``own``)."""
    low, high = FMUS[fmu].BOUNDS[name]
    integer = key.endswith(".cells")
    value = _just_outside((low, high)[side == "high"], side, integer)
    rule = " and ".join(text for text in (own.get("low", f">= {int(low) if integer else low}"),
                                          own.get("high", f"<= {int(high) if integer else high}" if high is not None
                                                  else "")) if text)
    path = edited(scenario, {})[0]
    shown = f"{value!r} {unit}" if unit else repr(value)
    kind = "an integer" if integer else "finite and"
    assert _refusal(scenario, {**edits, key: value}) == f"{path}: {key} = {shown}: must be {kind} {rule}"


def _scheduled():
    for (fmu, name), (scenario, quantity) in SCHEDULED.items():
        for side in ("low", "high"):
            yield pytest.param(fmu, name, side, scenario, quantity, id=f"{fmu}.{name}-{side}")


@pytest.mark.parametrize(("fmu", "name", "side", "scenario", "quantity"), list(_scheduled()))
def test_a_schedule_point_just_outside_an_fmu_bound_is_refused(fmu, name, side, scenario, quantity):
    low, high = FMUS[fmu].BOUNDS[name]
    value = _just_outside((low, high)[side == "high"], side, False)
    edits = {"pipeline.flow_schedule.quantity": quantity, "pipeline.flow_schedule.points": [[0.0, value]]}
    path = edited(scenario, {})[0]
    assert _refusal(scenario, edits) == (f"{path}: pipeline.flow_schedule.points: value {value!r} outside "
                                         f"[{low:g}, {high:g}]")


def test_a_rigid_line_takes_its_flow_rates_within_the_pipeline_flow_schedule_limit():
    """PipelineFlow's schedule (``pig_model.pipeline``, ``limits.MAX_FLOW_RATE``) refuses what the loader refuses:
    a flow rate just above the limit."""
    from pig_model.limits import MAX_FLOW_RATE

    above = MAX_FLOW_RATE * (1.0 + 5e-3)
    edits = {"pipeline.flow_schedule.quantity": "flow_rate", "pipeline.flow_schedule.points": [[0.0, above]]}
    path = edited("paper_water", {})[0]
    assert _refusal("paper_water", edits) == (f"{path}: pipeline.flow_schedule.points: value {above!r} outside "
                                              f"[{-MAX_FLOW_RATE:g}, {MAX_FLOW_RATE:g}]")


def test_a_velocity_schedule_is_held_to_the_flow_rate_limit_in_the_inlet_bore():
    """2.8 m/s in paper_water's 0.9868 m bore is 2.14 m3/s; the limit 100 m3/s is 130.753 m/s there."""
    path = edited("paper_water", {})[0]
    top = 100.0 / (math.pi / 4 * 0.9868 ** 2)
    assert scenario_from_data(*edited("paper_water", {"pipeline.flow_schedule.points": [[0.0, top * 0.999]]}))
    assert _refusal("paper_water", {"pipeline.flow_schedule.points": [[0.0, 2.8], [10.0, top * 1.001]]}) == (
        f"{path}: pipeline.flow_schedule.points: value {top * 1.001!r} outside [-130.753, 130.753] m/s: a flow rate "
        "within +-100 m3/s in the inlet bore 0.9868 m (pipeline.profile)")


@pytest.mark.parametrize(("edits", "message"), [
    ({"pig.mass": 0.5}, "pig.mass = 0.5 kg: must be finite and >= 1.0 and <= 100000.0"),
    ({"pig.mass": 200000.0}, "pig.mass = 200000.0 kg: must be finite and >= 1.0 and <= 100000.0"),
    ({"pig.seal_contact_force": 1e9}, "pig.seal_contact_force = 1000000000.0 N: must be finite and >= 0.0 and "
                                      "<= 10000000.0"),
    ({"pipeline.receiver_pressure": -1e5}, "pipeline.receiver_pressure = -100000.0 Pa: must be finite and >= 0.0 "
                                           "and <= 100000000.0"),
    ({"pig.initial_position": 2000.0}, "pig.initial_position = 2000.0 m: must be finite and >= 0.0 and < the "
                                       "line's length 1000.0 m (pipeline.profile)"),
    ({"pig.initial_position": 1000.0}, "pig.initial_position = 1000.0 m: must be finite and >= 0.0 and < the "
                                       "line's length 1000.0 m (pipeline.profile)"),
    ({"pipeline.roughness": 0.05}, "pipeline.roughness = 0.05 m: must be finite and >= 0.0 and <= 0.01"),
    ({"pig.bypass_diameter": 5e-4}, "pig.bypass_diameter = 0.0005 m: must be finite and >= 0.001 and < the bore "
                                    "0.9868 m of pig.map 'water'"),
])
def test_the_reviewed_examples_are_refused_naming_file_and_key(edits, message):
    """The newcomer review's examples (paper_water: a 1 km line), each refused by an FMU before."""
    path = edited("paper_water", {})[0]
    assert _refusal("paper_water", edits) == f"{path}: {message}"


def test_a_gas_line_needs_a_receiver_pressure_above_zero():
    """A gas's density is the receiver pressure's (ideal gas): 0 Pa would make the PIG's density 0, which
    PigTransit takes as "the map's reference density"."""
    path = edited("gas_surge", {})[0]
    assert _refusal("gas_surge", {"pipeline.receiver_pressure": 0.0}) == (
        f"{path}: pipeline.receiver_pressure = 0.0 Pa: must be finite and > 0.0 and <= 100000000.0")
    liquid = scenario_from_data(*edited("liquid_surge", {"pipeline.receiver_pressure": 0.0,
                                                          "pipeline.compressible.initial_pressure": 1.0e5}))
    assert liquid.pipeline.receiver_pressure == 0.0


def test_values_at_the_fmus_bounds_load():
    """The loader is no stricter than the FMUs where it has no rule of its own: the bounds themselves load."""
    at = {"pig.mass": 1.0e5, "pig.friction_coefficient": 1.0e-3, "pig.static_friction_coefficient": 2.0,
          "pig.seal_contact_force": 1.0e7, "pig.initial_speed": 200.0, "pipeline.density": 1.0,
          "pipeline.viscosity": 1.0e-6, "pipeline.roughness": 0.01, "pipeline.receiver_pressure": 1.0e8,
          "pig.bypass_diameter": 1.0e-3}
    sc = scenario_from_data(*edited("paper_water", at))
    assert (sc.pig.mass, sc.pig.seal_contact_force, sc.pipeline.receiver_pressure) == (1.0e5, 1.0e7, 1.0e8)
    line = {"pipeline.pump.head": 1.0e-3, "pipeline.pump.coefficient": 1.0e12, "pipeline.pump.suction_pressure": 1e8}
    assert scenario_from_data(*edited("crude_trunkline", line)).pipeline.pump["head"] == 1.0e-3


def test_a_profile_shorter_than_a_pig_is_refused(tmp_path):
    """PigTransit's ``pipe_length`` (the line's length) is at least 1 m."""
    src, data = read_scenario_data("paper_water")
    (tmp_path / "short.csv").write_text("distance [m],elevation [m]\n0,0\n0.5,0\n", encoding="utf-8")
    path = tmp_path / "short.toml"
    shutil.copy(src, path)
    data["pipeline"]["profile"] = "short.csv"
    with pytest.raises(ScenarioError) as info:
        scenario_from_data(path, data)
    assert str(info.value) == (f"{path}: pipeline.profile {str(tmp_path / 'short.csv')!r}: length = 0.5 m: must be "
                               "finite and >= 1.0 and <= 10000000.0")


def test_an_unreadable_profile_is_refused_naming_the_key(tmp_path):
    data = read_scenario_data("paper_water")[1]
    (tmp_path / "one.csv").write_text("distance [m],elevation [m]\n0,0\n", encoding="utf-8")
    data["pipeline"]["profile"] = "one.csv"
    with pytest.raises(ScenarioError) as info:
        scenario_from_data(tmp_path / "one.toml", data)
    assert str(info.value) == (f"{tmp_path / 'one.toml'}: pipeline.profile: profile {str(tmp_path / 'one.csv')!r}: "
                               "needs at least 2 rows, got 1")


def test_run_refuses_before_building_any_fmu(tmp_path, capsys, monkeypatch):
    """``pig-transit run FILE --no-plots``: exit 2 with the loader's message; no FMU is built (it was the
    FMU's ``fmi2ExitInitializationMode refused: pig_mass = 0.5 kg: ...``)."""
    from pig_transit_fmu import build

    def no_build(*args, **kwargs):
        raise AssertionError("an FMU was built")

    monkeypatch.setattr(build, "ensure_built", no_build)
    monkeypatch.setattr(build, "build", no_build)
    src = edited("paper_water", {})[0]
    path = tmp_path / "light.toml"
    path.write_text(src.read_text(encoding="utf-8").replace("bypass_diameter = 0.3", "bypass_diameter = 0.3\n"
                                                                                        "mass = 0.5"), encoding="utf-8")
    assert main(["run", str(path), "--no-plots", "--out", str(tmp_path / "out")]) == 2
    assert capsys.readouterr().err == (f"pig-transit run: error: {path}: pig.mass = 0.5 kg: must be finite and >= 1.0 "
                                       "and <= 100000.0\n")
