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
              (("done",), ("terminated",), ("truncated",), (GROUP, "done"), (GROUP, "reward"), (GROUP, "observation"),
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
        ended_pz = not pz.agents
        assert out["done",][k, 0] == ended_pz, t
        assert out["terminated",][k, 0] == (ended_pz and not any(trunc.values())), t
        assert out["truncated",][k, 0] == (ended_pz and any(trunc.values())), t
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


def test_a_partial_reset_restarts_only_the_masked_copy():
    env = make_torchrl_env("consecutive", n_agents=3, num_envs=3, seed=2)
    td = env.reset()
    td[GROUP, "action"] = torch.zeros(3, 3, 2)
    for _ in range(5):
        td = step_mdp(env.step(td))
    pos = env.fleet.pos.copy()
    from tensordict import TensorDict

    fresh = env.reset(TensorDict({"_reset": torch.tensor([[False], [True], [False]])}, batch_size=[3]))
    assert env.fleet.step_count.tolist() == [5, 0, 5]
    np.testing.assert_array_equal(env.fleet.pos[[0, 1, 2, 6, 7, 8]], pos[[0, 1, 2, 6, 7, 8]])   # copies 0 and 2 fly on
    np.testing.assert_array_equal(fresh[GROUP, "observation"][1].numpy(), env.fleet.observations()[3:6])
    # Copy 1's generator continues: its second episode, not its first again.
    first = make_torchrl_env("consecutive", n_agents=3, num_envs=3, seed=2).reset()[GROUP, "observation"][1]
    assert not np.array_equal(fresh[GROUP, "observation"][1].numpy(), first.numpy())


def test_a_star_import_needs_no_torchrl():
    import subprocess
    import sys

    code = "import sys; sys.modules['torchrl'] = None; from corridorsb3 import *; print('ok')"
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0 and r.stdout.strip() == "ok", r.stderr
    code = "import sys; sys.modules['torchrl'] = None; import corridorsb3; corridorsb3.make_torchrl_env('single')"
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode != 0 and "[benchmarl] extra" in r.stderr
