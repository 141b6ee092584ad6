"""The model card: every zip of the repository reads to one and back, a run's changes come through its methods, and
an env's settings travel as one EnvSpec."""

import json
import zipfile
from pathlib import Path

import pytest

from corridorsb3.envs.spec import EnvSpec
from corridorsb3.learn.card import ModelCard
from corridorsb3.learn.modelio import ModelFileError, parse_card, read_card

ROOT = Path(__file__).resolve().parents[2]
ZIPS = sorted(p for folder in ("models", "benchmarks/runs/retrain", "tests/data")
              for p in (ROOT / folder).rglob("*.zip"))


@pytest.mark.parametrize("path", ZIPS, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_zip_of_the_repository_reads_to_a_card_and_back(path):
    with zipfile.ZipFile(path) as zf:
        raw = json.loads(zf.read("corridorsb3.json"))
    card = read_card(path)
    assert ModelCard.from_json(json.loads(json.dumps(card.to_json()))) == card
    # What the zip recorded is what the card holds (older zips lack some keys: the card has their defaults).
    for key, value in raw.items():
        if key not in ("hyperparams", "policy_kwargs", "obs_layout"):
            assert card.to_json()[key] == value, key
    assert card.obs_layout.to_dict() == raw["obs_layout"]
    assert card.env_spec == EnvSpec(raw.get("scenario_params") or {}, raw.get("env") or {})


def test_a_runs_changes_come_through_the_cards_methods():
    card = read_card(ROOT / "models" / "consecutive.zip")
    later = card.with_imitation_weight(0.25).with_recipe({"label": "r"}).with_warm_start_record({"teacher": "x"})
    assert (later.imitation_weight, later.recipe, later.warm_start_record) == (0.25, {"label": "r"}, {"teacher": "x"})
    assert card.imitation_weight == 0.0 and card.recipe is None          # the card it came from is unchanged
    saved = later.saved_at(10, 2.5, "now", best_eval_score=1.0, evaluation={"eval": {}, "eval_score": 1.0,
                                                                           "eval_by_size": {"3": {}}})
    assert (saved.timesteps, saved.wall_time_s, saved.saved, saved.eval_by_size) == (10, 2.5, "now", {"3": {}})
    assert ModelCard.from_json(saved.to_json()) == saved


def test_an_unknown_field_is_refused_with_its_name(tmp_path):
    data = read_card(ROOT / "models" / "single.zip").to_json()
    with pytest.raises(ModelFileError, match=r"m\.zip: corridorsb3\.json: unknown field colour"):
        parse_card({**data, "colour": "red"}, tmp_path / "m.zip")


def test_an_env_spec_keeps_the_scenarios_parameters_apart_from_the_overrides():
    kwargs = {"scenario_params": {"length_m": 1800.0}, "reward": {"goal": 5.0}}
    spec = EnvSpec.from_kwargs(kwargs)
    assert spec.scenario_params == {"length_m": 1800.0} and spec.overrides == {"reward": {"goal": 5.0}}
    assert spec.kwargs() == kwargs
    spec.kwargs()["reward"]["goal"] = 1.0                                 # a consumer's copy
    kwargs["scenario_params"]["length_m"] = 1.0                           # the caller's mapping
    assert spec.overrides["reward"]["goal"] == 5.0 and spec.scenario_params["length_m"] == 1800.0
    moved = spec.with_overrides({"setting": "authors-code"})
    assert moved.setting() == "authors-code" and moved.aircraft == "authors-code" and spec.setting() == "paper"
    assert moved.overrides["reward"] == {"goal": 5.0} and moved.scenario_params == spec.scenario_params
    scenario, config = spec.resolve("single")
    assert scenario.length_m == 1800.0 and config.reward.goal == 5.0
