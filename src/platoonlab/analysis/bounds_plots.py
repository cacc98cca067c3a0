"""The figures of ``check-bounds``: |ε| against its bound, K̂ against K*, V(t) against β.

In the shared figure style (:mod:`platoonlab.report.figstyle`): each controller in its
own colour (:func:`platoonlab.report.palette.controller_colour`), its robots told apart
by line style, the a-priori constants in black. docs/bounds.md §5 defines V, K* and β.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from platoonlab.analysis.bounds_results import ControllerCheck
from platoonlab.report.figstyle import new_figure, styled
from platoonlab.report.palette import controller_colour, robot_style

#: Resolution (dots per inch) of the bound-check figures.
BOUNDS_DPI = 110
#: Linear range of the gains' symmetric-log axis (a gain starts near 0.01).
LINTHRESH = 1e-3
#: Label of the Lyapunov function's axis: V adds ½ m s² (J) and squared gain errors.
V_LABEL = "V(t), proof's mixed units (docs/bounds.md §5)"


def _limits_from(ax: Axes, values: list[np.ndarray], log: bool) -> None:
    """y-limits that hold ``values`` (finite samples only) and no empty half of a symlog axis."""
    v = np.concatenate([np.ravel(np.asarray(x, dtype=float)) for x in values])
    v = v[np.isfinite(v)]
    if not v.size:
        return
    lo, hi = float(v.min()), float(v.max())
    if log:  # symlog: a margin at the top, the bottom at 0 unless the data go below
        ax.set_ylim(lo * 1.5 if lo < 0 else 0.0, hi * 1.5 if hi > 0 else LINTHRESH)
    else:
        span = max(hi - lo, 1e-12)
        ax.set_ylim(lo - 0.05 * span, hi + 0.05 * span)


@styled
def uncertainty_figure(cc: ControllerCheck) -> Figure:
    """|ε_v| and |ε_ω| of every robot against the a-priori bound, one column per robot.

    Parameters
    ----------
    cc : ControllerCheck
        The controller's check (:func:`platoonlab.analysis.bounds.analyse`).
    """
    R = len(cc.robots)
    fig = new_figure(4.2 * R, 5.5)
    axes = fig.subplots(2, R, squeeze=False)
    colour = controller_colour(cc.controller)
    for j, rc in enumerate(cc.robots):
        for i, (ch, lab) in enumerate((("force", "|ε_v| (N)"), ("torque", "|ε_ω| (N·m)"))):
            c = rc.channels[ch]
            ax = axes[i, j]
            ax.plot(cc.t, np.abs(c.eps), lw=0.7, color=colour, label="|ε| (true plant)")
            ax.plot(cc.t, c.bound, lw=0.9, color="k", ls="--", label="a-priori bound")
            ax.set_yscale("log")
            ax.set_title(f"{rc.name}: {ch} channel, worst ratio {c.ratio:.3g}")
            ax.set_ylabel(lab)
            ax.set_xlabel("t (s)")
            ax.legend(fontsize=7)
    fig.suptitle(f"{cc.controller}: uncertainty vs its a-priori bound")
    return fig


@styled
def gains_figure(cc: ControllerCheck) -> Figure:
    """K̂(t) of every robot, one panel per gain; K* drawn (black, dashed) where it exists.

    The law's gains that have an a-priori K* (the proposed ASMC's six) get one black
    dashed line per distinct K* value, named by its robots when they differ; a law
    whose gains have none (the standard ASMC's K_v, K_w) says so in the panel's title.
    Symmetric-log axis limited to the data.

    Parameters
    ----------
    cc : ControllerCheck
        The controller's check; its robots must have adaptive gains.
    """
    names = list(cc.robots[0].gains)
    cols = min(3, len(names))
    rows = int(np.ceil(len(names) / cols))
    fig = new_figure(4.2 * cols, 3.0 * rows)
    axes = np.atleast_1d(fig.subplots(rows, cols, squeeze=False)).ravel()
    colour = controller_colour(cc.controller)
    for a in axes[len(names) :]:
        a.set_visible(False)
    for a, nm in zip(axes, names, strict=False):
        shown = [rc.gains[nm] for rc in cc.robots]
        for j, rc in enumerate(cc.robots):
            a.plot(cc.t, rc.gains[nm], lw=0.8, color=colour, ls=robot_style(j), label=f"K̂ {rc.name}")
        owners: dict[float, list[str]] = {}
        for rc in cc.robots:
            if nm in rc.apriori.K:
                owners.setdefault(rc.apriori.K[nm], []).append(rc.name)
        stars = sorted(owners)
        for s, k in enumerate(stars):
            a.axhline(k, color="k", ls="--", lw=0.9, label="a-priori K*" if s == 0 else None)
            if len(stars) > 1:  # say whose K* each line is
                a.text(
                    0.99,
                    k,
                    f"K* {', '.join(owners[k])}",
                    transform=a.get_yaxis_transform(),
                    ha="right",
                    va="bottom",
                    fontsize=6,
                )
        shown += [np.array(stars)]
        a.set_title(f"{nm}: K̂ and K* (dashed)" if stars else f"{nm}: K̂ (this law has no a-priori K*)")
        a.set_xlabel("t (s)")
        a.set_ylabel(f"{nm} (controller units)")
        a.set_yscale("symlog", linthresh=LINTHRESH)
        _limits_from(a, shown, log=True)
    axes[0].legend(fontsize=7)
    fig.suptitle(f"{cc.controller}: adaptive gains K̂(t)")
    return fig


@styled
def lyapunov_figure(cc: ControllerCheck) -> Figure:
    """V(t) of every robot against its ultimate bound max(V(0), β) (proposed ASMC).

    Parameters
    ----------
    cc : ControllerCheck
        The controller's check; its robots carry V and β.
    """
    fig = new_figure(7.0, 4.0)
    ax = fig.subplots()
    colour = controller_colour(cc.controller)
    for j, rc in enumerate(cc.robots):
        ax.plot(cc.t, rc.V, lw=0.8, color=colour, ls=robot_style(j), label=f"V {rc.name}")
    levels = sorted({max(float(rc.V[0]), float(rc.beta or 0.0)) for rc in cc.robots})
    for s, lv in enumerate(levels):
        ax.axhline(lv, color="k", ls="--", lw=0.9, label="max(V(0), β)" if s == 0 else None)
    ax.set_yscale("log")
    ax.set_xlabel("t (s)")
    ax.set_ylabel(V_LABEL)
    ax.set_title(f"{cc.controller}: Lyapunov function V(t) (dashed: max(V(0), β), κ = ϱ/2)")
    ax.legend(fontsize=7)
    return fig


def write_bounds_figures(cc: ControllerCheck, folder: Path) -> list[str]:
    """Save a controller's figures into ``folder``; their file names, in page order.

    ``<controller>_uncertainty.png`` always, ``<controller>_gains.png`` for a law with
    adaptive gains, ``<controller>_lyapunov.png`` when V was computed (proposed ASMC).

    Parameters
    ----------
    cc : ControllerCheck
        The controller's check.
    folder : Path
        An existing folder.
    """
    builders = [("uncertainty", uncertainty_figure)]
    if cc.robots[0].gains:
        builders.append(("gains", gains_figure))
    if cc.robots[0].V is not None:
        builders.append(("lyapunov", lyapunov_figure))
    files = []
    for kind, build in builders:
        fig = build(cc)
        files.append(f"{cc.controller}_{kind}.png")
        fig.savefig(Path(folder) / files[-1], dpi=BOUNDS_DPI)
        fig.clear()
    return files


__all__ = ["gains_figure", "lyapunov_figure", "uncertainty_figure", "write_bounds_figures"]
