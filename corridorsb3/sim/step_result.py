"""What one step of the engine did, per aircraft and per episode: :class:`StepResult`."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .scenario import Route


@dataclass(frozen=True)
class FlightExit:
    """A stream's aircraft that left its slot in a step: the flat ``row`` of the slot, its ``flight`` number within
    its episode, why (``reason``: :data:`~corridorsb3.sim.scenario.ARRIVED` or ``TIMEOUT``), its ``route`` as
    flown (a split's branch included) and where it was when it left, ``pos`` ``(2,)`` m."""

    row: int
    flight: int
    reason: int
    route: Route
    pos: np.ndarray


@dataclass(frozen=True)
class StepResult:
    """What one :meth:`Fleet.step` (or :meth:`Fleet.step_to`) did: per aircraft over all ``M`` rows, per episode over
    all ``B``; zero or ``False`` outside the stepped episodes.

    :param reward: ``(M,)`` each aircraft's reward of the step (zero for one not flying).
    :param terms: the reward's named terms, each ``(M,)`` (:func:`~corridorsb3.sim.reward.step_reward`).
    :param arrived: ``(M,)`` aircraft that arrived in this step (they terminate).
    :param terminated: ``(B,)`` episodes that this step ended with every aircraft arrived.
    :param truncated: ``(B,)`` episodes that this step brought to their length (:attr:`Fleet.episode_steps`) with
        aircraft still flying: a time limit, where a learner bootstraps.
    :param timed_out: ``(M,)`` the aircraft still flying in a truncated episode.
    :param removed: ``(M,)`` a stream's aircraft removed in this step, aloft ``max_flight_s``
        (:class:`~corridorsb3.sim.scenario.Stream`): cut by a time limit of their own.
    :param spawned: ``(M,)`` slots of a stream that a new aircraft took in this step (after the others moved:
        its first move is the next step's).
    :param exits: a stream's aircraft that left their slots in this step, in row order (before any refill).
    :param removed_observation: ``(R, size)`` the observations of the ``removed`` rows, in row order, as they stood
        after the step's move and before the removal (the observation a learner bootstraps a truncation from).
    """

    reward: np.ndarray
    terms: dict[str, np.ndarray]
    arrived: np.ndarray
    terminated: np.ndarray
    truncated: np.ndarray
    timed_out: np.ndarray
    removed: np.ndarray
    spawned: np.ndarray
    exits: tuple[FlightExit, ...] = ()
    removed_observation: np.ndarray | None = None

    @classmethod
    def of(cls, reward: np.ndarray, terms: dict[str, np.ndarray], arrived: np.ndarray, counted: np.ndarray,
           active: np.ndarray, at_length: np.ndarray, stream: np.ndarray | None = None,
           removed: np.ndarray | None = None, spawned: np.ndarray | None = None,
           exits: tuple[FlightExit, ...] = (), removed_observation: np.ndarray | None = None) -> "StepResult":
        """The result of a step that moved the aircraft ``counted`` ``(M,)``, after which ``active`` ``(M,)`` still fly
        and the episodes ``at_length`` ``(B,)`` reached their length: an episode ends once, in the step that leaves it
        no aircraft flying or brings it to its length. An episode of a stream (``stream`` ``(B,)``, stepped) ends
        only at its length, truncated, whether or not its slots hold aircraft then."""
        episodes = at_length.shape[0]
        had = counted.reshape(episodes, -1).any(axis=1)
        flying = active.reshape(episodes, -1).any(axis=1)
        ended = had & (~flying | at_length)
        truncated = ended & flying
        if stream is not None:
            ended = np.where(stream, at_length, ended)
            truncated = np.where(stream, at_length, truncated)
        none = np.zeros_like(arrived)
        return cls(reward=reward, terms=terms, arrived=arrived, terminated=ended & ~truncated, truncated=truncated,
                   timed_out=active & np.repeat(truncated, active.shape[0] // episodes),
                   removed=none if removed is None else removed, spawned=none if spawned is None else spawned,
                   exits=exits, removed_observation=removed_observation)

    @property
    def ended(self) -> np.ndarray:
        """``(B,)`` episodes that this step ended, one way or the other."""
        return self.terminated | self.truncated
