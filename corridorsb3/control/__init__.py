"""Non-learned control: the baseline controllers (flown from observations, like a policy) and the tactical
deconfliction layers."""

from __future__ import annotations

from typing import Callable

import numpy as np

from ..sim.config import EnvConfig
from ..sim.observation import ObservationLayout

#: The baseline controllers by the name ``--policy`` takes; each maps observations ``(B, size)`` to actions
#: ``(B, 2)`` in ``[-1, 1]``.
CONTROLLERS = ("scripted", "sequencer")


def make_controller(name: str, config: EnvConfig, layout: ObservationLayout) -> Callable[[np.ndarray], np.ndarray]:
    """The baseline controller ``name`` (one of :data:`CONTROLLERS`) for an env's configuration and layout."""
    if name == "scripted":
        from .scripted import ScriptedController

        return ScriptedController(config, layout)
    if name == "sequencer":
        from .sequencer import SequencerController

        return SequencerController(config, layout)
    raise ValueError(f"unknown controller {name!r}; known: {', '.join(CONTROLLERS)}")
