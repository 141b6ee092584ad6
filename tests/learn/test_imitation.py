import numpy as np
import pytest
import torch as th
from stable_baselines3 import PPO

from conftest import one_line_exit_2, read_stderr_until, run_cli_here
from corridorsb3.control import make_controller
from corridorsb3.envs.env import make_env
from corridorsb3.envs.vec import make_vec_env
from corridorsb3.learn.imitation import action_error, actor_mean, clone, collect
from corridorsb3.learn.modelio import policy_class, policy_kwargs, read_meta
from corridorsb3.learn.train_config import WarmStartConfig, check_hyperparams, load_hyperparams
from corridorsb3.learn.training import train


def test_the_imitation_weight_decays_to_zero_at_its_step():
    cfg = WarmStartConfig.from_dict({"teacher": "sequencer", "imitation_weight": 2.0,
                                     "imitation_decay_steps": 1000})
    assert cfg.weight_at(0) == 2.0 and cfg.weight_at(250) == 1.5 and cfg.weight_at(500) == 1.0
    assert cfg.weight_at(999) > 0.0 and cfg.weight_at(1000) == 0.0 and cfg.weight_at(10**6) == 0.0
    assert WarmStartConfig().weight_at(0) == 0.0             # no teacher: no imitation term


@pytest.mark.parametrize("value, words", [
    ({"teacher": "oracle"}, "warm_start.teacher"), ({"bogus": 1}, "warm_start.bogus"),
    ({"demo_steps": -5}, "warm_start.demo_steps"), ({"imitation_weight": float("nan")}, "warm_start.imitation_weight"),
    ("sequencer", "warm_start must be a mapping")])
def test_bad_warm_start_keys_are_refused(value, words):
    with pytest.raises(ValueError, match=words.replace(".", r"\.")):
        check_hyperparams({"warm_start": value}, partial=True)


def test_cli_refusals(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("warm_start: {teacher: oracle}\n")
    one_line_exit_2(run_cli_here("train", "--scenario", "single", "--config", str(bad), "--out", "m.zip",
                                 cwd=tmp_path), "warm_start.teacher")
    one_line_exit_2(run_cli_here("train", "--scenario", "single", "--warm-start", "sequencer", "--resume", "x.zip",
                                 "--out", "m.zip", cwd=tmp_path), "--warm-start starts a new run")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.yaml"]


def _model(n_envs: int = 4):
    probe = make_env("single", n_agents=3)
    meta = {"policy": "graph", "policy_kwargs": {"embed_dim": 32, "n_heads": 2, "net_arch": {"pi": [64], "vf": [64]}},
            "obs_layout": probe.obs_layout.to_dict(), "critic_slots": 0}
    venv = make_vec_env("single", n_agents=3, n_envs=n_envs, seed=3)
    th.manual_seed(0)
    model = PPO(policy_class(meta), venv, policy_kwargs=policy_kwargs(meta), seed=0, device="cpu", n_steps=64,
                batch_size=192)
    return model, make_controller("sequencer", probe.config, probe.obs_layout), probe.obs_layout


@pytest.mark.slow
def test_behaviour_cloning_reaches_a_stated_action_error():
    """12k states of the sequencer, 15 passes: the actor's mean action is within 0.30 RMS of the teacher's on
    held-out states of the teacher (the untrained actor is about 0.45 off)."""
    model, teacher, layout = _model()
    train_set, _ = collect(model.get_env(), teacher, layout, 12_000)
    held_out, _ = collect(model.get_env(), teacher, layout, 3_000)
    before = action_error(model.policy, held_out)
    clone(model.policy, train_set, epochs=15, batch_size=512, learning_rate=1e-3, rng=np.random.default_rng(0))
    after = action_error(model.policy, held_out)
    assert after < 0.30 and after < 0.7 * before, (before, after)
    # Only flying aircraft are labelled, and the labels are the teacher's own actions.
    local = held_out.obs[:, :layout.size]
    assert (local[:, layout.ego_slices["done"].start] < 0.5).all()
    assert np.allclose(held_out.actions, teacher(local))
    with th.no_grad():
        assert actor_mean(model.policy, th.as_tensor(held_out.obs)).shape == (len(held_out), 2)


@pytest.mark.slow
def test_warm_start_then_resume_keeps_the_schedule(tmp_path):
    h = load_hyperparams("single")
    h.update({"n_envs": 2, "n_steps": 128, "batch_size": 256, "n_epochs": 2, "eval_freq": 10**6, "eval_episodes": 2,
              "policy_kwargs": {"embed_dim": 16, "n_heads": 2, "net_arch": {"pi": [32], "vf": [32]},
                                "critic": "central"},
              "warm_start": {"teacher": "sequencer", "demo_steps": 2000, "dagger_steps": 1000, "value_steps": 1000,
                             "bc_epochs": 2, "log_std": -1.3, "imitation_decay_steps": 6000}})
    lines = []
    out = tmp_path / "a.zip"
    r1 = train("single", h, out=out, seed=2, total_timesteps=1500, progress=False, log=lines.append)
    meta = read_meta(out)
    rec = meta["warm_start_record"]
    assert rec["teacher"] == "sequencer" and rec["rms_error_bc"] < rec["rms_error_before"]
    assert any("DAgger round 1" in line for line in lines)
    cfg = WarmStartConfig.from_dict(meta["hyperparams"]["warm_start"])
    # The weight used by the last rollout: the schedule at that rollout's end.
    per_rollout = 2 * 3 * 128
    assert meta["imitation_weight"] == pytest.approx(cfg.weight_at(r1.timesteps))
    assert 0 < meta["imitation_weight"] < 1.0
    lines2 = []
    out2 = tmp_path / "b.zip"
    r2 = train("single", h, out=out2, seed=2, resume=out, total_timesteps=r1.timesteps + 3 * per_rollout,
               progress=False, log=lines2.append)
    meta2 = read_meta(out2)
    assert not any("warm start" in line for line in lines2)          # no second cloning
    assert meta2["warm_start_record"] == rec
    assert meta2["imitation_weight"] == pytest.approx(cfg.weight_at(r2.timesteps))   # not restarted from 1.0
    assert meta2["imitation_weight"] < meta["imitation_weight"]


@pytest.mark.slow
def test_ctrl_c_during_the_warm_start_saves_a_checkpoint(tmp_path):
    import signal
    import subprocess
    import sys
    import time

    cfg = tmp_path / "ws.yaml"
    cfg.write_text("n_envs: 2\nwarm_start: {teacher: sequencer, demo_steps: 100000000}\n")
    proc = subprocess.Popen([sys.executable, "-m", "corridorsb3.cli", "train", "--scenario", "single", "--config",
                             str(cfg), "--out", "m.zip", "--no-progress"], cwd=tmp_path, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    read_stderr_until(proc, "warm start: the sequencer flies", "the warm start never began")
    time.sleep(1.0)
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 130 and "Traceback" not in err, err[-3000:]
    meta = read_meta(tmp_path / "m.ckpt.zip")
    assert meta["warm_start_record"]["stopped"] and not (tmp_path / "m.zip").exists()
