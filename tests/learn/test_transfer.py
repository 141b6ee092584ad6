"""init_from: a fresh run starts from a zip of another observation layout (corridorsb3.learn.transfer)."""

import dataclasses
from pathlib import Path

import numpy as np
import pytest
import torch as th

from corridorsb3.learn.modelio import ModelFileError, _policy_spaces, load_policy, policy_class, policy_kwargs, read_card
from corridorsb3.learn.transfer import column_map, transferred_state
from corridorsb3.sim.observation import LAYOUT_EGO_FEATURES, ObservationLayout

GENERAL = Path(__file__).parents[2] / "models" / "general.zip"


def _policy_of(arch):
    obs_space, act_space = _policy_spaces(arch)
    return policy_class(arch)(obs_space, act_space, lr_schedule=lambda _: 0.0, **policy_kwargs(arch))


def test_column_map_keeps_shared_features_by_name_and_zeroes_new_ones():
    cols = column_map(LAYOUT_EGO_FEATURES[2], LAYOUT_EGO_FEATURES[3])
    new = ObservationLayout(8, 3).ego_slices
    # Layout 2's ego: speed 0, heading 1-2, goal 3-4, reference 5-6, ... done 25 (written out, not derived).
    assert list(cols[new["speed"]]) == [0] and list(cols[new["heading"]]) == [1, 2]
    assert list(cols[new["next_gate"]]) == [3, 4]                       # the old goal's weights
    assert list(cols[new["reference"]]) == [5, 6] and list(cols[new["done"]]) == [25]
    for fresh in ("next_turn", "route_left", "limits"):
        assert (cols[new[fresh]] == -1).all(), fresh
    assert (cols == -1).sum() == 2 + 1 + 5 and sorted(cols[cols >= 0]) == list(range(26))


def test_a_transferred_policy_acts_as_its_source_on_the_features_both_layouts_share():
    """Layout-3 observations whose shared features (goal -> next_gate, rel_goal -> rel_gate) carry a layout-2
    observation's values give the source's actions and values, whatever the new features hold: they start at
    zero weight."""
    src_policy, card = load_policy(GENERAL)
    l2, l3 = card.obs_layout, ObservationLayout(8, 3)
    arch3 = dataclasses.replace(card, obs_layout=l3)
    policy3 = _policy_of(arch3)
    policy3.load_state_dict(transferred_state(GENERAL, l3, policy3.state_dict()))
    policy3.set_training_mode(False)
    rng = np.random.default_rng(0)
    o2 = rng.uniform(-1, 1, (64, l2.size)).astype(np.float32)
    o2[:, l2.mask] = rng.random((64, 8)) < 0.7
    o3 = rng.uniform(-1, 1, (64, l3.size)).astype(np.float32)   # the new features: anything
    ego = column_map(LAYOUT_EGO_FEATURES[2], LAYOUT_EGO_FEATURES[3])
    keep = ego >= 0
    o3[:, np.flatnonzero(keep)] = o2[:, ego[keep]]
    o3[:, l3.nodes] = o2[:, l2.nodes]       # node features map one to one (rel_goal -> rel_gate in place)
    o3[:, l3.mask] = o2[:, l2.mask]
    with th.no_grad():
        a2 = src_policy.get_distribution(th.as_tensor(o2)).distribution.mean
        a3 = policy3.get_distribution(th.as_tensor(o3)).distribution.mean
        v2, v3 = src_policy.predict_values(th.as_tensor(o2)), policy3.predict_values(th.as_tensor(o3))
    np.testing.assert_allclose(a3.numpy(), a2.numpy(), atol=1e-5)
    np.testing.assert_allclose(v3.numpy(), v2.numpy(), atol=1e-4)
    # The new features do change nothing yet: zero weights.
    o3b = o3.copy()
    o3b[:, np.flatnonzero(~keep)] = 0.0
    with th.no_grad():
        a3b = policy3.get_distribution(th.as_tensor(o3b)).distribution.mean
    np.testing.assert_allclose(a3b.numpy(), a3.numpy(), atol=1e-6)


def test_another_architecture_or_node_count_is_refused():
    card = read_card(GENERAL)
    wider = dataclasses.replace(card, obs_layout=ObservationLayout(8, 3),
                                policy_kwargs=dataclasses.replace(card.policy_kwargs, embed_dim=16))
    with pytest.raises(ModelFileError, match="another architecture"):
        transferred_state(GENERAL, wider.obs_layout, _policy_of(wider).state_dict())
    other_k = dataclasses.replace(card, obs_layout=ObservationLayout(6, 3))
    with pytest.raises(ModelFileError, match="nodes"):
        transferred_state(GENERAL, other_k.obs_layout, _policy_of(other_k).state_dict())


def _general_hyper(**extra):
    from corridorsb3.learn.train_config import load_hyperparams

    card = read_card(GENERAL)
    h = load_hyperparams("single")
    h.update({"n_envs": 2, "n_steps": 64, "batch_size": 128, "n_epochs": 1, "eval_freq": 10**6, "n_agents": 3,
              "policy_kwargs": dataclasses.asdict(card.policy_kwargs), "init_from": str(GENERAL),
              "env": {"observation": {"layout": 3}}})
    h.update(extra)
    return h


@pytest.mark.slow
def test_a_run_starts_from_the_zip_and_records_it(tmp_path):
    from corridorsb3.learn.training import train

    out = tmp_path / "m.zip"
    lines = []
    train("single", _general_hyper(), out=out, seed=0, total_timesteps=100, progress=False, log=lines.append)
    assert any(f"starting from the weights of {GENERAL}" in line for line in lines)
    card = read_card(out)
    assert card.obs_layout == ObservationLayout(8, 3) and card.hyperparams.init_from == str(GENERAL)
    # A resumed stage keeps its own weights (init_from is the fresh run's), and may not change the layout.
    with pytest.raises(ModelFileError, match="layout"):
        train("single", {"env": {"observation": {"layout": 2}}}, out=tmp_path / "m2.zip", seed=0, resume=out,
              total_timesteps=10**6, progress=False, log=lambda m: None)


def test_a_missing_or_incompatible_init_zip_is_one_line(tmp_path):
    from corridorsb3.learn.training import plan_run

    with pytest.raises(ValueError, match="init_from"):
        plan_run("single", _general_hyper(init_from="nowhere.yaml"), tmp_path / "m.zip")
    with pytest.raises(ModelFileError, match="does not exist|no such|not found"):
        plan_run("single", _general_hyper(init_from=str(tmp_path / "none.zip")), tmp_path / "m.zip")
    other = _general_hyper(policy_kwargs={"embed_dim": 16, "n_heads": 2, "net_arch": {"pi": [32], "vf": [32]}})
    with pytest.raises(ModelFileError, match="another policy architecture"):
        plan_run("single", other, tmp_path / "m.zip")
