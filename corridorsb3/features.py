"""Graph-attention features extractor: the ego aircraft attends over the entities it senses."""

from __future__ import annotations

import math

import gymnasium
import torch as th
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from torch import nn

from .observation import GOAL, ObservationLayout


class GraphAttentionExtractor(BaseFeaturesExtractor):
    """Multi-head attention with the ego embedding as the single query and the sensed nodes as keys.

    The flat observation ``(B, size)`` is split with :class:`ObservationLayout` into ego ``(B, E)``, nodes
    ``(B, K, F)`` and mask ``(B, K)``. Nodes are embedded from their continuous features plus a learned
    entity-type embedding (aircraft or goal); the ego by a small MLP. A learned *null* key/value is always
    attended to, so an aircraft that senses nothing gets a finite readout (no NaN) and the output does not
    depend on the order of the nodes or on masked padding. Output ``(B, 2 * embed_dim)``: the attention readout
    concatenated with the ego embedding.

    :param observation_space: the env's flat Box space.
    :param max_nodes: K of the env's observation layout.
    :param embed_dim: width of every embedding.
    :param n_heads: attention heads; must divide ``embed_dim``.
    """

    def __init__(self, observation_space: gymnasium.spaces.Box, max_nodes: int = 8, embed_dim: int = 32,
                 n_heads: int = 2) -> None:
        layout = ObservationLayout(max_nodes=max_nodes)
        if observation_space.shape != (layout.size,):
            raise ValueError(f"observation of shape {observation_space.shape} does not match the layout with "
                             f"max_nodes={max_nodes} (size {layout.size})")
        if embed_dim % n_heads:
            raise ValueError("n_heads must divide embed_dim")
        super().__init__(observation_space, features_dim=2 * embed_dim)
        self.layout = layout
        self.n_heads = n_heads
        self.head_dim = embed_dim // n_heads
        ns = layout.node_slices
        self._type_col = ns["entity_type"].start + GOAL
        self._cont = slice(0, ns["entity_type"].start)  # continuous node features precede the type one-hot
        self.ego_net = nn.Sequential(nn.Linear(layout.ego_dim, embed_dim), nn.Tanh(),
                                     nn.Linear(embed_dim, embed_dim), nn.Tanh())
        self.node_in = nn.Linear(self._cont.stop, embed_dim)
        self.type_embedding = nn.Embedding(2, embed_dim)
        self.node_act = nn.Tanh()
        self.query = nn.Linear(embed_dim, embed_dim)
        self.key_value = nn.Linear(embed_dim, 2 * embed_dim)
        self.null_kv = nn.Parameter(th.zeros(2 * embed_dim))
        self.out = nn.Linear(embed_dim, embed_dim)

    def forward(self, observations: th.Tensor) -> th.Tensor:
        lay = self.layout
        b = observations.shape[0]
        ego = observations[:, lay.ego]
        nodes = observations[:, lay.nodes].reshape(b, lay.max_nodes, lay.node_dim)
        present = observations[:, lay.mask] > 0.5                                  # (B, K)
        ego_emb = self.ego_net(ego)                                                 # (B, D)
        kind = (nodes[..., self._type_col] > 0.5).long()
        node_emb = self.node_act(self.node_in(nodes[..., self._cont]) + self.type_embedding(kind))
        kv = th.cat([self.null_kv.expand(b, 1, -1), self.key_value(node_emb)], dim=1)  # (B, K+1, 2D)
        k, v = kv.chunk(2, dim=-1)
        h, dh = self.n_heads, self.head_dim
        q = self.query(ego_emb).view(b, h, dh)
        k = k.view(b, -1, h, dh)
        v = v.view(b, -1, h, dh)
        scores = th.einsum("bhd,bkhd->bhk", q, k) / math.sqrt(dh)                   # (B, H, K+1)
        keep = th.cat([present.new_ones(b, 1), present], dim=1)                      # null always kept
        scores = scores.masked_fill(~keep[:, None, :], float("-inf"))
        attn = th.softmax(scores, dim=-1)
        readout = th.einsum("bhk,bkhd->bhd", attn, v).reshape(b, h * dh)
        return th.cat([self.out(readout), ego_emb], dim=1)
