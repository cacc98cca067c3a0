"""The arena as figures draw it: zones shaded by Coulomb μ, bump footprints, the path.

:func:`draw_arena` draws the compiled scenario's zones, bumps and path on an axes in its
:func:`view_box`, coloured by the μ scale of :func:`mu_norm`; :func:`bump_footprint` is a
bump's ground rectangle (docs/model.md §4.2). The shared style and the shading along the
time axis are in :mod:`platoonlab.report.figstyle`, which re-exports these names.
"""

from __future__ import annotations

import math

import numpy as np
from matplotlib import colormaps
from matplotlib.axes import Axes
from matplotlib.colors import Normalize
from matplotlib.patches import Polygon, Rectangle

from platoonlab.model.terrain import SURF_MU, ZONE_MU
from platoonlab.scenario.compile import CompiledScenario

#: Margin (m) around the path's bounding box in arena views.
VIEW_MARGIN = 3.0
_ZONE_CMAP = "YlOrBr"
_BUMP_COLOUR = "0.35"


def bump_footprint(bump: np.ndarray) -> np.ndarray:
    """Corners (4, 2) of a bump's ground footprint.

    Across the axis the cylinder of radius r protruding h meets the road at a chord of
    width ``2·sqrt(r² − (r − h)²)``; along the axis it spans its length
    (docs/model.md §4.2).

    Parameters
    ----------
    bump : array_like, shape (7,)
        One row of the compiled bumps: ``(cx, cy, ax, ay, r, h, half)`` — centre (m),
        unit axis, radius (m), height (m) and half-length (m).

    Returns
    -------
    numpy.ndarray, shape (4, 2)
        The corners (m), in order around the rectangle.
    """
    cx, cy, ax, ay, r, h, half = bump
    w = math.sqrt(max(r * r - (r - h) ** 2, 0.0))
    u, n = np.array([ax, ay]), np.array([-ay, ax])
    c = np.array([cx, cy])
    return np.array([c + su * half * u + sn * w * n for su, sn in ((-1, -1), (1, -1), (1, 1), (-1, 1))])


def view_box(world: CompiledScenario) -> tuple[float, float, float, float]:
    """(x0, x1, y0, y1) of the arena view: the path's bounding box plus a margin (m).

    Parameters
    ----------
    world : CompiledScenario
        The compiled scenario; the margin is :data:`VIEW_MARGIN` on each side.
    """
    p = world.path
    return (
        float(p.x.min()) - VIEW_MARGIN,
        float(p.x.max()) + VIEW_MARGIN,
        float(p.y.min()) - VIEW_MARGIN,
        float(p.y.max()) + VIEW_MARGIN,
    )


def mu_norm(world: CompiledScenario) -> Normalize:
    """The colour scale of Coulomb μ over the zones and the default surface.

    Parameters
    ----------
    world : CompiledScenario
        The compiled scenario; with one μ everywhere the scale is widened by ±0.05.
    """
    mus = np.concatenate([world.zones[:, ZONE_MU], world.surface0[SURF_MU : SURF_MU + 1]])
    lo, hi = float(mus.min()), float(mus.max())
    # Uniform ground: widen so the shading is a light, not saturated, colour.
    return Normalize(lo - 0.05, hi + 0.05) if math.isclose(lo, hi) else Normalize(lo, hi)


def draw_arena(
    ax: Axes, world: CompiledScenario, *, alpha: float = 0.6, labels: bool = True, path: bool = True
) -> Normalize:
    """Zones shaded by μ, bump footprints and the path on ``ax``; returns the μ scale.

    The axes get the :func:`view_box`, equal aspect and x, y labels in metres.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The axes to draw on.
    world : CompiledScenario
        The compiled scenario (zones, bumps, path).
    alpha : float
        Opacity of the zone patches (the default surface gets 0.6 of it, bumps 0.3 more,
        at most 1).
    labels : bool
        Write each zone's name, μ and viscous c (N·s/m) in it.
    path : bool
        Draw the path, dotted, labelled ``path`` for a legend.

    Returns
    -------
    matplotlib.colors.Normalize
        The μ scale of :func:`mu_norm`, for a colour bar.
    """
    x0, x1, y0, y1 = view_box(world)
    norm, cmap = mu_norm(world), colormaps[_ZONE_CMAP]
    ax.add_patch(
        Rectangle(
            (x0, y0), x1 - x0, y1 - y0, color=cmap(norm(world.surface0[0])), alpha=alpha * 0.6, lw=0, zorder=0
        )
    )
    for name, (zx0, zx1, zy0, zy1, mu, c) in zip(world.zone_names, world.zones, strict=True):
        ax.add_patch(
            Rectangle(
                (zx0, zy0),
                zx1 - zx0,
                zy1 - zy0,
                facecolor=cmap(norm(mu)),
                edgecolor="0.4",
                lw=0.6,
                alpha=alpha,
                zorder=1,
            )
        )
        # Label at the centre of the visible part of the zone.
        vx0, vx1, vy0, vy1 = max(zx0, x0), min(zx1, x1), max(zy0, y0), min(zy1, y1)
        if labels and vx0 < vx1 and vy0 < vy1:
            ax.text(
                0.5 * (vx0 + vx1),
                0.5 * (vy0 + vy1) + 0.35 * (vy1 - vy0),
                f"{name}\nμ={mu:g}, c={c:g} N·s/m",
                ha="center",
                va="center",
                fontsize=8,
                color="0.2",
                zorder=5,
            )
    for b, bump in enumerate(world.bumps):
        ax.add_patch(
            Polygon(
                bump_footprint(bump),
                closed=True,
                facecolor=_BUMP_COLOUR,
                edgecolor="k",
                lw=0.6,
                alpha=min(1.0, alpha + 0.3),
                zorder=3,
                label="bump" if b == 0 else None,
            )
        )
    if path:
        px, py = world.path.x, world.path.y
        if world.path.closed:
            px, py = np.append(px, px[0]), np.append(py, py[0])
        ax.plot(px, py, color="0.3", lw=0.8, ls=":", label="path", zorder=2)
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    return norm
