"""A transit scenario as an SSP 1.0 archive (System Structure and Parameterization), and back.

``export_ssp`` writes ``FILE.ssp``, a zip holding

* ``SystemStructure.ssd``: one ``ssd:Component`` per FMU (``line``, ``pig``
  and, with a controller, ``ctrl``), every coupling of
  :func:`pig_transit.master.couplings` as an ``ssd:Connection``, the start
  values the master would set as inline ``ssv:ParameterSet`` bindings, and a
  ``DefaultExperiment`` with the stop time and, in OSP's annotation
  (``com.opensimulationplatform``), the fixed step;
* ``resources/<model>.fmu``: the FMUs, each self-sufficient (its loader);
* ``resources/ssp/<file>``: the profile, schedule and map files the
  parameters name (a scenario's inline schedule written as CSV). The same
  files travel inside the FMU that reads them, as ``resources/ssp/<file>``,
  and the parameter names them relative to it (``ssp/<file>``), so any host
  finds them without a working directory;
* ``resources/scenario.toml``: the scenario file, for the report of
  ``pig-transit run FILE.ssp`` (name, speed window, derived columns).

``run_ssp`` runs such an archive in the master: FMUs, start values and
couplings all come from the SSD, and the master steps it as it steps the
scenario itself (:func:`pig_transit.master.run_scenario`): the first step
split into launch sub-steps while the PIG launches, and the scenario's
``run.held_step`` while the PIG is held or in a transient. So ``pig-transit
run FILE.ssp`` gives the run of the scenario the archive was exported from,
and its step check compares runs of the archive with runs of the archive.
``fixed_step=True`` steps only at the archive's fixed step, as OSP libcosim
and ecos do (for comparing hosts). The run's scenario is named after the
archive file (``speed_control.ssp``: ``speed_control``).

A file that is not a zip, or lacks the SSD or the scenario file, is refused
with a :class:`~pig_transit.config.ScenarioError` naming it. :func:`is_archive`
tells an archive from a scenario file: by its name (``.ssp``, any case) or,
whatever its name (``x.zip``), by the zip signature it starts with.
"""

from __future__ import annotations

import dataclasses
import os
import shutil
import stat
import tempfile
import time as _time
import zipfile
from pathlib import Path
from xml.etree import ElementTree as ET

from pig_model.checks import check_number, parse_number

from . import master
from .config import BUNDLED_SCENARIOS, Scenario, ScenarioError, check_run_times, read_scenario_data, scenario_from_data
from .outputs import atomic_file

__all__ = ["export_ssp", "run_ssp", "read_ssd", "experiment", "archive_scenario", "is_archive", "SSD_NAME",
           "SCENARIO_NAME", "NS", "SUFFIX", "ZIP_SIGNATURES"]

SUFFIX = ".ssp"
"""The name ending of an SSP archive (SSP 1.0's file extension), matched in any case (``SC.SSP``)."""
ZIP_SIGNATURES = (b"PK\x03\x04", b"PK\x05\x06")
"""The first bytes of a zip file: a local file header, or the end record of an empty zip (APPNOTE 4.3.7, 4.3.16)."""

SSD_NAME = "SystemStructure.ssd"
SCENARIO_NAME = "resources/scenario.toml"
"""The scenario file inside an archive, for the report of ``pig-transit run FILE.ssp``."""
NS = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
      "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
      "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
      "osp": "http://opensimulationplatform.com/SSP/OSPAnnotations"}
"""XML namespaces; libcosim reads the prefixes literally (``ssd:``, ``ssv:``, ``osp:``)."""
MODELS = {"line": "PipelineFlow", "pig": "PigTransit", "ctrl": "SpeedController"}
"""SSD component (the master's instance name): FMU model; on a compressible line ``line`` is CompressibleLine
(:data:`pig_transit.master.LINE_FMUS`, :func:`models`)."""
PARAMETER_SET = "initialValues"
"""Name of every component's inline parameter set: ecos applies a set by name (``--parameterSet``) across components."""
FILE_PARAMETERS = {"line": ("profile", "flow_schedule", "inlet_schedule", "valve_schedule"),
                   "pig": ("force_map", "friction_table")}
"""String parameters that may name a file (a bundled name is left as it is)."""
ARCHIVED_FILES = {("pipeline", "profile"): ("line", ("profile",)), ("pig", "map"): ("pig", ("force_map",)),
                  ("pipeline", "flow_schedule", "file"): ("line", ("flow_schedule", "inlet_schedule"))}
"""The scenario keys that may name a file, and the start values ``(component, parameters)`` that may name the
file's copy in the archive (``ssp/<name>``, in ``resources/``; a schedule is PipelineFlow's ``flow_schedule``,
CompressibleLine's ``inlet_schedule``): the archive's scenario is read with these."""

for _prefix, _uri in NS.items():
    ET.register_namespace(_prefix, _uri)


def _q(tag: str) -> str:
    prefix, name = tag.split(":")
    return f"{{{NS[prefix]}}}{name}"


def models(scenario: Scenario, components) -> dict[str, str]:
    """The FMU model of each of the SSD ``components`` of ``scenario`` (its line's by ``pipeline.model``)."""
    return {inst: master.LINE_FMUS[scenario.pipeline.model] if inst == "line" else MODELS[inst]
            for inst in components}


def system_values(scenario: Scenario, fmu_dir: Path, tmp: Path) -> dict[str, dict]:
    """The start values of every FMU of ``scenario``, as the master sets them (the line is run to get its flow)."""
    messages: list = []
    model, line_values = master.line_start(scenario, tmp)
    line = master._Slave(fmu_dir / f"{model}.fmu", "line", messages, tmp / "line")
    try:
        values = {"line": line_values}
        line.start(values["line"], model)
        names = ("fluid_velocity_at_pig", "inclination_at_pig", "line_length")
        u0, a0, length = line.fmu.getReal([line.vars[k].valueReference for k in names])
    finally:
        line.close()
    d0, v0 = master._launch(scenario, u0, a0)
    values["pig"] = master._pig_values(scenario, length, u0, a0, d0, v0, tmp)
    if scenario.pig.controller is not None:
        values["ctrl"] = master.controller_values(scenario, v0)
    return values


def _bundle_files(values: dict[str, dict]) -> dict[str, Path]:
    """Replace file paths among the parameters by ``ssp/<name>``; returns ``{archive name: file}``."""
    files = {}
    for inst, keys in FILE_PARAMETERS.items():
        for key in keys:
            value = values.get(inst, {}).get(key)
            if value and Path(value).is_file():
                name = f"ssp/{Path(value).name}"
                files[name] = Path(value)
                values[inst][key] = name
    return files


def _component(system_elements, inst: str, model: str, values: dict, links: tuple) -> None:
    comp = ET.SubElement(system_elements, _q("ssd:Component"), name=inst, source=f"resources/{model}.fmu",
                         type="application/x-fmu-sharedlibrary")
    connectors = ET.SubElement(comp, _q("ssd:Connectors"))
    for dst, src in links:
        for end, kind in ((dst, "input"), (src, "output")):
            owner, var = end.split(".")
            if owner == inst:
                ET.SubElement(ET.SubElement(connectors, _q("ssd:Connector"), name=var, kind=kind), _q("ssc:Real"))
    binding = ET.SubElement(ET.SubElement(comp, _q("ssd:ParameterBindings")), _q("ssd:ParameterBinding"))
    pset = ET.SubElement(ET.SubElement(binding, _q("ssd:ParameterValues")), _q("ssv:ParameterSet"),
                         version="1.0", name=PARAMETER_SET)
    params = ET.SubElement(pset, _q("ssv:Parameters"))
    for key, value in values.items():
        p = ET.SubElement(params, _q("ssv:Parameter"), name=key)
        if isinstance(value, str):
            ET.SubElement(p, _q("ssv:String"), value=value)
        else:
            ET.SubElement(p, _q("ssv:Real"), value=repr(float(value)))


def system_structure(scenario: Scenario, values: dict[str, dict], step: float, stop_time: float) -> bytes:
    """The ``SystemStructure.ssd`` of a scenario with start ``values`` per component."""
    compressible = scenario.pipeline.model == "compressible"
    links = tuple(c for c in master.couplings("ctrl" in values, compressible) if not c[1].startswith("master."))
    root = ET.Element(_q("ssd:SystemStructureDescription"), version="1.0", name=scenario.name,
                      generationTool="pig-transit export-ssp")
    system = ET.SubElement(root, _q("ssd:System"), name=scenario.name, description=scenario.description or "")
    elements = ET.SubElement(system, _q("ssd:Elements"))
    for inst, model in models(scenario, values).items():
        _component(elements, inst, model, values[inst], links)
    connections = ET.SubElement(system, _q("ssd:Connections"))
    for dst, src in links:
        (se, sc), (ee, ec) = src.split("."), dst.split(".")
        ET.SubElement(connections, _q("ssd:Connection"), startElement=se, startConnector=sc, endElement=ee,
                      endConnector=ec)
    exp = ET.SubElement(root, _q("ssd:DefaultExperiment"), startTime="0.0", stopTime=repr(float(stop_time)))
    note = ET.SubElement(ET.SubElement(exp, _q("ssd:Annotations")), _q("ssc:Annotation"),
                         type="com.opensimulationplatform")
    ET.SubElement(ET.SubElement(note, _q("osp:Algorithm")), _q("osp:FixedStepAlgorithm"),
                  baseStepSize=repr(float(step)))
    ET.indent(root)
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True)


def _write_fmu(src: Path, dst: zipfile.ZipFile, name: str, files: dict[str, Path]) -> None:
    """Copy the FMU ``src`` into the archive as ``name``, adding ``files`` to its resources."""
    with tempfile.TemporaryDirectory() as tmp:
        copy = Path(tmp) / src.name
        shutil.copy(src, copy)
        if files:
            with zipfile.ZipFile(copy, "a", zipfile.ZIP_DEFLATED) as z:
                for arc, path in files.items():
                    z.write(path, f"resources/{arc}")
        dst.write(copy, name)


def export_ssp(scenario: Scenario, out: Path, *, fmu_dir: Path | None = None, step: float | None = None,
               stop_time: float | None = None, time_names: tuple = master.RUN_TIME_NAMES,
               out_option: str = "out") -> Path:
    """Write ``scenario`` as the SSP archive ``out`` (written atomically) and return its path.

    ``step`` and ``stop_time`` [s] default (``None``) to the scenario's; they are checked as
    :func:`pig_transit.master.run_scenario` checks them, a refusal naming them by ``time_names``.
    The folders of ``out`` are created; a file that cannot be written there is refused before any work, as
    :func:`~pig_transit.outputs.atomic_file` refuses it: an :class:`~pig_transit.outputs.OutputFileError`
    naming ``out_option`` (how the caller named it: ``--out`` for the command), ``out`` and the OS's reason.
    """
    h, t_stop = master.checked_times(scenario, step, stop_time, time_names)
    if fmu_dir is None:
        from pig_transit_fmu.build import ensure_built

        fmu_dir = ensure_built()
    out = Path(out)
    with (tempfile.TemporaryDirectory(prefix="pig-transit-ssp-") as tmp,
          atomic_file(out, "wb", option=out_option) as fh):
        tmp = Path(tmp)
        values = system_values(scenario, Path(fmu_dir), tmp)
        files = _bundle_files(values)
        with zipfile.ZipFile(fh, "w", zipfile.ZIP_DEFLATED) as z:
            z.writestr(SSD_NAME, system_structure(scenario, values, h, t_stop))
            for inst, model in models(scenario, values).items():
                mine = {a: p for a, p in files.items() if a in values[inst].values()}
                _write_fmu(Path(fmu_dir) / f"{model}.fmu", z, f"resources/{model}.fmu", mine)
            for arc, path in files.items():
                z.write(path, f"resources/{arc}")
            z.write(scenario.path, SCENARIO_NAME)
    return out


def read_ssd(text: bytes, where: str = SSD_NAME) -> tuple[dict, tuple, float, float]:
    """``({component: (source, start values)}, couplings, step [s], stop time [s])`` of an SSD.

    Parameters
    ----------
    text : bytes
        The ``SystemStructure.ssd`` document.
    where : str
        How errors name the document (default ``SystemStructure.ssd``).

    Raises
    ------
    ScenarioError
        If the SSD is not XML, or lacks a component, the fixed step or the stop time, or a Real value is not a
        finite number, or the step or the stop time is not one ``> 0``, the step at most the stop time
        (:func:`_times`).
    """
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise ScenarioError(f"{where}: not a valid SSD (XML: {exc})") from exc
    comps = {}
    for c in root.iterfind("ssd:System/ssd:Elements/ssd:Component", NS):
        values = {}
        for p in c.iterfind(".//ssv:Parameter", NS):
            real, string = p.find("ssv:Real", NS), p.find("ssv:String", NS)
            if real is None and string is None:
                raise ScenarioError(f"{where}: parameter {p.get('name')!r} has neither a Real nor a String value")
            values[p.get("name")] = _real(where, p, real) if real is not None else string.get("value")
        comps[c.get("name")] = (c.get("source"), values)
    links = tuple((f"{c.get('endElement')}.{c.get('endConnector')}",
                   f"{c.get('startElement')}.{c.get('startConnector')}")
                  for c in root.iterfind("ssd:System/ssd:Connections/ssd:Connection", NS))
    exp = root.find("ssd:DefaultExperiment", NS)
    algo = root.find(".//osp:FixedStepAlgorithm", NS)
    if (set(comps) - set(MODELS) or not {"line", "pig"} <= set(comps) or exp is None or algo is None
            or algo.get("baseStepSize") is None or exp.get("stopTime") is None):
        raise ScenarioError(f"{where}: needs components line and pig (and optionally ctrl), a DefaultExperiment "
                            f"stopTime and an osp:FixedStepAlgorithm baseStepSize; got components {sorted(comps)}")
    return (comps, links, *_times(where, algo, exp))


def _times(where: str, algo, exp) -> tuple[float, float]:
    """``(step [s], stop time [s])`` of the SSD ``where``: its ``FixedStepAlgorithm baseStepSize`` and
    ``DefaultExperiment stopTime``, each ``> 0`` and the step at most the stop time (as a scenario file's
    ``run.step`` and ``run.stop_time``: :func:`~pig_transit.config.check_run_times`).

    An archive whose own times are not is refused even if the run gives its own (``--step``, ``--stop-time``),
    as a scenario file's are: the archive is damaged, and every other host runs it at these.
    """
    (step, step_text), (stop, stop_text) = parse_number(algo.get("baseStepSize")), parse_number(exp.get("stopTime"))
    return check_run_times(step, stop, (_field(where, algo, "baseStepSize"), _field(where, exp, "stopTime")),
                           (step_text, stop_text))


def _field(where: str, owner, attribute: str) -> str:
    """How a refusal names ``owner``'s ``attribute`` in the SSD ``where``: ``<where>: <name> <attribute>``, the
    name the parameter's, or the element's tag (``FixedStepAlgorithm baseStepSize``)."""
    return f"{where}: {owner.get('name') or owner.tag.split('}')[-1]} {attribute}"


def _real(where: str, owner, element) -> float:
    """The number in ``element``'s ``value``; one that is missing, not a number or not finite is refused by
    :func:`~pig_model.checks.check_number`, naming it by :func:`_field` (``where`` the file, ``owner`` the
    parameter) and showing it as written (``1e999``, not ``inf``)."""
    value, written = parse_number(element.get("value"))
    return check_number(_field(where, owner, "value"), value, error=ScenarioError, written=written)


def is_archive(name_or_path: str | Path) -> bool:
    """Whether ``pig-transit run`` reads ``name_or_path`` as an SSP archive rather than a scenario: a name ending
    in :data:`SUFFIX` in any case (a missing one then refused as an archive), or a regular file, not a bundled
    scenario's name, that starts with a zip signature (:data:`ZIP_SIGNATURES`) whatever its name: an archive
    renamed ``x.zip`` is run, and a zip that is no SSP archive is refused saying so (:func:`archive_scenario`),
    not read as TOML. A FIFO or device is not opened (not an archive: the scenario loader refuses it)."""
    key = str(name_or_path)
    if key.lower().endswith(SUFFIX):
        return True
    if key in BUNDLED_SCENARIOS:
        return False
    try:
        fd = os.open(key, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    except OSError:
        return False  # no such file, or unreadable: the scenario loader says which
    with os.fdopen(fd, "rb") as fh:
        return stat.S_ISREG(os.fstat(fh.fileno()).st_mode) and fh.read(4) in ZIP_SIGNATURES


def _archive(path: Path) -> zipfile.ZipFile:
    """The SSP archive ``path`` opened; a file that is not a zip is refused naming it."""
    try:
        return zipfile.ZipFile(path)
    except zipfile.BadZipFile as exc:
        raise ScenarioError(f"{path}: not a valid SSP archive (zip): {exc}") from exc
    except OSError as exc:
        raise ScenarioError(f"{path}: cannot read the SSP archive ({exc.strerror or exc})") from exc


def _member(archive: zipfile.ZipFile, path: Path, name: str) -> bytes:
    try:
        return archive.read(name)
    except KeyError as exc:
        raise ScenarioError(f"{path}: not a valid SSP archive of pig-transit: no {name} in it") from exc
    except (zipfile.BadZipFile, OSError) as exc:  # a damaged member (CRC, truncated)
        raise ScenarioError(f"{path}: not a valid SSP archive (zip): {name}: {exc}") from exc


def _named(scenario: Scenario, path: Path) -> Scenario:
    """``scenario`` named after the archive file ``path`` (its stem), as the command's messages and folder."""
    return dataclasses.replace(scenario, name=Path(path).stem)


def experiment(path: Path) -> tuple[float, float]:
    """``(step [s], stop time [s])`` of the SSP archive ``path``."""
    with _archive(path) as z:
        return read_ssd(_member(z, path, SSD_NAME), f"{path}: {SSD_NAME}")[2:]


def archive_scenario(path: Path, folder: Path) -> Scenario:
    """The scenario an SSP archive carries (``resources/scenario.toml``), named after the archive file, with
    the archive extracted into ``folder``: the files it names are the archive's copies there (see
    :data:`ARCHIVED_FILES`), valid while ``folder`` is.

    The archive is checked first (a zip holding a valid SSD and the scenario file).

    Raises
    ------
    ScenarioError
        Naming the archive, if it is not a zip, lacks the SSD or the scenario file, or either is invalid.
    """
    comps = _extracted(Path(path), Path(folder))[0]
    return _scenario_in(Path(folder), comps, Path(path))


def _extracted(path: Path, folder: Path) -> tuple:
    """Check the archive ``path`` and extract it into ``folder``; :func:`read_ssd` of its SSD."""
    with _archive(path) as z:
        ssd = read_ssd(_member(z, path, SSD_NAME), f"{path}: {SSD_NAME}")
        _member(z, path, SCENARIO_NAME)
        try:
            z.extractall(folder)
        except (zipfile.BadZipFile, OSError) as exc:
            raise ScenarioError(f"{path}: not a valid SSP archive (zip): {exc}") from exc
    return ssd


def _scenario_in(folder: Path, comps: dict, path: Path) -> Scenario:
    """The scenario of the archive ``path`` extracted into ``folder``: its own file, with each file it names
    replaced by the archive's copy (a relative path would otherwise be looked for beside the extracted
    ``scenario.toml``, an absolute one on this machine)."""
    toml, data = read_scenario_data(folder / SCENARIO_NAME)
    for keys, (inst, parameters) in ARCHIVED_FILES.items():
        table = data
        for key in keys[:-1]:
            table = table.get(key) if isinstance(table, dict) else None
        given = comps.get(inst, (None, {}))[1]
        copy = next((given[p] for p in parameters if isinstance(given.get(p), str)), None)
        if isinstance(table, dict) and isinstance(table.get(keys[-1]), str) and isinstance(copy, str) \
                and copy.startswith("ssp/"):
            table[keys[-1]] = str(folder / "resources" / copy)
    return _named(scenario_from_data(toml, data), path)


def run_ssp(path: Path, *, step: float | None = None, stop_time: float | None = None, progress=None,
            fixed_step: bool = False, time_names: tuple = master.RUN_TIME_NAMES) -> master.TransitResult:
    """Run the SSP archive ``path`` in the master (its FMUs, start values and couplings).

    Parameters
    ----------
    path : Path
        The ``.ssp`` file.
    step, stop_time : float, optional
        Communication step and stop time [s]; default (``None``) the archive's.
    progress : callable, optional
        ``progress(time [s], position [m])`` after every step.
    fixed_step : bool
        False (default): stepped as the master steps the scenario (launch sub-steps, ``run.held_step``);
        True: every step at ``step``, as OSP libcosim and ecos step the archive.
    time_names : (str, str)
        How a refusal of ``step`` and ``stop_time`` names them (as :func:`pig_transit.master.run_scenario`'s).

    Raises
    ------
    ScenarioError
        For a file that is not a valid archive, or a step or stop time out of range (the archive's own named
        as its SSD's ``FixedStepAlgorithm baseStepSize`` and ``DefaultExperiment stopTime``, and refused even
        where ``step`` or ``stop_time`` is given: :func:`read_ssd`).
    """
    path = Path(path)
    wall0 = _time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="pig-transit-ssp-run-") as tmp:
        tmp = Path(tmp)
        comps, links, h, t_stop = _extracted(path, tmp / "ssp")
        scenario = _scenario_in(tmp / "ssp", comps, path)
        own = tuple(zip((h, t_stop), archive_time_names(path), strict=True))
        h, t_stop = master.checked_times(scenario, step, stop_time, time_names, own)
        result = _cosimulate(scenario, comps, links, h, t_stop, tmp, progress, fixed_step, f"{path}: {SSD_NAME}")
    result.wall_time = _time.perf_counter() - wall0
    return result


def archive_time_names(path) -> tuple[str, str]:
    """How a refusal names the step and stop time of the SSP archive ``path``: its SSD's fields."""
    where = f"{path}: {SSD_NAME}"
    return f"{where}: FixedStepAlgorithm baseStepSize", f"{where}: DefaultExperiment stopTime"


def _cosimulate(scenario, comps, links, h, t_stop, tmp: Path, progress, fixed_step: bool,
                where: str) -> master.TransitResult:
    """Run the archive's components ``comps`` coupled by ``links`` (:func:`read_ssd`; extracted into ``tmp/ssp``)
    by the master's runner (:func:`pig_transit.master._run_system`): each FMU started with the archive's start
    values, in the SSD's order, the PIG's ``pipe_length`` checked against the line's length (:func:`_check_length`,
    ``where`` the archive's SSD for its message); the result's launch facts are the PIG's start values."""
    messages: list = []
    pig = comps["pig"][1]
    v_steady = master.launch_steady_speed(scenario, pig["fluid_velocity"], pig["inclination"],
                                          master.launch_bias(scenario, pig["bypass_diameter"]))

    def start(slaves: dict) -> master._Started:
        for inst, (source, values) in comps.items():
            slaves[inst] = master._Slave(tmp / "ssp" / source, inst, messages, tmp / inst)
            slaves[inst].start(values, Path(source).stem)
        _check_length(slaves.get("line"), pig["pipe_length"], where)
        return master._Started(links, pig["pipe_length"], pig["bypass_diameter"], pig["initial_speed"], v_steady)

    return master._run_system(scenario, h, t_stop, start, messages, progress, fixed_step=fixed_step)


def _check_length(line, pipe_length: float, where: str) -> None:
    """Refuse an archive whose PIG's ``pipe_length`` [m] is not its line's ``line_length`` [m] (``line`` the
    started line instance, ``None``: no line): the PIG would stop at a receiver that is not the line's end, or
    run on past it (the line then takes it at its end). ``pig-transit export-ssp`` writes them equal."""
    if line is None:
        return
    (length,) = line.fmu.getReal([line.vars["line_length"].valueReference])
    if pipe_length != length:
        raise ScenarioError(f"{where}: the pig's pipe_length = {pipe_length!r} m is not the line's length "
                            f"{length!r} m (line_length, from its profile): the PIG's receiver must be the line's end")
