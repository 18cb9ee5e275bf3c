"""Cost of the compressible line (pig_model.compressible), PIG included (issue 13, "Performance").

``python bench/compressible.py [--cells N] [--end T] [--sweep-end T]``:

* the main run: a 30 km natural-gas line of 0.6 m bore in ``--cells`` cells
  (default 1000), 80 kg/s into 40 bar, from the steady flow, with a PIG
  (pressure jump 0.5 bar, carried at the local gas velocity) launched at
  the inlet, ``--end`` s simulated (default 1600) at 1 s communication
  steps. Target: 10 s of wall time or less.
* cost per cell and sub-step against a bare numpy update of the same arrays
  (the same pressure, gravity, friction and flux-divergence formulas written
  inline, without boundaries, PIG, checks or bookkeeping), interleaved,
  median of 5 rounds. Target: 3x or less.
* the same run through ``CompressibleLine.fmu`` (fmpy FMU2Slave, one setReal
  of the PIG's position, pressure drop and speed, doStep, getReal per step),
  with ``--fmu``.
* cost per cell-step against the cell count (500, 1000, 4000) and the wall
  time against the communication step (0.2 to 10 s), each over ``--sweep-end`` s.
"""

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import numpy as np
from common import Instance, finish, machine

from pig_model.barotropic import get_gas
from pig_model.compressible import COURANT, CompressibleLine, Inlet, Outlet
from pig_model.profile import PipelineProfile
from pig_model.schedule import Schedule

LENGTH, BORE, MASS_FLOW, OUTLET, PIG_DP = 30000.0, 0.6, 80.0, 40e5, 5e4


def gas_line(cells: int) -> CompressibleLine:
    """The benchmark line from its steady flow, the PIG at the inlet."""
    line = CompressibleLine(PipelineProfile((0.0, LENGTH), (0.0, 0.0), (BORE, BORE)), get_gas("natural_gas"),
                            Inlet("mass_flow", Schedule.constant("inlet_mass_flow", "kg/s", MASS_FLOW)),
                            Outlet("pressure", OUTLET), cells=cells)
    line.initialise_steady(0.0, PIG_DP)
    return line


def run(line: CompressibleLine, end: float, step: float) -> tuple[float, float, float]:
    """Wall time [s], PIG position [m] and sub-steps [1] of ``end`` s at communication step ``step`` [s]."""
    x, t, substeps = 0.0, 0.0, line.substeps
    start = time.perf_counter()
    while t < end - 1e-9:
        v = line.at_pig(x)["velocity"]
        h = min(step, end - t, line.step_limit(v))
        line.advance(h, x, PIG_DP, v)
        x, t = min(x + v * h, LENGTH), line.time
    return time.perf_counter() - start, x, line.substeps - substeps


def run_fmu(cells: int, end: float) -> tuple[float, float]:
    """Wall time [s] and PIG position [m] of the main run through CompressibleLine.fmu, 1 s steps."""
    from pig_transit_fmu.build import build

    with tempfile.TemporaryDirectory() as tmp:
        profile = Path(tmp) / "gas30.csv"
        profile.write_text(f"distance [m],elevation [m],inner_diameter [m]\n0,0,{BORE}\n{LENGTH},0,{BORE}\n")
        fmu = Instance(build("CompressibleLine", Path(tmp)), ("pig_position", "pig_pressure_drop", "pig_speed"),
                       ("fluid_velocity_at_pig", "line_mass"),
                       {"profile": str(profile), "cells": float(cells), "fluid": "natural_gas",
                        "inlet_set_mass_flow": MASS_FLOW, "outlet_set_pressure": OUTLET})
        f, x, v = fmu.fmu, 0.0, 0.0
        start = time.perf_counter()
        for k in range(int(end)):
            fmu.in_buf[:] = (x, PIG_DP, v)
            f.fmi2SetReal(f.component, fmu.in_vr, 3, fmu.in_buf)
            f.fmi2DoStep(f.component, float(k), 1.0, 1)
            f.fmi2GetReal(f.component, fmu.out_vr, 2, fmu.out_buf)
            x, v = x + v, fmu.out_buf[0]
        wall = time.perf_counter() - start
        fmu.close()
    return wall, x


def bare_update(line: CompressibleLine, n: int, dt: float) -> float:
    """Wall time [s] of ``n`` bare numpy updates of the line's arrays (copies; the line is untouched)."""
    m, G = line.m.copy(), line.G.copy()
    inv_v, a2, off, coef, gdz, fr = line.inv_volume, line.a2, line.offset, line.coef, line.gdz, line.fr
    start = time.perf_counter()
    for _ in range(n):
        rho = m * inv_v
        p = a2 * rho + off
        rho_f = np.empty(len(G))
        rho_f[1:-1] = 0.5 * (rho[1:] + rho[:-1])
        rho_f[0], rho_f[-1] = rho[0], rho[-1]
        drive = np.empty(len(G))
        drive[1:-1] = p[:-1] - p[1:]
        drive[0], drive[-1] = 0.0, p[-1] - OUTLET
        drive -= rho_f * gdz
        G = (G + dt * coef * drive) / (1.0 + dt * fr * np.abs(G) / rho_f)
        G[0] = MASS_FLOW
        m -= dt * (G[1:] - G[:-1])
    return time.perf_counter() - start


def cell_step_ratio(cells: int, rounds: int = 5, n: int = 400) -> tuple[float, float]:
    """Median cost per cell-step [s] of the line's sub-step and its ratio to the bare update."""
    line = gas_line(cells)
    dt = COURANT * line.dx / line.a_max
    ours, bare = [], []
    for _ in range(rounds):
        t0 = time.perf_counter()
        line.advance(n * dt, 0.0, PIG_DP, 0.0)
        ours.append(time.perf_counter() - t0)
        bare.append(bare_update(line, n, dt))
    cost = statistics.median(ours) / (n * cells)
    return cost, cost / (statistics.median(bare) / (n * cells))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--cells", type=int, default=1000, help="cells of the main run (default 1000)")
    ap.add_argument("--end", type=float, default=1600.0, help="simulated time of the main run [s] (default 1600)")
    ap.add_argument("--sweep-end", type=float, default=100.0, help="simulated time per sweep point [s]")
    ap.add_argument("--sweep-cells", type=int, nargs="+", default=[500, 1000, 4000])
    ap.add_argument("--fmu", action="store_true", help="also run the main case through CompressibleLine.fmu")
    args = ap.parse_args(argv)
    print(f"machine: {machine()} (shared: absolute times are distorted by other load; ratios less so)")
    wall, x, sub = run(gas_line(args.cells), args.end, 1.0)
    print(f"main run: {LENGTH / 1e3:.0f} km, {args.cells} cells, {args.end:.0f} s simulated in {wall:.2f} s wall "
          f"({sub} sub-steps, {wall / sub * 1e6:.1f} us each), PIG at {x:.0f} m: "
          f"{'meets' if wall <= 10.0 else 'misses'} the 10 s target")
    if args.fmu:
        wall_fmu, x_fmu = run_fmu(args.cells, args.end)
        print(f"through CompressibleLine.fmu: {wall_fmu:.2f} s wall ({wall_fmu / wall:.2f}x the physics alone), "
              f"PIG at {x_fmu:.0f} m")
    print("cells  us per cell-step  ratio to bare numpy")
    ratios = []
    for n in args.sweep_cells:
        cost, ratio = cell_step_ratio(n)
        ratios.append(ratio)
        print(f"{n:5d}  {cost * 1e6:16.4f}  {ratio:8.2f}x")
    print("comm step [s]  wall [s] per simulated s (1000 cells; steps above the PIG's limit dx/v are capped)")
    for step in (0.2, 1.0, 2.0, 5.0, 10.0):
        wall_s, _, _ = run(gas_line(min(args.cells, 1000)), args.sweep_end, step)
        print(f"{step:12.1f}  {wall_s / args.sweep_end:.4f}")
    worst = max(ratios)
    print(f"compressible: wall {wall:.2f} s for {args.end:.0f} s (target <= 10 s); worst cell-step ratio "
          f"{worst:.2f}x against bare numpy (target <= 3x): {'ok' if wall <= 10 and worst <= 3 else 'MISSED'}")
    return 0


if __name__ == "__main__":
    finish(main())
