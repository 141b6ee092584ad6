"""Sweeps over seeds, scenarios, densities and hyperparameters, run as Ray Tune trials.

A spec (YAML) has three parts: ``grid`` (every combination is one trial), ``fixed`` (training keys shared by
all trials) and ``eval`` (the evaluation after training, as ``corridorsb3 eval``). Every trial is validated
before anything starts. A trial trains with :func:`corridorsb3.learn.training.train`, evaluates its model on the
paper's metrics and writes ``DIR/trials/ID/result.json``; those files are the sweep's state, so ``--resume``
runs only the trials without one, and a trial that fails is recorded with its error while the others go on.
``DIR/results.json`` and ``DIR/results.md`` aggregate them over training seeds.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import os
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import numpy as np

from ..fileio import atomic_path

SPEC_KEYS = ("grid", "fixed", "eval")
EVAL_KEYS = ("agents", "episodes", "seed")
#: Metrics aggregated across seeds (every numeric field of an evaluation row but the bookkeeping ones).
SKIP_IN_AGGREGATE = ("agents", "episodes", "seed")
BOOTSTRAP_RESAMPLES = 2000


@dataclass(frozen=True)
class Trial:
    """One training run of a sweep: ``config`` is what the spec set for it (grid values and fixed keys)."""

    id: str
    scenario: str
    seed: int
    config: dict[str, Any]
    hyper: dict[str, Any]


@dataclass(frozen=True)
class Spec:
    """A validated sweep: its trials and its evaluation settings."""

    trials: list[Trial]
    grid_keys: list[str]
    eval_agents: list[int]
    eval_episodes: int
    eval_seed: int
    text: str = field(repr=False, default="")


def _set_dotted(target: dict, key: str, value: Any) -> None:
    """``env.reward.goal`` -> ``target["env"]["reward"]["goal"]``."""
    *path, last = key.split(".")
    for part in path:
        node = target.get(part)
        if not isinstance(node, dict):
            node = target[part] = {}
        target = node
    target[last] = value


def load_spec(path: str | os.PathLike) -> Spec:
    """Read and validate a sweep spec; every trial's full training config is checked here.

    :raises ValueError: one line, naming what is wrong (unknown key, unknown scenario, bad value).
    """
    from ..envs.env import check_n_agents
    from ..sim.network import is_network_path
    from ..sim.registry import load_class
    from .train_config import load_config, read_yaml_mapping

    doc, text = read_yaml_mapping(path, "sweep spec")
    unknown = sorted(set(map(str, doc)) - set(SPEC_KEYS))
    if unknown:
        raise ValueError(f"sweep spec: unknown key(s) {', '.join(unknown)}; valid: {', '.join(SPEC_KEYS)}")
    grid, fixed, ev = doc.get("grid") or {}, doc.get("fixed") or {}, doc.get("eval") or {}
    for name, part in (("grid", grid), ("fixed", fixed), ("eval", ev)):
        if not isinstance(part, dict):
            raise ValueError(f"sweep spec: {name} must be a mapping")
    for key, values in grid.items():
        if not isinstance(values, list) or not values:
            raise ValueError(f"sweep spec: grid.{key} must be a non-empty list of values")
    overlap = sorted(set(grid) & set(fixed))
    if overlap:
        raise ValueError(f"sweep spec: {', '.join(overlap)} is both in grid and in fixed")
    bad_eval = sorted(set(map(str, ev)) - set(EVAL_KEYS))
    if bad_eval:
        raise ValueError(f"sweep spec: unknown eval key(s) {', '.join(bad_eval)}; valid: {', '.join(EVAL_KEYS)}")
    agents = ev.get("agents", [3, 5, 10])
    agents = agents if isinstance(agents, list) else [agents]
    try:
        for n in agents:
            check_n_agents(n)
    except ValueError as exc:
        raise ValueError(f"sweep spec: eval.agents: {exc}") from None
    episodes, eval_seed = ev.get("episodes", 100), ev.get("seed", 0)
    for key, value, lo in (("episodes", episodes, 1), ("seed", eval_seed, 0)):
        if isinstance(value, bool) or not isinstance(value, int) or value < lo:
            raise ValueError(f"sweep spec: eval.{key} must be an integer >= {lo}, got {value!r}")

    keys = sorted(grid)
    trials = []
    for index, combo in enumerate(itertools.product(*(grid[k] for k in keys))):
        config = {**fixed, **dict(zip(keys, combo))}
        scenario, seed = config.get("scenario", "consecutive"), config.get("seed", 0)
        where = f"sweep spec, trial {index} ({json.dumps(config, sort_keys=True, default=str)})"
        if not isinstance(scenario, str):
            raise ValueError(f"{where}: scenario must be a name")
        if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
            raise ValueError(f"{where}: seed must be an integer >= 0, got {seed!r}")
        if is_network_path(scenario):
            # Ray runs a trial in its own folder: a network file is named by its absolute path (on a cluster, the
            # file must be at that path on every node).
            scenario = str(Path(scenario).resolve())
        try:
            load_class(scenario)
            extra: dict[str, Any] = {}
            for key, value in config.items():
                if key not in ("scenario", "seed"):
                    _set_dotted(extra, str(key), value)
            cfg = load_config(scenario).merged(extra)
            from ..envs.env import make_fleet

            make_fleet(scenario, n_agents=cfg.fleet_sizes[0], n_envs=1, **cfg.env_spec.kwargs())
            hyper = cfg.to_dict()
        except ValueError as exc:
            raise ValueError(f"{where}: {exc}") from None
        digest = hashlib.sha256(json.dumps(config, sort_keys=True, default=str).encode()).hexdigest()[:8]
        trials.append(Trial(f"{index:03d}-{digest}", scenario, seed, config, hyper))
    return Spec(trials, keys, [int(n) for n in agents], episodes, eval_seed, text)


# --- one trial, in a Ray worker ---------------------------------------------------------------------------------
def run_trial(trial: dict[str, Any], trial_dir: str, eval_agents: list[int], eval_episodes: int,
              eval_seed: int) -> dict[str, Any]:
    """Train, evaluate and record one trial; never raises (a failure is the record's ``error``)."""
    import torch as th

    from ..analysis.evaluation import SB3Policy, evaluate_rows
    from .modelio import load_policy, model_env
    from .training import train

    folder = Path(trial_dir)
    folder.mkdir(parents=True, exist_ok=True)
    model = folder / "model.zip"
    record: dict[str, Any] = {"id": trial["id"], "config": trial["config"], "status": "ok", "error": None,
                              "model": str(model), "rows": [], "wall_time_s": None}
    start = time.time()
    try:
        train(trial["scenario"], trial["hyper"], out=model, seed=int(trial["seed"]), progress=False,
              log=lambda m: None)
        th.set_num_threads(1)
        policy, card = load_policy(model)
        env = model_env(card)   # the model flies with its own limits and geometry
        record["aircraft"] = env.aircraft
        record["setting"] = env.setting(trial["scenario"])
        record["rows"], _ = evaluate_rows(SB3Policy(policy), trial["scenario"], eval_agents, eval_episodes,
                                          seed=eval_seed, env=env)
    except Exception as exc:  # recorded, and the sweep goes on
        text = str(exc).strip().splitlines()
        record.update(status="error", error=f"{type(exc).__name__}: {text[0] if text else ''}")
    record["wall_time_s"] = round(time.time() - start, 1)
    with atomic_path(folder / "result.json", suffix=".json") as tmp:
        tmp.write_text(json.dumps(record, indent=2) + "\n")
    return record


def _tune_trainable(config: dict[str, Any]) -> dict[str, Any]:
    job = config["job"]
    record = run_trial(job["trial"], job["dir"], job["eval_agents"], job["eval_episodes"], job["eval_seed"])
    return {"status": record["status"], "error": record["error"] or "", "sweep_trial": record["id"],
            "wall_time_s": record["wall_time_s"],
            "success_pct": float(np.mean([r["success_pct"] for r in record["rows"]])) if record["rows"] else -1.0}


# --- the sweep ---------------------------------------------------------------------------------------------------
def _records(out: Path, spec: Spec) -> dict[str, dict]:
    found = {}
    for t in spec.trials:
        path = out / "trials" / t.id / "result.json"
        if path.is_file():
            try:
                found[t.id] = json.loads(path.read_text())
            except (OSError, json.JSONDecodeError):
                continue  # a damaged record: the trial runs again
    return found


def run_sweep(spec: Spec, out: str | os.PathLike, address: str | None = None, cpus_per_trial: float = 1.0,
              max_concurrent: int | None = None, resume: bool = False, storage: str | None = None,
              log: Callable[[str], None] = print) -> dict[str, Any]:
    """Run the trials of ``spec`` that have no record yet on Ray Tune, then aggregate all records.

    :param address: an existing Ray cluster (``ray://...`` or ``host:port``); ``None`` starts a local Ray
        sized to this machine.
    :param storage: where Tune keeps its own state (default ``DIR/ray``); on a cluster of several nodes it
        must be a path or URI that every node shares, and so must ``out``.
    :raises ValueError: ``out`` holds another sweep, or a sweep without ``--resume``.
    """
    os.environ.setdefault("RAY_AIR_NEW_OUTPUT", "0")  # no banner: one progress line per trial instead
    import ray
    from ray import tune

    out = Path(out)
    spec_copy = out / "spec.yaml"
    if out.exists() and not out.is_dir():
        raise ValueError(f"--out {out} is not a folder")
    if spec_copy.is_file():
        if not resume:
            raise ValueError(f"{out} already holds a sweep; pass --resume to continue it, or another --out")
        if spec_copy.read_text() != spec.text:
            raise ValueError(f"{out} holds a sweep of another spec; --resume needs the same spec")
    out.mkdir(parents=True, exist_ok=True)
    with atomic_path(spec_copy, suffix=".yaml") as tmp:
        tmp.write_text(spec.text)
    done = _records(out, spec)
    todo = [t for t in spec.trials if t.id not in done]
    log(f"sweep: {len(spec.trials)} trials into {out}")
    if done:
        log(f"sweep: {len(done)} of {len(spec.trials)} trials already recorded in {out}; running {len(todo)}")
    if address is None:
        # Ray starts its task workers at nice 15: beside any other busy process (a training, a test) a trial then
        # gets a few per cent of a core, and a 5 s trial takes minutes. Our trials are the work; RAY_worker_niceness
        # set by the user still wins.
        os.environ.setdefault("RAY_worker_niceness", "0")
        ray.init(num_cpus=os.cpu_count(), include_dashboard=False, log_to_driver=False, configure_logging=False)
    else:
        ray.init(address=address, log_to_driver=False, configure_logging=False)
    try:
        resources = {k: v for k, v in ray.cluster_resources().items() if k in ("CPU", "GPU", "memory")}
        nodes = sum(1 for n in ray.nodes() if n.get("Alive"))
        ray_info = {"version": ray.__version__, "address": address or "local", "nodes": nodes,
                    "resources": resources}
        if nodes > 1 and storage is None:
            log(f"sweep: {nodes} nodes: {out} and the Tune storage must be a path every node shares "
                "(--storage, e.g. an NFS mount or s3://...)")
        if todo:
            jobs = [{"trial": {"id": t.id, "scenario": t.scenario, "seed": t.seed, "config": t.config,
                               "hyper": t.hyper},
                     "dir": str((out / "trials" / t.id).resolve()), "eval_agents": spec.eval_agents,
                     "eval_episodes": spec.eval_episodes, "eval_seed": spec.eval_seed} for t in todo]
            total = len(spec.trials)

            class _Progress(tune.Callback):
                def __init__(self) -> None:
                    self.finished = len(done)

                def on_trial_result(self, iteration, trials, trial, result, **info):
                    self.finished += 1
                    what = (f"S {result['success_pct']:.1f} %" if result["status"] == "ok"
                            else f"error: {result['error']}")
                    log(f"sweep: [{self.finished}/{total}] trial {result['sweep_trial']} {result['status']} "
                        f"({result['wall_time_s']:.0f} s): {what}")

                def on_trial_error(self, iteration, trials, trial, **info):
                    self.finished += 1
                    log(f"sweep: [{self.finished}/{total}] trial failed in Ray: {trial.error_file or trial}")

            tuner = tune.Tuner(
                tune.with_resources(_tune_trainable, {"cpu": cpus_per_trial}),
                param_space={"job": tune.grid_search(jobs)},
                tune_config=tune.TuneConfig(max_concurrent_trials=max_concurrent),
                run_config=tune.RunConfig(storage_path=storage or str((out / "ray").resolve()), name="tune",
                                          verbose=0, callbacks=[_Progress()]),
            )
            grid = tuner.fit()
            # A trial that died inside Ray (its worker killed, say) has no record of its own: write it now.
            for res in grid:
                job = res.config["job"] if res.config else None
                if job and res.error is not None and not (Path(job["dir"]) / "result.json").is_file():
                    Path(job["dir"]).mkdir(parents=True, exist_ok=True)
                    with atomic_path(Path(job["dir"]) / "result.json", suffix=".json") as tmp:
                        tmp.write_text(json.dumps({"id": job["trial"]["id"], "config": job["trial"]["config"],
                                                   "status": "error", "error": str(res.error).splitlines()[0],
                                                   "model": None, "rows": [], "wall_time_s": None}) + "\n")
    finally:
        ray.shutdown()
    records = _records(out, spec)
    results = {"grid": spec.grid_keys, "trials": [records[t.id] for t in spec.trials if t.id in records],
               "aggregate": aggregate(spec, records), "ray": ray_info}
    with atomic_path(out / "results.json", suffix=".json") as tmp:
        tmp.write_text(json.dumps(results, indent=2) + "\n")
    with atomic_path(out / "results.md", suffix=".md") as tmp:
        tmp.write_text(markdown_table(results))
    return results


# --- aggregation ------------------------------------------------------------------------------------------------
def summarise(values: list[float], resamples: int = BOOTSTRAP_RESAMPLES, seed: int = 0) -> dict[str, float]:
    """``{mean, std, ci95_low, ci95_high}`` of per-seed values: the std across seeds (ddof 1; 0 for one seed)
    and a percentile bootstrap of the mean over seeds (seeded, so the same records give the same interval)."""
    v = np.asarray(values, dtype=float)
    mean = float(v.mean())
    std = float(v.std(ddof=1)) if v.size > 1 else 0.0
    if v.size > 1:
        rng = np.random.default_rng(seed)
        means = v[rng.integers(0, v.size, (resamples, v.size))].mean(axis=1)
        lo, hi = np.percentile(means, [2.5, 97.5])
    else:
        lo = hi = mean
    return {"mean": mean, "std": std, "ci95_low": float(lo), "ci95_high": float(hi)}


def aggregate(spec: Spec, records: dict[str, dict]) -> list[dict[str, Any]]:
    """One entry per configuration without the seed, over the trials that finished ``ok``."""
    groups: dict[str, list[tuple[Trial, dict]]] = {}
    for t in spec.trials:
        rec = records.get(t.id)
        key = json.dumps({k: v for k, v in t.config.items() if k != "seed"}, sort_keys=True, default=str)
        groups.setdefault(key, [])
        if rec is not None and rec.get("status") == "ok":
            groups[key].append((t, rec))
    out = []
    for key, members in groups.items():
        entry = {"config": json.loads(key), "n_seeds": len(members), "seeds": [t.seed for t, _ in members],
                 "aircraft": ", ".join(sorted({str(rec.get("aircraft", "paper")) for _, rec in members})) or "n/a",
                 "rows": []}
        for n in spec.eval_agents:
            per_seed = [next(r for r in rec["rows"] if r["agents"] == n) for _, rec in members]
            row: dict[str, Any] = {"agents": n}
            for metric in (per_seed[0] if per_seed else {}):
                if metric in SKIP_IN_AGGREGATE or isinstance(per_seed[0][metric], str):
                    continue
                vals = [r[metric] for r in per_seed if isinstance(r.get(metric), (int, float))
                        and math.isfinite(r[metric])]
                row[metric] = summarise(vals) if vals else None
            entry["rows"].append(row)
        out.append(entry)
    return out


def markdown_table(results: dict[str, Any]) -> str:
    """The aggregate as a Table-1-style table: mean ± std across training seeds
    (:data:`~corridorsb3.analysis.tables.SWEEP_TABLE`)."""
    from ..analysis.tables import SWEEP_TABLE, columns, markdown_table as md

    cols = columns(SWEEP_TABLE)
    varied = [k for k in results.get("grid", []) if k != "seed"]
    body = []
    for entry in results["aggregate"]:
        label = ", ".join(f"{k}={entry['config'].get(k)}" for k in varied) or "(all)"
        for row in entry["rows"]:
            cells = []
            for col in cols:
                s = row.get(col.key)
                cells.append("n/a" if not s else f"{s['mean']:.{col.digits}f} ± {s['std']:.{col.digits}f}")
            body.append([label, entry.get("aircraft", "paper"), str(row["agents"]), str(entry["n_seeds"]), *cells])
    lines = [md(body, ["configuration", "aircraft", "N", "seeds", *(c.header for c in cols)])]
    failed = [t for t in results["trials"] if t["status"] != "ok"]
    lines.append("")
    lines.append(f"{len(results['trials'])} trials recorded, {len(failed)} failed"
                 + "".join(f"\n- {t['id']}: {t['error']}" for t in failed))
    return "\n".join(lines) + "\n"
