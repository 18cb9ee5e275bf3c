"""The pig-transit command line."""

from pig_transit.cli import main


def test_steady_prints_table_and_writes_charts(tmp_path, capsys):
    assert main(["steady", "--medium", "water", "--flow-velocity", "2.8", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "stall diameter: 0.54" in out
    lines = [ln.split() for ln in out.splitlines() if ln.strip().startswith("0.")]
    speeds = [float(x[1]) for x in lines]
    assert len(speeds) == 13 and speeds == sorted(speeds, reverse=True)
    for name in ("design_chart.png", "force_balance.png"):
        data = (tmp_path / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 20_000


def test_steady_bad_input(capsys):
    assert main(["steady", "--flow-velocity", "-2", "--no-plots"]) == 2
    assert "flow_velocity = -2.0 m/s" in capsys.readouterr().err
    assert main(["steady", "--map", "/no/such/map.csv", "--no-plots"]) == 2
    assert "not a bundled map" in capsys.readouterr().err
