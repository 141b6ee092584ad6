"""A training run's learning curve as one PNG: the periodic evaluation (S, C, I, T at each fleet size it flew,
and the paper's cells among them) and PPO's diagnostics (approximate KL, clip fraction, entropy, explained
variance, value loss, the action std) against agent-steps, from its TensorBoard folder.

    python benchmarks/learning_curve.py RUN_TB_DIR --out docs/curves/NAME.png [--scenario NAME] [--agents 3]
        [--title TEXT]

``RUN_TB_DIR`` is what ``corridorsb3 train --tensorboard DIR`` wrote (its newest run subfolder is read). Each
fleet size the periodic evaluation flew (``eval_nN/`` tags: the training sizes, or ``eval_agents``) is drawn,
and the cells count C, S, T and I of the paper's Table 1 rows at those sizes (Δd is not in the periodic
evaluation), so a late collapse shows as cells lost at the end. Runs from before those tags are drawn at
``--agents``.
"""

from __future__ import annotations

import argparse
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

    from corridorsb3.analysis.paper import table1

    table = table1()
    s = read_scalars(Path(args.folder))
    if not all(t in s for t in EVAL):
        raise SystemExit(f"learning_curve.py: error: {args.folder} has no periodic evaluation (eval/*)")
    # A run with eval_agents (or mixed fleets) logs each size under eval_nN/; then every size is drawn and the
    # cells are counted over all of them, the sizes a model is judged on.
    sizes = sorted(int(t.split("/")[0][len("eval_n"):]) for t in s if t.startswith("eval_n") and
                   t.endswith("/success_pct"))
    series = {n: [s[t.replace("eval/", f"eval_n{n}/")] for t in EVAL] for n in sizes} or \
        {args.agents: [s[t] for t in EVAL]}
    steps = next(iter(series.values()))[0][0]
    cells = np.zeros(len(steps), dtype=int)
    fig, axes = plt.subplots(3, 4, figsize=(16, 9), sharex=True)
    names = ("S %", "C %", "I %", "T s")
    missing = [n for n in series if (args.scenario, n) not in table]
    if missing:
        print(f"note: the paper has no {args.scenario} row at N = {', '.join(map(str, missing))}: drawn, not counted")
    for n, tags in series.items():
        paper = table.get((args.scenario, n))
        S, C, I, T = (v for _, v in tags)
        if paper is not None:
            cells += (C >= paper["C"]).astype(int) + (S >= paper["S"]) + (T <= paper["T"]) + (I <= paper["I"])
        for ax, name, y, key in zip(axes.flat, names, (S, C, I, T), "SCIT"):
            line, = ax.plot(tags[0][0] / 1e6, y, marker=".", label=f"N={n}")
            if paper is not None:
                ax.axhline(paper[key], color=line.get_color(), ls="--", lw=1)
    for ax, name in zip(axes.flat, names):
        ax.legend(loc="best", fontsize=8, title="dashed: paper", title_fontsize=7)
        ax.set_title(f"eval {name} ({args.scenario})", fontsize=10)
    ax = axes.flat[4]
    counted = [n for n in series if n not in missing]
    if counted:
        ax.plot(steps / 1e6, cells, marker=".")
        ax.set_title(f"cells met of C, S, T, I at N = {', '.join(map(str, counted))} (of {4 * len(counted)})",
                     fontsize=10)
    else:  # a scenario without Table 1 rows (random networks): no cells to count
        ax.text(0.5, 0.5, f"no Table 1 row for {args.scenario}", ha="center", va="center", transform=ax.transAxes)
        ax.set_title("cells met of C, S, T, I", fontsize=10)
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
    told = f", cells at the best {cells.max()} and at the end {cells[-1]}" if counted else ", no Table 1 cells to count"
    print(f"wrote {args.out}: {len(steps)} evaluations{told}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
