"""Validation of numeric parameters and inputs, with messages that name the field, value and range.

:func:`check_number` is the one check of a number (a finite float, or with ``integer=True`` a whole
number), for the models' parameters and for the scenario, sweep and command-line front ends alike: each
names its field (with its file, if it has one) and the exception it raises.
"""

from __future__ import annotations

import math
import numbers

__all__ = ["check_number", "parse_number", "all_finite"]

SHOWN = 60
"""Most characters of a refused value's ``repr`` in a message (a list in place of a number may be long)."""
EXACT_INTEGERS = 2.0 ** 53
"""Largest float magnitude [1] taken as a whole number: beyond it a float holds no exact integer (``1e300`` is
not the 301-digit int it would convert to; every bound a count meets lies far below it)."""


def _shown(value, written: str = "") -> str:
    """``value`` as written: ``written`` if given (the text a number was read from), else ``5`` stays ``5`` (not
    ``5.0``) and a NumPy scalar is shown as the Python number it holds."""
    if written:
        text = written
    elif isinstance(value, bool) or type(value) in (int, float):
        text = repr(value)
    elif isinstance(value, numbers.Integral):
        text = repr(int(value))
    elif isinstance(value, numbers.Real):
        text = repr(float(value))
    else:
        text = repr(value)
    return text if len(text) <= SHOWN else text[:SHOWN] + "..."


def _bounds(low, high, low_open: bool, high_open: bool, high_text: str = "") -> list[str]:
    """The bounds as the message states them: ``["> 0.0", "<= 1.0"]`` (``high_text`` in place of the high one's
    value: ``"<= the stop time 600.0 s"``)."""
    out = [f"{'>' if low_open else '>='} {low}"] if low is not None else []
    return out + ([f"{'<' if high_open else '<='} {high_text or high}"] if high is not None else [])


def _as_number(value, integer: bool):
    """``value`` as an int (``integer``) or a float, or ``None`` if it is not one (a bool is not a number)."""
    if type(value) is not int and (isinstance(value, bool) or not isinstance(value, numbers.Real)):
        return None  # (an int skips the abstract classes' slower checks)
    if not integer:
        try:
            return float(value)
        except OverflowError:  # an int beyond the floats: not finite
            return math.inf
    if isinstance(value, numbers.Integral):
        return int(value)
    v = float(value)
    return int(v) if v.is_integer() and abs(v) <= EXACT_INTEGERS else None


def parse_number(text, integer: bool = False) -> tuple:
    """``(value, written)`` for :func:`check_number`: ``text`` parsed as a float (an int if ``integer``) and
    ``text`` itself, its ``written``; text that is no number (or ``None``, a missing value) as ``(text, "")``,
    refused by :func:`check_number` as its ``repr`` (``'fast'``, ``None``)."""
    try:
        return (int(text) if integer else float(text)), text
    except (TypeError, ValueError):
        return text, ""


def check_number(name: str, value, unit: str = "", low=None, high=None, low_open: bool = False,
                 high_open: bool = False, *, integer: bool = False, error: type[Exception] = ValueError,
                 high_text: str = "", written: str = ""):
    """Return ``value`` as a float (an int if ``integer``), or raise ``error`` unless it is one in range.

    A number is an int or float (a NumPy scalar too, not an array), not a bool or a string, and finite; a whole
    number is an int or a float with no fraction (``20.0``, as a sweep writes it) up to :data:`EXACT_INTEGERS`.

    Parameters
    ----------
    name : str
        The field, as the user knows it (``"pig_mass"``), with anything that leads the message
        (``"<file>: pig.mass"``).
    value : object
        The value to check.
    unit : str
        Its unit, for the message (``"kg"``); ``""``: none.
    low, high : float, optional
        Bounds; ``low`` is exclusive when ``low_open``, ``high`` when ``high_open``; ``high_text`` states ``high``
        in the message where it is a value with a name of its own (``"the stop time 600.0 s (--stop-time)"``).
    integer : bool
        Whether ``value`` must be a whole number.
    error : type of Exception
        What to raise (``ValueError``; a front end's own error, such as ``ScenarioError``).
    written : str
        The text ``value`` was read from, shown in its place (``"1e400"``, not ``inf``); ``""``: ``value``'s own
        ``repr``. For a value read from text (a command-line argument, an XML attribute).

    Raises
    ------
    error
        ``"<name> = <value> <unit>: must be finite and > <low>"``, ``"<name> = <value>: must be a number
        [<unit>]"`` or ``"<name> = <value>: must be an integer >= <low>"``, the value as written.
    """
    if isinstance(value, float) and not integer:  # the models' every step (a NumPy float is a float)
        v = float(value)
    else:
        v = _as_number(value, integer)
    if v is not None and (integer or math.isfinite(v)) \
            and (low is None or (v > low if low_open else v >= low)) \
            and (high is None or (v < high if high_open else v <= high)):
        return v
    rule = " and ".join(_bounds(low, high, low_open, high_open, high_text))
    if v is None and not integer:
        raise error(f"{name} = {_shown(value, written)}: must be a number" + (f" [{unit}]" if unit else ""))
    shown = f"{name} = {_shown(value, written)}" + (f" {unit}" if unit else "")
    if integer:
        raise error(f"{shown}: must be an integer" + (f" {rule}" if rule else ""))
    raise error(f"{shown}: must be finite" + (f" and {rule}" if rule else ""))


def all_finite(values) -> bool:
    """Whether every one of ``values`` is finite, by one sum: a sum of floats is finite only if every term is.

    ``False`` is not an error: the sum may overflow, or a value may not be a number; a caller then checks
    the values one by one, for the message that names the first bad one.
    """
    try:
        return math.isfinite(sum(values))
    except (TypeError, OverflowError):
        return False
