"""Bad input never crashes the host nor yields NaN: it is logged and the step discarded."""

import math
import subprocess
import sys

import pytest
from fmpy import simulate_fmu
from fmpy.fmi1 import FMICallException
from fmu_runner import Slave

DISCARD, ERROR, WARNING = 2, 3, 1
NAN, INF = float("nan"), float("inf")


@pytest.mark.parametrize(("name", "value", "match"), [
    ("fluid_velocity", NAN, "fluid_velocity = nan m/s"),
    ("fluid_velocity", INF, "fluid_velocity = inf m/s"),
    ("fluid_velocity", -INF, "fluid_velocity = -inf m/s"),
    ("bypass_diameter", NAN, "bypass_diameter = nan m"),
    ("bypass_diameter", 0.0, "bypass_diameter = 0.0 m: must be finite and >= 0.001"),
    ("bypass_diameter", -0.1, "bypass_diameter = -0.1 m"),
    ("bypass_diameter", 0.9868, "bypass_diameter = 0.9868 m: must be below the pipe diameter 0.9868 m"),
    ("bypass_diameter", 2.0, "bypass_diameter = 2.0 m: must be below the pipe diameter"),
    ("inclination", NAN, "inclination = nan rad"),
    ("inclination", 2.0, "inclination = 2.0 rad: must be finite and >= -1.57"),
])
def test_bad_input_discards_step_and_keeps_state(pig_fmu, name, value, match):
    s = Slave(pig_fmu)
    try:
        s.run(3.0, 1.0)
        before = s.get("position", "speed")
        with pytest.raises(FMICallException) as exc:
            s.step(1.0, **{name: value})
        assert exc.value.status == DISCARD
        assert any(st == DISCARD and match in msg for st, msg in s.messages), s.messages
        assert s.get("position", "speed") == before
        assert s.all_reals_finite()
        s.step(1.0, fluid_velocity=2.8, bypass_diameter=0.3, inclination=0.0)  # recovers
        assert s.get("position") > before[0]
    finally:
        s.close()


PIG_INPUTS = {"fluid_velocity": 2.8, "bypass_diameter": 0.3, "inclination": 0.0}
"""The PIG's inputs a coupled host sets in one fmi2SetReal every step, with good values."""


def set_list(slave, values: dict) -> None:
    """One fmi2SetReal of ``values`` (name -> value), as a master sets its coupled inputs."""
    slave.fmu.setReal([slave.vars[n].valueReference for n in values], [float(v) for v in values.values()])


def discarded(slave, match, kept=("position", "speed")) -> None:
    """Assert that a step from the slave's time is discarded with ``match`` in the reason, ``kept`` unchanged."""
    before = slave.get(*kept)
    slave.messages.clear()
    with pytest.raises(FMICallException) as exc:
        slave.fmu.doStep(slave.time, 1.0)
    assert exc.value.status == DISCARD
    assert any(st == DISCARD and match in msg for st, msg in slave.messages), slave.messages
    assert slave.get(*kept) == before and slave.all_reals_finite()


@pytest.mark.parametrize(("name", "value", "match"), [
    ("fluid_velocity", NAN, "fluid_velocity = nan m/s"),
    ("fluid_velocity", 200.5, "fluid_velocity = 200.5 m/s: must be finite and >= -200.0 and <= 200.0"),
    ("fluid_velocity", -INF, "fluid_velocity = -inf m/s"),
    ("bypass_diameter", NAN, "bypass_diameter = nan m"),
    ("bypass_diameter", 5e-4, "bypass_diameter = 0.0005 m: must be finite and >= 0.001"),
    ("inclination", NAN, "inclination = nan rad"),
    ("inclination", -1.6, "inclination = -1.6 rad: must be finite and >= -1.57"),
])
def test_bad_input_in_a_list_set_before_with_good_values(pig_fmu, name, value, match):
    """Issue 11: the FMU keeps a list of inputs it was set before and checks its values as they are set;
    a bad value in it discards every step while it is held, also after another input alone is set
    again, until the list is set good."""
    s = Slave(pig_fmu)
    try:
        for _ in range(3):
            set_list(s, PIG_INPUTS)
            s.step(1.0)
        set_list(s, PIG_INPUTS | {name: value})
        discarded(s, match)
        discarded(s, match)
        other = next(n for n in PIG_INPUTS if n != name)
        s.set(**{other: PIG_INPUTS[other]})
        discarded(s, match)
        set_list(s, PIG_INPUTS)
        position = s.get("position")
        s.step(1.0)
        assert s.get("position") > position
    finally:
        s.close()


@pytest.mark.parametrize(("name", "value", "match"), [
    ("pig_position", NAN, "pig_position = nan m"),
    ("pig_position", -1.0, "pig_position = -1.0 m: must be finite and >= 0.0"),
    ("pig_pressure_drop", 2e8, "pig_pressure_drop = 200000000.0 Pa: must be finite and >= -100000000.0"),
])
def test_bad_line_input_in_a_list_set_before_with_good_values(line_fmu, name, value, match):
    """As :func:`test_bad_input_in_a_list_set_before_with_good_values`, for PipelineFlow."""
    s = Slave(line_fmu)
    good = {"pig_position": 100.0, "pig_pressure_drop": 1.0e4}
    try:
        set_list(s, good)
        s.step(1.0)
        set_list(s, good | {name: value})
        discarded(s, match, ("flow_rate", "inlet_pressure"))
        set_list(s, good)
        s.step(1.0)
        assert s.all_reals_finite()
    finally:
        s.close()


def test_restored_input_out_of_bounds_discards_the_step(pig_fmu):
    """Issue 11: a state holding a finite input outside BOUNDS (taken after its step was discarded) is
    restored into an instance that stepped with good inputs: its next step is discarded."""
    a, b = Slave(pig_fmu), Slave(pig_fmu)
    try:
        for s in (a, b):
            set_list(s, PIG_INPUTS)
            s.step(1.0)
        set_list(a, PIG_INPUTS | {"fluid_velocity": 201.0})
        discarded(a, "fluid_velocity = 201.0 m/s")
        b.fmu.setFMUstate(a.fmu.getFMUstate())
        discarded(b, "fluid_velocity = 201.0 m/s")
        set_list(b, PIG_INPUTS)
        b.step(1.0)
        assert b.all_reals_finite()
    finally:
        a.close()
        b.close()


@pytest.mark.parametrize(("start", "match"), [
    ({"force_map": "honey"}, "force_map 'honey': not a bundled map (water, crude_oil) and no such file"),
    ({"force_map": "/no/such/map.csv"}, "force_map '/no/such/map.csv': not a bundled map"),
    ({"pig_mass": 0.0}, "pig_mass = 0.0 kg: must be finite and >= 1.0 and <= 100000.0"),  # the model
    # description's min (inclusive in FMI), not only the dynamics' > 0
    ({"pig_mass": -5.0}, "pig_mass = -5.0 kg"),
    ({"pig_mass": NAN}, "pig_mass = nan kg"),
    ({"friction_coefficient": 0.0}, "friction_coefficient = 0.0"),
    ({"static_friction_coefficient": 0.3}, "static_friction_coefficient = 0.3"),
    ({"fluid_density": -1.0}, "fluid_density = -1.0 kg/m3"),
    ({"pipe_length": 0.0}, "pipe_length = 0.0 m"),
    ({"bypass_diameter": 0.0}, "bypass_diameter = 0.0 m"),
])
def test_bad_parameter_refused_at_initialisation(pig_fmu, start, match):
    s = Slave(pig_fmu, **start)
    try:
        assert s.init_status == ERROR  # pythonfmu's Fatal, made Error by the loader (the instance survives)
        assert any(st == ERROR and match in msg for st, msg in s.messages), s.messages
        with pytest.raises(FMICallException) as exc:
            s.step(1.0)
        assert exc.value.status == DISCARD
        assert s.all_reals_finite()
    finally:
        s.close()


def test_unreadable_and_invalid_map_files(pig_fmu, tmp_path):
    binary = tmp_path / "binary.csv"
    binary.write_bytes(b"\xff\xfe\x00\x01")
    invalid = tmp_path / "invalid.csv"
    invalid.write_text("# medium: x\n# reference_density [kg/m3]: 1000\n# pipe_diameter [m]: 1\n"
                       "bypass_diameter [m],slip_velocity [m/s],driving_force [kN],seal_pressure_force [N]\n")
    for path, match in ((binary, "cannot be read"), (invalid, "has unit 'kN'"), (tmp_path, "a directory, not a file"),
                        (tmp_path / "none.csv", "no such file")):
        s = Slave(pig_fmu, force_map=str(path))
        try:
            assert any(st == ERROR and match in msg for st, msg in s.messages), s.messages
            with pytest.raises(FMICallException):
                s.step(1.0)
        finally:
            s.close()


def test_leaving_the_map_is_logged_and_flagged(pig_fmu):
    s = Slave(pig_fmu)
    try:
        s.step(1.0, fluid_velocity=8.0)  # w = U - v up to 8 m/s, map ends at 5 m/s
        assert s.get("out_of_map") is True
        warnings = [msg for st, msg in s.messages if st == WARNING]
        assert warnings and "left the force map" in warnings[0] and "fluid_velocity = 8.0" in warnings[0]
        assert s.all_reals_finite()
        s.run(30.0, 1.0, fluid_velocity=2.8)
        assert s.get("out_of_map") is False
    finally:
        s.close()


def test_simulate_fmu_host_sees_the_refusal(pig_fmu):
    calls, messages = [], []
    with pytest.raises(FMICallException) as exc:
        simulate_fmu(str(pig_fmu), stop_time=2.0, output_interval=1.0, start_values={"pig_mass": -1.0},
                     debug_logging=True, fmi_call_logger=calls.append,
                     logger=lambda c, inst, status, cat, msg: messages.append((status, msg.decode())))
    assert exc.value.status == ERROR and "fmi2ExitInitializationMode" in str(exc.value)
    assert not [c for c in calls if c.startswith("fmi2DoStep")]
    assert any(st == ERROR and "pig_mass = -1.0 kg" in m for st, m in messages), messages
    result = simulate_fmu(str(pig_fmu), stop_time=2.0, output_interval=1.0)
    assert all(math.isfinite(v) for v in result["speed"]) and result["position"][-1] > 0


@pytest.mark.parametrize(("fmu", "start", "reason"), [
    ("PigTransit", ("pig_mass", "-1"), "pig_mass = -1.0 kg: must be finite and >= 1.0"),
    ("PigTransit", ("force_map", "watr"), "force_map 'watr': not a bundled map"),
    ("PipelineFlow", ("profile", "alps"), "profile 'alps': not a bundled profile"),
])
def test_fmpy_command_line_fails_with_the_reason(fmu_dir, fmu, start, reason):
    """Issue 10: a refused parameter fails plain ``fmpy simulate`` (no --debug-logging) with the reason."""
    cmd = [sys.executable, "-m", "fmpy", "simulate", str(fmu_dir / f"{fmu}.fmu"),
           "--start-values", *start, "--stop-time", "2"]
    run = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert run.returncode != 0
    assert f"[ERROR] {fmu}: fmi2ExitInitializationMode refused: {reason}" in run.stderr, run.stderr


def test_fmpy_command_line_shows_the_map_warning(pig_fmu):
    """Issue 12: leaving the map is visible under plain ``fmpy simulate`` (logging off: on stderr)."""
    cmd = [sys.executable, "-m", "fmpy", "simulate", str(pig_fmu),
           "--start-values", "fluid_velocity", "8", "--stop-time", "2"]
    run = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    assert "[WARNING] PigTransit: inputs left the force map" in run.stderr, run.stderr
    assert "fluid_velocity = 8.0 m/s" in run.stderr


def test_messages_not_repeated_on_stderr_when_the_host_logs(pig_fmu, capfd):
    s = Slave(pig_fmu, fluid_velocity=8.0)
    try:
        s.step(1.0)
        assert any(st == WARNING and "left the force map" in m for st, m in s.messages)
        assert "left the force map" not in capfd.readouterr().err
    finally:
        s.close()
