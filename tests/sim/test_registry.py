import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

import corridorsb3
from corridorsb3.sim.registry import describe, load_class

PLUGIN = textwrap.dedent('''
    """A third-party layout: one diagonal corridor, in a package of its own."""
    from dataclasses import dataclass

    import numpy as np

    from corridorsb3 import Corridor, Goal, Layout, Scenario


    @dataclass
    class Diagonal(Scenario):
        name = "diagonal"
        description = "one 1.4 km corridor flown north-east"
        length_m: float = 1400.0

        def make_layout(self):
            c = Corridor(0.0, 0.0, np.pi / 4, self.length_m, 600.0)
            return Layout((c,), (Goal(*(c.exit + 900.0 * c.axis)),))
''')


@pytest.fixture
def plugin_path(tmp_path, monkeypatch):
    """Install a plugin the way pip would: a module plus a dist-info with an entry_points.txt."""
    (tmp_path / "my_corridor_plugin.py").write_text(PLUGIN)
    dist = tmp_path / "my_corridor_plugin-0.1.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: my-corridor-plugin\nVersion: 0.1\n")
    (dist / "entry_points.txt").write_text(
        "[corridorsb3.scenarios]\ndiagonal = my_corridor_plugin:Diagonal\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    return tmp_path


def test_builtins_are_entry_points():
    assert {"single", "consecutive", "split"} <= set(corridorsb3.available())
    mods = {i.name: i.module for i in describe()}
    assert mods["split"] == "corridorsb3_scenarios.split"


def test_external_plugin_is_discovered_and_flies(plugin_path):
    assert "diagonal" in corridorsb3.available()
    env = corridorsb3.make_env("diagonal", n_agents=4, seed=0)
    obs, _ = env.reset()
    assert len(obs) == 4
    assert np.isclose(env.corridors[0, 2], np.pi / 4)
    from corridorsb3.control.scripted import ScriptedController

    ctrl = ScriptedController(env.config, env.obs_layout)
    while env.agents:
        ag = list(env.agents)
        act = ctrl(np.stack([obs[a] for a in ag]))
        obs, *_ = env.step({a: act[k] for k, a in enumerate(ag)})
    assert (env.arrival_step >= 0).sum() >= 3


def test_cli_lists_external_plugin(plugin_path):
    env = dict(os.environ, PYTHONPATH=str(plugin_path) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    out = subprocess.run([sys.executable, "-m", "corridorsb3.cli", "scenarios"], env=env,
                         capture_output=True, text=True, check=True).stdout
    line = next(l for l in out.splitlines() if l.startswith("diagonal"))
    assert "my_corridor_plugin" in line and "north-east" in line


def test_non_scenario_entry_point_is_rejected(plugin_path):
    (plugin_path / "my_corridor_plugin-0.1.dist-info" / "entry_points.txt").write_text(
        "[corridorsb3.scenarios]\nbogus = os.path:join\n")
    with pytest.raises(TypeError, match="not a corridorsb3.Scenario"):
        load_class("bogus")


def test_a_recorded_network_is_a_scenario_value_not_a_registration(tmp_path):
    from corridorsb3.envs.env import make_env
    from corridorsb3.sim.network import NetworkError
    from corridorsb3.sim.registry import recorded_network, scenario_name

    text = (Path(__file__).resolve().parents[2] / "scenarios" / "networks" / "two-inflows.yaml").read_text()
    cls = recorded_network("lost/gone.yaml", text)
    assert scenario_name(cls) == "lost/gone.yaml" and load_class(cls) is cls
    env = make_env(cls, n_agents=3, seed=0)
    env.reset(seed=0)
    assert env.n_agents == 3
    with pytest.raises(NetworkError):   # nothing was registered: the path itself is still no file
        load_class("lost/gone.yaml")
    with pytest.raises(NetworkError):
        recorded_network("lost/bad.yaml", "corridors: [")
