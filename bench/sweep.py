"""Sweep machinery costs against plain paper_water runs measured in the same run (issue 14, performance).

``python bench/sweep.py [--runs N] [--rounds R] [--memory-runs M] [--workers W]``, R interleaved rounds
(medians reported) of:

* **baseline:** ``run_scenario(paper_water)`` in a loop in this process, as ``pig-transit run`` does it
  (extracting the FMUs per run), and from FMUs extracted once (``extract_fmus``), as a sweep worker does;
* **serial:** a sweep of N paper_water runs on a one-worker LocalCluster (warmed up); its time per run
  against the extracted-once baseline is the per-run overhead (dispatch, fresh instances, summary,
  envelope, the append to runs.jsonl). Target <= 10 %;
* **parallel:** the same N runs on a W-worker LocalCluster (the ``--scheduler`` path); efficiency is its
  throughput over W times the serial throughput. Target >= 85 %.

Then once: the default local pool (``run_sweep(workers=W)``, its cluster start included), and the
resident memory of one worker over M runs (from each run's record), from run 10 to run M.

On a machine shared with other work the efficiency is a lower bound: the W workers compete for the
cores with everything else.
"""

import argparse
import logging
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from common import finish, machine

from pig_transit.config import load_scenario
from pig_transit.master import extract_fmus, run_scenario
from pig_transit.report import summarise
from pig_transit.sweep import load_sweep
from pig_transit.sweep_run import RunStore, run_sweep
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


def _baseline(fmu_dir: Path, extracted: Path, n: int) -> tuple[float, float]:
    """Median seconds per paper_water run in this process: extracting per run, and from FMUs extracted once."""
    sc = load_scenario("paper_water")
    plain, reuse = [], []
    for _ in range(n):  # interleaved, so both see the same machine load
        t0 = time.perf_counter()
        summarise(run_scenario(sc, fmu_dir=fmu_dir))
        t1 = time.perf_counter()
        summarise(run_scenario(sc, fmu_dir=extracted))
        plain.append(t1 - t0)
        reuse.append(time.perf_counter() - t1)
    return statistics.median(plain), statistics.median(reuse)


def _timed_sweep(sweep, out: Path, **kw) -> float:
    """Wall seconds of one sweep into a fresh folder ``out``."""
    t0 = time.perf_counter()
    counts = run_sweep(sweep, out, progress=False, **kw)
    wall = time.perf_counter() - t0
    assert counts["failed"] == 0, counts
    return wall


def _cluster(n: int):
    from dask.distributed import LocalCluster

    return LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None,
                        silence_logs=logging.ERROR)


def _rounds(args, tmp: Path, fmu_dir: Path) -> dict:
    """Interleaved rounds of: baseline loop, serial sweep (1 worker), parallel sweep (W workers); medians."""
    sweep, w = _sweep(tmp, args.runs), args.workers
    extracted = extract_fmus(fmu_dir, tmp / "extracted")
    out = {"plain": [], "reuse": [], "serial": [], "parallel": []}
    with _cluster(1) as one, _cluster(w) as many:
        for c in (one, many):  # warm-up: workers import, find and extract the FMUs
            _timed_sweep(_sweep(tmp, 2 * w), tmp / f"warm-{len(c.workers)}", scheduler=c.scheduler_address,
                         fmu_dir=fmu_dir)
        for r in range(args.rounds):
            plain, reuse = _baseline(fmu_dir, extracted, max(3, args.runs // 4))
            out["plain"].append(plain)
            out["reuse"].append(reuse)
            out["serial"].append(_timed_sweep(sweep, tmp / f"serial-{r}", scheduler=one.scheduler_address,
                                              fmu_dir=fmu_dir) / args.runs)
            out["parallel"].append(_timed_sweep(sweep, tmp / f"parallel-{r}", scheduler=many.scheduler_address,
                                                fmu_dir=fmu_dir) / args.runs)
        _timed_sweep(_sweep(tmp, args.memory_runs), tmp / "memory", scheduler=one.scheduler_address,
                     fmu_dir=fmu_dir)
    return {k: statistics.median(v) for k, v in out.items()}


def _memory(folder: Path) -> tuple[int, float, float]:
    """Runs, resident memory at run 10 and at the last run [MB], of the worker that did most runs."""
    recs = sorted(RunStore(folder).records().values(), key=lambda r: r["run"])
    by_worker: dict = {}
    for r in recs:
        by_worker.setdefault(r["worker"], []).append(r["worker_rss_bytes"] / 1e6)
    rss = max(by_worker.values(), key=len)
    return len(rss), rss[min(9, len(rss) - 1)], rss[-1]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--runs", type=int, default=40, help="runs per throughput sweep")
    ap.add_argument("--rounds", type=int, default=3, help="interleaved rounds; medians are reported")
    ap.add_argument("--memory-runs", type=int, default=500, help="runs on one worker for the memory figure")
    ap.add_argument("--workers", type=int, default=2, help="parallel workers (default 2, this machine's cores)")
    args = ap.parse_args(argv)
    fmu_dir = ensure_built()
    w = args.workers
    print(f"machine: {machine()}; paper_water runs (1 km, 453 steps of 1 s); medians of {args.rounds} rounds")
    with tempfile.TemporaryDirectory(prefix="bench-sweep-") as tmp:
        tmp = Path(tmp)
        m = _rounds(args, tmp, fmu_dir)
        n, rss10, rss_end = _memory(tmp / "memory")
        pool = _timed_sweep(_sweep(tmp, args.runs), tmp / "pool", workers=w, fmu_dir=fmu_dir) / args.runs
    overhead = m["serial"] / m["reuse"] - 1.0
    eff, eff_pool = m["serial"] / (w * m["parallel"]), m["serial"] / (w * pool)
    print(f"baseline: {1000 * m['plain']:.1f} ms per run extracting the FMUs (as pig-transit run), "
          f"{1000 * m['reuse']:.1f} ms from FMUs extracted once")
    print(f"serial (1 worker): {1000 * m['serial']:.1f} ms per run, {60 / m['serial']:.0f} runs/min; overhead "
          f"{100 * overhead:+.1f} % of an extracted-once run (target <= 10 %), "
          f"{100 * (m['serial'] / m['plain'] - 1):+.1f} % of a run extracting its FMUs")
    print(f"parallel ({w} workers, LocalCluster via --scheduler): {60 / m['parallel']:.0f} runs/min, "
          f"efficiency {100 * eff:.0f} % (target >= 85 %)")
    print(f"parallel ({w} workers, default local pool, its cluster start included, one round): "
          f"{60 / pool:.0f} runs/min, efficiency {100 * eff_pool:.0f} %")
    print(f"memory: one worker {rss10:.1f} MB at run 10, {rss_end:.1f} MB at run {n} "
          f"({rss_end - rss10:+.1f} MB, {1000 * (rss_end - rss10) / max(1, n - 10):.0f} kB per run)")
    print(f"sweep: overhead {100 * overhead:+.1f} % per run, parallel efficiency {100 * eff:.0f} % "
          f"(scheduler) / {100 * eff_pool:.0f} % (local pool), worker memory {rss_end - rss10:+.1f} MB over "
          f"{n} runs")
    return 0


if __name__ == "__main__":
    finish(main())
