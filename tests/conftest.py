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


@pytest.fixture(scope="session")
def fmu_dir(tmp_path_factory):
    """The FMUs built once per test session by build_fmu.py."""
    from pig_transit_fmu import build

    out = tmp_path_factory.mktemp("fmus")
    for name in build.FMUS:
        build.build(name, out)
    return out


@pytest.fixture(scope="session")
def pig_fmu(fmu_dir):
    """Path of the built PigTransit.fmu."""
    return fmu_dir / "PigTransit.fmu"


@pytest.fixture(scope="session")
def line_fmu(fmu_dir):
    """Path of the built PipelineFlow.fmu."""
    return fmu_dir / "PipelineFlow.fmu"


@pytest.fixture(scope="session")
def controller_fmu(fmu_dir):
    """Path of the built SpeedController.fmu."""
    return fmu_dir / "SpeedController.fmu"


_EXIT_STATUS = [0]


def pytest_sessionfinish(session, exitstatus):
    _EXIT_STATUS[0] = int(exitstatus)


@pytest.hookimpl(trylast=True)
def pytest_unconfigure(config):
    """Leave with pytest's status, skipping the interpreter's teardown.

    Every co-simulation extracts its FMUs afresh, so one test session loads many distinct pythonfmu
    libraries; pythonfmu's native teardown can then corrupt the heap at exit ("corrupted double-linked
    list", PythonFMU issue #228, open upstream; bench/common.finish does the same). The results are
    reported by then; tests/test_loader.py checks the normal teardown of a host that loads them 20 times.
    """
    import os
    import sys

    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(_EXIT_STATUS[0])
