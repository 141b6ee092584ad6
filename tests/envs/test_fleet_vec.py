"""The batched training vector gives exactly the SuperSuit reference path's transitions."""

import numpy as np
import pytest

from corridorsb3 import Goal
from corridorsb3.envs.fleet_vec import FleetVecEnv
from corridorsb3.envs.vec import make_vec_env

from conftest import Placed, vertical_corridor


def _record(vec, steps, action_seed=0):
    """Everything a learner sees, step by step, under seeded random actions (some outside [-1, 1])."""
    rng = np.random.default_rng(action_seed)
    out = {"reset": vec.reset(), "obs": [], "rew": [], "done": [], "trunc": [], "terminal": [], "episode": []}
    for _ in range(steps):
        obs, rew, done, infos = vec.step(np.clip(rng.normal(0, 0.8, (vec.num_envs, 2)), -1, 1).astype(np.float32))
        out["obs"].append(obs), out["rew"].append(rew), out["done"].append(done)
        out["trunc"].append([info.get("TimeLimit.truncated") for info in infos])
        out["terminal"].append([info.get("terminal_observation") for info in infos])
        out["episode"].append([(info["episode"]["r"], info["episode"]["l"]) if "episode" in info else None
                               for info in infos])
    vec.close()
    return out


def _assert_same(a, b):
    assert a["reset"].dtype == b["reset"].dtype == np.float32
    np.testing.assert_array_equal(a["reset"], b["reset"])
    for t in range(len(a["obs"])):
        np.testing.assert_allclose(a["obs"][t], b["obs"][t], rtol=0, atol=1e-6, err_msg=f"step {t}")
        np.testing.assert_allclose(a["rew"][t], b["rew"][t], rtol=1e-6, atol=1e-6, err_msg=f"step {t}")
        np.testing.assert_array_equal(a["done"][t], b["done"][t], err_msg=f"step {t}")
        assert a["trunc"][t] == b["trunc"][t], t
        for x, y in zip(a["terminal"][t], b["terminal"][t]):
            assert (x is None) == (y is None), t
            if x is not None:
                np.testing.assert_allclose(x, y, rtol=0, atol=1e-6)
        for x, y in zip(a["episode"][t], b["episode"][t]):
            assert (x is None) == (y is None), t
            if x is not None:
                assert x[1] == y[1] and x[0] == pytest.approx(y[0], abs=1e-4)


@pytest.mark.parametrize("scenario, n_agents, n_envs", [
    ("single", 3, 4),
    ("split", 3, 4),
    ("consecutive", [2, 5, 3], 5),   # mixed sizes: one Fleet per size, copies interleaved in the vector
])
def test_same_transitions_as_supersuit(scenario, n_agents, n_envs):
    ref = _record(make_vec_env(scenario, n_agents, n_envs, seed=4, backend="supersuit"), 420)
    new = _record(make_vec_env(scenario, n_agents, n_envs, seed=4, backend="batched"), 420)
    _assert_same(ref, new)
    ends = np.array(new["done"]).sum(axis=0)
    assert (ends >= 2).all()        # every copy went through at least two episode ends


def _arrivals(backend):
    """Four copies in which aircraft 0 arrives at once and aircraft 1 or 2 only sometimes."""
    cor = vertical_corridor(100.0)
    pos = [[0.0, 110.0], [0.0, 900.0], [2500.0, 2500.0]]
    scen = Placed(corridors=(cor,), goals=(Goal(0.0, -300.0),), pos=np.array(pos),
                  heading=np.array([-np.pi / 2, -np.pi / 2, np.pi / 2]), speed=np.full(3, 60.0))
    return make_vec_env(scen, n_agents=3, n_envs=4, seed=2, episode_s=30, backend=backend)


def test_same_terminations_and_truncations_as_supersuit():
    ref, new = _record(_arrivals("supersuit"), 200), _record(_arrivals("batched"), 200)
    _assert_same(ref, new)
    flags = [f for step in new["trunc"] for f in step if f is not None]
    assert True in flags and False in flags   # both time-limit ends and arrivals occurred


def test_seed_method_and_infos():
    vec = make_vec_env("single", 3, 2, seed=None, monitor=False)
    assert isinstance(vec, FleetVecEnv) and vec.num_envs == 6
    vec.seed(11)
    first = vec.reset()
    np.testing.assert_array_equal(first, make_vec_env("single", 3, 2, seed=11, monitor=False).reset())
    assert not np.array_equal(first, make_vec_env("single", 3, 2, seed=12, monitor=False).reset())
    for _ in range(3):
        _, _, dones, infos = vec.step(np.zeros((6, 2), np.float32))
        assert not dones.any() and all(info == {} for info in infos)
    assert vec.get_attr("render_mode") == [None] * 6 and vec.env_is_wrapped(object) == [False] * 6
    with pytest.raises(AttributeError, match="batched engine"):
        vec.env_method("render")


def test_vector_state_is_each_copys_episode_state():
    from corridorsb3 import make_env

    vec = make_vec_env("consecutive", 3, 2, seed=6, monitor=False)
    vec.reset()
    st = vec.state()
    assert st.shape == (6, make_env("consecutive", n_agents=3).state_space.shape[0])
    for k in range(2):
        env = make_env("consecutive", n_agents=3)
        env.reset(seed=6 * 100_003 + k)
        for i in range(3):
            np.testing.assert_array_equal(st[3 * k + i], env.state())
    with pytest.raises(ValueError, match="one fleet size"):
        make_vec_env("single", [2, 3], 2, monitor=False).state()
