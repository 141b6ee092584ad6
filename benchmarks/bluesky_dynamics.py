"""Step by step, how BlueSky's flight differs from the package's dynamics under the same commands.

    python benchmarks/bluesky_dynamics.py [--model models/consecutive.zip] [--agents 10] [--episodes 20]
                                       [--bank-deg DEG] [--bluesky-dir runs/bluesky]

Flies the model in BlueSky (as ``corridorsb3 bluesky`` does) and, at every step, also integrates the package's
dynamics (:func:`corridorsb3.sim.dynamics.integrate`) from the same state under the same action; prints the
percentiles of the one-step differences in position, heading and speed, and what they come from (the turns the
bank limit cuts short, the speeds above the type's ceiling).
"""

from __future__ import annotations

import argparse

import numpy as np


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--model", default="models/consecutive.zip")
    parser.add_argument("--agents", type=int, default=10)
    parser.add_argument("--episodes", type=int, default=20)
    parser.add_argument("--bank-deg", type=float, default=None, help="default: the bridge's derived bank")
    parser.add_argument("--bluesky-dir", default=None)
    args = parser.parse_args()
    import torch as th

    from corridorsb3.analysis.evaluation import SB3Policy, run_episodes
    from corridorsb3.bridges.bluesky import BlueSkyConfig, BlueSkyWorld
    from corridorsb3.learn.modelio import load_policy, model_env
    from corridorsb3.sim.dynamics import integrate, scale_action

    th.set_num_threads(1)
    policy, card = load_policy(args.model)
    log: list[tuple[np.ndarray, ...]] = []

    class Logged(BlueSkyWorld):
        def step(self, fleet, u, envs):
            rows = self._flying.copy()
            omega, accel = scale_action(u, fleet.config.aircraft)
            p, h, v = integrate(fleet.pos, fleet.heading, fleet.speed, omega, accel, fleet.config.dt_s,
                                fleet.config.aircraft)
            wanted_v = np.clip(fleet.speed + accel * fleet.config.dt_s, fleet.config.aircraft.v_min_mps,
                               fleet.config.aircraft.v_max_mps)
            super().step(fleet, u, envs)
            dh = np.angle(np.exp(1j * (h[rows] - fleet.heading[rows])))
            log.append((np.hypot(*(p[rows] - fleet.pos[rows]).T), np.abs(dh), v[rows] - fleet.speed[rows],
                        wanted_v[rows] - fleet.speed[rows]))

    world = Logged(BlueSkyConfig(bank_deg=args.bank_deg, workdir=args.bluesky_dir),
                   preset=card.aircraft_preset or "paper")
    run_episodes(SB3Policy(policy), card.scenario, args.agents, args.episodes, seed=0,
                 env=model_env(card, card.scenario), world=world)
    dp, dh, dv, short = (np.concatenate([x[k] for x in log]) for k in range(4))
    print(f"{args.model}, {args.agents} aircraft, {args.episodes} episodes, BlueSky {world.actype}, bank "
          f"{world.bank_deg:.1f} deg: {dp.size} aircraft-steps")
    for name, x in (("position m", dp), ("heading rad", dh), ("speed m/s (ours - BlueSky)", dv)):
        q = np.percentile(x, [50, 95, 100])
        print(f"  one-step difference in {name}: median {q[0]:.3g}, 95th percentile {q[1]:.3g}, max {q[2]:.3g}")
    print(f"  steps whose heading differs by over 1 mrad (a turn cut short by the bank limit): "
          f"{100 * np.mean(dh > 1e-3):.1f} %")
    print(f"  steps whose commanded speed BlueSky did not reach (over 0.01 m/s short; the type's ceiling): "
          f"{100 * np.mean(short > 0.01):.1f} %")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
