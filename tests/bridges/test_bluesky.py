"""The BlueSky bridge, flown for real (the test extra installs bluesky-simulator): geometry, dynamics, the spawn,
the rules, and our loss-of-separation count against BlueSky's own conflict detection."""

from __future__ import annotations

import json
import os
import sys

import numpy as np
import pytest

from conftest import Placed, run_cli, run_cli_here
from corridorsb3 import Corridor, EnvSpec, Goal, make_env
from corridorsb3.analysis.crosscheck import los_agreement, los_pairs
from corridorsb3.analysis.evaluation import run_episodes
from corridorsb3.analysis.metrics import compute_metrics
from corridorsb3.analysis.trajectories import Trajectories
from corridorsb3.bridges.bluesky import (BlueSkyConfig, BlueSkyWorld, TangentPlane, compass_deg, heading_rad)
from corridorsb3.control import make_controller
from corridorsb3.envs.env import make_fleet

# A short single corridor: 3 aircraft reach the goal inside 30 s (the default layout needs over a minute).
SHORT = {"scenario_params": {"length_m": 400.0, "goal_after_exit_m": 200.0, "spawn_gap_m": 100.0,
                             "spawn_depth_m": 600.0, "spawn_width_m": 1200.0}, "episode_s": 30.0}


@pytest.fixture(scope="module")
def workdir(tmp_path_factory):
    # One BlueSky per process: the first start decides its folder, so every test here uses this one.
    return str(tmp_path_factory.getbasetemp() / "bluesky")


def test_tangent_plane_round_trip_and_scale(workdir):
    from bluesky.tools.geo import kwikdist

    for lat0, lon0 in ((0.0, 4.37), (52.0, 4.37), (10.0, 179.99)):
        plane = TangentPlane(lat0, lon0)
        pos = np.array([[0.0, 0.0], [2000.0, -1500.0], [-3000.0, 2500.0]])
        lat, lon = plane.to_latlon(pos)
        # BlueSky folds longitudes into [-180, 180): the plane unfolds them.
        lon = (lon + 180.0) % 360.0 - 180.0
        np.testing.assert_allclose(plane.to_xy(lat, lon), pos, atol=1e-6)
        # 1 km north is 1/111.19 of a degree of latitude on BlueSky's 6371 km sphere.
        north = plane.to_latlon(np.array([[0.0, 1000.0]]))[0][0] - lat0
        assert north == pytest.approx(np.degrees(1000.0 / 6_371_000.0), rel=1e-12)
        # East-west at the reference latitude: BlueSky's own distance formula gives the plane's metres.
        la, lo = plane.to_latlon(np.array([[0.0, 0.0], [1500.0, 0.0]]))
        assert kwikdist(la[0], lo[0], la[1], lo[1]) * 1852.0 == pytest.approx(1500.0, rel=1e-9)


def test_headings_convert_both_ways():
    ours = np.array([0.0, np.pi / 2, -np.pi / 2, np.pi - 1e-3, 0.3])
    np.testing.assert_allclose(compass_deg(ours)[:3], [90.0, 0.0, 180.0])   # east, north, south
    np.testing.assert_allclose(heading_rad(compass_deg(ours)), ours, atol=1e-12)


def _fleet_placed(pos, heading, speed):
    scen = Placed(corridors=(Corridor(0.0, 5000.0, 0.0, 1000.0),), goals=(Goal(20_000.0, 20_000.0),),
                  pos=np.array(pos, float), heading=np.array(heading, float), speed=np.array(speed, float))
    fleet = make_fleet(scen, n_agents=len(pos), n_envs=1, episode_s=60)
    fleet.reset([0], [0])
    return fleet


@pytest.mark.parametrize("lat0", [0.0, 52.0])
def test_bluesky_finds_the_pairs_we_count(workdir, lat0):
    # 0-1 are 250 m apart, 1-2 are 299 m, 0-2 and 3 are clear: exactly pairs (0, 1) and (1, 2) are in LoS.
    pos = [[0.0, 0.0], [250.0, 0.0], [250.0, 299.0], [3000.0, 0.0]]
    fleet = _fleet_placed(pos, np.zeros(4), np.full(4, 50.0))
    world = BlueSkyWorld(BlueSkyConfig(workdir=workdir, ref_lat_deg=lat0, ref_lon_deg=4.37))
    world.begin(fleet, 4)
    found = world._loss_of_separation()[0]
    want = np.zeros((4, 4), dtype=bool)
    want[0, 1] = want[1, 0] = want[1, 2] = want[2, 1] = True
    np.testing.assert_array_equal(found, want)


def _fly_one(world, u_seq, speed=50.0):
    """One aircraft flying the actions ``u_seq`` from the same state, in BlueSky (``world``) or our engine."""
    fleet = _fleet_placed([[0.0, 0.0]], [0.4], [speed])
    if world is not None:
        world.begin(fleet, 1)
    out = [(fleet.pos[0].copy(), fleet.heading[0], fleet.speed[0])]
    for u in u_seq:
        if world is not None:
            world.step(fleet, np.array([u], float), np.arange(1))
        else:
            fleet.step(np.array([u], float), np.arange(1))
        out.append((fleet.pos[0].copy(), fleet.heading[0], fleet.speed[0]))
    return out


def test_bluesky_flies_the_commands_of_the_policy(workdir):
    world = BlueSkyWorld(BlueSkyConfig(workdir=workdir))
    # Straight at constant speed: both integrators are exact.
    cruise = [(0.0, -1.0 / 3.0)] * 20
    for (p, h, v), (q, g, w) in zip(_fly_one(None, cruise), _fly_one(world, cruise)):
        assert np.hypot(*(p - q)) < 1e-6 and abs(h - g) < 1e-9 and abs(v - w) < 1e-9
    # A full left turn at 50 m/s (0.075 rad/s, within the 25 deg bank's 0.16 rad/s) while accelerating to 60:
    # the same headings and speeds each step; BlueSky moves along the end-of-step heading (Euler), so its path
    # lies within one step's travel of the exact arc. A wrong turn sign or unit would be off by kilometres.
    turn = [(1.0, 1.0)] * 5 + [(1.0, -1.0 / 3.0)] * 25
    ours, theirs = _fly_one(None, turn), _fly_one(world, turn)
    for (p, h, v), (q, g, w) in zip(ours, theirs):
        assert abs(np.angle(np.exp(1j * (h - g)))) < 1e-9
        assert abs(v - w) < 1e-9
        assert np.hypot(*(p - q)) <= 60.0 * 1.0
    assert ours[-1][1] - ours[0][1] == pytest.approx(30 * 0.075)


def test_an_episode_in_bluesky_follows_our_rules_and_counts(workdir, tmp_path):
    env = make_env("single", **SHORT)
    policy = make_controller("sequencer", env.config, env.obs_layout)
    world = BlueSkyWorld(BlueSkyConfig(workdir=workdir, ref_lat_deg=52.0, ref_lon_deg=4.37))
    flown = run_episodes(policy, "single", 3, 3, seed=4, env=EnvSpec.from_kwargs(SHORT), world=world)
    engine = run_episodes(policy, "single", 3, 3, seed=4, env=EnvSpec.from_kwargs(SHORT))
    # Spawned as eval spawns them, seed for seed; then flown by BlueSky (the paths differ).
    np.testing.assert_allclose(flown.pos[:, 0], engine.pos[:, 0], atol=1e-6)
    assert not np.allclose(flown.pos[:, -1], engine.pos[:, -1])
    assert flown.n_steps == 30
    arrived = flown.arrival_step >= 0
    assert arrived.sum() >= 2
    # An arrived aircraft is frozen and no longer in BlueSky: never in its LoS pairs after arriving.
    for e, i in zip(*np.nonzero(arrived)):
        assert not flown.active[e, flown.arrival_step[e, i], i]
        assert not flown.simulator_los[e, flown.arrival_step[e, i]:, i].any()
    # Metering (6 s) holds in BlueSky too: the rules are the package's.
    assert compute_metrics(flown).metering_pct == 100.0
    agreement = los_agreement(flown)
    assert agreement["los_only_ours"] == agreement["los_only_simulator"] == 0
    assert agreement["simulator_los_pair_steps"] > 0          # the check is on real losses, not on none
    np.testing.assert_array_equal(flown.simulator_los, los_pairs(flown))
    # Episodes flown side by side in one simulation (the default), or two then one: the same flights.
    alone = run_episodes(policy, "single", 3, 3, seed=4, env=EnvSpec.from_kwargs(SHORT), world=world, batch_envs=2)
    np.testing.assert_array_equal(alone.arrival_step, flown.arrival_step)
    np.testing.assert_array_equal(alone.simulator_los, flown.simulator_los)
    np.testing.assert_allclose(alone.pos, flown.pos, atol=1e-6)
    # BlueSky's count survives the trajectory file.
    flown.save_npz(tmp_path / "t.npz")
    back = Trajectories.load_npz(tmp_path / "t.npz")
    np.testing.assert_array_equal(back.simulator_los, flown.simulator_los)


def test_bluesky_resolution_steers_and_is_marked(workdir):
    env = make_env("single", **SHORT)
    policy = make_controller("scripted", env.config, env.obs_layout)
    plain = run_episodes(policy, "single", 5, 2, seed=1, env=EnvSpec.from_kwargs(SHORT),
                         world=BlueSkyWorld(BlueSkyConfig(workdir=workdir)))
    world = BlueSkyWorld(BlueSkyConfig(workdir=workdir, resolution="mvp"))
    resolved = run_episodes(policy, "single", 5, 2, seed=1, env=EnvSpec.from_kwargs(SHORT), world=world)
    assert not plain.intervened.any()
    assert resolved.intervened.any()                       # MVP steered someone, and the steps say so
    assert not np.allclose(resolved.pos[:, -1], plain.pos[:, -1])
    agreement = los_agreement(resolved)
    assert agreement["los_only_ours"] == agreement["los_only_simulator"] == 0


def test_los_agreement_reports_disagreement_with_its_margin():
    pos = np.zeros((1, 2, 3, 2))
    pos[0, :, 1, 0] = [299.5, 305.0]
    pos[0, :, 2, 0] = 5000.0
    tr = Trajectories(dt=1.0, sep_min_m=300.0, goal_radius_m=200.0, metering_interval_s=6.0, v_max_mps=90.0,
                      pos=pos, heading=np.zeros((1, 2, 3)), speed=np.full((1, 2, 3), 50.0),
                      active=np.ones((1, 2, 3), bool), arrival_step=np.full((1, 3), -1),
                      corridors=np.zeros((1, 1, 5)), route=np.zeros((1, 3, 1), int), goal=np.zeros((1, 3, 2)),
                      simulator_los=np.zeros((1, 2, 3, 3), bool))
    tr.simulator_los[0, 1, 0, 1] = tr.simulator_los[0, 1, 1, 0] = True   # BlueSky's at the second sample only
    got = los_agreement(tr)
    assert (got["los_pair_steps"], got["simulator_los_pair_steps"]) == (1, 1)
    assert (got["los_only_ours"], got["los_only_simulator"]) == (1, 1)
    assert got["los_disagreement_margin_m"] == pytest.approx(5.0)


def test_unknown_type_is_refused_not_replaced(workdir):
    with pytest.raises(ValueError, match="unknown BlueSky type 'C172'.*EC35"):
        BlueSkyWorld(BlueSkyConfig(workdir=workdir, actype="C172"))


def test_two_resolvers_at_once_are_refused(tmp_path):
    r = run_cli_here("bluesky", "--policy", "sequencer", "--scenario", "single", "--resolution", "mvp",
                     "--deconfliction", "mvp", cwd=tmp_path)
    assert r.returncode == 2 and "one resolution" in r.stderr and r.stderr.count("\n") == 1


def test_plot_of_a_broken_trajectories_file_is_one_line(tmp_path):
    (tmp_path / "empty.npz").write_bytes(b"")
    (tmp_path / "bad.npz").write_bytes(b"PK\x03\x04 not a zip")
    for name in ("empty.npz", "bad.npz", "missing.npz"):
        r = run_cli_here("plot", "--trajectories", name, "--out", "p.png", cwd=tmp_path)
        assert r.returncode == 2 and r.stderr.count("\n") == 1, r.stderr
    assert not (tmp_path / "p.png").exists()


def test_without_the_extra_the_command_says_how_to_install(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "bluesky", None)   # import bluesky now raises ImportError
    r = run_cli_here("bluesky", "--policy", "sequencer", "--scenario", "single", cwd=tmp_path)
    assert r.returncode == 2
    assert r.stderr.strip().count("\n") == 0
    assert "pip install 'corridorsb3[bluesky]'" in r.stderr


@pytest.mark.slow
def test_cli_flies_in_bluesky_writes_and_plots_without_touching_home(tmp_path):
    home = tmp_path / "home"
    home.mkdir()
    env = {**os.environ, "HOME": str(home)}
    r = run_cli("bluesky", "--policy", "scripted", "--scenario", "consecutive", "--agents", "3", "--episodes", "2",
                "--seed", "0", "--json", "out/b.json", "--trajectories", "out/tr", "--no-progress", "--compare",
                cwd=tmp_path, env=env, timeout=240)
    assert r.returncode == 0, r.stderr
    doc = json.loads((tmp_path / "out" / "b.json").read_text())
    row = doc["rows"][0]
    assert doc["bluesky"]["actype"] == "EC35" and row["simulator"] == "bluesky"
    assert row["simulator_los_pair_steps"] == row["los_pair_steps"] > 0
    assert len(doc["engine_rows"]) == len(doc["gap_rows"]) == 1
    assert "BlueSky's" in r.stdout and "the same pairs at the same samples" in r.stdout
    assert not (home / "bluesky").exists()   # BlueSky's settings and cache went to a temporary folder
    p = run_cli_here("plot", "--trajectories", "out/tr/consecutive_3.npz", "--episode", "1", "--out", "out/b.png",
                     cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    assert (tmp_path / "out" / "b.png").stat().st_size > 10_000


def test_a_stream_flies_in_bluesky_aircraft_created_and_deleted_as_they_come_and_go(workdir):
    from pathlib import Path

    from corridorsb3.analysis.traffic import stream_accounting

    example = str(Path(__file__).resolve().parents[2] / "scenarios" / "networks" / "two-inflows-stream.yaml")
    env = EnvSpec(overrides={"episode_s": 420.0})
    fleet = make_fleet(example, n_agents=6)
    policy = make_controller("sequencer", fleet.config, fleet.obs_layout)
    world = BlueSkyWorld(BlueSkyConfig(workdir=workdir))
    flown = run_episodes(policy, example, 6, 2, seed=2, env=env, world=world)
    engine = run_episodes(policy, example, 6, 2, seed=2, env=env)
    acc = stream_accounting(flown)
    assert acc.spawned == acc.arrived + acc.aloft_at_end + acc.removed and acc.arrived > 0
    # The requests are the seed's, whatever flies (their generator is their own), and the first aircraft appear
    # where the engine spawns them, at the same steps.
    np.testing.assert_array_equal(flown.requested, engine.requested)
    first = engine.flight_entry_step[:, 0]
    np.testing.assert_array_equal(flown.flight_entry_step[:, 0], first)
    np.testing.assert_allclose(flown.flight_entry_pos[:, 0], engine.flight_entry_pos[:, 0], atol=1e-6)
    # BlueSky holds exactly the aircraft aloft: none of an empty slot is in its LoS pairs, and its count is ours.
    assert not (flown.simulator_los & ~flown.active[..., None]).any()
    agreement = los_agreement(flown)
    assert agreement["los_only_ours"] == agreement["los_only_simulator"] == 0
