"""Reading the small CSV tables of the project (profiles, schedules): comments out, rows in."""

from __future__ import annotations

import csv
from pathlib import Path

__all__ = ["read_rows"]


def read_rows(path: str | Path, error: type[Exception], what: str) -> list[list[str]]:
    """The CSV rows of ``path`` without blank and ``#`` comment lines.

    Raises
    ------
    error
        ``what`` and the path, if the file cannot be read as UTF-8 text.
    """
    try:
        lines = [ln for ln in Path(path).read_text(encoding="utf-8").splitlines()
                 if ln.strip() and not ln.startswith("#")]
    except (OSError, UnicodeDecodeError) as exc:
        raise error(f"{what} {str(path)!r}: cannot be read ({exc})") from None
    return list(csv.reader(lines))
