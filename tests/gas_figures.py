"""The measured figures of the gas line's checks, one function each, for the tests and ``bench/gas_checks.py``.

The tests assert on what these return; ``python bench/gas_checks.py`` prints it, so every figure README quotes for
these checks comes from the same calls as the test that bounds it. Pressures [Pa], times [s], speeds [m/s].
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from fluids.compressible import isothermal_gas

from pig_model.barotropic import Liquid, get_gas
from pig_model.compressible import CompressibleLine, Inlet, Outlet
from pig_model.pipeline import FlowSchedule, PipelineFlow
from pig_model.profile import PipelineProfile
from pig_model.schedule import Schedule

WATER = Liquid("water", 998.2, 1.0e-3, wave_speed=1200.0)
METHANE = get_gas("methane")


def flat(length, bore):
    """A flat line of one bore."""
    return PipelineProfile((0.0, length), (0.0, 0.0), (bore, bore))


def pressure_inlet(p):
    """An inlet held at ``p`` [Pa]."""
    return Inlet("pressure", Schedule.constant("inlet_pressure", "Pa", p))


def transit(line, dp, step, x0=0.0):
    """Arrival time [s] and lowest pressure [Pa] of a PIG carried at the local fluid velocity with pressure drop
    ``dp`` [Pa] at communication step ``step`` [s]."""
    x, t, p_min = x0, 0.0, math.inf
    length = line.profile.length
    while x < length:
        v = line.at_pig(x)["velocity"]
        line.advance(step, x, dp, v)
        p_min = min(p_min, float(line.pressure().min()))
        x, t = x + v * step, t + step
        assert t < 1e5, "PIG does not arrive"
    return t - (x - length) / v, p_min


def gas_line(cells):
    """10 km of 0.5 m bore, 50 kg/s of methane into 40 bar, starting from the steady flow with the PIG."""
    line = CompressibleLine(flat(10000.0, 0.5), METHANE,
                            Inlet("mass_flow", Schedule.constant("inlet_mass_flow", "kg/s", 50.0)),
                            Outlet("pressure", 40e5), cells=cells)
    line.initialise_steady(0.0, 5e4)
    return line


class Joukowsky(NamedTuple):
    """Instantaneous closure of a valve at the end of 500 m of water, a = 1200 m/s."""

    plateau: float  # mean pressure rise at the valve between 0.2 and 1.8 L/a [Pa]
    joukowsky: float  # rho a dv [Pa]
    back: float  # first time after L/a the rise falls below half of rho a dv [s]
    return_time: float  # 2 L/a [s]


def joukowsky() -> Joukowsky:
    """The surge and its return time after closing the valve in 1 ms steps over three L/a."""
    length, bore, a, rho = 500.0, 0.5, 1200.0, 998.2
    closing = Schedule("valve_opening", "1", (0.0, 1e-9), (1.0, 0.0), 0.0, 1.0)
    line = CompressibleLine(flat(length, bore), WATER, pressure_inlet(20e5),
                            Outlet("valve", 1e5, valve_area=0.003, opening=closing), cells=200, roughness=0.0)
    line.initialise_steady()
    u0 = line.G[-1] / (rho * math.pi * bore * bore / 4)
    p0 = line.pressure()[-1]
    times, rise = [], []
    for _ in range(int(3 * length / a / 1e-3)):
        line.advance(1e-3)
        times.append(line.time)
        rise.append(line.pressure()[-1] - p0)
    times, rise = np.array(times), np.array(rise)
    jk = rho * a * u0
    plateau = rise[(times > 0.2 * length / a) & (times < 1.8 * length / a)].mean()
    back = times[np.argmax((times > length / a) & (rise < 0.5 * jk))]
    return Joukowsky(float(plateau), float(jk), float(back), 2 * length / a)


class GasDrop(NamedTuple):
    """Steady isothermal methane, 10 km of 0.5 m bore, 60 to 40 bar."""

    drop: float  # the line's pressure drop [Pa]
    fluids_drop: float  # fluids.compressible.isothermal_gas's at the line's mass flow and friction factor [Pa]
    flow_spread: float  # spread of the face mass flows over their mean [1]: steady when small


def steady_gas_drop() -> GasDrop:
    """The line's steady drop after 600 s of stepping from rest, against fluids' isothermal equation."""
    p1, p2, length, bore = 60e5, 40e5, 10000.0, 0.5
    line = CompressibleLine(flat(length, bore), METHANE, pressure_inlet(p1), Outlet("pressure", p2), cells=50)
    line.initialise_rest(p2)
    for _ in range(60):
        line.advance(10.0)
    g = line.G
    fd = float(line.darcy(g[:1])[0])
    p2_fluids = isothermal_gas(p1 / (METHANE.gas_constant * METHANE.temperature), fd, P1=p1, L=length, D=bore,
                               m=float(g.mean()))
    return GasDrop(p1 - p2, p1 - p2_fluids, float(np.ptp(g) / g.mean()))


def rigid_column() -> list[tuple[float, float, float, float]]:
    """A 400 s flow ramp of 5 km of oil over a ridge, compressible against ``pig_model.pipeline``.

    Returns
    -------
    list of tuple
        At t = 240, 320, 400 and 500 s: outlet flow of the line and of the rigid column [m3/s], inlet pressure
        rise over the outlet's of the line and of the rigid column [Pa].
    """
    length, bore, p_out = 5000.0, 0.3, 10e5
    ramp = np.linspace(0.0, 400.0, 41)  # 80 wave travel times L/a
    flow = 0.1 * np.sin(0.5 * math.pi * ramp / 400.0) ** 2
    profile = PipelineProfile((0.0, 2500.0, length), (0.0, 30.0, 10.0), (bore, bore, bore))
    line = CompressibleLine(profile, Liquid("oil", 850.0, 0.01, wave_speed=1000.0),
                            Inlet("flow", Schedule("inlet_flow", "m3/s", tuple(ramp), tuple(flow))),
                            Outlet("pressure", p_out), cells=50)
    line.initialise_steady()
    rigid = PipelineFlow(profile, 850.0, 0.01, 4.5e-5, p_out, schedule=FlowSchedule(tuple(ramp), tuple(flow)))
    rows = []
    for t in range(1, 501):
        line.advance(1.0)
        if t in (240, 320, 400, 500):
            rigid.advance(t - 1.0, 1.0, 0.0)
            rows.append((line.G[-1] / line.density()[-1], rigid.flow_rate,
                         line.inlet_pressure() - p_out, rigid.inlet_pressure - p_out))
    return rows


def transit_mass_books() -> tuple[float, float, float]:
    """(mass change - (inflow - outflow)) [kg], initial mass [kg] and lowest pressure [Pa] over a whole transit
    of :func:`gas_line` (50 cells, 2 s steps), the PIG included."""
    line = gas_line(50)
    m0 = line.line_mass
    _, p_min = transit(line, 5e4, 2.0)
    return line.line_mass - m0 - (line.mass_in - line.mass_out), m0, p_min


def step_limit(line) -> float:
    """The communication step [s] at the PIG's limit dx / v on :func:`gas_line`, 5 % under the outlet's speed."""
    v_max = 1.05 * max(line.at_pig(x)["velocity"] for x in (0.0, 10000.0))  # it speeds up as the gas expands
    return line.dx / v_max


class Breakout(NamedTuple):
    """A sealed PIG held at 500 m of 5 km of methane until its drive reaches static friction."""

    time: float  # when the drive first exceeds static friction [s]
    closed: float  # the closed form F V / (A a^2 mdot) + ramp/2 [s]
    peak: float  # the PIG's peak speed after the break-out [m/s]
    gas_speed: float  # the inflow's gas velocity at the outlet's density [m/s]


def breakout_at_launch() -> Breakout:
    """Fill behind the PIG at 5 kg/s (20 s ramp) into 20 bar; static 1e5 N, kinetic half of it, 1 t of PIG."""
    a2 = METHANE.gas_constant * METHANE.temperature
    length, bore, launch, p0 = 5000.0, 0.5, 500.0, 20e5
    area = math.pi * bore * bore / 4
    mdot, ramp, static = 5.0, 20.0, 1e5  # [kg/s], [s], [N]
    line = CompressibleLine(flat(length, bore), METHANE,
                            Inlet("mass_flow", Schedule("inlet_mass_flow", "kg/s", (0.0, ramp), (0.0, mdot))),
                            Outlet("pressure", p0), cells=100, pig_mode="sealed")
    line.initialise_rest(p0)
    # isothermal gas behind the stuck PIG: dp = a^2 M(t) / V, M = mdot (t - ramp/2) after the ramp
    closed = static * (area * launch) / (area * a2 * mdot) + ramp / 2
    x, v, t, step, broke, peak = launch, 0.0, 0.0, 0.1, None, 0.0
    while t < 120.0:
        s = line.at_pig(x)
        force = (s["up"] - s["down"]) * area
        if broke is None and force > static:
            broke = t
        if broke is not None:  # kinetic friction half the static: the PIG surges
            v = max(0.0, v + step * (force - 0.5 * static) / 1000.0)
        line.advance(step, x, 0.0, v)
        x, t, peak = x + v * step, t + step, max(peak, v)
    return Breakout(broke, closed, peak, mdot / (p0 / a2 * area))


def bypass_pig_in_gas(seal_contact_force: float):
    """``(line, pig, bypass diameter [m])``: 10 km of natural gas, 0.6 m bore, 60 kg/s into 40 bar from the
    steady flow, and an 800 kg PigDynamics with an 8 x 0.04 m orifice map at 500 m, at rest."""
    from pig_model.dynamics import PigDynamics, PigParameters
    from pig_model.orifice import orifice_map

    bore, launch = 0.6, 500.0
    line = CompressibleLine(flat(10000.0, bore), get_gas("natural_gas"),
                            Inlet("mass_flow", Schedule.constant("inlet_mass_flow", "kg/s", 60.0)),
                            Outlet("pressure", 40e5), cells=200)
    line.initialise_steady()
    fmap = orifice_map(8, 0.04, 1.5, bore, line.at_pig(launch)["density"])
    pig = PigDynamics(fmap, PigParameters(mass=800.0, pipe_length=10000.0, initial_position=launch,
                                          seal_contact_force=seal_contact_force))
    d = 0.04 * math.sqrt(8)
    pig.update_outputs(line.at_pig(launch)["velocity"], d, 0.0)
    return line, pig, d


def moving_bypass_pig_in_gas() -> tuple[np.ndarray, np.ndarray]:
    """:func:`bypass_pig_in_gas` with ``N2 = 2e4 N``, Jacobi-coupled at 0.5 s steps for 300 s.

    Returns
    -------
    tuple of numpy.ndarray
        After 200 s: the PIG's speeds [m/s], and the line's jump across the PIG (less the wall friction over
        the PIG's cells) over the PIG's pressure drop, less one [1].
    """
    line, pig, d = bypass_pig_in_gas(2e4)
    t, step, speeds, mismatch = 0.0, 0.5, [], []
    while t < 300.0:
        u = line.at_pig(pig.position)["velocity"]
        line.advance(step, pig.position, pig.pressure_drop, pig.speed)
        pig.advance(t, step, u, d, 0.0)
        t += step
        if t > 200.0:
            c, _ = line.pig_faces(pig.position)
            p, s = line.pressure(), line.at_pig(pig.position)
            friction = 3.0 * (p[c - 4] - p[c - 3])  # the wall friction from cell c - 2 to cell c + 1 (up, down)
            mismatch.append((s["up"] - s["down"] - friction) / pig.pressure_drop - 1.0)
            speeds.append(pig.speed)
    return np.array(speeds), np.array(mismatch)


def held_bypass_pig_in_gas(stop: float = 2.0) -> np.ndarray:
    """The PIG's pressure drops [Pa] at each 0.5 s step to ``stop`` [s] of :func:`bypass_pig_in_gas` with
    ``N2 = 4e5 N``, enough for static friction to hold it: the explicit exchange diverges."""
    line, pig, d = bypass_pig_in_gas(4e5)
    t, step, drops = 0.0, 0.5, []
    while t < stop:
        u = line.at_pig(pig.position)["velocity"]
        line.advance(step, pig.position, pig.pressure_drop, pig.speed)
        pig.advance(t, step, u, d, 0.0)
        t += step
        drops.append(pig.pressure_drop)
    return np.array(drops)


FACE_LENGTH, FACE_CELLS, FACE_LAUNCH, FACE_STEP = 10000.0, 50, 1000.0, 0.5
"""``gas_surge``'s line [m], cells [1] (200 m, as there), launch [m] and communication step [s], 10 km long."""
FACE_SETTLED = 150.0
"""Time [s] from which the travel is steady: the launch's pressure waves, which return from the outlet every
49 s (2 x 9 km at 370 m/s), have died down by then; the PIG crosses a face every 49 s."""
FACE_STOP = 500.0
"""Stop time [s]: seven face crossings after :data:`FACE_SETTLED`."""


def face_crossing_travel() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(time [s], speed [m/s], faces crossed [1])`` of ``gas_surge``'s PIG on 10 km of its line, coupled as
    the master does (the line's gas velocity and density to the PIG, its drop and speed to the line)."""
    from pig_model.dynamics import PigDynamics, PigParameters
    from pig_model.orifice import orifice_map
    from pig_model.parameters import PIPE_DIAMETER
    from pig_model.steady import steady_speed

    bore = PIPE_DIAMETER
    line = CompressibleLine(flat(FACE_LENGTH, bore), get_gas("natural_gas"),
                            Inlet("mass_flow", Schedule.constant("inlet_mass_flow", "kg/s", 75.0)),
                            Outlet("pressure", 20e5), cells=FACE_CELLS)
    line.initialise_steady()
    gas = line.at_pig(FACE_LAUNCH)
    fmap = orifice_map(4, 0.1, 1.5, bore, gas["density"])
    d = 0.1 * math.sqrt(4)  # one hole of the four's area, gas_surge's bypass_diameter [m]
    params = {"mass": 2500.0, "pipe_length": FACE_LENGTH, "initial_position": FACE_LAUNCH}
    v0 = steady_speed(PigDynamics(fmap, PigParameters(**params)).map, d, gas["velocity"]).speed
    pig = PigDynamics(fmap, PigParameters(**params, initial_speed=v0))  # at its steady speed: a short transient
    pig.update_outputs(gas["velocity"], d, 0.0)
    line.initialise_steady(FACE_LAUNCH, pig.pressure_drop)  # the line with the PIG's drop in it
    t, rows = 0.0, []
    while t < FACE_STOP:
        gas = line.at_pig(pig.position)
        pig.set_medium(gas["density"], bore)
        line.advance(FACE_STEP, pig.position, pig.pressure_drop, pig.speed)
        pig.advance(t, FACE_STEP, gas["velocity"], d, 0.0)
        t += FACE_STEP
        rows.append((t, pig.speed, pig.position))
    time, speed, position = np.array(rows).T
    return time, speed, np.floor(position / line.dx)


def face_crossing_excursion(time: np.ndarray, speed: np.ndarray) -> float:
    """Largest deviation of ``speed`` [m/s] from its linear trend from :data:`FACE_SETTLED` on, over its mean
    there [1]."""
    steady = time >= FACE_SETTLED
    trend = np.polyval(np.polyfit(time[steady], speed[steady], 1), time[steady])
    return float(np.abs(speed[steady] - trend).max() / speed[steady].mean())


class HeldSample(NamedTuple):
    """``gas_surge``'s last held sample at the heavy wall before the break-out."""

    index: int  # the sample in the trace [1]
    drive: float  # F = dp (A - A_h) from the map at the sample's gas density and velocity [N]
    limit: float  # mu_s N1 + f_cs(0.9552 m), the static limit [N]
    drop: float  # the map's dp [Pa]


def gas_surge_break_out(result) -> HeldSample:
    """Drive and static limit at the last held sample at the heavy wall of a ``gas_surge`` run ``result``."""
    from pig_model.contact import ContactFriction
    from pig_model.mapio import load_map

    sc, tr = result.scenario, result.trace
    k = int(np.flatnonzero((tr["stuck"] != 0) & (tr["position"] > 4000.0))[-1])
    bore, d = 0.9552, sc.pig.bypass_diameter
    # the PIG held the line's density of the sample before over the step (fluid_velocity is the PIG's own input)
    fmap = load_map(sc.pig.map, density=tr["fluid_density"][k - 1], bore=bore, seal_contact_force=0.0)
    F, mu_n1, dp, _ = fmap.evaluate(d, tr["fluid_velocity"][k])
    table = ContactFriction(*zip(*sc.pig.contact_friction, strict=True))
    limit = sc.pig.static_friction_coefficient / sc.pig.friction_coefficient * mu_n1 + table.at(bore)[1]
    return HeldSample(k, float(F), float(limit), float(dp))


def sampled_mass_residual(trace) -> float:
    """Line mass change less the trapezoid of the sampled in- minus outflow over a run's ``trace`` [kg]."""
    booked = np.trapezoid(trace["inlet_mass_flow"] - trace["outlet_mass_flow"], trace["time"])
    return float(trace["line_mass"][-1] - trace["line_mass"][0] - booked)


MEETS_SPOOL = 1012.0
"""Stop time [s] of the spool runs: 6 s after ``gas_surge``'s PIG meets its heavy-wall spool (at t = 1006 s)."""
SPOOL_END = 4012.0
"""End [m] of ``gas_surge``'s heavy-wall spool: a held PIG stays short of it."""
