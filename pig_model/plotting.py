"""Charts of the steady analysis. The only module that imports matplotlib.

Each function writes one PNG and returns its path; the Agg backend is used so
no display is needed.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ["design_chart", "force_balance_chart"]


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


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
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path)
    plt.close(fig)
    return path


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
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path)
    plt.close(fig)
    return path
