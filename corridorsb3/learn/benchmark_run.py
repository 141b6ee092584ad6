"""``corridorsb3 benchmark``: a spec flown (or its rows read back), its tables written, and its section of a generated
document replaced."""

from __future__ import annotations

import dataclasses
import datetime as dt
from pathlib import Path
from typing import Callable, Mapping, Sequence

from ..fileio import atomic_path, check_writable_dir
from .benchmark import BenchmarkSpec, read_outputs, replace_section, run_benchmark, write_outputs


def benchmark(spec: BenchmarkSpec, out: Path, command: str, episodes: int | None = None,
              seeds: Sequence[int] | None = None, doc: Path | None = None, tables_only: bool = False,
              worlds: Callable[[BenchmarkSpec], Mapping[str, Callable]] = lambda spec: {},
              report: Callable[[str], None] = print, log: Callable[[str], None] = print) -> None:
    """Fly ``spec`` into ``out`` (rows.csv, rows.json, tables.md) and, with ``doc``, replace its section there.

    :param command: the command line recorded beside the tables.
    :param tables_only: fly nothing: the tables of ``out/rows.json``, with the command and date that flew them.
    :param worlds: the worlds beyond the engine that the spec flies in (an optional simulator the caller imports).
    :raises ValueError: one line, before anything flies: a bad option, scenario, zip, folder or document.
    """
    if tables_only and (episodes is not None or seeds is not None):
        raise ValueError("--tables-only flies nothing: --episodes and --seeds are those of the rows read")
    if episodes is not None:
        spec = dataclasses.replace(spec, episodes=episodes)
    if seeds is not None:
        if len(set(seeds)) != len(seeds):
            raise ValueError("--seeds must not repeat a seed")
        spec = dataclasses.replace(spec, seeds=tuple(seeds))
    spec.check(models=not tables_only)   # every scenario and zip, and every output's folder, before any flight
    if doc is not None:   # a document whose markers are broken is refused before anything flies
        check_writable_dir(doc, "document")
        replace_section(doc.read_text() if doc.exists() else "", spec.name, "")
    flown_in = {} if tables_only else worlds(spec)
    check_writable_dir(out / "rows.json", "benchmark results")
    if tables_only:
        rows, paired, command, date, version = read_outputs(out, spec)
        spec = dataclasses.replace(spec, episodes=rows[0]["episodes"] if rows else spec.episodes)
    else:
        rows, paired = run_benchmark(spec, log=log, worlds=flown_in)
        date = dt.datetime.now(dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
        version = None
    for path in write_outputs(out, spec, rows, paired, command, date, version):
        report(f"wrote {path}")
    if doc is not None:
        text = replace_section(doc.read_text() if doc.exists() else "", spec.name, (out / "tables.md").read_text())
        with atomic_path(doc, suffix=".md") as tmp:
            tmp.write_text(text)
        report(f"wrote {doc} (section {spec.name!r})")
