"""What the readers of a :class:`~corridorsb3.sim.engine.Fleet` see of it (the observations, a critic's blocks, the
global state, each aircraft's reference point and target), computed from its state and snapshot. A mixin of the
engine: it reads the fleet's arrays and never writes them."""

from __future__ import annotations

import numpy as np

from .observation import FleetState, build_observations
from .scenario import Phase
from .state import CriticLayout, build_critic_block, build_state

_APPROACH, _INSIDE = int(Phase.APPROACH), int(Phase.INSIDE)


class FleetViews:
    """Read-only views of :class:`~corridorsb3.sim.engine.Fleet`."""

    def state(self) -> np.ndarray:
        """Global states ``(B, state_layout.size)`` float32, one per episode (:mod:`corridorsb3.sim.state`).

        :raises ValueError: where episodes may fly different layouts (the state encodes one).
        """
        if self.per_episode_layouts:
            raise ValueError(f"scenario {self.scenario.name!r} gives each episode its own layout; the global state "
                             "(and so a central critic) encodes one layout")
        return build_state(self.config, self.state_layout, self.corridors, self.pos, self.heading, self.speed,
                           self.phase, self.corridor, self.active, self.goal_clocks())

    def critic_blocks(self, layout: CriticLayout, envs: np.ndarray | None = None) -> np.ndarray:
        """``(M, layout.size)``: what a centralised critic sees of each aircraft's episode
        (:func:`corridorsb3.sim.state.build_critic_block`). Never part of an observation.

        :param envs: only these episodes, as in :meth:`observations`.
        """
        snap = self.snapshot
        rows = slice(None) if envs is None else self._rows_of(envs)
        n = self.n_agents
        return build_critic_block(self.config, layout, n, self.pos[rows], self.heading[rows],
                                  self.speed[rows], self.phase[rows], self.active[rows], snap.target[rows],
                                  snap.progress[rows], snap.wait[rows])

    def reference_points(self) -> np.ndarray:
        """``(M, 2)``: the entrance in phase 1, the exit in phase 2, the goal in phase 3."""
        entrance = self._corridor_table[self._corridor_row, :2]
        exit_ = self._exit_table[self._corridor_row]
        goal = self._goal_table[self._goal_base + np.maximum(self._goal_idx, 0)]
        return np.where((self.phase == _APPROACH)[:, None], entrance,
                        np.where((self.phase == _INSIDE)[:, None], exit_, goal))

    def targets(self) -> np.ndarray:
        """``(M, 2)``: the goal, or the current corridor's exit while the goal is not yet assigned."""
        g = self._goal_idx
        return np.where((g >= 0)[:, None], self._goal_table[self._goal_base + np.maximum(g, 0)],
                        self._exit_table[self._corridor_row])

    def observations(self, envs: np.ndarray | None = None) -> np.ndarray:
        """Observations ``(M, size)`` of every aircraft, active or not (a done one is flagged ``done``), from
        :attr:`snapshot`.

        :param envs: only these episodes: ``(len(envs) * n_agents, size)``, rows in the order of ``envs``
            (aircraft see only their own episode, so a subset gives the same rows as the whole).
        """
        snap = self.snapshot
        if envs is None:
            rows, episodes, geometry, goals = slice(None), self.n_envs, snap.geometry, self.episode_goals
        else:
            rows = self._rows_of(envs)
            episodes, geometry, goals = len(envs), snap.geometry.rows(rows), self.episode_goals[np.asarray(envs)]
        ahead = {}
        if "next_gate" in self.obs_layout.ego_slices:
            gate, turn = self.route_ahead()
            ahead = dict(next_gate=gate[rows], next_turn_rad=turn[rows],
                         route_left_m=self._route_len_m[rows] - snap.progress[rows])
        state = FleetState(
            pos=self.pos[rows], heading=self.heading[rows], speed=self.speed[rows], active=self.active[rows],
            corridor=self._corridor_row[rows], phase=self.phase[rows], final_leg=self._final_leg[rows],
            target=snap.target[rows], reference=snap.reference[rows], metering_wait=snap.wait[rows],
            progress=snap.progress[rows], episodes=episodes, geometry=geometry, s=snap.s[rows], lat=snap.lat[rows],
            limits=self.limits.rows(rows), **ahead,
        )
        return build_observations(self.config, self.obs_layout, self._corridor_table, goals, state)

    def route_ahead(self) -> tuple[np.ndarray, np.ndarray]:
        """``(M, 2)`` m, ``(M,)`` rad: each aircraft's next gate (the next corridor's exit; on the final leg its
        goal; the current exit while its route is open) and the turn there (the next corridor's axis, or on the
        final leg the bearing from the last exit to the goal, minus the current axis; 0 while the route is open)."""
        return self._next_gate, self._next_turn   # kept by the engine whenever routes change (_sync_ahead)
