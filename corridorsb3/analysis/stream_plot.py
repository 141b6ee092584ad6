"""A stream's episode drawn to PNG (:func:`plot_stream`): an hour of traffic is too many tracks to read, so it is
drawn as the density of aircraft over the airspace, or as the tracks of a time window, over a panel of aircraft
aloft and arrivals against time."""

from __future__ import annotations

import os

import numpy as np

from ..fileio import atomic_path
from ..envs.rendering import _figure, draw_airspace
from ..sim.scenario import ARRIVED
from .metrics import close_pairs
from .trajectories import Trajectories


def _limits(tr: Trajectories, e: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The episode's corridors, goals and the drawing's lower-left and upper-right corners, km."""
    cors = tr.corridors[e][np.isfinite(tr.corridors[e, :, 0])]
    goals = np.unique(tr.flight_goal[e][np.isfinite(tr.flight_goal[e, :, 0])], axis=0).reshape(-1, 2)
    ends = cors[:, :2] + cors[:, 3:4] * np.stack([np.cos(cors[:, 2]), np.sin(cors[:, 2])], axis=1)
    entry = tr.flight_entry_pos[e][np.isfinite(tr.flight_entry_pos[e, :, 0])]
    pts = np.concatenate([cors[:, :2], ends, goals, entry]) / 1000.0
    return cors, goals, pts.min(axis=0) - 1.0, pts.max(axis=0) + 1.0


def plot_stream(tr: Trajectories, path: str | os.PathLike, episode: int = 0, title: str = "",
                window_s: tuple[float, float] | None = None, cell_m: float = 200.0) -> None:
    """Write a PNG of a stream's episode: the density of aircraft-samples in cells of ``cell_m`` (log scale), or
    with ``window_s`` ``(start, end)`` the tracks flown in that window, one colour per aircraft; losses of
    separation as red dots; and below, aircraft aloft and the cumulative spawns and arrivals against time.

    :raises ValueError: for a fixed fleet's trajectories, or a window outside the episode.
    """
    from matplotlib.colors import LogNorm

    if not tr.is_stream:
        raise ValueError("plot_stream draws a stream's episode; a fixed fleet's is plot_episode's")
    e = episode
    end = int(tr.episode_lengths[e])
    t = np.arange(end + 1) * tr.dt
    if window_s is not None:
        t0, t1 = float(window_s[0]), float(window_s[1])
        if not 0.0 <= t0 < t1 or t0 > end * tr.dt:
            raise ValueError(f"--window {t0:g} {t1:g}: give 0 <= start < end, within the episode's "
                             f"{end * tr.dt:g} s")
    cors, goals, lo, hi = _limits(tr, e)
    fig = _figure((12.0, 10.0), dpi=110)
    gs = fig.add_gridspec(2, 2, height_ratios=[3.2, 1.0], width_ratios=[1.0, 0.03])
    ax = fig.add_subplot(gs[0, 0])
    draw_airspace(ax, cors, goals, tr.goal_radius_m, tr.corridor_labels, tr.route_arrows)
    active = tr.active[e, :end + 1]
    pos = tr.pos[e, :end + 1] / 1000.0
    if window_s is None:
        xy = pos[active]
        bins = [np.arange(lo[k], hi[k] + cell_m / 1000.0, cell_m / 1000.0) for k in range(2)]
        counts, xe, ye = np.histogram2d(xy[:, 0], xy[:, 1], bins=bins)
        if counts.any():
            mesh = ax.pcolormesh(xe, ye, np.where(counts > 0, counts * tr.dt, np.nan).T, cmap="magma_r",
                                 norm=LogNorm(vmin=tr.dt, vmax=max(counts.max() * tr.dt, 2 * tr.dt)), alpha=0.85,
                                 zorder=2.2)
            bar = fig.colorbar(mesh, cax=fig.add_subplot(gs[0, 1]))
            bar.set_label(f"aircraft-seconds per {cell_m:.0f} m cell", fontsize=8)
        shown = np.ones(end + 1, dtype=bool)
    else:
        shown = (t >= t0) & (t <= t1)
        flight = tr.flight[e, :end + 1]
        import matplotlib

        cmap = matplotlib.colormaps["tab10"]   # aircraft in a window overlap little in time: ten colours tell them
        for slot in range(tr.n_agents):
            on = shown & active[:, slot]
            for f in np.unique(flight[on, slot]):
                seg = np.where((on & (flight[:, slot] == f))[:, None], pos[:, slot], np.nan)
                ax.plot(seg[:, 0], seg[:, 1], "-", lw=1.0, color=cmap(int(f) % cmap.N), zorder=3)
    _, ts, i, j, _ = close_pairs(_one_episode(tr, e, end), tr.sep_min_m)
    keep = shown[ts]
    if keep.any():
        mid = 0.5 * (pos[ts[keep], i[keep]] + pos[ts[keep], j[keep]])
        ax.plot(mid[:, 0], mid[:, 1], ".", color="red", ms=2, alpha=0.3, zorder=2.5,
                label=f"< {tr.sep_min_m:.0f} m apart")
        ax.legend(loc="upper left", fontsize=8, frameon=False)
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    what = "density" if window_s is None else f"tracks from {t0:g} to {t1:g} s"
    ax.set_title((title + "\n" if title else "") + what, fontsize=10)

    ts_ax = fig.add_subplot(gs[1, 0])
    ts_ax.plot(t, active.sum(axis=1), color="#2c3e50", lw=1.0, label="aloft")
    flown = tr.flight_slot[e] >= 0
    entries = np.sort(tr.flight_entry_step[e][flown])
    arrivals = np.sort(tr.flight_exit_step[e][flown & (tr.flight_reason[e] == ARRIVED)])
    ts_ax.step(entries * tr.dt, np.arange(1, entries.size + 1), where="post", color="#2980b9", lw=1.0,
               label="spawned (cumulative)")
    ts_ax.step(arrivals * tr.dt, np.arange(1, arrivals.size + 1), where="post", color="#27ae60", lw=1.0,
               label="arrived (cumulative)")
    if window_s is not None:
        ts_ax.axvspan(t0, min(t1, end * tr.dt), color="#f1c40f", alpha=0.25, label="window")
    ts_ax.axhline(tr.n_agents, color="grey", ls=":", lw=0.8, label=f"{tr.n_agents} slots")
    ts_ax.set_xlabel("time (s)")
    ts_ax.set_ylabel("aircraft")
    ts_ax.set_xlim(0, end * tr.dt)
    ts_ax.legend(loc="upper left", fontsize=7, frameon=False, ncol=5)
    fig.subplots_adjust(left=0.07, right=0.93, top=0.94, bottom=0.06, hspace=0.25, wspace=0.05)
    with atomic_path(path, suffix=".png") as tmp:
        fig.savefig(tmp, format="png")


def _one_episode(tr: Trajectories, e: int, end: int) -> Trajectories:
    """Episode ``e``'s samples ``0..end`` as trajectories of their own (what :func:`close_pairs` reads)."""
    return Trajectories(dt=tr.dt, sep_min_m=tr.sep_min_m, goal_radius_m=tr.goal_radius_m,
                        metering_interval_s=tr.metering_interval_s, v_max_mps=tr.v_max_mps,
                        pos=tr.pos[e:e + 1, :end + 1], heading=tr.heading[e:e + 1, :end + 1],
                        speed=tr.speed[e:e + 1, :end + 1], active=tr.active[e:e + 1, :end + 1],
                        arrival_step=tr.arrival_step[e:e + 1], corridors=tr.corridors[e:e + 1],
                        route=tr.route[e:e + 1], goal=tr.goal[e:e + 1])
