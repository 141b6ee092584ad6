"""PPO training throughput on both vector backends, with the graph-attention policy (and optionally MlpPolicy).

    python benchmarks/train_speed.py [--timesteps 49152] [--threads 1] [--policies graph] \
        [--vectors 8x256 64x32] [--backends supersuit batched null] [--n-epochs 8] [--batch-sizes 1536] \
        [--critics local separate central] [--compile off on]

Agent-steps/s = PPO timesteps (one aircraft, one step) per second of ``model.learn`` wall time, rollouts and
updates included, with the packaged ``consecutive`` hyperparameters (3 aircraft per copy, batch 1536, 8 epochs)
except the vector: ``CxS`` is C env copies with ``n_steps`` S, so 8x256 and 64x32 both collect 6,144
agent-steps per rollout. A vector of ``--null`` costs nothing to step: it gives the PPO-only ceiling.
``--compile on`` trains with the ``compile: true`` hyperparameter (torch.compile of the policy's networks). Every
row first learns one rollout (and one update) that is not timed: there a compiled policy compiles, and its
seconds are reported as ``warmup_s``.
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np

from _common import write


class NullVec:
    """A vector env of ``num_envs`` sub-envs whose step costs nothing: PPO's own cost, for the ceiling."""

    def __new__(cls, like):
        from stable_baselines3.common.vec_env import VecEnv

        class _Null(VecEnv):
            def __init__(self):
                super().__init__(like.num_envs, like.observation_space, like.action_space)
                self._obs = like.reset()

            def reset(self):
                return self._obs.copy()

            def step_async(self, actions):
                pass

            def step_wait(self):
                n = self.num_envs
                return self._obs.copy(), np.zeros(n, np.float32), np.zeros(n, bool), [{} for _ in range(n)]

            def close(self):
                pass

            def get_attr(self, name, indices=None):
                return [None] * self.num_envs

            def set_attr(self, name, value, indices=None):
                raise AttributeError(name)

            def env_method(self, name, *a, indices=None, **k):
                raise AttributeError(name)

            def env_is_wrapped(self, wrapper_class, indices=None):
                return [False] * self.num_envs

        return _Null()


def measure(policy: str, threads: int, timesteps: int, backend: str, n_envs: int, n_steps: int,
            n_epochs: int | None = None, batch_size: int | None = None, critic: str = "local",
            compile_policy: bool = False) -> dict:
    import torch as th
    from stable_baselines3 import PPO

    from corridorsb3.learn.architecture import Architecture
    from corridorsb3.learn.modelio import policy_class, policy_kwargs
    from corridorsb3.learn.train_config import load_hyperparams, schedule
    from corridorsb3.envs.vec import make_vec_env
    from corridorsb3.sim.observation import ObservationLayout

    th.set_num_threads(threads)
    h = load_hyperparams("consecutive")
    central = policy == "graph" and critic == "central"
    slots = h["n_agents"] if central else 0
    vec = make_vec_env("consecutive", n_agents=h["n_agents"], n_envs=n_envs, seed=0,
                       backend="batched" if backend == "null" else backend, critic_slots=slots)
    if backend == "null":
        vec = NullVec(vec)
    pk = dict(h["policy_kwargs"], critic=critic) if policy == "graph" else h["policy_kwargs"]
    arch = Architecture.from_json({"policy": policy, "policy_kwargs": pk, "critic_slots": slots,
                                   "obs_layout": ObservationLayout(max_nodes=8).to_dict()})
    n_epochs = int(n_epochs or h["n_epochs"])
    batch_size = int(batch_size or h["batch_size"])
    model = PPO(policy_class(arch), vec, policy_kwargs=policy_kwargs(arch), n_steps=n_steps,
                batch_size=batch_size, n_epochs=n_epochs, learning_rate=schedule(h["learning_rate"]),
                seed=0, device="cpu")
    params = sum(p.numel() for p in model.policy.parameters())
    start = time.perf_counter()
    if compile_policy:
        from corridorsb3.learn.training import compile_policy as compile_networks

        # Zeros, as training probes: a reset here would use up the vector's seed, so the compiled row would fly
        # other episodes than the eager one.
        compile_networks(model.policy, np.zeros((vec.num_envs,) + vec.observation_space.shape, np.float32))
    model.learn(n_envs * h["n_agents"] * n_steps)
    warmup = time.perf_counter() - start
    done = model.num_timesteps
    start = time.perf_counter()
    model.learn(timesteps, reset_num_timesteps=False)
    wall = time.perf_counter() - start
    vec.close()
    steps = model.num_timesteps - done
    return {"policy": policy, "critic": critic if policy == "graph" else "local", "compile": compile_policy,
            "backend": backend, "copies": n_envs, "aircraft": h["n_agents"], "n_steps": n_steps,
            "n_epochs": n_epochs, "batch_size": batch_size, "torch_threads": threads, "parameters": params,
            "warmup_s": round(warmup, 2), "timesteps": steps, "wall_s": round(wall, 2),
            "agent_steps_per_s": round(steps / wall)}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--timesteps", type=int, default=49152)
    parser.add_argument("--threads", type=int, nargs="+", default=[1])
    parser.add_argument("--policies", nargs="+", choices=["graph", "mlp"], default=["graph"])
    parser.add_argument("--backends", nargs="+", choices=["supersuit", "batched", "null"],
                        default=["supersuit", "batched", "null"])
    parser.add_argument("--vectors", nargs="+", default=["8x256", "64x32"], help="COPIESxN_STEPS")
    parser.add_argument("--n-epochs", type=int, nargs="+", default=[None], help="default: the YAML's")
    parser.add_argument("--batch-sizes", type=int, nargs="+", default=[None], help="default: the YAML's")
    parser.add_argument("--critics", nargs="+", choices=["local", "separate", "central"], default=["local"],
                        help="the graph policy's value function (central: CentralCriticPolicy; batched only)")
    parser.add_argument("--compile", nargs="+", choices=["off", "on"], default=["off"],
                        help="torch.compile the policy (the compile: true hyperparameter)")
    parser.add_argument("--name", default="train_speed", help="results/NAME.json")
    args = parser.parse_args()
    rows = []
    for spec in args.vectors:
        n_envs, n_steps = (int(x) for x in spec.split("x"))
        for threads in args.threads:
            for policy in args.policies:
                for backend in args.backends:
                    for epochs in args.n_epochs:
                        for batch in args.batch_sizes:
                            for critic in args.critics:
                                if critic == "central" and (policy != "graph" or backend == "supersuit"):
                                    continue
                                for comp in args.compile:
                                    rows.append(measure(policy, threads, args.timesteps, backend, n_envs,
                                                        n_steps, epochs, batch, critic, comp == "on"))
                                    print(rows[-1], flush=True)
    import corridorsb3

    write(args.name, {"rows": rows, "corridorsb3_path": corridorsb3.__file__})
    return 0


if __name__ == "__main__":
    sys.exit(main())
