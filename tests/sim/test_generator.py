"""The random network generator (#32): reproducible, within its parameters, flyable geometry, the same checks as a
file, and a sampled network that flies identically when written to a file and read back."""

import math

import numpy as np
import pytest

from corridorsb3.analysis.evaluation import run_episodes
from corridorsb3.control import make_controller
from corridorsb3.envs.env import make_env, resolve
from corridorsb3.envs.spec import EnvSpec
from corridorsb3.sim.config import EnvConfig, merge_config
from corridorsb3.sim.engine import Fleet
from corridorsb3.sim.generator import RandomNetworks, _check_clear, sample_network
from corridorsb3.sim.network import NetworkError, load_network, parse_network
from corridorsb3.sim.network_scenario import network_scenario_class
from conftest import route_joints

SEEDS = range(40)


def _space(**params) -> RandomNetworks:
    space = RandomNetworks(**params)
    space.validate()
    return space


def test_the_same_seed_draws_the_same_network_and_another_seed_another():
    space = _space()
    a, b = sample_network(space, 5), sample_network(space, 5)
    assert a.corridor_ids == b.corridor_ids and a.successors == b.successors
    np.testing.assert_allclose([c.as_array() for c in a.corridors], [c.as_array() for c in b.corridors], atol=1e-9)
    others = {tuple(np.round(sample_network(space, s).corridors[0].as_array(), 3)) for s in range(10)}
    assert len(others) == 10


def test_draws_stay_within_the_parameters_and_cover_the_building_blocks():
    space = _space()
    tightest = EnvConfig().aircraft.v_min_mps / EnvConfig().aircraft.omega_max_radps   # 411 m
    kinds = set()
    left = right = 0
    for s in SEEDS:
        net = sample_network(space, s)
        assert all(1200.0 - 0.1 <= c.length_m <= 2400.0 + 0.1 and c.width_m == 600.0 for c in net.corridors)
        trunk = [k for k, cid in enumerate(net.corridor_ids) if cid.startswith("T")]
        feeders = [cid for cid in net.corridor_ids if cid.startswith("F")]
        branches = [cid for cid in net.corridor_ids if cid.startswith("B")]
        assert 1 <= len(trunk) <= 3 and len(net.inflows) in (1, 2, 3)
        assert len(feeders) == (len(net.inflows) if len(net.inflows) > 1 else 0)
        assert len(branches) in (0, 2, 3) and len(net.goals) == max(1, len(branches))
        kinds.add((len(net.inflows), len(trunk), max(1, len(branches))))
        for turn, chord, straight in route_joints(net):
            if straight:
                assert 300.0 - 0.2 <= chord <= 600.0 + 0.2
                continue
            assert math.radians(20.0) - 1e-3 <= abs(turn) <= math.radians(90.0) + 1e-3
            # The next entrance is where the arc ends: chord = 2 r sin(|turn| / 2), r within the drawn factors.
            radius = chord / (2.0 * math.sin(abs(turn) / 2.0))
            assert 1.5 * tightest - 1.0 <= radius <= 2.5 * tightest + 1.0, (s, radius)
            left, right = left + (turn > 0), right + (turn < 0)
        assert abs(sum(f.share for f in net.inflows) - 1.0) < 1e-6
    assert left and right
    # Every inflow count, chain length and split appears in 40 draws.
    assert {k[0] for k in kinds} == {1, 2, 3} and {k[1] for k in kinds} == {1, 2, 3} and {k[2] for k in kinds} == {1, 2, 3}


def test_the_radii_follow_the_active_preset():
    space = _space(straight_probability=0.0, chain=[2, 2], inflows=[1, 1], branches=[1, 1])
    paper = sample_network(space, 3)
    authors = sample_network(space, 3, merge_config(EnvConfig(), {"setting": "authors-code"}))
    (t_p, c_p, _), = route_joints(paper)
    (t_a, c_a, _), = route_joints(authors)
    r_p, r_a = c_p / (2 * math.sin(abs(t_p) / 2)), c_a / (2 * math.sin(abs(t_a) / 2))
    assert 1.5 * 411.1 - 1 <= r_p <= 2.5 * 411.1 + 1
    # Five times the turn rate: 82 m tightest, 123-206 m drawn, floored at the corridor's width.
    assert r_a == pytest.approx(600.0, abs=1.0)
    wide = sample_network(_space(straight_probability=0.0, chain=[2, 2], inflows=[1, 1], branches=[1, 1],
                                 radius_factor=[10.0, 10.0]), 3, merge_config(EnvConfig(), {"setting": "authors-code"}))
    (t_w, c_w, _), = route_joints(wide)
    assert c_w / (2 * math.sin(abs(t_w) / 2)) == pytest.approx(10.0 * 82.2, rel=1e-2)


def test_every_draw_passes_the_checks_a_file_passes():
    space = _space()
    for s in range(12):
        net = sample_network(space, s, with_text=True)
        again = parse_network(net.text, "again.yaml")                  # the file's own validation
        scn, cfg = resolve(network_scenario_class(again, "again.yaml")())
        scn.check_fleet(10, cfg)                                       # 10 aircraft fit, nothing clips
        _check_clear(again)
        assert again.sha256 == net.sha256 and len(net.sha256) == 64


def test_a_spawn_area_over_a_corridor_is_refused():
    text = """
corridors:
  - {id: A, entrance_m: [0, 0], heading_deg: 0, length_m: 2000, width_m: 600, goal: G}
  - {id: B, entrance_m: [-1500, 2000], heading_deg: -90, length_m: 2000, width_m: 600, next: A}
goals: [{id: G, position_m: [2800, 0]}]
inflows: [{id: in, corridor: A, share: 0.5}, {id: in2, corridor: B, share: 0.5}]
"""
    # A's spawn area runs 400-2200 m upstream of its entrance, across B (at x = -1500).
    with pytest.raises(NetworkError, match="spawn area of inflow 'in' overlaps corridor 'B'"):
        _check_clear(parse_network(text, "x.yaml"))


def test_episodes_of_different_networks_step_together_as_they_would_alone():
    space = _space()
    config = resolve(space)[1]
    seeds = [31, 32, 33]
    together = Fleet(space, 3, config, n_envs=3)
    alone = [Fleet(space, 3, config, n_envs=1) for _ in seeds]
    together.reset(range(3), seeds)
    for f, seed in zip(alone, seeds):
        f.reset([0], [seed])
    assert len({len(s.layout().corridors) for s in together.episode_scenarios}) > 1   # different sizes, padded
    probe = make_env("random", n_agents=3)
    ctl = make_controller("sequencer", probe.config, probe.obs_layout)
    for _ in range(400):
        obs = together.observations()
        np.testing.assert_allclose(obs, np.concatenate([f.observations() for f in alone]), atol=1e-6)
        u = np.asarray(ctl(obs), dtype=float)
        both = together.step(u)
        for k, f in enumerate(alone):
            one = f.step(u[3 * k:3 * k + 3])
            np.testing.assert_allclose(both.reward[3 * k:3 * k + 3], one.reward, atol=1e-9)
            np.testing.assert_array_equal(both.arrived[3 * k:3 * k + 3], one.arrived)
            assert both.truncated[k] == one.truncated[0] and both.terminated[k] == one.terminated[0]
    np.testing.assert_allclose(together.pos, np.concatenate([f.pos for f in alone]), atol=1e-6)
    assert (together.arrival_step >= 0).sum() > 0


def test_overlapping_corridors_are_refused():
    text = """
corridors:
  - {id: A, entrance_m: [0, 0], heading_deg: 0, length_m: 2000, width_m: 600, next: B}
  - {id: B, entrance_m: [2600, 0], heading_deg: 90, length_m: 1500, width_m: 600, next: C}
  - {id: C, entrance_m: [2600, 1900], heading_deg: -135, length_m: 2400, width_m: 600, goal: G}
goals: [{id: G, position_m: [500, 100]}]
inflows: [{id: in, corridor: A, share: 1}]
"""
    with pytest.raises(NetworkError, match="'A' and 'C' overlap"):
        _check_clear(parse_network(text, "x.yaml"))


def test_a_sampled_network_flies_identically_from_its_file(tmp_path):
    space = _space()
    net = sample_network(space, 11, with_text=True)
    path = tmp_path / "n.yaml"
    path.write_text(net.text)
    ctl_env = make_env(str(path), n_agents=5)
    ctl = make_controller("sequencer", ctl_env.config, ctl_env.obs_layout)
    from_file = run_episodes(ctl, str(path), 5, 3, seed=4)
    drawn = run_episodes(ctl, network_scenario_class(sample_network(space, 11), "drawn")(), 5, 3, seed=4)
    assert load_network(path).corridors == net.corridors
    np.testing.assert_allclose(from_file.pos, drawn.pos, atol=1e-6)
    np.testing.assert_array_equal(from_file.arrival_step, drawn.arrival_step)


@pytest.mark.parametrize("params, words", [
    ({"chain": [0, 2]}, "chain"),
    ({"inflows": [1, 4]}, "inflows"),
    ({"turn_deg": [10, 120]}, "turn_deg"),
    ({"radius_factor": [0.5, 1.0]}, "tighter"),
    ({"length_m": [2000, 1000]}, "low <= high"),
    ({"length_m": "long"}, "length_m"),
    ({"aircraft": 0}, "aircraft"),
])
def test_bad_parameters_are_one_line_errors(params, words):
    with pytest.raises(ValueError, match=words) as info:
        _space(**params)
    assert "\n" not in str(info.value)


def test_parameters_no_draw_satisfies_are_refused_before_flying():
    with pytest.raises(ValueError, match="no network of seed 0 passed"):
        make_env("random", n_agents=5, scenario_params={"aircraft": 400})   # no spawn area holds 400


def test_each_episode_flies_its_own_network_and_a_seed_decides_it():
    space = _space()
    config = resolve(space)[1]
    fleet = Fleet(space, 3, config, n_envs=4)
    fleet.reset(range(4), [10, 11, 12, 10])
    names = [s.name for s in fleet.episode_scenarios]
    assert names[0] == names[3] and len(set(names)) == 3
    for b, scn in enumerate(fleet.episode_scenarios):
        lay = scn.layout()
        np.testing.assert_array_equal(fleet.episode_corridors[b, :len(lay.corridors)], lay.corridor_array())
        assert np.isnan(fleet.episode_corridors[b, len(lay.corridors):]).all()
    # The same seed in another slot, after other episodes there, draws the same network and the same spawn.
    fleet.reset([1], [10])
    assert fleet.episode_scenarios[1].name == names[0]
    np.testing.assert_allclose(fleet.pos[3:6], fleet.pos[0:3], atol=1e-9)   # nothing stepped yet
    other = Fleet(space, 3, config, n_envs=2)
    other.reset([0, 1], [12, 10])
    np.testing.assert_allclose(other.pos[0:3], fleet.pos[6:9], atol=1e-9)
    np.testing.assert_allclose(other.pos[3:6], fleet.pos[0:3], atol=1e-9)
    with pytest.raises(ValueError, match="encodes one layout"):
        fleet.state()


def test_unseeded_resets_redraw_every_k_episodes():
    space = _space(redraw_every=3)
    fleet = Fleet(space, 3, resolve(space)[1], n_envs=1)
    fleet.reset([0], [1])
    names = [fleet.episode_scenarios[0].name]
    for _ in range(6):
        fleet.reset([0], [None])
        names.append(fleet.episode_scenarios[0].name)
    assert names[0] == names[1] == names[2] and names[3] == names[4] == names[5] and names[6] != names[5]
    assert names[3] != names[0]


def test_one_layout_scenarios_keep_one_table_for_every_episode():
    fleet = Fleet(resolve("split")[0], 3, EnvConfig(), n_envs=3)
    fleet.reset(range(3), [0, 1, 2])
    assert not fleet.per_episode_layouts
    assert all(s is fleet.scenario for s in fleet.episode_scenarios)
    np.testing.assert_array_equal(fleet.episode_corridors[2], fleet.corridors)
    assert fleet.state().shape[0] == 3


def test_a_drawn_network_rotated_and_moved_gives_the_same_observations():
    from corridorsb3.envs.env import CorridorEnv

    from conftest import Transformed

    scn = network_scenario_class(sample_network(_space(), 21), "drawn")()
    e1 = CorridorEnv(scn, n_agents=6)
    e2 = CorridorEnv(Transformed(base=scn, angle_rad=2.1, offset_m=(-4000.0, 7000.0)), n_agents=6)
    o1, _ = e1.reset(seed=3)
    o2, _ = e2.reset(seed=3)
    rng = np.random.default_rng(0)
    for _ in range(80):
        for a in o1:
            np.testing.assert_allclose(o1[a], o2[a], atol=1e-4)
        acts = {a: rng.uniform(-1, 1, 2) for a in e1.agents}
        o1, *_ = e1.step(acts)
        o2, *_ = e2.step(acts)


def test_a_sensing_radius_that_would_reach_the_padded_goals_is_refused():
    config = merge_config(EnvConfig(), {"observation": {"sensing_radius_m": 5.0e8}})
    with pytest.raises(ValueError, match="padded goal rows"):
        Fleet(_space(), 3, config, n_envs=2)


def test_a_model_of_another_generator_version_is_flown_with_a_note():
    from corridorsb3.learn.card import META_FORMAT, GeneratorRecord, ModelCard
    from corridorsb3.learn.modelio import model_env
    from corridorsb3.sim.observation import ObservationLayout

    card = ModelCard(format=META_FORMAT, scenario="random", policy="graph", obs_layout=ObservationLayout(8),
                     generator=GeneratorRecord(0, {"chain": [1, 1]}))
    notes = []
    assert model_env(card, note=notes.append).scenario_params == {"chain": [1, 1]}
    assert len(notes) == 1 and "generator version 0" in notes[0]


# --- installed layouts mixed in (scenario_params.layouts) ----------------------------------------------------------
@pytest.mark.parametrize("layouts, words", [
    ({"nowhere": 0.2}, "nowhere"),
    ({"single": 0.0}, "share of layout 'single'"),
    ({"single": 1.5}, "share of layout 'single'"),
    ({"single": 0.6, "split": 0.6}, "sum to 1.2"),
    ({"random": 0.2}, "draws its own layouts"),
    ([["single", 0.2]], "must map scenario names"),
    ({"single": True}, "share of layout 'single'"),
    ({"single": -0.1}, "share of layout 'single'"),
])
def test_bad_layouts_are_one_line_errors(layouts, words):
    with pytest.raises(ValueError, match=words) as info:
        _space(layouts=layouts)
    assert "\n" not in str(info.value)


@pytest.mark.parametrize("seconds", [0.0, -5.0, 3601.0, True])
def test_a_bad_layout_episode_length_is_a_one_line_error(seconds):
    with pytest.raises(ValueError, match="layout_episode_s") as info:
        _space(layouts={"single": 0.2}, layout_episode_s=seconds)
    assert "\n" not in str(info.value)


def test_without_layouts_an_episode_draws_only_its_network():
    # Mixing is opt-in: an empty ``layouts`` takes nothing more from the episode's generator, so the networks
    # (and every model's evaluation episodes) stay what they were.
    space = _space()
    config = resolve(space)[1]
    scn = space.draw_episode(np.random.default_rng(7), None, True, config).scenario
    assert scn.name == f"random-{int(np.random.default_rng(7).integers(2**31 - 1))}"


def test_mixed_layouts_fly_their_own_layout_and_episode_length():
    space = _space(layouts={"consecutive": 0.3, "split": 0.3}, layout_episode_s=90.0)
    config = resolve(space)[1]
    assert config.episode_s == 400.0
    assert space.layout_capacity()[0] >= len(resolve("split")[0].layout().corridors)
    fleet = Fleet(space, 5, config, n_envs=60)
    fleet.reset(range(60), list(range(60)))
    kinds = [s.name for s in fleet.episode_scenarios]
    counts = {k: sum(n == k for n in kinds) for k in ("consecutive", "split")}
    assert 8 <= counts["consecutive"] <= 30 and 8 <= counts["split"] <= 30, counts
    for b, scn in enumerate(fleet.episode_scenarios):
        mixed = scn.name in ("consecutive", "split")
        assert fleet.episode_steps[b] == (90 if mixed else 400), (b, scn.name)
        lay = scn.layout()
        np.testing.assert_allclose(fleet.episode_corridors[b, :len(lay.corridors)], lay.corridor_array(), atol=1e-9)
        if mixed:
            assert fleet.episodes[b].flown == 1 and fleet.episodes[b].steps == 90
            assert scn.layout().corridors == resolve(scn.name)[0].layout().corridors
    # A seed decides which kind, and its spawn, in any slot.
    again = Fleet(space, 5, config, n_envs=2)
    again.reset([0, 1], [17, 3])
    assert [s.name for s in again.episode_scenarios] == [kinds[17], kinds[3]]
    np.testing.assert_allclose(again.pos[:5], fleet.pos[85:90], atol=1e-9)


def test_a_mixed_layout_episode_ends_at_its_own_length():
    env = make_env("random", n_agents=3, scenario_params={"layouts": {"single": 1.0}, "layout_episode_s": 30.0})
    env.reset(seed=4)
    assert env.fleet.episode_scenarios[0].name == "single"
    steps, truncs = 0, {}
    while env.agents:
        _, _, _, truncs, _ = env.step({a: np.zeros(2, dtype=np.float32) for a in env.agents})
        steps += 1
    assert steps == 30 and all(truncs.values()) and truncs


def test_vector_episodes_of_mixed_lengths_end_each_at_its_own():
    from corridorsb3.envs.fleet_vec import FleetVecEnv

    space = _space(layouts={"single": 0.5}, layout_episode_s=25.0)
    venv = FleetVecEnv(space, [3] * 8, resolve(space)[1], seed=2)
    venv.reset()
    fleet = venv.groups[0].fleet
    short = np.array([s.name == "single" for s in fleet.episode_scenarios])
    assert short.any() and (~short).any()
    for t in range(25):
        _, _, dones, infos = venv.step(np.zeros((venv.num_envs, 2), dtype=np.float32))
    ended = dones.reshape(8, 3).all(axis=1)
    np.testing.assert_array_equal(ended, short)       # zero actions arrive nowhere in 25 s: only the cut ends
    assert all(infos[i]["TimeLimit.truncated"] for i in np.flatnonzero(dones))


def _flies_single(tr) -> np.ndarray:
    """``(E,)`` the episodes that flew the single scenario's layout (its one corridor, and no other)."""
    row = resolve("single")[0].layout().corridor_array()[0]
    return np.isnan(tr.corridors[:, 1:, 0]).all(axis=1) & np.isclose(tr.corridors[:, 0], row, atol=1e-9).all(axis=1)


def test_an_evaluation_batch_of_mixed_lengths_stops_each_episode_at_its_end():
    from corridorsb3.analysis.metrics import compute_metrics

    params = {"layouts": {"single": 0.5}, "layout_episode_s": 40.0}
    probe = make_env("random", n_agents=3, scenario_params=params)
    ctl = make_controller("sequencer", probe.config, probe.obs_layout)
    # Batches of two: where both are single layouts, the batch lasts 40 steps, the others 400, and the join pads it.
    tr = run_episodes(ctl, "random", 3, 12, seed=0, batch_envs=2, env=EnvSpec(scenario_params=params))
    single = _flies_single(tr)
    assert single.reshape(6, 2).all(axis=1).any() and (~single).sum() >= 2 and tr.n_steps == 400
    np.testing.assert_array_equal(tr.episode_steps, np.where(single, 40, 400))
    # Cut at 40 s: none of its aircraft flies or arrives after (the sequencer needs about a minute for it).
    assert not tr.active[single, 41:].any() and not (tr.arrival_step[single] > 40).any()
    np.testing.assert_allclose(tr.pos[single, 41:], np.broadcast_to(tr.pos[single, 40:41], tr.pos[single, 41:].shape))
    assert (tr.arrival_step[~single] > 40).any()                # the networks fly on
    # T of an episode that not all finished is its own length.
    last = np.where((tr.arrival_step >= 0).all(axis=1), tr.arrival_step.max(axis=1), np.where(single, 40, 400))
    assert compute_metrics(tr).completion_s == pytest.approx(last.mean(), abs=1e-9)
    assert (last[single] == 40).any()
    # A plot of such an episode ends at its own end, not at the batch's padding.
    from corridorsb3.analysis.plotting import _last_sample
    assert [_last_sample(tr, e) for e in range(len(last))] == last.tolist()


def test_mixed_lengths_give_the_same_metrics_whatever_the_batches():
    from corridorsb3.analysis.metrics import compute_metrics

    params = {"layouts": {"single": 0.5}, "layout_episode_s": 40.0}
    probe = make_env("random", n_agents=3, scenario_params=params)
    ctl = make_controller("sequencer", probe.config, probe.obs_layout)
    trs = [run_episodes(ctl, "random", 3, 8, seed=1, batch_envs=k, deconfliction="mvp",
                        env=EnvSpec(scenario_params=params)) for k in (1, 8)]
    got = [compute_metrics(tr).to_dict() for tr in trs]
    # The share counts the steps each episode flew, its own length's, none of the padding after it.
    tr = trs[1]
    assert len(set(tr.episode_lengths)) == 2
    num = sum((tr.intervened[e, 1:n + 1] & tr.active[e, :n]).sum() for e, n in enumerate(tr.episode_lengths))
    den = sum(tr.active[e, :n].sum() for e, n in enumerate(tr.episode_lengths))
    assert got[0]["filter_active_pct"] > 0 and got[0]["filter_active_pct"] == pytest.approx(100 * num / den, rel=1e-12)
    for key, value in got[0].items():
        assert got[1][key] == pytest.approx(value, rel=1e-9, abs=1e-9), key


def test_mixed_trajectories_keep_their_lengths_in_a_file(tmp_path):
    from corridorsb3.analysis.trajectories import Trajectories

    params = {"layouts": {"single": 0.5}, "layout_episode_s": 40.0}
    probe = make_env("random", n_agents=3, scenario_params=params)
    ctl = make_controller("sequencer", probe.config, probe.obs_layout)
    tr = run_episodes(ctl, "random", 3, 4, seed=0, env=EnvSpec(scenario_params=params))
    tr.save_npz(tmp_path / "t.npz")
    back = Trajectories.load_npz(tmp_path / "t.npz")
    np.testing.assert_array_equal(back.episode_lengths, tr.episode_lengths)
    assert set(tr.episode_lengths) == {40, 400}


def test_a_changed_layouts_builds_its_layouts_again():
    import copy

    space = _space(layouts={"single": 0.5})
    other = copy.copy(space)
    other.layouts = {"split": 0.5}
    assert [type(s).name for _, _, s in other._mixed_layouts()] == ["split"]
    assert [type(s).name for _, _, s in space._mixed_layouts()] == ["single"]
    with pytest.raises(ValueError, match="shorter than one step"):
        Fleet(_space(layouts={"single": 0.5}, layout_episode_s=0.4), 3, resolve(space)[1])


def test_the_order_layouts_are_written_in_does_not_change_the_draws():
    # A model records its parameters as sorted JSON: the episodes of a seed must not depend on the YAML's order.
    a = _space(layouts={"split": 0.2, "consecutive": 0.3})
    b = _space(layouts={"consecutive": 0.3, "split": 0.2})
    config = resolve(a)[1]
    names = [[s.draw_episode(np.random.default_rng(k), None, True, config).scenario.name for k in range(30)]
             for s in (a, b)]
    assert names[0] == names[1] and {"split", "consecutive"} <= set(names[0])
