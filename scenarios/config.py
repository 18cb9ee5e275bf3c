"""Scenario files: the TOML schema, its validation, and the bundled scenarios.

A scenario is a TOML file with three tables (units SI, as in the comments)::

    [scenario]                      # optional
    description = "..."

    [pipeline]
    profile = "crude_trunkline"     # bundled profile or CSV path (relative to this file)
    fluid = "crude_oil"             # water | crude_oil: density and viscosity
    density = 850.0                 # optional override [kg/m3]
    viscosity = 0.02                # optional override [Pa s]
    roughness = 4.5e-5              # wall roughness [m], default 4.5e-5
    receiver_pressure = 1.0e6       # [Pa], default 1e6

    [pipeline.pump]                 # either a pump ...
    head = 1000.0                   # H0 [m] in H = H0 - k Q|Q|
    coefficient = 74.0              # k [s2/m5]
    suction_pressure = 3.0e5        # [Pa], default 0

    [pipeline.flow_schedule]        # ... or a prescribed inlet flow
    quantity = "velocity"           # "velocity" [m/s] in the inlet bore, or "flow_rate" [m3/s]
    points = [[0.0, 2.8]]           # [[time [s], value], ...], linear between, held after
    # file = "data/schedule.csv"    # instead of points: CSV 'time [s],flow_rate [m3/s]'

    [pig]
    map = "crude_oil"               # force map name or CSV path; default: the pipeline fluid
    mass = 1500.0                   # [kg]
    friction_coefficient = 0.5      # kinetic [1]
    static_friction_coefficient = 0.6
    seal_contact_force = 4.8e4      # [N]
    initial_position = 0.0          # [m]
    bypass_diameter = 0.3           # a fixed bypass [m], or
    # target_speed = 2.0            # size the bypass for this steady speed at the initial flow [m/s], or
    # [pig.controller]              # an active bypass valve held at a speed set-point by a PI controller
    # set_point = 2.0               # [m/s]
    # kp = 0.02                     # [m per m/s]
    # ki = 0.1                      # [m per m]  (d changes by ki * error per second)
    # d_min = 0.05                  # valve limits [m]
    # d_max = 0.5
    # d_initial = 0.3               # [m], default 0.3 (pig_model.parameters), clamped into the limits

    [run]
    stop_time = 60000.0             # [s]
    step = 1.0                      # communication step [s], default 1
    speed_window = [0.5, 4.0]       # the tool's speed window [m/s], default [0.3, 5.0]

Unknown keys, wrong types and out-of-range values raise
:class:`ScenarioError` naming the file, the key, the value and what is
allowed.
"""

from __future__ import annotations

import itertools
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from pig_model import parameters

__all__ = ["ScenarioError", "Scenario", "PipelineConfig", "PigConfig", "ControllerConfig", "RunConfig",
           "load_scenario", "BUNDLED_SCENARIOS", "scenario_path", "DEFAULT_SCENARIO"]

HERE = Path(__file__).resolve().parent
BUNDLED_SCENARIOS = ("crude_trunkline", "paper_water", "paper_crude", "speed_control", "hilly_stall")
DEFAULT_SCENARIO = "crude_trunkline"


class ScenarioError(ValueError):
    """A scenario file is malformed."""


@dataclass(frozen=True)
class ControllerConfig:
    """PI bypass controller: set-point [m/s], gains, valve limits [m]."""

    set_point: float
    kp: float = parameters.CONTROLLER_KP
    ki: float = parameters.CONTROLLER_KI
    d_min: float = parameters.VALVE_D_MIN
    d_max: float = parameters.VALVE_D_MAX
    d_initial: float = parameters.VALVE_D_INITIAL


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


@dataclass(frozen=True)
class PigConfig:
    """The PIG: map, mass, friction, and a fixed bypass, a target speed or a controller."""

    map: str
    mass: float
    friction_coefficient: float
    static_friction_coefficient: float
    seal_contact_force: float
    initial_position: float
    bypass_diameter: float | None = None
    target_speed: float | None = None
    controller: ControllerConfig | None = None


@dataclass(frozen=True)
class RunConfig:
    """Communication step and stop time [s], speed window [m/s]."""

    stop_time: float
    step: float = 1.0
    speed_window: tuple = parameters.SPEED_WINDOW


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


class _Table:
    """Typed access to one TOML table, tracking the keys used."""

    def __init__(self, path: Path, prefix: str, data):
        if not isinstance(data, dict):
            raise ScenarioError(f"{path}: [{prefix}] must be a table, got {type(data).__name__}")
        self.path, self.prefix, self.data, self.used = path, prefix, data, set()

    def _where(self, key):
        return f"{self.path}: {self.prefix}.{key}"

    def has(self, key):
        return key in self.data

    def number(self, key, default=None, *, low=None, low_open=False, high=None, unit=""):
        self.used.add(key)
        if key not in self.data:
            if default is None:
                raise ScenarioError(f"{self._where(key)} is missing: a number{' [' + unit + ']' if unit else ''} "
                                    "is required")
            return float(default)
        v = self.data[key]
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise ScenarioError(f"{self._where(key)} = {v!r}: must be a number{' [' + unit + ']' if unit else ''}")
        v = float(v)
        ok = math.isfinite(v)
        if ok and low is not None:
            ok = v > low if low_open else v >= low
        if ok and high is not None:
            ok = v <= high
        if not ok:
            allowed = []
            if low is not None:
                allowed.append(f"{'>' if low_open else '>='} {low:g}")
            if high is not None:
                allowed.append(f"<= {high:g}")
            raise ScenarioError(f"{self._where(key)} = {v!r}: must be finite"
                                + (" and " + " and ".join(allowed) if allowed else "")
                                + (f" [{unit}]" if unit else ""))
        return v

    def string(self, key, default=None, choices=None):
        self.used.add(key)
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
        self.used.add(key)
        return _Table(self.path, f"{self.prefix}.{key}", self.data[key])

    def raw(self, key):
        self.used.add(key)
        return self.data[key]

    def done(self, allowed_tables=()):
        unknown = sorted(set(self.data) - self.used - set(allowed_tables))
        if unknown:
            raise ScenarioError(f"{self.path}: unknown key {self.prefix}.{unknown[0]}; "
                                f"allowed in [{self.prefix}]: {', '.join(sorted(self.used | set(allowed_tables)))}")


def scenario_path(name_or_path: str | Path) -> Path:
    """The TOML file of a bundled scenario name, or the given path."""
    key = str(name_or_path)
    if key in BUNDLED_SCENARIOS:
        return HERE / f"{key}.toml"
    path = Path(key)
    if not path.is_file():
        raise ScenarioError(f"scenario {key!r}: not a bundled scenario ({', '.join(BUNDLED_SCENARIOS)}) "
                            "and no such file")
    return path


def _resolve(base: Path, name: str, bundled: tuple) -> str:
    """A bundled name as is; a relative path relative to the scenario file."""
    if name in bundled:
        return name
    p = Path(name)
    return str(p if p.is_absolute() else (base.parent / p).resolve())


def load_scenario(name_or_path: str | Path) -> Scenario:
    """Read and validate a scenario (see the module docstring for the schema).

    Raises
    ------
    ScenarioError
        Naming the file, the key, the value and what is allowed.
    """
    from pig_model.mapio import BUNDLED_MAPS
    from pig_model.media import MEDIA
    from pig_model.profile import BUNDLED_PROFILES

    path = scenario_path(name_or_path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{path}: not valid TOML ({exc})") from None
    for key in data:
        if key not in ("scenario", "pipeline", "pig", "run"):
            raise ScenarioError(f"{path}: unknown table [{key}]; allowed: [scenario], [pipeline], [pig], [run]")
    for key in ("pipeline", "pig", "run"):
        if key not in data:
            raise ScenarioError(f"{path}: table [{key}] is missing")
    description = ""
    if "scenario" in data:
        sc = _Table(path, "scenario", data["scenario"])
        description = sc.string("description", "")
        sc.done()

    pl = _Table(path, "pipeline", data["pipeline"])
    profile = _resolve(path, pl.string("profile"), BUNDLED_PROFILES)
    fluid = pl.string("fluid", choices=tuple(MEDIA))
    medium = MEDIA[fluid]
    density = pl.number("density", medium.density, low=0.0, low_open=True, unit="kg/m3")
    viscosity = pl.number("viscosity", medium.viscosity, low=0.0, low_open=True, unit="Pa s")
    roughness = pl.number("roughness", parameters.WALL_ROUGHNESS, low=0.0, high=0.1, unit="m")
    receiver = pl.number("receiver_pressure", parameters.RECEIVER_PRESSURE, unit="Pa")
    pump = schedule = sfile = None
    quantity = "flow_rate"
    if pl.has("pump") == pl.has("flow_schedule"):
        raise ScenarioError(f"{path}: [pipeline] needs exactly one of [pipeline.pump] and "
                            "[pipeline.flow_schedule]")
    if pl.has("pump"):
        pt = pl.table("pump")
        pump = {"head": pt.number("head", low=0.0, low_open=True, unit="m"),
                "coefficient": pt.number("coefficient", low=0.0, unit="s2/m5"),
                "suction_pressure": pt.number("suction_pressure", 0.0, unit="Pa")}
        pt.done()
    else:
        st = pl.table("flow_schedule")
        quantity = st.string("quantity", "flow_rate", choices=("flow_rate", "velocity"))
        if st.has("points") == st.has("file"):
            raise ScenarioError(f"{path}: [pipeline.flow_schedule] needs exactly one of 'points' and 'file'")
        if st.has("file"):
            sfile = _resolve(path, st.string("file"), ())
            if quantity != "flow_rate":
                raise ScenarioError(f"{path}: pipeline.flow_schedule.quantity = {quantity!r}: a schedule file "
                                    "holds flow_rate [m3/s]")
        else:
            pts = st.raw("points")
            ok = isinstance(pts, list) and pts and all(
                isinstance(p, list) and len(p) == 2
                and all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in p)
                for p in pts)
            if not ok:
                raise ScenarioError(f"{path}: pipeline.flow_schedule.points = {pts!r}: must be a list of "
                                    "[time [s], value] pairs of finite numbers")
            times = [float(p[0]) for p in pts]
            if any(b <= a for a, b in itertools.pairwise(times)):
                raise ScenarioError(f"{path}: pipeline.flow_schedule.points: times [s] must be strictly "
                                    f"ascending, got {times!r}")
            schedule = tuple((float(t), float(v)) for t, v in pts)
        st.done()
    pl.done()

    pg = _Table(path, "pig", data["pig"])
    fmap = pg.string("map", fluid)
    fmap = _resolve(path, fmap, BUNDLED_MAPS)
    mass = pg.number("mass", parameters.PIG_MASS, low=0.0, low_open=True, unit="kg")
    mu = pg.number("friction_coefficient", parameters.FRICTION_COEFFICIENT, low=0.0, low_open=True)
    mu_s = pg.number("static_friction_coefficient", max(parameters.STATIC_FRICTION_COEFFICIENT, mu), low=mu)
    n2 = pg.number("seal_contact_force", parameters.SEAL_CONTACT_FORCE, low=0.0, unit="N")
    x0 = pg.number("initial_position", 0.0, low=0.0, unit="m")
    choices = [k for k in ("bypass_diameter", "target_speed", "controller") if pg.has(k)]
    if len(choices) != 1:
        raise ScenarioError(f"{path}: [pig] needs exactly one of bypass_diameter, target_speed and "
                            f"[pig.controller], got {choices or 'none'}")
    d = target = ctrl = None
    if choices[0] == "bypass_diameter":
        d = pg.number("bypass_diameter", low=0.0, low_open=True, high=parameters.PIPE_DIAMETER, unit="m")
    elif choices[0] == "target_speed":
        target = pg.number("target_speed", low=0.0, low_open=True, unit="m/s")
    else:
        ct = pg.table("controller")
        d_min = ct.number("d_min", parameters.VALVE_D_MIN, low=0.0, low_open=True, unit="m")
        d_max = ct.number("d_max", parameters.VALVE_D_MAX, low=d_min, low_open=True, unit="m")
        ctrl = ControllerConfig(
            set_point=ct.number("set_point", low=0.0, low_open=True, unit="m/s"),
            kp=ct.number("kp", parameters.CONTROLLER_KP, low=0.0, unit="m per m/s"),
            ki=ct.number("ki", parameters.CONTROLLER_KI, low=0.0, unit="m per m"),
            d_min=d_min, d_max=d_max,
            d_initial=ct.number("d_initial", min(max(parameters.VALVE_D_INITIAL, d_min), d_max),
                                low=d_min, high=d_max, unit="m"))
        ct.done()
    pg.done()

    rn = _Table(path, "run", data["run"])
    stop = rn.number("stop_time", low=0.0, low_open=True, unit="s")
    step = rn.number("step", 1.0, low=0.0, low_open=True, high=stop, unit="s")
    window = parameters.SPEED_WINDOW
    if rn.has("speed_window"):
        w = rn.raw("speed_window")
        if not (isinstance(w, list) and len(w) == 2
                and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in w)
                and 0 <= w[0] < w[1] and math.isfinite(w[1])):
            raise ScenarioError(f"{path}: run.speed_window = {w!r}: must be [low, high] speeds [m/s] "
                                "with 0 <= low < high")
        window = (float(w[0]), float(w[1]))
    rn.done()

    return Scenario(
        name=path.stem, path=path, description=description,
        pipeline=PipelineConfig(profile, fluid, density, viscosity, roughness, receiver, pump, schedule,
                                quantity, sfile),
        pig=PigConfig(fmap, mass, mu, mu_s, n2, x0, d, target, ctrl),
        run=RunConfig(stop, step, window))
