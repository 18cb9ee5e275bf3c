"""The launch figures converge as the launch sub-step shrinks (``bench/launch_convergence.py`` prints the table).

``speed_control`` launches from rest with a PI controller on the bypass. Its peak launch drop is the drop at rest
behind the law's opening ``d_initial - kp set_point``. Before, the controller gave ``d_initial`` until its first
step and the PIG held the law's opening one sub-step later, by when it was already moving, so the peak came two
sub-steps in and rose with every halving of the sub-step (1272.5 kPa at 1 ms, 1431.6 kPa at 0.25 ms, towards
1491.2 kPa). Now the controller FMU and the PIG start at the law's opening, and the peak is the launch instant's.
"""

import os
import subprocess
import sys
from pathlib import Path

import pytest

from pig_model import load_map
from pig_transit.config import load_scenario
from pig_transit.master import LAUNCH_SUBSTEPS, run_scenario
from pig_transit.report import summarise

SAME_PEAK = 1e-12
"""Relative tolerance [1] on the peak launch drop between sub-steps, and against the map's drop: rounding (the
peak is the launch instant's sample, whatever the sub-step)."""

FIRST_ORDER = (1.8, 2.2)
"""Bounds [1] on the ratio of successive changes of the time to 95 % of the steady speed as the sub-step halves:
2 for a first-order error (the PIG holds the valve opening of the sub-step before; 2.04 measured)."""


@pytest.fixture(scope="module")
def launches(fmu_dir):
    """speed_control's first step ``h`` [s] of 1, 0.5 and 0.25 s: its 0.17 s launch in sub-steps of ``h / 1000``
    (1, 0.5 and 0.25 ms). ``{h: (summary's launch figures, trace)}``."""
    sc = load_scenario("speed_control")
    out = {}
    for h in (1.0, 0.5, 0.25):
        result = run_scenario(sc, step=h, stop_time=h, fmu_dir=fmu_dir)
        out[h] = summarise(result)["launch"], result.trace
    return out


def test_the_peak_launch_drop_does_not_depend_on_the_sub_step(launches):
    drops = {h / LAUNCH_SUBSTEPS: la["peak_pressure_drop [Pa]"] for h, (la, _) in launches.items()}
    assert drops[0.001] == pytest.approx(drops[0.00025], rel=SAME_PEAK), drops
    assert drops[0.001] == pytest.approx(drops[0.0005], rel=SAME_PEAK), drops


def test_the_peak_launch_drop_is_the_maps_drop_at_rest_behind_the_laws_opening(launches):
    """Closed form: the force map's drop at ``d = d_initial - kp (set_point - 0)`` = 0.26 m, slip = the flow at the
    PIG (3.5 m/s); the PIG and the controller start at that opening, not at ``d_initial`` = 0.3 m."""
    sc = load_scenario("speed_control")
    pl, pg, c = sc.pipeline, sc.pig, sc.pig.controller
    fmap = load_map(pg.map, density=pl.density, friction_coefficient=pg.friction_coefficient,
                    seal_contact_force=pg.seal_contact_force)
    la, trace = launches[1.0]
    d0, u0 = c.d_initial - c.kp * c.set_point, trace["fluid_velocity"][0]
    assert trace["bypass_diameter"][0] == pytest.approx(0.26, abs=1e-15) and u0 == pytest.approx(3.5, rel=1e-12)
    assert la["peak_pressure_drop [Pa]"] == pytest.approx(fmap.evaluate(d0, u0)[2], rel=SAME_PEAK)
    assert trace["pressure_drop"][0] == la["peak_pressure_drop [Pa]"]  # at the launch instant


def test_the_time_to_95_percent_converges_at_first_order(launches):
    """The rest of the launch still moves with the sub-step (Jacobi: the PIG holds the controller's opening of the
    sub-step before), by a change that halves with the sub-step: 0.1666, 0.1676, 0.1681 s."""
    t95 = [launches[h][0]["time_to_95_percent_of_steady_speed [s]"] for h in (1.0, 0.5, 0.25)]
    ratio = (t95[1] - t95[0]) / (t95[2] - t95[1])
    assert FIRST_ORDER[0] < ratio < FIRST_ORDER[1], t95


def test_the_bench_prints_the_table(cache):
    """``bench/launch_convergence.py`` at two sub-steps (``tests/test_bench_smoke.py`` runs the others): its table's
    peak drops agree, and it ends with its summary line."""
    root = Path(__file__).resolve().parent.parent
    proc = subprocess.run([sys.executable, str(root / "bench" / "launch_convergence.py"), "--scenarios",
                           "speed_control", "--substeps", "2", "1", "--stop-time", "1"],
                          cwd=root, env={**os.environ, "PIG_TRANSIT_CACHE": str(cache)}, capture_output=True,
                          text=True, timeout=120)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    lines = proc.stdout.strip().splitlines()
    assert lines[-1] == "launch_convergence: 1 scenarios at sub-steps 2, 1 ms"
    rows = [x.split() for x in lines if x.split()[:1] in (["2"], ["1"])]
    assert [r[1] for r in rows] == ["1491.19", "1491.19"]
    assert "peak drop [kPa] 0 % at 1 ms (largest 0 %)" in lines[-2]
