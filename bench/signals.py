"""Runs stopped by a signal as documented (README, "Transit outputs"): a count, not a timing.

``python bench/signals.py [--runs 40] [--window 0.5]``: starts ``pig-transit run crude_trunkline`` (0.25 s
steps, so it runs for some seconds) ``--runs`` times per signal, sends SIGINT or SIGTERM a random time within
``--window`` s after its output folder is marked ``INCOMPLETE`` (the FMUs being made, started, stepped), and
counts the runs that did not stop as documented: exit 130 (SIGINT) or 143 (SIGTERM), one line on stderr
``pig-transit run: interrupted`` or ``terminated (SIGTERM)`` naming the folder, the folder still marked.
Before the signals were held over the FMUs' whole lifetime, a signal as they were made or started gave exit 1
("Failed to instantiate model"), exit 2 refusals or a segfault; before a received signal was recorded, one
whose exception Python swallowed (raised in a weakref callback) let the run finish with exit 0.
"""

import argparse
import os
import random
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from pig_transit_fmu.build import ensure_built

COMMAND = ["run", "crude_trunkline", "--step", "0.25", "--no-step-check", "--no-plots", "--quiet"]
STOPPED = {signal.SIGINT: (130, "\npig-transit run: interrupted; {out} is marked INCOMPLETE\n"),
           signal.SIGTERM: (143, "pig-transit run: terminated (SIGTERM); {out} is marked INCOMPLETE\n")}


def _one(out: Path, signum: int, delay: float, env: dict) -> str | None:
    """Run once into ``out``, signalled ``delay`` s after the marker appears; ``None`` if it stopped as
    documented, else what it did instead."""
    proc = subprocess.Popen([sys.executable, "-m", "pig_transit.cli", *COMMAND, "--out", str(out)], env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        while not (out / "INCOMPLETE").exists() and proc.poll() is None:
            time.sleep(0.005)
        time.sleep(delay)
        proc.send_signal(signum)
        _, err = proc.communicate(timeout=120)
    finally:
        proc.kill()
    status, message = STOPPED[signum]
    if proc.returncode == status and err == message.format(out=out) and (out / "INCOMPLETE").exists():
        return None
    return f"exit {proc.returncode}: {err.strip()[-200:]!r}"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=40, help="runs per signal (default 40)")
    ap.add_argument("--window", type=float, default=0.5, help="signal delay range after the marker [s]")
    args = ap.parse_args()
    env = dict(os.environ)
    ensure_built()  # built before the first run: a build is no stage to signal in
    rng = random.Random(1)
    bad = {}
    with tempfile.TemporaryDirectory(prefix="pig-transit-signals-") as tmp:
        for signum in STOPPED:
            wrong = [w for k in range(args.runs)
                     if (w := _one(Path(tmp) / f"{signum}-{k}", signum, rng.uniform(0.0, args.window), env))]
            bad[signal.Signals(signum).name] = len(wrong)
            for w in wrong[:3]:
                print(f"{signal.Signals(signum).name}: {w}")
    print("signals: runs not stopped as documented: "
          + ", ".join(f"{name} {n} of {args.runs}" for name, n in bad.items()))
    sys.exit(0)


if __name__ == "__main__":
    main()
