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
    (["demo", "--scenario", "nowhere"], "available: consecutive, single, split"),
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
