"""A refused table value is shown as written in the file, as a command-line one is (``1e999``, not the ``inf``
it parses to): every table value is read by ``pig_model.tables.read_number``, which refuses a value that is not
finite with the field's text. Before, ``10,1e999`` in a profile gave ``elevation = inf m``."""

import pytest

from pig_model.contact import ContactFrictionError, load_contact_friction
from pig_model.forcemap import MapFormatError
from pig_model.mapio import read_map
from pig_model.pipeline import ScheduleError, load_schedule
from pig_model.profile import ProfileError, load_profile
from pig_model.schedule import load_value_schedule

MAP_META = "# medium: test\n# reference_density [kg/m3]: 1000\n# pipe_diameter [m]: 1.0\n"
MAP_ROWS = "bypass_diameter [m],slip_velocity [m/s],driving_force [N],seal_pressure_force [N]\n" \
           "0.1,-1.0,-1e8,1e5\n0.1,1.0,1e8,1e5\n0.2,-1.0,-6.25e6,2.5e4\n0.2,1.0,6.25e6,2.5e4\n"


def _refusal(path, text, load, error) -> str:
    path.write_text(text, encoding="utf-8")
    with pytest.raises(error) as info:
        load(path)
    return str(info.value)


@pytest.mark.parametrize(("field", "shown"), [
    ("1e999", "1e999"),  # parses to inf
    ("-1E400", "-1E400"),
    ("Infinity", "Infinity"),
    ("NaN", "NaN"),
    (" 1e999 ", "1e999"),  # the field's padding is not part of the value
    ('"1e999"', "1e999"),  # nor a CSV field's quotes
    ("9" * 400, "9" * 60 + "..."),  # a long field, cut as pig_model.checks.SHOWN cuts it
])
def test_profile_value_that_is_not_finite_is_shown_as_written(tmp_path, field, shown):
    p = tmp_path / "profile.csv"
    got = _refusal(p, f"distance [m],elevation [m]\n0,0\n# climb\n10,{field}\n", load_profile, ProfileError)
    assert got == f"profile file {p}, line 4: elevation = {shown} m: must be finite"


def test_a_value_deep_in_a_large_profile_is_shown_as_written(tmp_path):
    """Past the first batch of clean rows (read all at once), the row-by-row reading gives the same text."""
    rows = [f"{k},{k % 7}" for k in range(3000)]
    rows[2500] = "2500,3,1e999"
    p = tmp_path / "deep.csv"
    got = _refusal(p, "distance [m],elevation [m],inner_diameter [m]\n" + "\n".join(
        r if r.count(",") == 2 else r + ",0.9" for r in rows) + "\n", load_profile, ProfileError)
    assert got == f"profile file {p}, line 2502: inner_diameter = 1e999 m: must be finite"


def test_value_schedule_shows_the_refused_value_as_written(tmp_path):
    p = tmp_path / "valve.csv"
    got = _refusal(p, "time [s],valve_opening [1]\n0,1\n1e400,0.5\n",
                   lambda q: load_value_schedule(q, "valve_opening", "1", 0.0, 1.0), ValueError)
    assert got == f"valve_opening schedule file {p}, line 3: time = 1e400 s: must be finite"
    got = _refusal(p, "time [s],valve_opening [1]\n0,1\n10,-inf\n",
                   lambda q: load_value_schedule(q, "valve_opening", "1", 0.0, 1.0), ValueError)
    assert got == f"valve_opening schedule file {p}, line 3: valve_opening = -inf 1: must be finite"


def test_flow_schedule_shows_the_refused_value_as_written(tmp_path):
    p = tmp_path / "flow.csv"
    got = _refusal(p, "time [s],flow_rate [m3/s]\n0,1.0\n10,2e308\n", load_schedule, ScheduleError)
    assert got == f"flow_schedule file {p}, line 3: flow_rate = 2e308 m3/s: must be finite"


def test_contact_table_shows_the_refused_value_as_written(tmp_path):
    p = tmp_path / "contact.csv"
    got = _refusal(p, "bore [m],kinetic_friction [N],static_friction [N]\n0.95,1.0e5,1.2e5\n0.99,1e999,1e999\n",
                   load_contact_friction, ContactFrictionError)
    assert got == f"contact friction file {p}, line 3: kinetic_friction = 1e999 N: must be finite"


def test_map_row_and_metadata_show_the_refused_value_as_written(tmp_path):
    p = tmp_path / "map.csv"
    got = _refusal(p, MAP_META + MAP_ROWS.replace("1e8,1e5\n0.2", "1e8,1e999\n0.2"), read_map, MapFormatError)
    assert got == f"map file {p}, line 6: seal_pressure_force = 1e999 N: must be finite"
    got = _refusal(p, MAP_META.replace("1000", "1e999") + MAP_ROWS, read_map, MapFormatError)
    assert got == f"map file {p}, line 2: metadata reference_density = 1e999 kg/m3: must be finite"
