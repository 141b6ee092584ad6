"""Running a policy over seeded episodes, in batches of envs stepped in lockstep, and recording them."""

from __future__ import annotations

from typing import Callable

import numpy as np

from ..sim.engine import Fleet
from ..envs.env import make_fleet, resolve
from ..envs.spec import EnvSpec
from ..sim.scenario import ALOFT, Scenario
from ..sim.step_result import StepResult
from ..sim.registry import scenario_name
from .trajectories import Trajectories, concatenate

Policy = Callable[[np.ndarray], np.ndarray]

#: The most (sample x aircraft) rows one batch of :func:`run_episodes` records (about 1 GB).
RECORD_ROWS = 20_000_000

#: Independent seed streams: evaluation episodes never reuse a training copy's seed.
EVAL_STREAM = 1
TRAINING_EVAL_STREAM = 2   # the periodic evaluation in training, which keeps ``.best.zip``
VALIDATION_STREAM = 3      # model selection (corridorsb3 select): disjoint from both others


def derive_seed(*parts: int) -> int:
    """A 32-bit seed from integers, through numpy's SeedSequence (well mixed, reproducible)."""
    return int(np.random.SeedSequence([int(p) for p in parts]).generate_state(1)[0])


def episode_seed(seed: int, episode: int, stream: int = EVAL_STREAM) -> int:
    """The env seed of evaluation episode ``episode`` of run ``seed``; independent of the batch size."""
    return derive_seed(stream, seed, episode)


def run_episodes(policy: Policy, scenario: str | Scenario, n_agents: int, episodes: int, seed: int = 0,
                 batch_envs: int = 20, env: EnvSpec | None = None,
                 stream: int = EVAL_STREAM, on_batch: Callable[[int], None] | None = None,
                 deconfliction: str = "none", world: World | None = None) -> Trajectories:
    """Fly ``episodes`` episodes with ``policy`` and record them.

    :param policy: maps observations ``(B, size)`` to actions ``(B, 2)``; called once per step for all active
        aircraft of all episodes of a batch.
    :param env: the settings flown: the scenario's parameters and the env overrides (default: none).
    :param batch_envs: episodes stepped together by one :class:`~corridorsb3.sim.engine.Fleet` (the policy sees up
        to ``batch_envs * n_agents`` rows). The results do not depend on it.
    :param on_batch: called with the number of episodes finished after each batch (for progress bars).
    :param deconfliction: a layer of :mod:`corridorsb3.control.deconfliction` between the policy and the aircraft; the
        trajectories are the flown ones, with ``intervened`` marking where it changed an action.
    :param world: what flies the actions (:class:`World`); default: the package's own engine.
    """
    from ..control.deconfliction import make_layer

    layer = make_layer(deconfliction)
    if episodes < 1:
        raise ValueError(f"episodes must be >= 1, got {episodes}")
    kwargs = (env or EnvSpec()).kwargs()
    scn, config = resolve(scenario, kwargs.pop("scenario_params", None), **kwargs)
    # A batch records (samples x aircraft) rows of about 50 bytes: at most RECORD_ROWS of them (an hour of a
    # 2,000-slot stream: two episodes a batch). It bounds a batch's recording, not the whole run's, whose batches
    # are joined. The results do not depend on the batch.
    per_episode = n_agents * (scn.longest_episode_steps(config) + 1)
    fleet = make_fleet(scn, n_agents=n_agents, n_envs=max(1, min(batch_envs, episodes, RECORD_ROWS // per_episode)),
                       **kwargs)
    parts = []
    done = 0
    while done < episodes:
        b = min(fleet.n_envs, episodes - done)
        seeds = [episode_seed(seed, done + k, stream) for k in range(b)]
        parts.append(_run_batch(policy, fleet, seeds, layer, world))
        done += b
        if on_batch is not None:
            on_batch(done)
    return concatenate(parts)


class World:
    """What flies a batch's actions: by default the package's engine (:meth:`Fleet.step`). A bridge to another
    simulator overrides the three hooks, flies the commands there and hands the flown states back to
    :meth:`Fleet.step_to`, so that the rules, observations and recording stay the package's own."""

    def begin(self, fleet: Fleet, rows: int) -> None:
        """The batch's episodes were just reset; ``rows`` aircraft of ``fleet`` are flown."""

    def step(self, fleet: Fleet, u: np.ndarray, envs: np.ndarray) -> StepResult:
        """Fly one step of normalised actions ``u`` ``(M, 2)`` for episodes ``envs``; the engine's result."""
        return fleet.step(u, envs)

    def end(self, samples: int) -> dict[str, np.ndarray]:
        """The batch is over after ``samples`` samples; extra :class:`Trajectories` fields it recorded
        (``intervened`` ``(B, samples, N)`` is joined to the package's layer's with or)."""
        return {}

    def describe(self) -> dict[str, object]:
        """What flew the last batch, for a result's record (another simulator's version and settings)."""
        return {}


def _run_batch(policy: Policy, fleet: Fleet, seeds: list[int], layer=None, world: World | None = None
               ) -> Trajectories:
    from ..control.deconfliction import filter_fleet

    b, n = len(seeds), fleet.n_agents
    rows = b * n  # the first b episode slots are used
    world = world or World()
    fleet.reset(range(b), seeds)
    # A batch records to its longest episode. One that ends sooner (a scenario that mixes layouts of other
    # lengths) is not stepped past its end: its aircraft still flying leave the record there, truncated
    # (Trajectories.episode_steps).
    t_max = int(fleet.episode_steps[:b].max())
    mixed = bool((fleet.episode_steps[:b] != t_max).any())
    pos = np.zeros((t_max + 1, rows, 2))
    heading = np.zeros((t_max + 1, rows))
    speed = np.zeros((t_max + 1, rows))
    active = np.zeros((t_max + 1, rows), dtype=bool)
    intervened = np.zeros((t_max + 1, rows), dtype=bool)
    world.begin(fleet, rows)
    envs = np.arange(b)

    flights = _FlightLog(fleet, b, t_max) if fleet.stream is not None else None

    def record(t: int) -> None:
        pos[t], heading[t], speed[t], active[t] = (fleet.pos[:rows], fleet.heading[:rows], fleet.speed[:rows],
                                                   fleet.active[:rows])
        if flights is not None:
            flights.slot_flight[t] = fleet.flight[:rows]

    record(0)
    u = np.zeros((fleet.n_envs * n, 2))
    for t in range(1, t_max + 1):
        fleet.freeze_ended()   # an episode past its length records frozen even when no aircraft is left to step
        live = np.flatnonzero(fleet.flying[:rows])
        if live.size:
            obs = fleet.observations()
            u[:] = 0.0
            u[live] = np.asarray(policy(obs[live]), dtype=float)
            if layer is not None and layer.name != "none":
                u, hit = filter_fleet(layer, fleet, u)
                intervened[t] = hit[:rows]
            result = world.step(fleet, u, envs)
            if flights is not None:
                flights.log_step(result, t)
        elif flights is not None and fleet.running[:b].any():
            # A stream's episode with every slot empty still runs: its requests and spawns go on.
            flights.log_step(world.step(fleet, u, envs), t)
        record(t)
    r = max(len(rt.corridors) for rt in fleet.routes[:rows])
    route = np.full((rows, r), -1, dtype=int)
    goal = np.full((rows, 2), np.nan)
    goal_interval = np.full(rows, np.nan)
    intervals = fleet.goal_interval_s
    for i, rt in enumerate(fleet.routes[:rows]):
        route[i, :len(rt.corridors)] = rt.corridors
        if rt.goal is not None:
            goal[i] = fleet.episode_goals[i // n, rt.goal]
            goal_interval[i] = intervals[i // n, rt.goal]
    cfg = fleet.config
    extra = world.end(t_max + 1)
    if flights is not None:
        extra.update(flights.fields(intervals))

    def per_episode(a: np.ndarray) -> np.ndarray:  # (T+1, B*N, ...) -> (B, T+1, N, ...)
        return np.moveaxis(a.reshape(t_max + 1, b, n, *a.shape[2:]), 0, 1)

    return Trajectories(
        dt=cfg.dt_s, sep_min_m=cfg.separation_m, goal_radius_m=cfg.goal_radius_m,
        metering_interval_s=cfg.metering_interval_s, v_max_mps=cfg.aircraft.v_max_mps,
        pos=per_episode(pos), heading=per_episode(heading), speed=per_episode(speed), active=per_episode(active),
        arrival_step=fleet.arrival_step[:rows].reshape(b, n).copy(),
        corridors=fleet.episode_corridors[:b].copy(), route=route.reshape(b, n, r),
        goal_interval_s=goal_interval.reshape(b, n),
        corridor_labels=np.array(fleet.scenario.corridor_labels()), route_arrows=fleet.scenario.route_arrows(),
        goal=goal.reshape(b, n, 2), intervened=per_episode(intervened) | extra.pop("intervened", False),
        episode_steps=fleet.episode_steps[:b].copy() if mixed else None, **extra,
        aircraft_v_max_mps=(None if fleet.type_table.one_type
                            else fleet.limits.v_max_mps[:rows].reshape(b, n).copy()),
    )


class SB3Policy:
    """Deterministic actions of a stable-baselines3 policy, as a :data:`Policy`, through its public
    ``predict`` (which clips them to the action space). A centralised-critic policy takes the local
    observations too (:class:`~corridorsb3.learn.features.CentralCriticPolicy`)."""

    def __init__(self, policy) -> None:
        self.policy = policy

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        return self.policy.predict(np.asarray(obs, dtype=np.float32), deterministic=True)[0]


def evaluate_rows(policy: Policy, scenario: str | Scenario, sizes: list[int], episodes: int, seed: int = 0,
                  env: EnvSpec | None = None, on_batch: Callable[[int], None] | None = None,
                  deconfliction: str = "none", world: World | None = None, batch_envs: int = 20
                  ) -> tuple[list[dict], list[Trajectories]]:
    """The rows of ``corridorsb3 eval`` (one per fleet size, metrics of
    :func:`~corridorsb3.analysis.metrics.compute_metrics`)
    and the recorded trajectories. ``on_batch`` gets the episodes finished so far, over all sizes; ``env``,
    ``world`` and ``batch_envs`` are :func:`run_episodes`'s."""
    from .metrics import compute_metrics
    from .traffic import stream_accounting

    name = scenario_name(scenario)
    rows, trajectories = [], []
    for k, n in enumerate(sizes):
        tr = run_episodes(policy, scenario, n, episodes, seed=seed, env=env,
                          on_batch=None if on_batch is None else (lambda d, s=k * episodes: on_batch(s + d)),
                          deconfliction=deconfliction, world=world, batch_envs=batch_envs)
        trajectories.append(tr)
        row = {"scenario": name, "agents": n, "episodes": episodes, "seed": seed, "deconfliction": deconfliction,
               **compute_metrics(tr).to_dict()}
        if tr.is_stream:
            row.update(stream_accounting(tr).to_dict())
        rows.append(row)
    return rows, trajectories


class _FlightLog:
    """A stream batch's aircraft, flight by flight: each one's slot, inflow, request, entry and exit, and route."""

    def __init__(self, fleet: Fleet, episodes: int, t_max: int) -> None:
        self.fleet, self.b = fleet, episodes
        self.slot_flight = np.full((t_max + 1, episodes * fleet.n_agents), -1, dtype=int)
        self.records: list[dict[int, dict]] = [{} for _ in range(episodes)]   # per episode: flight -> record

    def log_step(self, result: StepResult, t: int) -> None:
        fleet, n = self.fleet, self.fleet.n_agents
        for ex in result.exits:
            if ex.row < self.b * n:
                rec = self.records[ex.row // n][ex.flight]
                rec.update(exit_step=t, reason=ex.reason, route=ex.route, exit_pos=ex.pos)
        for i in np.flatnonzero(result.spawned[:self.b * n]):
            self.records[i // n][int(fleet.flight[i])] = dict(
                v_max=float(fleet.limits.v_max_mps[i]),
                slot=int(i % n), inflow=int(fleet.inflow[i]), request_s=float(fleet.request_s[i]), entry_step=t,
                exit_step=-1, reason=ALOFT, route=fleet.routes[i], entry_pos=fleet.pos[i].copy(),
                exit_pos=np.full(2, np.nan))

    def fields(self, intervals: np.ndarray) -> dict[str, np.ndarray]:
        """The :class:`Trajectories` fields of the flights (padded to the batch's most with -1 / NaN)."""
        fleet, n, b = self.fleet, self.fleet.n_agents, self.b
        for i in np.flatnonzero(fleet.active[:b * n]):   # still aloft: their routes as flown so far
            self.records[i // n][int(fleet.flight[i])]["route"] = fleet.routes[i]
        f = max(1, max(len(r) for r in self.records))
        r = max([len(rec["route"].corridors) for recs in self.records for rec in recs.values()] or [1])
        out = {"flight_slot": np.full((b, f), -1), "flight_inflow": np.full((b, f), -1),
               "flight_request_s": np.full((b, f), np.nan), "flight_entry_step": np.full((b, f), -1),
               "flight_exit_step": np.full((b, f), -1), "flight_reason": np.full((b, f), -1),
               "flight_route": np.full((b, f, r), -1), "flight_goal": np.full((b, f, 2), np.nan),
               "flight_goal_interval_s": np.full((b, f), np.nan), "flight_entry_pos": np.full((b, f, 2), np.nan),
               "flight_exit_pos": np.full((b, f, 2), np.nan)}
        for e, recs in enumerate(self.records):
            for k, rec in recs.items():
                route = rec["route"]
                for key in ("slot", "inflow", "request_s", "entry_step", "exit_step", "reason", "entry_pos",
                            "exit_pos"):
                    out[f"flight_{key}"][e, k] = rec[key]
                out["flight_route"][e, k, :len(route.corridors)] = route.corridors
                if route.goal is not None:
                    out["flight_goal"][e, k] = fleet.episode_goals[e, route.goal]
                    out["flight_goal_interval_s"][e, k] = intervals[e, route.goal]
        if not fleet.type_table.one_type:
            out["flight_v_max_mps"] = np.full((b, f), np.nan)
            for e, recs in enumerate(self.records):
                for k, rec in recs.items():
                    out["flight_v_max_mps"][e, k] = rec["v_max"]
        out["flight"] = np.moveaxis(self.slot_flight.reshape(-1, b, n), 0, 1)
        out["requested"] = fleet.requested[:b].copy()
        # The mean over the episodes: a scenario that draws a network per episode offers each its own rates.
        offered = [fleet.queues.offered_per_h(e) for e in range(b)]
        out["offered_per_h"] = np.float64(offered[0] if len(set(offered)) == 1 else np.mean(offered))
        return out
