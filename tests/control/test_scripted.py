import numpy as np
import pytest

from corridorsb3 import make_env
from corridorsb3.control.scripted import ScriptedController


from conftest import fly_scripted as _fly


@pytest.mark.parametrize("name", ["single", "consecutive", "split"])
def test_layouts_are_flyable(name):
    """A lone aircraft under the scripted controller completes the route of every built-in layout, so the turns
    between corridors are within the aircraft's turn radius."""
    for seed in range(5):
        env = _fly(name, 1, seed)
        assert env.arrival_step[0] > 0, f"{name} seed {seed}"
        assert env.leg[0] == len(env.routes[0].corridors)


def test_controller_is_a_pure_function_of_observations():
    env = make_env("consecutive", n_agents=3, seed=0)
    ctrl = ScriptedController(env.config, env.obs_layout)
    obs, _ = env.reset()
    batch = np.stack(list(obs.values()))
    a = ctrl(batch)
    assert a.shape == (3, 2) and np.all(np.abs(a) <= 1)
    assert np.array_equal(a, ctrl(batch))
    assert np.array_equal(a[1], ctrl(batch[1:2])[0])
