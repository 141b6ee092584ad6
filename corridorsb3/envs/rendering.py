"""Drawing of the airspace with matplotlib's Agg backend (no display needed), and a window for
``render_mode="human"``. Displays are in km."""

from __future__ import annotations

from typing import Sequence

import numpy as np

from ..sim.geometry import Corridor
from ..sim.sample_pairs import sample_pairs


def _figure(size_in: tuple[float, float] = (6.0, 6.0), dpi: int = 100):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=size_in, dpi=dpi)
    FigureCanvasAgg(fig)
    return fig


def draw_airspace(ax, corridors: np.ndarray, goals: np.ndarray, goal_radius_m: float = 200.0,
                  labels: Sequence[str] | None = None, arrows: np.ndarray | None = None) -> None:
    """Corridors as shaded rectangles with entrance (green) and exit (red) gates, goals as circles.

    :param labels: a name per corridor (default ``C1``, ``C2``, ...).
    :param arrows: ``(A, 4)`` the route graph's arrows, ``x0, y0, x1, y1`` in m
        (:meth:`~corridorsb3.sim.scenario.Scenario.route_arrows`).
    """
    from matplotlib.patches import Circle, FancyArrowPatch, Polygon

    cors = [Corridor(*map(float, row)) for row in np.asarray(corridors)]
    for x0, y0, x1, y1 in ([] if arrows is None else np.asarray(arrows, dtype=float) / 1000.0):
        ax.add_patch(FancyArrowPatch((x0, y0), (x1, y1), arrowstyle="-|>", mutation_scale=12, color="#7f8c8d",
                                     lw=1.0, ls="--", zorder=1.5))

    for k, c in enumerate(cors):
        corners = c.corners() / 1000.0
        ax.add_patch(Polygon(corners, closed=True, facecolor="#c9d9f0", edgecolor="#4a6fa5", lw=1.0, zorder=1))
        ax.plot(*corners[[0, 3]].T, color="#2e8b57", lw=2.5, zorder=2)
        ax.plot(*corners[[1, 2]].T, color="#c0392b", lw=2.5, zorder=2)
        mid = 0.5 * (c.entrance + c.exit) / 1000.0
        # Above the tracks and the separation marks, on a pale box, so that the corridor's name stays readable.
        ax.text(*mid, f"C{k + 1}" if labels is None else str(labels[k]), ha="center", va="center", fontsize=8,
                color="#4a6fa5", zorder=6, bbox=dict(boxstyle="round,pad=0.15", fc="white", ec="none", alpha=0.7))
    for g in np.asarray(goals):
        ax.add_patch(Circle(g / 1000.0, goal_radius_m / 1000.0, facecolor="none", edgecolor="#8e44ad",
                            lw=1.5, ls="--", zorder=2))
        ax.plot(*(g / 1000.0), marker="*", color="#8e44ad", ms=10, zorder=3)
    ax.set_aspect("equal")
    ax.set_xlabel("x (km)")
    ax.set_ylabel("y (km)")


def draw_aircraft(ax, pos: np.ndarray, heading: np.ndarray, active: np.ndarray, colors=None,
                  arrow_km: float = 0.25) -> None:
    """Aircraft as heading arrows (active) or hollow dots (done)."""
    import matplotlib

    n = len(pos)
    cmap = matplotlib.colormaps["tab10" if n <= 10 else "tab20"]
    for i in range(n):
        col = colors[i] if colors is not None else cmap(i % cmap.N)
        x, y = pos[i] / 1000.0
        if active[i]:
            ax.arrow(x, y, arrow_km * np.cos(heading[i]), arrow_km * np.sin(heading[i]), color=col,
                     width=0.03, head_width=0.12, length_includes_head=True, zorder=4)
        else:
            ax.plot(x, y, "o", mfc="none", mec=col, zorder=4)


def render_rgb(corridors: np.ndarray, goals: np.ndarray, pos: np.ndarray, heading: np.ndarray,
               active: np.ndarray, separation_m: float = 300.0, time_s: float = 0.0) -> np.ndarray:
    """An ``(H, W, 3)`` uint8 image of the airspace at one instant."""
    fig = _figure()
    ax = fig.add_subplot(1, 1, 1)
    draw_airspace(ax, corridors, goals)
    draw_aircraft(ax, pos, heading, active)
    # The pairs closer than the separation, in (i, j) order, without all pairs.
    _, near_i, near_j, dist = sample_pairs(np.asarray(pos, dtype=float)[None], np.asarray(active, dtype=bool)[None],
                                           separation_m)
    for i, j in zip(near_i[dist < separation_m], near_j[dist < separation_m]):
        ax.plot(*np.stack([pos[i], pos[j]]).T / 1000.0, color="red", lw=2, zorder=5)
    pts = np.concatenate([corridors[:, :2], goals, pos]) / 1000.0
    lo, hi = pts.min(axis=0) - 0.6, pts.max(axis=0) + 0.6
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_title(f"t = {time_s:.0f} s")
    fig.canvas.draw()
    return np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()


def _non_interactive_backends() -> set[str]:
    try:
        from matplotlib.backends import BackendFilter, backend_registry

        return set(backend_registry.list_builtin(BackendFilter.NON_INTERACTIVE))
    except ImportError:  # matplotlib < 3.9
        from matplotlib import rcsetup

        return {b.lower() for b in rcsetup.non_interactive_bk}


class HumanWindow:
    """A matplotlib window that shows :func:`render_rgb` frames, at most ``fps`` per second.

    :raises RuntimeError: (one line) on a machine without a display, or when matplotlib's backend is not an
        interactive one: there is no window to open, and waiting for one would hang.
    """

    def __init__(self, fps: float) -> None:
        import os
        import sys

        if sys.platform.startswith("linux") and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
            raise RuntimeError("render_mode='human' needs a display, and DISPLAY is not set on this machine; "
                               "use render_mode='rgb_array' (or `corridorsb3 plot`) here")
        import matplotlib.pyplot as plt

        backend = str(plt.get_backend()).lower()
        if backend in _non_interactive_backends() or "inline" in backend:
            raise RuntimeError(f"render_mode='human' needs an interactive matplotlib backend, and the backend is "
                               f"{backend!r}; set MPLBACKEND (e.g. TkAgg) or use render_mode='rgb_array'")
        self._plt = plt
        self.period_s = 1.0 / float(fps)
        self._fig = self._image = None
        self._last = None

    def show(self, frame: np.ndarray) -> None:
        import time

        plt = self._plt
        if self._fig is None or not plt.fignum_exists(self._fig.number):  # first frame, or closed by the user
            self._fig, ax = plt.subplots(figsize=(6, 6))
            ax.set_axis_off()
            self._image = ax.imshow(frame)
            self._fig.tight_layout()
            plt.show(block=False)
        else:
            self._image.set_data(frame)
        self._fig.canvas.draw_idle()
        wait = self.period_s if self._last is None else self.period_s - (time.perf_counter() - self._last)
        plt.pause(max(wait, 1e-3))  # also runs the window's event loop
        self._last = time.perf_counter()

    def close(self) -> None:
        if self._fig is not None:
            self._plt.close(self._fig)
            self._fig = self._image = None
