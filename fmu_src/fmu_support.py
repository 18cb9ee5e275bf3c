"""Helpers shared by the pig-transit FMU slaves (bundled into each FMU's resources).

pythonfmu finds the slave class by the literal ``class X(Fmi2Slave):`` in the
FMU script, so the slaves cannot share a base class; they share these
functions instead.
"""

import os
import sys
from functools import partial
from operator import attrgetter
from pathlib import Path

from pythonfmu import Boolean, Fmi2Causality, Fmi2Initial, Fmi2Variability, Real, String
from pythonfmu.enums import Fmi2Status

IN, OUT, PAR = Fmi2Causality.input, Fmi2Causality.output, Fmi2Causality.parameter
CONT, DISC, FIX = Fmi2Variability.continuous, Fmi2Variability.discrete, Fmi2Variability.fixed
CALC = Fmi2Initial.calculated


def forget_stale(package: str) -> None:
    """Drop ``package`` from ``sys.modules`` if it was imported from a folder that no longer exists.

    A Python host that extracts an FMU, runs it and deletes the folder (fmpy's
    ``simulate_fmu`` does) leaves the FMU's modules cached with a dead path;
    the next FMU would otherwise import the rest of ``package`` from there.
    """
    cached = sys.modules.get(package)
    where = getattr(cached, "__file__", None)
    if cached is not None and where and not os.path.isdir(os.path.dirname(where)):
        for name in [n for n in sys.modules if n == package or n.startswith(package + ".")]:
            del sys.modules[name]


def data_dir(slave) -> Path:
    """This FMU instance's bundled data folder, ``resources/pig_model/data`` (not the cached module's)."""
    return Path(slave.resources) / "pig_model" / "data"


class Idle:
    """Stands in for the model object before initialisation: every output reads 0 / false."""

    def __getattr__(self, name):
        return 0.0


def reader(slave, path):
    """A zero-argument getter for the dotted attribute ``path`` of ``slave`` (C-level, no lambda)."""
    return partial(attrgetter(path), slave)


def real(slave, name, causality, variability, text, source=None):
    """Register a Real; outputs are ``initial="calculated"``. ``text`` ends with ``[unit]``.

    ``source`` (a dotted attribute path on the slave, e.g. ``"_pig.position"``) makes the
    variable read straight from the model object instead of a copy on the slave.
    """
    kw = {"initial": CALC} if causality is OUT else {}
    if source is not None:
        kw["getter"] = reader(slave, source)
    slave.register_variable(Real(name, causality=causality, variability=variability, description=text, **kw))


def boolean(slave, name, text, source):
    """Register a discrete Boolean output read from the dotted attribute ``source``."""
    slave.register_variable(Boolean(name, causality=OUT, variability=DISC, description=text, initial=CALC,
                                    getter=reader(slave, source)))


def index_real_io(slave):
    """Index the Real getters and setters by value reference, for :func:`get_real` and :func:`set_real`.

    Call at the end of the slave's ``__init__``. pythonfmu's own ``get_real`` looks up
    and type-checks every variable on every call; these do one dict lookup.
    """
    slave._real_get = {vr: v.getter for vr, v in slave.vars.items() if isinstance(v, Real)}
    index_boolean_io(slave)
    slave._real_set = {vr: v.setter for vr, v in slave.vars.items()
                       if isinstance(v, Real) and v.setter is not None}


def index_boolean_io(slave):
    """Index the Boolean getters by value reference, for :func:`get_boolean`."""
    slave._bool_get = {vr: v.getter for vr, v in slave.vars.items() if isinstance(v, Boolean)}


def get_boolean(slave, vrs):
    """``Fmi2Slave.get_boolean`` through the index (assign as a class attribute)."""
    g = slave._bool_get
    try:
        return [bool(g[vr]()) for vr in vrs]
    except KeyError as exc:
        raise TypeError(f"Variable with valueReference={exc.args[0]} is not a Boolean") from None


def get_real(slave, vrs):
    """``Fmi2Slave.get_real`` through the index (assign as a class attribute)."""
    g = slave._real_get
    try:
        return [g[vr]() for vr in vrs]
    except KeyError as exc:
        raise TypeError(f"Variable with valueReference={exc.args[0]} is not a settable Real") from None


def set_real(slave, vrs, values):
    """``Fmi2Slave.set_real`` through the index (assign as a class attribute)."""
    s = slave._real_set
    try:
        for vr, value in zip(vrs, values, strict=False):
            s[vr](value)
    except KeyError as exc:
        raise TypeError(f"Variable with valueReference={exc.args[0]} is not a settable Real") from None


def string(slave, name, text):
    """Register a fixed String parameter."""
    slave.register_variable(String(name, causality=PAR, variability=FIX, description=text))


def initialise(slave, build):
    """Run ``build()``; on failure log an error and remember it, so every step is discarded.

    Returns the built object or ``None``. No exception leaves this function.
    """
    try:
        obj = build()
    except ValueError as exc:
        slave._error = str(exc)
        slave.log(f"initialisation refused: {exc}; every step will be discarded", Fmi2Status.error)
        return None
    except Exception as exc:  # never let an exception reach the host (it would be fmi2Fatal)
        slave._error = f"unexpected {type(exc).__name__}: {exc}"
        slave.log(f"initialisation failed: {slave._error}; every step will be discarded", Fmi2Status.error)
        return None
    slave._error = None
    return obj


def guarded_step(slave, current_time, step_size, advance):
    """Run ``advance()`` for one communication step; log and return False (discard) on any problem."""
    if slave._error is not None:
        slave.log(f"step at t = {current_time} s discarded: {slave._error}", Fmi2Status.discard)
        return False
    try:
        if not (step_size > 0 and step_size < float("inf")):
            raise ValueError(f"communication step = {step_size!r} s: must be finite and > 0")
        advance()
    except ValueError as exc:
        slave.log(f"step at t = {current_time} s discarded: {exc}", Fmi2Status.discard)
        return False
    except Exception as exc:
        slave.log(f"step at t = {current_time} s discarded: unexpected {type(exc).__name__}: {exc}",
                  Fmi2Status.discard)
        return False
    return True
