"""The one cited parameter set: every default of the model, with its source.

The dataclass defaults (:class:`pig_model.dynamics.PigParameters`,
:class:`pig_model.geometry.PigGeometry`, the media), the FMU start values and
the scenario defaults all read these names; nothing else holds a default
literal. :data:`SOURCES` gives, per name, the unit and the source: a DOI with
the section of ``docs/references.md`` that holds the fact, or "our
assumption" with the reason. ``STUDY`` is doi 10.1177/0020294020947123
(docs/references.md, "The study"). The bounds the FMUs and the scenario
loader refuse values beyond, each our assumption with its reason, are in
:mod:`pig_model.limits`.
"""

from __future__ import annotations

__all__ = [
    "PIPE_DIAMETER", "SEALING_DISK_DIAMETER", "SEPARATION_DISK_DIAMETER", "BYPASS_LENGTH",
    "FRICTION_COEFFICIENT", "STATIC_FRICTION_COEFFICIENT", "SEAL_CONTACT_FORCE", "PIG_MASS",
    "PIPE_LENGTH", "BYPASS_DIAMETER", "FLOW_VELOCITY", "WATER_DENSITY", "WATER_VISCOSITY",
    "CRUDE_DENSITY", "CRUDE_VISCOSITY", "RECEIVER_PRESSURE", "WALL_ROUGHNESS", "GRAVITY",
    "CONTROLLER_KP", "CONTROLLER_KI", "VALVE_D_MIN", "VALVE_D_MAX", "VALVE_D_INITIAL",
    "SPEED_WINDOW", "PUMP_HEAD", "PUMP_COEFFICIENT", "SUCTION_PRESSURE", "SOURCES", "STUDY",
    "GAS_TEMPERATURE", "NITROGEN_MOLAR_MASS", "NITROGEN_VISCOSITY", "METHANE_MOLAR_MASS", "METHANE_VISCOSITY",
    "NATURAL_GAS_MOLAR_MASS", "NATURAL_GAS_VISCOSITY",
]

STUDY = "doi 10.1177/0020294020947123"
"""The bypass-PIG study all the force data come from (docs/references.md)."""

# -- geometry: the study's 40-inch-class line and PIG -------------------------------------
PIPE_DIAMETER = 0.9868
SEALING_DISK_DIAMETER = 1.025
SEPARATION_DISK_DIAMETER = 0.7
BYPASS_LENGTH = 2.0

# -- seal friction ------------------------------------------------------------------------
FRICTION_COEFFICIENT = 0.5
SEAL_CONTACT_FORCE = 4.8e4
STATIC_FRICTION_COEFFICIENT = 0.6

# -- the PIG and its run ------------------------------------------------------------------
PIG_MASS = 1500.0
PIPE_LENGTH = 1.0e5
BYPASS_DIAMETER = 0.3

# -- media and flow -----------------------------------------------------------------------
FLOW_VELOCITY = 2.8
WATER_DENSITY = 998.2
WATER_VISCOSITY = 1.002e-3
CRUDE_DENSITY = 850.0
CRUDE_VISCOSITY = 0.02
RECEIVER_PRESSURE = 1.0e6
WALL_ROUGHNESS = 4.5e-5
GRAVITY = 9.80665

# -- the speed controller and the tool's speed window -------------------------------------
CONTROLLER_KP = 0.02
CONTROLLER_KI = 0.1
VALVE_D_MIN = 0.05
VALVE_D_MAX = 0.5
VALVE_D_INITIAL = BYPASS_DIAMETER
SPEED_WINDOW = (0.3, 5.0)

# -- the pump of the PipelineFlow FMU -----------------------------------------------------
PUMP_HEAD = 1000.0
PUMP_COEFFICIENT = 74.0
SUCTION_PRESSURE = 3.0e5

# -- the gases of the compressible line ------------------------------------------------
GAS_TEMPERATURE = 288.15
NITROGEN_MOLAR_MASS = 28.0134e-3
NITROGEN_VISCOSITY = 1.76e-5
METHANE_MOLAR_MASS = 16.0425e-3
METHANE_VISCOSITY = 1.10e-5
NATURAL_GAS_MOLAR_MASS = 17.4e-3
NATURAL_GAS_VISCOSITY = 1.10e-5

SOURCES: dict[str, tuple[str, str]] = {
    "PIPE_DIAMETER": ("m", f'{STUDY}, "Geometry": pipe inner diameter'),
    "SEALING_DISK_DIAMETER": ("m", f'{STUDY}, "Geometry": sealing-disk diameter'),
    "SEPARATION_DISK_DIAMETER": ("m", f'{STUDY}, "Geometry": separation-disk diameter'),
    "BYPASS_LENGTH": ("m", f'{STUDY}, "Geometry": bypass-hole length'),
    "FRICTION_COEFFICIENT": ("1", f'{STUDY}, "Friction": seal/wall Coulomb coefficient mu'),
    "SEAL_CONTACT_FORCE": ("N", f'{STUDY}, "Friction": N2 of the two oversized disks, 2 x 2.4e4 N'),
    "STATIC_FRICTION_COEFFICIENT": (
        "1", "our assumption: break-out 20 % above the kinetic mu; the study gives only the kinetic "
             "value; set it from break-out pressure tests"),
    "PIG_MASS": ("kg", "our assumption: a 40-inch-class bypass tool; the study's steady analysis "
                       "needs no mass"),
    "PIPE_LENGTH": ("m", "our assumption: the 100 km of the bundled crude_trunkline profile"),
    "BYPASS_DIAMETER": ("m", f'{STUDY}, "Driving force": d = 0.3 m, the diameter with published '
                             "values at two speeds"),
    "FLOW_VELOCITY": ("m/s", f'{STUDY}, "Flow conditions": mean fluid velocity'),
    "WATER_DENSITY": ("kg/m3", f'{STUDY}, "Flow conditions": water at 20 C'),
    "WATER_VISCOSITY": ("Pa s", f'{STUDY}, "Flow conditions": water at 20 C'),
    "CRUDE_DENSITY": ("kg/m3", f'{STUDY}, "Flow conditions": the documented, adjustable crude value'),
    "CRUDE_VISCOSITY": ("Pa s", f'{STUDY}, "Flow conditions": the documented, adjustable crude value'),
    "RECEIVER_PRESSURE": ("Pa", f'{STUDY}, "Flow conditions": outlet pressure'),
    "WALL_ROUGHNESS": ("m", "Moody 1944 (docs/references.md, [moody]): commercial steel, 0.00015 ft"),
    "GRAVITY": ("m/s2", "standard gravity, 3rd CGPM 1901 (docs/references.md, [cgpm])"),
    "CONTROLLER_KP": ("m per m/s", "our assumption: tuned on the speed_control scenario"),
    "CONTROLLER_KI": ("m per m", "our assumption: tuned on the speed_control scenario"),
    "VALVE_D_MIN": ("m", f'{STUDY}, "Geometry": the smallest bypass diameter studied'),
    "VALVE_D_MAX": ("m", f'{STUDY}, "Geometry": the largest bypass diameter studied'),
    "VALVE_D_INITIAL": ("m", "BYPASS_DIAMETER: the controller law's bias (its opening at no speed error and no "
                             "integral) is the study's reference hole, inside [VALVE_D_MIN, VALVE_D_MAX]"),
    "SPEED_WINDOW": ("m/s", f'{STUDY}, "Physics context": intelligent tools about 0.3 to 5 m/s'),
    "PUMP_HEAD": ("m", "our assumption: a pump that drives the bundled crude line at about 2.8 m/s"),
    "PUMP_COEFFICIENT": ("s2/m5", "our assumption: with PUMP_HEAD, about 2.8 m/s in the crude line"),
    "SUCTION_PRESSURE": ("Pa", "our assumption: a boosted suction of 3 bar"),
    "GAS_TEMPERATURE": ("K", "our assumption: 15 C, the gas industry's standard temperature, for a buried line"),
    "NITROGEN_MOLAR_MASS": ("kg/mol", "IUPAC standard atomic weights (docs/references.md, [ciaaw]): N2"),
    "NITROGEN_VISCOSITY": ("Pa s", "NIST Chemistry WebBook (docs/references.md, [nist]): N2 at 15 C, 1 bar"),
    "METHANE_MOLAR_MASS": ("kg/mol", "IUPAC standard atomic weights (docs/references.md, [ciaaw]): CH4"),
    "METHANE_VISCOSITY": ("Pa s", "NIST Chemistry WebBook (docs/references.md, [nist]): CH4 at 15 C, 1 bar"),
    "NATURAL_GAS_MOLAR_MASS": ("kg/mol", "our assumption: a lean pipeline gas of specific gravity 0.60"),
    "NATURAL_GAS_VISCOSITY": ("Pa s", "our assumption: that of methane, its main component"),
}
"""Per default: ``(unit, source)``."""
