"""The ``pig-transit`` command line.

``pig-transit run``: co-simulate a transit scenario or an SSP archive
(``--list`` names the bundled scenarios) and write ``trace.csv``,
``summary.json`` and plots. ``pig-transit export-ssp``: a scenario as an SSP
1.0 archive.
``pig-transit steady``: steady speed against bypass diameter, stall diameter,
bypass sizing (``--target-speed``), design chart and force-balance chart.
``pig-transit fmu-env``: the FMU loader's override variables, for FMUs whose
Python install has moved.

Every numeric argument is range-checked (the message names the argument,
the value and what is allowed); nothing is replaced by a default. Options one
of which would be ignored (``steady --map`` with ``--medium``, ``run --list``
with a scenario) are refused naming both; an option a subcommand does not
have is refused by that subcommand, under its usage (:class:`_Parser`). Exit
status: 0 done, 2 bad input or a refusal (a sweep: also none of its runs had a transit), 130 interrupted
(Ctrl-C), 143 terminated (SIGTERM, which stops a command as Ctrl-C does: the output folder stays marked
``INCOMPLETE``).
Each subcommand is one ``_add_*`` function registered in :func:`build_parser`.
"""

from __future__ import annotations

import argparse
import signal
import sys
import tempfile
import time
from contextlib import ExitStack
from functools import partial
from pathlib import Path

# Only the standard library and interrupts.py here: main installs the SIGTERM handler before anything heavy is
# imported (numpy, the models, argparse's option types), inside the commands and the parser's build.
from .interrupts import deferred, exit_status, signal_of, stopped, terminable

__all__ = ["main", "build_parser"]

TABLE_ROWS = 13
"""Rows of the printed steady table, spread evenly over the map's bypass-diameter range."""
CHART_POINTS = 61
"""Points of the design chart's curve over the map's bypass-diameter range."""
STEADY_MEDIUM = "water"
"""The bundled map of ``steady`` without ``--medium`` or ``--map``."""
STEADY_OUT = "results/steady"
"""The folder of ``steady``'s charts without ``--out``."""
WARNINGS_SHOWN = 5
"""Most distinct FMU warnings ``pig-transit run`` prints for a run (each FMU warns once per episode)."""
TIME_OPTIONS = ("--step", "--stop-time")
"""The options of ``run`` and ``export-ssp`` for the step and the stop time: how a refusal of either names it."""
RUN_GROUP = "what to run and how (not with --list)"
"""The title of ``run``'s argument group of every argument but ``--list``: ``--list`` runs none, so it refuses
each (:func:`_run`, by :func:`~pig_transit.argtypes.options_of` that group). A new ``run`` option goes there."""
RUN_PLOTS = {"speed_profile": "speed_profile.png", "speed_time": "speed_time.png", "position": "position.png",
             "hydraulics": "hydraulics.png", "pressure_space_time": "pressure_space_time.png",
             "bypass": "bypass.png"}
"""Every chart ``pig-transit run`` may draw: its file in the output folder. A run removes those it did not
draw (``--no-plots``: all), so the folder never shows an earlier run's charts beside this run's outputs."""


class _Progress:
    """A one-line progress bar on stderr for ``run_scenario(progress=...)``; redrawn at most every 0.2 s."""

    def __init__(self, total_time: float, length: float, stream=None):
        self.stream = stream or sys.stderr
        self.total, self.length, self.last = total_time, length, 0.0

    def __call__(self, t: float, x: float) -> None:
        now = time.perf_counter()
        if now - self.last < 0.2:
            return
        self.last = now
        frac = min(max(x / self.length, t / self.total), 1.0)
        bar = "#" * int(30 * frac)
        self.stream.write(f"\r[{bar:<30}] {100 * frac:5.1f}%  t = {t:9.0f} s  x = {x / 1000:8.3f} km")
        self.stream.flush()

    def close(self) -> None:
        self.stream.write("\n")
        self.stream.flush()


# -- steady ------------------------------------------------------------------------------------------------------
def _steady_table(fmap, label: str, u: float) -> list[str]:
    """The lines of the steady table; computed whole first, so a refused ``u`` prints nothing."""
    import numpy as np

    from pig_model.steady import steady_speed

    lo, hi = fmap.d_range
    rows = [(d, steady_speed(fmap, d, u)) for d in np.linspace(lo, hi, TABLE_ROWS)]
    return [f"Steady speed of a bypass PIG, {label}, density {fmap.density} kg/m3, U = {u} m/s",
            f"{'bypass_diameter [m]':>20} {'speed [m/s]':>12} {'friction [N]':>14}  state",
            *(f"{d:20.4f} {r.speed:12.4f} {r.friction_force:14.4g}  {'stalled' if r.stalled else 'moving'}"
              for d, r in rows)]


def _steady_charts(fmap, label: str, u: float, d_stall, sized, folder: Path, written: list[Path]) -> None:
    """Draw the design and force-balance charts into ``folder``, each added to ``written`` once it is there."""
    import numpy as np

    from pig_model.steady import steady_speed

    from . import plotting

    lo, hi = fmap.d_range
    grid = np.linspace(lo, hi, CHART_POINTS)
    v = np.array([steady_speed(fmap, d, u).speed for d in grid])
    written.append(plotting.design_chart(label, grid, v, d_stall, u, folder / "design_chart.png", sized))
    speeds = np.linspace(0.0, u, 141)
    forces, steady = {}, {}
    for d in np.round(np.linspace(lo, hi, 6)[1:-1], 3):
        F, f, _, _ = fmap.forces(d, np.clip(u - speeds, *fmap.w_range))
        forces[d] = (F, f)
        r = steady_speed(fmap, d, u)
        steady[d] = (r.speed, r.friction_force)
    written.append(plotting.force_balance_chart(speeds, forces, steady, label, folder / "force_balance.png"))


def _steady_map(args):
    """``(label, map)`` of ``steady``: the ``--map`` file (a path, never a bundled name), else the ``--medium``
    (default :data:`STEADY_MEDIUM`), each at ``--density``; ``--map`` with ``--medium`` is refused."""
    from .argtypes import refuse_ignored

    refuse_ignored(args, "map", "--map", {"medium": "--medium"},
                   "--map is the force map to use instead of a bundled one")
    if args.map is not None:
        from pig_model.mapio import read_map

        return str(args.map), read_map(args.map, density=args.density)
    from pig_model.mapio import load_map

    medium = args.medium or STEADY_MEDIUM
    return medium, load_map(medium, density=args.density)


def _steady_lines(fmap, label: str, args) -> tuple[list[str], float, float | None, tuple | None]:
    """``(lines, flow velocity [m/s] checked, stall diameter [m] or None, (target speed, its bypass diameter) or
    None)`` of ``steady``;
    every figure computed (and any input refused, named by its option) before a line prints."""
    from pig_model.steady import bypass_for_speed, check_flow_velocity, stall_diameter, steady_speed

    u = check_flow_velocity(fmap, args.flow_velocity, "--flow-velocity")
    lines = _steady_table(fmap, label, u)
    d_stall = stall_diameter(fmap, u)
    lines.append("stall diameter: none inside the map" if d_stall is None
                 else f"stall diameter: {d_stall:.4f} m (the PIG does not move for larger d)")
    sized = None
    if args.target_speed is not None:
        d = bypass_for_speed(fmap, args.target_speed, u, name="--target-speed")
        sized = (args.target_speed, d)
        lines.append(f"bypass sizing: d = {d:.4f} m gives a steady {args.target_speed} m/s in U = {u} m/s "
                     f"(check: {steady_speed(fmap, d, u).speed:.4f} m/s)")
    return lines, u, d_stall, sized


def _steady(args) -> int:
    """``pig-transit steady``: the output folder is taken first (unless ``--no-plots``), so one that cannot be
    used is refused before the table is computed or printed; a refused input leaves no folder behind."""
    from .argtypes import refuse_ignored
    from .outputs import output_folder

    refuse_ignored(args, "no_plots", "--no-plots", {"out": "--out"}, "--no-plots prints the table and draws no chart")
    label, fmap = _steady_map(args)
    with ExitStack() as stack:
        folder = None
        if not args.no_plots:
            with deferred():  # as run's: a signal as the folder is marked waits until main's message can name it
                folder, written = stack.enter_context(output_folder(args.out or STEADY_OUT))
                args.marked = folder
        lines, u, d_stall, sized = _steady_lines(fmap, label, args)
        print("\n".join(lines))
        if folder is not None:
            _steady_charts(fmap, label, u, d_stall, sized, folder, written)
            print("wrote " + ", ".join(str(p) for p in written))
    return 0


def _add_steady(sub) -> None:
    from pig_model import parameters
    from pig_model.mapio import BUNDLED_MAPS

    from .argtypes import file_in, number

    st = sub.add_parser("steady", help="steady speed against bypass diameter, bypass sizing, charts")
    st.add_argument("--medium", choices=BUNDLED_MAPS,
                    help=f"bundled force map (default {STEADY_MEDIUM}); not with --map")
    st.add_argument("--map", type=file_in("--map", f"a force-map CSV file (a bundled map: --medium "
                                                   f"{' or '.join(BUNDLED_MAPS)})"),
                    help="path of a force-map CSV file instead of a bundled --medium")
    st.add_argument("--density", type=number("--density", "kg/m3"), help="fluid density [kg/m3] (default: the map's)")
    st.add_argument("--flow-velocity", type=number("--flow-velocity", "m/s"), default=parameters.FLOW_VELOCITY,
                    help=f"bulk fluid velocity U [m/s], > 0 and inside the map (default {parameters.FLOW_VELOCITY})")
    st.add_argument("--target-speed", type=number("--target-speed", "m/s"),
                    help="size the bypass for this steady PIG speed [m/s]")
    st.add_argument("--out", help=f"folder for the PNG charts (default {STEADY_OUT}); not with --no-plots")
    st.add_argument("--no-plots", action="store_true", help="print the table only")
    st.set_defaults(func=_steady)


# -- run ---------------------------------------------------------------------------------------------------------
def _list_scenarios() -> int:
    from .config import DEFAULT_SCENARIO, SCENARIO_DESCRIPTIONS, load_scenario

    print("bundled scenarios (pig-transit run NAME); each launches from rest unless pig.initial_speed says otherwise:")
    for name, what in SCENARIO_DESCRIPTIONS.items():
        sc = load_scenario(name)
        mark = " (default)" if name == DEFAULT_SCENARIO else ""
        print(f"  {name:<16} {what}{mark}\n  {'':<16} step {sc.run.step:g} s, stop time {sc.run.stop_time:g} s")
    return 0


def _fmus() -> Path:
    """The built FMUs; on first use (nothing in the cache for these sources) say that they are being built, where."""
    from pig_transit_fmu import build

    def announce(target: Path) -> None:
        print(f"pig-transit: building the FMUs ({', '.join(build.FMUS)}) into {target} (first use of these "
              "sources; set PIG_TRANSIT_CACHE to build elsewhere)", file=sys.stderr, flush=True)

    return build.ensure_built(announce=announce)


def _load(args, scratch: ExitStack):
    """The scenario to report on: the named one, or the one an SSP archive carries (named after the archive,
    extracted into a temporary folder that ``scratch`` removes: its files are what the plots read).

    An archive is checked here, before any output folder exists: a file that is not a valid SSP archive is
    refused naming it (a :class:`~pig_transit.config.ScenarioError`, exit status 2).
    """
    if args.archive:
        from .ssp import archive_scenario

        folder = scratch.enter_context(tempfile.TemporaryDirectory(prefix="pig-transit-ssp-"))
        return archive_scenario(Path(args.scenario), Path(folder))
    from .config import load_scenario

    return load_scenario(args.scenario)


def _simulate(scenario, args, fmu_dir):
    from pig_model.profile import load_profile

    from .master import run_scenario

    bar = None
    if not args.quiet and sys.stderr.isatty():
        t_stop = scenario.run.stop_time if args.stop_time is None else args.stop_time
        if args.archive and args.stop_time is None:
            from .ssp import experiment

            t_stop = experiment(Path(args.scenario))[1]  # the archive's stop time, not its scenario file's
        bar = _Progress(t_stop, load_profile(scenario.pipeline.profile).length)
    try:
        if args.archive:
            from .ssp import run_ssp

            return run_ssp(Path(args.scenario), step=args.step, stop_time=args.stop_time, progress=bar,
                           time_names=TIME_OPTIONS)
        return run_scenario(scenario, step=args.step, stop_time=args.stop_time, fmu_dir=fmu_dir, progress=bar,
                            time_names=TIME_OPTIONS)
    finally:
        if bar is not None:
            bar.close()


def _print_warnings(result) -> None:
    """Print the FMUs' distinct warnings of the run to stderr, at most :data:`WARNINGS_SHOWN` (the rest counted):
    the summary reports the time outside the force map, not the inputs the PIG FMU names."""
    warned = result.warnings()
    for text in warned[:WARNINGS_SHOWN]:
        print(f"pig-transit run: warning from {text}", file=sys.stderr)
    if len(warned) > WARNINGS_SHOWN:
        print(f"pig-transit run: {len(warned) - WARNINGS_SHOWN} more FMU warnings not shown", file=sys.stderr)


def _step_name(scenario, args) -> str:
    """The step as it came, for the step check's refusal: ``--step``, the archive's SSD field, or the scenario
    file's ``run.step``."""
    if args.step is not None:
        return TIME_OPTIONS[0]
    if args.archive:
        from .ssp import archive_time_names

        return archive_time_names(args.scenario)[0]
    from .master import scenario_time_names

    return scenario_time_names(scenario)[0]


def _step_check(scenario, result, args, fmu_dir) -> dict:
    from .config import BUNDLED_SCENARIOS, scenario_path
    from .stepcheck import check_step

    archive = args.archive
    own_step = args.step is None or args.step == scenario.run.step
    if (not archive and scenario.name in BUNDLED_SCENARIOS and scenario.path == scenario_path(scenario.name)
            and own_step):
        return {"checked": False, "reason": "a bundled scenario at its own step, verified by tests/test_stepcheck.py"}
    if args.no_step_check:
        print(f"pig-transit run: step {result.step} s not checked (--no-step-check)", file=sys.stderr)
        return {"checked": False, "reason": "--no-step-check"}
    print(f"pig-transit run: checking the step: the same run at {result.step / 2} s", file=sys.stderr, flush=True)
    rerun = None
    if archive:  # the archive again, at its own stop time unless --stop-time: like with like
        from .ssp import run_ssp

        def rerun(step: float):
            return run_ssp(Path(args.scenario), step=step, stop_time=args.stop_time)
    return check_step(scenario, result, fmu_dir, stop_time=args.stop_time, rerun=rerun,
                      step_name=_step_name(scenario, args))


def _plots(scenario, result, summary, folder: Path) -> list[Path]:
    import numpy as np

    from pig_model.profile import load_profile

    from . import plotting
    from .report import launch_end, profile_columns

    tr = result.trace
    prof = load_profile(scenario.pipeline.profile)
    title = f"{scenario.name}: {scenario.description}" if scenario.description else scenario.name
    stalls, window = summary["stalls"], scenario.run.speed_window
    k_launch, t_launch = launch_end(result)
    files = {key: folder / name for key, name in RUN_PLOTS.items()}
    paths = [
        plotting.speed_profile_chart(tr["position"], tr["speed"], window, prof.distance, prof.elevation, stalls,
                                     title, files["speed_profile"]),
        plotting.speed_time_chart(tr["time"], tr["speed"], window, stalls, t_launch, title, files["speed_time"]),
        plotting.position_chart(tr["time"], tr["position"], result.line_length, summary["arrival_time [s]"], title,
                                files["position"]),
        plotting.hydraulics_chart(tr, k_launch, title, files["hydraulics"]),
    ]
    profile = profile_columns(tr)
    if profile:
        distance = np.linspace(0.0, result.line_length, len(profile))
        paths.append(plotting.pressure_space_time_chart(tr["time"], distance, np.stack([tr[k] for k in profile], 1),
                                                        tr["position"], title, files["pressure_space_time"]))
    c = scenario.pig.controller
    if c is not None:
        paths.append(plotting.bypass_chart(tr["time"], tr["bypass_diameter"], tr["speed"], c.set_point,
                                           (c.d_min, c.d_max), title, files["bypass"]))
    return paths


def _run(args, list_ignores: dict[str, str]) -> int:
    """``pig-transit run``; ``list_ignores``: the arguments ``--list`` would ignore (argparse ``dest``: how a
    refusal names it, those of :data:`RUN_GROUP`), refused with it."""
    from .argtypes import refuse_ignored
    from .config import DEFAULT_SCENARIO
    from .ssp import is_archive

    refuse_ignored(args, "list", "--list", list_ignores, "--list names the bundled scenarios and runs none")
    if args.list:
        return _list_scenarios()
    args.scenario = DEFAULT_SCENARIO if args.scenario is None else args.scenario
    args.archive = is_archive(args.scenario)  # by its name (.ssp) or its zip signature, not read as TOML
    with ExitStack() as scratch:
        return _run_scenario(args, _load(args, scratch))


def _run_scenario(args, scenario) -> int:
    from .outputs import atomic_file, output_folder, remove_stale_charts
    from .report import format_summary, summarise, summary_json, write_trace

    out = Path(args.out) if args.out else Path("results") / scenario.name
    if not args.archive:  # before any folder or FMU build (an archive's own times: checked as it is run)
        from .master import checked_times

        checked_times(scenario, args.step, args.stop_time, TIME_OPTIONS)
    with ExitStack() as stack:
        with deferred():  # a signal as the folder is marked waits until main's message can name it
            folder, written = stack.enter_context(output_folder(out, record="summary.json"))
            args.marked = folder  # for main's message: from here an interruption leaves this folder INCOMPLETE
        fmu_dir = None if args.archive else _fmus()  # an archive carries its FMUs
        result = _simulate(scenario, args, fmu_dir)
        _print_warnings(result)
        step_check = _step_check(scenario, result, args, fmu_dir)
        summary = summarise(result) | {"step_check": step_check}
        with atomic_file(folder / "trace.csv") as fh:
            write_trace(result, fh)
        written.append(folder / "trace.csv")
        if not args.no_plots:
            written.extend(_plots(scenario, result, summary, folder))
        removed = remove_stale_charts(folder, RUN_PLOTS.values(), written, "run",
                                      "--no-plots" if args.no_plots else "")
        if removed:
            print(f"pig-transit run: {removed}", file=sys.stderr)
        summary["complete"] = True  # written last: the folder holds every output of this run
        with atomic_file(folder / "summary.json") as fh:
            fh.write(summary_json(summary))
        written.append(folder / "summary.json")
    print(summary_json(summary) if args.json else format_summary(summary), end="\n" if not args.json else "")
    print("wrote " + ", ".join(str(p) for p in written), file=sys.stderr if args.json else sys.stdout)
    return 0


def _add_run(sub) -> None:
    from .argtypes import number, options_of

    parser = sub.add_parser("run", help="co-simulate a transit scenario (default crude_trunkline; --list names them)")
    parser.add_argument("--list", action="store_true", help="name the bundled scenarios and what each shows")
    rn = parser.add_argument_group(RUN_GROUP)
    rn.add_argument("scenario", nargs="?",
                    help="bundled scenario name (default crude_trunkline), path to a scenario TOML file, or an SSP "
                         "archive (a .ssp file, or any zip file: told by its signature)")
    rn.add_argument("--out", help="output directory (default results/SCENARIO)")
    rn.add_argument("--step", type=number("--step", "s"),
                    help="communication step [s], > 0 (default: the scenario's)")
    rn.add_argument("--stop-time", type=number("--stop-time", "s"),
                    help="stop time [s], > 0 (default: the scenario's)")
    rn.add_argument("--no-step-check", action="store_true",
                    help="skip the step-halving check of a step other than a bundled scenario's own")
    rn.add_argument("--no-plots", action="store_true", help="write trace.csv and summary.json only")
    rn.add_argument("--json", action="store_true", help="print summary.json to stdout instead of the summary text")
    rn.add_argument("--quiet", action="store_true", help="no progress bar")
    parser.set_defaults(func=partial(_run, list_ignores=options_of(rn)))


# -- export-ssp ------------------------------------------------------------------------------------------------
def _export_ssp(args) -> int:
    from .config import load_scenario
    from .ssp import export_ssp

    scenario = load_scenario(args.scenario)
    path = export_ssp(scenario, Path(args.out), step=args.step, stop_time=args.stop_time, time_names=TIME_OPTIONS,
                      out_option="--out")
    print(f"wrote {path}")
    held, step = scenario.run.held_step, args.step or scenario.run.step
    if held is not None and held < step:
        print(f"pig-transit export-ssp: note: {scenario.name} steps at run.held_step = {held!r} s while the PIG is "
              f"held or in a transient; `pig-transit run {path}` does too, but hosts that step at the archive's "
              f"fixed step (OSP libcosim, ecos) do not: export with --step {held!r} for them", file=sys.stderr)
    return 0


def _ssp_out(text: str) -> Path:
    """The argparse ``type`` of ``export-ssp --out``: a file to write (:func:`~pig_transit.argtypes.file_out`)
    whose name ends in ``.ssp`` in any case; refused, never renamed: the file written is the file named."""
    from .argtypes import file_out
    from .ssp import SUFFIX  # here, not as the parser is built: the SSP module imports the master

    return file_out("--out", SUFFIX, "an SSP archive")(text)


def _add_export_ssp(sub) -> None:
    from .argtypes import number

    ex = sub.add_parser("export-ssp", help="write a scenario as an SSP 1.0 archive (FMUs, connections, values)")
    ex.add_argument("scenario", help="bundled scenario name or path to a scenario TOML file")
    ex.add_argument("--out", type=_ssp_out, required=True, help="the SSP archive to write: a name ending in .ssp")
    ex.add_argument("--step", type=number("--step", "s"), help="communication step [s] (default: the scenario's)")
    ex.add_argument("--stop-time", type=number("--stop-time", "s"), help="stop time [s] (default: the scenario's)")
    ex.set_defaults(func=_export_ssp)


# -- fmu-env -----------------------------------------------------------------------------------------------------
def _fmu_env(args) -> int:
    from pig_transit_fmu.hostenv import fmu_host_environment, format_environment

    print(format_environment(fmu_host_environment()), end="")
    return 0


def _add_fmu_env(sub) -> None:
    fe = sub.add_parser("fmu-env", help="print the FMU loader's override variables for a relocated install")
    fe.set_defaults(func=_fmu_env)


def _map_orifice(args, names: dict[str, str]) -> int:
    """``pig-transit map orifice``: write the orifice-law map (atomically); ``names``: how a refusal names each
    input of :func:`~pig_model.orifice.orifice_map`, its option (those of the parser, argparse ``dest``: option)."""
    from pig_model.mapio import format_map
    from pig_model.orifice import orifice_map

    from .outputs import atomic_file

    fmap = orifice_map(args.holes, args.hole_diameter, args.loss_coefficient, args.pipe_diameter, args.density,
                       args.medium, args.max_slip, names=names)
    with atomic_file(args.out, option="--out") as fh:  # its folders created, as export-ssp's
        fh.write(format_map(fmap))
    print(f"wrote {args.out}: d = {fmap.d[0]:.4f} to {fmap.d[-1]:.4f} m, slip {fmap.w_range[0]:g} to "
          f"{fmap.w_range[1]:g} m/s")
    return 0


def _add_map(sub) -> None:
    from pig_model.orifice import MAX_SLIP

    from .argtypes import count, file_out, metadata_text, number, options_of

    mp = sub.add_parser("map", help="write a force map from a law")
    laws = mp.add_subparsers(dest="law", required=True)
    orf = laws.add_parser("orifice", help="orifice law dp = K (rho/2) (Q_bypass/A_holes)^2 (pig_model/orifice.py)")
    orf.add_argument("--holes", type=count("--holes"), required=True,
                     help="number of bypass holes")
    orf.add_argument("--hole-diameter", type=number("--hole-diameter", "m"), required=True,
                     help="diameter of each hole [m]")
    orf.add_argument("--loss-coefficient", type=number("--loss-coefficient", "1"), required=True,
                     help="orifice loss coefficient K [1]")
    orf.add_argument("--pipe-diameter", type=number("--pipe-diameter", "m"), required=True, help="pipe bore [m]")
    orf.add_argument("--density", type=number("--density", "kg/m3"), required=True,
                     help="reference density of the map [kg/m3]")
    orf.add_argument("--medium", type=metadata_text("--medium", "# medium: NAME"), default="gas",
                     help="medium name written into the map (default gas): printable, no space at either end")
    orf.add_argument("--max-slip", type=number("--max-slip", "m/s", low=1.0), default=MAX_SLIP,
                     help=f"largest slip velocity [m/s] (default {MAX_SLIP:g})")
    orf.add_argument("--out", type=file_out("--out"), required=True, help="the map CSV to write")
    orf.set_defaults(func=partial(_map_orifice, names=options_of(orf)))


class _Parser(argparse.ArgumentParser):
    """An argument parser that refuses the arguments it does not know itself, so that a subcommand's refusal
    names the subcommand and shows its usage (``pig-transit steady: error: unrecognized arguments: --quiet``);
    argparse leaves them to the top parser, which names neither. Its subcommands' parsers are of this class too
    (argparse makes them of their parent's)."""

    def parse_known_args(self, args=None, namespace=None):
        namespace, extras = super().parse_known_args(args, namespace)
        if extras:
            self.error(f"unrecognized arguments: {' '.join(extras)}")
        return namespace, extras


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``pig-transit``: one ``_add_*`` call per subcommand."""
    from .sweep_cli import add_sweep_parser

    ap = _Parser(prog="pig-transit", description="Bypass PIG transit simulator")
    sub = ap.add_subparsers(dest="command", required=True)
    for add in (_add_run, _add_steady, _add_export_ssp, _add_map, _add_fmu_env, add_sweep_parser):
        add(sub)
    return ap


def _refusals() -> tuple:
    """The exceptions a command reports as one error line, exit status 2 (imported once one is raised)."""
    from pig_model.forcemap import MapFormatError, MapRangeError

    from .outputs import OutputFileError, OutputFolderError

    return (ValueError, MapFormatError, MapRangeError, FileNotFoundError, RuntimeError, OutputFolderError,
            OutputFileError)


def _marked(args) -> Path | None:
    """The output folder a stopped command leaves marked ``INCOMPLETE``: None before the run took one, or if
    its marker is gone (the signal came as the folder was completed, its outputs all written)."""
    from .outputs import MARKER

    marked = getattr(args, "marked", None)
    return marked if marked is not None and (Path(marked) / MARKER).exists() else None


def _command(args) -> str:
    """How a message names the command, as typed: ``pig-transit steady``, ``pig-transit map orifice``
    (``pig-transit`` alone before the arguments are parsed)."""
    return " ".join(["pig-transit", *(word for word in (args.command, getattr(args, "law", None)) if word)])


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the exit status (2 bad input or a refusal, 130 Ctrl-C, 143 SIGTERM).

    SIGTERM stops a command as Ctrl-C does (:func:`~pig_transit.interrupts.terminable`, installed before the
    arguments are parsed): the same message (``terminated (SIGTERM)`` for ``interrupted``), the output folder
    left marked ``INCOMPLETE``, a sweep's table of the runs done kept; the exit status is 128 + the signal
    number. While the arguments are parsed (which imports numpy and the models for the option types and
    defaults) either signal is held back (:func:`~pig_transit.interrupts.deferred`), then raised: an import
    is never cut short, and the message names the command. Only arguments argparse refuses (``--help``
    too) end the command before it is raised.
    """
    args = argparse.Namespace(command=None)
    try:
        with terminable():
            with deferred():  # the parser's imports (numpy, the models) are not cut short: raised once parsed
                args = build_parser().parse_args(argv)
            return args.func(args)
    except KeyboardInterrupt as exc:
        marked = _marked(args)
        where = f"; {marked} is marked INCOMPLETE" if marked is not None else ""
        echo = "\n" if signal_of(exc) == signal.SIGINT else ""  # off the line of the terminal's ^C
        print(f"{echo}{_command(args)}: {stopped(exc)}{where}", file=sys.stderr)
        return exit_status(exc)
    except _refusals() as exc:
        print(f"{_command(args)}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
