"""Environment throughput with random actions and full observations, against PettingZoo MPE simple_spread.

    python benchmarks/env_speed.py [--seconds 3]

Agent-steps/s = aircraft stepped per second of wall time (reset time included). MPE runs in the same process,
same conditions (continuous actions, a reset when its episode ends). Also measures how the cost of one step
grows with the number of aircraft, from 3 to 100, and fits the growth exponent.
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np

from _common import write


def time_parallel_env(env, seconds: float, seed: int = 0) -> tuple[float, float]:
    """(agent-steps/s, microseconds per env step) of a PettingZoo ParallelEnv under random actions."""
    env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    agents_stepped = steps = 0
    start = time.perf_counter()
    while time.perf_counter() - start < seconds:
        if not env.agents:
            env.reset()
        acts = {}
        for a in env.agents:
            space = env.action_space(a)
            acts[a] = rng.uniform(space.low, space.high).astype(np.float32)
        agents_stepped += len(acts)
        env.step(acts)
        steps += 1
    wall = time.perf_counter() - start
    return agents_stepped / wall, 1e6 * wall / steps


def time_fleet(fleet, seconds: float, seed: int = 0) -> float:
    """Agent-steps/s of a batched :class:`Fleet`: random actions, full observations every step, and each
    episode restarted as soon as it ends (all arrived or time limit)."""
    rng = np.random.default_rng(seed)
    b, n = fleet.n_envs, fleet.n_agents
    fleet.reset(range(b), [seed + k for k in range(b)])
    agents_stepped = 0
    start = time.perf_counter()
    while time.perf_counter() - start < seconds:
        fleet.observations()
        agents_stepped += int(fleet.active.sum())
        fleet.step(rng.uniform(-1, 1, (b * n, 2)))
        over = ~fleet.active.reshape(b, n).any(axis=1) | (fleet.step_count >= fleet.config.n_steps)
        if over.any():
            fleet.reset(np.flatnonzero(over), [None] * int(over.sum()))
    return agents_stepped / (time.perf_counter() - start)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=3.0)
    parser.add_argument("--scenario", default="consecutive")
    parser.add_argument("--name", default="env_speed", help="results/NAME.json")
    args = parser.parse_args()
    from corridorsb3 import make_env

    try:
        from mpe2 import simple_spread_v3
    except ImportError:
        print("benchmarks/env_speed.py needs mpe2: pip install -c constraints.txt -e '.[bench]'", file=sys.stderr)
        return 2
    rows = []
    for n in (3, 10, 20):
        ours, us = time_parallel_env(make_env(args.scenario, n_agents=n), args.seconds)
        rows.append({"env": f"corridorsb3 {args.scenario}", "agents": n, "agent_steps_per_s": round(ours),
                     "us_per_step": round(us, 1)})
        print(rows[-1])
    for n in (3, 10):
        mpe = simple_spread_v3.parallel_env(N=n, max_cycles=25, continuous_actions=True)
        theirs, us = time_parallel_env(mpe, args.seconds)
        rows.append({"env": "mpe2 simple_spread_v3", "agents": n, "agent_steps_per_s": round(theirs),
                     "us_per_step": round(us, 1)})
        print(rows[-1])
    try:
        from corridorsb3.env import make_fleet
    except ImportError:  # an older checkout without the batched engine (for before/after runs)
        make_fleet = None
    for n in (3, 10, 20) if make_fleet else ():
        b = 64
        rate = time_fleet(make_fleet(args.scenario, n_agents=n, n_envs=b), args.seconds)
        rows.append({"env": f"corridorsb3 {args.scenario}, Fleet engine, {b} episodes at once", "agents": n,
                     "agent_steps_per_s": round(rate)})
        print(rows[-1])
    def rate(prefix: str, n: int) -> float:
        return next(r["agent_steps_per_s"] for r in rows if r["env"].startswith(prefix) and r["agents"] == n)

    kinds = [("parallel_env", f"corridorsb3 {args.scenario}")]
    if make_fleet:
        kinds.append(("fleet", f"corridorsb3 {args.scenario}, Fleet"))
    ratio = {f"{kind}_N{n}": rate(prefix, n) / rate("mpe2", n) for n in (3, 10) for kind, prefix in kinds}
    scaling = []
    for n in (3, 5, 10, 20, 30, 50, 75, 100):
        env = make_env(args.scenario, n_agents=n, scenario_params={"spawn_depth_m": 40.0 * n + 1800.0,
                                                                   "spawn_width_m": 3000.0 + 40.0 * n})
        _, us = time_parallel_env(env, max(1.0, args.seconds / 3))
        scaling.append({"agents": n, "us_per_step": round(us, 1)})
        print(scaling[-1])
    ns = np.array([s["agents"] for s in scaling], float)
    us = np.array([s["us_per_step"] for s in scaling])
    big = ns >= 20
    exponent = float(np.polyfit(np.log(ns[big]), np.log(us[big]), 1)[0])
    import corridorsb3

    write(args.name, {"corridorsb3_path": corridorsb3.__file__,"throughput": rows, "ratio_to_mpe": {k: round(v, 2) for k, v in ratio.items()},
                        "scaling": scaling, "scaling_exponent_n_ge_20": round(exponent, 2)})
    return 0


if __name__ == "__main__":
    sys.exit(main())
