"""Scenario files: the TOML schema, its validation, and the bundled scenarios.

A scenario is a TOML file with three tables (units SI, as in the comments)::

    [scenario]                      # optional
    description = "..."

    [pipeline]
    model = "rigid"                 # "rigid" (PipelineFlow, default) or "compressible" (CompressibleLine)
    profile = "crude_trunkline"     # bundled profile or CSV path (relative to this file)
    fluid = "crude_oil"             # water | crude_oil: density and viscosity; compressible also
                                    # natural_gas | methane | nitrogen (isothermal ideal gas)
    density = 850.0                 # optional override [kg/m3]
    viscosity = 0.02                # optional override [Pa s]
    roughness = 4.5e-5              # wall roughness [m], default 4.5e-5
    receiver_pressure = 1.0e6       # [Pa], default 1e6 (compressible: the outlet's or the reservoir's)

    [pipeline.compressible]         # only with model = "compressible"
    cells = 200                     # finite-volume cells [1], default 200
    wave_speed = 1200.0             # liquid wave speed [m/s]; or Korteweg's from the next three
    # bulk_modulus = 2.2e9          # liquid bulk modulus [Pa]
    # youngs_modulus = 2.1e11       # wall Young's modulus [Pa]
    # wall_thickness = 0.01         # wall thickness [m]
    gas_temperature = 288.15        # gas temperature [K], isothermal; default 288.15
    initial_state = "steady"        # "steady" (the boundaries' flow) or "rest" at initial_pressure [Pa]
    # initial_pressure = 5.0e6
    # valve_area = 0.05             # Cd A [m2] of an outlet valve to the reservoir at receiver_pressure
    # valve_opening = [[0.0, 1.0], [600.0, 0.0]]   # [[time [s], opening [1] in 0..1], ...]

    [pipeline.pump]                 # either a pump ...
    head = 1000.0                   # H0 [m] in H = H0 - k Q|Q|
    coefficient = 74.0              # k [s2/m5]
    suction_pressure = 3.0e5        # [Pa], default 0

    [pipeline.flow_schedule]        # ... or a prescribed inlet flow
    quantity = "velocity"           # "velocity" [m/s] in the inlet bore, or "flow_rate" [m3/s];
                                    # compressible also "mass_flow" [kg/s] or "pressure" [Pa]
    points = [[0.0, 2.8]]           # [[time [s], value], ...], linear between, held after
    # file = "data/schedule.csv"    # instead of points: CSV 'time [s],flow_rate [m3/s]' (compressible:
                                    # 'time [s],inlet_flow [m3/s]', the CompressibleLine's column)

    [pig]
    map = "crude_oil"               # force map name or CSV path; default: the pipeline fluid
    mass = 1500.0                   # [kg]
    friction_coefficient = 0.5      # kinetic [1]
    static_friction_coefficient = 0.6
    seal_contact_force = 4.8e4      # [N]
    # contact_friction = [[0.95, 1.2e5, 1.5e5], [0.9868, 2.4e4, 2.88e4]]  # compressible line only: per
                                    # [bore [m], kinetic [N], static [N]] seal contact friction, linear in
                                    # the bore the PIG is in (pig_model.contact); replaces mu_k N2, mu_s N2
    initial_position = 0.0          # [m]
    initial_speed = 0.0             # launch speed [m/s], default 0 (from rest), or "steady": the local
                                    # equilibrium speed at the launch flow, inclination and bypass (with a
                                    # controller at its d_initial: the law's opening there starts a transient)
    bypass_diameter = 0.3           # a fixed bypass [m], or
    # target_speed = 2.0            # size the bypass for this steady speed at the initial flow [m/s], or
    # [pig.controller]              # an active bypass valve held at a speed set-point by a PI controller
    # set_point = 2.0               # [m/s]
    # kp = 0.02                     # [m per m/s]
    # ki = 0.1                      # [m per m]  (d changes by ki * error per second)
    # d_min = 0.05                  # valve limits [m]
    # d_max = 0.5
    # d_initial = 0.3               # the law's bias [m] (its opening at no error, no integral), default 0.3
                                    # (pig_model.parameters), clamped into the limits

    [run]
    stop_time = 60000.0             # [s]
    step = 1.0                      # communication step [s], default 1
    # held_step = 0.05              # step [s] while the PIG is held by static friction or in a transient
                                    # (|acceleration| or speed change per step above 1 m/s2), and 5 s
                                    # after (default: step); a gas line needs it (README, CompressibleLine)
    speed_window = [0.5, 4.0]       # the tool's speed window [m/s], default [0.3, 5.0]

Unknown keys, wrong types and out-of-range values raise
:class:`ScenarioError` naming the file, the key, the value and what is
allowed (for an unknown key: every key the table allows). A value is in range
within the loader's own rule and the bounds of every FMU variable it sets
(:mod:`pig_model.limits`, the FMUs' ``BOUNDS``), so no FMU refuses a loaded
scenario's value by its bounds; the rows of a ``flow_schedule.file`` are read
by the line FMU's own reader within its bounds, each refusal naming the file,
line, column and value. ``pig.initial_position`` lies below the profile's
length, which is a PIG's ``pipe_length``. A bypass (``pig.bypass_diameter``,
and the valve's ``d_max``, which bounds every opening) lies below the force
map's bore (0.9868 m for the bundled maps; the map is read), which PigTransit
compares it with at its start and, on a rigid line, throughout, and below the
narrowest bore of the profile, which the PIG must pass (the refusal names the
row). A compressible line gives the PIG the profile's bore where it is
(``inner_diameter_at_pig``, linear between rows), and the PIG may reach any of
them (reverse flow pushes it back to the launcher): there every row's bore
lies within ``limits.BORE_LIMIT`` and the bores the force map scales to
(within ``forcemap.BORE_RANGE`` of its bore, above its largest bypass
diameter: ``ForceMap.check_bore``). A rigid line gives the PIG the flow over
the area of the bore where it is, so there a flow schedule stays within
PigTransit's ``fluid_velocity`` bound in the narrowest bore. The
bypass a ``target_speed`` sizes is known only at the run's start and is not checked. A scenario file is at
most :data:`MAX_SCENARIO_BYTES` and its dotted keys have at most
:data:`MAX_KEY_DEPTH` parts, checked before parsing (Python's TOML parser
takes time quadratic in a dotted key's depth); arrays and inline tables
nested beyond the parser's recursion limit are refused with the file named.
"""

from __future__ import annotations

import contextvars
import itertools
import math
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from pig_model import limits, parameters
from pig_model.checks import check_number
from pig_model.tables import not_a_file, row_name

__all__ = ["ScenarioError", "Scenario", "PipelineConfig", "PigConfig", "ControllerConfig", "RunConfig",
           "load_scenario", "BUNDLED_SCENARIOS", "SCENARIO_DESCRIPTIONS", "scenario_path", "DEFAULT_SCENARIO",
           "MAX_SCENARIO_BYTES", "MAX_KEY_DEPTH", "TABLE_KEYS", "EXCLUSIVE_KEYS", "read_scenario_data", "read_toml",
           "scenario_from_data", "CompressibleConfig", "PIPELINE_MODELS", "COMPRESSIBLE_QUANTITIES", "RUN_TIME_BOUNDS",
           "check_run_times"]

HERE = Path(__file__).resolve().parent
SCENARIO_DESCRIPTIONS = {
    "crude_trunkline": "100 km crude trunk line (climb, ridge, valley), pump curve, bypass sized for 2 m/s",
    "paper_water": "the study's straight 1 km line, water at 2.8 m/s, d = 0.3 m: launch, settle at steady speed",
    "paper_crude": "the same line in crude oil: launch, settle at the steady speed",
    "speed_control": "3.5 m/s crude line; an active bypass valve (PI, anti-windup) holds the PIG at 2 m/s",
    "hilly_stall": "15 % climb and a flow dip: the PIG stalls on the hill and restarts",
    "liquid_surge": "hilly_stall on the compressible line (crude, a = 1000 m/s): the restart sends a surge "
                    "along the line",
    "gas_surge": "20 km natural-gas line at 20 bar: the PIG sticks at a heavy-wall spool at 4 km, breaks out "
                 "when the pressure behind it has built, and surges above its speed window",
    "gas_surge_severe": "gas_surge with a smaller bypass and a tighter spool on 5 km: the PIG is held until 2.5 MPa "
                        "have built behind it, then surges past 30 m/s (the gas at it too)",
}
"""What each bundled scenario shows (``pig-transit run --list``)."""
BUNDLED_SCENARIOS = tuple(SCENARIO_DESCRIPTIONS)
DEFAULT_SCENARIO = "crude_trunkline"
MAX_SCENARIO_BYTES = 256 * 1024
"""Largest scenario file [bytes]: 100 times the bundled ones, room for some 15,000 inline schedule points."""
MAX_KEY_DEPTH = 16
"""Most parts of one dotted key (``a.b.c`` has 3); the schema needs 3."""

TABLE_KEYS = {
    "": ("scenario", "pipeline", "pig", "run"),
    "scenario": ("description",),
    "pipeline": ("model", "profile", "fluid", "density", "viscosity", "roughness", "receiver_pressure", "pump",
                 "flow_schedule", "compressible"),
    "pipeline.compressible": ("cells", "wave_speed", "bulk_modulus", "youngs_modulus", "wall_thickness",
                              "gas_temperature", "initial_state", "initial_pressure", "valve_area",
                              "valve_opening"),
    "pipeline.pump": ("head", "coefficient", "suction_pressure"),
    "pipeline.flow_schedule": ("quantity", "points", "file"),
    "pig": ("map", "mass", "friction_coefficient", "static_friction_coefficient", "seal_contact_force",
            "initial_position", "initial_speed", "bypass_diameter", "target_speed", "controller",
            "contact_friction"),
    "pig.controller": ("set_point", "kp", "ki", "d_min", "d_max", "d_initial"),
    "run": ("stop_time", "step", "speed_window", "held_step"),
}
"""Every key each table allows (``""``: the top level)."""
EXCLUSIVE_KEYS = {"pig": ("bypass_diameter", "target_speed", "controller"), "pipeline": ("pump", "flow_schedule")}
"""Keys of a table of which a scenario gives exactly one (a key or a sub-table)."""
PIPELINE_MODELS = ("rigid", "compressible")
"""``pipeline.model``: the PipelineFlow FMU (incompressible rigid column) or the CompressibleLine FMU."""
COMPRESSIBLE_QUANTITIES = ("mass_flow", "pressure")
"""Schedule quantities only the compressible line takes (its inlet modes ``mass_flow`` and ``pressure``)."""
RUN_TIME_BOUNDS = {"low": 0.0, "low_open": True}
"""The bounds (:func:`~pig_model.checks.check_number`'s) of ``run.stop_time``, ``run.step`` and ``run.held_step``
[s]: > 0, the step also at most the stop time and the held step at most the step; the master checks a step or
stop time given for a run, and an SSP archive's own, by the same (:func:`check_run_times`)."""


def check_run_times(step, stop_time, names: tuple[str, str],
                    written: tuple[str, str] = ("", "")) -> tuple[float, float]:
    """``(step [s], stop time [s])`` of a run, checked: each within :data:`RUN_TIME_BOUNDS`, the step at most the
    stop time; the stop time first.

    Raises
    ------
    ScenarioError
        Naming each by ``names`` (step, stop time), the bound of the step saying where the stop time came from,
        and showing each as ``written`` (the text it was read from; ``""``: its ``repr``).
    """
    step_name, stop_name = names
    stop = check_number(stop_name, stop_time, "s", **RUN_TIME_BOUNDS, error=ScenarioError, written=written[1])
    return check_number(step_name, step, "s", **RUN_TIME_BOUNDS, high=stop, error=ScenarioError,
                        high_text=f"the stop time {stop!r} s ({stop_name})", written=written[0]), stop


class ScenarioError(ValueError):
    """A scenario file is malformed."""


@dataclass(frozen=True)
class ControllerConfig:
    """PI bypass controller: set-point [m/s], gains, valve limits and the law's bias ``d_initial`` [m] (its opening
    at no speed error and no integral; the launch opening is the law's at the launch speed).

    ``d_initial`` defaults to ``parameters.VALVE_D_INITIAL`` clamped into ``[d_min, d_max]`` (this is the
    one place that default is applied).
    """

    set_point: float
    kp: float = parameters.CONTROLLER_KP
    ki: float = parameters.CONTROLLER_KI
    d_min: float = parameters.VALVE_D_MIN
    d_max: float = parameters.VALVE_D_MAX
    d_initial: float | None = None

    def __post_init__(self) -> None:
        if self.d_initial is None:
            object.__setattr__(self, "d_initial", min(max(parameters.VALVE_D_INITIAL, self.d_min), self.d_max))


@dataclass(frozen=True)
class CompressibleConfig:
    """The compressible line's own keys: cells, wave speed (liquid) or temperature (gas), start, valve.

    Lengths [m], pressures and moduli [Pa], wave speed [m/s], temperature [K]; ``valve_opening`` is
    ``((t [s], opening [1]), ...)`` or ``None`` (a valve held open, or no valve if ``valve_area`` is 0).
    """

    cells: int = 200
    wave_speed: float | None = None
    bulk_modulus: float | None = None
    youngs_modulus: float | None = None
    wall_thickness: float | None = None
    gas_temperature: float = parameters.GAS_TEMPERATURE
    initial_state: str = "steady"
    initial_pressure: float | None = None
    valve_area: float = 0.0
    valve_opening: tuple | None = None


@dataclass(frozen=True)
class PipelineConfig:
    """The line: profile, fluid and inlet (pump or schedule)."""

    profile: str
    fluid: str
    density: float
    viscosity: float
    roughness: float
    receiver_pressure: float
    pump: dict | None
    schedule: tuple | None  # ((t [s], value), ...)
    schedule_quantity: str = "flow_rate"
    schedule_file: str | None = None
    model: str = "rigid"
    compressible: CompressibleConfig | None = None

    @property
    def is_gas(self) -> bool:
        """Whether the fluid is one of the gases (compressible lines only)."""
        from pig_model.barotropic import GASES

        return self.fluid in GASES


@dataclass(frozen=True)
class PigConfig:
    """The PIG: map, mass, friction, launch, and a fixed bypass, a target speed or a controller.

    ``initial_speed`` is a launch speed [m/s] or ``"steady"`` (the local equilibrium speed).
    """

    map: str
    mass: float
    friction_coefficient: float
    static_friction_coefficient: float
    seal_contact_force: float
    initial_position: float
    bypass_diameter: float | None = None
    target_speed: float | None = None
    controller: ControllerConfig | None = None
    initial_speed: float | str = 0.0
    contact_friction: tuple | None = None


@dataclass(frozen=True)
class RunConfig:
    """Communication step and stop time [s], speed window [m/s]."""

    stop_time: float
    step: float = 1.0
    speed_window: tuple = parameters.SPEED_WINDOW
    held_step: float | None = None


@dataclass(frozen=True)
class Scenario:
    """A validated scenario."""

    name: str
    path: Path
    pipeline: PipelineConfig
    pig: PigConfig
    run: RunConfig
    description: str = ""
    extra: dict = field(default_factory=dict)


def _unit(unit: str) -> str:
    return f" [{unit}]" if unit else ""


LINE_BOUNDS = {"rigid": limits.PIPELINE_FLOW, "compressible": limits.COMPRESSIBLE_LINE}
"""Per ``pipeline.model``: the bounds of its line FMU (:mod:`pig_model.limits`)."""
RECEIVER_VARIABLE = {"rigid": "receiver_pressure", "compressible": "outlet_set_pressure"}
"""Per ``pipeline.model``: the line FMU's variable ``pipeline.receiver_pressure`` sets."""
SCHEDULE_BOUNDS = {"mass_flow": limits.COMPRESSIBLE_LINE["inlet_set_mass_flow"],
                   "pressure": limits.COMPRESSIBLE_LINE["inlet_set_pressure"]}
"""Per quantity of ``[pipeline.flow_schedule]`` other than a flow (whose range is :func:`_flow_limit`'s): the range
of its values, the CompressibleLine's."""


def _within(*variables, low=None, high=None, low_open=False, high_open=False, high_text="") -> dict:
    """The bounds (:func:`~pig_model.checks.check_number`'s) of a key whose value each of ``variables`` takes:
    the tightest of theirs and the loader's own ``low`` and ``high``; of two at the same value, the open one.

    ``variables``: ``(bounds, name)``, a table of :mod:`pig_model.limits` (an FMU's ``BOUNDS``) and the variable.
    """
    lows = [(b[name][0], False) for b, name in variables] + [(low, low_open)]
    highs = [(b[name][1], False, "") for b, name in variables] + [(high, high_open, high_text)]
    lo, lo_open = max((x for x in lows if x[0] is not None), default=(None, False))
    hi, hi_open, text = min((x for x in highs if x[0] is not None), key=lambda x: (x[0], not x[1]),
                            default=(None, False, ""))
    return {"low": lo, "low_open": lo_open, "high": hi, "high_open": hi_open, "high_text": text}


_UNITS_READ: contextvars.ContextVar[dict | None] = contextvars.ContextVar("units_read", default=None)
"""While :func:`units_read` validates: the ``{dotted key: unit}`` of every number read (``_Table.number``)."""


def units_read(path: Path, data: dict) -> dict[str, str]:
    """``{dotted key: unit}`` of every key the schema reads as a number (``""``: none) validating the scenario
    tables ``data`` of the file ``path`` (:func:`scenario_from_data`), up to a refusal if it refuses them: the
    keys read before it keep their units, the refused one's too (its refusal names it with that unit)."""
    units: dict[str, str] = {}
    token = _UNITS_READ.set(units)
    try:
        scenario_from_data(Path(path), data)
    except ScenarioError:
        pass
    finally:
        _UNITS_READ.reset(token)
    return units


class _Table:
    """Typed access to one TOML table; an unknown key is refused on construction, naming every allowed key."""

    def __init__(self, path: Path, prefix: str, data):
        if not isinstance(data, dict):
            raise ScenarioError(f"{path}: [{prefix}] must be a table, got {type(data).__name__}")
        self.path, self.prefix, self.data = path, prefix, data
        allowed = TABLE_KEYS[prefix]
        unknown = [k for k in data if k not in allowed]
        if unknown:
            raise ScenarioError(f"{path}: unknown key {prefix}.{unknown[0]}; allowed in [{prefix}]: "
                                f"{', '.join(allowed)}")

    def _where(self, key):
        return f"{self.path}: {self.prefix}.{key}"

    def has(self, key):
        return key in self.data

    def number(self, key, default=None, *, unit="", integer=False, **bounds):
        """The number ``key`` (``default`` if absent), checked by :func:`~pig_model.checks.check_number`.

        ``bounds``: ``low``, ``high``, ``low_open``, ``high_open``, ``high_text``; ``integer``: a whole number, as
        an int.
        """
        units = _UNITS_READ.get()
        if units is not None:
            units.setdefault(f"{self.prefix}.{key}", unit)
        if key not in self.data:
            if default is None:
                raise ScenarioError(f"{self._where(key)} is missing: a number{_unit(unit)} is required")
            return default if integer else float(default)
        return check_number(self._where(key), self.data[key], unit, integer=integer, error=ScenarioError, **bounds)

    def string(self, key, default=None, choices=None):
        if key not in self.data:
            if default is None:
                raise ScenarioError(f"{self._where(key)} is missing: a string is required")
            return default
        v = self.data[key]
        if not isinstance(v, str):
            raise ScenarioError(f"{self._where(key)} = {v!r}: must be a string")
        if choices and v not in choices:
            raise ScenarioError(f"{self._where(key)} = {v!r}: must be one of {', '.join(choices)}")
        return v

    def table(self, key):
        return _Table(self.path, f"{self.prefix}.{key}", self.data[key])

    def raw(self, key):
        return self.data[key]


def scenario_path(name_or_path: str | Path) -> Path:
    """The TOML file of a bundled scenario name, or the given path."""
    key = str(name_or_path)
    if key in BUNDLED_SCENARIOS:
        return HERE / f"{key}.toml"
    path = Path(key)
    why = not_a_file(path)
    if why:
        raise ScenarioError(f"scenario {key!r}: not a bundled scenario ({', '.join(BUNDLED_SCENARIOS)}) "
                            f"and {why}")
    return path


def _resolve(base: Path, key: str, name: str, bundled: tuple) -> str:
    """A bundled name as is; a relative path relative to the scenario file, which must be a file there.

    Raises
    ------
    ScenarioError
        Naming the scenario file, the key (``pipeline.profile``), the value, the bundled names and what the
        path is instead (no such file, a directory...).
    """
    if name in bundled:
        return name
    p = Path(name)
    resolved = p if p.is_absolute() else (base.parent / p).resolve()
    why = not_a_file(resolved)
    if why:
        names = f"not one of the bundled {', '.join(bundled)}, and " if bundled else ""
        raise ScenarioError(f"{base}: {key} = {name!r}: {names}{resolved}: {why}")
    return str(resolved)


_STRINGS = re.compile(r'"""[\s\S]*?"""|\'\'\'[\s\S]*?\'\'\'|"(?:\\.|[^"\\\n])*"|\'[^\'\n]*\'|#[^\n]*')
_DOTTED = re.compile(r"[A-Za-z0-9_-]+(?:[ \t]*\.[ \t]*[A-Za-z0-9_-]+)+")


def _check_structure(path: Path, text: str) -> None:
    """Refuse dotted keys deeper than :data:`MAX_KEY_DEPTH`, before the parser sees them."""
    bare = _STRINGS.sub(" ", text)  # strings and comments may hold anything
    for match in _DOTTED.finditer(bare):
        parts = match.group().count(".") + 1
        if parts > MAX_KEY_DEPTH:
            raise ScenarioError(f"{path}: a dotted key of {parts} parts: keys nest at most {MAX_KEY_DEPTH} "
                                "levels in a scenario")


def read_toml(path: Path) -> dict:
    """Parse a scenario or sweep file within the size and nesting limits; every error names the file.

    Only a regular file is opened (a FIFO or device would block or never end).
    """
    if not path.is_file():
        raise ScenarioError(f"{path}: not a regular file")
    try:
        with path.open("rb") as fh:
            raw = fh.read(MAX_SCENARIO_BYTES + 1)
    except OSError as exc:
        raise ScenarioError(f"{path}: cannot be read ({exc.strerror})") from exc
    if len(raw) > MAX_SCENARIO_BYTES:
        raise ScenarioError(f"{path}: larger than {MAX_SCENARIO_BYTES} bytes, the limit for a scenario file")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ScenarioError(f"{path}: not UTF-8 text ({exc.reason} at byte {exc.start})") from exc
    _check_structure(path, text)
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{path}: not valid TOML ({exc})") from exc
    except RecursionError as exc:  # arrays or inline tables nested some thousand deep
        raise ScenarioError(f"{path}: arrays or inline tables nested too deeply for the TOML parser") from exc


def _pump(pt: _Table, line) -> dict:
    """``[pipeline.pump]`` within the bounds of the ``line`` FMU's (:data:`LINE_BOUNDS`) pump."""
    return {"head": pt.number("head", **_within((line, "pump_head"), low=0.0, low_open=True), unit="m"),
            "coefficient": pt.number("coefficient", **_within((line, "pump_coefficient"), low=0.0), unit="s2/m5"),
            "suction_pressure": pt.number("suction_pressure", 0.0, **_within((line, "suction_pressure")),
                                          unit="Pa")}


def _schedule_points(st: _Table, key: str = "points", low=None, high=None, why: str = "") -> tuple:
    """``((t [s], value), ...)`` of the list ``key``: finite pairs, ascending times, values in [low, high]
    (``why``: what the range is, for the message)."""
    path, where = st.path, f"{st.prefix}.{key}"
    pts = st.raw(key)
    ok = isinstance(pts, list) and pts and all(
        isinstance(p, list) and len(p) == 2
        and all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in p)
        for p in pts)
    if not ok:
        raise ScenarioError(f"{path}: {where} = {pts!r}"[:300] + ": must be a list of "
                            "[time [s], value] pairs of finite numbers")
    times = [float(p[0]) for p in pts]
    bad = next((k for k, (a, b) in enumerate(itertools.pairwise(times)) if b <= a), None)
    if bad is not None:
        raise ScenarioError(f"{path}: {where}: times [s] must be strictly ascending, "
                            f"got {times[bad]!r} then {times[bad + 1]!r} (points {bad + 1} and {bad + 2})")
    out = next((v for _, v in pts if (low is not None and v < low) or (high is not None and v > high)), None)
    if out is not None:
        low, high = -math.inf if low is None else low, math.inf if high is None else high  # one bound: open
        raise ScenarioError(f"{path}: {where}: value {out!r} outside [{low:g}, {high:g}]{why}")
    return tuple((float(t), float(v)) for t, v in pts)


def _flow_limit(model: str, narrowest: float) -> tuple[float, str]:
    """``(largest |flow rate| [m3/s] a schedule may ask for, why)``: the line FMUs' ``MAX_FLOW_RATE``, and on a rigid
    line, which gives the PIG the flow over the area of the bore where it is, PigTransit's ``fluid_velocity`` bound
    in the line's narrowest bore ``narrowest`` [m]."""
    from pig_model.geometry import circle_area

    top, why = limits.MAX_FLOW_RATE, f"+-{limits.MAX_FLOW_RATE:g} m3/s"
    if model == "rigid":
        speed = limits.PIG_TRANSIT["fluid_velocity"][1]
        if speed * circle_area(narrowest) < top:
            top = speed * circle_area(narrowest)
            why = (f"+-{top:.6g} m3/s, {speed:g} m/s (PigTransit's fluid_velocity) in the narrowest bore "
                   f"{narrowest!r} m (pipeline.profile)")
    return top, why


def _flow_schedule(path: Path, st: _Table, model: str, profile) -> tuple[str, tuple | None, str | None]:
    """``(quantity, points or None, file or None)`` of ``[pipeline.flow_schedule]`` on the line of ``profile``;
    points within :data:`SCHEDULE_BOUNDS`, a flow within :func:`_flow_limit` (a velocity [m/s] in the inlet
    bore)."""
    quantities = ("flow_rate", "velocity") + (COMPRESSIBLE_QUANTITIES if model == "compressible" else ())
    quantity = st.string("quantity", "flow_rate", choices=quantities)
    if st.has("points") == st.has("file"):
        raise ScenarioError(f"{path}: [pipeline.flow_schedule] needs exactly one of 'points' and 'file'")
    top, within = _flow_limit(model, min(profile.inner_diameter))
    if quantity == "velocity":
        from pig_model.geometry import circle_area

        inlet = profile.bore(0.0)
        bounds = (-top / circle_area(inlet), top / circle_area(inlet),
                  f" m/s: a flow rate within {within} in the inlet bore {inlet!r} m (pipeline.profile)")
    elif quantity == "flow_rate":
        bounds = (-top, top, f" m3/s: within {within}" if top < limits.MAX_FLOW_RATE else "")
    else:
        bounds = (*SCHEDULE_BOUNDS[quantity], "")
    if st.has("points"):
        return quantity, _schedule_points(st, "points", *bounds), None
    if quantity != "flow_rate":
        raise ScenarioError(f"{path}: pipeline.flow_schedule.quantity = {quantity!r}: a schedule file "
                            "holds flow_rate [m3/s]")
    return quantity, None, _schedule_file(path, st, model, (top, within))


def _schedule_file(path: Path, st: _Table, model: str, limit: tuple[float, str]) -> str:
    """``pipeline.flow_schedule.file``, resolved, its rows read and checked by the line FMU's own reader within its
    bounds (PipelineFlow: :func:`~pig_model.pipeline.load_schedule`; CompressibleLine:
    :func:`~pig_model.schedule.load_value_schedule` within ``inlet_set_flow``'s), so the FMU refuses none of them,
    and on a rigid line within ``limit``, :func:`_flow_limit`'s.

    Raises
    ------
    ScenarioError
        Naming the key and the reader's message: the schedule file, its line, the column, the value (as
        written where it is no finite number) and what is allowed.
    """
    from pig_model.compressible import INLET_COLUMNS
    from pig_model.pipeline import load_schedule
    from pig_model.schedule import load_value_schedule

    file = _resolve(path, "pipeline.flow_schedule.file", st.string("file"), ())
    try:
        if model == "compressible":
            load_value_schedule(file, *INLET_COLUMNS["flow"], *limits.COMPRESSIBLE_LINE["inlet_set_flow"])
            return file
        schedule = load_schedule(file)
    except ValueError as exc:  # ScheduleError, and load_value_schedule's ValueError
        raise ScenarioError(f"{path}: pipeline.flow_schedule.file: {exc}") from None
    top, within = limit
    bad = next((k for k, q in enumerate(schedule.flow_rate) if abs(q) > top), None)
    if bad is not None:
        raise ScenarioError(f"{path}: pipeline.flow_schedule.file: flow_schedule file {file}, "
                            f"{row_name(bad, schedule.lines)}: flow_rate = {schedule.flow_rate[bad]!r} m3/s: "
                            f"must be within {within}")
    return file


def _optional(ct: _Table, key: str, **bounds) -> float | None:
    return ct.number(key, **bounds) if ct.has(key) else None


def _compressible(ct: _Table, gas: bool, receiver: float) -> CompressibleConfig:
    """``[pipeline.compressible]``, within the CompressibleLine FMU's bounds (> 0 where the loader says so): a
    liquid needs a wave speed or Korteweg's moduli and wall."""
    def positive(name):  # a value > 0 (0 means "not given" to the FMU), within the FMU's bounds of ``name``
        return _within((limits.COMPRESSIBLE_LINE, name), low=0.0, low_open=True)

    low_cells, high_cells = limits.COMPRESSIBLE_LINE["cells"]
    c = CompressibleConfig(
        cells=ct.number("cells", 200, integer=True, low=int(low_cells), high=int(high_cells)),
        wave_speed=_optional(ct, "wave_speed", **positive("wave_speed"), unit="m/s"),
        bulk_modulus=_optional(ct, "bulk_modulus", **positive("bulk_modulus"), unit="Pa"),
        youngs_modulus=_optional(ct, "youngs_modulus", **positive("youngs_modulus"), unit="Pa"),
        wall_thickness=_optional(ct, "wall_thickness", **positive("wall_thickness"), unit="m"),
        gas_temperature=ct.number("gas_temperature", parameters.GAS_TEMPERATURE, **positive("gas_temperature"),
                                  unit="K"),
        initial_state=ct.string("initial_state", "steady", choices=("steady", "rest")),
        initial_pressure=ct.number("initial_pressure", receiver, **positive("initial_pressure"), unit="Pa"),
        valve_area=ct.number("valve_area", 0.0, **_within((limits.COMPRESSIBLE_LINE, "valve_area")), unit="m2"),
        valve_opening=_schedule_points(ct, "valve_opening", *limits.VALVE_OPENING) if ct.has("valve_opening")
        else None)
    korteweg = None not in (c.bulk_modulus, c.youngs_modulus, c.wall_thickness)
    if not gas and c.wave_speed is None and not korteweg:
        raise ScenarioError(f"{ct.path}: [pipeline.compressible] of a liquid needs wave_speed [m/s], or "
                            "bulk_modulus [Pa], youngs_modulus [Pa] and wall_thickness [m]")
    if c.valve_opening is not None and c.valve_area == 0.0:
        raise ScenarioError(f"{ct.path}: pipeline.compressible.valve_opening needs valve_area > 0 [m2]")
    return c


def _fluid(pl: _Table, model: str) -> tuple[str, float, float, float]:
    """``(fluid, density [kg/m3], viscosity [Pa s], receiver pressure [Pa])``, within the bounds of the FMU
    variables each sets; a gas's density at the receiver pressure (> 0)."""
    from pig_model.barotropic import GASES
    from pig_model.media import MEDIA

    choices = tuple(MEDIA) + (tuple(GASES) if model == "compressible" else ())
    fluid = pl.string("fluid", choices=choices)
    line = LINE_BOUNDS[model]
    receiver = pl.number("receiver_pressure", parameters.RECEIVER_PRESSURE, unit="Pa",
                         **_within((line, RECEIVER_VARIABLE[model]), low=0.0, low_open=fluid in GASES))
    pig_density = (limits.PIG_TRANSIT, "fluid_density")
    if fluid in MEDIA:
        medium = MEDIA[fluid]
        rho, mu = medium.density, medium.viscosity
        line_density = (line, "fluid_density" if model == "rigid" else "liquid_density")
        density_bounds = _within(line_density, pig_density, low=0.0, low_open=True)
    else:
        gas = GASES[fluid]
        rho = receiver / (gas.gas_constant * gas.temperature)  # ideal gas at the receiver: the PIG map's density
        mu = gas.viscosity
        density_bounds = _within(pig_density, low=0.0, low_open=True)
    density = pl.number("density", rho, **density_bounds, unit="kg/m3")
    viscosity = pl.number("viscosity", mu, **_within((line, "fluid_viscosity"), low=0.0, low_open=True), unit="Pa s")
    return fluid, density, viscosity, receiver


def _line_profile(path: Path, name: str):
    """The :class:`~pig_model.profile.PipelineProfile` of ``pipeline.profile`` (``name``, resolved), its length
    within the PIG's ``pipe_length`` bounds; a profile the FMUs cannot read is refused naming the key."""
    from pig_model.profile import ProfileError, load_profile

    try:
        profile = load_profile(name)
    except ProfileError as exc:
        raise ScenarioError(f"{path}: pipeline.profile: {exc}") from None
    check_number(f"{path}: pipeline.profile {name!r}: length", profile.length, "m",
                 **_within((limits.PIG_TRANSIT, "pipe_length")), error=ScenarioError)
    return profile


def _pipeline(path: Path, data) -> tuple[PipelineConfig, object]:
    """``[pipeline]`` and its :class:`~pig_model.profile.PipelineProfile`."""
    from pig_model.media import MEDIA
    from pig_model.profile import BUNDLED_PROFILES

    pl = _Table(path, "pipeline", data)
    model = pl.string("model", "rigid", choices=PIPELINE_MODELS)
    profile = _resolve(path, "pipeline.profile", pl.string("profile"), BUNDLED_PROFILES)
    line = _line_profile(path, profile)
    fluid, density, viscosity, receiver = _fluid(pl, model)
    roughness = pl.number("roughness", parameters.WALL_ROUGHNESS, **_within((LINE_BOUNDS[model], "wall_roughness")),
                          unit="m")
    if pl.has("compressible") != (model == "compressible"):
        raise ScenarioError(f"{path}: [pipeline.compressible] goes with pipeline.model = 'compressible' "
                            f"(model = {model!r})")
    comp = _compressible(pl.table("compressible"), fluid not in MEDIA, receiver) if model == "compressible" \
        else None
    if pl.has("pump") == pl.has("flow_schedule"):
        raise ScenarioError(f"{path}: [pipeline] needs exactly one of [pipeline.pump] and "
                            "[pipeline.flow_schedule]")
    common = {"profile": profile, "fluid": fluid, "density": density, "viscosity": viscosity,
              "roughness": roughness, "receiver_pressure": receiver, "model": model, "compressible": comp}
    if pl.has("pump"):
        return PipelineConfig(**common, pump=_pump(pl.table("pump"), LINE_BOUNDS[model]), schedule=None), line
    quantity, schedule, sfile = _flow_schedule(path, pl.table("flow_schedule"), model, line)
    return PipelineConfig(**common, pump=None, schedule=schedule, schedule_quantity=quantity,
                          schedule_file=sfile), line


def _controller(ct: _Table, opening: dict) -> ControllerConfig:
    """``[pig.controller]``, within the SpeedController FMU's bounds and the PIG's of its valve opening: every
    opening lies in ``[d_min, d_max]``, so ``d_max`` below ``opening`` (:func:`_bypass_bounds`: every bore
    PigTransit compares an opening with) bounds them all, the launch's too."""
    sc = limits.SPEED_CONTROLLER
    d_min = ct.number("d_min", parameters.VALVE_D_MIN, unit="m",
                      **_within((sc, "d_min"), (limits.PIG_TRANSIT, "bypass_diameter"), low=0.0, low_open=True))
    d_max = ct.number("d_max", parameters.VALVE_D_MAX, unit="m",
                      **_within((sc, "d_max"), low=d_min, low_open=True, **opening))
    return ControllerConfig(
        set_point=ct.number("set_point", **_within((sc, "target_speed"), low=0.0, low_open=True), unit="m/s"),
        kp=ct.number("kp", parameters.CONTROLLER_KP, **_within((sc, "kp"), low=0.0), unit="m per m/s"),
        ki=ct.number("ki", parameters.CONTROLLER_KI, **_within((sc, "ki"), low=0.0), unit="m per m"),
        d_min=d_min, d_max=d_max,
        d_initial=ct.number("d_initial", **_within((sc, "d_initial"), low=d_min, high=d_max), unit="m")
        if ct.has("d_initial") else None)


def _initial_speed(pg: _Table) -> float | str:
    if isinstance(pg.data.get("initial_speed"), str):
        return pg.string("initial_speed", choices=("steady",))
    return pg.number("initial_speed", 0.0, **_within((limits.PIG_TRANSIT, "initial_speed"), low=0.0), unit="m/s")


def _initial_position(pg: _Table, model: str, length: float) -> float:
    """``pig.initial_position`` [m]: on the line, below its ``length`` [m]."""
    return pg.number("initial_position", 0.0, unit="m", **_within(
        (limits.PIG_TRANSIT, "initial_position"), (LINE_BOUNDS[model], "pig_position"), low=0.0,
        high=length, high_open=True, high_text=f"the line's length {length!r} m (pipeline.profile)"))


def _check_bores(path: Path, name: str, profile, fmap, map_name: str) -> None:
    """Refuse a bore of a compressible line's ``profile`` (``pipeline.profile`` ``name``) that PigTransit would
    refuse where the PIG got to it: above ``limits.BORE_LIMIT`` (its ``pipe_inner_diameter`` bound), or one the
    force map ``fmap`` (``pig.map`` ``map_name``) does not scale to (:meth:`~pig_model.forcemap.ForceMap.check_bore`).
    The line gives the PIG the bore where it is, linear between rows, and the PIG may reach any of them (reverse
    flow pushes it back to the launcher): the least and the greatest row's are checked, then, if one fails, each
    row up to the first that does."""
    bores = profile.inner_diameter
    limit = _within((limits.PIG_TRANSIT, "pipe_inner_diameter"))
    try:
        for bore in (min(bores), max(bores)):
            check_number("", bore, **limit)
            fmap.check_bore(bore)
    except ValueError:
        from pig_model.forcemap import BORE_RANGE

        ref = fmap.metadata.pipe_diameter
        scales = (f" (the bores pig.map {map_name!r} scales to: {BORE_RANGE[0]:g} to {BORE_RANGE[1]:g} times its bore "
                  f"{ref!r} m, pig_model.forcemap.BORE_RANGE)")
        for k, bore in enumerate(bores):
            where = f"{path}: pipeline.profile {name!r}, {row_name(k, profile.lines)}: inner_diameter"
            check_number(where, bore, "m", **limit, error=ScenarioError)
            try:
                fmap.check_bore(bore, where, ScenarioError)
            except ScenarioError as exc:
                raise ScenarioError(f"{exc}{scales}") from None


def _bypass_bounds(fmap, map_name: str, name: str, profile) -> dict:
    """The upper bound (:func:`_within`'s ``high`` keywords) of every bypass diameter [m] PigTransit takes: below
    the force map's bore (``fmap``, ``pig.map`` ``map_name``), which it compares with at its start, and on a rigid
    line throughout, and below the narrowest bore of the line's ``profile`` (``pipeline.profile`` ``name``), which
    a compressible line gives it where it is (``check_inputs``), and which a hole must be narrower than on any
    line (the PIG must pass every bore)."""
    ref = fmap.metadata.pipe_diameter
    bounds = {"high": ref, "high_open": True, "high_text": f"the bore {ref!r} m of pig.map {map_name!r}"}
    bores = profile.inner_diameter
    k = min(range(len(bores)), key=bores.__getitem__)  # the first of the narrowest
    if bores[k] < ref:
        where = f"pipeline.profile {name!r}, {row_name(k, profile.lines)}"
        bounds |= {"high": bores[k], "high_text": f"the narrowest bore {bores[k]!r} m of the line, at "
                                                  f"{profile.distance[k]!r} m ({where})"}
    return bounds


def _pig(path: Path, data, pipeline: PipelineConfig, profile) -> PigConfig:
    """``[pig]`` on ``pipeline`` (its :class:`~pig_model.profile.PipelineProfile` ``profile``), within the
    PigTransit FMU's bounds: the bypass below the force map's bore, and on a compressible line, which gives the PIG
    its bore, the line's bores within those PigTransit takes and the bypass below them (:func:`_check_bores`,
    :func:`_bypass_bounds`)."""
    from pig_model.mapio import BUNDLED_MAPS, load_map

    pig = limits.PIG_TRANSIT
    pg = _Table(path, "pig", data)
    fmap = _resolve(path, "pig.map", pg.string("map", pipeline.fluid), BUNDLED_MAPS)
    mass = pg.number("mass", parameters.PIG_MASS, **_within((pig, "pig_mass"), low=0.0, low_open=True), unit="kg")
    mu = pg.number("friction_coefficient", parameters.FRICTION_COEFFICIENT,
                   **_within((pig, "friction_coefficient"), low=0.0, low_open=True))
    mu_s = pg.number("static_friction_coefficient", max(parameters.STATIC_FRICTION_COEFFICIENT, mu),
                     **_within((pig, "static_friction_coefficient"), low=mu))
    n2 = pg.number("seal_contact_force", parameters.SEAL_CONTACT_FORCE, **_within((pig, "seal_contact_force"),
                                                                                   low=0.0), unit="N")
    x0 = _initial_position(pg, pipeline.model, profile.length)
    try:
        loaded = load_map(fmap)
    except ValueError as exc:  # MapFormatError
        raise ScenarioError(f"{path}: pig.map: {exc}") from None
    if pipeline.model == "compressible":
        _check_bores(path, pipeline.profile, profile, loaded, fmap)
    opening = _bypass_bounds(loaded, fmap, pipeline.profile, profile)
    v0 = _initial_speed(pg)
    choices = [k for k in EXCLUSIVE_KEYS["pig"] if pg.has(k)]
    if len(choices) != 1:
        raise ScenarioError(f"{path}: [pig] needs exactly one of bypass_diameter, target_speed and "
                            f"[pig.controller], got {choices or 'none'}")
    d = target = ctrl = None
    if choices[0] == "bypass_diameter":
        d = pg.number("bypass_diameter", **_within((pig, "bypass_diameter"), low=0.0, low_open=True, **opening),
                      unit="m")
    elif choices[0] == "target_speed":
        target = pg.number("target_speed", low=0.0, low_open=True, unit="m/s")
    else:
        ctrl = _controller(pg.table("controller"), opening)
    contact = _contact_friction(pg) if pg.has("contact_friction") else None
    return PigConfig(fmap, mass, mu, mu_s, n2, x0, d, target, ctrl, v0, contact)


def _contact_friction(pg: _Table) -> tuple:
    """``((bore [m], kinetic [N], static [N]), ...)`` of ``pig.contact_friction``, checked as the PIG FMU will."""
    from pig_model.contact import ContactFriction

    rows = pg.raw("contact_friction")
    ok = isinstance(rows, list) and rows and all(
        isinstance(r, list) and len(r) == 3 and all(isinstance(v, (int, float)) and not isinstance(v, bool)
                                                    for v in r) for r in rows)
    if not ok:
        raise ScenarioError(f"{pg.path}: pig.contact_friction = {rows!r}"[:300] + ": must be a list of "
                            "[bore [m], kinetic friction [N], static friction [N]] rows of numbers")
    table = tuple(tuple(float(v) for v in r) for r in rows)
    try:
        ContactFriction(*zip(*table, strict=True), name="pig.contact_friction")
    except ValueError as exc:
        raise ScenarioError(f"{pg.path}: {exc}") from None
    return table


def _run(path: Path, data) -> RunConfig:
    rn = _Table(path, "run", data)
    stop = rn.number("stop_time", **RUN_TIME_BOUNDS, unit="s")
    step = rn.number("step", 1.0, **RUN_TIME_BOUNDS, high=stop, unit="s",
                     high_text=f"the stop time {stop!r} s (run.stop_time)")
    window = parameters.SPEED_WINDOW
    if rn.has("speed_window"):
        w = rn.raw("speed_window")
        if not (isinstance(w, list) and len(w) == 2
                and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in w)
                and 0 <= w[0] < w[1] and math.isfinite(w[1])):
            raise ScenarioError(f"{path}: run.speed_window = {w!r}: must be [low, high] speeds [m/s] "
                                "with 0 <= low < high")
        window = (float(w[0]), float(w[1]))
    step_key = "run.step" if rn.has("step") else "the default of run.step"
    held = rn.number("held_step", **RUN_TIME_BOUNDS, high=step, unit="s",
                     high_text=f"the step {step!r} s ({step_key})") if rn.has("held_step") else None
    return RunConfig(stop, step, window, held)


def load_scenario(name_or_path: str | Path) -> Scenario:
    """Read and validate a scenario (see the module docstring for the schema).

    Raises
    ------
    ScenarioError
        Naming the file, the key, the value and what is allowed.
    """
    return scenario_from_data(*read_scenario_data(name_or_path))


def read_scenario_data(name_or_path: str | Path) -> tuple[Path, dict]:
    """The file of a scenario and its parsed, not yet validated, TOML tables."""
    path = scenario_path(name_or_path)
    return path, read_toml(path)


def scenario_from_data(path: Path, data: dict) -> Scenario:
    """Validate parsed scenario tables (from :func:`read_scenario_data`, possibly edited) of the file ``path``.

    Relative paths in ``data`` are relative to ``path``; errors name ``path``.
    """
    for key in data:
        if key not in TABLE_KEYS[""]:
            hint = "; a sweep file: run it with 'pig-transit sweep'" if key == "sweep" else ""
            raise ScenarioError(f"{path}: unknown table [{key}]; allowed: "
                                + ", ".join(f"[{k}]" for k in TABLE_KEYS[""]) + hint)
    for key in ("pipeline", "pig", "run"):
        if key not in data:
            raise ScenarioError(f"{path}: table [{key}] is missing")
    description = _Table(path, "scenario", data["scenario"]).string("description", "") if "scenario" in data else ""
    pipeline, profile = _pipeline(path, data["pipeline"])
    pig = _pig(path, data["pig"], pipeline, profile)
    if pig.contact_friction is not None and pipeline.model != "compressible":
        raise ScenarioError(f"{path}: pig.contact_friction needs pipeline.model = 'compressible' (the line that "
                            "gives the PIG its local bore)")
    return Scenario(name=path.stem, path=path, description=description, pipeline=pipeline, pig=pig,
                    run=_run(path, data["run"]))
