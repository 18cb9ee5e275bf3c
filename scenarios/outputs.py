"""The output folder of a command: created with a clear error, locked, marked until complete; atomic files.

* :func:`output_folder` creates the folder (a path naming a file is refused
  with a message), takes an exclusive ``fcntl`` lock on ``.pig-transit.lock``
  inside it, so a second run into the same folder is refused instead of
  mixing its files with the first's, and writes an ``INCOMPLETE`` marker
  that is removed only when every output has been written. A run's
  completion record (``record``: ``summary.json`` for ``pig-transit run``)
  is set aside when it starts, so an interrupted run never leaves an earlier
  run's record claiming the folder complete. A run refused before it wrote an
  output leaves no trace: no marker, no lock file it created, no folder it
  created, and the earlier record back in place.
* :func:`atomic_file` writes to a temporary name beside the target and
  renames it into place, so an interrupted write never leaves a truncated
  file under the real name. Given the ``option`` that named the file (a
  command's ``--out``), it creates the file's missing folders (removed
  again if the block fails: a refused command leaves no folder it made), and
  a file that cannot be created, written (a full disk) or renamed there is
  refused naming the option, the path as given and the OS's reason
  (:class:`OutputFileError`), not its temporary name.
* :func:`remove_stale_charts` removes the charts a command may draw that it
  did not draw this time, so a folder never shows an earlier command's
  charts beside this one's outputs.
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import os
import stat
from pathlib import Path

__all__ = ["OutputFolderError", "OutputFileError", "output_folder", "atomic_file", "remove_stale_charts", "MARKER",
           "LOCK"]

MARKER = "INCOMPLETE"
LOCK = ".pig-transit.lock"


class OutputFolderError(ValueError):
    """The output folder cannot be used (a file, not writable, or locked by another run)."""


WRITE_ERRNOS = frozenset((errno.ENOSPC, errno.EDQUOT, errno.EFBIG, errno.EROFS, errno.EIO))
"""``errno`` values of an :class:`OSError` that say a file could not be written (a full disk or quota, a file too
large, a read-only or failing file system): inside :func:`output_folder`'s block they are refused naming the
folder; another :class:`OSError` there (an input file missing) stays the OS's own."""


def special_file(path: Path) -> str | None:
    """What ``path`` is if it exists and is a device, a FIFO or a socket (``"a character device"``), else
    ``None``: an output file must not be put in its place (a rename would replace ``/dev/full`` itself)."""
    try:
        mode = path.stat().st_mode
    except OSError:
        return None
    kinds = ((stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"), (stat.S_ISFIFO, "a FIFO"),
             (stat.S_ISSOCK, "a socket"))
    return next((kind for test, kind in kinds if test(mode)), None)


class OutputFileError(OSError):
    """A command's output file cannot be written where its option names it (:func:`atomic_file` with ``option``);
    an :class:`OSError`, as the error it stands for."""


def _file_parent(path: Path, option: str) -> list[Path]:
    """Create the missing folders of the output file ``path``; returns those created, deepest first (for
    :func:`_remove_created` on a refusal). Refused naming ``option``, the path and why."""
    created = [p for p in path.parents if not p.exists() and not p.is_symlink()]
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        _remove_created(created, None)
        raise OutputFileError(f"{option} {path}: cannot create its folder {path.parent} "
                              f"({exc.strerror or exc})") from exc
    return created


@contextlib.contextmanager
def _write_refused(folder: Path, option: str):
    """Around :func:`output_folder`'s block: an :class:`OSError` of :data:`WRITE_ERRNOS` (a full disk as the run
    writes its files) is refused as an :class:`OutputFolderError` naming ``option`` and ``folder``; another stays
    the OS's own."""
    try:
        yield
    except OSError as exc:
        if exc.errno not in WRITE_ERRNOS:
            raise
        raise OutputFolderError(f"{option} {folder}: cannot write the run's files there ({exc.strerror or exc})") \
            from exc


@contextlib.contextmanager
def _refused(path: Path, option: str | None):
    """Around :func:`atomic_file`'s own steps and its file's calls: with an ``option``, an :class:`OSError` is
    refused as an :class:`OutputFileError` naming it, ``path`` (not the temporary file) and the OS's reason."""
    try:
        yield
    except OSError as exc:
        if option is None:
            raise
        raise OutputFileError(f"{option} {path}: cannot write the file there ({exc.strerror or exc})") from exc


class _Refusing:
    """The open temporary file of :func:`atomic_file` with an ``option``, as its block sees it: every call of
    the file (``write``, ``seek``, ``flush``...) is made through :func:`_refused`, so a write the OS refuses in
    the block (a full disk as an archive is zipped into it) names the option and the path, while an
    :class:`OSError` of anything else in the block (reading an input) stays the OS's own."""

    def __init__(self, fh, path: Path, option: str):
        self._fh, self._path, self._option = fh, path, option

    def __getattr__(self, name: str):
        attr = getattr(self._fh, name)
        if not callable(attr):
            return attr

        def call(*args, **kwargs):
            with _refused(self._path, self._option):
                return attr(*args, **kwargs)

        return call


@contextlib.contextmanager
def atomic_file(path: str | Path, mode: str = "w", option: str | None = None):
    """Open a temporary file beside ``path`` (text ``"w"`` or binary ``"wb"``); rename it onto ``path`` on success.

    On an exception (Ctrl-C included) the temporary file is removed and ``path`` is untouched.
    ``option``: the command-line option that named ``path`` (``"--out"``), for a command's own output file:
    its missing folders are created (and removed again, if empty, when the block fails), and a file that
    cannot be created, written (a call of the file the block is given) or renamed into place raises
    :class:`OutputFileError` naming the option, ``path`` as given and the OS's reason (never the temporary
    name). Without it (a file inside an output folder) the OS's own error is raised.
    """
    path = Path(path)
    tmp = path.with_name(f".{path.name}.part-{os.getpid()}")
    kind = None if option is None else special_file(path)
    if kind is not None:
        raise OutputFileError(f"{option} {path}: is {kind}, not a file; name a file to write")
    created = [] if option is None else _file_parent(path, option)
    try:
        with _refused(path, option):
            fh = open(tmp, mode, **({} if "b" in mode else {"encoding": "utf-8", "newline": ""}))
        try:
            yield fh if option is None else _Refusing(fh, path, option)
            with _refused(path, option):
                fh.flush()
                os.fsync(fh.fileno())
                fh.close()
        except BaseException:
            with contextlib.suppress(OSError):  # its buffer unwritten (a full disk): the first error is the one
                fh.close()
            raise
        with _refused(path, option):
            os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):  # (a path through a file: the first error is the one to show)
            tmp.unlink(missing_ok=True)
        _remove_created(created, None)
        raise


def remove_stale_charts(folder: Path, charts, written: list[Path], by: str, reason: str = "") -> str | None:
    """Remove the files named ``charts`` in ``folder`` that are not among ``written``; what it removed, in words.

    Parameters
    ----------
    folder : Path
        The output folder.
    charts : iterable of str
        The file names of every chart the command may draw.
    written : list of Path
        The files the command wrote.
    by : str
        What drew the charts (``"run"``, ``"report"``), for the message.
    reason : str, optional
        Why this one drew none or fewer (``"--no-plots"``), for the message.

    Returns
    -------
    str or None
        ``removed a.png, b.png from FOLDER: an earlier run's charts, not drawn by this run (--no-plots)``, or
        ``None`` if there was none to remove.
    """
    mine = {p.name for p in written}
    stale = [name for name in charts
             if name not in mine and ((folder / name).is_file() or (folder / name).is_symlink())]
    for name in stale:
        (folder / name).unlink()
    if not stale:
        return None
    return (f"removed {', '.join(stale)} from {folder}: an earlier {by}'s charts, not drawn by this {by}"
            + (f" ({reason})" if reason else ""))


def _make_folder(path: Path, option: str) -> list[Path]:
    """Create the folder ``path`` (and its missing parents); returns the folders created, deepest first."""
    created = [p for p in (path, *path.parents) if not p.exists() and not p.is_symlink()]
    if path.exists() and not path.is_dir():
        raise OutputFolderError(f"{option} {path}: is a file, not a folder; name a folder for the outputs")
    try:
        path.mkdir(parents=True, exist_ok=True)
    except (FileExistsError, NotADirectoryError) as exc:
        raise OutputFolderError(f"{option} {path}: a part of the path is a file, not a folder") from exc
    except PermissionError as exc:
        raise OutputFolderError(f"{option} {path}: cannot create the folder (permission denied)") from exc
    except OSError as exc:  # under /proc, a read-only file system, a full disk...: the OS's reason
        raise OutputFolderError(f"{option} {path}: cannot create the folder ({exc.strerror or exc})") from exc
    return created


def _remove_created(created: list[Path], lock: Path | None) -> None:
    """Remove the ``lock`` file this run created (``None``: none) and the folders ``created`` (deepest first),
    each folder only if nothing else is in it."""
    if lock is not None:
        lock.unlink(missing_ok=True)
    for folder in created:
        try:
            folder.rmdir()
        except OSError:  # another file appeared in it: keep it, and its parents
            return


def _take(lock, path: Path, option: str) -> None:
    """Lock the open lock file ``lock`` of the folder ``path`` for this process and write its pid in it.

    Raises
    ------
    OutputFolderError
        If another process holds it, naming that process's pid.
    """
    try:
        fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError as exc:
        lock.seek(0)
        raise OutputFolderError(f"{option} {path}: another pig-transit run ({lock.read().strip() or 'pid ?'}) "
                                f"is writing to this folder; wait for it or choose another {option}") from exc
    lock.seek(0)
    lock.truncate()
    lock.write(f"pid {os.getpid()}\n")
    lock.flush()


def _open_lock(path: Path, option: str, created: list[Path]):
    """The lock file of the folder ``path``, opened for appending (not yet locked); on failure the folders
    ``created`` are removed and :class:`OutputFolderError` names ``option``, the folder and the reason."""
    try:
        return open(path / LOCK, "a+", encoding="utf-8")  # held for the whole block
    except OSError as exc:
        _remove_created(created, None)
        raise OutputFolderError(f"{option} {path}: cannot write there ({exc.strerror})") from exc


def _clear_leftovers(path: Path, record: str | None) -> None:
    """Remove what a run killed outright (``kill -9``) left in the folder ``path``: ``atomic_file``'s
    temporary files and a record set aside (:func:`_set_aside`). Called with the folder's lock held."""
    leftovers = [*path.glob(".*.part-*"), *([path / f".{record}.earlier"] if record else [])]
    for leftover in leftovers:
        if leftover.is_file() or leftover.is_symlink():
            leftover.unlink(missing_ok=True)


def _set_aside(path: Path, record: str | None, option: str) -> Path | None:
    """Rename an earlier run's completion ``record`` in ``path`` to a hidden name beside it; returns that name,
    or ``None`` (no record, or none there).

    Raises
    ------
    OutputFolderError
        If the record is a folder, or cannot be renamed, naming ``option``, the folder and the reason.
    """
    if record is None:
        return None
    earlier, aside = path / record, path / f".{record}.earlier"
    if earlier.is_dir():
        raise OutputFolderError(f"{option} {path}: {record} there is a folder, not a file; remove it or "
                                f"choose another {option}")
    if not (earlier.is_file() or earlier.is_symlink()):
        return None
    try:
        os.replace(earlier, aside)
    except OSError as exc:
        raise OutputFolderError(f"{option} {path}: cannot set aside the earlier run's {record} "
                                f"({exc.strerror})") from exc
    return aside


def _begin(path: Path, option: str, record: str | None, created: list[Path], new_lock: Path | None):
    """With the lock of ``path`` held: clear a killed run's leftovers and set the earlier ``record`` aside
    (:func:`_set_aside`, whose return this is); a refusal removes the lock file and folders this run created."""
    _clear_leftovers(path, record)
    try:
        return _set_aside(path, record, option)
    except OutputFolderError:
        _remove_created(created, new_lock)
        raise


@contextlib.contextmanager
def output_folder(path: str | Path, option: str = "--out", completes: bool = True, record: str | None = None):
    """Create, lock and mark the output folder for one run; yields its path.

    The ``INCOMPLETE`` marker is removed when the block completes. It stays when the block is interrupted
    (Ctrl-C) or fails after writing a file, saying the folder may hold a partial run. A refusal before any
    output was written (``written`` stays empty) leaves the marker as it found it, and removes a lock file
    and the folders this call created: a refused run leaves nothing behind. ``completes=False`` (redrawing
    a report of what is there): the marker is left as found when the block completes too.
    ``record``: the name of the run's completion record in the folder (``"summary.json"``, written last):
    an earlier run's is set aside as ``.<record>.earlier`` when the block starts, put back on a refusal that
    wrote nothing, and deleted otherwise, so an interrupted run (Ctrl-C) leaves ``INCOMPLETE`` and no record.

    Raises
    ------
    OutputFolderError
        For a path naming a file, a folder that cannot be created, or a
        folder another run holds locked.
    """
    path = Path(path)
    created = _make_folder(path, option)
    new_lock = None if (path / LOCK).exists() else path / LOCK  # an earlier run's lock file stays
    with _open_lock(path, option, created) as lock:
        _take(lock, path, option)
        aside = _begin(path, option, record, created, new_lock)  # before the marker: a refusal leaves nothing
        marker = path / MARKER
        found = marker.exists()  # an earlier run's, interrupted
        with atomic_file(marker) as fh:
            fh.write("a pig-transit run started writing here and has not finished; the files may be partial "
                     "or from an earlier run\n")
        written: list[Path] = []
        try:
            with _write_refused(path, option):
                yield path, written
        except KeyboardInterrupt:
            raise
        except BaseException:
            if not written:
                if aside is not None:
                    os.replace(aside, path / record)  # refused: the earlier run's record, as found
                    aside = None
                if not found:
                    marker.unlink(missing_ok=True)
                _remove_created(created, new_lock)  # still holding the lock: no other run is inside
            raise
        finally:
            if aside is not None:
                aside.unlink(missing_ok=True)
        if completes or not found:
            marker.unlink(missing_ok=True)
