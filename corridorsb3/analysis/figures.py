"""``corridorsb3 plot``: an episode drawn to PNG (and GIF), flown now or read from a recorded trajectories file."""

from __future__ import annotations

from pathlib import Path
from typing import Callable

from ..fileio import check_writable_dir
from ..sim.scenario import ARRIVED
from .plotting import animate_episode, plot_episode
from .stream_plot import plot_stream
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
    flown = "BlueSky" if tr.simulator_los is not None else "corridorsb3's engine"
    return tr, (f"{path.name}, episode {episode}, {tr.n_agents} {'slots' if tr.is_stream else 'aircraft'}, "
                f"flown in {flown}: {arrived_line(tr, episode)}")


def arrived_line(tr: Trajectories, episode: int) -> str:
    """``"7/10 arrived"``, or for a stream ``"181 of 190 spawned arrived"``."""
    if tr.is_stream:
        spawned = int((tr.flight_slot[episode] >= 0).sum())
        return f"{int((tr.flight_reason[episode] == ARRIVED).sum())} of {spawned} spawned arrived"
    return f"{int((tr.arrival_step[episode] >= 0).sum())}/{tr.n_agents} arrived"


def draw(tr: Trajectories, png: Path, gif: Path | None, title: str, episode: int = 0, progress: bool = False,
         report: Callable[[str], None] = print, window_s: tuple[float, float] | None = None) -> None:
    """Draw episode ``episode`` to ``png`` and, with ``gif``, animate it there (a progress bar on stderr). A
    stream's is its density, or the tracks of ``window_s`` (:func:`~corridorsb3.analysis.stream_plot.plot_stream`).

    :raises ValueError: a window for a fixed fleet, or an animation of a stream.
    """
    if tr.is_stream:
        if gif is not None:
            raise ValueError("--gif animates a fixed fleet's episode; a stream's is drawn as its density or the "
                             "tracks of a --window")
        plot_stream(tr, str(png), episode=episode, title=title, window_s=window_s)
        report(f"wrote {png}")
        return
    if window_s is not None:
        raise ValueError("--window draws part of a stream's episode; a fixed fleet's is drawn whole")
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
