"""Lower bounds on Table 1's T under the `paper` setting's 6 s metering (#31 item 4), or in the authors' whole
setting (--setting authors-code): which T cells no policy can meet, whatever it learns.

    python scripts/metering_bounds.py [--grid-m 50] [--gate-points 121]
    python scripts/metering_bounds.py --setting authors-code [--authors-rule] [--episodes 4000] [--gate-points 121]

An episode's T is its last arrival (or its length). Its first arrival needs at least L / v_max, where L is the
shortest path from any point of the spawn area through every gate of the route, in order, to within the goal radius
of the goal (a polyline through the gate segments: the dynamics' turn rate and acceleration only lengthen it, and
an aircraft starts at v_max at best). A goal accepts one arrival per interval, so the k-th arrival at a goal comes
at least (k - 1) intervals after the first: T >= L / v_max + (k_max - 1) * interval, where k_max is the number of
aircraft bound for the busiest goal. For split, where each aircraft takes a branch with probability 1/2, the
bound on the mean over episodes uses the mean of max(k, N - k) over k ~ Binomial(N, 1/2). L is found by dynamic
programming over points of the spawn area (a grid of --grid-m) and of each gate (--gate-points each).

In the authors' setting nothing meters a goal, so an episode's T >= min(episode length, max_i t_i) over its
aircraft i. Aircraft i starts at v_min at its own point of the authors' spawn, so t_i >= (L_i + (v_max -
v_min)^2 / (2 a_max)) / v_max, with L_i the shortest path from that point through the gates to the goal radius
(the second term is the distance lost to accelerating from v_min at a_max, valid for L_i >= (v_max^2 - v_min^2) /
(2 a_max), 357 m here, against L_i > 3 km; its random heading, which it must first turn from, is left out, so the
bound stays low). For split, L_i is the shorter branch's. Printed: the expectation over --episodes spawns, and the
bound on the very spawns that `corridorsb3 eval --setting authors-code --episodes 100 --seed S` flies (the env's
own reset on the evaluation's episode seeds): that one is a hard bound on those evaluations.
"""

from __future__ import annotations

import argparse
import math
import sys

import numpy as np


def gate_points(entrance: np.ndarray, heading: float, width: float, count: int) -> np.ndarray:
    left = np.array([-math.sin(heading), math.cos(heading)])
    return entrance + np.linspace(-0.5 * width, 0.5 * width, count)[:, None] * left


def shortest_path_m(spawn: np.ndarray, gates: list[np.ndarray], goal: np.ndarray, radius_m: float) -> float:
    """Shortest polyline from any spawn point through one point of each gate, in order, to the goal's circle."""
    cost = np.zeros(len(spawn))
    points = spawn
    for g in gates:
        d = np.hypot(*(g[:, None, :] - points[None, :, :]).transpose(2, 0, 1))   # (gate, previous)
        cost = (d + cost[None, :]).min(axis=1)
        points = g
    return float((cost + np.maximum(0.0, np.hypot(*(points - goal).T) - radius_m)).min())


def paths_to_goal_m(starts: np.ndarray, gates: list[np.ndarray], goal: np.ndarray, radius_m: float) -> np.ndarray:
    """``(P,)`` shortest polyline from each of ``starts`` ``(P, 2)`` through one point of each gate, in order, to
    the goal's circle (dynamic programming backwards from the goal)."""
    to_go = np.maximum(0.0, np.hypot(*(gates[-1] - goal).T) - radius_m)
    for here, nxt in zip(gates[-2::-1], gates[:0:-1]):
        to_go = (np.hypot(*(here[:, None, :] - nxt[None, :, :]).transpose(2, 0, 1)) + to_go[None, :]).min(axis=1)
    return (np.hypot(*(starts[:, None, :] - gates[0][None, :, :]).transpose(2, 0, 1)) + to_go[None, :]).min(axis=1)


def episode_bounds_s(name: str, n: int, seeds: list[int], goal_sets: list, lost_m: float,
                     authors_rule: bool = False) -> np.ndarray:
    """Per episode: T's bound, s, on the spawns the env draws from ``seeds`` (as an evaluation does); with
    ``authors_rule``, the bound on the authors' runner's T: the last-indexed aircraft alone, to within 350 m."""
    from corridorsb3.analysis.metrics import AUTHORS_GOAL_THRESHOLD_M

    from corridorsb3.envs.env import make_fleet

    fleet = make_fleet(name, n_agents=n, n_envs=len(seeds), setting="authors-code")
    fleet.reset(range(len(seeds)), seeds)
    cfg, rows = fleet.config, len(seeds) * n
    assert np.allclose(fleet.speed[:rows], cfg.aircraft.v_min_mps)  # the authors' spawn: at v_min
    radius = AUTHORS_GOAL_THRESHOLD_M if authors_rule else cfg.goal_radius_m
    length = np.min([paths_to_goal_m(fleet.pos[:rows], g, goal, radius) for g, goal in goal_sets],
                    axis=0).reshape(len(seeds), n)
    longest = length[:, -1] if authors_rule else length.max(axis=1)
    return np.minimum((longest + lost_m) / cfg.aircraft.v_max_mps, cfg.episode_s)


def authors_bounds(args) -> int:
    """The authors' whole setting: no metering, their spawn (see the module's docstring)."""
    import corridorsb3
    from corridorsb3.analysis.evaluation import EVAL_STREAM, episode_seed
    from corridorsb3.analysis.paper import table1
    from corridorsb3.sim.config import EnvConfig, merge_config

    cfg = merge_config(EnvConfig(), {"setting": "authors-code"})
    a = cfg.aircraft
    lost_m = (a.v_max_mps - a.v_min_mps) ** 2 / (2.0 * a.a_max_mps2)
    paper = table1()
    routes = {"single": [([0], 0)], "consecutive": [([0, 1], 0)], "split": [([0, 1], 0), ([0, 2], 1)]}
    print(f"setting authors-code: v_min {a.v_min_mps:.1f}, v_max {a.v_max_mps:.1f} m/s, a_max "
          f"{a.a_max_mps2:g} m/s^2 (accelerating from v_min costs {lost_m:.0f} m), no metering, goal "
          f"radius {cfg.goal_radius_m:g} m; expectation over {args.episodes} spawns; the evaluation's "
          f"own spawns of seeds {', '.join(map(str, args.eval_seeds))} (100 episodes each)"
          + ("; T by the authors' rule: the last-indexed aircraft to within 350 m" if args.authors_rule else "")
          + "\n")
    print("| scenario | N | T bound s, expected (+- s.e.) | on the evaluation's seeds | paper T s | reachable |")
    print("| --- | --- | --- | --- | --- | --- |")
    for name, options in routes.items():
        lay = corridorsb3.make_scenario(name).layout()
        goal_sets = []
        for route, goal in options:
            gates = []
            for c in (lay.corridors[k] for k in route):
                gates.append(gate_points(c.entrance, c.heading_rad, c.width_m, args.gate_points))
                gates.append(gate_points(c.exit, c.heading_rad, c.width_m, args.gate_points))
            goal_sets.append((gates, lay.goals[goal].position))
        for n in (3, 5, 10):
            drawn = episode_bounds_s(name, n, [episode_seed(args.seed, k, stream=99) for k in range(args.episodes)],
                                     goal_sets, lost_m, args.authors_rule)
            own = [episode_bounds_s(name, n, [episode_seed(s, k, EVAL_STREAM) for k in range(100)], goal_sets,
                                    lost_m, args.authors_rule).mean() for s in args.eval_seeds]
            t_paper = paper[(name, n)]["T"]
            out = [s for s, b in zip(args.eval_seeds, own) if b > t_paper]
            verdict = ("yes" if not out else "**no**" if len(out) == len(own) else
                       f"**no** on seed{'s' if len(out) > 1 else ''} {', '.join(map(str, out))}")
            print(f"| {name} | {n} | {drawn.mean():.1f} +- {drawn.std(ddof=1) / math.sqrt(len(drawn)):.1f} | "
                  f"{', '.join(f'{b:.1f}' for b in own)} | {t_paper:.1f} | {verdict} |")
    return 0


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--grid-m", type=float, default=50.0)
    parser.add_argument("--gate-points", type=int, default=121)
    parser.add_argument("--setting", choices=("paper", "authors-code"), default="paper")
    parser.add_argument("--episodes", type=int, default=4000, help="authors-code: spawns drawn for the expectation")
    parser.add_argument("--seed", type=int, default=0, help="authors-code: those spawns' seed")
    parser.add_argument("--authors-rule", action="store_true",
                        help="authors-code: bound T as the authors' runner reads it (the last-indexed aircraft, 350 m)")
    parser.add_argument("--eval-seeds", type=int, nargs="+", default=[0, 1, 2],
                        help="authors-code: the bound on the spawns of `corridorsb3 eval --seed S --episodes 100`")
    args = parser.parse_args()
    if args.setting == "authors-code":
        return authors_bounds(args)
    import corridorsb3
    from corridorsb3.sim.config import EnvConfig
    from corridorsb3.sim.geometry import rotate

    config = EnvConfig()
    v_max, interval = config.aircraft.v_max_mps, config.metering_interval_s
    from corridorsb3.analysis.paper import table1

    paper = table1()
    routes = {"single": ([0], [0]), "consecutive": ([0, 1], [0]), "split": ([0, 1], [0])}  # split: one branch
    print(f"v_max {v_max:.1f} m/s, metering interval {interval:g} s, goal radius {config.goal_radius_m:g} m\n")
    print("| scenario | N | shortest path m | first arrival >= s | k_max (mean) | T bound s | paper T s | reachable |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for name, (route, goals) in routes.items():
        scn = corridorsb3.make_scenario(name)
        lay = scn.layout()
        (s_lo, s_hi), (l_lo, l_hi) = scn._spawn_box()
        s_ax = np.arange(s_lo, s_hi + 1e-9, args.grid_m)
        l_ax = np.arange(l_lo, l_hi + 1e-9, args.grid_m)
        local = np.array([[s, l] for s in s_ax for l in l_ax])
        first = lay.corridors[route[0]]
        spawn = first.entrance + rotate(local, first.heading_rad)
        gates = []
        for c in (lay.corridors[k] for k in route):
            gates.append(gate_points(c.entrance, c.heading_rad, c.width_m, args.gate_points))
            gates.append(gate_points(c.exit, c.heading_rad, c.width_m, args.gate_points))
        length = shortest_path_m(spawn, gates, lay.goals[goals[0]].position, config.goal_radius_m)
        t_first = length / v_max
        for n in (3, 5, 10):
            if name == "split":
                ks = np.arange(n + 1)
                p = np.array([math.comb(n, int(k)) for k in ks]) / 2.0 ** n
                k_max = float((np.maximum(ks, n - ks) * p).sum())
            else:
                k_max = float(n)
            bound = t_first + (k_max - 1.0) * interval
            t_paper = paper[(name, n)]["T"]
            print(f"| {name} | {n} | {length:,.0f} | {t_first:.1f} | {k_max:.2f} | {bound:.1f} | {t_paper:.1f} | "
                  f"{'yes' if bound <= t_paper else '**no**'} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
