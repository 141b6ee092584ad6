"""``corridorsb3 demo`` of a stream: one episode flown by the scripted controller, summarised inflow by inflow."""

from __future__ import annotations

from typing import Any, Mapping

import numpy as np

from ..control.scripted import ScriptedController
from ..envs.env import make_fleet
from ..envs.spec import EnvSpec
from ..sim.registry import scenario_name
from ..sim.scenario import ARRIVED, REMOVAL_REASONS, Scenario
from .evaluation import run_episodes
from .metrics import flight_free_flight_s
from .tables import scenario_label
from .traffic import stream_accounting


def stream_demo_report(scenario: str | type[Scenario], n_slots: int, seed: int, setting: str,
                       overrides: Mapping[str, Any] | None = None) -> str:
    """Fly one seeded episode of a stream in ``n_slots`` slots with the scripted controller and report its
    accounting, then per inflow: aircraft spawned, arrived, removed and aloft at the end, their mean time aloft
    and mean delay (s).

    :param setting: the setting's label, for the header line.
    """
    fleet = make_fleet(scenario, n_agents=n_slots, **dict(overrides or {}))
    if fleet.per_episode_layouts:
        raise ValueError(f"the stream demo flies one network; scenario {scenario_name(scenario)!r} draws one per "
                         "episode (write one with corridorsb3 networks sample and fly its file)")
    ctrl = ScriptedController(fleet.config, fleet.obs_layout)
    tr = run_episodes(ctrl, scenario, n_slots, 1, seed=seed, env=EnvSpec(overrides=dict(overrides or {})))
    acc = stream_accounting(tr)
    net = getattr(fleet.scenario, "network", None)
    names = [f.id for f in net.inflows] if net is not None else [str(k) for k in range(len(fleet.stream.rates_per_h))]
    lines = [f"scenario {scenario_label(scenario_name(scenario), 200)}, a stream of {acc.offered_per_h:g} aircraft/h "
             f"in {n_slots} slots ({setting}), seed {seed}, scripted controller, {tr.episode_lengths[0] * tr.dt:.0f} s "
             "flown",
             f"requested {acc.requested}, spawned {acc.spawned} = arrived {acc.arrived} + aloft at the end "
             f"{acc.aloft_at_end} + removed {acc.removed}; queued at the end {acc.queued_at_end}; throughput "
             f"{acc.throughput_per_h:.1f}/h, delay {acc.delay_s:.1f} s",
             f"{'inflow':<12} {'rate/h':>7} {'spawned':>7} {'arrived':>7} {'removed':>7} {'aloft':>5} "
             f"{'aloft_s':>7} {'delay_s':>7}"]
    flown = tr.flight_slot[0] >= 0
    arrived = flown & (tr.flight_reason[0] == ARRIVED)
    removed = flown & np.isin(tr.flight_reason[0], list(REMOVAL_REASONS))
    aloft_s = (tr.flight_exit_step[0] - tr.flight_entry_step[0]) * tr.dt
    delay = tr.flight_exit_step[0] * tr.dt - tr.flight_request_s[0] - flight_free_flight_s(tr)[0]
    for k, (name, rate) in enumerate(zip(names, fleet.stream.rates_per_h)):
        mine = flown & (tr.flight_inflow[0] == k)
        mean = (lambda v, m: f"{v[m].mean():.0f}" if m.any() else "-")
        lines.append(f"{name:<12} {rate:>7g} {int(mine.sum()):>7} {int((mine & arrived).sum()):>7} "
                     f"{int((mine & removed).sum()):>7} {int((mine & ~arrived & ~removed).sum()):>5} "
                     f"{mean(aloft_s, mine & arrived):>7} {mean(delay, mine & arrived):>7}")
    return "\n".join(lines)
