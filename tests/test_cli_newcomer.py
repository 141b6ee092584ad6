"""The command line as a newcomer meets it (#34): from a folder outside the repository, no silent wrong answer,
outputs where they were asked for, and one line for each refusal."""

import json
import shutil
import zipfile
from pathlib import Path

import numpy as np
import pytest
import yaml

from conftest import one_line_exit_2, run_cli_here

pytestmark = pytest.mark.slow  # flies the CLI on episodes and trains; the quick subset keeps the unit tests

ROOT = Path(__file__).resolve().parents[1]
NETWORK_MODEL = ROOT / "models" / "networks" / "two-inflows.zip"


def test_a_model_and_a_baseline_policy_together_are_refused(tmp_path):
    one_line_exit_2(run_cli_here("eval", "--model", str(ROOT / "models" / "single.zip"), "--policy", "scripted",
                                 "--agents", "3", cwd=tmp_path), "name two policies")
    r = run_cli_here("eval", "--policy", "scripted", "--agents", "3", "--episodes", "1", "--no-progress",
                     cwd=tmp_path)
    assert r.returncode == 0 and "note: --policy scripted flies consecutive (no --scenario given)" in r.stderr
    assert "(default: the model's own; consecutive for a baseline" in \
        " ".join(run_cli_here("eval", "--help", cwd=tmp_path).stdout.split())


def _network(tmp_path: Path, name: str, change) -> str:
    doc = yaml.safe_load((ROOT / "scenarios" / "networks" / "two-inflows.yaml").read_text())
    change(doc)
    path = tmp_path / name
    path.write_text(yaml.safe_dump(doc))
    return str(path)


def test_implausible_networks_warn_and_check_reports_every_file(tmp_path):
    def radians(doc):
        doc["corridors"][0].pop("heading_deg")
        doc["corridors"][0]["heading_rad"] = 90
    def far(doc):
        doc["corridors"][6]["entrance_m"] = [10500, -500]   # M2, 7 km past the exit of A that leads to it
        doc["goals"][0]["position_m"] = [13100, -500]
    def bad(doc):
        doc["corridors"][0]["next"] = "nowhere"
    a, b, c = _network(tmp_path, "a.yaml", radians), _network(tmp_path, "b.yaml", bad), _network(tmp_path, "c.yaml", far)
    r = run_cli_here("scenarios", "--check", a, b, c, cwd=tmp_path)
    assert r.returncode == 2
    assert f"{a}: ok" in r.stdout and f"{c}: ok" in r.stdout and f"{b}: ok" not in r.stdout   # c after the bad b
    assert "corridors[0].heading_rad is 90, beyond 2 pi" in r.stderr
    assert "the exit of 'A' is 7.0 km from the entrance of 'M2'" in r.stderr and "misplaced" in r.stderr
    assert "unknown corridor id 'nowhere'" in r.stderr and "1 of 3 files failed the check" in r.stderr
    # The same warning where the file flies.
    r = run_cli_here("eval", "--policy", "scripted", "--scenario", a, "--agents", "3", "--episodes", "1",
                     "--no-progress", cwd=tmp_path)
    assert r.returncode == 0 and "beyond 2 pi" in r.stderr
    ok = run_cli_here("scenarios", "--check", str(ROOT / "scenarios" / "networks" / "two-inflows.yaml"),
                      cwd=tmp_path)
    assert ok.returncode == 0 and not ok.stderr and "7 corridors, 2 goals, 2 inflows" in ok.stdout


def test_installed_networks_go_by_name_from_any_folder(tmp_path):
    r = run_cli_here("scenarios", cwd=tmp_path)
    assert any(line.startswith("two-inflows ") and "networks/two-inflows.yaml" in line for line in r.stdout.splitlines())
    assert "1 corridor, 1 goal, 1 inflow" in r.stdout          # long-single: no "1 corridors"
    r = run_cli_here("eval", "--policy", "sequencer", "--scenario", "two-inflows", "--agents", "4", "--episodes", "1",
                     "--no-progress", "--json", "out/r.json", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    doc = json.loads((tmp_path / "out" / "r.json").read_text())   # the folder was created
    assert doc["scenario"] == "two-inflows" and doc["policy"] == "sequencer" and doc["model"] is None


def _recorded_as(path: Path, scenario: str, text: str) -> Path:
    """A copy of the shipped network model that records ``scenario`` and the network ``text``."""
    import hashlib

    with zipfile.ZipFile(NETWORK_MODEL) as src, zipfile.ZipFile(path, "w") as dst:
        for item in src.infolist():
            data = src.read(item.filename)
            if item.filename == "corridorsb3.json":
                meta = json.loads(data)
                meta["scenario"] = scenario
                meta["network"] = {"name": Path(scenario).stem, "text": text,
                                   "sha256": hashlib.sha256(text.encode()).hexdigest()}
                data = json.dumps(meta).encode()
            dst.writestr(item, data)
    return path


def test_a_network_model_flies_from_another_folder(tmp_path):
    r = run_cli_here("eval", "--model", str(NETWORK_MODEL), "--agents", "3", "--episodes", "1", "--no-progress",
                     cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "flying the installed two-inflows" in r.stderr and "the same file" in r.stderr
    # A model whose file is gone and is no installed one: it flies the text it recorded, and says so.
    text = (ROOT / "scenarios" / "networks" / "two-inflows.yaml").read_text().replace("name: two-inflows",
                                                                                     "name: gone")
    copy = _recorded_as(tmp_path / "custom.zip", "lost/gone.yaml", text)
    r = run_cli_here("eval", "--model", str(copy), "--agents", "3", "--episodes", "1", "--no-progress", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "the model's network file lost/gone.yaml is not here; flying the copy recorded in the model" in r.stderr
    assert "gone" in r.stdout
    # The installed single.yaml shares its name with the single plugin: the network flies, not the plugin.
    single = ROOT / "scenarios" / "networks" / "single.yaml"
    copy = _recorded_as(tmp_path / "single-net.zip", "scenarios/networks/single.yaml", single.read_text())
    r = run_cli_here("eval", "--model", str(copy), "--agents", "3", "--episodes", "1", "--no-progress", "--json",
                     "s.json", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "flying the installed single" in r.stderr and "flown here on scenario" not in r.stderr
    assert json.loads((tmp_path / "s.json").read_text())["scenario"].endswith("networks/single.yaml")


def test_plot_creates_its_folder_and_titles_the_file_not_its_path(tmp_path, monkeypatch):
    import corridorsb3.analysis.figures as figures

    titles = []
    draw = figures.plot_episode
    monkeypatch.setattr(figures, "plot_episode", lambda tr, path, title="", **kw: (titles.append(title),
                                                                                    draw(tr, path, title=title, **kw)))
    r = run_cli_here("plot", "--model", str(NETWORK_MODEL), "--agents", "4", "--out", "runs/s.png", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "runs" / "s.png").read_bytes()[:4] == b"\x89PNG"
    assert titles[0].startswith("two-inflows, 4 aircraft, seed 0, two-inflows.zip, setting custom: paper, but its "
                                "goals keep their own metering (6 s, 4 s): ")
    assert str(ROOT) not in titles[0]
    one_line_exit_2(run_cli_here("plot", "--policy", "scripted", "--agents", "3", "4", "--out", "p.png",
                                 cwd=tmp_path), "plot draws one episode")


def _small_config(tmp_path: Path) -> str:
    path = tmp_path / "small.yaml"
    path.write_text("n_envs: 2\nn_steps: 128\nbatch_size: 256\nn_epochs: 1\neval_freq: 1000000\n"
                    "policy_kwargs: {embed_dim: 16, n_heads: 2, net_arch: {pi: [32], vf: [32]}}\n")
    return str(path)


def test_train_with_paper_cells_names_the_best_evaluations_cells(tmp_path):
    cfg = tmp_path / "cells.yaml"
    cfg.write_text(Path(_small_config(tmp_path)).read_text().replace("eval_freq: 1000000", "eval_freq: 500") +
                   "eval_episodes: 2\neval_score: paper-cells\n")
    r = run_cli_here("train", "--scenario", "single", "--config", str(cfg), "--timesteps", "700", "--no-progress",
                     cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    from corridorsb3.learn.modelio import read_card

    score = read_card(tmp_path / "runs" / "single.best.zip").eval_score
    assert f"best evaluation {int(score)} Table 1 cells in runs/single.best.zip" in r.stdout
    one_line_exit_2(run_cli_here("train", "--scenario", "single", "--config", str(cfg), "--agents", "4",
                                 "--timesteps", "700", "--out", "runs/four.zip", cwd=tmp_path),
                    "Table 1 has no row for 'single' at 4 aircraft")
    assert not (tmp_path / "runs" / "four.zip").exists()


def test_train_says_how_it_rounds_and_never_overwrites_unasked(tmp_path):
    cfg = _small_config(tmp_path)
    first = run_cli_here("train", "--scenario", "single", "--config", cfg, "--timesteps", "800", "--no-progress",
                         cwd=tmp_path)
    assert first.returncode == 0, first.stderr
    # 2 copies x 3 aircraft x 128 steps = 768 a rollout: 800 asks for two.
    assert "training 1,536 agent-steps: 800 rounded up to whole rollouts of 768" in first.stderr
    zip_bytes = (tmp_path / "runs" / "single.zip").read_bytes()
    second = run_cli_here("train", "--scenario", "single", "--config", cfg, "--timesteps", "700", "--no-progress",
                          cwd=tmp_path)
    assert second.returncode == 0 and "runs/single.zip (or its .best/.ckpt) exists; writing runs/single-2.zip" in second.stderr
    assert (tmp_path / "runs" / "single.zip").read_bytes() == zip_bytes and (tmp_path / "runs" / "single-2.zip").exists()
    one_line_exit_2(run_cli_here("train", "--scenario", "single", "--config", cfg, "--timesteps", "700",
                                 "--out", "runs/single.zip", cwd=tmp_path), "exists; pass --force")
    assert (tmp_path / "runs" / "single.zip").read_bytes() == zip_bytes
    forced = run_cli_here("train", "--scenario", "single", "--config", cfg, "--timesteps", "700", "--out",
                          "runs/single.zip", "--force", "--no-progress", "--seed", "4", cwd=tmp_path)
    assert forced.returncode == 0 and (tmp_path / "runs" / "single.zip").read_bytes() != zip_bytes
    # An earlier run's .best or .ckpt counts as taken too, and --force clears what the new run did not write.
    (tmp_path / "runs" / "other.ckpt.zip").write_bytes(b"an interrupted run")
    one_line_exit_2(run_cli_here("train", "--scenario", "single", "--config", cfg, "--timesteps", "700",
                                 "--out", "runs/other.zip", cwd=tmp_path), "runs/other.ckpt.zip exists")
    r = run_cli_here("train", "--scenario", "single", "--config", cfg, "--timesteps", "700", "--out",
                     "runs/other.zip", "--force", "--no-progress", cwd=tmp_path)
    assert r.returncode == 0 and "removed runs/other.ckpt.zip" in r.stderr
    assert not (tmp_path / "runs" / "other.ckpt.zip").exists()
    # --resume names its own scenario.
    more = run_cli_here("train", "--resume", "runs/single.zip", "--timesteps", "3000", "--out", "more.zip",
                        "--no-progress", cwd=tmp_path)
    assert more.returncode == 0, more.stderr


def test_the_rollout_signal_reports_arrivals_rewards_and_losses(tmp_path):
    from stable_baselines3 import PPO

    from corridorsb3 import make_env
    from corridorsb3.envs.vec import make_vec_env
    from corridorsb3.learn.callbacks import RolloutSignal
    from corridorsb3.sim.codec import ObservationCodec
    from corridorsb3.learn.modelio import policy_class, policy_kwargs

    probe = make_env("single", n_agents=3)
    meta = {"policy": "mlp", "policy_kwargs": {"net_arch": {"pi": [16], "vf": [16]}},
            "obs_layout": probe.obs_layout.to_dict(), "critic_slots": 0}
    # 20 s episodes: every aircraft times out, none arrives.
    venv = make_vec_env("single", n_agents=3, n_envs=2, seed=1, episode_s=20.0)
    model = PPO(policy_class(meta), venv, policy_kwargs=policy_kwargs(meta), seed=0, device="cpu", n_steps=64,
                batch_size=128, n_epochs=1)
    signal = RolloutSignal(ObservationCodec(probe.config, probe.obs_layout), probe.config.separation_m)
    model.learn(6 * 64, callback=signal)
    assert signal.last["arrival_rate"] == 0.0
    ended = [info["r"] for info in model.ep_info_buffer]
    assert signal.last["reward"] == pytest.approx(np.mean(ended[-6 * 3:]), rel=1e-6)   # 3 episodes of 6 aircraft
    assert 0.0 <= signal.last["los_share"] <= 1.0
    # Read against a 3 km minimum, larger than the spawn area, nearly every flying aircraft is in a loss: the share
    # reads the nearest sensed neighbour's distance, not some other feature.
    wide = RolloutSignal(ObservationCodec(probe.config, probe.obs_layout), 3000.0)
    wide.init_callback(model)
    wide.on_rollout_end()
    assert wide.last["los_share"] > 0.9 > signal.last["los_share"] > 0.0
    # A lone aircraft never loses separation.
    lone = PPO(policy_class(meta), make_vec_env("single", n_agents=1, n_envs=2, seed=1), policy_kwargs=policy_kwargs(meta),
               seed=0, device="cpu", n_steps=32, batch_size=64, n_epochs=1)
    alone = RolloutSignal(ObservationCodec(probe.config, probe.obs_layout), probe.config.separation_m)
    lone.learn(64, callback=alone)
    assert alone.last["los_share"] == 0.0


def test_demo_flies_a_networks_own_fleet_and_every_size_asked(tmp_path):
    r = run_cli_here("demo", "--scenario", "two-inflows", cwd=tmp_path)
    assert r.returncode == 0 and "two-inflows, 20 aircraft" in r.stdout and "arrived:" in r.stdout
    r = run_cli_here("demo", "--scenario", "single", "--agents", "2", "4", cwd=tmp_path)
    assert r.stdout.count("arrived:") == 2 and "single, 4 aircraft" in r.stdout
