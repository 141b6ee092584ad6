"""The part of :class:`~corridorsb3.sim.engine.Fleet` that flies a stream (:class:`~corridorsb3.sim.scenario.Stream`)
in its slots: empty slots at reset, removals after ``max_flight_s``, the inflows' requests and the spawns into free
slots. A mixin of the engine's own state (its arrays are the fleet's), kept apart because a fixed fleet never runs
it."""

from __future__ import annotations

import numpy as np

from .geometry import wrap_angle
from .scenario import ALOFT, TIMEOUT, Phase, Route, check_routes
from .step_result import FlightExit

_APPROACH = int(Phase.APPROACH)


class StreamSlots:
    """Stream methods of :class:`~corridorsb3.sim.engine.Fleet` (they read and write its arrays)."""

    def _reset_stream(self, b: int) -> None:
        """Episode ``b`` of a stream starts with empty slots and empty queues; each inflow's first request is drawn."""
        n = self.n_agents
        rows = slice(b * n, (b + 1) * n)
        self.active[rows] = False
        self.flight[rows] = -1
        self.exit_reason[rows] = ALOFT
        self.arrival_step[rows] = -1
        self.phase[rows] = _APPROACH
        self.leg[rows] = 0
        self.corridor[rows] = 0
        self.routes[rows] = [Route((0,), None)] * n   # an empty slot's placeholder: never flown, never sensed
        self.spawned[b] = 0
        # The requests and the spawns draw from generators of their own, seeded from the episode's at its reset: the
        # traffic offered does not depend on what the aircraft do (split branches draw from the episode's), so that
        # policies and simulators flown on one seed face the same requests.
        seeds = self.rngs[b].integers(0, 2**63, size=2)
        self._spawn_rngs[b] = np.random.default_rng(int(seeds[1]))
        stream = self.episodes[b].scenario.stream()   # the episode's own: a scenario may draw one per episode
        self.queues.reset(b, np.random.default_rng(int(seeds[0])), stream)
        self._max_flight_s[b] = np.inf if stream.max_flight_s is None else stream.max_flight_s

    def _stream_step(self, stepped: np.ndarray, arrived: np.ndarray
                     ) -> tuple[np.ndarray, np.ndarray, tuple[FlightExit, ...], np.ndarray]:
        """The stream's part of a step, after its arrivals ``arrived`` ``(M,)`` and its reward (so that neither a
        leaving aircraft's reward nor the others' spacing terms see an aircraft that takes a slot in this step):
        aircraft aloft ``max_flight_s`` are removed, the inflows' requests up to now join their queues, and queued
        aircraft take free slots where their spawn area has room; then the snapshot is taken again. Returns the rows
        removed, the rows spawned (``(M,)`` each), the aircraft that left, and the removed aircraft's observations
        ``(R, size)`` as they stood before their removal (a truncation's: a learner bootstraps from them)."""
        n, cfg = self.n_agents, self.config
        removed = np.zeros_like(self.active)
        spawned = np.zeros_like(self.active)
        limits = self._max_flight_s
        limit = limits[self.env_of]
        removed_obs = np.zeros((0, self.obs_layout.size), dtype=np.float32)
        if np.isfinite(limits).any():
            aloft_s = (self.step_count[self.env_of] - self.entry_step) * cfg.dt_s
            removed = self.active & stepped[self.env_of] & (aloft_s >= limit - 1e-9)
            if removed.any():
                removed_obs = self.observations()[removed]
            self.active &= ~removed
            self.exit_reason[removed] = TIMEOUT
        exits = tuple(FlightExit(int(i), int(self.flight[i]), int(self.exit_reason[i]), self.routes[i],
                                 self.pos[i].copy()) for i in np.flatnonzero(arrived | removed))
        for b in np.flatnonzero(stepped):
            rng = self._spawn_rngs[b]
            self.queues.request_until(b, self.queues.rngs[b], self.step_count[b] * cfg.dt_s)
            if self.step_count[b] >= self.episode_steps[b]:
                continue   # the episode ends with this step: a new aircraft would leave as it appears
            rows = np.arange(b * n, (b + 1) * n)
            free = list(rows[~self.active[rows]])
            blocked: set[int] = set()
            # First come, first served over the inflows; an inflow with no room now waits for the next step.
            while free and (head := self.queues.next_in_line(b, blocked)) is not None:
                request_s, f = head
                others = self.pos[rows[self.active[rows]]]
                drawn = self.episodes[b].scenario.stream_spawn(rng, f, others, cfg)
                if drawn is None:
                    blocked.add(f)
                    continue
                self.queues.pop(b, f)
                route, p, hdg, spd = drawn
                i = int(free.pop(0))
                self._spawn_row(i, b, route, p, hdg, spd, f, request_s)
                spawned[i] = True
        if spawned.any():
            self._sync_routes(np.flatnonzero(spawned))
        if spawned.any() or removed.any():
            self.refresh()
        return removed, spawned, exits, removed_obs

    def _spawn_row(self, i: int, b: int, route: Route, pos: np.ndarray, heading: float, speed: float, inflow: int,
                   request_s: float) -> None:
        """Slot ``i`` of episode ``b`` takes a new aircraft of the stream (its routes are synced by the caller)."""
        check_routes(self.episodes[b].scenario.layout(), [route])
        self.pos[i] = pos
        self.heading[i] = wrap_angle(heading)
        self.speed[i] = self.draw_types(slice(i, i + 1), self._spawn_rngs[b], np.array([speed]), np.array([inflow]))[0]
        self.active[i] = True
        self.leg[i] = 0
        self.corridor[i] = route.corridors[0]
        self._corridor_row[i] = self._corridor_base[i] + self.corridor[i]
        self.phase[i] = _APPROACH
        self.arrival_step[i] = -1
        self.routes[i] = route
        self.flight[i] = self.spawned[b]
        self.spawned[b] += 1
        self.entry_step[i] = self.step_count[b]
        self.request_s[i] = request_s
        self.inflow[i] = inflow
        self.exit_reason[i] = ALOFT

    @property
    def requested(self) -> np.ndarray:
        """``(B,)`` aircraft requested so far in each episode: a stream's at its inflows, a fixed fleet's at reset."""
        return self.spawned.copy() if self.queues is None else self.queues.requested.copy()

    def queued(self) -> np.ndarray:
        """``(B,)`` aircraft waiting at each episode's inflows for a slot or for room (0 for a fixed fleet)."""
        return np.zeros(self.n_envs, dtype=int) if self.queues is None else self.queues.queued()
