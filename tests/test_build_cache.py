"""The FMU cache stays bounded: a build prunes the ``fmus-<digest>`` folders used least lately, never one in use.

Every cache here is a fake one under ``tmp_path`` with empty FMU files (``build.build`` is replaced), never the
user's ``~/.cache/pig-transit``.
"""

import fcntl
import os
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from pig_transit_fmu import build

HOUR = 3600.0
"""One hour [s], the spacing of the fake folders' last uses."""
HOLD = ("import sys\nfrom pathlib import Path\nfrom pig_transit_fmu.build import use_folder\n"
        "print(use_folder(Path(sys.argv[1])), flush=True)\nsys.stdin.read()\n")
"""A process that uses the folder ``argv[1]`` (as ``ensure_built`` does) and lives until its stdin closes."""


@pytest.fixture(autouse=True)
def fake_build(tmp_path, monkeypatch):
    """Builds write empty FMU files, under the digest ``cur``; this process's uses of ``tmp_path`` end after."""
    monkeypatch.setattr(build, "build", lambda name, out: (out / f"{name}.fmu").write_bytes(b""))
    monkeypatch.setattr(build, "source_digest", lambda: "cur")
    monkeypatch.setenv("PIG_TRANSIT_CACHE", str(tmp_path / "env-cache"))  # never the user's, whatever a test does
    monkeypatch.delenv(build.CACHE_KEEP_ENV, raising=False)
    yield
    for folder in [f for f in build._HELD if tmp_path in f.parents]:
        build._release(folder)


def _cached(root: Path, digest: str, hours_ago: float, stamped: bool = True) -> Path:
    """A complete ``fmus-<digest>`` folder last used ``hours_ago``: by its stamp, the folder itself dated long
    before (as a build weeks ago); or, ``stamped=False`` (a pig-transit that wrote no stamp), by the folder."""
    folder = root / f"fmus-{digest}"
    folder.mkdir(parents=True)
    for name in build.FMUS:
        (folder / f"{name}.fmu").write_bytes(b"")
    now = time.time()
    if stamped:
        (folder / build.USE_STAMP).touch()
        os.utime(folder / build.USE_STAMP, (now - hours_ago * HOUR,) * 2)
    os.utime(folder, (now - (1000 * HOUR if stamped else hours_ago * HOUR),) * 2)
    return folder


def _names(root: Path) -> list[str]:
    return sorted(p.name for p in root.iterdir())


def test_prune_keeps_the_current_and_the_folders_used_last(tmp_path):
    root = tmp_path / "cache"
    current = _cached(root, "cur", 100)  # kept whatever its age
    for digest, hours in (("a", 1), ("b", 2), ("c", 3), ("d", 50)):
        _cached(root, digest, hours)
    _cached(root, "old", 0.5, stamped=False)  # dated by the folder: used after a
    building = root / f"building-{os.getpid()}-live"  # a build in progress: no fmus-* folder, not touched
    building.mkdir()
    (root / "removing-1-fmus-x").mkdir()  # left by an interrupted prune
    removed = build.prune_cache(root, current, keep=3)
    assert [p.name for p in removed] == ["fmus-b", "fmus-c", "fmus-d"]  # least lately used last
    assert _names(root) == [building.name, "fmus-a", "fmus-cur", "fmus-old"]


def test_a_build_prunes_to_the_limit_of_the_environment(tmp_path, monkeypatch):
    root = tmp_path / "cache"
    for digest, hours in (("a", 1), ("b", 2), ("c", 3)):
        _cached(root, digest, hours)
    monkeypatch.setenv(build.CACHE_KEEP_ENV, " 2 ")
    folder = build.ensure_built(root)
    assert folder == root / "fmus-cur" and _names(root) == ["fmus-a", "fmus-cur"]
    assert (folder / build.USE_STAMP).stat().st_mtime > time.time() - HOUR  # this use is dated


def test_the_default_limit_bounds_the_cache(tmp_path):
    root = tmp_path / "cache"
    for k in range(3 * build.CACHE_KEEP):
        _cached(root, f"{k:02d}", k + 1)
    build.ensure_built(root)
    assert _names(root) == [f"fmus-{k:02d}" for k in range(build.CACHE_KEEP - 1)] + ["fmus-cur"]


@pytest.mark.parametrize("text, shown", [("0", "0"), ("-3", "-3"), ("2.5", "'2.5'"), ("all", "'all'")])
def test_a_bad_limit_is_refused_before_any_build(tmp_path, monkeypatch, text, shown):
    monkeypatch.setenv(build.CACHE_KEEP_ENV, text)
    with pytest.raises(ValueError) as info:
        build.ensure_built(tmp_path / "cache")
    assert str(info.value) == f"PIG_TRANSIT_CACHE_KEEP = {shown}: must be an integer >= 1"
    assert not (tmp_path / "cache").exists()
    with pytest.raises(ValueError, match=r"^keep = 0: must be an integer >= 1$"):
        build.ensure_built(tmp_path / "cache", keep=0)


def test_a_folder_another_process_uses_is_kept_until_it_ends(tmp_path):
    root = tmp_path / "cache"
    current = _cached(root, "cur", 0)
    held = _cached(root, "held", 500)  # the oldest, used by a long run started long ago
    _cached(root, "idle", 1)
    user = subprocess.Popen([sys.executable, "-c", HOLD, str(held)], stdin=subprocess.PIPE,
                            stdout=subprocess.PIPE, text=True)
    try:
        assert user.stdout.readline() == "True\n"
        assert build.prune_cache(root, current, keep=1) == [root / "fmus-idle"]
        assert _names(root) == ["fmus-cur", "fmus-held"] and (held / "PigTransit.fmu").is_file()
    finally:
        user.kill()  # however it ends, its lock ends with it
        user.wait(timeout=60)
    assert build.prune_cache(root, current, keep=1) == [held]
    assert _names(root) == ["fmus-cur"]


def test_a_new_build_is_in_use_before_it_takes_its_name(tmp_path, monkeypatch):
    """A prune of another process right after the rename (before ``ensure_built`` returns) keeps the build."""
    root = tmp_path / "cache"
    rename = Path.rename

    def rename_then_prune(self, target):
        moved = rename(self, target)
        if Path(target).name == "fmus-cur":
            assert build.prune_cache(root, root / "fmus-other", keep=1) == []
        return moved

    monkeypatch.setattr(Path, "rename", rename_then_prune)
    assert build.ensure_built(root) == root / "fmus-cur"
    assert _names(root) == ["fmus-cur"] and (root / "fmus-cur" / "CompressibleLine.fmu").is_file()


def test_a_use_that_waited_for_a_prune_finds_the_folder_gone(tmp_path):
    root = tmp_path / "cache"
    folder = _cached(root, "old", 10)
    fd = os.open(folder / build.USE_STAMP, os.O_RDWR)
    fcntl.flock(fd, fcntl.LOCK_EX)  # a prune removing it: use_folder waits
    result = []
    user = threading.Thread(target=lambda: result.append(build.use_folder(folder)))
    user.start()
    time.sleep(0.2)
    folder.rename(root / "removing-1-fmus-old")
    os.close(fd)
    user.join(timeout=60)
    assert result == [False] and folder not in build._HELD


def test_a_folder_removed_by_hand_is_built_again(tmp_path):
    root = tmp_path / "cache"
    folder = build.ensure_built(root)
    for p in folder.iterdir():
        p.unlink()
    folder.rmdir()
    assert build.ensure_built(root) == folder and (folder / "PigTransit.fmu").is_file()
    assert (folder / build.USE_STAMP).is_file() and _names(root) == ["fmus-cur"]


def _open_fds() -> int:
    return len(os.listdir("/proc/self/fd"))


def test_a_file_system_without_locks_uses_the_folder_unlocked_and_leaks_nothing(tmp_path, monkeypatch):
    """Before: the OSError of a failed ``flock`` (ENOLCK on NFS without its lock daemon) left the stamp open and
    stopped every command with a traceback."""
    import errno

    folder = _cached(tmp_path / "cache", "old", 1)

    def no_locks(fd, op):
        raise OSError(errno.ENOLCK, "No locks available")

    monkeypatch.setattr(fcntl, "flock", no_locks)
    before = _open_fds()
    assert build.use_folder(folder) is True
    assert _open_fds() == before and folder not in build._HELD


def test_a_rebuild_after_a_removal_by_hand_keeps_one_stamp_open(tmp_path):
    """Before: the rebuilt folder's stamp replaced the removed one's in ``_HELD`` without closing it."""
    root = tmp_path / "cache"
    folder = build.ensure_built(root)
    before = _open_fds()
    for p in folder.iterdir():
        p.unlink()
    folder.rmdir()
    assert build.ensure_built(root) == folder
    assert _open_fds() == before and build._same_file(build._HELD[folder], folder / build.USE_STAMP)


def test_a_prune_that_cannot_remove_a_stampless_folder_leaves_its_date(tmp_path, monkeypatch):
    """A folder of a pig-transit that wrote no stamp, which a prune fails to remove (here its rename fails): the
    stamp the prune made carries the folder's own last change. Before: dated now, it looked just used and
    outlived the prunes after."""
    folder = _cached(tmp_path / "cache", "old", 30, stamped=False)
    when = folder.stat().st_mtime

    def no_rename(self, target):
        raise PermissionError(13, "Permission denied")

    monkeypatch.setattr(Path, "rename", no_rename)
    assert build._remove_unused(folder) is False
    assert (folder / build.USE_STAMP).is_file()
    assert build._last_use(folder) == pytest.approx(when, abs=1e-3)


def test_a_build_is_announced_once_and_the_sources_hashed_once(tmp_path, monkeypatch):
    """``announce(folder)`` before a build only. Before, ``pig-transit run`` hashed every source twice: once to
    tell whether a build was due, once in ``ensure_built``."""
    hashed = []
    monkeypatch.setattr(build, "source_digest", lambda: hashed.append(1) or "cur")
    told = []
    root = tmp_path / "cache"
    folder = build.ensure_built(root, announce=told.append)
    assert (told, len(hashed)) == ([folder], 1)
    assert build.ensure_built(root, announce=told.append) == folder and (told, len(hashed)) == ([folder], 2)
