"""A sweep's results from its output folder: the results table, the statistics, the plots, the answer.

Works on ``sweep.json`` and ``runs.jsonl`` only (:class:`~pig_transit.sweep_run.RunStore`), so
``pig-transit sweep --report DIR`` redraws everything without running. The
summary figures are found by the start of their names (``arrival_time``,
``max_speed``, ``fraction_in_speed_window``, ``stalls`` or ``stall_events``), so a unit
written differently in a summary key does not break the report.
"""

from __future__ import annotations

import csv
import math
import warnings
from pathlib import Path

import numpy as np

from .outputs import atomic_file
from .sweep import input_column, same_value, value_label, value_shown
from .sweep_run import FAILED_STATUSES, TRANSIT_STATUSES, RunStore

_NO_TRANSIT = ", ".join(s for s in FAILED_STATUSES if s not in TRANSIT_STATUSES)

__all__ = ["results_table", "write_results", "redraw", "answer", "find_column", "no_transit", "IN_WINDOW",
           "SWEEP_PLOTS", "RANKED_RUNS"]

IN_WINDOW = 0.99
"""Share of its time in the speed window [1] from which a run counts as kept in the window."""
SWEEP_PLOTS = {"speed_envelope": "speed_envelope.png", "arrival_times": "arrival_times.png",
               "grid_map": "grid_map.png", "sensitivity": "sensitivity.png"}
"""Every chart a sweep's report may draw: its file in the output folder (``pig-transit sweep`` removes those a
report did not draw, as ``pig-transit run`` does its own)."""
TARGETS = (("max_speed", "peak speed"), ("arrival_time", "arrival time"))
"""Summary figures of the sensitivity chart: (start of the summary key, label)."""
RANKED_RUNS = 3
"""Fewest runs with a factor's value and a figure (among which both vary) for their rank correlation."""


def find_column(columns, *starts: str) -> str | None:
    """The first column named with one of ``starts``, at the top level or else after a ``.`` (nested summary).

    Summary keys may carry their unit in any form (``arrival_time_s``, ``arrival_time [s]``).
    """
    for top in (True, False):
        for start in starts:
            for c in columns:
                if (c if top else c.rpartition(".")[2]).startswith(start):
                    return c
    return None


def _records(store: RunStore) -> tuple[dict, list[dict]]:
    meta = store.meta()
    return meta, [r for _, r in sorted(store.records(len(meta["plan"])).items())]


def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _one_kind(values: list) -> list:
    """A column as one type for the table: kept if its values (``None`` aside) are all numbers, all strings or
    all booleans; else every value as written in TOML (:func:`value_label`), e.g. ``0.3``, ``"big"``, ``true``."""
    kinds = {"number" if _is_number(v) else type(v).__name__ for v in values if v is not None}
    if len(kinds) <= 1:
        return values
    return [None if v is None else value_label(v) for v in values]


def numeric_factor(meta: dict, key: str) -> bool:
    """Whether the varied input ``key`` takes numbers only (a random factor always does)."""
    grid = dict((k, v) for k, v in meta["grid"])
    return key not in grid or all(_is_number(v) for v in grid[key])


def _columns(meta: dict) -> dict[str, str]:
    """``{varied input: its column in the results table}``, with the unit the schema gives it
    (:func:`~pig_transit.sweep.input_column`: ``pig.bypass_diameter [m]``, ``pig.map``)."""
    units = meta["input_units"]
    return {k: input_column(k, units.get(k, "")) for k in (meta["plan"][0] if meta["plan"] else ())}


def results_table(meta: dict, records: list[dict]) -> dict[str, list]:
    """One row per run: run, status, reason, every varied input (its unit last where the schema gives it one,
    ``pig.bypass_diameter [m]``), every summary figure (units last, ``name [unit]``:
    :func:`~pig_transit.sweep.flatten_summary`; counts as integers), ``run_wall_time [s]``, worker."""
    summary = []
    for r in records:
        summary += [k for k in r["summary"] if k not in summary]
    cols = {"run": [r["run"] for r in records], "status": [r["status"] for r in records],
            "reason": [r["reason"] for r in records]}
    cols |= {column: [r["inputs"].get(k) for r in records] for k, column in _columns(meta).items()}
    cols |= {k: [r["summary"].get(k) for r in records] for k in summary}
    cols |= {k: [r.get(k) for r in records] for k in ("run_wall_time [s]", "worker")}
    return {k: _one_kind(v) for k, v in cols.items()}


def write_results(folder: Path, table: dict[str, list]) -> Path:
    """``results.parquet`` (pyarrow) or ``results.csv`` (without it), written atomically."""
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        path = folder / "results.csv"
        with atomic_file(path) as fh:
            w = csv.writer(fh, lineterminator="\n")
            w.writerow(list(table))
            w.writerows(zip(*table.values(), strict=True))
        return path
    path = folder / "results.parquet"
    with atomic_file(path, "wb") as fh:
        pq.write_table(pa.table(table), fh)
    return path


def _numbers(table: dict, key: str | None) -> np.ndarray:
    """A column as floats (NaN for ``None`` and for a value that is not a number)."""
    if key is None:
        return np.full(len(table["run"]), math.nan)
    return np.array([float(v) if isinstance(v, (int, float)) else math.nan for v in table[key]])


def _rows(column: list, value) -> np.ndarray:
    """The rows whose ``column`` holds ``value`` (:func:`same_value`: ``1.0`` is not ``true``)."""
    return np.array([same_value(c, value) for c in column], dtype=bool)


def _run_facts(table: dict) -> dict[str, np.ndarray]:
    """Per run: share in window, stalled at all, arrival time [s], peak speed [m/s] (NaN for a failed run)."""
    status = np.array(table["status"])
    done = np.isin(status, TRANSIT_STATUSES)
    stalls = _numbers(table, find_column(table, "stall_events", "stalls"))
    stalled = (status == "stalled") | (np.nan_to_num(stalls) > 0)
    return {"fraction": np.where(done, _numbers(table, find_column(table, "fraction_in_speed_window")), math.nan),
            "stalled": np.where(done, stalled.astype(float), math.nan),
            "arrival_time": _numbers(table, find_column(table, "arrival_time")),
            "max_speed": _numbers(table, find_column(table, "max_speed")), "done": done}


def _grid_maps(meta: dict, records: list[dict], facts: dict):
    """Share kept in the window and stall probability over the first two grid factors, named by their columns
    (None if fewer)."""
    if len(meta["grid"]) < 2:
        return None
    (xk, xv), (yk, yv) = meta["grid"][:2]
    inputs = [r["inputs"] for r in records]
    kept, stall = np.full((len(yv), len(xv)), math.nan), np.full((len(yv), len(xv)), math.nan)
    for j, b in enumerate(yv):
        for i, a in enumerate(xv):
            cell = _rows([p.get(xk) for p in inputs], a) & _rows([p.get(yk) for p in inputs], b) & facts["done"]
            if cell.any():
                kept[j, i] = np.mean(facts["fraction"][cell] >= IN_WINDOW)
                stall[j, i] = np.mean(facts["stalled"][cell])
    columns = _columns(meta)
    return columns[xk], xv, columns[yk], yv, kept, stall


def _sensitivity(meta: dict, table: dict, facts: dict):
    """Spearman rank correlation of each varied factor of numbers (by its column, with its unit) with the peak
    speed and the arrival time: NaN with fewer than :data:`RANKED_RUNS` runs having both, or either constant."""
    from scipy.stats import spearmanr

    columns = _columns(meta)
    factors = [columns[k] for k, v in meta["grid"] if len(v) > 1 and numeric_factor(meta, k)]
    factors += [columns[r[0]] for r in meta["random"]]
    rho = np.full((len(factors), len(TARGETS)), math.nan)
    for i, column in enumerate(factors):
        x = _numbers(table, column)
        for j, (name, _) in enumerate(TARGETS):
            y = facts[name]
            ok = np.isfinite(x) & np.isfinite(y)
            if ok.sum() >= RANKED_RUNS and np.ptp(x[ok]) > 0 and np.ptp(y[ok]) > 0:
                rho[i, j] = spearmanr(x[ok], y[ok]).statistic
    return factors, rho


def _envelope(meta: dict, records: list[dict]):
    stations = meta["stations [m]"]
    rows = [env for env in (r.get("envelope [m/s]") for r in records) if env and len(env) == len(stations)]
    env = np.array([[math.nan if v is None else v for v in row] for row in rows], dtype=float)
    if not len(env):
        return None
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # a station no run reached stays NaN
        p5, p50, p95 = np.nanpercentile(env, [5, 50, 95], axis=0)
    return np.array(stations), p5, p50, p95, len(rows)


def _worst(shares: np.ndarray) -> str:
    """The least of the shares of their time in the window [1] of some transits, in words (``-`` if none)."""
    known = shares[np.isfinite(shares)]
    if len(shares) and not len(known):  # transits without the figure (a summary of NaN): not "nan %"
        return "- (no transit's share known) of the time in the window"
    return (f"{100 * np.min(known):.1f} %" if len(known) else "-") + " of the time in the window"


def _peak(speeds: np.ndarray) -> str:
    """The highest of the peak speeds [m/s] of some transits, in words (``-`` if none is known)."""
    speeds = speeds[np.isfinite(speeds)]
    return f"peak speed {np.max(speeds):.2f} m/s" if len(speeds) else "peak speed -"


def answer(meta: dict, table: dict, records: list[dict]) -> str:
    """The sweep's answer in words: per value of the first grid factor (with its unit), the runs kept in the
    window, the stalls, the least share of the time in the window and the highest peak speed of its transits.

    ``records`` are the run records of ``table``'s rows (their inputs as recorded, whatever their kind).
    """
    facts = _run_facts(table)
    status = np.array(table["status"])
    lines = [f"{len(status)} runs of {len(meta['plan'])}: " + ", ".join(
        f"{n} {s}" for s, n in zip(*np.unique(status, return_counts=True), strict=True))]
    if not meta["grid"]:
        return "\n".join(lines)
    key, values = meta["grid"][0]
    unit = meta["input_units"].get(key, "")
    column = [r["inputs"].get(key) for r in records]
    lines.append(f"kept in the window = at least {100 * IN_WINDOW:g} % of the transit time inside "
                 f"{meta['speed_window [m/s]'][0]}-{meta['speed_window [m/s]'][1]} m/s; over every other factor:")
    good, open_values = [], []
    for v in values:
        rows = _rows(column, v)
        done = rows & facts["done"]
        kept = int(np.sum(facts["fraction"][done] >= IN_WINDOW))
        stalls = int(np.nansum(facts["stalled"][done]))
        failed = int(np.sum(rows & np.isin(status, FAILED_STATUSES) & ~done))
        planned = int(np.sum(_rows([p.get(key) for p in meta["plan"]], v)))
        missing = planned - int(np.sum(rows))
        lines.append(f"  {key} = {value_shown(v, unit)}: {kept}/{planned} runs kept in the window, {stalls} "
                     f"stalled, {failed} failed without a transit ({_NO_TRANSIT})"
                     + (f", {missing} not run yet" if missing else "")
                     + f"; worst {_worst(facts['fraction'][done])}; {_peak(facts['max_speed'][done])}")
        if kept == planned:
            good.append(value_shown(v, unit))
        elif missing and kept + missing == planned:
            open_values.append(value_shown(v, unit))
    lines.append(f"{key} keeping every run in the window: " + (", ".join(good) if good else "none")
                 + (f" so far; undecided (runs missing, every one done so far kept): {', '.join(open_values)}"
                    if open_values else ""))
    timed_out = int(np.sum(status == "timeout"))
    if timed_out:
        lines.append(f"{timed_out} runs timed out: run the sweep again with the same --out (and a larger "
                     "sweep.timeout if need be) to redo them")
    if len(status) < len(meta["plan"]):
        lines.append(f"partial sweep: {len(meta['plan']) - len(status)} of {len(meta['plan'])} runs not run yet; "
                     "run the sweep again with the same --out to complete it")
    return "\n".join(lines)


def redraw(folder: str | Path | RunStore, *, plots: bool = True, notes: list | None = None) -> list[Path]:
    """Write the results table, ``answer.txt`` and (with ``plots``) the charts of the sweep in ``folder``.

    Parameters
    ----------
    folder : path or RunStore
        The sweep's output folder, or a store of it (:meth:`RunStore.of`: the sweep's own store does not
        repeat its warnings about damaged ``runs.jsonl`` lines).
    plots : bool
        Draw the charts too.
    notes : list, optional
        Gets a line per chart left out or shown in part (a factor of text values has no rank correlation).

    Returns
    -------
    list of Path
        The files written.
    """
    from .sweep import SweepError

    store = RunStore.of(folder)
    folder = store.folder
    meta, records = _records(store)
    if not records:
        raise SweepError(f"{folder}: no runs recorded yet")
    table = results_table(meta, records)
    written = [write_results(folder, table)]
    with atomic_file(folder / "answer.txt") as fh:  # last of the two: an answer goes with its table
        fh.write(answer(meta, table, records) + "\n")
    written.append(folder / "answer.txt")
    if plots:
        written += _charts(folder, meta, records, table, [] if notes is None else notes)
    return written


def _charts(folder: Path, meta: dict, records: list[dict], table: dict, notes: list) -> list[Path]:
    """The charts of :data:`SWEEP_PLOTS` that have something to show, a note in ``notes`` for each left out."""
    from . import sweep_plotting as sp

    facts = _run_facts(table)
    title = f"sweep {Path(meta['sweep']).stem} of {Path(meta['base_path']).stem}"
    out = []
    env = _envelope(meta, records)
    if env is None:
        notes.append(f"{SWEEP_PLOTS['speed_envelope']}: no run has a speed along the line (none had a transit), "
                     "chart not drawn")
    else:
        prof = meta["profile"]
        out.append(sp.envelope_chart(*env[:4], meta["speed_window [m/s]"], prof["distance [m]"], prof["elevation [m]"],
                                     env[4], title, folder / SWEEP_PLOTS["speed_envelope"]))
    t = facts["arrival_time"]
    if np.isfinite(t).any():
        out.append(sp.arrival_chart(t[np.isfinite(t)], int(np.sum(~np.isfinite(t))), title,
                                    folder / SWEEP_PLOTS["arrival_times"]))
    else:
        notes.append(f"{SWEEP_PLOTS['arrival_times']}: no run arrived, chart not drawn")
    out += _grid_map(folder, meta, records, facts, title, notes)
    out += _sensitivity_chart(folder, meta, table, facts, title, notes)
    return out


def _grid_map(folder: Path, meta: dict, records: list[dict], facts: dict, title: str, notes: list) -> list[Path]:
    """``[grid_map.png]`` for two grid factors or more, ``[]`` with a note if no run had a transit."""
    from . import sweep_plotting as sp

    maps = _grid_maps(meta, records, facts)
    if maps is None:
        return []
    if not facts["done"].any():
        notes.append(f"{SWEEP_PLOTS['grid_map']}: no run had a transit, chart not drawn")
        return []
    return [sp.grid_map_chart(*maps, f"{title} (kept = >= {100 * IN_WINDOW:g} % of the time in the window)",
                              folder / SWEEP_PLOTS["grid_map"])]


def _sensitivity_chart(folder: Path, meta: dict, table: dict, facts: dict, title: str, notes: list) -> list[Path]:
    """``[sensitivity.png]`` if some factor has a rank correlation, else ``[]``; a note for what is left out."""
    from . import sweep_plotting as sp

    name = SWEEP_PLOTS["sensitivity"]
    factors, rho = _sensitivity(meta, table, facts)
    text = [k for k, v in meta["grid"] if len(v) > 1 and not numeric_factor(meta, k)]
    if text:
        notes.append(f"{name}: {', '.join(text)} left out (values not all numbers: no rank correlation)"
                     + ("" if factors else "; no factor left, chart not drawn"))
    flat = not factors or np.isnan(rho).all()
    if factors and flat:
        notes.append(f"{name}: no factor has a rank correlation with {' or '.join(label for _, label in TARGETS)} "
                     f"(it takes {RANKED_RUNS} runs with the figure, the factor and the figure varying among "
                     "them), chart not drawn")
    if flat:
        return []
    return [sp.sensitivity_chart(factors, rho, [label for _, label in TARGETS], title, folder / name)]


def no_transit(folder: str | Path | RunStore) -> str | None:
    """Why the sweep in ``folder`` has nothing to show, if no run recorded there had a transit (every one
    refused, failed or timed out: :data:`~pig_transit.sweep_run.TRANSIT_STATUSES`); ``None`` if some run had one.

    The one line ``pig-transit sweep`` ends with, exit status 2, as ``pig-transit run`` of one of those runs would.
    """
    store = RunStore.of(folder)
    status = [r["status"] for r in _records(store)[1]]
    if any(s in TRANSIT_STATUSES for s in status):
        return None
    if not status:
        return f"no run is recorded in {store.folder}: nothing to chart"
    counts = ", ".join(f"{status.count(s)} {s}" for s in sorted(set(status)))
    return (f"no run of the {len(status)} recorded in {store.folder} had a transit ({counts}): nothing to chart; "
            "each run's reason is in runs.jsonl and the results table")
