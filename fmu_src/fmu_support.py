"""Helpers shared by the pig-transit FMU slaves (bundled into each FMU's resources).

pythonfmu finds the slave class by the literal ``class X(Fmi2Slave):`` in the
FMU script, so the slaves cannot share a base class; the class decorator
:func:`fmi_slave` gives each one the same FMI call discipline instead:

* every method pythonfmu's C++ layer calls catches everything;
* an illegal call (unknown value reference, wrong type, setting an output, a
  fixed parameter after initialisation, a call in the wrong phase, a state
  that does not belong here) is logged at ``fmi2Error`` and refused.

How a refusal reaches the host. pythonfmu 0.7's C++ layer has no error
status for an accessor: the only way a Python method can make a call return
anything but ``fmi2OK`` is to raise, and any exception becomes ``fmi2Fatal``
(``handle_py_exception``). That function also drops the C++ layer's
references to the slave class, the instance and its log queue while it keeps
using them, so the third refused call used to crash the host. :func:`refuse`
first takes one extra reference on each of the three, which keeps every
count balanced: the instance stays usable after a refusal and is freed by
``fmi2FreeInstance`` as usual. The FMU's loader (``loader/pig_fmu_loader.c``)
answers ``fmi2Error`` for that Fatal, since the instance survives the refusal.
``fmi2DoStep`` refusals return ``fmi2Discard`` (a ``False`` from ``do_step``, no
exception).

Lifecycle: ``instantiated`` -> ``initialising`` (``fmi2EnterInitializationMode``)
-> ``stepping`` (``fmi2ExitInitializationMode``) -> ``terminated``. After
``fmi2Terminate`` the getters and the FMU-state functions still answer, as FMI 2.0
allows there (the state is frozen). A state taken while stepping, restored by
``fmi2SetFMUstate``, makes the instance stepping again from that state, as the
standard's reference FMUs do (they restore the phase with the state). A state
taken after ``fmi2Terminate`` is recorded as stepping, our choice, so it restores
into a running instance too, and likewise makes a terminated one step again.
Every other call after ``fmi2Terminate`` is refused.

A slave provides ``BOUNDS`` (physical limits: its table of ``pig_model.limits``,
which the scenario loader reads too; also written into the model description),
``_build()`` (the model object from the parameters; raises ``ValueError``),
``_start(model)``, ``_advance(time, step)``, ``_model_state()`` and
``_restore(model_state)``.
"""

import ctypes
import json
import math
import os
import sys
from functools import partial, wraps
from operator import attrgetter
from pathlib import Path

import pythonfmu
from pythonfmu import Boolean, Fmi2Causality, Fmi2Initial, Fmi2Variability, Real, String
from pythonfmu.enums import Fmi2Status

IN, OUT, PAR = Fmi2Causality.input, Fmi2Causality.output, Fmi2Causality.parameter
CONT, DISC, FIX = Fmi2Variability.continuous, Fmi2Variability.discrete, Fmi2Variability.fixed
CALC = Fmi2Initial.calculated

INSTANTIATED, INITIALISING, STEPPING, TERMINATED = "instantiated", "initialising", "stepping", "terminated"

STEP_JOIN_TOLERANCE = 1e-6
"""How far [1, relative to the step sizes] a communication point may miss the end of the last step.

Bounds the rounding of a host's accumulated time (``t + h`` against ``t0 + n h``: a few
ulps); a backward, skipped or repeated step misses by a whole step.
"""

NAN_IN_STATE = frozenset({"arrival_time"})
"""Model-state entries that are NaN by design (``arrival_time`` until arrival)."""

_LOGGER_LAYOUT_VERSION = "0.7.0"
"""pythonfmu version whose C++ logger keeps its debug-logging flag in the byte after its vtable."""


class RefusedCallError(Exception):
    """An illegal FMI call, raised to pythonfmu's C++ layer (``fmi2Fatal``, which the loader makes ``fmi2Error``)."""


class VersionSkewError(ImportError):
    """The process already runs other code under a name an FMU's bundled code needs."""


_RUNNING: dict[str, dict[str, bytes]] = {}
"""Module or package name -> {file: bytes} of the code the process imported under it (recorded at
import, since a host may delete the folder it came from)."""


def _read(folder: Path, files) -> dict[str, bytes]:
    return {f: (folder / f).read_bytes() for f in files if (folder / f).is_file()}


_RUNNING[__name__] = _read(Path(__file__).parent, ["fmu_support.py"])  # this module's own code


def _files(folder: Path, module: str | None) -> list[str]:
    if module is not None:
        return [f"{module}.py"]
    return sorted(p.relative_to(folder).as_posix() for p in folder.rglob("*")
                  if p.is_file() and p.suffix in (".py", ".csv") and "__pycache__" not in p.parts)


def _digest(code: dict[str, bytes]) -> str:
    import hashlib  # only to word a refusal: an FMU's process loads no hashlib otherwise

    return hashlib.sha256(b"".join(k.encode() + b"\0" + v for k, v in sorted(code.items()))).hexdigest()[:12]


def check_same_code(package: str, resources: Path, module: str | None = None) -> None:
    """Raise :class:`VersionSkewError` if ``package`` runs other code than ``resources/package`` holds.

    Python caches modules by name for the whole process, so a second FMU built from
    other code, or a host that imported its own ``pig_model`` first, would otherwise
    silently run that code. With ``module`` (``"fmu_support"``) only that module counts.
    """
    name = f"{package}.{module}" if module else package
    bundled = resources / package
    if not bundled.is_dir():  # not inside an FMU (the source tree, pythonfmu's builder)
        return
    ours = _read(bundled, _files(bundled, module))
    cached = sys.modules.get(name)
    where = getattr(cached, "__file__", None)
    if cached is None or not where:
        _RUNNING.setdefault(name, ours)  # about to be imported from here
        return
    loaded = Path(where).resolve().parent
    running = _RUNNING.setdefault(name, _read(loaded, ours))
    if {f: running.get(f) for f in ours} != ours:
        raise VersionSkewError(
            f"this FMU carries {package} (code {_digest(ours)}, {bundled}) but the process already runs "
            f"{package} {getattr(cached, '__version__', '')} (code {_digest(running)}, {loaded}); Python keeps "
            f"one {package} per process: run FMUs built from other code (or a host with its own {package}) "
            "in separate processes")


def check_own_class(slave, resources) -> None:
    """Raise :class:`VersionSkewError` unless this instance's FMU carries the code of the class serving it.

    pythonfmu imports the slave module by its name, so an FMU extracted after another
    of the same name is served by the first one's class (and its ``pig_model``):
    identical code is fine, other code is refused, with the reason on stderr too
    (pythonfmu reports a failed instantiation without it).
    """
    module = sys.modules[type(slave).__module__]
    source = Path(module.__file__)
    if not resources or source.resolve().parent == Path(resources).resolve():
        return
    try:
        theirs = _read(Path(resources), [source.name])
        if theirs != _RUNNING.get(module.__name__, theirs):
            raise VersionSkewError(f"this FMU's {source.name} ({resources}) differs from the {module.__name__} "
                                   f"the process already runs ({source.parent}); run it in a separate process")
        check_same_code("pig_model", Path(resources))
        check_same_code("pig_transit_fmu", Path(resources), "fmu_support")
    except VersionSkewError as exc:
        print(f"[FATAL] {slave.instance_name}: {exc}", file=sys.stderr, flush=True)
        raise


def forget_stale(package: str, carrier: str | None = None) -> None:
    """Prepare to import ``package`` for the slave script ``carrier``: drop a stale copy, refuse another.

    A Python host that extracts an FMU, runs it and deletes the folder (fmpy's
    ``simulate_fmu`` does) leaves the FMU's modules cached with a dead path; the
    next FMU would otherwise import the rest of ``package`` from there. Code other
    than the bundled one is refused (:func:`check_same_code`). ``carrier`` defaults
    to the calling script's ``__file__``; its code is recorded for :func:`check_own_class`.
    """
    cached = sys.modules.get(package)
    where = getattr(cached, "__file__", None)
    if cached is not None and where and not os.path.isdir(os.path.dirname(where)):
        for name in [n for n in sys.modules if n == package or n.startswith(package + ".")]:
            del sys.modules[name]
        _RUNNING.pop(package, None)
    caller = sys._getframe(1).f_globals
    carrier = Path(carrier or caller.get("__file__"))
    _RUNNING.setdefault(caller.get("__name__", carrier.stem), _read(carrier.parent, [carrier.name]))
    try:
        check_same_code(package, carrier.parent)
        check_same_code("pig_transit_fmu", carrier.parent, "fmu_support")
    except VersionSkewError as exc:
        print(f"[FATAL] {carrier.stem}: {exc}", file=sys.stderr, flush=True)
        raise


def data_dir(slave) -> Path:
    """This FMU instance's bundled data folder, ``resources/pig_model/data`` (not the cached module's)."""
    return Path(slave.resources) / "pig_model" / "data"


def data_file(slave, value: str) -> str:
    """A file-naming parameter ``value``, relative to this FMU's ``resources/`` when it names a file there.

    An FMU inside an SSP archive carries the scenario's files in its own
    resources (``pig-transit export-ssp``) and names them relative to it; any
    other value (a bundled name, an absolute or working-directory path) is
    returned unchanged.
    """
    if value and not os.path.isabs(value):
        inside = Path(slave.resources) / value
        if inside.is_file():
            return str(inside)
    return value


class Idle:
    """Stands in for the model object before initialisation: every output reads 0 / false."""

    def __getattr__(self, name):
        return 0.0


# -- messages --------------------------------------------------------------------------------------
def _host_logging_on(slave) -> bool:
    """Whether the host enabled this instance's logging (``loggingOn`` / ``fmi2SetDebugLogging``).

    pythonfmu 0.7 forwards a message only when it is; the instance gets the address of
    the C++ logger (``logger``), whose flag sits right after its vtable pointer. For
    another pythonfmu version the layout is unknown: report "off" (messages then also
    go to stderr rather than being lost).
    """
    address = getattr(slave, "_logger_address", None)
    if not address or pythonfmu.__version__ != _LOGGER_LAYOUT_VERSION:
        return False
    return bool(ctypes.c_bool.from_address(address + ctypes.sizeof(ctypes.c_void_p)).value)


def note(slave, message: str, status: Fmi2Status) -> None:
    """Log ``message`` to the host; a warning or worse also goes to stderr if the host's logging is off.

    Without this, a plain ``fmpy simulate`` (logging off) would never show why a
    parameter was refused or that the inputs left the force map.
    """
    slave.log(message, status)
    if status >= Fmi2Status.warning and not _host_logging_on(slave):
        print(f"[{status.name.upper()}] {slave.instance_name}: {message}", file=sys.stderr, flush=True)


def _keep_alive(slave) -> None:
    """Take the references pythonfmu's ``handle_py_exception`` drops while it keeps using the objects."""
    incref = ctypes.pythonapi.Py_IncRef
    incref.argtypes, incref.restype = [ctypes.py_object], None
    for obj in (type(slave), slave, slave.log_queue):
        incref(obj)


def refuse(slave, call: str, reason) -> None:
    """Log ``call`` refused for ``reason`` at ``fmi2Error`` and raise :class:`RefusedCallError` (see module doc)."""
    message = f"{call} refused: {reason}"
    note(slave, message, Fmi2Status.error)
    _keep_alive(slave)
    raise RefusedCallError(message)


def _reason_of(exc: Exception) -> str:
    """The reason a refusal or a discard gives for ``exc``.

    A ``ValueError`` carries a message worded for the user (a refused value); any other
    exception is a fault of ours: ``unexpected <type>: <message>``.
    """
    return str(exc) if isinstance(exc, ValueError) else f"unexpected {type(exc).__name__}: {exc}"


def guarded(call: str, phases=None):
    """Decorate a slave method pythonfmu calls: refuse outside ``phases``; any exception -> :func:`refuse`."""
    def wrap(method):
        @wraps(method)
        def run(slave, *args):
            if phases is not None and slave._phase not in phases:
                refuse(slave, call, f"not allowed when the instance is {slave._phase}")
            try:
                return method(slave, *args)
            except RefusedCallError:
                raise
            except Exception as exc:
                refuse(slave, call, _reason_of(exc))
        return run
    return wrap


# -- variables --------------------------------------------------------------------------------------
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
    var = Real(name, causality=causality, variability=variability, description=text, **kw)
    var.source = source or name  # the attribute path fmi2GetReal reads (see ready)
    slave.register_variable(var)


def boolean(slave, name, text, source):
    """Register a discrete Boolean output read from the dotted attribute ``source``."""
    var = Boolean(name, causality=OUT, variability=DISC, description=text, initial=CALC,
                  getter=reader(slave, source))
    var.source = source  # the attribute path fmi2GetBoolean reads (see ready)
    slave.register_variable(var)


def string(slave, name, text):
    """Register a fixed String parameter."""
    slave.register_variable(String(name, causality=PAR, variability=FIX, description=text))


def unit_of(var) -> str:
    """The unit in the trailing ``[unit]`` of a variable's description."""
    text = var.description or ""
    return text[text.rfind("[") + 1:-1] if text.endswith("]") else ""


def ready(slave, **kwargs):
    """Finish a slave's ``__init__``: the lifecycle, the accessor indexes and the input bounds.

    pythonfmu's own accessors look up and type-check every variable on every call;
    these do one dict lookup, and a list of outputs a host reads again costs one
    C-level ``attrgetter`` call (:func:`get_real`, :func:`get_boolean`). Settable before
    initialisation: inputs and parameters; after it, inputs only (:func:`set_real`).
    """
    check_own_class(slave, kwargs.get("resources"))
    slave._phase = INSTANTIATED
    slave._error = "not initialised"
    slave._t_next = slave._h_last = None
    slave._clear_to_step = False  # see do_step
    slave._logger_address = kwargs.get("logger")
    reals = {vr: v for vr, v in slave.vars.items() if isinstance(v, Real)}
    slave._real_get = {vr: v.source for vr, v in reals.items()}
    slave._bool_get = {vr: v.source for vr, v in slave.vars.items() if isinstance(v, Boolean)}
    slave._real_reads, slave._bool_reads, slave._real_writes = {}, {}, {}
    settable = {vr: v.name for vr, v in reals.items() if v.causality in (IN, PAR)}
    _check_plain(slave, settable.values())
    slave._before_init_set = settable
    slave._input_set = {vr: name for vr, name in settable.items() if reals[vr].causality is IN}
    slave._real_set = slave._before_init_set
    slave._ranges = {vr: _range(slave, name) for vr, name in settable.items()}
    slave._input_names = tuple(slave._input_set.values())
    slave._input_values = _tuple_getter(slave._input_names)
    slave._input_ranges = tuple(slave._ranges[vr] for vr in slave._input_set)


def _range(slave, name) -> tuple[float, float]:
    """``(min, max)`` of the variable ``name`` from the slave's ``BOUNDS``, -inf or inf where it names none."""
    lo, hi = slave.BOUNDS.get(name, (None, None))
    return -math.inf if lo is None else lo, math.inf if hi is None else hi


def _check_plain(slave, names) -> None:
    """Raise ``TypeError`` if a settable variable is a data descriptor (a property) of the slave's class:
    :func:`set_real` writes into the instance's ``__dict__``, which would bypass it."""
    for name in names:
        if hasattr(getattr(type(slave), name, None), "__set__"):
            raise TypeError(f"{type(slave).__name__}.{name} is a settable variable and a data descriptor")


def _why_not(slave, vr, kind, setting: bool) -> str:
    """Why value reference ``vr`` cannot be read or written as ``kind`` now."""
    var = slave.vars.get(vr)
    if var is None:
        return f"no variable has value reference {vr}"
    if not isinstance(var, kind):
        return f"{var.name} (value reference {vr}) is a {type(var).__name__}, not a {kind.__name__}"
    if setting and var.causality is OUT:
        return f"{var.name} is an output"
    if setting and slave._phase == TERMINATED:
        return f"{var.name} cannot be set after fmi2Terminate"
    if setting and var.variability is FIX:
        return f"{var.name} is a fixed parameter: set it before fmi2ExitInitializationMode"
    return f"{var.name} cannot be accessed so"


READERS_KEPT = 32
"""How many distinct value-reference lists :func:`get_real`, :func:`get_boolean` and :func:`set_real` each
keep a reader or a writer for (a host reads and writes a few, every step)."""


def _tuple_getter(paths):
    """A C-level getter of the dotted attribute ``paths`` that returns a tuple (for one path: given twice)."""
    if not paths:
        return lambda _: ()
    return attrgetter(*paths) if len(paths) > 1 else attrgetter(paths[0], paths[0])


def _keep(cache: dict, vrs, entry):
    """Keep ``entry`` in ``cache`` under the value references ``vrs`` (at most :data:`READERS_KEPT`)."""
    if len(cache) >= READERS_KEPT:
        cache.clear()
    cache[tuple(vrs)] = entry
    return entry


def _reader(sources: dict, cache: dict, vrs):
    """``(getter, many)`` for ``vrs``, kept in ``cache`` for the next call: ``getter(slave)`` is the tuple of
    the variables' values (from their ``sources`` attribute paths) if ``many``, else the one value."""
    paths = [sources[vr] for vr in vrs]  # KeyError: no such variable of this type
    many = len(paths) != 1
    return _keep(cache, vrs, (_tuple_getter(paths) if many else attrgetter(paths[0]), many))


def get_real(slave, vrs):
    """``fmi2GetReal`` through the index (assign as a class attribute); a list, as pythonfmu's C++ layer needs."""
    try:
        getter, many = slave._real_reads.get(tuple(vrs)) or _reader(slave._real_get, slave._real_reads, vrs)
        return list(getter(slave)) if many else [getter(slave)]
    except KeyError as exc:
        refuse(slave, "fmi2GetReal", _why_not(slave, exc.args[0], Real, False))
    except Exception as exc:
        refuse(slave, "fmi2GetReal", _reason_of(exc))


def _first_write(slave, vrs, values) -> None:
    """Write ``values`` one by one as :func:`set_real`'s first call with ``vrs`` (a ``KeyError`` at the first
    that cannot be set now, the earlier ones written), then keep ``(name, min, max)`` of each for the next.

    The values are left for ``fmi2DoStep`` to check.
    """
    slave._clear_to_step = False
    names = slave._real_set
    for vr, value in zip(vrs, values, strict=False):
        setattr(slave, names[vr], value)
    _keep(slave._real_writes, vrs, tuple((names[vr], *slave._ranges[vr]) for vr in vrs))


def set_real(slave, vrs, values):
    """``fmi2SetReal`` through the index (assign as a class attribute): inputs, and parameters before init.

    A value outside ``BOUNDS`` (or NaN) makes the next ``fmi2DoStep`` check every input (see :func:`do_step`).
    """
    try:
        if len(vrs) != len(values):  # a reason naming both counts (zip's strict error names neither)
            raise ValueError(f"{len(vrs)} value references but {len(values)} values")
        write = slave._real_writes.get(tuple(vrs))
        if write is None:
            return _first_write(slave, vrs, values)
        own = slave.__dict__  # as setattr: no settable variable is a data descriptor (_check_plain)
        for (name, low, high), value in zip(write, values, strict=False):  # lengths checked above
            own[name] = value
            try:
                if not low <= value <= high:  # also a NaN
                    slave._clear_to_step = False
            except TypeError:  # not a number (only from Python): the step's check gives the reason, as before
                slave._clear_to_step = False
    except KeyError as exc:
        refuse(slave, "fmi2SetReal", _why_not(slave, exc.args[0], Real, True))
    except Exception as exc:
        refuse(slave, "fmi2SetReal", _reason_of(exc))


def get_boolean(slave, vrs):
    """``fmi2GetBoolean`` through the index (assign as a class attribute), as :func:`get_real`."""
    try:
        getter, many = slave._bool_reads.get(tuple(vrs)) or _reader(slave._bool_get, slave._bool_reads, vrs)
        return list(map(bool, getter(slave))) if many else [bool(getter(slave))]
    except KeyError as exc:
        refuse(slave, "fmi2GetBoolean", _why_not(slave, exc.args[0], Boolean, False))
    except Exception as exc:
        refuse(slave, "fmi2GetBoolean", _reason_of(exc))


@guarded("fmi2GetString")
def get_string(slave, vrs):
    """``fmi2GetString``: String parameters only."""
    out = []
    for vr in vrs:
        var = slave.vars.get(vr)
        if not isinstance(var, String):
            raise ValueError(_why_not(slave, vr, String, False))
        out.append(str(var.getter()))
    return out


@guarded("fmi2SetString")
def set_string(slave, vrs, values):
    """``fmi2SetString``: the String parameters (all fixed), before initialisation ends; no values, no change."""
    for vr, value in zip(vrs, values, strict=True):
        var = slave.vars.get(vr)
        if not isinstance(var, String) or var.causality is OUT or slave._phase not in (INSTANTIATED, INITIALISING):
            raise ValueError(_why_not(slave, vr, String, True))
        if not isinstance(value, str):
            raise ValueError(f"{var.name} = {value!r}: not a string")
        var.setter(value)


@guarded("fmi2GetInteger")
def get_integer(slave, vrs):
    """``fmi2GetInteger``: the FMUs have no Integer variable."""
    for vr in vrs:
        raise ValueError(_why_not(slave, vr, pythonfmu.Integer, False))
    return []


@guarded("fmi2SetInteger")
def set_integer(slave, vrs, values):
    """``fmi2SetInteger``: the FMUs have no Integer variable."""
    for vr in vrs:
        raise ValueError(_why_not(slave, vr, pythonfmu.Integer, True))


@guarded("fmi2SetBoolean")
def set_boolean(slave, vrs, values):
    """``fmi2SetBoolean``: every Boolean is an output."""
    for vr in vrs:
        raise ValueError(_why_not(slave, vr, Boolean, True))


# -- lifecycle ------------------------------------------------------------------------------------
@guarded("fmi2SetupExperiment", (INSTANTIATED,))
def setup_experiment(slave, start_time, stop_time=None, tolerance=None):
    """Record the start time the first step must begin at."""
    if not math.isfinite(start_time):
        raise ValueError(f"startTime = {start_time!r} s: must be finite")
    slave._t_next = float(start_time)


@guarded("fmi2EnterInitializationMode", (INSTANTIATED,))
def enter_initialization_mode(slave):
    """Enter initialisation: parameters stay settable until it ends."""
    slave._phase = INITIALISING


def check_bounds(slave, names) -> None:
    """Raise ``ValueError`` naming the variable, value and range unless each of ``names`` is within ``BOUNDS``."""
    from pig_model.checks import check_number  # after the slave's forget_stale (see there)

    by_name = {v.name: v for v in slave.vars.values()}
    for name in names:
        lo, hi = slave.BOUNDS.get(name, (None, None))
        check_number(name, getattr(slave, name), unit_of(by_name[name]), lo, hi)


@guarded("fmi2ExitInitializationMode", (INITIALISING,))
def exit_initialization_mode(slave):
    """Build the model from the parameters; an unusable one is refused and every step then discarded."""
    _to_stepping(slave)
    try:
        check_bounds(slave, list(slave._before_init_set.values()))
        model = slave._build()
    except Exception as exc:
        slave._error = _reason_of(exc)
        raise ValueError(f"{slave._error}; every step will be discarded") from None
    slave._error = None
    slave._start(model)


def _to_stepping(slave) -> None:
    """Enter the stepping phase, in which only the inputs can be set."""
    slave._phase = STEPPING
    _settable(slave, slave._input_set)


def _settable(slave, index: dict) -> None:
    """From now on :func:`set_real` writes the Reals of ``index`` (value reference -> name) only."""
    slave._real_set = index
    slave._real_writes.clear()
    slave._clear_to_step = False


@guarded("fmi2Terminate", (STEPPING,))
def terminate(slave):
    """End the run: from now on only the getters and the FMU-state functions answer (see the module doc)."""
    slave._phase = TERMINATED
    _settable(slave, {})


def _discard(slave, current_time, reason) -> bool:
    note(slave, f"step at t = {current_time!r} s discarded: {reason}", Fmi2Status.discard)
    return False


def _step_refusal(slave, t, h):
    """Why a step from ``t`` [s] over ``h`` [s] cannot be taken now, or None (then the instance is clear
    to step, see :func:`do_step`).

    One test without building any message (NaN fails every comparison); only a step it
    does not pass goes through :func:`_step_problem`.
    """
    expected = slave._t_next
    if (slave._phase is STEPPING and slave._error is None and t - t == 0.0 and 0.0 < h < math.inf
            and (t == expected or expected is None or _joins(slave, t, h, expected))):  # exact: the common case
        # not strict: a single input's getter gives its value twice (see _tuple_getter)
        for (low, high), value in zip(slave._input_ranges, slave._input_values(slave), strict=False):
            if not low <= value <= high:  # also a NaN
                break
        else:
            slave._clear_to_step = True
            return None
    reason = _step_problem(slave, t, h)
    slave._clear_to_step = reason is None
    return reason


def _step_problem(slave, t, h):
    """The reason :func:`_step_refusal` gives for a step its fast test did not pass, or None."""
    if slave._phase != STEPPING:
        return f"fmi2DoStep is not allowed when the instance is {slave._phase}"
    if slave._error is not None:
        return slave._error
    if not math.isfinite(t):
        return f"currentCommunicationPoint = {t!r} s: must be finite"
    if not (h > 0.0 and math.isfinite(h)):
        return f"communicationStepSize = {h!r} s: must be finite and > 0"
    expected = slave._t_next
    if expected is not None and not _joins(slave, t, h, expected):
        return f"currentCommunicationPoint = {t!r} s does not continue the last step, which ended at {expected!r} s"
    check_bounds(slave, slave._input_names)  # raises for the input the fast test refused
    return None


def _joins(slave, t, h, expected) -> bool:
    """Whether a step from ``t`` [s] over ``h`` [s] continues the last one, which ended at ``expected`` [s].

    The slack is :data:`STEP_JOIN_TOLERANCE` of the two steps, and 4 ulps of ``expected``.
    """
    return abs(t - expected) <= STEP_JOIN_TOLERANCE * (h + (slave._h_last or 0.0)) + 4.0 * math.ulp(expected)


def do_step(slave, current_time, step_size) -> bool:
    """``fmi2DoStep``: check the call and the inputs, run ``_advance``; discard (and keep the state) on a problem.

    ``_clear_to_step`` says the instance is stepping, initialised without error, and every input
    was set, since :func:`_step_refusal` found them all within ``BOUNDS``, only to values within
    them (:func:`set_real` clears it otherwise, as do every change of phase, a restored state and
    the first write of a list of inputs). Then a step that starts exactly where the last one ended
    is taken on the test of the communication point and step size alone.
    """
    try:
        if not (slave._clear_to_step and current_time == slave._t_next and current_time - current_time == 0.0
                and 0.0 < step_size < math.inf):
            reason = _step_refusal(slave, current_time, step_size)
            if reason is not None:
                return _discard(slave, current_time, reason)
        slave._advance(current_time, step_size)
    except Exception as exc:
        return _discard(slave, current_time, _reason_of(exc))
    slave._t_next, slave._h_last = current_time + step_size, step_size
    return True


# -- FMU state --------------------------------------------------------------------------------------
def _parameters(slave) -> dict:
    return {v.name: v.getter() for v in slave.vars.values() if v.causality is PAR}


def _all_finite(obj, key=None) -> bool:
    if isinstance(obj, float):
        return math.isfinite(obj) or key in NAN_IN_STATE
    if isinstance(obj, dict):
        return all(_all_finite(v, k) for k, v in obj.items())
    if isinstance(obj, (list, tuple)):
        return all(_all_finite(v, key) for v in obj)
    return True


@guarded("fmi2GetFMUstate")
def get_fmu_state(slave):
    """The instance's state: its model, phase, parameters, inputs and the model's evolving state."""
    started = slave._phase in (STEPPING, TERMINATED) and slave._error is None
    return {"model": type(slave).__name__, "phase": _recorded_phase(slave),
            "error": slave._error, "parameters": _parameters(slave),
            "inputs": {v.name: v.getter() for v in slave.vars.values() if v.causality is IN},
            "state": slave._model_state() if started else None}


def _recorded_phase(slave) -> str:
    """The phase a state of ``slave`` records: a terminated instance's counts as stepping (see the module doc)."""
    return STEPPING if slave._phase == TERMINATED else slave._phase


def _state_refusal(slave, state):
    """Why ``state`` cannot be restored into ``slave``, or None."""
    if not isinstance(state, dict) or "model" not in state:
        return state.get("invalid", "not a state of this FMU") if isinstance(state, dict) else "not a state"
    if state["model"] != type(slave).__name__:
        return f"the state is a {state['model']} state, this is {type(slave).__name__}"
    if state["phase"] != _recorded_phase(slave):
        return f"the state was taken when its instance was {state['phase']}, this instance is {slave._phase}"
    if state["error"] is not None and slave._error is None:
        return f"the state is of an instance whose initialisation was refused ({state['error']})"
    if state["error"] is None and slave._error is not None:
        return f"the state is of an initialised instance, this instance's initialisation was refused ({slave._error})"
    ours = _parameters(slave)
    for name, value in state["parameters"].items():
        if ours.get(name) != value:
            return f"the state has {name} = {value!r}, this instance {ours.get(name)!r}: restore into an " \
                   f"instance with the same parameters"
    if not _all_finite(state["inputs"]) or not _all_finite(state["state"]):
        return "the state holds NaN or infinite values"
    inputs = {v.name for v in slave.vars.values() if v.causality is IN}
    if not isinstance(state["inputs"], dict) or set(state["inputs"]) != inputs:
        return f"the state's inputs must be exactly this FMU's ({', '.join(sorted(inputs))})"
    return None


@guarded("fmi2SetFMUstate", (INSTANTIATED, INITIALISING, STEPPING, TERMINATED))
def set_fmu_state(slave, state):
    """Restore a state of an instance of the same FMU, in the same phase and with the same parameters.

    A terminated instance takes a state taken while stepping (or after ``fmi2Terminate``, which
    :func:`get_fmu_state` records as stepping): FMI 2.0 allows ``fmi2SetFMUstate`` after ``fmi2Terminate``,
    and the instance steps again.
    """
    reason = _state_refusal(slave, state)
    if reason is not None:
        raise ValueError(reason)
    by_name = {v.name: v for v in slave.vars.values()}
    before = {name: by_name[name].getter() for name in state["inputs"]}
    try:
        for name, value in state["inputs"].items():  # first: the restored model publishes its outputs at them
            by_name[name].setter(value)
        if state["state"] is not None and slave._error is None:
            slave._restore(state["state"])
    except Exception:  # refused (a model checks its state before it changes): the inputs as they were
        for name, value in before.items():
            by_name[name].setter(value)
        raise
    slave._clear_to_step = False  # the restored inputs are checked by the next step
    slave._t_next = slave._h_last = None  # the next step may start anywhere
    if slave._phase == TERMINATED:
        _to_stepping(slave)


def state_to_bytes(state) -> bytes:
    """Serialise a state (never raises: a state that cannot be written becomes an invalid one)."""
    try:
        return json.dumps(state).encode("utf-8")
    except Exception as exc:
        return json.dumps({"invalid": f"the state could not be serialised: {exc}"}).encode("utf-8")


def state_from_bytes(data: bytes):
    """Deserialise a state (never raises: bytes that are not a state give one :func:`set_fmu_state` refuses)."""
    try:
        return json.loads(bytes(data).decode("utf-8"))
    except Exception as exc:
        return {"invalid": f"the serialised state could not be read: {type(exc).__name__}"}


AUTHOR = "pig-transit developers"
LICENSE = "MIT"
"""The ``author`` and ``license`` attributes every slave's model description carries."""


def fmi_slave(cls):
    """Class decorator: give a slave the guarded FMI methods of this module (see the module doc).

    Also sets the slave's ``author`` and ``license`` (:data:`AUTHOR`, :data:`LICENSE`) unless it names its own.
    """
    for name, value in (("author", AUTHOR), ("license", LICENSE)):
        if name not in cls.__dict__:
            setattr(cls, name, value)
    for name, function in (("get_real", get_real), ("set_real", set_real), ("get_boolean", get_boolean),
                           ("get_string", get_string), ("set_string", set_string),
                           ("get_integer", get_integer), ("set_integer", set_integer),
                           ("set_boolean", set_boolean), ("setup_experiment", setup_experiment),
                           ("enter_initialization_mode", enter_initialization_mode),
                           ("exit_initialization_mode", exit_initialization_mode), ("terminate", terminate),
                           ("_get_fmu_state", get_fmu_state), ("_set_fmu_state", set_fmu_state)):
        setattr(cls, name, function)
    cls._fmu_state_to_bytes = staticmethod(state_to_bytes)
    cls._fmu_state_from_bytes = staticmethod(state_from_bytes)
    return cls
