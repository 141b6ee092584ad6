"""Typed configuration of the environment: aircraft, airspace, observation and reward.

The defaults are the paper's values (Sec. IV.A), in SI units. A user overrides any field with
:func:`merge_config`, which accepts nested dictionaries and rejects unknown keys.
"""

from __future__ import annotations

import copy
import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any, Mapping

from . import fields

#: Bounds on what any config (a user's, a YAML's or a model zip's) may ask for; far above any real use.
MAX_EPISODE_S = 3600.0
MIN_DT_S, MAX_DT_S = 0.05, 10.0
MAX_NODES = 256
MAX_AGENTS = 2000


def check_finite(obj: Any) -> None:
    """Every numeric field of dataclass ``obj`` is a finite number; raises ``ValueError`` naming the field."""
    for f in dataclasses.fields(obj):
        v = getattr(obj, f.name)
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            continue
        if not math.isfinite(v):
            raise ValueError(f"{type(obj).__name__}.{f.name} must be a finite number, got {v!r}")

KMH_TO_MPS = 1000.0 / 3600.0
KT_TO_MPS = 1852.0 / 3600.0


@dataclass(frozen=True)
class AircraftConfig:
    """Kinematic limits of one fixed-wing aircraft (paper Sec. IV.A).

    :param v_min_mps: minimum ground speed, 111 km/h (60 kt).
    :param v_max_mps: maximum ground speed, 324 km/h (175 kt).
    :param a_min_mps2: strongest deceleration (negative).
    :param a_max_mps2: strongest acceleration.
    :param omega_max_radps: maximum turn rate, symmetric.
    """

    v_min_mps: float = 111.0 * KMH_TO_MPS
    v_max_mps: float = 324.0 * KMH_TO_MPS
    a_min_mps2: float = -1.0
    a_max_mps2: float = 2.0
    omega_max_radps: float = fields.field(0.075, lo=0.0, lo_open=True)

    def validate(self) -> None:
        fields.check_bounds(self)
        check_finite(self)
        if not 0.0 < self.v_min_mps < self.v_max_mps <= 1000.0:
            raise ValueError("aircraft speeds need 0 < v_min_mps < v_max_mps <= 1000")
        if not self.a_min_mps2 < 0.0 < self.a_max_mps2:
            raise ValueError("aircraft accelerations need a_min_mps2 < 0 < a_max_mps2")

    @classmethod
    def from_preset(cls, name: Any) -> "AircraftConfig":
        """The limits of a named preset (:data:`AIRCRAFT_PRESETS`).

        :raises ValueError: one line listing the known names.
        """
        if not isinstance(name, str) or name not in AIRCRAFT_PRESETS:
            raise ValueError(f"unknown aircraft preset {name!r}; known: {', '.join(AIRCRAFT_PRESETS)}")
        return AIRCRAFT_PRESETS[name]

    @property
    def preset(self) -> str:
        """The name of the preset whose limits these are exactly, or ``"custom"``."""
        return next((name for name, limits in AIRCRAFT_PRESETS.items() if limits == self), "custom")


#: Named aircraft limits. ``paper`` is the paper's text (Sec. IV.A) and the default. ``authors-code`` is what the
#: authors' public code flew, and so what Table 1 came from: its motion primitives pick the text's turn rate and
#: accelerations, then multiply them by ``sensitivity = 5.0`` (``agent.accel`` is never set) and clip only the
#: speed, so 0.375 rad/s and -5..+10 m/s^2 at the same speeds (Jaroan/Decentralized-Corridor-MARL @7044d75,
#: ``multiagent/environment.py`` ``_set_action`` and ``multiagent/core.py`` ``AirTaxiXYState.update_state``).
#: ``light`` is a slower type for mixed fleets (#49): a light single-engine aircraft, its speeds those of the
#: Cessna 172S (60 kt, 1.25 times its 48 KIAS clean stall speed, to its 124 kt maximum cruise: Cessna 172S
#: Pilot's Operating Handbook, sections 2 and 5), its turn the standard-rate turn of instrument flight (3 deg/s:
#: FAA Instrument Flying Handbook, FAA-H-8083-15B, ch. 7). Its accelerations (-0.75 and +1 m/s^2) are our
#: estimate, not a published figure.
AIRCRAFT_PRESETS: dict[str, AircraftConfig] = {
    "paper": AircraftConfig(),
    "authors-code": AircraftConfig(a_min_mps2=-5.0, a_max_mps2=10.0, omega_max_radps=0.375),
    "light": AircraftConfig(v_min_mps=60.0 * KT_TO_MPS, v_max_mps=124.0 * KT_TO_MPS, a_min_mps2=-0.75,
                            a_max_mps2=1.0, omega_max_radps=math.radians(3.0)),
}
#: Aircraft types one mix may name (``EnvConfig.aircraft_mix``).
MAX_AIRCRAFT_TYPES = 8


@dataclass(frozen=True)
class ObservationConfig:
    """What an aircraft senses.

    :param max_nodes: K, the number of graph nodes (nearest aircraft and goals), zero-padded.
    :param sensing_radius_m: entities farther than this are not sensed.
    :param position_scale_m: relative positions are divided by this to keep features of order 1.
    :param heading_frame: ``"corridor"`` (default) gives the heading relative to the current corridor's axis,
        so the observation is invariant to rotating the whole scene; ``"global"`` gives the paper's
        global-frame heading.
    :param clip: every feature is clipped to ``[-clip, clip]``.
    :param sequencing: fill each sensed aircraft's sequencing features (route progress relative to the ego,
        closing speed, time and distance of closest approach); ``False`` leaves them zero (an ablation).
    :param cpa_horizon_s: the time to closest approach is clipped to ``[0, cpa_horizon_s]``.
    :param neighbour_search: how the engine finds each aircraft's nearest entities and the close pairs of the
        reward (:mod:`corridorsb3.sim.neighbours`): ``"all-pairs"`` (dense, fastest for small episodes),
        ``"kd-tree"`` (a k-d tree per episode, for large ones) or ``"auto"`` (the tree from
        :data:`~corridorsb3.sim.neighbours.KD_TREE_FROM` aircraft per episode on). Every choice gives the same
        observations and rewards, bit for bit: only the speed differs.
    :param layout: the observation layout built (:mod:`corridorsb3.sim.observation`): 2, the shipped models'
        (it carries the final goal, so a goal must lie within ``clip * position_scale_m`` of the aircraft), or 3,
        the route ahead and the aircraft's own limits (every feature local: networks of any size, mixed types).
        A model zip flies on its own layout whatever this says.
    """

    max_nodes: int = fields.field(8, lo=1, hi=MAX_NODES)
    sensing_radius_m: float = fields.field(2500.0, lo=0.0, lo_open=True)
    position_scale_m: float = fields.field(2000.0, lo=0.0, lo_open=True)
    heading_frame: str = fields.field("corridor", choices=("corridor", "global"))
    clip: float = fields.field(10.0, lo=0.0, lo_open=True)
    sequencing: bool = True
    cpa_horizon_s: float = fields.field(60.0, lo=0.0, lo_open=True, hi=3600.0)
    neighbour_search: str = fields.field("auto", choices=("auto", "all-pairs", "kd-tree"))
    layout: int = fields.field(2, choices=(2, 3))

    def validate(self) -> None:
        fields.check_bounds(self)
        check_finite(self)


@dataclass(frozen=True)
class RewardConfig:
    """Weights of the reward terms of Sec. III.B. The paper gives no numbers; these are ours.

    :param separation: weight of ``max(0, d_s + margin - d) / d_s`` for the nearest aircraft in front and behind
        (the paper's term, with ``separation_margin_m`` = 0).
    :param separation_margin_m: the separation penalty starts this far outside the minimum, so that the policy
        feels the gradient before a violation (our addition).
    :param distance_per_km: weight of the paper's phase term ``-||p_ref - p||`` per km.
    :param progress_per_km: weight of the progress made towards the current reference point in the step,
        ``||p_ref - p_before|| - ||p_ref - p_after||`` per km (potential-based shaping; our addition). The
        reference is the one after the step, so a phase change neither rewards nor penalises by itself.
    :param transition: one-time bonus for each gate crossed (entrance or exit) in order.
    :param alignment: heading-alignment reward ``cos(dtheta)`` within ``alignment_radius_m`` of the entrance.
    :param alignment_radius_m: where the alignment reward applies.
    :param wrong_phase: per-step cost C_phase while inside the current corridor without having entered it
        through its entrance gate.
    :param conflict: per-step cost C_conflict while another active aircraft is closer than d_s.
    :param boundary: per-step cost while in phase 2, level with the corridor (0 <= s <= L) but outside its side
        walls (our addition).
    :param goal: one-time reward R_goal for an accepted arrival at the final goal.
    :param clip: the total reward of a step is clipped to ``[-clip, clip]``.
    :param gate_segments: measure the phase and progress terms to the nearest point of the entrance or exit gate
        segment (the gate's width), as the authors' code does, instead of the gate's centre (#22).
    :param headway: weight of the headway cost on the along-route gap ``g`` to the leader (the nearest aircraft
        ahead on the route, within ``2 (d_s + v headway_s)``): 1 at ``g <= d_s``, falling linearly to 0 at
        ``g = d_s + v headway_s`` (v: own speed), in every phase (the D2MAV-A / Flow merge shape; #22).
    :param headway_s: the time headway of that cost.
    :param leader_speed: weight of ``(v - v_min) / (v_max - v_min)`` for an aircraft that leads another within
        the headway range: the leader keeps its speed instead of braking the stream (#22).
    :param time: per-step cost for every aircraft still flying (our addition, #32). The paper's terms press for
        time only through the discount (progress is potential-based), so a policy may arrive late at no cost.
        An aircraft pays it on every step it is active at the start of (its arriving step included); only its
        arrival or the episode's time limit ends it: nothing else deactivates an aircraft.
    """

    separation: float = 1.0
    separation_margin_m: float = fields.field(0.0, lo=0.0)
    distance_per_km: float = 0.1
    progress_per_km: float = 5.0
    transition: float = 2.0
    alignment: float = 0.05
    alignment_radius_m: float = fields.field(600.0, lo=0.0)
    wrong_phase: float = 1.0
    conflict: float = 1.0
    boundary: float = 0.5
    goal: float = 10.0
    clip: float = fields.field(20.0, lo=0.0, lo_open=True)
    gate_segments: bool = False
    headway: float = 0.0
    headway_s: float = fields.field(3.0, lo=0.0, lo_open=True)
    leader_speed: float = 0.0
    time: float = fields.field(0.0, lo=0.0)   # a cost per step

    def validate(self) -> None:
        fields.check_bounds(self)
        check_finite(self)


#: The spawn rules :attr:`EnvConfig.spawn` names.
SPAWNS = ("corridor", "authors")

#: Named settings, each a set of :class:`EnvConfig` fields, given as ``setting=NAME`` wherever env options go
#: (``make_env``, YAML ``env:``, ``--setting``). ``paper`` follows the paper's text (the defaults).
#: ``authors-code`` is what the authors' code flew, and so what Table 1 came from: its aircraft (five times the
#: text's turn rate and accelerations), no metering (its ``done()`` ends an aircraft within the goal threshold)
#: and its spawn. Each difference is its own field, so that each can be flown alone. Both fly one type: a setting
#: given on top of a mixed fleet's options (``EnvSpec.with_overrides``) replaces its mix.
SETTINGS: dict[str, dict[str, Any]] = {
    "paper": {"aircraft": "paper", "aircraft_mix": {}, "metering_per_min": 10.0, "spawn": "corridor"},
    "authors-code": {"aircraft": "authors-code", "aircraft_mix": {}, "metering_per_min": 0.0, "spawn": "authors"},
}


def expand_setting(overrides: Mapping[str, Any] | None) -> dict[str, Any]:
    """``overrides`` with a ``setting`` key replaced by that setting's fields (the other keys win over them).

    :raises ValueError: an unknown setting, naming the known ones.
    """
    out = dict(overrides or {})
    if "setting" not in out:
        return out
    name = out.pop("setting")
    if not isinstance(name, str) or name not in SETTINGS:
        raise ValueError(f"unknown setting {name!r}; known: {', '.join(SETTINGS)}")
    aircraft = out.get("aircraft")
    if isinstance(aircraft, Mapping) and "preset" not in aircraft:
        # Some limits changed on top of the setting's aircraft, not on top of the default ones.
        out["aircraft"] = {"preset": SETTINGS[name]["aircraft"], **aircraft}
    return {**SETTINGS[name], **out}


def setting_of(config: "EnvConfig") -> str:
    """The name of the setting ``config`` flies exactly (its aircraft limits, metering and spawn), or ``custom``."""
    if set(config.aircraft_mix) - {values["aircraft"] for values in SETTINGS.values()
                                   if config.aircraft == AircraftConfig.from_preset(values["aircraft"])}:
        return "custom"   # a mix of other types than the setting's aircraft
    for name, values in SETTINGS.items():
        if (config.aircraft == AircraftConfig.from_preset(values["aircraft"])
                and config.metering_per_min == values["metering_per_min"] and config.spawn == values["spawn"]):
            return name
    return "custom"


def _mix(raw: Any, name: str) -> dict[str, float]:
    """``aircraft_mix`` replaces the one under it whole (:data:`~corridorsb3.sim.fields.WHOLE_KEYS`)."""
    if not isinstance(raw, Mapping):
        raise ValueError(f"{name} must be a mapping of aircraft presets to weights, got {raw!r}")
    return {str(k): v for k, v in raw.items()}


@dataclass(frozen=True)
class EnvConfig:
    """Everything that parametrises :class:`corridorsb3.CorridorEnv` besides the scenario layout.

    :param dt_s: integration and decision step.
    :param episode_s: episode length; aircraft still flying then are truncated.
    :param separation_m: separation minimum d_s.
    :param goal_radius_m: an aircraft this close to its final goal has arrived (if a metering slot is free).
    :param metering_per_min: arrivals accepted per goal per minute (10/min: one every 6 s; 0: no metering, an
        aircraft arrives as soon as it is within ``goal_radius_m``, as in the authors' code). A network file's
        goals keep their own intervals.
    :param aircraft_mix: aircraft types by preset name (:data:`AIRCRAFT_PRESETS`), each with its weight: every
        aircraft draws its type at its spawn (``{paper: 0.7, light: 0.3}``). Empty (the default): every aircraft is
        ``aircraft``, which stays the fleet's reference (the observation's velocity scale). A network inflow's
        ``aircraft:`` mix wins over it for that inflow's aircraft.
    :param spawn: how aircraft start (:data:`SPAWNS`): ``"corridor"``, the package's (a separated random draw in
        a box upstream of the first corridor, pointed at its entrance, at a random speed), or ``"authors"``, the
        authors' code's (:func:`corridorsb3.sim.scenario.authors_spawn`: staggered along the axis with jitter, a
        uniformly random heading, the minimum speed). A plugin with its own ``spawn()`` hook decides for itself.
    """

    dt_s: float = fields.field(1.0, lo=MIN_DT_S, hi=MAX_DT_S)
    episode_s: float = 150.0
    separation_m: float = fields.field(300.0, lo=0.0, lo_open=True)
    goal_radius_m: float = fields.field(200.0, lo=0.0, lo_open=True)
    metering_per_min: float = fields.field(10.0, lo=0.0, hi=600.0)   # 0 disables metering
    spawn: str = fields.field("corridor", choices=SPAWNS)
    aircraft: AircraftConfig = field(default_factory=AircraftConfig)
    aircraft_mix: dict[str, float] = fields.field(default_factory=dict, convert=lambda raw, name: _mix(raw, name))
    observation: ObservationConfig = field(default_factory=ObservationConfig)
    reward: RewardConfig = field(default_factory=RewardConfig)

    @property
    def n_steps(self) -> int:
        """Decision steps in one episode."""
        return int(round(self.episode_s / self.dt_s))

    @property
    def metering_interval_s(self) -> float:
        """Minimum time between two accepted arrivals at one goal."""
        return 60.0 / self.metering_per_min if self.metering_per_min > 0 else 0.0

    def validate(self) -> None:
        fields.check_bounds(self)   # the nested configs' fields too, as observation.max_nodes
        check_finite(self)
        if not self.dt_s <= self.episode_s <= MAX_EPISODE_S:
            raise ValueError(f"episode_s must be in [dt_s, {MAX_EPISODE_S:g}] s, got {self.episode_s!r}")
        self.aircraft.validate()
        if len(self.aircraft_mix) > MAX_AIRCRAFT_TYPES:
            raise ValueError(f"aircraft_mix names {len(self.aircraft_mix)} types, at most {MAX_AIRCRAFT_TYPES}")
        for name, weight in self.aircraft_mix.items():
            AircraftConfig.from_preset(name)
            if isinstance(weight, bool) or not isinstance(weight, (int, float)) or not 0.0 < weight < math.inf:
                raise ValueError(f"aircraft_mix.{name} must be a positive weight, got {weight!r}")
        self.observation.validate()
        self.reward.validate()


def merge_config(base: Any, overrides: Mapping[str, Any] | None) -> Any:
    """Return a copy of dataclass ``base`` with ``overrides`` applied (:func:`corridorsb3.sim.fields.merge`): nested
    dataclasses take mappings (an aircraft also a preset's name), a field typed as a ``dict`` is merged key by key,
    each value is coerced to its field's type. On an :class:`EnvConfig`, ``setting: NAME`` stands for that
    setting's fields (:data:`SETTINGS`).

    :raises ValueError: one line naming the key: not a field (with the valid ones), or of the wrong type.
    """
    if not overrides:
        return base
    if isinstance(base, EnvConfig) and isinstance(overrides, Mapping) and "setting" in overrides:
        overrides = expand_setting(overrides)   # a named setting: its fields, then the rest
    return fields.merge(base, overrides)


def resolved_env(overrides: Mapping[str, Any] | None) -> dict[str, Any]:
    """``overrides`` of :class:`EnvConfig` with a named setting replaced by its fields and a named aircraft preset
    by its limits, so that a model zip replays the exact environment it was trained in, whatever later versions
    call the setting or the preset."""
    out = copy.deepcopy(expand_setting(overrides))
    if "aircraft" in out:
        out["aircraft"] = dataclasses.asdict(merge_config(EnvConfig(), {"aircraft": out["aircraft"]}).aircraft)
    return out
