"""Saving and safely loading model zips.

A saved model is a normal stable-baselines3 zip plus one JSON entry, ``corridorsb3.json``, with everything
needed to rebuild the policy from this package's own classes. :func:`load_policy` never unpickles: SB3's
``data`` entry is cloudpickle (``PPO.load`` on an untrusted zip runs arbitrary code), so it is not read at all;
the weights are read with ``torch.load(weights_only=True)``.
"""

from __future__ import annotations

import io
import json
import os
import zipfile
from pathlib import Path
from typing import Any

from .fileio import atomic_path
from .observation import OBS_LAYOUT_VERSION, ObservationLayout

META_ENTRY = "corridorsb3.json"
META_FORMAT = 1


class ModelFileError(ValueError):
    """A model zip that cannot be used; the message is one line."""


def policy_kwargs(meta: dict[str, Any]) -> dict[str, Any]:
    """SB3 ``policy_kwargs`` for the policy described by ``meta`` (``policy`` and ``policy_kwargs``)."""
    pk = dict(meta.get("policy_kwargs") or {})
    net_arch = pk.pop("net_arch", {"pi": [64], "vf": [64]})
    common = {"log_std_init": float(pk["log_std_init"])} if "log_std_init" in pk else {}
    if meta.get("policy", "graph") == "graph":
        from .features import GraphAttentionExtractor

        return {**common,
            "features_extractor_class": GraphAttentionExtractor,
            "features_extractor_kwargs": {"max_nodes": int(meta["obs_layout"]["max_nodes"]),
                                          "embed_dim": int(pk.get("embed_dim", 32)),
                                          "n_heads": int(pk.get("n_heads", 2))},
            "net_arch": net_arch,
        }
    if meta.get("policy") == "mlp":
        return {**common, "net_arch": net_arch}
    raise ModelFileError(f"unknown policy type {meta.get('policy')!r}")


def save_model(model, path: str | os.PathLike, meta: dict[str, Any]) -> None:
    """Save ``model`` with ``meta`` as its JSON entry, atomically: a temp file in the same folder, then rename."""
    with atomic_path(path, suffix=".zip") as tmp:
        model.save(tmp)
        with zipfile.ZipFile(tmp, "a") as zf:
            zf.writestr(META_ENTRY, json.dumps(meta, indent=2, sort_keys=True))


def read_meta(path: str | os.PathLike) -> dict[str, Any]:
    """The JSON entry of a model zip, checked.

    :raises ModelFileError: missing or unreadable file, not a zip, no JSON entry, or another observation layout.
    """
    path = Path(path)
    if not path.is_file():
        raise ModelFileError(f"model {path} does not exist or is not a file")
    try:
        with zipfile.ZipFile(path) as zf:
            if META_ENTRY not in zf.namelist():
                raise ModelFileError(f"{path} has no {META_ENTRY} entry: not a corridorsb3 model, or a truncated "
                                     "file (train one with `corridorsb3 train`)")
            bad = zf.testzip()
            if bad is not None:
                raise ModelFileError(f"{path} is corrupt: entry {bad} fails its CRC check")
            meta = json.loads(zf.read(META_ENTRY))
    except ModelFileError:
        raise
    except (zipfile.BadZipFile, OSError, EOFError, json.JSONDecodeError, zipfile.LargeZipFile) as exc:
        raise ModelFileError(f"cannot read model {path}: {type(exc).__name__}: {exc}") from None
    if not isinstance(meta, dict) or meta.get("format") != META_FORMAT:
        raise ModelFileError(f"{path}: unsupported corridorsb3 model format {meta.get('format')!r}")
    lay = meta.get("obs_layout") or {}
    if lay.get("version") != OBS_LAYOUT_VERSION:
        raise ModelFileError(f"{path} was trained on observation layout version {lay.get('version')}, "
                             f"this corridorsb3 uses version {OBS_LAYOUT_VERSION}")
    k = lay.get("max_nodes")
    if not isinstance(k, int) or k < 1 or lay.get("size") != ObservationLayout(max_nodes=k).size:
        raise ModelFileError(f"{path}: observation layout {lay} does not match this corridorsb3")
    return meta


def _read_state_dict(path: Path, entry: str):
    import torch as th

    try:
        with zipfile.ZipFile(path) as zf:
            raw = zf.read(entry)
        return th.load(io.BytesIO(raw), map_location="cpu", weights_only=True)
    except KeyError:
        raise ModelFileError(f"{path} has no {entry} entry") from None
    except Exception as exc:  # a truncated or corrupt entry: report it in one line
        raise ModelFileError(f"cannot read weights {entry} of {path}: {type(exc).__name__}: {exc}") from None


def load_policy(path: str | os.PathLike):
    """The policy of a model zip, built from this package's classes; returns ``(policy, meta)``.

    Only ``corridorsb3.json`` and ``policy.pth`` (``weights_only``) are read.
    """
    import gymnasium
    import numpy as np
    from stable_baselines3.common.policies import ActorCriticPolicy

    path = Path(path)
    meta = read_meta(path)
    lay = meta["obs_layout"]
    clip = float(meta.get("obs_clip", 10.0))
    obs_space = gymnasium.spaces.Box(-clip, clip, shape=(int(lay["size"]),), dtype=np.float32)
    act_space = gymnasium.spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
    policy = ActorCriticPolicy(obs_space, act_space, lr_schedule=lambda _: 0.0, **policy_kwargs(meta))
    state = _read_state_dict(path, "policy.pth")
    try:
        policy.load_state_dict(state)
    except RuntimeError as exc:
        first = str(exc).strip().splitlines()[0]
        raise ModelFileError(f"{path}: weights do not fit the described policy: {first}") from None
    policy.set_training_mode(False)
    return policy, meta
