"""The figures README quotes for the gas line's checks, measured with the tests' own calls (not a timing).

``python bench/gas_checks.py [CHECK ...]`` prints, for each CHECK (default: all, in this order):

* ``joukowsky``, ``isothermal``, ``rigid``, ``mass``, ``grid``, ``step``, ``breakout``, ``coupling``: the
  checks of ``tests/test_compressible.py`` (README, "Checks" and "Coupling with PigTransit");
* ``held_coupling``: the same coupling with a PIG that static friction holds (README: it diverges; no test);
* ``face_crossings``: the PIG's speed excursion on 10 km of ``gas_surge``'s line
  (``tests/test_compressible_face_crossings.py``);
* ``gas_surge``: the break-out drive against the static limit and the sampled mass books of the bundled
  ``gas_surge`` run (``tests/test_compressible_scenarios.py``), its lowest pressure and peak gas velocity;
* ``spool``: ``gas_surge`` to 6 s after its PIG meets the heavy-wall spool, with and without ``run.held_step``
  (``tests/test_gas_surge_speeds.py``);
* ``fine_hold``: ``gas_surge`` to past its surge with the master's ``FINE_HOLD`` as it is and as good as none
  (:data:`NO_HOLD`, set on ``pig_transit.master`` for that run only): the PIG's peak pressure drop.

The measuring code is ``tests/gas_figures.py``, which the tests assert on.
"""

import argparse
import dataclasses
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))  # the tests' measuring code

import gas_figures as gf
import numpy as np

SPOOL_STOP, SPOOL_END = gf.MEETS_SPOOL, gf.SPOOL_END
"""The ``spool`` runs' stop time [s] and the end [m] of ``gas_surge``'s heavy-wall spool (``tests/gas_figures.py``)."""
SURGE_STOP = 1400.0
"""Stop time [s] of the ``fine_hold`` runs: past ``gas_surge``'s break-out (t = 1315 s) and surge."""
NO_HOLD = 1e-9
"""``FINE_HOLD`` [s] of the run without it: the master steps at ``held_step`` only on the steps that start with
the PIG held or in a transient (0 would never use ``held_step``: the hold ends where it starts)."""


def pct(ratio: float) -> str:
    """``ratio - 1`` [1] as a signed percentage."""
    return f"{100.0 * (ratio - 1.0):+.3f} %"


def joukowsky() -> None:
    jk = gf.joukowsky()
    print(f"joukowsky: surge {jk.plateau / 1e5:.4f} bar against rho a dv {jk.joukowsky / 1e5:.4f} bar "
          f"({pct(jk.plateau / jk.joukowsky)}); return {jk.back:.4f} s against 2L/a {jk.return_time:.4f} s "
          f"({pct(jk.back / jk.return_time)})")


def isothermal() -> None:
    gd = gf.steady_gas_drop()
    print(f"isothermal: steady drop {gd.drop / 1e5:.4f} bar against fluids' {gd.fluids_drop / 1e5:.4f} bar "
          f"({pct(gd.drop / gd.fluids_drop)}); mass flow spread {gd.flow_spread:.1e} of its mean")


def rigid() -> None:
    rows = gf.rigid_column()
    flow = max(abs(q / qr - 1.0) for q, qr, _, _ in rows)
    rise = max(abs(r / rr - 1.0) for _, _, r, rr in rows)
    print(f"rigid: at 240, 320, 400, 500 s outlet flow within {100 * flow:.3f} %, inlet pressure rise within "
          f"{100 * rise:.3f} % of the rigid column")


def mass() -> None:
    residual, m0, p_min = gf.transit_mass_books()
    print(f"mass: (mass change - (in - out)) / mass = {residual / m0:.1e} of {m0 / 1e3:.1f} t; lowest pressure "
          f"{p_min / 1e5:.2f} bar")


def grid() -> None:
    coarse, _ = gf.transit(gf.gas_line(50), 5e4, 2.0)
    fine, _ = gf.transit(gf.gas_line(100), 5e4, 2.0)
    print(f"grid: arrival {coarse:.2f} s on 50 cells, {fine:.2f} s on 100 ({pct(fine / coarse)})")


def step() -> None:
    limit = gf.step_limit(gf.gas_line(50))
    small, _ = gf.transit(gf.gas_line(50), 5e4, 0.25)
    large, _ = gf.transit(gf.gas_line(50), 5e4, limit)
    print(f"step: arrival {small:.2f} s at 0.25 s steps, {large:.2f} s at the limit {limit:.2f} s "
          f"({pct(large / small)})")


def breakout() -> None:
    b = gf.breakout_at_launch()
    print(f"breakout: {b.time:.2f} s against the closed form {b.closed:.2f} s ({pct(b.time / b.closed)}); peak "
          f"{b.peak:.2f} m/s, {b.peak / b.gas_speed:.1f}x the gas speed {b.gas_speed:.3f} m/s")


def coupling() -> None:
    speeds, mismatch = gf.moving_bypass_pig_in_gas()
    print(f"coupling: after 200 s speed {np.mean(speeds):.4f} m/s, standard deviation "
          f"{100 * np.std(speeds) / np.mean(speeds):.4f} % of it; line's jump against the PIG's drop: mean "
          f"{100 * np.mean(mismatch):+.4f} %")


def held_coupling() -> None:
    drops = gf.held_bypass_pig_in_gas()
    print(f"held_coupling: N2 = 4e5 N, PIG's drop at 0.5, 1, 1.5, 2 s: "
          f"{', '.join(f'{dp / 1e3:.1f}' for dp in drops)} kPa")


def face_crossings() -> None:
    time, speed, faces = gf.face_crossing_travel()
    steady = time >= gf.FACE_SETTLED
    print(f"face_crossings: 10 km, {gf.FACE_CELLS} cells, from {gf.FACE_SETTLED:.0f} s to {gf.FACE_STOP:.0f} s "
          f"({np.ptp(faces[steady]):.0f} faces crossed): mean speed {speed[steady].mean():.4f} m/s, excursion "
          f"{100 * gf.face_crossing_excursion(time, speed):.4f} % of it")


def _gas_surge(stop_time: float | None = None, held_step: str = "as bundled"):
    """``gas_surge`` through the FMUs as ``pig-transit run`` runs it, to ``stop_time`` [s] (default its arrival),
    with its ``run.held_step`` or (``held_step = "none"``) without one."""
    from pig_transit.config import load_scenario
    from pig_transit.master import run_scenario

    sc = load_scenario("gas_surge")
    if held_step == "none":
        sc = dataclasses.replace(sc, run=dataclasses.replace(sc.run, held_step=None))
    return run_scenario(sc, stop_time=stop_time, progress=False)


def gas_surge() -> None:
    res = _gas_surge()
    tr, held = res.trace, gf.gas_surge_break_out(res)
    m0 = tr["line_mass"][0]
    pressures = [tr[k] for k in tr if k.startswith("pressure_profile_")] + [tr["pressure_upstream"],
                                                                             tr["pressure_downstream"]]
    after = tr["time"] > tr["time"][held.index]
    print(f"gas_surge: last held sample t = {tr['time'][held.index]:.2f} s: drive dp (A - A_h) "
          f"{held.drive / 1e3:.2f} kN against mu_s N1 + f_cs {held.limit / 1e3:.2f} kN "
          f"(|F / limit - 1| = {abs(held.drive / held.limit - 1.0):.1e}); sampled mass books "
          f"{abs(gf.sampled_mass_residual(tr)) / m0:.1e} of the line's {m0 / 1e3:.0f} t; lowest pressure "
          f"{np.min(pressures) / 1e6:.3f} MPa; gas at the PIG after the break-out peaks at "
          f"{tr['fluid_velocity'][after].max():.1f} m/s")


def spool() -> None:
    for held_step in ("as bundled", "none"):
        tr = _gas_surge(SPOOL_STOP, held_step).trace
        u = tr["fluid_velocity"]
        print(f"spool: held_step {held_step}, to {SPOOL_STOP:.0f} s: gas velocity at the PIG {u.min():.1f} to "
              f"{u.max():.1f} m/s; PIG at {tr['position'][-1]:.1f} m "
              f"({'past' if tr['position'][-1] > SPOOL_END else 'short of'} the spool's end {SPOOL_END:.0f} m)")


def _surge_figures(trace) -> str:
    """The PIG's peak drop from meeting the spool on, its break-out, the longest step in the :data:`FINE_HOLD`
    window after it, and its peak speed, of a ``gas_surge`` ``trace``."""
    t, dp = trace["time"], trace["pressure_drop"]
    late = t > SPOOL_STOP - 6.0  # from the PIG meeting the spool
    k = int(np.flatnonzero(late)[np.argmax(dp[late])])
    out = int(np.flatnonzero((trace["stuck"] != 0) & (trace["position"] > 4000.0))[-1]) + 1  # first moving
    after = (t > t[out]) & (t <= t[out] + 5.0)
    steps = np.diff(t, prepend=t[0])
    return (f"peak PIG drop from {SPOOL_STOP - 6.0:.0f} s {dp[k] / 1e3:.1f} kPa at t = {t[k]:.2f} s; break-out "
            f"t = {t[out]:.2f} s, longest step in the 5 s after it {steps[after].max():.3f} s, largest drop there "
            f"{dp[after].max() / 1e3:.1f} kPa; peak speed {trace['speed'].max():.3f} m/s")


def fine_hold() -> None:
    import pig_transit.master as master

    bundled = master.FINE_HOLD
    for hold in (bundled, NO_HOLD):
        master.FINE_HOLD = hold
        try:
            tr = _gas_surge(SURGE_STOP).trace
        finally:
            master.FINE_HOLD = bundled
        print(f"fine_hold: FINE_HOLD {hold:g} s, to {SURGE_STOP:.0f} s: {_surge_figures(tr)}")


CHECKS = {f.__name__: f for f in (joukowsky, isothermal, rigid, mass, grid, step, breakout, coupling,
                                    held_coupling, face_crossings, gas_surge, spool, fine_hold)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("checks", nargs="*", metavar="CHECK", help=f"checks to print (default all): {', '.join(CHECKS)}")
    args = ap.parse_args(argv)
    unknown = [name for name in args.checks if name not in CHECKS]
    if unknown:
        ap.error(f"CHECK = {unknown[0]!r}: must be one of {', '.join(CHECKS)}")
    chosen = args.checks or list(CHECKS)
    for name in chosen:
        CHECKS[name]()
    print(f"gas_checks: {len(chosen)} checks printed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
