"""The multi-agent corridor environment: a PettingZoo ``ParallelEnv`` driven by a :class:`Scenario`."""

from __future__ import annotations

from typing import Any, Mapping

import gymnasium
import numpy as np
from pettingzoo import ParallelEnv

from .config import EnvConfig, merge_config
from .dynamics import integrate, scale_action
from .geometry import corridor_frame, gate_crossed, wrap_angle
from .observation import FleetState, ObservationLayout, build_observations
from .reward import StepEvents, step_reward
from .scenario import Route, Scenario, check_routes


class CorridorEnv(ParallelEnv):
    """Aircraft flying a scenario's corridors to its goals, one decision every ``config.dt_s`` seconds.

    Each aircraft has a route (corridors in order, then a goal) and a current corridor with a phase: 1 before
    entry, 2 inside, 3 after the exit of its last corridor. A phase changes only through a gate: the entrance
    (``s = 0``) or the exit (``s = L``), crossed forwards within the corridor's width. An aircraft arrives when
    it is in phase 3, within ``goal_radius_m`` of its goal, and the goal's metering slot is free; it is then
    done, frozen and removed from every other aircraft's observation and from separation and conflict terms.

    :param scenario: the layout and its hooks.
    :param n_agents: number of aircraft, at least 1.
    :param config: environment configuration (defaults: the paper's values).
    :param seed: seed of the first :meth:`reset` when that is called without one.
    :param render_mode: ``None`` or ``"rgb_array"``.
    """

    metadata = {"name": "corridorsb3_v0", "render_modes": ["rgb_array"], "render_fps": 5}

    def __init__(self, scenario: Scenario, n_agents: int = 3, config: EnvConfig | None = None,
                 seed: int | None = None, render_mode: str | None = None) -> None:
        if not isinstance(n_agents, (int, np.integer)) or isinstance(n_agents, bool) or n_agents < 1:
            raise ValueError(f"n_agents must be an integer >= 1, got {n_agents!r}")
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        self.scenario = scenario
        self.config = config if config is not None else EnvConfig()
        self.config.validate()
        self.n_agents = int(n_agents)
        self.render_mode = render_mode
        self.layout = scenario.layout()
        self.corridors = self.layout.corridor_array()
        self.goals = self.layout.goal_array()
        self._exits = np.array([c.exit for c in self.layout.corridors])
        self.obs_layout = ObservationLayout(max_nodes=self.config.observation.max_nodes)
        self.possible_agents = [f"aircraft_{i}" for i in range(self.n_agents)]
        self.agents: list[str] = []
        self._index = {a: i for i, a in enumerate(self.possible_agents)}
        clip = self.config.observation.clip
        obs_space = gymnasium.spaces.Box(-clip, clip, shape=(self.obs_layout.size,), dtype=np.float32)
        act_space = gymnasium.spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        # One object per agent, returned on every call, as PettingZoo's API test requires.
        self._obs_spaces = {a: obs_space for a in self.possible_agents}
        self._act_spaces = {a: act_space for a in self.possible_agents}
        self._seed = seed
        self._rng = np.random.default_rng(seed)
        self._step_count = 0

    # --- PettingZoo API ------------------------------------------------------------------------------------
    def observation_space(self, agent: str) -> gymnasium.spaces.Box:
        return self._obs_spaces[agent]

    def action_space(self, agent: str) -> gymnasium.spaces.Box:
        return self._act_spaces[agent]

    def reset(self, seed: int | None = None, options: dict | None = None) -> tuple[dict, dict]:
        if seed is not None:
            self._rng = np.random.default_rng(seed)
        n, rng = self.n_agents, self._rng
        self.routes: list[Route] = list(self.scenario.routes(rng, n))
        if len(self.routes) != n:
            raise ValueError(f"scenario {self.scenario.name!r} returned {len(self.routes)} routes for {n} aircraft")
        check_routes(self.layout, self.routes)
        spawn = self.scenario.spawn(rng, n, self.config)
        self.pos = np.array(spawn.pos, dtype=float).reshape(n, 2)
        self.heading = wrap_angle(np.array(spawn.heading, dtype=float).reshape(n))
        self.speed = np.clip(np.array(spawn.speed, dtype=float).reshape(n),
                             self.config.aircraft.v_min_mps, self.config.aircraft.v_max_mps)
        self.active = np.ones(n, dtype=bool)
        self.leg = np.zeros(n, dtype=int)
        self.corridor = np.array([r.corridors[0] for r in self.routes], dtype=int)
        self.phase = np.ones(n, dtype=int)
        self.arrival_step = np.full(n, -1, dtype=int)
        self._sync_routes()
        self.last_arrival_s = np.full(len(self.goals), -np.inf)
        self._step_count = 0
        self.agents = list(self.possible_agents)
        obs = self.all_observations()
        return {a: obs[i] for i, a in enumerate(self.agents)}, {a: {} for a in self.agents}

    def step(self, actions: Mapping[str, Any]) -> tuple[dict, dict, dict, dict, dict]:
        if not self.agents:
            raise RuntimeError("step() called on a finished episode; call reset() first")
        cfg = self.config
        n = self.n_agents
        u = np.zeros((n, 2))
        u[self._active_index()] = self._check_actions(actions)
        counted = self.active.copy()
        omega, accel = scale_action(u, cfg.aircraft)
        s0, lat0 = corridor_frame(self.corridors, self.corridor, self.pos)
        pos_before = self.pos
        new_pos, new_hdg, new_spd = integrate(self.pos, self.heading, self.speed, omega, accel, cfg.dt_s,
                                              cfg.aircraft)
        self.pos = np.where(counted[:, None], new_pos, self.pos)
        self.heading = np.where(counted, wrap_angle(new_hdg), self.heading)
        self.speed = np.where(counted, new_spd, self.speed)
        self._step_count += 1
        now_s = self._step_count * cfg.dt_s

        gates, s, lat = self._advance_phases(counted, s0, lat0)
        arrived = self._accept_arrivals(counted, now_s)

        cor = self.corridors[self.corridor]
        alongside = (s >= 0) & (s <= cor[:, 3])
        inside = alongside & (np.abs(lat) <= 0.5 * cor[:, 4])
        reference = self.reference_points()
        to_entrance = np.hypot(*(cor[:, :2] - self.pos).T)
        events = StepEvents(
            counted=counted, pos=self.pos, pos_before=pos_before, heading=self.heading, reference=reference, gates_crossed=gates,
            near_entrance=(self.phase == 1) & (to_entrance <= cfg.reward.alignment_radius_m),
            heading_error=wrap_angle(self.heading - cor[:, 2]),
            wrong_phase=(self.phase == 1) & inside,
            # Outside the walls while level with the corridor: what the conformance metric counts.
            out_of_bounds=(self.phase == 2) & alongside & ~inside,
            arrived=arrived,
        )
        reward, terms = step_reward(cfg.reward, cfg.separation_m, events)

        self.active &= ~arrived
        timeout = self._step_count >= cfg.n_steps
        wait = self.metering_wait(now_s)
        obs_all = self._observe(reference, wait)
        hold = (self.phase == 3) & ~arrived & (wait > 0.0) & (self._goal_distance() <= cfg.goal_radius_m)
        keys = list(terms)
        term_rows = np.stack([terms[k] for k in keys], axis=1).tolist()
        observations, rewards, terms_out, truncs, infos = {}, {}, {}, {}, {}
        for agent in self.agents:
            i = self._index[agent]
            observations[agent] = obs_all[i]
            rewards[agent] = float(reward[i])
            terms_out[agent] = bool(arrived[i])
            truncs[agent] = bool(timeout and not arrived[i])
            infos[agent] = {
                "reward_terms": dict(zip(keys, term_rows[i])),
                "phase": int(self.phase[i]),
                "corridor": int(self.corridor[i]),
                "arrived": bool(arrived[i]),
                "metering_hold": bool(hold[i]),
            }
        self.agents = [a for a in self.agents if not (terms_out[a] or truncs[a])]
        return observations, rewards, terms_out, truncs, infos

    def _active_index(self) -> np.ndarray:
        return np.array([self._index[a] for a in self.agents], dtype=int)

    def _check_actions(self, actions: Mapping[str, Any]) -> np.ndarray:
        """``(M, 2)`` actions of ``self.agents``; a missing, misshapen or non-finite one raises ValueError."""
        try:
            rows = [actions[a] for a in self.agents]
        except KeyError as exc:
            raise ValueError(f"no action for {exc.args[0]}") from None
        try:
            u = np.asarray(rows, dtype=float)
        except (ValueError, TypeError):
            u = None
        if u is None or u.shape != (len(rows), 2):
            for agent, a in zip(self.agents, rows):
                if np.shape(a) != (2,):
                    raise ValueError(f"action for {agent} must have shape (2,), got {np.shape(a)}")
        if not np.isfinite(u).all():
            bad = self.agents[int(np.flatnonzero(~np.isfinite(u).all(axis=1))[0])]
            raise ValueError(f"non-finite action for {bad}: {np.asarray(actions[bad]).tolist()}")
        return u

    def render(self) -> np.ndarray | None:
        if self.render_mode != "rgb_array":
            return None
        from .rendering import render_rgb

        return render_rgb(self.corridors, self.goals, self.pos, self.heading, self.active,
                          separation_m=self.config.separation_m, time_s=self._step_count * self.config.dt_s)

    def close(self) -> None:
        pass

    # --- engine --------------------------------------------------------------------------------------------
    def _advance_phases(self, counted: np.ndarray, s0: np.ndarray,
                        lat0: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Apply gate crossings of the step just integrated; returns gates crossed per aircraft and the
        corridor-frame ``s``, ``lat`` of the (possibly new) current corridors."""
        s1, lat1 = corridor_frame(self.corridors, self.corridor, self.pos)
        cor = self.corridors[self.corridor]
        half = 0.5 * cor[:, 4]
        entered = counted & (self.phase == 1) & gate_crossed(s0, s1, lat0, lat1, np.zeros_like(s0), half)
        self.phase[entered] = 2
        exited = counted & (self.phase == 2) & gate_crossed(s0, s1, lat0, lat1, cor[:, 3], half)
        for i in np.flatnonzero(exited):
            route = self.scenario.on_exit(self._rng, int(i), self.routes[i], int(self.corridor[i]))
            check_routes(self.layout, [route])
            self.routes[i] = route
            self.leg[i] += 1
            self._sync_routes()
            if self.leg[i] < len(route.corridors):
                self.corridor[i] = route.corridors[self.leg[i]]
                self.phase[i] = 1
            else:
                if route.goal is None:
                    raise ValueError(f"scenario {self.scenario.name!r} left aircraft {i} without a goal "
                                     "after its last corridor")
                self.phase[i] = 3
        if exited.any():
            s1, lat1 = corridor_frame(self.corridors, self.corridor, self.pos)
        return entered.astype(int) + exited.astype(int), s1, lat1

    def _sync_routes(self) -> None:
        """Refresh the per-aircraft arrays derived from the routes (they change only on reset and on exits)."""
        self._goal_idx = np.array([-1 if r.goal is None else r.goal for r in self.routes], dtype=int)
        # An open route (goal not yet assigned) will be extended, so its last corridor is not the final leg.
        self._final_leg = np.array([r.goal is not None and self.leg[i] >= len(r.corridors) - 1
                                    for i, r in enumerate(self.routes)])

    def _goal_distance(self) -> np.ndarray:
        g = self._goal_idx
        d = np.hypot(*(self.goals[np.maximum(g, 0)] - self.pos).T)
        return np.where(g >= 0, d, np.inf)

    def _accept_arrivals(self, counted: np.ndarray, now_s: float) -> np.ndarray:
        """Metering rule: of the aircraft in phase 3 within the goal radius, a goal accepts the nearest one,
        and only if ``metering_interval_s`` has passed since its last accepted arrival."""
        arrived = np.zeros(self.n_agents, dtype=bool)
        dist = self._goal_distance()
        goal = self._goal_idx
        ready = counted & (self.phase == 3) & (dist <= self.config.goal_radius_m)
        if not ready.any():
            return arrived
        interval = self.config.metering_interval_s
        for g in np.unique(goal[ready]):
            if now_s - self.last_arrival_s[g] < interval - 1e-9:
                continue
            cands = np.flatnonzero(ready & (goal == g))
            first = cands[np.argmin(dist[cands])]
            arrived[first] = True
            self.last_arrival_s[g] = now_s
            self.arrival_step[first] = self._step_count
        return arrived

    def metering_wait(self, now_s: float) -> np.ndarray:
        """Per aircraft, the time until its goal accepts the next arrival, over the metering interval."""
        interval = self.config.metering_interval_s
        goal = self._goal_idx
        if interval <= 0:
            return np.zeros(self.n_agents)
        free_at = self.last_arrival_s[np.maximum(goal, 0)] + interval
        return np.where(goal >= 0, np.clip((free_at - now_s) / interval, 0.0, 1.0), 0.0)

    def reference_points(self) -> np.ndarray:
        """``(N, 2)``: the entrance in phase 1, the exit in phase 2, the goal in phase 3."""
        entrance = self.corridors[self.corridor, :2]
        exit_ = self._exits[self.corridor]
        goal = self.goals[np.maximum(self._goal_idx, 0)]
        return np.where((self.phase == 1)[:, None], entrance, np.where((self.phase == 2)[:, None], exit_, goal))

    def targets(self) -> np.ndarray:
        """``(N, 2)``: the goal, or the current corridor's exit while the goal is not yet assigned."""
        g = self._goal_idx
        return np.where((g >= 0)[:, None], self.goals[np.maximum(g, 0)], self._exits[self.corridor])

    def all_observations(self) -> np.ndarray:
        """Observations ``(N, size)`` of every aircraft, active or not (a done one is flagged ``done``)."""
        return self._observe(self.reference_points(), self.metering_wait(self.time_s))

    def _observe(self, reference: np.ndarray, wait: np.ndarray) -> np.ndarray:
        state = FleetState(
            pos=self.pos, heading=self.heading, speed=self.speed, active=self.active, corridor=self.corridor,
            phase=self.phase, final_leg=self._final_leg, target=self.targets(), reference=reference,
            metering_wait=wait,
        )
        return build_observations(self.config, self.obs_layout, self.corridors, self.goals, state)

    @property
    def time_s(self) -> float:
        return self._step_count * self.config.dt_s

    @property
    def step_count(self) -> int:
        return self._step_count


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
    if isinstance(scenario, str):
        from .registry import make_scenario

        scenario = make_scenario(scenario, **dict(scenario_params or {}))
    elif scenario_params:
        raise ValueError("scenario_params applies only when the scenario is given by name")
    if not isinstance(scenario, Scenario):
        raise TypeError(f"scenario must be a name or a corridorsb3.Scenario, got {type(scenario).__name__}")
    config = merge_config(EnvConfig(), overrides)
    return CorridorEnv(scenario, n_agents=n_agents, config=config, seed=seed, render_mode=render_mode)
