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
from .sweep import same_value, value_label
from .sweep_run import FAILED_STATUSES, TRANSIT_STATUSES, RunStore

_NO_TRANSIT = ", ".join(s for s in FAILED_STATUSES if s not in TRANSIT_STATUSES)

__all__ = ["results_table", "write_results", "redraw", "answer", "find_column", "IN_WINDOW", "SWEEP_PLOTS"]

IN_WINDOW = 0.99
"""Share of its time in the speed window [1] from which a run counts as kept in the window."""
SWEEP_PLOTS = {"speed_envelope": "speed_envelope.png", "arrival_times": "arrival_times.png",
               "grid_map": "grid_map.png", "sensitivity": "sensitivity.png"}
"""Every chart a sweep's report may draw: its file in the output folder (``pig-transit sweep`` removes those a
report did not draw, as ``pig-transit run`` does its own)."""
TARGETS = (("max_speed", "peak speed"), ("arrival_time", "arrival time"))
"""Summary figures of the sensitivity chart: (start of the summary key, label)."""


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


def results_table(meta: dict, records: list[dict]) -> dict[str, list]:
    """One row per run: run, status, reason, every varied input, every summary figure (units last, ``name [unit]``:
    :func:`~pig_transit.sweep.flatten_summary`), ``run_wall_time [s]``, worker."""
    inputs = list(meta["plan"][0]) if meta["plan"] else []
    summary = []
    for r in records:
        summary += [k for k in r["summary"] if k not in summary]
    cols = {"run": [r["run"] for r in records], "status": [r["status"] for r in records],
            "reason": [r["reason"] for r in records]}
    cols |= {k: [r["inputs"].get(k) for r in records] for k in inputs}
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
    """Share kept in the window and stall probability over the first two grid factors (None if fewer)."""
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
    return xk, xv, yk, yv, kept, stall


def _sensitivity(meta: dict, table: dict, facts: dict):
    """Spearman rank correlation of each varied factor of numbers with the peak speed and the arrival time."""
    from scipy.stats import spearmanr

    factors = [k for k, v in meta["grid"] if len(v) > 1 and numeric_factor(meta, k)] + [r[0] for r in meta["random"]]
    rho = np.full((len(factors), len(TARGETS)), math.nan)
    for i, key in enumerate(factors):
        x = _numbers(table, key)
        for j, (name, _) in enumerate(TARGETS):
            y = facts[name]
            ok = np.isfinite(x) & np.isfinite(y)
            if ok.sum() > 2 and np.ptp(x[ok]) > 0 and np.ptp(y[ok]) > 0:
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


def answer(meta: dict, table: dict, records: list[dict]) -> str:
    """The sweep's answer in words: per value of the first grid factor, the runs kept in the window and stalls.

    ``records`` are the run records of ``table``'s rows (their inputs as recorded, whatever their kind).
    """
    facts = _run_facts(table)
    status = np.array(table["status"])
    lines = [f"{len(status)} runs of {len(meta['plan'])}: " + ", ".join(
        f"{n} {s}" for s, n in zip(*np.unique(status, return_counts=True), strict=True))]
    if not meta["grid"]:
        return "\n".join(lines)
    key, values = meta["grid"][0]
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
        shares = facts["fraction"][done]
        shares = shares[np.isfinite(shares)]
        worst = (f"{100 * np.min(shares):.1f} %" if len(shares) else "-") + " of the time in the window"
        if done.any() and not len(shares):  # transits without the figure (a summary of NaN): not "nan %"
            worst = "- (no transit's share known) of the time in the window"
        lines.append(f"  {key} = {value_label(v)}: {kept}/{planned} runs kept in the window, {stalls} stalled, "
                     f"{failed} failed without a transit ({_NO_TRANSIT})"
                     + (f", {missing} not run yet" if missing else "") + f"; worst {worst}")
        if kept == planned:
            good.append(value_label(v))
        elif missing and kept + missing == planned:
            open_values.append(value_label(v))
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
    from . import sweep_plotting as sp

    facts = _run_facts(table)
    title = f"sweep {Path(meta['sweep']).stem} of {Path(meta['base_path']).stem}"
    out = []
    env = _envelope(meta, records)
    if env is not None:
        prof = meta["profile"]
        out.append(sp.envelope_chart(*env[:4], meta["speed_window [m/s]"], prof["distance [m]"], prof["elevation [m]"],
                                     env[4], title, folder / SWEEP_PLOTS["speed_envelope"]))
    t = facts["arrival_time"]
    out.append(sp.arrival_chart(t[np.isfinite(t)], int(np.sum(~np.isfinite(t))), title,
                                folder / SWEEP_PLOTS["arrival_times"]))
    maps = _grid_maps(meta, records, facts)
    if maps is not None:
        out.append(sp.grid_map_chart(*maps, f"{title} (kept = >= {100 * IN_WINDOW:g} % of the time in the window)",
                                     folder / SWEEP_PLOTS["grid_map"]))
    factors, rho = _sensitivity(meta, table, facts)
    text = [k for k, v in meta["grid"] if len(v) > 1 and not numeric_factor(meta, k)]
    if text:
        notes.append(f"sensitivity.png: {', '.join(text)} left out (values not all numbers: no rank correlation)"
                     + ("" if factors else "; no factor left, chart not drawn"))
    if factors:
        out.append(sp.sensitivity_chart(factors, rho, [label for _, label in TARGETS], title,
                                        folder / SWEEP_PLOTS["sensitivity"]))
    return out
