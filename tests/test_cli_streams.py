"""Streams (#48) from the command line, as a user runs them: eval, plot, demo and scenarios --check."""

from __future__ import annotations

import json
from pathlib import Path

from conftest import run_cli, run_cli_here

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = str(ROOT / "scenarios" / "networks" / "two-inflows-stream.yaml")
CITY = str(ROOT / "tests" / "data" / "networks" / "city-18-stream.yaml")


def _short(tmp_path: Path, source: str, seconds: int) -> str:
    """``source`` with its episode cut to ``seconds`` (a test flies minutes, not an hour)."""
    text = Path(source).read_text().replace("episode_s: 3600", f"episode_s: {seconds}")
    path = tmp_path / Path(source).name
    path.write_text(text)
    return str(path)


def test_check_reports_the_offered_rate_and_the_slots():
    res = run_cli_here("scenarios", "--check", CITY, cwd=ROOT)
    assert res.returncode == 0, res.stderr
    assert "18 corridors" in res.stdout
    assert "stream: offered 180 aircraft/h (west 60, south 60, north 60), 60 slots, 3600 s" in res.stdout


def test_eval_of_a_stream_accounts_for_every_aircraft(tmp_path):
    net = _short(tmp_path, CITY, 900)
    out = tmp_path / "rows.json"
    res = run_cli("eval", "--policy", "sequencer", "--scenario", net, "--episodes", "2", "--json", str(out),
                  "--no-progress", cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    assert "offer/h" in res.stdout and "thru/h" in res.stdout and "delay s" in res.stdout
    row = json.loads(out.read_text())["rows"][0]
    assert row["agents"] == 60                      # the file's slots, without --agents
    assert row["spawned"] == row["arrived"] + row["aloft_at_end"] + row["removed"]
    assert row["requested"] == row["spawned"] + row["queued_at_end"]
    assert row["offered_per_h"] == 180 and row["arrived"] > 0 and row["delay_s"] is not None


def test_plot_of_a_stream_draws_density_or_a_window(tmp_path):
    net = _short(tmp_path, EXAMPLE, 300)
    for extra, name in (((), "d.png"), (("--window", "100", "200"), "w.png")):
        res = run_cli_here("plot", "--policy", "sequencer", "--scenario", net, "--out", str(tmp_path / name),
                           *extra, cwd=tmp_path)
        assert res.returncode == 0, res.stderr
        assert (tmp_path / name).stat().st_size > 10_000
    res = run_cli_here("plot", "--policy", "sequencer", "--scenario", net, "--out", str(tmp_path / "g.png"),
                       "--gif", str(tmp_path / "g.gif"), cwd=tmp_path)
    assert res.returncode == 2 and "--gif animates a fixed fleet" in res.stderr
    assert not (tmp_path / "g.png").exists() and not (tmp_path / "g.gif").exists()
    res = run_cli_here("plot", "--policy", "sequencer", "--scenario", "single", "--window", "0", "10",
                       "--out", str(tmp_path / "f.png"), cwd=tmp_path)
    assert res.returncode == 2 and "--window draws part of a stream" in res.stderr
    assert "Traceback" not in res.stderr


def test_demo_of_a_stream_reports_each_inflow(tmp_path):
    net = _short(tmp_path, EXAMPLE, 600)
    res = run_cli_here("demo", "--scenario", net, cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    assert "a stream of 120 aircraft/h in 20 slots" in res.stdout
    lines = res.stdout.splitlines()
    assert lines[1].startswith("requested ") and "= arrived" in lines[1]
    assert [line.split()[0] for line in lines[3:]] == ["west", "south"]
