"""Adaptive L-stable Rosenbrock integration of a scalar stiff ODE ``dy/dt = a(y)``, with events.

The method is Shampine's modified Rosenbrock pair of orders 2(3) behind
MATLAB's ``ode23s`` (Shampine and Reichelt, "The MATLAB ODE Suite", SIAM J.
Sci. Comput. 18(1), 1997, section 3, doi:10.1137/S1064827594276424), written
for an autonomous scalar equation: one Jacobian ``a'(y)`` and two new
evaluations of ``a`` per step (the last one is reused by the next step),
L-stable, so the 10 ms time constant of the PIG does not limit the step once
the transient is over.

:func:`integrate` is the one adaptive loop of the package (the PIG and the
line flow both use it): accept/reject with the step-size controller of
:func:`next_step_size`, the trapezoidal quadrature ``int y dt`` alongside,
and four events: ``y`` reaching zero against its direction of motion
("stop"), a break-out from ``y = 0`` that cannot stay monotone ("stall"),
and the quadrature reaching its upper or lower limit ("high", e.g. the
receiver, or "low", the launcher). Every loop
is bounded: a step below :data:`MIN_STEP` or more than :data:`MAX_ATTEMPTS`
attempts raise :class:`IntegrationError` instead of looping on.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["ros23_step", "exponential_euler_step", "next_step_size", "integrate", "Segment", "IntegrationError",
           "MIN_STEP", "MAX_ATTEMPTS"]

_D = 1.0 / (2.0 + math.sqrt(2.0))
_E32 = 6.0 + math.sqrt(2.0)

MIN_STEP = 1e-12
"""Smallest sub-step [s] the controller may take; below it the error estimate has stopped
shrinking with the step (a non-finite or absurd right-hand side) and :func:`integrate` refuses."""
MAX_ATTEMPTS = 100_000
"""Most accepted plus rejected sub-steps in one :func:`integrate` call [1]: bounds the work of one
communication step (about a second of pure Python) whatever the inputs."""
SAFETY = 0.8
"""Safety factor [1] on the optimal step ``h (tol/err)^(1/3)``."""
GROWTH_LIMITS = (0.2, 5.0)
"""Smallest and largest factor [1] by which the controller changes the step at once."""


class IntegrationError(RuntimeError):
    """The adaptive loop could not make progress (step below MIN_STEP or too many attempts)."""


def ros23_step(fun, v: float, a0: float, jac: float, h: float):
    """One ode23s step from ``v`` over ``h``.

    Parameters
    ----------
    fun : callable
        ``fun(v) -> (a(v), da/dv, flag, info)``, the right-hand side [units of v per s],
        its derivative [1/s], a boolean the caller wants OR-ed over the evaluations and
        anything else the caller wants back from an evaluation (ignored here).
    v : float
        State at the start of the step.
    a0 : float
        ``a(v)`` at the start (first-same-as-last reuse).
    jac : float
        ``da/dv`` at the start [1/s].
    h : float
        Step [s], > 0.

    Returns
    -------
    v_new : float
        Second-order solution at ``t + h``.
    a_new, jac_new : float
        ``a(v_new)`` and ``a'(v_new)``, for the next step.
    err : float
        Local error estimate of ``v_new`` (third-order comparison).
    flag : bool
        OR of the two evaluations' flags.
    """
    w = 1.0 - h * _D * jac
    k1 = a0 / w
    f1, _, flag1, _ = fun(v + 0.5 * h * k1)
    k2 = (f1 - k1) / w + k1
    v_new = v + h * k2
    a_new, jac_new, flag2, _ = fun(v_new)
    k3 = (a_new - _E32 * (k2 - f1) - 2.0 * (k1 - a0)) / w
    err = h / 6.0 * (k1 - 2.0 * k2 + k3)
    return v_new, a_new, jac_new, err, flag1 or flag2


def exponential_euler_step(fun, y: float, a0: float, jac: float, h: float):
    """One exponential Euler step ``y + a0 (e^(J h) - 1) / J`` with an error estimate.

    Exact for a linear ``a`` (Hochbruck and Ostermann, "Exponential integrators", Acta
    Numerica 19, 2010, section 2.1, doi:10.1017/S0962492910000048). The error of the
    neglected curvature ``a''`` is estimated from the Jacobian's change over the step,
    ``a'' ~ (J1 - J0) / (y1 - y0)``, as ``|J1 - J0| |y1 - y0| h / 6`` (the leading term
    ``a'' a0^2 h^3 / 6`` for ``|J h| << 1``). Returns ``(y1, a(y1), a'(y1), err)``.
    """
    jh = jac * h
    y1 = y + a0 * (math.expm1(jh) / jac if jh != 0.0 else h)
    a1, jac1, _, _ = fun(y1)
    return y1, a1, jac1, abs(jac1 - jac) * abs(y1 - y) * h / 6.0


def next_step_size(h: float, err: float, tol: float) -> float:
    """Step-size controller for the order-2 pair: ``h SAFETY (tol/err)^(1/3)`` within GROWTH_LIMITS."""
    lo, hi = GROWTH_LIMITS
    if err == 0.0:
        return hi * h
    factor = SAFETY * (tol / abs(err)) ** (1.0 / 3.0)
    return h * min(hi, max(lo, factor))


@dataclass
class Segment:
    """Result of :func:`integrate`.

    Attributes
    ----------
    y : float
        State at the end (0 after a "stop").
    elapsed : float
        Time covered [s] (less than the span after an event).
    quadrature : float
        ``int y dt`` over ``elapsed`` by the trapezoidal rule (the limit after a "high" or "low" event).
    h : float
        Step [s] proposed for the next call.
    event : str or None
        None (the span was covered), "stop", "stall", "high" or "low".
    a, jac : float
        ``a(y)`` and ``a'(y)`` at the end, for the next call.
    flag : bool
        OR of the right-hand side's flags over the accepted sub-steps.
    """

    y: float
    elapsed: float
    quadrature: float
    h: float
    event: str | None
    a: float
    jac: float
    flag: bool


def _check_progress(h: float, attempts: int, y: float, elapsed: float) -> None:
    if not h >= MIN_STEP or attempts > MAX_ATTEMPTS:  # also a NaN step
        why = (f"step {h:.3g} s below the minimum {MIN_STEP:g} s" if not h >= MIN_STEP
               else f"more than {MAX_ATTEMPTS} sub-steps")
        raise IntegrationError(f"adaptive integration stalled after {elapsed!r} s at state {y!r}: {why} "
                               "(the right-hand side is not finite or far outside its physical range)")


def _event(y, y_new, a_new, hs, direction, zero_tol):
    """``None`` to accept, ``("retry", h)`` to retry shorter, or ``("stop"|"stall", h)``."""
    if y == 0.0:
        if direction * y_new <= 0.0:  # break-out step too long to stay monotone
            h = 0.5 * hs
            return ("stall", h) if h < MIN_STEP else ("retry", h)
        return None
    if direction * y_new < -zero_tol:  # crossed zero: shorten to the secant estimate
        return "retry", hs * y / (y - y_new)
    if direction * y_new <= zero_tol and direction * a_new < 0.0:  # stops here
        return "stop", hs
    return None


def integrate(fun, y: float, span: float, h: float, rtol: float, atol: float, *,
              direction: float = 0.0, zero_tol: float = 0.0,
              limits: tuple[float, float] = (-math.inf, math.inf)) -> Segment:
    """Integrate ``dy/dt = a(y)`` over ``span`` [s] from ``y`` with the adaptive Rosenbrock pair.

    ``fun(y) -> (a, da/dy, flag, info)`` is pure; ``h`` the first trial step [s]; ``rtol``, ``atol``
    the tolerance per sub-step (units of ``y``).
    ``direction`` 0: no sign events; +1 or -1: ``y`` moves that way and stops at zero. A
    step crossing zero by more than ``zero_tol`` is shortened (secant), one ending within
    ``zero_tol`` of zero and still decelerating ends the segment at ``y = 0`` ("stop"); from
    ``y = 0`` a step must leave in ``direction`` ("stall" if it cannot). ``limits`` ``(low,
    high)`` end it where the quadrature ``int y dt`` reaches one ("low", "high"), the time
    interpolated inside the last sub-step. ``flag`` ORs the accepted sub-steps' flags.

    Raises
    ------
    IntegrationError
        If the step falls below :data:`MIN_STEP` or :data:`MAX_ATTEMPTS` is exceeded.
    """
    flag = False
    a0, jac, _, _ = fun(y)
    left, q, attempts = span, 0.0, 0
    while left > 0.0:
        attempts += 1
        _check_progress(h, attempts, y, span - left)
        hs = min(h, left)
        y_new, a_new, jac_new, err, f = ros23_step(fun, y, a0, jac, hs)
        tol = atol + rtol * max(abs(y), abs(y_new))
        if not abs(err) <= tol:  # also rejects a NaN estimate
            h = next_step_size(hs, err, tol) if math.isfinite(err) else GROWTH_LIMITS[0] * hs
            continue
        event = _event(y, y_new, a_new, hs, direction, zero_tol) if direction else None
        if event is not None and event[0] != "stop":
            if event[0] == "stall":
                return Segment(y, span - left, q, event[1], "stall", a0, jac, flag)
            h = event[1]
            continue
        flag = flag or f
        q_new = q + 0.5 * hs * (y + y_new)
        if not limits[0] <= q_new < limits[1]:
            end, name = (limits[1], "high") if q_new >= limits[1] else (limits[0], "low")
            theta = (end - q) / (q_new - q)
            return Segment(y_new, span - left + theta * hs, end, h, name, a_new, jac_new, flag)
        if event is not None:
            return Segment(0.0, span - left + hs, q_new, hs, "stop", a_new, jac_new, flag)
        y, q, a0, jac = y_new, q_new, a_new, jac_new
        left -= hs
        h = next_step_size(hs, err, tol)
    return Segment(y, span, q, h, None, a0, jac, flag)
