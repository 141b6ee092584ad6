"""A fresh policy started from a model zip of another observation layout (``init_from`` of a training config): every
weight is copied, and the first layers that read the observation keep the columns of the features both layouts
have, by name. Layout 3's ``next_gate`` takes the old ``goal``'s weights (on the final leg they are the same
feature), ``rel_gate`` the old ``rel_goal``'s; features only the new layout has start at zero, so the started
policy flies as the old one wherever those features are all it changed."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import torch as th

from ..sim.observation import LAYOUT_EGO_FEATURES, LAYOUT_NODE_FEATURES, ObservationLayout, feature_slices
from .modelio import ModelFileError, read_card, read_weights

#: A new layout's feature that starts from an older layout's feature of another name.
RENAMED = {"next_gate": "goal", "rel_gate": "rel_goal"}


def column_map(old: tuple[tuple[str, int], ...], new: tuple[tuple[str, int], ...]) -> np.ndarray:
    """``(new width,)``: for each column of the ``new`` features, the column of ``old`` it starts from, or -1."""
    have = feature_slices(old)
    out = []
    for name, width in new:
        src = have.get(name, have.get(RENAMED.get(name, ""), None))
        if src is None or src.stop - src.start != width:
            out += [-1] * width
        else:
            out += list(range(src.start, src.stop))
    return np.array(out, dtype=int)


def _remap(weight: th.Tensor, cols: np.ndarray) -> th.Tensor:
    out = th.zeros(weight.shape[0], len(cols), dtype=weight.dtype)
    keep = np.flatnonzero(cols >= 0)
    out[:, th.as_tensor(keep)] = weight[:, th.as_tensor(cols[keep])]
    return out


def transferred_state(path: str | os.PathLike, layout: ObservationLayout, target: dict[str, th.Tensor]
                      ) -> dict[str, th.Tensor]:
    """The weights of the model zip at ``path`` for a policy whose state dict is ``target`` and which reads
    ``layout``: the same architecture, any observation layout with the same ``max_nodes``.

    :raises ModelFileError: one line: another architecture (a tensor of another shape that is not an input layer),
        another ``max_nodes``, a centralised critic.
    """
    path = Path(path)
    card = read_card(path)
    state = read_weights(path, "policy.pth")
    old = card.obs_layout
    if card.slots:
        raise ModelFileError(f"init_from {path}: a centralised critic's weights read a block of their own; start "
                             "from a model with a local or separate critic")
    if old.max_nodes != layout.max_nodes:
        raise ModelFileError(f"init_from {path}: its layout has {old.max_nodes} nodes, this run's {layout.max_nodes}")
    ego = column_map(LAYOUT_EGO_FEATURES[old.version], LAYOUT_EGO_FEATURES[layout.version])
    node_old = tuple(f for f in LAYOUT_NODE_FEATURES[old.version] if f[0] != "entity_type")
    node_new = tuple(f for f in LAYOUT_NODE_FEATURES[layout.version] if f[0] != "entity_type")
    node = column_map(node_old, node_new)
    out = {}
    for key, want in target.items():
        if key not in state:
            raise ModelFileError(f"init_from {path}: it has no tensor {key}: another architecture")
        have = state[key]
        if key.endswith("ego_net.0.weight"):
            have = _remap(have, ego)
        elif key.endswith("node_in.weight"):
            have = _remap(have, node)
        if tuple(have.shape) != tuple(want.shape):
            raise ModelFileError(f"init_from {path}: tensor {key} is {tuple(have.shape)}, this policy's "
                                 f"{tuple(want.shape)}: another architecture (policy_kwargs)")
        out[key] = have.to(want.dtype)
    return out
