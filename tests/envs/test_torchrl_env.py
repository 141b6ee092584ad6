"""The batched TorchRL env (the ``[benchmarl]`` extra): TorchRL's own spec check, and the training vector's
transitions copy for copy, resets included."""

import numpy as np
import pytest

pytest.importorskip("torchrl")
import torch  # noqa: E402
from torchrl.envs.utils import check_env_specs, step_mdp  # noqa: E402

from corridorsb3 import make_env  # noqa: E402
from corridorsb3.envs.fleet_vec import SEED_STRIDE, FleetVecEnv  # noqa: E402
from corridorsb3.envs.env import resolve  # noqa: E402
from corridorsb3.envs.torchrl_env import GROUP, make_torchrl_env  # noqa: E402


@pytest.mark.parametrize("scenario", ["single", "consecutive", "split", "random"])
def test_torchrl_checks_the_specs(scenario):
    env = make_torchrl_env(scenario, n_agents=3, num_envs=4, seed=0)
    check_env_specs(env)
    assert env.has_state == (scenario != "random")   # the global state encodes one layout


def _step(env, td):
    """One step, then the resets of the copies it ended: what the step returned (copied: a partial reset writes
    into the shared leaves) and the next root."""
    out = env.step(td)
    result = {key: out["next", *key].numpy().copy() for key in
              (("done",), ("truncated",), (GROUP, "done"), (GROUP, "reward"), (GROUP, "observation"),
               (GROUP, "info", "flying"))}
    return result, env.maybe_reset(step_mdp(out))


def _actions(rng, b, n):
    return np.clip(rng.normal(0.3, 0.8, (b, n, 2)), -1, 1).astype(np.float32)


def test_each_copy_flies_the_training_vectors_copy_resets_included():
    b, n, seed = 3, 3, 7
    overrides = {"episode_s": 40.0}   # 20 steps: some copies end by the time limit, and reset, within the test
    env = make_torchrl_env("consecutive", n_agents=n, num_envs=b, seed=seed, **overrides)
    scenario, config = resolve("consecutive", **overrides)
    vec = FleetVecEnv(scenario, [n] * b, config, seed=seed)
    td = env.reset()
    np.testing.assert_array_equal(td[GROUP, "observation"].numpy().reshape(b * n, -1), vec.reset())
    rng = np.random.default_rng(0)
    ended = np.zeros(b, dtype=int)
    for t in range(70):
        u = _actions(rng, b, n)
        td[GROUP, "action"] = torch.as_tensor(u)
        out, td = _step(env, td)
        obs, rew, dones, infos = vec.step(u.reshape(b * n, 2))
        done = out["done",].reshape(b)
        np.testing.assert_allclose(out[GROUP, "reward"].reshape(-1), rew, atol=1e-6, err_msg=t)
        np.testing.assert_array_equal(np.repeat(done, n), dones, err_msg=f"step {t}")
        np.testing.assert_array_equal(out[GROUP, "done"].reshape(b * n), dones, err_msg=f"step {t}")
        for k in np.flatnonzero(done):   # the last observation before the reset is the vector's terminal one
            terminal = np.stack([infos[k * n + i]["terminal_observation"] for i in range(n)])
            np.testing.assert_allclose(out[GROUP, "observation"][k], terminal, atol=1e-6)
            truncated = out["truncated",].reshape(b)[k]
            assert truncated == any(infos[k * n + i]["TimeLimit.truncated"] for i in range(n))
        np.testing.assert_allclose(td[GROUP, "observation"].numpy().reshape(b * n, -1), obs, atol=1e-6,
                                   err_msg=f"step {t}")
        ended += done
    assert (ended >= 1).all()   # every copy went through at least one reset


def test_copy_k_is_the_pettingzoo_env_of_its_seed_and_arrived_aircraft_are_masked():
    b, n, seed, k = 2, 3, 4, 1
    env = make_torchrl_env("single", n_agents=n, num_envs=b, seed=seed)
    pz = make_env("single", n_agents=n)
    obs, _ = pz.reset(seed=seed * SEED_STRIDE + k)
    td = env.reset()
    from corridorsb3.control.scripted import ScriptedController

    ctrl = ScriptedController(pz.config, pz.obs_layout)
    masked = False
    for t in range(400):
        rows = td[GROUP, "observation"].numpy()[k]
        for i, a in enumerate(pz.possible_agents):
            if a in pz.agents:
                np.testing.assert_allclose(rows[i], obs[a], atol=1e-6, err_msg=f"step {t}")
        if not pz.agents:
            break
        steer = np.asarray(ctrl(td[GROUP, "observation"].numpy().reshape(b * n, -1)), np.float32).reshape(b, n, 2)
        td[GROUP, "action"] = torch.as_tensor(steer)
        out, td = _step(env, td)
        obs, rew, term, trunc, _ = pz.step({a: steer[k, pz.agent_index(a)] for a in pz.agents})
        flying = out[GROUP, "info", "flying"][k, :, 0]
        reward = out[GROUP, "reward"][k, :, 0]
        for i, a in enumerate(pz.possible_agents):
            assert reward[i] == pytest.approx(rew.get(a, 0.0), abs=1e-6), (t, a)
            assert flying[i] == (a in pz.agents or (a in trunc and trunc[a])), (t, a)
        masked |= bool((~flying).any() and flying.any())
    assert masked   # some aircraft were masked while others still flew


def test_bad_sizes_are_refused_in_one_line():
    with pytest.raises(ValueError, match="num_envs must be"):
        make_torchrl_env("single", n_agents=3, num_envs=0)
    with pytest.raises(ValueError, match="n_agents"):
        make_torchrl_env("single", n_agents=0, num_envs=2)


def test_set_seed_restarts_every_copy_from_its_seed():
    a = make_torchrl_env("split", n_agents=3, num_envs=2, seed=1)
    a.reset()
    a.set_seed(9)
    b = make_torchrl_env("split", n_agents=3, num_envs=2, seed=9)
    np.testing.assert_array_equal(a.reset()[GROUP, "observation"].numpy(), b.reset()[GROUP, "observation"].numpy())
    c = make_torchrl_env("split", n_agents=3, num_envs=2, seed=10)
    assert not np.array_equal(c.reset()[GROUP, "observation"].numpy(), b.reset()[GROUP, "observation"].numpy())
