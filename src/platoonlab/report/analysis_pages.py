"""Pages of the analysis commands on the shared report look: bound check and tuning."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pandas as pd

from platoonlab.report.figstyle import embeddable
from platoonlab.report.page import Section, figure_block, table_block, write_page

_BOUNDS_LABELS = {
    "ctrl": "controller",
    "channel": "channel",
    "in set": "inside the declared set",
    "|ε|/bound": "max |ε| / bound (–)",
    "t (s)": "time of the max (s)",
    "V/max(V0,β)": "max V / max(V(0), β) (–)",
}
_BOUNDS_CAPTIONS = {
    "uncertainty": (
        "Uncertainty against its bound, {c}",
        "|ε_v| (N) and |ε_ω| (N·m) per robot (the controller's colour) against the bound"
        " structure with the a-priori constants K* (black, dashed).",
    ),
    "gains": (
        "Adaptive estimates against the a-priori constants, {c}",
        "K̂ per robot (the controller's colour, one line style per robot) and, for the gains"
        " that have one, the a-priori K* (black, dashed); symmetric-log axis limited to the data.",
    ),
    "lyapunov": (
        "Lyapunov function, {c}",
        "V(t) per robot (log axis, one line style per robot; V adds"
        " ½ m s² and squared gain errors, docs/bounds.md §5); dashed: max(V(0), β).",
    ),
}


def _bounds_figure(name: str) -> tuple[str, str]:
    ctrl, _, kind = Path(name).stem.rpartition("_")
    title, cap = _BOUNDS_CAPTIONS.get(kind, (kind, ""))
    return title.format(c=ctrl), cap


def write_bounds_page(folder: Path, frame: pd.DataFrame, doc: dict[str, Any], figures: list[str]) -> Path:
    """Write ``folder/report.html``: the verdict with its limits, the table, figures and notes.

    The verdict (the bounds hold or not) is followed at once by the controllers' notes
    that limit it (what the check assumes), then the table per robot and channel.

    Parameters
    ----------
    folder : Path
        The bounds folder (holds the figure files named in ``figures``).
    frame : pandas.DataFrame
        One row per controller and robot (:func:`platoonlab.analysis.bounds_report.bounds_frame`).
    doc : dict
        The content of ``bounds.json``.
    figures : list of str
        Figure file names inside ``folder``.

    Returns
    -------
    Path
        The written page.
    """
    verdict = "hold" if doc.get("holds") else "are violated"
    note = (
        "Ratios are the largest |ε| / a-priori bound over the run (force channel in N, torque"
        " channel in N·m, so the ratio has no unit); V is the Lyapunov function of the proof"
        f" (derivation: {doc.get('derivation', 'docs/bounds.md')})."
    )
    table = table_block(
        frame,
        "Bound check per controller and robot",
        labels=_BOUNDS_LABELS,
        fmt=lambda v: f"{v:.4g}",
        note=note,
    )
    caveats = [
        f"{ctrl}: {n}"
        for ctrl, summary in doc.get("controllers", {}).items()
        for n in summary.get("notes", [])
    ]
    head = f"With the a-priori constants K* of the uncertainty set, the bounds {verdict}"
    head += ", within these limits:" if caveats else "."
    vsec = Section("Verdict", paragraphs=[head], items=caveats)
    tsec = Section("Per robot and channel", tables=[table])
    fsec = Section(
        "Figures", figures=[figure_block(*_bounds_figure(f), embeddable(Path(folder) / f)) for f in figures]
    )
    notes = [f"Coefficient vs paper: {n}" for n in doc.get("coefficients_vs_paper", [])]
    details = [("bounds.json", json.dumps(doc, indent=1, default=str))]
    return write_page(
        Path(folder) / "report.html",
        "Lyapunov bound check",
        [vsec, tsec, fsec, Section("Notes", items=notes, details=details)],
        meta={
            "run": doc.get("run_dir"),
            "uncertainty set": "declared in the scenario"
            if doc.get("uncertainty_declared")
            else "the default",
        },
    )


def write_tune_page(
    folder: Path, summary: dict[str, Any], trials: pd.DataFrame, figure: Path, snippet: str | None = None
) -> Path:
    """Write ``folder/report.html`` of a tuning study: best value, trials and the objective plot.

    Parameters
    ----------
    folder : Path
        The study folder.
    summary : dict
        The content of ``tune.json``.
    trials : pandas.DataFrame
        Optuna's trials table.
    figure : Path
        The objective-over-trials figure.
    snippet : str, optional
        The ``best.toml`` text.

    Returns
    -------
    Path
        The written page.
    """
    attrs = summary.get("user_attrs", {})
    params = summary.get("best_params", {})
    best = pd.DataFrame([{"parameter": k, "best value": v} for k, v in params.items()])
    keep = [c for c in trials.columns if c in ("number", "value", "state") or c.startswith("params_")]
    shown = trials[keep].rename(columns=lambda c: c.removeprefix("params_"))
    labels = {"number": "trial", "value": "objective (–)", "state": "state"}
    head = (
        f"Best objective {summary.get('best_value', float('nan')):.6g} after"
        f" {summary.get('n_trials')} trials; the starting gains give"
        f" {summary.get('start_value', float('nan')):.6g}."
    )
    res = Section(
        "Result",
        paragraphs=[head],
        tables=[
            table_block(
                best,
                "Best parameters",
                fmt=lambda v: f"{v:.6g}",
                labels={"best value": "best value (controller units)"},
            )
        ],
    )
    tr = Section("Trials", tables=[table_block(shown, "All trials", fmt=lambda v: f"{v:.6g}", labels=labels)])
    fig = Section(
        "Figures",
        figures=[
            figure_block(
                "Objective over the trials",
                "Each trial's objective (points), the best so far (line) and the"
                " starting gains (dashed), log axis.",
                embeddable(figure),
            )
        ],
    )
    det = Section("Snippet", details=[("best.toml", snippet)] if snippet else [])
    return write_page(
        Path(folder) / "report.html",
        "Gain tuning study",
        [res, tr, fig, det],
        meta={"controller": attrs.get("controller"), "scenario": attrs.get("scenario")},
    )
