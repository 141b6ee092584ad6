"""The training vector: every aircraft of every env copy is one sub-env of one shared policy.

:func:`make_vec_env` builds it on one of two backends with the same transitions:

- ``"batched"`` (default): :class:`corridorsb3.envs.fleet_vec.FleetVecEnv`, an SB3 ``VecEnv`` written directly on
  the batched engine; one ``Fleet.step`` per vector step.
- ``"supersuit"``: the reference path, and the way to train on any other PettingZoo ``ParallelEnv``. Built as
  ``pettingzoo_env_to_vec_env_v1`` -> ``concat_vec_envs_v1(base_class="stable_baselines3")`` ->
  ``VecMonitor``, with the fixes that today's releases need (``docs/stack-pitfalls.md``):

- :class:`FrozenAgentsAdapter` keeps finished aircraft in the vector as frozen sub-envs (zero reward, an
  observation flagged ``done``, never terminated before the episode ends), so SuperSuit sees a fixed agent set
  and PettingZoo's env can still shrink ``agents``. SuperSuit's ``black_death_v3`` is not used: its done logic
  is wrong in 3.11.0.
- :class:`CorridorVecEnv` seeds every copy apart (SuperSuit's copies are clones that share one RNG state, and
  its per-process seeds overlap), accepts ``seed()`` from ``PPO(seed=...)``, and marks time-limit ends as
  ``TimeLimit.truncated`` so that PPO bootstraps there.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import supersuit as ss
from pettingzoo import ParallelEnv
from stable_baselines3.common.vec_env import VecMonitor
from supersuit.vector.concat_vec_env import ConcatVecEnv
from supersuit.vector.multiproc_vec import ProcConcatVec, decompress_info, numpy_deepcopy
from supersuit.vector.sb3_vector_wrapper import SB3VecEnvWrapper
from supersuit.vector.vector_constructors import vec_env_args

from .env import CorridorEnv, fleet_sizes, make_env, resolve
from .fleet_vec import SEED_STRIDE, FleetVecEnv

#: The vector backends of :func:`make_vec_env`.
BACKENDS = ("batched", "supersuit")


class FrozenAgentsAdapter(ParallelEnv):
    """A :class:`CorridorEnv` whose ``agents`` stay fixed for the whole episode.

    An aircraft that arrives gets its goal reward on arrival; afterwards it is frozen: zero reward, its
    observation is zeros with ``done = 1``, and it is terminated together with everybody else when the episode
    ends. At the time limit, aircraft still flying are truncated and those that arrived are terminated.
    """

    metadata = CorridorEnv.metadata

    def __init__(self, env: CorridorEnv) -> None:
        self.env = env
        self.possible_agents = list(env.possible_agents)
        self.agents: list[str] = []
        self.render_mode = env.render_mode
        self._arrived = np.zeros(env.n_agents, dtype=bool)
        size = env.obs_layout.size
        self._frozen_obs = np.zeros(size, dtype=np.float32)
        self._frozen_obs[env.obs_layout.ego_slices["done"]] = 1.0

    def observation_space(self, agent: str):
        return self.env.observation_space(agent)

    def action_space(self, agent: str):
        return self.env.action_space(agent)

    def reset(self, seed: int | None = None, options: dict | None = None):
        obs, infos = self.env.reset(seed=seed, options=options)
        self.agents = list(self.possible_agents)
        self._arrived[:] = False
        return obs, infos

    def step(self, actions: dict[str, Any]):
        live = {a: actions[a] for a in self.env.agents}
        obs, rew, term, trunc, info = self.env.step(live)
        for a, t in term.items():
            if t:
                self._arrived[self.env.agent_index(a)] = True
        over = not self.env.agents
        observations, rewards, terminations, truncations, infos = {}, {}, {}, {}, {}
        for i, a in enumerate(self.possible_agents):
            # An aircraft that arrived this step is already frozen: it sees the done observation.
            observations[a] = self._frozen_obs if self._arrived[i] else obs[a]
            rewards[a] = rew.get(a, 0.0)
            terminations[a] = over and bool(self._arrived[i])
            truncations[a] = over and not self._arrived[i]
            infos[a] = info.get(a, {})
        if over:
            self.agents = []
        return observations, rewards, terminations, truncations, infos

    def render(self):
        return self.env.render()

    def close(self) -> None:
        self.env.close()


class CorridorVecEnv(SB3VecEnvWrapper):
    """SuperSuit's SB3 wrapper, seeded and with time-limit truncation marked. ``num_envs`` = copies x aircraft."""

    def __init__(self, venv, seed: int | None = None) -> None:
        super().__init__(venv)
        self._pending_seed = seed

    def seed(self, seed: int | None = None):  # called by PPO(seed=...)
        self._pending_seed = seed
        return [seed] * self.num_envs

    def reset(self, seed: int | None = None, options: dict | None = None):
        if seed is not None:
            self._pending_seed = seed
        if self._pending_seed is None:
            observations, infos = self.venv.reset()
        else:
            observations, infos = _reset_copies(self.venv, self._pending_seed * SEED_STRIDE)
            self._pending_seed = None
        self.reset_infos = infos if isinstance(infos, list) and len(infos) == self.num_envs else \
            [{} for _ in range(self.num_envs)]
        return observations

    def get_attr(self, attr_name: str, indices=None):
        if attr_name == "render_mode":
            return [self.render_mode] * self.num_envs
        return super().get_attr(attr_name, indices)

    def step_wait(self):
        observations, rewards, terminations, truncations, infos = self.venv.step_wait()
        dones = np.logical_or(terminations, truncations)
        infos = [dict(info) for info in infos]  # SuperSuit's multiprocess infos share one empty dict
        for i in np.flatnonzero(dones):
            infos[i]["TimeLimit.truncated"] = bool(truncations[i] and not terminations[i])
        return observations, rewards, dones, infos


def _reset_copies(venv, base: int):
    """Reset copy ``k`` of the vector with seed ``base + k``, whatever the number of processes.

    SuperSuit's own ``reset(seed)`` seeds process ``p``'s ``j``-th copy with ``seed + p + j``, so copies of
    different processes collide. Here every process gets its first copy's global index as offset.
    """
    if isinstance(venv, ConcatVecEnv):
        return venv.reset(seed=base)
    if isinstance(venv, ProcConcatVec):
        for start, pipe in zip(venv.idx_starts, venv.pipes):
            pipe.send(("reset", (base + start // venv._agents_per_copy, None)))
        infos = decompress_info(venv.num_envs, venv.idx_starts, venv._receive_info())
        return numpy_deepcopy(venv.observations_buffers), infos
    raise TypeError(f"unsupported SuperSuit vector {type(venv).__name__}")


def make_vec_env(scenario, n_agents: int | Sequence[int] = 3, n_envs: int = 8, seed: int | None = 0,
                 num_cpus: int = 1, monitor: bool = True, backend: str = "batched", deconfliction: str = "none",
                 deconfliction_penalty: float = 0.0, critic_slots: int = 0,
                 scenario_params: Mapping[str, Any] | None = None, **overrides: Any):
    """A stable-baselines3 VecEnv of ``n_envs`` copies of ``make_env(scenario, n_agents, scenario_params,
    **overrides)`` (an :class:`~corridorsb3.envs.spec.EnvSpec`'s ``kwargs()``).

    :param scenario: a registered scenario name or a :class:`Scenario` (picklable, for ``num_cpus > 1``).
    :param n_agents: aircraft per copy; each is one sub-env, so ``num_envs = n_envs * n_agents``. A list
        (e.g. ``[3, 5]``) gives copy ``k`` the size ``n_agents[k % len]``: one policy trained on mixed traffic
        densities (in one process only).
    :param n_envs: env copies.
    :param seed: copy ``k`` is seeded ``seed * SEED_STRIDE + k`` at the first reset (``None``: OS entropy).
    :param num_cpus: processes that step the copies (0 or 1: in this process); ``"supersuit"`` only.
    :param monitor: wrap in ``VecMonitor`` for episode statistics (per aircraft).
    :param backend: ``"batched"`` (:class:`~corridorsb3.envs.fleet_vec.FleetVecEnv`, default) or ``"supersuit"``
        (PettingZoo env -> SuperSuit flattening); both give the same transitions for the same seed.
    :param deconfliction: a tactical layer under the policy (``"batched"`` only), see
        :class:`~corridorsb3.envs.fleet_vec.FleetVecEnv`; ``deconfliction_penalty`` its correction cost.
    :param critic_slots: append a centralised critic's block to each observation (``"batched"`` only), see
        :class:`~corridorsb3.envs.fleet_vec.FleetVecEnv`.
    :param scenario_params: the scenario's parameters; ``overrides``: :class:`~corridorsb3.sim.config.EnvConfig`
        fields, both as :func:`corridorsb3.make_env` takes them.
    """
    if deconfliction != "none" and backend != "batched":
        raise ValueError("training with a deconfliction layer needs the batched vector (vec: batched)")
    if critic_slots and backend != "batched":
        raise ValueError("the centralised critic needs the batched vector (vec: batched): the SuperSuit path "
                         "carries local observations only")
    if backend not in BACKENDS:
        raise ValueError(f"unknown vector backend {backend!r}; valid: {', '.join(BACKENDS)}")
    if n_envs < 1:
        raise ValueError(f"n_envs must be >= 1, got {n_envs}")
    sizes = fleet_sizes(n_agents, n_envs)
    if backend == "batched":
        if num_cpus > 1:
            raise ValueError("the batched backend steps every copy in one process: num_cpus must be 0 or 1 "
                             "(num_cpus applies to backend='supersuit')")
        scen, config = resolve(scenario, scenario_params, **overrides)
        vec = FleetVecEnv(scen, sizes, config, seed=seed, deconfliction=deconfliction,
                          deconfliction_penalty=deconfliction_penalty, critic_slots=critic_slots)
        return VecMonitor(vec) if monitor else vec
    markov = {n: ss.pettingzoo_env_to_vec_env_v1(FrozenAgentsAdapter(
        make_env(scenario, n_agents=n, scenario_params=scenario_params, **overrides))) for n in sorted(set(sizes))}
    if len(markov) == 1:
        n_agents = sizes[0]
        inner = ss.concat_vec_envs_v1(markov[n_agents], n_envs, num_cpus=num_cpus,
                                      base_class="stable_baselines3").venv
        if isinstance(inner, ProcConcatVec):
            inner._agents_per_copy = n_agents
            inner.render_mode = markov[n_agents].par_env.render_mode  # ProcConcatVec lacks it; SB3 warns
    else:  # copies of different sizes, concatenated as SuperSuit's one-process constructor would
        if num_cpus > 1:
            raise ValueError("a mixed fleet (n_agents a list) runs in one process: num_cpus must be 0 or 1")
        space = markov[sizes[0]]
        inner = ConcatVecEnv([vec_env_args(markov[n], 1)[0][0] for n in sizes], space.observation_space,
                             space.action_space)
    vec = CorridorVecEnv(inner, seed=seed)
    return VecMonitor(vec) if monitor else vec
