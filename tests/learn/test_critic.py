"""The centralised critic: its block (by hand), the training vector that carries it, and an actor that never
reads it."""

import gymnasium
import numpy as np
import pytest
import torch as th

from corridorsb3 import Goal, make_env
from corridorsb3.sim.engine import Fleet
from corridorsb3.learn.features import CentralCriticPolicy
from corridorsb3.learn.modelio import ModelFileError, parse_card, policy_class, policy_kwargs
from corridorsb3.sim.observation import ObservationLayout
from corridorsb3.sim.state import CRITIC_DIM, CRITIC_SLICES, CriticLayout
from corridorsb3.envs.vec import make_vec_env

from conftest import Placed, vertical_corridor

CS = CRITIC_SLICES


def _pair_fleet():
    # The pair of tests/test_observation.py: the ego at (0, 3000) flies south at 60 m/s, the other at
    # (200, 2000) north at 40 m/s; the corridor's entrance is at (0, 800), the goal at (0, -1800).
    scen = Placed(corridors=(vertical_corridor(1600.0),), goals=(Goal(0.0, -1800.0),),
                  pos=np.array([[0.0, 3000.0], [200.0, 2000.0]]), heading=np.array([-np.pi / 2, np.pi / 2]),
                  speed=np.array([60.0, 40.0]))
    fleet = Fleet(scen, 2, make_env(scen, n_agents=2).config)
    fleet.reset([0], [0])
    return fleet


def test_critic_block_by_hand():
    fleet = _pair_fleet()
    v_max = fleet.config.aircraft.v_max_mps
    lay = CriticLayout(4)
    block = fleet.critic_blocks(lay)
    assert block.shape == (2, 4 * CRITIC_DIM + 4) and block.dtype == np.float32
    rows = block[0, lay.rows].reshape(4, CRITIC_DIM)
    np.testing.assert_array_equal(block[0, lay.mask], [1, 1, 0, 0])
    ego, other = rows[0], rows[1]
    assert ego[CS["is_ego"]][0] == 1 and np.all(ego[CS["rel_pos"]] == 0) and np.all(ego[CS["rel_vel"]] == 0)
    # Facing south, body x points south and body y east: the goal 4800 m ahead, the other 1000 m ahead and
    # 200 m to the left, closing at 100 m/s; it is 1000 m ahead on the route.
    assert ego[CS["rel_target"]].tolist() == pytest.approx([4800 / 2000, 0.0], abs=1e-6)
    assert other[CS["rel_pos"]].tolist() == pytest.approx([1000 / 2000, 200 / 2000], abs=1e-6)
    assert other[CS["rel_vel"]].tolist() == pytest.approx([-100 / v_max, 0.0], abs=1e-6)
    assert other[CS["route_ahead"]][0] == pytest.approx(0.5, abs=1e-6)
    assert other[CS["phase"]].tolist() == [1, 0, 0] and other[CS["is_ego"]][0] == 0
    assert np.all(rows[2:] == 0)  # padding slots
    # Seen from the other aircraft, the ego is behind on the route.
    rows1 = block[1, lay.rows].reshape(4, CRITIC_DIM)
    assert rows1[0][CS["route_ahead"]][0] == pytest.approx(-0.5, abs=1e-6) and rows1[1][CS["is_ego"]][0] == 1


def test_an_arrived_aircraft_leaves_every_block():
    fleet = _pair_fleet()
    # The other aircraft, out of its corridor, flies onto the goal: the engine takes its arrival.
    fleet.place([1], [[0.0, -1790.0]], [-np.pi / 2], [40.0], phase=[3])
    fleet.step(np.zeros((2, 2)))
    assert fleet.active.tolist() == [True, False]
    block = fleet.critic_blocks(CriticLayout(2))
    lay = CriticLayout(2)
    np.testing.assert_array_equal(block[0, lay.mask], [1, 0])
    assert np.all(block[0, lay.rows].reshape(2, CRITIC_DIM)[1] == 0)
    assert np.all(block[1] == 0)


def test_a_block_too_small_for_the_fleet_is_refused():
    with pytest.raises(ValueError, match="do not fit"):
        _pair_fleet().critic_blocks(CriticLayout(1))
    with pytest.raises(ValueError, match="largest fleet"):
        make_vec_env("single", n_agents=[3, 5], n_envs=2, seed=0, critic_slots=3)
    with pytest.raises(ValueError, match="batched vector"):
        make_vec_env("single", n_agents=3, n_envs=2, seed=0, backend="supersuit", critic_slots=3)


@pytest.mark.parametrize("scenario", ["single", "split"])
def test_the_vector_with_a_critic_block_has_the_same_transitions(scenario):
    # Mixed sizes, arrivals and auto-resets: the local part of every observation (and terminal observation),
    # the rewards and the dones are those of the vector without the block.
    sizes = [3, 5]
    plain = make_vec_env(scenario, n_agents=sizes, n_envs=2, seed=4, monitor=False)
    crit = make_vec_env(scenario, n_agents=sizes, n_envs=2, seed=4, monitor=False, critic_slots=5)
    local = plain.observation_space.shape[0]
    assert crit.observation_space.shape == (local + CriticLayout(5).size,)
    np.testing.assert_array_equal(crit.reset()[:, :local], plain.reset())
    rng = np.random.default_rng(0)
    ended = 0
    for _ in range(400):
        act = rng.uniform(-1, 1, (plain.num_envs, 2)).astype(np.float32)
        o1, r1, d1, i1 = plain.step(act)
        o2, r2, d2, i2 = crit.step(act)
        np.testing.assert_array_equal(o2[:, :local], o1)
        np.testing.assert_array_equal(r2, r1)
        np.testing.assert_array_equal(d2, d1)
        for a, b in zip(i1, i2):
            if "terminal_observation" in a:
                ended += 1
                np.testing.assert_array_equal(b["terminal_observation"][:local], a["terminal_observation"])
                assert b["terminal_observation"].shape == (crit.observation_space.shape[0],)
        # Each block is the critic's view of its episode now, fresh episodes included.
        for g in crit.groups:
            np.testing.assert_array_equal(o2[g.rows, local:], g.fleet.critic_blocks(crit.critic_layout))
        # A flying aircraft's block always holds itself.
        mask = o2[:, local + CriticLayout(5).mask.start:]
        flying = o2[:, ObservationLayout(8).ego_slices["done"].start] == 0
        assert np.all(mask[flying].sum(axis=1) >= 1)
    assert ended > 0


def _policy(slots=5):
    meta = {"policy": "graph", "policy_kwargs": {"embed_dim": 16, "n_heads": 2, "critic": "central"},
            "critic_slots": slots, "obs_layout": ObservationLayout(8).to_dict()}
    size = ObservationLayout(8).size + CriticLayout(slots).size
    space = gymnasium.spaces.Box(-10, 10, (size,), np.float32)
    act = gymnasium.spaces.Box(-1, 1, (2,), np.float32)
    th.manual_seed(0)
    return policy_class(meta)(space, act, lr_schedule=lambda _: 3e-4, **policy_kwargs(meta)), size


def test_the_actor_never_reads_what_only_the_critic_sees():
    policy, size = _policy()
    assert isinstance(policy, CentralCriticPolicy)
    vec = make_vec_env("split", n_agents=5, n_envs=2, seed=1, critic_slots=5)
    obs = vec.reset()
    for _ in range(30):
        obs, *_ = vec.step(np.zeros((vec.num_envs, 2), np.float32))
    local = ObservationLayout(8).size
    changed = obs.copy()
    changed[:, local:] = np.random.default_rng(0).normal(size=(obs.shape[0], size - local))
    with th.no_grad():
        a = policy._predict(th.as_tensor(obs), deterministic=True)
        b = policy._predict(th.as_tensor(changed), deterministic=True)
        c = policy._predict(th.as_tensor(obs[:, :local]), deterministic=True)  # execution: local only
        v1, v2 = policy.predict_values(th.as_tensor(obs)), policy.predict_values(th.as_tensor(changed))
        logp1 = policy.evaluate_actions(th.as_tensor(obs), a)[1]
        logp2 = policy.evaluate_actions(th.as_tensor(changed), a)[1]
    assert th.equal(a, b) and th.equal(a, c) and th.equal(logp1, logp2)
    assert not th.allclose(v1, v2)  # the critic does see the block
    # No gradient of the actor's output reaches the block.
    x = th.as_tensor(obs).clone().requires_grad_(True)
    policy.get_distribution(x).distribution.mean.sum().backward()
    assert th.all(x.grad[:, local:] == 0) and th.any(x.grad[:, :local] != 0)


def test_the_critic_is_invariant_to_the_order_of_the_aircraft():
    policy, _ = _policy(slots=5)
    vec = make_vec_env("single", n_agents=5, n_envs=1, seed=2, critic_slots=5)
    obs = vec.reset()
    local, lay = ObservationLayout(8).size, CriticLayout(5)
    perm = np.array([3, 0, 4, 1, 2])
    shuffled = obs.copy()
    rows = obs[:, local:local + lay.rows.stop].reshape(-1, 5, CRITIC_DIM)
    shuffled[:, local:local + lay.rows.stop] = rows[:, perm].reshape(len(obs), -1)
    shuffled[:, local + lay.mask.start:] = obs[:, local + lay.mask.start:][:, perm]
    with th.no_grad():
        v1 = policy.predict_values(th.as_tensor(obs))
        v2 = policy.predict_values(th.as_tensor(shuffled))
    th.testing.assert_close(v1, v2, rtol=0, atol=1e-5)


@pytest.mark.parametrize("change, words", [
    ({"critic_slots": None}, "critic_slots"),
    ({"critic_slots": 0}, "critic_slots"),
    ({"policy_kwargs": {"critic": "global"}}, "policy_kwargs.critic"),
])
def test_a_bad_critic_description_is_one_line(tmp_path, change, words):
    meta = {"format": 1, "scenario": "single", "policy": "graph", "obs_layout": ObservationLayout(8).to_dict(),
            "policy_kwargs": {"critic": "central"}, "critic_slots": 3}
    meta.update(change)
    with pytest.raises(ModelFileError, match=words) as info:
        parse_card(meta, tmp_path / "m.zip")
    assert "\n" not in str(info.value)


@pytest.mark.parametrize("critic, actor_moves", [("local", True), ("separate", False)])
def test_only_a_shared_extractor_lets_the_value_loss_move_the_actor(critic, actor_moves):
    """One Adam step on the value loss alone: through the actor's extractor (``local``) it changes the actor's
    mean action; with the critic's own extractor (``separate``) the actor is untouched, bit for bit."""
    from stable_baselines3 import PPO

    from corridorsb3.learn.imitation import _value_parameters, actor_mean

    probe = make_env("single", n_agents=3)
    meta = {"policy": "graph", "obs_layout": probe.obs_layout.to_dict(), "critic_slots": 0,
            "policy_kwargs": {"embed_dim": 16, "n_heads": 2, "net_arch": {"pi": [32], "vf": [32]}, "critic": critic}}
    venv = make_vec_env("single", n_agents=3, n_envs=2, seed=3)
    model = PPO(policy_class(meta), venv, policy_kwargs=policy_kwargs(meta), seed=0, device="cpu")
    policy = model.policy
    assert policy.share_features_extractor is actor_moves
    assert (policy.vf_features_extractor is policy.pi_features_extractor) is actor_moves
    obs = th.as_tensor(np.stack([venv.reset() for _ in range(2)]).reshape(-1, venv.observation_space.shape[0]))
    with th.no_grad():
        before = actor_mean(policy, obs).clone()
    policy.optimizer.zero_grad()
    ((policy.predict_values(obs) - 50.0) ** 2).mean().backward()
    policy.optimizer.step()
    with th.no_grad():
        after = actor_mean(policy, obs)
    assert (not th.equal(before, after)) is actor_moves
    # What the warm start's value fit trains is the critic's own: the separate extractor is in it.
    own = {id(p) for p in _value_parameters(policy)}
    assert all(id(p) in own for p in policy.vf_features_extractor.parameters()) is not actor_moves


def test_a_separate_critic_is_checked_like_the_others():
    meta = {"policy": "graph", "obs_layout": ObservationLayout(max_nodes=8).to_dict(), "critic_slots": 0,
            "policy_kwargs": {"critic": "separate"}}
    assert policy_kwargs(meta)["share_features_extractor"] is False
    with pytest.raises(ModelFileError, match="local, separate, central"):
        policy_kwargs({**meta, "policy_kwargs": {"critic": "own"}})


def test_a_separate_critic_saves_and_reloads_with_its_own_extractor(tmp_path):
    """After a little PPO the two extractors differ, and a reloaded zip has both, each with its own weights."""
    from corridorsb3.learn.modelio import load_policy
    from corridorsb3.learn.train_config import load_hyperparams
    from corridorsb3.learn.training import train

    h = {"n_envs": 2, "n_steps": 64, "batch_size": 128, "n_epochs": 2, "eval_freq": 10**6, "eval_episodes": 1,
         "policy_kwargs": {"embed_dim": 16, "n_heads": 2, "net_arch": {"pi": [32], "vf": [32]}, "critic": "separate"}}
    hyper = {**load_hyperparams("single"), **h}
    out = tmp_path / "m.zip"
    train("single", hyper, out=out, seed=0, total_timesteps=800, progress=False, log=lambda m: None)
    policy, card = load_policy(out)
    assert card.policy_kwargs.critic == "separate" and not policy.share_features_extractor
    pi = dict(policy.pi_features_extractor.named_parameters())
    vf = dict(policy.vf_features_extractor.named_parameters())
    assert pi.keys() == vf.keys() and any(not th.equal(pi[k], vf[k]) for k in pi)
