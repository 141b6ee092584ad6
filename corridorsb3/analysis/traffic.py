"""A stream's accounting (:class:`~corridorsb3.sim.scenario.Stream`): what was offered, what flew, what arrived, and
at what delay, as pure functions of recorded :class:`Trajectories` (their ``flight_*`` tables).

Definitions (docs/reference.md, *Streams*):

- ``offered_per_h``: the inflows' rates together; ``requested``: the requests that the Poisson draws made;
- ``spawned``: aircraft that took a slot; ``queued_at_end``: requests still waiting at the end
  (``requested - spawned``);
- ``arrived``, ``removed`` (by reason: ``removed_timeout``, aloft ``max_flight_s``) and ``aloft_at_end``, so that
  ``spawned = arrived + aloft_at_end + removed``;
- ``throughput_per_h``: arrivals per hour over the whole episode, the fill-up from empty slots at its start
  included (no warm-up is cut);
- ``delay_s``: per arrival, its time from request to arrival minus the straight-leg route time at ``v_max`` from
  where it appeared (:func:`~corridorsb3.analysis.metrics.flight_free_flight_s`); the mean over arrivals. Queueing
  counts toward it; ``queue_s`` is that part alone (request to spawn), over every aircraft spawned.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from ..sim.scenario import ALOFT, ARRIVED, REMOVAL_REASONS
from .metrics import flight_free_flight_s
from .trajectories import Trajectories


@dataclass(frozen=True)
class Accounting:
    """Totals over a batch of a stream's episodes; times in s, rates in aircraft an hour. NaN: no sample."""

    offered_per_h: float
    requested: int
    spawned: int
    arrived: int
    aloft_at_end: int
    removed: int
    removed_timeout: int
    queued_at_end: int
    throughput_per_h: float
    delay_s: float
    queue_s: float

    def to_dict(self) -> dict:
        return {k: (None if isinstance(v, float) and not np.isfinite(v) else v) for k, v in asdict(self).items()}


def stream_accounting(tr: Trajectories) -> Accounting:
    """The :class:`Accounting` of a stream's trajectories.

    :raises ValueError: for a fixed fleet's (they have no ``flight_*`` tables).
    """
    if not tr.is_stream:
        raise ValueError("accounting is a stream's: these trajectories are a fixed fleet's")
    flown = tr.flight_slot >= 0
    arrived = tr.flight_reason == ARRIVED
    removed = {name: int((tr.flight_reason == code).sum()) for code, name in REMOVAL_REASONS.items()}
    hours = float(tr.episode_lengths.sum() * tr.dt) / 3600.0
    to_arrival = tr.flight_exit_step * tr.dt - tr.flight_request_s
    delay = (to_arrival - flight_free_flight_s(tr))[arrived]
    queue = (tr.flight_entry_step * tr.dt - tr.flight_request_s)[flown]
    return Accounting(
        offered_per_h=float(tr.offered_per_h), requested=int(tr.requested.sum()), spawned=int(flown.sum()),
        arrived=int(arrived.sum()), aloft_at_end=int((flown & (tr.flight_reason == ALOFT)).sum()),
        removed=sum(removed.values()), removed_timeout=removed["timeout"],
        queued_at_end=int(tr.requested.sum() - flown.sum()),
        throughput_per_h=float(arrived.sum() / hours) if hours > 0 else float("nan"),
        delay_s=float(delay.mean()) if delay.size else float("nan"),
        queue_s=float(queue.mean()) if queue.size else float("nan"),
    )
