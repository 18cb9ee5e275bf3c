"""Co-simulation master: PipelineFlow, PigTransit and SpeedController coupled on fmpy's FMU2Slave API.

At every communication point (fixed step ``h``, Jacobi coupling: every FMU
sees the others' outputs from the start of the step) the values move as the
table :data:`COUPLINGS` says, by variable name:

* the PIG gets ``fluid_velocity`` and ``inclination`` from the line's
  ``fluid_velocity_at_pig`` and ``inclination_at_pig``, and its
  ``bypass_diameter`` from the master (fixed, or sized for a target speed)
  or, for a scenario with a controller, from the SpeedController FMU's
  output (:data:`CONTROLLER_COUPLINGS`), which gets the PIG's speed;
* the line gets ``pig_position`` and ``pig_pressure_drop`` from the PIG.

Every scenario is thus a pure FMU system (``pig-transit export-ssp`` writes it
as an SSP archive).

Each trace column is bound by name to an FMU variable or a master value in
:data:`TRACE_BINDINGS`; the columns the FMUs do not output (pressures either
side of the PIG on a rigid line, elevation, receiver pressure) are derived after
the run by :func:`_derived_columns`. The run stops when the PIG arrives at the receiver
or at the stop time. Values move through ctypes arrays, one
``fmi2SetReal``/``fmi2GetReal`` call per FMU, kind and step; the arrays are
laid out from the names, so no position has to line up by hand.

Progress display is the caller's: ``run_scenario(..., progress=callback)``
calls ``callback(time [s], position [m])`` after every step.
"""

from __future__ import annotations

import math
import tempfile
import time as _time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2Boolean,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
    fmi2Real,
    fmi2ValueReference,
    fmi2Warning,
)

from pig_model.compressible import INLET_COLUMNS, PRESSURE_PROBES
from pig_model.control import PIController
from pig_model.forcemap import MapRangeError
from pig_model.forces import GRAVITY
from pig_model.geometry import circle_area
from pig_model.mapio import load_map
from pig_model.profile import load_profile
from pig_model.steady import bypass_for_speed, steady_speed

from .config import Scenario, ScenarioError, check_run_times
from .interrupts import deferred

__all__ = ["TransitResult", "run_scenario", "TRACE_COLUMNS", "TRACE_BINDINGS", "COUPLINGS", "CONTROLLER_COUPLINGS",
           "COMPRESSIBLE_COUPLINGS", "COMPRESSIBLE_TRACE_BINDINGS", "trace_bindings", "SimulationError",
           "FmuRefusalError", "launch_bias", "LAUNCH_FRACTION", "LAUNCH_SUBSTEPS", "LAUNCH_SPAN", "launch_substep",
           "extract_fmus", "FmuInstances", "step_refinement", "held_step", "StepCounts", "line_start", "LINE_FMUS",
           "checked_times", "RUN_TIME_NAMES", "scenario_time_names"]

COUPLINGS = (
    # (FMU input, source): "fmu.variable" names; "master.*" are the master's own values
    ("pig.fluid_velocity", "line.fluid_velocity_at_pig"),
    ("pig.inclination", "line.inclination_at_pig"),
    ("pig.bypass_diameter", "master.bypass_diameter"),
    ("line.pig_position", "pig.position"),
    ("line.pig_pressure_drop", "pig.pressure_drop"),
)
"""What each FMU input receives at every communication point."""

CONTROLLER_COUPLINGS = (
    ("pig.bypass_diameter", "ctrl.bypass_diameter"),
    ("ctrl.speed", "pig.speed"),
)
"""With a controller: these replace the ``pig.bypass_diameter`` coupling of :data:`COUPLINGS`."""


COMPRESSIBLE_COUPLINGS = (
    ("line.pig_speed", "pig.speed"),
    ("pig.fluid_density", "line.fluid_density_at_pig"),
    ("pig.pipe_inner_diameter", "line.inner_diameter_at_pig"),
)
"""With ``pipeline.model = "compressible"``: added to :data:`COUPLINGS` (the CompressibleLine FMU's PIG
speed input: a moving PIG displaces fluid; the PIG follows the local density and bore). The PIG's other
inputs come from the same outputs as from PipelineFlow. On the rigid line the PIG keeps the scenario's
density and the map's bore (``pipe_inner_diameter`` 0)."""


LINE_FMUS = {"rigid": "PipelineFlow", "compressible": "CompressibleLine"}
"""The line FMU of each ``pipeline.model``."""


def couplings(with_controller: bool, compressible: bool = False) -> tuple:
    """The couplings of a scenario with or without the SpeedController FMU, on a rigid or compressible line."""
    links = COUPLINGS + (COMPRESSIBLE_COUPLINGS if compressible else ())
    if not with_controller:
        return links
    return tuple(c for c in links if c[0] != "pig.bypass_diameter") + CONTROLLER_COUPLINGS

TRACE_BINDINGS = (
    # (column, unit, source); source None: derived after the run by _derived_columns
    ("time", "s", "master.time"),
    ("position", "m", "pig.position"),
    ("speed", "m/s", "pig.speed"),
    ("acceleration", "m/s2", "pig.acceleration"),
    ("driving_force", "N", "pig.driving_force"),
    ("friction_force", "N", "pig.friction_force"),
    ("pressure_drop", "Pa", "pig.pressure_drop"),
    ("flow_rate", "m3/s", "line.flow_rate"),
    ("inlet_pressure", "Pa", "line.inlet_pressure"),
    ("pressure_upstream", "Pa", None),
    ("pressure_downstream", "Pa", None),
    ("receiver_pressure", "Pa", None),
    ("elevation", "m", None),
    ("bypass_diameter", "m", "pig.bypass_diameter"),
    ("fluid_velocity", "m/s", "pig.fluid_velocity"),
    ("inclination", "rad", "pig.inclination"),
    ("stuck", "1", "pig.stuck"),
    ("out_of_map", "1", "pig.out_of_map"),
)
"""Trace columns. Row ``k`` is the communication point ``t_k``, after the step ending there (row 0: the start):
an output of an FMU (``pig.pressure_drop``, ``line.inlet_pressure``) is its value at ``t_k``, and an input
(``pig.fluid_velocity``) the value it held over that step (row 0: over the first step). Jacobi coupling: over
the step each FMU held the others' outputs of row ``k - 1``, so the line's outputs of row ``k`` answer the PIG's
position and ``pressure_drop`` of row ``k - 1`` (at row 0 its start values: no drop), not those of the same row.
On a rigid line of one bore ``pressure_upstream - pressure_downstream`` of row ``k`` is thus ``pressure_drop``
of row ``k - 1`` and 0 at row 0 (:func:`_rigid_column_pressures`); on a compressible line they are the line's
pressures either side of the PIG, which take the drop up through its cells (not equal to any row's drop)."""

TRACE_COLUMNS = tuple((name, unit) for name, unit, _ in TRACE_BINDINGS)
"""``(name, unit)`` of every trace column, in order."""

COMPRESSIBLE_TRACE_BINDINGS = (
    ("pressure_upstream", "Pa", "line.pressure_upstream_of_pig"),
    ("pressure_downstream", "Pa", "line.pressure_downstream_of_pig"),
    ("outlet_pressure", "Pa", "line.outlet_pressure"),
    ("fluid_density", "kg/m3", "line.fluid_density_at_pig"),
    ("inlet_mass_flow", "kg/s", "line.inlet_mass_flow"),
    ("outlet_mass_flow", "kg/s", "line.outlet_mass_flow"),
    ("line_mass", "kg", "line.line_mass"),
    *((f"pressure_profile_{k:02d}", "Pa", f"line.pressure_profile_{k:02d}") for k in range(PRESSURE_PROBES)),
)
"""A compressible line's columns: the pressures either side of the PIG from the line FMU itself
(in place of :func:`_rigid_column_pressures`' rigid-column values), then the extra columns, after
:data:`TRACE_COLUMNS`; ``pressure_profile_kk`` is the pressure at ``x = kk L / (PRESSURE_PROBES - 1)``."""


def trace_bindings(compressible: bool) -> tuple:
    """The trace bindings of a rigid (:data:`TRACE_BINDINGS`) or compressible line."""
    if not compressible:
        return TRACE_BINDINGS
    own = {name: source for name, _, source in COMPRESSIBLE_TRACE_BINDINGS}
    base = tuple((n, u, own.get(n, src)) for n, u, src in TRACE_BINDINGS)
    return base + tuple(b for b in COMPRESSIBLE_TRACE_BINDINGS if b[0] not in {n for n, _, _ in base})

LAUNCH_SUBSTEPS = 1000
"""Launch sub-steps [1] per span: while the PIG is launching inside the first communication step, a step from
``t`` [s] is a launch sub-step of :func:`launch_substep`, ``min(h, max(t, LAUNCH_SPAN)) / LAUNCH_SUBSTEPS``."""
LAUNCH_SPAN = 1.0
"""The start of a launch [s] stepped alike whatever the communication step ``h`` [s]: a step up to it is split
into :data:`LAUNCH_SUBSTEPS` launch sub-steps of ``h / 1000``; a longer one into sub-steps of
``LAUNCH_SPAN / 1000`` (1 ms) up to ``t = LAUNCH_SPAN``, then of a thousandth of the time since launch (each
0.1 % longer than the one before, at most ``h / 1000``): about ``1000 (1 + ln(h / LAUNCH_SPAN))`` sub-steps at
most (6,301 at 200 s), not ``1000 h / LAUNCH_SPAN``. So a launch that ends inside the first second
(``paper_water``: 95 % of the steady speed after 0.0455 s) is stepped the same at every ``h`` from 1 s up, and
its figures do not depend on ``h``; before, sub-steps of ``h / 1000`` put it at 0.19 s at ``--step 200`` (one
0.2 s sub-step). Our choice: the bundled scenarios' longest step, 1 s."""
LAUNCH_FRACTION = 0.95
"""The launch ends when the PIG first reaches this fraction [1] of its steady speed at the launch conditions."""
FINE_ACCELERATION = 1.0
"""``|acceleration|`` [m/s2] of the PIG above which it counts as in a transient (stopping, breaking out,
surging): with ``run.held_step`` the master steps at ``held_step`` then, as while the PIG is held. Our
assumption: 100 times the PIG's accelerations in steady travel on a gas line (at most 0.012 m/s2 as it crosses
cells, between 3500 and 3900 s of ``pig-transit run gas_surge``); the Jacobi exchange of a slow PIG with a
small bypass in gas diverges at 0.5 s steps as a held one does."""
FINE_HOLD = 5.0
"""Time [s] the master keeps stepping at ``run.held_step`` after the PIG was last held or in a transient: our
assumption, ten acoustic times of a 200 m gas cell (``dx / a``, 0.54 s), so the line's answer to a stop, a
break-out or a bore change has settled before the steps grow."""
STEP_SNAP = 1e-9
"""Shortest remainder [1, relative to the communication step ``h``] a step may leave before the next grid point
``k h`` or the stop time: a step that would end closer than ``STEP_SNAP h`` below either ends on it instead, and
a time that close below a grid point counts as on it. It bounds the rounding that launch sub-steps and held
steps add up (4.2e-14 s, 1.7e-14 ``h``, after 1,000 held steps of 0.0025 s in a 2.5 s step; 1.5e-14 s after the
1,000 launch sub-steps and held steps of 0.00064 s in a 0.64 s step) and
that of ``k h`` against a stop time (``3 * 0.3`` is 1.1e-16 s below 0.9 s): without it the master would step
the FMUs by that much."""
UNIFORM_BORE = 1e-12
"""Relative bore spread [1] below which a line counts as one bore (pressures either side of the PIG exact)."""


class SimulationError(RuntimeError):
    """An FMU refused to initialise or to step; the message carries its log."""


class FmuRefusalError(SimulationError):
    """An FMU refused the scenario's start values (at initialisation, before any step); the message is
    ``"<FMU> refused the scenario: <its log>"``.

    A sweep records it as a refused run, as a value the scenario schema refuses; any other
    :class:`SimulationError` (a failed step) is an error.
    """


@dataclass(frozen=True)
class StepCounts:
    """The steps :func:`_simulate` took, by the kind it chose for each as it took it.

    Attributes
    ----------
    steps : int
        Every step [1] (one trace row after the launch row each).
    held_step : float or None
        The held step [s] the master stepped at while the PIG was held or in a transient (``run.held_step``,
        at most the communication step); ``None`` without one (also for an archive run at fixed steps).
    held : int
        The steps [1] taken at ``held_step``: one that would pass a grid point or the stop time, or end less
        than ``STEP_SNAP h`` short of it, ends there.
    launch : int
        The launch sub-steps [1] (:func:`launch_substep` inside the first step while the PIG launches; one
        that would pass ``h`` or the stop time, or end less than ``STEP_SNAP h`` short of it, ends there).

    The other ``steps - held - launch`` steps are on the grid of the communication step (a step cut short
    by the stop time, or ending on the grid after held steps, included).
    """

    steps: int
    held_step: float | None
    held: int
    launch: int


@dataclass
class TransitResult:
    """A finished transit: the trace (one array per column of ``TRACE_COLUMNS``) and facts.

    Times [s], lengths [m], speeds [m/s]; ``launch_steady_speed`` is the local equilibrium speed at the
    launch conditions (NaN if the map does not reach it). ``step_counts`` are the steps as the master counted
    them (:class:`StepCounts`); ``None`` for a result made elsewhere without them (the report then counts
    the steps from the trace but not their kinds).
    """

    scenario: Scenario
    trace: dict
    line_length: float
    arrived: bool
    arrival_time: float
    initial_bypass_diameter: float
    wall_time: float
    step: float
    messages: list = field(default_factory=list)
    initial_speed: float = 0.0
    launch_steady_speed: float = math.nan
    step_counts: StepCounts | None = None

    def warnings(self) -> list[str]:
        """Each distinct warning the FMUs logged during the run, ``"<instance>: <message>"``, in order."""
        return list(dict.fromkeys(f"{name}: {m}" for name, status, m in self.messages if status == FMI_WARNING))


FMI_WARNING = fmi2Warning
"""``fmi2Warning``, the status of an FMU's log message that warns (the run goes on)."""
PYTHONFMU_REFUSAL = "Fatal py exception encountered"
"""The start of the line pythonfmu logs for an exception leaving a slave method (our FMUs' refusals)."""


class _Slave:
    """One FMU instance: its model description, log and fmpy handle."""

    def __init__(self, path: Path, name: str, messages: list, unzipdir: Path):
        if Path(path).is_dir():  # extracted before (extract_fmus): instantiated in place
            unzipdir = path
        else:
            extract(str(path), unzipdir=str(unzipdir))
        self.md = read_model_description(str(unzipdir))
        self.name = name
        self.messages = messages  # this run's log: replaced when a reused instance starts another run
        self.vars = {v.name: v for v in self.md.modelVariables}

        def logger(env, instance, status, category, message):
            self.messages.append((name, status, message.decode(errors="replace")))

        self._cb = fmi2CallbackFunctions()
        self._cb.logger = fmi2CallbackLoggerTYPE(logger)
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=str(unzipdir),
                             modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=name)
        try:
            self.fmu.instantiate(loggingOn=True, callbacks=self._cb)
        except Exception as exc:  # fmpy's bare Exception for fmi2Instantiate's NULL: the reason is in the log
            raise SimulationError(f"{self.md.coSimulation.modelIdentifier} ({name}) could not be instantiated: "
                                  f"{self.log()}") from exc

    def log(self, level: int = 3) -> str:
        """This FMU's logged messages at ``level`` (3 error, 2 discard...) or worse, joined.

        pythonfmu logs its own line for every refusal, after the FMU's (``Fatal py exception encountered:
        [method] PyObject_CallMethod`` and ``unknown error``): it says nothing the FMU's message does not, so it
        is left out, unless it is the only message (an FMU that is not ours, or a fault of ours).
        """
        lines = [m for n, st, m in self.messages if n == self.name and st >= level]
        own = [m for m in lines if not m.startswith(PYTHONFMU_REFUSAL)]
        return "; ".join(own or lines) or "no message logged"

    def start(self, values: dict, label: str) -> None:
        """Set the start values and initialise; a refusal raises :class:`FmuRefusalError` with the log."""
        f = self.fmu
        try:
            f.setupExperiment(startTime=0.0)
            f.enterInitializationMode()
            for key, value in values.items():
                if self.vars[key].type == "String":
                    f.setString([self.vars[key].valueReference], [str(value)])
                else:
                    f.setReal([self.vars[key].valueReference], [float(value)])
            f.exitInitializationMode()
        except FMICallException as exc:
            raise FmuRefusalError(f"{label} refused the scenario: {self.log()}") from exc
        if any(st >= 3 for n, st, _ in self.messages if n == self.name):
            raise FmuRefusalError(f"{label} refused the scenario: {self.log()}")

    def close(self):
        try:
            self.fmu.terminate()
        except FMICallException:  # a refused instance may not terminate cleanly; free it anyway
            pass
        self.fmu.freeInstance()

    def reset(self) -> bool:
        """End the run and ``fmi2Reset``: the instance is as instantiated again; False if the FMU refused."""
        try:
            self.fmu.terminate()
            self.fmu.reset()
        except FMICallException:
            return False
        return True


class FmuInstances:
    """FMU instances kept between the runs of one process, reset between them rather than made afresh.

    ``run_scenario(..., instances=pool)`` takes its instances from ``pool``;
    after a run that completed they are terminated and reset (``fmi2Reset``,
    FMI 2.0 section 2.1.6: the instance returns to the state right after
    ``fmi2Instantiate``, every variable at its start value; pythonfmu serves
    it by a new instance of the slave class) and kept for the next run.
    After a run that raised, or a refused reset, they are freed and the next
    run makes fresh ones. Making an instance costs more than a short run and
    leaves memory behind in the process (pythonfmu executes the slave script
    anew for each instance; bench/sweep.py measures both).

    Parameters
    ----------
    fmu_dir : Path
        A folder from :func:`extract_fmus` (``<name>.fmu/`` folders: the instances are made in place), or
        of built ``<name>.fmu`` files (extracted once into a temporary folder, removed by :meth:`close`).
    """

    def __init__(self, fmu_dir: Path):
        self._tmp = None
        self.folder = Path(fmu_dir)
        if any(p.is_file() for p in self.folder.glob("*.fmu")):
            self._tmp = tempfile.TemporaryDirectory(prefix="pig-transit-fmus-")
            self.folder = extract_fmus(fmu_dir, Path(self._tmp.name))
        self._kept: dict[tuple[str, str], _Slave] = {}

    def __enter__(self) -> FmuInstances:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def take(self, model: str, name: str, messages: list) -> _Slave:
        """An instance of the FMU ``model`` named ``name``, as instantiated, logging into ``messages``."""
        slave = self._kept.pop((model, name), None)
        if slave is None:
            return _Slave(self.folder / f"{model}.fmu", name, messages, self.folder / f"{model}.fmu")
        slave.messages = messages
        return slave

    def give_back(self, slaves: dict[str, _Slave], reuse: bool) -> None:
        """Reset and keep ``slaves`` (by role) when ``reuse``, else free them."""
        for slave in slaves.values():
            if reuse and slave.reset():
                self._kept[slave.md.coSimulation.modelIdentifier, slave.name] = slave
            else:
                slave.close()

    def close(self) -> None:
        """Free every kept instance (and remove the temporary folder)."""
        for slave in self._kept.values():
            slave.fmu.freeInstance()
        self._kept.clear()
        if self._tmp is not None:
            self._tmp.cleanup()
            self._tmp = None


class _Port:
    """Named variables of one kind (Real or Boolean) of one FMU, moved in one C call.

    ``values[k]`` belongs to ``names[k]``; :meth:`slot` gives the index of a name.
    """

    def __init__(self, slave: _Slave, names: tuple, kind: str, direction: str):
        ctype = fmi2Real if kind == "Real" else fmi2Boolean
        self.names = names
        self.n = len(names)
        self.vr = (fmi2ValueReference * self.n)(*[slave.vars[k].valueReference for k in names])
        self.values = (ctype * self.n)()
        # fmpy's wrappers log and raise per call; the raw C functions only return the status
        self._call = getattr(slave.fmu.dll, f"fmi2{direction}{kind}")
        self._component = slave.fmu.component

    def slot(self, name: str) -> int:
        return self.names.index(name)

    def transfer(self) -> int:
        """Get or set all the values; returns the FMI status (0 ok ... 4 fatal)."""
        return self._call(self._component, self.vr, self.n, self.values) if self.n else 0


class _Wiring:
    """The ports of both FMUs, laid out from :data:`COUPLINGS` and :data:`TRACE_BINDINGS`.

    Every ``"fmu.variable"`` name maps to ``(array, index)``; copying the
    couplings and assembling a trace row are loops over those pairs.
    """

    def __init__(self, slaves: dict[str, _Slave], links: tuple = COUPLINGS, bindings: tuple = TRACE_BINDINGS):
        self.master = [0.0, 0.0]  # time [s], bypass_diameter [m]
        where = {"master.time": (self.master, 0), "master.bypass_diameter": (self.master, 1)}
        sources = {s for _, s in links} | {s for _, _, s in bindings if s}
        sources |= {"pig.arrived", "pig.arrival_time"}
        inputs = {dst for dst, _ in links}
        self.outputs, self.inputs = [], []
        for fmu, slave in slaves.items():
            for kind in ("Real", "Boolean"):
                for group, direction, ports in ((sources - inputs, "Get", self.outputs), (inputs, "Set", self.inputs)):
                    names = tuple(sorted(v.split(".", 1)[1] for v in group if v.split(".", 1)[0] == fmu
                                         and slave.vars[v.split(".", 1)[1]].type == kind))
                    if names:
                        port = _Port(slave, names, kind, direction)
                        ports.append(port)
                        where.update({f"{fmu}.{n}": (port.values, port.slot(n)) for n in names})
        self.where = where
        self.copies = [(*where[dst], *where[src]) for dst, src in links]
        self.row_sources = [where[s] for _, _, s in bindings if s]

    def value(self, name: str) -> float:
        array, k = self.where[name]
        return array[k]

    def read(self) -> int:
        status = 0
        for port in self.outputs:
            status |= port.transfer()
        return status

    def couple(self) -> int:
        """Copy every coupled output to its input and set them; returns the or of the statuses."""
        for dst, i, src, j in self.copies:
            dst[i] = src[j]
        status = 0
        for port in self.inputs:
            status |= port.transfer()
        return status

    def row(self) -> tuple:
        return tuple(array[k] for array, k in self.row_sources)


def _flow_points(scenario: Scenario) -> tuple:
    """The inline inlet schedule, a velocity [m/s] in the inlet bore turned into a flow rate [m3/s]."""
    pl = scenario.pipeline
    factor = 1.0
    if pl.schedule_quantity == "velocity":
        bore = load_profile(pl.profile).bore(0.0)
        factor = circle_area(bore)  # bore area [m2]: velocity [m/s] to flow rate [m3/s]
    return tuple((t, v * factor) for t, v in pl.schedule)


def _schedule_csv(scenario: Scenario, folder: Path) -> str:
    """Write the scenario's inline flow schedule as a CSV for the line FMU; returns its path."""
    return _table_file(folder, "flow_schedule.csv", ("time [s]", "flow_rate [m3/s]"), _flow_points(scenario))


def _line_values(scenario: Scenario, folder: Path) -> dict:
    """Start values of the PipelineFlow FMU."""
    pl, pg = scenario.pipeline, scenario.pig
    values = {"profile": pl.profile, "fluid_density": pl.density, "fluid_viscosity": pl.viscosity,
              "wall_roughness": pl.roughness, "receiver_pressure": pl.receiver_pressure,
              "pig_position": pg.initial_position, "pig_pressure_drop": 0.0}
    if pl.pump is not None:
        values.update(inlet_mode="pump", pump_head=pl.pump["head"], pump_coefficient=pl.pump["coefficient"],
                      suction_pressure=pl.pump["suction_pressure"])
    else:
        values.update(inlet_mode="schedule", flow_schedule=pl.schedule_file or _schedule_csv(scenario, folder))
    return values


def _table_file(folder: Path, name: str, header: tuple, rows) -> str:
    """Write ``rows`` of numbers under the ``name [unit]`` labels ``header`` as the CSV ``folder/name`` an FMU
    reads (a schedule ``time [s],...`` of a line FMU, the PIG's friction table); returns its path."""
    path = Path(folder) / name
    text = ",".join(header) + "\n" + "".join(",".join(repr(v) for v in row) + "\n" for row in rows)
    path.write_text(text, encoding="utf-8")
    return str(path)


COMPRESSIBLE_INLETS = {quantity: (mode, "{} [{}]".format(*INLET_COLUMNS[mode])) for quantity, mode in
                       (("flow_rate", "flow"), ("velocity", "flow"), ("mass_flow", "mass_flow"),
                        ("pressure", "pressure"))}
"""Per schedule quantity: the CompressibleLine inlet mode and its schedule column."""


def _compressible_values(scenario: Scenario, folder: Path) -> dict:
    """Start values of the CompressibleLine FMU."""
    pl, pg, c = scenario.pipeline, scenario.pig, scenario.pipeline.compressible
    fluid = {"fluid": pl.fluid, "gas_temperature": c.gas_temperature} if pl.is_gas else \
        {"fluid": "liquid", "liquid_density": pl.density, "wave_speed": c.wave_speed or 0.0,
         "bulk_modulus": c.bulk_modulus or 0.0, "youngs_modulus": c.youngs_modulus or 0.0}
    values = {"profile": pl.profile, "cells": c.cells, "wall_roughness": pl.roughness,
              "fluid_viscosity": pl.viscosity, "wall_thickness": c.wall_thickness or 0.0, **fluid,
              "outlet_mode": "valve" if c.valve_area > 0 else "pressure", "outlet_set_pressure": pl.receiver_pressure,
              "valve_area": c.valve_area, "initial_state": c.initial_state, "initial_pressure": c.initial_pressure,
              "pig_position": pg.initial_position, "pig_pressure_drop": 0.0, "pig_speed": 0.0}
    if c.valve_opening is not None:
        values["valve_schedule"] = _table_file(folder, "valve.csv", ("time [s]", "valve_opening [1]"),
                                               c.valve_opening)
    if pl.pump is not None:
        return values | {"inlet_mode": "pump", "pump_head": pl.pump["head"],
                         "pump_coefficient": pl.pump["coefficient"], "suction_pressure": pl.pump["suction_pressure"]}
    mode, column = COMPRESSIBLE_INLETS[pl.schedule_quantity]
    if pl.schedule_file:
        return values | {"inlet_mode": mode, "inlet_schedule": pl.schedule_file}
    return values | {"inlet_mode": mode,
                     "inlet_schedule": _table_file(folder, "inlet.csv", ("time [s]", column), _flow_points(scenario))}


def line_start(scenario: Scenario, folder: Path) -> tuple[str, dict]:
    """``(model, start values)`` of the scenario's line FMU: CompressibleLine on a compressible line, else
    PipelineFlow (its data files written into ``folder``)."""
    model = LINE_FMUS[scenario.pipeline.model]
    return model, (_compressible_values if model == "CompressibleLine" else _line_values)(scenario, folder)


def launch_steady_speed(scenario: Scenario, u0: float, a0: float, d0: float) -> float:
    """The PIG's local equilibrium speed [m/s] at launch: flow ``u0`` [m/s], inclination ``a0`` [rad], bypass
    ``d0`` [m] (with a controller its law's bias: :func:`launch_bias`); NaN if the map does not reach it."""
    pl, pg = scenario.pipeline, scenario.pig
    fmap = load_map(pg.map, density=pl.density, friction_coefficient=pg.friction_coefficient,
                    seal_contact_force=pg.seal_contact_force)
    try:
        return steady_speed(fmap, d0, u0, inclination=a0, mass=pg.mass).speed
    except (MapRangeError, ValueError):
        return math.nan


def launch_bias(scenario: Scenario, d0: float) -> float:
    """The bypass [m] the launch's steady speed (:func:`launch_steady_speed`) is taken at for a PIG launched with
    the bypass ``d0`` [m]: ``d0``, or with a controller its law's bias ``d_initial``, not its launch opening
    (:func:`controller_opening`): the valve opens again as the PIG speeds up, and a PIG launched from rest would
    never reach the equilibrium of the opening the law's proportional part sets at rest."""
    c = scenario.pig.controller
    return d0 if c is None else c.d_initial


def _launch(scenario: Scenario, u0: float, a0: float) -> tuple[float, float]:
    """``(bypass diameter [m], launch speed [m/s])`` at launch in flow ``u0`` [m/s], inclination ``a0`` [rad].

    With a controller the bypass is its law's at the launch speed (:func:`controller_opening`), the
    SpeedController FMU's output at initialisation; a steady launch speed is the one at its ``d_initial``.
    """
    pl, pg = scenario.pipeline, scenario.pig
    fmap = None
    if pg.target_speed is not None:
        fmap = load_map(pg.map, density=pl.density, friction_coefficient=pg.friction_coefficient,
                        seal_contact_force=pg.seal_contact_force)
    if pg.controller is not None:
        d0 = pg.controller.d_initial
    elif pg.target_speed is not None:
        d0 = bypass_for_speed(fmap, pg.target_speed, u0, name=f"{scenario.path}: pig.target_speed")
    else:
        d0 = pg.bypass_diameter
    if pg.initial_speed != "steady":
        v0 = float(pg.initial_speed)
    else:
        v0 = launch_steady_speed(scenario, u0, a0, d0)
        if not math.isfinite(v0):
            raise ScenarioError(f"{scenario.path}: pig.initial_speed = 'steady': the force map has no steady "
                                f"speed for d = {d0!r} m in U = {u0!r} m/s")
    return (d0 if pg.controller is None else controller_opening(pg.controller, v0)), v0


def controller_opening(controller, speed: float) -> float:
    """The opening [m] of ``controller`` (a scenario's ``[pig.controller]``) at the start for the PIG's ``speed``
    [m/s]: ``PIController.start``, as the SpeedController FMU outputs it at initialisation. Not ``d_initial``:
    the PIG's first steps would then hold an opening the law has already left (its proportional part), one
    launch sub-step of a launch in which the drop across the PIG falls fastest."""
    c = controller
    return PIController(c.set_point, c.kp, c.ki, c.d_min, c.d_max, c.d_initial).start(speed)


def controller_values(scenario: Scenario, v0: float) -> dict:
    """Start values of the SpeedController FMU (the scenario's ``[pig.controller]``)."""
    c = scenario.pig.controller
    return {"target_speed": c.set_point, "kp": c.kp, "ki": c.ki, "d_min": c.d_min, "d_max": c.d_max,
            "d_initial": c.d_initial, "speed": v0}


def _pig_values(scenario: Scenario, length: float, u0: float, a0: float, d0: float, v0: float,
                folder: Path | None = None) -> dict:
    """Start values of the PigTransit FMU; a contact-friction table is written into ``folder``."""
    pl, pg = scenario.pipeline, scenario.pig
    table = {}
    if pg.contact_friction is not None:
        header = ("bore [m]", "kinetic_friction [N]", "static_friction [N]")
        table = {"friction_table": _table_file(folder, "contact_friction.csv", header, pg.contact_friction)}
    return table | {"force_map": pg.map, "fluid_density": pl.density, "pig_mass": pg.mass,
            "friction_coefficient": pg.friction_coefficient,
            "static_friction_coefficient": pg.static_friction_coefficient,
            "seal_contact_force": pg.seal_contact_force, "pipe_length": length,
            "initial_position": pg.initial_position, "initial_speed": v0, "fluid_velocity": u0,
            "bypass_diameter": d0, "inclination": a0}


def _step_failure(t: float, slaves: dict[str, _Slave], what: str) -> SimulationError:
    logs = "; ".join(f"{s.md.coSimulation.modelIdentifier}: {s.log(2)}" for s in slaves.values())
    return SimulationError(f"step at t = {t} s: {what}; FMU log: {logs}")


def _next_time(t: float, h: float, t_stop: float, launching: bool, held: float | None = None) -> float:
    """The next communication point [s]: the grid ``k h``, a launch sub-step inside the first step, or
    ``t + held`` while ``held`` [s] is given (the PIG held or in a transient).

    No step passes the next grid point or the stop time, nor ends less than :data:`STEP_SNAP` ``h`` short of
    it: it ends there instead, so no step of a rounding's length follows.
    """
    snap = STEP_SNAP * h
    end = (math.floor(t / h + STEP_SNAP) + 1) * h  # t within snap below k h counts as on it
    if end > t_stop - snap:
        end = t_stop
    if launching:  # t < h: end is h (or a stop time within snap of it)
        held = launch_substep(t, h)
    if held is None:
        return end
    t_next = t + held
    return end if t_next > end - snap else t_next


def launch_substep(t: float, h: float) -> float:
    """The launch sub-step [s] from ``t`` [s] in the first step of a run at the step ``h`` [s]:
    ``min(h, max(t, LAUNCH_SPAN)) / LAUNCH_SUBSTEPS`` (:data:`LAUNCH_SPAN`): ``h / 1000`` for ``h`` up to 1 s; for
    a longer step 1 ms up to ``t`` = 1 s, then ``t / 1000``, at most ``h / 1000``."""
    return min(h, max(t, LAUNCH_SPAN)) / LAUNCH_SUBSTEPS


def _in_transient(wiring: _Wiring, dv: float, dt: float) -> bool:
    """The PIG is held by static friction, or its acceleration, or its speed change ``dv`` [m/s] over the last
    step of ``dt`` [s], exceeds :data:`FINE_ACCELERATION`."""
    return (bool(wiring.value("pig.stuck")) or abs(wiring.value("pig.acceleration")) > FINE_ACCELERATION
            or abs(dv) > FINE_ACCELERATION * dt)


def step_refinement(scenario, v_steady: float, h: float) -> tuple[float, float | None]:
    """``(v_launch [m/s], held step [s] or None)`` of :func:`_simulate` for ``scenario`` at the step ``h`` [s]: the
    first step in launch sub-steps below ``LAUNCH_FRACTION`` of the launch's steady speed ``v_steady`` [m/s]
    (none without one), and ``run.held_step`` while the PIG is held or in a transient (None if it is not below
    ``h``: every step is as short already, and none counts as held)."""
    v_launch = LAUNCH_FRACTION * v_steady if math.isfinite(v_steady) else -math.inf
    return v_launch, held_step(scenario, h)


def held_step(scenario, h: float) -> float | None:
    """The scenario's ``run.held_step`` [s] if it is below the step ``h`` [s], else ``None`` (every step is as
    short already, and none counts as held)."""
    held = scenario.run.held_step
    return held if held is not None and held < h else None


def _simulate(wiring: _Wiring, slaves, h: float, t_stop: float, progress, v_launch: float,
              held_step: float | None, interrupted: list) -> tuple[list, bool, StepCounts]:
    """The stepping loop: couple, step every FMU, read, record; returns ``(rows, arrived, step counts)``.

    While the PIG is held by static friction or accelerates faster than :data:`FINE_ACCELERATION`, steps are
    ``held_step`` [s] long if given (``run.held_step``; ``None``: none). Inside the first step, while the PIG
    is below ``v_launch`` [m/s] (``-inf``: never), the steps are launch sub-steps (:func:`launch_substep`: 1 ms
    or shorter over the first second), so a launch that ends inside it is stepped the same whatever ``h`` from
    1 s up. The steps of both kinds are counted as they are chosen (:class:`StepCounts`).

    ``interrupted``: the flag of the caller's :func:`~pig_transit.interrupts.deferred` over the FMUs' lifetime
    (:func:`_run_system`); the loop stops between steps once it is set.
    """
    steppers = [(s.fmu.dll.fmi2DoStep, s.fmu.component) for s in slaves.values()]
    master = wiring.master
    wiring.couple()  # the inputs the first step will hold, for the launch row
    rows = [wiring.row()]
    t, dv, dt, fine_until = 0.0, 0.0, h, -math.inf
    n_held = n_launch = 0
    while t < t_stop and not interrupted[0]:
        v = wiring.value("pig.speed")
        if held_step and _in_transient(wiring, dv, dt):
            fine_until = t + FINE_HOLD
        if t < h and v < v_launch:
            n_launch += 1
            t_next = _next_time(t, h, t_stop, True)
        elif t < fine_until:  # only ever set with a held step
            n_held += 1
            t_next = _next_time(t, h, t_stop, False, held_step)
        else:
            t_next = _next_time(t, h, t_stop, False)
        dt = t_next - t
        # statuses are 0 (ok) to 4 (fatal): their bitwise or exceeds 1 iff one exceeds 1
        status = wiring.couple()
        for do_step, component in steppers:
            status |= do_step(component, t, dt, 1)
        if status > 1:
            if interrupted[0]:
                break
            raise _step_failure(t, slaves, "an FMU refused the inputs or discarded the step")
        if wiring.read() > 1:
            raise _step_failure(t, slaves, "reading the outputs failed")
        t = master[0] = t_next
        dv = wiring.value("pig.speed") - v
        rows.append(wiring.row())
        if progress:
            progress(t, wiring.value("pig.position"))
        if wiring.value("pig.arrived"):
            break
    return rows, bool(wiring.value("pig.arrived")), StepCounts(len(rows) - 1, held_step, n_held, n_launch)


def _derived_columns(trace: dict, scenario: Scenario, compressible: bool) -> None:
    """Add the elevation and the receiver pressure to ``trace``, and on a rigid line the pressures either side
    of the PIG (:func:`_rigid_column_pressures`); a compressible line's FMU outputs these itself."""
    pl = scenario.pipeline
    prof = load_profile(pl.profile)
    x = trace["position"]
    trace["elevation"] = np.interp(x, prof.distance, prof.elevation)  # [m], linear as elevation_at, held beyond
    trace["receiver_pressure"] = np.full(len(x), pl.receiver_pressure)
    if not compressible:
        _rigid_column_pressures(trace, pl, prof)


def _rigid_column_pressures(trace: dict, pl, prof) -> None:
    """Add the pressures either side of the PIG on the rigid line ``pl`` of profile ``prof`` to ``trace``.

    The line is one incompressible column at one flow ``Q``: with one bore,
    wall friction and column inertia ``I dQ/dt`` are the same per metre
    everywhere, so the part ``R = p_in - p_out - rho g (z_L - z_0) - dp``
    the line loses to them is shared in proportion to length and the
    pressure just downstream of the PIG at ``x`` is, exactly within the
    line model (Wylie and Streeter, *Fluid Transients in Systems*, 1993, ch. 1)::

        p_down = p_out + rho g (z_L - z(x)) + R (L - x) / L,   p_up = p_down + dp

    ``dp`` is the PIG pressure drop the line held over the step ending at
    the sample (the PIG's output one sample earlier; 0 at launch: the line's
    start value), so ``p_up - p_down`` of a row is the ``pressure_drop`` of
    the row before it, as the line's other outputs of the row answer it
    (:data:`TRACE_BINDINGS`). For a
    line of varying bore that share depends on the friction factor of each
    bore, which the line FMU does not output: both columns are NaN then.
    """
    x, z = trace["position"], trace["elevation"]
    length, z0, z_end = prof.length, prof.elevation[0], prof.elevation[-1]
    bores = prof.inner_diameter
    if max(bores) - min(bores) > UNIFORM_BORE * max(bores):
        trace["pressure_downstream"] = trace["pressure_upstream"] = np.full(len(x), math.nan)
        return
    dp_line = np.concatenate([[0.0], trace["pressure_drop"][:-1]])
    rho_g = pl.density * GRAVITY
    losses = trace["inlet_pressure"] - pl.receiver_pressure - rho_g * (z_end - z0) - dp_line
    down = pl.receiver_pressure + rho_g * (z_end - z) + losses * (length - np.clip(x, 0.0, length)) / length
    trace["pressure_downstream"] = down
    trace["pressure_upstream"] = down + dp_line


def _trace(rows: list, scenario: Scenario) -> dict:
    compressible = scenario.pipeline.model == "compressible"
    bindings = trace_bindings(compressible)
    table = np.array(rows, dtype=float)
    bound = [name for name, _, source in bindings if source]
    trace = {name: table[:, j].copy() for j, name in enumerate(bound)}
    _derived_columns(trace, scenario, compressible)
    return {name: trace[name] for name, _, _ in bindings}


RUN_TIME_NAMES = ("step", "stop_time")
"""How a refusal names a step and a stop time given to :func:`run_scenario` by default: its keywords (a command
line passes its options' names, ``time_names=("--step", "--stop-time")``)."""


def scenario_time_names(scenario: Scenario) -> tuple[str, str]:
    """How a refusal names the scenario's own step and stop time: ``("<file>: run.step", "<file>: run.stop_time")``."""
    return f"{scenario.path}: run.step", f"{scenario.path}: run.stop_time"


def checked_times(scenario: Scenario, step, stop_time, names: tuple = RUN_TIME_NAMES,
                   own: tuple | None = None) -> tuple[float, float]:
    """The step and stop time [s]: the arguments when given (``None``: the scenario's), checked as the scenario's
    ``run.step`` and ``run.stop_time`` are (:data:`~pig_transit.config.RUN_TIME_BOUNDS`, the step at most the
    stop time).

    A refusal names each value as it came: an argument by ``names`` (step, stop time; :data:`RUN_TIME_NAMES`
    by default), a value of the scenario by its file and field (``<file>: run.stop_time``), a step above the
    stop time saying where that came from. ``own``: ``((step [s], name), (stop time [s], name))`` in place of
    the scenario's values (an SSP archive's own).
    """
    if own is None:
        own = tuple(zip((scenario.run.step, scenario.run.stop_time), scenario_time_names(scenario), strict=True))
    (h, h_name), (stop, stop_name) = (mine if given is None else (given, name)
                                      for given, name, mine in zip((step, stop_time), names, own, strict=True))
    return check_run_times(h, stop, (h_name, stop_name))


def extract_fmus(fmu_dir: Path, folder: Path) -> Path:
    """Extract every FMU ``fmu_dir/<name>.fmu`` into the folder ``folder/<name>.fmu/``; returns ``folder``.

    ``run_scenario(..., fmu_dir=folder)`` then makes fresh instances from these folders instead of
    extracting the FMUs for each run.
    """
    for fmu in sorted(Path(fmu_dir).glob("*.fmu")):
        extract(str(fmu), unzipdir=str(Path(folder) / fmu.name))
    return Path(folder)


def run_scenario(scenario: Scenario, *, step: float | None = None, stop_time: float | None = None,
                 fmu_dir: Path | None = None, progress: Callable[[float, float], None] | None = None,
                 instances: FmuInstances | None = None, time_names: tuple = RUN_TIME_NAMES) -> TransitResult:
    """Run a transit scenario and return its trace.

    Parameters
    ----------
    scenario : Scenario
        From :func:`pig_transit.config.load_scenario`.
    step : float, optional
        Communication step [s], > 0 and at most the stop time; default (``None``) the scenario's.
    stop_time : float, optional
        Stop time [s], > 0; default (``None``) the scenario's (for shortened runs).
    fmu_dir : Path, optional
        Folder with ``PigTransit.fmu``, ``PipelineFlow.fmu`` and ``SpeedController.fmu``; default: built on
        demand by :func:`pig_transit_fmu.build.ensure_built`. Or a folder from :func:`extract_fmus`, with
        each FMU extracted once: fresh instances are made from it, nothing is extracted for the run.
    progress : callable, optional
        ``progress(time [s], position [m])``, called after every step (a false value: none).
    instances : FmuInstances, optional
        Take the FMU instances from this pool (made from its folder; ``fmu_dir`` is then not used) and reset
        them into it after the run, for the next run of this process.
    time_names : (str, str)
        How a refusal of ``step`` and ``stop_time`` names them (:data:`RUN_TIME_NAMES`: these keywords; the
        command line's ``("--step", "--stop-time")``).

    Raises
    ------
    ScenarioError
        For a step or stop time that is not finite and > 0, or a step above the stop time, naming each as it
        came (``time_names``, or the scenario file's ``run.step``, ``run.stop_time``).
    FmuRefusalError
        If an FMU refuses its parameters (a :class:`SimulationError`, with the FMU's log).
    SimulationError
        If an FMU refuses a step (with the FMU's log).
    KeyboardInterrupt
        On Ctrl-C (and on SIGTERM under :func:`~pig_transit.interrupts.terminable`, as the command line runs),
        held back from the FMUs while they are made, started, stepped and freed
        (:func:`~pig_transit.interrupts.deferred`), raised once they are freed.
    """
    h, t_stop = checked_times(scenario, step, stop_time, time_names)
    if fmu_dir is None and instances is None:
        from pig_transit_fmu.build import ensure_built

        fmu_dir = ensure_built()
    wall0 = _time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="pig-transit-run-") as tmp:
        result = _run_instances(scenario, h, t_stop, fmu_dir, instances, Path(tmp), progress)
    result.wall_time = _time.perf_counter() - wall0
    return result


def _run_instances(scenario: Scenario, h: float, t_stop: float, fmu_dir, instances: FmuInstances | None,
                   tmp: Path, progress) -> TransitResult:
    """Run the scenario by :func:`_run_system` with fresh instances from ``fmu_dir`` (freed after) or instances
    of the pool ``instances`` (reset into it after a completed run, freed after a failed or interrupted one),
    started by :func:`_start_scenario` (their data files written into ``tmp``)."""
    messages: list = []

    def make(model: str, name: str) -> _Slave:
        if instances is not None:
            return instances.take(model, name, messages)
        return _Slave(Path(fmu_dir) / f"{model}.fmu", name, messages, tmp / name)

    def start(slaves: dict) -> _Started:
        return _start_scenario(scenario, make, slaves, tmp)

    return _run_system(scenario, h, t_stop, start, messages, progress, instances)


@dataclass(frozen=True)
class _Started:
    """A system's FMUs, started: how they are coupled, and the launch facts of the run's result.

    Attributes
    ----------
    links : tuple
        The couplings, ``(input, source)`` pairs of ``"fmu.variable"`` names (:data:`COUPLINGS`).
    line_length : float
        The line's length [m].
    bypass_diameter : float
        The PIG's bypass diameter at launch [m] (the master's ``master.bypass_diameter``).
    initial_speed : float
        The PIG's launch speed [m/s].
    launch_steady_speed : float
        The PIG's local equilibrium speed at launch [m/s] (NaN if the map does not reach it).
    """

    links: tuple
    line_length: float
    bypass_diameter: float
    initial_speed: float
    launch_steady_speed: float


def _run_system(scenario: Scenario, h: float, t_stop: float, start: Callable[[dict], _Started], messages: list,
                progress, instances: FmuInstances | None = None, fixed_step: bool = False) -> TransitResult:
    """Run a system of FMUs: ``start(slaves)`` makes and starts them, putting each into ``slaves`` by role as it
    is made; then they are wired, read and stepped (:func:`_step_system`), and freed, or after a completed run
    reset into the pool ``instances`` if given. The one runner of :func:`run_scenario` and
    :func:`pig_transit.ssp.run_ssp`; ``messages`` is the list the instances log into (the result's).

    Ctrl-C and SIGTERM are held back from the FMUs' Python code from the first instance made to the last freed
    (:func:`~pig_transit.interrupts.deferred`, one for the whole run); either then raises
    :class:`~pig_transit.interrupts.Interrupted`, also in place of a failure it caused.
    """
    slaves: dict[str, _Slave] = {}
    # Ctrl-C and SIGTERM held back over the FMUs' whole lifetime (made, started, stepped, freed): the loop stops
    # between steps once one came, and it is raised here, on leaving, after the instances are freed or kept
    with deferred() as interrupted:
        completed = False
        try:
            started = start(slaves)
            rows, arrived, arrival, counts = _step_system(scenario, slaves, started, h, t_stop, progress, fixed_step,
                                                          interrupted)
            completed = interrupted[0] is None
        finally:
            if instances is not None:
                instances.give_back(slaves, reuse=completed)
            else:
                for slave in slaves.values():
                    slave.close()
    return TransitResult(scenario, _trace(rows, scenario), started.line_length, arrived, arrival,
                         started.bypass_diameter, math.nan, h, messages, started.initial_speed,
                         started.launch_steady_speed, counts)


def _step_system(scenario: Scenario, slaves: dict, started: _Started, h: float, t_stop: float, progress,
                 fixed_step: bool, interrupted: list) -> tuple:
    """Wire the started ``slaves``, read their initial outputs and step them (:func:`_simulate`) until the end or
    the flag ``interrupted`` is set; returns ``(rows, arrived, arrival time [s] or NaN, step counts)``.

    Stepped as :func:`step_refinement` says (launch sub-steps, ``run.held_step``), or with ``fixed_step`` at the
    communication step ``h`` only (the grid, and the stop time)."""
    wiring = _Wiring(slaves, started.links, trace_bindings(scenario.pipeline.model == "compressible"))
    wiring.master[1] = started.bypass_diameter
    if wiring.read() > 1:
        raise SimulationError("reading the initial outputs failed")
    refinement = (-math.inf, None) if fixed_step else step_refinement(scenario, started.launch_steady_speed, h)
    rows, arrived, counts = _simulate(wiring, slaves, h, t_stop, progress, *refinement, interrupted)
    return rows, arrived, wiring.value("pig.arrival_time") if arrived else math.nan, counts


def _start_scenario(scenario: Scenario, make: Callable, slaves: dict, tmp: Path) -> _Started:
    """Instantiate (``make(model, name)``) and start the scenario's FMUs into ``slaves``, line first: the PIG
    needs its flow (the start values' data files are written into ``tmp``)."""
    line_fmu, values = line_start(scenario, tmp)
    line = slaves["line"] = make(line_fmu, "line")
    line.start(values, line_fmu)
    names = ("fluid_velocity_at_pig", "inclination_at_pig", "line_length")
    u0, a0, length = line.fmu.getReal([line.vars[k].valueReference for k in names])
    d0, v0 = _launch(scenario, u0, a0)
    v_steady = launch_steady_speed(scenario, u0, a0, launch_bias(scenario, d0))
    slaves["pig"] = make("PigTransit", "pig")
    slaves["pig"].start(_pig_values(scenario, length, u0, a0, d0, v0, tmp), "PigTransit")
    if scenario.pig.controller is not None:
        slaves["ctrl"] = make("SpeedController", "ctrl")
        slaves["ctrl"].start(controller_values(scenario, v0), "SpeedController")
    links = couplings(scenario.pig.controller is not None, scenario.pipeline.model == "compressible")
    return _Started(links, length, d0, v0, v_steady)
