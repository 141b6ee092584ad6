"""Imitation warm start: behaviour cloning of the graph actor on a baseline controller (the teacher), DAgger rounds
on the learner's own states, a value fit, then an imitation term in PPO whose weight decays to 0.

A small loop of our own: the ``imitation`` library pins stable-baselines3 ~2.2.1 and gymnasium ~0.29, older than
what this package needs. The teacher is a :mod:`corridorsb3.control` controller, which acts from the local
observation alone, like the actor, so cloning it keeps execution decentralised.

Every hyperparameter is a field of :class:`~corridorsb3.learn.train_config.WarmStartConfig`, the ``warm_start``
mapping of a training config.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np
import torch as th
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.policies import BasePolicy

from ..sim.codec import ObservationCodec
from .train_config import WarmStartConfig

def actor_mean(policy, obs: th.Tensor) -> th.Tensor:
    """The actor's mean action ``(B, 2)`` (what ``predict(..., deterministic=True)`` flies, before clipping)."""
    # BasePolicy's, with the actor's extractor: ActorCriticPolicy's would also run the critic's when separate.
    features = BasePolicy.extract_features(policy, obs, policy.pi_features_extractor)
    return policy.action_net(policy.mlp_extractor.forward_actor(features))


def _value_parameters(policy) -> list[th.nn.Parameter]:
    """The critic's own parameters: the actor is left as cloned (a shared extractor is not touched)."""
    params = list(policy.mlp_extractor.value_net.parameters()) + list(policy.value_net.parameters())
    if not policy.share_features_extractor:
        params += list(policy.vf_features_extractor.parameters())
    return params


class Demonstrations:
    """States and the teacher's actions on them: ``obs`` ``(M, obs_dim)`` as the policy reads them (the critic
    block included), ``actions`` ``(M, 2)``."""

    def __init__(self, obs_dim: int) -> None:
        self.obs = np.zeros((0, obs_dim), dtype=np.float32)
        self.actions = np.zeros((0, 2), dtype=np.float32)

    def add(self, obs: np.ndarray, actions: np.ndarray) -> None:
        self.obs = np.concatenate([self.obs, obs.astype(np.float32)])
        self.actions = np.concatenate([self.actions, actions.astype(np.float32)])

    def __len__(self) -> int:
        return self.obs.shape[0]


#: Every HELD_OUT_EVERY-th episode copy of the vector (copy index ``k % HELD_OUT_EVERY == HELD_OUT_EVERY - 1``,
#: or the last copy of a vector of 4 to 7 copies) is held out of cloning: its states measure the action error
#: out of sample. Whole copies, not rows: an aircraft's successive states, and its neighbours', are nearly alike.
#: Fewer than 4 copies hold none out (it would take a third of the data or more); their held-out figures are
#: ``None``.
HELD_OUT_EVERY = 8


def held_out_rows(sizes: Sequence[int]) -> np.ndarray:
    """``(sum(sizes),)`` bool: the sub-envs of the held-out copies (none for fewer than 4 copies)."""
    sizes = [int(n) for n in sizes]
    copy = np.repeat(np.arange(len(sizes)), sizes)
    if len(sizes) < 4:
        return np.zeros(copy.shape, bool)
    if len(sizes) < HELD_OUT_EVERY:
        return copy == len(sizes) - 1
    return copy % HELD_OUT_EVERY == HELD_OUT_EVERY - 1


@dataclass
class Rollout:
    """What :func:`collect` flew (a rollout of the vector), per step ``t`` and sub-env ``e``, for value targets.

    :param obs: ``(T, E, obs_dim)`` the observations acted on.
    :param rewards: ``(T, E)``.
    :param terminated: ``(T, E)`` bool: the sub-env's episode ended there with no future (an arrival).
    :param truncated: ``(T, E)`` bool: it ended at the time limit; its future is worth ``V(terminal_obs)``.
    :param terminal_obs: ``(K, obs_dim)`` the last observations of the truncated ends, in ``(t, e)`` order.
    :param tail_obs: ``(E, obs_dim)`` the observations after the last step (still flying: bootstrapped).
    :param mask: ``(T, E)`` bool: the rows labelled (flying aircraft).
    """

    obs: np.ndarray
    rewards: np.ndarray
    terminated: np.ndarray
    truncated: np.ndarray
    terminal_obs: np.ndarray
    tail_obs: np.ndarray
    mask: np.ndarray


def discounted_returns(rewards: np.ndarray, terminated: np.ndarray, truncated: np.ndarray,
                       truncated_values: np.ndarray, tail_values: np.ndarray, gamma: float) -> np.ndarray:
    """Return targets ``(T, E)`` as PPO bootstraps them: ``G_t = r_t + gamma * V(terminal) `` at a time-out,
    ``G_t = r_t`` at a termination, ``G_t = r_t + gamma * G_{t+1}`` otherwise, and ``G_T = V(tail)`` after the
    last step.

    :param truncated_values: ``(T, E)`` the value of each time-out's terminal observation (read only where
        ``truncated``).
    :param tail_values: ``(E,)`` the value of the observations after the last step.
    """
    ended = np.asarray(terminated, bool) | np.asarray(truncated, bool)
    out = np.zeros(np.shape(rewards), dtype=np.float64)
    g = np.asarray(tail_values, dtype=np.float64)
    for t in range(len(rewards) - 1, -1, -1):
        future = np.where(truncated[t], truncated_values[t], np.where(ended[t], 0.0, g))
        g = rewards[t] + gamma * future
        out[t] = g
    return out


def collect(venv, teacher: Callable[[np.ndarray], np.ndarray], codec: ObservationCodec, steps: int,
            learner=None, stop: Callable[[], bool] = lambda: False,
            held_out: np.ndarray | None = None) -> tuple[Demonstrations, Demonstrations, Rollout]:
    """Fly ``steps`` agent-steps on ``venv`` and label every flying aircraft's state with the teacher's action.

    :param codec: the observations' codec: the teacher reads the local part of each row.
    :param learner: the SB3 policy that flies (DAgger, or the value fit); ``None``: the teacher flies.
    :param stop: polled every step; when it turns true, what was flown so far is returned.
    :param held_out: ``(num_envs,)`` bool: sub-envs whose states go to the second data set, not the first
        (:func:`held_out_rows`); ``None``: none.
    :returns: the labelled states of the other sub-envs, those of the held-out ones, and the whole rollout.
    """
    dim = venv.observation_space.shape[0]
    obs = venv.reset()
    per_step = venv.num_envs
    n_steps = max(1, math.ceil(steps / per_step))
    kept: dict[str, list] = {k: [] for k in ("obs", "label", "mask", "reward", "term", "trunc")}
    terminal_obs = []
    for _ in range(n_steps):
        if stop() and kept["obs"]:
            break
        local = codec.local(obs)
        label = np.asarray(teacher(local), dtype=np.float32)
        if learner is None:
            action = label
        else:
            action, _ = learner.predict(obs, deterministic=False)
        new_obs, reward, done, infos = venv.step(np.clip(action, -1.0, 1.0))
        trunc = np.array([bool(d and info.get("TimeLimit.truncated", False)) for d, info in zip(done, infos)])
        terminal_obs += [infos[e]["terminal_observation"] for e in np.flatnonzero(trunc)]
        for key, value in zip(kept, (obs, label, codec.flying(local), reward, done & ~trunc, trunc)):
            kept[key].append(value)
        obs = new_obs
    rollout = Rollout(np.stack(kept["obs"]), np.stack(kept["reward"]), np.stack(kept["term"]),
                    np.stack(kept["trunc"]), np.array(terminal_obs, np.float32).reshape(-1, dim), obs,
                    np.stack(kept["mask"]))
    out = np.zeros(per_step, bool) if held_out is None else np.asarray(held_out, bool)
    labels = np.stack(kept["label"])
    sets = []
    for rows in (~out, out):
        m = rollout.mask & rows[None, :]
        data = Demonstrations(dim)
        data.add(rollout.obs[m], labels[m])
        sets.append(data)
    return sets[0], sets[1], rollout


def value_targets(policy, rollout: Rollout, gamma: float, codec: ObservationCodec | None = None) -> np.ndarray:
    """The return targets of the rollout's labelled rows, bootstrapped with ``policy``'s value estimates.

    :param codec: reads the ``done`` flag; an aircraft that has arrived stays frozen with reward 0 until its
        episode ends, so its tail is worth exactly 0 (the critic is never fitted on such states).
    """
    with th.no_grad():
        def values(o: np.ndarray) -> np.ndarray:
            if len(o) == 0:
                return np.zeros(0)
            return policy.predict_values(th.as_tensor(o, dtype=th.float32)).cpu().numpy().reshape(-1)

        at_trunc = np.zeros(rollout.rewards.shape)
        at_trunc[rollout.truncated] = values(rollout.terminal_obs)   # boolean indexing runs in (t, e) order
        tail = values(rollout.tail_obs)
    if codec is not None:
        tail = np.where(codec.flying(codec.local(rollout.tail_obs)), tail, 0.0)
    ret = discounted_returns(rollout.rewards, rollout.terminated, rollout.truncated, at_trunc, tail, gamma)
    return ret[rollout.mask].astype(np.float32)


def _regress(params: list[th.nn.Parameter], loss_of: Callable[[th.Tensor], th.Tensor], n: int, epochs: int,
             batch_size: int, learning_rate: float, rng: np.random.Generator) -> float:
    """``epochs`` shuffled passes of Adam on ``params`` over ``n`` samples, minibatch loss ``loss_of(indices)``.
    Returns the last pass's mean loss."""
    opt = th.optim.Adam(params, lr=learning_rate)
    loss_sum = 0.0
    for _ in range(epochs):
        order = rng.permutation(n)
        loss_sum, count = 0.0, 0
        for start in range(0, n, batch_size):
            idx = th.as_tensor(order[start:start + batch_size])
            loss = loss_of(idx)
            opt.zero_grad()
            loss.backward()
            opt.step()
            loss_sum += loss.item() * len(idx)
            count += len(idx)
        loss_sum /= max(count, 1)
    return loss_sum


def clone(policy, data: Demonstrations, epochs: int, batch_size: int, learning_rate: float,
          rng: np.random.Generator) -> float:
    """Behaviour cloning: ``epochs`` passes of mean-squared error between the actor's mean action and the
    teacher's, on every parameter but the critic's and ``log_std``. Returns the last pass's mean loss."""
    critic = {id(p) for p in _value_parameters(policy)} | {id(policy.log_std)}
    obs, act = th.as_tensor(data.obs), th.as_tensor(data.actions)
    return _regress([p for p in policy.parameters() if id(p) not in critic],
                    lambda idx: th.mean((actor_mean(policy, obs[idx]) - act[idx]) ** 2), len(data), epochs,
                    batch_size, learning_rate, rng)


def fit_value(policy, obs: np.ndarray, returns: np.ndarray, epochs: int, batch_size: int, learning_rate: float,
              rng: np.random.Generator) -> float:
    """Regress the value function on returns, the critic's parameters only. Returns the last pass's loss."""
    o, r = th.as_tensor(obs), th.as_tensor(returns)
    return _regress(_value_parameters(policy), lambda idx: th.mean((policy.predict_values(o[idx]).reshape(-1)
                                                                    - r[idx]) ** 2),
                    len(o), epochs, batch_size, learning_rate, rng)


def action_error(policy, data: Demonstrations) -> float | None:
    """Root-mean-square difference between the actor's clipped mean action and the teacher's (``None`` for no
    states: a zip's JSON has no NaN)."""
    if len(data) == 0:
        return None
    with th.no_grad():
        mean = actor_mean(policy, th.as_tensor(data.obs)).clamp(-1.0, 1.0)
    return float(th.sqrt(th.mean((mean - th.as_tensor(data.actions)) ** 2)))


def warm_start(model, cfg: WarmStartConfig, teacher: Callable[[np.ndarray], np.ndarray], codec: ObservationCodec,
               gamma: float, seed: int, sizes: Sequence[int] | None = None, log: Callable[[str], None] = print,
               stop: Callable[[], bool] = lambda: False) -> dict[str, Any]:
    """Clone the teacher into ``model.policy`` (with DAgger), then fit the value head. The actor's log std is
    left as built (``policy_kwargs.log_std_init``): cloning fits the mean only. Returns a record for the model zip:
    the agent-steps flown and the action errors, in sample (``rms_error_bc``, ``rms_error_daggerK``: on the
    states just trained on) and out of sample (``..._held_out``: on the held-out copies' states, see
    :func:`held_out_rows`; ``None`` for fewer than 4 copies).

    :param sizes: aircraft in each copy of the model's vector (default: one copy, nothing held out).
    :param stop: polled between and within the phases (a Ctrl-C): the warm start ends early, as far as it got.
    """
    policy, venv = model.policy, model.get_env()
    rng = np.random.default_rng(seed)
    th.manual_seed(seed)
    held_out = held_out_rows(sizes if sizes is not None else [venv.num_envs])
    log(f"warm start: the {cfg.teacher} flies {cfg.demo_steps} agent-steps")
    data, test, _ = collect(venv, teacher, codec, cfg.demo_steps, stop=stop, held_out=held_out)
    record: dict[str, Any] = {"teacher": cfg.teacher, "demo_steps": cfg.demo_steps,
                              "held_out_states": len(test)}
    record["rms_error_before"] = action_error(policy, data)
    loss = clone(policy, data, cfg.bc_epochs, cfg.bc_batch_size, cfg.bc_learning_rate, rng)
    record["rms_error_bc"] = action_error(policy, data)
    record["rms_error_bc_held_out"] = action_error(policy, test)
    log(f"warm start: cloned {cfg.teacher} on {len(data)} states, loss {loss:.4f}, action error "
        f"{record['rms_error_before']:.3f} -> {record['rms_error_bc']:.3f} "
        f"(held-out teacher states: {_fmt(record['rms_error_bc_held_out'])})")
    for k in range(cfg.dagger_rounds):
        if stop():
            record["stopped"] = True
            return record
        more, more_test, _ = collect(venv, teacher, codec, cfg.dagger_steps, learner=policy, stop=stop,
                                     held_out=held_out)
        before = action_error(policy, more)
        record[f"rms_error_dagger{k + 1}_before_held_out"] = action_error(policy, more_test)
        data.add(more.obs, more.actions)
        clone(policy, data, cfg.bc_epochs, cfg.bc_batch_size, cfg.bc_learning_rate, rng)
        record[f"rms_error_dagger{k + 1}"] = after = action_error(policy, more)
        record[f"rms_error_dagger{k + 1}_held_out"] = action_error(policy, more_test)
        log(f"warm start: DAgger round {k + 1}: {len(more)} learner states, action error on them "
            f"{before:.3f} -> {after:.3f} (held-out learner states: "
            f"{_fmt(record[f'rms_error_dagger{k + 1}_before_held_out'])} -> "
            f"{_fmt(record[f'rms_error_dagger{k + 1}_held_out'])})")
    if cfg.value_steps > 0 and not stop():
        _, _, rollout = collect(venv, teacher, codec, cfg.value_steps, learner=policy, stop=stop)
        obs = rollout.obs[rollout.mask]
        # The targets bootstrap from the critic at time-outs and at the tail; an unfitted critic's guesses
        # would stay in them, so the targets are recomputed after each round of fitting.
        loss = float("nan")
        for r in range(cfg.value_rounds):
            if stop():
                record["stopped"] = True
                break
            returns = value_targets(policy, rollout, gamma, codec)
            loss = fit_value(policy, obs, returns, cfg.value_epochs, cfg.bc_batch_size, cfg.bc_learning_rate, rng)
        record["value_loss"] = loss
        log(f"warm start: value fit on {len(obs)} returns of the cloned policy, {cfg.value_rounds} rounds, "
            f"loss {loss:.3f}")
    record["steps_flown"] = int(cfg.demo_steps + cfg.dagger_rounds * cfg.dagger_steps + cfg.value_steps)
    return record


def _fmt(error: float | None) -> str:
    return "none held out" if error is None else f"{error:.3f}"


class ImitationTerm(BaseCallback):
    """The imitation term in PPO: after each PPO update, ``imitation_batches`` gradient steps of
    ``weight * MSE(actor mean, teacher action)`` on the rollout's own states (so the teacher keeps labelling the
    learner's states, as in DAgger), with the weight of :meth:`WarmStartConfig.weight_at` for the run's agent-steps
    so far (a resumed stage continues the schedule).

    After the update, not before: the rollout's log-probabilities were stored by the policy that flew it, so PPO's
    ratios start at 1 and its ``approx_kl`` and ``clip_fraction`` measure PPO alone; the next rollout is flown
    (and its values estimated) by the policy the term left. :class:`ImitationPPO` calls :meth:`after_update`.

    :param on_weight: told the weight of the schedule at each change of the run's agent-steps (what a zip saved then
        records: :meth:`~corridorsb3.learn.callbacks.ModelSaver.record_imitation_weight`).
    """

    def __init__(self, cfg: WarmStartConfig, teacher: Callable[[np.ndarray], np.ndarray],
                 codec: ObservationCodec, batch_size: int, seed: int,
                 on_weight: Callable[[float], None] | None = None) -> None:
        super().__init__()
        self.cfg, self.teacher, self.codec = cfg, teacher, codec
        self.batch_size = int(batch_size)
        self.rng = np.random.default_rng(seed)
        self.on_weight = on_weight

    def weight(self, timesteps: int) -> float:
        """The schedule's weight at ``timesteps``, told to ``on_weight``."""
        weight = self.cfg.weight_at(int(timesteps))
        if self.on_weight is not None:
            self.on_weight(weight)
        return weight

    def _on_training_start(self) -> None:
        self.weight(self.model.num_timesteps)

    def _on_step(self) -> bool:
        return True

    def _on_rollout_end(self) -> None:
        self.weight(self.model.num_timesteps)

    def after_update(self, model) -> None:
        """The term's gradient steps on ``model``'s policy, from the rollout the update just used."""
        weight = self.weight(model.num_timesteps)
        if weight <= 0.0:
            return
        policy = model.policy
        obs = model.rollout_buffer.observations.reshape(-1, policy.observation_space.shape[0])
        local = self.codec.local(obs)
        rows = np.flatnonzero(self.codec.flying(local))
        if rows.size == 0:
            return
        label = th.as_tensor(np.asarray(self.teacher(local[rows]), dtype=np.float32))
        o = th.as_tensor(obs[rows])
        policy.set_training_mode(True)
        for _ in range(self.cfg.imitation_batches):
            idx = th.as_tensor(self.rng.integers(0, rows.size, min(self.batch_size, rows.size)))
            loss = weight * th.mean((actor_mean(policy, o[idx]) - label[idx]) ** 2)
            policy.optimizer.zero_grad()
            loss.backward()
            th.nn.utils.clip_grad_norm_(policy.parameters(), model.max_grad_norm)
            policy.optimizer.step()
        policy.set_training_mode(False)


class ImitationPPO(PPO):
    """SB3's PPO, with :attr:`imitation` (an :class:`ImitationTerm`, or ``None``) applied after each update.

    With ``imitation`` ``None`` or at weight 0 it is PPO, update for update.
    """

    imitation: ImitationTerm | None = None

    def _excluded_save_params(self) -> list[str]:
        return super()._excluded_save_params() + ["imitation"]  # the teacher and the saver's card: not the zip's

    def train(self) -> None:
        super().train()
        if self.imitation is not None:
            self.imitation.after_update(self)
