"""Digests of seeded rollouts through every path that reads the engine's per-step quantities: the batched vector
(each critic, each deconfliction layer, fixed and mixed fleet sizes), the PettingZoo env (observations, rewards,
global state) and the evaluation (scripted controller, each layer). ``tests/data/rollouts.json`` holds the
digests recorded before the engine's per-step snapshot; ``tests/test_rollouts.py`` checks that they still hold.

    python tests/rollouts.py --write     # record anew (only when a change of the rollouts is intended)
"""

from __future__ import annotations

import hashlib
import json
import sys
from pathlib import Path

import numpy as np

DATA = Path(__file__).resolve().parent / "data" / "rollouts.json"
SCENARIOS = ("single", "consecutive", "split")
LAYERS = ("none", "mvp", "cbf")


class Digest:
    def __init__(self) -> None:
        self.h = hashlib.sha256()

    def add(self, *arrays) -> None:
        for a in arrays:
            a = np.ascontiguousarray(a)
            self.h.update(str((a.dtype.str, a.shape)).encode())
            self.h.update(a.tobytes())

    def hex(self) -> str:
        return self.h.hexdigest()


def vector_digest(scenario: str, sizes, critic_slots: int, layer: str, steps: int = 160) -> str:
    from corridorsb3.envs.vec import make_vec_env

    venv = make_vec_env(scenario, n_agents=sizes, n_envs=4, seed=7, monitor=False, deconfliction=layer,
                        deconfliction_penalty=0.1 if layer != "none" else 0.0, critic_slots=critic_slots)
    rng = np.random.default_rng(3)
    d = Digest()
    d.add(venv.reset())
    for _ in range(steps):
        obs, rew, done, infos = venv.step(rng.uniform(-1, 1, (venv.num_envs, 2)).astype(np.float32))
        d.add(obs, rew, done)
        for k in np.flatnonzero(done):
            d.add(infos[k]["terminal_observation"], np.array(infos[k]["TimeLimit.truncated"]))
        if not isinstance(sizes, list):
            d.add(venv.state())
    return d.hex()


def env_digest(scenario: str) -> str:
    from corridorsb3 import make_env

    env = make_env(scenario, n_agents=5)
    d = Digest()
    for seed in (0, 1):
        obs, _ = env.reset(seed=seed)
        rng = np.random.default_rng(seed)
        while env.agents:
            d.add(*[obs[a] for a in env.agents], env.state())
            obs, rew, term, trunc, _ = env.step({a: rng.uniform(-1, 1, 2) for a in env.agents})
            d.add(np.array([rew[a] for a in rew]), np.array([term[a] for a in term]),
                  np.array([trunc[a] for a in trunc]))
    return d.hex()


def eval_digest(scenario: str, layer: str) -> str:
    from corridorsb3 import make_env
    from corridorsb3.control.scripted import ScriptedController
    from corridorsb3.analysis.evaluation import run_episodes

    probe = make_env(scenario)
    ctrl = ScriptedController(probe.config, probe.obs_layout)
    tr = run_episodes(ctrl, scenario, 5, 6, seed=2, batch_envs=3, deconfliction=layer)
    d = Digest()
    for name in sorted(vars(tr)):
        if name in ("goal_interval_s", "corridor_labels", "route_arrows"):
            continue  # added after these digests were recorded (#24); tests/sim/test_network.py checks them
        v = getattr(tr, name)
        if isinstance(v, np.ndarray):
            d.add(v)
    return d.hex()


def all_digests() -> dict[str, str]:
    out = {}
    for s in SCENARIOS:
        out[f"env/{s}"] = env_digest(s)
        for layer in LAYERS:
            out[f"eval/{s}/{layer}"] = eval_digest(s, layer)
            for slots in (0, 5):
                out[f"vec/{s}/3/critic{slots}/{layer}"] = vector_digest(s, 3, slots, layer)
        out[f"vec/{s}/mixed/critic10"] = vector_digest(s, [3, 10], 10, "none")
    return out


if __name__ == "__main__":
    digests = all_digests()
    if "--write" in sys.argv:
        DATA.write_text(json.dumps(digests, indent=1, sort_keys=True) + "\n")
        print(f"wrote {len(digests)} digests to {DATA}")
    else:
        print(json.dumps(digests, indent=1, sort_keys=True))
