"""The controllers' constants follow the aircraft: derived from the env's configuration, the tuned values under
the paper preset."""

import numpy as np
import pytest

from corridorsb3 import make_env
from corridorsb3.control.params import ControllerParams
from corridorsb3.control.scripted import ScriptedController
from corridorsb3.control.sequencer import SequencerController


def _params(**overrides) -> ControllerParams:
    return ControllerParams.from_config(make_env("single", **overrides).config)


def test_the_paper_preset_gives_the_tuned_constants_exactly():
    assert _params() == ControllerParams() == ControllerParams(700.0, 120.0, 50.0, 90.0, 0.25)


def test_authors_code_agility_shortens_the_lengths_and_lifts_the_transition_speed():
    p = _params(aircraft="authors-code")   # 5 x the turn rate: a fifth of the turn radius at full speed
    assert p.lookahead_m == pytest.approx(140.0)
    assert p.lane_inset_m == 120.0   # a wall margin for tracking error, not a turn (see ControllerParams)
    # The 667 m turn radius of the paper's 50 m/s is flown at 250 m/s: capped at full speed.
    assert p.transition_speed_mps == pytest.approx(90.0) and p.slot_speed_mps == pytest.approx(90.0)


def test_a_speed_override_moves_what_depends_on_speed():
    p = _params(aircraft={"v_max_mps": 70.0})
    radius = (70.0 / 0.075) / 1200.0
    assert p.lookahead_m == pytest.approx(700.0 * radius) and p.lane_inset_m == 120.0
    assert p.slot_speed_mps == pytest.approx(70.0) and p.transition_speed_mps == pytest.approx(50.0)
    slow = _params(aircraft={"omega_max_radps": 0.03})       # 50 m/s would need 20 m/s: floored at v_min
    assert slow.transition_speed_mps == pytest.approx(make_env("single").config.aircraft.v_min_mps)


def test_the_controllers_take_the_derived_constants_unless_given():
    env = make_env("consecutive", aircraft="authors-code")
    scripted = ScriptedController(env.config, env.obs_layout)
    seq = SequencerController(env.config, env.obs_layout)
    p = ControllerParams.from_config(env.config)
    assert (scripted.lookahead_m, scripted.transition_speed_mps) == (p.lookahead_m, p.transition_speed_mps)
    assert (seq.lookahead_m, seq.lane_inset_m, seq.slot_speed_mps, seq.transition_speed_mps) == \
        (p.lookahead_m, p.lane_inset_m, p.slot_speed_mps, p.transition_speed_mps)
    assert SequencerController(env.config, env.obs_layout, lookahead_m=333.0).lookahead_m == 333.0
    # And they act on them: the authors-code sequencer flies otherwise than with the paper's constants.
    obs, _ = env.reset(seed=0)
    o = np.stack([obs[a] for a in env.agents])
    tuned = SequencerController(env.config, env.obs_layout, **{k: getattr(ControllerParams(), k) for k in (
        "lookahead_m", "lane_inset_m", "transition_speed_mps", "slot_speed_mps")})
    assert not np.array_equal(seq(o), tuned(o))
