"""PipelineFlow: rigid-column flow of a full liquid line (``pig_model.pipeline``) as an FMI 2.0 slave.

Thin wiring only. Co-simulated with PigTransit: it takes the PIG's position
and pressure drop, and gives the PIG the local fluid velocity and
inclination. Units are in the descriptions' trailing brackets (see
``build_fmu.py``). Refusals as in PigTransit: a bad parameter is logged at
initialisation (``fmi2ExitInitializationMode`` fails) and every step is
discarded; an input that is NaN or outside ``BOUNDS`` discards the step and
keeps the state.
"""

from collections.abc import Mapping
from typing import ClassVar

from pythonfmu import Fmi2Slave
from pythonfmu.default_experiment import DefaultExperiment
from pythonfmu.enums import Fmi2Status

from pig_transit_fmu import fmu_support
from pig_transit_fmu.fmu_support import (
    CONT,
    DISC,
    FIX,
    IN,
    OUT,
    PAR,
    fmi_slave,
    note,
    real,
    string,
)

fmu_support.forget_stale("pig_model")  # before importing it: see forget_stale

from pig_model import __version__, limits, parameters
from pig_model.geometry import circle_area
from pig_model.pipeline import PipelineFlow as LineFlow
from pig_model.pipeline import Pump, load_schedule
from pig_model.profile import load_profile

INLET_MODES = ("pump", "schedule")


@fmi_slave
class PipelineFlow(Fmi2Slave):
    """Liquid pipeline: pump or prescribed flow, Darcy-Weisbach losses, elevation, PIG pressure drop."""

    description = ("Rigid-column flow of a full liquid pipeline with Darcy-Weisbach friction (fluids, "
                   "Clamond/Colebrook), elevation, a pump curve or a flow schedule, and a PIG's pressure drop")
    version = __version__
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=60000.0, step_size=1.0)

    BOUNDS: ClassVar[Mapping] = limits.PIPELINE_FLOW  # (min, max), refused outside; our assumptions there

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.pig_position = 0.0
        self.pig_pressure_drop = 0.0
        self.profile = "crude_trunkline"
        self.fluid_density = parameters.CRUDE_DENSITY
        self.fluid_viscosity = parameters.CRUDE_VISCOSITY
        self.wall_roughness = parameters.WALL_ROUGHNESS
        self.receiver_pressure = parameters.RECEIVER_PRESSURE
        self.inlet_mode = "pump"
        self.pump_head = parameters.PUMP_HEAD
        self.pump_coefficient = parameters.PUMP_COEFFICIENT
        self.suction_pressure = parameters.SUCTION_PRESSURE
        self.flow_schedule = ""
        self.fluid_velocity_at_pig = self.inclination_at_pig = self.flow_rate = 0.0
        self.inlet_pressure = self.line_length = 0.0
        self._line = None
        self._warned_beyond = False

        real(self, "pig_position", IN, CONT, "PIG position along the line [m]")
        real(self, "pig_pressure_drop", IN, CONT, "pressure difference across the PIG, an extra loss [Pa]")
        string(self, "profile", "bundled profile (crude_trunkline, hilly_stall, study_line) or a profile CSV path")
        real(self, "fluid_density", PAR, FIX, "liquid density [kg/m3]")
        real(self, "fluid_viscosity", PAR, FIX, "liquid dynamic viscosity [Pa.s]")
        real(self, "wall_roughness", PAR, FIX, "absolute wall roughness [m]")
        real(self, "receiver_pressure", PAR, FIX, "pressure at the outlet (receiver) [Pa]")
        string(self, "inlet_mode", "inlet boundary: 'pump' (head curve) or 'schedule' (prescribed flow)")
        real(self, "pump_head", PAR, FIX, "pump shut-off head H0 in H = H0 - k Q|Q| [m]")
        real(self, "pump_coefficient", PAR, FIX, "pump curve coefficient k in H = H0 - k Q|Q| [s2/m5]")
        real(self, "suction_pressure", PAR, FIX, "pressure at the pump suction [Pa]")
        string(self, "flow_schedule", "CSV path with 'time [s],flow_rate [m3/s]' for inlet_mode 'schedule'")
        real(self, "fluid_velocity_at_pig", OUT, CONT, "flow rate over the local bore area at the PIG [m/s]")
        real(self, "inclination_at_pig", OUT, CONT, "pipe inclination at the PIG, positive uphill [rad]")
        real(self, "flow_rate", OUT, CONT, "volume flow rate in the line [m3/s]")
        real(self, "inlet_pressure", OUT, CONT, "pressure at the line inlet (pump discharge) [Pa]")
        real(self, "line_length", OUT, DISC, "length of the line, the receiver position [m]")
        fmu_support.ready(self, **kwargs)

    def _build(self):
        if self.inlet_mode not in INLET_MODES:
            raise ValueError(f"inlet_mode = {self.inlet_mode!r}: must be one of {', '.join(INLET_MODES)}")
        pump = schedule = None
        if self.inlet_mode == "pump":
            pump = Pump(self.pump_head, self.pump_coefficient, self.suction_pressure)
        else:
            if not self.flow_schedule:
                raise ValueError("flow_schedule = '': inlet_mode 'schedule' needs a schedule CSV path")
            schedule = load_schedule(fmu_support.data_file(self, self.flow_schedule))
        profile = load_profile(fmu_support.data_file(self, self.profile), fmu_support.data_dir(self))
        line = LineFlow(profile, self.fluid_density, self.fluid_viscosity, self.wall_roughness,
                        self.receiver_pressure, pump=pump, schedule=schedule)
        line.initialise(self.pig_pressure_drop)
        return line

    def _publish(self):
        """Copy the line's state into the outputs (``line_length`` is fixed: set once by ``_start``)."""
        line = self._line
        bore, self.inclination_at_pig = self._local(self.pig_position)
        if bore != self._bore:  # the bore's area, kept while the PIG stays in one bore
            self._bore, self._area = bore, circle_area(bore)
        self.flow_rate = q = line.flow_rate
        self.inlet_pressure = line.inlet_pressure
        self.fluid_velocity_at_pig = q / self._area

    def _start(self, line):
        self._line, self._local, self._bore = line, line.profile.local, None
        self.line_length = line.profile.length
        self._publish()
        self._warn_beyond()

    def _warn_beyond(self):
        """Warn once when ``pig_position`` lies beyond the line (its inputs are taken at the receiver end, as
        the profile holds its ends); re-armed when it is back on the line."""
        beyond = self.pig_position > self.line_length
        if beyond and not self._warned_beyond:
            note(self, f"pig_position = {self.pig_position!r} m lies beyond the line's length {self.line_length!r} "
                       "m: the PIG's inputs are taken at the receiver end (is the PIG's pipe_length the line's "
                       "length?)", Fmi2Status.warning)
        self._warned_beyond = beyond

    do_step = fmu_support.do_step  # fmi2DoStep itself, without a frame of its own

    def _advance(self, current_time, step_size):
        """Advance the line over the step and copy its state into the outputs."""
        self._line.advance(current_time, step_size, self.pig_pressure_drop)
        self._publish()
        if self.pig_position > self.line_length or self._warned_beyond:  # not in the common case
            self._warn_beyond()

    def _model_state(self):
        return self._line.get_state()

    def _restore(self, state):
        self._line.set_state(state)
        self._publish()
