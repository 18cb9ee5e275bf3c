"""PigTransit: the bypass-PIG dynamics of ``pig_model`` as an FMI 2.0 co-simulation slave.

Thin wiring only: variables are declared here, all physics is in
``pig_model.dynamics``. Every description ends with the unit in brackets;
``build_fmu.py`` turns that into the ``unit`` attribute and adds
UnitDefinitions, min/max (``BOUNDS``) and the ModelStructure.

Refusals: a bad parameter (unknown or invalid map, non-positive mass, ...)
is logged at initialisation with the variable and value, and every
``fmi2DoStep`` is then discarded. A bad input (NaN or infinite values, a
bypass diameter outside ``(0, D)``, ...) discards that step and leaves the
state unchanged. No exception reaches the host and no output is NaN.
"""

import math
from typing import ClassVar

from pythonfmu import Boolean, Fmi2Causality, Fmi2Initial, Fmi2Slave, Fmi2Variability, Real, String
from pythonfmu.default_experiment import DefaultExperiment
from pythonfmu.enums import Fmi2Status

from pig_model import __version__
from pig_model.dynamics import STATIC_FRICTION_COEFFICIENT, PigDynamics, PigParameters, check_inputs
from pig_model.forcemap import MapFormatError
from pig_model.mapio import load_map

_IN, _OUT, _PAR = Fmi2Causality.input, Fmi2Causality.output, Fmi2Causality.parameter
_CONT, _DISC, _FIX = Fmi2Variability.continuous, Fmi2Variability.discrete, Fmi2Variability.fixed
_CALC = Fmi2Initial.calculated

OUTPUTS = ("position", "speed", "acceleration", "driving_force", "friction_force", "pressure_drop",
           "stuck", "arrived", "arrival_time", "out_of_map")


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

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.fluid_velocity = 2.8
        self.bypass_diameter = 0.3
        self.inclination = 0.0
        self.force_map = "water"
        self.fluid_density = 0.0
        self.pig_mass = 1500.0
        self.friction_coefficient = 0.5
        self.static_friction_coefficient = STATIC_FRICTION_COEFFICIENT
        self.seal_contact_force = 4.8e4
        self.pipe_length = 1.0e5
        self.initial_position = 0.0
        self.initial_speed = 0.0
        for name in OUTPUTS:
            setattr(self, name, False if name in ("stuck", "arrived", "out_of_map") else 0.0)
        self._dyn = None
        self._error = "not initialised"
        self._warned_map = False

        def real(name, causality, variability, text, **kw):
            self.register_variable(Real(name, causality=causality, variability=variability,
                                        description=text, **kw))

        real("fluid_velocity", _IN, _CONT, "bulk fluid velocity at the PIG [m/s]")
        real("bypass_diameter", _IN, _CONT,
             "effective bypass-hole diameter; a speed-control valve may vary it [m]")
        real("inclination", _IN, _CONT, "pipe inclination at the PIG, positive uphill [rad]")
        self.register_variable(String(
            "force_map", causality=_PAR, variability=_FIX,
            description="bundled force map name (water, crude_oil) or path to a map CSV file"))
        real("fluid_density", _PAR, _FIX, "density the map is scaled to; 0 keeps the map's reference [kg/m3]")
        real("pig_mass", _PAR, _FIX, "PIG mass [kg]")
        real("friction_coefficient", _PAR, _FIX, "kinetic seal/wall Coulomb coefficient [1]")
        real("static_friction_coefficient", _PAR, _FIX,
             "break-out seal/wall coefficient, at least the kinetic one [1]")
        real("seal_contact_force", _PAR, _FIX, "wall contact force of the oversized seals, N2 [N]")
        real("pipe_length", _PAR, _FIX, "receiver position [m]")
        real("initial_position", _PAR, _FIX, "launch position [m]")
        real("initial_speed", _PAR, _FIX, "launch speed [m/s]")
        real("position", _OUT, _CONT, "PIG position along the line [m]", initial=_CALC)
        real("speed", _OUT, _CONT, "PIG speed, positive downstream [m/s]", initial=_CALC)
        real("acceleration", _OUT, _CONT, "PIG acceleration [m/s2]", initial=_CALC)
        real("driving_force", _OUT, _CONT, "fluid driving force on the PIG [N]", initial=_CALC)
        real("friction_force", _OUT, _CONT,
             "seal friction magnitude; at rest the static reaction [N]", initial=_CALC)
        real("pressure_drop", _OUT, _CONT, "pressure difference across the PIG [Pa]", initial=_CALC)
        for name, text in (("stuck", "at rest and held by static friction"),
                           ("arrived", "reached the receiver at pipe_length"),
                           ("out_of_map", "inputs left the force map during the last step (clamped)")):
            self.register_variable(Boolean(name, causality=_OUT, variability=_DISC, description=text,
                                           initial=_CALC))
        real("arrival_time", _OUT, _DISC, "time the PIG reached the receiver; 0 until arrived [s]",
             initial=_CALC)

    # -- helpers -------------------------------------------------------------
    def _inputs(self):
        return self.fluid_velocity, self.bypass_diameter, self.inclination

    def _publish(self):
        dyn = self._dyn
        for name in OUTPUTS[:-2]:
            setattr(self, name, getattr(dyn, name))
        self.arrival_time = dyn.arrival_time if dyn.arrived else 0.0
        self.out_of_map = dyn.clamped
        if dyn.clamped and not self._warned_map:
            m = dyn.map
            self.log(f"inputs left the force map (d in {m.d_range} m, w = U - v in {m.w_range} m/s): "
                     f"fluid_velocity = {self.fluid_velocity!r} m/s, bypass_diameter = "
                     f"{self.bypass_diameter!r} m; forces are clamped to the map edge", Fmi2Status.warning)
        self._warned_map = dyn.clamped

    # -- FMI ---------------------------------------------------------------------
    def exit_initialization_mode(self):
        try:
            fmap = load_map(self.force_map, density=self.fluid_density or None)
            params = PigParameters(
                mass=self.pig_mass, friction_coefficient=self.friction_coefficient,
                static_friction_coefficient=self.static_friction_coefficient,
                seal_contact_force=self.seal_contact_force, pipe_length=self.pipe_length,
                initial_position=self.initial_position, initial_speed=self.initial_speed)
            check_inputs(*self._inputs(), fmap.metadata.pipe_diameter)
            dyn = PigDynamics(fmap, params)
            dyn.update_outputs(*self._inputs())
        except (ValueError, MapFormatError) as exc:
            self._error = str(exc)
            self.log(f"initialisation refused: {exc}; every step will be discarded", Fmi2Status.error)
            return
        except Exception as exc:  # never let an exception reach the host
            self._error = f"unexpected {type(exc).__name__}: {exc}"
            self.log(f"initialisation failed: {self._error}", Fmi2Status.error)
            return
        self._dyn = dyn
        self._error = None
        self._publish()

    def do_step(self, current_time, step_size):
        if self._error is not None:
            self.log(f"step at t = {current_time} s discarded: {self._error}", Fmi2Status.discard)
            return False
        try:
            if not (math.isfinite(step_size) and step_size > 0):
                raise ValueError(f"communication step = {step_size!r} s: must be finite and > 0")
            check_inputs(*self._inputs(), self._dyn.map.metadata.pipe_diameter)
            self._dyn.advance(current_time, step_size, *self._inputs())
        except ValueError as exc:
            self.log(f"step at t = {current_time} s discarded: {exc}", Fmi2Status.discard)
            return False
        except Exception as exc:
            self.log(f"step at t = {current_time} s discarded: unexpected {type(exc).__name__}: {exc}",
                     Fmi2Status.discard)
            return False
        self._publish()
        return True

    def _get_fmu_state(self):
        state = super()._get_fmu_state()
        state["_pig"] = None if self._dyn is None else self._dyn.get_state()
        state["_warned_map"] = self._warned_map
        return state

    def _set_fmu_state(self, state):
        state = dict(state)
        pig = state.pop("_pig", None)
        self._warned_map = state.pop("_warned_map", False)
        super()._set_fmu_state(state)
        if pig is not None and self._dyn is not None:
            self._dyn.set_state(pig)
            self._publish()
