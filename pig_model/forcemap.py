"""Interpolated force maps ``F_drive(d, w)`` and seal force ``N1(d, w)``.

A :class:`ForceMap` holds, on a rectilinear grid of bypass diameter ``d``
[m] and slip velocity ``w = U - v`` [m/s], the driving force ``F_drive`` [N]
and the pressure-induced seal normal force ``N1`` [N]. From them it gives the
friction ``f = mu (N1 + N2)`` [N] for any ``mu`` and seal contact force
``N2`` and the pressure difference ``dp = F_drive / (A - A_b)`` [Pa].

Interpolation
-------------
The forces span many decades (``F ~ d^-4 |w|^n``), so the map interpolates
``ln|Q|`` linearly in ``ln d`` and ``ln|w|``: piecewise power laws, exact for
the calibrated law along ``w`` and within 1e-3 along ``d`` on the bundled
grid. ``F_drive`` is odd in ``w`` and ``N1`` even; both are zero at
``w = 0``. On the cell next to ``w = 0`` a power law through the origin is
used with the exponent of the neighbouring cell (linear if that exponent is
not positive or there is no neighbour), so values stay between the node
values of the cell.

Outside the map
---------------
Nothing is extrapolated. The scalar hot path :meth:`ForceMap.evaluate`
clamps ``d`` and ``w`` to the map edge and returns ``clamped=True`` so the
caller can log it; :meth:`ForceMap.forces` (the analysis path) raises
:class:`MapRangeError` by default or clamps and flags on request.

Density scaling
---------------
For a fluid of density ``rho`` other than the map's reference ``rho_ref``,
at the same ``d`` and ``w``: ``dp`` and ``F_drive`` scale with
``r = rho / rho_ref`` (orifice loss in the Reynolds-independent turbulent
regime), and ``N1 ~ |dp|^p`` scales with ``r^p``, ``p`` being the map's
``seal_force_exponent``.

Bore scaling
------------
In a pipe of local bore ``D`` other than the map's ``D_ref`` (areas ``A``
and ``A_ref``), at the same ``d`` and ``w``: the bypass carries the flow
``w A`` the PIG meets, so the orifice law of :mod:`pig_model.forces`
(doi 10.1177/0020294020947123, "Driving force": ``dp ~ (A / A_b)^2 w^n``)
scales ``dp`` with ``s^2``, ``s = A / A_ref``; the drive acts on the local
face, ``F_drive = dp (A - A_b)``; and ``N1 ~ |dp|^p`` scales with
``s^(2 p)`` (the seal's pressure lever kept at the map's: our assumption,
the seal area changes by ``~ 2 dD / D``, a few per cent in a heavy-wall
section). Density and bore are scalar factors: neither rebuilds a table.
"""

from __future__ import annotations

import itertools
import math
from array import array
from bisect import bisect_right
from dataclasses import dataclass

import numpy as np

from .checks import check_number
from .forces import FRICTION_COEFFICIENT, SEAL_CONTACT_FORCE
from .geometry import circle_area, face_area

__all__ = ["ForceMap", "MapRangeError", "MapFormatError", "MapMetadata", "BORE_RANGE", "KINK"]

BORE_RANGE = (0.5, 2.0)
"""Local bores [1, times the map's ``pipe_diameter``] the map may be scaled to (Bore scaling): our
assumption, the orifice similarity stretched no further than a factor 2 in bore (4 in area); heavy-wall
sections and reducers differ by a few per cent."""

KINK = 1e-9
"""Largest change [1] of a cell law's ``ln|Q|`` intercept or exponent across a slip node for which the
node is no kink (the power law continues across it; the bundled maps are one law per diameter along
``w``, equal across nodes to 5e-13). Such a node changes the slope ``dQ/dw`` by at most about
``KINK (1 + |ln w|)`` relative, far below what a quadrature across it notices."""


class MapFormatError(ValueError):
    """A force map (file or arrays) is malformed or non-physical.

    ``node``: the ``(i, j)`` grid indices (``d``, ``w``) of the offending value, if one value is at fault (a map
    file's reader turns it into the value's line).
    """

    def __init__(self, message: str, node: tuple[int, int] | None = None):
        super().__init__(message)
        self.node = node


class MapRangeError(ValueError):
    """A query lies outside the force map."""


@dataclass(frozen=True)
class MapMetadata:
    """Provenance and reference conditions of a force map.

    Parameters
    ----------
    medium : str
        Medium the map was computed for.
    reference_density : float
        Density the forces refer to [kg/m3].
    pipe_diameter : float
        Pipe inner diameter [m].
    seal_force_exponent : float
        ``p`` [1] in ``N1 ~ |dp|^p``, used for density scaling.
    friction_coefficient : float
        Reference ``mu`` [1].
    seal_contact_force : float
        Reference ``N2`` [N].
    source : str
        Free text: where the numbers come from.
    """

    medium: str
    reference_density: float
    pipe_diameter: float
    seal_force_exponent: float = 1.0
    friction_coefficient: float = FRICTION_COEFFICIENT
    seal_contact_force: float = SEAL_CONTACT_FORCE
    source: str = ""


def _segment_laws(w_axis: np.ndarray, table: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per cell, the power law ``ln|Q| = a + s ln|w|``: arrays ``(a, s)`` of shape ``(nd, nw - 1)``."""
    nd, nw = table.shape
    absw = np.abs(w_axis)
    with np.errstate(divide="ignore"):
        lw = np.log(absw)
        lq = np.log(np.abs(table))
    a = np.empty((nd, nw - 1))
    s = np.empty((nd, nw - 1))
    for j in range(nw - 1):
        w0, w1 = w_axis[j], w_axis[j + 1]
        if w0 != 0.0 and w1 != 0.0:
            s[:, j] = (lq[:, j + 1] - lq[:, j]) / (lw[j + 1] - lw[j])
            a[:, j] = lq[:, j] - s[:, j] * lw[j]
            continue
        # cell touching w = 0: power law through the origin
        if w0 == 0.0:
            k, nb = j + 1, (j + 1, j + 2)
        else:
            k, nb = j, (j - 1, j)
        if 0 <= nb[0] and nb[1] < nw and w_axis[nb[0]] * w_axis[nb[1]] > 0:
            sn = (lq[:, nb[1]] - lq[:, nb[0]]) / (lw[nb[1]] - lw[nb[0]])
        else:
            sn = np.ones(nd)
        sn = np.where(sn > 0.0, sn, 1.0)
        s[:, j] = sn
        a[:, j] = lq[:, k] - sn * lw[k]
    return a, s


# -- the interpolation kernel: one cell look-up, one blend, one law, for floats and arrays ------------
def _cell(nodes: list, x):
    """Index ``i`` of the cell ``[nodes[i], nodes[i + 1]]`` holding ``x``, clamped to ``[0, len - 2]``.

    ``x`` a float (bisection) or an array (vectorised); ``x`` on a node goes to the cell above it.
    """
    last = len(nodes) - 2
    if isinstance(x, (float, int)):
        return min(max(bisect_right(nodes, x) - 1, 0), last)
    return np.clip(np.searchsorted(nodes, x, side="right") - 1, 0, last)


def _blend(q0, q1, t):
    """Linear blend ``q0 + t (q1 - q0)`` of the cell laws of two neighbouring diameters (``t`` in [0, 1])."""
    return q0 + t * (q1 - q0)


def _power(a, s, lw, exp):
    """The cell's power law ``|Q| = exp(a + s ln|w|)``; ``exp`` is ``math.exp`` or ``np.exp``."""
    return exp(a + s * lw)


def _kink_rows(w_axis: list, laws: tuple) -> list[tuple[float, ...]]:
    """Per diameter cell ``i`` (rows ``i`` and ``i + 1`` of the laws), the slip nodes [m/s] where the
    interpolated forces have a kink in ``w``: ``w = 0``, the ends, and every node where a law's
    intercept or exponent changes by more than :data:`KINK` in either row."""
    nd, nw1 = laws[0].shape
    changed = np.zeros((nd, nw1 + 1), dtype=bool)
    for q in laws:
        changed[:, 1:-1] |= np.abs(np.diff(q, axis=1)) > KINK
    changed[:, 0] = changed[:, -1] = True
    changed[:, [j for j, w in enumerate(w_axis) if w == 0.0]] = True
    rows = changed[:-1] | changed[1:]
    return [tuple(w_axis[j] for j in np.flatnonzero(row)) for row in rows]  # tuples: copies share them


class ForceMap:
    """A rectilinear force map with fast scalar and vectorised interpolation.

    Parameters
    ----------
    bypass_diameter : array_like
        Strictly ascending grid of ``d`` [m], ``0 < d < pipe_diameter``.
    slip_velocity : array_like
        Strictly ascending grid of ``w`` [m/s]; must hold ``0`` if it spans
        both signs.
    driving_force : array_like
        ``F_drive`` [N], shape ``(len(d), len(w))``, with the sign of ``w``
        and zero at ``w = 0``.
    seal_pressure_force : array_like
        ``N1`` [N], same shape, ``> 0`` except zero at ``w = 0``.
    metadata : MapMetadata
        Reference conditions and provenance.
    density : float, optional
        Fluid density to scale to [kg/m3]; default the reference density.
    bore : float, optional
        Local pipe inner diameter to scale to [m]; default the map's ``pipe_diameter``.
    friction_coefficient : float, optional
        ``mu`` [1]; default the map's.
    seal_contact_force : float, optional
        ``N2`` [N]; default the map's.

    Raises
    ------
    MapFormatError
        If the grid or the values are malformed or non-physical.
    """

    def __init__(self, bypass_diameter, slip_velocity, driving_force, seal_pressure_force,
                 metadata: MapMetadata, *, density=None, friction_coefficient=None,
                 seal_contact_force=None, bore=None):
        d = np.asarray(bypass_diameter, dtype=float)
        w = np.asarray(slip_velocity, dtype=float)
        F = np.asarray(driving_force, dtype=float)
        N1 = np.asarray(seal_pressure_force, dtype=float)
        _validate(d, w, F, N1, metadata)
        d, w, F, N1 = (np.array(a) for a in (d, w, F, N1))  # own, read-only copies: maps share them
        for a in (d, w, F, N1):
            a.flags.writeable = False
        self.metadata = metadata
        self.d = d
        self.w = w
        self.driving_force_table = F
        self.seal_force_table = N1
        self._D = d.tolist()
        self._W = w.tolist()
        self._log_d = np.log(d).tolist()
        self._inv_step = (1.0 / np.diff(np.log(d))).tolist()
        self._sign = [1.0 if w0 + w1 > 0 else -1.0 for w0, w1 in itertools.pairwise(self._W)]
        laws = _segment_laws(w, F) + _segment_laws(w, N1)  # a_F, s_F, a_N, s_N per (d, w) cell
        self._laws = tuple(q.ravel() for q in laws)  # flat, row-major: cell (i, j) at i (nw - 1) + j
        self._law_lists = tuple(array("d", q) for q in self._laws)  # the same, indexed as floats by the scalar path
        self._kinks = _kink_rows(self._W, laws)
        self._nw1 = len(w) - 1
        self._area = circle_area(metadata.pipe_diameter)
        self._i = self._j = 0
        self._d_key = math.nan  # the diameter the cached blend (_at_diameter, _row) belongs to
        self._local_area = self._area
        self.configure(density=density, friction_coefficient=friction_coefficient,
                       seal_contact_force=seal_contact_force, bore=bore)

    # -- configuration -------------------------------------------------
    def configure(self, *, density=None, friction_coefficient=None, seal_contact_force=None, bore=None):
        """Set the fluid density [kg/m3], ``mu`` [1], ``N2`` [N] and the local bore [m] (see "Bore
        scaling"); ``None`` keeps the reference. Scalars only: cheap enough for every step.

        Raises
        ------
        ValueError
            Naming the quantity, if a value is not finite or out of range
            (density > 0, mu > 0, N2 >= 0, bore within :data:`BORE_RANGE` of the map's and above its
            largest bypass diameter).
        """
        m = self.metadata
        rho = m.reference_density if density is None else float(density)
        mu = m.friction_coefficient if friction_coefficient is None else float(friction_coefficient)
        n2 = m.seal_contact_force if seal_contact_force is None else float(seal_contact_force)
        bore = m.pipe_diameter if bore is None else float(bore)
        check_number("fluid_density", rho, "kg/m3", low=0.0, low_open=True)
        check_number("friction_coefficient", mu, "", low=0.0, low_open=True)
        check_number("seal_contact_force", n2, "N", low=0.0)
        self.check_bore(bore)
        self.density = rho
        self.friction_coefficient = mu
        self.seal_contact_force = n2
        self.bore = bore
        area = circle_area(bore)
        if area != self._local_area:
            self._local_area = area
            self._d_key = math.nan  # the cached face area belongs to the old bore
        ratio = rho / m.reference_density * (area / self._area) ** 2
        self._kF = ratio
        self._kN = ratio**m.seal_force_exponent
        return self

    def check_bore(self, bore: float, name: str = "pipe_inner_diameter", error: type[Exception] = ValueError) -> float:
        """``bore`` [m] if the map scales to it (see "Bore scaling"): within :data:`BORE_RANGE` of the map's bore and
        above its largest bypass diameter; the one statement of that rule (:meth:`configure`, the scenario loader).

        Raises
        ------
        error
            ``"<name> = <bore> m: ..."``, naming the bound it breaks.
        """
        ref = self.metadata.pipe_diameter
        bore = check_number(name, bore, "m", low=BORE_RANGE[0] * ref, high=BORE_RANGE[1] * ref, error=error)
        if bore <= self._D[-1]:
            raise error(f"{name} = {bore!r} m: must exceed the map's largest bypass diameter {self._D[-1]!r} m")
        return bore

    def copy(self, **conditions) -> ForceMap:
        """A new map on the same tables, configured with ``conditions`` (see :meth:`configure`)."""
        new = object.__new__(ForceMap)
        new.__dict__.update(self.__dict__)
        new._i = new._j = 0
        new._d_key = math.nan
        cur = {"density": self.density, "friction_coefficient": self.friction_coefficient,
               "seal_contact_force": self.seal_contact_force, "bore": self.bore}
        cur.update(conditions)
        return new.configure(**cur)

    @property
    def d_range(self) -> tuple[float, float]:
        """``(d_min, d_max)`` of the grid [m]."""
        return self._D[0], self._D[-1]

    @property
    def w_range(self) -> tuple[float, float]:
        """``(w_min, w_max)`` of the grid [m/s]."""
        return self._W[0], self._W[-1]

    def slip_kinks(self, d: float) -> tuple[float, ...]:
        """The ascending slips [m/s] at which the forces at bypass diameter ``d`` [m] have a kink in ``w``.

        ``w = 0``, the map's ends in ``w`` (clamped beyond) and the nodes where a cell's power
        law changes by more than :data:`KINK`; elsewhere the forces are one power law of ``w``.
        """
        if d != self._d_key:
            self._at_diameter(d)
        return self._kinks[self._i]

    # -- scalar hot path -----------------------------------------------
    def evaluate(self, d: float, w: float):
        """Forces at one point, clamped to the map edge.

        Parameters
        ----------
        d : float
            Bypass diameter [m].
        w : float
            Slip velocity ``U - v`` [m/s].

        Returns
        -------
        F_drive : float
            Driving force [N], sign of ``w``.
        friction : float
            Friction magnitude ``mu (N1 + N2)`` [N].
        dp : float
            Pressure difference across the PIG [Pa].
        clamped : bool
            True if ``d`` or ``w`` lay outside the map and were clamped.
        """
        F, f, dp, _, _, clamped = self.evaluate_slopes(d, w)
        return F, f, dp, clamped

    def evaluate_slopes(self, d: float, w: float):
        """Forces and their slopes in ``w`` at one point: the ODE's hot path.

        Pure Python on the kernel above. While ``d`` is unchanged (the
        integrator calls at one diameter) its cell, blend fraction and face
        area are cached, and so is the blended law of each ``w`` cell used.
        Clamps to the map edge like :meth:`evaluate`; the slopes are zero in
        a clamped direction ``w``.

        Returns
        -------
        F_drive, friction, dp : float
            As :meth:`evaluate`, [N], [N], [Pa].
        dF_dw, df_dw : float
            ``dF_drive/dw`` and ``df/dw`` [N s/m], from the local power law
            ``d ln|Q| / d ln|w|``.
        clamped : bool
            True if ``d`` or ``w`` was clamped.
        """
        if d != self._d_key:
            self._at_diameter(d)
        W = self._W
        w_clamped = w < W[0] or w > W[-1]
        if w_clamped:
            w = W[0] if w < W[0] else W[-1]
        clamped = w_clamped or self._d_clamped
        mu = self.friction_coefficient
        if w == 0.0:
            return 0.0, mu * self.seal_contact_force, 0.0, 0.0, 0.0, clamped
        j = self._j
        if not (W[j] <= w < W[j + 1]):  # half-open, as _cell: a node belongs to the cell above it
            j = self._j = _cell(W, w)
        law = self._row[j]
        if law is None:
            law = self._row[j] = self._blend_cell(j)
        a_f, s_f, a_n, s_n, sign = law
        lw = math.log(w if w > 0.0 else -w)
        F = sign * self._kF * self._face_ratio * _power(a_f, s_f, lw, math.exp)
        N1 = self._kN * _power(a_n, s_n, lw, math.exp)
        if w_clamped:
            dF = dN = 0.0
        else:
            dF = F * s_f / w
            dN = mu * N1 * s_n / w
        return F, mu * (N1 + self.seal_contact_force), F / self._face_area, dF, dN, clamped

    def face_area_at(self, d: float) -> float:
        """The face area [m2] at bypass diameter ``d`` [m] (clamped like :meth:`evaluate`): ``dp = F_drive / face``."""
        if d != self._d_key:
            self._at_diameter(d)
        return self._face_area

    def slip_law(self, d: float, w: float) -> tuple[float, float, float, float, float]:
        """The forces at bypass diameter ``d`` [m] as power laws of the slip, on the cell holding ``w`` [m/s].

        ``F_drive = cF |w|^nF`` (``cF`` with the sign of ``w``) and ``friction = cN |w|^nN + f2``;
        returns ``(cF [N], nF [1], cN [N], nN [1], f2 [N])`` (``|w|`` in m/s). The same law as
        :meth:`evaluate_slopes`, valid up to the next of :meth:`slip_kinks`; beyond the map's
        ``w`` range the forces are the edge's (exponents 0). ``d`` is clamped like there.
        """
        if d != self._d_key:
            self._at_diameter(d)
        W = self._W
        edge = W[0] if w < W[0] else (W[-1] if w > W[-1] else None)
        j = _cell(W, w if edge is None else edge)
        law = self._row[j]
        if law is None:
            law = self._row[j] = self._blend_cell(j)
        a_f, s_f, a_n, s_n, sign = law
        mu = self.friction_coefficient
        c_f, c_n = sign * self._kF * self._face_ratio * math.exp(a_f), mu * self._kN * math.exp(a_n)
        if edge is not None:  # clamped: constant
            e = abs(edge)
            return c_f * e**s_f, 0.0, c_n * e**s_n, 0.0, mu * self.seal_contact_force
        return c_f, s_f, c_n, s_n, mu * self.seal_contact_force

    def _at_diameter(self, d: float) -> None:
        """Cache, for diameter ``d`` [m] (clamped to the map), its cell, blend fraction and face area;
        empty the row of blended ``w``-cell laws."""
        D = self._D
        dc = min(max(d, D[0]), D[-1])
        i = self._i
        if not (D[i] <= dc <= D[i + 1]):
            i = self._i = _cell(D, dc)
        self._t = (math.log(dc) - self._log_d[i]) * self._inv_step[i]
        self._face_area = face_area(self._local_area, dc)
        self._face_ratio = self._face_area / face_area(self._area, dc)  # F on the local face (Bore scaling)
        self._d_clamped = d < D[0] or d > D[-1]
        self._d_key = d
        self._row = [None] * self._nw1

    def _blend_cell(self, j: int) -> tuple:
        """``(a_F, s_F, a_N, s_N, sign)`` of ``w`` cell ``j`` blended at the cached diameter."""
        k0 = self._i * self._nw1 + j
        k1 = k0 + self._nw1
        t = self._t
        a_f, s_f, a_n, s_n = self._law_lists
        return (_blend(a_f[k0], a_f[k1], t), _blend(s_f[k0], s_f[k1], t), _blend(a_n[k0], a_n[k1], t),
                _blend(s_n[k0], s_n[k1], t), self._sign[j])

    # -- vectorised analysis path ----------------------------------------
    def forces(self, d, w, out_of_range: str = "raise"):
        """Forces on arrays of points (broadcast), for analysis and plotting.

        Parameters
        ----------
        d, w : array_like
            Bypass diameter [m] and slip velocity [m/s], broadcastable.
        out_of_range : {"raise", "clamp"}
            ``"raise"`` raises :class:`MapRangeError` for a point outside the
            map; ``"clamp"`` clamps it to the edge and flags it.

        Returns
        -------
        F_drive, friction, dp : ndarray
            [N], [N], [Pa].
        clamped : ndarray of bool
            Where the point was clamped.
        """
        if out_of_range not in ("raise", "clamp"):
            raise ValueError(f"out_of_range = {out_of_range!r}: must be 'raise' or 'clamp'")
        d, w = np.broadcast_arrays(np.asarray(d, dtype=float), np.asarray(w, dtype=float))
        if np.isnan(d).any() or np.isnan(w).any():
            raise MapRangeError("bypass_diameter or slip_velocity is NaN")
        dc = np.clip(d, self._D[0], self._D[-1])
        wc = np.clip(w, self._W[0], self._W[-1])
        clamped = (dc != d) | (wc != w)
        if out_of_range == "raise" and clamped.any():
            k = np.flatnonzero(clamped.ravel())[0]
            raise MapRangeError(
                f"point (bypass_diameter={float(d.ravel()[k])!r} m, slip_velocity={float(w.ravel()[k])!r} m/s) "
                f"is outside the {self.metadata.medium!r} map: d in [{self._D[0]}, {self._D[-1]}] m, "
                f"w in [{self._W[0]}, {self._W[-1]}] m/s"
            )
        i = _cell(self._D, dc)
        j = _cell(self._W, wc)
        t = (np.log(dc) - np.take(self._log_d, i)) * np.take(self._inv_step, i)
        zero = wc == 0.0
        lw = np.log(np.where(zero, 1.0, np.abs(wc)))
        k0 = i * self._nw1 + j
        k1 = k0 + self._nw1
        a_f, s_f, a_n, s_n = (_blend(q[k0], q[k1], t) for q in self._laws)
        face = face_area(self._local_area, dc)
        F = np.where(zero, 0.0, np.take(self._sign, j) * self._kF * (face / face_area(self._area, dc))
                     * _power(a_f, s_f, lw, np.exp))
        N1 = np.where(zero, 0.0, self._kN * _power(a_n, s_n, lw, np.exp))
        friction = self.friction_coefficient * (N1 + self.seal_contact_force)
        return F, friction, F / face, clamped


def _validate(d, w, F, N1, m: MapMetadata) -> None:
    """Raise :class:`MapFormatError` unless the map is well formed and physical."""
    for name, unit in (("reference_density", "kg/m3"), ("pipe_diameter", "m"), ("seal_force_exponent", "1")):
        try:
            check_number(name, getattr(m, name), unit, low=0.0, low_open=True)
        except ValueError as exc:
            raise MapFormatError(str(exc)) from None
    for name, axis, unit in (("bypass_diameter", d, "m"), ("slip_velocity", w, "m/s")):
        if axis.ndim != 1 or axis.size < 2:
            raise MapFormatError(f"{name} [{unit}] axis needs at least 2 nodes, got {axis.size}")
        if not np.isfinite(axis).all():
            raise MapFormatError(f"{name} [{unit}] axis holds NaN or inf")
        steps = np.diff(axis)
        if (steps == 0).any():
            k = int(np.flatnonzero(steps == 0)[0])
            raise MapFormatError(f"{name} [{unit}] axis has a duplicate node {float(axis[k])!r}")
        if (steps < 0).any():
            k = int(np.flatnonzero(steps < 0)[0])
            raise MapFormatError(
                f"{name} [{unit}] axis is not sorted ascending: {float(axis[k + 1])!r} follows {float(axis[k])!r}"
            )
    if d[0] <= 0 or d[-1] >= m.pipe_diameter:
        raise MapFormatError(
            f"bypass_diameter [m] axis [{float(d[0])!r}, {float(d[-1])!r}] must lie in (0, pipe_diameter = "
            f"{m.pipe_diameter!r})"
        )
    if w[0] < 0 < w[-1] and not (w == 0).any():
        raise MapFormatError("slip_velocity [m/s] axis spans both signs but has no node at 0")
    for name, table in (("driving_force [N]", F), ("seal_pressure_force [N]", N1)):
        if table.shape != (d.size, w.size):
            raise MapFormatError(f"{name} table has shape {table.shape}, expected {(d.size, w.size)}")
        if not np.isfinite(table).all():
            i, j = np.argwhere(~np.isfinite(table))[0]
            raise MapFormatError(f"{name} is {float(table[i, j])!r} at d={float(d[i])!r} m, w={float(w[j])!r} m/s",
                                 (int(i), int(j)))
    sign = np.sign(w)[None, :]
    bad = np.sign(F) != sign
    if bad.any():
        i, j = np.argwhere(bad)[0]
        raise MapFormatError(
            f"driving_force [N] = {float(F[i, j])!r} at d={float(d[i])!r} m, w={float(w[j])!r} m/s has a non-physical "
            "sign: it must have the sign of slip_velocity (zero at w = 0)", (int(i), int(j)))
    bad = np.sign(N1) != np.abs(sign)
    if bad.any():
        i, j = np.argwhere(bad)[0]
        raise MapFormatError(
            f"seal_pressure_force [N] = {float(N1[i, j])!r} at d={float(d[i])!r} m, w={float(w[j])!r} m/s is "
            "non-physical: it must be > 0 (zero at w = 0)", (int(i), int(j)))
