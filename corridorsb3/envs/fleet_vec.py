"""The batched training vector: an SB3 ``VecEnv`` written directly on :class:`~corridorsb3.sim.engine.Fleet`.

Every aircraft slot of every episode copy is one sub-env of one shared policy, as in the SuperSuit path
(:mod:`corridorsb3.envs.vec`), and the transitions are the same: an aircraft that arrived stays frozen (zero
reward, the ``done`` observation) until its episode ends; an episode ends when all its aircraft arrived or
at the time limit, and then resets by itself; a time-limit end is marked ``TimeLimit.truncated`` (PPO
bootstraps there) and an arrival is a termination; ``terminal_observation`` carries the last observation.
What differs is the cost: one :meth:`Fleet.step` advances all copies of a fleet size, instead of one
PettingZoo ``step`` per copy with a dict per aircraft. ``tests/test_fleet_vec.py`` checks the equivalence.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import gymnasium
import numpy as np
from stable_baselines3.common.vec_env import VecEnv

from ..sim.config import EnvConfig
from ..control.deconfliction import filter_fleet, make_layer
from ..sim.engine import Fleet
from ..sim.scenario import Scenario
from ..sim.state import CriticLayout
from ..sim.step_result import StepResult
from .spaces import action_box, observation_box

#: Copies of one vector are seeded ``seed * SEED_STRIDE + copy index`` (both backends), so vectors of
#: different seeds never share a copy's episodes (for fewer than SEED_STRIDE copies).
SEED_STRIDE = 100_003


class _Group:
    """The copies that have one fleet size, stepped as one :class:`Fleet`.

    ``copies[b]`` is the vector's copy index of the fleet's episode ``b``; ``rows[b * n + i]`` is the sub-env
    index of its aircraft ``i``.
    """

    def __init__(self, fleet: Fleet, copies: np.ndarray, rows: np.ndarray) -> None:
        self.fleet, self.copies, self.rows = fleet, copies, rows
        # An episode's rows, contiguous in the vector: one slice each, cheaper than fancy indexing.
        self.contiguous = bool(np.all(np.diff(rows) == 1))


class FleetVecEnv(VecEnv):
    """``n_envs`` episode copies of a scenario as ``sum(sizes)`` SB3 sub-envs, one per aircraft slot.

    :param scenario: the layout and its hooks, shared by every copy.
    :param sizes: aircraft in each copy; copy ``k`` owns sub-envs ``sum(sizes[:k])`` to ``sum(sizes[:k+1]) - 1``.
        Copies of the same size share one :class:`Fleet`.
    :param config: environment configuration (validated).
    :param seed: copy ``k`` is seeded ``seed * SEED_STRIDE + k`` at the first reset (``None``: OS entropy);
        later episodes of a copy continue its generator, as ``CorridorEnv.reset()`` without a seed does.
    :param deconfliction: a layer of :mod:`corridorsb3.control.deconfliction` between the policy and the aircraft
        (training with the layer in the loop; ``"none"``: the policy's actions are flown).
    :param deconfliction_penalty: reward cost per step of the squared size of the layer's correction (in
        normalised action units), so that the policy learns to need it less.
    :param critic_slots: ``> 0``: each observation is followed by a :class:`~corridorsb3.sim.state.CriticLayout`
        block of this many slots (every aircraft of the episode relative to the ego) for a centralised critic;
        it must hold the largest fleet size. The actor never reads it. ``0``: local observations only.
    """

    def __init__(self, scenario: Scenario, sizes: Sequence[int], config: EnvConfig,
                 seed: int | None = None, deconfliction: str = "none", deconfliction_penalty: float = 0.0,
                 critic_slots: int = 0) -> None:
        config.validate()
        self.layer = make_layer(deconfliction)
        self.penalty = float(deconfliction_penalty)
        self.sizes = [int(n) for n in sizes]
        self.config = config
        starts = np.concatenate([[0], np.cumsum(self.sizes)])
        self.groups: list[_Group] = []
        for n in sorted(set(self.sizes)):
            copies = np.array([k for k, s in enumerate(self.sizes) if s == n])
            rows = np.concatenate([np.arange(starts[k], starts[k] + n) for k in copies])
            self.groups.append(_Group(Fleet(scenario, n, config, n_envs=len(copies)), copies, rows))
        layout = self.groups[0].fleet.obs_layout
        if critic_slots and critic_slots < max(self.sizes):
            raise ValueError(f"critic_slots ({critic_slots}) must hold the largest fleet ({max(self.sizes)})")
        self.critic_layout = CriticLayout(int(critic_slots)) if critic_slots else None
        self.size = layout.size + (self.critic_layout.size if self.critic_layout else 0)
        clip = config.observation.clip
        obs_space, act_space = observation_box(self.size, clip), action_box()
        self.obs_layout = layout
        self._pending_seed = seed
        self._actions: np.ndarray | None = None
        super().__init__(int(starts[-1]), obs_space, act_space)
        # Filled only for the sub-envs whose episode ended; the others share these dicts, never written.
        self._no_info = [{} for _ in range(self.num_envs)]

    # --- VecEnv API ----------------------------------------------------------------------------------------
    def seed(self, seed: int | None = None) -> list[int | None]:  # called by PPO(seed=...)
        self._pending_seed = seed
        return [seed] * self.num_envs

    def reset(self) -> np.ndarray:
        seed, self._pending_seed = self._pending_seed, None
        obs = np.empty((self.num_envs, self.size), dtype=np.float32)
        for g in self.groups:
            seeds = [None if seed is None else seed * SEED_STRIDE + int(k) for k in g.copies]
            g.fleet.reset(range(g.fleet.n_envs), seeds)
            obs[g.rows] = self._with_critic(g.fleet, g.fleet.observations())
        self.reset_infos = [{} for _ in range(self.num_envs)]
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions)

    def step_wait(self):
        if self._actions is None:
            raise RuntimeError("step_wait() without step_async()")
        actions, self._actions = self._actions, None
        num = self.num_envs
        obs = np.empty((num, self.size), dtype=np.float32)
        rewards = np.empty(num, dtype=np.float32)
        dones = np.zeros(num, dtype=bool)
        infos = list(self._no_info)
        for g in self.groups:
            fleet, n = g.fleet, g.fleet.n_agents
            u = np.asarray(actions if g.contiguous and len(self.groups) == 1 else actions[g.rows], dtype=float)
            if self.layer.name != "none":
                acting = fleet.active.copy()  # the aircraft that fly this step pay for their correction
                flown, _ = filter_fleet(self.layer, fleet, u)
                cost = self.penalty * ((flown - np.clip(u, -1.0, 1.0)) ** 2).sum(axis=1) * acting
                u = flown
            result = fleet.step(u)
            reward = result.reward
            if self.layer.name != "none" and self.penalty > 0:
                reward = reward - cost
            ob = self._with_critic(fleet, fleet.observations())
            over = result.ended
            if len(self.groups) == 1 and g.contiguous:
                obs[:] = ob
                rewards[:] = reward
            else:
                obs[g.rows] = ob
                rewards[g.rows] = reward
            if fleet.stream is not None:
                self._stream_dones(g, result, ob, dones, infos)
            if not over.any():
                continue
            ended = np.flatnonzero(over)
            ended_rows = (ended[:, None] * n + np.arange(n)).reshape(-1)
            if fleet.stream is None:
                # Aircraft still flying at the end were cut by the time limit; those that arrived terminated.
                flying = result.timed_out.reshape(-1, n)[ended].reshape(-1)
                terminal = ob[ended_rows]
                for j, r in enumerate(g.rows[ended_rows]):
                    infos[r] = {"terminal_observation": terminal[j], "TimeLimit.truncated": bool(flying[j])}
                dones[g.rows[ended_rows]] = True
            fleet.reset(ended, [None] * ended.size)
            fresh = fleet.observations(envs=ended)
            if self.critic_layout is not None:
                fresh = np.concatenate([fresh, fleet.critic_blocks(self.critic_layout, envs=ended)], axis=1)
            obs[g.rows[ended_rows]] = fresh
        return obs, rewards, dones, infos

    def _stream_dones(self, g: _Group, result: StepResult, ob: np.ndarray, dones: np.ndarray, infos: list) -> None:
        """A stream's sub-episodes: a slot's ends when its aircraft leaves it, by arriving (terminated), by removal
        after ``max_flight_s`` or aloft at the episode's end (both ``TimeLimit.truncated``). The slot's next
        sub-episode starts at once, empty (the ``done`` observation, zero reward) until an aircraft takes it, so an
        empty slot never ends one. ``terminal_observation``: an arrival's is the ``done`` observation (nothing is
        bootstrapped); a truncation's is the aircraft's own last one, from which PPO bootstraps: at the episode's
        end the step's observation (no aircraft spawns in that step), for a removal the engine's
        (:attr:`StepResult.removed_observation`; a critic block, if any, is zeros there)."""
        cut = result.removed | result.timed_out
        left = np.flatnonzero(result.arrived | cut)
        if not left.size:
            return
        done = np.zeros(self.size, dtype=np.float32)
        done[self.obs_layout.ego_slices["done"]] = 1.0
        removed_rows = np.flatnonzero(result.removed)
        for i in left:
            r = int(g.rows[i])
            if result.removed[i]:
                terminal = done * 0.0
                terminal[:self.obs_layout.size] = result.removed_observation[np.searchsorted(removed_rows, i)]
            elif result.timed_out[i]:
                terminal = ob[i].copy()
            else:
                terminal = done.copy()
            infos[r] = {"terminal_observation": terminal, "TimeLimit.truncated": bool(cut[i])}
            dones[r] = True

    def _with_critic(self, fleet: Fleet, local: np.ndarray) -> np.ndarray:
        if self.critic_layout is None:
            return local
        return np.concatenate([local, fleet.critic_blocks(self.critic_layout)], axis=1)

    def state(self) -> np.ndarray:
        """``(num_envs, state_size)``: for each sub-env, the global state of its episode (the same row for all
        aircraft of a copy; :mod:`corridorsb3.sim.state`), e.g. for a centralised critic. Single fleet size only:
        the state's size depends on the number of aircraft."""
        if len(self.groups) > 1:
            raise ValueError("state() needs one fleet size: a mixed vector's episodes have states of different sizes")
        g = self.groups[0]
        out = np.empty((self.num_envs, g.fleet.state_layout.size), dtype=np.float32)
        out[g.rows] = np.repeat(g.fleet.state(), g.fleet.n_agents, axis=0)
        return out

    def close(self) -> None:
        pass

    def get_attr(self, attr_name: str, indices=None) -> list[Any]:
        n = len(self._get_indices(indices))
        if attr_name == "render_mode":
            return [None] * n
        return [getattr(self, attr_name)] * n

    def set_attr(self, attr_name: str, value: Any, indices=None) -> None:
        raise AttributeError(f"the sub-envs of a {type(self).__name__} are rows of one batched engine; "
                             f"set {attr_name!r} through the config when the vector is built")

    def env_method(self, method_name: str, *method_args, indices=None, **method_kwargs) -> list[Any]:
        raise AttributeError(f"the sub-envs of a {type(self).__name__} are rows of one batched engine and "
                             f"have no method {method_name!r}; use backend='supersuit' for per-env objects")

    def env_is_wrapped(self, wrapper_class: type[gymnasium.Wrapper], indices=None) -> list[bool]:
        return [False] * len(self._get_indices(indices))
