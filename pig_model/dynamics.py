"""Time-domain PIG dynamics with Coulomb stick-slip.

Equation of motion (study, doi 10.1177/0020294020947123, "Physics context":
Nieckele, Braga and Azevedo 2000; Nguyen et al. 2001)::

    m dv/dt = F_drive(d, U - v) - sign(v) f(d, U - v) - m g sin(alpha),
    dx/dt   = v,

with ``F_drive`` and the kinetic friction ``f = mu_k (N1 + N2)`` from a
:class:`~pig_model.forcemap.ForceMap`. At rest the seal holds the PIG while
the net applied force ``P = F_drive(d, U) - m g sin(alpha)`` stays within the
static friction ``f_s = mu_s (N1 + N2)``; when ``|P| > f_s`` it breaks out in
the direction of ``P`` (forwards or backwards) with kinetic friction. A moving
PIG that decelerates to ``v = 0`` stops there (the crossing is located to
1e-9 m/s) and the stick test is made again, so it never chatters around
``v = 0``. Friction always opposes the velocity.

Inputs are held constant over a call of :meth:`PigDynamics.advance` (zero-
order hold, as a co-simulation master gives them). Inside, the stiff
velocity equation (time constant ~10 ms against the master's 0.01-10 s
steps) is integrated by the adaptive L-stable Rosenbrock pair of
:mod:`pig_model.solver`, and the position by the trapezoidal rule, so the
result does not depend on the communication step. Two exact shortcuts
spare the integrator on long steps: with the same inputs as the last step
and the PIG on its equilibrium (or held), only the position moves; and a
moving PIG whose inputs changed, on a step many time constants long, jumps
to its new equilibrium speed with the distance of the relaxation integrated
in ``v`` (:meth:`PigDynamics._relax`). At ``x = pipe_length`` (the receiver)
the PIG stops and ``arrived`` becomes true; it is then in the receiver trap,
out of the flow, so its forces and pressure drop are zero; later calls
change nothing. At ``x = 0`` (the launcher) a PIG that reverse flow pushes
back is held by the launcher's closure: it stops there, counts as ``stuck``
and ``at_launcher`` is true while the push lasts. ``clamped`` reports only
states the integrator accepted (not its rejected trial steps).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .checks import check_number
from .forcemap import ForceMap
from .forces import GRAVITY
from .parameters import FRICTION_COEFFICIENT, PIG_MASS, PIPE_LENGTH, SEAL_CONTACT_FORCE, STATIC_FRICTION_COEFFICIENT
from .solver import next_step_size, ros23_step

__all__ = ["PigParameters", "PigDynamics", "STATIC_FRICTION_COEFFICIENT", "check_inputs"]



_HALF_PI = math.pi / 2
_GAUSS3 = ((-math.sqrt(0.6), 5.0 / 9.0), (0.0, 8.0 / 9.0), (math.sqrt(0.6), 5.0 / 9.0))
"""3-point Gauss-Legendre nodes and weights on [-1, 1]."""


@dataclass(frozen=True)
class PigParameters:
    """PIG and line parameters; validated on construction.

    Parameters
    ----------
    mass : float
        PIG mass [kg], > 0.
    friction_coefficient : float
        Kinetic seal/wall coefficient ``mu_k`` [1], > 0 (doi 10.1177/0020294020947123, "Friction": 0.5).
    static_friction_coefficient : float
        Break-out coefficient ``mu_s`` [1], ``>= mu_k``.
    seal_contact_force : float
        Seal wall contact force ``N2`` [N], >= 0 (doi 10.1177/0020294020947123, "Friction": 4.8e4 N).
    pipe_length : float
        Receiver position [m], > 0.
    initial_position : float
        Launch position [m], ``0 <= x0 < pipe_length``.
    initial_speed : float
        Launch speed [m/s], finite.

    Raises
    ------
    ValueError
        Naming the parameter, its value and the allowed range.
    """

    mass: float = PIG_MASS
    friction_coefficient: float = FRICTION_COEFFICIENT
    static_friction_coefficient: float = STATIC_FRICTION_COEFFICIENT
    seal_contact_force: float = SEAL_CONTACT_FORCE
    pipe_length: float = PIPE_LENGTH
    initial_position: float = 0.0
    initial_speed: float = 0.0

    def __post_init__(self) -> None:
        check_number("pig_mass", self.mass, "kg", low=0.0, low_open=True)
        check_number("friction_coefficient", self.friction_coefficient, "", low=0.0, low_open=True)
        check_number("static_friction_coefficient", self.static_friction_coefficient, "",
                low=self.friction_coefficient)
        check_number("seal_contact_force", self.seal_contact_force, "N", low=0.0)
        check_number("pipe_length", self.pipe_length, "m", low=0.0, low_open=True)
        check_number("initial_position", self.initial_position, "m", low=0.0)
        if self.initial_position >= self.pipe_length:
            raise ValueError(f"initial_position = {self.initial_position!r} m: must be below "
                             f"pipe_length = {self.pipe_length!r} m")
        check_number("initial_speed", self.initial_speed, "m/s")


def check_inputs(fluid_velocity: float, bypass_diameter: float, inclination: float,
                 pipe_diameter: float) -> None:
    """Raise ``ValueError`` naming the input unless all inputs are usable.

    ``fluid_velocity`` [m/s] finite; ``bypass_diameter`` [m] in
    ``(0, pipe_diameter)``; ``inclination`` [rad] in ``[-pi/2, pi/2]``.
    """
    if (fluid_velocity - fluid_velocity == 0.0 and 0.0 < bypass_diameter < pipe_diameter
            and -_HALF_PI <= inclination <= _HALF_PI):
        return  # the common case, without building messages (NaN and inf fail the first test)
    check_number("fluid_velocity", fluid_velocity, "m/s")
    d = check_number("bypass_diameter", bypass_diameter, "m", low=0.0, low_open=True)
    if d >= pipe_diameter:
        raise ValueError(f"bypass_diameter = {d!r} m: must be below the pipe diameter {pipe_diameter!r} m")
    check_number("inclination", inclination, "rad", low=-math.pi / 2, high=math.pi / 2)


class PigDynamics:
    """State of one PIG and its time stepping.

    Parameters
    ----------
    fmap : ForceMap
        Force map at the fluid density; ``mu_k`` and ``N2`` are taken from
        ``params`` (the map is copied, the caller's is left alone).
    params : PigParameters
        Parameters.
    rtol, atol : float
        Relative and absolute [m/s] tolerance on the speed per sub-step.

    Attributes
    ----------
    position [m], speed [m/s], acceleration [m/s2], driving_force [N],
    friction_force [N] (magnitude; at rest the static reaction), pressure_drop
    [Pa], stuck, arrived, arrival_time [s] (NaN until arrival), clamped (the
    map was left during the last call).
    """

    STATE = ("position", "speed", "acceleration", "driving_force", "friction_force", "pressure_drop",
             "stuck", "arrived", "arrival_time", "clamped", "at_launcher", "substep", "_key")
    SAME_INPUT = 1e-12
    """Relative change of an input [1] below which a step counts as having the same inputs."""
    STEADY = 1e-12
    """``|acceleration| * step`` [m/s] below which the PIG counts as at rest on its equilibrium."""

    def __init__(self, fmap: ForceMap, params: PigParameters, rtol: float = 1e-8, atol: float = 1e-8):
        self.params = params
        self.map = fmap.copy(friction_coefficient=params.friction_coefficient,
                             seal_contact_force=params.seal_contact_force)
        self.rtol = rtol
        self.atol = atol
        self._m = params.mass
        self._static_ratio = params.static_friction_coefficient / params.friction_coefficient
        self.position = params.initial_position
        self.speed = params.initial_speed
        self.acceleration = 0.0
        self.driving_force = 0.0
        self.friction_force = 0.0
        self.pressure_drop = 0.0
        self.stuck = False
        self.arrived = False
        self.arrival_time = math.nan
        self.clamped = False
        self._trial_clamped = False
        self.at_launcher = False
        self.substep = 1e-3
        self._key = None  # inputs (U, d, alpha) of the last full evaluation

    # -- state --------------------------------------------------------------
    def get_state(self) -> dict:
        """All the state that evolves, as a dict of plain floats and bools."""
        return {k: getattr(self, k) for k in self.STATE}

    def set_state(self, state: dict) -> None:
        """Restore a state from :meth:`get_state`."""
        for k in self.STATE:
            setattr(self, k, state[k])
        if self._key is not None:
            self._key = tuple(self._key)  # a serialised state holds a list

    # -- physics --------------------------------------------------------------
    def _rhs(self, d, u, weight, direction):
        """``fun(v) -> (dv/dt, d(dv/dt)/dv)`` for motion in ``direction`` (+1 or -1)."""
        ev = self.map.evaluate_slopes
        inv_m = 1.0 / self._m

        def fun(v):
            F, f, _, dF, df, clamped = ev(d, u - v)
            if clamped:
                self._trial_clamped = True  # counts only if the trial step is accepted
            return (F - direction * f - weight) * inv_m, (direction * df - dF) * inv_m

        return fun

    RELAX_DECAYS = 40.0
    """Minimum ``step * |dA/dv|`` [1] for :meth:`_relax`: the transient decays by e^-40 within the step."""

    def _relax(self, step, u, d, weight, inclination, x, v, L) -> bool:
        """Advance a moving PIG by the exact relaxation to its equilibrium, if that is valid here.

        For the scalar autonomous equation ``dv/dt = A(v)`` (inputs held), ``v`` moves
        monotonically to the nearest root ``v*`` of ``A``; if the step is many time
        constants long, ``v(t_end) = v*`` to round-off, and the distance covered is
        ``v* h + int_0^inf (v - v*) dt = v* h + int_{v0}^{v*} (v - v*) / A(v) dv`` (since
        ``dt = dv / A``), the last integral by 3-point Gauss-Legendre in ``v``. Used only
        when ``v*`` is found by Newton within 6 iterations, the PIG keeps its direction,
        the deviation is below 5 % of ``|v*|``, the equilibrium is stable with
        ``step |A'| >= RELAX_DECAYS`` at both ends, and the receiver is not reached.
        Returns False (nothing changed) otherwise; the adaptive integrator then runs.
        """
        direction = 1.0 if v > 0.0 else -1.0
        fun = self._rhs(d, u, weight, direction)
        a0, j0 = fun(v)
        if not (j0 < 0.0 and step * -j0 >= self.RELAX_DECAYS):
            return False
        vs, a, j = v, a0, j0
        for _ in range(6):
            vs = vs - a / j
            a, j = fun(vs)
            if not j < 0.0:
                return False
            if abs(a / j) <= 1e-13 * (abs(vs) + 1e-3):
                break
        else:
            return False
        dv = vs - v
        if direction * vs <= 1e-3 or abs(dv) > 0.05 * abs(vs) or step * -j < self.RELAX_DECAYS:
            return False
        if a0 * dv < 0.0:  # A(v0) must point towards v*
            return False
        extra = 0.0
        if dv != 0.0:
            for node, weight_q in _GAUSS3:
                vn = v + (0.5 + 0.5 * node) * dv
                an = fun(vn)[0]
                if an * dv <= 0.0:  # another root between v0 and v*: not a clean relaxation
                    return False
                extra += weight_q * (vn - vs) / an
            extra *= 0.5 * dv
        x_new = x + vs * step + extra
        if not (0.0 <= x_new < L):
            return False
        self.position, self.speed = x_new, vs
        self.update_outputs(u, d, inclination)
        self._key = (u, d, inclination)
        return True

    def update_outputs(self, fluid_velocity: float, bypass_diameter: float, inclination: float) -> None:
        """Forces, acceleration and the stick state at the current state and inputs."""
        u, d = fluid_velocity, bypass_diameter
        weight = self._m * GRAVITY * math.sin(inclination)
        v = self.speed
        F, f, dp, clamped = self.map.evaluate(d, u - v)
        self.clamped = self.clamped or clamped
        self.driving_force = F
        self.pressure_drop = dp
        self.at_launcher = False
        if self.arrived:  # in the receiver trap, out of the flow path: no forces, no pressure drop
            self.driving_force = self.pressure_drop = 0.0
            self.acceleration = 0.0
            self.friction_force = 0.0
            self.stuck = False
        elif v == 0.0:
            P = F - weight
            self.at_launcher = P < 0.0 and self.position <= 0.0
            if abs(P) <= self._static_ratio * f or self.at_launcher:
                self.stuck = True
                self.acceleration = 0.0
                self.friction_force = min(abs(P), self._static_ratio * f)  # the launcher holds the rest
            else:
                self.stuck = False
                self.friction_force = f
                self.acceleration = (P - math.copysign(f, P)) / self._m
        else:
            self.stuck = False
            self.friction_force = f
            self.acceleration = (F - math.copysign(f, v) - weight) / self._m

    def advance(self, time: float, step: float, fluid_velocity: float, bypass_diameter: float,
                inclination: float) -> None:
        """Integrate from ``time`` [s] over ``step`` [s] with the inputs held constant.

        Parameters
        ----------
        time : float
            Time at the start of the step [s].
        step : float
            Communication step [s], > 0.
        fluid_velocity : float
            ``U`` [m/s].
        bypass_diameter : float
            ``d`` [m].
        inclination : float
            ``alpha`` [rad], positive uphill.
        """
        if self.arrived:
            self.clamped = False
            self.update_outputs(fluid_velocity, bypass_diameter, inclination)
            return
        key = self._key
        if (key is not None and abs(fluid_velocity - key[0]) <= self.SAME_INPUT * (abs(key[0]) + 1e-3)
                and abs(bypass_diameter - key[1]) <= self.SAME_INPUT * key[1]
                and abs(inclination - key[2]) <= self.SAME_INPUT * (abs(key[2]) + 1e-3)):
            # Same inputs as the last full step and already on the equilibrium (or held): the
            # integrator would return the same speed, so only the position moves.
            if self.stuck:
                return
            if abs(self.acceleration) * step <= self.STEADY:
                x_new = self.position + self.speed * step
                if 0.0 <= x_new < self.params.pipe_length:
                    self.position = x_new
                    return
        self.clamped = False
        u, d = fluid_velocity, bypass_diameter
        weight = self._m * GRAVITY * math.sin(inclination)
        L = self.params.pipe_length
        x, v = self.position, self.speed
        if v != 0.0 and self._relax(step, u, d, weight, inclination, x, v, L):
            return
        left = step
        h = self.substep
        fun = None
        direction = 0.0
        vtol = 1e-9  # |v| [m/s] taken as zero when a decelerating PIG stops
        while left > 0.0:
            if v == 0.0:
                F, f, _, clamped = self.map.evaluate(d, u)
                self.clamped = self.clamped or clamped
                P = F - weight
                if abs(P) <= self._static_ratio * f:
                    break  # held by static friction for the rest of the step
                direction = 1.0 if P > 0.0 else -1.0
                fun = self._rhs(d, u, weight, direction)
                a0, jac = fun(0.0)
            elif fun is None or direction * v < 0.0:
                direction = 1.0 if v > 0.0 else -1.0
                fun = self._rhs(d, u, weight, direction)
                a0, jac = fun(v)
            hs = min(h, left)
            self._trial_clamped = False
            v_new, a_new, jac_new, err = ros23_step(fun, v, a0, jac, hs)
            tol = self.atol + self.rtol * max(abs(v), abs(v_new))
            if abs(err) > tol:
                h = next_step_size(hs, err, tol)
                continue
            if v == 0.0:
                if direction * v_new <= 0.0:  # break-out step too long to stay monotone
                    h = 0.5 * hs
                    if h < 1e-12:
                        break
                    continue
            elif direction * v_new < -vtol:  # crossed v = 0: shorten to the secant estimate
                h = hs * v / (v - v_new)
                continue
            elif direction * v_new <= vtol and direction * a_new < 0.0:  # stops here
                x += 0.5 * hs * (v + v_new)
                left -= hs
                v = 0.0
                h = max(hs, 1e-6)
                continue
            self.clamped = self.clamped or self._trial_clamped
            x_new = x + 0.5 * hs * (v + v_new)
            if x_new < 0.0:  # pushed back into the launcher: held there (its closure stops it)
                x, v = 0.0, 0.0
                break
            if x_new >= L:  # reaches the receiver inside this sub-step
                theta = (L - x) / (x_new - x)
                self.arrival_time = time + (step - left) + theta * hs
                x, v = L, 0.0
                self.arrived = True
                break
            x, v = x_new, v_new
            a0, jac = a_new, jac_new
            left -= hs
            h = next_step_size(hs, err, tol)
        self.position, self.speed = x, v
        self.substep = max(min(h, 1e3), 1e-9)
        self.update_outputs(u, d, inclination)
        self._key = (u, d, inclination)
