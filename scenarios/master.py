"""Co-simulation master: PipelineFlow and PigTransit coupled both ways on fmpy's FMU2Slave API.

At every communication point (fixed step ``h``, Jacobi coupling: both FMUs
see the other's outputs from the start of the step):

* the PIG gets ``fluid_velocity`` and ``inclination`` from the line's
  ``fluid_velocity_at_pig`` and ``inclination_at_pig``, and its
  ``bypass_diameter`` from the scenario (fixed, sized for a target speed, or
  from the PI controller of :mod:`pig_transit.controller`);
* the line gets ``pig_position`` and ``pig_pressure_drop`` from the PIG.

The run stops when the PIG arrives at the receiver or at the stop time.
Values are exchanged through preallocated ctypes arrays, one
``fmi2SetReal``/``fmi2GetReal`` call per FMU and step.
"""

from __future__ import annotations

import math
import sys
import tempfile
import time as _time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2Boolean,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
    fmi2Real,
    fmi2ValueReference,
)

from pig_model.mapio import load_map
from pig_model.profile import load_profile
from pig_model.steady import bypass_for_speed

from .config import Scenario, ScenarioError
from .controller import PIController

__all__ = ["TransitResult", "run_scenario", "TRACE_COLUMNS", "SimulationError"]

TRACE_COLUMNS = (
    ("time", "s"), ("position", "m"), ("speed", "m/s"), ("driving_force", "N"), ("friction_force", "N"),
    ("pressure_drop", "Pa"), ("flow_rate", "m3/s"), ("inlet_pressure", "Pa"), ("bypass_diameter", "m"),
    ("fluid_velocity", "m/s"), ("inclination", "rad"), ("stuck", "1"),
)


class SimulationError(RuntimeError):
    """An FMU refused to initialise or to step; the message carries its log."""


@dataclass
class TransitResult:
    """A finished transit: the trace (one array per column of ``TRACE_COLUMNS``) and facts."""

    scenario: Scenario
    trace: dict
    line_length: float
    arrived: bool
    arrival_time: float
    initial_bypass_diameter: float
    wall_time: float
    step: float
    messages: list = field(default_factory=list)


class _Slave:
    """One FMU instance with batched, allocation-free Real exchange."""

    def __init__(self, path: Path, name: str, messages: list, unzipdir: Path):
        self.md = read_model_description(str(path))
        self.name = name
        self.messages = messages
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.types = {v.name: v.type for v in self.md.modelVariables}

        def logger(env, instance, status, category, message):
            messages.append((name, status, message.decode(errors="replace")))

        self._cb = fmi2CallbackFunctions()
        self._cb.logger = fmi2CallbackLoggerTYPE(logger)
        extract(str(path), unzipdir=str(unzipdir))
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=str(unzipdir),
                             modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=name)
        self.fmu.instantiate(loggingOn=True, callbacks=self._cb)

    def start(self, values: dict):
        f = self.fmu
        f.setupExperiment(startTime=0.0)
        f.enterInitializationMode()
        for key, value in values.items():
            vr = [self.vr[key]]
            if self.types[key] == "String":
                f.setString(vr, [str(value)])
            else:
                f.setReal(vr, [float(value)])
        f.exitInitializationMode()

    def raw(self, name):
        """The FMU's C function ``name`` without fmpy's logging wrapper; callers check the status."""
        return getattr(self.fmu.dll, name)

    def reals(self, names):
        """``(value references, buffer)`` ctypes arrays for a fixed list of Real names."""
        n = len(names)
        return (fmi2ValueReference * n)(*[self.vr[k] for k in names]), (fmi2Real * n)()

    def booleans(self, names):
        """``(value references, buffer)`` ctypes arrays for a fixed list of Boolean names."""
        n = len(names)
        return (fmi2ValueReference * n)(*[self.vr[k] for k in names]), (fmi2Boolean * n)()

    def close(self):
        try:
            self.fmu.terminate()
        except Exception:  # a refused instance may not terminate cleanly; free it anyway
            pass
        self.fmu.freeInstance()


class _Progress:
    """A one-line progress bar on a terminal; silent when the stream is not a terminal."""

    def __init__(self, total_time: float, length: float, stream=None, enabled=None):
        self.stream = stream or sys.stderr
        self.enabled = self.stream.isatty() if enabled is None else enabled
        self.total, self.length, self.last = total_time, length, 0.0

    def update(self, t: float, x: float, force: bool = False):
        if not self.enabled:
            return
        now = _time.perf_counter()
        if not force and now - self.last < 0.2:
            return
        self.last = now
        frac = min(max(x / self.length, t / self.total), 1.0)
        bar = "#" * int(30 * frac)
        self.stream.write(f"\r[{bar:<30}] {100 * frac:5.1f}%  t = {t:9.0f} s  x = {x / 1000:8.3f} km")
        self.stream.flush()

    def close(self):
        if self.enabled:
            self.stream.write("\n")


def _refusal(messages, who, level=3):
    lines = [m for n, st, m in messages if n == who and st >= level]
    return "; ".join(lines) or "no message logged"


def _schedule_csv(scenario: Scenario, folder: Path) -> str:
    """Write the scenario's inline flow schedule as a CSV for the line FMU; returns its path."""
    pl = scenario.pipeline
    factor = 1.0
    if pl.schedule_quantity == "velocity":
        bore = load_profile(pl.profile).bore(0.0)
        factor = math.pi * bore * bore / 4.0
    path = folder / "flow_schedule.csv"
    rows = "".join(f"{t!r},{v * factor!r}\n" for t, v in pl.schedule)
    path.write_text("time [s],flow_rate [m3/s]\n" + rows, encoding="utf-8")
    return str(path)


def run_scenario(scenario: Scenario, *, step: float | None = None, stop_time: float | None = None,
                 fmu_dir: Path | None = None, progress: bool | None = None) -> TransitResult:
    """Run a transit scenario and return its trace.

    Parameters
    ----------
    scenario : Scenario
        From :func:`scenarios.config.load_scenario`.
    step : float, optional
        Communication step [s]; default the scenario's.
    stop_time : float, optional
        Stop time [s]; default the scenario's (for shortened runs).
    fmu_dir : Path, optional
        Folder with ``PigTransit.fmu`` and ``PipelineFlow.fmu``; default: built on
        demand by :func:`pig_transit_fmu.build.ensure_built`.
    progress : bool, optional
        Force the progress bar on or off; default: on when stderr is a terminal.

    Raises
    ------
    SimulationError
        If an FMU refuses its parameters or a step.
    """
    h = float(step or scenario.run.step)
    t_stop = float(stop_time or scenario.run.stop_time)
    if not (math.isfinite(h) and h > 0):
        raise ScenarioError(f"step = {h!r} s: must be finite and > 0")
    if fmu_dir is None:
        from pig_transit_fmu.build import ensure_built

        fmu_dir = ensure_built()
    fmu_dir = Path(fmu_dir)
    pl, pg = scenario.pipeline, scenario.pig
    messages: list = []
    wall0 = _time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="pig-transit-run-") as tmp:
        tmp = Path(tmp)
        line = _Slave(fmu_dir / "PipelineFlow.fmu", "line", messages, tmp / "line")
        pig = None
        try:
            values = {"profile": pl.profile, "fluid_density": pl.density, "fluid_viscosity": pl.viscosity,
                      "wall_roughness": pl.roughness, "receiver_pressure": pl.receiver_pressure,
                      "pig_position": pg.initial_position, "pig_pressure_drop": 0.0}
            if pl.pump is not None:
                values.update(inlet_mode="pump", pump_head=pl.pump["head"],
                              pump_coefficient=pl.pump["coefficient"],
                              suction_pressure=pl.pump["suction_pressure"])
            else:
                values.update(inlet_mode="schedule",
                              flow_schedule=pl.schedule_file or _schedule_csv(scenario, tmp))
            line.start(values)
            if any(st >= 3 for n, st, _ in messages if n == "line"):
                raise SimulationError(f"PipelineFlow refused the scenario: {_refusal(messages, 'line')}")
            lvr, lbuf = line.reals(("fluid_velocity_at_pig", "inclination_at_pig", "line_length"))
            line.raw("fmi2GetReal")(line.fmu.component, lvr, 3, lbuf)
            u0, a0, length = list(lbuf)

            controller = None
            if pg.controller is not None:
                c = pg.controller
                controller = PIController(c.set_point, c.kp, c.ki, c.d_min, c.d_max, c.d_initial)
                d0 = c.d_initial
            elif pg.target_speed is not None:
                fmap = load_map(pg.map, density=pl.density, friction_coefficient=pg.friction_coefficient,
                                seal_contact_force=pg.seal_contact_force)
                d0 = bypass_for_speed(fmap, pg.target_speed, u0)
            else:
                d0 = pg.bypass_diameter

            pig = _Slave(fmu_dir / "PigTransit.fmu", "pig", messages, tmp / "pig")
            pig.start({"force_map": pg.map, "fluid_density": pl.density, "pig_mass": pg.mass,
                       "friction_coefficient": pg.friction_coefficient,
                       "static_friction_coefficient": pg.static_friction_coefficient,
                       "seal_contact_force": pg.seal_contact_force, "pipe_length": length,
                       "initial_position": pg.initial_position, "fluid_velocity": u0,
                       "bypass_diameter": d0, "inclination": a0})
            if any(st >= 3 for n, st, _ in messages if n == "pig"):
                raise SimulationError(f"PigTransit refused the scenario: {_refusal(messages, 'pig')}")
            pin_vr, pin = pig.reals(("fluid_velocity", "bypass_diameter", "inclination"))
            pout_vr, pout = pig.reals(("position", "speed", "driving_force", "friction_force", "pressure_drop",
                                       "arrival_time"))
            flag_vr, flags = pig.booleans(("stuck", "arrived"))
            lin_vr, lin = line.reals(("pig_position", "pig_pressure_drop"))
            lout_vr, lout = line.reals(("fluid_velocity_at_pig", "inclination_at_pig", "flow_rate",
                                        "inlet_pressure", "line_length"))
            set_p, get_p, getb_p, do_p = (pig.raw(f) for f in ("fmi2SetReal", "fmi2GetReal", "fmi2GetBoolean",
                                                               "fmi2DoStep"))
            set_l, get_l, do_l = (line.raw(f) for f in ("fmi2SetReal", "fmi2GetReal", "fmi2DoStep"))
            cp, cl = pig.fmu.component, line.fmu.component
            n_steps = math.ceil(t_stop / h - 1e-9)
            bar = _Progress(t_stop, length, enabled=progress)
            show = bar.enabled
            rows: list[tuple] = []
            append = rows.append
            if (get_p(cp, pout_vr, 6, pout) | get_l(cl, lout_vr, 5, lout) | getb_p(cp, flag_vr, 2, flags)) > 1:
                raise SimulationError("reading the initial outputs failed")
            d = d0
            append((0.0, pout[0], pout[1], pout[2], pout[3], pout[4], lout[2], lout[3], d, lout[0], lout[1],
                    flags[0]))
            k, t, arrived = 0, 0.0, False
            try:
                while k < n_steps:
                    k += 1
                    t_next = k * h if k < n_steps else t_stop
                    dt = t_next - t
                    u = pin[0] = lout[0]
                    pin[1] = d
                    a = pin[2] = lout[1]
                    lin[0] = pout[0]
                    lin[1] = pout[4]
                    # statuses are 0 (ok) to 4 (fatal): their bitwise or exceeds 1 iff one exceeds 1
                    if (set_p(cp, pin_vr, 3, pin) | set_l(cl, lin_vr, 2, lin)
                            | do_p(cp, t, dt, 1) | do_l(cl, t, dt, 1)) > 1:
                        raise SimulationError("an FMU refused the inputs or discarded the step")
                    if (get_p(cp, pout_vr, 6, pout) | get_l(cl, lout_vr, 5, lout)
                            | getb_p(cp, flag_vr, 2, flags)) > 1:
                        raise SimulationError("reading the outputs failed")
                    t = t_next
                    append((t, pout[0], pout[1], pout[2], pout[3], pout[4], lout[2], lout[3], d, u, a, flags[0]))
                    if controller is not None:
                        d = controller.update(pout[1], dt)
                    if show:
                        bar.update(t, pout[0])
                    if flags[1]:
                        arrived = True
                        break
            except Exception as exc:
                raise SimulationError(f"step at t = {t} s failed: {exc}; FMU log: PigTransit: "
                                      f"{_refusal(messages, 'pig', 2)}; PipelineFlow: "
                                      f"{_refusal(messages, 'line', 2)}") from None
            finally:
                bar.update(t, pout[0], force=True)
                bar.close()
            arrival = pout[5] if arrived else math.nan
        finally:
            line.close()
            if pig is not None:
                pig.close()
    table = np.array(rows, dtype=float)
    trace = {name: table[:, j].copy() for j, (name, _) in enumerate(TRACE_COLUMNS)}
    return TransitResult(scenario, trace, length, arrived, arrival, d0, _time.perf_counter() - wall0, h, messages)
