"""Charts of the steady analysis. The only module that imports matplotlib.

Each function writes one PNG and returns its path; the Agg backend is used so
no display is needed.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ["design_chart", "force_balance_chart", "speed_profile_chart", "position_chart", "hydraulics_chart"]


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(plt, fig, path) -> Path:
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path)
    plt.close(fig)
    return path


def design_chart(curves: dict[str, tuple[np.ndarray, np.ndarray, float | None]],
                 flow_velocity: float, path: str | Path) -> Path:
    """Steady speed against bypass diameter, one curve per medium.

    Parameters
    ----------
    curves : dict
        ``medium -> (d [m], v [m/s], stall diameter [m] or None)``.
    flow_velocity : float
        Bulk fluid velocity ``U`` [m/s], drawn as a reference line.
    path : str or Path
        PNG file to write.
    """
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7, 4.5), dpi=120)
    for name, (d, v, d_stall) in curves.items():
        (line,) = ax.plot(d, v, marker="o", ms=3, label=name.replace("_", " "))
        if d_stall is not None:
            ax.axvline(d_stall, color=line.get_color(), ls=":", lw=1)
            ax.annotate(f"stall {d_stall:.3f} m", (d_stall, 0.05 * flow_velocity),
                        rotation=90, ha="right", va="bottom", color=line.get_color(), fontsize=8)
    ax.axhline(flow_velocity, color="grey", ls="--", lw=1, label=f"fluid U = {flow_velocity} m/s")
    ax.set_xlabel("bypass diameter d [m]")
    ax.set_ylabel("steady PIG speed v [m/s]")
    ax.set_title("Design chart: steady speed of a bypass PIG")
    ax.set_ylim(bottom=0)
    ax.grid(True, alpha=0.3)
    ax.legend()
    return _save(plt, fig, path)


def force_balance_chart(v: np.ndarray, forces: dict[float, tuple[np.ndarray, np.ndarray]],
                        steady: dict[float, tuple[float, float]], medium: str,
                        path: str | Path) -> Path:
    """Driving force and friction against PIG speed, with the intersections.

    Parameters
    ----------
    v : ndarray
        PIG speeds [m/s].
    forces : dict
        ``d [m] -> (F_drive [N], f [N])`` on ``v``.
    steady : dict
        ``d [m] -> (steady speed [m/s], force there [N])``.
    medium : str
        Medium name for the title.
    path : str or Path
        PNG file to write.
    """
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7, 4.5), dpi=120)
    for d, (F, f) in forces.items():
        (line,) = ax.plot(v, F, label=f"F_drive, d = {d:.2f} m")
        ax.plot(v, f, ls="--", color=line.get_color(), label=f"f, d = {d:.2f} m")
        vs, fs = steady[d]
        ax.plot([vs], [fs], "o", color=line.get_color(), mec="k")
    ax.set_yscale("log")
    ax.set_ylim(bottom=5e3)
    ax.set_xlabel("PIG speed v [m/s]")
    ax.set_ylabel("force [N]")
    ax.set_title(f"Force balance ({medium.replace('_', ' ')}): steady speed where F_drive = f")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    return _save(plt, fig, path)


def speed_profile_chart(position, speed, window, profile_x, profile_z, stalls, title, path) -> Path:
    """PIG speed against distance, speed window shaded, elevation profile beneath.

    Parameters
    ----------
    position, speed : ndarray
        Trace [m], [m/s].
    window : tuple
        Tool speed window ``(low, high)`` [m/s].
    profile_x, profile_z : sequence
        Profile stations and elevations [m].
    stalls : list of dict
        Stall events with ``position_m``.
    title : str
        Chart title.
    path : str or Path
        PNG file to write.
    """
    plt = _pyplot()
    fig, (ax, az) = plt.subplots(2, 1, figsize=(9, 6), dpi=120, sharex=True,
                                 gridspec_kw={"height_ratios": [3, 1.3]})
    km = np.asarray(position) / 1000.0
    ax.axhspan(window[0], window[1], color="tab:green", alpha=0.12, label=f"speed window {window[0]}-{window[1]} m/s")
    ax.plot(km, speed, color="tab:blue", lw=1.2, label="PIG speed")
    for e in stalls:
        ax.axvline(e["position_m"] / 1000.0, color="tab:red", ls=":", lw=1)
    if stalls:
        ax.plot([e["position_m"] / 1000.0 for e in stalls], [0.0] * len(stalls), "v", color="tab:red",
                label="stall")
    ax.set_ylabel("speed [m/s]")
    ax.set_ylim(min(0.0, float(np.min(speed))) - 0.05, max(window[1], float(np.max(speed))) * 1.08)
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    ax.legend(loc="lower right", fontsize=8)
    az.fill_between(np.asarray(profile_x) / 1000.0, profile_z, min(profile_z) - 10, color="tan", alpha=0.6)
    az.plot(np.asarray(profile_x) / 1000.0, profile_z, color="saddlebrown", lw=1)
    az.set_ylabel("elevation [m]")
    az.set_xlabel("distance along the line [km]")
    az.grid(True, alpha=0.3)
    return _save(plt, fig, path)


def position_chart(time, position, line_length, arrival_time, title, path) -> Path:
    """PIG position against time, with the receiver and the arrival marked ([s], [m])."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(8, 4.5), dpi=120)
    hours = np.asarray(time) / 3600.0
    ax.plot(hours, np.asarray(position) / 1000.0, color="tab:blue", label="PIG position")
    ax.axhline(line_length / 1000.0, color="grey", ls="--", lw=1, label="receiver")
    if arrival_time is not None:
        ax.plot([arrival_time / 3600.0], [line_length / 1000.0], "o", color="tab:red",
                label=f"arrival {arrival_time / 3600:.2f} h")
    ax.set_xlabel("time [h]")
    ax.set_ylabel("position [km]")
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    ax.legend()
    return _save(plt, fig, path)


def hydraulics_chart(time, inlet_pressure, pressure_drop, flow_rate, title, path) -> Path:
    """Inlet pressure and PIG pressure drop, and flow rate, against time ([s], [Pa], [m3/s])."""
    plt = _pyplot()
    fig, (ap, aq) = plt.subplots(2, 1, figsize=(8, 6), dpi=120, sharex=True)
    hours = np.asarray(time) / 3600.0
    ap.plot(hours, np.asarray(inlet_pressure) / 1e6, color="tab:purple", label="inlet pressure")
    ap.set_ylabel("inlet pressure [MPa]")
    ap2 = ap.twinx()
    ap2.plot(hours, np.asarray(pressure_drop) / 1e3, color="tab:orange", lw=1, label="pressure drop across PIG")
    ap2.set_ylabel("PIG pressure drop [kPa]")
    lines = ap.get_lines() + ap2.get_lines()
    ap.legend(lines, [ln.get_label() for ln in lines], fontsize=8, loc="best")
    ap.set_title(title)
    ap.grid(True, alpha=0.3)
    aq.plot(hours, flow_rate, color="tab:cyan")
    aq.set_ylabel("flow rate [m3/s]")
    aq.set_xlabel("time [h]")
    aq.grid(True, alpha=0.3)
    return _save(plt, fig, path)
