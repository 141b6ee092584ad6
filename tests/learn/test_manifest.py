"""Every shipped model is made by recorded ``corridorsb3`` commands: no shell, no environment variables, and the
recipe each command resolves to is the one the shipped zip recorded."""

import json
import shlex
from pathlib import Path

import pytest

from corridorsb3.cli import build_parser, train_flags
from corridorsb3.learn.modelio import read_card
from corridorsb3.learn.recipe import resolve_recipe
from corridorsb3.learn.train_config import read_config

ROOT = Path(__file__).resolve().parents[2]
MANIFEST = json.loads((ROOT / "models" / "MANIFEST.json").read_text())
SHELL = {"|", "||", "&&", ";", ">", ">>", "<", "&"}


def _argv(command: str) -> list[str]:
    argv = shlex.split(command)
    assert argv[0] == "corridorsb3", command
    assert not any(t in SHELL or t.startswith(">") for t in argv), command
    assert not any("=" in t.split("/")[0] and not t.startswith("-") for t in argv), command  # no VAR=value
    assert not any("scripts/" in t for t in argv), command
    return argv[1:]


@pytest.mark.parametrize("name", sorted(MANIFEST))
def test_each_shipped_model_is_made_by_corridorsb3_commands_that_resolve_to_its_recorded_recipe(name, monkeypatch):
    entry = MANIFEST[name]
    assert entry["commands"] == [s["command"] for s in entry["stages"]]
    parser = build_parser()
    monkeypatch.chdir(ROOT)   # recipes are paths from the repository's root
    cfg = None
    for command in entry["commands"]:
        args = parser.parse_args(_argv(command))
        assert args.func.__name__ == "cmd_train"
        if args.resume is None:
            cfg = resolve_recipe(args.scenario, args.recipe, args.setting).config(args.scenario, train_flags(args))
        else:   # a later stage: the staged keys of its file on the stage before
            assert cfg is not None, f"{name}: a first stage resumes nothing"
            cfg = cfg.staged({**(read_config(args.recipe) if args.recipe else {}), **train_flags(args)})
    card = read_card(ROOT / entry["path"])
    recorded = card.hyperparams
    assert cfg == recorded
    for command in entry.get("selection", []):
        args = parser.parse_args(_argv(command))
        assert args.func.__name__ == "cmd_select" and args.candidates
    if "reproduce" in entry:   # a zip cut by --max-minutes: its stop point in agent-steps, the same recipe
        args = parser.parse_args(_argv(entry["reproduce"]))
        assert args.func.__name__ == "cmd_train" and args.resume is None and args.max_minutes is None
        assert resolve_recipe(args.scenario, args.recipe, args.setting).config(args.scenario,
                                                                               train_flags(args)) == recorded
        rollout = recorded.n_steps * recorded.n_envs * card.n_agents
        # The wall clock cut the run one env-step or more into a rollout that SB3 then dropped: N is the whole
        # rollouts learned from, so its own step limit stops there too.
        n, t = args.stop_at_timesteps, card.timesteps
        assert n % rollout == 0 and 0 < t - n <= rollout, (n, t, rollout)
        first = parser.parse_args(_argv(entry["commands"][0]))
        assert len(entry["commands"]) == 1 and first.max_minutes is not None
        assert (args.timesteps, args.seed, args.recipe) == (first.timesteps, first.seed, first.recipe)


def test_the_manifest_names_no_driver_script():
    text = json.dumps([[s["command"] for s in e["stages"]] + e.get("selection", []) for e in MANIFEST.values()])
    assert "bash " not in text and "python " not in text and "CONFIG=" not in text
    assert "--tensorboard" not in text   # an extra the base install lacks; it does not change the model
