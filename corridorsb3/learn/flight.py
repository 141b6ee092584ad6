"""What is flown: a :class:`Flight` is a policy (a model zip, safely loaded, or a baseline controller) on a
scenario, in a setting, resolved once from what a user names. ``eval``, ``plot``, ``bluesky`` and the benchmark
driver all fly one; nothing here prints: what the resolver noticed comes back as notes and warnings.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Callable, Mapping, Sequence

import numpy as np

from ..envs.spec import EnvSpec
from ..sim.scenario import Scenario

if TYPE_CHECKING:
    from .card import ModelCard

#: The scenario a controller flies when none is named.
DEFAULT_CONTROLLER_SCENARIO = "consecutive"


@dataclass(frozen=True)
class Flight:
    """A policy on a scenario in a setting.

    :param policy: maps observations ``(B, size)`` to actions ``(B, 2)`` in ``[-1, 1]``.
    :param scenario: what :func:`~corridorsb3.envs.env.make_env` takes: a scenario's name or a network file's path,
        or, for a network known only by a model's record, the class that flies it.
    :param env: the env's settings: :class:`~corridorsb3.sim.config.EnvConfig` overrides and, on a model's own
        scenario, its ``scenario_params``.
    :param label: ``MODEL, setting NAME`` or ``CONTROLLER, setting NAME``.
    :param model: the zip's path; ``None`` for a controller.
    :param controller: the controller's name; ``None`` for a model.
    :param notes: what the resolver noticed (the scenario it chose, a model flown in another setting or on another
        network), one line each.
    :param warnings: a network file's plausibility warnings.
    """

    policy: Callable[[np.ndarray], np.ndarray]
    scenario: str | type[Scenario]
    env: EnvSpec
    label: str
    model: str | None = None
    controller: str | None = None
    notes: tuple[str, ...] = ()
    warnings: tuple[str, ...] = ()

    @property
    def scenario_name(self) -> str:
        from ..sim.registry import scenario_name

        return scenario_name(self.scenario)

    @property
    def setting(self) -> str:
        """``paper``, ``authors-code`` or ``custom`` (:meth:`~corridorsb3.envs.spec.EnvSpec.setting`)."""
        return self.env.setting(self.scenario)

    @property
    def aircraft(self) -> str:
        return self.env.aircraft

    def default_sizes(self, default: Sequence[int]) -> list[int]:
        """The fleet sizes flown when none is given: a stream's slots (its network's ``episode.aircraft``), else
        ``default``."""
        scenario, _ = self.env.resolve(self.scenario)
        slots = scenario.default_hyperparams().get("n_agents") if scenario.stream() is not None else None
        return [int(slots)] if slots else [int(n) for n in default]

    def check_size(self, n_agents: int) -> None:
        """``n_agents`` aircraft can be flown here (bounds, spawn area), before any episode runs.

        :raises ValueError: one line.
        """
        from ..envs.env import check_n_agents

        check_n_agents(n_agents)
        scenario, config = self.env.resolve(self.scenario)
        scenario.check_fleet(n_agents, config)   # what a Fleet checks, without building and resetting one


def setting_label(env: EnvSpec, scenario: str | type[Scenario] | None = None) -> str:
    """``setting NAME``, or for a mix, what it is made of (``setting custom: aircraft ..., metering ..., spawn ...``);
    on ``scenario``, why it does not fly the setting as named (a network's own metering, a plugin's own spawn)."""
    from ..sim.config import setting_of

    c = env.config()
    name = setting_of(c)
    why = env.setting_exception(scenario) if scenario and name != "custom" else None
    if why:
        return f"setting custom: {name}, but {why}"
    if name != "custom":
        return f"setting {name}"
    mix = (", mix " + " + ".join(f"{k} {w:g}" for k, w in sorted(c.aircraft_mix.items()))) if c.aircraft_mix else ""
    return (f"setting custom: aircraft {c.aircraft.preset}{mix}, metering {c.metering_per_min:g}/min, "
            f"spawn {c.spawn}")


def network_warnings(scenario: str | type[Scenario], env: EnvSpec) -> tuple[str, ...]:
    """A network's plausibility warnings under the settings ``env``; none for a plugin scenario."""
    from ..envs.env import resolve
    from ..sim.network_lints import plausibility_warnings
    from ..sim.registry import load_class, scenario_name

    cls = load_class(scenario)
    if getattr(cls, "network", None) is None:
        return ()
    _, config = resolve(cls(), **env.overrides)
    return tuple(plausibility_warnings(cls.network, config, scenario_name(scenario)))


def recorded_scenario(card: "ModelCard") -> tuple[str | type[Scenario], str]:
    """For a model whose network file is not where it was trained: the installed file with the same content, or
    else the scenario that flies the text the zip recorded; and a note that says which."""
    from ..sim.network import load_network
    from ..sim.registry import installed_networks, recorded_network

    path, sha = card.scenario, card.network.sha256
    for name, installed in installed_networks().items():
        if load_network(installed).sha256 == sha:
            # The path: a plugin of the same name (single, ...) is not this network.
            return installed, (f"the model's network file {path} is not here; flying the installed {name} "
                               f"({installed}), the same file (sha256 {sha[:12]})")
    return recorded_network(path, card.network.text), (
        f"the model's network file {path} is not here; flying the copy recorded in the model (sha256 {sha[:12]})")


def trained_scenario(card: "ModelCard") -> tuple[str | type[Scenario], tuple[str, ...]]:
    """The scenario a model flies when none is named: its own, or its recorded network where the file is gone."""
    from ..sim.network import is_network_path

    if card.network is not None and is_network_path(card.scenario) and not os.path.exists(card.scenario):
        found, note = recorded_scenario(card)
        return found, (note,)
    return card.scenario, ()


def fly_controller(name: str, scenario: str | None = None, overrides: Mapping[str, Any] | None = None,
                   fields: Mapping[str, Any] | None = None) -> Flight:
    """Controller ``name`` (:data:`~corridorsb3.control.CONTROLLERS`) on ``scenario`` (default
    :data:`DEFAULT_CONTROLLER_SCENARIO`) with env ``overrides`` (a ``setting``, an ``aircraft`` preset) and its
    dataclass ``fields`` over their defaults.

    :raises ValueError: one line: an unknown controller, scenario or field.
    """
    from ..control import make_controller
    from ..sim.observation import ObservationLayout
    from ..sim.registry import load_class

    notes = ()
    if scenario is None:
        scenario = DEFAULT_CONTROLLER_SCENARIO
        notes = (f"--policy {name} flies {scenario} (no --scenario given)",)   # the CLI's words: its option names it
    load_class(scenario)
    env = EnvSpec(overrides=overrides or {})
    _, config = env.resolve(scenario)
    try:
        actor = make_controller(name, config, ObservationLayout.of(config),
                                **dict(fields or {}))
    except TypeError as exc:   # a field the controller does not have
        raise ValueError(f"controller {name}: {exc}") from None
    return Flight(actor, scenario, env, f"{name}, {setting_label(env, scenario)}", controller=name,
                  notes=notes, warnings=network_warnings(scenario, env))


def fly_model(path: str | os.PathLike, scenario: str | None = None,
              overrides: Mapping[str, Any] | None = None) -> Flight:
    """The model zip at ``path`` (loaded without unpickling) on ``scenario`` (default: its own), in its own settings
    (:func:`~corridorsb3.learn.modelio.model_env`) with ``overrides`` on top: a ``setting`` replaces its aircraft,
    metering and spawn; its other recorded options (reward, observation, ...) stay.

    :raises ValueError: one line: an unreadable zip, an unknown scenario, settings this package refuses.
    """
    from ..analysis.evaluation import SB3Policy
    from ..sim.registry import load_class
    from .modelio import load_policy, model_env, network_note, read_card

    path = str(path)
    card = read_card(path)  # checks the file before torch is imported
    notes: list[str] = []
    if scenario is None:
        flown, found = trained_scenario(card)
        notes += found
    else:
        flown = scenario
    load_class(flown)
    differs = network_note(card, flown)
    if differs:
        notes.append(differs)
    env = model_env(card, flown, note=notes.append)
    trained = setting_label(env, flown)
    recorded = dict(env.overrides.get("observation") or {})
    env = env.with_overrides(overrides)
    # An override's observation replaces the recorded one whole (a shallow merge): the zip's own stays underneath,
    # and its layout always.
    obs = {**recorded, **dict(env.overrides.get("observation") or {}), "layout": card.obs_layout.built.version}
    if obs != env.overrides.get("observation"):
        env = env.with_overrides({"observation": obs})
    label = setting_label(env, flown) if overrides else trained
    if label != trained:
        notes.append(f"the model was trained in {trained}, flown here in {label}")
    env.resolve(flown)  # a model's env or scenario parameters this package refuses: one line
    warnings = network_warnings(flown, env)
    policy, _ = load_policy(path)
    return Flight(SB3Policy(policy), flown, env, f"{path}, {label}", model=path,
                  notes=tuple(notes), warnings=warnings)
