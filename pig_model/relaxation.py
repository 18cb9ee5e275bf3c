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
  Near ``v*`` the closed form needs no evaluation at all: with the derivatives
  at ``v*`` given, ``s0 = J + A''(v*) delta0 / 2``, and the neglected cubic
  term is bounded by ``|A'''(v*)|`` (:data:`CURVATURE_SHARE`).
  The neglected cubic term ``c delta^2`` of ``s`` is measured by the slope
  at the start: ``c delta0^2 = A'(v0) - 2 s0 + J``; it changes the speed by
  at most ``|delta0 c delta0^2 / (2 J)|``. The closed form is used when that
  is below the tolerance, and no cell edge of the map lies between ``v0``
  and ``v*``: inside a cell, at fixed ``d``, drive and seal force are each
  one power law of the slip (:mod:`pig_model.forcemap`), so ``A'`` changes
  sign at most once there (a ratio of two power laws is monotone), and with
  ``A'(v0) < 0`` and ``J < 0`` ``A`` is monotone between: no other root.
* **A moved equilibrium without a new root.** A changed weight moves ``A`` by a
  constant, ``A - eps``: on the derivatives at the cached ``v*``, ``delta' = -eps +
  J delta + k delta^2`` is a Riccati equation with constant coefficients; its
  stable root ``delta_s`` is a particular solution, and ``eta = delta - delta_s``
  obeys the Bernoulli equation above with slope ``-sqrt(J^2 + 4 k eps)``
  (Boyce and DiPrima, chapter 2's Riccati equation, reduced to Bernoulli by a
  known solution). Its dropped cubic term is bounded as for the closed form
  (:meth:`Relaxation.moved`): a survey profile's grade noise then needs no
  Newton and no new instance.
* **Composite quadrature for large jumps.** The time and distance are
  ``t = int d delta / (-s delta)`` and ``int delta dt = int d delta / (-s)``.
  Near ``v*`` (the *tail piece* ``[0, delta_a]``, as far as ``s`` varies by
  :data:`TAIL_VARIATION`, found by probing inward from the first kink or half
  the way to the singular point, :func:`_tail_span`) both are taken by 4-point Gauss-Legendre in ``delta``
  itself, the time with its logarithm ``ln(delta_a/delta)/(-J)`` subtracted
  so that the integrand ``(1/(-s) - 1/(-J))/delta`` is smooth at 0 (the
  singularity subtracted and integrated by hand: Acton, *Numerical Methods
  that Work*, Harper and Row, 1970, chapter "The care and treatment of
  singularities"). Below the
  end point of the step ``s`` is taken linear (the Bernoulli tail above; its
  neglected ``c delta^2`` is measured at the inner nodes and bounded like the
  closed form's). From ``delta0`` down to ``delta_a`` they are ``int dl / (-s)``
  and ``int delta dl / (-s)`` in ``l = ln|delta|`` (smooth: ``s`` varies
  between ``s0`` and ``J``), by 3-point Gauss-Legendre (Abramowitz and Stegun,
  *Handbook of Mathematical Functions*, 1964, eq. 25.4.29, table 25.4) on
  pieces split at the kinks of ``A`` (the map's nodes where its power law
  changes, :meth:`pig_model.forcemap.ForceMap.slip_kinks`), at most
  :data:`QUADRATURE_PIECE` long, and graded geometrically (:data:`GRADE`)
  towards the *singular point*, where the power laws of the slip are not
  analytic (zero slip).
* **Built once per equilibrium.** The tail piece and the pieces (laid from
  ``delta_a`` outward, :func:`next_node`) depend on ``v*``, the kinks and the
  singular point, not on the start: :class:`Relaxation` cumulates them on
  first need, so a later start on the same equilibrium costs one partial
  piece from the piece end below it (3 evaluations) and the tail's closed
  form. The PIG's equation depends on ``U`` only through the slip, so one
  instance serves every flow at the same diameter, weight and medium.

:func:`relax` returns ``None`` whenever a condition for this is not met; the
caller then integrates (:func:`pig_model.solver.integrate`). Pure functions:
``fun(v) -> (A, dA/dv, flag, info)`` is only evaluated.
"""

from __future__ import annotations

import math
from bisect import bisect_left, bisect_right

__all__ = ["equilibrium", "relax", "Relaxation", "next_node", "bernoulli", "NEWTON_ITERATIONS", "NEWTON_SKIP",
           "NEWTON_SKIP_SLIP", "SPEED_FLOOR", "QUADRATURE_PIECE", "GRADE", "SINGULAR_END", "TAIL_VARIATION",
           "CURVATURE_SHARE", "CURVATURE_REACH", "MAX_PIECES"]

NEWTON_ITERATIONS = 8
"""Most Newton iterations [1] for ``v*``; more means the start is not in its basin: integrate instead."""
NEWTON_SKIP = 1e-6
"""Newton correction [m/s] below which the root is taken as ``v - c`` without a new evaluation:
its error ``~ |A''/(2 A')| c^2``, about 1e-12 m/s at the PIG's slips (``|A''/A'| ~ 1/w``), is
four decades below the speed tolerance."""
NEWTON_SKIP_SLIP = 3e-6
"""Largest ``|c| / |w*|`` [1] (``w*`` the slip: the root's distance from the singular point) with which
the root is taken as ``v - c``: near zero slip ``|A''/A'| ~ (n - 1)/|w|`` grows, so the skip shrinks
with the slip. The root is then off by at most ``(n - 1) c^2 / (2 |w*|) <= 1.5e-6 |c|`` (1.5e-12 m/s) and
``J = A'(v_eval)`` by at most 3e-6 relative, at every slip what :data:`NEWTON_SKIP` gives at 0.3 m/s."""
SPEED_FLOOR = 1e-3
"""Relaxation only for ``direction * v* > SPEED_FLOOR`` [m/s]: clear of a stop (the integrator's job)."""
QUADRATURE_PIECE = 0.5
"""Longest piece [1] of ``ln|delta|`` for one 3-point Gauss rule (a factor 1.65 in ``delta``).
``tests/test_relaxation.py`` holds jumps of 0.5 to 1 m/s across kinks within 1e-7 m of a fine
integration, and ``tests/test_relaxation_review.py`` random PIG steps on the bundled maps within 1e-7 m."""
GRADE = 0.3
"""Largest ratio [1] of a piece's length to its far end's distance from the singular point (in ``ln|delta|``):
the geometric grading towards zero slip, where the power laws of the slip are not analytic
(``tests/test_relaxation.py`` holds jumps across zero slip within 1e-8 m of a fine integration)."""
SINGULAR_END = 0.05
"""Distance [1] in ``ln|delta|`` from the singular point within which one piece ends the grading (about
5 % of the slip): the power laws ``|w|^n`` (``n ~ 1.6-1.75``) are ``C^1`` there."""
TAIL_VARIATION = 0.2
"""Largest relative change ``|s/J - 1|`` [1] of the secant slope over the tail piece ``[0, delta_a]``
(probed, :func:`_tail_span`), where its 4-point Gauss rule applies (``tests/test_relaxation.py`` holds
jumps that end inside the tail piece within 1e-9 m and 1e-9 m/s of a fine integration)."""

CURVATURE_REACH = 0.5
"""Largest share [1] of the slip (``v*``'s distance from the singular point) that a closed form on the derivatives
at ``v*`` reaches: its bound on ``|A'''|`` holds there (:func:`pig_model.dynamics.motion_cubic_bound`: each power
law's ``|w|^(n - 3)`` is largest at the reach's smallest slip)."""
CURVATURE_SHARE = 0.1
"""Share [1] of the speed tolerance the closed form on the derivatives at ``v*`` (``s0 = J + A''(v*) delta0 / 2``,
no evaluation at the start) may take for the cubic term ``c delta^2`` of ``s`` it drops: ``|c| |delta0|^3 / (2 |J|)``
with ``|c|`` the bound on ``|A'''| / 6`` over the reach (:data:`CURVATURE_REACH`; the Lagrange remainder), so that
the closed forms' error stays a tenth of the step's tolerance."""
TAIL_CAP = 1.0
"""Widest tail piece [m/s] tried where no kink or singular point limits it (then :data:`TAIL_VARIATION` does)."""
TAIL_PROBES = 6
"""Most evaluations [1] of the search for the tail piece's end (:func:`_tail_span`); none found: refused."""
TAIL_AIM = 0.8
"""Share [1] of :data:`TAIL_VARIATION` that search aims at, so that it ends within the bound (aiming at
the bound itself approaches it from above without reaching it)."""
TAIL_SHRINK = 0.1
"""Smallest factor [1] by which one probe of that search narrows the tail piece."""
MAX_PIECES = 400
"""Most pieces [1] cumulated on one side of an equilibrium (about 20 span the map's slips at
:data:`QUADRATURE_PIECE`, some 10 more grade towards the singular point): bounds the work and memory."""

TAIL_EXPONENT_MAX = 1.0
"""Largest ``x = J (left - G)`` [1] the tail's closed form takes ``e^x`` of. Any ``x > 0`` puts the end
above ``delta_a``, which the ``|delta| <= |delta_a|`` test refuses; this earlier bound only keeps ``exp``
from overflowing (any value >= 0 would do)."""

_GAUSS3 = ((-math.sqrt(0.6), 5.0 / 9.0), (0.0, 8.0 / 9.0), (math.sqrt(0.6), 5.0 / 9.0))
"""3-point Gauss-Legendre nodes and weights on [-1, 1]."""
_GAUSS4 = ((-0.8611363115940526, 0.34785484513745385), (-0.33998104358485626, 0.6521451548625461),
           (0.33998104358485626, 0.6521451548625461), (0.8611363115940526, 0.34785484513745385))
"""4-point Gauss-Legendre nodes and weights on [-1, 1] (Abramowitz and Stegun, table 25.4)."""


def equilibrium(fun, v: float, ev: tuple, singular: float | None = None):
    """Newton's method from ``v`` (with ``ev = fun(v)``) for a stable root of ``A``.

    Returns ``(v*, v_eval, ev_eval)``: the root, and the last point evaluated with its
    evaluation (``v* = v_eval - c``, ``|c| <= NEWTON_SKIP`` and, with the ``singular`` speed [m/s]
    given, ``|c| <= NEWTON_SKIP_SLIP |v* - singular|``); ``None`` if ``A'`` is not negative at an
    iterate (no stable equilibrium) or :data:`NEWTON_ITERATIONS` do not converge.
    """
    for _ in range(NEWTON_ITERATIONS):
        a, j = ev[0], ev[1]
        if not j < 0.0:
            return None
        c = a / j
        if abs(c) <= NEWTON_SKIP and (singular is None or abs(c) <= NEWTON_SKIP_SLIP * abs(v - c - singular)):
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


def _gauss_piece(acc, vs: float, sign: float, a: float, b: float):
    """``(t [s], int delta dt [m])`` over ``l = ln|delta|`` in ``[a, b]`` by 3-point Gauss, or ``None``.

    ``acc(v) -> A`` valid on the piece, ``sign`` the sign of ``delta``. ``None`` if ``A`` does not
    point towards ``v*`` at a node (another root on the way).
    """
    mid, half = 0.5 * (a + b), 0.5 * (b - a)
    t = x = 0.0
    for node, weight in _GAUSS3:
        delta = sign * math.exp(mid + half * node)
        s = acc(vs + delta) / delta
        if not s < 0.0:
            return None
        t -= weight * half / s
        x -= weight * half * delta / s
    return t, x


def next_node(a: float, end: float, z) -> float:
    """The far end of the composite rule's piece that starts at ``l = a`` [1] in a segment ending at ``end``.

    At most :data:`QUADRATURE_PIECE` long and, towards the singular point ``z`` (``None`` if it is not
    on this side), at most :data:`GRADE` times its far end's distance from it (a geometric grading),
    with one piece within :data:`SINGULAR_END` of ``z`` (below it: the piece ending the segment there;
    beyond it: the first piece). ``end`` may be ``inf`` (beyond the last kink).
    """
    if z is None or a < z < end:
        return min(end, a + QUADRATURE_PIECE)
    if z >= end:  # below the singular point, towards it
        b = min(end, a + min(QUADRATURE_PIECE, GRADE * (z - a)))
        return end if z - b < SINGULAR_END else b
    return min(end, a + QUADRATURE_PIECE, max(z + SINGULAR_END, (a - GRADE * z) / (1.0 - GRADE)))


class _Side:
    """One side (the sign of ``delta``) of a :class:`Relaxation`: its tail piece and the pieces beyond, cumulated.

    ``nodes[i]`` are the piece ends in ``l = ln|delta|`` from the tail piece's end outward; ``t[i]``
    and ``x[i]`` the time [s] and ``int delta dt`` [m] from ``nodes[i]`` down to the tail piece; piece
    ``i`` (from ``nodes[i]`` to ``nodes[i + 1]``) lies in kink-free segment ``segment[i]``. Extended on
    demand, each piece once; the tail piece on first need (:meth:`ready`).
    """

    def __init__(self, owner: Relaxation, sign: float):
        self.sign, self._laws = sign, {}
        self.vs, self.jac, self._singular, self._accel = owner.vs, owner.jac, owner.singular, owner.accel  # no cycle
        kinks, vs = owner.kinks, owner.vs
        self._beyond = kinks[bisect_right(kinks, vs):] if sign > 0.0 else kinks[:bisect_left(kinks, vs)][::-1]
        self.da = self.tail = self.cuts = self.z = None
        self.nodes, self.t, self.x, self.segment = [], [0.0], [0.0], []

    def ready(self) -> bool:
        """Lay out the cuts and find the tail piece on first need (:func:`_tail_span`, :func:`_tail`);
        False if there is no tail piece."""
        if self.cuts is None:
            vs, jac, sign = self.vs, self.jac, self.sign
            self.cuts = [math.log(abs(k - vs)) for k in self._beyond]
            dz = None if self._singular is None else (self._singular - vs) * sign
            self.z = math.log(dz) if dz is not None and dz > 0.0 else None
            kink = abs(self._beyond[0] - vs) if self._beyond else math.inf
            cap = min(kink, 0.5 * dz if self.z is not None else math.inf, TAIL_CAP)
            self.da = _tail_span(self.law(0), vs, jac, sign * cap)
            self.tail = None if self.da is None else _tail(self.law(0), vs, jac, self.da)
            if self.tail is not None:
                self.nodes.append(math.log(abs(self.da)))
        return self.tail is not None

    def law(self, k: int):
        """``v -> A`` on kink-free segment ``k`` (``0``: from ``v*`` to the nearest kink)."""
        law = self._laws.get(k)
        if law is None:
            cuts, vs, sign = self.cuts, self.vs, self.sign
            lo = 0.0 if k == 0 else math.exp(cuts[k - 1])
            hi = math.exp(cuts[k]) if k < len(cuts) else lo + 1.0
            law = self._laws[k] = self._accel(vs + sign * lo, vs + sign * hi)
        return law

    def extend(self, l0: float) -> bool:
        """Pieces up to ``l0`` at least; False if a piece is refused or :data:`MAX_PIECES` would not reach."""
        nodes, cuts = self.nodes, self.cuts
        while nodes[-1] < l0:
            if len(nodes) > MAX_PIECES:
                return False
            a = nodes[-1]
            k = bisect_right(cuts, a)
            b = next_node(a, cuts[k] if k < len(cuts) else math.inf, self.z)
            part = _gauss_piece(self.law(k), self.vs, self.sign, a, b)
            if part is None:
                return False
            nodes.append(b)
            self.t.append(self.t[-1] + part[0])
            self.x.append(self.x[-1] + part[1])
            self.segment.append(k)
        return True


def _tail_span(acc, vs: float, jac: float, cap: float):
    """``delta_a`` [m/s]: as far from ``v*`` as ``|s/J - 1| <= TAIL_VARIATION``, at most ``cap``; ``None`` if not found.

    From ``cap`` inward, each trial scaled by ``TAIL_AIM TAIL_VARIATION / |s/J - 1|`` (the secant
    slope's change taken as linear in ``delta``), at most :data:`TAIL_PROBES` evaluations.
    """
    da = cap
    for _ in range(TAIL_PROBES):
        s = acc(vs + da) / da
        r = abs(s / jac - 1.0) if s < 0.0 else math.inf
        if r <= TAIL_VARIATION:
            return da
        da *= max(TAIL_AIM * TAIL_VARIATION / r, TAIL_SHRINK)
    return None


def _tail(acc, vs: float, jac: float, da: float):
    """The tail piece ``[0, delta_a]`` by 4-point Gauss in ``delta`` itself; ``None`` if ``A`` points away at a node.

    Returns ``(H, G, k, c)``: ``H = int_0^da d delta / (-s)`` [m], ``G = int_0^da (1/(-s) - 1/(-J))
    d delta / delta`` [s] (the time with its logarithm ``ln(da/delta)/(-J)`` taken out, so the
    integrand is smooth at 0), and ``s - J ~ k delta + c delta^2`` fitted at the two nodes nearest ``v*``.
    """
    h = 0.5 * da
    big = small = 0.0
    q = []
    for node, weight in _GAUSS4:
        delta = h * (1.0 + node)
        s = acc(vs + delta) / delta
        if not s < 0.0:
            return None
        big -= weight * h / s
        small -= weight * h * (1.0 / s - 1.0 / jac) / delta
        q.append((delta, (s - jac) / delta))
    (d1, q1), (d2, q2) = q[0], q[1]
    c = (q2 - q1) / (d2 - d1)
    return big, small, q1 - c * d1, c


def _tail_end(da: float, jac: float, tail: tuple, left: float, tol: float):
    """``(delta(end), distance)`` over the ``left`` [s] of the step spent in the tail piece, or ``None``.

    With ``s = J + k delta`` below the end point (a Bernoulli tail), ``delta`` reaches
    ``da E / (1 - k da E / J)``, ``E = e^(J (left - G))``, and the distance still to come
    from there is ``-ln(1 + k delta / J) / k``. ``None`` if the end lies above ``da`` or the
    neglected ``c delta^2`` may change the speed by more than ``tol``: the larger of the measured
    ``|c delta^3 / (2 J)|`` and ``r^2 |delta|`` (``r = k delta / J``; for a power law ``c delta^2 ~ r^2 J``).
    """
    big, small, k, c = tail
    if left < 0.0:  # the step ends in the nonlinear part, before the tail piece: integrate instead
        return None
    x = jac * (left - small)
    if x > TAIL_EXPONENT_MAX:
        return None
    e = math.exp(x)
    den = 1.0 - k * da * e / jac
    if not den > 0.0:
        return None
    dh = da * e / den
    r = k * dh / jac  # relative change of s at the end point
    if abs(dh) > abs(da) or max(abs(c * dh**3 / (2.0 * jac)), r * r * abs(dh)) > tol:
        return None
    rest = -math.log1p(k * dh / jac) / k if k != 0.0 else -dh / jac
    return dh, big - rest


class Relaxation:
    """Every relaxation towards one equilibrium ``v*``, its composite quadrature built once (issue 11).

    The pieces of ``ln|delta|`` depend only on ``v*``, the kinks and the singular point, not on the
    start: built from the tail piece outward on first need and cumulated, they serve every later start
    on the same equilibrium, which then costs one partial piece (3 evaluations) and the tail's closed
    form. A motion whose ``A`` depends on the speed only through ``v - shift`` (the PIG's slip, with
    ``shift`` the fluid velocity) is the same motion shifted: one instance serves every ``shift``.

    Parameters
    ----------
    fun : callable
        ``fun(v) -> (A [m/s2], dA/dv [1/s], flag, info)``, pure, at ``shift = 0``; evaluated only between
        the kinks either side of ``v*`` (the start of a small jump, and where every end speed lies), so a
        form valid there alone will do (the PIG's: the power law of ``v*``'s map piece).
    root : tuple
        ``(v*, v_eval, fun(v_eval))`` of :func:`equilibrium`.
    direction : float
        +1 or -1, the direction of travel; starts and ``v*`` must both lie that way.
    kinks : list of float
        Every speed [m/s] where ``A`` has a kink (map nodes where its law changes), ascending.
    singular : float, optional
        The speed [m/s] where ``A`` is not analytic (zero slip); pieces are graded towards it.
    accel : callable, optional
        ``accel(v1, v2) -> (v -> A)``: ``A`` alone, valid between two speeds with no kink between
        (a cheaper form for the quadrature); default ``fun(v)[0]``.
    curvature : tuple, optional
        ``(A''(v*) [1/(m s)], max |A'''| [1/m^2])``, the maximum over the speeds within :data:`CURVATURE_REACH`
        of the slip from ``v*`` (all of them without a ``singular`` speed): with them, a start so close to
        ``v*`` that the cubic term of ``s`` changes the end speed by at most :data:`CURVATURE_SHARE` of the
        tolerance takes the closed form without evaluating ``A`` there, and :meth:`moved` applies.
    clear : tuple, optional
        ``(above, below)``: the nearest kinks [m/s] above and below ``v*`` if known (else looked up).
    """

    __slots__ = (
        "_c",
        "_clear",
        "_cubic",
        "_k",
        "_reach",
        "_sides",
        "accel",
        "direction",
        "ev",
        "fun",
        "jac",
        "kinks",
        "singular",
        "v_eval",
        "vs",
    )

    def __init__(self, fun, root: tuple, direction: float, kinks=(), singular=None, accel=None, curvature=None,
                 clear=None):
        self.fun, self.direction, self.kinks, self.singular = fun, direction, kinks, singular
        vs, self.v_eval, self.ev = root
        self.vs, self.jac = vs, self.ev[1]
        # k = A''/2, |c| = |A'''|/6 and 2 CURVATURE_SHARE |J| of the test |c| |d0|^3 <= 2 CURVATURE_SHARE |J| tol
        a2, a3 = curvature or (0.0, math.inf)
        self._k, self._c, self._cubic = 0.5 * a2, abs(a3) / 6.0, -2.0 * CURVATURE_SHARE * self.jac
        # where a3 holds: within CURVATURE_REACH of v_eval's slip (motion_cubic_bound's centre), from v* or v_eval
        self._reach = math.inf if singular is None else (CURVATURE_REACH * abs(self.v_eval - singular)
                                                          - abs(vs - self.v_eval))
        self.accel = accel or (lambda v1, v2: lambda v: fun(v)[0])
        self._sides = [None, None]  # above and below v*
        if clear is None:
            i, j = bisect_right(kinks, vs), bisect_left(kinks, vs)
            clear = (kinks[i] if i < len(kinks) else math.inf, kinks[j - 1] if j else -math.inf)
        self._clear = (clear[0] - vs, vs - clear[1])  # kink-free [m/s] above and below v*

    def _side(self, sign: float) -> _Side:
        k = 0 if sign > 0.0 else 1
        side = self._sides[k]
        if side is None:
            side = self._sides[k] = _Side(self, sign)
        return side

    def step(self, step: float, v0: float, tol: float, shift: float = 0.0, ev0: tuple | None = None):
        """The exact motion over ``step`` [s] from ``v0`` [m/s] at ``shift`` [m/s], or ``None``.

        ``tol`` [m/s] bounds the closed forms' neglected terms; ``ev0`` is ``fun(v0 - shift)`` if known.
        Returns ``(v_end, distance [m], v_eval, ev_eval)`` as :func:`relax`.
        """
        vs = self.vs + shift
        if self.direction * vs <= SPEED_FLOOR or self.direction * v0 <= 0.0:
            return None
        v = v0 - shift
        d0 = v - self.vs
        if d0 == 0.0:
            done = (0.0, 0.0)
        else:
            sign, a = (1.0, d0) if d0 > 0.0 else (-1.0, -d0)
            if a >= self._clear[sign < 0.0]:
                done = self._far(step, d0, tol, self._side(sign))
            elif a <= self._reach and self._c * a * a * a <= self._cubic * tol:  # on the derivatives: no evaluation
                done = bernoulli(d0, self.jac + self._k * d0, self.jac, step)
            else:
                done = self._near(step, d0, ev0 or self.fun(v), tol, sign)
            if done is None:
                return None
        return vs + done[0], vs * step + done[1], self.v_eval + shift, self.ev

    def moved(self, step: float, v0: float, tol: float, shift: float, eps: float):
        """The motion over ``step`` [s] from ``v0`` [m/s] for ``A - eps`` (``eps`` [m/s2]: a new weight), or ``None``.

        On the derivatives at ``v_eval`` (where ``A``, ``J`` and ``k`` are the evaluation's, exactly), no
        evaluation: with ``delta = v - v_eval`` and ``e = eps - A(v_eval)``, ``delta' = -e + J delta +
        k delta^2`` (a Riccati equation) has the stable root ``delta_s = -2 e / (sqrt(D) - J)``,
        ``D = J^2 + 4 k e``, and about it ``eta = delta - delta_s`` obeys the Bernoulli equation
        ``eta' = -sqrt(D) eta + k eta^2`` (:func:`bernoulli`). Taken only if no kink lies within the
        reach ``r = max(|delta0|, |delta_s|)`` of ``v_eval``, ``r`` is within :data:`CURVATURE_REACH` of the
        slip, and the dropped term, at most ``|c| r^3`` in ``A`` (the Lagrange remainder), moves the end speed
        by at most ``|c| r^3 / mu`` <= :data:`CURVATURE_SHARE` of ``tol``: the motion contracts at least at
        ``mu = -J - 2 |k| r`` over the reach, a contraction perturbed by a bounded term. Returns
        ``(v_end, distance [m], v_eval, ev_eval)`` as :meth:`step`, ``ev_eval`` for ``A`` (not ``A - eps``).
        """
        ve, jac, k = self.v_eval, self.jac, self._k
        eps -= self.ev[0]
        disc = jac * jac + 4.0 * k * eps
        if not disc > 0.0:
            return None
        root = math.sqrt(disc)
        ds = -2.0 * eps / (root - jac)
        d0, vm, off = v0 - shift - ve, ve + ds + shift, self.vs - ve  # off: the clear distances are from v*
        lo, hi = (d0, ds) if d0 < ds else (ds, d0)
        reach = hi if hi > -lo else -lo
        e0, mu = d0 - ds, -jac - 2.0 * (k if k > 0.0 else -k) * reach
        if (self.direction * vm <= SPEED_FLOOR or self.direction * v0 <= 0.0 or not off - self._clear[1] < lo
                or not hi < self._clear[0] + off or not reach <= self._reach or not mu > 0.0
                or self._c * reach * reach * reach > CURVATURE_SHARE * mu * tol or not k * e0 < root):
            return None
        done = bernoulli(e0, k * e0 - root, -root, step) if e0 != 0.0 else (0.0, 0.0)
        return vm + done[0], vm * step + done[1], ve + shift, self.ev

    def _near(self, step: float, d0: float, ev0: tuple, tol: float, sign: float):
        """No kink between the start and ``v*``: the Bernoulli closed form if its neglected term is within
        ``tol``, else the tail piece (to the start, if that lies within it) or :meth:`_far`."""
        s0, jac = ev0[0] / d0, self.jac
        if not s0 < 0.0:  # A(v0) must point towards v*
            return None
        if abs((ev0[1] - 2.0 * s0 + jac) * d0 / jac) <= tol and ev0[1] < 0.0:
            return bernoulli(d0, s0, jac, step)
        side = self._side(sign)
        if not side.ready() or abs(d0) > abs(side.da):
            return self._far(step, d0, tol, side, checked=True)
        tail = _tail(side.law(0), self.vs, jac, d0)
        return None if tail is None else _tail_end(d0, jac, tail, step, tol)

    def _far(self, step: float, d0: float, tol: float, side: _Side, checked: bool = False):
        """From the start down to the tail piece by the cumulated pieces and one partial piece, then the tail."""
        l0 = math.log(abs(d0))
        if not side.ready() or l0 <= side.nodes[0] or not side.extend(l0):
            return None
        i = min(bisect_right(side.nodes, l0), len(side.nodes) - 1) - 1
        law = side.law(side.segment[i])
        if not (checked or law(self.vs + d0) / d0 < 0.0):  # A(v0) must point towards v*
            return None
        part = _gauss_piece(law, self.vs, side.sign, side.nodes[i], l0)
        if part is None:
            return None
        end = _tail_end(side.da, self.jac, side.tail, step - side.t[i] - part[0], tol)
        return None if end is None else (end[0], side.x[i] + part[1] + end[1])


def relax(fun, step: float, v0: float, ev0: tuple, direction: float, tol: float, guess=None,
          breaks=lambda lo, hi: (), singular=None, accel=None):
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
        ``breaks(lo, hi)``: the speeds in ``(lo, hi)`` where ``A`` has kinks (map nodes where its law changes).
    singular : float, optional
        The speed [m/s] where ``A`` is not analytic (zero slip, ``v = U``); pieces are graded towards it.
    accel : callable, optional
        ``accel(v1, v2) -> (v -> A)``: ``A`` alone, valid between two speeds with no kink between
        (a cheaper form for the quadrature); default ``fun(v)[0]``.

    Returns
    -------
    tuple or None
        ``(v_end, distance [m], v_eval, ev_eval)``: end speed, distance covered, and the
        evaluation nearest the end (at the equilibrium) for the outputs.
    """
    root = equilibrium(fun, *(guess or (v0, ev0)), singular)
    if root is None:
        return None
    kinks = sorted(breaks(-math.inf, math.inf))
    return Relaxation(fun, root, direction, kinks, singular, accel).step(step, v0, tol, ev0=ev0)
