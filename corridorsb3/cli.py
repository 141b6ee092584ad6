"""The ``corridorsb3`` command line: each command parses its options, resolves what it flies, and calls the package.
Usage errors print one line and exit with status 2."""

from __future__ import annotations

import argparse
import shlex
import sys
from pathlib import Path
from typing import Sequence

from .control import CONTROLLERS
from .envs.spec import EnvSpec
from .learn.flight import setting_label


class UsageError(Exception):
    """Bad input from the user: reported in one line, exit status 2."""


def _err(line: str) -> None:
    print(line, file=sys.stderr)


def cmd_scenarios(args: argparse.Namespace) -> int:
    if not args.check:
        from .sim.registry import describe

        rows = describe()
        w_name, w_mod = max([len(r.name) for r in rows] + [4]), max([len(r.module) for r in rows] + [6])
        print(f"{'name':<{w_name}}  {'module or file':<{w_mod}}  description")
        for r in rows:
            print(f"{r.name:<{w_name}}  {r.module:<{w_mod}}  {r.description}")
        return 0
    from .envs.network_check import check_network_file

    failed = 0
    for path in args.check:   # every file, even after a bad one
        try:
            checked = check_network_file(path)
        except (ValueError, OSError) as exc:
            _err(f"corridorsb3: error: {exc}")
            failed += 1
            continue
        for warning in checked.warnings:
            _err(f"warning: {warning}")
        print(f"{path}: ok: {checked.summary}")
    if failed and len(args.check) > 1:
        _err(f"corridorsb3: {failed} of {len(args.check)} files failed the check")
    return 2 if failed else 0


def _env_flags(args: argparse.Namespace) -> dict:
    """The env options of ``--setting``, ``--aircraft`` (the preset on top of the setting), ``--aircraft-mix`` and
    ``--layout``."""
    out = {k: getattr(args, k) for k in ("setting", "aircraft") if getattr(args, k, None)}
    mix = getattr(args, "aircraft_mix", None)
    if mix:
        if len({name for name, _ in mix}) < len(mix):
            raise UsageError("--aircraft-mix names a preset twice")
        out["aircraft_mix"] = dict(mix)
    if getattr(args, "layout", None) is not None:
        out["observation"] = {"layout": args.layout}
    return out


def cmd_demo(args: argparse.Namespace) -> int:
    from .analysis.demo import demo_report
    from .sim.registry import load_class

    recipe_sizes = load_class(args.scenario).default_hyperparams().get("n_agents", 3)
    sizes = args.agents or (list(recipe_sizes) if isinstance(recipe_sizes, (list, tuple)) else [recipe_sizes])
    flags = _env_flags(args)
    label = setting_label(EnvSpec(overrides=flags), args.scenario)
    stream = load_class(args.scenario)().stream() is not None
    if stream:
        from .analysis.stream_demo import stream_demo_report
    for k, n in enumerate(sizes):   # each report as it is flown
        report = stream_demo_report if stream else demo_report
        print(("\n" if k else "") + report(args.scenario, int(n), args.seed, label, flags))
    return 0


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
    from .learn.launch import TrainRequest, launch, show_recipe

    if args.show_recipe:
        if args.resume:
            raise UsageError("--show-recipe shows a new run's recipe; a resumed run keeps its own")
        if args.scenario is None:
            raise UsageError("--scenario is required (or --resume a model, which names its own)")
        print(show_recipe(args.scenario, args.recipe, args.setting, train_flags(args), args.timesteps,
                          args.max_minutes, _env_flags(args), log=_err), end="")
        return 0
    return launch(TrainRequest(
        scenario=args.scenario, flags=train_flags(args), overrides=_env_flags(args), recipe=args.recipe,
        setting=args.setting, resume=args.resume, warm_start=args.warm_start, out=args.out, force=args.force,
        seed=args.seed, timesteps=args.timesteps, max_minutes=args.max_minutes,
        stop_at_timesteps=args.stop_at_timesteps, tensorboard=args.tensorboard, progress=not args.no_progress),
        report=print, log=_err)


def _flight(args: argparse.Namespace, sizes: Sequence[int] | None, default: Sequence[int] = (3, 5, 10)):
    """The flight that ``--model`` or ``--policy`` names, its notes and warnings said, every size checked. Without
    ``sizes`` (no ``--agents``), ``args.agents`` becomes a stream's slots, or ``default``."""
    from .learn.flight import fly_controller, fly_model

    if args.policy in CONTROLLERS:
        if args.model:
            raise UsageError(f"--model {args.model} and --policy {args.policy} name two policies; give --model "
                             f"alone to fly the model, or --policy {args.policy} --scenario NAME for the baseline")
        flight = fly_controller(args.policy, args.scenario, _env_flags(args))
    elif not args.model:
        raise UsageError(f"--model is required unless --policy is one of {', '.join(CONTROLLERS)}")
    else:
        if getattr(args, "layout", None) is not None:
            raise UsageError("--layout chooses a baseline controller's observation; a model flies its own layout "
                             "(its corridorsb3.json obs_layout)")
        flight = fly_model(args.model, args.scenario, _env_flags(args))
    for note in flight.notes:
        _err(f"note: {note}")
    for warning in flight.warnings:
        _err(f"warning: {warning}")
    if sizes is None:
        sizes = args.agents = flight.default_sizes(default)
    for n in sizes:   # bounds and spawn area, before any episode runs
        try:
            flight.check_size(n)
        except ValueError as exc:
            raise UsageError(f"--agents {n}: {exc}") from None
    return flight


def _files(args: argparse.Namespace):
    """--json, --csv and --trajectories, checked before anything is flown."""
    from .analysis.report import RunFiles

    files = RunFiles(*(None if p is None else Path(p) for p in (args.json, args.csv, args.trajectories)))
    files.check()
    return files


def _tags(args: argparse.Namespace, flight) -> dict:
    """What flew where, on every row, so that rows of several runs can be told apart once combined."""
    return {"policy": args.policy, "model": flight.model, "setting": flight.setting, "aircraft": flight.aircraft}


def _write(files, args: argparse.Namespace, flight, rows, trajectories, label: str, **document) -> None:
    from . import __version__

    for path in files.write(rows, trajectories, _tags(args, flight), flight.scenario_name,
                            {"label": label, "package_version": __version__, **document}):
        _err(f"wrote {path}")


def _bar(args: argparse.Namespace, what: str):
    from tqdm.auto import tqdm

    bar = tqdm(total=args.episodes * len(args.agents), unit="episode", desc=what, disable=args.no_progress)
    return bar, (lambda k: bar.update(k - bar.n))


def cmd_eval(args: argparse.Namespace) -> int:
    files = _files(args)
    flight = _flight(args, args.agents)
    import torch as th

    from .analysis.evaluation import evaluate_rows
    from .analysis.report import format_table

    th.set_num_threads(1)
    bar, advance = _bar(args, f"eval {flight.scenario_name}")
    rows, trajectories = evaluate_rows(flight.policy, flight.scenario, args.agents, args.episodes, seed=args.seed,
                                       env=flight.env, on_batch=advance,
                                       deconfliction=args.deconfliction)
    bar.close()
    params = flight.env.scenario_params
    print(format_table(rows, flight.label + (f" (scenario_params {params})" if params else "")
                       + (f", deconfliction {args.deconfliction}" if args.deconfliction != "none" else ""),
                       wide=args.wide))
    _write(files, args, flight, rows, trajectories, flight.label)
    return 0


def cmd_bluesky(args: argparse.Namespace) -> int:
    from .bridges.bluesky import BlueSkyConfig, check_workdir, require_bluesky

    require_bluesky()
    bconfig = BlueSkyConfig(actype=args.actype, bank_deg=args.bank_deg, ref_lat_deg=args.ref_lat,
                            ref_lon_deg=args.ref_lon, resolution=args.resolution, workdir=args.bluesky_dir,
                            substeps=args.substeps)
    bconfig.validate()
    if args.resolution != "off" and args.deconfliction != "none":
        raise UsageError(f"--resolution {args.resolution} and --deconfliction {args.deconfliction} would stack two "
                         "resolvers; give one resolution (BlueSky's or the package's)")
    check_workdir(args.bluesky_dir)
    files = _files(args)
    flight = _flight(args, args.agents)
    from .bridges.report import bluesky_tables, fly_in_bluesky

    bar, advance = _bar(args, f"bluesky {flight.scenario_name}")
    run = fly_in_bluesky(flight.policy, flight.scenario, flight.env, flight.aircraft, bconfig, args.agents,
                         args.episodes, seed=args.seed, deconfliction=args.deconfliction, compare=args.compare,
                         on_batch=advance)
    bar.close()
    text, extra = bluesky_tables(run, flight.label, _tags(args, flight), wide=args.wide)
    print(text)
    _write(files, args, flight, run.rows, run.trajectories, f"{flight.label}, flown in {run.flown}", **extra)
    return 0


def cmd_plot(args: argparse.Namespace) -> int:
    from .analysis.figures import arrived_line, check_figures, draw, recorded_episode

    png, gif = Path(args.out), None if args.gif is None else Path(args.gif)
    check_figures(png, gif)
    if args.window is not None and not 0.0 <= args.window[0] < args.window[1]:
        raise UsageError(f"--window {args.window[0]:g} {args.window[1]:g}: give 0 <= START_S < END_S")
    if args.trajectories:
        if (args.model or args.policy != "model" or args.scenario or args.aircraft or args.setting
                or args.deconfliction != "none"):
            raise UsageError("--trajectories draws a recorded file; --model, --policy, --scenario, --aircraft, "
                             "--setting and --deconfliction fly a new episode")
        tr, title = recorded_episode(Path(args.trajectories), args.episode)
        draw(tr, png, gif, title, episode=args.episode, window_s=args.window)
        return 0
    if args.episode != 0:
        raise UsageError("--episode picks an episode of --trajectories FILE; a flown plot draws its one episode")
    if args.agents is not None and len(args.agents) != 1:
        raise UsageError(f"plot draws one episode: give one --agents, not {len(args.agents)}")
    flight = _flight(args, args.agents, default=(10,))
    n = args.agents[0]
    stream = flight.env.resolve(flight.scenario)[0].stream() is not None
    if stream and gif is not None:   # before anything flies
        raise UsageError("--gif animates a fixed fleet's episode; a stream's is drawn as its density or the tracks "
                         "of a --window")
    if not stream and args.window is not None:
        raise UsageError("--window draws part of a stream's episode; a fixed fleet's is drawn whole")
    from .analysis.evaluation import run_episodes
    from .analysis.tables import scenario_label

    tr = run_episodes(flight.policy, flight.scenario, n, 1, seed=args.seed, env=flight.env,
                      deconfliction=args.deconfliction)
    flown = Path(args.model).name if args.policy == "model" else args.policy   # the file, not its whole path
    title = (f"{scenario_label(flight.scenario_name, 200)}, {n} {'slots' if tr.is_stream else 'aircraft'}, "
             f"seed {args.seed}, {flown}, {setting_label(flight.env, flight.scenario)}"
             + (f", deconfliction {args.deconfliction}" if args.deconfliction != "none" else "")
             + f": {arrived_line(tr, 0)}")
    draw(tr, png, gif, title, progress=True, window_s=args.window)
    return 0


def cmd_networks_sample(args: argparse.Namespace) -> int:
    from .analysis.network_sample import write_sampled_network

    flags = _env_flags(args)
    write_sampled_network(Path(args.out), args.seed, args.param or [], flags, setting_label(EnvSpec(overrides=flags)),
                          png=None if args.png is None else Path(args.png), agents=args.agents, force=args.force)
    return 0


def cmd_sweep(args: argparse.Namespace) -> int:
    from .learn.sweep import load_spec

    spec = load_spec(args.spec)  # every trial validated before Ray is even imported
    try:
        from ray import tune  # noqa: F401
    except ImportError:
        raise UsageError("corridorsb3 sweep needs Ray Tune: pip install 'corridorsb3[sweep]'") from None
    from .learn.sweep import run_sweep

    out = Path(args.out)
    results = run_sweep(spec, out, address=args.address, cpus_per_trial=args.cpus_per_trial,
                        max_concurrent=args.max_concurrent, resume=args.resume, storage=args.storage, log=_err)
    failed = sum(t["status"] != "ok" for t in results["trials"])
    print(f"wrote {out / 'results.json'} and {out / 'results.md'}: {len(results['trials'])} trials, {failed} failed")
    return 0


def _worlds(workdir: str | None):
    """The worlds beyond the engine that a spec flies in. BlueSky is an optional extra that only the CLI imports
    (DEVELOPERS.md), so the driver is handed its world."""
    def worlds(spec):
        from .bridges.bluesky import benchmark_worlds

        return benchmark_worlds(spec.name, spec.worlds, workdir)
    return worlds


def cmd_benchmark(args: argparse.Namespace) -> int:
    from .learn.benchmark import BenchmarkSpec
    from .learn.benchmark_run import benchmark

    benchmark(BenchmarkSpec.read(args.spec), Path(args.out), "corridorsb3 " + shlex.join(args.argv),
              episodes=args.episodes, seeds=args.seeds, doc=None if args.doc is None else Path(args.doc),
              tables_only=args.tables_only, worlds=_worlds(args.bluesky_dir), log=_err)
    return 0


def cmd_select(args: argparse.Namespace) -> int:
    from .learn.modelio import read_card
    from .learn.selection import select

    for path in args.candidates:   # every zip readable, and a generalist's, before hours of evaluation
        trained_on = read_card(path).scenario
        if args.scenario == "random" and trained_on != "random":
            raise UsageError(f"{path} was trained on {trained_on!r}: --scenario random selects among generalists "
                             "(models of random networks)")
    best = select(args.candidates, args.scenario, args.episodes, args.setting, report=lambda m: print(m, flush=True))
    print(f"selected {best.path}")
    return 0


COMMANDS = {"scenarios": cmd_scenarios, "networks sample": cmd_networks_sample, "demo": cmd_demo, "train": cmd_train,
            "eval": cmd_eval, "plot": cmd_plot, "bluesky": cmd_bluesky, "benchmark": cmd_benchmark,
            "select": cmd_select, "sweep": cmd_sweep}


def build_parser() -> argparse.ArgumentParser:
    """The parser of :mod:`corridorsb3.cli_parser`, each command bound to its function here."""
    from .cli_parser import build_parser as build

    return build(COMMANDS)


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
