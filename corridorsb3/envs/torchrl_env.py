"""A batched TorchRL env written directly on :class:`~corridorsb3.sim.engine.Fleet`, as
:class:`~corridorsb3.envs.fleet_vec.FleetVecEnv` is for SB3: ``num_envs`` episode copies stepped by one engine call,
no Python loop over copies. TorchRL and tensordict are imported here alone (the ``[benchmarl]`` extra).

Keys, VMAS's layout: one group ``aircraft`` of ``n`` agents.

- ``("aircraft", "observation")`` ``[B, n, size]`` float32: each aircraft's local observation (the actor's input).
- ``("aircraft", "info", "flying")`` ``[B, n, 1]`` bool: the mask. An aircraft that arrived is not removed: it stays
  frozen, its observation's ``done`` flag set, its reward zero and its actions ignored, until the copy's episode
  ends. An algorithm should leave its rows out of the loss (BenchMARL's MAPPO and IPPO do not read a mask; their
  frozen rows have zero reward and zero advantage under a critic that learns the done flag).
- ``("aircraft", "action")`` ``[B, n, 2]`` in ``[-1, 1]``; ``("aircraft", "reward")`` ``[B, n, 1]``.
- ``"state"`` ``[B, state_size]``: the global state for a centralised critic (:mod:`corridorsb3.sim.state`); absent
  for a scenario that draws a layout per episode (the state encodes one layout).
- ``"done"``, ``"terminated"``, ``"truncated"`` ``[B, 1]`` at the root: a copy's episode ended; every aircraft
  arrived; the time limit cut it. TorchRL resets a done copy through the ``"_reset"`` mask. The group carries the
  same flags per aircraft, ``[B, n, 1]`` (its copy's; an aircraft's own arrival is the mask, not a done).

Copy ``k`` of an env seeded ``s`` flies the episodes that ``FleetVecEnv``'s copy ``k`` flies (seed
``s * SEED_STRIDE + k`` at its first reset, its generator continued after), with the PettingZoo env's transitions.
"""

from __future__ import annotations

from typing import Any, Mapping

import numpy as np
import torch

try:
    from tensordict import TensorDict, TensorDictBase
    from torchrl.data import Bounded, Categorical, Composite, Unbounded
    from torchrl.envs import EnvBase
except ImportError as exc:   # the optional extra: say how to get it
    raise ImportError(f"corridorsb3's TorchRL env needs the [benchmarl] extra: pip install -c constraints.txt "
                      f"'corridorsb3[benchmarl]' ({exc})") from exc

from ..sim.engine import Fleet
from .env import check_n_agents, resolve
from .fleet_vec import SEED_STRIDE
from .spaces import action_box, observation_box

#: The one group's name.
GROUP = "aircraft"


def _box_spec(box, batch: tuple[int, ...], device) -> Bounded:
    """A gymnasium Box from :mod:`corridorsb3.envs.spaces` as a TorchRL spec, ``batch`` dims in front."""
    shape = torch.Size((*batch, *box.shape))
    low = torch.as_tensor(np.broadcast_to(box.low, box.shape).copy()).expand(shape).clone()
    high = torch.as_tensor(np.broadcast_to(box.high, box.shape).copy()).expand(shape).clone()
    return Bounded(low=low, high=high, shape=shape, dtype=torch.float32, device=device)


def _flag_spec(shape: tuple[int, ...], device) -> Categorical:
    return Categorical(n=2, shape=torch.Size(shape), dtype=torch.bool, device=device)


class CorridorTorchEnv(EnvBase):
    """``num_envs`` copies of ``n_agents`` aircraft on one scenario, as a TorchRL ``EnvBase`` with
    ``batch_size=[num_envs]``.

    :param scenario: a scenario's name, a network file, or a :class:`~corridorsb3.sim.scenario.Scenario`.
    :param n_agents: aircraft per copy.
    :param num_envs: copies stepped together.
    :param seed: copy ``k`` is seeded ``seed * SEED_STRIDE + k`` at its first reset (``None``: OS entropy).
    :param device: where the tensors live; the engine itself runs in numpy on the CPU.
    :param env_kwargs: ``scenario_params`` and :class:`~corridorsb3.sim.config.EnvConfig` overrides, as
        :func:`~corridorsb3.envs.env.make_env` takes them.
    """

    batch_locked = True

    def __init__(self, scenario: Any, n_agents: int, num_envs: int, seed: int | None = None, device: Any = "cpu",
                 **env_kwargs: Any) -> None:
        check_n_agents(n_agents)
        if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)) or num_envs < 1:
            raise ValueError(f"num_envs must be an integer >= 1, got {num_envs!r}")
        params = env_kwargs.pop("scenario_params", None)
        scn, config = resolve(scenario, params, **env_kwargs)
        if scn.stream() is not None:
            raise ValueError(f"scenario {scn.name!r} is a stream (rate_per_hour); the TorchRL env flies fixed fleets "
                             "(its episodes end when every aircraft has arrived); use corridorsb3 eval or train")
        self.fleet = Fleet(scn, int(n_agents), config, n_envs=int(num_envs))
        self.n_agents, self.num_envs = int(n_agents), int(num_envs)
        super().__init__(device=device, batch_size=torch.Size([self.num_envs]))
        self.agent_names = [f"aircraft_{i}" for i in range(self.n_agents)]
        self.group_map = {GROUP: list(self.agent_names)}
        self.has_state = not self.fleet.per_episode_layouts
        self._make_specs()
        self._pending_seed = seed
        self._started = False

    def _make_specs(self) -> None:
        b, n, dev = self.num_envs, self.n_agents, self.device
        clip = self.fleet.config.observation.clip
        group_obs = Composite(
            observation=_box_spec(observation_box(self.fleet.obs_layout.size, clip), (b, n), dev),
            info=Composite(flying=_flag_spec((b, n, 1), dev), shape=(b, n), device=dev),
            shape=(b, n), device=dev)
        obs = Composite({GROUP: group_obs}, shape=(b,), device=dev)
        if self.has_state:
            obs["state"] = _box_spec(observation_box(self.fleet.state_layout.size, clip), (b,), dev)
        self.observation_spec = obs
        self.action_spec = Composite(
            {GROUP: Composite(action=_box_spec(action_box(), (b, n), dev), shape=(b, n), device=dev)},
            shape=(b,), device=dev)
        self.reward_spec = Composite(
            {GROUP: Composite(reward=Unbounded(shape=(b, n, 1), dtype=torch.float32, device=dev), shape=(b, n),
                              device=dev)}, shape=(b,), device=dev)
        flags = ("done", "terminated", "truncated")
        self.done_spec = Composite(
            {**{key: _flag_spec((b, 1), dev) for key in flags},
             GROUP: Composite({key: _flag_spec((b, n, 1), dev) for key in flags}, shape=(b, n), device=dev)},
            shape=(b,), device=dev)

    # --- EnvBase hooks -------------------------------------------------------------------------------------
    def _set_seed(self, seed: int | None) -> None:
        self._pending_seed = seed
        self._started = False

    def _reset(self, tensordict: TensorDictBase | None = None, **kwargs: Any) -> TensorDictBase:
        mask = None if tensordict is None else tensordict.get("_reset", None)
        if mask is None and tensordict is not None and (GROUP, "_reset") in tensordict.keys(True):
            mask = tensordict.get((GROUP, "_reset")).any(dim=-2)   # a copy resets as a whole
        if mask is None or not self._started:
            envs = np.arange(self.num_envs)
        else:
            envs = np.flatnonzero(mask.reshape(self.num_envs).cpu().numpy())
        if not self._started and self._pending_seed is not None:
            seeds = [self._pending_seed * SEED_STRIDE + int(k) for k in envs]
        else:
            seeds = [None] * envs.size
        self._started = True
        self.fleet.reset(envs, seeds)
        false = torch.zeros((self.num_envs, 1), dtype=torch.bool, device=self.device)
        return self._observe({"done": false, "terminated": false.clone(), "truncated": false.clone()})

    def _step(self, tensordict: TensorDictBase) -> TensorDictBase:
        u = tensordict.get((GROUP, "action")).detach().cpu().numpy().reshape(-1, 2).astype(float)
        result = self.fleet.step(np.clip(u, -1.0, 1.0))
        dev, b = self.device, self.num_envs
        reward = torch.as_tensor(result.reward.reshape(b, self.n_agents, 1), dtype=torch.float32, device=dev)
        flags = {key: torch.as_tensor(value.reshape(b, 1), device=dev) for key, value in
                 (("done", result.ended), ("terminated", result.terminated), ("truncated", result.truncated))}
        return self._observe(flags, reward)

    def _observe(self, flags: Mapping[str, torch.Tensor], reward: torch.Tensor | None = None) -> TensorDictBase:
        b, n, dev = self.num_envs, self.n_agents, self.device
        fleet = self.fleet
        group = {"observation": torch.as_tensor(fleet.observations().reshape(b, n, -1), device=dev),
                 "info": TensorDict(flying=torch.as_tensor(fleet.active.reshape(b, n, 1), device=dev),
                                    batch_size=(b, n), device=dev)}
        if reward is not None:
            group["reward"] = reward
        for key, value in flags.items():
            group[key] = value.reshape(b, 1, 1).expand(b, n, 1).clone()
        out = TensorDict({GROUP: TensorDict(group, batch_size=(b, n), device=dev), **flags}, batch_size=(b,),
                         device=dev)
        if self.has_state:
            out["state"] = torch.as_tensor(fleet.state(), device=dev)
        return out


def make_torchrl_env(scenario: Any, n_agents: int = 3, num_envs: int = 32, seed: int | None = None,
                     device: Any = "cpu", **env_kwargs: Any) -> CorridorTorchEnv:
    """A batched TorchRL env of ``num_envs`` copies (:class:`CorridorTorchEnv`); ``env_kwargs`` as
    :func:`~corridorsb3.envs.env.make_env` takes them (``scenario_params``, config overrides).

    :raises ImportError: without the ``[benchmarl]`` extra (torchrl, tensordict).
    """
    return CorridorTorchEnv(scenario, n_agents, num_envs, seed=seed, device=device, **env_kwargs)
