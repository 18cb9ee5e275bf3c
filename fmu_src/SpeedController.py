"""SpeedController: the PI bypass-valve law of ``pig_model.control`` as an FMI 2.0 co-simulation slave.

Thin wiring only. Co-simulated with PigTransit: it takes the PIG's ``speed``
and a ``target_speed``, and gives the PIG its ``bypass_diameter``. Each
``fmi2DoStep`` applies one controller update over the step with the inputs
held from its start; at initialisation the output is already the law's for
the start value of ``speed`` (``PIController.start``: the proportional part,
no integral), so the PIG's first step holds it. Units are in the
descriptions' trailing brackets (see ``build_fmu.py``). Refusals as in
PigTransit: a bad parameter is logged at initialisation
(``fmi2ExitInitializationMode`` fails) and every step is discarded; an input
that is NaN or outside ``BOUNDS`` discards the step and keeps the state.
"""

from collections.abc import Mapping
from typing import ClassVar

from pythonfmu import Fmi2Slave
from pythonfmu.default_experiment import DefaultExperiment

from pig_transit_fmu import fmu_support
from pig_transit_fmu.fmu_support import CONT, FIX, IN, OUT, PAR, fmi_slave, real

fmu_support.forget_stale("pig_model")  # before importing it: see forget_stale

from pig_model import __version__, limits, parameters
from pig_model.control import PIController


@fmi_slave
class SpeedController(Fmi2Slave):
    """PI speed controller of an active bypass valve, reverse acting, with anti-windup and valve limits."""

    description = ("PI speed controller for a bypass PIG's active valve: bypass diameter from the speed "
                   "error, clamped to the valve limits, integral clamped at the limits (anti-windup)")
    version = __version__
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=600.0, step_size=1.0)

    BOUNDS: ClassVar[Mapping] = limits.SPEED_CONTROLLER  # (min, max), refused outside; our assumptions there

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.speed = 0.0
        self.target_speed = 2.0
        self.kp = parameters.CONTROLLER_KP
        self.ki = parameters.CONTROLLER_KI
        self.d_min = parameters.VALVE_D_MIN
        self.d_max = parameters.VALVE_D_MAX
        self.d_initial = parameters.VALVE_D_INITIAL
        self.bypass_diameter = self.d_initial
        self._pi = None

        real(self, "speed", IN, CONT, "measured PIG speed [m/s]")
        real(self, "target_speed", IN, CONT, "speed set-point [m/s]")
        real(self, "kp", PAR, FIX, "proportional gain: bypass diameter per speed error, m per m/s [s]")
        real(self, "ki", PAR, FIX, "integral gain: bypass diameter per distance of speed error, m per m [1]")
        real(self, "d_min", PAR, FIX, "smallest valve opening, the closed limit [m]")
        real(self, "d_max", PAR, FIX, "largest valve opening, the open limit [m]")
        real(self, "d_initial", PAR, FIX, "the law's bias: valve opening at no speed error and no integral [m]")
        real(self, "bypass_diameter", OUT, CONT, "commanded bypass-hole diameter [m]")
        fmu_support.ready(self, **kwargs)

    def _build(self):
        return PIController(self.target_speed, self.kp, self.ki, self.d_min, self.d_max, self.d_initial)

    def _start(self, pi):
        self._pi = pi
        self.bypass_diameter = pi.start(self.speed)

    do_step = fmu_support.do_step  # fmi2DoStep itself, without a frame of its own

    def _advance(self, current_time, step_size):
        self._pi.set_point = self.target_speed
        self.bypass_diameter = self._pi.update(self.speed, step_size)

    def _model_state(self):
        return {"integral": self._pi.integral, "output": self._pi.output}

    def _restore(self, state):
        self._pi.integral, self._pi.output = state["integral"], state["output"]
        self.bypass_diameter = self._pi.output
