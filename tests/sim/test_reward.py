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
