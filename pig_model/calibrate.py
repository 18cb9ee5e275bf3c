"""Calibrate the force laws to the published points and regenerate the bundled maps.

``python -m pig_model.calibrate`` rewrites ``pig_model/data/water.csv`` and
``crude_oil.csv`` from ``pig_model/data/published_points.csv``; ``--check`` only
compares (:func:`map_difference`: the text the same but for numbers within
:data:`REPRODUCIBLE_REL`) and exits 1 on a difference; ``--out DIR`` writes
elsewhere; ``--report`` prints the map against every published value and
slope.

Method
------
1. Driving force (study, doi 10.1177/0020294020947123, "Driving force" table,
   four water points at U = 2.8 m/s). With the orifice law of
   :class:`pig_model.forces.DriveLaw`, ``ln F - ln[(rho/2)(A/A_b)^2 (A-A_b)]``
   is linear in ``ln w`` with intercept ``ln K`` and slope ``n``: an
   ordinary least-squares fit in log space, closed form.
2. Friction (doi 10.1177/0020294020947123, "Friction" table). With ``mu = 0.5`` and
   ``N2 = 4.8e4 N`` from the study, each published ``f`` gives
   ``N1 = f / mu - N2``; ``ln N1`` is fitted linearly in ``ln(dp / p_0)``,
   ``dp`` from the fitted drive law, giving ``c_N`` and ``p``.
3. Crude oil is not fitted: the same geometry and coefficients at the crude
   density 850 kg/m3 (density similarity; the bypass Reynolds number is
   above 1e5 for both media, where orifice loss does not depend on
   viscosity, so viscosity is not modelled).

The published slopes are not used in the fit; the tests compare them.
"""

from __future__ import annotations

import argparse
import math
import sys
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np

from .forcemap import ForceMap, MapMetadata
from .forces import FRICTION_COEFFICIENT, PRESSURE_SCALE, SEAL_CONTACT_FORCE, DriveLaw, FrictionLaw
from .geometry import REFERENCE_GEOMETRY, PigGeometry
from .mapio import bundled_map_path, format_map
from .media import CRUDE_OIL, WATER, Medium
from .parameters import FLOW_VELOCITY  # of the published points [m/s]
from .tables import parse_label, read_rows

__all__ = ["PublishedPoint", "read_published_points", "fit_laws", "CalibratedLaws", "build_map",
           "MAP_D_GRID", "MAP_W_GRID", "REPRODUCIBLE_REL", "map_difference", "main"]

MAP_D_GRID = np.round(0.05 + 0.01 * np.arange(61), 10)
"""Bundled map bypass diameters, 0.05 to 0.65 m every 0.01 m [m]."""
MAP_W_GRID = np.round(0.1 * np.arange(-50, 51), 10)
"""Bundled map slip velocities, -5 to +5 m/s every 0.1 m/s [m/s]."""
REPRODUCIBLE_REL = 1e-12
"""Relative difference [1] a regenerated map value may have from the bundled one: numpy's exp and power are
dispatched to the CPU's SIMD kernels, which may differ in the last bits from one CPU to another, so a
regenerated map is the same map, not the same bytes, on another CPU."""
SOURCE = ("pig-transit calibration (pig_model/calibrate.py) of the water CFD driving forces and "
          "friction forces of Measurement and Control 2020, doi 10.1177/0020294020947123 "
          "(docs/references.md)")


@dataclass(frozen=True)
class PublishedPoint:
    """One row of ``published_points.csv``; forces [N], slopes [N s/m] or [N/m], NaN if absent."""

    bypass_diameter: float
    pig_speed: float
    driving_force: float
    driving_force_dv: float
    driving_force_dd: float
    friction_force: float
    friction_force_dv: float
    friction_force_dd: float

    @property
    def slip_velocity(self) -> float:
        """``w = U - v`` [m/s] at the study's ``U = 2.8 m/s``."""
        return FLOW_VELOCITY - self.pig_speed


def read_published_points(path: str | Path | None = None) -> list[PublishedPoint]:
    """Read the published water points (default: the bundled file); an empty field is NaN."""
    if path is None:
        path = Path(str(resources.files("pig_model") / "data" / "published_points.csv"))
    rows = read_rows(path, ValueError, "published points file")
    names = [(parse_label(h) or (h.strip(), None))[0] for h in rows[0]]
    return [PublishedPoint(**{n: (float(v) if v.strip() else math.nan) for n, v in zip(names, row, strict=True)})
            for row in rows[1:]]


@dataclass(frozen=True)
class CalibratedLaws:
    """Fitted laws for one geometry; :meth:`drive` gives the law for a density."""

    loss_coefficient: float
    exponent: float
    pressure_factor: float
    pressure_exponent: float
    geometry: PigGeometry = REFERENCE_GEOMETRY

    def drive(self, density: float) -> DriveLaw:
        """The driving-force law at ``density`` [kg/m3]."""
        return DriveLaw(self.loss_coefficient, self.exponent, density, self.geometry)

    def friction(self, friction_coefficient=FRICTION_COEFFICIENT,
                 seal_contact_force=SEAL_CONTACT_FORCE) -> FrictionLaw:
        """The friction law with ``mu`` [1] and ``N2`` [N]."""
        return FrictionLaw(self.pressure_factor, self.pressure_exponent, friction_coefficient,
                           seal_contact_force, self.geometry)


def _line_fit(x: list[float], y: list[float]) -> tuple[float, float]:
    """Closed-form least squares ``y = a + b x``; returns ``(a, b)``."""
    n = len(x)
    mx = math.fsum(x) / n
    my = math.fsum(y) / n
    sxx = math.fsum((xi - mx) ** 2 for xi in x)
    sxy = math.fsum((xi - mx) * (yi - my) for xi, yi in zip(x, y, strict=True))
    b = sxy / sxx
    return my - b * mx, b


def fit_laws(points: list[PublishedPoint] | None = None,
             geometry: PigGeometry = REFERENCE_GEOMETRY, medium: Medium = WATER) -> CalibratedLaws:
    """Fit ``K``, ``n``, ``c_N`` and ``p`` to the published points (see module docstring)."""
    points = read_published_points() if points is None else points
    unit = DriveLaw(1.0, 0.0, medium.density, geometry)  # K = 1, n = 0: the geometric factor
    x, y = [], []
    for p in points:
        base = float(unit.driving_force(p.bypass_diameter, 1.0))
        x.append(math.log(p.slip_velocity))
        y.append(math.log(p.driving_force / base))
    ln_k, n = _line_fit(x, y)
    drive = DriveLaw(math.exp(ln_k), n, medium.density, geometry)
    lever = geometry.seal_area * math.tan(geometry.seal_angle)
    x, y = [], []
    for p in points:
        dp = float(drive.pressure_drop(p.bypass_diameter, p.slip_velocity))
        n1 = p.friction_force / FRICTION_COEFFICIENT - SEAL_CONTACT_FORCE
        x.append(math.log(dp / PRESSURE_SCALE))
        y.append(math.log(n1 / (lever * PRESSURE_SCALE)))
    ln_c, pexp = _line_fit(x, y)
    return CalibratedLaws(math.exp(ln_k), n, math.exp(ln_c), pexp, geometry)


def build_map(laws: CalibratedLaws, medium: Medium, d_grid=MAP_D_GRID, w_grid=MAP_W_GRID) -> ForceMap:
    """Tabulate the calibrated laws for ``medium`` on the given grid."""
    dd, ww = np.meshgrid(d_grid, w_grid, indexing="ij")
    drive = laws.drive(medium.density)
    fric = laws.friction()
    F = drive.driving_force(dd, ww)
    N1 = fric.seal_pressure_force(drive.pressure_drop(dd, ww))
    meta = MapMetadata(medium=medium.name, reference_density=medium.density,
                       pipe_diameter=laws.geometry.pipe_diameter,
                       seal_force_exponent=laws.pressure_exponent,
                       friction_coefficient=FRICTION_COEFFICIENT,
                       seal_contact_force=SEAL_CONTACT_FORCE, source=SOURCE)
    return ForceMap(d_grid, w_grid, F, N1, meta)


def map_texts() -> dict[str, str]:
    """The CSV text of every bundled map, regenerated from the published points."""
    laws = fit_laws()
    out = {}
    for medium in (WATER, CRUDE_OIL):
        note = (f"law: F_drive = K (rho/2) (A/A_b)^2 (A - A_b) sign(w) |w/1 m/s|^n, K = "
                f"{laws.loss_coefficient:.6g}, n = {laws.exponent:.6g}; N1 = c_N S tan(theta) "
                f"p0 (|dp|/p0)^p, c_N = {laws.pressure_factor:.6g}, p = "
                f"{laws.pressure_exponent:.6g}, p0 = 1e5 Pa",
                f"units: bypass_diameter m, slip_velocity m/s (U - v), forces N; medium "
                f"{medium.name}, viscosity {medium.viscosity} Pa s (not used by the law)")
        out[medium.name] = format_map(build_map(laws, medium), note)
    return out


def report(points: list[PublishedPoint] | None = None) -> str:
    """The bundled water map against every published value and slope, as text.

    Slopes are central differences of the map (step 1e-4 m/s and 1e-4 m).
    """
    from .mapio import load_map

    points = read_published_points() if points is None else points
    fmap = load_map("water")
    h = 1e-4

    def at(d, v):
        F, f, _, _ = fmap.forces(d, FLOW_VELOCITY - v)
        return float(F), float(f)

    lines = [f"{'d [m]':>6} {'v [m/s]':>8} {'quantity':>18} {'published':>11} {'map':>11} {'error':>8}"]
    for p in points:
        d, v = p.bypass_diameter, p.pig_speed
        F, f = at(d, v)
        slopes = {
            "dF/dv [N s/m]": (at(d, v + h)[0] - at(d, v - h)[0]) / (2 * h),
            "dF/dd [N/m]": (at(d + h, v)[0] - at(d - h, v)[0]) / (2 * h),
            "df/dv [N s/m]": (at(d, v + h)[1] - at(d, v - h)[1]) / (2 * h),
            "df/dd [N/m]": (at(d + h, v)[1] - at(d - h, v)[1]) / (2 * h),
        }
        rows = [("F_drive [N]", p.driving_force, F), ("f [N]", p.friction_force, f),
                ("dF/dv [N s/m]", p.driving_force_dv, slopes["dF/dv [N s/m]"]),
                ("dF/dd [N/m]", p.driving_force_dd, slopes["dF/dd [N/m]"]),
                ("df/dv [N s/m]", p.friction_force_dv, slopes["df/dv [N s/m]"]),
                ("df/dd [N/m]", p.friction_force_dd, slopes["df/dd [N/m]"])]
        for name, pub, value in rows:
            if math.isfinite(pub):
                lines.append(f"{d:6.2f} {v:8.2f} {name:>18} {pub:11.4g} {value:11.4g} "
                             f"{100 * (value / pub - 1):+7.1f}%")
    return "\n".join(lines)


def map_difference(text: str, bundled: str) -> str | None:
    """The first difference of the map ``text`` from ``bundled`` (both :func:`map_texts` form), or ``None``.

    Lines must be the same but for numeric fields, which may differ by :data:`REPRODUCIBLE_REL` of the
    larger magnitude.
    """
    ours, theirs = text.splitlines(), bundled.splitlines()
    if len(ours) != len(theirs):
        return f"{len(ours)} lines, the bundled map {len(theirs)}"
    for lineno, (a, b) in enumerate(zip(ours, theirs, strict=True), 1):
        fa, fb = a.split(","), b.split(",")
        if a != b and (len(fa) != len(fb) or not all(map(_same_number, fa, fb))):
            return f"line {lineno}: {a!r}, the bundled map {b!r}"
    return None


def _same_number(a: str, b: str) -> bool:
    if a == b:
        return True
    try:
        x, y = float(a), float(b)
    except ValueError:
        return False
    return abs(x - y) <= REPRODUCIBLE_REL * max(abs(x), abs(y))


def main(argv: list[str] | None = None) -> int:
    """Command line: regenerate (default), ``--check``, ``--report`` or ``--out DIR``."""
    ap = argparse.ArgumentParser(prog="python -m pig_model.calibrate", description=__doc__.split("\n")[0])
    ap.add_argument("--out", type=Path, help="directory to write to (default: the bundled data)")
    ap.add_argument("--check", action="store_true", help="compare with the bundled maps only")
    ap.add_argument("--report", action="store_true",
                    help="print the bundled water map against every published value and slope")
    args = ap.parse_args(argv)
    laws = fit_laws()
    if args.report:
        print(report())
        return 0
    print(f"K = {laws.loss_coefficient:.6g}, n = {laws.exponent:.6g}, "
          f"c_N = {laws.pressure_factor:.6g}, p = {laws.pressure_exponent:.6g}")
    status = 0
    for name, text in map_texts().items():
        target = bundled_map_path(name) if args.out is None else args.out / f"{name}.csv"
        if args.check:
            why = map_difference(text, target.read_text(encoding="utf-8")) if target.is_file() else "missing"
            print(f"{target}: " + ("the same map" if why is None else f"DIFFERS ({why})"))
            status |= 0 if why is None else 1
        else:
            target.parent.mkdir(parents=True, exist_ok=True)
            target.write_text(text, encoding="utf-8")
            print(f"wrote {target}")
    return status


if __name__ == "__main__":
    sys.exit(main())
