"""corridorsb3: autonomous fixed-wing aircraft learning to fly through Advanced Air Mobility corridors."""

from __future__ import annotations

from typing import Any

__version__ = "0.1.0"

from .config import AIRCRAFT_PRESETS, AircraftConfig, EnvConfig, ObservationConfig, RewardConfig, merge_config
from .env import CorridorEnv, make_env
from .geometry import Corridor
from .observation import OBS_LAYOUT_VERSION, ObservationLayout
from .registry import UnknownScenarioError, available, make_scenario
from .scenario import Goal, Layout, Phase, Route, Scenario, Spawn

# Names that need torch or stable-baselines3 load on first use, so that `corridorsb3 scenarios` stays fast.
_LAZY = {
    "make_vec_env": "vec",
    "GraphAttentionExtractor": "features",
    "CentralCriticPolicy": "features",
    "TrainConfig": "train_config",
    "load_config": "train_config",
}

__all__ = [
    "AircraftConfig", "Corridor", "CorridorEnv", "EnvConfig", "Goal", "Layout", "OBS_LAYOUT_VERSION",
    "ObservationConfig", "ObservationLayout", "Phase", "RewardConfig", "Route", "Scenario", "Spawn",
    "UnknownScenarioError", "available", "make_env", "make_scenario", "merge_config", *_LAZY,
]


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
