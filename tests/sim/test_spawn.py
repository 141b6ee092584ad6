"""Spawns that cannot fail later: a fleet size is accepted only if every seed places it at separation."""

import numpy as np
import pytest

from corridorsb3 import make_env
from corridorsb3.sim.scenario import _separated_points, lattice_points


def _min_gap(pos: np.ndarray) -> float:
    d = np.hypot(*(pos[:, None] - pos[None]).transpose(2, 0, 1))
    return float((d + np.eye(len(pos)) * 1e12).min())


def test_the_hexagonal_lattice_is_separated_and_fills_the_area():
    pts = lattice_points((-2200.0, -400.0), (-1500.0, 1500.0), 300.0)
    assert len(pts) == 74 and _min_gap(pts) >= 300.0
    assert pts[:, 0].min() >= -2200.0 and pts[:, 0].max() <= -400.0 + 1e-6
    assert np.abs(pts[:, 1]).max() <= 1500.0 + 1e-5
    # An area exactly three spacings wide holds four points a row, not three (the spacing's hair is forgiven).
    assert len(lattice_points((0.0, 0.0), (0.0, 900.0), 300.0)) == 4
    assert len(lattice_points((0.0, 0.0), (0.0, 100.0), 300.0)) == 1


def test_a_crowded_draw_falls_back_on_the_lattice_the_same_way_for_a_seed():
    # 70 of the 74 points: rejection sampling alone fails on many seeds; the fallback never does.
    for seed in range(20):
        a = _separated_points(np.random.default_rng(seed), 70, 300.0, (-2200.0, -400.0), (-1500.0, 1500.0))
        b = _separated_points(np.random.default_rng(seed), 70, 300.0, (-2200.0, -400.0), (-1500.0, 1500.0))
        assert _min_gap(a) >= 300.0 and np.array_equal(a, b)
    with pytest.raises(ValueError, match="cannot place 75 aircraft 300 m apart in the spawn area \\(it holds 74\\)"):
        _separated_points(np.random.default_rng(0), 75, 300.0, (-2200.0, -400.0), (-1500.0, 1500.0))


@pytest.mark.parametrize("name", ["single", "consecutive", "split"])
def test_a_plugin_accepts_what_its_spawn_area_holds_and_refuses_one_more(name):
    env = make_env(name, n_agents=74)
    for seed in range(40):
        assert _min_gap(env.scenario.spawn(np.random.default_rng(seed), 74, env.config).pos) >= 300.0
    with pytest.raises(ValueError, match=f"scenario '{name}': its spawn area holds at most 74 aircraft 300 m apart, "
                                         "not 75"):
        make_env(name, n_agents=75)
    # A larger separation holds fewer: the check uses the config's.
    with pytest.raises(ValueError, match="holds at most"):
        make_env(name, n_agents=40, separation_m=600.0)
