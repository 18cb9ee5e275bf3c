"""Exact relaxation of a scalar autonomous ODE ``dv/dt = A(v)`` to its stable equilibrium.

With the inputs held over a step, ``v`` moves monotonically towards the
nearest root ``v*`` of ``A`` (a scalar autonomous ODE has no other motion).
If the step is many time constants long, ``v(t_end) = v*`` to round-off and
the distance covered is ``v* h + int_0^inf (v - v*) dt = v* h + int_{v0}^{v*}
(v - v*) / A(v) dv`` (since ``dt = dv / A``), the last integral by 3-point
Gauss-Legendre in ``v`` (Abramowitz and Stegun, *Handbook of Mathematical
Functions*, 1964, eq. 25.4.29 and table 25.4).

:func:`relax` returns ``None`` whenever a condition for this is not met; the
caller then integrates (:func:`pig_model.solver.integrate`). Pure functions:
``fun(v) -> (A, dA/dv, flag)`` is only evaluated.
"""

from __future__ import annotations

import math

__all__ = ["equilibrium", "relax", "RELAX_DECAYS", "NEWTON_ITERATIONS", "NEWTON_TOL",
           "SPEED_FLOOR", "MAX_JUMP"]

RELAX_DECAYS = 40.0
"""Minimum ``step * |dA/dv|`` [1] at both ends: the transient decays by e^-40 within the step."""
NEWTON_ITERATIONS = 6
"""Most Newton iterations [1] for ``v*``; more means the start is not in its basin: integrate instead."""
NEWTON_TOL = 1e-13
"""Newton stops when its last correction is below this fraction [1] of ``|v*| + SPEED_FLOOR``."""
SPEED_FLOOR = 1e-3
"""Speed scale floor [m/s]: the relaxation is used only for ``direction * v* > SPEED_FLOOR``
(clear of a stop), and it floors the scale of the Newton test."""
MAX_JUMP = 0.05
"""Largest ``|v* - v0| / |v*|`` [1] relaxed in one step; larger jumps are integrated."""

_GAUSS3 = ((-math.sqrt(0.6), 5.0 / 9.0), (0.0, 8.0 / 9.0), (math.sqrt(0.6), 5.0 / 9.0))
"""3-point Gauss-Legendre nodes and weights on [-1, 1]."""


def equilibrium(fun, v: float, a0: float, j0: float):
    """Newton's method from ``v`` for a stable root of ``A``: ``(v*, A(v*), A'(v*), flag)`` or ``None``.

    ``None`` if ``A'`` is not negative at an iterate (not a stable equilibrium) or
    :data:`NEWTON_ITERATIONS` do not converge to :data:`NEWTON_TOL`.
    """
    vs, a, j, flag = v, a0, j0, False
    for _ in range(NEWTON_ITERATIONS):
        vs = vs - a / j
        a, j, f = fun(vs)
        flag = flag or f
        if not j < 0.0:
            return None
        if abs(a / j) <= NEWTON_TOL * (abs(vs) + SPEED_FLOOR):
            return vs, a, j, flag
    return None


def _excess_distance(fun, v: float, vs: float):
    """``(int_{v}^{vs} (u - vs) / A(u) du, flag)``, or ``None`` if ``A`` changes sign on the way."""
    dv = vs - v
    extra, flag = 0.0, False
    for node, weight in _GAUSS3:
        vn = v + (0.5 + 0.5 * node) * dv
        an, _, f = fun(vn)
        flag = flag or f
        if an * dv <= 0.0:  # another root between v0 and v*: not a clean relaxation
            return None
        extra += weight * (vn - vs) / an
    return 0.5 * dv * extra, flag


def relax(fun, step: float, v: float, a0: float, j0: float, direction: float):
    """The exact relaxation over ``step`` [s] from ``v`` (``A(v) = a0``, ``A'(v) = j0``), or ``None``.

    Valid when ``v*`` is found by Newton, the motion keeps ``direction``, the jump is below
    :data:`MAX_JUMP`, the equilibrium is stable with ``step |A'| >= RELAX_DECAYS`` at both
    ends, and ``A(v0)`` points towards ``v*`` with no other root in between.

    Returns
    -------
    tuple or None
        ``(v*, distance [m], flag)``: end speed, distance covered and the OR of the
        evaluations' flags.
    """
    if not (j0 < 0.0 and step * -j0 >= RELAX_DECAYS):
        return None
    root = equilibrium(fun, v, a0, j0)
    if root is None:
        return None
    vs, _, j, flag = root
    dv = vs - v
    if direction * vs <= SPEED_FLOOR or abs(dv) > MAX_JUMP * abs(vs) or step * -j < RELAX_DECAYS:
        return None
    if a0 * dv < 0.0:  # A(v0) must point towards v*
        return None
    extra = (0.0, False) if dv == 0.0 else _excess_distance(fun, v, vs)
    if extra is None:
        return None
    return vs, vs * step + extra[0], flag or extra[1]
