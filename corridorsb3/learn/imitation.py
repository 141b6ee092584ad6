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
from typing import Any, Callable

import numpy as np
import torch as th
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.policies import BasePolicy

from ..sim.observation import ObservationLayout
from .train_config import TEACHERS, WarmStartConfig  # noqa: F401  (re-exported)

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


def flying(obs: np.ndarray, layout: ObservationLayout) -> np.ndarray:
    """Rows of aircraft still flying (the vector's finished ones carry the done flag)."""
    return obs[:, layout.ego_slices["done"].start] < 0.5


def collect(venv, teacher: Callable[[np.ndarray], np.ndarray], layout: ObservationLayout, steps: int,
            learner=None, gamma: float | None = None,
            stop: Callable[[], bool] = lambda: False) -> tuple[Demonstrations, np.ndarray | None]:
    """Fly ``steps`` agent-steps on ``venv`` and label every flying aircraft's state with the teacher's action.

    :param learner: the SB3 policy that flies (DAgger, or the value fit); ``None``: the teacher flies.
    :param gamma: also return each labelled state's discounted return (the tail bootstrapped with the learner's
        value estimate); needs ``learner``.
    :param stop: polled every step; when it turns true, what was flown so far is returned.
    """
    data = Demonstrations(venv.observation_space.shape[0])
    obs = venv.reset()
    per_step = venv.num_envs
    n_steps = max(1, math.ceil(steps / per_step))
    keep_obs, keep_act, keep_rew, keep_done, keep_mask = [], [], [], [], []
    for _ in range(n_steps):
        if stop() and keep_obs:
            break
        local = obs[:, :layout.size]
        label = np.asarray(teacher(local), dtype=np.float32)
        mask = flying(local, layout)
        if learner is None:
            action = label
        else:
            action, _ = learner.predict(obs, deterministic=False)
        new_obs, reward, done, _ = venv.step(np.clip(action, -1.0, 1.0))
        for kept, value in zip((keep_obs, keep_act, keep_mask, keep_rew, keep_done), (obs, label, mask, reward, done)):
            kept.append(value)
        obs = new_obs
    mask = np.stack(keep_mask)
    data.add(np.stack(keep_obs)[mask], np.stack(keep_act)[mask])
    if gamma is None:
        return data, None
    with th.no_grad():
        tail = learner.predict_values(learner.obs_to_tensor(obs)[0]).cpu().numpy().reshape(-1)
    ret = np.zeros((len(keep_rew), per_step))
    g = tail
    for t in range(len(keep_rew) - 1, -1, -1):
        g = keep_rew[t] + gamma * (1.0 - keep_done[t]) * g
        ret[t] = g
    return data, ret[mask].astype(np.float32)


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


def action_error(policy, data: Demonstrations) -> float:
    """Root-mean-square difference between the actor's clipped mean action and the teacher's."""
    with th.no_grad():
        mean = actor_mean(policy, th.as_tensor(data.obs)).clamp(-1.0, 1.0)
    return float(th.sqrt(th.mean((mean - th.as_tensor(data.actions)) ** 2)))


def warm_start(model, cfg: WarmStartConfig, teacher: Callable[[np.ndarray], np.ndarray], layout: ObservationLayout,
               gamma: float, seed: int, log: Callable[[str], None] = print,
               stop: Callable[[], bool] = lambda: False) -> dict[str, Any]:
    """Clone the teacher into ``model.policy`` (with DAgger), reset the actor's log_std, fit the value head.
    Returns a record for the model zip: the agent-steps flown and the action errors.

    :param stop: polled between and within the phases (a Ctrl-C): the warm start ends early, as far as it got.
    """
    policy, venv = model.policy, model.get_env()
    rng = np.random.default_rng(seed)
    th.manual_seed(seed)
    log(f"warm start: the {cfg.teacher} flies {cfg.demo_steps} agent-steps")
    data, _ = collect(venv, teacher, layout, cfg.demo_steps, stop=stop)
    record: dict[str, Any] = {"teacher": cfg.teacher, "demo_steps": cfg.demo_steps}
    record["rms_error_before"] = action_error(policy, data)
    loss = clone(policy, data, cfg.bc_epochs, cfg.bc_batch_size, cfg.bc_learning_rate, rng)
    record["rms_error_bc"] = action_error(policy, data)
    log(f"warm start: cloned {cfg.teacher} on {len(data)} states, loss {loss:.4f}, "
        f"action error {record['rms_error_before']:.3f} -> {record['rms_error_bc']:.3f}")
    with th.no_grad():
        policy.log_std.fill_(cfg.log_std)
    for k in range(cfg.dagger_rounds):
        if stop():
            record["stopped"] = True
            return record
        more, _ = collect(venv, teacher, layout, cfg.dagger_steps, learner=policy, stop=stop)
        before = action_error(policy, more)
        data.add(more.obs, more.actions)
        clone(policy, data, cfg.bc_epochs, cfg.bc_batch_size, cfg.bc_learning_rate, rng)
        record[f"rms_error_dagger{k + 1}"] = after = action_error(policy, more)
        log(f"warm start: DAgger round {k + 1}: {len(more)} learner states, action error on them "
            f"{before:.3f} -> {after:.3f}")
    if cfg.value_steps > 0 and not stop():
        flown, returns = collect(venv, teacher, layout, cfg.value_steps, learner=policy, gamma=gamma, stop=stop)
        loss = fit_value(policy, flown.obs, returns, cfg.value_epochs, cfg.bc_batch_size, cfg.bc_learning_rate, rng)
        record["value_loss"] = loss
        log(f"warm start: value fit on {len(flown)} returns of the cloned policy, loss {loss:.3f}")
    with th.no_grad():
        policy.log_std.fill_(cfg.log_std)
    record["steps_flown"] = int(cfg.demo_steps + cfg.dagger_rounds * cfg.dagger_steps + cfg.value_steps)
    return record


class ImitationTerm(BaseCallback):
    """The imitation term in PPO: after each rollout, ``imitation_batches`` gradient steps of
    ``weight * MSE(actor mean, teacher action)`` on the rollout's own states (so the teacher keeps labelling the
    learner's states, as in DAgger), with the weight of :meth:`WarmStartConfig.weight_at` for the run's agent-steps
    so far (a resumed stage continues the schedule).

    :param meta: the run's model description; ``imitation_weight`` in it follows the schedule (what a zip saved
        now records).
    """

    def __init__(self, cfg: WarmStartConfig, teacher: Callable[[np.ndarray], np.ndarray],
                 layout: ObservationLayout, batch_size: int, seed: int, meta: dict[str, Any] | None = None) -> None:
        super().__init__()
        self.cfg, self.teacher, self.layout = cfg, teacher, layout
        self.batch_size = int(batch_size)
        self.rng = np.random.default_rng(seed)
        self.meta = meta if meta is not None else {}

    def _on_training_start(self) -> None:
        self.meta["imitation_weight"] = self.cfg.weight_at(int(self.model.num_timesteps))

    def _on_step(self) -> bool:
        return True

    def _on_rollout_end(self) -> None:
        weight = self.cfg.weight_at(int(self.model.num_timesteps))
        self.meta["imitation_weight"] = weight
        if weight <= 0.0:
            return
        policy = self.model.policy
        obs = self.model.rollout_buffer.observations.reshape(-1, policy.observation_space.shape[0])
        local = obs[:, :self.layout.size]
        rows = np.flatnonzero(flying(local, self.layout))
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
            th.nn.utils.clip_grad_norm_(policy.parameters(), self.model.max_grad_norm)
            policy.optimizer.step()
