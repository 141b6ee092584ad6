"""Hostile model zips, configs and env inputs: bounded, validated up front, one line and exit 2, nothing lost."""

import io
import json
import os
import struct
import subprocess
import sys
import time
import zipfile
from pathlib import Path

import numpy as np
import pytest
import torch as th
import yaml

from corridorsb3 import make_env
from conftest import one_line_exit_2 as _refused, run_cli_here as _cli

pytestmark = pytest.mark.slow  # trains models or runs the CLI in fresh processes

ROOT = Path(__file__).resolve().parents[2]
SHIPPED = ROOT / "models" / "authors-code" / "single.zip"   # layout 2 with a centralised critic




def _rewrite(src: Path, dst: Path, replace: dict | None = None, drop=(), compress=zipfile.ZIP_DEFLATED):
    """A copy of zip ``src`` with some entries replaced (bytes) or dropped."""
    replace = replace or {}
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w", compress) as zout:
        for info in zin.infolist():
            if info.filename in drop:
                continue
            zout.writestr(info.filename, replace.get(info.filename, zin.read(info.filename)))
        for name, data in replace.items():
            if name not in zin.namelist():
                zout.writestr(name, data)
    return dst


def _meta():
    with zipfile.ZipFile(SHIPPED) as zf:
        return json.loads(zf.read("corridorsb3.json"))


def _with_meta(tmp_path, name, **changes):
    meta = _meta()
    for key, value in changes.items():
        node = meta
        *path, last = key.split("__")
        for p in path:
            node = node.setdefault(p, {})
        node[last] = value
    return _rewrite(SHIPPED, tmp_path / name, {"corridorsb3.json": json.dumps(meta).encode()})


def _patch_headers(path: Path, entry: str, flag_or: int = 0, method: int | None = None) -> None:
    """Set bits in the general-purpose flag, or the compression method, of ``entry`` in both its local and
    its central directory header (zipfile cannot write such files itself)."""
    data = bytearray(path.read_bytes())
    name = entry.encode()
    for sig, flag_at, method_at, name_len_at, name_at in ((b"PK\x03\x04", 6, 8, 26, 30),
                                                           (b"PK\x01\x02", 8, 10, 28, 46)):
        start = 0
        while (i := data.find(sig, start)) >= 0:
            n = struct.unpack_from("<H", data, i + name_len_at)[0]
            if data[i + name_at:i + name_at + n] == name:
                flag = struct.unpack_from("<H", data, i + flag_at)[0]
                struct.pack_into("<H", data, i + flag_at, flag | flag_or)
                if method is not None:
                    struct.pack_into("<H", data, i + method_at, method)
            start = i + 4
    path.write_bytes(bytes(data))


# --- 1. bounded resources -------------------------------------------------------------------------------------
def test_oversized_entries_are_refused_before_reading(tmp_path):
    bomb = _rewrite(SHIPPED, tmp_path / "bomb.zip", {"policy.pth": b"\0" * (80 << 20)})   # 80 MB, 80 KB zipped
    assert bomb.stat().st_size < 1 << 20
    start = time.perf_counter()
    _refused(_cli("eval", "--model", str(bomb), "--episodes", "1", "--no-progress", cwd=tmp_path),
             "policy.pth", "over the cap")
    assert time.perf_counter() - start < 30
    padded = _with_meta(tmp_path, "padded.zip", padding="x" * (2 << 20))
    _refused(_cli("eval", "--model", str(padded), "--episodes", "1", cwd=tmp_path), "corridorsb3.json",
             "over the cap")


@pytest.mark.parametrize("change, words", [
    ({"policy_kwargs__net_arch": {"pi": [64, 20000, 20000], "vf": [64]}}, ["layer size", "4096"]),
    ({"policy_kwargs__net_arch": {"pi": [4096] * 8, "vf": [64]}}, ["parameters", "over the cap"]),
    ({"obs_layout__max_nodes": 50_000_000}, ["max_nodes"]),
    ({"env__episode_s": 1e5}, ["episode_s"]),
    ({"env__dt_s": 1e-4}, ["dt_s"]),
    ({"policy_kwargs__n_heads": 0}, ["n_heads"]),
    ({"policy_kwargs__embed_dim": 4000}, ["embed_dim"]),
    ({"policy_kwargs__net_arch": {"pi": [-3], "vf": [64]}}, ["layer size"]),
    ({"policy_kwargs__embed_dims": 16}, ["unknown hyperparameter", "policy_kwargs.embed_dims"]),
    ({"env__n_agents": 5}, ["unknown EnvConfig option", "n_agents"]),
    ({"n_agents": 10_000}, ["n_agents"]),
    ({"obs_clip": float("inf")}, ["obs_clip"]),
])
def test_a_tampered_description_is_refused_in_seconds(tmp_path, change, words):
    zipped = _with_meta(tmp_path, "m.zip", **change)
    start = time.perf_counter()
    _refused(_cli("eval", "--model", str(zipped), "--episodes", "1", "--no-progress", cwd=tmp_path), *words)
    assert time.perf_counter() - start < 30


def test_weights_of_another_shape_name_the_tensor(tmp_path):
    zipped = _with_meta(tmp_path, "m.zip", policy_kwargs__embed_dim=16)   # the weights are 32 wide
    line = _refused(_cli("eval", "--model", str(zipped), "--episodes", "1", cwd=tmp_path), "tensor", "shape")
    assert "ego_net.0.weight has shape (32, 26)" in line and "needs (16, 26)" in line and "tensor(" not in line


@pytest.mark.parametrize("change", [{"policy_kwargs__net_arch": {"pi": [4096] * 8, "vf": [4096] * 8}},
                                    {"obs_layout__max_nodes": 50_000_000}])
def test_a_hostile_description_is_refused_under_the_memory_bound(tmp_path, change):
    # 268M parameters (1 GB of float32 weights, more with their gradients' buffers) or 50M graph nodes: refused
    # from the description alone, so the CLI child that reads it peaks far below what building it would take.
    zipped = _with_meta(tmp_path, "m.zip", **change)
    with open(tmp_path / "err", "w") as err:
        proc = subprocess.Popen([sys.executable, "-m", "corridorsb3.cli", "eval", "--model", str(zipped),
                                 "--episodes", "1", "--no-progress"], cwd=tmp_path, stdout=subprocess.DEVNULL,
                                stderr=err)
        _, status, usage = os.wait4(proc.pid, 0)
    proc.returncode = os.waitstatus_to_exitcode(status)
    assert proc.returncode == 2, (tmp_path / "err").read_text()
    assert usage.ru_maxrss < 1024 * 1024, usage.ru_maxrss   # kB: under 1 GB


# --- 2. malformed zips and entries ----------------------------------------------------------------------------
def test_corrupt_unknown_and_encrypted_entries(tmp_path):
    raw = bytearray(SHIPPED.read_bytes())
    with zipfile.ZipFile(SHIPPED) as zf:
        info = zf.getinfo("policy.pth")
    at = info.header_offset + 30 + len(info.filename) + len(info.extra) + 200
    raw[at:at + 64] = bytes(64)                                                      # a corrupt deflate stream
    (tmp_path / "corrupt.zip").write_bytes(bytes(raw))
    _refused(_cli("eval", "--model", "corrupt.zip", "--episodes", "1", cwd=tmp_path), "policy.pth")
    for name, kw, word in (("method.zip", {"method": 99}, "compression"), ("locked.zip", {"flag_or": 1},
                                                                              "encrypted")):
        p = tmp_path / name
        p.write_bytes(SHIPPED.read_bytes())
        _patch_headers(p, "policy.pth", **kw)
        _refused(_cli("eval", "--model", name, "--episodes", "1", cwd=tmp_path), word)


@pytest.mark.parametrize("payload, words", [
    (b"[1, 2, 3]", ["JSON object"]),
    (b'"a string"', ["JSON object"]),
    (b'{"format": 1}', ["missing", "scenario"]),
    (b"{not json", ["cannot read"]),
])
def test_json_entries_that_are_not_a_description(tmp_path, payload, words):
    zipped = _rewrite(SHIPPED, tmp_path / "m.zip", {"corridorsb3.json": payload})
    _refused(_cli("eval", "--model", str(zipped), "--episodes", "1", cwd=tmp_path), *words)


def _torch_bytes(obj) -> bytes:
    buf = io.BytesIO()
    th.save(obj, buf)
    return buf.getvalue()


class _Payload:
    def __reduce__(self):
        return (os.system, ("touch pwned",))


@pytest.mark.parametrize("weights, words", [
    ([1, 2, 3], ["mapping of tensor names"]),
    ({"a": th.zeros(2)}, ["lack"]),
    (_Payload(), ["refused", "never pickled code"]),
])
def test_weights_that_are_not_plain_tensors(tmp_path, weights, words):
    zipped = _rewrite(SHIPPED, tmp_path / "m.zip", {"policy.pth": _torch_bytes(weights)})
    _refused(_cli("eval", "--model", str(zipped), "--episodes", "1", cwd=tmp_path), *words)
    assert not (tmp_path / "pwned").exists()


def test_non_finite_weights_are_refused(tmp_path):
    with zipfile.ZipFile(SHIPPED) as zf:
        state = th.load(io.BytesIO(zf.read("policy.pth")), weights_only=True)
    key = next(iter(state))
    state[key] = state[key] * float("nan")
    zipped = _rewrite(SHIPPED, tmp_path / "m.zip", {"policy.pth": _torch_bytes(state)})
    _refused(_cli("eval", "--model", str(zipped), "--episodes", "1", cwd=tmp_path), key, "not finite")


def test_resume_with_weights_of_another_shape(tmp_path):
    zipped = _with_meta(tmp_path, "m.zip", policy_kwargs__embed_dim=16, hyperparams__policy_kwargs__embed_dim=16)
    _refused(_cli("train", "--scenario", "single", "--resume", str(zipped), "--timesteps", "99999999",
                  "--out", "o.zip", cwd=tmp_path), "tensor", "shape")
    assert not (tmp_path / "o.zip").exists()


# --- 3 and 5. configs: types, ranges, NaN, aliases, all before anything runs ---------------------------------
@pytest.mark.parametrize("config, words", [
    ({"n_agents": 2.5}, ["n_agents"]),
    ({"batch_size": 0}, ["batch_size"]),
    ({"learning_rate": [1]}, ["learning_rate"]),
    ({"learning_rate": "lin_abc"}, ["learning_rate"]),
    ({"gamma": 5}, ["gamma"]),
    ({"gae_lambda": float("nan")}, ["gae_lambda"]),
    ({"eval_episodes": 0}, ["eval_episodes"]),
    ({"checkpoint_minutes": -1}, ["checkpoint_minutes"]),
    ({"n_envs": True}, ["n_envs"]),
    ({"policy_kwargs": {"embed_dims": 16}}, ["embed_dims"]),
    ({"policy_kwargs": {"net_arch": {"pi": [64], "qf": [64]}}}, ["net_arch"]),
    ({"env": {"reward": {"goal": float("inf")}}}, ["reward.goal"]),
    ({"env": {"n_agents": 5}}, ["n_agents"]),
    ({"scenario_params": {"length_m": float("nan")}}, ["length_m"]),
    ({"scenario_params": {"lenght_m": 1800}}, ["lenght_m"]),
    ({"batch_size": 1_000_000}, ["batch_size", "rollout"]),
])
def test_bad_training_configs_fail_before_training(tmp_path, config, words):
    (tmp_path / "c.yaml").write_text(yaml.safe_dump(config))
    start = time.perf_counter()
    _refused(_cli("train", "--scenario", "single", "--config", "c.yaml", "--out", "o.zip", cwd=tmp_path), *words)
    assert time.perf_counter() - start < 30
    assert not list(tmp_path.glob("o*.zip"))


def test_yaml_alias_expansion_is_bounded(tmp_path):
    lines = ["a0: &a0 [1, 1, 1, 1, 1, 1, 1, 1, 1, 1]"]
    for i in range(1, 9):
        lines.append(f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 10) + "]")
    lines.append("env: {reward: {goal: *a8}}")
    (tmp_path / "bomb.yaml").write_text("\n".join(lines) + "\n")
    assert (tmp_path / "bomb.yaml").stat().st_size < 1000
    _refused(_cli("train", "--scenario", "single", "--config", "bomb.yaml", "--out", "o.zip", cwd=tmp_path),
             "expands to more than")


@pytest.mark.parametrize("kwargs, words", [
    ({"scenario_params": {"length_m": float("nan")}}, "length_m"),
    ({"scenario_params": {"spawn_width_m": -5.0}}, "spawn"),
    ({"reward": {"goal": float("nan")}}, "reward.goal"),
    ({"dt_s": float("nan")}, "dt_s"),
    ({"episode_s": float("inf")}, "episode_s"),
    ({"aircraft": {"v_max_mps": float("inf")}}, "v_max_mps"),
    ({"observation": {"max_nodes": 8.5}}, "max_nodes"),
    ({"observation": {"heading_frame": 3}}, "heading_frame"),
    ({"reward": 5}, "reward"),
])
def test_make_env_refuses_nonsense_where_it_enters(kwargs, words):
    with pytest.raises(ValueError, match=words) as exc:
        make_env("single", **kwargs)
    assert "\n" not in str(exc.value)


# --- 4. actions -----------------------------------------------------------------------------------------------
def test_the_action_rule():
    env = make_env("single", n_agents=2)
    env.reset(seed=0)
    ok = np.zeros(2)
    for bad, word in (("ab", "real numbers"), ([True, False], "real numbers"), ([1j, 0], "real numbers"),
                      (["1", "2"], "real numbers"), ([0.0, np.nan], "non-finite"), ([0.0], "shape")):
        with pytest.raises(ValueError, match=word):
            env.step({"aircraft_0": bad, "aircraft_1": ok})
    with pytest.raises(ValueError, match="unknown agent"):
        env.step({"aircraft_0": ok, "aircraft_1": ok, "aircraft_7": ok})
    with pytest.raises(ValueError, match="no action for aircraft_1"):
        env.step({"aircraft_0": ok})
    assert env.step_count == 0                         # nothing above moved the episode on
    env.step({"aircraft_0": np.array([0, 1]), "aircraft_1": np.array([0.5, -0.5], np.float32)})  # ints, floats
    env.agents.remove("aircraft_1")                     # as if it had arrived: its action is ignored
    env.step({"aircraft_0": ok, "aircraft_1": ["anything"]})
    assert env.step_count == 2


# --- 4 and 6. evaluation: the model's geometry, all outputs or none, modes kept ------------------------------
def test_eval_applies_the_models_scenario_params(tmp_path):
    zipped = _with_meta(tmp_path, "m.zip", scenario_params={"length_m": 1800.0})
    r = _cli("eval", "--model", str(zipped), "--agents", "3", "--episodes", "2", "--no-progress",
             "--trajectories", "t", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "length_m" in r.stdout.splitlines()[0]
    with np.load(tmp_path / "t" / "single_3.npz") as z:
        assert z["corridors"][0, 0, 3] == 1800.0


def test_eval_outputs_are_all_or_nothing_and_keep_their_mode(tmp_path):
    r = _cli("eval", "--model", str(SHIPPED), "--agents", "3", "1000", "--episodes", "2", "--json", "o.json",
             "--trajectories", "t", cwd=tmp_path)
    _refused(r, "1000")
    assert not (tmp_path / "o.json").exists() and not (tmp_path / "t").exists()
    (tmp_path / "o.json").write_text("old")
    os.chmod(tmp_path / "o.json", 0o640)
    r = _cli("eval", "--model", str(SHIPPED), "--agents", "3", "--episodes", "2", "--json", "o.json", "--csv",
             "o.csv", "--trajectories", "t", "--no-progress", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert json.loads((tmp_path / "o.json").read_text())["rows"][0]["agents"] == 3
    assert (tmp_path / "o.json").stat().st_mode & 0o777 == 0o640
    assert (tmp_path / "o.csv").is_file() and (tmp_path / "t" / "single_3.npz").is_file()
    assert not [p for p in tmp_path.rglob(".*") if p.is_file()]          # no temp file left behind


# --- 5. a failing final save keeps the run --------------------------------------------------------------------
def test_a_failing_final_save_keeps_the_model(tmp_path, monkeypatch):
    import corridorsb3.learn.callbacks as callbacks
    import corridorsb3.learn.training as training
    from corridorsb3.learn.modelio import read_card
    from corridorsb3.learn.train_config import load_hyperparams

    real = callbacks.save_model

    def refuse_out(model, path, card):
        if Path(path) == tmp_path / "o.zip":
            raise PermissionError(13, "Permission denied")
        return real(model, path, card)

    monkeypatch.setattr(callbacks, "save_model", refuse_out)
    h = load_hyperparams("single")
    h.update(n_envs=2, n_steps=64, batch_size=128, n_epochs=1, eval_freq=10**9)
    with pytest.raises(ValueError, match="kept in") as exc:
        training.train("single", h, out=tmp_path / "o.zip", total_timesteps=300, progress=False,
                       log=lambda m: None)
    kept = Path(str(exc.value).rsplit("kept in ", 1)[1])
    assert kept == tmp_path / "o.ckpt.zip" and read_card(kept).timesteps >= 300


def test_reading_a_description_imports_no_torch():
    # The CLI checks a zip's description before it pays for torch: read_card must stay light.
    code = ("import sys\nfrom corridorsb3.learn.modelio import read_card\nread_card(sys.argv[1])\n"
            "print(sorted(m for m in ('torch', 'stable_baselines3', 'supersuit') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code, str(SHIPPED)], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0 and out.stdout.strip() == "[]", out.stdout + out.stderr
