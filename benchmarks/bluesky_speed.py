"""Aircraft-steps per second through the BlueSky bridge, policy included.

    python benchmarks/bluesky_speed.py [--episodes 20] [--agents 10] [--batch 20] [--model models/consecutive.zip]

Flies what ``corridorsb3 bluesky --model MODEL --agents N --episodes E`` flies (BlueSky started beforehand, so
its one-off start-up is reported apart), and splits the wall time into BlueSky's own steps, the policy's calls
and the rest (observations, rules, recording, the LoS count), with the package's engine on the same episodes
for comparison.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from _common import write

ROOT = Path(__file__).resolve().parent.parent


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=20)
    parser.add_argument("--agents", type=int, default=10)
    parser.add_argument("--model", default=str(ROOT / "models" / "consecutive.zip"))
    parser.add_argument("--bluesky-dir", default=None, help="BlueSky's folder (default: a temporary one)")
    parser.add_argument("--batch", type=int, default=20, help="episodes flown side by side (bluesky's default)")
    args = parser.parse_args()
    import torch as th

    from corridorsb3.analysis.evaluation import SB3Policy, run_episodes
    from corridorsb3.bridges import bluesky as bridge
    from corridorsb3.learn.modelio import load_policy, model_env

    th.set_num_threads(1)
    sb3, card = load_policy(args.model)
    scenario = card.scenario
    env = model_env(card, scenario)
    policy_s = [0.0]
    inner = SB3Policy(sb3)

    def policy(obs):
        t = time.perf_counter()
        out = inner(obs)
        policy_s[0] += time.perf_counter() - t
        return out

    t0 = time.perf_counter()
    bridge.start(args.bluesky_dir)
    start_s = time.perf_counter() - t0
    world = bridge.BlueSkyWorld(bridge.BlueSkyConfig(workdir=args.bluesky_dir))
    bs = world.bs
    sim_s = [0.0]
    step = bs.sim.step

    def timed_step(*a, **k):
        t = time.perf_counter()
        step(*a, **k)
        sim_s[0] += time.perf_counter() - t

    bs.sim.step = timed_step
    try:
        t0 = time.perf_counter()
        run_episodes(policy, scenario, args.agents, args.episodes, seed=0, batch_envs=args.batch,
                     env=env, world=world)
        wall = time.perf_counter() - t0
    finally:
        bs.sim.step = step
    steps = world.aircraft_steps
    bluesky_policy_s = policy_s[0]
    policy_s[0] = 0.0
    t0 = time.perf_counter()
    run_episodes(policy, scenario, args.agents, args.episodes, seed=0, batch_envs=args.batch, env=env)
    engine_wall = time.perf_counter() - t0
    doc = {
        "model": args.model, "scenario": scenario, "agents": args.agents, "episodes": args.episodes,
        "bluesky_start_s": round(start_s, 2), "aircraft_steps": steps, "wall_s": round(wall, 3),
        "aircraft_steps_per_s": round(steps / wall, 1),
        "bluesky_step_s": round(sim_s[0], 3), "policy_s": round(bluesky_policy_s, 3),
        "rest_s": round(wall - sim_s[0] - bluesky_policy_s, 3),
        "batch": args.batch, "engine_wall_s": round(engine_wall, 3),
    }
    for k, v in doc.items():
        print(f"{k}: {v}")
    write(f"bluesky_speed_{args.agents}_batch{args.batch}", doc)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
