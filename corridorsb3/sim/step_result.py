"""What one step of the engine did, per aircraft and per episode: :class:`StepResult`."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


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
    """

    reward: np.ndarray
    terms: dict[str, np.ndarray]
    arrived: np.ndarray
    terminated: np.ndarray
    truncated: np.ndarray
    timed_out: np.ndarray

    @classmethod
    def of(cls, reward: np.ndarray, terms: dict[str, np.ndarray], arrived: np.ndarray, counted: np.ndarray,
           active: np.ndarray, at_length: np.ndarray) -> "StepResult":
        """The result of a step that moved the aircraft ``counted`` ``(M,)``, after which ``active`` ``(M,)`` still fly
        and the episodes ``at_length`` ``(B,)`` reached their length: an episode ends once, in the step that leaves it
        no aircraft flying or brings it to its length."""
        episodes = at_length.shape[0]
        had = counted.reshape(episodes, -1).any(axis=1)
        flying = active.reshape(episodes, -1).any(axis=1)
        ended = had & (~flying | at_length)
        truncated = ended & flying
        return cls(reward=reward, terms=terms, arrived=arrived, terminated=ended & ~flying, truncated=truncated,
                   timed_out=active & np.repeat(truncated, active.shape[0] // episodes))

    @property
    def ended(self) -> np.ndarray:
        """``(B,)`` episodes that this step ended, one way or the other."""
        return self.terminated | self.truncated
