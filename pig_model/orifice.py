"""A force map from an orifice law for the bypass holes, for gas or any fluid at any slip (``pig-transit map orifice``).

The fluid approaching the PIG at the slip velocity ``w = U - v`` over the
pipe area ``A`` passes through the bypass holes of total area ``A_h``; the
holes act as an orifice with loss coefficient ``K`` (a sharp-edged orifice
or short tube, the law of the study's driving force with ``n = 2``)::

    dp = K (rho / 2) (Q_bypass / A_h)^2 sign(w),   Q_bypass = A w
    F_drive = dp (A - A_h)

The map's diameter axis ``d`` is the diameter of one hole of the same total
area, ``A_h = pi d^2 / 4``: the PIG's holes (``holes`` of ``hole_diameter``)
sit at ``d_eq = hole_diameter sqrt(holes)``, and the axis spans ``d_eq``
times :data:`D_FACTORS` (rounded to 0.1 mm, as the file stores them) so a
bypass valve can vary it. The seal force
``N1(dp)`` is the study's calibrated seal law (``pig_model.forces.FrictionLaw``
with the coefficients of :func:`pig_model.calibrate.fit_laws`), its lever
scaled with the pipe area to the given bore (our assumption: similar seals).
The slip axis reaches :data:`MAX_SLIP` by default, above the tens of m/s of
a gas surge.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from types import MappingProxyType

import numpy as np

from .calibrate import fit_laws
from .checks import check_number
from .forcemap import ForceMap, MapMetadata
from .forces import FrictionLaw
from .geometry import REFERENCE_GEOMETRY, circle_area
from .parameters import FRICTION_COEFFICIENT, SEAL_CONTACT_FORCE

__all__ = ["orifice_map", "orifice_pressure_drop", "D_FACTORS", "MAX_SLIP", "SLIP_NODES"]

D_FACTORS = (0.6, 0.8, 1.0, 1.2, 1.4)
"""Map diameters [1] as multiples of the PIG's equivalent hole diameter (those below the bore)."""
MAX_SLIP = 60.0
"""Default largest slip velocity of the map [m/s]."""
SLIP_NODES = (0.05, 0.1, 0.2, 0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 40.0)
"""Positive slip nodes [m/s] below the largest (the map interpolates power laws: the quadratic law is exact)."""


def orifice_pressure_drop(w, d, loss_coefficient: float, density: float, pipe_diameter: float):
    """``dp`` [Pa] of the orifice law at slip ``w`` [m/s] through one equivalent hole of diameter ``d`` [m]."""
    w = np.asarray(w, dtype=float)
    ratio = (pipe_diameter / np.asarray(d, dtype=float)) ** 2  # A / A_h
    return loss_coefficient * 0.5 * density * (ratio * w) ** 2 * np.sign(w)


def _orifice_axes(holes: int, d_h: float, bore: float, top: float,
                  names: Mapping[str, str]) -> tuple[np.ndarray, np.ndarray]:
    """The map's bypass diameters [m] around the holes' equivalent diameter and its slip nodes [m/s] to ``top``;
    a refusal names the parameters by ``names``."""
    d_eq = d_h * math.sqrt(holes)
    if d_eq >= bore:
        holes_n, d_n, bore_n = (names.get(k, k) for k in ("holes", "hole_diameter", "pipe_diameter"))
        raise ValueError(f"{holes_n} = {holes}, {d_n} = {d_h!r} m: the holes' area (one hole of {d_eq:.4g} m) "
                         f"must be below the bore's ({bore_n} = {bore!r} m)")
    d_axis = np.unique(np.round([f * d_eq for f in D_FACTORS if f * d_eq < bore], 4))  # as the file writes it
    positive = [w for w in SLIP_NODES if w < top] + [top]
    return d_axis, np.array([-w for w in reversed(positive)] + [0.0] + positive)


INPUT_RANGES = {"holes": ("", 1), "hole_diameter": ("m", 0.0), "loss_coefficient": ("1", 0.0),
                "pipe_diameter": ("m", 0.0), "density": ("kg/m3", 0.0), "max_slip": ("m/s", 1.0)}
"""Each input of :func:`orifice_map`: its unit and its lower bound (``holes`` a whole number ``>= 1``, the
others ``>`` it)."""


def _checked(names: Mapping[str, str], **given) -> tuple:
    """The inputs ``given`` of :func:`orifice_map` checked (:data:`INPUT_RANGES`), in its order; a refusal
    names each by ``names`` (or itself)."""
    return tuple(check_number(names.get(key, key), given[key], unit, low=low, low_open=key != "holes",
                              integer=key == "holes") for key, (unit, low) in INPUT_RANGES.items())


def orifice_map(holes: int, hole_diameter: float, loss_coefficient: float, pipe_diameter: float,
                density: float, medium: str = "gas", max_slip: float = MAX_SLIP, *,
                names: Mapping[str, str] = MappingProxyType({})) -> ForceMap:
    """The force map of a PIG whose bypass is ``holes`` holes of ``hole_diameter`` [m] with loss ``K`` [1].

    Parameters
    ----------
    holes : int
        Number of bypass holes, >= 1.
    hole_diameter : float
        Diameter of each hole [m], > 0; the holes' area must be below the bore's.
    loss_coefficient : float
        Orifice loss coefficient ``K`` [1], > 0.
    pipe_diameter : float
        Pipe bore [m], > 0.
    density : float
        Reference density of the map [kg/m3], > 0 (PigTransit rescales to the local density).
    medium : str
        Name written into the map.
    max_slip : float
        Largest slip velocity of the map [m/s], > 1.
    names : mapping, optional
        How a refusal names each parameter (a command passes its options: ``{"holes": "--holes", ...}``);
        a parameter missing from it is named as itself.

    Raises
    ------
    ValueError
        Naming the value (by ``names``), if one is out of range.
    """
    holes, d_h, k, bore, rho, top = _checked(names, holes=holes, hole_diameter=hole_diameter,
                                             loss_coefficient=loss_coefficient, pipe_diameter=pipe_diameter,
                                             density=density, max_slip=max_slip)
    d_axis, w_axis = _orifice_axes(holes, d_h, bore, top, names)
    dd, ww = np.meshgrid(d_axis, w_axis, indexing="ij")
    dp = orifice_pressure_drop(ww, dd, k, rho, bore)
    drive = dp * (circle_area(bore) - circle_area(dd))
    laws = fit_laws()
    seal = FrictionLaw(laws.pressure_factor * (bore / REFERENCE_GEOMETRY.pipe_diameter) ** 2,
                       laws.pressure_exponent)
    meta = MapMetadata(medium=medium, reference_density=rho, pipe_diameter=bore,
                       seal_force_exponent=laws.pressure_exponent, friction_coefficient=FRICTION_COEFFICIENT,
                       seal_contact_force=SEAL_CONTACT_FORCE,
                       source=(f"pig-transit orifice law: {holes} holes of {d_h!r} m, K = {k!r}, "
                               f"bore {bore!r} m (pig_model/orifice.py)"))
    return ForceMap(d_axis, w_axis, drive, seal.seal_pressure_force(dp), meta)
