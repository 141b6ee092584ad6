import base64
import json
import subprocess
import sys
import tracemalloc
import zipfile

import cloudpickle
import numpy as np
import pytest

from corridorsb3 import make_env
from corridorsb3.control.scripted import ScriptedController
from corridorsb3.analysis.evaluation import run_episodes
from corridorsb3.sim.observation import OBS_LAYOUT_VERSION
from corridorsb3.analysis.trajectories import Trajectories
from corridorsb3.learn.train_config import load_hyperparams
from corridorsb3.learn.training import train
from conftest import one_line_exit_2 as _one_line_exit_2, run_cli as _fresh_cli, run_cli_here as _cli

pytestmark = pytest.mark.slow  # trains models or runs the CLI in fresh processes


@pytest.fixture(scope="module")
def model_zip(tmp_path_factory):
    d = tmp_path_factory.mktemp("model")
    h = load_hyperparams("single")
    h.update(n_envs=2, n_steps=64, batch_size=128, n_epochs=1, eval_freq=10**9,
             policy_kwargs={"embed_dim": 16, "n_heads": 2, "net_arch": {"pi": [32], "vf": [32]}})
    train("single", h, out=d / "m.zip", seed=0, total_timesteps=400, progress=False, log=lambda m: None)
    return d / "m.zip"




def test_eval_cli_table_json_csv_trajectories(model_zip, tmp_path):
    r = _cli("eval", "--model", str(model_zip), "--agents", "2", "3", "--episodes", "3", "--json", "r.json",
             "--csv", "r.csv", "--trajectories", "trj", "--no-progress", "--wide", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "C%" in r.stdout and "Δd ep. med" in r.stdout and "Δd pooled" in r.stdout and "clean%" in r.stdout
    assert "wrote r.json" in r.stderr and "wrote r.csv" in r.stderr
    doc = json.loads((tmp_path / "r.json").read_text())
    assert [row["agents"] for row in doc["rows"]] == [2, 3]
    keys = {"scenario", "agents", "episodes", "seed", "conformance_pct", "success_pct", "completion_s",
            "delta_d_mean_m", "delta_d_std_m", "delta_d_count", "delta_d_episode_median_m",
            "delta_d_episode_mean_m", "delta_d_episode_std_m", "clean_episodes_pct", "intervention_pct",
            "metering_pct", "min_separation_m"}
    assert keys <= set(doc["rows"][0]) and doc["model"] == str(model_zip) and doc["package_version"]
    assert (doc["policy"], doc["setting"], doc["scenario"]) == ("model", "paper", "single")
    assert {(row["policy"], row["model"], row["setting"]) for row in doc["rows"]} == {("model", str(model_zip),
                                                                                      "paper")}
    header = (tmp_path / "r.csv").read_text().splitlines()[0]
    assert header.startswith("policy,model,setting,aircraft,scenario,agents") and "delta_d_episode_median_m" in header
    assert "clean_episodes_pct" in header
    tr = Trajectories.load_npz(tmp_path / "trj" / "single_3.npz")
    # The trajectory file alone gives every printed figure again.
    from corridorsb3.analysis.metrics import compute_metrics

    assert json.loads(json.dumps(compute_metrics(tr).to_dict())).items() <= doc["rows"][1].items()
    assert tr.pos.shape == (3, 151, 3, 2) and tr.active.dtype == bool
    assert tr.corridors.shape == (3, 1, 5) and tr.route.shape[:2] == (3, 3)
    with np.load(tmp_path / "trj" / "single_3.npz") as z:
        assert {"dt", "sep_min_m", "goal_radius_m", "pos", "heading", "speed", "active", "arrival_step",
                "corridors", "route", "goal"} <= set(z.files)


def test_eval_is_reproducible(model_zip, tmp_path):
    def rows(seed):
        r = _fresh_cli("eval", "--model", str(model_zip), "--agents", "3", "--episodes", "4", "--seed", str(seed),
                 "--json", f"{seed}.json", "--no-progress", cwd=tmp_path)
        assert r.returncode == 0, r.stderr
        return json.loads((tmp_path / f"{seed}.json").read_text())["rows"]

    assert rows(5) == rows(5)
    assert rows(5) != rows(6)


def test_scripted_baseline_through_the_same_path(tmp_path):
    r = _cli("eval", "--policy", "scripted", "--scenario", "split", "--agents", "3", "--episodes", "4",
             "--json", "s.json", "--no-progress", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    row = json.loads((tmp_path / "s.json").read_text())["rows"][0]
    assert row["scenario"] == "split" and row["success_pct"] > 50


def _plant(src, dst, marker):
    """Copy a model zip, replacing its cloudpickled policy_class with a payload that creates ``marker``."""
    class Payload:
        def __reduce__(self):
            return (open, (str(marker), "w"))

    with zipfile.ZipFile(src) as zf:
        entries = {n: zf.read(n) for n in zf.namelist()}
    data = json.loads(entries["data"])
    data["policy_class"][":serialized:"] = base64.b64encode(cloudpickle.dumps(Payload())).decode()
    entries["data"] = json.dumps(data).encode()
    with zipfile.ZipFile(dst, "w") as zf:
        for n, b in entries.items():
            zf.writestr(n, b)


def test_planted_payload_does_not_run(model_zip, tmp_path):
    marker = tmp_path / "pwned"
    _plant(model_zip, tmp_path / "evil.zip", marker)
    for cmd in (["eval", "--model", "evil.zip", "--agents", "2", "--episodes", "1", "--no-progress"],
                ["plot", "--model", "evil.zip", "--agents", "2", "--out", "e.png"]):
        r = _fresh_cli(*cmd, cwd=tmp_path)
        assert r.returncode == 0, r.stderr
        assert not marker.exists()
    # The payload is live: stable-baselines3's own loader runs it.
    from stable_baselines3 import PPO

    try:
        PPO.load(tmp_path / "evil.zip")
    except Exception:
        pass
    assert marker.exists()


def test_bad_model_files(model_zip, tmp_path):
    with zipfile.ZipFile(model_zip) as zf:
        entries = {n: zf.read(n) for n in zf.namelist()}
    with zipfile.ZipFile(tmp_path / "nojson.zip", "w") as zf:
        for n, b in entries.items():
            if n != "corridorsb3.json":
                zf.writestr(n, b)
    raw = model_zip.read_bytes()
    (tmp_path / "trunc.zip").write_bytes(raw[: len(raw) // 2])
    meta = json.loads(entries["corridorsb3.json"])
    meta["obs_layout"]["version"] = 0
    with zipfile.ZipFile(tmp_path / "old.zip", "w") as zf:
        for n, b in entries.items():
            zf.writestr(n, json.dumps(meta) if n == "corridorsb3.json" else b)
    (tmp_path / "text.zip").write_text("not a zip")
    expect = {"nojson.zip": "no corridorsb3.json entry", "trunc.zip": "truncated",
              "old.zip": f"layout version 0, this corridorsb3 builds versions 1, 2, 3 (the newest is {OBS_LAYOUT_VERSION})", "text.zip": "cannot read model", "missing.zip": "does not exist"}
    for name, needle in expect.items():
        assert needle in _one_line_exit_2(_cli("eval", "--model", name, "--no-progress", cwd=tmp_path)), name


def test_eval_usage_errors(model_zip, tmp_path):
    m = str(model_zip)
    assert "must be > 0" in _one_line_exit_2(_cli("eval", "--model", m, "--agents", "0", cwd=tmp_path))
    assert "must be > 0" in _one_line_exit_2(_cli("eval", "--model", m, "--episodes", "0", cwd=tmp_path))
    (tmp_path / "afile").write_text("")
    assert "cannot be created" in _one_line_exit_2(_cli("eval", "--model", m, "--json", "afile/dir/x.json",
                                                        cwd=tmp_path))
    assert "--model is required" in _one_line_exit_2(_cli("eval", cwd=tmp_path))


def test_unwritable_output_folder(model_zip, tmp_path):
    import os

    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    try:
        if os.access(ro, os.W_OK):
            pytest.skip("running as root: folder permissions do not stop writes")
        line = _one_line_exit_2(_cli("eval", "--model", str(model_zip), "--json", "ro/x.json", cwd=tmp_path))
        assert "not writable" in line and not (ro / "x.json").exists()
    finally:
        ro.chmod(0o700)


def test_plot_png_and_gif(model_zip, tmp_path):
    r = _cli("plot", "--model", str(model_zip), "--agents", "3", "--out", "t.png", "--gif", "t.gif",
             cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "t.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (tmp_path / "t.gif").read_bytes()[:6] in (b"GIF89a", b"GIF87a")
    assert "must be a .png" in _one_line_exit_2(_cli("plot", "--model", str(model_zip), "--out", "t.jpg",
                                                     cwd=tmp_path))
    (tmp_path / "afile").write_text("")
    assert "cannot be created" in _one_line_exit_2(_cli("plot", "--model", str(model_zip), "--out", "afile/t.png",
                                                        cwd=tmp_path))


def test_memory_stays_flat_over_100_episodes():
    env = make_env("single", n_agents=3)
    ctrl = ScriptedController(env.config, env.obs_layout)
    marks = []
    tracemalloc.start()
    try:
        run_episodes(ctrl, "single", 3, 100, seed=0, batch_envs=10,
                     on_batch=lambda k: marks.append(tracemalloc.get_traced_memory()[0]))
    finally:
        tracemalloc.stop()
    # Recorded trajectories grow by about 150 kB per batch of 10 episodes; anything else must not grow.
    per_batch = 10 * 151 * 3 * (2 * 8 + 8 + 8 + 1)
    assert marks[-1] - marks[1] < 8 * per_batch * 1.5 + 2e6, marks
