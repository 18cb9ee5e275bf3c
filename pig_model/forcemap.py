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
"""

from __future__ import annotations

import math
from bisect import bisect_right
from dataclasses import dataclass

import numpy as np

from .checks import check_number
from .forces import FRICTION_COEFFICIENT, SEAL_CONTACT_FORCE

__all__ = ["ForceMap", "MapRangeError", "MapFormatError", "MapMetadata"]


class MapFormatError(ValueError):
    """A force map (file or arrays) is malformed or non-physical."""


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


def _segment_laws(w_axis: np.ndarray, table: np.ndarray) -> tuple[list[float], list[float]]:
    """Per cell, the power law ``ln|Q| = a + s ln|w|`` (flattened, row-major)."""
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
    return a.ravel().tolist(), s.ravel().tolist()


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
                 seal_contact_force=None):
        d = np.asarray(bypass_diameter, dtype=float)
        w = np.asarray(slip_velocity, dtype=float)
        F = np.asarray(driving_force, dtype=float)
        N1 = np.asarray(seal_pressure_force, dtype=float)
        _validate(d, w, F, N1, metadata)
        self.metadata = metadata
        self.d = d
        self.w = w
        self.driving_force_table = F
        self.seal_force_table = N1
        self._nw1 = len(w) - 1
        self._D = d.tolist()
        self._W = w.tolist()
        self._LD = np.log(d).tolist()
        self._INV = (1.0 / np.diff(np.log(d))).tolist()
        self._SG = [1.0 if (w[j] + w[j + 1]) > 0 else -1.0 for j in range(len(w) - 1)]
        self._aF, self._sF = _segment_laws(w, F)
        self._aN, self._sN = _segment_laws(w, N1)
        self._area = math.pi * metadata.pipe_diameter**2 / 4.0
        self._i = 0
        self._j = 0
        self.configure(density=density, friction_coefficient=friction_coefficient,
                       seal_contact_force=seal_contact_force)

    # -- configuration -------------------------------------------------
    def configure(self, *, density=None, friction_coefficient=None, seal_contact_force=None):
        """Set the fluid density [kg/m3], ``mu`` [1] and ``N2`` [N]; ``None`` keeps the reference.

        Raises
        ------
        ValueError
            Naming the quantity, if a value is not finite or out of range
            (density > 0, mu > 0, N2 >= 0).
        """
        m = self.metadata
        rho = m.reference_density if density is None else float(density)
        mu = m.friction_coefficient if friction_coefficient is None else float(friction_coefficient)
        n2 = m.seal_contact_force if seal_contact_force is None else float(seal_contact_force)
        check_number("fluid_density", rho, "kg/m3", low=0.0, low_open=True)
        check_number("friction_coefficient", mu, "", low=0.0, low_open=True)
        check_number("seal_contact_force", n2, "N", low=0.0)
        self.density = rho
        self.friction_coefficient = mu
        self.seal_contact_force = n2
        ratio = rho / m.reference_density
        self._kF = ratio
        self._kN = ratio**m.seal_force_exponent
        return self

    def copy(self, **conditions) -> ForceMap:
        """A new map on the same tables, configured with ``conditions`` (see :meth:`configure`)."""
        new = object.__new__(ForceMap)
        new.__dict__.update(self.__dict__)
        new._i = new._j = 0
        cur = {"density": self.density, "friction_coefficient": self.friction_coefficient,
               "seal_contact_force": self.seal_contact_force}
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

        Pure Python, no numpy; remembers the last cell, so successive calls
        at nearby points skip the search. Clamps to the map edge like
        :meth:`evaluate`; the slopes are zero in a clamped direction ``w``.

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
        D = self._D
        W = self._W
        clamped = False
        if d < D[0]:
            d = D[0]
            clamped = True
        elif d > D[-1]:
            d = D[-1]
            clamped = True
        wclamp = False
        if w < W[0]:
            w = W[0]
            wclamp = True
        elif w > W[-1]:
            w = W[-1]
            wclamp = True
        i = self._i
        if not (D[i] <= d <= D[i + 1]):
            i = bisect_right(D, d) - 1
            if i > len(D) - 2:
                i = len(D) - 2
            self._i = i
        mu = self.friction_coefficient
        if w == 0.0:
            return 0.0, mu * self.seal_contact_force, 0.0, 0.0, 0.0, clamped or wclamp
        j = self._j
        if not (W[j] <= w <= W[j + 1]):
            j = bisect_right(W, w) - 1
            if j > len(W) - 2:
                j = len(W) - 2
            self._j = j
        t = (math.log(d) - self._LD[i]) * self._INV[i]
        lw = math.log(w if w > 0.0 else -w)
        k0 = i * self._nw1 + j
        k1 = k0 + self._nw1
        aF = self._aF
        sF = self._sF
        f0 = aF[k0] + sF[k0] * lw
        F = self._SG[j] * self._kF * math.exp(f0 + t * (aF[k1] + sF[k1] * lw - f0))
        aN = self._aN
        sN = self._sN
        n0 = aN[k0] + sN[k0] * lw
        N1 = self._kN * math.exp(n0 + t * (aN[k1] + sN[k1] * lw - n0))
        if wclamp:
            dF = dN = 0.0
        else:
            dF = F * (sF[k0] + t * (sF[k1] - sF[k0])) / w
            dN = mu * N1 * (sN[k0] + t * (sN[k1] - sN[k0])) / w
        face = self._area - 0.785398163397448310 * d * d
        return F, mu * (N1 + self.seal_contact_force), F / face, dF, dN, clamped or wclamp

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
        i = np.clip(np.searchsorted(self.d, dc, side="right") - 1, 0, len(self._D) - 2)
        j = np.clip(np.searchsorted(self.w, wc, side="right") - 1, 0, self._nw1 - 1)
        t = (np.log(dc) - np.take(self._LD, i)) * np.take(self._INV, i)
        zero = wc == 0.0
        lw = np.log(np.where(zero, 1.0, np.abs(wc)))
        k0 = i * self._nw1 + j
        k1 = k0 + self._nw1

        def interp(a, s):
            a = np.asarray(a)
            s = np.asarray(s)
            q0 = a[k0] + s[k0] * lw
            return np.exp(q0 + t * (a[k1] + s[k1] * lw - q0))

        F = np.where(zero, 0.0, np.take(self._SG, j) * self._kF * interp(self._aF, self._sF))
        N1 = np.where(zero, 0.0, self._kN * interp(self._aN, self._sN))
        friction = self.friction_coefficient * (N1 + self.seal_contact_force)
        dp = F / (self._area - np.pi * dc**2 / 4.0)
        return F, friction, dp, clamped


def _validate(d, w, F, N1, m: MapMetadata) -> None:
    """Raise :class:`MapFormatError` unless the map is well formed and physical."""
    if not (math.isfinite(m.reference_density) and m.reference_density > 0):
        raise MapFormatError(f"reference_density = {m.reference_density!r} kg/m3: must be > 0")
    if not (math.isfinite(m.pipe_diameter) and m.pipe_diameter > 0):
        raise MapFormatError(f"pipe_diameter = {m.pipe_diameter!r} m: must be > 0")
    if not (math.isfinite(m.seal_force_exponent) and m.seal_force_exponent > 0):
        raise MapFormatError(f"seal_force_exponent = {m.seal_force_exponent!r}: must be > 0")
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
            raise MapFormatError(f"{name} is {float(table[i, j])!r} at d={float(d[i])!r} m, w={float(w[j])!r} m/s")
    sign = np.sign(w)[None, :]
    bad = np.sign(F) != sign
    if bad.any():
        i, j = np.argwhere(bad)[0]
        raise MapFormatError(
            f"driving_force [N] = {float(F[i, j])!r} at d={float(d[i])!r} m, w={float(w[j])!r} m/s has a non-physical "
            "sign: it must have the sign of slip_velocity (zero at w = 0)"
        )
    bad = np.sign(N1) != np.abs(sign)
    if bad.any():
        i, j = np.argwhere(bad)[0]
        raise MapFormatError(
            f"seal_pressure_force [N] = {float(N1[i, j])!r} at d={float(d[i])!r} m, w={float(w[j])!r} m/s is "
            "non-physical: it must be > 0 (zero at w = 0)"
        )
