"""``corridorsb3 plot``: an episode drawn to PNG (and GIF), flown now or read from a recorded trajectories file."""

from __future__ import annotations

from pathlib import Path
from typing import Callable

from ..fileio import check_writable_dir
from .plotting import animate_episode, plot_episode
from .trajectories import Trajectories


def check_figures(png: Path, gif: Path | None) -> None:
    """``png`` is a writable ``.png`` and ``gif`` (if any) a writable ``.gif``, before anything flies.

    :raises ValueError: one line.
    """
    if not png.name.lower().endswith(".png"):
        raise ValueError(f"--out must be a .png file, got {png}")
    check_writable_dir(png, "figure")
    if gif is not None:
        if not gif.name.lower().endswith(".gif"):
            raise ValueError(f"--gif must be a .gif file, got {gif}")
        check_writable_dir(gif, "animation")


def recorded_episode(path: Path, episode: int) -> tuple[Trajectories, str]:
    """Episode ``episode`` of a file that ``eval`` or ``bluesky --trajectories`` wrote, and a title naming it.

    :raises ValueError: one line: no such file, not a trajectories file, no such episode.
    """
    if not path.is_file():
        raise ValueError(f"--trajectories {path}: no such file")
    try:
        tr = Trajectories.load_npz(path)
    except Exception as exc:   # an empty, truncated or foreign file: numpy, zipfile and the dataclass disagree
        first = str(exc).splitlines()[0] if str(exc) else ""
        raise ValueError(f"--trajectories {path} is not a recorded trajectories file "
                         f"({type(exc).__name__}: {first})") from None
    if not 0 <= episode < tr.n_episodes:
        raise ValueError(f"--episode {episode}: {path} holds episodes 0-{tr.n_episodes - 1}")
    arrived = int((tr.arrival_step[episode] >= 0).sum())
    flown = "BlueSky" if tr.simulator_los is not None else "corridorsb3's engine"
    return tr, (f"{path.name}, episode {episode}, {tr.n_agents} aircraft, flown in {flown}: "
                f"{arrived}/{tr.n_agents} arrived")


def draw(tr: Trajectories, png: Path, gif: Path | None, title: str, episode: int = 0, progress: bool = False,
         report: Callable[[str], None] = print) -> None:
    """Draw episode ``episode`` to ``png`` and, with ``gif``, animate it there (a progress bar on stderr)."""
    plot_episode(tr, str(png), episode=episode, title=title)
    report(f"wrote {png}")
    if gif is None:
        return
    if not progress:
        animate_episode(tr, str(gif), episode=episode)
    else:
        import sys

        from tqdm.auto import tqdm

        with tqdm(unit="frame", desc=f"gif {gif.name}", file=sys.stderr) as bar:
            def advance(frame: int, n_frames: int) -> None:
                if bar.total != n_frames:   # the first call gives the total
                    bar.total = n_frames
                    bar.refresh()
                    return
                bar.update(1)

            animate_episode(tr, str(gif), episode=episode, progress=advance)
    report(f"wrote {gif}")
