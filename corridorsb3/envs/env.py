"""The multi-agent corridor environment: a PettingZoo ``ParallelEnv`` driven by a :class:`Scenario`."""

from __future__ import annotations

from typing import Any, Mapping, Sequence

import gymnasium
import numpy as np
from pettingzoo import ParallelEnv

from ..sim.config import MAX_AGENTS, EnvConfig, merge_config
from ..sim.engine import Fleet
from ..sim.scenario import Phase, Scenario
from .spaces import action_box, observation_box


class CorridorEnv(ParallelEnv):
    """Aircraft flying a scenario's corridors to its goals, one decision every ``config.dt_s`` seconds.

    Each aircraft has a route (corridors in order, then a goal) and a current corridor with a phase: 1 before
    entry, 2 inside, 3 after the exit of its last corridor. A phase changes only through a gate: the entrance
    (``s = 0``) or the exit (``s = L``), crossed forwards within the corridor's width. An aircraft arrives when
    it is in phase 3, within ``goal_radius_m`` of its goal, and the goal's metering slot is free; it is then
    done, frozen and removed from every other aircraft's observation and from separation and conflict terms.
    The simulation itself is :class:`corridorsb3.sim.engine.Fleet` with one episode.

    :param scenario: the layout and its hooks.
    :param n_agents: number of aircraft, at least 1.
    :param config: environment configuration (defaults: the paper's values).
    :param seed: seed of the first :meth:`reset` when that is called without one.
    :param render_mode: ``None``, ``"rgb_array"`` or ``"human"`` (the same picture in a matplotlib window,
        redrawn at each :meth:`render` and paced at ``render_fps``; needs a display and an interactive
        matplotlib backend, else a one-line ``RuntimeError`` here).
    """

    metadata = {"name": "corridorsb3_v0", "render_modes": ["rgb_array", "human"], "render_fps": 5}

    def __init__(self, scenario: Scenario, n_agents: int = 3, config: EnvConfig | None = None,
                 seed: int | None = None, render_mode: str | None = None) -> None:
        check_n_agents(n_agents)
        if render_mode not in (None, "rgb_array", "human"):
            raise ValueError(f"render_mode must be None, 'rgb_array' or 'human', got {render_mode!r}")
        config = config if config is not None else EnvConfig()
        config.validate()
        if scenario.stream() is not None:
            # PettingZoo's agents may leave but not come back, and a stream's slots refill.
            raise ValueError(f"scenario {scenario.name!r} is a stream (rate_per_hour): it flies in the batched engine "
                             "(corridorsb3 eval, plot, demo, bluesky, and train's batched vector), not in the "
                             "PettingZoo env, whose agents leave but never come back")
        self.scenario = scenario
        self.n_agents = int(n_agents)
        self.render_mode = render_mode
        self._window = None
        if render_mode == "human":
            from .rendering import HumanWindow

            self._window = HumanWindow(fps=self.metadata["render_fps"])  # fails fast on a headless machine
        self.fleet = Fleet(scenario, self.n_agents, config, n_envs=1)
        self.fleet.seed_slot(0, seed)
        self.obs_layout = self.fleet.obs_layout
        self.possible_agents = [f"aircraft_{i}" for i in range(self.n_agents)]
        self.agents: list[str] = []
        self._index = {a: i for i, a in enumerate(self.possible_agents)}
        clip = config.observation.clip
        obs_space, act_space = observation_box(self.obs_layout.size, clip), action_box()
        # One object per agent, returned on every call, as PettingZoo's API test requires.
        self._obs_spaces = {a: obs_space for a in self.possible_agents}
        self._act_spaces = {a: act_space for a in self.possible_agents}
        self.state_layout = self.fleet.state_layout
        #: The global state's space (:meth:`state`; layout in :mod:`corridorsb3.sim.state`).
        self.state_space = observation_box(self.state_layout.size, clip)

    # --- state, read from the engine ----------------------------------------------------------------------
    @property
    def config(self) -> EnvConfig:
        return self.fleet.config

    @config.setter
    def config(self, config: EnvConfig) -> None:
        self.fleet.reconfigure(config)
    layout = property(lambda self: self.fleet.layout, doc="the episode's layout")
    corridors = property(lambda self: self.fleet.corridors, doc="(C, 5) the episode's corridors")
    goals = property(lambda self: self.fleet.goals, doc="(G, 2) the episode's goals in m")
    pos = property(lambda self: self.fleet.pos, doc="(N, 2) positions in m")
    heading = property(lambda self: self.fleet.heading, doc="(N,) headings in rad")
    speed = property(lambda self: self.fleet.speed, doc="(N,) speeds in m/s")
    active = property(lambda self: self.fleet.active, doc="(N,) not yet arrived")
    leg = property(lambda self: self.fleet.leg, doc="(N,) corridors of the route exited so far")
    corridor = property(lambda self: self.fleet.corridor, doc="(N,) current corridor")
    phase = property(lambda self: self.fleet.phase, doc="(N,) phase 1, 2 or 3")
    arrival_step = property(lambda self: self.fleet.arrival_step, doc="(N,) step of arrival, -1 if none")
    routes = property(lambda self: self.fleet.routes, doc="the aircraft's routes")

    @property
    def step_count(self) -> int:
        return int(self.fleet.step_count[0])

    @property
    def time_s(self) -> float:
        return self.step_count * self.config.dt_s

    # --- PettingZoo API ------------------------------------------------------------------------------------
    def observation_space(self, agent: str) -> gymnasium.spaces.Box:
        return self._obs_spaces[agent]

    def action_space(self, agent: str) -> gymnasium.spaces.Box:
        return self._act_spaces[agent]

    def reset(self, seed: int | None = None, options: dict | None = None) -> tuple[dict, dict]:
        self.fleet.reset([0], [seed])
        self.agents = list(self.possible_agents)
        obs = self.all_observations()
        return {a: obs[i] for i, a in enumerate(self.agents)}, {a: {} for a in self.agents}

    def step(self, actions: Mapping[str, Any]) -> tuple[dict, dict, dict, dict, dict]:
        if not self.agents:
            raise RuntimeError("step() called on a finished episode; call reset() first")
        fleet, cfg = self.fleet, self.config
        u = np.zeros((self.n_agents, 2))
        u[self._active_index()] = self._check_actions(actions)
        result = fleet.step(u)
        reward, terms, arrived = result.reward, result.terms, result.arrived
        snap = fleet.snapshot
        obs_all = fleet.observations()
        hold = (fleet.phase == int(Phase.DEPARTED)) & ~arrived & (snap.wait > 0.0) & \
            (snap.goal_distance <= cfg.goal_radius_m)
        keys = list(terms)
        term_rows = np.stack([terms[k] for k in keys], axis=1).tolist()
        observations, rewards, terms_out, truncs, infos = {}, {}, {}, {}, {}
        for agent in self.agents:
            i = self._index[agent]
            observations[agent] = obs_all[i]
            rewards[agent] = float(reward[i])
            terms_out[agent] = bool(arrived[i])
            truncs[agent] = bool(result.timed_out[i])
            infos[agent] = {
                "reward_terms": dict(zip(keys, term_rows[i])),
                "phase": int(fleet.phase[i]),
                "corridor": int(fleet.corridor[i]),
                "arrived": bool(arrived[i]),
                "metering_hold": bool(hold[i]),
            }
        self.agents = [a for a in self.agents if not (terms_out[a] or truncs[a])]
        return observations, rewards, terms_out, truncs, infos

    def _active_index(self) -> np.ndarray:
        return np.array([self._index[a] for a in self.agents], dtype=int)

    def _check_actions(self, actions: Mapping[str, Any]) -> np.ndarray:
        """``(M, 2)`` actions of ``self.agents``.

        The rule: every aircraft still flying needs an action of shape ``(2,)`` made of finite real numbers
        (ints or floats; strings, booleans, complex numbers and objects are refused); an action for an aircraft
        that already finished is ignored (PettingZoo's AEC conversion passes them); a name that is not one of
        ``possible_agents`` is refused. Every refusal is a one-line ``ValueError``.
        """
        if not isinstance(actions, Mapping):
            raise ValueError(f"actions must be a mapping of agent name to action, got {type(actions).__name__}")
        unknown = [a for a in actions if a not in self._index]
        if unknown:
            raise ValueError(f"action for unknown agent {unknown[0]!r}; agents are {self.possible_agents[0]!r}.."
                             f"{self.possible_agents[-1]!r}")
        missing = [a for a in self.agents if a not in actions]
        if missing:
            raise ValueError(f"no action for {missing[0]}")
        given = [actions[a] for a in self.agents]
        # The common case (numpy rows of real numbers, as policies and vectors pass them) in one array; anything
        # else is checked agent by agent below, so that its message names the aircraft.
        if all(isinstance(r, np.ndarray) and r.dtype.kind in "iuf" and r.shape == (2,) for r in given):
            u = np.array(given, dtype=float).reshape(len(given), 2)
            if np.isfinite(u).all():
                return u
        rows = []
        for agent in self.agents:
            try:
                a = np.asarray(actions[agent])
            except Exception:  # an object numpy cannot even look at
                raise ValueError(f"action for {agent} is not an array of numbers") from None
            if a.dtype.kind not in "iuf":
                raise ValueError(f"action for {agent} must be real numbers (int or float), got dtype {a.dtype}")
            if a.shape != (2,):
                raise ValueError(f"action for {agent} must have shape (2,), got {a.shape}")
            if not np.isfinite(a).all():
                raise ValueError(f"non-finite action for {agent}: {a.tolist()}")
            rows.append(a)
        return np.array(rows, dtype=float).reshape(len(rows), 2)

    def state(self) -> np.ndarray:
        """The global state ``(state_space.shape)``: every aircraft slot and the metering clocks, in the first
        corridor's frame (see :mod:`corridorsb3.sim.state`). For centralised critics; the policy never sees it."""
        return self.fleet.state()[0]

    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            return None
        from .rendering import render_rgb

        frame = render_rgb(self.corridors, self.goals, self.pos, self.heading, self.active,
                           separation_m=self.config.separation_m, time_s=self.time_s)
        if self.render_mode == "human":
            self._window.show(frame)
            return None
        return frame

    def close(self) -> None:
        if self._window is not None:
            self._window.close()

    # --- derived quantities --------------------------------------------------------------------------------
    def agent_index(self, agent: str) -> int:
        """The row of ``agent`` in the engine's arrays (``pos``, ``active``, ...)."""
        return self._index[agent]

    def all_observations(self) -> np.ndarray:
        """Observations ``(N, size)`` of every aircraft, active or not (a done one is flagged ``done``)."""
        return self.fleet.observations()


def check_n_agents(n_agents: Any) -> None:
    """An episode has 1 to :data:`~corridorsb3.sim.config.MAX_AGENTS` aircraft; anything else is a ``ValueError``."""
    if not isinstance(n_agents, (int, np.integer)) or isinstance(n_agents, bool) or not 1 <= n_agents <= MAX_AGENTS:
        raise ValueError(f"n_agents (aircraft per episode) must be an integer in 1..{MAX_AGENTS}, got {n_agents!r}")


def fleet_sizes(n_agents: int | Sequence[int], n_envs: int) -> list[int]:
    """Aircraft in each of ``n_envs`` copies: ``n_agents`` everywhere, or a list's sizes taken in turn."""
    if isinstance(n_agents, (list, tuple)):
        if not n_agents:
            raise ValueError("n_agents must be a positive number or a non-empty list of them, got []")
        sizes = list(n_agents)
    else:
        sizes = [n_agents]
    for n in sizes:
        check_n_agents(n)
    sizes = [int(n) for n in sizes]
    if len(sizes) > n_envs:
        raise ValueError(f"{len(sizes)} fleet sizes need at least as many env copies, got n_envs={n_envs}")
    return [sizes[k % len(sizes)] for k in range(n_envs)]


def resolve(scenario: str | Scenario, scenario_params: Mapping[str, Any] | None = None,
            **overrides: Any) -> tuple[Scenario, EnvConfig]:
    """The scenario object and the validated config that :func:`make_env` would use."""
    if isinstance(scenario, (str, type)):
        from ..sim.registry import make_scenario

        scenario = make_scenario(scenario, **dict(scenario_params or {}))
    elif scenario_params:
        raise ValueError("scenario_params applies only when the scenario is given by name")
    if not isinstance(scenario, Scenario):
        raise TypeError(f"scenario must be a name or a corridorsb3.Scenario, got {type(scenario).__name__}")
    scenario.validate()
    config = merge_config(merge_config(EnvConfig(), scenario.env_defaults()), overrides)
    config.validate()
    return scenario, config


def make_env(scenario: str | Scenario, n_agents: int = 3, seed: int | None = None,
             render_mode: str | None = None, scenario_params: Mapping[str, Any] | None = None,
             **overrides: Any) -> CorridorEnv:
    """Build a :class:`CorridorEnv`.

    :param scenario: a registered scenario name (see ``corridorsb3 scenarios``) or a :class:`Scenario`.
    :param n_agents: number of aircraft.
    :param seed: seed of the first reset.
    :param scenario_params: parameters of the scenario's dataclass (for instance ``{"length_m": 1800}``).
    :param overrides: :class:`EnvConfig` fields; nested ones take dicts, e.g. ``reward={"goal": 5.0}``.
    :raises UnknownScenarioError: for a name no plugin provides (a ``ValueError``).
    """
    scenario, config = resolve(scenario, scenario_params, **overrides)
    return CorridorEnv(scenario, n_agents=n_agents, config=config, seed=seed, render_mode=render_mode)


def make_fleet(scenario: str | Scenario, n_agents: int = 3, n_envs: int = 1,
               scenario_params: Mapping[str, Any] | None = None, **overrides: Any) -> Fleet:
    """Build a :class:`~corridorsb3.sim.engine.Fleet` of ``n_envs`` episodes, configured as :func:`make_env`."""
    check_n_agents(n_agents)
    if not isinstance(n_envs, (int, np.integer)) or isinstance(n_envs, bool) or n_envs < 1:
        raise ValueError(f"n_envs must be an integer >= 1, got {n_envs!r}")
    scenario, config = resolve(scenario, scenario_params, **overrides)
    return Fleet(scenario, int(n_agents), config, n_envs=int(n_envs))
