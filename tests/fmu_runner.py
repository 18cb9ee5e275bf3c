"""A small fmpy FMU2Slave loop used by the FMU tests."""

from __future__ import annotations

import math
import shutil
import tempfile

from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE

_EXTRACTED: dict[str, tuple] = {}
_COUNTER = [0]


def _extracted(path):
    key = str(path)
    if key not in _EXTRACTED:
        md = read_model_description(key)
        _EXTRACTED[key] = (md, extract(key, unzipdir=tempfile.mkdtemp(prefix="pigfmu_")))
    return _EXTRACTED[key]


class Slave:
    """One instance of an FMU with name-based access and captured log messages.

    ``init_status`` is the status ``fmi2ExitInitializationMode`` failed with (None if it
    succeeded): a refused parameter fails it.
    """

    def __init__(self, path, **start):
        md, unzipdir = _extracted(path)
        self.md = md
        self.vars = {v.name: v for v in md.modelVariables}
        self.messages: list[tuple[int, str]] = []

        def logger(env, instance, status, category, message):
            self.messages.append((status, message.decode(errors="replace")))

        self._cb = fmi2CallbackFunctions()
        self._cb.logger = fmi2CallbackLoggerTYPE(logger)
        _COUNTER[0] += 1
        self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir,
                             modelIdentifier=md.coSimulation.modelIdentifier,
                             instanceName=f"inst{_COUNTER[0]}")
        self.fmu.instantiate(loggingOn=True, callbacks=self._cb)
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        self.set(**start)
        self.init_status = None
        try:
            self.fmu.exitInitializationMode()
        except FMICallException as exc:
            self.init_status = exc.status
        self.time = 0.0

    def set(self, **values):
        for name, value in values.items():
            v = self.vars[name]
            if v.type == "Real":
                self.fmu.setReal([v.valueReference], [float(value)])
            elif v.type == "Boolean":
                self.fmu.setBoolean([v.valueReference], [bool(value)])
            else:
                self.fmu.setString([v.valueReference], [str(value)])

    def get(self, *names):
        out = []
        for name in names:
            v = self.vars[name]
            if v.type == "Real":
                out.append(self.fmu.getReal([v.valueReference])[0])
            else:
                out.append(bool(self.fmu.getBoolean([v.valueReference])[0]))
        return out[0] if len(out) == 1 else out

    def step(self, dt, **inputs):
        if inputs:
            self.set(**inputs)
        self.fmu.doStep(currentCommunicationPoint=self.time, communicationStepSize=dt)
        self.time += dt

    def run(self, t_end, dt, record=("position", "speed"), **inputs):
        """Step to ``t_end`` with constant inputs; returns [(t, values...)] after each step."""
        trace = []
        n = round((t_end - self.time) / dt)
        for _ in range(n):
            self.step(dt, **inputs)
            trace.append((self.time, *[self.get(r) for r in record]))
        return trace

    def all_reals_finite(self):
        """True if no Real output is NaN or infinite."""
        vrs = [v.valueReference for v in self.md.modelVariables if v.type == "Real" and v.causality == "output"]
        return all(math.isfinite(x) for x in self.fmu.getReal(vrs))

    def close(self):
        try:
            self.fmu.terminate()
        finally:
            self.fmu.freeInstance()


def cleanup():
    for _, d in _EXTRACTED.values():
        shutil.rmtree(d, ignore_errors=True)
    _EXTRACTED.clear()
