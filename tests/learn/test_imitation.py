import numpy as np
import pytest
import torch as th
from stable_baselines3 import PPO

from conftest import one_line_exit_2, read_stderr_until, run_cli_here
from corridorsb3.sim.codec import ObservationCodec
from corridorsb3.control import make_controller
from corridorsb3.envs.env import make_env
from corridorsb3.envs.vec import make_vec_env
from corridorsb3.learn.imitation import action_error, actor_mean, clone, collect
from corridorsb3.learn.modelio import load_policy, policy_class, policy_kwargs, read_card
from corridorsb3.learn.train_config import TrainConfig, WarmStartConfig, load_hyperparams
from corridorsb3.learn.training import train


def test_the_imitation_weight_decays_to_zero_at_its_step():
    cfg = WarmStartConfig.from_dict({"teacher": "sequencer", "imitation_weight": 2.0,
                                     "imitation_decay_steps": 1000})
    assert cfg.weight_at(0) == 2.0 and cfg.weight_at(250) == 1.5 and cfg.weight_at(500) == 1.0
    assert cfg.weight_at(999) > 0.0 and cfg.weight_at(1000) == 0.0 and cfg.weight_at(10**6) == 0.0
    assert WarmStartConfig().weight_at(0) == 0.0             # no teacher: no imitation term


def test_the_imitation_weight_may_decay_to_a_floor_it_then_keeps():
    cfg = WarmStartConfig.from_dict({"teacher": "sequencer", "imitation_weight": 1.0, "imitation_decay_steps": 1000,
                                     "imitation_final_weight": 0.2})
    assert cfg.weight_at(0) == 1.0 and cfg.weight_at(500) == pytest.approx(0.6)
    assert cfg.weight_at(1000) == pytest.approx(0.2) and cfg.weight_at(10**7) == pytest.approx(0.2)
    with pytest.raises(ValueError, match="imitation_final_weight .* exceeds") as info:
        WarmStartConfig.from_dict({"teacher": "sequencer", "imitation_weight": 0.5, "imitation_final_weight": 0.6})
    assert "\n" not in str(info.value)


def test_the_initial_std_has_one_home():
    with pytest.raises(ValueError, match=r"^warm_start.log_std is gone: .*policy_kwargs.log_std_init"):
        TrainConfig.check_overrides({"warm_start": {"teacher": "sequencer", "log_std": -1.0}})
    # A zip of before keeps loading and resuming: its recorded key was applied when it trained.
    import json
    import zipfile
    from pathlib import Path

    from corridorsb3.learn.card import ModelCard

    with zipfile.ZipFile(Path(__file__).resolve().parents[2] / "models" / "single.zip") as zf:
        data = json.loads(zf.read("corridorsb3.json"))
    data["hyperparams"] = dict(load_hyperparams("single"), warm_start={"teacher": "sequencer", "log_std": -1.0})
    assert ModelCard.from_json(data).hyperparams.warm_start == WarmStartConfig(teacher="sequencer")


@pytest.mark.parametrize("value, words", [
    ({"teacher": "oracle"}, "warm_start.teacher"), ({"bogus": 1}, "warm_start.bogus"),
    ({"demo_steps": -5}, "warm_start.demo_steps"), ({"imitation_weight": float("nan")}, "warm_start.imitation_weight"),
    ("sequencer", "warm_start must be a mapping")])
def test_bad_warm_start_keys_are_refused(value, words):
    with pytest.raises(ValueError, match=words.replace(".", r"\.")):
        TrainConfig.check_overrides({"warm_start": value})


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
    return (model, make_controller("sequencer", probe.config, probe.obs_layout),
            ObservationCodec(probe.config, probe.obs_layout))


@pytest.mark.slow
def test_behaviour_cloning_reaches_a_stated_action_error():
    """12k states of the sequencer, 15 passes: the actor's mean action is within 0.30 RMS of the teacher's on
    held-out states of the teacher (the untrained actor is about 0.45 off)."""
    model, teacher, codec = _model()
    train_set, _, _ = collect(model.get_env(), teacher, codec, 12_000)
    held_out, _, _ = collect(model.get_env(), teacher, codec, 3_000)
    before = action_error(model.policy, held_out)
    clone(model.policy, train_set, epochs=15, batch_size=512, learning_rate=1e-3, rng=np.random.default_rng(0))
    after = action_error(model.policy, held_out)
    assert after < 0.30 and after < 0.7 * before, (before, after)
    # Only flying aircraft are labelled, and the labels are the teacher's own actions.
    local = codec.local(held_out.obs)
    assert codec.flying(local).all()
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
                             "bc_epochs": 2, "imitation_decay_steps": 6000}})
    h["policy_kwargs"]["log_std_init"] = -1.3
    lines = []
    out = tmp_path / "a.zip"
    r1 = train("single", h, out=out, seed=2, total_timesteps=1500, progress=False, log=lines.append)
    card = read_card(out)
    rec = card.warm_start_record
    assert rec["teacher"] == "sequencer" and rec["rms_error_bc"] < rec["rms_error_before"]
    # Two copies are too few to hold one out: the held-out figures are null, not NaN, in the zip's JSON.
    assert rec["held_out_states"] == 0 and rec["rms_error_bc_held_out"] is None
    assert rec["rms_error_dagger1_held_out"] is None and "rms_error_dagger1_before_held_out" in rec
    # One home of the initial std: the warm start keeps policy_kwargs.log_std_init.
    policy, _ = load_policy(out)
    assert float(policy.log_std.detach().mean()) == pytest.approx(-1.3, abs=0.01)   # PPO moved it a little
    assert any("DAgger round 1" in line for line in lines)
    cfg = card.hyperparams.warm_start
    # The weight used by the last rollout: the schedule at that rollout's end.
    per_rollout = 2 * 3 * 128
    assert card.imitation_weight == pytest.approx(cfg.weight_at(r1.timesteps))
    assert 0 < card.imitation_weight < 1.0
    lines2 = []
    out2 = tmp_path / "b.zip"
    r2 = train("single", h, out=out2, seed=2, resume=out, total_timesteps=r1.timesteps + 3 * per_rollout,
               progress=False, log=lines2.append)
    card2 = read_card(out2)
    assert not any("warm start" in line for line in lines2)          # no second cloning
    assert card2.warm_start_record == rec
    assert card2.imitation_weight == pytest.approx(cfg.weight_at(r2.timesteps))   # not restarted from 1.0
    assert card2.imitation_weight < card.imitation_weight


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
    card = read_card(tmp_path / "m.ckpt.zip")
    assert card.warm_start_record["stopped"] and not (tmp_path / "m.zip").exists()


def test_value_targets_bootstrap_a_time_out_and_stop_at_an_arrival():
    """A hand-made flight of two sub-envs over four steps, gamma 0.5: sub-env 0 times out at step 1 (its terminal
    observation is worth 10) and flies a new episode; sub-env 1 arrives at step 2. The tails are worth 5 and 7."""
    from corridorsb3.learn.imitation import discounted_returns

    rewards = np.array([[1, 1], [1, 2], [1, 3], [1, 4]], float)
    terminated = np.zeros((4, 2), bool)
    terminated[2, 1] = True
    truncated = np.zeros((4, 2), bool)
    truncated[1, 0] = True
    at_trunc = np.zeros((4, 2))
    at_trunc[1, 0] = 10.0
    got = discounted_returns(rewards, terminated, truncated, at_trunc, np.array([5.0, 7.0]), gamma=0.5)
    want = np.array([[1 + 0.5 * 6, 1 + 0.5 * 3.5],      # 4, 2.75
                     [1 + 0.5 * 10, 2 + 0.5 * 3],       # the time-out bootstraps; the step before the arrival
                     [1 + 0.5 * 3.5, 3],                # the arrival: its reward, no future
                     [1 + 0.5 * 5, 4 + 0.5 * 7]])       # the tails
    np.testing.assert_array_equal(got, want)


def test_the_flight_marks_time_outs_and_the_value_fit_bootstraps_them():
    from corridorsb3.learn.imitation import value_targets

    probe = make_env("single", n_agents=3)
    venv = make_vec_env("single", n_agents=3, n_envs=2, seed=4, episode_s=20.0)
    teacher = make_controller("sequencer", probe.config, probe.obs_layout)
    model = PPO(policy_class({"policy": "graph", "policy_kwargs": {"embed_dim": 16, "n_heads": 2},
                              "obs_layout": probe.obs_layout.to_dict(), "critic_slots": 0}), venv, seed=0,
                policy_kwargs=policy_kwargs({"policy": "graph", "policy_kwargs": {"embed_dim": 16, "n_heads": 2},
                                             "obs_layout": probe.obs_layout.to_dict(), "critic_slots": 0}),
                device="cpu", n_steps=16, batch_size=96)
    _, _, flight = collect(venv, teacher, ObservationCodec(probe.config, probe.obs_layout), 6 * 30,
                           learner=model.policy)
    # 20 s episodes of 1 s steps: every sub-env times out (no aircraft arrives that soon) at step 20.
    assert flight.truncated.sum() == 6 and flight.truncated[19].all() and not flight.terminated.any()
    assert flight.terminal_obs.shape == (6, venv.observation_space.shape[0])
    ret = value_targets(model.policy, flight, gamma=0.9)
    with th.no_grad():
        v_end = model.policy.predict_values(th.as_tensor(flight.terminal_obs)).numpy().reshape(-1)
    full = np.zeros(flight.rewards.shape)
    full[flight.mask] = ret
    np.testing.assert_allclose(full[19], flight.rewards[19] + 0.9 * v_end, rtol=1e-5, atol=1e-5)


def test_held_out_copies_never_reach_the_training_set():
    from corridorsb3.learn.imitation import held_out_rows

    assert np.flatnonzero(held_out_rows([3] * 8)).tolist() == [21, 22, 23]
    assert np.flatnonzero(held_out_rows([3] * 16)).tolist() == [21, 22, 23, 45, 46, 47]
    assert np.flatnonzero(held_out_rows([3, 3, 3, 5])).tolist() == [9, 10, 11, 12, 13]
    assert not held_out_rows([5]).any() and not held_out_rows([3, 5, 3]).any()   # too few copies
    model, teacher, codec = _model(n_envs=4)
    held = held_out_rows([3] * 4)
    train_set, test, flight = collect(model.get_env(), teacher, codec, 1200, held_out=held)
    assert len(test) == flight.mask[:, held].sum() > 0 and len(train_set) == flight.mask[:, ~held].sum()
    rows = flight.obs[flight.mask & held[None, :]]
    np.testing.assert_array_equal(test.obs, rows)


def _imitation_model(weight: float, cls):
    from corridorsb3.learn.imitation import ImitationPPO, ImitationTerm

    probe = make_env("single", n_agents=3)
    meta = {"policy": "graph", "policy_kwargs": {"embed_dim": 16, "n_heads": 2, "net_arch": {"pi": [32], "vf": [32]}},
            "obs_layout": probe.obs_layout.to_dict(), "critic_slots": 0}
    venv = make_vec_env("single", n_agents=3, n_envs=2, seed=3)
    model = cls(policy_class(meta), venv, policy_kwargs=policy_kwargs(meta), seed=0, device="cpu", n_steps=64,
                batch_size=128, n_epochs=2)
    term = None
    if cls is ImitationPPO:
        cfg = WarmStartConfig.from_dict({"teacher": "sequencer", "imitation_weight": weight,
                                         "imitation_decay_steps": 10**6, "imitation_batches": 8})
        term = ImitationTerm(cfg, make_controller("sequencer", probe.config, probe.obs_layout),
                             ObservationCodec(probe.config, probe.obs_layout), 128, seed=1)
        model.imitation = term
    return model, term


def test_with_weight_0_the_update_is_plain_ppo():
    from corridorsb3.learn.imitation import ImitationPPO

    plain, _ = _imitation_model(0.0, PPO)
    plain.learn(3 * 6 * 64)            # before the second model is built: PPO(seed=...) seeds torch globally
    ours, term = _imitation_model(0.0, ImitationPPO)
    ours.learn(3 * 6 * 64, callback=term)
    for (name, a), b in zip(plain.policy.state_dict().items(), ours.policy.state_dict().values()):
        assert th.equal(a, b), name


def test_with_weight_above_0_ppo_ratios_start_at_1():
    """The imitation term moves the actor after PPO's update, so the next rollout's stored log-probabilities are
    the flying policy's own: on each update's first minibatch, every ratio is 1 (up to float rounding)."""
    from corridorsb3.learn.imitation import ImitationPPO

    model, term = _imitation_model(1.0, ImitationPPO)
    gaps, moved, fresh, recorded = [], [], [False], []
    term.on_weight = recorded.append   # what a save would record
    buf = model.rollout_buffer
    minibatches = buf.get

    def first_ratio_checked(batch_size=None):
        for batch in minibatches(batch_size):
            if fresh[0]:   # the update's first minibatch, before PPO's first gradient step
                with th.no_grad():
                    _, logp, _ = model.policy.evaluate_actions(batch.observations, batch.actions)
                gaps.append(float(th.max(th.abs(th.exp(logp - batch.old_log_prob) - 1.0))))
                fresh[0] = False
            yield batch

    buf.get = first_ratio_checked
    update = model.train

    def update_then_check_the_term_moved_the_actor():
        fresh[0] = True
        update()
        after_ppo = [p.detach().clone() for p in model.policy.parameters()]
        term.after_update(model)          # what ImitationPPO.train just did once; a second pass must move it too
        moved.append(any(not th.equal(a, p) for a, p in zip(after_ppo, model.policy.parameters())))

    model.train = update_then_check_the_term_moved_the_actor
    model.learn(3 * 6 * 64, callback=term)
    assert len(gaps) == 3 and max(gaps) < 1e-4, gaps
    assert all(moved) and recorded and recorded[-1] > 0.99


class _ValueOfFirstFeature:
    """A stand-in critic: the value of an observation is its first feature."""

    def predict_values(self, obs):
        return obs[:, :1]


def test_time_outs_at_different_steps_bootstrap_from_their_own_terminal_observation():
    """Sub-env 1 times out at step 0 and sub-env 0 at step 2: each time-out reads its own terminal observation,
    in (step, sub-env) order, and a frozen (arrived) aircraft's tail is worth 0, whatever the critic says."""
    from corridorsb3.learn.imitation import Rollout, value_targets

    env = make_env("single")
    layout = env.obs_layout
    dim = layout.size
    done = layout.ego_slices["done"].start
    obs = np.zeros((3, 2, dim), np.float32)
    terminal = np.zeros((2, dim), np.float32)
    terminal[0, 0], terminal[1, 0] = 7.0, 3.0      # (t=0, e=1) first, then (t=2, e=0)
    truncated = np.array([[False, True], [False, False], [True, False]])
    tail = np.zeros((2, dim), np.float32)
    tail[:, 0] = 100.0                              # the critic's guess for both tails
    tail[1, done] = 1.0                             # sub-env 1's aircraft has arrived and is frozen
    flight = Rollout(obs, np.ones((3, 2)), np.zeros((3, 2), bool), truncated, terminal, tail, np.ones((3, 2), bool))
    got = value_targets(_ValueOfFirstFeature(), flight, gamma=0.5,
                        codec=ObservationCodec(env.config, layout)).reshape(3, 2)
    want = np.array([[1 + 0.5 * (1 + 0.5 * (1 + 0.5 * 3.0)), 1 + 0.5 * 7.0],
                     [1 + 0.5 * (1 + 0.5 * 3.0), 1 + 0.5 * (1 + 0.5 * 0.0)],
                     [1 + 0.5 * 3.0, 1 + 0.5 * 0.0]])
    np.testing.assert_allclose(got, want, rtol=1e-6)
