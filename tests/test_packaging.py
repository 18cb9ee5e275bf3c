"""A regular (non-editable) install carries every bundled data file, and setuptools warns of nothing dropped."""

import subprocess
import sys
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
BUNDLED = {  # source folder, glob: the wheel's folder
    ("pig_model/data", "*.csv"): "pig_model/data",
    ("pig_model/data/profiles", "*.csv"): "pig_model/data/profiles",
    ("scenarios", "*.toml"): "pig_transit",
    ("scenarios", "*.csv"): "pig_transit",
    ("scenarios/sweeps", "*.toml"): "pig_transit/sweeps",
    ("fmu_src/loader", "*.c"): "pig_transit_fmu/loader",
}


def test_the_wheel_holds_every_bundled_file_and_the_build_warns_of_no_ignored_package(tmp_path):
    """Before, setuptools warned that ``pig_transit_fmu.loader`` and ``pig_transit.sweeps`` "would be ignored"
    (folders Python can import, missing from ``packages``): a later setuptools drops their files."""
    build = subprocess.run([sys.executable, "-m", "pip", "wheel", "-v", "--no-deps", str(ROOT), "-w", str(tmp_path)],
                           capture_output=True, text=True, timeout=300)
    assert build.returncode == 0, build.stderr[-2000:]
    assert "would be ignored" not in build.stdout + build.stderr
    (wheel,) = tmp_path.glob("pig_transit-*.whl")
    names = set(zipfile.ZipFile(wheel).namelist())
    for (folder, pattern), target in BUNDLED.items():
        files = sorted((ROOT / folder).glob(pattern))
        assert files, (folder, pattern)
        missing = [f.name for f in files if f"{target}/{f.name}" not in names]
        assert not missing, (target, missing)
