"""``corridorsb3 scenarios --check``: a network file validated as an env would build it, without flying it."""

from __future__ import annotations

import os
from dataclasses import dataclass

from ..sim.network import is_network_path
from ..sim.network_lints import plausibility_warnings
from ..sim.registry import load_class
from .env import resolve


@dataclass(frozen=True)
class NetworkCheck:
    """A network file that passed: ``summary`` (counts, merges, splits, sha256) and its plausibility warnings."""

    path: str
    summary: str
    warnings: tuple[str, ...]


def check_network_file(path: str | os.PathLike) -> NetworkCheck:
    """Parse ``path``, build its scenario and config, and check that its own fleet (or, without one, a single
    aircraft) can be spawned; a stream's summary names its offered rate and its slots.

    :raises ValueError: one line: not a network file, or one that cannot be flown.
    :raises OSError: the file cannot be read.
    """
    path = str(path)
    if not is_network_path(path):
        raise ValueError(f"--check {path}: a network file ends in .yaml or .yml")
    cls = load_class(path)
    scenario, config = resolve(cls())
    net = cls.network
    scenario.check_fleet(net.aircraft or 1, config)
    summary = (f"{net.counts()}, merges {', '.join(net.merges()) or 'none'}, "
               f"splits {', '.join(net.splits()) or 'none'}; sha256 {net.sha256[:12]}")
    if net.is_stream:
        rates = ", ".join(f"{f.id} {f.rate_per_hour:g}" for f in net.inflows)
        removal = (f"removed after {net.max_flight_s:g} s aloft" if net.max_flight_s is not None
                   else "none removed")
        summary += (f"; stream: offered {net.offered_per_h:g} aircraft/h ({rates}), {net.aircraft} slots, "
                    f"{config.episode_s:g} s, {removal}")
    return NetworkCheck(path, summary, tuple(plausibility_warnings(net, config, path)))
