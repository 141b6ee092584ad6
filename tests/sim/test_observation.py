"""The observation's features on hand-placed aircraft, with values computed by hand (signs and scales pinned)."""

import numpy as np
import pytest

from corridorsb3 import Goal, make_env
from corridorsb3.sim.observation import EGO_SLICES, NODE_SLICES, ObservationLayout

from conftest import Placed, first_arrives, vertical_corridor

ES = EGO_SLICES


def _env(pos, heading, speed, length_m=1600.0, **kw):
    # The corridor's entrance is at (0, L/2) and it is flown south; the goal 1 km past its exit.
    scen = Placed(corridors=(vertical_corridor(length_m),), goals=(Goal(0.0, -length_m / 2 - 1000.0),),
                  pos=np.array(pos, float), heading=np.array(heading, float), speed=np.array(speed, float))
    env = make_env(scen, n_agents=len(pos), **kw)
    obs, _ = env.reset(seed=0)
    return env, obs


def test_corridor_features():
    # 400 m past the entrance (s = 400 of 1600), 150 m east of the axis. Facing south, east is on the left, so
    # d_center (positive to the left of the axis) is +150 / 600.
    env, obs = _env([[150.0, 400.0]], [-np.pi / 2], [60.0])
    o = obs["aircraft_0"]
    assert o[ES["d_entrance"]][0] == pytest.approx(0.25) and o[ES["d_exit"]][0] == pytest.approx(0.75)
    assert o[ES["d_center"]][0] == pytest.approx(0.25)
    assert o[ES["corridor_size"]].tolist() == pytest.approx([1600 / 2000, 600 / 2000])
    assert o[ES["heading"]].tolist() == pytest.approx([1.0, 0.0], abs=1e-6)     # along the axis
    assert o[ES["phase"]].tolist() == [1, 0, 0] and o[ES["final_leg"]][0] == 1.0
    ac = env.config.aircraft
    assert o[ES["speed"]][0] == pytest.approx(2 * (60 - ac.v_min_mps) / (ac.v_max_mps - ac.v_min_mps) - 1,
                                              abs=1e-6)


def test_body_frame_signs():
    # Ego flies north at the origin; a neighbour 500 m west (its left) and 100 m ahead: body x = 100, y = +500.
    env, obs = _env([[0.0, 3000.0], [-500.0, 3100.0]], [np.pi / 2, np.pi / 2], [60.0, 80.0])
    o = obs["aircraft_0"]
    assert o[ES["neighbours"]][:2].tolist() == pytest.approx([100 / 2000, 500 / 2000], abs=1e-6)
    assert o[ES["neighbour_present"]].tolist() == [1.0, 0.0]
    lay = env.obs_layout
    _, nodes, mask = lay.split(o)
    ns = NODE_SLICES
    first = nodes[0]
    assert mask[0] == 1.0 and first[ns["entity_type"]].tolist() == [1.0, 0.0]  # the nearest entity: the aircraft
    assert first[ns["rel_pos"]].tolist() == pytest.approx([100 / 2000, 500 / 2000], abs=1e-6)
    # It is 20 m/s faster in the same direction: +20 along the body x, over v_max.
    assert first[ns["rel_vel"]].tolist() == pytest.approx([20 / env.config.aircraft.v_max_mps, 0.0], abs=1e-6)
    # The reference (the entrance at (0, 800), 2.2 km behind): body x = -2200.
    assert o[ES["reference"]].tolist() == pytest.approx([-2200 / 2000, 0.0], abs=1e-6)


def test_metering_wait_after_an_arrival():
    # Aircraft 0 arrives at once; aircraft 1 shares the goal: its wait is (6 - 1) / 6 one step later.
    env, obs = first_arrives()
    assert obs["aircraft_1"][ES["metering_wait"]][0] == pytest.approx(1.0)
    obs, *_ = env.step({a: np.array([0.0, 0.0]) for a in env.agents})
    assert obs["aircraft_1"][ES["metering_wait"]][0] == pytest.approx(5 / 6)


def test_layout_sizes():
    lay = ObservationLayout(max_nodes=8)
    assert (lay.ego_dim, lay.node_dim, lay.size) == (26, 12, 26 + 96 + 8)


def test_sequencing_features_by_hand():
    # Ego at (0, 3000) flies south at 60 m/s; the other at (200, 2000) flies north at 40 m/s. Relative position
    # (200, -1000), relative velocity (0, +100): they close at 100 * 1000 / |p| m/s, the closest approach is in
    # 10 s at 200 m (the lateral offset). On the route (s = 800 - y before the entrance at y = 800) the ego is at
    # -2200 m and the other at -1200 m: 1000 m ahead.
    env, obs = _env([[0.0, 3000.0], [200.0, 2000.0]], [-np.pi / 2, np.pi / 2], [60.0, 40.0])
    v_max = env.config.aircraft.v_max_mps
    _, nodes, mask = env.obs_layout.split(obs["aircraft_0"])
    ns = NODE_SLICES
    first = nodes[0]
    assert mask[0] == 1.0 and first[ns["entity_type"]].tolist() == [1.0, 0.0]
    assert first[ns["route_ahead"]][0] == pytest.approx(1000 / 2000, abs=1e-6)
    assert first[ns["closing_speed"]][0] == pytest.approx(100 * 1000 / np.hypot(200, 1000) / v_max, abs=1e-6)
    assert first[ns["t_cpa"]][0] == pytest.approx(10 / 60, abs=1e-6)
    assert first[ns["d_cpa"]][0] == pytest.approx(200 / 2000, abs=1e-6)
    # Seen from the other aircraft, the ego is 1000 m behind on the route; closing and the CPA are symmetric.
    _, nodes1, _ = env.obs_layout.split(obs["aircraft_1"])
    assert nodes1[0][ns["route_ahead"]][0] == pytest.approx(-0.5, abs=1e-6)
    assert nodes1[0][ns["t_cpa"]][0] == pytest.approx(10 / 60, abs=1e-6)


def test_opening_aircraft_have_no_future_closest_approach():
    # The same pair flying apart: the distance opens (negative closing speed) and the closest approach is now.
    env, obs = _env([[0.0, 3000.0], [200.0, 2000.0]], [np.pi / 2, -np.pi / 2], [60.0, 40.0])
    _, nodes, _ = env.obs_layout.split(obs["aircraft_0"])
    ns = NODE_SLICES
    assert nodes[0][ns["closing_speed"]][0] < 0
    assert nodes[0][ns["t_cpa"]][0] == 0.0
    assert nodes[0][ns["d_cpa"]][0] == pytest.approx(np.hypot(200, 1000) / 2000, abs=1e-6)


def test_sequencing_off_leaves_only_those_features_zero():
    on, obs_on = _env([[0.0, 3000.0], [200.0, 2000.0]], [-np.pi / 2, np.pi / 2], [60.0, 40.0])
    off, obs_off = _env([[0.0, 3000.0], [200.0, 2000.0]], [-np.pi / 2, np.pi / 2], [60.0, 40.0],
                        observation={"sequencing": False})
    ns = NODE_SLICES
    seq = np.r_[ns["route_ahead"].start:ns["d_cpa"].stop]
    _, a, _ = on.obs_layout.split(obs_on["aircraft_0"])
    _, b, _ = off.obs_layout.split(obs_off["aircraft_0"])
    assert np.all(b[:, seq] == 0) and np.any(a[:, seq] != 0)
    keep = np.setdiff1d(np.arange(a.shape[1]), seq)
    np.testing.assert_array_equal(a[:, keep], b[:, keep])


def test_route_progress_continues_into_the_next_corridor():
    # Corridor A: entrance (0, 800), south, 1600 m (exit (0, -800)); corridor B: entrance (500, -1300), east,
    # 1000 m. The gap from A's exit to B's entrance is 500 * sqrt(2) m. An aircraft 10 m before A's exit flies
    # south through it in one step; on B's leg its progress is 1600 + gap + (x - 500).
    from corridorsb3 import Corridor
    from corridorsb3.sim.engine import Fleet

    a = Corridor(0.0, 800.0, -np.pi / 2, 1600.0, 600.0)
    b = Corridor(500.0, -1300.0, 0.0, 1000.0, 600.0)
    scen = Placed(corridors=(a, b), goals=(Goal(2500.0, -1300.0),), pos=np.array([[0.0, -790.0]]),
                  heading=np.array([-np.pi / 2]), speed=np.array([60.0]))
    env = make_env(scen, n_agents=1)
    fleet = Fleet(scen, 1, env.config)
    fleet.reset([0], [0])
    fleet.place([0], fleet.pos, fleet.heading, fleet.speed, phase=[2])  # inside A (it spawned there)
    assert fleet.route_progress()[0] == pytest.approx(1590.0)
    fleet.step(np.zeros((1, 2)))
    assert fleet.leg[0] == 1 and fleet.corridor[0] == 1
    assert fleet.route_progress()[0] == pytest.approx(1600.0 + 500 * np.sqrt(2) + fleet.pos[0, 0] - 500.0)
