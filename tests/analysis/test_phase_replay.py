"""The metrics' replay of the gate rule (``metrics.replay_route``, from positions alone) agrees with the engine's
own phases and corridors, step by step, on recorded episodes of every scenario."""

import numpy as np
import pytest

from corridorsb3.analysis.evaluation import _run_batch, episode_seed
from corridorsb3.analysis.metrics import replay_route
from corridorsb3.control.scripted import ScriptedController
from corridorsb3.envs.env import make_fleet
from corridorsb3.sim.scenario import Phase


@pytest.mark.parametrize("scenario", ["single", "consecutive", "split"])
@pytest.mark.parametrize("n_agents", [3, 10])
def test_replayed_corridors_match_the_engine(scenario, n_agents):
    fleet = make_fleet(scenario, n_agents=n_agents, n_envs=8)
    ctrl = ScriptedController(fleet.config, fleet.obs_layout)
    seen = []

    def recording(obs):  # called before each step, so it sees the state the step starts from
        seen.append(np.where(fleet.phase == int(Phase.DEPARTED), -1, fleet.corridor).copy())
        return ctrl(obs)

    tr = _run_batch(recording, fleet, [episode_seed(4, k) for k in range(8)])
    last = np.where(fleet.phase == int(Phase.DEPARTED), -1, fleet.corridor)
    t1 = tr.pos.shape[1]
    engine = np.array(seen + [last] * (t1 - len(seen)))                 # (T+1, M): after the last step, frozen
    engine = engine.reshape(t1, 8, n_agents).transpose(1, 0, 2)
    replayed, finished = replay_route(tr)
    assert np.array_equal(replayed, engine)
    assert np.array_equal(finished, (fleet.phase == int(Phase.DEPARTED)).reshape(8, n_agents))
    # The episodes went through gates: some aircraft changed corridor or finished, so the check had content.
    assert finished.sum() >= 8 and (engine[:, 1:] != engine[:, :-1]).sum() >= 8
