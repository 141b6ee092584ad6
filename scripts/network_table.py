"""The results on a network file (#24) as one Markdown table: a row per policy, layer and fleet size.

    python scripts/network_table.py models/results/networks/two-inflows/*.json
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("results", nargs="+", help="`corridorsb3 eval --json` files of one network")
    args = parser.parse_args()
    from corridorsb3.analysis.tables import NETWORK_TABLE, columns, markdown_table

    cols = columns(NETWORK_TABLE)
    body, scenarios = [], set()
    for path in args.results:
        doc = json.loads(Path(path).read_text())
        label = doc.get("label") or doc.get("model") or "?"   # "label" since #34; "model" held it before
        for r in doc["rows"]:
            scenarios.add(r["scenario"])
            body.append([label, *(c.render(r) for c in cols)])
    if len(scenarios) != 1:
        print(f"network_table.py: error: the files fly {len(scenarios)} scenarios; give one network's",
              file=sys.stderr)
        return 2
    print(f"Scenario: {scenarios.pop()}.\n")
    print(markdown_table(body, ["policy", *(c.header for c in cols)]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
