"""The PI bypass controller, re-exported from the physics layer (:mod:`pig_model.control`).

Scenarios run it as the SpeedController FMU; this name stays for callers of
``pig_transit.controller.PIController``.
"""

from pig_model.control import PIController

__all__ = ["PIController"]
