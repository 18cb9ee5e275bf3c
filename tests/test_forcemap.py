"""Force-map loading, validation, range handling and interpolation properties."""

import math
import os

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pig_model import MapFormatError, MapRangeError, load_map, read_map, write_map
from pig_model.calibrate import build_map, fit_laws
from pig_model.mapio import bundled_map_path
from pig_model.media import WATER

HEADER = "bypass_diameter [m],slip_velocity [m/s],driving_force [N],seal_pressure_force [N]"
META = "# medium: test\n# reference_density [kg/m3]: 1000\n# pipe_diameter [m]: 1.0\n"


def _rows(d_axis=(0.1, 0.2), w_axis=(-1.0, 0.0, 1.0)):
    out = []
    for d in d_axis:
        for w in w_axis:
            F = math.copysign(1e4 * w * w / d**4, w) if w else 0.0
            N1 = 1e3 * w * w / d**2
            out.append(f"{d},{w},{F},{N1}")
    return out


def _write(tmp_path, rows, header=HEADER, meta=META):
    p = tmp_path / "map.csv"
    p.write_text(meta + header + "\n" + "\n".join(rows) + "\n", encoding="utf-8")
    return p


def test_small_valid_map_loads(tmp_path):
    fmap = read_map(_write(tmp_path, _rows()))
    assert fmap.d_range == (0.1, 0.2) and fmap.w_range == (-1.0, 1.0)
    F, _, _, clamped = fmap.evaluate(0.1, 1.0)
    assert F == pytest.approx(1e8) and not clamped


def test_unsorted_axis(tmp_path):
    rows = _rows()
    rows[0], rows[1] = rows[1], rows[0]
    with pytest.raises(MapFormatError, match=r"line 6: rows not sorted ascending"):
        read_map(_write(tmp_path, rows))


def test_unsorted_diameter_axis(tmp_path):
    rows = _rows(d_axis=(0.2, 0.1))
    with pytest.raises(MapFormatError, match=r"not sorted ascending by bypass_diameter"):
        read_map(_write(tmp_path, rows))


def test_duplicate_node(tmp_path):
    rows = _rows()
    rows.insert(1, rows[0])
    with pytest.raises(MapFormatError, match=r"duplicate node bypass_diameter=0.1 m, slip_velocity=-1.0"):
        read_map(_write(tmp_path, rows))


def test_nan_value(tmp_path):
    rows = _rows()
    rows[2] = "0.1,1.0,nan,1.0"
    with pytest.raises(MapFormatError, match=r"line 7: driving_force = nan N: must be finite"):
        read_map(_write(tmp_path, rows))


def test_missing_column(tmp_path):
    rows = [r.rsplit(",", 1)[0] for r in _rows()]
    header = HEADER.rsplit(",", 1)[0]
    with pytest.raises(MapFormatError, match=r"missing column 'seal_pressure_force \[N\]'"):
        read_map(_write(tmp_path, rows, header=header))


def test_wrong_unit(tmp_path):
    header = HEADER.replace("driving_force [N]", "driving_force [kN]")
    with pytest.raises(MapFormatError, match=r"line 4: column 'driving_force \[kN\]' must be "
                                             r"'driving_force \[N\]' \(it has unit 'kN'\)"):
        read_map(_write(tmp_path, _rows(), header=header))


def test_wrong_metadata_unit(tmp_path):
    meta = META.replace("[kg/m3]", "[g/cm3]")
    with pytest.raises(MapFormatError, match=r"metadata reference_density has unit 'g/cm3'"):
        read_map(_write(tmp_path, _rows(), meta=meta))


def test_missing_metadata(tmp_path):
    meta = META.replace("# pipe_diameter [m]: 1.0\n", "")
    with pytest.raises(MapFormatError, match=r"missing metadata line '# pipe_diameter \[m\]"):
        read_map(_write(tmp_path, _rows(), meta=meta))


def test_drive_with_wrong_sign(tmp_path):
    rows = _rows()
    rows[0] = "0.1,-1.0,5.0,1.0"
    with pytest.raises(MapFormatError, match=r"map.csv, line 5: driving_force \[N\] = 5.0 at d=0.1 m, w=-1.0 m/s has "
                                             r"a non-physical sign"):
        read_map(_write(tmp_path, rows))


def test_negative_seal_force(tmp_path):
    rows = _rows()
    rows[2] = "0.1,1.0,1e8,-3.0"
    with pytest.raises(MapFormatError, match=r"map.csv, line 7: seal_pressure_force \[N\] = -3.0 .* non-physical"):
        read_map(_write(tmp_path, rows))


def test_nonzero_drive_at_zero_slip(tmp_path):
    rows = _rows()
    rows[1] = "0.1,0.0,7.0,0.0"
    with pytest.raises(MapFormatError, match=r"map.csv, line 6: driving_force \[N\] = 7.0 at d=0.1 m, w=0.0 m/s"):
        read_map(_write(tmp_path, rows))


def test_not_rectilinear(tmp_path):
    rows = _rows()
    rows[5] = "0.2,2.0,1e8,1.0"
    with pytest.raises(MapFormatError, match=r"not a rectilinear grid"):
        read_map(_write(tmp_path, rows))


def test_diameter_beyond_pipe(tmp_path):
    with pytest.raises(MapFormatError, match=r"must lie in \(0, pipe_diameter = 1.0\)"):
        read_map(_write(tmp_path, _rows(d_axis=(0.5, 1.2))))


def test_axis_spanning_zero_without_zero_node(tmp_path):
    with pytest.raises(MapFormatError, match=r"spans both signs but has no node at 0"):
        read_map(_write(tmp_path, _rows(w_axis=(-1.0, 1.0))))


def test_inconsistent_friction_column(tmp_path):
    rows = [r + ",1.0" for r in _rows()]
    with pytest.raises(MapFormatError, match=r"friction_force \[N\] = 1.0 differs from friction_coefficient"):
        read_map(_write(tmp_path, rows, header=HEADER + ",friction_force [N]"))


def test_unknown_name_or_missing_file():
    with pytest.raises(MapFormatError, match=r"force_map 'honey': not a bundled map \(water, crude_oil\)"):
        load_map("honey")


def test_unreadable_file(tmp_path):
    p = tmp_path / "bin.csv"
    p.write_bytes(b"\xff\xfe\x00garbage")
    with pytest.raises(MapFormatError, match=r"cannot be read"):
        read_map(p)


def test_bad_conditions(water):
    with pytest.raises(ValueError, match=r"fluid_density = -1.0 kg/m3: must be finite and > 0"):
        water.copy(density=-1.0)
    with pytest.raises(ValueError, match=r"seal_contact_force = nan N"):
        water.copy(seal_contact_force=float("nan"))


def test_round_trip_bundled(tmp_path, water):
    p = write_map(water, tmp_path / "copy.csv")
    again = read_map(p)
    assert p.read_text() .split("\n", 1)[0].startswith("# pig-transit force map")
    np.testing.assert_array_equal(again.driving_force_table, water.driving_force_table)
    assert bundled_map_path("water").is_file()


def test_non_uniform_user_grid(tmp_path):
    """A user table on an uneven grid loads and interpolates the law it came from."""
    laws = fit_laws()
    d = np.array([0.05, 0.06, 0.08, 0.11, 0.15, 0.2, 0.26, 0.33, 0.41, 0.5, 0.6])
    w = np.array([-4.0, -2.5, -1.0, -0.3, 0.0, 0.2, 0.7, 1.5, 3.0, 4.5])
    p = write_map(build_map(laws, WATER, d, w), tmp_path / "uneven.csv")
    fmap = read_map(p)
    rng = np.random.default_rng(2)
    dq = rng.uniform(0.05, 0.6, 500)
    wq = rng.uniform(-4.0, 4.5, 500)
    F, _, _, _ = fmap.forces(dq, wq)
    drive = laws.drive(WATER.density)
    np.testing.assert_allclose(F, drive.driving_force(dq, wq), rtol=0.03)


def test_outside_raises_or_clamps_with_flag(water):
    with pytest.raises(MapRangeError, match=r"bypass_diameter=0.7 m.*outside the 'water' map"):
        water.forces(0.7, 1.0)
    F, _, _, clamped = water.forces([0.3, 0.3], [6.0, 1.0], out_of_range="clamp")
    assert clamped.tolist() == [True, False]
    assert F[0] == pytest.approx(water.evaluate(0.3, 5.0)[0])
    assert water.evaluate(0.01, 1.0)[3] is True
    assert water.evaluate(0.3, -9.0)[3] is True


# -- hypothesis: node reproduction and boundedness -------------------------
_fixed = load_map("water")
_nd, _nw = len(_fixed.d), len(_fixed.w)


@given(st.integers(0, _nd - 1), st.integers(0, _nw - 1))
def test_reproduces_nodes(i, j):
    F, f, _, _ = _fixed.evaluate(_fixed.d[i], _fixed.w[j])
    N1 = _fixed.seal_force_table[i, j]
    assert F == pytest.approx(_fixed.driving_force_table[i, j], rel=1e-12, abs=0)
    assert f == pytest.approx(_fixed.friction_coefficient * (N1 + _fixed.seal_contact_force), rel=1e-12)


@settings(max_examples=300)
@given(st.integers(0, _nd - 2), st.integers(0, _nw - 2), st.floats(0, 1), st.floats(0, 1))
def test_stays_between_neighbouring_nodes(i, j, a, b):
    d = _fixed.d[i] + a * (_fixed.d[i + 1] - _fixed.d[i])
    w = _fixed.w[j] + b * (_fixed.w[j + 1] - _fixed.w[j])
    F, f, _, _ = _fixed.evaluate(d, w)
    corners_F = _fixed.driving_force_table[i:i + 2, j:j + 2]
    corners_N = _fixed.seal_force_table[i:i + 2, j:j + 2]
    corners_f = _fixed.friction_coefficient * (corners_N + _fixed.seal_contact_force)
    tol = 1e-12
    assert corners_F.min() * (1 + math.copysign(tol, -corners_F.min())) <= F
    assert F <= corners_F.max() * (1 + math.copysign(tol, corners_F.max()))
    assert corners_f.min() * (1 - tol) <= f <= corners_f.max() * (1 + tol)


# -- one kernel: the scalar hot path and the vector path agree; the diameter cache never goes stale --
KERNEL_ROUND_OFF = 1e-13
"""Relative difference [1] allowed between the scalar and vector paths: only the libm/numpy log and exp differ."""


@settings(max_examples=300)
@given(st.floats(0.05, 0.65), st.floats(-5.0, 5.0), st.sampled_from([None, 850.0, 1200.0]))
def test_scalar_and_vector_paths_agree(d, w, density):
    fmap = _fixed.copy(density=density or _fixed.metadata.reference_density)
    F, f, dp, clamped = fmap.evaluate(d, w)
    Fv, fv, dpv, cv = fmap.forces(d, w)
    assert not clamped and not bool(cv)
    assert F == pytest.approx(float(Fv), rel=KERNEL_ROUND_OFF, abs=0)
    assert f == pytest.approx(float(fv), rel=KERNEL_ROUND_OFF, abs=0)
    assert dp == pytest.approx(float(dpv), rel=KERNEL_ROUND_OFF, abs=0)


def test_diameter_cache_follows_every_change():
    """Interleaved diameters and copies give what a fresh map gives, to the bit."""
    points = [(0.3, 1.2), (0.41, 1.2), (0.3, -0.7), (0.3, 1.25), (0.9, 1.2), (0.3, 1.2), (0.02, 2.0)]
    shared = load_map("water")
    for d, w in points:
        assert shared.evaluate_slopes(d, w) == load_map("water").evaluate_slopes(d, w)
    crude = shared.copy(density=850.0)  # shares the cache state of `shared`
    F_water = shared.evaluate(0.3, 1.2)[0]
    assert crude.evaluate(0.3, 1.2)[0] == pytest.approx(F_water * 850.0 / shared.metadata.reference_density,
                                                        rel=1e-15)


def test_map_lookup_bench_runs():
    import subprocess
    import sys
    from pathlib import Path

    bench = Path(__file__).resolve().parent.parent / "bench" / "map_lookup.py"
    proc = subprocess.run([sys.executable, str(bench), "--calls", "200"], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip().splitlines()[-1].startswith("map_lookup: ratio")


def test_a_finer_map_round_trips_exactly(tmp_path):
    """Nodes 0.0005 m and 0.00025 m/s apart (4 decimals would merge them) and every value, to the bit."""
    d = 0.3 + 0.0005 * np.arange(5)
    w = 1.0 + 0.00025 * np.arange(7)
    fmap = build_map(fit_laws(), WATER, d, w)
    again = read_map(write_map(fmap, tmp_path / "fine.csv"))
    for a, b in ((again.d, fmap.d), (again.w, fmap.w), (again.driving_force_table, fmap.driving_force_table),
                 (again.seal_force_table, fmap.seal_force_table)):
        np.testing.assert_array_equal(a, b)
    assert again.metadata == fmap.metadata


def test_bundled_maps_are_parsed_once_and_handed_out_as_independent_copies(monkeypatch):
    import pig_model.mapio as mapio

    load_map("water")  # parsed (at the latest) here
    calls = []
    monkeypatch.setattr(mapio._parsed_maps, "parse", lambda *a, **k: calls.append(a))
    a = load_map("water")
    b = load_map("water", density=850.0)
    assert calls == []
    assert a is not b and a.density == a.metadata.reference_density and b.density == 850.0
    a.configure(density=1000.0)
    assert b.density == 850.0
    with pytest.raises(ValueError, match="read-only"):
        a.driving_force_table[0, 0] = 1.0


def test_a_copy_of_a_bundled_map_elsewhere_is_not_parsed_again(tmp_path, monkeypatch):
    """An FMU reads its own copy of a bundled map, from its resources: the same bytes, so the parse of the
    package's copy serves it (before, each copy was parsed in every ``pig-transit run``)."""
    import pig_model.mapio as mapio

    first = load_map("water")
    (tmp_path / "water.csv").write_bytes(bundled_map_path("water").read_bytes())
    calls = []
    monkeypatch.setattr(mapio._parsed_maps, "parse", lambda *a, **k: calls.append(a))
    copy = load_map("water", data_dir=tmp_path)
    assert calls == []
    np.testing.assert_array_equal(copy.driving_force_table, first.driving_force_table)


def test_a_map_read_in_batches_gives_the_floats_and_errors_of_row_by_row_reading(tmp_path):
    """A batch with a row that is not clean (here a quoted field) is read field by field, a clean one in one
    float pass: the same floats. A row wider than the header is refused, naming both widths."""
    rows = _rows(d_axis=(0.1, 0.2, 0.3), w_axis=(-1.0, -1 / 3, 0.0, 0.7, 1.0))
    clean = read_map(_write(tmp_path, rows))
    quoted = rows[:]
    quoted[4] = '"' + quoted[4].replace(",", '","') + '"'
    path = _write(tmp_path, quoted)
    assert '"' in path.read_text()
    again = read_map(path)
    for a, b in ((clean.driving_force_table, again.driving_force_table), (clean.seal_force_table,
                 again.seal_force_table), (clean.d, again.d), (clean.w, again.w)):
        np.testing.assert_array_equal(a, b)
    wide = rows[:]
    wide[2] += ",7"
    with pytest.raises(MapFormatError) as info:
        read_map(_write(tmp_path, wide))
    assert str(info.value) == f"map file {tmp_path / 'map.csv'}, line 7: 5 fields, header has 4"


def _faulty(rows: list[str], fault: str) -> list[str]:
    """``rows`` (nine, three diameters) with faults placed so that batches of 2 or 3 rows mix them."""
    rows = rows[:]
    if "grid" in fault:
        rows[3], rows[4] = rows[4], rows[3]  # out of order
    if "value" in fault:
        rows[5 if fault.startswith("grid") else 2] = rows[2].replace("0.1,", "0.1,nan,", 1).rsplit(",", 1)[0]
    if "meta" in fault:
        rows.insert(4, "# reference_density [g/cm3]: 1" if "bad" in fault else "# reference_density [kg/m3]: 998")
    if "quoted" in fault:
        rows[1] = '"' + rows[1].replace(",", '","') + '"'
    return rows


@pytest.mark.parametrize("fault", ["grid, then value", "value, then grid", "value, then bad meta",
                                   "grid, then bad meta", "bad meta", "good meta", "quoted, then grid", "quoted"])
@pytest.mark.parametrize("batch", [2, 3])
def test_batches_give_the_first_error_and_the_values_of_row_by_row_reading(tmp_path, monkeypatch, fault, batch):
    """Batches of rows (here 2 or 3 rows, so faults fall within and across them) give what batches of one
    row give, which is reading as the rows stream in: the same first error, or the same map."""
    import pig_model.tables as tables

    path = _write(tmp_path, _faulty(_rows(d_axis=(0.1, 0.2, 0.3)), fault))

    def read(size):
        monkeypatch.setattr(tables, "_BATCH", size)
        try:
            fmap = read_map(path)
        except MapFormatError as exc:
            return str(exc)
        return fmap.d.tolist(), fmap.w.tolist(), fmap.driving_force_table.tolist(), fmap.metadata

    streamed = read(1)
    assert read(batch) == streamed
    assert isinstance(streamed, str) == (fault not in ("good meta", "quoted")), streamed
    if fault == "good meta":
        assert streamed[3].reference_density == 998.0  # a metadata line among the rows is read


def test_steady_analysis_does_not_import_scipy():
    import subprocess
    import sys

    code = "import sys, pig_model.steady; print(sorted(m for m in sys.modules if m.split('.')[0] == 'scipy'))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60, check=True)
    assert out.stdout.strip() == "[]"


def test_a_changed_bundled_file_is_read_again(tmp_path):
    water = load_map("water")
    write_map(water, tmp_path / "water.csv")
    assert load_map("water", data_dir=tmp_path).metadata.medium == "water"
    text = (tmp_path / "water.csv").read_text().replace("# medium: water", "# medium: water_2")
    (tmp_path / "water.csv").write_text(text)
    os.utime(tmp_path / "water.csv", ns=(1, 1))  # a new stamp even within the clock's resolution
    assert load_map("water", data_dir=tmp_path).metadata.medium == "water_2"


@pytest.mark.parametrize("name", ["water", "crude_oil"])
def test_bundled_maps_kink_only_at_zero_slip_and_ends(name):
    """One power law per diameter along w (exponents equal across nodes to 5e-13): no interior kink but w = 0."""
    fmap = load_map(name)
    for d in (0.01, 0.05, 0.3, 0.305, 0.65, 0.9):
        assert fmap.slip_kinks(d) == (fmap.w_range[0], 0.0, fmap.w_range[1])


def test_a_changed_law_makes_its_nodes_kinks(tmp_path):
    """Raising F at one node (d = 0.1, w = 1) changes the laws of the two cells that share it; the cell
    [0, 0.5] next to zero slip continues the law of [0.5, 1], so 0.5 stays smooth."""
    w_axis = (-1.0, 0.0, 0.5, 1.0, 1.5, 2.0)
    rows = _rows(w_axis=w_axis)
    rows[3] = rows[3].replace(f",{1e4 / 0.1**4},", f",{1.2e4 / 0.1**4},")
    fmap = read_map(_write(tmp_path, rows))
    assert fmap.slip_kinks(0.15) == (-1.0, 0.0, 1.0, 1.5, 2.0)
    clean = read_map(_write(tmp_path, _rows(w_axis=w_axis)))
    assert clean.slip_kinks(0.15) == (-1.0, 0.0, 2.0)


@pytest.mark.parametrize("w", [-6.0, -4.95, -0.73, -0.05, 0.05, 0.6457, 1.0, 3.33, 4.99, 7.5])
def test_slip_law_is_the_scalar_lookup(crude, w):
    """The power law of a cell (the relaxation's quadrature form) against evaluate, inside and beyond the map."""
    fmap = crude.copy(density=900.0, friction_coefficient=0.4, seal_contact_force=3e4)
    for d in (0.05, 0.237, 0.3, 0.7):
        c_f, n_f, c_n, n_n, f2 = fmap.slip_law(d, w)
        F, f, _, _ = fmap.evaluate(d, w)
        assert c_f * abs(w) ** n_f == pytest.approx(F, rel=1e-12)
        assert c_n * abs(w) ** n_n + f2 == pytest.approx(f, rel=1e-12)


def test_the_readme_map_example_header_reads(tmp_path):
    """The metadata lines of README.md's "Force-map files" example, over the bundled crude map's rows, read
    as the values they show (a reader copying the example gets a map, not an error)."""
    from pathlib import Path

    readme = (Path(__file__).resolve().parents[1] / "README.md").read_text()
    example = readme.split("## Force-map files", 1)[1].split("```", 2)[1]
    meta = [line for line in example.splitlines() if line.startswith("# ")]
    rows = [line for line in bundled_map_path("crude_oil").read_text().splitlines() if not line.startswith("#")]
    path = tmp_path / "readme_map.csv"
    path.write_text("\n".join(meta + rows) + "\n")
    m = read_map(path).metadata
    assert (m.medium, m.reference_density, m.pipe_diameter, m.seal_force_exponent, m.friction_coefficient,
            m.seal_contact_force, m.source) == ("my_crude", 870.0, 0.9868, 0.93, 0.5, 48000.0, "my CFD campaign")
