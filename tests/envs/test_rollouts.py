"""Seeded rollouts of every scenario, critic and deconfliction layer match the golden rollouts recorded in
``tests/data/rollouts.npz`` (``tests/rollouts.py`` records and flies them).

Discrete outcomes (done and truncated flags, phases, routes, corridor indices, arrival steps, counts) must be
equal. Floats must agree within ``RTOL_64 = 1e-9`` (float64) or ``RTOL_32 = 1e-6`` (float32) of each recorded
array's largest magnitude. Why those values: numpy's SIMD kernels of sin, cos, arctan2, hypot, ... differ by CPU
and release in the last bit or two. Emulating that by moving every such result of the engine by one ulp at
random, up or down, moved no float64 array by more than 8.4e-13 of its scale over the 160 steps
(``python tests/rollouts.py --check --ulp-noise 0``, 2026-12-17), a thousand times below the tolerance; a change
of one constant by 1e-6 relative moves them by about 1e-6, and the tests at the end show that the comparison
then fails, for every numeric constant of the reward and the aircraft. float32 arrays round to about 6e-8 of
their scale, so they get about ten of their own ulps; the float64 arrays carry the 1e-6 guard.
A failure names the numpy version and the CPU features, so that a report from another machine is readable.
"""

import numpy as np
import pytest

from rollouts import LAYERS, SCENARIOS, check_case, env_rollout, eval_rollout, flown_env_rollout, load_recorded, \
    machine, vector_rollout

RECORDED = load_recorded()


def _assert_matches(case: str, got: dict) -> None:
    problems = check_case(case, got, RECORDED[case])
    assert not problems, f"{case} differs from tests/data/rollouts.npz on {machine()}:\n" + "\n".join(problems[:8])


@pytest.mark.parametrize("scenario", SCENARIOS)
def test_env_rollouts_are_unchanged(scenario):
    _assert_matches(f"env/{scenario}", env_rollout(scenario))


@pytest.mark.parametrize("scenario", SCENARIOS)
@pytest.mark.parametrize("layer", LAYERS)
def test_vector_and_evaluation_rollouts_are_unchanged(scenario, layer):
    for slots in (0, 5):
        _assert_matches(f"vec/{scenario}/3/critic{slots}/{layer}", vector_rollout(scenario, 3, slots, layer))
    _assert_matches(f"eval/{scenario}/{layer}", eval_rollout(scenario, layer))


@pytest.mark.parametrize("scenario", SCENARIOS)
def test_flown_env_rollouts_are_unchanged(scenario):
    _assert_matches(f"flown/{scenario}", flown_env_rollout(scenario))


@pytest.mark.parametrize("scenario", SCENARIOS)
def test_mixed_vector_rollouts_are_unchanged(scenario):
    _assert_matches(f"vec/{scenario}/mixed/critic10", vector_rollout(scenario, [3, 10], 10, "none"))


def test_the_recording_holds_every_kind_of_outcome():
    """The guard compares what the issue names: flags, phases, routes, corridors, arrivals and counts."""
    ev, vec, env = RECORDED["eval/consecutive/none"], RECORDED["vec/split/3/critic5/mvp"], RECORDED["env/single"]
    for name in ("active", "arrival_step", "route", "intervened", "metric_delta_d_count"):
        assert ev[name].dtype.kind in "biu", name
    assert RECORDED["eval/split/cbf"]["intervened"].any()
    assert vec["done"].dtype == bool and vec["done"].any() and vec["truncated"].dtype == bool
    assert env["truncated"].dtype == np.int8 and (env["truncated"] == 1).any()   # random actions time out
    assert ev["pos"].dtype == np.float64 and ev["pos"].shape[1] > 100


# The guard bites: a change of one constant by one part in a million fails the comparison.

def test_a_dynamics_constant_changed_by_1e_6_fails_the_comparison():
    from corridorsb3.sim.config import AircraftConfig

    a = AircraftConfig()
    got = eval_rollout("consecutive", "none", aircraft={"a_max_mps2": a.a_max_mps2 * (1 + 1e-6)})
    problems = check_case("eval/consecutive/none", got, RECORDED["eval/consecutive/none"])
    assert any(p.startswith("eval/consecutive/none:pos") for p in problems), problems


def test_a_reward_constant_changed_by_1e_6_fails_the_comparison():
    from corridorsb3.sim.config import RewardConfig

    got = env_rollout("single", reward={"progress_per_km": RewardConfig().progress_per_km * (1 + 1e-6)})
    problems = check_case("env/single", got, RECORDED["env/single"])
    assert any(p.startswith("env/single:reward") for p in problems), problems
    # ... and nothing else moved: the reward does not feed back into the flight.
    assert all(p.startswith("env/single:reward") for p in problems), problems


def _constants():
    import dataclasses

    from corridorsb3.sim.config import AircraftConfig, RewardConfig

    for group, cfg in (("reward", RewardConfig()), ("aircraft", AircraftConfig())):
        for f in dataclasses.fields(cfg):
            v = getattr(cfg, f.name)
            if isinstance(v, (int, float)) and not isinstance(v, bool) and v != 0:
                yield group, f.name, v


#: Constants no recording can see at 1e-6: a threshold that no recorded state lies within 1e-6 of (an aircraft
#: 600 m from its reference, to the millimetre), the reward's clip, which no step reaches, and the headway's
#: time, whose term is off by default (its weight is 0). tests/sim/test_reward.py checks the clip and the
#: headway term directly.
UNSEEN = {("reward", "alignment_radius_m"), ("reward", "clip"), ("reward", "headway_s")}


@pytest.mark.slow
@pytest.mark.parametrize("group, name, value", list(_constants()), ids=lambda v: str(v))
def test_every_constant_of_the_reward_and_the_aircraft_is_guarded(group, name, value):
    """Each numeric constant of RewardConfig and AircraftConfig, changed by 1e-6 relative, fails the comparison
    of single's random-action or scripted flight (those in UNSEEN are asserted to stay unseen, so that the list
    cannot go stale)."""
    change = {group: {name: value * (1 + 1e-6)}}
    problems = check_case("env/single", env_rollout("single", **change), RECORDED["env/single"]) + \
        check_case("flown/single", flown_env_rollout("single", **change), RECORDED["flown/single"])
    assert bool(problems) != ((group, name) in UNSEEN), problems


def test_failure_messages_name_the_machine():
    msg = machine()
    assert msg.startswith(f"numpy {np.__version__}, CPU features ") and "SSE2" in msg
