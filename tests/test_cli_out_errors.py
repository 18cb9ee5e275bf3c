"""A command's ``--out`` file that the OS refuses as it is written, a refused ``export-ssp`` and the folders it
made, and ``sweep --report`` with ``--quiet``.

Before: a disk that filled as ``export-ssp`` zipped its archive (or as ``map orifice`` wrote its map) ended in
the raw traceback ``OSError: [Errno 28] No space left on device``; a refused export left the folders of its
``--out`` behind, empty; ``sweep --report DIR --quiet`` redrew the report, ``--quiet`` ignored without a word.

A full disk is ``/dev/full`` (every write: ``ENOSPC``), reached through the temporary name :func:`atomic_file`
opens beside the file (``.NAME.part-PID``, this process's pid: the commands run in it)."""

import errno
import os
import stat
import zipfile
from pathlib import Path

import pytest

from pig_transit import outputs
from pig_transit.cli import main
from pig_transit.outputs import OutputFileError, atomic_file

FULL = Path("/dev/full")
full_disk = pytest.mark.skipif(not FULL.exists(), reason="needs /dev/full, a device every write to fails ENOSPC")
ORIFICE = ["map", "orifice", "--holes", "8", "--hole-diameter", "0.05", "--loss-coefficient", "1.5",
           "--pipe-diameter", "0.6", "--density", "40"]
NO_SPACE = os.strerror(errno.ENOSPC)


def _onto_full_disk(out: Path) -> None:
    """Make ``atomic_file(out)``'s temporary file ``/dev/full``, in the folder of ``out`` (which must exist)."""
    os.symlink(FULL, out.with_name(f".{out.name}.part-{os.getpid()}"))


@full_disk
def test_a_full_disk_while_an_archive_is_zipped_is_named_and_leaves_nothing(tmp_path, cache, capsys):
    out = tmp_path / "out" / "x.ssp"
    out.parent.mkdir()
    _onto_full_disk(out)
    assert main(["export-ssp", "paper_water", "--out", str(out), "--stop-time", "20"]) == 2
    assert capsys.readouterr() == ("", f"pig-transit export-ssp: error: --out {out}: cannot write the file there "
                                       f"({NO_SPACE})\n")
    assert list(out.parent.iterdir()) == []  # no archive, and the temporary name gone


@full_disk
def test_a_full_disk_while_a_map_is_written_is_named_and_leaves_nothing(tmp_path, capsys):
    out = tmp_path / "m.csv"
    _onto_full_disk(out)
    assert main([*ORIFICE, "--out", str(out)]) == 2
    assert capsys.readouterr() == ("", f"pig-transit map orifice: error: --out {out}: cannot write the file there "
                                       f"({NO_SPACE})\n")
    assert list(tmp_path.iterdir()) == []


def test_a_write_refused_in_the_block_names_the_option_and_removes_the_folders_made(tmp_path, monkeypatch):
    class NoSpace:
        """The temporary file, its writes refused as a full disk refuses them."""

        def __init__(self, fh):
            self.fh = fh

        def write(self, data):
            raise OSError(errno.ENOSPC, NO_SPACE)

        def __getattr__(self, name):
            return getattr(self.fh, name)

    monkeypatch.setattr(outputs, "open", lambda *args, **kwargs: NoSpace(open(*args, **kwargs)), raising=False)
    out = tmp_path / "have" / "new" / "deep" / "x.ssp"
    (tmp_path / "have").mkdir()
    with pytest.raises(OutputFileError) as refused, atomic_file(out, "wb", option="--out") as fh:
        with zipfile.ZipFile(fh, "w") as z:
            z.writestr("a", b"x" * 100)
    assert str(refused.value) == f"--out {out}: cannot write the file there ({NO_SPACE})"
    assert type(refused.value.__cause__) is OSError and refused.value.__cause__.errno == errno.ENOSPC
    assert list(tmp_path.iterdir()) == [tmp_path / "have"] and list((tmp_path / "have").iterdir()) == []


def test_another_os_error_in_the_block_stays_the_os_own(tmp_path):
    """An input that cannot be read inside the block is no refusal of the output file: the OS's error, naming
    the input, and the output's new folder removed all the same."""
    out = tmp_path / "new" / "x.ssp"
    with pytest.raises(OSError) as raw, atomic_file(out, "wb", option="--out"):
        (tmp_path / "missing.csv").read_bytes()
    assert type(raw.value) is FileNotFoundError and raw.value.filename == str(tmp_path / "missing.csv")
    assert list(tmp_path.iterdir()) == []


def test_a_refused_export_leaves_no_folder_it_made(tmp_path, cache, capsys):
    """paper_water sized for 50 m/s: refused once the line gives its flow, inside the export's block."""
    scenario = tmp_path / "work" / "fast.toml"
    scenario.parent.mkdir()
    text = (Path(__file__).parents[1] / "scenarios" / "paper_water.toml").read_text(encoding="utf-8")
    assert "bypass_diameter = 0.3\n" in text
    scenario.write_text(text.replace("bypass_diameter = 0.3\n", "target_speed = 50.0\n"), encoding="utf-8")
    out = tmp_path / "work" / "new" / "deep" / "fast.ssp"
    assert main(["export-ssp", str(scenario), "--out", str(out)]) == 2
    out_, err = capsys.readouterr()
    assert out_ == "" and err.startswith(f"pig-transit export-ssp: error: {scenario}: pig.target_speed = 50.0 m/s: "
                                         "reachable steady speeds at U = ")
    assert len(err.splitlines()) == 1
    assert list(scenario.parent.iterdir()) == [scenario]


def test_sweep_report_refuses_quiet(tmp_path, capsys):
    folder = tmp_path / "sweep"
    assert main(["sweep", "--report", str(folder), "--quiet"]) == 2
    assert capsys.readouterr() == ("", f"pig-transit sweep: error: --quiet with --report = '{folder}': --report "
                                       f"redraws the report of the runs in {folder} and runs none, so --quiet would "
                                       "be ignored; give --quiet with a sweep file to run, not with --report\n")
    assert list(tmp_path.iterdir()) == []


def test_an_out_naming_a_device_or_fifo_is_refused_and_left_as_it_is(tmp_path, capsys):
    """A rename onto ``--out`` would replace the device itself (``/dev/full``, as root): refused before any work."""
    fifo = tmp_path / "fifo.csv"
    os.mkfifo(fifo)
    args = ["map", "orifice", "--holes", "4", "--hole-diameter", "0.1", "--loss-coefficient", "1.5", "--out"]
    for target, kind in ((Path("/dev/null"), "a character device"), (fifo, "a FIFO")):
        with pytest.raises(SystemExit):
            main([*args, str(target)])
        assert f"--out {target}: is {kind}, not a file; name a file to write" in capsys.readouterr().err
    assert stat.S_ISCHR(os.stat("/dev/null").st_mode) and stat.S_ISFIFO(os.stat(fifo).st_mode)
    with pytest.raises(OutputFileError, match=r"^--out /dev/null: is a character device, not a file; name a file"):
        with atomic_file(Path("/dev/null"), option="--out"):
            pass


def test_a_run_whose_disk_fills_is_refused_naming_its_folder(tmp_path, cache, monkeypatch, capsys):
    """A full disk as ``run`` writes ``trace.csv``: one error line naming ``--out`` and the folder, exit 2."""
    from pig_transit import report

    def full(*args, **kwargs):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(report, "write_table", full)
    out = tmp_path / "run"
    assert main(["run", "paper_water", "--no-plots", "--no-step-check", "--stop-time", "5", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err == (f"pig-transit run: error: --out {out}: cannot write the run's files there (No space left on "
                   "device)\n")
