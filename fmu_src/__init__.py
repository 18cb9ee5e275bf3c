"""pig-transit FMU wiring (the ``fmu_src/`` folder): pythonfmu slaves, their helpers and the build.

Installed as ``pig_transit_fmu``. Imports ``pig_model`` (physics) only; never
``pig_transit`` (co-simulation, scenarios and CLI).
"""
