"""corridorsb3 as a BenchMARL task (the ``[benchmarl]`` extra): :data:`CorridorTask` has a member per built-in
scenario (``SINGLE``, ``CONSECUTIVE``, ``SPLIT``, ``RANDOM``) and per installed network file, each flying the
batched TorchRL env :class:`~corridorsb3.envs.torchrl_env.CorridorTorchEnv`.

BenchMARL's command line knows only its own task list; run a task through its Python API::

    from benchmarl.algorithms import MappoConfig
    from benchmarl.experiment import Experiment, ExperimentConfig
    from benchmarl.models.mlp import MlpConfig
    from corridorsb3.benchmarl import CorridorTask

    experiment = Experiment(task=CorridorTask.CONSECUTIVE.get_task(), algorithm_config=MappoConfig.get_from_yaml(),
                            model_config=MlpConfig.get_from_yaml(), critic_model_config=MlpConfig.get_from_yaml(),
                            seed=0, config=ExperimentConfig.get_from_yaml())
    experiment.run()

:class:`BenchmarlPolicy` flies a trained experiment's actor in the package's evaluation, so that its Table 1 cells are
computed as a zip's are.

``get_task()`` reads the member's YAML (``corridorsb3/benchmarl_tasks/NAME.yaml``: ``n_agents``, ``setting``,
``scenario_params``); ``get_task(config={...})`` takes the same keys, checked by :class:`CorridorTaskConfig`.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Dict, List, Optional

import numpy as np
import torch
import yaml
from benchmarl.environments.common import Task, TaskClass
from torchrl.data import Composite
from torchrl.envs import EnvBase

from .envs.torchrl_env import GROUP, make_torchrl_env
from .sim.config import SETTINGS
from .sim.registry import describe, load_class

#: The folder of the members' YAML configs.
TASK_CONFIGS = Path(__file__).parent / "benchmarl_tasks"


@dataclass(frozen=True)
class CorridorTaskConfig:
    """A task's configuration.

    :param scenario: the scenario's or installed network's name (default: the member's).
    :param n_agents: aircraft per copy.
    :param setting: ``paper`` or ``authors-code``.
    :param aircraft: an aircraft preset on top of the setting (``None``: the setting's).
    :param scenario_params: the scenario's dataclass parameters.
    """

    scenario: str
    n_agents: int = 3
    setting: str = "paper"
    aircraft: Optional[str] = None
    scenario_params: Dict[str, Any] = field(default_factory=dict)

    @classmethod
    def parse(cls, name: str, config: Dict[str, Any]) -> "CorridorTaskConfig":
        """:raises ValueError: one line: an unknown key, a fleet size below 1, an unknown setting."""
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(config) - known)
        if unknown:
            raise ValueError(f"corridorsb3 task {name}: unknown key {unknown[0]!r}; keys are "
                             f"{', '.join(sorted(known))}")
        cfg = cls(**{"scenario": _scenario_of(name), **config})
        if isinstance(cfg.n_agents, bool) or not isinstance(cfg.n_agents, int) or cfg.n_agents < 1:
            raise ValueError(f"corridorsb3 task {name}: n_agents must be an integer >= 1, got {cfg.n_agents!r}")
        if cfg.setting not in SETTINGS:
            raise ValueError(f"corridorsb3 task {name}: setting must be one of {', '.join(SETTINGS)}, "
                             f"got {cfg.setting!r}")
        return cfg

    def env_kwargs(self) -> Dict[str, Any]:
        out: Dict[str, Any] = {"setting": self.setting}
        if self.aircraft:
            out["aircraft"] = self.aircraft
        if self.scenario_params:
            out["scenario_params"] = dict(self.scenario_params)
        return out


def _member(scenario: str) -> str:
    return scenario.upper().replace("-", "_").replace(".", "_")


def _scenario_of(member: str) -> str:
    for row in describe():
        if _member(row.name) == member.upper():
            return row.name
    raise ValueError(f"corridorsb3 task {member}: no installed scenario or network of that name")


class CorridorTaskClass(TaskClass):
    """The BenchMARL task class of every :data:`CorridorTask` member."""

    def __init__(self, name: str, config: Dict[str, Any]) -> None:
        super().__init__(name, config)
        self.settings = CorridorTaskConfig.parse(name, dict(config or {}))

    def get_env_fun(self, num_envs: int, continuous_actions: bool, seed: Optional[int], device: Any
                    ) -> Callable[[], EnvBase]:
        if not continuous_actions:
            raise ValueError("corridorsb3 tasks have continuous actions (turn rate, acceleration)")
        s = self.settings
        return lambda: make_torchrl_env(s.scenario, n_agents=s.n_agents, num_envs=num_envs, seed=seed,
                                        device=device, **s.env_kwargs())

    def supports_continuous_actions(self) -> bool:
        return True

    def supports_discrete_actions(self) -> bool:
        return False

    def max_steps(self, env: EnvBase) -> int:
        return env.fleet.scenario.longest_episode_steps(env.fleet.config)

    def has_render(self, env: EnvBase) -> bool:
        return False

    def group_map(self, env: EnvBase) -> Dict[str, List[str]]:
        return dict(env.group_map)

    def observation_spec(self, env: EnvBase) -> Composite:
        spec = env.full_observation_spec_unbatched.clone()
        del spec[(GROUP, "info")]
        if "state" in spec.keys():
            del spec["state"]
        return spec

    def info_spec(self, env: EnvBase) -> Optional[Composite]:
        return Composite({GROUP: Composite(info=env.full_observation_spec_unbatched[GROUP, "info"].clone(),
                                           shape=(env.n_agents,))})

    def state_spec(self, env: EnvBase) -> Optional[Composite]:
        if not env.has_state:
            return None
        return Composite(state=env.full_observation_spec_unbatched["state"].clone())

    def action_spec(self, env: EnvBase) -> Composite:
        return env.full_action_spec_unbatched

    def action_mask_spec(self, env: EnvBase) -> Optional[Composite]:
        return None

    @staticmethod
    def env_name() -> str:
        return "corridorsb3"


class _CorridorTasks(Task):
    """The members' behaviour: their class, and YAML configs read from :data:`TASK_CONFIGS`."""

    @staticmethod
    def associated_class():
        return CorridorTaskClass

    def get_from_yaml(self, path: Optional[str] = None) -> TaskClass:
        file = Path(path) if path is not None else TASK_CONFIGS / f"{self.name.lower()}.yaml"
        config = (yaml.safe_load(file.read_text()) or {}) if (path is not None or file.exists()) else {}
        return self.get_task(config=config)


def _fixed_fleet(name: str) -> bool:
    """Whether an installed scenario flies a fixed fleet: the TorchRL env does not fly streams."""
    try:
        return load_class(name)().stream() is None
    except Exception:   # a broken plugin is listed (and fails when used), as describe() lists it
        return True


#: A member per installed scenario and network file of fixed fleets (``CorridorTask.CONSECUTIVE``, a network
#: ``two-inflows`` as ``TWO_INFLOWS``); streams (``rate_per_hour``) are not members.
CorridorTask = _CorridorTasks("CorridorTask", {_member(row.name): None for row in describe() if _fixed_fleet(row.name)})


class BenchmarlPolicy:
    """A BenchMARL experiment's actor as the package's policy: observations ``(R, size)`` to actions ``(R, 2)``,
    deterministic (the distribution's mode), for :func:`~corridorsb3.analysis.evaluation.evaluate_rows`.

    The actor must be decentralised and shared (each aircraft's action depends on its own observation alone,
    through one set of weights: BenchMARL's default ``share_policy_params``), so rows are batched ``n_agents`` at
    a time, the last batch padded, whichever aircraft they came from.

    :param experiment: a BenchMARL ``Experiment`` on a :data:`CorridorTask`.
    :raises ValueError: for an experiment whose aircraft have weights of their own.
    """

    def __init__(self, experiment: Any) -> None:
        from benchmarl.models.mlp import MlpConfig

        if not experiment.config.share_policy_params or not isinstance(experiment.model_config, MlpConfig):
            raise ValueError("BenchmarlPolicy flies a shared MLP actor (share_policy_params: true, MlpConfig): the "
                             "package's evaluation does not keep an aircraft's row in the same place from step to "
                             "step, nor its neighbours in its batch")
        self.policy = experiment.policy
        self.device = next(experiment.policy.parameters()).device
        self.n_agents = len(experiment.group_map[GROUP])

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        from tensordict import TensorDict
        from torchrl.envs.utils import ExplorationType, set_exploration_type

        rows, n = obs.shape[0], self.n_agents
        padded = np.concatenate([obs, np.zeros(((-rows) % n, obs.shape[1]), dtype=obs.dtype)]).astype(np.float32)
        x = torch.as_tensor(padded.reshape(-1, n, obs.shape[1]), device=self.device)
        td = TensorDict({GROUP: TensorDict({"observation": x}, batch_size=x.shape[:2])}, batch_size=x.shape[:1])
        with torch.no_grad(), set_exploration_type(ExplorationType.DETERMINISTIC):
            out = self.policy(td)
        return out[GROUP, "action"].reshape(-1, 2)[:rows].cpu().numpy()
