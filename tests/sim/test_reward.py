"""The reward's terms on hand-built events, with values computed by hand (signs and scales pinned)."""

import numpy as np
import pytest

from corridorsb3 import Goal, RewardConfig, make_env
from corridorsb3.sim.reward import StepEvents, front_back_distances, step_reward

from conftest import Placed, vertical_corridor


def _events(pos, heading, **kw):
    n = len(pos)
    base = dict(counted=np.ones(n, bool), pos=np.array(pos, float), pos_before=np.array(pos, float),
                heading=np.array(heading, float), reference=np.array(pos, float), gates_crossed=np.zeros(n, int),
                near_entrance=np.zeros(n, bool), heading_error=np.zeros(n), wrong_phase=np.zeros(n, bool),
                out_of_bounds=np.zeros(n, bool), arrived=np.zeros(n, bool))
    base.update({k: np.asarray(v) for k, v in kw.items()})
    return StepEvents(**base)


def _terms(ev, **weights):
    w = RewardConfig(**{"distance_per_km": 0.0, "progress_per_km": 0.0, **weights})
    return step_reward(w, 300.0, ev)


def test_front_and_back_neighbours():
    # Both fly east; 1 is 200 m ahead of 0: 0 has it in front, 1 has 0 behind.
    front, back, nearest = front_back_distances(np.array([[0.0, 0.0], [200.0, 0.0]]), np.zeros(2), np.ones(2, bool))
    assert front.tolist() == [200.0, np.inf] and back.tolist() == [np.inf, 200.0] and nearest.tolist() == [200, 200]


def test_separation_and_conflict_at_200_m():
    total, terms = _terms(_events([[0.0, 0.0], [200.0, 0.0]], [0.0, 0.0]))
    # (300 - 200) / 300 for the one neighbour each has (in front for 0, behind for 1), weight 1.
    assert terms["separation"] == pytest.approx([-1 / 3, -1 / 3])
    assert terms["conflict"].tolist() == [-1.0, -1.0]
    assert total == pytest.approx([-4 / 3, -4 / 3])
    # A margin makes the penalty start earlier: at 350 m with a 100 m margin, (400 - 350) / 300.
    _, terms = _terms(_events([[0.0, 0.0], [350.0, 0.0]], [0.0, 0.0]), separation_margin_m=100.0)
    assert terms["separation"] == pytest.approx([-1 / 6, -1 / 6]) and terms["conflict"].tolist() == [0, 0]


def test_gates_goal_and_costs():
    far = [[0.0, 0.0], [5000.0, 0.0]]
    _, terms = _terms(_events(far, [0.0, 0.0], gates_crossed=[1, 2], arrived=[True, False],
                              wrong_phase=[False, True], out_of_bounds=[True, False]))
    assert terms["transition"].tolist() == [2.0, 4.0]          # 2 per gate crossed in order
    assert terms["goal"].tolist() == [10.0, 0.0]
    assert terms["wrong_phase"].tolist() == [0.0, -1.0] and terms["boundary"].tolist() == [-0.5, 0.0]
    assert terms["separation"].tolist() == [0.0, 0.0]


def test_progress_and_distance_per_km():
    ev = _events([[0.0, 0.0]], [0.0], pos_before=[[-100.0, 0.0]], reference=[[1000.0, 0.0]])
    total, terms = step_reward(RewardConfig(), 300.0, ev)
    assert terms["progress"] == pytest.approx([5.0 * 0.1])     # 100 m closer, 5 per km
    assert terms["phase"] == pytest.approx([-0.1 * 1.0])       # 1 km from the reference, 0.1 per km
    assert total == pytest.approx(terms["progress"] + terms["phase"])


def test_uncounted_aircraft_get_nothing_and_the_total_is_clipped():
    ev = _events([[0.0, 0.0], [100.0, 0.0]], [0.0, 0.0], counted=[True, False], gates_crossed=[20, 20])
    total, terms = _terms(ev)
    assert total.tolist() == [20.0, 0.0]                       # 40 clipped to 20; the uncounted one: 0
    assert terms["separation"].tolist() == [0.0, 0.0]          # an uncounted aircraft is no neighbour


def test_an_arrival_pays_the_goal_once_in_the_env():
    cor = vertical_corridor(100.0)
    env = make_env(Placed(corridors=(cor,), goals=(Goal(0.0, -300.0),), pos=np.array([[0.0, 110.0]]),
                          heading=np.array([-np.pi / 2]), speed=np.array([60.0])), n_agents=1)
    env.reset(seed=0)
    goals = []
    while env.agents:
        _, _, _, _, infos = env.step({a: np.array([0.0, -1 / 3]) for a in env.agents})
        goals.append(infos["aircraft_0"]["reward_terms"]["goal"])
    assert goals.count(10.0) == 1 and goals[-1] == 10.0


def _placed(states, reward):
    """One step of a single-corridor fleet with aircraft placed by hand at ``(s_m, lat_m, speed_mps)`` in the
    corridor frame (phase from s), heading along the axis, holding speed; returns the step's terms."""
    from corridorsb3.envs.env import make_fleet

    fleet = make_fleet("single", n_agents=len(states), n_envs=1, reward=reward)
    fleet.reset([0], [0])
    x0, y0, h0 = fleet.corridors[0, :3]
    s_m, lat_m, v = np.asarray(states, dtype=float).T
    fleet.place(np.arange(len(states)), np.stack([x0 + s_m * np.cos(h0) - lat_m * np.sin(h0),
                                                  y0 + s_m * np.sin(h0) + lat_m * np.cos(h0)], axis=1),
                np.full(len(states), h0), v, np.where(s_m < 0, 1, 2))
    hold = np.tile([0.0, -1.0 / 3.0], (len(states), 1))   # no turn, no acceleration
    return fleet.step(hold).terms


def test_gate_segments_measure_to_the_gate_not_its_centre():
    centre = _placed([(-1000.0, 200.0, 60.0)], {"distance_per_km": 1.0})["phase"][0]
    segment = _placed([(-1000.0, 200.0, 60.0)], {"distance_per_km": 1.0, "gate_segments": True})["phase"][0]
    after = 1000.0 - 60.0
    assert segment == pytest.approx(-after / 1000.0, abs=1e-6)
    assert centre == pytest.approx(-np.hypot(after, 200.0) / 1000.0, abs=1e-6)
    # Outside the gate's width, the segment's end is the nearest point.
    wide = _placed([(-1000.0, 500.0, 60.0)], {"distance_per_km": 1.0, "gate_segments": True})["phase"][0]
    assert wide == pytest.approx(-np.hypot(after, 200.0) / 1000.0, abs=1e-6)


def test_headway_grades_the_gap_to_the_leader_and_rewards_the_leader_for_speed():
    w = {"headway": 1.0, "headway_s": 3.0, "leader_speed": 0.5}
    # Follower 400 m behind at 60 m/s: wanted 300 + 180 m, so the cost is (480 - 400) / 180.
    t = _placed([(1000.0, 0.0, 60.0), (600.0, 0.0, 60.0)], w)
    assert t["headway"][1] == pytest.approx(-80.0 / 180.0, abs=1e-6) and t["headway"][0] == 0.0
    v_frac = (60.0 - 30.8333) / (90.0 - 30.8333)
    assert t["leader_speed"][0] == pytest.approx(0.5 * v_frac, rel=1e-3) and t["leader_speed"][1] == 0.0
    close = _placed([(1000.0, 0.0, 60.0), (750.0, 0.0, 60.0)], w)["headway"][1]
    far = _placed([(1000.0, 0.0, 60.0), (400.0, 0.0, 60.0)], w)
    assert close == -1.0 and far["headway"][1] == 0.0 and far["leader_speed"][0] == 0.0
    # Off by default: the packaged reward has no such terms.
    assert not _placed([(1000.0, 0.0, 60.0), (750.0, 0.0, 60.0)], {})["headway"].any()


def test_the_time_cost_charges_every_aircraft_still_flying():
    ev = _events([[0.0, 0.0], [5000.0, 0.0]], [0.0, 0.0], counted=[True, False], pos_before=[[-100.0, 0.0], [5000, 0]],
                 reference=[[1000.0, 0.0], [6000.0, 0.0]])
    total0, terms0 = step_reward(RewardConfig(), 300.0, ev)
    total, terms = step_reward(RewardConfig(time=0.05), 300.0, ev)
    assert total0 == pytest.approx([0.5 - 0.1, 0.0])            # progress 100 m at 5 per km, phase 1 km at 0.1
    assert terms["time"].tolist() == [-0.05, 0.0]               # an arrived (uncounted) aircraft pays nothing
    assert total == pytest.approx([0.5 - 0.1 - 0.05, 0.0], abs=1e-12)
    assert terms0["time"].tolist() == [0.0, 0.0] and not np.signbit(terms0["time"]).any()
    with pytest.raises(ValueError, match="time"):
        RewardConfig(time=-0.1).validate()


def test_the_time_cost_stops_at_the_arrival():
    from corridorsb3.envs.env import make_fleet
    from corridorsb3.sim.scenario import Phase

    fleet = make_fleet("single", n_agents=2, n_envs=1, reward={"time": 0.05})
    fleet.reset([0], [0])
    # Aircraft 0 sits just short of the goal, heading for it; aircraft 1 far away.
    goal = fleet.episode_goals[0, 0]
    fleet.place([0], [goal - [0.0, 1.0]], [np.pi / 2], [fleet.config.aircraft.v_min_mps], phase=[int(Phase.DEPARTED)])
    hold = np.tile([0.0, -1.0 / 3.0], (2, 1))
    paid = []
    for _ in range(3):
        step = fleet.step(hold)
        reward, terms, arrived = step.reward, step.terms, step.arrived
        paid.append((terms["time"].tolist(), reward.tolist(), arrived.tolist()))
        total = sum(terms.values())
        clip = fleet.config.reward.clip
        assert reward == pytest.approx(np.clip(total, -clip, clip))
    assert paid[0][2] == [True, False] and paid[0][0] == [-0.05, -0.05]   # charged on its arriving step
    assert all(t == [0.0, -0.05] and r[0] == 0.0 for t, r, _ in paid[1:])   # then never; the other still pays
