"""Barotropic fluids for the compressible line: an isothermal ideal gas or a slightly compressible liquid.

Both are written as a linear pressure-density law per cell::

    p = p_ref + a^2 (rho - rho_ref)

* **Isothermal ideal gas**: ``p = rho R T``, i.e. ``a^2 = R T`` (the
  isothermal sound speed), ``p_ref = rho_ref = 0``. Isothermal flow is the
  usual assumption for long buried gas lines, whose gas stays at the ground
  temperature (Wylie and Streeter, *Fluid Transients in Systems*, 1993,
  Prentice Hall, on gas transients); heat transfer and real-gas
  (compressibility factor) effects are not modelled.
* **Slightly compressible liquid**: density ``rho_ref`` at ``p_ref`` and a
  pressure-wave speed ``a``, given directly or from Korteweg's formula for a
  thin-walled elastic pipe anchored against axial movement (Ghidaoui et al.,
  "A review of water hammer theory and practice", Appl. Mech. Rev. 58(1),
  49-76, 2005, doi:10.1115/1.1828050, section on the wave speed, with the
  anchoring factor ``c1 = 1``)::

      a = sqrt( (K / rho) / (1 + K D / (E e)) )

  The ``rho`` of the law is then the mass per unit pipe volume, wall
  stretch included, so the mass of a cell is exact to first order in ``p``.

Gas presets: the molar masses and viscosities of :mod:`pig_model.parameters`
(IUPAC standard atomic weights, doi 10.1515/pac-2019-0603; NIST Chemistry
WebBook, doi 10.18434/T4D303) with the molar gas constant of
``fluids.constants``; the "typical natural gas" is a lean gas of specific
gravity 0.60.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from fluids.constants import R as MOLAR_GAS_CONSTANT

from . import parameters as par
from .checks import check_number

__all__ = ["IdealGas", "Liquid", "korteweg_wave_speed", "GASES", "get_gas"]

@dataclass(frozen=True)
class IdealGas:
    """An isothermal ideal gas ``p = rho R T``.

    Parameters
    ----------
    name : str
        Identifier.
    gas_constant : float
        Specific gas constant ``R`` [J/(kg K)], > 0.
    temperature : float
        Gas temperature [K], > 0.
    viscosity : float
        Dynamic viscosity [Pa s], > 0.
    """

    name: str
    gas_constant: float
    temperature: float = par.GAS_TEMPERATURE
    viscosity: float = par.METHANE_VISCOSITY

    reference_pressure = 0.0
    reference_density = 0.0

    def __post_init__(self) -> None:
        check_number("gas_constant", self.gas_constant, "J/(kg K)", low=0.0, low_open=True)
        check_number("gas_temperature", self.temperature, "K", low=0.0, low_open=True)
        check_number("fluid_viscosity", self.viscosity, "Pa s", low=0.0, low_open=True)

    def wave_speed_squared(self, bore: np.ndarray, wall_thickness: np.ndarray) -> np.ndarray:
        """``a^2 = R T`` [m2/s2] per cell (the same in every bore)."""
        return np.full(np.shape(bore), self.gas_constant * self.temperature)


@dataclass(frozen=True)
class Liquid:
    """A slightly compressible liquid with a wave speed, given or from Korteweg's formula.

    Parameters
    ----------
    name : str
        Identifier.
    density : float
        Density at ``reference_pressure`` [kg/m3], > 0.
    viscosity : float
        Dynamic viscosity [Pa s], > 0.
    wave_speed : float, optional
        Pressure-wave speed in the pipe [m/s], > 0; else from the next two.
    bulk_modulus : float, optional
        Liquid bulk modulus ``K`` [Pa], > 0.
    youngs_modulus : float, optional
        Pipe wall Young's modulus ``E`` [Pa], > 0.
    reference_pressure : float
        Pressure at which the density is ``density`` [Pa] (default 1 bar, about atmospheric).
    """

    name: str
    density: float
    viscosity: float
    wave_speed: float | None = None
    bulk_modulus: float | None = None
    youngs_modulus: float | None = None
    reference_pressure: float = 1.0e5

    def __post_init__(self) -> None:
        check_number("fluid_density", self.density, "kg/m3", low=0.0, low_open=True)
        check_number("fluid_viscosity", self.viscosity, "Pa s", low=0.0, low_open=True)
        check_number("reference_pressure", self.reference_pressure, "Pa")
        if self.wave_speed is not None:
            check_number("wave_speed", self.wave_speed, "m/s", low=0.0, low_open=True)
        elif self.bulk_modulus is None or self.youngs_modulus is None:
            raise ValueError("liquid: give wave_speed [m/s], or bulk_modulus [Pa] and youngs_modulus [Pa]")
        else:
            check_number("bulk_modulus", self.bulk_modulus, "Pa", low=0.0, low_open=True)
            check_number("youngs_modulus", self.youngs_modulus, "Pa", low=0.0, low_open=True)

    @property
    def reference_density(self) -> float:
        """Density at the reference pressure [kg/m3]."""
        return self.density

    def wave_speed_squared(self, bore: np.ndarray, wall_thickness: np.ndarray) -> np.ndarray:
        """``a^2`` [m2/s2] per cell: the given wave speed, or Korteweg's in each bore and wall."""
        if self.wave_speed is not None:
            return np.full(np.shape(bore), self.wave_speed ** 2)
        return korteweg_wave_speed(self.density, self.bulk_modulus, bore, wall_thickness,
                                   self.youngs_modulus) ** 2


def korteweg_wave_speed(density, bulk_modulus, bore, wall_thickness, youngs_modulus):
    """Korteweg's wave speed [m/s] in a thin-walled elastic pipe (Ghidaoui et al. 2005, ``c1 = 1``).

    Parameters
    ----------
    density : float
        Liquid density [kg/m3].
    bulk_modulus : float
        Liquid bulk modulus [Pa].
    bore, wall_thickness : float or ndarray
        Inner diameter and wall thickness [m], > 0.
    youngs_modulus : float
        Wall Young's modulus [Pa].
    """
    e = np.asarray(wall_thickness, dtype=float)
    if np.any(~np.isfinite(e)) or np.any(e <= 0.0):
        bad = e.flat[int(np.argmax(~np.isfinite(e.ravel()) | (e.ravel() <= 0.0)))]
        check_number("wall_thickness", bad, "m", low=0.0, low_open=True)
    return np.sqrt(bulk_modulus / density / (1.0 + bulk_modulus * np.asarray(bore) / (youngs_modulus * e)))


def _gas(name: str, molar_mass: float, viscosity: float) -> IdealGas:
    return IdealGas(name, MOLAR_GAS_CONSTANT / molar_mass, par.GAS_TEMPERATURE, viscosity)


GASES = {g.name: g for g in (
    _gas("nitrogen", par.NITROGEN_MOLAR_MASS, par.NITROGEN_VISCOSITY),
    _gas("methane", par.METHANE_MOLAR_MASS, par.METHANE_VISCOSITY),
    _gas("natural_gas", par.NATURAL_GAS_MOLAR_MASS, par.NATURAL_GAS_VISCOSITY),
)}
"""Gas presets at ``GAS_TEMPERATURE``: ``R`` [J/(kg K)] from the molar mass [kg/mol], viscosity [Pa s]."""


def get_gas(name: str, temperature: float | None = None) -> IdealGas:
    """The preset gas ``name`` (nitrogen, methane, natural_gas), optionally at another temperature [K].

    Raises
    ------
    KeyError
        With the known names.
    """
    try:
        gas = GASES[name]
    except KeyError:
        raise KeyError(f"gas {name!r} unknown; known gases: {', '.join(sorted(GASES))}") from None
    if temperature is None:
        return gas
    return IdealGas(gas.name, gas.gas_constant, temperature, gas.viscosity)
