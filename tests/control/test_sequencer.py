import numpy as np
import pytest

from corridorsb3.analysis.evaluation import evaluate_rows
from corridorsb3.control import CONTROLLERS, make_controller
from corridorsb3.control.scripted import ScriptedController
from corridorsb3.control.sequencer import SequencerController
from corridorsb3.envs.env import make_fleet
from corridorsb3.sim.observation import ObservationLayout


def _fleet(states, scenario="single", **params):
    """A one-episode fleet with aircraft placed by hand in the first corridor's frame: ``(s_m, lat_m,
    heading_rad relative to the axis, speed_mps)`` each. Returns the fleet and the sequencer's actions."""
    fleet = make_fleet(scenario, n_agents=len(states), n_envs=1)
    fleet.reset([0], [0])
    x0, y0, h0 = fleet.corridors[0, :3]
    c, s = np.cos(h0), np.sin(h0)
    s_m, lat_m, psi, v = np.asarray(states, dtype=float).T
    fleet.place(np.arange(len(states)), np.stack([x0 + s_m * c - lat_m * s, y0 + s_m * s + lat_m * c], axis=1),
                h0 + psi, v, np.where(s_m < 0, 1, 2))
    ctrl = SequencerController(fleet.config, fleet.obs_layout, **params)
    return fleet, ctrl(fleet.observations())


def test_a_pure_function_of_each_row():
    fleet = make_fleet("consecutive", n_agents=5, n_envs=3)
    fleet.reset([0, 1, 2], [0, 1, 2])
    ctrl = SequencerController(fleet.config, fleet.obs_layout)
    obs = fleet.observations()
    a = ctrl(obs)
    assert a.shape == (15, 2) and np.all(np.abs(a) <= 1)
    assert np.array_equal(a, ctrl(obs))
    assert np.array_equal(a[7], ctrl(obs[7:8])[0])


def test_keeps_its_lane_instead_of_the_gate_centre():
    """Level with the gate's left lane and aligned, it flies straight on; the scripted controller turns to the
    centreline."""
    fleet, a = _fleet([(-800.0, 180.0, 0.0, 60.0)])
    scripted = ScriptedController(fleet.config, fleet.obs_layout)(fleet.observations())
    assert abs(a[0, 0]) < 0.05
    assert scripted[0, 0] < -0.2   # towards the axis (right of the heading)


def test_a_later_slot_slows_the_follower_not_the_leader():
    """Two aircraft on the same lane before the gate, 250 m apart (less than the separation plus the margin):
    the one behind slows down, the one ahead does not."""
    _, a = _fleet([(-600.0, 180.0, 0.0, 60.0), (-850.0, 180.0, 0.0, 60.0)])
    accel = a[:, 1]
    assert accel[1] < -0.5 and accel[0] > accel[1] + 0.5


def test_other_lane_is_no_conflict_with_a_lane_clearance():
    """With ``lane_clearance_m``, the same pair on opposite lanes (360 m apart across) keeps its speed."""
    _, same = _fleet([(-600.0, 180.0, 0.0, 60.0), (-650.0, 180.0, 0.0, 60.0)], lane_clearance_m=340.0)
    _, apart = _fleet([(-600.0, 180.0, 0.0, 60.0), (-650.0, -180.0, 0.0, 60.0)], lane_clearance_m=340.0)
    assert apart[1, 1] > same[1, 1] + 0.5


def test_car_following_inside_is_smooth():
    """Inside, the follower's command grows with the gap: no bang-bang."""
    cmds = [_fleet([(1200.0, 0.0, 0.0, 70.0), (1200.0 - gap, 0.0, 0.0, 70.0)])[1][1, 1]
            for gap in (400.0, 550.0, 700.0, 900.0)]
    assert all(np.diff(cmds) >= 0) and cmds[-1] > cmds[0]
    assert -1.0 <= cmds[0] < cmds[-1] <= 1.0
    assert sum(abs(c) < 0.999 for c in cmds) >= 2   # not only the two ends of the range


def test_stretches_the_path_when_minimum_speed_is_too_fast():
    """At minimum speed, with its slot far behind the leader's, it turns off the direct line (outwards)."""
    _, a = _fleet([(-350.0, 180.0, 0.0, 31.0), (-380.0, 180.0, 0.0, 31.0), (-420.0, 180.0, 0.0, 31.0)])
    assert a[2, 0] > 0.5                           # left, away from the axis, for an aircraft left of it
    assert abs(a[0, 0]) < 0.05 and abs(a[1, 0]) < 0.05   # the first two make their slots without it


def test_needs_the_sequencing_features():
    fleet = make_fleet("single", n_agents=2, n_envs=1)
    with pytest.raises(ValueError, match="layout 2"):
        SequencerController(fleet.config, ObservationLayout(max_nodes=8, version=1))


def test_registry():
    fleet = make_fleet("single", n_agents=2, n_envs=1)
    assert set(CONTROLLERS) == {"scripted", "sequencer"}
    assert isinstance(make_controller("sequencer", fleet.config, fleet.obs_layout), SequencerController)
    with pytest.raises(ValueError, match="known: scripted, sequencer"):
        make_controller("oracle", fleet.config, fleet.obs_layout)


def test_separates_better_than_the_scripted_rule():
    """On 20 seeded episodes of single at 5 aircraft, the sequencer's I% is below the scripted controller's, with
    no lower success."""
    fleet = make_fleet("single", n_agents=5, n_envs=1)
    out = {}
    for name in CONTROLLERS:
        (row,), _ = evaluate_rows(make_controller(name, fleet.config, fleet.obs_layout), "single", [5], 20, seed=5)
        out[name] = row
    assert out["sequencer"]["intervention_pct"] < 0.75 * out["scripted"]["intervention_pct"]
    assert out["sequencer"]["success_pct"] >= out["scripted"]["success_pct"]
