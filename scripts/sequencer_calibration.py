"""Calibrate the sequencer: fly it (and the scripted controller) with given dataclass fields on a few episodes.

    python scripts/sequencer_calibration.py '{"margin_m": 300}' [--policies scripted sequencer]
        [--scenarios single split] [--episodes 40] [--seed 11]

Prints C, S, T, the per-episode Δd median and I per scenario and fleet size (3, 5, 10); the paper preset.
"""

from __future__ import annotations

import argparse
import json
import sys


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("fields", nargs="?", default="{}", help="SequencerController fields, as JSON")
    parser.add_argument("--policies", nargs="+", default=["sequencer"], choices=["scripted", "sequencer"])
    parser.add_argument("--scenarios", nargs="+", default=["single", "consecutive", "split"])
    parser.add_argument("--episodes", type=int, default=40)
    parser.add_argument("--seed", type=int, default=11)
    args = parser.parse_args()
    from corridorsb3.analysis.evaluation import evaluate_rows
    from corridorsb3.control.scripted import ScriptedController
    from corridorsb3.control.sequencer import SequencerController
    from corridorsb3.envs.env import make_env

    fields = json.loads(args.fields)
    for scenario in args.scenarios:
        env = make_env(scenario)
        for name in args.policies:
            ctrl = (ScriptedController(env.config, env.obs_layout) if name == "scripted"
                    else SequencerController(env.config, env.obs_layout, **fields))
            rows, _ = evaluate_rows(ctrl, scenario, [3, 5, 10], args.episodes, seed=args.seed)
            for r in rows:
                print(f"{name:9s} {scenario:12s} N={r['agents']:2d} C={r['conformance_pct']:5.1f} "
                      f"S={r['success_pct']:5.1f} T={r['completion_s']:5.1f} I={r['intervention_pct']:5.1f} "
                      f"dd={r['delta_d_episode_median_m']:4.0f}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
