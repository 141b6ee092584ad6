"""corridorsb3: autonomous fixed-wing aircraft learning to fly through Advanced Air Mobility corridors.

The package reads bottom-up, and imports run downward only:

- :mod:`corridorsb3.fileio`: atomic file writes (imports nothing of the package);
- :mod:`corridorsb3.sim`: the simulated world (config, geometry, dynamics, scenario plugins and their registry,
  the batched engine ``Fleet``, observation, reward, global state);
- :mod:`corridorsb3.control`: non-learned control (the scripted controller, tactical deconfliction);
- :mod:`corridorsb3.envs`: the PettingZoo env, the two SB3 vectors, rendering;
- :mod:`corridorsb3.analysis`: trajectories, metrics, evaluation, plots, the paper's bar, cross-checks;
- :mod:`corridorsb3.bridges`: other simulators flying the package's policies (BlueSky);
- :mod:`corridorsb3.learn`: features extractors, training configuration, training, callbacks, model zips,
  sweeps;
- :mod:`corridorsb3.cli`: the command line.
"""

from __future__ import annotations

from typing import Any

__version__ = "0.1.0"

from .sim.config import AIRCRAFT_PRESETS, AircraftConfig, EnvConfig, ObservationConfig, RewardConfig, merge_config
from .envs.env import CorridorEnv, make_env
from .envs.spec import EnvSpec
from .sim.geometry import Corridor
from .sim.observation import OBS_LAYOUT_VERSION, ObservationLayout
from .sim.registry import UnknownScenarioError, available, make_scenario
from .sim.scenario import Goal, Layout, Phase, Route, Scenario, Spawn

# Names that need torch or stable-baselines3 load on first use, so that `corridorsb3 scenarios` stays fast.
_LAZY = {
    "make_vec_env": "envs.vec",
    "GraphAttentionExtractor": "learn.features",
    "CentralCriticPolicy": "learn.features",
    "TrainConfig": "learn.train_config",
    "load_config": "learn.train_config",
    "ModelCard": "learn.card",
    "load_policy": "learn.modelio",
    "model_env": "learn.modelio",
    "read_card": "learn.modelio",
    "make_torchrl_env": "envs.torchrl_env",   # the [benchmarl] extra: torchrl and tensordict
}

__all__ = [
    "AIRCRAFT_PRESETS", "AircraftConfig", "Corridor", "CorridorEnv", "EnvConfig", "EnvSpec", "Goal", "Layout",
    "OBS_LAYOUT_VERSION",
    "ObservationConfig", "ObservationLayout", "Phase", "RewardConfig", "Route", "Scenario", "Spawn",
    "UnknownScenarioError", "available", "make_env", "make_scenario", "merge_config",
    *(name for name in _LAZY if name != "make_torchrl_env"),   # a star import needs no optional extra
]


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
