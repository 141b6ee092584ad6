"""Markdown table of `corridorsb3 eval --json` results beside the paper's Table 1.

    python scripts/compare_paper.py results/single.json results/consecutive.json ... [--baseline scripted.json]

A cell is marked with ✓ where it meets the paper's bar: C and S at least the paper's, T, Δd (mean) and I at most.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def _rows(paths):
    out = {}
    for p in paths:
        for r in json.loads(Path(p).read_text())["rows"]:
            out[(r["scenario"], r["agents"])] = r
    return out


def _cell(value, paper, higher_is_better, spec="{:.1f}"):
    if value is None:
        return "n/a"
    ok = value >= paper if higher_is_better else value <= paper
    return spec.format(value) + (" ✓" if ok else "")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("results", nargs="+")
    parser.add_argument("--baseline", nargs="*", default=[])
    args = parser.parse_args()
    paper = json.loads((ROOT / "models" / "paper_table1.json").read_text())["rows"]
    ours, base = _rows(args.results), _rows(args.baseline)
    print("| scenario | N | source | C % | S % | T s | Δd m | I % | M % | min sep m |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    met = total = 0
    for p in paper:
        key = (p["scenario"], p["agents"])
        print(f"| {key[0]} | {key[1]} | paper | {p['C']} | {p['S']} | {p['T']} | {p['dd_mean']} ± {p['dd_std']} "
              f"| {p['I']} | | |")
        for label, table in (("corridorsb3", ours), ("scripted", base)):
            r = table.get(key)
            if r is None:
                continue
            cells = [_cell(r["conformance_pct"], p["C"], True), _cell(r["success_pct"], p["S"], True),
                     _cell(r["completion_s"], p["T"], False),
                     _cell(r["delta_d_mean_m"], p["dd_mean"], False, "{:.0f}") + f" ± {r['delta_d_std_m']:.0f}",
                     _cell(r["intervention_pct"], p["I"], False)]
            if label == "corridorsb3":
                met += sum("✓" in c for c in cells)
                total += 5
            mp = "n/a" if r["metering_pct"] is None else f"{r['metering_pct']:.0f}"
            ms = "n/a" if r["min_separation_m"] is None else f"{r['min_separation_m']:.0f}"
            print(f"| | | {label} | " + " | ".join(cells) + f" | {mp} | {ms} |")
    print(f"\ncorridorsb3 meets the paper's bar in {met} of {total} cells.")
    return 0


if __name__ == "__main__":
    sys.exit(main())
