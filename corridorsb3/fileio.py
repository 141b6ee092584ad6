"""Files written whole or not at all (a temp file in the target's folder, then ``os.replace``), and the check that a
file can be written before anything is computed for it."""

from __future__ import annotations

import os
import tempfile
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator, Sequence


def _default_mode() -> int:
    umask = os.umask(0)
    os.umask(umask)
    return 0o666 & ~umask


def _mode_for(path: Path) -> int:
    """The mode a replaced file keeps, or normal permissions for a new one."""
    try:
        return path.stat().st_mode & 0o7777
    except OSError:
        return _default_mode()


@contextmanager
def atomic_path(path: str | os.PathLike, suffix: str = "") -> Iterator[Path]:
    """Yield a temp path beside ``path``; on success it replaces ``path`` (keeping the mode of a file it
    replaces, else normal permissions), on any error it is removed and ``path`` is untouched."""
    with atomic_paths([path], suffix=suffix) as (tmp,):
        yield tmp


@contextmanager
def atomic_paths(paths: Sequence[str | os.PathLike], suffix: str = "") -> Iterator[list[Path]]:
    """:func:`atomic_path` for several files written together: every temp file is written first, and only
    when all are written are they renamed into place; on any error none of ``paths`` is touched."""
    paths = [Path(p) for p in paths]
    tmps: list[Path] = []
    try:
        for path in paths:
            fd, tmp = tempfile.mkstemp(dir=path.parent if str(path.parent) else ".", prefix=f".{path.name}.",
                                       suffix=suffix or path.suffix)
            os.close(fd)
            tmps.append(Path(tmp))
        yield tmps
        for path, tmp in zip(paths, tmps):
            os.chmod(tmp, _mode_for(path))
        for path, tmp in zip(paths, tmps):
            os.replace(tmp, path)
    except BaseException:
        for tmp in tmps:
            tmp.unlink(missing_ok=True)
        raise


def check_writable_dir(path: Path, what: str) -> None:
    """Whether ``path`` can be written: its folder is created if missing (where its nearest existing ancestor is
    writable), so ``--out runs/x.zip`` works on a fresh checkout.

    :raises ValueError: one line.
    """
    folder = path.parent if path.parent != Path("") else Path(".")
    if not folder.is_dir():
        ancestor = folder
        while not ancestor.exists() and ancestor != ancestor.parent:
            ancestor = ancestor.parent
        if not ancestor.is_dir() or not os.access(ancestor, os.W_OK | os.X_OK):
            raise ValueError(f"cannot write {what} {path}: folder {folder} does not exist and cannot be created "
                             f"({ancestor} is not a writable folder)")
        folder.mkdir(parents=True, exist_ok=True)
    if not os.access(folder, os.W_OK | os.X_OK):
        raise ValueError(f"cannot write {what} {path}: folder {folder} is not writable")
    if path.exists() and (path.is_dir() or not os.access(path, os.W_OK)):
        raise ValueError(f"cannot write {what} {path}: it is not a writable file")
