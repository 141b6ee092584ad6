"""Throughput of the batched training vector (FleetVecEnv), this checkout against another revision, in one run.

    python benchmarks/vec_speed.py [--against REV] [--rounds 5] [--seconds 2] [--shapes 8x3 64x3 8x10 8x40]
        [--scenario consecutive] [--compare-scenario random] [--episode-s S]

Agent-steps/s = sub-env steps per second of the process's CPU time under random actions (auto-resets included),
what PPO's rollout pays for the env (CPU time rather than wall time, so that other work on the machine does not
count), for each shape COPIESxAIRCRAFT of the consecutive scenario (local critic, no
deconfliction; ``--critic-slots S`` appends the centralised critic's block). With ``--against REV`` the same
measurement runs on a ``git worktree`` of REV too, the two alternating in fresh processes round by round, so
that both see the same machine load; the median of the rounds is reported, with the ratio. 40 aircraft need a
larger spawn area than the scenario's default, scaled as ``benchmarks/env_speed.py`` does.

``--compare-scenario random`` measures a second scenario in the same rounds, with the ratio (#32: every copy
flies its own random network, against one layout at the same shape); ``--episode-s`` sets both scenarios'
episode length, so that they reset equally often under random actions (a reset draws a network), and
``--redraw-every K`` the random scenario's ``redraw_every``, and ``--layouts single=0.15 split=0.15`` its
``layouts`` (installed layouts mixed into the draws, each with its share of the episodes and its own 150 s
episodes, whatever ``--episode-s`` says), wherever ``random`` is measured.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent


def measure(shape: str, seconds: float, critic_slots: int, scenario: str = "consecutive",
            episode_s: float | None = None, redraw_every: int = 1, layouts: dict | None = None) -> float:
    """Agent-steps/s of one vector shape, in this process."""
    try:
        from corridorsb3.envs.vec import make_vec_env
    except ImportError:  # a revision from before the package's floors (corridorsb3/vec.py)
        from corridorsb3.vec import make_vec_env

    copies, n = (int(x) for x in shape.split("x"))
    params = {"spawn_depth_m": 40.0 * n + 1800.0, "spawn_width_m": 3000.0 + 40.0 * n} if n > 20 else {}
    if scenario == "random":
        params.update(aircraft=max(n, 10), redraw_every=redraw_every)
        if layouts:
            params["layouts"] = dict(layouts)
    extra = {} if episode_s is None else {"episode_s": episode_s}
    vec = make_vec_env(scenario, n_agents=n, n_envs=copies, seed=0, monitor=False,
                       critic_slots=critic_slots and max(critic_slots, n), scenario_params=params, **extra)
    rng = np.random.default_rng(0)
    acts = rng.uniform(-1, 1, (64, vec.num_envs, 2)).astype(np.float32)
    vec.reset()
    for k in range(20):  # warm-up
        vec.step(acts[k])
    steps, start, cpu = 0, time.perf_counter(), time.process_time()
    while time.perf_counter() - start < seconds:
        vec.step(acts[steps % 64])
        steps += 1
    # Per second of this process's CPU time: on a loaded machine, wall time also counts the waits for a core.
    return steps * vec.num_envs / (time.process_time() - cpu)


def _child(root: Path, shapes: list[str], seconds: float, critic_slots: int, scenario: str = "consecutive",
           episode_s: float | None = None, redraw_every: int = 1, layouts: dict | None = None) -> dict[str, float]:
    """One round in a fresh process whose ``corridorsb3`` is the package under ``root``."""
    code = (f"import sys; sys.meta_path[:] = [f for f in sys.meta_path if 'editable' not in repr(f).lower()]; "
            f"sys.path[:0] = [{str(root)!r}, {str(HERE)!r}]; import corridorsb3, json, vec_speed; "
            f"assert corridorsb3.__file__.startswith({str(root)!r}), corridorsb3.__file__; "
            f"print(json.dumps({{s: vec_speed.measure(s, {seconds}, {critic_slots}, {scenario!r}, {episode_s!r}, {redraw_every!r}, {layouts!r}) "
            f"for s in {shapes!r}}}))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=root)
    if out.returncode:
        raise SystemExit(f"vec_speed.py: the round under {root} failed: {out.stderr.strip().splitlines()[-1]}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def _scenarios_link(tree: Path) -> Path:
    """A folder where ``corridorsb3`` and ``corridorsb3_scenarios`` of ``tree`` import as installed."""
    pkgs = tree / ".bench-pkgs"
    pkgs.mkdir(exist_ok=True)
    for name, src in (("corridorsb3", tree / "corridorsb3"), ("corridorsb3_scenarios", tree / "scenarios")):
        if not (pkgs / name).exists():
            (pkgs / name).symlink_to(src)
    return pkgs


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--against", default=None, help="a git revision to compare with (e.g. HEAD~3)")
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--seconds", type=float, default=2.0)
    parser.add_argument("--critic-slots", type=int, default=0)
    parser.add_argument("--shapes", nargs="+", default=["8x3", "64x3", "8x10", "8x40"])
    parser.add_argument("--name", default="vec_speed", help="results/NAME.json")
    parser.add_argument("--scenario", default="consecutive")
    parser.add_argument("--compare-scenario", default=None, help="a second scenario, measured in this checkout")
    parser.add_argument("--episode-s", type=float, default=None, help="episode length of both scenarios, s")
    parser.add_argument("--redraw-every", type=int, default=1, help="the random scenario's redraw_every")
    parser.add_argument("--layouts", nargs="*", default=[], metavar="NAME=SHARE",
                        help="the random scenario's layouts, e.g. single=0.15 split=0.15")
    args = parser.parse_args()
    try:
        layouts = {k: float(v) for k, v in (item.split("=", 1) for item in args.layouts)}
    except ValueError:
        parser.error(f"--layouts takes NAME=SHARE items, got {args.layouts}")
    from _common import write

    if args.against and args.compare_scenario:
        parser.error("--against compares revisions, --compare-scenario scenarios: one at a time")
    trees = {"this": ROOT}
    tmp = None
    if args.against:
        tmp = tempfile.TemporaryDirectory()
        rev = subprocess.run(["git", "rev-parse", "--short", args.against], cwd=ROOT, capture_output=True,
                             text=True, check=True).stdout.strip()
        subprocess.run(["git", "worktree", "add", "--detach", tmp.name, rev], cwd=ROOT, check=True,
                       capture_output=True)
        trees[rev] = Path(tmp.name)
    try:
        runs: dict[str, dict[str, list[float]]] = {k: {s: [] for s in args.shapes} for k in trees}
        for r in range(args.rounds):
            for label, tree in trees.items():
                got = _child(_scenarios_link(tree), args.shapes, args.seconds, args.critic_slots, args.scenario,
                             args.episode_s, args.redraw_every, layouts)
                for s, v in got.items():
                    runs[label][s].append(v)
            if args.compare_scenario:
                got = _child(_scenarios_link(ROOT), args.shapes, args.seconds, args.critic_slots,
                             args.compare_scenario, args.episode_s, args.redraw_every, layouts)
                for s, v in got.items():
                    runs.setdefault(args.compare_scenario, {k: [] for k in args.shapes})[s].append(v)
            print(f"round {r + 1}/{args.rounds}: " + "; ".join(
                f"{label} " + ", ".join(f"{s} {runs[label][s][-1]:,.0f}" for s in args.shapes) for label in runs),
                flush=True)
    finally:
        if tmp is not None:
            subprocess.run(["git", "worktree", "remove", "--force", tmp.name], cwd=ROOT, capture_output=True)
            tmp.cleanup()
        link = ROOT / ".bench-pkgs"
        if link.exists():
            for p in link.iterdir():
                p.unlink()
            link.rmdir()
    median = {label: {s: round(statistics.median(v)) for s, v in shapes.items()} for label, shapes in runs.items()}
    doc = {"scenario": args.scenario, "critic_slots": args.critic_slots, "rounds": args.rounds,
           "seconds": args.seconds, "episode_s": args.episode_s, "redraw_every": args.redraw_every,
           "layouts": layouts, "agent_steps_per_s_median": median, "runs": runs}
    if args.compare_scenario:
        other = args.compare_scenario
        doc["compare_scenario"] = other
        doc[f"ratio_{other}_over_{args.scenario}"] = {s: round(median[other][s] / median["this"][s], 2)
                                                      for s in args.shapes}
        print(f"ratio {other} / {args.scenario}: " + json.dumps(doc[f"ratio_{other}_over_{args.scenario}"]))
    if args.against:
        other = next(k for k in trees if k != "this")
        doc["ratio_this_over_" + other] = {s: round(median["this"][s] / median[other][s], 2) for s in args.shapes}
        print("ratio this / " + other + ": " + json.dumps(doc["ratio_this_over_" + other]))
    print(json.dumps(median))
    write(args.name, doc)
    return 0


if __name__ == "__main__":
    sys.exit(main())
