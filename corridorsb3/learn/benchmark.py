"""Experiments as data: one driver (``corridorsb3 benchmark SPEC.yaml``) flies policies x scenarios x fleet sizes x
seeds x settings x deconfliction layers and writes one tidy table (CSV and JSON) and the Markdown tables built from it.

A spec, validated once into :class:`BenchmarkSpec`::

    name: Table 1, setting paper
    policies:                         # label -> a model zip ({scenario} is replaced) or a controller
      learned: {model: "models/{scenario}.zip"}
      sequencer: {controller: sequencer}
      wide: {controller: sequencer, fields: {margin_m: 300}}   # a controller's dataclass fields
    scenarios: [single, consecutive, split]    # names, installed networks, files or patterns (relative to the spec)
    agents: [3, 5, 10]
    seeds: [0, 1, 2]
    episodes: 100
    settings: [own]                   # own (a model's own, a controller's paper), paper or authors-code
    deconfliction: [none]
    worlds: [engine]                  # engine, bluesky or bluesky-mvp (the extra; the CLI supplies its world)
    tables: [paper, intervals]        # which Markdown tables (TABLES)
    detail: [learned]                 # optional: the policies whose per-cell tables ``paper`` prints (default all)
    paired: [learned, sequencer]      # optional: the paired bootstrap of I% between two policies

Every row carries what flew where (policy, model, setting, scenario, agents, seed, deconfliction) and the metrics of
:func:`~corridorsb3.analysis.metrics.compute_metrics`; the paper's tables are computed from those rows alone.
"""

from __future__ import annotations

import glob
import json
import math
import os
import string
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Mapping

#: The Markdown tables a spec may ask for (:mod:`corridorsb3.analysis.benchmark_tables`).
TABLES = ("paper", "intervals", "rows", "matrix", "gaps", "layers")
#: What ``worlds`` may name: the package's engine, or BlueSky through ``corridorsb3.bridges.bluesky``, flying
#: the policy's commands as they are (``bluesky``) or with its own conflict resolution on (``bluesky-mvp``,
#: ``RESO MVP``; a row that would stack it on a deconfliction layer of the package's is not flown).
WORLDS = ("engine", "bluesky", "bluesky-mvp")
#: What ``settings`` may name.
SETTING_CHOICES = ("own", "paper", "authors-code")


@dataclass(frozen=True)
class PolicySpec:
    """One policy of a benchmark: a model zip (``{scenario}`` in its path is the scenario flown) or a controller.

    :param label: its name in the rows and tables.
    :param model: the zip's path template, relative to the spec's folder; ``None`` for a controller.
    :param controller: ``scripted`` or ``sequencer``; ``None`` for a model.
    :param fields: the controller's dataclass fields (``(name, value)`` pairs) over its defaults.
    """

    label: str
    model: str | None = None
    controller: str | None = None
    fields: tuple[tuple[str, Any], ...] = ()

    def zip_for(self, scenario: str, root: Path) -> Path | None:
        if self.model is None:
            return None
        name = Path(scenario).stem if scenario.endswith((".yaml", ".yml")) else scenario
        return Path(os.path.relpath(os.path.normpath(root / self.model.format(scenario=name))))


@dataclass(frozen=True)
class BenchmarkSpec:
    """A validated benchmark spec (the module's docstring gives the format)."""

    name: str
    policies: tuple[PolicySpec, ...]
    scenarios: tuple[str, ...]
    agents: tuple[int, ...]
    seeds: tuple[int, ...]
    episodes: int
    settings: tuple[str, ...] = ("own",)
    deconfliction: tuple[str, ...] = ("none",)
    tables: tuple[str, ...] = ("paper",)
    paired: tuple[str, str] | None = None
    root: Path = field(default=Path("."))
    worlds: tuple[str, ...] = ("engine",)
    detail: tuple[str, ...] | None = None

    @classmethod
    def read(cls, path: str | os.PathLike) -> "BenchmarkSpec":
        """:raises ValueError: one line naming the file and the key."""
        from .train_config import read_yaml_mapping

        doc, _ = read_yaml_mapping(path, "benchmark spec")
        try:
            return cls.from_dict(doc, Path(path).resolve().parent)
        except ValueError as exc:
            raise ValueError(f"benchmark spec {path}: {exc}") from None

    @classmethod
    def from_dict(cls, doc: Mapping[str, Any], root: Path) -> "BenchmarkSpec":
        from ..control import CONTROLLERS
        from ..control.deconfliction import LAYERS
        from ..sim.config import MAX_AGENTS

        known = {"name", "policies", "scenarios", "agents", "seeds", "episodes", "settings", "deconfliction",
                 "tables", "paired", "worlds", "detail"}
        unknown = sorted(set(doc) - known)
        if unknown:
            raise ValueError(f"unknown key {unknown[0]}; valid: {', '.join(sorted(known))}")
        for key in ("name", "policies", "scenarios", "agents", "seeds", "episodes"):
            if key not in doc:
                raise ValueError(f"missing key {key}")
        if not isinstance(doc["name"], str) or not doc["name"].strip():
            raise ValueError("name must be a non-empty string")
        if not isinstance(doc["policies"], dict) or not doc["policies"]:
            raise ValueError("policies must map labels to {model: PATH} or {controller: NAME}")
        policies = []
        for label, p in doc["policies"].items():
            if not isinstance(p, dict) or len({"model", "controller"} & set(p)) != 1 or \
                    set(p) - {"model", "controller", "fields"}:
                raise ValueError(f"policy {label}: give exactly one of model: PATH or controller: NAME (a controller "
                                 "may add fields: {NAME: VALUE})")
            if "controller" in p and p["controller"] not in CONTROLLERS:
                raise ValueError(f"policy {label}: controller must be one of {', '.join(CONTROLLERS)}")
            own = p.get("fields", {})
            if "fields" in p and ("controller" not in p or not isinstance(own, dict) or not own):
                raise ValueError(f"policy {label}: fields must be a non-empty mapping, and only a controller has them")
            if own:
                _check_fields(label, p["controller"], own)
            if "model" in p and (not isinstance(p["model"], str) or not p["model"].endswith(".zip")):
                raise ValueError(f"policy {label}: model must be the path of a zip")
            if "model" in p:
                try:
                    fields = {f for _, f, _, _ in string.Formatter().parse(p["model"]) if f is not None}
                except ValueError as exc:
                    raise ValueError(f"policy {label}: model {p['model']!r}: {exc}") from None
                if fields - {"scenario"}:
                    raise ValueError(f"policy {label}: model may use only {{scenario}}, not "
                                     f"{', '.join('{' + f + '}' for f in sorted(fields - {'scenario'}))}")
            policies.append(PolicySpec(str(label), p.get("model"), p.get("controller"),
                                       tuple(sorted(own.items()))))
        scenarios = _list(doc["scenarios"], "scenarios", str)
        agents = _list(doc["agents"], "agents", int)
        if any(not 1 <= n <= MAX_AGENTS for n in agents):
            raise ValueError(f"agents must be fleet sizes in 1..{MAX_AGENTS}")
        seeds = _list(doc["seeds"], "seeds", int)
        episodes = doc["episodes"]
        if isinstance(episodes, bool) or not isinstance(episodes, int) or not 1 <= episodes <= 100_000:
            raise ValueError(f"episodes must be an integer in 1..100,000, got {episodes!r}")
        settings = _list(doc.get("settings", ["own"]), "settings", str)
        if any(s not in SETTING_CHOICES for s in settings):
            raise ValueError(f"settings must be among {', '.join(SETTING_CHOICES)}")
        layers = _list(doc.get("deconfliction", ["none"]), "deconfliction", str)
        if any(s not in LAYERS for s in layers):
            raise ValueError(f"deconfliction must be among {', '.join(LAYERS)}")
        tables = _list(doc.get("tables", ["paper"]), "tables", str)
        if any(t not in TABLES for t in tables):
            raise ValueError(f"tables must be among {', '.join(TABLES)}")
        worlds = _list(doc.get("worlds", ["engine"]), "worlds", str)
        if any(w not in WORLDS for w in worlds):
            raise ValueError(f"worlds must be among {', '.join(WORLDS)}")
        if set(worlds) == {"bluesky-mvp"} and "none" not in layers:
            raise ValueError("world bluesky-mvp flies no package layer (two resolvers would stack): add "
                             "deconfliction none, or another world")
        if "gaps" in tables and worlds[0] != "engine" or "gaps" in tables and len(worlds) < 2:
            raise ValueError("the gaps table needs worlds: [engine, ...] (each other world against the engine)")
        detail = doc.get("detail")
        if detail is not None:
            detail = tuple(_list(detail, "detail", str))
            if not set(detail) <= {p.label for p in policies}:
                raise ValueError(f"detail must name policies ({', '.join(p.label for p in policies)})")
        paired = doc.get("paired")
        if paired is not None:
            paired = tuple(_list(paired, "paired", str))
            labels = {p.label for p in policies}
            if len(paired) != 2 or not set(paired) <= labels or paired[0] == paired[1]:
                raise ValueError(f"paired must name two of the policies ({', '.join(sorted(labels))})")
        resolved = []
        for s in scenarios:   # a file relative to the spec; a pattern expands to its files in name order
            if not s.endswith((".yaml", ".yml")):
                resolved.append(s)
            elif any(c in s for c in "*?["):
                # glob.glob: an absolute pattern too (pathlib's glob takes relative ones only); root / s keeps it.
                found = sorted(Path(f) for f in glob.glob(str(root / s)))
                if not found:
                    raise ValueError(f"scenarios: no file matches {s}")
                resolved += [str(f) for f in found]
            else:
                resolved.append(str(root / s))
        resolved = tuple(os.path.relpath(os.path.normpath(r)) if r.endswith((".yaml", ".yml")) else r
                         for r in resolved)
        for key, values in (("scenarios", resolved), ("agents", agents), ("seeds", seeds), ("settings", settings),
                            ("deconfliction", layers), ("worlds", worlds)):
            if len(set(values)) != len(values):
                raise ValueError(f"{key} must not repeat an entry (a pattern may match a file named too)")
        return cls(doc["name"], tuple(policies), resolved, tuple(agents), tuple(seeds), episodes, tuple(settings),
                   tuple(layers), tuple(tables), paired, root, tuple(worlds), detail)

    def check(self, models: bool = True) -> None:
        """Every scenario is known and (with ``models``) every model zip readable, before anything is flown.

        :raises ValueError: one line.
        """
        from ..sim.registry import load_class
        from .modelio import read_card

        for s in self.scenarios:
            load_class(s)
        for p in self.policies if models else ():
            for s in self.scenarios:
                z = p.zip_for(s, self.root)
                if z is not None:
                    read_card(z)

    @property
    def runs(self) -> int:
        stacked = ("bluesky-mvp" in self.worlds) * sum(layer != "none" for layer in self.deconfliction)
        return (len(self.policies) * len(self.scenarios) * len(self.seeds) * len(self.settings)
                * (len(self.deconfliction) * len(self.worlds) - stacked))   # BlueSky's MVP on a layer: not flown


def _check_fields(label: str, controller: str, fields: Mapping[str, Any]) -> None:
    """A controller's fields exist, are not the two its env supplies, and each value is of its default's kind: a
    bool for a bool, a number for a number, and ``null`` only where the default is ``None`` (derived from the env)."""
    import dataclasses

    from ..control import controller_class

    known = {f.name: f for f in dataclasses.fields(controller_class(controller))}
    names = set(known) - {"config", "layout"}
    unknown = sorted(set(fields) - names)
    if unknown:
        raise ValueError(f"policy {label}: {controller} has no field {unknown[0]}; valid: {', '.join(sorted(names))}")
    for name, value in fields.items():
        default = known[name].default
        if isinstance(default, bool):
            ok, kind = isinstance(value, bool), "true or false"
        elif default is None:
            ok, kind = value is None or (isinstance(value, (int, float)) and not isinstance(value, bool)), \
                "a number or null"
        else:
            ok, kind = isinstance(value, (int, float)) and not isinstance(value, bool), "a number"
        if not ok:
            raise ValueError(f"policy {label}: field {name} must be {kind}, got {value!r}")


def _list(value: Any, key: str, kind: type) -> list:
    if not isinstance(value, list) or not value or any(isinstance(v, bool) or not isinstance(v, kind) for v in value):
        raise ValueError(f"{key} must be a non-empty list of {kind.__name__}s, got {value!r}")
    return list(value)


def flight(policy: PolicySpec, scenario: str, setting: str, root: Path):
    """The :class:`~corridorsb3.learn.flight.Flight` of ``policy`` on ``scenario``: a model in its own settings
    (``setting`` ``own``) or with ``setting`` on top, a controller in ``setting`` (``own``: paper)."""
    from ..sim.config import expand_setting
    from .flight import fly_controller, fly_model

    z = policy.zip_for(scenario, root)
    if z is None:
        return fly_controller(policy.controller, scenario,
                              expand_setting({"setting": "paper" if setting == "own" else setting}),
                              dict(policy.fields))
    return fly_model(z, scenario, None if setting == "own" else {"setting": setting})


def run_benchmark(spec: BenchmarkSpec, log: Callable[[str], None] = print,
                  worlds: Mapping[str, Callable[[str], Any]] | None = None):
    """Every row of ``spec`` and, where ``spec.paired`` asks, the trajectories of both policies. Returns
    ``(rows, paired)`` with ``paired`` a list of ``(row key, PairedDifference)``.

    :param worlds: for each of ``spec.worlds`` but ``engine``, a function of the aircraft preset that returns the
        :class:`~corridorsb3.analysis.evaluation.World` to fly in (the CLI supplies BlueSky's: the optional extra
        is imported by the CLI alone). Its rows carry what :meth:`World.describe` says of it.
    :raises ValueError: a world of the spec that ``worlds`` does not supply.
    """
    import torch as th

    from ..analysis.compare import paired_intervention
    from ..analysis.crosscheck import los_agreement
    from ..analysis.evaluation import evaluate_rows

    missing = [w for w in spec.worlds if w != "engine" and w not in (worlds or {})]
    if missing:
        raise ValueError(f"benchmark {spec.name!r} flies in world {missing[0]}, which this caller does not supply")
    th.set_num_threads(1)
    spec.check()
    rows, kept, paired = [], {}, []
    k = 0
    for setting in spec.settings:
        for layer in spec.deconfliction:
            for scenario in spec.scenarios:
                for policy in spec.policies:
                    f = flight(policy, scenario, setting, spec.root)
                    actor, env, flown, model = f.policy, f.env, f.setting, f.model
                    for line in f.notes:
                        log(f"note: {policy.label} on {Path(scenario).stem}: {line}")
                    for line in f.warnings:
                        log(f"warning: {policy.label} on {Path(scenario).stem}: {line}")
                    for name in spec.worlds:
                        if name == "bluesky-mvp" and layer != "none":
                            log(f"note: {policy.label} on {Path(scenario).stem} with layer {layer} is not flown in "
                                f"{name}: two resolvers would stack")
                            continue
                        world = None if name == "engine" else worlds[name](f.aircraft)
                        for seed in spec.seeds:
                            k += 1
                            log(f"[{k}/{spec.runs}] {policy.label} on {Path(scenario).stem}, seed {seed}, {flown}"
                                + (f", {layer}" if layer != "none" else "") + (f", in {name}" if world else ""))
                            out, trs = evaluate_rows(actor, scenario, list(spec.agents), spec.episodes, seed=seed,
                                                     env=env, deconfliction=layer, world=world)
                            for row, tr in zip(out, trs):
                                rows.append({"policy": policy.label, "model": model, "setting": flown,
                                             "setting_asked": setting, "world": name, **row,
                                             **({} if world is None else {**world.describe(), **los_agreement(tr)})})
                                if spec.paired and policy.label in spec.paired and name == spec.worlds[0]:
                                    kept[(policy.label, row["agents"], seed)] = tr
                if spec.paired:   # both policies flew this scenario: compare, then let the trajectories go
                    a, b = spec.paired
                    for (label, n, seed), tr in kept.items():
                        if label == a and (b, n, seed) in kept:
                            try:
                                paired.append(((setting, layer, scenario, n, seed),
                                               paired_intervention(tr, kept[(b, n, seed)])))
                            except ValueError as exc:   # other spawns (settings): the rows still stand
                                log(f"note: {a} and {b} on {Path(scenario).stem} at {n}, seed {seed}, are not "
                                    f"paired: {exc}")
                    kept.clear()
    return rows, paired


def markdown(spec: BenchmarkSpec, rows, paired, command: str, date: str) -> str:
    """The spec's Markdown tables, headed by its name, the command that made them and the date."""
    parts = [f"## {spec.name}\n", f"`{command}` ({date}; {spec.episodes} episodes per row).\n"]
    from ..analysis.benchmark_tables import TABLE_MAKERS, paired_table

    for t in spec.tables:
        parts.append(TABLE_MAKERS[t](rows, spec.detail) if t == "paper" else TABLE_MAKERS[t](rows))
    if spec.paired and paired:
        parts.append(paired_table(paired, spec.paired))
    return "\n".join(parts)


def write_outputs(out: Path, spec: BenchmarkSpec, rows, paired, command: str, date: str,
                  package_version: str | None = None) -> list[Path]:
    """``OUT/rows.csv``, ``OUT/rows.json`` and ``OUT/tables.md``, each written atomically; ``package_version``:
    of the package that flew the rows (default: this one)."""
    from .. import __version__
    from ..fileio import atomic_paths

    out.mkdir(parents=True, exist_ok=True)
    doc = {"name": spec.name, "command": command, "date": date, "package_version": package_version or __version__,
           "rows": rows,
           "paired": [{"key": list(k), **{f: (None if isinstance(v, float) and not math.isfinite(v) else v)
                                           for f, v in vars(d).items()}} for k, d in paired]}
    from ..analysis.benchmark_tables import tidy_csv

    files = [(out / "rows.csv", lambda p: p.write_text(tidy_csv(rows))),
             (out / "rows.json", lambda p: p.write_text(json.dumps(doc, indent=1, allow_nan=False) + "\n")),
             (out / "tables.md", lambda p: p.write_text(markdown(spec, rows, paired, command, date)))]
    with atomic_paths([f for f, _ in files]) as tmps:
        for tmp, (_, write) in zip(tmps, files):
            write(tmp)
    return [f for f, _ in files]


def read_outputs(out: Path, spec: BenchmarkSpec):
    """``(rows, paired, command, date, package_version)`` from ``OUT/rows.json`` of an earlier run of ``spec``, to
    rebuild its tables without flying again.

    :raises ValueError: one line: no such file, or it belongs to another spec.
    """
    from ..analysis.compare import PairedDifference

    path = out / "rows.json"
    try:
        doc = json.loads(path.read_text())
        rows, command, date, name = doc["rows"], doc["command"], doc["date"], doc["name"]
        for r in rows:
            r.setdefault("world", "engine")   # rows written before worlds were an axis flew the engine
        paired = [(tuple(p.pop("key")), PairedDifference(**{k: (float("nan") if v is None else v)
                                                              for k, v in p.items()})) for p in doc["paired"]]
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise ValueError(f"cannot read the rows of {path}: {type(exc).__name__}: {exc}") from None
    if name != spec.name:
        raise ValueError(f"{path} holds the rows of benchmark {name!r}, not of {spec.name!r}")
    return rows, paired, command, date, doc.get("package_version")


def section_markers(name: str) -> tuple[str, str]:
    """The comments that enclose a spec's section in a generated document."""
    return f"<!-- benchmark: {name} -->", f"<!-- end of benchmark: {name} -->"


def replace_section(doc: str, name: str, body: str) -> str:
    """``doc`` with the section of spec ``name`` replaced by ``body`` (appended where it has none yet)."""
    start, end = section_markers(name)
    block = f"{start}\n{body.rstrip()}\n{end}"
    counts = (doc.count(start), doc.count(end))
    if counts == (0, 0):
        return doc.rstrip() + "\n\n" + block + "\n"
    if counts != (1, 1) or doc.index(start) > doc.index(end):
        raise ValueError(f"the document's markers of section {name!r} are broken ({counts[0]} start, {counts[1]} "
                         "end, or out of order): mend them by hand; nothing was replaced")
    return doc[:doc.index(start)] + block + doc[doc.index(end) + len(end):]
