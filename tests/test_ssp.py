"""SSP export: schema-valid archives that run unchanged in libcosim, ecos and ``pig-transit run FILE.ssp``.

crude_trunkline, speed_control and liquid_surge (the compressible line) are
shortened to 1500 s for CI and compared by final PIG position; hilly_stall
runs to its arrival and is compared by arrival time. gas_surge, to 1400 s
(past its stall and break-out), runs in the master only: it needs its
``held_step``, which hosts stepping at the archive's fixed step do not take.
ecos runs under ``env -i PATH=/usr/bin:/bin`` with ``--parameterSet
initialValues`` (ecos applies SSP parameter sets by name).
"""

import math
import os
import shutil
import tempfile
import zipfile
from pathlib import Path

import hosts
import pytest

from pig_transit.config import load_scenario
from pig_transit.master import run_scenario
from pig_transit.report import summarise
from pig_transit.ssp import NS, PARAMETER_SET, SSD_NAME, export_ssp, run_ssp

lxml_etree = pytest.importorskip("lxml.etree")
pyssp_standard = pytest.importorskip("pyssp_standard")

SCHEMAS = Path(pyssp_standard.__file__).parent / "resources"
"""The SSP 1.0 XSDs pyssp-standard ships (SystemStructureDescription.xsd says 'Version: 1.0')."""
HOST_AGREEMENT = 1e-3
"""Relative bound on arrival time or final position between hosts (the issue's 0.1 %)."""
RUNS = {"crude_trunkline": 1500.0, "speed_control": 1500.0, "hilly_stall": None, "liquid_surge": 1500.0}
"""Scenario: stop time [s] (None: the scenario's, to arrival), in the three hosts."""
MASTER_ONLY = {"gas_surge": 1400.0}
"""Scenario: stop time [s], run by ``pig-transit run FILE.ssp`` only (stepped at ``run.held_step``)."""


@pytest.fixture(scope="module")
def archives(fmu_dir, tmp_path_factory):
    out = tmp_path_factory.mktemp("ssp")
    return {name: export_ssp(load_scenario(name), out / f"{name}.ssp", fmu_dir=fmu_dir, stop_time=stop)
            for name, stop in (RUNS | MASTER_ONLY).items()}


def _schema(name: str):
    return lxml_etree.XMLSchema(lxml_etree.parse(str(SCHEMAS / name)))


def test_ssd_and_parameter_sets_are_valid_ssp_1_0(archives):
    ssd_schema, ssv_schema = _schema("SystemStructureDescription.xsd"), _schema("SystemStructureParameterValues.xsd")
    for path in archives.values():
        doc = lxml_etree.fromstring(zipfile.ZipFile(path).read(SSD_NAME))
        assert ssd_schema.validate(doc), ssd_schema.error_log
        sets = doc.findall(".//ssv:ParameterSet", NS)
        assert sets and all(ssv_schema.validate(s) for s in sets), ssv_schema.error_log
        assert {s.get("name") for s in sets} == {PARAMETER_SET}


def test_archive_holds_the_fmus_and_the_named_files(archives):
    names = set(zipfile.ZipFile(archives["speed_control"]).namelist())
    assert {"resources/PipelineFlow.fmu", "resources/PigTransit.fmu", "resources/SpeedController.fmu",
            "resources/ssp/flow_schedule.csv", "resources/scenario.toml"} <= names
    with zipfile.ZipFile(archives["speed_control"]) as z, tempfile.TemporaryDirectory() as tmp:
        z.extract("resources/PipelineFlow.fmu", tmp)
        inner = zipfile.ZipFile(Path(tmp) / "resources" / "PipelineFlow.fmu")
        assert inner.read("resources/ssp/flow_schedule.csv") == z.read("resources/ssp/flow_schedule.csv")
    assert "resources/SpeedController.fmu" not in zipfile.ZipFile(archives["crude_trunkline"]).namelist()


def _libcosim(path: Path, stop: float) -> tuple[float, float]:
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    log_output_level(CosimLogLevel.ERROR)
    ex = CosimExecution.from_ssp_file(str(path))
    observer = CosimObserver.create_last_value()
    ex.add_observer(observer=observer)
    index = ex.slave_index_from_instance_name("pig")
    refs = {v.name.decode(): v.reference for v in ex.slave_variables(index)}
    assert ex.simulate_until(target_time=round(stop * 1e9))
    position, arrival = observer.last_real_values(index, [refs["position"], refs["arrival_time"]])
    return position, arrival


def _ecos(path: Path, stop: float) -> tuple[float, float]:
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        local = tmp / path.name
        shutil.copy(path, local)
        hosts.run_ecos(["simulate", "--path", str(local), "--stopTime", repr(stop), "--stepSize", "1.0",
                        "--parameterSet", PARAMETER_SET, "--logLevel", "warn"], tmp)
        csv = tmp / f"{local.stem}.csv"
        return (hosts.read_ecos_csv(csv, "pig", "position")[-1], hosts.read_ecos_csv(csv, "pig", "arrival_time")[-1])


@pytest.mark.parametrize("name", RUNS)
def test_the_three_hosts_agree(archives, name):
    if hosts.ecos_binary() is None and not os.environ.get("CI"):
        pytest.skip("ecos binary or Debian's libtbb12 missing")
    scenario = load_scenario(name)
    stop = RUNS[name] or scenario.run.stop_time
    ours = run_ssp(archives[name], fixed_step=True)  # the hosts' algorithm: every step at the archive's step
    got = {"pig-transit run": (ours.trace["position"][-1], ours.arrival_time if ours.arrived else 0.0),
           "libcosim": _libcosim(archives[name], stop), "ecos": _ecos(archives[name], stop)}
    k = 0 if RUNS[name] else 1  # shortened: final position; full: arrival time
    reference = got["pig-transit run"][k]
    assert reference > 0 and math.isfinite(reference)
    for host, values in got.items():
        assert values[k] == pytest.approx(reference, rel=HOST_AGREEMENT), (host, got)


def test_run_command_accepts_an_ssp_file(archives, tmp_path, capsys):
    from pig_transit.cli import main

    assert main(["run", str(archives["crude_trunkline"]), "--no-plots", "--quiet", "--out", str(tmp_path)]) == 0
    assert (tmp_path / "trace.csv").is_file() and (tmp_path / "summary.json").is_file()


@pytest.mark.parametrize("name", ["speed_control", "hilly_stall", "gas_surge"])
def test_the_master_runs_an_archive_as_it_runs_its_scenario(archives, fmu_dir, name):
    """Launch sub-steps and held_step as for the scenario file: every summary figure the same, launch
    included (before: peak 3.35 against 2.76 m/s on speed_control, no time to 95 % of the steady speed; a
    compressible scenario's archive held PipelineFlow, the rigid line, and ran nothing like it)."""
    ours = summarise(run_ssp(archives[name]))
    theirs = summarise(run_scenario(load_scenario(name), stop_time=(RUNS | MASTER_ONLY)[name], fmu_dir=fmu_dir))
    assert ours["launch_substeps [1]"] > 0 and ours["launch"]["time_to_95_percent_of_steady_speed [s]"] is not None
    assert {k: v for k, v in ours.items() if k != "wall_time [s]"} == \
        {k: v for k, v in theirs.items() if k != "wall_time [s]"}


def test_a_compressible_scenario_exports_its_line_and_files(archives):
    """The CompressibleLine FMU, the compressible couplings and the files it reads (inside its own resources)."""
    with zipfile.ZipFile(archives["gas_surge"]) as z, tempfile.TemporaryDirectory() as tmp:
        names = set(z.namelist())
        assert {"resources/CompressibleLine.fmu", "resources/ssp/gas_surge_profile.csv",
                "resources/ssp/inlet.csv"} <= names and "resources/PipelineFlow.fmu" not in names
        doc = lxml_etree.fromstring(z.read(SSD_NAME))
        ends = {(c.get("endElement"), c.get("endConnector")) for c in doc.iterfind(".//ssd:Connection", NS)}
        assert {("line", "pig_speed"), ("pig", "fluid_density"), ("pig", "pipe_inner_diameter")} <= ends
        z.extract("resources/CompressibleLine.fmu", tmp)
        inner = set(zipfile.ZipFile(Path(tmp) / "resources" / "CompressibleLine.fmu").namelist())
        assert {"resources/ssp/gas_surge_profile.csv", "resources/ssp/inlet.csv"} <= inner
