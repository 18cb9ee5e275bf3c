"""PigTransit: the bypass-PIG dynamics of ``pig_model`` as an FMI 2.0 co-simulation slave.

Thin wiring only: variables are declared here, all physics is in
``pig_model.dynamics``. Every Real's description ends with its unit in
brackets; ``build_fmu.py`` turns that into the ``unit`` attribute and adds
UnitDefinitions, min/max (``BOUNDS``) and the ModelStructure.

Refusals: a bad parameter (unknown or invalid map, non-positive mass, ...)
is logged at initialisation with the variable and value, and every
``fmi2DoStep`` is then discarded. A bad input (NaN or infinite values, a
bypass diameter outside ``(0, D)``, ...) discards that step and leaves the
state unchanged. No exception reaches the host and no output is NaN.
"""

import math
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
    Idle,
    boolean,
    guarded_step,
    index_real_io,
    initialise,
    real,
    string,
)

fmu_support.forget_stale("pig_model")  # before importing it: see forget_stale

from pig_model import __version__, parameters
from pig_model.dynamics import PigDynamics, PigParameters, check_inputs
from pig_model.mapio import load_map


class PigTransit(Fmi2Slave):
    """Bypass PIG in a liquid line: position and speed from the drive/friction force balance."""

    author = "pig-transit developers"
    description = ("Bypass pipeline inspection gauge (PIG): 1-D dynamics with interpolated CFD-calibrated "
                   "driving-force and friction maps and Coulomb stick-slip")
    version = __version__
    license = "MIT"
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=60000.0, step_size=1.0)

    BOUNDS: ClassVar[dict] = {  # variable: (min, max), physical limits written into modelDescription.xml
        "bypass_diameter": (0.0, None), "inclination": (-math.pi / 2, math.pi / 2),
        "fluid_density": (0.0, None), "pig_mass": (0.0, None), "friction_coefficient": (0.0, None),
        "static_friction_coefficient": (0.0, None), "seal_contact_force": (0.0, None),
        "pipe_length": (0.0, None), "initial_position": (0.0, None), "friction_force": (0.0, None),
        "arrival_time": (0.0, None),
    }

    get_real = fmu_support.get_real
    set_real = fmu_support.set_real
    get_boolean = fmu_support.get_boolean

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.fluid_velocity = parameters.FLOW_VELOCITY
        self.bypass_diameter = parameters.BYPASS_DIAMETER
        self.inclination = 0.0
        self.force_map = "water"
        self.fluid_density = 0.0
        self.pig_mass = parameters.PIG_MASS
        self.friction_coefficient = parameters.FRICTION_COEFFICIENT
        self.static_friction_coefficient = parameters.STATIC_FRICTION_COEFFICIENT
        self.seal_contact_force = parameters.SEAL_CONTACT_FORCE
        self.pipe_length = parameters.PIPE_LENGTH
        self.initial_position = 0.0
        self.initial_speed = 0.0
        self._pig = Idle()  # outputs read from here: the PigDynamics once initialised
        self._error = "not initialised"
        self._warned_map = False

        real(self, "fluid_velocity", IN, CONT, "bulk fluid velocity at the PIG [m/s]")
        real(self, "bypass_diameter", IN, CONT,
             "effective bypass-hole diameter; a speed-control valve may vary it [m]")
        real(self, "inclination", IN, CONT, "pipe inclination at the PIG, positive uphill [rad]")
        string(self, "force_map", "bundled force map name (water, crude_oil) or path to a map CSV file")
        real(self, "fluid_density", PAR, FIX, "density the map is scaled to; 0 keeps the map's reference [kg/m3]")
        real(self, "pig_mass", PAR, FIX, "PIG mass [kg]")
        real(self, "friction_coefficient", PAR, FIX, "kinetic seal/wall Coulomb coefficient [1]")
        real(self, "static_friction_coefficient", PAR, FIX,
             "break-out seal/wall coefficient, at least the kinetic one [1]")
        real(self, "seal_contact_force", PAR, FIX, "wall contact force of the oversized seals, N2 [N]")
        real(self, "pipe_length", PAR, FIX, "receiver position [m]")
        real(self, "initial_position", PAR, FIX, "launch position [m]")
        real(self, "initial_speed", PAR, FIX, "launch speed [m/s]")
        real(self, "position", OUT, CONT, "PIG position along the line [m]", "_pig.position")
        real(self, "speed", OUT, CONT, "PIG speed, positive downstream [m/s]", "_pig.speed")
        real(self, "acceleration", OUT, CONT, "PIG acceleration [m/s2]", "_pig.acceleration")
        real(self, "driving_force", OUT, CONT, "fluid driving force on the PIG [N]", "_pig.driving_force")
        real(self, "friction_force", OUT, CONT, "seal friction magnitude; at rest the static reaction [N]",
             "_pig.friction_force")
        real(self, "pressure_drop", OUT, CONT, "pressure difference across the PIG [Pa]", "_pig.pressure_drop")
        boolean(self, "stuck", "at rest and held by static friction", "_pig.stuck")
        boolean(self, "arrived", "reached the receiver at pipe_length", "_pig.arrived")
        boolean(self, "out_of_map", "inputs left the force map during the last step (clamped)", "_pig.clamped")
        real(self, "arrival_time", OUT, DISC, "time the PIG reached the receiver; 0 until arrived [s]",
             "_arrival_time")
        index_real_io(self)

    @property
    def _arrival_time(self):
        p = self._pig
        return p.arrival_time if p.arrived else 0.0

    def _inputs(self):
        return self.fluid_velocity, self.bypass_diameter, self.inclination

    def _warn_map(self):
        dyn = self._pig
        if dyn.clamped and not self._warned_map:
            m = dyn.map
            self.log(f"inputs left the force map (d in {m.d_range} m, w = U - v in {m.w_range} m/s): "
                     f"fluid_velocity = {self.fluid_velocity!r} m/s, bypass_diameter = "
                     f"{self.bypass_diameter!r} m; forces are clamped to the map edge", Fmi2Status.warning)
        self._warned_map = dyn.clamped

    def _build(self):
        fmap = load_map(self.force_map, data_dir=fmu_support.data_dir(self), density=self.fluid_density or None)
        params = PigParameters(
            mass=self.pig_mass, friction_coefficient=self.friction_coefficient,
            static_friction_coefficient=self.static_friction_coefficient,
            seal_contact_force=self.seal_contact_force, pipe_length=self.pipe_length,
            initial_position=self.initial_position, initial_speed=self.initial_speed)
        check_inputs(*self._inputs(), fmap.metadata.pipe_diameter)
        dyn = PigDynamics(fmap, params)
        dyn.update_outputs(*self._inputs())
        return dyn

    def exit_initialization_mode(self):
        dyn = initialise(self, self._build)
        if dyn is not None:
            self._pig = dyn
            self._diameter = dyn.map.metadata.pipe_diameter
            self._warn_map()

    def do_step(self, current_time, step_size):
        def advance():
            u, d, a = self.fluid_velocity, self.bypass_diameter, self.inclination
            check_inputs(u, d, a, self._diameter)
            self._pig.advance(current_time, step_size, u, d, a)
            self._warn_map()

        return guarded_step(self, current_time, step_size, advance)

    def _get_fmu_state(self):
        state = super()._get_fmu_state()
        state["_pig"] = None if self._error is not None else self._pig.get_state()
        state["_warned_map"] = self._warned_map
        return state

    def _set_fmu_state(self, state):
        state = dict(state)
        pig = state.pop("_pig", None)
        self._warned_map = state.pop("_warned_map", False)
        super()._set_fmu_state(state)
        if pig is not None and self._error is None:
            self._pig.set_state(pig)
