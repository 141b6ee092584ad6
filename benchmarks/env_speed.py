"""Environment throughput with random actions and full observations, against PettingZoo MPE simple_spread.

    python benchmarks/env_speed.py [--seconds 3]
    python benchmarks/env_speed.py --scenario scenarios/networks/two-inflows.yaml --vector-sizes 10 40 --name NAME
    python benchmarks/env_speed.py --vector-sizes 10 --layout 3 --aircraft-mix paper=0.7 light=0.3 --name NAME

Agent-steps/s = aircraft stepped per second of wall time (reset time included). MPE runs in the same process,
same conditions (continuous actions, a reset when its episode ends). Also measures the training vectors
(SB3 VecEnvs, one sub-env per aircraft: both corridorsb3 backends, and MPE flattened through SuperSuit the same
way, 64 copies each), and how the cost of one step grows with the number of aircraft, from 3 to 100.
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


def time_vec(vec, seconds: float, seed: int = 0) -> float:
    """Sub-env steps per second of an SB3 VecEnv under random actions in its action space (auto-resets
    included): what PPO's rollout pays for the env."""
    rng = np.random.default_rng(seed)
    low, high = vec.action_space.low, vec.action_space.high
    acts = rng.uniform(low, high, (64, vec.num_envs, *vec.action_space.shape)).astype(np.float32)
    vec.reset()
    steps = 0
    start = time.perf_counter()
    while time.perf_counter() - start < seconds:
        vec.step(acts[steps % 64])
        steps += 1
    rate = steps * vec.num_envs / (time.perf_counter() - start)
    vec.close()
    return rate


def vector_sizes(args) -> int:
    """The batched vector's agent-steps/s at each fleet size, median of 3 runs each (random actions, auto-resets
    included): with the training default of 8 episode copies, with 64, and with 640 aircraft per step whatever
    the fleet size (64 copies of 10, 16 of 40), so that sizes compare at the same batch."""
    from corridorsb3.envs.vec import make_vec_env

    rows = []
    for n in args.vector_sizes:
        for copies in sorted({8, 64, max(1, 640 // n)}):
            rates = [time_vec(make_vec_env(args.scenario, n_agents=n, n_envs=copies, seed=k, backend="batched",
                                           **_env_options(args)), args.seconds) for k in range(3)]
            rows.append({"scenario": args.scenario, "agents": n, "copies": copies, "env": _env_options(args),
                         "agent_steps_per_s": round(float(np.median(rates))), "runs": [round(r) for r in rates]})
            print(rows[-1])
    import corridorsb3

    write(args.name, {"corridorsb3_path": corridorsb3.__file__, "batched_vector": rows})
    return 0


def _env_options(args) -> dict:
    """The env options of ``--layout`` and ``--aircraft-mix``."""
    out = {"observation": {"layout": args.layout}}
    if args.aircraft_mix:
        out["aircraft_mix"] = {k: float(w) for k, w in (e.split("=") for e in args.aircraft_mix)}
    return out


def _mpe_spread():
    import importlib

    # mpe2 renamed the environment's version (v3 up to 0.0.x, v4 since 1.x); the task is the same.
    for name in ("simple_spread_v4", "simple_spread_v3"):
        try:
            return importlib.import_module(f"mpe2.{name}"), name
        except ImportError:
            continue
    raise ImportError("mpe2 has no simple_spread")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=3.0)
    parser.add_argument("--scenario", default="consecutive")
    parser.add_argument("--name", default="env_speed", help="results/NAME.json")
    parser.add_argument("--vector-sizes", type=int, nargs="+", default=None,
                        help="only the batched training vector at these fleet sizes (no mpe2 needed), e.g. on a "
                             "network file: --scenario scenarios/networks/two-inflows.yaml --vector-sizes 10 20 40")
    parser.add_argument("--layout", type=int, choices=[2, 3], default=2, help="observation layout (--vector-sizes)")
    parser.add_argument("--aircraft-mix", nargs="+", default=None, metavar="PRESET=WEIGHT",
                        help="mixed aircraft types (--vector-sizes; needs --layout 3)")
    args = parser.parse_args()
    if args.vector_sizes:
        return vector_sizes(args)
    from corridorsb3 import make_env

    try:
        simple_spread, mpe_name = _mpe_spread()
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
        mpe = simple_spread.parallel_env(N=n, max_cycles=25, continuous_actions=True)
        theirs, us = time_parallel_env(mpe, args.seconds)
        rows.append({"env": f"mpe2 {mpe_name}", "agents": n, "agent_steps_per_s": round(theirs),
                     "us_per_step": round(us, 1)})
        print(rows[-1])
    try:
        from corridorsb3.envs.env import make_fleet
    except ImportError:  # an older checkout without the batched engine (for before/after runs)
        make_fleet = None
    for n in (3, 10, 20) if make_fleet else ():
        b = 64
        rate = time_fleet(make_fleet(args.scenario, n_agents=n, n_envs=b), args.seconds)
        rows.append({"env": f"corridorsb3 {args.scenario}, Fleet engine, {b} episodes at once", "agents": n,
                     "agent_steps_per_s": round(rate)})
        print(rows[-1])
    import supersuit as ss

    from corridorsb3.envs.vec import make_vec_env

    vectors = []
    for n in (3, 10):
        copies = 64
        for backend in ("batched", "supersuit"):
            r = time_vec(make_vec_env(args.scenario, n_agents=n, n_envs=copies, seed=0, backend=backend),
                         args.seconds)
            vectors.append({"vector": f"corridorsb3 {args.scenario}, {backend}", "copies": copies, "agents": n,
                            "agent_steps_per_s": round(r)})
            print(vectors[-1])
        mpe = simple_spread.parallel_env(N=n, max_cycles=25, continuous_actions=True)
        vec = ss.concat_vec_envs_v1(ss.pettingzoo_env_to_vec_env_v1(mpe), copies, num_cpus=1,
                                    base_class="stable_baselines3")
        vectors.append({"vector": f"mpe2 {mpe_name}, supersuit", "copies": copies, "agents": n,
                        "agent_steps_per_s": round(time_vec(vec, args.seconds))})
        print(vectors[-1])

    def vec_rate(prefix: str, n: int) -> float:
        return next(v["agent_steps_per_s"] for v in vectors if v["vector"].startswith(prefix) and v["agents"] == n)

    vec_ratio = {f"{backend}_N{n}": round(vec_rate(f"corridorsb3 {args.scenario}, {backend}", n)
                                          / vec_rate("mpe2", n), 2)
                 for n in (3, 10) for backend in ("batched", "supersuit")}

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
                        "training_vectors": vectors, "training_vector_ratio_to_mpe": vec_ratio,
                        "scaling": scaling, "scaling_exponent_n_ge_20": round(exponent, 2)})
    return 0


if __name__ == "__main__":
    sys.exit(main())
