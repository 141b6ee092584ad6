"""What an env is built with besides its scenario and fleet size: an :class:`EnvSpec`, the scenario's parameters and
the :class:`~corridorsb3.sim.config.EnvConfig` overrides, kept apart, so that no consumer has to pick one out of the
other's mapping."""

from __future__ import annotations

import copy
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Mapping

from ..sim.config import EnvConfig, expand_setting, merge_config, setting_of

if TYPE_CHECKING:
    from ..sim.scenario import Scenario


@dataclass(frozen=True)
class EnvSpec:
    """The settings an env is built with on a scenario.

    :param scenario_params: the scenario's dataclass fields (its geometry), for a scenario given by name.
    :param overrides: :class:`~corridorsb3.sim.config.EnvConfig` fields on top of the scenario's defaults (a
        ``setting`` among them stands for its fields), e.g. ``{"reward": {"goal": 20.0}}``.
    """

    scenario_params: Mapping[str, Any] = field(default_factory=dict)
    overrides: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        # Copies, so that neither the caller's mappings nor a consumer's changes reach another holder.
        object.__setattr__(self, "scenario_params", copy.deepcopy(dict(self.scenario_params or {})))
        object.__setattr__(self, "overrides", copy.deepcopy(dict(self.overrides or {})))

    @classmethod
    def from_kwargs(cls, kwargs: Mapping[str, Any] | None) -> "EnvSpec":
        """The spec of :func:`~corridorsb3.envs.env.make_env`'s keyword arguments: ``scenario_params`` and the
        config overrides beside it."""
        kwargs = dict(kwargs or {})
        return cls(kwargs.pop("scenario_params", None) or {}, kwargs)

    def kwargs(self) -> dict[str, Any]:
        """The keyword arguments of :func:`~corridorsb3.envs.env.make_env`, :func:`~corridorsb3.envs.env.make_fleet`,
        :func:`~corridorsb3.envs.env.resolve` and :func:`~corridorsb3.envs.vec.make_vec_env`."""
        return {"scenario_params": copy.deepcopy(dict(self.scenario_params)), **copy.deepcopy(dict(self.overrides))}

    def with_overrides(self, extra: Mapping[str, Any] | None) -> "EnvSpec":
        """These settings with ``extra`` on top, key by key: a ``setting`` in it replaces the aircraft, metering and
        spawn; the other recorded options (reward, observation, ...) stay."""
        if not extra:
            return self
        return EnvSpec(self.scenario_params, {**self.overrides, **expand_setting(dict(extra))})

    def with_params(self, scenario_params: Mapping[str, Any]) -> "EnvSpec":
        return EnvSpec(scenario_params, self.overrides)

    def resolve(self, scenario: "str | Scenario | type[Scenario]") -> "tuple[Scenario, EnvConfig]":
        """The scenario object and the validated config an env of these settings flies on ``scenario``
        (:func:`~corridorsb3.envs.env.resolve`)."""
        from .env import resolve

        return resolve(scenario, **self.kwargs())

    def config(self) -> EnvConfig:
        """The :class:`~corridorsb3.sim.config.EnvConfig` of the overrides alone, without a scenario's defaults: its
        aircraft, metering, spawn, ..."""
        return merge_config(EnvConfig(), self.overrides)

    @property
    def aircraft(self) -> str:
        """The preset name (``paper``, ``authors-code`` or ``custom``) of the aircraft limits flown."""
        return self.config().aircraft.preset

    def setting(self, scenario: "str | type[Scenario] | None" = None) -> str:
        """The setting (``paper``, ``authors-code`` or ``custom``) flown (:func:`~corridorsb3.sim.config.setting_of`);
        on ``scenario``, ``custom`` as well where the scenario does not follow it (:meth:`setting_exception`)."""
        name = setting_of(self.config())
        return "custom" if name != "custom" and scenario and self.setting_exception(scenario) else name

    def setting_exception(self, scenario: "str | type[Scenario]") -> str | None:
        """Why ``scenario`` does not fly the setting as named, or ``None``: a network file's goals with their own
        metering intervals, a plugin with its own ``spawn()``."""
        from ..sim.network_scenario import NetworkScenario
        from ..sim.scenario import Scenario

        scn, _ = self.resolve(scenario)
        own = [g.metering_interval_s for g in scn.layout().goals if g.metering_interval_s is not None]
        if own:
            return f"its goals keep their own metering ({', '.join(f'{v:g} s' for v in own)})"
        if any(scn.aircraft_mixes()):
            return "its inflows fly aircraft types of their own (aircraft:)"
        if type(scn).spawn not in (Scenario.spawn, NetworkScenario.spawn):
            return "its own spawn"
        return None
