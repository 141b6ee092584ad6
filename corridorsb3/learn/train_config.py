"""The training configuration: one typed :class:`TrainConfig` (with its :class:`WarmStartConfig` and
:class:`~corridorsb3.learn.architecture.PolicyKwargs`), and reading it from YAML.

Values live in one place, ``corridorsb3/learn/hyperparams/defaults.yml``; a scenario changes some of them through its
``default_hyperparams()`` hook and a user's ``--config`` file comes on top. Every key's type and bounds sit beside
its field, checked by the one validator (:mod:`corridorsb3.sim.fields`) that also merges the environment's
configuration (:func:`~corridorsb3.sim.config.merge_config`).
"""

from __future__ import annotations

import dataclasses
import os
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any, Callable, ClassVar, Mapping

import yaml

from ..sim import fields
from ..sim.config import merge_config
from ..sim.fields import deep_merge, field
from .architecture import POLICIES, PolicyKwargs

#: Teachers by name (``train --warm-start NAME``); ``none`` is no warm start.
TEACHERS = ("none", "scripted", "sequencer")
#: What the periodic evaluation may keep ``.best.zip`` on (:class:`TrainConfig`'s ``eval_score``).
EVAL_SCORES = ("success-conformance", "paper-cells")
#: The training vectors (:data:`corridorsb3.envs.vec.BACKENDS`, named here so that reading a config imports no
#: SuperSuit).
VEC_BACKENDS = ("batched", "supersuit")
#: An agent-step count no run reaches.
MAX_STEPS = 10**11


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

    NOUN: ClassVar[str] = "hyperparameter"
    RETIRED: ClassVar[dict[str, str]] = {
        "log_std": "the actor's initial log std has one home, policy_kwargs.log_std_init, which the warm start "
                   "keeps (set that instead)"}

    teacher: str = field("none", choices=TEACHERS)
    demo_steps: int = field(200_000, lo=0, hi=10**10)
    dagger_rounds: int = field(1, lo=0, hi=10**10)
    dagger_steps: int = field(100_000, lo=0, hi=10**10)
    bc_epochs: int = field(8, lo=0, hi=10**10)
    bc_batch_size: int = field(2048, lo=1, hi=10**10)
    bc_learning_rate: float = field(1e-3, lo=0.0)
    value_steps: int = field(100_000, lo=0, hi=10**10)
    value_epochs: int = field(8, lo=0, hi=10**10)
    value_rounds: int = field(3, lo=1, hi=10**10)
    imitation_weight: float = field(1.0, lo=0.0)
    imitation_decay_steps: int = field(2_000_000, lo=0, hi=10**10)
    imitation_batches: int = field(4, lo=0, hi=10**10)
    imitation_final_weight: float = field(0.0, lo=0.0)

    @classmethod
    def from_dict(cls, value: Mapping[str, Any] | None) -> "WarmStartConfig":
        """:raises ValueError: one line naming the key ``warm_start.X``."""
        return fields.parse(cls, dict(value or {}), "warm_start.")

    def validate(self) -> None:
        fields.check_bounds(self, "warm_start.")
        if self.imitation_final_weight > self.imitation_weight:
            raise ValueError(f"hyperparameter warm_start.imitation_final_weight ({self.imitation_final_weight:g}) "
                             f"exceeds warm_start.imitation_weight ({self.imitation_weight:g}): the weight decays")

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


def check_fleet_sizes(value: Any, name: str) -> Any:
    """A field check: ``n_agents`` is a fleet size or a list of them."""
    from ..envs.env import fleet_sizes

    fleet_sizes(value, len(value) if isinstance(value, list) else 1)
    return [int(n) for n in value] if isinstance(value, list) else int(value)


def _sizes(value: Any, name: str) -> list[int]:
    from ..envs.env import check_n_agents

    bad = ValueError(f"{name} must be a list of distinct fleet sizes, got {value!r}")
    if not value or len(set(value)) != len(value):
        raise bad
    for n in value:
        try:
            check_n_agents(n)
        except ValueError:
            raise bad from None
    return [int(n) for n in value]


def _schedule(hi: float) -> Callable[[Any, str], Any]:
    """A number in ``(0, hi]``, or ``"lin_X"`` with X in it (:func:`schedule`)."""
    def check(value: Any, name: str) -> Any:
        start = value
        if isinstance(value, str):
            if not value.startswith("lin_"):
                raise ValueError(f"{name} must be a number or 'lin_<start>', got {value!r}")
            try:
                start = float(value[4:])
            except ValueError:
                raise ValueError(f"{name}: cannot read the start of {value!r}") from None
        if not 0.0 < start <= hi:   # NaN fails too
            raise ValueError(f"{name} must be in (0, {hi:g}], got {value!r}")
        return value
    return check


def check_env_overrides(value: Any, name: str) -> Any:
    """A field check: ``env`` is a mapping of :class:`~corridorsb3.sim.config.EnvConfig` overrides that validates."""
    from ..sim.config import EnvConfig

    merge_config(EnvConfig(), value).validate()
    return value


def _layers() -> tuple[str, ...]:
    from ..control.deconfliction import LAYERS

    return LAYERS


def _init_from(value: Any, name: str) -> Any:
    """A field check: ``init_from`` is the path of a model zip, or ``None``."""
    if value is not None and (not isinstance(value, str) or not value.endswith(".zip")):
        raise ValueError(f"hyperparameter {name} must be the path of a model zip, got {value!r}")
    return value


@dataclass(frozen=True)
class TrainConfig:
    """Every hyperparameter of a training run (CleanRL's ``Args`` is the model), each with its bounds; the values
    are in ``defaults.yml``. Timestep counts are agent-steps (one aircraft, one step).

    :param n_agents: aircraft per episode, or a list of sizes taken by the copies in turn (mixed densities).
    :param n_envs: episode copies; the vector has ``sum of sizes`` sub-envs, one per aircraft.
    :param total_timesteps: agent-steps of the run.
    :param policy: ``graph`` (:class:`~corridorsb3.learn.features.GraphAttentionExtractor`) or ``mlp``.
    :param policy_kwargs: :class:`~corridorsb3.learn.architecture.PolicyKwargs`: ``embed_dim``, ``n_heads``,
        ``net_arch``, ``log_std_init``, ``critic`` (``local``, ``separate`` or ``central``:
        :class:`~corridorsb3.learn.features.CentralCriticPolicy`).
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
    :param init_from: a model zip whose weights a fresh run starts from (:mod:`corridorsb3.learn.transfer`): the
        same architecture, any observation layout (``env.observation.layout``), the columns of the features both
        layouts have kept by name; ``None``: random weights. A warm start, if any, then runs from there.
    """

    NOUN: ClassVar[str] = "hyperparameter"

    n_agents: int | list[int] = field(check=check_fleet_sizes)
    n_envs: int = field(lo=1, hi=4096)
    total_timesteps: int = field(lo=1, hi=MAX_STEPS)
    policy: str = field(choices=POLICIES)
    policy_kwargs: PolicyKwargs = field()
    learning_rate: float | str = field(check=_schedule(1.0))
    n_steps: int = field(lo=1, hi=1_000_000)
    batch_size: int = field(lo=2, hi=10_000_000)
    n_epochs: int = field(lo=1, hi=1000)
    gamma: float = field(lo=0.0, lo_open=True, hi=1.0)
    gae_lambda: float = field(lo=0.0, hi=1.0)
    clip_range: float | str = field(check=_schedule(10.0))
    ent_coef: float = field(lo=0.0, hi=100.0)
    vf_coef: float = field(lo=0.0, hi=100.0)
    max_grad_norm: float = field(lo=0.0, lo_open=True, hi=1e6)
    eval_freq: int = field(lo=1, hi=MAX_STEPS)
    eval_episodes: int = field(lo=1, hi=10_000)
    checkpoint_minutes: float = field(lo=0.0, lo_open=True, hi=1e6)
    torch_threads: int = field(lo=1, hi=256)
    env: dict[str, Any] = field(check=check_env_overrides)
    scenario_params: dict[str, Any] = field()
    # The keys from here on are absent from the zips of older versions: their defaults stand in.
    vec: str = field("batched", choices=VEC_BACKENDS)
    deconfliction: str = field("none", choices=_layers)
    deconfliction_penalty: float = field(0.0, lo=0.0, hi=1e6)
    warm_start: WarmStartConfig = field(default_factory=WarmStartConfig)
    compile: bool = field(False)
    target_kl: float | None = field(None, lo=0.0, lo_open=True, hi=100.0)
    eval_agents: list[int] | None = field(None, check=_sizes)
    eval_score: str = field("success-conformance", choices=EVAL_SCORES)
    init_from: str | None = field(None, check=_init_from)

    @classmethod
    def from_dict(cls, hyper: Mapping[str, Any]) -> "TrainConfig":
        """A complete mapping (``defaults.yml``, or a model zip's ``hyperparams``), validated.

        :raises ValueError: one line naming the key.
        """
        return fields.parse(cls, hyper)

    @classmethod
    def check_overrides(cls, overrides: Mapping[str, Any]) -> None:
        """The keys a partial mapping sets (a config file's, a stage's) are hyperparameters, of their types and in
        range; nothing is required.

        :raises ValueError: one line naming the key.
        """
        fields.check(cls, overrides)

    def validate(self) -> None:
        """What no single key decides: the fleet sizes fit the copies, a minibatch fits the rollout, the warm
        start's weights decay, the attention's heads divide its width.

        :raises ValueError: one line naming the keys.
        """
        fields.check_bounds(self)
        rollout = sum(self.fleet_sizes) * self.n_steps
        if self.batch_size > rollout:
            raise ValueError(f"hyperparameter batch_size ({self.batch_size}) exceeds the rollout of {rollout} "
                             "agent-steps (n_envs x n_agents x n_steps)")
        self.warm_start.validate()
        self.policy_kwargs.validate()

    def merged(self, overrides: Mapping[str, Any] | None) -> "TrainConfig":
        """A copy with ``overrides`` (a partial mapping) on top, validated; mappings merge key by key."""
        if not overrides:
            return self
        cfg = fields.merge(self, overrides)
        cfg.validate()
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
        return fields.to_json(self)

    @property
    def fleet_sizes(self) -> list[int]:
        """Aircraft in each copy."""
        from ..envs.env import fleet_sizes

        return fleet_sizes(self.n_agents, self.n_envs)

    @property
    def central_critic(self) -> bool:
        return self.policy == "graph" and self.policy_kwargs.critic == "central"

    @property
    def env_spec(self):
        """The run's :class:`~corridorsb3.envs.spec.EnvSpec`: its scenario parameters and env overrides."""
        from ..envs.spec import EnvSpec

        return EnvSpec(self.scenario_params, self.env)


#: Keys of a hyperparameter file; anything else is rejected, so a typo cannot pass silently.
HYPERPARAM_KEYS = frozenset(f.name for f in dataclasses.fields(TrainConfig))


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
        TrainConfig.check_overrides(extra)
    except ValueError as exc:
        raise ValueError(f"config {config_path}: {exc}") from None
    return extra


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


