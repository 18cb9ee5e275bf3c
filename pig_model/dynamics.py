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
in ``v`` (:meth:`PigDynamics.relax`, its quadrature cached per equilibrium).
At ``x = pipe_length`` (the receiver) the PIG stops and ``arrived`` becomes
true; it is then in the receiver trap,
out of the flow, so its forces and pressure drop are zero; later calls
change nothing. At ``x = 0`` (the launcher) a PIG that reverse flow pushes
back is held by the launcher's closure: it stops there, counts as ``stuck``
and ``at_launcher`` is true while the push lasts. ``clamped`` reports only
states the integrator accepted (not its rejected trial steps).

The medium (:meth:`PigDynamics.set_medium`): the local fluid density and
pipe bore rescale the force map by scalar factors (:mod:`pig_model.forcemap`,
"Density scaling", "Bore scaling"), and a contact-friction table
(:mod:`pig_model.contact`) gives the seal's kinetic and static contact
friction at that bore. A change of either is a change of the inputs: the
same-input and equilibrium shortcuts start afresh.
"""

from __future__ import annotations

import math
from bisect import bisect_right
from dataclasses import dataclass

from .checks import check_number
from .contact import ContactFriction
from .forcemap import ForceMap
from .forces import GRAVITY
from .parameters import FRICTION_COEFFICIENT, PIG_MASS, PIPE_LENGTH, SEAL_CONTACT_FORCE, STATIC_FRICTION_COEFFICIENT
from .relaxation import CURVATURE_REACH, Relaxation, equilibrium
from .solver import MIN_STEP, IntegrationError, Segment, integrate
from .state import Stateful

__all__ = ["PigParameters", "PigDynamics", "STATIC_FRICTION_COEFFICIENT", "check_inputs", "motion_accel",
           "motion_cubic_bound", "motion_curvature", "motion_law", "motion_rhs"]

_HALF_PI = math.pi / 2

SAME_INPUT = 1e-12
"""Relative change of an input [1] below which a step counts as having the same inputs."""
INPUT_SCALE_FLOOR = 1e-3
"""Floor of the scale [m/s] or [rad] of ``fluid_velocity`` and ``inclination`` in the same-input test."""
STEADY = 1e-12
"""``|acceleration| * step`` [m/s] below which the PIG counts as at rest on its equilibrium."""
OUTPUT_LINEAR_SPEED = 1e-6
"""Largest speed difference [m/s] over which the outputs are carried linearly from the last
evaluation (relative error ``~ (dv / w)^2``, 1e-12 at a slip of 1 m/s); beyond it they are evaluated."""
HOLD_SHARE = 0.1
"""Share [1] of the speed tolerance ``atol + rtol |v|``: a PIG that :meth:`PigDynamics.hold` keeps is at most
that far from its equilibrium. ``|acceleration| * step <= STEADY`` bounds the speed's change over one step,
not its distance to the equilibrium, ``|acceleration| / |J|``, which grows where ``J`` nears 0 (at a small
slip): a long run of short held steps would otherwise freeze such a PIG off its equilibrium."""
STOP_SPEED = 1e-9
"""``|v|`` [m/s] taken as zero when a decelerating PIG stops (the stop event's location tolerance)."""
STOP_RESTART_STEP = 1e-6
"""Smallest first sub-step [s] after a stop, for the break-out that may follow."""
SUBSTEP_BOUNDS = (1e-9, 1e3)
"""Range [s] of the sub-step remembered between calls as the next call's first trial step."""
MAX_SEGMENTS = 1000
"""Most stop/break-out segments in one call [1]: bounds a PIG chattering at ``v = 0``."""
RTOL = 1e-8
"""Default relative tolerance [1] on the speed per sub-step."""
ATOL = 1e-8
"""Default absolute tolerance [m/s] on the speed per sub-step."""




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


def motion_rhs(fmap: ForceMap, d: float, u: float, weight: float, direction: float, mass: float):
    """The equation of motion for travel in ``direction`` (+1 or -1), as a pure function.

    Returns ``fun(v) -> (dv/dt [m/s2], d(dv/dt)/dv [1/s], clamped, forces)`` at bypass
    diameter ``d`` [m], fluid velocity ``u`` [m/s] and weight component ``weight`` [N];
    ``clamped`` says the map was left at that point, ``forces`` is ``(F_drive [N], friction
    [N], dp [Pa], dF_drive/dw, dfriction/dw [N s/m])`` there.
    """
    ev = fmap.evaluate_slopes
    inv_m = 1.0 / mass

    def fun(v):
        F, f, dp, dF, df, clamped = ev(d, u - v)
        return ((F - direction * f - weight) * inv_m, (direction * df - dF) * inv_m, clamped,
                (F, f, dp, dF, df))

    return fun


def motion_accel(fmap: ForceMap, d: float, u: float, weight: float, direction: float, mass: float, w: float):
    """``fun(v)[0]`` of :func:`motion_rhs` alone, ``v -> dv/dt [m/s2]``, on the map's power-law piece of slip ``w``.

    Valid for slips ``u - v`` up to the next kink (:meth:`~pig_model.forcemap.ForceMap.slip_kinks`)
    either side of ``w`` [m/s]: two powers and no look-up, for the relaxation's quadrature.
    """
    c_f, n_f, c_n, n_n, f2 = fmap.slip_law(d, w)
    inv_m = 1.0 / mass
    rest = direction * f2 + weight

    def accel(v):
        s = u - v
        s = s if s > 0.0 else -s
        return (c_f * s**n_f - direction * c_n * s**n_n - rest) * inv_m

    return accel


def motion_law(law: tuple, face: float, u: float, weight: float, direction: float, mass: float,
               clamped: bool = False):
    """:func:`motion_rhs` on one power-law piece of the map, without a look-up.

    ``law`` is :meth:`~pig_model.forcemap.ForceMap.slip_law` of the piece, ``face`` the face area [m2]
    (:meth:`~pig_model.forcemap.ForceMap.face_area_at`), ``clamped`` the flag to report (the diameter's).
    Valid for slips inside the piece (not on its kinks, not beyond the map), where it gives
    :func:`motion_rhs`'s values to rounding.
    """
    c_f, n_f, c_n, n_n, f2 = law
    inv_m, inv_face = 1.0 / mass, 1.0 / face

    def law(v):
        s = u - v
        a = s if s > 0.0 else -s
        F, N = c_f * a**n_f, c_n * a**n_n
        dF, dN = F * n_f / s, N * n_n / s
        f = N + f2
        return ((F - direction * f - weight) * inv_m, (direction * dN - dF) * inv_m, clamped,
                (F, f, F * inv_face, dF, dN))

    return law


def motion_curvature(law: tuple, w: float, direction: float, mass: float) -> tuple[float, float]:
    """``(d2A/dv2 [1/(m s)], d3A/dv3 [1/m^2])`` of :func:`motion_law`'s ``A = dv/dt`` at slip ``w`` [m/s] (not 0).

    ``|w|^n`` has derivatives ``n (n - 1) |w|^n / w^2`` and ``n (n - 1) (n - 2) |w|^n / w^3`` in ``w``;
    ``v = U - w`` flips the sign of the odd one.
    """
    c_f, n_f, c_n, n_n, _ = law
    a = w if w > 0.0 else -w
    F, N = n_f * (n_f - 1.0) * c_f * a**n_f, direction * n_n * (n_n - 1.0) * c_n * a**n_n
    scale = 1.0 / (mass * w * w)
    return (F - N) * scale, -((n_f - 2.0) * F - (n_n - 2.0) * N) * scale / w


def motion_cubic_bound(law: tuple, w: float, mass: float) -> float:
    """``max |d3A/dv3|`` [1/m^2] of :func:`motion_law`'s ``A`` over the slips within :data:`CURVATURE_REACH` of
    ``|w|`` [m/s] (not 0), for the closed forms on the derivatives (the Lagrange remainder of their Taylor model).

    Each power law's third derivative ``n (n - 1) (n - 2) c |w|^(n - 3)`` is bounded by magnitude (drive and seal
    terms may cancel at ``w``, not over the reach) at the reach's end where ``|w|^(n - 3)`` is largest.
    """
    c_f, n_f, c_n, n_n, _ = law
    a = w if w > 0.0 else -w
    total = 0.0
    for c, n in ((c_f, n_f), (c_n, n_n)):
        end = a * (1.0 - CURVATURE_REACH if n < 3.0 else 1.0 + CURVATURE_REACH)
        total += abs(n * (n - 1.0) * (n - 2.0) * c) * end ** (n - 3.0)
    return total / mass


class PigDynamics(Stateful):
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
    contact : ContactFriction, optional
        Contact friction by bore; default ``mu_k N2`` and ``mu_s N2`` at every bore.

    Attributes
    ----------
    position [m], speed [m/s], acceleration [m/s2], driving_force [N],
    friction_force [N] (magnitude; at rest the static reaction), pressure_drop
    [Pa], stuck, arrived, arrival_time [s] (NaN until arrival), clamped (the
    map was left during the last call).
    """

    STATE = ("position", "speed", "acceleration", "driving_force", "friction_force", "pressure_drop",
             "stuck", "arrived", "arrival_time", "clamped", "at_launcher", "substep", "_key", "_equilibrium",
             "_moved_ev", "_medium", "_slope")
    FINITE = ("position", "speed", "substep")
    SAME_INPUT = SAME_INPUT
    STEADY = STEADY

    def __init__(self, fmap: ForceMap, params: PigParameters, rtol: float = RTOL, atol: float = ATOL,
                 contact: ContactFriction | None = None):
        self.params = params
        self.map = fmap.copy(friction_coefficient=params.friction_coefficient,
                             seal_contact_force=params.seal_contact_force)
        self.contact = contact
        self._base_density = fmap.density
        self._base_bore = fmap.bore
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
        self.at_launcher = False
        self.substep = 1e-3
        self._key = None  # inputs (U, d, alpha) of the last full evaluation
        self._equilibrium = None  # (d, direction, weight, slip at v_eval, fun(v_eval)) of the last Newton
        self._moved_ev = None  # (weight, *_equilibrium[:4], frame speed, ev) of the last moved step's outputs
        self._static_extra = 0.0  # f_cs - (mu_s / mu_k) f_ck of the contact table at the bore [N]
        self._table = None  # cached Relaxation (not state: rebuilt from state)
        self._table_eq = self._table_medium = None  # the _equilibrium and _applied objects it was built for
        self._kinks = self._kinks_key = None  # cached _frame_kinks and their (d, medium)
        self._pieces = None  # cached _piece and its (d, medium)
        self._medium = (0.0, 0.0)  # (density, bore) of the last set_medium; 0: the map's
        self._slope = 0.0  # d(dv/dt)/dv [1/s] at the outputs of a relaxed step; 0: not known (no hold)
        self._configure(0.0, 0.0)
        self._applied = self._medium  # what self.map is configured for (not state: a restore may differ)

    def set_medium(self, density: float, bore: float) -> None:
        """Follow the local fluid density [kg/m3] and pipe bore [m]; 0 keeps the map's (density and bore
        of the map given to the constructor). Scalar factors, cheap for every step.

        Raises
        ------
        ValueError
            Naming the value, for a negative or non-finite density or bore, or a bore the map cannot
            be scaled to (not above its largest bypass diameter).
        """
        a, m = self._applied, self._medium
        if density == a[0] == m[0] and bore == a[1] == m[1]:
            return  # the common case: nothing changed (a NaN fails it and is refused below)
        medium = (density, bore)
        if medium != self._applied:
            self._configure(density, bore)
            self._applied = medium
        if medium != self._medium:
            self._medium = medium
            self._key = self._equilibrium = self._moved_ev = None

    def _configure(self, density: float, bore: float) -> None:
        """Set the map's density and bore and the contact friction at that bore (see :meth:`set_medium`)."""
        p = self.params
        check_number("fluid_density", density, "kg/m3", low=0.0)
        check_number("pipe_inner_diameter", bore, "m", low=0.0)
        n2, extra = p.seal_contact_force, 0.0
        if self.contact is not None:
            kinetic, static = self.contact.at(bore or self._base_bore)
            n2, extra = kinetic / p.friction_coefficient, static - self._static_ratio * kinetic
        self.map.configure(density=density or self._base_density, friction_coefficient=p.friction_coefficient,
                           seal_contact_force=n2, bore=bore or self._base_bore)
        self._static_extra = extra

    # -- physics --------------------------------------------------------------
    def breakout_direction(self, net_force: float, friction: float) -> float:
        """The stick test at rest: 0 if static friction holds ``net_force`` [N], else its sign.

        ``friction`` is the kinetic friction [N]; the static limit is ``mu_s/mu_k`` times it (with a
        contact table: ``mu_s N1 + f_cs``, :mod:`pig_model.contact`).
        """
        if abs(net_force) <= self._static_ratio * friction + self._static_extra:
            return 0.0
        return 1.0 if net_force > 0.0 else -1.0

    def _rhs(self, d, u, weight, direction):
        return motion_rhs(self.map, d, u, weight, direction, self._m)

    def update_outputs(self, fluid_velocity: float, bypass_diameter: float, inclination: float) -> None:
        """Forces, acceleration and the stick state at the current state and inputs."""
        weight = self._m * GRAVITY * math.sin(inclination)
        v = self.speed
        F, f, dp, clamped = self.map.evaluate(bypass_diameter, fluid_velocity - v)
        self.clamped = self.clamped or clamped
        self._slope = 0.0  # not known from this evaluation: the next step does not hold
        self.driving_force, self.pressure_drop = F, dp
        self.stuck = self.at_launcher = False
        self.friction_force = f
        if self.arrived:  # in the receiver trap, out of the flow path: no forces, no pressure drop
            self.driving_force = self.pressure_drop = self.acceleration = self.friction_force = 0.0
        elif v == 0.0:
            P = F - weight
            direction = self.breakout_direction(P, f)
            self.at_launcher = P < 0.0 and self.position <= 0.0
            self.stuck = direction == 0.0 or self.at_launcher
            if self.stuck:  # the launcher holds what static friction does not
                self.friction_force, self.acceleration = min(abs(P), self._static_ratio * f + self._static_extra), 0.0
            else:
                self.acceleration = (P - direction * f) / self._m
        else:
            self.acceleration = (F - math.copysign(f, v) - weight) / self._m

    # -- the steps of advance ----------------------------------------------------
    def hold(self, step: float, fluid_velocity: float, bypass_diameter: float, inclination: float) -> bool:
        """Same inputs as the last full step and on the equilibrium (or held): only the position moves.

        The integrator would change the speed by at most ``|acceleration| * step`` <= ``STEADY``, and the PIG is
        within :data:`HOLD_SHARE` of the speed tolerance of its equilibrium (``|acceleration| / |J|``, ``J`` of the
        last relaxed step's outputs; after an integrated step ``J`` is not known, and the next step is a full one).
        Returns False (nothing changed) otherwise.
        """
        key = self._key  # the same inputs within SAME_INPUT
        if not (key is not None
                and abs(fluid_velocity - key[0]) <= SAME_INPUT * (abs(key[0]) + INPUT_SCALE_FLOOR)
                and abs(bypass_diameter - key[1]) <= SAME_INPUT * key[1]
                and abs(inclination - key[2]) <= SAME_INPUT * (abs(key[2]) + INPUT_SCALE_FLOOR)):
            return False
        if self.stuck:
            return True
        a = abs(self.acceleration)
        if a * step <= STEADY and a <= HOLD_SHARE * (self.atol + self.rtol * abs(self.speed)) * abs(self._slope):
            x_new = self.position + self.speed * step
            if 0.0 <= x_new < self.params.pipe_length:
                self.position = x_new
                return True
        return False

    def relax(self, step: float, u: float, d: float, weight: float, repeat: bool = False) -> bool:
        """A moving PIG takes the exact relaxation of :class:`pig_model.relaxation.Relaxation`, if valid here.

        A changed weight alone (``A`` depends on it additively: it moves by ``-eps``) first tries the cached
        equilibrium's :meth:`~pig_model.relaxation.Relaxation.moved` (no Newton, no new instance), unless the
        inputs ``repeat`` the last step's: then a new equilibrium, on which the next steps can :meth:`hold`
        (the moved root is only within the tolerance). Sets the
        state and the outputs and returns True; returns False (nothing changed but the cached
        equilibrium) if the relaxation does not apply or the receiver is reached.
        """
        v = self.speed
        direction = 1.0 if v > 0.0 else -1.0
        tol = self.atol + self.rtol * abs(v)
        eq, done = self._equilibrium, None
        if not repeat and eq is not None and eq[2] != weight and eq[0] == d and eq[1] == direction:
            eps = (weight - eq[2]) / self._m  # only the weight changed: A moves by -eps
            table = self._table_of(eq)
            done = table.moved(step, v, tol, u, eps)
        if done is None:
            eps, table = 0.0, self._relaxation(u, d, weight, direction)
            done = None if table is None else table.step(step, v, tol, shift=u)
        if done is None or not (0.0 <= self.position + done[1] < self.params.pipe_length):
            return False
        v_end, distance, v_eval, ev = done
        self.position += distance
        self.speed = v_end
        if eps:
            v_eval, ev = self._moved_output(table, u, v_end, weight, eps)
        elif abs(v_end - v_eval) > OUTPUT_LINEAR_SPEED:
            v_eval, ev = v_end, table.fun(v_end - u)
        self._moving_outputs(v_end - v_eval, ev)
        return True

    def _moved_output(self, table, u: float, v_end: float, weight: float, eps: float):
        """``(v_eval, ev)`` for the outputs of a moved step ending at ``v_end`` [m/s]: the last moved step's
        evaluation (state: ``_moved_ev``) if it is at this weight on this equilibrium and within
        :data:`OUTPUT_LINEAR_SPEED`, else a new one (``A`` moves by ``-eps`` [m/s2], its slope does not)."""
        last, eq = self._moved_ev, self._equilibrium
        if (last is not None and last[0] == weight and last[1:5] == eq[:4]
                and abs(v_end - u - last[5]) <= OUTPUT_LINEAR_SPEED):
            return last[5] + u, last[6]
        ev = table.fun(v_end - u)
        ev = (ev[0] - eps, *ev[1:])
        self._moved_ev = (weight, *eq[:4], v_end - u, ev)
        return v_end, ev

    def _relaxation(self, u: float, d: float, weight: float, direction: float):
        """The :class:`~pig_model.relaxation.Relaxation` towards the equilibrium at these inputs, or ``None``.

        A new one needs Newton (:func:`~pig_model.relaxation.equilibrium`), from the cached equilibrium's
        slip if only the weight changed (``A`` depends on it additively).
        """
        eq, law_fun = self._equilibrium, None
        if eq is None or eq[0] != d or eq[1] != direction or eq[2] != weight:
            root, law_fun = self._newton(u, d, weight, direction)
            if root is None:
                return None
            eq = self._equilibrium = (d, direction, weight, -root[1], root[2])
        return self._table_of(eq, law_fun)

    def _table_of(self, eq: tuple, law_fun=None):
        """The :class:`~pig_model.relaxation.Relaxation` of the equilibrium ``eq`` (``_equilibrium``'s form).

        In the fluid's frame (speeds ``v - U``) the motion depends on ``U`` only through the slip, so
        one instance serves every ``U`` at the same ``d``, direction, weight and medium: it is cached,
        built from the cached equilibrium alone (state, so a restored state builds the same one): kept while
        ``eq`` and the medium are the same objects (a new equilibrium or medium is a new tuple).
        ``law_fun`` is its :func:`motion_law` if known.
        """
        if eq is not self._table_eq or self._applied is not self._table_medium:
            d, direction, weight, w, ev = eq
            fmap, m = self.map, self._m
            root = (-w - ev[0] / ev[1], -w, ev)
            _, lo, hi, law, face = self._piece(d, root[0])
            law_fun = law_fun or motion_law(law, face, 0.0, weight, direction, m, ev[2])
            curvature = (motion_curvature(law, w, direction, m)[0], motion_cubic_bound(law, w, m))
            self._table = Relaxation(law_fun, root, direction, self._frame_kinks(d), 0.0,
                                     lambda v1, v2: motion_accel(fmap, d, 0.0, weight, direction, m, -0.5 * (v1 + v2)),
                                     curvature=curvature, clear=(hi, lo))
            self._table_eq, self._table_medium = eq, self._applied  # after the build: a failed one is not kept
        return self._table

    def _newton(self, u: float, d: float, weight: float, direction: float):
        """``(root, law_fun)``: the equilibrium ``(v*, v_eval, fun(v_eval))`` in the fluid's frame (:func:`equilibrium`;
        ``None`` if none) and the :func:`motion_law` it was found on (``None`` if it took the look-ups).

        From the cached equilibrium's slip if only the weight changed (``A`` depends on it additively),
        on the power law of its piece while the root stays inside that piece.
        """
        eq, m = self._equilibrium, self._m
        if eq is not None and eq[0] == d and eq[1] == direction:
            e, v = eq[4], -eq[3]
            guess = (v, ((e[0] * m + eq[2] - weight) / m, e[1], e[2], e[3]))
            _, lo, hi, law, face = self._piece(d, v)
            law_fun = motion_law(law, face, 0.0, weight, direction, m, e[2])
            root = equilibrium(law_fun, *guess, 0.0)
            if root is not None and lo < root[0] < hi and lo < root[1] < hi:
                return root, law_fun
        else:
            v = self.speed - u
            guess = None
        fun = motion_rhs(self.map, d, 0.0, weight, direction, m)
        return equilibrium(fun, *(guess or (v, fun(v))), 0.0), None

    def _piece(self, d: float, v: float) -> tuple:
        """``(key, lo, hi, law, face)``: the power-law piece of the map at ``d`` [m] holding frame speed ``v``
        [m/s] (between the kinks ``lo`` and ``hi`` [m/s]), its :meth:`~pig_model.forcemap.ForceMap.slip_law` and
        face area [m2]; cached while it holds ``v`` at the same ``d`` and medium (``key``)."""
        piece = self._pieces
        if piece is None or not piece[1] < v < piece[2] or piece[0] != (d, self._applied):
            kinks = self._frame_kinks(d)
            i = bisect_right(kinks, v)
            lo, hi = kinks[i - 1] if i else -math.inf, kinks[i] if i < len(kinks) else math.inf
            # the law of the piece's middle cell whatever v: the cells' laws between kinks agree only to
            # KINK, and a law depending on the first v looked up would make the steps depend on history
            # (a restored state, not holding this cache, would continue on other last bits)
            at = 0.5 * (lo + hi) if lo > -math.inf and hi < math.inf else v
            piece = self._pieces = ((d, self._applied), lo, hi, self.map.slip_law(d, -at), self.map.face_area_at(d))
        return piece

    def _frame_kinks(self, d: float) -> list[float]:
        """The map's kinks at ``d`` [m] as ascending speeds in the fluid's frame, ``-w`` [m/s]; cached per medium."""
        if self._kinks_key != (d, self._applied):
            self._kinks = [-w for w in reversed(self.map.slip_kinks(d))]
            self._kinks_key = (d, self._applied)
        return self._kinks

    def _moving_outputs(self, dv: float, ev: tuple) -> None:
        """Outputs of a moving PIG from an evaluation ``ev`` at ``speed - dv`` (linear in ``dv``).

        ``|dv| <= OUTPUT_LINEAR_SPEED``: the neglected term is ``~ (dv / w)^2`` relative.
        """
        a, j, clamped, (F, f, dp, dF, df) = ev
        F_end = F - dF * dv  # w = U - v
        self.driving_force = F_end
        self.friction_force = f - df * dv
        self.pressure_drop = dp * (F_end / F) if F != 0.0 else dp  # dp = F / face at fixed d
        self.acceleration = a + j * dv
        self._slope = j
        self.clamped = self.clamped or clamped
        self.stuck = self.at_launcher = False

    def integrate(self, time: float, step: float, u: float, d: float, weight: float) -> None:
        """Adaptive integration over the step, segment by segment between stops and break-outs.

        Each segment is one :func:`pig_model.solver.integrate` call in one direction of
        travel; :meth:`events` applies how it ended. The position is its trapezoidal quadrature.
        """
        left, h = step, self.substep
        for _ in range(MAX_SEGMENTS):
            v = self.speed
            if v == 0.0:
                F, f, _, clamped = self.map.evaluate(d, u)
                self.clamped = self.clamped or clamped
                direction = self.breakout_direction(F - weight, f)
                if direction == 0.0:
                    break  # held by static friction for the rest of the step
            else:
                direction = 1.0 if v > 0.0 else -1.0
            seg = integrate(self._rhs(d, u, weight, direction), v, left, h, self.rtol, self.atol,
                            direction=direction, zero_tol=STOP_SPEED,
                            limits=(-self.position, self.params.pipe_length - self.position))
            h = self.events(seg, time + step - left)
            left -= seg.elapsed
            if seg.event in (None, "stall", "low", "high") or left <= MIN_STEP:
                break
        else:
            raise IntegrationError(f"more than {MAX_SEGMENTS} stops and break-outs in one step of {step!r} s")
        self.substep = max(min(h, SUBSTEP_BOUNDS[1]), SUBSTEP_BOUNDS[0])

    def events(self, seg: Segment, start: float) -> float:
        """Apply the end of a segment that began at time ``start`` [s]; returns the next trial step [s].

        "high" is the arrival at the receiver (``x = pipe_length``, at rest, ``arrived``);
        "low" a PIG pushed back into the launcher (held at ``x = 0`` for the rest of the step);
        a "stop" leaves the PIG at ``v = 0`` for the stick test of the next segment.
        """
        self.clamped = self.clamped or seg.flag
        self.position += seg.quadrature
        self.speed = seg.y
        if seg.event == "high":
            self.arrival_time = start + seg.elapsed
            self.position, self.speed = self.params.pipe_length, 0.0
            self.arrived = True
        elif seg.event == "low":
            self.position, self.speed = 0.0, 0.0
        elif seg.event == "stop":
            return max(seg.h, STOP_RESTART_STEP)
        return seg.h

    def advance(self, time: float, step: float, fluid_velocity: float, bypass_diameter: float,
                inclination: float) -> None:
        """Integrate from ``time`` [s] over ``step`` [s] with the inputs held constant.

        In order: :meth:`hold` (same inputs, on the equilibrium), :meth:`relax` (exact
        relaxation of a moving PIG), else :meth:`integrate` (adaptive, with :meth:`events`).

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

        Raises
        ------
        ValueError
            If the state is not finite (a corrupt restored state).
        IntegrationError
            If the integration cannot progress (inputs far outside the physical range).
        """
        x, v = self.position, self.speed
        if not (x - x == 0.0 and v - v == 0.0):
            self.check_state()
        if self.arrived:
            self.clamped = False
            self.update_outputs(fluid_velocity, bypass_diameter, inclination)
            return
        if self.hold(step, fluid_velocity, bypass_diameter, inclination):
            return
        self.clamped = False
        u, d = fluid_velocity, bypass_diameter
        weight = self._m * GRAVITY * math.sin(inclination)
        key = (u, d, inclination)
        repeat, self._key = self._key == key, key
        if v != 0.0 and self.relax(step, u, d, weight, repeat):
            return
        self.integrate(time, step, u, d, weight)
        self.update_outputs(u, d, inclination)
