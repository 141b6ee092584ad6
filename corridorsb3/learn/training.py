"""Shared-parameter PPO on the corridor vector env, with evaluation, checkpoints, resume and clean interrupts.

Read top to bottom: :func:`train` validates the run (:func:`plan_run`: the configuration, from
:mod:`corridorsb3.learn.train_config`, and what a resumed model brings), builds the vector env and the PPO model
(:func:`build`), learns with the callbacks of :mod:`corridorsb3.learn.callbacks`, and saves.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Mapping

import numpy as np
import torch as th
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import CallbackList

from .. import __version__
from ..fileio import check_writable_dir
from .callbacks import (ModelSaver, PeriodicEvaluation, ProgressBar, RolloutSignal, RunClock, StopFlag,
                        StepLimit, StopOnSignal, TimedCheckpoint, WallTimeLimit, sibling)
from ..envs.spec import EnvSpec
from ..sim.config import EnvConfig, resolved_env, setting_of
from ..sim.observation import BUILT_LAYOUTS, ObservationLayout
from ..sim.codec import ObservationCodec
from ..sim.registry import scenario_name
from ..sim.scenario import Scenario
from .card import META_FORMAT, GeneratorRecord, ModelCard
from .modelio import ModelFileError, network_record, policy_class, policy_kwargs, read_card
from .imitation import ImitationPPO, ImitationTerm, warm_start
from .train_config import TrainConfig, schedule


@dataclass
class TrainResult:
    path: Path
    timesteps: int
    wall_time_s: float
    interrupted: bool
    signum: int | None
    best_path: Path | None
    best_score: float | None
    limit_reached: bool = False
    best_cells: int | None = None   # ``eval_score: paper-cells``: the Table 1 cells of ``best_path``


@dataclass
class RunPlan:
    """A validated run: everything :func:`build` and :func:`train` need, decided before anything is written.

    :param cfg: the run's configuration (on resume: the resumed run's, with the stage's staged keys).
    :param done_before: agent-steps of the resumed model (0 for a new run).
    :param total: the agent-steps to reach.
    :param wall_before_s: wall time of the resumed stages.
    :param run_seed: the seed of this stage's vector and PPO (a resumed stage draws new episodes).
    """

    scenario: str | type[Scenario]
    cfg: TrainConfig
    out: Path
    seed: int
    resume: Path | None
    done_before: int
    total: int
    wall_before_s: float
    run_seed: int
    max_wall_s: float | None
    tensorboard: Path | None

    @property
    def env(self) -> EnvSpec:
        """The run's scenario parameters and env overrides."""
        return self.cfg.env_spec

    def flown_config(self) -> tuple[EnvConfig, ObservationLayout]:
        """The validated config the run's envs fly and the observation layout it gives, without building an env."""
        _, config = self.env.resolve(self.scenario)
        return config, ObservationLayout.of(config)


def plan_run(scenario: str | type[Scenario], hyper: TrainConfig | Mapping[str, Any], out: str | os.PathLike, seed: int = 0,
             resume: str | os.PathLike | None = None, total_timesteps: int | None = None,
             tensorboard: str | os.PathLike | None = None, max_wall_s: float | None = None) -> RunPlan:
    """Check everything about a run before anything is built or written (arguments as :func:`train`).

    :raises ValueError: one line (:class:`ModelFileError` for a resumed zip that cannot be used).
    """
    from ..sim.registry import load_class

    load_class(scenario)  # unknown scenario: one-line error before anything else
    if not scenario_name(scenario):   # a model records where it trained
        raise ValueError(f"scenario {scenario!r} has no name: load it with corridorsb3.sim.registry.load_class")
    out = Path(out)
    if out.suffix != ".zip":
        raise ValueError(f"--out must end in .zip, got {out}")
    check_writable_dir(out, "model")
    if resume is None:
        cfg = hyper if isinstance(hyper, TrainConfig) else TrainConfig.from_dict(hyper)
        cfg.validate()   # a TrainConfig built or replaced in code is checked as a parsed one is
        done_before, resumed_total, wall_before = 0, None, 0.0
    else:
        resumed = read_card(resume)
        if isinstance(hyper, Mapping) and hyper.get("init_from") is not None:
            raise ValueError("init_from starts a fresh run from a zip's weights; a resumed stage keeps its own "
                             "(--resume): leave init_from out of the stage's config")
        if resumed.scenario != scenario_name(scenario):
            raise ModelFileError(f"--resume model {resume} was trained on scenario {resumed.scenario!r}, "
                                 f"not {scenario_name(scenario)!r}")
        if resumed.older_layout:
            raise ModelFileError(f"--resume model {resume} reads observation layout version "
                                 f"{resumed.obs_layout.version}; it still flies (eval, plot), but training "
                                 f"continues only on the layouts this corridorsb3 builds "
                                 f"({', '.join(map(str, BUILT_LAYOUTS))})")
        if resumed.hyperparams is None or resumed.total_timesteps is None:
            raise ModelFileError(f"--resume model {resume} records no training config to continue")
        # The resumed run's settings, except what may change between stages of a curriculum.
        cfg = resumed.hyperparams.staged(hyper.to_dict() if isinstance(hyper, TrainConfig) else dict(hyper))
        done_before, resumed_total, wall_before = resumed.timesteps, resumed.total_timesteps, resumed.wall_time_s
        if (resumed.policy, resumed.policy_kwargs) != (cfg.policy, cfg.policy_kwargs):
            raise ModelFileError(f"--resume model {resume} has another policy architecture")
    total = int(total_timesteps if total_timesteps is not None else
                (resumed_total if resume is not None else cfg.total_timesteps))
    if total <= 0:
        raise ValueError(f"timesteps must be > 0, got {total}")
    if max_wall_s is not None and (max_wall_s <= 0 or wall_before >= max_wall_s):
        raise ValueError(f"the wall-time limit of {max_wall_s / 60:g} min must be > 0 and above the "
                         f"{wall_before / 60:.1f} min the resumed run already took")
    if done_before >= total:
        raise ValueError(f"--resume model already has {done_before} timesteps >= the target {total}; "
                         "pass a larger --timesteps")
    tb = None
    if tensorboard is not None:
        import importlib.util

        if importlib.util.find_spec("tensorboard") is None:
            raise ValueError("--tensorboard needs TensorBoard: pip install 'corridorsb3[tensorboard]'")
        tb = Path(tensorboard)
        if tb.exists() and not tb.is_dir():
            raise ValueError(f"--tensorboard {tb} is not a folder")
        check_writable_dir(tb / "probe", "TensorBoard logs")
    if cfg.deconfliction != "none" and cfg.vec != "batched":
        raise ValueError("training with a deconfliction layer needs the batched vector (vec: batched)")
    if cfg.central_critic and cfg.vec != "batched":
        raise ValueError("the centralised critic (policy_kwargs.critic: central) needs the batched vector "
                         "(vec: batched)")
    # A resumed stage draws new episodes: with the start's seed it would replay the run's first episodes.
    run_seed = seed if resume is None else int(np.random.SeedSequence([seed, done_before]).generate_state(1)[0]
                                               % 2**31)
    plan = RunPlan(scenario, cfg, out, seed, None if resume is None else Path(resume), done_before, total,
                   wall_before, run_seed, max_wall_s, tb)
    if resume is None and cfg.init_from is not None:
        init = read_card(cfg.init_from)   # an unreadable zip: one line, before anything is built
        shape = lambda pk: (pk.embed_dim, pk.n_heads, pk.net_arch, pk.critic)   # noqa: E731  (log_std is copied)
        if (init.policy, shape(init.policy_kwargs)) != (cfg.policy, shape(cfg.policy_kwargs)):
            raise ModelFileError(f"init_from {cfg.init_from} has another policy architecture than this run's "
                                 "(policy, policy_kwargs)")
    if resume is not None:
        built = plan.flown_config()[1]
        if built != resumed.obs_layout:
            raise ModelFileError(f"--resume model {resume} reads observation layout {resumed.obs_layout.version} "
                                 f"with {resumed.obs_layout.max_nodes} nodes; this stage would build layout "
                                 f"{built.version} with {built.max_nodes} (env.observation.layout, max_nodes)")
    return plan


def build(plan: RunPlan, log: Callable[[str], None] = print):
    """The vector env, the PPO model (with the resumed weights and optimizer, if any) and the card saved with the
    model. Returns ``(venv, model, card)``."""
    from ..envs.env import make_fleet
    from ..envs.vec import make_vec_env
    from ..sim.generator import GENERATOR_VERSION, RandomNetworks

    cfg, env = plan.cfg, plan.env
    th.set_num_threads(int(cfg.torch_threads))
    sizes = cfg.fleet_sizes
    n_agents = sizes[0] if len(set(sizes)) == 1 else sorted(set(sizes))
    flown, config = env.resolve(plan.scenario)   # validates the settings; the card's layout and setting
    for n in sorted(set(cfg.eval_agents or []) - set(sizes)):
        try:  # now, not at the first evaluation an hour in
            make_fleet(plan.scenario, n_agents=n, n_envs=1, **env.kwargs())
        except ValueError as exc:
            raise ValueError(f"eval_agents: {exc}") from None
    if cfg.eval_score == "paper-cells":
        from ..analysis.paper import table1

        rows = table1()
        has = sorted(n for s, n in rows if s == plan.scenario)
        lacking = [n for n in (cfg.eval_agents or sorted(set(sizes))) if (plan.scenario, n) not in rows]
        if not has:
            raise ValueError(f"eval_score paper-cells: Table 1 has no row for {scenario_name(plan.scenario)!r} (only for "
                             f"{', '.join(sorted({s for s, _ in rows}))}); use success-conformance")
        if lacking:
            raise ValueError(f"eval_score paper-cells: Table 1 has no row for {scenario_name(plan.scenario)!r} at "
                             f"{', '.join(map(str, lacking))} aircraft; set eval_agents to sizes among "
                             f"{', '.join(map(str, has))}")
    slots = max(sizes) if cfg.central_critic else 0  # the critic block holds the stage's largest fleet
    venv = make_vec_env(plan.scenario, n_agents=n_agents, n_envs=cfg.n_envs, seed=plan.run_seed, backend=cfg.vec,
                        deconfliction=cfg.deconfliction, deconfliction_penalty=float(cfg.deconfliction_penalty),
                        critic_slots=slots, **env.kwargs())
    card = ModelCard(
        format=META_FORMAT, scenario=scenario_name(plan.scenario), n_agents=n_agents,
        obs_layout=ObservationLayout.of(config),
        obs_clip=float(config.observation.clip), policy=cfg.policy, policy_kwargs=cfg.policy_kwargs,
        critic_slots=slots, env=resolved_env(cfg.env), aircraft_preset=config.aircraft.preset,
        setting=setting_of(config), scenario_params=dict(cfg.scenario_params), package_version=__version__,
        seed=plan.seed, hyperparams=cfg, total_timesteps=plan.total,
        # Every parameter, defaults included: a later version's other defaults must not change what it flies.
        generator=GeneratorRecord(GENERATOR_VERSION, flown.params()) if isinstance(flown, RandomNetworks) else None,
        network=network_record(plan.scenario))   # the file's content and sha256: what it trained on, byte for byte
    model = ImitationPPO(
        policy_class(card), venv, policy_kwargs=policy_kwargs(card), seed=plan.run_seed, device="cpu", verbose=0,
        learning_rate=schedule(cfg.learning_rate), n_steps=int(cfg.n_steps), batch_size=int(cfg.batch_size),
        n_epochs=int(cfg.n_epochs), gamma=float(cfg.gamma), gae_lambda=float(cfg.gae_lambda),
        clip_range=schedule(cfg.clip_range), ent_coef=float(cfg.ent_coef), vf_coef=float(cfg.vf_coef),
        max_grad_norm=float(cfg.max_grad_norm),
        target_kl=None if cfg.target_kl is None else float(cfg.target_kl),
        tensorboard_log=str(plan.tensorboard) if plan.tensorboard is not None else None,
    )
    if plan.resume is not None:
        _load_resumed(plan, model)
        log(f"resuming {plan.resume} at {plan.done_before} timesteps")
    elif cfg.init_from is not None:
        from .transfer import transferred_state

        model.policy.load_state_dict(transferred_state(cfg.init_from, card.obs_layout, model.policy.state_dict()))
        log(f"starting from the weights of {cfg.init_from}")
    if cfg.compile:
        # A probe of zeros, not venv.reset(): a reset would use up the vector's pending seed, and a compiled run
        # would then fly other episodes than an eager run of the same seed.
        compile_policy(model.policy, np.zeros((venv.num_envs,) + venv.observation_space.shape, np.float32))
    return venv, model, card


#: The networks of an SB3 actor-critic that :func:`compile_policy` compiles (the two linear heads are left out:
#: alone they gain nothing, and each compiled module is a graph boundary).
COMPILED_MODULES = ("features_extractor", "pi_features_extractor", "vf_features_extractor", "mlp_extractor")


def compile_policy(policy: th.nn.Module, probe_obs: np.ndarray) -> None:
    """``torch.compile`` the networks of ``policy`` (:data:`COMPILED_MODULES`) in place, so its state dict, and
    so the saved zip, keep their keys. Dynamic shapes from the start: rollouts, minibatches, the evaluation and
    the warm start each have their own batch size. A forward on ``probe_obs`` ``(B, obs_dim)`` compiles the
    inference graph here, so that a machine that cannot compile fails before training starts.

    :raises ValueError: one line, when compiling fails (no C++ compiler, an unsupported torch).
    """
    seen = set()
    for name in COMPILED_MODULES:
        module = getattr(policy, name, None)
        if module is not None and id(module) not in seen:
            seen.add(id(module))
            module.compile(dynamic=True)
    try:
        with th.no_grad():
            policy(th.as_tensor(probe_obs, dtype=th.float32))
    except Exception as exc:  # inductor raises many types; the user needs one line and the way out
        first = (str(exc).strip().splitlines() or [type(exc).__name__])[0][:200]
        raise ValueError(f"compile: torch.compile failed ({type(exc).__name__}: {first}); "
                         f"train with --no-compile (compile: false)") from None


def _load_resumed(plan: RunPlan, model: PPO) -> None:
    from .modelio import check_weights_fit, read_weights

    resume = plan.resume
    check_weights_fit(resume, read_weights(resume), model.policy.state_dict())
    read_weights(resume, "policy.optimizer.pth")  # under its size cap, weights only
    try:
        model.set_parameters(str(resume), exact_match=True)  # weights and optimizer, weights_only
    except Exception as exc:  # an optimizer state of another shape: one line, not torch's text
        raise ModelFileError(f"--resume model {resume}: its optimizer state does not fit this policy "
                             f"({type(exc).__name__}: {str(exc).strip().splitlines()[0][:200]})") from None
    model.num_timesteps = plan.done_before


def train(scenario: str | type[Scenario], hyper: TrainConfig | Mapping[str, Any], out: str | os.PathLike, seed: int = 0,
          resume: str | os.PathLike | None = None, total_timesteps: int | None = None,
          tensorboard: str | os.PathLike | None = None, progress: bool = True,
          log: Callable[[str], None] = print, max_wall_s: float | None = None,
          stop_at_timesteps: int | None = None, recipe_record: Mapping[str, Any] | None = None,
          header: str | None = None) -> TrainResult:
    """Train (or continue) a shared policy; writes ``out``, ``out.best.zip`` and ``out.ckpt.zip`` atomically.

    :param hyper: the run's configuration (:func:`~corridorsb3.learn.train_config.load_config`, or its mapping); on
        resume only its :data:`~corridorsb3.learn.train_config.STAGED_KEYS` apply, on top of the resumed run's.
    :param max_wall_s: stop (and save ``out`` as at a normal end) once the run's wall time, all resumed stages
        included, reaches this many seconds: a training budget. ``None``: no limit.
    :param total_timesteps: the total agent-steps to reach (default ``total_timesteps`` of the configuration,
        or on resume the resumed run's total).
    :param stop_at_timesteps: stop (and save ``out``) past this many agent-steps, with the schedules still spanning
        ``total_timesteps``: a stage of a recipe (:mod:`corridorsb3.learn.recipe`).
    :param recipe_record: the recipe the run belongs to, kept in the zip (``--resume`` continues its stages).
    :param header: logged once the run is validated and built, before it trains (the recipe and stage it runs).
    :param max_wall_s: the wall time counts from before the model is built (compiling included).
    :raises ValueError: on bad input, before anything is written.
    """
    plan = plan_run(scenario, hyper, out, seed=seed, resume=resume, total_timesteps=total_timesteps,
                    tensorboard=tensorboard, max_wall_s=max_wall_s)
    if stop_at_timesteps is not None and not plan.done_before < stop_at_timesteps <= plan.total:
        raise ValueError(f"the stop at {stop_at_timesteps} agent-steps must lie "
                         + (f"after the resumed {plan.done_before} and " if plan.done_before else "")
                         + f"at most at the run's {plan.total}")
    clock = RunClock(plan.wall_before_s)   # from here: building and compiling count against max_wall_s
    venv, model, card = build(plan, log)
    if header:
        log(header)
    if recipe_record is not None:
        card = card.with_recipe(recipe_record)
    cfg = plan.cfg
    config, layout = plan.flown_config()

    warm = cfg.warm_start
    teacher = codec = None
    if warm.enabled:
        from ..control import make_controller

        teacher = make_controller(warm.teacher, config, layout)
        codec = ObservationCodec(config, layout)
        if plan.resume is not None:
            card = card.with_warm_start_record(read_card(plan.resume).warm_start_record)
    rollout_signal = RolloutSignal(ObservationCodec(config, layout), config.separation_m)
    bar = ProgressBar(f"train {scenario_name(scenario)}", plan.total, lambda: evaluation.last_metrics, rollout_signal,
                      clock, max_wall_s) if progress else None
    report = (lambda line: bar.write(line)) if bar is not None else log  # above the bar, or to the log
    saver = ModelSaver(card, plan.out, clock, report)
    sizes = cfg.eval_agents or (card.n_agents if isinstance(card.n_agents, list) else [card.n_agents])
    evaluation = PeriodicEvaluation(scenario, sizes, int(cfg.eval_freq), int(cfg.eval_episodes), seed,
                                    plan.env, cfg.deconfliction, saver, report, eval_score=cfg.eval_score)
    limit = WallTimeLimit(clock, max_wall_s) if max_wall_s is not None else None
    step_limit = StepLimit(stop_at_timesteps) if stop_at_timesteps is not None else None
    imitation = None
    if warm.enabled and warm.imitation_weight > 0:
        imitation = ImitationTerm(warm, teacher, codec, int(cfg.batch_size), plan.run_seed,
                                  on_weight=saver.record_imitation_weight)
        model.imitation = imitation
    with StopFlag() as stop:
        jobs = [rollout_signal, bar, evaluation, TimedCheckpoint(saver, 60.0 * float(cfg.checkpoint_minutes)), limit,
                StopOnSignal(stop), imitation, step_limit]
        rollout = int(cfg.n_steps) * int(venv.num_envs)
        to_go = (plan.total if stop_at_timesteps is None else stop_at_timesteps) - plan.done_before
        if to_go % rollout:
            report(f"note: training {-(-to_go // rollout) * rollout:,} agent-steps: {to_go:,} rounded up to whole "
                f"rollouts of {rollout:,} (n_steps {int(cfg.n_steps)} x {venv.num_envs} aircraft sub-envs)")
        if warm.enabled and plan.resume is None:
            saver.card = saver.card.with_warm_start_record(
                warm_start(model, warm, teacher, codec, float(cfg.gamma), plan.run_seed, sizes=cfg.fleet_sizes,
                           log=report, stop=lambda: stop.signum is not None))
        model.learn(total_timesteps=plan.total - plan.done_before,
                    callback=CallbackList([j for j in jobs if j is not None]),
                    reset_num_timesteps=plan.resume is None, tb_log_name=f"{scenario_name(scenario)}_seed{seed}")
    if step_limit is not None and step_limit.reached:
        model.num_timesteps -= venv.num_envs   # the one step of the rollout that the limit cut, never learned from
    venv.close()

    interrupted = stop.signum is not None
    target = sibling(plan.out, "ckpt") if interrupted else plan.out
    try:
        saver.save(model, target)
    except OSError as exc:
        kept = saver.rescue(model)
        raise ValueError(f"could not write {target} ({exc.strerror or exc}); the trained model is kept in "
                         f"{kept}") from None
    if interrupted:
        log(f"interrupted at {model.num_timesteps} timesteps; checkpoint saved to {target}; "
            f"continue with --resume {target}")
    reached = limit is not None and limit.reached
    if reached:
        log(f"stopped at the wall-time limit ({max_wall_s / 60:g} min) after {model.num_timesteps} timesteps")
    cells = None
    if cfg.eval_score == "paper-cells" and saver.best_score is not None:
        cells = int(saver.best_score)   # :func:`~corridorsb3.learn.callbacks.cells_score`: cells + a tie in [0, 1)
    return TrainResult(target, int(model.num_timesteps), clock.wall_time_s(), interrupted, stop.signum,
                       saver.best_path, saver.best_score, reached, cells)
