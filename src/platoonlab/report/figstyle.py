"""The look all figures share: style, colours, the shading of zones and bumps along time.

The arena drawing (zones, bumps, path) is :mod:`platoonlab.report.arena_drawing`'s,
re-exported here. Every figure is built on a :class:`matplotlib.figure.Figure` bound to an Agg canvas
(no pyplot state), so figures are safe to build in worker processes and tests. The
shaded intervals come from the logs and the compiled scenario (docs/model.md §9.5:
zones by the logged zone index, bumps by the arena's bump window).
"""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib as mpl
import numpy as np
from matplotlib import colormaps
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from platoonlab.model.terrain import ZONE_MU
from platoonlab.platoon.geometry import near_bump_mask

# The arena drawing lives in platoonlab.report.arena_drawing; its names stay importable from here.
from platoonlab.report.arena_drawing import _BUMP_COLOUR, _ZONE_CMAP, mu_norm
from platoonlab.report.arena_drawing import VIEW_MARGIN as VIEW_MARGIN
from platoonlab.report.arena_drawing import bump_footprint as bump_footprint
from platoonlab.report.arena_drawing import draw_arena as draw_arena
from platoonlab.report.arena_drawing import view_box as view_box
from platoonlab.scenario.compile import CompiledScenario

#: Default resolution (dots per inch) of raster figures.
DPI = 150
#: File formats the figure writers accept.
FIGURE_FORMATS = ("png", "svg", "pdf")
#: One style for every figure: font sizes, grid, line widths.
STYLE = {
    "font.size": 9,
    "axes.titlesize": 10,
    "axes.labelsize": 9,
    "legend.fontsize": 8,
    "xtick.labelsize": 8,
    "ytick.labelsize": 8,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "lines.linewidth": 1.0,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "legend.framealpha": 0.9,
    "svg.fonttype": "none",
    "pdf.fonttype": 42,
}


def mask_intervals(t: np.ndarray, mask: np.ndarray) -> list[tuple[float, float]]:
    """Time intervals ``[t_first, t_last]`` of the runs of True samples in ``mask``.

    Parameters
    ----------
    t : numpy.ndarray, shape (K,)
        Sample times (s).
    mask : array_like of bool, shape (K,)
        Which samples are inside the region.

    Returns
    -------
    list of (float, float)
        One ``(t_first, t_last)`` per run of consecutive True samples, in time order;
        both ends are sample times (a single sample gives ``t_first == t_last``).
    """
    m = np.asarray(mask, dtype=bool)
    edges = np.diff(np.concatenate([[False], m, [False]]).astype(np.int8))
    starts = np.flatnonzero(edges == 1)
    ends = np.flatnonzero(edges == -1) - 1
    return [(float(t[a]), float(t[b])) for a, b in zip(starts, ends, strict=True)]


def zone_intervals(t: np.ndarray, zone: np.ndarray, index: int) -> list[tuple[float, float]]:
    """Intervals during which one robot's logged ``zone`` channel equals ``index``.

    Parameters
    ----------
    t : numpy.ndarray, shape (K,)
        Sample times (s).
    zone : array_like, shape (K,)
        The robot's logged ``zone`` channel (zone index as a float; rounded here).
    index : int
        Zone index in ``world.zone_names`` order; ``len(world.zone_names)`` is the
        default surface.

    Returns
    -------
    list of (float, float)
        As :func:`mask_intervals`.
    """
    return mask_intervals(t, np.rint(np.asarray(zone)).astype(int) == index)


def distinct_zones(world: CompiledScenario) -> list[int]:
    """Indices of zones whose Coulomb μ differs from the default surface's.

    Parameters
    ----------
    world : CompiledScenario
        The compiled scenario (``zones`` and ``surface0``, docs/model.md §3.3).

    Returns
    -------
    list of int
        Zone indices in ``world.zone_names`` order; zones whose μ equals the default's
        (only their viscous c differs, or nothing) are left out.
    """
    mu0 = float(world.surface0[0])
    return [k for k in range(world.zones.shape[0]) if not math.isclose(world.zones[k, ZONE_MU], mu0)]


def new_figure(width: float, height: float, layout: str = "constrained") -> Figure:
    """A figure in the shared :data:`STYLE`, bound to an Agg canvas (no pyplot).

    Parameters
    ----------
    width, height : float
        Figure size (inches).
    layout : str
        Matplotlib layout engine (``"constrained"``, ``"tight"``, ``"none"``, ...).

    Returns
    -------
    matplotlib.figure.Figure
        At :data:`DPI` dots per inch.
    """
    with mpl.rc_context(STYLE):
        fig = Figure(figsize=(width, height), dpi=DPI, layout=layout)
    FigureCanvasAgg(fig)  # bind the Agg canvas explicitly: no pyplot, no global backend
    return fig


def styled(build):  # type: ignore[no-untyped-def]
    """Decorator: run a figure builder inside the shared :data:`STYLE`.

    Parameters
    ----------
    build : callable
        A function returning a :class:`~matplotlib.figure.Figure`; the wrapper (with
        its name and docstring) makes its artists under the style's rc parameters.
    """
    import functools

    @functools.wraps(build)
    def wrapper(*args, **kwargs):  # type: ignore[no-untyped-def]
        with mpl.rc_context(STYLE):
            return build(*args, **kwargs)

    return wrapper


def legend_below(fig: Figure, ax: Axes, ncols: int = 4) -> None:
    """One legend for the figure, below the panels (never over a trace).

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure (with a constrained layout, which makes room for the legend).
    ax : matplotlib.axes.Axes
        The panel whose labelled artists the legend lists; none: no legend.
    ncols : int
        Most columns of legend entries.
    """
    handles, labels = ax.get_legend_handles_labels()
    if handles:
        fig.legend(handles, labels, loc="outside lower center", ncols=min(ncols, len(handles)))


def check_format(fmt: str, dpi: float) -> None:
    """Raise ValueError naming the field when ``fmt`` or ``dpi`` is not accepted.

    Parameters
    ----------
    fmt : str
        File format; one of :data:`FIGURE_FORMATS`.
    dpi : float
        Resolution (dots per inch), a number from 20 to 1200.
    """
    if fmt not in FIGURE_FORMATS:
        raise ValueError(f"figure format: {fmt!r} is not one of {', '.join(FIGURE_FORMATS)}")
    if not (isinstance(dpi, int | float) and 20 <= dpi <= 1200):
        raise ValueError(f"dpi: must be a number from 20 to 1200, got {dpi!r}")


def save_figure(fig: Figure, stem: Path, fmt: str = "png", dpi: float = DPI) -> Path:
    """Save ``fig`` as ``stem.<fmt>`` and free its artists; returns the path.

    A PDF also gets a PNG beside it (``stem.png``), which the HTML pages embed.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure; cleared after saving.
    stem : Path
        File path without its suffix (a suffix it has is replaced by ``.<fmt>``).
    fmt : {"png", "svg", "pdf"}
        File format.
    dpi : float
        Resolution of raster output (dots per inch, 20 to 1200).
    """
    check_format(fmt, dpi)
    path = Path(stem).with_suffix(f".{fmt}")
    fig.savefig(path, dpi=dpi)
    if fmt == "pdf":
        fig.savefig(path.with_suffix(".png"), dpi=dpi)
    fig.clear()  # the figure is not registered anywhere else
    return path


def embeddable(path: Path) -> Path:
    """The file an HTML page embeds for a figure file: the PNG beside a PDF.

    Parameters
    ----------
    path : Path
        A figure file from :func:`save_figure`; any suffix but ``.pdf`` is returned as is.
    """
    path = Path(path)
    return path.with_suffix(".png") if path.suffix.lower() == ".pdf" else path


def steady_limits(
    t: np.ndarray, series: list[np.ndarray], t0: float, pad: float = 0.15
) -> tuple[float, float] | None:
    """y-limits that show ``series`` from time ``t0`` on (None when no sample is there).

    Parameters
    ----------
    t : numpy.ndarray, shape (K,)
        Sample times (s).
    series : list of numpy.ndarray
        Arrays whose last axis is time (shape (..., K)); non-finite values are ignored.
    t0 : float
        Start of the window (s), usually ``timing.steady_after``.
    pad : float
        Margin added below and above, as a fraction of the range (the range is taken as
        at least 1e-6, so a constant series still gets a band).

    Returns
    -------
    (float, float) or None
        ``(ymin, ymax)``; None when no finite sample has t ≥ t0.
    """
    m = np.asarray(t) >= t0
    vals = [np.asarray(s)[..., m].ravel() for s in series]
    vals = [v[np.isfinite(v)] for v in vals if v.size]
    if not vals or not any(v.size for v in vals):
        return None
    v = np.concatenate(vals)
    lo, hi = float(v.min()), float(v.max())
    span = max(hi - lo, 1e-6)
    return lo - pad * span, hi + pad * span


def shade_regions(
    ax: Axes,
    t: np.ndarray,
    x: np.ndarray,
    y: np.ndarray,
    zone: np.ndarray,
    world: CompiledScenario,
    legend: bool,
) -> None:
    """Shade one robot's time in distinct-μ zones and near bumps, from its log.

    Parameters
    ----------
    ax : Axes
        A time axis.
    t, x, y, zone : numpy.ndarray
        The robot's samples: time (s), position (m) and logged zone index.
    world : CompiledScenario
        The compiled scenario (zones, bumps and ``arena.bump_window``).
    legend : bool
        Label the shadings for a legend.
    """
    cmap, norm = colormaps[_ZONE_CMAP], mu_norm(world)
    for k in distinct_zones(world):
        label = f"in {world.zone_names[k]} (μ={world.zones[k, ZONE_MU]:g})" if legend else None
        for a, b in zone_intervals(t, zone, k):
            ax.axvspan(a, b, color=cmap(norm(world.zones[k, ZONE_MU])), alpha=0.35, lw=0, label=label)
            label = None
    window = world.scenario.arena.bump_window
    label = f"≤ {window:g} m from a bump" if legend else None
    for bump in world.bumps:
        for a, b in mask_intervals(t, near_bump_mask(x, y, bump, window)):
            ax.axvspan(a, b, facecolor="none", edgecolor=_BUMP_COLOUR, hatch="///", lw=0, label=label)
            label = None
