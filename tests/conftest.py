"""Shared test helpers: scenarios with hand-placed aircraft, built only from the public Scenario hooks."""

from __future__ import annotations

import math
import subprocess
import sys
from dataclasses import dataclass, field

import numpy as np
import pytest

from corridorsb3 import Corridor, Goal, Layout, Scenario, Spawn
from corridorsb3.sim.geometry import rotate, wrap_angle


@dataclass
class Placed(Scenario):
    """A given layout with aircraft at given states (``pos`` (N, 2), ``heading`` (N,), ``speed`` (N,))."""

    name = "placed"
    corridors: tuple = ()
    goals: tuple = ()
    pos: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    heading: np.ndarray = field(default_factory=lambda: np.zeros(0))
    speed: np.ndarray = field(default_factory=lambda: np.zeros(0))

    def make_layout(self) -> Layout:
        return Layout(tuple(self.corridors), tuple(self.goals))

    def spawn(self, rng, n_agents, config) -> Spawn:
        return Spawn(np.array(self.pos, float), np.array(self.heading, float), np.array(self.speed, float))


@dataclass
class Transformed(Scenario):
    """``base`` with the whole plane rotated by ``angle_rad`` about the origin and then shifted by ``offset_m``."""

    name = "transformed"
    base: Scenario = None
    angle_rad: float = 0.0
    offset_m: tuple = (0.0, 0.0)

    def make_layout(self) -> Layout:
        lay = self.base.layout()
        off = np.asarray(self.offset_m, float)
        cors = tuple(c.transformed(self.angle_rad, off) for c in lay.corridors)
        goals = tuple(Goal(*(rotate(g.position, self.angle_rad) + off)) for g in lay.goals)
        return Layout(cors, goals)

    def routes(self, rng, n_agents):
        return self.base.routes(rng, n_agents)

    def on_exit(self, rng, agent, route, corridor):
        return self.base.on_exit(rng, agent, route, corridor)

    def spawn(self, rng, n_agents, config) -> Spawn:
        sp = self.base.spawn(rng, n_agents, config)
        pos = rotate(sp.pos, self.angle_rad) + np.asarray(self.offset_m, float)
        return Spawn(pos, wrap_angle(sp.heading + self.angle_rad), sp.speed)


def vertical_corridor(length_m: float = 1600.0) -> Corridor:
    return Corridor(0.0, 0.5 * length_m, -np.pi / 2, length_m, 600.0)


@pytest.fixture
def rng():
    return np.random.default_rng(12345)


def train_tiny(out, env: dict, total_timesteps: int = 400, scenario: str = "single"):
    """A few hundred agent-steps of a small policy on ``scenario`` with env options ``env``, saved to ``out``."""
    from corridorsb3.learn.train_config import load_hyperparams
    from corridorsb3.learn.training import train

    h = load_hyperparams(scenario)
    h.update(n_envs=2, n_steps=64, batch_size=128, n_epochs=1, eval_freq=10**9, env=env,
             policy_kwargs={"embed_dim": 16, "n_heads": 2, "net_arch": {"pi": [32], "vf": [32]}})
    train(scenario, h, out=out, seed=0, total_timesteps=total_timesteps, progress=False, log=lambda m: None)


def first_arrives(other_pos=(3000.0, 3000.0)):
    """An env where aircraft 0 arrives within a few steps at the goal that aircraft 1 (at ``other_pos``, flying
    away) shares; stepped until the arrival. Returns the env and the observations of that step."""
    from corridorsb3 import make_env

    scen = Placed(corridors=(vertical_corridor(100.0),), goals=(Goal(0.0, -300.0),),
                  pos=np.array([[0.0, 110.0], other_pos]), heading=np.array([-np.pi / 2, np.pi / 2]),
                  speed=np.full(2, 60.0))
    env = make_env(scen, n_agents=2)
    env.reset(seed=0)
    for _ in range(10):
        obs, *_ = env.step({a: np.array([0.0, -1 / 3]) for a in env.agents})
        if not env.active[0]:
            return env, obs
    raise AssertionError("aircraft 0 did not arrive")


def fly_scripted(name: str, n_agents: int, seed: int):
    """A whole episode of scenario ``name`` under the scripted controller; returns the finished env."""
    from corridorsb3 import make_env
    from corridorsb3.control.scripted import ScriptedController

    env = make_env(name, n_agents=n_agents, seed=seed)
    ctrl = ScriptedController(env.config, env.obs_layout)
    obs, _ = env.reset()
    while env.agents:
        ag = list(env.agents)
        act = ctrl(np.stack([obs[a] for a in ag]))
        obs, *_ = env.step({a: act[k] for k, a in enumerate(ag)})
    return env


def random_rollout(env, seed: int, action_seed: int, max_steps: int | None = None):
    """Positions ``(T+1, N, 2)`` of one episode under seeded random actions."""
    obs, _ = env.reset(seed=seed)
    arng = np.random.default_rng(action_seed)
    traj = [env.pos.copy()]
    steps = 0
    while env.agents and (max_steps is None or steps < max_steps):
        acts = {a: arng.uniform(-1, 1, 2) for a in env.agents}
        env.step(acts)
        traj.append(env.pos.copy())
        steps += 1
    return np.array(traj)


def run_cli(*args, cwd, timeout: float = 300, env=None) -> subprocess.CompletedProcess:
    """``corridorsb3 ARGS`` in a fresh process, as a user runs it, with its output captured."""
    return subprocess.run([sys.executable, "-m", "corridorsb3.cli", *args], cwd=cwd, capture_output=True,
                          text=True, timeout=timeout, env=env)


def run_cli_here(*args, cwd) -> subprocess.CompletedProcess:
    """``corridorsb3 ARGS`` in this process (``corridorsb3.cli.main``), with the working directory, output and exit
    status of a fresh process but without its start-up (torch, SB3): for the many probes that test only what the
    CLI says. An exception that escapes ``main`` is a traceback on stderr and status 1, as in a fresh process."""
    import contextlib
    import io
    import os
    import traceback

    from corridorsb3.cli import main

    out, err = io.StringIO(), io.StringIO()
    old = os.getcwd()
    os.chdir(cwd)
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                code = main(list(args))
            except SystemExit as exc:   # argparse's usage errors
                code = exc.code if isinstance(exc.code, int) else 1
            except Exception:  # noqa: BLE001 -- reported as a fresh process would
                traceback.print_exc()
                code = 1
    finally:
        os.chdir(old)
    return subprocess.CompletedProcess(["corridorsb3", *args], code, out.getvalue(), err.getvalue())


def one_line_exit_2(r: subprocess.CompletedProcess, *words: str) -> str:
    """Assert the CLI's contract for bad input: exit status 2, one line on stderr, no traceback, no advice to
    load unsafely; and that the line names each of ``words``. Returns the line."""
    lines = [line for line in r.stderr.splitlines() if line.strip()]
    assert r.returncode == 2 and len(lines) == 1, r.stderr[-3000:]
    assert "Traceback" not in r.stderr and "weights_only=False" not in r.stderr
    for w in words:
        assert w in lines[0], lines[0]
    return lines[0]


def read_stderr_until(proc: subprocess.Popen, text: str, what: str, timeout_s: float = 60.0) -> str:
    """Read a child's stderr until ``text`` appears; returns what was read. ``select`` bounds each read, so a child
    that hangs silently fails the test (killed, naming ``what``) instead of blocking it."""
    import os
    import select
    import time

    import pytest

    deadline, buf = time.time() + timeout_s, ""
    while time.time() < deadline and text not in buf:
        ready, _, _ = select.select([proc.stderr], [], [], max(0.0, deadline - time.time()))
        chunk = os.read(proc.stderr.fileno(), 4096) if ready else b""
        if not chunk:
            break
        buf += chunk.decode(errors="replace")
    if text not in buf:
        proc.kill()
        pytest.fail(f"{what} within {timeout_s:.0f} s: {buf[-2000:]}")
    return buf


def route_joints(net) -> list[tuple[float, float, bool]]:
    """``(turn rad, chord m, straight)`` for every corridor -> next corridor of a network's route graph, asserting
    that each chord points half-way through its turn, as an arc's does (a straight joint's along the heading)."""
    out = []
    for a, s in enumerate(net.successors):
        for b in s.corridors:
            ca, cb = net.corridors[a], net.corridors[b]
            turn = math.remainder(cb.heading_rad - ca.heading_rad, 2 * math.pi)
            d = cb.entrance - ca.exit
            bearing = math.atan2(d[1], d[0])
            assert abs(math.remainder(bearing - ca.heading_rad - turn / 2, 2 * math.pi)) < 2e-3, (net.name, a, b)
            out.append((turn, float(np.hypot(*d)), abs(turn) < 1e-6))
    return out
