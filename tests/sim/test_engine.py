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


def test_placing_aircraft_refreshes_what_they_sense():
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


class _ShortSecond:
    """A mixin: an episode whose draw is odd flies a 1 m longer corridor for 3 steps, the others the env's length."""

    def draw_episode(self, rng, previous, seeded, config):
        from dataclasses import replace

        from corridorsb3.sim.scenario import Episode

        odd = bool(rng.integers(2))
        return Episode(replace(self, length_m=self.length_m + 1.0) if odd else self, 3 if odd else config.n_steps)


def test_the_engine_stops_each_episode_at_its_own_length():
    """An episode at its length is not advanced: the step that ends it reports it truncated with its aircraft
    timed out, and the next step freezes them (inactive, not arrived) while the other episode flies on."""
    from corridorsb3.sim.registry import load_class

    base = load_class("single")
    cls = type("ShortSecond", (_ShortSecond, base), {})
    from dataclasses import dataclass

    scenario = dataclass(cls)()
    fleet = make_fleet(scenario, n_agents=2, n_envs=2)
    seeds = next((a, b) for a in range(50) for b in range(50)
                 if np.random.default_rng(a).integers(2) == 0 and np.random.default_rng(b).integers(2) == 1)
    fleet.reset([0, 1], list(seeds))
    assert fleet.episode_steps.tolist() == [fleet.config.n_steps, 3]
    u = np.zeros((4, 2))
    for _ in range(2):
        result = fleet.step(u)
        assert not result.ended.any() and not result.timed_out.any()
    result = fleet.step(u)
    assert result.truncated.tolist() == [False, True] and not result.terminated.any()
    assert result.timed_out.tolist() == [False, False, True, True]
    assert fleet.running.tolist() == [True, False]
    assert fleet.flying.tolist() == [True, True, False, False]
    before = fleet.pos[2:].copy()
    result = fleet.step(u)
    assert fleet.step_count.tolist() == [4, 3]
    assert fleet.active.tolist() == [True, True, False, False]
    assert (fleet.arrival_step[2:] < 0).all()   # frozen, not arrived
    assert np.array_equal(fleet.pos[2:], before)
    assert not result.ended.any()   # an episode ends once
    assert fleet.episodes[1].steps == 3 and fleet.episodes[0].flown == 1
    # The snapshot follows: in the ended episode no aircraft is sensed any more.
    assert np.isinf(fleet.snapshot.geometry.live[2:, :2]).all()
    assert not fleet.snapshot.geometry.sensed_aircraft(2)[2:].any()


def test_a_recorded_episode_past_its_length_is_frozen_even_when_nothing_else_flies():
    """The short episodes' aircraft stop at their length although the long episodes' have all arrived, so that no
    aircraft of the batch is left to step."""
    from dataclasses import dataclass

    from corridorsb3.analysis.evaluation import World, run_episodes
    from corridorsb3.sim.registry import load_class

    class OnTheGoal(World):
        def begin(self, fleet, rows):   # the long episodes' aircraft wait at their goals, past their last exit
            long = np.flatnonzero(fleet.episode_steps == fleet.config.n_steps)
            for b in long:
                fleet.place([b], fleet.episode_goals[b, :1] - [0.0, 1.0], [np.pi / 2],
                            [fleet.config.aircraft.v_min_mps], phase=[3])

    scenario = dataclass(type("ShortSecond", (_ShortSecond, load_class("single")), {}))()
    tr = run_episodes(lambda obs: np.zeros((len(obs), 2)), scenario, 1, 8, seed=0, batch_envs=8, world=OnTheGoal())
    short = tr.episode_lengths < tr.pos.shape[1] - 1
    assert short.any() and (tr.arrival_step[~short] == 1).all()
    for e in np.flatnonzero(short):
        assert tr.active[e, tr.episode_lengths[e]].all()   # still flying at its last sample: timed out
        assert not tr.active[e, tr.episode_lengths[e] + 1:].any()


def test_an_episode_whose_aircraft_all_arrived_terminates():
    fleet = make_fleet("single", n_agents=1, n_envs=2)
    fleet.reset([0, 1], [0, 1])
    goal = fleet.episode_goals[0, 0]
    fleet.place([0], [goal - [0.0, 1.0]], [np.pi / 2], [fleet.config.aircraft.v_min_mps], phase=[3])
    result = fleet.step(np.zeros((2, 2)))
    assert result.arrived.tolist() == [True, False]
    assert result.terminated.tolist() == [True, False] and not result.truncated.any()
    assert result.ended.tolist() == [True, False] and fleet.running.tolist() == [False, True]
    assert not fleet.step(np.zeros((2, 2))).ended.any()   # an episode ends once
