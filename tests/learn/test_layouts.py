"""A zip names its observation layout and the package builds that layout for it: layout 1 (before the
sequencing features) loads and flies as it did under the code that trained it."""

import json
from pathlib import Path

import numpy as np
import pytest

from corridorsb3 import make_env
from corridorsb3.analysis.evaluation import SB3Policy, evaluate_rows
from corridorsb3.learn.modelio import ModelFileError, load_policy, model_env, read_card
from corridorsb3.sim.observation import DEFAULT_LAYOUT, NODE_SLICES, ObservationLayout

DATA = Path(__file__).resolve().parents[1] / "data"
LAYOUT1_ZIP = DATA / "layout1_split.zip"


def test_layout_1_is_layout_2_without_the_sequencing_features():
    old, now = ObservationLayout(8, version=1), ObservationLayout(8)
    assert (old.node_dim, now.node_dim, old.size, now.size) == (8, 12, 98, 130)
    obs = np.arange(now.size, dtype=float)[None].repeat(2, axis=0)
    picked = obs[:, old.columns_in(now)]
    ego, nodes, mask = now.split(obs)
    keep = [c for name in ("rel_pos", "rel_vel", "rel_goal", "entity_type")
            for c in range(NODE_SLICES[name].start, NODE_SLICES[name].stop)]
    expected = np.concatenate([ego, nodes[..., keep].reshape(2, -1), mask], axis=1)
    assert np.array_equal(picked, expected)
    assert np.array_equal(now.columns_in(now), np.arange(now.size))


def test_unknown_layouts_are_one_line_errors():
    with pytest.raises(ValueError, match="version 7 is not one this corridorsb3 builds"):
        ObservationLayout(8, version=7)
    with pytest.raises(ValueError, match="max_nodes 8 cannot be built from one of 6"):
        ObservationLayout(8, version=1).columns_in(ObservationLayout(6))


def test_a_layout_1_zip_flies_as_the_code_that_trained_it():
    recorded = json.loads((DATA / "layout1_split_eval.json").read_text())   # commit 7bad997's own eval
    card = read_card(LAYOUT1_ZIP)
    assert card.obs_layout.version == 1 and card.older_layout and DEFAULT_LAYOUT == 2
    policy, card = load_policy(LAYOUT1_ZIP)
    rows, _ = evaluate_rows(SB3Policy(policy), "split", [3, 5], 10, seed=0, env=model_env(card))
    # The same flights: every count and rate exactly; distances up to the float rounding of the attention,
    # which since #22 sums its products directly instead of through einsum's batched matmuls (about 1e-6).
    for got, want in zip(rows, recorded["rows"]):
        for key in ("conformance_pct", "success_pct", "completion_s", "intervention_pct", "delta_d_count"):
            assert got[key] == pytest.approx(want[key], rel=1e-9, abs=1e-9), key
        for key in ("min_separation_m", "delta_d_episode_median_m", "delta_d_mean_m"):
            assert got[key] == pytest.approx(want[key], rel=1e-5), key
    # And through SB3's public predict, from the observations the env builds today (layout 2).
    env = make_env("split", n_agents=4, seed=1)
    obs, _ = env.reset(seed=1)
    actions, _ = policy.predict(np.stack([obs[a] for a in env.agents]), deterministic=True)
    assert actions.shape == (4, 2) and np.all(np.abs(actions) <= 1)


def test_a_layout_1_zip_cannot_be_trained_further(tmp_path):
    from corridorsb3.learn.train_config import load_hyperparams
    from corridorsb3.learn.training import train

    with pytest.raises(ModelFileError, match="reads observation layout version 1; it still flies"):
        train("split", load_hyperparams("split"), out=tmp_path / "m.zip", resume=LAYOUT1_ZIP, total_timesteps=10,
              progress=False, log=lambda m: None)
    assert not (tmp_path / "m.zip").exists()
