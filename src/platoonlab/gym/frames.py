"""Frames of a Gymnasium env: a top-down matplotlib view of the platoon at the current instant.

The same drawing as ``platoonlab render`` (:mod:`platoonlab.engine.render`): friction
zones shaded by μ, bumps, the path, each robot as a triangle with its recent trail,
and its reference point as a cross. ``"rgb_array"`` draws on an Agg canvas (no display,
no pyplot state); ``"human"`` shows the same figure in a pyplot window, which needs a
display (:func:`has_display`).
"""

from __future__ import annotations

import math
import os
import sys

import numpy as np

from platoonlab.scenario.compile import CompiledScenario

#: The robots' outline (m), nose along +x.
_TRI = np.array([[0.25, 0.0], [-0.15, 0.15], [-0.15, -0.15]])
_TRAIL = 200


def has_display() -> bool:
    """Whether a pyplot window can open: macOS and Windows, or ``DISPLAY``/``WAYLAND_DISPLAY`` set."""
    if sys.platform in ("darwin", "win32"):
        return True
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


class PlatoonFrames:
    """Draws the platoon of one world; :meth:`draw` returns the frame.

    Parameters
    ----------
    world : CompiledScenario
        The scenario (zones, bumps, path, robot names).
    width, height : int
        Frame size (pixels).
    human : bool
        Show the figure in a pyplot window (needs a display) instead of an Agg canvas.
    """

    def __init__(
        self, world: CompiledScenario, width: int = 640, height: int = 360, human: bool = False
    ) -> None:
        from matplotlib.patches import Polygon, Rectangle

        if human:
            import matplotlib.pyplot as plt

            self.fig = plt.figure(figsize=(width / 100, height / 100), dpi=100)
            plt.show(block=False)
        else:
            from matplotlib.backends.backend_agg import FigureCanvasAgg
            from matplotlib.figure import Figure

            self.fig = Figure(figsize=(width / 100, height / 100), dpi=100)
            FigureCanvasAgg(self.fig)
        self.human, self.aspect = human, width / height
        ax = self.ax = self.fig.add_axes((0.1, 0.14, 0.88, 0.78))
        ax.set_aspect("equal")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        lo = world.surface0[0]
        for z, name in zip(world.zones, world.zone_names, strict=True):
            alpha = min(0.12 + 0.8 * (z[4] - lo), 1.0)
            ax.add_patch(
                Rectangle((z[0], z[2]), z[1] - z[0], z[3] - z[2], alpha=alpha, color="tab:brown", lw=0)
            )
            ax.text(
                (z[0] + z[1]) / 2,
                (z[2] + z[3]) / 2,
                f"{name} μ={z[4]:g}",
                ha="center",
                alpha=0.5,
                clip_on=True,
            )
        for cx, cy, axx, ayy, rad, h, half in world.bumps:
            w2 = math.sqrt(max(rad * rad - (rad - h) ** 2, 0.0))
            corners = [
                (cx + s * half * axx - q * w2 * ayy, cy + s * half * ayy + q * w2 * axx)
                for s, q in ((-1, -1), (1, -1), (1, 1), (-1, 1))
            ]
            ax.add_patch(Polygon(corners, color="gold", alpha=0.9))
        ax.plot(world.path.x, world.path.y, "k--", lw=0.7, alpha=0.6)
        colors = [f"C{i % 10}" for i in range(world.n_robots)]
        self.robots = [
            ax.add_patch(Polygon(_TRI, color=c, label=n)) for c, n in zip(colors, world.names, strict=True)
        ]
        self.refs = [ax.plot([], [], "x", color=c, ms=6)[0] for c in colors]
        self.trails = [ax.plot([], [], color=c, lw=1)[0] for c in colors]
        self.history: list[np.ndarray] = []
        self.title = ax.set_title("")
        self.name = world.scenario.name
        ax.legend(loc="upper right", fontsize=8)

    def reset(self) -> None:
        """Forget the trails (a new episode)."""
        self.history.clear()

    def draw(self, pose: np.ndarray, ref: np.ndarray, t: float) -> np.ndarray | None:
        """Draw an instant; the frame as (H, W, 3) uint8, or None in a window.

        Parameters
        ----------
        pose : ndarray, shape (R, 3)
            Each robot's (x, y, θ) (m, m, rad).
        ref : ndarray, shape (R, 2)
            Each robot's reference point (m).
        t : float
            Time (s), in the title.
        """
        self.history = [*self.history[-_TRAIL:], pose[:, :2].copy()]
        trail = np.array(self.history)
        for i, (x, y, th) in enumerate(pose):
            c, s = math.cos(th), math.sin(th)
            self.robots[i].set_xy(_TRI @ np.array([[c, s], [-s, c]]) + (x, y))
            self.refs[i].set_data([ref[i, 0]], [ref[i, 1]])
            self.trails[i].set_data(trail[:, i, 0], trail[:, i, 1])
        pts = np.vstack([pose[:, :2], ref])
        pts = pts[np.isfinite(pts).all(axis=1)]
        if pts.size:
            cx, cy = (pts.max(0) + pts.min(0)) / 2
            hx, hy = np.ptp(pts, axis=0) / 2 + 1.5
            hx = max(hx, hy * self.aspect, 3.0)
            self.ax.set_xlim(cx - hx, cx + hx)
            self.ax.set_ylim(cy - hx / self.aspect, cy + hx / self.aspect)
        self.title.set_text(f"{self.name}   t = {t:6.2f} s")
        if self.human:
            import matplotlib.pyplot as plt

            self.fig.canvas.draw_idle()
            plt.pause(1e-3)
            return None
        self.fig.canvas.draw()
        return np.asarray(self.fig.canvas.buffer_rgba())[:, :, :3].copy()

    def close(self) -> None:
        """Close the window (human) or release the figure."""
        if self.human:
            import matplotlib.pyplot as plt

            plt.close(self.fig)
        self.history.clear()
