"""Golden rollouts: seeded rollouts through every path that reads the engine's per-step quantities, recorded as
arrays. The paths: the batched vector (each critic, each deconfliction layer, fixed and mixed fleet sizes), the
PettingZoo env (observations, rewards, global state) and the evaluation (scripted controller, each layer).
``tests/data/rollouts.npz`` holds them; ``tests/envs/test_rollouts.py`` checks that they still hold, discrete
outcomes exactly and floats within a tolerance (:func:`compare` says which, and why).

    python tests/rollouts.py --write     # record anew (only when a change of the rollouts is intended)
    python tests/rollouts.py --check     # compare with the recording and print the largest deviations
    python tests/rollouts.py --check --ulp-noise 0   # ... with another CPU's rounding emulated (see below)
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

DATA = Path(__file__).resolve().parent / "data" / "rollouts.npz"
SCENARIOS = ("single", "consecutive", "split")
LAYERS = ("none", "mvp", "cbf")
STEPS = 160
# Observations and global states are stored every KEEP_EVERY steps (and at the last): they are the bulk of the
# file, and a deviation carries into every later sample, so a sparser record still sees it.
KEEP_EVERY = 20

# Floats: float64 arrays within RTOL_64 of their own scale, float32 arrays within RTOL_32. numpy picks its SIMD
# kernels of sin, cos, arctan2, exp, ... at run time by CPU and release, and they differ in the last bit or two
# (about 1e-16 relative). Over 160 steps the dynamics carry such differences to at most about 1e-12 (8.4e-13 measured
# by ``--check --ulp-noise SEED``, which moves every result of those functions by one ulp at random), so 1e-9 is loose
# enough by a factor of a thousand. A change of any constant of the dynamics or the reward by 1e-6 relative moves
# float64 quantities by about 1e-6 of their scale, a thousand times the tolerance. float32 arrays (the vector's
# observations and rewards) cannot resolve better than their own rounding (6e-8 relative), and a float64
# difference of one ulp can flip a float32 rounding, so they get about ten float32 ulps of their scale; the
# float64 arrays (the flown env's rewards, the evaluation's trajectories) carry the 1e-6 guard.
RTOL_64 = 1e-9
RTOL_32 = 1e-6


def _float_scale(a: np.ndarray) -> float:
    """The array's own scale: its largest finite magnitude (1 if it has none)."""
    finite = np.abs(a[np.isfinite(a)])
    return float(finite.max()) if finite.size and finite.max() > 0 else 1.0


def compare(name: str, got: np.ndarray, want: np.ndarray) -> str | None:
    """None if ``got`` matches the recorded ``want``; otherwise what differs, in one line.

    Discrete arrays (bool, int: flags, phases, routes, corridor indices, counts) must be equal. Float arrays must
    agree within ``rtol * scale`` elementwise, where ``scale`` is the recorded array's largest magnitude: a
    relative tolerance per element would fail on values that cross zero, and cross-CPU rounding is relative to
    the magnitudes the computation carries, not to each element's. NaN must stay NaN in the same places.
    """
    got, want = np.asarray(got), np.asarray(want)
    if got.shape != want.shape or got.dtype != want.dtype:
        return f"{name}: {got.dtype}{got.shape} recorded as {want.dtype}{want.shape}"
    if want.dtype.kind not in "fc":
        bad = np.flatnonzero(got.ravel() != want.ravel())
        return None if bad.size == 0 else f"{name}: {bad.size} of {want.size} values differ (first at flat " \
                                          f"index {bad[0]}: {got.ravel()[bad[0]]} vs {want.ravel()[bad[0]]})"
    if not np.array_equal(np.isnan(got), np.isnan(want)):
        return f"{name}: NaN in other places"
    rtol = RTOL_32 if want.dtype == np.float32 else RTOL_64
    scale = _float_scale(want)
    dev = np.abs(np.nan_to_num(got.astype(np.float64)) - np.nan_to_num(want.astype(np.float64)))
    worst = float(dev.max()) if dev.size else 0.0
    if worst <= rtol * scale:
        return None
    i = int(np.argmax(dev))
    return f"{name}: deviation {worst:.3g} > {rtol:g} x scale {scale:.6g} (first worst at flat index {i}: " \
           f"{got.ravel()[i]!r} vs {want.ravel()[i]!r})"


def deviation(got: np.ndarray, want: np.ndarray) -> float:
    """The largest deviation of a float array relative to the recorded array's scale (0 for discrete arrays)."""
    got, want = np.asarray(got), np.asarray(want)
    if want.dtype.kind not in "fc" or want.size == 0:
        return 0.0
    dev = np.abs(np.nan_to_num(got.astype(np.float64)) - np.nan_to_num(want.astype(np.float64)))
    return float(dev.max()) / _float_scale(want)


def machine() -> str:
    """The numpy version and the CPU features its kernels dispatch on, for failure messages."""
    try:
        from numpy._core._multiarray_umath import __cpu_features__ as feats
    except ImportError:  # numpy < 2
        from numpy.core._multiarray_umath import __cpu_features__ as feats
    on = [k for k, v in feats.items() if v]
    return f"numpy {np.__version__}, CPU features {' '.join(on)}"


def _kept(t: int) -> bool:
    return t % KEEP_EVERY == 0 or t == STEPS


def vector_rollout(scenario: str, sizes, critic_slots: int, layer: str) -> dict[str, np.ndarray]:
    from corridorsb3.envs.vec import make_vec_env

    venv = make_vec_env(scenario, n_agents=sizes, n_envs=4, seed=7, monitor=False, deconfliction=layer,
                        deconfliction_penalty=0.1 if layer != "none" else 0.0, critic_slots=critic_slots)
    rng = np.random.default_rng(3)
    obs, rews, dones, truncs, term_obs, states = [venv.reset()], [], [], [], [], []
    fixed = not isinstance(sizes, list)
    if fixed:
        states.append(venv.state())
    for t in range(1, STEPS + 1):
        o, rew, done, infos = venv.step(rng.uniform(-1, 1, (venv.num_envs, 2)).astype(np.float32))
        rews.append(rew)
        dones.append(done)
        truncs.append([bool(infos[k].get("TimeLimit.truncated", False)) for k in range(venv.num_envs)])
        term_obs.extend(infos[k]["terminal_observation"] for k in np.flatnonzero(done))
        if _kept(t):
            obs.append(o)
            if fixed:
                states.append(venv.state())
    out = {"obs": np.stack(obs), "reward": np.stack(rews), "done": np.stack(dones), "truncated": np.array(truncs)}
    if term_obs:
        out["terminal_obs"] = np.stack(term_obs)
    if fixed:
        out["state"] = np.stack(states)
    return out


def env_rollout(scenario: str, **overrides) -> dict[str, np.ndarray]:
    """:param overrides: :class:`~corridorsb3.sim.config.EnvConfig` fields (the perturbation test's)."""
    from corridorsb3 import make_env

    env = make_env(scenario, n_agents=5, **overrides)
    out: dict[str, list] = {"obs": [], "state": [], "reward": [], "terminated": [], "truncated": [], "agents": []}
    for seed in (0, 1):
        obs, _ = env.reset(seed=seed)
        rng = np.random.default_rng(seed)
        t = 0
        while env.agents:
            # A sample per step of which aircraft fly, and every KEEP_EVERY steps what they see.
            flying = np.isin(env.possible_agents, env.agents)
            out["agents"].append(flying)
            if t % KEEP_EVERY == 0:
                full = np.zeros((len(env.possible_agents),) + env.observation_space(env.possible_agents[0]).shape,
                                np.float32)
                for a in env.agents:
                    full[env.possible_agents.index(a)] = obs[a]
                out["obs"].append(full)
                out["state"].append(env.state())
            obs, rew, term, trunc, _ = env.step({a: rng.uniform(-1, 1, 2) for a in env.agents})
            row = np.full((3, len(env.possible_agents)), np.nan)
            for k, a in enumerate(env.possible_agents):
                if a in rew:
                    row[:, k] = rew[a], term[a], trunc[a]
            out["reward"].append(row[0])
            out["terminated"].append(row[1])
            out["truncated"].append(row[2])
            t += 1
    res = {k: np.stack(v) for k, v in out.items()}
    # Flags as flags, -1 where the aircraft had left (its row was NaN).
    for k in ("terminated", "truncated"):
        res[k] = np.where(np.isnan(res[k]), -1, res[k]).astype(np.int8)
    return res


def flown_env_rollout(scenario: str, **overrides) -> dict[str, np.ndarray]:
    """The PettingZoo env flown by the scripted controller, 10 aircraft: arrivals, metering and the goal reward
    happen (random actions never arrive), and the rewards are float64, so every reward constant shows."""
    from corridorsb3 import make_env
    from corridorsb3.control.scripted import ScriptedController

    env = make_env(scenario, n_agents=10, **overrides)
    ctrl = ScriptedController(env.config, env.obs_layout)
    obs, _ = env.reset(seed=4)
    n = len(env.possible_agents)
    rewards, ended, states = [], [], []
    t = 0
    while env.agents:
        actions = ctrl(np.stack([obs[a] for a in env.agents]))
        obs, rew, term, trunc, _ = env.step({a: actions[k] for k, a in enumerate(env.agents)})
        row, end = np.zeros(n), np.zeros(n, np.int8)
        for k, a in enumerate(env.possible_agents):
            if a in rew:
                row[k] = rew[a]
                end[k] = 1 if term[a] else (2 if trunc[a] else 0)
        rewards.append(row)
        ended.append(end)
        t += 1
        if t % KEEP_EVERY == 0:
            states.append(env.state())
    return {"reward": np.stack(rewards), "ended": np.stack(ended), "state": np.stack(states),
            "arrival_step": np.asarray(env.arrival_step).copy()}


def eval_rollout(scenario: str, layer: str, **overrides) -> dict[str, np.ndarray]:
    """:param overrides: :class:`~corridorsb3.sim.config.EnvConfig` fields (the perturbation test's)."""
    from corridorsb3 import make_env
    from corridorsb3.analysis.evaluation import run_episodes
    from corridorsb3.analysis.metrics import compute_metrics
    from corridorsb3.control.scripted import ScriptedController
    from corridorsb3.envs.spec import EnvSpec

    probe = make_env(scenario)
    ctrl = ScriptedController(probe.config, probe.obs_layout)
    tr = run_episodes(ctrl, scenario, 5, 6, seed=2, batch_envs=3, deconfliction=layer, env=EnvSpec(overrides=overrides))
    out = {name: v for name, v in sorted(vars(tr).items())
           if isinstance(v, np.ndarray) and name not in ("corridor_labels",)}
    # The metrics are a function of the trajectories; recording them guards the counts exactly.
    m = compute_metrics(tr).to_dict()
    for key, v in sorted(m.items()):
        if isinstance(v, (bool, int, float, np.integer, np.floating)) and not isinstance(v, bool):
            arr = np.asarray(v)
            out[f"metric_{key}"] = arr.astype(np.int64 if arr.dtype.kind in "iu" else np.float64)
    return out


def cases() -> dict[str, callable]:
    """Every recorded case: its name and the function that flies it."""
    out = {}
    for s in SCENARIOS:
        out[f"env/{s}"] = lambda s=s: env_rollout(s)
        out[f"flown/{s}"] = lambda s=s: flown_env_rollout(s)
        for layer in LAYERS:
            out[f"eval/{s}/{layer}"] = lambda s=s, layer=layer: eval_rollout(s, layer)
            for slots in (0, 5):
                out[f"vec/{s}/3/critic{slots}/{layer}"] = lambda s=s, layer=layer, slots=slots: \
                    vector_rollout(s, 3, slots, layer)
        out[f"vec/{s}/mixed/critic10"] = lambda s=s: vector_rollout(s, [3, 10], 10, "none")
    return out


def load_recorded() -> dict[str, dict[str, np.ndarray]]:
    """The recording, by case and then by array name."""
    rec: dict[str, dict[str, np.ndarray]] = {}
    with np.load(DATA) as f:
        for key in f.files:
            case, _, name = key.rpartition(":")
            rec.setdefault(case, {})[name] = f[key]
    return rec


def check_case(case: str, got: dict[str, np.ndarray], want: dict[str, np.ndarray]) -> list[str]:
    """Every difference between a case's rollout and its recording, one line each."""
    problems = []
    if sorted(got) != sorted(want):
        problems.append(f"{case}: arrays {sorted(got)} recorded as {sorted(want)}")
    for name in sorted(set(got) & set(want)):
        msg = compare(f"{case}:{name}", got[name], want[name])
        if msg:
            problems.append(msg)
    return problems


def record() -> dict[str, np.ndarray]:
    flat = {}
    for case, fly in cases().items():
        for name, arr in fly().items():
            flat[f"{case}:{name}"] = np.asarray(arr)
    return flat


def add_ulp_noise(seed: int) -> None:
    """Emulate another CPU's or release's SIMD kernels: every result of numpy's transcendental functions that the
    package calls moves by one ulp, down, not at all or up, at random (seeded). Patches ``numpy`` in place."""
    rng = np.random.default_rng(seed)

    def noisy(f):
        def g(*args, **kwargs):
            r = np.asarray(f(*args, **kwargs))
            if r.dtype.kind != "f":
                return r
            step = rng.integers(-1, 2, r.shape)
            r = np.where(step < 0, np.nextafter(r, -np.inf), np.where(step > 0, np.nextafter(r, np.inf), r))
            return r if r.ndim else r.dtype.type(r)
        return g

    for name in ("sin", "cos", "arctan2", "arccos", "hypot", "sqrt", "exp"):
        setattr(np, name, noisy(getattr(np, name)))


if __name__ == "__main__":
    if "--ulp-noise" in sys.argv:
        add_ulp_noise(int(sys.argv[sys.argv.index("--ulp-noise") + 1]))
    if "--write" in sys.argv:
        flat = record()
        DATA.parent.mkdir(parents=True, exist_ok=True)
        tmp = DATA.with_name(DATA.name + ".tmp.npz")
        np.savez_compressed(tmp, **flat)
        tmp.replace(DATA)
        print(f"wrote {len(flat)} arrays of {len(cases())} rollouts to {DATA} ({DATA.stat().st_size / 1e6:.2f} MB)")
    else:
        recorded = load_recorded()
        worst: dict[str, float] = {}
        bad = []
        for case, fly in cases().items():
            got = fly()
            bad += check_case(case, got, recorded.get(case, {}))
            for name, arr in got.items():
                if name in recorded.get(case, {}):
                    dt = str(recorded[case][name].dtype)
                    worst[dt] = max(worst.get(dt, 0.0), deviation(arr, recorded[case][name]))
        print(machine())
        print("largest deviation relative to each array's scale, by dtype:",
              {k: f"{v:.3g}" for k, v in sorted(worst.items())})
        print("\n".join(bad) if bad else f"all {len(recorded)} rollouts match")
        sys.exit(1 if bad else 0)
