"""Outputs of a transit run: ``trace.csv``, ``summary.json`` and the printed summary."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np

from .master import TRACE_COLUMNS, TransitResult

__all__ = ["summarise", "write_trace", "write_summary", "format_summary"]


def summarise(result: TransitResult) -> dict:
    """The run's figures (SI units, in the key names).

    ``mean_speed_m_s`` is distance over elapsed time; ``min``/``max`` speeds
    and ``fraction_in_speed_window`` are over the samples after launch up to
    arrival; a stall event is each time the PIG becomes stuck after having
    moved, with its time and position.
    """
    tr = result.trace
    t, x, v, stuck = tr["time"], tr["position"], tr["speed"], tr["stuck"]
    t_end = result.arrival_time if result.arrived else float(t[-1])
    end = len(v) - 1 if result.arrived else len(v)  # the arrival sample is at rest in the receiver
    moving = v[1:end] if end > 1 else v[:1]
    lo, hi = result.scenario.run.speed_window
    # time-weighted share of samples inside the window (each sample stands for the step before it)
    dt = np.diff(t)[:len(moving)]
    inside = (moving >= lo) & (moving <= hi)
    fraction = float(np.sum(dt * inside) / np.sum(dt)) if len(dt) else float("nan")
    events = []
    has_moved = False
    for k in range(1, len(t)):
        if v[k - 1] != 0.0 or x[k] != x[0]:
            has_moved = True
        if has_moved and stuck[k] and not stuck[k - 1]:
            events.append({"time_s": float(t[k]), "position_m": float(x[k])})
    distance = float(x[-1] - x[0])
    return {
        "scenario": result.scenario.name,
        "arrived": bool(result.arrived),
        "arrival_time_s": float(result.arrival_time) if result.arrived else None,
        "distance_m": distance,
        "line_length_m": float(result.line_length),
        "elapsed_time_s": float(t_end),
        "mean_speed_m_s": distance / t_end if t_end > 0 else 0.0,
        "min_speed_m_s": float(np.min(moving)),
        "max_speed_m_s": float(np.max(moving)),
        "speed_window_m_s": [lo, hi],
        "fraction_in_speed_window": fraction,
        "stall_events": events,
        "max_pressure_drop_pa": float(np.max(tr["pressure_drop"])),
        "initial_bypass_diameter_m": float(result.initial_bypass_diameter),
        "communication_step_s": result.step,
        "steps": len(t) - 1,
        "wall_time_s": float(result.wall_time),
    }


def write_trace(result: TransitResult, path: str | Path) -> Path:
    """Write the trace as CSV with ``name [unit]`` headers."""
    path = Path(path)
    names = [n for n, _ in TRACE_COLUMNS]
    cols = [result.trace[n] for n in names]
    with path.open("w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow([f"{n} [{u}]" for n, u in TRACE_COLUMNS])
        for row in zip(*cols, strict=True):
            w.writerow([f"{v:.10g}" for v in row])
    return path


def write_summary(summary: dict, path: str | Path) -> Path:
    """Write the summary as JSON (no NaN: missing values are null)."""
    path = Path(path)
    clean = {k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in summary.items()}
    path.write_text(json.dumps(clean, indent=2) + "\n", encoding="utf-8")
    return path


def format_summary(s: dict) -> str:
    """A short human-readable summary."""
    lines = [f"scenario {s['scenario']}: "
             + (f"arrived after {s['arrival_time_s']:.0f} s ({s['arrival_time_s'] / 3600:.2f} h)"
                if s["arrived"] else f"not arrived by {s['elapsed_time_s']:.0f} s")
             + f", {s['distance_m'] / 1000:.3f} of {s['line_length_m'] / 1000:.3f} km",
             f"  bypass diameter {s['initial_bypass_diameter_m']:.4f} m (at launch)",
             f"  speed: mean {s['mean_speed_m_s']:.3f}, min {s['min_speed_m_s']:.3f}, "
             f"max {s['max_speed_m_s']:.3f} m/s; {100 * s['fraction_in_speed_window']:.1f} % of the time "
             f"in the window {s['speed_window_m_s'][0]}-{s['speed_window_m_s'][1]} m/s",
             f"  stalls: {len(s['stall_events'])}"
             + "".join(f"; at t = {e['time_s']:.0f} s, x = {e['position_m']:.0f} m" for e in s["stall_events"][:5]),
             f"  max pressure drop across the PIG {s['max_pressure_drop_pa'] / 1e3:.1f} kPa",
             f"  {s['steps']} steps of {s['communication_step_s']} s in {s['wall_time_s']:.2f} s wall time"]
    return "\n".join(lines)
