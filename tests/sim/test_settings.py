"""Named settings: ``paper`` (the default) and ``authors-code`` (the authors' aircraft, no metering, their spawn),
each difference its own field."""

from __future__ import annotations

import json

import numpy as np
import pytest

from conftest import Placed, run_cli_here, train_tiny, vertical_corridor
from corridorsb3 import Goal, make_env
from corridorsb3.envs.env import make_fleet
from corridorsb3.sim.config import AircraftConfig, EnvConfig, merge_config, resolved_env, setting_of
from corridorsb3.sim.geometry import rotate
from corridorsb3.sim.scenario import AUTHORS_SPAWN_FIRST_M, AUTHORS_SPAWN_JITTER_M, AUTHORS_SPAWN_STEP_M


def test_a_setting_is_its_three_fields_and_explicit_keys_win():
    c = merge_config(EnvConfig(), {"setting": "authors-code"})
    assert c.aircraft == AircraftConfig.from_preset("authors-code")
    assert (c.metering_per_min, c.metering_interval_s, c.spawn) == (0.0, 0.0, "authors")
    assert setting_of(c) == "authors-code" and setting_of(EnvConfig()) == "paper"
    # Each difference alone is not the setting.
    for one in ({"aircraft": "authors-code"}, {"metering_per_min": 0.0}, {"spawn": "authors"}):
        assert setting_of(merge_config(EnvConfig(), one)) == "custom"
    assert merge_config(EnvConfig(), {"setting": "authors-code", "metering_per_min": 10.0}).metering_per_min == 10.0
    # A zip records the fields, not the name: it replays them whatever later versions call the setting.
    assert resolved_env({"setting": "authors-code"})["spawn"] == "authors"
    with pytest.raises(ValueError, match="unknown setting 'tabl1'; known: paper, authors-code"):
        merge_config(EnvConfig(), {"setting": "tabl1"})
    with pytest.raises(ValueError, match="spawn must be one of corridor, authors"):
        make_env("single", spawn="random")


def _frame(fleet, corridor):
    """Positions in ``corridor``'s frame: (along, across) from its entrance."""
    return rotate(fleet.pos - corridor.entrance, -corridor.heading_rad)


@pytest.mark.parametrize("scenario", ["single", "split"])
def test_the_authors_spawn_staggers_jitters_and_starts_slow(scenario):
    n = 8
    fleet = make_fleet(scenario, n_agents=n, n_envs=1, setting="authors-code")
    first = fleet.layout.corridors[0]
    headings = []
    for seed in range(30):
        fleet.reset([0], [seed])
        local = _frame(fleet, first)
        upstream = AUTHORS_SPAWN_FIRST_M + np.arange(n) * AUTHORS_SPAWN_STEP_M
        assert np.all(np.abs(-local[:, 0] - upstream) <= AUTHORS_SPAWN_JITTER_M + 1e-6)
        assert np.all(np.abs(local[:, 1]) <= AUTHORS_SPAWN_JITTER_M + 1e-6)
        d = np.hypot(*(fleet.pos[:, None] - fleet.pos[None]).transpose(2, 0, 1))
        assert d[np.triu_indices(n, 1)].min() >= fleet.config.separation_m
        np.testing.assert_array_equal(fleet.speed, fleet.config.aircraft.v_min_mps)
        headings.append(fleet.heading.copy())
    # Uniform headings: every quadrant, not pointed at the entrance as the package's spawn is.
    quadrants = np.floor((np.concatenate(headings) % (2 * np.pi)) / (np.pi / 2)).astype(int)
    assert set(quadrants) == {0, 1, 2, 3}
    # The same seed gives the same spawn.
    fleet.reset([0], [7])
    again = make_fleet(scenario, n_agents=n, n_envs=1, setting="authors-code")
    again.reset([0], [7])
    np.testing.assert_array_equal(fleet.pos, again.pos)


def test_the_authors_spawn_counts_each_inflow_apart():
    fleet = make_fleet("two-inflows", n_agents=6, n_envs=1, setting="authors-code")
    fleet.reset([0], [3])
    net = fleet.scenario.network
    inflow = fleet.scenario.inflow_of(6)
    for k, f in enumerate(net.inflows):
        rows = np.flatnonzero(inflow == k)
        local = _frame(fleet, net.corridors[f.corridor])[rows]
        upstream = AUTHORS_SPAWN_FIRST_M + np.arange(rows.size) * AUTHORS_SPAWN_STEP_M
        assert np.all(np.abs(-local[:, 0] - upstream) <= AUTHORS_SPAWN_JITTER_M + 1e-6)


@pytest.mark.parametrize("scenario", ["single", "two-inflows"])
def test_the_largest_accepted_fleet_is_observed_unclipped_and_one_more_is_refused(scenario):
    from corridorsb3.sim.config import MAX_AGENTS

    accepted = 0
    for n in range(1, MAX_AGENTS + 1):
        try:
            make_fleet(scenario, n_agents=n, n_envs=1, setting="authors-code")
        except ValueError as exc:
            assert "authors' spawn" in str(exc) and "at most" in str(exc)
            break
        accepted = n
    assert 10 <= accepted < MAX_AGENTS
    fleet = make_fleet(scenario, n_agents=accepted, n_envs=1, setting="authors-code")
    clip = fleet.config.observation.clip
    for seed in range(10):
        fleet.reset([0], [seed])
        assert np.abs(fleet.observations()).max() < clip - 1e-6     # no feature sits on the clip


def test_the_authors_spawn_needs_its_queue_separated_and_falls_back_to_it():
    with pytest.raises(ValueError, match="queues aircraft 333 m apart, closer than separation_m 400"):
        make_env("single", n_agents=3, setting="authors-code", separation_m=400.0)
    # At 333 m (the queue's spacing) the jittered draws of 30 aircraft mostly fail: the queue itself is used.
    fleet = make_fleet("single", n_agents=30, n_envs=1, setting="authors-code", separation_m=333.0)
    fleet.reset([0], [0])
    d = np.hypot(*(fleet.pos[:, None] - fleet.pos[None]).transpose(2, 0, 1))
    assert d[np.triu_indices(30, 1)].min() >= 333.0 - 1e-6


def test_changed_limits_stay_on_top_of_the_settings_aircraft():
    c = merge_config(EnvConfig(), {"setting": "authors-code", "aircraft": {"v_max_mps": 80.0}})
    assert c.aircraft.omega_max_radps == 0.375 and c.aircraft.v_max_mps == 80.0 and c.spawn == "authors"


def test_labels_say_where_a_scenario_does_not_follow_the_setting(tmp_path):
    from corridorsb3.envs.spec import EnvSpec

    authors = EnvSpec(overrides={"setting": "authors-code"})
    assert authors.setting("single") == "authors-code" and authors.setting() == "authors-code"
    assert authors.setting("two-inflows") == "custom"   # its goals: 6 s and 4 s
    r = run_cli_here("eval", "--policy", "sequencer", "--scenario", "two-inflows", "--setting", "authors-code",
                     "--agents", "4", "--episodes", "1", "--no-progress", "--json", "r.json", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "setting custom: authors-code, but its goals keep their own metering (6 s, 4 s)" in r.stdout
    assert json.loads((tmp_path / "r.json").read_text())["rows"][0]["setting"] == "custom"
    r = run_cli_here("plot", "--trajectories", "x.npz", "--setting", "paper", "--out", "p.png", cwd=tmp_path)
    assert r.returncode == 2 and "--setting" in r.stderr


def test_unmetered_goals_have_no_metering_share():
    from corridorsb3.analysis.evaluation import run_episodes
    from corridorsb3.analysis.metrics import compute_metrics
    from corridorsb3.control import make_controller
    from corridorsb3.envs.spec import EnvSpec

    env = make_env("single", setting="authors-code")
    tr = run_episodes(make_controller("scripted", env.config, env.obs_layout), "single", 3, 2,
                      env=EnvSpec(overrides={"setting": "authors-code"}))
    assert (tr.arrival_step >= 0).sum() >= 2
    assert np.isnan(compute_metrics(tr).metering_pct)


def test_without_metering_every_ready_aircraft_arrives_at_once():
    # Two aircraft side by side fly into the goal together.
    scen = Placed(corridors=(vertical_corridor(100.0),), goals=(Goal(0.0, -300.0),),
                  pos=np.array([[-60.0, 110.0], [60.0, 110.0]]), heading=np.full(2, -np.pi / 2),
                  speed=np.full(2, 60.0))
    steps = {}
    for per_min in (10.0, 0.0):
        env = make_env(scen, n_agents=2, metering_per_min=per_min)
        env.reset(seed=0)
        while env.agents:
            env.step({a: np.array([0.0, -1 / 3]) for a in env.agents})
        steps[per_min] = env.fleet.arrival_step.copy()
    assert steps[0.0][0] == steps[0.0][1] >= 0                  # both, in the same step
    assert abs(int(steps[10.0][0]) - int(steps[10.0][1])) == 6  # one per 6 s under the paper's metering


def test_eval_flies_a_controller_in_a_setting_and_labels_it(tmp_path):
    r = run_cli_here("eval", "--policy", "scripted", "--scenario", "single", "--setting", "authors-code",
                     "--agents", "3", "--episodes", "2", "--no-progress", "--json", "r.json", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "setting authors-code" in r.stdout.splitlines()[0]
    doc = json.loads((tmp_path / "r.json").read_text())
    assert {(row["setting"], row["aircraft"]) for row in doc["rows"]} == {("authors-code", "authors-code")}
    r = run_cli_here("eval", "--policy", "scripted", "--scenario", "single", "--setting", "tabl1", cwd=tmp_path)
    assert r.returncode == 2 and "invalid choice: 'tabl1'" in r.stderr


@pytest.mark.slow
def test_a_model_records_its_setting_and_is_flown_in_it(tmp_path, capsys):
    from corridorsb3.cli import main
    from corridorsb3.learn.modelio import model_env, read_card
    out = tmp_path / "m.zip"
    train_tiny(out, env={"setting": "authors-code"}, total_timesteps=200)
    card = read_card(out)
    assert (card.env["metering_per_min"], card.env["spawn"]) == (0.0, "authors")
    assert model_env(card).setting() == "authors-code" and card.setting == "authors-code"
    capsys.readouterr()
    assert main(["eval", "--model", str(out), "--agents", "3", "--episodes", "2", "--no-progress"]) == 0
    assert "setting authors-code" in capsys.readouterr().out.splitlines()[0]
    assert main(["eval", "--model", str(out), "--agents", "3", "--episodes", "2", "--no-progress",
                 "--setting", "paper"]) == 0
    printed = capsys.readouterr()
    assert "setting paper" in printed.out.splitlines()[0]
    assert "trained in setting authors-code, flown here in setting paper" in printed.err


@pytest.mark.slow
def test_train_setting_replaces_the_yamls_aircraft(tmp_path):
    from corridorsb3.learn.modelio import read_card

    cfg = tmp_path / "ac.yaml"
    cfg.write_text("n_envs: 2\nn_steps: 64\nbatch_size: 128\nn_epochs: 1\neval_freq: 1000000\nenv: {aircraft: "
                   "authors-code}\npolicy_kwargs: {embed_dim: 16, n_heads: 2, net_arch: {pi: [32], vf: [32]}}\n")
    r = run_cli_here("train", "--scenario", "single", "--config", str(cfg), "--setting", "paper", "--timesteps",
                     "100", "--no-progress", "--out", "m.zip", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    card = read_card(tmp_path / "m.zip")
    assert card.setting == "paper" and card.aircraft_preset == "paper"
    assert (card.env["metering_per_min"], card.env["spawn"]) == (10.0, "corridor")
