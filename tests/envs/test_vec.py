import numpy as np
import pytest
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback

from corridorsb3 import Goal
from corridorsb3.sim.observation import EGO_SLICES
from corridorsb3.envs.vec import make_vec_env

from conftest import Placed, vertical_corridor

DONE = EGO_SLICES["done"].start


def _copy_rollouts(vec, steps, n_agents, seed=0):
    """Observations ``(steps+1, num_envs, size)`` under seeded random actions."""
    rng = np.random.default_rng(seed)
    out = [vec.reset()]
    for _ in range(steps):
        obs, *_ = vec.step(rng.uniform(-1, 1, (vec.num_envs, 2)).astype(np.float32))
        out.append(obs)
    return np.array(out)


@pytest.mark.parametrize("backend, num_cpus", [("supersuit", 1), ("supersuit", 2), ("batched", 1)])
def test_every_copy_gets_its_own_episodes(backend, num_cpus):
    vec = make_vec_env("single", n_agents=3, n_envs=4, seed=0, num_cpus=num_cpus, backend=backend)
    try:
        obs = _copy_rollouts(vec, 20, 3)
    finally:
        vec.close()
    per_copy = obs.reshape(obs.shape[0], 4, 3, -1)
    for a in range(4):
        for b in range(a + 1, 4):
            assert not np.allclose(per_copy[:, a], per_copy[:, b]), (a, b)


def test_processes_do_not_change_the_episodes():
    one = make_vec_env("split", n_agents=2, n_envs=4, seed=5, num_cpus=1, backend="supersuit")
    two = make_vec_env("split", n_agents=2, n_envs=4, seed=5, num_cpus=2, backend="supersuit")
    try:
        assert np.array_equal(_copy_rollouts(one, 10, 2), _copy_rollouts(two, 10, 2))
    finally:
        one.close(), two.close()


def _placed_vec(n_far: int, backend: str = "batched"):
    """Aircraft 0 arrives within a few steps; ``n_far`` others fly away from the corridor and never arrive."""
    cor = vertical_corridor(100.0)
    pos = [[0.0, 110.0]] + [[3000.0 + 600 * k, 3000.0] for k in range(n_far)]
    heading = [-np.pi / 2] + [np.pi / 2] * n_far
    scen = Placed(corridors=(cor,), goals=(Goal(0.0, -300.0),), pos=np.array(pos), heading=np.array(heading),
                  speed=np.full(len(pos), 60.0))
    return make_vec_env(scen, n_agents=len(pos), n_envs=1, seed=0, episode_s=20, backend=backend)


@pytest.mark.parametrize("backend", ["supersuit", "batched"])
def test_finished_aircraft_are_frozen_and_time_limit_is_a_truncation(backend):
    vec = _placed_vec(1, backend)
    vec.reset()
    straight = np.tile([0.0, -1.0 / 3.0], (2, 1)).astype(np.float32)
    arrived_at = None
    for t in range(20):
        obs, rew, dones, infos = vec.step(straight)
        if arrived_at is None and rew[0] > 5:
            arrived_at = t
        elif arrived_at is not None and t < 19:
            assert rew[0] == 0.0 and obs[0, DONE] == 1.0 and not dones[0]
            assert (obs[0, :DONE] == 0).all()
        if t < 19:
            assert not dones.any()
    assert arrived_at is not None and arrived_at < 10
    assert dones.all()
    assert infos[0]["TimeLimit.truncated"] is False       # arrived: a real termination
    assert infos[1]["TimeLimit.truncated"] is True        # still flying at the limit: bootstrap
    assert "terminal_observation" in infos[1]
    assert "episode" in infos[0] and "episode" in infos[1]  # VecMonitor statistics, per aircraft


@pytest.mark.parametrize("backend", ["supersuit", "batched"])
def test_all_arrived_is_a_termination(backend):
    vec = _placed_vec(0, backend)
    vec.reset()
    for t in range(20):
        _, _, dones, infos = vec.step(np.array([[0.0, -1.0 / 3.0]], np.float32))
        if dones.any():
            break
    assert t < 10 and infos[0]["TimeLimit.truncated"] is False


class _Rollouts(BaseCallback):
    def __init__(self):
        super().__init__()
        self.obs = []

    def _on_step(self):
        return True

    def _on_rollout_end(self):
        self.obs.append(self.model.rollout_buffer.observations.copy())
        self.obs.append(self.model.rollout_buffer.actions.copy())


def _ppo_rollouts(seed, backend):
    vec = make_vec_env("consecutive", n_agents=2, n_envs=2, seed=None, backend=backend)
    model = PPO("MlpPolicy", vec, n_steps=16, batch_size=32, n_epochs=1, seed=seed, device="cpu")
    cb = _Rollouts()
    model.learn(10 * 16 * 4, callback=cb)
    return cb.obs


@pytest.mark.slow  # trains PPO or runs the CLI in fresh processes
@pytest.mark.parametrize("backend", ["supersuit", "batched"])
def test_ppo_seed_reproduces_the_first_ten_rollouts(backend):
    a, b, c = _ppo_rollouts(3, backend), _ppo_rollouts(3, backend), _ppo_rollouts(4, backend)
    assert len(a) == 20
    assert all(np.array_equal(x, y) for x, y in zip(a, b))
    assert not np.allclose(a[0], c[0])


@pytest.mark.parametrize("backend", ["supersuit", "batched"])
def test_own_seed_argument_reproduces(backend):
    a = _copy_rollouts(make_vec_env("single", 3, 2, seed=9, backend=backend), 5, 3)
    b = _copy_rollouts(make_vec_env("single", 3, 2, seed=9, backend=backend), 5, 3)
    c = _copy_rollouts(make_vec_env("single", 3, 2, seed=10, backend=backend), 5, 3)
    assert np.array_equal(a, b) and not np.allclose(a, c)


@pytest.mark.parametrize("backend", ["supersuit", "batched"])
def test_mixed_fleet_sizes_share_one_vector(backend):
    from corridorsb3 import make_env

    vec = make_vec_env("single", n_agents=[2, 4], n_envs=3, seed=7, backend=backend)
    try:
        assert vec.num_envs == 2 + 4 + 2
        obs = _copy_rollouts(vec, 5, None)
        # Each copy is the env of its size seeded like copy k of a single-size vector: seed * stride + k.
        from corridorsb3.envs.vec import SEED_STRIDE
        starts = [0, 2, 6]
        for k, (n, start) in enumerate(zip([2, 4, 2], starts)):
            ref, _ = make_env("single", n_agents=n).reset(seed=7 * SEED_STRIDE + k)
            assert np.allclose(obs[0, start:start + n], np.array([ref[a] for a in sorted(ref)]), atol=1e-6), k
        assert not np.allclose(obs[:, 0:2], obs[:, 6:8])  # same size, different copy: different episodes
    finally:
        vec.close()
    again = make_vec_env("single", n_agents=[2, 4], n_envs=3, seed=7, backend=backend)
    try:
        assert np.array_equal(obs, _copy_rollouts(again, 5, None))
    finally:
        again.close()


def test_mixed_fleet_bad_input():
    with pytest.raises(ValueError, match="one process"):
        make_vec_env("single", n_agents=[2, 3], n_envs=2, num_cpus=2, backend="supersuit")
    with pytest.raises(ValueError, match="one process"):
        make_vec_env("single", n_agents=3, n_envs=2, num_cpus=2, backend="batched")
    with pytest.raises(ValueError, match="unknown vector backend"):
        make_vec_env("single", n_agents=3, n_envs=2, backend="gym")
    with pytest.raises(ValueError, match="at least as many env copies"):
        make_vec_env("single", n_agents=[2, 3, 4], n_envs=2)
    with pytest.raises(ValueError, match=r"integer in 1\.\.2000"):
        make_vec_env("single", n_agents=[0, 3], n_envs=2)
    with pytest.raises(ValueError, match=r"integer in 1\.\.2000"):
        make_vec_env("single", n_agents=2.5, n_envs=2)
