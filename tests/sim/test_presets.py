"""Aircraft presets: the names, their limits in the dynamics, and a model that records and replays its own."""

import numpy as np
import pytest

from corridorsb3 import AIRCRAFT_PRESETS, AircraftConfig, make_env
from corridorsb3.cli import main
from corridorsb3.sim.config import resolved_env
from corridorsb3.analysis.evaluation import SB3Policy, evaluate_rows
from corridorsb3.envs.spec import EnvSpec
from corridorsb3.learn.modelio import load_policy, model_env, read_card
from corridorsb3.learn.train_config import load_hyperparams
from corridorsb3.learn.training import train
from conftest import one_line_exit_2, run_cli_here as run_cli, train_tiny


def test_authors_code_is_five_times_the_text():
    paper, fast = AIRCRAFT_PRESETS["paper"], AIRCRAFT_PRESETS["authors-code"]
    assert paper == AircraftConfig() and paper.preset == "paper" and fast.preset == "authors-code"
    assert fast.omega_max_radps == pytest.approx(5 * paper.omega_max_radps)
    assert (fast.a_min_mps2, fast.a_max_mps2) == (5 * paper.a_min_mps2, 5 * paper.a_max_mps2)
    assert (fast.v_min_mps, fast.v_max_mps) == (paper.v_min_mps, paper.v_max_mps)


@pytest.mark.parametrize("preset", ["paper", "authors-code"])
def test_the_preset_limits_reach_the_dynamics(preset):
    limits = AIRCRAFT_PRESETS[preset]
    for u_accel, bound in ((1.0, limits.a_max_mps2), (-1.0, limits.a_min_mps2)):
        env = make_env("single", n_agents=3, aircraft=preset)
        env.reset(seed=4)
        f = env.fleet   # mid-range speed, so neither bound saturates in one step
        f.place(range(3), f.pos.copy(), f.heading.copy(), np.full(3, 60.0))
        h0 = env.heading.copy()
        env.step({a: np.array([1.0, u_accel]) for a in env.agents})
        assert np.allclose(env.heading - h0, limits.omega_max_radps * env.config.dt_s)
        assert np.allclose(env.fleet.speed, 60.0 + bound * env.config.dt_s)


def test_preset_forms_and_the_label():
    assert make_env("single", aircraft="authors-code").config.aircraft == AIRCRAFT_PRESETS["authors-code"]
    custom = make_env("single", aircraft={"preset": "authors-code", "v_max_mps": 80.0}).config.aircraft
    assert custom.omega_max_radps == 0.375 and custom.v_max_mps == 80.0 and custom.preset == "custom"
    same = make_env("single", aircraft={"a_min_mps2": -5.0, "a_max_mps2": 10.0, "omega_max_radps": 0.375})
    assert same.config.aircraft.preset == "authors-code"   # the label follows the values
    assert resolved_env({"aircraft": "authors-code"})["aircraft"]["omega_max_radps"] == 0.375
    assert resolved_env({"reward": {"goal": 1.0}}) == {"reward": {"goal": 1.0}}


@pytest.mark.parametrize("value, path", [("fast", "option aircraft:"), ({"preset": "nope"}, "aircraft.preset:")])
def test_unknown_preset_is_one_line_with_the_known_names(value, path):
    with pytest.raises(ValueError) as exc:
        make_env("single", aircraft=value)
    msg = str(exc.value)
    assert "\n" not in msg and path in msg and "known: paper, authors-code" in msg


def test_unknown_preset_on_the_cli_exits_2(tmp_path):
    r = run_cli("eval", "--policy", "scripted", "--aircraft", "fast", cwd=tmp_path)
    one_line_exit_2(r, "--aircraft", "authors-code")
    cfg = tmp_path / "c.yaml"
    cfg.write_text("env: {aircraft: fast}\n")
    r = run_cli("train", "--scenario", "single", "--config", str(cfg), "--timesteps", "10", cwd=tmp_path)
    one_line_exit_2(r, "unknown aircraft preset 'fast'", "paper, authors-code")
    assert not list(tmp_path.glob("runs/*.zip"))


@pytest.mark.slow
def test_a_model_records_and_replays_its_preset(tmp_path, capsys):
    out = tmp_path / "m.zip"
    train_tiny(out, env={"aircraft": "authors-code"})
    card = read_card(out)
    assert card.aircraft_preset == "authors-code"
    assert card.env["aircraft"] == {"v_min_mps": AircraftConfig().v_min_mps, "v_max_mps": 90.0,
                                       "a_min_mps2": -5.0, "a_max_mps2": 10.0, "omega_max_radps": 0.375}
    policy, _ = load_policy(out)
    own, _ = evaluate_rows(SB3Policy(policy), "single", [3], 4, seed=2, env=model_env(card))
    other, _ = evaluate_rows(SB3Policy(policy), "single", [3], 4, seed=2, env=EnvSpec())
    assert own != other   # the limits change the flight
    capsys.readouterr()
    assert main(["eval", "--model", str(out), "--agents", "3", "--episodes", "4", "--seed", "2", "--no-progress",
                 "--json", str(tmp_path / "r.json")]) == 0
    printed = capsys.readouterr()
    assert "aircraft authors-code" in printed.out.splitlines()[0]
    import json

    written = json.loads((tmp_path / "r.json").read_text())["rows"]
    assert [{k: v for k, v in row.items() if k not in ("policy", "model", "setting", "aircraft")}
            for row in written] == own
    # The authors' aircraft alone, with the paper's metering and spawn: not the authors-code setting.
    assert {(row["setting"], row["aircraft"]) for row in written} == {("custom", "authors-code")}
    assert main(["eval", "--model", str(out), "--agents", "3", "--episodes", "2", "--aircraft", "paper",
                 "--no-progress"]) == 0
    printed = capsys.readouterr()
    assert "setting paper" in printed.out.splitlines()[0]
    assert ("trained in setting custom: aircraft authors-code, metering 10/min, spawn corridor, flown here in "
            "setting paper") in printed.err
