"""Scenarios on the compressible line: pipeline.model, its keys, the master's couplings, the liquid surge."""

from pathlib import Path

import numpy as np
import pytest
from gas_figures import gas_surge_break_out, sampled_mass_residual

from pig_transit.config import TABLE_KEYS, ScenarioError, load_scenario
from pig_transit.master import run_scenario

BASE = """
[pipeline]
model = "compressible"
profile = "study_line"
fluid = "water"
[pipeline.compressible]
cells = 20
wave_speed = 1200.0
[pipeline.flow_schedule]
points = [[0.0, 2.0]]
quantity = "velocity"
[pig]
bypass_diameter = 0.3
[run]
stop_time = 100.0
"""

SURGE_STOP = 3600.0
"""Stop time [s] of the liquid_surge runs: past the restart (t = 3317 s) and the surge that follows it."""
SAMPLED_MASS_TOL = 1e-5
"""Bound on |mass change - trapezoid of the sampled in- and outflow| / line mass: the line's own books are exact
(tests/test_compressible.py, 1e-6), the master only sees the flows at the communication points."""
SURGE_MIN = 6.0e4
"""Least rise [Pa] of the peak pressure just behind the PIG after the restart above the rigid column's (half of
the 0.12 MPa measured with the PIG's jump on two faces, 4.516 MPa at t = 3405.75 s; 0.13 MPa on its ramp, read up to
a cell further back, 4.530 MPa at t = 3397.75 s; against 4.396 MPa at t = 3399 s)."""
OVERSHOOT_MIN = 0.03
"""Least relative overshoot [1] of the PIG's peak speed after the restart over the rigid column's (5 % measured:
the stored compression of the line drives it past the steady 1.99 m/s)."""


def _write(tmp_path, text):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    return path


def test_rigid_is_the_default_and_compressible_keys_are_read(tmp_path):
    assert load_scenario("hilly_stall").pipeline.model == "rigid"
    sc = load_scenario(_write(tmp_path, BASE))
    c = sc.pipeline.compressible
    assert (sc.pipeline.model, c.cells, c.wave_speed, c.initial_state) == ("compressible", 20, 1200.0, "steady")
    whole = load_scenario(_write(tmp_path, BASE.replace("cells = 20", "cells = 20.0"))).pipeline.compressible
    assert whole.cells == 20 and isinstance(whole.cells, int)  # a whole number, as a sweep writes it


@pytest.mark.parametrize(("edit", "match"), [
    (('model = "compressible"', 'model = "elastic"'), r"pipeline.model = 'elastic': must be one of rigid, "
                                                     r"compressible"),
    (('model = "compressible"', ""), r"\[pipeline.compressible\] goes with pipeline.model = 'compressible' "
                                     r"\(model = 'rigid'\)"),
    (("cells = 20", "cells = 20.5"), r"pipeline.compressible.cells = 20.5: must be an integer >= 4 and <= 100000$"),
    (("cells = 20", "cells = 2"), r"pipeline.compressible.cells = 2: must be an integer >= 4 and <= 100000$"),
    (("cells = 20", "cells = true"), r"pipeline.compressible.cells = True: must be an integer >= 4 and <= 100000$"),
    (("cells = 20", "cells = '20'"), r"pipeline.compressible.cells = '20': must be an integer >= 4 and <= 100000$"),
    (("cells = 20", "cells = nan"), r"pipeline.compressible.cells = nan: must be an integer >= 4 and <= 100000$"),
    (("cells = 20", "cells = 100001"), r"pipeline.compressible.cells = 100001: must be an integer >= 4 and "
                                       r"<= 100000$"),
    (("wave_speed = 1200.0", "wave_speed = -5.0"), r"pipeline.compressible.wave_speed = -5.0 m/s: must be "
                                                   r"finite and > 0.0 and <= 5000.0$"),
    (("wave_speed = 1200.0", ""), r"of a liquid needs wave_speed \[m/s\], or bulk_modulus"),
    (("cells = 20", "cells = 20\ncolour = 1"), r"unknown key pipeline.compressible.colour; allowed in "
                                               r"\[pipeline.compressible\]: cells, wave_speed"),
    (("cells = 20", "cells = 20\nvalve_area = 0.1\nvalve_opening = [[0.0, 1.0], [10.0, 1.5]]"),
     r"pipeline.compressible.valve_opening: value 1.5 outside \[0, 1\]"),
    (("cells = 20", "cells = 20\nvalve_opening = [[0.0, 1.0]]"), r"valve_opening needs valve_area > 0"),
    (('fluid = "water"', 'fluid = "honey"'), r"pipeline.fluid = 'honey': must be one of water, crude_oil, "
                                             r"nitrogen, methane, natural_gas"),
])
def test_bad_compressible_keys_refused_naming_file_key_and_value(tmp_path, edit, match):
    with pytest.raises(ScenarioError, match=r"bad.toml: .*" + match):
        load_scenario(_write(tmp_path, BASE.replace(*edit)))


@pytest.mark.parametrize(("rows", "match"), [
    ("[[0.95, 1.2e5]]", r"pig.contact_friction = \[\[0.95, 120000.0\]\]: must be a list of \[bore \[m\], "
                        r"kinetic friction \[N\], static friction \[N\]\] rows of numbers"),
    ("[[0.95, 1.2e5, 1.0e5]]", r"contact friction 'pig.contact_friction', row 1: static_friction = 100000.0 N: "
                               r"must be finite and >= 120000.0"),
    ("[[0.99, 1.2e5, 1.5e5], [0.95, 2e4, 3e4]]", r".*row 2: bore = 0.95 m does not exceed the previous 0.99 m"),
])
def test_bad_contact_friction_rows_refused(tmp_path, rows, match):
    text = BASE.replace("bypass_diameter = 0.3", f"bypass_diameter = 0.3\ncontact_friction = {rows}")
    with pytest.raises(ScenarioError, match=r"bad.toml: " + match):
        load_scenario(_write(tmp_path, text))


def test_contact_friction_only_on_the_compressible_line(tmp_path):
    text = BASE.replace("bypass_diameter = 0.3", "bypass_diameter = 0.3\ncontact_friction = [[0.95, 1e5, 2e5]]")
    assert load_scenario(_write(tmp_path, text)).pig.contact_friction == ((0.95, 1e5, 2e5),)
    rigid = text.replace('model = "compressible"\n', "").replace("[pipeline.compressible]\ncells = 20\n"
                                                                 "wave_speed = 1200.0\n", "")
    with pytest.raises(ScenarioError, match=r"pig.contact_friction needs pipeline.model = 'compressible'"):
        load_scenario(_write(tmp_path, rigid))


def test_gas_and_compressible_inlets_only_on_the_compressible_line(tmp_path):
    rigid = BASE.replace('model = "compressible"\n', "").replace("[pipeline.compressible]\ncells = 20\n"
                                                                 "wave_speed = 1200.0\n", "")
    with pytest.raises(ScenarioError, match=r"pipeline.fluid = 'methane': must be one of water, crude_oil$"):
        load_scenario(_write(tmp_path, rigid.replace('"water"', '"methane"')))
    with pytest.raises(ScenarioError, match=r"flow_schedule.quantity = 'mass_flow': must be one of flow_rate, "
                                            r"velocity$"):
        load_scenario(_write(tmp_path, rigid.replace('"velocity"', '"mass_flow"')))
    assert "compressible" in TABLE_KEYS["pipeline"]


@pytest.fixture(scope="module")
def surge(fmu_dir):
    """liquid_surge and its rigid twin hilly_stall, to past the restart."""
    return {name: run_scenario(load_scenario(name), stop_time=SURGE_STOP, fmu_dir=fmu_dir, progress=False)
            for name in ("liquid_surge", "hilly_stall")}


def test_compressible_line_couples_as_pipelineflow(surge):
    """The PIG's inputs are the CompressibleLine's outputs, the pressures either side its own."""
    tr = surge["liquid_surge"].trace
    assert np.all(np.isfinite(tr["pressure_upstream"])) and np.min(tr["pressure_downstream"]) > 0
    rigid = surge["hilly_stall"].trace
    stuck = [np.sum(np.diff(r["time"]) * (r["stuck"][1:] != 0)) for r in (tr, rigid)]  # [s]
    assert abs(stuck[0] - stuck[1]) < 0.02 * stuck[1]  # the same ~615 s stall on the hill


def test_restart_makes_a_surge_and_mass_is_conserved(surge):
    tr, rigid = surge["liquid_surge"].trace, surge["hilly_stall"].trace
    after, rigid_after = tr["time"] > 3330.0, rigid["time"] > 3330.0
    rise = tr["pressure_upstream"][after].max() - rigid["pressure_upstream"][rigid_after].max()
    assert rise > SURGE_MIN
    assert tr["speed"][after].max() > (1 + OVERSHOOT_MIN) * rigid["speed"][rigid_after].max()
    assert abs(sampled_mass_residual(tr)) < SAMPLED_MASS_TOL * tr["line_mass"][0]


def test_summary_excursions_and_peak_line_pressure(surge):
    from pig_transit.report import summarise

    rigid, comp = summarise(surge["hilly_stall"]), summarise(surge["liquid_surge"])
    for s in (rigid, comp):
        assert s["stop_starts [1]"] == 1 and s["stall_durations [s]"] == [s["stalls"][0]["duration [s]"]]
        assert s["time_above_window [s]"] == 0.0 == s["distance_above_window [m]"]  # 2.1 m/s < the 4 m/s top
    # the rigid column of one bore after the launch: highest at the inlet, the run's max inlet pressure
    assert rigid["peak_line_pressure [Pa]"] == rigid["max_inlet_pressure [Pa]"]
    assert rigid["peak_line_pressure_position [m]"] == 0.0
    # the compressible line: the profile's 21 points; the peak is the inlet's or higher, one of the points' time
    tr = surge["liquid_surge"].trace
    assert comp["peak_line_pressure_basis"] == "pressure profile (21 points) and either side of the PIG"
    assert comp["peak_line_pressure [Pa]"] >= comp["max_inlet_pressure [Pa]"]
    k = int(np.flatnonzero(tr["time"] == comp["peak_line_pressure_time [s]"])[0])
    row = [tr[f"pressure_profile_{j:02d}"][k] for j in range(21)] + [tr["pressure_upstream"][k]]
    assert comp["peak_line_pressure [Pa]"] == max(row)
    assert tr["pressure_profile_00"][k] == tr["inlet_pressure"][k]


def test_time_and_distance_above_the_window(fmu_dir, tmp_path):
    """A window whose top is below the steady speed: above it all the time and distance after the launch."""
    from pig_transit.report import launch_end, summarise

    text = (Path(load_scenario("paper_water").path).read_text()
            .replace("speed_window = [0.3, 5.0]", "speed_window = [0.5, 1.0]"))
    res = run_scenario(load_scenario(_write(tmp_path, text)), fmu_dir=fmu_dir, progress=False)
    s, (k, _) = summarise(res), launch_end(res)
    tr = res.trace
    assert s["time_above_window [s]"] == pytest.approx(tr["time"][-2] - tr["time"][k], rel=1e-12)
    assert s["distance_above_window [m]"] == pytest.approx(tr["position"][-2] - tr["position"][k], rel=1e-12)
    assert s["peak_speed [m/s]"] == tr["speed"].max() > 1.0


def test_space_time_plot_of_a_compressible_run(surge, tmp_path):
    from pig_transit.cli import _plots
    from pig_transit.report import summarise

    res = surge["liquid_surge"]
    paths = _plots(res.scenario, res, summarise(res), tmp_path)
    assert tmp_path / "pressure_space_time.png" in paths
    assert (tmp_path / "pressure_space_time.png").stat().st_size > 10_000


GAS_HELD = """
[pipeline]
model = "compressible"
profile = "line.csv"
fluid = "natural_gas"
receiver_pressure = 5.0e6
[pipeline.compressible]
cells = 300
[pipeline.flow_schedule]
quantity = "mass_flow"
points = [[0.0, 150.0]]
[pig]
map = "gasmap.csv"
mass = 2000.0
seal_contact_force = 1.5e5
bypass_diameter = 0.28
initial_position = 500.0
[run]
stop_time = 60.0
step = 0.5
"""
HELD_TOL = 0.005
"""Bound on the relative spread of a held PIG's pressure drop over the last 20 s (converged exchange)."""


def test_a_pig_held_in_gas_needs_the_held_step(fmu_dir, tmp_path):
    """30 km of natural gas at 50 bar, 150 kg/s; static friction holds the PIG. At 0.5 s the Jacobi exchange
    chatters (stick-slip every few steps); with held_step = 0.05 s it converges and the PIG stays held."""
    from pig_transit.cli import main
    from pig_transit.report import summarise

    (tmp_path / "line.csv").write_text("distance [m],elevation [m]\n0,0\n30000,0\n")
    assert main(["map", "orifice", "--holes", "8", "--hole-diameter", "0.1", "--loss-coefficient", "1.5",
                 "--pipe-diameter", "0.9868", "--density", "40", "--out", str(tmp_path / "gasmap.csv")]) == 0
    chatter = run_scenario(load_scenario(_write(tmp_path, GAS_HELD)), fmu_dir=fmu_dir, progress=False)
    held = run_scenario(load_scenario(_write(tmp_path, GAS_HELD + "held_step = 0.05\n")), fmu_dir=fmu_dir,
                        progress=False)
    assert summarise(chatter)["stop_starts [1]"] > 10
    tr = held.trace
    assert summarise(held)["stop_starts [1]"] == 0 and np.all(tr["stuck"][1:] != 0)
    dp = tr["pressure_drop"][tr["time"] > 40.0]
    assert dp.max() - dp.min() < HELD_TOL * dp.mean()
    with pytest.raises(ScenarioError,
                       match=r"run.held_step = 1.0 s: must be finite and > 0.0 and <= the step 0.5 s \(run.step\)$"):
        load_scenario(_write(tmp_path, GAS_HELD + "held_step = 1.0\n"))


BREAKOUT_TOL = 1e-3
"""Bound on |F_drive / static limit - 1| at the last held sample before the break-out: the drop grows by about
10 Pa per 0.02 s held step against some 200 kPa."""


@pytest.fixture(scope="module")
def gas(fmu_dir):
    """The bundled gas_surge scenario, to its arrival."""
    return run_scenario(load_scenario("gas_surge"), fmu_dir=fmu_dir, progress=False)


def test_gas_pig_sticks_at_the_heavy_wall_restarts_and_surges(gas):
    from pig_transit.report import summarise

    s, tr = summarise(gas), gas.trace
    assert s["arrived"]
    at_wall = [st for st in s["stalls"] if 4000.0 <= st["position [m]"] <= 4012.0]  # the 0.9552 m spool
    assert len(at_wall) == 1 and at_wall[0]["duration [s]"] > 60.0 and at_wall[0]["restart_time [s]"] is not None
    assert s["peak_speed [m/s]"] > 2 * gas.scenario.run.speed_window[1]  # a surge: over twice the window's top
    assert s["peak_speed_time [s]"] > at_wall[0]["restart_time [s]"] and s["time_above_window [s]"] > 0
    assert abs(sampled_mass_residual(tr)) < SAMPLED_MASS_TOL * tr["line_mass"][0]
    pressures = [tr[k] for k in tr if k.startswith("pressure_profile_")] + [tr["pressure_upstream"],
                                                                             tr["pressure_downstream"]]
    assert np.min(pressures) > 0.0 and np.all(np.isfinite(pressures))


def test_gas_pig_breaks_out_when_the_drive_reaches_mu_s_n1_plus_the_contact_table(gas):
    """Closed form at the last held sample: F_drive = dp (A - A_h) in the 0.9552 m bore equals the static limit
    mu_s N1 + f_cs(0.9552 m) (pig_model.contact), N1 from the map at the sample's gas density and flow."""
    from pig_model.geometry import circle_area

    tr, held = gas.trace, gas_surge_break_out(gas)
    k = held.index
    assert tr["stuck"][k + 1] == 0  # the break-out follows
    assert held.drop == pytest.approx(tr["pressure_drop"][k], rel=1e-9)
    ring = circle_area(0.9552) - circle_area(gas.scenario.pig.bypass_diameter)  # the PIG's face in the spool [m2]
    assert held.drive == pytest.approx(held.drop * ring, rel=1e-12)
    assert abs(held.drive / held.limit - 1.0) < BREAKOUT_TOL
    assert tr["friction_force"][k] == pytest.approx(held.drive, rel=1e-12)  # held: the static reaction is the drive
