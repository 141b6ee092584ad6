"""Wall time of the full evaluation table: 3 scenarios x 3 fleet sizes x 100 episodes.

    python benchmarks/eval_speed.py [--episodes 100] [--policy model|scripted]

Runs exactly what ``corridorsb3 eval --model models/SCENARIO.zip --agents 3 5 10 --episodes 100 --seed 0``
runs for each shipped model (the scripted controller with ``--policy scripted``), in one process, and reports
the wall time per row and in total.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from _common import write

MODELS = Path(__file__).resolve().parent.parent / "models"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--policy", choices=["model", "scripted"], default="model")
    args = parser.parse_args()
    import torch as th

    from corridorsb3 import make_env
    from corridorsb3.control.scripted import ScriptedController
    from corridorsb3.analysis.evaluation import SB3Policy, run_episodes
    from corridorsb3.analysis.metrics import compute_metrics
    from corridorsb3.envs.spec import EnvSpec
    from corridorsb3.learn.modelio import load_policy

    th.set_num_threads(1)
    rows = []
    start = time.perf_counter()
    for scenario in ("single", "consecutive", "split"):
        if args.policy == "model":
            path = MODELS / f"{scenario}.zip"
            if not path.is_file():
                print(f"missing {path}; train it or use --policy scripted", file=sys.stderr)
                return 2
            policy, card = load_policy(path)
            policy, env = SB3Policy(policy), EnvSpec({}, card.env)
        else:
            probe = make_env(scenario)
            policy, env = ScriptedController(probe.config, probe.obs_layout), None
        for n in (3, 5, 10):
            t0 = time.perf_counter()
            tr = run_episodes(policy, scenario, n, args.episodes, seed=0, env=env)
            compute_metrics(tr)
            rows.append({"scenario": scenario, "agents": n, "episodes": args.episodes,
                         "wall_s": round(time.perf_counter() - t0, 2)})
            print(rows[-1])
    total = time.perf_counter() - start
    print(f"total {total:.1f} s")
    write(f"eval_speed_{args.policy}", {"rows": rows, "total_wall_s": round(total, 1), "policy": args.policy})
    return 0


if __name__ == "__main__":
    sys.exit(main())
