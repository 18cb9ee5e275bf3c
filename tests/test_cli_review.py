"""A newcomer's review of ``pig-transit run`` and ``steady``: SSP step check, bad archives, a PIG that never
leaves the launcher, stale charts, refused runs' folders, the summary's wording."""

import csv
import json
import shutil
import zipfile

import pytest

from pig_transit.cli import RUN_PLOTS, main
from pig_transit.config import load_scenario
from pig_transit.outputs import LOCK
from pig_transit.ssp import export_ssp

ADVICE = "the largest step keeping the summary within 1 % of the half-step run is "


@pytest.fixture(scope="module")
def archives(fmu_dir, tmp_path_factory):
    """speed_control as exported (its 1 s step), and at a 4 s step the check refuses; both shortened."""
    out = tmp_path_factory.mktemp("review-ssp")
    sc = load_scenario("speed_control")
    return {"own": export_ssp(sc, out / "own" / "speed_control.ssp", fmu_dir=fmu_dir, stop_time=120.0),
            "coarse": export_ssp(sc, out / "coarse" / "speed_control.ssp", fmu_dir=fmu_dir, stop_time=200.0,
                                 step=4.0)}


def test_an_archive_passes_the_step_check_at_its_own_step(archives, tmp_path, capsys):
    """Before: the archive's run (fixed 1 s steps) was compared with the TOML's runs (launch sub-steps) and
    refused (peak 3.35 against 2.76 m/s, 'use --step 0.5'), and so again at 0.5 s."""
    out = tmp_path / "o"
    assert main(["run", str(archives["own"]), "--out", str(out), "--quiet", "--no-plots"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["step_check"]["checked"] is True
    assert summary["step_check"]["largest_difference [1]"] <= 0.01
    assert summary["scenario"] == "speed_control"  # before: "scenario", the archive's resources/scenario.toml
    assert capsys.readouterr().out.startswith("scenario speed_control: ")


def test_following_the_step_check_advice_on_an_archive_is_accepted(archives, tmp_path, capsys):
    """The refusal names a step; the same archive at that step passes the check; the refused run leaves no
    folder (nor a lock file in a folder that was there before)."""
    refused = tmp_path / "new" / "deep"
    assert main(["run", str(archives["coarse"]), "--out", str(refused), "--quiet", "--no-plots"]) == 2
    err = capsys.readouterr().err
    assert (f"error: {archives['coarse']}: SystemStructure.ssd: FixedStepAlgorithm baseStepSize = 4.0 s is too "
            "coarse for speed_control: halving it changes ") in err  # the archive's own step, named so
    step = float(err.split(ADVICE)[1].split(" s ")[0])
    assert f"(use --step {step!r})" in err and step in (2.0, 1.0, 0.5, 0.25)
    assert not (tmp_path / "new").exists()  # before: new/deep/ holding only .pig-transit.lock
    kept = tmp_path / "kept"
    kept.mkdir()
    assert main(["run", str(archives["coarse"]), "--out", str(kept), "--quiet", "--no-plots"]) == 2
    assert list(kept.iterdir()) == []
    (kept / "INCOMPLETE").write_text("an earlier run, interrupted\n")  # its partial files stay marked
    assert main(["run", str(archives["coarse"]), "--out", str(kept), "--quiet", "--no-plots"]) == 2
    assert [p.name for p in kept.iterdir()] == ["INCOMPLETE"]
    capsys.readouterr()
    out = tmp_path / "o"
    assert main(["run", str(archives["coarse"]), "--step", repr(step), "--out", str(out), "--quiet",
                 "--no-plots"]) == 0
    found = json.loads((out / "summary.json").read_text())["step_check"]
    assert found["checked"] is True and found["half_step [s]"] == step / 2


def test_a_file_that_is_not_an_ssp_archive_is_refused_naming_it(tmp_path, capsys):
    """Before: zipfile.BadZipFile traceback, exit 1."""
    bad = tmp_path / "bad.ssp"
    bad.write_text("junk\n")
    out = tmp_path / "o"
    assert main(["run", str(bad), "--out", str(out)]) == 2
    assert capsys.readouterr().err == (f"pig-transit run: error: {bad}: not a valid SSP archive (zip): "
                                       "File is not a zip file\n")
    assert not out.exists()
    with zipfile.ZipFile(bad, "w") as z:
        z.writestr("readme.txt", "a zip, but no system")
    assert main(["run", str(bad), "--out", str(out)]) == 2
    assert (f"{bad}: not a valid SSP archive of pig-transit: no SystemStructure.ssd in it"
            in capsys.readouterr().err)
    with zipfile.ZipFile(bad, "w") as z:
        z.writestr("SystemStructure.ssd", "<ssd:SystemStructureDescription")
    assert main(["run", str(bad), "--out", str(out)]) == 2
    assert f"{bad}: SystemStructure.ssd: not a valid SSD (XML: " in capsys.readouterr().err
    assert not out.exists()


def _scenario(tmp_path, flow_points: str, bypass: float, stop_time: float):
    """paper_water with another flow schedule, bypass diameter [m] and stop time [s]."""
    from pig_transit.config import scenario_path

    text = scenario_path("paper_water").read_text()
    for old, new in (("points = [[0.0, 2.8]]", f"points = {flow_points}"),
                     ("bypass_diameter = 0.3", f"bypass_diameter = {bypass!r}"),
                     ("stop_time = 600.0", f"stop_time = {stop_time!r}")):
        assert old in text
        text = text.replace(old, new)
    path = tmp_path / "line.toml"
    path.write_text(text)
    return path


def test_a_pig_that_never_leaves_the_launcher_stalls_at_launch(cache, tmp_path, capsys, fmu_dir):
    """U = 2.5 m/s, d = 0.6 m in water (inside the map, above the stall diameter): the PIG never moves. Before:
    'stalls: 0', '0 stop-starts', total stall time 0 and '95 % of the steady 0.000 m/s after 0 s'."""
    from pig_transit.master import run_scenario
    from pig_transit.sweep_run import _outcome

    path = _scenario(tmp_path, "[[0.0, 2.5]]", 0.6, 60.0)
    out = tmp_path / "o"
    assert main(["run", str(path), "--out", str(out), "--quiet", "--no-plots", "--no-step-check"]) == 0
    text = capsys.readouterr().out
    s = json.loads((out / "summary.json").read_text())
    assert s["distance [m]"] == 0.0 and s["launch"]["left_launcher"] is False
    assert s["stalls"] == [{"start_time [s]": 0.0, "position [m]": 0.0, "duration [s]": 60.0,
                            "restart_time [s]": None, "restart_position [m]": None,
                            "pressure_behind_pig_at_restart [Pa]": None, "pressure_drop_at_restart [Pa]": None}]
    assert s["total_stall_time [s]"] == s["elapsed_time [s]"] == 60.0 and s["stop_starts [1]"] == 0
    assert s["launch"]["time_to_95_percent_of_steady_speed [s]"] is None
    assert ("  launch from 0.000 m/s: never left the launcher (held there for the whole run, 60 s; steady speed "
            "at the launch conditions 0.000 m/s); ") in text
    assert "  stalls: 1, 60 s in all; the PIG never left the launcher: stalled at launch for the whole run\n" in text
    assert "    stall at t = 0 s, x = 0 m: still stuck after 60 s\n" in text
    assert "; 0 stop-starts; " in text and "95 %" not in text
    # a sweep records this run as stalled: the summary's stall figures say the same
    run = _outcome(run_scenario(load_scenario(path), fmu_dir=fmu_dir), {"stations": [0.0], "traces": False})
    assert run["status"] == "stalled" and run["summary"]["stalls.count [1]"] == 1


def test_a_pig_held_at_launch_until_the_flow_rises_is_one_stop_start(cache, tmp_path, capsys):
    """0.3 m/s for 10 s (too little to move the PIG), then a ramp to 2.8 m/s: a stall at launch from t = 0 that
    restarts, counted as such ('1 stop-start', singular)."""
    path = _scenario(tmp_path, "[[0.0, 0.3], [10.0, 0.3], [20.0, 2.8]]", 0.3, 40.0)
    out = tmp_path / "o"
    assert main(["run", str(path), "--out", str(out), "--quiet", "--no-plots", "--no-step-check"]) == 0
    text = capsys.readouterr().out
    s = json.loads((out / "summary.json").read_text())
    (e,) = s["stalls"]
    with open(out / "trace.csv", encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    first_moving = next(float(r["time [s]"]) for r in rows if float(r["speed [m/s]"]) > 0.0)
    assert e["start_time [s]"] == 0.0 and e["restart_time [s]"] == first_moving > 10.0
    assert s["stop_starts [1]"] == 1 and s["launch"]["left_launcher"] is True
    assert "; 1 stop-start; " in text


def test_no_plots_removes_an_earlier_runs_charts(cache, tmp_path, capsys):
    """Before: an earlier run's PNGs stayed beside this run's trace and summary, silently."""
    out = tmp_path / "o"
    out.mkdir()
    for name in RUN_PLOTS.values():
        (out / name).write_bytes(b"\x89PNG an earlier run's chart")
    (out / "notes.png").write_bytes(b"the user's own")
    assert main(["run", "paper_water", "--stop-time", "20", "--out", str(out), "--quiet", "--no-plots",
                 "--no-step-check"]) == 0
    assert sorted(p.name for p in out.iterdir()) == [LOCK, "notes.png", "summary.json", "trace.csv"]
    err = capsys.readouterr().err
    assert f"pig-transit run: removed {', '.join(RUN_PLOTS.values())} from {out}: an earlier run's charts, " in err


def test_the_steps_line_names_the_held_step_and_the_launch_sub_steps(cache, tmp_path, capsys):
    """gas_surge steps at its 0.02 s held_step while the PIG is held or in a transient; before, the line said
    'N steps of 0.5 s' (and then 'N steps of 0.5 s, of them ...', as if all N were 0.5 s). The step lengths add
    up to the elapsed time."""
    out = tmp_path / "o"
    assert main(["run", "gas_surge", "--stop-time", "10", "--out", str(out), "--quiet", "--no-plots",
                 "--no-step-check"]) == 0
    text = capsys.readouterr().out
    s = json.loads((out / "summary.json").read_text())
    n, held, launch = s["steps [1]"], s["held_steps [1]"], s["launch_substeps [1]"]
    assert held > 0 and launch > 0 and s["held_step [s]"] == 0.02
    assert (f"  {n} steps: {n - held - launch} on the 0.5 s grid, {held} of 0.02 s (held_step: the PIG held or in "
            f"a transient) and {launch} launch sub-steps of 0.0005 s, in ") in text
    rest = s["elapsed_time [s]"] - held * 0.02 - launch * 0.0005  # the other steps: at most 0.5 s each
    assert 0.0 < rest <= (n - held - launch) * 0.5 + 1e-9


def test_steady_out_of_the_map_prints_nothing_but_the_error(capsys):
    """Before: the table's title and column header on stdout, then the error."""
    assert main(["steady", "--flow-velocity", "6.0", "--no-plots"]) == 2
    got = capsys.readouterr()
    assert got.out == ""
    assert got.err == ("pig-transit steady: error: --flow-velocity = 6.0 m/s: must be > 0 and within the map's "
                       "slip-velocity range (max 5.0 m/s)\n")


def test_an_archive_of_a_scenario_with_its_own_files_runs_and_plots_from_its_copies(fmu_dir, tmp_path, capsys):
    """A scenario naming its own profile and map by relative paths, exported and moved away from them: the
    archive runs from the copies it carries (the plots read the profile too), with the scenario's summary."""
    from pig_model.mapio import bundled_map_path
    from pig_model.profile import load_profile

    home = tmp_path / "home"
    (home / "data").mkdir(parents=True)
    shutil.copy(load_profile("study_line").name, home / "data" / "line.csv")
    shutil.copy(bundled_map_path("water"), home / "data" / "pig.csv")
    text = (load_scenario("paper_water").path.read_text().replace('profile = "study_line"', 'profile = "data/line.csv"')
            .replace('map = "water"', 'map = "data/pig.csv"'))
    assert text.count("data/") == 2
    (home / "mine.toml").write_text(text)
    archive = export_ssp(load_scenario(home / "mine.toml"), tmp_path / "away" / "mine.ssp", fmu_dir=fmu_dir,
                         stop_time=30.0)
    assert main(["run", str(home / "mine.toml"), "--out", str(tmp_path / "toml"), "--quiet", "--no-plots",
                 "--stop-time", "30", "--no-step-check"]) == 0
    shutil.rmtree(home)  # the archive alone from now on
    out = tmp_path / "ssp"
    assert main(["run", str(archive), "--out", str(out), "--quiet", "--no-step-check"]) == 0, capsys.readouterr().err
    ours, theirs = (json.loads((folder / "summary.json").read_text()) for folder in (out, tmp_path / "toml"))
    skip = {"wall_time [s]", "scenario", "step_check"}
    assert {k: v for k, v in ours.items() if k not in skip} == {k: v for k, v in theirs.items() if k not in skip}
    assert all((out / RUN_PLOTS[key]).is_file() for key in ("speed_profile", "speed_time", "position", "hydraulics"))


@pytest.mark.parametrize("command", [
    ["export-ssp", "speed_control"],
    ["map", "orifice", "--holes", "1", "--hole-diameter", "0.05", "--loss-coefficient", "1", "--pipe-diameter",
     "0.5", "--density", "1000"],
])
def test_a_file_output_naming_a_folder_is_refused_before_any_work(tmp_path, capsys, command):
    """Before: export-ssp built the archive, then died with an IsADirectoryError traceback and left
    ``adir.ssp.partial`` beside the folder; map orifice died with a traceback from the atomic rename."""
    folder = tmp_path / "adir"
    folder.mkdir()
    with pytest.raises(SystemExit) as exit_:
        main([*command, "--out", str(folder)])
    assert exit_.value.code == 2
    assert capsys.readouterr().err.splitlines()[-1].endswith(
        f"error: argument --out: --out {folder}: is a folder, not a file; name the file to write")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["adir"] and not list(folder.iterdir())


@pytest.mark.parametrize("command", [
    ["export-ssp", "speed_control"],
    ["map", "orifice", "--holes", "1", "--hole-diameter", "0.05", "--loss-coefficient", "1", "--pipe-diameter",
     "0.5", "--density", "1000"],
])
def test_a_file_output_under_a_file_is_refused_before_any_work(tmp_path, capsys, command):
    """Before: export-ssp built the archive, then died with a FileExistsError traceback; map orifice showed a
    NotADirectoryError traceback from its own clean-up, which hid the first error."""
    (tmp_path / "afile").write_text("")
    with pytest.raises(SystemExit) as exit_:
        main([*command, "--out", str(tmp_path / "afile" / "x")])
    assert exit_.value.code == 2
    assert capsys.readouterr().err.splitlines()[-1].endswith(
        f"error: argument --out: --out {tmp_path / 'afile' / 'x'}: a part of the path is a file, not a folder")


def test_map_orifice_creates_the_folders_of_its_output_as_export_ssp_does(tmp_path, capsys):
    """Before: ``No such file or directory: 'nodir/.x.csv.part-PID'``, naming a temporary file, not --out."""
    out = tmp_path / "new" / "deep" / "x.csv"
    assert main(["map", "orifice", "--holes", "1", "--hole-diameter", "0.05", "--loss-coefficient", "1",
                 "--pipe-diameter", "0.5", "--density", "1000", "--out", str(out)]) == 0
    assert capsys.readouterr().out.startswith(f"wrote {out}: ") and out.read_text().startswith("#")
