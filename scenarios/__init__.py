"""pig-transit co-simulation, scenarios, reports and the command line (the ``scenarios/`` folder).

Installed as ``pig_transit``. The top layer: it runs the FMUs built by
``pig_transit_fmu`` and may import ``pig_model`` for analysis.
"""
