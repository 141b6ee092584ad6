"""The observation codec: what encode writes, decode reads back in SI units (tolerance: float32 encoding)."""

import numpy as np
import pytest

from corridorsb3.envs.env import make_env
from corridorsb3.sim.codec import ObservationCodec
from corridorsb3.sim.geometry import CLENGTH, CWIDTH, frame_of_rows


@pytest.mark.parametrize("scenario", ["consecutive", "split"])
def test_decode_reads_back_the_engines_state(scenario):
    env = make_env(scenario, n_agents=5, seed=3)
    obs, _ = env.reset(seed=3)
    rng = np.random.default_rng(0)
    for _ in range(40):   # into the corridors, some aircraft further than others
        obs, *_ = env.step({a: rng.uniform(-1, 1, 2) for a in env.agents})
    fleet = env.fleet
    codec = ObservationCodec(env.config, env.obs_layout)
    rows = np.stack([obs[a] for a in env.possible_agents if a in obs])
    flying = np.flatnonzero(fleet.active[:5])
    d = codec.decode(rows)
    assert codec.flying(rows).all() and not d.done.any()
    cor = fleet.corridors[fleet.corridor[flying]]
    s, lat = frame_of_rows(cor, fleet.pos[flying])
    tol = 1e-6 * env.config.observation.position_scale_m   # float32's relative precision, at the scale
    np.testing.assert_allclose(d.length_m, cor[:, CLENGTH], atol=tol)
    np.testing.assert_allclose(d.width_m, cor[:, CWIDTH], atol=tol)
    np.testing.assert_allclose(d.s_m, s, atol=10 * tol)
    np.testing.assert_allclose(d.lat_m, lat, atol=10 * tol)
    np.testing.assert_allclose(d.speed_mps, fleet.speed[flying], atol=1e-4)
    want_psi = np.angle(np.exp(1j * (fleet.heading[flying] - cor[:, 2])))
    np.testing.assert_allclose(d.heading_error_rad, want_psi, atol=1e-5)
    np.testing.assert_array_equal(d.phase, fleet.phase[flying])
    # The nearest sensed aircraft is the nearest other aircraft, at its distance.
    near, present = codec.neighbours_m(rows)
    pos = fleet.pos[flying]
    gap = np.linalg.norm(pos[:, None] - pos[None], axis=-1) + np.eye(len(flying)) * 1e12
    sensed = present & (gap.min(axis=1) < env.config.observation.sensing_radius_m)
    np.testing.assert_allclose(np.hypot(*near[sensed].T), gap.min(axis=1)[sensed], atol=10 * tol)
    assert d.route_ahead_m is not None and d.rel_vel_mps.shape == d.rel_pos_m.shape


def test_the_local_and_critic_parts_split_a_vectors_row():
    env = make_env("single", n_agents=3, seed=0)
    codec = ObservationCodec(env.config, env.obs_layout)
    row = np.arange(env.obs_layout.size + 7, dtype=float)[None]
    assert codec.local(row).shape == (1, env.obs_layout.size) and codec.critic_view(row).tolist() == [
        list(range(env.obs_layout.size, env.obs_layout.size + 7))]
    done = np.zeros((2, env.obs_layout.size))
    done[1, env.obs_layout.ego_slices["done"]] = 1.0
    assert codec.flying(done).tolist() == [True, False]
