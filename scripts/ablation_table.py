"""The ablation's table (markdown) from corridorsb3 select's output and the runs' zips.

    python scripts/ablation_table.py runs/abl-ws-single.txt [--names full no-teacher ...]

Each candidate line of the select_model output gives the cells met on validation episodes and the metrics at 3,
5 and 10 aircraft; the zip gives the agent-steps, the wall time and the warm start's record. A run's name is the
zip's stem after the common prefix (runs/abl-ws-single-full.zip -> full).
"""

from __future__ import annotations

import argparse
import os
import re
import sys

LINE = re.compile(r"^(?P<path>\S+\.zip) \(aircraft (?P<preset>[\w-]+)\): (?P<cells>\d+)/15 cells, tie-break "
                  r"(?P<tie>-?[\d.]+); (?P<rows>.*)$")
ROW = re.compile(r"N=(?P<n>\d+): C (?P<C>[\d.]+) S (?P<S>[\d.]+) T (?P<T>[\d.]+) dd (?P<dd>\d+) \(pooled \d+\) "
                 r"I (?P<I>[\d.]+)")


def clone_error(rec: dict) -> str:
    """The clone's action error before cloning and after the last round, in sample; then, where the zip records
    them (since #30), the same on held-out states: teacher states after cloning alone, learner states after the
    last DAgger round. Zips before #30 have in-sample figures only ("in-sample only")."""
    if not rec:
        return "-"
    last = max((int(k[len("rms_error_dagger"):]) for k in rec if re.fullmatch(r"rms_error_dagger\d+", k)),
               default=0)
    key = f"rms_error_dagger{last}" if last else "rms_error_bc"
    text = f"{rec['rms_error_before']:.3f} -> {rec[key]:.3f}"
    held = rec.get(f"{key}_held_out")
    return text + (f" (held out: {held:.3f})" if held is not None else " (in-sample only)")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("selection")
    args = parser.parse_args()
    from corridorsb3.learn.modelio import ModelFileError, read_meta

    runs = [m.groupdict() for m in map(LINE.match, open(args.selection).read().splitlines()) if m]
    if not runs:
        print(f"ablation_table.py: error: no candidate lines in {args.selection}", file=sys.stderr)
        return 2
    prefix = os.path.commonprefix([r["path"][:-4] for r in runs])
    print("| run | agent-steps | wall s | clone RMS action error, before -> last round (held-out states) | "
          "cells of 15 | S + C - I | "
          "N=3 S / T / I | N=5 S / T / I | N=10 C / S / T / I |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for r in runs:
        try:
            meta = read_meta(r["path"])
        except ModelFileError as exc:
            print(f"ablation_table.py: error: {exc}", file=sys.stderr)
            return 2
        rec = meta.get("warm_start_record") or {}
        err = clone_error(rec)
        rows = {int(m["n"]): m for m in ROW.finditer(r["rows"])}
        a, b, c = rows[3], rows[5], rows[10]
        print(f"| {r['path'][len(prefix):-4] or r['path']} | {meta['timesteps'] / 1e6:.2f}M | {meta['wall_time_s']:,.0f} | "
              f"{err} | {r['cells']} | {float(r['tie']):.1f} | {a['S']} / {a['T']} / {a['I']} | "
              f"{b['S']} / {b['T']} / {b['I']} | {c['C']} / {c['S']} / {c['T']} / {c['I']} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
