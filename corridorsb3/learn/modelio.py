"""Saving and safely loading model zips.

A saved model is a normal stable-baselines3 zip plus one JSON entry, ``corridorsb3.json``, with everything
needed to rebuild the policy from this package's own classes. :func:`load_policy` never unpickles: SB3's
``data`` entry is cloudpickle (``PPO.load`` on an untrusted zip runs arbitrary code), so it is not read at all;
the weights are read with ``torch.load(weights_only=True)``.
"""

from __future__ import annotations

import io
import json
import re
import lzma
import os
import zipfile
import zlib
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable

if TYPE_CHECKING:
    from ..sim.scenario import Scenario

from ..sim.config import MAX_NODES
from ..fileio import atomic_path
from ..sim.observation import LAYOUT_NODE_FEATURES, OBS_LAYOUT_VERSION, ObservationLayout

META_ENTRY = "corridorsb3.json"
META_FORMAT = 1

#: Caps on what a model zip may declare, far above any real model (a shipped one has a 30 KB JSON entry and
#: 80 KB of weights). Checked before anything is read or built.
MAX_META_BYTES = 1 << 20            # corridorsb3.json
MAX_WEIGHTS_BYTES = 64 << 20        # policy.pth (and policy.optimizer.pth on --resume)
MAX_ENTRIES = 64
MAX_LAYER_WIDTH = 4096
MAX_LAYERS = 8
MAX_EMBED_DIM = 1024
MAX_HEADS = 64
MAX_PARAMETERS = 10_000_000

POLICY_KWARGS_KEYS = {"graph": ("embed_dim", "n_heads", "net_arch", "log_std_init", "critic"),
                      "mlp": ("net_arch", "log_std_init")}


class ModelFileError(ValueError):
    """A model zip that cannot be used; the message is one line."""


def _int_in(value: Any, lo: int, hi: int, what: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not lo <= value <= hi:
        raise ValueError(f"{what} must be an integer in {lo}..{hi}, got {value!r}")
    return value


def check_policy_kwargs(policy: Any, pk: Any) -> dict[str, Any]:
    """Validated ``policy_kwargs`` of a training YAML or a model zip (unknown keys, types and sizes).

    :raises ValueError: one line, naming the key.
    """
    if policy not in POLICY_KWARGS_KEYS:
        raise ValueError(f"policy must be one of {', '.join(POLICY_KWARGS_KEYS)}, got {policy!r}")
    pk = {} if pk is None else pk
    if not isinstance(pk, dict):
        raise ValueError(f"policy_kwargs must be a mapping, got {pk!r}")
    unknown = sorted(set(pk) - set(POLICY_KWARGS_KEYS[policy]))
    if unknown:
        raise ValueError(f"unknown policy_kwargs key(s) {', '.join(map(str, unknown))} for policy {policy!r}; "
                         f"valid: {', '.join(POLICY_KWARGS_KEYS[policy])}")
    net_arch = pk.get("net_arch", {"pi": [64], "vf": [64]})
    arms = net_arch if isinstance(net_arch, dict) else {"shared": net_arch}
    if isinstance(net_arch, dict) and (set(net_arch) - {"pi", "vf"} or not net_arch):
        raise ValueError(f"policy_kwargs.net_arch takes the keys pi and vf, got {sorted(map(str, net_arch))}")
    for name, layers in arms.items():
        if not isinstance(layers, list) or len(layers) > MAX_LAYERS:
            raise ValueError(f"policy_kwargs.net_arch {name} must be a list of at most {MAX_LAYERS} layer sizes, "
                             f"got {layers!r}")
        for width in layers:
            _int_in(width, 1, MAX_LAYER_WIDTH, f"policy_kwargs.net_arch {name} layer size")
    if "log_std_init" in pk:
        v = pk["log_std_init"]
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not -20.0 <= v <= 5.0:
            raise ValueError(f"policy_kwargs.log_std_init must be a number in [-20, 5], got {v!r}")
    if policy == "graph":
        d = _int_in(pk.get("embed_dim", 32), 1, MAX_EMBED_DIM, "policy_kwargs.embed_dim")
        h = _int_in(pk.get("n_heads", 2), 1, MAX_HEADS, "policy_kwargs.n_heads")
        if d % h:
            raise ValueError(f"policy_kwargs.n_heads ({h}) must divide embed_dim ({d})")
        if pk.get("critic", "local") not in CRITICS:
            raise ValueError(f"policy_kwargs.critic must be one of {', '.join(CRITICS)}, got {pk.get('critic')!r}")
    return pk


#: ``policy_kwargs.critic`` of the graph policy: ``local`` (the value function sees what the actor sees, through the
#: actor's own features extractor), ``separate`` (it sees the same, through an extractor of its own, so the value
#: loss never moves the actor: PPO's clip bounds only the policy loss's changes to it) or ``central``
#: (:class:`~corridorsb3.learn.features.CentralCriticPolicy`: its own extractor, which also sees every aircraft of
#: the episode).
CRITICS = ("local", "separate", "central")


def critic_slots(meta: dict[str, Any]) -> int:
    """Slots of the critic block the policy described by ``meta`` was trained with (0: a local critic)."""
    if meta.get("policy", "graph") != "graph" or (meta.get("policy_kwargs") or {}).get("critic") != "central":
        return 0
    return _int_in(meta.get("critic_slots"), 1, 100, "critic_slots of a central critic")


def layout_of(meta: dict[str, Any]) -> ObservationLayout:
    """The observation layout the policy described by ``meta`` reads."""
    lay = meta["obs_layout"]
    return ObservationLayout(max_nodes=int(lay["max_nodes"]), version=int(lay.get("version", OBS_LAYOUT_VERSION)))


def older_layout(meta: dict[str, Any]) -> bool:
    """Whether the policy reads an older observation layout than the one this package builds (it flies through
    :class:`~corridorsb3.learn.features.OlderLayoutPolicy`; it cannot be trained further)."""
    return layout_of(meta).version != OBS_LAYOUT_VERSION


def policy_class(meta: dict[str, Any]):
    """The SB3 policy class of the policy ``meta`` describes."""
    from stable_baselines3.common.policies import ActorCriticPolicy

    if critic_slots(meta):
        if older_layout(meta):
            raise ModelFileError("a centralised critic on an older observation layout is not a model this "
                                 "corridorsb3 ever trained")
        from .features import CentralCriticPolicy

        return CentralCriticPolicy
    if older_layout(meta):
        from .features import OlderLayoutPolicy

        return OlderLayoutPolicy
    return ActorCriticPolicy


def policy_kwargs(meta: dict[str, Any]) -> dict[str, Any]:
    """SB3 ``policy_kwargs`` for the policy described by ``meta`` (``policy`` and ``policy_kwargs``)."""
    policy = meta.get("policy", "graph")
    try:
        pk = dict(check_policy_kwargs(policy, meta.get("policy_kwargs")))
    except ValueError as exc:
        raise ModelFileError(str(exc)) from None
    net_arch = pk.pop("net_arch", {"pi": [64], "vf": [64]})
    common = {"log_std_init": float(pk["log_std_init"])} if "log_std_init" in pk else {}
    if policy == "graph":
        from .features import GraphAttentionExtractor

        try:
            slots = critic_slots(meta)
        except ValueError as exc:
            raise ModelFileError(str(exc)) from None
        common.update(features_extractor_class=GraphAttentionExtractor, features_extractor_kwargs={
            "max_nodes": int(meta["obs_layout"]["max_nodes"]), "embed_dim": int(pk.get("embed_dim", 32)),
            "n_heads": int(pk.get("n_heads", 2)), "critic_slots": slots})
        if pk.get("critic") == "separate":
            common["share_features_extractor"] = False
    if older_layout(meta):
        layout = layout_of(meta)
        if policy == "graph":
            common["features_extractor_kwargs"]["layout_version"] = layout.version
        common["built_columns"] = layout.columns_in(ObservationLayout(max_nodes=layout.max_nodes))
    return {**common, "net_arch": net_arch}


def save_model(model, path: str | os.PathLike, meta: dict[str, Any]) -> None:
    """Save ``model`` with ``meta`` as its JSON entry, atomically: a temp file in the same folder, then rename."""
    with atomic_path(path, suffix=".zip") as tmp:
        model.save(tmp)
        with zipfile.ZipFile(tmp, "a") as zf:
            zf.writestr(META_ENTRY, json.dumps(meta, indent=2, sort_keys=True))


def read_entry(zf: zipfile.ZipFile, path: Path, entry: str, cap: int) -> bytes:
    """The bytes of one zip entry, refused before reading if it declares more than ``cap`` bytes, is
    encrypted or uses an unknown compression; its CRC is checked as it is read.

    :raises ModelFileError: one line; ``KeyError`` passes through for a missing entry.
    """
    info = zf.getinfo(entry)
    if info.flag_bits & 0x1:
        raise ModelFileError(f"{path}: entry {entry} is encrypted; model zips are never encrypted")
    if info.compress_type not in (zipfile.ZIP_STORED, zipfile.ZIP_DEFLATED, zipfile.ZIP_BZIP2, zipfile.ZIP_LZMA):
        raise ModelFileError(f"{path}: entry {entry} uses an unknown compression method ({info.compress_type})")
    if info.file_size > cap:
        raise ModelFileError(f"{path}: entry {entry} declares {info.file_size:,} bytes, over the cap of {cap:,}")
    try:
        with zf.open(info) as fh:
            data = fh.read(cap + 1)
    except (zipfile.BadZipFile, zlib.error, EOFError, OSError, NotImplementedError, RuntimeError, ValueError,
            lzma.LZMAError) as exc:
        raise ModelFileError(f"{path}: entry {entry} is corrupt ({type(exc).__name__}: "
                             f"{_first_line(exc)})") from None
    if len(data) > cap:
        raise ModelFileError(f"{path}: entry {entry} inflates past the cap of {cap:,} bytes")
    return data


def _first_line(exc: BaseException) -> str:
    text = str(exc).strip()
    return text.splitlines()[0][:200] if text else type(exc).__name__


#: Keys every corridorsb3.json must hold, with their types.
_META_KEYS = {"format": int, "scenario": str, "obs_layout": dict, "policy": str}


def check_meta(meta: Any, path: Path) -> dict[str, Any]:
    """A model zip's JSON entry, validated: types, sizes and the policy it describes.

    :raises ModelFileError: one line, naming what is wrong.
    """
    if not isinstance(meta, dict):
        raise ModelFileError(f"{path}: {META_ENTRY} must hold a JSON object, got {type(meta).__name__}")
    missing = [k for k in _META_KEYS if k not in meta]
    if missing:
        raise ModelFileError(f"{path}: {META_ENTRY} lacks {', '.join(missing)}")
    if meta.get("format") != META_FORMAT:
        raise ModelFileError(f"{path}: unsupported corridorsb3 model format {meta.get('format')!r}")
    for key, kind in _META_KEYS.items():
        if not isinstance(meta[key], kind):
            raise ModelFileError(f"{path}: {META_ENTRY} field {key} must be a {kind.__name__}")
    lay = meta["obs_layout"]
    version = lay.get("version")
    if isinstance(version, bool) or version not in LAYOUT_NODE_FEATURES:
        raise ModelFileError(f"{path} was trained on observation layout version {version}, this corridorsb3 builds "
                             f"versions {', '.join(map(str, LAYOUT_NODE_FEATURES))} (it uses {OBS_LAYOUT_VERSION})")
    k = lay.get("max_nodes")
    if isinstance(k, bool) or not isinstance(k, int) or not 1 <= k <= MAX_NODES or \
            lay.get("size") != ObservationLayout(max_nodes=k, version=version).size:
        raise ModelFileError(f"{path}: observation layout {lay} does not match this corridorsb3 "
                             f"(max_nodes must be 1..{MAX_NODES})")
    clip = meta.get("obs_clip", 10.0)
    if isinstance(clip, bool) or not isinstance(clip, (int, float)) or not 0 < clip <= 1e6:
        raise ModelFileError(f"{path}: obs_clip must be a number in (0, 1e6], got {clip!r}")
    try:
        from ..envs.env import fleet_sizes

        n = meta.get("n_agents", 3)
        fleet_sizes(n, len(n) if isinstance(n, list) else 1)
        check_policy_kwargs(meta["policy"], meta.get("policy_kwargs"))
        critic_slots(meta)
        for key in ("env", "scenario_params", "hyperparams"):
            if not isinstance(meta.get(key) or {}, dict):
                raise ValueError(f"{key} must be a mapping")
        net = meta.get("network")
        if net is not None and not (isinstance(net, dict) and isinstance(net.get("sha256"), str)
                                    and isinstance(net.get("text"), str)):
            raise ValueError("network must be a mapping with the file's sha256 and text")
        from ..sim.config import EnvConfig, merge_config

        merge_config(EnvConfig(), meta.get("env") or {}).validate()
    except ValueError as exc:
        raise ModelFileError(f"{path}: {META_ENTRY}: {exc}") from None
    return meta


def read_meta(path: str | os.PathLike) -> dict[str, Any]:
    """The JSON entry of a model zip, checked (:func:`check_meta`), reading nothing else.

    :raises ModelFileError: missing or unreadable file, not a zip, no JSON entry, an entry over its cap,
        or a description this package cannot build.
    """
    path = Path(path)
    if not path.is_file():
        raise ModelFileError(f"model {path} does not exist or is not a file")
    try:
        with zipfile.ZipFile(path) as zf:
            if len(zf.infolist()) > MAX_ENTRIES:
                raise ModelFileError(f"{path} has {len(zf.infolist())} entries, over the cap of {MAX_ENTRIES}")
            if META_ENTRY not in zf.namelist():
                raise ModelFileError(f"{path} has no {META_ENTRY} entry: not a corridorsb3 model, or a truncated "
                                     "file (train one with `corridorsb3 train`)")
            raw = read_entry(zf, path, META_ENTRY, MAX_META_BYTES)
        meta = json.loads(raw)
    except ModelFileError:
        raise
    except (zipfile.BadZipFile, OSError, EOFError, ValueError, RecursionError, zipfile.LargeZipFile) as exc:
        raise ModelFileError(f"cannot read model {path}: {type(exc).__name__}: {_first_line(exc)}") from None
    return check_meta(meta, path)


def read_weights(path: str | os.PathLike, entry: str = "policy.pth") -> dict[str, Any]:
    """A weights entry as a ``{name: tensor}`` dict, read with ``torch.load(weights_only=True)`` under
    :data:`MAX_WEIGHTS_BYTES`; anything but plain finite float tensors is refused.

    :raises ModelFileError: one line.
    """
    import pickle

    import torch as th

    path = Path(path)
    try:
        with zipfile.ZipFile(path) as zf:
            raw = read_entry(zf, path, entry, MAX_WEIGHTS_BYTES)
    except KeyError:
        raise ModelFileError(f"{path} has no {entry} entry") from None
    except ModelFileError:
        raise
    except (zipfile.BadZipFile, OSError, EOFError) as exc:
        raise ModelFileError(f"cannot read {entry} of {path}: {type(exc).__name__}: {_first_line(exc)}") from None
    try:
        state = th.load(io.BytesIO(raw), map_location="cpu", weights_only=True)
    except pickle.UnpicklingError:
        raise ModelFileError(f"refused {entry} of {path}: it holds objects other than tensors, and this package "
                             "loads weights only, never pickled code") from None
    except Exception as exc:  # truncated or corrupt torch archive
        raise ModelFileError(f"cannot read weights {entry} of {path}: {type(exc).__name__}: "
                             f"{_first_line(exc)}") from None
    if entry != "policy.pth":
        return state
    if not isinstance(state, dict) or not all(isinstance(k, str) and isinstance(v, th.Tensor)
                                              for k, v in state.items()):
        raise ModelFileError(f"{path}: {entry} must hold a mapping of tensor names to tensors, "
                             f"got {type(state).__name__}")
    for name, t in state.items():
        if not t.is_floating_point() or not bool(th.isfinite(t).all()):
            raise ModelFileError(f"{path}: tensor {name} of {entry} is not finite floating point")
    return state


def check_weights_fit(path: Path, state: dict[str, Any], expected: dict[str, Any]) -> None:
    """Every tensor of ``expected`` (name -> tensor or shape) is in ``state`` with its shape, and nothing else.

    :raises ModelFileError: naming the tensor and both shapes.
    """
    for name, ref in expected.items():
        want = tuple(ref.shape)
        if name not in state:
            raise ModelFileError(f"{path}: the weights lack tensor {name} (shape {want}) of the described policy")
        got = tuple(state[name].shape)
        if got != want:
            raise ModelFileError(f"{path}: tensor {name} has shape {got}, the described policy needs {want}")
    extra = sorted(set(state) - set(expected))
    if extra:
        raise ModelFileError(f"{path}: the weights hold tensor {extra[0]}, which the described policy lacks")


def _policy_spaces(meta: dict[str, Any]):
    from ..envs.spaces import action_box, observation_box
    from ..sim.state import CriticLayout

    clip = float(meta.get("obs_clip", 10.0))
    slots = critic_slots(meta)
    size = int(meta["obs_layout"]["size"]) + (CriticLayout(slots).size if slots else 0)
    return observation_box(size, clip), action_box()


def described_shapes(meta: dict[str, Any]) -> dict[str, Any]:
    """The tensors (name -> shape holder) of the policy ``meta`` describes, built on torch's ``meta`` device:
    no memory is allocated, so a hostile description costs nothing.

    :raises ModelFileError: over :data:`MAX_PARAMETERS` parameters.
    """
    import torch as th

    obs_space, act_space = _policy_spaces(meta)
    cls = policy_class(meta)
    with th.device("meta"):
        ghost = cls(obs_space, act_space, lr_schedule=lambda _: 0.0, **policy_kwargs(meta))
    shapes = ghost.state_dict()
    n = sum(t.numel() for t in shapes.values())
    if n > MAX_PARAMETERS:
        raise ModelFileError(f"the described policy has {n:,} parameters, over the cap of {MAX_PARAMETERS:,}")
    return shapes


#: The attention's tensors moved into their own module (``EgoAttention``) with layout version 2; a zip of layout 1
#: names them directly under its features extractor. The computation is the same.
_LAYOUT1_ATTENTION = re.compile(r"^(\w*features_extractor)\.(query|key_value|null_kv|out)(\.|$)")


def _renamed_for_today(meta: dict[str, Any], state: dict[str, Any]) -> dict[str, Any]:
    if layout_of(meta).version != 1:
        return state
    return {_LAYOUT1_ATTENTION.sub(r"\1.attention.\2\3", k): v for k, v in state.items()}


def load_policy(path: str | os.PathLike):
    """The policy of a model zip, built from this package's classes; returns ``(policy, meta)``.

    Only ``corridorsb3.json`` and ``policy.pth`` (``weights_only``) are read, each under its size cap; the
    weights' shapes are checked against the described architecture before it is built.
    """
    path = Path(path)
    meta = read_meta(path)
    state = _renamed_for_today(meta, read_weights(path, "policy.pth"))
    check_weights_fit(path, state, described_shapes(meta))
    obs_space, act_space = _policy_spaces(meta)
    policy = policy_class(meta)(obs_space, act_space, lr_schedule=lambda _: 0.0, **policy_kwargs(meta))
    policy.load_state_dict(state)
    policy.set_training_mode(False)
    return policy, meta


def model_env_kwargs(meta: dict[str, Any], scenario: str | type[Scenario] | None = None,
                     note: Callable[[str], None] | None = None) -> dict[str, Any]:
    """The environment settings a model flies with: its ``env`` overrides (its aircraft limits among them) and,
    on its own scenario, its ``scenario_params``; the keyword arguments of :func:`corridorsb3.make_env`.

    :param scenario: where it will fly (default: its own scenario). On another scenario, the model's
        ``scenario_params`` (which belong to its own) are not applied, and ``note`` is told so.
    """
    from ..sim.registry import scenario_name

    kwargs = dict(meta.get("env") or {})
    params = meta.get("scenario_params") or {}
    scenario = None if scenario is None else scenario_name(scenario)
    if scenario in (None, meta["scenario"]):
        if meta.get("generator"):
            from ..sim.generator import GENERATOR_VERSION

            params = {**meta["generator"]["params"], **params}  # a random-network model: the distribution it drew
            if meta["generator"].get("version") != GENERATOR_VERSION and note is not None:
                note(f"the model drew its networks with generator version {meta['generator'].get('version')}; this "
                     f"corridorsb3 draws version {GENERATOR_VERSION}: the same parameters and seeds give other "
                     "networks")
        if params:
            kwargs["scenario_params"] = dict(params)  # the geometry the model was trained on
            if params.get("layouts") and note is not None:
                note(f"the model's random networks mix in the layouts {params['layouts']} (as it trained), each "
                     f"episode of them {params.get('layout_episode_s', 150.0):g} s long")
    elif params and note is not None:
        note(f"the model's scenario_params {params} belong to {meta['scenario']!r}, not applied to {scenario!r}")
    return kwargs


def env_config_of(env_kwargs: dict[str, Any]):
    """The :class:`~corridorsb3.sim.config.EnvConfig` of ``env_kwargs`` (:func:`model_env_kwargs`), without its
    scenario: its aircraft, metering, spawn, ..."""
    from ..sim.config import EnvConfig, merge_config

    return merge_config(EnvConfig(), {k: v for k, v in env_kwargs.items() if k != "scenario_params"})


def setting_of_kwargs(env_kwargs: dict[str, Any], scenario: str | type[Scenario] | None = None) -> str:
    """The setting (``paper``, ``authors-code`` or ``custom``) that ``env_kwargs`` fly
    (:func:`corridorsb3.sim.config.setting_of`); on ``scenario``, ``custom`` as well where the scenario does not
    follow it (:func:`setting_exception`)."""
    from ..sim.config import setting_of

    name = setting_of(env_config_of(env_kwargs))
    return "custom" if name != "custom" and scenario and setting_exception(scenario, env_kwargs) else name


def setting_exception(scenario: str | type[Scenario], env_kwargs: dict[str, Any]) -> str | None:
    """Why ``scenario`` does not fly the setting of ``env_kwargs`` as named, or ``None``: a network file's goals
    with their own metering intervals, a plugin with its own ``spawn()``."""
    from ..envs.env import resolve
    from ..sim.network_scenario import NetworkScenario
    from ..sim.scenario import Scenario

    scn, _ = resolve(scenario, env_kwargs.get("scenario_params"),
                     **{k: v for k, v in env_kwargs.items() if k != "scenario_params"})
    own = [g.metering_interval_s for g in scn.layout().goals if g.metering_interval_s is not None]
    if own:
        return f"its goals keep their own metering ({', '.join(f'{v:g} s' for v in own)})"
    if type(scn).spawn not in (Scenario.spawn, NetworkScenario.spawn):
        return "its own spawn"
    return None


def aircraft_preset_of(env_kwargs: dict[str, Any]) -> str:
    """The preset name (``paper``, ``authors-code`` or ``custom``) of the limits that ``env_kwargs`` fly (a
    ``setting`` among them included)."""
    return env_config_of(env_kwargs).aircraft.preset


def network_record(scenario: str | type[Scenario]) -> dict[str, str] | None:
    """What a model records of a network file it is trained on (its content and sha256), or ``None`` for a
    plugin scenario."""
    from ..sim.registry import load_class

    net = getattr(load_class(scenario), "network", None)
    return None if net is None else {"name": net.name, "sha256": net.sha256, "text": net.text}


def network_note(meta: dict[str, Any], scenario: str | type[Scenario]) -> str | None:
    """One line when a model trained on a network file flies another file (or a plugin), else ``None``."""
    from ..sim.registry import scenario_name

    trained = meta.get("network")
    if trained is None:
        return None
    flown = network_record(scenario)
    scenario = scenario_name(scenario)
    if flown is None:
        return (f"the model was trained on network {meta['scenario']} (sha256 {trained['sha256'][:12]}), flown here "
                f"on scenario {scenario!r}")
    if flown["sha256"] != trained["sha256"]:
        return (f"the model was trained on network {meta['scenario']} (sha256 {trained['sha256'][:12]}), flown here "
                f"on {scenario} (sha256 {flown['sha256'][:12]}), a different file")
    return None
