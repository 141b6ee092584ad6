"""The observation and action spaces of every consumer: the PettingZoo env, both training vectors and a loaded
model's policy. One function each, so that a space a zip was trained in is the space it is flown in."""

from __future__ import annotations

import gymnasium
import numpy as np


def observation_box(size: int, clip: float) -> gymnasium.spaces.Box:
    """``(size,)`` float32 in ``[-clip, clip]``: an observation (or a global state) of ``size`` features, clipped
    as :class:`~corridorsb3.sim.config.ObservationConfig` ``clip`` says."""
    return gymnasium.spaces.Box(-float(clip), float(clip), shape=(int(size),), dtype=np.float32)


def action_box() -> gymnasium.spaces.Box:
    """``(2,)`` float32 in ``[-1, 1]``: the normalised turn rate and acceleration
    (:func:`~corridorsb3.sim.dynamics.scale_action` scales them to the aircraft's limits)."""
    return gymnasium.spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
