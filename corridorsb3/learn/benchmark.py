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
    worlds: [engine]                  # engine, or bluesky (the extra; the CLI supplies its world)
    tables: [paper, intervals]        # which Markdown tables (TABLES)
    detail: [learned]                 # optional: the policies whose per-cell tables ``paper`` prints (default all)
    paired: [learned, sequencer]      # optional: the paired bootstrap of I% between two policies

Every row carries what flew where (policy, model, setting, scenario, agents, seed, deconfliction) and the metrics of
:func:`~corridorsb3.analysis.metrics.compute_metrics`; the paper's tables are computed from those rows alone.
"""

from __future__ import annotations

import csv
import io
import string
import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

#: The Markdown tables a spec may ask for.
TABLES = ("paper", "intervals", "rows", "matrix", "gaps", "layers")
#: What ``worlds`` may name: the package's engine, or BlueSky through ``corridorsb3.bridges.bluesky``.
WORLDS = ("engine", "bluesky")
#: What ``settings`` may name.
SETTING_CHOICES = ("own", "paper", "authors-code")
#: The columns of the tidy table, in order (then every metric).
ROW_TAGS = ("policy", "model", "setting", "scenario", "agents", "seed", "episodes", "deconfliction", "world")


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
                found = sorted(root.glob(s))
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

    def check(self) -> None:
        """Every scenario is known and every model zip readable, before anything is flown.

        :raises ValueError: one line.
        """
        from ..sim.registry import load_class
        from .modelio import read_meta

        for s in self.scenarios:
            load_class(s)
        for p in self.policies:
            for s in self.scenarios:
                z = p.zip_for(s, self.root)
                if z is not None:
                    read_meta(z)

    @property
    def runs(self) -> int:
        return (len(self.policies) * len(self.scenarios) * len(self.seeds) * len(self.settings)
                * len(self.deconfliction) * len(self.worlds))


def _check_fields(label: str, controller: str, fields: Mapping[str, Any]) -> None:
    """A controller's fields exist and are not the two its env supplies."""
    import dataclasses

    from ..control import controller_class

    names = {f.name for f in dataclasses.fields(controller_class(controller))} - {"config", "layout"}
    unknown = sorted(set(fields) - names)
    if unknown:
        raise ValueError(f"policy {label}: {controller} has no field {unknown[0]}; valid: {', '.join(sorted(names))}")
    for name, value in fields.items():
        if value is not None and (isinstance(value, bool) or not isinstance(value, (int, float))):
            raise ValueError(f"policy {label}: field {name} must be a number or null, got {value!r}")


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
        :class:`~corridorsb3.sim.world.World` to fly in (the CLI supplies BlueSky's, which sits above this layer).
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
                    actor, kwargs, flown, model = f.policy, dict(f.env_kwargs), f.setting, f.model
                    for line in f.notes:
                        log(f"note: {policy.label} on {Path(scenario).stem}: {line}")
                    for name in spec.worlds:
                        world = None if name == "engine" else worlds[name](f.aircraft)
                        for seed in spec.seeds:
                            k += 1
                            log(f"[{k}/{spec.runs}] {policy.label} on {Path(scenario).stem}, seed {seed}, {flown}"
                                + (f", {layer}" if layer != "none" else "") + (f", in {name}" if world else ""))
                            out, trs = evaluate_rows(actor, scenario, list(spec.agents), spec.episodes, seed=seed,
                                                     env_kwargs=kwargs, deconfliction=layer, world=world)
                            for row, tr in zip(out, trs):
                                rows.append({"policy": policy.label, "model": model, "setting": flown,
                                             "setting_asked": setting, "world": name, **row,
                                             **({} if world is None else los_agreement(tr))})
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


def tidy_csv(rows: Sequence[Mapping[str, Any]]) -> str:
    """The rows as CSV: the tags first, then every metric, in the order of the first row."""
    keys = list(ROW_TAGS) + [k for k in rows[0] if k not in ROW_TAGS] if rows else list(ROW_TAGS)
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=keys, extrasaction="ignore", lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({k: ("" if r.get(k) is None else r.get(k)) for k in keys})
    return buf.getvalue()


#: Student's t at 0.975 for 1..30 degrees of freedom (30's stands for more: at most 4 % wide of the normal's 1.96).
T975 = (12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160, 2.145, 2.131,
        2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056, 2.052, 2.048, 2.045, 2.042)


def _interval(values: Sequence[float]) -> tuple[float, float]:
    """Mean and the half-width of a 95 % t-interval over seeds (0 for one seed)."""
    v = [x for x in values if x is not None and math.isfinite(x)]
    if not v:
        return float("nan"), float("nan")
    m = sum(v) / len(v)
    if len(v) < 2:
        return m, float("nan")   # one seed: no interval
    sd = math.sqrt(sum((x - m) ** 2 for x in v) / (len(v) - 1))
    return m, T975[min(len(v) - 1, len(T975)) - 1] * sd / math.sqrt(len(v))


def _world(r: Mapping[str, Any]) -> str:
    return r.get("world", "engine")   # rows written before worlds were an axis flew the engine


def paper_table(rows: Sequence[Mapping[str, Any]], detail: Sequence[str] | None = None) -> str:
    """Per policy, setting, layer and world: the Table 1 cells met on each seed (ours, and with S and T by the
    authors' rules), then, for the policies in ``detail`` (all where ``None``), each cell of the first seed as
    ``value ✓ / paper`` with its margin to the paper's figure."""
    from ..analysis.paper import BAR, cells_met, table1
    from ..analysis.tables import COLUMNS, markdown_table

    paper = table1()
    groups: dict[tuple, list] = {}
    for r in rows:
        if (r["scenario"], r["agents"]) in paper:
            groups.setdefault((r["policy"], r["setting"], r["deconfliction"], _world(r), r["setting_asked"]),
                              []).append(r)
    out = []
    names = ("C", "S", "T", "dd_median", "I")
    for (label, setting, layer, world, _), rs in groups.items():
        seeds = sorted({r["seed"] for r in rs})
        counts = []
        for s in seeds:
            of = [r for r in rs if r["seed"] == s]
            ours = sum(sum(cells_met(r, paper[(r["scenario"], r["agents"])]).values()) for r in of)
            theirs = sum(sum(cells_met(r, paper[(r["scenario"], r["agents"])], "authors").values()) for r in of)
            flown = list(dict.fromkeys(r["scenario"] for r in of))
            each = "" if len(flown) < 2 else " (" + ", ".join(
                f"{n} {sum(sum(cells_met(r, paper[(n, r['agents'])]).values()) for r in of if r['scenario'] == n)}"
                for n in flown) + ")"
            counts.append(f"seed {s}: {ours} of {5 * len(of)}{each}, {theirs} by the authors' S and T")
        out.append(f"**{label}**, setting {setting}" + (f", layer {layer}" if layer != "none" else "")
                   + (f", in {world}" if world != "engine" else "") + ": " + "; ".join(counts) + ".\n")
        if detail is not None and label not in detail:
            continue
        body = []
        for r in (r for r in rs if r["seed"] == seeds[0]):   # the spec's order
            p = paper[(r["scenario"], r["agents"])]
            ok = cells_met(r, p)
            cells = []
            for name, col in zip(names, BAR):
                key, higher = BAR[col]
                v = r.get(key)
                margin = "" if v is None else f" ({'+' if (v - p[col]) * (1 if higher else -1) >= 0 else '-'}" \
                    f"{abs(v - p[col]):.1f})"
                cells.append(COLUMNS[name].render(r) + (" ✓" if ok[col] else "") + f" / {p[col]}{margin}")
            body.append([r["scenario"], str(r["agents"]), *cells])
        out.append(f"Seed {seeds[0]}; each cell `value ✓ / paper (margin, + where it meets the bar)`:\n")
        out.append(markdown_table(body, ["scenario", "N", "C %", "S %", "T s", "Δd m (ep. median)", "I %"]) + "\n")
    return "\n".join(out)


def intervals_table(rows: Sequence[Mapping[str, Any]]) -> str:
    """Per policy, setting, layer, scenario and size: mean ± 95 % t-interval over the seeds of C, S, T, Δd and I,
    with S and T by the authors' rules."""
    from ..analysis.tables import markdown_table, scenario_label

    keys = ("conformance_pct", "success_pct", "completion_s", "delta_d_episode_median_m", "intervention_pct",
            "success_authors_pct", "completion_authors_s")
    groups: dict[tuple, list] = {}
    for r in rows:
        groups.setdefault((r["policy"], r["setting"], r["deconfliction"], _world(r), r["scenario"], r["agents"],
                           r["setting_asked"]), []).append(r)
    body = []
    for (label, setting, layer, world, scenario, n, _), rs in groups.items():
        if world != "engine":
            label = f"{label} ({world})"
        cells = []
        for k in keys:
            m, h = _interval([r.get(k) for r in rs])
            cells.append("n/a" if not math.isfinite(m) else f"{m:.1f}" if not math.isfinite(h) else f"{m:.1f} ± {h:.1f}")
        body.append([label, setting, layer, scenario_label(scenario, 20), str(n), str(len(rs)), *cells])
    return markdown_table(body, ["policy", "setting", "layer", "scenario", "N", "seeds", "C %", "S %", "T s",
                                 "Δd m", "I %", "S % (authors')", "T s (authors')"]) + "\n"


def rows_table(rows: Sequence[Mapping[str, Any]]) -> str:
    """Every row: C, S, T, Δd, I, minimum separation (a policy flown in another world than the engine is labelled
    with it)."""
    from ..analysis.tables import COLUMNS, markdown_table, scenario_label

    names = ("C", "S", "T", "dd_median", "I", "min_sep")
    body = [[r["policy"] + ("" if _world(r) == "engine" else f" ({_world(r)})"), r["setting"], r["deconfliction"],
             scenario_label(r["scenario"], 20), str(r["agents"]), str(r["seed"]), *(COLUMNS[n].render(r) for n in names)]
            for r in rows]
    return markdown_table(body, ["policy", "setting", "layer", "scenario", "N", "seed",
                                 *(COLUMNS[n].header for n in names)]) + "\n"


def layers_table(rows: Sequence[Mapping[str, Any]]) -> str:
    """Every row with what a tactical layer changes: the pair-steps under the separation, the episodes with a loss
    of separation, the minimum separation and the share of steps the layer changed an action."""
    from ..analysis.tables import COLUMNS, DECONFLICTION_TABLE, markdown_table, scenario_label

    body = [[r["policy"], r["setting"], scenario_label(r["scenario"], 20), str(r["seed"]),
             *(r["deconfliction"] if n == "layer" else COLUMNS[n].render(r) for n in DECONFLICTION_TABLE)]
            for r in rows]
    return markdown_table(body, ["policy", "setting", "scenario", "seed",
                                 *("layer" if n == "layer" else COLUMNS[n].header for n in DECONFLICTION_TABLE)]) + "\n"


def matrix_table(rows: Sequence[Mapping[str, Any]]) -> str:
    """Scenarios down, policies across, each cell S % at every fleet size (the first seed, setting and layer of
    each policy): a transfer table that fits a page."""
    from ..analysis.tables import markdown_table, scenario_label

    first = {}
    for r in rows:
        first.setdefault(r["policy"], (r["seed"], r["setting_asked"], r["deconfliction"], _world(r)))
    kept = [r for r in rows if first[r["policy"]] == (r["seed"], r["setting_asked"], r["deconfliction"], _world(r))]
    policies = list(first)
    sizes = list(dict.fromkeys(r["agents"] for r in kept))
    cells: dict[tuple, dict] = {}
    for r in kept:
        cells.setdefault((r["scenario"], r["policy"]), {})[r["agents"]] = r.get("success_pct")
    body = []
    for scenario in dict.fromkeys(r["scenario"] for r in kept):
        row = [scenario_label(scenario, 24)]
        for pol in policies:
            got = cells.get((scenario, pol), {})
            row.append(" / ".join("–" if got.get(n) is None else f"{got[n]:.0f}" for n in sizes))
        body.append(row)
    seeds = sorted({v[0] for v in first.values()})
    return (f"S % at {' / '.join(map(str, sizes))} aircraft, seed {', '.join(map(str, seeds))}; each model in "
            "its own setting, each controller in paper's:\n\n"
            + markdown_table(body, ["layout", *policies]) + "\n")


#: The metrics a gap table differences, each world against the engine.
GAP_KEYS = ("conformance_pct", "success_pct", "completion_s", "intervention_pct")


def gaps_table(rows: Sequence[Mapping[str, Any]]) -> str:
    """Per policy, setting, scenario and fleet size: S in the engine, then each other world's gap (world minus
    engine, on the same seeds and episodes) in C, S, T and I, and whether its loss-of-separation pair-steps agree
    with the package's count, pair by pair and sample by sample (:func:`~corridorsb3.analysis.crosscheck.los_agreement`)."""
    from ..analysis.tables import markdown_table, scenario_label

    def key(r):
        return (r["policy"], r["setting"], r["deconfliction"], r["scenario"], r["agents"], r["seed"])

    engine = {key(r): r for r in rows if _world(r) == "engine"}
    body = []
    for r in rows:
        ref = engine.get(key(r))
        if _world(r) == "engine" or ref is None:
            continue
        gap = []
        for k in GAP_KEYS:
            a, b = r.get(k), ref.get(k)
            gap.append("n/a" if a is None or b is None else f"{a - b:+.1f}")
        agree = r.get("los_only_ours") == 0 and r.get("los_only_simulator") == 0
        los = f"{r.get('los_pair_steps')} = {r.get('simulator_los_pair_steps')}" if agree else \
            f"{r.get('los_pair_steps')} vs {r.get('simulator_los_pair_steps')}"
        body.append([r["policy"], r["setting"], scenario_label(r["scenario"], 20), str(r["agents"]), str(r["seed"]),
                     _world(r), f"{ref.get('success_pct'):.1f}", *gap, los])
    return ("Each world minus the engine on the same episodes; LoS: the package's loss-of-separation pair-steps "
            "and the world's own count (`=` where they agree pair by pair and sample by sample):\n\n"
            + markdown_table(body, ["policy", "setting", "scenario", "N", "seed", "world", "S % engine", "ΔC",
                                    "ΔS", "ΔT s", "ΔI", "LoS pair-steps"]) + "\n")


def paired_table(paired: Sequence[tuple[tuple, Any]], labels: tuple[str, str]) -> str:
    from ..analysis.tables import markdown_table, scenario_label

    a, b = labels
    body = [[setting, layer, scenario_label(scenario, 20), str(n), str(seed), f"{d.a_pct:.1f}", f"{d.b_pct:.1f}",
             f"{d.diff_pct:+.2f} [{d.low_pct:+.2f}, {d.high_pct:+.2f}]"]
            for (setting, layer, scenario, n, seed), d in paired]
    return (f"I% of {a} minus {b} on the same episodes, paired bootstrap 95 % interval "
            "(corridorsb3.analysis.compare):\n\n"
            + markdown_table(body, ["setting", "layer", "scenario", "N", "seed", f"I% {a}", f"I% {b}",
                                    "difference"]) + "\n")


def markdown(spec: BenchmarkSpec, rows, paired, command: str, date: str) -> str:
    """The spec's Markdown tables, headed by its name, the command that made them and the date."""
    parts = [f"## {spec.name}\n", f"`{command}` ({date}; {spec.episodes} episodes per row).\n"]
    for t in spec.tables:
        parts.append(paper_table(rows, spec.detail) if t == "paper" else
                     {"intervals": intervals_table, "rows": rows_table, "matrix": matrix_table,
                      "gaps": gaps_table, "layers": layers_table}[t](rows))
    if spec.paired and paired:
        parts.append(paired_table(paired, spec.paired))
    return "\n".join(parts)


def write_outputs(out: Path, spec: BenchmarkSpec, rows, paired, command: str, date: str) -> list[Path]:
    """``OUT/rows.csv``, ``OUT/rows.json`` and ``OUT/tables.md``, each written atomically."""
    from .. import __version__
    from ..fileio import atomic_paths

    out.mkdir(parents=True, exist_ok=True)
    doc = {"name": spec.name, "command": command, "date": date, "package_version": __version__, "rows": rows,
           "paired": [{"key": list(k), **{f: (None if isinstance(v, float) and not math.isfinite(v) else v)
                                           for f, v in vars(d).items()}} for k, d in paired]}
    files = [(out / "rows.csv", lambda p: p.write_text(tidy_csv(rows))),
             (out / "rows.json", lambda p: p.write_text(json.dumps(doc, indent=1, allow_nan=False) + "\n")),
             (out / "tables.md", lambda p: p.write_text(markdown(spec, rows, paired, command, date)))]
    with atomic_paths([f for f, _ in files]) as tmps:
        for tmp, (_, write) in zip(tmps, files):
            write(tmp)
    return [f for f, _ in files]


def read_outputs(out: Path, spec: BenchmarkSpec):
    """``(rows, paired, command, date)`` from ``OUT/rows.json`` of an earlier run of ``spec``, to rebuild its
    tables without flying again.

    :raises ValueError: one line: no such file, or it belongs to another spec.
    """
    from ..analysis.compare import PairedDifference

    path = out / "rows.json"
    try:
        doc = json.loads(path.read_text())
        rows, command, date, name = doc["rows"], doc["command"], doc["date"], doc["name"]
        paired = [(tuple(p.pop("key")), PairedDifference(**{k: (float("nan") if v is None else v)
                                                              for k, v in p.items()})) for p in doc["paired"]]
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise ValueError(f"cannot read the rows of {path}: {type(exc).__name__}: {exc}") from None
    if name != spec.name:
        raise ValueError(f"{path} holds the rows of benchmark {name!r}, not of {spec.name!r}")
    return rows, paired, command, date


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
