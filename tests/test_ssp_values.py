"""The numbers of an SSP archive's SSD: a start value, the fixed step or the stop time that is not a finite number
(the times: one not > 0, or the step above the stop time) is refused naming the file, the parameter and the value
as written (``ssp._real``, by ``check_number``), before any FMU is made. Crafted archives: the SSD only, written
by ``ssp.system_structure`` and edited."""

import zipfile

import pytest

from pig_transit.cli import main
from pig_transit.config import ScenarioError, load_scenario
from pig_transit.ssp import SSD_NAME, experiment, read_ssd, run_ssp, system_structure

VALUES = {"line": {"fluid_density": 998.0, "profile": "paper_line"}, "pig": {"pig_mass": 25.0}}
"""Start values of the crafted SSD (a Real and a String parameter)."""
STEP, STOP = 0.5, 60.0
"""The crafted SSD's fixed step and stop time [s]."""


def _ssd(old: str = "", new: str = "") -> bytes:
    """The SSD of paper_water with :data:`VALUES`, ``old`` (an attribute as written) replaced by ``new``."""
    text = system_structure(load_scenario("paper_water"), VALUES, STEP, STOP).decode()
    assert old in text
    return text.replace(old, new).encode()


def _archive(tmp_path, ssd: bytes):
    path = tmp_path / "crafted.ssp"
    with zipfile.ZipFile(path, "w") as z:
        z.writestr(SSD_NAME, ssd)
    return path


def test_the_crafted_ssd_reads_back():
    comps, _, step, stop = read_ssd(_ssd())
    assert (step, stop) == (STEP, STOP)
    assert {inst: values for inst, (_, values) in comps.items()} == VALUES


@pytest.mark.parametrize(("written", "shown"), [
    ("NaN", "fluid_density value = NaN: must be finite"),  # as written, not as parsed (nan)
    ("inf", "fluid_density value = inf: must be finite"),
    ("-Infinity", "fluid_density value = -Infinity: must be finite"),
    ("1e999", "fluid_density value = 1e999: must be finite"),  # beyond the floats: as written, not inf
    ("0x10", "fluid_density value = '0x10': must be a number"),
    ("", "fluid_density value = '': must be a number"),
])
def test_a_start_value_that_is_not_a_finite_number_is_refused_naming_file_parameter_and_value(tmp_path, written,
                                                                                              shown):
    """Before: ``float(text)`` let NaN and inf through to the FMU's start values; text that is no number said
    ``fluid_density value = '0x10': not a number``; then a value was shown as parsed (``1e999`` as ``inf``)."""
    path = _archive(tmp_path, _ssd('value="998.0"', f'value="{written}"'))
    for read in (run_ssp, experiment):
        with pytest.raises(ScenarioError) as info:
            read(path)
        assert str(info.value) == f"{path}: {SSD_NAME}: {shown}"


@pytest.mark.parametrize(("old", "new", "shown"), [
    (f'stopTime="{STOP!r}"', 'stopTime="nan"', "DefaultExperiment stopTime = nan s: must be finite and > 0.0"),
    (f'stopTime="{STOP!r}"', 'stopTime="0"', "DefaultExperiment stopTime = 0 s: must be finite and > 0.0"),
    (f'baseStepSize="{STEP!r}"', 'baseStepSize="inf"', "FixedStepAlgorithm baseStepSize = inf s: must be finite "
                                                       "and > 0.0 and <= the stop time 60.0 s ({where}: "
                                                       "DefaultExperiment stopTime)"),
    (f'baseStepSize="{STEP!r}"', 'baseStepSize="1e400"', "FixedStepAlgorithm baseStepSize = 1e400 s: must be "
                                                         "finite and > 0.0 and <= the stop time 60.0 s ({where}: "
                                                         "DefaultExperiment stopTime)"),  # as written, not inf
    (f'baseStepSize="{STEP!r}"', 'baseStepSize="-0.5"', "FixedStepAlgorithm baseStepSize = -0.5 s: must be "
                                                        "finite and > 0.0 and <= the stop time 60.0 s ({where}: "
                                                        "DefaultExperiment stopTime)"),
    (f'baseStepSize="{STEP!r}"', 'baseStepSize="half"', "FixedStepAlgorithm baseStepSize = 'half': must be a "
                                                        "number [s]"),
])
def test_a_step_or_stop_time_that_is_not_a_number_in_range_is_refused_naming_the_file(tmp_path, old, new, shown):
    """Read as a scenario file's ``run.step`` and ``run.stop_time`` are (> 0, the step at most the stop time),
    the value as written. Before: a NaN stop time or an infinite step was read, and refused later without the
    file's name (``stop_time = nan s: must be finite and > 0``); a step of 0 or below was only refused when the
    archive ran at it (not with ``--step``, tests/test_ssp_checks.py)."""
    path = _archive(tmp_path, _ssd(old, new))
    with pytest.raises(ScenarioError) as info:
        experiment(path)
    where = f"{path}: {SSD_NAME}"
    assert str(info.value) == f"{where}: {shown.format(where=where)}"


def test_the_run_command_refuses_such_an_archive_naming_it(tmp_path, capsys):
    path = _archive(tmp_path, _ssd('value="25.0"', 'value="nan"'))
    out = tmp_path / "o"
    assert main(["run", str(path), "--out", str(out)]) == 2
    assert capsys.readouterr().err == (f"pig-transit run: error: {path}: {SSD_NAME}: pig_mass value = nan: "
                                       "must be finite\n")
    assert not out.exists()


def test_export_of_a_scenario_with_a_held_step_says_fixed_step_hosts_need_it(cache, tmp_path, capsys):
    """gas_surge steps at its 0.02 s held_step while the PIG is held: libcosim and ecos step at the archive's
    0.5 s only, so the export says which step they need; a scenario without a held step gets no note."""
    assert main(["export-ssp", "gas_surge", "--out", str(tmp_path / "gs.ssp")]) == 0
    err = capsys.readouterr().err
    assert (f"pig-transit export-ssp: note: gas_surge steps at run.held_step = 0.02 s while the PIG is held or in a "
            f"transient; `pig-transit run {tmp_path / 'gs.ssp'}` does too, but hosts that step at the archive's "
            "fixed step (OSP libcosim, ecos) do not: export with --step 0.02 for them") in err
    assert main(["export-ssp", "paper_water", "--out", str(tmp_path / "pw.ssp")]) == 0
    assert "note" not in capsys.readouterr().err
