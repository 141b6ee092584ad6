"""What ``eval`` and ``bluesky`` print and write: the Table-1-like text table, and the JSON, CSV and trajectory files
of a run, checked before anything flies and written together or not at all."""

from __future__ import annotations

import csv
import json
import textwrap
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping, Sequence

from ..fileio import atomic_paths, check_writable_dir
from .tables import (COLUMN_HELP, EVAL_TABLE, EVAL_TABLE_COMPACT, STREAM_HELP, STREAM_TABLE, STREAM_TABLE_WIDE,
                     scenario_label, text_table)
from .trajectories import Trajectories


def format_table(rows: Sequence[Mapping[str, Any]], label: str, wide: bool = False) -> str:
    """Rows laid out like the paper's Table 1 under a line naming the policy, then a line per column saying what
    it holds. By default Table 1's cells and the safety columns, within 100 characters (:data:`EVAL_TABLE_COMPACT`);
    ``wide``: every column (:data:`EVAL_TABLE`: Δd in both forms, per episode and pooled). A stream's rows (they
    carry its accounting) get :data:`STREAM_TABLE` instead."""
    stream = bool(rows) and all("offered_per_h" in r for r in rows)
    if stream:
        names, helps = (STREAM_TABLE_WIDE if wide else STREAM_TABLE), STREAM_HELP
    else:
        names, helps = (EVAL_TABLE if wide else EVAL_TABLE_COMPACT), COLUMN_HELP
    legend = "; ".join(helps[n] for n in names if n in helps)
    return (f"policy: {label}\n" + text_table(list(rows), names) + "\n"
            + textwrap.fill(legend + ("" if wide else "; --wide: every column"), width=100))


@dataclass(frozen=True)
class RunFiles:
    """The files a run of ``eval`` or ``bluesky`` writes: ``json`` (the rows and what flew them), ``csv`` (the rows),
    ``trajectories`` (a folder: one ``NAME_AGENTS.npz`` per row). ``None``: not written."""

    json: Path | None = None
    csv: Path | None = None
    trajectories: Path | None = None

    def check(self) -> None:
        """Every file can be written, before anything is flown.

        :raises ValueError: one line.
        """
        for what, path in (("json", self.json), ("csv", self.csv)):
            if path is not None:
                check_writable_dir(path, what)
        if self.trajectories is not None:
            folder = self.trajectories
            if folder.exists() and not folder.is_dir():
                raise ValueError(f"--trajectories {folder} is not a folder")
            # An existing folder must be writable; a new one needs a writable parent.
            check_writable_dir(folder / "probe" if folder.is_dir() else folder, "trajectories")

    def write(self, rows: Sequence[Mapping[str, Any]], trajectories: Sequence[Trajectories], tags: Mapping[str, Any],
              scenario: str, document: Mapping[str, Any]) -> list[Path]:
        """Write every file of the run together, or none; returns the paths written.

        :param tags: what flew where (policy, model, setting, aircraft), put on every row so that rows of several
            runs can be told apart once combined.
        :param scenario: the scenario's name: the trajectory files' stem.
        :param document: the JSON document's other keys (label, version, simulator settings, ...).
        """
        tagged = [{**tags, **row} for row in rows]
        outputs = []
        if self.json is not None:
            doc = {"rows": tagged, **tags, "scenario": scenario, **document}
            outputs.append((self.json, lambda p: p.write_text(json.dumps(doc, indent=2) + "\n")))
        if self.csv is not None:
            outputs.append((self.csv, lambda p: _write_csv(p, tagged)))
        if self.trajectories is not None:
            self.trajectories.mkdir(parents=True, exist_ok=True)
            for row, tr in zip(rows, trajectories):
                outputs.append((self.trajectories / f"{scenario_label(scenario, 200)}_{row['agents']}.npz",
                                tr.write_npz))
        if outputs:
            with atomic_paths([p for p, _ in outputs]) as tmps:
                for (_, write), tmp in zip(outputs, tmps):
                    write(tmp)
        return [p for p, _ in outputs]


def _write_csv(path: Path, rows: Sequence[Mapping[str, Any]]) -> None:
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
