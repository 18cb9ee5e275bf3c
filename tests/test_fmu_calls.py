"""Illegal FMI calls are refused with a logged reason; the instance stays usable (issue 9).

pythonfmu can answer an accessor only OK or Fatal (see ``fmu_support``); the FMU's loader
turns that Fatal into Error (the instance survives): a refused accessor, state or
lifecycle call is Error with an Error-level reason in the log, a refused step is
Discard. Every test goes on using the instance after the refusal.
"""

import math
from typing import ClassVar

import pytest
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave
from fmu_runner import Slave

DISCARD, ERROR = 2, 3
NAN, INF = float("nan"), float("inf")


@pytest.fixture
def pig(pig_fmu):
    s = Slave(pig_fmu)
    yield s
    s.close()


def refused(slave, call, *args):
    """Run ``call(*args)``; return (status, the last Error message) of its refusal."""
    slave.messages.clear()
    with pytest.raises(FMICallException) as exc:
        call(*args)
    errors = [m for st, m in slave.messages if st in (ERROR, DISCARD)]
    return exc.value.status, errors[0] if errors else ""


def vr(slave, name):
    return slave.vars[name].valueReference


@pytest.mark.parametrize(("call", "args", "reason"), [
    ("getReal", ([9999],), "fmi2GetReal refused: no variable has value reference 9999"),
    ("getReal", ([2**31 - 1],), "no variable has value reference 2147483647"),
    ("setReal", ([9999], [1.0]), "fmi2SetReal refused: no variable has value reference 9999"),
    ("getBoolean", ([0],), "fmi2GetBoolean refused: fluid_velocity (value reference 0) is a Real, not a Boolean"),
    ("getInteger", ([0],), "fmi2GetInteger refused: fluid_velocity (value reference 0) is a Real, not a Integer"),
    ("setBoolean", ([0], [True]), "fmi2SetBoolean refused"),
    ("getString", ([0],), "fmi2GetString refused: fluid_velocity (value reference 0) is a Real, not a String"),
])
def test_bad_references_and_types_refused_50_times(pig, call, args, reason):
    for _ in range(50):  # the third used to segfault the host
        status, message = refused(pig, getattr(pig.fmu, call), *args)
        assert status == ERROR and reason in message, message
    pig.step(1.0)
    assert pig.get("position") > 0 and pig.all_reals_finite()


def test_outputs_and_fixed_parameters_cannot_be_set(pig):
    status, message = refused(pig, pig.fmu.setReal, [vr(pig, "position")], [5.0])
    assert status == ERROR and "fmi2SetReal refused: position is an output" in message
    mass = pig.get("pig_mass")
    status, message = refused(pig, pig.fmu.setReal, [vr(pig, "pig_mass")], [9.0])
    assert status == ERROR
    assert "pig_mass is a fixed parameter: set it before fmi2ExitInitializationMode" in message
    assert pig.get("pig_mass") == mass  # still the value in use
    status, message = refused(pig, pig.fmu.setString, [vr(pig, "force_map")], ["crude_oil"])
    assert status == ERROR
    assert "fmi2SetString refused: force_map is a fixed parameter: set it before fmi2ExitInitializationMode" in message
    assert pig.fmu.getString([vr(pig, "force_map")]) == [b"water"]


def test_line_outputs_cannot_be_set(line_fmu):
    s = Slave(line_fmu)
    try:
        status, message = refused(s, s.fmu.setReal, [vr(s, "flow_rate")], [5.0])
        assert status == ERROR and "flow_rate is an output" in message
        s.step(1.0)
        assert s.get("flow_rate") != 5.0 and s.all_reals_finite()
    finally:
        s.close()


def test_calls_after_terminate_refused(pig_fmu):
    s = Slave(pig_fmu)
    s.step(1.0)
    position = s.get("position")
    s.fmu.terminate()
    assert s.get("position") == position  # FMI 2.0 allows getters after terminate
    assert refused(s, s.step, 1.0)[0] == DISCARD
    assert refused(s, s.fmu.setReal, [vr(s, "fluid_velocity")], [1.0])[0] == ERROR
    status, message = refused(s, s.fmu.terminate)
    assert status == ERROR and "fmi2Terminate refused: not allowed when the instance is terminated" in message
    s.fmu.freeInstance()


@pytest.mark.parametrize("fmu", ["PigTransit", "PipelineFlow"])
def test_state_restored_after_terminate_steps_again_bit_identically(fmu_dir, fmu):
    """FMI 2.0 allows ``fmi2SetFMUstate`` after ``fmi2Terminate``: a state taken while stepping restores into a
    terminated instance, which then takes inputs and steps again, bit for bit as an instance never terminated
    (the reference FMUs restore the phase with the state). A state taken after terminating, which counts as
    taken while stepping, restores there too, with its outputs. A state taken before initialisation is
    refused there, naming both phases.

    Before, the restore was refused ("fmi2SetFMUstate refused: not allowed when the instance is terminated").
    """
    path = fmu_dir / f"{fmu}.fmu"
    reference, s = Slave(path), Slave(path)
    try:
        state = _state_after(s, 2.0)
        _run_on(s, fmu)
        s.fmu.terminate()
        s.fmu.setFMUstate(state)
        s.time = 2.0
        _state_after(reference, 2.0)
        expected = _run_on(reference, fmu)
        assert expected[0] != expected[-1]  # the outputs move: the continuation is worked out, not held
        assert _run_on(s, fmu) == expected
        s.fmu.terminate()
        frozen, outputs = s.fmu.getFMUstate(), s.get(*_outputs(s))
        s.fmu.setFMUstate(state)  # elsewhere first, so that the next restore has something to undo
        s.time = 2.0
        s.step(1.0)
        assert s.get(*_outputs(s)) != outputs
        s.fmu.terminate()
        s.fmu.setFMUstate(frozen)  # a state taken after terminating: the terminated run's last outputs
        assert s.get(*_outputs(s)) == outputs
        s.fmu.terminate()
        other = FMU2Slave(guid=s.md.guid, unzipDirectory=s.fmu.unzipDirectory,
                          modelIdentifier=s.md.coSimulation.modelIdentifier, instanceName="unstarted")
        other.instantiate(loggingOn=True, callbacks=s._cb)  # stopped before initialisation
        unstarted = other.getFMUstate()
        status, message = refused(s, s.fmu.setFMUstate, unstarted)
        other.freeFMUstate(unstarted)
        other.freeInstance()
        assert status == ERROR
        assert "the state was taken when its instance was instantiated, this instance is terminated" in message
        assert not [m for st, m in reference.messages if st >= ERROR]
    finally:
        reference.close()
        s.fmu.freeInstance()  # terminated: fmi2FreeInstance is legal in every phase


def _outputs(slave) -> list[str]:
    return [v.name for v in slave.md.modelVariables if v.type == "Real" and v.causality == "output"]


@pytest.mark.parametrize(("t", "h", "reason"), [
    (NAN, 1.0, "currentCommunicationPoint = nan s: must be finite"),
    (INF, 1.0, "currentCommunicationPoint = inf s: must be finite"),
    (1.0, NAN, "communicationStepSize = nan s: must be finite and > 0"),
    (1.0, 0.0, "communicationStepSize = 0.0 s: must be finite and > 0"),
    (1.0, -1.0, "communicationStepSize = -1.0 s"),
    (1.0, INF, "communicationStepSize = inf s"),
    (0.0, 1.0, "currentCommunicationPoint = 0.0 s does not continue the last step, which ended at 1.0 s"),
    (5.0, 1.0, "currentCommunicationPoint = 5.0 s does not continue the last step, which ended at 1.0 s"),
    (-3.0, 1.0, "currentCommunicationPoint = -3.0 s does not continue"),
])
def test_communication_points_checked(pig, t, h, reason):
    pig.step(1.0)
    before = pig.get("position", "speed", "arrival_time")
    status, message = refused(pig, pig.fmu.doStep, t, h)
    assert status == DISCARD and reason in message, message
    assert pig.get("position", "speed", "arrival_time") == before
    pig.step(1.0)  # continues from 1.0 s
    assert pig.get("position") > before[0] and pig.all_reals_finite()


def test_first_step_must_start_at_the_start_time(pig_fmu):
    s = Slave(pig_fmu)
    try:
        status, message = refused(s, s.fmu.doStep, 7.0, 1.0)
        assert status == DISCARD and "which ended at 0.0 s" in message
    finally:
        s.close()


@pytest.mark.parametrize(("fmu", "name", "value", "reason"), [
    ("PigTransit", "fluid_density", 1e40, "fluid_density = 1e+40 kg/m3: must be finite and >= 0.0 and <= 3000.0"),
    ("PigTransit", "pig_mass", 1e300, "pig_mass = 1e+300 kg: must be finite and >= 1.0 and <= 100000.0"),
    ("PigTransit", "pipe_length", 1e300, "pipe_length = 1e+300 m"),
    ("PigTransit", "initial_speed", -1e300, "initial_speed = -1e+300 m/s: must be finite and >= -200.0"),
    ("PigTransit", "fluid_velocity", 1e300, "fluid_velocity = 1e+300 m/s: must be finite and >= -200.0"),
    ("PipelineFlow", "pig_pressure_drop", 1e150, "pig_pressure_drop = 1e+150 Pa: must be finite"),
    ("PipelineFlow", "fluid_density", 1e40, "fluid_density = 1e+40 kg/m3"),
])
def test_out_of_bound_parameters_refused_at_initialisation(fmu_dir, fmu, name, value, reason):
    s = Slave(fmu_dir / f"{fmu}.fmu", **{name: value})
    try:
        assert s.init_status == ERROR
        assert any(st == ERROR and reason in m for st, m in s.messages), s.messages
        assert refused(s, s.step, 1.0)[0] == DISCARD
        assert s.all_reals_finite()
    finally:
        s.close()


@pytest.mark.parametrize(("fmu", "name", "value", "reason"), [
    ("PigTransit", "fluid_velocity", 1e300, "fluid_velocity = 1e+300 m/s: must be finite and >= -200.0 and <= 200.0"),
    ("PigTransit", "fluid_velocity", -1e300, "fluid_velocity = -1e+300 m/s"),
    ("PipelineFlow", "pig_pressure_drop", 1e150, "pig_pressure_drop = 1e+150 Pa: must be finite and "
                                                 ">= -100000000.0 and <= 100000000.0"),
    ("PipelineFlow", "pig_pressure_drop", 1e200, "pig_pressure_drop = 1e+200 Pa"),
    ("PipelineFlow", "pig_position", -1e300, "pig_position = -1e+300 m"),
])
def test_out_of_bound_inputs_discard_the_step(fmu_dir, fmu, name, value, reason):
    s = Slave(fmu_dir / f"{fmu}.fmu")
    try:
        s.step(1.0)
        status, message = refused(s, lambda: s.step(1.0, **{name: value}))
        assert status == DISCARD and reason in message, message
        assert s.all_reals_finite()
    finally:
        s.close()


def _state_after(slave, seconds):
    for _ in range(round(seconds)):
        slave.step(1.0)
    return slave.fmu.getFMUstate()


def test_state_from_other_parameters_refused(pig_fmu):
    a, b = Slave(pig_fmu), Slave(pig_fmu, pig_mass=3000.0)
    try:
        state = _state_after(a, 3.0)
        b.step(1.0)
        before = b.get("position", "speed")
        status, message = refused(b, b.fmu.setFMUstate, state)
        assert status == ERROR
        assert "fmi2SetFMUstate refused: the state has pig_mass = 1500.0, this instance 3000.0" in message
        assert b.get("position", "speed") == before
        b.step(1.0)
    finally:
        a.close()
        b.close()


def test_state_of_an_initialised_instance_refused_where_initialisation_was_refused(line_fmu, tmp_path):
    """The same parameters, but the profile file they name was rewritten unusable in between: the second
    instance's initialisation is refused, and so is the first one's state there (it would have answered OK
    and left every step discarded)."""
    from importlib import resources

    profile = tmp_path / "line.csv"
    profile.write_bytes((resources.files("pig_model") / "data" / "profiles" / "study_line.csv").read_bytes())
    good = Slave(line_fmu, profile=str(profile))
    profile.write_text("distance [m],elevation [m]\n0,0\n")
    refused_init = Slave(line_fmu, profile=str(profile))
    try:
        assert good.init_status is None and refused_init.init_status == ERROR
        status, message = refused(refused_init, refused_init.fmu.setFMUstate, _state_after(good, 2.0))
        assert status == ERROR
        assert "the state is of an initialised instance, this instance's initialisation was refused (" in message
    finally:
        good.close()
        refused_init.close()


def test_state_of_the_other_fmu_refused(pig_fmu, line_fmu):
    pig, line = Slave(pig_fmu), Slave(line_fmu)
    try:
        status, message = refused(pig, pig.fmu.setFMUstate, _state_after(line, 2.0))
        assert status == ERROR and "the state is a PipelineFlow state, this is PigTransit" in message
        pig.step(1.0)
    finally:
        pig.close()
        line.close()


def test_uninitialised_state_refused_into_a_running_instance(pig_fmu):
    fresh = Slave.__new__(Slave)  # an instance stopped before initialisation
    s = Slave(pig_fmu)
    try:
        s.step(1.0)
        fresh.__dict__.update(s.__dict__)
        from fmpy.fmi2 import FMU2Slave
        other = FMU2Slave(guid=s.md.guid, unzipDirectory=s.fmu.unzipDirectory,
                          modelIdentifier=s.md.coSimulation.modelIdentifier, instanceName="fresh")
        other.instantiate(loggingOn=True, callbacks=s._cb)
        state = other.getFMUstate()
        status, message = refused(s, s.fmu.setFMUstate, state)
        assert status == ERROR
        assert "the state was taken when its instance was instantiated, this instance is stepping" in message
        s.step(1.0)
        other.freeInstance()
    finally:
        s.close()


def test_state_with_nan_refused(pig_fmu):
    s = Slave(pig_fmu)
    try:
        state = _state_after(s, 2.0)
        data = bytes(s.fmu.serializeFMUstate(state)).replace(b'"position": ', b'"position": NaN, "x": ')
        status, message = refused(s, s.fmu.setFMUstate, s.fmu.deSerializeFMUstate(data))
        assert status == ERROR and "the state holds NaN or infinite values" in message
        garbage = s.fmu.deSerializeFMUstate(b"\x00\xff not json")
        status, message = refused(s, s.fmu.setFMUstate, garbage)
        assert status == ERROR and "the serialised state could not be read" in message
        s.step(1.0)
        assert math.isfinite(s.get("position"))
    finally:
        s.close()


def test_own_state_restores_and_the_next_step_may_start_there(pig_fmu):
    s = Slave(pig_fmu)
    try:
        state = _state_after(s, 2.0)
        saved = s.get("position", "speed")
        s.run(5.0, 1.0)
        s.fmu.setFMUstate(state)
        assert s.get("position", "speed") == saved
        s.time = 2.0
        s.step(1.0)
        assert s.get("position") > saved[0]
    finally:
        s.close()


EARLY_RUN = {  # per FMU: the inputs of step k of the run continuing from a restored state (a transient, not a rest)
    "PigTransit": lambda k: {"fluid_velocity": 2.8 + 0.05 * k},
    "PipelineFlow": lambda k: {"pig_position": 3.0 * k, "pig_pressure_drop": 8e5},
    "SpeedController": lambda k: {"speed": 1.5 + 0.1 * k},
    "CompressibleLine": lambda k: {"pig_position": 100.0 + 3.0 * k, "pig_speed": 3.0, "pig_pressure_drop": 5e4},
}


def _early_run(slave, fmu):
    """From t = 0, eight 1 s steps with the inputs of ``EARLY_RUN``; every Real output after each, as hex."""
    slave.time = 0.0
    return _run_on(slave, fmu)


def _run_on(slave, fmu):
    """From the slave's time, eight 1 s steps with the inputs of ``EARLY_RUN``; the Real outputs, as hex."""
    vrs = [v.valueReference for v in slave.md.modelVariables if v.type == "Real" and v.causality == "output"]
    trace = []
    for k in range(8):
        slave.step(1.0, **EARLY_RUN[fmu](k))
        trace.append([x.hex() for x in slave.fmu.getReal(vrs)])  # bit for bit (NaN arrival_time included)
    return trace


@pytest.mark.parametrize("fmu", list(EARLY_RUN))
def test_state_taken_before_the_first_step_restores_and_continues_bit_identically(fmu_dir, fmu):
    """A state taken right after initialisation, set at once, set through its bytes and set again after
    eight steps, each time gives the run of an instance never restored, bit for bit.

    Before, PipelineFlow held ``_rate = inf`` and ``_jac = nan`` until its first step, so its own early
    state was refused ("the state holds NaN or infinite values", fmi2Error) and so were its bytes.
    """
    path = fmu_dir / f"{fmu}.fmu"
    reference, s = Slave(path), Slave(path)
    try:
        early = s.fmu.getFMUstate()
        data = s.fmu.serializeFMUstate(early)
        s.fmu.setFMUstate(early)
        s.fmu.setFMUstate(s.fmu.deSerializeFMUstate(data))
        expected = _early_run(reference, fmu)
        assert expected[0] != expected[-1]  # the outputs move: the continuation is worked out, not held
        assert _early_run(s, fmu) == expected
        s.fmu.setFMUstate(early)
        assert _early_run(s, fmu) == expected
        s.fmu.setFMUstate(s.fmu.deSerializeFMUstate(data))
        assert _early_run(s, fmu) == expected
        assert not [m for st, m in s.messages if st >= ERROR]
    finally:
        reference.close()
        s.close()


RELATIONAL = {  # at its min alone, refused because another parameter bounds it (FMI bounds are per variable)
    ("PigTransit", "static_friction_coefficient"): "must be at least friction_coefficient",
    ("SpeedController", "d_max"): "must exceed d_min", ("SpeedController", "d_initial"): "must lie in [d_min, d_max]",
    ("PipelineFlow", "fluid_density"): "the pump's head (rho g H) must overcome the receiver pressure",
    ("PipelineFlow", "pump_head"): "the pump's head must overcome the receiver pressure",
    ("CompressibleLine", "pig_pressure_drop"): "the steady initial line would empty",
    ("CompressibleLine", "inlet_set_mass_flow"): "the steady initial line would empty",
    ("CompressibleLine", "outlet_set_pressure"): "the steady initial line would empty",
}


@pytest.mark.parametrize("fmu", ["PigTransit", "PipelineFlow", "SpeedController", "CompressibleLine"])
def test_every_min_in_the_model_description_is_accepted(fmu_dir, fmu):
    """FMI's min is inclusive: each Real parameter or input at its min (the rest at their starts) initialises,
    unless another parameter bounds it (``RELATIONAL``); accepted or refused, no output is NaN or infinite.

    Before, pig_mass, pipe_length, friction_coefficient, bypass_diameter, fluid_density, fluid_viscosity,
    pump_head, d_min and gas_temperature had min 0 while 0 was refused, and CompressibleLine started
    from a steady state with negative pressures (NaN and -inf outputs) at three of its mins.
    """
    path = fmu_dir / f"{fmu}.fmu"
    md = Slave(path)
    md.close()
    refusals, not_finite = {}, []
    for v in md.md.modelVariables:
        if v.type == "Real" and v.causality in ("parameter", "input") and v.min is not None:
            s = Slave(path, **{v.name: float(v.min)})
            if s.init_status is not None and (fmu, v.name) not in RELATIONAL:
                refusals[v.name] = [m for st, m in s.messages if st == ERROR][:1]
            if not s.all_reals_finite():
                not_finite.append(v.name)
            s.close()
    assert refusals == {} and not_finite == []


def test_null_arrays_and_states_refused_by_the_loader_with_the_argument_named(pig):
    """The loader refuses what pythonfmu would dereference; n = 0 with NULL arrays and a NULL state to free are OK."""
    from ctypes import byref, c_double, c_void_p

    f = pig.fmu
    status, message = refused(pig, f.fmi2GetReal, f.component, None, 1, (c_double * 1)())
    assert status == ERROR and message == "fmi2GetReal refused: vr[] or value[] is NULL with nvr > 0"
    status, message = refused(pig, f.fmi2GetFMUstate, f.component, None)
    assert status == ERROR and message == "fmi2GetFMUstate refused: the FMUstate pointer is NULL"
    status, message = refused(pig, f.fmi2GetRealStatus, f.component, 2, None)
    assert status == ERROR and message == "fmi2GetRealStatus refused: the value pointer is NULL"
    assert f.fmi2SetReal(f.component, None, 0, None) == 0
    state = f.getFMUstate()
    assert f.fmi2FreeFMUstate(f.component, byref(state)) == 0 and state.value is None
    assert f.fmi2FreeFMUstate(f.component, byref(c_void_p())) == 0
    pig.step(1.0)
    assert pig.get("position") > 0 and pig.all_reals_finite()


def test_a_settable_property_is_refused_at_instantiation():
    """Issue 11: fmi2SetReal writes inputs into the instance's ``__dict__``, which a property would bypass;
    a slave whose settable variable is one fails to instantiate instead."""
    from pythonfmu import Fmi2Slave

    from pig_transit_fmu import fmu_support

    class Knob(Fmi2Slave):
        BOUNDS: ClassVar[dict] = {}
        gain = property(lambda self: 1.0, lambda self, value: None)

        def __init__(self, **kwargs):
            super().__init__(**kwargs)
            fmu_support.real(self, "gain", fmu_support.IN, fmu_support.CONT, "gain [1]")
            fmu_support.ready(self, **kwargs)

        do_step = fmu_support.do_step

    with pytest.raises(TypeError, match=r"Knob\.gain is a settable variable and a data descriptor"):
        Knob(instance_name="knob")
