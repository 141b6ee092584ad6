"""What a network asks of the aircraft and of the observation: the plausibility warnings (``corridorsb3 networks
check``) and the check that everything an aircraft senses of it stays within what the observation encodes."""

from __future__ import annotations

import math

import numpy as np

from .config import EnvConfig
from .geometry import Corridor, rotate
from .network import Network, NetworkError


#: A gap from a corridor's exit to the next one's entrance longer than this many turn radii at full speed, plus the
#: separation, is flagged: a joined route turns within about one radius (paper preset: 1.2 km).
GAP_WARNING_TURN_RADII = 3.0



def _types(net: Network, config: EnvConfig) -> tuple:
    """The aircraft types the network's aircraft fly (the env's and its inflows' mixes)."""
    from .aircraft_types import TypeTable

    return TypeTable.of(config, [dict(f.aircraft) or None for f in net.inflows]).flown

def plausibility_warnings(net: Network, config: EnvConfig, source: str | None = None) -> list[str]:
    """What a file may not mean, one line each (warnings, not errors: the file is valid): a ``heading_rad`` beyond
    2 pi (degrees under the radians key?), and a gap between an exit and the next entrance longer than
    :data:`GAP_WARNING_TURN_RADII` turn radii at full speed plus the separation (a misplaced corridor?).

    :param source: how the file is named in the lines, as errors name it (default: its ``name``).
    """
    import yaml

    who = source or net.name
    out = []
    try:
        raw = yaml.safe_load(net.text).get("corridors", [])
    except (yaml.YAMLError, AttributeError):
        raw = []
    for k, c in enumerate(raw if isinstance(raw, list) else []):
        h = c.get("heading_rad") if isinstance(c, dict) else None
        if isinstance(h, (int, float)) and not isinstance(h, bool) and abs(h) > 2 * math.pi:
            out.append(f"network {who}: corridors[{k}].heading_rad is {h:g}, beyond 2 pi: degrees under the "
                       f"radians key? (heading_deg takes degrees)")
    types = _types(net, config)
    # The widest turn at full speed over the types flown: the least agile aircraft sets the warning.
    limit = GAP_WARNING_TURN_RADII * max(t.v_max_mps / t.omega_max_radps for t in types) + config.separation_m
    for a, b, _ in net.route_edges():
        if b is None:
            continue
        gap = float(np.hypot(*(net.corridors[b].entrance - net.corridors[a].exit)))
        if gap > limit:
            out.append(f"network {who}: the exit of {net.corridor_ids[a]!r} is {gap / 1000:.1f} km from the "
                       f"entrance of {net.corridor_ids[b]!r}, which follows it: more than {GAP_WARNING_TURN_RADII:g} "
                       f"turn radii plus the separation ({limit / 1000:.1f} km); a misplaced corridor?")
    if net.is_stream:
        out += _stream_warnings(net, config, who)
    return out


def _stream_warnings(net: Network, config: EnvConfig, who: str) -> list[str]:
    """A stream offered more than its metered goals accept, or more aircraft aloft than its slots (Little's law: each
    inflow's rate times the time at ``v_max`` along its shortest route's corridors bounds the aircraft aloft from
    below)."""
    out = []
    intervals = [config.metering_interval_s if g.metering_interval_s is None else g.metering_interval_s
                 for g in net.goals]
    if all(i > 0 for i in intervals):
        accept = sum(3600.0 / i for i in intervals)
        if net.offered_per_h > accept:
            out.append(f"network {who}: the inflows offer {net.offered_per_h:g} aircraft/h, more than the goals' "
                       f"metering accepts ({accept:g}/h); the queues will grow")
    # The shortest corridor length from each corridor to a goal (relaxed until it holds: lengths are positive).
    shortest = np.full(len(net.corridors), np.inf)
    for _ in range(len(net.corridors)):
        for c, succ in enumerate(net.successors):
            onward = 0.0 if succ.goal is not None else min(shortest[k] for k in succ.corridors)
            shortest[c] = min(shortest[c], net.corridors[c].length_m + onward)
    fastest = max(t.v_max_mps for t in _types(net, config))   # a lower bound on the aircraft aloft, for any mix
    aloft = sum(f.rate_per_hour / 3600.0 * shortest[f.corridor] / fastest for f in net.inflows)
    if net.aircraft is not None and aloft > net.aircraft:
        out.append(f"network {who}: at the offered rates about {aloft:.0f} aircraft are aloft at once even at v_max "
                   f"along the corridors, more than its {net.aircraft} slots (episode.aircraft); the queues will grow")
    return out


def check_observable(net: Network, config: EnvConfig, name: str,
                     spawn_boxes: list[tuple[tuple[float, float], tuple[float, float]]] | None = None) -> None:
    """Every state the network's layout implies is encoded without clipping: the observation clips each feature to
    ``+-observation.clip``, and the controllers decode the features linearly, so a clipped one would be a wrong
    state. Checked: each corridor's size (``L, w / position_scale_m``); the spawn areas in their corridor's frame
    each exit in the next corridor's frame and each goal in its last corridor's (``s / L``, ``(L - s) / L``,
    ``lat / w``, counting the width of the gate the aircraft comes through); and the distance from each spawn area
    and exit to the goals (``/ position_scale_m``). An aircraft that flies far past its goal can still leave that
    range: no layout bounds a flight.

    :param spawn_boxes: per inflow, where aircraft start (``(s range, lat range)`` in its corridor's frame)
        instead of its spawn area (the authors' spawn: :func:`~corridorsb3.sim.scenario.authors_spawn_box`).
    :raises NetworkError: one line naming the corridor, the feature and the limit.
    """
    clip, scale = config.observation.clip, config.observation.position_scale_m

    def fail(what: str, value: float, fix: str) -> NetworkError:
        return NetworkError(f"network {name}: {what} would be encoded as {value:.3g}, beyond the observation's clip "
                            f"of +-{clip:g} (observation.clip); {fix}")

    if clip <= 1.0:
        raise NetworkError(f"network {name}: observation.clip {clip:g} cannot encode a corridor's own exit "
                           "((L - s) / L is 1 at its entrance); use a clip above 1 (default 10)")

    def in_frame(c: Corridor, points: np.ndarray, slack_m: float, cid: str, where: str) -> None:
        rel = points - c.entrance
        ax = np.array([np.cos(c.heading_rad), np.sin(c.heading_rad)])
        s_signed = rel @ ax
        # s / L and (L - s) / L at the points, each moved by the slack either way along the axis: upstream of the
        # entrance (L - s) / L is the larger, downstream of it s / L.
        up = max(0.0, -(float(s_signed.min()) - slack_m))        # farthest upstream of the entrance, m
        down = max(0.0, float(s_signed.max()) + slack_m)         # farthest downstream of the entrance, m
        lat = np.abs(rel @ np.array([-ax[1], ax[0]])) + slack_m
        if (c.length_m + up) / c.length_m > clip:
            raise fail(f"{where}, {up:.0f} m upstream of corridor {cid!r} (length {c.length_m:g} m): its distance "
                       "to the exit (L - s) / L", (c.length_m + up) / c.length_m,
                       f"make {cid!r} at least {math.ceil(up / (clip - 1))} m long, or bring {where} nearer")
        if down / c.length_m > clip:
            raise fail(f"{where}, {down:.0f} m past the entrance of corridor {cid!r} (length {c.length_m:g} m): its "
                       "distance from the entrance s / L", down / c.length_m,
                       f"make {cid!r} at least {math.ceil(down / clip)} m long, or bring {where} nearer")
        if lat.max() / c.width_m > clip:
            raise fail(f"{where}, {lat.max():.0f} m across corridor {cid!r} (width {c.width_m:g} m): its lateral "
                       "offset lat / w", float(lat.max() / c.width_m),
                       f"make {cid!r} at least {math.ceil(lat.max() / clip)} m wide, or bring {where} nearer its axis")

    goals = np.array([g.position for g in net.goals]).reshape(-1, 2)

    def reachable_goals(corridor: int) -> list[int]:
        """The goals an aircraft in ``corridor`` may be sent to (its own goal feature carries one of them; others
        are seen only within the sensing radius)."""
        out, seen, stack = set(), set(), [corridor]
        while stack:
            k = stack.pop()
            if k in seen:
                continue
            seen.add(k)
            if net.successors[k].goal is not None:
                out.add(net.successors[k].goal)
            stack += list(net.successors[k].corridors)
        return sorted(out)

    def next_gates(corridor: int) -> np.ndarray:
        """Layout 3's next gates of an aircraft in ``corridor``: its successors' exits, or its goal."""
        s = net.successors[corridor]
        out = [net.corridors[k].exit for k in s.corridors] + ([goals[s.goal]] if s.goal is not None else [])
        return np.array(out).reshape(-1, 2)

    def to_goals(points: np.ndarray, corridor: int, where: str) -> None:
        if config.observation.layout >= 3:   # no goal feature: the next gate, one or two corridors on, instead
            ahead = next_gates(corridor)
            far = float(np.hypot(*(points[:, None, :] - ahead[None, :, :]).reshape(-1, 2).T).max()) / scale
            if far > clip:
                raise fail(f"the next gates, seen from {where}", far, f"keep corridors and their gaps within "
                           f"{clip * scale:.0f} m, or raise observation.position_scale_m")
            return
        own = goals[reachable_goals(corridor)]
        far = float(np.hypot(*(points[:, None, :] - own[None, :, :]).reshape(-1, 2).T).max()) / scale
        if far > clip:
            raise fail(f"the goals, seen from {where}", float(far), f"keep each goal within {clip * scale:.0f} m "
                       "of where aircraft bound for it fly, fly observation.layout 3 (the route ahead, no goal feature), or "
                       "raise observation.position_scale_m")

    for cid, c in zip(net.corridor_ids, net.corridors):
        for value, what in ((c.length_m, "length"), (c.width_m, "width")):
            if value / scale > clip:
                raise fail(f"corridor {cid!r}'s {what} {value:g} m", value / scale,
                           f"keep it within {clip * scale:.0f} m, or raise observation.position_scale_m")
    for j, f in enumerate(net.inflows):
        c, a = net.corridors[f.corridor], f.spawn
        s_range, lat_range = (a.s_range, a.lat_range) if spawn_boxes is None else spawn_boxes[j]
        corners = np.array([[s_, l_] for s_ in s_range for l_ in lat_range])
        world = c.entrance + rotate(corners, c.heading_rad)
        in_frame(c, world, 0.0, net.corridor_ids[f.corridor], f"the spawn area of inflow {f.id!r}")
        to_goals(world, f.corridor, f"the spawn area of inflow {f.id!r}")
    for a, b, g in net.route_edges():
        if b is None:   # after the last exit, the goal in the last corridor's frame
            in_frame(net.corridors[a], goals[g][None, :], 0.0, net.corridor_ids[a], f"goal {net.goal_ids[g]!r}")
            continue
        exit_ = net.corridors[a].exit[None, :]
        in_frame(net.corridors[b], exit_, 0.5 * net.corridors[a].width_m, net.corridor_ids[b],
                 f"the exit of {net.corridor_ids[a]!r}")
        to_goals(exit_, b, f"the exit of {net.corridor_ids[a]!r}")
