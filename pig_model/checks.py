"""Validation of numeric parameters and inputs, with messages that name the field, value and range."""

from __future__ import annotations

import math

__all__ = ["check_number", "all_finite"]


def check_number(name: str, value, unit: str = "", low=None, high=None, low_open: bool = False) -> float:
    """Return ``value`` as a float, or raise ``ValueError`` unless it is finite and in range.

    Parameters
    ----------
    name : str
        The field, as the user knows it (``"pig_mass"``).
    value : object
        The value to check.
    unit : str
        Its unit, for the message (``"kg"``).
    low, high : float, optional
        Bounds; ``low`` is exclusive when ``low_open``.

    Raises
    ------
    ValueError
        ``"<name> = <value> <unit>: must be finite and > <low>"`` and the like.
    """
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} = {value!r}: not a number") from None
    bad = not math.isfinite(v)
    if not bad and low is not None:
        bad = v <= low if low_open else v < low
    if not bad and high is not None:
        bad = v > high
    if bad:
        rng = []
        if low is not None:
            rng.append(f"{'>' if low_open else '>='} {low}")
        if high is not None:
            rng.append(f"<= {high}")
        allowed = "".join(f" and {r}" for r in rng)
        raise ValueError(f"{name} = {v!r} {unit}: must be finite{allowed}".replace("  ", " "))
    return v


def all_finite(values) -> bool:
    """Whether every one of ``values`` is finite, by one sum: a sum of floats is finite only if every term is.

    ``False`` is not an error: the sum may overflow, or a value may not be a number; a caller then checks
    the values one by one, for the message that names the first bad one.
    """
    try:
        return math.isfinite(sum(values))
    except (TypeError, OverflowError):
        return False
