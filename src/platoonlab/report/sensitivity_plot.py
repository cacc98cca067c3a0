"""The sensitivity figure: how fast twin runs separate from the nominal run (docs/model.md §12.1)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from platoonlab.ensemble.sensitivity import Sensitivity
from platoonlab.report.figstyle import DPI, new_figure, save_figure, styled
from platoonlab.report.palette import controller_colour, robot_style


@styled
def sensitivity_figure(probes: dict[str, Sensitivity]) -> Figure:
    """d(t)/δ of every twin, one panel per controller, log y-axis.

    A well-conditioned closed loop keeps the ratio near 1 (the twins stay δ apart); a
    hypersensitive one grows it by orders of magnitude until the separation saturates
    at the size of the motion. Lines take the controller's colour
    (:func:`~platoonlab.report.palette.controller_colour`), twins a line style each.

    Parameters
    ----------
    probes : dict of str to Sensitivity
        Controller → its probe (:func:`platoonlab.ensemble.sensitivity.probe`).
    """
    n = max(len(probes), 1)
    fig = new_figure(7.0, 2.4 * n + 0.6)
    axes = fig.subplots(n, 1, sharex=True, squeeze=False)[:, 0]
    for ax, (name, p) in zip(axes, probes.items(), strict=False):
        for j, d in enumerate(p.separation):
            ratio = np.maximum(d, 1e-3)
            ax.plot(
                p.t[: d.size],
                ratio,
                lw=1.0,
                color=controller_colour(name),
                ls=robot_style(j),
                label=f"twin {j + 1}",
            )
        ax.set_yscale("log")
        ax.axhline(1.0, color="0.5", lw=0.8, ls=":")
        ax.set_ylabel("separation d(t)/δ (–)")
        flag = "SENSITIVE" if p.sensitive else "well conditioned"
        ax.set_title(f"{name}: {flag} — {p.message()}", fontsize=9, loc="left")
        ax.grid(True, which="major", alpha=0.3)
        if p.separation:
            ax.legend(loc="upper left", fontsize=8)
    axes[-1].set_xlabel("time t (s)")
    return fig


def write_sensitivity_figure(
    probes: dict[str, Sensitivity], folder: Path, *, fmt: str = "png", dpi: float = DPI
) -> Path:
    """Write ``sensitivity.<fmt>`` into ``folder``; returns its path.

    Parameters
    ----------
    probes : dict of str to Sensitivity
        Controller → its probe.
    folder : Path
        Output folder (created if missing).
    fmt : {"png", "svg", "pdf"}
        File format.
    dpi : float
        Resolution.
    """
    Path(folder).mkdir(parents=True, exist_ok=True)
    fig = sensitivity_figure(probes)
    return save_figure(fig, Path(folder) / "sensitivity", fmt, dpi)
