"""The shipped models: present, matching their manifest, loadable without unpickling, and flying."""

import hashlib
import json
from pathlib import Path

import numpy as np
import pytest

from corridorsb3.analysis.evaluation import SB3Policy, run_episodes
from corridorsb3.analysis.metrics import compute_metrics
from corridorsb3.learn.modelio import load_policy

ROOT = Path(__file__).resolve().parents[2]
MANIFEST = json.loads((ROOT / "models" / "MANIFEST.json").read_text())


@pytest.mark.parametrize("name", ["single", "consecutive", "split"])
def test_shipped_model(name):
    entry = MANIFEST[name]
    path = ROOT / entry["path"]
    assert hashlib.sha256(path.read_bytes()).hexdigest() == entry["sha256"]
    assert entry["commands"] and entry["commit"] and entry["timesteps"] > 0
    assert 0 < entry["wall_time_s"] <= 3600  # the training budget: 60 minutes per model, all stages together
    assert [s["command"] for s in entry["stages"]] == entry["commands"] and entry["stages"][-1]["commit"] == \
        entry["commit"]
    policy, meta = load_policy(path)
    assert meta["scenario"] == name and meta["n_agents"] == entry["n_agents"]
    assert meta["wall_time_s"] == entry["wall_time_s"] and meta["timesteps"] == entry["timesteps"]
    tr = run_episodes(SB3Policy(policy), name, 3, episodes=4, seed=123, env_kwargs=meta.get("env") or {})
    m = compute_metrics(tr)
    # A trained model flies the route: a random or broken one arrives almost never.
    assert m.success_pct >= 50.0 and np.isfinite(m.conformance_pct)
