"""The MARL libraries side by side (#51), in one run: frames/s of the batched TorchRL env against TorchRL's
``PettingZooWrapper`` over the ParallelEnv, then BenchMARL's MAPPO and IPPO against the package's SB3 PPO at the same
number of agent-steps on consecutive (wall time, and Table 1 cells through the package's evaluation).

    python benchmarks/marl_libraries.py --agent-steps 600000 --episodes 20

Needs the ``[benchmarl]`` extra. A frame is one copy's step (TorchRL's count); an agent-step is one aircraft's.
Writes benchmarks/results/marl_libraries.json.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import torch

from _common import write

SIZES = (3, 5, 10)


def batched_frames_per_s(copies: int, n: int, steps: int) -> float:
    from corridorsb3.envs.torchrl_env import make_torchrl_env

    env = make_torchrl_env("consecutive", n_agents=n, num_envs=copies, seed=0)
    env.rollout(20, break_when_any_done=False)   # warm-up
    start = time.perf_counter()
    env.rollout(steps, break_when_any_done=False)
    return copies * steps / (time.perf_counter() - start)


def wrapper_frames_per_s(copies: int, n: int, steps: int) -> float:
    from torchrl.envs import SerialEnv
    from torchrl.envs.libs.pettingzoo import PettingZooWrapper

    from corridorsb3 import make_env

    def one():
        return PettingZooWrapper(make_env("consecutive", n_agents=n), use_mask=True, done_on_any=False)

    env = one() if copies == 1 else SerialEnv(copies, one)
    env.set_seed(0)
    env.rollout(20, break_when_any_done=False)
    start = time.perf_counter()
    env.rollout(steps, break_when_any_done=False)
    return copies * steps / (time.perf_counter() - start)


def cells(policy, episodes: int) -> tuple[int, list[dict]]:
    from corridorsb3.analysis.evaluation import evaluate_rows
    from corridorsb3.analysis.paper import selection_key

    rows, _ = evaluate_rows(policy, "consecutive", list(SIZES), episodes, seed=1)
    return selection_key("consecutive", {r["agents"]: r for r in rows})[0], rows


def sb3_ppo(agent_steps: int, episodes: int, folder: Path) -> dict:
    from corridorsb3.analysis.evaluation import SB3Policy
    from corridorsb3.cli import main
    from corridorsb3.learn.modelio import load_policy

    out = folder / "ppo.zip"
    command = ["train", "--scenario", "consecutive", "--timesteps", str(agent_steps), "--out", str(out),
               "--no-progress", "--seed", "0"]
    start = time.perf_counter()
    assert main(command) == 0
    wall = time.perf_counter() - start
    met, rows = cells(SB3Policy(load_policy(out)[0]), episodes)
    return {"library": "corridorsb3 (SB3 PPO, the default consecutive recipe)", "command": "corridorsb3 " +
            " ".join(command), "wall_s": wall, "cells": met, "rows": _brief(rows)}


def benchmarl_run(algorithm: str, agent_steps: int, episodes: int, folder: Path, n: int = 3) -> dict:
    from benchmarl.algorithms import IppoConfig, MappoConfig
    from benchmarl.experiment import Experiment, ExperimentConfig
    from benchmarl.models.mlp import MlpConfig

    from corridorsb3.benchmarl import BenchmarlPolicy, CorridorTask

    cfg = ExperimentConfig.get_from_yaml()
    cfg.sampling_device = cfg.train_device = cfg.buffer_device = "cpu"
    cfg.max_n_frames = agent_steps // n
    cfg.loggers, cfg.evaluation, cfg.render, cfg.checkpoint_at_end = [], False, False, False
    cfg.save_folder = str(folder)
    algo = {"mappo": MappoConfig, "ippo": IppoConfig}[algorithm].get_from_yaml()
    torch.manual_seed(0)
    start = time.perf_counter()
    experiment = Experiment(task=CorridorTask.CONSECUTIVE.get_task(config={"n_agents": n}), algorithm_config=algo,
                            model_config=MlpConfig.get_from_yaml(), critic_model_config=MlpConfig.get_from_yaml(),
                            seed=0, config=cfg)
    experiment.run()
    wall = time.perf_counter() - start
    met, rows = cells(BenchmarlPolicy(experiment), episodes)
    return {"library": f"BenchMARL {algorithm.upper()} (its default configs, {n} aircraft per copy)",
            "wall_s": wall, "cells": met, "frames": experiment.total_frames, "rows": _brief(rows)}


def _brief(rows: list[dict]) -> list[dict]:
    from corridorsb3.analysis.paper import cells_met, table1

    paper = table1()
    keys = ("agents", "conformance_pct", "success_pct", "completion_s", "delta_d_episode_median_m", "intervention_pct")
    return [{**{k: r.get(k) for k in keys},
             "cells_met": sorted(k for k, v in cells_met(r, paper[("consecutive", r["agents"])]).items() if v)}
            for r in rows]


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--agent-steps", type=int, default=600_000)
    p.add_argument("--episodes", type=int, default=20, help="evaluation episodes per fleet size")
    p.add_argument("--steps", type=int, default=200, help="rollout steps of the throughput runs")
    p.add_argument("--skip-training", action="store_true")
    args = p.parse_args()
    torch.set_num_threads(1)
    throughput = {
        "batched_64x3": batched_frames_per_s(64, 3, args.steps),
        "wrapper_1x3": wrapper_frames_per_s(1, 3, args.steps),
        "wrapper_serial_8x3": wrapper_frames_per_s(8, 3, args.steps // 4),
    }
    print(throughput, file=sys.stderr)
    runs = []
    if not args.skip_training:
        with tempfile.TemporaryDirectory() as tmp:
            runs.append(sb3_ppo(args.agent_steps, args.episodes, Path(tmp)))
            print(runs[-1], file=sys.stderr)
            for algorithm in ("mappo", "ippo"):
                runs.append(benchmarl_run(algorithm, args.agent_steps, args.episodes, Path(tmp)))
                print(runs[-1], file=sys.stderr)
    write("marl_libraries", {"agent_steps": args.agent_steps, "episodes": args.episodes,
                             "throughput_frames_per_s": throughput, "runs": runs,
                             "torch_threads": torch.get_num_threads()})


if __name__ == "__main__":
    np.seterr(all="ignore")
    main()
