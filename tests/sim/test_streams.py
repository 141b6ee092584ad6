"""Streams (#48): network files with ``rate_per_hour`` inflows, slots that refill, queues and removals."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from corridorsb3.control import make_controller
from corridorsb3.envs.env import make_env, make_fleet
from corridorsb3.sim.network import NetworkError, parse_network
from corridorsb3.sim.scenario import ALOFT, ARRIVED, TIMEOUT

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = str(ROOT / "scenarios" / "networks" / "two-inflows-stream.yaml")

ONE = """format: 1
corridors:
  - {id: A, entrance_m: [0, 0], heading_deg: 0, length_m: 1500, width_m: 600, goal: G}
goals:
  - {id: G, position_m: [2500, 0], metering_interval_s: 0}
inflows:
"""


def _write(tmp_path: Path, inflows: str, episode: str, name: str = "s.yaml") -> str:
    path = tmp_path / name
    path.write_text(ONE + inflows + episode)
    return str(path)


@pytest.mark.parametrize("inflows, episode, message", [
    ("  - {id: a, corridor: A, share: 0.5}\n  - {id: b, corridor: A, rate_per_hour: 30}\n",
     "episode: {aircraft: 5}\n", "share and rate_per_hour do not mix in one file"),
    ("  - {id: a, corridor: A, share: 1.0, rate_per_hour: 30}\n", "episode: {aircraft: 5}\n", "exactly one of share"),
    ("  - {id: a, corridor: A, rate_per_hour: 30}\n", "", "needs episode.aircraft"),
    ("  - {id: a, corridor: A, rate_per_hour: 0}\n", "episode: {aircraft: 5}\n", "must be positive"),
    ("  - {id: a, corridor: A, share: 1.0}\n", "episode: {aircraft: 5, max_flight_s: 60}\n",
     "removes aircraft of a stream"),
])
def test_network_file_errors_are_one_line(inflows, episode, message):
    with pytest.raises(NetworkError, match=message) as err:
        parse_network(ONE + inflows + episode, "s.yaml")
    assert "\n" not in str(err.value)


def test_network_cap_is_2000_aircraft():
    ok = parse_network(ONE + "  - {id: a, corridor: A, share: 1.0}\n" + "episode: {aircraft: 2000}\n")
    assert ok.aircraft == 2000
    with pytest.raises(NetworkError, match="1..2000"):
        parse_network(ONE + "  - {id: a, corridor: A, share: 1.0}\n" + "episode: {aircraft: 2001}\n")


def _fly(fleet, policy, steps=None):
    """Step ``fleet`` (already reset) with ``policy`` to its length, yielding each step's result as it is taken."""
    for _ in range(int(fleet.episode_steps.max()) if steps is None else steps):
        u = np.zeros((fleet.n_envs * fleet.n_agents, 2))
        live = fleet.flying
        if live.any():
            u[live] = policy(fleet.observations()[live])
        yield fleet.step(u)


def test_a_stream_starts_empty_runs_to_its_length_and_accounts_for_every_aircraft():
    fleet = make_fleet(EXAMPLE, n_agents=20, n_envs=2, episode_s=900)
    fleet.reset([0, 1], [3, 4])
    assert not fleet.active.any() and fleet.running.all()
    seq = make_controller("sequencer", fleet.config, fleet.obs_layout)
    arrived = np.zeros(2, dtype=int)
    removed = np.zeros(2, dtype=int)
    for k, res in enumerate(_fly(fleet, seq)):
        arrived += res.arrived.reshape(2, -1).sum(axis=1)
        removed += res.removed.reshape(2, -1).sum(axis=1)
        aloft = fleet.active.reshape(2, -1).sum(axis=1)
        # Every step: every aircraft spawned is aloft, arrived or removed.
        assert np.array_equal(fleet.spawned, arrived + removed + aloft)
        assert np.array_equal(fleet.requested, fleet.spawned + fleet.queued())
        assert res.ended.any() == (k == fleet.episode_steps[0] - 1)
    assert res.truncated.all() and not res.terminated.any()
    assert (arrived > 0).all()


def test_poisson_requests_at_the_offered_rate():
    fleet = make_fleet(EXAMPLE, n_agents=20, n_envs=20, episode_s=1800)
    fleet.reset(range(20), range(20))
    noop = lambda obs: np.zeros((len(obs), 2))  # noqa: E731
    list(_fly(fleet, noop))
    # 120/h for half an hour over 20 episodes: 1200 expected, a Poisson count (sd ~35).
    assert abs(int(fleet.requested.sum()) - 1200) < 4 * np.sqrt(1200)


def test_full_slots_queue_and_spawns_keep_separation():
    fleet = make_fleet(EXAMPLE, n_agents=2, n_envs=1, episode_s=600)
    fleet.reset([0], [0])
    sep = fleet.config.separation_m
    seq = make_controller("sequencer", fleet.config, fleet.obs_layout)
    queued = []
    for _ in range(600):
        u = np.zeros((2, 2))
        if fleet.flying.any():
            u[fleet.flying] = seq(fleet.observations()[fleet.flying])
        res = fleet.step(u)
        queued.append(int(fleet.queued()[0]))
        for i in np.flatnonzero(res.spawned):
            others = np.flatnonzero(fleet.active & (np.arange(2) != i))
            assert all(np.hypot(*(fleet.pos[j] - fleet.pos[i])) >= sep for j in others)
        assert fleet.active.sum() <= 2
    assert max(queued) > 0   # two slots cannot take 120 an hour at once


def _short_flights(tmp_path: Path, limit_s: int) -> str:
    path = tmp_path / "short.yaml"
    path.write_text(Path(EXAMPLE).read_text().replace("max_flight_s: 900", f"max_flight_s: {limit_s}"))
    return str(path)


def test_removal_after_max_flight_s(tmp_path):
    fleet = make_fleet(_short_flights(tmp_path, 45), n_agents=20, n_envs=1, episode_s=600)
    assert fleet.stream.max_flight_s == 45
    fleet.reset([0], [1])
    noop = lambda obs: np.zeros((len(obs), 2))  # noqa: E731   straight on: none arrives within 45 s
    entry = {}
    removed = 0
    for res in _fly(fleet, noop):
        for ex in res.exits:
            assert ex.reason == TIMEOUT
            assert fleet.step_count[0] - entry[ex.flight] == 45   # aloft exactly max_flight_s
            removed += 1
        assert res.removed.sum() == len(res.exits)
        for i in np.flatnonzero(res.spawned):
            entry[int(fleet.flight[i])] = int(fleet.step_count[0])
    assert removed > 5


def test_a_leaving_aircrafts_reward_is_its_own_when_its_slot_refills_in_the_same_step(tmp_path):
    # Busy: every aircraft is removed after 20 s, and the queue is never empty, so slots refill as they free.
    text = Path(EXAMPLE).read_text().replace("max_flight_s: 900", "max_flight_s: 20")
    path = tmp_path / "busy.yaml"
    path.write_text(text.replace("rate_per_hour: 60", "rate_per_hour: 2000"))
    fleet = make_fleet(str(path), n_agents=6, n_envs=1, episode_s=300)
    fleet.reset([0], [2])
    ac = fleet.config.aircraft
    bound = fleet.config.reward.progress_per_km * ac.v_max_mps * fleet.config.dt_s / 1000.0 * (1 + 1e-9)
    refills = 0
    noop = lambda obs: np.zeros((len(obs), 2))  # noqa: E731
    for res in _fly(fleet, noop):
        again = res.spawned & (res.removed | res.arrived)
        refills += int(again.sum())
        # A move of one step changes the distance to the reference by at most v_max dt: the aircraft's own move.
        steady = res.terms["transition"] == 0
        assert (np.abs(res.terms["progress"][steady]) <= bound).all()
    assert refills > 10


def test_same_seed_same_stream():
    runs = []
    for _ in range(2):
        fleet = make_fleet(EXAMPLE, n_agents=20, n_envs=1, episode_s=600)
        fleet.reset([0], [7])
        seq = make_controller("sequencer", fleet.config, fleet.obs_layout)
        list(_fly(fleet, seq))
        runs.append((fleet.pos.copy(), fleet.flight.copy(), int(fleet.requested[0])))
    assert np.array_equal(runs[0][1], runs[1][1]) and runs[0][2] == runs[1][2]
    np.testing.assert_allclose(runs[0][0], runs[1][0], rtol=0, atol=1e-9)


def test_the_pettingzoo_env_refuses_a_stream_in_one_line():
    with pytest.raises(ValueError, match="is a stream") as err:
        make_env(EXAMPLE, n_agents=20)
    assert "\n" not in str(err.value)


def test_make_env_takes_2000_aircraft_and_refuses_more():
    from corridorsb3.envs.env import check_n_agents

    check_n_agents(2000)
    with pytest.raises(ValueError, match="1..2000"):
        check_n_agents(2001)


def test_check_warns_of_a_stream_beyond_its_goals_or_its_slots():
    from corridorsb3.sim.config import EnvConfig
    from corridorsb3.sim.network_lints import plausibility_warnings

    text = Path(EXAMPLE).read_text()
    assert plausibility_warnings(parse_network(text), EnvConfig()) == []
    busy = parse_network(text.replace("rate_per_hour: 60", "rate_per_hour: 3000"))
    warnings = plausibility_warnings(busy, EnvConfig())
    assert any("more than the goals' metering accepts (1500/h)" in w for w in warnings)
    assert any("more than its 20 slots" in w for w in warnings)


def test_the_requests_of_a_seed_do_not_depend_on_the_policy():
    counts = []
    for policy in ("sequencer", None):
        fleet = make_fleet(EXAMPLE, n_agents=20, n_envs=2, episode_s=900)
        fleet.reset([0, 1], [7, 8])
        ctrl = (make_controller(policy, fleet.config, fleet.obs_layout) if policy
                else (lambda obs: np.zeros((len(obs), 2))))
        list(_fly(fleet, ctrl))
        counts.append(fleet.requested.copy())
    assert np.array_equal(counts[0], counts[1]) and counts[0].sum() > 40
