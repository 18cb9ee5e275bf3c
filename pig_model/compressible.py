"""One-dimensional transient flow of a gas or a slightly compressible liquid in a full pipe, with a PIG.

Equations
---------
Mass and momentum of a full pipe of bore ``D(x)``, area ``A(x)``, elevation
``z(x)`` (Wylie and Streeter, *Fluid Transients in Systems*, 1993, Prentice
Hall, ch. 2; Ghidaoui et al., Appl. Mech. Rev. 58(1),
2005, doi:10.1115/1.1828050), for the mass flow ``G = rho u A`` [kg/s]::

    d(rho A)/dt + dG/dx = 0
    dG/dt + A dp/dx + rho A g dz/dx + f G|G| / (2 D rho A) = 0

with the barotropic law ``p = p_ref + a^2 (rho - rho_ref)`` of
:mod:`pig_model.barotropic` (isothermal ideal gas, or liquid with a wave
speed). The convective term ``d(G u)/dx`` is left out: it is of order
``(u/a)^2`` against the pressure gradient (below 1e-2 for u < 40 m/s in
natural gas) and its omission is the usual one for gas-pipeline transients
(Wylie and Streeter 1993). The Darcy factor ``f(Re, eps/D)`` is
``fluids.friction.friction_factor`` (Clamond/Colebrook, laminar 64/Re), the
same function as the rigid model of :mod:`pig_model.pipeline`, tabulated
once per relative roughness in ``log Re`` and refreshed every few steps.

Method
------
A staggered finite-volume grid (Patankar, *Numerical Heat Transfer and Fluid
Flow*, Hemisphere, 1980, sec. 6.3): ``N`` equal cells
carry the mass ``m_i``, the ``N + 1`` faces the mass flow ``G_j``. Each
step is explicit "forward-backward" (symplectic Euler): the faces' momentum
first, from the old pressures, with friction and the quadratic boundary
losses (valve, pump curve) implicit in one factor ``G_new |G_old|`` so they
cannot become unstable; then the cells' mass from the new face flows. The
mass update is a telescoping sum of face flows: the line's mass changes by
exactly the inflow minus outflow the scheme books. Stability needs the
acoustic Courant number ``(a + |u|) dt / dx`` below one; the line
sub-steps every communication step at :data:`COURANT`. Why this method: it
is conservative by construction (the mass checks), explicit and vectorised
(cost linear in the cells, no matrix), and handles sections of different
bore and wave speed, elevation and an internal moving boundary without
the interpolations that characteristics need on a fixed grid.

The PIG
-------
A moving internal boundary at ``x_pig`` in one of two modes:

* ``"pressure_drop"``: the pressure jump ``dp_pig`` (the PIG FMU's
  output) acts on the face momentum. It is spread as a linear ramp one cell
  wide centred on ``x_pig``, so the three faces about it carry the
  quadratic B-spline's shares of it (the triangular-shaped cloud of
  particle-mesh codes: Hockney and Eastwood, *Computer Simulation Using
  Particles*, 1988, ISBN 0-85274-392-0, ch. 5; docs/references.md [tsc]).
  Shared linearly between the two faces
  either side instead, the steady cell masses around the PIG have a kink at
  each face, the face flows that carry them along step as it crosses one,
  and its speed blipped by 3 % there (``bench/face_blips.py``). Fluid
  passes the PIG at the bypass rate ``rho A (u - v_pig)`` the momentum
  balance gives. The velocity the line reports at the PIG is that rate,
  read on the faces with the jump's shares, over the mean density two
  cells either side (outside the ramp), plus ``v_pig``: in steady travel
  it does not change as the PIG crosses faces. Within 1.5 cells of an end
  the end face's share moves to the face inside it.
* ``"sealed"``: a PIG without bypass is a piston: the face at ``x_pig``
  carries ``G = rho A v_pig``; ``dp_pig`` is ignored and the pressures on
  either side are outputs for the PIG's force balance.

The PIG's place is resolved to its ramp, one cell; it is held one cell from either end.

Not modelled: heat transfer (isothermal gas), real-gas compressibility
factor, slack flow and column separation (a cell whose pressure would go
negative stops the step with an error), the convective term.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from fluids.friction import friction_factor
from fluids.numerics import brenth

from .barotropic import IdealGas, Liquid
from .checks import check_number
from .geometry import circle_area
from .parameters import GRAVITY, WALL_ROUGHNESS
from .pipeline import Pump
from .profile import PipelineProfile
from .schedule import Schedule

__all__ = ["Inlet", "Outlet", "CompressibleLine", "INLET_KINDS", "OUTLET_KINDS", "PIG_MODES", "PRESSURE_PROBES"]

COURANT = 0.7
"""Acoustic Courant number ``(a + |u|) dt / dx`` [1] of the sub-steps: forward-backward stepping is stable
below 1 on the interior and below about 1/sqrt(2) at the half-cell boundary faces."""
SUBSTEP_OVERHEAD_CELLS = 2000
"""A sub-step's fixed cost [1], in cell updates: the README's ``bench/compressible.py`` row gives 20.5, 25 and
48 us a sub-step at 500, 1 000 and 4 000 cells, about 17 us and 0.008 us a cell."""
MAX_SUBSTEP_WORK = 5e7
"""Most work [1] one communication step may take, in cell updates, each sub-step counted as its cells plus
:data:`SUBSTEP_OVERHEAD_CELLS`: about 0.4 s of one ``doStep`` at that bench's costs, whatever the cells, so
that a huge step is refused instead of hanging the host (a count of sub-steps alone let a fine grid's step
run far longer)."""
FRICTION_REFRESH = 8
"""Sub-steps [1] between re-evaluations of the Darcy factor from the Reynolds number."""
RE_TABLE = np.linspace(0.0, 9.0, 9 * 24 + 1)
"""log10(Re) nodes [1] of the friction table: 24 per decade keep the interpolation within 1e-4 of fluids."""
STEADY_TOLERANCE = 1e-10
"""Relative tolerance [1] on the mass flow of the steady initial state."""
PIG_CELLS_PER_STEP = 1.0
"""Cells [1] the PIG may cross in one communication step while its inputs are held (the step limit)."""

INLET_KINDS = ("pressure", "flow", "mass_flow", "pump")
OUTLET_KINDS = ("pressure", "valve")
PIG_MODES = ("pressure_drop", "sealed")
PRESSURE_PROBES = 21
"""Points [1] of :meth:`CompressibleLine.pressure_profile`, ``x = k L / 20``: enough for a space-time map of a
line's surges (every 5 % of its length), few enough to pass as FMU outputs every step."""


INLET_COLUMNS = {"pressure": ("inlet_pressure", "Pa"), "flow": ("inlet_flow", "m3/s"),
                 "mass_flow": ("inlet_mass_flow", "kg/s")}
"""Per scheduled :class:`Inlet` kind: the schedule's column and unit in a schedule file
(``time [s],inlet_flow [m3/s]``)."""


@dataclass(frozen=True)
class Inlet:
    """Inlet boundary.

    Parameters
    ----------
    kind : str
        ``"pressure"`` (schedule [Pa]), ``"flow"`` (volume flow at inlet
        density, schedule [m3/s]), ``"mass_flow"`` (schedule [kg/s]) or
        ``"pump"`` (head curve).
    schedule : Schedule, optional
        For every kind but ``"pump"``.
    pump : Pump, optional
        For ``"pump"``.
    """

    kind: str
    schedule: Schedule | None = None
    pump: Pump | None = None

    def __post_init__(self) -> None:
        if self.kind not in INLET_KINDS:
            raise ValueError(f"inlet_mode = {self.kind!r}: must be one of {', '.join(INLET_KINDS)}")
        if (self.kind == "pump") != (self.pump is not None) or (self.kind == "pump") == (self.schedule is not None):
            raise ValueError(f"inlet_mode = {self.kind!r}: needs a pump for 'pump', else a schedule")


@dataclass(frozen=True)
class Outlet:
    """Outlet boundary.

    Parameters
    ----------
    kind : str
        ``"pressure"`` (fixed pressure) or ``"valve"`` (valve to a reservoir).
    pressure : float
        Outlet or reservoir pressure [Pa].
    valve_area : float
        Valve discharge coefficient times full-open area ``Cd A`` [m2], > 0 for a valve.
    opening : Schedule, optional
        Valve opening [1] in [0, 1] against time (default fully open).
    """

    kind: str
    pressure: float
    valve_area: float = 0.0
    opening: Schedule | None = None

    def __post_init__(self) -> None:
        if self.kind not in OUTLET_KINDS:
            raise ValueError(f"outlet_mode = {self.kind!r}: must be one of {', '.join(OUTLET_KINDS)}")
        check_number("outlet_pressure", self.pressure, "Pa")
        if self.kind == "valve":
            check_number("valve_area", self.valve_area, "m2", low=0.0, low_open=True)
            if self.opening is not None and (self.opening.low != 0.0 or self.opening.high != 1.0):
                raise ValueError("valve_opening schedule: must be bounded to [0, 1]")

    def open_area(self, t: float) -> float:
        """``Cd A`` times the opening at ``t`` [m2]."""
        return self.valve_area * (1.0 if self.opening is None else self.opening.at(t))


class _Work:
    """The sub-step's work arrays, allocated once per line and overwritten by every sub-step (not state).

    Parameters
    ----------
    cells : int
        The line's cells ``N``.

    Attributes
    ----------
    rho, p : numpy.ndarray
        Cell densities [kg/m3] and pressures [Pa], ``N`` each.
    rho_f, drive, resist : numpy.ndarray
        Face densities [kg/m3], the pressure difference driving each face [Pa] and its implicit loss
        factor [1/s], ``N + 1`` each.
    scratch : numpy.ndarray
        An intermediate product, ``N + 1``.
    """

    __slots__ = ("drive", "p", "resist", "rho", "rho_f", "scratch")

    def __init__(self, cells: int):
        self.rho, self.p = np.empty(cells), np.empty(cells)
        self.rho_f, self.drive, self.resist, self.scratch = (np.empty(cells + 1) for _ in range(4))


def _ramp_shares(r: float) -> tuple[float, float, float]:
    """The quadratic B-spline's shares [1] on faces ``c - 1``, ``c``, ``c + 1`` of a PIG ``r`` cells past face
    ``c`` (:meth:`CompressibleLine.pig_shares`), as three floats."""
    return 0.5 * (0.5 - r) ** 2, 0.75 - r * r, 0.5 * (0.5 + r) ** 2


class CompressibleLine:
    """State and time stepping of the compressible line (see the module docstring for the method).

    Parameters
    ----------
    profile : PipelineProfile
        Elevation and bore along the line (sections of different bore are its rows).
    fluid : IdealGas or Liquid
        The barotropic fluid.
    inlet : Inlet
        Inlet boundary.
    outlet : Outlet
        Outlet boundary.
    cells : int
        Number of equal cells, >= 4.
    roughness : float
        Wall roughness [m], >= 0.
    wall_thickness : float or sequence of float, optional
        Wall thickness [m], one value or one per profile station (linear
        between); needed for a liquid whose wave speed is Korteweg's.
    pig_mode : str
        ``"pressure_drop"`` or ``"sealed"`` (see the module docstring).
    """

    def __init__(self, profile: PipelineProfile, fluid: IdealGas | Liquid, inlet: Inlet, outlet: Outlet,
                 cells: int = 200, roughness: float = WALL_ROUGHNESS, wall_thickness=None,
                 pig_mode: str = "pressure_drop"):
        cells = check_number("cells", cells, integer=True, low=4)
        if pig_mode not in PIG_MODES:
            raise ValueError(f"pig_mode = {pig_mode!r}: must be one of {', '.join(PIG_MODES)}")
        check_number("wall_roughness", roughness, "m", low=0.0)
        self.profile, self.fluid, self.inlet, self.outlet = profile, fluid, inlet, outlet
        self.pig_mode = pig_mode
        self.N = n = cells
        self.dx = dx = profile.length / n
        xc = (np.arange(n) + 0.5) * dx
        xf = np.arange(n + 1) * dx
        dc = np.array([profile.bore(x) for x in xc])
        self.bore_f = df = np.array([profile.bore(x) for x in xf])
        self.area_f = af = circle_area(df)
        thickness = self._wall_thickness(wall_thickness, xc)
        self.a2 = fluid.wave_speed_squared(dc, thickness)
        self.a_max = float(np.sqrt(self.a2.max()))
        self.volume = circle_area(dc) * dx
        self.inv_volume = 1.0 / self.volume
        self.offset = fluid.reference_pressure - self.a2 * fluid.reference_density  # p = a2 rho + offset
        dxf = np.full(n + 1, dx)
        dxf[0] = dxf[-1] = 0.5 * dx
        self.coef = af / dxf
        z = [profile.elevation_at(x) for x in (0.0, *xc, profile.length)]
        self.gdz = GRAVITY * np.diff(z)
        self._friction_setup(roughness, df, af)
        self.m = self.volume * fluid.reference_density
        self.G = np.zeros(n + 1)
        self.time = self.mass_in = self.mass_out = 0.0
        self._pig = (0.0, 0.0, 0.0)
        self.substeps = 0  # sub-steps taken [1], for benchmarks (not part of the state)
        self._work = _Work(n)

    def _wall_thickness(self, wall_thickness, xc):
        if wall_thickness is None:
            return np.full(self.N, np.nan)
        e = np.atleast_1d(np.asarray(wall_thickness, dtype=float))
        if e.size == 1:
            return np.full(self.N, float(e[0]))
        if e.size != len(self.profile.distance):
            raise ValueError(f"wall_thickness: {e.size} values for {len(self.profile.distance)} profile stations")
        return np.interp(xc, self.profile.distance, e)

    # -- friction ------------------------------------------------------------------
    def _friction_setup(self, roughness, df, af):
        rel = np.round(roughness / df, 12)
        self._groups = []
        for ed in np.unique(rel):
            idx = np.nonzero(rel == ed)[0]
            table = np.array([friction_factor(10.0 ** r, float(ed)) for r in RE_TABLE])
            self._groups.append((idx, table))
        self.re_per_g = df / (af * self.fluid.viscosity)
        self.half_over_da = 0.5 / (df * af)
        self.fr = np.zeros(len(df))
        self._since_refresh = FRICTION_REFRESH

    def darcy(self, mass_flow: np.ndarray) -> np.ndarray:
        """Darcy factor [1] per face at face mass flows ``mass_flow`` [kg/s] (tabulated fluids factor)."""
        lre = np.log10(np.clip(np.abs(mass_flow) * self.re_per_g, 1.0, 1e9))
        if len(self._groups) == 1:
            return np.interp(lre, RE_TABLE, self._groups[0][1])
        f = np.empty_like(lre)
        for idx, table in self._groups:
            f[idx] = np.interp(lre[idx], RE_TABLE, table)
        return f

    def _refresh_friction(self):
        self.fr = self.darcy(self.G) * self.half_over_da  # f / (2 D A) [1/m3]
        self._since_refresh = 0

    # -- state ---------------------------------------------------------------------
    def density(self) -> np.ndarray:
        """Density per cell [kg/m3]."""
        return self.m * self.inv_volume

    def pressure(self) -> np.ndarray:
        """Pressure per cell [Pa]."""
        return self._pressure_of(self.m)

    def _pressure_of(self, m: np.ndarray) -> np.ndarray:
        """Pressure per cell [Pa] of the cell masses ``m`` [kg] (the barotropic law)."""
        return self.a2 * (m * self.inv_volume) + self.offset

    def cell_centres(self) -> np.ndarray:
        """Cell centres [m]."""
        return (np.arange(self.N) + 0.5) * self.dx

    def pressure_profile(self, points: int = PRESSURE_PROBES) -> np.ndarray:
        """Pressure [Pa] at ``points`` equally spaced ``x = k L / (points - 1)``: the inlet and outlet pressures
        at the ends, the cell pressures interpolated linearly between cell centres inside (a PIG's jump is
        spread over the two cells about it)."""
        x = np.linspace(0.0, self.N * self.dx, points)
        p = np.interp(x, self.cell_centres(), self.pressure())
        p[0], p[-1] = self.inlet_pressure(), self.outlet_pressure()
        return p

    @property
    def line_mass(self) -> float:
        """Mass of fluid in the line [kg]."""
        return float(self.m.sum())

    def get_state(self) -> dict:
        """The evolving state (arrays copied)."""
        return {"m": self.m.copy(), "G": self.G.copy(), "fr": self.fr.copy(), "time": self.time,
                "mass_in": self.mass_in, "mass_out": self.mass_out, "since": self._since_refresh,
                "pig": self._pig}

    def set_state(self, state: dict) -> None:
        """Restore a state from :meth:`get_state`, checked first: nothing changes if it is refused.

        Raises
        ------
        ValueError
            Naming the entry, for an array of another length than this line's, a value that is not a finite
            number, a sub-step count that is not a whole number >= 0, or cells whose pressure would be <= 0.
        """
        arrays = {}
        for key, size in (("m", self.N), ("G", self.N + 1), ("fr", self.N + 1)):
            a = np.asarray(state[key], dtype=float)
            if a.shape != (size,) or not np.isfinite(a).all():
                raise ValueError(f"state {key}: must be {size} finite numbers (this line's), got shape {a.shape}")
            arrays[key] = a.copy()
        numbers = [state[k] for k in ("time", "mass_in", "mass_out")] + list(state["pig"])
        if len(state["pig"]) != 3 or not all(isinstance(v, (int, float)) and not isinstance(v, bool)
                                              and math.isfinite(v) for v in numbers):
            raise ValueError("state time, mass_in, mass_out and pig (3 numbers): must be finite numbers")
        since = state["since"]
        if isinstance(since, bool) or not isinstance(since, int) or since < 0:
            raise ValueError(f"state since = {since!r}: must be a whole number of sub-steps >= 0")
        with np.errstate(over="ignore"):  # refused below, naming the pressure
            p = self._pressure_of(arrays["m"])
        self._check_state_pressures(p, "state: ")
        self.m, self.G, self.fr = arrays["m"], arrays["G"], arrays["fr"]
        self.time, self.mass_in, self.mass_out = state["time"], state["mass_in"], state["mass_out"]
        self._since_refresh, self._pig = since, tuple(state["pig"])

    def initialise_rest(self, pressure: float) -> None:
        """At rest at the uniform ``pressure`` [Pa], > 0."""
        check_number("initial_pressure", pressure, "Pa", low=0.0, low_open=True)
        rho = (pressure - self.offset) / self.a2
        self._check_density(rho, "initial_pressure", pressure)
        with np.errstate(over="ignore"):  # an overflow is refused below, naming the pressure
            self.m = rho * self.volume
        self.G = np.zeros(self.N + 1)
        self.time = self.mass_in = self.mass_out = 0.0
        self._check_state_pressures(self.pressure(), "initial_state = 'rest': ")
        self._refresh_friction()

    def _check_pressures(self, p: np.ndarray, what: str = "") -> None:
        """Raise ``ValueError`` unless every cell pressure ``p`` [Pa] is above 0 (NaN is not; one reduction,
        as every sub-step checks it: +inf passes, and :meth:`_check_finite` refuses it where a state is set)."""
        if not p.min() > 0.0:
            self._check_finite(p, what)
            i = int(np.argmin(p))
            raise ValueError(f"{what}pressure {p[i]:.6g} Pa at x = {(i + 0.5) * self.dx:.6g} m, t = {self.time:.6g} "
                             "s: the line would empty (slack flow and column separation are not modelled)")

    def _check_finite(self, p: np.ndarray, what: str = "") -> None:
        """Raise ``ValueError`` naming the first cell pressure ``p`` [Pa] that is not finite."""
        finite = np.isfinite(p)
        if not finite.all():
            i = int(np.argmin(finite))
            raise ValueError(f"{what}pressure {float(p[i])!r} Pa at x = {(i + 0.5) * self.dx:.6g} m, "
                             f"t = {self.time:.6g} s: not finite (the parameters or inputs lie beyond what the "
                             "line model can hold)")

    def _check_state_pressures(self, p: np.ndarray, what: str = "") -> None:
        """:meth:`_check_finite`, then :meth:`_check_pressures`: for a state set (a start, a restore, a step's end)."""
        self._check_finite(p, what)
        self._check_pressures(p, what)

    def _check_density(self, rho, what, value):
        if np.any(rho <= 0.0):
            raise ValueError(f"{what} = {value!r} Pa: gives a density <= 0 in the {self.fluid.name} "
                             f"(reference pressure {self.fluid.reference_pressure!r} Pa)")

    # -- the PIG -------------------------------------------------------------------
    def pig_faces(self, x: float) -> tuple[int, float]:
        """``(c, r)``: the PIG at ``x`` [m] lies ``r`` cells past face ``c``, its nearest (``|r| <= 1/2``); it is
        held one cell from either end."""
        s = min(max(x / self.dx, 1.0), self.N - 1.0)
        c = math.floor(s + 0.5)
        return c, s - c

    def jump_shares(self, c: int, r: float) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`pig_shares` of the PIG ``r`` cells past face ``c`` (:meth:`pig_faces`), an end face's share
        (the PIG within 1.5 cells of an end) moved to the face inside it: all of the jump acts on interior
        faces (an inlet may impose its face's flow)."""
        return np.array(self._jump_share_values(c, r)), self.pig_shares(r)[1]  # the fractions: as the ramp's

    def _jump_share_values(self, c: int, r: float) -> tuple[float, float, float]:
        """:meth:`jump_shares`'s shares [1] on faces ``c - 1``, ``c``, ``c + 1``, as three floats (each sub-step's)."""
        s0, s1, s2 = _ramp_shares(r)
        if c == 1:
            return 0.0, s0 + s1, s2
        if c == self.N - 1:
            return s0, s1 + s2, 0.0
        return s0, s1, s2

    @staticmethod
    def pig_shares(r: float) -> tuple[np.ndarray, np.ndarray]:
        """``(shares, fractions)`` [1] on faces ``c - 1``, ``c``, ``c + 1`` of a PIG ``r`` cells past face ``c``.

        The PIG's jump is a linear ramp one cell wide centred on the PIG, held by the cells as their averages:
        ``shares`` (the quadratic B-spline at the PIG) is the part of the jump each face carries, ``fractions``
        the part that lies upstream of it. A jump at the faces either side with weights linear in ``x`` leaves
        the cells' steady masses with a kink at each face, so the face flows that move them step as the PIG
        crosses one; with the ramp both are continuous in ``x``.
        """
        return np.array(_ramp_shares(r)), np.array((0.0, 0.5 - r, 1.0))

    def at_pig(self, x: float) -> dict:
        """Flow state at the PIG at ``x`` [m]: velocity [m/s], density [kg/m3], pressures either side [Pa].

        The pressures are those of the cells just outside the faces that carry the jump; the density is the
        mean of :meth:`either_side`'s, two cells either side, continuous as the PIG moves. The velocity is
        the PIG's speed ``v`` plus the mass flux past it over that density: each face's flux less ``v`` times
        the ramp's density at the face, weighted by the face's share of the jump (:meth:`jump_shares`). In
        steady travel the face flows are one flux past the PIG plus the ramp's density moving at ``v``, so
        the velocity holds still as the PIG crosses faces.
        """
        rho, p, G = self.density(), self.pressure(), self.G
        v = self._pig[2]
        if self.pig_mode == "sealed":
            j = self._sealed_face(x)
            return {"velocity": v, "density": float(self._rho_faces()[j]), "up": float(p[j - 1]),
                    "down": float(p[j])}
        c, r = self.pig_faces(x)
        shares, fractions = self.jump_shares(c, r)
        up, down = self.either_side(rho, c, r)
        ramp = up + fractions * (down - up)
        past = shares @ (G[c - 1:c + 2] / self.area_f[c - 1:c + 2] - v * ramp)  # [kg/(m2 s)]
        mean = 0.5 * (up + down)
        return {"velocity": float(v + past / mean), "density": float(mean), "up": float(p[max(c - 2, 0)]),
                "down": float(p[min(c + 1, self.N - 1)])}

    def either_side(self, values: np.ndarray, c: int, r: float) -> tuple[float, float]:
        """``(upstream, downstream)`` of the per-cell ``values`` two cells from a PIG ``r`` cells past face
        ``c``: linear between the two cells outside its ramp on each side (the end cell near an end), so
        continuous as the PIG moves (the cells just outside step by a cell's gradient as the nearest face
        changes)."""
        far, near = 0.5 - r, 0.5 + r
        last = self.N - 1
        return (float(far * values[max(c - 3, 0)] + near * values[max(c - 2, 0)]),
                float(far * values[min(c + 1, last)] + near * values[min(c + 2, last)]))

    def _sealed_face(self, x: float) -> int:
        return min(max(round(x / self.dx), 1), self.N - 1)

    # -- stepping ------------------------------------------------------------------
    def step_limit(self, pig_speed: float) -> float:
        """Longest communication step [s] with the PIG's inputs held: it crosses at most one cell."""
        v = abs(pig_speed)
        return math.inf if v == 0.0 else PIG_CELLS_PER_STEP * self.dx / v

    def advance(self, step: float, pig_position: float = 0.0, pig_pressure_drop: float = 0.0,
                pig_speed: float = 0.0) -> None:
        """Integrate over ``step`` [s] with the PIG moving at ``pig_speed`` [m/s] from ``pig_position`` [m].

        Raises
        ------
        ValueError
            For a non-finite input, a step above :meth:`step_limit`, or a
            pressure that would fall to zero (slack flow is not modelled);
            the state is then unchanged.
        """
        check_number("communication step", step, "s", low=0.0, low_open=True)
        x0 = check_number("pig_position", pig_position, "m")
        dp = check_number("pig_pressure_drop", pig_pressure_drop, "Pa")
        v = check_number("pig_speed", pig_speed, "m/s")
        limit = self.step_limit(v)
        if step > limit * (1.0 + 1e-12):
            raise ValueError(f"communication step = {step!r} s: above the limit {limit:.6g} s, in which the PIG "
                             f"at {v!r} m/s crosses one cell ({self.dx:.6g} m); use a shorter step")
        u_max = float(np.max(np.abs(self.G) / (self._rho_faces() * self.area_f)))
        need = step * (self.a_max + u_max) / (COURANT * self.dx)  # sub-steps, as a float: a huge step overflows no int
        most = math.floor(MAX_SUBSTEP_WORK / (self.N + SUBSTEP_OVERHEAD_CELLS))
        if need > most:
            raise ValueError(f"communication step = {step!r} s: needs {math.ceil(need):.4g} sub-steps under the "
                             f"Courant limit, more than the {most} one step of {self.N} cells may take "
                             f"(MAX_SUBSTEP_WORK); use a step of at most {most * step / need:.6g} s")
        n = max(1, math.ceil(need))
        dt = step / n
        saved = self.get_state()
        try:
            with np.errstate(over="ignore", invalid="ignore"):  # a state gone non-finite is refused, named
                for k in range(n):
                    self._pig = (x0 + v * (k + 0.5) * dt, dp, v)
                    self._substep(dt, self.time + (k + 1) * dt)
            self._check_end_state()
        except ValueError:
            self.set_state(saved)
            raise
        self._pig = (x0 + v * step, dp, v)
        self.time = saved["time"] + step
        self.substeps += n

    def _check_end_state(self) -> None:
        """Raise ``ValueError`` unless the state after a step is finite (the outputs derive from it)."""
        self._check_state_pressures(self.pressure())
        if not np.isfinite(self.G).all():
            j = int(np.argmin(np.isfinite(self.G)))
            raise ValueError(f"mass flow {float(self.G[j])!r} kg/s at x = {j * self.dx:.6g} m, t = {self.time:.6g} "
                             "s: not finite (the parameters or inputs lie beyond what the line model can hold)")

    def _rho_faces(self) -> np.ndarray:
        rho = self.m * self.inv_volume
        return np.concatenate(([rho[0]], 0.5 * (rho[1:] + rho[:-1]), [rho[-1]]))

    def _substep(self, dt: float, t_end: float) -> None:
        """One forward-backward step of ``dt`` [s] ending at ``t_end`` [s], updating ``m`` and ``G`` in place
        through the line's work arrays: no array data is allocated (the friction refresh, every
        :data:`FRICTION_REFRESH` sub-steps, still allocates its own)."""
        if self._since_refresh >= FRICTION_REFRESH:
            self._refresh_friction()
        self._since_refresh += 1
        w, m, G = self._work, self.m, self.G
        rho, p, rho_f, resist = w.rho, w.p, w.rho_f, w.resist
        np.multiply(m, self.inv_volume, out=rho)
        np.multiply(self.a2, rho, out=p)
        p += self.offset
        self._check_pressures(p)
        np.add(rho[1:], rho[:-1], out=rho_f[1:-1])
        rho_f[1:-1] *= 0.5
        rho_f[0], rho_f[-1] = rho[0], rho[-1]
        self._fill_drive(t_end)
        push = np.multiply(self.coef, dt, out=w.scratch)  # G_new = (G + dt coef drive) / (1 + dt resist)
        push *= w.drive
        G += push
        resist *= dt
        resist += 1.0
        G /= resist
        self._impose_face_flows(t_end)
        change = np.subtract(G[1:], G[:-1], out=w.scratch[:-1])  # the cells' net outflow [kg/s]
        change *= dt
        m -= change
        self.mass_in += dt * G[0]
        self.mass_out += dt * G[-1]

    def _fill_drive(self, t_end: float) -> None:
        """Fill the work arrays ``drive`` [Pa] (pressure, boundaries, gravity, the PIG's jump) and ``resist``
        [1/s] (friction, pump, valve) of the faces from ``rho``, ``p`` and ``rho_f`` and the old ``G``."""
        w, G = self._work, self.G
        rho, p, rho_f, drive, resist = w.rho, w.p, w.rho_f, w.drive, w.resist
        np.subtract(p[:-1], p[1:], out=drive[1:-1])
        np.abs(G, out=resist)
        resist *= self.fr
        resist /= rho_f
        drive[0] = self._inlet_drive(t_end, p[0], rho[0], G[0], resist)
        drive[-1] = self._outlet_drive(t_end, p[-1], rho[-1], G[-1], resist)
        drive -= np.multiply(rho_f, self.gdz, out=w.scratch)
        x, dp, _ = self._pig
        if self.pig_mode != "sealed" and dp != 0.0:
            c, r = self.pig_faces(x)
            s0, s1, s2 = self._jump_share_values(c, r)
            drive[c - 1] -= s0 * dp
            drive[c] -= s1 * dp
            drive[c + 1] -= s2 * dp

    def _impose_face_flows(self, t_end: float) -> None:
        """Set the new ``G`` [kg/s] of the faces whose flow is imposed: a flow inlet, a closed valve, a sealed PIG."""
        G, rho = self.G, self._work.rho
        kind = self.inlet.kind
        if kind == "mass_flow":
            G[0] = self.inlet.schedule.at(t_end)
        elif kind == "flow":
            G[0] = rho[0] * self.inlet.schedule.at(t_end)
        if self.outlet.kind == "valve" and self.outlet.open_area(t_end) == 0.0:
            G[-1] = 0.0
        if self.pig_mode == "sealed":
            x, _, v = self._pig
            j = self._sealed_face(x)
            G[j] = self._work.rho_f[j] * self.area_f[j] * v

    def _inlet_drive(self, t, p0, rho0, g0, resist) -> float:
        """Pressure difference driving the inlet face [Pa]; adds the pump curve's loss to ``resist``."""
        kind = self.inlet.kind
        if kind == "pressure":
            return self.inlet.schedule.at(t) - p0
        if kind == "pump":
            pump = self.inlet.pump
            resist[0] += self.coef[0] * GRAVITY * pump.coefficient * abs(g0) / rho0
            return pump.suction_pressure + rho0 * GRAVITY * pump.shutoff_head - p0
        return 0.0

    def _outlet_drive(self, t, p_last, rho_last, g_last, resist) -> float:
        """Pressure difference driving the outlet face [Pa]; adds the valve's loss to ``resist``."""
        out = self.outlet
        if out.kind == "valve":
            area = out.open_area(t)
            if area > 0.0:
                resist[-1] += self.coef[-1] * abs(g_last) / (2.0 * rho_last * area * area)
        return p_last - out.pressure

    # -- boundary outputs ----------------------------------------------------------
    def inlet_pressure(self) -> float:
        """Pressure at the inlet, ``x = 0`` [Pa]: the boundary's, or extrapolated from the first two cells."""
        kind = self.inlet.kind
        p = self.pressure()
        if kind == "pressure":
            return self.inlet.schedule.at(self.time)
        if kind == "pump":
            pump, rho0 = self.inlet.pump, self.m[0] * self.inv_volume[0]
            return pump.suction_pressure + rho0 * GRAVITY * pump.head(self.G[0] / rho0)
        return float(1.5 * p[0] - 0.5 * p[1])

    def outlet_pressure(self) -> float:
        """Pressure at the outlet, ``x = L`` [Pa]: the fixed one, or upstream of the valve (extrapolated)."""
        if self.outlet.kind == "pressure":
            return self.outlet.pressure
        p = self.pressure()
        return float(1.5 * p[-1] - 0.5 * p[-2])

    def inlet_flow(self) -> float:
        """Volume flow at the inlet at the first cell's density [m3/s]."""
        return float(self.G[0] / (self.m[0] * self.inv_volume[0]))

    # -- steady initial state ------------------------------------------------------
    def initialise_steady(self, pig_position: float = 0.0, pig_pressure_drop: float = 0.0) -> None:
        """The discrete steady flow of the boundaries at ``t = 0``, a ``"pressure_drop"`` PIG held at its place.

        Raises
        ------
        ValueError
            If no forward or reverse steady flow satisfies the boundaries.
        """
        if self.pig_mode == "sealed" and self.inlet.kind != "pressure":
            raise ValueError("initial_state = 'steady': a sealed PIG blocks the line; start at rest")
        if self.outlet.kind == "valve" and self.outlet.open_area(0.0) ** 2 == 0.0:
            raise ValueError("initial_state = 'steady': the outlet valve is closed at t = 0, so no flow passes; "
                             "start at rest (initial_state = 'rest')")
        dp = np.zeros(self.N + 1)
        if self.pig_mode == "pressure_drop":
            c, r = self.pig_faces(pig_position)
            dp[c - 1:c + 2] = self.jump_shares(c, r)[0] * pig_pressure_drop
        self._pig = (pig_position, pig_pressure_drop, 0.0)
        residual = self._steady_residual(dp)
        if self.inlet.kind == "mass_flow":
            g = self.inlet.schedule.at(0.0)
        else:
            g = self._bracketed_root(residual)
        p = self._march(g, dp)
        self.time = self.mass_in = self.mass_out = 0.0
        self._check_state_pressures(p, "initial_state = 'steady': ")  # in bounds, it may still empty the line
        self.m = (p - self.offset) / self.a2 * self.volume
        self.G = np.full(self.N + 1, g)
        self._refresh_friction()

    def _bracketed_root(self, residual) -> float:
        hi = 1e-3
        while residual(hi) * residual(-hi) > 0.0:
            hi *= 2.0
            if hi > 1e9:
                raise ValueError("initial_state = 'steady': no steady flow satisfies the inlet and outlet")
        lo = 0.0
        if residual(0.0) * residual(hi) > 0.0:
            lo, hi = -hi, 0.0
        return brenth(residual, lo, hi, xtol=1e-14, rtol=STEADY_TOLERANCE)

    def _steady_residual(self, dp):
        """``r(G)``: the inlet boundary's pressure (or flow) mismatch of the steady march at mass flow ``G``."""
        inlet = self.inlet

        def residual(g):
            p = self._march(g, dp)
            if not math.isfinite(p[0]):  # no steady state at this flow: far off the root
                return float(-p[0] if inlet.kind == "flow" else p[0])
            rho0 = (p[0] - self.offset[0]) / self.a2[0]
            if inlet.kind == "flow":
                return g - rho0 * inlet.schedule.at(0.0)
            fr0 = float(self.darcy(np.array([g]))[0]) * self.half_over_da[0]
            need = p[0] + rho0 * self.gdz[0] + fr0 * g * abs(g) / (rho0 * self.coef[0])
            if inlet.kind == "pressure":
                return need - inlet.schedule.at(0.0)
            pump = inlet.pump
            return need - pump.suction_pressure - rho0 * GRAVITY * pump.head(g / rho0)

        return residual

    def _march(self, g: float, dp: np.ndarray) -> np.ndarray:
        """Cell pressures [Pa] of the discrete steady state at mass flow ``g`` [kg/s], from the outlet upstream."""
        n = self.N
        loss = (self.darcy(np.full(n + 1, g)) * self.half_over_da / self.coef * g * abs(g)).tolist()
        gdz, a2, off = self.gdz.tolist(), self.a2.tolist(), self.offset.tolist()
        p = [0.0] * n
        out = self.outlet
        # a valve open at t = 0: initialise_steady refuses a closed one (or an area whose square underflows)
        extra = g * abs(g) / (2.0 * out.open_area(0.0) ** 2) if out.kind == "valve" else 0.0
        up = out.pressure
        for j in range(n, 0, -1):  # face j: p[j-1] from the pressure downstream of it
            rho_dn = None if j == n else (up - off[j]) / a2[j]
            guess = up
            for _ in range(60):
                rho_up = (guess - off[j - 1]) / a2[j - 1]
                rf = rho_up if rho_dn is None else 0.5 * (rho_up + rho_dn)
                if rf <= 0.0:
                    return np.full(n, -np.inf)
                new = up + rf * gdz[j] + (loss[j] + (extra if j == n else 0.0)) / rf + dp[j]
                if abs(new - guess) <= 1e-13 * abs(new):
                    break
                guess = new
            p[j - 1] = up = new
        return np.asarray(p)
