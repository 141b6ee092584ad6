"""The jobs done while PPO learns, one SB3 callback each, combined with ``CallbackList`` by
:func:`corridorsb3.learn.training.train`: progress bar, periodic evaluation with best-model keeping, timed checkpoints,
the wall-time budget and clean stops on SIGINT/SIGTERM. They share a :class:`RunClock` and a :class:`ModelSaver`.
"""

from __future__ import annotations

import datetime as _dt
import math
import signal
import sys
import tempfile
import time
from pathlib import Path
from typing import Any, Callable

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback

from ..envs.spec import EnvSpec

from .card import ModelCard
from .modelio import save_model


def sibling(path: Path, tag: str) -> Path:
    """``runs/x.zip`` -> ``runs/x.{tag}.zip``."""
    return path.with_name(f"{path.stem}.{tag}{path.suffix}")


def score(metrics) -> float:
    """Model selection: success % plus conformance %, each 0..100."""
    return float(metrics.success_pct) + float(np.nan_to_num(metrics.conformance_pct))


def cells_score(scenario: str, rows: dict[int, dict]) -> tuple[float, int]:
    """``(score, cells)``: :func:`corridorsb3.analysis.paper.selection_key` as one number that orders the same way,
    the cells met plus the tie-break S + C - I (-100 to 200 per size) mapped into ``[0, 1)``."""
    from ..analysis.paper import selection_key

    met, tie = selection_key(scenario, rows)
    span = 300.0 * len(rows)
    return met + (tie + 100.0 * len(rows)) / (span + 1.0), met


class RunClock:
    """Wall time of a run, all its resumed stages included: ``before_s`` plus the time since :meth:`start`."""

    def __init__(self, before_s: float) -> None:
        self.before_s = before_s
        self.t0 = time.time()

    def start(self) -> None:
        self.t0 = time.time()

    def wall_time_s(self) -> float:
        return self.before_s + (time.time() - self.t0)


class ModelSaver:
    """Writes the model with its ``corridorsb3.json``, its :class:`~corridorsb3.learn.card.ModelCard` with the
    timesteps, wall time, save time and the best evaluation score so far, atomically
    (:func:`corridorsb3.learn.modelio.save_model`).

    :param card: the run's card; what the run learns later (the warm start's record, the imitation weight) is set on
        :attr:`card` before the next save.
    :param log: where a failed save mid-run is reported (training goes on).
    """

    def __init__(self, card: ModelCard, out: Path, clock: RunClock, log: Callable[[str], None]) -> None:
        self.card, self.out, self.clock, self.log = card, out, clock, log
        self.best_score: float | None = None
        self.best_path: Path | None = None

    def record_imitation_weight(self, weight: float) -> None:
        """The imitation term's weight now, which the next save records."""
        self.card = self.card.with_imitation_weight(weight)

    def save(self, model, path: Path, extra: dict | None = None) -> None:
        """:param extra: a ``.best.zip``'s evaluation: ``eval``, ``eval_score`` and ``eval_by_size``."""
        best = self.best_score if self.best_score is not None and not math.isnan(self.best_score) else None
        save_model(model, path, self.card.saved_at(
            int(model.num_timesteps), round(self.clock.wall_time_s(), 1),
            _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"), best_eval_score=best, evaluation=extra))

    def try_save(self, model, path: Path, extra: dict | None = None) -> None:
        """:meth:`save`, reporting an ``OSError`` instead of raising: a folder that became unwritable must not
        end the run."""
        try:
            self.save(model, path, extra)
        except OSError as exc:
            self.log(f"could not write {path}: {exc.strerror or exc}; training goes on")

    def rescue(self, model) -> Path:
        """Save the model somewhere writable after ``out``'s folder refused it: its checkpoint name, else the
        system's temporary folder. Returns where it went."""
        for path in (sibling(self.out, "ckpt"), Path(tempfile.gettempdir()) / self.out.name):
            try:
                self.save(model, path)
                return path
            except OSError:
                continue
        raise ValueError(f"could not write {self.out} nor any fallback; the run is lost")


class RolloutSignal(BaseCallback):
    """A learning signal per rollout, long before the first evaluation: the mean reward of the aircraft episodes
    that ended in it, the share of them that arrived (the rest timed out), and the share of flying aircraft-steps
    in a loss of separation (nearest sensed aircraft closer than the minimum, from the observations the policy
    saw). Logged as ``rollout/episode_reward``, ``rollout/arrival_rate`` and ``rollout/los_share`` for
    TensorBoard (beside SB3's ``rollout/ep_rew_mean`` over 100 episodes); :attr:`last` holds the latest for the
    progress bar (a rollout in which no episode ended keeps the previous reward and arrival rate).

    :param codec: the observations' codec (the done flag, the nearest sensed aircraft).
    :param separation_m: the separation minimum.
    """

    def __init__(self, codec, separation_m: float) -> None:
        super().__init__(verbose=0)
        self.codec, self.sep = codec, float(separation_m)
        self.last: dict[str, float] | None = None
        self._rewards: list[float] = []
        self._arrived = 0
        self._ended = 0

    def _on_rollout_start(self) -> None:
        self._rewards, self._arrived, self._ended = [], 0, 0

    def _on_step(self) -> bool:
        infos = self.locals["infos"]
        for e in np.flatnonzero(self.locals["dones"]):   # every step of training: only the ended sub-envs
            self._ended += 1
            self._arrived += not infos[e].get("TimeLimit.truncated", False)
            if "episode" in infos[e]:
                self._rewards.append(float(infos[e]["episode"]["r"]))
        return True

    def _on_rollout_end(self) -> None:
        obs = self.model.rollout_buffer.observations.reshape(-1, self.model.observation_space.shape[0])
        flying = self.codec.flying(obs)
        near, present = self.codec.neighbours_m(obs)
        los = flying & present & (np.hypot(near[:, 0], near[:, 1]) < self.sep)
        # A rollout in which no episode ended (300 s episodes, 256-step rollouts) keeps the last R and arr.
        self.last = dict(self.last or {}, los_share=float(los.sum() / max(flying.sum(), 1)))
        if self._ended:
            self.last["arrival_rate"] = self._arrived / self._ended
        if self._rewards:
            self.last["reward"] = float(np.mean(self._rewards))
        for key, tag in (("arrival_rate", "arrival_rate"), ("los_share", "los_share"), ("reward", "episode_reward")):
            if key in self.last:
                self.logger.record(f"rollout/{tag}", self.last[key])


class ProgressBar(BaseCallback):
    """A tqdm bar of agent-steps with the speed, the last rollout's learning signal (:class:`RolloutSignal`: mean
    episode reward R, arrivals, losses of separation) and the last evaluation's S and C. Its time left honours the
    wall-time budget.

    :param desc: the bar's label.
    :param total: the run's target agent-steps; the bar shows the first rollout boundary past it, where PPO
        actually stops.
    :param last_metrics: returns the last evaluation's metrics, or ``None``.
    :param signal: the run's :class:`RolloutSignal`, or ``None``.
    :param clock: the run's clock and ``max_wall_s`` its budget (``None``: none), for the time left.
    """

    BAR_FORMAT = "{desc}: {percentage:3.0f}%|{bar}| {n_fmt}/{total_fmt} [{elapsed}, {rate_fmt}{postfix}]"

    def __init__(self, desc: str, total: int, last_metrics: Callable[[], Any], signal: RolloutSignal | None = None,
                 clock: RunClock | None = None, max_wall_s: float | None = None) -> None:
        super().__init__(verbose=0)
        self.desc, self.total, self.last_metrics = desc, total, last_metrics
        self.signal, self.clock, self.max_wall_s = signal, clock, max_wall_s
        self.bar = None

    def _on_training_start(self) -> None:
        from tqdm.auto import tqdm

        self._t0, self._start_steps = time.time(), self.num_timesteps
        rollout = int(self.model.n_steps) * int(self.model.n_envs)
        self.end = self.num_timesteps + -(-(self.total - self.num_timesteps) // rollout) * rollout
        self.bar = tqdm(total=self.end, initial=self.num_timesteps, unit="step", dynamic_ncols=True, desc=self.desc,
                        bar_format=self.BAR_FORMAT)

    def time_left_s(self) -> float | None:
        """The smaller of the steps' time left at the speed so far and the budget's; ``None`` before any step."""
        done = self.num_timesteps - self._start_steps
        if done <= 0:
            return None
        left = (self.end - self.num_timesteps) / done * (time.time() - self._t0)
        if self.max_wall_s is not None and self.clock is not None:
            left = min(left, max(self.max_wall_s - self.clock.wall_time_s(), 0.0))
        return left

    def _on_step(self) -> bool:
        if self.n_calls % 20:  # redrawing every step costs more than the step
            return True
        self.bar.n = self.num_timesteps
        post = {}
        left = self.time_left_s()
        if left is not None:
            post["left"] = str(_dt.timedelta(seconds=int(left)))
        sig = self.signal.last if self.signal is not None else None
        if sig:
            if "reward" in sig:
                post["R"] = f"{sig['reward']:.1f}"
            if "arrival_rate" in sig:
                post["arr"] = f"{100 * sig['arrival_rate']:.0f}%"
            post["LoS"] = f"{100 * sig['los_share']:.1f}%"
        m = self.last_metrics()
        if m is not None:
            post.update(S=f"{m.success_pct:.0f}%", C=f"{m.conformance_pct:.0f}%")
        self.bar.set_postfix(post, refresh=False)
        self.bar.refresh()
        return True

    def _on_training_end(self) -> None:
        self.bar.n = self.num_timesteps
        self.bar.close()

    def write(self, line: str) -> None:
        """A line above the bar (before the bar exists, as the warm start writes: a plain line on stderr)."""
        from tqdm.auto import tqdm

        tqdm.write(line, file=sys.stderr)


class PeriodicEvaluation(BaseCallback):
    """Every ``eval_freq`` agent-steps: evaluate the deterministic policy on the training-evaluation seed stream
    at each fleet size of the run, log S, C, I and T, and save ``out.best.zip`` when the score improves.

    :param sizes: fleet sizes to evaluate (the training sizes, or the run's ``eval_agents``).
    :param eval_score: ``success-conformance``, the mean :func:`score` over the sizes, or ``paper-cells``,
        :func:`corridorsb3.analysis.paper.selection_key` (cells met, then S + C - I) folded into one number.
    :param env: the run's scenario parameters and env overrides (:class:`~corridorsb3.envs.spec.EnvSpec`).
    :param report: where the evaluation line goes.
    """

    def __init__(self, scenario: str, sizes: list[int], eval_freq: int, eval_episodes: int, seed: int,
                 env: EnvSpec, deconfliction: str, saver: ModelSaver, report: Callable[[str], None],
                 eval_score: str = "success-conformance") -> None:
        super().__init__(verbose=0)
        self.eval_score = eval_score
        self.scenario, self.sizes, self.eval_freq, self.eval_episodes = scenario, sizes, eval_freq, eval_episodes
        self.seed, self.env, self.deconfliction = seed, env, deconfliction
        self.saver, self.report = saver, report
        self.last_metrics = None

    def _on_training_start(self) -> None:
        self._next_eval = (self.num_timesteps // self.eval_freq + 1) * self.eval_freq

    def _on_step(self) -> bool:
        if self.num_timesteps >= self._next_eval:
            self._next_eval += self.eval_freq
            self.evaluate()
        return True

    def evaluate(self) -> None:
        from ..analysis.evaluation import TRAINING_EVAL_STREAM, SB3Policy, run_episodes
        from ..analysis.metrics import compute_metrics

        policy = self.model.policy
        policy.set_training_mode(False)
        results, parts = [], []
        for n in self.sizes:
            m = compute_metrics(run_episodes(SB3Policy(policy), self.scenario, n, self.eval_episodes,
                                             seed=self.seed, env=self.env, stream=TRAINING_EVAL_STREAM,
                                             deconfliction=self.deconfliction))
            results.append(m)
            parts.append((f"N={n} " if len(self.sizes) > 1 else "") +
                         f"S {m.success_pct:.1f} % C {np.nan_to_num(m.conformance_pct):.1f} % "
                         f"I {np.nan_to_num(m.intervention_pct):.1f} % T {m.completion_s:.1f} s")
        m = results[0]
        self.last_metrics = m
        for key in ("success_pct", "conformance_pct", "intervention_pct", "completion_s"):
            self.logger.record(f"eval/{key}", float(np.nan_to_num(getattr(m, key))))  # the first size's
            for n, r in zip(self.sizes, results):  # each size by name: what the learning curves read
                self.logger.record(f"eval_n{n}/{key}", float(np.nan_to_num(getattr(r, key))))
        if self.eval_score == "paper-cells":
            s, cells = cells_score(self.scenario, {n: r.to_dict() for n, r in zip(self.sizes, results)})
            self.logger.record("eval/paper_cells", cells)
            parts.append(f"{cells} Table 1 cells")
        else:
            s = float(np.mean([score(r) for r in results]))
        self.report(f"eval at {self.num_timesteps} steps ({self.saver.clock.wall_time_s():.0f} s): " + "; ".join(parts))
        saver = self.saver
        if saver.best_score is None or s > saver.best_score:
            saver.best_score = s
            saver.best_path = sibling(saver.out, "best")
            saver.try_save(self.model, saver.best_path,
                           extra={"eval": m.to_dict(), "eval_score": s,
                                  "eval_by_size": {str(n): r.to_dict() for n, r in zip(self.sizes, results)}})


class TimedCheckpoint(BaseCallback):
    """Save ``out.ckpt.zip`` every ``every_s`` seconds of wall time."""

    def __init__(self, saver: ModelSaver, every_s: float) -> None:
        super().__init__(verbose=0)
        self.saver, self.every_s = saver, every_s

    def _on_training_start(self) -> None:
        self._last = time.time()

    def _on_step(self) -> bool:
        if time.time() - self._last >= self.every_s:
            self.saver.try_save(self.model, sibling(self.saver.out, "ckpt"))
            self._last = time.time()
        return True


class WallTimeLimit(BaseCallback):
    """Stop once the run's wall time (all stages) reaches ``limit_s``; ``reached`` tells afterwards."""

    def __init__(self, clock: RunClock, limit_s: float) -> None:
        super().__init__(verbose=0)
        self.clock, self.limit_s, self.reached = clock, limit_s, False

    def _on_step(self) -> bool:
        if self.clock.wall_time_s() >= self.limit_s:
            self.reached = True
            return False
        return True


class StepLimit(BaseCallback):
    """Stop once ``stop_at`` agent-steps (a stage's end) are learned from: at the first step of the first rollout
    that starts there or later, so that every whole rollout before it is learned from (SB3 drops a rollout that a
    callback cuts); ``reached`` tells afterwards."""

    def __init__(self, stop_at: int) -> None:
        super().__init__(verbose=0)
        self.stop_at, self.reached = int(stop_at), False

    def _on_rollout_start(self) -> None:
        self.reached = self.num_timesteps >= self.stop_at

    def _on_step(self) -> bool:
        return not self.reached


class StopFlag:
    """Context manager: SIGINT and SIGTERM during training set ``signum`` instead of killing the process
    mid-save (in the main thread only; a Ray Tune trial's thread leaves signals to its runner)."""

    def __init__(self) -> None:
        self.signum: int | None = None
        self._old: dict[int, Any] = {}

    def __enter__(self) -> "StopFlag":
        import threading

        if threading.current_thread() is not threading.main_thread():
            return self
        for sig in (signal.SIGINT, signal.SIGTERM):
            self._old[sig] = signal.signal(sig, self._handle)
        return self

    def _handle(self, signum, frame) -> None:
        self.signum = signum

    def __exit__(self, *exc) -> None:
        for sig, old in self._old.items():
            signal.signal(sig, old)


class StopOnSignal(BaseCallback):
    """End training at the next step after :class:`StopFlag` caught a signal."""

    def __init__(self, flag: StopFlag) -> None:
        super().__init__(verbose=0)
        self.flag = flag

    def _on_step(self) -> bool:
        return self.flag.signum is None
