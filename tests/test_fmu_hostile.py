"""Every FMU through a fixed list of hostile call sequences and values (issue 9).

Each case runs on a fresh instance, in a worker subprocess (this file run as a
script) with a timeout; cases are batched, and a batch that dies or hangs is
resumed after the case it was in. Per case the suite asserts: no crash (exit
code), no hang (timeout), no NaN or infinite Real output after any call, the
status required for the illegal call (``fmi2Discard`` for a refused step,
``fmi2Error`` for every other refusal: the instance survives it, so not
``fmi2Fatal``) with a logged reason, and, where the instance is still stepping,
that a legal step afterwards succeeds.

An instantiation with a wrong GUID must give a NULL instance and a logged
reason (counted as ``fmi2Error``: ``fmi2Instantiate`` has no status).

Calls with NULL pointers (:data:`NULL_CALLS`: value-reference and value
arrays, FMU states and their buffers, status and derivative arrays) go through
ctypes as a host would make them: each must be refused with ``fmi2Error`` and
a logged reason where FMI 2.0 makes it illegal, and answered ``fmi2OK`` where
it is legal (no values, ``n = 0``; ``fmi2FreeFMUstate`` of a NULL state, which
FMI 2.0 ignores, also on a pointer the first call set to NULL).

The cases are derived from each FMU's model description (every input,
parameter, output and string), plus the values the adversarial pass found
(``EXTRA``), so an FMU added to ``build.FMUS`` (the SpeedController now, the
compressible line when it lands) is covered without editing this file; add
its known-bad strings and values to ``EXTRA``.
"""

from __future__ import annotations

import ctypes
import json
import math
import os
import subprocess
import sys
from collections import Counter
from ctypes import byref, c_char, c_char_p, c_double, c_int, c_size_t, c_uint, c_void_p

NAN, INF = float("nan"), float("inf")
BATCH_TIMEOUT = 60.0
"""Seconds a worker may take for one batch [s]: the whole list runs in about 10 s."""

EXTRA = {  # FMU: (bad start values, bad input values) beyond the generic ones
    "PigTransit": ([("fluid_density", 1e40), ("force_map", "watr"), ("force_map", "/dev/zero"),
                    ("force_map", "/"), ("force_map", ""), ("initial_position", 2e5),
                    ("friction_table", "/dev/zero"), ("friction_table", "/"), ("friction_table", "no_such.csv"),
                    ("pipe_inner_diameter", 0.2), ("fluid_density", -1.0)],
                   [("bypass_diameter", 0.0), ("bypass_diameter", 5.0), ("inclination", 2.0),
                    ("fluid_density", -1.0), ("pipe_inner_diameter", -1.0), ("pipe_inner_diameter", 0.2),
                    ("pipe_inner_diameter", 5.0), ("pipe_inner_diameter", 1e-300)]),
    "PipelineFlow": ([("profile", "alps"), ("profile", "/dev/zero"), ("profile", "/"), ("inlet_mode", "gravity"),
                      ("pig_pressure_drop", 1e150), ("pig_pressure_drop", 1e200)],
                     [("pig_pressure_drop", 1e150), ("pig_pressure_drop", 1e200)]),
    "SpeedController": ([("d_min", 0.5), ("d_max", -1.0)], []),
}
BAD_REALS = (NAN, INF, -INF, 1e300, -1e300)
DISCARD, ERROR = 2, 3
OTHER_GUID = "00000000-0000-0000-0000-000000000000"
LAST_SUCCESSFUL_TIME, TERMINATED, PENDING_STATUS = 2, 3, 1  # fmi2StatusKind values
REQUIRED = {"doStep": DISCARD}
"""The status an illegal call must get, by operation (``ERROR`` otherwise; ``fixed`` is a check, no call)."""


# -- the cases -------------------------------------------------------------------------------------
def cases_for(fmu: str, md) -> list[dict]:
    """The hostile cases for one FMU: each is a start-value dict and a list of calls; one call is illegal."""
    by = {}
    for v in md.modelVariables:
        by.setdefault((v.type, v.causality), []).append(v)
    reals = [v for v in md.modelVariables if v.type == "Real"]
    real_pars, inputs = by.get(("Real", "parameter"), []), by.get(("Real", "input"), [])
    outputs = [v for v in md.modelVariables if v.causality == "output"]
    strings = by.get(("String", "parameter"), [])
    other = next((v for v in md.modelVariables if v.type != "Real"), None)
    r0 = reals[0].valueReference
    cases = []

    def case(name, calls, start=None, init=True, recover=True, guid=None):
        cases.append({"fmu": fmu, "name": f"{fmu}: {name}", "start": start or {}, "init": init,
                      "calls": calls, "recover": recover, "guid": guid})

    for guid in (OTHER_GUID, "", md.guid + "0"):  # fmi2Instantiate's only answer is NULL (counted as Error)
        case(f"instantiate with GUID {guid!r}", [], guid=guid)

    for vr in (9999, 2**31 - 1, 2**32 - 1):
        case(f"getReal vr {vr}", [["getReal", [vr], True]])
        case(f"setReal vr {vr}", [["setReal", [vr], [1.0], True]])
    case("getBoolean on a Real", [["getBoolean", [r0], True]])
    case("getInteger", [["getInteger", [r0], True]])
    case("setInteger", [["setInteger", [r0], [1], True]])
    case("getString on a Real", [["getString", [r0], True]])
    case("setString on a Real", [["setString", [r0], ["x"], True]])
    case("setBoolean on a Real", [["setBoolean", [r0], [True], True]])
    if other is not None:
        case(f"getReal on {other.type} {other.name}", [["getReal", [other.valueReference], True]])
    case("50 refused calls in a row", [["getReal", [9999], True]] * 50)
    for v in outputs:
        call = "setReal" if v.type == "Real" else "setBoolean"
        case(f"set output {v.name}", [[call, [v.valueReference], [1.0 if v.type == "Real" else True], True]])
    for v in real_pars:
        case(f"set {v.name} after init", [["setReal", [v.valueReference], [1.0], True], ["fixed", v.valueReference]])
        for value in BAD_REALS:
            case(f"{v.name} = {value}", [], start={v.name: value})
    for v in strings:
        case(f"setString {v.name} after init", [["setString", [v.valueReference], ["x"], True]])
    for v in inputs:
        for value in BAD_REALS:
            case(f"input {v.name} = {value}", [["setReal", [v.valueReference], [value], False],
                                                ["doStep", 1.0, 1.0, True]], recover=False)
    starts, values = EXTRA.get(fmu, ([], []))
    for name, value in starts:
        case(f"start {name} = {value!r}", [], start={name: value})
    for name, value in values:
        vr = next(v.valueReference for v in inputs if v.name == name)
        case(f"input {name} = {value!r}", [["setReal", [vr], [value], False], ["doStep", 1.0, 1.0, True]],
             recover=False)
    for t, h in ((NAN, 1.0), (INF, 1.0), (-INF, 1.0), (1.0, NAN), (1.0, 0.0), (1.0, -1.0), (1.0, INF),
                 (1.0, -INF), (0.0, 1.0), (5.0, 1.0), (-3.0, 1.0), (1.0 + 1e-3, 1.0)):
        case(f"doStep({t}, {h}) after a step to 1 s", [["doStep", 0.0, 1.0, False], ["doStep", t, h, True]])
    case("doStep before initialisation", [["doStep", 0.0, 1.0, True]], init=False, recover=False)
    case("doStep in initialisation mode", [["doStep", 0.0, 1.0, True]], init="enter", recover=False)
    case("exitInitializationMode twice", [["exitInitializationMode", True]])
    case("enterInitializationMode after init", [["enterInitializationMode", True]])
    case("setupExperiment after init", [["setupExperiment", True]])
    case("terminate before init", [["terminate", True]], init=False, recover=False)
    case("terminate twice", [["terminate", False], ["terminate", True]], recover=False)
    case("doStep after terminate", [["terminate", False], ["doStep", 0.0, 1.0, True]], recover=False)
    case("setReal after terminate", [["terminate", False], ["setReal", [inputs[0].valueReference], [1.0], True]],
         recover=False)
    case("setFMUstate after terminate (legal in FMI 2.0: the instance steps again)",
         [["getFMUstate"], ["terminate", False], ["setFMUstate", False]])
    case("uninitialised state after terminate", [["terminate", False], ["foreignState", fmu, {}, False, True]],
         recover=False)
    case("uninitialised state into a running instance", [["foreignState", fmu, {}, False, True]])
    if real_pars:
        p = real_pars[0]
        case(f"state with other {p.name}", [["foreignState", fmu, {p.name: _other(p)}, True, True]])
    other_fmu = next((name for name in EXTRA if name != fmu), None)
    case(f"{other_fmu} state", [["foreignState", other_fmu, {}, True, True]])
    case("state with NaN", [["doStep", 0.0, 1.0, False], ["nanState", True]])
    case("garbage serialised state", [["garbageState", True]])
    for name, (illegal, kind, _) in NULL_CALLS.items():
        vr = next((v.valueReference for v in md.modelVariables if v.type == kind), r0)
        case(name, [["null", name, vr, illegal]])
    return cases


# -- calls with NULL pointers, made through ctypes (run in the worker) ----------------------------
KINDS = {"Real": c_double, "Integer": c_int, "Boolean": c_int, "String": c_char_p}


def _values(kind, op):
    """A one-element value array of ``kind`` (for fmi2Set*: a legal value)."""
    return (KINDS[kind] * 1)(b"x" if kind == "String" else 0) if op == "Set" else (KINDS[kind] * 1)()


def _accessor_calls() -> dict:
    """NULL arrays for every fmi2Get*/fmi2Set*: name -> (illegal, kind, call(f, vr))."""
    calls = {}
    for kind in KINDS:
        for op in ("Get", "Set"):
            fn = f"fmi2{op}{kind}"
            calls[f"{fn}(vr NULL, n 1)"] = (True, kind, lambda f, vr, fn=fn, k=kind, op=op: getattr(f, fn)(
                f.component, None, 1, _values(k, op)))
            calls[f"{fn}(value NULL, n 1)"] = (True, kind, lambda f, vr, fn=fn: getattr(f, fn)(
                f.component, (c_uint * 1)(vr), 1, None))
            calls[f"{fn}(NULL, 0, NULL)"] = (False, kind, lambda f, vr, fn=fn: getattr(f, fn)(
                f.component, None, 0, None))
    calls["fmi2SetString(value[0] NULL)"] = (True, "String", lambda f, vr: f.fmi2SetString(
        f.component, (c_uint * 1)(vr), 1, (c_char_p * 1)(None)))
    return calls


def _with_state(f, call):
    """``call(state)`` on a state of ``f`` just taken, which is freed afterwards."""
    state = f.getFMUstate()
    try:
        call(state)
    finally:
        f.freeFMUstate(state)


def _serialised(f) -> bytes:
    return bytes(f.serializeFMUstate(f.getFMUstate()))


def _free_twice(f):
    """FMI 2.0: fmi2FreeFMUstate returns NULL in its argument, so freeing through it again is ignored.

    A pointer left non-NULL counts as a failed call (``fmi2Error``): the second call would free it again.
    """
    from fmpy.fmi1 import FMICallException

    state = f.getFMUstate()
    f.fmi2FreeFMUstate(f.component, byref(state))
    if state.value is not None:
        raise FMICallException(function="fmi2FreeFMUstate (state pointer not set to NULL)", status=ERROR)
    f.fmi2FreeFMUstate(f.component, byref(state))


def _state_calls() -> dict:
    """NULL FMU states, state pointers and buffers: name -> (illegal, kind, call(f, vr))."""
    buf = (c_char * (1 << 16))()
    return {
        "fmi2GetFMUstate(NULL)": (True, None, lambda f, vr: f.fmi2GetFMUstate(f.component, None)),
        "fmi2SetFMUstate(NULL)": (True, None, lambda f, vr: f.fmi2SetFMUstate(f.component, None)),
        "fmi2FreeFMUstate(NULL)": (True, None, lambda f, vr: f.fmi2FreeFMUstate(f.component, None)),
        "fmi2FreeFMUstate(&NULL)": (False, None, lambda f, vr: f.fmi2FreeFMUstate(f.component, byref(c_void_p()))),
        "fmi2FreeFMUstate twice through one pointer": (False, None, lambda f, vr: _free_twice(f)),
        "fmi2SerializedFMUstateSize(NULL state)": (True, None, lambda f, vr: f.fmi2SerializedFMUstateSize(
            f.component, None, byref(c_size_t()))),
        "fmi2SerializedFMUstateSize(size NULL)": (True, None, lambda f, vr: _with_state(
            f, lambda s: f.fmi2SerializedFMUstateSize(f.component, s, None))),
        "fmi2SerializeFMUstate(NULL state)": (True, None, lambda f, vr: f.fmi2SerializeFMUstate(
            f.component, None, buf, len(buf))),
        "fmi2SerializeFMUstate(buffer NULL)": (True, None, lambda f, vr: _with_state(
            f, lambda s: f.fmi2SerializeFMUstate(f.component, s, None, len(buf)))),
        "fmi2DeSerializeFMUstate(buffer NULL)": (True, None, lambda f, vr: f.fmi2DeSerializeFMUstate(
            f.component, None, 100, byref(c_void_p()))),
        "fmi2DeSerializeFMUstate(buffer NULL, size 0)": (True, None, lambda f, vr: f.fmi2DeSerializeFMUstate(
            f.component, None, 0, byref(c_void_p()))),
        "fmi2DeSerializeFMUstate(state NULL)": (True, None, lambda f, vr: (lambda data: f.fmi2DeSerializeFMUstate(
            f.component, ctypes.create_string_buffer(data, len(data)), len(data), None))(_serialised(f))),
    }


def _other_calls() -> dict:
    """NULL arrays of the derivative functions and NULL status pointers: name -> (illegal, kind, call(f, vr))."""
    real = (c_double * 1)()
    vrs, order = (c_uint * 1)(), (c_int * 1)(1)
    calls = {
        "fmi2SetDebugLogging(categories NULL, n 1)": (True, None, lambda f, vr: f.fmi2SetDebugLogging(
            f.component, 1, 1, None)),
        "fmi2SetDebugLogging(categories[0] NULL)": (True, None, lambda f, vr: f.fmi2SetDebugLogging(
            f.component, 1, 1, (c_char_p * 1)(None))),
        "fmi2SetDebugLogging(on, 0, NULL)": (False, None, lambda f, vr: f.fmi2SetDebugLogging(
            f.component, 1, 0, None)),
        "fmi2GetDirectionalDerivative(NULL arrays)": (True, None, lambda f, vr: f.fmi2GetDirectionalDerivative(
            f.component, None, 1, None, 1, None, None)),
        "fmi2SetRealInputDerivatives(NULL arrays)": (True, None, lambda f, vr: f.fmi2SetRealInputDerivatives(
            f.component, None, 1, None, None)),
        "fmi2SetRealInputDerivatives(value NULL)": (True, None, lambda f, vr: f.fmi2SetRealInputDerivatives(
            f.component, vrs, 1, order, None)),
        "fmi2GetRealOutputDerivatives(NULL arrays)": (True, None, lambda f, vr: f.fmi2GetRealOutputDerivatives(
            f.component, None, 1, None, None)),
        "fmi2GetRealOutputDerivatives(value NULL)": (True, None, lambda f, vr: f.fmi2GetRealOutputDerivatives(
            f.component, vrs, 1, order, None)),
        "fmi2GetDirectionalDerivative(df NULL)": (True, None, lambda f, vr: f.fmi2GetDirectionalDerivative(
            f.component, vrs, 1, vrs, 1, real, None)),
        "fmi2GetDirectionalDerivative(known NULL, nUnknown 1)": (True, None, lambda f, vr:
            f.fmi2GetDirectionalDerivative(f.component, vrs, 1, None, 1, None, real)),
    }
    for fn, kind in (("fmi2GetStatus", PENDING_STATUS), ("fmi2GetRealStatus", LAST_SUCCESSFUL_TIME),
                     ("fmi2GetIntegerStatus", LAST_SUCCESSFUL_TIME), ("fmi2GetBooleanStatus", TERMINATED),
                     ("fmi2GetStringStatus", PENDING_STATUS)):
        calls[f"{fn}(value NULL)"] = (True, None, lambda f, vr, fn=fn, kind=kind: getattr(f, fn)(
            f.component, kind, None))
    return calls


NULL_CALLS = {**_accessor_calls(), **_state_calls(), **_other_calls()}
"""Calls with NULL pointers: name -> (illegal, type of the variable passed or None, call(f, vr))."""


def _other(var) -> float:
    """A legal value of a Real parameter other than its start."""
    start = float(var.start)
    return start * 1.01 if start else 1e-3


# -- the worker (this file run as a script) -------------------------------------------------------
class Worker:
    """Runs cases on fresh instances of the FMUs named in them; one JSON line per case on stdout."""

    def __init__(self, paths: dict):
        from fmpy import extract, read_model_description

        self.fmus = {name: (read_model_description(p), extract(p)) for name, p in paths.items()}
        self.count = 0

    def instantiate(self, fmu, guid=None):
        """A new instance of ``fmu`` (instantiated with ``guid``, else its own), its log, and None; or, if
        fmi2Instantiate returns NULL, the unloaded slave object, its log and the failure."""
        from fmpy.fmi2 import FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE

        md, unzipdir = self.fmus[fmu]
        self.count += 1
        messages = []
        cb = fmi2CallbackFunctions()
        cb.logger = fmi2CallbackLoggerTYPE(lambda env, inst, status, cat, msg: messages.append((status, msg)))
        f = FMU2Slave(guid=md.guid if guid is None else guid, unzipDirectory=unzipdir,
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName=f"c{self.count}")
        f._keep = (cb, messages)
        try:
            f.instantiate(loggingOn=True, callbacks=cb)
        except Exception as exc:  # fmpy: "Failed to instantiate model"
            f.freeLibrary()
            return f, messages, exc
        return f, messages, None

    def refused_instantiation(self, case) -> dict:
        """A case whose illegal call is fmi2Instantiate: a NULL instance and a logged Error are clean."""
        f, messages, failure = self.instantiate(case["fmu"], case["guid"])
        if failure is None:
            f.freeInstance()
        return {"name": case["name"], "statuses": [0 if failure is None else ERROR], "illegal": [True],
                "required": [ERROR], "nan": False, "logged": any(st >= ERROR for st, _ in messages)}

    def new(self, fmu, start, init=True):
        md = self.fmus[fmu][0]
        f, messages, failure = self.instantiate(fmu)
        if failure is not None:
            raise failure
        names = {v.name: v for v in md.modelVariables}
        status = 0
        if init:
            status = max(status, _status(f.setupExperiment, startTime=0.0))
            status = max(status, _status(f.enterInitializationMode))
            for name, value in start.items():
                v = names[name]
                call = f.setString if v.type == "String" else f.setReal
                status = max(status, _status(call, [v.valueReference], [value]))
            if init is True:
                status = max(status, _status(f.exitInitializationMode))
        return f, messages, status

    def run(self, case) -> dict:
        if case["guid"] is not None:
            return self.refused_instantiation(case)
        md = self.fmus[case["fmu"]][0]
        f, messages, init_status = self.new(case["fmu"], case["start"], case["init"])
        out = {"name": case["name"], "statuses": [], "illegal": [], "required": [], "nan": False, "logged": True}
        if case["start"]:  # a bad start value: exitInitializationMode is the illegal call
            out["statuses"].append(init_status)
            out["illegal"].append(True)
            out["required"].append(ERROR)
        self.state, self.t = None, 0.0
        for call in case["calls"]:
            n_before = len(messages)
            status, illegal = self.call(f, md, call)
            out["statuses"].append(status)
            out["illegal"].append(illegal)
            out["required"].append(REQUIRED.get(call[0], ERROR) if illegal and call[0] != "fixed" else None)
            if illegal and status > 1 and not any(st >= 2 for st, _ in messages[n_before:]):
                out["logged"] = False
            out["nan"] = out["nan"] or not _finite_outputs(f, md)
        if case["recover"] and case["init"] is True and not case["start"]:
            out["recovered"] = _status(f.doStep, self.t, 1.0) <= 1
        out["nan"] = out["nan"] or not _finite_outputs(f, md)
        _status(f.terminate)
        f.freeInstance()
        return out

    def call(self, f, md, call):
        """One call of a case; returns (status, whether it is illegal)."""
        op, *args = call
        if op == "doStep":
            t, h, illegal = args
            status = _status(f.doStep, t, h)
            if status <= 1:
                self.t = t + h
            return status, illegal
        if op == "fixed":  # the refused parameter must still read the value in use, else it was accepted
            v = next(v for v in md.modelVariables if v.valueReference == args[0])
            return 0, f.getReal([args[0]])[0] != float(v.start)
        if op == "getFMUstate":
            self.state = f.getFMUstate()
            return 0, False
        if op == "setFMUstate":
            return _status(f.setFMUstate, self.state), args[0]
        if op == "foreignState":
            return self.foreign_state(f, *args)
        if op == "nanState":
            state = json.loads(bytes(f.serializeFMUstate(f.getFMUstate())))
            state["state"] = _poison(state["state"])
            data = json.dumps(state).encode()
            return _status(f.setFMUstate, f.deSerializeFMUstate(data)), True
        if op == "null":
            name, vr, illegal = args
            return _status(NULL_CALLS[name][2], f, vr), illegal
        if op == "garbageState":
            return _status(lambda: f.setFMUstate(f.deSerializeFMUstate(b"\x00\xff{not a state"))), True
        if op in ("exitInitializationMode", "enterInitializationMode", "terminate"):
            return _status(getattr(f, op)), args[0]
        if op == "setupExperiment":
            return _status(f.setupExperiment, startTime=0.0), args[0]
        *values, illegal = args
        return _status(getattr(f, op), *values), illegal

    def foreign_state(self, f, fmu, start, initialised, illegal):
        g, _, _ = self.new(fmu, start, init=initialised)
        if initialised:
            _status(g.doStep, 0.0, 1.0)
        state = g.getFMUstate()
        status = _status(f.setFMUstate, state)
        g.freeFMUstate(state)
        _status(g.terminate)
        g.freeInstance()
        return status, illegal


def _poison(obj):
    """``obj`` with every float NaN."""
    if isinstance(obj, float):
        return NAN
    if isinstance(obj, dict):
        return {k: _poison(v) for k, v in obj.items()}
    return [_poison(v) for v in obj] if isinstance(obj, list) else obj


def _status(call, *args, **kw) -> int:
    from fmpy.fmi1 import FMICallException

    try:
        call(*args, **kw)
    except FMICallException as exc:
        return exc.status
    return 0


def _finite_outputs(f, md) -> bool:
    vrs = [v.valueReference for v in md.modelVariables if v.type == "Real" and v.causality == "output"]
    try:
        return all(math.isfinite(x) for x in f.getReal(vrs))
    except Exception:
        return False


def worker_main(spec_path: str) -> int:
    spec = json.loads(open(spec_path).read())
    w = Worker(spec["paths"])
    for case in spec["cases"]:
        print(json.dumps({"start": case["name"]}), flush=True)
        print(json.dumps(w.run(case)), flush=True)
    return 0


# -- the test ---------------------------------------------------------------------------------------
def classify(result) -> str:
    """``clean``, ``nan``, ``silent`` (an illegal call answered OK), ``wrong status`` (refused, but not with
    the :data:`REQUIRED` status) or ``unclean`` (no reason, no recovery)."""
    if result["nan"]:
        return "nan"
    if any(illegal and status <= 1 for status, illegal in zip(result["statuses"], result["illegal"], strict=True)):
        return "silent"
    if any(req is not None and status != req for status, req in zip(result["statuses"], result["required"],
                                                                     strict=True)):
        return "wrong status"
    legal_failed = any(not illegal and status > 1 for status, illegal in
                       zip(result["statuses"], result["illegal"], strict=True))
    if not result["logged"] or result.get("recovered") is False or legal_failed:
        return "unclean"
    return "clean"


def run_cases(cases, paths, tmp_path) -> tuple[Counter, list]:
    """Run ``cases`` in workers, resuming after a crash or hang; returns the counts and the bad cases."""
    counts, bad, todo = Counter(), [], list(cases)
    while todo:
        spec = tmp_path / "spec.json"
        spec.write_text(json.dumps({"paths": paths, "cases": todo}, allow_nan=True))
        try:
            # TMPDIR: the worker's extracted FMUs land in pytest's own temporary folder, not in /tmp for good
            run = subprocess.run([sys.executable, __file__, str(spec)], capture_output=True, text=True,
                                 env={**os.environ, "TMPDIR": str(tmp_path)},
                                 timeout=BATCH_TIMEOUT)
            stdout, failure = run.stdout, ("crash" if run.returncode else None)
        except subprocess.TimeoutExpired as exc:
            stdout, failure = (exc.stdout or b"").decode(), "hang"
        done, started = {}, None
        for line in stdout.splitlines():
            row = json.loads(line)
            if "start" in row:
                started = row["start"]
            else:
                done[row["name"]] = row
        for name, row in done.items():
            kind = classify(row)
            counts[kind] += 1
            if kind != "clean":
                bad.append((kind, name, row))
        rest = [c for c in todo if c["name"] not in done]
        if rest and failure is None:
            failure = "crash"
        if rest:
            counts[failure] += 1
            bad.append((failure, rest[0]["name"], started))
            rest = rest[1:]
        todo = rest
    return counts, bad


def test_hostile_calls_and_values(fmu_dir, tmp_path):
    from fmpy import read_model_description

    from pig_transit_fmu import build

    paths = {name: str(fmu_dir / f"{name}.fmu") for name in build.FMUS if (fmu_dir / f"{name}.fmu").is_file()}
    cases = [c for name, p in paths.items() for c in cases_for(name, read_model_description(p))]
    cases = [c for c in cases if all(f in paths for f in _fmus_of(c))]
    counts, bad = run_cases(cases, paths, tmp_path)
    print(f"\nhostile FMU cases: {len(cases)}; clean refusals {counts['clean']}, crashes {counts['crash']}, "
          f"hangs {counts['hang']}, NaN {counts['nan']}, silent acceptances {counts['silent']}, "
          f"wrong status (not Error, or not Discard for a step) {counts['wrong status']}, "
          f"unclean (no reason or not usable after) {counts['unclean']}")
    assert sum(counts.values()) == len(cases)
    assert counts["clean"] == len(cases), bad[:10]


def _fmus_of(case):
    return [case["fmu"]] + [call[1] for call in case["calls"] if call[0] == "foreignState"]


if __name__ == "__main__":
    sys.exit(worker_main(sys.argv[1]))
