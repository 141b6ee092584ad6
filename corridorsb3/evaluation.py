"""Running a policy over seeded episodes, in batches of envs stepped in lockstep, and recording them."""

from __future__ import annotations

from typing import Any, Callable, Mapping

import numpy as np

from .env import CorridorEnv, make_env
from .scenario import Scenario
from .trajectories import Trajectories, concatenate

Policy = Callable[[np.ndarray], np.ndarray]

#: Independent seed streams: evaluation episodes never reuse a training copy's seed.
EVAL_STREAM = 1
TRAINING_EVAL_STREAM = 2


def derive_seed(*parts: int) -> int:
    """A 32-bit seed from integers, through numpy's SeedSequence (well mixed, reproducible)."""
    return int(np.random.SeedSequence([int(p) for p in parts]).generate_state(1)[0])


def episode_seed(seed: int, episode: int, stream: int = EVAL_STREAM) -> int:
    """The env seed of evaluation episode ``episode`` of run ``seed``; independent of the batch size."""
    return derive_seed(stream, seed, episode)


def run_episodes(policy: Policy, scenario: str | Scenario, n_agents: int, episodes: int, seed: int = 0,
                 batch_envs: int = 20, env_kwargs: Mapping[str, Any] | None = None,
                 stream: int = EVAL_STREAM, on_batch: Callable[[int], None] | None = None) -> Trajectories:
    """Fly ``episodes`` episodes with ``policy`` and record them.

    :param policy: maps observations ``(B, size)`` to actions ``(B, 2)``; called once per step for all active
        aircraft of all envs of a batch.
    :param batch_envs: envs stepped together (the policy sees up to ``batch_envs * n_agents`` rows).
    :param on_batch: called with the number of episodes finished after each batch (for progress bars).
    """
    if episodes < 1:
        raise ValueError(f"episodes must be >= 1, got {episodes}")
    kw = dict(env_kwargs or {})
    envs = [make_env(scenario, n_agents=n_agents, **kw) for _ in range(min(batch_envs, episodes))]
    parts = []
    done = 0
    while done < episodes:
        b = min(len(envs), episodes - done)
        parts.append(_run_batch(policy, envs[:b], [episode_seed(seed, done + k, stream) for k in range(b)]))
        done += b
        if on_batch is not None:
            on_batch(done)
    return concatenate(parts)


def _run_batch(policy: Policy, envs: list[CorridorEnv], seeds: list[int]) -> Trajectories:
    b, n = len(envs), envs[0].n_agents
    t_max = envs[0].config.n_steps
    pos = np.zeros((b, t_max + 1, n, 2))
    heading = np.zeros((b, t_max + 1, n))
    speed = np.zeros((b, t_max + 1, n))
    active = np.zeros((b, t_max + 1, n), dtype=bool)
    obs = []
    for k, (env, s) in enumerate(zip(envs, seeds)):
        o, _ = env.reset(seed=s)
        obs.append(o)
    _record(envs, 0, pos, heading, speed, active)
    for t in range(1, t_max + 1):
        rows, owners = [], []
        for k, env in enumerate(envs):
            for a in env.agents:
                rows.append(obs[k][a])
                owners.append((k, a))
        if rows:
            actions = np.asarray(policy(np.stack(rows)), dtype=float)
            per_env: list[dict] = [{} for _ in envs]
            for (k, a), act in zip(owners, actions):
                per_env[k][a] = act
            for k, env in enumerate(envs):
                if env.agents:
                    obs[k] = env.step(per_env[k])[0]
        _record(envs, t, pos, heading, speed, active)
    r = max(len(rt.corridors) for env in envs for rt in env.routes)
    route = np.full((b, n, r), -1, dtype=int)
    goal = np.full((b, n, 2), np.nan)
    for k, env in enumerate(envs):
        for i, rt in enumerate(env.routes):
            route[k, i, :len(rt.corridors)] = rt.corridors
            if rt.goal is not None:
                goal[k, i] = env.goals[rt.goal]
    cfg = envs[0].config
    return Trajectories(
        dt=cfg.dt_s, sep_min_m=cfg.separation_m, goal_radius_m=cfg.goal_radius_m,
        metering_interval_s=cfg.metering_interval_s, v_max_mps=cfg.aircraft.v_max_mps,
        pos=pos, heading=heading, speed=speed, active=active,
        arrival_step=np.stack([env.arrival_step for env in envs]),
        corridors=np.stack([env.corridors for env in envs]), route=route, goal=goal,
    )


def _record(envs: list[CorridorEnv], t: int, pos, heading, speed, active) -> None:
    for k, env in enumerate(envs):
        pos[k, t] = env.pos
        heading[k, t] = env.heading
        speed[k, t] = env.speed
        active[k, t] = env.active


class SB3Policy:
    """Deterministic actions of a stable-baselines3 policy, as a :data:`Policy` (no gradient, clipped)."""

    def __init__(self, policy) -> None:
        self.policy = policy

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        import torch as th

        with th.no_grad():
            act = self.policy._predict(th.as_tensor(obs, dtype=th.float32), deterministic=True)
        return np.clip(act.cpu().numpy(), -1.0, 1.0)
