"""Shared-parameter PPO on the corridor vector env, with evaluation, checkpoints, resume and clean interrupts.

Read top to bottom: hyperparameters come from ``corridorsb3/hyperparams/defaults.yml`` and the scenario's
``default_hyperparams()`` hook (merged with the user's
``--config``), the vector env and the PPO model are built from them, and :class:`TrainingMonitor` evaluates,
checkpoints and reports progress while PPO learns.
"""

from __future__ import annotations

import copy
import datetime as _dt
import math
import os
import signal
import time
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any, Callable

import numpy as np
import torch as th
import yaml
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback

from . import __version__
from .modelio import ModelFileError, policy_class, policy_kwargs, read_meta, save_model

#: Keys of a hyperparameter file; anything else is rejected, so a typo cannot pass silently.
HYPERPARAM_KEYS = {
    "n_agents", "n_envs", "total_timesteps", "policy", "policy_kwargs", "learning_rate", "n_steps", "batch_size",
    "n_epochs", "gamma", "gae_lambda", "clip_range", "ent_coef", "vf_coef", "max_grad_norm", "eval_freq",
    "eval_episodes", "checkpoint_minutes", "torch_threads", "env", "scenario_params", "vec", "deconfliction",
    "deconfliction_penalty",
}


def _deep_merge(base: dict, extra: dict) -> dict:
    out = copy.deepcopy(base)
    for k, v in extra.items():
        out[k] = _deep_merge(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else v
    return out


#: Keys that may change when a run is resumed (stages of a curriculum); the rest is the resumed run's.
STAGED_KEYS = ("n_agents", "n_envs", "eval_freq", "eval_episodes", "checkpoint_minutes", "env", "ent_coef", "vec",
               "deconfliction", "deconfliction_penalty")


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


def _mapping(value: Any, key: str) -> None:
    if not isinstance(value or {}, dict):
        raise ValueError(f"{key} must be a mapping, got {value!r}")


def check_hyperparams(hyper: dict[str, Any], partial: bool = False) -> None:
    """Every key of a training config is known, of the right type and in range, before anything runs.

    :param partial: check only the keys present (a ``--resume`` stage's config); otherwise all are required.
    :raises ValueError: one line naming the key.
    """
    from .config import EnvConfig, merge_config
    from .deconfliction import LAYERS
    from .modelio import check_policy_kwargs
    from .env import fleet_sizes
    from .vec import BACKENDS

    _check_keys(hyper)
    if not partial:
        missing = sorted(HYPERPARAM_KEYS - set(hyper) - {"vec", "deconfliction", "deconfliction_penalty"})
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
        "env": lambda v: merge_config(EnvConfig(), v or {}).validate(),
        "scenario_params": lambda v: _mapping(v, "scenario_params"),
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


def read_config(config_path: str | os.PathLike) -> dict[str, Any]:
    """A user's YAML hyperparameter file, read with ``yaml.safe_load`` and checked: unknown keys, types and
    ranges of the keys it sets, and alias expansion (:data:`MAX_CONFIG_NODES`)."""
    extra, _ = read_yaml_mapping(config_path, "config")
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


def load_hyperparams(scenario: str, config_path: str | os.PathLike | None = None) -> dict[str, Any]:
    """The packaged defaults, then ``scenario``'s own changes (:meth:`Scenario.default_hyperparams`), then the
    YAML file ``config_path``. Files are read with ``yaml.safe_load`` only."""
    from .registry import load_class

    pkg = resources.files("corridorsb3") / "hyperparams"
    hyper = yaml.safe_load((pkg / "defaults.yml").read_text())
    hyper = _deep_merge(hyper, load_class(scenario).default_hyperparams())
    if config_path is not None:
        hyper = _deep_merge(hyper, read_config(config_path))
    check_hyperparams(hyper)
    return hyper


def schedule(value: Any) -> float | Callable[[float], float]:
    """``"lin_X"``: linear from X at the start to 0 at the end (SB3 passes progress remaining, 1 -> 0)."""
    if isinstance(value, str):
        if not value.startswith("lin_"):
            raise ValueError(f"schedule {value!r} must be a number or 'lin_<start>'")
        from stable_baselines3.common.utils import LinearSchedule

        # SB3's own linear schedule (get_linear_fn's successor), from the start to 0 over the whole run.
        return LinearSchedule(float(value[4:]), 0.0, 1.0)
    return float(value)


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


class _StopFlag:
    """SIGINT and SIGTERM during training set a flag instead of killing the process mid-save."""

    def __init__(self) -> None:
        self.signum: int | None = None
        self._old: dict[int, Any] = {}

    def __enter__(self) -> "_StopFlag":
        import threading

        if threading.current_thread() is not threading.main_thread():
            return self  # e.g. a Ray Tune trial's thread: signals belong to its runner there
        for sig in (signal.SIGINT, signal.SIGTERM):
            self._old[sig] = signal.signal(sig, self._handle)
        return self

    def _handle(self, signum, frame) -> None:
        self.signum = signum

    def __exit__(self, *exc) -> None:
        for sig, old in self._old.items():
            signal.signal(sig, old)


def sibling(path: Path, tag: str) -> Path:
    """``runs/x.zip`` -> ``runs/x.{tag}.zip``."""
    return path.with_name(f"{path.stem}.{tag}{path.suffix}")


def check_writable_dir(path: Path, what: str) -> None:
    folder = path.parent if path.parent != Path("") else Path(".")
    if not folder.is_dir():
        raise ValueError(f"cannot write {what} {path}: folder {folder} does not exist")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise ValueError(f"cannot write {what} {path}: folder {folder} is not writable")
    if path.exists() and (path.is_dir() or not os.access(path, os.W_OK)):
        raise ValueError(f"cannot write {what} {path}: it is not a writable file")


def score(metrics) -> float:
    """Model selection: success % plus conformance %, each 0..100."""
    return float(metrics.success_pct) + float(np.nan_to_num(metrics.conformance_pct))


def train(scenario: str, hyper: dict[str, Any], out: str | os.PathLike, seed: int = 0,
          resume: str | os.PathLike | None = None, total_timesteps: int | None = None,
          tensorboard: str | os.PathLike | None = None, progress: bool = True,
          log: Callable[[str], None] = print, max_wall_s: float | None = None) -> TrainResult:
    """Train (or continue) a shared policy; writes ``out``, ``out.best.zip`` and ``out.ckpt.zip`` atomically.

    :param hyper: merged hyperparameters (:func:`load_hyperparams`); on resume only its
        :data:`STAGED_KEYS` apply, on top of the resumed run's.
    :param max_wall_s: stop (and save ``out`` as at a normal end) once the run's wall time, all resumed stages
        included, reaches this many seconds: a training budget. ``None``: no limit.
    :param total_timesteps: the total agent-steps to reach (default ``hyper["total_timesteps"]``, or on resume
        the resumed run's total).
    :raises ValueError: on bad input, before anything is written.
    """
    from .env import make_env
    from .registry import load_class
    from .env import fleet_sizes
    from .vec import make_vec_env

    load_class(scenario)  # unknown scenario: one-line error before anything else
    out = Path(out)
    if out.suffix != ".zip":
        raise ValueError(f"--out must end in .zip, got {out}")
    check_writable_dir(out, "model")
    resume_meta = None
    if resume is not None:
        resume_meta = read_meta(resume)
        if resume_meta["scenario"] != scenario:
            raise ModelFileError(f"--resume model {resume} was trained on scenario {resume_meta['scenario']!r}, "
                                 f"not {scenario!r}")
        # The resumed run's settings, except what may change between stages of a curriculum.
        hyper = _deep_merge(resume_meta["hyperparams"], {k: v for k, v in hyper.items() if k in STAGED_KEYS})
    check_hyperparams(hyper)  # every key, before anything is built or written
    backend = hyper.get("vec", "batched")
    if resume_meta:
        try:
            done_before = _integer(resume_meta.get("timesteps"), "timesteps of the resumed model", 0, 10**11)
            resumed_total = _integer(resume_meta.get("total_timesteps"), "total_timesteps of the resumed model",
                                     1, 10**11)
            wall_before = _number(resume_meta.get("wall_time_s", 0.0), "wall_time_s of the resumed model", 0.0,
                                  1e9)
        except ValueError as exc:
            raise ModelFileError(f"--resume model {resume}: {exc}") from None
    else:
        done_before, resumed_total, wall_before = 0, None, 0.0
    total = int(total_timesteps if total_timesteps is not None else
                (resumed_total if resume_meta else hyper["total_timesteps"]))
    if total <= 0:
        raise ValueError(f"timesteps must be > 0, got {total}")
    if max_wall_s is not None and (max_wall_s <= 0 or wall_before >= max_wall_s):
        raise ValueError(f"the wall-time limit of {max_wall_s / 60:g} min must be > 0 and above the "
                         f"{wall_before / 60:.1f} min the resumed run already took")
    if done_before >= total:
        raise ValueError(f"--resume model already has {done_before} timesteps >= the target {total}; "
                         "pass a larger --timesteps")
    if tensorboard is not None:
        try:
            import tensorboard as _tb  # noqa: F401
        except ImportError:
            raise ValueError("--tensorboard needs TensorBoard: pip install 'corridorsb3[tensorboard]'") from None
        tb = Path(tensorboard)
        if tb.exists() and not tb.is_dir():
            raise ValueError(f"--tensorboard {tb} is not a folder")
        check_writable_dir(tb / "probe", "TensorBoard logs")

    th.set_num_threads(int(hyper.get("torch_threads", 1)))
    n_envs = int(hyper["n_envs"])
    sizes = fleet_sizes(hyper["n_agents"], n_envs)
    n_agents = sizes[0] if len(set(sizes)) == 1 else sorted(set(sizes))
    env_kwargs = {"scenario_params": hyper.get("scenario_params") or {}, **(hyper.get("env") or {})}
    probe = make_env(scenario, n_agents=sizes[0], **env_kwargs)  # validates the overrides, gives the layout
    layout = probe.obs_layout
    # A resumed stage draws new episodes: with the start's seed it would replay the run's first episodes.
    run_seed = seed if not resume_meta else int(np.random.SeedSequence([seed, done_before]).generate_state(1)[0]
                                                 % 2**31)
    if hyper.get("deconfliction", "none") != "none" and backend != "batched":
        raise ValueError("training with a deconfliction layer needs the batched vector (vec: batched)")
    central = hyper.get("policy", "graph") == "graph" and (hyper.get("policy_kwargs") or {}).get("critic") == "central"
    if central and backend != "batched":
        raise ValueError("the centralised critic (policy_kwargs.critic: central) needs the batched vector "
                         "(vec: batched)")
    slots = max(sizes) if central else 0  # the critic block holds the stage's largest fleet
    venv = make_vec_env(scenario, n_agents=n_agents, n_envs=n_envs, seed=run_seed, backend=backend,
                        deconfliction=hyper.get("deconfliction", "none"),
                        deconfliction_penalty=float(hyper.get("deconfliction_penalty", 0.0)), critic_slots=slots,
                        **env_kwargs)
    meta = {
        "format": 1, "scenario": scenario, "n_agents": n_agents, "obs_layout": layout.to_dict(),
        "obs_clip": float(probe.config.observation.clip),
        "policy": hyper.get("policy", "graph"), "policy_kwargs": hyper.get("policy_kwargs") or {},
        "critic_slots": slots,
        "env": hyper.get("env") or {}, "scenario_params": hyper.get("scenario_params") or {},
        "package_version": __version__, "seed": seed, "hyperparams": hyper, "total_timesteps": total,
    }
    if resume_meta and (resume_meta["policy"], resume_meta["policy_kwargs"]) != (meta["policy"],
                                                                                 meta["policy_kwargs"]):
        raise ModelFileError(f"--resume model {resume} has another policy architecture")
    model = PPO(
        policy_class(meta), venv, policy_kwargs=policy_kwargs(meta), seed=run_seed, device="cpu", verbose=0,
        learning_rate=schedule(hyper["learning_rate"]), n_steps=int(hyper["n_steps"]),
        batch_size=int(hyper["batch_size"]), n_epochs=int(hyper["n_epochs"]), gamma=float(hyper["gamma"]),
        gae_lambda=float(hyper["gae_lambda"]), clip_range=schedule(hyper["clip_range"]),
        ent_coef=float(hyper["ent_coef"]), vf_coef=float(hyper["vf_coef"]),
        max_grad_norm=float(hyper["max_grad_norm"]),
        tensorboard_log=str(tensorboard) if tensorboard is not None else None,
    )
    if resume_meta:
        from .modelio import check_weights_fit, read_weights

        check_weights_fit(Path(resume), read_weights(resume), model.policy.state_dict())
        read_weights(resume, "policy.optimizer.pth")  # under its size cap, weights only
        try:
            model.set_parameters(str(resume), exact_match=True)  # weights and optimizer, weights_only
        except Exception as exc:  # an optimizer state of another shape: one line, not torch's text
            raise ModelFileError(f"--resume model {resume}: its optimizer state does not fit this policy "
                                 f"({type(exc).__name__}: {str(exc).strip().splitlines()[0][:200]})") from None
        model.num_timesteps = done_before
        log(f"resuming {resume} at {done_before} timesteps")

    monitor = TrainingMonitor(scenario, meta, out, hyper, seed, total, wall_before, env_kwargs,
                              progress=progress, log=log, max_wall_s=max_wall_s)
    with _StopFlag() as stop:
        monitor.stop = stop
        model.learn(total_timesteps=total - done_before, callback=monitor, reset_num_timesteps=not resume_meta,
                    tb_log_name=f"{scenario}_seed{seed}")
    venv.close()
    interrupted = stop.signum is not None
    target = sibling(out, "ckpt") if interrupted else out
    try:
        monitor.save(model, target)
    except OSError as exc:
        kept = monitor.rescue(model)
        raise ValueError(f"could not write {target} ({exc.strerror or exc}); the trained model is kept in "
                         f"{kept}") from None
    if interrupted:
        log(f"interrupted at {model.num_timesteps} timesteps; checkpoint saved to {target}; "
            f"continue with --resume {target}")
    if monitor.limit_reached:
        log(f"stopped at the wall-time limit ({max_wall_s / 60:g} min) after {model.num_timesteps} timesteps")
    return TrainResult(target, int(model.num_timesteps), monitor.wall_time_s(), interrupted, stop.signum,
                       monitor.best_path, monitor.best_score, monitor.limit_reached)


class TrainingMonitor(BaseCallback):
    """SB3 callback: progress bar, periodic evaluation with best-model keeping, timed checkpoints, stop flag."""

    def __init__(self, scenario: str, meta: dict, out: Path, hyper: dict, seed: int, total: int,
                 wall_before: float, env_kwargs: dict, progress: bool, log: Callable[[str], None],
                 max_wall_s: float | None = None) -> None:
        super().__init__(verbose=0)
        self.scenario, self.meta, self.out, self.hyper = scenario, meta, out, hyper
        self.seed, self.total, self.wall_before, self.env_kwargs = seed, total, wall_before, env_kwargs
        self.progress, self.log_fn = progress, log
        self.max_wall_s, self.limit_reached = max_wall_s, False
        self.eval_freq = int(hyper.get("eval_freq", 100_000))
        self.eval_episodes = int(hyper.get("eval_episodes", 20))
        self.checkpoint_s = 60.0 * float(hyper.get("checkpoint_minutes", 5.0))
        self.best_path: Path | None = None
        self.best_score: float | None = None
        self.last_metrics = None
        self.stop = None
        self._bar = None

    def wall_time_s(self) -> float:
        return self.wall_before + (time.time() - self._t0)

    def _on_training_start(self) -> None:
        self._t0 = time.time()
        self._last_ckpt = self._t0
        self._start_steps = self.num_timesteps
        self._next_eval = (self.num_timesteps // self.eval_freq + 1) * self.eval_freq
        if self.progress:
            from tqdm.auto import tqdm

            # PPO runs whole rollouts, so the run ends at the first rollout boundary past the target.
            rollout = int(self.model.n_steps) * int(self.model.n_envs)
            end = self.num_timesteps + -(-(self.total - self.num_timesteps) // rollout) * rollout
            self._bar = tqdm(total=end, initial=self.num_timesteps, unit="step", dynamic_ncols=True,
                             desc=f"train {self.scenario}")

    def _on_step(self) -> bool:
        if self._bar is not None:
            self._bar.n = self.num_timesteps
            fps = (self.num_timesteps - self._start_steps) / max(time.time() - self._t0, 1e-9)
            post = {"fps": f"{fps:.0f}"}
            if self.last_metrics is not None:
                post.update(S=f"{self.last_metrics.success_pct:.0f}%",
                            C=f"{self.last_metrics.conformance_pct:.0f}%")
            self._bar.set_postfix(post, refresh=False)
            if self.n_calls % 20 == 0:  # redrawing every step costs more than the step
                self._bar.refresh()
        if self.num_timesteps >= self._next_eval:
            self._next_eval += self.eval_freq
            self.evaluate()
        if time.time() - self._last_ckpt >= self.checkpoint_s:
            try:
                self.save(self.model, sibling(self.out, "ckpt"))
            except OSError as exc:  # a folder that became unwritable must not end the run
                self._say(f"could not write the checkpoint {sibling(self.out, 'ckpt')}: {exc.strerror or exc}; "
                          "training goes on")
            self._last_ckpt = time.time()
        if self.max_wall_s is not None and self.wall_time_s() >= self.max_wall_s:
            self.limit_reached = True
            return False
        return self.stop is None or self.stop.signum is None

    def _on_training_end(self) -> None:
        if self._bar is not None:
            self._bar.n = self.num_timesteps
            self._bar.close()

    def evaluate(self) -> None:
        from .evaluation import TRAINING_EVAL_STREAM, SB3Policy, run_episodes
        from .metrics import compute_metrics

        policy = self.model.policy
        policy.set_training_mode(False)
        n_agents = self.meta["n_agents"]
        sizes = n_agents if isinstance(n_agents, list) else [n_agents]
        results, parts = [], []
        for n in sizes:  # a mixed fleet is evaluated at each of its sizes, and scored by the mean
            m = compute_metrics(run_episodes(SB3Policy(policy), self.scenario, n, self.eval_episodes,
                                             seed=self.seed, env_kwargs=self.env_kwargs, stream=TRAINING_EVAL_STREAM,
                                             deconfliction=self.hyper.get("deconfliction", "none")))
            results.append(m)
            parts.append((f"N={n} " if len(sizes) > 1 else "") +
                         f"S {m.success_pct:.1f} % C {np.nan_to_num(m.conformance_pct):.1f} % "
                         f"I {np.nan_to_num(m.intervention_pct):.1f} % T {m.completion_s:.1f} s")
        m = results[0]
        self.last_metrics = m
        for key in ("success_pct", "conformance_pct", "intervention_pct", "completion_s"):
            self.logger.record(f"eval/{key}", float(np.nan_to_num(getattr(m, key))))
        s = float(np.mean([score(r) for r in results]))
        line = f"eval at {self.num_timesteps} steps ({self.wall_time_s():.0f} s): " + "; ".join(parts)
        self._say(line)  # above the bar, or to the log: background runs (--no-progress) still show progress
        if self.best_score is None or s > self.best_score:
            self.best_score = s
            self.best_path = sibling(self.out, "best")
            try:
                self.save(self.model, self.best_path, extra={"eval": m.to_dict(), "eval_score": s,
                                                             "eval_by_size": {str(n): r.to_dict()
                                                                              for n, r in zip(sizes, results)}})
            except OSError as exc:
                self._say(f"could not write {self.best_path}: {exc.strerror or exc}; training goes on")

    def _say(self, line: str) -> None:
        if self._bar is not None:
            self._bar.write(line)
        else:
            self.log_fn(line)

    def rescue(self, model) -> Path:
        """Save the model somewhere writable after ``--out``'s folder refused it: its checkpoint name, else
        the system's temporary folder. Returns where it went."""
        import tempfile

        for path in (sibling(self.out, "ckpt"), Path(tempfile.gettempdir()) / self.out.name):
            try:
                self.save(model, path)
                return path
            except OSError:
                continue
        raise ValueError(f"could not write {self.out} nor any fallback; the run is lost")

    def save(self, model, path: Path, extra: dict | None = None) -> None:
        meta = dict(self.meta, timesteps=int(model.num_timesteps), wall_time_s=round(self.wall_time_s(), 1),
                    saved=_dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"), **(extra or {}))
        if self.best_score is not None and not math.isnan(self.best_score):
            meta.setdefault("best_eval_score", self.best_score)
        save_model(model, path, meta)
