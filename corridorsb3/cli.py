"""The ``corridorsb3`` command line. Usage errors print one line and exit with status 2."""

from __future__ import annotations

import argparse
import os
import sys
from typing import Sequence

import numpy as np

from .sim.config import AIRCRAFT_PRESETS, SETTINGS
from .control import CONTROLLERS
from .learn.flight import DEFAULT_CONTROLLER_SCENARIO, network_warnings, setting_label
from .learn.train_config import TEACHERS


class UsageError(Exception):
    """Bad input from the user: reported in one line, exit status 2."""


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not value > 0 or value == float("inf"):
        raise argparse.ArgumentTypeError(f"must be a finite number > 0, got {text}")
    return value


def _nonnegative_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be >= 0, got {value}")
    return value


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
    if value <= 0:
        raise argparse.ArgumentTypeError(f"must be > 0, got {value}")
    return value


def cmd_scenarios(args: argparse.Namespace) -> int:
    from .sim.registry import describe

    if args.check:
        from .sim.network import is_network_path
        from .sim.registry import load_class

        from .envs.env import resolve
        from .sim.network_lints import plausibility_warnings

        failed = 0
        for path in args.check:   # every file, even after a bad one
            try:
                if not is_network_path(path):
                    raise UsageError(f"--check {path}: a network file ends in .yaml or .yml")
                cls = load_class(path)
                scenario, config = resolve(cls())
                net = cls.network
                scenario.check_fleet(net.aircraft or 1, config)  # the file's own fleet, or the geometry alone
            except (UsageError, ValueError, OSError) as exc:
                print(f"corridorsb3: error: {exc}", file=sys.stderr)
                failed += 1
                continue
            for warning in plausibility_warnings(net, config, path):
                print(f"warning: {warning}", file=sys.stderr)
            print(f"{path}: ok: {net.counts()}, merges {', '.join(net.merges()) or 'none'}, "
                  f"splits {', '.join(net.splits()) or 'none'}; sha256 {net.sha256[:12]}")
        if failed and len(args.check) > 1:
            print(f"corridorsb3: {failed} of {len(args.check)} files failed the check", file=sys.stderr)
        return 2 if failed else 0

    rows = describe()
    w_name = max([len(r.name) for r in rows] + [4])
    w_mod = max([len(r.module) for r in rows] + [6])
    print(f"{'name':<{w_name}}  {'module or file':<{w_mod}}  description")
    for r in rows:
        print(f"{r.name:<{w_name}}  {r.module:<{w_mod}}  {r.description}")
    return 0


def _say(flight) -> None:
    """A flight's notes and warnings, on stderr."""
    for note in flight.notes:
        print(f"note: {note}", file=sys.stderr)
    for warning in flight.warnings:
        print(f"warning: {warning}", file=sys.stderr)


def cmd_demo(args: argparse.Namespace) -> int:
    from .sim.registry import load_class

    own = load_class(args.scenario).default_hyperparams().get("n_agents", 3)
    sizes = args.agents or (list(own) if isinstance(own, (list, tuple)) else [own])
    for k, n in enumerate(sizes):
        if k:
            print()
        _demo_one(args.scenario, int(n), args.seed, _env_flags(args))
    return 0


def _demo_one(scenario: str, n_agents: int, seed: int, flags: dict) -> None:
    from .control.scripted import ScriptedController
    from .envs.env import make_env
    from .sim.geometry import pairwise

    env = make_env(scenario, n_agents=n_agents, seed=seed, **flags)
    ctrl = ScriptedController(env.config, env.obs_layout)
    obs, _ = env.reset(seed=seed)
    n = env.n_agents
    min_sep = np.full(n, np.inf)
    legs = np.zeros(n, dtype=int)
    while env.agents:
        agents = list(env.agents)
        acts = ctrl(np.stack([obs[a] for a in agents]))
        obs, _, _, _, infos = env.step({a: acts[k] for k, a in enumerate(agents)})
        present = env.active | (env.arrival_step == env.step_count)   # those that arrived this step count
        _, _, d = pairwise(env.pos, present)
        min_sep = np.minimum(min_sep, d.min(axis=1))
        legs = np.maximum(legs, env.leg)
    from .analysis.tables import scenario_label

    print(f"scenario {scenario_label(scenario, 200)}, {n} aircraft ({setting_label(flags, scenario)}), seed {seed}, "
          f"scripted controller, {env.time_s:.0f} s flown")
    print(f"{'aircraft':<12} {'arrived':>7} {'time_s':>7} {'corridors':>9} {'min_sep_m':>9}")
    for i, agent in enumerate(env.possible_agents):
        arrived = env.arrival_step[i] >= 0
        t = f"{env.arrival_step[i] * env.config.dt_s:.0f}" if arrived else "-"
        ms = f"{min_sep[i]:.0f}" if np.isfinite(min_sep[i]) else "-"
        print(f"{agent:<12} {'yes' if arrived else 'no':>7} {t:>7} "
              f"{legs[i]}/{len(env.routes[i].corridors):<7} {ms:>9}")
    print(f"arrived: {int((env.arrival_step >= 0).sum())}/{n}")


class _Parser(argparse.ArgumentParser):
    """argparse, but a usage error is one line (and still exit status 2)."""

    def error(self, message: str):  # type: ignore[override]
        self.exit(2, f"{self.prog}: error: {message} (see --help)\n")


def train_flags(args: argparse.Namespace) -> dict:
    """The hyperparameters that ``train``'s options set, on top of the recipe (or of a resumed run's own)."""
    from .sim.config import expand_setting

    return {key: value for key, value in (
        ("n_agents", None if args.agents is None else (args.agents[0] if len(args.agents) == 1 else args.agents)),
        ("n_envs", args.n_envs), ("vec", args.vec), ("deconfliction", args.deconfliction),
        ("deconfliction_penalty", args.deconfliction_penalty),
        # A --setting replaces the YAML's (or the resumed run's) aircraft, metering and spawn, as on eval.
        ("env", expand_setting(_env_flags(args)) or None),
        ("warm_start", {"teacher": args.warm_start} if args.warm_start else None),
        ("compile", args.compile)) if value is not None}


def cmd_train(args: argparse.Namespace) -> int:
    from .sim.registry import load_class

    if args.scenario is None:
        if not args.resume:
            raise UsageError("--scenario is required (or --resume a model, which names its own)")
        from .learn.modelio import read_meta

        from .learn.flight import own_scenario

        args.scenario, notes = own_scenario(read_meta(args.resume))
        for note in notes:
            print(f"note: {note}", file=sys.stderr)
    load_class(args.scenario)  # before importing torch: an unknown name fails fast
    for warning in network_warnings(args.scenario, _env_flags(args)):
        print(f"warning: {warning}", file=sys.stderr)
    from .learn.recipe import resolve_recipe, run_recipe, staged_record
    from .learn.train_config import STAGED_KEYS, read_config
    from .learn.training import train

    flags = train_flags(args)
    if args.resume and args.warm_start:
        raise UsageError("--warm-start starts a new run; a resumed run keeps its own warm start and imitation "
                         "schedule")
    recipe = staged = None
    if args.resume:
        staged = staged_record(args.resume)
        if staged is not None and args.recipe:
            raise UsageError(f"--resume {args.resume} continues its own staged recipe ({staged['label']}); a "
                             "--recipe cannot change it (set the staged keys in a stage of the recipe instead)")
        # A resumed run keeps its own hyperparameters; the config may change only the staged ones.
        hyper = read_config(args.recipe) if args.recipe else {}
        fixed = sorted(set(hyper) - set(STAGED_KEYS))
        if fixed:
            raise UsageError(f"--resume keeps the run's {', '.join(fixed)}; a resumed config may set only "
                             f"{', '.join(STAGED_KEYS)}")
        hyper.update(flags)
        if args.show_recipe:
            raise UsageError("--show-recipe shows a new run's recipe; a resumed run keeps its own")
    else:
        recipe = resolve_recipe(args.scenario, args.recipe, args.setting)
        hyper = recipe.config(args.scenario, flags)
        if args.show_recipe:
            print(recipe.describe(args.scenario, flags, args.timesteps, args.max_minutes), end="")
            return 0
    if args.stop_at_timesteps is not None and (staged is not None or (recipe is not None and recipe.stages)):
        raise UsageError("--stop-at-timesteps stops a one-stage run; a staged recipe's stages end at their shares")
    from pathlib import Path

    from .learn.outputs import RunOutputs, default_out
    from .sim.registry import scenario_name

    stage_names = tuple([st["name"] for st in staged["stages"]] if staged is not None else
                        [st.name for st in recipe.stages] if recipe is not None else [])
    out = args.out
    if out is None:   # runs/NAME.zip, or the next free runs/NAME-K.zip
        found, moved = default_out(scenario_name(args.scenario), stage_names, args.resume, args.force)
        out = str(found)
        if moved:
            print(f"note: runs/{Path(scenario_name(args.scenario)).stem}.zip (or its .best/.ckpt) exists; writing "
                  f"{out} (--force overwrites)", file=sys.stderr)
    outputs = RunOutputs(Path(out), stage_names, None if args.resume is None else Path(args.resume))
    found = outputs.taken()
    if found and not args.force:
        raise UsageError(f"--out {out}: {', '.join(map(str, found))} {'exists' if len(found) == 1 else 'exist'}; "
                         "pass --force to overwrite, or name another --out")
    import time

    started = time.time()
    run = dict(out=out, seed=args.seed, total_timesteps=args.timesteps, tensorboard=args.tensorboard,
               progress=not args.no_progress, log=lambda msg: print(msg, file=sys.stderr))
    if staged is not None or (recipe is not None and recipe.stages):
        results = run_recipe(args.scenario, recipe, flags=flags, resume=args.resume, max_minutes=args.max_minutes,
                             **run)
        for r in results[:-1]:   # the earlier stages' best evaluations, which the last line does not name
            if r.best_path is not None:
                print(f"stage {r.path}: best evaluation in {r.best_path}", file=sys.stderr)
        if not results:   # every remaining stage's minutes were spent: nothing trained
            print(f"saved {out}: the run had spent every remaining stage's minutes")
            return 0
        result = results[-1]
    else:
        record = None if recipe is None else recipe.record(0, args.timesteps or hyper.total_timesteps,
                                                           args.max_minutes)
        result = train(args.scenario, hyper, resume=args.resume, recipe_record=record,
                       header=None if recipe is None else f"recipe: {recipe.label}",
                       stop_at_timesteps=args.stop_at_timesteps,
                       max_wall_s=None if args.max_minutes is None else 60.0 * args.max_minutes, **run)
    for stale in outputs.stale(started):
        stale.unlink()
        print(f"note: removed {stale}, left by the run that --force overwrote", file=sys.stderr)
    if result.interrupted:
        return 128 + int(result.signum)  # 130 for Ctrl-C, 143 for SIGTERM
    best = f"; best evaluation {result.best_score:.1f} in {result.best_path}" if result.best_path else ""
    if result.best_path and result.best_cells is not None:   # the score's fraction is only the tie-break
        best = f"; best evaluation {result.best_cells} Table 1 cells in {result.best_path}"
    if result.limit_reached:
        best += f" (stopped at --max-minutes {args.max_minutes:g})"
    elif args.stop_at_timesteps is not None and result.timesteps < (args.timesteps or hyper.total_timesteps):
        best += f" (stopped at --stop-at-timesteps {args.stop_at_timesteps})"
    print(f"saved {result.path} after {result.timesteps} timesteps, {result.wall_time_s:.0f} s{best}")
    return 0


def _flight(args: argparse.Namespace):
    """The flight that ``--model`` or ``--policy`` names, its notes and warnings said."""
    from .learn.flight import fly_controller, fly_model

    if args.policy in CONTROLLERS:
        if args.model:
            raise UsageError(f"--model {args.model} and --policy {args.policy} name two policies; give --model "
                             f"alone to fly the model, or --policy {args.policy} --scenario NAME for the baseline")
        flight = fly_controller(args.policy, args.scenario, _env_flags(args))
    elif not args.model:
        raise UsageError(f"--model is required unless --policy is one of {', '.join(CONTROLLERS)}")
    else:
        flight = fly_model(args.model, args.scenario, _env_flags(args))
    _say(flight)
    return flight


def _env_flags(args: argparse.Namespace) -> dict:
    """The env options of ``--setting`` and ``--aircraft`` (the preset on top of the setting)."""
    out: dict = {}
    if getattr(args, "setting", None):
        out["setting"] = args.setting
    if getattr(args, "aircraft", None):
        out["aircraft"] = args.aircraft
    return out


def _check_sizes(flight, sizes: Sequence[int]) -> None:
    """Every requested fleet size can be flown (bounds, spawn area) before any episode runs."""
    for n in sizes:
        try:
            flight.check_size(n)
        except ValueError as exc:
            raise UsageError(f"--agents {n}: {exc}") from None


def cmd_eval(args: argparse.Namespace) -> int:
    _check_outputs(args)
    flight = _flight(args)
    _check_sizes(flight, args.agents)
    policy, scenario, env_kwargs, label = flight.policy, flight.scenario, dict(flight.env_kwargs), flight.label

    import torch as th
    from tqdm.auto import tqdm

    from .analysis.evaluation import evaluate_rows

    th.set_num_threads(1)
    bar = tqdm(total=args.episodes * len(args.agents), unit="episode", desc=f"eval {flight.scenario_name}",
               disable=args.no_progress)
    rows, trajectories = evaluate_rows(policy, scenario, args.agents, args.episodes, seed=args.seed,
                                       env_kwargs=env_kwargs, on_batch=lambda k: bar.update(k - bar.n),
                                       deconfliction=args.deconfliction)
    bar.close()
    params = env_kwargs.get("scenario_params")
    print(format_table(rows, label + (f" (scenario_params {params})" if params else "")
                       + (f", deconfliction {args.deconfliction}" if args.deconfliction != "none" else ""),
                       wide=args.wide))
    _write_outputs(args, rows, trajectories, flight, label)
    return 0


def _check_outputs(args: argparse.Namespace) -> None:
    """--json, --csv and --trajectories can be written, before anything is flown."""
    from pathlib import Path

    from .learn.training import check_writable_dir

    for flag, path in (("--json", args.json), ("--csv", args.csv)):
        if path:
            check_writable_dir(Path(path), flag[2:])
    if args.trajectories:
        tdir = Path(args.trajectories)
        if tdir.exists() and not tdir.is_dir():
            raise UsageError(f"--trajectories {tdir} is not a folder")
        # An existing folder must be writable; a new one needs a writable parent.
        check_writable_dir(tdir / "probe" if tdir.is_dir() else tdir, "trajectories")


def _row_tags(args: argparse.Namespace, flight) -> dict:
    """What flew where, on every row, so that rows of several runs can be told apart once combined."""
    return {"policy": args.policy, "model": flight.model, "setting": flight.setting, "aircraft": flight.aircraft}


def _write_outputs(args: argparse.Namespace, rows: list[dict], trajectories, flight, label: str,
                   extra: dict | None = None) -> None:
    """--json, --csv and --trajectories of eval and bluesky: every output of the run is written together, or none
    is. ``extra`` goes into the JSON document (what else describes the run)."""
    import json
    from pathlib import Path

    from . import __version__
    from .analysis.tables import scenario_label
    from .fileio import atomic_paths

    outputs = []
    scenario = flight.scenario_name
    who = _row_tags(args, flight)
    tagged = [{**who, **row} for row in rows]
    if args.json:
        doc = {"rows": tagged, **who, "scenario": scenario, "label": label,
               "package_version": __version__, **(extra or {})}
        outputs.append((Path(args.json), lambda p: p.write_text(json.dumps(doc, indent=2) + "\n")))
    if args.csv:
        outputs.append((Path(args.csv), lambda p: _write_csv(p, tagged)))
    if args.trajectories:
        Path(args.trajectories).mkdir(parents=True, exist_ok=True)
        for row, tr in zip(rows, trajectories):
            outputs.append((Path(args.trajectories) / f"{scenario_label(scenario, 200)}_{row['agents']}.npz",
                            tr.write_npz))
    if outputs:
        with atomic_paths([p for p, _ in outputs]) as tmps:
            for (_, write), tmp in zip(outputs, tmps):
                write(tmp)
        for path, _ in outputs:
            print(f"wrote {path}", file=sys.stderr)


def cmd_bluesky(args: argparse.Namespace) -> int:
    _require_bluesky()
    from .bridges.bluesky import BlueSkyConfig

    bconfig = BlueSkyConfig(actype=args.actype, bank_deg=args.bank_deg, ref_lat_deg=args.ref_lat,
                            ref_lon_deg=args.ref_lon, resolution=args.resolution, workdir=args.bluesky_dir,
                            substeps=args.substeps)
    bconfig.validate()
    if args.resolution != "off" and args.deconfliction != "none":
        raise UsageError(f"--resolution {args.resolution} and --deconfliction {args.deconfliction} would stack two "
                         "resolvers; give one resolution (BlueSky's or the package's)")
    if args.bluesky_dir and os.path.exists(args.bluesky_dir) and not os.path.isdir(args.bluesky_dir):
        raise UsageError(f"--bluesky-dir {args.bluesky_dir} is not a folder")
    _check_outputs(args)
    flight = _flight(args)
    _check_sizes(flight, args.agents)
    from tqdm.auto import tqdm

    from .bridges.report import fly_in_bluesky, gap_line, los_lines

    bar = tqdm(total=args.episodes * len(args.agents), unit="episode", desc=f"bluesky {flight.scenario_name}",
               disable=args.no_progress)
    run = fly_in_bluesky(flight.policy, flight.scenario, flight.env_kwargs, flight.aircraft, bconfig, args.agents,
                         args.episodes, seed=args.seed, deconfliction=args.deconfliction, compare=args.compare,
                         on_batch=lambda k: bar.update(k - bar.n))
    bar.close()
    print(format_table(run.rows, f"{flight.label}, flown in {run.flown}", wide=args.wide))
    print("\n".join(los_lines(run.rows)))
    extra = {"bluesky": run.settings}
    if args.compare:
        print(format_table(run.engine_rows, f"{flight.label}, flown in corridorsb3's engine (same seeds)",
                           wide=args.wide))
        tags = {**_row_tags(args, flight), "simulator": "corridorsb3"}
        extra.update(engine_rows=[{**tags, **r} for r in run.engine_rows], gap_rows=run.gaps)
        print(gap_line(run.gaps))
    _write_outputs(args, run.rows, run.trajectories, flight, f"{flight.label}, flown in {run.flown}", extra)
    return 0


def _write_csv(path, rows: list[dict]) -> None:
    import csv

    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)


def format_table(rows: list[dict], label: str, wide: bool = False) -> str:
    """Rows laid out like the paper's Table 1 under a line naming the policy, then a line per column saying what
    it holds. By default Table 1's cells and the safety columns, within 100 characters
    (:data:`~corridorsb3.analysis.tables.EVAL_TABLE_COMPACT`); ``wide``: every column
    (:data:`~corridorsb3.analysis.tables.EVAL_TABLE`: Δd in both forms, per episode and pooled)."""
    from .analysis.tables import COLUMN_HELP, EVAL_TABLE, EVAL_TABLE_COMPACT, text_table

    names = EVAL_TABLE if wide else EVAL_TABLE_COMPACT
    legend = "; ".join(COLUMN_HELP[n] for n in names if n in COLUMN_HELP)
    import textwrap

    return (f"policy: {label}\n" + text_table(rows, names) + "\n"
            + textwrap.fill(legend + ("" if wide else "; --wide: every column"), width=100))


def cmd_plot(args: argparse.Namespace) -> int:
    from pathlib import Path

    from .learn.training import check_writable_dir

    if not args.out.lower().endswith(".png"):
        raise UsageError(f"--out must be a .png file, got {args.out}")
    check_writable_dir(Path(args.out), "figure")
    if args.gif:
        if not args.gif.lower().endswith(".gif"):
            raise UsageError(f"--gif must be a .gif file, got {args.gif}")
        check_writable_dir(Path(args.gif), "animation")
    if args.trajectories:
        return _plot_recorded(args)
    if args.episode != 0:
        raise UsageError("--episode picks an episode of --trajectories FILE; a flown plot draws its one episode")
    if len(args.agents) != 1:
        raise UsageError(f"plot draws one episode: give one --agents, not {len(args.agents)}")
    n_agents = args.agents[0]
    flight = _flight(args)
    _check_sizes(flight, [n_agents])
    from .analysis.evaluation import run_episodes
    from .analysis.plotting import animate_episode, plot_episode

    from .analysis.tables import scenario_label

    tr = run_episodes(flight.policy, flight.scenario, n_agents, 1, seed=args.seed, env_kwargs=flight.env_kwargs,
                      deconfliction=args.deconfliction)
    arrived = int((tr.arrival_step[0] >= 0).sum())
    flown = Path(args.model).name if args.policy == "model" else args.policy   # the file, not its whole path
    title = (f"{scenario_label(flight.scenario_name, 200)}, {n_agents} aircraft, seed {args.seed}, {flown}, "
             f"{setting_label(flight.env_kwargs, flight.scenario)}"
             + (f", deconfliction {args.deconfliction}" if args.deconfliction != "none" else "")
             + f": {arrived}/{n_agents} arrived")
    plot_episode(tr, args.out, title=title)
    print(f"wrote {args.out}")
    if args.gif:
        from tqdm.auto import tqdm

        with tqdm(unit="frame", desc=f"gif {Path(args.gif).name}", file=sys.stderr) as bar:
            def advance(frame: int, n_frames: int) -> None:
                if bar.total != n_frames:   # the first call gives the total
                    bar.total = n_frames
                    bar.refresh()
                    return
                bar.update(1)

            animate_episode(tr, args.gif, progress=advance)
        print(f"wrote {args.gif}")
    return 0


def _plot_recorded(args: argparse.Namespace) -> int:
    """``plot --trajectories FILE``: draw an episode recorded by eval or bluesky, without flying anything."""
    from pathlib import Path

    from .analysis.plotting import animate_episode, plot_episode
    from .analysis.trajectories import Trajectories

    if (args.model or args.policy != "model" or args.scenario or args.aircraft or args.setting
            or args.deconfliction != "none"):
        raise UsageError("--trajectories draws a recorded file; --model, --policy, --scenario, --aircraft, --setting "
                         "and --deconfliction fly a new episode")
    path = Path(args.trajectories)
    if not path.is_file():
        raise UsageError(f"--trajectories {path}: no such file")
    try:
        tr = Trajectories.load_npz(path)
    except Exception as exc:   # an empty, truncated or foreign file: numpy, zipfile and the dataclass disagree
        raise UsageError(f"--trajectories {path} is not a recorded trajectories file "
                         f"({type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''})") from None
    if not 0 <= args.episode < tr.n_episodes:
        raise UsageError(f"--episode {args.episode}: {path} holds episodes 0-{tr.n_episodes - 1}")
    arrived = int((tr.arrival_step[args.episode] >= 0).sum())
    flown = "BlueSky" if tr.simulator_los is not None else "corridorsb3's engine"
    title = (f"{path.name}, episode {args.episode}, {tr.n_agents} aircraft, flown in {flown}: "
             f"{arrived}/{tr.n_agents} arrived")
    plot_episode(tr, args.out, episode=args.episode, title=title)
    print(f"wrote {args.out}")
    if args.gif:
        animate_episode(tr, args.gif, episode=args.episode)
        print(f"wrote {args.gif}")
    return 0


def cmd_networks_sample(args: argparse.Namespace) -> int:
    """``networks sample``: draw one random network (the ``random`` scenario's generator), write it as a network
    file, and optionally a PNG of it flown by the sequencer."""
    from pathlib import Path

    import yaml

    from .envs.env import resolve
    from .fileio import atomic_path
    from .learn.training import check_writable_dir
    from .sim.generator import RandomNetworks, sample_network
    from .sim.network_scenario import network_scenario_class

    out = Path(args.out)
    if not out.name.lower().endswith((".yaml", ".yml")):
        raise UsageError(f"--out must be a .yaml file, got {args.out}")
    if args.png and not args.png.lower().endswith(".png"):
        raise UsageError(f"--png must be a .png file, got {args.png}")
    for path in (out, Path(args.png) if args.png else None):
        if path is not None and path.exists() and not args.force:
            raise UsageError(f"{path} exists; use --force to overwrite it")
    params = {}
    known = sorted(f for f in RandomNetworks().params() if not f.startswith("_"))
    for item in args.param or []:
        key, sep, value = item.partition("=")
        if not sep or key not in known:
            raise UsageError(f"--param {item}: give KEY=VALUE with KEY one of {', '.join(known)}")
        try:
            params[key] = yaml.safe_load(value)
        except yaml.YAMLError:
            raise UsageError(f"--param {item}: the value is not a number, a list or null") from None
    space, config = resolve("random", scenario_params=params, **_env_flags(args))
    net = sample_network(space, args.seed, config, with_text=True)
    scenario = network_scenario_class(net, str(out))()
    if args.png:
        scenario.check_fleet(args.agents, config)   # before anything is written
    for path, what in ((out, "network"), (Path(args.png) if args.png else None, "figure")):
        if path is not None:
            check_writable_dir(path, what)
    with atomic_path(out) as tmp:
        tmp.write_text(net.text)
    print(f"wrote {out}: {net.name}, {net.counts()}, merges {', '.join(net.merges()) or 'none'}, splits "
          f"{', '.join(net.splits()) or 'none'} ({setting_label(_env_flags(args))})")
    if args.png:
        from .analysis.evaluation import run_episodes
        from .analysis.plotting import plot_episode
        from .control import make_controller
        from .envs.env import make_env

        probe = make_env(scenario, n_agents=args.agents, **_env_flags(args))
        ctl = make_controller("sequencer", probe.config, probe.obs_layout)
        tr = run_episodes(ctl, scenario, args.agents, 1, seed=args.seed, env_kwargs=_env_flags(args))
        arrived = int((tr.arrival_step[0] >= 0).sum())
        plot_episode(tr, args.png, title=f"{out.name} ({net.name}), {args.agents} aircraft, seed {args.seed}, "
                                          f"sequencer, {setting_label(_env_flags(args))}: {arrived}/{args.agents} "
                                          "arrived")
        print(f"wrote {args.png}")
    return 0


def cmd_sweep(args: argparse.Namespace) -> int:
    from pathlib import Path

    from .learn.sweep import load_spec

    spec = load_spec(args.spec)  # every trial validated before Ray is even imported
    try:
        import ray  # noqa: F401
        from ray import tune  # noqa: F401
    except ImportError:
        raise UsageError("corridorsb3 sweep needs Ray Tune: pip install 'corridorsb3[sweep]'") from None
    from .learn.sweep import run_sweep

    out = Path(args.out)
    results = run_sweep(spec, out, address=args.address, cpus_per_trial=args.cpus_per_trial,
                        max_concurrent=args.max_concurrent, resume=args.resume, storage=args.storage,
                        log=lambda m: print(m, file=sys.stderr))
    failed = sum(t["status"] != "ok" for t in results["trials"])
    print(f"wrote {out / 'results.json'} and {out / 'results.md'}: {len(results['trials'])} trials, "
          f"{failed} failed")
    return 0


def cmd_benchmark(args: argparse.Namespace) -> int:
    import dataclasses
    import datetime as dt
    from pathlib import Path

    from .learn.benchmark import BenchmarkSpec, run_benchmark, write_outputs

    spec = BenchmarkSpec.read(args.spec)
    if args.tables_only and (args.episodes is not None or args.seeds is not None):
        raise UsageError("--tables-only flies nothing: --episodes and --seeds are those of the rows read")
    if args.episodes is not None:
        spec = dataclasses.replace(spec, episodes=args.episodes)
    if args.seeds is not None:
        if len(set(args.seeds)) != len(args.seeds):
            raise UsageError("--seeds must not repeat a seed")
        spec = dataclasses.replace(spec, seeds=tuple(args.seeds))
    spec.check(models=not args.tables_only)   # every scenario and zip, and every output's folder, before any flight
    from .learn.training import check_writable_dir

    if args.doc:   # a document whose markers are broken is refused before anything flies
        from .learn.benchmark import replace_section

        check_writable_dir(Path(args.doc), "document")
        replace_section(Path(args.doc).read_text() if Path(args.doc).exists() else "", spec.name, "")
    worlds = {} if args.tables_only else _benchmark_worlds(spec, args)   # before any folder is made
    check_writable_dir(Path(args.out) / "rows.json", "benchmark results")
    if args.tables_only:   # the tables of the rows already flown, with the command and date that flew them
        from .learn.benchmark import read_outputs

        rows, paired, command, date, version = read_outputs(Path(args.out), spec)
        spec = dataclasses.replace(spec, episodes=rows[0]["episodes"] if rows else spec.episodes)
    else:
        rows, paired = run_benchmark(spec, log=lambda m: print(m, file=sys.stderr), worlds=worlds)
        import shlex

        command = "corridorsb3 " + shlex.join(args.argv)
        date = dt.datetime.now(dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
        version = None
    for path in write_outputs(Path(args.out), spec, rows, paired, command, date, version):
        print(f"wrote {path}")
    if args.doc:   # the spec's section of a generated document, replaced in place
        from .fileio import atomic_path
        from .learn.benchmark import replace_section

        doc = Path(args.doc)
        text = replace_section(doc.read_text() if doc.exists() else "", spec.name,
                               (Path(args.out) / "tables.md").read_text())
        with atomic_path(doc, suffix=".md") as tmp:
            tmp.write_text(text)
        print(f"wrote {doc} (section {spec.name!r})")
    return 0


def _require_bluesky(why: str = "") -> None:
    """The ``[bluesky]`` extra, checked before anything is loaded or flown: a usage error naming how to install it."""
    from .bridges.bluesky import INSTALL_HINT

    try:
        import bluesky  # noqa: F401
    except ImportError:
        raise UsageError(why + INSTALL_HINT) from None


def _benchmark_worlds(spec, args: argparse.Namespace) -> dict:
    """The worlds a spec flies in beyond the engine. BlueSky is an optional extra that only the CLI imports
    (DEVELOPERS.md), so the driver is handed its world."""
    if not {"bluesky", "bluesky-mvp"} & set(spec.worlds):
        if args.bluesky_dir:
            raise UsageError(f"--bluesky-dir: benchmark {spec.name!r} does not fly in BlueSky (worlds: "
                             f"{', '.join(spec.worlds)})")
        return {}
    if os.path.exists(args.bluesky_dir or "") and not os.path.isdir(args.bluesky_dir):
        raise UsageError(f"--bluesky-dir {args.bluesky_dir} is not a folder")
    _require_bluesky(f"benchmark {spec.name!r} flies in BlueSky: ")
    from .bridges.bluesky import BlueSkyConfig, BlueSkyWorld

    return {name: (lambda preset, resolution=resolution: BlueSkyWorld(
                BlueSkyConfig(workdir=args.bluesky_dir, resolution=resolution), preset=preset))
            for name, resolution in (("bluesky", "off"), ("bluesky-mvp", "mvp"))}


def cmd_select(args: argparse.Namespace) -> int:
    from .learn.modelio import read_meta
    from .learn.selection import select

    for path in args.candidates:   # every zip readable, and a generalist's, before hours of evaluation
        meta = read_meta(path)
        if args.scenario == "random" and meta["scenario"] != "random":
            raise UsageError(f"{path} was trained on {meta['scenario']!r}: --scenario random selects among "
                             "generalists (models of random networks)")
    best = select(args.candidates, args.scenario, args.episodes, args.setting, report=lambda m: print(m, flush=True))
    print(f"selected {best.path}")
    return 0


DESCRIPTION = """corridorsb3: decentralised multi-agent RL for fixed-wing aircraft in Advanced Air Mobility corridors.
Train a shared PPO policy, evaluate models and baseline controllers on the paper's metrics, plot flights, check
network files. Usage errors print one line and exit with status 2."""

#: What every ``--agents`` takes: one or more fleet sizes.
AGENTS_HELP = "aircraft per episode: one or more fleet sizes"


class _Help(argparse.ArgumentDefaultsHelpFormatter):
    """Shows each option's default, but not the ``None`` of an option whose default is explained in its help."""

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        if action.default is None or action.default is False or action.default == argparse.SUPPRESS \
                or "default" in text:
            return text
        return super()._get_help_string(action)


def _common(p: argparse.ArgumentParser, agents_default, agents_help: str = AGENTS_HELP,
            seed_help: str = "seed of the episodes") -> None:
    p.add_argument("--agents", type=_positive_int, nargs="+", default=agents_default, help=agents_help)
    p.add_argument("--seed", type=int, default=0, help=seed_help)


def _flyer(p: argparse.ArgumentParser, layer_help: str) -> None:
    """The options of eval and plot that choose what flies and how."""
    p.add_argument("--model", default=None, help="model zip, loaded without unpickling (--policy model)")
    p.add_argument("--policy", choices=["model", *CONTROLLERS], default="model",
                   help="the --model zip, or a baseline controller: scripted (yield rule) or sequencer (slots, "
                        "lanes)")
    p.add_argument("--scenario", default=None,
                   help=f"scenario name, installed network name or network file (default: the model's own; "
                        f"{DEFAULT_CONTROLLER_SCENARIO} for a baseline controller)")
    p.add_argument("--deconfliction", choices=["none", "mvp", "cbf"], default="none", help=layer_help)
    p.add_argument("--setting", choices=list(SETTINGS), default=None,
                   help="fly in this setting: paper, or authors-code (their aircraft, no metering, their spawn; the "
                        "like-for-like Table 1) (default: the model's own; paper for a baseline controller)")
    p.add_argument("--aircraft", choices=list(AIRCRAFT_PRESETS), default=None,
                   help="aircraft preset to fly, on top of --setting (default: the model's own limits)")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="corridorsb3", description=DESCRIPTION)
    from . import __version__

    parser.add_argument("--version", action="version", version=f"corridorsb3 {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    def add(name: str, text: str) -> argparse.ArgumentParser:
        return sub.add_parser(name, help=text, description=text, formatter_class=_Help)

    p = add("scenarios", "list the installed scenario plugins and network files, or check network files")
    p.add_argument("--check", nargs="+", metavar="FILE", default=None,
                   help="validate network files (docs/networks.md) without flying them; every file is reported")
    p.set_defaults(func=cmd_scenarios)

    p = add("networks", "random corridor networks: draw one from the generator of --scenario random")
    nsub = p.add_subparsers(dest="networks_command", required=True, parser_class=_Parser)
    q = nsub.add_parser("sample", help="write one sampled network as a network file (and a PNG of it flown)",
                        description="draw one network from the random scenario's generator (docs/networks.md) "
                                    "and write it as a network file that flies as the draw does",
                        formatter_class=_Help)
    q.add_argument("--seed", type=_nonnegative_int, default=0,
                   help="the network's seed (the same seed, the same network)")
    q.add_argument("--out", required=True, help="the network file to write (.yaml)")
    q.add_argument("--png", default=None, help="also draw it, flown by the sequencer, to this PNG")
    q.add_argument("--agents", type=_positive_int, default=5, help="aircraft flown in the --png episode")
    q.add_argument("--param", action="append", metavar="KEY=VALUE",
                   help="a generator parameter, e.g. --param inflows=[2,3] (repeatable; docs/networks.md)")
    q.add_argument("--setting", choices=list(SETTINGS), default=None,
                   help="the setting whose aircraft the turn radii are drawn for (default: paper)")
    q.add_argument("--aircraft", choices=list(AIRCRAFT_PRESETS), default=None,
                   help="aircraft preset, on top of --setting")
    q.add_argument("--force", action="store_true", help="overwrite --out and --png")
    q.set_defaults(func=cmd_networks_sample)

    p = add("demo", "fly one episode per fleet size with the scripted controller and summarise each aircraft")
    p.add_argument("--scenario", default="consecutive", help="scenario name, installed network name or file")
    _common(p, None, AGENTS_HELP + " (default: the scenario's own, else 3)")
    p.add_argument("--setting", choices=list(SETTINGS), default=None, help="setting (default: paper)")
    p.add_argument("--aircraft", choices=list(AIRCRAFT_PRESETS), default=None,
                   help="aircraft preset, on top of --setting (default: the setting's)")
    p.set_defaults(func=cmd_demo)

    p = add("train", "train a shared PPO policy on a scenario")
    p.add_argument("--scenario", default=None,
                   help="scenario name, installed network name or file (default with --resume: the model's)")
    _common(p, None, AGENTS_HELP + "; several mix them over the env copies (default: YAML)",
            "seed of the run (its episodes and PPO)")
    p.add_argument("--timesteps", type=_positive_int, default=None,
                   help="total agent-steps to reach, rounded up to whole rollouts (default: YAML, or the resumed "
                        "run's total)")
    p.add_argument("--n-envs", type=_positive_int, default=None, help="env copies (default: YAML)")
    p.add_argument("--vec", choices=["batched", "supersuit"], default=None,
                   help="training vector: batched (on the Fleet engine) or supersuit (default: YAML, batched)")
    p.add_argument("--deconfliction", choices=["none", "mvp", "cbf"], default=None,
                   help="train with this tactical layer in the loop (batched vector; default: YAML, none)")
    p.add_argument("--deconfliction-penalty", type=float, default=None,
                   help="reward cost of the layer's squared correction per step (default: YAML, 0)")
    p.add_argument("--setting", choices=list(SETTINGS), default=None,
                   help="train in this setting: paper, or authors-code (their aircraft, no metering, their spawn) "
                        "(default: YAML env, else paper)")
    p.add_argument("--aircraft", choices=list(AIRCRAFT_PRESETS), default=None,
                   help="aircraft preset, on top of --setting (default: YAML env.aircraft, else paper)")
    p.add_argument("--out", default=None,
                   help="model zip (default: runs/SCENARIO.zip, or runs/SCENARIO-K.zip if that exists)")
    p.add_argument("--force", action="store_true", help="overwrite an existing --out (and its .best/.ckpt zips)")
    p.add_argument("--recipe", "--config", dest="recipe", default=None,
                   help="training recipe: a YAML file (on the packaged defaults), 'none' (the packaged defaults "
                        "alone), or 'default' (the scenario's own for --setting); with --resume, a file of staged "
                        "keys (default: the scenario's recipe; on resume, the run's own)")
    p.add_argument("--show-recipe", action="store_true",
                   help="print the resolved recipe (every hyperparameter, the stages and where they end) and exit")
    p.add_argument("--resume", default=None, help="continue from this model or checkpoint zip")
    p.add_argument("--warm-start", choices=[t for t in TEACHERS if t != "none"], default=None,
                   help="clone this controller (behaviour cloning, then DAgger) before PPO, then imitate it with a "
                        "decaying weight (YAML: warm_start)")
    p.add_argument("--compile", action=argparse.BooleanOptionalAction, default=None,
                   help="torch.compile the policy for training: faster updates after a minute of compiling; "
                        "needs a C++ compiler (default: the recipe's compile)")
    p.add_argument("--tensorboard", default=None, help="write TensorBoard logs to this folder")
    p.add_argument("--max-minutes", type=_positive_float, default=None,
                   help="stop and save once the run (all resumed stages included) has trained this long")
    p.add_argument("--stop-at-timesteps", type=_positive_int, default=None, metavar="N",
                   help="stop after the first whole rollouts that reach N agent-steps, the schedules still spanning "
                        "--timesteps: the stop point of a --max-minutes run, on any machine")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_train)

    p = add("eval", "evaluate a model (or a baseline controller) on the paper's metrics")
    _flyer(p, "tactical safety layer under the policy (metrics are of the flown trajectories)")
    _common(p, [3, 5, 10])
    p.add_argument("--episodes", type=_positive_int, default=100, help="episodes per fleet size")
    p.add_argument("--json", default=None, help="write the rows as JSON (with policy, model, setting, scenario)")
    p.add_argument("--csv", default=None, help="write the rows as CSV (with policy, model, setting columns)")
    p.add_argument("--trajectories", default=None, help="write DIR/NAME_AGENTS.npz per row")
    p.add_argument("--wide", action="store_true", help="every column (Δd in both forms, clean%%, filter%%)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_eval)

    p = add("plot", "fly one episode and draw the trajectories to PNG (and GIF)")
    _flyer(p, "tactical safety layer under the policy; the plot marks where it intervened")
    _common(p, [10], AGENTS_HELP + " (plot draws one)")
    p.add_argument("--out", required=True, help="PNG file")
    p.add_argument("--gif", default=None, help="also write an animation to this .gif")
    p.add_argument("--trajectories", default=None,
                   help="draw this recorded file (eval or bluesky --trajectories) instead of flying an episode")
    p.add_argument("--episode", type=int, default=0,
                   help="with --trajectories: which of its episodes (--agents and --seed are the file's)")
    p.set_defaults(func=cmd_plot)

    p = add("bluesky", "fly a model (or a baseline controller) in BlueSky, TU Delft's air-traffic simulator "
                       "(the [bluesky] extra), on the paper's metrics and BlueSky's own LoS count")
    _flyer(p, "the package's tactical layer under the policy (BlueSky's own: --resolution mvp)")
    _common(p, [3, 5, 10], seed_help="seed of the episodes (the same spawns as eval's)")
    p.add_argument("--episodes", type=_positive_int, default=20, help="episodes per fleet size")
    p.add_argument("--actype", default=None,
                   help="BlueSky aircraft type (default: EC35, the closest envelope to both presets; docs/bluesky.md)")
    p.add_argument("--bank-deg", type=_positive_float, default=None,
                   help="autopilot bank limit, deg (default: the bank that turns at the preset's rate at the type's "
                        "top speed, at most 45; paper on the EC35: 28.8; BlueSky's own default is 25)")
    p.add_argument("--resolution", choices=["off", "mvp"], default="off",
                   help="BlueSky's own conflict resolution (RESO MVP, horizontal, the mvp layer's look-ahead)")
    p.add_argument("--substeps", type=_positive_int, default=1,
                   help="BlueSky steps per env step (its DT is the env's over this; targets held)")
    p.add_argument("--ref-lat", type=float, default=0.0, help="latitude of the layout's origin, deg")
    p.add_argument("--ref-lon", type=float, default=0.0, help="longitude of the layout's origin, deg")
    p.add_argument("--bluesky-dir", default=None,
                   help="BlueSky's folder (settings, navigation cache: later starts take 6 s, not 15); "
                        "default: a temporary folder, removed at exit")
    p.add_argument("--compare", action="store_true",
                   help="also fly the package's engine on the same seeds; print its table and the gap")
    p.add_argument("--json", default=None, help="write the rows as JSON (with the BlueSky settings)")
    p.add_argument("--csv", default=None, help="write the rows as CSV")
    p.add_argument("--trajectories", default=None,
                   help="write DIR/NAME_AGENTS.npz per row (BlueSky's states; plot --trajectories draws them)")
    p.add_argument("--wide", action="store_true", help="every column (Δd in both forms, clean%%, filter%%)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_bluesky)

    p = add("benchmark", "fly a benchmark spec: policies x scenarios x sizes x seeds x settings x layers")
    p.add_argument("spec", help="benchmark YAML (corridorsb3.learn.benchmark; benchmarks/specs/ has the repo's)")
    p.add_argument("--out", required=True, help="folder for rows.csv, rows.json and tables.md")
    p.add_argument("--episodes", type=_positive_int, default=None, help="episodes per row (default: the spec's)")
    p.add_argument("--seeds", type=_nonnegative_int, nargs="+", default=None, help="default: the spec's")
    p.add_argument("--doc", default=None,
                   help="also replace the spec's section of this Markdown file (docs/results.md), or append it")
    p.add_argument("--bluesky-dir", default=None,
                   help="BlueSky's folder for a spec with worlds: [.., bluesky] (default: a temporary one)")
    p.add_argument("--tables-only", action="store_true",
                   help="fly nothing: rebuild tables.md (and --doc) from OUT/rows.json of an earlier run of the spec")
    p.set_defaults(func=cmd_benchmark)

    p = add("select", "pick the best of candidate zips on validation episodes (the paper's Table 1 cells)")
    p.add_argument("candidates", nargs="+", help="model zips; a tie keeps the earlier one (list the shipped first)")
    p.add_argument("--scenario", required=True, choices=["single", "consecutive", "split", "random"],
                   help="single, consecutive or split (15 cells), or random (a generalist: 45 cells on the three)")
    p.add_argument("--episodes", type=_positive_int, default=60, help="validation episodes per fleet size")
    p.add_argument("--setting", choices=list(SETTINGS), default=None,
                   help="fly every candidate in this setting (default: each in its own)")
    p.set_defaults(func=cmd_select)

    p = add("sweep", "train and evaluate a grid of configurations on Ray Tune")
    p.add_argument("spec", help="sweep YAML: grid, fixed, eval")
    p.add_argument("--out", required=True, help="folder for the trials, results.json and results.md")
    p.add_argument("--address", default=None, help="join this Ray cluster (default: start a local Ray)")
    p.add_argument("--cpus-per-trial", type=_positive_float, default=1.0, help="CPUs reserved per trial")
    p.add_argument("--max-concurrent", type=_positive_int, default=None, help="default: as the CPUs allow")
    p.add_argument("--storage", default=None,
                   help="Tune's storage path or URI (default OUT/ray); shared by all nodes of a cluster")
    p.add_argument("--resume", action="store_true", help="continue OUT's sweep; recorded trials are kept")
    p.set_defaults(func=cmd_sweep)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    args.argv = list(sys.argv[1:] if argv is None else argv)   # what a result file records as its command
    try:
        return int(args.func(args) or 0)
    except (UsageError, ValueError, OSError) as exc:
        print(f"corridorsb3: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("corridorsb3: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
