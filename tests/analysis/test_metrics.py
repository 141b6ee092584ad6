"""Each metric on hand-built trajectories whose answers are known."""

import numpy as np
import pytest

from corridorsb3.analysis.metrics import compute_metrics, replay_route
from corridorsb3.analysis.trajectories import Trajectories

# One corridor: entrance (0, 0), flown east (heading 0), L = 1000 m, w = 600 m. Goal at (1500, 0).
COR = np.array([[0.0, 0.0, 0.0, 1000.0, 600.0]])


def make(pos, active=None, arrival=None, route=None, goal=(1500.0, 0.0), metering_s=6.0, corridors=COR):
    """``pos`` (T+1, N, 2) for one episode."""
    pos = np.asarray(pos, float)[None]
    t1, n = pos.shape[1], pos.shape[2]
    active = np.ones((1, t1, n), bool) if active is None else np.asarray(active, bool)[None]
    arrival = np.full((1, n), -1) if arrival is None else np.asarray(arrival)[None]
    route = np.zeros((1, n, 1), int) if route is None else np.asarray(route)[None]
    return Trajectories(dt=1.0, sep_min_m=300.0, goal_radius_m=200.0, metering_interval_s=metering_s,
                        v_max_mps=100.0, pos=pos, heading=np.zeros((1, t1, n)), speed=np.full((1, t1, n), 100.0),
                        active=active, arrival_step=arrival, corridors=np.asarray(corridors, float)[None],
                        route=route, goal=np.tile(np.asarray(goal, float), (1, n, 1)))


def straight(y, n_steps=16, x0=-100.0, v=100.0):
    return np.array([[x0 + v * t, y] for t in range(n_steps + 1)])


def test_conformance_counts_traversal_samples_only():
    # x = -100, 0, ..., 1500: samples with s in [0, 1000] are t = 1..11 (11 samples).
    inside = straight(0.0)
    outside = straight(400.0)          # |lat| = 400 > 300: never in bounds
    drift = straight(0.0)
    drift[7:, 1] = 350.0               # t = 7..11 out of bounds: 6 of 11 in bounds
    tr = make(np.stack([inside, outside, drift], axis=1))
    m = compute_metrics(tr)
    assert m.conformance_pct == pytest.approx(100 * (1 + 0 + 6 / 11) / 3)


def test_success_needs_arrival_and_every_gate():
    through = straight(0.0)
    around = straight(500.0)                         # bypasses the entrance gate
    tr = make(np.stack([through, around], axis=1), arrival=[15, 15])
    current, completed = replay_route(tr)
    assert completed.tolist() == [[True, False]]
    assert compute_metrics(tr).success_pct == 50.0
    tr2 = make(np.stack([through, around], axis=1), arrival=[15, -1])
    assert compute_metrics(tr2).success_pct == 50.0


def test_side_wall_entry_does_not_count_as_entered():
    p = np.array([[500.0, 800.0 - 100 * t] for t in range(17)])       # enters through the north wall
    p[9:] = [[500.0 + 100 * (t - 8), 0.0] for t in range(9, 17)]     # then flies east along the axis
    tr = make(p[:, None, :], arrival=[16])
    assert replay_route(tr)[1][0, 0] == np.False_


def test_completion_time():
    a, b = straight(0.0), straight(-200.0)
    assert compute_metrics(make(np.stack([a, b], 1), arrival=[12, 15])).completion_s == 15.0
    assert compute_metrics(make(np.stack([a, b], 1), arrival=[12, -1])).completion_s == 16.0  # episode length


def test_delta_d_and_minimum_separation():
    a = straight(0.0)
    b = straight(250.0)                                            # 250 m apart for all 17 samples
    m = compute_metrics(make(np.stack([a, b], 1)))
    assert m.delta_d_count == 17 and m.delta_d_mean_m == pytest.approx(50.0) and m.delta_d_std_m == 0.0
    assert m.min_separation_m == pytest.approx(250.0)
    c = straight(0.0)
    c[:, 1] = np.linspace(100.0, 500.0, 17)                        # 100..500 m from a
    m = compute_metrics(make(np.stack([a, c], 1)))
    d = np.linspace(100.0, 500.0, 17)
    viol = 300 - d[d < 300]
    assert m.delta_d_count == viol.size and m.delta_d_mean_m == pytest.approx(viol.mean())
    assert m.delta_d_std_m == pytest.approx(viol.std())
    far = compute_metrics(make(np.stack([a, straight(900.0)], 1)))
    assert (far.delta_d_mean_m, far.delta_d_std_m, far.delta_d_count) == (0.0, 0.0, 0)


def test_inactive_aircraft_do_not_count():
    a, b = straight(0.0), straight(100.0)
    active = np.ones((17, 2), bool)
    active[5:, 1] = False                                          # b arrived at t = 5
    m = compute_metrics(make(np.stack([a, b], 1), active=active))
    assert m.delta_d_count == 5


def test_intervention_share_of_traversal_samples():
    a = straight(0.0)
    b = straight(0.0, x0=-100.0)
    b[:, :] = [5000.0, 5000.0]                                       # far away, not level with the corridor
    b[4:7, :] = a[4:7] + [0.0, 200.0]                                # 3 samples (t = 4, 5, 6) next to a
    m = compute_metrics(make(np.stack([a, b], 1)))
    # a: 3 of its 10 traversal samples crowded (t = 1..10; at t = 11 it is on the exit gate, which ends its
    # route: phase 3). b: its traversal samples are t = 4, 5, 6, all crowded (it is level with the corridor only
    # then, and never entered, so it still has a current corridor).
    assert m.intervention_pct == pytest.approx(100 * (3 / 10 + 3 / 3) / 2)


def test_metering_share():
    p = np.stack([straight(0.0), straight(400.0), straight(-400.0)], 1)
    assert compute_metrics(make(p, arrival=[2, 16, 9])).metering_pct == 100.0     # gaps 7, 7
    assert compute_metrics(make(p, arrival=[10, 14, 12])).metering_pct == 0.0     # gaps 2, 2
    assert compute_metrics(make(p, arrival=[2, 14, 10])).metering_pct == 50.0     # gaps 8, 4


def test_two_corridors_route_replay():
    cors = np.array([[0.0, 0.0, 0.0, 500.0, 600.0], [1000.0, 0.0, 0.0, 500.0, 600.0]])
    p = straight(0.0, n_steps=20)
    tr = make(p[:, None, :], route=[[0, 1]], corridors=cors, goal=(2000.0, 0.0), arrival=[20])
    current, completed = replay_route(tr)
    assert current[0, 0, 0] == 0 and current[0, 12, 0] == 1 and completed[0, 0]
    assert current[0, 16, 0] == -1 and current[0, -1, 0] == -1     # after the last exit: no current corridor
    # Traversal samples: s in [0, 500] of corridor 0 (t = 1..5), then of corridor 1 (t = 11..15): all in bounds.
    assert compute_metrics(tr).conformance_pct == 100.0


def test_samples_after_the_last_exit_are_not_traversal_samples():
    # a flies the corridor, exits at t = 11 (x = 1000), then turns back west outside the north wall (y = 400),
    # level with the corridor again, with b beside it: neither C nor I may change. b's own route is a corridor
    # 10 km away, so b has no traversal samples of its own.
    a = straight(0.0, n_steps=11)
    back = np.array([[1000.0 - 100 * k, 400.0] for k in range(1, 10)])       # t = 12..20, s = 900..100
    a = np.concatenate([a, back])
    b = np.full_like(a, 9000.0)
    b[12:] = back + [0.0, 150.0]                                               # 150 m from a: a violation
    cors = np.concatenate([COR, [[20_000.0, 10_000.0, 0.0, 1000.0, 600.0]]])
    flown = make(np.stack([a, b], 1), route=[[0], [1]], corridors=cors)
    far = a.copy()
    far[12:] = [[1000.0 + 100 * k, 5000.0] for k in range(1, 10)]             # the same exit, then far away
    ref = make(np.stack([far, b], 1), route=[[0], [1]], corridors=cors)
    m, r = compute_metrics(flown), compute_metrics(ref)
    assert replay_route(flown)[0][0, 12:, 0].tolist() == [-1] * 9
    # a alone has traversal samples (t = 1..10, all in bounds, none crowded); b is never level with it.
    assert m.conformance_pct == r.conformance_pct == 100.0
    assert m.intervention_pct == r.intervention_pct == 0.0
    # The pooled delta d still sees the pair-steps after the exit; the per-episode form only in-corridor ones.
    assert m.delta_d_count == 9 and m.delta_d_mean_m == pytest.approx(150.0)
    assert m.delta_d_episode_median_m == 0.0 and m.clean_episodes_pct == 100.0


def _episodes(*pos_per_episode):
    """Trajectories of several one-episode ``make`` calls with the same shapes, stacked over episodes."""
    trs = [make(p) for p in pos_per_episode]
    t = trs[0]
    return Trajectories(dt=t.dt, sep_min_m=t.sep_min_m, goal_radius_m=t.goal_radius_m,
                        metering_interval_s=t.metering_interval_s, v_max_mps=t.v_max_mps,
                        **{k: np.concatenate([getattr(x, k) for x in trs]) for k in
                           ("pos", "heading", "speed", "active", "arrival_step", "corridors", "route", "goal")})


def _pair(offset_y, only_at=None, upstream=False):
    """Two aircraft flying the corridor side by side ``offset_y`` apart, or far apart except at sample
    ``only_at``; ``upstream`` moves everything 2 km before the entrance (no traversal sample at all)."""
    a = straight(0.0)
    b = straight(offset_y) if only_at is None else straight(3000.0)
    if only_at is not None:
        b[only_at] = a[only_at] + [0.0, offset_y]
    pair = np.stack([a, b], 1)
    if upstream:
        pair = pair - [2000.0 + 1700.0, 0.0]
    return pair


def test_per_episode_delta_d():
    clean = _pair(900.0)
    one = _pair(200.0, only_at=5)                       # one violating pair-step, in the corridor: 300 - 200
    upstream = _pair(100.0, only_at=5, upstream=True)   # its only violation is before every corridor
    m = compute_metrics(_episodes(clean))
    assert (m.delta_d_episode_median_m, m.delta_d_episode_mean_m, m.delta_d_episode_std_m) == (0.0, 0.0, 0.0)
    assert m.clean_episodes_pct == 100.0 and m.delta_d_count == 0
    m = compute_metrics(_episodes(one))
    assert m.delta_d_episode_median_m == pytest.approx(100.0) and m.clean_episodes_pct == 0.0
    assert m.delta_d_count == 1 and m.delta_d_mean_m == pytest.approx(100.0)
    m = compute_metrics(_episodes(upstream))
    assert m.delta_d_count == 1 and m.delta_d_mean_m == pytest.approx(200.0)   # pooled: counted
    assert m.delta_d_episode_mean_m == 0.0 and m.clean_episodes_pct == 100.0   # per episode: not
    # Several violating steps in one episode: the mean shortfall of that episode (300-250 and 300-100).
    both = _pair(250.0, only_at=3)
    both[7, 1] = both[7, 0] + [0.0, 100.0]
    assert compute_metrics(_episodes(both)).delta_d_episode_mean_m == pytest.approx(125.0)


def test_per_episode_delta_d_median_mean_std_over_episodes():
    e100, e50, e0 = _pair(200.0, only_at=5), _pair(250.0, only_at=5), _pair(900.0)
    odd = compute_metrics(_episodes(e100, e0, e50))                 # values 100, 0, 50
    assert odd.delta_d_episode_median_m == pytest.approx(50.0)
    assert odd.delta_d_episode_mean_m == pytest.approx(50.0)
    assert odd.delta_d_episode_std_m == pytest.approx(np.std([100.0, 0.0, 50.0]))
    assert odd.clean_episodes_pct == pytest.approx(100 / 3)
    even = compute_metrics(_episodes(e100, e0, e50, e0))           # values 100, 0, 50, 0
    assert even.delta_d_episode_median_m == pytest.approx(25.0)
    assert even.delta_d_episode_mean_m == pytest.approx(37.5)
    assert even.clean_episodes_pct == pytest.approx(50.0)


def test_success_by_the_authors_rule_counts_exits_without_arrival():
    # Both fly the corridor through its gates (exit at x = 1000 by t = 11); only the first arrives.
    a, b = straight(0.0), straight(100.0)
    around = straight(500.0)                          # bypasses the entrance gate: no exit counted
    m = compute_metrics(make(np.stack([a, b, around], axis=1), arrival=[15, -1, -1]))
    assert m.success_pct == pytest.approx(100 / 3)
    assert m.success_authors_pct == pytest.approx(200 / 3)
    short = straight(0.0, n_steps=8)                  # x reaches 700 only: still in the corridor at the end
    assert compute_metrics(make(short[:, None, :])).success_authors_pct == 0.0


def test_completion_by_the_authors_rule_is_the_last_indexed_aircraft_at_350_m():
    # Goal (1500, 0); x = -100 + 100 t: the last-indexed aircraft is within 350 m from x = 1150, t = 12.5 -> 13.
    first, last = straight(0.0), straight(0.0)
    first[:, 0] -= 300.0                              # the first aircraft trails and arrives later, at 16
    tr = make(np.stack([first, last], axis=1), arrival=[-1, 14])
    m = compute_metrics(tr)
    assert m.completion_s == 16.0                     # ours: the episode's length, one never arrived
    assert m.completion_authors_s == 13.0             # theirs: the last-indexed aircraft only
    # A last-indexed aircraft that never comes within 350 m counts the episode's length.
    far = straight(600.0, x0=-2000.0)
    assert compute_metrics(make(np.stack([last, far], axis=1))).completion_authors_s == 16.0
