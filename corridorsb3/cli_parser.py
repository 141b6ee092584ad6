"""The ``corridorsb3`` command line's options: every command, its options, their types, defaults and help. The
commands themselves are :mod:`corridorsb3.cli`'s."""

from __future__ import annotations

import argparse
from typing import Callable, Mapping

from .control import CONTROLLERS
from .learn.flight import DEFAULT_CONTROLLER_SCENARIO
from .learn.train_config import TEACHERS
from .sim.config import AIRCRAFT_PRESETS, SETTINGS


def _number(kind: type, low: float, strict: bool):
    """An argparse type: a ``kind`` above ``low`` (``strict``) or at least ``low``, finite."""
    def parse(text: str):
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {'an integer' if kind is int else 'a number'}, "
                                             f"got {text!r}") from None
        if not (value > low if strict else value >= low) or value == float("inf"):
            raise argparse.ArgumentTypeError(f"must be {'a finite number ' if kind is float else ''}"
                                             f"{'>' if strict else '>='} {low:g}, got {text}")
        return value
    return parse


_positive_float, _positive_int = _number(float, 0, True), _number(int, 0, True)
_nonnegative_int = _number(int, 0, False)


class _Parser(argparse.ArgumentParser):
    """argparse, but a usage error is one line (and still exit status 2)."""

    def error(self, message: str):  # type: ignore[override]
        self.exit(2, f"{self.prog}: error: {message} (see --help)\n")


DESCRIPTION = """corridorsb3: decentralised multi-agent RL for fixed-wing aircraft in Advanced Air Mobility corridors.
Train a shared PPO policy, evaluate models and baseline controllers on the paper's metrics, plot flights, check
network files. Usage errors print one line and exit with status 2."""

#: What every ``--agents`` takes: one or more fleet sizes.
AGENTS_HELP = "aircraft per episode: one or more fleet sizes"
STREAM_AGENTS_HELP = "; a stream's slots (default: {}; a stream's episode.aircraft)"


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
    p.add_argument("--aircraft-mix", nargs="+", type=_mix_entry, default=None, metavar="PRESET=WEIGHT",
                   help="mixed aircraft types: each aircraft draws a preset with these weights at its spawn, e.g. "
                        "paper=0.7 light=0.3 (a network inflow's own aircraft: wins for its aircraft)")
    p.add_argument("--layout", type=int, choices=[2, 3], default=None,
                   help="observation layout a baseline controller flies (3: the route ahead, for networks of any "
                        "size); a model flies its own (default: 2)")


def _mix_entry(text: str) -> tuple[str, float]:
    name, sep, weight = text.partition("=")
    if not sep or name not in AIRCRAFT_PRESETS:
        raise argparse.ArgumentTypeError(f"{text!r}: give PRESET=WEIGHT, PRESET one of {', '.join(AIRCRAFT_PRESETS)}")
    try:
        w = float(weight)
    except ValueError:
        w = -1.0
    if not 0.0 < w < float("inf"):
        raise argparse.ArgumentTypeError(f"{text!r}: the weight must be a positive number")
    return name, w


def build_parser(commands: Mapping[str, Callable[[argparse.Namespace], int]]) -> argparse.ArgumentParser:
    """The ``corridorsb3`` parser; each command's ``func`` is ``commands[NAME]`` (``networks sample`` for the
    subcommand)."""
    parser = _Parser(prog="corridorsb3", description=DESCRIPTION)
    from . import __version__

    parser.add_argument("--version", action="version", version=f"corridorsb3 {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    def add(name: str, text: str) -> argparse.ArgumentParser:
        return sub.add_parser(name, help=text, description=text, formatter_class=_Help)

    p = add("scenarios", "list the installed scenario plugins and network files, or check network files")
    p.add_argument("--check", nargs="+", metavar="FILE", default=None,
                   help="validate network files (docs/networks.md) without flying them; every file is reported")
    p.set_defaults(func=commands["scenarios"])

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
    q.set_defaults(func=commands["networks sample"])

    p = add("demo", "fly one episode per fleet size with the scripted controller and summarise each aircraft")
    p.add_argument("--scenario", default="consecutive", help="scenario name, installed network name or file")
    _common(p, None, AGENTS_HELP + " (default: the scenario's own, else 3)")
    p.add_argument("--setting", choices=list(SETTINGS), default=None, help="setting (default: paper)")
    p.add_argument("--aircraft", choices=list(AIRCRAFT_PRESETS), default=None,
                   help="aircraft preset, on top of --setting (default: the setting's)")
    p.set_defaults(func=commands["demo"])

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
    p.set_defaults(func=commands["train"])

    p = add("eval", "evaluate a model (or a baseline controller) on the paper's metrics")
    _flyer(p, "tactical safety layer under the policy (metrics are of the flown trajectories)")
    _common(p, None, AGENTS_HELP + STREAM_AGENTS_HELP.format("3 5 10"))
    p.add_argument("--episodes", type=_positive_int, default=100, help="episodes per fleet size")
    p.add_argument("--json", default=None, help="write the rows as JSON (with policy, model, setting, scenario)")
    p.add_argument("--csv", default=None, help="write the rows as CSV (with policy, model, setting columns)")
    p.add_argument("--trajectories", default=None, help="write DIR/NAME_AGENTS.npz per row")
    p.add_argument("--wide", action="store_true", help="every column (Δd in both forms, clean%%, filter%%)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=commands["eval"])

    p = add("plot", "fly one episode and draw the trajectories to PNG (and GIF)")
    _flyer(p, "tactical safety layer under the policy; the plot marks where it intervened")
    _common(p, None, AGENTS_HELP + " (plot draws one)" + STREAM_AGENTS_HELP.format("10"))
    p.add_argument("--out", required=True, help="PNG file")
    p.add_argument("--gif", default=None, help="also write an animation to this .gif")
    p.add_argument("--trajectories", default=None,
                   help="draw this recorded file (eval or bluesky --trajectories) instead of flying an episode")
    p.add_argument("--episode", type=int, default=0,
                   help="with --trajectories: which of its episodes (--agents and --seed are the file's)")
    p.add_argument("--window", type=float, nargs=2, default=None, metavar=("START_S", "END_S"),
                   help="a stream: draw the tracks flown in this window of its episode instead of its density")
    p.set_defaults(func=commands["plot"])

    p = add("bluesky", "fly a model (or a baseline controller) in BlueSky, TU Delft's air-traffic simulator "
                       "(the [bluesky] extra), on the paper's metrics and BlueSky's own LoS count")
    _flyer(p, "the package's tactical layer under the policy (BlueSky's own: --resolution mvp)")
    _common(p, None, AGENTS_HELP + STREAM_AGENTS_HELP.format("3 5 10"),
            seed_help="seed of the episodes (the same spawns as eval's)")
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
    p.set_defaults(func=commands["bluesky"])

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
    p.set_defaults(func=commands["benchmark"])

    p = add("select", "pick the best of candidate zips on validation episodes (the paper's Table 1 cells)")
    p.add_argument("candidates", nargs="+", help="model zips; a tie keeps the earlier one (list the shipped first)")
    p.add_argument("--scenario", required=True, choices=["single", "consecutive", "split", "random"],
                   help="single, consecutive or split (15 cells), or random (a generalist: 45 cells on the three)")
    p.add_argument("--episodes", type=_positive_int, default=60, help="validation episodes per fleet size")
    p.add_argument("--setting", choices=list(SETTINGS), default=None,
                   help="fly every candidate in this setting (default: each in its own)")
    p.set_defaults(func=commands["select"])

    p = add("sweep", "train and evaluate a grid of configurations on Ray Tune")
    p.add_argument("spec", help="sweep YAML: grid, fixed, eval")
    p.add_argument("--out", required=True, help="folder for the trials, results.json and results.md")
    p.add_argument("--address", default=None, help="join this Ray cluster (default: start a local Ray)")
    p.add_argument("--cpus-per-trial", type=_positive_float, default=1.0, help="CPUs reserved per trial")
    p.add_argument("--max-concurrent", type=_positive_int, default=None, help="default: as the CPUs allow")
    p.add_argument("--storage", default=None,
                   help="Tune's storage path or URI (default OUT/ray); shared by all nodes of a cluster")
    p.add_argument("--resume", action="store_true", help="continue OUT's sweep; recorded trials are kept")
    p.set_defaults(func=commands["sweep"])
    return parser
