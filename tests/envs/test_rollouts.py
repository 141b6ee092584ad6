"""Seeded rollouts of every scenario, critic and deconfliction layer are bit-identical to those recorded before
the engine computed one snapshot per step (``tests/rollouts.py`` records and computes the digests)."""

import json

import pytest

from rollouts import DATA, LAYERS, SCENARIOS, env_digest, eval_digest, vector_digest

RECORDED = json.loads(DATA.read_text())


@pytest.mark.parametrize("scenario", SCENARIOS)
def test_env_rollouts_are_unchanged(scenario):
    assert env_digest(scenario) == RECORDED[f"env/{scenario}"]


@pytest.mark.parametrize("scenario", SCENARIOS)
@pytest.mark.parametrize("layer", LAYERS)
def test_vector_and_evaluation_rollouts_are_unchanged(scenario, layer):
    for slots in (0, 5):
        assert vector_digest(scenario, 3, slots, layer) == RECORDED[f"vec/{scenario}/3/critic{slots}/{layer}"]
    assert eval_digest(scenario, layer) == RECORDED[f"eval/{scenario}/{layer}"]


@pytest.mark.parametrize("scenario", SCENARIOS)
def test_mixed_vector_rollouts_are_unchanged(scenario):
    assert vector_digest(scenario, [3, 10], 10, "none") == RECORDED[f"vec/{scenario}/mixed/critic10"]
