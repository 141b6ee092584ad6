"""Training recipes: a scenario's default recipe (rl-baselines3-zoo's per-env hyperparameters) and staged curricula.

A recipe is a YAML file of :class:`~corridorsb3.learn.train_config.TrainConfig` keys, optionally on a ``base:`` file,
with an optional ``stages:`` list. Each stage is a ``share`` of the budget (agent-steps, and ``--max-minutes`` when
one is given) and the :data:`~corridorsb3.learn.train_config.STAGED_KEYS` it sets. One ``corridorsb3 train`` runs the
stages in order, each resumed from the one before; the learning-rate and imitation schedules span the whole recipe,
so a staged run anneals once, as an unstaged one does.

A scenario names its default recipe per setting with :meth:`~corridorsb3.sim.scenario.Scenario.default_recipe`; a
plugin ships its own beside its module.
"""

from __future__ import annotations

import copy
import dataclasses
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Mapping

import yaml

from .train_config import STAGED_KEYS, TrainConfig, load_config, read_with_bases

#: ``--recipe`` names that are not files: no recipe (the packaged defaults alone, no warm start), or the scenario's.
BARE, DEFAULT = "none", "default"


@dataclass(frozen=True)
class Stage:
    """One stage of a recipe.

    :param name: a label for the log and the stage's zip (``stage1``, ... by default).
    :param share: this stage's share of the budget, > 0 (shares are normalised over the stages).
    :param overrides: the staged keys it sets, on top of the recipe and of the stages before it.
    """

    name: str
    share: float
    overrides: dict[str, Any]


@dataclass(frozen=True)
class Recipe:
    """A resolved recipe: where it comes from, its hyperparameter overrides (bases merged) and its stages.

    :param label: how the log names it (a file, or ``defaults``).
    :param path: the file, ``None`` for the packaged defaults alone.
    :param overrides: keys on top of the packaged defaults and the scenario's hook.
    :param stages: empty for a one-stage run.
    """

    label: str
    path: Path | None
    overrides: dict[str, Any]
    stages: tuple[Stage, ...] = ()

    @classmethod
    def read(cls, path: str | os.PathLike, label: str | None = None) -> "Recipe":
        """:raises ValueError: one line naming the file and the key."""
        doc = read_with_bases(path)
        raw_stages = doc.pop("stages", None)
        try:
            TrainConfig.check_overrides(doc)
        except ValueError as exc:
            raise ValueError(f"recipe {path}: {exc}") from None
        return cls(label or str(path), Path(path), doc, _stages(raw_stages, path))

    def config(self, scenario: str, flags: Mapping[str, Any] | None = None) -> TrainConfig:
        """The first stage's configuration: the packaged defaults, the scenario's hook, this recipe, the first stage's
        keys, then the command line's ``flags``."""
        cfg = load_config(scenario).merged(self.overrides)
        if self.stages:
            cfg = cfg.merged(self.stages[0].overrides)
        return cfg.merged(dict(flags or {}))

    def stage_configs(self, scenario: str, flags: Mapping[str, Any] | None = None) -> list[TrainConfig]:
        """Each stage's configuration, as its run will have it: the first :meth:`config`, each later one the stage
        before with its staged keys (:meth:`TrainConfig.staged`) and the command line's staged ``flags``."""
        flags = dict(flags or {})
        cfgs = [self.config(scenario, flags)]
        for k, stage in enumerate(self.stages[1:], 2):
            try:
                cfgs.append(cfgs[-1].staged({**stage.overrides,
                                             **{key: v for key, v in flags.items() if key in STAGED_KEYS}}))
            except ValueError as exc:
                raise ValueError(f"recipe {self.label}: stage {k} ({stage.name}): {exc}") from None
        return cfgs

    def check(self, scenario: str, flags: Mapping[str, Any] | None, total: int, max_minutes: float | None) -> None:
        """Every stage's configuration complete and in range, its fleets and evaluation sizes flyable, and every
        stage's end after the one before, before the first stage writes anything.

        :raises ValueError: one line naming the stage.
        """
        from ..envs.env import make_fleet

        ends = self.bounds(total, max_minutes)
        for k, (stage, cfg) in enumerate(zip(self.stages, self.stage_configs(scenario, flags))):
            where = f"recipe {self.label}: stage {k + 1} ({stage.name})"
            try:
                cfg.validate()
                for n in sorted(set(cfg.fleet_sizes) | set(cfg.eval_agents or [])):
                    make_fleet(scenario, n_agents=n, n_envs=1, **cfg.env_spec.kwargs())
            except ValueError as exc:
                raise ValueError(f"{where}: {exc}") from None
            before = ends[k - 1][0] if k else 0
            if ends[k][0] <= before:
                raise ValueError(f"{where} ends at {ends[k][0]:,} agent-steps, not after the stage before "
                                 f"({before:,}): its share is too small for a budget of {total:,}")

    def bounds(self, total: int, max_minutes: float | None) -> list[tuple[int, float | None]]:
        """Where each stage ends: ``(agent-steps, minutes or None)``, cumulative, the last at the whole budget."""
        shares = [s.share for s in self.stages] or [1.0]
        whole, acc, out = sum(shares), 0.0, []
        for k, share in enumerate(shares):
            acc += share
            last = k == len(shares) - 1
            steps = total if last else int(round(total * acc / whole))
            minutes = None if max_minutes is None else (max_minutes if last else max_minutes * acc / whole)
            out.append((steps, minutes))
        return out

    def record(self, stage: int, total: int, max_minutes: float | None) -> dict[str, Any]:
        """What a model zip keeps of its recipe: enough for ``--resume`` to continue inside the stage list."""
        return {"label": self.label, "overrides": copy.deepcopy(self.overrides),
                "stages": [dataclasses.asdict(s) for s in self.stages], "stage": stage, "total_timesteps": total,
                "max_minutes": max_minutes}

    @classmethod
    def from_record(cls, record: Mapping[str, Any]) -> "Recipe":
        stages = tuple(Stage(str(s["name"]), float(s["share"]), dict(s["overrides"])) for s in record["stages"])
        return cls(str(record["label"]), None, dict(record["overrides"]), stages)

    def describe(self, scenario: str, flags: Mapping[str, Any] | None = None, total: int | None = None,
                 max_minutes: float | None = None) -> str:
        """The resolved recipe as YAML: every key of the first stage's configuration, then the stages and where
        they end (what ``corridorsb3 train --show-recipe`` prints)."""
        cfg = self.config(scenario, flags)
        total = int(total or cfg.total_timesteps)
        head = [f"# recipe: {self.label}", f"# scenario: {scenario}",
                f"# budget: {total:,} agent-steps" + (f", {max_minutes:g} minutes" if max_minutes else "")]
        body = yaml.safe_dump(cfg.to_dict(), sort_keys=True, default_flow_style=None, width=110)
        text = "\n".join(head) + "\n" + body
        if self.stages:
            text += "stages:\n"
            for stage, (steps, minutes) in zip(self.stages, self.bounds(total, max_minutes)):
                end = f"to {steps:,} agent-steps" + (f" or {minutes:.1f} min" if minutes is not None else "")
                item = yaml.safe_dump([{"name": stage.name, "share": stage.share, **stage.overrides}],
                                      sort_keys=False, default_flow_style=None, width=110)
                text += f"# {stage.name} ends {end}\n" + "".join(f"  {line}\n" for line in item.splitlines())
        return text


def _stages(raw: Any, path: Any) -> tuple[Stage, ...]:
    if raw is None:
        return ()
    if not isinstance(raw, list) or not raw:
        raise ValueError(f"recipe {path}: stages must be a non-empty list of mappings, got {raw!r}")
    out, names = [], set()
    for k, item in enumerate(raw, 1):
        where = f"recipe {path}: stage {k}"
        if not isinstance(item, dict):
            raise ValueError(f"{where} must be a mapping, got {item!r}")
        item = dict(item)
        share = item.pop("share", None)
        if isinstance(share, bool) or not isinstance(share, (int, float)) or not math.isfinite(share) or share <= 0:
            raise ValueError(f"{where}: share must be a number > 0, got {share!r}")
        name = item.pop("name", f"stage{k}")
        if not isinstance(name, str) or not name.replace("-", "").replace("_", "").isalnum() or name in names:
            raise ValueError(f"{where}: name must be a distinct word of letters, digits, - or _, got {name!r}")
        names.add(name)
        fixed = sorted(set(item) - set(STAGED_KEYS))
        if fixed:
            raise ValueError(f"{where} sets {', '.join(map(str, fixed))}; a stage may set only "
                             f"{', '.join(STAGED_KEYS)} (and share, name)")
        try:
            TrainConfig.check_overrides(item)
        except ValueError as exc:
            raise ValueError(f"{where}: {exc}") from None
        out.append(Stage(name, float(share), item))
    return tuple(out)


def default_recipe(scenario: str, setting: str | None = None) -> Recipe:
    """The recipe ``corridorsb3 train --scenario S`` runs: the scenario's own for ``setting`` (default ``paper``),
    else the packaged defaults alone."""
    from ..sim.registry import load_class

    cls = load_class(scenario)
    setting = setting or "paper"
    path = cls.default_recipe(setting)
    if path is None:
        return Recipe(f"none (the scenario has no recipe for setting {setting}: the packaged defaults)", None, {})
    if not Path(path).is_file():
        raise ValueError(f"scenario {scenario!r} names recipe {path} for setting {setting}, which does not exist")
    name = cls.name or scenario
    return Recipe.read(path, label=f"{Path(path).name} (the default of {name}, setting {setting})")


def resolve_recipe(scenario: str, recipe: str | None, setting: str | None = None) -> Recipe:
    """``--recipe`` as given: ``None`` or ``default`` (the scenario's), ``none`` (the packaged defaults alone), or a
    file."""
    if recipe is None or recipe == DEFAULT:
        return default_recipe(scenario, setting)
    if recipe == BARE:
        return Recipe("none (the packaged defaults)", None, {})
    return Recipe.read(recipe)


def stage_path(out: Path, recipe: Recipe, index: int) -> Path:
    """Where stage ``index`` writes its zip: ``out`` for the last, ``out.NAME.zip`` before it."""
    from .callbacks import sibling

    return out if index == len(recipe.stages) - 1 or not recipe.stages else sibling(out, recipe.stages[index].name)


def run_recipe(scenario: str, recipe: Recipe, out: str | os.PathLike, seed: int = 0,
               flags: Mapping[str, Any] | None = None, total_timesteps: int | None = None,
               max_minutes: float | None = None, resume: str | os.PathLike | None = None,
               tensorboard: str | os.PathLike | None = None, progress: bool = True,
               log: Callable[[str], None] = print) -> list:
    """Train a staged ``recipe`` on ``scenario``: one :func:`~corridorsb3.learn.training.train` per stage, each
    resumed from the stage before and stopping at its share of the budget (:meth:`Recipe.bounds`). ``resume``, a
    stage's zip or checkpoint (which records the recipe and the budget), continues the run inside its list. A stage
    whose minutes the stages before it spent is skipped (said in the log); where the last is, the zip it would
    have continued from is copied to ``out``. Returns each stage's
    :class:`~corridorsb3.learn.training.TrainResult`, in order; an interrupted stage's is the last.

    :raises ValueError: on bad input, before the first stage writes anything.
    """
    import shutil

    from ..fileio import atomic_path
    from .modelio import read_card
    from .training import train

    out = Path(out)
    flags = dict(flags or {})
    first, source = 0, None
    if resume is not None:
        recipe, first, total_timesteps, max_minutes = resume_point(resume, total_timesteps, max_minutes)
        source = Path(resume)
    if not recipe.stages:
        raise ValueError(f"recipe {recipe.label} has no stages")
    cfgs = recipe.stage_configs(scenario, flags)
    total = int(total_timesteps or cfgs[0].total_timesteps)
    recipe.check(scenario, flags, total, max_minutes)
    overridden = sorted({k for k in flags if any(k in st.overrides for st in recipe.stages)})
    if overridden:
        log(f"note: the command line sets {', '.join(overridden)} for every stage, over the stages' own")
    ends = recipe.bounds(total, max_minutes)
    results = []
    for k in range(first, len(recipe.stages)):
        stage = recipe.stages[k]
        steps, minutes = ends[k]
        target = stage_path(out, recipe, k)
        where = (f"stage {k + 1}/{len(recipe.stages)} ({stage.name}): to {steps:,} agent-steps"
                 + (f" or {minutes:.1f} min" if minutes is not None else ""))
        if source is not None and minutes is not None and read_card(source).wall_time_s >= 60 * minutes:
            log(f"{where}: skipped, the stages before it spent its minutes")
            if k == len(recipe.stages) - 1:
                with atomic_path(out, suffix=".zip") as tmp:
                    shutil.copyfile(source, tmp)
                log(f"copied {source} to {out}, the run's last zip")
            continue
        if source is None:
            hyper: Any = cfgs[0]
        else:  # a resumed stage: the stage's keys (and the command line's staged flags) on the run's own
            hyper = {**stage.overrides, **{key: v for key, v in flags.items() if key in STAGED_KEYS}}
        result = train(scenario, hyper, out=target, seed=seed, resume=source, total_timesteps=total,
                       tensorboard=tensorboard, progress=progress, log=log,
                       max_wall_s=None if minutes is None else 60.0 * minutes, stop_at_timesteps=steps,
                       recipe_record=recipe.record(k, total, max_minutes),
                       header=(f"recipe: {recipe.label}\n" if not results else "") + f"{where} -> {target}")
        results.append(result)
        if result.interrupted:
            break
        source = result.path
    return results


def staged_record(resume: str | os.PathLike) -> dict[str, Any] | None:
    """The recipe record of a zip trained by a staged recipe, validated, or ``None`` for any other zip.

    :raises ~corridorsb3.learn.modelio.ModelFileError: a record that no recipe wrote (one line).
    """
    from .modelio import ModelFileError, read_card

    rec = read_card(resume).recipe
    if not isinstance(rec, dict) or not rec.get("stages"):
        return None
    try:
        if not isinstance(rec["stages"], list) or not isinstance(rec.get("overrides"), dict):
            raise ValueError("stages and overrides must be a list and a mapping")
        stages = _stages([{"name": st.get("name"), "share": st.get("share"), **dict(st.get("overrides") or {})}
                          if isinstance(st, dict) else st for st in rec["stages"]], resume)
        stage, total, minutes = rec.get("stage"), rec.get("total_timesteps"), rec.get("max_minutes")
        if isinstance(stage, bool) or not isinstance(stage, int) or not 0 <= stage < len(stages):
            raise ValueError(f"stage {stage!r} is not one of its {len(stages)} stages")
        if isinstance(total, bool) or not isinstance(total, int) or total < 1:
            raise ValueError(f"total_timesteps {total!r} is not a positive integer")
        if minutes is not None and (isinstance(minutes, bool) or not isinstance(minutes, (int, float))
                                    or not math.isfinite(minutes) or minutes <= 0):
            raise ValueError(f"max_minutes {minutes!r} is not a number > 0")
    except (ValueError, TypeError, KeyError) as exc:
        raise ModelFileError(f"--resume model {resume}: its recipe record cannot be continued ({exc})") from None
    return {**rec, "stages": [dataclasses.asdict(st) for st in stages]}


def resume_point(resume: str | os.PathLike, total_timesteps: int | None,
                 max_minutes: float | None) -> tuple[Recipe, int, int, float | None]:
    """Where a staged run continues from ``resume``: ``(recipe, stage index, total agent-steps, max minutes)``; a
    stage that reached its end (steps or minutes) continues with the next one. The budget is the recorded one unless
    given again.

    :raises ValueError: a zip that no staged recipe wrote.
    """
    from .modelio import read_card

    card = read_card(resume)
    rec = staged_record(resume)
    if rec is None:
        raise ValueError(f"--resume {resume} was not trained by a staged recipe")
    recipe = Recipe.from_record(rec)
    stage = int(rec["stage"])
    total = int(total_timesteps or rec["total_timesteps"])
    max_minutes = max_minutes if max_minutes is not None else rec.get("max_minutes")
    steps, minutes = recipe.bounds(total, max_minutes)[stage]
    finished = card.timesteps >= steps or (minutes is not None and card.wall_time_s >= 60.0 * minutes)
    if finished and stage < len(recipe.stages) - 1:
        stage += 1
    return recipe, stage, total, max_minutes
