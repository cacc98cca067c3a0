"""``platoonlab sweep-report``: survival, statistics per controller, robustness maps, distributions.

The report opens with how many runs of each controller completed and diverged out of n,
and where (:mod:`platoonlab.sweep.survival`); a diverged run stops at its divergence
(docs/model.md §9.10), so every statistic and figure says how many runs it covers. The
figures (:mod:`platoonlab.sweep.figures`) use matplotlib's object API; the HTML report
embeds them as base64 PNGs.
"""

from __future__ import annotations

import io
from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd
from matplotlib.figure import Figure

from platoonlab.errors import ScenarioError
from platoonlab.io import atomic_write_bytes
from platoonlab.report.figstyle import DPI, check_format
from platoonlab.report.page import Section, figure_block, table_block, write_page
from platoonlab.sweep.figures import METRICS, distributions, robustness_map
from platoonlab.sweep.labels import factor_label
from platoonlab.sweep.store import load_results, read_spec
from platoonlab.sweep.survival import coverage, survival_lines, survival_table

__all__ = [
    "METRICS",
    "SweepReport",
    "distributions",
    "factor_columns",
    "map_axes",
    "robustness_map",
    "status_table",
    "summary_table",
    "write_report",
]

MAP_METRICS = ("mean_rms_gap", "mean_rms_pos")


@dataclass
class SweepReport:
    """What :func:`write_report` produced.

    Attributes
    ----------
    summary : pandas.DataFrame
        :func:`summary_table` of the sweep (also ``sweep_summary.csv``).
    status : pandas.DataFrame
        :func:`status_table` of the sweep (also ``sweep_status.csv``).
    figures : dict of str to Path
        Figure key (``map_<metric>``, ``distributions``) -> the file written.
    html : Path or None
        The HTML report (``sweep_report.html``).
    axes : (str, str) or None
        The factors (x, y) of the robustness maps; ``None`` when there are none.
    lines : list of str
        Per controller, how many runs completed and diverged out of n, and where
        (:func:`platoonlab.sweep.survival.survival_lines`): the page's and the CLI's first
        lines.
    """

    summary: pd.DataFrame
    status: pd.DataFrame
    figures: dict[str, Path] = field(default_factory=dict)
    html: Path | None = None
    axes: tuple[str, str] | None = None
    lines: list[str] = field(default_factory=list)


def factor_columns(results: Path, df: pd.DataFrame) -> list[str]:
    """The sweep's factor columns (from ``sweep.json``, else inferred).

    Without ``sweep.json``, a factor column is one with a dot in its name that is not a
    metric column (``robot…``, ``zone.…``, ``bump.…``) nor a fixed column.

    Parameters
    ----------
    results : Path
        The sweep's results folder.
    df : pandas.DataFrame
        The sweep's results, one row per run (:func:`platoonlab.sweep.store.load_results`).
    """
    spec = read_spec(results)
    if spec is not None:
        return [f for f in spec["factors"] if f in df.columns]
    fixed = {"run_hash", "variant", "controller", "engine", "status", "message"}
    return [
        c
        for c in df.columns
        if c not in fixed
        and "." in c
        and not c.startswith(("zone.", "bump."))
        and not c.split(".")[0].startswith("robot")
    ]


def _describe(row: pd.Series, factors: list[str]) -> str:
    return ", ".join(
        f"{f} = {row[f]:.4g}" if isinstance(row[f], float) else f"{f} = {row[f]}" for f in factors
    )


def summary_table(df: pd.DataFrame, factors: list[str]) -> pd.DataFrame:
    """Per controller and metric: n, what it covers, mean, std, min, max and the worst case.

    Statistics are over the runs with status ``ok`` that have a value; std is the
    sample standard deviation (ddof = 1); the worst case is the run with the largest
    value. A controller that lost runs (diverged or failed) has statistics of its
    survivors only, and ``covers`` says so (``"survivors only: 4 of 35"``). Metrics are
    those of :data:`METRICS` (m) that the results hold.

    Parameters
    ----------
    df : pandas.DataFrame
        The sweep's results, one row per run (:func:`platoonlab.sweep.store.load_results`).
    factors : list of str
        The factor columns named in the worst case (:func:`factor_columns`).

    Returns
    -------
    pandas.DataFrame
        One row per (controller, metric): ``controller``, ``metric``, ``label``, ``n``
        (runs the statistics cover), ``runs`` (the controller's runs), ``runs_ok``,
        ``runs_diverged``, ``runs_error``, ``runs_failed`` (diverged or error),
        ``covers``, ``mean``, ``std``, ``min``, ``max``, ``worst_case``.
    """
    counts = survival_table(df, [])
    rows = []
    for ctrl, sub in df.groupby("controller", sort=False):
        ok = sub[sub["status"] == "ok"]
        c = counts.loc[ctrl]
        for col, label in METRICS.items():
            if col not in ok.columns or ok[col].isna().all():
                continue
            vals = ok[col].dropna()
            worst = ok.loc[vals.idxmax()]
            rows.append(
                {
                    "controller": ctrl,
                    "metric": col,
                    "label": label,
                    "n": len(vals),
                    "runs": int(c["runs"]),
                    "runs_ok": int(c["ok"]),
                    "runs_diverged": int(c["diverged"]),
                    "runs_error": int(c["error"]),
                    "runs_failed": int(c["runs"] - c["ok"]),
                    "covers": coverage(len(vals), c),
                    "mean": vals.mean(),
                    "std": vals.std(ddof=1),
                    "min": vals.min(),
                    "max": vals.max(),
                    "worst_case": _describe(worst, factors),
                }
            )
    return pd.DataFrame(rows)


def status_table(df: pd.DataFrame, factors: list[str] | None = None) -> pd.DataFrame:
    """Run counts per controller: n, completed, diverged, failed, and where they diverged.

    Parameters
    ----------
    df : pandas.DataFrame
        The sweep's results, one row per run (:func:`platoonlab.sweep.store.load_results`).
    factors : list of str, optional
        The factor columns the ``diverged_where`` description uses; ``None``: none.

    Returns
    -------
    pandas.DataFrame
        :func:`platoonlab.sweep.survival.survival_table`: index ``controller``, columns
        ``runs``, ``ok``, ``diverged``, ``error`` (0 where none) and ``diverged_where``.
    """
    return survival_table(df, factors or [])


def map_axes(df: pd.DataFrame, factors: list[str], x: str | None, y: str | None) -> tuple[str, str] | None:
    """The two factors of the robustness maps: the given ones or the first two numeric ones.

    A factor fills a missing axis only if it is numeric and takes at least two values.

    Parameters
    ----------
    df : pandas.DataFrame
        The sweep's results, one row per run (:func:`platoonlab.sweep.store.load_results`).
    factors : list of str
        The sweep's factor columns, in order.
    x, y : str or None
        Factors asked for on the horizontal and vertical axis (``--x``, ``--y``);
        ``None``: chosen as above.

    Returns
    -------
    (str, str) or None
        The (x, y) factors, or ``None`` when fewer than two are available.

    Raises
    ------
    ScenarioError
        When ``x`` or ``y`` is not a factor of the sweep.
    """
    numeric = [f for f in factors if pd.api.types.is_numeric_dtype(df[f]) and df[f].nunique() > 1]
    for given, name in ((x, "--x"), (y, "--y")):
        if given is not None and given not in factors:
            raise ScenarioError(
                f"{name}: {given!r} is not a factor of this sweep; factors: {', '.join(factors)}"
            )
    chosen = [a for a in (x, y) if a is not None]
    chosen += [f for f in numeric if f not in chosen][: 2 - len(chosen)]
    return (chosen[0], chosen[1]) if len(chosen) == 2 else None


def _png(fig: Figure, dpi: float, fmt: str = "png") -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format=fmt, dpi=dpi)
    return buf.getvalue()


def _page(
    target: Path,
    title: str,
    lines: list[str],
    summary: pd.DataFrame,
    status: pd.DataFrame,
    images: dict[str, tuple[bytes, str]],
    notes: list[str],
    meta: dict[str, str],
) -> None:
    """The sweep page on the shared report look; ``lines`` (the survival) open it."""
    summary = summary[["controller", "label", "covers", "mean", "std", "min", "max", "worst_case"]]
    lost = (status["runs"] > status["ok"]).any()
    tsec = Section(
        "Tables",
        tables=[
            table_block(
                status,
                "Runs by status",
                labels={
                    "runs": "runs (n)",
                    "ok": "completed (runs)",
                    "diverged": "diverged (runs)",
                    "error": "failed to run (runs)",
                    "diverged_where": "where they diverged",
                },
            ),
            table_block(
                summary,
                "Summary per controller and metric",
                fmt=lambda v: f"{v:.4g}",
                labels={
                    "covers": "runs covered",
                    "mean": "mean (m)",
                    "std": "std (m)",
                    "min": "min (m)",
                    "max": "max (m)",
                },
                note="Statistics over the finished runs"
                + (
                    "; a controller that lost runs is described by its survivors only, which"
                    " are not comparable with another controller's full set"
                    if lost
                    else ""
                )
                + "; worst case: the factors of the largest value.",
            ),
        ],
    )
    fsec = Section(
        "Figures",
        figures=[
            figure_block(name[:1].upper() + name[1:], cap, data, ".png")
            for name, (data, cap) in images.items()
        ],
    )
    write_page(target, title, [tsec, fsec, Section("Notes", items=notes)], meta=meta, intro=lines)


def write_report(
    results: str | Path,
    out: str | Path | None = None,
    *,
    x: str | None = None,
    y: str | None = None,
    figure_format: str = "png",
    dpi: float = DPI,
) -> SweepReport:
    """Write ``sweep_summary.csv``, ``sweep_status.csv``, figures and ``sweep_report.html``.

    Both CSV files carry the run counts per controller (n, completed, diverged, failed;
    ``sweep_status.csv`` also where they diverged); the page opens with
    :attr:`SweepReport.lines`.

    ``figure_format`` (png, svg or pdf) and ``dpi`` apply to the figure files; the page
    embeds PNG.

    Parameters
    ----------
    results : str or Path
        The sweep's results folder (as written by :func:`platoonlab.sweep.run_sweep`).
    out : str or Path, optional
        Folder for the report files; ``None``: ``results``.
    x, y : str, optional
        Factors of the robustness maps' axes (see :func:`map_axes`).
    figure_format : {"png", "svg", "pdf"}
        File format of the figure files.
    dpi : float
        Resolution of the figure files (20 to 1200 dots per inch).

    Raises
    ------
    ValueError
        For a figure format or dpi not accepted.
    ScenarioError
        When ``results`` holds no readable results, or ``x`` / ``y`` is not a factor.
    """
    check_format(figure_format, dpi)
    results = Path(results)
    out = Path(out) if out is not None else results
    df = load_results(results)
    factors = factor_columns(results, df)
    engines = list(dict.fromkeys(df["engine"])) if "engine" in df else []
    if len(engines) > 1:
        # One group per law and engine: no statistic pools the engines' runs.
        df = df.assign(controller=df["controller"] + " on " + df["engine"])
    rep = SweepReport(summary_table(df, factors), status_table(df, factors))
    rep.lines = survival_lines(rep.status)
    atomic_write_bytes(out / "sweep_summary.csv", rep.summary.to_csv(index=False).encode())
    atomic_write_bytes(out / "sweep_status.csv", rep.status.to_csv().encode())
    images: dict[str, tuple[bytes, str]] = {}
    notes = [f"{len(df)} runs; factors: {', '.join(f'{f} ({factor_label(f)})' for f in factors) or 'none'}."]
    if len(engines) > 1:
        notes.append(f"Runs on {', '.join(engines)}: every group is one controller on one engine.")
    rep.axes = map_axes(df, factors, x, y)
    figs: dict[str, Figure] = {}
    if rep.axes is not None:
        ax_x, ax_y = (factor_label(a) for a in rep.axes)
        for m in MAP_METRICS:
            figs[f"map_{m}"] = robustness_map(df, *rep.axes, m)
            images[f"robustness map: {METRICS[m]}"] = (
                b"",
                (
                    f"{METRICS[m]} over {ax_x} × {ax_y}, mean over the other factors of the finished runs,"
                    " one panel per controller (one shared colour scale) and one per ratio to the first;"
                    " cross-hatched: every run of the cell diverged; blank: no run that ran."
                ),
            )
    else:
        notes.append("No robustness maps: they need two numeric factors with at least two values each.")
    figs["distributions"] = distributions(df)
    images["distributions of RMS errors"] = (
        b"",
        "Histogram (left) and box plot (right) of the RMS errors"
        " per controller, finished runs only; each group's n is in"
        " its label.",
    )
    for (name, (_, cap)), (key, fig) in zip(list(images.items()), figs.items(), strict=True):
        path = out / f"{key}.{figure_format}"
        atomic_write_bytes(path, _png(fig, dpi, figure_format))
        rep.figures[key] = path
        images[name] = (_png(fig, dpi) if figure_format != "png" else path.read_bytes(), cap)
    spec_name = (read_spec(results) or {}).get("spec", {}).get("name", results.name)
    rep.html = out / "sweep_report.html"
    status = rep.status.reset_index()
    status.columns.name = None
    diverged = int(rep.status["diverged"].sum())
    title = f"Sweep report: {spec_name}" + (f" — {diverged} of {len(df)} runs diverged" if diverged else "")
    _page(
        rep.html,
        title,
        rep.lines,
        rep.summary,
        status,
        images,
        notes,
        {"sweep": spec_name, "runs": str(len(df)), "factors": ", ".join(factors) or "none"},
    )
    return rep
