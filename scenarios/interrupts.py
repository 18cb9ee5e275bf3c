"""Stopping a command: Ctrl-C (SIGINT) and SIGTERM take one path, held back from the FMUs' code.

* :func:`terminable` (the command line's, around a command): SIGTERM, what
  ``kill``, CI timeouts and job schedulers send, raises :class:`Interrupted`,
  a ``KeyboardInterrupt``, as Ctrl-C raises one. Every ``except
  KeyboardInterrupt`` of the commands is then the path of both: the output
  folder stays marked ``INCOMPLETE``, a sweep keeps its table of the runs
  done, and the command exits with :func:`exit_status` (128 + the signal
  number: 130 for SIGINT, 143 for SIGTERM).
* :func:`deferred` (the master, over the FMUs' whole lifetime: made,
  started, stepped, freed; the local Dask pool's start and close; the
  command line parsing its arguments, importing numpy and the models): while an
  FMU's Python code runs, either signal only sets a flag, checked between
  steps (inside that code the exception would become an FMU error status, a
  failed instantiation, or worse); the block raises it on leaving, once the
  FMUs are freed. A pool is not stopped half started, nor half closed.
* :func:`ignored` (a stopped sweep writing the table of its runs): a second
  Ctrl-C or SIGTERM does not cut the table short.
* :func:`sigint_blocked` (starting the local Dask pool): its worker
  processes never see Ctrl-C, which a terminal sends to the whole process
  group: the driver stops the pool itself, without a traceback per worker.

This module imports only the standard library: the command line (``pig_transit.cli``, which imports nothing
heavier at its top) installs :func:`terminable` before it parses the arguments, and so before numpy, the
models or any command is imported. A signal before that (the interpreter starting, ``pig_transit.cli`` being
imported: some 20 ms) still stops Python as the signal's default does.
"""

from __future__ import annotations

import contextlib
import signal
import threading

__all__ = ["Interrupted", "SIGNALS", "terminable", "deferred", "ignored", "sigint_blocked", "signal_of",
           "exit_status", "stopped"]

SIGNALS = (signal.SIGINT, signal.SIGTERM)
"""The signals that stop a command as an exception (``KeyboardInterrupt``), not by killing the process."""


class Interrupted(KeyboardInterrupt):
    """A ``KeyboardInterrupt`` for the signal ``signum`` (SIGINT or SIGTERM); the CLI exits with 128 + it."""

    def __init__(self, *args, signum: int = signal.SIGINT):
        super().__init__(*args)
        self.signum = int(signum)


RECEIVED: list = [None]
"""The first signal of :data:`SIGNALS` the command of :func:`terminable` received (``[None]``: none). Kept
because the exception a signal handler raises can be swallowed: raised inside a weakref callback or a
finaliser (the import system's module-lock callback, seen here), Python prints "Exception ignored" and goes
on, and a broad ``except`` anywhere may catch it too. :func:`deferred` starts from it, and
:func:`terminable` raises it on leaving, so a signal once received always stops the command."""


def _raise(signum, frame):
    """The handler of :func:`terminable`: record the signal (:data:`RECEIVED`), then stop as Ctrl-C does."""
    RECEIVED[0] = RECEIVED[0] or signum
    raise Interrupted(signum=signum)


def signal_of(exc: BaseException) -> int:
    """The signal that raised the ``KeyboardInterrupt`` ``exc``: its ``signum``, else SIGINT (Ctrl-C)."""
    return int(getattr(exc, "signum", signal.SIGINT))


def exit_status(exc: BaseException) -> int:
    """The exit status of a command stopped by ``exc``: 128 + :func:`signal_of` (130 Ctrl-C, 143 SIGTERM).

    The command reports its stop with it, so the signal counts as handled: :data:`RECEIVED` is cleared, and
    :func:`terminable` raises nothing more on leaving.
    """
    RECEIVED[0] = None
    return 128 + signal_of(exc)


def stopped(exc: BaseException) -> str:
    """How the command was stopped, for its message: ``"interrupted"`` (Ctrl-C), ``"terminated (SIGTERM)"``."""
    signum = signal_of(exc)
    return "interrupted" if signum == signal.SIGINT else f"terminated ({signal.Signals(signum).name})"


def _main_thread() -> bool:
    """Whether this is the main thread, the only one Python runs signal handlers in and lets set them."""
    return threading.current_thread() is threading.main_thread()


@contextlib.contextmanager
def _handling(signals, handler):
    """``handler`` for each of ``signals`` in the block, the previous handlers restored after (the one
    mechanism of :func:`terminable`, :func:`deferred` and :func:`ignored`). Only in the main thread."""
    previous = {s: signal.signal(s, handler) for s in signals} if _main_thread() else {}
    try:
        yield
    finally:
        for s, h in previous.items():
            signal.signal(s, h)


@contextlib.contextmanager
def terminable():
    """In the block, SIGTERM raises :class:`Interrupted` as Ctrl-C raises ``KeyboardInterrupt`` (Ctrl-C too,
    where its handler is Python's default: by :func:`_raise`, which records it); the previous handlers are
    restored after. A signal received whose exception was swallowed (:data:`RECEIVED`) is raised on leaving.
    Only in the main thread (elsewhere Python cannot set a handler)."""
    if not _main_thread():
        yield
        return
    RECEIVED[0] = None
    mine = [s for s in SIGNALS if s == signal.SIGTERM or signal.getsignal(s) is signal.default_int_handler]
    with _handling(mine, _raise):
        yield
    if RECEIVED[0] is not None:  # received, but its exception swallowed: the command still stops
        raise Interrupted(signum=RECEIVED[0])


@contextlib.contextmanager
def deferred():
    """Hold Ctrl-C and SIGTERM back from the FMUs: either signal sets a flag the loop checks between steps.

    Yields a one-item list, ``[None]`` until a signal arrives, then ``[signum]`` (the first). Inside an FMU's
    Python code a ``KeyboardInterrupt`` would become an error status ("refused the inputs", "Failed to
    instantiate model"), or be lost (freeing it); so the master holds the signals from the first FMU made to
    the last freed, in one block, and its loop checks the flag. The local Dask pool's start and close, and
    the command line's parsing (its imports), are held the same way, so none is cut short. Deferred, the
    block ending raises :class:`Interrupted` for that signal itself, also in place of an ``Exception`` the
    block raised after the signal (a failure the signal caused: the command was stopped). Only in the main
    thread, and only for a signal whose handler raises (Python's default for SIGINT, :func:`terminable`'s for
    SIGTERM); the previous handlers are restored after.
    """
    flag: list = [RECEIVED[0]]  # a signal whose exception was swallowed before: stop at once
    held = [s for s in SIGNALS if signal.getsignal(s) in (signal.default_int_handler, _raise)] \
        if _main_thread() else []

    def handler(signum, frame):
        flag[0] = flag[0] or signum

    with _handling(held, handler):
        try:
            yield flag
        except Exception:
            if flag[0] is None:
                raise
            # failed after the signal (a worker process it stopped, ...): stopped by the signal all the same
    if flag[0] is not None:
        RECEIVED[0] = None  # delivered: raised here, where nothing swallows it
        raise Interrupted(signum=flag[0])


@contextlib.contextmanager
def ignored():
    """Ignore Ctrl-C and SIGTERM in the block (``SIG_IGN``), then restore the previous handlers.

    For what a command stopped by one of them still writes (a sweep's table of the runs kept): a second
    signal, a second Ctrl-C a moment after the first, would otherwise cut it short. Only in the main thread.
    """
    with _handling(SIGNALS, signal.SIG_IGN):
        yield


@contextlib.contextmanager
def sigint_blocked():
    """Block Ctrl-C (SIGINT) in this thread for the block, then restore its signal mask.

    Threads started in the block keep SIGINT blocked, and so do the processes they start (a signal mask
    survives ``fork`` and ``exec``): Dask's worker processes, which Ctrl-C at a terminal, sent to the whole
    process group, would otherwise stop each with a traceback of its own; the driver stops them itself. A
    Ctrl-C during the block is not lost: another thread takes it, or it stays pending until the block ends.
    SIGTERM is left alone: Dask stops its workers with it.

    Multiprocessing's resource tracker is started first: starting it unblocks SIGINT in the thread that
    does (``resource_tracker.ensure_running``, CPython 3.11), which would be the pool's event-loop thread.
    """
    from multiprocessing import resource_tracker

    resource_tracker.ensure_running()
    previous = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, previous)
