"""Argparse ``type`` callables for the command-line options of :mod:`.cli` and :mod:`.sweep_cli`."""

from __future__ import annotations

import argparse
import os
from pathlib import Path

from pig_model.checks import check_number, read_number

__all__ = ["count", "number", "file_out"]


def number(option: str, unit: str = "", low: float | None = 0.0, low_open: bool = True, high: float | None = None,
           *, integer: bool = False):
    """An argparse ``type`` refusing a value that is not finite or out of range, naming option, value and range.

    The refusal shows the value as the user wrote it (``--step = 1e400 s``, not the ``inf`` it parses to; text
    that is no number quoted, ``--step = 'fast'``). With ``integer``, the value must be written as a whole number
    (``8``; ``8.0`` is refused as written) and is returned as an int (:func:`~pig_model.checks.check_number`).
    """
    def parse(text: str) -> float | int:
        value, written = read_number(text, integer)
        return check_number(option, value, unit, low=low, high=high, low_open=low_open, integer=integer,
                            error=argparse.ArgumentTypeError, written=written)

    return parse


def count(option: str, high: int | None = None):
    """An argparse ``type`` for a whole number ``>= 1`` (and ``<= high``, if given) written as such
    (:func:`number` with ``integer``)."""
    return number(option, low=1, low_open=False, high=high, integer=True)


def file_out(option: str):
    """An argparse ``type`` for a file to write, checked before any work: the path must not name a folder,
    and its nearest existing folder must be a folder this process may write in (the command creates the
    missing ones)."""
    def parse(text: str) -> Path:
        path = Path(text)
        if path.is_dir():
            raise argparse.ArgumentTypeError(f"{option} {text}: is a folder, not a file; name the file to write")
        base = next(p for p in path.absolute().parents if p.exists())
        if not base.is_dir():
            raise argparse.ArgumentTypeError(f"{option} {text}: a part of the path is a file, not a folder")
        if not os.access(base, os.W_OK | os.X_OK):
            raise argparse.ArgumentTypeError(f"{option} {text}: cannot write in {base} (permission denied)")
        return path

    return parse
