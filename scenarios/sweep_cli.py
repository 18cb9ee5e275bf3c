"""``pig-transit sweep``: run a sweep file on Dask, or redraw a sweep's report (registered by :mod:`.cli`)."""

from __future__ import annotations

import contextlib
import sys
from functools import partial
from pathlib import Path

__all__ = ["add_sweep_parser"]

RUN_GROUP = "running the sweep (not with --report)"
"""The title of ``sweep``'s argument group of the options of its runs: ``--report`` runs none, so it refuses each
(:func:`_check_report`, by :func:`~pig_transit.argtypes.options_of` that group) and its help names them. A new
option of the runs goes there."""
NO_TRANSIT_STATUS = 2
"""Exit status of a sweep (or ``--report``) none of whose runs had a transit: every one refused, failed or timed
out. The CLI's status of a refusal, as ``pig-transit run`` of one of those runs would end; its table and answer
are written all the same, and the output folder is complete."""


def _workers(text: str) -> int:
    """The argparse ``type`` of ``--workers``: a whole number from 1 to
    :func:`~pig_transit.sweep_run.most_local_workers` (a few per CPU this process may run on)."""
    from .argtypes import count
    from .sweep_run import most_local_workers

    return count("--workers", high=most_local_workers())(text)


def _check_report(args, run_options: dict[str, str]) -> None:
    """Refuse ``run_options`` (argparse ``dest``: option, those of :data:`RUN_GROUP`) given with ``--report``,
    naming both: a report runs nothing, and they would be ignored."""
    from .argtypes import refuse_ignored
    from .sweep import SweepError

    refuse_ignored(args, "report", "--report", run_options,
                   f"--report redraws the report of the runs in {args.report} and runs none",
                   advice="give {other} with a sweep file to run, not with --report", error=SweepError)


def _sweep(args, run_options: dict[str, str]) -> int:
    """``pig-transit sweep``: run a sweep file, or redraw a report (``run_options``: refused with ``--report``)."""
    from .interrupts import exit_status, ignored
    from .outputs import output_folder
    from .sweep import SweepError, load_sweep
    from .sweep_run import RunStore, SweepInterruptedError, check_pool, run_sweep

    if (args.spec is None) == (args.report is None):
        raise SweepError("give a sweep file to run, or --report DIR to redraw a sweep's results (not both)")
    if args.report is not None:
        _check_report(args, run_options)
        with output_folder(args.report, "--report", completes=False) as (out, written):  # the runs' marker stays
            return _report(RunStore(out), written, args)
    check_pool(args.workers, args.scheduler, ("--workers", "--scheduler"))
    sweep = load_sweep(args.spec)
    try:
        with output_folder(args.out or Path("results") / "sweeps" / sweep.path.stem) as (out, written):
            store = RunStore(out)  # the sweep's and its report's: each damaged runs.jsonl line warned once
            try:
                counts = run_sweep(sweep, store, workers=args.workers, scheduler=args.scheduler, traces=args.traces,
                                   limit=args.limit, chunk=args.chunk, progress=not args.quiet, written=written)
            except SweepInterruptedError:  # the table of the runs kept; the folder stays marked INCOMPLETE
                # a second Ctrl-C or SIGTERM does not cut it short; no run recorded yet: no table to write
                with ignored(), contextlib.suppress(SweepError):
                    _redraw(store, plots=False, reason="interrupted: the table and answer only")
                raise
            redo = f", {counts['redo']} timed out or lost found and run again" if counts["redo"] else ""
            print(f"{counts['ran']} runs now ({counts['failed']} failed), {counts['before']} found done{redo}, "
                  f"{counts['total']} in the sweep")
            return _report(store, written, args)
    except SweepInterruptedError as exc:
        print(f"pig-transit sweep: {exc}", file=sys.stderr)
        return exit_status(exc)


def _redraw(store, plots: bool, reason: str = "") -> list[Path]:
    """Redraw the report of the sweep in ``store`` (a :class:`~pig_transit.sweep_run.RunStore`); print its notes.

    The charts of :data:`~pig_transit.sweep_report.SWEEP_PLOTS` it did not draw are removed, saying so (and
    ``reason``, why it drew none or fewer: ``"--no-plots"``), as ``pig-transit run`` removes its own.
    """
    from .outputs import remove_stale_charts
    from .sweep_report import SWEEP_PLOTS, redraw

    notes: list[str] = []
    written = redraw(store, plots=plots, notes=notes)
    for note in notes:
        print(f"pig-transit sweep: note: {note}", file=sys.stderr)
    removed = remove_stale_charts(store.folder, SWEEP_PLOTS.values(), written, "report", reason)
    if removed:
        print(f"pig-transit sweep: {removed}", file=sys.stderr)
    return written


def _report(store, written: list, args) -> int:
    """Redraw the report of the sweep in ``store``, print its answer and files; the exit status: 0, or
    :data:`NO_TRANSIT_STATUS` with a line on stderr if no run had a transit
    (:func:`~pig_transit.sweep_report.no_transit`)."""
    from .sweep_report import no_transit

    written += _redraw(store, plots=not args.no_plots, reason="--no-plots" if args.no_plots else "")
    print((store.folder / "answer.txt").read_text(encoding="utf-8"), end="")
    print("wrote " + ", ".join(str(p) for p in written if p.name != "sweep.json"))
    why = no_transit(store)
    if why:
        print(f"pig-transit sweep: error: {why}", file=sys.stderr)
        return NO_TRANSIT_STATUS
    return 0


def add_sweep_parser(sub) -> None:
    """Add the ``sweep`` subcommand to the ``pig-transit`` subparsers ``sub``."""
    from .argtypes import count, options_of

    sw = sub.add_parser("sweep", help="run a design sweep or Monte-Carlo study (Dask), or redraw its report")
    sw.add_argument("spec", nargs="?", help="sweep TOML file (see pig_transit.sweep)")
    report = sw.add_argument("--report", metavar="DIR")
    runs = sw.add_argument_group(RUN_GROUP)
    runs.add_argument("--out", help="output folder (default results/sweeps/SPEC); a rerun does only missing runs "
                                    "and those timed out or lost")
    runs.add_argument("--workers", type=_workers, metavar="N",
                      help="local worker processes, 1 to 4 per CPU this process may run on (its CPU affinity, "
                           "else os.cpu_count()); default: one per such CPU; not with --scheduler")
    runs.add_argument("--scheduler", metavar="ADDRESS",
                      help="run on the dask.distributed scheduler at ADDRESS, on its cluster's own workers")
    runs.add_argument("--traces", action="store_true", help="keep a thinned trace per run in OUT/traces/")
    runs.add_argument("--limit", type=count("--limit"), metavar="N", help="do at most N >= 1 runs now")
    runs.add_argument("--chunk", type=count("--chunk"), metavar="N",
                      help="runs per Dask task, >= 1 (default: about 2 s of runs, fewer towards the end)")
    runs.add_argument("--quiet", action="store_true", help="no progress bar of the runs (a report draws none)")
    sw.add_argument("--no-plots", action="store_true", help="results table and answer only")
    run_options = options_of(runs)
    report.help = (f"redraw the table, answer and plots of the sweep in DIR (no run: not with "
                   f"{', '.join(run_options.values())})")
    sw.set_defaults(func=partial(_sweep, run_options=run_options))
