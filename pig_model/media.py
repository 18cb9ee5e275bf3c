"""Liquid media: density and dynamic viscosity.

Values from the study, doi 10.1177/0020294020947123, "Flow
conditions" (docs/references.md): water at 20 C, 998.2 kg/m3 and 1.002e-3 Pa s; heated Daqing
crude oil, 850 kg/m3 and 0.02 Pa s ("use ... as documented, adjustable").
"""

from __future__ import annotations

from dataclasses import dataclass

from .checks import check_number
from .parameters import CRUDE_DENSITY, CRUDE_VISCOSITY, WATER_DENSITY, WATER_VISCOSITY

__all__ = ["Medium", "WATER", "CRUDE_OIL", "MEDIA", "get_medium"]


@dataclass(frozen=True)
class Medium:
    """An incompressible liquid.

    Parameters
    ----------
    name : str
        Identifier, e.g. ``"water"``.
    density : float
        Density [kg/m3], > 0.
    viscosity : float
        Dynamic viscosity [Pa s], > 0.
    """

    name: str
    density: float
    viscosity: float

    def __post_init__(self) -> None:
        for field, unit in (("density", "kg/m3"), ("viscosity", "Pa s")):
            check_number(f"medium {self.name!r}: {field}", getattr(self, field), unit, low=0.0, low_open=True)


WATER = Medium("water", density=WATER_DENSITY, viscosity=WATER_VISCOSITY)
CRUDE_OIL = Medium("crude_oil", density=CRUDE_DENSITY, viscosity=CRUDE_VISCOSITY)
MEDIA = {m.name: m for m in (WATER, CRUDE_OIL)}


def get_medium(name: str) -> Medium:
    """Return the bundled medium called ``name`` (``water`` or ``crude_oil``).

    Raises
    ------
    KeyError
        With the known names, if ``name`` is not one of them.
    """
    try:
        return MEDIA[name]
    except KeyError:
        raise KeyError(f"medium {name!r} unknown; known media: {', '.join(sorted(MEDIA))}") from None
