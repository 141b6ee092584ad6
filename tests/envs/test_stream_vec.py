"""The batched training vector on a stream (#48): a slot that frees and refills is a new sub-episode, with SB3's
semantics (``terminal_observation``, ``TimeLimit.truncated``, one episode per aircraft in VecMonitor)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from corridorsb3.envs.vec import make_vec_env
from corridorsb3.control import make_controller

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = str(ROOT / "scenarios" / "networks" / "two-inflows-stream.yaml")


def _sequencer_actions(venv, obs):
    fleet = venv.groups[0].fleet
    seq = make_controller("sequencer", fleet.config, fleet.obs_layout)
    return seq(obs[:, :fleet.obs_layout.size])


def test_a_slot_ends_its_sub_episode_when_its_aircraft_leaves():
    venv = make_vec_env(EXAMPLE, n_agents=10, n_envs=2, seed=5, monitor=False, episode_s=600)
    fleet = venv.groups[0].fleet
    done_index = venv.obs_layout.ego_slices["done"].start
    obs = venv.reset()
    assert (obs[:, done_index] == 1).all()          # every slot starts empty
    arrivals = ends = 0
    for t in range(600):
        active_before = fleet.active.copy()
        flight_before = fleet.flight.copy()
        obs, rewards, dones, infos = venv.step(_sequencer_actions(venv, obs))
        for r in np.flatnonzero(dones):
            info = infos[r]
            # Only a slot whose aircraft was flying ends a sub-episode.
            assert active_before[r]
            term = info["terminal_observation"]
            if info["TimeLimit.truncated"]:
                # Cut by the episode's end: PPO bootstraps from the aircraft's own last observation.
                ends += 1
                assert term[done_index] == 0 and np.any(term)
                assert t == 599 and fleet.step_count[r // 10] == 0
            else:
                arrivals += 1   # terminated: the done observation, from which nothing is bootstrapped
                assert term[done_index] == 1 and not np.any(np.delete(term, done_index))
            if fleet.flight[r] != flight_before[r] and fleet.active[r]:
                assert obs[r, done_index] == 0   # refilled in the same step: the new aircraft's observation
        # An empty slot that stays empty has no reward and is not done.
        idle = ~active_before & ~fleet.active
        assert not dones[idle].any() and not rewards[idle].any()
    assert arrivals > 0 and ends > 0   # arrivals terminate; the episode's end truncates those still aloft


def test_vec_monitor_counts_one_episode_per_aircraft():
    venv = make_vec_env(EXAMPLE, n_agents=10, n_envs=1, seed=2, monitor=True, episode_s=400)
    fleet = venv.venv.groups[0].fleet
    seq = make_controller("sequencer", fleet.config, fleet.obs_layout)
    obs = venv.reset()
    episodes = 0
    for t in range(400):
        if t == 399:
            spawned = int(fleet.spawned.sum())   # none spawns in the step that ends the episode
        obs, _, dones, infos = venv.step(seq(obs))
        episodes += sum("episode" in i for i in infos)
    assert fleet.step_count[0] == 0          # the episode ended and the copy reset itself
    assert spawned > 0 and episodes == spawned   # each aircraft left once: arrived, removed or cut at the end


def test_shared_policy_ppo_trains_on_a_stream_unchanged():
    from stable_baselines3 import PPO

    venv = make_vec_env(EXAMPLE, n_agents=6, n_envs=2, seed=0, episode_s=300)
    model = PPO("MlpPolicy", venv, n_steps=64, batch_size=64, n_epochs=1, seed=0, device="cpu")
    model.learn(total_timesteps=64 * venv.num_envs * 2)
    assert model.num_timesteps == 64 * venv.num_envs * 2


def test_a_removed_aircraft_is_truncated_with_its_own_last_observation(tmp_path):
    # Every aircraft is removed after 60 s and the queue is never empty: slots refill in the step they free.
    text = Path(EXAMPLE).read_text().replace("max_flight_s: 900", "max_flight_s: 60")
    net = tmp_path / "short-flights.yaml"
    net.write_text(text.replace("rate_per_hour: 60", "rate_per_hour: 3000"))
    venv = make_vec_env(str(net), n_agents=10, n_envs=1, seed=3, monitor=False, episode_s=300)
    done_index = venv.obs_layout.ego_slices["done"].start
    obs = venv.reset()
    removals = refilled = 0
    for _ in range(200):
        before = obs.copy()
        obs, _, dones, infos = venv.step(np.zeros((venv.num_envs, 2)))   # straight on: none arrives in 60 s
        for r in np.flatnonzero(dones):
            assert infos[r]["TimeLimit.truncated"]
            term = infos[r]["terminal_observation"]
            assert term[done_index] == 0 and not np.array_equal(term, before[r])   # one step on, still flying
            # Its own observation, not the next aircraft's in the slot: one step (<= v_max dt) from where it was.
            spd = venv.obs_layout.ego_slices["speed"].start
            assert abs(term[spd] - before[r, spd]) <= 0.1
            if obs[r, done_index] == 0:
                refilled += 1
                assert not np.array_equal(term, obs[r])
            removals += 1
    assert removals > 0 and refilled > 0
