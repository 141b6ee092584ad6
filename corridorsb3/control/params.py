"""The named constants of the baseline controllers, derived from the env's configuration where they depend on the
aircraft's physics, so that the scripted controller and the sequencer fly any preset or override as they fly the
paper's."""

from __future__ import annotations

from dataclasses import dataclass

from ..sim.config import AircraftConfig, EnvConfig

#: The aircraft the defaults were tuned on (the ``paper`` preset: 90 m/s, 0.075 rad/s, a turn radius of 1.2 km at
#: full speed).
_TUNED = AircraftConfig()


@dataclass(frozen=True)
class ControllerParams:
    """Constants shared by :class:`~corridorsb3.control.scripted.ScriptedController` and
    :class:`~corridorsb3.control.sequencer.SequencerController`. Build them with :meth:`from_config`; the
    defaults are the values under the ``paper`` preset, which the controllers were tuned on.

    :param lookahead_m: carrot distance ahead along the centreline or lane. 700 m under the paper preset, 0.58
        turn radii at full speed (``v_max_mps / omega_max_radps``); it scales with that radius, so a more agile
        aircraft aims closer.
    :param lane_inset_m: the sequencer's lanes lie this far inside the corridor's walls: room for its lateral
        tracking error. Not scaled with the aircraft: scaled with the turn radius (24 m under ``authors-code``) it
        put the lanes so near the walls that one aircraft in ten left the corridor (S 89 % at single/3, 40
        episodes), while 120 m flies S 100 % under both presets (git show a7a9703:docs/results.md).
    :param transition_speed_mps: speed held inside a corridor that is not the route's last, so that the turn into
        the next one is tight enough. 50 m/s under the paper preset, a turn radius of 667 m; it keeps that radius
        (it scales with ``omega_max_radps``), within ``[v_min_mps, v_max_mps]``.
    :param slot_speed_mps: the least speed a sequencer slot interval assumes of the aircraft ahead after the gate:
        full speed, ``v_max_mps`` (90 m/s under the paper preset).
    :param far_off_width_fraction: an aircraft before the gate more than this fraction of the corridor's width off
        its aim line aims at the entrance itself rather than a point inside (a share of the width, so not physics).
    """

    lookahead_m: float = 700.0
    lane_inset_m: float = 120.0
    transition_speed_mps: float = 50.0
    slot_speed_mps: float = 90.0
    far_off_width_fraction: float = 0.25

    @classmethod
    def from_config(cls, config: EnvConfig) -> "ControllerParams":
        """The constants for ``config``'s aircraft; exactly the defaults under the paper preset."""
        ac, base = config.aircraft, cls()
        # Ratios to the tuned aircraft, so that the paper preset gives the tuned numbers to the last bit.
        radius = (ac.v_max_mps / ac.omega_max_radps) / (_TUNED.v_max_mps / _TUNED.omega_max_radps)
        turn = ac.omega_max_radps / _TUNED.omega_max_radps
        return cls(lookahead_m=base.lookahead_m * radius, lane_inset_m=base.lane_inset_m,
                   transition_speed_mps=min(max(base.transition_speed_mps * turn, ac.v_min_mps), ac.v_max_mps),
                   slot_speed_mps=base.slot_speed_mps * (ac.v_max_mps / _TUNED.v_max_mps),
                   far_off_width_fraction=base.far_off_width_fraction)
