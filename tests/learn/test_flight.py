"""A Flight: what is flown, resolved once; the resolver says what it noticed instead of printing it."""

from pathlib import Path

import pytest

from corridorsb3.learn.flight import DEFAULT_CONTROLLER_SCENARIO, fly_controller, fly_model

ROOT = Path(__file__).resolve().parents[2]


def test_a_controller_flies_the_default_scenario_and_says_so(capsys):
    f = fly_controller("sequencer")
    assert f.scenario == DEFAULT_CONTROLLER_SCENARIO and f.controller == "sequencer" and f.model is None
    assert f.notes == (f"--policy sequencer flies {DEFAULT_CONTROLLER_SCENARIO} (no --scenario given)",)
    assert f.setting == "paper" and f.label == "sequencer, setting paper"
    assert capsys.readouterr() == ("", "")
    wide = fly_controller("sequencer", "single", {"setting": "authors-code"}, {"margin_m": 300.0})
    assert wide.notes == () and wide.setting == "authors-code" and wide.policy.margin_m == 300.0
    with pytest.raises(ValueError, match="controller sequencer"):
        fly_controller("sequencer", "single", fields={"colour_m": 1})


def test_a_model_in_another_setting_is_noted_and_keeps_its_other_options():
    own = fly_model(ROOT / "models" / "consecutive.zip")
    assert own.scenario == "consecutive" and own.setting == "paper" and own.notes == ()
    moved = fly_model(ROOT / "models" / "consecutive.zip", overrides={"setting": "authors-code"})
    assert moved.setting == "authors-code" and moved.aircraft == "authors-code"
    assert moved.notes == ("the model was trained in setting paper, flown here in setting authors-code",)
    setting = ("aircraft", "aircraft_mix", "metering_per_min", "spawn")
    assert {k: v for k, v in moved.env.overrides.items() if k not in setting} == \
        {k: v for k, v in own.env.overrides.items() if k not in setting}
    assert moved.env.scenario_params == own.env.scenario_params
    moved.check_size(10)
    with pytest.raises(ValueError):
        moved.check_size(1000)
