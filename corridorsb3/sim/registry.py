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
    """Names of all installed scenario plugins, sorted (the installed network files: :func:`installed_networks`)."""
    return sorted(_entry_points())


def installed_networks() -> dict[str, str]:
    """The network files installed with the package (``scenarios/networks``, package data), by name (the file's
    stem) -> path, so that ``--scenario two-inflows`` works from any folder. A plugin of the same name wins."""
    from importlib import resources

    try:
        root = resources.files("corridorsb3_scenarios") / "networks"
    except ModuleNotFoundError:
        return {}
    out: dict[str, str] = {}
    stack = [root]
    while stack:
        folder = stack.pop()
        for item in sorted(folder.iterdir(), key=lambda t: t.name):
            if item.is_dir():
                stack.append(item)
            elif item.name.endswith((".yaml", ".yml")):
                out.setdefault(item.name.rsplit(".", 1)[0], str(item))
    return out


def recorded_network(path: str, text: str) -> type[Scenario]:
    """The scenario that flies the network ``text`` (validated as a file would be), named ``path``: a model records
    its network's text, so it flies where the file is not. Pass the class where a scenario's name goes.

    :raises NetworkError: a text that cannot be flown (a ``ValueError``, one line).
    """
    from .network import parse_network
    from .network_scenario import network_scenario_class

    return network_scenario_class(parse_network(text, path), path)


def scenario_name(scenario: "str | type[Scenario] | Scenario") -> str:
    """The name a scenario is recorded and shown under: the name itself, or a class's or instance's ``name`` (empty
    for one that no registry lookup named)."""
    return scenario if isinstance(scenario, str) else str(getattr(scenario, "name", ""))


def load_class(name: "str | type[Scenario]") -> type[Scenario]:
    """The scenario class registered under ``name``, or, for a path ending in ``.yaml`` / ``.yml``, the class that
    flies that network file (:mod:`corridorsb3.sim.network_scenario`), read and validated; a class is its own.

    :raises UnknownScenarioError: naming the available scenarios.
    :raises NetworkError: for a network file that cannot be flown (a ``ValueError``, one line).
    """
    from .network import is_network_path, load_network
    from .network_scenario import network_scenario_class

    if isinstance(name, type) and issubclass(name, Scenario):
        return name
    if is_network_path(name):
        return network_scenario_class(load_network(name), name)
    eps = _entry_points()
    if name not in eps:
        nets = installed_networks()
        if name in nets:
            return network_scenario_class(load_network(nets[name]), name)
        names = ", ".join(sorted(eps) + sorted(set(nets) - set(eps))) or "none installed"
        raise UnknownScenarioError(f"unknown scenario {name!r}; available: {names}")
    cls = eps[name].load()
    if not (isinstance(cls, type) and issubclass(cls, Scenario)):
        raise TypeError(f"entry point {name!r} ({eps[name].value}) is not a corridorsb3.Scenario subclass")
    cls.name = name  # the entry point's name is the scenario's name: written once, in the plugin's metadata
    return cls


def make_scenario(name: "str | type[Scenario]", **params: Any) -> Scenario:
    """Instantiate scenario ``name`` (or a scenario class) with its dataclass parameters ``params``."""
    cls = load_class(name)
    if params and getattr(cls, "network", None) is not None:
        raise ValueError(f"network {scenario_name(cls)}: a network file takes no scenario parameters; edit the file "
                         "instead")
    try:
        scenario = cls(**params)
    except TypeError as exc:
        raise ValueError(f"bad parameters for scenario {scenario_name(cls)!r}: {exc}") from None
    scenario.validate()
    return scenario


def describe() -> list[ScenarioInfo]:
    """Name, module (or a network's installed path) and one-line description of every installed scenario: the
    plugins, then the installed network files that no plugin's name shadows."""
    out = []
    eps = _entry_points()
    for name, ep in sorted(eps.items()):
        module = ep.value.split(":")[0]
        try:
            desc = load_class(name).description or "(no description)"
        except Exception as exc:  # a broken plugin must not hide the others
            desc = f"(failed to load: {type(exc).__name__}: {exc})"
        out.append(ScenarioInfo(name, module, desc))
    for name, path in sorted(installed_networks().items()):
        if name in eps:
            continue
        try:
            desc = load_class(name).description
        except Exception as exc:
            desc = f"(failed to load: {type(exc).__name__}: {exc})"
        shown = path.replace("\\", "/")
        shown = "corridorsb3_scenarios/" + shown[shown.rindex("networks/"):] if "networks/" in shown else shown
        out.append(ScenarioInfo(name, shown, desc))
    return out
