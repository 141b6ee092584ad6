"""City-scale random networks (#49) and the stream rates that load a drawn network near its capacity.

A city draw (:func:`city_mapping`, mixed into :class:`~corridorsb3.sim.generator.RandomNetworks` by its ``city``
share) is a *spine* of corridors from the first inflow's side to the last goal, with events at its joints::

    merge:   a feeder chain of another inflow joins the spine's next corridor from one side
    branch:  the spine splits; one branch leaves for a goal of its own, the spine goes on
    rejoin:  the spine splits into two sides that merge again into its next corridor (a bump that turns out, back
             in and onto the axis, beside a straight side or a mirrored bump)
    end:     the last spine corridor ends at a goal, or splits into two or three branches, each to its goal

The first inflow comes through a chain of 0-2 feeder corridors, or two or three inflows merge at the spine's first
corridor. Corridor counts are drawn first (corridors, inflows, goals, rejoins, redrawn together until the
corridors hold what the others need), then the corridors left over lengthen feeders, branches, rejoin sides and the
spine. Every joint is a turn of a drawn angle on a drawn radius (at least the preset's tightest turn and the
corridor width) or a straight gap, as in the small draws; a rejoin's two sides are solved to close exactly: the
bump's converging corridor is as long as brings it back onto the axis, and the second side is as long as meets the
first at the merge. Each inflow's spawn area is deep enough to hold its share of ``aircraft`` at separation.

The draw is checked as every draw is (:func:`~corridorsb3.sim.generator.sample_network`): a file's checks, no
overlaps, the fleet held, nothing the observation clips (each goal within ``observation.clip *
position_scale_m`` of where its aircraft fly: 20 km by default).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from .aircraft_types import tightest_turn_m
from .config import EnvConfig
from .network import Network, NetworkError

if TYPE_CHECKING:
    from .generator import RandomNetworks

#: The spine's heading stays within this of its first corridor's: a spine that turned back would cross itself.
SPINE_DRIFT_DEG = 90.0
#: A branch's or a feeder chain's heading stays within this of its first (a feeder's last) corridor's.
CHAIN_DRIFT_DEG = 60.0
#: A rejoin's bump turns out by at least this (beside a straight side, :data:`BESIDE_STRAIGHT_TURN_DEG`), where
#: ``turn_deg`` allows: a shallower bump does not clear the other side (600 m corridors) within its lengths.
REJOIN_MIN_TURN_DEG = 25.0
BESIDE_STRAIGHT_TURN_DEG = 40.0
#: A side turn opposite a straight joint (a branch off, or a feeder into, a spine that goes straight on) turns by at
#: least this, as the small draws' three-way fans do: it clears the straight corridor.
SIDE_OF_STRAIGHT_DEG = 60.0
#: Draws of a rejoin's angles, radii and lengths tried before the whole network is drawn again.
REJOIN_TRIES = 40
#: Corridors at most per feeder chain (a farther spawn area would put the goals out of the observation's reach)
#: and per branch.
MAX_FEEDER, MAX_BRANCH = 2, 3
#: Corridors of each side of a rejoin: a bump beside a straight side of two; a bump beside a mirrored bump, two or
#: three each. Other pairs seldom close: a bump's arcs alone run 1.5-2.5 km along the axis (radii of 0.6-1 km), a
#: bump of three runs a corridor farther than one of two, and one straight corridor is shorter than any bump.
REJOIN_SIDES = {"straight": (2,), "bump": (2, 3)}
#: The spawn area deepens in these steps until it holds its inflow's aircraft, m.
SPAWN_DEPTH_STEP_M = 100.0
#: Ground speed an aircraft makes good along its route under the sequencer, m/s (a stream's rates and removal time
#: assume it): on 40 city draws the sequencer's arrivals made good 48-51 m/s on average in fleets of 40 and 57 m/s
#: in fleets of 10 (v_max is 90), from the spawn to the goal, metering waits included; streams at these rates ran
#: with their slots nearly full and the queues about empty.
ROUTE_PACE_MPS = 50.0
#: A stream's aircraft aloft this many times its route's expected time (at :data:`ROUTE_PACE_MPS`) is removed: it
#: has been held far longer than any queue at the offered load explains, and its slot is better given to the next.
MAX_FLIGHT_ROUTES = 3.0


@dataclass
class _Plan:
    """A city draw's topology: the counts, and the corridors of each chain (the spine's events in order)."""

    corridors: int
    inflows: int
    goals: int
    start: int                       # inflows that merge at the spine's first corridor (1: one, through a chain)
    start_chains: list[int]          # corridors of each of them (0 allowed for a single start inflow)
    events: list[str]                # "merge", "branch", "rejoin", in spine order
    merge_chains: list[int]          # per "merge", its feeder chain's corridors
    branch_chains: list[int]         # per "branch", its corridors
    rejoin_sides: list[tuple[str, int]]   # per "rejoin": its second side's kind ("straight", "bump"), corridors a side
    end_chains: list[int]            # per goal at the end (one: none; two or three: each branch's corridors)
    spine: int                       # spine corridors
    event_joints: list[int] = field(default_factory=list)   # the spine joint (0-based) of each event


def _need(start: int, merges: int, branches: int, rejoins: int, end: int) -> int:
    """The fewest corridors a plan of these counts has: the spine's first and one after each event, one per
    feeder and branch, four per rejoin (two a side), one per end branch."""
    events = merges + branches + rejoins
    return 1 + events + (start if start > 1 else 0) + merges + branches + 4 * rejoins + (end if end > 1 else 0)


def fewest_corridors(space: "RandomNetworks") -> int:
    """The fewest corridors any plan of ``space``'s lowest counts needs (every inflow and goal where it costs
    least): :meth:`RandomNetworks.validate` refuses a ``city_corridors`` that cannot hold it."""
    n_in, n_g, n_rj = space.city_inflows[0], space.city_goals[0], space.city_rejoins[0]
    start, end = min(3, n_in), min(3, n_g)
    return _need(start, n_in - start, n_g - end, n_rj, end)


def _plan(space: "RandomNetworks", rng: np.random.Generator) -> _Plan:
    count = lambda r: int(rng.integers(r[0], r[1] + 1))    # noqa: E731
    for _ in range(1000):
        n_c, n_in, n_g, n_rj = (count(space.city_corridors), count(space.city_inflows), count(space.city_goals),
                                count(space.city_rejoins))
        start = 1 if n_in == 1 else int(rng.integers(1, min(3, n_in) + 1))
        end = int(rng.integers(1, min(3, n_g) + 1))
        need = _need(start, n_in - start, n_g - end, n_rj, end)
        if need <= n_c:
            break
    else:   # validate() makes sure the lowest counts fit, so a draw fits with a probability of a few % at least
        raise NetworkError("scenario random: no city plan fitted city_corridors in 1000 draws")
    merges, branches = n_in - start, n_g - end
    rejoin_b = ["bump" if rng.random() < 0.5 else "straight" for _ in range(n_rj)]
    events = ["merge"] * merges + ["branch"] * branches + ["rejoin"] * n_rj
    rng.shuffle(events)
    plan = _Plan(n_c, n_in, n_g, start, [1 if start > 1 else 0] * start, events, [1] * merges, [1] * branches,
                 [(b, 2) for b in rejoin_b], [1 if end > 1 else 0] * end, 1 + len(events))
    # The corridors left over, one at a time, to a chain drawn among those with room (the spine always has; a
    # rejoin's sides take two at once).
    left = n_c - need
    while left > 0:
        room: list[tuple[str, int]] = [("spine", 0)]
        room += [("start", j) for j, n in enumerate(plan.start_chains) if n < MAX_FEEDER]
        room += [("merge", j) for j, n in enumerate(plan.merge_chains) if n < MAX_FEEDER]
        room += [("branch", j) for j, n in enumerate(plan.branch_chains) if n < MAX_BRANCH]
        room += [("end", j) for j, n in enumerate(plan.end_chains) if 0 < n < MAX_BRANCH]
        if left > 1:
            room += [("rejoin", j) for j, (b, n) in enumerate(plan.rejoin_sides) if n + 1 in REJOIN_SIDES[b]]
        kind, j = room[int(rng.integers(len(room)))]
        left -= 2 if kind == "rejoin" else 1
        if kind == "spine":
            plan.spine += 1
        elif kind == "rejoin":
            b, n = plan.rejoin_sides[j]
            plan.rejoin_sides[j] = (b, n + 1)
        else:
            getattr(plan, f"{kind}_chains")[j] += 1
    joints = plan.spine - 1
    plan.event_joints = sorted(int(k) for k in rng.choice(joints, size=len(events), replace=False))
    return plan


def _fleet_counts(shares: list[float], aircraft: int) -> list[int]:
    """Aircraft of each inflow in a fleet of ``aircraft``: largest remainder, as the network scenario splits it."""
    exact = np.array(shares) * aircraft
    counts = np.floor(exact).astype(int)
    counts[np.argsort(-(exact - counts), kind="stable")[:aircraft - counts.sum()]] += 1
    return [int(k) for k in counts]


class _City:
    """One city draw's construction: corridors, goals and inflows in the form of a network file's content."""

    def __init__(self, space: "RandomNetworks", rng: np.random.Generator, config: EnvConfig) -> None:
        from .generator import _overlap, _rectangle, _unit, turn_end

        self.space, self.rng, self.config = space, rng, config
        self._unit, self._turn_end, self._rect, self._overlap = _unit, turn_end, _rectangle, _overlap
        self.tightest_m = tightest_turn_m(config)   # the least agile type's, where the fleet mixes types
        self.corridors: list[dict[str, Any]] = []
        self.goals: list[dict[str, Any]] = []
        self.inflows: list[dict[str, Any]] = []
        self._numbers: dict[str, int] = {}

    # --- drawing ---------------------------------------------------------------------------------------------
    def u(self, r: tuple[float, float]) -> float:
        return float(self.rng.uniform(r[0], r[1]))

    def radius(self) -> float:
        # At least the corridor's width: see the small draws (a tighter arc's entrance gate reaches past the exit).
        return max(self.u(self.space.radius_factor) * self.tightest_m, self.space.width_m)

    def turn(self, lo_deg: float | None = None) -> float:
        lo = self.space.turn_deg[0] if lo_deg is None else max(self.space.turn_deg[0],
                                                               min(lo_deg, self.space.turn_deg[1]))
        return math.radians(float(self.rng.uniform(lo, self.space.turn_deg[1])))

    def plain_turn(self, heading: float, ref: float, drift_deg: float) -> float:
        """A joint of a chain: straight on (0) with ``straight_probability``, else a turn either way, the way that
        keeps the heading within ``drift_deg`` of ``ref``."""
        if self.rng.random() < self.space.straight_probability:
            return 0.0
        t = self.turn() * (1.0 if self.rng.random() < 0.5 else -1.0)
        if abs(math.remainder(heading + t - ref, 2 * math.pi)) > math.radians(drift_deg):
            t = -t
        return t

    def side_pair(self, heading: float, ref: float) -> tuple[float, float]:
        """The turns of a split's (or a merge's) two routes: the spine's joint (straight, or a turn within the
        drift) and the side's, to the other side of it."""
        t = self.plain_turn(heading, ref, SPINE_DRIFT_DEG)
        if t == 0.0:
            return 0.0, self.turn(SIDE_OF_STRAIGHT_DEG) * (1.0 if self.rng.random() < 0.5 else -1.0)
        return t, -math.copysign(self.turn(), t)

    # --- building blocks -----------------------------------------------------------------------------------
    def new_id(self, prefix: str) -> str:
        self._numbers[prefix] = self._numbers.get(prefix, 0) + 1
        return f"{prefix}{self._numbers[prefix]}"

    def corridor(self, prefix: str, entrance: np.ndarray, heading: float, length: float) -> dict[str, Any]:
        c = {"id": self.new_id(prefix), "entrance_m": [round(float(entrance[0]), 1), round(float(entrance[1]), 1)],
             "heading_deg": round(math.degrees(math.remainder(heading, 2 * math.pi)), 3),
             "length_m": round(float(length), 1), "width_m": self.space.width_m,
             "_entrance": np.asarray(entrance, dtype=float), "_heading": heading, "_length": float(length)}
        self.corridors.append(c)
        return c

    def exit_of(self, c: dict[str, Any]) -> tuple[np.ndarray, float]:
        return c["_entrance"] + c["_length"] * self._unit(c["_heading"]), c["_heading"]

    def joint(self, exit_: np.ndarray, heading: float, turn: float) -> tuple[np.ndarray, float]:
        """The next entrance and heading after a joint: a straight gap, or the end of an arc of a drawn radius."""
        if turn == 0.0:
            return exit_ + self.u(self.space.straight_gap_m) * self._unit(heading), heading
        return self._turn_end(exit_, heading, turn, self.radius()), heading + turn

    def joint_back(self, entrance: np.ndarray, heading: float, turn: float) -> tuple[np.ndarray, float]:
        """The previous exit and heading before a joint into ``entrance``: the arc run backwards."""
        if turn == 0.0:
            return entrance - self.u(self.space.straight_gap_m) * self._unit(heading), heading
        h = heading - turn
        return entrance - self._turn_end(np.zeros(2), h, turn, self.radius()), h

    @staticmethod
    def link(a: dict[str, Any], b: dict[str, Any]) -> None:
        """``a`` leads into corridor ``b``."""
        a["next"] = b["id"]

    @staticmethod
    def split(a: dict[str, Any], probabilities: dict[str, float]) -> None:
        """``a`` splits into the corridors of ``probabilities`` (ids to the chance of each)."""
        a["next"] = probabilities

    def goal_after(self, c: dict[str, Any]) -> None:
        exit_, heading = self.exit_of(c)
        p = exit_ + self.u(self.space.goal_gap_m) * self._unit(heading)
        g = {"id": f"G{len(self.goals) + 1}", "position_m": [round(float(p[0]), 1), round(float(p[1]), 1)]}
        if self.space.metering_interval_s is not None:
            g["metering_interval_s"] = round(self.u(self.space.metering_interval_s), 1)
        self.goals.append(g)
        c["goal"] = g["id"]

    def chain(self, first_turn: float, exit_: np.ndarray, heading: float, n: int) -> list[dict[str, Any]]:
        """``n`` branch corridors forward from ``exit_``, the first through ``first_turn``, each linked to the next."""
        out: list[dict[str, Any]] = []
        turn, ref = first_turn, heading + first_turn
        for _ in range(n):
            entrance, heading = self.joint(exit_, heading, turn)
            c = self.corridor("B", entrance, heading, self.u(self.space.city_length_m))
            if out:
                self.link(out[-1], c)
            out.append(c)
            exit_, heading = self.exit_of(c)
            turn = self.plain_turn(heading, ref, CHAIN_DRIFT_DEG)
        return out

    def feeder(self, into: dict[str, Any], last_turn: float, n: int) -> None:
        """An inflow through ``n`` feeder corridors ending with ``last_turn`` into ``into``'s entrance (``n`` 0: the
        inflow spawns at ``into`` itself)."""
        first = into
        entrance, heading = into["_entrance"], into["_heading"]
        turn, ref = last_turn, into["_heading"] - last_turn
        for _ in range(n):
            exit_, heading = self.joint_back(entrance, heading, turn)
            length = self.u(self.space.city_length_m)
            entrance = exit_ - length * self._unit(heading)
            c = self.corridor("F", entrance, heading, length)
            self.link(c, first)
            first = c
            # Drawn as a forward turn would be, negated: the corridor before this one heads ``heading - turn``.
            turn = -self.plain_turn(heading, ref, CHAIN_DRIFT_DEG)
        self.inflows.append({"id": f"in{len(self.inflows) + 1}", "corridor": first["id"]})

    # --- the rejoin ----------------------------------------------------------------------------------------
    def _side(self, kind: str, n: int, sign: float, theta: float, exit_: np.ndarray, heading: float,
              along_m: float | None) -> tuple[list[tuple[np.ndarray, float, float]], np.ndarray, float] | None:
        """One side of a rejoin from the split corridor's exit ``exit_``: ``(entrance, heading, length)`` of each
        corridor, where it merges (the next spine corridor's entrance) and how far that is along the axis. A bump
        turns out by ``sign * theta`` and is solved back onto the axis; with ``along_m``, the side is solved to
        merge that far along (the first side's), else its free lengths are drawn. ``None``: a length outside
        ``city_length_m``."""
        lo, hi = self.space.city_length_m
        ax, nrm = self._unit(heading), self._unit(heading + math.pi / 2)
        if kind == "straight":
            gaps = [self.u(self.space.straight_gap_m) for _ in range(n + 1)]
            lengths = [self.u(self.space.city_length_m) for _ in range(n)]
            if along_m is not None:
                lengths[-1] = along_m - sum(gaps) - sum(lengths[:-1])
            if not all(lo <= v <= hi for v in lengths):
                return None
            out, s = [], gaps[0]
            for k, v in enumerate(lengths):
                out.append((exit_ + s * ax, heading, v))
                s += v + gaps[k + 1]
            return out, exit_ + s * ax, s
        t = sign * theta
        headings = [heading + t] + ([heading] if n == 3 else []) + [heading - t]
        turns = [t] + ([-t, -t] if n == 3 else [-2 * t]) + [t]
        radii = [self.radius() for _ in turns]
        chords = [self._turn_end(np.zeros(2), h0, dt, r)
                  for h0, dt, r in zip([heading] + headings, turns, radii)]
        c_lat = float(sum(c @ nrm for c in chords))
        c_al = float(sum(c @ ax for c in chords))
        # Back onto the axis: the converging corridor's length makes good the lateral offset of the arcs and the
        # diverging corridor.
        delta = c_lat / math.sin(t)
        cos_t = math.cos(theta)
        if n == 2:
            l1 = self.u(self.space.city_length_m) if along_m is None else ((along_m - c_al) / cos_t - delta) / 2.0
            lengths = [l1, l1 + delta]
        else:
            l1 = self.u(self.space.city_length_m)
            lp = self.u(self.space.city_length_m) if along_m is None else along_m - c_al - (2 * l1 + delta) * cos_t
            lengths = [l1, lp, l1 + delta]
        if not all(lo <= v <= hi for v in lengths):
            return None
        out, p = [], exit_
        for k, (h, v) in enumerate(zip(headings, lengths)):
            p = p + chords[k]
            out.append((p, h, v))
            p = p + v * self._unit(h)
        merge = p + chords[-1]
        return out, merge, float((merge - exit_) @ ax)

    def _clear(self, sides: list[list[tuple[np.ndarray, float, float]]]) -> bool:
        """The two sides clear each other: no corridor of one overlaps one of the other, except siblings at the
        split near the split (the later half of either clears the other whole) and siblings at the merge near the
        merge (likewise the earlier half), so that the two routes run apart between."""
        half = 0.5 * self.space.width_m
        a, b = sides
        box = lambda c, lo, hi: self._rect(c[0], c[1], (lo * c[2], hi * c[2]), half)   # noqa: E731
        for i, x in enumerate(a):
            for j, y in enumerate(b):
                if i == 0 and j == 0:
                    pairs = [((0.5, 1.0), (0.0, 1.0)), ((0.0, 1.0), (0.5, 1.0))]
                elif i == len(a) - 1 and j == len(b) - 1:
                    pairs = [((0.0, 0.5), (0.0, 1.0)), ((0.0, 1.0), (0.0, 0.5))]
                else:
                    pairs = [((0.0, 1.0), (0.0, 1.0))]
                if any(self._overlap(box(x, *rx), box(y, *ry)) for rx, ry in pairs):
                    return False
        return True

    def rejoin(self, here: dict[str, Any], kind_b: str, n: int) -> dict[str, Any]:
        """The two sides of a rejoin after ``here``, ``n`` corridors each, and the spine corridor they merge into
        (returned). The side with a free length along the axis is drawn first (a straight side, else either
        bump); the other is solved to merge where it does."""
        exit_, heading = self.exit_of(here)
        floor = BESIDE_STRAIGHT_TURN_DEG if kind_b == "straight" else REJOIN_MIN_TURN_DEG
        hi_deg = 0.5 * self.space.turn_deg[1]   # the bump's middle joint turns twice its angle
        lo_deg = min(max(self.space.turn_deg[0], floor), hi_deg)
        for _ in range(REJOIN_TRIES):
            sign = 1.0 if self.rng.random() < 0.5 else -1.0
            theta = [math.radians(float(self.rng.uniform(lo_deg, hi_deg))) for _ in range(2)]
            first = self._side(kind_b, n, -sign, theta[1], exit_, heading, None)
            if first is None:
                continue
            second = self._side("bump", n, sign, theta[0], exit_, heading, first[2])
            if second is None or not self._clear([second[0], first[0]]):
                continue
            break
        else:
            raise NetworkError(f"scenario random: a rejoin did not close within city_length_m in {REJOIN_TRIES} "
                               "draws")
        merge_into = self.corridor("T", second[1], heading, self.u(self.space.city_length_m))
        firsts = []
        for side, _, _ in (second, first):
            made = [self.corridor("R", e, h, v) for e, h, v in side]
            for x, y in zip(made, made[1:]):
                self.link(x, y)
            self.link(made[-1], merge_into)
            firsts.append(made[0]["id"])
        self.split(here, dict(zip(firsts, _shares(2))))
        return merge_into

    # --- the whole ---------------------------------------------------------------------------------------
    def build(self, plan: _Plan) -> None:
        space = self.space
        heading0 = float(self.rng.uniform(-math.pi, math.pi))
        t1 = self.corridor("T", np.zeros(2), heading0, self.u(space.city_length_m))
        if plan.start == 1:
            self.feeder(t1, self.plain_turn(heading0, heading0, CHAIN_DRIFT_DEG), plan.start_chains[0])
        else:
            for turn, n in zip(_fan(self, plan.start), plan.start_chains):
                self.feeder(t1, turn, n)
        spine = [t1]
        events = dict(zip(plan.event_joints, plan.events))
        merges, branches, rejoins = iter(plan.merge_chains), iter(plan.branch_chains), iter(plan.rejoin_sides)
        for k in range(plan.spine - 1):
            here = spine[-1]
            exit_, heading = self.exit_of(here)
            event = events.get(k, "plain")
            if event == "rejoin":
                spine.append(self.rejoin(here, *next(rejoins)))
                continue
            if event == "plain":
                turn, side = self.plain_turn(heading, heading0, SPINE_DRIFT_DEG), 0.0
            else:
                turn, side = self.side_pair(heading, heading0)
            entrance, h = self.joint(exit_, heading, turn)
            nxt = self.corridor("T", entrance, h, self.u(space.city_length_m))
            spine.append(nxt)
            if event == "merge":
                self.link(here, nxt)
                self.feeder(nxt, side, next(merges))
            elif event == "branch":
                branch = self.chain(side, exit_, heading, next(branches))
                self.goal_after(branch[-1])
                # Shares by the goals each way, so every goal takes about as much of the traffic.
                onward = sum(1 for j in plan.event_joints if j > k and events[j] == "branch") + len(plan.end_chains)
                p = round(1.0 / (1 + onward), 6)
                self.split(here, {nxt["id"]: round(1.0 - p, 6), branch[0]["id"]: p})
            else:
                self.link(here, nxt)
        last = spine[-1]
        if len(plan.end_chains) == 1:
            self.goal_after(last)
        else:
            exit_, heading = self.exit_of(last)
            firsts = []
            for turn, n in zip(_fan(self, len(plan.end_chains)), plan.end_chains):
                branch = self.chain(turn, exit_, heading, n)
                self.goal_after(branch[-1])
                firsts.append(branch[0]["id"])
            self.split(last, dict(zip(firsts, _shares(len(firsts)))))

    def spawns(self, aircraft: int) -> None:
        """Shares and spawn areas: each area as deep as holds its inflow's aircraft at separation (the small
        draws' depth at least)."""
        from .generator import _lattice_size

        space, sep = self.space, self.config.separation_m
        shares = _shares(len(self.inflows))
        for f, share, k in zip(self.inflows, shares, _fleet_counts(shares, aircraft)):
            depth = space.spawn_depth_m
            lat = (-0.5 * space.spawn_width_m, 0.5 * space.spawn_width_m)
            while _lattice_size((-space.spawn_gap_m - depth, -space.spawn_gap_m), lat, sep) < k:
                depth += SPAWN_DEPTH_STEP_M
            f["share"] = share
            f["spawn"] = {"gap_m": space.spawn_gap_m, "depth_m": round(depth, 1), "width_m": space.spawn_width_m,
                          "heading_noise_rad": space.spawn_heading_noise_rad}


def _fan(city: _City, n: int) -> list[float]:
    """The turns of ``n`` routes that fan out (a split) or in (a merge), as the small draws': one each way, and
    straight on for a third, whose side turns are then at least 60 deg."""
    if n == 1:
        return [0.0]
    side = lambda: city.turn(None if n == 2 else SIDE_OF_STRAIGHT_DEG)    # noqa: E731
    return [side(), -side()] if n == 2 else [side(), 0.0, -side()]


def _shares(n: int) -> list[float]:
    out = [round(1.0 / n, 6)] * (n - 1)
    return out + [round(1.0 - sum(out), 6)]


def city_mapping(space: "RandomNetworks", rng: np.random.Generator, config: EnvConfig
                 ) -> tuple[dict[str, Any], str]:
    """One city draw (unchecked): the content of a network file without its name and episode, and the words for
    its head line.

    :raises NetworkError: a rejoin that did not close (the draw is tried again).
    """
    plan = _plan(space, rng)
    city = _City(space, rng, config)
    city.build(plan)
    city.spawns(space.aircraft)
    corridors = [{k: v for k, v in c.items() if not k.startswith("_")} for c in city.corridors]
    words = (f"a city of {plan.corridors} corridors: {plan.inflows} inflow(s), {len(plan.events)} event(s) on a "
             f"spine of {plan.spine} ({', '.join(plan.events) or 'none'}), {plan.goals} goal(s)")
    return {"corridors": corridors, "goals": city.goals, "inflows": city.inflows}, words


# --- streams -------------------------------------------------------------------------------------------------
def _route_tables(net: Network) -> tuple[np.ndarray, np.ndarray]:
    """Per corridor, ``(G,)`` the chance of ending at each goal and the expected distance to the goal, m (from its
    entrance along its corridors, the joints' chords and the last exit's gap to the goal)."""
    n, n_g = len(net.corridors), len(net.goals)
    p = np.full((n, n_g), np.nan)
    dist = np.full(n, np.nan)

    def visit(c: int) -> None:
        if not np.isnan(dist[c]):
            return
        succ, cor = net.successors[c], net.corridors[c]
        if succ.goal is not None:
            p[c] = np.eye(n_g)[succ.goal]
            dist[c] = cor.length_m + float(np.hypot(*(net.goals[succ.goal].position - cor.exit)))
            return
        p[c], dist[c] = 0.0, cor.length_m
        for k, q in zip(succ.corridors, succ.probabilities):
            visit(k)
            p[c] += q * p[k]
            dist[c] += q * (float(np.hypot(*(net.corridors[k].entrance - cor.exit))) + dist[k])

    for c in range(n):
        visit(c)
    return p, dist


def inflow_routes(net: Network) -> tuple[np.ndarray, np.ndarray]:
    """``(F, G)`` each inflow's chance of ending at each goal and ``(F,)`` its expected route length, m, from the
    middle of its spawn area."""
    p, dist = _route_tables(net)
    rows = [f.corridor for f in net.inflows]
    upstream = np.array([f.spawn.gap_m + 0.5 * f.spawn.depth_m for f in net.inflows])
    return p[rows], dist[rows] + upstream


def capacity_per_h(net: Network, config: EnvConfig, slots: int) -> float:
    """Aircraft an hour per inflow (the same at each) at which the network's binding limit is reached: the busiest
    goal's metering (``3600 / interval`` accepted an hour; no limit where it is 0) or the slots (Little's law:
    the rates times the expected route times at :data:`ROUTE_PACE_MPS` fill ``slots``)."""
    p, length = inflow_routes(net)
    intervals = np.array([config.metering_interval_s if g.metering_interval_s is None else g.metering_interval_s
                          for g in net.goals])
    per_goal = p.sum(axis=0)                  # aircraft an hour at each goal, per aircraft an hour at each inflow
    metered = (intervals > 0) & (per_goal > 0)
    by_goal = float(np.min(3600.0 / intervals[metered] / per_goal[metered])) if metered.any() else math.inf
    by_slots = slots * 3600.0 / float(np.sum(length / ROUTE_PACE_MPS))
    return min(by_goal, by_slots)


def network_load(net: Network, config: EnvConfig) -> float:
    """The load a stream network's rates put on its binding limit (:func:`capacity_per_h` for its slots): the
    busiest inflow's rate over the capacity per inflow."""
    if not net.is_stream or net.aircraft is None:
        raise ValueError(f"network {net.name}: not a stream with slots (rate_per_hour, episode.aircraft)")
    return max(f.rate_per_hour for f in net.inflows) / capacity_per_h(net, config, net.aircraft)


def as_stream(doc: dict[str, Any], net: Network, config: EnvConfig, slots: int, load: float, episode_s: float
              ) -> None:
    """Turn a drawn fixed fleet's file content ``doc`` (parsed: ``net``) into a stream at ``load`` times the
    capacity (:func:`capacity_per_h`), in ``slots`` slots, for ``episode_s``; aircraft aloft
    :data:`MAX_FLIGHT_ROUTES` times their longest expected route time are removed."""
    rate = max(round(load * capacity_per_h(net, config, slots), 1), 0.1)
    doc["inflows"] = [{("rate_per_hour" if k == "share" else k): (rate if k == "share" else v) for k, v in f.items()}
                      for f in doc["inflows"]]
    _, length = inflow_routes(net)
    max_flight = math.ceil(MAX_FLIGHT_ROUTES * float(length.max()) / ROUTE_PACE_MPS / 10.0) * 10.0
    doc["episode"] = {"aircraft": slots, "episode_s": episode_s, "max_flight_s": max_flight}
