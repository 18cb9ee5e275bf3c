"""Reading and writing force-map CSV files.

Format (version 1)
------------------
UTF-8 text. Metadata lines first, each ``# key [unit]: value`` (unit in
brackets where the value has one; one among the rows is read too, and a key
given twice takes the later value); other ``#`` lines are comments. Then a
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

from array import array
from importlib import resources
from pathlib import Path

import numpy as np

from .forcemap import ForceMap, MapFormatError, MapMetadata
from .tables import (
    ParsedFiles,
    not_a_file,
    parse_label,
    read_header,
    read_number,
    row_values,
    split_fields,
    table_lines,
    value_batches,
)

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
        # a copy: its own conditions and caches, on the parsed map's read-only tables and kinks (tuples)
        return _parsed_maps(bundled_map_path(key, data_dir)).copy(**conditions)
    else:
        path = Path(key)
        why = not_a_file(path)
        if why:
            raise MapFormatError(
                f"force_map {key!r}: not a bundled map ({', '.join(BUNDLED_MAPS)}) "
                f"and {why}"
            )
    return read_map(path, **conditions)


FRICTION_COLUMN_TOLERANCE = 1e-6
"""Largest relative difference [1] between a map's ``friction_force`` column and ``mu (N1 + N2)`` from its
other columns and metadata (a hand-written map may round it)."""


def read_map(path: str | Path, **conditions) -> ForceMap:
    """Read a force-map CSV file (format above) into a :class:`ForceMap`.

    The file is streamed through :func:`pig_model.tables.table_lines` (a
    regular file of at most ``MAX_FILE_BYTES``) and its rows read in batches
    by :func:`pig_model.tables.value_batches`; the values are kept in flat
    arrays, so memory grows in proportion to the map, not to the text.

    Raises
    ------
    MapFormatError
        Naming the file and the offending key, column, line or value.
    """
    path = Path(path)
    meta: dict = {}
    lines = table_lines(path, MapFormatError, "map file")
    cols = None
    for lineno, text in lines:
        if text.startswith("#"):
            _read_meta(path, lineno, text, meta)
        else:
            header = split_fields(text)
            cols = read_header(header, COLUMNS, REQUIRED, MapFormatError, f"map file {path}, line {lineno}")
            values, grid = _read_nodes(path, lines, cols, len(header), meta)
            break
    for key, (unit, _, required) in META.items():
        if required and key not in meta:
            raise MapFormatError(f"map file {path}: missing metadata line '# {key}"
                                 f"{' [' + unit + ']' if unit else ''}: ...'")
    if cols is None:
        raise MapFormatError(f"map file {path}: no header row and no data")
    d_axis, w_axis = grid.axes()
    shape = (len(d_axis), len(w_axis))
    F = np.frombuffer(values["driving_force"]).reshape(shape)
    N1 = np.frombuffer(values["seal_pressure_force"]).reshape(shape)
    metadata = MapMetadata(**meta)
    try:
        fmap = ForceMap(d_axis, w_axis, F, N1, metadata)
    except MapFormatError as exc:
        where = "" if exc.node is None else f", line {grid.lines[exc.node[0] * shape[1] + exc.node[1]]}"
        raise MapFormatError(f"map file {path}{where}: {exc}") from None
    if "friction_force" in values:
        _check_friction(path, np.frombuffer(values["friction_force"]), N1.ravel(), metadata, grid.lines)
    return fmap.configure(**conditions) if conditions else fmap


def _read_nodes(path: Path, lines, cols: dict[str, int], width: int, meta: dict):
    """``(values, grid)``: the map's data rows after its header, ``{column: array}`` and their :class:`_Grid`.

    Each node is checked in the order of the rows; in a batch with a row that is not clean, each row's
    values are read (:func:`~pig_model.tables.row_values`) before its node is checked, so the first error
    is the first in the file either way. Metadata lines among the rows go to ``meta``.
    """
    values = {name: array("d") for name in cols}
    grid = _Grid(path)
    n, jd, jw = len(cols), list(cols).index("bypass_diameter"), list(cols).index("slip_velocity")
    for batch, flat in value_batches(lines, cols, lambda lineno, text: _read_meta(path, lineno, text, meta)):
        if flat is None:
            for lineno, text in batch:
                row = row_values(split_fields(text), cols, COLUMNS, MapFormatError, f"map file {path}, line {lineno}",
                                 width)
                for name, v in zip(cols, row, strict=True):
                    values[name].append(v)
                grid.add(lineno, row[jd], row[jw])
        else:
            for j, name in enumerate(cols):
                values[name].extend(flat[j::n])
            for (lineno, _), d, w in zip(batch, flat[jd::n], flat[jw::n], strict=True):
                grid.add(lineno, d, w)
    return values, grid


_parsed_maps = ParsedFiles(read_map, MapFormatError, "map file", keep=2 * len(BUNDLED_MAPS))
"""Bundled maps parsed in this process, by their bytes: the master's and each FMU's copy of a map (in its
resources) are parsed once between them, a sweep's worker parses each once, and a changed file again. Room
for two versions of each bundled map (an FMU built from other data beside the installed package's), each
kept as its file's bytes (the size of ``pig_model/data/*.csv``)."""


def _check_friction(path, friction, N1, m: MapMetadata, lines) -> None:
    """Raise unless the ``friction_force`` column is ``mu (N1 + N2)`` within :data:`FRICTION_COLUMN_TOLERANCE`."""
    expect = m.friction_coefficient * (N1 + m.seal_contact_force)
    bad = np.flatnonzero(np.abs(friction - expect) > FRICTION_COLUMN_TOLERANCE * expect)
    if bad.size:
        k = int(bad[0])
        raise MapFormatError(
            f"map file {path}, line {lines[k]}: friction_force [N] = {float(friction[k])!r} differs from "
            f"friction_coefficient * (seal_pressure_force + seal_contact_force) = {float(expect[k])!r}"
        )


def _read_meta(path, lineno, text, meta) -> None:
    """Read a ``# key [unit]: value`` metadata line into ``meta``; other comments are ignored."""
    label, colon, value = text[1:].partition(":")
    parsed = parse_label(label) if colon else None
    if parsed is None or parsed[0] not in META:
        return
    key, unit = parsed
    want_unit, typ, _ = META[key]
    where = f"map file {path}, line {lineno}"
    if want_unit and unit != want_unit:
        raise MapFormatError(f"{where}: metadata {key} has unit {unit!r}; expected '# {key} [{want_unit}]: ...'")
    value = value.strip()
    meta[key] = read_number(value, f"metadata {key}", want_unit, MapFormatError, where) if typ is float else value


class _Grid:
    """Row order and completeness of a map's nodes, checked as the rows stream in."""

    def __init__(self, path: Path):
        self.path = path
        self.d_axis = array("d")
        self.w_axis = array("d")
        self.lines = array("q")  # line number of each node
        self.k = 0  # nodes so far at the current diameter
        self.prev: tuple[float, float] | None = None

    def add(self, lineno: int, d: float, w: float) -> None:
        """Take the node ``(d [m], w [m/s])`` of line ``lineno``."""
        prev = self.prev
        if prev is not None and (d, w) == prev:
            raise MapFormatError(f"{self._at(lineno)}: duplicate node bypass_diameter={d!r} m, "
                                 f"slip_velocity={w!r} m/s")
        if prev is not None and (d < prev[0] or (d == prev[0] and w < prev[1])):
            raise MapFormatError(f"{self._at(lineno)}: rows not sorted ascending by bypass_diameter [m], then "
                                 f"slip_velocity [m/s]: ({d!r}, {w!r}) follows {prev!r}")
        if prev is None or d != prev[0]:
            self._block_done(lineno)
            self.d_axis.append(d)
            self.k = 0
        if len(self.d_axis) == 1:
            self.w_axis.append(w)
        elif self.k >= len(self.w_axis) or self.w_axis[self.k] != w:
            self._not_rectilinear(lineno, d)
        self.k += 1
        self.lines.append(lineno)
        self.prev = (d, w)

    def _at(self, lineno: int) -> str:
        return f"map file {self.path}, line {lineno}"

    def _block_done(self, lineno: int) -> None:
        if self.d_axis and self.k != len(self.w_axis):
            self._not_rectilinear(lineno, self.d_axis[-1])

    def _not_rectilinear(self, lineno: int, d: float):
        raise MapFormatError(f"{self._at(lineno)}: not a rectilinear grid: the slip_velocity nodes at "
                             f"bypass_diameter={d!r} m differ from those at {self.d_axis[0]!r} m")

    def axes(self) -> tuple[np.ndarray, np.ndarray]:
        """The ``d`` and ``w`` axes, once every row is in."""
        n = len(self.lines)
        if n < 4:
            raise MapFormatError(f"map file {self.path}: {n} data rows; a grid needs at least 2 x 2")
        self._block_done(self.lines[-1])
        return np.array(self.d_axis), np.array(self.w_axis)


def format_map(fmap: ForceMap, comments: tuple[str, ...] = ()) -> str:
    """The CSV text of ``fmap`` at its reference conditions, deterministic to the byte.

    Every number is written as the shortest text that reads back as the same
    double (``repr``), so :func:`read_map` of the text gives the map exactly.
    """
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
    w_axis = fmap.w.tolist()
    for d, F_row, N1_row in zip(fmap.d.tolist(), fmap.driving_force_table.tolist(),
                                fmap.seal_force_table.tolist(), strict=True):
        for w, F, N1 in zip(w_axis, F_row, N1_row, strict=True):
            lines.append(f"{d!r},{w!r},{F!r},{N1!r},{mu * (N1 + n2)!r}")
    return "\n".join(lines) + "\n"


def write_map(fmap: ForceMap, path: str | Path, comments: tuple[str, ...] = ()) -> Path:
    """Write ``fmap`` to ``path`` in the format above; returns the path."""
    path = Path(path)
    path.write_text(format_map(fmap, comments), encoding="utf-8")
    return path
