"""The one table reader: hostile files are refused before they are read, memory follows the map's size,
and messages never echo a file's lines (issue 9, files)."""

import os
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
from pig_model.tables import MAX_FILE_BYTES

READERS = {  # name: (reader, the error it raises)
    "map": (read_map, MapFormatError),
    "profile": (load_profile, ProfileError),
    "flow schedule": (load_schedule, ScheduleError),
    "value schedule": (lambda p: load_value_schedule(p, "inlet_pressure", "Pa"), ValueError),
}
SECRET = "hunter2-TOP-SECRET-token"


@pytest.mark.parametrize("kind", sorted(READERS))
def test_device_and_directory_are_refused(kind, tmp_path):
    reader, error = READERS[kind]
    for path in ("/dev/zero", str(tmp_path)):
        with pytest.raises(error, match=r"not a regular file|no such file"):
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


def test_a_bad_schedule_row_is_named_by_row_and_column_not_quoted(tmp_path):
    p = tmp_path / "flow.csv"
    p.write_text("time [s],flow_rate [m3/s]\n0,1.0\n10,hunter2-secret\n")
    with pytest.raises(ScheduleError) as info:
        load_schedule(p)
    assert str(info.value) == f"flow_schedule file {p}, data row 2: flow_rate [m3/s] is missing or not a number"
