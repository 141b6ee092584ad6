"""Observation layout 3 (the route ahead and the aircraft's own limits) and mixed aircraft types (#49)."""

from pathlib import Path

import numpy as np
import pytest

import corridorsb3
from corridorsb3.control import make_controller
from corridorsb3.envs.spec import EnvSpec
from corridorsb3.sim.aircraft_types import AircraftLimits, TypeTable
from corridorsb3.sim.codec import ObservationCodec
from corridorsb3.sim.config import AIRCRAFT_PRESETS, EnvConfig, merge_config
from corridorsb3.sim.network import NetworkError
from corridorsb3.sim.observation import (EGO_FEATURES, LAYOUT_EGO_FEATURES, NODE_FEATURES, ObservationLayout,
                                         feature_slices)

LONG = Path(__file__).parents[1] / "data" / "networks" / "long-straight.yaml"
L3 = {"observation": {"layout": 3}}
MIX = {"aircraft_mix": {"paper": 1.0, "light": 1.0}}


def _fleet(scenario, n, seed=0, **kw):
    env = corridorsb3.make_env(scenario, n_agents=n, **kw)
    env.reset(seed=seed)
    return env, env.fleet


def test_layout_3_replaces_the_goal_by_the_route_ahead_and_adds_the_limits():
    l2, l3 = ObservationLayout(8, 2), ObservationLayout(8, 3)
    names2 = [n for n, _ in EGO_FEATURES]
    names3 = [n for n, _ in LAYOUT_EGO_FEATURES[3]]
    assert "goal" in names2 and "goal" not in names3
    assert set(names3) - set(names2) == {"next_gate", "next_turn", "route_left", "limits"}
    assert l3.ego_dim == l2.ego_dim - 2 + 2 + 2 + 1 + 5
    assert l3.node_dim == l2.node_dim and "rel_gate" in l3.node_slices and "rel_goal" not in l3.node_slices
    assert l3.size == l3.ego_dim + 8 * (l3.node_dim + 1)
    # The sequencing columns lie where layout 2's do (one routine fills both).
    for name in ("route_ahead", "closing_speed", "t_cpa", "d_cpa", "entity_type"):
        assert l3.node_slices[name] == feature_slices(NODE_FEATURES)[name]
    with pytest.raises(ValueError, match="lacks"):
        ObservationLayout(8, 2).columns_in(l3)


def test_the_route_ahead_features_are_the_next_gate_the_turn_and_the_route_left():
    env, fleet = _fleet("consecutive", 3, **L3)
    lay = fleet.obs_layout
    es = lay.ego_slices
    scale = fleet.config.observation.position_scale_m
    obs = fleet.observations()
    gate, turn = fleet.route_ahead()
    for i in range(3):
        route, leg = fleet.routes[i], fleet.leg[i]
        assert leg == 0 and len(route.corridors) >= 2
        nxt = fleet.layout.corridors[route.corridors[1]]
        np.testing.assert_allclose(gate[i], nxt.exit, atol=1e-9)
        cur = fleet.layout.corridors[route.corridors[0]]
        np.testing.assert_allclose(np.cos(turn[i]), np.cos(nxt.heading_rad - cur.heading_rad), atol=1e-12)
        # Body frame: rotate the world offset by minus the heading.
        d = gate[i] - fleet.pos[i]
        c, s = np.cos(fleet.heading[i]), np.sin(fleet.heading[i])
        np.testing.assert_allclose(obs[i, es["next_gate"]], np.array([c * d[0] + s * d[1], c * d[1] - s * d[0]]) / scale,
                                   atol=1e-6)
        np.testing.assert_allclose(obs[i, es["next_turn"]], [np.cos(turn[i]), np.sin(turn[i])], atol=1e-6)
    left = fleet._route_len_m - fleet.snapshot.progress
    np.testing.assert_allclose(obs[:, es["route_left"].start], left / (left + scale), atol=1e-6)
    # Flying on, the route left shrinks, and on the final leg the next gate is the goal.
    seq = make_controller("sequencer", fleet.config, lay)
    before = obs[:, es["route_left"].start].copy()
    finals = []
    for _ in range(400):
        res = fleet.step(seq(fleet.observations()))
        if not fleet.active.any() or fleet.step_count[0] >= fleet.episode_steps[0]:
            break
        ok = fleet.active & fleet._final_leg
        finals.append(bool(ok.any()))
        if ok.any():
            g, _ = fleet.route_ahead()
            goal = fleet.layout.goals[fleet.routes[int(np.flatnonzero(ok)[0])].goal].position
            np.testing.assert_allclose(g[ok][0], goal)
    assert any(finals)
    del res
    assert (before > 0).all()


def test_the_sequencer_and_scripted_fly_layout_3_as_layout_2():
    """Single-type fleets: every feature the controllers read decodes to the same values in both layouts, so the
    trajectories are the same to rounding (layout 3 observes the limits in float32, so the sequencer's own v_min
    differs in the 7th digit, and positions by micrometres)."""
    from corridorsb3.analysis.evaluation import run_episodes

    for scenario in ("consecutive", "split"):
        for name in ("sequencer", "scripted"):
            runs = []
            for layout in (2, 3):
                cfg = merge_config(EnvConfig(), {"observation": {"layout": layout}})
                ctl = make_controller(name, cfg, ObservationLayout.of(cfg))
                runs.append(run_episodes(ctl, scenario, n_agents=5, episodes=3, seed=7,
                                         env=EnvSpec({}, {"observation": {"layout": layout}})))
            a, b = runs
            np.testing.assert_allclose(a.pos, b.pos, atol=1e-2, err_msg=f"{name} on {scenario}")
            assert (a.arrival_step == b.arrival_step).all()


def test_a_goal_beyond_20_km_is_refused_at_layout_2_and_flown_at_layout_3():
    with pytest.raises((ValueError, NetworkError), match="layout 3"):
        corridorsb3.make_env(str(LONG), n_agents=3)
    env, fleet = _fleet(str(LONG), 3, **L3)
    seq = make_controller("sequencer", fleet.config, fleet.obs_layout)
    for _ in range(900):
        fleet.step(seq(fleet.observations()))
        if not fleet.active.any():
            break
    assert (fleet.arrival_step >= 0).all(), "the sequencer flies the 27 km route to its goal at layout 3"
    assert np.abs(fleet.observations()).max() <= fleet.config.observation.clip


def test_mixed_types_draw_per_aircraft_limits_reproducibly():
    env, fleet = _fleet("consecutive", 10, seed=3, **MIX, **L3)
    types = fleet.aircraft_type.copy()
    assert set(types) == {0, 1}     # config.aircraft (paper) first, then light
    assert fleet.aircraft_types == (AIRCRAFT_PRESETS["paper"], AIRCRAFT_PRESETS["light"])
    env2, fleet2 = _fleet("consecutive", 10, seed=3, **MIX, **L3)
    assert (fleet2.aircraft_type == types).all() and np.array_equal(fleet2.speed, fleet.speed)
    lim = fleet.limits
    assert (fleet.speed >= lim.v_min_mps - 1e-9).all() and (fleet.speed <= lim.v_max_mps + 1e-9).all()
    light = types == 1
    np.testing.assert_allclose(lim.v_max_mps[light], AIRCRAFT_PRESETS["light"].v_max_mps)
    # Each flies within its own limits under any action: full throttle and the hardest turn.
    rng = np.random.default_rng(0)
    for _ in range(30):
        h0, v0 = fleet.heading.copy(), fleet.speed.copy()
        act = fleet.active.copy()
        fleet.step(rng.choice([-1.0, 1.0], size=(10, 2)))
        dv = (fleet.speed - v0)[act]
        dh = np.abs(np.angle(np.exp(1j * (fleet.heading - h0))))[act]
        assert (dh <= lim.omega_max_radps[act] * fleet.config.dt_s + 1e-9).all()
        assert (dv <= lim.a_max_mps2[act] + 1e-9).all() and (dv >= lim.a_min_mps2[act] - 1e-9).all()
        assert (fleet.speed <= lim.v_max_mps + 1e-9).all() and (fleet.speed >= lim.v_min_mps - 1e-9).all()
    # An aircraft observes its own limits, and the codec reads them and its speed back.
    obs = fleet.observations()
    d = ObservationCodec(fleet.config, fleet.obs_layout).decode(obs)
    rows = fleet.active
    for name in ("v_min_mps", "v_max_mps", "a_min_mps2", "a_max_mps2", "omega_max_radps"):
        np.testing.assert_allclose(getattr(d.limits, name)[rows], getattr(lim, name)[rows], rtol=1e-6)
    np.testing.assert_allclose(d.speed_mps[rows], fleet.speed[rows], atol=1e-4)


def test_one_type_fleets_draw_what_they_drew_before_types():
    """A mix of one type draws no type, so the episode's generator and every later draw are as without a mix."""
    _, a = _fleet("split", 5, seed=11)
    _, b = _fleet("split", 5, seed=11, aircraft_mix={"paper": 2.0})
    assert np.array_equal(a.pos, b.pos) and np.array_equal(a.speed, b.speed)


def test_aircraft_mix_is_validated():
    for bad, match in (({"glider": 1.0}, "unknown aircraft preset"), ({"paper": -1.0}, "positive weight"),
                       ({"paper": 0.0}, "positive weight")):
        with pytest.raises(ValueError, match=match):
            merge_config(EnvConfig(), {"aircraft_mix": bad}).validate()
    with pytest.raises(ValueError, match="layout"):
        merge_config(EnvConfig(), {"observation": {"layout": 4}}).validate()


def test_limits_of_types_gather_the_presets():
    types = (AIRCRAFT_PRESETS["paper"], AIRCRAFT_PRESETS["light"])
    lim = AircraftLimits.of_types(types, np.array([1, 0, 1]))
    np.testing.assert_allclose(lim.omega_max_radps, [np.radians(3.0), 0.075, np.radians(3.0)])
    assert AIRCRAFT_PRESETS["light"].v_max_mps < AIRCRAFT_PRESETS["paper"].v_max_mps


def _two_inflows(tmp_path, west_mix: str) -> str:
    text = (Path(__file__).parents[2] / "scenarios" / "networks" / "two-inflows.yaml").read_text()
    assert "{id: west, corridor: W1, share: 0.5," in text
    text = text.replace("{id: west, corridor: W1, share: 0.5,", "{id: west, corridor: W1, share: 0.5, " + west_mix + ",")
    path = tmp_path / "mixed.yaml"
    path.write_text(text)
    return str(path)


def test_a_network_inflow_draws_its_own_aircraft_types(tmp_path):
    path = _two_inflows(tmp_path, "aircraft: {light: 1}")
    env, fleet = _fleet(path, 10, seed=1, **L3)
    west = fleet.scenario.fleet_inflows(10) == 0
    assert west.any() and (~west).any()
    assert (fleet.aircraft_type[west] == 1).all() and (fleet.aircraft_type[~west] == 0).all()
    assert fleet.aircraft_types[1] == AIRCRAFT_PRESETS["light"]
    # The other inflow follows the env's mix.
    env, fleet = _fleet(path, 10, seed=1, aircraft_mix={"light": 1.0}, **L3)
    assert (fleet.aircraft_type == 1).all()
    with pytest.raises(NetworkError, match="unknown aircraft preset"):
        corridorsb3.make_env(_two_inflows(tmp_path, "aircraft: {glider: 1}"), n_agents=4)
    with pytest.raises(NetworkError, match="must be positive"):
        corridorsb3.make_env(_two_inflows(tmp_path, "aircraft: {light: 0}"), n_agents=4)


def test_type_draws_follow_the_weights():
    cfg = merge_config(EnvConfig(), {"aircraft_mix": {"paper": 0.7, "light": 0.3}})
    table = TypeTable.of(cfg)
    drawn = table.draw(np.random.default_rng(0), np.full(20000, -1))
    assert abs(np.mean(drawn == 1) - 0.3) < 0.015     # 4.6 standard deviations of a binomial share
    assert TypeTable.of(EnvConfig()).types == (EnvConfig().aircraft,) and TypeTable.of(EnvConfig()).one_type
    assert not TypeTable.of(merge_config(EnvConfig(), {"aircraft_mix": {"light": 1.0}})).one_type


def test_eval_flies_a_mixed_fleet_on_layout_3_from_the_cli(tmp_path):
    import json

    from conftest import run_cli_here

    out = tmp_path / "rows.json"
    r = run_cli_here("eval", "--policy", "sequencer", "--scenario", "single", "--agents", "3", "--episodes", "2",
                     "--aircraft-mix", "paper=1", "light=1", "--layout", "3", "--no-progress", "--json", str(out),
                     cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "mix light 1 + paper 1" in r.stdout
    rows = json.loads(out.read_text())
    rows = rows["rows"] if isinstance(rows, dict) else rows
    assert rows[0]["setting"] == "custom"
    for args, needle in ((("--aircraft-mix", "glider=1"), "PRESET=WEIGHT"), (("--aircraft-mix", "light=-1"), "positive"),
                         (("--aircraft-mix", "light=1", "light=2"), "twice"), (("--layout", "4"), "invalid choice")):
        r = run_cli_here("eval", "--policy", "sequencer", *args, "--no-progress", cwd=tmp_path)
        assert r.returncode == 2 and needle in r.stderr and len(r.stderr.strip().splitlines()) == 1, (args, r.stderr)
    # A mixed fleet under a one-type layer, or on layout 2 (which cannot tell an aircraft its limits): one line, exit 2.
    for extra, needle in ((("--deconfliction", "mvp", "--layout", "3"), "one aircraft type's limits"),
                          ((), "need observation layout 3")):
        r = run_cli_here("eval", "--policy", "sequencer", "--scenario", "single", "--agents", "3", "--episodes", "1",
                         "--aircraft-mix", "paper=1", "light=1", *extra, "--no-progress", cwd=tmp_path)
        assert r.returncode == 2 and needle in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr
    # A zip flies its own layout: asking it for another is refused.
    r = run_cli_here("eval", "--model", str(Path(__file__).parents[2] / "models" / "general.zip"), "--layout", "3",
                     "--scenario", "single", "--no-progress", cwd=tmp_path)
    assert r.returncode == 2 and "its own layout" in r.stderr, r.stderr


def test_a_setting_flies_one_type_whatever_the_mix_underneath():
    """A model trained on a mix is judged in the paper's setting (Table 1) with the paper's aircraft alone."""
    spec = EnvSpec({}, {"aircraft_mix": {"paper": 0.7, "light": 0.3}, "observation": {"layout": 3}})
    assert spec.setting() == "custom"
    flown = spec.with_overrides({"setting": "paper"})
    assert flown.config().aircraft_mix == {} and flown.setting() == "paper"
    assert flown.config().observation.layout == 3
    # In a training config, a mix beside the setting stays: the other keys win over the setting's.
    assert merge_config(EnvConfig(), {"setting": "paper", "aircraft_mix": {"light": 1.0}}).aircraft_mix == {"light": 1.0}


def test_the_leader_bonus_is_the_speed_within_the_aircrafts_own_range():
    from corridorsb3.sim.reward import StepEvents

    env, fleet = _fleet("consecutive", 4, seed=0, aircraft_mix={"light": 1.0}, reward={"leader_speed": 0.1}, **L3)
    lim = fleet.limits
    snap = fleet.snapshot
    cor = fleet._corridor_table[fleet._corridor_row]
    z = np.zeros(4, dtype=int)
    ev = StepEvents.of_step(fleet.config, cor, fleet.phase, fleet.pos, fleet.pos, fleet.heading, lim.v_max_mps,
                            fleet.active, snap, z, np.zeros(4, dtype=bool), 4, lim)
    lo, hi = ev.speed_range_mps
    np.testing.assert_allclose((ev.speed - lo) / (hi - lo), 1.0)   # at its own top speed: the whole bonus


def test_reconfigure_keeps_each_aircraft_its_type_and_the_layout():
    env, fleet = _fleet("consecutive", 10, seed=3, **MIX, **L3)
    flown = [fleet.aircraft_types[k] for k in fleet.aircraft_type]
    # Another reference aircraft reorders the table (config.aircraft first); every aircraft keeps its own type.
    fleet.reconfigure(merge_config(fleet.config, {"aircraft": "light"}))
    assert fleet.aircraft_types[0] == AIRCRAFT_PRESETS["light"]
    assert [fleet.aircraft_types[k] for k in fleet.aircraft_type] == flown
    assert (fleet.speed <= fleet.limits.v_max_mps + 1e-9).all()
    with pytest.raises(ValueError, match="layout"):
        fleet.reconfigure(merge_config(fleet.config, {"observation": {"layout": 2}}))
    with pytest.raises(ValueError, match="drops the aircraft type"):
        fleet.reconfigure(merge_config(EnvConfig(), {"observation": {"layout": 3}}))


def test_the_free_flight_reference_is_each_aircrafts_own_top_speed():
    """A light fleet's delay is measured against its own 63.8 m/s, not the reference aircraft's 90 (the spawn draws
    nothing for a one-type mix, so both fleets start at the same points)."""
    from corridorsb3.analysis.evaluation import run_episodes
    from corridorsb3.analysis.metrics import free_flight_time

    runs = {}
    for name, mix in (("paper", {}), ("light", {"light": 1.0})):
        cfg = merge_config(EnvConfig(), {"observation": {"layout": 3}, "aircraft_mix": mix})
        ctl = make_controller("sequencer", cfg, ObservationLayout.of(cfg))
        runs[name] = run_episodes(ctl, "single", n_agents=3, episodes=2, seed=5,
                                  env=EnvSpec({}, {"observation": {"layout": 3}, "aircraft_mix": mix}))
    np.testing.assert_array_equal(runs["light"].pos[:, 0], runs["paper"].pos[:, 0])
    assert runs["paper"].aircraft_v_max_mps is None
    np.testing.assert_allclose(runs["light"].aircraft_v_max_mps, AIRCRAFT_PRESETS["light"].v_max_mps)
    ratio = AIRCRAFT_PRESETS["paper"].v_max_mps / AIRCRAFT_PRESETS["light"].v_max_mps
    assert free_flight_time(runs["light"]) == pytest.approx(free_flight_time(runs["paper"]) * ratio, rel=1e-9)


def test_a_drawn_stream_reports_its_episodes_offered_rates():
    """Each episode's own network gives its own rate: the row's offered rate is their mean, not one network's."""
    from corridorsb3.analysis.evaluation import EVAL_STREAM, episode_seed, run_episodes
    from corridorsb3.envs.env import make_fleet
    from corridorsb3.sim.generator import RandomNetworks

    ctl = make_controller("sequencer", EnvConfig(), ObservationLayout(8, 2))
    scn = RandomNetworks(stream_load=(0.7, 1.0), aircraft=5, stream_episode_s=60.0)
    tr = run_episodes(ctl, scn, n_agents=5, episodes=3, seed=2)
    fleet = make_fleet(scn, n_agents=5, n_envs=3)
    fleet.reset([0, 1, 2], [episode_seed(2, k, EVAL_STREAM) for k in range(3)])
    rates = [sum(e.scenario.stream().rates_per_h) for e in fleet.episodes]
    assert len(set(rates)) == 3 and [fleet.queues.offered_per_h(b) for b in range(3)] == pytest.approx(rates)
    assert tr.is_stream and tr.offered_per_h == pytest.approx(np.mean(rates), rel=1e-12)


def test_a_refused_reconfigure_changes_nothing_and_a_one_type_fleet_may_change_its_aircraft():
    env, fleet = _fleet("single", 3, seed=0)
    before = fleet.type_table
    with pytest.raises(ValueError, match="layout 3"):
        fleet.reconfigure(merge_config(fleet.config, MIX))
    assert fleet.type_table is before and fleet.config.aircraft_mix == {}
    env.reset(seed=1)   # still flies
    fleet.reconfigure(merge_config(fleet.config, {"aircraft": "authors-code"}))
    assert fleet.aircraft_types == (AIRCRAFT_PRESETS["authors-code"],)
    np.testing.assert_allclose(fleet.limits.omega_max_radps, 0.375)


def test_the_engine_pays_a_light_leader_its_whole_bonus_at_its_own_top_speed():
    """Stepped through the engine: the leader_speed term of a light aircraft at its top speed is the weight."""
    env, fleet = _fleet("single", 2, seed=0, aircraft_mix={"light": 1.0}, reward={"leader_speed": 0.1}, **L3)
    lim = fleet.limits
    # Two aircraft one behind the other on the axis, both at the light type's top speed.
    c = fleet.layout.corridors[0]
    pos = np.array([c.entrance + 500.0 * c.axis, c.entrance + 200.0 * c.axis])
    fleet.place(np.arange(2), pos, np.full(2, c.heading_rad), lim.v_max_mps.copy(), phase=np.array([2, 2]))
    res = fleet.step(np.array([[0.0, 1.0], [0.0, 1.0]]))
    leader = res.terms["leader_speed"] if isinstance(res.terms, dict) else None
    assert leader is not None and leader[0] == pytest.approx(0.1) and leader[1] == pytest.approx(0.0)


def test_the_new_trajectory_fields_save_load_and_join(tmp_path):
    from corridorsb3.analysis.evaluation import run_episodes
    from corridorsb3.analysis.trajectories import Trajectories, concatenate

    cfg = merge_config(EnvConfig(), {"observation": {"layout": 3}, **MIX})
    ctl = make_controller("sequencer", cfg, ObservationLayout.of(cfg))
    tr = run_episodes(ctl, "single", n_agents=4, episodes=3, seed=1, batch_envs=2,
                      env=EnvSpec({}, {"observation": {"layout": 3}, **MIX}))
    assert tr.aircraft_v_max_mps.shape == (3, 4)
    assert set(np.round(tr.aircraft_v_max_mps.ravel(), 6)) <= {round(AIRCRAFT_PRESETS[k].v_max_mps, 6)
                                                              for k in ("paper", "light")}
    tr.save_npz(tmp_path / "t.npz")
    back = Trajectories.load_npz(tmp_path / "t.npz")
    np.testing.assert_array_equal(back.aircraft_v_max_mps, tr.aircraft_v_max_mps)
    joined = concatenate([tr, tr])
    np.testing.assert_array_equal(joined.aircraft_v_max_mps[3:], tr.aircraft_v_max_mps)


def test_a_mix_on_top_replaces_the_one_under_it_and_a_setting_clears_it():
    from corridorsb3.learn.train_config import TrainConfig, load_hyperparams

    base = merge_config(EnvConfig(), {"aircraft_mix": {"paper": 0.8, "light": 0.2}})
    assert merge_config(base, {"aircraft_mix": {"light": 1.0}}).aircraft_mix == {"light": 1.0}
    assert merge_config(base, {"setting": "paper"}).aircraft_mix == {}
    # A training config's env (a plain mapping) too: `train --setting paper` on a recipe with a mix flies one type.
    cfg = TrainConfig.from_dict({**load_hyperparams("single"), "env": {"aircraft_mix": {"paper": 0.8, "light": 0.2}}})
    from corridorsb3.sim.config import expand_setting
    assert cfg.merged({"env": expand_setting({"setting": "paper"})}).env["aircraft_mix"] == {}


@pytest.mark.parametrize("scenario, n", [("split", 6), (str(Path(__file__).parents[2] / "scenarios" / "networks" /
                                                            "two-inflows-stream.yaml"), 20)])
def test_the_kept_route_ahead_is_never_stale(scenario, n):
    """The engine keeps the next gate and turn at each route change (splits assign, streams spawn and leave); a
    recomputation from the routes at any step finds the same values."""
    from corridorsb3.envs.env import make_fleet

    fleet = make_fleet(scenario, n_agents=n, n_envs=2, **L3)
    fleet.reset([0, 1], [2, 3])
    seq = make_controller("sequencer", fleet.config, fleet.obs_layout)
    for _ in range(300):
        fleet.step(seq(fleet.observations()))
        gate, turn = (a.copy() for a in fleet.route_ahead())
        fleet._sync_ahead(slice(None))
        np.testing.assert_array_equal(fleet.route_ahead()[0], gate)
        np.testing.assert_array_equal(fleet.route_ahead()[1], turn)
