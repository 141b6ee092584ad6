"""Features extractors: the ego aircraft attends over the entities it senses (actor), and a centralised critic
also attends over every aircraft of its episode (training only)."""

from __future__ import annotations

import math

import gymnasium
import numpy as np
import torch as th
from stable_baselines3.common.policies import ActorCriticPolicy
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from torch import nn

from ..sim.observation import DEFAULT_LAYOUT, GOAL, ObservationLayout
from ..sim.state import CRITIC_DIM, CriticLayout


class EgoAttention(nn.Module):
    """One query (the ego's embedding) attends over ``K`` embedded items plus a learned *null* item.

    The null item is always attended to, so an ego with no item gets a finite readout (no NaN), and the output
    depends neither on the order of the items nor on masked padding. ``(B, D)``, ``(B, K, D)``, ``(B, K)`` bool
    -> ``(B, D)``.
    """

    def __init__(self, embed_dim: int, n_heads: int) -> None:
        super().__init__()
        if embed_dim % n_heads:
            raise ValueError("n_heads must divide embed_dim")
        self.n_heads, self.head_dim = n_heads, embed_dim // n_heads
        self.query = nn.Linear(embed_dim, embed_dim)
        self.key_value = nn.Linear(embed_dim, 2 * embed_dim)
        self.null_kv = nn.Parameter(th.zeros(2 * embed_dim))
        self.out = nn.Linear(embed_dim, embed_dim)

    def forward(self, ego: th.Tensor, items: th.Tensor, present: th.Tensor) -> th.Tensor:
        b = ego.shape[0]
        h, dh = self.n_heads, self.head_dim
        # Products and sums instead of einsum: with one query and a few keys per row, einsum's batched matmuls
        # of 1 x dh by dh x K and the copies around them cost more than the arithmetic (a profile of PPO's update).
        # The null item is scored apart, so that the items' keys and values are never copied into a larger tensor.
        k, v = self.key_value(items).view(b, -1, 2, h, dh).unbind(2)                # (B, K, H, dh) each
        null_k, null_v = self.null_kv.view(2, h, dh)
        q = self.query(ego).view(b, 1, h, dh) / math.sqrt(dh)
        scores = th.cat([(q[:, 0] * null_k).sum(-1, keepdim=True).transpose(1, 2),
                         (q * k).sum(-1)], dim=1)                                     # (B, K+1, H)
        keep = th.cat([present.new_ones(b, 1), present], dim=1)                      # null always kept
        attn = th.softmax(scores.masked_fill(~keep[:, :, None], float("-inf")), dim=1)
        mixed = attn[:, :1].transpose(1, 2) * null_v + (attn[:, 1:, :, None] * v).sum(1)   # (B, H, dh)
        return self.out(mixed.reshape(b, h * dh))


class GraphAttentionExtractor(BaseFeaturesExtractor):
    """Multi-head attention with the ego embedding as the single query and the sensed nodes as keys.

    The observation's first ``layout.size`` columns are split with :class:`ObservationLayout` into ego
    ``(B, E)``, nodes ``(B, K, F)`` and mask ``(B, K)``; anything after them (a centralised critic's block in
    training) is never read, so the actor's output depends only on what its aircraft senses. Nodes are embedded
    from their continuous features plus a learned entity-type embedding (aircraft or goal); the ego by a small
    MLP. Output ``(B, 2 * embed_dim)``: the attention readout (:class:`EgoAttention`) concatenated with the ego
    embedding.

    :param observation_space: the flat Box space (local observation, plus the critic block if any).
    :param max_nodes: K of the env's observation layout.
    :param embed_dim: width of every embedding.
    :param n_heads: attention heads; must divide ``embed_dim``.
    :param critic_slots: slots of the critic block after the local observation (0: none).
    :param layout_version: the observation layout version the policy reads (a model zip of an older one).
    """

    def __init__(self, observation_space: gymnasium.spaces.Box, max_nodes: int = 8, embed_dim: int = 32,
                 n_heads: int = 2, critic_slots: int = 0, layout_version: int = DEFAULT_LAYOUT) -> None:
        layout = ObservationLayout(max_nodes=max_nodes, version=layout_version)
        size = layout.size + (CriticLayout(critic_slots).size if critic_slots else 0)
        if observation_space.shape != (size,):
            raise ValueError(f"observation of shape {observation_space.shape} does not match the layout with "
                             f"max_nodes={max_nodes} and critic_slots={critic_slots} (size {size})")
        super().__init__(observation_space, features_dim=2 * embed_dim)
        self.layout = layout
        ns = layout.node_slices
        self._type_col = ns["entity_type"].start + GOAL
        self._cont = slice(0, ns["entity_type"].start)  # continuous node features precede the type one-hot
        self.ego_net = nn.Sequential(nn.Linear(layout.ego_dim, embed_dim), nn.Tanh(),
                                     nn.Linear(embed_dim, embed_dim), nn.Tanh())
        self.node_in = nn.Linear(self._cont.stop, embed_dim)
        self.type_embedding = nn.Embedding(2, embed_dim)
        self.node_act = nn.Tanh()
        self.attention = EgoAttention(embed_dim, n_heads)

    def forward(self, observations: th.Tensor) -> th.Tensor:
        lay = self.layout
        b = observations.shape[0]
        ego = observations[:, lay.ego]
        nodes = observations[:, lay.nodes].reshape(b, lay.max_nodes, lay.node_dim)
        present = observations[:, lay.mask] > 0.5                                  # (B, K)
        ego_emb = self.ego_net(ego)                                                 # (B, D)
        kind = (nodes[..., self._type_col] > 0.5).long()
        node_emb = self.node_act(self.node_in(nodes[..., self._cont]) + self.type_embedding(kind))
        return th.cat([self.attention(ego_emb, node_emb, present), ego_emb], dim=1)


class CentralCriticExtractor(BaseFeaturesExtractor):
    """The value function's features: the ego's own features (an MLP of its local ego vector) and attention
    over every aircraft of the episode (the :class:`~corridorsb3.sim.state.CriticLayout` block that follows the
    local observation in training), which subsumes the sensed aircraft nodes. Permutation-invariant over the
    aircraft and valid for any number of them up to ``critic_slots``. Output ``(B, 2 * embed_dim)``, the actor's
    width, so that SB3's ``MlpExtractor`` takes both.
    """

    def __init__(self, observation_space: gymnasium.spaces.Box, max_nodes: int = 8, embed_dim: int = 32,
                 n_heads: int = 2, critic_slots: int = 0, layout_version: int = DEFAULT_LAYOUT) -> None:
        if critic_slots < 1:
            raise ValueError("a centralised critic needs critic_slots >= 1")
        layout = ObservationLayout(max_nodes=max_nodes, version=layout_version)
        self.critic_layout = CriticLayout(critic_slots)
        if observation_space.shape != (layout.size + self.critic_layout.size,):
            raise ValueError(f"observation of shape {observation_space.shape} does not match max_nodes={max_nodes} "
                             f"with critic_slots={critic_slots}")
        super().__init__(observation_space, features_dim=2 * embed_dim)
        self.layout = layout
        self.ego_net = nn.Sequential(nn.Linear(layout.ego_dim, embed_dim), nn.Tanh(),
                                     nn.Linear(embed_dim, embed_dim), nn.Tanh())
        self.row_in = nn.Sequential(nn.Linear(CRITIC_DIM, embed_dim), nn.Tanh())
        self.attention = EgoAttention(embed_dim, n_heads)

    def forward(self, observations: th.Tensor) -> th.Tensor:
        cl, b = self.critic_layout, observations.shape[0]
        block = observations[:, self.layout.size:]
        rows = block[:, cl.rows].reshape(b, cl.slots, CRITIC_DIM)
        present = block[:, cl.mask] > 0.5
        ego_emb = self.ego_net(observations[:, self.layout.ego])
        return th.cat([self.attention(ego_emb, self.row_in(rows), present), ego_emb], dim=1)


class CentralCriticPolicy(ActorCriticPolicy):
    """SB3 actor-critic with a decentralised actor and a centralised critic (CTDE, as in MAPPO).

    The actor's features extractor is a :class:`GraphAttentionExtractor` that reads only the local observation;
    the value function's is a :class:`CentralCriticExtractor` with its own weights. ``features_extractor_kwargs``
    (shared by both) must give ``critic_slots``. Actions therefore never depend on the critic block, and a
    shipped model acts from local observations alone (the block may be absent at execution).
    """

    def __init__(self, *args, **kwargs) -> None:
        kwargs["share_features_extractor"] = False
        super().__init__(*args, **kwargs)

    def _build(self, lr_schedule) -> None:
        self.vf_features_extractor = CentralCriticExtractor(self.observation_space,
                                                            **self.features_extractor_kwargs)
        super()._build(lr_schedule)

    @property
    def local_size(self) -> int:
        """Width of the local observation (what the actor reads), before the critic block."""
        return self.vf_features_extractor.layout.size

    def obs_to_tensor(self, observation):
        """SB3's conversion, which also takes local observations ``(local_size,)`` or ``(B, local_size)``, as an
        env gives them at execution: the critic block, which the actor never reads, is then zeros. So
        :meth:`predict` flies a shipped model from local observations."""
        if isinstance(observation, np.ndarray) and observation.ndim in (1, 2) and \
                observation.shape[-1] == self.local_size:
            pad = np.zeros((*observation.shape[:-1], self.observation_space.shape[0] - self.local_size),
                           dtype=observation.dtype)
            observation = np.concatenate([observation, pad], axis=-1)
        return super().obs_to_tensor(observation)


class OlderLayoutPolicy(ActorCriticPolicy):
    """An SB3 actor-critic trained on an older observation layout (a model zip that names it), flown on the
    observations this package builds now: :meth:`obs_to_tensor` takes an observation of today's layout and keeps
    the older layout's columns (:meth:`~corridorsb3.sim.observation.ObservationLayout.columns_in`), so
    :meth:`predict` and the evaluation fly it unchanged; an observation of the older width passes as it is.

    :param built_columns: the older layout's columns in today's observation.
    """

    def __init__(self, *args, built_columns: np.ndarray, **kwargs) -> None:
        self.built_columns = np.asarray(built_columns, dtype=int)
        # Today's layout ends with its node mask, which the older layout keeps: its last column is today's last.
        self.built_size = int(self.built_columns[-1]) + 1
        super().__init__(*args, **kwargs)

    def obs_to_tensor(self, observation):
        if isinstance(observation, np.ndarray) and observation.ndim in (1, 2) and \
                observation.shape[-1] == self.built_size:
            observation = observation[..., self.built_columns]
        return super().obs_to_tensor(observation)
