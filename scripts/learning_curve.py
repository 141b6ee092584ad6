"""A training run's learning curve as one PNG: the periodic evaluation (S, C, I, T at the run's first fleet size
and the paper's cells among them) and PPO's diagnostics (approximate KL, clip fraction, entropy, explained
variance, value loss, the action std) against agent-steps, from its TensorBoard folder.

    python scripts/learning_curve.py RUN_TB_DIR --out docs/curves/NAME.png [--scenario NAME] [--agents 3]
        [--title TEXT]

``RUN_TB_DIR`` is what ``corridorsb3 train --tensorboard DIR`` wrote (its newest run subfolder is read). The
cells count C, S, T and I of the paper's Table 1 row at ``--agents`` (Δd is not in the periodic evaluation), so
a late collapse shows as cells lost at the end.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

EVAL = ("eval/success_pct", "eval/conformance_pct", "eval/intervention_pct", "eval/completion_s")
DIAG = ("train/approx_kl", "train/clip_fraction", "train/entropy_loss", "train/explained_variance",
        "train/value_loss", "train/std")


def read_scalars(folder: Path) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    runs = sorted({e.parent for e in folder.rglob("events.out.tfevents.*")}, key=lambda p: p.stat().st_mtime)
    runs = runs or [folder]
    acc = EventAccumulator(str(runs[-1]), size_guidance={"scalars": 0})
    acc.Reload()
    out = {}
    for tag in acc.Tags().get("scalars", []):
        ev = acc.Scalars(tag)
        out[tag] = (np.array([e.step for e in ev]), np.array([e.value for e in ev]))
    return out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folder")
    parser.add_argument("--out", required=True)
    parser.add_argument("--scenario", default="single")
    parser.add_argument("--agents", type=int, default=3)
    parser.add_argument("--title", default="")
    args = parser.parse_args()
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from corridorsb3.fileio import atomic_path

    root = Path(__file__).resolve().parent.parent
    paper = {(r["scenario"], r["agents"]): r for r in
             json.loads((root / "models" / "paper_table1.json").read_text())["rows"]}[(args.scenario, args.agents)]
    s = read_scalars(Path(args.folder))
    if not all(t in s for t in EVAL):
        raise SystemExit(f"learning_curve.py: error: {args.folder} has no periodic evaluation (eval/*)")
    steps = s[EVAL[0]][0]
    S, C, I, T = (s[t][1] for t in EVAL)
    cells = (C >= paper["C"]).astype(int) + (S >= paper["S"]) + (T <= paper["T"]) + (I <= paper["I"])
    fig, axes = plt.subplots(3, 4, figsize=(16, 9), sharex=True)
    panels = [("S %", S, paper["S"]), ("C %", C, paper["C"]), ("I %", I, paper["I"]), ("T s", T, paper["T"]),
              ("cells met of C, S, T, I", cells, None)]
    for ax, (name, y, bar) in zip(axes.flat, panels):
        ax.plot(steps / 1e6, y, marker=".")
        if bar is not None:
            ax.axhline(bar, color="grey", ls="--", lw=1, label="paper")
            ax.legend(loc="best", fontsize=8)
        ax.set_title(f"eval {name} ({args.scenario}/{args.agents})", fontsize=10)
    for ax, tag in zip(list(axes.flat)[5:], DIAG):
        if tag in s:
            ax.plot(s[tag][0] / 1e6, s[tag][1], lw=1)
        ax.set_title(tag, fontsize=10)
    axes.flat[-1].axis("off")
    for ax in axes[-1]:
        ax.set_xlabel("agent-steps (M)")
    fig.suptitle(args.title or args.folder)
    fig.tight_layout()
    with atomic_path(Path(args.out), suffix=".png") as tmp:
        fig.savefig(tmp, dpi=80)
    print(f"wrote {args.out}: {len(steps)} evaluations, cells at the best {cells.max()} and at the end {cells[-1]}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
