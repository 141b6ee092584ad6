"""The typed training configuration: the defaults file, merging (unions, mappings), staging and validation."""

import dataclasses
import json
import zipfile
from importlib import resources
from pathlib import Path

import pytest
import yaml

from corridorsb3.learn.train_config import (HYPERPARAM_KEYS, STAGED_KEYS, VEC_BACKENDS, TrainConfig, load_config,
                                            load_hyperparams, read_config)

ROOT = Path(__file__).resolve().parents[2]


def _defaults() -> dict:
    return yaml.safe_load((resources.files("corridorsb3.learn") / "hyperparams" / "defaults.yml").read_text())


def _given(part, whole) -> bool:
    """Every value ``part`` gives is the one ``whole`` has, mappings key by key."""
    if isinstance(part, dict):
        return isinstance(whole, dict) and all(k in whole and _given(v, whole[k]) for k, v in part.items())
    return part == whole


def test_the_defaults_file_sets_every_field_and_nothing_else():
    assert set(_defaults()) == set(HYPERPARAM_KEYS)
    cfg = TrainConfig.from_dict(_defaults())
    assert _given(_defaults(), cfg.to_dict())
    assert TrainConfig.from_dict(cfg.to_dict()) == cfg                 # what a zip records reads back the same
    assert json.loads(json.dumps(cfg.to_dict())) == cfg.to_dict()      # plain JSON values


def test_the_vectors_a_config_names_are_the_ones_there_are():
    from corridorsb3.envs.vec import BACKENDS

    assert VEC_BACKENDS == BACKENDS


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
    cfg = load_config("single", user)
    expected = {**_defaults(), "total_timesteps": 1_500_000, "n_steps": 64, "env": {"aircraft": "authors-code"}}
    assert cfg == TrainConfig.from_dict(expected)          # the scenario's hook (1.5M), then the file, nothing else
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
    from corridorsb3.learn.modelio import read_card

    def run_free(cfg, **more):
        return dataclasses.replace(cfg, total_timesteps=1, compile=False, **more)

    recorded = read_card(ROOT / "models" / "consecutive.zip").hyperparams
    built = load_config("consecutive", ROOT / "models" / "configs" / "ent-paper-cells.yaml")
    assert run_free(built) == run_free(recorded)
    # models/authors-code/general.zip's later stage sets ent_coef and scenario_params: general-stage3-layouts.yaml's.
    stage = read_config(ROOT / "models" / "configs" / "general-stage3-layouts.yaml")
    # general-authors.yaml on general.yaml: models/authors-code/general.zip's first stage.
    recorded = read_card(ROOT / "models" / "authors-code" / "general.zip").hyperparams
    built = load_config("random", ROOT / "models" / "configs" / "general-authors.yaml")
    assert (recorded.ent_coef, recorded.scenario_params) == (stage["ent_coef"], stage["scenario_params"])
    assert run_free(built, ent_coef=0.0, scenario_params={}) == run_free(recorded, ent_coef=0.0, scenario_params={})
    # general-layouts.yaml, on general-separate.yaml on general.yaml: models/general.zip, one stage.
    recorded = read_card(ROOT / "models" / "general.zip").hyperparams
    built = load_config("random", ROOT / "models" / "configs" / "general-layouts.yaml")
    assert run_free(built) == run_free(recorded)


def test_a_config_of_staged_keys_refuses_a_recipes_stages(tmp_path):
    (tmp_path / "r.yaml").write_text("n_steps: 64\nstages:\n  - {share: 1}\n")
    with pytest.raises(ValueError, match="stages belong to a new run's recipe"):
        read_config(tmp_path / "r.yaml")


@pytest.mark.parametrize("recipe, scenario", [
    ("ws-local-gap-authors-separate.yaml", "consecutive"),   # a warm start, the authors' setting, its own critic
    ("general-layouts.yaml", "random"),                      # mixed fleets, the paper's layouts mixed in
    ("ctde-curriculum.yaml", "split"),                       # a staged recipe's last stage: the central critic
])
def test_a_recipes_resolved_values_reach_the_built_ppo_and_its_vector(tmp_path, recipe, scenario, monkeypatch):
    from corridorsb3.learn.recipe import Recipe
    from corridorsb3.learn.training import build, plan_run

    monkeypatch.chdir(ROOT)
    read = Recipe.read(ROOT / "models" / "configs" / recipe)
    cfg = read.stage_configs(scenario)[-1] if read.stages else read.config(scenario)
    venv, model, card = build(plan_run(scenario, cfg, tmp_path / "m.zip", seed=1, total_timesteps=10_000),
                              log=lambda m: None)
    try:
        assert card.hyperparams == cfg and card.policy_kwargs == cfg.policy_kwargs
        assert (model.n_steps, model.batch_size, model.n_epochs) == (cfg.n_steps, cfg.batch_size, cfg.n_epochs)
        assert (model.gamma, model.gae_lambda, model.ent_coef, model.vf_coef, model.max_grad_norm, model.target_kl) == \
            (cfg.gamma, cfg.gae_lambda, cfg.ent_coef, cfg.vf_coef, cfg.max_grad_norm, cfg.target_kl)
        start = float(str(cfg.learning_rate).removeprefix("lin_"))
        assert model.lr_schedule(1.0) == pytest.approx(start) and model.lr_schedule(0.0) == pytest.approx(0.0)
        assert venv.num_envs == sum(cfg.fleet_sizes)
        _, config = cfg.env_spec.resolve(scenario)
        assert venv.venv.config == config and venv.venv.sizes == cfg.fleet_sizes
        assert config.reward.headway == cfg.env.get("reward", {}).get("headway", 0.0)
        assert config.aircraft.preset == ("authors-code" if "authors" in recipe else "paper")
        policy = model.policy
        assert float(policy.log_std.detach().mean()) == pytest.approx(cfg.policy_kwargs.log_std_init)
        assert policy.share_features_extractor is (cfg.policy_kwargs.critic == "local")
        assert policy.features_extractor_kwargs["embed_dim"] == cfg.policy_kwargs.embed_dim
        assert card.slots == (max(cfg.fleet_sizes) if cfg.policy_kwargs.critic == "central" else 0)
    finally:
        venv.close()


def _tampered(path: str, value):
    """A copy of a shipped zip's JSON entry with the field at the dotted ``path`` set to ``value``."""
    src = ROOT / "models" / "consecutive.zip"
    with zipfile.ZipFile(src) as zf:
        data = json.loads(zf.read("corridorsb3.json"))
    node = data
    *parents, last = path.split(".")
    for p in parents:
        node = node[p]
    node[last] = value
    return data


@pytest.mark.parametrize("override, path", [
    ({"gamma": 0.0}, "gamma"),
    ({"warm_start": {"bc_batch_size": 0}}, "warm_start.bc_batch_size"),
    ({"warm_start": {"teacher": "oracle"}}, "warm_start.teacher"),
    ({"policy_kwargs": {"n_heads": 65}}, "policy_kwargs.n_heads"),
    ({"policy_kwargs": {"net_arch": {"pi": [0], "vf": [64]}}}, "policy_kwargs.net_arch"),
    ({"env": {"reward": {"goal": "high"}}}, "reward.goal"),
    ({"env": {"observation": {"max_nodes": 1000}}}, "max_nodes"),
])
def test_a_range_violation_in_each_section_of_a_config_is_refused_with_its_key_path(override, path):
    for refuse in (lambda: load_config("single").merged(override), lambda: TrainConfig.check_overrides(override)):
        with pytest.raises(ValueError, match=path.replace(".", r"\.")) as info:
            refuse()
        assert "\n" not in str(info.value)


@pytest.mark.parametrize("path, value, words", [
    ("hyperparams.gamma", 2.0, "hyperparams.gamma"),
    ("hyperparams.warm_start.demo_steps", -1, "hyperparams.warm_start.demo_steps"),
    ("hyperparams.policy_kwargs.critic", "global", "hyperparams.policy_kwargs.critic"),
    ("policy_kwargs.embed_dim", 0, "policy_kwargs.embed_dim"),
    ("env.reward.goal", "high", "reward.goal"),
    ("obs_clip", 0.0, "obs_clip"),
    ("timesteps", -5, "timesteps"),
    ("generator", {"version": "one", "params": {}}, "generator.version"),
])
def test_a_range_violation_in_each_section_of_a_card_is_refused_with_its_key_path(path, value, words):
    from corridorsb3.learn.card import ModelCard

    with pytest.raises(ValueError, match=words.replace(".", r"\.")) as info:
        ModelCard.from_json(_tampered(path, value))
    assert "\n" not in str(info.value)
