"""Non-learned control: the baseline controllers (flown from observations, like a policy) and the tactical
deconfliction layers."""

from __future__ import annotations

from typing import Any, Callable

import numpy as np

from ..sim.config import EnvConfig
from ..sim.observation import ObservationLayout

#: The baseline controllers by the name ``--policy`` takes; each maps observations ``(B, size)`` to actions
#: ``(B, 2)`` in ``[-1, 1]``.
CONTROLLERS = ("scripted", "sequencer")


def controller_class(name: str) -> type:
    """The dataclass of the baseline controller ``name`` (one of :data:`CONTROLLERS`).

    :raises ValueError: an unknown name.
    """
    if name == "scripted":
        from .scripted import ScriptedController

        return ScriptedController
    if name == "sequencer":
        from .sequencer import SequencerController

        return SequencerController
    raise ValueError(f"unknown controller {name!r}; known: {', '.join(CONTROLLERS)}")


def make_controller(name: str, config: EnvConfig, layout: ObservationLayout,
                    **fields: Any) -> Callable[[np.ndarray], np.ndarray]:
    """The baseline controller ``name`` for an env's configuration and layout, with ``fields`` over its defaults.

    :raises ValueError: an unknown name; :raises TypeError: an unknown field.
    """
    return controller_class(name)(config, layout, **fields)
