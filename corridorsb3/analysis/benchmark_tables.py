"""The Markdown tables of a benchmark (:mod:`corridorsb3.learn.benchmark`), computed from its tidy rows alone: one
row per policy, setting, layer, world, scenario, fleet size and seed, the metrics of
:func:`~corridorsb3.analysis.metrics.compute_metrics` beside those tags."""

from __future__ import annotations

import csv
import io
import math
from typing import Any, Mapping, Sequence

#: The columns of the tidy table, in order (then every metric).
ROW_TAGS = ("policy", "model", "setting", "scenario", "agents", "seed", "episodes", "deconfliction", "world")


def tidy_csv(rows: Sequence[Mapping[str, Any]]) -> str:
    """The rows as CSV: the tags first, then every other column of any row, in the order first seen (a world's own
    columns appear on its rows only)."""
    keys = list(ROW_TAGS) + [k for k in dict.fromkeys(k for r in rows for k in r) if k not in ROW_TAGS]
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


def _layer(r: Mapping[str, Any]) -> str:
    """The resolver that flew a row: the package's layer, or the world's own (BlueSky's MVP)."""
    return "BlueSky's MVP" if _world(r) == "bluesky-mvp" else r["deconfliction"]


def _world(r: Mapping[str, Any]) -> str:
    return r.get("world", "engine")   # rows written before worlds were an axis flew the engine


def paper_table(rows: Sequence[Mapping[str, Any]], detail: Sequence[str] | None = None) -> str:
    """Per policy, setting, layer and world: the Table 1 cells met on each seed (ours, and with S and T by the
    authors' rules), then, for the policies in ``detail`` (all where ``None``), each cell of the first seed as
    ``value ✓ / paper`` with its margin to the paper's figure."""
    from .paper import BAR, cells_met, table1
    from .tables import COLUMNS, markdown_table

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
    from .tables import markdown_table, scenario_label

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
    """Every row: C, S, T, Δd, I, minimum separation, NMAC per 1,000 aircraft (a policy flown in another world than
    the engine is labelled with it); with a stream among the rows, the accounting too (offered, spawned, arrived,
    aloft, removed, queued, throughput, delay; n/a for a fixed fleet's)."""
    from .tables import COLUMNS, markdown_table, scenario_label

    names = ("C", "S", "T", "dd_median", "I", "min_sep", "nmac")
    if any("offered_per_h" in r for r in rows):   # a fixed fleet's row shows n/a there
        names = ("offered", "spawned", "arrived", "aloft", "removed", "queued", "throughput", "delay") + names
    body = [[r["policy"] + ("" if _world(r) == "engine" else f" ({_world(r)})"), r["setting"], r["deconfliction"],
             scenario_label(r["scenario"], 20), str(r["agents"]), str(r["seed"]), *(COLUMNS[n].render(r) for n in names)]
            for r in rows]
    return markdown_table(body, ["policy", "setting", "layer", "scenario", "N", "seed",
                                 *(COLUMNS[n].header for n in names)]) + "\n"


def layers_table(rows: Sequence[Mapping[str, Any]]) -> str:
    """Every row with what a tactical layer changes: the pair-steps under the separation, the episodes with a loss
    of separation, the minimum separation and the share of steps the layer changed an action."""
    from .tables import COLUMNS, DECONFLICTION_TABLE, markdown_table, scenario_label

    body = [[r["policy"] + ("" if _world(r) == "engine" else f" ({_world(r)})"), r["setting"],
             scenario_label(r["scenario"], 20), str(r["seed"]),
             *(_layer(r) if n == "layer" else COLUMNS[n].render(r) for n in DECONFLICTION_TABLE)]
            for r in rows]
    return markdown_table(body, ["policy", "setting", "scenario", "seed",
                                 *("layer" if n == "layer" else COLUMNS[n].header for n in DECONFLICTION_TABLE)]) + "\n"


def matrix_table(rows: Sequence[Mapping[str, Any]]) -> str:
    """Scenarios down, policies across, each cell S % at every fleet size (the first seed, setting and layer of
    each policy): a transfer table that fits a page."""
    from .tables import markdown_table, scenario_label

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
    asked = sorted({v[1] for v in first.values()})
    return (f"S % at {' / '.join(map(str, sizes))} aircraft, seed {', '.join(map(str, seeds))}, setting "
            f"{', '.join(asked)}" + (" (own: a model's own, a controller's paper)" if "own" in asked else "") + ":\n\n"
            + markdown_table(body, ["layout", *policies]) + "\n")


#: The metrics a gap table differences, each world against the engine.
WORLD_GAP_KEYS = ("conformance_pct", "success_pct", "completion_s", "intervention_pct")


def gaps_table(rows: Sequence[Mapping[str, Any]]) -> str:
    """Per policy, setting, scenario and fleet size: S in the engine, then each other world's gap (world minus
    engine, on the same seeds and episodes) in C, S, T and I, and whether its loss-of-separation pair-steps agree
    with the package's count, pair by pair and sample by sample (:func:`~corridorsb3.analysis.crosscheck.los_agreement`)."""
    from .crosscheck import gap_rows
    from .tables import markdown_table, scenario_label

    def key(r):
        return (r["policy"], r["setting"], r["deconfliction"], r["scenario"], r["agents"], r["seed"])

    engine = {key(r): r for r in rows if _world(r) == "engine"}
    body = []
    for r in rows:
        ref = engine.get(key(r))
        if _world(r) == "engine" or ref is None:
            continue
        diff = gap_rows([r], [ref], WORLD_GAP_KEYS)[0]
        gap = ["n/a" if diff[k] is None else f"{diff[k]:+.1f}" for k in WORLD_GAP_KEYS]
        agree = r.get("los_only_ours") == 0 and r.get("los_only_simulator") == 0
        los = f"{r.get('los_pair_steps')} = {r.get('simulator_los_pair_steps')}" if agree else \
            f"{r.get('los_pair_steps')} vs {r.get('simulator_los_pair_steps')}"
        label = r["policy"] + ("" if r["deconfliction"] == "none" else f", layer {r['deconfliction']}")
        body.append([label, r["setting"], scenario_label(r["scenario"], 20), str(r["agents"]), str(r["seed"]),
                     _world(r), f"{ref.get('success_pct'):.1f}", *gap, los])
    return ("Each world minus the engine on the same episodes; LoS: the package's loss-of-separation pair-steps "
            "and the world's own count (`=` where they agree pair by pair and sample by sample):\n\n"
            + markdown_table(body, ["policy", "setting", "scenario", "N", "seed", "world", "S % engine", "ΔC",
                                    "ΔS", "ΔT s", "ΔI", "LoS pair-steps"]) + "\n")


def paired_table(paired: Sequence[tuple[tuple, Any]], labels: tuple[str, str]) -> str:
    from .tables import markdown_table, scenario_label

    a, b = labels
    body = [[setting, layer, scenario_label(scenario, 20), str(n), str(seed), f"{d.a_pct:.1f}", f"{d.b_pct:.1f}",
             f"{d.diff_pct:+.2f} [{d.low_pct:+.2f}, {d.high_pct:+.2f}]"]
            for (setting, layer, scenario, n, seed), d in paired]
    return (f"I% of {a} minus {b} on the same episodes, paired bootstrap 95 % interval "
            "(corridorsb3.analysis.compare):\n\n"
            + markdown_table(body, ["setting", "layer", "scenario", "N", "seed", f"I% {a}", f"I% {b}",
                                    "difference"]) + "\n")


#: The tables by the name a spec gives them (``paper`` takes the spec's ``detail`` as well).
TABLE_MAKERS = {"paper": paper_table, "intervals": intervals_table, "rows": rows_table, "matrix": matrix_table,
                "gaps": gaps_table, "layers": layers_table}
