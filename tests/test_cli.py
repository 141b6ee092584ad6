import subprocess
import sys

import pytest

from corridorsb3.cli import main


def test_demo_prints_a_per_aircraft_summary(capsys):
    assert main(["demo", "--scenario", "single", "--agents", "3", "--seed", "0"]) == 0
    out = capsys.readouterr().out
    assert sum(l.startswith("aircraft_") for l in out.splitlines()) == 3
    assert "arrived:" in out


def test_demo_is_reproducible(capsys):
    main(["demo", "--scenario", "split", "--agents", "4", "--seed", "3"])
    a = capsys.readouterr().out
    main(["demo", "--scenario", "split", "--agents", "4", "--seed", "3"])
    assert capsys.readouterr().out == a


@pytest.mark.parametrize("argv, needle", [
    (["demo", "--scenario", "nowhere"], "available: consecutive, random, single, split"),
    (["demo", "--agents", "0"], "must be > 0"),
    (["demo", "--agents", "x"], "expected an integer"),
])
def test_usage_errors_exit_2_with_one_line(argv, needle):
    proc = subprocess.run([sys.executable, "-m", "corridorsb3.cli", *argv], capture_output=True, text=True)
    assert proc.returncode == 2
    lines = [l for l in proc.stderr.splitlines() if l.strip() and not l.startswith("usage:")]
    assert len(lines) == 1 and needle in lines[0], proc.stderr


def test_scenarios_lists_builtins(capsys):
    assert main(["scenarios"]) == 0
    out = capsys.readouterr().out
    for name in ("single", "consecutive", "split"):
        assert any(l.startswith(name) for l in out.splitlines())


def test_networks_sample_writes_a_file_that_checks_and_flies_as_drawn(tmp_path):
    from conftest import one_line_exit_2, run_cli_here

    from corridorsb3.sim.generator import RandomNetworks, sample_network
    from corridorsb3.sim.network import load_network

    out, png = tmp_path / "n.yaml", tmp_path / "n.png"
    r = run_cli_here("networks", "sample", "--seed", "4", "--out", str(out), "--png", str(png), "--agents", "3",
                     "--param", "inflows=[2,2]", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "wrote" in r.stdout and png.stat().st_size > 10_000
    net = load_network(out)
    space = RandomNetworks(inflows=[2, 2])
    space.validate()
    assert net.corridors == sample_network(space, 4).corridors and len(net.inflows) == 2
    assert run_cli_here("scenarios", "--check", str(out), cwd=tmp_path).returncode == 0
    before = out.read_text()
    one_line_exit_2(run_cli_here("networks", "sample", "--out", str(out), cwd=tmp_path), "exists", "--force")
    one_line_exit_2(run_cli_here("networks", "sample", "--out", str(out), "--force", "--param", "chain=[1,9]",
                                 cwd=tmp_path), "chain")
    one_line_exit_2(run_cli_here("networks", "sample", "--out", str(tmp_path / "x.yaml"), "--param", "bogus=1",
                                 cwd=tmp_path), "bogus", "inflows")
    assert out.read_text() == before and not (tmp_path / "x.yaml").exists()
    one_line_exit_2(run_cli_here("networks", "sample", "--out", str(tmp_path / "y.yaml"), "--png", str(tmp_path / "y.png"),
                                 "--agents", "400", cwd=tmp_path), "400")
    one_line_exit_2(run_cli_here("networks", "sample", "--out", str(tmp_path / "y.yaml"), "--seed", "-1", cwd=tmp_path),
                    "--seed", ">= 0")
    assert not (tmp_path / "y.yaml").exists() and not (tmp_path / "y.png").exists()
