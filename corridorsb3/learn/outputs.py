"""Where a training run writes: its zip, the ``.best`` and ``.ckpt`` beside it and, for a staged recipe, each earlier
stage's zip; which of them another run left, and which of those a forced run must remove so that none passes for
its own."""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

from .callbacks import sibling


@dataclass(frozen=True)
class RunOutputs:
    """The files of a run that writes ``out``.

    :param out: the final zip.
    :param stage_names: a staged recipe's stage names, in order (the last stage writes ``out`` itself).
    :param resume: the zip or checkpoint the run resumes, if any: a run resuming one of its own files continues it.
    """

    out: Path
    stage_names: tuple[str, ...] = ()
    resume: Path | None = None

    @property
    def family(self) -> tuple[Path, ...]:
        """Every file the run may write: each zip (the stages' and the final), each with its .best and .ckpt."""
        stages = [sibling(self.out, name) for name in self.stage_names[:-1]]
        return tuple(q for z in [self.out, *stages] for q in (z, sibling(z, "best"), sibling(z, "ckpt")))

    def existing(self) -> list[Path]:
        """The files of another run that exist already; none when this run resumes one of them (it continues that
        run: an interrupted run's ``--resume X.ckpt.zip --out X.zip``)."""
        if self.resume is not None and self.resume.resolve() in {q.resolve() for q in self.family}:
            return []
        return [q for q in self.family if q.exists()]

    def stale(self, started_s: float) -> list[Path]:
        """Files another run left that this one did not rewrite (older than ``started_s``, a ``time.time()``):
        a forced run's .best or .ckpt would otherwise pass for its own."""
        return [q for q in self.existing() if q != self.out and q.stat().st_mtime < started_s]


def default_out(scenario_name: str, stage_names: Sequence[str] = (), resume: str | os.PathLike | None = None,
                force: bool = False) -> tuple[Path, bool]:
    """``runs/NAME.zip`` (a network file's stem), or with another run's files there and no ``force``, the next free
    ``runs/NAME-K.zip``; and whether it had to move on."""
    stem = Path(scenario_name).stem
    k = 1
    while True:
        out = Path(f"runs/{stem}.zip" if k == 1 else f"runs/{stem}-{k}.zip")
        if force or not RunOutputs(out, tuple(stage_names), None if resume is None else Path(resume)).existing():
            return out, k > 1
        k += 1
