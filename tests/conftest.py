"""Shared fixtures."""

import pytest

from pig_model import load_map


@pytest.fixture(scope="session")
def water():
    """The bundled water map (never reconfigured by tests; use .copy())."""
    return load_map("water")


@pytest.fixture(scope="session")
def crude():
    """The bundled crude-oil map."""
    return load_map("crude_oil")
