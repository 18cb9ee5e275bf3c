"""Running a sweep on Dask, one transit at a time per worker process, with resumable results.

* **Where:** a ``dask.distributed.LocalCluster`` of one single-threaded worker
  process per CPU this process may run on (default; :func:`usable_cpus`), or an
  existing cluster by scheduler address.
* **Each worker** builds or finds the FMUs once (``ensure_built``), extracts
  them once into ``<fmu folder>/extracted/``, makes one instance of each FMU
  there and resets it (``fmi2Reset``) between runs
  (:class:`~pig_transit.master.FmuInstances`; fresh instances after a run
  that failed); with one thread per worker a process never holds two
  transits at once.
* **A failed run** (a value the scenario schema refuses, an FMU refusal or
  failed step, a stall that never restarts, a run over its wall-time limit) is
  recorded with its status and reason; the sweep goes on.
* **Results** are appended per task (a chunk of runs) to ``runs.jsonl``, one
  JSON line per run, with a single write; a line cut by a crash is dropped on
  the next start (no fsync: a run lost with the page cache is redone). ``sweep.json`` holds the run plan and a digest:
  a rerun into the same folder does the runs missing from ``runs.jsonl`` and those to redo (:func:`redone`: timed
  out, or lost with their task). The ``timeout`` is not in the digest (a wall-time limit, not a property of the
  runs); ``sweep.json`` records the latest (``timeout [s]``). A damaged ``sweep.json`` is refused, a damaged
  ``runs.jsonl`` line skipped with a warning (:class:`RunStore`).
* **Schema:** ``sweep.json`` names the schema of the folder's records (:data:`SCHEMA_VERSION`) and of the run
  summaries in them (:data:`~pig_transit.report.SCHEMA_VERSION`); a folder of another schema, or of none (written
  before sweep.json named it), is refused, by a resume and by a report: its records have other keys. Each record
  names the schema it was written under too (a worker of another pig-transit version writes another): a record
  of another schema is skipped with a warning naming the file, the line and the run, and counts as not run:
  a report leaves it out (and says the sweep is partial), a resume runs it again.
"""

from __future__ import annotations

import collections
import contextlib
import hashlib
import json
import logging
import math
import os
import shutil
import socket
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from pig_model.checks import check_number

from .config import ScenarioError
from .interrupts import Interrupted, deferred, sigint_blocked, signal_of, stopped
from .master import FmuInstances, FmuRefusalError, checked_times, extract_fmus, run_scenario, scenario_time_names
from .outputs import atomic_file
from .report import SCHEMA_VERSION as SUMMARY_SCHEMA_VERSION
from .report import plain_json, summarise, trace_table, write_table
from .sweep import Sweep, SweepError, design, flatten_summary, input_units, scenario_for, sweep_time_names

__all__ = ["run_sweep", "run_chunk", "RunStore", "SweepInterruptedError", "RunTimeoutError", "FAILED_STATUSES",
           "local_cluster", "client_for", "connect", "WORKER_CONFIG", "redone", "check_pool", "most_local_workers",
           "WORKERS_PER_CORE", "SCHEMA_VERSION", "usable_cpus"]

STATIONS = 200
"""Stations along the line at which each run's speed is kept for the envelope."""
TRACE_POINTS = 500
"""At most this many samples of a run's trace are kept with ``traces``, spread evenly (the first and the last
among them)."""
FAILED_STATUSES = ("refused", "error", "stalled", "timeout")
"""Run statuses counted as failed; the others are ``ok`` (arrived) and ``not_arrived`` (moving at the stop)."""
LOST = "task lost: "
"""Start of the reason of a run whose task failed as a whole (a worker died): redone on a resume."""
TRANSIT_STATUSES = ("ok", "not_arrived", "stalled")
"""Statuses of a run that has a transit (a trace, a summary): ``stalled`` failed during it, the other failed
statuses before or without one."""
TASK_SECONDS = 2.0
"""Wall time [s] a task aims at by default, from the median wall time of the runs done so far: results are
saved and progress shown per task, and Dask's own cost per task (driver, scheduler, worker) stays small
beside it: bench/sweep.py prints a sweep's CPU per run against an in-process run."""
GUIDED = 2
"""By default a task takes at most the runs left over ``GUIDED`` times the workers (guided self-scheduling,
Polychronopoulos and Kuck, IEEE Transactions on Computers 36(12), 1987): long tasks while many runs are left,
short ones at the end, so the workers finish together."""
IN_FLIGHT = 2
"""Tasks per worker submitted ahead: a worker finds its next task queued when one ends."""
RECENT_RUNS = 64
"""The run time a task is sized by is the median of the last this many runs."""

WORKER_CONFIG = {"distributed.worker.profile.enabled": False}
"""Dask settings of the local pool's workers. Dask's statistical profiler samples every worker thread's
stack every 10 ms and keeps the samples: memory that grows with the runs, and CPU taken from them
(bench/sweep.py prints a worker's memory per run, with the profiler off).
A cluster of your own: set ``distributed.worker.profile.enabled: false`` in its Dask configuration."""

WORKERS_PER_CORE = 4
"""Most worker processes of the local pool per CPU this process may run on (:func:`most_local_workers`,
:func:`usable_cpus`). A worker runs one single-threaded transit at a time, so past one per CPU (the default)
more workers only share the CPUs: no sweep ends sooner, while each worker still costs a process, its start-up
and some 90 MB once its FMUs are loaded (bench/sweep.py). Up to 4 per CPU leaves room to overlap runs that wait
(a slow disk, a loaded machine); far past it (``--workers 100000``) a pool would start processes until memory
or the process table runs out, long before its first run."""

_WORKER: dict = {}
"""Per worker process: FMU folder -> the instances kept between runs (made from its extracted copy)."""


class SweepInterruptedError(Interrupted):
    """A sweep stopped by Ctrl-C or SIGTERM (its ``signum``); the runs done are kept."""


class RunTimeoutError(RuntimeError):
    """A run went over its wall-time limit."""


def _deadline(seconds: float):
    """A ``run_scenario`` progress callback raising :class:`RunTimeoutError` after ``seconds`` of wall time."""
    t0 = time.perf_counter()

    def check(t, x):
        if time.perf_counter() - t0 > seconds:
            raise RunTimeoutError(f"timed out at t = {t:g} s, x = {x:.0f} m: over {seconds:g} s wall time")

    return check


# ---------------------------------------------------------------- worker side

def _instances(fmu_dir: str | None) -> FmuInstances:
    """This process's FMU instances, of FMUs built or found once, extracted once (shared by the processes of
    a host)."""
    if fmu_dir not in _WORKER:
        from pig_transit_fmu.build import ensure_built

        src = Path(fmu_dir) if fmu_dir else ensure_built()
        folder = src / "extracted"
        if not all((folder / fmu.name / "modelDescription.xml").is_file() for fmu in src.glob("*.fmu")):
            tmp = Path(tempfile.mkdtemp(prefix="extracting-", dir=src))
            extract_fmus(src, tmp)
            try:
                tmp.rename(folder)
            except OSError:  # another worker of this host extracted them first
                shutil.rmtree(tmp, ignore_errors=True)
        _WORKER[fmu_dir] = FmuInstances(folder)
    return _WORKER[fmu_dir]


def _rss() -> int:
    """Resident memory of this process [B]."""
    import psutil

    return int(psutil.Process().memory_info().rss)


def _envelope(trace: dict, stations: np.ndarray) -> list:
    """Speed [m/s] when the PIG first reaches each station [m]; NaN (None) where it never did."""
    reach = np.maximum.accumulate(trace["position"])
    k = np.searchsorted(reach, stations, side="left")
    v = np.full(len(stations), math.nan)
    ok = k < len(reach)
    v[ok] = trace["speed"][k[ok]]
    return [None if math.isnan(x) else float(x) for x in v]


def _thinned(result) -> dict:
    """The trace of ``result`` as ``{"name [unit]": [value, ...]}`` (:func:`~pig_transit.report.trace_table`), at
    most :data:`TRACE_POINTS` samples spread evenly over it, the first and the last among them."""
    n = len(result.trace["time"])
    keep = np.unique(np.linspace(0, n - 1, min(n, TRACE_POINTS)).round().astype(int))
    return {name: [float(x) for x in values[keep]] for name, values in trace_table(result).items()}


def _outcome(result, job: dict) -> dict:
    """Status, reason, flat summary, envelope (and trace) of a finished transit."""
    tr = result.trace
    out = {"summary": flatten_summary(summarise(result)),
           "envelope [m/s]": _envelope(tr, np.asarray(job["stations"])), "status": "ok", "reason": ""}
    if not result.arrived:
        stuck = tr["stuck"] > 0.5
        if stuck[-1]:
            moving = np.flatnonzero(~stuck)
            since = tr["time"][moving[-1] + 1] if len(moving) else 0.0
            out["status"] = "stalled"
            out["reason"] = (f"stuck at x = {tr['position'][-1]:.0f} m from t = {since:.0f} s "
                             f"to the stop time {tr['time'][-1]:.0f} s")
        else:
            out["status"] = "not_arrived"
            out["reason"] = f"moving at x = {tr['position'][-1]:.0f} m at the stop time {tr['time'][-1]:.0f} s"
    if job["traces"]:
        out["trace"] = _thinned(result)
    return out


def _run_times(job: dict, scenario, inputs: dict) -> tuple[float, float]:
    """The step and stop time [s] of a run of the scenario ``scenario`` (of the run ``inputs``), checked by
    :func:`~pig_transit.master.checked_times`: the sweep's own named by its file's keys
    (:func:`~pig_transit.sweep.sweep_time_names`), the scenario's by the base file's, or, where the run drew
    them (a ``run.step`` or ``run.stop_time`` of the grid or random factors), by the sweep file: the base
    file's value is not the one refused."""
    own = tuple((value, f"{job['sweep_path']}: this sweep run's {key}" if key in inputs else name)
                for key, value, name in zip(("run.step", "run.stop_time"), (scenario.run.step, scenario.run.stop_time),
                                            scenario_time_names(scenario), strict=True))
    return checked_times(scenario, job["step"], job["stop_time"], sweep_time_names(job["sweep_path"]), own)


def _run_one(job: dict, instances: FmuInstances, index: int, inputs: dict) -> dict:
    t0 = time.perf_counter()
    record = {"schema_version": SCHEMA_VERSION, "run": index, "inputs": inputs, "status": "ok", "reason": "",
              "summary": {}, "envelope [m/s]": None}
    try:
        scenario = scenario_for(Path(job["base_path"]), job["base_data"], inputs)
        step, stop_time = _run_times(job, scenario, inputs)
        result = run_scenario(scenario, step=step, stop_time=stop_time, instances=instances,
                              progress=_deadline(job["timeout"]))
    except ScenarioError as exc:
        record.update(status="refused", reason=str(exc))
    except RunTimeoutError as exc:
        record.update(status="timeout", reason=str(exc))
    except FmuRefusalError as exc:  # an FMU refusing a parameter is a refusal, as the schema's; the reason
        # names SimulationError (its base class), as the records written before FmuRefusalError do
        record.update(status="refused", reason=f"SimulationError: {exc}")
    except Exception as exc:  # a failed run is recorded, never stops the sweep
        record.update(status="error", reason=f"{type(exc).__name__}: {exc}")
    else:
        record.update(_outcome(result, job))
    record.update({"worker": f"{socket.gethostname()}:{os.getpid()}", "worker_rss [B]": _rss(),
                   "run_wall_time [s]": time.perf_counter() - t0, "finished_unix_time [s]": time.time()})
    return record


def run_chunk(job: dict, runs: list) -> list[dict]:
    """Run ``[(index, inputs), ...]`` of a sweep in this process; one record per run (a Dask task)."""
    instances = _instances(job["fmu_dir"])
    return [_run_one(job, instances, index, inputs) for index, inputs in runs]


# ---------------------------------------------------------------- results on disk

SCHEMA_VERSION = 5
"""Version of a sweep folder's schema: the keys of ``sweep.json`` and of the ``runs.jsonl`` records. With the
summaries' (:data:`~pig_transit.report.SCHEMA_VERSION`, as ``summary_schema_version``) it is written first in
``sweep.json``, and a folder of other versions is refused (:meth:`RunStore.meta`); it is written first in each
record too, and a record of another is skipped (:func:`_schema_problem`).

5: ``sweep.json`` holds ``input_units``, the unit of each varied input (:func:`~pig_transit.sweep.input_units`;
the results table names their columns with it, ``pig.bypass_diameter [m]``); the records' summaries keep their
counts as integers (``steps [1]: 77948``, ``schema_version: 3``; were floats, ``77948.0``, ``3.0``) and the
plan its grid values as written (``2`` an integer, ``2.0`` a float; integers were floats).
4: units in ``sweep.json``'s keys, ``stop_time [s]``, ``step [s]``, ``timeout [s]``, ``samples [1]``,
``speed_window [m/s]``, ``stations [m]`` and the ``profile``'s ``distance [m]`` and ``elevation [m]`` (were
``stop_time``, ``step``, ``timeout``, ``samples``, ``speed_window``, ``stations``, ``distance``, ``elevation``);
each record names its ``schema_version``.
3: units in the records' keys, ``envelope [m/s]``, ``run_wall_time [s]``, ``worker_rss [B]``,
``finished_unix_time [s]`` (were ``envelope``, ``run_wall_s``, ``worker_rss_bytes``, ``finished_unix_s``).
2: ``sweep.json`` names both versions. 1 (a ``sweep.json`` without ``schema_version``): neither, its summaries
of schema 2 or 3."""
META_KEYS = {"sweep": str, "digest": str, "base_path": str, "plan": list, "grid": list, "random": list,
             "speed_window [m/s]": list, "stations [m]": list, "profile": dict, "input_units": dict}
"""Keys ``sweep.json`` must hold for a resume and a report, with their JSON types."""
PROFILE_KEYS = ("distance [m]", "elevation [m]")
"""Keys the ``profile`` of ``sweep.json`` must hold (JSON arrays): the line's profile, for the envelope chart."""
RECORD_KEYS = {"run": int, "inputs": dict, "status": str, "reason": str, "summary": dict}
"""Keys every ``runs.jsonl`` line must hold, with their JSON types, besides its ``schema_version``
(:data:`SCHEMA_VERSION`, :func:`_schema_problem`). A run a worker did also has
``envelope [m/s]`` (the speed at each station, ``None`` where the PIG never came), ``worker`` (``host:pid``),
``worker_rss [B]`` (the worker's resident memory after the run), ``run_wall_time [s]`` and
``finished_unix_time [s]`` (since the Unix epoch)."""


def _schema_problem(rec: dict) -> str | None:
    """What is wrong with the schema of the run record ``rec`` (``None``: this pig-transit's): its
    ``schema_version`` is not :data:`SCHEMA_VERSION`, or its summary's not :data:`~pig_transit.report.SCHEMA_VERSION`
    (when the summary names one), naming the run and the worker that wrote it where the record holds them: a
    worker of another pig-transit version wrote it, and its keys may mean other things."""
    summary = rec["summary"] if isinstance(rec.get("summary"), dict) else {}
    if not _same_version(rec.get("schema_version"), SCHEMA_VERSION):
        found = f"{_schema_shown(rec, 'schema_version')}, this one writes schema_version = {SCHEMA_VERSION}"
    elif "schema_version" in summary and not _same_version(summary["schema_version"], SUMMARY_SCHEMA_VERSION):
        found = (f"summary {_schema_shown(summary, 'schema_version')}, this one writes summary schema_version = "
                 f"{SUMMARY_SCHEMA_VERSION}")
    else:
        return None
    run = rec.get("run")
    name = f"run {run}" if type(run) is int else "a record without a run index"
    worker = f" (worker {rec['worker']})" if isinstance(rec.get("worker"), str) else ""
    return f"{name} was written by another pig-transit version{worker}: {found}"


def _same_version(value, want: int) -> bool:
    """Whether the schema version ``value`` read from JSON is ``want`` (an integer; a float of schema 4 and
    before: ``3.0``)."""
    return isinstance(value, (int, float)) and not isinstance(value, bool) and value == want


def _parsed(line: str, total: int | None) -> tuple:
    """``(record, problem)`` of a ``runs.jsonl`` line: the parsed JSON (``None`` if it is not JSON) and what is
    wrong with it (:func:`_record_problem`; ``None``: a usable run record)."""
    try:
        rec = json.loads(line)
    except json.JSONDecodeError as exc:
        return None, f"not JSON ({exc})"
    return rec, _record_problem(rec, total)


def _record_problem(rec, total: int | None) -> str | None:
    """What is wrong with a parsed ``runs.jsonl`` line (``None``: a usable run record); its schema first."""
    if not isinstance(rec, dict):
        return f"{json.dumps(rec)[:40]} is not a run record (a JSON object)"
    schema = _schema_problem(rec)
    if schema:
        return schema
    for key, kind in RECORD_KEYS.items():
        if key not in rec:
            return f"no {key!r}"
        if not isinstance(rec[key], kind) or isinstance(rec[key], bool):
            return f"{key} = {json.dumps(rec[key])[:40]}: must be {kind.__name__}"
    if total is not None and not 0 <= rec["run"] < total:
        return f"run = {rec['run']}: the plan has runs 0 to {total - 1}"
    if rec["status"] not in (*FAILED_STATUSES, "ok", "not_arrived"):
        return f"status = {rec['status']!r}: not a run status"
    bad = [k for k, v in rec["summary"].items() if v is not None and not isinstance(v, (int, float))]
    if bad:
        return f"summary figure {bad[0]!r} is not a number"
    env = rec.get("envelope [m/s]")
    if env is not None and not (isinstance(env, list) and all(v is None or isinstance(v, (int, float)) for v in env)):
        return "envelope [m/s]: must be a list of speeds"
    return None


class RunStore:
    """A sweep's output folder: ``sweep.json`` (plan, digest) and the append-only ``runs.jsonl``.

    A ``sweep.json`` that is not the JSON object a sweep writes is refused (:class:`SweepError` naming the
    file). A ``runs.jsonl`` line that is not a run record is skipped with a warning naming the file, the
    line and what is wrong: that run counts as not run, and a resume does it again; so is a record of another
    schema (a worker of another pig-transit version wrote it), unless a record of its run follows. Each warning is
    printed once per store (:attr:`warned`): a sweep and its report share one store (:meth:`of`), so they warn
    once between them, and another store of the same folder (another sweep or report) warns again.

    Attributes
    ----------
    warned : set of str
        The warnings this store has printed.
    """

    def __init__(self, folder: str | Path):
        self.folder = Path(folder)
        self.meta_path = self.folder / "sweep.json"
        self.runs_path = self.folder / "runs.jsonl"
        self.warned: set[str] = set()

    @classmethod
    def of(cls, folder: str | Path | RunStore) -> RunStore:
        """``folder`` itself if it is a store (its warnings already printed stay printed), else a new store of it."""
        return folder if isinstance(folder, cls) else cls(folder)

    def _warn_once(self, message: str) -> None:
        if message not in self.warned:
            self.warned.add(message)
            print(f"pig-transit sweep: warning: {message}", file=sys.stderr)

    def begin(self, meta: dict) -> None:
        """Start or resume: refuse a folder holding another sweep, or of another schema (:meth:`meta`); drop a
        line cut by a crash.

        A resume with another ``timeout`` (not part of the digest: a wall-time limit, not a property of the
        runs) records the new one in ``sweep.json`` (``timeout [s]``).
        """
        self.folder.mkdir(parents=True, exist_ok=True)
        if self.meta_path.is_file():
            old = self.meta()
            if old["digest"] != meta["digest"]:
                raise SweepError(f"{self.folder}: holds the results of another sweep ({old['sweep']}, "
                                 f"digest {old['digest']}; this one {meta['digest']}): give another output "
                                 "folder or remove it")
            if old.get("timeout [s]") != meta["timeout [s]"]:
                self._write_meta(old | {"timeout [s]": meta["timeout [s]"]})
        else:
            self._write_meta(meta)
        if self.runs_path.is_file():
            data = self.runs_path.read_bytes()
            if data and not data.endswith(b"\n"):
                with self.runs_path.open("r+b") as fh:
                    fh.truncate(data.rfind(b"\n") + 1)

    def _write_meta(self, meta: dict) -> None:
        with atomic_file(self.meta_path) as fh:
            fh.write(json.dumps(plain_json(meta), indent=1) + "\n")

    def meta(self) -> dict:
        """The checked contents of ``sweep.json``.

        Raises
        ------
        SweepError
            Naming the file and what is wrong (missing, not JSON, not the object a sweep writes), or the folder
            and both schemas for a folder of another schema (:data:`SCHEMA_VERSION`).
        """
        if not self.meta_path.is_file():
            raise SweepError(f"{self.folder}: no sweep.json: not the output folder of a sweep")
        try:
            meta = json.loads(self.meta_path.read_text(encoding="utf-8"))
        except (UnicodeDecodeError, json.JSONDecodeError) as exc:
            raise self._damaged(f"not JSON ({exc})") from None
        if not isinstance(meta, dict):
            raise self._damaged(f"holds {json.dumps(meta)[:40]}, not the JSON object of a sweep")
        self._check_schema(meta)  # first: a folder of another schema has other keys, not damaged ones
        for key, kind in META_KEYS.items():
            if key not in meta:
                raise self._damaged(f"no {key!r}")
            if not isinstance(meta[key], kind):
                raise self._damaged(f"{key} = {json.dumps(meta[key])[:40]}: must be a JSON "
                                    f"{'object' if kind is dict else 'array' if kind is list else 'string'}")
        if not all(isinstance(meta["profile"].get(k), list) for k in PROFILE_KEYS):
            raise self._damaged(f"profile: must hold {' and '.join(PROFILE_KEYS)} (JSON arrays)")
        if not all(isinstance(p, dict) for p in meta["plan"]):
            raise self._damaged("plan: must be a list of run inputs (JSON objects)")
        if not all(isinstance(g, list) and len(g) == 2 and isinstance(g[0], str) and isinstance(g[1], list)
                   and g[1] for g in meta["grid"]):
            raise self._damaged("grid: must be a list of [key, [value, ...]]")
        if not all(isinstance(r, list) and r and isinstance(r[0], str) for r in meta["random"]):
            raise self._damaged("random: must be a list of [key, dist, parameters]")
        return meta

    def _check_schema(self, meta: dict) -> None:
        """Refuse the ``sweep.json`` contents ``meta`` of a folder of another schema than :func:`sweep_meta`'s,
        naming the folder, both schemas and what to do: read with this one, its records would be misread."""
        want = {"schema_version": SCHEMA_VERSION, "summary_schema_version": SUMMARY_SCHEMA_VERSION}
        if {k: meta.get(k) for k in want} == want:
            return
        have = ("no schema_version (schema 1, before sweep.json named its schema)" if "schema_version" not in meta
                else " and ".join(_schema_shown(meta, k) for k in want))
        raise SweepError(f"{self.folder}: sweep.json has {have}; this pig-transit reads and writes "
                         + " and ".join(f"{k} = {v}" for k, v in want.items())
                         + f", and would misread its runs: give the sweep another --out, or delete {self.folder} "
                         "and run it again")

    def _damaged(self, problem: str) -> SweepError:
        return SweepError(f"{self.meta_path}: {problem}: a damaged sweep.json; give another output folder, or "
                          "remove this one and run the sweep again")

    def records(self, total: int | None = None) -> dict[int, dict]:
        """The runs done, by run index (the last record of a run wins; complete lines only).

        A line that is not a run record (of a run ``0 <= run < total``, when given) is skipped with a warning. A
        record of another schema (:func:`_schema_problem`) is skipped too, and warned about unless a record of
        its run follows it (the run done again, by a resume): then it is replaced, as a timed-out run's is.
        """
        out: dict[int, dict] = {}
        if not self.runs_path.is_file():
            return out
        foreign: dict = {}  # run index (or the line, of none) -> (line number, warning) of its foreign records
        lines = self.runs_path.read_text(encoding="utf-8", errors="replace").split("\n")
        for number, line in enumerate(lines[:-1], 1):  # lines[-1]: after the last newline, a line cut by a crash
            if not line.strip():
                continue
            rec, problem = _parsed(line, total)
            if problem:
                message = (f"{self.runs_path} line {number}: {problem}: skipped; that run counts as not run and a "
                           "resume does it again")
                if isinstance(rec, dict) and _schema_problem(rec):
                    run = rec.get("run")
                    foreign.setdefault(run if type(run) is int else ("line", number), []).append((number, message))
                else:
                    self._warn_once(message)
                continue
            out[rec["run"]] = rec
            foreign.pop(rec["run"], None)
        for _, message in sorted(m for messages in foreign.values() for m in messages):
            self._warn_once(message)
        return out

    def append(self, records: list[dict]) -> None:
        """Append records with one write (a line cut by a crash is dropped by :meth:`begin`).

        Traces go to ``traces/run-NNNNNN.csv``, after the records: a trace that cannot be written (a full disk)
        is warned about and the sweep goes on, its run's record kept.
        """
        traces = [(rec["run"], rec.pop("trace")) for rec in records if "trace" in rec]
        text = "".join(json.dumps(plain_json(r)) + "\n" for r in records)
        with self.runs_path.open("a", encoding="utf-8") as fh:
            fh.write(text)
        for run, trace in traces:
            path = self.folder / "traces" / f"run-{run:06d}.csv"
            try:
                path.parent.mkdir(exist_ok=True)
                with atomic_file(path) as fh:
                    write_table(trace, fh)
            except OSError as exc:
                self._warn_once(f"{path}: not written ({exc.strerror or exc}); run {run} is recorded in "
                                f"{self.runs_path.name}, without its trace")


SCHEMA_SHOWN = 20
"""Longest schema value [characters] a refusal of a folder's schema quotes (cut with ``...``)."""


def _schema_shown(meta: dict, key: str) -> str:
    """The schema key ``key`` of the ``sweep.json`` contents (or run record, or summary) ``meta`` as a refusal or
    warning states it: ``"key = value"`` (JSON, cut to :data:`SCHEMA_SHOWN` characters with ``...``), or
    ``"no key"``."""
    if key not in meta:
        return f"no {key}"
    text = json.dumps(meta[key])
    return f"{key} = {text if len(text) <= SCHEMA_SHOWN else text[:SCHEMA_SHOWN] + '...'}"


def sweep_meta(sweep: Sweep, plan: list[dict]) -> dict:
    """What ``sweep.json`` holds: its schema (:data:`SCHEMA_VERSION`), the plan, the stations and profile for the
    plots, and a digest of the runs."""
    from pig_model.profile import load_profile

    base = scenario_for(sweep.base_path, sweep.base_data, {})
    prof = load_profile(base.pipeline.profile)
    x0, length = base.pig.initial_position, float(prof.distance[-1])
    edges = np.linspace(x0, length, STATIONS + 1)
    defining = {"base_path": str(sweep.base_path), "base_data": sweep.base_data, "plan": plan,
                "stop_time [s]": sweep.stop_time, "step [s]": sweep.step}
    digest = hashlib.sha256(json.dumps(plain_json(defining), sort_keys=True).encode()).hexdigest()[:16]
    return {"schema_version": SCHEMA_VERSION, "summary_schema_version": SUMMARY_SCHEMA_VERSION,
            "sweep": str(sweep.path), "digest": digest, **defining,
            "grid": [[k, list(v)] for k, v in sweep.grid], "random": [list(r) for r in sweep.random],
            "samples [1]": sweep.samples, "seed": sweep.seed, "sampling": sweep.sampling,
            "timeout [s]": sweep.timeout, "input_units": input_units(sweep.base_path, sweep.base_data, plan[0]),
            "speed_window [m/s]": list(base.run.speed_window),
            "stations [m]": list(0.5 * (edges[1:] + edges[:-1])),
            "profile": dict(zip(PROFILE_KEYS, (list(prof.distance), list(prof.elevation)), strict=True))}


# ---------------------------------------------------------------- driver side

class _Bar:
    """Runs done, failed and time left, on stderr: one rewritten line on a terminal, else a line per tenth."""

    def __init__(self, total: int, before: int, enabled: bool | None, stream=None):
        self.stream = stream or sys.stderr
        self.enabled = self.stream.isatty() if enabled is None else enabled
        self.tty = self.stream.isatty()
        self.total, self.before, self.t0, self.shown = total, before, time.perf_counter(), -1

    def update(self, done: int, failed: int) -> None:
        if not self.enabled:
            return
        ran = done - self.before
        elapsed = time.perf_counter() - self.t0
        left = (self.total - done) * elapsed / ran if ran else math.nan
        eta = "?" if math.isnan(left) else time.strftime("%H:%M:%S", time.gmtime(left))
        frac = done / self.total if self.total else 1.0
        text = (f"[{'#' * int(30 * frac):<30}] {done}/{self.total} runs, {failed} failed, "
                f"{60 * ran / elapsed if elapsed > 0 else 0:.1f} runs/min, ETA {eta}")
        tenth = int(10 * frac)
        if self.tty:
            self.stream.write("\r" + text)
        elif tenth > self.shown or done == self.total:
            self.stream.write(text + "\n")
        self.shown = tenth
        self.stream.flush()

    def close(self) -> None:
        if self.enabled and self.tty:
            self.stream.write("\n")


def usable_cpus() -> int:
    """The CPUs this process may run on: its CPU affinity (``os.sched_getaffinity``, where the platform has it),
    else every CPU of the machine (``os.cpu_count()``); at least 1.

    The affinity is what ``taskset``, a cgroup's cpuset (``docker --cpuset-cpus``) or a batch scheduler leaves
    the process; a CPU-time quota (``docker --cpus``, cgroup ``cpu.max``) is not seen.
    """
    if hasattr(os, "sched_getaffinity"):
        return len(os.sched_getaffinity(0)) or 1
    return os.cpu_count() or 1


def most_local_workers() -> int:
    """The most worker processes a local pool may have: :data:`WORKERS_PER_CORE` per CPU this process may run
    on (:func:`usable_cpus`)."""
    return WORKERS_PER_CORE * usable_cpus()


def local_cluster(workers: int | None = None):
    """A ``LocalCluster`` of ``workers`` single-threaded worker processes (default one per CPU this process may run
    on, :func:`usable_cpus`), as the local
    pool runs sweeps: with :data:`WORKER_CONFIG`, and SIGINT blocked in its worker processes
    (:func:`~pig_transit.interrupts.sigint_blocked`): Ctrl-C at a terminal, sent to the whole process group,
    stops the driver, which stops the pool, instead of each worker with a traceback."""
    import dask
    from dask.distributed import LocalCluster

    # the nannies pass the config they were made with to their workers; the workers never see Ctrl-C
    with dask.config.set(WORKER_CONFIG), sigint_blocked():
        return LocalCluster(n_workers=workers or usable_cpus(), threads_per_worker=1, processes=True,
                            dashboard_address="127.0.0.1:0", silence_logs=logging.ERROR)


@contextlib.contextmanager
def client_for(workers: int | None):
    """A Dask client of a new :func:`local_cluster` of ``workers`` (a cluster at an address: :func:`connect`).

    Ctrl-C and SIGTERM wait for the local pool to start (:func:`~pig_transit.interrupts.deferred`), then stop
    it: a pool stopped half-started is not closed (Dask fails closing it at exit, with a traceback). They wait
    for it to close too, then are raised (unless the block raised already: its exception is the one raised).
    """
    from dask.distributed import Client

    stack = contextlib.ExitStack()
    try:
        with deferred():  # raises on leaving, once the pool is on the stack to close
            cluster = stack.enter_context(local_cluster(workers))
            client = stack.enter_context(Client(cluster))
        yield client
    except BaseException:
        with contextlib.suppress(KeyboardInterrupt), deferred():  # the block's exception is the one raised
            stack.close()
        raise
    with deferred():
        stack.close()


def connect(scheduler: str):
    """A Dask client of the cluster whose scheduler is at the address ``scheduler``.

    It waits for the scheduler to answer as long as Dask's ``distributed.comm.timeouts.connect`` (30 s unless
    set otherwise: ``DASK_DISTRIBUTED__COMM__TIMEOUTS__CONNECT=5s``).

    Raises
    ------
    SweepError
        If no scheduler answers there in that time, or the address is not one, naming the address.
    """
    from dask.distributed import Client

    try:
        return Client(scheduler)
    except OSError as exc:
        raise SweepError(f"no dask.distributed scheduler answered at {scheduler} ({exc}): start it, or check the "
                         "address; the wait is Dask's distributed.comm.timeouts.connect") from None
    except ValueError as exc:
        raise SweepError(f"scheduler address {scheduler!r}: {exc}") from None


def _lost(chunk: list, plan: list, exc: BaseException) -> list[dict]:
    """Records for a chunk whose task failed as a whole (a worker died, ...)."""
    return [{"schema_version": SCHEMA_VERSION, "run": i, "inputs": plan[i], "status": "error",
             "reason": f"{LOST}{type(exc).__name__}: {exc}", "summary": {}, "envelope [m/s]": None} for i in chunk]


class _Chunks:
    """The runs still to submit, handed out one task at a time: ``fixed`` runs each, or, by default, one run
    until a run time is known, then guided by it (:data:`TASK_SECONDS`, :data:`GUIDED`)."""

    def __init__(self, todo: list, workers: int, fixed: int | None):
        self.left = collections.deque(todo)
        self.workers, self.fixed = workers, fixed
        self.recent: collections.deque = collections.deque(maxlen=RECENT_RUNS)

    def measured(self, records: list[dict]) -> None:
        self.recent.extend(r["run_wall_time [s]"] for r in records if "run_wall_time [s]" in r)

    def take(self) -> list:
        """The runs of the next task (empty when none is left)."""
        size = self.fixed
        if size is None:
            size = 1
            if self.recent:
                per_run = max(sorted(self.recent)[len(self.recent) // 2], 1e-6)
                size = max(1, min(math.ceil(TASK_SECONDS / per_run),
                                  math.ceil(len(self.left) / (GUIDED * self.workers))))
        return [self.left.popleft() for _ in range(min(size, len(self.left)))]


def _execute(client, job: dict, plan: list, todo: list, chunk: int | None, store: RunStore, progress: bool | None,
             counts: dict) -> None:
    """Run the runs ``todo`` on ``client``'s cluster in tasks of :class:`_Chunks` (``chunk`` runs if given),
    ``IN_FLIGHT`` per worker, saving each task's records in ``store`` as it ends and counting them in ``counts``;
    a progress bar if ``progress``."""
    from dask.distributed import as_completed

    chunks = _Chunks(todo, len(client.scheduler_info()["workers"]) or 1, chunk)
    bar = _Bar(counts["total"], counts["before"], progress)  # the rate and time left count from here
    futures: dict = {}
    done = as_completed()

    def submit() -> None:
        runs = chunks.take()
        if runs:
            fut = client.submit(run_chunk, job, [(i, plan[i]) for i in runs], pure=False)
            futures[fut] = runs
            done.add(fut)

    for _ in range(IN_FLIGHT * chunks.workers):
        submit()
    try:
        for fut in done:
            runs = futures.pop(fut)  # the last reference: its result leaves the worker's memory once read
            try:
                records = fut.result()
            except Exception as exc:  # the task itself failed: record its runs as failed, go on
                records = _lost(runs, plan, exc)
            fut.release()
            chunks.measured(records)
            submit()
            store.append(records)
            counts["ran"] += len(records)
            counts["failed"] += sum(r.get("status") in FAILED_STATUSES for r in records)  # of any schema
            bar.update(counts["before"] + counts["ran"], counts["failed"])
    except KeyboardInterrupt:  # run_sweep says what is kept
        client.cancel(list(futures))
        raise
    finally:
        bar.close()


def _job(sweep: Sweep, meta: dict, traces: bool, fmu_dir, scheduler) -> dict:
    """What every task needs besides its runs; the FMUs are built here once for a local cluster."""
    if scheduler is None and fmu_dir is None:  # build once here rather than in every local worker at once
        from pig_transit_fmu.build import ensure_built

        fmu_dir = ensure_built()
    return {"base_path": str(sweep.base_path), "base_data": sweep.base_data, "stop_time": sweep.stop_time,
            "step": sweep.step, "timeout": sweep.timeout, "stations": meta["stations [m]"],
            "sweep_path": str(sweep.path), "traces": traces, "fmu_dir": str(fmu_dir) if fmu_dir else None}


def redone(record: dict) -> bool:
    """Whether a resume runs this recorded run again: it timed out (a wall-time limit depends on the load
    and the ``timeout`` of the resume) or its task was lost (a worker died); the new record replaces it."""
    return record["status"] == "timeout" or record["reason"].startswith(LOST)


def run_sweep(sweep: Sweep, out: str | Path | RunStore, *, workers: int | None = None, scheduler: str | None = None,
              traces: bool = False, limit: int | None = None, chunk: int | None = None,
              fmu_dir: str | Path | None = None, progress: bool | None = None, written: list | None = None) -> dict:
    """Run the runs of ``sweep`` missing from the output folder ``out``, and those to redo (:func:`redone`).

    Parameters
    ----------
    sweep : Sweep
        The sweep to run.
    out : path or RunStore
        The output folder, or its store (:meth:`RunStore.of`: a report drawn with it repeats no warning).
    workers, scheduler : int, str, optional
        Worker processes of a local cluster (default :func:`usable_cpus`, at most :func:`most_local_workers`), or
        the address of an existing ``dask.distributed`` scheduler to run on instead (not both; :func:`connect`).
    traces : bool
        Keep a thinned trace of every run in ``out/traces/`` (:data:`TRACE_POINTS` samples at most).
    limit, chunk : int, optional
        Do at most ``limit`` runs now (the rest on a later call); runs per Dask task (default: :class:`_Chunks`,
        about :data:`TASK_SECONDS` of runs, fewer towards the end).
    fmu_dir : path, optional
        Folder with the built FMUs, seen by every worker; default: ``ensure_built`` (on each worker).
    progress : bool, optional
        Progress bar on stderr (default: when stderr is a terminal).
    written : list, optional
        :func:`~pig_transit.outputs.output_folder`'s files written: ``sweep.json`` joins once it is this sweep's.

    Returns
    -------
    dict
        Counts: ``total``, ``before`` (found done), ``redo`` (found timed out or lost), ``ran``, ``failed`` (now).

    Raises
    ------
    SweepInterruptedError
        On Ctrl-C or SIGTERM (under :func:`~pig_transit.interrupts.terminable`) wherever they come, the local
        pool starting, running or closing: the runs done are kept in ``out``, and the message says how many.
    SweepError
        For ``workers``, ``limit`` or ``chunk`` under 1, ``workers`` above :func:`most_local_workers` or with
        ``scheduler`` (:func:`check_pool`), a ``scheduler`` that does not answer (:func:`connect`, before any
        file is written), or an output folder holding another sweep or damaged.
    """
    check_pool(workers, scheduler)
    workers, limit, chunk = _counts(workers, limit, chunk)
    plan = design(sweep)
    store = RunStore.of(out)
    try:
        return _run_stored(sweep, plan, store, written, (workers, scheduler, limit, chunk),
                           {"traces": traces, "fmu_dir": fmu_dir, "progress": progress})
    except KeyboardInterrupt as exc:  # wherever it came: the pool starting, running, closing
        raise _interrupted(exc, store, len(plan)) from None


def _run_stored(sweep: Sweep, plan: list, store: RunStore, written: list | None, pool: tuple, options: dict) -> dict:
    """:func:`run_sweep` of the ``plan`` into ``store``, with its ``(workers, scheduler, limit, chunk)`` checked
    (``pool``) and its ``traces``, ``fmu_dir`` and ``progress`` (``options``); returns its counts."""
    workers, scheduler, limit, chunk = pool
    meta = sweep_meta(sweep, plan)
    with contextlib.ExitStack() as stack:  # a cluster to run on first: refused if it does not answer
        client = None if scheduler is None else stack.enter_context(connect(scheduler))
        store.begin(meta)
        if written is not None:
            written.append(store.meta_path)
        todo, counts = _resume(store, len(plan), limit)
        if todo:
            job = _job(sweep, meta, options["traces"], options["fmu_dir"], scheduler)
            client = client or stack.enter_context(client_for(workers))
            _execute(client, job, plan, todo, chunk, store, options["progress"], counts)
    return counts


def _interrupted(exc: KeyboardInterrupt, store: RunStore, total: int) -> SweepInterruptedError:
    """The :class:`SweepInterruptedError` of a sweep of ``total`` runs into ``store`` stopped by ``exc``: the
    signal, the runs kept and where."""
    kept = len(store.records(total))
    rest = "do the rest" if kept < total else "draw the report"
    return SweepInterruptedError(f"{stopped(exc)}: {kept} of {total} runs kept in {store.folder}; run the same "
                                 f"command again to {rest}", signum=signal_of(exc))


def check_pool(workers, scheduler, names: tuple[str, str] = ("workers", "scheduler")) -> None:
    """Refuse a local pool's size ``workers`` given with the address ``scheduler`` of a cluster to run on.

    ``names``: what the message calls them (the command line: ``("--workers", "--scheduler")``).

    Raises
    ------
    SweepError
        If both are given (not ``None``), naming both: the cluster runs on its own workers, and ``workers``
        would be ignored.
    """
    if workers is not None and scheduler is not None:
        w, s = names
        raise SweepError(f"{w} = {workers!r} with {s} = {scheduler!r}: {w} sizes a local pool, and the cluster at "
                         f"{s} runs the sweep on its own workers; give {w} or {s}, not both")


def _counts(workers, limit, chunk) -> tuple:
    """``(workers, limit, chunk)`` checked as :func:`run_sweep` takes them (ints, or ``None``: the default)."""
    return tuple(None if value is None else
                 check_number(name, value, integer=True, low=1, error=SweepError,
                              high=most_local_workers() if name == "workers" else None)
                 for name, value in (("workers", workers), ("limit", limit), ("chunk", chunk)))


def _resume(store: RunStore, total: int, limit: int | None) -> tuple[list, dict]:
    """``(todo, counts)``: the runs to do now, at most ``limit``, the missing ones and those to redo
    (:func:`redone`) in plan order, and :func:`run_sweep`'s counts before any of them."""
    found = store.records(total)
    done = {i for i, r in found.items() if not redone(r)}
    todo = [i for i in range(total) if i not in done][:limit]
    return todo, {"total": total, "before": len(done), "redo": len(found) - len(done), "ran": 0, "failed": 0}
