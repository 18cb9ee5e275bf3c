"""Sweep machinery costs against plain paper_water runs measured in the same process (issue 14, performance).

``python bench/sweep.py [--runs N] [--memory-runs M] [--workers W]``:

* **baseline:** ``run_scenario(paper_water)`` in a loop in this process, as ``pig-transit run`` does it
  (extracting the FMUs per run), and from FMUs extracted once (``extract_fmus``), as a sweep worker does;
* **per-run overhead:** a sweep of N paper_water runs on one worker of a LocalCluster started here
  (warmed up first), per run, against the extracted baseline: dispatch, fresh instances, summary,
  envelope and the append to runs.jsonl. Target <= 10 %;
* **parallel efficiency:** the same N runs on W workers of that cluster (``--scheduler`` path) and
  through the default local pool (``run_sweep(workers=W)``, its cluster start included), as throughput
  over W times the serial throughput. Target >= 85 %;
* **memory per worker:** resident memory of one worker over M runs (from each record), growth from run
  10 to run M;
* runs per minute, serial and parallel.

On a machine shared with other work the efficiency is a lower bound: the W workers compete for the
cores with everything else, while the serial run has one core to itself more often.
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


def _baseline(fmu_dir: Path, folder: Path, n: int) -> tuple[float, float]:
    """Median seconds per paper_water run: extracting per run, and from FMUs extracted once."""
    sc = load_scenario("paper_water")
    extracted = extract_fmus(fmu_dir, folder / "extracted")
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
    ap.add_argument("--memory-runs", type=int, default=500, help="runs on one worker for the memory figure")
    ap.add_argument("--workers", type=int, default=2, help="parallel workers (default 2, this machine's cores)")
    args = ap.parse_args(argv)
    from dask.distributed import LocalCluster

    fmu_dir = ensure_built()
    print(f"machine: {machine()}; paper_water runs (1 km, 453 steps of 1 s)")
    with tempfile.TemporaryDirectory(prefix="bench-sweep-") as tmp:
        tmp = Path(tmp)
        plain, reuse = _baseline(fmu_dir, tmp, max(5, args.runs // 4))
        print(f"baseline: {1000 * plain:.1f} ms per run extracting the FMUs, {1000 * reuse:.1f} ms from FMUs "
              "extracted once")
        sweep, memory = _sweep(tmp, args.runs), _sweep(tmp, args.memory_runs)
        with LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None,
                          silence_logs=logging.ERROR) as one:
            _timed_sweep(_sweep(tmp, 3), tmp / "warm1", scheduler=one.scheduler_address, fmu_dir=fmu_dir)
            serial = _timed_sweep(sweep, tmp / "serial", scheduler=one.scheduler_address, fmu_dir=fmu_dir)
            _timed_sweep(memory, tmp / "memory", scheduler=one.scheduler_address, fmu_dir=fmu_dir)
        per_run = serial / args.runs
        overhead = per_run / reuse - 1.0
        print(f"serial (1 worker): {per_run * 1000:.1f} ms per run, {60 / per_run:.0f} runs/min; overhead "
              f"{100 * overhead:+.1f} % of an extracted-once run, {100 * (per_run / plain - 1):+.1f} % of a "
              "run extracting its FMUs (target <= 10 %)")
        n, rss10, rss_end = _memory(tmp / "memory")
        print(f"memory: one worker {rss10:.1f} MB at run 10, {rss_end:.1f} MB at run {n} "
              f"({rss_end - rss10:+.1f} MB)")
        w = args.workers
        with LocalCluster(n_workers=w, threads_per_worker=1, processes=True, dashboard_address=None,
                          silence_logs=logging.ERROR) as many:
            _timed_sweep(_sweep(tmp, 2 * w), tmp / "warm2", scheduler=many.scheduler_address, fmu_dir=fmu_dir)
            cluster = _timed_sweep(sweep, tmp / "cluster", scheduler=many.scheduler_address, fmu_dir=fmu_dir)
        pool = _timed_sweep(sweep, tmp / "pool", workers=w, fmu_dir=fmu_dir)
    eff_cluster, eff_pool = serial / (w * cluster), serial / (w * pool)
    print(f"parallel ({w} workers, LocalCluster via --scheduler): {60 * args.runs / cluster:.0f} runs/min, "
          f"efficiency {100 * eff_cluster:.0f} % (target >= 85 %)")
    print(f"parallel ({w} workers, default local pool, its cluster start included): {60 * args.runs / pool:.0f} "
          f"runs/min, efficiency {100 * eff_pool:.0f} %")
    print(f"sweep: overhead {100 * overhead:+.1f} % per run, parallel efficiency {100 * eff_cluster:.0f} % "
          f"(scheduler) / {100 * eff_pool:.0f} % (local pool), worker memory {rss_end - rss10:+.1f} MB over "
          f"{n} runs")
    return 0


if __name__ == "__main__":
    finish(main())
