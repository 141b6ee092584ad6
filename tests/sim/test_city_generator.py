"""City-scale random networks and drawn streams (#49): 8-20 corridors with merges, splits and rejoins, 1-4 inflows
and 1-3 goals, holding 40 aircraft; streams at rates near the network's capacity; and the small draws unchanged."""

import hashlib
import math
from pathlib import Path

import numpy as np
import pytest

from corridorsb3.envs.env import make_env, resolve
from corridorsb3.sim.city_generator import capacity_per_h, inflow_routes, network_load
from corridorsb3.sim.config import EnvConfig, merge_config
from corridorsb3.sim.engine import Fleet
from corridorsb3.sim.generator import CITY_EPISODE_S, EPISODE_S, RandomNetworks, _check_clear, sample_network
from corridorsb3.sim.network import load_network, parse_network
from corridorsb3.sim.network_lints import plausibility_warnings
from corridorsb3.sim.network_scenario import network_scenario_class
from conftest import route_joints

ROOT = Path(__file__).resolve().parents[2]
CITY_SEEDS = range(30)
TIGHTEST_M = EnvConfig().aircraft.v_min_mps / EnvConfig().aircraft.omega_max_radps   # 411 m


def _space(**params) -> RandomNetworks:
    space = RandomNetworks(**params)
    space.validate()
    return space


def _city(seed: int, **params):
    return sample_network(_space(**{"city": 1.0, "aircraft": 40, **params}), seed, city=True, with_text=True)


def _sha(text: str) -> str:
    return hashlib.sha256(text.encode()).hexdigest()


# --- the small draws, as before --------------------------------------------------------------------------------
# File texts of the generator before the city draws existed (GENERATOR_VERSION 1), hashed: with the new parameters
# at their defaults every seed must still draw these, or models trained on them fly other networks.
BEFORE = {
    "default": {0: "fa89510d6084f5bcdde7df8d426c96d23cad44b568832d0cbe23d6767c687b6b",
                1: "258486bd5a56097260376e6915f49cb190fafcb77fa50e4e11a89381fae43317",
                7: "3d7537cc6cab3b538bbaad38231631e7ede0fa01efad6b4bdea0215c1221dbe3",
                123: "f6ded78da8d99ec0f673d0a60c77cfcfffba3f0b715d93c48e05aac84afb51b0",
                99999: "0edef9e60841c8b5ece1fbff5d555b50ed11f5eb69a92037f7d0402dbd15e19a"},
    "metered": {0: "f489ae3d953ec00ecbc00692d40b43dd8aadd055c9b5f7ca18cb6b36c9ae58a0",
                1: "f57f0c54b0e43f04f55c79d909e58c8084c021a439c4ae43e8ddd3004cd28baf",
                7: "07ae3255e70b9ef31acd4ad694bc5c5fc13489684b729db3fb90980bbc331e2c",
                123: "8f06ef764ceba2e926775585fed377010141439a99aa44f19a09a5c4c6e5c55d",
                99999: "d7ba49f0283d82a72285a09fefabfc96bc35919e5aca51429af59ac265f9d828"},
    "authors": {0: "d84311a2864a4c622f938a399dcf9a9320ff451e8299b05a53bc3498e9027783",
                1: "4252e85b83394afda53875c4f41fa67775c40e6a86bdd425330c49924f29e1b2",
                7: "0838f13fc838b18bdfc99fb42bcf836cc2cead001c4034aa2517af958040a589",
                123: "d733d5ead00a3f18aac2f697ec205f71c7845840adc5784d155917c387969372",
                99999: "bf9f39735576debc26afe7dd3b798247262591013912ae5d028a09c9c90fb42c"},
}
BEFORE_EPISODES = ["random-1097657231", "random-1621709874", "split", "single", "random-1892783321",
                   "random-48647418", "random-1111885934", "random-1469265225", "split", "random-2063827471",
                   "random-566977183", "single"]


@pytest.mark.parametrize("case", sorted(BEFORE))
def test_the_defaults_draw_the_same_files_as_before_the_city_draws(case):
    params = {"metering_interval_s": [4, 8], "aircraft": 20, "chain": [2, 3]} if case == "metered" else {}
    config = merge_config(EnvConfig(), {"setting": "authors-code"}) if case == "authors" else None
    for explicit in ({}, {"city": 0.0, "stream_load": None}):
        space = _space(**params, **explicit)
        got = {seed: _sha(sample_network(space, seed, config, with_text=True).text) for seed in BEFORE[case]}
        assert got == BEFORE[case]


def test_mixed_layouts_draw_the_same_episodes_as_before():
    space = _space(layouts={"split": 0.3, "single": 0.2})
    config = EnvConfig()
    names = [space.draw_episode(np.random.default_rng(k), None, True, config).scenario.name for k in range(12)]
    assert names == BEFORE_EPISODES


# --- city draws --------------------------------------------------------------------------------------------------
def _rejoins(net) -> list[str]:
    """Split corridors two of whose successors lead, by different ways, into one corridor again."""
    def reach(c: int) -> set[int]:
        out, stack = set(), [c]
        while stack:
            k = stack.pop()
            if k not in out:
                out.add(k)
                stack += list(net.successors[k].corridors)
        return out

    out = []
    for a, s in enumerate(net.successors):
        kids = [reach(k) for k in s.corridors]
        if any(kids[i] & kids[j] for i in range(len(kids)) for j in range(i + 1, len(kids))):
            out.append(net.corridor_ids[a])
    return out


def test_city_draws_have_their_counts_merges_splits_and_rejoins():
    seen_inflows, seen_goals, seen_rejoins = set(), set(), set()
    for seed in CITY_SEEDS:
        net = _city(seed)
        assert net.name == f"random-city-{seed}"
        assert 8 <= len(net.corridors) <= 20 and 1 <= len(net.inflows) <= 4 and 1 <= len(net.goals) <= 3
        assert net.merges() and net.splits(), net.name
        rejoins = _rejoins(net)
        assert 1 <= len(rejoins) <= 2, (net.name, rejoins)
        assert all(1000.0 - 0.1 <= c.length_m <= 1600.0 + 0.1 and c.width_m == 600.0 for c in net.corridors)
        assert abs(sum(f.share for f in net.inflows) - 1.0) < 1e-6
        for s in net.successors:
            assert not s.corridors or abs(sum(s.probabilities) - 1.0) < 1e-6
        seen_inflows.add(len(net.inflows))
        seen_goals.add(len(net.goals))
        seen_rejoins.add(len(rejoins))
    assert seen_inflows == {1, 2, 3, 4} and seen_goals == {1, 2, 3} and seen_rejoins == {1, 2}


def test_city_joints_are_arcs_the_aircraft_fly_or_straight_gaps():
    # A rejoin's sides are solved to close: if they did not, the joint into the merge corridor would not be an arc
    # of a drawn radius ending at its entrance.
    for seed in range(12):
        for turn, chord, straight in route_joints(_city(seed)):
            if straight:
                assert 300.0 - 0.3 <= chord <= 600.0 + 0.3
                continue
            assert math.radians(20.0) - 1e-3 <= abs(turn) <= math.radians(90.0) + 1e-3
            radius = chord / (2.0 * math.sin(abs(turn) / 2.0))
            assert 1.5 * TIGHTEST_M - 1.0 <= radius <= 2.5 * TIGHTEST_M + 1.0, (seed, radius)


def test_without_rejoins_a_city_has_none():
    for seed in range(5):
        assert not _rejoins(_city(seed, city_rejoins=[0, 0]))


def test_city_draws_pass_a_files_checks_and_hold_40_aircraft():
    for seed in range(8):
        net = _city(seed)
        again = parse_network(net.text, "again.yaml")
        scn, cfg = resolve(network_scenario_class(again, "again.yaml")())
        scn.check_fleet(40, cfg)      # 40 fit the spawn areas at separation, and nothing the observation clips
        _check_clear(again)
        assert again.aircraft == 40 and again.episode_s == CITY_EPISODE_S and again.sha256 == net.sha256
        assert not plausibility_warnings(again, cfg)


def test_the_same_seed_draws_the_same_city_and_another_seed_another():
    assert _city(4).text == _city(4).text
    assert len({_city(s).text for s in range(6)}) == 6
    # A city draw of a seed is not the small draw of that seed.
    assert sample_network(_space(), 4).corridors != _city(4).corridors


def test_no_city_draw_is_a_held_out_city_file():
    held = [load_network(p) for p in sorted((ROOT / "scenarios/networks/held-out/city").glob("*.yaml"))]
    assert len(held) == 4
    rows = {tuple(np.round(c.as_array(), 1)) for net in held for c in net.corridors}
    for seed in CITY_SEEDS:
        net = _city(seed)
        assert not net.name.startswith("city-")
        assert not rows & {tuple(np.round(c.as_array(), 1)) for c in net.corridors}


def test_a_sample_without_a_kind_draws_by_the_city_share(tmp_path):
    from corridorsb3.analysis.network_sample import write_sampled_network

    names = [sample_network(_space(city=0.5), seed).name for seed in range(20)]
    assert 4 <= sum(n.startswith("random-city-") for n in names) <= 16
    # Whichever way the kind is decided, a seed's city is the one network named for it.
    cities = _space(city=1.0)
    for seed in range(3):
        assert sample_network(cities, seed).corridors == sample_network(cities, seed, city=True).corridors
    # corridorsb3 networks sample --param city=1 --param stream_load=[0.8,0.9]: a city under a stream, as a file.
    out = tmp_path / "c.yaml"
    write_sampled_network(out, 5, ["city=1", "aircraft=30", "stream_load=[0.8,0.9]"], {}, "paper", report=lambda m: None)
    net = load_network(out)
    assert len(net.corridors) >= 8 and net.is_stream and net.aircraft == 30
    assert 0.8 - 1e-3 <= network_load(net, EnvConfig()) <= 0.9 + 1e-3


def test_a_city_share_mixes_city_episodes_of_their_own_length():
    space = _space(city=0.3, aircraft=40, layouts={"split": 0.2})
    config = resolve(space)[1]
    assert config.episode_s == EPISODE_S
    assert space.layout_capacity() == (20, 3)
    assert space.longest_episode_steps(config) == round(CITY_EPISODE_S / config.dt_s)
    kinds = {"city": 0, "split": 0, "small": 0}
    for k in range(60):
        ep = space.draw_episode(np.random.default_rng(k), None, True, config)
        name = ep.scenario.name
        kind = "city" if name.startswith("random-city-") else "split" if name == "split" else "small"
        kinds[kind] += 1
        assert ep.steps == {"city": round(CITY_EPISODE_S / config.dt_s), "split": 150, "small": 400}[kind]
    assert 8 <= kinds["city"] <= 30 and 4 <= kinds["split"] <= 22 and kinds["small"] >= 15, kinds


def test_a_drawn_city_flies_40_aircraft_in_the_env_and_the_engine():
    params = {"city": 1.0, "aircraft": 40}
    env = make_env("random", n_agents=40, scenario_params=params)
    obs, _ = env.reset(seed=3)
    assert len(obs) == 40 and env.fleet.episode_scenarios[0].name.startswith("random-city-")
    for _ in range(5):
        obs, *_ = env.step({a: np.zeros(2, dtype=np.float32) for a in env.agents})
    assert len(obs) == 40
    space = _space(**params)
    fleet = Fleet(space, 40, resolve(space)[1], n_envs=2)
    fleet.reset([0, 1], [5, 6])
    assert all(len(s.layout().corridors) >= 8 for s in fleet.episode_scenarios)
    for _ in range(5):
        fleet.step(np.zeros((80, 2)))
    assert fleet.active.all() and (fleet.step_count == 5).all()


# --- streams -----------------------------------------------------------------------------------------------------
def test_stream_draws_load_the_network_within_the_range():
    config = EnvConfig()
    for seed in range(10):
        for city in (True, False):
            space = _space(city=1.0 if city else 0.0, aircraft=40 if city else 10, stream_load=[0.7, 1.0])
            net = sample_network(space, seed, city=city, with_text=True)
            again = parse_network(net.text, "again.yaml")
            assert again.is_stream and again.aircraft == space.aircraft and again.episode_s == 1800.0
            assert len({f.rate_per_hour for f in again.inflows}) == 1
            assert 0.7 - 1e-3 <= network_load(again, config) <= 1.0 + 1e-3
            assert again.max_flight_s > max(inflow_routes(again)[1]) / 90.0
            assert not plausibility_warnings(again, config)     # neither the metering nor the slots overrun


def test_the_capacity_is_the_busiest_goal_or_the_slots():
    net = _city(2)
    config = EnvConfig()
    p, length = inflow_routes(net)
    assert np.allclose(p.sum(axis=1), 1.0) and (length > 0).all()
    by_slots = 40 * 3600.0 / float(np.sum(length / 50.0))
    by_goal = float(np.min(600.0 / p.sum(axis=0)))       # 6 s metering: 600 an hour per goal
    assert capacity_per_h(net, config, 40) == pytest.approx(min(by_slots, by_goal))
    assert capacity_per_h(net, config, 4000) == pytest.approx(by_goal)   # slots to spare: the metering binds
    unmetered = merge_config(config, {"metering_per_min": 0.0})
    assert capacity_per_h(net, unmetered, 40) == pytest.approx(by_slots)


def test_a_drawn_stream_flies_as_a_network_file(tmp_path):
    net = sample_network(_space(city=1.0, aircraft=20, stream_load=[0.9, 0.9]), 1, city=True, with_text=True)
    path = tmp_path / "s.yaml"
    path.write_text(net.text)
    scn, cfg = resolve(str(path))
    fleet = Fleet(scn, 20, cfg, n_envs=1)
    fleet.reset([0], [0])
    for _ in range(120):
        fleet.step(np.zeros((20, 2)))
    assert fleet.stream is not None and fleet.spawned[0] > 0


def test_one_engine_flies_a_drawn_stream_per_episode():
    """Each episode slot flies its own drawn network under its own stream: its rates and its removal limit."""
    space = _space(stream_load=[0.7, 1.0])
    assert space.stream() is not None
    scn, cfg = resolve(space)
    fleet = Fleet(scn, 5, cfg, n_envs=2)
    fleet.reset([0, 1], [3, 4])
    rates = [tuple(e.scenario.stream().rates_per_h) for e in fleet.episodes]
    assert rates[0] != rates[1]
    assert [fleet.queues._rates[b] for b in range(2)] == rates
    for _ in range(200):
        fleet.step(np.zeros((10, 2)))
    assert (fleet.spawned > 0).all() and fleet.stream is not None


# --- parameters --------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("params, words", [
    ({"city": 1.5}, "city must be a share"),
    ({"city": True}, "city must be a share"),
    ({"city": 0.6, "layouts": {"split": 0.5}}, "city and the shares of layouts sum to 1.1"),
    ({"city_corridors": [4, 6], "city_rejoins": [2, 2]}, "city_corridors .* cannot hold"),
    ({"city_corridors": [8, 50]}, "city_corridors must lie within"),
    ({"city_inflows": [0, 2]}, "city_inflows must lie within"),
    ({"city_goals": [1, 5]}, "city_goals must lie within"),
    ({"city_rejoins": [0, 4]}, "city_rejoins must lie within"),
    ({"city_rejoins": [1.5, 2]}, "city_rejoins counts whole"),
    ({"city_length_m": [0, 1000]}, "city_length_m must be positive"),
    ({"city_length_m": "short"}, "city_length_m must be"),
    ({"city_episode_s": 0.0}, "city_episode_s must be in"),
    ({"city_episode_s": 4000.0}, "city_episode_s must be in"),
    ({"stream_load": [0.0, 1.0]}, "stream_load must lie within"),
    ({"stream_load": [0.5, 3.0]}, "stream_load must lie within"),
    ({"stream_load": [1.0, 0.5]}, "stream_load must have 0 <= low <= high"),
    ({"stream_load": [0.7, 1.0], "layouts": {"split": 0.2}}, "layouts fly fixed fleets"),
    ({"stream_episode_s": -1.0}, "stream_episode_s must be in"),
])
def test_bad_city_and_stream_parameters_are_one_line_errors(params, words):
    with pytest.raises(ValueError, match=words) as info:
        _space(**params)
    assert "\n" not in str(info.value)


def test_city_draws_fly_the_authors_setting_too():
    config = merge_config(EnvConfig(), {"setting": "authors-code"})
    space = _space(city=1.0, aircraft=20)
    for seed in range(3):
        net = sample_network(space, seed, config, city=True)
        network_scenario_class(net, net.name)().check_fleet(20, config)   # their spawn, far upstream, unclipped


def test_a_model_records_the_new_parameters():
    params = _space(city=0.3, stream_load=[0.7, 1.0]).params()
    assert params["city"] == 0.3 and params["stream_load"] == [0.7, 1.0] and params["city_corridors"] == [8, 20]
    # A model recorded before they existed loads their defaults, which draw what it drew.
    old = {k: v for k, v in _space().params().items() if not k.startswith(("city", "stream"))}
    assert sample_network(_space(**old), 3).corridors == sample_network(_space(), 3).corridors
