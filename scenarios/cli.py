"""The ``pig-transit`` command line.

``pig-transit steady``: steady speed against bypass diameter, stall diameter,
design chart and force-balance chart. ``pig-transit fmu-env``: the FMU loader's
override variables, for FMUs whose Python install has moved.
"""

from __future__ import annotations

import argparse
import sys
import time
import zipfile
from pathlib import Path

import numpy as np

from pig_model import parameters
from pig_model.forcemap import MapFormatError, MapRangeError
from pig_model.mapio import BUNDLED_MAPS, load_map
from pig_model.steady import stall_diameter, steady_speed

__all__ = ["main"]

TABLE_D = np.round(0.05 + 0.05 * np.arange(13), 10)
"""Bypass diameters of the printed table, 0.05 to 0.65 m [m]."""


def _steady(args) -> int:
    main_map = load_map(args.map, density=args.density) if args.map else \
        load_map(args.medium, density=args.density)
    label = args.map or args.medium
    u = args.flow_velocity
    d_stall = stall_diameter(main_map, u)
    print(f"Steady speed of a bypass PIG, {label}, density {main_map.density} kg/m3, "
          f"U = {u} m/s")
    print(f"{'bypass_diameter [m]':>20} {'speed [m/s]':>12} {'friction [N]':>14}  state")
    for d in TABLE_D:
        if not main_map.d_range[0] <= d <= main_map.d_range[1]:
            continue
        r = steady_speed(main_map, d, u)
        state = "stalled" if r.stalled else "moving"
        print(f"{d:20.2f} {r.speed:12.4f} {r.friction_force:14.4g}  {state}")
    if d_stall is None:
        print("stall diameter: none inside the map")
    else:
        print(f"stall diameter: {d_stall:.4f} m (the PIG does not move for larger d)")
    if args.no_plots:
        return 0
    from . import plotting

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    curves = {}
    grid = np.linspace(0.05, 0.65, 61)
    maps = {label: main_map} if args.map else {name: load_map(name) for name in BUNDLED_MAPS}
    for name, m in maps.items():
        v = np.array([steady_speed(m, d, u).speed for d in grid])
        curves[name] = (grid, v, stall_diameter(m, u))
    p1 = plotting.design_chart(curves, u, out / "design_chart.png")
    speeds = np.linspace(0.0, u, 141)
    forces, steady = {}, {}
    for d in (0.2, 0.3, 0.4, 0.5):
        F, f, _, _ = main_map.forces(d, u - speeds)
        forces[d] = (F, f)
        r = steady_speed(main_map, d, u)
        steady[d] = (r.speed, r.friction_force)
    p2 = plotting.force_balance_chart(speeds, forces, steady, label, out / "force_balance.png")
    print(f"wrote {p1}\nwrote {p2}")
    return 0


class _Progress:
    """A one-line progress bar on stderr for ``run_scenario(progress=...)``; redrawn at most every 0.2 s."""

    def __init__(self, total_time: float, length: float, stream=None):
        self.stream = stream or sys.stderr
        self.total, self.length, self.last = total_time, length, 0.0

    def __call__(self, t: float, x: float, force: bool = False) -> None:
        now = time.perf_counter()
        if not force and now - self.last < 0.2:
            return
        self.last = now
        frac = min(max(x / self.length, t / self.total), 1.0)
        bar = "#" * int(30 * frac)
        self.stream.write(f"\r[{bar:<30}] {100 * frac:5.1f}%  t = {t:9.0f} s  x = {x / 1000:8.3f} km")
        self.stream.flush()

    def close(self) -> None:
        self.stream.write("\n")
        self.stream.flush()


def _run(args) -> int:
    from pig_model.profile import load_profile

    from .config import load_scenario
    from .master import run_scenario
    from .report import format_summary, summarise, write_summary, write_trace

    is_ssp = str(args.scenario).endswith(".ssp")
    if is_ssp:
        from .ssp import run_ssp

        with zipfile.ZipFile(args.scenario) as z:  # the scenario file the archive carries, for the report
            scenario = load_scenario(_scenario_copy(z, args))
    else:
        scenario = load_scenario(args.scenario)
    bar = None
    if not args.quiet and sys.stderr.isatty():
        prof = load_profile(scenario.pipeline.profile)
        bar = _Progress(args.stop_time or scenario.run.stop_time, prof.length)
    try:
        if is_ssp:
            result = run_ssp(Path(args.scenario), step=args.step, stop_time=args.stop_time, progress=bar)
        else:
            result = run_scenario(scenario, step=args.step, stop_time=args.stop_time, progress=bar)
    finally:
        if bar is not None:
            bar.close()
    summary = summarise(result)
    out = Path(args.out or Path("results") / scenario.name)
    out.mkdir(parents=True, exist_ok=True)
    write_trace(result, out / "trace.csv")
    write_summary(summary, out / "summary.json")
    written = [out / "trace.csv", out / "summary.json"]
    if not args.no_plots:
        from . import plotting

        tr = result.trace
        prof = load_profile(scenario.pipeline.profile)
        title = f"{scenario.name}: {scenario.description}" if scenario.description else scenario.name
        written += [
            plotting.speed_profile_chart(tr["position"], tr["speed"], scenario.run.speed_window, prof.distance,
                                         prof.elevation, summary["stall_events"], title, out / "speed_profile.png"),
            plotting.position_chart(tr["time"], tr["position"], result.line_length, summary["arrival_time_s"],
                                    title, out / "position.png"),
            plotting.hydraulics_chart(tr["time"], tr["inlet_pressure"], tr["pressure_drop"], tr["flow_rate"],
                                      title, out / "hydraulics.png"),
        ]
    print(format_summary(summary))
    print("wrote " + ", ".join(str(p) for p in written))
    return 0


def _scenario_copy(archive: zipfile.ZipFile, args) -> Path:
    """Extract an SSP archive's ``resources/scenario.toml`` next to the output folder's parent, for its name."""
    import tempfile

    folder = Path(tempfile.mkdtemp(prefix="pig-transit-ssp-"))
    target = folder / f"{Path(args.scenario).stem}.toml"
    target.write_bytes(archive.read("resources/scenario.toml"))
    return target


def _export_ssp(args) -> int:
    from .config import load_scenario
    from .ssp import export_ssp

    path = export_ssp(load_scenario(args.scenario), Path(args.out), step=args.step, stop_time=args.stop_time)
    print(f"wrote {path}")
    return 0


def _fmu_env(args) -> int:
    from pig_transit_fmu.hostenv import fmu_host_environment, format_environment

    print(format_environment(fmu_host_environment()), end="")
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``pig-transit``."""
    ap = argparse.ArgumentParser(prog="pig-transit", description="Bypass PIG transit simulator")
    sub = ap.add_subparsers(dest="command", required=True)
    st = sub.add_parser("steady", help="steady speed against bypass diameter, with charts")
    st.add_argument("--medium", choices=BUNDLED_MAPS, default="water",
                    help="bundled force map (default water)")
    st.add_argument("--map", help="path of a force-map CSV file instead of --medium")
    st.add_argument("--density", type=float, help="fluid density [kg/m3] (default: the map's)")
    st.add_argument("--flow-velocity", type=float, default=parameters.FLOW_VELOCITY,
                    help=f"bulk fluid velocity U [m/s] (default {parameters.FLOW_VELOCITY})")
    st.add_argument("--out", default="results/steady", help="directory for the PNG charts")
    st.add_argument("--no-plots", action="store_true", help="print the table only")
    st.set_defaults(func=_steady)
    rn = sub.add_parser("run", help="co-simulate a transit scenario (default crude_trunkline)")
    rn.add_argument("scenario", nargs="?", default="crude_trunkline",
                    help="bundled scenario name or path to a scenario TOML file")
    rn.add_argument("--out", help="output directory (default results/SCENARIO)")
    rn.add_argument("--step", type=float, help="communication step [s] (default: the scenario's)")
    rn.add_argument("--stop-time", type=float, help="stop time [s] (default: the scenario's)")
    rn.add_argument("--no-plots", action="store_true", help="write trace.csv and summary.json only")
    rn.add_argument("--quiet", action="store_true", help="no progress bar")
    rn.set_defaults(func=_run)
    ex = sub.add_parser("export-ssp", help="write a scenario as an SSP 1.0 archive (FMUs, connections, values)")
    ex.add_argument("scenario", help="bundled scenario name or path to a scenario TOML file")
    ex.add_argument("--out", required=True, help="the .ssp file to write")
    ex.add_argument("--step", type=float, help="communication step [s] (default: the scenario's)")
    ex.add_argument("--stop-time", type=float, help="stop time [s] (default: the scenario's)")
    ex.set_defaults(func=_export_ssp)
    fe = sub.add_parser("fmu-env", help="print the FMU loader's override variables for a relocated install")
    fe.set_defaults(func=_fmu_env)
    return ap


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the exit status (2 for bad input, with a message on stderr)."""
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except (ValueError, MapFormatError, MapRangeError, FileNotFoundError, RuntimeError) as exc:
        print(f"pig-transit {args.command}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
