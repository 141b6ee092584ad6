"""One snapshot of a :class:`~corridorsb3.sim.engine.Fleet` per reset or step: the per-aircraft quantities that
several readers need (the reward, the observation, the critic block, the tactical deconfliction layers), computed
once by the engine instead of once per reader. Everything is over the fleet's flat ``M = B * N`` rows."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .observation import EntityGeometry


@dataclass
class Snapshot:
    """The fleet after its last reset or step (arrivals of that step already removed from ``active``).

    :param s: ``(M,)`` m along the current corridor's axis from its entrance.
    :param lat: ``(M,)`` m across it, positive to the left.
    :param reference: ``(M, 2)`` m: the entrance in phase 1, the exit in phase 2, the goal in phase 3.
    :param target: ``(M, 2)`` m: the goal, or the current exit while the goal is not yet assigned.
    :param progress: ``(M,)`` m along the route (:meth:`~corridorsb3.sim.engine.Fleet.route_progress`).
    :param wait: ``(M,)`` time until the aircraft's goal accepts the next arrival, over the metering interval.
    :param goal_distance: ``(M,)`` m to the assigned goal (``inf`` while none is).
    :param geometry: each aircraft's sensed set (its graph nodes' entities, offsets and distances) and its two
        nearest aircraft: sparse, ``O(M K)`` (:func:`~corridorsb3.sim.observation.sense_entities`).
    """

    s: np.ndarray
    lat: np.ndarray
    reference: np.ndarray
    target: np.ndarray
    progress: np.ndarray
    wait: np.ndarray
    goal_distance: np.ndarray
    geometry: EntityGeometry
