"""Charts of a sweep (matplotlib, as in :mod:`pig_transit.plotting`): envelope, arrivals, grid map, sensitivity.

Each function writes one PNG and returns its path.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .plotting import _pyplot, _save, speed_along_line_axes
from .sweep import value_label

__all__ = ["envelope_chart", "arrival_chart", "grid_map_chart", "sensitivity_chart"]


def envelope_chart(stations, p5, p50, p95, window, profile_x, profile_z, n_runs, title, path) -> Path:
    """Median and 5-95 % band of the speed along the line, the speed window, the elevation beneath.

    Parameters
    ----------
    stations : ndarray
        Distance along the line [m].
    p5, p50, p95 : ndarray
        Speed percentiles over the runs at each station [m/s] (NaN where no run got there).
    window : tuple
        Tool speed window ``(low, high)`` [m/s].
    profile_x, profile_z : sequence
        Profile stations and elevations [m].
    n_runs : int
        Runs in the envelope.
    title : str
        Chart title.
    path : str or Path
        PNG file to write.
    """
    plt = _pyplot()
    fig, ax = speed_along_line_axes(plt, window, profile_x, profile_z)
    km = np.asarray(stations) / 1000.0
    ax.fill_between(km, p5, p95, color="tab:blue", alpha=0.3, lw=0, label="5-95 % of runs")
    ax.plot(km, p50, color="tab:blue", lw=1.4, label=f"median of {n_runs} runs")
    ax.set_ylabel("PIG speed [m/s]")
    ax.set_ylim(bottom=0.0)
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    ax.legend(loc="lower right", fontsize=8)
    return _save(plt, fig, path)


def arrival_chart(arrival_times, n_missing, title, path) -> Path:
    """Histogram of arrival times [s] (drawn in hours); ``n_missing`` runs did not arrive."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7, 4.5), dpi=120)
    hours = np.asarray(arrival_times, dtype=float) / 3600.0
    if len(hours):
        ax.hist(hours, bins=min(30, max(5, len(hours) // 4)), color="tab:blue", alpha=0.8)
        for q, ls in ((5, ":"), (50, "--"), (95, ":")):
            v = np.percentile(hours, q)
            ax.axvline(v, color="k", ls=ls, lw=1, label=f"{q} %: {v:.2f} h")
        ax.legend(fontsize=8)
    ax.set_xlabel("arrival time [h]")
    ax.set_ylabel("runs")
    ax.set_title(f"{title}\n{len(hours)} arrived, {n_missing} did not arrive")
    ax.grid(True, alpha=0.3)
    return _save(plt, fig, path)


def grid_map_chart(x_name, x_values, y_name, y_values, in_window, stall, title, path) -> Path:
    """Two maps over a two-factor grid: share of runs in the speed window, and stall probability.

    ``in_window`` and ``stall`` are ``len(y_values) x len(x_values)`` arrays of fractions [1]. The axes are
    categorical (one cell per grid value, labelled as written: numbers, ``"text"``, ``true``).
    """
    plt = _pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.5), dpi=120, sharey=True)
    for ax, values, label, cmap in ((axes[0], in_window, "runs kept in the window", "RdYlGn"),
                                    (axes[1], stall, "stall probability", "RdYlGn_r")):
        im = ax.imshow(values, origin="lower", aspect="auto", vmin=0.0, vmax=1.0, cmap=cmap)
        for (j, i), v in np.ndenumerate(values):
            ax.text(i, j, "-" if np.isnan(v) else f"{v:.2f}", ha="center", va="center", fontsize=8)
        ax.set_xticks(range(len(x_values)), [value_label(v) for v in x_values])
        ax.set_yticks(range(len(y_values)), [value_label(v) for v in y_values])
        ax.set_xlabel(x_name)
        ax.set_title(label)
        fig.colorbar(im, ax=ax, fraction=0.05)
    axes[0].set_ylabel(y_name)
    fig.suptitle(title)
    return _save(plt, fig, path)


def sensitivity_chart(factors, rho, targets, title, path) -> Path:
    """Spearman rank correlation of each factor with each target (``rho``: factors x targets, [-1, 1])."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(8, 1.2 + 0.6 * len(factors) * len(targets)), dpi=120)
    y = np.arange(len(factors))
    h = 0.8 / len(targets)
    for k, target in enumerate(targets):
        ax.barh(y + (k - (len(targets) - 1) / 2) * h, np.asarray(rho)[:, k], height=h, label=target)
    ax.set_yticks(y, factors)
    ax.axvline(0.0, color="k", lw=0.8)
    ax.set_xlim(-1, 1)
    ax.set_xlabel("Spearman rank correlation [1]")
    ax.set_title(title)
    ax.grid(True, axis="x", alpha=0.3)
    ax.legend(fontsize=8)
    return _save(plt, fig, path)
