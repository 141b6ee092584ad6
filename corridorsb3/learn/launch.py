"""``corridorsb3 train`` from its options to a saved zip: the recipe (or the resumed run's own), the files the run
may write, one stage or a staged recipe, and the line that reports it."""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Mapping

from ..envs.spec import EnvSpec
from ..sim.registry import load_class, scenario_name
from ..sim.scenario import Scenario
from .flight import network_warnings, trained_scenario
from .outputs import RunOutputs, default_out


@dataclass(frozen=True)
class TrainRequest:
    """What ``train`` was asked to do.

    :param scenario: what to train on; ``None`` with ``resume``: the resumed model's own.
    :param flags: the hyperparameters the options set, over the recipe (:func:`~corridorsb3.cli.train_flags`).
    :param overrides: the env options (``setting``, ``aircraft``), for the network's plausibility warnings.
    :param recipe: a recipe file, ``"none"`` or ``"default"`` (``None``: the scenario's); with ``resume``, a file
        of staged keys.
    :param setting: the setting whose default recipe applies.
    :param out: the zip to write (``None``: ``runs/NAME.zip`` or the next free ``runs/NAME-K.zip``).
    """

    scenario: str | type[Scenario] | None
    flags: Mapping[str, Any] = field(default_factory=dict)
    overrides: Mapping[str, Any] = field(default_factory=dict)
    recipe: str | None = None
    setting: str | None = None
    resume: str | None = None
    warm_start: str | None = None
    out: str | None = None
    force: bool = False
    seed: int = 0
    timesteps: int | None = None
    max_minutes: float | None = None
    stop_at_timesteps: int | None = None
    tensorboard: str | None = None
    progress: bool = True


def launch(req: TrainRequest, report: Callable[[str], None], log: Callable[[str], None]) -> int:
    """Train as ``req`` asks, writing ``report`` lines (the result) and ``log`` lines (notes, warnings, progress).

    :returns: the exit status: 0, or ``128 + signal`` for an interrupted run (130 for Ctrl-C).
    :raises ValueError: one line, before anything is written.
    """
    scenario = req.scenario
    if scenario is None:
        if not req.resume:
            raise ValueError("--scenario is required (or --resume a model, which names its own)")
        from .modelio import read_card

        scenario, notes = trained_scenario(read_card(req.resume))
        for note in notes:
            log(f"note: {note}")
    load_class(scenario)  # before importing torch: an unknown name fails fast
    for warning in network_warnings(scenario, EnvSpec(overrides=req.overrides)):
        log(f"warning: {warning}")
    from .recipe import resolve_recipe, run_recipe, staged_record
    from .train_config import STAGED_KEYS, read_config
    from .training import train

    flags = dict(req.flags)
    if req.resume and req.warm_start:
        raise ValueError("--warm-start starts a new run; a resumed run keeps its own warm start and imitation "
                         "schedule")
    recipe = staged = None
    if req.resume:
        staged = staged_record(req.resume)
        if staged is not None and req.recipe:
            raise ValueError(f"--resume {req.resume} continues its own staged recipe ({staged['label']}); a --recipe "
                             "cannot change it (set the staged keys in a stage of the recipe instead)")
        # A resumed run keeps its own hyperparameters; the config may change only the staged ones.
        hyper = read_config(req.recipe) if req.recipe else {}
        fixed = sorted(set(hyper) - set(STAGED_KEYS))
        if fixed:
            raise ValueError(f"--resume keeps the run's {', '.join(fixed)}; a resumed config may set only "
                             f"{', '.join(STAGED_KEYS)}")
        hyper.update(flags)
    else:
        recipe = resolve_recipe(scenario, req.recipe, req.setting)
        hyper = recipe.config(scenario, flags)
    staged_run = staged is not None or (recipe is not None and bool(recipe.stages))
    if req.stop_at_timesteps is not None and staged_run:
        raise ValueError("--stop-at-timesteps stops a one-stage run; a staged recipe's stages end at their shares")
    stage_names = tuple([st["name"] for st in staged["stages"]] if staged is not None else
                        [st.name for st in recipe.stages] if recipe is not None else [])
    out = req.out
    if out is None:
        found, moved = default_out(scenario_name(scenario), stage_names, req.resume, req.force)
        out = str(found)
        if moved:
            log(f"note: runs/{Path(scenario_name(scenario)).stem}.zip (or its .best/.ckpt) exists; writing {out} "
                "(--force overwrites)")
    outputs = RunOutputs(Path(out), stage_names, None if req.resume is None else Path(req.resume))
    found = outputs.existing()
    if found and not req.force:
        raise ValueError(f"--out {out}: {', '.join(map(str, found))} {'exists' if len(found) == 1 else 'exist'}; "
                         "pass --force to overwrite, or name another --out")
    started = time.time()
    run = dict(out=out, seed=req.seed, total_timesteps=req.timesteps, tensorboard=req.tensorboard,
               progress=req.progress, log=log)
    if staged_run:
        results = run_recipe(scenario, recipe, flags=flags, resume=req.resume, max_minutes=req.max_minutes, **run)
        for r in results[:-1]:   # the earlier stages' best evaluations, which the last line does not name
            if r.best_path is not None:
                log(f"stage {r.path}: best evaluation in {r.best_path}")
        if not results:   # every remaining stage's minutes were spent: nothing trained
            report(f"saved {out}: the run had spent every remaining stage's minutes")
            return 0
        result = results[-1]
    else:
        record = None if recipe is None else recipe.record(0, req.timesteps or hyper.total_timesteps,
                                                           req.max_minutes)
        result = train(scenario, hyper, resume=req.resume, recipe_record=record,
                       header=None if recipe is None else f"recipe: {recipe.label}",
                       stop_at_timesteps=req.stop_at_timesteps,
                       max_wall_s=None if req.max_minutes is None else 60.0 * req.max_minutes, **run)
    for stale in outputs.stale(started):
        stale.unlink()
        log(f"note: removed {stale}, left by the run that --force overwrote")
    if result.interrupted:
        return 128 + int(result.signum)  # 130 for Ctrl-C, 143 for SIGTERM
    best = f"; best evaluation {result.best_score:.1f} in {result.best_path}" if result.best_path else ""
    if result.best_path and result.best_cells is not None:   # the score's fraction is only the tie-break
        best = f"; best evaluation {result.best_cells} Table 1 cells in {result.best_path}"
    if result.limit_reached:
        best += f" (stopped at --max-minutes {req.max_minutes:g})"
    elif req.stop_at_timesteps is not None and result.timesteps < (req.timesteps or hyper.total_timesteps):
        best += f" (stopped at --stop-at-timesteps {req.stop_at_timesteps})"
    report(f"saved {result.path} after {result.timesteps} timesteps, {result.wall_time_s:.0f} s{best}")
    return 0


def show_recipe(scenario: str | type[Scenario], recipe: str | None, setting: str | None, flags: Mapping[str, Any],
                timesteps: int | None, max_minutes: float | None, overrides: Mapping[str, Any] | None = None,
                log: Callable[[str], None] = print) -> str:
    """``train --show-recipe``: the resolved recipe, every hyperparameter, the stages and where they end; a network's
    plausibility warnings under the env ``overrides`` go to ``log``, as a run's do."""
    load_class(scenario)
    for warning in network_warnings(scenario, EnvSpec(overrides=dict(overrides or {}))):
        log(f"warning: {warning}")
    from .recipe import resolve_recipe

    resolved = resolve_recipe(scenario, recipe, setting)
    resolved.config(scenario, dict(flags))   # the options validated as a run would
    return resolved.describe(scenario, dict(flags), timesteps, max_minutes)
