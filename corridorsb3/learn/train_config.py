"""The training configuration: one typed :class:`TrainConfig`, its validation, and reading it from YAML.

Values live in one place, ``corridorsb3/learn/hyperparams/defaults.yml``; a scenario changes some of them through its
``default_hyperparams()`` hook and a user's ``--config`` file comes on top, each merged with the same
:func:`~corridorsb3.sim.config.merge_config` as the environment's configuration.
"""

from __future__ import annotations

import dataclasses
import math
import os
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any, Callable, Mapping

import yaml

from ..sim.config import deep_merge, merge_config


@dataclass(frozen=True)
class TrainConfig:
    """Every hyperparameter of a training run (CleanRL's ``Args`` is the model); the values are in
    ``defaults.yml``. Timestep counts are agent-steps (one aircraft, one step).

    :param n_agents: aircraft per episode, or a list of sizes taken by the copies in turn (mixed densities).
    :param n_envs: episode copies; the vector has ``sum of sizes`` sub-envs, one per aircraft.
    :param total_timesteps: agent-steps of the run.
    :param policy: ``graph`` (:class:`~corridorsb3.learn.features.GraphAttentionExtractor`) or ``mlp``.
    :param policy_kwargs: ``embed_dim``, ``n_heads``, ``net_arch``, ``log_std_init``, ``critic`` (``local`` or
        ``central``: :class:`~corridorsb3.learn.features.CentralCriticPolicy`).
    :param learning_rate: a number, or ``"lin_X"``: linear from X to 0 over the run.
    :param n_steps: steps per sub-env and rollout.
    :param batch_size: minibatch of the PPO update, in agent-steps.
    :param n_epochs: passes over each rollout.
    :param gamma: discount per step.
    :param gae_lambda: GAE's lambda.
    :param clip_range: PPO's clip, a number or ``"lin_X"``.
    :param ent_coef: entropy bonus weight.
    :param vf_coef: value loss weight.
    :param max_grad_norm: gradient clipping norm.
    :param eval_freq: agent-steps between evaluations (which keep the best model).
    :param eval_episodes: episodes per evaluation and fleet size.
    :param checkpoint_minutes: wall time between checkpoints.
    :param torch_threads: torch intra-op threads (1 is fastest on 2 cores).
    :param env: :class:`~corridorsb3.sim.config.EnvConfig` overrides, e.g. ``{"reward": {"goal": 20.0}}``.
    :param scenario_params: the scenario's dataclass fields.
    :param vec: training vector, ``batched`` (:class:`~corridorsb3.envs.fleet_vec.FleetVecEnv`) or ``supersuit``.
    :param deconfliction: a tactical layer in the training loop (``none``, ``mvp``, ``cbf``; batched only).
    :param deconfliction_penalty: reward cost of the layer's squared correction per step.
    :param warm_start: imitation warm start (:class:`WarmStartConfig`): a teacher
        controller, behaviour cloning and DAgger before PPO, then a decaying imitation term in PPO.
    :param compile: ``torch.compile`` the policy's networks for the run (the same function, fused kernels; a
        minute or so of compiling at the start; needs a C++ compiler). The saved weights are unaffected.
    :param target_kl: SB3's early stop of an update's epochs once the approximate KL to the rollout's policy passes
        1.5 x this (a trust region PPO's clip alone does not keep); ``None``: every epoch runs.
    :param eval_agents: fleet sizes the periodic evaluation flies (and so the sizes ``.best.zip`` is kept on, by
        the mean score over them), e.g. ``[3, 5, 10]``, the sizes a model is judged on; ``None``: the training
        sizes.
    :param eval_score: what ``.best.zip`` is kept on (:data:`EVAL_SCORES`): ``success-conformance``, the mean of
        S + C over the sizes (each 0..100, so it saturates at 200 and cannot see T or I), or ``paper-cells``, the
        Table 1 cells met over the sizes, ties broken by S + C - I (the rule of ``corridorsb3 select``; every
        size needs a Table 1 row of the scenario).
    """

    n_agents: int | list[int]
    n_envs: int
    total_timesteps: int
    policy: str
    policy_kwargs: dict[str, Any]
    learning_rate: float | str
    n_steps: int
    batch_size: int
    n_epochs: int
    gamma: float
    gae_lambda: float
    clip_range: float | str
    ent_coef: float
    vf_coef: float
    max_grad_norm: float
    eval_freq: int
    eval_episodes: int
    checkpoint_minutes: float
    torch_threads: int
    env: dict[str, Any]
    scenario_params: dict[str, Any]
    # Absent from the zips of older versions, so they have defaults.
    vec: str = "batched"
    deconfliction: str = "none"
    deconfliction_penalty: float = 0.0
    warm_start: dict[str, Any] = dataclasses.field(default_factory=dict)
    compile: bool = False
    target_kl: float | None = None
    eval_agents: list[int] | None = None
    eval_score: str = "success-conformance"

    @classmethod
    def from_dict(cls, hyper: Mapping[str, Any]) -> "TrainConfig":
        """A complete mapping (``defaults.yml``, or a model zip's ``hyperparams``), validated.

        :raises ValueError: one line naming the key (:func:`check_hyperparams`).
        """
        hyper = dict(hyper)
        check_hyperparams(hyper)
        values = {}
        for f in dataclasses.fields(cls):
            if f.name not in hyper:
                continue
            v = hyper[f.name]
            if f.type == "int":
                v = int(v)  # YAML's 1e6
            elif f.type == "float":
                v = float(v)
            elif f.type == "dict[str, Any]":
                v = dict(v or {})
            elif f.name == "eval_agents" and v is not None:
                v = [int(n) for n in v]  # YAML's 5.0
            values[f.name] = v
        return cls(**values)

    def merged(self, overrides: Mapping[str, Any] | None) -> "TrainConfig":
        """A copy with ``overrides`` (a partial mapping) on top, validated; mappings merge key by key."""
        if not overrides:
            return self
        _check_keys(overrides)
        check_hyperparams(dict(overrides), partial=True)
        cfg = merge_config(self, overrides)
        check_hyperparams(cfg.to_dict())
        return cfg

    def staged(self, stage: Mapping[str, Any]) -> "TrainConfig":
        """This (resumed) run's configuration with the :data:`STAGED_KEYS` that the next ``stage`` sets (a
        stage's partial config, or a whole one); its other keys are ignored. Mappings merge key by key, but for
        ``scenario_params``, which a stage gives whole: a stage's layout is the layout it names (merged, a stage
        could never drop a key, such as ``layouts``, that an earlier one set)."""
        keep = {k: v for k, v in stage.items() if k in STAGED_KEYS}
        base = self
        if "scenario_params" in keep:
            base = dataclasses.replace(self, scenario_params={})
        return base.merged(keep)

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    @property
    def fleet_sizes(self) -> list[int]:
        """Aircraft in each copy."""
        from ..envs.env import fleet_sizes

        return fleet_sizes(self.n_agents, self.n_envs)

    @property
    def central_critic(self) -> bool:
        return self.policy == "graph" and (self.policy_kwargs or {}).get("critic") == "central"


#: Teachers by name (``train --warm-start NAME``); ``none`` is no warm start.
TEACHERS = ("none", "scripted", "sequencer")


@dataclass(frozen=True)
class WarmStartConfig:
    """The ``warm_start`` mapping of a training config. Step counts are agent-steps.

    :param teacher: the controller imitated (:data:`TEACHERS`); ``none``: PPO from scratch.
    :param demo_steps: agent-steps flown by the teacher for behaviour cloning.
    :param dagger_rounds: rounds of DAgger after it: the learner flies, the teacher labels its states.
    :param dagger_steps: agent-steps flown by the learner per round.
    :param bc_epochs: passes over the (growing) data set after each collection.
    :param bc_batch_size: minibatch of the cloning loss.
    :param bc_learning_rate: Adam's step size for cloning and the value fit.
    :param value_steps: agent-steps flown by the cloned policy to fit the value function to their returns.
    :param value_epochs: passes over those returns, per round.
    :param value_rounds: rounds of the value fit; each recomputes the return targets, which bootstrap from the
        critic at time-outs, with the critic the previous round fitted.
    :param imitation_weight: weight of the imitation term in PPO at the start of the run.
    :param imitation_decay_steps: agent-steps over which that weight decays linearly to
        ``imitation_final_weight`` (counted from the run's start, resumed stages included).
    :param imitation_final_weight: the weight the decay ends at, and then keeps: an anchor to the teacher for the
        rest of the run (0: pure PPO after the decay).
    :param imitation_batches: gradient steps of the imitation term per rollout, on the rollout's own states.
    """

    teacher: str = "none"
    demo_steps: int = 200_000
    dagger_rounds: int = 1
    dagger_steps: int = 100_000
    bc_epochs: int = 8
    bc_batch_size: int = 2048
    bc_learning_rate: float = 1e-3
    value_steps: int = 100_000
    value_epochs: int = 8
    value_rounds: int = 3
    imitation_weight: float = 1.0
    imitation_decay_steps: int = 2_000_000
    imitation_batches: int = 4
    imitation_final_weight: float = 0.0

    @classmethod
    def from_dict(cls, value: Mapping[str, Any] | None) -> "WarmStartConfig":
        """:raises ValueError: one line naming the key ``warm_start.X``."""
        value = dict(value or {})
        if "log_std" in value:
            raise ValueError("warm_start.log_std is gone: the actor's initial log std has one home, "
                             "policy_kwargs.log_std_init, which the warm start keeps (set that instead)")
        names = {f.name: f for f in dataclasses.fields(cls)}
        unknown = sorted(str(k) for k in value if k not in names)
        if unknown:
            raise ValueError(f"unknown hyperparameter warm_start.{unknown[0]}; valid: {', '.join(names)}")
        out = {}
        for key, v in value.items():
            kind = names[key].type
            where = f"warm_start.{key}"
            if kind == "str":
                if v not in TEACHERS:
                    raise ValueError(f"hyperparameter {where} must be one of {', '.join(TEACHERS)}, got {v!r}")
            elif kind == "int":
                if isinstance(v, float) and v.is_integer():
                    v = int(v)
                if isinstance(v, bool) or not isinstance(v, int) or not 0 <= v <= 10**10:
                    raise ValueError(f"hyperparameter {where} must be an integer >= 0, got {v!r}")
            else:
                if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                    raise ValueError(f"hyperparameter {where} must be a finite number, got {v!r}")
                v = float(v)
                if v < 0:
                    raise ValueError(f"hyperparameter {where} must be >= 0, got {v!r}")
            out[key] = v
        cfg = cls(**out)
        if cfg.bc_batch_size < 1:
            raise ValueError("hyperparameter warm_start.bc_batch_size must be >= 1")
        if cfg.value_rounds < 1:
            raise ValueError("hyperparameter warm_start.value_rounds must be >= 1")
        if cfg.imitation_final_weight > cfg.imitation_weight:
            raise ValueError(f"hyperparameter warm_start.imitation_final_weight ({cfg.imitation_final_weight:g}) "
                             f"exceeds warm_start.imitation_weight ({cfg.imitation_weight:g}): the weight decays")
        return cfg

    @property
    def enabled(self) -> bool:
        return self.teacher != "none"

    def weight_at(self, timesteps: int) -> float:
        """The imitation term's weight after ``timesteps`` agent-steps of the run: linear from
        ``imitation_weight`` to ``imitation_final_weight`` at ``imitation_decay_steps``, then that."""
        if not self.enabled:
            return 0.0
        if self.imitation_decay_steps <= 0:
            return self.imitation_final_weight
        left = max(0.0, 1.0 - timesteps / self.imitation_decay_steps)
        return self.imitation_final_weight + (self.imitation_weight - self.imitation_final_weight) * left



def from_model_zip(hyper: Mapping[str, Any]) -> dict[str, Any]:
    """A model zip's recorded ``hyperparams``, in today's keys. Zips before the one home of the initial std
    recorded ``warm_start.log_std``; it was applied when they were trained, and their weights carry it."""
    hyper = dict(hyper)
    if isinstance(hyper.get("warm_start"), dict) and "log_std" in hyper["warm_start"]:
        hyper["warm_start"] = {k: v for k, v in hyper["warm_start"].items() if k != "log_std"}
    return hyper


#: Keys of a hyperparameter file; anything else is rejected, so a typo cannot pass silently.
HYPERPARAM_KEYS = frozenset(f.name for f in dataclasses.fields(TrainConfig))
#: Keys a complete configuration may lack (older model zips).
OPTIONAL_KEYS = ("vec", "deconfliction", "deconfliction_penalty", "warm_start", "compile", "target_kl",
                 "eval_agents", "eval_score")

#: What the periodic evaluation may keep ``.best.zip`` on (:class:`TrainConfig`'s ``eval_score``).
EVAL_SCORES = ("success-conformance", "paper-cells")


#: Keys that may change when a run is resumed (stages of a curriculum); the rest is the resumed run's.
STAGED_KEYS = ("n_agents", "n_envs", "scenario_params", "eval_freq", "eval_episodes", "checkpoint_minutes", "env",
               "ent_coef", "vec", "deconfliction", "deconfliction_penalty", "compile", "target_kl", "eval_agents",
               "eval_score")


#: A YAML file may hold at most this many values once its aliases are expanded (a few "billion laughs" lines
#: would otherwise expand to gigabytes when the config is saved into the model zip).
MAX_CONFIG_NODES = 10_000


def _count_nodes(obj: Any, limit: int) -> int:
    """Values in ``obj`` with every alias expanded, stopping as soon as ``limit`` is passed."""
    count, stack = 0, [obj]
    while stack:
        item = stack.pop()
        count += 1
        if count > limit:
            return count
        if isinstance(item, dict):
            stack.extend(item.keys())
            stack.extend(item.values())
        elif isinstance(item, (list, tuple)):
            stack.extend(item)
    return count


def _number(value: Any, key: str, lo: float, hi: float, lo_open: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ValueError(f"hyperparameter {key} must be a finite number, got {value!r}")
    if value < lo or value > hi or (lo_open and value == lo):
        raise ValueError(f"hyperparameter {key} must be in {'(' if lo_open else '['}{lo:g}, {hi:g}], got {value!r}")
    return float(value)


def _integer(value: Any, key: str, lo: int, hi: int) -> int:
    if isinstance(value, float) and value.is_integer():
        value = int(value)  # YAML's 1e6
    if isinstance(value, bool) or not isinstance(value, int) or not lo <= value <= hi:
        raise ValueError(f"hyperparameter {key} must be an integer in {lo}..{hi:,}, got {value!r}")
    return value


def _schedule_value(value: Any, key: str, hi: float) -> None:
    if isinstance(value, str):
        if not value.startswith("lin_"):
            raise ValueError(f"hyperparameter {key} must be a number or 'lin_<start>', got {value!r}")
        try:
            start = float(value[4:])
        except ValueError:
            raise ValueError(f"hyperparameter {key}: cannot read the start of {value!r}") from None
        _number(start, key, 0.0, hi, lo_open=True)
    else:
        _number(value, key, 0.0, hi, lo_open=True)


def _one_of(value: Any, key: str, choices: tuple[str, ...]) -> None:
    if not isinstance(value, str) or value not in choices:
        raise ValueError(f"{key} must be one of {', '.join(choices)}, got {value!r}")


def _sizes(value: Any, key: str) -> None:
    from ..sim.config import MAX_AGENTS

    if not isinstance(value, list) or not value:
        raise ValueError(f"hyperparameter {key} must be a list of distinct fleet sizes, got {value!r}")
    sizes = [_integer(n, key, 1, MAX_AGENTS) for n in value]
    if len(set(sizes)) != len(sizes):
        raise ValueError(f"hyperparameter {key} must be a list of distinct fleet sizes, got {value!r}")


def _boolean(value: Any, key: str) -> None:
    if not isinstance(value, bool):
        raise ValueError(f"hyperparameter {key} must be true or false, got {value!r}")


def _mapping(value: Any, key: str) -> None:
    if not isinstance(value or {}, dict):
        raise ValueError(f"{key} must be a mapping, got {value!r}")


def _warm_start(value: Any) -> None:
    if not isinstance(value or {}, dict):
        raise ValueError(f"hyperparameter warm_start must be a mapping, got {value!r}")
    WarmStartConfig.from_dict(value)


def _env_overrides(value: Any) -> None:
    from ..sim.config import EnvConfig

    if not isinstance(value or {}, dict):
        raise ValueError(f"hyperparameter env must be a mapping of EnvConfig options, got {value!r}")
    merge_config(EnvConfig(), value or {}).validate()


def check_hyperparams(hyper: dict[str, Any], partial: bool = False) -> None:
    """Every key of a training config is known, of the right type and in range, before anything runs.

    :param partial: check only the keys present (a ``--resume`` stage's config); otherwise all are required.
    :raises ValueError: one line naming the key.
    """
    from ..control.deconfliction import LAYERS
    from .modelio import check_policy_kwargs
    from ..envs.env import fleet_sizes
    from ..envs.vec import BACKENDS

    _check_keys(hyper)
    if not partial:
        missing = sorted(HYPERPARAM_KEYS - set(hyper) - set(OPTIONAL_KEYS))
        if missing:
            raise ValueError(f"missing hyperparameter(s) {', '.join(missing)}")
    h = hyper.get
    checks = {
        "n_envs": lambda v: _integer(v, "n_envs", 1, 4096),
        "total_timesteps": lambda v: _integer(v, "total_timesteps", 1, 10**11),
        "n_steps": lambda v: _integer(v, "n_steps", 1, 1_000_000),
        "batch_size": lambda v: _integer(v, "batch_size", 2, 10_000_000),
        "n_epochs": lambda v: _integer(v, "n_epochs", 1, 1000),
        "eval_freq": lambda v: _integer(v, "eval_freq", 1, 10**11),
        "eval_episodes": lambda v: _integer(v, "eval_episodes", 1, 10_000),
        "torch_threads": lambda v: _integer(v, "torch_threads", 1, 256),
        "gamma": lambda v: _number(v, "gamma", 0.0, 1.0, lo_open=True),
        "gae_lambda": lambda v: _number(v, "gae_lambda", 0.0, 1.0),
        "ent_coef": lambda v: _number(v, "ent_coef", 0.0, 100.0),
        "vf_coef": lambda v: _number(v, "vf_coef", 0.0, 100.0),
        "max_grad_norm": lambda v: _number(v, "max_grad_norm", 0.0, 1e6, lo_open=True),
        "checkpoint_minutes": lambda v: _number(v, "checkpoint_minutes", 0.0, 1e6, lo_open=True),
        "learning_rate": lambda v: _schedule_value(v, "learning_rate", 1.0),
        "clip_range": lambda v: _schedule_value(v, "clip_range", 10.0),
        "n_agents": lambda v: fleet_sizes(v, len(v) if isinstance(v, list) else 1),
        "vec": lambda v: _one_of(v, "vec", BACKENDS),
        "deconfliction": lambda v: _one_of(v, "deconfliction", LAYERS),
        "deconfliction_penalty": lambda v: _number(v, "deconfliction_penalty", 0.0, 1e6),
        "env": lambda v: _env_overrides(v),
        "scenario_params": lambda v: _mapping(v, "scenario_params"),
        "warm_start": lambda v: _warm_start(v),
        "compile": lambda v: _boolean(v, "compile"),
        "target_kl": lambda v: None if v is None else _number(v, "target_kl", 0.0, 100.0, lo_open=True),
        "eval_agents": lambda v: None if v is None else _sizes(v, "eval_agents"),
        "eval_score": lambda v: _one_of(v, "eval_score", EVAL_SCORES),
    }
    for key, check in checks.items():
        if key in hyper:
            check(hyper[key])
    if "policy" in hyper or "policy_kwargs" in hyper:
        check_policy_kwargs(h("policy", "graph"), h("policy_kwargs"))
    if not partial:
        sizes = fleet_sizes(hyper["n_agents"], _integer(hyper["n_envs"], "n_envs", 1, 4096))
        rollout = sum(sizes) * int(hyper["n_steps"])
        if int(hyper["batch_size"]) > rollout:
            raise ValueError(f"hyperparameter batch_size ({hyper['batch_size']}) exceeds the rollout of "
                             f"{rollout} agent-steps (n_envs x n_agents x n_steps)")


def read_yaml_mapping(path: str | os.PathLike, what: str) -> tuple[dict[str, Any], str]:
    """A YAML file that must hold a mapping, read with ``yaml.safe_load``, with its alias expansion bounded
    (:data:`MAX_CONFIG_NODES`); returns the mapping and the file's text. Errors are one line naming ``what``."""
    try:
        text = Path(path).read_text()
    except OSError as exc:
        raise ValueError(f"cannot read {what} {path}: {exc.strerror or exc}") from None
    try:
        doc = yaml.safe_load(text) or {}
    except yaml.YAMLError as exc:
        raise ValueError(f"{what} {path} is not valid YAML: {str(exc).splitlines()[0]}") from None
    if not isinstance(doc, dict):
        raise ValueError(f"{what} {path} must be a mapping")
    if _count_nodes(doc, MAX_CONFIG_NODES) > MAX_CONFIG_NODES:
        raise ValueError(f"{what} {path} expands to more than {MAX_CONFIG_NODES:,} values (YAML aliases?)")
    return doc, text


#: How many ``base:`` files a config may stand on, one on another.
MAX_CONFIG_BASES = 8


def read_with_bases(path: str | os.PathLike, _within: tuple[Path, ...] = ()) -> dict[str, Any]:
    """A YAML mapping with its ``base:`` chain merged under it (mappings key by key, anything else replaced; a
    list such as a recipe's ``stages`` is the top file's where it has one), unchecked.

    :raises ValueError: one line naming the file (unreadable, not a mapping, a cycle, too many bases).
    """
    doc, _ = read_yaml_mapping(path, "config")
    if "base" in doc:
        base = doc.pop("base")
        if not isinstance(base, str) or not base.strip():
            raise ValueError(f"config {path}: base must be the path of another config, got {base!r}")
        target = (Path(path).parent / base).resolve()
        chain = _within + (Path(path).resolve(),)
        if target in chain:
            raise ValueError(f"config {path}: base {base} is a config that stands on this one (a cycle)")
        if len(chain) > MAX_CONFIG_BASES:
            raise ValueError(f"config {path}: more than {MAX_CONFIG_BASES} bases, one on another")
        doc = deep_merge(read_with_bases(target, chain), doc)
    return doc


def read_config(config_path: str | os.PathLike) -> dict[str, Any]:
    """A user's YAML hyperparameter file, read with ``yaml.safe_load`` and checked: unknown keys, types and
    ranges of the keys it sets, and alias expansion (:data:`MAX_CONFIG_NODES`).

    ``base: OTHER.yaml`` (a path relative to this file's folder) reads that file first and puts this one on top,
    mappings merged key by key, as a user's config goes on the defaults: a recipe that changes one key of another
    is that key and its base, not a copy. A recipe's ``stages`` belong to ``corridorsb3.learn.recipe``.
    """
    extra = read_with_bases(config_path)
    if "stages" in extra:
        raise ValueError(f"config {config_path}: stages belong to a new run's recipe (train --recipe), not to "
                         "a resumed run's staged keys")
    try:
        check_hyperparams(extra, partial=True)
    except ValueError as exc:
        raise ValueError(f"config {config_path}: {exc}") from None
    return extra


def _check_keys(hyper: dict) -> None:
    unknown = {str(k) for k in hyper} - HYPERPARAM_KEYS
    if unknown:
        raise ValueError(f"unknown hyperparameter(s) {', '.join(sorted(unknown))}; "
                         f"valid: {', '.join(sorted(HYPERPARAM_KEYS))}")


def load_config(scenario: str, config_path: str | os.PathLike | None = None) -> "TrainConfig":
    """The packaged defaults (``corridorsb3/learn/hyperparams/defaults.yml``), then ``scenario``'s own changes
    (:meth:`Scenario.default_hyperparams`), then the YAML file ``config_path``, read with ``yaml.safe_load``."""
    from ..sim.registry import load_class

    pkg = resources.files("corridorsb3.learn") / "hyperparams"
    cfg = TrainConfig.from_dict(yaml.safe_load((pkg / "defaults.yml").read_text()))
    cfg = cfg.merged(load_class(scenario).default_hyperparams())
    if config_path is not None:
        cfg = cfg.merged(read_config(config_path))
    return cfg


def load_hyperparams(scenario: str, config_path: str | os.PathLike | None = None) -> dict[str, Any]:
    """:func:`load_config` as a plain mapping (what a model zip records as ``hyperparams``)."""
    return load_config(scenario, config_path).to_dict()


def schedule(value: Any) -> float | Callable[[float], float]:
    """``"lin_X"``: linear from X at the start to 0 at the end (SB3 passes progress remaining, 1 -> 0)."""
    if isinstance(value, str):
        if not value.startswith("lin_"):
            raise ValueError(f"schedule {value!r} must be a number or 'lin_<start>'")
        from stable_baselines3.common.utils import LinearSchedule

        # SB3's own linear schedule (get_linear_fn's successor), from the start to 0 over the whole run.
        return LinearSchedule(float(value[4:]), 0.0, 1.0)
    return float(value)


