"""The sequencer's goal (#22 item 1), row by row: at most half the scripted controller's I%, with S no lower.

    python scripts/sequencer_goal.py models/results/sequencer_{single,consecutive,split}_seed0.json \
        --baseline models/results/scripted_{single,consecutive,split}_seed0.json
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path


def _rows(paths):
    out = {}
    for p in paths:
        doc = json.loads(Path(p).read_text())
        for r in doc["rows"]:
            out[(r["scenario"], r["agents"], doc.get("aircraft", "paper"))] = r
    return out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("results", nargs="+", help="`corridorsb3 eval --policy sequencer --json` files")
    parser.add_argument("--baseline", nargs="+", required=True, help="the scripted rows, same seeds and sizes")
    args = parser.parse_args()
    ours, base = _rows(args.results), _rows(args.baseline)
    from corridorsb3.analysis.tables import markdown_table

    body, met = [], 0
    for key, r in ours.items():
        b = base.get(key)
        if b is None:
            print(f"sequencer_goal.py: error: no scripted row for {key}", file=sys.stderr)
            return 2
        ok_i = r["intervention_pct"] <= 0.5 * b["intervention_pct"]
        ok_s = r["success_pct"] >= b["success_pct"]
        met += ok_i and ok_s
        body.append([key[0], str(key[1]), f"{r['intervention_pct']:.1f} ({b['intervention_pct']:.1f})"
                     + (" ✓" if ok_i else ""), f"{r['success_pct']:.1f} ({b['success_pct']:.1f})"
                     + (" ✓" if ok_s else ""), "met" if ok_i and ok_s else "missed"])
    print(markdown_table(body, ["scenario", "N", "I % sequencer (scripted)", "S % sequencer (scripted)", "goal"]))
    print(f"\nThe sequencer meets the goal in {met} of {len(body)} rows.")
    return 0


if __name__ == "__main__":
    sys.exit(main())
