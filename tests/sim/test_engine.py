import numpy as np
import pytest

from corridorsb3 import make_env
from corridorsb3.control.scripted import ScriptedController
from corridorsb3.envs.env import make_fleet
from corridorsb3.analysis.evaluation import run_episodes


@pytest.mark.parametrize("name", ["single", "split"])
def test_episodes_stepped_together_do_not_interact(name):
    """B episodes in one Fleet give exactly what B separate envs give, under the same actions."""
    n, b, seeds = 4, 3, [11, 12, 13]
    fleet = make_fleet(name, n_agents=n, n_envs=b)
    fleet.reset(range(b), seeds)
    envs = [make_env(name, n_agents=n) for _ in range(b)]
    for env, s in zip(envs, seeds):
        env.reset(seed=s)
    rng = np.random.default_rng(0)
    for _ in range(150):
        u = rng.uniform(-1, 1, (b * n, 2))
        u[::2] = [0.2, 1.0]  # some aircraft fly on, so that episodes meet corridors and each other
        for k, env in enumerate(envs):
            if env.agents:
                env.step({a: u[k * n + env.agent_index(a)] for a in env.agents})
        fleet.step(u)
        for k, env in enumerate(envs):
            rows = slice(k * n, (k + 1) * n)
            assert np.array_equal(fleet.pos[rows], env.pos)
            assert np.array_equal(fleet.phase[rows], env.phase)
            assert np.array_equal(fleet.observations()[rows][env.active], env.all_observations()[env.active])


def test_evaluation_does_not_depend_on_the_batch_size():
    env = make_env("consecutive", n_agents=5)
    ctrl = ScriptedController(env.config, env.obs_layout)
    a = run_episodes(ctrl, "consecutive", 5, 5, seed=3, batch_envs=1)
    b = run_episodes(ctrl, "consecutive", 5, 5, seed=3, batch_envs=4)
    for field in ("pos", "heading", "speed", "active", "arrival_step", "route", "goal", "corridors"):
        assert np.array_equal(getattr(a, field), getattr(b, field), equal_nan=field == "goal"), field


def test_placing_aircraft_refreshes_what_they_sense_and_ending_episodes_freezes_them():
    from corridorsb3.envs.env import make_fleet
    from corridorsb3.sim.geometry import frame_of_rows

    fleet = make_fleet("single", n_agents=2, n_envs=2)
    fleet.reset([0, 1], [0, 1])
    x0, y0, h0 = fleet.corridors[0, :3]
    at = np.array([[x0 + 100 * np.cos(h0), y0 + 100 * np.sin(h0)]])
    fleet.place([1], at, [h0], [fleet.config.aircraft.v_min_mps], phase=[2])
    s, lat = frame_of_rows(fleet.corridors[fleet.corridor[[1]]], at)
    assert fleet.snapshot.s[1] == pytest.approx(s[0]) and fleet.snapshot.lat[1] == pytest.approx(lat[0])
    assert fleet.phase[1] == 2
    with pytest.raises(ValueError, match="speed must be"):
        fleet.place([0], at, [h0], [1e4])
    with pytest.raises(ValueError, match="phase must be"):
        fleet.place([0], at, [h0], [fleet.config.aircraft.v_min_mps], phase=[7])
    fleet.end_episodes([1])
    assert fleet.active.tolist() == [True, True, False, False]
    assert (fleet.arrival_step[2:] < 0).all()   # frozen, not arrived
    # The snapshot follows: in the ended episode no aircraft is sensed any more.
    assert np.isinf(fleet.snapshot.geometry.live[2:, :2]).all()
    assert not fleet.snapshot.geometry.sensed_aircraft(2)[2:].any()
