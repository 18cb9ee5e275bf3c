"""PigTransit: the bypass-PIG dynamics of ``pig_model`` as an FMI 2.0 co-simulation slave.

Thin wiring only: variables are declared here, all physics is in
``pig_model.dynamics``. Every Real's description ends with its unit in
brackets; ``build_fmu.py`` turns that into the ``unit`` attribute and adds
UnitDefinitions, min/max (``BOUNDS``) and the ModelStructure.

Refusals (see ``fmu_support``): a bad parameter (outside ``BOUNDS``, an
unknown or invalid map, non-positive mass, ...) makes
``fmi2ExitInitializationMode`` fail with the variable and value in the log,
and every ``fmi2DoStep`` is then discarded. A bad input (NaN, outside
``BOUNDS``, a bypass diameter not below ``D``, ...) or a communication point
that does not continue the last step discards that step and leaves the state
unchanged. An illegal call is refused; no output is NaN.

The medium: the inputs ``fluid_density`` and ``pipe_inner_diameter`` (0: the
map's reference density and pipe diameter) rescale the map every step (a gas
line's CompressibleLine gives ``fluid_density_at_pig`` and
``inner_diameter_at_pig``): drive and pressure drop scale with
``rho / rho_ref`` and ``(A / A_ref)^2`` at fixed slip, the drive acts on the
local face (``pig_model.forcemap``, "Density scaling", "Bore scaling"), and
the string ``friction_table`` (a CSV, ``pig_model.contact``; empty: none)
gives the seal's kinetic and static contact friction by bore.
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
    Idle,
    boolean,
    fmi_slave,
    note,
    real,
    string,
)

fmu_support.forget_stale("pig_model")  # before importing it: see forget_stale

from pig_model import __version__, limits, parameters
from pig_model.contact import load_contact_friction
from pig_model.dynamics import PigDynamics, PigParameters, check_inputs
from pig_model.mapio import load_map


@fmi_slave
class PigTransit(Fmi2Slave):
    """Bypass PIG in a liquid line: position and speed from the drive/friction force balance."""

    description = ("Bypass pipeline inspection gauge (PIG): 1-D dynamics with interpolated CFD-calibrated "
                   "driving-force and friction maps and Coulomb stick-slip")
    version = __version__
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=60000.0, step_size=1.0)

    BOUNDS: ClassVar[Mapping] = limits.PIG_TRANSIT  # (min, max), refused outside; in the model description

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.fluid_velocity = parameters.FLOW_VELOCITY
        self.bypass_diameter = parameters.BYPASS_DIAMETER
        self.inclination = 0.0
        self.force_map = "water"
        self.fluid_density = 0.0
        self.pipe_inner_diameter = 0.0
        self.friction_table = ""
        self.pig_mass = parameters.PIG_MASS
        self.friction_coefficient = parameters.FRICTION_COEFFICIENT
        self.static_friction_coefficient = parameters.STATIC_FRICTION_COEFFICIENT
        self.seal_contact_force = parameters.SEAL_CONTACT_FORCE
        self.pipe_length = parameters.PIPE_LENGTH
        self.initial_position = 0.0
        self.initial_speed = 0.0
        self._pig = Idle()  # outputs read from here: the PigDynamics once initialised
        self._warned_map = self._warned_launcher = False

        real(self, "fluid_velocity", IN, CONT, "bulk fluid velocity at the PIG [m/s]")
        real(self, "bypass_diameter", IN, CONT,
             "effective bypass-hole diameter; a speed-control valve may vary it [m]")
        real(self, "inclination", IN, CONT, "pipe inclination at the PIG, positive uphill [rad]")
        string(self, "force_map", "bundled force map name (water, crude_oil) or path to a map CSV file")
        real(self, "fluid_density", IN, CONT, "density the map is scaled to; 0 keeps the map's reference [kg/m3]")
        real(self, "pipe_inner_diameter", IN, CONT,
             "local pipe bore the map and contact friction follow; 0 keeps the map's pipe diameter [m]")
        string(self, "friction_table", "contact-friction CSV by bore (bore, kinetic and static friction); "
                                       "empty: mu_k N2 and mu_s N2 at every bore")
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
        fmu_support.ready(self, **kwargs)

    @property
    def _arrival_time(self):
        p = self._pig
        return p.arrival_time if p.arrived else 0.0

    def _medium(self, dyn):
        """Check the inputs against the local bore and set the PIG's medium (density, bore) from them."""
        bore = self.pipe_inner_diameter
        check_inputs(self.fluid_velocity, self.bypass_diameter, self.inclination,
                     bore or dyn.map.metadata.pipe_diameter)
        dyn.set_medium(self.fluid_density, bore)

    def _warn_map(self):
        """Warn once when the PIG leaves the map or is pushed into the launcher; re-arm when it is back."""
        dyn = self._pig
        if dyn.clamped and not self._warned_map:
            m = dyn.map
            note(self, f"inputs left the force map (d in {m.d_range} m, w = U - v in {m.w_range} m/s): "
                     f"fluid_velocity = {self.fluid_velocity!r} m/s, bypass_diameter = "
                     f"{self.bypass_diameter!r} m; forces are clamped to the map edge", Fmi2Status.warning)
        self._warned_map = dyn.clamped
        if dyn.at_launcher and not self._warned_launcher:
            note(self, f"reverse flow (fluid_velocity = {self.fluid_velocity!r} m/s) pushes the PIG back into the "
                       "launcher: held there at position 0 m (stuck)", Fmi2Status.warning)
        self._warned_launcher = dyn.at_launcher

    def _build(self):
        fmap = load_map(fmu_support.data_file(self, self.force_map), data_dir=fmu_support.data_dir(self))
        contact = load_contact_friction(fmu_support.data_file(self, self.friction_table)) \
            if self.friction_table else None
        params = PigParameters(
            mass=self.pig_mass, friction_coefficient=self.friction_coefficient,
            static_friction_coefficient=self.static_friction_coefficient,
            seal_contact_force=self.seal_contact_force, pipe_length=self.pipe_length,
            initial_position=self.initial_position, initial_speed=self.initial_speed)
        dyn = PigDynamics(fmap, params, contact=contact)
        self._medium(dyn)
        dyn.update_outputs(self.fluid_velocity, self.bypass_diameter, self.inclination)
        return dyn

    def _start(self, dyn):
        self._pig = dyn
        self._warn_map()

    do_step = fmu_support.do_step  # fmi2DoStep itself, without a frame of its own

    def _advance(self, current_time, step_size):
        dyn = self._pig
        self._medium(dyn)
        dyn.advance(current_time, step_size, self.fluid_velocity, self.bypass_diameter, self.inclination)
        if dyn.clamped or dyn.at_launcher or self._warned_map or self._warned_launcher:
            self._warn_map()  # not in the common case: nothing to say, nothing to reset

    def _model_state(self):
        return {"pig": self._pig.get_state(), "warned": (self._warned_map, self._warned_launcher)}

    def _restore(self, state):
        self._pig.set_state(state["pig"])
        self._warned_map, self._warned_launcher = state["warned"]
