"""Edits of a bundled scenario's parsed tables for the loader's tests (one implementation for the test files)."""

import copy

from pig_transit.config import read_scenario_data


def edited(name: str, edits: dict) -> tuple:
    """``(path, data)`` of the bundled scenario ``name`` with ``edits`` (dotted key: value; ``None``: removed)."""
    path, data = read_scenario_data(name)
    for key, value in edits.items():
        *tables, last = key.split(".")
        table = data
        for part in tables:
            table = table.setdefault(part, {})
        if value is None:
            table.pop(last, None)
        else:
            table[last] = copy.deepcopy(value)  # a later edit must not change the caller's table
    return path, data
