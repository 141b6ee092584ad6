import json
import signal
import subprocess
import sys
import time
import zipfile
from pathlib import Path

import numpy as np
import pytest

from corridorsb3.learn.modelio import load_policy, read_card
from corridorsb3.sim.observation import DEFAULT_LAYOUT
from corridorsb3.learn.train_config import load_hyperparams, schedule
from corridorsb3.learn.training import train
from conftest import one_line_exit_2 as _one_line_exit_2, read_stderr_until, run_cli_here as _cli

pytestmark = pytest.mark.slow  # trains models or runs the CLI in fresh processes

SMALL = {"n_envs": 2, "n_steps": 128, "batch_size": 256, "n_epochs": 2, "eval_freq": 1000, "eval_episodes": 2,
         "policy_kwargs": {"embed_dim": 16, "n_heads": 2, "net_arch": {"pi": [32], "vf": [32]}}}


def _hyper(scenario, **extra):
    h = load_hyperparams(scenario)
    h.update(SMALL)
    h.update(extra)
    return h


@pytest.mark.parametrize("scenario", ["single", "consecutive", "split"])
def test_smoke_train_save_reload_continue(tmp_path, scenario):
    out = tmp_path / f"{scenario}.zip"
    lines = []
    r1 = train(scenario, _hyper(scenario), out=out, seed=1, total_timesteps=1500, progress=False,
               log=lines.append)
    evals = [line for line in lines if line.startswith("eval at ")]
    assert len(evals) == 1 and "eval at 1" in evals[0] and " S " in evals[0] and " I " in evals[0]
    card = read_card(out)
    assert card.scenario == scenario and card.timesteps == r1.timesteps >= 1500
    assert card.n_agents == 3 and card.seed == 1 and card.wall_time_s > 0
    assert card.obs_layout.version == DEFAULT_LAYOUT and card.package_version
    assert (tmp_path / f"{scenario}.best.zip").is_file()
    policy, _ = load_policy(out)
    obs = np.zeros((5, card.obs_layout.size), np.float32)
    assert policy.predict(obs, deterministic=True)[0].shape == (5, 2)
    # Continue: the count goes on from where it stopped, towards the new total.
    out2 = tmp_path / f"{scenario}_more.zip"
    r2 = train(scenario, _hyper(scenario), out=out2, seed=1, resume=out, total_timesteps=r1.timesteps + 1500,
               progress=False, log=lambda m: None)
    assert r2.timesteps >= r1.timesteps + 1500
    card2 = read_card(out2)
    assert card2.total_timesteps == r1.timesteps + 1500
    assert card2.wall_time_s > card.wall_time_s
    # The weights changed in training, so the zips differ.
    with zipfile.ZipFile(out) as a, zipfile.ZipFile(out2) as b:
        assert a.read("policy.pth") != b.read("policy.pth")


def test_schedules():
    f = schedule("lin_3e-4")
    assert f(1.0) == pytest.approx(3e-4) and f(0.5) == pytest.approx(1.5e-4) and f(0.0) == 0.0
    assert schedule(0.2) == 0.2
    with pytest.raises(ValueError):
        schedule("cos_1")



def _write_small_config(tmp_path):
    import yaml

    cfg = tmp_path / "small.yaml"
    cfg.write_text(yaml.safe_dump(SMALL))
    return cfg


@pytest.mark.parametrize("sig, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_interrupt_saves_a_checkpoint_and_resume_keeps_the_count(tmp_path, sig, code):
    cfg = _write_small_config(tmp_path)
    proc = subprocess.Popen([sys.executable, "-m", "corridorsb3.cli", "train", "--scenario", "single",
                             "--timesteps", "10000000", "--out", "m.zip", "--config", str(cfg)],
                            cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    # Wait until the run is learning (the progress bar has moved), then interrupt it.
    buf = read_stderr_until(proc, "step/s", "the training never reported progress")
    time.sleep(2.0)
    proc.send_signal(sig)
    out, err = proc.communicate(timeout=60)
    err = buf + err
    assert proc.returncode == code, err
    assert "Traceback" not in err
    ckpt = tmp_path / "m.ckpt.zip"
    card = read_card(ckpt)
    assert card.timesteps > 0 and not (tmp_path / "m.zip").exists()
    r = _cli("train", "--scenario", "single", "--resume", "m.ckpt.zip", "--timesteps",
             str(card.timesteps + 600), "--out", "m.zip", "--no-progress", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert f"resuming m.ckpt.zip at {card.timesteps} timesteps" in r.stderr
    assert read_card(tmp_path / "m.zip").timesteps >= card.timesteps + 600



def test_bad_input(tmp_path):
    cfg = _write_small_config(tmp_path)
    assert "available: consecutive, random, single, split" in _one_line_exit_2(
        _cli("train", "--scenario", "nope", cwd=tmp_path))
    assert "must be > 0" in _one_line_exit_2(_cli("train", "--scenario", "single", "--timesteps", "0",
                                                  cwd=tmp_path))
    (tmp_path / "afile").write_text("")   # a folder under a file cannot be created
    assert "cannot be created" in _one_line_exit_2(_cli("train", "--scenario", "single", "--out",
                                                        "afile/dir/m.zip", cwd=tmp_path))
    assert "cannot read config" in _one_line_exit_2(_cli("train", "--scenario", "single", "--config",
                                                         "missing.yaml", cwd=tmp_path))
    (tmp_path / "bad.yaml").write_text("learning_rat: 1\n")
    assert "unknown hyperparameter" in _one_line_exit_2(_cli("train", "--scenario", "single", "--config",
                                                             "bad.yaml", cwd=tmp_path))
    assert "does not exist" in _one_line_exit_2(_cli("train", "--scenario", "single", "--resume", "nope.zip",
                                                     cwd=tmp_path))
    # A model of another scenario cannot be resumed, and the existing output is left as it was.
    r = _cli("train", "--scenario", "single", "--timesteps", "500", "--out", "single.zip", "--config", str(cfg),
             "--no-progress", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    (tmp_path / "split.zip").write_bytes(b"precious")
    line = _one_line_exit_2(_cli("train", "--scenario", "split", "--resume", "single.zip", "--out", "split.zip",
                                 "--force", cwd=tmp_path))
    assert "trained on scenario 'single'" in line
    assert (tmp_path / "split.zip").read_bytes() == b"precious"
    # A zip of another observation layout.
    with zipfile.ZipFile(tmp_path / "single.zip") as zf:
        meta = json.loads(zf.read("corridorsb3.json"))
        entries = {n: zf.read(n) for n in zf.namelist() if n != "corridorsb3.json"}
    meta["obs_layout"]["version"] = 99
    with zipfile.ZipFile(tmp_path / "old.zip", "w") as zf:
        for n, data in entries.items():
            zf.writestr(n, data)
        zf.writestr("corridorsb3.json", json.dumps(meta))
    assert "layout version 99" in _one_line_exit_2(_cli("train", "--scenario", "single", "--resume", "old.zip",
                                                        cwd=tmp_path))


def test_missing_tensorboard_is_a_clear_error(tmp_path):
    try:
        import tensorboard  # noqa: F401
        pytest.skip("tensorboard is installed")
    except ImportError:
        pass
    line = _one_line_exit_2(_cli("train", "--scenario", "single", "--tensorboard", "tb", cwd=tmp_path))
    assert "pip install 'corridorsb3[tensorboard]'" in line


def test_resume_stage_may_change_only_staged_keys(tmp_path):
    import yaml

    cfg = _write_small_config(tmp_path)
    r = _cli("train", "--scenario", "single", "--timesteps", "300", "--out", "a.zip", "--config", str(cfg),
             "--no-progress", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    (tmp_path / "stage2.yaml").write_text(yaml.safe_dump({"env": {"reward": {"conflict": 4.0}}}))
    r = _cli("train", "--scenario", "single", "--resume", "a.zip", "--timesteps", "900", "--out", "b.zip",
             "--config", "stage2.yaml", "--no-progress", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    card = read_card(tmp_path / "b.zip")
    assert card.env == {"reward": {"conflict": 4.0}} and card.hyperparams.n_envs == SMALL["n_envs"]
    (tmp_path / "lr.yaml").write_text("learning_rate: 0.1\n")
    line = _one_line_exit_2(_cli("train", "--scenario", "single", "--resume", "a.zip", "--config", "lr.yaml",
                                 "--timesteps", "900", "--out", "c.zip", cwd=tmp_path))
    assert "keeps the run's learning_rate" in line and not (tmp_path / "c.zip").exists()


def test_resumed_stage_draws_new_episodes(tmp_path, monkeypatch):
    import corridorsb3.envs.vec as vec

    seeds = []
    real = vec.make_vec_env

    def recording(*args, **kwargs):
        seeds.append(kwargs["seed"])
        return real(*args, **kwargs)

    monkeypatch.setattr(vec, "make_vec_env", recording)  # train() imports it from corridorsb3.envs.vec
    out = tmp_path / "a.zip"
    r1 = train("single", _hyper("single"), out=out, seed=3, total_timesteps=700, progress=False,
               log=lambda m: None)
    train("single", _hyper("single"), out=tmp_path / "b.zip", seed=3, resume=out,
          total_timesteps=r1.timesteps + 700, progress=False, log=lambda m: None)
    train("single", _hyper("single"), out=tmp_path / "c.zip", seed=3, resume=out,
          total_timesteps=r1.timesteps + 700, progress=False, log=lambda m: None)
    assert seeds[0] == 3                      # a fresh run uses the seed as given
    assert seeds[1] != 3 and seeds[1] == seeds[2]  # a resumed stage: new episodes, still reproducible
    assert read_card(tmp_path / "b.zip").seed == 3


def test_mixed_fleet_training_evaluates_each_size(tmp_path):
    lines = []
    out = tmp_path / "mixed.zip"
    train("single", _hyper("single", n_agents=[2, 3], n_envs=2), out=out, seed=0, total_timesteps=1200,
          progress=False, log=lines.append)
    card = read_card(out)
    assert card.n_agents == [2, 3]
    evals = [line for line in lines if line.startswith("eval at ")]
    assert evals and "N=2 S" in evals[0] and "N=3 S" in evals[0]
    best = read_card(tmp_path / "mixed.best.zip")
    assert sorted(best.eval_by_size) == ["2", "3"]
    # Each entry is that size's evaluation of the saved policy, not one size's figures under two labels.
    from corridorsb3.analysis.evaluation import TRAINING_EVAL_STREAM, SB3Policy, run_episodes
    from corridorsb3.analysis.metrics import compute_metrics

    policy, _ = load_policy(tmp_path / "mixed.best.zip")
    for n in (2, 3):
        m = compute_metrics(run_episodes(SB3Policy(policy), "single", n, SMALL["eval_episodes"], seed=0,
                                         stream=TRAINING_EVAL_STREAM))
        assert json.loads(json.dumps(m.to_dict())) == best.eval_by_size[str(n)], n
    assert best.eval_by_size["2"] != best.eval_by_size["3"]


def test_eval_agents_sets_the_sizes_the_evaluation_and_best_fly(tmp_path):
    """Trained on 2 aircraft, evaluated (and ``.best`` kept) on 2 and 4: each size is its own evaluation."""
    lines = []
    out = tmp_path / "m.zip"
    train("single", _hyper("single", n_agents=2, eval_agents=[2, 4]), out=out, seed=0, total_timesteps=1200,
          progress=False, log=lines.append)
    evals = [line for line in lines if line.startswith("eval at ")]
    assert evals and "N=2 S" in evals[0] and "N=4 S" in evals[0]
    best = read_card(tmp_path / "m.best.zip")
    assert read_card(out).n_agents == 2 and sorted(best.eval_by_size) == ["2", "4"]
    by_size = best.eval_by_size
    assert by_size["2"] != by_size["4"]
    # .best is scored on both sizes: the mean of S + C over them, not the first size's alone.
    scores = [by_size[n]["success_pct"] + (by_size[n]["conformance_pct"] or 0.0) for n in ("2", "4")]
    assert best.eval_score == pytest.approx(np.mean(scores), abs=1e-9)
    assert scores[0] != pytest.approx(scores[1], abs=1e-9), "equal scores would not tell the mean from either"


def test_paper_cells_keeps_best_on_the_selection_rule(tmp_path):
    """``eval_score: paper-cells``: ``.best`` carries the Table 1 cells of its evaluation, then the tie-break."""
    from corridorsb3.analysis.paper import selection_key
    from corridorsb3.learn.callbacks import cells_score

    lines = []
    train("single", _hyper("single", eval_agents=[3, 5], eval_score="paper-cells"), out=tmp_path / "m.zip", seed=0,
          total_timesteps=1200, progress=False, log=lines.append)
    evals = [line for line in lines if line.startswith("eval at ")]
    best = read_card(tmp_path / "m.best.zip")
    rows = {int(n): r for n, r in best.eval_by_size.items()}
    met, _ = selection_key("single", rows)
    assert evals[0].endswith(f"; {met} Table 1 cells")
    assert best.eval_score == pytest.approx(cells_score("single", rows)[0], abs=1e-9)
    assert met <= best.eval_score < met + 1


def test_cells_score_orders_as_the_selection_rule():
    from corridorsb3.learn.callbacks import cells_score

    row = {"conformance_pct": 100.0, "success_pct": 100.0, "completion_s": 60.0, "delta_d_episode_median_m": 0.0,
           "intervention_pct": 0.0}
    worst_tie = dict(row, conformance_pct=0.0, success_pct=0.0, intervention_pct=100.0)   # T and dd met, tie -100
    best_tie = dict(row, completion_s=999.0)                                              # 4 cells, tie 200
    perfect = cells_score("single", {3: row, 5: row})
    assert perfect[1] == 10 and 10 <= perfect[0] < 11
    assert cells_score("single", {3: best_tie})[0] < cells_score("single", {3: row})[0]
    # A cell beats any tie-break: 4 cells at the best tie (200) against 5 at a poor one (S 99.5, C 99.5, I 1: 198).
    poor_five = dict(row, success_pct=99.5, conformance_pct=99.5, intervention_pct=1.0)
    assert cells_score("single", {3: poor_five})[1] == 5
    assert cells_score("single", {3: best_tie})[0] < cells_score("single", {3: poor_five})[0]
    assert cells_score("single", {3: worst_tie})[0] == pytest.approx(2.0, abs=1e-9)      # dd and T: 2 cells
    assert cells_score("single", {3: dict(row, intervention_pct=0.5)})[0] < cells_score("single", {3: row})[0]


def test_paper_cells_on_a_size_without_a_table_row_is_refused_before_training(tmp_path):
    with pytest.raises(ValueError, match="eval_score paper-cells: Table 1 has no row for 'single' at 2 aircraft; "
                                         "set eval_agents to sizes among 3, 5, 10"):
        train("single", _hyper("single", n_agents=2, eval_score="paper-cells"), out=tmp_path / "m.zip", seed=0,
              total_timesteps=600, progress=False, log=lambda m: None)
    with pytest.raises(ValueError, match="no row for 'random' .*use success-conformance"):
        train("random", _hyper("random", n_agents=3, eval_score="paper-cells"), out=tmp_path / "m.zip", seed=0,
              total_timesteps=600, progress=False, log=lambda m: None)
    assert not any(tmp_path.iterdir())


def test_eval_agents_that_cannot_be_spawned_are_refused_before_training(tmp_path):
    with pytest.raises(ValueError, match="eval_agents: .*spawn area holds at most"):
        train("single", _hyper("single", eval_agents=[3, 100]), out=tmp_path / "m.zip", seed=0,
              total_timesteps=600, progress=False, log=lambda m: None)
    assert not any(tmp_path.iterdir())


def test_wall_time_limit_stops_and_saves(tmp_path):
    out = tmp_path / "a.zip"
    r = train("single", _hyper("single"), out=out, seed=0, total_timesteps=10_000_000, progress=False,
              log=lambda m: None, max_wall_s=3.0)
    assert r.limit_reached and not r.interrupted and r.path == out
    card = read_card(out)
    assert 0 < card.timesteps < 10_000_000 and 3.0 <= card.wall_time_s < 30.0
    # A resumed stage counts the earlier stages' time: a limit already spent is an error, not a silent no-op.
    with pytest.raises(ValueError, match="wall-time limit"):
        train("single", _hyper("single"), out=tmp_path / "b.zip", seed=0, resume=out,
              total_timesteps=20_000_000, progress=False, log=lambda m: None, max_wall_s=2.0)
    line = _one_line_exit_2(_cli("train", "--scenario", "single", "--max-minutes", "0", cwd=tmp_path))
    assert "--max-minutes" in line and "must be" in line


def test_vector_backend_is_chosen_by_the_config(tmp_path, monkeypatch):
    import corridorsb3.envs.vec as vec
    from corridorsb3.envs.fleet_vec import FleetVecEnv

    built = []
    real = vec.make_vec_env

    def recording(*args, **kwargs):
        v = real(*args, **kwargs)
        built.append((kwargs["backend"], type(v.venv)))
        return v

    monkeypatch.setattr(vec, "make_vec_env", recording)
    train("single", _hyper("single"), out=tmp_path / "a.zip", seed=0, total_timesteps=600, progress=False,
          log=lambda m: None)
    train("single", _hyper("single", vec="supersuit"), out=tmp_path / "b.zip", seed=0, total_timesteps=600,
          progress=False, log=lambda m: None)
    assert built[0] == ("batched", FleetVecEnv)                      # the packaged default
    assert built[1][0] == "supersuit" and built[1][1] is not FleetVecEnv
    assert read_card(tmp_path / "b.zip").hyperparams.vec == "supersuit"
    with pytest.raises(ValueError, match="vec must be one of"):
        train("single", _hyper("single", vec="ray"), out=tmp_path / "c.zip", total_timesteps=600,
              progress=False, log=lambda m: None)
    assert not (tmp_path / "c.zip").exists()


def test_a_scenario_hook_changes_the_packaged_defaults(monkeypatch):
    import corridorsb3.sim.registry as registry
    from corridorsb3 import make_scenario

    assert load_hyperparams("single")["total_timesteps"] == 1_500_000       # Single.default_hyperparams
    assert load_hyperparams("consecutive")["total_timesteps"] == 4_500_000  # the shared defaults
    base = type(make_scenario("split"))

    class Plugin(base):
        @classmethod
        def default_hyperparams(cls):
            return {"n_envs": 4, "env": {"reward": {"goal": 5.0}}}

    monkeypatch.setattr(registry, "load_class", lambda name: Plugin)
    h = load_hyperparams("plugin")
    assert h["n_envs"] == 4 and h["env"]["reward"]["goal"] == 5.0 and h["n_steps"] == 256


def test_central_critic_trains_through_the_stages_and_acts_from_local_observations(tmp_path):
    # Stage 1 with the centralised critic at 3 aircraft, then a stage at up to 5 (the block grows to 5 slots,
    # the weights keep their shapes); the saved model evaluates and plots from local observations.
    (tmp_path / "s1.yaml").write_text("n_envs: 2\nn_steps: 128\nbatch_size: 256\nn_epochs: 1\neval_freq: 100000\n"
                                      "policy_kwargs: {embed_dim: 16, n_heads: 2, critic: central}\n")
    (tmp_path / "s2.yaml").write_text("n_agents: [3, 5]\n")
    r = _cli("train", "--scenario", "split", "--config", "s1.yaml", "--timesteps", "800", "--out", "a.zip",
             "--no-progress", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert read_card(tmp_path / "a.zip").critic_slots == 3
    r = _cli("train", "--scenario", "split", "--resume", "a.zip", "--config", "s2.yaml", "--timesteps", "3000",
             "--out", "b.zip", "--no-progress", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    card = read_card(tmp_path / "b.zip")
    assert card.critic_slots == 5 and card.policy_kwargs.critic == "central"
    from corridorsb3.learn.features import CentralCriticPolicy

    policy, _ = load_policy(tmp_path / "b.zip")
    assert isinstance(policy, CentralCriticPolicy)
    r = _cli("eval", "--model", "b.zip", "--agents", "3", "10", "--episodes", "2", "--json", "e.json",
             "--no-progress", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert [row["agents"] for row in json.loads((tmp_path / "e.json").read_text())["rows"]] == [3, 10]
    r = _cli("plot", "--model", "b.zip", "--agents", "4", "--out", "p.png", cwd=tmp_path)
    assert r.returncode == 0 and (tmp_path / "p.png").stat().st_size > 0, r.stderr
    # The SuperSuit path carries local observations only: a one-line error before anything is written.
    (tmp_path / "ss.yaml").write_text("vec: supersuit\npolicy_kwargs: {critic: central}\n")
    line = _one_line_exit_2(_cli("train", "--scenario", "single", "--config", "ss.yaml", "--out", "c.zip",
                                 cwd=tmp_path))
    assert "batched vector" in line and not (tmp_path / "c.zip").exists()


def test_compile_trains_the_same_function_and_saves_weights_an_eager_policy_loads(tmp_path):
    # compile: true compiles the networks in place: the zip's weights keep their keys, and the compiled
    # networks compute what the eager ones compute (up to float rounding of fused kernels).
    import torch as th

    from corridorsb3.learn.training import COMPILED_MODULES, build, plan_run

    hyper = _hyper("single", policy_kwargs=dict(SMALL["policy_kwargs"], critic="central"), compile=True)
    plan = plan_run("single", hyper, tmp_path / "p.zip", seed=3, total_timesteps=512)
    venv, model, card = build(plan, log=lambda m: None)
    try:
        policy = model.policy
        compiled = [n for n in COMPILED_MODULES if getattr(policy, n, None) is not None]
        assert all(getattr(policy, n)._compiled_call_impl is not None for n in compiled)
        first = venv.reset()
        # Compiling kept the vector's seed: the first episodes are an eager run's of the same seed.
        eager_venv, _, _ = build(plan_run("single", dict(hyper, compile=False), tmp_path / "e.zip", seed=3,
                                          total_timesteps=512), log=lambda m: None)
        np.testing.assert_array_equal(first, eager_venv.reset())
        eager_venv.close()
        obs = th.as_tensor(first)
        with th.no_grad():
            fast = policy.get_distribution(obs).distribution.mean, policy.predict_values(obs)
            for n in compiled:
                getattr(policy, n)._compiled_call_impl = None   # the same weights, eager
            slow = policy.get_distribution(obs).distribution.mean, policy.predict_values(obs)
        for a, b in zip(fast, slow):
            assert th.allclose(a, b, atol=1e-5) and not th.equal(a, th.zeros_like(a))
    finally:
        venv.close()
    out, again = tmp_path / "c.zip", tmp_path / "again.zip"
    for path in (out, again):
        train("single", hyper, out=path, seed=3, total_timesteps=600, progress=False, log=lambda m: None)
    assert read_card(out).hyperparams.compile is True
    with zipfile.ZipFile(out) as a, zipfile.ZipFile(again) as b:   # the same seed, the same run
        assert a.read("policy.pth") == b.read("policy.pth")
    eager, _ = load_policy(out)
    assert not any(getattr(getattr(eager, n, None), "_compiled_call_impl", None) for n in COMPILED_MODULES)
    assert eager.predict(np.zeros((2, card.obs_layout.size), np.float32), deterministic=True)[0].shape == (2, 2)


def test_compile_failure_and_bad_value_are_one_line_errors(tmp_path, monkeypatch):
    import torch as th

    def no_compiler(self, **kwargs):
        def fail(*args, **kw):
            raise RuntimeError("InvalidCxxCompiler: No working C++ compiler found\nlong traceback text")
        self._compiled_call_impl = fail

    monkeypatch.setattr(th.nn.Module, "compile", no_compiler)
    with pytest.raises(ValueError, match=r"^compile: torch.compile failed \(RuntimeError: InvalidCxxCompiler: No "
                                         r"working C\+\+ compiler found\); train with --no-compile \(compile: false\)$"):
        train("single", _hyper("single", compile=True), out=tmp_path / "c.zip", total_timesteps=600,
              progress=False, log=lambda m: None)
    assert not list(tmp_path.iterdir())
    (tmp_path / "bad.yaml").write_text("compile: 1\n")
    line = _one_line_exit_2(_cli("train", "--scenario", "single", "--config", "bad.yaml", "--out", "c.zip",
                                 cwd=tmp_path))
    assert "compile must be true or false" in line and not (tmp_path / "c.zip").exists()


def test_target_kl_stops_an_updates_epochs_early(tmp_path):
    # 2 rollouts of 768 agent-steps, 5 epochs each: 10 epoch passes without a target; with a target no update can
    # keep, an update breaks off once its policy has moved measurably (how soon depends on the step size), so
    # fewer passes are counted.
    passes = {}
    for kl in (None, 1e-9):
        out = tmp_path / f"kl-{kl}.zip"
        train("single", _hyper("single", target_kl=kl, n_epochs=5), out=out, seed=0, total_timesteps=1500, progress=False,
              log=lambda m: None)
        with zipfile.ZipFile(out) as z:
            data = json.loads(z.read("data"))
        passes[kl] = data["_n_updates"]
        assert data["target_kl"] == kl and read_card(out).hyperparams.target_kl == kl
    assert passes[None] == 10 and 2 <= passes[1e-9] < 10


def test_a_random_network_model_records_its_generator_and_flies_it(tmp_path):
    from corridorsb3.learn.modelio import model_env
    from corridorsb3.sim.generator import GENERATOR_VERSION

    out = tmp_path / "general.zip"
    hyper = _hyper("random", n_agents=[3, 5], scenario_params={"chain": [1, 2], "branches": [1, 1]})
    train("random", hyper, out=out, seed=0, total_timesteps=1000, progress=False, log=lambda m: None)
    card = read_card(out)
    assert card.generator.version == GENERATOR_VERSION
    params = card.generator.params
    assert params["chain"] == [1, 2] and params["branches"] == [1, 1] and params["inflows"] == [1, 3]
    flown = model_env(card).scenario_params
    assert flown["chain"] == [1, 2] and flown["inflows"] == [1, 3] and flown["spawn_width_m"] == 1500.0
    assert model_env(card, "single").scenario_params == {}


def test_a_resumed_stage_may_mix_layouts_into_the_random_networks(tmp_path):
    from corridorsb3.envs.env import make_env
    from corridorsb3.learn.modelio import model_env

    first = tmp_path / "general.zip"
    hyper = _hyper("random", n_agents=3, scenario_params={"chain": [1, 2], "branches": [1, 1]})
    r1 = train("random", hyper, out=first, seed=0, total_timesteps=600, progress=False, log=lambda m: None)
    assert read_card(first).generator.params["layouts"] == {}
    # The stage gives scenario_params whole: its chain is the generator's default again, not the first stage's.
    stage = {"scenario_params": {"branches": [1, 1], "layouts": {"consecutive": 0.5}}, "learning_rate": 1.0}
    train("random", stage, out=tmp_path / "stage.zip", seed=0, resume=first, total_timesteps=r1.timesteps + 600,
          progress=False, log=lambda m: None)
    card = read_card(tmp_path / "stage.zip")
    assert card.generator.params["layouts"] == {"consecutive": 0.5}
    assert card.generator.params["chain"] == [1, 3] and card.generator.params["branches"] == [1, 1]
    assert card.hyperparams.learning_rate == read_card(first).hyperparams.learning_rate
    env = make_env("random", n_agents=3, **model_env(card).kwargs())
    flown = set()
    for seed in range(12):
        env.reset(seed=seed)
        flown.add(env.fleet.episode_scenarios[0].name)
    assert "consecutive" in flown and len(flown) > 1       # the model's own distribution: the mix


def _weights(path):
    import io
    import zipfile

    import torch as th

    with zipfile.ZipFile(path) as z:
        return th.load(io.BytesIO(z.read("policy.pth")), map_location="cpu", weights_only=True)


def test_a_step_limit_stops_where_the_wall_clock_cut_a_run(tmp_path):
    # The wall clock cuts a run inside a rollout, which SB3 then drops; a step limit at the whole rollouts before
    # it gives the same weights on any machine (the manifest's reproduce commands), and one more step does not.
    total = 10_000_000
    cut = train("single", _hyper("single"), out=tmp_path / "cut.zip", seed=0, total_timesteps=total,
                progress=False, log=lambda m: None, max_wall_s=4.0)
    rollout = SMALL["n_envs"] * SMALL["n_steps"] * 3
    t = read_card(cut.path).timesteps
    n = (t - 1) // rollout * rollout
    assert n >= rollout and 0 < t - n <= rollout
    same = train("single", _hyper("single"), out=tmp_path / "same.zip", seed=0, total_timesteps=total,
                 progress=False, log=lambda m: None, stop_at_timesteps=n - 7)   # any N in the last whole rollout
    assert read_card(same.path).timesteps == n and not same.limit_reached
    a, b = _weights(cut.path), _weights(same.path)
    assert all((a[k] == b[k]).all() for k in a)
    more = train("single", _hyper("single"), out=tmp_path / "more.zip", seed=0, total_timesteps=total,
                 progress=False, log=lambda m: None, stop_at_timesteps=n + 1)
    assert read_card(more.path).timesteps == n + rollout
    assert any((a[k] != _weights(more.path)[k]).any() for k in a)
    line = _one_line_exit_2(_cli("train", "--scenario", "single", "--recipe", "models/configs/ctde-curriculum.yaml",
                                 "--stop-at-timesteps", "1000", "--out", str(tmp_path / "s.zip"),
                                 cwd=Path(__file__).resolve().parents[2]))
    assert "--stop-at-timesteps stops a one-stage run" in line
