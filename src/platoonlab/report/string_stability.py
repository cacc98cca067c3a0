"""The string-stability figure: RMS gap error against position in the platoon."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator

from platoonlab.report.figstyle import DPI, new_figure, save_figure, styled
from platoonlab.report.palette import controller_colour


@styled
def string_stability_figure(report: dict[str, dict[str, Any]], *, steady: bool = False) -> Figure:
    """RMS gap error of pair (k−1, k) against follower position k, one line per controller.

    Each controller in its own colour (:func:`~platoonlab.report.palette.controller_colour`);
    log y-axis; each controller's label carries its worst ℓ2 gain (docs/model.md §9.9).

    Parameters
    ----------
    report : dict
        Controller name -> :func:`platoonlab.metrics.string_stability.string_stability`.
    steady : bool
        Plot the errors from t ≥ steady_after instead of the whole run.
    """
    fig = new_figure(7.0, 4.0)
    ax = fig.add_subplot()
    key = "rms_gap_steady" if steady else "rms_gap"
    for name, ss in report.items():
        rms = np.asarray(ss[key], dtype=float)
        k = np.arange(1, rms.size + 1)
        worst = ss["worst_ratio_steady" if steady else "worst_ratio"]
        label = name if worst is None else f"{name} (worst ratio {worst:.3g})"
        ax.plot(k, rms, marker="o", ms=3, label=label, color=controller_colour(name))
    ax.set_xlabel("follower position k in the platoon (pair k−1, k)")
    ax.set_ylabel("RMS gap error (m)" + (" from steady_after" if steady else ""))
    ax.set_yscale("log")
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))  # robots are counted, not measured
    ax.grid(True, which="both", alpha=0.3)
    ax.set_title("String stability: gap error down the platoon")
    ax.legend()
    return fig


def write_string_stability_figure(
    report: dict[str, dict[str, Any]], folder: Path, *, fmt: str = "png", dpi: float = DPI
) -> Path:
    """Write ``string_stability.<fmt>`` into ``folder``; returns its path.

    The whole-run figure of :func:`string_stability_figure`.

    Parameters
    ----------
    report : dict
        Controller name -> :func:`platoonlab.metrics.string_stability.string_stability`.
    folder : Path
        Output folder (created if missing).
    fmt : {"png", "svg", "pdf"}
        File format; a PDF also gets a PNG beside it.
    dpi : float
        Resolution of raster output (dots per inch).
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    return save_figure(string_stability_figure(report), folder / "string_stability", fmt, dpi)
