"""A decentralised sequencing controller: entrance slots from the spawn on, lanes across the gate, car-following
inside, and path stretching when slowing down is not enough.

It flies from the observation alone (the ego features and the graph nodes of the aircraft it senses), like a
policy, and every aircraft runs the same rule on what it senses, so no central scheduler is needed:

1. **Lanes.** It aims at the point of the entrance gate level with its own lateral offset, clamped to
   ``lane_half_width_m``, instead of the gate's centre, and keeps that offset inside. Traffic converging from a wide
   spawn area then uses two lanes near the walls and the space between.
2. **Slots.** Before the gate it orders itself and every sensed aircraft by distance to its own aim point (the
   same order for everyone who senses the same set) and schedules gate times greedily: the earliest time at full
   speed, but at least one spacing interval after every earlier aircraft whose lane is closer than the wanted
   spacing. Aircraft already inside hold slots in the past. Its own slot gives the closing speed it needs.
3. **Car-following.** A smooth law (IDM, Treiber et al. 2000) on the along-axis gap to the nearest aircraft ahead in
   a conflicting lane, in every phase: the wanted gap is the spacing at that lateral offset plus a time headway.
4. **Stretching.** When even the minimum speed would reach the gate before its slot, it turns off the direct line
   by the angle whose cosine brings the closing speed down to what the slot needs.

Its limits under the paper's agility (-1 m/s^2, 0.075 rad/s) are physical: a gap that is short a few hundred
metres before the gate cannot be opened there, which is why the slots start at the spawn.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..sim.config import EnvConfig
from ..sim.geometry import wrap_angle
from ..sim.observation import ObservationLayout
from ..sim.scenario import Phase
from .ego import CorridorView
from .params import ControllerParams


@dataclass
class SequencerController:
    """Map observations ``(B, size)`` to actions ``(B, 2)`` in ``[-1, 1]``.

    :param config: the env's configuration (scales, limits, the separation minimum).
    :param layout: the env's observation layout; it needs the sequencing node features (version 2).
    :param margin_m: spacing wanted beyond ``config.separation_m``, m.
    :param headway_s: time headway added to the wanted gap inside a corridor, s.
    :param lane_half_width_m: largest lateral offset aimed at; default: half the width less ``lane_inset_m``.
    :param lane_inset_m: the lanes' distance from the walls. This and the other ``None`` defaults come from the
        config (:class:`~corridorsb3.control.params.ControllerParams`).
    :param two_lanes: aim at one of two lanes, at plus or minus ``lane_half_width_m`` on the side the aircraft
        comes from (they are then more than the separation apart); otherwise at the offset itself, clamped.
    :param lane_clearance_m: aircraft at least this far apart across the axis do not space along it. Default:
        all do, since lanes are not held tightly enough under the paper's turn rate (340 m raised I% at single/3
        from 4.9 to 10.8 % in ``benchmarks/specs/sequencer-lane-clearance.yaml``, 40 episodes of eval seed 11).
    :param lookahead_m: carrot distance along the lane, m.
    :param turn_gain_rad: heading error at which the turn command saturates.
    :param speed_gain_s: time constant of the speed loop before the gate, s.
    :param max_stretch_rad: the largest heading offset used to lengthen the path.
    :param transition_speed_mps: speed cap inside a corridor that is not the last of the route (the turn into
        the next corridor needs it).
    :param slot_horizon_m: aircraft farther than this behind on the route are not scheduled.
    :param slot_speed_mps: the least speed a slot interval assumes of the aircraft ahead after the gate: a
        slowed leader speeds up inside, and intervals at its gate speed would cascade into ever later slots.
    :param far_off_width_fraction: before the gate, farther off the lane than this share of the width, aim at
        the entrance itself.
    """

    config: EnvConfig
    layout: ObservationLayout
    margin_m: float = 200.0
    headway_s: float = 0.0
    lane_half_width_m: float | None = None
    lane_inset_m: float | None = None
    lookahead_m: float | None = None
    turn_gain_rad: float = 0.3
    speed_gain_s: float = 4.0
    max_stretch_rad: float = 1.2
    transition_speed_mps: float | None = None
    slot_horizon_m: float = 4000.0
    slot_speed_mps: float | None = None
    two_lanes: bool = True
    lane_clearance_m: float = float("inf")
    far_off_width_fraction: float | None = None

    def __post_init__(self) -> None:
        if "route_ahead" not in self.layout.node_slices:
            raise ValueError("the sequencer needs observation layout 2 (the sequencing node features)")
        derived = ControllerParams.from_config(self.config)
        for name in ("lane_inset_m", "lookahead_m", "transition_speed_mps", "slot_speed_mps",
                     "far_off_width_fraction"):
            if getattr(self, name) is None:
                setattr(self, name, getattr(derived, name))

    def _spacing_at(self, dlat: np.ndarray, spacing: float) -> np.ndarray:
        """Along-axis spacing wanted to an aircraft ``dlat`` m across: ``spacing`` on the same line, none from
        ``lane_clearance_m`` across (a parallel lane is separated by itself), the circle in between."""
        return np.where(dlat < self.lane_clearance_m, np.sqrt(np.maximum(spacing ** 2 - dlat ** 2, 0.0)), 0.0)

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        cfg, ac = self.config, self.config.aircraft
        view = CorridorView.of(obs, cfg, self.layout)
        length, width, s, lat, psi = view.length, view.width, view.s, view.lat, view.psi
        phase, final, v = view.phase, view.final, view.v
        approach = phase == Phase.APPROACH
        to_goal = (phase == Phase.DEPARTED) & final
        own = view.limits   # the ego's limits; the others' speeds are bounded by the fleet's (config.aircraft)

        # Others in this corridor's frame: positions, velocities, lanes.
        c, sn = np.cos(psi)[:, None], np.sin(psi)[:, None]
        rvel = view.rel_vel
        s_j, lat_j = view.s_j, view.lat_j
        vx_b, vy_b = v[:, None] + rvel[..., 0], rvel[..., 1]             # their velocity, my body frame
        vs_j = vx_b * c - vy_b * sn
        speed_j = np.maximum(np.hypot(vx_b, vy_b), ac.v_min_mps)
        ahead = view.route_ahead
        is_air = view.aircraft & (ahead > -self.slot_horizon_m)

        lane = (0.5 * width - self.lane_inset_m) if self.lane_half_width_m is None else np.full_like(width, self.lane_half_width_m)
        lane = np.maximum(lane, 0.0)
        if self.two_lanes:
            aim, aim_j = np.where(lat >= 0, lane, -lane), np.where(lat_j >= 0, lane[:, None], -lane[:, None])
        else:
            aim, aim_j = np.clip(lat, -lane, lane), np.clip(lat_j, -lane[:, None], lane[:, None])
        spacing = cfg.separation_m + self.margin_m

        # 2. Slots at the gate (approach only): greedy over aircraft sorted by distance to their aim points.
        before_j = is_air & (s_j < 0)
        inside_j = is_air & (s_j >= 0) & (s_j <= length[:, None]) & (np.abs(lat_j) <= 0.5 * width[:, None])
        d_self = np.hypot(np.minimum(s, 0.0), lat - aim)
        d_j = np.hypot(np.minimum(s_j, 0.0), lat_j - aim_j)
        earliest = np.concatenate([(d_self / own.v_max_mps)[:, None],
                                   np.where(before_j, d_j / ac.v_max_mps,
                                            np.where(inside_j, -s_j / np.maximum(vs_j, ac.v_min_mps), np.nan))],
                                  axis=1)                                # (B, 1 + K), nan: not scheduled
        key = np.concatenate([d_self[:, None], np.where(before_j, d_j, np.where(inside_j, -s_j, np.inf))], axis=1)
        lanes = np.concatenate([aim[:, None], aim_j], axis=1)
        speeds = np.maximum(np.concatenate([v[:, None], speed_j], axis=1), self.slot_speed_mps)
        order = np.argsort(key, axis=1, kind="stable")
        rows = np.arange(s.shape[0])[:, None]
        e_sorted, l_sorted, v_sorted = earliest[rows, order], lanes[rows, order], speeds[rows, order]
        slot = np.full(e_sorted.shape, np.nan)
        for k in range(e_sorted.shape[1]):
            t = e_sorted[:, k].copy()
            for p in range(k):
                need = self._spacing_at(np.abs(l_sorted[:, p] - l_sorted[:, k]), spacing)
                later = slot[:, p] + need / v_sorted[:, p]
                t = np.where(np.isfinite(later) & (need > 0), np.fmax(t, later), t)
            slot[:, k] = np.where(np.isnan(e_sorted[:, k]), np.nan, t)
        own_slot = slot[rows[:, 0], np.argmax(order == 0, axis=1)]
        with np.errstate(divide="ignore", invalid="ignore"):
            v_slot = np.where(own_slot > 0, d_self / own_slot, own.v_max_mps)

        # 3. Car-following on the along-axis gap to the nearest leader in a conflicting lane.
        dlat = np.abs(lat_j - lat[:, None])
        need_j = self._spacing_at(dlat, spacing)
        gap = s_j - s[:, None]
        leads = is_air & (ahead > 0) & (gap > 0) & (need_j > 0)
        gap_free = np.where(leads, gap - need_j + cfg.separation_m, np.inf)  # gap measured from the spacing
        lead_k = np.argmin(gap_free, axis=1)
        g = gap_free[rows[:, 0], lead_k]
        v_lead = vs_j[rows[:, 0], lead_k]
        v0 = np.where((phase == Phase.INSIDE) & ~final, np.minimum(self.transition_speed_mps, own.v_max_mps),
                      own.v_max_mps)
        a_hi, b = own.a_max_mps2, -own.a_min_mps2
        want = cfg.separation_m + v * self.headway_s + v * (v - v_lead) / (2.0 * np.sqrt(a_hi * b))
        with np.errstate(divide="ignore", invalid="ignore"):
            interaction = np.where(np.isfinite(g), (np.maximum(want, 0.0) / np.maximum(g, 1.0)) ** 2, 0.0)
        a_idm = a_hi * (1.0 - (v / v0) ** 4 - interaction)
        a_slot = (np.clip(v_slot, own.v_min_mps, v0) - v) / self.speed_gain_s
        accel = np.where(approach, np.minimum(a_slot, a_idm), a_idm)
        u_accel = np.clip((accel - own.a_min_mps2) / (own.a_max_mps2 - own.a_min_mps2) * 2.0 - 1.0, -1.0, 1.0)

        # 1. and 4. Steering: a carrot on the lane; before the gate, stretched when the slot is later than v_min
        # can make it.
        carrot = s + np.maximum(self.lookahead_m, np.abs(lat - aim))
        far_off = approach & (np.abs(lat - aim) > self.far_off_width_fraction * width)
        carrot = np.where(far_off, np.minimum(carrot, 0.0), carrot)
        desired = np.arctan2(aim - lat, carrot - s)
        with np.errstate(invalid="ignore"):
            ratio = np.clip(v_slot / own.v_min_mps, 0.0, 1.0)
        stretch = np.where(approach & (s < -cfg.separation_m), np.minimum(np.arccos(ratio), self.max_stretch_rad),
                           0.0)
        side = np.where(lat >= 0, 1.0, -1.0)                                 # turn outwards, away from the axis
        desired = desired + side * stretch
        err = wrap_angle(desired - psi)
        goal = view.goal
        err = np.where(to_goal, np.arctan2(goal[:, 1], goal[:, 0]), err)
        turn = np.clip(err / self.turn_gain_rad, -1.0, 1.0)
        return np.stack([turn, u_accel], axis=1).astype(np.float32)
