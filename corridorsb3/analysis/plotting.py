"""Trajectory figures from recorded :class:`Trajectories` (matplotlib, Agg backend; no display needed)."""

from __future__ import annotations

import os

import numpy as np

from ..fileio import atomic_path
from ..sim.sample_pairs import sample_pairs
from ..envs.rendering import _figure, draw_aircraft, draw_airspace
from .trajectories import Trajectories


#: Up to this many aircraft, each has its own legend row; beyond, a colour bar of aircraft numbers.
LEGEND_AIRCRAFT = 10


def _cmap(n: int):
    import matplotlib

    # Qualitative maps while their colours are distinct; beyond 20, a continuous one (read with the colour bar).
    return matplotlib.colormaps["tab10" if n <= 10 else "tab20" if n <= 20 else "turbo"]


def _colors(n: int):
    cmap = _cmap(n)
    if n > 20:
        return [cmap(i / max(n - 1, 1)) for i in range(n)]
    return [cmap(i % cmap.N) for i in range(n)]


def _last_sample(tr: Trajectories, e: int) -> int:
    """The sample at which episode ``e`` ended (all arrived) or the last one."""
    arr = tr.arrival_step[e]
    return int(arr.max()) if (arr >= 0).all() else int(tr.episode_lengths[e])


def _violations(tr: Trajectories, e: int, end: int) -> tuple[np.ndarray, np.ndarray]:
    """Midpoints ``(V, 2)`` m of pairs of active aircraft closer than the separation minimum, at every sample, and
    ``(W, 2)`` at the onsets only (the first sample of each pair's loss)."""
    p = tr.pos[e, :end + 1]
    t, i, j, d = sample_pairs(p, tr.active[e, :end + 1], tr.sep_min_m)         # not all pairs: (T, N, N) at 2,000
    under = d < tr.sep_min_m
    t, i, j = t[under], i[under], j[under]
    n = tr.n_agents
    key = t * n * n + i * n + j
    onset = ~np.isin(key - n * n, key)   # the pair was not closer than the minimum at the sample before
    to, io, jo = t[onset], i[onset], j[onset]
    return (0.5 * (p[t, i] + p[t, j])).reshape(-1, 2), (0.5 * (p[to, io] + p[to, jo])).reshape(-1, 2)


def _limits(tr: Trajectories, e: int, end: int):
    cors = tr.corridors[e][np.isfinite(tr.corridors[e, :, 0])]
    goals = tr.goal[e][np.isfinite(tr.goal[e, :, 0])]
    pts = np.concatenate([cors[:, :2], cors[:, :2] + cors[:, 3:4] * np.stack(
        [np.cos(cors[:, 2]), np.sin(cors[:, 2])], axis=1), goals, tr.pos[e, :end + 1].reshape(-1, 2)]) / 1000.0
    lo, hi = pts.min(axis=0) - 0.5, pts.max(axis=0) + 0.5
    return cors, goals, lo, hi


def _scale_bar(ax, lo, hi) -> None:
    """A 1 km bar in the bottom-right corner (the built-in layouts keep their goals away from it)."""
    x0, y0 = hi[0] - 0.05 * (hi[0] - lo[0]) - 1.0, lo[1] + 0.04 * (hi[1] - lo[1])
    ax.plot([x0, x0 + 1.0], [y0, y0], color="k", lw=3)
    ax.text(x0 + 0.5, y0 + 0.04 * (hi[1] - lo[1]), "1 km", ha="center", fontsize=8)


def plot_episode(tr: Trajectories, path: str | os.PathLike, episode: int = 0, title: str = "",
                 arrow_every_s: float = 10.0, n_snapshots: int = 4) -> None:
    """Write a PNG: the tracks with heading arrows, gates, goals and losses of separation, a legend panel (a row
    per aircraft up to :data:`LEGEND_AIRCRAFT`, a colour bar of aircraft numbers beyond), and a row of snapshots.
    A loss of separation is a faint red dot at the pair's midpoint at each sample and a cross at its onset, drawn
    under the corridor labels."""
    from matplotlib.lines import Line2D

    e = episode
    end = _last_sample(tr, e)
    cors, goals, lo, hi = _limits(tr, e, end)
    n = tr.n_agents
    colors = _colors(n)
    fig = _figure((13.0, 9.0), dpi=110)
    gs = fig.add_gridspec(2, n_snapshots + 1, height_ratios=[3.0, 1.3],
                          width_ratios=[1.0] * n_snapshots + [0.7])
    ax = fig.add_subplot(gs[0, :n_snapshots])
    draw_airspace(ax, cors, goals, tr.goal_radius_m, tr.corridor_labels, tr.route_arrows)
    every = max(1, int(round(arrow_every_s / tr.dt)))
    arrows = []   # x, y, heading, aircraft: one quiver for every heading arrow
    for i in range(n):
        stop = tr.arrival_step[e, i] if tr.arrival_step[e, i] >= 0 else end
        p = tr.pos[e, :stop + 1, i] / 1000.0
        ax.plot(p[:, 0], p[:, 1], "-", color=colors[i], lw=1.2, zorder=3)
        ts = np.arange(0, stop + 1, every)
        arrows.append(np.stack([p[ts, 0], p[ts, 1], tr.heading[e, ts, i], np.full(len(ts), i)], axis=1))
        ax.plot(*p[0], "o", color=colors[i], ms=4, zorder=4)
    arrows = np.concatenate(arrows) if arrows else np.zeros((0, 4))
    if len(arrows):
        ax.quiver(arrows[:, 0], arrows[:, 1], np.cos(arrows[:, 2]), np.sin(arrows[:, 2]),
                  color=[colors[int(k)] for k in arrows[:, 3]], angles="xy", scale_units="xy", scale=1 / 0.12,
                  width=0.0025, headwidth=4, headlength=4, headaxislength=3.5, zorder=4)
    every_sample, onsets = _violations(tr, e, end)
    if len(every_sample):
        ax.plot(*(every_sample / 1000.0).T, ".", color="red", ms=2, alpha=0.15, zorder=2.5)
        ax.plot(*(onsets / 1000.0).T, "x", color="red", ms=5, mew=1.2, alpha=0.8, zorder=2.5)
    hit = tr.intervened[e, :end + 1]
    if hit.any():  # where the deconfliction layer changed an aircraft's action
        t_idx, i_idx = np.nonzero(hit)
        where = tr.pos[e, t_idx, i_idx] / 1000.0
        ax.plot(where[:, 0], where[:, 1], "o", mfc="none", mec="#e67e22", ms=6, mew=1.2, zorder=5)
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    _scale_bar(ax, lo, hi)
    ax.set_title(title or f"episode {e}: {n} aircraft, {end * tr.dt:.0f} s", fontsize=10)

    side = fig.add_subplot(gs[0, n_snapshots])
    side.axis("off")
    handles = [Line2D([], [], color="#2e8b57", lw=2.5, label="entrance gate"),
               Line2D([], [], color="#c0392b", lw=2.5, label="exit gate"),
               Line2D([], [], marker="*", color="#8e44ad", ls="none", ms=10, label="goal"),
               Line2D([], [], marker="x", color="red", ls="none", label=f"< {tr.sep_min_m:.0f} m apart"),
               Line2D([], [], marker="o", color="grey", ls="none", ms=4, label="start")]
    if hit.any():
        handles.append(Line2D([], [], marker="o", mfc="none", mec="#e67e22", ls="none", ms=6,
                              label="deconfliction"))
    if n <= LEGEND_AIRCRAFT:
        handles += [Line2D([], [], color=colors[i], lw=1.5, label=f"aircraft {i}") for i in range(n)]
    side.legend(handles=handles, loc="upper left", fontsize=8, frameon=False, borderaxespad=0.0)
    if n > LEGEND_AIRCRAFT:
        from matplotlib.cm import ScalarMappable
        from matplotlib.colors import BoundaryNorm, ListedColormap

        bar_ax = side.inset_axes([0.05, 0.02, 0.12, 0.5])
        norm = BoundaryNorm(np.arange(-0.5, n + 0.5), n)
        bar = fig.colorbar(ScalarMappable(norm=norm, cmap=ListedColormap(colors)), cax=bar_ax,
                           ticks=np.linspace(0, n - 1, min(n, 6)).round().astype(int))
        bar.ax.tick_params(labelsize=7)
        bar.set_label("aircraft", fontsize=8)
    for k, t in enumerate(np.linspace(0, end, n_snapshots).round().astype(int)):
        sub = fig.add_subplot(gs[1, k])
        draw_airspace(sub, cors, goals, tr.goal_radius_m, tr.corridor_labels)
        draw_aircraft(sub, tr.pos[e, t], tr.heading[e, t], tr.active[e, t], colors=colors, arrow_km=0.3)
        sub.set_xlim(lo[0], hi[0])
        sub.set_ylim(lo[1], hi[1])
        sub.set_title(f"t = {t * tr.dt:.0f} s", fontsize=9)
        sub.tick_params(labelsize=7)
        sub.set_xlabel("")
        sub.set_ylabel("")
    fig.subplots_adjust(left=0.05, right=0.99, top=0.95, bottom=0.05, wspace=0.25, hspace=0.25)
    with atomic_path(path, suffix=".png") as tmp:
        fig.savefig(tmp, format="png")


def animate_episode(tr: Trajectories, path: str | os.PathLike, episode: int = 0, fps: int = 10,
                    every: int = 2, progress=None) -> None:
    """Write a GIF of episode ``episode``, one frame per ``every`` samples.

    :param progress: called as ``progress(frame, n_frames)`` after each frame is drawn (a progress bar).
    """
    from matplotlib.animation import FuncAnimation, PillowWriter

    e = episode
    end = _last_sample(tr, e)
    cors, goals, lo, hi = _limits(tr, e, end)
    colors = _colors(tr.n_agents)
    fig = _figure((6.0, 6.0), dpi=80)
    ax = fig.add_subplot(1, 1, 1)

    def frame(t: int):
        ax.clear()
        draw_airspace(ax, cors, goals, tr.goal_radius_m, tr.corridor_labels, tr.route_arrows)
        for i in range(tr.n_agents):
            ax.plot(*(tr.pos[e, :t + 1, i] / 1000.0).T, "-", color=colors[i], lw=0.8, alpha=0.6)
        draw_aircraft(ax, tr.pos[e, t], tr.heading[e, t], tr.active[e, t], colors=colors)
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
        ax.set_title(f"t = {t * tr.dt:.0f} s")
        return []

    frames = list(range(0, end + 1, every))
    if progress is not None:
        progress(0, len(frames))   # the total, before the first frame
    anim = FuncAnimation(fig, frame, frames=frames, blit=False)
    with atomic_path(path, suffix=".gif") as tmp:
        anim.save(str(tmp), writer=PillowWriter(fps=fps), progress_callback=progress)
