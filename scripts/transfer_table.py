"""The transfer results (#32) as one Markdown table: a row per layout, per policy its S% at 5 and 10 aircraft and
its I% at 10, and the generalist's bar on the held-out networks (S >= 95 % at 5 aircraft; at 10, S and I% no worse
than the sequencer's).

    python scripts/transfer_table.py models/results/transfer [--policies general single ... sequencer scripted]

Reads LAYOUT/LABEL.json as scripts/transfer_results.sh writes them (`corridorsb3 eval --json`); a layout whose
folder lacks a policy shows "-" there. Layouts of the held-out suite are those whose rows name a file under
scenarios/networks/held-out/.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

POLICIES = ["general", "single", "consecutive", "split", "two-inflows", "sequencer", "scripted"]


def _rows(path: Path) -> dict[int, dict]:
    return {r["agents"]: r for r in json.loads(path.read_text())["rows"]}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("root", type=Path)
    parser.add_argument("--policies", nargs="+", default=POLICIES)
    args = parser.parse_args()
    layouts = sorted(p for p in args.root.iterdir() if p.is_dir())
    if not layouts:
        print(f"transfer_table.py: error: no layout folders under {args.root}", file=sys.stderr)
        return 2
    head = ["layout"] + [f"{p} S5/S10/I10" for p in args.policies] + ["general's bar"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    held, passed = 0, 0
    for folder in layouts:
        got = {p: _rows(folder / f"{p}.json") for p in args.policies if (folder / f"{p}.json").is_file()}
        if not got:
            continue
        cells = []
        for p in args.policies:
            r = got.get(p, {})
            if 5 in r and 10 in r:
                cells.append(f"{r[5]['success_pct']:.1f} / {r[10]['success_pct']:.1f} / "
                             f"{r[10]['intervention_pct']:.1f}")
            else:
                cells.append("-")
        scenario = next(iter(next(iter(got.values())).values()))["scenario"]
        bar = ""
        if ("held-out/" in str(scenario) and all(p in got and {5, 10} <= set(got[p]) for p in ("general", "sequencer"))):
            g, s = got["general"], got["sequencer"]
            misses = []
            if g[5]["success_pct"] < 95.0:
                misses.append(f"S5 {g[5]['success_pct']:.1f} < 95")
            if g[10]["success_pct"] < s[10]["success_pct"]:
                misses.append(f"S10 -{s[10]['success_pct'] - g[10]['success_pct']:.1f}")
            if g[10]["intervention_pct"] > s[10]["intervention_pct"]:
                misses.append(f"I10 +{g[10]['intervention_pct'] - s[10]['intervention_pct']:.1f}")
            held += 1
            passed += not misses
            bar = "met" if not misses else "missed: " + ", ".join(misses)
        lines.append("| " + " | ".join([folder.name] + cells + [bar]) + " |")
    print("\n".join(lines))
    if held:
        print(f"\nThe generalist meets the held-out bar on {passed} of {held} held-out networks.")
    return 0


if __name__ == "__main__":
    sys.exit(main())
