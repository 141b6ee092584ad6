import copy
from pathlib import Path

import numpy as np
import pytest
import yaml

from conftest import one_line_exit_2, run_cli_here
from corridorsb3 import make_env
from corridorsb3.analysis.evaluation import run_episodes
from corridorsb3.analysis.metrics import compute_metrics
from corridorsb3.control import make_controller
from corridorsb3.envs.env import make_fleet
from corridorsb3.sim.config import EnvConfig
from corridorsb3.sim.network import MAX_CORRIDORS, NetworkError, load_network, parse_network
from corridorsb3.sim.registry import make_scenario

NETWORKS = Path(__file__).resolve().parents[2] / "scenarios" / "networks"
EXAMPLE = str(NETWORKS / "two-inflows.yaml")


@pytest.mark.parametrize("name", ["single", "consecutive", "split"])
def test_each_builtin_as_a_file_flies_like_its_plugin(name):
    """Same seeds and actions: identical positions, rewards, observations and routes, step by step."""
    for n in (3, 10):
        plugin = make_fleet(name, n_agents=n, n_envs=3)
        file = make_fleet(str(NETWORKS / f"{name}.yaml"), n_agents=n, n_envs=3)
        plugin.reset([0, 1, 2], [7, 8, 9])
        file.reset([0, 1, 2], [7, 8, 9])
        rng = np.random.default_rng(n)
        for _ in range(150):
            u = rng.uniform(-1, 1, (3 * n, 2))
            ra, rb = plugin.step(u).reward, file.step(u).reward
            assert np.array_equal(plugin.pos, file.pos) and np.array_equal(ra, rb)
            assert np.array_equal(plugin.observations(), file.observations())
            assert plugin.routes == file.routes and np.array_equal(plugin.phase, file.phase)


def test_example_network_has_what_the_format_promises():
    net = load_network(EXAMPLE)
    assert len(net.corridors) >= 6 and len(net.inflows) == 2 and len(net.goals) == 2
    assert len(net.merges()) >= 2 and net.splits()
    assert net.aircraft == 20 and net.episode_s == 300.0
    env = make_env(EXAMPLE, n_agents=20)
    assert env.config.episode_s == 300.0   # the file's episode setting
    # Observation size does not depend on the fleet size.
    assert make_env(EXAMPLE, n_agents=40).observation_space("aircraft_0").shape == \
        make_env(EXAMPLE, n_agents=3).observation_space("aircraft_0").shape


def test_inflows_spawn_upstream_of_their_own_corridors_at_separation():
    sc = make_scenario(EXAMPLE)
    fleet = make_fleet(EXAMPLE, n_agents=40)
    fleet.reset([0], [3])
    inflow = sc.inflow_of(40)
    assert np.bincount(inflow).tolist() == [20, 20]
    firsts = [r.corridors[0] for r in fleet.routes]
    ids = sc.network.corridor_ids
    assert {ids[c] for c, k in zip(firsts, inflow) if k == 0} == {"W1"}
    assert {ids[c] for c, k in zip(firsts, inflow) if k == 1} == {"S1"}
    d = np.hypot(*(fleet.pos[:, None] - fleet.pos[None]).transpose(2, 0, 1)) + np.eye(40) * 1e9
    assert d.min() >= fleet.config.separation_m
    assert (fleet.snapshot.s < 0).all()     # everyone before its first entrance


def test_merges_splits_and_per_goal_metering_on_the_example():
    """The sequencer flies the example: both goals get traffic, both branches of each split are taken, and the
    arrivals at each goal are spaced by that goal's own interval (4 s north, 6 s east), which the metric reads."""
    probe = make_env(EXAMPLE)
    tr = run_episodes(make_controller("sequencer", probe.config, probe.obs_layout), EXAMPLE, 20, 4, seed=1)
    net = load_network(EXAMPLE)
    ids = net.corridor_ids
    routes = {tuple(ids[c] for c in r if c >= 0) for r in tr.route.reshape(-1, tr.route.shape[-1])}
    assert any("A" in r for r in routes) and any("B" in r for r in routes)      # M1's split
    assert any("C" in r for r in routes) and any("M1" in r and "S1" in r for r in routes)  # S1's split
    for e in range(tr.n_episodes):
        for g, interval in ((net.goals[0], 6.0), (net.goals[1], 4.0)):
            at = (np.abs(tr.goal[e] - [g.x_m, g.y_m]).sum(axis=1) < 1e-6) & (tr.arrival_step[e] >= 0)
            assert at.any() and np.all(tr.goal_interval_s[e][at] == interval)
            assert np.diff(np.sort(tr.arrival_step[e][at]) * tr.dt).min() >= interval
    assert compute_metrics(tr).metering_pct == 100.0


def test_each_goal_meters_at_its_own_interval():
    """Four aircraft held at the goals in phase 3: the north goal accepts one per 4 s, the east one per 6 s."""
    from corridorsb3.sim.scenario import Route

    fleet = make_fleet(EXAMPLE, n_agents=4)
    fleet.reset([0], [0])
    fleet.assign_routes(range(4), [Route((3,), 1), Route((3,), 1), Route((6,), 0), Route((6,), 0)], [1] * 4)
    at = fleet.goals[[1, 1, 0, 0]]
    for _ in range(20):   # kept on the goal, past the last exit, until accepted
        fleet.place(range(4), at, fleet.heading.copy(), fleet.speed.copy(), phase=[3] * 4)
        fleet.step(np.zeros((4, 2)))
    north, east = np.sort(fleet.arrival_step[:2]), np.sort(fleet.arrival_step[2:])
    assert np.diff(north)[0] == 4 and np.diff(east)[0] == 6


def test_the_documented_example_is_the_shipped_file():
    import re

    doc = (NETWORKS.parents[1] / "docs" / "networks.md").read_text()
    block = re.findall(r"```yaml\n(.*?)```", doc, re.S)[0]
    a, b = parse_network(block, "docs"), load_network(EXAMPLE)
    assert (a.corridors, a.successors, a.goals, a.inflows, a.aircraft, a.episode_s) == \
        (b.corridors, b.successors, b.goals, b.inflows, b.aircraft, b.episode_s)


def _base() -> dict:
    return yaml.safe_load((NETWORKS / "two-inflows.yaml").read_text())


def _mutated(change) -> str:
    doc = copy.deepcopy(_base())
    change(doc)
    return yaml.safe_dump(doc)


def _set(path, value):
    def change(doc):
        node = doc
        for key in path[:-1]:
            node = node[key]
        node[path[-1]] = value
    return change


BAD = {
    "unknown corridor id": (_set(["corridors", 0, "next"], "M9"), "corridors[0].next", "M9"),
    "unknown goal id": (_set(["corridors", 3, "goal"], "G_west"), "corridors[3].goal", "G_west"),
    "unknown inflow corridor": (_set(["inflows", 1, "corridor"], "Z"), "inflows[1].corridor", "Z"),
    "cycle with no way out": (lambda d: (d["corridors"][3].pop("goal"), d["corridors"][3].update(next="A"),
                                         d["corridors"][4].update(next="B")),
                              "corridors[4].next", "a route cycle with no way out: A -> B -> A"),
    "unreachable goal": (_set(["corridors", 3, "goal"], "G_east"), "goals[1]", "unreachable"),
    "probabilities": (_set(["corridors", 2, "next"], {"A": 0.5, "B": 0.4}), "corridors[2].next", "sum to 0.9"),
    "shares": (_set(["inflows", 0, "share"], 0.4), "inflows", "shares sum to 0.9"),
    "non-finite length": (_set(["corridors", 1, "length_m"], float("nan")), "corridors[1].length_m", "finite"),
    "negative width": (_set(["corridors", 1, "width_m"], -600), "corridors[1].width_m", "positive"),
    "negative spawn depth": (_set(["inflows", 0, "spawn", "depth_m"], -5), "inflows[0].spawn.depth_m", ">= 0"),
    "unknown key": (_set(["corridors", 0, "lenght_m"], 5), "corridors[0]", "lenght_m"),
    "unknown top key": (_set(["aircraft"], 5), "network", "'aircraft'"),
    "both next and goal": (_set(["corridors", 0, "goal"], "G_east"), "corridors[0]", "exactly one"),
    "duplicate id": (_set(["corridors", 1, "id"], "W1"), "corridors[1].id", "duplicate"),
    "self-loop": (_set(["corridors", 0, "next"], "W1"), "corridors[0].next", "leads into itself"),
    "self-loop in a split": (_set(["corridors", 2, "next"], {"M1": 0.5, "B": 0.5}), "corridors[2].next",
                             "leads into itself"),
    "zero-probability branch": (_set(["corridors", 2, "next"], {"A": 1.0, "B": 0.0}), "corridors[2].next.B",
                                "probability 0"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_files_are_one_line_errors_naming_the_key(case):
    change, where, what = BAD[case]
    with pytest.raises(NetworkError) as err:
        parse_network(_mutated(change), "bad.yaml")
    msg = str(err.value)
    assert "\n" not in msg and msg.startswith("network bad.yaml") and where in msg and what in msg, msg


def _overlapping() -> str:
    """Both inflows spawn into the same small area, too small for 20 aircraft 300 m apart."""
    def change(doc):
        doc["corridors"][1].update(entrance_m=[-3000, 0], heading_deg=0)
        for f in doc["inflows"]:
            f["spawn"] = {"gap_m": 400, "depth_m": 600, "width_m": 900}
    return _mutated(change)


def test_overlapping_spawn_areas_that_cannot_hold_the_aircraft():
    from corridorsb3.sim.network_scenario import network_scenario_class

    net = parse_network(_overlapping(), "overlap.yaml")   # well formed, but crowded
    scenario = network_scenario_class(net, "overlap.yaml")()
    scenario.validate()     # the file itself is fine: its fleet is checked when an env of some size is built
    with pytest.raises(NetworkError, match=r"the spawn area of inflow 'south' holds at most 5 aircraft 300 m apart "
                                           r"\(fewer where it overlaps another's\), and 20 aircraft "
                                           r"\(episode.aircraft\) put 10 there"):
        scenario.check_fleet(20, EnvConfig())
    scenario.check_fleet(4, EnvConfig())   # fewer fit
    with pytest.raises(ValueError, match="holds at most"):
        make_env(scenario, n_agents=20)


def test_size_bounds():
    doc = _base()
    doc["corridors"] = [dict(doc["corridors"][0], id=f"X{k}") for k in range(MAX_CORRIDORS + 1)]
    with pytest.raises(NetworkError, match=f"at most {MAX_CORRIDORS}"):
        parse_network(yaml.safe_dump(doc), "big.yaml")
    with pytest.raises(NetworkError, match="larger than"):
        parse_network("#" * (300 * 1024), "huge.yaml")
    with pytest.raises(NetworkError, match="not valid YAML"):
        parse_network("corridors: [", "broken.yaml")


def test_cli_check_and_refusals(tmp_path):
    ok = run_cli_here("scenarios", "--check", EXAMPLE, cwd=tmp_path)
    assert ok.returncode == 0 and "7 corridors" in ok.stdout and "merges M1, M2" in ok.stdout
    bad = tmp_path / "bad.yaml"
    bad.write_text(_mutated(BAD["unknown corridor id"][0]))
    one_line_exit_2(run_cli_here("scenarios", "--check", str(bad), cwd=tmp_path), "corridors[0].next", "M9")
    for args in (("eval", "--policy", "scripted", "--scenario", str(bad), "--json", "out.json"),
                 ("train", "--scenario", str(bad), "--out", "m.zip"),
                 ("plot", "--policy", "scripted", "--scenario", str(bad), "--out", "p.png")):
        one_line_exit_2(run_cli_here(*args, cwd=tmp_path), "corridors[0].next")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.yaml"]   # nothing written
    one_line_exit_2(run_cli_here("scenarios", "--check", str(tmp_path / "none.yaml"), cwd=tmp_path),
                    "cannot read")
    crowded = tmp_path / "crowded.yaml"
    crowded.write_text(_overlapping())
    # Its own 20 aircraft do not fit: --check and a run at that size say so; 3 aircraft fly.
    one_line_exit_2(run_cli_here("scenarios", "--check", str(crowded), cwd=tmp_path), "holds at most",
                    "episode.aircraft")
    one_line_exit_2(run_cli_here("eval", "--policy", "scripted", "--scenario", str(crowded), "--agents", "20",
                                 "--episodes", "1", cwd=tmp_path), "holds at most")
    r = run_cli_here("eval", "--policy", "scripted", "--scenario", str(crowded), "--agents", "3", "--episodes", "1",
                     "--no-progress", cwd=tmp_path)
    assert r.returncode == 0, r.stderr


@pytest.mark.parametrize("name", ["dogleg", "long-single"])
def test_the_held_out_layouts_are_flyable_and_no_shipped_model_trained_on_them(name):
    # benchmarks/specs/transfer.yaml measures transfer on them: a layout the sequencer cannot fly would measure
    # the file, not the models.
    import json

    path = str(NETWORKS / "held-out" / f"{name}.yaml")
    probe = make_env(path, n_agents=3)
    tr = run_episodes(make_controller("sequencer", probe.config, probe.obs_layout), path, 3, 10, seed=0)
    assert compute_metrics(tr).success_pct >= 90.0
    manifest = json.loads((NETWORKS.parents[1] / "models" / "MANIFEST.json").read_text())
    assert all(Path(e["scenario"]).stem != name for e in manifest.values())


def test_merges_are_corridors_that_several_corridors_lead_into():
    assert load_network(EXAMPLE).merges() == ["M1", "M2"]
    # An inflow is not a corridor: M1 fed by the inflow and by S1 alone is no merge.
    doc = _base()
    doc["corridors"] = [c for c in doc["corridors"] if c["id"] != "W1"]
    doc["inflows"][0]["corridor"] = "M1"
    assert parse_network(yaml.safe_dump(doc), "feeder.yaml").merges() == ["M2"]


def _every_shipped_file():
    return sorted(str(p) for p in NETWORKS.rglob("*.yaml"))


def _fixed_fleet_files():
    """The shipped files of fixed fleets (a stream spawns its aircraft one at a time: tests/sim/test_streams.py)."""
    return [p for p in _every_shipped_file() if "rate_per_hour" not in Path(p).read_text()]


@pytest.mark.slow
@pytest.mark.parametrize("path", _fixed_fleet_files(), ids=lambda p: Path(p).stem)
def test_the_largest_accepted_fleet_spawns_on_every_seed(path):
    """make_env accepts a size only if every reset can place it: 300 seeds at the largest accepted size place
    every aircraft at separation, and one more aircraft is refused by name."""
    from corridorsb3.envs.env import MAX_AGENTS

    probe = make_env(path)
    scenario, config = probe.scenario, probe.config

    def fits(n):
        try:
            scenario.check_fleet(n, config)
            return True
        except ValueError:
            return False

    largest = 1
    while largest < MAX_AGENTS and fits(largest + 1):   # what fits is every size up to the spawn areas' hold
        largest += 1
    make_env(path, n_agents=largest)
    if largest < MAX_AGENTS:
        with pytest.raises(ValueError, match="holds at most"):
            make_env(path, n_agents=largest + 1)
    for seed in range(300):
        pos = scenario.spawn(np.random.default_rng(seed), largest, config).pos
        d = np.hypot(*(pos[:, None] - pos[None]).transpose(2, 0, 1)) + np.eye(largest) * 1e9
        assert d.min() >= config.separation_m, seed


def _tiny_corridor() -> str:
    """The first corridor is 150 m x 100 m, with the default spawn area upstream: states the clip cannot hold."""
    doc = {"corridors": [{"id": "T", "entrance_m": [0, 0], "heading_deg": 0, "length_m": 150, "width_m": 100,
                          "goal": "G"}],
           "goals": [{"id": "G", "position_m": [1150, 0]}],
           "inflows": [{"id": "in", "corridor": "T", "share": 1.0,
                        "spawn": {"gap_m": 400, "depth_m": 1800, "width_m": 3000}}]}
    return yaml.safe_dump(doc)


def test_geometry_the_observation_cannot_carry_is_refused_with_the_limit(tmp_path):
    path = tmp_path / "tiny.yaml"
    path.write_text(_tiny_corridor())
    with pytest.raises(ValueError, match=r"2200 m upstream of corridor 'T' \(length 150 m\).* encoded as 15.7, beyond "
                                         r"the observation's clip of \+-10 .*at least 245 m long"):
        make_env(str(path), n_agents=3)
    one_line_exit_2(run_cli_here("scenarios", "--check", str(path), cwd=tmp_path), "beyond the observation's clip")
    # Long enough, but too narrow for the spawn area's 1500 m half-width.
    path.write_text(_tiny_corridor().replace("length_m: 150", "length_m: 1500"))
    with pytest.raises(ValueError, match=r"1500 m across corridor 'T' \(width 100 m\).*at least 150 m wide"):
        make_env(str(path), n_agents=3)
    # A wider clip carries it.
    make_env(str(path), n_agents=3, observation={"clip": 20.0})
    # A clip that cannot carry any corridor: one line, not a traceback.
    with pytest.raises(ValueError, match="observation.clip 1 cannot encode"):
        make_env(str(NETWORKS / "single.yaml"), observation={"clip": 1.0})
    # Goals are checked from where aircraft bound for them fly: two chains 30 km apart are fine.
    two = {"corridors": [{"id": "A", "entrance_m": [0, 0], "heading_deg": 0, "length_m": 1600, "width_m": 600,
                          "goal": "GA"},
                         {"id": "B", "entrance_m": [30000, 0], "heading_deg": 0, "length_m": 1600, "width_m": 600,
                          "goal": "GB"}],
           "goals": [{"id": "GA", "position_m": [2600, 0]}, {"id": "GB", "position_m": [32600, 0]}],
           "inflows": [{"id": "a", "corridor": "A", "share": 0.5}, {"id": "b", "corridor": "B", "share": 0.5}]}
    (tmp_path / "two.yaml").write_text(yaml.safe_dump(two))
    make_env(str(tmp_path / "two.yaml"), n_agents=4)
    # A goal far past a short last corridor: s / L, not (L - s) / L, and the size that would pass.
    far = dict(two, corridors=[dict(two["corridors"][0], length_m=200)], goals=[two["goals"][0]],
               inflows=[{"id": "a", "corridor": "A", "share": 1.0,
                         "spawn": {"gap_m": 400, "depth_m": 1000, "width_m": 1000}}])
    (tmp_path / "far.yaml").write_text(yaml.safe_dump(far))
    with pytest.raises(ValueError, match=r"goal 'GA', 2600 m past the entrance of corridor 'A' .* s / L would be "
                                         r"encoded as 13,.*at least 260 m long"):
        make_env(str(tmp_path / "far.yaml"), n_agents=3)


@pytest.mark.parametrize("case", ["example", "dogleg", "borderline"])
def test_the_controllers_decode_the_state_the_engine_has(case, tmp_path):
    """Encode, then decode through CorridorView: each aircraft's corridor frame coordinates, heading error, speed
    and corridor size, as the engine has them, from the spawn through the flight. ``borderline``: a corridor
    just long and wide enough for its spawn area (what the geometry check accepts is what decodes)."""
    from corridorsb3.control.ego import CorridorView

    path = {"example": EXAMPLE, "dogleg": str(NETWORKS / "held-out" / "dogleg.yaml")}.get(case)
    if path is None:
        path = str(tmp_path / "borderline.yaml")
        Path(path).write_text(_tiny_corridor().replace("length_m: 150", "length_m: 245").replace("width_m: 100",
                                                                                              "width_m: 150"))
    env = make_env(path, n_agents=12, seed=3)
    obs, _ = env.reset(seed=3)
    seq = make_controller("sequencer", env.config, env.obs_layout)
    fleet = env.fleet
    # The borderline layout is checked at the spawn, the state its check is about: later, an aircraft that misses
    # the 150 m gate or overshoots its goal flies beyond what any layout check bounds (its s / L then clips).
    for t in range(1 if case == "borderline" else 80):
        # Up to the last exit: after it an aircraft steers by its goal features.
        rows = np.flatnonzero(fleet.active & (fleet.phase < 3))
        o = fleet.observations()[rows]
        view = CorridorView.of(o, env.config, env.obs_layout)
        cor = fleet.corridors[fleet.corridor[rows]]
        rel = fleet.pos[rows] - cor[:, :2]
        ax = np.stack([np.cos(cor[:, 2]), np.sin(cor[:, 2])], axis=1)
        s_ax = (rel * ax).sum(axis=1)
        lat = rel[:, 1] * ax[:, 0] - rel[:, 0] * ax[:, 1]
        np.testing.assert_allclose(view.s, s_ax, atol=0.05, rtol=1e-5)       # float32 features
        np.testing.assert_allclose(view.lat, lat, atol=0.05, rtol=1e-5)
        np.testing.assert_allclose(view.length, cor[:, 3], rtol=1e-6)
        np.testing.assert_allclose(view.width, cor[:, 4], rtol=1e-6)
        np.testing.assert_allclose(view.v, fleet.speed[rows], atol=1e-4)
        err = np.angle(np.exp(1j * (fleet.heading[rows] - cor[:, 2])))
        np.testing.assert_allclose(np.angle(np.exp(1j * (view.psi - err))), 0.0, atol=1e-5)
        actions = seq(np.stack([obs[a] for a in env.agents]))
        obs, *_ = env.step({a: actions[k] for k, a in enumerate(env.agents)})
        if not env.agents:
            break
