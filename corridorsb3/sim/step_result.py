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

    @property
    def ended(self) -> np.ndarray:
        """``(B,)`` episodes that this step ended, one way or the other."""
        return self.terminated | self.truncated
