"""Adaptive L-stable Rosenbrock step for a scalar stiff ODE ``dv/dt = a(v)``.

The method is Shampine's modified Rosenbrock pair of orders 2(3) behind
MATLAB's ``ode23s`` (Shampine and Reichelt, "The MATLAB ODE Suite", SIAM J.
Sci. Comput. 18(1), 1997, section 3), written for an autonomous scalar
equation: one Jacobian ``a'(v)`` and two new evaluations of ``a`` per step
(the last one is reused by the next step), L-stable, so the 10 ms time
constant of the PIG does not limit the step once the transient is over.
"""

from __future__ import annotations

import math

__all__ = ["ros23_step", "next_step_size"]

_D = 1.0 / (2.0 + math.sqrt(2.0))
_E32 = 6.0 + math.sqrt(2.0)


def ros23_step(fun, v: float, a0: float, jac: float, h: float):
    """One ode23s step from ``v`` over ``h``.

    Parameters
    ----------
    fun : callable
        ``fun(v) -> (a(v), da/dv)``, the right-hand side [units of v per s]
        and its derivative [1/s].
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
    """
    w = 1.0 - h * _D * jac
    k1 = a0 / w
    f1 = fun(v + 0.5 * h * k1)[0]
    k2 = (f1 - k1) / w + k1
    v_new = v + h * k2
    a_new, jac_new = fun(v_new)
    k3 = (a_new - _E32 * (k2 - f1) - 2.0 * (k1 - a0)) / w
    err = h / 6.0 * (k1 - 2.0 * k2 + k3)
    return v_new, a_new, jac_new, err


def next_step_size(h: float, err: float, tol: float) -> float:
    """Step-size controller for the order-2 pair: ``h (tol/err)^(1/3)``, safety 0.8, limited to [0.2, 5] h."""
    if err == 0.0:
        return 5.0 * h
    factor = 0.8 * (tol / abs(err)) ** (1.0 / 3.0)
    return h * min(5.0, max(0.2, factor))
