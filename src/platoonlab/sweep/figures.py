"""Figures of the sweep report: robustness maps and distributions, with n on every group.

Only finished runs have metrics over the whole run (a diverged run stops at its
divergence, docs/model.md §9.10), so every figure says how many runs it shows out of
how many, marks the cells whose runs diverged instead of leaving them blank, and puts
the controllers' panels of one quantity on one colour scale. Figures use matplotlib's
object API (:class:`matplotlib.figure.Figure`), never pyplot's global state.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from matplotlib.axes import Axes
from matplotlib.colors import Normalize, TwoSlopeNorm
from matplotlib.figure import Figure
from matplotlib.patches import Patch, Rectangle
from matplotlib.ticker import MaxNLocator

from platoonlab.report.figstyle import styled
from platoonlab.report.palette import controller_colour
from platoonlab.sweep.labels import factor_label
from platoonlab.sweep.survival import group_label, survival_table

#: Metrics summarised per controller: column -> label (m, docs/model.md §9.3–§9.4).
METRICS = {
    "mean_rms_pos": "mean RMS tracking error (m)",
    "mean_rms_x": "mean RMS x error (m)",
    "mean_rms_y": "mean RMS y error (m)",
    "mean_rms_gap": "mean RMS gap error (m)",
    "max_max_gap": "max gap error (m)",
}
#: The ``gid`` of the patch that marks a map cell whose every run diverged.
DIVERGED_GID = "diverged"
#: The ``gid`` of the patch that marks a map cell where some of the runs diverged.
PARTIAL_GID = "partly diverged"
_DIVERGED_STYLE = {"facecolor": "0.85", "edgecolor": "0.3", "hatch": "x", "lw": 0.0}
_PARTIAL_STYLE = {"facecolor": "none", "edgecolor": "0.2", "hatch": "//", "lw": 0.0}


def _grid(runs: pd.DataFrame, x: str, y: str, values: str, xs: list, ys: list, agg: str) -> np.ndarray:
    return (
        runs.pivot_table(index=y, columns=x, values=values, aggfunc=agg)
        .reindex(index=ys, columns=xs)
        .to_numpy(float)
    )


def _mark(ax: Axes, full: np.ndarray, partial: np.ndarray) -> None:
    """Hatch the cells whose every run diverged and, lightly, those where some did."""
    for (i, j), hit in np.ndenumerate(full):
        if hit:
            ax.add_patch(Rectangle((j - 0.5, i - 0.5), 1, 1, gid=DIVERGED_GID, **_DIVERGED_STYLE))
        elif partial[i, j]:
            ax.add_patch(Rectangle((j - 0.5, i - 0.5), 1, 1, gid=PARTIAL_GID, **_PARTIAL_STYLE))


@styled
def robustness_map(df: pd.DataFrame, x: str, y: str, metric: str) -> Figure:
    """Heatmaps of ``metric`` over ``x`` × ``y``, one panel per controller and per ratio.

    A cell is the mean over the other factors of the finished runs (status ``ok``); a
    cell whose every run diverged is cross-hatched, one where some did is lightly
    hatched (its mean covers the rest), and a blank cell has no run that ran. The
    controllers' panels share one norm and one colorbar; the ratio panels (to the first
    controller) share a diverging norm centred on 1 (below 1: better than the first).

    Parameters
    ----------
    df : pandas.DataFrame
        The sweep's results, one row per run (:func:`platoonlab.sweep.store.load_results`).
    x, y : str
        Factor columns of the horizontal and vertical axis
        (:func:`platoonlab.sweep.report.map_axes`), labelled by
        :func:`platoonlab.sweep.labels.factor_label`.
    metric : str
        The metric column shown (e.g. ``mean_rms_gap``, in m).
    """
    ctrls = list(dict.fromkeys(df["controller"]))
    counts = survival_table(df, [])
    xs, ys = sorted(df[x].unique()), sorted(df[y].unique())
    ok = df[df["status"] == "ok"]
    grids, full, partial = {}, {}, {}
    for c in ctrls:
        sub = df[df["controller"] == c].assign(_div=lambda d: (d["status"] == "diverged").astype(float))
        grids[c] = _grid(ok[ok["controller"] == c], x, y, metric, xs, ys, "mean")
        frac = np.nan_to_num(_grid(sub, x, y, "_div", xs, ys, "mean"))
        full[c], partial[c] = frac == 1.0, (frac > 0) & (frac < 1)
    vals = np.concatenate([g[np.isfinite(g)] for g in grids.values()])
    norm = Normalize(*(vals.min(), vals.max()) if vals.size else (0.0, 1.0))
    panels = [
        (
            group_label(c, int(np.isfinite(ok.loc[ok["controller"] == c, metric]).sum()), counts.loc[c]),
            grids[c],
            "viridis",
            norm,
            full[c],
            partial[c],
        )
        for c in ctrls
    ]
    ratios = {}
    with np.errstate(divide="ignore", invalid="ignore"):
        for c in ctrls[1:]:
            ratios[c] = grids[c] / grids[ctrls[0]]
    fin = np.concatenate([r[np.isfinite(r)] for r in ratios.values()]) if ratios else np.empty(0)
    lo, hi = (min(fin.min(), 0.99), max(fin.max(), 1.01)) if fin.size else (0.5, 2.0)
    rnorm = TwoSlopeNorm(1.0, lo, hi)
    panels += [
        (
            f"{c} / {ctrls[0]}",
            ratios[c],
            "RdBu_r",
            rnorm,
            full[c] | full[ctrls[0]],
            partial[c] | partial[ctrls[0]],
        )
        for c in ctrls[1:]
    ]
    fig = Figure(figsize=(4.2 * len(panels) + 1.0, 4.2), layout="constrained")
    axs = list(fig.subplots(1, len(panels), squeeze=False)[0])
    images = []
    for ax, (title, grid, cmap, nrm, f_mask, p_mask) in zip(axs, panels, strict=True):
        images.append(
            ax.imshow(np.ma.masked_invalid(grid), origin="lower", aspect="auto", cmap=cmap, norm=nrm)
        )
        _mark(ax, f_mask, p_mask & np.isfinite(grid))
        ax.set_xticks(range(len(xs)), [f"{v:.3g}" for v in xs])
        ax.set_yticks(range(len(ys)), [f"{v:.3g}" for v in ys])
        ax.set_xlabel(factor_label(x))
        ax.set_ylabel(factor_label(y))
        ax.set_title(title)
        if len(xs) * len(ys) <= 100:
            for (i, j), v in np.ndenumerate(grid):
                if np.isfinite(v):
                    ax.text(
                        j,
                        i,
                        f"{v:.2g}",
                        ha="center",
                        va="center",
                        fontsize=7,
                        color="k",
                        bbox={"boxstyle": "round,pad=0.1", "fc": "w", "alpha": 0.5, "lw": 0},
                    )
    fig.colorbar(images[0], ax=axs[: len(ctrls)], shrink=0.85, label=METRICS.get(metric, metric))
    if len(ctrls) > 1:
        fig.colorbar(images[len(ctrls)], ax=axs[len(ctrls) :], shrink=0.85, label="ratio (–)")
    handles = [Patch(label="diverged (every run of the cell)", **_DIVERGED_STYLE)]
    if any(p.any() for p in partial.values()):
        handles.append(Patch(label="some runs diverged (mean of the rest)", **_PARTIAL_STYLE))
    fig.legend(handles=handles, loc="outside lower center", ncols=len(handles))
    fig.suptitle(f"{METRICS.get(metric, metric)}: mean over the other factors of the finished runs")
    return fig


@styled
def distributions(df: pd.DataFrame, metrics: tuple[str, ...] = ("mean_rms_pos", "mean_rms_gap")) -> Figure:
    """Histogram and box plot of RMS errors per controller, each group labelled with its n.

    Each controller in its own colour (:func:`platoonlab.report.palette.controller_colour`).

    Only finished runs have a value; a controller that lost runs is labelled
    ``"proposed (n=4 of 35; 31 diverged)"`` (:func:`platoonlab.sweep.survival.group_label`)
    and the panel says it shows survivors only.

    Parameters
    ----------
    df : pandas.DataFrame
        The sweep's results, one row per run (:func:`platoonlab.sweep.store.load_results`).
    metrics : tuple of str
        Metric columns, one row of panels each (default: the mean RMS tracking and gap
        errors, m).
    """
    ok = df[df["status"] == "ok"]
    ctrls = list(dict.fromkeys(df["controller"]))
    counts = survival_table(df, [])
    fig = Figure(figsize=(10, 3.6 * len(metrics)), layout="constrained")
    axs = fig.subplots(len(metrics), 2, squeeze=False)
    for row, m in zip(axs, metrics, strict=True):
        data = [ok.loc[ok["controller"] == c, m].dropna().to_numpy() for c in ctrls]
        labels = [group_label(c, d.size, counts.loc[c]) for c, d in zip(ctrls, data, strict=True)]
        for c, d, lab in zip(ctrls, data, labels, strict=True):
            row[0].hist(
                d, bins=min(30, max(5, d.size // 3)), alpha=0.55, label=lab, color=controller_colour(c)
            )
        row[0].set_xlabel(METRICS.get(m, m))
        row[0].set_ylabel("runs")
        row[0].yaxis.set_major_locator(MaxNLocator(integer=True))
        row[0].legend()
        lost = [
            f"{c}: {d.size} survivors of {counts.loc[c, 'runs']}"
            for c, d in zip(ctrls, data, strict=True)
            if d.size < counts.loc[c, "runs"]
        ]
        row[0].set_title(f"finished runs only ({'; '.join(lost)})" if lost else "every run")
        boxes = row[1].boxplot(
            [d if d.size else [np.nan] for d in data],
            patch_artist=True,
            tick_labels=[lab.replace(" (", "\n(") for lab in labels],
        )
        for box, c in zip(boxes["boxes"], ctrls, strict=True):
            box.set(facecolor=(*controller_colour(c), 0.35), edgecolor=controller_colour(c))
        row[1].set_ylabel(METRICS.get(m, m))
    return fig
