"""A model zip's card: the one typed description of a trained policy, written as the zip's ``corridorsb3.json``.

A :class:`ModelCard` is the policy's :class:`~corridorsb3.learn.architecture.Architecture` with the record of its run:
where it trained (scenario, env, scenario parameters, a network file's text, a generator's parameters), its training
config (:class:`~corridorsb3.learn.train_config.TrainConfig`, with its warm start), how far it got and how it scored.
Training builds it once and sets the parts a run changes through its ``with_`` methods; :meth:`ModelCard.from_json`
reads any zip this package wrote, migrating what older versions recorded, and checks every field's type and range
with the one validator (:mod:`corridorsb3.sim.fields`). Reading a card imports no torch.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any, ClassVar, Mapping

from ..sim.fields import field, parse, to_json
from .architecture import Architecture
from .train_config import MAX_STEPS, TrainConfig, check_env_overrides, check_fleet_sizes

META_ENTRY = "corridorsb3.json"
#: The layout of :data:`META_ENTRY`; a zip of another is refused.
META_FORMAT = 1


def _format(value: Any, name: str) -> int:
    if value != META_FORMAT:
        raise ValueError(f"unsupported corridorsb3 model format {value!r}")
    return value


def _real(value: Any, name: str) -> float | None:
    """A score as evaluations record it: any real number, NaN included, or ``None``."""
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"{name} must be a number, got {value!r}")
    return float(value)


@dataclass(frozen=True)
class GeneratorRecord:
    """What a model trained on random networks drew them with: every parameter (defaults included, so that another
    version's defaults cannot change what it flies) and the generator's version."""

    NOUN: ClassVar[str] = "field"

    version: int
    params: dict[str, Any]


@dataclass(frozen=True)
class NetworkRecord:
    """A network file a model trained on: its content and sha256, byte for byte."""

    NOUN: ClassVar[str] = "field"

    sha256: str
    text: str
    name: str = ""


@dataclass(frozen=True, kw_only=True)
class ModelCard(Architecture):
    """Everything a model zip says about its policy (the JSON keys are the field names).

    :param format: :data:`META_FORMAT`.
    :param scenario: the scenario it trained on: a name, or a network file's path.
    :param n_agents: its training fleet size, or the list of them.
    :param env: the :class:`~corridorsb3.sim.config.EnvConfig` overrides it trained with, settings and aircraft
        presets resolved to their fields (:func:`~corridorsb3.sim.config.resolved_env`).
    :param scenario_params: its scenario's parameters.
    :param hyperparams: its training config (absent from hand-made descriptions).
    :param seed: the run's seed.
    :param total_timesteps: the run's target agent-steps; ``timesteps`` those learned from; ``wall_time_s`` the run's
        wall time, all stages.
    :param package_version: the corridorsb3 that trained it; ``saved``: when (ISO 8601).
    :param aircraft_preset: the preset of its aircraft limits; ``setting``: the setting it trained in.
    :param generator: a random-network model's draw (:class:`GeneratorRecord`).
    :param network: a network file's record (:class:`NetworkRecord`).
    :param recipe: the staged recipe it belongs to (:meth:`~corridorsb3.learn.recipe.Recipe.record`).
    :param warm_start_record: what the warm start measured (:func:`~corridorsb3.learn.imitation.warm_start`).
    :param imitation_weight: the imitation term's weight when it was saved.
    :param best_eval_score: the run's best periodic evaluation score so far; a ``.best.zip`` also has its
        ``eval`` (the first size's metrics), ``eval_score`` and ``eval_by_size``.
    """

    NOUN: ClassVar[str] = "field"

    format: int = field(check=_format)
    scenario: str = field()
    n_agents: int | list[int] = field(3, check=check_fleet_sizes)
    env: dict[str, Any] = field(default_factory=dict, check=check_env_overrides)
    scenario_params: dict[str, Any] = field(default_factory=dict)
    hyperparams: TrainConfig | None = None
    seed: int = 0
    total_timesteps: int | None = field(None, lo=1, hi=MAX_STEPS)
    timesteps: int = field(0, lo=0, hi=MAX_STEPS)
    wall_time_s: float = field(0.0, lo=0.0, hi=1e9)
    package_version: str = ""
    saved: str | None = None
    aircraft_preset: str | None = None
    setting: str | None = None
    generator: GeneratorRecord | None = None
    network: NetworkRecord | None = None
    recipe: dict[str, Any] | None = None
    warm_start_record: dict[str, Any] | None = None
    imitation_weight: float | None = field(None, lo=0.0)
    best_eval_score: float | None = field(None, convert=_real)
    eval: dict[str, Any] | None = None
    eval_score: float | None = field(None, convert=_real)
    eval_by_size: dict[str, Any] | None = None

    @classmethod
    def from_json(cls, data: Any) -> "ModelCard":
        """The card of a zip's JSON entry, of this version or an older one, checked.

        :raises ValueError: one line naming the field.
        """
        if not isinstance(data, Mapping):
            raise ValueError(f"{META_ENTRY} must hold a JSON object, got {type(data).__name__}")
        return parse(cls, _migrated(data))

    def to_json(self) -> dict[str, Any]:
        """The JSON entry (fields without a value left out); :meth:`from_json` reads it back."""
        return {k: v for k, v in to_json(self).items() if v is not None}

    @property
    def env_spec(self):
        """The :class:`~corridorsb3.envs.spec.EnvSpec` it trained with (see
        :func:`~corridorsb3.learn.modelio.model_env` for where it flies)."""
        from ..envs.spec import EnvSpec

        return EnvSpec(self.scenario_params, self.env)

    def with_recipe(self, record: Mapping[str, Any] | None) -> "ModelCard":
        return dataclasses.replace(self, recipe=None if record is None else dict(record))

    def with_warm_start_record(self, record: Mapping[str, Any] | None) -> "ModelCard":
        return dataclasses.replace(self, warm_start_record=None if record is None else dict(record))

    def with_imitation_weight(self, weight: float) -> "ModelCard":
        return dataclasses.replace(self, imitation_weight=float(weight))

    def saved_at(self, timesteps: int, wall_time_s: float, saved: str, best_eval_score: float | None = None,
                 evaluation: Mapping[str, Any] | None = None) -> "ModelCard":
        """The card as a save writes it: how far the run got, when, and its best score so far; ``evaluation``, a
        ``.best.zip``'s: ``eval``, ``eval_score`` and ``eval_by_size``."""
        extra = {} if evaluation is None else {k: evaluation[k] for k in ("eval", "eval_score", "eval_by_size")}
        return dataclasses.replace(self, timesteps=int(timesteps), wall_time_s=float(wall_time_s), saved=saved,
                                   best_eval_score=best_eval_score, **extra)


def _migrated(data: Mapping[str, Any]) -> dict[str, Any]:
    """A JSON entry of an older version in this version's keys.

    Descriptions written by hand (tests, tools) may give ``env``, ``scenario_params`` and ``hyperparams`` as null or
    empty. Zips before the one home of the initial std recorded ``warm_start.log_std``; it was applied when they
    were trained, and their weights carry it.
    """
    out = dict(data)
    for key in ("env", "scenario_params", "hyperparams"):
        if key in out and not out[key]:
            del out[key]
    hyper = out.get("hyperparams")
    if isinstance(hyper, Mapping) and isinstance(hyper.get("warm_start"), Mapping) and "log_std" in hyper["warm_start"]:
        out["hyperparams"] = {**hyper, "warm_start": {k: v for k, v in hyper["warm_start"].items() if k != "log_std"}}
    return out
