"""The figures of a margins run: margins per axis, the traces at an edge, the 2-D map."""

from __future__ import annotations

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from platoonlab.margins.mechanism import Diagnosis
from platoonlab.margins.search import FAILS_AT_NOMINAL, NO_FAILURE
from platoonlab.report.figstyle import new_figure
from platoonlab.report.palette import colours


def _law_labels(table: pd.DataFrame) -> list[str]:
    return list(
        dict.fromkeys(f"{c} · {v}" for c, v in zip(table["controller"], table["variant"], strict=True))
    )


def margins_figure(table: pd.DataFrame) -> Figure:
    """One panel per axis and direction; one bar per law variant from the nominal to its margin.

    A hatched bar reaches the bound without a failure; a cross at the nominal marks a
    law that fails there. The dashed line is the nominal, the dotted one the bound; the
    x axis is in the axis' own unit (the margin over the nominal is in ``margins.csv``).

    Parameters
    ----------
    table : pandas.DataFrame
        ``margins.csv``'s rows.
    """
    panels = list(dict.fromkeys(zip(table["axis"], table["direction"], strict=True)))
    laws = _law_labels(table)
    colour = colours(dict.fromkeys(table["controller"]))
    fig = new_figure(6.4, 0.9 + 0.32 * len(laws) * len(panels))
    axs = fig.subplots(len(panels), 1, squeeze=False)[:, 0]
    for ax, (axis, direction) in zip(axs, panels, strict=True):
        sub = table[(table["axis"] == axis) & (table["direction"] == direction)]
        nominal, bound = float(sub["nominal"].iloc[0]), float(sub["bound"].iloc[0])
        for _, r in sub.iterrows():
            y = laws.index(f"{r['controller']} · {r['variant']}")
            c = colour[r["controller"]]
            if r["status"] == FAILS_AT_NOMINAL:
                ax.plot([nominal], [y], marker="x", color=c, ms=8, ls="none")
                continue
            end = float(r["bound"] if r["status"] == NO_FAILURE else r["margin"])
            hatch = "//" if r["status"] == NO_FAILURE else None
            ax.barh(y, end - nominal, left=nominal, color=c, alpha=0.75, hatch=hatch, edgecolor="white")
            if r["status"] != NO_FAILURE and nominal:
                ax.annotate(f" {end / nominal:.3g}× nominal", (end, y), va="center", fontsize=6)
        ax.axvline(nominal, color="0.3", ls="--", lw=0.9)
        ax.axvline(bound, color="0.3", ls=":", lw=0.9)
        ax.set_yticks(range(len(laws)), laws, fontsize=7)
        ax.invert_yaxis()
        ax.set_xlabel(f"{axis} ({'above' if direction == 'up' else 'below'} the nominal {nominal:g})")
        lo, hi = sorted((nominal, bound))
        pad = 0.04 * (hi - lo)
        ax.set_xlim(lo - pad, hi + pad)
    fig.suptitle("Margins: last passing value (hatched: no failure up to the bound; ×: fails at nominal)")
    return fig


def edge_figure(d: Diagnosis, title: str) -> Figure:
    """The traces at an edge: the failing run against the nominal for one robot.

    Panels: speed errors e_v, e_ω; sliding variables s_v, s_ω; the adaptive gains
    (log scale); the wheel torques with ±τ_max. Solid: the failing run; grey dashed:
    the nominal run of the same law.

    Parameters
    ----------
    d : Diagnosis
        The diagnosis (:func:`platoonlab.margins.mechanism.diagnose`).
    title : str
        The figure's title (the margin in words).
    """
    i = d.failing.robots.index(d.robot)
    t_end = float(d.failing.t[-1])
    first = min((e.time for e in d.events if e.robot == d.robot and e.kind != "saturates"), default=t_end)
    t0 = max(0.0, first - 1.0)
    fig = new_figure(6.4, 6.4)
    axs = fig.subplots(4, 1, sharex=True)

    def draw(ax, names: list[str], ylabel: str, log: bool = False) -> None:  # type: ignore[no-untyped-def]
        for n in names:
            f, nom = d.failing.channel(n)[i], d.nominal.channel(n)[i]
            keep_f, keep_n = d.failing.t >= t0, (d.nominal.t >= t0) & (d.nominal.t <= t_end)
            (line,) = ax.plot(d.failing.t[keep_f], np.abs(f[keep_f]) if log else f[keep_f], lw=1, label=n)
            ax.plot(
                d.nominal.t[keep_n],
                np.abs(nom[keep_n]) if log else nom[keep_n],
                color=line.get_color(),
                lw=0.8,
                ls="--",
                alpha=0.5,
            )
        if log:
            ax.set_yscale("log")
        ax.set_ylabel(ylabel)
        ax.legend(fontsize=7, ncols=4, loc="upper left")

    draw(axs[0], ["e_v", "e_omega"], "speed errors\n(m/s, rad/s)")
    draw(axs[1], ["s_v", "s_w"], "sliding var.\n(m/s, rad/s)")
    draw(axs[2], [n for n in d.failing.state_names if n.startswith("K_")], "adaptive\ngains", log=True)
    draw(axs[3], ["tau_r", "tau_l"], "wheel torque\n(N·m)")
    for s in (1, -1):
        axs[3].axhline(s * d.torque_limit, color="0.3", ls=":", lw=0.9)
    for e in d.events:
        if e.robot == d.robot and e.time >= t0 and e.kind in ("leaves", "runaway"):
            for ax in axs:
                ax.axvline(e.time, color="0.6", lw=0.5)
    axs[-1].set_xlabel("t (s)")
    axs[0].set_title(f"{title}\n{d.robot}: solid the failing run, dashed the nominal", fontsize=9)
    return fig


def map_figure(grid: pd.DataFrame, a: str, b: str) -> Figure:
    """The 2-D map: one panel per law variant, passing points coloured by their RMS, failures ×.

    Parameters
    ----------
    grid : pandas.DataFrame
        :func:`platoonlab.margins.study.margin_map`.
    a, b : str
        The two axes (columns of ``grid``): x and y.
    """
    laws = _law_labels(grid)
    fig = new_figure(3.2 * len(laws) + 0.8, 3.2)
    axs = fig.subplots(1, len(laws), squeeze=False, sharey=True)[0]
    ok = grid[grid["passed"]]
    vmax = float(ok["worst_rms_pos"].max()) if not ok.empty else 1.0
    sc = None
    for ax, label in zip(axs, laws, strict=True):
        c, v = label.split(" · ", 1)
        sub = grid[(grid["controller"] == c) & (grid["variant"] == v)]
        good, bad = sub[sub["passed"]], sub[~sub["passed"]]
        sc = ax.scatter(good[a], good[b], c=good["worst_rms_pos"], cmap="viridis", vmin=0, vmax=vmax, s=40)
        ax.scatter(bad[a], bad[b], marker="x", color="tab:red", s=30)
        ax.set_title(label, fontsize=8)
        ax.set_xlabel(a)
    axs[0].set_ylabel(b)
    if sc is not None:
        fig.colorbar(sc, ax=list(axs), label="worst RMS position error (m)")
    return fig
