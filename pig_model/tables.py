"""The one reader of the project's CSV tables (force maps, profiles, schedules, published points).

A table is UTF-8 text (a leading byte-order mark, as some spreadsheets write, is
skipped): ``#`` lines are comments (a map keeps its metadata in them), blank
lines are skipped, then a header row of ``name [unit]`` labels, each column
once, and one row of as many fields per line.

Every file is checked before a byte is read: it must be a regular file (not
a directory, device or FIFO, which could hang or never end) of at most
:data:`MAX_FILE_BYTES`. Lines are streamed, so a reader holds only what it
keeps (:func:`value_batches` up to :data:`_BATCH` rows more; :func:`file_bytes`
holds the whole file, for a reader that compares it). Error messages name the
file, the line and the offending field, and quote a field only when it is a
value or a label of the ``name [unit]`` form, so they never echo a line of a
file that is not a table.
"""

from __future__ import annotations

import csv
import os
import re
import stat
from collections.abc import Iterator
from itertools import repeat
from pathlib import Path

from .checks import all_finite, check_number, parse_number

__all__ = ["MAX_FILE_BYTES", "table_lines", "file_bytes", "split_fields", "parse_label", "read_header", "read_number",
           "read_rows", "read_columns", "value_batches", "row_values", "row_name", "ParsedFiles", "not_a_file"]

MAX_FILE_BYTES = 50 * 1024 * 1024
"""Size cap of every data file [bytes]: 50 MiB, about 500,000 map nodes or a profile point every 0.2 m
over 1,000 km. A larger file is refused before it is read."""

_LABEL = re.compile(r"^\s*([A-Za-z_][A-Za-z0-9_]*)\s*(?:\[([^\]]*)\])?\s*$")
_SHOWN = 32
"""Longest field [characters] a message quotes."""


def _open_checked(path: Path, error: type[Exception], what: str, binary: bool = False):
    """Open ``path`` for reading (as UTF-8 text, or ``binary``) if it is a regular file within the cap,
    without blocking on a FIFO."""
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    except OSError as exc:
        raise error(f"{what} {path}: cannot be read ({exc.strerror})") from None
    info = os.fstat(fd)
    if not stat.S_ISREG(info.st_mode):
        os.close(fd)
        raise error(f"{what} {path}: not a regular file (a directory, device or pipe is refused)")
    if info.st_size > MAX_FILE_BYTES:
        os.close(fd)
        raise error(f"{what} {path}: {info.st_size} bytes; data files are capped at {MAX_FILE_BYTES} "
                    "bytes (pig_model.tables.MAX_FILE_BYTES)")
    return os.fdopen(fd, "rb") if binary else os.fdopen(fd, encoding="utf-8-sig", newline="")


def not_a_file(path: str | Path) -> str | None:
    """Why ``path`` is no data file to read: ``"no such file"``, ``"a directory, not a file"`` or ``"not a regular
    file (a device or pipe)"``; None for a regular file (which may still be unreadable: see :func:`table_lines`)."""
    path = Path(path)
    if path.is_file():
        return None
    if path.is_dir():
        return "a directory, not a file"
    return "not a regular file (a device or pipe)" if path.exists() else "no such file"


def file_bytes(path: str | Path, error: type[Exception], what: str) -> bytes:
    """The bytes of ``path``, with the checks of :func:`table_lines` but for UTF-8 (whole, not streamed).

    Raises
    ------
    error
        ``what`` and the path, if the file is not a regular file or exceeds the cap.
    """
    path = Path(path)
    with _open_checked(path, error, what, binary=True) as f:
        raw = f.read(MAX_FILE_BYTES + 1)
    if len(raw) > MAX_FILE_BYTES:
        raise error(f"{what} {path}: grew beyond the cap of {MAX_FILE_BYTES} bytes while read")
    return raw


class ParsedFiles:
    """What a parser made of files, kept by the files' bytes, so that a file read again is not parsed again.

    The master and each FMU in one process read the same profile and map, from their own copies (an FMU
    from its resources): the result is a function of the bytes alone, so it is shared whatever the path, and
    a file rewritten in place, whatever its size and time stamps, is parsed afresh. Callers share the
    result: it must be immutable, or handed out as a copy.

    Parameters
    ----------
    parse : callable
        ``parse(path)``: the result for the file ``path``; raises ``error`` for a bad file.
    error : exception class
        The parser's error, which :func:`file_bytes` raises too.
    what : str
        What the file is, for :func:`file_bytes`'s messages (e.g. ``"map file"``).
    keep : int
        At most this many files' results are kept; all are dropped when one more comes.
    """

    def __init__(self, parse, error: type[Exception], what: str, keep: int):
        self.parse, self.error, self.what, self.keep = parse, error, what, keep
        self.kept: dict[bytes, object] = {}

    def __call__(self, path: Path):
        """``parse(path)``, or what it gave for a file of the same bytes; kept only if the file's bytes are
        the same after the parse as before it. A file :func:`file_bytes` refuses is left to ``parse``."""
        raw = self._bytes(path)
        if raw is not None and raw in self.kept:
            return self.kept[raw]
        result = self.parse(path)
        if raw is not None and self._bytes(path) == raw:
            if len(self.kept) >= self.keep:
                self.kept.clear()
            self.kept[raw] = result
        return result

    def _bytes(self, path: Path) -> bytes | None:
        try:
            return file_bytes(path, self.error, self.what)
        except self.error:
            return None


def table_lines(path: str | Path, error: type[Exception], what: str) -> Iterator[tuple[int, str]]:
    """``(line number, text)`` of every non-blank line of ``path``, comments included, streamed (a leading UTF-8
    byte-order mark skipped).

    Raises
    ------
    error
        ``what`` and the path, if the file is not a regular file, exceeds the
        cap, or cannot be read as UTF-8 text.
    """
    path = Path(path)
    with _open_checked(path, error, what) as f:
        size = 0
        lineno = 0
        try:
            for lineno, line in enumerate(f, 1):
                size += len(line)
                if size > MAX_FILE_BYTES:
                    raise error(f"{what} {path}: grew beyond the cap of {MAX_FILE_BYTES} bytes while read")
                text = line.rstrip("\r\n")
                if text.strip():
                    yield lineno, text
        except UnicodeDecodeError:
            raise error(f"{what} {path}: cannot be read as UTF-8 text (after line {lineno})") from None


def split_fields(text: str) -> list[str]:
    """The CSV fields of one line (quoted fields allowed)."""
    return text.split(",") if '"' not in text else next(csv.reader([text]))


def parse_label(label: str) -> tuple[str, str | None] | None:
    """``(name, unit)`` of a ``name [unit]`` label (unit ``None`` without brackets), or ``None``."""
    m = _LABEL.match(label)
    return (m.group(1), m.group(2)) if m else None


def _shown(field: str) -> str:
    """``field`` quoted for a message, cut to :data:`_SHOWN` characters."""
    return repr(field) if len(field) <= _SHOWN else repr(field[:_SHOWN]) + "..."


def read_header(fields: list[str], columns: dict[str, str], required, error: type[Exception],
                where: str) -> dict[str, int]:
    """Map each column name of a header row to its field index, checking names and units.

    Parameters
    ----------
    fields : list of str
        The header row.
    columns : dict
        Known column names and their units.
    required : iterable of str
        Names that must be present.
    error : exception class
        Raised, with ``where`` (file and line) and the offending field (a column named twice: both fields).
    """
    known = ", ".join(f"{c} [{u}]" for c, u in columns.items())
    cols: dict[str, int] = {}
    for k, label in enumerate(fields):
        parsed = parse_label(label)
        if parsed is None or parsed[0] not in columns:
            shown = f" {label.strip()!r}" if parsed and parsed[1] is not None and len(label) <= _SHOWN else ""
            raise error(f"{where}: unknown column{shown} (field {k + 1}); known: {known}")
        name, unit = parsed
        if unit != columns[name]:
            has = "no unit" if unit is None else f"unit {unit!r}"
            raise error(f"{where}: column {label.strip()!r} must be '{name} [{columns[name]}]' (it has {has})")
        if name in cols:
            raise error(f"{where}: column '{name} [{unit}]' named twice (fields {cols[name] + 1} and {k + 1}); "
                        "each column once")
        cols[name] = k
    for name in required:
        if name not in cols:
            raise error(f"{where}: missing column '{name} [{columns[name]}]'")
    return cols


def read_number(field: str, name: str, unit: str, error: type[Exception], where: str, **bounds) -> float:
    """``field`` as a float, checked by :func:`pig_model.checks.check_number` (``bounds``: low, high, low_open).

    Every value of a table is read here, so a value that is not finite (``inf``, ``nan``, ``1e999``, which
    parses to ``inf``) is refused here, and every refusal shows the field as written in the file
    (``elevation = 1e999 m: must be finite``, not ``= inf m``): no table takes a value that is not finite.

    Raises
    ------
    error
        ``"<where>: <name> [<unit>] = '<field>' is not a number"`` or the range message, the field as written.
    """
    value, text = parse_number(field.strip())
    if not text:
        raise error(f"{where}: {name} [{unit}] = {_shown(value)} is not a number")
    try:
        return check_number(name, value, unit, **bounds, written=text)
    except ValueError as exc:
        raise error(f"{where}: {exc}") from None


def read_rows(path: str | Path, error: type[Exception], what: str) -> list[list[str]]:
    """The CSV rows of ``path`` without blank and ``#`` comment lines (see :func:`table_lines`)."""
    return [split_fields(text) for _, text in table_lines(path, error, what) if not text.startswith("#")]


def read_columns(path: str | Path, columns: dict[str, str], required, error: type[Exception],
                 what: str, with_lines: bool = False):
    """The numeric columns of a ``name [unit]`` table: ``{name: values}`` for each column present.

    ``columns`` maps the known names to their units, ``required`` names those that must be there
    (see :func:`read_header`). Rows are read by :func:`value_batches`: a batch with any row that is
    not clean is read row by row by :func:`row_values`, each field by :func:`read_number`: the same
    floats either way, and the same first error. With ``with_lines``, returns ``(columns, lines)``:
    ``lines`` the file line of each data row, for the messages of checks made after the reading
    (:func:`row_name`).

    Raises
    ------
    error
        ``what``, the file and line, for an empty file, a bad header, a row of another width than the header
        (:func:`_data_row`) or a bad value.
    """
    lines = table_lines(path, error, what)
    cols = None
    for lineno, text in lines:
        if not text.startswith("#"):
            cols = read_header(split_fields(text), columns, required, error, f"{what} {path}, line {lineno}")
            break
    if cols is None:
        raise error(f"{what} {path}: empty")
    width = len(cols)  # the header's fields: read_header refuses a column named twice
    flat: list[float] = []  # the rows one after the other, each in the order of cols
    at: list[int] = []  # their file lines
    for batch, values in value_batches(lines, cols):
        if values is None:
            values = [v for lineno, text in batch
                      for v in _data_row(split_fields(text), cols, columns, error, f"{what} {path}, line {lineno}")]
        flat += values
        if with_lines:
            at += [lineno for lineno, _ in batch]
    data = {c: flat[j::width] for j, c in enumerate(cols)}
    return (data, tuple(at)) if with_lines else data


def _data_row(fields: list[str], cols: dict[str, int], columns: dict[str, str], error: type[Exception],
              where: str) -> list[float]:
    """:func:`row_values` of a data row of :func:`read_columns`, refusing a row wider than the header: its extra
    fields would be dropped unseen (``0,1,5`` under ``time [s],flow_rate [m3/s]``, a decimal comma, read as
    1.0). A short row is named by its first missing column."""
    if len(fields) > len(cols):
        raise error(f"{where}: {len(fields)} fields, header has {len(cols)}")
    return row_values(fields, cols, columns, error, where)


def row_name(k: int, lines: tuple = (), noun: str = "row") -> str:
    """How a message names row ``k`` (from 0) of a table: ``"line N"``, its file line, where ``lines`` has
    them (:func:`read_columns` ``with_lines``), else ``"<noun> <k + 1>"`` (a table given in code)."""
    return f"line {lines[k]}" if lines else f"{noun} {k + 1}"


_BATCH = 1024
"""Data rows [1] :func:`value_batches` reads at once."""


def value_batches(lines: Iterator[tuple[int, str]], cols: dict[str, int], on_comment=None
                  ) -> Iterator[tuple[list[tuple[int, str]], list[float] | None]]:
    """The data rows of ``lines`` (the rest of a table after its header) as ``(batch, values)``.

    Parameters
    ----------
    lines : iterator of (int, str)
        :func:`table_lines` of the table, past its header row.
    cols : dict
        The header's columns, name -> field index (:func:`read_header`, which gives them as the header's
        fields in order, each column once: a row as wide as the header has ``len(cols)`` fields). Columns
        not so (a mapping made otherwise) send every row to :func:`row_values`.
    on_comment : callable, optional
        ``on_comment(line number, text)`` takes each ``#`` line, after the rows before it are yielded.

    Yields
    ------
    batch : list of (int, str)
        Up to :data:`_BATCH` rows, ``(line number, text)``.
    values : list of float or None
        Every field of the batch as a float, row after row, if every row is clean (:func:`_clean_values`;
        only where the columns are the header's fields in order), else ``None``: read those rows with
        :func:`row_values`, which gives the first error.
    """
    plain = list(cols.values()) == list(range(len(cols)))
    for batch in _data_batches(lines, on_comment):
        yield batch, (_clean_values([text for _, text in batch], len(cols)) if plain else None)


def _data_batches(lines: Iterator[tuple[int, str]], on_comment=None) -> Iterator[list[tuple[int, str]]]:
    """The non-comment ``(line number, text)`` of ``lines`` in lists of up to :data:`_BATCH` (comments to
    ``on_comment``, see :func:`value_batches`).

    If reading a line fails (the file grew beyond the cap, or is not UTF-8), the lines before it are
    yielded first and the error raised after them, as a row-by-row reader would meet them.
    """
    batch: list[tuple[int, str]] = []
    try:
        for item in lines:
            if item[1][0] != "#":  # table_lines yields no empty line
                batch.append(item)
                if len(batch) == _BATCH:
                    yield batch
                    batch = []
            elif on_comment is not None:
                if batch:
                    yield batch
                    batch = []
                on_comment(*item)
    except Exception:
        if batch:
            yield batch
        raise
    if batch:
        yield batch


def _clean_values(texts: list[str], width: int) -> list[float] | None:
    """Every field of the rows ``texts`` as a float, row after row, or ``None`` unless all rows are clean.

    Clean: ``width`` fields to a row, split at every comma, each a finite float to ``float`` (which
    refuses a quote): then each value is the float :func:`read_number` gives for the field.
    """
    if set(map(str.count, texts, repeat(","))) != {width - 1}:
        return None
    try:
        values = list(map(float, ",".join(texts).split(",")))  # float refuses a quoted field
    except ValueError:
        return None
    return values if all_finite(values) else None


def row_values(fields: list[str], cols: dict[str, int], columns: dict[str, str], error: type[Exception],
               where: str, width: int | None = None) -> list[float]:
    """The values of one data row in the order of ``cols``, each read by :func:`read_number`.

    Parameters
    ----------
    fields : list of str
        The row's fields (:func:`split_fields`).
    cols : dict
        Column name -> field index (:func:`read_header`).
    columns : dict
        Column name -> unit, for the messages.
    error : exception class
        Raised, with ``where`` (file and line).
    where : str
        The file and line, for the messages.
    width : int, optional
        The number of fields a row must have (the header's).

    Returns
    -------
    list of float
        The values, in the order of ``cols``.

    Raises
    ------
    error
        ``"<where>: <n> fields, header has <width>"`` for a row of another width, ``"<where>: <n> fields,
        no <name> [<unit>]"`` for a short row, or :func:`read_number`'s message.
    """
    if width is not None and len(fields) != width:
        raise error(f"{where}: {len(fields)} fields, header has {width}")
    values = []
    for c, k in cols.items():
        if k >= len(fields):
            raise error(f"{where}: {len(fields)} fields, no {c} [{columns[c]}]")
        values.append(read_number(fields[k], c, columns[c], error, where))
    return values
