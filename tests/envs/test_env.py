import numpy as np
import pytest
from pettingzoo.test import api_test, parallel_api_test
from pettingzoo.utils.conversions import parallel_to_aec

import corridorsb3
from corridorsb3 import Goal, available, make_env
from corridorsb3.envs.env import CorridorEnv
from corridorsb3.sim.geometry import corridor_frame

from conftest import Placed, Transformed, fly_scripted, random_rollout, vertical_corridor

SCENARIOS = available()          # every installed scenario, from the registry
# Those with one layout for every episode: a scenario that draws one per episode (random) spawns at its draw's
# inflows and flies its draw's layout, not a wrapper's (tests/sim/test_generator.py covers it).
ONE_LAYOUT = [s for s in SCENARIOS
              if corridorsb3.sim.registry.load_class(s).draw_episode is corridorsb3.Scenario.draw_episode]


@pytest.mark.parametrize("name", SCENARIOS)
def test_parallel_api(name):
    parallel_api_test(make_env(name, n_agents=3, seed=0), num_cycles=200)


@pytest.mark.parametrize("name", SCENARIOS)
def test_aec_api_after_parallel_to_aec(name):
    api_test(parallel_to_aec(make_env(name, n_agents=3, seed=0)), num_cycles=200)


@pytest.mark.parametrize("name", SCENARIOS)
def test_full_episode_determinism(name):
    a = random_rollout(make_env(name, n_agents=5), seed=7, action_seed=1)
    b = random_rollout(make_env(name, n_agents=5), seed=7, action_seed=1)
    c = random_rollout(make_env(name, n_agents=5), seed=8, action_seed=1)
    assert a.shape[0] == make_env(name).config.n_steps + 1  # random flight never finishes early
    assert np.array_equal(a, b)
    assert a.shape != c.shape or not np.allclose(a, c)


def test_reset_without_seed_continues_the_stream():
    env = make_env("single", n_agents=3, seed=3)
    env.reset()
    first = env.pos.copy()
    env.reset()
    assert not np.allclose(first, env.pos)
    env2 = make_env("single", n_agents=3, seed=3)
    env2.reset()
    assert np.array_equal(first, env2.pos)


@pytest.mark.parametrize("name", ONE_LAYOUT)
def test_spawn_is_upstream_separated_and_in_range(name):
    env = make_env(name, n_agents=20, seed=5)
    env.reset()
    d = np.hypot(*(env.pos[:, None] - env.pos[None]).transpose(2, 0, 1))
    np.fill_diagonal(d, np.inf)
    assert d.min() >= env.config.separation_m
    s, _ = corridor_frame(env.corridors, np.zeros(20, int), env.pos)
    assert (s < 0).all()
    ac = env.config.aircraft
    assert ((env.speed >= ac.v_min_mps) & (env.speed <= ac.v_max_mps)).all()
    # Headings point roughly at the first entrance.
    to_e = env.corridors[0, :2] - env.pos
    bearing = np.arctan2(to_e[:, 1], to_e[:, 0])
    err = (env.heading - bearing + np.pi) % (2 * np.pi) - np.pi
    assert np.abs(err).max() <= env.scenario.spawn_heading_noise_rad + 1e-9


def _fly_straight(env, steps):
    env.reset(seed=0)
    phases = []
    for _ in range(steps):
        # a = 0 m/s^2: u_accel = -1/3 for a in [-1, 2]
        env.step({a: np.array([0.0, -1.0 / 3.0]) for a in env.agents})
        phases.append(env.phase.copy())
    return np.array(phases)


def test_side_wall_entry_is_not_a_phase_change():
    cor = vertical_corridor(1600.0)  # entrance (0, 800), exit (0, -800)
    # Aircraft 0 flies east through the west wall; aircraft 1 flies south through the entrance gate.
    scen = Placed(corridors=(cor,), goals=(Goal(0, -1800),),
                  pos=np.array([[-800.0, 0.0], [0.0, 1200.0]]), heading=np.array([0.0, -np.pi / 2]),
                  speed=np.array([50.0, 50.0]))
    env = CorridorEnv(scen, n_agents=2)
    phases = _fly_straight(env, 20)
    assert (phases[:, 0] == 1).all()       # inside after ~10 s, still phase 1
    assert phases[-1, 1] == 2              # crossed the entrance gate
    s, lat = corridor_frame(env.corridors, env.corridor, env.pos)
    assert abs(lat[0]) < 300 and 0 < s[0] < 1600  # it really is inside the rectangle


def test_exit_through_side_wall_is_not_an_exit():
    cor = vertical_corridor(400.0)  # entrance (0, 200), exit (0, -200)
    # Heading south-east at 45 deg from just inside the entrance: leaves through the east wall.
    scen = Placed(corridors=(cor,), goals=(Goal(0, -1200),), pos=np.array([[0.0, 250.0]]),
                  heading=np.array([-np.pi / 4]), speed=np.array([50.0]))
    env = CorridorEnv(scen, n_agents=1)
    phases = _fly_straight(env, 30)
    assert phases[2, 0] == 2 and phases[-1, 0] == 2


def test_observation_size_is_independent_of_fleet_size():
    sizes = set()
    for n in (3, 5, 10, 20):
        env = make_env("consecutive", n_agents=n, seed=1)
        obs, _ = env.reset()
        sizes.add(env.observation_space(env.possible_agents[0]).shape)
        sizes.update(o.shape for o in obs.values())
    assert sizes == {(env.obs_layout.size,)}


@pytest.mark.parametrize("name", ONE_LAYOUT)
def test_rotating_and_translating_the_scene_leaves_observations_unchanged(name):
    base = corridorsb3.make_scenario(name)
    moved = Transformed(base=corridorsb3.make_scenario(name), angle_rad=1.234, offset_m=(5300.0, -2100.0))
    e1, e2 = CorridorEnv(base, n_agents=6), CorridorEnv(moved, n_agents=6)
    o1, _ = e1.reset(seed=11)
    o2, _ = e2.reset(seed=11)
    arng = np.random.default_rng(0)
    for _ in range(60):
        for a in o1:
            assert np.allclose(o1[a], o2[a], atol=1e-4), a
        acts = {a: arng.uniform(-1, 1, 2) for a in e1.agents}
        o1, r1, *_ = e1.step(acts)
        o2, r2, *_ = e2.step(acts)
        assert np.allclose(list(r1.values()), list(r2.values()), atol=1e-6)
    # The paper's global-frame heading is not invariant, by design.
    g1 = CorridorEnv(base, n_agents=2, config=corridorsb3.merge_config(
        corridorsb3.EnvConfig(), {"observation": {"heading_frame": "global"}}))
    g2 = CorridorEnv(moved, n_agents=2, config=g1.config)
    h = g1.obs_layout.ego_slices["heading"]
    assert not np.allclose(g1.reset(seed=1)[0]["aircraft_0"][h], g2.reset(seed=1)[0]["aircraft_0"][h])


def _arrival_env(extra_pos, extra_heading):
    """A 100 m corridor with its goal 250 m past the exit; aircraft 0 is 60 m before the entrance."""
    cor = vertical_corridor(100.0)  # entrance (0, 50), exit (0, -50)
    pos = np.array([[0.0, 110.0]] + list(extra_pos))
    heading = np.array([-np.pi / 2] + list(extra_heading))
    scen = Placed(corridors=(cor,), goals=(Goal(0.0, -300.0),), pos=pos, heading=heading,
                  speed=np.full(len(pos), 60.0))
    return CorridorEnv(scen, n_agents=len(pos))


def test_done_aircraft_vanish_from_observations():
    env = _arrival_env([[900.0, 110.0]], [np.pi / 2])
    obs, _ = env.reset(seed=0)
    lay = env.obs_layout
    es = lay.ego_slices
    _, nodes, mask = lay.split(obs["aircraft_1"])
    n_air = int(((nodes[:, lay.node_slices["entity_type"]][:, 0] > 0.5) & (mask > 0)).sum())
    assert n_air == 1 and obs["aircraft_1"][es["neighbour_present"]][0] == 1
    terminated_at = None
    for k in range(10):
        obs, rew, term, trunc, info = env.step({a: np.array([0.0, -1.0 / 3.0]) for a in env.agents})
        if term.get("aircraft_0"):
            terminated_at = k
            assert info["aircraft_0"]["reward_terms"]["goal"] > 0
            break
    assert terminated_at is not None
    assert env.agents == ["aircraft_1"]
    obs, *_ = env.step({"aircraft_1": np.zeros(2)})
    _, nodes, mask = lay.split(obs["aircraft_1"])
    assert not ((nodes[:, lay.node_slices["entity_type"]][:, 0] > 0.5) & (mask > 0)).any()
    assert (obs["aircraft_1"][es["neighbours"]] == 0).all()
    assert (obs["aircraft_1"][es["neighbour_present"]] == 0).all()
    frozen = env.pos[0].copy()
    env.step({"aircraft_1": np.zeros(2)})
    assert np.array_equal(env.pos[0], frozen)
    assert env.all_observations()[0][es["done"]] == 1


def test_metering_spaces_arrivals():
    # Two aircraft in trail 90 m apart: unmetered, they would arrive about 2 s apart.
    env = _arrival_env([[0.0, 200.0]], [-np.pi / 2])
    env.reset(seed=0)
    holds = 0
    while env.agents:
        *_, info = env.step({a: np.array([0.0, -1.0]) for a in env.agents})
        holds += sum(i["metering_hold"] for i in info.values())
        if env.step_count > 60:
            break
    a0, a1 = env.arrival_step
    assert a0 > 0 and a1 > 0
    assert (a1 - a0) * env.config.dt_s >= env.config.metering_interval_s
    assert holds > 0  # the second aircraft was told it is held
    # With metering off, the second aircraft arrives sooner.
    env2 = _arrival_env([[0.0, 200.0]], [-np.pi / 2])
    env2.config = corridorsb3.merge_config(env2.config, {"metering_per_min": 0})
    env2.reset(seed=0)
    while env2.agents and env2.step_count < 60:
        env2.step({a: np.array([0.0, -1.0]) for a in env2.agents})
    assert env2.arrival_step[1] < a1


def test_bad_actions():
    env = make_env("single", n_agents=2, seed=0)
    env.reset()
    with pytest.raises(ValueError, match="aircraft_1"):
        env.step({"aircraft_0": np.zeros(2), "aircraft_1": np.array([np.nan, 0.0])})
    with pytest.raises(ValueError, match="aircraft_0"):
        env.step({"aircraft_0": np.array([np.inf, 0.0]), "aircraft_1": np.zeros(2)})
    # Out-of-range actions are clipped: same result as the clipped action.
    e1, e2 = make_env("single", n_agents=2, seed=0), make_env("single", n_agents=2, seed=0)
    e1.reset(), e2.reset()
    e1.step({"aircraft_0": np.array([9.0, -9.0]), "aircraft_1": np.array([-3.0, 4.0])})
    e2.step({"aircraft_0": np.array([1.0, -1.0]), "aircraft_1": np.array([-1.0, 1.0])})
    assert np.array_equal(e1.pos, e2.pos)


def test_bad_construction():
    with pytest.raises(ValueError, match="n_agents"):
        make_env("single", n_agents=0)
    with pytest.raises(ValueError) as exc:
        make_env("no_such_layout")
    msg = str(exc.value)
    assert "\n" not in msg and all(n in msg for n in SCENARIOS)
    with pytest.raises(ValueError, match="unknown EnvConfig option"):
        make_env("single", dt=2.0)
    with pytest.raises(ValueError, match="unknown RewardConfig option"):
        make_env("single", reward={"gaol": 1.0})


def test_overrides_reach_the_env():
    env = make_env("single", n_agents=2, dt_s=0.5, episode_s=10, reward={"goal": 3.0},
                   scenario_params={"length_m": 1800.0})
    assert env.config.n_steps == 20 and env.config.reward.goal == 3.0
    assert env.corridors[0, 3] == 1800.0
    random_rollout(env, seed=0, action_seed=0)
    assert env.step_count == 20


def test_reward_terms_are_reported_and_sum_to_reward():
    env = make_env("consecutive", n_agents=5, seed=2)
    env.reset()
    arng = np.random.default_rng(0)
    seen = set()
    for _ in range(50):
        obs, rew, term, trunc, info = env.step({a: arng.uniform(-1, 1, 2) for a in env.agents})
        for a, r in rew.items():
            terms = info[a]["reward_terms"]
            total = np.clip(sum(terms.values()), -env.config.reward.clip, env.config.reward.clip)
            assert np.isclose(r, total)
            seen.update(k for k, v in terms.items() if v != 0)
    assert {"phase", "alignment"} <= seen


def test_truncation_at_episode_end():
    env = make_env("single", n_agents=2, seed=0, episode_s=5)
    env.reset()
    for k in range(5):
        _, _, term, trunc, _ = env.step({a: np.array([1.0, 0.0]) for a in env.agents})
    assert all(trunc.values()) and not any(term.values())
    assert env.agents == []


def test_split_assigns_branches_from_the_seeded_rng():
    def branches(seed):
        return [r.goal for r in fly_scripted("split", 6, seed).routes]

    a, b = branches(4), branches(4)
    assert a == b
    picks = [g for s in range(4) for g in branches(s) if g is not None]
    assert set(picks) == {0, 1}


def test_render_rgb_array():
    env = make_env("split", n_agents=3, seed=0, render_mode="rgb_array")
    env.reset()
    img = env.render()
    assert img.dtype == np.uint8 and img.ndim == 3 and img.shape[2] == 3
    assert len(np.unique(img.reshape(-1, 3), axis=0)) > 10
    assert make_env("split").render() is None


def test_a_replaced_config_is_checked_as_a_new_fleets_is():
    env = make_env("single", n_agents=3, seed=0)
    env.reset()
    with pytest.raises(ValueError, match="max_nodes, clip and layout"):
        env.config = corridorsb3.merge_config(env.config, {"observation": {"max_nodes": 4}})
    with pytest.raises(ValueError, match="sensing_radius_m"):
        env.config = corridorsb3.merge_config(env.config, {"observation": {"sensing_radius_m": 2e8}})
    env.config = corridorsb3.merge_config(env.config, {"metering_per_min": 0})
    assert env.config.metering_per_min == 0 and env.fleet.config is env.config
