"""Boundary schedules of the compressible line: one value against time, linear between points.

A schedule CSV has the columns ``time [s]`` and ``<name> [<unit>]`` (for
example ``inlet_pressure [Pa]`` or ``valve_opening [1]``); ``#`` lines are
comments. Before the first point the first value holds, after the last the
last.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .checks import check_number
from .tables import read_rows

__all__ = ["Schedule", "load_value_schedule", "check_schedule_points"]


def check_schedule_points(what: str, name: str, unit: str, time, value, low=None, high=None,
                          error: type[Exception] = ValueError) -> None:
    """Raise ``error`` for the first point of a schedule whose time or value is refused.

    The one check of a schedule's points (:class:`Schedule`, :class:`~pig_model.pipeline.FlowSchedule`):
    there must be at least one point, as many times as values; each time [s] and value must be a finite
    number, the value within ``[low, high]``, and each time must exceed the one before it.

    Parameters
    ----------
    what : str
        The schedule, leading every message (``"valve_opening schedule"``).
    name, unit : str
        The value's name and unit (``"valve_opening"``, ``"1"``).
    time, value : sequence of float
        The points' times [s] and values, of equal length.
    low, high : float, optional
        Allowed range of the values.
    error : type of Exception
        What to raise.

    Raises
    ------
    error
        Naming the point, the field, the value as written and what is allowed
        (``"... point 2: time = 0.0 s does not exceed the previous 0.0 s"``).
    """
    if len(time) != len(value):
        raise error(f"{what}: {len(time)} times against {len(value)} {name} values; each time needs one value")
    if len(time) < 1:
        raise error(f"{what}: needs at least one (time, {name}) point, got none")
    for k, (t, v) in enumerate(zip(time, value, strict=True)):
        where = f"{what} point {k + 1}"
        check_number(f"{where}: time", t, "s", error=error)
        check_number(f"{where}: {name}", v, unit, low, high, error=error)
        if k and t <= time[k - 1]:
            raise error(f"{where}: time = {t!r} s does not exceed the previous {time[k - 1]!r} s")


@dataclass(frozen=True)
class Schedule:
    """A value against time, linear between points and held beyond them.

    Parameters
    ----------
    name : str
        The quantity, as the user knows it (``"valve_opening"``).
    unit : str
        Its unit (``"1"``, ``"Pa"``).
    time : tuple of float
        Times [s], strictly ascending.
    value : tuple of float
        Values at those times, within ``[low, high]``.
    low, high : float, optional
        Allowed range of the values.
    """

    name: str
    unit: str
    time: tuple
    value: tuple
    low: float | None = None
    high: float | None = None

    def __post_init__(self) -> None:
        check_schedule_points(f"{self.name} schedule", self.name, self.unit, self.time, self.value,
                              self.low, self.high)
        object.__setattr__(self, "_t", np.asarray(self.time, dtype=float))
        object.__setattr__(self, "_v", np.asarray(self.value, dtype=float))

    @classmethod
    def constant(cls, name: str, unit: str, value: float, low=None, high=None) -> Schedule:
        """A schedule holding ``value`` at all times."""
        return cls(name, unit, (0.0,), (float(value),), low, high)

    def at(self, t: float) -> float:
        """The value at time ``t`` [s]."""
        return float(np.interp(t, self._t, self._v))


def read_schedule_columns(path: str | Path, name: str, unit: str, error: type[Exception] = ValueError,
                          what: str | None = None) -> tuple[tuple, tuple]:
    """The ``(times [s], values)`` of a schedule CSV with the header ``time [s],<name> [<unit>]``.

    The one reader of schedule files (flow, mass-flow, pressure, valve opening). Messages name the
    file, the data row and the column, never the row's content.

    Raises
    ------
    error
        For an unreadable file, a wrong header or a row that is not two numbers.
    """
    path = Path(path)
    what = what or f"{name} schedule"
    rows = read_rows(path, error, what)
    header = f"time [s],{name} [{unit}]"
    if not rows or ",".join(h.strip() for h in rows[0]) != header:
        raise error(f"{what} file {path}: header must be '{header}'")
    t, v = [], []
    for k, row in enumerate(rows[1:], start=1):
        for j, (column, out) in enumerate((("time [s]", t), (f"{name} [{unit}]", v))):
            try:
                out.append(float(row[j]))
            except (ValueError, IndexError):
                raise error(f"{what} file {path}, data row {k}: {column} is missing or not a number") from None
    return tuple(t), tuple(v)


def load_value_schedule(path: str | Path, name: str, unit: str, low=None, high=None) -> Schedule:
    """Read a schedule CSV with the header ``time [s],<name> [<unit>]``.

    Raises
    ------
    ValueError
        Naming the file, the row and the value.
    """
    t, v = read_schedule_columns(path, name, unit)
    try:
        return Schedule(name, unit, t, v, low, high)
    except ValueError as exc:
        raise ValueError(f"{name} schedule file {path}: {exc}") from exc
