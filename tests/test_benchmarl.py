"""The BenchMARL task (the ``[benchmarl]`` extra): its members and configs, and MAPPO trained on it through
BenchMARL's public Python API."""

import pytest

pytest.importorskip("benchmarl")
from corridorsb3.benchmarl import CorridorTask, CorridorTaskConfig  # noqa: E402


def test_a_member_per_scenario_and_installed_network():
    names = {m.name for m in CorridorTask}
    assert {"SINGLE", "CONSECUTIVE", "SPLIT", "RANDOM", "TWO_INFLOWS"} <= names
    task = CorridorTask.TWO_INFLOWS.get_task()
    assert task.settings.scenario == "two-inflows"
    assert CorridorTask.SPLIT.get_task().settings == CorridorTaskConfig("split", 3, "paper", None, {})


def test_a_bad_config_is_refused_in_one_line():
    with pytest.raises(ValueError, match="unknown key 'agents'"):
        CorridorTask.SINGLE.get_task(config={"agents": 3})
    with pytest.raises(ValueError, match="n_agents must be"):
        CorridorTask.SINGLE.get_task(config={"n_agents": 0})
    with pytest.raises(ValueError, match="setting must be"):
        CorridorTask.SINGLE.get_task(config={"setting": "mine"})


def test_the_task_describes_its_env():
    task = CorridorTask.CONSECUTIVE.get_task(config={"n_agents": 4, "setting": "authors-code"})
    env = task.get_env_fun(num_envs=2, continuous_actions=True, seed=0, device="cpu")()
    assert task.group_map(env) == {"aircraft": [f"aircraft_{i}" for i in range(4)]}
    assert task.observation_spec(env)["aircraft", "observation"].shape == (4, env.fleet.obs_layout.size)
    assert task.info_spec(env)["aircraft", "info", "flying"].shape == (4, 1)
    assert task.state_spec(env)["state"].shape == (env.fleet.state_layout.size,)
    assert env.fleet.config.aircraft.preset == "authors-code"
    assert CorridorTask.RANDOM.get_task().state_spec(
        CorridorTask.RANDOM.get_task().get_env_fun(2, True, 0, "cpu")()) is None
    long = CorridorTask.RANDOM.get_task(config={"scenario_params": {"layouts": {"single": 0.5},
                                                                     "layout_episode_s": 1000.0}})
    assert long.max_steps(long.get_env_fun(2, True, 0, "cpu")()) == 1000   # the mixed-in layouts: 1000 s of 1 s
    with pytest.raises(ValueError, match="continuous actions"):
        task.get_env_fun(num_envs=2, continuous_actions=False, seed=0, device="cpu")


def test_mappo_trains_two_iterations_on_consecutive(tmp_path):
    from benchmarl.algorithms import MappoConfig
    from benchmarl.experiment import Experiment, ExperimentConfig
    from benchmarl.models.mlp import MlpConfig

    cfg = ExperimentConfig.get_from_yaml()
    cfg.sampling_device = cfg.train_device = cfg.buffer_device = "cpu"
    cfg.max_n_iters = 2
    cfg.on_policy_collected_frames_per_batch = 400
    cfg.on_policy_n_envs_per_worker = 4
    cfg.on_policy_n_minibatch_iters = 1
    cfg.on_policy_minibatch_size = 200
    cfg.loggers, cfg.evaluation, cfg.render, cfg.checkpoint_at_end = [], False, False, False
    cfg.save_folder = str(tmp_path)
    experiment = Experiment(task=CorridorTask.CONSECUTIVE.get_task(), algorithm_config=MappoConfig.get_from_yaml(),
                            model_config=MlpConfig.get_from_yaml(), critic_model_config=MlpConfig.get_from_yaml(),
                            seed=0, config=cfg)
    before = [p.detach().clone() for p in experiment.policy.parameters()]
    experiment.run()
    assert experiment.n_iters_performed == 2 and experiment.total_frames == 800
    after = list(experiment.policy.parameters())
    assert any(not (a == b).all() for a, b in zip(after, before))   # the policy learned something

    # The adapter flies the actor's mode on rows in any grouping: 7 rows, as 3 + 3 + 1 padded.
    import numpy as np
    import torch
    from tensordict import TensorDict
    from torchrl.envs.utils import ExplorationType, set_exploration_type

    from corridorsb3.analysis.evaluation import run_episodes
    from corridorsb3.benchmarl import BenchmarlPolicy

    policy = BenchmarlPolicy(experiment)
    obs = np.random.default_rng(0).uniform(-1, 1, (7, experiment.observation_spec["aircraft", "observation"].shape[-1]))
    acts = policy(obs.astype(np.float32))
    x = torch.as_tensor(obs[:3].astype(np.float32))[None]
    with torch.no_grad(), set_exploration_type(ExplorationType.DETERMINISTIC):
        want = experiment.policy(TensorDict({"aircraft": TensorDict({"observation": x}, batch_size=(1, 3))},
                                            batch_size=(1,)))["aircraft", "action"][0].numpy()
    np.testing.assert_allclose(acts[:3], want, atol=1e-6)
    np.testing.assert_allclose(policy(obs[[6, 0, 1]].astype(np.float32))[1:], acts[:2], atol=1e-6)
    assert acts.shape == (7, 2)
    tr = run_episodes(policy, "consecutive", 5, 1)   # flown in the package's evaluation: it moved the aircraft
    assert not np.allclose(tr.pos[0, -1], tr.pos[0, 0])
    experiment.config.share_policy_params = False
    with pytest.raises(ValueError, match="shared MLP actor"):
        BenchmarlPolicy(experiment)
