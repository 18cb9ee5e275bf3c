"""Helpers shared by the pig-transit FMU slaves (bundled into each FMU's resources).

pythonfmu finds the slave class by the literal ``class X(Fmi2Slave):`` in the
FMU script, so the slaves cannot share a base class; they share these
functions instead.
"""

from pythonfmu import Boolean, Fmi2Causality, Fmi2Initial, Fmi2Variability, Real, String
from pythonfmu.enums import Fmi2Status

IN, OUT, PAR = Fmi2Causality.input, Fmi2Causality.output, Fmi2Causality.parameter
CONT, DISC, FIX = Fmi2Variability.continuous, Fmi2Variability.discrete, Fmi2Variability.fixed
CALC = Fmi2Initial.calculated


def real(slave, name, causality, variability, text):
    """Register a Real; outputs are ``initial="calculated"``. ``text`` ends with ``[unit]``."""
    kw = {"initial": CALC} if causality is OUT else {}
    slave.register_variable(Real(name, causality=causality, variability=variability, description=text, **kw))


def boolean(slave, name, text):
    """Register a discrete Boolean output."""
    slave.register_variable(Boolean(name, causality=OUT, variability=DISC, description=text, initial=CALC))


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
