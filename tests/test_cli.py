"""The pig-transit command line."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from pig_transit.cli import main


def test_steady_prints_table_and_writes_charts(tmp_path, capsys):
    assert main(["steady", "--medium", "water", "--flow-velocity", "2.8", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "stall diameter: 0.54" in out
    lines = [ln.split() for ln in out.splitlines() if ln.strip().startswith("0.")]
    speeds = [float(x[1]) for x in lines]
    assert len(speeds) == 13 and speeds == sorted(speeds, reverse=True)
    for name in ("design_chart.png", "force_balance.png"):
        data = (tmp_path / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 20_000


def test_steady_bad_input(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["steady", "--flow-velocity", "-2", "--no-plots"])
    assert exc.value.code == 2
    assert "argument --flow-velocity: --flow-velocity = -2 m/s: must be finite and > 0.0\n" in capsys.readouterr().err
    with pytest.raises(SystemExit) as exc:  # before: "force_map '/no/such/map.csv': not a bundled map ..."
        main(["steady", "--map", "/no/such/map.csv", "--no-plots"])
    assert exc.value.code == 2
    assert capsys.readouterr().err.endswith("pig-transit steady: error: argument --map: --map /no/such/map.csv: no "
                                            "such file; give a force-map CSV file (a bundled map: --medium water or "
                                            "crude_oil)\n")




def _refused(argv, capsys, *fragments):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    err = capsys.readouterr().err
    assert exc.value.code == 2, err
    for fragment in fragments:
        assert fragment in err
    return err


@pytest.mark.parametrize(("argv", "fragment"), [
    # before: --step 0 and --stop-time 0 were replaced by the scenario's values ("step or scenario.run.step")
    # the value as written (before: as parsed, "--step = 0.0 s", "--step = inf s" for 1e400)
    (["run", "paper_water", "--step", "0"], "argument --step: --step = 0 s: must be finite and > 0.0\n"),
    (["run", "paper_water", "--stop-time", "0"], "argument --stop-time: --stop-time = 0 s: must be finite and > 0"),
    (["run", "paper_water", "--step", "nan"], "argument --step: --step = nan s: must be finite and > 0"),
    (["run", "paper_water", "--step", "NaN"], "argument --step: --step = NaN s: must be finite and > 0.0\n"),
    (["run", "paper_water", "--step", "-1"], "argument --step: --step = -1 s: must be finite and > 0.0\n"),
    (["run", "paper_water", "--step", "1e400"], "argument --step: --step = 1e400 s: must be finite and > 0.0\n"),
    (["run", "paper_water", "--stop-time=-1e-400"], "argument --stop-time: --stop-time = -1e-400 s: must be "
                                                    "finite and > 0.0\n"),  # parsed: -0.0
    (["run", "paper_water", "--stop-time", "inf"], "--stop-time = inf s: must be finite and > 0"),
    (["run", "paper_water", "--step", "fast"], "argument --step: --step = 'fast': must be a number [s]\n"),
    (["steady", "--density", "0"], "argument --density: --density = 0 kg/m3: must be finite and > 0"),
    (["steady", "--density=-1E3"], "argument --density: --density = -1E3 kg/m3: must be finite and > 0.0\n"),
    (["steady", "--flow-velocity", "0"], "argument --flow-velocity: --flow-velocity = 0 m/s: must be finite"),
    (["steady", "--target-speed", "-2"], "argument --target-speed: --target-speed = -2 m/s: must be finite"),
    (["export-ssp", "paper_water", "--out", "x.ssp", "--step", "0"], "argument --step: --step = 0 s: must be"),
    (["export-ssp", "paper_water", "--out", "x.ssp", "--step", "1e400"], "argument --step: --step = 1e400 s: must "
                                                                         "be finite and > 0.0\n"),
])
def test_every_numeric_argument_is_range_checked(argv, fragment, capsys):
    _refused(argv, capsys, fragment)


def test_the_text_as_written_is_for_the_message_only():
    """A valid value is what ``float`` (``int``, for a count) makes of the text, as before it was shown as written."""
    from pig_transit.argtypes import count, number

    step = number("--step", "s")
    assert [step(text) for text in ("1e3", "0.5", "1_0", " 2 ", "7")] == [1000.0, 0.5, 10.0, 2.0, 7.0]
    assert type(step("7")) is float
    assert count("--holes")("8") == 8 and type(count("--holes")("8")) is int


def test_step_longer_than_the_stop_time_is_refused(cache, tmp_path, capsys):
    assert main(["run", "paper_water", "--step", "100", "--stop-time", "50", "--out", str(tmp_path / "o")]) == 2
    assert ("pig-transit run: error: --step = 100.0 s: must be finite and > 0.0 and <= the stop time 50.0 s "
            "(--stop-time)\n") in capsys.readouterr().err


def test_run_list_names_every_bundled_scenario(capsys):
    from pig_transit.config import SCENARIO_DESCRIPTIONS

    assert main(["run", "--list"]) == 0
    out = capsys.readouterr().out
    for name, what in SCENARIO_DESCRIPTIONS.items():
        assert f"  {name}" in out and what in out
    assert "launches from rest" in out


def test_out_naming_a_file_is_a_clean_error(tmp_path, capsys):
    """Before: a raw FileExistsError traceback."""
    target = tmp_path / "a_file"
    target.write_text("keep me")
    assert main(["run", "paper_water", "--out", str(target), "--quiet"]) == 2
    assert f"--out {target}: is a file, not a folder" in capsys.readouterr().err
    assert target.read_text() == "keep me"
    assert main(["steady", "--out", str(target / "sub")]) == 2
    assert "a part of the path is a file" in capsys.readouterr().err


def test_json_prints_the_summary_to_stdout(cache, tmp_path, capsys):
    out = tmp_path / "o"
    assert main(["run", "paper_water", "--out", str(out), "--quiet", "--no-plots", "--json"]) == 0
    printed = json.loads(capsys.readouterr().out)
    assert printed == json.loads((out / "summary.json").read_text())
    assert printed["schema_version"] == 3 and printed["complete"] is True
    assert all("[" in k for k, v in printed.items() if isinstance(v, float))  # every figure has its unit


def test_coarse_step_is_refused_with_the_largest_step_that_keeps_the_summary(cache, tmp_path, capsys):
    """Before: --step 1000 on hilly_stall lost the stall and moved the arrival by 3 % without a word."""
    assert main(["run", "hilly_stall", "--step", "1000", "--out", str(tmp_path / "o"), "--quiet"]) == 2
    err = capsys.readouterr().err
    # the step named as given (before: "step = 1000.0 s")
    assert "error: --step = 1000.0 s is too coarse for hilly_stall: halving it changes stall count (0 against 1)" in err
    largest = float(err.split("the largest step keeping the summary within 1 % of the half-step run is ")[1]
                     .split(" s")[0])
    assert 1.0 <= largest <= 15.625  # a power-of-two fraction of 1000 s
    assert not (tmp_path / "o" / "trace.csv").exists() and not (tmp_path / "o" / "INCOMPLETE").exists()


def _user_map(tmp_path, d_grid, w_grid):
    from pig_model.calibrate import build_map, fit_laws
    from pig_model.mapio import write_map
    from pig_model.media import MEDIA

    return write_map(build_map(fit_laws(), MEDIA["water"], d_grid=d_grid, w_grid=w_grid), tmp_path / "user.csv")


def test_steady_user_map_uses_its_own_range(tmp_path, capsys):
    """Before: any map not covering d = 0.05-0.65 m failed on the hard-coded chart grid."""
    path = _user_map(tmp_path, np.round(np.arange(0.20, 0.401, 0.02), 10), np.round(np.arange(-5, 5.01, 0.5), 10))
    assert main(["steady", "--map", str(path), "--out", str(tmp_path / "charts")]) == 0
    out = capsys.readouterr().out
    table = [float(ln.split()[0]) for ln in out.splitlines() if ln.strip()[:2] == "0."]
    assert table[0] == pytest.approx(0.2) and table[-1] == pytest.approx(0.4) and len(table) == 13
    assert (tmp_path / "charts" / "design_chart.png").stat().st_size > 20_000


def test_steady_above_five_metres_per_second_with_a_map_that_covers_it(tmp_path, capsys):
    path = _user_map(tmp_path, np.round(np.arange(0.05, 0.651, 0.05), 10), np.round(np.arange(-8, 8.01, 0.25), 10))
    assert main(["steady", "--map", str(path), "--flow-velocity", "6", "--no-plots"]) == 0
    assert "U = 6.0 m/s" in capsys.readouterr().out
    assert main(["steady", "--medium", "water", "--flow-velocity", "6", "--no-plots"]) == 2
    assert "--flow-velocity = 6.0 m/s: must be > 0 and within the map's slip-velocity range (max 5" in \
        capsys.readouterr().err


def test_steady_sizes_the_bypass(tmp_path, capsys):
    from pig_model import load_map
    from pig_model.steady import bypass_for_speed, steady_speed

    assert main(["steady", "--target-speed", "2", "--flow-velocity", "2.8", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    d = bypass_for_speed(load_map("water"), 2.0, 2.8)
    assert f"bypass sizing: d = {d:.4f} m gives a steady 2.0 m/s in U = 2.8 m/s" in out
    assert steady_speed(load_map("water"), d, 2.8).speed == pytest.approx(2.0, abs=1e-6)


def test_design_chart_differs_by_medium(tmp_path):
    """Before: design_chart.png was identical for --medium water and --medium crude_oil."""
    for medium in ("water", "crude_oil"):
        assert main(["steady", "--medium", medium, "--out", str(tmp_path / medium)]) == 0
    assert (tmp_path / "water" / "design_chart.png").read_bytes() != \
        (tmp_path / "crude_oil" / "design_chart.png").read_bytes()


def test_second_run_into_a_locked_folder_is_refused(cache, tmp_path, capsys):
    """Before: two runs into one --out both exited 0 and mixed one's trace with the other's summary."""
    import fcntl

    out = tmp_path / "o"
    out.mkdir()
    with open(out / ".pig-transit.lock", "a+") as held:
        fcntl.flock(held, fcntl.LOCK_EX | fcntl.LOCK_NB)
        held.write("pid 4242\n")
        held.flush()
        assert main(["run", "paper_water", "--out", str(out), "--quiet", "--no-plots"]) == 2
    assert "another pig-transit run (pid 4242) is writing to this folder" in capsys.readouterr().err
    assert not (out / "trace.csv").exists()
    assert main(["run", "paper_water", "--out", str(out), "--quiet", "--no-plots"]) == 0  # free again


def test_interrupted_write_leaves_no_truncated_file_and_marks_the_folder(cache, tmp_path, monkeypatch, capsys):
    """Before: Ctrl-C while writing left a truncated trace.csv that looked complete."""
    from pig_transit import report

    out = tmp_path / "o"
    assert main(["run", "paper_water", "--out", str(out), "--quiet", "--no-plots"]) == 0
    first = (out / "trace.csv").read_text()

    def interrupted(result, fh):
        fh.write("time [s],posi")
        raise KeyboardInterrupt

    monkeypatch.setattr(report, "write_trace", interrupted)
    assert main(["run", "paper_water", "--out", str(out), "--quiet", "--no-plots"]) == 130
    assert "pig-transit run: interrupted" in capsys.readouterr().err
    assert (out / "trace.csv").read_text() == first  # the earlier complete file, untouched
    assert (out / "INCOMPLETE").exists() and not list(out.glob(".*.part-*"))


def test_an_interrupted_run_leaves_no_earlier_summary_claiming_the_folder_complete(cache, tmp_path, monkeypatch,
                                                                                   capsys):
    """Before: Ctrl-C during the simulation kept the earlier run's summary.json, ``"complete": true``, beside
    INCOMPLETE. A run refused before it writes anything still leaves the earlier summary as it was."""
    from pig_transit import cli

    out = tmp_path / "o"
    assert main(["run", "paper_water", "--out", str(out), "--quiet", "--no-plots"]) == 0
    first = (out / "summary.json").read_text()

    def refused(*args, **kwargs):
        raise ValueError("an FMU refused the inputs")

    monkeypatch.setattr(cli, "_simulate", refused)
    assert main(["run", "paper_water", "--out", str(out), "--quiet", "--no-plots"]) == 2
    assert (out / "summary.json").read_text() == first and not (out / "INCOMPLETE").exists()

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(cli, "_simulate", interrupted)
    assert main(["run", "paper_water", "--out", str(out), "--quiet", "--no-plots"]) == 130
    assert "pig-transit run: interrupted" in capsys.readouterr().err
    assert (out / "INCOMPLETE").exists() and not (out / "summary.json").exists()
    assert sorted(p.name for p in out.iterdir()) == [".pig-transit.lock", "INCOMPLETE", "trace.csv"]


@pytest.mark.parametrize(("signum", "status", "message"), ids=["SIGINT", "SIGTERM"], argvalues=[
    (signal.SIGINT, 130, "\npig-transit run: interrupted; {out} is marked INCOMPLETE\n"),
    # before: SIGTERM (kill, a CI timeout, a job scheduler) killed Python silently, exit -15
    (signal.SIGTERM, 143, "pig-transit run: terminated (SIGTERM); {out} is marked INCOMPLETE\n"),
])
def test_a_signal_during_the_simulation_stops_the_run_as_ctrl_c_does(cache, tmp_path, signum, status, message):
    """Before (Ctrl-C): reported as 'an FMU refused the inputs', exit 2; in FMU start-up, a traceback."""
    out = tmp_path / "o"
    env = dict(os.environ, PIG_TRANSIT_CACHE=str(cache))
    proc = subprocess.Popen([sys.executable, "-m", "pig_transit.cli", "run", "crude_trunkline", "--step", "0.25",
                             "--no-step-check", "--no-plots", "--quiet", "--out", str(out)],
                            env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 60
        while not (out / "INCOMPLETE").exists() and time.monotonic() < deadline and proc.poll() is None:
            time.sleep(0.05)
        # at once: wherever the run is (FMUs made, started, stepping, freed) the signal is held back from their
        # code and stops the run the same way (tests/test_signals.py sends one from each stage)
        proc.send_signal(signum)
        _, err = proc.communicate(timeout=60)
    finally:
        proc.kill()
    assert (proc.returncode, err) == (status, message.format(out=out))
    assert (out / "INCOMPLETE").exists() and not (out / "trace.csv").exists()


def test_an_interruption_names_the_default_folder_it_marks_and_none_before_it_took_one(cache, tmp_path, monkeypatch,
                                                                                         capsys):
    """Before: without --out the message said "the output folder is marked INCOMPLETE", and it said so too
    for an interruption while the scenario was still loading, before any folder was made."""
    from pig_transit import cli

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(cli, "_simulate", interrupted)
    assert main(["run", "paper_water", "--quiet", "--no-plots"]) == 130
    folder = Path("results") / "paper_water"
    assert capsys.readouterr().err == f"\npig-transit run: interrupted; {folder} is marked INCOMPLETE\n"
    assert (tmp_path / folder / "INCOMPLETE").exists()
    monkeypatch.setattr(cli, "_load", interrupted)
    assert main(["run", "paper_water", "--quiet", "--no-plots", "--out", "elsewhere"]) == 130
    assert capsys.readouterr().err == "\npig-transit run: interrupted\n" and not (tmp_path / "elsewhere").exists()
