"""Recipes: a scenario's default, bases, stages, the staged runner and its resume."""

from pathlib import Path

import pytest
import yaml

from corridorsb3.learn.modelio import read_card
from corridorsb3.learn.recipe import Recipe, default_recipe, resolve_recipe, resume_point
from corridorsb3.learn.train_config import load_config
from conftest import one_line_exit_2, run_cli_here as cli

ROOT = Path(__file__).resolve().parents[2]
TINY = {"n_envs": 2, "n_steps": 64, "batch_size": 128, "n_epochs": 1, "eval_freq": 100000, "eval_episodes": 1,
        "compile": False, "policy_kwargs": {"embed_dim": 8, "n_heads": 1, "net_arch": {"pi": [8], "vf": [8]}}}


@pytest.mark.parametrize("scenario", ["single", "consecutive", "split", "random"])
@pytest.mark.parametrize("setting", ["paper", "authors-code"])
def test_every_paper_scenario_has_a_default_recipe_that_warm_starts_in_its_setting(scenario, setting):
    recipe = default_recipe(scenario, setting)
    assert recipe.path is not None and recipe.path.is_file() and scenario in recipe.label and setting in recipe.label
    cfg = recipe.config(scenario)
    assert cfg.warm_start.teacher == "sequencer" and cfg.compile
    from corridorsb3.envs.env import make_env

    env = make_env(scenario, n_agents=3, **cfg.env)
    from corridorsb3.sim.config import setting_of

    assert setting_of(env.config) == setting


def test_the_default_recipe_is_the_shipped_models_recipe_with_its_two_changes():
    # models/consecutive.zip's recorded hyperparameters are the default recipe's but for its budget (its run's
    # --timesteps 20000000 under --max-minutes 60) and the imitation term's release (3M agent-steps there, 1M here).
    card = read_card(ROOT / "models" / "consecutive.zip")
    shipped = card.hyperparams.to_dict()
    ours = default_recipe("consecutive").config("consecutive").to_dict()
    differ = sorted(k for k in ours if shipped[k] != ours[k])
    assert differ == ["total_timesteps", "warm_start"], differ
    assert (card.total_timesteps, ours["total_timesteps"]) == (20_000_000, 6_000_000)
    assert {k: v for k, v in ours["warm_start"].items() if shipped["warm_start"].get(k) != v} == {
        "imitation_decay_steps": 1_000_000}


def test_a_recipe_without_its_own_recipe_falls_back_to_the_packaged_defaults(tmp_path):
    net = ROOT / "scenarios" / "networks" / "two-inflows.yaml"
    recipe = default_recipe(str(net))
    assert recipe.path is None and "no recipe" in recipe.label
    assert recipe.config(str(net)) == load_config(str(net))
    assert resolve_recipe("consecutive", "none").config("consecutive") == load_config("consecutive")


def test_bases_merge_and_stages_replace(tmp_path):
    (tmp_path / "a.yaml").write_text(yaml.safe_dump({"n_envs": 4, "env": {"reward": {"goal": 20.0}},
                                                     "stages": [{"share": 1, "n_agents": 5}]}))
    (tmp_path / "b.yaml").write_text(yaml.safe_dump({"base": "a.yaml", "env": {"reward": {"headway": 0.2}},
                                                     "stages": [{"share": 1}, {"share": 3, "n_agents": 10}]}))
    r = Recipe.read(tmp_path / "b.yaml")
    assert r.overrides == {"n_envs": 4, "env": {"reward": {"goal": 20.0, "headway": 0.2}}}
    assert [s.share for s in r.stages] == [1.0, 3.0] and r.stages[1].overrides == {"n_agents": 10}
    assert r.bounds(1000, 40.0) == [(250, 10.0), (1000, 40.0)]
    assert r.bounds(1000, None) == [(250, None), (1000, None)]


@pytest.mark.parametrize("stages, match", [
    ([], "non-empty list"),
    ([{"share": 0}], "share must be a number > 0"),
    ([{"share": 1, "learning_rate": 0.1}], r"stage 1 sets learning_rate; a stage may set only"),
    ([{"share": 1, "name": "a"}, {"share": 1, "name": "a"}], "distinct word"),
    ([{"share": 1, "n_envs": 0}], "stage 1: hyperparameter n_envs"),
])
def test_bad_stages_are_one_line_errors(tmp_path, stages, match):
    (tmp_path / "r.yaml").write_text(yaml.safe_dump({"stages": stages}))
    with pytest.raises(ValueError, match=match):
        Recipe.read(tmp_path / "r.yaml")


def test_show_recipe_prints_the_resolved_recipe_and_trains_nothing(tmp_path):
    r = cli("train", "--scenario", "consecutive", "--show-recipe", "--max-minutes", "30", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert r.stdout.startswith("# recipe: consecutive.yaml (the default of consecutive, setting paper)")
    shown = yaml.safe_load(r.stdout)
    assert shown == default_recipe("consecutive").config("consecutive").to_dict()
    assert not (tmp_path / "runs").exists()
    r = cli("train", "--scenario", "consecutive", "--setting", "authors-code", "--show-recipe", cwd=tmp_path)
    assert "consecutive.authors-code.yaml" in r.stdout.splitlines()[0]
    line = one_line_exit_2(cli("train", "--scenario", "consecutive", "--recipe", "nope.yaml", cwd=tmp_path))
    assert "nope.yaml" in line


@pytest.mark.slow
def test_a_staged_recipe_runs_its_stages_in_order_and_resume_continues_inside_the_list(tmp_path):
    recipe = {**TINY, "total_timesteps": 2000,
              "stages": [{"name": "small", "share": 1, "n_agents": 2}, {"name": "big", "share": 1, "n_agents": 4}]}
    (tmp_path / "r.yaml").write_text(yaml.safe_dump(recipe))
    r = cli("train", "--scenario", "single", "--recipe", "r.yaml", "--out", "m.zip", "--no-progress", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "stage 1/2 (small): to 1,000 agent-steps -> m.small.zip" in r.stderr
    first, last = read_card(tmp_path / "m.small.zip"), read_card(tmp_path / "m.zip")
    assert first.n_agents == 2 and last.n_agents == 4
    # Stage ends fall on whole rollouts, every one learned from: 4 sub-envs x 64 steps, then 8 x 64.
    assert (first.timesteps, last.timesteps) == (1024, 2048)
    # One schedule over the whole recipe: both stages record the recipe's total.
    assert first.total_timesteps == last.total_timesteps == 2000
    assert first.recipe["stage"] == 0 and last.recipe["stage"] == 1
    # Resuming the finished first stage continues with the second, from the first's weights.
    again, stage, total, _ = resume_point(tmp_path / "m.small.zip", None, None)
    assert stage == 1 and total == 2000 and [s.name for s in again.stages] == ["small", "big"]
    line = one_line_exit_2(cli("train", "--resume", "m.small.zip", "--recipe", "r.yaml", "--out", "n.zip",
                               cwd=tmp_path))
    assert "continues its own staged recipe" in line
    r = cli("train", "--resume", "m.small.zip", "--out", "n.zip", "--no-progress", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "stage 2/2 (big)" in r.stderr and "stage 1/2" not in r.stderr
    resumed = read_card(tmp_path / "n.zip")
    assert resumed.n_agents == 4 and resumed.timesteps >= 2000
    # --force of the same --out clears every stage's outputs; without it, any of them blocks the run.
    line = one_line_exit_2(cli("train", "--scenario", "single", "--recipe", "r.yaml", "--out", "m.zip",
                               cwd=tmp_path))
    assert "m.zip, m.small.zip exist; pass --force" in line
    r = cli("train", "--scenario", "single", "--recipe", "r.yaml", "--out", "m.zip", "--force", "--timesteps", "600",
            "--no-progress", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert read_card(tmp_path / "m.zip").total_timesteps == 600


def test_every_stage_is_checked_before_the_first_trains(tmp_path):
    recipe = {**TINY, "total_timesteps": 2000,
              "stages": [{"name": "a", "share": 1}, {"name": "b", "share": 1, "n_agents": 1, "n_envs": 1}]}
    (tmp_path / "r.yaml").write_text(yaml.safe_dump(recipe))
    line = one_line_exit_2(cli("train", "--scenario", "single", "--recipe", "r.yaml", "--out", "m.zip", cwd=tmp_path))
    assert "stage 2 (b)" in line and "batch_size" in line
    assert not (tmp_path / "m.a.zip").exists() and not (tmp_path / "m.zip").exists()
    (tmp_path / "r.yaml").write_text(yaml.safe_dump({**recipe, "stages": [{"share": 1}, {"share": 1e-9}]}))
    line = one_line_exit_2(cli("train", "--scenario", "single", "--recipe", "r.yaml", "--out", "m.zip", cwd=tmp_path))
    assert "not after the stage before" in line


@pytest.mark.slow
def test_a_zip_whose_recipe_record_is_broken_is_one_line_on_resume(tmp_path):
    import json
    import zipfile

    recipe = {**TINY, "total_timesteps": 600, "stages": [{"name": "a", "share": 1}, {"name": "b", "share": 1}]}
    (tmp_path / "r.yaml").write_text(yaml.safe_dump(recipe))
    r = cli("train", "--scenario", "single", "--recipe", "r.yaml", "--out", "m.zip", "--no-progress", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    with zipfile.ZipFile(tmp_path / "m.a.zip") as z:
        entries = {n: z.read(n) for n in z.namelist()}
    meta = json.loads(entries["corridorsb3.json"])
    for broken in ({**meta["recipe"], "stage": 5}, {**meta["recipe"], "stages": [{"share": 1}]}):
        with zipfile.ZipFile(tmp_path / "bad.zip", "w") as z:
            for n, data in entries.items():
                z.writestr(n, json.dumps({**meta, "recipe": broken}) if n == "corridorsb3.json" else data)
        line = one_line_exit_2(cli("train", "--resume", "bad.zip", "--out", "n.zip", cwd=tmp_path))
        assert "recipe record cannot be continued" in line


@pytest.mark.parametrize("zip_path, scenario, setting, differ", [
    ("single.zip", "single", "paper", ["total_timesteps", "warm_start"]),
    ("consecutive.zip", "consecutive", "paper", ["total_timesteps", "warm_start"]),
    ("general.zip", "random", "paper", ["total_timesteps"]),
    ("authors-code/single.zip", "single", "authors-code", ["total_timesteps"]),
    ("authors-code/consecutive.zip", "consecutive", "authors-code", ["total_timesteps"]),
    ("authors-code/split.zip", "split", "authors-code", ["total_timesteps"]),
    ("authors-code/general.zip", "random", "authors-code", ["total_timesteps"]),
])
def test_each_default_recipe_ends_in_its_shipped_models_configuration_but_for_what_is_said(zip_path, scenario,
                                                                                           setting, differ):
    # The budget is a step count here where the shipped runs were cut by --max-minutes; the paper specialists
    # release the imitation term sooner. models/split.zip (v1, no warm start) is no default recipe's: the
    # warm-started split recipe is consecutive's.
    shipped = read_card(ROOT / "models" / zip_path).hyperparams.to_dict()
    recipe = default_recipe(scenario, setting)
    last = (recipe.stage_configs(scenario) if recipe.stages else [recipe.config(scenario)])[-1].to_dict()
    assert sorted(k for k in last if shipped[k] != last[k]) == differ
