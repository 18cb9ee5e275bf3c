"""CompressibleLine: 1-D transient gas or liquid line (``pig_model.compressible``) as an FMI 2.0 slave.

Thin wiring only; the method, its reference and what it leaves out are in
``pig_model.compressible``. Same output contract as PipelineFlow
(``fluid_velocity_at_pig``, ``inclination_at_pig``, ``flow_rate``,
``inlet_pressure``, ``line_length``), plus the gas state at the PIG and the
mass books of the line. Inputs: the PIG's position, pressure drop and speed.

Refusals as in the other FMUs (``fmu_support``): a bad parameter fails
``fmi2ExitInitializationMode`` and every step is discarded; a NaN or
out-of-bounds input, a communication step above the limit
(``pig_model.compressible.PIG_CELLS_PER_STEP`` cell of PIG travel per step)
or a step in which the line would empty is discarded and keeps the state.
"""

from collections.abc import Mapping
from typing import ClassVar

from pythonfmu import Fmi2Slave
from pythonfmu.default_experiment import DefaultExperiment

from pig_transit_fmu import fmu_support
from pig_transit_fmu.fmu_support import (
    CONT,
    DISC,
    FIX,
    IN,
    OUT,
    PAR,
    fmi_slave,
    real,
    string,
)

fmu_support.forget_stale("pig_model")  # before importing it: see forget_stale

import numpy as np

from pig_model import __version__, limits, parameters
from pig_model.barotropic import GASES, IdealGas, Liquid, get_gas
from pig_model.compressible import INLET_COLUMNS, PRESSURE_PROBES, Inlet, Outlet
from pig_model.compressible import CompressibleLine as Line
from pig_model.pipeline import Pump
from pig_model.profile import load_profile
from pig_model.schedule import Schedule, load_value_schedule

FLUIDS = (*GASES, "ideal_gas", "liquid")
INITIAL_STATES = ("rest", "steady")
INLET_SET = {mode: (f"inlet_set_{mode}", *column) for mode, column in INLET_COLUMNS.items()}
"""Per inlet mode: the constant's parameter, the schedule column and its unit."""


@fmi_slave
class CompressibleLine(Fmi2Slave):
    """Compressible pipeline: isothermal ideal gas or slightly compressible liquid, with a PIG as moving boundary."""

    description = ("1-D transient flow of an isothermal ideal gas or a slightly compressible liquid in a full "
                   "pipe (staggered finite volumes), Darcy friction (fluids), elevation, sections of different "
                   "bore, pump/flow/pressure inlet, pressure or valve outlet, and a PIG as a moving boundary")
    version = __version__
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=3600.0, step_size=1.0)

    BOUNDS: ClassVar[Mapping] = limits.COMPRESSIBLE_LINE  # (min, max), refused outside; our assumptions there

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.pig_position = self.pig_pressure_drop = self.pig_speed = 0.0
        self.profile = "crude_trunkline"
        self.cells = 200.0
        self.wall_roughness = parameters.WALL_ROUGHNESS
        self.fluid = "natural_gas"
        self.gas_temperature = parameters.GAS_TEMPERATURE
        self.gas_constant = self.fluid_viscosity = 0.0
        self.liquid_density = parameters.CRUDE_DENSITY
        self.wave_speed = self.bulk_modulus = self.youngs_modulus = self.wall_thickness = 0.0
        self.inlet_mode = "mass_flow"
        self.inlet_set_pressure = self.inlet_set_flow = 0.0
        self.inlet_set_mass_flow = 100.0
        self.inlet_schedule = ""
        self.pump_head = parameters.PUMP_HEAD
        self.pump_coefficient = parameters.PUMP_COEFFICIENT
        self.suction_pressure = parameters.SUCTION_PRESSURE
        self.outlet_mode = "pressure"
        self.outlet_set_pressure = 50.0e5
        self.valve_area = 0.0
        self.valve_schedule = ""
        self.initial_state = "steady"
        self.initial_pressure = 50.0e5
        self.pig_mode = "pressure_drop"
        for name in OUTPUTS:
            setattr(self, name, 0.0)
        self._line = None
        self._register()
        fmu_support.ready(self, **kwargs)

    def _register(self):
        real(self, "pig_position", IN, CONT, "PIG position along the line [m]")
        real(self, "pig_pressure_drop", IN, CONT, "pressure jump across the PIG, upstream minus downstream [Pa]")
        real(self, "pig_speed", IN, CONT, "PIG speed along the line [m/s]")
        string(self, "profile", "bundled profile (crude_trunkline, hilly_stall, study_line) or a profile CSV path")
        real(self, "cells", PAR, FIX, "number of equal finite-volume cells, an integer >= 4 [1]")
        real(self, "wall_roughness", PAR, FIX, "absolute wall roughness [m]")
        string(self, "fluid", f"fluid: a gas preset ({', '.join(GASES)}), 'ideal_gas' or 'liquid'")
        real(self, "gas_temperature", PAR, FIX, "gas temperature, isothermal flow [K]")
        real(self, "gas_constant", PAR, FIX, "specific gas constant R for fluid 'ideal_gas' [J/(kg.K)]")
        real(self, "fluid_viscosity", PAR, FIX, "dynamic viscosity; 0 keeps a gas preset's [Pa.s]")
        real(self, "liquid_density", PAR, FIX, "liquid density at 1 bar [kg/m3]")
        real(self, "wave_speed", PAR, FIX, "liquid wave speed; 0 means Korteweg's from the next three [m/s]")
        real(self, "bulk_modulus", PAR, FIX, "liquid bulk modulus K (Korteweg) [Pa]")
        real(self, "youngs_modulus", PAR, FIX, "pipe wall Young's modulus E (Korteweg) [Pa]")
        real(self, "wall_thickness", PAR, FIX, "pipe wall thickness e (Korteweg) [m]")
        string(self, "inlet_mode", "inlet boundary: 'pressure', 'flow', 'mass_flow' or 'pump'")
        real(self, "inlet_set_pressure", PAR, FIX, "inlet pressure for inlet_mode 'pressure' [Pa]")
        real(self, "inlet_set_flow", PAR, FIX, "inlet volume flow for inlet_mode 'flow' [m3/s]")
        real(self, "inlet_set_mass_flow", PAR, FIX, "inlet mass flow for inlet_mode 'mass_flow' [kg/s]")
        string(self, "inlet_schedule", "CSV 'time [s],inlet_pressure [Pa]' (or inlet_flow [m3/s], "
                                       "inlet_mass_flow [kg/s]) replacing the constant; '' for none")
        real(self, "pump_head", PAR, FIX, "pump shut-off head H0 in H = H0 - k Q|Q| [m]")
        real(self, "pump_coefficient", PAR, FIX, "pump curve coefficient k in H = H0 - k Q|Q| [s2/m5]")
        real(self, "suction_pressure", PAR, FIX, "pressure at the pump suction [Pa]")
        string(self, "outlet_mode", "outlet boundary: 'pressure' (fixed) or 'valve' (to a reservoir)")
        real(self, "outlet_set_pressure", PAR, FIX, "outlet pressure, or the reservoir's behind the valve [Pa]")
        real(self, "valve_area", PAR, FIX, "valve discharge coefficient times open area, Cd A [m2]")
        string(self, "valve_schedule", "CSV 'time [s],valve_opening [1]' with openings in [0, 1]; '' = open")
        string(self, "initial_state", "'rest' (uniform initial_pressure) or 'steady' (the boundaries' flow)")
        real(self, "initial_pressure", PAR, FIX, "uniform pressure of the 'rest' initial state [Pa]")
        string(self, "pig_mode", "'pressure_drop' (pig_pressure_drop is imposed, fluid bypasses) or "
                                 "'sealed' (a piston at pig_speed)")
        for name, text in OUTPUTS.items():
            real(self, name, OUT, DISC if name == "line_length" else CONT, text)

    # -- building ------------------------------------------------------------------
    def _fluid(self):
        if self.fluid not in FLUIDS:
            raise ValueError(f"fluid = {self.fluid!r}: must be one of {', '.join(FLUIDS)}")
        if self.fluid == "liquid":
            visc = self.fluid_viscosity or parameters.CRUDE_VISCOSITY
            if self.wave_speed > 0.0:
                return Liquid("liquid", self.liquid_density, visc, wave_speed=self.wave_speed)
            return Liquid("liquid", self.liquid_density, visc, bulk_modulus=self.bulk_modulus or None,
                          youngs_modulus=self.youngs_modulus or None)
        if self.fluid == "ideal_gas":
            return IdealGas("ideal_gas", self.gas_constant, self.gas_temperature,
                            self.fluid_viscosity or parameters.NATURAL_GAS_VISCOSITY)
        gas = get_gas(self.fluid, self.gas_temperature)
        return IdealGas(gas.name, gas.gas_constant, gas.temperature, self.fluid_viscosity or gas.viscosity)

    def _inlet(self):
        mode = self.inlet_mode
        if mode == "pump":
            return Inlet("pump", pump=Pump(self.pump_head, self.pump_coefficient, self.suction_pressure))
        if mode not in INLET_SET:
            raise ValueError(f"inlet_mode = {mode!r}: must be one of pressure, flow, mass_flow, pump")
        param, column, unit = INLET_SET[mode]
        if self.inlet_schedule:  # its values within the constant's bounds
            path = fmu_support.data_file(self, self.inlet_schedule)
            return Inlet(mode, load_value_schedule(path, column, unit, *self.BOUNDS[param]))
        return Inlet(mode, Schedule.constant(column, unit, getattr(self, param)))

    def _outlet(self):
        opening = None
        if self.valve_schedule:
            opening = load_value_schedule(fmu_support.data_file(self, self.valve_schedule), "valve_opening", "1",
                                          *limits.VALVE_OPENING)
        return Outlet(self.outlet_mode, self.outlet_set_pressure, self.valve_area, opening)

    def _build(self):
        if self.cells != int(self.cells):
            raise ValueError(f"cells = {self.cells!r}: must be an integer >= 4")
        for name, allowed in (("initial_state", INITIAL_STATES), ("pig_mode", ("pressure_drop", "sealed"))):
            if getattr(self, name) not in allowed:
                raise ValueError(f"{name} = {getattr(self, name)!r}: must be one of {', '.join(allowed)}")
        fluid = self._fluid()
        profile = load_profile(fmu_support.data_file(self, self.profile), fmu_support.data_dir(self))
        line = Line(profile, fluid, self._inlet(), self._outlet(), cells=int(self.cells),
                    roughness=self.wall_roughness, wall_thickness=self.wall_thickness or None,
                    pig_mode=self.pig_mode)
        if self.initial_state == "rest":
            line.initialise_rest(self.initial_pressure)
        else:
            line.initialise_steady(self.pig_position, self.pig_pressure_drop)
        return line

    # -- stepping ------------------------------------------------------------------
    def _publish(self):
        line, x = self._line, self.pig_position
        s = line.at_pig(x)
        self.inner_diameter_at_pig, self.inclination_at_pig = line.profile.local(x)
        self.fluid_velocity_at_pig = s["velocity"]
        self.fluid_density_at_pig = s["density"]
        self.pressure_upstream_of_pig, self.pressure_downstream_of_pig = s["up"], s["down"]
        self.flow_rate = line.inlet_flow()
        self.inlet_pressure = line.inlet_pressure()
        self.outlet_pressure = line.outlet_pressure()
        self.inlet_mass_flow, self.outlet_mass_flow = float(line.G[0]), float(line.G[-1])
        self.line_mass = line.line_mass
        self.line_length = line.profile.length
        for name, p in zip(PROFILE_OUTPUTS, line.pressure_profile(), strict=True):
            setattr(self, name, float(p))

    def _start(self, line):
        self._line = line
        self._publish()

    do_step = fmu_support.do_step  # fmi2DoStep itself, without a frame of its own

    def _advance(self, current_time, step_size):
        self._line.advance(step_size, self.pig_position, self.pig_pressure_drop, self.pig_speed)
        self._publish()

    def _model_state(self):
        return {k: v.tolist() if isinstance(v, np.ndarray) else v for k, v in self._line.get_state().items()}

    def _restore(self, state):
        self._line.set_state(state)  # checked there first (lengths, finite numbers, pressures)
        self._publish()


OUTPUTS = {
    "fluid_velocity_at_pig": "fluid velocity at the PIG, mass flow over density and local area [m/s]",
    "inclination_at_pig": "pipe inclination at the PIG, positive uphill [rad]",
    "flow_rate": "volume flow at the inlet, at the inlet density [m3/s]",
    "inlet_pressure": "pressure at the line inlet [Pa]",
    "line_length": "length of the line, the receiver position [m]",
    "fluid_density_at_pig": "fluid density at the PIG [kg/m3]",
    "inner_diameter_at_pig": "pipe inner diameter at the PIG [m]",
    "pressure_upstream_of_pig": "pressure just upstream of the PIG [Pa]",
    "pressure_downstream_of_pig": "pressure just downstream of the PIG [Pa]",
    "outlet_pressure": "pressure at the line outlet (upstream of the valve, if any) [Pa]",
    "inlet_mass_flow": "mass flow into the line at the inlet [kg/s]",
    "outlet_mass_flow": "mass flow out of the line at the outlet [kg/s]",
    "line_mass": "mass of fluid in the line [kg]",
}
"""The outputs and their descriptions (units in brackets), with the pressure profile's below."""
PROFILE_OUTPUTS = tuple(f"pressure_profile_{k:02d}" for k in range(PRESSURE_PROBES))
"""The pressure along the line, ``pressure_profile_kk`` at ``x = kk L / (PRESSURE_PROBES - 1)``."""
OUTPUTS.update({name: f"pressure at x = {k}/{PRESSURE_PROBES - 1} of the line length, the cell pressures "
                      "interpolated [Pa]" for k, name in enumerate(PROFILE_OUTPUTS)})
