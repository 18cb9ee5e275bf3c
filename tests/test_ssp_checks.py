"""``pig-transit run FILE.ssp`` on archives edited or built elsewhere: a PIG whose ``pipe_length`` is not the
line's length is refused, and an FMU that cannot be instantiated (here: built from other code) is one error line
naming it. Before: the first ran on with the PIG's receiver off the line's end (the line took it at its end,
unseen); the second ended in fmpy's traceback ``Exception: Failed to instantiate model``.

A damaged fixed step or stop time is refused whatever ``--step`` or ``--stop-time`` give, as a scenario file's
``run.step`` and ``run.stop_time`` are. Before: ``nan`` was refused but ``0`` ran (``--step`` stood in for it)."""

import io
import zipfile
from pathlib import Path

import pytest

from pig_transit.cli import main
from pig_transit.config import load_scenario
from pig_transit.ssp import SSD_NAME, export_ssp

STEP, STOP = 'baseStepSize="1.0"', 'stopTime="20.0"'
"""The fixed step and stop time in the archive's SSD, as written."""
PIPE_LENGTH = '<ssv:Parameter name="pipe_length">\n                    <ssv:Real value="1000.0" />'
"""The PIG's pipe_length in paper_water's SSD: its 1 km line's length."""


def _rewritten(src: Path, dst: Path, edit) -> Path:
    """``src`` with each member's bytes passed through ``edit(name, data)``."""
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w", zipfile.ZIP_DEFLATED) as zout:
        for item in zin.infolist():
            zout.writestr(item, edit(item.filename, zin.read(item.filename)))
    return dst


@pytest.fixture(scope="module")
def archive(fmu_dir, tmp_path_factory):
    path = tmp_path_factory.mktemp("ssp") / "paper_water.ssp"
    return export_ssp(load_scenario("paper_water"), path, fmu_dir=fmu_dir, stop_time=20.0)


def test_a_pig_pipe_length_that_is_not_the_lines_length_is_refused(archive, tmp_path, capsys):
    def longer(name, data):
        if name != SSD_NAME:
            return data
        assert PIPE_LENGTH.encode() in data
        return data.replace(PIPE_LENGTH.encode(), PIPE_LENGTH.replace("1000.0", "1500.0").encode())

    edited = _rewritten(archive, tmp_path / "long.ssp", longer)
    assert main(["run", str(edited), "--out", str(tmp_path / "o"), "--quiet", "--no-plots"]) == 2
    assert capsys.readouterr().err == (
        f"pig-transit run: error: {edited}: {SSD_NAME}: the pig's pipe_length = 1500.0 m is not the line's length "
        "1000.0 m (line_length, from its profile): the PIG's receiver must be the line's end\n")
    assert not (tmp_path / "o").exists()


def test_an_fmu_built_from_other_code_is_one_error_line_naming_it(archive, tmp_path, capsys):
    def skewed(name, data):  # the line FMU's own copy of pig_model, one comment longer: other code
        if name != "resources/PipelineFlow.fmu":
            return data
        out = io.BytesIO()
        with zipfile.ZipFile(io.BytesIO(data)) as zin, zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as zout:
            for item in zin.infolist():
                body = zin.read(item.filename)
                zout.writestr(item, body + b"# other code\n" if item.filename.endswith("pig_model/__init__.py")
                              else body)
        return out.getvalue()

    edited = _rewritten(archive, tmp_path / "skewed.ssp", skewed)
    assert main(["run", str(edited), "--out", str(tmp_path / "o"), "--quiet", "--no-plots"]) == 2
    err = capsys.readouterr().err.splitlines()
    error = [line for line in err if line.startswith("pig-transit run: error: ")]
    assert len(error) == 1 and "Traceback" not in "\n".join(err), err
    assert error[0].startswith("pig-transit run: error: PipelineFlow (line) could not be instantiated: ")


@pytest.mark.parametrize(("written", "option", "shown"), [
    ('baseStepSize="nan"', ["--step", "0.5"], "FixedStepAlgorithm baseStepSize = nan s"),
    ('baseStepSize="0"', ["--step", "0.5"], "FixedStepAlgorithm baseStepSize = 0 s"),
    ('baseStepSize="1e400"', ["--step", "0.5"], "FixedStepAlgorithm baseStepSize = 1e400 s"),  # as written: not inf
    ('baseStepSize="30.0"', ["--stop-time", "60"], "FixedStepAlgorithm baseStepSize = 30.0 s"),  # above its stopTime
    ('stopTime="nan"', ["--stop-time", "10"], "DefaultExperiment stopTime = nan s"),
    ('stopTime="0"', ["--stop-time", "10"], "DefaultExperiment stopTime = 0 s"),
    ('stopTime="-20"', ["--step", "0.5", "--stop-time", "10"], "DefaultExperiment stopTime = -20 s"),
])
def test_a_damaged_step_or_stop_time_is_refused_though_an_option_overrides_it(archive, tmp_path, capsys, written,
                                                                             option, shown):
    old = STEP if written.startswith("baseStepSize") else STOP

    def damaged(name, data):
        if name != SSD_NAME:
            return data
        assert old.encode() in data
        return data.replace(old.encode(), written.encode())

    edited = _rewritten(archive, tmp_path / "damaged.ssp", damaged)
    where = f"{edited}: {SSD_NAME}"
    rule = ("must be finite and > 0.0 and <= the stop time 20.0 s "
            f"({where}: DefaultExperiment stopTime)" if old == STEP else "must be finite and > 0.0")
    assert main(["run", str(edited), *option, "--out", str(tmp_path / "o"), "--quiet", "--no-plots"]) == 2
    assert capsys.readouterr().err == f"pig-transit run: error: {where}: {shown}: {rule}\n"
    assert not (tmp_path / "o").exists()
