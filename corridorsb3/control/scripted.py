"""A non-learned controller that flies from observations alone, like a policy.

It chases a carrot on the current corridor's extended centreline (so it lines up before the entrance and
tracks the centreline inside), flies to the goal after the last exit, and keeps spacing by slowing down when an
aircraft ahead along the corridor axis is closer than ``gap_factor * separation``. It is the scripted baseline
of the evaluation and the controller of the quick-start demo.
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
class ScriptedController:
    """Map observations ``(B, size)`` to actions ``(B, 2)`` in ``[-1, 1]``.

    :param config: the env's configuration (for scales and limits).
    :param layout: the env's observation layout.
    :param lookahead_m: carrot distance ahead along the centreline; ``None``: from the config
        (:class:`~corridorsb3.control.params.ControllerParams`, as are the other ``None`` defaults).
    :param turn_gain_rad: heading error at which the turn command saturates.
    :param slow_turn_rad: beyond this heading error the aircraft flies at minimum speed, to turn tighter.
    :param gap_factor: desired spacing in route progress to the aircraft ahead, in separation minima.
    :param transition_speed_mps: speed held inside a corridor that is not the last of the route, so that the
        turn into the next one is tight enough.
    :param far_off_width_fraction: before the gate, farther off the axis than this share of the width, aim at the
        entrance itself.
    """

    config: EnvConfig
    layout: ObservationLayout
    lookahead_m: float | None = None
    turn_gain_rad: float = 0.3
    slow_turn_rad: float = 0.35
    gap_factor: float = 2.0
    transition_speed_mps: float | None = None
    far_off_width_fraction: float | None = None

    def __post_init__(self) -> None:
        derived = ControllerParams.from_config(self.config)
        for name in ("lookahead_m", "transition_speed_mps", "far_off_width_fraction"):
            if getattr(self, name) is None:
                setattr(self, name, getattr(derived, name))

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        view = CorridorView.of(obs, self.config, self.layout)
        s, lat, psi, width, phase, final = view.s, view.lat, view.psi, view.width, view.phase, view.final

        carrot = s + np.maximum(self.lookahead_m, np.abs(lat))
        # Far off the axis before entry: aim at the entrance itself rather than a point inside.
        carrot = np.where((phase == Phase.APPROACH) & (np.abs(lat) > self.far_off_width_fraction * width), np.minimum(carrot, 0.0),
                          carrot)
        desired = np.arctan2(-lat, carrot - s)
        err = wrap_angle(desired - psi)
        goal = view.goal
        to_goal = np.arctan2(goal[:, 1], goal[:, 0])
        err = np.where((phase == Phase.DEPARTED) & final, to_goal, err)
        turn = np.clip(err / self.turn_gain_rad, -1.0, 1.0)

        # Spacing: yield to any aircraft further along the route by less than the wanted gap. Progress is the
        # along-axis coordinate once level with the corridor, and minus the distance to the entrance before.
        s_j, lat_j = view.s_j, view.lat_j
        rho_i = np.where(s >= 0, s, -np.hypot(s, lat))
        rho_j = np.where(s_j >= 0, s_j, -np.hypot(s_j, lat_j))
        lead = rho_j - rho_i[:, None]
        want = self.gap_factor * self.config.separation_m
        yield_ = (view.aircraft & (lead > 0) & (lead < want)).any(axis=1)
        hold_slow = (phase == Phase.INSIDE) & ~final & (view.v > self.transition_speed_mps)
        accel = np.where(yield_ | hold_slow, -1.0, 1.0)
        accel = np.where(np.abs(err) > self.slow_turn_rad, -1.0, accel)
        return np.stack([turn, accel], axis=1).astype(np.float32)

