"""The bounds of the FMUs' parameters and inputs: the one set, read by the FMUs and the scenario loader.

Each FMU's ``BOUNDS`` (``fmu_src``: refused outside, and written into its
model description as ``min``/``max``) is its table here, and the scenario
loader (``scenarios/config.py``) refuses a scenario value outside the bounds
of every FMU variable it feeds, naming the file and the key, before any FMU
is built. A table maps a variable to ``(min, max)`` [the variable's unit],
both inclusive as FMI's are; ``None``: unbounded on that side.

Each limit is our assumption, far outside any real line, with its reason. FMI's
``min`` is inclusive: where the physics needs a value above 0, the ``min`` is
the smallest value meant to be used (each our assumption), never 0, so a model
description admits only values that run.
"""

from __future__ import annotations

import math
from types import MappingProxyType

__all__ = ["SPEED_LIMIT", "DENSITY_LIMIT", "LENGTH_LIMIT", "BORE_LIMIT", "PRESSURE_LIMIT", "SMALLEST_DIAMETER",
           "MAX_FLOW_RATE", "MAX_CELLS", "GAIN_LIMIT", "DIAMETER_LIMIT", "VALVE_OPENING", "PIG_TRANSIT",
           "PIPELINE_FLOW", "COMPRESSIBLE_LINE", "SPEED_CONTROLLER"]

# -- limits shared by the FMUs --------------------------------------------------------------------
SPEED_LIMIT = 200.0
"""Largest fluid or PIG speed [m/s], for every FMU: several times the tens of m/s a PIG and the gas behind it
reach in a gas line's surge (a liquid line runs at 1 to 3 m/s). It was 30 m/s, a liquid line's bound, which
refused a gas surge whose gas at the PIG passed 30 m/s (``tests/test_gas_surge_speeds.py``)."""
DENSITY_LIMIT = 3000.0
"""Largest liquid density [kg/m3]: above heavy brines and drilling muds (about 2500)."""
LENGTH_LIMIT = 1.0e7
"""Longest line [m]: 10 000 km, above the longest pipeline systems (about 9 000 km)."""
BORE_LIMIT = 10.0
"""Largest pipe bore [m]: several times the largest line pipe (about 1.6 m)."""
PRESSURE_LIMIT = 1.0e8
"""Largest pressure or pressure difference [Pa]: 1000 bar, several times the highest liquid-line design pressures."""
SMALLEST_DIAMETER = 1.0e-3
"""Smallest bypass or valve diameter [m]: 1 mm, a bypass that small leaves the PIG sealed."""
MAX_FLOW_RATE = 100.0
"""Largest ``|flow_rate|`` [m3/s] of a flow schedule: about 60 times the largest crude lines' 1.6 m3/s (the
compressible line's ``inlet_set_flow`` bound): a schedule beyond it is refused, not stepped into an infinite inlet
pressure (``pig_model.pipeline``)."""
MAX_CELLS = 100000
"""Most cells [1] of a compressible line: 10 m cells on 1000 km, beyond any co-simulation budget."""
GAIN_LIMIT = 10.0
"""Largest gain kp [s] or ki [1] of the speed controller: 500 times the tuned gains of ``pig_model.parameters``."""
DIAMETER_LIMIT = 2.0
"""Largest valve opening [m] of the speed controller: above the bore of any liquid trunk line (about 1.4 m)."""
VALVE_OPENING = (0.0, 1.0)
"""``(closed, open)``: the range [1] of a compressible line's outlet valve opening schedule."""

# -- per FMU: variable -> (min, max) ----------------------------------------------------------------
PIG_TRANSIT = MappingProxyType({
    # inputs: |U| and launch speed up to SPEED_LIMIT (several times a gas surge's speeds), the bypass
    # inside the bore, the inclination of a vertical riser at most
    "fluid_velocity": (-SPEED_LIMIT, SPEED_LIMIT),
    "bypass_diameter": (SMALLEST_DIAMETER, None),
    "inclination": (-math.pi / 2, math.pi / 2),
    "fluid_density": (0.0, DENSITY_LIMIT), "pipe_inner_diameter": (0.0, BORE_LIMIT),
    # pig_mass: from 1 kg (the dynamics need > 0 and FMI's min is inclusive: 1 kg is far below any bypass
    # PIG, a steel body with disks) to ten times the ~10 t of the heaviest inspection tools
    "pig_mass": (1.0, 1.0e5),
    # friction: from 1e-3 (below any seal disk on steel, lubricated) to 2
    "friction_coefficient": (1.0e-3, 2.0), "static_friction_coefficient": (1.0e-3, 2.0),
    "seal_contact_force": (0.0, 1.0e7),  # 200 times the reference N2 = 4.8e4 N
    "pipe_length": (1.0, LENGTH_LIMIT),  # from 1 m: a shorter line holds no PIG
    "initial_position": (0.0, LENGTH_LIMIT),
    "initial_speed": (-SPEED_LIMIT, SPEED_LIMIT),
    "friction_force": (0.0, None), "arrival_time": (0.0, None),
})
"""The PigTransit FMU's bounds."""

PIPELINE_FLOW = MappingProxyType({
    "pig_position": (0.0, LENGTH_LIMIT),
    "pig_pressure_drop": (-PRESSURE_LIMIT, PRESSURE_LIMIT),
    "fluid_density": (1.0, DENSITY_LIMIT),  # from 1 kg/m3, below any liquid (> 0 needed)
    # from 1e-6 Pa.s, below any gas (about 1e-5), to above heavy crudes (about 10 at pipeline T)
    "fluid_viscosity": (1.0e-6, 100.0),
    "wall_roughness": (0.0, 0.01),  # ten times badly corroded steel (about 1 mm)
    "receiver_pressure": (0.0, PRESSURE_LIMIT),
    "pump_head": (1.0e-3, 1.0e4),  # 1 mm (> 0 needed) to 10 km, above multistage pumps
    "pump_coefficient": (0.0, 1.0e12),  # up to a pump that delivers nearly nothing
    "suction_pressure": (0.0, PRESSURE_LIMIT),
    "inclination_at_pig": (-math.pi / 2, math.pi / 2),
    "line_length": (0.0, LENGTH_LIMIT),
})
"""The PipelineFlow FMU's bounds."""

COMPRESSIBLE_LINE = MappingProxyType({
    "pig_position": (0.0, LENGTH_LIMIT),
    "pig_pressure_drop": (-PRESSURE_LIMIT, PRESSURE_LIMIT),
    "pig_speed": (-SPEED_LIMIT, SPEED_LIMIT),
    "cells": (4.0, MAX_CELLS),
    "wall_roughness": PIPELINE_FLOW["wall_roughness"],
    # upper limits (tests/test_fmu_hostile.py found 1e300 accepted): 1000 K above any line gas; R of
    # hydrogen 4124 J/(kg.K); wave speeds below steel's 5000 m/s; K, E and e far above water (2.2e9 Pa),
    # steel (2.1e11 Pa) and line-pipe walls (< 0.05 m); flows ~60 times the largest crude lines
    # (1.6 m3/s); a valve of 10 m2 (gas_temperature from 1 K: > 0 needed, FMI's min is inclusive)
    "gas_temperature": (1.0, 1000.0), "gas_constant": (0.0, 5000.0), "fluid_viscosity": (0.0, 100.0),
    "liquid_density": (0.0, DENSITY_LIMIT), "wave_speed": (0.0, 5000.0),
    "bulk_modulus": (0.0, 1.0e11), "youngs_modulus": (0.0, 1.0e12), "wall_thickness": (0.0, 0.5),
    "inlet_set_flow": (-MAX_FLOW_RATE, MAX_FLOW_RATE), "inlet_set_mass_flow": (-1.0e5, 1.0e5),
    "inlet_set_pressure": (0.0, PRESSURE_LIMIT),
    "outlet_set_pressure": (0.0, PRESSURE_LIMIT),
    "initial_pressure": (0.0, PRESSURE_LIMIT), "valve_area": (0.0, 10.0),
    "pump_head": (0.0, 1.0e4), "pump_coefficient": PIPELINE_FLOW["pump_coefficient"],
    "suction_pressure": (0.0, PRESSURE_LIMIT),
    "inclination_at_pig": (-math.pi / 2, math.pi / 2), "line_length": (0.0, LENGTH_LIMIT),
    "inner_diameter_at_pig": (0.0, None), "fluid_density_at_pig": (0.0, None), "line_mass": (0.0, None),
})
"""The CompressibleLine FMU's bounds."""

SPEED_CONTROLLER = MappingProxyType({
    "speed": (-SPEED_LIMIT, SPEED_LIMIT),
    "target_speed": (-SPEED_LIMIT, SPEED_LIMIT),
    "kp": (0.0, GAIN_LIMIT), "ki": (0.0, GAIN_LIMIT), "d_min": (SMALLEST_DIAMETER, DIAMETER_LIMIT),
    "d_max": (0.0, DIAMETER_LIMIT), "d_initial": (0.0, DIAMETER_LIMIT), "bypass_diameter": (0.0, DIAMETER_LIMIT),
})
"""The SpeedController FMU's bounds."""
