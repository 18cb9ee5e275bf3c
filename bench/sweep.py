"""Sweep machinery costs against plain paper_water runs measured in the same run (issue 14, performance).

``python bench/sweep.py [--runs N] [--rounds R] [--memory-runs M] [--workers W]``, R interleaved rounds
(medians reported) of:

* **baseline:** ``run_scenario(paper_water)`` in a loop in this process on FMU instances reset between runs
  (``FmuInstances``), as a sweep worker runs them;
* **serial:** a sweep of N paper_water runs on a one-worker LocalCluster made as the local pool makes it
  (``local_cluster``, warmed up), through its scheduler address;
* **parallel:** the same N runs on a W-worker LocalCluster (the ``--scheduler`` path).

A sweep's wall time is a fixed part (connecting to the scheduler, the plan, the output folder, the first
task's dispatch, the last task's tail) plus the runs. **Steady state** is the throughput between the
10th and the 90th percentile of the runs' finish times (each record's ``finished_unix_time [s]``), where every
worker is busy: the fixed part is the rest of the wall time, printed in seconds. The serial steady state
against the in-process baseline is the per-run overhead (dispatch, reset, summary, envelope, the append
to runs.jsonl), target <= 10 %; parallel efficiency is the steady-state throughput over W times the serial
one, target >= 85 %. The whole-sweep efficiency, fixed part included, is printed beside it: the parallel
sweep has half the runs' time and the same fixed part, so with a few seconds of runs it understates the
steady state. **Busy** is the workers' run time over W times the steady-state span: below 100 % the
workers waited for work (dispatch); a run time above the serial one means they ran slower (the cores
shared with the driver, the scheduler and other processes).

Then once: the default local pool (``run_sweep(workers=W)``): its cluster start (LocalCluster and client
up, seconds) timed alone, and a sweep of N runs starting its own cluster (whole and steady state); the
resident memory of one warmed-up worker (the serial rounds' worker) and of a fresh one (its own
``local_cluster(1)``) over M runs each (from each run's record), from run 10 to run M and over the last
half; and, for
comparison, in this process, runs on fresh instances of FMUs extracted once and runs extracting the FMUs
(as ``pig-transit run``), measured last (fresh instances run the slave scripts again in this process), with
the resident memory each run on fresh instances leaves behind beside a run on reset ones.

On a machine shared with other work the efficiency is a lower bound: the W workers compete for the
cores with everything else (the load average is printed).
"""

import argparse
import contextlib
import math
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from common import finish, machine

from pig_transit.config import load_scenario
from pig_transit.master import FmuInstances, extract_fmus, run_scenario
from pig_transit.report import summarise
from pig_transit.sweep import load_sweep
from pig_transit.sweep_run import RunStore, client_for, local_cluster, run_sweep
from pig_transit_fmu.build import ensure_built

SPEC = """[sweep]
base = "paper_water"
[grid]
pig.mass = {{start = 1400.0, stop = 1600.0, num = {n}}}
"""


def _sweep(folder: Path, n: int):
    path = folder / f"bench-{n}.toml"
    path.write_text(SPEC.format(n=n))
    return load_sweep(path)


def _cpu() -> float:
    """CPU seconds of this process (driver, scheduler, nannies) and its children (the workers)."""
    import psutil

    me = psutil.Process()
    total = 0.0
    for p in (me, *me.children(recursive=True)):
        with contextlib.suppress(psutil.Error):
            t = p.cpu_times()
            total += t.user + t.system
    return total


def _in_process(n: int, **kw) -> tuple[float, float, float]:
    """Median wall seconds, mean CPU seconds and mean growth of this process's resident memory [B] per paper_water
    run of ``run_scenario(..., **kw)`` in this process (after one run)."""
    import psutil

    sc = load_scenario("paper_water")
    summarise(run_scenario(sc, **kw))
    times = []
    me = psutil.Process()
    c0, rss0 = time.process_time(), me.memory_info().rss
    for _ in range(n):
        t0 = time.perf_counter()
        summarise(run_scenario(sc, **kw))
        times.append(time.perf_counter() - t0)
    return statistics.median(times), (time.process_time() - c0) / n, (me.memory_info().rss - rss0) / n


def _timed_sweep(sweep, out: Path, **kw) -> dict:
    """One sweep into a fresh folder ``out``: per run whole and steady state, fixed part, busy, run time."""
    c0, t0 = _cpu(), time.perf_counter()
    counts = run_sweep(sweep, out, progress=False, **kw)
    wall = time.perf_counter() - t0
    cpu = _cpu() - c0
    assert counts["failed"] == 0, counts
    recs = list(RunStore(out).records().values())
    done = sorted(r["finished_unix_time [s]"] for r in recs)
    lo, hi = int(0.1 * len(done)), int(0.9 * len(done))
    span = done[hi] - done[lo] if hi > lo else wall
    run = span / (hi - lo) if hi > lo else wall / len(done)
    workers = len({r["worker"] for r in recs})
    in_span = sum(r["run_wall_time [s]"] for r in recs if done[lo] < r["finished_unix_time [s]"] <= done[hi])
    return {"run": run, "whole": wall / len(done), "fixed": wall - len(done) * run,
            "busy": in_span / (workers * span) if hi > lo else math.nan,
            "runtime": statistics.median(r["run_wall_time [s]"] for r in recs), "cpu": cpu / len(done)}


def _rounds(args, tmp: Path, fmu_dir: Path, extracted: Path) -> dict:
    """Interleaved rounds of: baseline loop, serial sweep (1 worker), parallel sweep (W workers); medians."""
    w = args.workers
    sweep = _sweep(tmp, args.runs)
    rows = []
    with local_cluster(1) as one, local_cluster(w) as many, FmuInstances(extracted) as pool:
        for c in (one, many):  # warm-up: workers import, find and extract the FMUs, make their instances
            _timed_sweep(_sweep(tmp, 2 * w), tmp / f"warm-{len(c.workers)}", scheduler=c.scheduler_address,
                         fmu_dir=fmu_dir)
        for r in range(args.rounds):
            row = dict(zip(("reset", "reset_cpu", "reset_rss"), _in_process(max(3, args.runs // 10),
                                                                             instances=pool), strict=True))
            for name, c in (("serial", one), ("parallel", many)):
                got = _timed_sweep(sweep, tmp / f"{name}-{r}", scheduler=c.scheduler_address, fmu_dir=fmu_dir)
                row |= {f"{name}_{k}": v for k, v in got.items()}
            rows.append(row)
        _timed_sweep(_sweep(tmp, args.memory_runs), tmp / "memory", scheduler=one.scheduler_address,
                     fmu_dir=fmu_dir)
    with local_cluster(1) as fresh:
        _timed_sweep(_sweep(tmp, args.memory_runs), tmp / "memory-fresh", scheduler=fresh.scheduler_address,
                     fmu_dir=fmu_dir)
    return {k: statistics.median(row[k] for row in rows) for k in rows[0]}


def _pool(args, tmp: Path, fmu_dir: Path) -> dict:
    """The default local pool: its cluster start [s] alone, then a sweep of N runs starting its own cluster."""
    t0 = time.perf_counter()
    with client_for(args.workers) as client:
        start = time.perf_counter() - t0
        client.run(os.getpid)  # every worker answers
    return {"start": start} | _timed_sweep(_sweep(tmp, args.runs), tmp / "pool", workers=args.workers,
                                           fmu_dir=fmu_dir)


def _memory(folder: Path) -> tuple[int, float, float, float]:
    """Runs, resident memory at run 10, half-way and at the last run [MB], of the worker that did most runs."""
    recs = sorted(RunStore(folder).records().values(), key=lambda r: r["run"])
    by_worker: dict = {}
    for r in recs:
        by_worker.setdefault(r["worker"], []).append(r["worker_rss [B]"] / 1e6)
    rss = max(by_worker.values(), key=len)
    return len(rss), rss[min(9, len(rss) - 1)], rss[len(rss) // 2], rss[-1]


def _report(m: dict, pool: dict, w: int, memory: tuple, fresh: tuple) -> None:
    n, rss10, _, rss_end = memory
    overhead = m["serial_run"] / m["reset"] - 1.0
    eff, eff_whole = m["serial_run"] / (w * m["parallel_run"]), m["serial_whole"] / (w * m["parallel_whole"])
    eff_pool, eff_pool_whole = m["serial_run"] / (w * pool["run"]), m["serial_whole"] / (w * pool["whole"])
    print(f"baseline: {1000 * m['reset']:.1f} ms per run in this process on instances reset between runs "
          f"(as a sweep worker); {1000 * m['fresh']:.1f} ms on fresh instances of FMUs extracted once, "
          f"{1000 * m['plain']:.1f} ms extracting the FMUs per run (as pig-transit run)")
    print(f"memory in this process: {m['fresh_rss'] / 1e3:+.1f} kB per run on fresh instances (the slave scripts "
          f"run again), {m['reset_rss'] / 1e3:+.1f} kB on instances reset between runs")
    print(f"serial (1 worker): steady state {1000 * m['serial_run']:.1f} ms per run, {60 / m['serial_run']:.0f} "
          f"runs/min; overhead {100 * overhead:+.1f} % of an in-process run (target <= 10 %); fixed part "
          f"{m['serial_fixed']:.2f} s per sweep; whole sweep {60 / m['serial_whole']:.0f} runs/min")
    print(f"parallel ({w} workers, LocalCluster via --scheduler): steady state {60 / m['parallel_run']:.0f} "
          f"runs/min, efficiency {100 * eff:.0f} % (target >= 85 %); workers busy {100 * m['parallel_busy']:.0f} %, "
          f"median run {1000 * m['parallel_runtime']:.1f} ms against {1000 * m['serial_runtime']:.1f} ms serial; "
          f"fixed part {m['parallel_fixed']:.2f} s; whole sweep {60 / m['parallel_whole']:.0f} runs/min, "
          f"{100 * eff_whole:.0f} %")
    print(f"local pool ({w} workers, the default): cluster start {pool['start']:.2f} s; steady state "
          f"{60 / pool['run']:.0f} runs/min, efficiency {100 * eff_pool:.0f} %; fixed part with the start and the "
          f"workers' warm-up {pool['fixed']:.2f} s; whole sweep {60 / pool['whole']:.0f} runs/min, "
          f"{100 * eff_pool_whole:.0f} %")
    cpu_overhead, cpu_eff = m["serial_cpu"] / m["reset_cpu"] - 1.0, m["serial_cpu"] / m["parallel_cpu"]
    print(f"CPU per run, every process of the sweep (driver, scheduler, nannies, workers): serial "
          f"{1000 * m['serial_cpu']:.1f} ms, parallel {1000 * m['parallel_cpu']:.1f} ms, in-process run "
          f"{1000 * m['reset_cpu']:.1f} ms: overhead {100 * cpu_overhead:+.1f} %, parallel efficiency "
          f"{100 * cpu_eff:.0f} % (the throughput efficiency on {w} otherwise idle cores; load-independent)")
    for what, (k, at10, half, end) in (("one warmed-up worker", memory), ("a fresh worker", fresh)):
        print(f"memory: {what} {at10:.1f} MB at run 10, {end:.1f} MB at run {k} ({end - at10:+.1f} MB, "
              f"{1000 * (end - at10) / max(1, k - 10):.1f} kB per run; {end - half:+.1f} MB over the last half)")
    print(f"sweep: overhead {100 * overhead:+.1f} % per run, parallel efficiency {100 * eff:.0f} % "
          f"(scheduler) / {100 * eff_pool:.0f} % (local pool), steady state; from CPU time "
          f"{100 * cpu_overhead:+.1f} %, {100 * cpu_eff:.0f} %; worker memory "
          f"{rss_end - rss10:+.1f} MB over {n} runs ({fresh[3] - fresh[1]:+.1f} MB on a fresh worker)")


def _load() -> str:
    return " ".join(f"{x:.2f}" for x in os.getloadavg())


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--runs", type=int, default=400, help="runs per throughput sweep")
    ap.add_argument("--rounds", type=int, default=3, help="interleaved rounds; medians are reported")
    ap.add_argument("--memory-runs", type=int, default=500, help="runs on one worker for the memory figure")
    ap.add_argument("--workers", type=int, default=2, help="parallel workers (default 2, this machine's cores)")
    args = ap.parse_args(argv)
    fmu_dir = ensure_built()
    print(f"machine: {machine()}; load average {_load()} at the start; paper_water runs (1 km to arrival, "
          f"steps of 1 s), sweeps of {args.runs} runs; medians of {args.rounds} rounds")
    with tempfile.TemporaryDirectory(prefix="bench-sweep-") as tmp:
        tmp = Path(tmp)
        extracted = extract_fmus(fmu_dir, tmp / "extracted")
        m = _rounds(args, tmp, fmu_dir, extracted)
        memory, fresh = _memory(tmp / "memory"), _memory(tmp / "memory-fresh")
        pool = _pool(args, tmp, fmu_dir)
        n = max(3, args.runs // 10)
        fresh_runs = _in_process(n, fmu_dir=extracted)
        m |= {"fresh": fresh_runs[0], "fresh_rss": fresh_runs[2], "plain": _in_process(n, fmu_dir=fmu_dir)[0]}
    print(f"load average {_load()} at the end")
    _report(m, pool, args.workers, memory, fresh)
    return 0


if __name__ == "__main__":
    finish(main())
