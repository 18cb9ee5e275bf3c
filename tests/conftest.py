"""Shared fixtures; and Ctrl-C's default handling for the suite, however it was started."""

import shutil
import signal

import pytest

from pig_model import load_map

if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
    # Started as a background job of a shell without job control (``sh -c '... &'``, some CI launchers), the
    # suite inherits SIGINT ignored, and so does every command it starts; pig-transit then rightly keeps ignoring
    # it (``interrupts.terminable`` takes over only Python's default), and the tests of what Ctrl-C does fail.
    # They test a command started from a terminal: give the suite, and the commands it starts, Python's default.
    signal.signal(signal.SIGINT, signal.default_int_handler)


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


@pytest.fixture
def cache(tmp_path, fmu_dir, monkeypatch):
    """A PIG_TRANSIT_CACHE already holding the session's FMUs under this source digest."""
    from pig_transit_fmu.build import source_digest

    root = tmp_path / "cache"
    shutil.copytree(fmu_dir, root / f"fmus-{source_digest()}")
    monkeypatch.setenv("PIG_TRANSIT_CACHE", str(root))
    return root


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


_PRINT_LOGGER = []
"""fmpy's printing logger as a ctypes callback that lives for the session (see below)."""


@pytest.fixture(autouse=True)
def _fmpy_logger_proxy_alive():
    """After each test, point fmpy's native logger proxy back at a logger that stays alive.

    The proxy (``fmpy/logging``, FMPy 0.3.32) keeps the last logger given to
    ``simulate_fmu(logger=...)`` in one static pointer, which fmpy's default callbacks
    (``FMU2Slave.instantiate()`` without callbacks, ``simulate_fmu`` without a logger) then call.
    Once that ``simulate_fmu`` has returned its callback is freed, so the next message through the
    default callbacks jumps into freed memory: SIGSEGV or SIGILL, depending on what is there, in 3
    of 3 runs of a wrong GUID or a logged refusal after one such call. Tests pass their own callbacks
    where they expect messages; this keeps any other test from dying of the order it runs in.
    """
    yield
    import sys

    if "fmpy.fmi2" not in sys.modules:
        return
    from ctypes import byref

    from fmpy.fmi1 import printLogMessage
    from fmpy.fmi2 import fmi2CallbackFunctions, fmi2CallbackLoggerTYPE
    from fmpy.logging import addLoggerProxy

    if not _PRINT_LOGGER:
        _PRINT_LOGGER.append(fmi2CallbackLoggerTYPE(printLogMessage))
    callbacks = fmi2CallbackFunctions()
    callbacks.logger = _PRINT_LOGGER[0]
    addLoggerProxy(byref(callbacks))  # the proxy takes this logger as the one it calls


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
