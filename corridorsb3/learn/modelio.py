"""Saving and safely loading model zips.

A saved model is a normal stable-baselines3 zip plus one JSON entry, ``corridorsb3.json``: its
:class:`~corridorsb3.learn.card.ModelCard`, with everything needed to rebuild the policy from this package's own
classes. :func:`load_policy` never unpickles: SB3's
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
from typing import TYPE_CHECKING, Any, Callable, Mapping

if TYPE_CHECKING:
    from ..envs.spec import EnvSpec
    from ..sim.scenario import Scenario

from ..fileio import atomic_path
from .architecture import ARCHITECTURE_KEYS, Architecture
from .card import META_ENTRY, ModelCard, NetworkRecord

#: Caps on what a model zip may declare, far above any real model (a shipped one has a 30 KB JSON entry and
#: 80 KB of weights). Checked before anything is read or built.
MAX_META_BYTES = 1 << 20            # corridorsb3.json
MAX_WEIGHTS_BYTES = 64 << 20        # policy.pth (and policy.optimizer.pth on --resume)
MAX_ENTRIES = 64
MAX_PARAMETERS = 10_000_000


class ModelFileError(ValueError):
    """A model zip that cannot be used; the message is one line."""


def architecture_of(value: Architecture | Mapping[str, Any]) -> Architecture:
    """``value`` as an :class:`~corridorsb3.learn.architecture.Architecture`: one already (a
    :class:`~corridorsb3.learn.card.ModelCard` is one), or the JSON mapping of one (its keys are read, others left).

    :raises ModelFileError: one line naming the key.
    """
    if isinstance(value, Architecture):
        return value
    try:
        return Architecture.from_json({k: v for k, v in value.items() if k in ARCHITECTURE_KEYS})
    except ValueError as exc:
        raise ModelFileError(str(exc)) from None


def policy_class(architecture: Architecture | Mapping[str, Any]):
    """The SB3 policy class of the policy ``architecture`` describes."""
    from stable_baselines3.common.policies import ActorCriticPolicy

    arch = architecture_of(architecture)
    if arch.slots:
        if arch.older_layout:
            raise ModelFileError("a centralised critic on an older observation layout is not a model this "
                                 "corridorsb3 ever trained")
        from .features import CentralCriticPolicy

        return CentralCriticPolicy
    if arch.older_layout:
        from .features import OlderLayoutPolicy

        return OlderLayoutPolicy
    return ActorCriticPolicy


def policy_kwargs(architecture: Architecture | Mapping[str, Any]) -> dict[str, Any]:
    """SB3 ``policy_kwargs`` for the policy ``architecture`` describes."""
    import copy

    arch = architecture_of(architecture)
    pk = arch.policy_kwargs
    common: dict[str, Any] = {"log_std_init": float(pk.log_std_init)}
    if arch.policy == "graph":
        from .features import GraphAttentionExtractor

        common.update(features_extractor_class=GraphAttentionExtractor, features_extractor_kwargs={
            "max_nodes": arch.obs_layout.max_nodes, "embed_dim": pk.embed_dim, "n_heads": pk.n_heads,
            "critic_slots": arch.slots, "layout_version": arch.obs_layout.version})
        if pk.critic == "separate":
            common["share_features_extractor"] = False
    if arch.older_layout:
        layout = arch.obs_layout
        common["built_columns"] = layout.columns_in(layout.built)
    return {**common, "net_arch": copy.deepcopy(pk.net_arch)}


def save_model(model, path: str | os.PathLike, card: ModelCard) -> None:
    """Save ``model`` with ``card`` as its JSON entry, atomically: a temp file in the same folder, then rename."""
    with atomic_path(path, suffix=".zip") as tmp:
        model.save(tmp)
        with zipfile.ZipFile(tmp, "a") as zf:
            zf.writestr(META_ENTRY, json.dumps(card.to_json(), indent=2, sort_keys=True))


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


def parse_card(data: Any, path: Path) -> ModelCard:
    """The card of a zip's JSON entry ``data`` (:meth:`ModelCard.from_json`: types, sizes, the policy described).

    :raises ModelFileError: one line, naming what is wrong.
    """
    if not isinstance(data, dict):
        raise ModelFileError(f"{path}: {META_ENTRY} must hold a JSON object, got {type(data).__name__}")
    try:
        return ModelCard.from_json(data)
    except ValueError as exc:
        raise ModelFileError(f"{path}: {META_ENTRY}: {exc}") from None


def read_card(path: str | os.PathLike) -> ModelCard:
    """The card of a model zip (:func:`parse_card`), reading nothing else.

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
        data = json.loads(raw)
    except ModelFileError:
        raise
    except (zipfile.BadZipFile, OSError, EOFError, ValueError, RecursionError, zipfile.LargeZipFile) as exc:
        raise ModelFileError(f"cannot read model {path}: {type(exc).__name__}: {_first_line(exc)}") from None
    return parse_card(data, path)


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


def _policy_spaces(arch: Architecture):
    from ..envs.spaces import action_box, observation_box
    from ..sim.state import CriticLayout

    size = arch.obs_layout.size + (CriticLayout(arch.slots).size if arch.slots else 0)
    return observation_box(size, float(arch.obs_clip)), action_box()


def described_shapes(architecture: Architecture | Mapping[str, Any]) -> dict[str, Any]:
    """The tensors (name -> shape holder) of the policy ``architecture`` describes, built on torch's ``meta``
    device: no memory is allocated, so a hostile description costs nothing.

    :raises ModelFileError: over :data:`MAX_PARAMETERS` parameters.
    """
    import torch as th

    arch = architecture_of(architecture)
    obs_space, act_space = _policy_spaces(arch)
    cls = policy_class(arch)
    with th.device("meta"):
        ghost = cls(obs_space, act_space, lr_schedule=lambda _: 0.0, **policy_kwargs(arch))
    shapes = ghost.state_dict()
    n = sum(t.numel() for t in shapes.values())
    if n > MAX_PARAMETERS:
        raise ModelFileError(f"the described policy has {n:,} parameters, over the cap of {MAX_PARAMETERS:,}")
    return shapes


#: The attention's tensors moved into their own module (``EgoAttention``) with layout version 2; a zip of layout 1
#: names them directly under its features extractor. The computation is the same.
_LAYOUT1_ATTENTION = re.compile(r"^(\w*features_extractor)\.(query|key_value|null_kv|out)(\.|$)")


def _layout1_names(arch: Architecture, state: dict[str, Any]) -> dict[str, Any]:
    """The weights of a layout-1 zip under the attention's tensor names of the classes that load it."""
    if arch.obs_layout.version != 1:
        return state
    return {_LAYOUT1_ATTENTION.sub(r"\1.attention.\2\3", k): v for k, v in state.items()}


def load_policy(path: str | os.PathLike):
    """The policy of a model zip, built from this package's classes; returns ``(policy, card)``.

    Only ``corridorsb3.json`` and ``policy.pth`` (``weights_only``) are read, each under its size cap; the
    weights' shapes are checked against the described architecture before it is built.
    """
    path = Path(path)
    card = read_card(path)
    state = _layout1_names(card, read_weights(path, "policy.pth"))
    check_weights_fit(path, state, described_shapes(card))
    obs_space, act_space = _policy_spaces(card)
    policy = policy_class(card)(obs_space, act_space, lr_schedule=lambda _: 0.0, **policy_kwargs(card))
    policy.load_state_dict(state)
    policy.set_training_mode(False)
    return policy, card


def model_env(card: ModelCard, scenario: str | type[Scenario] | None = None,
              note: Callable[[str], None] | None = None) -> "EnvSpec":
    """The environment settings a model flies with: its ``env`` overrides (its aircraft limits among them) and, on
    its own scenario, its ``scenario_params`` (a random-network model's: every parameter of its draw).

    :param scenario: where it will fly (default: its own scenario). On another scenario, the model's
        ``scenario_params`` (which belong to its own) are not applied, and ``note`` is told so.
    """
    from ..envs.spec import EnvSpec
    from ..sim.registry import scenario_name

    params = dict(card.scenario_params)
    # The zip flies on the layout it reads (built as it was trained), whatever the default or an override says.
    obs = dict(card.env.get("observation") or {})
    pinned = {**card.env, "observation": {**obs, "layout": card.obs_layout.built.version}}
    flown = None if scenario is None else scenario_name(scenario)
    if flown not in (None, card.scenario):
        if params and note is not None:
            note(f"the model's scenario_params {params} belong to {card.scenario!r}, not applied to {flown!r}")
        return EnvSpec({}, pinned)
    if card.generator is not None:
        from ..sim.generator import GENERATOR_VERSION

        params = {**card.generator.params, **params}  # a random-network model: the distribution it drew
        if card.generator.version != GENERATOR_VERSION and note is not None:
            note(f"the model drew its networks with generator version {card.generator.version}; this corridorsb3 "
                 f"draws version {GENERATOR_VERSION}: the same parameters and seeds give other networks")
    if params.get("layouts") and note is not None:
        note(f"the model's random networks mix in the layouts {params['layouts']} (as it trained), each episode of "
             f"them {params.get('layout_episode_s', 150.0):g} s long")
    return EnvSpec(params, pinned)   # the geometry the model was trained on


def network_record(scenario: str | type[Scenario]) -> NetworkRecord | None:
    """What a model records of a network file it is trained on (its content and sha256), or ``None`` for a
    plugin scenario."""
    from ..sim.registry import load_class

    net = getattr(load_class(scenario), "network", None)
    return None if net is None else NetworkRecord(name=net.name, sha256=net.sha256, text=net.text)


def network_note(card: ModelCard, scenario: str | type[Scenario]) -> str | None:
    """One line when a model trained on a network file flies another file (or a plugin), else ``None``."""
    from ..sim.registry import scenario_name

    trained = card.network
    if trained is None:
        return None
    flown = network_record(scenario)
    scenario = scenario_name(scenario)
    if flown is None:
        return (f"the model was trained on network {card.scenario} (sha256 {trained.sha256[:12]}), flown here "
                f"on scenario {scenario!r}")
    if flown.sha256 != trained.sha256:
        return (f"the model was trained on network {card.scenario} (sha256 {trained.sha256[:12]}), flown here "
                f"on {scenario} (sha256 {flown.sha256[:12]}), a different file")
    return None
