"""What a policy is, as a training config and a model zip describe it: :class:`PolicyKwargs` (its sizes and its
critic) and :class:`Architecture` (those, its class and the observation it reads), each with its bounds beside its
fields (:mod:`corridorsb3.sim.fields`). Reading them imports no torch."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any, ClassVar, Mapping

from ..sim.config import MAX_NODES
from ..sim.fields import check_bounds, field, parse
from ..sim.observation import LAYOUT_NODE_FEATURES, OBS_LAYOUT_VERSION, ObservationLayout

#: Caps on what a description may ask for, far above any real model; checked before anything is built.
MAX_LAYER_WIDTH = 4096
MAX_LAYERS = 8
MAX_EMBED_DIM = 1024
MAX_HEADS = 64
MAX_CRITIC_SLOTS = 100

#: The policies: ``graph`` (:class:`~corridorsb3.learn.features.GraphAttentionExtractor`) or ``mlp``.
POLICIES = ("graph", "mlp")

#: ``policy_kwargs.critic`` of the graph policy: ``local`` (the value function sees what the actor sees, through the
#: actor's own features extractor), ``separate`` (it sees the same, through an extractor of its own, so the value
#: loss never moves the actor: PPO's clip bounds only the policy loss's changes to it) or ``central``
#: (:class:`~corridorsb3.learn.features.CentralCriticPolicy`: its own extractor, which also sees every aircraft of
#: the episode).
CRITICS = ("local", "separate", "central")


def _net_arch(value: Any, name: str) -> Any:
    arms = value if isinstance(value, Mapping) else {"shared": value}
    if isinstance(value, Mapping) and (set(value) - {"pi", "vf"} or not value):
        raise ValueError(f"{name} takes the keys pi and vf, got {sorted(map(str, value))}")
    for arm, layers in arms.items():
        if not isinstance(layers, list) or len(layers) > MAX_LAYERS:
            raise ValueError(f"{name} {arm} must be a list of at most {MAX_LAYERS} layer sizes, got {layers!r}")
        for width in layers:
            if isinstance(width, bool) or not isinstance(width, int) or not 1 <= width <= MAX_LAYER_WIDTH:
                raise ValueError(f"{name} {arm} layer size must be an integer in 1..{MAX_LAYER_WIDTH}, got {width!r}")
    return value


@dataclass(frozen=True)
class PolicyKwargs:
    """The ``policy_kwargs`` of a training config and a model zip.

    :param embed_dim: width of the graph policy's attention (graph only).
    :param n_heads: its heads; they divide ``embed_dim`` (graph only).
    :param net_arch: the actor's and critic's layers, ``{pi: [...], vf: [...]}`` (or one list for both).
    :param log_std_init: the actor's initial log std (SB3's default, 0, where a zip does not record one).
    :param critic: :data:`CRITICS` (graph only).
    """

    NOUN: ClassVar[str] = "hyperparameter"

    embed_dim: int = field(32, lo=1, hi=MAX_EMBED_DIM)
    n_heads: int = field(2, lo=1, hi=MAX_HEADS)
    net_arch: dict[str, list[int]] | list[int] = field(default_factory=lambda: {"pi": [64], "vf": [64]},
                                                       check=_net_arch)
    log_std_init: float = field(0.0, lo=-20.0, hi=5.0)
    critic: str = field("local", choices=CRITICS)

    def validate(self) -> None:
        check_bounds(self, "policy_kwargs.")
        if self.embed_dim % self.n_heads:
            raise ValueError(f"policy_kwargs.n_heads ({self.n_heads}) must divide embed_dim ({self.embed_dim})")


def _layout(value: Any, name: str) -> ObservationLayout:
    """A zip's ``obs_layout`` record (``version``, ``max_nodes`` and the ``size`` they give)."""
    if not isinstance(value, Mapping):
        raise ValueError(f"{name} must be a mapping, got {value!r}")
    version = value.get("version")
    if isinstance(version, bool) or version not in LAYOUT_NODE_FEATURES:
        raise ValueError(f"the model was trained on observation layout version {version}, this corridorsb3 builds "
                         f"versions {', '.join(map(str, LAYOUT_NODE_FEATURES))} (the newest is {OBS_LAYOUT_VERSION})")
    k = value.get("max_nodes")
    if isinstance(k, bool) or not isinstance(k, int) or not 1 <= k <= MAX_NODES or \
            value.get("size") != ObservationLayout(max_nodes=k, version=version).size:
        raise ValueError(f"observation layout {dict(value)} does not match this corridorsb3 "
                         f"(max_nodes must be 1..{MAX_NODES})")
    return ObservationLayout(max_nodes=k, version=version)


@dataclass(frozen=True, kw_only=True)
class Architecture:
    """Everything that builds a policy of this package, as a model zip records it (its JSON keys); a
    :class:`~corridorsb3.learn.card.ModelCard` is one, with the record of its run.

    :param policy: :data:`POLICIES`.
    :param policy_kwargs: its sizes and critic.
    :param obs_layout: the observation it reads (an older version flies through
        :class:`~corridorsb3.learn.features.OlderLayoutPolicy`).
    :param obs_clip: the bound of its observation space.
    :param critic_slots: slots of a centralised critic's block (the largest fleet it was trained on); 0 otherwise.
    """

    NOUN: ClassVar[str] = "field"

    policy: str = field(choices=POLICIES)
    obs_layout: ObservationLayout = field(convert=_layout, dump=ObservationLayout.to_dict)
    policy_kwargs: PolicyKwargs = field(default_factory=PolicyKwargs)
    obs_clip: float = field(10.0, lo=0.0, lo_open=True, hi=1e6)
    critic_slots: int | None = field(0)

    @classmethod
    def from_json(cls, value: Mapping[str, Any]) -> "Architecture":
        """:raises ValueError: one line naming the key."""
        return parse(cls, value)

    def validate(self) -> None:
        check_bounds(self)
        self.policy_kwargs.validate()
        slots = self.critic_slots
        if self.central and (isinstance(slots, bool) or not isinstance(slots, int)
                             or not 1 <= slots <= MAX_CRITIC_SLOTS):
            raise ValueError(f"critic_slots of a central critic must be an integer in 1..{MAX_CRITIC_SLOTS}, "
                             f"got {slots!r}")

    @property
    def central(self) -> bool:
        """A centralised critic (:class:`~corridorsb3.learn.features.CentralCriticPolicy`)."""
        return self.policy == "graph" and self.policy_kwargs.critic == "central"

    @property
    def slots(self) -> int:
        """Slots of the critic block the policy reads (0: a local or separate critic)."""
        return int(self.critic_slots) if self.central else 0

    @property
    def older_layout(self) -> bool:
        """Whether the policy reads an older observation layout than the one this package builds (it flies, but
        cannot be trained further)."""
        return self.obs_layout.built != self.obs_layout


#: The JSON keys of an :class:`Architecture`.
ARCHITECTURE_KEYS = tuple(f.name for f in dataclasses.fields(Architecture))
