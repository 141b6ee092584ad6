"""The BlueSky tables (git show a7a9703:docs/results.md), from the files of scripts/bluesky_results.sh.

    python scripts/bluesky_table.py models/results/bluesky

Table 1: per preset, policy, scenario and fleet size, the cells in BlueSky and the gap to the package's engine on
the same seeds (BlueSky minus engine), and whether our LoS pair-step count equals BlueSky's. Table 2: each shipped
model with BlueSky's own MVP resolution and with our mvp layer.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path


def _f(v, digits=1, signed=False):
    if v is None:
        return "n/a"
    return f"{v:+.{digits}f}" if signed else f"{v:.{digits}f}"


def main(folder: str) -> int:
    root = Path(folder)
    print("| preset | policy | scenario | N | C% | S% | T s | I% | LoS pair-steps ours / BlueSky | gap C | gap S | gap T | gap I |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    agree = total = 0
    for preset in ("paper", "authors-code"):
        for policy in ("model", "sequencer"):
            for name in ("single", "consecutive", "split"):
                path = root / f"{preset}_{policy}_{name}.json"
                if not path.exists():
                    continue
                doc = json.loads(path.read_text())
                for row, gap in zip(doc["rows"], doc.get("gap_rows") or [{}] * len(doc["rows"])):
                    same = row["los_only_ours"] == 0 and row["los_only_simulator"] == 0
                    agree += same
                    total += 1
                    print(f"| {preset} | {policy} | {name} | {row['agents']} | {_f(row['conformance_pct'])} | "
                          f"{_f(row['success_pct'])} | {_f(row['completion_s'])} | {_f(row['intervention_pct'])} | "
                          f"{row['los_pair_steps']} / {row['simulator_los_pair_steps']}{'' if same else ' (differ)'} | "
                          f"{_f(gap.get('conformance_pct'), signed=True)} | {_f(gap.get('success_pct'), signed=True)} | "
                          f"{_f(gap.get('completion_s'), signed=True)} | {_f(gap.get('intervention_pct'), signed=True)} |")
    print(f"\nLoS pair-steps: ours equal BlueSky's, pair by pair and sample by sample, in {agree} of {total} rows.\n")
    print("| preset | scenario | N | resolution | C% | S% | I% | LoS pair-steps | LoS ep% | filter% |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for preset in ("paper", "authors-code"):
        for name in ("single", "consecutive", "split"):
            for kind, label in (("reso-mvp", "BlueSky RESO MVP"), ("layer-mvp", "our mvp layer")):
                path = root / f"{preset}_{name}_{kind}.json"
                if not path.exists():
                    continue
                for row in json.loads(path.read_text())["rows"]:
                    print(f"| {preset} | {name} | {row['agents']} | {label} | {_f(row['conformance_pct'])} | "
                          f"{_f(row['success_pct'])} | {_f(row['intervention_pct'])} | {row['los_pair_steps']} | "
                          f"{_f(row['los_episodes_pct'], 0)} | {_f(row['filter_active_pct'])} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1] if len(sys.argv) > 1 else "models/results/bluesky"))
