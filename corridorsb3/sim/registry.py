"""Discovery of scenario plugins through the ``corridorsb3.scenarios`` entry-point group.

The built-in scenarios are registered there exactly as a third-party plugin would be (see ``setup.cfg``). A
plugin package declares, in its own metadata::

    [options.entry_points]
    corridorsb3.scenarios =
        my_layout = my_package.my_module:MyScenario
"""

from __future__ import annotations

from dataclasses import dataclass
from importlib.metadata import entry_points
from typing import Any

from .scenario import Scenario

GROUP = "corridorsb3.scenarios"


class UnknownScenarioError(ValueError):
    """A scenario name that no installed plugin provides."""


@dataclass(frozen=True)
class ScenarioInfo:
    name: str
    module: str
    description: str


def _entry_points() -> dict[str, Any]:
    return {ep.name: ep for ep in entry_points(group=GROUP)}


def available() -> list[str]:
    """Names of all installed scenarios, sorted."""
    return sorted(_entry_points())


def load_class(name: str) -> type[Scenario]:
    """The scenario class registered under ``name``, or, for a path ending in ``.yaml`` / ``.yml``, the class that
    flies that network file (:mod:`corridorsb3.sim.network`), read and validated.

    :raises UnknownScenarioError: naming the available scenarios.
    :raises NetworkError: for a network file that cannot be flown (a ``ValueError``, one line).
    """
    from .network import is_network_path, load_network, network_scenario_class

    if is_network_path(name):
        return network_scenario_class(load_network(name), name)
    eps = _entry_points()
    if name not in eps:
        names = ", ".join(sorted(eps)) or "none installed"
        raise UnknownScenarioError(f"unknown scenario {name!r}; available: {names}")
    cls = eps[name].load()
    if not (isinstance(cls, type) and issubclass(cls, Scenario)):
        raise TypeError(f"entry point {name!r} ({eps[name].value}) is not a corridorsb3.Scenario subclass")
    cls.name = name  # the entry point's name is the scenario's name: written once, in the plugin's metadata
    return cls


def make_scenario(name: str, **params: Any) -> Scenario:
    """Instantiate scenario ``name`` with its dataclass parameters ``params``."""
    cls = load_class(name)
    if params and getattr(cls, "network", None) is not None:
        raise ValueError(f"network {name}: a network file takes no scenario parameters; edit the file instead")
    try:
        scenario = cls(**params)
    except TypeError as exc:
        raise ValueError(f"bad parameters for scenario {name!r}: {exc}") from None
    scenario.validate()
    return scenario


def describe() -> list[ScenarioInfo]:
    """Name, module and one-line description of every installed scenario."""
    out = []
    for name, ep in sorted(_entry_points().items()):
        module = ep.value.split(":")[0]
        try:
            desc = load_class(name).description or "(no description)"
        except Exception as exc:  # a broken plugin must not hide the others
            desc = f"(failed to load: {type(exc).__name__}: {exc})"
        out.append(ScenarioInfo(name, module, desc))
    return out
