"""Steady PIG speed from the force balance ``F_drive = f`` (and its inverse).

The study reads the steady speed off the intersection of the driving-force
and friction curves at each bypass diameter (doi 10.1177/0020294020947123,
"What the study does"). Here the intersection is solved for, with optional
gravity on an inclined line (same, "Physics context": ``m g sin(alpha)``):

    h(v) = F_drive(d, U - v) - f(d, U - v) - m g sin(alpha) = 0 ,  v > 0.

``h`` falls with ``v`` (``F_drive`` falls with ``v`` faster than ``f``), so
the root is unique. If ``h(0) <= 0`` the flow through the hole cannot beat
friction (and gravity): the PIG stalls and the speed is zero.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from fluids.numerics import brenth  # pure Python Brent: importing scipy.optimize costs 0.5 s

from .forcemap import ForceMap, MapRangeError
from .forces import GRAVITY

__all__ = ["SteadyResult", "steady_speed", "stall_diameter", "bypass_for_speed", "check_flow_velocity", "GRAVITY"]

@dataclass(frozen=True)
class SteadyResult:
    """Steady state of one PIG.

    Attributes
    ----------
    speed : float
        Steady PIG speed ``v`` [m/s]; 0 when stalled.
    stalled : bool
        True when the drive at rest cannot beat friction and gravity.
    driving_force, friction_force : float
        ``F_drive`` and ``f`` at the steady point [N].
    slip_velocity : float
        ``w = U - v`` at the steady point [m/s].
    """

    speed: float
    stalled: bool
    driving_force: float
    friction_force: float
    slip_velocity: float


def check_flow_velocity(fmap: ForceMap, flow_velocity: float, name: str = "flow_velocity") -> float:
    """``flow_velocity`` [m/s] as a float, if it is ``> 0`` and within the slip range of ``fmap``.

    Raises
    ------
    MapRangeError
        Beyond the map's largest slip; :class:`ValueError` if not finite or ``<= 0``. Both name it by
        ``name`` (a command passes its option, ``--flow-velocity``), with the value and the range.
    """
    u = float(flow_velocity)
    hi = fmap.w_range[1]
    if not (math.isfinite(u) and 0 < u <= hi):
        error = MapRangeError if u > hi else ValueError  # beyond the map: its range error, as the README says
        raise error(f"{name} = {flow_velocity!r} m/s: must be > 0 and within the map's "
                    f"slip-velocity range (max {hi} m/s)")
    return u


def _net(fmap: ForceMap, d: float, u: float, v: float, weight: float) -> float:
    """Net forward force at speed ``v`` [N]; callers keep ``(d, u - v)`` inside the map, so the
    scalar path (which would clamp) is used for the root searches."""
    F, f, _, _ = fmap.evaluate(d, u - v)
    return F - f - weight


def steady_speed(fmap: ForceMap, bypass_diameter: float, flow_velocity: float, *,
                 inclination: float = 0.0, mass: float = 0.0, xtol: float = 1e-10) -> SteadyResult:
    """Steady speed of a PIG with bypass diameter ``d`` in flow ``U``.

    Parameters
    ----------
    fmap : ForceMap
        Force map, configured for the fluid density, ``mu`` and ``N2``.
    bypass_diameter : float
        ``d`` [m], inside the map's range.
    flow_velocity : float
        Bulk fluid velocity ``U`` [m/s], ``> 0``.
    inclination : float, optional
        Pipe inclination ``alpha`` [rad], positive uphill.
    mass : float, optional
        PIG mass [kg] for the gravity term (0 ignores gravity).
    xtol : float, optional
        Absolute tolerance on the speed [m/s].

    Returns
    -------
    SteadyResult

    Raises
    ------
    ValueError
        For a flow velocity outside ``(0, w_max]``.
    MapRangeError
        For a bypass diameter outside the map.
    """
    u = check_flow_velocity(fmap, flow_velocity)
    d = float(bypass_diameter)
    fmap.forces(d, u)  # raises MapRangeError for d outside the map
    weight = mass * GRAVITY * math.sin(inclination)
    if _net(fmap, d, u, 0.0, weight) <= 0.0:
        F, f, _, _ = fmap.forces(d, u)
        return SteadyResult(0.0, True, float(F), float(f), u)
    v_hi = u - fmap.w_range[0]  # the map's most negative slip
    if _net(fmap, d, u, v_hi, weight) > 0.0:
        raise MapRangeError(f"steady speed for d={d} m, U={u} m/s lies beyond the map "
                            f"(slip below {fmap.w_range[0]} m/s)")
    v = brenth(lambda s: _net(fmap, d, u, s, weight), 0.0, v_hi, xtol=xtol, rtol=1e-15)
    F, f, _, _ = fmap.forces(d, u - v)
    return SteadyResult(v, False, float(F), float(f), u - v)


def stall_diameter(fmap: ForceMap, flow_velocity: float, *, inclination: float = 0.0,
                   mass: float = 0.0) -> float | None:
    """Smallest bypass diameter [m] at which the PIG stalls in flow ``U`` [m/s].

    Solves ``F_drive(d, U) = f(d, U) + m g sin(alpha)`` for ``d``; returns
    ``None`` if the PIG still moves at the map's largest ``d``, and the
    map's smallest ``d`` if it stalls even there.
    """
    u = check_flow_velocity(fmap, flow_velocity)
    weight = mass * GRAVITY * math.sin(inclination)
    lo, hi = fmap.d_range

    def g(d):
        return _net(fmap, d, u, 0.0, weight)

    if g(hi) > 0.0:
        return None
    if g(lo) <= 0.0:
        return lo
    return brenth(g, lo, hi, xtol=1e-10)


def bypass_for_speed(fmap: ForceMap, target_speed: float, flow_velocity: float, *,
                     inclination: float = 0.0, mass: float = 0.0, name: str = "target_speed") -> float:
    """Bypass diameter [m] that gives the steady speed ``target_speed`` [m/s] in flow ``U``.

    The steady speed falls monotonically with ``d``, so this is a bracketed
    root search between the map's smallest ``d`` and the stall diameter.

    Raises
    ------
    ValueError
        If the target cannot be reached inside the map, naming it by ``name``
        (a command passes its option, ``--target-speed``), with the reachable
        speed range.
    """
    u = check_flow_velocity(fmap, flow_velocity)
    target = float(target_speed)
    lo, hi = fmap.d_range
    d_stall = stall_diameter(fmap, u, inclination=inclination, mass=mass)
    if d_stall is not None:
        hi = d_stall

    def speed(d):
        return steady_speed(fmap, d, u, inclination=inclination, mass=mass).speed

    v_max = speed(lo)
    v_min = 0.0 if d_stall is not None else speed(hi)
    if not (math.isfinite(target) and v_min < target < v_max):
        raise ValueError(
            f"{name} = {target_speed!r} m/s: reachable steady speeds at U = {u} m/s with "
            f"d in [{lo}, {fmap.d_range[1]}] m are ({v_min:.4g}, {v_max:.4g}) m/s"
        )
    return brenth(lambda d: speed(d) - target, lo, hi, xtol=1e-9)
