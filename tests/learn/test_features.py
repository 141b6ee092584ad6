import gymnasium
import numpy as np
import pytest
import torch as th

from corridorsb3 import make_env
from corridorsb3.learn.features import GraphAttentionExtractor
from corridorsb3.sim.observation import ObservationLayout


def _space(k):
    return gymnasium.spaces.Box(-10, 10, shape=(ObservationLayout(k).size,), dtype=np.float32)


def _batch(k=8, b=16, seed=0, n_real=None):
    """Random observations with ``n_real`` (random per row if None) real nodes first, garbage after them."""
    lay = ObservationLayout(k)
    rng = np.random.default_rng(seed)
    obs = rng.normal(size=(b, lay.size)).astype(np.float32)
    ego, nodes, mask = lay.split(obs)
    ts = lay.node_slices["entity_type"]
    real = rng.integers(0, k + 1, b) if n_real is None else np.full(b, n_real)
    for r in range(b):
        types = rng.integers(0, 2, k)
        nodes[r, :, ts] = np.eye(2)[types]
        mask[r] = (np.arange(k) < real[r]).astype(np.float32)
    obs[:, lay.nodes] = nodes.reshape(b, -1)
    obs[:, lay.mask] = mask
    return obs, lay


@pytest.fixture
def ext():
    th.manual_seed(0)
    return GraphAttentionExtractor(_space(8), max_nodes=8, embed_dim=32, n_heads=4)


def test_output_shape(ext):
    obs, _ = _batch()
    assert ext(th.as_tensor(obs)).shape == (16, 64)


def test_permuting_nodes_changes_nothing(ext):
    obs, lay = _batch()
    ego, nodes, mask = lay.split(obs)
    perm = np.random.default_rng(1).permutation(8)
    moved = obs.copy()
    moved[:, lay.nodes] = nodes[:, perm].reshape(16, -1)
    moved[:, lay.mask] = mask[:, perm]
    a, b = ext(th.as_tensor(obs)), ext(th.as_tensor(moved))
    assert th.allclose(a, b, atol=1e-5)


def test_masked_padding_nodes_change_nothing(ext):
    obs, lay = _batch(n_real=3)
    noisy = obs.copy()
    ego, nodes, mask = lay.split(noisy)
    nodes[:, 3:] = np.random.default_rng(2).normal(size=nodes[:, 3:].shape) * 5
    noisy[:, lay.nodes] = nodes.reshape(16, -1)
    assert th.allclose(ext(th.as_tensor(obs)), ext(th.as_tensor(noisy)), atol=1e-6)
    # A layout with more padding slots, same weights: same output.
    big = GraphAttentionExtractor(_space(12), max_nodes=12, embed_dim=32, n_heads=4)
    big.load_state_dict(ext.state_dict())
    lay12 = ObservationLayout(12)
    wide = np.zeros((16, lay12.size), np.float32)
    wide[:, lay12.ego] = obs[:, lay.ego]
    n12 = np.zeros((16, 12, lay.node_dim), np.float32)
    n12[:, :8] = lay.split(obs)[1]
    m12 = np.zeros((16, 12), np.float32)
    m12[:, :8] = obs[:, lay.mask]
    wide[:, lay12.nodes] = n12.reshape(16, -1)
    wide[:, lay12.mask] = m12
    assert th.allclose(ext(th.as_tensor(obs)), big(th.as_tensor(wide)), atol=1e-5)


def test_no_neighbours_gives_no_nan(ext):
    obs, _ = _batch(n_real=0)
    x = th.as_tensor(obs, dtype=th.float32)
    out = ext(x)
    assert th.isfinite(out).all()
    out.sum().backward()
    assert all(th.isfinite(p.grad).all() for p in ext.parameters() if p.grad is not None)


def test_gradients_reach_every_parameter(ext):
    obs, _ = _batch(b=64)
    ext(th.as_tensor(obs)).pow(2).sum().backward()
    for name, p in ext.named_parameters():
        assert p.grad is not None and p.grad.abs().sum() > 0, name


def test_attention_uses_the_nodes(ext):
    obs, lay = _batch(n_real=4)
    moved = obs.copy()
    moved[:, lay.nodes.start] += 1.0  # first node's relative x
    assert not th.allclose(ext(th.as_tensor(obs)), ext(th.as_tensor(moved)))


def test_layout_mismatch_is_rejected():
    with pytest.raises(ValueError, match="does not match the layout"):
        GraphAttentionExtractor(_space(8), max_nodes=6)


@pytest.mark.slow  # trains PPO or runs the CLI in fresh processes
def test_policy_trained_with_3_runs_with_10():
    from stable_baselines3 import PPO

    from corridorsb3.analysis.evaluation import SB3Policy, run_episodes
    from corridorsb3.learn.architecture import Architecture, PolicyKwargs
    from corridorsb3.learn.modelio import policy_kwargs
    from corridorsb3.envs.vec import make_vec_env

    vec = make_vec_env("consecutive", n_agents=3, n_envs=2, seed=0)
    arch = Architecture(policy="graph", policy_kwargs=PolicyKwargs(embed_dim=16, n_heads=2),
                        obs_layout=ObservationLayout(8))
    model = PPO("MlpPolicy", vec, n_steps=64, batch_size=128, n_epochs=1, policy_kwargs=policy_kwargs(arch),
                seed=0, device="cpu")
    model.learn(64 * 6)
    tr = run_episodes(SB3Policy(model.policy), "consecutive", 10, episodes=2, seed=0)
    assert tr.pos.shape[2] == 10 and np.isfinite(tr.pos).all()
    env = make_env("consecutive", n_agents=10, seed=0)
    obs, _ = env.reset()
    act = SB3Policy(model.policy)(np.stack(list(obs.values())))
    assert act.shape == (10, 2)
