"""The one table reader: hostile files are refused before they are read, memory follows the map's size,
and messages never echo a file's lines (issue 9, files)."""

import math
import os
import re
import subprocess
import sys
import time
import tracemalloc

import numpy as np
import pytest

from pig_model.calibrate import build_map, fit_laws
from pig_model.forcemap import MapFormatError
from pig_model.mapio import read_map, write_map
from pig_model.media import WATER
from pig_model.pipeline import ScheduleError, load_schedule
from pig_model.profile import ProfileError, load_profile
from pig_model.schedule import load_value_schedule
from pig_model.tables import MAX_FILE_BYTES, read_columns

READERS = {  # name: (reader, the error it raises)
    "map": (read_map, MapFormatError),
    "profile": (load_profile, ProfileError),
    "flow schedule": (load_schedule, ScheduleError),
    "value schedule": (lambda p: load_value_schedule(p, "inlet_pressure", "Pa"), ValueError),
}
SECRET = "hunter2-TOP-SECRET-token"
PROFILE_COLUMNS = {"distance": "m", "elevation": "m"}


@pytest.mark.parametrize("kind", sorted(READERS))
def test_device_and_directory_are_refused(kind, tmp_path):
    reader, error = READERS[kind]
    for path in ("/dev/zero", str(tmp_path)):
        with pytest.raises(error, match=r"not a regular file|a directory, not a file"):
            reader(path)


@pytest.mark.parametrize("kind", sorted(READERS))
def test_fifo_is_refused_without_hanging(kind, tmp_path):
    fifo = tmp_path / "pipe.csv"
    os.mkfifo(fifo)
    code = (f"import sys; sys.path.insert(0, {os.path.dirname(__file__)!r}); import test_tables as t\n"
            f"reader, error = t.READERS[{kind!r}]\n"
            f"try:\n    reader({str(fifo)!r})\nexcept error as exc:\n    print(exc)\n")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert "not a regular file" in proc.stdout or "no such file" in proc.stdout


@pytest.mark.parametrize("kind", sorted(READERS))
def test_a_file_beyond_the_cap_is_refused_unread(kind, tmp_path):
    reader, error = READERS[kind]
    big = tmp_path / "sparse.csv"
    with open(big, "wb") as f:
        f.truncate(MAX_FILE_BYTES + 1)  # sparse: no disk used, and reading it would take seconds
    t0 = time.perf_counter()
    with pytest.raises(error, match=rf"{MAX_FILE_BYTES + 1} bytes; data files are capped at {MAX_FILE_BYTES}"):
        reader(big)
    assert time.perf_counter() - t0 < 1.0


@pytest.mark.parametrize("kind", sorted(READERS))
@pytest.mark.parametrize("first", [SECRET, f"root:x:0:0:{SECRET}:/root:/bin/bash", f"{SECRET},a,b,c"])
def test_messages_never_quote_a_line_of_the_file(kind, first, tmp_path):
    reader, error = READERS[kind]
    path = tmp_path / "secret.csv"
    path.write_text(first + "\n0,1\n")
    with pytest.raises(error) as info:
        reader(path)
    assert SECRET not in str(info.value)
    assert "secret.csv" in str(info.value)


def test_a_map_is_read_in_memory_proportional_to_its_size(tmp_path):
    """Peak memory of read_map within 4 times the file size (the whole-text reader took about 20 times)."""
    d = np.round(np.linspace(0.05, 0.65, 61), 10)
    w = np.round(np.linspace(-5.0, 5.0, 1001), 10)
    path = write_map(build_map(fit_laws(), WATER, d, w), tmp_path / "fine.csv")
    size = path.stat().st_size
    tracemalloc.start()
    try:
        read_map(path)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert size > 3e6
    assert peak < 4 * size, f"peak {peak / 1e6:.1f} MB for a {size / 1e6:.1f} MB map"


def test_a_bad_schedule_row_is_named_by_line_and_column_as_in_every_table(tmp_path):
    """Schedules are read by ``read_columns``, as every table. Before, by a reader of their own that named the
    "data row 2" (not the file's line) and took ``nan`` as a number."""
    p = tmp_path / "flow.csv"
    p.write_text("time [s],flow_rate [m3/s]\n0,1.0\n# ramp\n10,a-field\n")
    with pytest.raises(ScheduleError) as info:
        load_schedule(p)
    assert str(info.value) == f"flow_schedule file {p}, line 4: flow_rate [m3/s] = 'a-field' is not a number"
    p.write_text("time [s],flow_rate [m3/s]\n0,1.0\n10,nan\n")
    with pytest.raises(ScheduleError) as info:
        load_schedule(p)
    assert str(info.value) == f"flow_schedule file {p}, line 3: flow_rate = nan m3/s: must be finite"


def test_checks_after_the_reading_name_the_file_line(tmp_path):
    """A point, station or contact row refused after the file is read is named by its line in the file (comments
    and blank lines counted), as the reading's own errors are. Before: "row 2", "point 2", counted from the data."""
    from pig_model.contact import ContactFrictionError, load_contact_friction
    from pig_model.schedule import load_value_schedule

    p = tmp_path / "valve.csv"
    p.write_text("# closing\ntime [s],valve_opening [1]\n0,1\n\n0,0.5\n")
    with pytest.raises(ValueError) as info:
        load_value_schedule(p, "valve_opening", "1", 0.0, 1.0)
    assert str(info.value) == (f"valve_opening schedule file {p}, line 5: time = 0.0 s does not exceed the "
                               "previous 0.0 s")
    p.write_text("time [s],flow_rate [m3/s]\n0,1\n# steep\n1e-320,5\n")
    with pytest.raises(ScheduleError) as info:
        load_schedule(p)
    assert str(info.value) == (f"flow_schedule file {p}, line 4: the ramp from line 2 over 1e-320 s is too steep "
                               "(its dQ/dt overflows)")
    p = tmp_path / "contact.csv"
    p.write_text("bore [m],kinetic_friction [N],static_friction [N]\n# spool\n0.95,1.2e5,1.0e5\n")
    with pytest.raises(ContactFrictionError) as info:
        load_contact_friction(p)
    assert str(info.value) == (f"contact friction {str(p)!r}, line 3: static_friction = 100000.0 N: must be finite "
                               "and >= 120000.0")


# -- read_columns: clean rows all at once, any other batch field by field (issue 11, profile reading) ---
TRICKY = ["1e-320", " 2.5 ", "-0.0", "0.1", "4.9e-324", "2.2250738585072014e-308", "1.7976931348623157e308",
          "+.5", "5.", "1_000.25", "\t-3e2", "123456789012345678901234567890", "0.30000000000000004", "-1E-7"]


def _write_profile(path, rows, quote=False):
    q = '"' if quote else ""
    path.write_text("distance [m],elevation [m]\n" + "".join(f"{q}{x}{q},{q}{z}{q}\n" for x, z in rows))
    return path


def test_clean_and_field_by_field_rows_give_the_same_floats(tmp_path):
    """Unquoted (all at once) and quoted (field by field) tables of tricky numbers: the same floats, sign of
    zero and subnormals included, and each is the float ``float`` gives for the field."""
    rows = [(str(k), z) for k, z in enumerate(TRICKY * 100)]  # beyond one batch
    fast = read_columns(_write_profile(tmp_path / "plain.csv", rows), PROFILE_COLUMNS, (), ProfileError, "t")
    slow = read_columns(_write_profile(tmp_path / "quoted.csv", rows, quote=True), PROFILE_COLUMNS, (),
                        ProfileError, "t")
    want = [float(z) for _, z in rows]
    for got in (fast, slow):
        assert list(got) == ["distance", "elevation"]
        assert [v.hex() for v in got["elevation"]] == [v.hex() for v in want]
        assert got["distance"] == [float(x) for x, _ in rows]
    assert math.copysign(1.0, fast["elevation"][2]) == -1.0 and fast["elevation"][0] == 1e-320 > 0


def test_only_rows_that_are_not_clean_are_read_field_by_field(tmp_path, monkeypatch):
    """A clean table never calls read_number; one quoted row has only its batch read field by field."""
    import pig_model.tables as tables

    calls = []
    real = tables.read_number
    monkeypatch.setattr(tables, "read_number", lambda field, *a, **k: calls.append(field) or real(field, *a, **k))
    rows = [(str(k), str(0.5 * k)) for k in range(5000)]
    assert read_columns(_write_profile(tmp_path / "clean.csv", rows), PROFILE_COLUMNS, (), ProfileError, "t")
    assert calls == []
    path = _write_profile(tmp_path / "one_quoted.csv", rows)
    path.write_text(path.read_text().replace("\n4000,", '\n"4000",'))
    got = read_columns(path, PROFILE_COLUMNS, (), ProfileError, "t")
    assert got["distance"] == [float(k) for k in range(5000)]
    assert '"4000"' not in calls and "4000" in calls and 0 < len(calls) <= 2 * tables._BATCH


@pytest.mark.parametrize("later", [False, True])
@pytest.mark.parametrize(("row", "message"), [
    ("10,abc", "elevation [m] = 'abc' is not a number"),
    ("10, ", "elevation [m] = '' is not a number"),
    ("10,inf", "elevation = inf m: must be finite"),
    ("10,1e999", "elevation = 1e999 m: must be finite"),  # as written (before: inf)
    ("nan,1", "distance = nan m: must be finite"),
    ("10", "1 fields, no elevation [m]"),
    ('10,"x"', "elevation [m] = 'x' is not a number"),
])
def test_a_bad_value_deep_in_a_table_gives_the_row_by_row_message(tmp_path, row, message, later):
    """The first bad row, in the second batch after clean rows, named by its line, with the old message;
    a ``later`` bad row in the same batch does not mask it."""
    lines = [f"{k},{k % 7}" for k in range(1500)]
    lines[1300] = row
    if later:
        lines[1400] = "x,y"
    path = tmp_path / "deep.csv"
    path.write_text("# a comment\ndistance [m],elevation [m]\n\n" + "\n".join(lines) + "\n")
    with pytest.raises(ProfileError) as info:
        read_columns(path, PROFILE_COLUMNS, (), ProfileError, "profile file")
    assert str(info.value) == f"profile file {path}, line {1300 + 4}: {message}"


def test_comments_and_blank_lines_among_the_rows_are_skipped_and_extra_fields_refused(tmp_path):
    """Comments and blank lines between rows, in batch after batch, are skipped; a row wider than the header
    is refused by its line (before, its extra fields were dropped unseen: ``tests/test_table_shape.py``)."""
    path = tmp_path / "extra.csv"
    path.write_text("distance [m],elevation [m]\n" + "".join(f"{k},{-k}\n# {k}\n \t\n" for k in range(1500)))
    got = read_columns(path, PROFILE_COLUMNS, (), ProfileError, "t")
    assert got == {"distance": [float(k) for k in range(1500)], "elevation": [-float(k) for k in range(1500)]}
    path.write_text(path.read_text().replace("\n1400,-1400\n", "\n1400,-1400,1400x,\n"))
    with pytest.raises(ProfileError) as info:
        read_columns(path, PROFILE_COLUMNS, (), ProfileError, "t")
    assert str(info.value) == f"t {path}, line {2 + 3 * 1400}: 4 fields, header has 2"


def test_a_short_row_is_not_made_up_by_a_long_one(tmp_path):
    """A row of one field and a row of three in one batch hold as many fields as two good rows: the short
    one is still refused."""
    path = tmp_path / "ragged.csv"
    path.write_text("distance [m],elevation [m]\n0,0\n10\n20,1,2\n30,3\n")
    with pytest.raises(ProfileError) as info:
        read_columns(path, PROFILE_COLUMNS, (), ProfileError, "t")
    assert str(info.value) == f"t {path}, line 3: 1 fields, no elevation [m]"


def test_a_bad_value_before_an_undecodable_line_is_reported_first(tmp_path):
    """Rows before a line that is not UTF-8 are checked before the decoding error is raised, as row by row
    (the bad byte is beyond the first 8 KiB the decoder reads at once, within the first batch)."""
    rows = [f"{k}.000000000000,{k % 7}.00000000000" for k in range(600)]
    rows[2] = "2,abc"
    path = tmp_path / "mixed.csv"
    path.write_bytes(("distance [m],elevation [m]\n" + "\n".join(rows[:500]) + "\n").encode() + b"5\xff,0\n")
    with pytest.raises(ProfileError) as info:
        read_columns(path, PROFILE_COLUMNS, (), ProfileError, "profile file")
    assert str(info.value) == f"profile file {path}, line 4: elevation [m] = 'abc' is not a number"
    path.write_bytes(path.read_bytes().replace(b"2,abc", b"2,0"))
    with pytest.raises(ProfileError, match=r"cannot be read as UTF-8 text \(after line (\d+)\)") as info:
        read_columns(path, PROFILE_COLUMNS, (), ProfileError, "profile file")
    assert int(re.search(r"after line (\d+)", str(info.value)).group(1)) > 4  # met before line 4 was checked


def test_a_column_named_twice_is_refused_before_its_rows_are_read(tmp_path):
    """Before, the last of the two was read (``tests/test_table_shape.py``)."""
    path = tmp_path / "twice.csv"
    rows = "".join(f"{k},{2 * k},{3 * k}\n" for k in range(2000))
    path.write_text("distance [m],elevation [m],distance [m]\n" + rows)
    with pytest.raises(ProfileError) as info:
        read_columns(path, PROFILE_COLUMNS, (), ProfileError, "t")
    assert str(info.value) == f"t {path}, line 1: column 'distance [m]' named twice (fields 1 and 3); each column once"


@pytest.mark.parametrize("kind", ["directory", "device", "missing"])
def test_a_path_that_is_no_file_is_named_for_what_it_is(tmp_path, kind):
    """A map, profile, scenario or sweep path that is a directory, a device or nothing says which."""
    from pig_model import MapFormatError, load_map
    from pig_model.profile import ProfileError, load_profile
    from pig_transit.config import ScenarioError, load_scenario
    from pig_transit.sweep import SweepError, load_sweep

    path = {"directory": str(tmp_path), "device": "/dev/null", "missing": str(tmp_path / "nope.csv")}[kind]
    why = {"directory": "a directory, not a file", "device": "not a regular file (a device or pipe)",
           "missing": "no such file"}[kind]
    for load, error, start in ((load_map, MapFormatError, f"force_map {path!r}: not a bundled map ("),
                               (load_profile, ProfileError, f"profile {path!r}: not a bundled profile ("),
                               (load_scenario, ScenarioError, f"scenario {path!r}: not a bundled scenario (")):
        with pytest.raises(error) as err:
            load(path)
        assert str(err.value).startswith(start) and str(err.value).endswith(f") and {why}"), str(err.value)
    with pytest.raises(SweepError) as err:
        load_sweep(path)
    assert str(err.value) == f"sweep file {path}: {why}"
