"""The tactical deconfliction layers: identity when alone, separation kept in conflicts, limits, invariance."""

import numpy as np
import pytest

from corridorsb3 import Corridor, Goal
from corridorsb3.control.deconfliction import LAYERS, filter_fleet, make_layer
from corridorsb3.envs.env import make_fleet

from conftest import Placed, Transformed

CRUISE = (0.0, 1.0 / 3.0)          # straight, zero acceleration (a in [-1, 2] m/s^2)


def _fleet(pos, heading, speed, n_envs=1):
    scen = Placed(corridors=(Corridor(0.0, 20_000.0, 0.0, 1000.0),), goals=(Goal(50_000.0, 50_000.0),),
                  pos=np.array(pos, float), heading=np.array(heading, float), speed=np.array(speed, float))
    fleet = make_fleet(scen, n_agents=len(pos), n_envs=n_envs, episode_s=200)
    fleet.reset(range(n_envs), [0] * n_envs)
    return fleet


def _min_separation(layer, pos, heading, speed, steps=60, action=CRUISE):
    fleet = _fleet(pos, heading, speed)
    lay = make_layer(layer)
    closest, hits = np.inf, 0
    for _ in range(steps):
        u = np.tile(action, (len(pos), 1))
        flown, hit = filter_fleet(lay, fleet, u)
        hits += int(hit.sum())
        fleet.step(flown)
        d = np.hypot(*(fleet.pos[:, None] - fleet.pos[None]).transpose(2, 0, 1))
        closest = min(closest, d[~np.eye(len(pos), dtype=bool)].min())
    return closest, hits


@pytest.mark.parametrize("layer", LAYERS)
def test_alone_the_proposed_action_is_flown(layer):
    fleet = _fleet([[0, 0], [9000, 9000]], [0, 1], [60, 60])      # 12.7 km apart: nobody sensed
    u = np.random.default_rng(0).uniform(-1, 1, (2, 2))
    flown, hit = filter_fleet(make_layer(layer), fleet, u)
    np.testing.assert_array_equal(flown, u)
    assert not hit.any()


@pytest.mark.parametrize("case", [
    ([[0, 0], [5000, 0]], [0, np.pi], [60, 60]),                    # head-on, closing at 120 m/s
    ([[0, 0], [0, 2000]], [np.pi / 4, -np.pi / 4], [60, 60]),       # merging at 90 degrees
    ([[0, 0], [800, 0]], [0, 0], [85, 40]),                          # catching up in trail
])
@pytest.mark.parametrize("layer", ["mvp", "cbf"])
def test_conflicts_keep_their_separation(layer, case):
    unfiltered, _ = _min_separation("none", *case)
    assert unfiltered < 300.0                                        # the same actions lose separation
    kept, hits = _min_separation(layer, *case)
    assert kept >= 300.0 and hits > 0


@pytest.mark.parametrize("layer", ["mvp", "cbf"])
def test_outputs_respect_the_limits_under_adversarial_proposals(layer):
    rng = np.random.default_rng(1)
    pos = rng.uniform(-800, 800, (10, 2))
    fleet = _fleet(pos, rng.uniform(-np.pi, np.pi, 10), rng.uniform(31, 90, 10))
    lay = make_layer(layer)
    for _ in range(40):
        u = rng.choice([-1e6, -1.0, 0.0, 1.0, 1e6], size=(10, 2)) * rng.uniform(0.5, 2.0, (10, 2))
        flown, _ = filter_fleet(lay, fleet, u)
        assert np.isfinite(flown).all() and (np.abs(flown) <= 1.0).all()
        fleet.step(flown)
        assert (fleet.speed >= fleet.config.aircraft.v_min_mps - 1e-9).all()
        assert (fleet.speed <= fleet.config.aircraft.v_max_mps + 1e-9).all()


@pytest.mark.parametrize("layer", ["mvp", "cbf"])
def test_the_layer_is_invariant_under_rotation_and_translation(layer):
    from corridorsb3.envs.env import make_fleet as mf

    rng = np.random.default_rng(2)
    base = Placed(corridors=(Corridor(0.0, 0.0, 0.3, 1000.0),), goals=(Goal(3000.0, 0.0),),
                  pos=rng.uniform(-600, 600, (6, 2)), heading=rng.uniform(-np.pi, np.pi, 6),
                  speed=rng.uniform(35, 85, 6))
    moved = Transformed(base=base, angle_rad=2.0, offset_m=(5000.0, -7000.0))
    a, b = mf(base, n_agents=6, n_envs=1), mf(moved, n_agents=6, n_envs=1)
    a.reset([0], [0]), b.reset([0], [0])
    lay = make_layer(layer)
    for _ in range(20):
        u = rng.uniform(-1, 1, (6, 2))
        fa, ha = filter_fleet(lay, a, u)
        fb, hb = filter_fleet(lay, b, u)
        np.testing.assert_allclose(fa, fb, atol=1e-6)
        assert (ha == hb).all()
        a.step(fa), b.step(fb)


def test_only_sensed_neighbours_count():
    # Two aircraft 3 km apart closing fast: beyond the 2.5 km sensing radius the layer does nothing yet.
    fleet = _fleet([[0, 0], [3000, 0]], [0, np.pi], [90, 90])
    for layer in ("mvp", "cbf"):
        flown, hit = filter_fleet(make_layer(layer), fleet, np.tile(CRUISE, (2, 1)))
        assert not hit.any()


def test_unknown_layer():
    with pytest.raises(ValueError, match="unknown deconfliction layer"):
        make_layer("tcas")


def test_evaluation_flies_the_filtered_actions_and_records_them():
    from corridorsb3.control.scripted import ScriptedController
    from corridorsb3.analysis.evaluation import run_episodes
    from corridorsb3.analysis.metrics import compute_metrics

    probe = make_fleet("single", n_agents=5)
    ctrl = ScriptedController(probe.config, probe.obs_layout)
    plain = run_episodes(ctrl, "single", 5, 6, seed=3)
    safe = run_episodes(ctrl, "single", 5, 6, seed=3, deconfliction="cbf")
    assert not plain.intervened.any() and safe.intervened.any()
    assert not safe.intervened[:, 0].any()
    m0, m1 = compute_metrics(plain), compute_metrics(safe)
    assert m0.filter_active_pct == 0.0 and 0.0 < m1.filter_active_pct < 100.0
    assert m1.delta_d_count < m0.delta_d_count
    # The share counts intervened steps over steps that began with the aircraft active.
    acted = safe.active[:, :-1]
    assert m1.filter_active_pct == pytest.approx(100 * (safe.intervened[:, 1:] & acted).sum() / acted.sum())


def test_training_vector_with_the_layer_and_its_penalty():
    from corridorsb3.envs.vec import make_vec_env

    rng = np.random.default_rng(0)
    acts = [rng.uniform(-1, 1, (15, 2)).astype(np.float32) for _ in range(60)]

    def run(**kw):
        vec = make_vec_env("single", n_agents=5, n_envs=3, seed=1, monitor=False, **kw)
        vec.reset()
        return [vec.step(a)[1] for a in acts], vec

    plain, _ = run()
    free, _ = run(deconfliction="cbf")
    paid, vec = run(deconfliction="cbf", deconfliction_penalty=2.0)
    assert any(not np.array_equal(a, b) for a, b in zip(plain, free))       # the layer changed the flight
    diffs = np.concatenate([f - p for f, p in zip(free, paid)])
    assert (diffs >= -1e-6).all() and (diffs > 1e-4).any()                  # the penalty only ever costs
    with pytest.raises(ValueError, match="batched"):
        make_vec_env("single", n_agents=3, n_envs=2, backend="supersuit", deconfliction="cbf")


@pytest.mark.slow  # trains PPO or runs the CLI in fresh processes
def test_training_with_the_layer_in_the_loop(tmp_path):
    from corridorsb3.learn.modelio import read_card
    from corridorsb3.learn.train_config import load_hyperparams
    from corridorsb3.learn.training import train

    h = load_hyperparams("single")
    h.update(n_envs=2, n_steps=64, batch_size=128, n_epochs=1, eval_freq=10**9, deconfliction="cbf",
             deconfliction_penalty=0.5)
    train("single", h, out=tmp_path / "m.zip", total_timesteps=400, progress=False, log=lambda m: None)
    hyper = read_card(tmp_path / "m.zip").hyperparams
    assert hyper.deconfliction == "cbf" and hyper.deconfliction_penalty == 0.5
    h.update(vec="supersuit")
    with pytest.raises(ValueError, match="batched"):
        train("single", h, out=tmp_path / "n.zip", total_timesteps=400, progress=False, log=lambda m: None)
    h.update(vec="batched", deconfliction="tcas")
    with pytest.raises(ValueError, match="deconfliction"):
        train("single", h, out=tmp_path / "n.zip", total_timesteps=400, progress=False, log=lambda m: None)


@pytest.mark.slow  # trains PPO or runs the CLI in fresh processes
def test_eval_and_plot_cli_with_the_layer(tmp_path):
    import json
    import subprocess
    import sys

    from pathlib import Path

    model = Path(__file__).resolve().parents[2] / "models" / "single.zip"
    r = subprocess.run([sys.executable, "-m", "corridorsb3.cli", "eval", "--model", str(model), "--agents", "5",
                        "--episodes", "3", "--deconfliction", "cbf", "--json", "o.json", "--no-progress"],
                       cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    row = json.loads((tmp_path / "o.json").read_text())["rows"][0]
    assert row["deconfliction"] == "cbf" and row["filter_active_pct"] > 0 and "deconfliction cbf" in r.stdout
    r = subprocess.run([sys.executable, "-m", "corridorsb3.cli", "plot", "--model", str(model), "--agents", "5",
                        "--deconfliction", "mvp", "--out", "p.png"], cwd=tmp_path, capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "p.png").stat().st_size > 10_000
