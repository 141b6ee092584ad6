"""How far apart two controllers' I% are on the same episodes: a paired bootstrap over episodes.

    corridorsb3 eval --model models/general.zip --scenario merge-3 --agents 10 --episodes 1000 --seed 0 \
        --trajectories runs/m3/general
    corridorsb3 eval --policy sequencer --scenario merge-3 --agents 10 --episodes 1000 --seed 0 \
        --trajectories runs/m3/sequencer
    python scripts/paired_intervention.py runs/m3/general/merge-3_10.npz runs/m3/sequencer/merge-3_10.npz \
        --sample-episodes 1000 100 --block 100

Prints both I%, their difference, and for each --sample-episodes its central bootstrap interval and the share of
resamples in which the first reads higher; with --block, what tables of that many episodes on successive episode
ranges would read. Both recordings must be the same episodes (the same scenario, fleet size and seed).
"""

from __future__ import annotations

import argparse
import sys


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("a", help="trajectories .npz of the first controller")
    parser.add_argument("b", help="trajectories .npz of the second, on the same episodes")
    parser.add_argument("--sample-episodes", type=int, nargs="+", default=None,
                        help="episodes per resample (default: all recorded)")
    parser.add_argument("--resamples", type=int, default=4000)
    parser.add_argument("--confidence", type=float, default=0.95)
    parser.add_argument("--seed", type=int, default=0, help="seed of the resampling")
    parser.add_argument("--block", type=int, default=None, help="also the difference over blocks of this many")
    args = parser.parse_args()

    from corridorsb3.analysis.compare import PairedSamples
    from corridorsb3.analysis.trajectories import Trajectories

    try:
        a, b = Trajectories.load_npz(args.a), Trajectories.load_npz(args.b)
    except Exception as exc:  # noqa: BLE001 - any unreadable file (missing, empty, not an npz, missing arrays)
        print(f"paired_intervention.py: error: cannot read trajectories: {type(exc).__name__}: {exc}",
              file=sys.stderr)
        return 2
    try:
        paired = PairedSamples.of(a, b)
        results = [paired.bootstrap(sample_episodes=k, resamples=args.resamples, confidence=args.confidence,
                                    seed=args.seed)
                   for k in (args.sample_episodes or [None])]
        blocks = paired.blocks(args.block) if args.block is not None else None
    except (ValueError, IndexError) as exc:  # IndexError: arrays of an npz that do not fit together
        print(f"paired_intervention.py: error: {exc}", file=sys.stderr)
        return 2
    first = results[0]
    print(f"I% {first.a_pct:.2f} ({args.a}) against {first.b_pct:.2f} ({args.b}) on {first.episodes} episodes: "
          f"difference {first.diff_pct:+.2f} points")
    for r in results:
        print(f"  resamples of {r.sample_episodes} episodes: {100 * r.confidence:g} % interval "
              f"[{r.low_pct:+.2f}, {r.high_pct:+.2f}], first higher in {100 * r.a_higher_share:.1f} %")
    if blocks is not None:
        print(f"  by blocks of {args.block} episodes: " + ", ".join(f"{d:+.1f}" for d in blocks))
    return 0


if __name__ == "__main__":
    sys.exit(main())
