"""The global state: a hand-computed case, its space, and invariance under moving the whole scene."""

import os
import shutil
import subprocess
import sys

import numpy as np
import pytest

from corridorsb3 import Goal, available, make_env
from corridorsb3.sim.state import StateLayout

from conftest import Placed, Transformed, first_arrives, random_rollout, vertical_corridor


def test_state_hand_computed():
    # Corridor entrance (0, 800) heading south (-pi/2); the state's frame has x along the axis (south) and y to
    # its left (east). Aircraft 0 at (300, 0): 800 m down the axis, 300 m east.
    cor = vertical_corridor(1600.0)
    scen = Placed(corridors=(cor,), goals=(Goal(0.0, -1200.0),), pos=np.array([[300.0, 0.0], [0.0, 3000.0]]),
                  heading=np.array([-np.pi / 2, 0.0]), speed=np.array([60.0, 90.0]))
    env = make_env(scen, n_agents=2)
    env.reset(seed=0)
    lay = env.state_layout
    assert lay == StateLayout(n_agents=2, n_corridors=1, n_goals=1) and lay.slot_dim == 10 and lay.size == 21
    st = env.state()
    assert st.dtype == np.float32 and env.state_space.contains(st)
    sl = lay.slot_slices
    a0, a1 = st[:10], st[10:20]
    np.testing.assert_allclose(a0[sl["position"]], [800.0 / 2000.0, 300.0 / 2000.0], atol=1e-6)
    np.testing.assert_allclose(a0[sl["heading"]], [1.0, 0.0], atol=1e-6)       # flying along the axis
    np.testing.assert_allclose(a1[sl["heading"]], [0.0, 1.0], atol=1e-6)       # east: left of the axis
    ac = env.config.aircraft
    np.testing.assert_allclose(a0[sl["speed"]], [2 * (60 - ac.v_min_mps) / (ac.v_max_mps - ac.v_min_mps) - 1],
                               atol=1e-6)
    np.testing.assert_allclose(a1[sl["speed"]], [1.0], atol=1e-6)
    # Aircraft 1 at (0, 3000): 2.2 km before the entrance on the axis.
    np.testing.assert_allclose(a1[sl["position"]], [-2200.0 / 2000.0, 0.0], atol=1e-6)
    assert a0[sl["phase"]].tolist() == [1, 0, 0] and a0[sl["corridor"]].tolist() == [1]
    assert a0[sl["active"]].tolist() == [1] and st[lay.metering].tolist() == [0.0]


def test_state_after_an_arrival_and_metering_clock():
    # Aircraft 0 arrives at once; its slot becomes zeros and the goal's clock starts (6 s interval, dt 1 s).
    env, _ = first_arrives((5000.0, 5000.0))
    assert not env.active[0]
    st = env.state()
    lay = env.state_layout
    assert (st[:lay.slot_dim] == 0).all() and st[lay.slot_dim + lay.slot_slices["active"].start] == 1.0
    assert st[lay.metering][0] == 1.0                                   # the slot was just taken
    env.step({a: np.array([0.0, 0.0]) for a in env.agents})
    assert env.state()[lay.metering][0] == pytest.approx(5.0 / 6.0, abs=1e-6)   # 1 s later


@pytest.mark.parametrize("scenario", [s for s in available() if s != "random"])   # random: no global state
def test_state_is_invariant_under_rotation_and_translation(scenario):
    from corridorsb3 import make_scenario

    base = make_env(scenario, n_agents=4)
    moved = make_env(Transformed(base=make_scenario(scenario), angle_rad=1.1, offset_m=(7000.0, -3000.0)),
                     n_agents=4)
    for env in (base, moved):
        env.reset(seed=5)
    arng = np.random.default_rng(1)
    for t in range(60):
        np.testing.assert_allclose(base.state(), moved.state(), atol=1e-4, err_msg=f"step {t}")
        assert base.state_space.contains(base.state())
        acts = {a: arng.uniform(-1, 1, 2) for a in base.agents}
        base.step(acts), moved.step(acts)
        if not base.agents:
            break


def test_fleet_state_is_batched_per_episode():
    from corridorsb3.envs.env import make_fleet

    fleet = make_fleet("split", n_agents=3, n_envs=4)
    fleet.reset(range(4), [10, 11, 12, 13])
    batched = fleet.state()
    for k in range(4):
        env = make_env("split", n_agents=3)
        env.reset(seed=10 + k)
        np.testing.assert_array_equal(batched[k], env.state())


def test_render_human_is_a_one_line_error_without_a_display(monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    with pytest.raises(RuntimeError, match="needs a display") as err:
        make_env("single", render_mode="human")
    assert "\n" not in str(err.value)


def test_render_human_with_a_non_interactive_backend_is_a_one_line_error(tmp_path):
    code = ("from corridorsb3 import make_env\n"
            "try:\n    make_env('single', render_mode='human')\n"
            "except RuntimeError as e:\n    print('ERR', e)\n")
    env = dict(os.environ, DISPLAY=":99", MPLBACKEND="Agg")
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=60)
    assert out.stdout.startswith("ERR") and "interactive matplotlib backend" in out.stdout, out.stderr


def test_pettingzoo_render_test_under_a_virtual_display(tmp_path):
    xvfb = shutil.which("Xvfb")
    if xvfb is None:
        pytest.skip("Xvfb is not installed (Debian package xvfb): no virtual display for render_mode='human'")
    try:
        import tkinter  # noqa: F401
    except ImportError:
        pytest.skip("tkinter is missing: matplotlib has no interactive backend for render_mode='human'")
    display = f":{90 + os.getpid() % 500}"
    server = subprocess.Popen([xvfb, display, "-screen", "0", "800x600x24", "-nolisten", "tcp"],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        code = ("from pettingzoo.test import render_test\n"
                "from corridorsb3 import make_env\n"
                "from pettingzoo.utils.conversions import parallel_to_aec\n"
                "render_test(lambda render_mode=None: parallel_to_aec(make_env('consecutive', n_agents=2, render_mode=render_mode,"
                " episode_s=8)))\n"
                "print('RENDER OK')\n")
        env = dict(os.environ, DISPLAY=display, MPLBACKEND="TkAgg")
        out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=120)
        assert "RENDER OK" in out.stdout, out.stderr[-2000:]
    finally:
        server.terminate()
        server.wait(timeout=10)
