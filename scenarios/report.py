"""Outputs of a transit run: the summary figures, ``trace.csv``, ``summary.json`` and the printed summary.

The summary (:func:`summarise`) is a JSON-serialisable dict whose keys carry
their units like the trace's CSV headers (``"arrival_time [s]"``), with
``"schema"`` and ``"schema_version"`` first. It separates the launch from
the run:

* **launch**: from t = 0 until the PIG first reaches
  :data:`LAUNCH_FRACTION` of the steady speed at the launch conditions; its
  peak acceleration and peak pressure drop are reported there, never as
  the run's maxima (a PIG launched from rest into full flow meets the whole
  flow at once: that spike is the scenario's assumption, not the transit);
* **run after launch**: every ``min``/``max`` figure and the share of time
  in the speed window are over the samples after the launch, up to arrival;
* **stalls**: each time the PIG becomes stuck after having moved, and a PIG
  held at the launcher from the first step (a stall at launch, from t = 0),
  with its start, position, duration, restart time and position, and the
  pressures behind it and across it when it restarts; ``stop_starts [1]``
  counts those that restarted and ``stall_durations [s]`` lists every
  stall's duration. A PIG that never leaves the launcher (``launch``'s
  ``left_launcher`` false) thus has one stall, still stuck at the end, as
  long as the run: the run a sweep records as ``stalled``;
* **excursions**: the peak speed over the whole run (where and when), the time
  and distance above the speed window's top after the launch, and the peak
  line pressure after the launch, where and when (:func:`peak_line_pressure`);
* **steps**: the number of steps (``steps [1]``), and of them those at ``run.held_step``
  (``held_steps [1]``: the PIG held or in a transient) and the launch
  sub-steps of the first step (``launch_substeps [1]``, :func:`~pig_transit.master.launch_substep`),
  as the master counted them while choosing each step (:func:`step_counts`).

Schema version 3: ``steps`` became ``steps [1]``, as every other key carries its unit; the rest as in 2.
"""

from __future__ import annotations

import csv
import json
import math

import numpy as np

from .master import (
    LAUNCH_FRACTION,
    LAUNCH_SPAN,
    LAUNCH_SUBSTEPS,
    TransitResult,
    held_step,
    launch_substep,
    trace_bindings,
)

__all__ = ["summarise", "write_trace", "trace_table", "write_table", "write_summary", "summary_json", "plain_json",
           "format_summary", "SCHEMA", "SCHEMA_VERSION", "LAUNCH_FRACTION", "launch_end", "stall_events",
           "peak_line_pressure", "profile_columns", "left_launcher", "step_counts"]

SCHEMA = "pig-transit transit summary"
SCHEMA_VERSION = 3
"""3: ``steps [1]`` (was ``steps``). 2: units in the keys (``"arrival_time [s]"``), launch and stalls reported
apart. 1 had ``arrival_time_s``."""


def launch_end(result: TransitResult) -> tuple[int, float | None]:
    """``(index, time [s])`` of the end of the launch; time ``None`` if the PIG never reaches the speed.

    The time is interpolated linearly between the samples either side of
    :data:`LAUNCH_FRACTION` times the steady speed; the index is the first
    sample at or past it (0 when the steady speed is unknown or not reached).
    """
    t, v = result.trace["time"], result.trace["speed"]
    target = LAUNCH_FRACTION * result.launch_steady_speed
    if not math.isfinite(target) or target <= 0.0:  # no steady speed to reach (or none but rest: stalled)
        return 0, None
    if v[0] >= target:
        return 0, 0.0
    reached = np.flatnonzero(v >= target)
    if len(reached) == 0:
        return 0, None
    k = int(reached[0])
    t95 = t[k - 1] + (target - v[k - 1]) / (v[k] - v[k - 1]) * (t[k] - t[k - 1])
    return k, float(t95)


def stall_events(result: TransitResult) -> list[dict]:
    """Every stall: the PIG stuck after having moved, or held at the launcher from the first step, until it
    moves again (or the run ends).

    Start: the first sample stuck (t = 0 for a stall at launch: held since the launch); restart: the first
    sample moving again (the break-out lies in the step before it), at the position it was held at; the
    pressures are those of the restart sample.
    """
    tr = result.trace
    t, x, v, stuck = tr["time"], tr["position"], tr["speed"], tr["stuck"] != 0.0
    moved = np.maximum.accumulate((v != 0.0) | (x != x[0]))
    starts = np.flatnonzero(stuck[1:] & ~stuck[:-1] & moved[:-1]) + 1
    if len(t) > 1 and stuck[1] and not moved[1]:  # held at the launcher through the first step
        starts = np.r_[0, starts]  # (a stall after moving starts later)
    events = []
    for k in starts:
        after = np.flatnonzero(~stuck[k + 1:]) + 1  # the sample after the start: t = 0 may read not stuck
        event = {"start_time [s]": float(t[k]), "position [m]": float(x[k])}
        if len(after):
            r = int(k + after[0])
            event.update({"duration [s]": float(t[r] - t[k]), "restart_time [s]": float(t[r]),
                          "restart_position [m]": float(x[r - 1]),
                          "pressure_behind_pig_at_restart [Pa]": float(tr["pressure_upstream"][r]),
                          "pressure_drop_at_restart [Pa]": float(tr["pressure_drop"][r])})
        else:
            event.update({"duration [s]": float(t[-1] - t[k]), "restart_time [s]": None,
                          "restart_position [m]": None, "pressure_behind_pig_at_restart [Pa]": None,
                          "pressure_drop_at_restart [Pa]": None})
        events.append(event)
    return events


def profile_columns(trace: dict) -> list[str]:
    """The trace's ``pressure_profile_kk`` columns in order (a compressible line's; none for a rigid one)."""
    return sorted(k for k in trace if k.startswith("pressure_profile_"))


def peak_line_pressure(result: TransitResult, first: int = 0) -> dict:
    """The highest pressure [Pa] in the line from sample ``first`` on, where [m] and when [s].

    A compressible line: over its pressure profile (``pressure_profile_kk`` at ``x = kk L / (n - 1)``) and
    the pressures either side of the PIG; a rigid column: over the inlet, either side of the PIG and the
    receiver (along a rigid column of one bore the pressure between those points is linear in x, bar the
    elevation's hydrostatic share). ``basis`` says which.
    """
    tr, length = result.trace, float(result.line_length)
    x_pig = tr["position"][first:]
    names = profile_columns(tr)
    xs = [np.full_like(x_pig, k * length / (len(names) - 1)) for k in range(len(names))]
    if names:
        basis = f"pressure profile ({len(names)} points) and either side of the PIG"
    else:
        names, xs = ["inlet_pressure", "receiver_pressure"], [np.zeros_like(x_pig), np.full_like(x_pig, length)]
        basis = "inlet, either side of the PIG and receiver"
    names, xs = [*names, "pressure_upstream", "pressure_downstream"], [*xs, x_pig, x_pig]
    p = np.stack([tr[n][first:] for n in names])
    if not np.any(np.isfinite(p)):
        return {"peak_line_pressure [Pa]": None, "peak_line_pressure_position [m]": None,
                "peak_line_pressure_time [s]": None, "peak_line_pressure_basis": basis}
    j, k = np.unravel_index(int(np.nanargmax(p)), p.shape)
    return {"peak_line_pressure [Pa]": float(p[j, k]), "peak_line_pressure_position [m]": float(xs[j][k]),
            "peak_line_pressure_time [s]": float(tr["time"][first + k]), "peak_line_pressure_basis": basis}


def _excursions(result: TransitResult, run: np.ndarray, stalls: list) -> dict:
    """Peak speed of the whole run; time and distance above the window's top over ``run``; stop-starts."""
    tr = result.trace
    t, x, v = tr["time"], tr["position"], tr["speed"]
    k = int(np.argmax(v))
    above = v[run] > result.scenario.run.speed_window[1]
    return {"peak_speed [m/s]": float(v[k]), "peak_speed_time [s]": float(t[k]),
            "peak_speed_position [m]": float(x[k]),
            "time_above_window [s]": float(np.sum((t[run] - t[run - 1]) * above)),
            "distance_above_window [m]": float(np.sum((x[run] - x[run - 1]) * above)),
            "stop_starts [1]": sum(e["restart_time [s]"] is not None for e in stalls),
            "stall_durations [s]": [e["duration [s]"] for e in stalls],
            **peak_line_pressure(result, int(run[0]))}


def left_launcher(result: TransitResult) -> bool:
    """Whether the PIG ever moved (a speed other than 0 or a position other than the launch position)."""
    tr = result.trace
    return bool(np.any(tr["speed"] != 0.0) or np.any(tr["position"] != tr["position"][0]))


def _launch_figures(result: TransitResult, k_end: int, t95: float | None) -> dict:
    tr = result.trace
    phase = slice(0, k_end + 1)
    return {"left_launcher": left_launcher(result), "initial_speed [m/s]": float(result.initial_speed),
            "steady_speed [m/s]": _finite(result.launch_steady_speed),
            "time_to_95_percent_of_steady_speed [s]": t95,
            "peak_acceleration [m/s2]": float(np.max(np.abs(tr["acceleration"][phase]))),
            "peak_pressure_drop [Pa]": float(np.max(tr["pressure_drop"][phase]))}


def step_counts(result: TransitResult) -> dict:
    """The steps of the run by kind: all, at ``run.held_step`` and launch sub-steps (both [1]), and the
    held step [s] the master used (``None`` without one).

    The kinds are those the master counted as it chose each step (``result.step_counts``,
    :class:`~pig_transit.master.StepCounts`), not read back from the trace's time differences: a grid step
    cut short by the stop time or ending on the grid after held steps may have the held step's length, and a
    held step at ``h / LAUNCH_SUBSTEPS`` that of a launch sub-step. A result without the master's counts
    (``step_counts`` ``None``: made elsewhere) has its steps counted from the trace and ``None`` for the
    counts of each kind (unknown), with the scenario's held step (None unless it is below ``h``).
    """
    counts = result.step_counts
    if counts is None:
        held = held_step(result.scenario, result.step)
        return {"steps [1]": len(result.trace["time"]) - 1, "held_step [s]": None if held is None else float(held),
                "held_steps [1]": None, "launch_substeps [1]": None}
    return {"steps [1]": counts.steps, "held_step [s]": None if counts.held_step is None else float(counts.held_step),
            "held_steps [1]": counts.held, "launch_substeps [1]": counts.launch}


def _finite(value: float) -> float | None:
    return float(value) if math.isfinite(value) else None


def _run_samples(result: TransitResult, k_end: int) -> np.ndarray:
    """Indices of the samples after the launch, up to arrival (the arrival sample is at rest in the receiver)."""
    n = len(result.trace["time"])
    run = np.arange(k_end + 1, n - 1 if result.arrived else n)
    if len(run) == 0:  # arrived or stopped right after the launch: its last sample
        run = np.array([min(max(k_end, 1), n - 1)])
    return run


def _after_launch(result: TransitResult, run: np.ndarray) -> dict:
    """Speed, window and pressure figures over the samples ``run`` after the launch, up to arrival."""
    tr = result.trace
    t, v = tr["time"], tr["speed"]
    lo, hi = result.scenario.run.speed_window
    dt = t[run] - t[run - 1]  # each sample stands for the step before it
    inside = (v[run] >= lo) & (v[run] <= hi)
    return {"min_speed [m/s]": float(np.min(v[run])), "max_speed [m/s]": float(np.max(v[run])),
            "speed_window [m/s]": [lo, hi],
            "fraction_in_speed_window [1]": float(np.sum(dt * inside) / np.sum(dt)) if np.sum(dt) > 0 else None,
            "max_pressure_drop [Pa]": float(np.max(tr["pressure_drop"][run])),
            "max_inlet_pressure [Pa]": float(np.max(tr["inlet_pressure"][run])),
            "max_acceleration [m/s2]": float(np.max(np.abs(tr["acceleration"][run])))}


def summarise(result: TransitResult) -> dict:
    """The run's figures as a JSON-serialisable dict (units in the keys; see the module docstring).

    ``mean_speed [m/s]`` is distance over elapsed time; ``None`` stands for
    a figure that does not exist (no arrival, no restart).
    """
    tr = result.trace
    t, x = tr["time"], tr["position"]
    t_end = result.arrival_time if result.arrived else float(t[-1])
    k_end, t95 = launch_end(result)
    distance = float(x[-1] - x[0])
    stalls = stall_events(result)
    run = _run_samples(result, k_end)
    return {
        "schema": SCHEMA, "schema_version": SCHEMA_VERSION,
        "scenario": result.scenario.name,
        "arrived": bool(result.arrived),
        "arrival_time [s]": float(result.arrival_time) if result.arrived else None,
        "distance [m]": distance,
        "line_length [m]": float(result.line_length),
        "elapsed_time [s]": float(t_end),
        "mean_speed [m/s]": distance / t_end if t_end > 0 else 0.0,
        **_after_launch(result, run),
        **_excursions(result, run, stalls),
        "launch": _launch_figures(result, k_end, t95),
        "stalls": stalls,
        "total_stall_time [s]": float(sum(e["duration [s]"] for e in stalls)),
        "out_of_map_time [s]": float(np.sum(np.diff(t) * (tr["out_of_map"][1:] != 0.0))),
        "initial_bypass_diameter [m]": float(result.initial_bypass_diameter),
        "communication_step [s]": result.step,
        **step_counts(result),
        "wall_time [s]": float(result.wall_time),
    }


def trace_table(result: TransitResult) -> dict[str, np.ndarray]:
    """The trace as ``{"name [unit]": values}``, its columns in order.

    The columns of :data:`~pig_transit.master.TRACE_COLUMNS`, and for a compressible line those of
    :data:`~pig_transit.master.COMPRESSIBLE_TRACE_BINDINGS` after them. A row holds each FMU's outputs at its
    time and the inputs it held over the step ending there: the line's outputs (and on a rigid line the
    pressures either side of the PIG derived from them) answer the PIG's ``pressure_drop`` of the row before
    (:data:`~pig_transit.master.TRACE_BINDINGS`).
    """
    bindings = trace_bindings(result.scenario.pipeline.model == "compressible")
    return {f"{n} [{u}]": result.trace[n] for n, u, _ in bindings}


def write_table(table: dict, fh) -> None:
    """Write ``{"name [unit]": values}`` (:func:`trace_table`) as CSV to the open text file ``fh``."""
    w = csv.writer(fh, lineterminator="\n")
    w.writerow(list(table))
    for row in zip(*table.values(), strict=True):
        w.writerow([f"{v:.10g}" for v in row])


def write_trace(result: TransitResult, fh) -> None:
    """Write the trace (:func:`trace_table`) as CSV with ``name [unit]`` headers to the open text file ``fh``."""
    write_table(trace_table(result), fh)


def plain_json(value):
    """``value`` with every non-finite float (NaN, inf), at any depth of dicts and lists, as None: plain JSON."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: plain_json(v) for k, v in value.items()}
    if isinstance(value, list):
        return [plain_json(v) for v in value]
    return value


def summary_json(summary: dict) -> str:
    """The summary as JSON text (no NaN: a missing value is null)."""
    return json.dumps(plain_json(summary), indent=2, allow_nan=False) + "\n"


def write_summary(summary: dict, fh) -> None:
    """Write the summary as JSON to the open text file ``fh``."""
    fh.write(summary_json(summary))


def _figure(x: float) -> str:
    """A time [s] or distance [m] for the stall lines: whole units from 100 up, three digits below
    (a 0.3 s stop 0.33 m out of the launcher must not print as "after 0 s")."""
    return f"{x:.0f}" if abs(x) >= 100.0 else f"{x:.3g}"


def _stall_line(e: dict) -> str:
    restart = (f"restarted at t = {_figure(e['restart_time [s]'])} s after {_figure(e['duration [s]'])} s, "
               f"{e['pressure_behind_pig_at_restart [Pa]'] / 1e6:.3f} MPa behind it"
               if e["restart_time [s]"] is not None else f"still stuck after {_figure(e['duration [s]'])} s")
    return f"    stall at t = {_figure(e['start_time [s]'])} s, x = {_figure(e['position [m]'])} m: {restart}"


def _excursion_line(s: dict) -> str:
    p = s["peak_line_pressure [Pa]"]
    where = (f"; peak line pressure {p / 1e6:.3f} MPa at x = {s['peak_line_pressure_position [m]']:.0f} m, "
             f"t = {s['peak_line_pressure_time [s]']:.0f} s ({s['peak_line_pressure_basis']})") if p is not None else ""
    return (f"  peak speed {s['peak_speed [m/s]']:.3f} m/s at t = {s['peak_speed_time [s]']:.4g} s; above the "
            f"window {s['time_above_window [s]']:.0f} s over {s['distance_above_window [m]']:.0f} m; "
            f"{_count(s['stop_starts [1]'], 'stop-start')}" + where)


def _count(n: int, noun: str) -> str:
    """``1 stop-start``, ``2 stop-starts``, ``0 stop-starts``."""
    return f"{n} {noun}" if n == 1 else f"{n} {noun}s"


def _launch_line(s: dict) -> str:
    la = s["launch"]
    t95, steady = la["time_to_95_percent_of_steady_speed [s]"], la["steady_speed [m/s]"]
    if not la["left_launcher"]:
        reached = (f"never left the launcher (held there for the whole run, {_figure(s['elapsed_time [s]'])} s"
                   + (f"; steady speed at the launch conditions {steady:.3f} m/s)" if steady is not None else ")"))
    elif t95 is not None:
        reached = f"95 % of the steady {steady:.3f} m/s after {t95:.3g} s"
    elif steady is not None and steady <= 0.0:
        reached = "the steady speed at the launch conditions is 0 m/s (stalled there)"
    else:
        reached = "never reached 95 % of the steady speed"
    return (f"  launch from {la['initial_speed [m/s]']:.3f} m/s: {reached}; peak acceleration "
            f"{la['peak_acceleration [m/s2]']:.3g} m/s2, peak pressure drop "
            f"{la['peak_pressure_drop [Pa]'] / 1e3:.1f} kPa")


def _launch_substeps_text(n: int, h: float) -> str:
    """``n launch sub-steps of ... s`` at the step ``h`` [s] (:func:`~pig_transit.master.launch_substep`): of
    ``h / 1000`` up to ``LAUNCH_SPAN``; above it of 1 ms over the first second, then growing."""
    text = f"{_count(n, 'launch sub-step')} of {launch_substep(0.0, h):g} s"
    if h > LAUNCH_SPAN and n > LAUNCH_SUBSTEPS:
        text += f" over the first {LAUNCH_SPAN:g} s, then 0.1 % of the time since launch"
    return text


def _steps_line(s: dict) -> str:
    """The steps line: ``N steps: G on the h s grid, H of held_step s (held_step: ...) and L launch sub-steps
    (:func:`_launch_substeps_text`), in W s wall time`` (each kind only where there are some; ``N steps on the h s
    grid`` if all are).

    A grid step ends on a multiple of ``h`` (or the stop time): ``h`` long but for those ending on the grid
    after launch sub-steps or held steps and one cut short by the stop time. Without the master's counts
    (``None``) the kinds are not named."""
    n, h, held, launch = s["steps [1]"], s["communication_step [s]"], s["held_steps [1]"], s["launch_substeps [1]"]
    wall = f", in {s['wall_time [s]']:.2f} s wall time"
    if held is None or launch is None:
        return f"  {_count(n, 'step')} of at most {h} s{wall}"
    if held == launch == 0:
        return f"  {_count(n, 'step')} on the {h} s grid{wall}"
    parts = [f"{n - held - launch} on the {h} s grid"] if n > held + launch else []
    if held:
        parts.append(f"{held} of {s['held_step [s]']:g} s (held_step: the PIG held or in a transient)")
    if launch:
        parts.append(_launch_substeps_text(launch, h))
    listed = f"{', '.join(parts[:-1])} and {parts[-1]}" if len(parts) > 1 else parts[0]
    return f"  {_count(n, 'step')}: {listed}{wall}"


def format_summary(s: dict) -> str:
    """A short human-readable summary."""
    lines = [f"scenario {s['scenario']}: "
             + (f"arrived after {s['arrival_time [s]']:.0f} s ({s['arrival_time [s]'] / 3600:.2f} h)"
                if s["arrived"] else f"not arrived by {s['elapsed_time [s]']:.0f} s")
             + f", {s['distance [m]'] / 1000:.3f} of {s['line_length [m]'] / 1000:.3f} km",
             f"  bypass diameter {s['initial_bypass_diameter [m]']:.4f} m (at launch)",
             _launch_line(s),
             f"  speed mean {s['mean_speed [m/s]']:.3f} m/s (whole run: distance over elapsed time); after "
             f"launch: min {s['min_speed [m/s]']:.3f}, max {s['max_speed [m/s]']:.3f} m/s; "
             + (f"{100 * s['fraction_in_speed_window [1]']:.1f} % of the time"
                if s["fraction_in_speed_window [1]"] is not None else "no time")
             + f" in the window {s['speed_window [m/s]'][0]}-{s['speed_window [m/s]'][1]} m/s; max pressure "
             f"drop across the PIG {s['max_pressure_drop [Pa]'] / 1e3:.1f} kPa",
             f"  stalls: {len(s['stalls'])}" + (f", {s['total_stall_time [s]']:.0f} s in all" if s["stalls"] else "")
             + ("; the PIG never left the launcher: stalled at launch for the whole run"
                if not s["launch"]["left_launcher"] else "")]
    lines += [_stall_line(e) for e in s["stalls"][:10]]
    lines.append(_excursion_line(s))
    if s["out_of_map_time [s]"] > 0:
        lines.append(f"  outside the force map (forces clamped) for {s['out_of_map_time [s]']:.0f} s")
    lines.append(_steps_line(s))
    return "\n".join(lines)
