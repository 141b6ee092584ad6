"""The typed training configuration: the defaults file, merging (unions, mappings), staging and validation."""

from importlib import resources
from pathlib import Path

import pytest
import yaml

from corridorsb3.learn.train_config import (HYPERPARAM_KEYS, STAGED_KEYS, TrainConfig, load_config, load_hyperparams,
                                            read_config)


def _defaults() -> dict:
    return yaml.safe_load((resources.files("corridorsb3.learn") / "hyperparams" / "defaults.yml").read_text())


def test_the_defaults_file_sets_every_field_and_nothing_else():
    assert set(_defaults()) == set(HYPERPARAM_KEYS)
    assert TrainConfig.from_dict(_defaults()).to_dict() == _defaults()


def test_merging_takes_union_members_and_merges_mappings():
    cfg = load_config("consecutive")
    m = cfg.merged({"n_agents": [3, 5, 10], "learning_rate": 1e-4, "clip_range": "lin_0.3", "total_timesteps": 2e6,
                    "env": {"reward": {"goal": 20.0}}})
    assert m.n_agents == [3, 5, 10] and m.learning_rate == 1e-4 and m.clip_range == "lin_0.3"
    assert m.total_timesteps == 2_000_000 and isinstance(m.total_timesteps, int)
    m2 = m.merged({"env": {"reward": {"separation": 2.0}, "dt_s": 0.5}})
    assert m2.env == {"reward": {"goal": 20.0, "separation": 2.0}, "dt_s": 0.5}   # key by key
    assert cfg.n_agents == 3 and cfg.env == {}                                       # the original is unchanged
    assert m.fleet_sizes == [3, 5, 10, 3, 5, 10, 3, 5]


@pytest.mark.parametrize("override, words", [
    ({"n_envs": 8.5}, "n_envs"),
    ({"learning_rate": "fast"}, "learning_rate"),
    ({"n_agents": "three"}, "n_agents"),
    ({"env": 3}, "env"),
    ({"batch_sise": 64}, "unknown hyperparameter"),
    ({"policy_kwargs": {"critic": "global"}}, "policy_kwargs.critic"),
    ({"n_steps": 8, "n_envs": 1}, "batch_size"),   # each valid alone, not together
    ({"target_kl": 0}, "target_kl"),
    ({"target_kl": "small"}, "target_kl"),
    ({"eval_agents": []}, "eval_agents"),
    ({"eval_agents": [3, 3]}, "eval_agents"),
    ({"eval_agents": [0]}, "eval_agents"),
    ({"eval_agents": 5}, "eval_agents"),
    ({"eval_score": "cells"}, "eval_score must be one of success-conformance, paper-cells"),
])
def test_a_bad_override_is_one_line_naming_the_key(override, words):
    with pytest.raises(ValueError, match=words) as info:
        load_config("single").merged(override)
    assert "\n" not in str(info.value)


def test_a_stage_changes_only_the_staged_keys():
    run = load_config("split").merged({"n_steps": 128, "env": {"reward": {"goal": 20.0}}})
    stage = {"n_agents": 5, "n_steps": 999, "learning_rate": 1.0, "env": {"reward": {"separation": 2.0}}}
    staged = run.staged(stage)
    assert staged.n_agents == 5 and staged.n_steps == 128 and staged.learning_rate == run.learning_rate
    assert staged.env == {"reward": {"goal": 20.0, "separation": 2.0}}
    assert set(STAGED_KEYS) < set(HYPERPARAM_KEYS)


def test_a_stage_gives_scenario_params_whole():
    run = load_config("random").merged({"scenario_params": {"chain": [1, 2], "layouts": {"single": 0.3}}})
    assert run.staged({"scenario_params": {"layouts": {}}}).scenario_params == {"layouts": {}}
    assert run.staged({"scenario_params": {"layouts": {"split": 0.5}}}).scenario_params == \
        {"layouts": {"split": 0.5}}
    assert run.staged({"ent_coef": 0.01}).scenario_params == run.scenario_params   # not named: kept


def test_layers_defaults_then_the_scenario_hook_then_the_users_file(tmp_path):
    user = tmp_path / "mine.yaml"
    user.write_text("n_steps: 64\nenv: {aircraft: authors-code}\n")
    cfg = load_hyperparams("single", user)
    expected = {**_defaults(), "total_timesteps": 1_500_000, "n_steps": 64, "env": {"aircraft": "authors-code"}}
    assert cfg == expected                                 # the scenario's hook (1.5M), then the file, nothing else
    assert load_hyperparams("split")["total_timesteps"] == _defaults()["total_timesteps"]   # no hook there


def test_a_config_stands_on_its_base(tmp_path):
    (tmp_path / "a.yaml").write_text("n_steps: 128\nenv: {reward: {goal: 20.0, separation: 2.0}}\nent_coef: 0.01\n")
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "b.yaml").write_text("base: ../a.yaml\nent_coef: 0.005\nenv: {reward: {goal: 5.0}}\n")
    got = read_config(tmp_path / "sub" / "b.yaml")
    assert got == {"n_steps": 128, "ent_coef": 0.005, "env": {"reward": {"goal": 5.0, "separation": 2.0}}}
    assert load_config("single", tmp_path / "sub" / "b.yaml").n_steps == 128


@pytest.mark.parametrize("files, words", [
    ({"a.yaml": "base: b.yaml\n", "b.yaml": "base: a.yaml\n"}, "a cycle"),
    ({"a.yaml": "base: a.yaml\n"}, "a cycle"),
    ({"a.yaml": "base: nowhere.yaml\n"}, "cannot read config"),
    ({"a.yaml": "base: 3\n"}, "base must be the path"),
    ({"a.yaml": "base: b.yaml\n", "b.yaml": "learning_rate: fast\n"}, "learning_rate"),
    ({f"c{k}.yaml": f"base: c{k + 1}.yaml\n" for k in range(12)} | {"a.yaml": "base: c0.yaml\n"}, "bases"),
])
def test_bad_bases_are_one_line_errors(tmp_path, files, words):
    for name, text in files.items():
        (tmp_path / name).write_text(text)
    with pytest.raises(ValueError, match=words) as info:
        read_config(tmp_path / "a.yaml")
    assert "\n" not in str(info.value)


def test_a_shipped_recipe_on_a_base_still_builds_what_its_zip_recorded():
    # models/consecutive.zip was trained with ent-paper-cells.yaml when that file was a full copy; on its base now,
    # the recipe must still give the hyperparameters the zip recorded (but those of the run: budget, compile).
    from corridorsb3.learn.modelio import read_meta

    root = Path(__file__).resolve().parents[2]
    recorded = read_meta(root / "models" / "consecutive.zip")["hyperparams"]
    built = load_config("consecutive", root / "models" / "configs" / "ent-paper-cells.yaml").to_dict()
    for key in ("total_timesteps", "compile"):
        recorded.pop(key), built.pop(key)
    assert built == recorded
    # models/authors-code/general.zip's later stage sets ent_coef and scenario_params: general-stage3-layouts.yaml's.
    stage = read_config(root / "models" / "configs" / "general-stage3-layouts.yaml")
    # general-authors.yaml on general.yaml: models/authors-code/general.zip's first stage.
    recorded = read_meta(root / "models" / "authors-code" / "general.zip")["hyperparams"]
    built = load_config("random", root / "models" / "configs" / "general-authors.yaml").to_dict()
    assert (recorded.pop("ent_coef"), recorded.pop("scenario_params")) == (stage["ent_coef"], stage["scenario_params"])
    for key in ("total_timesteps", "compile", "ent_coef", "scenario_params"):
        built.pop(key), recorded.pop(key, None)
    assert built == recorded
    # general-layouts.yaml, on general-separate.yaml on general.yaml: models/general.zip, one stage.
    recorded = read_meta(root / "models" / "general.zip")["hyperparams"]
    built = load_config("random", root / "models" / "configs" / "general-layouts.yaml").to_dict()
    for key in ("total_timesteps", "compile"):
        recorded.pop(key), built.pop(key)
    assert built == recorded


def _recipes() -> list[Path]:
    root = Path(__file__).resolve().parents[2] / "models" / "configs"
    return [p for p in sorted(root.glob("*.yaml")) if "grid" not in yaml.safe_load(p.read_text())]   # not sweeps


@pytest.mark.parametrize("path", _recipes(), ids=lambda p: p.name)
def test_every_recipe_in_models_configs_resolves_and_checks_every_stage(path):
    # A staged recipe is checked stage by stage, as before its first stage trains: each stage's whole
    # configuration, its fleets and evaluation sizes flown on the generator's networks, and its end after the
    # one before; a file of staged keys (for --resume) must not hold stages.
    from corridorsb3.learn.recipe import Recipe

    recipe = Recipe.read(path)
    where = (str(path.parents[2] / "scenarios" / "networks" / "two-inflows.yaml") if path.name.startswith("network")
             else "random")   # a network file's curriculum flies its 20 aircraft there
    cfgs = recipe.stage_configs(where) if recipe.stages else [recipe.config(where)]
    if recipe.stages:
        recipe.check(where, None, cfgs[0].total_timesteps, 60.0)
        assert len(cfgs) == len(recipe.stages) >= 2
        with pytest.raises(ValueError, match="stages belong to a new run's recipe"):
            read_config(path)
    else:
        read_config(path)
    from corridorsb3 import make_env

    for cfg in cfgs:
        make_env(where, n_agents=max(cfg.fleet_sizes), scenario_params=cfg.scenario_params)
