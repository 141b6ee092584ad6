"""A stream's trajectories, metrics and accounting (#48), checked against an independent recomputation."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from corridorsb3.analysis.evaluation import evaluate_rows, run_episodes
from corridorsb3.analysis.metrics import compute_metrics, flight_free_flight_s, replay_route
from corridorsb3.analysis.traffic import stream_accounting
from corridorsb3.analysis.trajectories import Trajectories
from corridorsb3.control import make_controller
from corridorsb3.envs.env import make_fleet
from corridorsb3.envs.spec import EnvSpec
from corridorsb3.sim.scenario import ALOFT, ARRIVED, TIMEOUT

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = str(ROOT / "scenarios" / "networks" / "two-inflows-stream.yaml")


def _sequencer(scenario, n):
    fleet = make_fleet(scenario, n_agents=n)
    return make_controller("sequencer", fleet.config, fleet.obs_layout)


@pytest.fixture(scope="module")
def stream_run(tmp_path_factory):
    # Flights longer than 200 s are removed, so that arrivals, removals and aircraft aloft at the end all occur.
    net = tmp_path_factory.mktemp("net") / "stream.yaml"
    net.write_text(Path(EXAMPLE).read_text().replace("max_flight_s: 900", "max_flight_s: 200"))
    env = EnvSpec(overrides={"episode_s": 900})
    return run_episodes(_sequencer(str(net), 8), str(net), 8, 3, seed=1, env=env)


def test_every_aircraft_is_accounted_for(stream_run):
    tr = stream_run
    acc = stream_accounting(tr)
    assert acc.spawned == acc.arrived + acc.aloft_at_end + acc.removed
    assert acc.queued_at_end == acc.requested - acc.spawned >= 0
    # Independently, from the slot arrays alone: every (episode, slot, flight) with an active sample is one aircraft.
    e, t1, n = tr.active.shape
    seen = {(k, i, int(tr.flight[k, t, i])) for k, t, i in zip(*np.nonzero(tr.active))}
    assert len(seen) == acc.spawned
    end = tr.episode_lengths - 0
    assert int(sum(tr.active[k, end[k]].sum() for k in range(e))) == acc.aloft_at_end
    assert acc.arrived > 0 and acc.removed > 0 and acc.aloft_at_end > 0 and acc.removed == acc.removed_timeout
    for k, f in np.argwhere(tr.flight_reason == TIMEOUT):   # removed exactly max_flight_s after appearing
        assert (tr.flight_exit_step[k, f] - tr.flight_entry_step[k, f]) * tr.dt == pytest.approx(200.0)
    hours = tr.episode_lengths.sum() * tr.dt / 3600.0
    assert acc.throughput_per_h == pytest.approx(acc.arrived / hours, rel=1e-12)


def test_entries_and_exits_match_the_samples(stream_run):
    tr = stream_run
    for k in range(tr.n_episodes):
        for f in np.flatnonzero(tr.flight_slot[k] >= 0):
            slot = tr.flight_slot[k, f]
            samples = np.flatnonzero(tr.active[k, :, slot] & (tr.flight[k, :, slot] == f))
            assert samples[0] == tr.flight_entry_step[k, f]
            np.testing.assert_allclose(tr.pos[k, samples[0], slot], tr.flight_entry_pos[k, f], atol=1e-9)
            if tr.flight_reason[k, f] == ALOFT:
                assert samples[-1] == tr.episode_lengths[k] and tr.flight_exit_step[k, f] == -1
            else:
                assert samples[-1] == tr.flight_exit_step[k, f] - 1   # inactive from the step it left
            if tr.flight_reason[k, f] == ARRIVED:   # it left within the goal radius of its goal
                last = tr.flight_exit_pos[k, f]
                assert np.hypot(*(last - tr.flight_goal[k, f])) <= tr.goal_radius_m + 1e-6
            assert tr.flight_request_s[k, f] <= tr.flight_entry_step[k, f] * tr.dt + 1e-9


def test_delay_is_request_to_arrival_beyond_the_free_flight(stream_run):
    tr = stream_run
    arrived = tr.flight_reason == ARRIVED
    k, f = np.argwhere(arrived)[0]
    route = tr.flight_route[k, f][tr.flight_route[k, f] >= 0]
    p, length = tr.flight_entry_pos[k, f], 0.0
    for c in route:   # straight legs at v_max: to each entrance, through, ... to the goal
        x, y, h, L, _ = tr.corridors[k, c]
        length += np.hypot(x - p[0], y - p[1]) + L
        p = np.array([x + L * np.cos(h), y + L * np.sin(h)])
    free = (length + np.hypot(*(tr.flight_goal[k, f] - p))) / tr.v_max_mps
    assert flight_free_flight_s(tr)[k, f] == pytest.approx(free, rel=1e-12)
    delays = (tr.flight_exit_step * tr.dt - tr.flight_request_s - flight_free_flight_s(tr))[arrived]
    assert stream_accounting(tr).delay_s == pytest.approx(delays.mean(), rel=1e-12)
    assert (delays > -1e-6).all()   # nothing beats straight legs at v_max


def test_trajectories_round_trip_through_npz(stream_run, tmp_path):
    path = tmp_path / "s.npz"
    stream_run.save_npz(path)
    back = Trajectories.load_npz(path)
    assert back.is_stream and back.offered_per_h == stream_run.offered_per_h
    assert stream_accounting(back) == stream_accounting(stream_run)


def _as_stream(tr: Trajectories) -> Trajectories:
    """A fixed fleet's trajectories written as a stream's: each slot flown by one aircraft from the start."""
    e, t1, n = tr.active.shape
    return dataclasses.replace(
        tr, flight=np.broadcast_to(np.arange(n), (e, t1, n)).copy(), flight_slot=np.tile(np.arange(n), (e, 1)),
        flight_inflow=np.zeros((e, n), dtype=int), flight_request_s=np.zeros((e, n)),
        flight_entry_step=np.zeros((e, n), dtype=int), flight_exit_step=tr.arrival_step.copy(),
        flight_reason=np.where(tr.arrival_step >= 0, ARRIVED, ALOFT), flight_route=tr.route, flight_goal=tr.goal,
        flight_goal_interval_s=tr.goal_interval_s, flight_entry_pos=tr.pos[:, 0].copy(),
        flight_exit_pos=np.full((e, n, 2), np.nan),
        requested=np.full(e, n), offered_per_h=0.0)


def test_stream_metrics_of_a_fixed_fleet_are_the_fixed_fleet_metrics():
    tr = run_episodes(_sequencer("consecutive", 4), "consecutive", 4, 12, seed=3)
    every = (tr.arrival_step >= 0).all(axis=1)
    assert every.sum() >= 6
    keep = np.flatnonzero(every)
    sub = dataclasses.replace(tr, **{f: getattr(tr, f)[keep] for f in (
        "pos", "heading", "speed", "active", "arrival_step", "corridors", "route", "goal", "intervened",
        "goal_interval_s")})
    fixed, stream = compute_metrics(sub).to_dict(), compute_metrics(_as_stream(sub)).to_dict()
    for key in ("conformance_pct", "success_pct", "intervention_pct", "delta_d_mean_m", "delta_d_std_m",
                "delta_d_count", "delta_d_episode_median_m", "clean_episodes_pct", "metering_pct",
                "min_separation_m", "los_episodes_pct", "success_authors_pct"):
        assert stream[key] == pytest.approx(fixed[key], rel=1e-12, abs=1e-12), key


def test_eval_rows_of_a_stream_carry_the_accounting():
    rows, trs = evaluate_rows(_sequencer(EXAMPLE, 8), EXAMPLE, [8], 2, seed=0,
                              env=EnvSpec(overrides={"episode_s": 600}))
    row = rows[0]
    for key in ("offered_per_h", "spawned", "arrived", "aloft_at_end", "removed", "removed_timeout",
                "throughput_per_h", "delay_s", "queued_at_end", "requested"):
        assert key in row
    assert row["spawned"] == row["arrived"] + row["aloft_at_end"] + row["removed"]
    assert row["offered_per_h"] == 120.0
    assert row["completion_authors_s"] is None   # no last-indexed aircraft in a stream


def test_every_arrival_flew_its_whole_route_by_the_replay(stream_run):
    # The engine lets an aircraft arrive only after the last exit gate of its route, so the metrics' replay of the
    # gates from positions alone must find every arrival's route complete: S% is arrivals over aircraft that left.
    tr = stream_run
    _, completed = replay_route(tr)
    arrived = tr.flight_reason == ARRIVED
    assert arrived.sum() > 20 and completed[arrived].all()
    left = tr.flight_reason > ALOFT
    assert compute_metrics(tr).success_pct == pytest.approx(100.0 * arrived.sum() / left.sum(), rel=1e-12)


def test_a_flights_last_move_is_replayed_to_where_it_left_when_its_slot_refills():
    # Flight 0 enters the corridor (sample 1) and leaves through its exit gate in step 2, where it is removed; slot 0
    # holds flight 1, far upstream, at sample 2. Its last move (to its exit position) completes its route.
    pos = np.array([[[[-50.0, 0.0]], [[950.0, 0.0]], [[-2000.0, 0.0]], [[-1990.0, 0.0]]]])
    t1 = pos.shape[1]
    tr = Trajectories(dt=1.0, sep_min_m=300.0, goal_radius_m=200.0, metering_interval_s=0.0, v_max_mps=90.0,
                      pos=pos, heading=np.zeros((1, t1, 1)), speed=np.full((1, t1, 1), 50.0),
                      active=np.ones((1, t1, 1), dtype=bool), arrival_step=np.full((1, 1), -1),
                      corridors=np.array([[[0.0, 0.0, 0.0, 1000.0, 600.0]]]), route=np.zeros((1, 1, 1), dtype=int),
                      goal=np.full((1, 1, 2), 2000.0), flight=np.array([[[0], [0], [1], [1]]]),
                      flight_slot=np.array([[0, 0]]), flight_inflow=np.zeros((1, 2), dtype=int),
                      flight_request_s=np.zeros((1, 2)), flight_entry_step=np.array([[0, 2]]),
                      flight_exit_step=np.array([[2, -1]]), flight_reason=np.array([[TIMEOUT, ALOFT]]),
                      flight_route=np.zeros((1, 2, 1), dtype=int), flight_goal=np.full((1, 2, 2), 2000.0),
                      flight_goal_interval_s=np.zeros((1, 2)), flight_entry_pos=np.array([[[-50.0, 0.0],
                                                                                            [-2000.0, 0.0]]]),
                      flight_exit_pos=np.array([[[1050.0, 0.0], [np.nan, np.nan]]]), requested=np.array([2]),
                      offered_per_h=1.0)
    _, completed = replay_route(tr)
    assert completed.tolist() == [[True, False]]
    far = dataclasses.replace(tr, flight_exit_pos=np.array([[[990.0, 0.0], [np.nan, np.nan]]]))
    assert replay_route(far)[1].tolist() == [[False, False]]   # left short of the exit: not completed


def test_benchmark_rows_of_streams_show_the_accounting(stream_run):
    from corridorsb3.analysis.benchmark_tables import rows_table

    row = {"policy": "sequencer", "setting": "paper", "deconfliction": "none", "scenario": EXAMPLE, "agents": 8,
           "seed": 1, **compute_metrics(stream_run).to_dict(), **stream_accounting(stream_run).to_dict()}
    table = rows_table([row])
    assert "| thru/h |" in table and "| delay s |" in table
    assert f"| {row['spawned']} | {row['arrived']} |" in table
    plain = {k: v for k, v in row.items() if k not in stream_accounting(stream_run).to_dict()}
    assert "thru/h" not in rows_table([plain])
    mixed = rows_table([row, plain]).splitlines()
    assert "| thru/h |" in mixed[0] and "| n/a | n/a |" in mixed[-1]   # the fixed fleet's row has no accounting
