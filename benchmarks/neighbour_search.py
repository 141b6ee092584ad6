"""Throughput of the training vector's step against the aircraft per episode, all pairs against the k-d tree (#48).

    python benchmarks/neighbour_search.py [--sizes 10 20 50 100 200 500 1000 2000] [--seconds 2] [--rounds 3]
        [--together 1000] [--name neighbour_search] [--png docs/img/neighbour_search.png]

Aircraft-steps/s = aircraft stepped per second of the process's CPU time (so that other work on the machine does
not count) by :class:`~corridorsb3.envs.fleet_vec.FleetVecEnv`'s ``step_async``/``step_wait`` under uniform random
actions, on ``benchmarks/wide-approach.yaml`` (one 3 km wide corridor to an unmetered goal, a 12 km x 27 km
spawn area), for each size ``N`` with ``max(1, together // N)`` episodes stepped together (1,000 to 2,000
aircraft), once with ``observation.neighbour_search`` forced to ``all-pairs`` and once to ``kd-tree``.

Resets are included at their real rate: a step's CPU time is measured over a window of steps (at least
``--seconds``, at least 5 steps), and the CPU time of resetting every episode (what ``step_wait`` does when the
episodes time out, all together under random actions) is added once per episode length (150 steps). The key
cells (10 x 100, all pairs, and 1,000 x 1, the tree) are also stepped through a whole episode and its reset
(``direct``), and their ratio, the bar of #48 (at least 0.5), is measured in ``--rounds`` rounds that alternate
them (the median is reported). Each cell runs in a fresh process. Memory: the peak that ``tracemalloc`` sees
during one step (numpy's arrays; a k-d tree's own nodes are C++ allocations it does not see), per aircraft.

Writes ``benchmarks/results/NAME.json`` and the curve ``--png`` (log x), both atomically.
"""

from __future__ import annotations

import argparse
import gc
import json
import statistics
import subprocess
import sys
import time
import tracemalloc
from pathlib import Path

import numpy as np

from _common import write

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
NETWORK = HERE / "wide-approach.yaml"
SEARCHES = ("all-pairs", "kd-tree")


def _vec(n: int, episodes: int, search: str):
    from corridorsb3.envs.vec import make_vec_env

    return make_vec_env(str(NETWORK), n_agents=n, n_envs=episodes, seed=0, monitor=False,
                        observation={"neighbour_search": search})


def measure(n: int, episodes: int, search: str, seconds: float, direct: bool) -> dict:
    """One cell: step and reset CPU times, throughput, and the peak memory of one step."""
    vec = _vec(n, episodes, search)
    rng = np.random.default_rng(0)
    act = rng.uniform(-1, 1, (32, vec.num_envs, 2)).astype(np.float32)
    steps_per_episode = vec.groups[0].fleet.config.n_steps
    resets = []
    for _ in range(2):
        cpu = time.process_time()
        vec.reset()
        resets.append(time.process_time() - cpu)
    # The window never reaches an episode's end (its reset is counted apart): it steps up to the episodes' last
    # step but one, and goes on after an untimed reset when it needs more.
    steps, spent, cap = 0, 0.0, steps_per_episode - 4
    while steps < 5 or spent < seconds:
        for k in range(3):                                     # warm-up
            vec.step(act[k])
        cpu = time.process_time()
        for k in range(cap):
            vec.step(act[k % 32])
            steps += 1
            if steps >= 5 and spent + time.process_time() - cpu >= seconds:
                break
        spent += time.process_time() - cpu
        vec.reset()
    step_s = spent / steps
    reset_s = min(resets)
    rate = n * episodes / (step_s + reset_s / steps_per_episode)
    row = {"agents": n, "episodes": episodes, "search": search, "step_ms": 1e3 * step_s, "reset_ms": 1e3 * reset_s,
           "window_steps": steps, "aircraft_steps_per_s": rate}
    if direct:
        vec.reset()
        cpu = time.process_time()
        for k in range(steps_per_episode + 1):                 # through the timeout's reset, inside step_wait
            vec.step(act[k % 32])
        row["direct_aircraft_steps_per_s"] = n * episodes * (steps_per_episode + 1) / (time.process_time() - cpu)
    gc.collect()
    tracemalloc.start()
    vec.step(act[0])
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    row["step_peak_bytes_per_aircraft"] = peak / (n * episodes)
    del vec
    gc.collect()
    return row


def cell(n: int, episodes: int, search: str, seconds: float, direct: bool) -> dict:
    """:func:`measure` in a fresh process: the memory that another cell's large arrays leave to the allocator
    (glibc's adaptive mmap threshold, trimmed heaps) would otherwise change this cell's page faults, and so its
    CPU time."""
    code = (f"import sys, json; sys.path.insert(0, {str(HERE)!r}); import neighbour_search as b; "
            f"print(json.dumps(b.measure({n}, {episodes}, {search!r}, {seconds}, {direct})))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT)
    if out.returncode:
        raise SystemExit(f"neighbour_search.py: the cell {n} x {episodes} {search} failed: "
                         f"{out.stderr.strip().splitlines()[-1]}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def plot(rows: list[dict], path: Path, bar: float) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from corridorsb3.fileio import atomic_path

    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    for search, style in zip(SEARCHES, ("o-", "s-")):
        got = [r for r in rows if r["search"] == search]
        line, = ax.plot([r["agents"] for r in got], [r["aircraft_steps_per_s"] / 1e3 for r in got], style,
                        label=search)
        ax.plot([r["agents"] for r in got], [r["agents"] * r["episodes"] / r["step_ms"] for r in got], "--",
                color=line.get_color(), alpha=0.5, lw=1, label=f"{search}, resets not counted")
    ax.axhline(bar / 1e3, color="grey", linestyle=":", label="half of 100 episodes x 10, all pairs")
    ax.set_xscale("log")
    ax.set_xlabel("aircraft per episode (episodes stepped together: 1,000-2,000 aircraft)")
    ax.set_ylabel("thousand aircraft-steps / CPU s")
    ax.set_title("FleetVecEnv step, wide approach, random actions")
    ax.set_ylim(bottom=0)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(path, suffix=".png") as tmp:
        fig.savefig(tmp, dpi=100)
    plt.close(fig)
    print(f"wrote {path}")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[10, 20, 50, 100, 200, 500, 1000, 2000])
    parser.add_argument("--together", type=int, default=1000, help="aircraft stepped together, at least")
    parser.add_argument("--seconds", type=float, default=2.0, help="CPU seconds of each cell's window, at least")
    parser.add_argument("--rounds", type=int, default=3, help="rounds of the key cells (10 x 100, 1,000 x 1)")
    parser.add_argument("--name", default="neighbour_search", help="benchmarks/results/NAME.json")
    parser.add_argument("--png", default=str(ROOT / "docs" / "img" / "neighbour_search.png"))
    args = parser.parse_args()
    from corridorsb3.sim.neighbours import KD_TREE_FROM, resolve

    start = time.perf_counter()
    rows = []
    for n in args.sizes:
        episodes = max(1, args.together // n)
        for search in SEARCHES:
            row = cell(n, episodes, search, args.seconds, direct=(n, search) in ((10, "all-pairs"),
                                                                                 (1000, "kd-tree")))
            row["auto"] = resolve("auto", n) == search
            rows.append(row)
            print(f"N={n:5d} x {episodes:3d} {search:9s}: step {row['step_ms']:8.2f} ms, reset {row['reset_ms']:8.1f}"
                  f" ms, {row['aircraft_steps_per_s']:9.0f} aircraft-steps/s"
                  + (f" (direct {row['direct_aircraft_steps_per_s']:.0f})" if "direct_aircraft_steps_per_s" in row
                     else "")
                  + f", step peak {row['step_peak_bytes_per_aircraft'] / 1024:.1f} KiB/aircraft", flush=True)
    cells = {(r["agents"], r["search"]): r for r in rows}
    doc: dict = {"network": str(NETWORK.relative_to(ROOT)), "together": args.together, "seconds": args.seconds,
                 "kd_tree_from": KD_TREE_FROM, "rows": rows}
    bar = 0.0
    if (10, "all-pairs") in cells:
        bar = 0.5 * cells[10, "all-pairs"]["aircraft_steps_per_s"]
        doc["bar_aircraft_steps_per_s"] = bar
    # The key bar, in rounds that alternate the two cells (the machine's load drifts): the median ratio.
    rounds = []
    for k in range(args.rounds):
        small = cell(10, 100, "all-pairs", args.seconds, True) if k else cells.get((10, "all-pairs"))
        large = cell(1000, 1, "kd-tree", args.seconds, True) if k else cells.get((1000, "kd-tree"))
        if small is None or large is None:
            break
        rounds.append({"window": large["aircraft_steps_per_s"] / small["aircraft_steps_per_s"],
                       "direct": large["direct_aircraft_steps_per_s"] / small["direct_aircraft_steps_per_s"],
                       "small": small["aircraft_steps_per_s"], "large": large["aircraft_steps_per_s"]})
        print(f"round {k + 1}: 1,000 aircraft in one episode (kd-tree) / 100 episodes of 10 (all pairs): "
              f"{rounds[-1]['window']:.2f} (stepped through a reset: {rounds[-1]['direct']:.2f})", flush=True)
    if rounds:
        doc["key_rounds"] = rounds
        doc["key_ratio_median"] = statistics.median(r["window"] for r in rounds)
        doc["key_ratio_direct_median"] = statistics.median(r["direct"] for r in rounds)
        print(f"median: {doc['key_ratio_median']:.2f} (direct {doc['key_ratio_direct_median']:.2f}); the bar is 0.5")
    doc["total_s"] = time.perf_counter() - start
    write(args.name, doc)
    plot(rows, Path(args.png), bar)
    return 0


if __name__ == "__main__":
    sys.exit(main())
