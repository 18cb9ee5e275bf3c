"""A newcomer's review of the command line: archives told by their zip signature, ``export-ssp --out`` names,
contradictory options, messages naming the options typed, ``map orifice --medium`` names the map file can
hold, outputs that cannot be written, ``steady``'s folder checked before its table, unknown options."""

import errno
import json
import os
import threading
import zipfile
from pathlib import Path

import pytest

from pig_model.mapio import bundled_map_path, read_map
from pig_transit.cli import main
from pig_transit.outputs import OutputFileError, atomic_file
from pig_transit.ssp import is_archive

ORIFICE = ["map", "orifice", "--holes", "8", "--hole-diameter", "0.05", "--loss-coefficient", "1.5",
           "--pipe-diameter", "0.6", "--density", "40"]
SWEEP_FILE = Path(__file__).parents[1] / "scenarios" / "sweeps" / "bypass_window.toml"
ROOT = hasattr(os, "geteuid") and os.geteuid() == 0
"""Only root may write in /proc's folder by its permissions, so only root reaches the OS's own refusal there."""
MEDIUM_RULE = "must be a name of printable characters without a space at either end, as '# medium: NAME' holds it"


def _argparse_refusal(argv, capsys) -> list[str]:
    """The stderr lines of a command argparse refuses (exit status 2); the usage first, the error last."""
    with pytest.raises(SystemExit) as exit_:
        main(argv)
    assert exit_.value.code == 2
    return capsys.readouterr().err.splitlines()


# -- 1. archives -------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def archive(fmu_dir, tmp_path_factory):
    """speed_control exported to 60 s, through the command line, under an upper-case name."""
    from pig_transit_fmu.build import source_digest

    cache = tmp_path_factory.mktemp("newcomer-cache")
    (cache / f"fmus-{source_digest()}").symlink_to(fmu_dir, target_is_directory=True)
    path = tmp_path_factory.mktemp("newcomer-ssp") / "SC.SSP"
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("PIG_TRANSIT_CACHE", str(cache))
        assert main(["export-ssp", "speed_control", "--out", str(path), "--stop-time", "60"]) == 0
    return path


def _summary(archive_path: Path, out: Path) -> dict:
    assert main(["run", str(archive_path), "--out", str(out), "--quiet", "--no-plots", "--no-step-check"]) == 0
    return json.loads((out / "summary.json").read_text())


def test_an_archive_renamed_zip_or_upper_case_runs_as_the_archive(archive, tmp_path, capsys):
    """Before: ``x.zip`` and ``SC.SSP`` were read as TOML: ``larger than 262144 bytes, the limit for a scenario
    file``. Now either is the archive, run as such, its scenario named after the file."""
    renamed = tmp_path / "x.zip"
    renamed.write_bytes(archive.read_bytes())
    upper, zipped = _summary(archive, tmp_path / "upper"), _summary(renamed, tmp_path / "zipped")
    assert (upper["scenario"], zipped["scenario"]) == ("SC", "x")
    skip = {"scenario", "wall_time [s]"}
    assert {k: v for k, v in upper.items() if k not in skip} == {k: v for k, v in zipped.items() if k not in skip}
    assert upper["elapsed_time [s]"] == 60.0  # the archive's own stop time, not speed_control.toml's


def test_a_zip_that_is_no_ssp_archive_is_refused_saying_so(tmp_path, capsys):
    data = tmp_path / "data.zip"
    with zipfile.ZipFile(data, "w") as z:
        z.writestr("notes.txt", "not a system")
    out = tmp_path / "o"
    assert main(["run", str(data), "--out", str(out)]) == 2
    assert capsys.readouterr().err == (f"pig-transit run: error: {data}: not a valid SSP archive of pig-transit: "
                                       "no SystemStructure.ssd in it\n")
    assert not out.exists()


def test_an_archive_is_told_by_its_suffix_or_its_signature(tmp_path):
    toml = tmp_path / "mine"
    toml.write_text('[pipeline]\nprofile = "flat"\n')
    empty = tmp_path / "empty.bin"
    with zipfile.ZipFile(empty, "w"):
        pass  # an empty zip: its end record alone
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    found = {}
    reader = threading.Thread(target=lambda: found.update(fifo=is_archive(fifo)), daemon=True)
    reader.start()
    reader.join(5.0)  # a FIFO is not opened for reading (it would wait for a writer)
    assert found == {"fifo": False}
    assert [is_archive(p) for p in (toml, empty, tmp_path / "missing.Ssp", tmp_path / "missing.zip")] == \
        [False, True, True, False]
    assert not is_archive("speed_control")  # a bundled name, whatever file of that name is here


def test_export_ssp_refuses_an_out_not_ending_in_ssp_before_any_work(tmp_path, capsys):
    """Before: ``wrote x.zip``, exit 0, an archive ``run`` then read as TOML. Refused, not renamed: the file
    written is the file named."""
    lines = _argparse_refusal(["export-ssp", "speed_control", "--out", str(tmp_path / "x.zip")], capsys)
    assert lines[0].startswith("usage: pig-transit export-ssp ")
    assert lines[-1] == (f"pig-transit export-ssp: error: argument --out: --out {tmp_path / 'x.zip'}: the name of "
                         f"an SSP archive must end in .ssp (in any case); give --out {tmp_path / 'x.ssp'}")
    lines = _argparse_refusal(["export-ssp", "speed_control", "--out", str(tmp_path / "archive")], capsys)
    assert lines[-1].endswith(f"; give --out {tmp_path / 'archive.ssp'}")
    assert list(tmp_path.iterdir()) == []


# -- 2. contradictory options ------------------------------------------------------------------------------
@pytest.mark.parametrize(("argv", "message"), [
    (["steady", "--medium", "water", "--map", str(bundled_map_path("crude_oil")), "--no-plots"],
     f"pig-transit steady: error: --medium = 'water' with --map = '{bundled_map_path('crude_oil')}': --map is the "
     "force map to use instead of a bundled one, so --medium would be ignored; give one or the other\n"),
    (["steady", "--no-plots", "--out", "charts"],
     "pig-transit steady: error: --out = 'charts' with --no-plots: --no-plots prints the table and draws no chart, "
     "so --out would be ignored; give one or the other\n"),
    (["run", "--list", "--out", "o"],
     "pig-transit run: error: --out = 'o' with --list: --list names the bundled scenarios and runs none, so --out "
     "would be ignored; give one or the other\n"),
    (["run", "paper_water", "--list"],
     "pig-transit run: error: scenario = 'paper_water' with --list: --list names the bundled scenarios and runs "
     "none, so scenario would be ignored; give one or the other\n"),
    (["run", "--list", "--no-plots"],
     "pig-transit run: error: --no-plots with --list: --list names the bundled scenarios and runs none, so "
     "--no-plots would be ignored; give one or the other\n"),
])
def test_options_one_of_which_would_be_ignored_are_refused_naming_both(argv, message, tmp_path, capsys,
                                                                        monkeypatch):
    """Before: ``steady --medium water --map crude_oil.csv`` used crude oil, exit 0; ``--list`` ignored the rest."""
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    assert capsys.readouterr() == ("", message)
    assert list(tmp_path.iterdir()) == []


def test_steady_defaults_to_water_and_lists_still_work(capsys):
    assert main(["steady", "--no-plots"]) == 0
    assert capsys.readouterr().out.startswith("Steady speed of a bypass PIG, water, density 998.2 kg/m3, U = ")
    assert main(["run", "--list"]) == 0
    assert "crude_trunkline" in capsys.readouterr().out


# -- 3. messages name the options ---------------------------------------------------------------------------
def test_steady_names_target_speed_by_its_option(capsys):
    """Before: ``target_speed = 3.0 m/s ...``, the Python parameter."""
    assert main(["steady", "--flow-velocity", "2.8", "--target-speed", "3", "--no-plots"]) == 2
    assert capsys.readouterr() == ("", "pig-transit steady: error: --target-speed = 3.0 m/s: reachable steady speeds "
                                       "at U = 2.8 m/s with d in [0.05, 0.65] m are (0, 2.791) m/s\n")


def test_steady_map_is_a_path_never_a_bundled_name(tmp_path, capsys, monkeypatch):
    """Before: ``--map water`` loaded the bundled map (a file named so was not read)."""
    monkeypatch.chdir(tmp_path)
    lines = _argparse_refusal(["steady", "--map", "water", "--no-plots"], capsys)
    assert lines[-1] == ("pig-transit steady: error: argument --map: --map water: no such file; give a force-map CSV "
                         "file (a bundled map: --medium water or crude_oil)")


def test_map_orifice_names_the_command_and_the_options(tmp_path, capsys):
    """Before: ``pig-transit map: error: holes = 8, hole_diameter = 0.3 m ...``."""
    argv = [*ORIFICE, "--out", str(tmp_path / "m.csv")]
    argv[argv.index("--hole-diameter") + 1] = "0.3"
    assert main(argv) == 2
    assert capsys.readouterr().err == (
        "pig-transit map orifice: error: --holes = 8, --hole-diameter = 0.3 m: the holes' area (one hole of "
        "0.8485 m) must be below the bore's (--pipe-diameter = 0.6 m)\n")
    assert list(tmp_path.iterdir()) == []


# -- 4. map orifice --medium --------------------------------------------------------------------------------
@pytest.mark.parametrize(("medium", "found"), [
    ("a\nb", "'a\\nb': holds the control character '\\n'"),
    ("a\tb", "'a\\tb': holds the control character '\\t'"),
    ("gas\r", "'gas\\r': holds the control character '\\r'"),
    (" gas", "' gas': has a space at an end"),
    ("gas\u3000", "'gas\\u3000': has a space at an end"),  # an ideographic space, shown escaped
    ("", "'': is empty"),
    ("\udcff", "'\\udcff': holds the byte 0xff, not UTF-8"),  # what Python makes of the byte 0xff in argv
])
def test_a_medium_the_map_file_cannot_hold_is_refused(medium, found, tmp_path, capsys):
    """Before: ``--medium $'a\\nb'`` wrote a map that ``steady --map`` refused (``line 4: unknown column``); the
    byte 0xff gave a raw ``'utf-8' codec can't encode`` error."""
    lines = _argparse_refusal([*ORIFICE, "--medium", medium, "--out", str(tmp_path / "m.csv")], capsys)
    assert lines[-1] == f"pig-transit map orifice: error: argument --medium: --medium = {found}; {MEDIUM_RULE}"
    assert list(tmp_path.iterdir()) == []


def test_a_medium_the_map_file_holds_reads_back_as_given(tmp_path, capsys):
    out = tmp_path / "m.csv"
    assert main([*ORIFICE, "--medium", "natural gas (é, 40 bar)", "--out", str(out)]) == 0
    assert read_map(out).metadata.medium == "natural gas (é, 40 bar)"
    assert main(["steady", "--map", str(out), "--flow-velocity", "10", "--no-plots"]) == 0


# -- 5. outputs that cannot be written ----------------------------------------------------------------------
@pytest.mark.skipif(not ROOT, reason="as another user /proc is refused by its permissions, before the OS is asked")
@pytest.mark.parametrize(("argv", "message"), [
    (["run", "paper_water", "--out", "/proc/pigx"],
     "pig-transit run: error: --out /proc/pigx: cannot create the folder (No such file or directory)\n"),
    (["sweep", str(SWEEP_FILE), "--out", "/proc/pigx"],
     "pig-transit sweep: error: --out /proc/pigx: cannot create the folder (No such file or directory)\n"),
    (["steady", "--out", "/proc/pigx"],
     "pig-transit steady: error: --out /proc/pigx: cannot create the folder (No such file or directory)\n"),
    ([*ORIFICE, "--out", "/proc/x.csv"],
     "pig-transit map orifice: error: --out /proc/x.csv: cannot write the file there (No such file or directory)\n"),
    ([*ORIFICE, "--out", "/proc/pigx/x.csv"],
     "pig-transit map orifice: error: --out /proc/pigx/x.csv: cannot create its folder /proc/pigx (No such file or "
     "directory)\n"),
    (["export-ssp", "paper_water", "--out", "/proc/x.ssp"],
     "pig-transit export-ssp: error: --out /proc/x.ssp: cannot write the file there (No such file or directory)\n"),
])
def test_an_out_the_os_refuses_is_named_with_its_reason(argv, message, cache, capsys):
    """Before: ``error: [Errno 2] No such file or directory: '/proc/pigx'`` (run, sweep), naming no option, and
    ``'/proc/.x.csv.part-29082'`` (map, export-ssp), a hidden temporary name."""
    assert main(argv) == 2
    assert capsys.readouterr() == ("", message)


def test_an_output_file_that_cannot_be_renamed_into_place_is_named_and_leaves_nothing(tmp_path, monkeypatch):
    def read_only(src, dst):
        raise OSError(errno.EROFS, os.strerror(errno.EROFS))

    monkeypatch.setattr(os, "replace", read_only)
    out = tmp_path / "new" / "m.csv"
    with pytest.raises(OutputFileError) as refused, atomic_file(out, option="--out") as fh:
        fh.write("x\n")
    assert str(refused.value) == f"--out {out}: cannot write the file there (Read-only file system)"
    assert list(tmp_path.iterdir()) == []  # the temporary file removed, and the folder made for it
    with pytest.raises(OSError) as raw, atomic_file(tmp_path / "inside.csv") as fh:  # no option: the OS's error
        fh.write("x\n")
    assert type(raw.value) is OSError and raw.value.errno == errno.EROFS


# -- 6. steady's folder before its table ------------------------------------------------------------------
def test_steady_refuses_an_unusable_out_before_printing_the_table(tmp_path, capsys):
    """Before: the whole table on stdout, then the refusal, exit 2."""
    assert main(["steady", "--out", os.devnull]) == 2
    assert capsys.readouterr() == ("", f"pig-transit steady: error: --out {os.devnull}: is a file, not a folder; "
                                       "name a folder for the outputs\n")


def test_a_refused_steady_leaves_no_folder(tmp_path, capsys):
    out = tmp_path / "new" / "charts"
    assert main(["steady", "--flow-velocity", "6", "--out", str(out)]) == 2
    assert capsys.readouterr().out == ""
    assert list(tmp_path.iterdir()) == []


# -- 7. options a subcommand does not have ------------------------------------------------------------------
@pytest.mark.parametrize(("argv", "command"), [
    (["steady", "--quiet"], "pig-transit steady"),
    (["export-ssp", "speed_control", "--out", "x.ssp", "--quiet"], "pig-transit export-ssp"),
    ([*ORIFICE, "--out", "m.csv", "--quiet"], "pig-transit map orifice"),
    (["fmu-env", "--quiet"], "pig-transit fmu-env"),
    (["--quiet", "run"], "pig-transit"),  # before the subcommand: the top command's option
])
def test_an_unknown_option_is_refused_by_the_subcommand_under_its_usage(argv, command, tmp_path, capsys,
                                                                       monkeypatch):
    """Before: ``pig-transit: error: unrecognized arguments: --quiet`` under the top command's usage."""
    monkeypatch.chdir(tmp_path)
    lines = _argparse_refusal(argv, capsys)
    assert lines[0].startswith(f"usage: {command} [-h]")
    assert lines[-1] == f"{command}: error: unrecognized arguments: --quiet"
    assert list(tmp_path.iterdir()) == []
