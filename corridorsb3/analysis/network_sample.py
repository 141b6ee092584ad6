"""``corridorsb3 networks sample``: one network of the ``random`` scenario's generator, written as a network file
that flies as the draw does, and optionally drawn flown by the sequencer."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

from ..control import make_controller
from ..envs.env import resolve
from ..envs.spec import EnvSpec
from ..fileio import atomic_path, check_writable_dir
from ..sim.generator import RandomNetworks, sample_network
from ..sim.network_scenario import network_scenario_class
from ..sim.observation import ObservationLayout
from .evaluation import run_episodes
from .plotting import plot_episode


def generator_params(items: Sequence[str]) -> dict[str, Any]:
    """``KEY=VALUE`` items as generator parameters, each value read as YAML (a number, a list or null).

    :raises ValueError: one line, naming the known keys.
    """
    import yaml

    known = sorted(f for f in RandomNetworks().params() if not f.startswith("_"))
    params = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or key not in known:
            raise ValueError(f"--param {item}: give KEY=VALUE with KEY one of {', '.join(known)}")
        try:
            params[key] = yaml.safe_load(value)
        except yaml.YAMLError:
            raise ValueError(f"--param {item}: the value is not a number, a list or null") from None
    return params


def write_sampled_network(out: Path, seed: int, param_items: Sequence[str], overrides: Mapping[str, Any],
                          setting: str, png: Path | None = None, agents: int = 5, force: bool = False,
                          report: Callable[[str], None] = print) -> None:
    """Draw network ``seed`` for ``overrides``' aircraft and write it to ``out`` (a ``.yaml``); with ``png``, also fly
    one episode of ``agents`` aircraft on it with the sequencer and draw it. Everything is checked before anything
    is written.

    :param param_items: generator parameters as ``KEY=VALUE`` items (:func:`generator_params`).
    :param setting: the setting's label, for the messages and the figure's title.
    :raises ValueError: one line: a bad name, an existing file without ``force``, a fleet the network cannot spawn.
    """
    if not out.name.lower().endswith((".yaml", ".yml")):
        raise ValueError(f"--out must be a .yaml file, got {out}")
    if png is not None and not png.name.lower().endswith(".png"):
        raise ValueError(f"--png must be a .png file, got {png}")
    for path in (out, png):
        if path is not None and path.exists() and not force:
            raise ValueError(f"{path} exists; use --force to overwrite it")
    space, config = resolve("random", scenario_params=generator_params(param_items), **overrides)
    net = sample_network(space, seed, config, with_text=True)
    scenario = network_scenario_class(net, str(out))()
    if png is not None:
        scenario.check_fleet(agents, config)
    for path, what in ((out, "network"), (png, "figure")):
        if path is not None:
            check_writable_dir(path, what)
    with atomic_path(out) as tmp:
        tmp.write_text(net.text)
    report(f"wrote {out}: {net.name}, {net.counts()}, merges {', '.join(net.merges()) or 'none'}, splits "
        f"{', '.join(net.splits()) or 'none'} ({setting})")
    if png is None:
        return
    _, flown = resolve(scenario, **overrides)
    sequencer = make_controller("sequencer", flown, ObservationLayout.of(flown))
    tr = run_episodes(sequencer, scenario, agents, 1, seed=seed, env=EnvSpec(overrides=dict(overrides)))
    arrived = int((tr.arrival_step[0] >= 0).sum())
    plot_episode(tr, str(png), title=f"{out.name} ({net.name}), {agents} aircraft, seed {seed}, sequencer, {setting}: "
                                     f"{arrived}/{agents} arrived")
    report(f"wrote {png}")
