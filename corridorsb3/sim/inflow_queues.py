"""The requests of a stream's inflows and the queues of those not yet flown, per episode of a
:class:`~corridorsb3.sim.engine.Fleet` (:class:`~corridorsb3.sim.scenario.Stream`)."""

from __future__ import annotations

import numpy as np

from .network import MAX_INFLOWS
from .scenario import Stream


class InflowQueues:
    """Each inflow requests aircraft as a Poisson process of its rate; a request waits in its inflow's queue, first
    come first served over the inflows, until the engine spawns it.

    :param stream: the inflows' rates.
    :param n_envs: episodes of the fleet.
    """

    def __init__(self, stream: Stream, n_envs: int) -> None:
        self.rates_per_h = tuple(float(r) for r in stream.rates_per_h)
        #: Each episode's rates: its own network's, where a scenario draws one per episode.
        self._rates = [self.rates_per_h] * n_envs
        #: ``(B,)`` requests made so far in each episode.
        self.requested = np.zeros(n_envs, dtype=int)
        # Room for any episode's inflows: a scenario drawing a network per episode has up to MAX_INFLOWS.
        self._next_s = np.full((n_envs, max(MAX_INFLOWS, len(self.rates_per_h))), np.inf)
        self._queues: list[list[list[float]]] = [[[] for _ in self.rates_per_h] for _ in range(n_envs)]
        #: Each episode's generator of request times (its own: the requests do not depend on the flight).
        self.rngs = [np.random.default_rng(0) for _ in range(n_envs)]

    def offered_per_h(self, b: int) -> float:
        """Aircraft an hour that episode ``b``'s inflows request together (its own stream's)."""
        return float(sum(self._rates[b]))

    def reset(self, b: int, rng: np.random.Generator, stream: Stream | None = None) -> None:
        """Episode ``b`` starts with empty queues and draws its requests from ``rng`` (:attr:`rngs`); each inflow's
        first request time is drawn."""
        self.rngs[b] = rng
        if stream is not None:
            self._rates[b] = tuple(float(r) for r in stream.rates_per_h)
        self.requested[b] = 0
        self._queues[b] = [[] for _ in self._rates[b]]
        self._next_s[b] = np.inf
        self._next_s[b, :len(self._rates[b])] = [rng.exponential(3600.0 / r) for r in self._rates[b]]

    def request_until(self, b: int, rng: np.random.Generator, now_s: float) -> None:
        """The requests of episode ``b`` made up to ``now_s`` join their queues (exponential gaps from ``rng``)."""
        for f, rate in enumerate(self._rates[b]):
            while self._next_s[b, f] <= now_s:
                self._queues[b][f].append(float(self._next_s[b, f]))
                self._next_s[b, f] += rng.exponential(3600.0 / rate)
                self.requested[b] += 1

    def next_in_line(self, b: int, skip: set[int]) -> tuple[float, int] | None:
        """The oldest request of episode ``b`` over the inflows not in ``skip``: ``(request time s, inflow)``, or
        ``None`` when they have none."""
        heads = [(q[0], f) for f, q in enumerate(self._queues[b]) if q and f not in skip]
        return min(heads) if heads else None

    def pop(self, b: int, f: int) -> float:
        """Take the oldest request of inflow ``f`` of episode ``b`` (it is spawned); its request time, s."""
        return self._queues[b][f].pop(0)

    def queued(self) -> np.ndarray:
        """``(B,)`` requests waiting in each episode."""
        return np.array([sum(len(q) for q in qs) for qs in self._queues], dtype=int)

    def waiting(self, b: int) -> list[tuple[int, float]]:
        """Episode ``b``'s waiting requests as ``(inflow, request time s)``, inflow by inflow, oldest first."""
        return [(f, t) for f, q in enumerate(self._queues[b]) for t in q]
