"""The completion record of an output folder (``output_folder(record=...)``): set aside, put back, refused."""

import os

import pytest

from pig_transit import outputs
from pig_transit.outputs import LOCK, MARKER, OutputFolderError, atomic_file, output_folder


def _finished(folder, text="earlier"):
    """A folder as a completed run leaves it: its record, one output."""
    folder.mkdir()
    (folder / "summary.json").write_text(text)
    (folder / "trace.csv").write_text("time [s]\n")


def test_what_a_killed_run_left_is_cleared_and_the_run_completes_with_its_own_record(tmp_path):
    """Before: a run killed outright (kill -9) after setting the record aside left ``.summary.json.earlier-PID``,
    an earlier run's ``"complete": true``, there for good beside the next run's outputs."""
    out = tmp_path / "o"
    _finished(out)
    (out / ".summary.json.earlier").write_text("a killed run's")
    (out / ".trace.csv.part-4242").write_text("time [s],posi")
    with output_folder(out, record="summary.json") as (folder, written):
        assert not (folder / "summary.json").exists()  # set aside while the run writes
        with atomic_file(folder / "summary.json") as fh:
            fh.write("mine")
        written.append(folder / "summary.json")
    assert sorted(p.name for p in out.iterdir()) == [LOCK, "summary.json", "trace.csv"]
    assert (out / "summary.json").read_text() == "mine"


def test_a_record_that_is_a_folder_is_refused_before_the_run_and_the_folder_left_as_found(tmp_path):
    """Before: found only at the end of the run, as an IsADirectoryError traceback from the last rename."""
    out = tmp_path / "o"
    (out / "summary.json").mkdir(parents=True)
    with pytest.raises(OutputFolderError) as refused:
        with output_folder(out, record="summary.json"):
            pytest.fail("the block ran")
    assert str(refused.value) == (f"--out {out}: summary.json there is a folder, not a file; remove it or choose "
                                  f"another --out")
    assert sorted(p.name for p in out.iterdir()) == ["summary.json"]


def test_a_record_that_cannot_be_set_aside_is_refused_naming_it_and_leaves_no_marker(tmp_path, monkeypatch):
    """Before: a PermissionError traceback, with the marker and the lock file left behind."""
    out = tmp_path / "o"
    _finished(out)

    def denied(src, dst):
        raise PermissionError(1, "Operation not permitted")

    monkeypatch.setattr(outputs.os, "replace", denied)
    with pytest.raises(OutputFolderError) as refused:
        with output_folder(out, record="summary.json"):
            pytest.fail("the block ran")
    assert str(refused.value) == (f"--out {out}: cannot set aside the earlier run's summary.json (Operation not "
                                  f"permitted)")
    assert sorted(p.name for p in out.iterdir()) == ["summary.json", "trace.csv"]
    assert MARKER not in os.listdir(out)
