"""Markdown table of `corridorsb3 eval --json` results beside the paper's Table 1.

    python scripts/compare_paper.py results/single.json results/consecutive.json ... [--baseline scripted.json]
        [--sequencer sequencer.json]

A cell is marked with ✓ where it meets the paper's bar (corridorsb3.analysis.paper.cells_met): C and S at least the
paper's, T, Δd and I at most. The paper's Δd is compared with the per-episode median; the pooled mean over
violating pair-steps is shown beside it.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def _setting(doc: dict) -> str:
    """The setting a results file flew. Files written before the settings (2026-12-17) tag their rows'
    ``setting`` with the aircraft preset and have no ``aircraft`` column; they all flew 6 s metering and the
    package's spawn."""
    if doc["rows"] and "aircraft" in doc["rows"][0]:
        return doc.get("setting", "paper")
    return "paper" if doc.get("aircraft", "paper") == "paper" else "custom"


def _rows(paths, presets: set):
    out = {}
    for p in paths:
        doc = json.loads(Path(p).read_text())
        presets.add((doc.get("aircraft", "paper"), _setting(doc)))
        for r in doc["rows"]:
            out[(r["scenario"], r["agents"])] = r
    return out


def _cell(value, ok, spec="{:.1f}"):
    return "n/a" if value is None else spec.format(value) + (" ✓" if ok else "")


def _compact(paper, ours, base) -> int:
    """Table 1's five cells per row as ``ours ✓ (scripted) / paper``; a ✓ where ours meets the paper's bar."""
    from corridorsb3.analysis.paper import cells_met
    from corridorsb3.analysis.tables import COLUMNS, markdown_table

    names = ("C", "S", "T", "dd_median", "I")
    bar = ("C", "S", "T", "dd_mean", "I")
    body, met, met_base, total = [], 0, 0, 0
    for p in paper:
        key = (p["scenario"], p["agents"])
        r, b = ours.get(key), base.get(key)
        if r is None:
            continue
        ok = cells_met(r, p)
        ok_b = cells_met(b, p) if b is not None else {}
        met, met_base, total = met + sum(ok.values()), met_base + sum(ok_b.values()), total + 5
        cells = []
        for name, col in zip(names, bar):
            text = COLUMNS[name].render(r) + (" ✓" if ok[col] else "")
            if b is not None:
                text += f" ({COLUMNS[name].render(b)})"
            cells.append(f"{text} / {p[col]}")
        body.append([key[0], str(key[1]), *cells])
    print(markdown_table(body, ["scenario", "N", "C %", "S %", "T s", "Δd m (ep. median)", "I %"]))
    print(f"\ncorridorsb3 meets the paper's bar in {met} of {total} cells"
          + (f"; the scripted baseline in {met_base}." if base else "."))
    return 0


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("results", nargs="+")
    parser.add_argument("--baseline", nargs="*", default=[], help="the scripted controller's rows")
    parser.add_argument("--sequencer", nargs="*", default=[], help="the sequencer's rows (full table only)")
    parser.add_argument("--compact", action="store_true",
                        help="one row per scenario and size: 'ours (scripted) / paper' in each of Table 1's cells")
    args = parser.parse_args()
    from corridorsb3.analysis.paper import table1

    paper = [{"scenario": s, "agents": n, **row} for (s, n), row in table1().items()]
    presets: set = set()
    ours, base = _rows(args.results, presets), _rows(args.baseline, presets)
    seq = _rows(args.sequencer, presets)
    from corridorsb3.analysis.paper import cells_met

    if len(presets) > 1:
        print(f"compare_paper.py: error: the results fly different aircraft presets or settings "
              f"({', '.join(f'{a}/{b}' for a, b in sorted(presets))})", file=sys.stderr)
        return 2
    aircraft, setting = presets.pop()
    print(f"Aircraft preset: {aircraft}; setting: {setting}.\n")
    from corridorsb3.analysis.tables import PAPER_TABLE, columns, markdown_table

    if args.compact:
        return _compact(paper, ours, base)

    cols = columns(PAPER_TABLE)
    # The paper's columns, by our column name: Table 1 gives C, S, T, Δd (mean ± std) and I.
    paper_cells = {"C": "{C}", "S": "{S}", "T": "{T}", "dd_median": "{dd_mean} ± {dd_std}", "I": "{I}"}
    bar_of = {"C": "C", "S": "S", "T": "T", "dd_median": "dd_mean", "I": "I"}   # -> corridorsb3.paper.BAR
    authors_of = {"S_authors": "S", "T_authors": "T"}   # the same cells by the authors' runner's S and T
    body = []
    met = met_authors = total = 0
    for p in paper:
        key = (p["scenario"], p["agents"])
        body.append([key[0], str(key[1]), "paper", *(paper_cells.get(n, "").format(**p) for n in PAPER_TABLE)])
        for label, table in (("corridorsb3", ours), ("scripted", base), ("sequencer", seq)):
            r = table.get(key)
            if r is None:
                continue
            ok, ok_a = cells_met(r, p), cells_met(r, p, rule="authors")
            body.append(["", "", label, *(col.render(r) + (" ✓" if (n in bar_of and ok[bar_of[n]])
                                                           or (n in authors_of and ok_a[authors_of[n]]) else "")
                                          for n, col in zip(PAPER_TABLE, cols))])
            if label == "corridorsb3":
                met += sum(ok.values())
                met_authors += sum(ok_a.values())
                total += 5
    print(markdown_table(body, ["scenario", "N", "source", *(c.header for c in cols)]))
    dated = any(r.get("success_authors_pct") is None for r in ours.values())   # rows older than those columns
    print(f"\ncorridorsb3 meets the paper's bar in {met} of {total} cells"
          + ("." if dated else f" ({met_authors} with S and T by the authors' rules)."))
    return 0


if __name__ == "__main__":
    sys.exit(main())
