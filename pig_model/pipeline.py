"""Rigid-column flow in a full liquid line, with a pump or a prescribed flow.

Momentum balance of the whole, incompressible liquid column (the standard
"rigid column" or lumped-inertia model of transient pipe flow; Wylie and
Streeter, *Fluid Transients in Systems*, 1993, ch. 1), for the volume flow
``Q`` [m3/s] common to all segments ``i`` of length ``L_i`` and bore ``D_i``::

    I dQ/dt = p_in - p_out - rho g (z_L - z_0) - sum_i f_i (L_i/D_i) rho Q|Q| / (2 A_i^2) - dp_pig

with the inertance ``I = rho sum_i L_i / A_i``, the Darcy friction factor
``f_i = f(Re_i, eps/D_i)`` from ``fluids.friction.friction_factor``
(Clamond's solution of Colebrook; laminar 64/Re below transition) and the
PIG's pressure difference ``dp_pig`` as an extra loss.

Inlet: either a pump, ``p_in = p_suction + rho g H(Q)``, ``H = H0 - k Q|Q|``,
and ``Q`` follows the balance; or a prescribed schedule ``Q(t)`` (linear
between points), and ``p_in`` follows from the balance. The line must stay
full (no slack flow over a ridge); that is not checked.
"""

from __future__ import annotations

import math
from bisect import bisect_right
from dataclasses import dataclass, field
from pathlib import Path

from fluids.friction import LAMINAR_TRANSITION_PIPE, friction_factor
from fluids.numerics import brenth

from .checks import check_number
from .forces import GRAVITY
from .geometry import circle_area
from .limits import MAX_FLOW_RATE
from .profile import PipelineProfile
from .schedule import check_schedule_points, point_name, read_schedule_columns
from .solver import exponential_euler_step, integrate
from .state import Stateful
from .tables import row_name

__all__ = ["Pump", "FlowSchedule", "PipelineFlow", "load_schedule", "ScheduleError"]


_LN10 = math.log(10.0)

SAME_INPUT = 1e-12
"""Relative change of ``dp_pig`` [1] below which a step counts as having the same input."""
PRESSURE_SCALE_FLOOR = 1.0
"""Floor of the scale [Pa] of ``dp_pig`` in the same-input test."""
STEADY = 1e-12
"""``|dQ/dt| * step`` relative to ``|Q| + FLOW_SCALE_FLOOR`` [1] below which the flow is at its operating point."""
FLOW_SCALE_FLOOR = 1e-3
"""Floor of the flow scale [m3/s] in the steady test."""
RTOL = 1e-10
"""Relative tolerance [1] on the flow per sub-step."""
ATOL = 1e-10
"""Absolute tolerance [m3/s] on the flow per sub-step."""
EXPONENTIAL_SHARE = 0.1
"""Share [1] of the per-step tolerance the exponential Euler step's error estimate may use: its
errors add up step after step, where the Rosenbrock pair's estimate bounds a far smaller actual error."""
EXPONENTIAL_MAX_DECAY = 0.1
"""Largest ``step |J|`` [1] for the exponential Euler step: its ``h^3`` error estimate assumes ``|J h| << 1``."""
SUBSTEP_BOUNDS = (1e-6, 1e4)
"""Range [s] of the sub-step remembered between calls as the next call's first trial step."""
RIDE_RADIUS = 1e-3
"""Largest ``|Q - Q_a| / Q_a`` [1] a ride may reach from its anchor ``Q_a``: the interval over which
:meth:`PipelineFlow._curvature_bound` bounds the curvature of ``dQ/dt``."""


_NO_RIDE_MODEL = (None,)
"""The rides' constants before they are computed for an anchor and a step (``PipelineFlow._ride_model_for``)."""


class ScheduleError(ValueError):
    """A flow schedule is malformed."""


@dataclass(frozen=True)
class Pump:
    """Pump head curve ``H(Q) = H0 - k Q|Q|``.

    Parameters
    ----------
    shutoff_head : float
        ``H0`` [m], > 0.
    coefficient : float
        ``k`` [s2/m5], >= 0.
    suction_pressure : float
        Pressure at the pump suction [Pa].
    """

    shutoff_head: float
    coefficient: float
    suction_pressure: float = 0.0

    def __post_init__(self) -> None:
        check_number("pump_head", self.shutoff_head, "m", low=0.0, low_open=True)
        check_number("pump_coefficient", self.coefficient, "s2/m5", low=0.0)
        check_number("suction_pressure", self.suction_pressure, "Pa")

    def head(self, q: float) -> float:
        """Pump head [m] at flow ``q`` [m3/s]."""
        return self.shutoff_head - self.coefficient * q * abs(q)

    def head_slope(self, q: float) -> float:
        """``dH/dQ`` [s/m2]."""
        return -2.0 * self.coefficient * abs(q)


@dataclass(frozen=True)
class FlowSchedule:
    """Prescribed volume flow against time, linear between points, held after the last.

    Parameters
    ----------
    time : tuple of float
        Times [s], strictly ascending.
    flow_rate : tuple of float
        Flow [m3/s] at those times.
    source : str, optional
        The file it was read from, for the messages ("" : given in code).
    lines : tuple of int, optional
        The file line of each point, for the messages.
    """

    time: tuple
    flow_rate: tuple
    source: str = field(default="", compare=False, repr=False)
    lines: tuple = field(default=(), compare=False, repr=False)

    def __post_init__(self) -> None:
        what = f"flow_schedule file {self.source}" if self.source else "flow schedule"
        check_schedule_points(what, "flow_rate", "m3/s", self.time, self.flow_rate, -MAX_FLOW_RATE,
                              MAX_FLOW_RATE, error=ScheduleError, lines=self.lines)
        for k in range(1, len(self.time)):
            t, q = self.time[k], self.flow_rate[k]
            if not math.isfinite((q - self.flow_rate[k - 1]) / (t - self.time[k - 1])):
                raise ScheduleError(f"{point_name(what, k, self.lines)}: the ramp from "
                                    f"{row_name(k - 1, self.lines, 'point')} over {t - self.time[k - 1]!r} s is too "
                                    "steep (its dQ/dt overflows)")

    def at(self, t: float) -> tuple[float, float]:
        """``(Q [m3/s], dQ/dt [m3/s2])`` at time ``t`` [s]."""
        T, Q = self.time, self.flow_rate
        if t <= T[0] or len(T) == 1:
            return Q[0], 0.0
        if t >= T[-1]:
            return Q[-1], 0.0
        k = bisect_right(T, t) - 1
        slope = (Q[k + 1] - Q[k]) / (T[k + 1] - T[k])
        return Q[k] + slope * (t - T[k]), slope


def load_schedule(path: str | Path) -> FlowSchedule:
    """Read a schedule CSV with columns ``time [s]`` and ``flow_rate [m3/s]``.

    Raises
    ------
    ScheduleError
        Naming the file and the problem.
    """
    t, q, lines = read_schedule_columns(path, "flow_rate", "m3/s", ScheduleError, "flow_schedule")
    return FlowSchedule(t, q, source=str(path), lines=lines)


class PipelineFlow(Stateful):
    """State and time stepping of the line flow.

    Parameters
    ----------
    profile : PipelineProfile
        Elevation and bore along the line.
    density : float
        Liquid density [kg/m3], > 0.
    viscosity : float
        Dynamic viscosity [Pa s], > 0.
    roughness : float
        Wall roughness [m], >= 0.
    receiver_pressure : float
        Pressure at the outlet [Pa].
    pump : Pump, optional
        Inlet pump; exactly one of ``pump`` and ``schedule``.
    schedule : FlowSchedule, optional
        Prescribed inlet flow.
    """

    STATE = ("flow_rate", "inlet_pressure", "substep", "time", "_key", "_rate", "_jac", "_anchor", "_curv", "_spent")
    FINITE = ("flow_rate", "substep")
    SAME_INPUT = SAME_INPUT

    def __init__(self, profile: PipelineProfile, density: float, viscosity: float, roughness: float,
                 receiver_pressure: float, pump: Pump | None = None, schedule: FlowSchedule | None = None):
        check_number("fluid_density", density, "kg/m3", low=0.0, low_open=True)
        check_number("fluid_viscosity", viscosity, "Pa s", low=0.0, low_open=True)
        check_number("wall_roughness", roughness, "m", low=0.0)
        check_number("receiver_pressure", receiver_pressure, "Pa")
        if (pump is None) == (schedule is None):
            raise ValueError("inlet: give exactly one of a pump and a flow schedule")
        self.profile = profile
        self.rho, self.mu, self.eps = float(density), float(viscosity), float(roughness)
        self.p_out = float(receiver_pressure)
        self.pump, self.schedule = pump, schedule
        groups: dict[float, float] = {}
        inertance = 0.0
        for length, bore in profile.segments():
            groups[bore] = groups.get(bore, 0.0) + length
            inertance += length / circle_area(bore)
        self.inertance = self.rho * inertance  # [kg/m4]
        # per bore: (Re per unit Q, eps/D, loss factor rho L / (2 D A^2))
        self._groups = [(self.rho * bore / (self.mu * circle_area(bore)), self.eps / bore,
                         self.rho * length / (2.0 * bore * circle_area(bore) ** 2))
                        for bore, length in groups.items()]
        self.static_head = self.rho * GRAVITY * (profile.elevation[-1] - profile.elevation[0])
        self.time = 0.0
        self.flow_rate = 0.0
        self.inlet_pressure = 0.0
        self.substep = 1.0
        # _key None: no pump-mode step yet, and _rate, _jac mean nothing; they are finite all the same
        # (0.0), since a restored state holding NaN or inf is refused as corrupt (fmu_support)
        self._key = None  # dp_pig of the last full pump-mode step [Pa]
        self._rate = 0.0  # dQ/dt at the end of that step [m3/s2]
        self._jac = 0.0  # d(dQ/dt)/dQ there [1/s]
        self._anchor = 0.0  # the flow of that evaluation [m3/s], the rides' anchor (see _ride_model_for)
        self._curv = 0.0  # bound on |d2(dQ/dt)/dQ2| around it [1/(m3 s)]; 0: no ride
        self._spent = 0.0  # the rides' error bound [m3/s] since the anchor
        self._ride_model = _NO_RIDE_MODEL  # the rides' constants at the anchor (_ride_model_for)
        self._held_loss = (None, 0.0)  # (Q [m3/s], friction_loss(Q) [Pa]) of inlet_pressure_for's last call
        # per bore: the flow [m3/s] of the laminar transition (friction_factor's switch)
        self._transitions = tuple(LAMINAR_TRANSITION_PIPE / re_per_q for re_per_q, _, _ in self._groups)
        # the pump's constants, for pump_pressure's arithmetic without attribute chains or calls
        self._rho_g = self.rho * GRAVITY
        if pump is not None:
            self._p_suction, self._h0, self._k = pump.suction_pressure, pump.shutoff_head, pump.coefficient

    # -- physics ------------------------------------------------------------------
    def friction_loss(self, q: float) -> float:
        """Wall friction pressure loss along the whole line at flow ``q`` [m3/s], sign of ``q`` [Pa]."""
        aq = abs(q)
        if aq == 0.0:
            return 0.0
        total = 0.0
        for re_per_q, ed, factor in self._groups:
            total += friction_factor(re_per_q * aq, ed) * factor
        return total * q * aq

    def friction_loss_and_slope(self, q: float) -> tuple[float, float]:
        """:meth:`friction_loss` [Pa] and its slope ``d/dQ`` [Pa s/m3], one friction factor per bore.

        Per bore, ``dp = c f(Re) Q|Q|`` with ``Re ~ |Q|``, so ``d dp/dQ = c |Q| (2 f + Re df/dRe)``.
        Laminar (``f = 64/Re``): ``2 f + Re f' = f``. Turbulent, Colebrook's
        ``1/sqrt(f) = -2 log10(eps/(3.7 D) + 2.51/(Re sqrt(f)))`` (Colebrook 1939, J. ICE 11(4),
        doi:10.1680/ijoti.1939.13150), which Clamond's algorithm solves to round-off
        (Clamond 2009, Ind. Eng. Chem. Res. 48(7), doi:10.1021/ie801626g), differentiated
        implicitly: ``2 f + Re f' = 2 f Re / (Re + K)`` with ``K = 2 * 2.51 / (ln 10 * g)`` and
        ``g = eps/(3.7 D) + 2.51/(Re sqrt(f))``.
        """
        aq = abs(q)
        if aq == 0.0:
            return 0.0, 0.0
        total = slope = 0.0
        for re_per_q, ed, factor in self._groups:
            re = re_per_q * aq
            f = friction_factor(re, ed)
            if re < LAMINAR_TRANSITION_PIPE:
                s = f
            else:
                k = 2.0 * 2.51 / (_LN10 * (ed / 3.7 + 2.51 / (re * math.sqrt(f))))
                s = 2.0 * f * re / (re + k)
            total += f * factor
            slope += s * factor
        return total * q * aq, slope * aq

    def pump_pressure(self, q: float) -> float:
        """The pump's discharge pressure, the inlet pressure [Pa], at flow ``q`` [m3/s]."""
        return self.pump.suction_pressure + self.rho * GRAVITY * self.pump.head(q)

    def driving_pressure(self, q: float) -> float:
        """``p_in - p_out - rho g dz`` [Pa] with the pump at flow ``q`` [m3/s]."""
        return self.pump_pressure(q) - self.p_out - self.static_head

    def steady_flow(self, pig_pressure_drop: float = 0.0) -> float:
        """Steady pump operating point [m3/s]: pump pressure = losses + ``dp_pig`` [Pa].

        Raises
        ------
        ValueError
            If the pump cannot push a forward flow through the line.
        """
        def g(q):
            return self.driving_pressure(q) - self.friction_loss(q) - pig_pressure_drop

        if g(0.0) <= 0.0:
            raise ValueError(f"pump_head = {self.pump.shutoff_head!r} m cannot overcome the receiver "
                             f"pressure, elevation and PIG ({-g(0.0):.4g} Pa short at zero flow)")
        hi = 1.0
        while g(hi) > 0.0:
            hi *= 2.0
        # fluids' pure-Python Brent solver: scipy.optimize would add 0.5 s to the FMU's start-up
        return brenth(g, 0.0, hi, xtol=1e-12, rtol=1e-14)

    def inlet_pressure_for(self, q: float, dqdt: float, pig_pressure_drop: float) -> float:
        """Inlet pressure [Pa] the balance needs for flow ``q`` and ``dQ/dt`` [m3/s2].

        The friction loss of the last ``q`` is kept: a schedule holds its flow over most steps.
        """
        held = self._held_loss
        if q != held[0]:
            held = self._held_loss = (q, self.friction_loss(q))
        p = self.p_out + self.static_head + held[1] + pig_pressure_drop + self.inertance * dqdt
        if not math.isfinite(p):
            raise ValueError(f"inlet pressure {p!r} Pa for the scheduled flow {q!r} m3/s and dQ/dt {dqdt!r} m3/s2: "
                             "not finite (a schedule ramp too steep for the line's inertia)")
        return p

    # -- state ---------------------------------------------------------------------
    def initialise(self, pig_pressure_drop: float = 0.0) -> None:
        """Start at the pump's steady operating point, or at the schedule's first flow."""
        if self.pump is not None:
            self.flow_rate = self.steady_flow(pig_pressure_drop)
            self.inlet_pressure = self.pump_pressure(self.flow_rate)
        else:
            q, dq = self.schedule.at(0.0)
            self.flow_rate = q
            self.inlet_pressure = self.inlet_pressure_for(q, dq, pig_pressure_drop)

    def advance(self, time: float, step: float, pig_pressure_drop: float) -> None:
        """Integrate from ``time`` over ``step`` [s] with ``dp_pig`` [Pa] held constant.

        Under the same load at the operating point nothing changes. Otherwise the step is a ride along the
        linear model at the anchor, if its bound allows (see :meth:`_ride_model_for`), else it is evaluated
        (:meth:`_evaluated_step`).

        Raises
        ------
        ValueError
            If the state is not finite (a corrupt restored state).
        IntegrationError
            If the integration cannot progress (a load far outside the physical range).
        """
        key, q, rate = self._key, self.flow_rate, self._rate  # key None: no pump-mode step yet (nor ever in
        # the schedule mode); steady: the rate at q, within the model's error since the anchor, is negligible
        if (key is not None and abs(pig_pressure_drop - key) <= SAME_INPUT * (abs(key) + PRESSURE_SCALE_FLOOR)
                and (abs(rate) + 0.5 * self._curv * (q - self._anchor) ** 2) * step
                <= STEADY * (abs(q) + FLOW_SCALE_FLOOR)):
            self.time = time + step  # same load, already at the operating point: nothing changes
            return
        c = self._ride_model
        if c[0] != step:  # no rides' constants kept for this anchor and step
            c = self._unkept(time, step, pig_pressure_drop)
            if c is None:
                return
        _, growth, grown, half_m, tol, reach = c
        spent0, qa = self._spent, self._anchor
        a0 = rate - (pig_pressure_drop - key) / self.inertance
        q1 = q + a0 * growth / self._jac
        e0, e1 = q - qa, q1 - qa
        d0, d1 = e0 * e0, e1 * e1
        d2 = d0 if d0 > d1 else d1  # the larger end's (Q - Q_a)^2 [m6/s2]
        spent = spent0 + half_m * d2 * step
        if not (spent <= tol and d2 <= reach):
            self._evaluated_step(time, step, pig_pressure_drop)
            return
        if 2.0 * spent - spent0 > tol:  # the next step, spending as much, would not fit: re-anchor
            a1, jac1, _, _ = self._rhs(pig_pressure_drop)(q1)
            self._anchor_at(q1, a1, jac1, pig_pressure_drop)
        else:
            self.flow_rate, self._rate = q1, a0 * grown
            self._key, self._spent = pig_pressure_drop, spent
            # pump_pressure(q1), the same arithmetic (|q1| = q1: a ride keeps Q within RIDE_RADIUS of Q_a > 0)
            self.inlet_pressure = self._p_suction + self._rho_g * (self._h0 - self._k * q1 * q1)
        self.time = time + step

    def _unkept(self, time: float, step: float, pig_pressure_drop: float) -> tuple | None:
        """Without rides' constants kept for the anchor and the step (:meth:`advance`): take the step from
        ``time`` over ``step`` [s] under ``dp_pig`` [Pa] if no ride can (the schedule mode, or no ride from
        this anchor) and return None, or return the rides' constants computed anew (:meth:`_ride_model_for`).

        Raises
        ------
        ValueError
            If the state is not finite (a corrupt restored state): checked before the constants are computed,
            so a ride on kept constants needs no check (a ride keeps the flow within ``RIDE_RADIUS`` of the anchor).
        """
        if self.schedule is not None:
            q, dq = self.schedule.at(time + step)
            self.inlet_pressure = self.inlet_pressure_for(q, dq, pig_pressure_drop)  # raises before any change
            self.flow_rate = q
            self.time = time + step
            return None
        q = self.flow_rate
        if not (q - q == 0.0 and self.substep > 0.0):
            self.check_state()
        if not self._curv > 0.0:
            self._evaluated_step(time, step, pig_pressure_drop)
            return None
        return self._ride_model_for(step)

    def _evaluated_step(self, time: float, step: float, pig_pressure_drop: float) -> None:
        """The step from ``time`` over ``step`` [s] under ``dp_pig`` [Pa] by the exponential Euler step, or the
        adaptive integrator, from an evaluation at its start; its end becomes the anchor (:meth:`_anchor_at`)."""
        fun = self._rhs(pig_pressure_drop)
        q = self.flow_rate
        if self._key is not None and q != self._anchor:  # after rides the rate at q is the model's: evaluate it
            self._rate, self._jac, _, _ = fun(q)
            self._key = pig_pressure_drop
            self._anchor, self._spent, self._curv = q, 0.0, 0.0  # no ride until the step's end re-anchors
            self._ride_model = _NO_RIDE_MODEL
        q, a, jac = self._exponential_step(fun, q, step, pig_pressure_drop)
        if q is None:
            seg = integrate(fun, self.flow_rate, step, self.substep, RTOL, ATOL)
            q, a, jac = seg.y, seg.a, seg.jac
            self.substep = min(max(seg.h, SUBSTEP_BOUNDS[0]), SUBSTEP_BOUNDS[1])
        self._anchor_at(q, a, jac, pig_pressure_drop)
        self.time = time + step

    def _ride_model_for(self, step: float) -> tuple:
        """The rides' constants at the anchor for ``step`` [s], kept until the anchor or the step changes.

        A ride takes the step along the linear model at the anchor, without a friction factor: from the last
        evaluation at ``Q_a`` (the anchor) ``dQ/dt`` is modelled as ``a_a + J_a (Q - Q_a)`` (the load entering
        additively), which the exponential Euler step integrates exactly over any step. The model's rate is off
        by at most ``M (Q - Q_a)^2 / 2`` (``M``: :meth:`_curvature_bound`), and the true ``dQ/dt`` falls with
        ``Q`` (``J < 0``), so the flow's error is at most that integrated over the steps since the anchor
        (within a step ``Q`` is monotonic: the larger end's ``|Q - Q_a|`` bounds it). The rides go on while this
        sum is within what one exponential step's estimate may use (``EXPONENTIAL_SHARE`` of the tolerance);
        once the next step would exceed it, the flow is evaluated and becomes the anchor. The constants:
        ``(step, e^(J h) - 1, e^(J h), M/2, the rides' tolerance [m3/s], (RIDE_RADIUS Q_a)^2 [m6/s2])``."""
        qa, growth = self._anchor, math.expm1(self._jac * step)
        self._ride_model = (step, growth, 1.0 + growth, 0.5 * self._curv, EXPONENTIAL_SHARE * (ATOL + RTOL * qa),
                            (RIDE_RADIUS * qa) ** 2)
        return self._ride_model

    def set_state(self, state: dict) -> None:
        """Restore a state (see :meth:`Stateful.set_state`); the rides' constants follow from it anew."""
        super().set_state(state)
        self._ride_model = _NO_RIDE_MODEL

    def _anchor_at(self, q: float, a: float, jac: float, pig_pressure_drop: float) -> None:
        """Set the flow ``q`` [m3/s], where ``dQ/dt = a`` [m3/s2] with slope ``jac`` [1/s] was just evaluated
        under ``dp_pig`` [Pa], as the state and as the anchor of the next rides."""
        self.flow_rate, self._rate, self._jac, self._key = q, a, jac, pig_pressure_drop
        self.inlet_pressure = self.pump_pressure(q)
        self._anchor, self._spent, self._ride_model = q, 0.0, _NO_RIDE_MODEL
        self._curv = self._curvature_bound(q, a, jac, pig_pressure_drop)

    def _curvature_bound(self, q: float, a: float, jac: float, pig_pressure_drop: float) -> float:
        """A bound ``M`` [1/(m3 s)] on ``|d2(dQ/dt)/dQ2|`` over ``|Q - q| <= RIDE_RADIUS q``; 0 where none holds.

        ``I dQ/dt = D(Q) - F(Q) - dp_pig``: the pump's ``D'' = -2 rho g k`` for ``Q > 0``. Per bore,
        ``F = c f Q^2`` has ``0 <= F'' <= 2 c f``: laminar ``F'' = 0``; turbulent, Colebrook's ``f``
        (doi:10.1680/ijoti.1939.13150) differentiated implicitly gives ``n = d ln F / d ln Q = 2/(1 + b)``
        (``b = K/Re``, :meth:`friction_loss_and_slope`) and ``Q^2 F''/F = n (n - 1) + Re dn/dRe
        = (2 - 2 b w/(1 + b))/(1 + b)^2 <= 2``, where ``w`` in ``[0, 1]`` is the smooth-pipe share of
        Colebrook's log argument. ``c f`` falls with ``Q`` no faster than ``1/Q`` (``|d ln f/d ln Re| <= 1``),
        so on the interval ``sum c f <= F(q)/(q^2 (1 - RIDE_RADIUS))``, and ``F(q) = D(q) - dp_pig - I a``
        needs no friction factor (with every bore laminar, no friction term). No bound (0) for ``q <= 0``,
        ``jac >= 0`` or a bore's laminar transition (where ``f`` jumps) near the interval.
        """
        lo, hi = q * (1.0 - 2.0 * RIDE_RADIUS), q * (1.0 + 2.0 * RIDE_RADIUS)
        if not (q > 0.0 and jac < 0.0) or any(lo <= qt <= hi for qt in self._transitions):
            return 0.0
        friction = 0.0  # [Pa], of the turbulent bores; every bore laminar: F'' = 0
        if any(qt < lo for qt in self._transitions):
            friction = max(self.driving_pressure(q) - pig_pressure_drop - self.inertance * a, 0.0)
        return 2.0 * (self.rho * GRAVITY * self.pump.coefficient + friction / (q * q * (1.0 - RIDE_RADIUS))) \
            / self.inertance

    def _exponential_step(self, fun, q: float, step: float, pig_pressure_drop: float):
        """The exponential Euler step, if its error estimate is within the tolerance.

        ``dQ/dt`` at the start follows from the last step's end, or from the evaluation after rides,
        without an evaluation (the PIG's load enters additively; the slope does not change). Returns ``(Q, dQ/dt,
        slope)`` at the end, or ``(None, None, None)`` (the adaptive integrator's turn).
        """
        if (self._key is None or not math.isfinite(self._rate) or not self._jac < 0.0
                or -self._jac * step > EXPONENTIAL_MAX_DECAY):
            return None, None, None
        a0 = self._rate - (pig_pressure_drop - self._key) / self.inertance
        q1, a1, jac1, err = exponential_euler_step(fun, q, a0, self._jac, step)
        if not err <= EXPONENTIAL_SHARE * (ATOL + RTOL * max(abs(q), abs(q1))):
            return None, None, None
        return q1, a1, jac1

    def _rhs(self, pig_pressure_drop: float):
        """``fun(Q) -> (dQ/dt [m3/s2], d(dQ/dt)/dQ [1/s], False, None)`` of the pump mode, a pure function."""
        inv_i = 1.0 / self.inertance
        g_rho = self.rho * GRAVITY
        pump = self.pump

        def fun(q):
            loss, slope = self.friction_loss_and_slope(q)
            a = (self.driving_pressure(q) - loss - pig_pressure_drop) * inv_i
            jac = (g_rho * pump.head_slope(q) - slope) * inv_i
            return a, jac, False, None

        return fun
