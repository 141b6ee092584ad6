"""``corridorsb3 demo``: one episode flown by the scripted controller, summarised aircraft by aircraft."""

from __future__ import annotations

from typing import Any, Mapping

import numpy as np

from ..control.scripted import ScriptedController
from ..envs.env import make_env
from ..sim.sample_pairs import nearest_distance
from ..sim.registry import scenario_name
from ..sim.scenario import Scenario
from .tables import scenario_label


def demo_report(scenario: str | type[Scenario], n_agents: int, seed: int, setting: str,
                overrides: Mapping[str, Any] | None = None) -> str:
    """Fly one seeded episode of ``n_agents`` aircraft with the scripted controller and report, per aircraft,
    whether and when it arrived, the corridors it flew and its smallest distance to another aircraft, m.

    :param setting: the setting's label, for the header line (:func:`~corridorsb3.learn.flight.setting_label`).
    :param overrides: :class:`~corridorsb3.sim.config.EnvConfig` overrides (a setting, an aircraft preset).
    """
    env = make_env(scenario, n_agents=n_agents, seed=seed, **dict(overrides or {}))
    ctrl = ScriptedController(env.config, env.obs_layout)
    obs, _ = env.reset(seed=seed)
    n = env.n_agents
    min_sep = np.full(n, np.inf)
    legs = np.zeros(n, dtype=int)
    while env.agents:
        agents = list(env.agents)
        acts = ctrl(np.stack([obs[a] for a in agents]))
        obs, _, _, _, _ = env.step({a: acts[k] for k, a in enumerate(agents)})
        present = env.active | (env.arrival_step == env.step_count)   # those that arrived this step count
        min_sep = np.minimum(min_sep, nearest_distance(env.pos[None], present[None])[0])
        legs = np.maximum(legs, env.leg)
    lines = [f"scenario {scenario_label(scenario_name(scenario), 200)}, {n} aircraft ({setting}), seed {seed}, "
             f"scripted controller, {env.time_s:.0f} s flown",
             f"{'aircraft':<12} {'arrived':>7} {'time_s':>7} {'corridors':>9} {'min_sep_m':>9}"]
    for i, agent in enumerate(env.possible_agents):
        arrived = env.arrival_step[i] >= 0
        t = f"{env.arrival_step[i] * env.config.dt_s:.0f}" if arrived else "-"
        ms = f"{min_sep[i]:.0f}" if np.isfinite(min_sep[i]) else "-"
        lines.append(f"{agent:<12} {'yes' if arrived else 'no':>7} {t:>7} "
                     f"{legs[i]}/{len(env.routes[i].corridors):<7} {ms:>9}")
    lines.append(f"arrived: {int((env.arrival_step >= 0).sum())}/{n}")
    return "\n".join(lines)
