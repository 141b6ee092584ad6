"""The near mid-air collision count (#49): encounters closer than 152.4 m, against an independent recomputation."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from corridorsb3.analysis.evaluation import run_episodes
from corridorsb3.analysis.metrics import NMAC_M, close_pairs, compute_metrics, nmac_encounters
from corridorsb3.analysis.trajectories import Trajectories
from corridorsb3.control import make_controller
from corridorsb3.envs.env import make_fleet
from corridorsb3.envs.spec import EnvSpec

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = str(ROOT / "scenarios" / "networks" / "two-inflows-stream.yaml")


def _brute_force(tr: Trajectories) -> int:
    """Encounters by a loop over samples and every pair of slots: a pair below NMAC_M now that was not the same two
    aircraft below it at the sample before."""
    e, t1, n = tr.active.shape
    count = 0
    for k in range(e):
        for i in range(n):
            for j in range(i + 1, n):
                d = np.hypot(*(tr.pos[k, :, i] - tr.pos[k, :, j]).T)
                below = tr.active[k, :, i] & tr.active[k, :, j] & (d < NMAC_M)
                for t in np.flatnonzero(below):
                    same = (t > 0 and below[t - 1]
                            and (not tr.is_stream or (tr.flight[k, t, i] == tr.flight[k, t - 1, i]
                                                      and tr.flight[k, t, j] == tr.flight[k, t - 1, j])))
                    count += not same
    return count


def _line(distances):
    """Two aircraft 1 km from the origin, ``distances[t]`` m apart at sample ``t``."""
    d = np.asarray(distances, dtype=float)
    t1 = d.size
    pos = np.zeros((1, t1, 2, 2))
    pos[0, :, 1, 0] = d
    return Trajectories(dt=1.0, sep_min_m=300.0, goal_radius_m=200.0, metering_interval_s=0.0, v_max_mps=90.0,
                        pos=pos, heading=np.zeros((1, t1, 2)), speed=np.full((1, t1, 2), 50.0),
                        active=np.ones((1, t1, 2), dtype=bool), arrival_step=np.full((1, 2), -1),
                        corridors=np.array([[[0.0, 0.0, 0.0, 1000.0, 600.0]]]), route=np.zeros((1, 2, 1), dtype=int),
                        goal=np.full((1, 2, 2), 5000.0))


def test_an_encounter_is_counted_once_from_below_to_above_again():
    # below at 1-2 (one), above at 3, below at 4 (two), exactly 152.4 m at 5 (not below), below at 6 (three)
    tr = _line([300, 140, 120, 160, 140, 152.4, 100])
    ep, t, i, j = nmac_encounters(tr)
    assert t.tolist() == [1, 4, 6] and i.tolist() == [0, 0, 0] and j.tolist() == [1, 1, 1]
    row = compute_metrics(tr)
    assert row.nmac_count == 3 and row.nmac_per_1000 == pytest.approx(1500.0) and row.nmac_episodes_pct == 100.0
    tr.active[0, 5:, 1] = False   # one of the two leaves: no more encounters
    assert compute_metrics(tr).nmac_count == 2


def test_in_a_stream_a_new_aircraft_in_a_slot_is_a_new_pair():
    import dataclasses

    tr = _line([300, 140, 120, 120, 120, 300])
    e, t1, n = tr.active.shape
    flight = np.broadcast_to(np.arange(n), (e, t1, n)).copy()
    flight[0, 3:, 1] = 2          # slot 1 holds another aircraft from sample 3 on, still within 152.4 m
    stream = dataclasses.replace(
        tr, flight=flight, flight_slot=np.array([[0, 1, 1]]), flight_inflow=np.zeros((1, 3), dtype=int),
        flight_request_s=np.zeros((1, 3)), flight_entry_step=np.array([[0, 0, 3]]),
        flight_exit_step=np.array([[-1, 3, -1]]), flight_reason=np.array([[0, 1, 0]]),
        flight_route=np.zeros((1, 3, 1), dtype=int), flight_goal=np.full((1, 3, 2), 5000.0),
        flight_goal_interval_s=np.zeros((1, 3)), flight_entry_pos=np.zeros((1, 3, 2)),
        flight_exit_pos=np.full((1, 3, 2), np.nan), requested=np.array([3]), offered_per_h=1.0)
    assert nmac_encounters(tr)[1].tolist() == [1]             # two slots: one encounter
    assert nmac_encounters(stream)[1].tolist() == [1, 3]      # two aircraft pairs: two encounters
    assert compute_metrics(stream).nmac_per_1000 == pytest.approx(1000.0 * 2 / 3)


def test_the_count_of_a_fleet_equals_a_recomputation_from_its_trajectories():
    fleet = make_fleet("consecutive", n_agents=10)
    seq = make_controller("sequencer", fleet.config, fleet.obs_layout)
    tr = run_episodes(seq, "consecutive", 10, 4, seed=1)
    row = compute_metrics(tr)
    assert row.nmac_count == _brute_force(tr) > 0
    assert row.nmac_per_1000 == pytest.approx(1000.0 * row.nmac_count / 40)
    # From the separation's close pairs (what compute_metrics passes) or a search of its own: the same encounters.
    own, given = nmac_encounters(tr), nmac_encounters(tr, close_pairs(tr, tr.sep_min_m))
    assert all(np.array_equal(a, b) for a, b in zip(own, given))


def test_the_count_of_a_stream_follows_aircraft_not_slots():
    fleet = make_fleet(EXAMPLE, n_agents=12)
    seq = make_controller("sequencer", fleet.config, fleet.obs_layout)
    tr = run_episodes(seq, EXAMPLE, 12, 2, seed=6, env=EnvSpec(overrides={"episode_s": 900}))
    row = compute_metrics(tr)
    assert row.nmac_count == _brute_force(tr) > 0
    assert row.nmac_per_1000 == pytest.approx(1000.0 * row.nmac_count / int((tr.flight_slot >= 0).sum()))
