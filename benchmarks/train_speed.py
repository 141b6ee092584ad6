"""PPO training throughput: the graph-attention policy against MlpPolicy on the same vector env.

    python benchmarks/train_speed.py [--timesteps 49152] [--threads 1 2]

Agent-steps/s = PPO timesteps (one aircraft, one step) per second of ``model.learn`` wall time, rollouts and
updates included, with the packaged ``consecutive`` hyperparameters (8 copies x 3 aircraft, n_steps 256,
batch 1536, 8 epochs).
"""

from __future__ import annotations

import argparse
import sys
import time

from _common import write


def measure(policy: str, threads: int, timesteps: int) -> dict:
    import torch as th
    from stable_baselines3 import PPO

    from corridorsb3.modelio import policy_kwargs
    from corridorsb3.training import load_hyperparams, schedule
    from corridorsb3.vec import make_vec_env

    th.set_num_threads(threads)
    h = load_hyperparams("consecutive")
    vec = make_vec_env("consecutive", n_agents=h["n_agents"], n_envs=h["n_envs"], seed=0)
    meta = {"policy": policy, "policy_kwargs": h["policy_kwargs"], "obs_layout": {"max_nodes": 8}}
    model = PPO("MlpPolicy", vec, policy_kwargs=policy_kwargs(meta), n_steps=h["n_steps"],
                batch_size=h["batch_size"], n_epochs=h["n_epochs"], learning_rate=schedule(h["learning_rate"]),
                seed=0, device="cpu")
    params = sum(p.numel() for p in model.policy.parameters())
    start = time.perf_counter()
    model.learn(timesteps)
    wall = time.perf_counter() - start
    vec.close()
    return {"policy": policy, "torch_threads": threads, "parameters": params, "timesteps": model.num_timesteps,
            "wall_s": round(wall, 2), "agent_steps_per_s": round(model.num_timesteps / wall)}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--timesteps", type=int, default=49152)
    parser.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--name", default="train_speed", help="results/NAME.json")
    args = parser.parse_args()
    rows = []
    for threads in args.threads:
        for policy in ("graph", "mlp"):
            rows.append(measure(policy, threads, args.timesteps))
            print(rows[-1])
    import corridorsb3

    write(args.name, {"rows": rows, "corridorsb3_path": corridorsb3.__file__})
    return 0


if __name__ == "__main__":
    sys.exit(main())
