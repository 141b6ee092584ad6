"""The exact neighbour search (corridorsb3/sim/neighbours.py, sample_pairs.py, column_sum.py): the k-d tree finds what all pairs find, bit for bit,
on states built to break it (ties at the sensing radius and between entities, aircraft on top of each other, a
lattice, inactive aircraft, goals among the nearest, K beyond the entities), and every reader (observation,
reward, deconfliction) gives the same results through either."""

import dataclasses

import numpy as np
import pytest

from corridorsb3.control.deconfliction import filter_fleet, make_layer, neighbour_sum, sensed_of
from corridorsb3.envs.env import make_fleet
from corridorsb3.sim.config import EnvConfig, ObservationConfig, RewardConfig, merge_config
from corridorsb3.sim.geometry import pairwise
from corridorsb3.sim.column_sum import column_sum
from corridorsb3.sim.neighbours import (KD_TREE_FROM, SEARCHES, Nearest, _nearest_all_pairs, _nearest_kd_tree,
                                        close_pairs, dense_offsets, nearest_entities, resolve)
from corridorsb3.sim.sample_pairs import nearest_distance, sample_pairs
from corridorsb3.sim.observation import sense_entities
from corridorsb3.sim.reward import StepEvents, step_reward
from corridorsb3.sim.state import CriticLayout

RADIUS = 2500.0


def _state(seed: int, b: int, n: int, g: int):
    """``pos`` (B N, 2), ``active`` (B N,), ``goals`` (B, G, 2): integer coordinates (exact distances, so many
    exact ties), partly on a 300 m lattice, some aircraft on top of others, some exactly at the sensing radius
    of another (a 1500-2000-2500 triangle), goals on and near aircraft, and padded goals far away."""
    rng = np.random.default_rng(seed)
    side = max(1.0, np.sqrt(n)) * 900.0
    pos = np.round(rng.uniform(-side, side, (b * n, 2)))
    lattice = rng.random(b * n) < 0.4
    pos[lattice] = 300.0 * rng.integers(-4, 5, (int(lattice.sum()), 2))
    m = b * n
    if m > 1:
        for _ in range(max(1, m // 5)):                                  # on top of another aircraft of its episode
            i = int(rng.integers(m))
            j = (i // n) * n + int(rng.integers(n))
            pos[j] = pos[i]
        for _ in range(max(1, m // 5)):                                  # exactly at the sensing radius
            i = int(rng.integers(m))
            j = (i // n) * n + int(rng.integers(n))
            if i != j:
                pos[j] = pos[i] + rng.choice([[1500.0, 2000.0], [-2000.0, 1500.0], [0.0, -2500.0], [2500.0, 0.0]])
    active = rng.random(m) < 0.8
    goals = np.round(rng.uniform(-side, side, (b, g, 2)))
    for k in range(b):
        if g and n:
            goals[k, 0] = pos[k * n + int(rng.integers(n))] + [300.0, 0.0]   # among an aircraft's nearest
        if g > 1 and n:
            goals[k, 1] = pos[k * n + int(rng.integers(n))] + [0.0, RADIUS]  # exactly at its radius
        if g > 2:
            goals[k, -1] = 1.0e9                                          # a padded row
    return pos, active, goals


def _equal(a: Nearest, b: Nearest) -> None:
    for f in dataclasses.fields(Nearest):
        x, y = getattr(a, f.name), getattr(b, f.name)
        assert x.shape == y.shape and x.dtype.kind == y.dtype.kind, f.name
        assert np.array_equal(x, y), f.name


def _brute(pos, active, goals, k, radius):
    """Per row, sorted Python lists: the sensed entities (by (distance, index)) and the two nearest aircraft."""
    b, g = goals.shape[:2]
    n = pos.shape[0] // b
    out = []
    for r in range(pos.shape[0]):
        e = r // n
        ent = [(float(np.hypot(*(pos[e * n + j] - pos[r]))), j) for j in range(n) if active[e * n + j] and j != r % n]
        air = sorted(ent)
        ent += [(float(np.hypot(*(goals[e, q] - pos[r]))), n + q) for q in range(g)]
        out.append(([j for d, j in sorted(ent) if d <= radius][:k], [j for _, j in air[:2]]))
    return out


CASES = [(b, n, g, k) for b, n, g, k in [(1, 1, 1, 8), (1, 2, 1, 8), (3, 2, 2, 1), (2, 3, 1, 2), (4, 10, 2, 8),
                                         (1, 40, 3, 8), (2, 25, 1, 30), (1, 120, 3, 8), (3, 60, 2, 3),
                                         (1, 200, 2, 16), (2, 7, 0, 8), (1, 5, 2, 50)]]


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("b, n, g, k", CASES)
def test_the_tree_finds_what_all_pairs_find(seed, b, n, g, k):
    pos, active, goals = _state(seed, b, n, g)
    dense = _nearest_all_pairs(pos, active, goals, k, RADIUS)
    _equal(_nearest_kd_tree(pos, active, goals, k, RADIUS), dense)
    # ... and all pairs is what a sort by (distance, index) gives.
    for r, (sensed, two) in enumerate(_brute(pos, active, goals, min(k, n + g), RADIUS)):
        assert dense.order[r, :len(sensed)].tolist() == sensed and dense.valid[r].sum() == len(sensed)
        assert dense.near[r, dense.near_ok[r]].tolist() == two[:dense.near.shape[1]]


def test_the_state_has_what_it_is_built_to_have():
    pos, active, goals = _state(0, 1, 120, 3)
    d = dense_offsets(pos, active, goals)[3]
    assert (d == RADIUS).any() and (d == 0.0).any()                      # at the radius, on top of each other
    assert any(len(set(row[np.isfinite(row)])) < np.isfinite(row).sum() for row in d)   # equal distances


def test_a_crowd_on_one_point_and_a_lattice_need_more_candidates_and_still_agree():
    """30 aircraft on one point: every row's first neighbours tie at 0, beyond any first query's candidates."""
    pos = np.zeros((130, 2))
    pos[30:] = 300.0 * np.stack(np.meshgrid(np.arange(10), np.arange(10)), axis=-1).reshape(-1, 2) + 5000.0
    active = np.ones(130, bool)
    goals = np.array([[[5000.0, 5300.0], [0.0, 0.0]]])
    for k in (1, 8, 40):
        _equal(_nearest_kd_tree(pos, active, goals, k, RADIUS), _nearest_all_pairs(pos, active, goals, k, RADIUS))


@pytest.mark.parametrize("seed", range(4))
def test_where_the_tree_and_hypot_order_two_points_differently_hypot_wins(seed):
    """Satellites at nearly one distance round each of 300 centres (10 km apart): the tree's distances rank some
    pairs the other way round from np.hypot's, by an ulp, or tie them where hypot does not; the order kept is
    hypot's."""
    from scipy.spatial import cKDTree

    rng = np.random.default_rng(seed)
    centres = np.round(rng.uniform(-500, 500, (300, 2)), 3) + 10_000.0 * np.arange(300)[:, None]
    ang = rng.uniform(0, 2 * np.pi, (300, 8))
    r = rng.uniform(100, 2000, (300, 1))
    sat = centres[:, None] + r[..., None] * np.stack([np.cos(ang), np.sin(ang)], axis=-1)
    off = sat - centres[:, None]
    sat = centres[:, None] + off * (r / np.hypot(off[..., 0], off[..., 1]))[..., None]
    pos = np.concatenate([centres, sat.reshape(-1, 2)])
    active = np.ones(len(pos), bool)
    goals = np.full((1, 1, 2), 1e9)
    d, i = cKDTree(pos).query(centres, k=9)
    h = np.hypot(*(pos[i] - centres[:, None]).transpose(2, 0, 1))
    assert (np.diff(h, axis=1) < 0).any()                 # the tree's order is not hypot's: ulp inversions
    dense = _nearest_all_pairs(pos, active, goals, 8, RADIUS)
    for k in range(1, 9):                                 # K slots are the first K of a stable sort
        got = _nearest_kd_tree(pos, active, goals, k, RADIUS)
        for f in ("order", "valid", "dx", "dy", "dist"):
            assert np.array_equal(getattr(got, f), getattr(dense, f)[:, :k]), (k, f)
        assert np.array_equal(got.near, dense.near) and np.array_equal(got.near_dx, dense.near_dx)


def test_an_inactive_aircraft_far_from_its_episode_still_senses_it_and_no_other():
    """The tree holds every episode, shifted apart by more than the extent of every row, asking rows included: a
    frozen aircraft 80 km out still finds its own episode's aircraft before any other episode's."""
    b, n = 4, 6
    pos, active, goals = _state(3, b, n, 2)
    active[:] = True
    pos[n + 2] = [80_000.0, 0.0]
    active[n + 2] = False
    _equal(_nearest_kd_tree(pos, active, goals, 8, RADIUS), _nearest_all_pairs(pos, active, goals, 8, RADIUS))


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("lattice", [False, True])
def test_one_episode_all_active_the_common_case(seed, lattice):
    """Every aircraft active in one episode (the tree's fast path): a random scatter, and a lattice whose ties fall
    at the K-th neighbour."""
    rng = np.random.default_rng(seed)
    n = 300
    pos = (300.0 * np.stack(np.meshgrid(np.arange(20), np.arange(15)), axis=-1).reshape(-1, 2) if lattice
           else rng.uniform(0, 8000, (n, 2)))
    active = np.ones(n, bool)
    goals = np.array([[pos[7] + [150.0, 0.0]]])
    for k in (1, 4, 8, 12):
        _equal(_nearest_kd_tree(pos, active, goals, k, 700.0), _nearest_all_pairs(pos, active, goals, k, 700.0))


def test_twins_in_one_episode_with_an_inactive_aircraft():
    """Pairs of aircraft on one point, in one episode with an aircraft that does not fly: the tree may return the
    twin before oneself, at the same distance 0."""
    rng = np.random.default_rng(11)
    pos = rng.uniform(0, 20_000, (80, 2))
    pos[40:43] = pos[0:3]
    active = np.ones(80, bool)
    active[79] = False
    goals = np.array([[[5000.0, 5000.0]]])
    _equal(_nearest_kd_tree(pos, active, goals, 8, RADIUS), _nearest_all_pairs(pos, active, goals, 8, RADIUS))


def test_the_searches_resolve_and_match_the_config_choices():
    assert resolve("auto", KD_TREE_FROM - 1) == "all-pairs" and resolve("auto", KD_TREE_FROM) == "kd-tree"
    assert resolve("all-pairs", 1000) == "all-pairs" and resolve("kd-tree", 2) == "kd-tree"
    with pytest.raises(ValueError, match="unknown neighbour search"):
        resolve("grid", 10)
    field = next(f for f in dataclasses.fields(ObservationConfig) if f.name == "neighbour_search")
    assert tuple(field.metadata["choices"]) == SEARCHES and field.default == "auto"


def test_the_geometry_rows_live_and_sensed_aircraft():
    b, n = 3, 12
    pos, active, goals = _state(4, b, n, 2)
    cfg = merge_config(EnvConfig(), {"observation": {"neighbour_search": "kd-tree", "max_nodes": 5}})
    geo = sense_entities(cfg, goals, pos, active, b)
    dx, dy, dist, live = dense_offsets(pos, active, goals)
    assert np.array_equal(geo.live, live)
    rows = np.arange(m := b * n)[:, None]
    assert np.array_equal(geo.dx, dx[rows, geo.order]) and np.array_equal(geo.dist, dist[rows, geo.order])
    sensed = np.zeros((m, n + 2), bool)
    np.put_along_axis(sensed, geo.order, geo.valid, axis=1)
    assert np.array_equal(geo.sensed_aircraft(n), sensed[:, :n])
    sub = np.arange(2 * n, 3 * n).tolist() + np.arange(0, n).tolist()     # episodes 2 then 0
    part = geo.rows(np.array(sub))
    whole = sense_entities(cfg, goals[[2, 0]], pos[sub], active[sub], 2)
    for f in dataclasses.fields(part):
        assert np.array_equal(getattr(part, f.name), getattr(whole, f.name)), f.name


# --- the pairs ---------------------------------------------------------------------------------------------------

@pytest.mark.parametrize("seed", range(4))
def test_close_pairs_hold_every_pair_within_the_radius(seed):
    b, n = 3, 50
    pos, active, _ = _state(seed, b, n, 0)
    i, j = close_pairs(pos, active, b, 300.0)
    got = set(zip(i.tolist(), j.tolist()))
    assert len(got) == i.size and (i < j).all() and (i // n == j // n).all() and active[i].all() and active[j].all()
    d = pairwise(pos.reshape(b, n, 2), active.reshape(b, n))[2]
    want = {(e * n + p, e * n + q) for e, p, q in zip(*np.nonzero(np.triu(d <= 300.0, 1)))}
    assert want <= got and all(np.hypot(*(pos[q] - pos[p])) <= 300.0 * (1 + 1e-9) for p, q in got)


@pytest.mark.parametrize("seed", range(3))
def test_sample_pairs_and_nearest_distance_are_the_dense_ones(seed):
    rng = np.random.default_rng(seed)
    s, n = 60, 80                                                         # several trees of samples
    pos = np.round(rng.uniform(0, 4000, (s, n, 2)))
    pos[:, :10] = pos[:, 10:20]                                           # on top of each other
    pos[:, 20] = pos[:, 21] + [180.0, 240.0]                               # exactly at 300 m
    active = rng.random((s, n)) < 0.85
    active[0] = False                                                     # a sample with none
    active[1, 1:] = False                                                 # ... and with one
    pos[~active] = np.nan                                                 # never read
    d = pairwise(np.nan_to_num(pos), active)[2]
    si, ii, jj = np.nonzero(np.triu(d <= 300.0, 1))
    sample, i, j, dist = sample_pairs(pos, active, 300.0)
    assert np.array_equal(sample, si) and np.array_equal(i, ii) and np.array_equal(j, jj)
    assert np.array_equal(dist, d[si, ii, jj])
    assert np.array_equal(nearest_distance(pos, active), d.min(axis=-1))


# --- the readers, through each search ----------------------------------------------------------------------------

def _events(seed, b, n, search, **kw):
    rng = np.random.default_rng(seed)
    pos, counted, _ = _state(seed, b, n, 0)
    pos = pos / 3.0                                                       # closer: many pairs within reach
    m = b * n
    for r in range(0, m - 1, 7):
        if (r + 1) // n == r // n:
            pos[r] = pos[r + 1] + [0.0, 300.0]                            # exactly at d_s
    return StepEvents(counted=counted, pos=pos, pos_before=pos - 10.0, heading=rng.choice([0.0, np.pi / 2, 1.0], m),
                      reference=pos + 500.0, gates_crossed=np.zeros(m, int), near_entrance=np.zeros(m, bool),
                      heading_error=np.zeros(m), wrong_phase=np.zeros(m, bool), out_of_bounds=np.zeros(m, bool),
                      arrived=np.zeros(m, bool), neighbour_search=search, progress=np.round(pos[:, 0] / 10.0) * 10.0,
                      speed=rng.choice([31.0, 60.0, 90.0], m), speed_range_mps=(30.8, 90.0), **kw)


@pytest.mark.parametrize("seed", range(3))
@pytest.mark.parametrize("b, n", [(1, 1), (2, 2), (3, 30), (1, 150)])
@pytest.mark.parametrize("weights", [{}, {"separation_margin_m": 150.0},
                                     {"headway": 1.0, "leader_speed": 0.5, "separation_margin_m": 50.0}])
def test_the_reward_is_the_same_through_each_search(seed, b, n, weights):
    w = RewardConfig(**weights)
    got = {s: step_reward(w, 300.0, _events(seed, b, n, s), episodes=b) for s in SEARCHES}
    ref_total, ref_terms = got["all-pairs"]
    assert (ref_terms["separation"] != 0).any() or n < 3
    for total, terms in got.values():
        assert np.array_equal(total, ref_total)
        for name, v in terms.items():
            assert np.array_equal(v, ref_terms[name]), name


def _fleets(name, n, b, seed, **kw):
    out = {}
    for s in ("all-pairs", "kd-tree"):
        f = make_fleet(name, n_agents=n, n_envs=b, observation={"neighbour_search": s}, **kw)
        f.reset(range(b), [seed + k for k in range(b)])
        out[s] = f
    return out


@pytest.mark.parametrize("name, n, b", [("consecutive", 10, 3), ("split", 5, 2), ("single", 2, 2),
                                        ("consecutive", 1, 2)])
def test_observations_rewards_and_layers_are_the_same_through_each_search(name, n, b):
    fleets = _fleets(name, n, b, seed=7)
    rng = np.random.default_rng(0)
    layers = [make_layer(x) for x in ("mvp", "cbf")]
    for step in range(60):
        u = rng.uniform(-1, 1, (b * n, 2))
        u[::3] = [0.0, 1.0]
        out = {}
        for s, f in fleets.items():
            flown = [filter_fleet(layer, f, u) for layer in layers]
            res = f.step(flown[step % 2][0])
            out[s] = (f.observations(), res.reward, flown, f.critic_blocks(CriticLayout(max(n, 2))))
        (oa, ra, fa, ca), (ob, rb, fb, cb) = out["all-pairs"], out["kd-tree"]
        assert np.array_equal(oa, ob) and np.array_equal(ra, rb) and np.array_equal(ca, cb)
        for (x, hx), (y, hy) in zip(fa, fb):
            assert np.array_equal(x, y) and np.array_equal(hx, hy)
        if not fleets["all-pairs"].running.any():
            break


def test_a_crowded_wide_episode_is_the_same_through_each_search():
    """A few steps of 150 aircraft in one episode of the benchmark's wide approach (the tree's own regime)."""
    from pathlib import Path

    net = str(Path(__file__).resolve().parents[2] / "benchmarks" / "wide-approach.yaml")
    fleets = _fleets(net, 150, 1, seed=3)
    rng = np.random.default_rng(1)
    for _ in range(5):
        u = rng.uniform(-1, 1, (150, 2))
        res = {s: (f.step(u).reward, f.observations()) for s, f in fleets.items()}
        assert np.array_equal(res["all-pairs"][0], res["kd-tree"][0])
        assert np.array_equal(res["all-pairs"][1], res["kd-tree"][1])


def test_neighbour_sum_adds_as_the_dense_columns_do():
    """MVP's sums over the sensed slots have the bits of the same terms summed over the episode's columns."""
    rng = np.random.default_rng(0)
    for n in (3, 9, 10, 17, 40, 150):
        b = 4
        pos, active, goals = _state(n, b, n, 2)
        cfg = merge_config(EnvConfig(), {"observation": {"max_nodes": 8}})
        geo = sense_entities(cfg, goals, pos / 5.0, np.ones_like(active), b)
        heading, speed = rng.uniform(-np.pi, np.pi, b * n), rng.uniform(31, 90, b * n)
        sensed = sensed_of(geo, n, heading, speed)
        terms = np.where(sensed.mask & (rng.random(sensed.mask.shape) < 0.7),
                         rng.normal(size=sensed.mask.shape) * 10.0 ** rng.integers(-8, 3, sensed.mask.shape), 0.0)
        dense = np.zeros((b * n, n + 1))
        np.put_along_axis(dense, sensed.cols, terms, axis=1)
        assert np.array_equal(neighbour_sum(terms, sensed), dense[:, :n].sum(axis=1))
        assert n <= 3 or ((terms != 0).sum(axis=1) > 2).any()


@pytest.mark.parametrize("n", [1, 2, 7, 8, 9, 10, 16, 17, 100, 128, 129, 136, 257, 1000, 2000])
def test_column_sum_is_numpys_sum_of_the_dense_rows(n):
    rng = np.random.default_rng(n)
    r, s = 300, min(n, 10)
    cols = np.array([rng.choice(n + 3, size=s, replace=False) for _ in range(r)])   # some beyond n: dropped
    vals = rng.normal(size=(r, s)) * 10.0 ** rng.integers(-8, 8, (r, s))
    dense = np.zeros((r, n + 3))
    np.put_along_axis(dense, cols, vals, axis=1)
    assert np.array_equal(column_sum(vals, cols, n), dense[:, :n].sum(axis=1))


def test_nearest_entities_dispatches_on_the_search():
    pos, active, goals = _state(1, 2, 70, 2)
    got = [nearest_entities(pos, active, goals, 8, RADIUS, s) for s in SEARCHES]
    _equal(got[0], got[1])
    _equal(got[1], got[2])
