"""Markdown table of `corridorsb3 eval --json` results beside the paper's Table 1.

    python scripts/compare_paper.py results/single.json results/consecutive.json ... [--baseline scripted.json]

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


def _rows(paths, presets: set):
    out = {}
    for p in paths:
        doc = json.loads(Path(p).read_text())
        presets.add(doc.get("aircraft", "paper"))
        for r in doc["rows"]:
            out[(r["scenario"], r["agents"])] = r
    return out


def _cell(value, ok, spec="{:.1f}"):
    return "n/a" if value is None else spec.format(value) + (" ✓" if ok else "")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("results", nargs="+")
    parser.add_argument("--baseline", nargs="*", default=[])
    args = parser.parse_args()
    paper = json.loads((ROOT / "models" / "paper_table1.json").read_text())["rows"]
    presets: set = set()
    ours, base = _rows(args.results, presets), _rows(args.baseline, presets)
    from corridorsb3.analysis.paper import cells_met

    if len(presets) > 1:
        print(f"compare_paper.py: error: the results fly different aircraft presets ({', '.join(sorted(presets))})",
              file=sys.stderr)
        return 2
    print(f"Aircraft preset: {presets.pop()}.\n")
    print("| scenario | N | source | C % | S % | T s | Δd m (episode median) | Δd m pooled | I % | M % | min sep m |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    met = total = 0
    for p in paper:
        key = (p["scenario"], p["agents"])
        print(f"| {key[0]} | {key[1]} | paper | {p['C']} | {p['S']} | {p['T']} | {p['dd_mean']} ± {p['dd_std']} "
              f"| | {p['I']} | | |")
        for label, table in (("corridorsb3", ours), ("scripted", base)):
            r = table.get(key)
            if r is None:
                continue
            ok = cells_met(r, p)
            cells = [_cell(r["conformance_pct"], ok["C"]), _cell(r["success_pct"], ok["S"]),
                     _cell(r["completion_s"], ok["T"]),
                     _cell(r["delta_d_episode_median_m"], ok["dd_mean"], "{:.0f}")
                     + f" ({r['delta_d_episode_mean_m']:.0f} ± {r['delta_d_episode_std_m']:.0f})",
                     f"{r['delta_d_mean_m']:.0f} ± {r['delta_d_std_m']:.0f}",
                     _cell(r["intervention_pct"], ok["I"])]
            if label == "corridorsb3":
                met += sum(ok.values())
                total += 5
            mp = "n/a" if r["metering_pct"] is None else f"{r['metering_pct']:.0f}"
            ms = "n/a" if r["min_separation_m"] is None else f"{r['min_separation_m']:.0f}"
            print(f"| | | {label} | " + " | ".join(cells) + f" | {mp} | {ms} |")
    print(f"\ncorridorsb3 meets the paper's bar in {met} of {total} cells.")
    return 0


if __name__ == "__main__":
    sys.exit(main())
