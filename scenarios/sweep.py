"""Design sweeps and Monte-Carlo studies: many transits of one base scenario.

A sweep file names a base scenario and the scenario keys that vary::

    [sweep]
    base = "crude_trunkline"        # bundled scenario or path (relative to this file)
    samples = 8                     # random draws (default 1), repeated at every grid point
    seed = 1                        # default 0
    sampling = "latin_hypercube"    # or "monte_carlo"
    stop_time = 20000.0             # optional: shortens every run [s]
    step = 1.0                      # optional communication step [s]
    timeout = 600.0                 # wall-time limit of one run [s], default 600

    [grid]                          # every combination of these values (first key slowest)
    pig.bypass_diameter = {values = [0.2, 0.3, 0.4]}   # numbers, strings or booleans
    pig.map = {values = ["water", "crude_oil"]}
    pipeline.pump.head = {start = 400.0, stop = 2000.0, num = 5}

    [random]                        # drawn per sample
    pig.friction_coefficient = {dist = "uniform", low = 0.35, high = 0.65}
    pig.seal_contact_force = {dist = "normal", mean = 4.8e4, sd = 5.0e3}
    pig.mass = {dist = "lognormal", median = 4000.0, sigma = 0.1}   # sigma of ln(value) [1]

Each run is the base scenario's TOML tables with the run's values set
(:func:`set_key`) and validated by :func:`pig_transit.config.scenario_from_data`:
a value the schema refuses fails that run only. Setting one of a table's
alternatives (``EXCLUSIVE_KEYS``: ``pig.bypass_diameter``, ``pig.target_speed``,
``pig.controller``; ``pipeline.pump``, ``pipeline.flow_schedule``) drops the
others. The random draws are the same at every grid point (common random
numbers), so grid cells differ by their grid values only. A sweep plans at
most :data:`MAX_RUNS` runs.

The runs execute on Dask (:mod:`pig_transit.sweep_run`); results and plots
are in :mod:`pig_transit.sweep_report`.
"""

from __future__ import annotations

import copy
import itertools
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pig_model.checks import check_number
from pig_model.tables import not_a_file

from .config import (
    EXCLUSIVE_KEYS,
    RUN_TIME_BOUNDS,
    TABLE_KEYS,
    ScenarioError,
    read_scenario_data,
    read_toml,
    scenario_from_data,
)

__all__ = ["SweepError", "Sweep", "load_sweep", "design", "set_key", "scenario_for", "flatten_summary",
           "value_label", "value_shown", "input_column", "input_units", "same_value", "MAX_RUNS"]

SWEEP_KEYS = ("base", "samples", "seed", "sampling", "stop_time", "step", "timeout")
SAMPLINGS = ("latin_hypercube", "monte_carlo")
DISTRIBUTIONS = {"normal": ("mean", "sd"), "uniform": ("low", "high"), "lognormal": ("median", "sigma")}
GRID_FORMS = (("values",), ("start", "stop", "num"))
GRID_DIGITS = 15
"""Significant digits a ``{start, stop, num}`` grid value is rounded to: the last-bit error of ``np.linspace``
(``0.30000000000000004``) is neither run nor shown as if it were the value meant (15 digits read back exactly)."""
DEFAULT_TIMEOUT = 600.0
"""Wall-time limit of one run unless the sweep file sets one [s]."""
MAX_RUNS = 1_000_000
"""Most runs a sweep may plan (grid points x samples), checked from the axis sizes before any array is built.

Our assumption: the plan is held whole, a dict of inputs a run, and written into ``sweep.json``, so its
memory and the file grow with the runs; and 10**6 runs of even a 1 s transit are some 12 core-days. A larger
study is several sweeps.
"""


class SweepError(ValueError):
    """A sweep file or an output folder is unusable."""


@dataclass(frozen=True)
class Sweep:
    """A validated sweep: base scenario tables, grid and random factors, run options."""

    path: Path
    base_path: Path
    base_data: dict
    grid: tuple  # ((key, (value, ...)), ...)
    random: tuple  # ((key, dist, {param: value}), ...)
    samples: int = 1
    seed: int = 0
    sampling: str = "latin_hypercube"
    stop_time: float | None = None
    step: float | None = None
    timeout: float = DEFAULT_TIMEOUT

    @property
    def keys(self) -> list[str]:
        """Every varied scenario key, grid keys first."""
        return [k for k, _ in self.grid] + [k for k, _, _ in self.random]


def _flat_factors(path: Path, table: str, data, forms: set, prefix: str = "") -> dict:
    """``{dotted key: spec table}`` from a [grid] or [random] table (dotted or quoted keys)."""
    if not isinstance(data, dict):
        raise SweepError(f"{path}: [{table}] must be a table of scenario keys, got {data!r}")
    out = {}
    for key, value in data.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict) and not forms & set(value):
            out.update(_flat_factors(path, table, value, forms, name + "."))
        elif isinstance(value, dict):
            out[name] = value
        else:
            raise SweepError(f"{path}: {table}.{name} = {value!r}: must be a table with "
                             + " or ".join("{" + ", ".join(f) + "}" for f in _forms(table)))
    return out


def _forms(table: str) -> list[tuple]:
    if table == "grid":
        return list(GRID_FORMS)
    return [("dist", *params) for params in DISTRIBUTIONS.values()]


def _number(path: Path, where: str, value, **rule):
    """``value`` checked by :func:`check_number` (``rule``: ``integer``, ``low``, ``low_open``), or
    :class:`SweepError` naming the file, the key, the value as written and what is allowed."""
    return check_number(f"{path}: {where}", value, error=SweepError, **rule)


def value_label(value) -> str:
    """A grid or input value as written in TOML: ``0.3``, ``2.0`` (a float), ``2`` (an integer), ``"water"``,
    ``true``; for answers and chart axes.

    A float is its shortest text that reads back as the same float (``repr``), so ``2.0`` stays ``2.0`` and
    ``0.25`` is not rounded; an exponent is Python's (``1e-05`` for a written ``1e-5``: the same value).
    """
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        return repr(value)
    return json.dumps(value) if isinstance(value, str) else repr(value)


def value_shown(value, unit: str) -> str:
    """:func:`value_label` with ``unit`` after a number (``0.3 m``; ``"big"``, ``true`` and a ``unit`` of ``""``
    without), as a refusal shows a value."""
    number = isinstance(value, (int, float)) and not isinstance(value, bool)
    return value_label(value) + (f" {unit}" if unit and number else "")


def input_column(key: str, unit: str) -> str:
    """The results table's column of the varied input ``key`` of unit ``unit``: ``pig.bypass_diameter [m]``,
    the bare key where the schema gives it no unit (``""``: ``pig.map``, ``pig.friction_coefficient``)."""
    return f"{key} [{unit}]" if unit else key


def same_value(a, b) -> bool:
    """Whether two input values are the same value of the same kind (``1.0`` is not ``true``, nor ``"1"``)."""
    def kind(v):
        return bool if isinstance(v, bool) else float if isinstance(v, (int, float)) else type(v)

    return kind(a) is kind(b) and a == b


def _grid_values(path: Path, key: str, spec: dict) -> tuple:
    where = f"grid.{key}"
    form = next((f for f in GRID_FORMS if set(spec) == set(f)), None)
    if form is None:
        raise SweepError(f"{path}: {where} has keys {sorted(spec)}: allowed {{values}} or {{start, stop, num}}")
    if form == ("values",):
        values = spec["values"]
        if not (isinstance(values, list) and values and all(isinstance(v, (int, float, str)) for v in values)):
            raise SweepError(f"{path}: {where}.values = {values!r}: must be a non-empty list of numbers, strings "
                             "or booleans")
        for i, v in enumerate(values):
            if isinstance(v, float):
                _number(path, f"{where}.values[{i}]", v)
        return tuple(values)  # as written: an integer stays an integer (2), a float a float (2.0)
    start = _number(path, f"{where}.start", spec["start"])
    stop = _number(path, f"{where}.stop", spec["stop"])
    num = _number(path, f"{where}.num", spec["num"], integer=True, low=1)
    if num > MAX_RUNS:
        raise SweepError(f"{path}: {where}.num = {num!r}: a sweep plans at most MAX_RUNS = {MAX_RUNS} runs")
    return tuple(float(f"{v:.{GRID_DIGITS}g}") for v in np.linspace(start, stop, num))


def _distribution(path: Path, key: str, spec: dict) -> tuple:
    where = f"random.{key}"
    dist = spec.get("dist")
    if dist not in DISTRIBUTIONS:
        raise SweepError(f"{path}: {where}.dist = {dist!r}: must be one of {', '.join(DISTRIBUTIONS)}")
    params = DISTRIBUTIONS[dist]
    if set(spec) != {"dist", *params}:
        raise SweepError(f"{path}: {where} has keys {sorted(spec)}: a {dist} factor takes dist, "
                         + ", ".join(params))
    positive = {"normal": ("sd",), "lognormal": ("sigma", "median")}.get(dist, ())
    values = {p: _number(path, f"{where}.{p}", spec[p], **({"low": 0, "low_open": True} if p in positive else {}))
              for p in params}  # floats (check_number's)
    if dist == "uniform" and not values["low"] < values["high"]:
        raise SweepError(f"{path}: {where}: low = {values['low']!r} must be < high = {values['high']!r}")
    return key, dist, values


def _base_path(path: Path, base) -> Path:
    from .config import BUNDLED_SCENARIOS

    if not isinstance(base, str):
        raise SweepError(f"{path}: sweep.base = {base!r}: must be a bundled scenario name "
                         f"({', '.join(BUNDLED_SCENARIOS)}) or a path")
    if base in BUNDLED_SCENARIOS or Path(base).is_absolute():
        return Path(base)
    return path.parent / base


def _sweep_table(path: Path, data: dict) -> dict:
    """The checked ``[sweep]`` table of a parsed sweep file."""
    for table in data:
        if table not in ("sweep", "grid", "random"):
            raise SweepError(f"{path}: unknown table [{table}]; allowed: [sweep], [grid], [random]")
    sw = data.get("sweep")
    if not isinstance(sw, dict):
        raise SweepError(f"{path}: table [sweep] is missing: it names the base scenario")
    for key in sw:
        if key not in SWEEP_KEYS:
            raise SweepError(f"{path}: unknown key sweep.{key}; allowed in [sweep]: {', '.join(SWEEP_KEYS)}")
    if "base" not in sw:
        raise SweepError(f"{path}: sweep.base is missing: a bundled scenario name or a path")
    return sw


def _factors(path: Path, data: dict) -> tuple[tuple, tuple]:
    """The ``[grid]`` and ``[random]`` factors, each key varied one way only."""
    grid = tuple((k, _grid_values(path, k, spec))
                 for k, spec in _flat_factors(path, "grid", data.get("grid", {}), {"values", "start"}).items())
    random = tuple(_distribution(path, k, spec)
                   for k, spec in _flat_factors(path, "random", data.get("random", {}), {"dist"}).items())
    both = {k for k, _ in grid} & {k for k, _, _ in random}
    if both:
        raise SweepError(f"{path}: {sorted(both)[0]} is both in [grid] and in [random]: vary a key one way")
    if not grid and not random:
        raise SweepError(f"{path}: nothing varies: give scenario keys in [grid] or [random]")
    return grid, random


def _sampling(path: Path, sw: dict, random: tuple) -> dict:
    """``samples``, ``seed``, ``sampling`` and the optional run settings of ``[sweep]``."""
    out = {k: _number(path, f"sweep.{k}", sw[k], unit="s", **RUN_TIME_BOUNDS)
           for k in ("stop_time", "step", "timeout") if k in sw}
    out["samples"] = _number(path, "sweep.samples", sw.get("samples", 1), integer=True, low=1)
    if out["samples"] > 1 and not random:
        raise SweepError(f"{path}: sweep.samples = {out['samples']}: without [random] factors every sample is "
                         "the same run")
    out["sampling"] = sw.get("sampling", "latin_hypercube")
    if out["sampling"] not in SAMPLINGS:
        raise SweepError(f"{path}: sweep.sampling = {out['sampling']!r}: must be one of {', '.join(SAMPLINGS)}")
    out["seed"] = _number(path, "sweep.seed", sw.get("seed", 0), integer=True, low=0)
    return out


def _check_run_count(path: Path, grid: tuple, samples: int) -> None:
    """Refuse a sweep planning more than :data:`MAX_RUNS` runs, from the axis sizes (no array is built)."""
    sizes = [(f"grid.{k}", len(v)) for k, v in grid] + [("sweep.samples", samples)]
    total = math.prod(n for _, n in sizes)
    if total > MAX_RUNS:
        raise SweepError(f"{path}: the sweep plans {total} runs ("
                         + " x ".join(f"{n} of {where}" for where, n in sizes if n > 1)
                         + f"): at most MAX_RUNS = {MAX_RUNS} runs; split the study into several sweeps")


def load_sweep(path: str | Path) -> Sweep:
    """Read and check a sweep file (see the module docstring for the schema).

    Raises
    ------
    SweepError
        Naming the file, the key, the value and what is allowed.
    """
    path = Path(path)
    why = not_a_file(path)
    if why:
        raise SweepError(f"sweep file {path}: {why}")
    try:
        data = read_toml(path)  # the scenario files' size and nesting limits
    except ScenarioError as exc:
        raise SweepError(str(exc)) from exc
    sw = _sweep_table(path, data)
    try:
        base_path, base_data = read_scenario_data(_base_path(path, sw["base"]))
    except ScenarioError as exc:
        raise SweepError(f"{path}: sweep.base: {exc}") from exc
    grid, random = _factors(path, data)
    sampling = _sampling(path, sw, random)
    _check_run_count(path, grid, sampling["samples"])
    sweep = Sweep(path=path, base_path=base_path, base_data=base_data, grid=grid, random=random, **sampling)
    _check_keys(sweep)
    try:
        base = scenario_from_data(base_path, base_data)
    except ScenarioError as exc:
        raise SweepError(f"{path}: sweep.base: {exc}") from None
    _check_times(sweep, base)
    return sweep


def sweep_time_names(path) -> tuple[str, str]:
    """How a refusal names the step and stop time of the sweep file ``path``: ``("<file>: sweep.step", ...)``."""
    return f"{path}: sweep.step", f"{path}: sweep.stop_time"


def _check_times(sweep: Sweep, base) -> None:
    """Refuse a sweep every run of which would be refused for its times, as each run checks them
    (:func:`~pig_transit.master.checked_times`): where one is the sweep's own (``sweep.step``, ``sweep.stop_time``)
    and the other the sweep's or the base scenario's, not drawn by a factor (a drawn one is checked as each run
    starts: ``sweep_run._run_times``)."""
    from .master import checked_times

    own = {"run.step": sweep.step, "run.stop_time": sweep.stop_time}
    if all(v is None for v in own.values()) or any(v is None and k in sweep.keys for k, v in own.items()):
        return  # the base scenario's own (checked when it was read), or one drawn per run
    try:
        checked_times(base, sweep.step, sweep.stop_time, sweep_time_names(sweep.path))
    except ScenarioError as exc:
        raise SweepError(str(exc)) from None


def _check_keys(sweep: Sweep) -> None:
    """Refuse a factor that is not a key of the scenario schema (``TABLE_KEYS``), or names a table."""
    tables = {k: "grid" for k, _ in sweep.grid} | {k: "random" for k, _, _ in sweep.random}
    for key, table in tables.items():
        parent, _, leaf = key.rpartition(".")
        where = f"{sweep.path}: {table}.{key}: not a scenario key"
        if parent not in TABLE_KEYS:
            raise SweepError(f"{where}; scenario tables: " + ", ".join(f"[{t}]" for t in TABLE_KEYS if t))
        if leaf not in TABLE_KEYS[parent]:
            raise SweepError(f"{where}; allowed in [{parent or 'top level'}]: {', '.join(TABLE_KEYS[parent])}")
        if key in TABLE_KEYS:
            raise SweepError(f"{sweep.path}: {table}.{key} is a table: vary the keys inside it "
                             f"({', '.join(TABLE_KEYS[key])})")


def set_key(data: dict, key: str, value) -> dict:
    """Set the dotted scenario ``key`` in the parsed tables ``data`` (in place; returns ``data``).

    Missing tables on the way are created; setting one of a table's ``EXCLUSIVE_KEYS`` drops the others.
    """
    parts = key.split(".")
    node = data
    for i, name in enumerate(parts):
        table = ".".join(parts[:i])
        for other in EXCLUSIVE_KEYS.get(table, ()) if name in EXCLUSIVE_KEYS.get(table, ()) else ():
            if other != name:
                node.pop(other, None)
        if i < len(parts) - 1:
            node = node.setdefault(name, {})
    node[parts[-1]] = value
    return data


def scenario_for(base_path: Path, base_data: dict, inputs: dict):
    """The validated scenario of one run: the base tables with ``inputs`` (dotted key -> value) set."""
    data = copy.deepcopy(base_data)
    for key, value in inputs.items():
        set_key(data, key, value)
    try:
        return scenario_from_data(Path(base_path), data)
    except ScenarioError as exc:  # the base file is named, but the value may be the sweep's: say so
        drawn = [key for key in inputs if f"{key} =" in str(exc)]
        if not drawn:
            raise
        raise ScenarioError(f"{exc} (the value of {', '.join(drawn)} this sweep run drew)") from None


def input_units(base_path: Path, base_data: dict, inputs: dict) -> dict[str, str]:
    """The unit the scenario schema gives each key of the run ``inputs`` (``"m"``; ``""``: none, or not a number).

    Read from the schema itself (:func:`_units_read`): the base tables with the ``inputs`` set, then with each
    key alone, are validated, and the unit with which the schema reads a key as a number is the key's (a value it
    refuses still names it, as the refusal does: ``pig.bypass_diameter = 1.5 m``). A key read as text
    (``pig.map``) or as a list, one the schema gives no unit (``pig.friction_coefficient``) and one the validation
    never reaches (another key refused first) have ``""``.
    """
    units: dict[str, str] = {}
    for trial in (inputs, *({key: value} for key, value in inputs.items())):
        for key, unit in _units_read(base_path, base_data, trial).items():
            units.setdefault(key, unit)
        if all(key in units for key in inputs):  # read by the first validation, as a rule
            break
    return {key: units.get(key, "") for key in inputs}


def _units_read(base_path: Path, base_data: dict, inputs: dict) -> dict[str, str]:
    """``{dotted key: unit}`` of every key the scenario schema reads as a number validating the base tables with
    ``inputs`` set (:func:`~pig_transit.config.units_read`: its reader's own ``unit``, not a copy of it)."""
    from .config import units_read

    data = copy.deepcopy(base_data)
    for key, value in inputs.items():
        set_key(data, key, value)
    return units_read(Path(base_path), data)


def _ppf(dist: str, p: dict, u: np.ndarray) -> np.ndarray:
    """Values of a distribution at the probabilities ``u`` in (0, 1)."""
    from scipy.stats import norm

    if dist == "normal":
        return norm.ppf(u, loc=p["mean"], scale=p["sd"])
    if dist == "uniform":
        return p["low"] + (p["high"] - p["low"]) * u
    return p["median"] * np.exp(p["sigma"] * norm.ppf(u))


def _draws(sweep: Sweep) -> np.ndarray:
    """``samples x len(random)`` values of the random factors, seeded."""
    n = len(sweep.random)
    rng = np.random.default_rng(sweep.seed)
    if n == 0:
        return np.empty((sweep.samples, 0))
    if sweep.sampling == "latin_hypercube":
        from scipy.stats import qmc

        u = qmc.LatinHypercube(d=n, rng=rng).random(sweep.samples)
    else:
        u = rng.random((sweep.samples, n))
    return np.column_stack([_ppf(d, p, u[:, j]) for j, (_, d, p) in enumerate(sweep.random)])


def design(sweep: Sweep) -> list[dict]:
    """The inputs of every run, in run order: grid points (first key slowest), the samples at each."""
    draws = _draws(sweep)
    keys = [k for k, _ in sweep.grid]
    rkeys = [k for k, _, _ in sweep.random]
    runs = []
    for point in itertools.product(*(values for _, values in sweep.grid)):
        for s in range(sweep.samples):
            inputs = dict(zip(keys, point, strict=True))
            inputs.update({k: float(v) for k, v in zip(rkeys, draws[s], strict=True)})
            runs.append(inputs)
    return runs


def flatten_summary(summary: dict, prefix: str = "") -> dict:
    """The numbers of a run summary as one flat ``{name: value}``, whatever its keys are called.

    Numbers (an integer, a count, as an integer) and booleans are kept, ``None`` becomes NaN, nested tables join
    their keys with ``.``, lists of numbers become ``name[i]``, other lists
    (empty ones too) ``name.count [1]``; strings are dropped. A key's unit
    stays last: ``speed_window [m/s]`` gives ``speed_window[0] [m/s]``, and
    the count of ``stall_durations [s]`` is ``stall_durations.count [1]``.
    """
    out = {}
    for key, value in summary.items():
        name = f"{prefix}{key}"
        base, unit = name.split(" [", 1) if name.endswith("]") and " [" in name else (name, None)
        if isinstance(value, (bool, int)):  # a count stays an integer (steps [1], schema_version)
            out[name] = value
        elif isinstance(value, float):
            out[name] = float(value)
        elif value is None:
            out[name] = math.nan
        elif isinstance(value, dict):
            out.update(flatten_summary(value, name + "."))
        elif isinstance(value, (list, tuple)):
            if value and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value):
                out.update({f"{base}[{i}]" + (f" [{unit}" if unit else ""): v if isinstance(v, int) else float(v)
                            for i, v in enumerate(value)})
            else:
                out[f"{base}.count [1]"] = len(value)
    return out
