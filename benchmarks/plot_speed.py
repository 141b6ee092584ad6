"""Wall time of ``corridorsb3 plot`` after the model loads: flying the episode, then drawing and writing the PNG
(and, with ``--gif``, the animation), as the CLI does.

    python benchmarks/plot_speed.py [--model models/consecutive.zip] [--scenario NAME] [--agents 10 20]
                                    [--repeats 3] [--gif]

Reports, per fleet size, the median over ``--repeats`` of the flight and of the drawing (the figure is written to
a temporary folder).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

from _common import write

ROOT = Path(__file__).resolve().parent.parent


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--model", default=str(ROOT / "models" / "consecutive.zip"))
    parser.add_argument("--policy", choices=["model", "scripted", "sequencer"], default="model")
    parser.add_argument("--scenario", default=None, help="default: the model's own (consecutive for a controller)")
    parser.add_argument("--agents", type=int, nargs="+", default=[10, 20])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--gif", action="store_true", help="also time the GIF")
    parser.add_argument("--name", default="plot_speed", help="benchmarks/results/NAME.json")
    args = parser.parse_args()
    import torch as th

    from corridorsb3 import make_env
    from corridorsb3.analysis.evaluation import SB3Policy, run_episodes
    from corridorsb3.analysis.plotting import animate_episode, plot_episode
    from corridorsb3.control import make_controller
    from corridorsb3.learn.modelio import load_policy, model_env

    th.set_num_threads(1)
    t0 = time.perf_counter()
    if args.policy == "model":
        policy, card = load_policy(args.model)
        policy, scenario, env = SB3Policy(policy), args.scenario or card.scenario, model_env(card)
    else:
        scenario, env = args.scenario or "consecutive", None
        probe = make_env(scenario)
        policy = make_controller(args.policy, probe.config, probe.obs_layout)
    load_s = time.perf_counter() - t0
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for n in args.agents:
            fly, draw, gif = [], [], []
            for r in range(args.repeats):
                t = time.perf_counter()
                tr = run_episodes(policy, scenario, n, 1, seed=0, env=env)
                fly.append(time.perf_counter() - t)
                t = time.perf_counter()
                plot_episode(tr, Path(tmp) / f"{n}_{r}.png", title=f"{scenario}, {n} aircraft")
                draw.append(time.perf_counter() - t)
                if args.gif:
                    t = time.perf_counter()
                    animate_episode(tr, Path(tmp) / f"{n}_{r}.gif")
                    gif.append(time.perf_counter() - t)
            row = {"agents": n, "fly_s": statistics.median(fly), "png_s": statistics.median(draw),
                   "after_load_s": statistics.median(fly) + statistics.median(draw)}
            if gif:
                row["gif_s"] = statistics.median(gif)
            rows.append(row)
            print(f"N={n}: fly {row['fly_s']:.2f} s, png {row['png_s']:.2f} s, after loading "
                  f"{row['after_load_s']:.2f} s" + (f", gif {row['gif_s']:.2f} s" if gif else ""), file=sys.stderr)
    write(args.name, {"model": args.model if args.policy == "model" else args.policy, "scenario": scenario,
                      "load_s": load_s, "rows": rows})
    return 0


if __name__ == "__main__":
    sys.exit(main())
