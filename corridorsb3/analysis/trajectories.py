"""Recorded episodes: the only input of the metrics and the plots."""

from __future__ import annotations

import os
from dataclasses import dataclass, fields

import numpy as np

from ..fileio import atomic_path


@dataclass
class Trajectories:
    """``E`` episodes of ``N`` aircraft over ``T`` steps (``T + 1`` samples, the first at reset).

    After an aircraft arrives it stays where it arrived and ``active`` is False; after the episode ends early,
    the last sample is repeated.

    :param dt: step in s.
    :param sep_min_m: separation minimum.
    :param goal_radius_m: goal radius.
    :param metering_interval_s: minimum time between arrivals at one goal (0: no metering).
    :param v_max_mps: maximum speed, for the free-flight reference time.
    :param pos: ``(E, T+1, N, 2)`` m.
    :param heading: ``(E, T+1, N)`` rad.
    :param speed: ``(E, T+1, N)`` m/s.
    :param active: ``(E, T+1, N)`` bool: not yet arrived.
    :param arrival_step: ``(E, N)`` int, -1 if never.
    :param corridors: ``(E, C, 5)``: entrance x, entrance y, axis heading (rad), length (m), width (m).
    :param route: ``(E, N, R)`` corridor indices in order, padded with -1.
    :param goal: ``(E, N, 2)`` m; NaN where no goal was ever assigned.
    :param intervened: ``(E, T+1, N)`` bool: the deconfliction layer changed the action of the step that ended
        at this sample, or a simulator's own resolution steered the aircraft in it (BlueSky's ``RESO MVP``: from
        a predicted conflict until its closest approach, not only where the command changed); always False at
        sample 0, and without a layer.
    :param goal_interval_s: ``(E, N)`` the metering interval of each aircraft's goal, s (a network's goals have
        their own); NaN where no goal was assigned; ``None``: ``metering_interval_s`` for every goal.
    :param corridor_labels: ``(C,)`` the corridors' names, for plots (``None``: C1, C2, ...).
    :param route_arrows: ``(A, 4)`` the route graph's arrows, ``x0, y0, x1, y1`` in m, for plots.
    :param simulator_los: ``(E, T+1, N, N)`` bool, symmetric: the pairs that the simulator which flew the
        episodes found in loss of separation at each sample by its own conflict detection (BlueSky's, through
        :mod:`corridorsb3.bridges.bluesky`); ``None`` for the package's engine.
    :param episode_steps: ``(E,)`` int, each episode's own length in steps where they differ (a scenario that mixes
        layouts of other lengths); past its end an episode's samples repeat its last, with ``active`` False.
        ``None``: every episode lasts ``T``.

    A stream (:class:`~corridorsb3.sim.scenario.Stream`) records its ``N`` slots, each flown by aircraft in turn,
    and each aircraft (a *flight*, numbered within its episode from 0, padded to the batch's most ``F``) in the
    ``flight_*`` tables; all of them are ``None`` for a fixed fleet, whose aircraft ``i`` is slot ``i``.

    :param flight: ``(E, T+1, N)`` int, the flight in each slot at each sample (while ``active``; after it left,
        until the next one takes the slot, the last one's number), -1 before the first.
    :param flight_slot: ``(E, F)`` int, its slot (-1: padding); ``flight_inflow`` ``(E, F)`` its inflow.
    :param flight_request_s: ``(E, F)`` when it was requested at its inflow, s (it may have queued after).
    :param flight_entry_step: ``(E, F)`` the sample at which it appeared, at ``flight_entry_pos`` ``(E, F, 2)`` m.
    :param flight_exit_step: ``(E, F)`` the step in which it left (arrived or was removed), -1 while aloft at the
        end, at ``flight_exit_pos`` ``(E, F, 2)`` m (NaN while aloft: its slot's samples hold where it is; the slot
        may hold another aircraft at the exit's sample); ``flight_reason`` ``(E, F)``: 0 aloft, 1 arrived, 2 removed
        after ``max_flight_s``.
    :param flight_route: ``(E, F, R)`` its corridors as flown, -1 padded; ``flight_goal`` ``(E, F, 2)`` m and
        ``flight_goal_interval_s`` ``(E, F)``, NaN where none was assigned.
    :param requested: ``(E,)`` aircraft requested at the inflows (those not spawned were queued at the end).
    :param offered_per_h: the inflows' rates together, aircraft an hour (the mean over the episodes, which differ
        where a scenario draws a network, and so a stream, per episode).
    :param aircraft_v_max_mps: ``(E, N)`` each aircraft's own maximum speed (a stream's slots: the last flight's),
        and ``flight_v_max_mps`` ``(E, F)`` each flight's: recorded for fleets of mixed types, the free-flight
        reference of each aircraft's delay; ``None``: every aircraft flies at ``v_max_mps``.
    """

    dt: float
    sep_min_m: float
    goal_radius_m: float
    metering_interval_s: float
    v_max_mps: float
    pos: np.ndarray
    heading: np.ndarray
    speed: np.ndarray
    active: np.ndarray
    arrival_step: np.ndarray
    corridors: np.ndarray
    route: np.ndarray
    goal: np.ndarray
    intervened: np.ndarray | None = None
    goal_interval_s: np.ndarray | None = None
    corridor_labels: np.ndarray | None = None
    route_arrows: np.ndarray | None = None
    simulator_los: np.ndarray | None = None
    episode_steps: np.ndarray | None = None
    flight: np.ndarray | None = None
    flight_slot: np.ndarray | None = None
    flight_inflow: np.ndarray | None = None
    flight_request_s: np.ndarray | None = None
    flight_entry_step: np.ndarray | None = None
    flight_exit_step: np.ndarray | None = None
    flight_reason: np.ndarray | None = None
    flight_route: np.ndarray | None = None
    flight_goal: np.ndarray | None = None
    flight_goal_interval_s: np.ndarray | None = None
    flight_entry_pos: np.ndarray | None = None
    flight_exit_pos: np.ndarray | None = None
    requested: np.ndarray | None = None
    offered_per_h: float | None = None
    aircraft_v_max_mps: np.ndarray | None = None
    flight_v_max_mps: np.ndarray | None = None

    @property
    def is_stream(self) -> bool:
        """Whether the episodes are a stream's (slots flown by aircraft in turn, in the ``flight_*`` tables)."""
        return self.flight is not None

    def __post_init__(self) -> None:
        if self.intervened is None:
            self.intervened = np.zeros(np.shape(self.active), dtype=bool)

    @property
    def episode_lengths(self) -> np.ndarray:
        """``(E,)`` each episode's length in steps (:attr:`episode_steps`, or ``T`` for all)."""
        if self.episode_steps is None:
            return np.full(self.n_episodes, self.n_steps, dtype=int)
        return np.asarray(self.episode_steps, dtype=int)

    @property
    def n_episodes(self) -> int:
        return self.pos.shape[0]

    @property
    def n_steps(self) -> int:
        return self.pos.shape[1] - 1

    @property
    def n_agents(self) -> int:
        return self.pos.shape[2]

    def save_npz(self, path: str | os.PathLike) -> None:
        """Write atomically (temp file, then rename)."""
        with atomic_path(path, suffix=".npz") as tmp:
            self.write_npz(tmp)

    def write_npz(self, path: str | os.PathLike) -> None:
        """Write to ``path`` directly (the caller makes it atomic, e.g. with several files at once)."""
        # An absent optional field stays absent: a None would need pickling to load.
        arrays = {f.name: np.asarray(getattr(self, f.name)) for f in fields(self) if getattr(self, f.name) is not None}
        with open(path, "wb") as fh:
            np.savez_compressed(fh, **arrays)

    @classmethod
    def load_npz(cls, path: str | os.PathLike) -> "Trajectories":
        with np.load(path, allow_pickle=False) as data:
            kw = {}
            for f in fields(cls):
                if f.name not in data.files and f.default is None:
                    continue  # written before the field existed
                value = data[f.name]
                kw[f.name] = value.item() if value.ndim == 0 else value
        return cls(**kw)


def concatenate(parts: list[Trajectories]) -> Trajectories:
    """Join batches of episodes of the same scenario and fleet size (routes and layouts padded with -1 / NaN)."""
    first = parts[0]
    r = max(p.route.shape[2] for p in parts)
    c = max(p.corridors.shape[1] for p in parts)
    t1 = max(p.pos.shape[1] for p in parts)

    def pad(a: np.ndarray, axis: int, size: int, value) -> np.ndarray:
        widths = [(0, 0)] * a.ndim
        widths[axis] = (0, size - a.shape[axis])
        return np.pad(a, widths, constant_values=value)

    def pad_time(a: np.ndarray, value=None) -> np.ndarray:
        """Samples past a shorter batch's end: its last repeated (``value``: that constant instead)."""
        if a.shape[1] == t1:
            return a
        widths = [(0, 0)] * a.ndim
        widths[1] = (0, t1 - a.shape[1])
        return np.pad(a, widths, mode="edge") if value is None else np.pad(a, widths, constant_values=value)

    lengths = None
    if any(p.pos.shape[1] != t1 or p.episode_steps is not None for p in parts):
        lengths = np.concatenate([p.episode_lengths for p in parts])
    streams = {}
    if first.is_stream:
        f = max(p.flight_slot.shape[1] for p in parts)
        rf = max(p.flight_route.shape[2] for p in parts)
        for name in ("flight_slot", "flight_inflow", "flight_entry_step", "flight_exit_step", "flight_reason"):
            streams[name] = np.concatenate([pad(getattr(p, name), 1, f, -1) for p in parts])
        for name in ("flight_request_s", "flight_goal_interval_s", "flight_goal", "flight_entry_pos",
                     "flight_exit_pos"):
            streams[name] = np.concatenate([pad(getattr(p, name), 1, f, np.nan) for p in parts])
        streams["flight_route"] = np.concatenate([pad(pad(p.flight_route, 2, rf, -1), 1, f, -1) for p in parts])
        streams["flight"] = np.concatenate([pad_time(p.flight) for p in parts])
        streams["requested"] = np.concatenate([p.requested for p in parts])
        if any(p.flight_v_max_mps is not None for p in parts):
            streams["flight_v_max_mps"] = np.concatenate([
                pad(p.flight_v_max_mps if p.flight_v_max_mps is not None else np.full(p.flight_slot.shape,
                                                                                      p.v_max_mps), 1, f, np.nan)
                for p in parts])
        # Weighted by episodes: each part's is the mean of its own episodes' offered rates.
        offered = {p.offered_per_h for p in parts}
        streams["offered_per_h"] = first.offered_per_h if len(offered) == 1 else float(
            sum(p.offered_per_h * p.n_episodes for p in parts) / sum(p.n_episodes for p in parts))

    return Trajectories(
        dt=first.dt, sep_min_m=first.sep_min_m, goal_radius_m=first.goal_radius_m,
        metering_interval_s=first.metering_interval_s, v_max_mps=first.v_max_mps,
        pos=np.concatenate([pad_time(p.pos) for p in parts]),
        heading=np.concatenate([pad_time(p.heading) for p in parts]),
        speed=np.concatenate([pad_time(p.speed) for p in parts]),
        active=np.concatenate([pad_time(p.active, False) for p in parts]),
        arrival_step=np.concatenate([p.arrival_step for p in parts]),
        corridors=np.concatenate([pad(p.corridors, 1, c, np.nan) for p in parts]),
        route=np.concatenate([pad(p.route, 2, r, -1) for p in parts]),
        goal=np.concatenate([p.goal for p in parts]),
        intervened=np.concatenate([pad_time(p.intervened, False) for p in parts]),
        goal_interval_s=(None if any(p.goal_interval_s is None for p in parts)
                         else np.concatenate([p.goal_interval_s for p in parts])),
        corridor_labels=first.corridor_labels, route_arrows=first.route_arrows,
        simulator_los=(None if any(p.simulator_los is None for p in parts)
                       else np.concatenate([pad_time(p.simulator_los, False) for p in parts])),
        episode_steps=lengths, **streams,
        aircraft_v_max_mps=(None if all(p.aircraft_v_max_mps is None for p in parts) else np.concatenate([
            p.aircraft_v_max_mps if p.aircraft_v_max_mps is not None else np.full(p.arrival_step.shape, p.v_max_mps)
            for p in parts])),
    )
