"""Sweeps on a local Ray: one real sweep (two seeds, a failing trial, resume), spec errors, the aggregate."""

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from corridorsb3.learn.sweep import summarise
from conftest import one_line_exit_2 as _one_line_exit_2

pytest.importorskip("ray.tune", reason="the sweep tests need Ray Tune: pip install 'corridorsb3[sweep]'")

SMALL = """
fixed:
  total_timesteps: 600
  n_envs: 2
  n_steps: 64
  batch_size: 128
  n_epochs: 1
  eval_freq: 1000000
  policy_kwargs: {embed_dim: 16, n_heads: 2, net_arch: {pi: [32], vf: [32]}}
eval:
  agents: [2, 3]
  episodes: 2
"""


def _sweep(tmp_path, spec_text, *args, env=None):
    (tmp_path / "spec.yaml").write_text(spec_text)
    return subprocess.run([sys.executable, "-m", "corridorsb3.cli", "sweep", "spec.yaml", *args], cwd=tmp_path,
                          capture_output=True, text=True, timeout=600, env=env)



def _boom_plugin(tmp_path) -> dict:
    """The environment of a process that also finds a test-only plugin scenario, ``boom``, through its entry
    point; it fails when an episode starts."""
    plugin = tmp_path / "plugin"
    (plugin / "boomplugin-0.1.dist-info").mkdir(parents=True)
    (plugin / "boomplugin-0.1.dist-info" / "METADATA").write_text("Metadata-Version: 2.1\nName: boomplugin\n"
                                                                  "Version: 0.1\n")
    (plugin / "boomplugin-0.1.dist-info" / "entry_points.txt").write_text(
        "[corridorsb3.scenarios]\nboom = boomplugin:Boom\n")
    (plugin / "boomplugin.py").write_text(textwrap.dedent('''
        from dataclasses import dataclass

        import numpy as np

        from corridorsb3 import Corridor, Goal, Layout, Scenario


        @dataclass
        class Boom(Scenario):
            name = "boom"
            description = "fails at run time (sweep tests)"

            def make_layout(self):
                return Layout((Corridor(0.0, 800.0, -np.pi / 2, 1600.0),), (Goal(0.0, -1800.0),))

            def spawn(self, rng, n_agents, config):
                import os
                raise RuntimeError(f"boom: this test scenario cannot spawn (nice {os.nice(0)})")
        '''))
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(plugin), os.environ.get("PYTHONPATH", "")]))
    env.pop("RAY_worker_niceness", None)  # the sweep's own default is under test
    return env


@pytest.mark.slow
def test_a_sweep_with_a_failing_trial_then_resume(tmp_path):
    # One Ray sweep serves every check that needs one: two seeds of a real scenario, aggregated, and a plugin
    # scenario whose trial fails without stopping the others; then --resume on an interrupted sweep.
    env = _boom_plugin(tmp_path)
    spec = "grid:\n  scenario: [single, boom]\n  seed: [0, 1]\n" + SMALL
    r = _sweep(tmp_path, spec, "--out", "out", "--max-concurrent", "2", env=env)
    assert r.returncode == 0, r.stderr[-3000:]
    progress = [line for line in r.stderr.splitlines() if line.startswith("sweep: [")]
    assert len(progress) == 4 and sum(" ok " in line for line in progress) == 2
    out = tmp_path / "out"
    res = json.loads((out / "results.json").read_text())
    trials = {(t["config"]["scenario"], t["config"]["seed"]): t for t in res["trials"]}
    assert sorted(trials) == [("boom", 0), ("boom", 1), ("single", 0), ("single", 1)]
    for seed in (0, 1):
        t = trials[("single", seed)]
        assert t["status"] == "ok" and t["error"] is None and t["wall_time_s"] > 0 and t["aircraft"] == "paper"
        assert os.path.isfile(t["model"]) and [row["agents"] for row in t["rows"]] == [2, 3]
        assert {"conformance_pct", "success_pct", "delta_d_episode_median_m", "intervention_pct"} <= set(t["rows"][0])
        boom = trials[("boom", seed)]
        assert boom["status"] == "error" and "boom: this test scenario cannot spawn" in boom["error"]
        # Trials run at the driver's priority: Ray's default nice 15 starves them beside any busy process.
        assert f"(nice {os.nice(0)})" in boom["error"], boom["error"]
    assert trials[("single", 0)]["rows"] != trials[("single", 1)]["rows"]      # two seeds, two trainings
    agg = {a["config"]["scenario"]: a for a in res["aggregate"]}
    assert agg["single"]["n_seeds"] == 2 and agg["boom"]["n_seeds"] == 0 and "seed" not in agg["single"]["config"]
    c = agg["single"]["rows"][1]["conformance_pct"]
    vals = [trials[("single", s)]["rows"][1]["conformance_pct"] for s in (0, 1)]
    assert c["mean"] == pytest.approx(sum(vals) / 2) and min(vals) <= c["ci95_low"] <= c["ci95_high"] <= max(vals)
    assert res["ray"]["version"] and res["ray"]["resources"]["CPU"] >= 1
    assert "2 failed" in r.stdout
    md = (out / "results.md").read_text()
    assert "±" in md and "boom" in md and "| scenario=single | paper |" in md

    # Without --resume an existing sweep is never overwritten.
    line = _one_line_exit_2(_sweep(tmp_path, spec, "--out", "out", env=env))
    assert "--resume" in line
    # An interrupted sweep: one trial has no record. --resume runs it alone and keeps the others' files.
    first, second = (Path(trials[("single", s)]["model"]).parent for s in (0, 1))
    kept = (first / "result.json").stat().st_mtime_ns, (first / "model.zip").stat().st_mtime_ns
    (second / "result.json").unlink()
    r = _sweep(tmp_path, spec, "--out", "out", "--resume", env=env)
    assert r.returncode == 0, r.stderr[-3000:]
    assert "3 of 4 trials already recorded" in r.stderr
    assert len([line for line in r.stderr.splitlines() if line.startswith("sweep: [")]) == 1
    assert ((first / "result.json").stat().st_mtime_ns, (first / "model.zip").stat().st_mtime_ns) == kept
    assert (second / "result.json").is_file()
    assert len(json.loads((out / "results.json").read_text())["trials"]) == 4


@pytest.mark.parametrize("spec, words", [
    ("grid:\n  scenario: [single]\nfixd: {}\n", ["unknown key", "fixd"]),
    ("grid:\n  scenario: [single, nowhere]\n", ["trial 1", "unknown scenario 'nowhere'"]),
    ("grid:\n  n_agents: [3, 2.5]\n", ["trial 1", "n_agents"]),
    ("grid:\n  gamma: [0.99, 5]\n", ["gamma"]),
    ("grid:\n  seed: []\n", ["grid.seed"]),
    ("grid:\n  seed: [0]\nfixed: {seed: 1}\n", ["both in grid and in fixed"]),
    ("grid:\n  lerning_rate: [0.001]\n", ["lerning_rate"]),
    ("eval: {agents: [3, 5000]}\n", ["eval.agents"]),
    ("eval: {episodes: 0}\n", ["eval.episodes"]),
    ("eval: {episods: 3}\n", ["unknown eval key"]),
    ("[1, 2]\n", ["must be a mapping"]),
])
def test_spec_errors_before_anything_starts(tmp_path, spec, words):
    line = _one_line_exit_2(_sweep(tmp_path, spec, "--out", "out"))
    assert all(w in line for w in words), line
    assert not (tmp_path / "out").exists()


def test_summarise_over_seeds():
    s = summarise([1.0, 2.0, 3.0])
    assert s["mean"] == 2.0 and s["std"] == pytest.approx(1.0)
    assert 1.0 <= s["ci95_low"] < 2.0 < s["ci95_high"] <= 3.0
    assert summarise([1.0, 2.0, 3.0]) == s                       # seeded bootstrap: the same interval
    assert summarise([4.0]) == {"mean": 4.0, "std": 0.0, "ci95_low": 4.0, "ci95_high": 4.0}


def test_a_network_file_in_a_spec_is_named_by_its_absolute_path(tmp_path, monkeypatch):
    """Ray runs each trial in its own folder, so a relative network path is resolved when the spec is read."""
    import shutil

    from corridorsb3.learn.sweep import load_spec

    root = Path(__file__).resolve().parents[2]
    shutil.copy(root / "scenarios" / "networks" / "single.yaml", tmp_path / "net.yaml")
    (tmp_path / "spec.yaml").write_text("grid:\n  scenario: [net.yaml]\n  seed: [0]\n")
    monkeypatch.chdir(tmp_path)
    (trial,) = load_spec("spec.yaml").trials
    assert trial.scenario == str(tmp_path / "net.yaml")
    (tmp_path / "bad.yaml").write_text("corridors: []\ngoals: []\ninflows: []\n")
    (tmp_path / "spec2.yaml").write_text("grid:\n  scenario: [bad.yaml]\n")
    with pytest.raises(ValueError, match=r"trial 0 .*network .*bad\.yaml: corridors: must be a non-empty list"):
        load_spec("spec2.yaml")
