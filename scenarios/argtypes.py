"""Argparse ``type`` callables for the command-line options of :mod:`.cli` and :mod:`.sweep_cli`,
:func:`refuse_ignored`, the refusal of options given together where one would be ignored, and
:func:`options_of`, how a refusal names the options of a parser or argument group (read from argparse)."""

from __future__ import annotations

import argparse
import os
import unicodedata
from pathlib import Path

from pig_model.checks import check_number, parse_number
from pig_model.tables import not_a_file

from .outputs import special_file

__all__ = ["count", "number", "file_out", "file_in", "metadata_text", "refuse_ignored", "options_of"]

ESCAPED_BYTES = range(0xDC80, 0xDD00)
"""The surrogates Python gives the bytes of a command line that are not UTF-8 (``surrogateescape``): U+DC80 to
U+DCFF for the bytes 0x80 to 0xFF."""


def number(option: str, unit: str = "", low: float | None = 0.0, low_open: bool = True, high: float | None = None,
           *, integer: bool = False):
    """An argparse ``type`` refusing a value that is not finite or out of range, naming option, value and range.

    The refusal shows the value as the user wrote it (``--step = 1e400 s``, not the ``inf`` it parses to; text
    that is no number quoted, ``--step = 'fast'``). With ``integer``, the value must be written as a whole number
    (``8``; ``8.0`` is refused as written) and is returned as an int (:func:`~pig_model.checks.check_number`).
    """
    def parse(text: str) -> float | int:
        value, written = parse_number(text, integer)
        return check_number(option, value, unit, low=low, high=high, low_open=low_open, integer=integer,
                            error=argparse.ArgumentTypeError, written=written)

    return parse


def count(option: str, high: int | None = None):
    """An argparse ``type`` for a whole number ``>= 1`` (and ``<= high``, if given) written as such
    (:func:`number` with ``integer``)."""
    return number(option, low=1, low_open=False, high=high, integer=True)


def file_out(option: str, suffix: str | None = None, what: str = ""):
    """An argparse ``type`` for a file to write, checked before any work: the path must not name a folder,
    and its nearest existing folder must be a folder this process may write in (the command creates the
    missing ones); with ``suffix``, its name must end in it, in any case (``what``: the kind of file, for
    the refusal: ``"an SSP archive"``)."""
    def parse(text: str) -> Path:
        path = Path(text)
        if path.is_dir():
            raise argparse.ArgumentTypeError(f"{option} {text}: is a folder, not a file; name the file to write")
        kind = special_file(path)
        if kind is not None:
            raise argparse.ArgumentTypeError(f"{option} {text}: is {kind}, not a file; name a file to write")
        base = next(p for p in path.absolute().parents if p.exists())
        if not base.is_dir():
            raise argparse.ArgumentTypeError(f"{option} {text}: a part of the path is a file, not a folder")
        if not os.access(base, os.W_OK | os.X_OK):
            raise argparse.ArgumentTypeError(f"{option} {text}: cannot write in {base} (permission denied)")
        if suffix is not None and not text.lower().endswith(suffix.lower()):
            named = path.with_suffix(suffix) if path.suffix else path.with_name(path.name + suffix)
            raise argparse.ArgumentTypeError(f"{option} {text}: the name of {what} must end in {suffix} (in any "
                                             f"case); give {option} {named}")
        return path

    return parse


def file_in(option: str, what: str):
    """An argparse ``type`` for a file to read: a regular file (:func:`~pig_model.tables.not_a_file`), else
    refused naming ``option``, the path, why not and what to give (``what``)."""
    def parse(text: str) -> Path:
        why = not_a_file(text)
        if why:
            raise argparse.ArgumentTypeError(f"{option} {text}: {why}; give {what}")
        return Path(text)

    return parse


def _unwritable(c: str) -> str | None:
    """What ``c`` is, if a line of a UTF-8 data file cannot hold it in a name: a control character (a line break
    ends the line; a tab or any other is no part of a name), or a surrogate (no UTF-8 text: a byte of the command
    line that was not, :data:`ESCAPED_BYTES`); else ``None``."""
    category = unicodedata.category(c)
    if category == "Cc":
        return f"holds the control character {c!r}"
    if category == "Cs":
        return f"holds the byte 0x{ord(c) - 0xDC00:02x}, not UTF-8" if ord(c) in ESCAPED_BYTES else f"holds {c!r}"
    return None


def metadata_text(option: str, line: str):
    """An argparse ``type`` for a name a command writes into a data file's ``line`` (``# medium: NAME``): not
    empty, no character :func:`_unwritable` refuses, no space at either end (the reader strips them), so the
    file reads back with the name as given. A refusal names ``option``, the value and what is allowed."""
    allowed = f"must be a name of printable characters without a space at either end, as {line!r} holds it"

    def parse(text: str) -> str:
        found = next(filter(None, map(_unwritable, text)), None)
        if found is None and (text != text.strip() or not text):
            found = "has a space at an end" if text else "is empty"
        if found is None:
            return text
        raise argparse.ArgumentTypeError(f"{option} = {text!r}: {found}; {allowed}")

    return parse


def _given(option: str, value) -> str:
    """How a refusal shows an option given: a flag by its name, a number as parsed (``--workers = 2``), anything
    else quoted as text (``--out = 'x'``, a path too)."""
    if value is True:
        return option
    shown = value if isinstance(value, (int, float)) else str(value)
    return f"{option} = {shown!r}"


def refuse_ignored(args: argparse.Namespace, dest: str, option: str, others: dict[str, str], does: str, *,
                   advice: str = "give one or the other", error: type[Exception] = ValueError) -> None:
    """Refuse any of ``others`` (argparse ``dest``: option) given with the option ``option`` (``dest``), which
    would ignore it: ``--out = 'x' with --no-plots: <does>, so --out would be ignored; <advice>``, ``advice``
    formatted with ``other``, the option refused. An option counts as given if it is neither ``None`` nor
    ``False`` (so those options default to ``None``).

    Raises
    ------
    ValueError
        (Or ``error``.) Naming both options, their values and why one would be ignored.
    """
    value = getattr(args, dest)
    if value is None or value is False:
        return
    for other_dest, other in others.items():
        given = getattr(args, other_dest)
        if given is not None and given is not False:
            raise error(f"{_given(other, given)} with {_given(option, value)}: {does}, so {other} would be "
                        f"ignored; {advice.format(other=other)}")


def options_of(container: argparse.ArgumentParser | argparse._ArgumentGroup) -> dict[str, str]:
    """How a refusal names each argument of a parser or an argument group, in the order they were added:
    argparse ``dest``: its first option string (``{"stop_time": "--stop-time"}``), or its ``dest`` if it is a
    positional (``{"scenario": "scenario"}``).

    Arguments whose default is ``argparse.SUPPRESS`` (``--help``) are left out: they are not in the parsed
    namespace, and run the command none. A group's arguments are its own (``_group_actions``), a parser's all of
    its groups' (``_actions``); argparse offers no public view of either.
    """
    actions = getattr(container, "_group_actions", None)
    actions = container._actions if actions is None else actions
    return {a.dest: a.option_strings[0] if a.option_strings else a.dest for a in actions
            if a.default is not argparse.SUPPRESS}
