"""pig_model.checks.check_number: the one check of a number, its forms and its exact messages."""

import math
import re

import numpy as np
import pytest

from pig_model.checks import SHOWN, check_number, parse_number


class FieldError(ValueError):
    """A front end's own error (as ScenarioError or SweepError)."""


@pytest.mark.parametrize(("args", "kwargs", "message"), [
    (("pig_mass", 0.0, "kg"), {"low": 0.0, "low_open": True}, "pig_mass = 0.0 kg: must be finite and > 0.0"),
    (("pig_mass", math.nan, "kg"), {"low": 0.0, "low_open": True}, "pig_mass = nan kg: must be finite and > 0.0"),
    (("x", math.inf, "m"), {}, "x = inf m: must be finite"),
    (("x", -math.inf), {}, "x = -inf: must be finite"),  # no unit: no space before the colon
    (("d", 0.9868, "m"), {"low": 0, "low_open": True, "high": 0.9868, "high_open": True},
     "d = 0.9868 m: must be finite and > 0 and < 0.9868"),
    (("d", 2, "m"), {"high": 1.0}, "d = 2 m: must be finite and <= 1.0"),  # as written: 2, not 2.0
    (("d", np.float64(-1.5), "m"), {"low": 0.0}, "d = -1.5 m: must be finite and >= 0.0"),  # not np.float64(..)
    (("mass", True, "kg"), {}, "mass = True: must be a number [kg]"),
    (("mass", "1500", "kg"), {}, "mass = '1500': must be a number [kg]"),
    (("mass", None), {}, "mass = None: must be a number"),
    (("cells", 20.5), {"integer": True, "low": 4, "high": 100}, "cells = 20.5: must be an integer >= 4 and <= 100"),
    (("cells", 2), {"integer": True, "low": 4}, "cells = 2: must be an integer >= 4"),
    (("cells", math.nan), {"integer": True, "low": 4}, "cells = nan: must be an integer >= 4"),
    (("cells", math.inf), {"integer": True}, "cells = inf: must be an integer"),
    (("cells", False), {"integer": True, "low": 0}, "cells = False: must be an integer >= 0"),
    (("cells", "8"), {"integer": True, "low": 4}, "cells = '8': must be an integer >= 4"),
    # a float beyond EXACT_INTEGERS holds no exact integer: refused as written, not as its 301-digit int
    (("num", 1e300), {"integer": True, "low": 1}, "num = 1e+300: must be an integer >= 1"),
    (("num", -2.0 ** 60), {"integer": True}, "num = -1.152921504606847e+18: must be an integer"),
])
def test_refusals_name_the_field_the_value_as_written_and_what_is_allowed(args, kwargs, message):
    with pytest.raises(ValueError) as info:
        check_number(*args, **kwargs)
    assert str(info.value) == message


def test_a_long_value_is_cut_in_the_message():
    """An int beyond the floats is not finite; a list in place of a number is shown cut to SHOWN characters."""
    with pytest.raises(ValueError) as info:
        check_number("x", 10**400, "m")
    assert str(info.value) == "x = 1" + "0" * (SHOWN - 1) + "... m: must be finite"
    with pytest.raises(ValueError) as info:
        check_number("mass", list(range(100)), "kg")
    assert str(info.value) == f"mass = {list(range(100))!r}"[:7 + SHOWN] + "...: must be a number [kg]"


def test_a_value_read_from_text_is_shown_as_written():
    """``written``: the text the value was parsed from, in place of its repr (``1e400``, not ``inf``), cut as a
    repr is; the value returned is the value, not the text."""
    with pytest.raises(ValueError) as info:
        check_number("--step", math.inf, "s", low=0.0, low_open=True, written="1e400")
    assert str(info.value) == "--step = 1e400 s: must be finite and > 0.0"
    with pytest.raises(ValueError) as info:
        check_number("cells", 2, integer=True, low=4, written="02")
    assert str(info.value) == "cells = 02: must be an integer >= 4"
    with pytest.raises(ValueError) as info:
        check_number("x", math.inf, "m", written="9" * 400)
    assert str(info.value) == "x = " + "9" * SHOWN + "... m: must be finite"
    assert check_number("x", 1000.0, written="1e3") == 1000.0


def test_values_come_back_as_floats_or_whole_numbers_as_ints():
    assert check_number("x", 2) == 2.0 and type(check_number("x", 2)) is float
    assert type(check_number("x", np.float32(0.5))) is float
    for whole in (20, 20.0, np.int64(20), np.float64(20.0)):
        value = check_number("cells", whole, integer=True, low=4)
        assert value == 20 and type(value) is int
    assert check_number("d", 1.0, high=1.0) == 1.0 and check_number("d", 0.0, low=0.0) == 0.0  # closed bounds


def test_the_error_type_is_the_callers():
    with pytest.raises(FieldError, match=r"^file.toml: run.step = 0 s: must be finite and > 0$"):
        check_number("file.toml: run.step", 0, "s", low=0, low_open=True, error=FieldError)
    with pytest.raises(FieldError, match=r"^--workers = 'two': must be an integer >= 1$"):
        check_number("--workers", "two", integer=True, low=1, error=FieldError)


def test_whole_floats_up_to_the_exact_integers_are_counts_and_numpy_floats_numbers():
    from pig_model.checks import EXACT_INTEGERS

    assert check_number("n", EXACT_INTEGERS, integer=True) == 2 ** 53
    assert check_number("n", np.float64(20.0), integer=True) == 20
    v = check_number("x", np.float64(1.5), "m", low=0.0)
    assert v == 1.5 and type(v) is float


@pytest.mark.parametrize(("text", "integer", "parsed"), [
    ("1e400", False, (math.inf, "1e400")),
    ("-1E3", False, (-1000.0, "-1E3")),
    ("8", True, (8, "8")),
    ("8.0", True, ("8.0", "")),  # not a whole number as written: refused as text
    ("fast", False, ("fast", "")),
    (None, False, (None, "")),  # a missing attribute
])
def test_read_number_keeps_the_text_a_number_was_read_from(text, integer, parsed):
    """``parse_number``: the parsed value and its text (``check_number``'s ``written``), or text that is no number
    with no ``written``, so ``check_number`` shows it as its repr."""
    value, written = parse_number(text, integer)
    assert (type(value), written) == (type(parsed[0]), parsed[1])
    assert value == parsed[0]


def test_read_number_then_check_number_name_the_value_as_the_user_wrote_it():
    """The pair parse_number -> check_number, as the command line and the SSD reader use it."""
    for text, message in (("1e400", "step = 1e400 s: must be finite and > 0.0"),
                          ("fast", "step = 'fast': must be a number [s]"),
                          ("-0.5", "step = -0.5 s: must be finite and > 0.0")):
        value, written = parse_number(text)
        with pytest.raises(ValueError, match=f"^{re.escape(message)}$"):
            check_number("step", value, "s", low=0.0, low_open=True, written=written)
