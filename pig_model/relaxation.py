"""Exact relaxation of a scalar autonomous ODE ``dv/dt = A(v)`` towards its stable equilibrium.

With the inputs held over a step, ``v`` moves monotonically towards the
nearest root ``v*`` of ``A`` (a scalar autonomous ODE has no other motion).
Write ``delta = v - v*`` and ``A = s(delta) delta`` with the secant slope
``s`` (``s(0) = J = A'(v*) < 0``). Two exact pieces, no generic integrator:

* **Closed form for small jumps.** With ``s`` linear in ``delta`` between
  ``J`` and ``s0 = A(v0)/delta0`` (a quadratic ``A``), ``delta' = J delta +
  k delta^2`` is a Bernoulli equation: ``z = 1/delta`` obeys the linear
  ``z' = -J z - k`` (Boyce and DiPrima, *Elementary Differential Equations
  and Boundary Value Problems*, Wiley, section 2.4, "Bernoulli equations"),
  so, with ``E = e^(J h)``::

      delta(h) = J delta0 E / (s0 - (s0 - J) E),
      int_0^h delta dt = -delta0 / (s0 - J) ln(1 + (s0 - J)(1 - E) / J).

  For ``s0 = J`` this is the exact linearised step ``v* + delta0 e^(J h)``
  (the exponential Euler step, Hochbruck and Ostermann, "Exponential
  integrators", Acta Numerica 19, 2010, section 2.1, doi:10.1017/S0962492910000048).
  The neglected cubic term ``c delta^2`` of ``s`` is measured by the slope
  at the start: ``c delta0^2 = A'(v0) - 2 s0 + J``; it changes the speed by
  at most ``|delta0 c delta0^2 / (2 J)|``. The closed form is used when that
  is below the tolerance, and no cell edge of the map lies between ``v0``
  and ``v*``: inside a cell, at fixed ``d``, drive and seal force are each
  one power law of the slip (:mod:`pig_model.forcemap`), so ``A'`` changes
  sign at most once there (a ratio of two power laws is monotone), and with
  ``A'(v0) < 0`` and ``J < 0`` ``A`` is monotone between: no other root.
* **Composite quadrature for large jumps.** The time and distance of the
  nonlinear part, from ``delta0`` down to a ``delta1`` where the closed form
  holds, are ``t = int dl / (-s)`` and ``int delta dt = int delta dl / (-s)``
  in ``l = ln|delta|`` (smooth: ``s`` varies between ``s0`` and ``J``), by
  3-point Gauss-Legendre (Abramowitz and Stegun, *Handbook of Mathematical
  Functions*, 1964, eq. 25.4.29, table 25.4) on pieces split at the force
  map's cell edges (where ``A`` has kinks) and at most
  :data:`QUADRATURE_PIECE` long; the closed form continues from ``delta1``.

:func:`relax` returns ``None`` whenever a condition for this is not met; the
caller then integrates (:func:`pig_model.solver.integrate`). Pure functions:
``fun(v) -> (A, dA/dv, flag, info)`` is only evaluated.
"""

from __future__ import annotations

import itertools
import math

__all__ = ["equilibrium", "relax", "bernoulli", "NEWTON_ITERATIONS", "NEWTON_SKIP", "SPEED_FLOOR",
           "QUADRATURE_PIECE", "TAIL_TRIES"]

NEWTON_ITERATIONS = 8
"""Most Newton iterations [1] for ``v*``; more means the start is not in its basin: integrate instead."""
NEWTON_SKIP = 1e-6
"""Newton correction [m/s] below which the root is taken as ``v - c`` without a new evaluation:
its error ``~ |A''/(2 A')| c^2``, about 1e-12 m/s at the PIG's slips (``|A''/A'| ~ 1/w``), is
four decades below the speed tolerance."""
SPEED_FLOOR = 1e-3
"""Relaxation only for ``direction * v* > SPEED_FLOOR`` [m/s]: clear of a stop (the integrator's job)."""
QUADRATURE_PIECE = 0.5
"""Longest piece [1] of ``ln|delta|`` for one 3-point Gauss rule (a factor 1.65 in ``delta``):
distance error about 5e-9 m on a PIG-like 0.4 m/s jump (1.0 gives 2e-7 m)."""
TAIL_TRIES = 4
"""Most trials [1] (each a quarter of the last ``delta1``) for where the closed form takes over."""

_GAUSS3 = ((-math.sqrt(0.6), 5.0 / 9.0), (0.0, 8.0 / 9.0), (math.sqrt(0.6), 5.0 / 9.0))
"""3-point Gauss-Legendre nodes and weights on [-1, 1]."""


def equilibrium(fun, v: float, ev: tuple):
    """Newton's method from ``v`` (with ``ev = fun(v)``) for a stable root of ``A``.

    Returns ``(v*, v_eval, ev_eval)``: the root, and the last point evaluated with its
    evaluation (``v* = v_eval - c``, ``|c| <= NEWTON_SKIP``); ``None`` if ``A'`` is not
    negative at an iterate (no stable equilibrium) or :data:`NEWTON_ITERATIONS` do not converge.
    """
    for _ in range(NEWTON_ITERATIONS):
        a, j = ev[0], ev[1]
        if not j < 0.0:
            return None
        c = a / j
        if abs(c) <= NEWTON_SKIP:
            return v - c, v, ev
        v -= c
        ev = fun(v)
    return None


def bernoulli(d0: float, s0: float, jac: float, h: float) -> tuple[float, float]:
    """``(delta(h), int_0^h delta dt)`` of ``delta' = s delta``, ``s`` linear from ``jac`` (at 0) to ``s0`` (at ``d0``).

    Both slopes [1/s] negative; ``h`` [s]. See the module docstring for the closed form.
    """
    k = s0 - jac
    em1 = math.expm1(jac * h)  # E - 1, exact for small J h
    if k == 0.0:
        return d0 * (1.0 + em1), d0 * em1 / jac
    x = -k * em1 / jac  # (s0 - J)(1 - E) / J, > -1 since s0 < 0
    return jac * d0 * (1.0 + em1) / (s0 - k * (1.0 + em1)), -d0 * math.log1p(x) / k


def _pieces(lo: float, hi: float, cuts) -> list[tuple[float, float]]:
    """``[lo, hi]`` split at ``cuts`` inside it and into pieces at most QUADRATURE_PIECE long."""
    edges = [lo, *sorted(c for c in cuts if lo < c < hi), hi]
    out = []
    for a, b in itertools.pairwise(edges):
        n = max(1, math.ceil((b - a) / QUADRATURE_PIECE))
        out.extend((a + (b - a) * i / n, a + (b - a) * (i + 1) / n) for i in range(n))
    return out


def _nonlinear_part(fun, vs: float, d0: float, d1: float, breaks):
    """``(t, int delta dt)`` from ``delta0`` to ``delta1`` by composite Gauss in ``ln|delta|``, or ``None``.

    ``None`` if ``A`` does not point towards ``v*`` at a node (another root on the way).
    """
    sign = 1.0 if d0 > 0.0 else -1.0
    lo, hi = (vs + d1, vs + d0) if sign > 0.0 else (vs + d0, vs + d1)
    cuts = [math.log(sign * (b - vs)) for b in breaks(lo, hi)]
    t = x = 0.0
    for a, b in _pieces(math.log(abs(d1)), math.log(abs(d0)), cuts):
        mid, half = 0.5 * (a + b), 0.5 * (b - a)
        for node, weight in _GAUSS3:
            delta = sign * math.exp(mid + half * node)
            s = fun(vs + delta)[0] / delta
            if not s < 0.0:
                return None
            t -= weight * half / s
            x -= weight * half * delta / s
    return t, x


def _large_jump(fun, step, vs, jac, d0, r, tol, breaks):
    """The nonlinear part by quadrature, then the closed form from ``delta1``; ``None`` if not valid."""
    d1 = math.copysign(min(0.5 * abs(d0), (tol * d0 * d0 / (r * r)) ** (1.0 / 3.0)), d0)
    for _ in range(TAIL_TRIES):
        s1 = fun(vs + d1)[0] / d1
        if s1 < 0.0 and ((s1 - jac) / jac) ** 2 * abs(d1) <= tol:
            break
        d1 *= 0.25
    else:
        return None
    part = _nonlinear_part(fun, vs, d0, d1, breaks)
    if part is None or part[0] >= step:  # ends inside the nonlinear transient: integrate
        return None
    dh, dist = bernoulli(d1, s1, jac, step - part[0])
    return dh, part[1] + dist


def relax(fun, step: float, v0: float, ev0: tuple, direction: float, tol: float, guess=None,
          breaks=lambda lo, hi: ()):
    """The exact motion over ``step`` [s] from ``v0`` (``ev0 = fun(v0)``), or ``None``.

    Parameters
    ----------
    fun : callable
        ``fun(v) -> (A [m/s2], dA/dv [1/s], flag, info)``, pure.
    direction : float
        +1 or -1, the direction of travel; ``v0`` and ``v*`` must both lie that way.
    tol : float
        Speed tolerance [m/s] of the closed form's neglected term.
    guess : tuple, optional
        ``(v, fun(v))`` to start Newton from (a cached equilibrium), else ``(v0, ev0)``.
    breaks : callable
        ``breaks(lo, hi)``: the speeds in ``(lo, hi)`` where ``A`` has kinks (map cell edges).

    Returns
    -------
    tuple or None
        ``(v_end, distance [m], v_eval, ev_eval)``: end speed, distance covered, and the
        evaluation nearest the end (at the equilibrium) for the outputs.
    """
    root = equilibrium(fun, *(guess or (v0, ev0)))
    if root is None:
        return None
    vs, v_eval, ev = root
    jac = ev[1]
    if direction * vs <= SPEED_FLOOR or direction * v0 <= 0.0:
        return None
    d0 = v0 - vs
    if d0 == 0.0:
        return vs, vs * step, v_eval, ev
    s0 = ev0[0] / d0
    if not s0 < 0.0:  # A(v0) must point towards v*
        return None
    r = (s0 - jac) / jac
    cubic = ev0[1] - 2.0 * s0 + jac
    small = abs(cubic * d0 / jac) <= tol and ev0[1] < 0.0 and not breaks(min(v0, vs), max(v0, vs))
    done = bernoulli(d0, s0, jac, step) if small else _large_jump(fun, step, vs, jac, d0, r, tol, breaks)
    if done is None:
        return None
    return vs + done[0], vs * step + done[1], v_eval, ev
