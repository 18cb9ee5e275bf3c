"""Reading and writing force-map CSV files.

Format (version 1)
------------------
UTF-8 text. Metadata lines first, each ``# key [unit]: value`` (unit in
brackets where the value has one); other ``#`` lines are comments. Then a
header row and one row per grid node, ordered by bypass diameter, then by
slip velocity, both ascending, covering the full rectilinear grid:

=============================  ========  =========================================
column                         required  meaning
=============================  ========  =========================================
``bypass_diameter [m]``        yes       bypass-hole diameter ``d``
``slip_velocity [m/s]``        yes       ``w = U - v``, fluid velocity relative to the PIG
``driving_force [N]``          yes       ``F_drive``, sign of ``w``, zero at ``w = 0``
``seal_pressure_force [N]``    yes       ``N1``, pressure-induced seal normal force, ``>= 0``
``friction_force [N]``         no        ``mu (N1 + N2)`` at the reference ``mu``, ``N2``;
                                         checked against them when present
=============================  ========  =========================================

Metadata keys: ``medium``, ``reference_density [kg/m3]`` and
``pipe_diameter [m]`` are required; ``friction_coefficient [1]``,
``seal_contact_force [N]``, ``seal_force_exponent [1]`` and ``source`` are
optional (defaults 0.5, 4.8e4 N, 1). Keeping ``N1`` rather than only ``f``
lets a user rebuild ``f`` for another ``N2`` or ``mu``.
"""

from __future__ import annotations

import csv
import math
import re
from importlib import resources
from pathlib import Path

import numpy as np

from .forcemap import ForceMap, MapFormatError, MapMetadata

__all__ = ["read_map", "write_map", "format_map", "load_map", "BUNDLED_MAPS", "bundled_map_path",
           "COLUMNS"]

COLUMNS = {
    "bypass_diameter": "m",
    "slip_velocity": "m/s",
    "driving_force": "N",
    "seal_pressure_force": "N",
    "friction_force": "N",
}
REQUIRED = ("bypass_diameter", "slip_velocity", "driving_force", "seal_pressure_force")
META = {  # key: (unit, type, required)
    "medium": ("", str, True),
    "reference_density": ("kg/m3", float, True),
    "pipe_diameter": ("m", float, True),
    "seal_force_exponent": ("1", float, False),
    "friction_coefficient": ("1", float, False),
    "seal_contact_force": ("N", float, False),
    "source": ("", str, False),
}
BUNDLED_MAPS = ("water", "crude_oil")
_NAME_UNIT = re.compile(r"^\s*([A-Za-z_][A-Za-z0-9_]*)\s*(?:\[([^\]]*)\])?\s*$")


def bundled_map_path(name: str, data_dir: str | Path | None = None) -> Path:
    """Path of the bundled map ``name`` (``water`` or ``crude_oil``) in ``data_dir`` (default: the package's)."""
    folder = Path(data_dir) if data_dir is not None else Path(str(resources.files("pig_model") / "data"))
    return folder / f"{name}.csv"


def load_map(name_or_path: str | Path, data_dir: str | Path | None = None, **conditions) -> ForceMap:
    """Load a bundled map by name or a user map by path.

    Parameters
    ----------
    name_or_path : str or Path
        ``"water"``, ``"crude_oil"`` or the path of a map CSV file.
    data_dir : str or Path, optional
        Folder of the bundled maps; default ``pig_model/data``. An FMU passes
        its own ``resources/pig_model/data``.
    **conditions
        ``density`` [kg/m3], ``friction_coefficient`` [1],
        ``seal_contact_force`` [N]; see :meth:`ForceMap.configure`.

    Raises
    ------
    MapFormatError
        If the name is neither bundled nor an existing file, or the file is
        malformed.
    """
    key = str(name_or_path)
    if key in BUNDLED_MAPS:
        path = bundled_map_path(key, data_dir)
    else:
        path = Path(key)
        if not path.is_file():
            raise MapFormatError(
                f"force_map {key!r}: not a bundled map ({', '.join(BUNDLED_MAPS)}) "
                "and no such file"
            )
    return read_map(path, **conditions)


def _split(label: str, where: str) -> tuple[str, str | None]:
    m = _NAME_UNIT.match(label)
    if not m:
        raise MapFormatError(f"{where}: cannot read name [unit] from {label!r}")
    return m.group(1), m.group(2)


def read_map(path: str | Path, **conditions) -> ForceMap:
    """Read a force-map CSV file (format above) into a :class:`ForceMap`.

    Raises
    ------
    MapFormatError
        Naming the file and the offending key, column, row or value.
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise MapFormatError(f"map file {path}: cannot be read ({exc})") from None
    meta: dict = {}
    body = []
    for lineno, line in enumerate(text.splitlines(), 1):
        if line.startswith("#"):
            if ":" in line:
                label, value = line[1:].split(":", 1)
                m = _NAME_UNIT.match(label)
                if m and m.group(1) in META:
                    _read_meta(path, lineno, m.group(1), m.group(2), value.strip(), meta)
            continue
        if line.strip():
            body.append((lineno, line))
    for key, (_, _, required) in META.items():
        if required and key not in meta:
            raise MapFormatError(f"map file {path}: missing metadata line '# {key}"
                                 f"{' [' + META[key][0] + ']' if META[key][0] else ''}: ...'")
    if not body:
        raise MapFormatError(f"map file {path}: no header row and no data")
    rows = list(csv.reader([ln for _, ln in body]))
    header = rows[0]
    cols: dict[str, int] = {}
    for k, label in enumerate(header):
        name, unit = _split(label, f"map file {path}, header")
        if name not in COLUMNS:
            raise MapFormatError(f"map file {path}: unknown column {label.strip()!r}; "
                                 f"known: {', '.join(f'{c} [{u}]' for c, u in COLUMNS.items())}")
        if unit != COLUMNS[name]:
            raise MapFormatError(f"map file {path}: column {label.strip()!r} has unit {unit!r}; "
                                 f"expected '{name} [{COLUMNS[name]}]'")
        cols[name] = k
    for name in REQUIRED:
        if name not in cols:
            raise MapFormatError(f"map file {path}: missing column '{name} [{COLUMNS[name]}]'")
    data = []
    for (lineno, _), row in zip(body[1:], rows[1:], strict=True):
        if len(row) != len(header):
            raise MapFormatError(f"map file {path}, line {lineno}: {len(row)} fields, "
                                 f"header has {len(header)}")
        vals = {}
        for name, k in cols.items():
            try:
                vals[name] = float(row[k])
            except ValueError:
                raise MapFormatError(f"map file {path}, line {lineno}: {name} [{COLUMNS[name]}] = "
                                     f"{row[k]!r} is not a number") from None
            if not math.isfinite(vals[name]):
                raise MapFormatError(f"map file {path}, line {lineno}: {name} [{COLUMNS[name]}] = "
                                     f"{row[k]!r}; NaN and inf are not allowed")
        data.append((lineno, vals))
    d_axis, w_axis = _grid(path, data)
    nd, nw = len(d_axis), len(w_axis)
    F = np.array([v["driving_force"] for _, v in data]).reshape(nd, nw)
    N1 = np.array([v["seal_pressure_force"] for _, v in data]).reshape(nd, nw)
    metadata = MapMetadata(**meta)
    try:
        fmap = ForceMap(d_axis, w_axis, F, N1, metadata)
    except MapFormatError as exc:
        raise MapFormatError(f"map file {path}: {exc}") from None
    if "friction_force" in cols:
        mu, n2 = metadata.friction_coefficient, metadata.seal_contact_force
        for lineno, v in data:
            expect = mu * (v["seal_pressure_force"] + n2)
            if abs(v["friction_force"] - expect) > 1e-6 * expect:
                raise MapFormatError(
                    f"map file {path}, line {lineno}: friction_force [N] = {v['friction_force']!r} "
                    f"differs from friction_coefficient * (seal_pressure_force + "
                    f"seal_contact_force) = {expect!r}"
                )
    return fmap.configure(**conditions) if conditions else fmap


def _read_meta(path, lineno, key, unit, value, meta) -> None:
    want_unit, typ, _ = META[key]
    if want_unit and unit != want_unit:
        raise MapFormatError(f"map file {path}, line {lineno}: metadata {key} has unit {unit!r}; "
                             f"expected '# {key} [{want_unit}]: ...'")
    if typ is float:
        try:
            meta[key] = float(value)
        except ValueError:
            raise MapFormatError(f"map file {path}, line {lineno}: metadata {key} = {value!r} "
                                 "is not a number") from None
    else:
        meta[key] = value


def _grid(path, data):
    """Check row order and completeness; return the d and w axes."""
    if len(data) < 4:
        raise MapFormatError(f"map file {path}: {len(data)} data rows; a grid needs at least 2 x 2")
    d_axis: list[float] = []
    blocks: list[list[float]] = []
    prev = None
    for lineno, v in data:
        d, w = v["bypass_diameter"], v["slip_velocity"]
        if prev is not None:
            if (d, w) == prev:
                raise MapFormatError(f"map file {path}, line {lineno}: duplicate node "
                                     f"bypass_diameter={d!r} m, slip_velocity={w!r} m/s")
            if d < prev[0] or (d == prev[0] and w < prev[1]):
                raise MapFormatError(
                    f"map file {path}, line {lineno}: rows not sorted ascending by "
                    f"bypass_diameter [m], then slip_velocity [m/s]: ({d!r}, {w!r}) follows {prev!r}"
                )
        if not d_axis or d != d_axis[-1]:
            d_axis.append(d)
            blocks.append([])
        blocks[-1].append(w)
        prev = (d, w)
    for d, ws in zip(d_axis, blocks, strict=True):
        if ws != blocks[0]:
            raise MapFormatError(f"map file {path}: not a rectilinear grid: the slip_velocity "
                                 f"nodes at bypass_diameter={d!r} m differ from those at "
                                 f"{d_axis[0]!r} m")
    return np.array(d_axis), np.array(blocks[0])


def format_map(fmap: ForceMap, comments: tuple[str, ...] = ()) -> str:
    """The CSV text of ``fmap`` at its reference conditions, deterministic to the byte."""
    m = fmap.metadata
    lines = [f"# {c}" for c in comments]
    lines += [
        "# pig-transit force map, format 1 (see pig_model/mapio.py)",
        f"# source: {m.source}",
        f"# medium: {m.medium}",
        f"# reference_density [kg/m3]: {m.reference_density!r}",
        f"# pipe_diameter [m]: {m.pipe_diameter!r}",
        f"# seal_force_exponent [1]: {m.seal_force_exponent!r}",
        f"# friction_coefficient [1]: {m.friction_coefficient!r}",
        f"# seal_contact_force [N]: {m.seal_contact_force!r}",
        ",".join(f"{c} [{u}]" for c, u in COLUMNS.items()),
    ]
    mu, n2 = m.friction_coefficient, m.seal_contact_force
    for i, d in enumerate(fmap.d):
        for j, w in enumerate(fmap.w):
            F = fmap.driving_force_table[i, j]
            N1 = fmap.seal_force_table[i, j]
            lines.append(f"{d:.4f},{w:.4f},{F:.9e},{N1:.9e},{mu * (N1 + n2):.9e}")
    return "\n".join(lines) + "\n"


def write_map(fmap: ForceMap, path: str | Path, comments: tuple[str, ...] = ()) -> Path:
    """Write ``fmap`` to ``path`` in the format above; returns the path."""
    path = Path(path)
    path.write_text(format_map(fmap, comments), encoding="utf-8")
    return path
