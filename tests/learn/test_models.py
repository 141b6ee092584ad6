"""The shipped models: present, matching their manifest, loadable without unpickling, and flying through SB3's
public ``predict`` from the env's own observations."""

import hashlib
import json
from pathlib import Path

import numpy as np
import pytest
import torch as th

from corridorsb3 import make_env
from corridorsb3.analysis.evaluation import SB3Policy, run_episodes
from corridorsb3.analysis.metrics import compute_metrics
from corridorsb3.learn.modelio import load_policy, model_env

ROOT = Path(__file__).resolve().parents[2]
MANIFEST = json.loads((ROOT / "models" / "MANIFEST.json").read_text())


def test_the_manifest_lists_every_shipped_zip():
    shipped = sorted(str(p.relative_to(ROOT)) for p in (ROOT / "models").rglob("*.zip"))
    assert shipped == sorted(e["path"] for e in MANIFEST.values())


def _flown(entry: dict) -> str:
    """The scenario a shipped model flies: its name, or its network file (a path relative to the repository)."""
    from corridorsb3.sim.network import is_network_path

    return str(ROOT / entry["scenario"]) if is_network_path(entry["scenario"]) else entry["scenario"]


@pytest.mark.parametrize("key", sorted(MANIFEST))
def test_shipped_model(key):
    entry = MANIFEST[key]
    path = ROOT / entry["path"]
    assert hashlib.sha256(path.read_bytes()).hexdigest() == entry["sha256"]
    assert entry["commands"] and entry["commit"] and entry["timesteps"] > 0
    # The training budget, all stages together: 60 minutes per specialist; 4 hours for the generalist (#49; 3 until
    # then, #32), counting the run of the zip a fresh run started from (init_from), as the manifest records it.
    spent = entry["wall_time_s"] + entry.get("init_from_wall_time_s", 0.0)
    assert 0 < spent <= (4 * 3600 if entry["scenario"] == "random" else 3600)
    assert ("init_from_wall_time_s" in entry) == bool(entry.get("init_from"))
    assert [s["command"] for s in entry["stages"]] == entry["commands"] and entry["stages"][-1]["commit"] == \
        entry["commit"]
    policy, card = load_policy(path)
    assert card.scenario == entry["scenario"] and card.n_agents == entry["n_agents"]
    assert card.wall_time_s == entry["wall_time_s"] and card.timesteps == entry["timesteps"]
    env = model_env(card)
    assert env.aircraft == entry.get("aircraft", "paper")
    # Entries from before the settings name none: their models flew the package's metering and spawn.
    assert env.setting() == entry.get("setting", "paper" if entry.get("aircraft", "paper") == "paper" else "custom")
    tr = run_episodes(SB3Policy(policy), _flown(entry), 3, episodes=4, seed=123, env=env)
    m = compute_metrics(tr)
    # A trained model flies the route: a random or broken one arrives almost never.
    assert m.success_pct >= 50.0 and np.isfinite(m.conformance_pct)


@pytest.mark.parametrize("key", sorted(MANIFEST))
def test_shipped_model_flies_through_public_predict(key):
    entry = MANIFEST[key]
    policy, card = load_policy(ROOT / entry["path"])
    env = make_env(_flown(entry), n_agents=6, seed=5, **model_env(card).kwargs())
    obs, _ = env.reset(seed=5)
    full = policy.observation_space.shape[0]
    for _ in range(30):
        local = np.stack([obs[a] for a in env.agents])
        actions, _ = policy.predict(local, deterministic=True)       # what a user writes
        assert actions.shape == (len(env.agents), 2) and np.all(np.abs(actions) <= 1.0)
        # The same actions as the network's own forward pass on the input of its own layout: the older layout's
        # columns (OlderLayoutPolicy), or today's with a zero critic block (CentralCriticPolicy).
        if hasattr(policy, "built_columns"):
            model_input = local[:, policy.built_columns]
        else:
            model_input = np.concatenate([local, np.zeros((local.shape[0], full - local.shape[1]), np.float32)],
                                         axis=1)
        with th.no_grad():
            raw = policy._predict(th.as_tensor(model_input), deterministic=True).numpy()
        assert np.array_equal(actions, np.clip(raw, -1.0, 1.0))
        single, _ = policy.predict(local[0], deterministic=True)      # one observation, unbatched
        assert np.allclose(single, actions[0], atol=1e-6)
        obs, *_ = env.step({a: actions[k] for k, a in enumerate(env.agents)})
        if not env.agents:
            break
